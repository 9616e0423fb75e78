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
//! (it becomes one at the path's end, a known return), unless the replanning that
//! follows will give it a new path (then it is a walker from its edge, unless
//! `carry_replanned`); with `merge_decays` the
//! passengers those carried claims took decay per edge, all claims' together. The
//! guide of guided beam search stays on the unclaimed forecast (it only ranks
//! partial paths; their values are read from the claimed table). Measurements:
//! docs/wgc-cosim.md.

mod assign;
mod claims;
mod model;
mod predict;

pub use model::{
    forecast_model, servable_share, trip_end_support, Stops, TripEndSupport, TRIP_END_SUPPORT,
};
pub use predict::Predicted;

use crate::calibration::online::OnlineCalibrator;
use crate::calibration::{CalibrationLog, ForecastBins, LoggedPrediction};
use crate::demand::{Demand, PICKUP_MARGIN};
use crate::forecast::{ForecastError, Forecaster, Model};
use crate::net::{EdgeIdx, Network};
use crate::path::{
    Candidates, CostToGo, HazardTable, PathError, PathParams, PathSearch, Query, Start, Tail,
};
use crate::scenario::{Coordinate, Scenario, Search, WgcParams};

use super::{
    Ask, AskReason, Recommendation, Replan, Snapshot, SnapshotUse, Strategy, StrategyCost,
    StrategyCtx, StrategyError, StrategyKind, TaxiIdx,
};
use claims::{Carried, Plans};
use model::Forecasting;
use predict::{forecast_bins, BinsLayout, Predictions};

/// Which WGC: the improved model (`wgc`) or the paper's (`wgc-paper`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    Improved,
    Paper,
}

impl Variant {
    pub fn kind(self) -> StrategyKind {
        match self {
            Variant::Improved => StrategyKind::Wgc,
            Variant::Paper => StrategyKind::WgcPaper,
        }
    }
    pub fn name(self) -> &'static str {
        self.kind().name()
    }
    pub fn of(kind: StrategyKind) -> Option<Variant> {
        match kind {
            StrategyKind::Wgc => Some(Variant::Improved),
            StrategyKind::WgcPaper => Some(Variant::Paper),
            _ => None,
        }
    }
    /// The effective parameters of this variant in `scenario`.
    pub fn params(self, scenario: &Scenario) -> WgcParams {
        match self {
            Variant::Improved => scenario.strategy.wgc.clone(),
            Variant::Paper => scenario.strategy.wgc_paper.to_wgc(),
        }
    }
}

/// The WGC of `kind` (`wgc` or `wgc-paper`) for a scenario; `None` for another
/// strategy.
pub fn for_kind(
    kind: StrategyKind,
    scenario: &Scenario,
    net: &Network,
    demand: &Demand,
) -> Option<Result<Wgc, ForecastError>> {
    let v = Variant::of(kind)?;
    let stops = Stops {
        pickup: scenario.fleet.pickup_duration,
        dropoff: scenario.fleet.dropoff_duration,
    };
    Some(Wgc::new(v, &v.params(scenario), net, demand, stops))
}

/// `wgc-paper` for a scenario.
pub fn paper_strategy(
    scenario: &Scenario,
    net: &Network,
    demand: &Demand,
) -> Result<Wgc, ForecastError> {
    for_kind(StrategyKind::WgcPaper, scenario, net, demand)
        .unwrap_or_else(|| unreachable!("wgc-paper is a WGC"))
}

/// Expected seconds at `t` until a passenger appears on `e` whom a taxi standing
/// [`crate::scenario::controller::STAND_AT`] metres into it can meet (at least the
/// match margin ahead of it): one over their rate; infinite where none can appear.
pub fn stand_wait(demand: &Demand, e: EdgeIdx, t: f64) -> f64 {
    let (lo, hi) = demand.pickup_span(e);
    let from = crate::scenario::controller::STAND_AT + PICKUP_MARGIN;
    let share = if hi > lo {
        ((hi - from.max(lo)) / (hi - lo)).clamp(0.0, 1.0)
    } else if lo >= from {
        1.0
    } else {
        0.0
    };
    let rate = share * demand.rate(e, t);
    if rate > 0.0 {
        1.0 / rate
    } else {
        f64::INFINITY
    }
}

