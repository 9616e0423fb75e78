//! [`Simulation`] over TraCI, kept cheap by asking SUMO for little
//! ([`crate::backend::observe`] says what each taxi needs read when).
//!
//! Each step sends two messages back to back ([`Client::execute_pipelined`]). The
//! first subscribes the taxis that departed in the previous step, makes or drops
//! the subscriptions whose need changed (under [`Detail::AsNeeded`]: idle taxis
//! only), then steps; its reply carries the simulation's time, departed, arrived
//! and teleporting lists (a simulation variable subscription) and every subscribed
//! taxi's variables, read in place without copying ([`wire::step_refs`]). The
//! second reads the reservations asked for and the pick-up and occupied fleet lists
//! (getTaxiFleet with a state flag), from which each taxi's state comes. It cannot
//! ride in the first: SUMO runs a step after the other commands of its message
//! (see [`sumo_traci::batch`]), and drops person-domain subscriptions on the empty id.
//! A third message follows only when needed: the taxis to read in full (a state
//! changed, a teleport began or ended, first seen) and, after a step with
//! departures, the whole fleet, whose new members get subscribed (which tells taxis
//! from other traffic). A taxi shows up in [`Observation::taxis`] from the step
//! after its departure, in the order first subscribed; it leaves on arrival.
//!
//! Measured (docs/BENCHMARKS.md, "TraCI client" and "The co-simulation"): SUMO's
//! cost per subscribed variable and taxi dominates the client's, so the taxi
//! state is not a per-taxi `device.taxi.state` subscription but the two fleet
//! lists, one domain-wide query each, and a busy taxi is not subscribed at all.

use crate::backend::observe::{
    self, Reading, Roster, VarReading, PERSON_VARS, SIM_VARS, TAXI_VARS,
};
use crate::backend::{
    Action, EdgeStats, Observation, ObserveOptions, Readings, Reservation, SimError, Simulation,
    SumoConfig, TaxiObs,
};
use sumo_traci::batch::{Batch, Handle, RawStep, RawValue, Replies};
use sumo_traci::client::Client;
use sumo_traci::commands::StopRequest;
use sumo_traci::constants::*;
use sumo_traci::types::{FleetFilter, TaxiState};
use sumo_traci::wire::{self, SubscriptionRef, Value, ValueRef, VarRef, VarRequest};
use sumo_traci::TraciError;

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
    /// The observed taxis: slots in `obs.taxis`, subscriptions, last states.
    roster: Roster,
    /// Taxis and persons to subscribe in the next step's message.
    pending_taxis: Vec<String>,
    pending_persons: Vec<String>,
    batch: Batch,
    after: Batch,
    third: Batch,
    /// What a subscribed taxi gets, as requests.
    taxi_vars: Vec<VarRequest>,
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
        let taxi_vars = opts
            .detail
            .subscribed_vars()
            .iter()
            .map(|v| v.id.into())
            .collect();
        Ok(TraciSimulation {
            client,
            opts,
            obs,
            roster: Roster::new(opts.detail),
            pending_taxis,
            pending_persons,
            batch: Batch::new(),
            after: Batch::new(),
            third: Batch::new(),
            taxi_vars,
            person_vars: PERSON_VARS.iter().map(|v| v.id.into()).collect(),
        })
    }

    /// The connection, for commands the trait does not cover.
    pub fn client(&mut self) -> &mut Client {
        &mut self.client
    }
}

/// The handles of the message sent right behind the step.
struct AfterStep {
    reservations: Option<Handle<Vec<Reservation>>>,
    pickup: Handle<RawValue>,
    occupied: Handle<RawValue>,
}

/// The gets of a full read of one taxi, in [`TAXI_VARS`] order.
type FullRead = [Handle<Value>; TAXI_VARS.len()];

fn queue_full_read(b: &mut Batch, id: &str) -> FullRead {
    TAXI_VARS.map(|v| b.get(CMD_GET_VEHICLE_VARIABLE, v.id, id, None))
}

