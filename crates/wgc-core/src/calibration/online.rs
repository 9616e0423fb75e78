//! Online recalibration of WGC's predictions from the run's own outcomes.
//!
//! The model's E[min(T, H)] ranks paths well but is optimistic where it predicts a
//! quick match (docs/validity.md, section 3): the forecast loses track of the other
//! idle drivers within minutes. What a driver or operator is shown should still be
//! right on average, so each new prediction is mapped through what the run has
//! seen so far. Paths are still chosen by the model alone; only the reported
//! prediction changes.
//!
//! The raw predictions are binned ([`BIN_WIDTH`]). Each bin estimates the hazard
//! of a match as a function of the time since the path's start, constant on
//! pieces of [`PIECE`] seconds: matches over time at risk, the way a survival
//! analysis treats right-censored spells. Predictions still open count with the
//! time they have been watched, so early in a run the quick matches do not pass
//! for the whole story (a mean of the outcomes resolved so far would). The bin's
//! prediction is the restricted mean of min(T, H) under that hazard, with a prior
//! of [`PRIOR`] pseudo-predictions that behave as the model says (a constant
//! hazard whose restricted mean is the raw value). Counts fade with a time
//! constant (`memory`) so the map follows the run from its start-up into the
//! steady state.
//!
//! A prediction is resolved when its taxi is matched (at the time since its start;
//! a match before the start never tested it and is dropped) or when H has passed
//! since its start. Sans-I/O: the strategy tells it the matches and the time.

use serde::{Deserialize, Serialize};

/// One prediction waiting for its outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Open {
    start: f64,
    bin: usize,
    /// Watched up to this time (its exposure is counted to here).
    seen: f64,
}

/// How the calibrator bins, pieces and smooths; [`Recalibration::default`] is
/// what `wgc` runs with. Other values are for `calibrate --replay`, which reruns
/// the calibrator on a finished run's predictions (paths do not depend on it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recalibration {
    /// Counts fade by e every this many seconds (infinite: never).
    pub memory: f64,
    /// Raw predictions are binned this wide (seconds).
    pub bin_width: f64,
    /// The hazard is constant on pieces this long of the time since a path's start.
    pub piece: f64,
    /// Pseudo-predictions per bin that behave as the model says.
    pub prior: f64,
}

impl Default for Recalibration {
    fn default() -> Self {
        Recalibration {
            memory: DEFAULT_MEMORY,
            bin_width: BIN_WIDTH,
            piece: PIECE,
            prior: PRIOR,
        }
    }
}

impl Recalibration {
    /// Every setting in range, or the first that is not: (its name, its value,
    /// what it must be).
    pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
        if self.memory.is_nan() || self.memory <= 0.0 {
            return Err(("memory", self.memory, "positive"));
        }
        // Finer than a second would only cost memory (bins x pieces cells).
        for (what, v) in [("bin width", self.bin_width), ("piece", self.piece)] {
            if !(v.is_finite() && v >= 1.0) {
                return Err((what, v, "finite and at least 1 s"));
            }
        }
        if !(self.prior.is_finite() && self.prior >= 0.0) {
            return Err(("prior", self.prior, "finite and at least 0"));
        }
        Ok(())
    }
}

/// Serialisable, so that a service can keep it across restarts: the counts and
/// the open predictions are the state; the cache of estimates is not written and
/// is marked stale on reading, so the first use recomputes it. (Read back bit
/// for bit from JSON with serde_json's `float_roundtrip`.)
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OnlineCalibrator {
    horizon: f64,
    pieces: usize,
    /// Infinite means never; JSON has no infinity, so it is written as a string.
    #[serde(with = "maybe_infinite")]
    memory: f64,
    bin_width: f64,
    piece: f64,
    /// Per bin and piece: time at risk (s) and matches, faded.
    exposure: Vec<f64>,
    events: Vec<f64>,
    /// Per taxi (by index), its predictions not yet resolved.
    open: Vec<Vec<Open>>,
    /// When the counts were last faded.
    faded_at: f64,
    /// The prior's pseudo-predictions per bin and piece: time at risk and matches
    /// (a constant hazard whose restricted mean is the bin's centre).
    prior_exposure: Vec<f64>,
    prior_events: Vec<f64>,
    /// Each bin's estimate, recomputed on first use after the counts changed:
    /// the predictions of one forecast come in a burst with nothing resolved
    /// between them.
    #[serde(skip)]
    estimates: std::cell::RefCell<Vec<f64>>,
    #[serde(skip, default = "stale")]
    stale: std::cell::Cell<bool>,
    resolved: usize,
    dropped: usize,
}

