//! `wgc-sumo calibrate RUN_DIR`: the instrument on a finished run's files.

use std::path::{Path, PathBuf};

use super::replay::{agreement, forecast_times, replay};
use super::{
    predictions_from_events, read_forecast_bins, read_predictions, write_report, CalibrationError,
    RunCalibration,
};
use crate::events::EventKind;
use crate::metrics::Window;
use crate::rundir::{FORECAST_BINS_FILE, PREDICTIONS_FILE};
use wgc_core::calibration::online::Recalibration;
use wgc_core::net::Network;

/// `calibrate --replay`: the online recalibration rerun with these settings, each
/// `None` taken from the run (its summary's settings, else this build's defaults).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ReplayAsk {
    pub memory: Option<f64>,
    pub bin_width: Option<f64>,
    pub piece: Option<f64>,
    pub prior: Option<f64>,
}

impl ReplayAsk {
    /// `base` with the settings this names put in.
    pub fn over(&self, base: Recalibration) -> Recalibration {
        Recalibration {
            memory: self.memory.unwrap_or(base.memory),
            bin_width: self.bin_width.unwrap_or(base.bin_width),
            piece: self.piece.unwrap_or(base.piece),
            prior: self.prior.unwrap_or(base.prior),
        }
    }
}

/// A replayed value may differ from the logged one by this much (seconds) and
/// still count as the same: `predictions.csv` rounds the reported value to
/// 0.001 s. (Older runs' files also rounded `start` and `model`, so a replay of
/// such a run is close, not the same.)
pub const REPLAY_TOLERANCE: f64 = 0.001;

/// The prior of a run that recalibrated but does not list its settings (written
/// before they became scenario keys; bins and pieces were 10 s and 30 s then, as
/// now).
const PRIOR_BEFORE_LISTED: f64 = 10.0;

/// What a replay did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayInfo {
    pub settings: Recalibration,
    /// The run's own settings (this build's defaults for a run that did not
    /// recalibrate).
    pub own: Recalibration,
    /// Whether the run recalibrated (logged model values beside the reported).
    pub recalibrated: bool,
    pub forecasts: usize,
    pub matches: usize,
    /// With the run's own settings on a run that recalibrated: the largest
    /// difference from the logged values and how many differ by more than
    /// [`REPLAY_TOLERANCE`], of `n`.
    pub agreement: Option<(f64, usize, usize)>,
}

/// What `calibrate` found and wrote.
#[derive(Debug, Clone)]
pub struct CalibrateReport {
    pub dir: PathBuf,
    pub strategy: String,
    pub window: Window,
    /// Where the predictions came from.
    pub source: &'static str,
    pub calibration: RunCalibration,
    pub files: Vec<PathBuf>,
    pub out: PathBuf,
    pub replay: Option<ReplayInfo>,
}

