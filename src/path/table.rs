//! The forecast, laid out for path evaluation: per edge, the tagged driver's hazard
//! h_e(t_k) and survival factor exp(-h_e dt) for every step, contiguous in time so a
//! walk along an edge reads memory in order.
//!
//! Claims: a forecast is frozen between observations, so every driver who asks in
//! one forecast period would see the same competition and get the same best path.
//! [`HazardTable::claim`] adds a recommended driver to that competition: along its
//! path, at the steps it is expected on each edge, its survival S(t_k) joins D_e(t_k)
//! in an overlay, and the tagged hazard of those cells is recomputed, so the next
//! query sees one more (expected) competitor there. [`HazardTable::rebuild`] clears
//! the overlay.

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
    /// The pass kernel's (`forecast::Kernel::Pass`): a driver passing the edge
    /// meets each waiting passenger at rate r_e, `h = r_e Q_e`; the other drivers
    /// compete through the queue they deplete.
    Pass,
}

impl TaggedHazard {
    /// The hazard on an edge with `d` drivers, `q` passengers and pass rate `r`
    /// (used by [`TaggedHazard::Pass`] only).
    #[inline]
    pub fn hazard_with(self, d: f64, q: f64, r: f64) -> f64 {
        match self {
            TaggedHazard::Pass => r * q.max(0.0),
            other => other.hazard(d, q),
        }
    }

