//! Across-seed statistics: the mean of a metric over a sweep's seeds with its 95%
//! confidence interval from Student's t distribution (seeds are independent
//! replications, the sample is small, the variance unknown).

use serde::Serialize;

/// Two-sided 95% quantiles t_{0.975, df} for df = 1..=30 (standard tables).
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// t_{0.975, df}: the table up to 30 degrees of freedom, beyond it the
/// Cornish-Fisher expansion of t around the normal quantile z = 1.959964 (within
/// 1e-4 of the exact value for df > 30). `None` for df = 0.
pub fn t975(df: usize) -> Option<f64> {
    match df {
        0 => None,
        1..=30 => Some(T975[df - 1]),
        _ => {
            let z: f64 = 1.959_964;
            let n = df as f64;
            let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
            Some(
                z + (z3 + z) / (4.0 * n)
                    + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * n * n)
                    + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * n * n * n),
            )
        }
    }
}

/// A metric over seeds: sample mean, the half-width of its 95% confidence interval
/// (t_{0.975, n-1} s / sqrt(n), s the sample standard deviation; none for n < 2),
/// and the smallest and largest value seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub n: usize,
    pub mean: f64,
    pub half_width: Option<f64>,
    pub min: f64,
    pub max: f64,
}

impl Estimate {
    /// The estimate from the values present (a run without the metric, e.g. no
    /// completed allocation, is left out); `None` when none is present.
    pub fn of(values: impl IntoIterator<Item = Option<f64>>) -> Option<Estimate> {
        let xs: Vec<f64> = values
            .into_iter()
            .flatten()
            .filter(|x| x.is_finite())
            .collect();
        let n = xs.len();
        if n == 0 {
            return None;
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let half_width = t975(n - 1).map(|t| {
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            t * (var / n as f64).sqrt()
        });
        Some(Estimate {
            n,
            mean,
            half_width,
            min: xs.iter().copied().fold(f64::INFINITY, f64::min),
            max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    }

    /// The interval's ends, `mean ± half_width`.
    pub fn interval(&self) -> Option<(f64, f64)> {
        self.half_width.map(|h| (self.mean - h, self.mean + h))
    }

    /// `12.3 ± 4.5` with `digits` decimals (`12.3` alone for one seed).
    pub fn display(&self, digits: usize) -> String {
        match self.half_width {
            Some(h) => format!("{:.digits$} ± {:.digits$}", self.mean, h),
            None => format!("{:.digits$}", self.mean),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expansion_joins_the_table() {
        // Exact: t(0.975, 30) = 2.0423, t(40) = 2.0211, t(60) = 2.0003, t(120) = 1.9799.
        assert!((t975(31).unwrap_or(0.0) - 2.0395).abs() < 2e-4);
        assert!((t975(40).unwrap_or(0.0) - 2.0211).abs() < 2e-4);
        assert!((t975(60).unwrap_or(0.0) - 2.0003).abs() < 2e-4);
        assert!((t975(120).unwrap_or(0.0) - 1.9799).abs() < 2e-4);
        assert_eq!(t975(0), None);
    }
}