/// Reads the run in `dir` (its `summary.json` for the window, `sumo-dispatch.sumocfg` for
/// the network, `events.csv`, and `predictions.csv` and `forecast-bins.csv` when
/// present), computes the calibration and writes the report into `out`. Without `predictions.csv` the events' E[T_alloc] are taken as
/// predictions of E[min(T, horizon)]. With `replay`, the reported predictions are
/// those of the online recalibration rerun on the model's values
/// ([`super::replay`]). With `no_warmup`, the window is `[0, end - warmup]`
/// instead of `[warmup, end]`: what a run of that length without warm-up
/// reports (its events and predictions up to then are the same).
pub fn calibrate_dir(
    dir: &Path,
    horizon: f64,
    out: &Path,
    replay_ask: Option<ReplayAsk>,
    no_warmup: bool,
) -> Result<CalibrateReport, CalibrationError> {
    let summary_path = dir.join(crate::rundir::SUMMARY_FILE);
    let text = std::fs::read_to_string(&summary_path).map_err(|source| {
        if source.kind() == std::io::ErrorKind::NotFound {
            CalibrationError::NotARun {
                dir: dir.to_path_buf(),
            }
        } else {
            CalibrationError::Read {
                path: summary_path.clone(),
                source,
            }
        }
    })?;
    let bad = |message: String| CalibrationError::Parse {
        path: summary_path.clone(),
        line: 0,
        message,
    };
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    let st = &summary["settings"];
    let end = st["end"]
        .as_f64()
        .ok_or_else(|| bad("no settings.end".into()))?;
    let warmup = st["warmup"].as_f64().unwrap_or(0.0);
    let strategy = st["strategy"].as_str().unwrap_or("?").to_string();
    // Runs written before the file was renamed have it as replay.sumocfg.
    let mut replay_cfg = dir.join(crate::rundir::REPLAY_FILE);
    let old = dir.join(crate::rundir::OLD_REPLAY_FILE);
    if !replay_cfg.exists() && old.exists() {
        replay_cfg = old;
    }
    let cfg = crate::sumocfg::SumoCfg::read(&replay_cfg).map_err(|e| CalibrationError::Input {
        what: "the run's network (sumo-dispatch.sumocfg)",
        message: crate::text::error_chain(&e),
    })?;
    let net_file = cfg.net_file;
    let net = Network::load_for_taxis(&net_file).map_err(|e| CalibrationError::Input {
        what: "the run's network",
        message: e.to_string(),
    })?;
    let events = crate::events::read_csv(&dir.join(crate::rundir::EVENTS_FILE)).map_err(|e| {
        CalibrationError::Input {
            what: "the run's events",
            message: e.to_string(),
        }
    })?;
    let pred_file = dir.join(PREDICTIONS_FILE);
    let (preds, horizon, source) = if pred_file.exists() {
        let (p, h) = read_predictions(&pred_file)?;
        (p, h, "predictions.csv")
    } else {
        (
            predictions_from_events(&events),
            horizon,
            "events.csv (E[T_alloc] of each recommendation)",
        )
    };
    if preds.is_empty() {
        return Err(CalibrationError::NoPredictions {
            dir: dir.to_path_buf(),
        });
    }
    let (preds, replay_info, source) = match replay_ask {
        None => (preds, None, source),
        Some(ask) => {
            if !pred_file.exists() {
                return Err(bad(format!(
                    "--replay needs the run's {PREDICTIONS_FILE} (a wgc or wgc-paper run)"
                )));
            }
            let run = RunFacts {
                settings: st,
                strategy: &strategy,
                step: cfg.step_length.unwrap_or(1.0),
                end,
            };
            let (replayed, info) = replay_run(ask, &run, &events, &preds, horizon, &bad)?;
            (
                replayed,
                Some(info),
                "predictions.csv, the online recalibration replayed on its model values",
            )
        }
    };
    let bins_file = dir.join(FORECAST_BINS_FILE);
    let bins = if bins_file.exists() {
        Some(read_forecast_bins(&bins_file, &net)?)
    } else {
        None
    };
    let window = if no_warmup {
        Window {
            from: 0.0,
            to: end - warmup,
        }
    } else {
        Window {
            from: warmup,
            to: end,
        }
    };
    let (calibration, outs, _) = RunCalibration::compute(
        &net,
        &events,
        &preds,
        horizon,
        bins.as_ref().map(super::Forecasts::Held),
        window,
    )?;
    let files = write_report(out, &net, &calibration, &outs, &strategy)?;
    Ok(CalibrateReport {
        dir: dir.to_path_buf(),
        strategy,
        window,
        source,
        calibration,
        files,
        out: out.to_path_buf(),
        replay: replay_info,
    })
}

/// What a replay needs of the run beyond its files' rows.
struct RunFacts<'a> {
    /// The summary's `settings` block.
    settings: &'a serde_json::Value,
    /// `wgc` or `wgc-paper`: the prefix of its settings' keys.
    strategy: &'a str,
    step: f64,
    end: f64,
}

