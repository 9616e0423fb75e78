//! The market as whoever runs the fleet knows it, driver by driver: where each is
//! and what it is doing, and where passengers wait. A co-simulation reads it off
//! its simulator, a service off its clients' messages; [`Market::snapshot`] turns
//! either into the same [`Snapshot`] a forecast starts from, so that the two give
//! the same forecasts from the same market.

use std::collections::HashMap;

#[cfg(doc)]
use super::Strategy;
use super::{IdleAt, OccupiedTaxi, Snapshot, TaxiIdx};
use crate::net::paths::{Dijkstra, LANDMARKS};
use crate::net::{EdgeIdx, Network, NodeIdx};

/// What a driver is doing, as far as the forecast cares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriverState {
    /// Idle on `edge`, `offset` metres into it; `None` on a junction, turning
    /// into `edge` (the whole of it is ahead).
    Idle { edge: EdgeIdx, offset: Option<f64> },
    /// Carrying or fetching a passenger: idle again at `dropoff` (a junction).
    /// `at` is where the driver is now (`None` when that cannot be told), and
    /// `pickup` the edge of a passenger still to be picked up. `eta`, when the
    /// caller knows it, is the absolute time the driver reaches `dropoff`;
    /// otherwise the shortest time from `at` is taken.
    Busy {
        at: Option<EdgeIdx>,
        dropoff: NodeIdx,
        pickup: Option<EdgeIdx>,
        eta: Option<f64>,
    },
}

/// The market at one time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Market {
    pub time: f64,
    /// Every driver that counts, in the caller's taxi order (offline ones left
    /// out).
    pub drivers: Vec<(TaxiIdx, DriverState)>,
    /// The edge of every waiting, unmatched passenger.
    pub waiting: Vec<EdgeIdx>,
}

