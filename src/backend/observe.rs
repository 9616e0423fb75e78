//! What each step observes, shared by both backends: the options, the variables
//! subscribed, what each variable's value becomes in an [`Observation`], how taxi
//! states come from SUMO's fleet lists, and which taxis need what read when
//! ([`Roster`]). A backend only fetches values and hands them here as
//! [`Reading`]s, so both fill observations the same way.
//!
//! Under [`Detail::AsNeeded`] (what the co-simulation uses) SUMO is asked for
//! little: SUMO's cost per subscribed variable and taxi dominates a run
//! (docs/BENCHMARKS.md), so only an idle taxi is subscribed, to its road, route
//! index and speed (what en-route matching, the path-ending check and the idle
//! sampler read every step); a busy taxi is not subscribed at all, its state
//! coming from the fleet lists. A taxi is read in full (also lane position and
//! odometer) in the step its state
//! changes, it begins or ends a teleport, or it is first seen, and whenever the
//! controller asks ([`crate::backend::Simulation::read_taxis`]).

use super::ids::*;
use super::types::{Observation, PersonObs, Readings, TaxiObs, TaxiState};
use super::SimError;
use crate::idmap::IdMap;

/// How much of every taxi is read each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detail {
    /// Every taxi's road, lane position, route index, speed and odometer, every
    /// step (five subscribed variables per taxi).
    #[default]
    EveryStep,
    /// Idle taxis' road, route index and speed every step; the rest as the
    /// module says.
    AsNeeded,
}

/// What each step observes.
#[derive(Debug, Clone, Copy)]
pub struct ObserveOptions {
    /// Which reservations [`Observation::reservations`] holds; `None` reads none
    /// (SUMO hands them to a client only under its `traci` dispatcher).
    pub reservations: Option<ReservationFilter>,
    /// Also subscribe every person (road, lane position, waiting time).
    pub persons: bool,
    /// How much of each taxi is read every step.
    pub detail: Detail,
}

impl Default for ObserveOptions {
    fn default() -> Self {
        ObserveOptions {
            reservations: Some(ReservationFilter::WAITING),
            persons: false,
            detail: Detail::EveryStep,
        }
    }
}

pub use sumo_traci::types::ReservationFilter;

/// The type SUMO gives a variable's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    Str,
    Double,
    Int,
    StrList,
}

/// One subscribed variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Var {
    pub id: u8,
    pub kind: ValueKind,
    /// For messages.
    pub name: &'static str,
}

const fn var(id: u8, kind: ValueKind, name: &'static str) -> Var {
    Var { id, kind, name }
}

/// The simulation's variables read every step.
pub const SIM_VARS: [Var; 7] = [
    var(VAR_TIME, ValueKind::Double, "time"),
    var(
        VAR_DEPARTED_VEHICLES_IDS,
        ValueKind::StrList,
        "departed vehicles",
    ),
    var(
        VAR_ARRIVED_VEHICLES_IDS,
        ValueKind::StrList,
        "arrived vehicles",
    ),
    var(
        VAR_DEPARTED_PERSONS_IDS,
        ValueKind::StrList,
        "departed persons",
    ),
    var(
        VAR_ARRIVED_PERSONS_IDS,
        ValueKind::StrList,
        "arrived persons",
    ),
    var(
        VAR_TELEPORT_STARTING_VEHICLES_IDS,
        ValueKind::StrList,
        "vehicles starting to teleport",
    ),
    var(
        VAR_TELEPORT_ENDING_VEHICLES_IDS,
        ValueKind::StrList,
        "vehicles ending a teleport",
    ),
];

/// Every variable of a taxi, in the order a full read asks for them.
pub const TAXI_VARS: [Var; 5] = [
    var(VAR_ROAD_ID, ValueKind::Str, "road"),
    var(VAR_LANEPOSITION, ValueKind::Double, "lane position"),
    var(VAR_ROUTE_INDEX, ValueKind::Int, "route index"),
    var(VAR_SPEED, ValueKind::Double, "speed"),
    var(VAR_DISTANCE, ValueKind::Double, "distance driven"),
];

