//! A whole run: scenario and network in, SUMO started, the controller stepped to the
//! end, outputs written. What was measured is written even when the run fails.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::book::{Book, TaxiIdx};
use super::controller::{Controller, Cruiser, Mode};
use super::idle::IdleSampler;
use super::remote::{RemoteWgc, ServiceTarget, SpawnSpec};
use super::stop::{StopRequest, StopSignal};
use super::RunError;
use crate::backend::cpp::CppSimulation;
use crate::backend::libsumo::LibsumoSimulation;
use crate::backend::traci::TraciSimulation;
use crate::backend::{Backend, SimError, Simulation};
use crate::backend::{Detail, ObserveOptions, ReservationFilter, SocketOptions, SumoConfig};
use crate::background;
use crate::calibration;
use crate::events::{Event, EventKind, EventLog};
use crate::metrics::{
    self, crosscheck, driver_rows, drivers_csv, request_fates, CrossCheck, Planned, Timeline,
};
use crate::output::{self, write_summary_json};
use crate::population::{write_demand_files, RouteFiles};
use crate::report::{run_report, RunInputs};
use crate::rundir::{
    self, EVENTS_FILE, PERSONS_FILE, REJECTED_FILE, RUN_CFG_FILE, SUMMARY_FILE, TAXIS_FILE,
    TRIPINFO_FILE,
};
use crate::summary::{Extras, Settings, Summary};
use crate::sumocfg::{Merged, RunSettings, SumoCfg};
use crate::tripinfo::TripInfos;
use wgc_core::demand::{self, place_fleet, Demand, Population, Request};
use wgc_core::net::{Network, TaxiWorld};
use wgc_core::scenario::Scenario;
use wgc_core::strategy::{StrategyCost, StrategyKind};

/// Everything one run needs; flags have already been applied to `scenario`.
#[derive(Debug, Clone)]
pub struct RunConfig {
    pub sumocfg: PathBuf,
    pub scenario: Scenario,
    pub strategy: StrategyKind,
    pub out_dir: PathBuf,
    pub sumo_bin: Option<PathBuf>,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// How long SUMO may take to answer one step before it counts as hung (TraCI).
    pub read_timeout: Duration,
    /// TraCI (SUMO as a child process) or libsumo (in this process).
    pub backend: Backend,
    /// Have SUMO write its FCD output (`fcd.xml`, every step, with each taxi's
    /// state): large, so off unless asked for.
    pub fcd: bool,
    /// Drive `sumo-gui` (with `gui-settings.xml`) instead of `sumo`, to watch the
    /// run; the results are the same (TraCI only).
    pub gui: bool,
    /// How the TraCI client reaches SUMO's port.
    pub socket: SocketOptions,
    /// WGC through the recommendation service instead of in process.
    pub service: Option<ServiceTarget>,
    /// Asks the run to stop at the end of its step (the binary sets it on SIGINT,
    /// SIGTERM and SIGHUP); the default is a request never made.
    pub stop: StopRequest,
    /// What set the scenario's end (`from --end`), for the list of the sumocfg's
    /// options the run overrides.
    pub end_from: String,
}

/// The files a run writes.
#[derive(Debug, Clone)]
pub struct OutputFiles {
    pub dir: PathBuf,
    pub routes: RouteFiles,
    pub events: PathBuf,
    pub summary: PathBuf,
    pub tripinfo: PathBuf,
    /// Taxis by state and passengers by fate at every step (CSV and SVG).
    pub timeline: PathBuf,
    pub timeline_svg: PathBuf,
    /// One row per taxi.
    pub drivers: PathBuf,
    /// The page with everything above (`report.html`).
    pub report: PathBuf,
    /// sumo-gui's view settings: taxis coloured by state.
    pub gui_settings: PathBuf,
    /// SUMO's FCD output, with `--fcd`.
    pub fcd: Option<PathBuf>,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub summary: Summary,
    pub crosscheck: Option<CrossCheck>,
    pub files: OutputFiles,
    pub wall_seconds: f64,
    /// WGC's own cost: forecasts and path queries, with their wall time.
    pub strategy_cost: Option<StrategyCost>,
    /// How the TraCI client reached SUMO's port (docs/security.md); `None` for
    /// libsumo, which has no socket.
    pub sumo_socket: Option<sumo_traci::Reach>,
    /// CPU seconds of this process and of its finished children (over TraCI, the
    /// SUMO it ran), where the system tells (Linux).
    pub cpu: Option<CpuUse>,
    /// The backend the run used: under libsumo SUMO's CPU is this process's.
    pub backend: Backend,
    /// Through the recommendation service: its calls and the seconds they took,
    /// seen from here.
    pub service_calls: Option<(usize, f64)>,
    /// Planned requests whose passenger never appeared in SUMO before the end
    /// (id, planned time), in plan order.
    pub never_requested: Vec<(String, f64)>,
}

/// CPU seconds, user and system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpuUse {
    /// This process.
    pub own: f64,
    /// Its children that have ended (SUMO, under TraCI).
    pub children: f64,
}

impl CpuUse {
    /// This process's CPU use so far, from `/proc/self/stat` (Linux; `None`
    /// elsewhere).
    pub fn now() -> Option<CpuUse> {
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        // After the parenthesised name: utime, stime, cutime, cstime are fields
        // 14 to 17, in clock ticks of 1/100 s (USER_HZ).
        let rest = stat.get(stat.rfind(')')? + 2..)?;
        let f: Vec<f64> = rest
            .split(' ')
            .skip(11)
            .take(4)
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (f.len() == 4).then(|| CpuUse {
            own: (f[0] + f[1]) / 100.0,
            children: (f[2] + f[3]) / 100.0,
        })
    }

    /// With SUMO in this process, its CPU seconds (`sumo`) moved out of `own`
    /// into `children`, so both read as for a SUMO child process.
    pub fn in_process(self, sumo: Option<f64>) -> CpuUse {
        match sumo {
            Some(s) => CpuUse {
                own: (self.own - s).max(0.0),
                children: self.children + s,
            },
            None => self,
        }
    }

