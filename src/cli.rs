//! Arguments -> the library's requests -> output. Only parsing, calling and
//! printing live here; `anyhow` lives here and in `main`. Everything printed goes
//! through [`out`], so a closed stdout ends the program quietly (see `main`).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};

use wgc_core::demand::Demand;
use wgc_core::net::Network;
use wgc_core::path::Start;
use wgc_core::scenario::{Knowledge, Scenario, ScenarioChoice, Search, SumoSettings};
use wgc_core::strategy::StrategyKind;
use wgc_sumo::backend::{Backend, Isolation, SocketOptions};
use wgc_sumo::cosim::{self, RunRequest};
use wgc_sumo::offline::{self, Offline, SearchSpec};
use wgc_sumo::output::offline::{ForecastOutput, RecommendReport};
use wgc_sumo::sumocfg;
use wgc_sumo::sweep;

mod signals;
pub use signals::Interrupted;

#[derive(Parser, Debug)]
#[command(
    name = "wgc-sumo",
    version,
    about = "Wise Goose Chase cruising for idle ride-hailing taxis, co-simulated with Eclipse SUMO"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Co-simulate one strategy on a SUMO network: `wgc-sumo run nets/grid10.sumocfg`.
    Run(RunArgs),
    /// The best cruising path from a junction, by the WGC forecast (no SUMO).
    Recommend(RecommendArgs),
    /// Write the WGC forecast's trajectories (CSV) and two pictures (SVG).
    Forecast(ForecastArgs),
    /// Every strategy at one fleet size on the same demand per seed, with 95% CIs.
    Compare(CompareArgs),
    /// The paper's Table I protocol: strategies x fleet sizes x seeds, in parallel.
    Sweep(SweepArgs),
    /// Run one run spec (JSON, as a sweep writes them) and write its result.json.
    RunSpec(RunSpecArgs),
    /// WGC's predictions held against what SUMO did, in a finished run's directory.
    Calibrate(CalibrateArgs),
    /// WGC as an HTTP service for a fleet: drivers and requests in, cruising paths
    /// out (docs/service.md).
    Serve(ServeArgs),
}

#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// A run's output directory (with events.csv, summary.json, sumo-dispatch.sumocfg).
    pub run_dir: PathBuf,
    /// Where the report goes (default: RUN_DIR/calibrate; the run's own report,
    /// written when it ran, is in RUN_DIR/calibration).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The horizon H of the predictions when the run has no predictions.csv (the
    /// events' E[T_alloc] are then taken as predictions of E[min(T, H)]).
    #[arg(long, default_value_t = wgc_core::calibration::DEFAULT_HORIZON)]
    pub horizon: f64,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// For a run with a warm-up: the window [0, end - warmup] instead of the
    /// measured [warmup, end], as a run of that length without warm-up reports it.
    #[arg(long)]
    pub no_warmup: bool,
    /// Rerun WGC's online recalibration on the run's model values (paths do not
    /// depend on it, so this is what the run would have reported); with no other
    /// setting, the run's own, checked against what it logged. Default report
    /// directory: RUN_DIR/calibrate-replay.
    #[arg(long)]
    pub replay: bool,
    /// With --replay: the memory (s) over which outcomes fade.
    #[arg(long, requires = "replay")]
    pub memory: Option<f64>,
    /// With --replay: the width (s) of the bins of the model's predictions.
    #[arg(long, requires = "replay")]
    pub bin_width: Option<f64>,
    /// With --replay: the pieces (s) of time on which a bin's hazard is constant.
    #[arg(long, requires = "replay")]
    pub piece: Option<f64>,
    /// With --replay: pseudo-predictions per bin that behave as the model says.
    #[arg(long, requires = "replay")]
    pub prior: Option<f64>,
}

