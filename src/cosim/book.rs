//! The controller's book of taxis and requests: what each is doing, derived from
//! SUMO's observations and the controller's own actions, indexed densely by
//! [`TaxiIdx`] and [`ReqIdx`]. Every change of state is an event; nothing here
//! computes a statistic.

use std::collections::HashMap;
use std::ops::{Index, IndexMut};

use crate::backend::{Readings, TaxiState};
use crate::idmap::IdMap;
use wgc_core::demand::Request;
use wgc_core::net::EdgeIdx;
pub use wgc_core::strategy::TaxiIdx;

/// A request's place in the book, in the order of the run's population.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ReqIdx(pub u32);

impl ReqIdx {
    #[inline]
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

/// Where a request is in its life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReqState {
    /// Not yet departed in SUMO.
    Future,
    /// Asked for a ride at `since`, not matched yet: patience runs.
    Waiting {
        since: f64,
    },
    /// Assigned to a taxi.
    Matched {
        taxi: TaxiIdx,
    },
    OnBoard {
        taxi: TaxiIdx,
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
    pub customers: Vec<ReqIdx>,
    /// Dispatched this step, not yet seen leaving the empty state.
    pub dispatched: bool,
    /// The controller's copy of the route; `None` when SUMO changed it (dispatch,
    /// drop-off) and it must be read again before extending it.
    pub route: Option<Vec<EdgeIdx>>,
    /// SUMO's route index of `route[0]`. SUMO keeps the edges a taxi has passed
    /// in front of a route set over TraCI, and counts its route index from them, so
    /// a route the controller sets at route index k starts at k (one read from
    /// SUMO starts at 0).
    pub route_base: usize,
    /// Idle and owed a fresh path (just entered, or just dropped off).
    pub needs_path: bool,
    /// After a fallback (a refused or unusable route, no path), it cruises on
    /// SUMO's route and asks again only after this time.
    pub retry_at: Option<f64>,
    /// The normal edge it is on; `None` on a junction (an internal edge), and when
    /// off the road or off the network.
    pub road: Option<EdgeIdx>,
    /// Seen on no road at all (SUMO reports an empty road while it teleports).
    pub off_road: bool,
    /// Seen on an edge the taxi network does not have.
    pub off_network: bool,
    /// That edge's SUMO id, while `off_network`.
    pub foreign_road: String,
    /// Its spell off the network has had its way back (or the lack of one) dealt
    /// with: one `route_back` fallback per spell.
    pub routed_back: bool,
    /// A `route_off_network` fallback was counted since its route was last read
    /// inside the taxi network: a taxi stuck with such a route counts once.
    pub route_off: bool,
    /// Metres from the start of its lane.
    pub pos: f64,
    /// Index of its current edge in its route, as SUMO reports it; `None` when
    /// SUMO gave none.
    pub route_index: Option<usize>,
    /// SUMO's distance driven, metres (the last valid reading).
    pub odometer: f64,
    /// What this step's observation read of it (the rest is from earlier steps:
    /// [`crate::cosim::controller::Controller::read_fully`] reads it now).
    pub read: Readings,
    pub gone: bool,
    /// Where it was told to stand, and until when it may (simulated seconds).
    pub stand: Option<(EdgeIdx, f64)>,
}

impl Taxi {
    pub fn new(id: String) -> Taxi {
        Taxi {
            id,
            state: None,
            customers: Vec::new(),
            dispatched: false,
            route: None,
            route_base: 0,
            needs_path: false,
            retry_at: None,
            road: None,
            off_road: false,
            off_network: false,
            foreign_road: String::new(),
            routed_back: false,
            route_off: false,
            pos: 0.0,
            route_index: None,
            odometer: 0.0,
            read: Readings::StateOnly,
            gone: false,
            stand: None,
        }
    }

    /// Whether it was told to stand and may still be standing at `now`.
    pub fn stands(&self, now: f64) -> bool {
        self.stand.is_some_and(|(_, until)| until > now)
    }

    /// Whether it still waits at `now` to ask again (asks at the first step after
    /// `retry_at`).
    pub fn waits_to_retry(&self, now: f64) -> bool {
        // Half a microsecond: step times are sums of step lengths.
        self.retry_at.is_some_and(|t| now <= t + 5e-7)
    }