    /// The use since `start`: what the run itself cost, not what the process (or a
    /// wrapper script that `exec`s it, whose `cargo build` counts as a child) did
    /// before.
    pub fn since(self, start: Option<CpuUse>) -> CpuUse {
        let s = start.unwrap_or(CpuUse {
            own: 0.0,
            children: 0.0,
        });
        CpuUse {
            own: (self.own - s.own).max(0.0),
            children: (self.children - s.children).max(0.0),
        }
    }
}

/// What the summary says about the sumocfg: the route and additional files it
/// brought, the options the run overrode, and the outputs it redirected.
fn sumocfg_settings(settings: &mut Settings, cfg: &SumoCfg, merged: &Merged) {
    let names = |files: &[PathBuf]| {
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let some = |s: String| (!s.is_empty()).then_some(s);
    let extra = &mut settings.extra;
    extra.sumocfg = Some(cfg.path.display().to_string());
    extra.sumocfg_route_files = some(names(&cfg.route_files));
    extra.sumocfg_additional_files = some(names(&cfg.additional_files));
    extra.sumocfg_overridden = some(merged.overridden.join("; "));
    extra.sumocfg_outputs = some(merged.outputs.join("; "));
}

fn settings(cfg: &RunConfig, net_file: &Path, net: &Network, demand: &Demand) -> Settings {
    let sumo_mode = cfg.strategy.is_sumo_dispatch();
    let s = &cfg.scenario;
    let mut extra = Extras {
        strategy: s.strategy.settings(cfg.strategy).into_iter().collect(),
        patience_mean: Some(s.patience.mean.to_string()),
        ..Extras::default()
    };
    // `auto` names the step it chose on this network too.
    if let Some(dt) = extra.strategy.get_mut("wgc.dt") {
        let step = s.strategy.wgc.dt;
        if step.seconds().is_none() {
            *dt = format!("{step} ({} s)", step.resolve(net));
        }
    }
    if sumo_mode {
        let d = &s.sumo;
        extra.sumo_routing_algorithm = Some(d.routing_algorithm.clone());
        extra.sumo_dispatch_params = Some(d.dispatch_params.clone());
        extra.sumo_routing_threads = Some(d.routing_threads.to_string());
    }
    Settings {
        strategy: cfg.strategy,
        fleet: s.fleet.size,
        seed: s.run.seed,
        end: s.run.end,
        warmup: s.run.warmup,
        network: net_file.display().to_string(),
        sumo_dispatch: if sumo_mode {
            s.sumo.dispatch_algorithm.clone()
        } else {
            "traci".into()
        },
        sumo_dispatch_period: s.sumo.dispatch_period,
        sumo_idle: if sumo_mode {
            s.sumo.idle_algorithm.clone()
        } else {
            "randomCircling".into()
        },
        hotspots: {
            let mut h: Vec<String> = demand
                .hotspots()
                .iter()
                .map(|&e| net.edge(e).id.clone())
                .collect();
            h.sort();
            h
        },
        extra,
    }
}

/// The service WGC runs behind (`--service`): reached at its URL, or started
/// for this run on the run's scenario.
fn connect_service(
    cfg: &RunConfig,
    target: &ServiceTarget,
    net_file: &Path,
    net: &Network,
    fleet: &[&str],
) -> Result<RemoteWgc, RunError> {
    if !cfg.strategy.is_wgc() {
        return Err(RunError::Flag {
            flag: "--service",
            message: format!(
                "runs wgc or wgc-paper through the service, not {}",
                cfg.strategy
            ),
        });
    }
    let scenario_file = cfg.out_dir.join(crate::rundir::SERVICE_SCENARIO_FILE);
    let mut s = cfg.scenario.clone();
    // The service reads the file from the run's folder: its own paths absolute.
    if let Some(h) = &s.demand.history {
        s.demand.history = Some(std::path::absolute(h).unwrap_or_else(|_| h.clone()));
    }
    let text = toml::to_string(&s).map_err(|e| RunError::Flag {
        flag: "--service",
        message: format!("cannot write the run's scenario for the service: {e}"),
    })?;
    crate::rundir::write_atomic(&scenario_file, &text).map_err(|source| RunError::Write {
        path: scenario_file.clone(),
        source,
    })?;
    let program = std::env::current_exe().map_err(|source| RunError::Io {
        what: "this program's own path",
        path: PathBuf::from("/proc/self/exe"),
        source,
    })?;
    let spec = SpawnSpec {
        program: &program,
        network: net_file,
        scenario: &scenario_file,
        knowledge: s.demand.knowledge.name(),
        strategy: cfg.strategy,
        dir: &cfg.out_dir,
    };
    let taxis = fleet.iter().map(|t| t.to_string()).collect();
    RemoteWgc::connect(
        target,
        Some(spec),
        cfg.strategy,
        net,
        taxis,
        cfg.read_timeout,
    )
    .map_err(|e| RunError::Service(Box::new(e)))
}

fn mode_for(cfg: &RunConfig, net: &Network, demand: &Demand) -> Result<Mode, RunError> {
    Ok(
        match wgc_core::strategy::build(cfg.strategy, &cfg.scenario, net, demand)? {
            Some(strategy) => Mode::Cruise(Cruiser::Local(Box::new(strategy))),
            None => Mode::SumoDispatch,
        },
    )
}

/// Runs one co-simulation to the scenario's end time, on the backend `cfg` names.
pub fn run(cfg: &RunConfig) -> Result<RunReport, RunError> {
    crate::use_checkout_venv();
    match cfg.backend {
        Backend::Traci => {
            let mut reach = None;
            let report = run_on(cfg, |c, o| {
                let mut sim = TraciSimulation::launch(c, o)?;
                reach = Some(sim.client().reach());
                Ok(sim)
            })?;
            Ok(RunReport {
                sumo_socket: reach,
                ..report
            })
        }
        Backend::Libsumo => run_on(cfg, LibsumoSimulation::launch),
        Backend::LibsumoCpp => run_on(cfg, CppSimulation::launch),
    }
}

/// The run's requests and taxis, drawn as a run draws them (seeded: the same
/// scenario draws the same ones): requests from the scenario's rates or its trip
/// file plus the route files' taxi customers (`truth` is what the oracle knows),
/// and the fleet placed on the network.
fn draw(
    s: &Scenario,
    net: &Network,
    sumocfg: &SumoCfg,
) -> Result<(demand::sources::RunDemand, Vec<demand::TaxiStart>), RunError> {
    let net_name = sumocfg.net_file.display().to_string();
    let layout = Demand::resolve(s, net, &net_name)?;
    // A demand too large to generate is refused before anything is drawn.
    check_volume(s, &layout)?;
    let sources = demand::sources::build(s, &layout, net, &sumocfg.net_file, &sumocfg.route_files)?;
    let fleet = place_fleet(
        &sources.truth,
        net,
        s.run.seed,
        s.fleet.size,
        s.fleet.depart_spread,
    );
    Ok((sources, fleet))
}

/// The network, requests and fleet of the run `cfg` describes, without running
/// it: what a finished run's figures are recomputed from (`sweep --rescan`).
pub fn population_of(cfg: &RunConfig) -> Result<(Network, Population), RunError> {
    let sumocfg = SumoCfg::read(&cfg.sumocfg)?;
    let net = Network::load_for_taxis(&sumocfg.net_file)?;
    let (sources, fleet) = draw(&cfg.scenario, &net, &sumocfg)?;
    Ok((
        net,
        Population {
            fleet,
            requests: sources.requests,
        },
    ))
}

/// [`run`] on the simulation `launch` starts from SUMO's command line and the
/// observation options (a backend's `launch`, or a scripted simulation in tests).
pub fn run_on<S: Simulation>(
    cfg: &RunConfig,
    launch: impl FnOnce(&SumoConfig, ObserveOptions) -> Result<S, SimError>,
) -> Result<RunReport, RunError> {
    let started = Instant::now();
    let cpu_start = CpuUse::now();
    check_request(cfg)?;
    let sumocfg = SumoCfg::read(&cfg.sumocfg)?;
    super::inputs::check_route_files(&sumocfg)?;
    // The sumocfg's step length unless the scenario sets one.
    let mut scenario = cfg.scenario.clone();
    if scenario.run.step_length.is_none() {
        scenario.run.step_length = sumocfg.step_length;
    }
    let cfg = &RunConfig {
        scenario,
        ..cfg.clone()
    };
    // The model's network is the taxis' world; SUMO is told to keep taxis off
    // every way out of it (a rerouter file, below).
    let mut world = TaxiWorld::load(&sumocfg.net_file)?;
    let s = &cfg.scenario;
    let (sources, fleet) = draw(s, &world.net, &sumocfg)?;
    world.keep_open(
        sources
            .route_files
            .customers
            .iter()
            .flat_map(|c| [c.from.as_str(), c.to.as_str()]),
    );
    let net = &world.net;
    let demand = sources.truth.clone();
    demand::sources::check_fleet_ids(&fleet, &sources.route_files)?;
    if cfg.strategy.is_sumo_dispatch() {
        demand::sources::check_sumo_dispatch(&sources.route_files)?;
    }
    let plan = Population {
        fleet,
        requests: sources.requests.clone(),
    };
    let routes = write_demand_files(&cfg.out_dir, net, s, &plan.fleet, &plan.requests)?;
    if let Some(t) = &sources.trips {
        let path = cfg.out_dir.join(REJECTED_FILE);
        std::fs::write(&path, t.rejected_csv())
            .map_err(|source| RunError::Write { path, source })?;
    }
    let (background, ours, additional) = write_extra_inputs(cfg, &sumocfg, &world)?;
    let belief = demand::sources::belief(s, &demand, net, &sumocfg.net_file)?;
    let sumo_mode = cfg.strategy.is_sumo_dispatch();
    let (merged, run_cfg_path) = write_sumocfgs(cfg, &sumocfg, ours, additional, &routes)?;
    let files = OutputFiles {
        dir: cfg.out_dir.clone(),
        events: cfg.out_dir.join(EVENTS_FILE),
        summary: cfg.out_dir.join(SUMMARY_FILE),
        tripinfo: cfg.out_dir.join(TRIPINFO_FILE),
        timeline: cfg.out_dir.join("timeline.csv"),
        timeline_svg: cfg.out_dir.join("timeline.svg"),
        drivers: cfg.out_dir.join(crate::rundir::DRIVERS_FILE),
        report: cfg.out_dir.join(crate::rundir::REPORT_FILE),
        gui_settings: routes.gui_settings.clone(),
        fcd: cfg.fcd.then(|| cfg.out_dir.join(crate::rundir::FCD_FILE)),
        routes,
    };
    let mode = mode_for(cfg, net, &demand)?;
    let mut settings = settings(cfg, &sumocfg.net_file, net, &demand);
    sumocfg_settings(&mut settings, &sumocfg, &merged);
    // What the strategies know of the demand (SUMO's dispatch needs no belief).
    let knowledge = (!matches!(mode, Mode::SumoDispatch)).then(|| {
        belief
            .as_ref()
            .map_or("oracle".to_string(), |b| b.describe().to_string())
    });
    let extra = &mut settings.extra;
    describe_demand(extra, &sources, knowledge);
    extra.background = background.as_ref().map(|b| b.describe());
    extra.service = cfg.service.as_ref().map(ServiceTarget::describe);
    extra.taxi_world = world.describe();
    let planned = plan.requests.clone();

    let sumo_cfg = sumo_config(cfg, &files, run_cfg_path);
    let opts = observe_options(sumo_mode);
    let log = EventLog::create(&files.events)?;
    let fleet: Vec<&str> = plan.fleet.iter().map(|t| t.id.as_str()).collect();
    let book = Book::with_fleet(&plan.requests, &fleet);
    let mut ctl = Controller::new(
        net,
        &demand,
        mode,
        book,
        log,
        cfg.scenario.controller.clone(),
    );
    if let Some(target) = &cfg.service {
        ctl.mode = Mode::Cruise(Cruiser::Service(Box::new(connect_service(
            cfg,
            target,
            &sumocfg.net_file,
            net,
            &fleet,
        )?)));
    }
    let sampler = IdleSampler::new(net);
    ctl.belief = belief;
    // Stopped while the inputs were made: nothing was measured, SUMO never started.
    if let Some(signal) = cfg.stop.requested() {
        return Err(RunError::Interrupted {
            signal,
            at: None,
            end: s.run.end,
            then: None,
        });
    }
    ctl.world = Some(&world);
    let sim = match launch(&sumo_cfg, opts) {
        Ok(sim) => sim,
        Err(e) => {
            // Nothing was simulated, but the run had begun: say why it ended.
            let e = RunError::from(e);
            let mut settings = settings;
            settings.extra.status = Some(format!(
                "aborted at t = 0: {}",
                crate::text::error_chain(&e)
            ));
            let summary = Summary::from_events_until(ctl.log.events(), settings, 0.0)?;
            write_summary_json(&files.summary, &summary)?;
            return Err(e);
        }
    };
    // What ran, in the summary: another SUMO can give other results.
    settings.extra.sumo = Some(sim.software());
    let parts = Parts {
        ctl,
        files,
        settings,
        started,
        cpu_start,
        sampler,
        planned,
        plan: &plan,
        net,
    };
    simulate(cfg, parts, sim)
}

/// What can be refused before anything is read or written.
fn check_request(cfg: &RunConfig) -> Result<(), RunError> {
    if cfg.out_dir.exists() && !cfg.out_dir.is_dir() {
        return Err(RunError::OutDirIsFile {
            path: cfg.out_dir.clone(),
        });
    }
    if cfg.gui && cfg.backend.in_process() {
        return Err(RunError::Config {
            path: cfg.sumocfg.clone(),
            message: "--gui needs the traci backend (libsumo runs SUMO without a GUI)".into(),
        });
    }
    Ok(())
}

/// The run's demand in the summary: its sources, what of the route files' was not
/// taken, and what the strategies know of it.
fn describe_demand(
    extra: &mut Extras,
    sources: &demand::sources::RunDemand,
    knowledge: Option<String>,
) {
    extra.demand = Some(sources.describe());
    let not_taken = sources.not_taken();
    if !not_taken.is_empty() {
        extra.demand_not_taken = Some(not_taken.join("; "));
    }
    extra.demand_knowledge = knowledge;
}

/// The background's description, the route files in SUMO's order and the
/// additional files.
type ExtraInputs = (
    Option<background::BackgroundReport>,
    Vec<String>,
    Vec<String>,
);

/// The files a run adds to SUMO's inputs beside its fleet and passengers: the
/// background traffic (when asked for) and the rerouter that closes every way out
/// of the taxis' world to taxis (when there is one).
fn write_extra_inputs(
    cfg: &RunConfig,
    sumocfg: &SumoCfg,
    world: &TaxiWorld,
) -> Result<ExtraInputs, RunError> {
    let s = &cfg.scenario;
    let mut ours = Vec::new();
    let background = if s.background.vehicles_per_hour > 0.0 {
        let rep = background::generate(
            &s.background,
            &sumocfg.net_file,
            &cfg.out_dir,
            s.run.end,
            s.run.seed,
            cfg.sumo_bin.as_deref(),
        )?;
        ours.push(background::BACKGROUND_FILE.to_string());
        Some(rep)
    } else {
        None
    };
    ours.extend([TAXIS_FILE.to_string(), PERSONS_FILE.to_string()]);
    // Every way out of the taxis' world closed to taxis, in the run and its replay.
    let mut additional = Vec::new();
    if let Some(xml) = world.closing_rerouter() {
        let path = cfg.out_dir.join(rundir::WORLD_FILE);
        std::fs::write(&path, xml).map_err(|source| RunError::Write { path, source })?;
        additional.push(rundir::WORLD_FILE.to_string());
    }
    Ok((background, ours, additional))
}

/// `run.sumocfg` (the sumocfg's options merged with the run's: what SUMO runs)
/// and `sumo-dispatch.sumocfg` (the same demand under SUMO's own dispatch)
/// written into the run folder; the first's merge and path.
fn write_sumocfgs(
    cfg: &RunConfig,
    sumocfg: &SumoCfg,
    ours: Vec<String>,
    additional: Vec<String>,
    routes: &RouteFiles,
) -> Result<(Merged, PathBuf), RunError> {
    let s = &cfg.scenario;
    let sumo_mode = cfg.strategy.is_sumo_dispatch();
    let run_settings = RunSettings {
        end: s.run.end,
        end_from: cfg.end_from.clone(),
        step_length: s.step_length(),
        seed: s.run.seed,
        route_files: ours,
        additional_files: additional,
        tripinfo: TRIPINFO_FILE.into(),
        dispatch_algorithm: if sumo_mode {
            s.sumo.dispatch_algorithm.clone()
        } else {
            "traci".into()
        },
        options: if sumo_mode { s.sumo.args() } else { Vec::new() },
        idle_algorithm: if sumo_mode {
            s.sumo.idle_algorithm.clone()
        } else {
            "randomCircling".into()
        },
        output_prefix: String::new(),
        gui_settings: None,
    };
    let merged = sumocfg.merged(&run_settings);
    let replay = sumocfg.merged(&RunSettings {
        tripinfo: format!("{}{TRIPINFO_FILE}", crate::rundir::REPLAY_PREFIX),
        dispatch_algorithm: s.sumo.dispatch_algorithm.clone(),
        options: s.sumo.args(),
        idle_algorithm: s.sumo.idle_algorithm.clone(),
        output_prefix: crate::rundir::REPLAY_PREFIX.into(),
        gui_settings: Some(crate::rundir::GUI_SETTINGS_FILE.into()),
        ..run_settings.clone()
    });
    let run_cfg_path = cfg.out_dir.join(RUN_CFG_FILE);
    for (path, text) in [(&run_cfg_path, &merged.xml), (&routes.replay, &replay.xml)] {
        std::fs::write(path, text).map_err(|source| RunError::Write {
            path: path.clone(),
            source,
        })?;
    }
    Ok((merged, run_cfg_path))
}

/// How to start SUMO for the run: everything is in `run.sumocfg`, so what ran
/// can be read there; FCD and the GUI's view are per run, on the command line.
fn sumo_config(cfg: &RunConfig, files: &OutputFiles, run_cfg_path: PathBuf) -> SumoConfig {
    // Everything SUMO needs is in run.sumocfg, so what ran can be read there.
    SumoConfig {
        sumo_bin: cfg.sumo_bin.clone(),
        config_file: Some(run_cfg_path),
        // Also in run.sumocfg; named here for the backends that read it.
        tripinfo_output: Some(files.tripinfo.clone()),
        // SUMO's dispatch settings are in run.sumocfg; FCD and the GUI's view are
        // per run, on the command line.
        dispatch_algorithm: None,
        idle_algorithm: None,
        extra_args: {
            let mut a: Vec<String> = Vec::new();
            if let Some(f) = &files.fcd {
                a.push("--fcd-output".into());
                a.push(f.display().to_string());
                // Each taxi's device state beside its position, as the report counts.
                a.push("--fcd-output.params".into());
                a.push("device.taxi.state".into());
            }
            if cfg.gui {
                a.push("--gui-settings-file".into());
                a.push(files.gui_settings.display().to_string());
            }
            a
        },
        gui: cfg.gui,
        read_timeout: cfg.read_timeout,
        // Loading the network comes before SUMO listens: as long as a step may
        // take, and never under 10 s.
        start_timeout: cfg.read_timeout.max(Duration::from_secs(10)),
        socket: cfg.socket,
        ..SumoConfig::default()
    }
}

/// What the backend observes each step.
fn observe_options(sumo_mode: bool) -> ObserveOptions {
    ObserveOptions {
        // SUMO hands reservations to a client only under its `traci` dispatcher.
        reservations: if sumo_mode {
            None
        } else {
            // Each reservation once, when it is made: the book keeps it from there,
            // and SUMO changes a reservation's departPos only for pre-booked rides,
            // which the run's route files never have (docs/sumo.md). Asking for all
            // waiting ones every step made a `random` run some 7 % dearer
            // (docs/BENCHMARKS.md).
            Some(ReservationFilter::NEW)
        },
        persons: false,
        // Ask SUMO only for what each taxi's state needs (backend::observe).
        detail: Detail::AsNeeded,
    }
}

/// The most requests a run draws. The generator holds them all, and SUMO gets one
/// person each; a scenario asking for more (`demand.scale = 1e9`) would take hours
/// and all memory before failing, so it is refused at once.
pub const MAX_REQUESTS: f64 = 1e6;

/// Refuses a demand whose generation cannot finish: checked on the number of
/// candidates the generator would draw (the peak rate times the run's length).
fn check_volume(s: &Scenario, demand: &Demand) -> Result<(), RunError> {
    let n = demand.candidate_requests(s.run.end);
    if n.is_finite() && n <= MAX_REQUESTS {
        return Ok(());
    }
    Err(RunError::TooManyRequests {
        candidates: n,
        end: s.run.end,
        expected: demand.expected_requests(s.run.end),
        scale: s.demand.scale,
    })
}

/// What a run has set up before the simulator starts.
struct Parts<'a> {
    ctl: Controller<'a>,
    files: OutputFiles,
    settings: Settings,
    started: Instant,
    cpu_start: Option<CpuUse>,
    sampler: IdleSampler,
    planned: Vec<Request>,
    plan: &'a Population,
    net: &'a Network,
}