/// Equal states, the cache of estimates aside (it follows from the rest).
impl PartialEq for OnlineCalibrator {
    fn eq(&self, o: &Self) -> bool {
        self.same_settings(o)
            && self.exposure == o.exposure
            && self.events == o.events
            && self.open == o.open
            && self.faded_at == o.faded_at
            && self.resolved == o.resolved
            && self.dropped == o.dropped
    }
}

/// Raw predictions are binned this wide (seconds).
pub const BIN_WIDTH: f64 = 10.0;
/// The hazard is constant on pieces this long of the time since a path's start.
pub const PIECE: f64 = 30.0;
/// Pseudo-predictions that behave as the model says, in every bin. 3 rather than
/// 10: replayed over 40 runs (`scripts/recalibration-grid`), more runs had every
/// decile within 25 % on grid10 and on the held-out rand and Ingolstadt alike
/// (docs/validity.md, section 2).
pub const PRIOR: f64 = 3.0;
/// Counts fade by e every this many seconds (`recalibrate_memory`).
pub const DEFAULT_MEMORY: f64 = 600.0;

impl OnlineCalibrator {
    /// A calibrator for predictions of E[min(T, `horizon`)], fading its counts with
    /// time constant `memory` seconds (infinite: never).
    pub fn new(horizon: f64, memory: f64) -> Self {
        Self::with(
            horizon,
            Recalibration {
                memory,
                ..Recalibration::default()
            },
        )
    }

    /// A calibrator for predictions of E[min(T, `horizon`)] with settings `r`,
    /// which should pass [`Recalibration::check`].
    pub fn with(horizon: f64, r: Recalibration) -> Self {
        let bins = ((horizon / r.bin_width).ceil() as usize).max(1);
        let pieces = ((horizon / r.piece).ceil() as usize).max(1);
        let (mut prior_exposure, mut prior_events) = (Vec::new(), Vec::new());
        for b in 0..bins {
            let h = constant_hazard(centre(b, r.bin_width, horizon), horizon);
            for j in 0..pieces {
                let (lo, hi) = piece(j, r.piece, horizon);
                // `prior` reach the piece with survival exp(-h lo).
                let reach = r.prior * (-h * lo).exp();
                let (matched, at_risk) = over_piece(h, hi - lo, reach);
                prior_exposure.push(at_risk);
                prior_events.push(matched);
            }
        }
        OnlineCalibrator {
            horizon,
            pieces,
            memory: r.memory,
            bin_width: r.bin_width,
            piece: r.piece,
            exposure: vec![0.0; bins * pieces],
            events: vec![0.0; bins * pieces],
            open: Vec::new(),
            faded_at: 0.0,
            prior_exposure,
            prior_events,
            estimates: std::cell::RefCell::new(vec![0.0; bins]),
            stale: std::cell::Cell::new(true),
            resolved: 0,
            dropped: 0,
        }
    }

    /// Whether `other` was made with the same horizon and settings (a state
    /// kept from a run with other settings does not fit this one).
    pub fn same_settings(&self, other: &OnlineCalibrator) -> bool {
        self.horizon == other.horizon
            && self.pieces == other.pieces
            && (self.memory == other.memory)
            && self.bin_width == other.bin_width
            && self.piece == other.piece
            && self.prior_exposure == other.prior_exposure
            && self.prior_events == other.prior_events
    }

    fn centre(&self, b: usize) -> f64 {
        centre(b, self.bin_width, self.horizon)
    }

    fn bins(&self) -> usize {
        self.exposure.len() / self.pieces
    }

    fn bin_of(&self, raw: f64) -> usize {
        let b = (raw.max(0.0) / self.bin_width).floor();
        (b as usize).min(self.bins() - 1)
    }