/// The paper's path evaluation with the offline commands' choices; `horizon` caps
/// the tail.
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
        horizon: None,
        coverage: 0.0,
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

/// Stage 2's part: the forecast laid out for paths, claims included, and the
/// search over it.
struct Paths {
    table: HazardTable,
    /// Guides beam search beyond its depth (plain beam missed the 1% quality target
    /// on full-length paths; see docs/BENCHMARKS.md).
    guide: CostToGo,
    search: PathSearch,
    params: PathParams,
}

impl Paths {
    /// The best path for `q` on the current table, by the search `how` names.
    fn find(
        &mut self,
        net: &Network,
        q: &Query,
        how: Search,
    ) -> Result<crate::path::Recommendation, PathError> {
        find_path(
            &mut self.search,
            net,
            &self.table,
            &self.guide,
            &self.params,
            q,
            how,
        )
    }

    fn new(params: &WgcParams, net: &Network) -> Paths {
        let horizon = (params.objective_horizon > 0.0).then_some(params.objective_horizon);
        Paths {
            table: Self::empty_table(params, net),
            guide: CostToGo::default(),
            search: PathSearch::new(),
            params: PathParams {
                epsilon: params.epsilon,
                tail: if horizon.is_some() {
                    Tail::MeanHazard
                } else if params.tail {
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
                horizon,
                coverage: params.coverage,
            },
        }
    }

    /// A table with `params`' settings, to be rebuilt from a forecast.
    fn empty_table(params: &WgcParams, net: &Network) -> HazardTable {
        let mut table = HazardTable::default();
        table.set_merged_decays(params.merge_decays);
        if params.outflow_per_lane > 0.0 {
            let per_lane = params.outflow_per_lane;
            let outflow = net.edges().iter().map(|e| per_lane * e.lanes.max(1) as f64);
            table.set_outflow(outflow.collect(), params.outflow_behind);
        }
        table
    }
}

/// When each taxi's idle spell began, as WGC saw it (its first ask), for the
/// order in which the asks of a step are served.
#[derive(Debug, Default)]
struct IdleSince(Vec<f64>);

impl IdleSince {
    /// The order in which the asks of one step are served: `wgc-paper` in the
    /// caller's order (taxi index), as the paper's one-query-at-a-time WGC would;
    /// `wgc` longest idle first, then by where and when the path starts, never by
    /// taxi id (taxis alike in all of these are interchangeable).
    fn order(&mut self, variant: Variant, asks: &[Ask], now: f64) -> Vec<usize> {
        let since = &mut self.0;
        for a in asks {
            let i = a.taxi.ix();
            if since.len() <= i {
                since.resize(i + 1, f64::NAN);
            }
            if a.why == AskReason::BecameIdle || since[i].is_nan() {
                since[i] = now;
            }
        }
        let mut order: Vec<usize> = (0..asks.len()).collect();
        if variant == Variant::Improved {
            order.sort_by(|&x, &y| {
                let (a, b) = (&asks[x], &asks[y]);
                since[a.taxi.ix()]
                    .total_cmp(&since[b.taxi.ix()])
                    .then(a.at.total_cmp(&b.at))
                    .then(a.from.cmp(&b.from))
            });
        }
        order
    }

    /// When `taxi`'s idle spell began as of the latest [`Self::order`].
    fn since(&self, taxi: TaxiIdx) -> f64 {
        self.0.get(taxi.ix()).copied().unwrap_or(f64::NAN)
    }
}

/// WGC as a [`Strategy`]: a part per job, composed here.
pub struct Wgc {
    variant: Variant,
    params: WgcParams,
    /// Stage 1: the model and its latest forecast.
    fc: Forecasting,
    /// Stage 2: the path table and the search.
    paths: Paths,
    /// The plans given out, and the claims the latest forecast carries.
    plans: Plans,
    carried: Carried,
    /// What a forecast job borrows, given back when it is installed: the
    /// integration's workspace and a table and guide to rebuild, so that queries
    /// can go on reading the current ones meanwhile.
    spare: Option<Spare>,
    /// The predictions reported, and their record.
    predictions: Predictions,
    idle_since: IdleSince,
    /// The forecast after which WGC last asked for a replan.
    replanned_at: f64,
    cost: StrategyCost,
}

impl Wgc {
    pub fn new(
        variant: Variant,
        params: &WgcParams,
        net: &Network,
        demand: &Demand,
        stops: Stops,
    ) -> Result<Wgc, ForecastError> {
        let fc = Forecasting::new(params, net, demand, stops)?;
        let paths = Paths::new(params, net);
        let predictions = Predictions::new(params, net, fc.model.servable.clone());
        Ok(Wgc {
            variant,
            params: params.clone(),
            fc,
            paths,
            plans: Plans::default(),
            carried: Carried::default(),
            spare: Some(Spare {
                forecaster: Forecaster::new(),
                table: Paths::empty_table(params, net),
                guide: CostToGo::default(),
            }),
            predictions,
            idle_since: IdleSince::default(),
            replanned_at: f64::NEG_INFINITY,
            cost: StrategyCost::default(),
        })
    }

