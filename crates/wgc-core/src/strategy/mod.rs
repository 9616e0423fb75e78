//! Cruising strategies: where an idle taxi should drive next. Each step the
//! controller hands a strategy every idle taxi that asks ([`Ask`]: it just became
//! idle, or nears the end of its path unmatched) in one [`Strategy::recommend`]
//! call; the answer for each is a short path of edges following SUMO's
//! connections, which the controller appends to the taxi's route. How to add a
//! strategy: CONTRIBUTING.md.
//!
//! Baselines of the paper's section "Baseline Strategies": [`RandomWalk`],
//! [`Greedy`], [`HotspotGuided`], each a walk ([`walk`]) with its own choice of
//! turn. WGC implements the same trait and uses [`Strategy::observe`] to forecast
//! from the controller's [`Snapshot`].

mod greedy;
mod hotspot;
pub mod market;
mod random;
mod wgc;

pub use greedy::Greedy;
pub use hotspot::HotspotGuided;
pub use random::RandomWalk;
pub use wgc::{
    find_path, for_kind as wgc_for_kind, forecast_model, paper_strategy, path_params,
    servable_share, stand_wait, trip_end_support, ForecastDone, ForecastJob, Predicted, Stops,
    TripEndSupport, Variant, Wgc, TRIP_END_SUPPORT,
};

use crate::demand::Demand;
use crate::forecast::ForecastError;
use crate::net::{EdgeIdx, Network, NodeIdx};
use crate::scenario::{CruiseParams, Scenario};
pub use crate::scenario::{StrategyKind, UnknownStrategy};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A taxi (driver) as the strategy's caller numbers them: dense, in the order the
/// caller first saw them (the co-simulation's book, the service's registry).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TaxiIdx(pub u32);

impl TaxiIdx {
    #[inline]
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

/// A cruising taxi keeps at least this many edges ahead of it, so SUMO's
/// randomCircling never steps in (docs/sumo.md: it acts below 2 edges or 200 m);
/// asks say so in [`Ask::min_edges`].
pub const MIN_AHEAD: usize = 3;

/// What every strategy may read: the network, the demand model, and the
/// controller's current travel time per edge (free flow until a snapshot has
/// measured SUMO's congestion).
#[derive(Debug, Clone, Copy)]
pub struct StrategyCtx<'a> {
    pub net: &'a Network,
    pub demand: &'a Demand,
    /// Seconds per edge, indexed by `EdgeIdx`.
    pub travel_time: &'a [f64],
    /// The caller's time of the call, simulated or wall-clock seconds.
    pub now: f64,
}

/// An occupied taxi as the forecast sees it: where and when it will drop off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OccupiedTaxi {
    pub dropoff: NodeIdx,
    /// Expected absolute time of the drop-off, seconds; infinite when it is
    /// further than the strategy looks ([`Strategy::snapshot_reach`]).
    pub eta: f64,
}

/// The controller's estimate of the market at one time, from SUMO's observations:
/// what a strategy forecasts from (the paper's initial condition: D_e, Q_e, and
/// the known returns of occupied drivers). Not SUMO's raw
/// [`crate::backend::Observation`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    pub time: f64,
    /// Idle taxis per edge (indexed by `EdgeIdx`).
    pub idle_on_edge: Vec<u32>,
    /// Unmatched waiting passengers per edge.
    pub waiting_on_edge: Vec<u32>,
    pub occupied: Vec<OccupiedTaxi>,
    /// Current travel time estimate per edge, seconds (follows congestion).
    pub travel_time: Vec<f64>,
    /// Each idle taxi counted in `idle_on_edge`, with the seconds until it leaves
    /// its edge (known from its lane position).
    pub idle_exits: Vec<IdleAt>,
}

/// An idle taxi as observed: which one, on which edge, and when it leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdleAt {
    pub taxi: TaxiIdx,
    pub edge: EdgeIdx,
    /// Seconds until it leaves `edge`.
    pub exit_after: f64,
}

/// What a strategy made of a [`Snapshot`].
#[derive(Debug, Clone, PartialEq)]
pub enum SnapshotUse {
    /// Taken in (a forecast made, or nothing to do).
    Used,
    /// It could not be used (a forecast failed); the strategy goes on with what it
    /// had. The controller counts it as a fallback.
    KeptPrevious { why: String },
}

/// Why an idle taxi asks for a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AskReason {
    /// It just entered the network or dropped a passenger off.
    BecameIdle,
    /// It nears the end of its path unmatched.
    PathEnding,
    /// The strategy asked to replan taxis still on a path ([`Strategy::replan`]).
    Replan,
}