#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML). Default: the sumocfg's companion `<stem>.wgc.toml`, if
    /// any, else the built-in default.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// A built-in scenario instead of a file: `default` or `paper`.
    #[arg(long, conflicts_with = "scenario")]
    pub preset: Option<String>,
    /// Seed for every random draw (a whole number, 0 or more).
    #[arg(long, allow_negative_numbers = true, value_parser = seed)]
    pub seed: Option<u64>,
    /// What the strategies know of the arrival rates: oracle, learned or history
    /// (`[demand] knowledge`).
    #[arg(long)]
    pub knowledge: Option<Knowledge>,
    /// Background vehicles per hour added by the run (`[background]
    /// vehicles_per_hour`; 0 for none).
    #[arg(long)]
    pub background: Option<f64>,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The SUMO configuration naming the network.
    pub sumocfg: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Number of taxis (the scenario's `fleet.size` by default).
    #[arg(long, allow_negative_numbers = true, value_parser = taxis)]
    pub fleet: Option<usize>,
    #[arg(long, help = strategy_help())]
    pub strategy: Option<StrategyKind>,
    /// Simulated seconds (default: the scenario file's `[run] end` if it sets one,
    /// else the sumocfg's own `end`, else 600).
    #[arg(long, allow_negative_numbers = true)]
    pub end: Option<f64>,
    /// Seconds at the start excluded from every metric; the summary also reports
    /// the window [0, end - warmup] without it.
    #[arg(long)]
    pub warmup: Option<f64>,
    /// Output directory. Default: out/<stem>-<strategy>-n<fleet>-s<seed>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long, help = sumo_help("SUMO's dispatch algorithm", &SumoSettings::default().dispatch_algorithm))]
    pub sumo_dispatch: Option<String>,
    #[arg(long, allow_negative_numbers = true, help = sumo_help("seconds between SUMO's dispatches", &SumoSettings::default().dispatch_period.to_string()))]
    pub sumo_dispatch_period: Option<f64>,
    #[arg(long, help = sumo_help("SUMO's idle algorithm", &SumoSettings::default().idle_algorithm))]
    pub sumo_idle: Option<String>,
    #[arg(long, help = routing_help())]
    pub sumo_routing: Option<String>,
    /// With `--strategy sumo`: `--device.taxi.dispatch-algorithm.params`
    /// (`KEY:VALUE[,KEY:VALUE]`).
    #[arg(long)]
    pub sumo_dispatch_params: Option<String>,
    /// With `--strategy sumo`: SUMO's `--device.rerouting.threads` (default 0).
    #[arg(long, allow_negative_numbers = true, value_parser = whole)]
    pub sumo_threads: Option<usize>,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// Seconds SUMO may take to answer one step before it counts as hung (default
    /// 60, or 3600 with `--strategy sumo`: SUMO's own dispatcher can spend minutes
    /// in one dispatch step with thousands of taxis).
    #[arg(long, allow_negative_numbers = true)]
    pub timeout: Option<f64>,
    /// traci (SUMO as a child process), libsumo (in this process through Python;
    /// needs a build with `--features libsumo`) or libsumo-cpp (in this process
    /// through libsumo's C++ API; needs `--features libsumo-cpp`).
    #[arg(long, default_value_t = Backend::Traci)]
    pub backend: Backend,
    /// Run `wgc` or `wgc-paper` through the recommendation service: its URL (a
    /// `wgc-sumo serve --clock external` for this run alone; `--token-file` gives
    /// its token), or `spawn` to start one for the run on a free loopback port.
    #[arg(long, value_name = "URL|spawn")]
    pub service: Option<String>,
    /// The service's bearer token, the file's first line (with `--service URL`).
    #[arg(long, value_name = "FILE", requires = "service")]
    pub token_file: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write SUMO's FCD output (`fcd.xml`: every vehicle every step, with each
    /// taxi's state); large (about 16 MB for 80 taxis over 240 s).
    #[arg(long)]
    pub fcd: bool,
    /// Watch the run in sumo-gui, taxis coloured by state (`gui-settings.xml`); the
    /// same seed gives the same events as without it (needs a display).
    #[arg(long)]
    pub gui: bool,
    /// Where SUMO's TraCI port is open: `auto` (a network namespace of SUMO's own
    /// where the privileges allow, else the host's), `namespace` (or fail),
    /// `host`. See docs/security.md.
    #[arg(long, default_value_t = Isolation::Auto)]
    pub traci_isolation: Isolation,
    /// Testing: SUMO's TraCI port (with --traci-via).
    #[arg(long, hide = true, requires = "traci_via")]
    pub traci_port: Option<u16>,
    /// Testing: connect to this address (a proxy in front of --traci-port)
    /// instead of SUMO's port.
    #[arg(long, hide = true, requires = "traci_port")]
    pub traci_via: Option<std::net::SocketAddr>,
}

#[derive(Args, Debug, Clone)]
pub struct ForecastInputs {
    /// A SUMO network (.net.xml or .net.xml.gz) or a .sumocfg naming one.
    pub net: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Idle drivers at t = 0, spread over junctions by multinomial sampling.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = whole)]
    pub drivers: usize,
    /// Forecast horizon T, seconds.
    #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
    pub horizon: f64,
    /// Euler step dt, seconds (forward Euler needs dt (mu + 1) <= 1).
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true)]
    pub dt: f64,
}

#[derive(Args, Debug)]
pub struct RecommendArgs {
    #[command(flatten)]
    pub inputs: ForecastInputs,
    /// The junction the driver is at (SUMO junction id).
    #[arg(long)]
    pub from: String,
    /// Maximum path length L, edges.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true, value_parser = whole)]
    pub depth: usize,
    /// Beam search of width K (the default, K = 16).
    #[arg(long, conflicts_with = "exhaustive", allow_negative_numbers = true, value_parser = whole)]
    pub beam: Option<usize>,
    /// Exhaustive search over all simple paths of up to L edges.
    #[arg(long)]
    pub exhaustive: bool,
    /// Let every prefix compete, as the paper's Algorithm 1 (favours one-edge paths).
    #[arg(long)]
    pub all_prefixes: bool,
    /// Add the expected time after the path's end (the paper stops at the end).
    #[arg(long)]
    pub tail: bool,
    /// Print the answer as one JSON object instead of three lines (times in
    /// seconds and milliseconds to 0.001, the survival to 6 decimals).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct ForecastArgs {
    #[command(flatten)]
    pub inputs: ForecastInputs,
    /// The CSV of aggregate trajectories; per-edge ones go beside it (`-edges.csv`).
    #[arg(long, default_value = "forecast.csv")]
    pub out: PathBuf,
    /// Seconds between rows of the per-edge CSV.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub every: f64,
    /// Time of the map picture, seconds (default: half the horizon).
    #[arg(long, allow_negative_numbers = true)]
    pub map_time: Option<f64>,
}