    /// What WGC's own computation cost so far.
    pub fn cost(&self) -> StrategyCost {
        self.cost
    }

    /// Every prediction and forecast so far, for the calibration instrument.
    pub fn calibration_log(&self) -> &CalibrationLog {
        self.predictions.log()
    }

    /// Simulated time of the latest forecast's t = 0; `None` before the first.
    pub fn forecast_time(&self) -> Option<f64> {
        self.fc.t0
    }

    /// [`Strategy::observe`] in two parts, for a caller that runs the forecast
    /// itself (say on another thread): the clocks moved to the snapshot's time and
    /// the job to run.
    pub fn begin_observe(&mut self, demand: &Demand, snap: &Snapshot) -> ForecastJob {
        self.fc.next = snap.time + self.params.forecast_period;
        self.predictions.advance(snap.time);
        self.forecast_job(demand, snap)
    }

    /// The job of [`Wgc::begin_observe`] for the snapshot of `time`, done: a
    /// forecast that failed keeps the previous one (the caller counts it); with
    /// no previous one WGC cannot recommend at all.
    pub fn end_observe(
        &mut self,
        time: f64,
        done: ForecastDone,
    ) -> Result<SnapshotUse, StrategyError> {
        match self.install(done) {
            Ok(()) => Ok(SnapshotUse::Used),
            Err(source) if self.fc.t0.is_none() => {
                Err(StrategyError::FirstForecast { time, source })
            }
            Err(e) => Ok(SnapshotUse::KeptPrevious {
                why: format!("forecast at t = {time} s failed: {e}"),
            }),
        }
    }

    /// When the next forecast is due.
    pub fn next_forecast(&self) -> f64 {
        self.fc.next
    }

    /// The parameters it runs with.
    pub fn params(&self) -> &WgcParams {
        &self.params
    }

    /// The online recalibration's state, when it recalibrates (to keep it
    /// across restarts).
    pub fn recalibration_state(&self) -> Option<&OnlineCalibrator> {
        self.predictions.online()
    }

    /// Puts back a recalibration state kept from an earlier run of the same
    /// settings.
    pub fn restore_recalibration(&mut self, state: OnlineCalibrator) {
        self.predictions.restore_online(state);
    }

    /// Forgets the oldest logged predictions beyond the latest `keep_predictions`
    /// and the oldest forecasts beyond the latest `keep_forecasts` (at least the
    /// latest is kept), for a caller that runs without end, such as a service:
    /// the log otherwise grows by a forecast's bins every period and by a record
    /// per prediction. Returns how many predictions were dropped. What WGC
    /// decides does not depend on the log.
    pub fn trim_log(&mut self, keep_predictions: usize, keep_forecasts: usize) -> usize {
        self.predictions
            .trim(keep_predictions, keep_forecasts.max(1))
    }

    /// Takes the predictions and forecasts logged since the last drain out of the
    /// log, for a caller that keeps them elsewhere (a run writes them to disk as it
    /// goes, so its memory does not grow by a forecast's bins every period); the
    /// log keeps its horizon and layout. What WGC decides does not depend on it.
    pub fn drain_log(&mut self) -> (Vec<LoggedPrediction>, Vec<ForecastBins>) {
        self.predictions.drain()
    }

    /// The latest forecast's bins (mean waiting passengers, idle drivers and
    /// allocations per edge and bin), if any was made.
    pub fn latest_forecast(&self) -> Option<&ForecastBins> {
        self.predictions.log().forecasts.forecasts.last()
    }

