//! The strategies' parameters (`[strategy]`, `[strategy.wgc]`, ...).

use serde::{Deserialize, Serialize};

use crate::path::TaggedHazard;
use crate::strategy::StrategyKind;

/// How WGC searches paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Search {
    /// Every simple path of up to `depth` edges (the paper's Stage 2).
    Exhaustive,
    /// Keep the best `k` prefixes at each depth (`{ beam = 16 }`).
    Beam(usize),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WgcParams {
    /// Forecast horizon T in seconds.
    pub horizon: f64,
    /// Euler step dt in seconds. Forward Euler keeps the queues non-negative only
    /// when dt (mu + 1) <= 1 (the node outflow runs at rate 1/s), so 1 s is too long.
    pub dt: f64,
    /// Maximum path length L in edges.
    pub depth: usize,
    pub search: Search,
    /// Seconds between forecasts from the observed state.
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
}

impl Default for WgcParams {
    fn default() -> Self {
        WgcParams {
            horizon: 600.0,
            dt: 0.9,
            depth: 8,
            search: Search::Exhaustive,
            forecast_period: 30.0,
            epsilon: 1e-3,
            tail: false,
            all_prefixes: false,
            hazard: TaggedHazard::OneMore,
            claims: true,
            claim_passengers: true,
            carry_claims: true,
            known_exits: false,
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
    pub random: CruiseParams,
    pub greedy: CruiseParams,
    pub hotspot: CruiseParams,
}

impl Default for StrategyParams {
    fn default() -> Self {
        StrategyParams {
            name: StrategyKind::Wgc,
            wgc: WgcParams::default(),
            random: CruiseParams::default(),
            greedy: CruiseParams::default(),
            hotspot: CruiseParams::default(),
        }
    }
}

impl WgcParams {
    /// Every setting as `wgc.<field>` = value, for the summary's `settings.extra`
    /// (so a summary names the exact WGC variant it came from).
    pub fn settings(&self) -> Vec<(String, String)> {
        let mut out = vec![
            ("wgc.horizon".to_string(), self.horizon.to_string()),
            ("wgc.dt".into(), self.dt.to_string()),
            ("wgc.depth".into(), self.depth.to_string()),
            (
                "wgc.search".into(),
                format!("{:?}", self.search).to_lowercase(),
            ),
            (
                "wgc.forecast_period".into(),
                self.forecast_period.to_string(),
            ),
            (
                "wgc.hazard".into(),
                format!("{:?}", self.hazard).to_lowercase(),
            ),
        ];
        for (k, v) in [
            ("wgc.tail", self.tail),
            ("wgc.all_prefixes", self.all_prefixes),
            ("wgc.claims", self.claims),
            ("wgc.claim_passengers", self.claim_passengers),
            ("wgc.carry_claims", self.carry_claims),
            ("wgc.known_exits", self.known_exits),
        ] {
            out.push((k.into(), v.to_string()));
        }
        out
    }
}

impl StrategyParams {
    /// The settings of strategy `kind` worth naming in a summary.
    pub fn settings(&self, kind: StrategyKind) -> Vec<(String, String)> {
        match kind {
            StrategyKind::Wgc => self.wgc.settings(),
            _ => Vec::new(),
        }
    }
}
