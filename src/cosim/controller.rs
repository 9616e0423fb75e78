//! One step of the co-simulation, in the order of the issue: observe, estimate,
//! forecast, recommend, match en route, abandon, act. SUMO moves every vehicle; the
//! controller only reads its state and sends routes, dispatches and removals.

use std::collections::HashMap;

use super::fleet::{Book, ReqState};
use super::matching::{match_en_route, IdleTaxi, Waiting};
use super::RunError;
use crate::backend::{Action, Observation, SimError, Simulation, TaxiState};
use crate::demand::{Belief, Demand};
use crate::events::{EventKind, EventLog};
use crate::net::paths::Dijkstra;
use crate::net::{EdgeIdx, Network, NodeIdx};
use crate::strategy::{IdleAt, OccupiedTaxi, Snapshot, Strategy, StrategyCtx};

/// A cruising taxi keeps at least this many edges ahead of it, so SUMO's
/// randomCircling never steps in (docs/sumo.md: it acts below 2 edges or 200 m).
pub const MIN_AHEAD: usize = 3;

/// Who matches passengers to taxis.
pub enum Mode {
    /// The controller: en-route matching, and a cruising strategy for idle taxis.
    Cruise(Box<dyn Strategy>),
    /// SUMO's own dispatcher; the controller only watches and applies patience.
    SumoDispatch,
}

/// What an action was for, to undo the book when SUMO refuses it.
enum Intent {
    Dispatch { taxi: usize, req: usize, since: f64 },
    Route { taxi: usize },
    Remove,
}

pub struct Controller<'a> {
    pub net: &'a Network,
    pub demand: &'a Demand,
    pub mode: Mode,
    pub book: Book,
    pub log: EventLog,
    /// Metres a taxi must be before a passenger to stop for them.
    pub margin: f64,
    edge_ids: Vec<String>,
    actions: Vec<Action>,
    intents: Vec<Intent>,
    pairs: Vec<(usize, usize)>,
    dijkstra: Dijkstra,
    travel_time: Vec<f64>,
    /// Requests that have departed and whose fate is still open.
    open: Vec<usize>,
    /// What the strategies know of the rates when it is not the truth
    /// (`demand.knowledge`); they read `demand` otherwise.
    pub belief: Option<Belief>,
}

fn refused(r: &Result<(), SimError>) -> Option<String> {
    r.as_ref().err().map(|e| e.to_string())
}

impl<'a> Controller<'a> {
    pub fn new(
        net: &'a Network,
        demand: &'a Demand,
        mode: Mode,
        book: Book,
        log: EventLog,
    ) -> Self {
        Controller {
            net,
            demand,
            mode,
            book,
            log,
            margin: crate::demand::PICKUP_MARGIN,
            edge_ids: net.edges().iter().map(|e| e.id.clone()).collect(),
            actions: Vec::new(),
            intents: Vec::new(),
            pairs: Vec::new(),
            dijkstra: Dijkstra::new(net),
            travel_time: net.edges().iter().map(|e| e.free_flow_time()).collect(),
            open: Vec::new(),
            belief: None,
        }
    }

    fn edge(&self, id: &str) -> Option<EdgeIdx> {
        self.net.edge_by_id(id).ok()
    }

    /// Steps SUMO once and does everything the controller does in that step.
    pub fn step<S: Simulation>(&mut self, sim: &mut S) -> Result<f64, RunError> {
        let obs = sim.step()?;
        let now = obs.time;
        let changed = self.observe(obs)?;
        if let Mode::SumoDispatch = self.mode {
            self.read_assignments(sim, &changed, now)?;
        }
        self.abandon(now)?;
        if let Some(b) = &mut self.belief {
            b.refresh(now);
        }
        if let Mode::Cruise(_) = self.mode {
            self.match_waiting(now)?;
            self.estimate(sim, now)?;
            self.recommend(sim, now)?;
        }
        self.act(sim)?;
        Ok(now)
    }