/// One idle taxi asking for a path: it leaves edge `from` at time `at`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ask {
    pub taxi: TaxiIdx,
    /// The edge the path starts after: the taxi's edge, or the last it is
    /// committed to.
    pub from: EdgeIdx,
    /// When the taxi is expected to leave `from`, simulated seconds.
    pub at: f64,
    pub why: AskReason,
    /// Edges the path should have at least, so that SUMO keeps enough edges ahead
    /// of the taxi ([`crate::cosim::MIN_AHEAD`]); [`one_by_one`] asks again from the
    /// end of a shorter path.
    pub min_edges: usize,
}

/// A strategy's answer to one [`Ask`]: the next edges (the first a successor of
/// `from`) and, if the strategy predicts one, E\[T_alloc\] along them in seconds.
/// An empty path means no recommendation: the controller leaves the taxi to SUMO
/// for a while and counts a fallback; `none_because` says why.
#[derive(Debug, Clone, PartialEq)]
pub struct Recommendation {
    pub path: Vec<EdgeIdx>,
    pub expected_alloc: Option<f64>,
    pub none_because: Option<String>,
    /// Seconds the taxi should first stand near the start of the path's first
    /// edge (parked, where it meets every passenger who appears on that edge
    /// ahead of it), then cruise the path; `None` to cruise at once. The
    /// controller stands at most one taxi per edge.
    pub stand: Option<f64>,
}

impl Recommendation {
    pub fn path(path: Vec<EdgeIdx>, expected_alloc: Option<f64>) -> Recommendation {
        Recommendation {
            path,
            expected_alloc,
            none_because: None,
            stand: None,
        }
    }

    /// No path, and why.
    pub fn none(why: impl Into<String>) -> Recommendation {
        Recommendation {
            path: Vec::new(),
            expected_alloc: None,
            none_because: Some(why.into()),
            stand: None,
        }
    }
}

/// A strategy's request to replan, at the step it is made: every idle taxi still
/// following a path asks again ([`AskReason::Replan`]), keeping the edge it is on
/// and `keep` more edges of its path, and one more when it is within `turn_room`
/// metres of its edge's end: a taxi told to turn elsewhere that late may find no
/// gap into the lane the new turn needs, and SUMO then halts it at the lane's end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Replan {
    pub keep: usize,
    pub turn_room: f64,
    /// The turn room applies only on edges with at least this many vehicles per
    /// km of lane (0: on every edge) ...
    pub turn_room_density: f64,
    /// ... and at least this many vehicles per lane (0: any count), which on a
    /// short edge is a queue, not one passing car.
    pub turn_room_queue: f64,
}

/// Work a strategy did in a run, for the run's report and the benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrategyCost {
    pub forecasts: usize,
    pub forecast_seconds: f64,
    pub queries: usize,
    pub query_seconds: f64,
}

/// A cruising strategy. Every call is at one step of the co-simulation, in this
/// order: [`Strategy::wants_snapshot`] and [`Strategy::observe`] (when it wants
/// one), [`Strategy::replan`], [`Strategy::recommend`] once with every taxi
/// that asks in the step, then [`Strategy::matched`] for each taxi matched in it.
/// An `Err` ends the run; a fallback the strategy can survive is a
/// [`SnapshotUse::KeptPrevious`] or an empty [`Recommendation`].
pub trait Strategy {
    fn kind(&self) -> StrategyKind;

    /// Whether the strategy wants a [`Snapshot`] at `now`; the controller builds
    /// one only then. The baselines never do.
    fn wants_snapshot(&self, _now: f64) -> bool {
        false
    }

    /// How far ahead, in seconds of travel, the strategy reads occupied taxis'
    /// returns: one further from its drop-off is given an infinite time, and
    /// the snapshot's searches stop there.
    fn snapshot_reach(&self) -> f64 {
        f64::INFINITY
    }

    /// The estimated state, at the times the strategy asked for.
    fn observe(
        &mut self,
        _ctx: &StrategyCtx,
        _snap: &Snapshot,
    ) -> Result<SnapshotUse, StrategyError> {
        Ok(SnapshotUse::Used)
    }

    /// Whether idle taxis still on a path should ask again now.
    fn replan(&mut self, _now: f64) -> Option<Replan> {
        None
    }

    /// A path for every ask, in the asks' order (one answer each). The asks come in
    /// the controller's taxi order; a strategy may assign them jointly. Baselines
    /// answer [`one_by_one`].
    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError>;

    /// `taxi` was matched at `now` (SUMO took the dispatch), after this step's
    /// recommendations.
    fn matched(&mut self, _taxi: TaxiIdx, _now: f64) {}

    /// One taxi's path from `from` at `at`, as a batch of one (for tests and
    /// offline use).
    fn recommend_one(
        &mut self,
        ctx: &StrategyCtx,
        taxi: TaxiIdx,
        from: EdgeIdx,
        at: f64,
    ) -> Result<Recommendation, StrategyError> {
        let ask = Ask {
            taxi,
            from,
            at,
            why: AskReason::BecameIdle,
            min_edges: 1,
        };
        let mut r = self.recommend(ctx, &[ask])?;
        Ok(r.pop().unwrap_or_else(|| Recommendation::none("no answer")))
    }
}

