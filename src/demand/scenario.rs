//! The scenario file (`*.wgc.toml`): fleet, demand, patience, destinations, strategy
//! parameters and run settings. Every field has a default, so a file names only what
//! it changes; unknown fields are errors, so a typo never passes silently.
//!
//! The demand model is the paper's synthetic setup (section "Experiments and
//! Observations"): hotspot edges with raised arrival rates, cold edges with none,
//! uniform base rates on the rest, and a sinusoidal perturbation on all of them.
//! [`super::Demand`] binds it to a network.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::path::TaggedHazard;

use super::DemandError;

/// A whole scenario. `Scenario::default()` is the grid10 setup of
/// `nets/grid10.wgc.toml`; [`Scenario::paper`] is the paper's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The taxis and how they enter SUMO.
    pub fleet: Fleet,
    /// Where and when passengers ask for rides.
    pub demand: DemandSpec,
    /// How long a passenger waits for a match before abandoning.
    pub patience: Patience,
    /// Where rides go (the paper's R_{e->u}).
    pub destinations: Destinations,
    /// Parameters of each cruising strategy.
    pub strategy: StrategyParams,
    /// SUMO's own taxi dispatch, used by the `sumo` strategy and by replays.
    pub sumo: SumoSettings,
    /// Background traffic the run adds (for sumocfgs that bring none).
    pub background: Background,
    /// Simulated time and the seed.
    pub run: RunParams,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fleet {
    /// Number of taxis.
    pub size: usize,
    /// Departures are spread evenly over `[0, depart_spread)` seconds; 0 puts every
    /// taxi in at t = 0 (they are placed apart on their edges, so SUMO inserts them
    /// at once).
    pub depart_spread: f64,
    /// Seconds a taxi stands to pick a passenger up (`device.taxi.pickUpDuration`,
    /// SUMO's default 0).
    pub pickup_duration: f64,
    /// Seconds a taxi stands to drop a passenger off (`device.taxi.dropOffDuration`,
    /// SUMO's default 60).
    pub dropoff_duration: f64,
}

impl Default for Fleet {
    fn default() -> Self {
        Fleet {
            size: 1000,
            depart_spread: 0.0,
            pickup_duration: 0.0,
            dropoff_duration: 60.0,
        }
    }
}

/// A set of edges: named, or drawn from the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EdgePick {
    /// These SUMO edge ids (`{ edges = ["A0A1", "B3B4"] }`).
    Edges(Vec<String>),
    /// This many edges drawn at random from the seed (`{ count = 8 }`).
    Count(usize),
    /// This fraction of the usable edges, drawn from the seed (`{ fraction = 0.2 }`).
    Fraction(f64),
}

/// A set of junctions with popularity weights: named, or drawn from the seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NodePick {
    /// These SUMO junction ids, each with `Destinations::weight`.
    Nodes(Vec<String>),
    /// Junctions with their own weights (`{ weighted = { E5 = 10.0, B2 = 3.0 } }`).
    Weighted(BTreeMap<String, f64>),
    /// This many junctions drawn from the seed, each with `Destinations::weight`.
    Count(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
}

/// The time profile shared by all edges: lambda_e(t) = base_e (1 + a sin(2 pi t / P + phi)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sinusoid {
    /// Relative amplitude a in [0, 1] (0 = constant rates; 1 = rates touch zero).
    pub amplitude: f64,
    /// Period P in seconds.
    pub period: f64,
    /// Phase phi in radians.
    pub phase: f64,
}

