//! Order statistics of a sample, and the rounding that keeps `summary.json` stable.

use serde::{Serialize, Serializer};

/// Rounds to thousandths (and turns -0 into 0), so that a summary prints the same
/// digits on every run with the same seed.
pub fn round3(x: f64) -> f64 {
    let r = (x * 1000.0).round() / 1000.0;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

pub(crate) fn ser_f64<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(round3(*x))
}

pub(crate) fn ser_opt_f64<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match x {
        Some(v) if v.is_finite() => s.serialize_f64(round3(*v)),
        _ => s.serialize_none(),
    }
}

/// The p-quantile (p in [0, 1]) of an ascending sample, interpolating linearly
/// between order statistics (position p (n - 1), as numpy's default); `None` when
/// empty.
pub fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let pos = p.clamp(0.0, 1.0) * (n - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    let lo = sorted[i];
    Some(match sorted.get(i + 1) {
        Some(&hi) if frac > 0.0 => lo + frac * (hi - lo),
        _ => lo,
    })
}

/// Count, mean, median, 95th percentile and maximum of a sample, seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spread {
    pub count: usize,
    #[serde(serialize_with = "ser_opt_f64")]
    pub mean: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub p50: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub p95: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub worst: Option<f64>,
}

impl Spread {
    pub fn of(mut sample: Vec<f64>) -> Spread {
        sample.sort_by(f64::total_cmp);
        let n = sample.len();
        Spread {
            count: n,
            mean: (n > 0).then(|| sample.iter().sum::<f64>() / n as f64),
            p50: quantile(&sample, 0.5),
            p95: quantile(&sample, 0.95),
            worst: sample.last().copied(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate() {
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&s, 0.5), Some(3.0));
        assert_eq!(quantile(&s, 0.95), Some(4.8));
        assert_eq!(quantile(&s, 0.0), Some(1.0));
        assert_eq!(quantile(&s, 1.0), Some(5.0));
        assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn rounding_is_stable() {
        assert_eq!(round3(1.23449), 1.234);
        assert_eq!(round3(-0.0001), 0.0);
        assert!(round3(-0.0001).is_sign_positive());
    }
}
