//! [`Simulation`] over TraCI: two messages per step, sent back to back
//! ([`Client::execute_pipelined`]), kept cheap by subscriptions.
//!
//! The first message subscribes the taxis that departed in the previous step (and
//! the persons, if asked), then steps; its reply carries the simulation's time and
//! departed/arrived lists (a simulation variable subscription) and every subscribed
//! taxi's road and lane position (plus route index and speed unless turned off).
//! The second message reads the waiting reservations and the pick-up and occupied
//! taxi lists (getTaxiFleet with a state flag), from which each taxi's state comes,
//! and the whole fleet, whose new members get subscribed (which tells taxis from
//! other traffic). It cannot ride in the first: SUMO runs a step after the other
//! commands of its message (see [`super::batch`]), and drops person-domain
//! subscriptions on the empty id. A taxi shows up in [`Observation::taxis`] from the step after its
//! departure; subscriptions end by themselves on arrival.
//!
//! Measured (docs/BENCHMARKS.md, "TraCI client"): SUMO's cost per subscribed variable dominates
//! the client's, so the taxi state is not a per-taxi `device.taxi.state`
//! subscription but the two fleet lists, one domain-wide query each.

use std::collections::HashSet;

use super::batch::{Batch, Handle, Replies};
use super::client::Client;
use super::commands::StopRequest;
use super::constants::*;
use super::error::TraciError;
use super::types::{FleetFilter, TaxiState};
use super::wire::{SubscriptionBody, SubscriptionResult, Value, VarRequest, VarResult};
use crate::backend::observe::{self, Reading, Var, VarReading, PERSON_VARS, SIM_VARS};
use crate::backend::{
    Action, EdgeStats, Observation, ObserveOptions, Reservation, SimError, Simulation, SumoConfig,
};

impl From<TraciError> for SimError {
    fn from(e: TraciError) -> SimError {
        SimError::failed(e)
    }
}

/// SUMO driven over TraCI.
#[derive(Debug)]
pub struct TraciSimulation {
    client: Client,
    opts: ObserveOptions,
    obs: Observation,
    /// Taxis with a live subscription.
    taxis: HashSet<String>,
    /// Taxis and persons to subscribe in the next step's message.
    pending_taxis: Vec<String>,
    pending_persons: Vec<String>,
    batch: Batch,
    after: Batch,
    taxi_vars: Vec<VarRequest>,
    /// The same variables, for reading them back.
    taxi_specs: Vec<Var>,
    person_vars: Vec<VarRequest>,
}

impl TraciSimulation {
    /// Starts SUMO with `cfg` and sets up the subscriptions.
    pub fn launch(cfg: &SumoConfig, opts: ObserveOptions) -> Result<Self, SimError> {
        Self::new(Client::launch(cfg)?, opts)
    }

    /// Uses an open connection (before the first step, or at any time: taxis and
    /// persons already there are subscribed in the next step).
    pub fn new(mut client: Client, opts: ObserveOptions) -> Result<Self, SimError> {
        let sim_vars: Vec<VarRequest> = SIM_VARS.iter().map(|v| v.id.into()).collect();
        let mut b = Batch::new();
        let sub = b.subscribe(
            CMD_SUBSCRIBE_SIM_VARIABLE,
            "",
            &sim_vars,
            0.0,
            INVALID_DOUBLE_VALUE,
        );
        let fleet = b.taxi_fleet(FleetFilter::All);
        let persons = b.person_ids();
        let time = b.sim_time();
        let mut r = client.execute(&mut b)?;
        r.take(sub)?;
        let pending_taxis = r.take(fleet)?;
        let pending_persons = if opts.persons {
            r.take(persons)?
        } else {
            Vec::new()
        };
        let obs = Observation {
            time: r.take(time)?,
            ..Observation::default()
        };
        let taxi_specs = observe::taxi_vars(&opts);
        let taxi_vars = taxi_specs.iter().map(|v| v.id.into()).collect();
        Ok(TraciSimulation {
            client,
            opts,
            obs,
            taxis: HashSet::new(),
            pending_taxis,
            pending_persons,
            batch: Batch::new(),
            after: Batch::new(),
            taxi_vars,
            taxi_specs,
            person_vars: PERSON_VARS.iter().map(|v| v.id.into()).collect(),
        })
    }

    /// The connection, for commands the trait does not cover.
    pub fn client(&mut self) -> &mut Client {
        &mut self.client
    }

