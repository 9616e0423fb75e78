//! The forward-Euler stepper of the paper's numerical scheme (section "Numerical
//! Approximation"), with every delay held in a ring buffer so that one step costs
//! O(E + V + E * destinations) whatever the longest edge.

use super::model::{delay_steps, InitialState, Model, Params, Rates};
use super::output::{allocation, Forecast};
use super::ForecastError;
use crate::net::Network;

/// A reusable workspace: buffers grow on the first run and are reused after, so a
/// step never allocates.
#[derive(Debug, Default)]
pub struct Forecaster {
    out: Forecast,
    lambda: Vec<f64>,
    /// Per-edge ring of the cohorts on the edge: `cohort` is the mass P_u Q_uv dt
    /// that entered `m_e` steps before the step that reads it, `hbase` the
    /// cumulative hazard H_e when it entered. Edge `e` owns `[ring_at[e], ring_at[e+1])`.
    cohort: Vec<f64>,
    hbase: Vec<f64>,
    ring_at: Vec<usize>,
    ring_pos: Vec<usize>,
    /// H_e = -sum ln(1 - h_e dt), the running cumulative (discrete) hazard.
    hcum: Vec<f64>,
    /// Last step whose survival factor 1 - h_e dt was exactly 0 (h_e dt = 1).
    last_zero: Vec<i64>,
    /// Trip returns: `ret[slot * nd + j]` drivers reach destination j at the step
    /// with `step % ret_len == slot`; `ret_steps[e * nd + j]` is tau_ej in steps,
    /// `u32::MAX` when the drop-off falls after the horizon.
    ret: Vec<f64>,
    ret_steps: Vec<u32>,
    ret_len: usize,
    /// Known returns as (step, node, count), sorted by step.
    known: Vec<(usize, usize, f64)>,
}

impl Forecaster {
    pub fn new() -> Self {
        Forecaster::default()
    }

    /// The last forecast run.
    pub fn forecast(&self) -> &Forecast {
        &self.out
    }

    /// Integrates the WGC system from `init` over `params.horizon`:
    ///
    /// - passengers, eq. (numerical passenger dynamics):
    ///   `Q_e' = Q_e + dt (lambda_e - A_e - mu Q_e)`, `A_e = min(D_e, Q_e)`;
    /// - idle drivers on edge e = (u, v), eq. (numerical edge dynamics):
    ///   `D_e' = D_e + dt (P_u Q_uv - A_e) - P_u(t - tau_e) Q_uv dt G_uv(t)`;
    /// - idle drivers at node u, eq. (numerical node dynamics):
    ///   `P_u' = P_u + dt (sum_e R_{e->u} A_e(t - tau_eu) - P_u sum_v Q_uv)
    ///   + sum_w P_w(t - tau_wu) Q_wu dt G_wu(t)`;
    /// - occupied drivers `O' = O + dt (sum_e A_e - returns)`, so that
    ///   `sum D + sum P + O = N` at every step.
    ///
    /// `G_uv(t)` is the survival of the cohort that entered `e` tau_e ago. The paper
    /// writes it `exp(-sum_j h_e(t - j dt) dt)` with `h_e = A_e / D_e`; we use the
    /// product `prod_j (1 - h_e dt)`, equal to first order, because it is exactly the
    /// share of the cohort that Euler's `- A_e dt` leaves on the edge: the cohort
    /// that exits is what remains of it, and `D_e` cannot go negative. It comes from
    /// the running `H_e = -sum ln(1 - h_e dt)` as `exp(-(H_e(t) - H_e(t - tau_e)))`.
    ///
    /// Delays are whole steps, `round(tau / dt)` and at least one.
    pub fn run(
        &mut self,
        net: &Network,
        model: &Model,
        init: &InitialState,
        rates: &dyn Rates,
        params: Params,
    ) -> Result<&Forecast, ForecastError> {
        model.validate(net)?;
        init.validate(net)?;
        let steps = params.validate(model)?;
        self.prepare(net, model, init, params.dt, steps);
        for k in 0..steps {
            self.step(net, model, rates, params.dt, k)?;
        }
        Ok(&self.out)
    }

