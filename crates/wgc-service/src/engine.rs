//! The service's state and decisions, with no I/O and no clock of its own: the
//! fleet's drivers and open requests as the clients told them, the demand the
//! model believes, and WGC. Every method takes the time it happens at; the
//! server decides what that time is (`--clock`). The same calls in the same
//! order give the same answers, which is what lets a co-simulation through the
//! service reproduce one in process.
//!
//! A forecast can be made in one call ([`Engine::forecast`]) or in three
//! ([`Engine::begin_forecast`], [`ForecastJob::run`] off the engine, then
//! [`Engine::end_forecast`]), so that a server can keep answering
//! recommendations from the current forecast while the next one is computed.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;
use std::sync::Arc;

use wgc_core::calibration::online::OnlineCalibrator;
use wgc_core::demand::estimate::RateEstimator;
use wgc_core::demand::{sources, Belief, Demand};
use wgc_core::geo::{read_geometry, EdgeIndex, Location};
use wgc_core::net::paths::Dijkstra;
use wgc_core::net::{EdgeIdx, Network, NodeIdx};
use wgc_core::scenario::{Knowledge, Scenario, StrategyKind};
use wgc_core::strategy::market::{DriverState, Market};
use wgc_core::strategy::{
    self, Ask as CoreAsk, AskReason as CoreReason, SnapshotUse, Strategy, StrategyCtx, TaxiIdx, Wgc,
};

use crate::api;

/// How far from the nearest taxi lane a lon/lat place may be, metres.
pub const SNAP_DISTANCE: f64 = 100.0;

/// A forecast older than this many periods is stale (`/healthz`).
pub const STALE_PERIODS: f64 = 3.0;

/// A client's message the engine will not take: what is wrong, and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The message is malformed or names something that does not exist.
    #[error("{message}")]
    Invalid {
        field: Option<String>,
        message: String,
    },
    /// It names a driver or request the service does not know.
    #[error("{message}")]
    Unknown {
        field: Option<String>,
        message: String,
    },
}

impl ApiError {
    fn invalid(field: impl Into<String>, message: impl Into<String>) -> ApiError {
        ApiError::Invalid {
            field: Some(field.into()),
            message: message.into(),
        }
    }
    fn unknown(field: impl Into<String>, message: impl Into<String>) -> ApiError {
        ApiError::Unknown {
            field: Some(field.into()),
            message: message.into(),
        }
    }
    pub fn field(&self) -> Option<&str> {
        match self {
            ApiError::Invalid { field, .. } | ApiError::Unknown { field, .. } => field.as_deref(),
        }
    }
}

/// Why the engine cannot start.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("demand")]
    Demand(#[from] wgc_core::demand::DemandError),
    #[error("the strategy")]
    Strategy(#[from] wgc_core::strategy::StrategyError),
    #[error("the service runs wgc or wgc-paper, not {0}")]
    NotWgc(StrategyKind),
    #[error("the network's geometry")]
    Geo(#[from] wgc_core::geo::GeoError),
}

/// What the engine is started with.
#[derive(Debug, Clone)]
pub struct EngineOptions {
    /// `wgc` or `wgc-paper`.
    pub strategy: StrategyKind,
    /// What the model knows of the demand (the scenario's `demand.knowledge` is
    /// not used: a service learns unless told otherwise).
    pub knowledge: Knowledge,
    /// `wall` or `external`, for `/v1/info`.
    pub clock: String,
}

/// A driver as the service last heard of it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Driver {
    Idle {
        edge: EdgeIdx,
        offset: f64,
    },
    Occupied {
        at: Option<EdgeIdx>,
        dropoff: NodeIdx,
        pickup: Option<EdgeIdx>,
        eta: Option<f64>,
    },
    Offline,
}

/// Lon/lat both ways, where the network has a projection.
struct Geo {
    location: Location,
    index: EdgeIndex,
    /// Each edge's first taxi lane, as network x/y points.
    shapes: Vec<Vec<[f64; 2]>>,
}

/// Something the service cannot be told again by its clients, in the order it
/// happened: what [`Engine::restore`] replays after a restart.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Durable {
    /// A request appeared on `edge` at `time` (what the learned demand counts);
    /// `id` names it while it is open, so that its end can still be told after
    /// a restart (clients cannot send it again: it would be counted twice).
    Request {
        edge: String,
        time: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        id: Option<String>,
    },
    /// An open request ended (matched, cancelled or expired).
    Ended { id: String },
    /// The clock reached `time`.
    Clock { time: f64 },
}

/// Everything [`Durable`] entries build up, in one value: what a service writes
/// as a snapshot so that its journal can be cut ([`Engine::state`],
/// [`Engine::restore_state`]). Driver ids are kept in the engine's numbering,
/// which the recalibration's open predictions refer to; drivers' states are not
/// (clients send them again).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EngineState {
    pub clock: f64,
    /// Driver ids in the order the service first heard of them.
    pub drivers: Vec<String>,
    /// Open requests, oldest first: id and the edge the passenger waits on.
    pub open: Vec<(String, String)>,
    /// What the learned demand has counted (learning only).
    pub learned: Option<RateEstimator>,
    /// The online recalibration (when it recalibrates).
    pub recalibration: Option<OnlineCalibrator>,
}

/// What [`Engine::restore_state`] could not take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RestoreError {
    #[error(
        "the learned demand kept counts other edges or other [demand.estimate] settings than this network and scenario"
    )]
    Learned,
}

/// What [`Engine::restore_state`] took.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Restored {
    /// Open requests on edges this network lacks, left out.
    pub skipped: usize,
    /// The recalibration kept was made with other settings, and was left out.
    pub recalibration_dropped: bool,
}

/// What a forecast reports.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stamp {
    time: f64,
    millis: f64,
}

/// A forecast being made off the engine ([`Engine::begin_forecast`]).
pub struct ForecastJob {
    job: strategy::ForecastJob,
    net: Arc<Network>,
    time: f64,
    counts: (usize, usize, usize),
}

/// A finished [`ForecastJob`], for [`Engine::end_forecast`].
pub struct ForecastDone {
    done: strategy::ForecastDone,
    time: f64,
    millis: f64,
    counts: (usize, usize, usize),
}