/// `--strategy`'s help, from the one list of strategies.
fn strategy_help() -> String {
    format!(
        "One of {} (`sumo`: SUMO's own dispatch); default: the scenario's `strategy.name`",
        StrategyKind::names()
    )
}

/// `--strategies`' help, from the one list of strategies.
fn strategies_help() -> String {
    format!(
        "Strategies, comma-separated, in the order of the table's columns: any of {}",
        StrategyKind::names()
    )
}

/// The help of a `--sumo-...` flag, with the scenario's default.
fn sumo_help(what: &str, default: &str) -> String {
    format!("With `--strategy sumo`: {what} (default: the scenario's `[sumo]`, {default})")
}

/// `--sumo-routing`'s help, with SUMO's routers and the scenario's default.
fn routing_help() -> String {
    format!(
        "With `--strategy sumo`: SUMO's `--routing-algorithm`, one of {} (default: the \
scenario's `[sumo] routing_algorithm`, {}; SUMO's own default is dijkstra; \
docs/sumo-dispatch.md)",
        wgc_core::scenario::run::ROUTING_ALGORITHMS.join(", "),
        SumoSettings::default().routing_algorithm
    )
}

/// A whole number a flag counts with, 0 or more.
fn whole(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n < 0 => Err("must be a whole number, 0 or more".into()),
        Ok(n) => usize::try_from(n).map_err(|_| format!("must be at most {}", usize::MAX)),
        Err(_) => Err("not a whole number".into()),
    }
}

/// A number of taxis: 1 or more.
fn taxis(s: &str) -> Result<usize, String> {
    match whole(s) {
        Ok(0) => Err("a run needs at least one taxi".into()),
        Ok(n) => Ok(n),
        Err(_) => Err("a fleet is a whole number of taxis, 1 or more".into()),
    }
}

/// A number of seeds: 1 or more.
fn seeds_count(s: &str) -> Result<u64, String> {
    match whole(s) {
        Ok(n) => Ok(n as u64),
        Err(_) => Err("a number of seeds is a whole number, 1 or more".into()),
    }
}

/// A seed: a whole number from 0 to 2^64 - 1.
fn seed(s: &str) -> Result<u64, String> {
    s.trim()
        .parse::<u64>()
        .map_err(|_| format!("a seed is a whole number from 0 to {}", u64::MAX))
}

/// Writes a line to stderr; a closed stderr is ignored (the binary must not panic,
/// and there is nobody left to tell).
pub fn warn(text: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// Stdout was closed by its reader (`| head`): not a failure of the program.
#[derive(Debug, thiserror::Error)]
#[error("stdout closed")]
pub struct StdoutClosed;

/// Writes `text` to stdout. A closed pipe becomes [`StdoutClosed`], which `main`
/// turns into a quiet exit; any other error is reported.
fn out(text: &str) -> Result<()> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        r => Ok(r.context("cannot write to stdout")?),
    }
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Recommend(a) => recommend_cmd(a),
        Command::Forecast(a) => forecast_cmd(a),
        Command::Compare(a) => compare_cmd(a),
        Command::Sweep(a) => sweep_cmd(a),
        Command::RunSpec(a) => run_spec_cmd(a),
        Command::Calibrate(a) => calibrate_cmd(a),
        Command::Serve(a) => serve_cmd(a),
    }
}

impl ScenarioArgs {
    /// The scenario for `input` (a network or SUMO configuration), seed applied.
    fn load(&self, input: &Path) -> Result<Scenario> {
        let choice =
            ScenarioChoice::for_input(self.preset.as_deref(), self.scenario.as_deref(), input);
        let mut s = choice.load()?;
        if let Some(seed) = self.seed {
            s.run.seed = seed;
        }
        if let Some(k) = self.knowledge {
            s.demand.knowledge = k;
        }
        if let Some(b) = self.background {
            s.background.vehicles_per_hour = b;
        }
        s.validate()?;
        Ok(s)
    }
}

/// `--service URL|spawn` and `--token-file`.
fn service_target(
    service: Option<&str>,
    token_file: Option<&Path>,
) -> Result<Option<cosim::remote::ServiceTarget>> {
    use cosim::remote::ServiceTarget;
    Ok(match (service, token_file) {
        (None, _) => None,
        (Some("spawn"), None) => Some(ServiceTarget::Spawn),
        (Some("spawn"), Some(_)) => {
            anyhow::bail!(
                "--token-file goes with --service URL; a spawned service gets a fresh token"
            )
        }
        (Some(url), Some(f)) if url.starts_with("http://") => Some(ServiceTarget::Url {
            url: url.to_string(),
            token_file: f.to_path_buf(),
        }),
        (Some(url), None) if url.starts_with("http://") => {
            anyhow::bail!(
                "--service {url} needs --token-file, the file holding the service's token"
            )
        }
        (Some(other), _) => {
            anyhow::bail!("--service {other:?}: give the service's URL (http://HOST:PORT) or spawn")
        }
    })
}