    /// Where on its route copy it is: SUMO's route index less the copy's base;
    /// `None` without a copy, a route index, or when the index falls outside the
    /// copy (SUMO changed the route).
    pub fn position_in_route(&self) -> Option<usize> {
        let ri = self.route_index?.checked_sub(self.route_base)?;
        (ri < self.route.as_ref()?.len()).then_some(ri)
    }

    /// Where it is can be told: on a road of the taxi network (or a junction), with
    /// a route index. Only then is it routed or counted on an edge.
    pub fn is_placed(&self) -> bool {
        !self.off_road && !self.off_network && self.route_index.is_some()
    }

    /// Empty, in the network, and not just dispatched: free to cruise and be matched.
    pub fn is_idle(&self) -> bool {
        self.state == Some(TaxiState::Empty) && !self.dispatched && !self.gone
    }
}

/// Taxis and requests, indexed densely, with SUMO id lookups; `book[taxi]` and
/// `book[req]` index them.
#[derive(Debug, Default)]
pub struct Book {
    taxis: Vec<Taxi>,
    taxi_ix: IdMap<TaxiIdx>,
    reqs: Vec<Req>,
    req_ix: IdMap<ReqIdx>,
    /// Requests that have departed and whose fate is still open, in the order
    /// [`crate::cosim::abandon`] keeps them.
    pub open: Vec<ReqIdx>,
    /// Only the taxis given to [`Book::with_fleet`] are the run's: any other taxi
    /// SUMO reports (a scenario's own taxi-device vehicle) is never looked at.
    fleet_only: bool,
    /// The taxi last told to stand on each edge (`Recommendation::stand`).
    pub stands: HashMap<EdgeIdx, TaxiIdx>,
}

impl Index<TaxiIdx> for Book {
    type Output = Taxi;
    fn index(&self, i: TaxiIdx) -> &Taxi {
        &self.taxis[i.ix()]
    }
}

impl IndexMut<TaxiIdx> for Book {
    fn index_mut(&mut self, i: TaxiIdx) -> &mut Taxi {
        &mut self.taxis[i.ix()]
    }
}

impl Index<ReqIdx> for Book {
    type Output = Req;
    fn index(&self, r: ReqIdx) -> &Req {
        &self.reqs[r.ix()]
    }
}

impl IndexMut<ReqIdx> for Book {
    fn index_mut(&mut self, r: ReqIdx) -> &mut Req {
        &mut self.reqs[r.ix()]
    }
}

impl Book {
    pub fn new(requests: &[Request]) -> Book {
        let reqs: Vec<Req> = requests.iter().map(Req::from_plan).collect();
        let req_ix = reqs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.id.clone(), ReqIdx(i as u32)))
            .collect();
        Book {
            taxis: Vec::new(),
            taxi_ix: IdMap::default(),
            reqs,
            req_ix,
            open: Vec::new(),
            fleet_only: false,
            stands: HashMap::new(),
        }
    }

    /// Whether a taxi stands, or is on its way to stand, on `edge` at `now`.
    pub fn stand_taken(&self, edge: EdgeIdx, now: f64) -> bool {
        self.stands.get(&edge).is_some_and(|&i| {
            let t = &self[i];
            t.is_idle() && t.stands(now) && t.stand.is_some_and(|(e, _)| e == edge)
        })
    }

    /// The book of a run: its requests and its own fleet (`fleet` ids, in order).
    /// Taxis SUMO reports that are not in `fleet` are never counted, matched or
    /// steered.
    pub fn with_fleet(requests: &[Request], fleet: &[&str]) -> Book {
        let mut b = Book::new(requests);
        for id in fleet {
            b.taxi_or_add(id);
        }
        b.fleet_only = true;
        b
    }

    /// The index of a taxi SUMO reports: added on first sight, unless the book
    /// holds only its own fleet and `id` is not of it.
    pub fn taxi_seen(&mut self, id: &str) -> Option<TaxiIdx> {
        if self.fleet_only {
            self.taxi_by_id(id)
        } else {
            Some(self.taxi_or_add(id))
        }
    }

    /// [`Self::taxi_seen`] for ids met in the book's own order, as a backend
    /// reports the fleet (by departure, the order the book was given it in): the
    /// taxi at `next` is compared first, and only a miss is hashed.
    pub fn taxi_seen_from(&mut self, id: &str, next: &mut usize) -> Option<TaxiIdx> {
        let i = self.at_next(id, *next).or_else(|| self.taxi_seen(id))?;
        *next = i.ix() + 1;
        Some(i)
    }

    /// [`Self::taxi_by_id`] in the book's order, as [`Self::taxi_seen_from`].
    pub fn taxi_from(&self, id: &str, next: &mut usize) -> Option<TaxiIdx> {
        let i = self.at_next(id, *next).or_else(|| self.taxi_by_id(id))?;
        *next = i.ix() + 1;
        Some(i)
    }

    /// The taxi at `next` when it is `id`.
    fn at_next(&self, id: &str, next: usize) -> Option<TaxiIdx> {
        let hit = self.taxis.get(next).is_some_and(|t| t.id == id);
        hit.then_some(TaxiIdx(next as u32))
    }

    /// The taxi's index, adding it on first sight.
    pub fn taxi_or_add(&mut self, id: &str) -> TaxiIdx {
        if let Some(&i) = self.taxi_ix.get(id) {
            return i;
        }
        let i = TaxiIdx(self.taxis.len() as u32);
        self.taxis.push(Taxi::new(id.to_string()));
        self.taxi_ix.insert(id.to_string(), i);
        i
    }

    pub fn taxi_by_id(&self, id: &str) -> Option<TaxiIdx> {
        self.taxi_ix.get(id).copied()
    }

    pub fn req_by_id(&self, id: &str) -> Option<ReqIdx> {
        self.req_ix.get(id).copied()
    }

    /// Every taxi seen so far, by index.
    pub fn taxis(&self) -> impl Iterator<Item = (TaxiIdx, &Taxi)> + '_ {
        self.taxis
            .iter()
            .enumerate()
            .map(|(i, t)| (TaxiIdx(i as u32), t))
    }

    pub fn taxi_indices(&self) -> impl Iterator<Item = TaxiIdx> {
        (0..self.taxis.len() as u32).map(TaxiIdx)
    }

    pub fn num_taxis(&self) -> usize {
        self.taxis.len()
    }

    /// Every request of the population, by index.
    pub fn reqs(&self) -> impl Iterator<Item = (ReqIdx, &Req)> + '_ {
        self.reqs
            .iter()
            .enumerate()
            .map(|(i, r)| (ReqIdx(i as u32), r))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_in_the_books_order_find_what_the_map_finds() {
        let mut b = Book::with_fleet(&[], &["taxi0", "taxi1", "taxi2"]);
        let mut next = 0;
        let ids = ["taxi0", "taxi2", "taxi1", "bus7", "taxi2"];
        let got: Vec<Option<u32>> = ids
            .iter()
            .map(|id| b.taxi_from(id, &mut next).map(|i| i.0))
            .collect();
        assert_eq!(got, [Some(0), Some(2), Some(1), None, Some(2)]);
        // Only the fleet: a vehicle not of it is not added.
        let mut next = 0;
        assert_eq!(b.taxi_seen_from("bus7", &mut next), None);
        assert_eq!(b.taxi_seen_from("taxi0", &mut next).map(|i| i.0), Some(0));
        assert_eq!(b.num_taxis(), 3);
        // A book of every taxi it sees adds one on first sight, then finds it.
        let mut all = Book::new(&[]);
        let mut next = 0;
        assert_eq!(all.taxi_seen_from("a", &mut next).map(|i| i.0), Some(0));
        assert_eq!(all.taxi_seen_from("b", &mut next).map(|i| i.0), Some(1));
        let mut next = 0;
        assert_eq!(all.taxi_seen_from("b", &mut next).map(|i| i.0), Some(1));
        assert_eq!(all.taxi_seen_from("a", &mut next).map(|i| i.0), Some(0));
        assert_eq!(all.num_taxis(), 2);
    }
}