impl ForecastJob {
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The costly part of a forecast: needs nothing of the engine.
    pub fn run(self) -> ForecastDone {
        let started = std::time::Instant::now();
        let done = self.job.run(&self.net);
        ForecastDone {
            done,
            time: self.time,
            millis: started.elapsed().as_secs_f64() * 1e3,
            counts: self.counts,
        }
    }
}

pub struct Engine {
    net: Arc<Network>,
    net_name: String,
    geo: Option<Geo>,
    belief: Belief,
    wgc: Wgc,
    options: EngineOptions,
    /// Drivers by id, numbered in the order the service first heard of them.
    index: HashMap<String, TaxiIdx>,
    ids: Vec<String>,
    drivers: Vec<Driver>,
    /// Open requests: id to the edge the passenger waits on, in arrival order.
    open: BTreeMap<u64, (String, EdgeIdx)>,
    open_by_id: HashMap<String, u64>,
    /// Open requests a driver is on the way to (`RequestsBody::waiting`): not
    /// counted as waiting.
    assigned: HashSet<String>,
    next_seq: u64,
    travel_time: Vec<f64>,
    dijkstra: Dijkstra,
    /// The latest time any call carried.
    clock: f64,
    forecast: Option<Stamp>,
    /// A forecast is being made off the engine.
    forecasting: bool,
    journal: Vec<Durable>,
    /// At most this many predictions are kept for [`Engine::predictions`]
    /// (`None`: all of them).
    keep_predictions: Option<usize>,
    /// Forecasts whose bins are kept for [`Engine::forecast_log`] (at least 1,
    /// the latest, which the dashboard reads).
    keep_forecasts: usize,
    /// Predictions forgotten so far: the index of the oldest kept.
    predictions_dropped: usize,
    /// Per edge, the driver last told to stand near its start and until when:
    /// one standing driver per edge, as the co-simulation parks them. Not kept
    /// on disk: after a restart a second driver may be told to stand on an edge
    /// for the rest of the first one's stand.
    standing: HashMap<EdgeIdx, (TaxiIdx, f64)>,
    /// The edge each driver in `standing` was last told to stand on, so that
    /// its next ask frees it.
    stands_on: HashMap<TaxiIdx, EdgeIdx>,
    /// Whether the service keeps that rule (else its client does).
    keep_stands: bool,
}

fn finite(field: &str, x: f64) -> Result<f64, ApiError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ApiError::invalid(
            field,
            format!("{field} must be a finite number, not {x}"),
        ))
    }
}

/// A time in a message: finite and within [`api::MAX_SECONDS`] of 0.
pub(crate) fn moment(field: &str, x: f64) -> Result<f64, ApiError> {
    if x.is_finite() && x.abs() <= api::MAX_SECONDS {
        Ok(x)
    } else {
        Err(ApiError::invalid(
            field,
            format!(
                "{field} = {x}: a time is a finite number of seconds within {:e} of 0",
                api::MAX_SECONDS
            ),
        ))
    }
}

impl Engine {
    /// The engine for the network at `net_path` (already read as `net`) and
    /// `scenario`: the demand's structure (destinations, patience, the rate
    /// estimator's settings) and the strategy's parameters come from it.
    pub fn new(
        net: Arc<Network>,
        net_path: &Path,
        scenario: &Scenario,
        options: EngineOptions,
    ) -> Result<Engine, EngineError> {
        if !options.strategy.is_wgc() {
            return Err(EngineError::NotWgc(options.strategy));
        }
        let name = net_path.display().to_string();
        let truth = Demand::resolve(scenario, &net, &name)?;
        let mut known = scenario.clone();
        known.demand.knowledge = options.knowledge;
        let belief = match sources::belief(&known, &truth, &net, net_path)? {
            Some(b) => b,
            None => Belief::oracle(&truth),
        };
        let wgc = match strategy::build(options.strategy, scenario, &net, &truth)? {
            Some(strategy::Built::Wgc(w)) => *w,
            _ => return Err(EngineError::NotWgc(options.strategy)),
        };
        let geometry = read_geometry(net_path, &net)?;
        let geo = geometry.location.filter(|l| l.is_geo()).map(|location| {
            let mut shapes = vec![Vec::new(); net.num_edges()];
            for lane in &geometry.lanes {
                let s = &mut shapes[lane.edge.ix()];
                if s.is_empty() {
                    s.clone_from(&lane.points);
                }
            }
            Geo {
                location,
                index: EdgeIndex::new(&geometry.lanes),
                shapes,
            }
        });
        Ok(Engine {
            travel_time: net.edges().iter().map(|e| e.free_flow_time()).collect(),
            dijkstra: Dijkstra::new(&net),
            net,
            net_name: name,
            geo,
            belief,
            wgc,
            options,
            index: HashMap::new(),
            ids: Vec::new(),
            drivers: Vec::new(),
            open: BTreeMap::new(),
            open_by_id: HashMap::new(),
            assigned: HashSet::new(),
            next_seq: 0,
            clock: 0.0,
            forecast: None,
            forecasting: false,
            journal: Vec::new(),
            keep_predictions: None,
            predictions_dropped: 0,
            standing: HashMap::new(),
            stands_on: HashMap::new(),
            keep_stands: true,
            keep_forecasts: 1,
        })
    }

    /// Whether the service keeps one standing driver per edge (the default) or
    /// passes on every stand the strategy chose, for a client that keeps the
    /// rule itself.
    pub fn set_stands_kept(&mut self, keep: bool) {
        self.keep_stands = keep;
    }

    /// Keep the bins of the latest `keep` forecasts for [`Engine::forecast_log`]
    /// (a co-simulation reads them all back for its calibration instrument).
    pub fn set_forecast_limit(&mut self, keep: usize) {
        self.keep_forecasts = keep.max(1);
    }

    /// Keep at most about `keep` predictions for [`Engine::predictions`] (between
    /// `keep` and twice that; the oldest go first), so that a service that runs
    /// for days does not grow. Indices stay those of every prediction made.
    pub fn set_prediction_limit(&mut self, keep: usize) {
        self.keep_predictions = Some(keep);
    }

    pub fn network(&self) -> &Arc<Network> {
        &self.net
    }

    /// The latest time any call carried.
    pub fn clock(&self) -> f64 {
        self.clock
    }

