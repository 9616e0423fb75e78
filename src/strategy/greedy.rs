//! The paper's Greedy baseline: at each junction, the outgoing edge with the
//! highest arrival rate lambda_e, read at the time the taxi would enter it. Myopic
//! by design: it ignores other drivers, so fleets bunch on the best edges. Ties
//! (cold regions, where every rate is zero) are broken at random from the seed, so
//! there it degrades to a random walk rather than a fixed loop.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{strategy_rng, turns, Recommendation, Strategy, StrategyCtx};
use crate::net::EdgeIdx;
use crate::scenario::CruiseParams;

pub struct Greedy {
    params: CruiseParams,
    rng: ChaCha8Rng,
    scratch: Vec<EdgeIdx>,
    best: Vec<EdgeIdx>,
}

impl Greedy {
    pub fn new(params: &CruiseParams, seed: u64) -> Greedy {
        Greedy {
            params: params.clone(),
            rng: strategy_rng(seed),
            scratch: Vec::new(),
            best: Vec::new(),
        }
    }
}

impl Strategy for Greedy {
    fn name(&self) -> &str {
        "greedy"
    }

    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        _taxi: usize,
        at_edge: EdgeIdx,
        now: f64,
    ) -> Recommendation {
        let mut path = Vec::with_capacity(self.params.path_len);
        let mut cur = at_edge;
        // The taxi is somewhere on `at_edge`; count from its end.
        let mut t = now;
        for _ in 0..self.params.path_len {
            turns(ctx.net, &self.params, cur, &mut self.scratch);
            if self.scratch.is_empty() {
                break;
            }
            let mut top = f64::NEG_INFINITY;
            self.best.clear();
            for &s in &self.scratch {
                let r = ctx.demand.rate(s, t);
                if r > top {
                    top = r;
                    self.best.clear();
                }
                if r == top {
                    self.best.push(s);
                }
            }
            cur = self.best[self.rng.random_range(0..self.best.len())];
            t += ctx.net.edge(cur).free_flow_time();
            path.push(cur);
        }
        Recommendation {
            path,
            expected_alloc: None,
        }
    }
}