/// Steps `sim` to the end time and writes the outputs; the same for every backend.
fn simulate<S: Simulation>(
    cfg: &RunConfig,
    parts: Parts<'_>,
    mut sim: S,
) -> Result<RunReport, RunError> {
    let Parts {
        mut ctl,
        files,
        settings,
        started,
        cpu_start,
        mut sampler,
        planned,
        plan,
        net,
    } = parts;
    let s = &cfg.scenario;
    let bar = progress_bar(cfg.progress, s.run.end);
    let mut times = Vec::new();
    let mut log_out = LogOut::start(&files.dir, &ctl);
    let outcome = step_to_end(
        &mut ctl,
        &mut sim,
        s.run.end,
        &bar,
        &mut times,
        &mut sampler,
        &cfg.stop,
        &mut log_out,
    );
    bar.finish_and_clear();
    // Stopped from outside: everything below runs as for a run that reached its end
    // (SUMO closed, so its outputs end well-formed), over the time reached.
    let interrupted = outcome.as_ref().ok().copied().flatten();
    let outcome = outcome.map(|_| ());
    let mut timeline = Timeline::from_events(ctl.log.events(), &times);
    timeline.warmup = s.run.warmup;
    let timeline_written = write_timeline(&files, &timeline, cfg.strategy.name());
    // Close the taxis' odometers at the time reached, then let SUMO write tripinfo.
    let reached = sim.time();
    let ended = end_taxis(&mut ctl, &mut sim, &mut sampler, reached, outcome.is_ok());
    // Whatever ended the run, the rows of its last step reach events.csv.
    let written = {
        let _whole = cfg.stop.hold_writes();
        ctl.log.flush().map_err(RunError::from)
    };
    let sumo_cpu = sim.in_process_cpu();
    let closed = if outcome.is_ok() {
        sim.close().map_err(RunError::from)
    } else {
        Ok(())
    };
    if let (Mode::Cruise(Cruiser::Service(remote)), true) = (&mut ctl.mode, outcome.is_ok()) {
        remote
            .finish()
            .map_err(|e| RunError::Service(Box::new(e)))?;
    }
    let service_calls = match &ctl.mode {
        Mode::Cruise(Cruiser::Service(remote)) => Some(remote.calls()),
        _ => None,
    };
    let strategy_cost = match &ctl.mode {
        Mode::Cruise(s) => s.cost(),
        Mode::SumoDispatch => None,
    };
    let mut settings = settings;
    let failed = outcome
        .as_ref()
        .and(ended.as_ref())
        .and(written.as_ref())
        .and(closed.as_ref());
    let stopped = interrupted.map(|sig| format!("interrupted at t = {reached} by {sig}"));
    if let Some(status) = ended_status(failed, stopped.as_deref(), reached) {
        settings.extra.status = Some(status);
    }
    // SUMO has written tripinfo on closing: the served rides, seen by SUMO.
    let tripinfo = failed.is_ok().then(|| TripInfos::load(&files.tripinfo));
    // A run cut short is measured up to where it stopped.
    let until = if stopped.is_some() || failed.is_err() {
        reached
    } else {
        s.run.end
    };
    let mut summary = Summary::from_events_until(ctl.log.events(), settings, until)?;
    add_bounds(&mut summary, net, plan, s, ctl.log.events());
    // What the strategy logged after the last step's drain.
    log_out.drain(&mut ctl);
    let calibration = match &ctl.mode {
        Mode::Cruise(st) => st.calibration_log(),
        Mode::SumoDispatch => None,
    };
    if let Some(log) = calibration {
        let written = write_calibration(
            &files.dir,
            net,
            &ctl,
            log,
            log_out,
            s.run.log_forecast,
            &mut summary,
        );
        if let Err(e) = written {
            settings_note(&mut summary, &e);
        }
    }
    let c = &s.controller;
    // The fallback threshold judges whole runs only.
    let excess = match interrupted {
        Some(_) => Vec::new(),
        None => summary.fallbacks.excess(
            strategy_cost.map_or(0, |k| k.forecasts),
            c.max_fallback_share,
            c.fallback_floor,
        ),
    };
    if failed.is_ok() {
        if let Some(status) = judged_status(&tripinfo, &excess, stopped.as_deref()) {
            summary.settings.extra.status = Some(status);
        }
    }
    let check = match &tripinfo {
        Some(Ok(t)) => Some(crosscheck(ctl.log.events(), t)),
        _ => None,
    };
    summary.tripinfo = check.as_ref().map(CrossCheck::agreement);
    {
        let _whole = cfg.stop.hold_writes();
        write_summary_json(&files.summary, &summary)?;
    }
    // The tables and the page, for a run cut short too.
    let tables = write_tables_and_report(
        ctl.net,
        ctl.log.events(),
        &summary,
        &planned,
        &files,
        &timeline,
        check.as_ref(),
    );
    if let Some(signal) = interrupted {
        let then = [ended, written, closed, timeline_written, tables]
            .into_iter()
            .find_map(Result::err)
            .or(match tripinfo {
                Some(Err(e)) => Some(RunError::Tripinfo(e)),
                _ => None,
            });
        return Err(RunError::Interrupted {
            signal,
            at: Some(reached),
            end: s.run.end,
            then: then.map(Box::new),
        });
    }
    outcome?;
    ended?;
    written?;
    closed?;
    timeline_written?;
    tables?;
    let crosscheck = match tripinfo {
        Some(Ok(_)) => check,
        Some(Err(e)) => return Err(RunError::Tripinfo(e)),
        None => None,
    };
    if !excess.is_empty() {
        return Err(RunError::Fallbacks { excess });
    }
    let never_requested = never_requested(ctl.log.events(), &planned);
    Ok(RunReport {
        summary,
        crosscheck,
        files,
        wall_seconds: started.elapsed().as_secs_f64(),
        strategy_cost,
        sumo_socket: None,
        cpu: CpuUse::now().map(|c| c.since(cpu_start).in_process(sumo_cpu)),
        backend: cfg.backend,
        service_calls,
        never_requested,
    })
}