    fn prepare(
        &mut self,
        net: &Network,
        model: &Model,
        init: &InitialState,
        dt: f64,
        steps: usize,
    ) {
        let (ne, nv) = (net.num_edges(), net.num_nodes());
        let out = &mut self.out;
        out.dt = dt;
        out.steps = steps;
        out.ne = ne;
        out.nv = nv;
        out.drivers = init.drivers();
        for v in [&mut out.q, &mut out.d] {
            v.clear();
            v.resize((steps + 1) * ne, 0.0);
        }
        out.p.clear();
        out.p.resize((steps + 1) * nv, 0.0);
        for v in [&mut out.occupied, &mut out.idle_edges, &mut out.idle_nodes] {
            v.clear();
            v.resize(steps + 1, 0.0);
        }
        out.q[..ne].copy_from_slice(&init.q);
        out.d[..ne].copy_from_slice(&init.d);
        out.p[..nv].copy_from_slice(&init.p);
        out.tau_steps.clear();
        out.tau_steps
            .extend(model.tau.iter().map(|&t| delay_steps(t, dt) as u32));

        // Edge rings, pre-filled with the pre-history of the drivers already on the
        // edge: D_e(0) leaves uniformly over the first m_e steps, known exits at
        // their step (at most m_e - 1, the edge's own traversal time).
        self.ring_at.clear();
        self.ring_at.push(0);
        for &m in &out.tau_steps {
            let last = *self.ring_at.last().unwrap_or(&0);
            self.ring_at.push(last + m as usize);
        }
        let total = self.ring_at[ne];
        self.cohort.clear();
        self.cohort.resize(total, 0.0);
        self.hbase.clear();
        self.hbase.resize(total, 0.0);
        for e in 0..ne {
            let m = out.tau_steps[e] as usize;
            let share = init.d[e] / m as f64;
            self.cohort[self.ring_at[e]..self.ring_at[e + 1]].fill(share);
        }
        for x in &init.edge_exits {
            let e = x.edge.ix();
            let m = out.tau_steps[e] as usize;
            let at = ((x.after / dt).round() as usize).min(m - 1);
            self.cohort[self.ring_at[e] + at] += x.count;
            out.d[e] += x.count;
        }
        self.ring_pos.clear();
        self.ring_pos.resize(ne, 0);
        self.hcum.clear();
        self.hcum.resize(ne, 0.0);
        self.last_zero.clear();
        self.last_zero.resize(ne, i64::MIN / 2);
        self.lambda.clear();
        self.lambda.resize(ne, 0.0);

        // Trip returns. A drop-off after the horizon never reaches a node within it.
        let te = &model.trip_ends;
        let nd = te.dests().len();
        self.ret_steps.clear();
        let mut longest = 0usize;
        for e in net.edge_indices() {
            for j in 0..nd {
                let tau = te.tau(e, j);
                let s = if tau.is_finite() {
                    delay_steps(tau, dt)
                } else {
                    usize::MAX
                };
                if s <= steps {
                    longest = longest.max(s);
                    self.ret_steps.push(s as u32);
                } else {
                    self.ret_steps.push(u32::MAX);
                }
            }
        }
        self.ret_len = longest + 1;
        self.ret.clear();
        self.ret.resize(self.ret_len * nd, 0.0);

        self.known.clear();
        let mut occupied = 0.0;
        for r in &init.returns {
            occupied += r.count;
            let s = if r.time.is_finite() {
                (r.time / dt).round() as usize
            } else {
                usize::MAX
            };
            if s < steps {
                self.known.push((s, r.node.ix(), r.count));
            }
        }
        self.known.sort_by_key(|&(s, n, _)| (s, n));
        self.known.reverse(); // popped from the back, earliest first
        out.occupied[0] = occupied;
        out.idle_edges[0] = out.d[..ne].iter().sum();
        out.idle_nodes[0] = out.p[..nv].iter().sum();
    }

