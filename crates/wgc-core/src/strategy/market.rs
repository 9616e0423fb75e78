//! The market as whoever runs the fleet knows it, driver by driver: where each is
//! and what it is doing, and where passengers wait. A co-simulation reads it off
//! its simulator, a service off its clients' messages; [`Market::snapshot`] turns
//! either into the same [`Snapshot`] a forecast starts from, so that the two give
//! the same forecasts from the same market.

use std::collections::HashMap;

#[cfg(doc)]
use super::Strategy;
use super::{IdleAt, OccupiedTaxi, Snapshot, TaxiIdx};
use crate::net::paths::Dijkstra;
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
        // backward search until the edges of the drivers bound there are settled
        // (only those are read below).
        let mut bound_for: HashMap<NodeIdx, Vec<EdgeIdx>> = HashMap::new();
        for &(_, state) in &self.drivers {
            if let DriverState::Busy {
                at: Some(at),
                dropoff,
                eta: None,
                ..
            } = state
            {
                bound_for.entry(dropoff).or_default().push(at);
            }
        }
        let to_node: HashMap<NodeIdx, Vec<f64>> = bound_for
            .into_iter()
            .map(|(dropoff, from)| {
                let cost = |e: EdgeIdx| travel_time[e.ix()];
                (
                    dropoff,
                    dijkstra
                        .to_node_for(net, dropoff, &from, reach, cost)
                        .to_vec(),
                )
            })
            .collect();
        for &(taxi, state) in &self.drivers {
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
                            let mut eta = at.map_or(f64::INFINITY, |e| to_node[&dropoff][e.ix()]);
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
