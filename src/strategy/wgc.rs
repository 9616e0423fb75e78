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
//! it. The guide of guided beam search stays on the unclaimed forecast (it only ranks
//! partial paths; their values are read from the claimed table).

use crate::demand::scenario::{Search, WgcParams};
use crate::demand::Demand;
use crate::forecast::{
    EdgeExit, ForecastError, Forecaster, InitialState, KnownReturn, Model, Params, Rates, TripEnds,
};
use crate::net::{EdgeIdx, Network, NodeIdx};
use crate::path::{Candidates, CostToGo, HazardTable, PathParams, PathSearch, Query, Start, Tail};

use super::{Observed, Recommendation, Strategy, StrategyCost, StrategyCtx};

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
}

impl Wgc {
    pub fn new(params: &WgcParams, net: &Network, demand: &Demand) -> Result<Wgc, ForecastError> {
        let probs = demand.destination_probs();
        let (nodes, p): (Vec<NodeIdx>, Vec<f64>) = net
            .node_indices()
            .filter(|u| probs[u.ix()] > 0.0)
            .map(|u| (u, probs[u.ix()]))
            .unzip();
        let free: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
        let trip_ends = TripEnds::shortest_paths(net, &free, nodes.clone(), p.clone())?;
        let model = Model::new(net, demand.mu(), trip_ends);
        Ok(Wgc {
            path_params: PathParams {
                epsilon: params.epsilon,
                tail: if params.tail {
                    Tail::LastHazard {
                        cap: params.horizon,
                    }
                } else {
                    Tail::None
                },
                candidates: if params.all_prefixes {
                    Candidates::AllPrefixes
                } else {
                    Candidates::FullLength
                },
            },
            params: params.clone(),
            model,
            forecaster: Forecaster::new(),
            table: HazardTable::default(),
            guide: CostToGo::default(),
            search: PathSearch::new(),
            t0: None,
            next_forecast: 0.0,
            dests: (nodes, p),
            cost: StrategyCost::default(),
        })
    }

    /// Stage 1: the forecast from the observed state.
    fn forecast(
        &mut self,
        net: &Network,
        demand: &Demand,
        obs: &Observed,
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
        if self.params.known_exits && !obs.idle_exits.is_empty() {
            init.edge_exits = obs
                .idle_exits
                .iter()
                .map(|&(edge, after)| EdgeExit {
                    edge,
                    after,
                    count: 1.0,
                })
                .collect();
        } else {
            for (e, &n) in obs.idle_on_edge.iter().enumerate() {
                init.d[e] = n as f64;
            }
        }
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

impl Strategy for Wgc {
    fn name(&self) -> &str {
        "wgc"
    }

    fn cost(&self) -> Option<StrategyCost> {
        Some(self.cost)
    }

    fn wants_observation(&self, now: f64) -> bool {
        self.t0.is_none() || now >= self.next_forecast
    }

    fn observe(&mut self, ctx: &StrategyCtx, obs: &Observed) {
        self.next_forecast = obs.time + self.params.forecast_period;
        // A forecast that fails keeps the previous one; its inputs come from SUMO and
        // the scenario, both validated, so this is a broken invariant worth a report.
        if let Err(e) = self.forecast(ctx.net, ctx.demand, obs) {
            eprintln!(
                "wgc: forecast at t = {} failed, keeping the previous one: {e}",
                obs.time
            );
        }
    }

    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        _taxi: usize,
        at_edge: EdgeIdx,
        now: f64,
    ) -> Recommendation {
        let Some(t0) = self.t0 else {
            return Recommendation {
                path: Vec::new(),
                expected_alloc: None,
            };
        };
        let started = std::time::Instant::now();
        // Past the horizon the table holds its last state; clamp to stay inside.
        let start_time = (now - t0).clamp(0.0, self.params.horizon);
        let q = Query {
            start: Start::AfterEdge(at_edge),
            depth: self.params.depth,
            start_time,
        };
        let found = match self.params.search {
            Search::Exhaustive => {
                self.search
                    .exhaustive(ctx.net, &self.table, &self.path_params, &q)
            }
            Search::Beam(k) => {
                self.search
                    .beam_guided(ctx.net, &self.table, &self.guide, &self.path_params, &q, k)
            }
        };
        if let (Ok(r), true) = (&found, self.params.claims) {
            // The same start step as the search's (floor of t / dt).
            let step = (start_time / self.table.dt()).floor() as usize;
            self.table.claim(
                step,
                &r.edges,
                self.path_params.epsilon,
                self.params.claim_passengers,
            );
        }
        self.cost.queries += 1;
        self.cost.query_seconds += started.elapsed().as_secs_f64();
        match found {
            Ok(r) => Recommendation {
                path: r.edges,
                expected_alloc: Some(r.expected_time),
            },
            Err(_) => Recommendation {
                path: Vec::new(),
                expected_alloc: None,
            },
        }
    }
}