    /// Counts the time at risk of a prediction started at `start` over the
    /// absolute times [from, to), clipped to its horizon.
    fn expose(&mut self, bin: usize, start: f64, from: f64, to: f64) {
        let (a, b) = ((from - start).max(0.0), (to - start).min(self.horizon));
        if b <= a {
            return;
        }
        for j in 0..self.pieces {
            let (lo, hi) = piece(j, self.piece, self.horizon);
            let overlap = b.min(hi) - a.max(lo);
            if overlap > 0.0 {
                self.exposure[bin * self.pieces + j] += overlap;
                self.stale.set(true);
            }
        }
    }

    /// Fades every count to `now`.
    fn fade(&mut self, now: f64) {
        if self.memory.is_finite() && now > self.faded_at {
            let f = (-(now - self.faded_at) / self.memory).exp();
            self.exposure.iter_mut().for_each(|x| *x *= f);
            self.events.iter_mut().for_each(|x| *x *= f);
            self.stale.set(true);
        }
        self.faded_at = self.faded_at.max(now);
    }

    /// The reported prediction for a raw one (clamped to [0, H]): linear between
    /// the estimates at the bins' centres, towards (H, H) past the last and
    /// shifted as the first below it, so that a bin does not flatten the
    /// differences inside it and without outcomes the raw value comes back.
    pub fn calibrated(&self, raw: f64) -> f64 {
        let raw = raw.clamp(0.0, self.horizon);
        let last = self.bins() - 1;
        let x = raw / self.bin_width - 0.5;
        if x < 0.0 {
            // Below the first centre, the first bin's shift: a line through (0, 0)
            // would report a fraction of it for the quickest predictions.
            return (raw + self.bin_estimate(0) - self.centre(0)).max(0.0);
        }
        let (lo, hi) = if x.floor() as usize >= last {
            let c = self.centre(last);
            ((c, self.bin_estimate(last)), (self.horizon, self.horizon))
        } else {
            let b = x.floor() as usize;
            (
                (self.centre(b), self.bin_estimate(b)),
                (self.centre(b + 1), self.bin_estimate(b + 1)),
            )
        };
        if hi.0 <= lo.0 {
            return lo.1;
        }
        let w = ((raw - lo.0) / (hi.0 - lo.0)).clamp(0.0, 1.0);
        (1.0 - w) * lo.1 + w * hi.1
    }

    /// Bin `b`'s restricted mean of min(T, H) under its piecewise hazard, the
    /// prior's pseudo-predictions included.
    fn bin_estimate(&self, b: usize) -> f64 {
        if self.stale.replace(false) {
            let mut est = self.estimates.borrow_mut();
            // Empty after deserialising: the cache is not written.
            est.resize(self.bins(), 0.0);
            for (i, v) in est.iter_mut().enumerate() {
                *v = self.restricted_mean(i);
            }
        }
        self.estimates.borrow()[b]
    }

    fn restricted_mean(&self, b: usize) -> f64 {
        let (mut survival, mut mean) = (1.0, 0.0);
        for j in 0..self.pieces {
            let (lo, hi) = piece(j, self.piece, self.horizon);
            let k = b * self.pieces + j;
            let e = self.exposure[k] + self.prior_exposure[k];
            let n = self.events[k] + self.prior_events[k];
            let (matched, at_risk) = over_piece(if e > 0.0 { n / e } else { 0.0 }, hi - lo, 1.0);
            mean += survival * at_risk;
            survival *= 1.0 - matched;
        }
        mean
    }

    /// Records a raw prediction for `taxi` whose path starts at `start`, made at
    /// `now`; returns the reported value ([`Self::calibrated`]).
    pub fn predict(&mut self, taxi: usize, raw: f64, start: f64, now: f64) -> f64 {
        let reported = self.calibrated(raw);
        if self.open.len() <= taxi {
            self.open.resize(taxi + 1, Vec::new());
        }
        let bin = self.bin_of(raw.clamp(0.0, self.horizon));
        self.open[taxi].push(Open {
            start,
            bin,
            seen: now.max(start),
        });
        reported
    }