    /// Fills the observation from the step's subscription results.
    fn read_step(&mut self, subs: Vec<SubscriptionResult>) -> Result<(), SimError> {
        read_subscriptions(&mut self.obs, subs, &self.taxi_specs)?;
        let obs = &self.obs;
        for a in &obs.arrived_vehicles {
            self.taxis.remove(a);
        }
        if self.opts.persons {
            self.pending_persons
                .extend(obs.departed_persons.iter().cloned());
        }
        Ok(())
    }

    /// The second message's results: reservations, taxi states, new taxis.
    fn read_after_step(&mut self, r: &mut Replies, h: &AfterStep) -> Result<(), SimError> {
        self.obs.reservations = match h.reservations {
            Some(h) => r.take(h)?,
            None => Vec::new(),
        };
        let pickup = r.take(h.pickup)?;
        let occupied = r.take(h.occupied)?;
        self.pending_taxis
            .extend(observe::new_taxis(r.take(h.fleet)?, &self.taxis));
        observe::set_fleet_states(&mut self.obs.taxis, &pickup, &occupied);
        Ok(())
    }
}

/// The handles of the message sent right behind the step.
struct AfterStep {
    reservations: Option<Handle<Vec<Reservation>>>,
    pickup: Handle<Vec<String>>,
    occupied: Handle<Vec<String>>,
    fleet: Handle<Vec<String>>,
}

/// A wire value as a backend-neutral reading; other types are garbled.
fn reading(v: Value, what: &str) -> Result<Reading, SimError> {
    Ok(match v {
        Value::Str(s) => Reading::Str(s),
        Value::Double(x) => Reading::Double(x),
        Value::Int(i) => Reading::Int(i),
        Value::StrList(l) => Reading::StrList(l),
        other => {
            return Err(SimError::garbled(
                format!("{what} subscription values"),
                format!("a {}", other.kind()),
            ))
        }
    })
}

/// The step's subscription results into `obs`: the simulation's variables, every
/// subscribed taxi's and person's. A result nobody subscribed to, a value SUMO
/// could not evaluate or one left out is an error, never a default.
fn read_subscriptions(
    obs: &mut Observation,
    subs: Vec<SubscriptionResult>,
    taxi_specs: &[Var],
) -> Result<(), SimError> {
    obs.taxis.clear();
    obs.persons.clear();
    for s in subs {
        let SubscriptionBody::Variable(vars) = s.body else {
            return Err(SimError::garbled(
                "subscription results",
                format!("a context subscription result for {:?}", s.object),
            ));
        };
        let vars = readings(vars)?;
        match s.response {
            r if r == CMD_SUBSCRIBE_SIM_VARIABLE + RESPONSE_OFFSET => {
                observe::fill(obs, "the simulation", vars, &SIM_VARS, observe::set_sim_var)?;
            }
            r if r == CMD_SUBSCRIBE_VEHICLE_VARIABLE + RESPONSE_OFFSET => {
                let what = format!("taxi {}", s.object);
                let mut t = observe::unread_taxi(s.object);
                observe::fill(&mut t, &what, vars, taxi_specs, observe::set_taxi_var)?;
                obs.taxis.push(t);
            }
            r if r == CMD_SUBSCRIBE_PERSON_VARIABLE + RESPONSE_OFFSET => {
                let what = format!("person {}", s.object);
                let mut p = observe::unread_person(s.object);
                observe::fill(&mut p, &what, vars, &PERSON_VARS, observe::set_person_var)?;
                obs.persons.push(p);
            }
            other => {
                return Err(SimError::garbled(
                    "subscription results",
                    format!("response 0x{other:02x} to a subscription never made"),
                ))
            }
        }
    }
    Ok(())
}

