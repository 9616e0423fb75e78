//! The report's own chart shapes over [`crate::plot::LineChart`]: distribution
//! functions and Lorenz curves, sampled at fixed points so their size does not grow
//! with the fleet.

use crate::metrics::quantile;
use crate::plot::{LineChart, Series};

/// Points of the empirical CDF: the value at each of `n + 1` evenly spaced shares.
pub fn cdf_points(sample: &[f64], n: usize) -> Vec<(f64, f64)> {
    let mut xs: Vec<f64> = sample.iter().copied().filter(|x| x.is_finite()).collect();
    xs.sort_by(f64::total_cmp);
    if xs.is_empty() {
        return Vec::new();
    }
    (0..=n)
        .filter_map(|k| {
            let p = k as f64 / n as f64;
            quantile(&xs, p).map(|x| (x, p))
        })
        .collect()
}

/// The Lorenz curve: share of the total held by the poorest share of people, at
/// `n + 1` evenly spaced shares of people. Empty when the total is zero.
pub fn lorenz_points(sample: &[f64], n: usize) -> Vec<(f64, f64)> {
    let mut xs: Vec<f64> = sample.iter().map(|x| x.max(0.0)).collect();
    xs.sort_by(f64::total_cmp);
    let total: f64 = xs.iter().sum();
    if xs.is_empty() || total <= 0.0 {
        return Vec::new();
    }
    let mut cum = vec![0.0];
    for x in &xs {
        cum.push(cum.last().copied().unwrap_or(0.0) + x);
    }
    let m = xs.len() as f64;
    (0..=n)
        .map(|k| {
            let p = k as f64 / n as f64;
            // Linear between whole people.
            let pos = p * m;
            let i = (pos.floor() as usize).min(xs.len());
            let frac = pos - i as f64;
            let c = cum[i] + if i < xs.len() { frac * xs[i] } else { 0.0 };
            (p, c / total)
        })
        .collect()
}

/// Distribution functions of several samples on one chart (seconds on x).
pub fn cdf_chart(title: &str, x_label: &str, samples: &[(&str, &[f64], bool)]) -> String {
    // Every curve ends at 1: a legend tells them apart better than end labels.
    let mut c = LineChart::new(title, x_label, "share of the sample (0 to 1)");
    c.y_range = Some((0.0, 1.0));
    c.width = 580.0;
    c.height = 360.0;
    for (name, sample, dashed) in samples {
        let pts = cdf_points(sample, 100);
        if pts.is_empty() {
            continue;
        }
        let mut s = Series::new(format!("{name} (n={})", sample.len()), pts);
        s.dashed = *dashed;
        c.series.push(s);
    }
    c.to_svg()
}

/// Lorenz curves of several samples, with the line of equality.
pub fn lorenz_chart(title: &str, samples: &[(&str, &[f64])]) -> String {
    let mut c = LineChart::new(
        title,
        "share of drivers, poorest first (0 to 1)",
        "share of the total (0 to 1)",
    );
    c.label_ends = true;
    c.y_range = Some((0.0, 1.0));
    c.width = 580.0;
    c.height = 360.0;
    for (name, sample) in samples {
        let pts = lorenz_points(sample, 50);
        if !pts.is_empty() {
            c.series.push(Series::new(*name, pts));
        }
    }
    let mut eq = Series::new("equality", vec![(0.0, 0.0), (1.0, 1.0)]);
    eq.dashed = true;
    c.series.push(eq);
    c.to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdf_and_lorenz_have_fixed_sizes_and_ends() {
        let xs: Vec<f64> = (0..5000).map(|i| i as f64).collect();
        let c = cdf_points(&xs, 100);
        assert_eq!(c.len(), 101);
        assert_eq!(c[0], (0.0, 0.0));
        assert_eq!(c[100], (4999.0, 1.0));
        let l = lorenz_points(&[1.0, 1.0, 1.0, 1.0], 4);
        for (p, s) in &l {
            assert!((p - s).abs() < 1e-12, "equal shares lie on the diagonal");
        }
        let l = lorenz_points(&[0.0, 0.0, 0.0, 4.0], 4);
        assert_eq!(l[3], (0.75, 0.0));
        assert_eq!(l[4], (1.0, 1.0));
        assert!(lorenz_points(&[0.0, 0.0], 4).is_empty());
    }
}
