//! What the co-simulation needs from a traffic simulator, independent of how it is
//! reached: TraCI over a socket ([`crate::traci::TraciSimulation`]) or libsumo
//! in-process ([`crate::libsumo::LibsumoSimulation`]). Both answer a whole step (the step and everything observed
//! after it) in one call, and take all of a step's actions in one call, so a
//! socket backend pays one round trip for each.

/// A taxi's device state (the bits of SUMO's `MSDevice_Taxi` state).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TaxiState {
    /// 0: idle, no customer assigned: the driver the WGC model recommends paths to.
    Empty,
    /// 1: driving to pick up a customer.
    Pickup,
    /// 2: carrying a customer.
    Occupied,
    /// 3: carrying one customer and on the way to pick up another.
    PickupAndOccupied,
}

impl TaxiState {
    pub fn from_bits(bits: i32) -> Option<Self> {
        match bits {
            0 => Some(TaxiState::Empty),
            1 => Some(TaxiState::Pickup),
            2 => Some(TaxiState::Occupied),
            3 => Some(TaxiState::PickupAndOccupied),
            _ => None,
        }
    }

    pub fn bits(self) -> i32 {
        match self {
            TaxiState::Empty => 0,
            TaxiState::Pickup => 1,
            TaxiState::Occupied => 2,
            TaxiState::PickupAndOccupied => 3,
        }
    }
}

/// A taxi reservation: the ten fields of SUMO's `TraCIReservation`.
#[derive(Debug, Clone, PartialEq)]
pub struct Reservation {
    pub id: String,
    pub persons: Vec<String>,
    pub group: String,
    pub from_edge: String,
    pub to_edge: String,
    /// Where on `from_edge` the person waits; compares with a taxi's lane position.
    pub depart_pos: f64,
    pub arrival_pos: f64,
    /// When the person's ride was meant to start.
    pub depart: f64,
    /// When the reservation was made.
    pub reservation_time: f64,
    /// SUMO's state bits (1 new, 2 retrieved, 4 assigned, 8 on board).
    pub state: i32,
}

/// Sets each taxi's state from SUMO's fleet lists (`getTaxiFleet(1)` and `(2)`): a
/// taxi in both is picking up while occupied. Both backends read states this way,
/// since one list per state is far cheaper than a parameter per taxi.
pub fn set_fleet_states(taxis: &mut [TaxiObs], pickup: &[String], occupied: &[String]) {
    use std::collections::HashSet;
    let pickup: HashSet<&str> = pickup.iter().map(String::as_str).collect();
    let occupied: HashSet<&str> = occupied.iter().map(String::as_str).collect();
    for t in taxis {
        let bits = i32::from(pickup.contains(t.id.as_str()))
            | (i32::from(occupied.contains(t.id.as_str())) << 1);
        t.state = TaxiState::from_bits(bits).unwrap_or(TaxiState::Empty);
    }
}

/// One taxi as seen after a step.
#[derive(Debug, Clone, PartialEq)]
pub struct TaxiObs {
    pub id: String,
    pub state: TaxiState,
    /// The edge it is on; an internal edge (`:J_n`) while on a junction.
    pub road: String,
    /// Metres from the start of its lane.
    pub lane_pos: f64,
    /// Index of its current edge in its route (on a junction, the incoming edge).
    pub route_index: i32,
    /// m/s.
    pub speed: f64,
    /// Metres driven since departure (SUMO's `getDistance`).
    pub distance: f64,
}

/// One person as seen after a step (only when the backend is asked to track them).
#[derive(Debug, Clone, PartialEq)]
pub struct PersonObs {
    pub id: String,
    pub road: String,
    pub lane_pos: f64,
    /// Seconds spent below 0.1 m/s since last moving.
    pub waiting_time: f64,
}