/// Where a taxi is and how fast: an idle taxi's subscription under
/// [`Detail::AsNeeded`].
const TAXI_WHERE_VARS: [Var; 3] = [TAXI_VARS[0], TAXI_VARS[2], TAXI_VARS[3]];

/// Every person's, with [`ObserveOptions::persons`].
pub const PERSON_VARS: [Var; 3] = [
    var(VAR_ROAD_ID, ValueKind::Str, "road"),
    var(VAR_LANEPOSITION, ValueKind::Double, "lane position"),
    var(VAR_WAITING_TIME, ValueKind::Double, "waiting time"),
];

impl Detail {
    /// The variables a subscribed taxi gets.
    pub fn subscribed_vars(self) -> &'static [Var] {
        match self {
            Detail::EveryStep => &TAXI_VARS,
            Detail::AsNeeded => &TAXI_WHERE_VARS,
        }
    }

    /// What a subscribed taxi's results give.
    pub fn subscribed_readings(self) -> Readings {
        match self {
            Detail::EveryStep => Readings::All,
            Detail::AsNeeded => Readings::Where,
        }
    }
}

/// A variable's value as a backend read it; strings are borrowed where the
/// backend has them in place, so reading a taxi allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub enum Reading<'a> {
    Str(&'a str),
    Double(f64),
    Int(i32),
    StrList(Vec<String>),
}

impl Reading<'_> {
    fn kind(&self) -> &'static str {
        match self {
            Reading::Str(_) => "string",
            Reading::Double(_) => "double",
            Reading::Int(_) => "int",
            Reading::StrList(_) => "string list",
        }
    }
}

fn unexpected(what: &str, var: u8, r: &Reading) -> SimError {
    SimError::garbled(what, format!("variable 0x{var:02x} = {}", r.kind()))
}

/// Puts one of [`SIM_VARS`] into `obs`.
pub fn set_sim_var(obs: &mut Observation, var: u8, r: Reading) -> Result<(), SimError> {
    match (var, r) {
        (VAR_TIME, Reading::Double(t)) => obs.time = t,
        (VAR_DEPARTED_VEHICLES_IDS, Reading::StrList(l)) => obs.departed_vehicles = l,
        (VAR_ARRIVED_VEHICLES_IDS, Reading::StrList(l)) => obs.arrived_vehicles = l,
        (VAR_DEPARTED_PERSONS_IDS, Reading::StrList(l)) => obs.departed_persons = l,
        (VAR_ARRIVED_PERSONS_IDS, Reading::StrList(l)) => obs.arrived_persons = l,
        (VAR_TELEPORT_STARTING_VEHICLES_IDS, Reading::StrList(l)) => obs.teleport_started = l,
        (VAR_TELEPORT_ENDING_VEHICLES_IDS, Reading::StrList(l)) => obs.teleport_ended = l,
        (var, r) => return Err(unexpected("simulation subscription values", var, &r)),
    }
    Ok(())
}

/// A taxi before any variable is read.
pub fn unread_taxi(id: String) -> TaxiObs {
    TaxiObs {
        id,
        state: TaxiState::Empty,
        read: Readings::StateOnly,
        road: String::new(),
        lane_pos: 0.0,
        route_index: -1,
        speed: 0.0,
        distance: 0.0,
    }
}

/// Puts one of [`TAXI_VARS`] into `t`, reusing its road's buffer.
pub fn set_taxi_var(t: &mut TaxiObs, var: u8, r: Reading) -> Result<(), SimError> {
    match (var, r) {
        (VAR_ROAD_ID, Reading::Str(s)) => {
            if t.road != s {
                t.road.clear();
                t.road.push_str(s);
            }
        }
        (VAR_LANEPOSITION, Reading::Double(x)) => t.lane_pos = x,
        (VAR_ROUTE_INDEX, Reading::Int(i)) => t.route_index = i,
        (VAR_SPEED, Reading::Double(x)) => t.speed = x,
        (VAR_DISTANCE, Reading::Double(x)) => t.distance = x,
        (var, r) => return Err(unexpected("taxi subscription values", var, &r)),
    }
    Ok(())
}

