//! The service's messages, as the clients send and receive them (JSON). The
//! OpenAPI document is generated from these types; the engine reads and writes
//! them, so the document cannot drift from what the handlers do.
//!
//! Times are seconds on the service's clock: wall-clock seconds since the
//! service's state began (`--clock wall`, the default; a message's own `time` is
//! then ignored), or whatever clock the clients keep (`--clock external`: every
//! message carries its `time`, say a simulation's seconds).

/// The largest magnitude a time in a message may have, in seconds (about three
/// years): the learned demand keeps one bin per 300 s from 0 to the latest time
/// it was told, so a time beyond this would ask it for millions of bins.
pub const MAX_SECONDS: f64 = 1e8;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Where a driver, a passenger or a drop-off is: a SUMO edge and metres into it,
/// or a longitude and latitude, put on the nearest taxi lane within
/// [`crate::engine::SNAP_DISTANCE`] metres (only on networks with a projection).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(untagged, deny_unknown_fields)]
pub enum Place {
    Edge {
        /// The SUMO edge id.
        #[schema(min_length = 1)]
        edge: String,
        /// Metres from the edge's start (0 when left out; at most the edge's
        /// length).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schema(minimum = 0.0)]
        offset: Option<f64>,
    },
    LonLat {
        #[schema(minimum = -180.0, maximum = 180.0)]
        lon: f64,
        #[schema(minimum = -90.0, maximum = 90.0)]
        lat: f64,
    },
}

/// What a driver is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DriverStatus {
    /// Free and cruising: the driver the service recommends paths to.
    Idle,
    /// Fetching or carrying a passenger.
    Occupied,
    /// Not working: left out of the forecast.
    Offline,
}

/// One driver's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DriverUpdate {
    #[schema(min_length = 1)]
    pub id: String,
    pub status: DriverStatus,
    /// Where the driver is (needed unless offline).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Place>,
    /// Occupied only: where the passenger is dropped off (the driver is idle
    /// again there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dropoff: Option<Place>,
    /// Occupied only: where a passenger still to be picked up waits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pickup: Option<Place>,
    /// Occupied only: when the driver reaches the drop-off, if known (else the
    /// service takes the shortest time on its travel times).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub eta: Option<f64>,
}

/// Drivers' states, one driver or many.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DriversBody {
    /// The clients' clock (required under `--clock external`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
    pub drivers: Vec<DriverUpdate>,
}

/// A passenger asking for a ride.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewRequest {
    #[schema(min_length = 1)]
    pub id: String,
    /// Where the passenger waits.
    pub place: Place,
    /// When they asked (the message's time when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
    /// Seconds they are willing to wait, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0)]
    pub patience: Option<f64>,
}

/// How a request ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A driver took it (`driver` says which).
    Matched,
    /// The passenger withdrew.
    Cancelled,
    /// The passenger's patience ran out.
    Expired,
}

/// A request's end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RequestEnd {
    pub id: String,
    pub outcome: Outcome,
    /// The driver who took it (`matched` only; required then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver: Option<String>,
    /// When it ended (the message's time when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
}

/// New requests and ended ones, in one call.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RequestsBody {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
    /// New waiting passengers, applied before `ended`.
    #[serde(default)]
    pub opened: Vec<NewRequest>,
    #[serde(default)]
    pub ended: Vec<RequestEnd>,
    /// When given, exactly these open requests wait for a driver; every other
    /// open one is assigned (a driver is on the way, the match not yet sure) and
    /// is left out of the forecast until it ends or is listed again. Applied
    /// after `opened` and `ended`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waiting: Option<Vec<String>>,
}

/// One edge's current travel time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EdgeTime {
    pub edge: String,
    /// Seconds to drive the edge now (at least its free-flow time is taken).
    #[schema(exclusive_minimum = 0.0)]
    pub seconds: f64,
}

/// Travel times, for the edges the client measured (the others keep theirs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrafficBody {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
    pub edges: Vec<EdgeTime>,
}

