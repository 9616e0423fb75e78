//! The instrument: WGC's forecast held against what SUMO did.
//!
//! - [`recommendations`]: each recommendation's predicted time to match against
//!   the realised one, censored spells treated by Kaplan-Meier ([`survival`]),
//!   by decile of the prediction (a reliability diagram), with correlation and
//!   mean ratio.
//! - [`edges`]: the forecast's Q_e, D_e and allocations per edge and minute of its
//!   horizon against SUMO's waiting passengers, idle taxis and matches; errors by
//!   minute of the horizon and per edge; a matching kernel fitted to SUMO.
//!
//! A WGC run logs what it needs ([`CalibrationLog`]: every prediction, every
//! forecast binned per edge and minute); SUMO's side is in the events (requests,
//! matches, and the `idle_edge` rows of idle taxi-seconds per edge).
//! [`RunCalibration::compute`] is a pure function of those. The files
//! (`predictions.csv`, `forecast-bins.csv`) let `wgc-sumo calibrate` redo it on a
//! finished run; [`write_report`] writes the tables and pictures.

pub mod edges;
pub mod recommendations;
pub mod replay;
mod rundir;
pub mod spill;
pub mod survival;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use edges::{
    compare, fit_kernels, EdgeCalibration, EdgeCompare, KernelCells, KernelFits, ObservedEdges,
};
pub use recommendations::{calibrate, outcomes, Outcome, Prediction, RecCalibration};
pub use rundir::{calibrate_dir, CalibrateReport, ReplayAsk, ReplayInfo, REPLAY_TOLERANCE};
pub use spill::{Forecasts, LogSpill, SpilledForecasts};
use wgc_core::calibration::{
    CalibrationLog, ForecastBins, ForecastLog, LoggedPrediction, BIN, DEFAULT_HORIZON,
};

use crate::events::Event;
use crate::metrics::Window;
use crate::plot::{EdgeMap, LineChart, MapLayer, Series};
use wgc_core::net::{EdgeIdx, Network};

/// The `calibration` block of a WGC run's `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunCalibration {
    /// The predictions as reported (recalibrated online where the run did so).
    pub recommendations: RecCalibration,
    /// The model's own predictions, where the reported ones were recalibrated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<RecCalibration>,
    /// The forecast per edge and minute against SUMO (when forecasts were logged).
    pub edges: Option<EdgeCalibration>,
    /// Matching kernels fitted to SUMO's matches, idle taxis and queues.
    pub kernel: Option<KernelFits>,
}

impl RunCalibration {
    /// The calibration over `window` (the run ended at `window.to`).
    pub fn compute(
        net: &Network,
        events: &[Event],
        predictions: &[Prediction],
        horizon: f64,
        forecasts: Option<Forecasts<'_>>,
        window: Window,
    ) -> Result<(RunCalibration, Vec<Outcome>, Option<ObservedEdges>), CalibrationError> {
        let (outs, early) = outcomes(predictions, events, window, horizon);
        let recs = calibrate(&outs, early, horizon);
        let model = predictions.iter().any(|p| p.model.is_some()).then(|| {
            let raw: Vec<Prediction> = predictions
                .iter()
                .map(|p| Prediction {
                    predicted: p.model.unwrap_or(p.predicted),
                    ..p.clone()
                })
                .collect();
            let (outs, early) = outcomes(&raw, events, window, horizon);
            calibrate(&outs, early, horizon)
        });
        let obs = Some(ObservedEdges::new(net, events)).filter(ObservedEdges::has_idle);
        // One pass over the forecasts (they may be read back from disk).
        let (edges, kernel) = match (forecasts, &obs) {
            (Some(f), Some(o)) if !f.is_empty() => {
                let tau: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
                let mut cmp = EdgeCompare::new(f.layout(), o, window);
                let mut kern = KernelCells::new(f.layout(), o, tau, window);
                f.each(|bins| {
                    cmp.add(bins, o);
                    kern.add(bins, o);
                })?;
                (Some(cmp.finish()), Some(kern.finish()))
            }
            _ => (None, None),
        };
        Ok((
            RunCalibration {
                recommendations: recs,
                model,
                edges,
                kernel,
            },
            outs,
            obs,
        ))
    }
}