/// The summary's status once SUMO is closed: interrupted, failed after an
/// interrupt, aborted, or none for a run that reached its end.
fn ended_status(
    failed: Result<&(), &RunError>,
    stopped: Option<&str>,
    reached: f64,
) -> Option<String> {
    match (failed, stopped) {
        (Err(e), Some(st)) => Some(format!(
            "{st}; then failed: {}",
            crate::text::error_chain(e)
        )),
        (Err(e), None) => Some(format!(
            "aborted at t = {reached}: {}",
            crate::text::error_chain(e)
        )),
        (Ok(()), Some(st)) => Some(st.to_string()),
        (Ok(()), None) => None,
    }
}

/// The status of a run that ran well as far as it went, as its outputs judge
/// it: an unreadable tripinfo or too many fallbacks fail it.
fn judged_status(
    tripinfo: &Option<Result<TripInfos, crate::tripinfo::TripinfoError>>,
    excess: &[String],
    stopped: Option<&str>,
) -> Option<String> {
    let status = match (tripinfo, excess.is_empty()) {
        (Some(Err(e)), _) => format!(
            "failed: tripinfo unreadable: {}",
            crate::text::error_chain(e)
        ),
        (_, false) => format!("failed: too many fallbacks: {}", excess.join("; ")),
        _ => return None,
    };
    Some(match stopped {
        Some(st) => format!("{st}; then {status}"),
        None => status,
    })
}

