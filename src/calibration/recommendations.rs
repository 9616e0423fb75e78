//! Each recommendation's predicted time to match against the time it then took.
//!
//! A prediction is WGC's E[min(T, H)] for the taxi from the moment its recommended
//! path starts, given that it is still idle then; T is the time to its next match
//! and H the calibration horizon (a prediction of plain E[T] is taken as is,
//! clamped to H). What happened is min(R, H) with R from the path's start to the
//! taxi's next match, right-censored when the run ended first. A taxi matched
//! before its path began (on the edges it had already committed to) never tested
//! the prediction: it is counted (`early`) and left out.
//!
//! The censored treatment: per decile of the prediction, the Kaplan-Meier estimate
//! of the realised survival and its restricted mean to H, against the mean
//! prediction; overall, the same ratio. The correlation needs each pair whole, so it
//! uses the recommendations made at least H before the run's end (every one of them
//! has min(R, H) observed, matched or not): conditioning on the match instead would
//! keep only the short spells of the last H seconds.

use std::collections::HashMap;

use serde::Serialize;

use super::survival::{KaplanMeier, Spell};
use crate::events::{Event, EventKind};
use crate::metrics::Window;

/// One logged prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// When the recommendation was made.
    pub at: f64,
    /// When its path starts (the prediction's time zero), `>= at`.
    pub start: f64,
    /// SUMO's taxi id.
    pub taxi: String,
    /// Predicted E[min(T, horizon)] from `start`, seconds, as reported.
    pub predicted: f64,
    /// The model's own prediction where `predicted` was recalibrated online.
    pub model: Option<f64>,
}

/// A prediction with what happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Outcome {
    pub at: f64,
    pub start: f64,
    /// The prediction, clamped to the horizon.
    pub predicted: f64,
    /// min(R, H) as watched; `matched` says whether a match ended it.
    pub realised: f64,
    pub matched: bool,
    /// min(R, H) is known: matched within H, or watched for all of H.
    pub known: bool,
    /// Made at least H before the end (used for the correlation).
    pub full: bool,
}

/// One decile of the predictions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Decile {
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
    /// Spells censored before H (the run ended).
    pub censored: usize,
    pub mean_predicted: f64,
    /// Kaplan-Meier restricted mean of min(R, H).
    pub mean_realised: f64,
    /// `mean_realised / mean_predicted`.
    pub ratio: Option<f64>,
}

/// The per-recommendation calibration of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecCalibration {
    /// H, seconds.
    pub horizon: f64,
    pub n: usize,
    /// Spells censored before H.
    pub censored: usize,
    /// Recommendations left out: matched before their path started.
    pub early: usize,
    /// Pearson's r of predicted and realised over the `full` ones, and how many.
    pub correlation: Option<f64>,
    pub correlation_n: usize,
    /// The r a perfectly calibrated prediction with the same spread would reach on
    /// the same spells, `sd(predicted) / sd(realised)` (if E[realised | predicted] =
    /// predicted, the covariance is the prediction's variance): times to match are
    /// so random (near exponential) that r stays well below 1 even then.
    pub correlation_ceiling: Option<f64>,
    /// Pearson's r of the deciles' mean prediction and Kaplan-Meier mean.
    pub decile_correlation: Option<f64>,
    pub mean_predicted: Option<f64>,
    /// Kaplan-Meier restricted mean of min(R, H) over all.
    pub mean_realised: Option<f64>,
    pub mean_ratio: Option<f64>,
    pub deciles: Vec<Decile>,
    /// Deciles with at least [`DECILE_MIN`] recommendations whose ratio lies within
    /// 25% of one, of those with at least that many.
    pub deciles_within_25pct: usize,
    pub deciles_counted: usize,
}

/// Deciles with fewer recommendations do not count towards the target.
pub const DECILE_MIN: usize = 50;