/// The run's predictions with the online recalibration rerun as `ask` says
/// ([`super::replay`]), and what the replay did.
fn replay_run(
    ask: ReplayAsk,
    run: &RunFacts,
    events: &[crate::events::Event],
    preds: &[super::Prediction],
    horizon: f64,
    bad: &dyn Fn(String) -> CalibrationError,
) -> Result<(Vec<super::Prediction>, ReplayInfo), CalibrationError> {
    let strategy = run.strategy;
    let setting = |name: &str| -> Result<Option<f64>, CalibrationError> {
        let key = format!("{strategy}.{name}");
        match run.settings["extra"][key.as_str()].as_str() {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<f64>()
                .map(Some)
                .map_err(|_| bad(format!("settings.extra.{key} = {v:?} is not a number"))),
        }
    };
    let period = setting("forecast_period")?.ok_or_else(|| {
        bad(format!(
            "--replay needs settings.extra.{strategy}.forecast_period (a wgc or wgc-paper run)"
        ))
    })?;
    let recalibrated = preds.iter().any(|p| p.model.is_some());
    // A run that recalibrated but does not list the settings was made by a
    // build that had only these values: prior 10.
    let base = if recalibrated {
        Recalibration {
            prior: PRIOR_BEFORE_LISTED,
            ..Recalibration::default()
        }
    } else {
        Recalibration::default()
    };
    let listed = ReplayAsk {
        memory: setting("recalibrate_memory")?,
        bin_width: setting("recalibrate_bin")?,
        piece: setting("recalibrate_piece")?,
        prior: setting("recalibrate_prior")?,
    };
    let own = listed.over(base);
    let settings = ask.over(own);
    settings
        .check()
        .map_err(|(what, value, need)| CalibrationError::ReplaySetting { what, value, need })?;
    // The first forecast is the first step that saw a taxi.
    let first = events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::TaxiIdle { .. }))
        .map(|e| e.time)
        .chain(preds.iter().map(|p| p.at))
        .fold(f64::INFINITY, f64::min);
    let forecasts = forecast_times(first, period, run.step, run.end);
    let matches: Vec<(f64, String)> = events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Match { taxi, .. } => Some((e.time, taxi.clone())),
            _ => None,
        })
        .collect();
    let replayed = replay(preds, &matches, &forecasts, horizon, settings);
    let agreement = (recalibrated && settings == own).then(|| {
        let (worst, off) = agreement(preds, &replayed, REPLAY_TOLERANCE);
        (worst, off, preds.len())
    });
    let info = ReplayInfo {
        settings,
        own,
        recalibrated,
        forecasts: forecasts.len(),
        matches: matches.len(),
        agreement,
    };
    Ok((replayed, info))
}