/// Reading or writing the instrument's files failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("cannot read {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}, line {line}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("cannot read {what}: {message}")]
    Input { what: &'static str, message: String },
    #[error("the replay's {what} = {value} must be {need}")]
    ReplaySetting {
        what: &'static str,
        value: f64,
        need: &'static str,
    },
    #[error("{} is not a run directory: it has no summary.json (give the directory a run wrote, its `--out`)", dir.display())]
    NotARun { dir: PathBuf },
    #[error("{} has no predictions: calibrate needs a run of a strategy that predicts (wgc, wgc-paper)", dir.display())]
    NoPredictions { dir: PathBuf },
}

fn read(path: &Path) -> Result<String, CalibrationError> {
    std::fs::read_to_string(path).map_err(|source| CalibrationError::Read {
        path: path.to_path_buf(),
        source,
    })
}

fn write(path: &Path, text: &str) -> Result<(), CalibrationError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| CalibrationError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, text).map_err(|source| CalibrationError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Rows of a headed CSV file as fields; checks that its header is one of
/// `headers` (the first is the current layout, named in the error).
fn rows(path: &Path, headers: &[&str]) -> Result<Vec<(usize, Vec<String>)>, CalibrationError> {
    let text = read(path)?;
    let mut lines = text.lines().enumerate();
    let first = lines.next().map(|(_, h)| h.trim_end());
    if !headers.iter().any(|h| Some(*h) == first) {
        return Err(CalibrationError::Parse {
            path: path.to_path_buf(),
            line: 1,
            message: format!("expected the header {:?}", headers[0]),
        });
    }
    Ok(lines
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| (i + 1, l.split(',').map(str::to_string).collect()))
        .collect())
}

fn field<T: std::str::FromStr>(
    path: &Path,
    line: usize,
    f: &[String],
    k: usize,
    what: &str,
) -> Result<T, CalibrationError> {
    f.get(k)
        .and_then(|x| x.parse().ok())
        .ok_or_else(|| CalibrationError::Parse {
            path: path.to_path_buf(),
            line,
            message: format!("{what} missing or not a number"),
        })
}

/// Before online recalibration (read still): no `model` column.
const PREDICTIONS_HEADER_V1: &str = "at,start,taxi,predicted,optimised,horizon";
const PREDICTIONS_HEADER: &str = "at,start,taxi,predicted,optimised,horizon,model";

/// `predictions.csv`: one row per recommendation (taxi ids from `taxi_ids`);
/// `model` is empty where the prediction was not recalibrated.
pub fn predictions_csv(log: &CalibrationLog, taxi_ids: &[String]) -> String {
    let mut s = format!("{PREDICTIONS_HEADER}\n");
    for p in &log.predictions {
        let id = taxi_ids.get(p.taxi).map_or("", String::as_str);
        prediction_row(&mut s, p, id, log.horizon);
    }
    s
}

/// One row of `predictions.csv`, its newline included.
fn prediction_row(s: &mut String, p: &LoggedPrediction, id: &str, horizon: f64) {
    // `start` and `model` in full (the shortest text that reads back the same
    // number): `calibrate --replay` reruns the recalibration on them.
    let _ = write!(
        s,
        "{:.2},{},{},{:.3},{:.3},{},",
        p.at, p.start, id, p.predicted, p.optimised, horizon
    );
    if let Some(m) = p.model {
        let _ = write!(s, "{m}");
    }
    s.push('\n');
}

/// Reads `predictions.csv` (either layout): the predictions and their horizon.
pub fn read_predictions(path: &Path) -> Result<(Vec<Prediction>, f64), CalibrationError> {
    let mut horizon = DEFAULT_HORIZON;
    let mut out = Vec::new();
    for (line, f) in rows(path, &[PREDICTIONS_HEADER, PREDICTIONS_HEADER_V1])? {
        horizon = field(path, line, &f, 5, "horizon")?;
        let model = match f.get(6).map(|x| x.trim()) {
            None | Some("") => None,
            Some(_) => Some(field(path, line, &f, 6, "model")?),
        };
        out.push(Prediction {
            at: field(path, line, &f, 0, "at")?,
            start: field(path, line, &f, 1, "start")?,
            taxi: f.get(2).cloned().unwrap_or_default(),
            predicted: field(path, line, &f, 3, "predicted")?,
            model,
        });
    }
    Ok((out, horizon))
}

