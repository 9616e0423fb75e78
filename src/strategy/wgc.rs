//! Wise Goose Chase (the paper's Algorithm 1) as a cruising strategy.
//!
//! Stage 1, every forecast period: the observed SUMO state becomes the initial
//! condition (waiting passengers Q_e(0), idle taxis D_e(0), occupied taxis as known
//! returns), edge travel times follow SUMO's congestion, and the RFDE system is
//! integrated over the horizon ([`crate::forecast::Forecaster`]). Stage 2, whenever
//! an idle taxi asks: the path with the least E[T_alloc] from the end of its edge
//! ([`crate::path::PathSearch`], exhaustive or beam).
//!
//! With `claims` (the default), each recommended driver then joins the competition
//! the next queries of the same forecast period see ([`HazardTable::claim`]): the
//! forecast models the other drivers as random walkers, and without the claims every
//! taxi asking before the next forecast would get the same best path and herd onto
//! it. With `claim_passengers` a claim also takes the passengers the fluid says it
//! would; with `carry_claims` a taxi still on its WGC path at the next forecast is
//! claimed along the rest of it instead of entering the forecast as a random walker
//! (it becomes one at the path's end, a known return). The guide of guided beam
//! search stays on the unclaimed forecast (it only ranks partial paths; their values
//! are read from the claimed table). Measurements: docs/wgc-cosim.md.

use crate::demand::Demand;
use crate::forecast::{
    EdgeExit, ForecastError, Forecaster, InitialState, KnownReturn, Model, Params, Rates, TripEnds,
};
use crate::net::{EdgeIdx, Network, NodeIdx};
use crate::path::{Candidates, CostToGo, HazardTable, PathParams, PathSearch, Query, Start, Tail};
use crate::scenario::{Search, WgcParams};

use super::{
    one_by_one, Ask, IdleAt, Recommendation, Snapshot, SnapshotUse, Strategy, StrategyCost,
    StrategyCtx, StrategyError, StrategyKind,
};
use crate::cosim::TaxiIdx;
use crate::path::PathError;

/// Destinations the forecast's trip returns keep. Returns cost E per destination per
/// step, and a city has hundreds of junctions (Ingolstadt: 610, a 5 s forecast
/// with all of them); two dozen reproduce where and when drivers come back.
pub const TRIP_END_SUPPORT: usize = 24;

/// The paper's R restricted to at most `max` destinations: the most popular nodes
/// first, then the others evenly spread over the node list (junction order is
/// roughly spatial in SUMO networks), the left-out mass shared by the kept
/// ordinary nodes so that the probabilities still sum to one.
pub fn trip_end_support(probs: &[f64], max: usize) -> (Vec<NodeIdx>, Vec<f64>) {
    let all: Vec<usize> = (0..probs.len()).filter(|&u| probs[u] > 0.0).collect();
    if all.len() <= max.max(1) {
        return all.iter().map(|&u| (NodeIdx(u as u32), probs[u])).unzip();
    }
    let base = all.iter().map(|&u| probs[u]).fold(f64::INFINITY, f64::min);
    let mut popular: Vec<usize> = all
        .iter()
        .copied()
        .filter(|&u| probs[u] > base * (1.0 + 1e-9))
        .collect();
    popular.sort_by(|&a, &b| probs[b].total_cmp(&probs[a]).then(a.cmp(&b)));
    popular.truncate(max.saturating_sub(1).max(1));
    let rest: Vec<usize> = all
        .iter()
        .copied()
        .filter(|u| !popular.contains(u))
        .collect();
    let slots = max - popular.len();
    let picked: Vec<usize> = (0..slots.min(rest.len()))
        .map(|i| rest[i * rest.len() / slots.min(rest.len())])
        .collect();
    let kept: f64 = popular.iter().map(|&u| probs[u]).sum();
    let share = (1.0 - kept).max(0.0) / picked.len().max(1) as f64;
    let mut out: Vec<(NodeIdx, f64)> = popular
        .iter()
        .map(|&u| (NodeIdx(u as u32), probs[u]))
        .collect();
    out.extend(picked.iter().map(|&u| (NodeIdx(u as u32), share)));
    let total: f64 = out.iter().map(|x| x.1).sum();
    out.sort_by_key(|x| x.0);
    out.into_iter().map(|(u, p)| (u, p / total)).unzip()
}