/// The run's end for its taxis at `reached`: read them all once more (unless the
/// run failed), close the idle sample, and log each taxi's odometer.
fn end_taxis<S: Simulation>(
    ctl: &mut Controller<'_>,
    sim: &mut S,
    sampler: &mut IdleSampler,
    reached: f64,
    read_all: bool,
) -> Result<(), RunError> {
    if read_all {
        let all: Vec<_> = ctl.book.taxi_indices().collect();
        ctl.read_fully(sim, reached, all)?;
    }
    sampler.finish(reached, &ctl.book, ctl.net, &mut ctl.log)?;
    // Taxis that never entered (a departure after the end) have no odometer,
    // and those SUMO removed have left already (their `gone` event).
    for (_, t) in ctl
        .book
        .taxis()
        .filter(|(_, t)| t.state.is_some() && !t.gone)
    {
        ctl.log.log(
            reached,
            EventKind::TaxiEnd {
                taxi: t.id.clone(),
                odometer: t.odometer,
            },
        )?;
    }
    Ok(())
}

/// The planned passengers SUMO never turned into requests, with their times.
fn never_requested(events: &[Event], planned: &[Request]) -> Vec<(String, f64)> {
    let asked: std::collections::HashSet<&str> = events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Request { person, .. } => Some(person.as_str()),
            _ => None,
        })
        .collect();
    planned
        .iter()
        .filter(|r| !asked.contains(r.id.as_str()))
        .map(|r| (r.id.clone(), r.depart))
        .collect()
}

