//! WGC through the recommendation service (`wgc-sumo serve`): the co-simulation
//! as the service's client, over a real socket. What the controller knows of the
//! market goes out as the fleet API has it (drivers' states and places, requests
//! opened and ended, travel times), and the paths come back; the service runs on
//! the run's clock (`--clock external`), so the same seed gives the same run as
//! in-process `wgc`, which is what makes every result in the project a test of
//! the thing a fleet would deploy.
//!
//! Requests and their ends are read off the run's own event log (`Request`,
//! `Match`, `Abandon` rows) and sent before the next call that needs them: a
//! forecast or a recommendation. That keeps the service's learned demand and
//! online recalibration in step with what in-process WGC would have seen at the
//! same moments.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::events::{Event, EventKind};
use wgc_core::calibration::{CalibrationLog, ForecastBins, ForecastLog, LoggedPrediction};
use wgc_core::net::{EdgeIdx, Network, NodeIdx};
use wgc_core::strategy::market::{DriverState, Market};
use wgc_core::strategy::{
    Ask, AskReason, Recommendation, Replan, Snapshot, SnapshotUse, Strategy, StrategyCost,
    StrategyCtx, StrategyError, StrategyKind, TaxiIdx,
};
use wgc_service::api;

/// Why the service could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RemoteError {
    #[error("cannot reach the service at {url}: {message}")]
    Connect { url: String, message: String },
    #[error("the service at {url} answered {status} to {what}: {message}")]
    Status {
        url: String,
        what: String,
        status: u16,
        message: String,
    },
    #[error("the service at {url} sent what this client cannot read ({what}): {message}")]
    Garbled {
        url: String,
        what: String,
        message: String,
    },
    #[error("the service at {url} does not fit this run: {message}")]
    Mismatch { url: String, message: String },
    #[error("the service's first forecast (t = {time} s) failed: {message}")]
    FirstForecast { time: f64, message: String },
    #[error("cannot read the service's token file {path}")]
    Token {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot start the service ({what})")]
    Spawn {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("the service started for this run ended before it listened: {message}")]
    SpawnEnded { message: String },
}

/// A service this run started (`--service spawn`), ended with the run.
struct Spawned {
    child: Child,
}

impl Drop for Spawned {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The HTTP side: one connection kept alive, a token on every call.
struct Http {
    agent: ureq::Agent,
    base: String,
    auth: String,
    calls: usize,
    seconds: f64,
}

impl Http {
    fn new(base: &str, token: &str, timeout: Duration) -> Http {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .timeout_global(Some(timeout))
            .http_status_as_error(false)
            .max_idle_connections_per_host(2)
            .build()
            .into();
        Http {
            agent,
            base: base.trim_end_matches('/').to_string(),
            auth: format!("Bearer {token}"),
            calls: 0,
            seconds: 0.0,
        }
    }