/// lambda_e(t0 + t): the demand model read from the forecast's own clock.
struct Shifted<'a> {
    demand: &'a Demand,
    t0: f64,
}

impl Rates for Shifted<'_> {
    fn fill(&self, t: f64, out: &mut [f64]) {
        self.demand.fill_rates(self.t0 + t, out);
    }
}

pub struct Wgc {
    params: WgcParams,
    path_params: PathParams,
    model: Model,
    forecaster: Forecaster,
    table: HazardTable,
    /// Guides beam search beyond its depth (plain beam missed the 1% quality target
    /// on full-length paths; see docs/BENCHMARKS.md).
    guide: CostToGo,
    search: PathSearch,
    /// Simulated time of the forecast's t = 0; `None` before the first forecast.
    t0: Option<f64>,
    next_forecast: f64,
    /// Destination nodes with their probabilities (the paper's R), for rebuilding
    /// trip times when travel times change.
    dests: (Vec<NodeIdx>, Vec<f64>),
    cost: StrategyCost,
    /// The path last recommended to each taxi (by the controller's taxi index).
    plans: Vec<Plan>,
    /// Routed taxis of the current forecast: (taxi, the edge it is on, steps until
    /// it leaves it, index of the rest of its plan), claimed once the table is built.
    carried: Vec<(TaxiIdx, EdgeIdx, usize, usize)>,
}

/// A path WGC recommended: the taxi leaves `from` onto `edges`.
#[derive(Debug, Clone, Default)]
struct Plan {
    from: Option<EdgeIdx>,
    edges: Vec<EdgeIdx>,
}

/// The destinations the forecast keeps, with their probabilities (the paper's R).
pub type TripEndSupport = (Vec<NodeIdx>, Vec<f64>);

/// The forecast model on `net` at free-flow travel times, with the demand's
/// abandonment rate and trip ends (at most [`TRIP_END_SUPPORT`] destinations);
/// shared by WGC in the co-simulation and the offline commands.
pub fn forecast_model(
    net: &Network,
    demand: &Demand,
) -> Result<(Model, TripEndSupport), ForecastError> {
    let (nodes, p) = trip_end_support(demand.destination_probs(), TRIP_END_SUPPORT);
    let free: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
    let trip_ends = TripEnds::shortest_paths(net, &free, nodes.clone(), p.clone())?;
    Ok((Model::new(net, demand.mu(), trip_ends), (nodes, p)))
}

/// The path evaluation WGC's settings ask for; `horizon` caps the tail.
pub fn path_params(epsilon: f64, tail: bool, all_prefixes: bool, horizon: f64) -> PathParams {
    PathParams {
        epsilon,
        tail: if tail {
            Tail::LastHazard { cap: horizon }
        } else {
            Tail::None
        },
        candidates: if all_prefixes {
            Candidates::AllPrefixes
        } else {
            Candidates::FullLength
        },
    }
}

/// The best path for `q` by the search `how` names: exhaustive, or beam search
/// guided by `guide` (built for the same table and parameters).
pub fn find_path(
    search: &mut PathSearch,
    net: &Network,
    table: &HazardTable,
    guide: &CostToGo,
    params: &PathParams,
    q: &Query,
    how: Search,
) -> Result<crate::path::Recommendation, PathError> {
    match how {
        Search::Exhaustive => search.exhaustive(net, table, params, q),
        Search::Beam(k) => search.beam_guided(net, table, guide, params, q, k),
    }
}

impl Wgc {
    pub fn new(params: &WgcParams, net: &Network, demand: &Demand) -> Result<Wgc, ForecastError> {
        let (model, dests) = forecast_model(net, demand)?;
        Ok(Wgc {
            path_params: path_params(
                params.epsilon,
                params.tail,
                params.all_prefixes,
                params.horizon,
            ),
            params: params.clone(),
            model,
            forecaster: Forecaster::new(),
            table: HazardTable::default(),
            guide: CostToGo::default(),
            search: PathSearch::new(),
            t0: None,
            next_forecast: 0.0,
            dests,
            cost: StrategyCost::default(),
            plans: Vec::new(),
            carried: Vec::new(),
        })
    }