/// One object's subscription values as readings: SUMO's error for a variable it
/// could not evaluate stays an error (for [`observe::fill`] to report).
fn readings(vars: Vec<VarResult>) -> Result<Vec<VarReading>, SimError> {
    vars.into_iter()
        .map(|v| {
            let r = match v.value {
                Ok(value) => Ok(reading(value, "subscription")?),
                Err(e) => Err(e),
            };
            Ok((v.var, r))
        })
        .collect()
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

impl TraciSimulation {
    fn step_with(&mut self, b: &mut Batch, after: &mut Batch) -> Result<(), SimError> {
        b.clear();
        let end = INVALID_DOUBLE_VALUE;
        let taxis = std::mem::take(&mut self.pending_taxis);
        let handles: Vec<_> = taxis
            .iter()
            .map(|t| b.subscribe(CMD_SUBSCRIBE_VEHICLE_VARIABLE, t, &self.taxi_vars, 0.0, end))
            .collect();
        for p in self.pending_persons.drain(..) {
            b.subscribe(
                CMD_SUBSCRIBE_PERSON_VARIABLE,
                &p,
                &self.person_vars,
                0.0,
                end,
            );
        }
        let step = b.step(0.0);
        // Sent right behind the step, answered after it: the state after the step.
        after.clear();
        let h = AfterStep {
            reservations: self.opts.reservations.map(|f| after.taxi_reservations(f)),
            pickup: after.taxi_fleet(FleetFilter::State(TaxiState::Pickup)),
            occupied: after.taxi_fleet(FleetFilter::State(TaxiState::Occupied)),
            fleet: after.taxi_fleet(FleetFilter::All),
        };
        let mut replies = self.client.execute_pipelined(&mut [b, after])?;
        let (Some(mut r2), Some(mut r)) = (replies.pop(), replies.pop()) else {
            return Err(SimError::garbled("two replies", "fewer"));
        };
        for (t, h) in taxis.into_iter().zip(handles) {
            match r.take(h) {
                Ok(_) => {
                    self.taxis.insert(t);
                }
                // Arrived already (a taxi that ends within a step).
                Err(TraciError::Status { .. }) => {}
                Err(e) => return Err(e.into()),
            }
        }
        let subs = r.take(step)?;
        self.read_step(subs)?;
        self.read_after_step(&mut r2, &h)
    }
}

impl Simulation for TraciSimulation {
    fn step(&mut self) -> Result<&Observation, SimError> {
        let mut b = std::mem::take(&mut self.batch);
        let mut after = std::mem::take(&mut self.after);
        let result = self.step_with(&mut b, &mut after);
        self.batch = b;
        self.after = after;
        result?;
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

    fn vehicle_parameter(&mut self, veh: &str, key: &str) -> Result<String, SimError> {
        let mut b = Batch::new();
        let h = b.vehicle_parameter(veh, key);
        let mut r = self.client.execute(&mut b)?;
        take_refusable(&mut r, h)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn var(var: u8, value: Value) -> VarResult {
        VarResult {
            var,
            value: Ok(value),
        }
    }

    fn taxi(id: &str, vars: Vec<VarResult>) -> SubscriptionResult {
        SubscriptionResult {
            response: CMD_SUBSCRIBE_VEHICLE_VARIABLE + RESPONSE_OFFSET,
            object: id.into(),
            body: SubscriptionBody::Variable(vars),
        }
    }

    fn taxi_vars() -> Vec<VarResult> {
        vec![
            var(VAR_ROAD_ID, Value::Str("A0A1".into())),
            var(VAR_LANEPOSITION, Value::Double(5.0)),
            var(VAR_ROUTE_INDEX, Value::Int(0)),
            var(VAR_SPEED, Value::Double(1.0)),
            var(VAR_DISTANCE, Value::Double(2.0)),
        ]
    }

    fn specs() -> Vec<Var> {
        observe::taxi_vars(&ObserveOptions::default())
    }

    #[test]
    fn taxis_are_read_in_full() {
        let mut obs = Observation::default();
        read_subscriptions(&mut obs, vec![taxi("t0", taxi_vars())], &specs()).unwrap();
        assert_eq!(obs.taxis.len(), 1);
        assert_eq!(
            (obs.taxis[0].road.as_str(), obs.taxis[0].distance),
            ("A0A1", 2.0)
        );
    }

    #[test]
    fn a_variable_sumo_could_not_evaluate_is_an_error_not_a_default() {
        let mut vars = taxi_vars();
        vars[0].value = Err("vehicle not found".into());
        let e = read_subscriptions(
            &mut Observation::default(),
            vec![taxi("t0", vars)],
            &specs(),
        )
        .unwrap_err();
        assert!(
            matches!(&e, SimError::Unevaluated { object, var: "road", .. } if object == "taxi t0"),
            "{e}"
        );
    }

    #[test]
    fn a_result_nobody_subscribed_to_is_an_error() {
        let mut odd = taxi("e0", taxi_vars());
        odd.response = 0xea;
        let e = read_subscriptions(&mut Observation::default(), vec![odd], &specs()).unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
        let context = SubscriptionResult {
            response: 0x94,
            object: "t0".into(),
            body: SubscriptionBody::Context {
                domain: 0xa4,
                objects: Vec::new(),
            },
        };
        let e =
            read_subscriptions(&mut Observation::default(), vec![context], &specs()).unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
    }
}
