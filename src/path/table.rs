//! The forecast, laid out for path evaluation: per edge, the tagged driver's hazard
//! h_e(t_k) and survival factor exp(-h_e dt) for every step, contiguous in time so a
//! walk along an edge reads memory in order.

use crate::forecast::{allocation, Forecast};
use crate::net::EdgeIdx;

/// What hazard a tagged (extra) driver sees on an edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaggedHazard {
    /// The paper's `h = A_e / D_e` where D_e > 0; where D_e = 0 its limit as
    /// D_e -> 0+, that is 1 if Q_e > 0 and 0 otherwise (an empty edge with waiting
    /// passengers allocates at once, as one with very few drivers does).
    #[default]
    Limit,
    /// The tagged driver counts as one more competitor:
    /// `h = min(D_e + 1, Q_e) / (D_e + 1)` everywhere.
    OneMore,
}

impl TaggedHazard {
    #[inline]
    pub fn hazard(self, d: f64, q: f64) -> f64 {
        match self {
            TaggedHazard::Limit if d > 0.0 => allocation(d, q) / d,
            TaggedHazard::Limit => {
                if q > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            TaggedHazard::OneMore => allocation(d.max(0.0) + 1.0, q) / (d.max(0.0) + 1.0),
        }
    }
}

/// Hazards and survival factors of one forecast, edge-major:
/// `[e * (steps + 1) + k]`.
#[derive(Debug, Clone, Default)]
pub struct HazardTable {
    pub(crate) dt: f64,
    pub(crate) steps: usize,
    pub(crate) ne: usize,
    pub(crate) h: Vec<f64>,
    pub(crate) factor: Vec<f64>,
    pub(crate) tau_steps: Vec<u32>,
    pub(crate) mean_tau: f64,
    pub(crate) mean_hazard: f64,
}

impl HazardTable {
    pub fn new(forecast: &Forecast, rule: TaggedHazard) -> Self {
        let mut t = HazardTable::default();
        t.rebuild(forecast, rule);
        t
    }

    /// Refills the table from a new forecast, reusing its buffers.
    pub fn rebuild(&mut self, f: &Forecast, rule: TaggedHazard) {
        let (ne, stride) = (f.num_edges(), f.steps() + 1);
        self.dt = f.dt();
        self.steps = f.steps();
        self.ne = ne;
        self.h.clear();
        self.h.resize(ne * stride, 0.0);
        self.factor.clear();
        self.factor.resize(ne * stride, 1.0);
        for k in 0..stride {
            let (q, d) = (f.q(k), f.d(k));
            for e in 0..ne {
                let h = rule.hazard(d[e], q[e]);
                self.h[e * stride + k] = h;
                if h > 0.0 {
                    self.factor[e * stride + k] = (-h * f.dt()).exp();
                }
            }
        }
        let n = self.h.len().max(1) as f64;
        self.mean_hazard = self.h.iter().sum::<f64>() / n;
        self.tau_steps.clear();
        self.tau_steps
            .extend((0..ne).map(|e| f.edge_steps(EdgeIdx(e as u32)) as u32));
        let sum: f64 = self.tau_steps.iter().map(|&m| m as f64).sum();
        self.mean_tau = if ne > 0 {
            sum / ne as f64 * f.dt()
        } else {
            0.0
        };
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }
    pub fn steps(&self) -> usize {
        self.steps
    }
    pub fn num_edges(&self) -> usize {
        self.ne
    }
    /// Steps the tagged driver spends on `e` (the forecast's tau_e).
    pub fn edge_steps(&self, e: EdgeIdx) -> usize {
        self.tau_steps[e.ix()] as usize
    }
    /// Hazard on `e` at step `k`; past the horizon, the last forecast state holds.
    #[inline]
    pub fn hazard(&self, e: EdgeIdx, k: usize) -> f64 {
        self.h[e.ix() * (self.steps + 1) + k.min(self.steps)]
    }
    /// `exp(-h dt)` on `e` at step `k` (same horizon rule as [`Self::hazard`]).
    #[inline]
    pub fn factor(&self, e: EdgeIdx, k: usize) -> f64 {
        self.factor[e.ix() * (self.steps + 1) + k.min(self.steps)]
    }
    /// One edge's factors from step `k` on, up to the horizon.
    #[inline]
    pub(crate) fn factors_from(&self, e: EdgeIdx, k: usize) -> &[f64] {
        let row = e.ix() * (self.steps + 1);
        &self.factor[row + k.min(self.steps)..row + self.steps + 1]
    }
}
