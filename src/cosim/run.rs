//! A whole run: scenario and network in, SUMO started, the controller stepped to the
//! end, outputs written. What was measured is written even when the run fails.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::book::Book;
use super::controller::{Controller, Mode};
use super::sumocfg::SumoCfg;
use super::RunError;
use crate::backend::{Backend, SimError, Simulation};
use crate::backend::{ObserveOptions, ReservationFilter, SumoConfig};
use crate::calibration;
use crate::demand::{write_all, Demand, Population, RouteFiles};
use crate::events::{EventKind, EventLog};
use crate::libsumo::LibsumoSimulation;
use crate::metrics::{crosscheck, CrossCheck, Settings, Summary, Timeline};
use crate::net::{EdgeIdx, Network};
use crate::output::write_summary_json;
use crate::scenario::Scenario;
use crate::strategy::{StrategyCost, StrategyKind};
use crate::traci::TraciSimulation;
use crate::tripinfo::TripInfos;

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
}

pub const EVENTS_FILE: &str = "events.csv";
pub const SUMMARY_FILE: &str = "summary.json";
pub const TRIPINFO_FILE: &str = "tripinfo.xml";

fn settings(cfg: &RunConfig, net_file: &Path) -> Settings {
    let sumo_mode = cfg.strategy.is_sumo_dispatch();
    let s = &cfg.scenario;
    let mut extra: BTreeMap<String, String> =
        s.strategy.settings(cfg.strategy).into_iter().collect();
    extra.insert("patience.mean".into(), s.patience.mean.to_string());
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
        extra,
    }
}

fn mode_for(cfg: &RunConfig, net: &Network, demand: &Demand) -> Result<Mode, RunError> {
    Ok(
        match crate::strategy::build(cfg.strategy, &cfg.scenario, net, demand)? {
            Some(strategy) => Mode::Cruise(strategy),
            None => Mode::SumoDispatch,
        },
    )
}

/// Runs one co-simulation to the scenario's end time, on the backend `cfg` names.
pub fn run(cfg: &RunConfig) -> Result<RunReport, RunError> {
    match cfg.backend {
        Backend::Traci => run_on(cfg, TraciSimulation::launch),
        Backend::Libsumo => run_on(cfg, LibsumoSimulation::launch),
    }
}

/// [`run`] on the simulation `launch` starts from SUMO's command line and the
/// observation options (a backend's `launch`, or a scripted simulation in tests).
pub fn run_on<S: Simulation>(
    cfg: &RunConfig,
    launch: impl FnOnce(&SumoConfig, ObserveOptions) -> Result<S, SimError>,
) -> Result<RunReport, RunError> {
    let started = Instant::now();
    let sumocfg = SumoCfg::read(&cfg.sumocfg)?;
    let net = Network::load_for_taxis(&sumocfg.net_file)?;
    let net_name = sumocfg.net_file.display().to_string();
    let demand = Demand::resolve(&cfg.scenario, &net, &net_name)?;
    let plan = Population::draw(&cfg.scenario, &demand, &net);
    let routes = write_all(
        &cfg.out_dir,
        &sumocfg.net_file,
        &net,
        &cfg.scenario,
        &plan.fleet,
        &plan.requests,
    )?;
    let files = OutputFiles {
        dir: cfg.out_dir.clone(),
        events: cfg.out_dir.join(EVENTS_FILE),
        summary: cfg.out_dir.join(SUMMARY_FILE),
        tripinfo: cfg.out_dir.join(TRIPINFO_FILE),
        timeline: cfg.out_dir.join("timeline.csv"),
        timeline_svg: cfg.out_dir.join("timeline.svg"),
        routes,
    };
    let mode = mode_for(cfg, &net, &demand)?;
    let settings = settings(cfg, &sumocfg.net_file);

    let sumo_mode = matches!(mode, Mode::SumoDispatch);
    let s = &cfg.scenario;
    let sumo_cfg = SumoConfig {
        sumo_bin: cfg.sumo_bin.clone(),
        net_file: Some(sumocfg.net_file.clone()),
        route_files: vec![files.routes.taxis.clone(), files.routes.persons.clone()],
        begin: Some(0.0),
        step_length: Some(s.run.step_length),
        seed: Some(s.run.seed),
        tripinfo_output: Some(files.tripinfo.clone()),
        dispatch_algorithm: Some(if sumo_mode {
            s.sumo.dispatch_algorithm.clone()
        } else {
            "traci".into()
        }),
        idle_algorithm: Some(if sumo_mode {
            s.sumo.idle_algorithm.clone()
        } else {
            "randomCircling".into()
        }),
        extra_args: if sumo_mode {
            vec![
                "--device.taxi.dispatch-period".into(),
                s.sumo.dispatch_period.to_string(),
            ]
        } else {
            Vec::new()
        },
        read_timeout: cfg.read_timeout,
        ..SumoConfig::default()
    };
    let opts = ObserveOptions {
        // SUMO hands reservations to a client only under its `traci` dispatcher.
        reservations: if sumo_mode {
            None
        } else {
            Some(ReservationFilter::WAITING)
        },
        persons: false,
        route_and_speed: true,
    };
    let log = EventLog::create(&files.events)?;
    let book = Book::new(&plan.requests);
    let ctl = Controller::new(
        &net,
        &demand,
        mode,
        book,
        log,
        cfg.scenario.controller.clone(),
    );
    let parts = Parts {
        ctl,
        files,
        settings,
        started,
        plan: &plan,
        net: &net,
    };
    simulate(cfg, parts, launch(&sumo_cfg, opts)?)
}