    /// Stage 1: the forecast from the observed state, made and installed at once.
    #[cfg(test)]
    fn forecast(
        &mut self,
        net: &Network,
        demand: &Demand,
        obs: &Snapshot,
    ) -> Result<(), ForecastError> {
        let job = self.forecast_job(demand, obs);
        self.install(job.run(net))
    }

    /// Stage 1's first part: everything the forecast from `obs` needs, taken or
    /// copied out of the strategy, so that [`ForecastJob::run`] (the costly part)
    /// can run while the strategy goes on answering queries from the forecast it
    /// has; [`Wgc::install`] then puts the new one in place. A query answered
    /// meanwhile claims on the old forecast only.
    pub fn forecast_job(&mut self, demand: &Demand, obs: &Snapshot) -> ForecastJob {
        let spare = self.spare.take().unwrap_or_else(|| Spare {
            forecaster: Forecaster::new(),
            table: HazardTable::default(),
            guide: CostToGo::default(),
        });
        ForecastJob {
            params: self.params.clone(),
            model: self.fc.model.clone(),
            dt: self.fc.dt,
            stops: self.fc.stops,
            dests: self.fc.dests.clone(),
            plans: self.plans.clone(),
            path_params: self.paths.params,
            layout: self.predictions.bins_layout(),
            demand: demand.clone(),
            obs: obs.clone(),
            spare,
        }
    }

    /// Stage 1's last part: a finished forecast in place of the current one.
    pub fn install(&mut self, done: ForecastDone) -> Result<(), ForecastError> {
        let ForecastDone {
            result,
            mut forecaster,
            mut spare_table,
            mut spare_guide,
        } = done;
        let outcome = match result {
            Ok(made) => {
                // The new forecast's trajectories and table in place, the old
                // ones the next job's to overwrite.
                std::mem::swap(&mut self.fc.forecaster, &mut forecaster);
                std::mem::swap(&mut self.paths.table, &mut spare_table);
                if let Some(guide) = made.guide {
                    spare_guide = Some(std::mem::replace(&mut self.paths.guide, guide));
                }
                self.fc.model = made.model;
                self.carried = made.carried;
                self.predictions.push_forecast(made.bins);
                self.fc.t0 = Some(made.t0);
                self.cost.forecasts += 1;
                self.cost.forecast_seconds += made.seconds;
                Ok(())
            }
            Err(e) => Err(e),
        };
        self.spare = Some(Spare {
            forecaster,
            table: spare_table,
            guide: spare_guide.unwrap_or_default(),
        });
        outcome
    }

    /// Stage 2 for one taxi: the best path from the end of `at_edge`, which it
    /// leaves at `at`.
    fn next_path(
        &mut self,
        ctx: &StrategyCtx,
        taxi: TaxiIdx,
        at_edge: EdgeIdx,
        at: f64,
    ) -> Result<Recommendation, StrategyError> {
        let Some(t0) = self.fc.t0 else {
            return Ok(Recommendation::none("no forecast yet"));
        };
        let started = std::time::Instant::now();
        // A taxi given a new plan (not an extension of its current one) gives up
        // the claim its old plan carried into this forecast.
        if !self.plans.extends(taxi, at_edge) {
            self.carried.give_up(taxi, &mut self.paths.table);
        }
        // Past the horizon the table holds its last state; clamp to stay inside.
        let start_time = (at - t0).clamp(0.0, self.params.horizon);
        let q = Query {
            start: Start::AfterEdge(at_edge),
            depth: self.params.depth,
            start_time,
        };
        let p = &mut self.paths;
        let found = p.find(ctx.net, &q, self.params.search);
        if let Ok(r) = &found {
            let step = (start_time / p.table.dt()).floor() as usize;
            self.take(ctx, taxi, at_edge, at, step, &r.edges, r.expected_time);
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
                time: at,
                source,
            }),
        }
    }

    /// `taxi` takes `edges` from the end of `at_edge`, which it leaves at `at`
    /// (forecast step `step`), for the objective `expected`: the plan remembered
    /// with its survival per edge and the prediction logged, both on the table
    /// as the search saw it, and then, with `claims`, its claim.
    #[allow(clippy::too_many_arguments)]
    fn take(
        &mut self,
        ctx: &StrategyCtx,
        taxi: TaxiIdx,
        at_edge: EdgeIdx,
        at: f64,
        step: usize,
        edges: &[EdgeIdx],
        expected: f64,
    ) {
        let p = &mut self.paths;
        // Before this driver's own claim: the table as the search saw it.
        let mut survive = Vec::with_capacity(edges.len());
        let mut walk = crate::path::Progress::start(step);
        for &e in edges {
            let before = walk.survival;
            walk.advance(&p.table, e, 1e-12);
            survive.push(if before > 0.0 {
                walk.survival / before
            } else {
                0.0
            });
        }
        self.plans
            .remember(self.params.depth, taxi, at_edge, edges, &survive);
        let made = ctx.now.min(at);
        self.predictions
            .predict(&p.table, step, edges, taxi, at, made, expected);
        if self.params.claims {
            // The same start step as the search's (floor of t / dt).
            p.table.claim(
                step,
                edges,
                p.params.epsilon,
                self.params.claim_passengers.then_some(self.fc.model.mu),
            );
        }
    }

    /// Standing beats cruising where the next passenger on the path's first edge
    /// is expected sooner than the path's own E[min(T, H)].
    fn stand(&self, ctx: &StrategyCtx, ask: &Ask, rec: &Recommendation) -> Option<f64> {
        let p = &self.params;
        if p.stand <= 0.0 || (!p.stand_replanned && ask.why == AskReason::Replan) {
            return None;
        }
        let (first, cruise) = (*rec.path.first()?, rec.expected_alloc?);
        (stand_wait(ctx.demand, first, ask.at) < cruise).then_some(p.stand)
    }
}

