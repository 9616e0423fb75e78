//! Kaplan-Meier: the survival curve of a time to an event from right-censored
//! observations, and its restricted mean.
//!
//! A recommendation's time to match is censored when the run ends first: we know
//! only that it exceeds what was seen. Dropping such spells keeps the short ones and
//! biases every mean low; counting them at their length so far does too. The
//! product-limit estimator uses each spell for exactly as long as it was watched.

/// One observation: the time watched and whether the event (a match) ended it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spell {
    pub time: f64,
    pub event: bool,
}

/// A right-continuous step function: S(t) = `steps[i].1` for `steps[i].0 <= t` until
/// the next step, 1 before the first.
#[derive(Debug, Clone, PartialEq)]
pub struct KaplanMeier {
    /// (time of an event, survival just after it), times ascending.
    pub steps: Vec<(f64, f64)>,
    /// The longest time watched (event or censoring): beyond it S is unknown.
    pub last_time: f64,
    pub n: usize,
    pub events: usize,
}

impl KaplanMeier {
    /// The product-limit estimate S(t) = prod over event times t_i <= t of
    /// (1 - d_i / n_i), with d_i events at t_i and n_i watched at least until t_i.
    /// A censoring at the same time as an event counts as still at risk then.
    pub fn estimate(spells: &[Spell]) -> KaplanMeier {
        let mut xs: Vec<Spell> = spells
            .iter()
            .copied()
            .filter(|s| s.time.is_finite() && s.time >= 0.0)
            .collect();
        // Events before censorings at equal times.
        xs.sort_by(|a, b| a.time.total_cmp(&b.time).then(b.event.cmp(&a.event)));
        let n = xs.len();
        let mut at_risk = n;
        let mut s = 1.0;
        let mut steps = Vec::new();
        let mut i = 0;
        let mut events = 0;
        while i < n {
            let t = xs[i].time;
            let (mut d, mut c) = (0, 0);
            while i < n && xs[i].time == t {
                if xs[i].event {
                    d += 1;
                } else {
                    c += 1;
                }
                i += 1;
            }
            if d > 0 {
                s *= 1.0 - d as f64 / at_risk as f64;
                steps.push((t, s));
                events += d;
            }
            at_risk -= d + c;
        }
        KaplanMeier {
            steps,
            last_time: xs.last().map_or(0.0, |x| x.time),
            n,
            events,
        }
    }

    /// S(t).
    pub fn survival(&self, t: f64) -> f64 {
        let k = self.steps.partition_point(|&(ti, _)| ti <= t);
        if k == 0 {
            1.0
        } else {
            self.steps[k - 1].1
        }
    }

    /// The restricted mean `int_0^tau S(t) dt` = E[min(T, tau)]. Past the last time
    /// watched S is unknown and held at its last value: since S can only fall, the
    /// mean is then an upper bound (`tau > last_time` says when that happens).
    pub fn restricted_mean(&self, tau: f64) -> f64 {
        let mut area = 0.0;
        let (mut t, mut s) = (0.0, 1.0);
        for &(ti, si) in &self.steps {
            if ti >= tau {
                break;
            }
            area += s * (ti - t);
            t = ti;
            s = si;
        }
        area + s * (tau - t).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(t: f64) -> Spell {
        Spell {
            time: t,
            event: true,
        }
    }
    fn cen(t: f64) -> Spell {
        Spell {
            time: t,
            event: false,
        }
    }

    #[test]
    fn without_censoring_it_is_the_empirical_survival() {
        let km = KaplanMeier::estimate(&[ev(3.0), ev(1.0), ev(2.0), ev(2.0)]);
        assert_eq!(km.survival(0.5), 1.0);
        assert_eq!(km.survival(1.0), 0.75);
        assert_eq!(km.survival(2.5), 0.25);
        assert_eq!(km.survival(3.0), 0.0);
        // E[min(T, 10)] = mean of 1, 2, 2, 3.
        assert!((km.restricted_mean(10.0) - 2.0).abs() < 1e-12);
        // E[min(T, 2)] = mean of 1, 2, 2, 2.
        assert!((km.restricted_mean(2.0) - 1.75).abs() < 1e-12);
    }

    #[test]
    fn a_censored_spell_counts_while_it_is_watched() {
        // The textbook case: 1, 2+, 3, 4; S drops to 3/4 at 1, to 3/4 * 1/2 at 3
        // (two at risk), to 0 at 4.
        let km = KaplanMeier::estimate(&[ev(1.0), cen(2.0), ev(3.0), ev(4.0)]);
        assert!((km.survival(2.0) - 0.75).abs() < 1e-12);
        assert!((km.survival(3.0) - 0.375).abs() < 1e-12);
        assert_eq!(km.survival(4.0), 0.0);
        let mean = 1.0 + 0.75 * 2.0 + 0.375;
        assert!((km.restricted_mean(100.0) - mean).abs() < 1e-12);
        assert_eq!(km.events, 3);
    }

    #[test]
    fn censoring_at_an_event_time_is_still_at_risk() {
        let km = KaplanMeier::estimate(&[ev(2.0), cen(2.0), ev(5.0)]);
        // At 2: 3 at risk, 1 event.
        assert!((km.survival(2.0) - 2.0 / 3.0).abs() < 1e-12);
        // At 5: 1 at risk (the censored one left at 2).
        assert_eq!(km.survival(5.0), 0.0);
    }

    #[test]
    fn all_censored_keeps_survival_one() {
        let km = KaplanMeier::estimate(&[cen(10.0), cen(20.0)]);
        assert_eq!(km.survival(15.0), 1.0);
        assert_eq!(km.restricted_mean(30.0), 30.0);
        assert_eq!(km.last_time, 20.0);
    }
}