    /// `taxi` was matched at `now`: every open prediction of it is resolved.
    pub fn matched(&mut self, taxi: usize, now: f64) {
        // Faded first whatever the taxi: when counts fade must not depend on how
        // taxis are numbered (`calibrate --replay` numbers them its own way).
        self.fade(now);
        if taxi >= self.open.len() {
            return;
        }
        // Taken out and put back, so its buffer is kept.
        let mut list = std::mem::take(&mut self.open[taxi]);
        for o in list.drain(..) {
            if now < o.start {
                self.dropped += 1;
                continue;
            }
            self.expose(o.bin, o.start, o.seen, now);
            let since = now - o.start;
            if since < self.horizon {
                let j = ((since / self.piece) as usize).min(self.pieces - 1);
                self.events[o.bin * self.pieces + j] += 1.0;
                self.stale.set(true);
            }
            self.resolved += 1;
        }
        self.open[taxi] = list;
    }

    /// Counts the time the open predictions were watched up to `now`, and
    /// resolves those whose horizon has passed unmatched.
    pub fn advance(&mut self, now: f64) {
        self.fade(now);
        let h = self.horizon;
        for t in 0..self.open.len() {
            let mut list = std::mem::take(&mut self.open[t]);
            list.retain_mut(|o| {
                if now > o.seen {
                    self.expose(o.bin, o.start, o.seen, now);
                    o.seen = now;
                }
                let expired = now - o.start >= h;
                if expired {
                    self.resolved += 1;
                }
                !expired
            });
            self.open[t] = list;
        }
    }

    /// Predictions resolved so far.
    pub fn resolved(&self) -> usize {
        self.resolved
    }

    /// Predictions dropped because their taxi was matched before their path began.
    pub fn dropped(&self) -> usize {
        self.dropped
    }
}

/// A freshly read calibrator recomputes its estimates on first use.
fn stale() -> std::cell::Cell<bool> {
    std::cell::Cell::new(true)
}

/// An `f64` that may be infinite, as a number or as the string `"inf"`.
mod maybe_infinite {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            Repr::Number(*x).serialize(s)
        } else if *x > 0.0 {
            Repr::Text("inf".into()).serialize(s)
        } else {
            Repr::Text(x.to_string()).serialize(s)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(x) => Ok(x),
            Repr::Text(t) => t
                .parse::<f64>()
                .map_err(|_| serde::de::Error::custom(format!("not a number: {t:?}"))),
        }
    }
}

/// The span [lo, hi) of piece `j` (each `width` long) of the time since a path's
/// start.
fn piece(j: usize, width: f64, horizon: f64) -> (f64, f64) {
    let lo = j as f64 * width;
    (lo, (lo + width).min(horizon))
}

/// The centre of bin `b` (each `width` wide) of the raw predictions.
fn centre(b: usize, width: f64, horizon: f64) -> f64 {
    ((b as f64 + 0.5) * width).min(horizon)
}

/// Under a constant hazard `h` over a piece `w` long, for `n` predictions there at
/// its start: the expected matches within the piece, and their time at risk there.
fn over_piece(h: f64, w: f64, n: f64) -> (f64, f64) {
    if h > 0.0 {
        let p = -(-h * w).exp_m1();
        (n * p, n * p / h)
    } else {
        (0.0, n * w)
    }
}