/// A person before any variable is read.
pub fn unread_person(id: String) -> PersonObs {
    PersonObs {
        id,
        road: String::new(),
        lane_pos: 0.0,
        waiting_time: 0.0,
    }
}

/// Puts one of [`PERSON_VARS`] into `p`.
pub fn set_person_var(p: &mut PersonObs, var: u8, r: Reading) -> Result<(), SimError> {
    match (var, r) {
        (VAR_ROAD_ID, Reading::Str(s)) => p.road = s.to_string(),
        (VAR_LANEPOSITION, Reading::Double(x)) => p.lane_pos = x,
        (VAR_WAITING_TIME, Reading::Double(x)) => p.waiting_time = x,
        (var, r) => return Err(unexpected("person subscription values", var, &r)),
    }
    Ok(())
}

/// One subscribed variable as read: its id, and its value or SUMO's error.
pub type VarReading<'a> = (u8, Result<Reading<'a>, String>);

/// Fills `target` from one object's `readings` (variable id, value or SUMO's
/// error; or the backend's own error reading it), each put by `set`. Every
/// variable of `specs` must be there and readable; an error or a gap is
/// [`SimError::Unevaluated`], a variable not in `specs` is garbled. `object` names
/// the object, for errors only.
pub fn fill<'a, T>(
    target: &mut T,
    object: impl Fn() -> String,
    readings: impl IntoIterator<Item = Result<VarReading<'a>, SimError>>,
    specs: &[Var],
    set: fn(&mut T, u8, Reading) -> Result<(), SimError>,
) -> Result<(), SimError> {
    let mut seen = 0usize;
    for reading in readings {
        let (var, r) = reading?;
        let Some(k) = specs.iter().position(|s| s.id == var) else {
            return Err(SimError::garbled(
                format!("subscription values of {}", object()),
                format!("variable 0x{var:02x} was not subscribed"),
            ));
        };
        let value = r.map_err(|message| SimError::Unevaluated {
            object: object(),
            var: specs[k].name,
            message,
        })?;
        set(target, var, value)?;
        seen |= 1 << k;
    }
    if let Some(missing) = (0..specs.len()).find(|k| seen & (1 << k) == 0) {
        return Err(SimError::Unevaluated {
            object: object(),
            var: specs[missing].name,
            message: "no value in the subscription results".into(),
        });
    }
    Ok(())
}

/// The taxis a backend observes, in the order they were first subscribed (the
/// order SUMO's TraCI server answers subscriptions in, kept when a taxi's
/// subscription is dropped and made again), with what each needs read. Both
/// backends keep one beside their [`Observation::taxis`], so they observe alike.
#[derive(Debug, Default)]
pub struct Roster {
    detail: Detail,
    slots: IdMap<usize>,
    /// Per slot: the state after the previous step (`None` before its first).
    prev: Vec<Option<TaxiState>>,
    /// Per slot: whether it has a live subscription.
    subscribed: Vec<bool>,
}

impl Roster {
    pub fn new(detail: Detail) -> Roster {
        Roster {
            detail,
            ..Roster::default()
        }
    }

    pub fn detail(&self) -> Detail {
        self.detail
    }

    /// The slot of taxi `id` in [`Observation::taxis`].
    pub fn slot(&self, id: &str) -> Option<usize> {
        self.slots.get(id).copied()
    }

    /// [`Self::slot`] for ids met in slot order, as SUMO answers subscriptions
    /// and lists its fleet: `next` (the slot after the one found before) is
    /// compared first, and only a miss is hashed. Several lookups per taxi per
    /// step made the hashing a tenth of the controller.
    pub fn slot_from(&self, taxis: &[TaxiObs], id: &str, next: &mut usize) -> Option<usize> {
        let k = match taxis.get(*next) {
            Some(t) if t.id == id => *next,
            _ => self.slot(id)?,
        };
        *next = k + 1;
        Some(k)
    }

    pub fn contains(&self, id: &str) -> bool {
        self.slots.contains_key(id)
    }

    /// A taxi just subscribed, appended to `taxis`.
    pub fn add(&mut self, taxis: &mut Vec<TaxiObs>, id: String) {
        self.slots.insert(id.clone(), taxis.len());
        taxis.push(unread_taxi(id));
        self.prev.push(None);
        self.subscribed.push(true);
    }