fn run_cmd(a: RunArgs) -> Result<()> {
    // The configuration is read first, so that a wrong path is the error reported.
    sumocfg::SumoCfg::read(&a.sumocfg)?;
    let s = &a.scenario;
    let req = RunRequest {
        scenario: ScenarioChoice::for_input(s.preset.as_deref(), s.scenario.as_deref(), &a.sumocfg),
        seed: s.seed,
        knowledge: s.knowledge,
        background: s.background,
        fleet: a.fleet,
        end: a.end,
        warmup: a.warmup,
        strategy: a.strategy,
        sumo_dispatch: a.sumo_dispatch,
        sumo_dispatch_period: a.sumo_dispatch_period,
        sumo_idle: a.sumo_idle,
        sumo_routing: a.sumo_routing,
        sumo_dispatch_params: a.sumo_dispatch_params,
        sumo_threads: a.sumo_threads,
        out: a.out,
        sumo_bin: a.sumo_bin,
        timeout: a.timeout,
        backend: a.backend,
        progress: !a.quiet,
        fcd: a.fcd,
        gui: a.gui,
        socket: SocketOptions {
            isolation: a.traci_isolation,
            remote_port: a.traci_port,
            connect_via: a.traci_via,
        },
        service: service_target(a.service.as_deref(), a.token_file.as_deref())?,
        ..RunRequest::new(a.sumocfg.clone())
    };
    let mut cfg = req.resolve()?;
    cfg.stop = signals::install(signals::run_words())?;
    let began = std::time::SystemTime::now();
    let report = cosim::run(&cfg).map_err(|e| failed_run(e, &a.sumocfg, &cfg, began))?;
    if a.json {
        out(&report.summary.to_json())
    } else {
        out(&report.to_text())
    }
}

/// A flag that must be a finite number of seconds above zero.
fn positive_seconds(flag: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{flag} {v}: must be a finite number of seconds above zero");
    }
    Ok(())
}

/// A failed run's error; it points to the outputs when the run got far enough to
/// write its (aborted) summary, which it does once it has begun. A run a signal
/// stopped says what it kept ([`Interrupted`]).
fn failed_run(
    e: cosim::RunError,
    what: &Path,
    cfg: &cosim::RunConfig,
    began: std::time::SystemTime,
) -> anyhow::Error {
    let out_dir = &cfg.out_dir;
    let summary = out_dir.join(wgc_sumo::rundir::SUMMARY_FILE);
    let written = std::fs::metadata(&summary)
        .and_then(|m| m.modified())
        .is_ok_and(|t| t >= began);
    if let Some(i) = signals::interrupted_run(&e, cfg, what, written) {
        return i.into();
    }
    let e = anyhow::Error::new(e);
    if written {
        e.context(format!(
            "run of {} failed; what was measured so far is in {}",
            what.display(),
            out_dir.display()
        ))
    } else {
        e.context(format!("run of {} failed before it began", what.display()))
    }
}

fn offline_forecast(i: &ForecastInputs) -> Result<(Network, Scenario, Offline)> {
    // A forecast over no time ranks every path alike: an answer that means nothing.
    positive_seconds("--horizon", i.horizon)?;
    positive_seconds("--dt", i.dt)?;
    let net_file = sumocfg::network_file(&i.net)?;
    let net = Network::load_for_taxis(&net_file)?;
    let s = i.scenario.load(&i.net)?;
    let demand = Demand::resolve(&s, &net, &net_file.display().to_string())?;
    let off = Offline::run(&net, &s, &demand, i.drivers, i.horizon, i.dt)?;
    Ok((net, s, off))
}

fn recommend_cmd(a: RecommendArgs) -> Result<()> {
    if a.depth == 0 {
        bail!("--depth 0: a path needs at least one edge");
    }
    if a.beam == Some(0) {
        bail!("--beam 0: the beam needs width 1 or more");
    }
    let (net, s, off) = offline_forecast(&a.inputs)?;
    let from = net.node_by_id(&a.from).with_context(|| {
        format!(
            "--from {}: not a junction of {}",
            a.from,
            a.inputs.net.display()
        )
    })?;
    let w = &s.strategy.wgc;
    let (hazard, hazard_note) = offline::offline_hazard(w.hazard);
    let spec = SearchSpec {
        depth: a.depth,
        search: if a.exhaustive {
            Search::Exhaustive
        } else {
            Search::Beam(a.beam.unwrap_or(16))
        },
        epsilon: w.epsilon,
        tail: a.tail,
        all_prefixes: a.all_prefixes,
        hazard,
    };
    let (rec, secs) = offline::recommend(
        &net,
        off.forecast(),
        Start::Node(from),
        &spec,
        a.inputs.horizon,
    )?;
    let report = RecommendReport {
        net: &net,
        from: &a.from,
        rec: &rec,
        search: spec.search,
        depth: a.depth,
        query_seconds: secs,
        forecast_seconds: off.seconds,
        hazard,
        hazard_note,
    };
    if a.json {
        out(&report.to_json())
    } else {
        out(&report.to_text())
    }
}