/// The constant hazard h whose restricted mean (1 - e^(-h H)) / h is `mean`
/// (0 for mean >= H), kept within 1e-9 to 1e3 per second. Newton's method on
/// ln g(e^v) = ln(mean / H), g(u) = (1 - e^(-u)) / u and u = h H = e^v, which is
/// nearly linear in v, inside a bracket it falls back to bisecting: 2 to 6
/// steps of 4 exponentials and logarithms where bisection took 120, and the log score
/// calls it once per prediction.
pub fn constant_hazard(mean: f64, horizon: f64) -> f64 {
    const LEAST: f64 = 1e-9;
    const MOST: f64 = 1e3;
    if mean >= horizon {
        return 0.0;
    }
    if mean <= 0.0 {
        return MOST;
    }
    let target = (mean / horizon).ln();
    // ln g(e^v) - target, falling as v grows.
    let excess = |v: f64| (-(-v.exp()).exp_m1()).ln() - v - target;
    let (mut lo, mut hi) = ((LEAST * horizon).ln(), (MOST * horizon).ln());
    if excess(lo) <= 0.0 {
        return LEAST;
    }
    if excess(hi) >= 0.0 {
        return MOST;
    }
    // g is 1 - u/2 near 0 and 1/u far out: start from the one that fits.
    let m = mean / horizon;
    let start = if m < 0.5 { 1.0 / m } else { 2.0 * (1.0 - m) };
    let mut v = start.ln().clamp(lo, hi);
    for _ in 0..100 {
        let f = excess(v);
        if f > 0.0 {
            lo = v;
        } else if f < 0.0 {
            hi = v;
        } else {
            break;
        }
        let u = v.exp();
        // d/dv ln g(e^v) = u / (e^u - 1) - 1, in (-1, 0).
        let slope = u / u.exp_m1() - 1.0;
        let mut next = v - f / slope;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        // Near the root a step is rounding noise: 1e-13 of v is far below what
        // a score needs, and a stricter mark would bisect on through that noise.
        let done = (next - v).abs() <= 1e-13 * v.abs().max(1.0);
        v = next;
        if done {
            break;
        }
    }
    v.exp() / horizon
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn the_constant_hazard_has_the_asked_restricted_mean() {
        for mean in [1.0, 20.0, 150.0, 299.0] {
            let h = constant_hazard(mean, 300.0);
            assert!(close(-(-h * 300.0).exp_m1() / h, mean, 1e-6), "{mean}");
        }
        assert_eq!(constant_hazard(300.0, 300.0), 0.0);
    }

    /// The bisection it replaced, to its precision, over the whole range.
    #[test]
    fn the_constant_hazard_agrees_with_bisection() {
        let bisect = |mean: f64, horizon: f64| {
            let restricted = |h: f64| -(-h * horizon).exp_m1() / h;
            let (mut lo, mut hi) = (1e-9f64.ln(), 1e3f64.ln());
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if restricted(mid.exp()) > mean {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (0.5 * (lo + hi)).exp()
        };
        for horizon in [60.0, 300.0, 900.0] {
            for i in 0..2000 {
                let mean = horizon * (i as f64 + 0.5) / 2000.0;
                let (a, b) = (constant_hazard(mean, horizon), bisect(mean, horizon));
                assert!(
                    (a - b).abs() <= 1e-12 * b,
                    "{mean} of {horizon}: {a} against {b}"
                );
            }
            for mean in [1e-12, 1e-6, 0.01, horizon * (1.0 - 1e-12)] {
                let (a, b) = (constant_hazard(mean, horizon), bisect(mean, horizon));
                assert!(
                    (a - b).abs() <= 1e-9 * b,
                    "{mean} of {horizon}: {a} against {b}"
                );
            }
        }
        assert_eq!(constant_hazard(-1.0, 300.0), 1e3);
    }

    #[test]
    fn settings_out_of_range_are_named() {
        let ok = Recalibration::default();
        assert_eq!(ok.check(), Ok(()));
        assert_eq!(
            OnlineCalibrator::with(300.0, ok),
            OnlineCalibrator::new(300.0, DEFAULT_MEMORY)
        );
        let bad = |r: Recalibration| r.check().unwrap_err().0;
        assert_eq!(bad(Recalibration { memory: 0.0, ..ok }), "memory");
        assert_eq!(
            bad(Recalibration {
                bin_width: f64::NAN,
                ..ok
            }),
            "bin width"
        );
        assert_eq!(bad(Recalibration { piece: -1.0, ..ok }), "piece");
        assert_eq!(bad(Recalibration { piece: 1e-9, ..ok }), "piece");
        assert_eq!(
            bad(Recalibration {
                bin_width: f64::INFINITY,
                ..ok
            }),
            "bin width"
        );
        assert_eq!(bad(Recalibration { prior: -1.0, ..ok }), "prior");
        assert_eq!(
            Recalibration {
                prior: 0.0,
                memory: f64::INFINITY,
                ..ok
            }
            .check(),
            Ok(())
        );
    }

    /// Wider bins pool predictions: a bin 60 s wide moves a 45 s prediction with
    /// the outcomes of 5 s ones, a 10 s one does not.
    #[test]
    fn the_bin_width_decides_which_predictions_pool() {
        let r = |bin_width| Recalibration {
            bin_width,
            memory: f64::INFINITY,
            ..Recalibration::default()
        };
        for (width, moved) in [(10.0, false), (60.0, true)] {
            let mut c = OnlineCalibrator::with(300.0, r(width));
            for taxi in 0..1000 {
                c.predict(taxi, 5.0, 0.0, 0.0);
            }
            for taxi in 0..1000 {
                c.matched(taxi, 65.0);
            }
            let got = c.calibrated(45.0);
            assert_eq!((got - 45.0).abs() > 5.0, moved, "width {width}: {got}");
        }
    }

    /// How taxis are numbered does not matter: a match of a taxi with no
    /// prediction fades the counts the same whether or not its number is known.
    #[test]
    fn taxi_numbering_does_not_change_a_value() {
        let mut a = OnlineCalibrator::new(300.0, 600.0);
        let mut b = OnlineCalibrator::new(300.0, 600.0);
        for (c, base) in [(&mut a, 0), (&mut b, 10)] {
            c.predict(base, 12.0, 0.0, 0.0);
            c.predict(base + 1, 14.0, 0.0, 0.0);
            c.matched(base, 20.0);
            // Taxi 5 never asked: unknown to a, an empty slot of b.
            c.matched(5, 200.0);
            c.predict(base, 12.0, 200.0, 200.0);
        }
        for raw in [3.0, 12.0, 14.0, 100.0] {
            assert_eq!(
                a.calibrated(raw).to_bits(),
                b.calibrated(raw).to_bits(),
                "{raw}"
            );
        }
    }

    #[test]
    fn without_outcomes_the_raw_value_stands() {
        let c = OnlineCalibrator::new(300.0, f64::INFINITY);
        for raw in [3.0, 42.0, 250.0] {
            assert!(close(c.calibrated(raw), raw, 1e-6), "{raw}");
        }
        // Clamped to the horizon, as the instrument clamps predictions.
        assert!(close(c.calibrated(900.0), 300.0, 1e-9));
    }

    /// Many predictions of 5 s whose taxis all match 65 s after the start: the
    /// bin's hazard is 0 before 60 s and 1/5 s^-1 in [60, 90), so the reported
    /// value nears 65 s, far from the model's 5 s.
    #[test]
    fn outcomes_overrule_the_model_as_they_accumulate() {
        let mut c = OnlineCalibrator::new(300.0, f64::INFINITY);
        for taxi in 0..1000 {
            c.predict(taxi, 5.0, 0.0, 0.0);
        }
        for taxi in 0..1000 {
            c.matched(taxi, 65.0);
        }
        assert_eq!(c.resolved(), 1000);
        let got = c.calibrated(5.0);
        assert!(got > 55.0 && got < 70.0, "{got}");
        // Another bin is untouched.
        assert!(close(c.calibrated(55.0), 55.0, 1e-6));
    }

    /// Early in a run only the quick matches have come in; the open predictions'
    /// watched time keeps them from dragging the estimate down. Half the taxis
    /// match at 10 s, the other half are still idle at 100 s: the hazard in the
    /// first piece is 500 matches over 500 x 10 + 500 x 30 s of risk, none after
    /// up to 100 s.
    #[test]
    fn open_predictions_count_with_the_time_they_were_watched() {
        let mut c = OnlineCalibrator::new(300.0, f64::INFINITY);
        for taxi in 0..1000 {
            c.predict(taxi, 55.0, 0.0, 0.0);
        }
        for taxi in 0..500 {
            c.matched(taxi, 10.0);
        }
        c.advance(100.0);
        // A mean of the resolved outcomes alone would say 10 s; with the watched
        // time, 47% are still idle at 30 s and none match in [30, 100) s, so the
        // value is above the model's 55 s (past 100 s only the prior speaks).
        let got = c.calibrated(55.0);
        assert!(got > 70.0, "{got}");
        assert_eq!(c.resolved(), 500);
        c.advance(300.0);
        assert_eq!(c.resolved(), 1000);
        // Half matched at 10 s, half never within H: the truth is 155 s.
        let got = c.calibrated(55.0);
        assert!(close(got, 155.0, 15.0), "{got}");
    }

    /// Below the first bin's centre (5 s) the reported value moves with the raw
    /// one by the first bin's shift, keeping their order.
    #[test]
    fn the_quickest_predictions_take_the_first_bins_shift() {
        let mut c = OnlineCalibrator::new(300.0, f64::INFINITY);
        for taxi in 0..1000 {
            c.predict(taxi, 5.0, 0.0, 0.0);
        }
        for taxi in 0..1000 {
            c.matched(taxi, 65.0);
        }
        let at_centre = c.calibrated(5.0);
        for raw in [0.5, 2.0, 4.0] {
            assert!(
                close(c.calibrated(raw), at_centre - (5.0 - raw), 1e-9),
                "{raw}"
            );
        }
    }

    #[test]
    fn a_match_before_the_path_starts_is_dropped() {
        let mut c = OnlineCalibrator::new(300.0, f64::INFINITY);
        c.predict(3, 20.0, 50.0, 40.0);
        c.matched(3, 45.0);
        assert_eq!((c.resolved(), c.dropped()), (0, 1));
        assert!(close(c.calibrated(20.0), 20.0, 1e-6));
    }

    #[test]
    fn every_open_prediction_of_a_taxi_resolves_at_its_match() {
        let mut c = OnlineCalibrator::new(300.0, f64::INFINITY);
        // Replanned twice in one spell: three predictions, one outcome each.
        c.predict(1, 30.0, 0.0, 0.0);
        c.predict(1, 30.0, 15.0, 15.0);
        c.predict(1, 30.0, 30.0, 30.0);
        c.matched(1, 60.0);
        assert_eq!(c.resolved(), 3);
        // A second match of the same taxi finds nothing open.
        c.matched(1, 90.0);
        assert_eq!(c.resolved(), 3);
    }

    #[test]
    fn counts_fade_with_the_memory() {
        let mut fading = OnlineCalibrator::new(300.0, 100.0);
        let mut keeping = OnlineCalibrator::new(300.0, f64::INFINITY);
        for c in [&mut fading, &mut keeping] {
            for taxi in 0..200 {
                c.predict(taxi, 5.0, 0.0, 0.0);
                c.matched(taxi, 65.0);
            }
            c.advance(1000.0);
        }
        // After ten memories the outcomes have faded: back near the model's 5 s.
        assert!(fading.calibrated(5.0) < 10.0, "{}", fading.calibrated(5.0));
        assert!(keeping.calibrated(5.0) > 50.0);
    }

    #[test]
    fn a_calibrator_read_back_answers_as_the_one_written() {
        for memory in [600.0, f64::INFINITY] {
            let mut c = OnlineCalibrator::new(300.0, memory);
            for taxi in 0..50 {
                c.predict(taxi, 5.0 + taxi as f64, 0.0, 0.0);
                if taxi % 3 == 0 {
                    c.matched(taxi, 40.0 + taxi as f64);
                }
            }
            c.advance(120.0);
            // The cache is filled before writing: it must not matter.
            let before = c.calibrated(20.0);
            let text = serde_json::to_string(&c).unwrap();
            let mut back: OnlineCalibrator = serde_json::from_str(&text).unwrap();
            assert!(back.same_settings(&c) && back == c);
            assert_eq!(back.calibrated(20.0).to_bits(), before.to_bits());
            for x in [0.0, 3.0, 77.0, 299.0, 400.0] {
                assert_eq!(
                    back.calibrated(x).to_bits(),
                    c.calibrated(x).to_bits(),
                    "{x}"
                );
            }
            // And both go on alike.
            for k in [&mut c, &mut back] {
                k.predict(7, 12.0, 130.0, 130.0);
                k.matched(7, 150.0);
                k.advance(200.0);
            }
            assert_eq!(
                back.calibrated(12.0).to_bits(),
                c.calibrated(12.0).to_bits()
            );
            assert_eq!(
                (back.resolved(), back.dropped()),
                (c.resolved(), c.dropped())
            );
            assert!(!back.same_settings(&OnlineCalibrator::new(300.0, 60.0)));
        }
    }
}