/// What a run has set up before the simulator starts.
struct Parts<'a> {
    ctl: Controller<'a>,
    files: OutputFiles,
    settings: Settings,
    started: Instant,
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
        plan,
        net,
    } = parts;
    let s = &cfg.scenario;
    let bar = progress_bar(cfg.progress, s.run.end);
    let mut times = Vec::new();
    let mut idle = Vec::new();
    let outcome = step_to_end(&mut ctl, &mut sim, s.run.end, &bar, &mut times, &mut idle);
    bar.finish_and_clear();
    let mut timeline = Timeline::from_events(ctl.log.events(), &times);
    timeline.warmup = s.run.warmup;
    let timeline_written = write_timeline(&files, &timeline, cfg.strategy.name());
    // Close the taxis' odometers at the time reached, then let SUMO write tripinfo.
    let reached = sim.time();
    let ended: Result<(), RunError> = (|| {
        for (_, t) in ctl.book.taxis() {
            ctl.log.log(
                reached,
                EventKind::TaxiEnd {
                    taxi: t.id.clone(),
                    odometer: t.odometer,
                },
            )?;
        }
        Ok(())
    })();
    let closed = if outcome.is_ok() {
        sim.close().map_err(RunError::from)
    } else {
        Ok(())
    };
    let strategy_cost = match &ctl.mode {
        Mode::Cruise(s) => s.cost(),
        Mode::SumoDispatch => None,
    };
    let mut settings = settings;
    let failed = outcome.as_ref().and(ended.as_ref()).and(closed.as_ref());
    if let Err(e) = failed {
        settings.extra.insert(
            "status".into(),
            format!("aborted at t = {reached}: {}", super::error_chain(e)),
        );
    }
    // SUMO has written tripinfo on closing: the served rides, seen by SUMO.
    let tripinfo = failed.is_ok().then(|| TripInfos::load(&files.tripinfo));
    let mut summary = Summary::from_events(ctl.log.events(), settings)?;
    let bound_in = |w| {
        crate::bound::for_run(
            net,
            &plan.requests,
            &plan.fleet,
            s.fleet.pickup_duration,
            s.fleet.dropoff_duration,
            ctl.log.events(),
            w,
        )
    };
    summary.bound = Some(bound_in(summary.window));
    if let Some(nw) = summary.no_warmup.as_mut() {
        nw.bound = Some(bound_in(nw.window));
    }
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
            &idle,
            s.run.log_forecast,
            &mut summary,
        );
        if let Err(e) = written {
            settings_note(&mut summary, &e);
        }
    }
    let c = &s.controller;
    let excess = summary.fallbacks.excess(
        strategy_cost.map_or(0, |k| k.forecasts),
        c.max_fallback_share,
        c.fallback_floor,
    );
    let status = match (&tripinfo, excess.is_empty()) {
        (Some(Err(e)), _) => Some(format!(
            "failed: tripinfo unreadable: {}",
            super::error_chain(e)
        )),
        (_, false) => Some(format!("failed: too many fallbacks: {}", excess.join("; "))),
        _ => None,
    };
    if let (Some(status), true) = (status, failed.is_ok()) {
        summary.settings.extra.insert("status".into(), status);
    }
    write_summary_json(&files.summary, &summary)?;
    outcome?;
    ended?;
    closed?;
    timeline_written?;
    let crosscheck = match tripinfo {
        Some(Ok(t)) => Some(crosscheck(ctl.log.events(), &t)),
        Some(Err(e)) => return Err(RunError::Tripinfo(e)),
        None => None,
    };
    if !excess.is_empty() {
        return Err(RunError::Fallbacks { excess });
    }
    Ok(RunReport {
        summary,
        crosscheck,
        files,
        wall_seconds: started.elapsed().as_secs_f64(),
        strategy_cost,
    })
}