/// What a forecast job borrows from the strategy and gives back.
struct Spare {
    forecaster: Forecaster,
    table: HazardTable,
    guide: CostToGo,
}

/// Stage 1 detached from the strategy ([`Wgc::forecast_job`]): owns everything it
/// reads, so it can run on another thread.
pub struct ForecastJob {
    params: WgcParams,
    model: Model,
    dt: f64,
    stops: f64,
    dests: TripEndSupport,
    plans: Plans,
    path_params: PathParams,
    layout: BinsLayout,
    demand: Demand,
    obs: Snapshot,
    spare: Spare,
}

/// A forecast made: what [`Wgc::install`] puts in place.
struct Made {
    model: Model,
    carried: Carried,
    guide: Option<CostToGo>,
    bins: ForecastBins,
    t0: f64,
    seconds: f64,
}

/// A finished [`ForecastJob`], for [`Wgc::install`].
pub struct ForecastDone {
    result: Result<Made, ForecastError>,
    forecaster: Forecaster,
    spare_table: HazardTable,
    spare_guide: Option<CostToGo>,
}

impl ForecastJob {
    /// Integrates the forecast and lays it out for paths, the carried claims
    /// claimed on it.
    pub fn run(self, net: &Network) -> ForecastDone {
        let ForecastJob {
            params,
            model,
            dt,
            stops,
            dests,
            plans,
            path_params,
            layout,
            demand,
            obs,
            spare,
        } = self;
        let Spare {
            mut forecaster,
            mut table,
            mut guide,
        } = spare;
        let started = std::time::Instant::now();
        let mut fc = Forecasting {
            model,
            forecaster: Forecaster::new(),
            dt,
            stops,
            dests,
            t0: None,
            next: 0.0,
        };
        std::mem::swap(&mut fc.forecaster, &mut forecaster);
        let result = (|| {
            fc.follow_traffic(net, &obs)?;
            let mut init = fc.initial_state(net, &obs, params.stops);
            let carried = plans.place_idle(net, &params, &fc.model, fc.dt, &obs, &mut init);
            let f = fc.run(net, &init, &demand, obs.time, params.horizon)?;
            table.rebuild(f, params.hazard);
            let carried = plans.claim_carried(
                carried,
                &mut table,
                path_params.epsilon,
                params.claim_passengers.then_some(fc.model.mu),
            );
            let guide = match params.search {
                Search::Beam(_) => {
                    guide.rebuild(net, &table, &path_params, params.depth);
                    Some(std::mem::take(&mut guide))
                }
                Search::Exhaustive => None,
            };
            let bins = forecast_bins(
                layout,
                &table,
                fc.forecaster.forecast(),
                &fc.model,
                obs.time,
            );
            Ok((carried, guide, bins))
        })();
        std::mem::swap(&mut fc.forecaster, &mut forecaster);
        let result = result.map(|(carried, guide, bins)| Made {
            model: fc.model,
            carried,
            guide,
            bins,
            t0: obs.time,
            seconds: started.elapsed().as_secs_f64(),
        });
        let keep_guide = match &result {
            Ok(m) if m.guide.is_some() => None,
            _ => Some(guide),
        };
        ForecastDone {
            result,
            forecaster,
            spare_table: table,
            spare_guide: keep_guide,
        }
    }
}

