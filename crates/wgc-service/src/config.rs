//! What `wgc-sumo serve` is started with, and why it may not start.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use wgc_core::scenario::{Knowledge, Scenario, StrategyKind};

/// Whose clock the service keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockKind {
    /// Seconds since the state's epoch, read off the machine's clock; messages'
    /// `time` is ignored, forecasts are refreshed in the background.
    Wall,
    /// The clients' clock: every message carries its `time`; forecasts are made
    /// when a client asks (`POST /v1/forecast`).
    External,
}

impl ClockKind {
    pub fn name(self) -> &'static str {
        match self {
            ClockKind::Wall => "wall",
            ClockKind::External => "external",
        }
    }
}

impl std::fmt::Display for ClockKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ClockKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "wall" => Ok(ClockKind::Wall),
            "external" => Ok(ClockKind::External),
            _ => Err(format!("{s:?}: the clock is wall or external")),
        }
    }
}

/// Who keeps one standing driver per edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StandsKept {
    /// The service: a driver is told to stand only where no other driver it told
    /// to stand is still idle within its stand.
    Service,
    /// The client, which knows where its drivers do stand (a co-simulation
    /// hears from SUMO which stops were taken): the service passes on every
    /// stand the strategy chose.
    Client,
}

impl std::str::FromStr for StandsKept {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "service" => Ok(StandsKept::Service),
            "client" => Ok(StandsKept::Client),
            _ => Err(format!(
                "{s:?}: one standing driver per edge is kept by the service or the client"
            )),
        }
    }
}

/// How much the service takes at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Calls handled at once; more wait in the queue.
    pub max_in_flight: usize,
    /// Calls waiting for one of those places; beyond, a call is answered 503
    /// with `Retry-After` at once.
    pub max_queue: usize,
    /// The largest request body, bytes (413 beyond).
    pub body_bytes: usize,
    /// A request body must have arrived this long after the call began (408).
    pub body_seconds: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_in_flight: 32,
            max_queue: 64,
            // 10 000 drivers with lon/lat positions are about 1 MiB.
            body_bytes: 8 << 20,
            body_seconds: 30.0,
        }
    }
}

/// Everything `serve` is started with.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    /// The network (`.net.xml` or `.net.xml.gz`).
    pub net: PathBuf,
    pub scenario: Scenario,
    pub listen: SocketAddr,
    /// The file of accepted bearer tokens, one a line.
    pub token_file: Option<PathBuf>,
    /// Serve without a token: only with this, and only when no token file is given.
    pub insecure_no_token: bool,
    /// The state directory (`None`: nothing survives the process).
    pub state: Option<PathBuf>,
    pub clock: ClockKind,
    pub knowledge: Knowledge,
    pub strategy: StrategyKind,
    pub limits: Limits,
    /// How often the state is saved (and its log cut).
    pub save_every: Duration,
    /// Predictions kept for `GET /v1/predictions`.
    pub keep_predictions: usize,
    /// Forecasts whose bins `GET /v1/forecasts/log` keeps (at least the latest).
    pub keep_forecasts: usize,
    /// Who keeps one standing driver per edge.
    pub stands: StandsKept,
    /// How long in-flight calls may take to finish once a signal asks the
    /// service to stop.
    pub shutdown_grace: Duration,
}

impl ServeConfig {
    /// The defaults for a network and scenario: loopback port 8080, no token
    /// file (which `serve` refuses unless `insecure_no_token`), no state, the
    /// wall clock, learned demand, `wgc`.
    pub fn new(net: PathBuf, scenario: Scenario) -> ServeConfig {
        ServeConfig {
            net,
            scenario,
            listen: SocketAddr::from(([127, 0, 0, 1], 8080)),
            token_file: None,
            insecure_no_token: false,
            state: None,
            clock: ClockKind::Wall,
            knowledge: Knowledge::Learned,
            strategy: StrategyKind::Wgc,
            limits: Limits::default(),
            save_every: Duration::from_secs(5),
            keep_predictions: 100_000,
            keep_forecasts: 1,
            stands: StandsKept::Service,
            shutdown_grace: Duration::from_secs(10),
        }
    }
}

/// Why the service does not start (or stopped on an error).
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(
        "no --token-file: the service checks a bearer token on every call; give a file of tokens (one a line), or --insecure-no-token to serve without (never on a shared machine)"
    )]
    NoToken,
    #[error("--token-file and --insecure-no-token: give one of them")]
    TokenAndInsecure,
    #[error("token file {}: {source}", path.display())]
    TokenFile {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("token file {}: no token in it (one a line; blank lines and # comments are ignored)", path.display())]
    NoTokenInFile { path: PathBuf },
    #[error("{what}: {message}")]
    Setting { what: String, message: String },
    #[error("network {}", path.display())]
    Network {
        path: PathBuf,
        source: wgc_core::net::NetError,
    },
    #[error("the engine")]
    Engine(#[from] crate::engine::EngineError),
    #[error("state")]
    Store(#[from] crate::store::StoreError),
    #[error("state in {}", path.display())]
    Restore {
        path: PathBuf,
        source: crate::engine::RestoreError,
    },
    #[error("cannot listen on {addr}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("{what}")]
    Io {
        what: String,
        source: std::io::Error,
    },
}
