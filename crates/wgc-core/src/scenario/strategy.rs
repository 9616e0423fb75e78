//! The strategies' parameters (`[strategy]`, `[strategy.wgc]`, ...).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::net::Network;
use crate::path::TaggedHazard;

/// How WGC searches paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Search {
    /// Every simple path of up to `depth` edges (the paper's Stage 2).
    Exhaustive,
    /// Keep the best `k` prefixes at each depth (`{ beam = 16 }`).
    Beam(usize),
}

/// How WGC serves the taxis that ask in one step (`[strategy.wgc] coordinate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coordinate {
    /// One at a time, longest idle first, each taking the best path on the table
    /// with the claims of those served before it.
    #[default]
    Sequential,
    /// Jointly: every asking taxi's best path through each of its turns, then one
    /// path each chosen greedily, the taxi that would lose most by waiting (the
    /// regret: its second-best turn's E[min(T, H)] less its best) served first, the
    /// others' values re-evaluated on the claims made so far
    /// (`strategy::wgc::assign`).
    Assign,
    /// The same candidates, served in order of their best E[min(T, H)], least
    /// first (the plain greedy of marginal gain).
    BestFirst,
}

impl Coordinate {
    pub fn name(self) -> &'static str {
        match self {
            Coordinate::Sequential => "sequential",
            Coordinate::Assign => "assign",
            Coordinate::BestFirst => "best_first",
        }
    }
}

/// The forecast's Euler step: seconds, or `"auto"`, chosen from the network by
/// [`Step::resolve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    Seconds(f64),
    Auto,
}

impl Serialize for Step {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Step::Seconds(x) => s.serialize_f64(*x),
            Step::Auto => s.serialize_str("auto"),
        }
    }
}