    fn tick(&mut self, now: f64) {
        if now > self.clock {
            self.clock = now;
        }
    }

    /// What happened since the last call that clients cannot send again.
    pub fn drain_journal(&mut self) -> Vec<Durable> {
        std::mem::take(&mut self.journal)
    }

    /// Replays what an earlier run journalled: the learned demand counts its
    /// requests again, the clock resumes where it stopped. Entries naming an
    /// edge this network lacks are skipped and counted.
    pub fn restore(&mut self, entries: &[Durable]) -> usize {
        let mut skipped = 0;
        for d in entries {
            match d {
                Durable::Request { edge, time, id } => match self.net.edge_by_id(edge) {
                    Ok(e) => {
                        self.belief.observe(e, *time);
                        if let Some(id) = id {
                            self.open_request(id, e);
                        }
                    }
                    Err(_) => skipped += 1,
                },
                Durable::Ended { id } => self.close_request(id),
                Durable::Clock { time } => self.tick(*time),
            }
        }
        self.belief.refresh(self.clock);
        skipped
    }

    fn open_request(&mut self, id: &str, edge: EdgeIdx) {
        self.close_request(id);
        let seq = self.next_seq;
        self.next_seq += 1;
        self.open.insert(seq, (id.to_string(), edge));
        self.open_by_id.insert(id.to_string(), seq);
    }

    fn close_request(&mut self, id: &str) {
        if let Some(seq) = self.open_by_id.remove(id) {
            self.open.remove(&seq);
        }
        self.assigned.remove(id);
    }

    /// Everything the journal has built up so far, as one value.
    pub fn state(&self) -> EngineState {
        EngineState {
            clock: self.clock,
            drivers: self.ids.clone(),
            open: self
                .open
                .values()
                .map(|(id, e)| (id.clone(), self.net.edge(*e).id.clone()))
                .collect(),
            learned: self.belief.learner().cloned(),
            recalibration: self.recalibration_state().cloned(),
        }
    }

    /// Puts back a state kept by [`Engine::state`] (of an engine of the same
    /// network and settings), before anything else is told: the same as
    /// replaying the journal it summarises, except that drivers come back
    /// offline until their clients send them again.
    pub fn restore_state(&mut self, state: EngineState) -> Result<Restored, RestoreError> {
        let mut done = Restored::default();
        if let Some(l) = state.learned {
            if !self.belief.restore_learner(l) {
                return Err(RestoreError::Learned);
            }
        }
        if let Some(c) = state.recalibration {
            match self.recalibration_state() {
                Some(now) if now.same_settings(&c) => self.restore_recalibration(c),
                _ => done.recalibration_dropped = true,
            }
        }
        for id in &state.drivers {
            self.driver_index(id);
        }
        for (id, edge) in &state.open {
            match self.net.edge_by_id(edge) {
                Ok(e) => self.open_request(id, e),
                Err(_) => done.skipped += 1,
            }
        }
        self.tick(state.clock);
        self.belief.refresh(self.clock);
        Ok(done)
    }

    /// The online recalibration's state, to keep across restarts.
    pub fn recalibration_state(&self) -> Option<&OnlineCalibrator> {
        self.wgc.recalibration_state()
    }

    pub fn restore_recalibration(&mut self, state: OnlineCalibrator) {
        self.wgc.restore_recalibration(state);
    }

    fn edge(&self, field: &str, id: &str) -> Result<EdgeIdx, ApiError> {
        self.net.edge_by_id(id).map_err(|_| {
            ApiError::unknown(
                field,
                format!(
                    "{field} names edge {id:?}, which is not a taxi edge of {}",
                    self.net_name
                ),
            )
        })
    }

    /// A place on the network: the edge, and metres into it.
    fn place(&self, field: &str, p: &api::Place) -> Result<(EdgeIdx, f64), ApiError> {
        match p {
            api::Place::Edge { edge, offset } => {
                let e = self.edge(&format!("{field}.edge"), edge)?;
                let offset = match offset {
                    Some(x) => finite(&format!("{field}.offset"), *x)?,
                    None => 0.0,
                };
                let len = self.net.edge(e).length;
                if !(0.0..=len).contains(&offset) {
                    return Err(ApiError::invalid(
                        format!("{field}.offset"),
                        format!("{field}.offset = {offset}: edge {edge} is {len} m long"),
                    ));
                }
                Ok((e, offset))
            }
            api::Place::LonLat { lon, lat } => {
                let (lon, lat) = (
                    finite(&format!("{field}.lon"), *lon)?,
                    finite(&format!("{field}.lat"), *lat)?,
                );
                let Some(geo) = &self.geo else {
                    return Err(ApiError::invalid(
                        field,
                        format!(
                            "{field}: {} has no projection; give an edge and offset",
                            self.net_name
                        ),
                    ));
                };
                let bad = |m: String| ApiError::invalid(field, m);
                let (x, y) = geo
                    .location
                    .to_xy(lon, lat)
                    .map_err(|e| bad(format!("{field}: lon {lon}, lat {lat}: {e}")))?;
                let snap = geo.index.nearest(x, y, SNAP_DISTANCE, |_| true).ok_or_else(|| {
                    bad(format!(
                        "{field}: lon {lon}, lat {lat} is more than {SNAP_DISTANCE} m from every taxi lane"
                    ))
                })?;
                Ok((snap.edge, snap.pos))
            }
        }
    }

    fn driver_index(&mut self, id: &str) -> TaxiIdx {
        if let Some(&i) = self.index.get(id) {
            return i;
        }
        let i = TaxiIdx(self.ids.len() as u32);
        self.index.insert(id.to_string(), i);
        self.ids.push(id.to_string());
        self.drivers.push(Driver::Offline);
        i
    }

