//! [`Simulation`] over TraCI: one round trip per step, kept cheap by subscriptions.
//!
//! Each step is two round trips. The first message holds subscriptions for the
//! vehicles (and persons) that departed in the previous step, then the step; its
//! reply carries the simulation's departed/arrived lists and time (a simulation
//! variable subscription) and every subscribed taxi's road, lane position, route
//! index, speed and `device.taxi.state` (variable subscriptions). The second asks
//! for the waiting reservations: SUMO runs a step after the other commands of its
//! message (see [`super::batch`]), and it drops person-domain subscriptions on the
//! empty id, so reservations after the step cannot ride in the step's message.
//! A vehicle therefore shows up in [`Observation::taxis`] from the
//! step after its departure; SUMO refuses the subscription of a vehicle without a
//! taxi device (its `device.taxi.state` does not exist), which is how taxis are
//! told from other traffic. Subscriptions end by themselves on arrival.

use std::collections::HashSet;

use super::batch::{Batch, Handle, Replies};
use super::client::Client;
use super::commands::StopRequest;
use super::constants::*;
use super::error::TraciError;
use super::process::SumoConfig;
use super::types::{ReservationFilter, TaxiState};
use super::wire::{SubscriptionBody, SubscriptionResult, Value, VarRequest};
use crate::backend::{
    Action, EdgeStats, Observation, PersonObs, Reservation, SimError, Simulation, TaxiObs,
};

/// What each step observes.
#[derive(Debug, Clone, Copy)]
pub struct ObserveOptions {
    /// Which reservations [`Observation::reservations`] holds.
    pub reservations: ReservationFilter,
    /// Also subscribe every person (road, lane position, waiting time).
    pub persons: bool,
}

impl Default for ObserveOptions {
    fn default() -> Self {
        ObserveOptions {
            reservations: ReservationFilter::WAITING,
            persons: false,
        }
    }
}

const SIM_VARS: [u8; 5] = [
    VAR_TIME,
    VAR_DEPARTED_VEHICLES_IDS,
    VAR_ARRIVED_VEHICLES_IDS,
    VAR_DEPARTED_PERSONS_IDS,
    VAR_ARRIVED_PERSONS_IDS,
];

fn taxi_vars() -> [VarRequest; 5] {
    [
        VAR_ROAD_ID.into(),
        VAR_LANEPOSITION.into(),
        VAR_ROUTE_INDEX.into(),
        VAR_SPEED.into(),
        VarRequest {
            var: VAR_PARAMETER,
            param: Some(Value::Str("device.taxi.state".into())),
        },
    ]
}

const PERSON_VARS: [u8; 3] = [VAR_ROAD_ID, VAR_LANEPOSITION, VAR_WAITING_TIME];

/// SUMO driven over TraCI.
#[derive(Debug)]
pub struct TraciSimulation {
    client: Client,
    opts: ObserveOptions,
    obs: Observation,
    /// Taxis with a live subscription.
    taxis: HashSet<String>,
    /// Vehicles and persons to subscribe in the next step's message.
    pending_vehicles: Vec<String>,
    pending_persons: Vec<String>,
    batch: Batch,
    taxi_vars: [VarRequest; 5],
}

impl TraciSimulation {
    /// Starts SUMO with `cfg` and sets up the subscriptions.
    pub fn launch(cfg: &SumoConfig, opts: ObserveOptions) -> Result<Self, SimError> {
        Self::new(Client::launch(cfg)?, opts)
    }

    /// Uses an open connection (before the first step, or at any time: vehicles
    /// already driving are subscribed in the next step).
    pub fn new(mut client: Client, opts: ObserveOptions) -> Result<Self, SimError> {
        let sim_vars: Vec<VarRequest> = SIM_VARS.iter().map(|&v| v.into()).collect();
        let mut b = Batch::new();
        let sub = b.subscribe(
            CMD_SUBSCRIBE_SIM_VARIABLE,
            "",
            &sim_vars,
            0.0,
            INVALID_DOUBLE_VALUE,
        );
        let vehicles = b.vehicle_ids();
        let persons = b.person_ids();
        let time = b.sim_time();
        let mut r = client.execute(&mut b)?;
        r.take(sub)?;
        let pending_vehicles = r.take(vehicles)?;
        let pending_persons = if opts.persons {
            r.take(persons)?
        } else {
            Vec::new()
        };
        let obs = Observation {
            time: r.take(time)?,
            ..Observation::default()
        };
        Ok(TraciSimulation {
            client,
            opts,
            obs,
            taxis: HashSet::new(),
            pending_vehicles,
            pending_persons,
            batch: Batch::new(),
            taxi_vars: taxi_vars(),
        })
    }

    /// The connection, for commands the trait does not cover.
    pub fn client(&mut self) -> &mut Client {
        &mut self.client
    }