    fn call<B: Serialize, R: DeserializeOwned>(
        &mut self,
        method: &str,
        path: &str,
        body: Option<&B>,
    ) -> Result<R, RemoteError> {
        let url = format!("{}{path}", self.base);
        let what = format!("{method} {path}");
        let started = Instant::now();
        let sent = match (method, body) {
            ("GET", _) => self
                .agent
                .get(&url)
                .header("Authorization", &self.auth)
                .call(),
            ("PUT", Some(b)) => self
                .agent
                .put(&url)
                .header("Authorization", &self.auth)
                .send_json(b),
            (_, Some(b)) => self
                .agent
                .post(&url)
                .header("Authorization", &self.auth)
                .send_json(b),
            (_, None) => self
                .agent
                .post(&url)
                .header("Authorization", &self.auth)
                .send_empty(),
        };
        let mut resp = sent.map_err(|e| RemoteError::Connect {
            url: self.base.clone(),
            message: e.to_string(),
        })?;
        let status = resp.status().as_u16();
        let text = resp
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_string()
            .map_err(|e| RemoteError::Garbled {
                url: self.base.clone(),
                what: what.clone(),
                message: e.to_string(),
            })?;
        self.calls += 1;
        self.seconds += started.elapsed().as_secs_f64();
        if !(200..300).contains(&status) {
            let message = serde_json::from_str::<api::ErrorBody>(&text)
                .map(|b| b.error)
                .unwrap_or(text);
            return Err(RemoteError::Status {
                url: self.base.clone(),
                what,
                status,
                message,
            });
        }
        serde_json::from_str(&text).map_err(|e| RemoteError::Garbled {
            url: self.base.clone(),
            what,
            message: e.to_string(),
        })
    }
}

/// How to reach the service: a URL and a token file, or one to start.
#[derive(Debug, Clone, PartialEq)]
pub enum ServiceTarget {
    Url {
        url: String,
        token_file: PathBuf,
    },
    /// Start `wgc-sumo serve` for the run on a free loopback port.
    Spawn,
}

impl ServiceTarget {
    /// As the summary names it.
    pub fn describe(&self) -> String {
        match self {
            ServiceTarget::Spawn => "spawned for the run (wgc-sumo serve --clock external)".into(),
            ServiceTarget::Url { url, .. } => url.clone(),
        }
    }
}

/// What a spawned service runs with.
pub struct SpawnSpec<'a> {
    /// The `wgc-sumo` binary.
    pub program: &'a Path,
    pub network: &'a Path,
    /// The run's scenario, as a file the service reads.
    pub scenario: &'a Path,
    pub knowledge: &'a str,
    pub strategy: StrategyKind,
    /// Where the token file and the service's log go.
    pub dir: &'a Path,
}

/// WGC behind the service, as the controller's cruising strategy.
pub struct RemoteWgc {
    http: Http,
    kind: StrategyKind,
    /// The run's taxi ids in book order: the service numbers drivers in the
    /// order it first hears of them, so it is told all of them at once first.
    taxis: Vec<String>,
    /// An edge into each junction, to name a drop-off junction by an edge.
    into_node: Vec<Option<EdgeIdx>>,
    edge_ids: Vec<String>,
    /// Events of the run's log already read, and the requests opened and ended
    /// in them not yet sent.
    read: usize,
    pending: api::RequestsBody,
    /// What the service predicted and forecast, read back at the run's end.
    fetched: Option<(CalibrationLog, StrategyCost)>,
    next_due: Option<f64>,
    replan: Option<Replan>,
    forecasts: usize,
    _spawned: Option<Spawned>,
}