impl Default for Sinusoid {
    fn default() -> Self {
        Sinusoid {
            amplitude: 0.3,
            period: 600.0,
            phase: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemandSpec {
    /// Hotspot edges: their rate is `hotspot_rate` instead of a base rate.
    pub hotspots: EdgePick,
    /// Requests per second on each hotspot edge, before the sinusoid and `scale`.
    pub hotspot_rate: f64,
    /// Cold edges: no requests at all. Drawn from the edges that are not hotspots.
    pub cold: EdgePick,
    /// Every other edge draws its base rate (requests per second) uniformly from
    /// `[lo, hi]`, from the seed.
    pub base_rate: Range,
    /// The temporal perturbation applied to every edge.
    pub sinusoid: Sinusoid,
    /// Multiplies every rate: the one knob for the demand level.
    pub scale: f64,
    /// Metres kept clear at each end of an edge when placing a passenger or a taxi
    /// (clamped to a quarter of a short edge). Keeps pickups away from junctions.
    pub position_margin: f64,
    /// Seed for the spatial layout (hotspots, cold edges, base rates, popular
    /// destinations); when absent, `run.seed` is used, so each seed is a new city.
    pub layout_seed: Option<u64>,
    /// Where requests fall: `edge` (every rate is per edge) or `kerb` (every rate is
    /// per 100 m of kerb, the stretch of an edge where a cruising taxi can still stop
    /// for a passenger; see `Demand::kerb`).
    pub placement: Placement,
    /// With `placement = "kerb"`: edges with less kerb than this (metres) get no
    /// requests, and cannot be hotspots.
    pub min_kerb: f64,
    /// Requests from a trip file (CSV, see `demand::trips`) instead of the rates
    /// above; a relative path is relative to the scenario file.
    pub requests: Option<PathBuf>,
    /// Seconds subtracted from the trip file's times (28800 starts a run at 08:00).
    pub time_offset: f64,
    /// Metres a trip-file point (lon/lat or x/y) may lie from the nearest lane it
    /// can be put on; farther rows are dropped.
    pub max_snap: f64,
    /// What the strategies know of lambda_e(t): `oracle` (the true rates),
    /// `learned` (estimated from the requests seen so far in the run) or `history`
    /// (fitted to the requests of `history`).
    pub knowledge: Knowledge,
    /// With `knowledge = "history"`: a run's `requests.csv` or a trip file; a
    /// relative path is relative to the scenario file.
    pub history: Option<PathBuf>,
    /// The estimator behind `learned` and `history`.
    pub estimate: EstimateParams,
}

/// What the strategies know of the arrival rates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Knowledge {
    /// The true lambda_e(t) of the demand model (for a trip file: the file's own
    /// requests, binned, i.e. hindsight).
    #[default]
    Oracle,
    /// Estimated online from the requests seen so far.
    Learned,
    /// Fitted to another day's requests (`demand.history`).
    History,
}

impl Knowledge {
    pub fn name(self) -> &'static str {
        match self {
            Knowledge::Oracle => "oracle",
            Knowledge::Learned => "learned",
            Knowledge::History => "history",
        }
    }
}

/// The rate estimator (`demand::estimate`): lambda_e(t) = lambda_e * g(bin of t),
/// each shrunk towards the network mean where little has been seen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimateParams {
    /// Width of the time bins of the profile g, seconds.
    pub bin: f64,
    /// Prior strength, seconds of pseudo-observation: an edge's estimate is
    /// (n_e + s m_e) / (T + s) for n_e requests seen in T seconds and prior rate
    /// m_e (the network mean, per edge or per 100 m of kerb).
    pub prior_seconds: f64,
    /// Prior strength of each time bin's factor, in requests.
    pub prior_requests: f64,
    /// Hotspots of an estimate (for `hotspot`): the edges whose rate is at least
    /// this many times the mean of the edges with demand...
    pub hotspot_factor: f64,
    /// ... at most this many, highest first.
    pub max_hotspots: usize,
}

impl Default for EstimateParams {
    fn default() -> Self {
        EstimateParams {
            bin: 300.0,
            prior_seconds: 300.0,
            prior_requests: 20.0,
            hotspot_factor: 3.0,
            max_hotspots: 12,
        }
    }
}

/// Background traffic a run adds to whatever its sumocfg brings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Background {
    /// Vehicles entering per hour, spread over the run (0: none).
    pub vehicles_per_hour: f64,
    /// `uniform` (our trips: Poisson departures, origins and destinations drawn
    /// from the edges in proportion to their length, routed by SUMO's `duarouter`)
    /// or `random_trips` (SUMO's `randomTrips.py --validate`).
    pub generator: BackgroundGenerator,
    /// The background vehicles' vClass.
    pub vclass: String,
    /// Straight-line metres between a trip's origin and destination, at least.
    pub min_distance: f64,
    /// More arguments for `randomTrips.py` (e.g. `["--fringe-factor", "5"]`).
    pub random_trips_args: Vec<String>,
}