/// Matches each prediction to its taxi's next match after it was made. Predictions
/// whose path starts outside `window` are left out, and so are those matched before
/// their path started (their count is returned too); the run ended at `window.to`.
pub fn outcomes(
    predictions: &[Prediction],
    events: &[Event],
    window: Window,
    horizon: f64,
) -> (Vec<Outcome>, usize) {
    let mut matches: HashMap<&str, Vec<f64>> = HashMap::new();
    for ev in events {
        if let EventKind::Match { taxi, .. } = &ev.kind {
            if ev.time <= window.to {
                matches.entry(taxi.as_str()).or_default().push(ev.time);
            }
        }
    }
    for v in matches.values_mut() {
        v.sort_by(f64::total_cmp);
    }
    let end = window.to;
    let mut early = 0;
    let mut out = Vec::new();
    for p in predictions
        .iter()
        .filter(|p| window.contains(p.start) && p.predicted.is_finite())
    {
        let next = matches.get(p.taxi.as_str()).and_then(|ts| {
            let k = ts.partition_point(|&t| t < p.at);
            ts.get(k).copied()
        });
        let watched = end - p.start;
        let (realised, matched) = match next {
            Some(t) if t < p.start => {
                early += 1;
                continue;
            }
            Some(t) if t - p.start <= horizon => (t - p.start, true),
            Some(_) => (horizon, false),
            None => (watched.min(horizon), false),
        };
        out.push(Outcome {
            at: p.at,
            start: p.start,
            predicted: p.predicted.clamp(0.0, horizon),
            realised,
            matched,
            known: matched || watched >= horizon,
            full: p.start + horizon <= end,
        });
    }
    (out, early)
}