    /// Drivers' states at `now`. The whole batch is checked before any of it is
    /// applied, so a bad item changes nothing.
    pub fn update_drivers(
        &mut self,
        now: f64,
        updates: &[api::DriverUpdate],
    ) -> Result<api::Accepted, ApiError> {
        let mut parsed = Vec::with_capacity(updates.len());
        for (k, u) in updates.iter().enumerate() {
            let f = |s: &str| format!("drivers[{k}].{s}");
            if u.id.is_empty() {
                return Err(ApiError::invalid(f("id"), format!("{} is empty", f("id"))));
            }
            let d = match u.status {
                api::DriverStatus::Offline => Driver::Offline,
                api::DriverStatus::Idle => {
                    let Some(p) = &u.position else {
                        return Err(ApiError::invalid(
                            f("position"),
                            format!("{}: an idle driver needs a position", f("position")),
                        ));
                    };
                    let (edge, offset) = self.place(&f("position"), p)?;
                    Driver::Idle { edge, offset }
                }
                api::DriverStatus::Occupied => {
                    let at = match &u.position {
                        Some(p) => Some(self.place(&f("position"), p)?.0),
                        None => None,
                    };
                    let Some(d) = &u.dropoff else {
                        return Err(ApiError::invalid(
                            f("dropoff"),
                            format!("{}: an occupied driver needs its drop-off", f("dropoff")),
                        ));
                    };
                    let dropoff = self.net.edge(self.place(&f("dropoff"), d)?.0).to;
                    let pickup = match &u.pickup {
                        Some(p) => Some(self.place(&f("pickup"), p)?.0),
                        None => None,
                    };
                    let eta = match u.eta {
                        Some(t) => Some(moment(&f("eta"), t)?),
                        None => None,
                    };
                    Driver::Occupied {
                        at,
                        dropoff,
                        pickup,
                        eta,
                    }
                }
            };
            parsed.push((u.id.as_str(), d));
        }
        self.tick(now);
        for (id, d) in parsed {
            let i = self.driver_index(id);
            self.drivers[i.ix()] = d;
        }
        Ok(api::Accepted {
            accepted: updates.len(),
            time: self.clock,
        })
    }

    /// New requests and ended ones at `now` (checked whole first, as drivers are).
    pub fn update_requests(
        &mut self,
        now: f64,
        body: &api::RequestsBody,
    ) -> Result<api::Accepted, ApiError> {
        let mut opened = Vec::with_capacity(body.opened.len());
        for (k, r) in body.opened.iter().enumerate() {
            let f = |s: &str| format!("opened[{k}].{s}");
            if r.id.is_empty() {
                return Err(ApiError::invalid(f("id"), format!("{} is empty", f("id"))));
            }
            let (edge, _) = self.place(&f("place"), &r.place)?;
            let time = match r.time {
                Some(t) => moment(&f("time"), t)?,
                None => now,
            };
            if let Some(p) = r.patience {
                if !(p.is_finite() && p > 0.0) {
                    return Err(ApiError::invalid(
                        f("patience"),
                        format!(
                            "{} = {p}: must be a positive number of seconds",
                            f("patience")
                        ),
                    ));
                }
            }
            opened.push((r.id.as_str(), edge, time));
        }
        let mut ended = Vec::with_capacity(body.ended.len());
        let opening: HashSet<&str> = opened.iter().map(|&(id, ..)| id).collect();
        for (k, r) in body.ended.iter().enumerate() {
            let f = |s: &str| format!("ended[{k}].{s}");
            let known = self.open_by_id.contains_key(&r.id) || opening.contains(r.id.as_str());
            if !known {
                return Err(ApiError::unknown(
                    f("id"),
                    format!("{} names request {:?}, which is not open", f("id"), r.id),
                ));
            }
            let driver = match (r.outcome, &r.driver) {
                (api::Outcome::Matched, Some(d)) => match self.index.get(d) {
                    Some(&i) => Some(i),
                    None => {
                        return Err(ApiError::unknown(
                            f("driver"),
                            format!(
                                "{} names driver {d:?}, whom the service has not heard of",
                                f("driver")
                            ),
                        ))
                    }
                },
                (api::Outcome::Matched, None) => {
                    return Err(ApiError::invalid(
                        f("driver"),
                        format!(
                            "{}: a matched request needs the driver who took it",
                            f("driver")
                        ),
                    ))
                }
                _ => None,
            };
            let time = match r.time {
                Some(t) => moment(&f("time"), t)?,
                None => now,
            };
            ended.push((r.id.as_str(), driver, time));
        }
        let ending: HashSet<&str> = ended.iter().map(|&(id, ..)| id).collect();
        if let Some(w) = &body.waiting {
            for (k, id) in w.iter().enumerate() {
                let open = (self.open_by_id.contains_key(id) || opening.contains(id.as_str()))
                    && !ending.contains(id.as_str());
                if !open {
                    return Err(ApiError::unknown(
                        format!("waiting[{k}]"),
                        format!("waiting[{k}] names request {id:?}, which is not open"),
                    ));
                }
            }
        }
        self.tick(now);
        for (id, edge, time) in opened {
            self.open_request(id, edge);
            self.belief.observe(edge, time);
            self.journal.push(Durable::Request {
                edge: self.net.edge(edge).id.clone(),
                time,
                id: Some(id.to_string()),
            });
        }
        for (id, driver, time) in ended {
            self.close_request(id);
            self.journal.push(Durable::Ended { id: id.to_string() });
            if let Some(d) = driver {
                self.wgc.matched(d, time);
            }
        }
        if let Some(w) = &body.waiting {
            let waiting: HashSet<&str> = w.iter().map(String::as_str).collect();
            self.assigned = self
                .open_by_id
                .keys()
                .filter(|id| !waiting.contains(id.as_str()))
                .cloned()
                .collect();
        }
        self.journal.push(Durable::Clock { time: self.clock });
        Ok(api::Accepted {
            accepted: body.opened.len() + body.ended.len(),
            time: self.clock,
        })
    }

    /// Current travel times for some edges.
    pub fn set_traffic(
        &mut self,
        now: f64,
        edges: &[api::EdgeTime],
    ) -> Result<api::Accepted, ApiError> {
        let mut parsed = Vec::with_capacity(edges.len());
        for (k, x) in edges.iter().enumerate() {
            let f = format!("edges[{k}]");
            let e = self.edge(&format!("{f}.edge"), &x.edge)?;
            let s = finite(&format!("{f}.seconds"), x.seconds)?;
            if s <= 0.0 {
                return Err(ApiError::invalid(
                    format!("{f}.seconds"),
                    format!("{f}.seconds = {s}: must be above zero"),
                ));
            }
            parsed.push((e, s));
        }
        self.tick(now);
        for (e, s) in parsed {
            self.travel_time[e.ix()] = s;
        }
        Ok(api::Accepted {
            accepted: edges.len(),
            time: self.clock,
        })
    }