    /// The hazard of the paper's rules (0 for [`TaggedHazard::Pass`], which needs
    /// the edge's rate: [`Self::hazard_with`]).
    #[inline]
    pub fn hazard(self, d: f64, q: f64) -> f64 {
        match self {
            TaggedHazard::Pass => 0.0,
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
    /// Per cell, the rate at which the tagged driver takes passengers who would
    /// otherwise abandon: `h * mu / (mu + r D)` under the pass kernel (the share of
    /// a waiting passenger's exits that are abandonment when the D drivers there
    /// meet them at rate r each), `h * mu / (mu + 1)` where the paper's kernel has
    /// drivers outnumbering passengers, else `h` (nobody else would take them).
    pub(crate) gain: Vec<f64>,
    mu: f64,
    pub(crate) tau_steps: Vec<u32>,
    pub(crate) mean_tau: f64,
    pub(crate) mean_hazard: f64,
    /// The fleet's mean hazard per state, sum A_e / (sum D_e + sum P_u), as the
    /// running survival C(k) = prod_{j<k} exp(-h_j dt) and its running integral
    /// M(k) = sum_{j<k} C(j) dt, k = 0..=steps + 1 (for [`Self::mean_tail`]).
    mean_c: Vec<f64>,
    mean_m: Vec<f64>,
    /// exp(-h dt) of the fleet's mean hazard per state.
    mean_x: Vec<f64>,
    rule: TaggedHazard,
    /// The pass kernel's r_e per edge (0 under the paper's kernel).
    rate: Vec<f64>,
    pass: bool,
    /// The forecast's D_e(t_k) and Q_e(t_k), same layout, to recompute claimed cells.
    d: Vec<f64>,
    q: Vec<f64>,
    /// The overlay: expected claimed drivers added to D, passengers taken from Q.
    claim_d: Vec<f64>,
    claim_q: Vec<f64>,
    claims: usize,
    /// What recorded claims added, (cell, to D, to Q), so they can be taken back
    /// ([`Self::unclaim`]); `recording` while a recorded claim runs.
    rec: Vec<(u32, f64, f64)>,
    recording: bool,
    /// Per edge, the vehicles per second its end lets through ([`Self::set_outflow`]);
    /// empty: no queues.
    outflow: Vec<f64>,
    /// With `outflow`: a driver entering an edge that is over capacity (it has to
    /// queue) meets none of its passengers either: those ahead take them.
    behind: bool,
    /// Per cell, the last decay factor `exp(x)` of [`Self::carry_taken`] with the
    /// bits of its x (see [`Self::decay`]); never reset, since an entry is exact.
    decay_memo: Vec<(u64, f64)>,
    /// In a batch of claims ([`Self::claim_from_edges_recorded`]), the cells whose
    /// D or Q changed and whose hazard, factor and gain are not yet recomputed,
    /// flagged and listed: a claim's takings decay through the same cells as the
    /// next claim's, so each is recomputed once, when a claim reads it or when the
    /// batch is done ([`Self::settle`]), not after every change.
    stale: Vec<bool>,
    stale_cells: Vec<u32>,
    /// Whether changed cells are left stale (a batch of claims) or recomputed at
    /// once (a single claim, while its cells are still in cache).
    deferring: bool,
}

/// A recorded claim: its cells in the table's record, until the next rebuild.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClaimRecord {
    start: usize,
    end: usize,
}

/// Below this many passengers, what a claim took is no longer carried forward.
pub const CLAIM_RESIDUE: f64 = 1e-3;

/// What one claim added to the table.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Claimed {
    /// Cells (edge, step) whose D_e was raised.
    pub cells: usize,
    /// Expected presence added, `sum_k S(t_k) dt`: driver-seconds on the path.
    pub presence: f64,
    /// Expected passengers taken from the queues (zero unless consuming).
    pub consumed: f64,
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
        // h, factor, gain, d and q are written cell by cell below: resized, not
        // zeroed first; only the claims' overlay starts from zero.
        let cells = ne * stride;
        for v in [
            &mut self.h,
            &mut self.factor,
            &mut self.gain,
            &mut self.d,
            &mut self.q,
        ] {
            v.resize(cells, 0.0);
        }
        for v in [&mut self.claim_d, &mut self.claim_q] {
            v.clear();
            v.resize(cells, 0.0);
        }
        // No argument's bits are all ones (that is a NaN no arithmetic produces).
        self.decay_memo.resize(cells, (u64::MAX, 0.0));
        self.stale.clear();
        self.stale.resize(cells, false);
        self.stale_cells.clear();
        self.deferring = false;
        self.mu = f.mu();
        self.rule = rule;
        self.claims = 0;
        self.rec.clear();
        self.recording = false;
        self.rate.clear();
        self.rate
            .extend((0..ne).map(|e| f.pass_rate(EdgeIdx(e as u32))));
        self.pass = matches!(f.kernel(), crate::forecast::Kernel::Pass { .. });
        // The forecast is step-major, the table edge-major: a few edges at a time,
        // so that reads and writes both stay within a few cache lines per row.
        const BLOCK: usize = 8;
        for lo in (0..ne).step_by(BLOCK) {
            let hi = (lo + BLOCK).min(ne);
            for k in 0..stride {
                let (q, d) = (&f.q(k)[lo..hi], &f.d(k)[lo..hi]);
                for (i, e) in (lo..hi).enumerate() {
                    self.fill_cell(e * stride + k, e, d[i], q[i]);
                }
            }
        }
        let n = self.h.len().max(1) as f64;
        self.mean_hazard = self.h.iter().sum::<f64>() / n;
        self.mean_x.clear();
        self.mean_c.clear();
        self.mean_m.clear();
        self.mean_c.push(1.0);
        self.mean_m.push(0.0);
        for k in 0..stride {
            let allocated: f64 = (0..ne).map(|e| f.a_at(k, EdgeIdx(e as u32))).sum();
            let idle = f.idle_on_edges()[k] + f.idle_at_nodes()[k];
            let h = if idle > 0.0 { allocated / idle } else { 0.0 };
            let x = (-h * f.dt()).exp();
            self.mean_x.push(x);
            let c = self.mean_c[k];
            self.mean_m.push(self.mean_m[k] + c * f.dt());
            self.mean_c.push(c * x);
        }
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

    /// Adds a recommended driver to the competition (see the module notes). It sets
    /// off at `start_step` along `edges` and is expected idle on edge e at step k
    /// with probability S(t_k), the survival of the path evaluation (same steps, same
    /// early stop at `epsilon`, read from the table as it was before this claim).
    /// For each such cell, D_e(t_k) += S(t_k), then `h = rule(D_e, Q_e)` and
    /// `exp(-h dt)` are recomputed. Steps past the horizon are not claimed (the last
    /// state stands for all of them).
    ///
    /// With `consume = Some(mu)`, the driver also takes passengers, as the paper's
    /// fluid does: its extra allocation `min(D + S, Q) - min(D, Q)` (zero where
    /// drivers already outnumber passengers) leaves Q_e for the rest of its stay on
    /// the edge. After it leaves, the passengers it took stay missing from Q_e as
    /// the linearised queue equation says, `d(dQ)/dt = -(mu + dA/dQ) dQ` with
    /// `dA/dQ = 1` where drivers outnumber passengers and 0 otherwise (they would
    /// have abandoned, or been taken by another driver), until less than
    /// [`CLAIM_RESIDUE`] of a passenger is left or the horizon.
    ///
    /// O(path steps) plus that decay (a few steps where drivers abound, up to the
    /// horizon per edge where none are forecast); no allocation.
    pub fn claim(
        &mut self,
        start_step: usize,
        edges: &[EdgeIdx],
        epsilon: f64,
        consume: Option<f64>,
    ) -> Claimed {
        self.claim_legs(start_step, None, edges, epsilon, consume)
    }

