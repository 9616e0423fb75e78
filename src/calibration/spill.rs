//! A run's calibration log written out as it is made, so that the controller's
//! memory does not grow with the run: WGC logs a record per prediction and, per
//! forecast, its bins (edges x bins x 3 values, 364 KB a forecast on Luxembourg
//! City's 5689 edges), and the instrument needs all of them only at the end.
//!
//! The predictions go straight to `predictions.csv`, row by row as
//! [`super::predictions_csv`] writes them. The forecasts go to a spill file of
//! their own, raw little-endian numbers, read back one forecast at a time by the
//! end-of-run comparison and removed after it.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use wgc_core::calibration::{ForecastBins, ForecastLog, LoggedPrediction};

use super::CalibrationError;

/// The spill file's name in the run's directory while the run lasts.
pub const SPILL_FILE: &str = ".forecast-bins.spill";

/// Where the log is being written.
pub struct LogSpill {
    predictions: BufWriter<File>,
    predictions_path: PathBuf,
    bins: BufWriter<File>,
    bins_path: PathBuf,
    horizon: f64,
    forecasts: usize,
    row: String,
}

impl LogSpill {
    /// Starts `dir/predictions.csv` (its header) and the forecasts' spill file.
    pub fn create(dir: &Path, horizon: f64) -> Result<LogSpill, CalibrationError> {
        let predictions_path = dir.join(crate::rundir::PREDICTIONS_FILE);
        let bins_path = dir.join(SPILL_FILE);
        let open = |path: &Path| {
            File::create(path)
                .map(BufWriter::new)
                .map_err(|source| CalibrationError::Write {
                    path: path.to_path_buf(),
                    source,
                })
        };
        let mut predictions = open(&predictions_path)?;
        let bins = open(&bins_path)?;
        writeln!(predictions, "{}", super::PREDICTIONS_HEADER).map_err(|source| {
            CalibrationError::Write {
                path: predictions_path.clone(),
                source,
            }
        })?;
        Ok(LogSpill {
            predictions,
            predictions_path,
            bins,
            bins_path,
            horizon,
            forecasts: 0,
            row: String::new(),
        })
    }

    /// Appends what was logged since the last call; `taxi_id` names the
    /// controller's taxis by index (empty where it cannot).
    pub fn append<'a>(
        &mut self,
        predictions: &[LoggedPrediction],
        forecasts: &[ForecastBins],
        taxi_id: impl Fn(usize) -> &'a str,
    ) -> Result<(), CalibrationError> {
        for p in predictions {
            self.row.clear();
            super::prediction_row(&mut self.row, p, taxi_id(p.taxi), self.horizon);
            self.predictions
                .write_all(self.row.as_bytes())
                .map_err(|source| CalibrationError::Write {
                    path: self.predictions_path.clone(),
                    source,
                })?;
        }
        for f in forecasts {
            write_bins(&mut self.bins, f).map_err(|source| CalibrationError::Write {
                path: self.bins_path.clone(),
                source,
            })?;
            self.forecasts += 1;
        }
        Ok(())
    }

    /// Flushes both files: `predictions.csv` is complete, and the forecasts can be
    /// read back.
    pub fn finish(self) -> Result<SpilledForecasts, CalibrationError> {
        let LogSpill {
            mut predictions,
            predictions_path,
            mut bins,
            bins_path,
            forecasts,
            ..
        } = self;
        predictions
            .flush()
            .map_err(|source| CalibrationError::Write {
                path: predictions_path,
                source,
            })?;
        bins.flush().map_err(|source| CalibrationError::Write {
            path: bins_path.clone(),
            source,
        })?;
        Ok(SpilledForecasts {
            path: bins_path,
            count: forecasts,
        })
    }
}

/// The forecasts a run spilled, to be read back in order.
#[derive(Debug)]
pub struct SpilledForecasts {
    path: PathBuf,
    count: usize,
}