fn token_of(path: &Path) -> Result<String, RemoteError> {
    let text = std::fs::read_to_string(path).map_err(|source| RemoteError::Token {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .map(String::from)
        .ok_or_else(|| RemoteError::Token {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::InvalidData, "it holds no token"),
        })
}

/// A random token for a service this run starts: 32 bytes from the kernel.
fn fresh_token() -> Result<String, RemoteError> {
    use std::io::Read as _;
    let mut bytes = [0u8; 32];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .map_err(|source| RemoteError::Spawn {
            what: "reading /dev/urandom for a token".into(),
            source,
        })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Starts `wgc-sumo serve` on a free loopback port and waits until it listens;
/// the URL it listens on and its token.
fn spawn(spec: &SpawnSpec, timeout: Duration) -> Result<(Spawned, String, String), RemoteError> {
    use std::io::BufRead as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    let token = fresh_token()?;
    let token_file = spec.dir.join("service-token");
    let spawn_err = |what: &str| {
        let what = what.to_string();
        move |source| RemoteError::Spawn { what, source }
    };
    {
        use std::io::Write as _;
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .mode(0o600)
            .open(&token_file)
            .map_err(spawn_err("writing its token file"))?;
        writeln!(f, "{token}").map_err(spawn_err("writing its token file"))?;
    }
    let mut log = std::fs::File::create(spec.dir.join("service.log"))
        .map_err(spawn_err("creating service.log"))?;
    let mut child = Command::new(spec.program)
        .arg("serve")
        .arg(spec.network)
        .arg("--scenario")
        .arg(spec.scenario)
        .args(["--clock", "external", "--listen", "127.0.0.1:0"])
        .args([
            "--knowledge",
            spec.knowledge,
            "--strategy",
            spec.strategy.name(),
        ])
        // Every prediction of the run, for the instrument (a long run makes more
        // than a service keeps by default).
        .args([
            "--keep-predictions",
            "1000000000",
            "--keep-forecasts",
            "1000000000",
        ])
        // The run keeps one standing taxi per edge itself, from the stops SUMO
        // took, as it does in process.
        .args(["--stands", "client"])
        .arg("--token-file")
        .arg(&token_file)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(spawn_err(&format!(
            "running {} serve",
            spec.program.display()
        )))?;
    // The service logs the address it listens on; its log goes to service.log.
    let stderr = child.stderr.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::Write as _;
        let mut tx = Some(tx);
        for line in std::io::BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            let _ = writeln!(log, "{line}");
            if let Some(url) = line
                .split_whitespace()
                .find(|w| w.starts_with("http://"))
                .filter(|_| line.contains("listening on"))
            {
                if let Some(tx) = tx.take() {
                    let _ = tx.send(url.trim_end_matches(',').to_string());
                }
            }
        }
    });
    let spawned = Spawned { child };
    let ended = |why: String| RemoteError::SpawnEnded {
        message: format!("{why}; see {}", spec.dir.join("service.log").display()),
    };
    let url = match rx.recv_timeout(timeout) {
        Ok(url) => url,
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
            return Err(ended("it ended before it listened".into()))
        }
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            return Err(ended(format!("it did not listen within {timeout:?}")))
        }
    };
    Ok((spawned, url, token))
}

impl RemoteWgc {
    /// Connects (or starts the service), checks that it runs what this run needs
    /// on the same network, and registers the fleet in book order.
    pub fn connect(
        target: &ServiceTarget,
        spawn_spec: Option<SpawnSpec>,
        kind: StrategyKind,
        net: &Network,
        taxis: Vec<String>,
        timeout: Duration,
    ) -> Result<RemoteWgc, RemoteError> {
        let (spawned, url, token) = match target {
            ServiceTarget::Url { url, token_file } => (None, url.clone(), token_of(token_file)?),
            ServiceTarget::Spawn => {
                let spec = spawn_spec.expect("a spawn spec for --service spawn");
                let (s, url, token) = spawn(&spec, timeout)?;
                (Some(s), url, token)
            }
        };
        let mut http = Http::new(&url, &token, timeout);
        let info: api::Info = http.call::<(), _>("GET", "/v1/info", None)?;
        let mismatch = |message: String| RemoteError::Mismatch {
            url: url.clone(),
            message,
        };
        if info.clock != "external" {
            return Err(mismatch(format!(
                "it runs on the {} clock; a co-simulation needs `serve --clock external`",
                info.clock
            )));
        }
        if info.strategy != kind.name() {
            return Err(mismatch(format!(
                "it runs {}, this run asks for {kind}",
                info.strategy
            )));
        }
        if info.edges != net.num_edges() || info.junctions != net.num_nodes() {
            return Err(mismatch(format!(
                "its network {} has {} taxi edges and {} junctions, this run's {} and {}",
                info.network,
                info.edges,
                info.junctions,
                net.num_edges(),
                net.num_nodes()
            )));
        }
        let mut into_node = vec![None; net.num_nodes()];
        for (k, e) in net.edges().iter().enumerate() {
            into_node[e.to.ix()].get_or_insert(EdgeIdx(k as u32));
        }
        let mut me = RemoteWgc {
            http,
            kind,
            taxis,
            into_node,
            edge_ids: net.edges().iter().map(|e| e.id.clone()).collect(),
            read: 0,
            pending: api::RequestsBody::default(),
            fetched: None,
            next_due: None,
            replan: None,
            forecasts: 0,
            _spawned: spawned,
        };
        let drivers: Vec<api::DriverUpdate> = me.taxis.iter().map(|id| offline(id)).collect();
        let _: api::Accepted = me.http.call(
            "POST",
            "/v1/drivers",
            Some(&api::DriversBody {
                time: Some(0.0),
                drivers,
            }),
        )?;
        Ok(me)
    }