    /// [`Self::claim`] for a driver already on edge `on`, leaving it after
    /// `left_steps`, then driving `rest`; from step 0 (an observation's time).
    pub fn claim_from_edge(
        &mut self,
        on: EdgeIdx,
        left_steps: usize,
        rest: &[EdgeIdx],
        epsilon: f64,
        consume: Option<f64>,
    ) -> Claimed {
        self.claim_legs(0, Some((on, left_steps)), rest, epsilon, consume)
    }

    /// [`Self::claim_from_edge`], recorded so that [`Self::unclaim`] can take it
    /// back exactly (a taxi replanned in this forecast period gives up its old plan).
    pub fn claim_from_edge_recorded(
        &mut self,
        on: EdgeIdx,
        left_steps: usize,
        rest: &[EdgeIdx],
        epsilon: f64,
        consume: Option<f64>,
    ) -> (Claimed, ClaimRecord) {
        self.claim_recorded(on, left_steps, rest, epsilon, consume)
    }

    /// [`Self::claim_from_edge_recorded`] for several drivers in turn, each seeing
    /// the claims before it, as that many calls would leave the table (the cells'
    /// hazards are recomputed once, after the last claim): the carried claims of a
    /// forecast. Each item is (edge on, steps until it leaves it, the rest).
    pub fn claim_from_edges_recorded<'a>(
        &mut self,
        claims: impl IntoIterator<Item = (EdgeIdx, usize, &'a [EdgeIdx])>,
        epsilon: f64,
        consume: Option<f64>,
    ) -> Vec<(Claimed, ClaimRecord)> {
        self.deferring = true;
        let out = claims
            .into_iter()
            .map(|(on, left, rest)| self.claim_recorded(on, left, rest, epsilon, consume))
            .collect();
        self.deferring = false;
        self.settle();
        out
    }

    /// A recorded claim from edge `on`.
    fn claim_recorded(
        &mut self,
        on: EdgeIdx,
        left_steps: usize,
        rest: &[EdgeIdx],
        epsilon: f64,
        consume: Option<f64>,
    ) -> (Claimed, ClaimRecord) {
        let start = self.rec.len();
        self.recording = true;
        let c = self.claim_legs(0, Some((on, left_steps)), rest, epsilon, consume);
        self.recording = false;
        (
            c,
            ClaimRecord {
                start,
                end: self.rec.len(),
            },
        )
    }

    /// Takes back everything a recorded claim added (drivers and passengers taken),
    /// recomputing those cells' hazards. A record is valid until the next rebuild
    /// and must be taken back at most once.
    pub fn unclaim(&mut self, record: ClaimRecord) {
        let end = record.end.min(self.rec.len());
        for i in record.start.min(end)..end {
            let (cell, dd, dq) = self.rec[i];
            let cell = cell as usize;
            self.claim_d[cell] -= dd;
            self.claim_q[cell] -= dq;
            // Round-off must not leave a phantom claim below zero.
            if self.claim_d[cell].abs() < 1e-12 {
                self.claim_d[cell] = 0.0;
            }
            if self.claim_q[cell].abs() < 1e-12 {
                self.claim_q[cell] = 0.0;
            }
            self.touch(cell, cell / (self.steps + 1));
        }
        self.claims = self.claims.saturating_sub(1);
    }