/// What a call that changes state took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Accepted {
    /// Items applied.
    pub accepted: usize,
    /// The service's clock after the call.
    pub time: f64,
}

/// Why a driver asks for a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AskReason {
    /// It just became idle (entered service, dropped a passenger off).
    #[default]
    BecameIdle,
    /// It nears the end of its path unmatched.
    PathEnding,
    /// A new forecast was made and it is still on a path (see
    /// [`ForecastMade::replan`]).
    Replan,
}

/// One driver asking for a path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Ask {
    pub driver: String,
    /// The edge the path starts after (the driver's edge, or the last it is
    /// committed to); its current edge when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// When the driver leaves `from`; estimated from its position and the
    /// edge's travel time when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub at: Option<f64>,
    #[serde(default)]
    pub reason: AskReason,
    /// Edges the path should have at least (1 when left out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1, maximum = 64)]
    pub min_edges: Option<usize>,
}

/// Drivers asking together: their paths are chosen jointly, each seeing the
/// competition of the ones before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RecommendBody {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
    pub drivers: Vec<Ask>,
    /// Also give each path as longitude/latitude points (networks with a
    /// projection only).
    #[serde(default)]
    pub polyline: bool,
}

/// One driver's recommendation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Recommendation {
    pub driver: String,
    /// The SUMO edges to drive, the first a successor of the ask's `from`;
    /// empty when there is none (`none_because` says why).
    pub path: Vec<String>,
    /// The path as `[lon, lat]` points, when asked and the network has a
    /// projection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polyline: Option<Vec<[f64; 2]>>,
    /// The expected seconds to a match, E[min(T, H)] with H the calibration
    /// horizon, as the service reports it: recalibrated online from the
    /// outcomes it has seen, when it does that, else the model's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_seconds: Option<f64>,
    /// The model's own E[min(T, H)] for the path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_seconds: Option<f64>,
    /// What the path search minimised for this path, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective_seconds: Option<f64>,
    /// Seconds the driver should first wait parked near the start of the
    /// path's first edge, when standing beats cruising there and (unless the
    /// service runs with `--stands client`) no other driver it told to stand
    /// there is still standing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stand_seconds: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub none_because: Option<String>,
}

/// The forecast an answer came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForecastStamp {
    /// The clock at the forecast's start.
    pub time: f64,
    /// Seconds between then and the answer.
    pub age: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Recommendations {
    pub time: f64,
    /// `None` before the first forecast (every recommendation is then empty).
    pub forecast: Option<ForecastStamp>,
    /// One per ask, in the asks' order.
    pub recommendations: Vec<Recommendation>,
}

/// Ask for a forecast now (under `--clock external`, at `time`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ForecastBody {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = -1e8, maximum = 1e8)]
    pub time: Option<f64>,
}

/// Idle drivers still on a path should ask again: keep the edge they are on and
/// `keep` more of their path (one more within `turn_room` metres of their
/// edge's end, on edges at least `turn_room_density` vehicles per lane-km and
/// `turn_room_queue` vehicles per lane).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Replan {
    pub keep: usize,
    pub turn_room: f64,
    pub turn_room_density: f64,
    pub turn_room_queue: f64,
}

/// A forecast made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForecastMade {
    /// The clock at its start.
    pub time: f64,
    /// `false` when it failed and the previous one is kept (`error` says why).
    pub made: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Milliseconds it took.
    pub millis: f64,
    /// When the next one is due.
    pub next_due: f64,
    /// Set when drivers on a path should ask again now.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replan: Option<Replan>,
    /// Idle drivers, waiting passengers and occupied drivers it started from.
    pub idle: usize,
    pub waiting: usize,
    pub occupied: usize,
}

/// One edge in the forecast: per bin of the horizon, the mean waiting
/// passengers, the mean idle drivers and the arrival rate (per second) the
/// service believes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct EdgeForecast {
    pub edge: String,
    pub waiting: Vec<f32>,
    pub idle: Vec<f32>,
    pub rate: Vec<f64>,
}