fn forecast_cmd(a: ForecastArgs) -> Result<()> {
    positive_seconds("--every", a.every)?;
    if let Some(t) = a.map_time {
        if !(t.is_finite() && (0.0..=a.inputs.horizon).contains(&t)) {
            bail!(
                "--map-time {t}: must lie in [0, {}], the forecast's horizon",
                a.inputs.horizon
            );
        }
    }
    if a.out.is_dir() {
        bail!(
            "--out {} is a directory; name the CSV file to write (the other files go beside it)",
            a.out.display()
        );
    }
    let (net, _s, off) = offline_forecast(&a.inputs)?;
    let files = ForecastOutput {
        net: &net,
        forecast: off.forecast(),
        drivers: off.drivers,
        horizon: a.inputs.horizon,
        every: a.every,
        map_time: a.map_time.unwrap_or(a.inputs.horizon / 2.0),
    }
    .write(&a.out)?;
    let note = wgc_sumo::output::offline::cohort_note(off.forecast())
        .map_or(String::new(), |n| format!("note: {n}\n"));
    out(&format!(
        "forecast of {} drivers over {} s (dt {} s) in {}: {}, {}, {}, {}\n{note}",
        off.drivers,
        a.inputs.horizon,
        a.inputs.dt,
        wgc_sumo::text::duration(off.seconds),
        files.csv.display(),
        files.edges_csv.display(),
        files.chart.display(),
        files.map.display()
    ))
}

// ---- compare, sweep and run-spec -------------------------------------------------

#[derive(Args, Debug)]
pub struct SweepCommon {
    /// The SUMO configuration naming the network.
    #[arg(required_unless_present = "collect")]
    pub sumocfg: Option<PathBuf>,
    /// traci, libsumo or libsumo-cpp (one SUMO per run either way: each run is its
    /// own process).
    #[arg(long, default_value_t = Backend::Traci)]
    pub backend: Backend,
    /// `spawn`: every run of a WGC goes through a recommendation service it starts
    /// for itself (`wgc-sumo serve --clock external` on a free loopback port).
    #[arg(long, value_name = "spawn", value_parser = ["spawn"])]
    pub service: Option<String>,
    /// The scenario; `--seed` is the first seed (seeds are consecutive from it).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = StrategyKind::ALL,
        help = strategies_help()
    )]
    pub strategies: Vec<StrategyKind>,
    /// Runs at the same time (each one controller process and one SUMO).
    #[arg(short = 'j', long, default_value_t = 2, allow_negative_numbers = true, value_parser = whole)]
    pub jobs: usize,
    /// Skip runs whose result.json is complete (an interrupted sweep continues).
    #[arg(long)]
    pub resume: bool,
    /// With --resume: run again, replacing them, the finished runs whose settings
    /// differ from this sweep's (another --end, a changed scenario); without it
    /// such a resume stops before anything runs.
    #[arg(long, requires = "resume")]
    pub force: bool,
    /// Run nothing: tabulate the runs already finished (of a sweep still going, or
    /// cut short).
    #[arg(long)]
    pub table_only: bool,
    /// Simulated seconds per run (default: the scenario file's `[run] end` if it
    /// sets one, else the sumocfg's own `end`, else 600).
    #[arg(long, allow_negative_numbers = true)]
    pub end: Option<f64>,
    /// Seconds at the start of each run excluded from every metric (default: the
    /// scenario's, 0); the tables then also show the window [0, end - warmup].
    #[arg(long)]
    pub warmup: Option<f64>,
    /// The sweep's directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// SUMO's own dispatch is slow with many taxis: at fleets of at least this size,
    /// the `sumo` strategy runs only `--sumo-large-seeds` seeds (said in the table).
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true, value_parser = whole)]
    pub sumo_large_fleet: usize,
    /// Seeds of `sumo` at those fleets (docs/BENCHMARKS.md has the costs).
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = seeds_count)]
    pub sumo_large_seeds: u64,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// Seconds SUMO may take to answer one step before it counts as hung.
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub timeout: f64,
    /// The same for the `sumo` strategy: one step of SUMO's greedy dispatch takes
    /// minutes with thousands of taxis.
    #[arg(long, default_value_t = 3600.0, allow_negative_numbers = true)]
    pub sumo_timeout: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// SUMO's `--routing-algorithm` for the `sumo` strategy's runs (the scenario's
    /// `[sumo] routing_algorithm` otherwise; `CCH` is several times faster at large
    /// fleets, docs/sumo-dispatch.md).
    #[arg(long)]
    pub sumo_routing: Option<String>,
    #[command(flatten)]
    pub slurm: SlurmArgs,
    /// Run nothing: rebuild the tables and plots of the sweep in DIR from its files
    /// (sweep.json, specs, each run's result.json), e.g. after its Slurm jobs ran,
    /// and say plainly which runs are missing and why.
    #[arg(long, value_name = "DIR", conflicts_with_all = [
        "sumocfg", "slurm", "resume", "table_only", "out", "end", "strategies"
    ])]
    pub collect: Option<PathBuf>,
    /// With --collect: first give the finished runs whose records predate a figure
    /// of the summary (idle time per match) that figure, computed from each run's
    /// events.csv as the run would have, and write it into their result.json.
    #[arg(long, requires = "collect")]
    pub rescan: bool,
}

/// The sweep as Slurm job arrays (docs/cluster.md).
#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Do not run: write the specs and a Slurm job array script
    /// (`<out>/slurm/NNN/job.sbatch`, one array task per run not yet finished nor
    /// queued); `--submit` submits it. Collect with `sweep --collect <out>`.
    #[arg(long, conflicts_with_all = ["resume", "table_only"])]
    pub slurm: bool,
    /// Submit the job array with sbatch (and say its job id).
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// The Slurm partition to run in.
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// Time limit per run (Slurm's format: minutes, HH:MM:SS, D-HH:MM, ...).
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
    /// At most this many runs at once (the array's `%K`; `-j` is for local sweeps).
    #[arg(long, requires = "slurm", allow_negative_numbers = true, value_parser = whole)]
    pub max_parallel: Option<usize>,
    /// A further sbatch option for the script, one token, repeatable
    /// (`--sbatch-arg=--account=abc --sbatch-arg=--mem=2G`).
    #[arg(
        long = "sbatch-arg",
        value_name = "OPTION",
        requires = "slurm",
        allow_hyphen_values = true
    )]
    pub sbatch_args: Vec<String>,
}