    fn place(&self, e: EdgeIdx, offset: Option<f64>) -> api::Place {
        api::Place::Edge {
            edge: self.edge_ids[e.ix()].clone(),
            offset,
        }
    }

    /// Reads the run's event log from where it was last read: the requests
    /// opened and ended there go to the service with the next call.
    pub fn note_events(&mut self, events: &[Event]) {
        for ev in &events[self.read.min(events.len())..] {
            match &ev.kind {
                EventKind::Request { person, edge, .. } => {
                    self.pending.opened.push(api::NewRequest {
                        id: person.clone(),
                        place: api::Place::Edge {
                            edge: edge.clone(),
                            offset: None,
                        },
                        time: Some(ev.time),
                        patience: None,
                    })
                }
                EventKind::Match { taxi, person, .. } => self.pending.ended.push(api::RequestEnd {
                    id: person.clone(),
                    outcome: api::Outcome::Matched,
                    driver: Some(taxi.clone()),
                    time: Some(ev.time),
                }),
                EventKind::Abandon { person, .. } => self.pending.ended.push(api::RequestEnd {
                    id: person.clone(),
                    outcome: api::Outcome::Expired,
                    driver: None,
                    time: Some(ev.time),
                }),
                _ => {}
            }
        }
        self.read = events.len();
    }

    /// The requests noted since the last call, sent; with `waiting`, the ones
    /// still waiting for a driver too (the others are assigned).
    fn flush(&mut self, now: f64, waiting: Option<Vec<String>>) -> Result<(), RemoteError> {
        if self.pending.opened.is_empty() && self.pending.ended.is_empty() && waiting.is_none() {
            return Ok(());
        }
        let mut body = std::mem::take(&mut self.pending);
        body.time = Some(now);
        body.waiting = waiting;
        let _: api::Accepted = self.http.call("POST", "/v1/requests", Some(&body))?;
        Ok(())
    }

    /// Whether a forecast is due at `now`.
    pub fn wants_snapshot(&self, now: f64) -> bool {
        self.next_due.map_or(true, |due| now >= due)
    }