    /// The market as the clients described it, at `now`.
    fn market(&self, now: f64) -> Market {
        let mut m = Market {
            time: now,
            ..Market::default()
        };
        for (k, d) in self.drivers.iter().enumerate() {
            let taxi = TaxiIdx(k as u32);
            let state = match *d {
                Driver::Idle { edge, offset } => DriverState::Idle {
                    edge,
                    offset: Some(offset),
                },
                Driver::Occupied {
                    at,
                    dropoff,
                    pickup,
                    eta,
                } => DriverState::Busy {
                    at,
                    dropoff,
                    pickup,
                    eta,
                },
                Driver::Offline => continue,
            };
            m.drivers.push((taxi, state));
        }
        m.waiting = self
            .open
            .values()
            .filter(|(id, _)| !self.assigned.contains(id))
            .map(|&(_, e)| e)
            .collect();
        m
    }

    /// Whether a forecast is due at `now` (none yet, or its period has passed),
    /// and none is being made.
    pub fn forecast_due(&self, now: f64) -> bool {
        !self.forecasting && self.wgc.wants_snapshot(now)
    }

    /// When the next forecast is due (`None` before the first: due now).
    pub fn next_forecast_due(&self) -> Option<f64> {
        self.forecast.map(|_| self.wgc.next_forecast())
    }

    /// Whether a forecast is being made off the engine.
    pub fn forecasting(&self) -> bool {
        self.forecasting
    }

    /// A forecast from the market at `now`, to be run off the engine.
    pub fn begin_forecast(&mut self, now: f64) -> ForecastJob {
        self.tick(now);
        self.belief.refresh(now);
        let market = self.market(now);
        let reach = self.wgc.snapshot_reach();
        let snap = market.snapshot(&self.net, &self.travel_time, &mut self.dijkstra, reach);
        let counts = (
            snap.idle_exits.len(),
            market.waiting.len(),
            snap.occupied.len(),
        );
        let job = self.wgc.begin_observe(self.belief.demand(), &snap);
        self.forecasting = true;
        ForecastJob {
            job,
            net: Arc::clone(&self.net),
            time: now,
            counts,
        }
    }

    /// A finished forecast in place; whether drivers on a path should ask again.
    pub fn end_forecast(&mut self, done: ForecastDone) -> api::ForecastMade {
        self.forecasting = false;
        let time = done.time;
        let outcome = self.wgc.end_observe(time, done.done);
        let (made, error) = match outcome {
            Ok(SnapshotUse::Used) => (true, None),
            Ok(SnapshotUse::KeptPrevious { why }) => (false, Some(why)),
            Err(e) => (false, Some(error_chain(&e))),
        };
        if made {
            self.forecast = Some(Stamp {
                time,
                millis: done.millis,
            });
        }
        let replan = if made { self.wgc.replan(time) } else { None };
        // Only the latest forecast is ever read (the dashboard view); the log
        // would otherwise keep every forecast's bins.
        self.trim_log();
        let (idle, waiting, occupied) = done.counts;
        api::ForecastMade {
            time,
            made,
            error,
            millis: done.millis,
            next_due: self.wgc.next_forecast(),
            replan: replan.map(|r| api::Replan {
                keep: r.keep,
                turn_room: r.turn_room,
                turn_room_density: r.turn_room_density,
                turn_room_queue: r.turn_room_queue,
            }),
            idle,
            waiting,
            occupied,
        }
    }

    /// The job of [`Engine::begin_forecast`] will not come back (it panicked):
    /// the current forecast stays, and the next can begin.
    pub fn abandon_forecast(&mut self) {
        self.forecasting = false;
    }

    /// A forecast at `now`, made in this call.
    pub fn forecast(&mut self, now: f64) -> api::ForecastMade {
        let job = self.begin_forecast(now);
        self.end_forecast(job.run())
    }

    fn stamp(&self, now: f64) -> Option<api::ForecastStamp> {
        self.forecast.map(|s| api::ForecastStamp {
            time: s.time,
            age: (now - s.time).max(0.0),
        })
    }

    /// Whether `taxi`, asking at `at`, may stand `seconds` near the start of its
    /// path's first edge: no other driver told to stand there is still idle and
    /// within its stand. If so, it is the one standing there now. Asking again
    /// ends a driver's earlier stand, whatever the answer.
    fn may_stand(
        &mut self,
        taxi: TaxiIdx,
        path: &[EdgeIdx],
        at: f64,
        seconds: Option<f64>,
    ) -> bool {
        if !self.keep_stands {
            return seconds.is_some();
        }
        if let Some(was) = self.stands_on.remove(&taxi) {
            if self.standing.get(&was).is_some_and(|&(t, _)| t == taxi) {
                self.standing.remove(&was);
            }
        }
        let (Some(seconds), Some(&edge)) = (seconds, path.first()) else {
            return false;
        };
        if let Some(&(other, until)) = self.standing.get(&edge) {
            let idle = matches!(self.drivers[other.ix()], Driver::Idle { .. });
            if idle && until > at {
                return false;
            }
        }
        self.standing.insert(edge, (taxi, at + seconds));
        self.stands_on.insert(taxi, edge);
        true
    }