/// A full read's replies into `t`; SUMO's error for one of them is
/// [`SimError::Unevaluated`].
fn take_full_read(r: &mut Replies, h: FullRead, t: &mut TaxiObs) -> Result<(), SimError> {
    let values = h
        .into_iter()
        .map(|h| match r.take(h) {
            Ok(v) => Ok(Ok(v)),
            Err(TraciError::Status { message, .. }) => Ok(Err(message)),
            Err(e) => Err(SimError::from(e)),
        })
        .collect::<Result<Vec<Result<Value, String>>, SimError>>()?;
    let id = t.id.clone();
    let readings = TAXI_VARS.iter().zip(values.iter()).map(|(spec, v)| {
        Ok((
            spec.id,
            match v {
                Ok(v) => Ok(value_reading(v, "taxi")?),
                Err(m) => Err(m.clone()),
            },
        ))
    });
    observe::fill(
        t,
        || format!("taxi {id}"),
        readings,
        &TAXI_VARS,
        observe::set_taxi_var,
    )?;
    t.read = Readings::All;
    Ok(())
}

/// A decoded value as a reading; other types are garbled.
fn value_reading<'a>(v: &'a Value, what: &str) -> Result<Reading<'a>, SimError> {
    Ok(match v {
        Value::Str(s) => Reading::Str(s),
        Value::Double(x) => Reading::Double(*x),
        Value::Int(i) => Reading::Int(*i),
        Value::StrList(l) => Reading::StrList(l.clone()),
        other => {
            return Err(SimError::garbled(
                format!("{what} values"),
                format!("a {}", other.kind()),
            ))
        }
    })
}

/// A variable seen in place as a reading: strings stay borrowed; SUMO's error for
/// a variable it could not evaluate stays an error (for [`observe::fill`]).
fn var_reading<'a>(
    v: Result<VarRef<'a>, wire::WireError>,
    what: &str,
) -> Result<VarReading<'a>, SimError> {
    let v = v.map_err(|e| TraciError::wire(what, e))?;
    let r = match v.value {
        Ok(ValueRef::Str(s)) => Ok(Reading::Str(s)),
        Ok(ValueRef::Double(x)) => Ok(Reading::Double(x)),
        Ok(ValueRef::Int(i)) => Ok(Reading::Int(i)),
        Ok(ValueRef::StrList(l)) => Ok(Reading::StrList(l.to_vec())),
        Ok(ValueRef::Other(other)) => {
            return Err(SimError::garbled(
                format!("{what} subscription values"),
                format!("a {}", other.kind()),
            ))
        }
        Err(message) => Err(message.to_string()),
    };
    Ok((v.var, r))
}