    /// The requests since the last call (`waiting`: the ids of those still
    /// waiting for a driver), the market and the travel times sent, then a
    /// forecast at `now`.
    pub fn observe(
        &mut self,
        market: &Market,
        waiting: Vec<String>,
        travel_time: &[f64],
        now: f64,
    ) -> Result<SnapshotUse, RemoteError> {
        // Matched in this step but not yet taken by SUMO: assigned, not waiting,
        // as the forecast in process sees them.
        self.flush(now, Some(waiting))?;
        let mut drivers: Vec<Option<api::DriverUpdate>> = vec![None; self.taxis.len()];
        for &(taxi, state) in &market.drivers {
            let id = self.taxis[taxi.ix()].clone();
            drivers[taxi.ix()] = Some(match state {
                DriverState::Idle { edge, offset } => api::DriverUpdate {
                    id,
                    status: api::DriverStatus::Idle,
                    position: Some(self.place(edge, offset)),
                    dropoff: None,
                    pickup: None,
                    eta: None,
                },
                DriverState::Busy {
                    at,
                    dropoff,
                    pickup,
                    eta,
                } => api::DriverUpdate {
                    id,
                    status: api::DriverStatus::Occupied,
                    position: at.map(|e| self.place(e, None)),
                    dropoff: Some(self.node_place(dropoff)),
                    pickup: pickup.map(|e| self.place(e, None)),
                    eta,
                },
            });
        }
        let drivers: Vec<api::DriverUpdate> = drivers
            .into_iter()
            .zip(&self.taxis)
            .map(|(d, id)| d.unwrap_or_else(|| offline(id)))
            .collect();
        let _: api::Accepted = self.http.call(
            "POST",
            "/v1/drivers",
            Some(&api::DriversBody {
                time: Some(now),
                drivers,
            }),
        )?;
        let edges = travel_time
            .iter()
            .zip(&self.edge_ids)
            .map(|(&seconds, edge)| api::EdgeTime {
                edge: edge.clone(),
                seconds,
            })
            .collect();
        let _: api::Accepted = self.http.call(
            "PUT",
            "/v1/traffic",
            Some(&api::TrafficBody {
                time: Some(now),
                edges,
            }),
        )?;
        let made: api::ForecastMade = self.http.call(
            "POST",
            "/v1/forecast",
            Some(&api::ForecastBody { time: Some(now) }),
        )?;
        self.next_due = Some(made.next_due);
        self.replan = made.replan.map(|r| Replan {
            keep: r.keep,
            turn_room: r.turn_room,
            turn_room_density: r.turn_room_density,
            turn_room_queue: r.turn_room_queue,
        });
        if made.made {
            self.forecasts += 1;
            return Ok(SnapshotUse::Used);
        }
        let why = made.error.unwrap_or_else(|| "no reason given".into());
        if self.forecasts == 0 {
            return Err(RemoteError::FirstForecast {
                time: now,
                message: why,
            });
        }
        Ok(SnapshotUse::KeptPrevious { why })
    }

    fn node_place(&self, node: NodeIdx) -> api::Place {
        let e = self.into_node[node.ix()].expect("a drop-off junction has an edge into it");
        // The junction is the edge's end.
        api::Place::Edge {
            edge: self.edge_ids[e.ix()].clone(),
            offset: None,
        }
    }