    /// Starts a step: nothing of any taxi read yet.
    pub fn begin_step(&self, taxis: &mut [TaxiObs]) {
        for t in taxis {
            t.read = Readings::StateOnly;
        }
    }

    /// Records a subscription made (`true`) or dropped.
    pub fn set_subscribed(&mut self, slot: usize, on: bool) {
        self.subscribed[slot] = on;
    }

    pub fn is_subscribed(&self, slot: usize) -> bool {
        self.subscribed[slot]
    }

    /// Drops the taxis that left the simulation in this step (`arrived`) and the
    /// subscribed ones whose subscription gave nothing (SUMO ends a subscription
    /// whose vehicle is gone), as a fresh observation would not list them.
    pub fn drop_gone(&mut self, taxis: &mut Vec<TaxiObs>, arrived: &[String]) {
        let gone = |k: usize, t: &TaxiObs| {
            (self.subscribed[k] && t.read == Readings::StateOnly) || arrived.contains(&t.id)
        };
        if !taxis.iter().enumerate().any(|(k, t)| gone(k, t)) {
            return;
        }
        let keep: Vec<bool> = taxis.iter().enumerate().map(|(k, t)| !gone(k, t)).collect();
        let mut k = 0;
        taxis.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        let mut k = 0;
        self.prev.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        let mut k = 0;
        self.subscribed.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        self.slots = taxis
            .iter()
            .enumerate()
            .map(|(k, t)| (t.id.clone(), k))
            .collect();
    }

    /// Sets every taxi's state from SUMO's fleet lists (`getTaxiFleet(1)` and
    /// `(2)`): a taxi in both is picking up while occupied; in neither, empty. One
    /// list per state is far cheaper for SUMO than a parameter per taxi.
    pub fn set_states<'a>(
        &self,
        taxis: &mut [TaxiObs],
        pickup: impl IntoIterator<Item = &'a str>,
        occupied: impl IntoIterator<Item = &'a str>,
    ) {
        let mut bits = vec![0u8; taxis.len()];
        let mut next = 0;
        for id in pickup {
            if let Some(k) = self.slot_from(taxis, id, &mut next) {
                bits[k] |= 1;
            }
        }
        next = 0;
        for id in occupied {
            if let Some(k) = self.slot_from(taxis, id, &mut next) {
                bits[k] |= 2;
            }
        }
        for (t, b) in taxis.iter_mut().zip(bits) {
            t.state = TaxiState::from_bits(i32::from(b)).unwrap_or(TaxiState::Empty);
        }
    }

    /// The slots to read in full now: seen for the first time, changed state since
    /// the last step, or began or ended a teleport in it; none already read in full.
    pub fn to_read(&self, obs: &Observation) -> Vec<usize> {
        let teleported =
            |id: &String| obs.teleport_started.contains(id) || obs.teleport_ended.contains(id);
        obs.taxis
            .iter()
            .enumerate()
            .filter(|(k, t)| {
                t.read != Readings::All && (self.prev[*k] != Some(t.state) || teleported(&t.id))
            })
            .map(|(k, _)| k)
            .collect()
    }

    /// Ends the step: remembers each taxi's state.
    pub fn end_step(&mut self, taxis: &[TaxiObs]) {
        for (p, t) in self.prev.iter_mut().zip(taxis) {
            *p = Some(t.state);
        }
    }

    /// The taxis whose subscription should change before the next step: (slot,
    /// subscribe) for each. Under [`Detail::AsNeeded`] only idle taxis are
    /// subscribed; under [`Detail::EveryStep`], every taxi.
    pub fn subscription_changes<'t>(
        &'t self,
        taxis: &'t [TaxiObs],
    ) -> impl Iterator<Item = (usize, bool)> + 't {
        taxis.iter().enumerate().filter_map(move |(k, t)| {
            let want = self.detail == Detail::EveryStep || t.state == TaxiState::Empty;
            (want != self.subscribed[k]).then_some((k, want))
        })
    }
}

