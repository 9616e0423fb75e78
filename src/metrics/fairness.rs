//! Who gained: how evenly driver earnings and idle time are spread (Gini
//! coefficient, p10/p50/p90), the share of drivers never matched, and the same for
//! passengers by area (hotspot edges against the others), so that a strategy that
//! serves only hotspots shows it.

use std::collections::HashSet;

use serde::Serialize;

use super::drivers::{DriverRow, EARNINGS_PROXY};
use super::requests::{Fate, RequestFate};
use super::stats::{quantile, ser_opt_f64};

/// The Gini coefficient of a sample of non-negative values: the mean absolute
/// difference of all pairs over twice the mean, from 0 (all equal) to (n - 1) / n
/// (one has everything). `None` for an empty sample or when all values are zero
/// (nobody earned: an even spread of nothing is not a finding). Negative values
/// are clamped to zero.
pub fn gini(sample: &[f64]) -> Option<f64> {
    let mut xs: Vec<f64> = sample.iter().map(|x| x.max(0.0)).collect();
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let total: f64 = xs.iter().sum();
    if n == 0 || total <= 0.0 {
        return None;
    }
    // Sum over sorted values of (2i - n - 1) x_i, i from 1: the pairwise form's
    // O(n log n) equivalent.
    let weighted: f64 = xs
        .iter()
        .enumerate()
        .map(|(i, x)| (2.0 * (i + 1) as f64 - n as f64 - 1.0) * x)
        .sum();
    Some(weighted / (n as f64 * total))
}

/// How a quantity is spread over people.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Distribution {
    pub count: usize,
    #[serde(serialize_with = "ser_opt_f64")]
    pub mean: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub gini: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub p10: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub p50: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub p90: Option<f64>,
}

impl Distribution {
    pub fn of(mut sample: Vec<f64>) -> Distribution {
        sample.sort_by(f64::total_cmp);
        let n = sample.len();
        Distribution {
            count: n,
            mean: (n > 0).then(|| sample.iter().sum::<f64>() / n as f64),
            gini: gini(&sample),
            p10: quantile(&sample, 0.1),
            p50: quantile(&sample, 0.5),
            p90: quantile(&sample, 0.9),
        }
    }
}

fn share(k: usize, n: usize) -> Option<f64> {
    (n > 0).then(|| k as f64 / n as f64)
}

/// The drivers' side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriverFairness {
    /// What the earnings are (`occupied_km`).
    pub earnings_proxy: &'static str,
    /// Per driver, kilometres with a passenger aboard.
    pub earnings: Distribution,
    /// Per driver, seconds idle (open spells to the end).
    pub idle_s: Distribution,
    /// Drivers with no match in the whole run, and their share of the fleet seen.
    pub never_matched: usize,
    #[serde(serialize_with = "ser_opt_f64")]
    pub never_matched_share: Option<f64>,
}

/// The passengers of one area.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AreaFairness {
    /// Requests made on the area's edges.
    pub requests: usize,
    pub served: usize,
    pub abandoned: usize,
    /// Never matched by the end: abandoned or still waiting unmatched.
    pub never_matched: usize,
    #[serde(serialize_with = "ser_opt_f64")]
    pub served_share: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub abandoned_share: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub never_matched_share: Option<f64>,
    /// Request to pickup of the served, seconds.
    pub wait: Distribution,
}

impl AreaFairness {
    fn of<'a>(fates: impl Iterator<Item = &'a RequestFate>) -> AreaFairness {
        let (mut n, mut served, mut abandoned, mut never) = (0, 0, 0, 0);
        let mut waits = Vec::new();
        for f in fates {
            n += 1;
            if f.fate.served() {
                served += 1;
            }
            if f.fate == Fate::Abandoned {
                abandoned += 1;
            }
            if f.matched.is_none() {
                never += 1;
            }
            if let Some(w) = f.wait() {
                waits.push(w);
            }
        }
        AreaFairness {
            requests: n,
            served,
            abandoned,
            never_matched: never,
            served_share: share(served, n),
            abandoned_share: share(abandoned, n),
            never_matched_share: share(never, n),
            wait: Distribution::of(waits),
        }
    }
}

/// Passengers by where they asked: on a hotspot edge, or elsewhere.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassengerFairness {
    pub hotspot: AreaFairness,
    pub other: AreaFairness,
}

/// The fairness block of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fairness {
    pub drivers: DriverFairness,
    pub passengers: PassengerFairness,
}

impl Fairness {
    /// From the per-driver rows, the request fates and the hotspot edge ids.
    pub fn of(drivers: &[DriverRow], fates: &[RequestFate], hotspots: &[String]) -> Fairness {
        let hot: HashSet<&str> = hotspots.iter().map(String::as_str).collect();
        let never = drivers.iter().filter(|d| d.matches == 0).count();
        Fairness {
            drivers: DriverFairness {
                earnings_proxy: EARNINGS_PROXY,
                earnings: Distribution::of(drivers.iter().map(DriverRow::earnings).collect()),
                idle_s: Distribution::of(drivers.iter().map(|d| d.idle_s).collect()),
                never_matched: never,
                never_matched_share: share(never, drivers.len()),
            },
            passengers: PassengerFairness {
                hotspot: AreaFairness::of(fates.iter().filter(|f| hot.contains(f.edge.as_str()))),
                other: AreaFairness::of(fates.iter().filter(|f| !hot.contains(f.edge.as_str()))),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gini_known_values() {
        assert_eq!(gini(&[]), None);
        assert_eq!(gini(&[0.0, 0.0]), None);
        assert_eq!(gini(&[3.0, 3.0, 3.0]), Some(0.0));
        // One of four has everything: (n - 1) / n.
        assert!((gini(&[0.0, 0.0, 0.0, 8.0]).unwrap() - 0.75).abs() < 1e-12);
        // 1, 2, 3: mean |xi - xj| over all ordered pairs = 8/9, mean 2 -> 2/9.
        assert!((gini(&[3.0, 1.0, 2.0]).unwrap() - 2.0 / 9.0).abs() < 1e-12);
    }
}