    /// The walk of a claim: the partial edge `first` (edge, steps), if any, then
    /// each edge of `rest` for its tau_e.
    fn claim_legs(
        &mut self,
        start_step: usize,
        first: Option<(EdgeIdx, usize)>,
        rest: &[EdgeIdx],
        epsilon: f64,
        consume: Option<f64>,
    ) -> Claimed {
        let stride = self.steps + 1;
        let mut out = Claimed::default();
        let (mut k, mut s) = (start_step, 1.0f64);
        let skip = usize::from(first.is_some());
        for i in 0..rest.len() + skip {
            let (e, m) = match first {
                Some(f) if i == 0 => f,
                _ => {
                    let e = rest[i - skip];
                    (e, self.tau_steps[e.ix()] as usize)
                }
            };
            let row = e.ix() * stride;
            // Read before this claim adds to the edge, as the path evaluation did.
            let queued = if i < skip { 0 } else { self.queue_steps(e, k) };
            // Behind drivers over capacity it meets nobody: all of it is queueing.
            let (m, queued) = if queued > 0 && self.behind {
                (0, m + queued)
            } else {
                (m, queued)
            };
            // Passengers this driver took earlier on this edge.
            let mut taken = 0.0;
            let mut stopped = false;
            for _ in 0..m {
                if s < epsilon || k > self.steps {
                    stopped = true;
                    break;
                }
                let cell = row + k;
                if self.deferring && self.stale[cell] {
                    self.stale[cell] = false;
                    self.refresh(cell, e.ix());
                }
                let x = self.factor[cell];
                self.claim_q[cell] += taken;
                let d = self.d[cell] + self.claim_d[cell];
                let q = (self.q[cell] - self.claim_q[cell]).max(0.0);
                if self.recording {
                    self.rec.push((cell as u32, s, taken));
                }
                if let Some(mu) = consume {
                    taken += self.extra_allocation(e, d, q, s, mu);
                }
                self.claim_d[cell] += s;
                self.touch(cell, e.ix());
                out.cells += 1;
                out.presence += s * self.dt;
                s *= x;
                k += 1;
            }
            // In the queue at the edge's end: present, meeting nobody new.
            for _ in 0..queued {
                if stopped || s < epsilon || k > self.steps {
                    break;
                }
                let cell = row + k;
                if self.recording {
                    self.rec.push((cell as u32, s, 0.0));
                }
                self.claim_d[cell] += s;
                self.touch(cell, e.ix());
                out.cells += 1;
                out.presence += s * self.dt;
                k += 1;
            }
            if let Some(mu) = consume {
                out.consumed += taken;
                self.carry_taken(row, k, taken, mu);
            }
            if stopped {
                break;
            }
        }
        self.claims += 1;
        out
    }

    /// Queues (issue 9, congestion): `outflow[e]` vehicles per second leave edge e
    /// (its junction's share of green times its lanes' saturation flow). A driver
    /// entering e at step k, with D_e + claims there, then needs
    /// `max(tau_e, (D_e + claims) / outflow)`: the steps beyond tau_e it waits at
    /// the edge's end, where it meets no new passenger. Kept across rebuilds;
    /// empty switches queues off.
    pub fn set_outflow(&mut self, outflow: Vec<f64>, behind: bool) {
        self.outflow = outflow;
        self.behind = behind;
    }

    /// Whether a driver that has to queue on an edge also meets nobody there.
    #[inline]
    pub fn queue_behind(&self) -> bool {
        self.behind
    }

    /// The steps a driver entering `e` at step `k` waits at its end (0 without
    /// [`Self::set_outflow`]); past the horizon the last state holds.
    #[inline]
    pub fn queue_steps(&self, e: EdgeIdx, k: usize) -> usize {
        let Some(&out) = self.outflow.get(e.ix()) else {
            return 0;
        };
        if out <= 0.0 {
            return 0;
        }
        let cell = e.ix() * (self.steps + 1) + k.min(self.steps);
        let need = (self.d[cell] + self.claim_d[cell]) / out / self.dt;
        (need.ceil() as usize).saturating_sub(self.tau_steps[e.ix()] as usize)
    }