impl Market {
    /// The forecast's initial condition, with edge travel times `travel_time`
    /// (`dijkstra` is scratch space for the busy drivers' times to their
    /// drop-offs): idle drivers per edge with the time each leaves its edge (the
    /// rest of it at its travel time), busy ones as known returns, waiting
    /// passengers per edge. A busy driver more than `reach` seconds from its
    /// drop-off returns at infinity ([`Strategy::snapshot_reach`]).
    pub fn snapshot(
        &self,
        net: &Network,
        travel_time: &[f64],
        dijkstra: &mut Dijkstra,
        reach: f64,
    ) -> Snapshot {
        let ne = net.num_edges();
        let mut snap = Snapshot {
            time: self.time,
            idle_on_edge: vec![0; ne],
            waiting_on_edge: vec![0; ne],
            occupied: Vec::new(),
            travel_time: travel_time.to_vec(),
            idle_exits: Vec::new(),
        };
        // The busy drivers' times to their drop-offs: per drop-off junction, one
        // backward search until the edges of the drivers bound there are settled,
        // each driver's time read off it at once (a copy of the search's times per
        // junction was a tenth of the snapshot on Luxembourg).
        let cost = |e: EdgeIdx| travel_time[e.ix()];
        let mut bound_for: HashMap<NodeIdx, Vec<(EdgeIdx, usize)>> = HashMap::new();
        for (i, &(_, state)) in self.drivers.iter().enumerate() {
            if let DriverState::Busy {
                at: Some(at),
                dropoff,
                eta: None,
                ..
            } = state
            {
                bound_for.entry(dropoff).or_default().push((at, i));
            }
        }
        // Where many junctions need a search, a driver provably further than the
        // reach from its drop-off (by landmarks) needs none: its time would show
        // past the reach, which counts as never returning. Searched or not, the
        // times read are the same.
        let landmarks = (reach.is_finite() && bound_for.len() > 8 * LANDMARKS)
            .then(|| dijkstra.landmarks(net, cost));
        // Round-off in either sum must not prune a driver at the reach.
        let beyond = reach * (1.0 + 1e-9) + 1e-9;
        let mut to_dropoff = vec![f64::INFINITY; self.drivers.len()];
        let mut from = Vec::new();
        for (&dropoff, drivers) in &mut bound_for {
            if let Some(l) = &landmarks {
                drivers.retain(|&(at, _)| l.lower_bound(net, at, dropoff) <= beyond);
                if drivers.is_empty() {
                    continue;
                }
            }
            from.clear();
            from.extend(drivers.iter().map(|&(at, _)| at));
            let times = dijkstra.to_node_for(net, dropoff, &from, reach, cost);
            for &(at, i) in drivers.iter() {
                to_dropoff[i] = times[at.ix()];
            }
        }
        for (i, &(taxi, state)) in self.drivers.iter().enumerate() {
            match state {
                DriverState::Idle { edge, offset } => {
                    snap.idle_on_edge[edge.ix()] += 1;
                    let len = net.edge(edge).length;
                    let left = offset.map_or(1.0, |pos| (len - pos).max(0.0) / len);
                    snap.idle_exits.push(IdleAt {
                        taxi,
                        edge,
                        exit_after: left * travel_time[edge.ix()],
                    });
                }
                DriverState::Busy {
                    at,
                    dropoff,
                    pickup,
                    eta,
                } => {
                    let eta = match eta {
                        Some(t) => t - self.time,
                        None => {
                            let mut eta = at.map_or(f64::INFINITY, |_| to_dropoff[i]);
                            if at.is_some() && eta > reach {
                                // Busy past the forecast's reach: counted, never
                                // returning within it.
                                snap.occupied.push(OccupiedTaxi {
                                    dropoff,
                                    eta: f64::INFINITY,
                                });
                                continue;
                            }
                            if let Some(pick) = pickup {
                                // Still to pick up: roughly the time to the
                                // passenger's edge on top.
                                eta += travel_time[pick.ix()];
                            }
                            eta
                        }
                    };
                    if eta.is_finite() {
                        snap.occupied.push(OccupiedTaxi {
                            dropoff,
                            eta: self.time + eta,
                        });
                    }
                }
            }
        }
        for &e in &self.waiting {
            snap.waiting_on_edge[e.ix()] += 1;
        }
        snap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Busy drivers bound for enough junctions that landmarks prune the far ones:
    /// each one's return is its full search's time, or never past the reach.
    #[test]
    fn returns_are_the_full_searches_whatever_is_pruned() {
        let net = Network::grid(12, 100.0, 10.0, false).unwrap();
        let tt: Vec<f64> = (0..net.num_edges())
            .map(|e| 4.0 + (e * 7919 % 11) as f64)
            .collect();
        let (nn, ne) = (net.num_nodes(), net.num_edges());
        let drivers: Vec<(TaxiIdx, DriverState)> = (0..600)
            .map(|i| {
                let state = DriverState::Busy {
                    at: Some(EdgeIdx(((i * 104_729) % ne) as u32)),
                    dropoff: NodeIdx(((i * 7_907) % nn) as u32),
                    pickup: None,
                    eta: None,
                };
                (TaxiIdx(i as u32), state)
            })
            .collect();
        let market = Market {
            time: 100.0,
            drivers: drivers.clone(),
            waiting: Vec::new(),
        };
        let reach = 60.0;
        let mut d = Dijkstra::new(&net);
        let snap = market.snapshot(&net, &tt, &mut d, reach);
        // Landmarks prune some of these drivers (more than 8 x 8 junctions).
        let lm = d.landmarks(&net, |e| tt[e.ix()]);
        let pruned = drivers.iter().filter(|(_, s)| {
            let DriverState::Busy {
                at: Some(at),
                dropoff,
                ..
            } = *s
            else {
                unreachable!()
            };
            lm.lower_bound(&net, at, dropoff) > reach * (1.0 + 1e-9) + 1e-9
        });
        assert!(
            pruned.count() > 0,
            "no driver pruned: the case tests nothing"
        );
        let mut want = Vec::new();
        for &(_, state) in &drivers {
            let DriverState::Busy {
                at: Some(at),
                dropoff,
                ..
            } = state
            else {
                unreachable!()
            };
            let t = d.to_node(&net, dropoff, |e| tt[e.ix()])[at.ix()];
            want.push(if t > reach { f64::INFINITY } else { 100.0 + t });
        }
        let got: Vec<f64> = snap.occupied.iter().map(|o| o.eta).collect();
        assert_eq!(got, want);
        // The case is one where both kinds occur.
        assert!(want.iter().any(|t| t.is_finite()) && want.iter().any(|t| t.is_infinite()));
    }
}