    /// One Euler step from state `k` to state `k + 1`.
    fn step(
        &mut self,
        net: &Network,
        model: &Model,
        rates: &dyn Rates,
        dt: f64,
        k: usize,
    ) -> Result<(), ForecastError> {
        let (ne, nv) = (self.out.ne, self.out.nv);
        let t = k as f64 * dt;
        rates.fill(t, &mut self.lambda);
        let out = &mut self.out;
        let (q_cur, q_next) = out.q[k * ne..(k + 2) * ne].split_at_mut(ne);
        let (d_cur, d_next) = out.d[k * ne..(k + 2) * ne].split_at_mut(ne);
        let (p_cur, p_next) = out.p[k * nv..(k + 2) * nv].split_at_mut(nv);
        p_next.copy_from_slice(p_cur);

        // Trip returns due now: scheduled drop-offs and known ones.
        let te = &model.trip_ends;
        let nd = te.dests().len();
        let slot = k % self.ret_len;
        let mut returned = 0.0;
        for (j, u) in te.dests().iter().enumerate() {
            let x = &mut self.ret[slot * nd + j];
            p_next[u.ix()] += *x;
            returned += *x;
            *x = 0.0;
        }
        while let Some(&(s, u, c)) = self.known.last() {
            if s != k {
                break;
            }
            p_next[u] += c;
            returned += c;
            self.known.pop();
        }

        let mu = model.mu;
        let leave = model.node_rate * dt;
        let kk = k as i64;
        let mut allocated = 0.0;
        for (e, edge) in net.edges().iter().enumerate() {
            let lambda = self.lambda[e];
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(ForecastError::Rate {
                    edge: e,
                    t,
                    value: lambda,
                });
            }
            let (q, d) = (q_cur[e], d_cur[e]);
            let a = allocation(d, q);
            q_next[e] = q + dt * (lambda - a - mu * q);

            // Survival factor of this step; hazard only where D_e > 0.
            let h = if a > 0.0 { a / d } else { 0.0 };
            let f = 1.0 - h * dt;
            if f <= 0.0 {
                self.last_zero[e] = kk;
            } else if h > 0.0 {
                self.hcum[e] -= (-h * dt).ln_1p();
            }

            // The cohort that entered m_e steps ago leaves now, times G_e.
            let m = out.tau_steps[e] as usize;
            let r = self.ring_at[e] + self.ring_pos[e];
            let cohort = self.cohort[r];
            let exit = if cohort > 0.0 {
                if self.last_zero[e] + m as i64 > kk {
                    0.0
                } else {
                    let dh = self.hcum[e] - self.hbase[r];
                    if dh > 0.0 {
                        cohort * (-dh).exp()
                    } else {
                        cohort
                    }
                }
            } else {
                0.0
            };
            let (u, v) = (edge.from.ix(), edge.to.ix());
            let inflow = p_cur[u] * leave * model.turning[e];
            d_next[e] = d - a * dt + inflow - exit;
            self.cohort[r] = inflow;
            self.hbase[r] = self.hcum[e];
            self.ring_pos[e] = if self.ring_pos[e] + 1 == m {
                0
            } else {
                self.ring_pos[e] + 1
            };
            p_next[u] -= inflow;
            p_next[v] += exit;

            // Allocated drivers start trips; schedule their drop-offs.
            if a > 0.0 {
                let mass = a * dt;
                allocated += mass;
                let row = &self.ret_steps[e * nd..(e + 1) * nd];
                for (j, (&s, &pj)) in row.iter().zip(te.probs()).enumerate() {
                    if s != u32::MAX {
                        let mut at = slot + s as usize;
                        if at >= self.ret_len {
                            at -= self.ret_len;
                        }
                        self.ret[at * nd + j] += mass * pj;
                    }
                }
            }
        }
        out.occupied[k + 1] = out.occupied[k] + allocated - returned;
        out.idle_edges[k + 1] = d_next.iter().sum();
        out.idle_nodes[k + 1] = p_next.iter().sum();
        Ok(())
    }
}