    /// Where idle taxi `x` is in the plan WGC gave it, if it is still following it:
    /// the index of the first planned edge after the one it is on (`None` when it is
    /// on its plan's last edge, off its plan, or carrying plans is off).
    fn plan_rest(&self, x: &IdleAt) -> Option<usize> {
        if !(self.params.claims && self.params.carry_claims) {
            return None;
        }
        let plan = self.plans.get(x.taxi.ix())?;
        let rest = if plan.from == Some(x.edge) {
            0
        } else {
            // The latest pass if the plan crosses the edge twice (it may, after an
            // extension): the shorter rest, so claims err towards too few.
            plan.edges.iter().rposition(|&e| e == x.edge)? + 1
        };
        (rest < plan.edges.len()).then_some(rest)
    }

    /// Remembers the path recommended to `taxi` from `at_edge`: a new plan, or the
    /// extension of its current one when it starts where that one ends.
    fn remember(&mut self, taxi: TaxiIdx, at_edge: EdgeIdx, path: &[EdgeIdx]) {
        if self.plans.len() <= taxi.ix() {
            self.plans.resize_with(taxi.ix() + 1, Plan::default);
        }
        let plan = &mut self.plans[taxi.ix()];
        if plan.edges.last() != Some(&at_edge) {
            plan.from = Some(at_edge);
            plan.edges.clear();
        }
        plan.edges.extend_from_slice(path);
        // A taxi cruising long extends its plan again and again: keep its end.
        let cap = 4 * self.params.depth.max(1);
        if plan.edges.len() > cap {
            let cut = plan.edges.len() - cap / 2;
            plan.from = Some(plan.edges[cut - 1]);
            plan.edges.drain(..cut);
        }
    }

    /// Stage 1: the forecast from the observed state.
    fn forecast(
        &mut self,
        net: &Network,
        demand: &Demand,
        obs: &Snapshot,
    ) -> Result<(), ForecastError> {
        let started = std::time::Instant::now();
        if obs.travel_time.len() == net.num_edges()
            && obs.travel_time.iter().all(|t| *t > 0.0 && t.is_finite())
        {
            self.model.tau.clone_from(&obs.travel_time);
            self.model.trip_ends = TripEnds::shortest_paths(
                net,
                &obs.travel_time,
                self.dests.0.clone(),
                self.dests.1.clone(),
            )?;
        }
        let mut init = InitialState::empty(net);
        for (e, &n) in obs.waiting_on_edge.iter().enumerate() {
            init.q[e] = n as f64;
        }
        init.returns = obs
            .occupied
            .iter()
            .map(|o| KnownReturn {
                node: o.dropoff,
                time: (o.eta - obs.time).max(0.0),
                count: 1.0,
            })
            .collect();
        self.carried.clear();
        if obs.idle_exits.is_empty() {
            for (e, &n) in obs.idle_on_edge.iter().enumerate() {
                init.d[e] = n as f64;
            }
        }
        for x in &obs.idle_exits {
            if let Some(rest) = self.plan_rest(x) {
                // Routed: claimed along the rest of its plan (below), and a random
                // walker again only from the plan's end.
                let plan = &self.plans[x.taxi.ix()].edges;
                let ends = x.exit_after
                    + plan[rest..]
                        .iter()
                        .map(|e| self.model.tau[e.ix()])
                        .sum::<f64>();
                if let Some(&last) = plan.last() {
                    init.returns.push(KnownReturn {
                        node: net.edge(last).to,
                        time: ends,
                        count: 1.0,
                    });
                    let left = (x.exit_after / self.params.dt).round() as usize;
                    self.carried.push((x.taxi, x.edge, left, rest));
                    continue;
                }
            }
            if self.params.known_exits {
                init.edge_exits.push(EdgeExit {
                    edge: x.edge,
                    after: x.exit_after,
                    count: 1.0,
                });
            } else {
                init.d[x.edge.ix()] += 1.0;
            }
        }
        let rates = Shifted {
            demand,
            t0: obs.time,
        };
        let params = Params {
            dt: self.params.dt,
            horizon: self.params.horizon,
        };
        let f = self
            .forecaster
            .run(net, &self.model, &init, &rates, params)?;
        self.table.rebuild(f, self.params.hazard);
        for &(taxi, on, left, rest) in &self.carried {
            self.table.claim_from_edge(
                on,
                left,
                &self.plans[taxi.ix()].edges[rest..],
                self.path_params.epsilon,
                self.params.claim_passengers.then_some(self.model.mu),
            );
        }
        if let Search::Beam(_) = self.params.search {
            self.guide
                .rebuild(net, &self.table, &self.path_params, self.params.depth);
        }
        self.t0 = Some(obs.time);
        self.cost.forecasts += 1;
        self.cost.forecast_seconds += started.elapsed().as_secs_f64();
        Ok(())
    }
}