    /// Paths for drivers asking together at `now`.
    pub fn recommend(
        &mut self,
        now: f64,
        asks: &[api::Ask],
        polyline: bool,
    ) -> Result<api::Recommendations, ApiError> {
        let mut core = Vec::with_capacity(asks.len());
        let mut asking = HashSet::with_capacity(asks.len());
        for (k, a) in asks.iter().enumerate() {
            let f = |s: &str| format!("drivers[{k}].{s}");
            let Some(&taxi) = self.index.get(&a.driver) else {
                return Err(ApiError::unknown(f("driver"), format!("{} names driver {:?}, whom the service has not heard of (post its state to /v1/drivers first)", f("driver"), a.driver)));
            };
            if !asking.insert(taxi.ix()) {
                return Err(ApiError::invalid(
                    f("driver"),
                    format!(
                        "{}: driver {:?} asks twice in one call",
                        f("driver"),
                        a.driver
                    ),
                ));
            }
            let (from, offset) = match (&a.from, self.drivers[taxi.ix()]) {
                (Some(e), _) => (self.edge(&f("from"), e)?, None),
                (None, Driver::Idle { edge, offset }) => (edge, Some(offset)),
                (None, _) => {
                    return Err(ApiError::invalid(f("from"), format!("{}: driver {:?} is not idle with a position; say which edge its path starts after", f("from"), a.driver)))
                }
            };
            let at = match a.at {
                Some(t) => moment(&f("at"), t)?,
                None => {
                    let len = self.net.edge(from).length;
                    let left = offset.map_or(1.0, |o| (len - o).max(0.0) / len);
                    now + left * self.travel_time[from.ix()]
                }
            };
            let min_edges = a.min_edges.unwrap_or(1);
            if !(1..=64).contains(&min_edges) {
                return Err(ApiError::invalid(
                    f("min_edges"),
                    format!("{} = {min_edges}: must be 1 to 64", f("min_edges")),
                ));
            }
            core.push(CoreAsk {
                taxi,
                from,
                at,
                why: match a.reason {
                    api::AskReason::BecameIdle => CoreReason::BecameIdle,
                    api::AskReason::PathEnding => CoreReason::PathEnding,
                    api::AskReason::Replan => CoreReason::Replan,
                },
                min_edges,
            });
        }
        self.tick(now);
        self.belief.refresh(now);
        let before = self.wgc.calibration_log().predictions.len();
        let ctx = StrategyCtx {
            net: &self.net,
            demand: self.belief.demand(),
            travel_time: &self.travel_time,
            now,
        };
        let recs = self
            .wgc
            .recommend(&ctx, &core)
            .map_err(|e| ApiError::Invalid {
                field: None,
                message: error_chain(&e),
            })?;
        let stands: Vec<Option<f64>> = core
            .iter()
            .zip(&recs)
            .map(|(c, r)| {
                // Asked for every ask, stand or not: asking again ends a
                // driver's earlier stand (`Option::filter` would skip it).
                let may = self.may_stand(c.taxi, &r.path, c.at, r.stand);
                r.stand.filter(|_| may)
            })
            .collect();
        // Each ask's first prediction is the one of its path's first edges.
        let made = &self.wgc.calibration_log().predictions[before..];
        // The first of each taxi's predictions by start time, found in one pass
        // (a batch of thousands would otherwise search the batch per ask).
        // Keyed by the start's bits, with 0.0 and -0.0 one start as numbers are.
        let key = |taxi: usize, t: f64| (taxi, if t == 0.0 { 0u64 } else { t.to_bits() });
        let mut first = HashMap::with_capacity(made.len());
        for p in made {
            first.entry(key(p.taxi, p.start)).or_insert(p);
        }
        let mut out = Vec::with_capacity(asks.len());
        for (((a, c), r), stand) in asks.iter().zip(&core).zip(recs).zip(stands) {
            let p = first.get(&key(c.taxi.ix(), c.at)).copied();
            let polyline = if polyline && !r.path.is_empty() {
                self.polyline(&r.path)
            } else {
                None
            };
            out.push(api::Recommendation {
                driver: a.driver.clone(),
                path: r
                    .path
                    .iter()
                    .map(|e| self.net.edge(*e).id.clone())
                    .collect(),
                polyline,
                expected_seconds: p.map(|p| p.predicted),
                model_seconds: p.map(|p| p.model.unwrap_or(p.predicted)),
                objective_seconds: r.expected_alloc,
                stand_seconds: stand,
                none_because: r.none_because,
            });
        }
        if let Some(keep) = self.keep_predictions {
            if self.wgc.calibration_log().predictions.len() > keep.saturating_mul(2) {
                self.trim_log();
            }
        }
        Ok(api::Recommendations {
            time: now,
            forecast: self.stamp(now),
            recommendations: out,
        })
    }

    /// The calibration log cut to the latest `keep_forecasts` forecasts and, under a limit, to the
    /// latest `keep_predictions` predictions.
    fn trim_log(&mut self) {
        let keep = self.keep_predictions.unwrap_or(usize::MAX);
        self.predictions_dropped += self.wgc.trim_log(keep, self.keep_forecasts);
    }

    fn polyline(&self, path: &[EdgeIdx]) -> Option<Vec<[f64; 2]>> {
        let geo = self.geo.as_ref()?;
        let mut out: Vec<[f64; 2]> = Vec::new();
        for e in path {
            for p in &geo.shapes[e.ix()] {
                let (lon, lat) = geo.location.to_lonlat(p[0], p[1]).ok()?;
                let q = [lon, lat];
                if out.last() != Some(&q) {
                    out.push(q);
                }
            }
        }
        Some(out)
    }

    /// The latest forecast per edge, for a dashboard: every edge with `all`,
    /// else those where anything is forecast.
    pub fn forecast_view(&self, now: f64, all: bool) -> Option<api::ForecastView> {
        let log = &self.wgc.calibration_log().forecasts;
        let f = self.wgc.latest_forecast()?;
        let (ne, bins, bin) = (log.ne, log.bins, log.bin);
        let demand = self.belief.demand();
        let mut edges = Vec::new();
        for e in 0..ne {
            let waiting: Vec<f32> = (0..bins).map(|b| f.q[b * ne + e]).collect();
            let idle: Vec<f32> = (0..bins).map(|b| f.d[b * ne + e]).collect();
            let rate: Vec<f64> = (0..bins)
                .map(|b| demand.rate(EdgeIdx(e as u32), f.t0 + (b as f64 + 0.5) * bin))
                .collect();
            let any =
                waiting.iter().chain(&idle).any(|&x| x > 0.0) || rate.iter().any(|&r| r > 0.0);
            if all || any {
                edges.push(api::EdgeForecast {
                    edge: self.net.edges()[e].id.clone(),
                    waiting,
                    idle,
                    rate,
                });
            }
        }
        Some(api::ForecastView {
            time: f.t0,
            age: (now - f.t0).max(0.0),
            bin,
            bins,
            edges,
        })
    }