/// Predictions from the events alone (a run without `predictions.csv`): each
/// recommendation's logged E[T_alloc], its path taken to start when it was made.
pub fn predictions_from_events(events: &[Event]) -> Vec<Prediction> {
    events
        .iter()
        .filter_map(|e| match &e.kind {
            crate::events::EventKind::Recommendation {
                taxi,
                expected_alloc: Some(x),
                ..
            } => Some(Prediction {
                at: e.time,
                start: e.time,
                taxi: taxi.clone(),
                predicted: *x,
                model: None,
            }),
            _ => None,
        })
        .collect()
}

const BINS_HEADER: &str = "t0,bin_seconds,bin,edge,q,d,a,tau,servable";

/// `forecast-bins.csv`: every forecast's per-edge bins, cells with anything in them.
pub fn forecast_bins_csv(net: &Network, log: &ForecastLog) -> String {
    let mut s = forecast_bins_header();
    for f in &log.forecasts {
        forecast_bins_rows(&mut s, net, log, f);
    }
    s
}

/// The header line of `forecast-bins.csv`.
pub fn forecast_bins_header() -> String {
    format!("{BINS_HEADER}\n")
}

/// The rows of `forecast-bins.csv` for forecast `f`, laid out as `layout`.
pub fn forecast_bins_rows(s: &mut String, net: &Network, layout: &ForecastLog, f: &ForecastBins) {
    for b in 0..layout.bins {
        for e in 0..layout.ne {
            let k = b * layout.ne + e;
            let (q, d, a) = (f.q[k], f.d[k], f.a[k]);
            // Bin 0 of every edge carries its travel time, even when empty.
            if q > 1e-4 || d > 1e-4 || a > 1e-4 || b == 0 {
                let tau = f.tau.get(e).copied().unwrap_or(f32::NAN);
                let _ = writeln!(
                    s,
                    "{},{},{b},{},{q:.4},{d:.4},{a:.4},{tau:.3},{:.4}",
                    f.t0,
                    layout.bin,
                    net.edges()[e].id,
                    layout.servable.get(e).copied().unwrap_or(1.0)
                );
            }
        }
    }
}

pub fn read_forecast_bins(path: &Path, net: &Network) -> Result<ForecastLog, CalibrationError> {
    let ne = net.num_edges();
    let mut log = ForecastLog::new(ne, BIN, 0);
    let mut cells: Vec<(f64, usize, usize, [f32; 4])> = Vec::new();
    for (line, f) in rows(path, &[BINS_HEADER])? {
        log.bin = field(path, line, &f, 1, "bin_seconds")?;
        let b: usize = field(path, line, &f, 2, "bin")?;
        let id = f.get(3).map_or("", String::as_str);
        let e = net.edge_by_id(id).map_err(|_| CalibrationError::Parse {
            path: path.to_path_buf(),
            line,
            message: format!("edge {id:?} is not in the network"),
        })?;
        cells.push((
            field(path, line, &f, 0, "t0")?,
            b,
            e.ix(),
            [
                field(path, line, &f, 4, "q")?,
                field(path, line, &f, 5, "d")?,
                field(path, line, &f, 6, "a")?,
                field(path, line, &f, 7, "tau")?,
            ],
        ));
        if b == 0 {
            log.servable[e.ix()] = field(path, line, &f, 8, "servable")?;
        }
        log.bins = log.bins.max(b + 1);
    }
    let size = log.bins * ne;
    for (t0, b, e, [q, d, a, tau]) in cells {
        if log.forecasts.last().map_or(true, |f| f.t0 != t0) {
            log.forecasts.push(ForecastBins {
                t0,
                q: vec![0.0; size],
                d: vec![0.0; size],
                a: vec![0.0; size],
                tau: vec![f32::NAN; ne],
            });
        }
        if let Some(f) = log.forecasts.last_mut() {
            let k = b * ne + e;
            (f.q[k], f.d[k], f.a[k]) = (q, d, a);
            if b == 0 {
                f.tau[e] = tau;
            }
        }
    }
    Ok(log)
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:.4}"))
}

