//! Step 6, recommend: every idle taxi that asks (it just became idle, it nears the
//! end of its path unmatched, or the strategy asked to replan) in one batch to the
//! strategy, then each answer appended to the taxi's committed route.

use super::act::{Intent, Pending};
use super::book::{Book, TaxiIdx};
use super::route::{self, Committed, Keep, MIN_AHEAD};
use super::RunError;
use crate::backend::{Action, SimError, Simulation};
use crate::events::{EventKind, EventLog};
use crate::net::{EdgeIdx, Network};
use crate::scenario::ControllerParams;
use crate::strategy::{Ask, AskReason, Strategy, StrategyCtx};

/// Who asks, and what each is committed to. May read a taxi's route from SUMO
/// when the controller has none (after a dispatch or drop-off, SUMO changed it).
pub fn collect_asks<S: Simulation>(
    book: &mut Book,
    net: &Network,
    sim: &mut S,
    params: &ControllerParams,
    replan: Option<usize>,
    travel_time: &[f64],
    now: f64,
) -> Result<Vec<(Ask, Committed)>, RunError> {
    let mut asks = Vec::new();
    for i in book.taxi_indices() {
        let t = &mut book[i];
        if !t.is_idle() {
            continue;
        }
        if t.waits_to_retry(now) {
            continue;
        }
        if t.route.is_none() || t.route.as_ref().is_some_and(|r| t.route_index >= r.len()) {
            let edges = match sim.vehicle_route(&t.id) {
                Ok(r) => r,
                Err(SimError::Refused { .. }) => {
                    t.retry_at = Some(now + params.retry_after_refusal);
                    continue;
                }
                Err(e) => return Err(e.into()),
            };
            let parsed: Option<Vec<EdgeIdx>> =
                edges.iter().map(|e| net.edge_by_id(e).ok()).collect();
            match parsed {
                Some(r) if !r.is_empty() => t.route = Some(r),
                // A route through edges taxis may not use: leave it to SUMO.
                _ => {
                    t.retry_at = Some(now + params.retry_after_foreign_route);
                    continue;
                }
            }
        }
        let route = t.route.as_deref().expect("route was just set");
        let (why, keep) = if t.needs_path {
            (AskReason::BecameIdle, Keep::Current)
        } else if route::ahead(t, route) < MIN_AHEAD {
            (AskReason::PathEnding, Keep::Rest)
        } else if let Some(k) = replan {
            (AskReason::Replan, Keep::More(k))
        } else {
            continue;
        };
        let c = route::committed(net, t, route, keep, travel_time, now);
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

/// Asks the strategy once for every taxi in `asks` and queues the new routes.
#[allow(clippy::too_many_arguments)]
pub fn recommend<S: Simulation>(
    book: &mut Book,
    net: &Network,
    strategy: &mut dyn Strategy,
    ctx: &StrategyCtx,
    sim: &mut S,
    params: &ControllerParams,
    now: f64,
    log: &mut EventLog,
    pending: &mut Pending,
) -> Result<(), RunError> {
    let replan = strategy.replan(now).map(|r| r.keep);
    let asked = collect_asks(book, net, sim, params, replan, ctx.travel_time, now)?;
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
            continue;
        }
        let new_route = committed.then(&rec.path);
        let ids: Vec<String> = new_route.iter().map(|e| net.edge(*e).id.clone()).collect();
        let path_ids: Vec<String> = rec.path.iter().map(|e| net.edge(*e).id.clone()).collect();
        t.route = Some(new_route);
        t.route_index = 0;
        t.needs_path = false;
        pending.push(
            Action::SetRoute {
                veh: t.id.clone(),
                edges: ids,
            },
            Intent::Route { taxi: i },
        );
        log.log(
            now,
            EventKind::Recommendation {
                taxi: t.id.clone(),
                path: path_ids,
                expected_alloc: rec.expected_alloc,
            },
        )?;
    }
    Ok(())
}
