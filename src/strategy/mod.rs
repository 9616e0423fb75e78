//! Cruising strategies: where an idle taxi should drive next. A strategy answers
//! with a short path of edges that follows SUMO's connections from the taxi's edge;
//! the co-simulation loop appends it to the taxi's route and asks again when the
//! taxi nears its end unmatched.
//!
//! Baselines of the paper's section "Baseline Strategies": [`RandomWalk`],
//! [`Greedy`], [`HotspotGuided`]. WGC itself implements the same trait and uses the
//! [`Strategy::observe`] hook to forecast from the observed state.

mod greedy;
mod hotspot;
mod kind;
mod random;
mod wgc;

pub use greedy::Greedy;
pub use hotspot::HotspotGuided;
pub use kind::{StrategyKind, UnknownStrategy};
pub use random::RandomWalk;
pub use wgc::{trip_end_support, Wgc, TRIP_END_SUPPORT};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::demand::Demand;
use crate::forecast::ForecastError;
use crate::net::{EdgeIdx, Network, NodeIdx};
use crate::scenario::{CruiseParams, Scenario};

/// What every strategy may read: the network and the demand model.
#[derive(Debug, Clone, Copy)]
pub struct StrategyCtx<'a> {
    pub net: &'a Network,
    pub demand: &'a Demand,
}

/// An occupied taxi as the forecast sees it: where and when it will drop off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OccupiedTaxi {
    pub dropoff: NodeIdx,
    /// Expected absolute time of the drop-off, seconds.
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
    /// The controller's dense taxi index (as in [`Strategy::recommend`]).
    pub taxi: usize,
    pub edge: EdgeIdx,
    /// Seconds until it leaves `edge`.
    pub exit_after: f64,
}

/// A strategy's answer: the next edges (the first is a successor of the taxi's
/// edge; empty only when the edge has no successor) and, if the strategy predicts
/// one, E\[T_alloc\] along it in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Recommendation {
    pub path: Vec<EdgeIdx>,
    pub expected_alloc: Option<f64>,
}

/// Work a strategy did in a run, for the run's report and the benchmarks.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrategyCost {
    pub forecasts: usize,
    pub forecast_seconds: f64,
    pub queries: usize,
    pub query_seconds: f64,
}

/// A cruising strategy.
pub trait Strategy {
    /// The `--strategy` name.
    fn name(&self) -> &str;

    /// Whether the strategy wants [`Strategy::observe`] called at `now`; the loop
    /// builds a [`Snapshot`] only then. The baselines never do.
    fn wants_observation(&self, _now: f64) -> bool {
        false
    }

    /// The observed state, at the times the strategy asked for.
    fn observe(&mut self, _ctx: &StrategyCtx, _obs: &Snapshot) {}

    /// What the strategy's own computation cost so far, if it tracks it.
    fn cost(&self) -> Option<StrategyCost> {
        None
    }

    /// The next edges for idle `taxi` (the controller's dense taxi index) on
    /// `at_edge` at time `now`.
    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        taxi: usize,
        at_edge: EdgeIdx,
        now: f64,
    ) -> Recommendation;
}

#[derive(Debug, thiserror::Error)]
pub enum StrategyError {
    /// WGC's forecast model could not be built from the network and the demand.
    #[error("WGC forecast model")]
    Model(#[from] ForecastError),
}

/// Random stream of the strategies' own draws (demand uses streams 1 to 4).
const STRATEGY_STREAM: u64 = 16;

/// The seeded generator a strategy draws from: the run's seed, its own stream.
pub fn strategy_rng(seed: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(STRATEGY_STREAM);
    r
}

/// Builds the cruising strategy `kind` with the scenario's parameters and seed;
/// `None` for [`StrategyKind::Sumo`], where SUMO dispatches and nobody cruises.
pub fn build(
    kind: StrategyKind,
    scenario: &Scenario,
    net: &Network,
    demand: &Demand,
) -> Result<Option<Box<dyn Strategy>>, StrategyError> {
    let seed = scenario.run.seed;
    let p = &scenario.strategy;
    Ok(Some(match kind {
        StrategyKind::Wgc => Box::new(Wgc::new(&p.wgc, net, demand)?),
        StrategyKind::Random => Box::new(RandomWalk::new(&p.random, seed)),
        StrategyKind::Greedy => Box::new(Greedy::new(&p.greedy, seed)),
        StrategyKind::Hotspot => Box::new(HotspotGuided::new(&p.hotspot, net, demand, seed)),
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
