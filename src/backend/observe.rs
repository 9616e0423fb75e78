//! What each step observes, shared by both backends: the options, the variables
//! subscribed, what each variable's value becomes in an [`Observation`], and how
//! taxi states come from SUMO's fleet lists. A backend only fetches values and
//! hands them here as [`Reading`]s, so both fill observations the same way.

use std::collections::HashSet;

use super::ids::*;
use super::types::{Observation, PersonObs, TaxiObs, TaxiState};
use super::SimError;

/// What each step observes.
#[derive(Debug, Clone, Copy)]
pub struct ObserveOptions {
    /// Which reservations [`Observation::reservations`] holds; `None` reads none
    /// (SUMO hands them to a client only under its `traci` dispatcher).
    pub reservations: Option<ReservationFilter>,
    /// Also subscribe every person (road, lane position, waiting time).
    pub persons: bool,
    /// Subscribe taxis' route index, speed and odometer too (else -1, 0 and 0).
    pub route_and_speed: bool,
}

impl Default for ObserveOptions {
    fn default() -> Self {
        ObserveOptions {
            reservations: Some(ReservationFilter::WAITING),
            persons: false,
            route_and_speed: true,
        }
    }
}

/// Which reservations SUMO's getTaxiReservations returns: a bitmask, 0 for all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReservationFilter(pub i32);

impl ReservationFilter {
    pub const ALL: Self = ReservationFilter(0);
    pub const NEW: Self = ReservationFilter(1);
    pub const RETRIEVED: Self = ReservationFilter(2);
    pub const ASSIGNED: Self = ReservationFilter(4);
    pub const ON_BOARD: Self = ReservationFilter(8);
    /// New or retrieved and not yet dispatched: the waiting ones (docs/sumo.md).
    pub const WAITING: Self = ReservationFilter(3);
}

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
pub const SIM_VARS: [Var; 5] = [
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
];

/// Every taxi's position, always read.
const TAXI_PLACE_VARS: [Var; 2] = [
    var(VAR_ROAD_ID, ValueKind::Str, "road"),
    var(VAR_LANEPOSITION, ValueKind::Double, "lane position"),
];

/// With [`ObserveOptions::route_and_speed`].
const TAXI_MOTION_VARS: [Var; 3] = [
    var(VAR_ROUTE_INDEX, ValueKind::Int, "route index"),
    var(VAR_SPEED, ValueKind::Double, "speed"),
    var(VAR_DISTANCE, ValueKind::Double, "distance driven"),
];

/// Every person's, with [`ObserveOptions::persons`].
pub const PERSON_VARS: [Var; 3] = [
    var(VAR_ROAD_ID, ValueKind::Str, "road"),
    var(VAR_LANEPOSITION, ValueKind::Double, "lane position"),
    var(VAR_WAITING_TIME, ValueKind::Double, "waiting time"),
];

/// The variables subscribed for each taxi.
pub fn taxi_vars(opts: &ObserveOptions) -> Vec<Var> {
    let mut v = TAXI_PLACE_VARS.to_vec();
    if opts.route_and_speed {
        v.extend(TAXI_MOTION_VARS);
    }
    v
}

/// A variable's value as a backend read it.
#[derive(Debug, Clone, PartialEq)]
pub enum Reading {
    Str(String),
    Double(f64),
    Int(i32),
    StrList(Vec<String>),
}

impl Reading {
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
        (var, r) => return Err(unexpected("simulation subscription values", var, &r)),
    }
    Ok(())
}

/// A taxi before any variable is read: what an unsubscribed variable reads as.
pub fn unread_taxi(id: String) -> TaxiObs {
    TaxiObs {
        id,
        state: TaxiState::Empty,
        road: String::new(),
        lane_pos: 0.0,
        route_index: -1,
        speed: 0.0,
        distance: 0.0,
    }
}

/// Puts one of [`taxi_vars`] into `t`.
pub fn set_taxi_var(t: &mut TaxiObs, var: u8, r: Reading) -> Result<(), SimError> {
    match (var, r) {
        (VAR_ROAD_ID, Reading::Str(s)) => t.road = s,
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
        (VAR_ROAD_ID, Reading::Str(s)) => p.road = s,
        (VAR_LANEPOSITION, Reading::Double(x)) => p.lane_pos = x,
        (VAR_WAITING_TIME, Reading::Double(x)) => p.waiting_time = x,
        (var, r) => return Err(unexpected("person subscription values", var, &r)),
    }
    Ok(())
}