/// The demand bound over the summary's window (and its no-warm-up window), and
/// the fleet's entry into SUMO.
fn add_bounds(
    summary: &mut Summary,
    net: &Network,
    plan: &Population,
    s: &Scenario,
    events: &[Event],
) {
    let bound_in = |w| {
        crate::bound::for_run(
            net,
            &plan.requests,
            &plan.fleet,
            s.fleet.pickup_duration,
            s.fleet.dropoff_duration,
            events,
            w,
        )
    };
    summary.bound = Some(bound_in(summary.window));
    summary.entry = Some(crate::metrics::EntryStats::of(
        plan.fleet.iter().map(|t| (t.id.as_str(), t.depart)),
        events,
    ));
    if let Some(nw) = summary.no_warmup.as_mut() {
        nw.bound = Some(bound_in(nw.window));
    }
}

/// Computes the calibration block and writes the instrument's files:
/// `predictions.csv`, the `calibration/` report, and with `log_forecast` the
/// forecast bins `wgc-sumo calibrate` needs to redo the edge-level part
/// (`forecast-bins.csv`; SUMO's side is in the events' `idle_edge` rows).
#[allow(clippy::too_many_arguments)]
fn write_calibration(
    dir: &Path,
    net: &Network,
    ctl: &Controller,
    log: &wgc_core::calibration::CalibrationLog,
    log_out: LogOut,
    log_forecast: bool,
    summary: &mut Summary,
) -> Result<(), RunError> {
    let io = |e: calibration::CalibrationError| RunError::Calibration(Box::new(e));
    let path = dir.join(crate::rundir::PREDICTIONS_FILE);
    // Spilled as the run went, or still all in memory (a service's log, fetched).
    let spilled = match log_out {
        LogOut::Spill(spill) => Some(spill.finish().map_err(io)?),
        LogOut::Failed(e) => return Err(io(e)),
        LogOut::Held => {
            let ids: Vec<String> = ctl.book.taxis().map(|(_, t)| t.id.clone()).collect();
            let text = calibration::predictions_csv(log, &ids);
            std::fs::write(&path, &text).map_err(|source| RunError::Write {
                path: path.clone(),
                source,
            })?;
            None
        }
    };
    let forecasts = match &spilled {
        Some(file) => calibration::Forecasts::Spilled {
            layout: &log.forecasts,
            file,
        },
        None => calibration::Forecasts::Held(&log.forecasts),
    };
    let (preds, horizon) = calibration::read_predictions(&path).map_err(io)?;
    let (cal, outs, _) = calibration::RunCalibration::compute(
        net,
        ctl.log.events(),
        &preds,
        horizon,
        Some(forecasts),
        summary.window,
    )
    .map_err(io)?;
    calibration::write_report(
        &dir.join(rundir::CALIBRATION_DIR),
        net,
        &cal,
        &outs,
        summary.settings.strategy.name(),
    )
    .map_err(io)?;
    summary.calibration = Some(cal);
    if log_forecast {
        use std::io::Write as _;
        let path = dir.join(crate::rundir::FORECAST_BINS_FILE);
        let write_err = |source| RunError::Write {
            path: path.clone(),
            source,
        };
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).map_err(write_err)?);
        let mut text = calibration::forecast_bins_header();
        let mut failed = None;
        forecasts
            .each(|f| {
                calibration::forecast_bins_rows(&mut text, net, forecasts.layout(), f);
                if failed.is_none() {
                    failed = out.write_all(text.as_bytes()).err();
                }
                text.clear();
            })
            .map_err(io)?;
        if let Some(e) = failed {
            return Err(write_err(e));
        }
        out.flush().map_err(write_err)?;
    }
    if let Some(file) = spilled {
        file.remove().map_err(io)?;
    }
    Ok(())
}