impl Wgc {
    /// Stage 2 for one taxi: the best path from the end of `at_edge` at `now`.
    fn next_path(
        &mut self,
        ctx: &StrategyCtx,
        taxi: TaxiIdx,
        at_edge: EdgeIdx,
        now: f64,
    ) -> Result<Recommendation, StrategyError> {
        let Some(t0) = self.t0 else {
            return Ok(Recommendation::none("no forecast yet"));
        };
        let started = std::time::Instant::now();
        // Past the horizon the table holds its last state; clamp to stay inside.
        let start_time = (now - t0).clamp(0.0, self.params.horizon);
        let q = Query {
            start: Start::AfterEdge(at_edge),
            depth: self.params.depth,
            start_time,
        };
        let found = find_path(
            &mut self.search,
            ctx.net,
            &self.table,
            &self.guide,
            &self.path_params,
            &q,
            self.params.search,
        );
        if let Ok(r) = &found {
            self.remember(taxi, at_edge, &r.edges);
        }
        if let (Ok(r), true) = (&found, self.params.claims) {
            // The same start step as the search's (floor of t / dt).
            let step = (start_time / self.table.dt()).floor() as usize;
            self.table.claim(
                step,
                &r.edges,
                self.path_params.epsilon,
                self.params.claim_passengers.then_some(self.model.mu),
            );
        }
        self.cost.queries += 1;
        self.cost.query_seconds += started.elapsed().as_secs_f64();
        match found {
            Ok(r) => Ok(Recommendation::path(r.edges, Some(r.expected_time))),
            // Nowhere to go from this edge: the taxi is left to SUMO (a fallback).
            Err(e @ (PathError::NoCandidate { .. } | PathError::NoMove)) => {
                Ok(Recommendation::none(e.to_string()))
            }
            Err(source) => Err(StrategyError::Path {
                from: ctx.net.edge(at_edge).id.clone(),
                time: now,
                source,
            }),
        }
    }
}

impl Strategy for Wgc {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Wgc
    }

    fn cost(&self) -> Option<StrategyCost> {
        Some(self.cost)
    }

    fn wants_snapshot(&self, now: f64) -> bool {
        self.t0.is_none() || now >= self.next_forecast
    }

    fn observe(
        &mut self,
        ctx: &StrategyCtx,
        snap: &Snapshot,
    ) -> Result<SnapshotUse, StrategyError> {
        self.next_forecast = snap.time + self.params.forecast_period;
        // A forecast that fails keeps the previous one (counted by the controller);
        // without a previous one WGC cannot recommend at all.
        match self.forecast(ctx.net, ctx.demand, snap) {
            Ok(()) => Ok(SnapshotUse::Used),
            Err(source) if self.t0.is_none() => Err(StrategyError::FirstForecast {
                time: snap.time,
                source,
            }),
            Err(e) => Ok(SnapshotUse::KeptPrevious {
                why: format!("forecast at t = {} s failed: {e}", snap.time),
            }),
        }
    }

    /// The asks one by one in the controller's order, each taxi's claims seen by
    /// the next.
    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError> {
        one_by_one(ctx, asks, |ctx, taxi, from, at| {
            self.next_path(ctx, taxi, from, at)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trip_end_support_keeps_popular_nodes_and_sums_to_one() {
        let mut probs = vec![1.0; 100];
        probs[7] = 5.0;
        probs[42] = 5.0;
        let total: f64 = probs.iter().sum();
        probs.iter_mut().for_each(|p| *p /= total);
        let (nodes, p) = trip_end_support(&probs, 10);
        assert_eq!(nodes.len(), 10);
        assert!(nodes.contains(&NodeIdx(7)) && nodes.contains(&NodeIdx(42)));
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Popular ones keep their probability; the others share the rest.
        let i7 = nodes.iter().position(|&u| u == NodeIdx(7)).unwrap();
        assert!((p[i7] - probs[7]).abs() < 1e-12);
        let (n_all, _) = trip_end_support(&probs, 200);
        assert_eq!(n_all.len(), 100);
    }
}