/// One subscribed variable as read: its id, and its value or SUMO's error.
pub type VarReading = (u8, Result<Reading, String>);

/// Fills `target` from one object's subscription `readings` (variable id, value or
/// SUMO's error), each put by `set`. Every variable of `specs` must be there and
/// readable; an error or a gap is [`SimError::Unevaluated`], a variable not in
/// `specs` is garbled.
pub fn fill<T>(
    target: &mut T,
    object: &str,
    readings: impl IntoIterator<Item = VarReading>,
    specs: &[Var],
    set: fn(&mut T, u8, Reading) -> Result<(), SimError>,
) -> Result<(), SimError> {
    let mut seen = 0usize;
    for (var, r) in readings {
        let Some(k) = specs.iter().position(|s| s.id == var) else {
            return Err(SimError::garbled(
                format!("subscription values of {object}"),
                format!("variable 0x{var:02x} was not subscribed"),
            ));
        };
        let value = r.map_err(|message| SimError::Unevaluated {
            object: object.to_string(),
            var: specs[k].name,
            message,
        })?;
        set(target, var, value)?;
        seen |= 1 << k;
    }
    if let Some(missing) = (0..specs.len()).find(|k| seen & (1 << k) == 0) {
        return Err(SimError::Unevaluated {
            object: object.to_string(),
            var: specs[missing].name,
            message: "no value in the subscription results".into(),
        });
    }
    Ok(())
}

/// Sets each taxi's state from SUMO's fleet lists (`getTaxiFleet(1)` and `(2)`): a
/// taxi in both is picking up while occupied. Both backends read states this way,
/// since one list per state is far cheaper than a parameter per taxi.
pub fn set_fleet_states(taxis: &mut [TaxiObs], pickup: &[String], occupied: &[String]) {
    if pickup.is_empty() && occupied.is_empty() {
        return;
    }
    let pickup: HashSet<&str> = pickup.iter().map(String::as_str).collect();
    let occupied: HashSet<&str> = occupied.iter().map(String::as_str).collect();
    for t in taxis {
        let bits = i32::from(pickup.contains(t.id.as_str()))
            | (i32::from(occupied.contains(t.id.as_str())) << 1);
        t.state = TaxiState::from_bits(bits).unwrap_or(TaxiState::Empty);
    }
}

/// The taxis of `fleet` (SUMO's whole taxi fleet, read after every step by both
/// backends) that are not subscribed yet: they get subscribed before the next step.
pub fn new_taxis(fleet: Vec<String>, known: &HashSet<String>) -> impl Iterator<Item = String> + '_ {
    fleet.into_iter().filter(move |t| !known.contains(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn taxi_readings() -> Vec<VarReading> {
        vec![
            (VAR_ROAD_ID, Ok(Reading::Str("A0A1".into()))),
            (VAR_LANEPOSITION, Ok(Reading::Double(12.5))),
            (VAR_ROUTE_INDEX, Ok(Reading::Int(2))),
            (VAR_SPEED, Ok(Reading::Double(3.0))),
            (VAR_DISTANCE, Ok(Reading::Double(99.0))),
        ]
    }

    #[test]
    fn every_subscribed_variable_lands_in_its_field() {
        let specs = taxi_vars(&ObserveOptions::default());
        let mut t = unread_taxi("t0".into());
        fill(&mut t, "taxi t0", taxi_readings(), &specs, set_taxi_var).unwrap();
        assert_eq!(
            (t.road.as_str(), t.lane_pos, t.route_index),
            ("A0A1", 12.5, 2)
        );
        assert_eq!((t.speed, t.distance), (3.0, 99.0));
    }

    #[test]
    fn a_variable_sumo_could_not_evaluate_or_left_out_is_an_error() {
        let specs = taxi_vars(&ObserveOptions::default());
        let mut r = taxi_readings();
        r[1].1 = Err("vehicle is not on a lane".into());
        let e = fill(
            &mut unread_taxi("t0".into()),
            "taxi t0",
            r,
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
            "taxi t0",
            r,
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
            "taxi t0",
            r,
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
        let mut r = taxi_readings();
        r[0].1 = Ok(Reading::Double(1.0));
        let e = fill(
            &mut unread_taxi("t0".into()),
            "taxi t0",
            r,
            &specs,
            set_taxi_var,
        )
        .unwrap_err();
        assert!(matches!(e, SimError::Garbled { .. }), "{e}");
    }
}