#[derive(Args, Debug)]
pub struct CompareArgs {
    #[command(flatten)]
    pub common: SweepCommon,
    /// Number of taxis.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = taxis)]
    pub fleet: usize,
    /// Seeds per strategy.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = seeds_count)]
    pub seeds: u64,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub common: SweepCommon,
    /// Fleet sizes, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "100,500,1000,2000,4000,5000",
        allow_negative_numbers = true,
        value_parser = taxis
    )]
    pub fleet: Vec<usize>,
    /// Seeds per strategy and fleet.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = seeds_count)]
    pub seeds: u64,
}

#[derive(Args, Debug)]
pub struct RunSpecArgs {
    /// A run spec (JSON), e.g. `<sweep>/specs/wgc-n1000-s1.json`.
    pub file: PathBuf,
    /// The sumo binary (else WGC_SUMO_BIN, SUMO_HOME, the project's .venv, PATH).
    #[arg(long)]
    pub sumo_bin: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Stop when stdin closes (the sweep holds it open; its death ends the run).
    #[arg(long, hide = true)]
    pub exit_with_parent: bool,
}

fn run_spec_cmd(a: RunSpecArgs) -> Result<()> {
    let stop = signals::install(signals::run_words())?;
    if a.exit_with_parent {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let _ = std::io::copy(&mut std::io::stdin(), &mut std::io::sink());
            warn(format_args!(
                "wgc-sumo run-spec: the sweep is gone; stopping this run"
            ));
            let _whole = stop.hold_writes();
            std::process::exit(3);
        });
    }
    let spec = sweep::RunSpec::load(&a.file)?;
    let began = std::time::SystemTime::now();
    let mut cfg = spec.run_config(a.sumo_bin, !a.quiet);
    cfg.stop = stop;
    let report = cosim::run(&cfg).map_err(|e| failed_run(e, Path::new(&spec.id()), &cfg, began))?;
    let path = sweep::RunRecord::new(&spec, &report).save()?;
    out(&format!("{}    {}\n", report.to_text(), path.display()))
}

impl SweepCommon {
    fn request(
        &self,
        fleets: Vec<usize>,
        seeds: u64,
        default_dir: String,
    ) -> Result<sweep::SweepRequest> {
        let sumocfg = self.sumocfg()?;
        let cfg = sumocfg::SumoCfg::read(sumocfg)?;
        let dir = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(default_dir));
        let dir =
            std::path::absolute(&dir).with_context(|| format!("bad --out {}", dir.display()))?;
        let mut scenario = self.scenario.load(sumocfg)?;
        if let Some(w) = self.warmup {
            scenario.run.warmup = w;
        }
        if let Some(r) = &self.sumo_routing {
            scenario.sumo.routing_algorithm = r.clone();
            scenario.validate()?;
        }
        // Each run's end as `run` would take it: --end, else the scenario file's
        // own, else the sumocfg's.
        let s = &self.scenario;
        let choice = ScenarioChoice::for_input(s.preset.as_deref(), s.scenario.as_deref(), sumocfg);
        let (end, _) = cosim::choose_end(self.end, &choice, scenario.run.end, cfg.end);
        Ok(sweep::SweepRequest {
            sumocfg: sumocfg.to_path_buf(),
            backend: self.backend,
            scenario,
            strategies: self.strategies.clone(),
            fleets,
            seeds,
            jobs: self.jobs,
            resume: self.resume,
            table_only: self.table_only,
            end: Some(end),
            dir,
            sumo_large_fleet: self.sumo_large_fleet,
            sumo_large_seeds: self.sumo_large_seeds,
            sumo_bin: self.sumo_bin.clone(),
            timeout: self.timeout,
            sumo_timeout: self.sumo_timeout,
            progress: !self.quiet,
            service: self.service.is_some(),
        })
    }

    fn sumocfg(&self) -> Result<&Path> {
        self.sumocfg
            .as_deref()
            .context("a sweep needs the SUMO configuration (or --collect DIR)")
    }

    fn stem(&self) -> String {
        self.sumocfg
            .as_deref()
            .and_then(Path::file_stem)
            .and_then(|x| x.to_str())
            .unwrap_or("run")
            .to_string()
    }
}

/// Plans a sweep or comparison and writes its `sweep.json`; then runs it here, or
/// writes (and submits) it as Slurm job arrays with `--slurm`.
fn plan_and_start(c: &SweepCommon, req: &sweep::SweepRequest, tables: sweep::Tables) -> Result<()> {
    let plan = req.plan()?;
    sweep::Manifest::new(req, &plan, tables, std::env::args().collect()).save(&req.dir)?;
    if c.slurm.slurm {
        return slurm_cmd(c, req, &plan);
    }
    sweep_and_tabulate(req, &plan, tables, c.force)
}