pub(crate) fn pearson(xy: &[(f64, f64)]) -> Option<f64> {
    let n = xy.len();
    if n < 3 {
        return None;
    }
    let mx = xy.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = xy.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in xy {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx).powi(2);
        syy += (y - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

fn km_mean(outs: &[&Outcome], horizon: f64) -> f64 {
    let spells: Vec<Spell> = outs
        .iter()
        .map(|o| Spell {
            time: o.realised,
            event: o.matched,
        })
        .collect();
    KaplanMeier::estimate(&spells).restricted_mean(horizon)
}

/// The calibration figures of a set of outcomes (`early`: how many were left out
/// as matched before their path started).
pub fn calibrate(outs: &[Outcome], early: usize, horizon: f64) -> RecCalibration {
    let mut sorted: Vec<&Outcome> = outs.iter().collect();
    sorted.sort_by(|a, b| a.predicted.total_cmp(&b.predicted));
    let n = sorted.len();
    let mut deciles = Vec::new();
    for d in 0..10 {
        let (lo, hi) = (d * n / 10, (d + 1) * n / 10);
        if hi <= lo {
            continue;
        }
        let part = &sorted[lo..hi];
        let mean_predicted = part.iter().map(|o| o.predicted).sum::<f64>() / part.len() as f64;
        let mean_realised = km_mean(part, horizon);
        deciles.push(Decile {
            lo: part[0].predicted,
            hi: part[part.len() - 1].predicted,
            n: part.len(),
            censored: part.iter().filter(|o| !o.known).count(),
            mean_predicted,
            mean_realised,
            ratio: (mean_predicted > 0.0).then(|| mean_realised / mean_predicted),
        });
    }
    let full: Vec<(f64, f64)> = outs
        .iter()
        .filter(|o| o.full)
        .map(|o| (o.predicted, o.realised))
        .collect();
    let mean_predicted = (n > 0).then(|| outs.iter().map(|o| o.predicted).sum::<f64>() / n as f64);
    let mean_realised = (n > 0).then(|| km_mean(&sorted, horizon));
    let counted: Vec<&Decile> = deciles.iter().filter(|d| d.n >= DECILE_MIN).collect();
    let sd = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let m = v.iter().sum::<f64>() / v.len().max(1) as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len().max(1) as f64).sqrt()
    };
    let (sp, sr) = (
        sd(&mut full.iter().map(|p| p.0)),
        sd(&mut full.iter().map(|p| p.1)),
    );
    let dec: Vec<(f64, f64)> = deciles
        .iter()
        .map(|d| (d.mean_predicted, d.mean_realised))
        .collect();
    RecCalibration {
        horizon,
        n,
        censored: outs.iter().filter(|o| !o.known).count(),
        early,
        correlation: pearson(&full),
        correlation_n: full.len(),
        correlation_ceiling: (full.len() >= 3 && sr > 0.0).then(|| sp / sr),
        decile_correlation: pearson(&dec),
        mean_ratio: match (mean_predicted, mean_realised) {
            (Some(p), Some(r)) if p > 0.0 => Some(r / p),
            _ => None,
        },
        mean_predicted,
        mean_realised,
        deciles_within_25pct: counted
            .iter()
            .filter(|d| d.ratio.is_some_and(|r| (r - 1.0).abs() <= 0.25))
            .count(),
        deciles_counted: counted.len(),
        deciles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(t: f64, taxi: &str) -> Event {
        Event {
            time: t,
            kind: EventKind::Match {
                taxi: taxi.into(),
                reservation: String::new(),
                person: String::new(),
                edge: String::new(),
                odometer: 0.0,
            },
        }
    }
    fn p(at: f64, start: f64, taxi: &str, predicted: f64) -> Prediction {
        Prediction {
            at,
            start,
            taxi: taxi.into(),
            predicted,
            model: None,
        }
    }

    #[test]
    fn outcomes_find_the_next_match_and_censor_at_the_end() {
        let events = [m(50.0, "a"), m(120.0, "a"), m(5.0, "b"), m(400.0, "c")];
        let preds = [
            p(10.0, 12.0, "a", 30.0),   // matched at 50: 38 s
            p(60.0, 62.0, "a", 30.0),   // matched at 120: 58 s
            p(0.0, 8.0, "b", 30.0),     // matched at 5, before its path: left out
            p(100.0, 100.0, "c", 30.0), // matched at 400 > 100 + H: censored at H
            p(250.0, 250.0, "d", 30.0), // never: watched 50 s, run ends at 300
        ];
        let (out, early) = outcomes(&preds, &events, Window::whole(300.0), 200.0);
        let r: Vec<(f64, bool, bool)> = out
            .iter()
            .map(|o| (o.realised, o.matched, o.known))
            .collect();
        assert_eq!(
            r,
            vec![
                (38.0, true, true),
                (58.0, true, true),
                (200.0, false, true),
                (50.0, false, false)
            ]
        );
        assert_eq!(early, 1);
        assert!(!out[3].full && out[0].full);
    }

    #[test]
    fn a_perfect_model_has_ratio_one_and_r_one() {
        // Realised equal to predicted, 100 recommendations spread over [10, 100].
        let mut events = Vec::new();
        let mut preds = Vec::new();
        for i in 0..100 {
            let taxi = format!("t{i}");
            let pred = 10.0 + 0.9 * i as f64;
            preds.push(p(0.0, 0.0, &taxi, pred));
            events.push(m(pred, &taxi));
        }
        let (out, early) = outcomes(&preds, &events, Window::whole(1000.0), 300.0);
        let c = calibrate(&out, early, 300.0);
        assert_eq!(c.n, 100);
        assert!((c.correlation.unwrap() - 1.0).abs() < 1e-12);
        assert!((c.correlation_ceiling.unwrap() - 1.0).abs() < 1e-12);
        assert!((c.decile_correlation.unwrap() - 1.0).abs() < 1e-12);
        assert!((c.mean_ratio.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(c.deciles.len(), 10);
        for d in &c.deciles {
            assert!((d.ratio.unwrap() - 1.0).abs() < 1e-12);
        }
        // Deciles of 10 do not count towards the target.
        assert_eq!(c.deciles_counted, 0);
    }

    #[test]
    fn censored_spells_raise_the_realised_mean_as_kaplan_meier_says() {
        // Half matched at 10 s, half never matched in a run that ends 100 s after
        // they start: E[min(T, 300)] is at least 0.5 * 10 + 0.5 * 100 = 55 and KM,
        // holding S = 0.5 past 100, gives 0.5 * 10 + 0.5 * 300 = 155.
        let mut events = Vec::new();
        let mut preds = Vec::new();
        for i in 0..60 {
            let taxi = format!("t{i}");
            preds.push(p(0.0, 0.0, &taxi, 20.0));
            if i % 2 == 0 {
                events.push(m(10.0, &taxi));
            }
        }
        let (out, early) = outcomes(&preds, &events, Window::whole(100.0), 300.0);
        let c = calibrate(&out, early, 300.0);
        assert_eq!(c.censored, 30);
        assert!((c.mean_realised.unwrap() - 155.0).abs() < 1e-9);
        assert!((c.mean_ratio.unwrap() - 155.0 / 20.0).abs() < 1e-9);
        // None was watched for H: no correlation.
        assert_eq!(c.correlation_n, 0);
        assert_eq!(c.correlation, None);
    }
}