    /// Asks for paths, the requests since the last call sent first.
    pub fn recommend_at(
        &mut self,
        net: &Network,
        asks: &[Ask],
        now: f64,
    ) -> Result<Vec<Recommendation>, RemoteError> {
        self.flush(now, None)?;
        let body = api::RecommendBody {
            time: Some(now),
            drivers: asks
                .iter()
                .map(|a| api::Ask {
                    driver: self.taxis[a.taxi.ix()].clone(),
                    from: Some(self.edge_ids[a.from.ix()].clone()),
                    at: Some(a.at),
                    reason: match a.why {
                        AskReason::BecameIdle => api::AskReason::BecameIdle,
                        AskReason::PathEnding => api::AskReason::PathEnding,
                        AskReason::Replan => api::AskReason::Replan,
                    },
                    min_edges: Some(a.min_edges),
                })
                .collect(),
            polyline: false,
        };
        let got: api::Recommendations =
            self.http.call("POST", "/v1/recommendations", Some(&body))?;
        if got.recommendations.len() != asks.len() {
            return Err(RemoteError::Garbled {
                url: self.http.base.clone(),
                what: "POST /v1/recommendations".into(),
                message: format!(
                    "{} recommendations for {} asks",
                    got.recommendations.len(),
                    asks.len()
                ),
            });
        }
        got.recommendations
            .into_iter()
            .map(|r| {
                let path = r
                    .path
                    .iter()
                    .map(|id| {
                        net.edge_by_id(id).map_err(|_| RemoteError::Garbled {
                            url: self.http.base.clone(),
                            what: "POST /v1/recommendations".into(),
                            message: format!("its path names edge {id:?}, not in this network"),
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(Recommendation {
                    path,
                    expected_alloc: r.objective_seconds,
                    none_because: r.none_because,
                    stand: r.stand_seconds,
                })
            })
            .collect()
    }

    /// Reads back, at the run's end, what the service predicted and forecast for
    /// this run and its own cost, for the calibration instrument and the summary.
    pub fn finish(&mut self) -> Result<(), RemoteError> {
        let fetched = self.fetch_log()?;
        self.fetched = Some(fetched);
        Ok(())
    }

    /// What [`RemoteWgc::finish`] read back.
    pub fn calibration_log(&self) -> Option<&CalibrationLog> {
        self.fetched.as_ref().map(|f| &f.0)
    }

    pub fn cost(&self) -> Option<StrategyCost> {
        self.fetched.as_ref().map(|f| f.1)
    }

    fn fetch_log(&mut self) -> Result<(CalibrationLog, StrategyCost), RemoteError> {
        let p: api::Predictions = self
            .http
            .call::<(), _>("GET", "/v1/predictions?from=0", None)?;
        if p.driver_ids.get(..self.taxis.len()) != Some(&self.taxis[..]) {
            return Err(RemoteError::Mismatch {
                url: self.http.base.clone(),
                message: "its drivers are not this run's taxis in this run's order (was the service used by another client?)".into(),
            });
        }
        let f: api::ForecastLogBody =
            self.http
                .call::<(), _>("GET", "/v1/forecasts/log?from=0", None)?;
        let log = CalibrationLog {
            horizon: p.horizon,
            predictions: p
                .predictions
                .iter()
                .map(|r| LoggedPrediction {
                    at: r.at,
                    start: r.start,
                    taxi: r.driver,
                    predicted: r.predicted,
                    model: r.model,
                    optimised: r.optimised,
                })
                .collect(),
            forecasts: ForecastLog {
                ne: f.edges,
                bin: f.bin,
                bins: f.bins,
                servable: f.servable,
                forecasts: f
                    .forecasts
                    .into_iter()
                    .map(|b| ForecastBins {
                        t0: b.t0,
                        q: b.q,
                        d: b.d,
                        a: b.a,
                        tau: b.tau,
                    })
                    .collect(),
            },
        };
        let cost = StrategyCost {
            forecasts: p.cost.forecasts,
            forecast_seconds: p.cost.forecast_seconds,
            queries: p.cost.queries,
            query_seconds: p.cost.query_seconds,
        };
        Ok((log, cost))
    }

    /// Calls made, and the seconds they took from this side (round trips).
    pub fn calls(&self) -> (usize, f64) {
        (self.http.calls, self.http.seconds)
    }
}

fn offline(id: &str) -> api::DriverUpdate {
    api::DriverUpdate {
        id: id.to_string(),
        status: api::DriverStatus::Offline,
        position: None,
        dropoff: None,
        pickup: None,
        eta: None,
    }
}

/// As a [`Strategy`]: the controller hands it the market itself
/// ([`RemoteWgc::observe`]), since the service is told drivers, not a snapshot.
impl Strategy for RemoteWgc {
    fn kind(&self) -> StrategyKind {
        self.kind
    }

    fn wants_snapshot(&self, now: f64) -> bool {
        RemoteWgc::wants_snapshot(self, now)
    }

    fn observe(&mut self, _: &StrategyCtx, _: &Snapshot) -> Result<SnapshotUse, StrategyError> {
        Ok(SnapshotUse::KeptPrevious {
            why: "the service is told the market, not a snapshot".into(),
        })
    }

    fn replan(&mut self, _now: f64) -> Option<Replan> {
        self.replan.take()
    }

    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError> {
        self.recommend_at(ctx.net, asks, ctx.now)
            .map_err(|e| StrategyError::External {
                what: "the recommendation service".into(),
                source: Box::new(e),
            })
    }

    fn matched(&mut self, _taxi: TaxiIdx, _now: f64) {}
}