impl CalibrateReport {
    /// The figures as `calibrate` prints them.
    pub fn to_text(&self) -> String {
        let mut text = String::new();
        let mut wl = |l: String| {
            text.push_str(&l);
            text.push('\n');
        };
        let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.2}"));
        let c = &self.calibration;
        let r = &c.recommendations;
        wl(format!(
            "calibration of {} ({}), window [{}, {}] s, predictions from {}",
            self.dir.display(),
            self.strategy,
            self.window.from,
            self.window.to,
            self.source
        ));
        wl(format!(
            "  recommendations: {} ({} matched before their path began, left out; {} censored before H = {} s)",
            r.n, r.early, r.censored, r.horizon
        ));
        wl(format!(
            "  correlation predicted/realised {} (n = {}, made at least H before the end; a perfectly calibrated prediction with this spread: {}); of the decile means {}",
            f(r.correlation),
            r.correlation_n,
            f(r.correlation_ceiling),
            f(r.decile_correlation)
        ));
        wl(format!(
            "  mean predicted {} s, realised (Kaplan-Meier) {} s, ratio {}",
            f(r.mean_predicted),
            f(r.mean_realised),
            f(r.mean_ratio)
        ));
        wl("  decile   predicted range (s)       n  censored  mean predicted  realised (KM)  ratio".into());
        for (i, d) in r.deciles.iter().enumerate() {
            wl(format!(
                "  {:>6}   {:>8.1} .. {:<8.1}  {:>6}  {:>8}  {:>14.1}  {:>13.1}  {:>5}",
                i + 1,
                d.lo,
                d.hi,
                d.n,
                d.censored,
                d.mean_predicted,
                d.mean_realised,
                f(d.ratio)
            ));
        }
        wl(format!(
            "  deciles with >= {} recommendations within 25% of the prediction: {} of {}",
            super::recommendations::DECILE_MIN,
            r.deciles_within_25pct,
            r.deciles_counted
        ));
        scores_text(&mut wl, r, "  ");
        if let Some(rp) = &self.replay {
            let (s, o) = (&rp.settings, &rp.own);
            let whose = if rp.recalibrated {
                "the run's own"
            } else {
                "the run did not recalibrate; this build's defaults"
            };
            wl(format!(
                "  replayed: memory {} s, bins {} s, pieces {} s, prior {} ({} forecasts, {} matches; {whose}: memory {} s, bins {} s, pieces {} s, prior {})",
                s.memory, s.bin_width, s.piece, s.prior, rp.forecasts, rp.matches,
                o.memory, o.bin_width, o.piece, o.prior
            ));
            if let Some((worst, off, n)) = rp.agreement {
                wl(format!(
                    "  the replay with the run's own settings against the logged values: largest difference {worst:.6} s, {off} of {n} beyond {REPLAY_TOLERANCE} s"
                ));
            }
        }
        if let Some(m) = &c.model {
            wl(format!(
                "  the model before online recalibration: correlation {} (ceiling {}), mean predicted {} s, ratio {}, deciles within 25% {} of {}",
                f(m.correlation),
                f(m.correlation_ceiling),
                f(m.mean_predicted),
                f(m.mean_ratio),
                m.deciles_within_25pct,
                m.deciles_counted
            ));
            scores_text(&mut wl, m, "    ");
        }
        match &c.edges {
            Some(e) => {
                wl(format!(
                    "  edges, {} forecasts: r over edges by minute of the horizon (Q waiting, D idle, A allocations vs matches)",
                    e.forecasts
                ));
                for (m, t) in e.by_horizon.iter().enumerate() {
                    wl(format!(
                        "    minute {m}: Q r {} bias {:+.3}; D r {} bias {:+.3}; A r {} total {:.0} vs {:.0}",
                        f(t.q.correlation),
                        t.q.bias,
                        f(t.d.correlation),
                        t.d.bias,
                        f(t.a.correlation),
                        t.a.forecast_total,
                        t.a.observed_total
                    ));
                }
            }
            None => wl(format!(
                "  edges: not compared (the run has no {FORECAST_BINS_FILE}: run with [run] log_forecast = true)"
            )),
        }
        if let Some(k) = &c.kernel {
            wl(format!(
                "  kernels fitted to SUMO ({} edge-minutes, the minute after each forecast): c min(D, Q): c = {:.3}/s (r {}); c servable D Q / tau: c = {:.3} (r {}); c (D / tau)(1 - exp(-servable Q)): c = {:.3} (r {})",
                k.min.cells,
                k.min.rate,
                f(k.min.correlation),
                k.pass.rate,
                f(k.pass.correlation),
                k.saturating.rate,
                f(k.saturating.correlation)
            ));
        }
        wl(format!("  report in {}:", self.out.display()));
        for p in &self.files {
            wl(format!("    {}", p.display()));
        }
        text
    }
}

/// The correlation bound, the log score and the targets, as `calibrate` prints
/// them.
fn scores_text(wl: &mut impl FnMut(String), r: &super::RecCalibration, indent: &str) {
    let f = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.2}"));
    wl(format!(
        "{indent}correlation bound (docs/validity.md, section 2): s {}, k {}, bound {}, r / bound {} (target {})",
        f(r.spread_s),
        f(r.scatter_k),
        f(r.correlation_bound),
        f(r.correlation_of_bound),
        super::recommendations::BOUND_SHARE
    ));
    let g = |x: Option<f64>| x.map_or("-".into(), |v| format!("{v:.4}"));
    wl(format!(
        "{indent}log score (censored, exponential with the predicted mean): {} nats per prediction; a constant rate ({} /s): {}; gain {}{}",
        g(r.log_score),
        r.constant_rate.map_or("-".into(), |v| format!("{v:.5}")),
        g(r.log_score_constant),
        r.log_score_gain.map_or("-".into(), |v| format!("{v:+.4}")),
        r.log_score_gain_half_width
            .map_or(String::new(), |h| format!(" ± {h:.4} (95 %, by taxi)"))
    ));
    let t = |x: Option<bool>| match x {
        Some(true) => "met",
        Some(false) => "missed",
        None => "-",
    };
    wl(format!(
        "{indent}targets: every decile within 25% {}, r >= {} of the bound {}, log score above the constant's {}",
        t(r.targets.deciles),
        super::recommendations::BOUND_SHARE,
        t(r.targets.correlation),
        t(r.targets.score)
    ));
}