/// The latest forecast, for a dashboard.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForecastView {
    pub time: f64,
    pub age: f64,
    /// Seconds per bin; bin `b` covers `[time + b * bin, time + (b + 1) * bin)`.
    pub bin: f64,
    pub bins: usize,
    /// Edges with anything forecast on them (every edge with `all`).
    pub edges: Vec<EdgeForecast>,
}

/// What the service runs: its network, its model's settings, its clock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Info {
    pub version: String,
    pub network: String,
    pub edges: usize,
    pub junctions: usize,
    /// Whether lon/lat places can be used.
    pub projection: bool,
    /// `wall` or `external`.
    pub clock: String,
    /// What the model knows of the demand: `learned`, `history` or `oracle`.
    pub knowledge: String,
    pub strategy: String,
    /// Seconds between forecasts.
    pub forecast_period: f64,
    /// Seconds a forecast looks ahead.
    pub horizon: f64,
    /// The calibration horizon H of `expected_seconds`.
    pub prediction_horizon: f64,
    /// Whether `expected_seconds` is recalibrated online.
    pub recalibrated: bool,
    /// The strategy's settings, `<strategy>.<parameter>` = value.
    pub settings: std::collections::BTreeMap<String, String>,
    /// Under `--clock wall`: the Unix time (seconds) the service's clock counts
    /// from, so that a client can give times (`eta`, a request's `time`) on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epoch_unix: Option<f64>,
}

/// A prediction the service made, for calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PredictionRecord {
    /// When it was made.
    pub at: f64,
    /// When the path starts.
    pub start: f64,
    /// The driver's index (order of first appearance); `driver_ids` names them.
    pub driver: usize,
    /// E[min(T, H)] as reported.
    pub predicted: f64,
    /// The model's own, when the reported one is recalibrated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<f64>,
    /// What the search minimised.
    pub optimised: f64,
}

/// The service's own work so far.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
pub struct Cost {
    pub forecasts: usize,
    pub forecast_seconds: f64,
    pub queries: usize,
    pub query_seconds: f64,
}

/// Every prediction from index `from` on, and the driver ids they number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Predictions {
    pub horizon: f64,
    pub from: usize,
    pub predictions: Vec<PredictionRecord>,
    pub driver_ids: Vec<String>,
    pub cost: Cost,
}

/// `GET /healthz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ready`, `stale` (the latest forecast is older than three periods) or
    /// `starting` (no forecast yet).
    pub status: String,
    /// Age of the latest forecast, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forecast_age: Option<f64>,
    pub drivers: usize,
    pub requests_open: usize,
}

/// Every error: which field or item was wrong, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ErrorBody {
    pub error: String,
    /// The field or item the error is about, when there is one
    /// (`drivers[3].position.edge`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// What kind of error, for programs: `malformed` (not JSON), `invalid` (a
    /// field's value or type), `unknown` (names a driver, request or edge the
    /// service does not know), `unauthorized`, `too_large`,
    /// `unsupported_media_type`, `timeout`, `overloaded`, `no_forecast`,
    /// `not_found`, `method_not_allowed`, `storage`, `internal`.
    #[serde(default)]
    pub code: String,
}

/// One forecast as the calibration instrument bins it: per bin of its horizon
/// and edge (`[bin * edges + edge]`, edges in the network's order), the mean
/// waiting passengers, mean idle drivers and allocations, and the travel times
/// it used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForecastBinsRecord {
    pub t0: f64,
    pub q: Vec<f32>,
    pub d: Vec<f32>,
    pub a: Vec<f32>,
    pub tau: Vec<f32>,
}

/// Every forecast from index `from` on, binned alike, for calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForecastLogBody {
    pub edges: usize,
    /// Seconds per bin.
    pub bin: f64,
    pub bins: usize,
    /// Per edge, the share of its passengers a passing driver can stop for.
    pub servable: Vec<f64>,
    pub from: usize,
    pub forecasts: Vec<ForecastBinsRecord>,
}
