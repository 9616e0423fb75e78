//! The controller's book of taxis and requests: what each is doing, derived from
//! SUMO's observations and the controller's own actions. Every change of state is
//! an event; nothing here computes a statistic.

use std::collections::HashMap;

use crate::backend::TaxiState;
use crate::demand::Request;
use crate::net::EdgeIdx;

/// Where a request is in its life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReqState {
    /// Not yet departed in SUMO.
    Future,
    /// Asked for a ride at `since`, not matched yet: patience runs.
    Waiting {
        since: f64,
    },
    /// Assigned to a taxi (index in the fleet table).
    Matched {
        taxi: usize,
    },
    OnBoard {
        taxi: usize,
    },
    Delivered,
    Abandoned,
}

#[derive(Debug, Clone)]
pub struct Req {
    pub id: String,
    pub edge: EdgeIdx,
    pub pos: f64,
    pub dest: EdgeIdx,
    pub depart: f64,
    pub patience: f64,
    /// SUMO's reservation id, once SUMO reports one (a step after departure).
    pub reservation: Option<String>,
    pub state: ReqState,
}

impl Req {
    pub fn from_plan(r: &Request) -> Req {
        Req {
            id: r.id.clone(),
            edge: r.edge,
            pos: r.pos,
            dest: r.dest,
            depart: r.depart,
            patience: r.patience,
            reservation: None,
            state: ReqState::Future,
        }
    }

    /// When patience runs out, if the request is still unmatched.
    pub fn deadline(&self) -> Option<f64> {
        match self.state {
            ReqState::Waiting { since } => Some(since + self.patience),
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Taxi {
    pub id: String,
    /// The device state last seen; `None` before the taxi entered the network.
    pub state: Option<TaxiState>,
    /// Requests it serves (assigned or on board), in order.
    pub customers: Vec<usize>,
    /// Dispatched this step, not yet seen leaving the empty state.
    pub dispatched: bool,
    /// The controller's copy of the route; `None` when SUMO changed it (dispatch,
    /// drop-off) and it must be read again before extending it.
    pub route: Option<Vec<EdgeIdx>>,
    /// Idle and owed a fresh path (just entered, or just dropped off).
    pub needs_path: bool,
    /// Steps to wait before asking again after a refused route.
    pub cooldown: u32,
    /// The normal edge it is on; `None` on a junction (an internal edge).
    pub road: Option<EdgeIdx>,
    /// Metres from the start of its lane.
    pub pos: f64,
    /// Index of its current edge in its route, as SUMO reports it.
    pub route_index: usize,
    /// SUMO's distance driven, metres.
    pub odometer: f64,
    pub gone: bool,
}

impl Taxi {
    pub fn new(id: String) -> Taxi {
        Taxi {
            id,
            state: None,
            customers: Vec::new(),
            dispatched: false,
            route: None,
            needs_path: false,
            cooldown: 0,
            road: None,
            pos: 0.0,
            route_index: 0,
            odometer: 0.0,
            gone: false,
        }
    }

    /// Empty, in the network, and not just dispatched: free to cruise and be matched.
    pub fn is_idle(&self) -> bool {
        self.state == Some(TaxiState::Empty) && !self.dispatched && !self.gone
    }
}

/// Taxis and requests, indexed densely, with SUMO id lookups.
#[derive(Debug, Default)]
pub struct Book {
    pub taxis: Vec<Taxi>,
    pub taxi_ix: HashMap<String, usize>,
    pub reqs: Vec<Req>,
    pub req_ix: HashMap<String, usize>,
}

impl Book {
    /// The book of a run: its requests, and its own fleet (`fleet` ids). Taxis
    /// SUMO reports that are not in `fleet` (a scenario's own taxi-class vehicles)
    /// are never looked up, so never counted, matched or steered.
    pub fn new(requests: &[Request], fleet: &[&str]) -> Book {
        let reqs: Vec<Req> = requests.iter().map(Req::from_plan).collect();
        let req_ix = reqs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.id.clone(), i))
            .collect();
        let taxis: Vec<Taxi> = fleet.iter().map(|id| Taxi::new(id.to_string())).collect();
        let taxi_ix = fleet
            .iter()
            .enumerate()
            .map(|(i, id)| (id.to_string(), i))
            .collect();
        Book {
            taxis,
            taxi_ix,
            reqs,
            req_ix,
        }
    }

    /// The index of one of the run's own taxis; `None` for any other vehicle.
    pub fn taxi(&self, id: &str) -> Option<usize> {
        self.taxi_ix.get(id).copied()
    }

    /// Counts of taxis by state: (idle, picking up, occupied), departed taxis only.
    pub fn state_counts(&self) -> (usize, usize, usize) {
        let (mut idle, mut pickup, mut occ) = (0, 0, 0);
        for t in self.taxis.iter().filter(|t| !t.gone) {
            match t.state {
                Some(TaxiState::Empty) if !t.dispatched => idle += 1,
                Some(TaxiState::Empty) | Some(TaxiState::Pickup) => pickup += 1,
                Some(TaxiState::Occupied) | Some(TaxiState::PickupAndOccupied) => occ += 1,
                None => {}
            }
        }
        (idle, pickup, occ)
    }

    /// Counts of requests: (waiting, matched or on board, delivered, abandoned).
    pub fn request_counts(&self) -> (usize, usize, usize, usize) {
        let (mut w, mut m, mut d, mut a) = (0, 0, 0, 0);
        for r in &self.reqs {
            match r.state {
                ReqState::Future => {}
                ReqState::Waiting { .. } => w += 1,
                ReqState::Matched { .. } | ReqState::OnBoard { .. } => m += 1,
                ReqState::Delivered => d += 1,
                ReqState::Abandoned => a += 1,
            }
        }
        (w, m, d, a)
    }
}
