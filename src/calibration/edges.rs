//! The forecast's edges against SUMO's: per forecast, edge and minute of its
//! horizon, the forecast's mean waiting passengers Q_e, mean idle drivers D_e and
//! allocations, against the mean waiting passengers, the mean idle taxis (the
//! events' `idle_edge` rows) and the matches, all from the events, in the same
//! minute of simulated time. Errors by minute of the horizon show how fast the
//! forecast decays; errors summed over each forecast's horizon, per edge, show where
//! it is wrong.

use std::collections::HashMap;

use serde::Serialize;

use crate::events::IDLE_SAMPLE_PERIOD;
use crate::events::{Event, EventKind};
use crate::metrics::Window;
use wgc_core::calibration::{ForecastBins, ForecastLog};
use wgc_core::net::Network;

/// What SUMO did, per edge, in a form that answers any time window: waiting
/// passengers and matches from the events, idle taxis from their `idle_edge` rows
/// (idle taxi-seconds per edge over each sampling period of the run, taken as
/// spread evenly over it).
#[derive(Debug, Clone)]
pub struct ObservedEdges {
    ne: usize,
    /// Per edge, (time, waiting count from then on), ascending.
    waiting: Vec<Vec<(f64, f64)>>,
    matches: Vec<Vec<f64>>,
    /// The sampling periods `[start, end]`, ascending, and per period the idle
    /// taxi-seconds of the edges that had any.
    periods: Vec<(f64, f64)>,
    idle: Vec<Vec<(usize, f64)>>,
}

impl ObservedEdges {
    /// From a run's events; edge ids are resolved on `net`.
    pub fn new(net: &Network, events: &[Event]) -> ObservedEdges {
        let ne = net.num_edges();
        let mut order: Vec<&Event> = events.iter().collect();
        order.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut waiting: Vec<Vec<(f64, f64)>> = vec![Vec::new(); ne];
        let mut matches: Vec<Vec<f64>> = vec![Vec::new(); ne];
        let mut periods: Vec<(f64, f64)> = Vec::new();
        let mut idle: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut level = vec![0.0f64; ne];
        // Waiting persons: their edge, until a match, a pickup or abandonment.
        let mut at: HashMap<&str, usize> = HashMap::new();
        let ids: HashMap<&str, usize> = net
            .edges()
            .iter()
            .enumerate()
            .map(|(i, e)| (e.id.as_str(), i))
            .collect();
        let mut change = |e: usize, t: f64, by: f64, level: &mut Vec<f64>| {
            level[e] += by;
            let v = &mut waiting[e];
            match v.last_mut() {
                Some(last) if last.0 == t => last.1 = level[e],
                _ => v.push((t, level[e])),
            }
        };
        for ev in order {
            let t = ev.time;
            match &ev.kind {
                EventKind::Request { person, edge, .. } => {
                    if let Some(&e) = ids.get(edge.as_str()) {
                        at.insert(person.as_str(), e);
                        change(e, t, 1.0, &mut level);
                    }
                }
                EventKind::Match { person, edge, .. } => {
                    if let Some(e) = at.remove(person.as_str()) {
                        change(e, t, -1.0, &mut level);
                    }
                    if let Some(&e) = ids.get(edge.as_str()) {
                        matches[e].push(t);
                    }
                }
                EventKind::Pickup { person, .. } | EventKind::Abandon { person, .. } => {
                    if let Some(e) = at.remove(person.as_str()) {
                        change(e, t, -1.0, &mut level);
                    }
                }
                EventKind::IdleOnEdge {
                    edge, idle: secs, ..
                } => {
                    // A new period at each new time; it began where the last ended
                    // (at most one sampling period before).
                    if periods.last().map_or(true, |p| p.1 != t) {
                        let start = periods.last().map_or(0.0, |p| p.1);
                        let start = start.max(t - IDLE_SAMPLE_PERIOD);
                        periods.push((start, t));
                        idle.push(Vec::new());
                    }
                    if let (Some(&e), Some(v)) = (ids.get(edge.as_str()), idle.last_mut()) {
                        v.push((e, *secs));
                    }
                }
                _ => {}
            }
        }
        ObservedEdges {
            ne,
            waiting,
            matches,
            periods,
            idle,
        }
    }