    fn read_step(
        &mut self,
        subs: Vec<SubscriptionResult>,
        reservations: Vec<Reservation>,
    ) -> Result<(), SimError> {
        let obs = &mut self.obs;
        obs.taxis.clear();
        obs.persons.clear();
        obs.reservations = reservations;
        for s in subs {
            let SubscriptionBody::Variable(vars) = s.body else {
                continue;
            };
            match s.response {
                r if r == CMD_SUBSCRIBE_SIM_VARIABLE + RESPONSE_OFFSET => {
                    for v in vars {
                        let Ok(value) = v.value else { continue };
                        match (v.var, value) {
                            (VAR_TIME, Value::Double(t)) => obs.time = t,
                            (VAR_DEPARTED_VEHICLES_IDS, Value::StrList(l)) => {
                                obs.departed_vehicles = l
                            }
                            (VAR_ARRIVED_VEHICLES_IDS, Value::StrList(l)) => {
                                obs.arrived_vehicles = l
                            }
                            (VAR_DEPARTED_PERSONS_IDS, Value::StrList(l)) => {
                                obs.departed_persons = l
                            }
                            (VAR_ARRIVED_PERSONS_IDS, Value::StrList(l)) => obs.arrived_persons = l,
                            (var, value) => {
                                return Err(SimError::Traci(TraciError::protocol(
                                    "simulation subscription values",
                                    format!("variable 0x{var:02x} = {}", value.kind()),
                                )))
                            }
                        }
                    }
                }
                r if r == CMD_SUBSCRIBE_VEHICLE_VARIABLE + RESPONSE_OFFSET => {
                    obs.taxis.push(taxi_from(s.object, vars)?);
                }
                r if r == CMD_SUBSCRIBE_PERSON_VARIABLE + RESPONSE_OFFSET => {
                    obs.persons.push(person_from(s.object, vars)?);
                }
                _ => {}
            }
        }
        for a in &obs.arrived_vehicles {
            self.taxis.remove(a);
        }
        self.pending_vehicles
            .extend(obs.departed_vehicles.iter().cloned());
        if self.opts.persons {
            self.pending_persons
                .extend(obs.departed_persons.iter().cloned());
        }
        Ok(())
    }
}

fn garbled(what: &str, detail: impl std::fmt::Display) -> SimError {
    SimError::Traci(TraciError::protocol(what, detail))
}

fn taxi_from(id: String, vars: Vec<super::wire::VarResult>) -> Result<TaxiObs, SimError> {
    let mut t = TaxiObs {
        id,
        state: TaxiState::Empty,
        road: String::new(),
        lane_pos: 0.0,
        route_index: -1,
        speed: 0.0,
    };
    for v in vars {
        // A variable SUMO could not evaluate this step keeps its default.
        let Ok(value) = v.value else { continue };
        match (v.var, value) {
            (VAR_ROAD_ID, Value::Str(s)) => t.road = s,
            (VAR_LANEPOSITION, Value::Double(x)) => t.lane_pos = x,
            (VAR_ROUTE_INDEX, Value::Int(i)) => t.route_index = i,
            (VAR_SPEED, Value::Double(x)) => t.speed = x,
            (VAR_PARAMETER, Value::Str(s)) => {
                t.state = s
                    .parse()
                    .ok()
                    .and_then(TaxiState::from_bits)
                    .ok_or_else(|| garbled("a taxi state 0..3", format!("{s:?} for {}", t.id)))?
            }
            (var, value) => {
                return Err(garbled(
                    "taxi subscription values",
                    format!("variable 0x{var:02x} = {}", value.kind()),
                ))
            }
        }
    }
    Ok(t)
}

fn person_from(id: String, vars: Vec<super::wire::VarResult>) -> Result<PersonObs, SimError> {
    let mut p = PersonObs {
        id,
        road: String::new(),
        lane_pos: 0.0,
        waiting_time: 0.0,
    };
    for v in vars {
        let Ok(value) = v.value else { continue };
        match (v.var, value) {
            (VAR_ROAD_ID, Value::Str(s)) => p.road = s,
            (VAR_LANEPOSITION, Value::Double(x)) => p.lane_pos = x,
            (VAR_WAITING_TIME, Value::Double(x)) => p.waiting_time = x,
            (var, value) => {
                return Err(garbled(
                    "person subscription values",
                    format!("variable 0x{var:02x} = {}", value.kind()),
                ))
            }
        }
    }
    Ok(p)
}

/// SUMO's refusal of one command becomes a per-action error; anything else is fatal.
fn per_action(r: Result<(), TraciError>) -> Result<Result<(), SimError>, SimError> {
    match r {
        Ok(()) => Ok(Ok(())),
        Err(TraciError::Status {
            command, message, ..
        }) => Ok(Err(SimError::Refused {
            what: command,
            message,
        })),
        Err(e) => Err(e.into()),
    }
}