impl Strategy for Wgc {
    fn kind(&self) -> StrategyKind {
        self.variant.kind()
    }

    fn matched(&mut self, taxi: TaxiIdx, now: f64) {
        self.predictions.matched(taxi, now);
    }

    fn wants_snapshot(&self, now: f64) -> bool {
        self.fc.t0.is_none() || now >= self.fc.next
    }

    /// The forecast's horizon and a minute: a return later than the horizon
    /// is outside every step of the forecast, whatever its time (the minute
    /// covers the rounding to steps).
    fn snapshot_reach(&self) -> f64 {
        self.params.horizon + 60.0
    }

    fn observe(
        &mut self,
        ctx: &StrategyCtx,
        snap: &Snapshot,
    ) -> Result<SnapshotUse, StrategyError> {
        let job = self.begin_observe(ctx.demand, snap);
        self.end_observe(snap.time, job.run(ctx.net))
    }

    /// With `replan`: right after each new forecast, every idle taxi on a path asks
    /// again, keeping `replan_keep` edges beyond the one it is on.
    fn replan(&mut self, now: f64) -> Option<Replan> {
        let fresh = self.fc.t0.is_some_and(|t0| t0 > self.replanned_at);
        if self.params.replan && fresh {
            self.replanned_at = self.fc.t0.unwrap_or(now);
            Some(Replan {
                keep: self.params.replan_keep,
                turn_room: self.params.replan_turn_room,
                turn_room_density: self.params.turn_room_density,
                turn_room_queue: self.params.turn_room_queue,
            })
        } else {
            None
        }
    }

    /// The asks in [`IdleSince::order`], each taxi's claims seen by the next; a
    /// path shorter than an ask's `min_edges` is extended from its end.
    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError> {
        if self.assigns() {
            return self.recommend_assigned(ctx, asks);
        }
        let mut out: Vec<Option<Recommendation>> = vec![None; asks.len()];
        for i in self.idle_since.order(self.variant, asks, ctx.now) {
            let a = &asks[i];
            let rec = self.next_path(ctx, a.taxi, a.from, a.at)?;
            out[i] = Some(self.finish(ctx, a, rec)?);
        }
        Ok(out
            .into_iter()
            .map(|r| r.unwrap_or_else(|| Recommendation::none("not served")))
            .collect())
    }
}

impl Wgc {
    /// Whether the asks of a step are assigned jointly ([`assign`]) rather than
    /// served one at a time.
    fn assigns(&self) -> bool {
        self.variant == Variant::Improved
            && self.params.claims
            && self.params.coordinate != Coordinate::Sequential
    }