    /// Whether the run sampled idle taxis at all (runs before the sampler did not).
    pub fn has_idle(&self) -> bool {
        !self.periods.is_empty()
    }

    /// Mean waiting passengers on each edge over `[a, b)`, into `out`.
    fn waiting_mean(&self, a: f64, b: f64, out: &mut [f64]) {
        for (e, v) in self.waiting.iter().enumerate() {
            let mut area = 0.0;
            let k = v.partition_point(|&(t, _)| t <= a);
            let mut level = if k == 0 { 0.0 } else { v[k - 1].1 };
            let mut t = a;
            for &(ti, li) in &v[k..] {
                if ti >= b {
                    break;
                }
                area += level * (ti - t);
                t = ti;
                level = li;
            }
            area += level * (b - t);
            out[e] = area / (b - a);
        }
    }

    fn matches_in(&self, a: f64, b: f64, out: &mut [f64]) {
        for (e, v) in self.matches.iter().enumerate() {
            let lo = v.partition_point(|&t| t < a);
            let hi = v.partition_point(|&t| t < b);
            out[e] = (hi - lo) as f64;
        }
    }

    /// Mean idle taxis over `[a, b)`, each period's taxi-seconds spread evenly over
    /// it; `false` unless sampled periods cover the window.
    fn idle_mean(&self, a: f64, b: f64, out: &mut [f64]) -> bool {
        out.fill(0.0);
        let mut covered = 0.0;
        for (k, &(s, e)) in self.periods.iter().enumerate() {
            let overlap = (e.min(b) - s.max(a)).max(0.0);
            if overlap <= 0.0 || e <= s {
                continue;
            }
            covered += overlap;
            let share = overlap / (e - s);
            for &(edge, secs) in &self.idle[k] {
                out[edge] += secs * share;
            }
        }
        if covered < 0.99 * (b - a) {
            return false;
        }
        out.iter_mut().for_each(|x| *x /= b - a);
        true
    }

    /// (mean idle taxis, mean waiting, matches) per edge in `[a, b)`; `None` when
    /// idle taxis were not sampled over it.
    pub fn window(&self, a: f64, b: f64) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let mut d = vec![0.0; self.ne];
        if !self.idle_mean(a, b, &mut d) {
            return None;
        }
        let mut q = vec![0.0; self.ne];
        let mut m = vec![0.0; self.ne];
        self.waiting_mean(a, b, &mut q);
        self.matches_in(a, b, &mut m);
        Some((d, q, m))
    }
}

/// Forecast against observation for one quantity, over a set of (edge, bin) cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Agreement {
    pub cells: usize,
    pub forecast_total: f64,
    pub observed_total: f64,
    /// Mean absolute error per cell.
    pub mae: f64,
    /// Mean of forecast minus observed per cell.
    pub bias: f64,
    /// Pearson's r over the cells.
    pub correlation: Option<f64>,
}

#[derive(Debug, Default)]
struct Acc {
    n: usize,
    sf: f64,
    so: f64,
    sff: f64,
    soo: f64,
    sfo: f64,
    sabs: f64,
}