/// Writes the report into `dir`: `recommendations.csv`, `reliability.csv` and
/// `.svg`, and with edge data `horizon.csv` and `.svg`, `edges.csv`, `map.svg`,
/// and `calibration.json`. Returns the files written.
pub fn write_report(
    dir: &Path,
    net: &Network,
    cal: &RunCalibration,
    outs: &[Outcome],
    title: &str,
) -> Result<Vec<PathBuf>, CalibrationError> {
    let mut files = Vec::new();
    let mut put = |name: &str, text: String| -> Result<(), CalibrationError> {
        let p = dir.join(name);
        write(&p, &text)?;
        files.push(p);
        Ok(())
    };
    let mut s = String::from("at,start,predicted,realised,matched,known,full\n");
    for o in outs {
        let _ = writeln!(
            s,
            "{:.2},{:.2},{:.3},{:.3},{},{},{}",
            o.at, o.start, o.predicted, o.realised, o.matched, o.known, o.full
        );
    }
    put("recommendations.csv", s)?;
    let r = &cal.recommendations;
    let mut s = String::from("decile,lo,hi,n,censored,mean_predicted,mean_realised_km,ratio\n");
    for (i, d) in r.deciles.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{:.3},{:.3},{},{},{:.3},{:.3},{}",
            i + 1,
            d.lo,
            d.hi,
            d.n,
            d.censored,
            d.mean_predicted,
            d.mean_realised,
            opt(d.ratio)
        );
    }
    put("reliability.csv", s)?;
    let mut chart = LineChart::new(
        &format!(
            "Reliability: {title} (H = {} s, r = {}, realised/predicted = {})",
            r.horizon,
            r.correlation.map_or("-".into(), |x| format!("{x:.2}")),
            r.mean_ratio.map_or("-".into(), |x| format!("{x:.2}"))
        ),
        "predicted E[min(T, H)] (s), decile mean",
        "realised, Kaplan-Meier mean (s)",
    );
    chart.markers = true;
    let pts: Vec<(f64, f64)> = r
        .deciles
        .iter()
        .map(|d| (d.mean_predicted, d.mean_realised))
        .collect();
    let top = pts.iter().map(|p| p.0.max(p.1)).fold(1.0f64, f64::max);
    chart.series.push(Series::new("deciles", pts));
    let mut diag = Series::new("realised = predicted", vec![(0.0, 0.0), (top, top)]);
    diag.dashed = true;
    chart.series.push(diag);
    put("reliability.svg", chart.to_svg())?;
    if let Some(e) = &cal.edges {
        let mut s = String::from(
            "minute,cells,q_mae,q_bias,q_r,d_mae,d_bias,d_r,a_mae,a_bias,a_r,a_forecast,a_observed\n",
        );
        for (m, t) in e.by_horizon.iter().enumerate() {
            let _ = writeln!(
                s,
                "{m},{},{:.4},{:.4},{},{:.4},{:.4},{},{:.4},{:.4},{},{:.2},{:.2}",
                t.q.cells,
                t.q.mae,
                t.q.bias,
                opt(t.q.correlation),
                t.d.mae,
                t.d.bias,
                opt(t.d.correlation),
                t.a.mae,
                t.a.bias,
                opt(t.a.correlation),
                t.a.forecast_total,
                t.a.observed_total
            );
        }
        put("horizon.csv", s)?;
        let mut chart = LineChart::new(
            &format!("Forecast against SUMO by minute of the horizon: {title}"),
            "minute of the forecast's horizon",
            "correlation over edges",
        );
        chart.markers = true;
        for (name, get) in [
            ("waiting passengers Q", 0usize),
            ("idle drivers D", 1),
            ("allocations A", 2),
        ] {
            let pts = e
                .by_horizon
                .iter()
                .enumerate()
                .filter_map(|(m, t)| {
                    let a = [t.q, t.d, t.a][get];
                    a.correlation.map(|r| (m as f64, r))
                })
                .collect();
            chart.series.push(Series::new(name, pts));
        }
        put("horizon.svg", chart.to_svg())?;
        let mut s = String::from(
            "edge,q_forecast_s,q_observed_s,d_forecast_s,d_observed_s,a_forecast,a_observed\n",
        );
        for (i, t) in e.per_edge.iter().enumerate() {
            let _ = writeln!(
                s,
                "{},{:.2},{:.2},{:.2},{:.2},{:.3},{:.0}",
                net.edge(EdgeIdx(i as u32)).id,
                t.q_forecast,
                t.q_observed,
                t.d_forecast,
                t.d_observed,
                t.a_forecast,
                t.a_observed
            );
        }
        put("edges.csv", s)?;
        let n = e.forecasts.max(1) as f64;
        let mut map = EdgeMap::new(
            net,
            &format!(
                "Where the forecast is wrong ({title}; per forecast, summed over its horizon)"
            ),
        );
        for (name, unit, f) in [
            (
                "|allocations forecast - matches|",
                "matches per edge",
                (|t: &edges::EdgeTotals| (t.a_forecast - t.a_observed).abs())
                    as fn(&edges::EdgeTotals) -> f64,
            ),
            (
                "|Q forecast - observed| (passenger-s)",
                "passenger-seconds per edge",
                |t| (t.q_forecast - t.q_observed).abs(),
            ),
            (
                "|D forecast - observed| (taxi-s)",
                "taxi-seconds per edge",
                |t| (t.d_forecast - t.d_observed).abs(),
            ),
        ] {
            map.layers.push(MapLayer {
                title: name.into(),
                unit: unit.into(),
                values: e.per_edge.iter().map(|t| f(t) / n).collect(),
            });
        }
        put("map.svg", map.to_svg())?;
    }
    let json = serde_json::to_string_pretty(cal).unwrap_or_default();
    put("calibration.json", json + "\n")?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgc_core::calibration::LoggedPrediction;

    /// `predictions.csv` as written today (with the model's column, empty where
    /// not recalibrated) and as written before it, both read back.
    #[test]
    fn predictions_read_in_both_layouts() {
        let dir = tempfile::tempdir().unwrap();
        let log = CalibrationLog {
            horizon: 300.0,
            predictions: vec![
                LoggedPrediction {
                    at: 10.0,
                    start: 12.0,
                    taxi: 0,
                    predicted: 40.0,
                    model: Some(18.5),
                    optimised: 17.0,
                },
                LoggedPrediction {
                    at: 20.0,
                    start: 20.0,
                    taxi: 1,
                    predicted: 55.0,
                    model: None,
                    optimised: 50.0,
                },
            ],
            forecasts: ForecastLog::default(),
        };
        let now = dir.path().join("now.csv");
        std::fs::write(
            &now,
            predictions_csv(&log, &["taxi0".into(), "taxi1".into()]),
        )
        .unwrap();
        let (p, h) = read_predictions(&now).unwrap();
        assert_eq!(h, 300.0);
        assert_eq!(
            p.iter()
                .map(|x| (x.taxi.as_str(), x.predicted, x.model))
                .collect::<Vec<_>>(),
            [("taxi0", 40.0, Some(18.5)), ("taxi1", 55.0, None)]
        );
        let old = dir.path().join("old.csv");
        std::fs::write(
            &old,
            format!("{PREDICTIONS_HEADER_V1}\n10.00,12.00,taxi0,40.000,17.000,300\n"),
        )
        .unwrap();
        let (p, _) = read_predictions(&old).unwrap();
        assert_eq!((p[0].predicted, p[0].model), (40.0, None));
        let bad = dir.path().join("bad.csv");
        std::fs::write(&bad, "at,start\n1,2\n").unwrap();
        let e = read_predictions(&bad).unwrap_err().to_string();
        assert!(
            e.contains("bad.csv") && e.contains(PREDICTIONS_HEADER),
            "{e}"
        );
    }
}