/// Answers the asks one at a time, in order: `next(ctx, taxi, from, at)` gives a
/// taxi's next edges; a path shorter than the ask's `min_edges` is extended by
/// asking again from its end (at the time the taxi gets there, by `ctx`'s travel
/// times) until it is long enough or no more comes. The first answer's
/// E\[T_alloc\] is the recommendation's.
pub fn one_by_one(
    ctx: &StrategyCtx,
    asks: &[Ask],
    mut next: impl FnMut(&StrategyCtx, TaxiIdx, EdgeIdx, f64) -> Result<Recommendation, StrategyError>,
) -> Result<Vec<Recommendation>, StrategyError> {
    asks.iter()
        .map(|a| {
            let mut rec = next(ctx, a.taxi, a.from, a.at)?;
            while !rec.path.is_empty() && rec.path.len() < a.min_edges {
                let last = *rec.path.last().expect("not empty");
                let at = a.at
                    + rec
                        .path
                        .iter()
                        .map(|e| ctx.travel_time[e.ix()])
                        .sum::<f64>();
                let more = next(ctx, a.taxi, last, at)?;
                if more.path.is_empty() {
                    break;
                }
                rec.path.extend_from_slice(&more.path);
            }
            Ok(rec)
        })
        .collect()
}

#[derive(Debug, thiserror::Error)]
pub enum StrategyError {
    /// WGC's forecast model could not be built from the network and the demand.
    #[error("WGC forecast model")]
    Model(#[source] ForecastError),
    /// `strategy.wgc.dt` is beyond the stability bound of the forecast's kernel:
    /// every forecast would fail, so the run is refused before SUMO starts.
    #[error("scenario field {field} = {dt} s")]
    Step {
        field: &'static str,
        dt: f64,
        #[source]
        source: ForecastError,
    },
    /// WGC's first forecast failed: with no forecast at all, WGC would only
    /// leave taxis to SUMO's random circling while the results say `wgc`.
    #[error("WGC's first forecast (t = {time} s) failed")]
    FirstForecast {
        time: f64,
        #[source]
        source: ForecastError,
    },
    /// A strategy that runs elsewhere (a service) failed to answer.
    #[error("{what}")]
    External {
        what: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The path search failed in a way no input should cause.
    #[error("WGC path search from edge {from} at t = {time} s")]
    Path {
        from: String,
        time: f64,
        #[source]
        source: crate::path::PathError,
    },
}

/// Random stream of the strategies' own draws (demand uses streams 1 to 4).
const STRATEGY_STREAM: u64 = 16;

/// The seeded generator a strategy draws from: the run's seed, its own stream.
pub fn strategy_rng(seed: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(STRATEGY_STREAM);
    r
}

/// A strategy as built from the one list ([`StrategyKind`]), each kind its own
/// type: what only one kind has (WGC's predictions and costs) is reached through
/// it, not through the generic [`Strategy`] trait.
pub enum Built {
    Wgc(Box<Wgc>),
    Random(RandomWalk),
    Greedy(Greedy),
    Hotspot(HotspotGuided),
}

impl Built {
    pub fn strategy(&mut self) -> &mut dyn Strategy {
        match self {
            Built::Wgc(s) => s.as_mut(),
            Built::Random(s) => s,
            Built::Greedy(s) => s,
            Built::Hotspot(s) => s,
        }
    }

    fn as_strategy(&self) -> &dyn Strategy {
        match self {
            Built::Wgc(s) => s.as_ref(),
            Built::Random(s) => s,
            Built::Greedy(s) => s,
            Built::Hotspot(s) => s,
        }
    }

    /// The WGC, when this is one.
    pub fn wgc(&self) -> Option<&Wgc> {
        match self {
            Built::Wgc(w) => Some(w),
            _ => None,
        }
    }

    pub fn wgc_mut(&mut self) -> Option<&mut Wgc> {
        match self {
            Built::Wgc(w) => Some(w),
            _ => None,
        }
    }
}

impl Strategy for Built {
    fn kind(&self) -> StrategyKind {
        self.as_strategy().kind()
    }
    fn wants_snapshot(&self, now: f64) -> bool {
        self.as_strategy().wants_snapshot(now)
    }
    fn snapshot_reach(&self) -> f64 {
        self.as_strategy().snapshot_reach()
    }
    fn observe(
        &mut self,
        ctx: &StrategyCtx,
        snap: &Snapshot,
    ) -> Result<SnapshotUse, StrategyError> {
        self.strategy().observe(ctx, snap)
    }
    fn replan(&mut self, now: f64) -> Option<Replan> {
        self.strategy().replan(now)
    }
    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError> {
        self.strategy().recommend(ctx, asks)
    }
    fn matched(&mut self, taxi: TaxiIdx, now: f64) {
        self.strategy().matched(taxi, now)
    }
}

/// Builds the cruising strategy `kind` with the scenario's parameters and seed;
/// `None` for [`StrategyKind::Sumo`], where SUMO dispatches and nobody cruises.
pub fn build(
    kind: StrategyKind,
    scenario: &Scenario,
    net: &Network,
    demand: &Demand,
) -> Result<Option<Built>, StrategyError> {
    let seed = scenario.run.seed;
    let p = &scenario.strategy;
    Ok(Some(match kind {
        StrategyKind::Wgc | StrategyKind::WgcPaper => {
            let (field, dt) = match kind {
                StrategyKind::WgcPaper => ("strategy.wgc_paper.dt", p.wgc_paper.dt),
                _ => ("strategy.wgc.dt", p.wgc.dt.resolve(net)),
            };
            Built::Wgc(Box::new(
                wgc::for_kind(kind, scenario, net, demand)
                    .unwrap_or_else(|| unreachable!("both are WGCs"))
                    .map_err(|e| match e {
                        e @ ForecastError::Unstable { .. } => StrategyError::Step {
                            field,
                            dt,
                            source: e,
                        },
                        e => StrategyError::Model(e),
                    })?,
            ))
        }
        StrategyKind::Random => Built::Random(RandomWalk::new(&p.random, seed)),
        StrategyKind::Greedy => Built::Greedy(Greedy::new(&p.greedy, seed)),
        StrategyKind::Hotspot => Built::Hotspot(HotspotGuided::new(&p.hotspot, net, demand, seed)),
        StrategyKind::Sumo => return Ok(None),
    }))
}

/// Whether turning from `from` into `to` goes straight back where it came from.
#[inline]
pub fn is_u_turn(net: &Network, from: EdgeIdx, to: EdgeIdx) -> bool {
    net.edge(to).to == net.edge(from).from
}

/// The turns a cruising taxi on `e` considers: every SUMO connection, minus U-turns
/// unless `params.u_turns` or no other turn exists.
pub fn turns(net: &Network, params: &CruiseParams, e: EdgeIdx, out: &mut Vec<EdgeIdx>) {
    out.clear();
    let succ = net.successors(e);
    if params.u_turns {
        out.extend_from_slice(succ);
        return;
    }
    out.extend(succ.iter().copied().filter(|&s| !is_u_turn(net, e, s)));
    if out.is_empty() {
        out.extend_from_slice(succ);
    }
}

/// A cruising walk of `params.path_len` edges from the end of `from`, entered at
/// time `at`: at each junction `choose(turns, t)` picks one of the [`turns`] (never
/// empty), `t` being when the taxi enters it at free flow. Stops early at a dead end.
/// The baselines are this walk with their own choice.
pub fn walk(
    net: &Network,
    params: &CruiseParams,
    from: EdgeIdx,
    at: f64,
    mut choose: impl FnMut(&[EdgeIdx], f64) -> EdgeIdx,
) -> Vec<EdgeIdx> {
    let mut path = Vec::with_capacity(params.path_len);
    let mut options = Vec::new();
    let (mut cur, mut t) = (from, at);
    for _ in 0..params.path_len {
        turns(net, params, cur, &mut options);
        if options.is_empty() {
            break;
        }
        cur = choose(&options, t);
        t += net.edge(cur).free_flow_time();
        path.push(cur);
    }
    path
}

/// Checks that `path` can be driven from `at`: each edge a SUMO connection from the
/// one before. For tests and debug assertions.
pub fn is_valid_path(net: &Network, at: EdgeIdx, path: &[EdgeIdx]) -> bool {
    let mut cur = at;
    for &e in path {
        if !net.successors(cur).contains(&e) {
            return false;
        }
        cur = e;
    }
    true
}

#[cfg(test)]
mod kind_tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_list_the_choices() {
        for k in StrategyKind::ALL {
            assert_eq!(k.name().parse::<StrategyKind>(), Ok(k));
            assert_eq!(k.to_string(), k.name());
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<StrategyKind>(&json).unwrap(), k);
        }
        let e = "teleport".parse::<StrategyKind>().unwrap_err().to_string();
        // The names from the one list, so that a new strategy keeps this true.
        assert_eq!(
            e,
            format!(
                "unknown strategy \"teleport\"; choose one of {}",
                StrategyKind::names()
            )
        );
        assert!(StrategyKind::names().starts_with("wgc, wgc-paper, random"));
        let e = serde_json::from_str::<StrategyKind>("\"WGC\"").unwrap_err();
        assert!(e.to_string().contains("unknown strategy \"WGC\""), "{e}");
    }
}