impl Acc {
    fn add(&mut self, f: f64, o: f64) {
        self.n += 1;
        self.sf += f;
        self.so += o;
        self.sff += f * f;
        self.soo += o * o;
        self.sfo += f * o;
        self.sabs += (f - o).abs();
    }
    fn result(&self) -> Agreement {
        let n = self.n as f64;
        if self.n == 0 {
            return Agreement::default();
        }
        let cov = self.sfo - self.sf * self.so / n;
        let vf = self.sff - self.sf * self.sf / n;
        let vo = self.soo - self.so * self.so / n;
        Agreement {
            cells: self.n,
            forecast_total: self.sf,
            observed_total: self.so,
            mae: self.sabs / n,
            bias: (self.sf - self.so) / n,
            correlation: (vf > 1e-12 && vo > 1e-12).then(|| cov / (vf * vo).sqrt()),
        }
    }
}

/// Q, D and A agreement over a set of cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Triple {
    /// Waiting passengers (mean over the bin).
    pub q: Agreement,
    /// Idle drivers (mean over the bin).
    pub d: Agreement,
    /// Allocations against matches (count in the bin).
    pub a: Agreement,
}

/// The edge-level calibration of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EdgeCalibration {
    pub bin: f64,
    pub forecasts: usize,
    /// Per bin of the horizon (minute 0, 1, ...), over every forecast and edge.
    pub by_horizon: Vec<Triple>,
    /// Per forecast and edge, summed over the bins of its horizon inside the run.
    pub horizon_sums: Triple,
    /// Per edge, summed over every forecast and bin: forecast and observed
    /// allocations, Q-seconds and D-seconds (bin means times the bin width).
    #[serde(skip)]
    pub per_edge: Vec<EdgeTotals>,
}

/// One edge's totals over every forecast and bin.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct EdgeTotals {
    pub q_forecast: f64,
    pub q_observed: f64,
    pub d_forecast: f64,
    pub d_observed: f64,
    pub a_forecast: f64,
    pub a_observed: f64,
}

/// Compares every forecast bin that lies inside `window` with what SUMO did.
pub fn compare(log: &ForecastLog, obs: &ObservedEdges, window: Window) -> EdgeCalibration {
    let mut c = EdgeCompare::new(log, obs, window);
    for f in &log.forecasts {
        c.add(f, obs);
    }
    c.finish()
}

/// [`compare`] one forecast at a time, for forecasts read back from disk.
pub struct EdgeCompare {
    /// Edges compared, and the forecasts' row stride (their edge count).
    ne: usize,
    stride: usize,
    bin: f64,
    window: Window,
    by_h: Vec<[Acc; 3]>,
    sums: [Acc; 3],
    per_edge: Vec<EdgeTotals>,
    seen: usize,
}

impl EdgeCompare {
    /// For forecasts laid out as `layout` (its forecasts are not read).
    pub fn new(layout: &ForecastLog, obs: &ObservedEdges, window: Window) -> EdgeCompare {
        let ne = layout.ne.min(obs.ne);
        EdgeCompare {
            ne,
            stride: layout.ne,
            bin: layout.bin,
            window,
            by_h: (0..layout.bins).map(|_| Default::default()).collect(),
            sums: Default::default(),
            per_edge: vec![EdgeTotals::default(); ne],
            seen: 0,
        }
    }

    pub fn add(&mut self, f: &ForecastBins, obs: &ObservedEdges) {
        let (ne, bin, window) = (self.ne, self.bin, self.window);
        let mut fsum = vec![[0.0f64; 3]; ne];
        let mut osum = vec![[0.0f64; 3]; ne];
        let mut any = false;
        for (b, acc) in self.by_h.iter_mut().enumerate() {
            let (a, z) = (f.t0 + b as f64 * bin, f.t0 + (b + 1) as f64 * bin);
            if a < window.from || z > window.to {
                continue;
            }
            let Some((od, oq, om)) = obs.window(a, z) else {
                continue;
            };
            any = true;
            let row = b * self.stride;
            for e in 0..ne {
                let fq = f.q[row + e] as f64;
                let fd = f.d[row + e] as f64;
                let fa = f.a[row + e] as f64;
                acc[0].add(fq, oq[e]);
                acc[1].add(fd, od[e]);
                acc[2].add(fa, om[e]);
                for (k, (x, y)) in [(fq, oq[e]), (fd, od[e]), (fa, om[e])]
                    .into_iter()
                    .enumerate()
                {
                    fsum[e][k] += x;
                    osum[e][k] += y;
                }
                let t = &mut self.per_edge[e];
                t.q_forecast += fq * bin;
                t.q_observed += oq[e] * bin;
                t.d_forecast += fd * bin;
                t.d_observed += od[e] * bin;
                t.a_forecast += fa;
                t.a_observed += om[e];
            }
        }
        if any {
            self.seen += 1;
            for e in 0..ne {
                for k in 0..3 {
                    self.sums[k].add(fsum[e][k], osum[e][k]);
                }
            }
        }
    }

