//! The paper's Random Walk: a uniformly random turn at every junction, ignoring
//! demand.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{strategy_rng, turns, Recommendation, Strategy, StrategyCtx};
use crate::net::EdgeIdx;
use crate::scenario::CruiseParams;

pub struct RandomWalk {
    params: CruiseParams,
    rng: ChaCha8Rng,
    scratch: Vec<EdgeIdx>,
}

impl RandomWalk {
    pub fn new(params: &CruiseParams, seed: u64) -> RandomWalk {
        RandomWalk {
            params: params.clone(),
            rng: strategy_rng(seed),
            scratch: Vec::new(),
        }
    }
}

impl Strategy for RandomWalk {
    fn name(&self) -> &str {
        "random"
    }

    fn recommend(
        &mut self,
        ctx: &StrategyCtx,
        _taxi: usize,
        at_edge: EdgeIdx,
        _now: f64,
    ) -> Recommendation {
        let mut path = Vec::with_capacity(self.params.path_len);
        let mut cur = at_edge;
        for _ in 0..self.params.path_len {
            turns(ctx.net, &self.params, cur, &mut self.scratch);
            if self.scratch.is_empty() {
                break;
            }
            cur = self.scratch[self.rng.random_range(0..self.scratch.len())];
            path.push(cur);
        }
        Recommendation {
            path,
            expected_alloc: None,
        }
    }
}