/// Where the strategy's calibration log goes while the run lasts: a WGC run in
/// process writes it out each step it has a forecast (or a batch of predictions)
/// to log, so that its memory does not grow with them ([`calibration::spill`]);
/// a service keeps its own, bounded.
enum LogOut {
    Held,
    Spill(calibration::LogSpill),
    /// Writing failed: the calibration is not written, and the summary says why.
    Failed(calibration::CalibrationError),
}

/// Predictions drained at most this many at a time between forecasts.
const LOG_BATCH: usize = 4096;

impl LogOut {
    fn start(dir: &Path, ctl: &Controller) -> LogOut {
        let horizon = match &ctl.mode {
            Mode::Cruise(Cruiser::Local(b)) => b.wgc().map(|w| w.calibration_log().horizon),
            _ => None,
        };
        let Some(horizon) = horizon else {
            return LogOut::Held;
        };
        match calibration::LogSpill::create(dir, horizon) {
            Ok(spill) => LogOut::Spill(spill),
            Err(e) => LogOut::Failed(e),
        }
    }

    /// After a step: what the strategy logged, out of its memory and onto disk.
    fn after_step(&mut self, ctl: &mut Controller) {
        self.drain_some(ctl, LOG_BATCH);
    }

    /// Everything still logged in memory.
    fn drain(&mut self, ctl: &mut Controller) {
        self.drain_some(ctl, 0);
    }

    fn drain_some(&mut self, ctl: &mut Controller, batch: usize) {
        let LogOut::Spill(spill) = self else {
            return;
        };
        let Mode::Cruise(c) = &mut ctl.mode else {
            return;
        };
        let Some((preds, forecasts)) = c.drain_log(batch) else {
            return;
        };
        let book = &ctl.book;
        let id = |i: usize| {
            if i < book.num_taxis() {
                book[TaxiIdx(i as u32)].id.as_str()
            } else {
                ""
            }
        };
        if let Err(e) = spill.append(&preds, &forecasts, id) {
            *self = LogOut::Failed(e);
        }
    }
}

