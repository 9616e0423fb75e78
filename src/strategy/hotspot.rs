//! The paper's Hotspot Guided baseline: head for the nearest hotspot edge along the
//! fastest path, then keep circling through the hotspots (along an adjacent hotspot
//! when there is one, else by the fastest loop back to one). The demand the strategy
//! is given names the hotspots (the scenario's, or those of a learned estimate,
//! which change as requests are seen: the distances are then recomputed).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{strategy_rng, turns, Recommendation, Strategy, StrategyCtx};
use crate::demand::Demand;
use crate::net::{EdgeIdx, Network};
use crate::scenario::CruiseParams;

pub struct HotspotGuided {
    params: CruiseParams,
    /// Per edge, free-flow seconds from entering it to entering a hotspot (0 for a
    /// hotspot; infinite where none can be reached).
    to_hotspot: Vec<f64>,
    /// The hotspots `to_hotspot` was computed for.
    hotspots: Vec<EdgeIdx>,
    rng: ChaCha8Rng,
    scratch: Vec<EdgeIdx>,
}

#[derive(PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl Ord for Item {
    // Reversed, so that `BinaryHeap` pops the smallest cost (then smallest index).
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Multi-source Dijkstra backwards from the hotspots over the allowed turns:
/// g(h) = 0 for hotspots, g(p) = tau_p + min over turns p -> s of g(s).
fn cost_to_hotspots(net: &Network, params: &CruiseParams, hotspots: &[EdgeIdx]) -> Vec<f64> {
    let n = net.num_edges();
    let mut pred: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut scratch = Vec::new();
    for p in net.edge_indices() {
        turns(net, params, p, &mut scratch);
        for s in &scratch {
            pred[s.ix()].push(p.0);
        }
    }
    let mut g = vec![f64::INFINITY; n];
    let mut is_hot = vec![false; n];
    let mut heap = BinaryHeap::new();
    for &h in hotspots {
        is_hot[h.ix()] = true;
        g[h.ix()] = 0.0;
        heap.push(Item(0.0, h.0));
    }
    while let Some(Item(c, s)) = heap.pop() {
        if c > g[s as usize] {
            continue;
        }
        for &p in &pred[s as usize] {
            if is_hot[p as usize] {
                continue;
            }
            let cand = c + net.edge(EdgeIdx(p)).free_flow_time();
            if cand < g[p as usize] {
                g[p as usize] = cand;
                heap.push(Item(cand, p));
            }
        }
    }
    g
}

impl HotspotGuided {
    pub fn new(params: &CruiseParams, net: &Network, demand: &Demand, seed: u64) -> HotspotGuided {
        HotspotGuided {
            params: params.clone(),
            to_hotspot: cost_to_hotspots(net, params, demand.hotspots()),
            hotspots: demand.hotspots().to_vec(),
            rng: strategy_rng(seed),
            scratch: Vec::new(),
        }
    }

    /// Free-flow seconds from entering `e` to entering the nearest hotspot.
    pub fn cost_to_hotspot(&self, e: EdgeIdx) -> f64 {
        self.to_hotspot[e.ix()]
    }
}

impl Strategy for HotspotGuided {
    fn name(&self) -> &str {
        "hotspot"
    }

    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        _taxi: usize,
        at_edge: EdgeIdx,
        _now: f64,
    ) -> Recommendation {
        if ctx.demand.hotspots() != self.hotspots.as_slice() {
            self.hotspots = ctx.demand.hotspots().to_vec();
            self.to_hotspot = cost_to_hotspots(ctx.net, &self.params, &self.hotspots);
        }
        let mut path = Vec::with_capacity(self.params.path_len);
        let mut cur = at_edge;
        for _ in 0..self.params.path_len {
            turns(ctx.net, &self.params, cur, &mut self.scratch);
            // The turn closest to a hotspot; ties to the lowest index, so the
            // choice is fixed. Where no hotspot can be reached, a random turn.
            let best = self
                .scratch
                .iter()
                .copied()
                .filter(|s| self.to_hotspot[s.ix()].is_finite())
                .min_by(|a, b| {
                    self.to_hotspot[a.ix()]
                        .total_cmp(&self.to_hotspot[b.ix()])
                        .then(a.cmp(b))
                });
            cur = match best {
                Some(s) => s,
                None if !self.scratch.is_empty() => {
                    self.scratch[self.rng.random_range(0..self.scratch.len())]
                }
                None => break,
            };
            path.push(cur);
        }
        Recommendation {
            path,
            expected_alloc: None,
        }
    }
}
