//! Step 6, recommend: every idle taxi that asks (it just became idle, it nears the
//! end of its path unmatched, or the strategy asked to replan) in one batch to the
//! strategy, then each answer appended to the taxi's committed route. A taxi the
//! controller cannot route (SUMO will not tell its route, the route leaves the taxi
//! network, the strategy has no path) is left to SUMO for a while: a fallback.

use super::act::{Intent, Pending};
use super::book::{Book, TaxiIdx};
use super::route::{self, Committed, Keep, MIN_AHEAD};
use super::RunError;
use crate::backend::{Action, SimError, Simulation, Stop};
use crate::events::{EdgePath, EventKind, EventLog, FallbackKind};
use wgc_core::net::{EdgeIdx, Network, TaxiWorld};
use wgc_core::scenario::ControllerParams;
use wgc_core::strategy::{Ask, AskReason, Strategy, StrategyCtx};

fn fallback(kind: FallbackKind, taxi: &str, edge: &str, note: String) -> EventKind {
    EventKind::Fallback {
        kind,
        taxi: taxi.to_string(),
        person: String::new(),
        edge: edge.to_string(),
        note,
    }
}

/// Vehicles per km of lane on `e` by SUMO's last count (0 where none was read).
fn density(net: &Network, vehicles: &[i32], e: EdgeIdx) -> f64 {
    let edge = net.edge(e);
    per_lane(net, vehicles, e) / (edge.length.max(1.0) / 1000.0)
}

/// Vehicles on `e` per lane, from SUMO's count at the last snapshot.
fn per_lane(net: &Network, vehicles: &[i32], e: EdgeIdx) -> f64 {
    let n = vehicles.get(e.ix()).copied().unwrap_or(0).max(0) as f64;
    n / f64::from(net.edge(e).lanes.max(1))
}

/// The turn room a replanning taxi on `road` keeps: the strategy's where the edge
/// is as crowded as both gates ask, none elsewhere (and the full room when the
/// taxi's edge is not known, as before the gates existed).
fn turn_room(
    net: &Network,
    vehicles: &[i32],
    road: Option<EdgeIdx>,
    r: &wgc_core::strategy::Replan,
) -> f64 {
    let crowded = road.map_or(true, |e| {
        density(net, vehicles, e) >= r.turn_room_density
            && per_lane(net, vehicles, e) >= r.turn_room_queue
    });
    if crowded {
        r.turn_room
    } else {
        0.0
    }
}