/// A failure to write the instrument's files does not lose the run: it is noted in
/// the summary.
fn settings_note(summary: &mut Summary, e: &RunError) {
    summary.settings.extra.calibration =
        Some(format!("not written: {}", crate::text::error_chain(e)));
}

/// `drivers.csv`, `requests.csv` with each request's fate, and `report.html`.
fn write_tables_and_report(
    net: &Network,
    events: &[crate::events::Event],
    summary: &Summary,
    planned: &[Request],
    files: &OutputFiles,
    timeline: &Timeline,
    check: Option<&CrossCheck>,
) -> Result<(), RunError> {
    // Where the run stopped: its end, or earlier when it was cut short.
    let end = summary.window.to;
    output::write(&files.drivers, &drivers_csv(&driver_rows(events, end)))?;
    let plan: Vec<Planned<'_>> = planned
        .iter()
        .map(|r| Planned {
            id: &r.id,
            depart: r.depart,
            edge: &net.edge(r.edge).id,
            pos: r.pos,
            dest: &net.edge(r.dest).id,
            dest_pos: r.dest_pos,
            patience: r.patience,
        })
        .collect();
    output::write(
        &files.routes.requests,
        &metrics::requests::requests_csv(&plan, &request_fates(events)),
    )?;
    let name = |p: &Path| {
        p.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let mut links: Vec<(String, String)> = vec![
        ("every event of the run".into(), name(&files.events)),
        (
            "the summary (what this page shows)".into(),
            name(&files.summary),
        ),
        ("one row per taxi".into(), name(&files.drivers)),
        (
            "each request and its fate".into(),
            name(&files.routes.requests),
        ),
        (
            "taxis and passengers each step".into(),
            name(&files.timeline),
        ),
        ("SUMO's trip information".into(), name(&files.tripinfo)),
        ("the fleet (SUMO routes)".into(), name(&files.routes.taxis)),
        (
            "the passengers (SUMO routes)".into(),
            name(&files.routes.persons),
        ),
        (
            "the same demand under SUMO's own dispatch, not this run (sumo-gui -c)".into(),
            name(&files.routes.replay),
        ),
        (
            "sumo-gui view: taxis coloured by state".into(),
            name(&files.gui_settings),
        ),
    ];
    if let Some(f) = &files.fcd {
        links.push(("SUMO's FCD output with taxi states".into(), name(f)));
    }
    let mut notes = Vec::new();
    if let Some(c) = check {
        notes.push(format!(
            "tripinfo cross-check: {} (served: events {}, tripinfo {})",
            if c.agrees(f64::INFINITY) {
                "agrees"
            } else {
                "DISAGREES"
            },
            c.served_events,
            c.served_tripinfo
        ));
    }
    let inputs = RunInputs {
        summary,
        events,
        net,
        timeline: timeline.series(),
        files: links,
        notes,
    };
    output::write(&files.report, &run_report(&inputs))?;
    Ok(())
}

fn progress_bar(show: bool, end: f64) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(
        Some(end.max(1.0) as u64),
        ProgressDrawTarget::stderr_with_hz(5),
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} s simulated  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Writes `timeline.csv` and `timeline.svg`, computed from the events.
fn write_timeline(files: &OutputFiles, t: &Timeline, strategy: &str) -> Result<(), RunError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunError::Write { path, source }
    };
    std::fs::write(&files.timeline, t.to_csv()).map_err(io(&files.timeline))?;
    std::fs::write(&files.timeline_svg, t.to_svg(strategy)).map_err(io(&files.timeline_svg))
}

/// Steps until the end time, or until `stop` is requested (the signal that asked,
/// at the end of a whole step); the first error ends the run. `times` gets the
/// time after each step, `log_out` what the strategy logged in it.
#[allow(clippy::too_many_arguments)]
fn step_to_end<S: Simulation>(
    ctl: &mut Controller,
    sim: &mut S,
    end: f64,
    bar: &ProgressBar,
    times: &mut Vec<f64>,
    sampler: &mut IdleSampler,
    stop: &StopRequest,
    log_out: &mut LogOut,
) -> Result<Option<StopSignal>, RunError> {
    loop {
        if let Some(signal) = stop.requested() {
            return Ok(Some(signal));
        }
        let now = ctl.step(sim)?;
        log_out.after_step(ctl);
        sampler.after_step(&ctl.book, sim.observation(), ctl.net, &mut ctl.log)?;
        {
            // A step's rows reach events.csv whole, even when the process is ended
            // at once (a second Ctrl-C).
            let _whole = stop.hold_writes();
            ctl.log.flush()?;
        }
        times.push(now);
        if !bar.is_hidden() {
            let (idle, pickup, occ) = ctl.book.state_counts();
            let (waiting, _, delivered, abandoned) = ctl.book.request_counts();
            bar.set_position(now as u64);
            bar.set_message(format!(
                "taxis idle {idle} pickup {pickup} occupied {occ} | waiting {waiting} delivered {delivered} abandoned {abandoned}"
            ));
        }
        // SUMO's getMinExpectedNumber reaches 0 while idle taxis circle: end on time.
        if now + 1e-9 >= end {
            return Ok(None);
        }
    }
}

#[cfg(test)]
mod cpu_tests {
    use super::CpuUse;

    #[test]
    fn cpu_use_since_the_start_leaves_out_what_came_before() {
        let start = CpuUse {
            own: 1.0,
            children: 60.0,
        };
        let end = CpuUse {
            own: 4.0,
            children: 66.5,
        };
        assert_eq!(
            end.since(Some(start)),
            CpuUse {
                own: 3.0,
                children: 6.5
            }
        );
        assert_eq!(end.since(None), end);
        // A clock that went nowhere is 0, never negative.
        assert_eq!(start.since(Some(end)).own, 0.0);
    }
}