impl Default for Background {
    fn default() -> Self {
        Background {
            vehicles_per_hour: 0.0,
            generator: BackgroundGenerator::Uniform,
            vclass: "passenger".into(),
            min_distance: 300.0,
            random_trips_args: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundGenerator {
    #[default]
    Uniform,
    RandomTrips,
}

/// How requests are spread over edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Each usable edge draws its own rate; passengers stand anywhere
    /// `position_margin` clear of the edge's ends.
    #[default]
    Edge,
    /// Rates per 100 m of kerb; passengers stand only on the kerb. On a city
    /// network most edges are too short for a taxi to stop for a passenger it
    /// meets on them, and this keeps the demand off them.
    Kerb,
}

impl Default for DemandSpec {
    fn default() -> Self {
        DemandSpec {
            hotspots: EdgePick::Count(8),
            hotspot_rate: 0.08,
            cold: EdgePick::Fraction(0.2),
            base_rate: Range { lo: 0.0, hi: 0.02 },
            sinusoid: Sinusoid::default(),
            scale: 1.0,
            position_margin: 30.0,
            layout_seed: None,
            placement: Placement::Edge,
            min_kerb: 10.0,
            requests: None,
            time_offset: 0.0,
            max_snap: 100.0,
            knowledge: Knowledge::Oracle,
            history: None,
            estimate: EstimateParams::default(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Patience {
    /// Mean patience in seconds (exponential, so the paper's mu = 1 / mean). Patience
    /// runs until the passenger is matched to a taxi.
    pub mean: f64,
}

impl Default for Patience {
    fn default() -> Self {
        Patience { mean: 180.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Destinations {
    /// Popular junctions; every other junction has weight 1. `{ count = 0 }` makes
    /// destinations uniform over junctions.
    pub popular: NodePick,
    /// Weight of each popular junction named by `nodes` or drawn by `count`.
    pub weight: f64,
}

impl Default for Destinations {
    fn default() -> Self {
        Destinations {
            popular: NodePick::Count(4),
            weight: 5.0,
        }
    }
}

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

/// Strategy names the controller knows.
pub const STRATEGIES: [&str; 5] = ["wgc", "random", "greedy", "hotspot", "sumo"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategyParams {
    /// The strategy a run uses unless `--strategy` says otherwise.
    pub name: String,
    pub wgc: WgcParams,
    pub random: CruiseParams,
    pub greedy: CruiseParams,
    pub hotspot: CruiseParams,
}

impl Default for StrategyParams {
    fn default() -> Self {
        StrategyParams {
            name: "wgc".into(),
            wgc: WgcParams::default(),
            random: CruiseParams::default(),
            greedy: CruiseParams::default(),
            hotspot: CruiseParams::default(),
        }
    }
}

/// SUMO's own dispatch settings; the defaults are SUMO 1.28's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SumoSettings {
    /// `--device.taxi.dispatch-algorithm`.
    pub dispatch_algorithm: String,
    /// `--device.taxi.dispatch-period`, seconds.
    pub dispatch_period: f64,
    /// `--device.taxi.idle-algorithm`.
    pub idle_algorithm: String,
}

impl Default for SumoSettings {
    fn default() -> Self {
        SumoSettings {
            dispatch_algorithm: "greedy".into(),
            dispatch_period: 60.0,
            idle_algorithm: "stop".into(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunParams {
    /// Simulated seconds; requests arrive in `[0, end)`.
    pub end: f64,
    /// SUMO's step length in seconds; when absent, the sumocfg's `step-length`
    /// (else 1 s).
    pub step_length: Option<f64>,
    /// The seed every random draw derives from.
    pub seed: u64,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            end: 600.0,
            step_length: None,
            seed: 1,
        }
    }
}

/// Preset names for [`Scenario::preset`].
pub const PRESETS: [&str; 2] = ["default", "paper"];

impl Scenario {
    /// The paper's synthetic setup: 600 s, hotspot edges with raised rates, cold
    /// edges with zero, uniform base rates, a sinusoid on all, mu = 0.1 (mean
    /// patience 10 s), drivers placed by multinomial sampling over nodes and trips to
    /// a global popularity distribution. The paper gives no rate values; these are
    /// ours, at the same level as the default so fleets of 100 to 5000 span the
    /// shortage and the surplus.
    pub fn paper() -> Scenario {
        Scenario {
            demand: DemandSpec {
                hotspots: EdgePick::Count(10),
                hotspot_rate: 0.1,
                cold: EdgePick::Fraction(0.1),
                base_rate: Range { lo: 0.0, hi: 0.02 },
                sinusoid: Sinusoid {
                    amplitude: 0.5,
                    period: 300.0,
                    phase: 0.0,
                },
                ..DemandSpec::default()
            },
            patience: Patience { mean: 10.0 },
            destinations: Destinations {
                popular: NodePick::Count(5),
                weight: 3.0,
            },
            ..Scenario::default()
        }
    }

    /// A named preset: `default` or `paper`.
    pub fn preset(name: &str) -> Result<Scenario, DemandError> {
        match name {
            "default" => Ok(Scenario::default()),
            "paper" => Ok(Scenario::paper()),
            _ => Err(DemandError::UnknownPreset {
                name: name.to_string(),
                known: PRESETS.join(", "),
            }),
        }
    }

    /// Parses and validates TOML; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, DemandError> {
        let s: Scenario = toml::from_str(text).map_err(|e| DemandError::Parse {
            origin: origin.to_string(),
            source: Box::new(e),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Reads, parses and validates a scenario file. The files it names are
    /// relative to its folder.
    pub fn load(path: &Path) -> Result<Scenario, DemandError> {
        let text = std::fs::read_to_string(path).map_err(|source| DemandError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut s = Scenario::from_toml_str(&text, &path.display().to_string())?;
        let dir = path.parent().unwrap_or(Path::new(""));
        for f in [&mut s.demand.requests, &mut s.demand.history]
            .into_iter()
            .flatten()
        {
            if f.is_relative() {
                *f = dir.join(&*f);
            }
        }
        Ok(s)
    }

    /// The TOML text of this scenario (every field, defaults included).
    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, strings and maps cannot fail.
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// The paper's abandonment rate mu = 1 / mean patience.
    pub fn mu(&self) -> f64 {
        1.0 / self.patience.mean
    }

    /// SUMO's step length: the scenario's, else 1 s (a run fills it in from the
    /// sumocfg first).
    pub fn step_length(&self) -> f64 {
        self.run.step_length.unwrap_or(1.0)
    }

    /// The seed of the spatial layout.
    pub fn layout_seed(&self) -> u64 {
        self.demand.layout_seed.unwrap_or(self.run.seed)
    }

    /// Checks what can be checked without a network.
    pub fn validate(&self) -> Result<(), DemandError> {
        use DemandError as E;
        let d = &self.demand;
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(E::invalid(field, v, "must be a finite number >= 0"))
            }
        };
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(E::invalid(field, v, "must be a finite number > 0"))
            }
        };
        if self.fleet.size == 0 {
            return Err(E::invalid("fleet.size", 0, "a run needs at least one taxi"));
        }
        nonneg("fleet.depart_spread", self.fleet.depart_spread)?;
        nonneg("fleet.pickup_duration", self.fleet.pickup_duration)?;
        nonneg("fleet.dropoff_duration", self.fleet.dropoff_duration)?;
        nonneg("demand.hotspot_rate", d.hotspot_rate)?;
        nonneg("demand.base_rate.lo", d.base_rate.lo)?;
        nonneg("demand.base_rate.hi", d.base_rate.hi)?;
        if d.base_rate.lo > d.base_rate.hi {
            return Err(E::invalid(
                "demand.base_rate",
                format!("[{}, {}]", d.base_rate.lo, d.base_rate.hi),
                "lo must not exceed hi",
            ));
        }
        nonneg("demand.scale", d.scale)?;
        nonneg("demand.position_margin", d.position_margin)?;
        nonneg("demand.min_kerb", d.min_kerb)?;
        nonneg("demand.max_snap", d.max_snap)?;
        if !d.time_offset.is_finite() {
            return Err(E::invalid(
                "demand.time_offset",
                d.time_offset,
                "must be finite",
            ));
        }
        if d.knowledge == Knowledge::History && d.history.is_none() {
            return Err(E::invalid(
                "demand.knowledge",
                "history",
                "needs demand.history, the requests to fit",
            ));
        }
        positive("demand.estimate.bin", d.estimate.bin)?;
        nonneg("demand.estimate.prior_seconds", d.estimate.prior_seconds)?;
        nonneg("demand.estimate.prior_requests", d.estimate.prior_requests)?;
        nonneg("demand.estimate.hotspot_factor", d.estimate.hotspot_factor)?;
        let b = &self.background;
        nonneg("background.vehicles_per_hour", b.vehicles_per_hour)?;
        nonneg("background.min_distance", b.min_distance)?;
        if b.vclass.trim().is_empty() || b.vclass.contains(char::is_whitespace) {
            return Err(E::invalid(
                "background.vclass",
                &b.vclass,
                "must be one SUMO vehicle class",
            ));
        }
        let a = d.sinusoid.amplitude;
        if !(0.0..=1.0).contains(&a) {
            return Err(E::invalid(
                "demand.sinusoid.amplitude",
                a,
                "must lie in [0, 1] so that rates stay non-negative",
            ));
        }
        positive("demand.sinusoid.period", d.sinusoid.period)?;
        if !d.sinusoid.phase.is_finite() {
            return Err(E::invalid(
                "demand.sinusoid.phase",
                d.sinusoid.phase,
                "must be finite",
            ));
        }
        for (field, pick) in [("demand.hotspots", &d.hotspots), ("demand.cold", &d.cold)] {
            if let EdgePick::Fraction(f) = pick {
                if !(0.0..=1.0).contains(f) {
                    return Err(E::invalid(field, f, "a fraction must lie in [0, 1]"));
                }
            }
        }
        positive("patience.mean", self.patience.mean)?;
        positive("destinations.weight", self.destinations.weight)?;
        if let NodePick::Weighted(w) = &self.destinations.popular {
            for v in w.values() {
                positive("destinations.popular.weighted", *v)?;
            }
        }
        let w = &self.strategy.wgc;
        positive("strategy.wgc.horizon", w.horizon)?;
        positive("strategy.wgc.dt", w.dt)?;
        positive("strategy.wgc.forecast_period", w.forecast_period)?;
        if w.dt > w.horizon {
            return Err(E::invalid(
                "strategy.wgc.dt",
                w.dt,
                "must not exceed the horizon",
            ));
        }
        if w.depth == 0 {
            return Err(E::invalid(
                "strategy.wgc.depth",
                0,
                "a path needs at least one edge",
            ));
        }
        if w.search == Search::Beam(0) {
            return Err(E::invalid(
                "strategy.wgc.search.beam",
                0,
                "the beam needs width >= 1",
            ));
        }
        if !(w.epsilon.is_finite() && (0.0..1.0).contains(&w.epsilon)) {
            return Err(E::invalid(
                "strategy.wgc.epsilon",
                w.epsilon,
                "must lie in [0, 1)",
            ));
        }
        for (field, c) in [
            ("strategy.random.path_len", &self.strategy.random),
            ("strategy.greedy.path_len", &self.strategy.greedy),
            ("strategy.hotspot.path_len", &self.strategy.hotspot),
        ] {
            if c.path_len == 0 {
                return Err(E::invalid(field, 0, "a path needs at least one edge"));
            }
        }
        if !STRATEGIES.contains(&self.strategy.name.as_str()) {
            return Err(E::invalid(
                "strategy.name",
                &self.strategy.name,
                "must be one of wgc, random, greedy, hotspot, sumo",
            ));
        }
        positive("sumo.dispatch_period", self.sumo.dispatch_period)?;
        positive("run.end", self.run.end)?;
        if let Some(s) = self.run.step_length {
            positive("run.step_length", s)?;
        }
        Ok(())
    }
}