/// Who asks, and what each is committed to. Reads from SUMO, in one batch, the
/// routes of the taxis the controller has none for (after a dispatch or drop-off,
/// SUMO changed them).
#[allow(clippy::too_many_arguments)]
pub fn collect_asks<S: Simulation>(
    book: &mut Book,
    net: &Network,
    sim: &mut S,
    params: &ControllerParams,
    replan: Option<wgc_core::strategy::Replan>,
    travel_time: &[f64],
    vehicles: &[i32],
    now: f64,
    log: &mut EventLog,
) -> Result<Vec<(Ask, Committed)>, RunError> {
    // Off the road, off the network or without a route index: where a taxi is
    // cannot be told (counted when the spell began); asked again once back.
    let may_ask = |t: &super::book::Taxi| t.is_idle() && !t.waits_to_retry(now) && t.is_placed();
    // The routes SUMO changed (after a dispatch or drop-off), read in one batch.
    let unknown: Vec<TaxiIdx> = book
        .taxi_indices()
        .filter(|&i| may_ask(&book[i]) && book[i].position_in_route().is_none())
        .collect();
    let ids: Vec<&str> = unknown.iter().map(|&i| book[i].id.as_str()).collect();
    let mut routes: Vec<Option<Result<Vec<String>, SimError>>> = Vec::new();
    routes.resize_with(book.num_taxis(), || None);
    for (i, r) in unknown.iter().zip(sim.vehicle_routes(&ids)?) {
        routes[i.ix()] = Some(r);
    }
    let mut askers = Vec::new();
    for i in book.taxi_indices() {
        let t = &mut book[i];
        if !may_ask(t) {
            continue;
        }
        if t.position_in_route().is_none() {
            // Read above: the same taxis, nothing between changed them.
            let Some(route) = routes[i.ix()].take() else {
                continue;
            };
            let edges = match route {
                Ok(r) => r,
                Err(e @ SimError::Refused { .. }) => {
                    t.retry_at = Some(now + params.retry_after_refusal);
                    let kind = FallbackKind::RouteUnreadable;
                    log.log(now, fallback(kind, &t.id, "", e.to_string()))?;
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            // Only what lies ahead matters: the edges passed (a way back in, say)
            // are SUMO's history.
            let from = t.route_index.unwrap_or(0).min(edges.len());
            let parsed: Result<Vec<EdgeIdx>, &String> = edges[from..]
                .iter()
                .map(|e| net.edge_by_id(e).map_err(|_| e))
                .collect();
            match parsed {
                Ok(r) if !r.is_empty() => {
                    t.route = Some(r);
                    t.route_base = from;
                    t.route_off = false;
                }
                other => {
                    // A route through edges taxis may not use: leave it to SUMO,
                    // and count the taxi once however often it asks again.
                    t.retry_at = Some(now + params.retry_after_foreign_route);
                    if std::mem::replace(&mut t.route_off, true) {
                        continue;
                    }
                    let note = match other {
                        Err(e) => format!("its route runs through {e:?}"),
                        Ok(_) => "its route is empty".into(),
                    };
                    let kind = FallbackKind::RouteOffNetwork;
                    log.log(now, fallback(kind, &t.id, "", note))?;
                    continue;
                }
            }
        }
        let (Some(ri), Some(route)) = (t.position_in_route(), t.route.as_deref()) else {
            // SUMO's route index lies outside even the route it just gave.
            t.route = None;
            continue;
        };
        let (why, keep) = if t.needs_path {
            t.stand = None;
            (AskReason::BecameIdle, Keep::Current)
        } else if route::ahead(ri, route) < MIN_AHEAD {
            (AskReason::PathEnding, Keep::Rest)
        } else if let Some(r) = replan.filter(|_| !t.stands(now)) {
            let turn_room = turn_room(net, vehicles, t.road, &r);
            (
                AskReason::Replan,
                Keep::More {
                    edges: r.keep,
                    turn_room,
                },
            )
        } else {
            continue;
        };
        askers.push((i, why, keep));
    }
    // When they leave their committed edges depends on where on the edge they are.
    super::observe::read_fully(book, net, sim, now, log, askers.iter().map(|a| a.0))?;
    let mut asks = Vec::with_capacity(askers.len());
    for (i, why, keep) in askers {
        let t = &book[i];
        let (Some(ri), Some(route)) = (t.position_in_route(), t.route.as_deref()) else {
            continue;
        };
        let c = route::committed(net, t, ri, route, keep, travel_time, now);
        let ask = Ask {
            taxi: i,
            from: c.last(),
            at: c.leaves_at,
            why,
            min_edges: c.min_path_edges(),
        };
        asks.push((ask, c));
    }
    Ok(asks)
}

/// Idle taxis found outside the taxis' world (an edge of the whole taxi network
/// that `net` lacks): each spell outside, one `route_back` fallback, and the
/// quickest way back in where `world` knows one (else the taxi is SUMO's: no road
/// leads back from where it is).
pub fn route_back(
    book: &mut Book,
    world: Option<&TaxiWorld>,
    now: f64,
    log: &mut EventLog,
    pending: &mut Pending,
) -> Result<(), RunError> {
    for i in book.taxi_indices() {
        let t = &mut book[i];
        let lost = t.is_idle() && t.off_network && !t.off_road && t.route_index.is_some();
        if !lost || t.routed_back || t.waits_to_retry(now) {
            continue;
        }
        t.routed_back = true;
        let back = world.and_then(|w| w.route_back(&t.foreign_road));
        let note = match &back {
            Some(edges) => format!(
                "edge {:?} is outside the taxis' world; routed back in via {}",
                t.foreign_road,
                edges[1..].join(" ")
            ),
            None => format!(
                "edge {:?} is outside the taxis' world and no road leads back in; left to SUMO",
                t.foreign_road
            ),
        };
        let kind = FallbackKind::RouteBack;
        log.log(now, fallback(kind, &t.id, &t.foreign_road, note))?;
        if let Some(edges) = back {
            // The way back is not a path of the network's: once in, the taxi's
            // route is read from SUMO and it asks for a fresh path.
            t.route = None;
            t.needs_path = true;
            pending.push(
                Action::SetRoute {
                    veh: t.id.clone(),
                    edges,
                },
                Intent::RouteBack { taxi: i },
            );
        }
    }
    Ok(())
}

/// Asks the strategy once for every taxi in `asks` and queues the new routes;
/// each recommendation is logged once SUMO took its route ([`super::act`]).
#[allow(clippy::too_many_arguments)]
pub fn recommend<S: Simulation>(
    book: &mut Book,
    net: &Network,
    world: Option<&TaxiWorld>,
    strategy: &mut dyn Strategy,
    ctx: &StrategyCtx,
    sim: &mut S,
    params: &ControllerParams,
    vehicles: &[i32],
    now: f64,
    log: &mut EventLog,
    pending: &mut Pending,
) -> Result<(), RunError> {
    route_back(book, world, now, log, pending)?;
    let replan = strategy.replan(now);
    let tt = ctx.travel_time;
    let asked = collect_asks(book, net, sim, params, replan, tt, vehicles, now, log)?;
    if asked.is_empty() {
        return Ok(());
    }
    let asks: Vec<Ask> = asked.iter().map(|(a, _)| *a).collect();
    let recs = strategy.recommend(ctx, &asks)?;
    if recs.len() != asks.len() {
        return Err(RunError::Answers {
            strategy: strategy.kind(),
            asked: asks.len(),
            answered: recs.len(),
        });
    }
    for ((ask, committed), rec) in asked.into_iter().zip(recs) {
        let i: TaxiIdx = ask.taxi;
        let t = &mut book[i];
        if rec.path.is_empty() {
            t.retry_at = Some(now + params.retry_after_no_path);
            let why = rec.none_because.unwrap_or_else(|| "an empty path".into());
            let kind = FallbackKind::NoRecommendation;
            log.log(now, fallback(kind, &t.id, &net.edge(ask.from).id, why))?;
            continue;
        }
        let new_route = committed.then(&rec.path);
        let ids: Vec<String> = new_route.iter().map(|e| net.edge(*e).id.clone()).collect();
        let path_ids = EdgePath::from_ids(rec.path.iter().map(|e| net.edge(*e).id.as_str()));
        // SUMO keeps the passed edges in front: the new route starts at the taxi's
        // route index.
        t.route_base = t.route_index.unwrap_or(0);
        t.route = Some(new_route);
        t.needs_path = false;
        let veh = t.id.clone();
        pending.push(
            Action::SetRoute {
                veh: veh.clone(),
                edges: ids,
            },
            Intent::Route {
                taxi: i,
                recommended: EventKind::Recommendation {
                    taxi: t.id.clone(),
                    path: path_ids,
                    expected_alloc: rec.expected_alloc,
                },
            },
        );
        let first = rec.path[0];
        let e = net.edge(first);
        // A standing taxi meets only passengers a match margin ahead of it: the
        // edge needs some kerb beyond that (10 m) to be worth standing on.
        let room = params.stand_at + params.match_margin + 10.0;
        let stand = rec.stand.filter(|&s| s > 0.0);
        if let Some(secs) = stand.filter(|_| e.length >= room && !book.stand_taken(first, now)) {
            // Until it may still be standing: it reaches the edge after its
            // committed ones (a minute's slack), then stands `secs`.
            book[i].stand = Some((first, ask.at + secs + 60.0));
            book.stands.insert(first, i);
            pending.push(
                Action::SetStop {
                    veh,
                    stop: Stop {
                        edge: e.id.clone(),
                        pos: params.stand_at,
                        lane: e.taxi_lane.try_into().unwrap_or(u8::MAX),
                        duration: secs,
                        parking: true,
                    },
                },
                Intent::Stand {
                    taxi: i,
                    edge: e.id.clone(),
                },
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_is_vehicles_per_km_of_lane() {
        // 100 m edges with one lane each.
        let net = Network::grid(3, 100.0, 10.0, false).unwrap();
        let e = EdgeIdx(0);
        let mut vehicles = vec![0; net.num_edges()];
        vehicles[0] = 3;
        let lanes = f64::from(net.edge(e).lanes);
        assert!((density(&net, &vehicles, e) - 30.0 / lanes).abs() < 1e-9);
        assert!((per_lane(&net, &vehicles, e) - 3.0 / lanes).abs() < 1e-9);
        // No count read yet: no vehicles, so no turn room where a density is asked.
        assert_eq!(density(&net, &[], e), 0.0);
    }

    #[test]
    fn turn_room_needs_both_gates() {
        // 100 m one-lane edges: one car is 10 per lane-km already.
        let net = Network::grid(3, 100.0, 10.0, false).unwrap();
        let (e, lanes) = (EdgeIdx(0), f64::from(net.edge(EdgeIdx(0)).lanes));
        let mut vehicles = vec![0; net.num_edges()];
        let replan = |density: f64, queue: f64| wgc_core::strategy::Replan {
            keep: 0,
            turn_room: 100.0,
            turn_room_density: density,
            turn_room_queue: queue * lanes,
        };
        vehicles[0] = lanes as i32;
        assert_eq!(
            turn_room(&net, &vehicles, Some(e), &replan(10.0, 0.0)),
            100.0
        );
        // One car per lane passes the density gate but is no queue of three.
        assert_eq!(turn_room(&net, &vehicles, Some(e), &replan(10.0, 3.0)), 0.0);
        vehicles[0] = 3 * lanes as i32;
        assert_eq!(
            turn_room(&net, &vehicles, Some(e), &replan(10.0, 3.0)),
            100.0
        );
        assert_eq!(turn_room(&net, &vehicles, Some(e), &replan(31.0, 3.0)), 0.0);
        // Ungated: always; taxi's edge unknown: the full room.
        assert_eq!(turn_room(&net, &[], Some(e), &replan(0.0, 0.0)), 100.0);
        assert_eq!(turn_room(&net, &[], None, &replan(50.0, 5.0)), 100.0);
    }
}