/// Runs a planned sweep or comparison, writes its tables with `tables`, prints
/// them and what ran; fails when a run failed.
fn sweep_and_tabulate(
    req: &sweep::SweepRequest,
    plan: &sweep::SweepPlan,
    tables: sweep::Tables,
    force: bool,
) -> Result<()> {
    warn(format_args!(
        "wgc-sumo: {} runs, {} at a time, in {}",
        plan.specs.len(),
        req.jobs,
        req.dir.display()
    ));
    if req.resume && !req.table_only {
        // Before anything runs: finished runs of other settings are replaced only
        // when asked (--force), so that a resume with the wrong settings loses
        // nothing; a torn result holds no finished run and is simply run again.
        let replaced = sweep::replaced_runs(&plan.specs)?;
        let finished: Vec<sweep::Replaced> = replaced.iter().filter(|r| !r.torn).cloned().collect();
        if !finished.is_empty() && !force {
            bail!(
                "{}\nnothing was run: to replace them, resume with --force; to keep them, give another --out",
                sweep::replaced_note(&finished).replacen(
                    "are run again, replacing what their directories hold",
                    "hold finished runs of other settings than this sweep's",
                    1
                )
            );
        }
        if !replaced.is_empty() {
            warn(format_args!(
                "wgc-sumo: {}",
                sweep::replaced_note(&replaced)
            ));
        }
    }
    let exe = std::env::current_exe().context("cannot find this program to run each spec")?;
    let resume = signals::resume_command();
    let stop = if req.table_only {
        cosim::StopRequest::default()
    } else {
        signals::install(signals::sweep_words(&resume))?
    };
    let (rows, outcome) = req.execute_until(plan, exe, &stop)?;
    let (mut files, shown) = req.write_tables(tables, plan, &rows, &outcome)?;
    files.insert(0, req.write_report(tables, plan, &rows, &outcome)?);
    out(&format!("{shown}\n"))?;
    out(&outcome.report(&req.dir, &files))?;
    if let Some(signal) = outcome.interrupted {
        let total = plan.specs.len();
        return Err(signals::interrupted_sweep(signal, &req.dir, &outcome, total, &resume).into());
    }
    if !outcome.failed.is_empty() {
        warn(format_args!("{}", outcome.failures().trim_end()));
        bail!(
            "{} of the runs failed; the table has the others; rerun with --resume to retry them",
            outcome.failed.len()
        );
    }
    Ok(())
}

fn sweep_cmd(a: SweepArgs) -> Result<()> {
    let c = &a.common;
    if let Some(dir) = &c.collect {
        return collect_cmd(dir, c.rescan);
    }
    let req = c.request(a.fleet.clone(), a.seeds, format!("sweep-{}", c.stem()))?;
    plan_and_start(c, &req, sweep::Tables::TableI)
}

fn compare_cmd(a: CompareArgs) -> Result<()> {
    let c = &a.common;
    if let Some(dir) = &c.collect {
        return collect_cmd(dir, c.rescan);
    }
    let req = c.request(
        vec![a.fleet],
        a.seeds,
        format!("compare-{}-n{}", c.stem(), a.fleet),
    )?;
    plan_and_start(c, &req, sweep::Tables::Compare)
}

/// `--slurm`: the specs and a job array for what is left to run; `--submit`
/// submits it.
fn slurm_cmd(c: &SweepCommon, req: &sweep::SweepRequest, plan: &sweep::SweepPlan) -> Result<()> {
    use sweep::slurm;
    let s = &c.slurm;
    let mut child_args = Vec::new();
    if let Some(b) = &c.sumo_bin {
        let b = std::path::absolute(b)
            .with_context(|| format!("cannot resolve --sumo-bin {}", b.display()))?;
        child_args.push("--sumo-bin".into());
        child_args.push(b.into_os_string());
    }
    let opts = slurm::SlurmOptions {
        partition: s.partition.clone(),
        time: s.time.clone(),
        max_parallel: s.max_parallel,
        extra: s.sbatch_args.clone(),
        job_name: format!("wgc-sumo-{}", c.stem()),
        exe: std::env::current_exe().context("cannot find this program for the job script")?,
        child_args,
        workdir: std::env::current_dir().context("cannot read the working directory")?,
    };
    let mut prep = slurm::prepare(&req.dir, &plan.specs, &opts, &slurm::Squeue)?;
    if s.submit {
        slurm::submit(&mut prep.batches)?;
    }
    out(&prep.report(&req.dir, plan.specs.len(), s.max_parallel))
}

/// `--collect DIR`: the tables from the runs that finished, made as a local
/// sweep's `--table-only` makes them, and a plain account of the ones missing.
fn collect_cmd(dir: &Path, rescan: bool) -> Result<()> {
    let dir =
        std::path::absolute(dir).with_context(|| format!("bad --collect {}", dir.display()))?;
    let mut got = sweep::collect(&dir, &sweep::slurm::Squeue)?;
    if rescan {
        let done = sweep::rescan::rescan(&mut got)?;
        out(&format!("{}\n", done.report()))?;
    }
    let (req, plan) = got.manifest.tabulation(&dir, &got.specs);
    let exe = std::env::current_exe().context("cannot find this program")?;
    // Table-only: runs nothing, reads back the finished runs.
    let (rows, outcome) = req.execute(&plan, exe)?;
    sweep::collect::write_index(&dir, &got.specs, &got.records)?;
    let kind = got.manifest.kind.into();
    let (mut files, shown) = req.write_tables(kind, &plan, &rows, &outcome)?;
    // The same page as a local sweep's: made from the same result files.
    files.insert(0, req.write_report(kind, &plan, &rows, &outcome)?);
    out(&format!("{shown}\n{}", got.report(&dir, &files)))?;
    if got.missing.is_empty() {
        return Ok(());
    }
    warn(format_args!("{}", got.missing_report().trim_end()));
    bail!("{}", got.retry_hint())
}