    /// Every prediction from index `from` on (from the oldest kept, when `from`
    /// was forgotten: the answer's `from` says where it starts).
    pub fn predictions(&self, from: usize) -> api::Predictions {
        let log = self.wgc.calibration_log();
        let cost = self.wgc.cost();
        let from = from.max(self.predictions_dropped);
        api::Predictions {
            horizon: log.horizon,
            from,
            predictions: log
                .predictions
                .iter()
                .skip(from - self.predictions_dropped)
                .map(|p| api::PredictionRecord {
                    at: p.at,
                    start: p.start,
                    driver: p.taxi,
                    predicted: p.predicted,
                    model: p.model,
                    optimised: p.optimised,
                })
                .collect(),
            driver_ids: self.ids.clone(),
            cost: api::Cost {
                forecasts: cost.forecasts,
                forecast_seconds: cost.forecast_seconds,
                queries: cost.queries,
                query_seconds: cost.query_seconds,
            },
        }
    }

    pub fn info(&self) -> api::Info {
        let p = self.wgc.params();
        api::Info {
            version: env!("CARGO_PKG_VERSION").to_string(),
            network: self.net_name.clone(),
            edges: self.net.num_edges(),
            junctions: self.net.num_nodes(),
            projection: self.geo.is_some(),
            clock: self.options.clock.clone(),
            knowledge: self.belief.kind().name().to_string(),
            strategy: self.options.strategy.name().to_string(),
            forecast_period: p.forecast_period,
            horizon: p.horizon,
            prediction_horizon: self.wgc.calibration_log().horizon,
            recalibrated: p.recalibrate,
            settings: p
                .settings(self.options.strategy.name())
                .into_iter()
                .collect(),
            epoch_unix: None,
        }
    }

    pub fn health(&self, now: f64) -> api::Health {
        let age = self.forecast.map(|s| (now - s.time).max(0.0));
        let period = self.wgc.params().forecast_period;
        let status = match age {
            None => "starting",
            Some(a) if a > STALE_PERIODS * period => "stale",
            Some(_) => "ready",
        };
        api::Health {
            status: status.to_string(),
            forecast_age: age,
            drivers: self.ids.len(),
            requests_open: self.open.len(),
        }
    }

    /// Drivers by status: idle, occupied, offline.
    pub fn drivers_by_status(&self) -> [usize; 3] {
        let mut n = [0; 3];
        for d in &self.drivers {
            n[match d {
                Driver::Idle { .. } => 0,
                Driver::Occupied { .. } => 1,
                Driver::Offline => 2,
            }] += 1;
        }
        n
    }

    pub fn requests_open(&self) -> usize {
        self.open.len()
    }

    /// The latest forecast's time and how long it took, milliseconds.
    pub fn last_forecast(&self) -> Option<(f64, f64)> {
        self.forecast.map(|s| (s.time, s.millis))
    }
}

impl Engine {
    /// Every forecast from index `from` on, as the calibration instrument bins
    /// them.
    pub fn forecast_log(&self, from: usize) -> api::ForecastLogBody {
        let log = &self.wgc.calibration_log().forecasts;
        api::ForecastLogBody {
            edges: log.ne,
            bin: log.bin,
            bins: log.bins,
            servable: log.servable.clone(),
            from,
            forecasts: log
                .forecasts
                .iter()
                .skip(from)
                .map(|f| api::ForecastBinsRecord {
                    t0: f.t0,
                    q: f.q.clone(),
                    d: f.d.clone(),
                    a: f.a.clone(),
                    tau: f.tau.clone(),
                })
                .collect(),
        }
    }
}