/// Computes the calibration block and writes the instrument's files:
/// `predictions.csv`, the `calibration/` report, and with `log_forecast` the inputs
/// `wgc-sumo calibrate` needs to redo it (`idle.csv`, `forecast-bins.csv`).
fn write_calibration(
    dir: &Path,
    net: &Network,
    ctl: &Controller,
    log: &calibration::CalibrationLog,
    idle: &[calibration::IdleSample],
    log_forecast: bool,
    summary: &mut Summary,
) -> Result<(), RunError> {
    let ids: Vec<String> = ctl.book.taxis().map(|(_, t)| t.id.clone()).collect();
    let io = |e: calibration::CalibrationError| RunError::Calibration(Box::new(e));
    let text = calibration::predictions_csv(log, &ids);
    let path = dir.join(calibration::PREDICTIONS_FILE);
    std::fs::write(&path, &text).map_err(|source| RunError::Write {
        path: path.clone(),
        source,
    })?;
    let (preds, horizon) = calibration::read_predictions(&path).map_err(io)?;
    let (cal, outs, _) = calibration::RunCalibration::compute(
        net,
        ctl.log.events(),
        &preds,
        horizon,
        Some(&log.forecasts),
        idle.to_vec(),
        summary.window,
    );
    calibration::write_report(
        &dir.join(calibration::REPORT_DIR),
        net,
        &cal,
        &outs,
        summary.settings.strategy.name(),
    )
    .map_err(io)?;
    summary.calibration = Some(cal);
    if log_forecast {
        for (name, text) in [
            (calibration::IDLE_FILE, calibration::idle_csv(net, idle)),
            (
                calibration::FORECAST_BINS_FILE,
                calibration::forecast_bins_csv(net, &log.forecasts),
            ),
        ] {
            let path = dir.join(name);
            std::fs::write(&path, text).map_err(|source| RunError::Write { path, source })?;
        }
    }
    Ok(())
}

/// A failure to write the instrument's files does not lose the run: it is noted in
/// the summary.
fn settings_note(summary: &mut Summary, e: &RunError) {
    summary.settings.extra.insert(
        "calibration".into(),
        format!("not written: {}", super::error_chain(e)),
    );
}

/// Idle taxis per edge now, from the controller's book (on a junction, the edge it
/// is turning into).
fn idle_sample(ctl: &Controller, now: f64) -> calibration::IdleSample {
    let mut counts: std::collections::BTreeMap<EdgeIdx, u32> = Default::default();
    for (_, t) in ctl.book.taxis() {
        if t.gone || !t.is_idle() {
            continue;
        }
        // As the snapshot counts them: on a junction, the edge it turns into.
        let at = t.road.or_else(|| {
            let ri = t.position_in_route().filter(|_| t.is_placed())?;
            t.route.as_ref()?.get(ri + 1).copied()
        });
        if let Some(e) = at {
            *counts.entry(e).or_default() += 1;
        }
    }
    calibration::IdleSample {
        time: now,
        counts: counts.into_iter().collect(),
    }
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

/// Steps until the end time; the first error ends the run. `times` gets the time
/// after each step, `idle` the idle taxis per edge every
/// [`calibration::SAMPLE_EVERY`] seconds.
fn step_to_end<S: Simulation>(
    ctl: &mut Controller,
    sim: &mut S,
    end: f64,
    bar: &ProgressBar,
    times: &mut Vec<f64>,
    idle: &mut Vec<calibration::IdleSample>,
) -> Result<(), RunError> {
    loop {
        let now = ctl.step(sim)?;
        times.push(now);
        let due = idle
            .last()
            .map_or(true, |s| now + 1e-9 >= s.time + calibration::SAMPLE_EVERY);
        if due {
            idle.push(idle_sample(ctl, now));
        }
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
            return Ok(());
        }
    }
}