/// The step's subscription results into `obs`: the simulation's variables, every
/// subscribed taxi's (into its slot) and person's. A result nobody subscribed to,
/// a value SUMO could not evaluate or one left out is an error, never a default.
fn read_subscriptions(
    obs: &mut Observation,
    roster: &Roster,
    step: &RawStep,
) -> Result<(), SimError> {
    obs.persons.clear();
    let what = "the step's subscription results";
    let detail = roster.detail();
    let results = wire::step_refs(&step.0).map_err(|e| TraciError::wire(what, e))?;
    let mut next = 0;
    for s in results {
        let s: SubscriptionRef = s.map_err(|e| TraciError::wire(what, e))?;
        if s.context.is_some() {
            return Err(SimError::garbled(
                "subscription results",
                format!("a context subscription result for {:?}", s.object),
            ));
        }
        let object = s.object;
        match s.response {
            r if r == CMD_SUBSCRIBE_SIM_VARIABLE + RESPONSE_OFFSET => {
                let vars = s.vars().map(|v| var_reading(v, "simulation"));
                observe::fill(
                    obs,
                    || "the simulation".into(),
                    vars,
                    &SIM_VARS,
                    observe::set_sim_var,
                )?;
            }
            r if r == CMD_SUBSCRIBE_VEHICLE_VARIABLE + RESPONSE_OFFSET => {
                let Some(k) = roster.slot_from(&obs.taxis, object, &mut next) else {
                    return Err(SimError::garbled(
                        "subscription results",
                        format!("values of vehicle {object:?}, never subscribed"),
                    ));
                };
                let vars = s.vars().map(|v| var_reading(v, "taxi"));
                let t = &mut obs.taxis[k];
                observe::fill(
                    t,
                    || format!("taxi {object}"),
                    vars,
                    detail.subscribed_vars(),
                    observe::set_taxi_var,
                )?;
                t.read = detail.subscribed_readings();
            }
            r if r == CMD_SUBSCRIBE_PERSON_VARIABLE + RESPONSE_OFFSET => {
                let mut p = observe::unread_person(object.to_string());
                let vars = s.vars().map(|v| var_reading(v, "person"));
                observe::fill(
                    &mut p,
                    || format!("person {object}"),
                    vars,
                    &PERSON_VARS,
                    observe::set_person_var,
                )?;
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

fn take_refusable<T: sumo_traci::batch::FromReply>(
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

/// A fleet list taken raw, as names in place.
fn fleet_list<'r>(r: &'r RawValue) -> Result<impl Iterator<Item = &'r str> + 'r, SimError> {
    Ok(r.str_list()?.iter())
}

impl TraciSimulation {
    fn step_with(&mut self, b: &mut Batch, after: &mut Batch) -> Result<(), SimError> {
        b.clear();
        let end = INVALID_DOUBLE_VALUE;
        let taxis = std::mem::take(&mut self.pending_taxis);
        let new: Vec<_> = taxis
            .iter()
            .map(|t| b.subscribe(CMD_SUBSCRIBE_VEHICLE_VARIABLE, t, &self.taxi_vars, 0.0, end))
            .collect();
        let changes: Vec<(usize, bool)> =
            self.roster.subscription_changes(&self.obs.taxis).collect();
        let changed: Vec<_> = changes
            .iter()
            .map(|&(k, on)| {
                let vars: &[VarRequest] = if on { &self.taxi_vars } else { &[] };
                let id = &self.obs.taxis[k].id;
                b.subscribe(CMD_SUBSCRIBE_VEHICLE_VARIABLE, id, vars, 0.0, end)
            })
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
        let step = b.step_raw(0.0);
        // Sent right behind the step, answered after it: the state after the step.
        after.clear();
        let fleet = |after: &mut Batch, f: FleetFilter| {
            let param = Value::Int(f.flag());
            after.get_raw(CMD_GET_VEHICLE_VARIABLE, VAR_TAXI_FLEET, "", Some(&param))
        };
        let h = AfterStep {
            reservations: self.opts.reservations.map(|f| after.taxi_reservations(f)),
            pickup: fleet(after, FleetFilter::State(TaxiState::Pickup)),
            occupied: fleet(after, FleetFilter::State(TaxiState::Occupied)),
        };
        let mut replies = self.client.execute_pipelined(&mut [b, after])?;
        let (Some(mut r2), Some(mut r)) = (replies.pop(), replies.pop()) else {
            return Err(SimError::garbled("two replies", "fewer"));
        };
        self.roster.begin_step(&mut self.obs.taxis);
        for (t, h) in taxis.into_iter().zip(new) {
            match r.take(h) {
                Ok(_) => self.roster.add(&mut self.obs.taxis, t),
                // Arrived already (a taxi that ends within a step).
                Err(TraciError::Status { .. }) => {}
                Err(e) => return Err(e.into()),
            }
        }
        for ((k, on), h) in changes.into_iter().zip(changed) {
            match r.take(h) {
                Ok(_) => self.roster.set_subscribed(k, on),
                // Gone (its arrival is in this step's list) or never there.
                Err(TraciError::Status { .. }) => self.roster.set_subscribed(k, false),
                Err(e) => return Err(e.into()),
            }
        }
        let raw = r.take(step)?;
        read_subscriptions(&mut self.obs, &self.roster, &raw)?;
        self.roster
            .drop_gone(&mut self.obs.taxis, &self.obs.arrived_vehicles);
        if self.opts.persons {
            self.pending_persons
                .extend(self.obs.departed_persons.iter().cloned());
        }
        self.obs.reservations = match h.reservations {
            Some(h) => r2.take(h)?,
            None => Vec::new(),
        };
        let (pickup, occupied) = (r2.take(h.pickup)?, r2.take(h.occupied)?);
        self.roster.set_states(
            &mut self.obs.taxis,
            fleet_list(&pickup)?,
            fleet_list(&occupied)?,
        );
        self.read_changed()?;
        self.roster.end_step(&self.obs.taxis);
        Ok(())
    }

    /// The third message, when there is something for it: the taxis to read in full,
    /// and after departures the whole fleet (whose new members are subscribed next).
    fn read_changed(&mut self) -> Result<(), SimError> {
        let slots = self.roster.to_read(&self.obs);
        let departures = !self.obs.departed_vehicles.is_empty();
        if slots.is_empty() && !departures {
            return Ok(());
        }
        let mut b = std::mem::take(&mut self.third);
        b.clear();
        let fleet = departures.then(|| {
            let all = Value::Int(FleetFilter::All.flag());
            b.get_raw(CMD_GET_VEHICLE_VARIABLE, VAR_TAXI_FLEET, "", Some(&all))
        });
        let reads: Vec<FullRead> = slots
            .iter()
            .map(|&k| queue_full_read(&mut b, &self.obs.taxis[k].id))
            .collect();
        let replies = self.client.execute(&mut b);
        self.third = b;
        let mut r = replies?;
        if let Some(h) = fleet {
            let all = r.take(h)?;
            observe::new_taxis(fleet_list(&all)?, &self.roster, &mut self.pending_taxis);
        }
        for (k, h) in slots.into_iter().zip(reads) {
            take_full_read(&mut r, h, &mut self.obs.taxis[k])?;
        }
        Ok(())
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

    fn read_taxis(&mut self, ids: &[&str]) -> Result<Vec<TaxiObs>, SimError> {
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        let slots = ids
            .iter()
            .map(|id| {
                self.roster.slot(id).ok_or_else(|| {
                    SimError::garbled("read_taxis", format!("taxi {id:?} is not observed"))
                })
            })
            .collect::<Result<Vec<usize>, SimError>>()?;
        let mut b = Batch::new();
        let reads: Vec<FullRead> = ids.iter().map(|id| queue_full_read(&mut b, id)).collect();
        let mut r = self.client.execute(&mut b)?;
        for (&k, h) in slots.iter().zip(reads) {
            take_full_read(&mut r, h, &mut self.obs.taxis[k])?;
        }
        Ok(slots.iter().map(|&k| self.obs.taxis[k].clone()).collect())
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

    fn vehicle_routes(
        &mut self,
        vehs: &[&str],
    ) -> Result<Vec<Result<Vec<String>, SimError>>, SimError> {
        if vehs.is_empty() {
            return Ok(Vec::new());
        }
        let mut b = Batch::new();
        let handles: Vec<_> = vehs.iter().map(|v| b.vehicle_route(v)).collect();
        let mut r = self.client.execute(&mut b)?;
        handles
            .into_iter()
            .map(|h| match take_refusable(&mut r, h) {
                Err(e @ SimError::Refused { .. }) => Ok(Err(e)),
                other => other.map(Ok),
            })
            .collect()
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

    fn software(&self) -> String {
        self.client.version().software.clone()
    }

    fn close(self) -> Result<(), SimError> {
        Ok(self.client.close()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::Detail;

    /// A step payload of these subscription results: (response, object, variables
    /// with a value or SUMO's error).
    /// A variable's value or SUMO's error.
    type Var = (u8, Result<Value, &'static str>);

    fn step_bytes(results: &[(u8, &str, Vec<Var>)]) -> RawStep {
        let mut b = Vec::new();
        wire::put_i32(&mut b, results.len() as i32);
        for (response, object, vars) in results {
            let mut payload = Vec::new();
            wire::put_string(&mut payload, object);
            payload.push(vars.len() as u8);
            for (var, v) in vars {
                payload.push(*var);
                match v {
                    Ok(v) => {
                        payload.push(RTYPE_OK);
                        v.encode(&mut payload);
                    }
                    Err(m) => {
                        payload.push(RTYPE_ERR);
                        wire::put_typed_string(&mut payload, m);
                    }
                }
            }
            wire::put_command(&mut b, *response, |c| c.extend_from_slice(&payload));
        }
        RawStep(b)
    }

    const TAXI: u8 = CMD_SUBSCRIBE_VEHICLE_VARIABLE + RESPONSE_OFFSET;

    fn idle_vars() -> Vec<Var> {
        vec![
            (VAR_ROAD_ID, Ok(Value::Str("A0A1".into()))),
            (VAR_ROUTE_INDEX, Ok(Value::Int(3))),
            (VAR_SPEED, Ok(Value::Double(2.5))),
        ]
    }

    fn observed(ids: &[&str]) -> (Observation, Roster) {
        let mut obs = Observation::default();
        let mut roster = Roster::new(Detail::AsNeeded);
        for id in ids {
            roster.add(&mut obs.taxis, id.to_string());
        }
        (obs, roster)
    }

    #[test]
    fn a_subscribed_taxi_is_read_into_its_slot_in_place() {
        let (mut obs, roster) = observed(&["t0", "t1"]);
        obs.taxis[1].road = "B0B1 with room".into();
        let cap = obs.taxis[1].road.capacity();
        let step = step_bytes(&[(TAXI, "t1", idle_vars())]);
        read_subscriptions(&mut obs, &roster, &step).unwrap();
        let t = &obs.taxis[1];
        assert_eq!(
            (t.road.as_str(), t.route_index, t.read),
            ("A0A1", 3, Readings::Where)
        );
        assert_eq!(t.road.capacity(), cap, "the road's buffer is reused");
        assert_eq!(obs.taxis[0].read, Readings::StateOnly);
    }

    #[test]
    fn a_variable_sumo_could_not_evaluate_is_an_error_not_a_default() {
        let (mut obs, roster) = observed(&["t0"]);
        let mut vars = idle_vars();
        vars[0].1 = Err("vehicle not found");
        let e =
            read_subscriptions(&mut obs, &roster, &step_bytes(&[(TAXI, "t0", vars)])).unwrap_err();
        assert!(
            matches!(&e, SimError::Unevaluated { object, var: "road", .. } if object == "taxi t0"),
            "{e}"
        );
    }

    #[test]
    fn a_result_nobody_subscribed_to_is_an_error() {
        let (mut obs, roster) = observed(&["t0"]);
        for step in [
            step_bytes(&[(0xea, "e0", idle_vars())]),
            step_bytes(&[(TAXI, "stranger", idle_vars())]),
        ] {
            let e = read_subscriptions(&mut obs, &roster, &step).unwrap_err();
            assert!(matches!(e, SimError::Garbled { .. }), "{e}");
        }
        // A context subscription result.
        let mut b = Vec::new();
        wire::put_i32(&mut b, 1);
        wire::put_command(&mut b, 0x94, |c| {
            wire::put_string(c, "t0");
            c.push(0xa4);
            c.push(1);
            wire::put_i32(c, 0);
        });
        let e = read_subscriptions(&mut obs, &roster, &RawStep(b)).unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
    }
}