/// Everything observed after one step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observation {
    /// Simulated seconds after the step.
    pub time: f64,
    pub taxis: Vec<TaxiObs>,
    /// Reservations waiting for a taxi (not yet dispatched).
    pub reservations: Vec<Reservation>,
    pub persons: Vec<PersonObs>,
    pub departed_vehicles: Vec<String>,
    pub arrived_vehicles: Vec<String>,
    pub departed_persons: Vec<String>,
    pub arrived_persons: Vec<String>,
}

/// A stop to add to a vehicle's schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    pub edge: String,
    /// End position on the edge, metres.
    pub pos: f64,
    pub lane: u8,
    /// Seconds.
    pub duration: f64,
    /// Park off the road (SUMO's STOP_PARKING) rather than stop on the lane.
    pub parking: bool,
}

/// One command to the simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Replace the route; `edges[0]` must be the edge the vehicle is on.
    SetRoute {
        veh: String,
        edges: Vec<String>,
    },
    /// Route to `edge` by the simulator's own router.
    ChangeTarget {
        veh: String,
        edge: String,
    },
    /// Leave the current stop.
    Resume {
        veh: String,
    },
    SetStop {
        veh: String,
        stop: Stop,
    },
    /// Serve these reservations (one id: pick up and drop off).
    DispatchTaxi {
        veh: String,
        reservations: Vec<String>,
    },
    /// Take a person out (abandonment); cancels their reservation.
    RemovePerson {
        person: String,
    },
}

/// Congestion on one edge, for the travel times tau_e of the path search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeStats {
    /// Vehicles on the edge in the last step.
    pub vehicles: i32,
    /// Mean speed in the last step, m/s (the speed limit when empty).
    pub mean_speed: f64,
    /// Current travel time, seconds.
    pub travel_time: f64,
}

/// What can go wrong in a backend.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The connection to SUMO failed: the run cannot go on.
    #[error(transparent)]
    Traci(#[from] crate::traci::TraciError),
    /// libsumo could not be loaded, or SUMO failed inside it: the run cannot go on.
    #[error(transparent)]
    Libsumo(#[from] crate::libsumo::LibsumoError),
    /// The simulator refused one action or query; the run can go on.
    #[error("{what} refused: {message}")]
    Refused { what: String, message: String },
}

/// Which simulator implementation a run drives (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// SUMO as a child process over a TraCI socket: any SUMO build, and `sumo-gui`.
    #[default]
    Traci,
    /// SUMO inside this process through libsumo: no socket round trips; one
    /// simulation per process, no GUI; needs the `libsumo` cargo feature.
    Libsumo,
}

impl Backend {
    pub fn name(self) -> &'static str {
        match self {
            Backend::Traci => "traci",
            Backend::Libsumo => "libsumo",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "traci" => Ok(Backend::Traci),
            "libsumo" => Ok(Backend::Libsumo),
            other => Err(format!(
                "unknown backend {other:?}; choose traci or libsumo"
            )),
        }
    }
}

/// A traffic simulator the co-simulation drives.
pub trait Simulation {
    /// Advances one step and returns what is seen after it.
    fn step(&mut self) -> Result<&Observation, SimError>;

    /// The observation of the last step.
    fn observation(&self) -> &Observation;

    /// Applies all of a step's actions together. The outer error is fatal; each
    /// inner one says why that action was refused.
    fn apply(&mut self, actions: &[Action]) -> Result<Vec<Result<(), SimError>>, SimError>;

    /// A vehicle's generic parameter, e.g. `device.taxi.currentCustomers`.
    fn vehicle_parameter(&mut self, veh: &str, key: &str) -> Result<String, SimError>;

    /// A vehicle's current route (edge ids); [`TaxiObs::route_index`] points in it.
    fn vehicle_route(&mut self, veh: &str) -> Result<Vec<String>, SimError>;

    /// Congestion on `edges`, in that order (one batch).
    fn edge_stats(&mut self, edges: &[String]) -> Result<Vec<EdgeStats>, SimError>;

    /// Simulated seconds now.
    fn time(&self) -> f64;

    /// Ends the run and lets the simulator write its outputs.
    fn close(self) -> Result<(), SimError>
    where
        Self: Sized;
}