/// The taxis of `fleet` (SUMO's whole taxi fleet, read after a step with
/// departures by both backends) that are not observed yet: they get subscribed
/// before the next step.
pub fn new_taxis<'a>(
    fleet: impl IntoIterator<Item = &'a str>,
    roster: &Roster,
    pending: &mut Vec<String>,
) {
    for t in fleet {
        if !roster.contains(t) && !pending.iter().any(|p| p == t) {
            pending.push(t.to_string());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(
        r: Vec<VarReading<'static>>,
    ) -> impl Iterator<Item = Result<VarReading<'static>, SimError>> {
        r.into_iter().map(Ok)
    }

    fn taxi_readings() -> Vec<VarReading<'static>> {
        vec![
            (VAR_ROAD_ID, Ok(Reading::Str("A0A1"))),
            (VAR_LANEPOSITION, Ok(Reading::Double(12.5))),
            (VAR_ROUTE_INDEX, Ok(Reading::Int(2))),
            (VAR_SPEED, Ok(Reading::Double(3.0))),
            (VAR_DISTANCE, Ok(Reading::Double(99.0))),
        ]
    }

    fn name() -> String {
        "taxi t0".into()
    }

    #[test]
    fn every_subscribed_variable_lands_in_its_field() {
        let mut t = unread_taxi("t0".into());
        fill(&mut t, name, ok(taxi_readings()), &TAXI_VARS, set_taxi_var).unwrap();
        assert_eq!(
            (t.road.as_str(), t.lane_pos, t.route_index, t.distance),
            ("A0A1", 12.5, 2, 99.0)
        );
        assert_eq!(t.speed, 3.0);
        let where_only = taxi_readings().into_iter().filter(|(v, _)| {
            Detail::AsNeeded
                .subscribed_vars()
                .iter()
                .any(|s| s.id == *v)
        });
        let mut t = unread_taxi("t0".into());
        fill(
            &mut t,
            name,
            where_only.map(Ok),
            Detail::AsNeeded.subscribed_vars(),
            set_taxi_var,
        )
        .unwrap();
        assert_eq!(
            (t.road.as_str(), t.route_index, t.lane_pos),
            ("A0A1", 2, 0.0)
        );
    }

    #[test]
    fn a_variable_sumo_could_not_evaluate_or_left_out_is_an_error() {
        let specs = TAXI_VARS;
        let mut r = taxi_readings();
        r[1].1 = Err("vehicle is not on a lane".into());
        let e = fill(
            &mut unread_taxi("t0".into()),
            name,
            ok(r),
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Unevaluated {
                    var: "lane position",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("taxi t0"), "{e}");
        let mut r = taxi_readings();
        r.pop();
        let e = fill(
            &mut unread_taxi("t0".into()),
            name,
            ok(r),
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Unevaluated {
                    var: "distance driven",
                    ..
                }
            ),
            "{e}"
        );
        let mut r = taxi_readings();
        r.push((VAR_WAITING_TIME, Ok(Reading::Double(1.0))));
        let e = fill(
            &mut unread_taxi("t0".into()),
            name,
            ok(r),
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
        let mut r = taxi_readings();
        r[0].1 = Ok(Reading::Double(1.0));
        let e = fill(
            &mut unread_taxi("t0".into()),
            name,
            ok(r),
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
    }

    fn roster(ids: &[&str], detail: Detail) -> (Roster, Observation) {
        let mut r = Roster::new(detail);
        let mut obs = Observation::default();
        for id in ids {
            r.add(&mut obs.taxis, id.to_string());
        }
        (r, obs)
    }

    #[test]
    fn lookups_in_slot_order_find_what_the_map_finds() {
        let (r, obs) = roster(&["a", "b", "c", "d"], Detail::AsNeeded);
        let mut next = 0;
        // In order, out of order (a miss goes to the map), unknown (next kept).
        let got: Vec<Option<usize>> = ["a", "b", "d", "b", "nobody", "c", "d"]
            .iter()
            .map(|id| r.slot_from(&obs.taxis, id, &mut next))
            .collect();
        assert_eq!(
            got,
            [Some(0), Some(1), Some(3), Some(1), None, Some(2), Some(3)]
        );
        assert_eq!(next, 4);
        assert_eq!(r.slot_from(&obs.taxis, "a", &mut next), Some(0));
    }

    #[test]
    fn states_come_from_the_two_fleet_lists() {
        let (r, mut obs) = roster(&["a", "b", "c", "d"], Detail::AsNeeded);
        r.set_states(&mut obs.taxis, ["b", "d", "nobody"], ["c", "d"]);
        let states: Vec<TaxiState> = obs.taxis.iter().map(|t| t.state).collect();
        assert_eq!(
            states,
            [
                TaxiState::Empty,
                TaxiState::Pickup,
                TaxiState::Occupied,
                TaxiState::PickupAndOccupied
            ]
        );
    }

    #[test]
    fn a_taxi_is_read_in_full_when_new_changed_or_teleporting_and_subscribed_only_while_idle() {
        let (mut r, mut obs) = roster(&["a", "b", "c"], Detail::AsNeeded);
        r.begin_step(&mut obs.taxis);
        r.set_states(&mut obs.taxis, [], []);
        assert_eq!(r.to_read(&obs), [0, 1, 2], "first seen");
        for t in &mut obs.taxis {
            t.read = Readings::All;
        }
        r.end_step(&obs.taxis);
        assert_eq!(r.subscription_changes(&obs.taxis).count(), 0);
        // b is dispatched, c starts teleporting, a drives on.
        r.begin_step(&mut obs.taxis);
        r.set_states(&mut obs.taxis, ["b"], []);
        for t in &mut obs.taxis {
            t.read = Readings::Where;
        }
        obs.teleport_started = vec!["c".into()];
        assert_eq!(r.to_read(&obs), [1, 2]);
        r.end_step(&obs.taxis);
        let changes: Vec<_> = r.subscription_changes(&obs.taxis).collect();
        assert_eq!(changes, [(1, false)], "a busy taxi is not subscribed");
        r.set_subscribed(1, false);
        // Nothing changes: nothing to read; b was not subscribed, so it reads nothing
        // and is not taken for gone.
        r.begin_step(&mut obs.taxis);
        obs.teleport_started.clear();
        r.set_states(&mut obs.taxis, ["b"], []);
        obs.taxis[0].read = Readings::Where;
        obs.taxis[2].read = Readings::Where;
        assert!(r.to_read(&obs).is_empty());
        r.drop_gone(&mut obs.taxis, &[]);
        assert_eq!(obs.taxis.len(), 3);
        // Empty again: read in full, and subscribed again.
        r.end_step(&obs.taxis);
        r.begin_step(&mut obs.taxis);
        r.set_states(&mut obs.taxis, [], []);
        obs.taxis[0].read = Readings::Where;
        obs.taxis[2].read = Readings::Where;
        assert_eq!(r.to_read(&obs), [1]);
        r.end_step(&obs.taxis);
        let changes: Vec<_> = r.subscription_changes(&obs.taxis).collect();
        assert_eq!(changes, [(1, true)]);
        // Under EveryStep every taxi stays subscribed.
        let (r, mut obs) = roster(&["a"], Detail::EveryStep);
        r.set_states(&mut obs.taxis, [], ["a"]);
        assert_eq!(r.subscription_changes(&obs.taxis).count(), 0);
    }

    #[test]
    fn arrived_taxis_and_silent_subscriptions_leave_the_roster() {
        let (mut r, mut obs) = roster(&["a", "b", "c", "d"], Detail::AsNeeded);
        r.set_subscribed(3, false);
        for t in &mut obs.taxis {
            t.read = Readings::Where;
        }
        obs.taxis[1].read = Readings::StateOnly;
        obs.taxis[3].read = Readings::StateOnly;
        r.drop_gone(&mut obs.taxis, &["c".to_string()]);
        let ids: Vec<&str> = obs.taxis.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(ids, ["a", "d"]);
        assert_eq!(
            (r.slot("a"), r.slot("d"), r.slot("b")),
            (Some(0), Some(1), None)
        );
        assert!(!r.is_subscribed(1));
        let mut pending = Vec::new();
        new_taxis(["a", "e", "e", "f"], &r, &mut pending);
        assert_eq!(pending, ["e", "f"]);
    }
}