fn take_refusable<T: super::batch::FromReply>(
    r: &mut Replies,
    h: Handle<T>,
) -> Result<T, SimError> {
    r.take(h).map_err(|e| match e {
        TraciError::Status {
            command, message, ..
        } => SimError::Refused {
            what: command,
            message,
        },
        e => e.into(),
    })
}

impl Simulation for TraciSimulation {
    fn step(&mut self) -> Result<&Observation, SimError> {
        let mut b = std::mem::take(&mut self.batch);
        b.clear();
        let end = INVALID_DOUBLE_VALUE;
        let mut vehicle_subs = Vec::with_capacity(self.pending_vehicles.len());
        for v in &self.pending_vehicles {
            let h = b.subscribe(
                CMD_SUBSCRIBE_VEHICLE_VARIABLE,
                v,
                &self.taxi_vars,
                0.0,
                end,
            );
            vehicle_subs.push(h);
        }
        let person_vars: Vec<VarRequest> = PERSON_VARS.iter().map(|&v| v.into()).collect();
        for p in &self.pending_persons {
            b.subscribe(CMD_SUBSCRIBE_PERSON_VARIABLE, p, &person_vars, 0.0, end);
        }
        let step = b.step(0.0);
        let result = self.client.execute(&mut b);
        let mut r = match result {
            Ok(r) => r,
            Err(e) => {
                self.batch = b;
                return Err(e.into());
            }
        };
        // A refused vehicle subscription is a vehicle without a taxi device; a
        // refused person subscription a person who already left.
        let pending = std::mem::take(&mut self.pending_vehicles);
        for (v, h) in pending.into_iter().zip(vehicle_subs) {
            match r.take(h) {
                Ok(_) => {
                    self.taxis.insert(v);
                }
                Err(TraciError::Status { .. }) => {}
                Err(e) => return Err(e.into()),
            }
        }
        self.pending_persons.clear();
        let subs = r.take(step)?;
        b.clear();
        let res = b.taxi_reservations(self.opts.reservations);
        let result = self.client.execute(&mut b);
        self.batch = b;
        let reservations = result?.take(res)?;
        self.read_step(subs, reservations)?;
        Ok(&self.obs)
    }

    fn observation(&self) -> &Observation {
        &self.obs
    }

    fn apply(&mut self, actions: &[Action]) -> Result<Vec<Result<(), SimError>>, SimError> {
        if actions.is_empty() {
            return Ok(Vec::new());
        }
        let mut b = Batch::new();
        let handles: Vec<Handle<()>> = actions
            .iter()
            .map(|a| match a {
                Action::SetRoute { veh, edges } => b.set_route(veh, edges),
                Action::ChangeTarget { veh, edge } => b.change_target(veh, edge),
                Action::Resume { veh } => b.resume(veh),
                Action::SetStop { veh, stop } => {
                    let mut req = StopRequest::new(stop.edge.clone(), stop.pos, stop.duration);
                    req.lane = stop.lane;
                    if stop.parking {
                        req.flags = STOP_PARKING;
                    }
                    b.set_stop(veh, &req)
                }
                Action::DispatchTaxi { veh, reservations } => b.dispatch_taxi(veh, reservations),
                Action::RemovePerson { person } => b.remove_person(person),
            })
            .collect();
        let mut r = self.client.execute(&mut b)?;
        handles.into_iter().map(|h| per_action(r.take(h))).collect()
    }

    fn vehicle_route(&mut self, veh: &str) -> Result<Vec<String>, SimError> {
        let mut b = Batch::new();
        let h = b.vehicle_route(veh);
        let mut r = self.client.execute(&mut b)?;
        take_refusable(&mut r, h)
    }

    fn edge_stats(&mut self, edges: &[String]) -> Result<Vec<EdgeStats>, SimError> {
        let mut b = Batch::new();
        let handles: Vec<_> = edges
            .iter()
            .map(|e| {
                (
                    b.edge_vehicle_count(e),
                    b.edge_mean_speed(e),
                    b.edge_travel_time(e),
                )
            })
            .collect();
        let mut r = self.client.execute(&mut b)?;
        handles
            .into_iter()
            .map(|(n, s, t)| {
                Ok(EdgeStats {
                    vehicles: take_refusable(&mut r, n)?,
                    mean_speed: take_refusable(&mut r, s)?,
                    travel_time: take_refusable(&mut r, t)?,
                })
            })
            .collect()
    }

    fn time(&self) -> f64 {
        self.obs.time
    }

    fn close(self) -> Result<(), SimError> {
        Ok(self.client.close()?)
    }
}