impl SpilledForecasts {
    pub fn len(&self) -> usize {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Calls `f` with each forecast in the order they were made, one in memory at a
    /// time.
    pub fn each(&self, mut f: impl FnMut(&ForecastBins)) -> Result<(), CalibrationError> {
        let read_err = |source| CalibrationError::Read {
            path: self.path.clone(),
            source,
        };
        let mut r = BufReader::new(File::open(&self.path).map_err(read_err)?);
        for _ in 0..self.count {
            let bins = read_bins(&mut r).map_err(read_err)?;
            f(&bins);
        }
        Ok(())
    }

    /// Removes the spill file.
    pub fn remove(self) -> Result<(), CalibrationError> {
        std::fs::remove_file(&self.path).map_err(|source| CalibrationError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

/// A run's forecasts, held in memory (read from `forecast-bins.csv`, or the
/// service's log) or spilled to disk; `layout` gives their edges, bins and
/// servable shares either way.
#[derive(Clone, Copy)]
pub enum Forecasts<'a> {
    Held(&'a ForecastLog),
    Spilled {
        layout: &'a ForecastLog,
        file: &'a SpilledForecasts,
    },
}

impl Forecasts<'_> {
    pub fn layout(&self) -> &ForecastLog {
        match self {
            Forecasts::Held(l) | Forecasts::Spilled { layout: l, .. } => l,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Forecasts::Held(l) => l.forecasts.len(),
            Forecasts::Spilled { file, .. } => file.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Calls `f` with each forecast in order.
    pub fn each(&self, mut f: impl FnMut(&ForecastBins)) -> Result<(), CalibrationError> {
        match self {
            Forecasts::Held(l) => {
                l.forecasts.iter().for_each(f);
                Ok(())
            }
            Forecasts::Spilled { file, .. } => file.each(&mut f),
        }
    }
}

fn write_f32s(w: &mut impl Write, xs: &[f32]) -> std::io::Result<()> {
    w.write_all(&(xs.len() as u64).to_le_bytes())?;
    for x in xs {
        w.write_all(&x.to_le_bytes())?;
    }
    Ok(())
}

fn write_bins(w: &mut impl Write, f: &ForecastBins) -> std::io::Result<()> {
    w.write_all(&f.t0.to_le_bytes())?;
    for xs in [&f.q, &f.d, &f.a, &f.tau] {
        write_f32s(w, xs)?;
    }
    Ok(())
}

fn read_u64(r: &mut impl Read) -> std::io::Result<u64> {
    let mut b = [0u8; 8];
    r.read_exact(&mut b)?;
    Ok(u64::from_le_bytes(b))
}

fn read_f32s(r: &mut impl Read) -> std::io::Result<Vec<f32>> {
    let n = read_u64(r)?;
    // The file is this run's own; a length past what is left means it was cut.
    let n = usize::try_from(n).map_err(|_| std::io::ErrorKind::InvalidData)?;
    let mut bytes = vec![0u8; n.checked_mul(4).ok_or(std::io::ErrorKind::InvalidData)?];
    r.read_exact(&mut bytes)?;
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

fn read_bins(r: &mut impl Read) -> std::io::Result<ForecastBins> {
    let t0 = f64::from_bits(read_u64(r)?);
    Ok(ForecastBins {
        t0,
        q: read_f32s(r)?,
        d: read_f32s(r)?,
        a: read_f32s(r)?,
        tau: read_f32s(r)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bins(t0: f64, k: f32) -> ForecastBins {
        ForecastBins {
            t0,
            q: vec![k, 0.5, f32::NAN],
            d: vec![1.0, k * 2.0, 3.0],
            a: vec![0.0, 0.25, k],
            tau: vec![12.5, f32::NAN],
        }
    }

    #[test]
    fn spilled_predictions_and_forecasts_read_back_as_logged() {
        let dir = tempfile::tempdir().unwrap();
        let mut spill = LogSpill::create(dir.path(), 300.0).unwrap();
        let p = |taxi, at: f64| LoggedPrediction {
            at,
            start: at + 1.0 / 3.0,
            taxi,
            predicted: 42.123_456,
            model: (taxi == 1).then_some(40.0),
            optimised: 41.0,
        };
        let ids = vec!["taxi0".to_string(), "taxi1".to_string()];
        let id = |i: usize| ids[i].as_str();
        spill.append(&[p(0, 1.0)], &[bins(0.0, 1.5)], id).unwrap();
        spill
            .append(&[p(1, 2.0), p(0, 3.0)], &[bins(15.0, -2.0)], id)
            .unwrap();
        let file = spill.finish().unwrap();
        assert_eq!(file.len(), 2);
        // Row for row what the in-memory writer gives.
        let whole = wgc_core::calibration::CalibrationLog {
            horizon: 300.0,
            predictions: vec![p(0, 1.0), p(1, 2.0), p(0, 3.0)],
            forecasts: ForecastLog::new(3, 60.0, 1),
        };
        let text = std::fs::read_to_string(dir.path().join("predictions.csv")).unwrap();
        assert_eq!(text, super::super::predictions_csv(&whole, &ids));
        let mut back = Vec::new();
        file.each(|f| back.push(f.clone())).unwrap();
        assert_eq!(back.len(), 2);
        for (got, want) in back.iter().zip([bins(0.0, 1.5), bins(15.0, -2.0)]) {
            assert_eq!(got.t0, want.t0);
            // Bit for bit, NaN included.
            for (g, w) in [
                (&got.q, &want.q),
                (&got.d, &want.d),
                (&got.a, &want.a),
                (&got.tau, &want.tau),
            ] {
                let bits = |v: &Vec<f32>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(g), bits(w));
            }
        }
        file.remove().unwrap();
        assert!(!dir.path().join(SPILL_FILE).exists());
    }

    #[test]
    fn the_calibration_of_spilled_forecasts_is_that_of_held_ones() {
        use crate::events::{Event, EventKind};
        use crate::metrics::Window;
        use wgc_core::net::Network;
        let net = Network::grid(2, 100.0, 10.0, false).unwrap();
        let ne = net.num_edges();
        let (e0, e1) = (net.edges()[0].id.clone(), net.edges()[1].id.clone());
        let ev = |time, kind| Event { time, kind };
        let request = |p: &str, e: &str| EventKind::Request {
            person: p.into(),
            edge: e.into(),
            dest: e.into(),
            patience: 100.0,
        };
        let idle = |e: &str, secs| EventKind::IdleOnEdge {
            edge: e.into(),
            idle: secs,
            still: 0.0,
        };
        let matched = |p: &str, e: &str| EventKind::Match {
            taxi: "t".into(),
            reservation: String::new(),
            person: p.into(),
            edge: e.into(),
            odometer: 0.0,
        };
        let events = vec![
            ev(0.0, request("p0", &e0)),
            ev(20.0, request("p1", &e1)),
            ev(59.5, matched("p0", &e0)),
            ev(60.0, idle(&e0, 60.0)),
            ev(90.0, matched("p1", &e1)),
            ev(120.0, idle(&e1, 45.0)),
            ev(180.0, idle(&e0, 30.0)),
        ];
        let mut log = ForecastLog::new(ne, 60.0, 2);
        for (i, t0) in [0.0, 30.0, 60.0, 90.0].into_iter().enumerate() {
            let k = i as f32;
            let cells = |x: f32| (0..2 * ne).map(|c| x * (c % 3) as f32).collect();
            log.forecasts.push(ForecastBins {
                t0,
                q: cells(0.3 + k),
                d: cells(0.5 * k),
                a: cells(0.1),
                tau: (0..ne).map(|e| 8.0 + e as f32 + k).collect(),
            });
        }
        let window = Window::whole(180.0);
        let compute = |f| {
            super::super::RunCalibration::compute(&net, &events, &[], 300.0, Some(f), window)
                .unwrap()
                .0
        };
        let held = compute(Forecasts::Held(&log));
        let seen = held.edges.as_ref().map(|e| e.forecasts);
        assert!(seen >= Some(2), "{seen:?} forecasts compared");
        assert!(held.kernel.is_some_and(|k| k.min.cells > 0));
        let dir = tempfile::tempdir().unwrap();
        let mut spill = LogSpill::create(dir.path(), 300.0).unwrap();
        spill.append(&[], &log.forecasts[..1], |_| "").unwrap();
        spill.append(&[], &log.forecasts[1..], |_| "").unwrap();
        let file = spill.finish().unwrap();
        let layout = ForecastLog {
            forecasts: Vec::new(),
            ..log.clone()
        };
        let spilled = compute(Forecasts::Spilled {
            layout: &layout,
            file: &file,
        });
        assert_eq!(spilled, held);
        assert_eq!(
            spilled.edges.unwrap().per_edge,
            held.edges.unwrap().per_edge
        );
    }

    #[test]
    fn a_cut_spill_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let mut spill = LogSpill::create(dir.path(), 300.0).unwrap();
        spill.append(&[], &[bins(0.0, 1.0)], |_| "").unwrap();
        let file = spill.finish().unwrap();
        let path = dir.path().join(SPILL_FILE);
        let len = std::fs::metadata(&path).unwrap().len();
        let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(len - 3).unwrap();
        let err = file.each(|_| ()).unwrap_err();
        assert!(err.to_string().contains(SPILL_FILE), "{err}");
    }
}