    /// Passengers that `s` more drivers take in one step on edge `e` with `d`
    /// drivers and `q` passengers, by the forecast's kernel.
    #[inline]
    fn extra_allocation(&self, e: EdgeIdx, d: f64, q: f64, s: f64, mu: f64) -> f64 {
        if self.pass {
            let r = self.rate[e.ix()];
            let (without, with) = crate::forecast::pass_matched_pair(d, s, q, r, mu, self.dt);
            (with - without).max(0.0)
        } else {
            (allocation(d + s, q) - allocation(d, q)) * self.dt
        }
    }

    /// The passengers a claim took on the edge of `row`, still missing from its
    /// queue from step `k` on (see [`Self::claim`]).
    fn carry_taken(&mut self, row: usize, mut k: usize, mut missing: f64, mu: f64) {
        let stride = self.steps + 1;
        let e = row / stride.max(1);
        let rate = self.rate[e];
        while missing >= CLAIM_RESIDUE && k <= self.steps {
            let cell = row + k;
            let q = self.q[cell] - self.claim_q[cell];
            let gone = missing.min(q.max(0.0));
            self.claim_q[cell] += gone;
            if self.recording {
                self.rec.push((cell as u32, 0.0, gone));
            }
            self.touch(cell, e);
            let d = self.d[cell] + self.claim_d[cell];
            // dA/dQ: who would have taken the missing passengers.
            let served = if self.pass {
                rate * d
            } else if d > q {
                1.0
            } else {
                0.0
            };
            missing = gone * self.decay(cell, -(mu + served) * self.dt);
            k += 1;
        }
    }

    /// `exp(x)` for the decay of cell `cell`, remembered with its argument: claims
    /// crossing an edge one after another decay their takings through the same
    /// cells, mostly with the same D there. Keyed by the argument's bits, so an
    /// entry stays exact across claims and forecasts.
    #[inline]
    fn decay(&mut self, cell: usize, x: f64) -> f64 {
        let key = x.to_bits();
        let (at, v) = &mut self.decay_memo[cell];
        if *at != key {
            *at = key;
            *v = x.exp();
        }
        *v
    }

    /// Of the passengers waiting on edge `e` with `d` drivers and `q` passengers,
    /// the share that would leave by abandonment rather than with another driver.
    #[inline]
    fn abandon_share(&self, e: usize, d: f64, q: f64) -> f64 {
        let mu = self.mu;
        let others = if self.pass {
            self.rate[e] * d.max(0.0)
        } else if d > q {
            1.0
        } else {
            0.0
        };
        if mu + others > 0.0 {
            mu / (mu + others)
        } else {
            1.0
        }
    }

    /// A cell of edge `e` whose D or Q changed: recomputed now, or marked stale in
    /// a batch (see the field `stale`).
    #[inline]
    fn touch(&mut self, cell: usize, e: usize) {
        if !self.deferring {
            self.refresh(cell, e);
        } else if !self.stale[cell] {
            self.stale[cell] = true;
            self.stale_cells.push(cell as u32);
        }
    }

    /// Recomputes every stale cell: the table as if each change had been followed
    /// by its own refresh (a cell's hazard depends on its D and Q alone).
    fn settle(&mut self) {
        let stride = self.steps + 1;
        let cells = std::mem::take(&mut self.stale_cells);
        for &c in &cells {
            let c = c as usize;
            if self.stale[c] {
                self.stale[c] = false;
                self.refresh(c, c / stride);
            }
        }
        self.stale_cells = cells;
        self.stale_cells.clear();
    }

    /// A cell of a new forecast with its D and Q.
    #[inline]
    fn fill_cell(&mut self, cell: usize, e: usize, d: f64, q: f64) {
        self.d[cell] = d;
        self.q[cell] = q;
        let h = self.rule.hazard_with(d, q, self.rate[e]);
        self.h[cell] = h;
        if h > 0.0 {
            self.factor[cell] = (-h * self.dt).exp();
            self.gain[cell] = h * self.abandon_share(e, d, q);
        } else {
            self.factor[cell] = 1.0;
            self.gain[cell] = 0.0;
        }
    }

    /// Recomputes the hazard and factor of one cell from its D and Q with claims.
    /// The factor is a function of the hazard alone: unchanged hazard, no exp (the
    /// pass hazard does not depend on D, so a claim's drivers alone change none).
    #[inline]
    fn refresh(&mut self, cell: usize, e: usize) {
        let d = self.d[cell] + self.claim_d[cell];
        let q = (self.q[cell] - self.claim_q[cell]).max(0.0);
        let r = self.rate[e];
        let h = self.rule.hazard_with(d, q, r);
        self.gain[cell] = h * self.abandon_share(e, d, q);
        if h.to_bits() != self.h[cell].to_bits() {
            self.h[cell] = h;
            self.factor[cell] = if h > 0.0 { (-h * self.dt).exp() } else { 1.0 };
        }
    }