    pub fn finish(self) -> EdgeCalibration {
        let triple = |a: &[Acc; 3]| Triple {
            q: a[0].result(),
            d: a[1].result(),
            a: a[2].result(),
        };
        let mut by_horizon: Vec<Triple> = self.by_h.iter().map(triple).collect();
        while by_horizon.last().is_some_and(|t| t.q.cells == 0) {
            by_horizon.pop();
        }
        EdgeCalibration {
            bin: self.bin,
            forecasts: self.seen,
            by_horizon,
            horizon_sums: triple(&self.sums),
            per_edge: self.per_edge,
        }
    }
}

/// A matching kernel fitted to what SUMO did: matches in an (edge, minute) cell
/// against the observed mean idle taxis D and waiting passengers Q there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KernelFit {
    /// `c` in `matches = c * bin * x(D, Q)`, the Poisson maximum-likelihood
    /// estimate `sum matches / sum (bin * x)`.
    pub rate: f64,
    /// Pearson's r of `c bin x` and the matches over the cells (Poisson noise alone
    /// keeps it well below 1 where a cell sees a match or two).
    pub correlation: Option<f64>,
    pub cells: usize,
}

/// The kernels fitted, each `matches per second = c * x`:
/// `min`: x = min(D, Q) (the paper's, with a rate); `pass`: x = servable D Q / tau,
/// the pass kernel as the forecast integrates it (each waiting passenger met by
/// each passing taxi at rate servable / tau); `saturating`: x = (D / tau)
/// (1 - exp(-servable Q)), one match per pass of an edge holding at least one
/// passenger (Poisson).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KernelFits {
    pub min: KernelFit,
    pub pass: KernelFit,
    pub saturating: KernelFit,
}

/// Fits the kernels on the first bin after each forecast inside `window`, with the
/// travel times that forecast used (free flow `free_tau` when it has none).
pub fn fit_kernels(
    log: &ForecastLog,
    obs: &ObservedEdges,
    free_tau: &[f64],
    window: Window,
) -> KernelFits {
    let mut k = KernelCells::new(log, obs, free_tau.to_vec(), window);
    for f in &log.forecasts {
        k.add(f, obs);
    }
    k.finish()
}

/// [`fit_kernels`] one forecast at a time: the cells it fits on.
pub struct KernelCells {
    ne: usize,
    bin: f64,
    window: Window,
    free_tau: Vec<f64>,
    servable: Vec<f64>,
    /// (D, Q, tau, servable, matches)
    cells: Vec<(f64, f64, f64, f64, f64)>,
}

impl KernelCells {
    /// For forecasts laid out as `layout` (its forecasts are not read).
    pub fn new(
        layout: &ForecastLog,
        obs: &ObservedEdges,
        free_tau: Vec<f64>,
        window: Window,
    ) -> KernelCells {
        KernelCells {
            ne: obs.ne.min(free_tau.len()),
            bin: layout.bin,
            window,
            free_tau,
            servable: layout.servable.clone(),
            cells: Vec::new(),
        }
    }