/// `e` and each of its sources, joined by `: `.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cause = c.source();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn grid10() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../nets/grid10.net.xml")
    }

    fn engine() -> Engine {
        let path = grid10();
        let net = Arc::new(Network::load_for_taxis(&path).unwrap());
        Engine::new(
            net,
            &path,
            &Scenario::default(),
            EngineOptions {
                strategy: StrategyKind::Wgc,
                knowledge: Knowledge::Learned,
                clock: "external".into(),
            },
        )
        .unwrap()
    }

    fn idle(id: &str, edge: &str) -> api::DriverUpdate {
        api::DriverUpdate {
            id: id.into(),
            status: api::DriverStatus::Idle,
            position: Some(api::Place::Edge {
                edge: edge.into(),
                offset: None,
            }),
            dropoff: None,
            pickup: None,
            eta: None,
        }
    }

    fn open(id: &str, edge: &str, t: f64) -> api::NewRequest {
        api::NewRequest {
            id: id.into(),
            place: api::Place::Edge {
                edge: edge.into(),
                offset: None,
            },
            time: Some(t),
            patience: None,
        }
    }

    /// Requests on a few edges over 200 s, some ended; the journal of it all.
    fn history(e: &mut Engine) -> Vec<Durable> {
        e.update_drivers(0.0, &[idle("a", "A0A1"), idle("b", "C3C4")])
            .unwrap();
        let mut journal = Vec::new();
        for k in 0..20 {
            let t = 10.0 * k as f64;
            let edge = ["A1A2", "B2B3", "D4D5"][k % 3];
            let body = api::RequestsBody {
                time: Some(t),
                opened: vec![open(&format!("r{k}"), edge, t)],
                ended: if k % 4 == 3 {
                    vec![api::RequestEnd {
                        id: format!("r{}", k - 1),
                        outcome: api::Outcome::Matched,
                        driver: Some("a".into()),
                        time: Some(t),
                    }]
                } else {
                    Vec::new()
                },
                waiting: None,
            };
            e.update_requests(t, &body).unwrap();
            journal.extend(e.drain_journal());
        }
        journal
    }

    fn rates(e: &mut Engine, t: f64) -> Vec<Vec<f64>> {
        e.forecast(t);
        let v = e.forecast_view(t, true).unwrap();
        v.edges.into_iter().map(|x| x.rate).collect()
    }

    #[test]
    fn a_state_or_the_journal_it_summarises_restore_the_same_demand_and_requests() {
        let mut live = engine();
        let journal = history(&mut live);
        let state = live.state();
        let text = serde_json::to_string(&state).unwrap();
        let back: EngineState = serde_json::from_str(&text).unwrap();
        assert!(back == state, "the state read back differs");

        let mut from_state = engine();
        let r = from_state.restore_state(back).unwrap();
        assert_eq!(r, Restored::default());
        let mut from_journal = engine();
        assert_eq!(from_journal.restore(&journal), 0);

        assert_eq!(live.requests_open(), 15);
        for e in [&from_state, &from_journal] {
            assert_eq!(e.requests_open(), live.requests_open());
            assert_eq!(e.clock(), live.clock());
        }
        // Drivers come back offline, numbered as before.
        assert_eq!(from_state.drivers_by_status(), [0, 0, 2]);
        assert_eq!(from_state.predictions(0).driver_ids, vec!["a", "b"]);
        let want = rates(&mut live, 250.0);
        assert!(want.iter().flatten().any(|&r| r > 0.0));
        assert_eq!(rates(&mut from_state, 250.0), want);
        assert_eq!(rates(&mut from_journal, 250.0), want);
    }

    #[test]
    fn a_learned_state_of_other_settings_is_refused() {
        let mut live = engine();
        history(&mut live);
        let mut state = live.state();
        if let Some(l) = &mut state.learned {
            // Another network's counts.
            let mut other = serde_json::to_value(&*l).unwrap();
            other["unit"].as_array_mut().unwrap().pop();
            *l = serde_json::from_value(other).unwrap();
        }
        assert_eq!(engine().restore_state(state), Err(RestoreError::Learned));
    }

    #[test]
    fn forgotten_predictions_keep_their_indices() {
        let mut e = engine();
        e.set_prediction_limit(3);
        e.update_drivers(0.0, &[idle("a", "A0A1"), idle("b", "C3C4")])
            .unwrap();
        e.forecast(0.0);
        let ask = |d: &str| api::Ask {
            driver: d.into(),
            from: None,
            at: None,
            reason: api::AskReason::Replan,
            min_edges: None,
        };
        for k in 0..10 {
            e.recommend(k as f64, &[ask("a"), ask("b")], false).unwrap();
        }
        let all = e.predictions(0);
        assert!(
            all.from >= 14 && all.from + all.predictions.len() == 20,
            "{all:?}"
        );
        let tail = e.predictions(18);
        assert_eq!((tail.from, tail.predictions.len()), (18, 2));
        assert_eq!(tail.predictions, all.predictions[18 - all.from..]);
        // The forecast log holds the latest forecast only.
        assert_eq!(e.wgc.calibration_log().forecasts.forecasts.len(), 1);
    }

    #[test]
    fn at_most_one_driver_stands_on_an_edge_at_a_time() {
        let path = grid10();
        let net = Arc::new(Network::load_for_taxis(&path).unwrap());
        let mut scenario = Scenario::default();
        scenario.strategy.wgc.stand = 300.0;
        scenario.strategy.wgc.stand_replanned = true;
        let mut e = Engine::new(
            net.clone(),
            &path,
            &scenario,
            EngineOptions {
                strategy: StrategyKind::Wgc,
                knowledge: Knowledge::Oracle,
                clock: "external".into(),
            },
        )
        .unwrap();
        // Three drivers on each of the network's edges: far more than the
        // passengers, so standing often beats cruising.
        let mut updates = Vec::new();
        for k in 0..net.num_edges() {
            let edge = &net.edge(EdgeIdx(k as u32)).id;
            for d in 0..3 {
                updates.push(idle(&format!("d{k}-{d}"), edge));
            }
        }
        e.update_drivers(0.0, &updates).unwrap();
        e.forecast(0.0);
        let asks: Vec<api::Ask> = updates
            .iter()
            .map(|u| api::Ask {
                driver: u.id.clone(),
                from: None,
                at: Some(0.0),
                reason: api::AskReason::BecameIdle,
                min_edges: None,
            })
            .collect();
        let first = e.recommend(0.0, &asks, false).unwrap();
        let stands = |r: &api::Recommendations| -> Vec<String> {
            r.recommendations
                .iter()
                .filter(|x| x.stand_seconds.is_some())
                .map(|x| x.path[0].clone())
                .collect()
        };
        let stood = stands(&first);
        assert!(stood.len() > 10, "only {} stand", stood.len());
        let edges: HashSet<&String> = stood.iter().collect();
        assert_eq!(edges.len(), stood.len(), "two stand on one edge: {stood:?}");
        // The others asking within those stands stand nowhere one does, and
        // on an edge each at most.
        let held: HashSet<&String> = first
            .recommendations
            .iter()
            .filter(|x| x.stand_seconds.is_some())
            .map(|x| &x.driver)
            .collect();
        let others: Vec<api::Ask> = asks
            .iter()
            .filter(|a| !held.contains(&a.driver))
            .cloned()
            .collect();
        let again = e.recommend(10.0, &others, false).unwrap();
        let second = stands(&again);
        assert!(
            second.iter().all(|edge| !edges.contains(edge)),
            "a second driver stands where one does: {second:?}"
        );
        assert_eq!(
            second.iter().collect::<HashSet<_>>().len(),
            second.len(),
            "two stand on one edge: {second:?}"
        );
        // An edge is free again once its stand is over, or once the driver
        // standing there asks again.
        let (a, b) = (TaxiIdx(0), TaxiIdx(1));
        let (e1, e2) = ([EdgeIdx(0)], [EdgeIdx(1)]);
        assert!(e.may_stand(a, &e1, 1000.0, Some(300.0)));
        assert!(!e.may_stand(b, &e1, 1001.0, Some(300.0)), "two on one edge");
        assert!(
            e.may_stand(b, &e1, 1300.5, Some(300.0)),
            "a stand over blocks"
        );
        assert!(e.may_stand(a, &e2, 1301.0, Some(300.0)));
        assert!(
            !e.may_stand(a, &e1, 1302.0, Some(300.0)),
            "b's stand was lost"
        );
        assert!(!e.may_stand(b, &e1, 1303.0, None));
        assert!(
            e.may_stand(a, &e1, 1304.0, Some(300.0)),
            "b kept e1 after asking again"
        );
        assert!(
            e.may_stand(b, &e2, 1305.0, Some(300.0)),
            "a kept e2 after asking again"
        );
        // Left to the client, every stand the strategy chose is passed on.
        e.set_stands_kept(false);
        assert!(e.may_stand(a, &e2, 1306.0, Some(300.0)));
        assert!(!e.may_stand(a, &e2, 1307.0, None));
    }
}