    /// The expected time still idle from step `a` to step `b`, per unit of survival
    /// at `a`, at the fleet's mean hazard: `sum_{j=a}^{b-1} prod_{i=a}^{j-1} x_i dt`
    /// with x = exp(-h dt) (past the horizon, the last state's). O(1) from the
    /// running products, unless they underflowed.
    pub fn mean_tail(&self, a: usize, b: usize) -> f64 {
        if b <= a || self.mean_c.is_empty() {
            return 0.0;
        }
        let last = self.steps + 1; // arrays hold k = 0..=last
        let dt = self.dt;
        let mut total = 0.0;
        // Survival at the start of the part past the horizon, relative to a.
        let mut rel = 1.0;
        if a < last {
            let to = b.min(last);
            let ca = self.mean_c[a];
            if ca > 1e-280 {
                total += (self.mean_m[to] - self.mean_m[a]) / ca;
                rel = self.mean_c[to] / ca;
            } else {
                let mut s = 1.0;
                for &x in &self.mean_x[a..to] {
                    total += s * dt;
                    s *= x;
                }
                rel = s;
            }
        }
        let r = b.saturating_sub(a.max(last));
        if r > 0 {
            let x = self.mean_x[self.steps];
            total += rel
                * if x < 1.0 {
                    dt * (1.0 - x.powi(r.min(i32::MAX as usize) as i32)) / (1.0 - x)
                } else {
                    dt * r as f64
                };
        }
        total
    }

    /// The fleet's mean hazard at state `k` (clamped to the horizon).
    pub fn mean_hazard_at(&self, k: usize) -> f64 {
        let x = self.mean_x[k.min(self.steps)];
        -x.ln() / self.dt
    }

    /// Passengers `d` drivers and `q` waiting passengers on `e` meet in one step by
    /// the forecast's kernel (`mu` for the pass kernel's abandonment).
    pub fn step_allocation(&self, e: EdgeIdx, d: f64, q: f64, mu: f64) -> f64 {
        if self.pass {
            crate::forecast::pass_step(d, q, self.rate[e.ix()], mu, self.dt).0
        } else {
            allocation(d, q) * self.dt
        }
    }

    /// Claims since the last rebuild.
    pub fn claims(&self) -> usize {
        self.claims
    }

    /// The forecast's D_e at step `k` plus what claims added (`k` clamped to the
    /// horizon).
    pub fn drivers(&self, e: EdgeIdx, k: usize) -> f64 {
        let cell = e.ix() * (self.steps + 1) + k.min(self.steps);
        self.d[cell] + self.claim_d[cell]
    }

    /// The forecast's Q_e at step `k` less what claims took.
    pub fn passengers(&self, e: EdgeIdx, k: usize) -> f64 {
        let cell = e.ix() * (self.steps + 1) + k.min(self.steps);
        (self.q[cell] - self.claim_q[cell]).max(0.0)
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
    /// The coverage gain rate on `e` at step `k` (same horizon rule as
    /// [`Self::hazard`]; see the field `gain`).
    #[inline]
    pub fn gain(&self, e: EdgeIdx, k: usize) -> f64 {
        self.gain[e.ix() * (self.steps + 1) + k.min(self.steps)]
    }

    /// One edge's coverage gains (see the field) from step `k` on, up to the horizon.
    #[inline]
    pub(crate) fn gains_from(&self, e: EdgeIdx, k: usize) -> &[f64] {
        let row = e.ix() * (self.steps + 1);
        &self.gain[row + k.min(self.steps)..row + self.steps + 1]
    }
    /// One edge's factors from step `k` on, up to the horizon.
    #[inline]
    pub(crate) fn factors_from(&self, e: EdgeIdx, k: usize) -> &[f64] {
        let row = e.ix() * (self.steps + 1);
        &self.factor[row + k.min(self.steps)..row + self.steps + 1]
    }
}