    pub fn add(&mut self, f: &ForecastBins, obs: &ObservedEdges) {
        let (a, z) = (f.t0, f.t0 + self.bin);
        if a < self.window.from || z > self.window.to {
            return;
        }
        let Some((d, q, m)) = obs.window(a, z) else {
            return;
        };
        for e in 0..self.ne {
            if d[e] > 0.0 || m[e] > 0.0 {
                let tau = f
                    .tau
                    .get(e)
                    .map_or(self.free_tau[e], |&t| t as f64)
                    .max(1e-6);
                let sigma = self.servable.get(e).copied().unwrap_or(1.0);
                self.cells.push((d[e], q[e], tau, sigma, m[e]));
            }
        }
    }

    pub fn finish(self) -> KernelFits {
        let (cells, bin) = (self.cells, self.bin);
        let fit = |x: &dyn Fn(f64, f64, f64, f64) -> f64| {
            let xs: Vec<(f64, f64)> = cells
                .iter()
                .map(|&(d, q, t, sg, m)| (x(d, q, t, sg) * bin, m))
                .collect();
            let sx: f64 = xs.iter().map(|p| p.0).sum();
            let sm: f64 = xs.iter().map(|p| p.1).sum();
            let c = if sx > 0.0 { sm / sx } else { 0.0 };
            let pairs: Vec<(f64, f64)> = xs.iter().map(|&(x, m)| (c * x, m)).collect();
            KernelFit {
                rate: c,
                correlation: super::recommendations::pearson(&pairs),
                cells: cells.len(),
            }
        };
        KernelFits {
            min: fit(&|d, q, _, _| d.min(q)),
            pass: fit(&|d, q, t, sg| sg * d * q / t),
            saturating: fit(&|d, q, t, sg| d / t * (1.0 - (-sg * q).exp())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgc_core::calibration::ForecastBins;

    fn ev(t: f64, kind: EventKind) -> Event {
        Event { time: t, kind }
    }
    fn request(p: &str, e: &str) -> EventKind {
        EventKind::Request {
            person: p.into(),
            edge: e.into(),
            dest: e.into(),
            patience: 100.0,
        }
    }
    fn idle_on(e: &str, secs: f64) -> EventKind {
        EventKind::IdleOnEdge {
            edge: e.into(),
            idle: secs,
            still: 0.0,
        }
    }
    fn matched(p: &str, e: &str) -> EventKind {
        EventKind::Match {
            taxi: "t".into(),
            reservation: String::new(),
            person: p.into(),
            edge: e.into(),
            odometer: 0.0,
        }
    }

    #[test]
    fn observed_windows_integrate_waiting_and_count_matches() {
        let net = Network::grid(2, 100.0, 10.0, false).unwrap();
        let e0 = net.edges()[0].id.clone();
        let events = vec![
            ev(10.0, request("p0", &e0)),
            ev(20.0, request("p1", &e0)),
            ev(40.0, matched("p0", &e0)),
            // 90 idle taxi-seconds on edge 0 over [0, 60]: 1.5 taxis on average.
            ev(60.0, idle_on(&e0, 90.0)),
            ev(
                70.0,
                EventKind::Abandon {
                    person: "p1".into(),
                    edge: e0.clone(),
                },
            ),
            ev(120.0, idle_on(&e0, 30.0)),
        ];
        let obs = ObservedEdges::new(&net, &events);
        let (d, q, m) = obs.window(0.0, 60.0).unwrap();
        // Waiting: 1 on [10, 20), 2 on [20, 40), 1 on [40, 60): 10 + 40 + 20 = 70 / 60.
        assert!((q[0] - 70.0 / 60.0).abs() < 1e-12);
        assert_eq!(m[0], 1.0);
        assert!((d[0] - 1.5).abs() < 1e-12);
        assert_eq!(q[1], 0.0);
        // A window across two periods takes each period's share: [30, 90) holds half
        // of 90 and half of 30 taxi-seconds, 60 / 60 s.
        let (d, _, _) = obs.window(30.0, 90.0).unwrap();
        assert!((d[0] - 1.0).abs() < 1e-12);
        // Past the last period: no idle data, no window.
        assert!(obs.window(120.0, 180.0).is_none());
    }

    #[test]
    fn a_forecast_that_matches_observation_has_no_error() {
        let net = Network::grid(2, 100.0, 10.0, false).unwrap();
        let ne = net.num_edges();
        let e0 = net.edges()[0].id.clone();
        // One passenger waits on edge 0 all minute and is matched at its end; one
        // taxi idle on edge 0.
        let events = vec![
            ev(0.0, request("p0", &e0)),
            ev(59.5, matched("p0", &e0)),
            ev(60.0, idle_on(&e0, 60.0)),
        ];
        let obs = ObservedEdges::new(&net, &events);
        let mut log = ForecastLog::new(ne, 60.0, 2);
        let mut q = vec![0.0f32; 2 * ne];
        let mut d = vec![0.0f32; 2 * ne];
        let mut a = vec![0.0f32; 2 * ne];
        q[0] = (59.5 / 60.0) as f32;
        d[0] = 1.0;
        a[0] = 1.0;
        log.forecasts.push(ForecastBins {
            t0: 0.0,
            q,
            d,
            a,
            tau: Vec::new(),
        });
        // The second bin lies past the run's end: not compared.
        let c = compare(&log, &obs, Window::whole(60.0));
        assert_eq!(c.by_horizon.len(), 1);
        let t = c.by_horizon[0];
        assert_eq!(t.q.cells, ne);
        assert!(t.q.mae < 1e-6 && t.d.mae < 1e-12 && t.a.mae < 1e-12);
        assert!((t.a.forecast_total - 1.0).abs() < 1e-12);
        assert_eq!(c.forecasts, 1);
        assert!((c.per_edge[0].a_observed - 1.0).abs() < 1e-12);
    }

    #[test]
    fn kernel_fit_recovers_a_known_rate() {
        // Matches = 0.5 * min(D, Q) * 60 on three edge-minutes: Q = 1 on edge 0 all
        // the time (a new request each time one is matched), D = 2.
        let net = Network::grid(2, 100.0, 10.0, false).unwrap();
        let ne = net.num_edges();
        let e0 = net.edges()[0].id.clone();
        let mut events = Vec::new();
        events.push(ev(0.0, request("q0", &e0)));
        let mut k = 0;
        for minute in 0..3 {
            for j in 0..30 {
                let t = minute as f64 * 60.0 + 2.0 * j as f64 + 1.0;
                events.push(ev(t, matched(&format!("q{k}"), &e0)));
                k += 1;
                events.push(ev(t, request(&format!("q{k}"), &e0)));
            }
        }
        for m in 1..=3 {
            events.push(ev(m as f64 * 60.0, idle_on(&e0, 120.0)));
        }
        let obs = ObservedEdges::new(&net, &events);
        let mut log = ForecastLog::new(ne, 60.0, 1);
        for m in 0..3 {
            log.forecasts.push(ForecastBins {
                t0: m as f64 * 60.0,
                q: vec![0.0; ne],
                d: vec![0.0; ne],
                a: vec![0.0; ne],
                tau: vec![20.0; ne],
            });
        }
        let free: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
        let fits = fit_kernels(&log, &obs, &free, Window::whole(180.0));
        assert_eq!(fits.min.cells, 3);
        // min(D = 2, Q = 1) = 1: 30 matches a minute is 0.5 per second.
        assert!((fits.min.rate - 0.5).abs() < 1e-9, "rate {}", fits.min.rate);
        // servable D Q / tau = 2 / 20: c = 0.5 / 0.1 = 5.
        assert!(
            (fits.pass.rate - 5.0).abs() < 1e-9,
            "rate {}",
            fits.pass.rate
        );
    }
}
