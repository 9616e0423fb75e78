//! What WGC says of each path besides the path: its prediction of E[min(T, H)],
//! recalibrated online when asked, and the record of every prediction and
//! forecast the calibration instrument reads.

use crate::calibration::online::OnlineCalibrator;
use crate::calibration::{
    CalibrationLog, ForecastBins, ForecastLog, LoggedPrediction, BIN, DEFAULT_HORIZON,
};
use crate::forecast::{Forecast, Model};
use crate::net::{EdgeIdx, Network};
use crate::path::{evaluate_path, Candidates, HazardTable, PathParams, Tail};
use crate::scenario::WgcParams;
use crate::strategy::TaxiIdx;

/// A prediction as WGC reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// E[min(T, H)] as reported: recalibrated online, or the model's own.
    pub reported: f64,
    /// The model's own E[min(T, H)].
    pub model: f64,
}

pub(super) struct Predictions {
    log: CalibrationLog,
    /// How a prediction of E[min(T, H)] is evaluated (the mean-hazard tail to H).
    params: PathParams,
    /// With `recalibrate`: maps the model's predictions to what the run's
    /// resolved ones came to (the value logged and shown).
    online: Option<OnlineCalibrator>,
}

impl Predictions {
    /// `servable`: per edge, the share of its passengers a passing taxi can stop
    /// for, as the forecast's model has it.
    pub fn new(params: &WgcParams, net: &Network, servable: Vec<f64>) -> Predictions {
        Predictions {
            log: CalibrationLog {
                horizon: DEFAULT_HORIZON,
                predictions: Vec::new(),
                forecasts: ForecastLog {
                    servable,
                    ..ForecastLog::new(
                        net.num_edges(),
                        BIN,
                        // Whole bins only: a part-bin would sum fewer steps'
                        // allocations than SUMO's minute it is held against.
                        ((params.horizon / BIN).floor() as usize).max(1),
                    )
                },
            },
            params: PathParams {
                epsilon: 1e-6,
                tail: Tail::MeanHazard,
                candidates: Candidates::FullLength,
                horizon: Some(DEFAULT_HORIZON),
                coverage: 0.0,
            },
            online: params
                .recalibrate
                .then(|| OnlineCalibrator::with(DEFAULT_HORIZON, params.recalibration())),
        }
    }

    pub fn log(&self) -> &CalibrationLog {
        &self.log
    }

    pub fn online(&self) -> Option<&OnlineCalibrator> {
        self.online.as_ref()
    }

    pub fn restore_online(&mut self, state: OnlineCalibrator) {
        if self.online.is_some() {
            self.online = Some(state);
        }
    }

    /// The online recalibration's clock: a forecast at `now`.
    pub fn advance(&mut self, now: f64) {
        if let Some(c) = &mut self.online {
            c.advance(now);
        }
    }

    pub fn matched(&mut self, taxi: TaxiIdx, now: f64) {
        if let Some(c) = &mut self.online {
            c.matched(taxi.ix(), now);
        }
    }

    /// The prediction for `taxi` driving `edges` from forecast step `step` (the
    /// table as the search saw it), made at `made` for a path that starts at `at`;
    /// logged with the quantity the search minimised.
    #[allow(clippy::too_many_arguments)]
    pub fn predict(
        &mut self,
        table: &HazardTable,
        step: usize,
        edges: &[EdgeIdx],
        taxi: TaxiIdx,
        at: f64,
        made: f64,
        optimised: f64,
    ) -> Predicted {
        let (_, model) = evaluate_path(table, &self.params, step, edges);
        let reported = match &mut self.online {
            Some(c) => c.predict(taxi.ix(), model, at, made),
            None => model,
        };
        self.log.predictions.push(LoggedPrediction {
            at: made,
            start: at,
            taxi: taxi.ix(),
            predicted: reported,
            model: self.online.is_some().then_some(model),
            optimised,
        });
        Predicted { reported, model }
    }

    /// How the forecasts are binned in the log: edges, bins, bin width.
    pub fn bins_layout(&self) -> BinsLayout {
        let f = &self.log.forecasts;
        BinsLayout {
            ne: f.ne,
            bins: f.bins,
            bin: f.bin,
        }
    }

    /// Keeps the latest `predictions` predictions and `forecasts` forecasts of
    /// the log; returns how many predictions were dropped.
    pub fn trim(&mut self, predictions: usize, forecasts: usize) -> usize {
        let p = &mut self.log.predictions;
        let drop = p.len().saturating_sub(predictions);
        p.drain(..drop);
        let f = &mut self.log.forecasts.forecasts;
        f.drain(..f.len().saturating_sub(forecasts));
        drop
    }

    /// Takes every prediction and forecast logged so far out of the log (its
    /// horizon and layout stay).
    pub fn drain(&mut self) -> (Vec<LoggedPrediction>, Vec<ForecastBins>) {
        (
            std::mem::take(&mut self.log.predictions),
            std::mem::take(&mut self.log.forecasts.forecasts),
        )
    }

    /// Adds one forecast's bins to the log.
    pub fn push_forecast(&mut self, bins: ForecastBins) {
        self.log.forecasts.forecasts.push(bins);
    }
}

/// How the log bins a forecast.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BinsLayout {
    pub ne: usize,
    pub bins: usize,
    pub bin: f64,
}

/// The forecast as the instrument compares it with SUMO: per edge and bin of
/// the horizon, the mean waiting passengers and idle drivers the table holds
/// (claims included) and the allocations they make.
pub(super) fn forecast_bins(
    layout: BinsLayout,
    table: &HazardTable,
    fc: &Forecast,
    model: &Model,
    t0: f64,
) -> ForecastBins {
    let BinsLayout { ne, bins, bin } = layout;
    let t = table;
    // Where no claim changed a cell, its allocation is the integration's.
    let dt = t.dt();
    let mu = model.mu;
    let mut f = ForecastBins {
        t0,
        q: vec![0.0; bins * ne],
        d: vec![0.0; bins * ne],
        a: vec![0.0; bins * ne],
        tau: model.tau.iter().map(|&x| x as f32).collect(),
    };
    // The bin of each state within the log's bins, and each bin's state count.
    let bin_of: Vec<usize> = (0..=t.steps())
        .map(|k| (k as f64 * dt / bin).floor() as usize)
        .take_while(|&b| b < bins)
        .collect();
    let mut count = vec![0u32; bins];
    for &b in &bin_of {
        count[b] += 1;
    }
    // Edge by edge, as the table is laid out; each bin's f32 sums in the
    // order of its states.
    for e in 0..ne {
        let edge = EdgeIdx(e as u32);
        let mut k = 0;
        while k < bin_of.len() {
            let b = bin_of[k];
            let (mut sq, mut sd, mut sa) = (0.0f32, 0.0f32, 0.0f32);
            while k < bin_of.len() && bin_of[k] == b {
                let (q, d) = (t.passengers(edge, k), t.drivers(edge, k));
                sq += q as f32;
                sd += d as f32;
                let a = match fc.matched_in_step(k, edge) {
                    Some(a) if !t.claimed(edge, k) => {
                        debug_assert_eq!(a.to_bits(), t.step_allocation(edge, d, q, mu).to_bits());
                        a
                    }
                    _ => t.step_allocation(edge, d, q, mu),
                };
                sa += a as f32;
                k += 1;
            }
            let c = count[b].max(1) as f32;
            f.q[b * ne + e] = sq / c;
            f.d[b * ne + e] = sd / c;
            f.a[b * ne + e] = sa;
        }
    }
    f
}
