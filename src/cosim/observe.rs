//! Step 1, observe: SUMO's observation into the book. New requests, reservation
//! ids and where passengers stand, each taxi's place and device state, pickups,
//! drop-offs and arrivals; each change of state is logged as it is seen.

use super::book::{Book, ReqState, Taxi, TaxiIdx};
use super::RunError;
use crate::backend::{Observation, Readings, Simulation, TaxiObs, TaxiState};
use crate::events::{EventKind, EventLog, EventsError, FallbackKind};
use wgc_core::net::Network;

/// Applies `obs` to the book. Returns the taxis whose device state changed (SUMO's
/// own dispatcher may have assigned them).
pub fn observe(
    book: &mut Book,
    net: &Network,
    obs: &Observation,
    log: &mut EventLog,
) -> Result<Vec<TaxiIdx>, EventsError> {
    let now = obs.time;
    for p in &obs.departed_persons {
        let Some(r) = book.req_by_id(p) else {
            continue;
        };
        let req = &mut book[r];
        if req.state == ReqState::Future {
            req.state = ReqState::Waiting { since: now };
            let (edge, dest) = (net.edge(req.edge).id.clone(), net.edge(req.dest).id.clone());
            let patience = req.patience;
            book.open.push(r);
            log.log(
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
            if let Some(r) = book.req_by_id(p) {
                let req = &mut book[r];
                if req.reservation.is_none() {
                    req.reservation = Some(res.id.clone());
                }
                // SUMO's departPos is the authority on where the person stands.
                req.pos = res.depart_pos;
            }
        }
    }
    let mut changed = Vec::new();
    let mut next = 0;
    for t in &obs.taxis {
        // Only the run's fleet: another taxi-device vehicle of the scenario is
        // SUMO's business.
        let Some(i) = book.taxi_seen_from(&t.id, &mut next) else {
            continue;
        };
        for kind in place(&mut book[i], net, t) {
            log.log(now, kind)?;
        }
        let taxi = &mut book[i];
        let prev = taxi.state;
        if prev == Some(t.state) {
            continue;
        }
        taxi.state = Some(t.state);
        changed.push(i);
        for kind in transition(book, i, prev, t.state, &t.road) {
            log.log(now, kind)?;
        }
    }
    // A ride ends when its person arrives (the person's plan ends with the ride).
    for p in &obs.arrived_persons {
        let Some(r) = book.req_by_id(p) else {
            continue;
        };
        if let ReqState::OnBoard { taxi } = book[r].state {
            book[r].state = ReqState::Delivered;
            let t = &mut book[taxi];
            t.customers.retain(|&c| c != r);
            let (id, odometer) = (t.id.clone(), t.odometer);
            let edge = net.edge(book[r].dest).id.clone();
            log.log(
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
        let Some(i) = book.taxi_by_id(v) else {
            continue;
        };
        let taxi = &mut book[i];
        if taxi.gone {
            continue;
        }
        // SUMO removed it (a dead end it could not leave, a teleport past the end
        // of its route): it has left the fleet, and is idle no longer.
        taxi.gone = true;
        let edge = taxi.road.map_or(String::new(), |e| net.edge(e).id.clone());
        log.log(
            now,
            EventKind::TaxiGone {
                taxi: taxi.id.clone(),
                edge,
                odometer: taxi.odometer,
            },
        )?;
    }
    Ok(changed)
}

/// Reads `taxis` in full where this step did not (one batch), so the book has
/// their lane position and odometer of now; for the taxis a step is about to
/// match, route or count (`backend::observe` says why a step reads less).
pub fn read_fully<S: Simulation>(
    book: &mut Book,
    net: &Network,
    sim: &mut S,
    now: f64,
    log: &mut EventLog,
    taxis: impl IntoIterator<Item = TaxiIdx>,
) -> Result<(), RunError> {
    let want: Vec<TaxiIdx> = taxis
        .into_iter()
        // Only taxis SUMO has shown: one that has not entered yet (a network that
        // cannot insert the whole fleet at once) has nothing to read.
        .filter(|&i| !book[i].gone && book[i].state.is_some() && book[i].read != Readings::All)
        .collect();
    if want.is_empty() {
        return Ok(());
    }
    let ids: Vec<String> = want.iter().map(|&i| book[i].id.clone()).collect();
    let refs: Vec<&str> = ids.iter().map(String::as_str).collect();
    let got = sim.read_taxis(&refs)?;
    for (i, t) in want.into_iter().zip(got) {
        for kind in place(&mut book[i], net, &t) {
            log.log(now, kind)?;
        }
    }
    Ok(())
}

/// The taxis whose drop-off `obs` reports (a passenger on board arrived) but whose
/// odometer it did not read: to read in full before [`observe`].
pub fn dropoffs_to_read<'o>(book: &Book, obs: &'o Observation) -> Vec<&'o str> {
    let mut out = Vec::new();
    for p in &obs.arrived_persons {
        let Some(r) = book.req_by_id(p) else {
            continue;
        };
        if let ReqState::OnBoard { taxi } = book[r].state {
            let id = &book[taxi].id;
            if let Some(t) = obs.taxis.iter().find(|t| &t.id == id) {
                if t.read != Readings::All && !out.contains(&t.id.as_str()) {
                    out.push(t.id.as_str());
                }
            }
        }
    }
    out
}

/// Where a taxi is, from SUMO's reading: on an edge, on a junction (an internal
/// edge, `:J_0`), on no road (an empty road id: SUMO is teleporting it), or on an
/// edge the taxi network lacks; its route index (`None` when SUMO gives a negative
/// one) and odometer (SUMO's "no value" while off the road keeps the last one).
/// Each spell off the road, off the network or without a route index starts with
/// a fallback event. Only what `t` read in its step is taken
/// ([`TaxiObs::read`]): a busy taxi's place is kept from its last reading.
pub fn place(taxi: &mut Taxi, net: &Network, t: &TaxiObs) -> Vec<EventKind> {
    taxi.read = t.read;
    if t.read == Readings::StateOnly {
        return Vec::new();
    }
    // A taxi seen for the first time starts every spell it is in.
    let seen = taxi.state.is_some();
    let was = (
        seen && taxi.off_road,
        seen && taxi.off_network,
        seen && !taxi.off_road && taxi.route_index.is_none(),
    );
    taxi.off_road = t.road.is_empty();
    taxi.off_network = false;
    let last = taxi.road.take();
    if !taxi.off_road && !t.road.starts_with(':') {
        // Mostly still the edge of the last reading: a comparison, not a lookup.
        match last.filter(|&e| net.edge(e).id == t.road) {
            Some(e) => taxi.road = Some(e),
            None => match net.edge_by_id(&t.road) {
                Ok(e) => taxi.road = Some(e),
                Err(_) => taxi.off_network = true,
            },
        }
    }
    if taxi.off_network {
        t.road.clone_into(&mut taxi.foreign_road);
    } else if !taxi.off_road {
        // Back on the network (or on a junction): a later spell outside gets
        // its own way back.
        taxi.routed_back = false;
    }
    taxi.route_index = usize::try_from(t.route_index).ok();
    if t.read == Readings::All {
        taxi.pos = t.lane_pos;
        if t.distance >= 0.0 {
            taxi.odometer = t.distance;
        }
    }
    let mut out = Vec::new();
    // The note is written only when a spell starts (every taxi is placed every step).
    let mut spell = |kind, now_on: bool, was_on: bool, note: &dyn Fn() -> String| {
        if now_on && !was_on {
            out.push(EventKind::Fallback {
                kind,
                taxi: t.id.clone(),
                person: String::new(),
                edge: t.road.clone(),
                note: note(),
            });
        }
    };
    spell(FallbackKind::TaxiOffRoad, taxi.off_road, was.0, &|| {
        "SUMO reports no road (teleporting)".into()
    });
    spell(
        FallbackKind::TaxiOffNetwork,
        taxi.off_network,
        was.1,
        &|| format!("edge {:?} is not in the taxi network", t.road),
    );
    spell(
        FallbackKind::RouteIndexUnknown,
        taxi.route_index.is_none() && !taxi.off_road,
        was.2,
        &|| format!("SUMO's route index is {}", t.route_index),
    );
    out
}

/// The taxi state machine: what taxi `i`, seen on `road`, does on going from
/// `prev` to `new` (its state is already `new`), and the events that says.
///
/// - first seen empty, or empty again after a ride: idle, owed a fresh path at
///   once (an earlier wait to retry is over);
/// - picking up: no longer just dispatched;
/// - occupied (or picking up while occupied) from picking up: its first assigned
///   customer is on board.
pub fn transition(
    book: &mut Book,
    i: TaxiIdx,
    prev: Option<TaxiState>,
    new: TaxiState,
    road: &str,
) -> Vec<EventKind> {
    let taxi = &mut book[i];
    let (id, odometer) = (taxi.id.clone(), taxi.odometer);
    let idle = || EventKind::TaxiIdle {
        taxi: id.clone(),
        edge: road.to_string(),
        odometer,
    };
    match (prev, new) {
        (None, TaxiState::Empty) => {
            taxi.needs_path = true;
            taxi.retry_at = None;
            vec![idle()]
        }
        (_, TaxiState::Pickup) => {
            taxi.dispatched = false;
            Vec::new()
        }
        (_, TaxiState::Occupied) | (_, TaxiState::PickupAndOccupied) => {
            taxi.dispatched = false;
            let customers = taxi.customers.clone();
            let board = customers
                .into_iter()
                .find(|&c| matches!(book[c].state, ReqState::Matched { .. }));
            let Some(c) = board else {
                return Vec::new();
            };
            book[c].state = ReqState::OnBoard { taxi: i };
            vec![EventKind::Pickup {
                taxi: id.clone(),
                person: book[c].id.clone(),
                edge: road.to_string(),
                odometer,
            }]
        }
        (Some(_), TaxiState::Empty) => {
            // After a drop-off (or a cancelled pickup) the taxi is idle again and
            // SUMO has changed its route.
            taxi.needs_path = true;
            taxi.retry_at = None;
            taxi.route = None;
            taxi.dispatched = false;
            vec![idle()]
        }
    }
}