    /// Observe: new requests, reservations, taxi states and positions, drop-offs.
    /// Returns the taxis whose device state changed (SUMO's dispatcher may have
    /// assigned them).
    fn observe(&mut self, obs: &Observation) -> Result<Vec<usize>, RunError> {
        let now = obs.time;
        for p in &obs.departed_persons {
            let Some(&r) = self.book.req_ix.get(p) else {
                continue;
            };
            let req = &mut self.book.reqs[r];
            if req.state == ReqState::Future {
                req.state = ReqState::Waiting { since: now };
                self.open.push(r);
                if let Some(b) = &mut self.belief {
                    b.observe(req.edge, now);
                }
                let dest = self.net.edge(req.dest).id.clone();
                let edge = self.net.edge(req.edge).id.clone();
                let patience = req.patience;
                self.log.log(
                    now,
                    EventKind::Request {
                        person: p.clone(),
                        edge,
                        dest,
                        patience,
                    },
                )?;
            }
        }
        for res in &obs.reservations {
            for p in &res.persons {
                if let Some(&r) = self.book.req_ix.get(p) {
                    let req = &mut self.book.reqs[r];
                    if req.reservation.is_none() {
                        req.reservation = Some(res.id.clone());
                    }
                    // SUMO's departPos is the authority on where the person stands.
                    req.pos = res.depart_pos;
                }
            }
        }
        let mut changed = Vec::new();
        for t in &obs.taxis {
            // Only the run's own fleet: another taxi-device vehicle of the scenario
            // is SUMO's business.
            let Some(i) = self.book.taxi(&t.id) else {
                continue;
            };
            let road = self.edge(&t.road);
            let taxi = &mut self.book.taxis[i];
            taxi.road = road;
            taxi.pos = t.lane_pos;
            taxi.route_index = usize::try_from(t.route_index).unwrap_or(0);
            taxi.odometer = t.distance;
            let prev = taxi.state;
            if prev == Some(t.state) {
                continue;
            }
            taxi.state = Some(t.state);
            changed.push(i);
            let id = taxi.id.clone();
            let here = t.road.clone();
            let odometer = t.distance;
            match (prev, t.state) {
                (None, TaxiState::Empty) => {
                    taxi.needs_path = true;
                    self.log.log(
                        now,
                        EventKind::TaxiIdle {
                            taxi: id,
                            edge: here,
                            odometer,
                        },
                    )?;
                }
                (_, TaxiState::Pickup) => taxi.dispatched = false,
                (_, TaxiState::Occupied) | (_, TaxiState::PickupAndOccupied) => {
                    taxi.dispatched = false;
                    // Into an occupied state from picking up: the first assigned
                    // customer is on board.
                    let board = taxi
                        .customers
                        .iter()
                        .copied()
                        .find(|&c| matches!(self.book.reqs[c].state, ReqState::Matched { .. }));
                    if let Some(c) = board {
                        self.book.reqs[c].state = ReqState::OnBoard { taxi: i };
                        let person = self.book.reqs[c].id.clone();
                        self.log.log(
                            now,
                            EventKind::Pickup {
                                taxi: id,
                                person,
                                edge: here,
                                odometer,
                            },
                        )?;
                    }
                }
                (Some(_), TaxiState::Empty) => {
                    // After a drop-off (or a cancelled pickup) the taxi is idle again
                    // and SUMO has changed its route.
                    taxi.needs_path = true;
                    taxi.route = None;
                    taxi.dispatched = false;
                    self.log.log(
                        now,
                        EventKind::TaxiIdle {
                            taxi: id,
                            edge: here,
                            odometer,
                        },
                    )?;
                }
            }
        }
        // A ride ends when its person arrives (the person's plan ends with the ride).
        for p in &obs.arrived_persons {
            let Some(&r) = self.book.req_ix.get(p) else {
                continue;
            };
            if let ReqState::OnBoard { taxi } = self.book.reqs[r].state {
                self.book.reqs[r].state = ReqState::Delivered;
                let t = &mut self.book.taxis[taxi];
                t.customers.retain(|&c| c != r);
                let (id, odometer) = (t.id.clone(), t.odometer);
                let edge = self.net.edge(self.book.reqs[r].dest).id.clone();
                self.log.log(
                    now,
                    EventKind::DropOff {
                        taxi: id,
                        person: p.clone(),
                        edge,
                        odometer,
                    },
                )?;
            }
        }
        for v in &obs.arrived_vehicles {
            if let Some(&i) = self.book.taxi_ix.get(v) {
                self.book.taxis[i].gone = true;
            }
        }
        Ok(changed)
    }