    /// The rest of an ask's answer once its path is chosen: a path shorter than
    /// the ask's `min_edges` extended from its end (each extension a query of its
    /// own, claimed in turn), and whether the taxi first stands.
    fn finish(
        &mut self,
        ctx: &StrategyCtx,
        a: &Ask,
        mut rec: Recommendation,
    ) -> Result<Recommendation, StrategyError> {
        while !rec.path.is_empty() && rec.path.len() < a.min_edges {
            let last = *rec.path.last().expect("not empty");
            let at = a.at
                + rec
                    .path
                    .iter()
                    .map(|e| ctx.travel_time[e.ix()])
                    .sum::<f64>();
            let more = self.next_path(ctx, a.taxi, last, at)?;
            if more.path.is_empty() {
                break;
            }
            rec.path.extend_from_slice(&more.path);
        }
        rec.stand = self.stand(ctx, a, &rec);
        Ok(rec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forecast::TripEnds;
    use crate::net::NodeIdx;
    use crate::strategy::IdleAt;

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

    #[test]
    fn trip_ends_from_observed_travel_times_keep_the_stops() {
        let net = Network::grid(4, 200.0, 10.0, false).unwrap();
        let s = Scenario::default();
        let demand = Demand::resolve(&s, &net, "grid4").unwrap();
        let stops = Stops {
            pickup: 5.0,
            dropoff: 60.0,
        };
        let mut wgc = Wgc::new(Variant::Improved, &s.strategy.wgc, &net, &demand, stops).unwrap();
        let ne = net.num_edges();
        let tt: Vec<f64> = net
            .edges()
            .iter()
            .map(|e| 1.5 * e.free_flow_time())
            .collect();
        let snap = Snapshot {
            time: 0.0,
            idle_on_edge: vec![0; ne],
            waiting_on_edge: vec![0; ne],
            travel_time: tt.clone(),
            ..Snapshot::default()
        };
        wgc.forecast(&net, &demand, &snap).unwrap();
        let (dests, probs) = wgc.fc.dests.clone();
        let bare = TripEnds::shortest_paths(&net, &tt, dests, probs).unwrap();
        let e = EdgeIdx(3);
        assert_eq!(wgc.fc.model.trip_ends.tau(e, 0), bare.tau(e, 0) + 65.0);
        assert_eq!(wgc.fc.model.trip_ends, bare.with_stops(65.0));
    }

    #[test]
    fn only_taxis_that_keep_their_plan_are_carried() {
        let net = Network::grid(5, 200.0, 10.0, false).unwrap();
        let s = Scenario::default();
        let demand = Demand::resolve(&s, &net, "grid5").unwrap();
        let ne = net.num_edges();
        let tt: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
        let ctx = StrategyCtx {
            net: &net,
            demand: &demand,
            travel_time: &tt,
            now: 0.0,
        };
        let snap = |time: f64, at: [(EdgeIdx, f64); 2]| {
            let mut s = Snapshot {
                time,
                idle_on_edge: vec![0; ne],
                waiting_on_edge: (0..ne).map(|e| (e % 3) as u32).collect(),
                travel_time: tt.clone(),
                ..Snapshot::default()
            };
            for (i, (edge, exit_after)) in at.into_iter().enumerate() {
                s.idle_on_edge[edge.ix()] += 1;
                s.idle_exits.push(IdleAt {
                    taxi: TaxiIdx(i as u32),
                    edge,
                    exit_after,
                });
            }
            s
        };
        for carry in [false, true] {
            let mut p = s.strategy.wgc.clone();
            p.carry_replanned = carry;
            let mut wgc = Wgc::new(Variant::Improved, &p, &net, &demand, Stops::default()).unwrap();
            let start = [(EdgeIdx(0), 5.0), (EdgeIdx(7), 5.0)];
            wgc.observe(&ctx, &snap(10.0, start)).unwrap();
            let asks: Vec<Ask> = start
                .iter()
                .enumerate()
                .map(|(i, &(from, exit))| Ask {
                    taxi: TaxiIdx(i as u32),
                    from,
                    at: 10.0 + exit,
                    why: AskReason::BecameIdle,
                    min_edges: crate::strategy::MIN_AHEAD,
                })
                .collect();
            let recs = wgc.recommend(&ctx, &asks).unwrap();
            assert!(recs
                .iter()
                .all(|r| r.path.len() >= crate::strategy::MIN_AHEAD));
            // Taxi 0 is still on its first edge: its whole plan is ahead, and the
            // replanning gives it a new one (a walker, not a claim). Taxi 1 is on
            // its plan's last but one edge: it keeps its plan and asks for more at
            // its end.
            let p1 = &recs[1].path;
            assert!(wgc.wants_snapshot(40.0));
            wgc.observe(&ctx, &snap(40.0, [start[0], (p1[p1.len() - 2], 5.0)]))
                .unwrap();
            let carried: Vec<u32> = wgc.carried.records.keys().map(|t| t.0).collect();
            let want = if carry { vec![0, 1] } else { vec![1] };
            let mut got = carried.clone();
            got.sort();
            assert_eq!(got, want, "carry_replanned = {carry}");
            assert_eq!(wgc.carried.records.len(), want.len());
            // Not carried, taxi 0 is a random walker on its edge.
            let walkers = wgc.fc.forecaster.forecast().d(0)[start[0].0.ix()];
            assert_eq!(walkers, if carry { 0.0 } else { 1.0 });
        }
    }
}