impl<'de> Deserialize<'de> for Step {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Step;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a step in seconds or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<Step, E> {
                Ok(Step::Seconds(x))
            }
            fn visit_i64<E: serde::de::Error>(self, x: i64) -> Result<Step, E> {
                Ok(Step::Seconds(x as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, x: u64) -> Result<Step, E> {
                Ok(Step::Seconds(x as f64))
            }
            fn visit_str<E: serde::de::Error>(self, x: &str) -> Result<Step, E> {
                match x {
                    "auto" => Ok(Step::Auto),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(x), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl Step {
    /// The coarse step `auto` takes where few edges are shorter than it ...
    pub const COARSE: f64 = 2.0;
    /// ... and the fine one elsewhere.
    pub const FINE: f64 = 0.9;
    /// The share of edges that may take less than [`Self::COARSE`] at their speed
    /// limit for `auto` to take it.
    pub const SHORT_SHARE: f64 = 0.05;

    /// The step in seconds on `net`. `auto`: an edge shorter than a step is
    /// lengthened to one (a tagged driver crosses it in a whole step), so the
    /// coarse 2 s (half the fine step's cost; no measurable change in time to
    /// allocation at 20 seeds on grid10, 10 on rand: docs/validity.md, section 4)
    /// only where at most 5 % of the edges take less than 2 s at their speed limit
    /// (grid10: none, rand: none; Ingolstadt: 31 %, so 0.9 s there).
    pub fn resolve(self, net: &Network) -> f64 {
        match self {
            Step::Seconds(s) => s,
            Step::Auto => {
                let edges = net.edges();
                let short = edges
                    .iter()
                    .filter(|e| e.free_flow_time() < Self::COARSE)
                    .count();
                if (short as f64) <= Self::SHORT_SHARE * edges.len() as f64 {
                    Self::COARSE
                } else {
                    Self::FINE
                }
            }
        }
    }

    /// The step if it is given in seconds (`None` for `auto`).
    pub fn seconds(self) -> Option<f64> {
        match self {
            Step::Seconds(s) => Some(s),
            Step::Auto => None,
        }
    }
}

impl std::fmt::Display for Step {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Step::Seconds(s) => write!(f, "{s}"),
            Step::Auto => f.write_str("auto"),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WgcParams {
    /// Forecast horizon T in seconds. A path asked for late in a forecast period
    /// reads `objective_horizon` past its start, so T must cover
    /// `objective_horizon + forecast_period` (the scenario check asks for it);
    /// 330 s covers periods up to 30 s.
    pub horizon: f64,
    /// Euler step dt in seconds, or `auto` (the default: 2 s on networks of long
    /// edges, else 0.9 s; [`Step::resolve`]). The pass kernel is exact per step
    /// for any dt; idle drivers leave a junction at rate min(1, 1/dt) per second,
    /// so a step longer than 1 s holds them there one step (forward Euler's bound).
    pub dt: Step,
    /// Maximum path length L in edges.
    pub depth: usize,
    pub search: Search,
    /// Seconds between forecasts from the observed state; after each, every idle
    /// taxi on a path is replanned. 15 s rather than 30 s: taxis turn towards
    /// passengers who appeared since sooner (about 3 s less mean time to
    /// allocation up to 1000 taxis on grid10 and rand, up to 12 s on Ingolstadt,
    /// nothing measurable from 2000; docs/validity.md), for twice the forecasts
    /// and path queries.
    pub forecast_period: f64,
    /// Survival threshold epsilon below which a path evaluation stops.
    pub epsilon: f64,
    /// Add the expected time after the path's end (the paper stops at the end).
    pub tail: bool,
    /// Let every prefix of up to `depth` edges compete, as the paper's Algorithm 1
    /// does. With the paper's objective (the survival integral up to the path's end)
    /// a prefix never scores worse than its extensions, so this picks one-edge paths;
    /// by default only full-length paths (`depth` edges, or stopped early because
    /// S < epsilon) compete, which compares like with like.
    pub all_prefixes: bool,
    /// The hazard the recommended driver sees: `one_more` counts them as one more
    /// driver, min(D+1, Q)/(D+1); `limit` is the paper's A/D with its limit 1 where
    /// D = 0 < Q, which makes any edge with a trace of forecast demand and no
    /// forecast driver look certain (1/s), so every path wins on its first edge.
    pub hazard: TaggedHazard,
    /// Sequential claims: each recommended driver joins the forecast competition
    /// (D_e along its path, weighted by its survival) that later queries in the same
    /// forecast period see, so drivers asking together spread out instead of all
    /// taking the same best path. See `HazardTable::claim` and docs/wgc-cosim.md.
    pub claims: bool,
    /// With `claims`: how the taxis asking in one step are served, `sequential`
    /// (longest idle first, each seeing the claims of those before it) or `assign`
    /// (jointly: each taxi's best path through each turn, then one path each,
    /// the taxi with the most to lose served first; see [`Coordinate`]).
    pub coordinate: Coordinate,
    /// With `claims`: a claimed driver also takes the passengers the paper's fluid
    /// says it would (only where passengers outnumber drivers).
    pub claim_passengers: bool,
    /// With `claims`: at each new forecast, taxis still following their WGC path
    /// are claimed along the rest of it (and become random walkers only at its end)
    /// instead of entering the forecast as random walkers.
    pub carry_claims: bool,
    /// Idle taxis enter the forecast with their known exit times from their edges
    /// (from SUMO's lane positions) instead of spread uniformly along them.
    pub known_exits: bool,
    /// The matching kernel: `pass` (one chance per pass of an edge, fitted to SUMO;
    /// docs/validity.md) or `paper` (A = min(D, Q) per second).
    pub kernel: KernelChoice,
    /// The pass kernel's rate constant c: a passing driver meets each waiting
    /// passenger at rate c * servable_e / tau_e.
    pub pass_rate: f64,
    /// With the pass kernel: only the part of an edge a passing taxi can still stop
    /// on counts (a taxi must be 30 m short of the passenger; short edges have
    /// little or none).
    pub servable: bool,
    /// Trip ends and occupied taxis' returns include the pick-up and drop-off stops
    /// (`fleet.pickup_duration`, `fleet.dropoff_duration`).
    pub stops: bool,
    /// The common horizon H of the objective, seconds: paths are compared by
    /// E[min(T, H)], survival carried past each path's end at the forecast's mean
    /// hazard. 0: the paper's E[T | path] to the path's end (with `tail`).
    pub objective_horizon: f64,
    /// With `carry_claims`: a carried taxi returns at its plan's end weighted by its
    /// survival along the plan; the rest return after a trip from there.
    pub carry_survival: bool,
    /// With `carry_claims` and `claim_passengers`: the passengers the carried claims
    /// of a forecast took decay once per edge, all claims' together, after the last
    /// claim, instead of claim by claim (a third of the forecast's cost on grid10 while
    /// every plan was carried; with `carry_replanned` off few claims are).
    /// Off: each claim's decay runs at once and the next claim sees it
    /// (docs/validity.md, section 4, measures the difference).
    pub merge_decays: bool,
    /// With `carry_claims` and `replan`: a taxi the replanning right after the
    /// forecast gives a new path (at least [`crate::strategy::MIN_AHEAD`] edges left
    /// of its plan) is carried as well. Off (the default): such a taxi enters the
    /// forecast as a random walker from its edge, since the replanning takes its
    /// claim back within the same step; the walker takes, for the taxis served
    /// before it, the passengers the claim took, at none of its cost (most of a
    /// forecast's at 5000 taxis). On: every plan carried (docs/validity.md,
    /// section 4).
    pub carry_replanned: bool,
    /// After each forecast every idle taxi on a path is replanned (keeping the edge
    /// it is on and `replan_keep` more), served longest idle first; otherwise a taxi
    /// asks again only near the end of its path, in the controller's order. 0 by
    /// default: measured on grid10 and the held-out network, each edge kept beyond
    /// the current one cost 7 to 10 s of mean time to allocation (docs/validity.md).
    pub replan: bool,
    pub replan_keep: usize,
    /// With `replan`: a taxi within this many metres of its edge's end keeps the
    /// next edge as well (the lane change a new turn needs); 0 for none.
    /// 100 m by default, gated by `turn_room_queue`: on grid10 it saves 4 to 6 s
    /// at 4000 and 5000 taxis (taxis told to turn late halt at lane ends) and
    /// changes nothing measurable at 100 to 2000, on rand, or on Ingolstadt
    /// (docs/validity.md, section 4).
    pub replan_turn_room: f64,
    /// With `replan_turn_room`: only on edges with at least this many vehicles per
    /// km of lane (SUMO's count at the replan), where lane changes fail; 0: always.
    pub turn_room_density: f64,
    /// With `replan_turn_room`: only on edges with at least this many vehicles per
    /// lane as well (0: any count). 4 by default: a queue on any edge, where a
    /// density gate of 10 per lane-km reads one car on Ingolstadt's 50 m edges as
    /// a jam (and cost 8 s there at 250 taxis).
    pub turn_room_queue: f64,
    /// Congestion: vehicles per second one lane lets out of an edge (0: off). A
    /// path then waits at an edge's end for `(D_e + claims) / outflow - tau_e`
    /// when its expected idle drivers exceed what the junction passes in tau_e, so
    /// that claims stop piling taxis onto a few edges (docs/validity.md).
    pub outflow_per_lane: f64,
    /// With `outflow_per_lane`: a driver that has to queue on an edge meets none of
    /// its passengers either (the drivers ahead of it take them).
    pub outflow_behind: bool,
    /// Coverage: seconds of the objective that one passenger is worth whom the
    /// driver would take and who would otherwise abandon (the objective becomes
    /// E[min(T, H)] - coverage x those passengers); 0 for the driver's own time only.
    pub coverage: f64,
    /// Seconds an asking taxi first stands near the start of its path's first
    /// edge, where no other taxi stands, when the next passenger there is
    /// expected sooner than the path's E[min(T, H)] (0: never, the paper's
    /// cruising only). Only a taxi that became idle or reached its path's end,
    /// unless `stand_replanned`. 300 s by default: paired with cruising only,
    /// from all idle, it gained 3 to 12 s from 1000 taxis on grid10, the
    /// held-out `rand` and Ingolstadt and lost nothing measurable on the cities
    /// as published; after a warm-up at 1000 taxis on grid10 it cost 2.6 s of
    /// idle time per match (docs/validity.md, section 4).
    pub stand: f64,
    /// With `stand`: a taxi given a new path by a replanning stands too.
    pub stand_replanned: bool,
    /// Report each prediction recalibrated online from the run's resolved outcomes
    /// (`calibration::online`): paths are still chosen by the model, but the
    /// E[min(T, H)] logged and shown is what the run has seen such predictions come
    /// to. The model's own value is logged beside it.
    pub recalibrate: bool,
    /// With `recalibrate`: seconds over which past outcomes fade (their weight
    /// falls by e per this many seconds), so the map follows the run out of its
    /// start-up.
    pub recalibrate_memory: f64,
    /// With `recalibrate`: the width (s) of the bins of the model's predictions,
    /// each mapped on its own.
    pub recalibrate_bin: f64,
    /// With `recalibrate`: the length (s) of the pieces of time since a path's
    /// start on which a bin's hazard of a match is constant.
    pub recalibrate_piece: f64,
    /// With `recalibrate`: pseudo-predictions per bin that behave as the model
    /// says (how many outcomes it takes to move a bin).
    pub recalibrate_prior: f64,
}

impl WgcParams {
    /// The online recalibration's settings.
    pub fn recalibration(&self) -> crate::calibration::online::Recalibration {
        crate::calibration::online::Recalibration {
            memory: self.recalibrate_memory,
            bin_width: self.recalibrate_bin,
            piece: self.recalibrate_piece,
            prior: self.recalibrate_prior,
        }
    }
}

/// The matching kernel of the forecast.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelChoice {
    Paper,
    Pass,
}

impl Default for WgcParams {
    fn default() -> Self {
        WgcParams {
            horizon: 330.0,
            dt: Step::Auto,
            depth: 8,
            search: Search::Beam(16),
            forecast_period: 15.0,
            epsilon: 1e-3,
            tail: false,
            all_prefixes: false,
            hazard: TaggedHazard::Pass,
            claims: true,
            coordinate: Coordinate::Sequential,
            claim_passengers: true,
            carry_claims: true,
            known_exits: false,
            kernel: KernelChoice::Pass,
            pass_rate: 1.0,
            servable: true,
            stops: true,
            objective_horizon: 300.0,
            carry_survival: true,
            merge_decays: true,
            carry_replanned: false,
            replan: true,
            replan_keep: 0,
            replan_turn_room: 100.0,
            turn_room_density: 0.0,
            turn_room_queue: 4.0,
            outflow_per_lane: 0.0,
            outflow_behind: false,
            coverage: 0.0,
            stand: 300.0,
            stand_replanned: true,
            recalibrate: true,
            recalibrate_memory: crate::calibration::online::DEFAULT_MEMORY,
            recalibrate_bin: crate::calibration::online::BIN_WIDTH,
            recalibrate_piece: crate::calibration::online::PIECE,
            recalibrate_prior: crate::calibration::online::PRIOR,
        }
    }
}

/// `wgc-paper`: the paper's model and Algorithm 1 with the documented minimal
/// fixes (dt below the Euler bound; by default only full-length paths compete, since
/// with every prefix the paper's objective always picks one edge). Its kernel
/// (A = min(D, Q)), hazard (A / D), objective (E[T | path] to the path's end) and
/// trip ends (no stops) are the paper's and cannot be changed; it makes no claims.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WgcPaperParams {
    pub horizon: f64,
    pub dt: f64,
    pub depth: usize,
    pub search: Search,
    pub forecast_period: f64,
    pub epsilon: f64,
    /// Every prefix competes, as Algorithm 1 literally (picks one-edge paths).
    pub all_prefixes: bool,
}

impl Default for WgcPaperParams {
    fn default() -> Self {
        WgcPaperParams {
            horizon: 600.0,
            dt: 0.9,
            depth: 8,
            search: Search::Exhaustive,
            forecast_period: 30.0,
            epsilon: 1e-3,
            all_prefixes: false,
        }
    }
}

impl WgcPaperParams {
    /// The same as a full parameter set (the paper's fixed choices filled in).
    pub fn to_wgc(&self) -> WgcParams {
        WgcParams {
            horizon: self.horizon,
            dt: Step::Seconds(self.dt),
            depth: self.depth,
            search: self.search,
            forecast_period: self.forecast_period,
            epsilon: self.epsilon,
            tail: false,
            all_prefixes: self.all_prefixes,
            hazard: TaggedHazard::Limit,
            claims: false,
            coordinate: Coordinate::Sequential,
            claim_passengers: false,
            carry_claims: false,
            known_exits: false,
            kernel: KernelChoice::Paper,
            pass_rate: 1.0,
            servable: false,
            stops: false,
            objective_horizon: 0.0,
            carry_survival: false,
            merge_decays: false,
            carry_replanned: true,
            replan: false,
            replan_keep: 1,
            replan_turn_room: 0.0,
            turn_room_density: 0.0,
            turn_room_queue: 0.0,
            outflow_per_lane: 0.0,
            outflow_behind: false,
            coverage: 0.0,
            stand: 0.0,
            stand_replanned: false,
            recalibrate: false,
            recalibrate_memory: crate::calibration::online::DEFAULT_MEMORY,
            recalibrate_bin: crate::calibration::online::BIN_WIDTH,
            recalibrate_piece: crate::calibration::online::PIECE,
            recalibrate_prior: crate::calibration::online::PRIOR,
        }
    }
}

/// Parameters of the baseline strategies (`random`, `greedy`, `hotspot`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CruiseParams {
    /// Edges per recommended path (SUMO needs at least 3 ahead of a cruising taxi).
    pub path_len: usize,
    /// Allow U-turns where another turn exists (they make demand-chasing
    /// strategies ping-pong on one edge).
    pub u_turns: bool,
}

impl Default for CruiseParams {
    fn default() -> Self {
        CruiseParams {
            path_len: 4,
            u_turns: false,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategyParams {
    /// The strategy a run uses unless `--strategy` says otherwise.
    pub name: StrategyKind,
    pub wgc: WgcParams,
    pub wgc_paper: WgcPaperParams,
    pub random: CruiseParams,
    pub greedy: CruiseParams,
    pub hotspot: CruiseParams,
}

impl Default for StrategyParams {
    fn default() -> Self {
        StrategyParams {
            name: StrategyKind::Wgc,
            wgc: WgcParams::default(),
            wgc_paper: WgcPaperParams::default(),
            random: CruiseParams::default(),
            greedy: CruiseParams::default(),
            hotspot: CruiseParams::default(),
        }
    }
}

impl WgcParams {
    /// Every setting as `<prefix>.<field>` = value, for the summary's
    /// `settings.extra` (so a summary names the exact WGC variant it came from).
    pub fn settings(&self, prefix: &str) -> Vec<(String, String)> {
        let mut out = vec![
            ("horizon", self.horizon.to_string()),
            ("dt", self.dt.to_string()),
            ("depth", self.depth.to_string()),
            ("search", format!("{:?}", self.search).to_lowercase()),
            ("forecast_period", self.forecast_period.to_string()),
            ("epsilon", self.epsilon.to_string()),
            ("hazard", format!("{:?}", self.hazard).to_lowercase()),
            ("kernel", format!("{:?}", self.kernel).to_lowercase()),
            ("objective_horizon", self.objective_horizon.to_string()),
            ("coverage", self.coverage.to_string()),
        ];
        // Listed when on, so that runs from before they existed keep their names.
        if self.stand > 0.0 {
            out.push(("stand", self.stand.to_string()));
            out.push(("stand_replanned", self.stand_replanned.to_string()));
        }
        if self.claims && self.coordinate != Coordinate::Sequential {
            out.push(("coordinate", self.coordinate.name().to_string()));
        }
        if self.outflow_per_lane > 0.0 {
            out.push(("outflow_per_lane", self.outflow_per_lane.to_string()));
            out.push(("outflow_behind", self.outflow_behind.to_string()));
        }
        if self.recalibrate {
            out.push(("recalibrate_memory", self.recalibrate_memory.to_string()));
            out.push(("recalibrate_bin", self.recalibrate_bin.to_string()));
            out.push(("recalibrate_piece", self.recalibrate_piece.to_string()));
            out.push(("recalibrate_prior", self.recalibrate_prior.to_string()));
        }
        if self.kernel == KernelChoice::Pass {
            out.push(("pass_rate", self.pass_rate.to_string()));
        }
        // Listed when on: runs from before it existed decayed claim by claim.
        if self.merge_decays && self.claims && self.carry_claims && self.claim_passengers {
            out.push(("merge_decays", "true".to_string()));
        }
        if self.replan {
            out.push(("replan_keep", self.replan_keep.to_string()));
            // Listed when off: runs from before it existed carried every plan.
            if self.claims && self.carry_claims && !self.carry_replanned {
                out.push(("carry_replanned", "false".to_string()));
            }
            if self.replan_turn_room > 0.0 {
                out.push(("replan_turn_room", self.replan_turn_room.to_string()));
                let density = self.turn_room_density.to_string();
                out.push(("turn_room_density", density));
                if self.turn_room_queue > 0.0 {
                    out.push(("turn_room_queue", self.turn_room_queue.to_string()));
                }
            }
        }
        for (k, v) in [
            ("tail", self.tail),
            ("all_prefixes", self.all_prefixes),
            ("claims", self.claims),
            ("claim_passengers", self.claim_passengers),
            ("carry_claims", self.carry_claims),
            ("known_exits", self.known_exits),
            ("servable", self.servable),
            ("stops", self.stops),
            ("carry_survival", self.carry_survival),
            ("replan", self.replan),
        ] {
            out.push((k, v.to_string()));
        }
        out.into_iter()
            .map(|(k, v)| (format!("{prefix}.{k}"), v))
            .collect()
    }
}

impl CruiseParams {
    /// Every setting as `<prefix>.<field>` = value, for the summary.
    pub fn settings(&self, prefix: &str) -> Vec<(String, String)> {
        vec![
            (format!("{prefix}.path_len"), self.path_len.to_string()),
            (format!("{prefix}.u_turns"), self.u_turns.to_string()),
        ]
    }
}

impl StrategyParams {
    /// The settings of strategy `kind` a summary names, each under the strategy's
    /// name (SUMO's own dispatch records its settings apart).
    pub fn settings(&self, kind: StrategyKind) -> Vec<(String, String)> {
        let name = kind.name();
        match kind {
            StrategyKind::Wgc => self.wgc.settings(name),
            StrategyKind::WgcPaper => self.wgc_paper.to_wgc().settings(name),
            StrategyKind::Random => self.random.settings(name),
            StrategyKind::Greedy => self.greedy.settings(name),
            StrategyKind::Hotspot => self.hotspot.settings(name),
            StrategyKind::Sumo => Vec::new(),
        }
    }

    /// The section of a strategy that walks (`[strategy.<name>]` read as
    /// [`CruiseParams`]) with its `path_len`'s name in the file, for validation.
    pub fn cruise(&self, kind: StrategyKind) -> Option<(&'static str, &CruiseParams)> {
        match kind {
            StrategyKind::Random => Some(("strategy.random.path_len", &self.random)),
            StrategyKind::Greedy => Some(("strategy.greedy.path_len", &self.greedy)),
            StrategyKind::Hotspot => Some(("strategy.hotspot.path_len", &self.hotspot)),
            StrategyKind::Wgc | StrategyKind::WgcPaper | StrategyKind::Sumo => None,
        }
    }

    /// These parameters with every strategy's but `used`'s at their defaults:
    /// what a run of `used` reads of them (`strategy::build` reads only its own
    /// section), so that runs differing only in another strategy's section are
    /// the same run.
    pub fn only(&self, used: StrategyKind) -> StrategyParams {
        let mut out = StrategyParams {
            name: self.name,
            ..Default::default()
        };
        match used {
            StrategyKind::Wgc => out.wgc = self.wgc.clone(),
            StrategyKind::WgcPaper => out.wgc_paper = self.wgc_paper.clone(),
            StrategyKind::Random => out.random = self.random.clone(),
            StrategyKind::Greedy => out.greedy = self.greedy.clone(),
            StrategyKind::Hotspot => out.hotspot = self.hotspot.clone(),
            StrategyKind::Sumo => {}
        }
        out
    }
}

/// Who decides where idle taxis go (and, for `Sumo`, who matches them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum StrategyKind {
    /// Wise Goose Chase, the improved model (docs/validity.md).
    Wgc,
    /// Wise Goose Chase as the paper states it (its kernel, hazard and Algorithm 1
    /// with the documented minimal fixes, no claims).
    WgcPaper,
    /// A uniformly random turn at every junction.
    Random,
    /// The outgoing edge with the highest arrival rate.
    Greedy,
    /// The fastest way to the nearest hotspot, then circling through hotspots.
    Hotspot,
    /// SUMO's own taxi dispatch; the controller only watches.
    Sumo,
}

impl StrategyKind {
    /// Every strategy, in the order commands list them.
    pub const ALL: [StrategyKind; 6] = [
        StrategyKind::Wgc,
        StrategyKind::WgcPaper,
        StrategyKind::Random,
        StrategyKind::Greedy,
        StrategyKind::Hotspot,
        StrategyKind::Sumo,
    ];

    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Wgc => "wgc",
            StrategyKind::WgcPaper => "wgc-paper",
            StrategyKind::Random => "random",
            StrategyKind::Greedy => "greedy",
            StrategyKind::Hotspot => "hotspot",
            StrategyKind::Sumo => "sumo",
        }
    }

    /// `wgc, wgc-paper, random, greedy, hotspot, sumo`, for messages.
    pub fn names() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
        names.join(", ")
    }

    /// One of the two WGCs.
    pub fn is_wgc(self) -> bool {
        matches!(self, StrategyKind::Wgc | StrategyKind::WgcPaper)
    }

    /// SUMO dispatches (no cruising strategy, no en-route matching by the controller).
    pub fn is_sumo_dispatch(self) -> bool {
        self == StrategyKind::Sumo
    }
}

impl fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a strategy.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown strategy {name:?}; choose one of {}", StrategyKind::names())]
pub struct UnknownStrategy {
    pub name: String,
}

impl FromStr for StrategyKind {
    type Err = UnknownStrategy;
    fn from_str(s: &str) -> Result<Self, UnknownStrategy> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownStrategy {
                name: s.to_string(),
            })
    }
}

impl TryFrom<String> for StrategyKind {
    type Error = UnknownStrategy;
    fn try_from(s: String) -> Result<Self, UnknownStrategy> {
        s.parse()
    }
}

impl From<StrategyKind> for &'static str {
    fn from(k: StrategyKind) -> &'static str {
        k.name()
    }
}