    /// Under SUMO's dispatcher: who was assigned to whom, from the taxi device's
    /// `device.taxi.currentCustomers` of the taxis whose state changed.
    fn read_assignments<S: Simulation>(
        &mut self,
        sim: &mut S,
        changed: &[usize],
        now: f64,
    ) -> Result<(), RunError> {
        for &i in changed {
            if !matches!(
                self.book.taxis[i].state,
                Some(TaxiState::Pickup) | Some(TaxiState::PickupAndOccupied)
            ) {
                continue;
            }
            let id = self.book.taxis[i].id.clone();
            let customers = sim.vehicle_parameter(&id, "device.taxi.currentCustomers")?;
            for p in customers.split_whitespace() {
                let Some(&r) = self.book.req_ix.get(p) else {
                    continue;
                };
                if let ReqState::Waiting { .. } = self.book.reqs[r].state {
                    self.book.reqs[r].state = ReqState::Matched { taxi: i };
                    self.book.taxis[i].customers.push(r);
                    let t = &self.book.taxis[i];
                    let edge = self.net.edge(self.book.reqs[r].edge).id.clone();
                    let reservation = self.book.reqs[r].reservation.clone().unwrap_or_default();
                    self.log.log(
                        now,
                        EventKind::Match {
                            taxi: id.clone(),
                            reservation,
                            person: p.to_string(),
                            edge,
                            odometer: t.odometer,
                        },
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Abandon: a passenger whose patience ran out before a match leaves; SUMO
    /// removes them (and their reservation).
    fn abandon(&mut self, now: f64) -> Result<(), RunError> {
        let book = &mut self.book;
        let mut k = 0;
        while k < self.open.len() {
            let r = self.open[k];
            let req = &mut book.reqs[r];
            match req.state {
                ReqState::Waiting { .. } if req.deadline().is_some_and(|d| d <= now) => {
                    req.state = ReqState::Abandoned;
                    self.actions.push(Action::RemovePerson {
                        person: req.id.clone(),
                    });
                    self.intents.push(Intent::Remove);
                    let edge = self.net.edge(req.edge).id.clone();
                    self.log.log(
                        now,
                        EventKind::Abandon {
                            person: req.id.clone(),
                            edge,
                        },
                    )?;
                    self.open.swap_remove(k);
                }
                ReqState::Waiting { .. } | ReqState::Future => k += 1,
                // Matched ones leave the open list: patience no longer runs.
                _ => {
                    self.open.swap_remove(k);
                }
            }
        }
        Ok(())
    }

    /// Match en route (A_e = min(D_e, Q_e)): waiting passengers and idle taxis on the
    /// same edge, nearest taxi that can still stop first.
    fn match_waiting(&mut self, now: f64) -> Result<(), RunError> {
        let taxis: Vec<IdleTaxi> = self
            .book
            .taxis
            .iter()
            .enumerate()
            .filter(|(_, t)| t.is_idle())
            .filter_map(|(i, t)| {
                t.road.map(|edge| IdleTaxi {
                    taxi: i,
                    edge,
                    pos: t.pos,
                })
            })
            .collect();
        let waiting: Vec<Waiting> = self
            .open
            .iter()
            .filter_map(|&r| {
                let req = &self.book.reqs[r];
                match (req.state, &req.reservation) {
                    (ReqState::Waiting { since }, Some(_)) => Some(Waiting {
                        request: r,
                        edge: req.edge,
                        pos: req.pos,
                        since,
                    }),
                    _ => None,
                }
            })
            .collect();
        match_en_route(&taxis, &waiting, self.margin, &mut self.pairs);
        for k in 0..self.pairs.len() {
            let (ti, r) = self.pairs[k];
            let since = match self.book.reqs[r].state {
                ReqState::Waiting { since } => since,
                _ => continue,
            };
            let res = self.book.reqs[r].reservation.clone().unwrap_or_default();
            self.book.reqs[r].state = ReqState::Matched { taxi: ti };
            let taxi = &mut self.book.taxis[ti];
            taxi.dispatched = true;
            taxi.needs_path = false;
            taxi.route = None;
            taxi.customers.push(r);
            self.actions.push(Action::DispatchTaxi {
                veh: taxi.id.clone(),
                reservations: vec![res.clone()],
            });
            self.intents.push(Intent::Dispatch {
                taxi: ti,
                req: r,
                since,
            });
            let edge = self.net.edge(self.book.reqs[r].edge).id.clone();
            let person = self.book.reqs[r].id.clone();
            let (id, odometer) = (taxi.id.clone(), taxi.odometer);
            self.log.log(
                now,
                EventKind::Match {
                    taxi: id,
                    reservation: res,
                    person,
                    edge,
                    odometer,
                },
            )?;
        }
        Ok(())
    }

    /// Estimate and forecast: when the strategy wants it, the observed state with
    /// SUMO's current edge travel times (so tau_e follows congestion).
    fn estimate<S: Simulation>(&mut self, sim: &mut S, now: f64) -> Result<(), RunError> {
        let Mode::Cruise(strategy) = &mut self.mode else {
            return Ok(());
        };
        // Taxis show up one step after they depart; a forecast before that would
        // see demand and no competition.
        let seen = self.book.taxis.iter().any(|t| t.state.is_some());
        if !seen || !strategy.wants_observation(now) {
            return Ok(());
        }
        let stats = sim.edge_stats(&self.edge_ids)?;
        for (k, s) in stats.iter().enumerate() {
            let free = self.net.edges()[k].free_flow_time();
            // SUMO's estimate is length / mean speed; a stopped queue makes it huge.
            self.travel_time[k] = if s.travel_time.is_finite() && s.travel_time > 0.0 {
                s.travel_time.clamp(free, 10.0 * free)
            } else {
                free
            };
        }
        let ne = self.net.num_edges();
        let mut obs = Snapshot {
            time: now,
            idle_on_edge: vec![0; ne],
            waiting_on_edge: vec![0; ne],
            occupied: Vec::new(),
            travel_time: self.travel_time.clone(),
            idle_exits: Vec::new(),
        };
        let mut to_node: HashMap<NodeIdx, Vec<f64>> = HashMap::new();
        for (i, t) in self.book.taxis.iter().enumerate() {
            if t.gone {
                continue;
            }
            let at = t.road.or_else(|| {
                t.route
                    .as_ref()
                    .and_then(|r| r.get(t.route_index + 1).copied())
            });
            if t.is_idle() {
                if let Some(e) = at {
                    obs.idle_on_edge[e.ix()] += 1;
                    // The rest of its edge at the edge's current travel time (on a
                    // junction, the whole next edge).
                    let len = self.net.edge(e).length;
                    let left = if t.road.is_some() {
                        (len - t.pos).max(0.0) / len
                    } else {
                        1.0
                    };
                    obs.idle_exits.push(IdleAt {
                        taxi: i,
                        edge: e,
                        exit_after: left * self.travel_time[e.ix()],
                    });
                }
                continue;
            }
            // Occupied or on the way: idle again at the destination of its last
            // customer, after the shortest time from here (plus the pickup leg).
            let Some(&last) = t.customers.last() else {
                continue;
            };
            let dest = self.net.edge(self.book.reqs[last].dest).to;
            let times = to_node.entry(dest).or_insert_with(|| {
                let tt = &self.travel_time;
                self.dijkstra
                    .to_node(self.net, dest, |e| tt[e.ix()])
                    .to_vec()
            });
            let mut eta = at.map_or(f64::INFINITY, |e| times[e.ix()]);
            if let Some(ReqState::Matched { .. }) =
                t.customers.first().map(|&c| self.book.reqs[c].state)
            {
                // Still to pick up: roughly the time to the passenger's edge on top.
                let pick = self.book.reqs[t.customers[0]].edge;
                eta += self.travel_time[pick.ix()];
            }
            if eta.is_finite() {
                obs.occupied.push(OccupiedTaxi {
                    dropoff: dest,
                    eta: now + eta,
                });
            }
        }
        for &r in &self.open {
            if let ReqState::Waiting { .. } = self.book.reqs[r].state {
                obs.waiting_on_edge[self.book.reqs[r].edge.ix()] += 1;
            }
        }
        let ctx = StrategyCtx {
            net: self.net,
            demand: self.belief.as_ref().map_or(self.demand, Belief::demand),
        };
        strategy.observe(&ctx, &obs);
        Ok(())
    }

    /// Recommend: a path for every idle taxi that asks (it just became idle, or it
    /// is near the end of its path, unmatched).
    fn recommend<S: Simulation>(&mut self, sim: &mut S, now: f64) -> Result<(), RunError> {
        let Mode::Cruise(strategy) = &mut self.mode else {
            return Ok(());
        };
        let ctx = StrategyCtx {
            net: self.net,
            demand: self.belief.as_ref().map_or(self.demand, Belief::demand),
        };
        for i in 0..self.book.taxis.len() {
            let t = &mut self.book.taxis[i];
            if !t.is_idle() {
                continue;
            }
            if t.cooldown > 0 {
                t.cooldown -= 1;
                continue;
            }
            if t.route.is_none() || t.route.as_ref().is_some_and(|r| t.route_index >= r.len()) {
                let edges = match sim.vehicle_route(&t.id) {
                    Ok(r) => r,
                    Err(SimError::Refused { .. }) => {
                        t.cooldown = 10;
                        continue;
                    }
                    Err(e) => return Err(e.into()),
                };
                let parsed: Option<Vec<EdgeIdx>> =
                    edges.iter().map(|e| self.net.edge_by_id(e).ok()).collect();
                match parsed {
                    Some(r) if !r.is_empty() => t.route = Some(r),
                    // A route through edges taxis may not use: leave it to SUMO.
                    _ => {
                        t.cooldown = 30;
                        continue;
                    }
                }
            }
            let route = t.route.as_ref().expect("route was just set");
            let ri = t.route_index.min(route.len() - 1);
            let ahead = route.len() - 1 - ri;
            if !t.needs_path && ahead >= MIN_AHEAD {
                continue;
            }
            // The edges it is committed to: the current one, and on a junction the
            // one it is turning into; when extending, the whole rest of the route.
            let committed: Vec<EdgeIdx> = if t.needs_path {
                let end = if t.road.is_some() {
                    ri
                } else {
                    (ri + 1).min(route.len() - 1)
                };
                route[ri..=end].to_vec()
            } else {
                route[ri..].to_vec()
            };
            let Some(&at_edge) = committed.last() else {
                continue;
            };
            // When it will leave `at_edge`: the rest of the current edge, then the
            // committed edges at their current travel times.
            let mut eta = now;
            if let Some(cur) = t.road {
                let e = self.net.edge(cur);
                eta += (e.length - t.pos).max(0.0) / e.speed;
            }
            for e in committed.iter().skip(1) {
                eta += self.travel_time[e.ix()];
            }
            let rec = strategy.recommend(&ctx, i, at_edge, eta);
            if rec.path.is_empty() {
                t.cooldown = 5;
                continue;
            }
            let mut new_route = committed;
            new_route.extend_from_slice(&rec.path);
            // A short path (WGC stops early where allocation is near certain) is
            // extended from its end, so SUMO always has MIN_AHEAD edges to drive.
            let mut path = rec.path.clone();
            for _ in 0..MIN_AHEAD {
                if new_route.len() > MIN_AHEAD {
                    break;
                }
                let last = *new_route.last().expect("not empty");
                let more_eta = eta + path.iter().map(|e| self.travel_time[e.ix()]).sum::<f64>();
                let more = strategy.recommend(&ctx, i, last, more_eta).path;
                if more.is_empty() {
                    break;
                }
                path.extend_from_slice(&more);
                new_route.extend_from_slice(&more);
            }
            let ids: Vec<String> = new_route
                .iter()
                .map(|e| self.net.edge(*e).id.clone())
                .collect();
            let path_ids: Vec<String> = path.iter().map(|e| self.net.edge(*e).id.clone()).collect();
            t.route = Some(new_route);
            t.route_index = 0;
            t.needs_path = false;
            self.actions.push(Action::SetRoute {
                veh: t.id.clone(),
                edges: ids,
            });
            self.intents.push(Intent::Route { taxi: i });
            let taxi = t.id.clone();
            self.log.log(
                now,
                EventKind::Recommendation {
                    taxi,
                    path: path_ids,
                    expected_alloc: rec.expected_alloc,
                },
            )?;
        }
        Ok(())
    }

    /// Act: every action of the step in one call; undo what SUMO refused.
    fn act<S: Simulation>(&mut self, sim: &mut S) -> Result<(), RunError> {
        if self.actions.is_empty() {
            return Ok(());
        }
        let results = sim.apply(&self.actions)?;
        for (intent, res) in self.intents.drain(..).zip(results.iter()) {
            let Some(why) = refused(res) else { continue };
            match intent {
                Intent::Dispatch { taxi, req, since } => {
                    eprintln!(
                        "wgc-sumo: dispatch of {} refused: {why}",
                        self.book.taxis[taxi].id
                    );
                    self.book.reqs[req].state = ReqState::Waiting { since };
                    self.open.push(req);
                    let t = &mut self.book.taxis[taxi];
                    t.dispatched = false;
                    t.customers.retain(|&c| c != req);
                }
                Intent::Route { taxi } => {
                    let t = &mut self.book.taxis[taxi];
                    t.route = None;
                    t.cooldown = 10;
                }
                // The person had already left (arrived or removed): nothing to undo.
                Intent::Remove => {}
            }
        }
        self.actions.clear();
        self.intents.clear();
        Ok(())
    }
}
