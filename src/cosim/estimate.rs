//! Step 5, estimate (when the strategy wants a snapshot): edge travel times from
//! SUMO's current speeds, so tau_e follows congestion ([`travel_times`]), and the
//! market the forecast starts from ([`snapshot`]): waiting passengers per edge,
//! idle taxis per edge with when they leave it, occupied taxis with their drop-off
//! junction and time. Both are pure functions of what they are given.

use super::book::{Book, ReqState};
use crate::backend::EdgeStats;
use wgc_core::net::paths::Dijkstra;
use wgc_core::net::Network;
use wgc_core::strategy::market::{DriverState, Market};
use wgc_core::strategy::Snapshot;

/// SUMO's travel time per edge (its estimate is length / mean speed), kept between
/// free flow and ten times free flow (a stopped queue makes it huge); free flow
/// where SUMO has no usable value.
pub fn travel_times(net: &Network, stats: &[EdgeStats], out: &mut [f64]) {
    for (k, s) in stats.iter().enumerate() {
        let free = net.edges()[k].free_flow_time();
        out[k] = if s.travel_time.is_finite() && s.travel_time > 0.0 {
            s.travel_time.clamp(free, 10.0 * free)
        } else {
            free
        };
    }
}

/// The market at `now` from the book, as the forecast sees it: every taxi that
/// is not gone and whose place can be told, in book order, and the waiting
/// passengers.
pub fn market(book: &Book, net: &Network, now: f64) -> Market {
    let mut market = Market {
        time: now,
        ..Market::default()
    };
    for (i, t) in book.taxis() {
        if t.gone {
            continue;
        }
        // On a junction: the edge it is turning into. Nowhere when where it is
        // cannot be told (off the road or the network, no route index).
        let at = t.road.or_else(|| {
            let ri = t.position_in_route().filter(|_| t.is_placed())?;
            t.route.as_ref()?.get(ri + 1).copied()
        });
        if t.is_idle() {
            if let Some(edge) = at {
                let offset = t.road.is_some().then_some(t.pos);
                market.drivers.push((i, DriverState::Idle { edge, offset }));
            }
            continue;
        }
        // Occupied or on the way: idle again at the destination of its last
        // customer.
        let Some(&last) = t.customers.last() else {
            continue;
        };
        let pickup = match t.customers.first().map(|&c| book[c].state) {
            Some(ReqState::Matched { .. }) => Some(book[t.customers[0]].edge),
            _ => None,
        };
        let dropoff = net.edge(book[last].dest).to;
        market.drivers.push((
            i,
            DriverState::Busy {
                at,
                dropoff,
                pickup,
                eta: None,
            },
        ));
    }
    for &r in &book.open {
        if let ReqState::Waiting { .. } = book[r].state {
            market.waiting.push(book[r].edge);
        }
    }
    market
}

/// The ids of the requests waiting for a driver, as [`market`] counts them.
pub fn waiting_ids(book: &Book) -> Vec<String> {
    book.open
        .iter()
        .filter(|&&r| matches!(book[r].state, ReqState::Waiting { .. }))
        .map(|&r| book[r].id.clone())
        .collect()
}

/// The market at `now` from the book, with edge travel times `travel_time`
/// (`dijkstra` is scratch space for the occupied taxis' times to their drop-offs,
/// searched as far as `reach` seconds).
pub fn snapshot(
    book: &Book,
    net: &Network,
    travel_time: &[f64],
    dijkstra: &mut Dijkstra,
    reach: f64,
    now: f64,
) -> Snapshot {
    market(book, net, now).snapshot(net, travel_time, dijkstra, reach)
}