fn calibrate_cmd(a: CalibrateArgs) -> Result<()> {
    let replay = a.replay.then_some(wgc_sumo::calibration::ReplayAsk {
        memory: a.memory,
        bin_width: a.bin_width,
        piece: a.piece,
        prior: a.prior,
    });
    let default_out = if a.replay {
        "calibrate-replay"
    } else {
        "calibrate"
    };
    let out_dir = a.out.clone().unwrap_or_else(|| a.run_dir.join(default_out));
    let report =
        wgc_sumo::calibration::calibrate_dir(&a.run_dir, a.horizon, &out_dir, replay, a.no_warmup)?;
    if a.json {
        out(&format!(
            "{}\n",
            serde_json::to_string_pretty(&report.calibration)?
        ))
    } else {
        out(&report.to_text())
    }
}

#[derive(Args, Debug)]
pub struct ServeArgs {
    /// A SUMO network (.net.xml or .net.xml.gz) or a .sumocfg naming one.
    pub net: PathBuf,
    /// Scenario file (TOML). Default: the companion `<stem>.wgc.toml` beside NET,
    /// if any, else the built-in default.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// The address to listen on (a non-loopback one is warned about).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub listen: std::net::SocketAddr,
    /// The bearer tokens accepted, one a line (blank lines and # comments
    /// ignored; read again on SIGHUP).
    #[arg(long)]
    pub token_file: Option<PathBuf>,
    /// Accept every call without a token (only for a trusted loopback setup).
    #[arg(long, conflicts_with = "token_file")]
    pub insecure_no_token: bool,
    /// Directory of the state that survives a restart: the learned demand, the
    /// open requests, the recalibration.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// wall (seconds since the state's epoch; background forecasts) or external
    /// (every call carries its time; POST /v1/forecast makes forecasts).
    #[arg(long, default_value = "wall")]
    pub clock: wgc_service::ClockKind,
    /// What the model knows of the demand: learned (online), history (the
    /// scenario's) or oracle (the scenario's rates; for simulations).
    #[arg(long, default_value = "learned")]
    pub knowledge: Knowledge,
    /// wgc or wgc-paper.
    #[arg(long, default_value = "wgc")]
    pub strategy: StrategyKind,
    /// Calls handled at once.
    #[arg(long, default_value_t = wgc_service::Limits::default().max_in_flight)]
    pub max_in_flight: usize,
    /// Calls waiting beyond those; more are answered 503 with Retry-After.
    #[arg(long, default_value_t = wgc_service::Limits::default().max_queue)]
    pub max_queue: usize,
    /// The largest request body, bytes (413 beyond).
    #[arg(long, default_value_t = wgc_service::Limits::default().body_bytes)]
    pub max_body: usize,
    /// Seconds between snapshots of the state (with --state).
    #[arg(long, default_value_t = 5.0)]
    pub save_every: f64,
    /// Predictions kept for GET /v1/predictions.
    #[arg(long, default_value_t = 100_000)]
    pub keep_predictions: usize,
    /// Forecasts whose per-edge bins `GET /v1/forecasts/log` keeps (1: the
    /// latest; a co-simulation through the service keeps them all).
    #[arg(long, default_value_t = 1)]
    pub keep_forecasts: usize,
    /// Who keeps one standing driver per edge: service (a driver is told to
    /// stand only where no other driver told so is still standing) or client
    /// (every stand the strategy chose is passed on, for a client that keeps
    /// the rule itself, as a co-simulation does with what SUMO accepted).
    #[arg(long, default_value = "service")]
    pub stands: wgc_service::StandsKept,
}

fn serve_cmd(a: ServeArgs) -> Result<()> {
    positive_seconds("--save-every", a.save_every)?;
    let net = sumocfg::network_file(&a.net)?;
    let scenario = ScenarioChoice::for_input(None, a.scenario.as_deref(), &a.net).load()?;
    let mut cfg = wgc_service::ServeConfig::new(net, scenario);
    cfg.listen = a.listen;
    cfg.token_file = a.token_file;
    cfg.insecure_no_token = a.insecure_no_token;
    cfg.state = a.state;
    cfg.clock = a.clock;
    cfg.knowledge = a.knowledge;
    cfg.strategy = a.strategy;
    cfg.limits.max_in_flight = a.max_in_flight;
    cfg.limits.max_queue = a.max_queue;
    cfg.limits.body_bytes = a.max_body;
    cfg.save_every = std::time::Duration::from_secs_f64(a.save_every);
    cfg.keep_predictions = a.keep_predictions;
    cfg.keep_forecasts = a.keep_forecasts;
    cfg.stands = a.stands;
    wgc_service::serve(cfg)?;
    Ok(())
}
