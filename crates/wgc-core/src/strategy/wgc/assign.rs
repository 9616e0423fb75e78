//! The taxis that ask in one step, assigned jointly (`coordinate = "assign"`).
//!
//! Sequential claims (the default) serve the asks of a step one at a time, longest
//! idle first, each taking its best path on the table with the claims of those
//! served before it. The order decides who gets the passengers two taxis compete
//! for: the first served takes them even when it had a nearly as good other way to
//! go and the second had none. What the step should maximise is the matches of all
//! its taxis together, sum over taxis of 1 - S_i(H), or equivalently (with the
//! common horizon) the least sum of E[min(T_i, H)], each taxi's value read on the
//! table with the claims of all the others.
//!
//! That is an assignment with interactions: a taxi's value depends on which paths
//! the others took, through the passengers their claims take (under the pass
//! kernel a claim takes from Q_e exactly what it adds to its own chance of a match,
//! so the fluid conserves passengers and claims on the same edges and times
//! compete). A Hungarian or auction method needs values that do not depend on the
//! others' choices; linearised, they would ignore just the overlap that matters.
//! So: the regret heuristic of the generalised assignment problem (Martello and
//! Toth; Vogel's method for transport), on a small candidate set, with the values
//! re-evaluated as claims are made:
//!
//! 1. **Candidates.** For each asking taxi, its best path through each turn it can
//!    take at the end of its edge (one search per turn, [`Start::Via`], on the
//!    table with the forecast's carried claims and none of this step's). The
//!    turn is what a taxi replanned every forecast period actually commits to;
//!    different turns are different ways to go, where the K best paths of one
//!    search would mostly share their first edges and differ at the last.
//! 2. **Regret.** A taxi's regret is its second-best candidate's E[min(T, H)] less
//!    its best's: what it loses if the others' claims spoil its best and it must
//!    take the other turn. A taxi with one turn has the horizon H as its second
//!    best (never matched within it: the most any claim can cost it).
//! 3. **Greedy in regret order.** The taxi with the largest regret is served first:
//!    it takes its best candidate on the table as it is now, and claims it; ties
//!    by the better best value, then longest idle, where and when the path
//!    starts, never by taxi id. Every claim raises the values of the candidates
//!    that cross its edges (claims only take passengers, so values only rise), so a
//!    taxi's candidates are searched again on the current table, each through its
//!    turn, whenever a claim since its last reading touched one of its edges (the
//!    others are still the best through their turns): lazily, when it comes to the
//!    top of the queue with such stale candidates they are searched again and it is
//!    queued again, and it is served only once its candidates are current. A served
//!    taxi's path is then what a sequential search through the same turn would find
//!    on the same table: the order and the choice of turn are what differ.
//!
//! The taxi that can dodge gives way to the one that cannot, which sequential
//! claims in idle order never do. `coordinate = "best_first"` serves the same
//! candidates in order of their best value instead (the plain greedy of marginal
//! gain, the 1/2-approximation for a monotone submodular objective on one path per
//! taxi): the taxi most likely to be matched first, whatever its alternatives.
//!
//! Cost: a search per turn (two to three on grid10) instead of one per taxi, plus
//! the searches again of candidates that claims touched; all are counted in WGC's
//! path queries and their time. Deterministic: the candidates do not depend on the order
//! of the asks, and the queue's order depends on values, idle times, edges and
//! times only (the ask's index breaks a tie between taxis alike in all of these,
//! which are interchangeable).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::Wgc;
use crate::net::EdgeIdx;
use crate::path::{PathError, Query, Start};
use crate::scenario::Coordinate;
use crate::strategy::{Ask, Recommendation, StrategyCtx, StrategyError};

/// One candidate path of an asking taxi and its value on the table when last read.
#[derive(Debug, Clone)]
struct Candidate {
    edges: Vec<EdgeIdx>,
    value: f64,
}

/// An asking taxi in the assignment.
#[derive(Debug)]
struct Asker {
    /// The forecast step its path starts at, and the time into the forecast.
    step: usize,
    start_time: f64,
    candidates: Vec<Candidate>,
    /// The claim count at which its values were last read.
    read_at: u64,
    since: f64,
}

impl Asker {
    /// The best candidate (least value; ties: fewer edges, then the smaller
    /// sequence of edges, as the search breaks them).
    fn best(&self) -> Option<usize> {
        (0..self.candidates.len()).min_by(|&a, &b| {
            let (x, y) = (&self.candidates[a], &self.candidates[b]);
            x.value
                .total_cmp(&y.value)
                .then(x.edges.len().cmp(&y.edges.len()))
                .then(x.edges.cmp(&y.edges))
        })
    }

    /// Its best value and its regret (the second best, or `horizon` without one,
    /// less the best).
    fn regret(&self, horizon: f64) -> (f64, f64) {
        let (mut first, mut second) = (f64::INFINITY, f64::INFINITY);
        for c in &self.candidates {
            if c.value < first {
                second = first;
                first = c.value;
            } else if c.value < second {
                second = c.value;
            }
        }
        let second = second.min(horizon.max(first));
        (first, second - first)
    }
}

/// A taxi's place in the queue: the greatest is served first.
#[derive(Debug, Clone, Copy)]
struct Key {
    /// Regret, or minus the best value for `best_first`: more first.
    urgency: f64,
    /// Best value: less first.
    best: f64,
    since: f64,
    at: f64,
    from: EdgeIdx,
    index: usize,
}

impl Ord for Key {
    fn cmp(&self, o: &Self) -> Ordering {
        self.urgency
            .total_cmp(&o.urgency)
            .then(o.best.total_cmp(&self.best))
            .then(o.since.total_cmp(&self.since))
            .then(o.at.total_cmp(&self.at))
            .then(o.from.cmp(&self.from))
            .then(o.index.cmp(&self.index))
    }
}
impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl PartialEq for Key {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key {}

impl Wgc {
    /// [`Strategy::recommend`](crate::strategy::Strategy::recommend) with
    /// `coordinate = "assign"` or `"best_first"` (see the module notes).
    pub(super) fn recommend_assigned(
        &mut self,
        ctx: &StrategyCtx,
        asks: &[Ask],
    ) -> Result<Vec<Recommendation>, StrategyError> {
        let Some(t0) = self.fc.t0 else {
            return Ok(asks
                .iter()
                .map(|_| Recommendation::none("no forecast yet"))
                .collect());
        };
        let started = std::time::Instant::now();
        // Brings each taxi's idle time up to date (the order itself is not used).
        let _ = self.idle_since.order(self.variant, asks, ctx.now);
        let horizon = self.paths.params.horizon.unwrap_or(self.params.horizon);
        let by_regret = self.params.coordinate == Coordinate::Assign;
        // A taxi given a new plan gives up the claim its old one carried into this
        // forecast, all before any is served: none competes with a plan given up.
        for a in asks {
            if !self.plans.extends(a.taxi, a.from) {
                self.carried.give_up(a.taxi, &mut self.paths.table);
            }
        }
        let mut out: Vec<Option<Recommendation>> = vec![None; asks.len()];
        let mut askers = Vec::with_capacity(asks.len());
        let mut searches = 0;
        for (i, a) in asks.iter().enumerate() {
            let start_time = (a.at - t0).clamp(0.0, self.params.horizon);
            let step = (start_time / self.paths.table.dt()).floor() as usize;
            let mut candidates = Vec::new();
            let mut why = PathError::NoMove;
            for &first in ctx.net.successors(a.from) {
                searches += 1;
                match self.search_turn(ctx, a, first, start_time)? {
                    Ok(c) => candidates.push(c),
                    // A turn back onto the path's start node: no candidate.
                    Err(e) => {
                        if !matches!(why, PathError::NoCandidate { .. }) {
                            why = e;
                        }
                    }
                }
            }
            if candidates.is_empty() {
                out[i] = Some(Recommendation::none(why.to_string()));
            }
            askers.push(Asker {
                step,
                start_time,
                candidates,
                read_at: 0,
                since: self.idle_since.since(a.taxi),
            });
        }
        let key = |i: usize, x: &Asker| {
            let (best, regret) = x.regret(horizon);
            Key {
                urgency: if by_regret { regret } else { -best },
                best,
                since: x.since,
                at: asks[i].at,
                from: asks[i].from,
                index: i,
            }
        };
        let mut queue: BinaryHeap<Key> = askers
            .iter()
            .enumerate()
            .filter(|(_, x)| !x.candidates.is_empty())
            .map(|(i, x)| key(i, x))
            .collect();
        // Per edge, the claim count when a claim of this step last crossed it.
        let mut touched = vec![0u64; ctx.net.num_edges()];
        let mut claims = 0u64;
        let mut served = Vec::with_capacity(queue.len());
        while let Some(top) = queue.pop() {
            let i = top.index;
            let x = &mut askers[i];
            let read_at = x.read_at;
            let stale: Vec<usize> = (0..x.candidates.len())
                .filter(|&c| {
                    x.candidates[c]
                        .edges
                        .iter()
                        .any(|e| touched[e.ix()] > read_at)
                })
                .collect();
            if !stale.is_empty() {
                // Claims only take passengers, so a candidate whose edges no claim
                // crossed is still the best through its turn; the others are
                // searched again on the table as it is now.
                let (a, start_time) = (&asks[i], x.start_time);
                let mut fresh = Vec::with_capacity(stale.len());
                for &c in &stale {
                    let first = askers[i].candidates[c].edges[0];
                    searches += 1;
                    fresh.push((c, self.search_turn(ctx, a, first, start_time)?));
                }
                let x = &mut askers[i];
                for (c, found) in fresh.into_iter().rev() {
                    match found {
                        Ok(new) => x.candidates[c] = new,
                        Err(_) => {
                            x.candidates.swap_remove(c);
                        }
                    }
                }
                x.read_at = claims;
                if !x.candidates.is_empty() {
                    queue.push(key(i, x));
                } else {
                    out[i] = Some(Recommendation::none(PathError::NoMove.to_string()));
                }
                continue;
            }
            let Some(b) = x.best() else { continue };
            let Candidate { edges, value } = x.candidates.swap_remove(b);
            x.candidates.clear();
            let a = &asks[i];
            self.take(ctx, a.taxi, a.from, a.at, x.step, &edges, value);
            claims += 1;
            for e in &edges {
                touched[e.ix()] = claims;
            }
            out[i] = Some(Recommendation::path(edges, Some(value)));
            served.push(i);
        }
        self.cost.queries += searches;
        self.cost.query_seconds += started.elapsed().as_secs_f64();
        // Paths shorter than the ask's minimum extended, in the order served.
        for i in served {
            let rec = out[i].take().expect("served");
            out[i] = Some(self.finish(ctx, &asks[i], rec)?);
        }
        Ok(out
            .into_iter()
            .map(|r| r.unwrap_or_else(|| Recommendation::none("not served")))
            .collect())
    }

    /// The best path of ask `a` through its turn onto `first`, on the table as it
    /// is now: `Ok(Err(_))` where there is none (a turn that leads nowhere within
    /// the depth), `Err` for a failure of the search itself.
    fn search_turn(
        &mut self,
        ctx: &StrategyCtx,
        a: &Ask,
        first: EdgeIdx,
        start_time: f64,
    ) -> Result<Result<Candidate, PathError>, StrategyError> {
        let q = Query {
            start: Start::Via {
                after: a.from,
                first,
            },
            depth: self.params.depth,
            start_time,
        };
        let p = &mut self.paths;
        match p.find(ctx.net, &q, self.params.search) {
            Ok(r) => Ok(Ok(Candidate {
                edges: r.edges,
                value: r.expected_time,
            })),
            Err(e @ (PathError::NoCandidate { .. } | PathError::NoMove)) => Ok(Err(e)),
            Err(source) => Err(StrategyError::Path {
                from: ctx.net.edge(a.from).id.clone(),
                time: a.at,
                source,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demand::Demand;
    use crate::net::{Edge, Network, Node, NodeIdx};
    use crate::path::{evaluate_path, HazardTable};
    use crate::scenario::Scenario;
    use crate::strategy::{AskReason, IdleAt, Snapshot, Stops, Strategy, TaxiIdx, Variant};

    /// A fork where two taxis meet: `a` (taxi A's edge) and `b` (taxi B's) both end
    /// at junction N. From N, `x` (both may take it) has two passengers waiting,
    /// `y` (only A may turn onto it) one, `z` (only B may) none; each leads back
    /// round to A's or B's edge (every edge 200 m at 10 m/s).
    fn fork() -> Network {
        let node = |id: &str, x: f64, y: f64| Node {
            id: id.to_string(),
            x,
            y,
        };
        let nodes = vec![
            node("A0", 0.0, 0.0),
            node("B0", 0.0, 400.0),
            node("N", 200.0, 200.0),
            node("P", 400.0, 200.0),
            node("Q", 200.0, 0.0),
            node("R", 200.0, 400.0),
        ];
        let edge = |id: &str, from: u32, to: u32| Edge {
            id: id.to_string(),
            from: NodeIdx(from),
            to: NodeIdx(to),
            lanes: 1,
            taxi_lane: 0,
            length: if id == "y" { 300.0 } else { 200.0 },
            speed: 10.0,
        };
        let edges = vec![
            edge("a", 0, 2),
            edge("b", 1, 2),
            edge("x", 2, 3),
            edge("y", 2, 4),
            edge("z", 2, 5),
            edge("p1", 3, 0),
            edge("q1", 4, 0),
            edge("r1", 5, 1),
        ];
        let e = EdgeIdx;
        let conns = [
            (e(0), e(2)),
            (e(0), e(3)),
            (e(1), e(2)),
            (e(1), e(4)),
            (e(2), e(5)),
            (e(3), e(6)),
            (e(4), e(7)),
            (e(5), e(0)),
            (e(6), e(0)),
            (e(7), e(1)),
        ];
        Network::from_parts(nodes, edges, &conns).unwrap()
    }

    /// Both taxis' paths from one step's asks (A leaves its edge first, so the
    /// sequential order serves it first), the table before any of them was
    /// claimed, and each path's start step.
    fn ask_together(coordinate: Coordinate) -> (Wgc, HazardTable, Vec<(usize, Vec<EdgeIdx>)>) {
        let net = fork();
        let mut s = Scenario::default();
        // Next to nothing arrives: the waiting passengers are what the taxis compete for.
        s.demand.scale = 1e-6;
        s.demand.hotspots = crate::scenario::EdgePick::Count(0);
        s.demand.cold = crate::scenario::EdgePick::Count(0);
        let demand = Demand::resolve(&s, &net, "fork").unwrap();
        let mut p = s.strategy.wgc.clone();
        p.coordinate = coordinate;
        let mut wgc = Wgc::new(Variant::Improved, &p, &net, &demand, Stops::default()).unwrap();
        let ne = net.num_edges();
        let tt: Vec<f64> = net.edges().iter().map(|e| e.free_flow_time()).collect();
        let ctx = StrategyCtx {
            net: &net,
            demand: &demand,
            travel_time: &tt,
            now: 0.0,
        };
        let mut waiting = vec![0; ne];
        waiting[2] = 1;
        waiting[3] = 1;
        let taxis = [(EdgeIdx(0), 1.0), (EdgeIdx(1), 2.0)];
        let mut snap = Snapshot {
            time: 0.0,
            idle_on_edge: vec![0; ne],
            waiting_on_edge: waiting,
            travel_time: tt.clone(),
            ..Snapshot::default()
        };
        for (i, &(edge, exit_after)) in taxis.iter().enumerate() {
            snap.idle_on_edge[edge.ix()] += 1;
            snap.idle_exits.push(IdleAt {
                taxi: TaxiIdx(i as u32),
                edge,
                exit_after,
            });
        }
        wgc.observe(&ctx, &snap).unwrap();
        let base = wgc.paths.table.clone();
        let asks: Vec<Ask> = taxis
            .iter()
            .enumerate()
            .map(|(i, &(from, exit))| Ask {
                taxi: TaxiIdx(i as u32),
                from,
                at: exit,
                why: AskReason::BecameIdle,
                min_edges: 1,
            })
            .collect();
        let recs = wgc.recommend(&ctx, &asks).unwrap();
        let t0 = wgc.fc.t0.unwrap();
        let plans = asks
            .iter()
            .zip(recs)
            .map(|(a, r)| {
                let step = ((a.at - t0) / base.dt()).floor() as usize;
                (step, r.path)
            })
            .collect();
        (wgc, base, plans)
    }

    /// The step's objective: the sum over taxis of E[min(T, H)] on its path, each
    /// read on the table with the claims of all the others.
    fn joint(wgc: &Wgc, base: &HazardTable, plans: &[(usize, Vec<EdgeIdx>)]) -> f64 {
        let mu = wgc.params.claim_passengers.then_some(wgc.fc.model.mu);
        let eps = wgc.paths.params.epsilon;
        (0..plans.len())
            .map(|i| {
                let mut t = base.clone();
                for (j, (step, edges)) in plans.iter().enumerate() {
                    if j != i {
                        t.claim(*step, edges, eps, mu);
                    }
                }
                evaluate_path(&t, &wgc.paths.params, plans[i].0, &plans[i].1).1
            })
            .sum()
    }

    #[test]
    fn the_taxi_that_can_dodge_gives_way() {
        let (seq, base, seq_plans) = ask_together(Coordinate::Sequential);
        let (asg, _, asg_plans) = ask_together(Coordinate::Assign);
        let first = |plans: &[(usize, Vec<EdgeIdx>)]| -> Vec<EdgeIdx> {
            plans.iter().map(|(_, p)| p[0]).collect()
        };
        let (x, y) = (EdgeIdx(2), EdgeIdx(3));
        // In sequence, A (first to leave its edge) takes x's one passenger; B, with
        // nothing on its other turn, follows onto x for what is left of it.
        assert_eq!(first(&seq_plans), [x, x]);
        // Jointly, B, whose other turn has nothing on it, has the larger regret and
        // is served first, onto x; A, nearly as well off on y, gives way.
        assert_eq!(first(&asg_plans), [y, x]);
        let (js, ja) = (
            joint(&seq, &base, &seq_plans),
            joint(&asg, &base, &asg_plans),
        );
        assert!(
            ja < js - 30.0,
            "the step's sum of E[min(T, H)]: assign {ja:.1} s, sequential {js:.1} s"
        );
    }

    fn asker(values: &[f64]) -> Asker {
        Asker {
            step: 0,
            start_time: 0.0,
            candidates: values
                .iter()
                .enumerate()
                .map(|(i, &value)| Candidate {
                    edges: vec![EdgeIdx(i as u32)],
                    value,
                })
                .collect(),
            read_at: 0,
            since: 0.0,
        }
    }

    #[test]
    fn regret_is_the_second_best_turn_less_the_best() {
        assert_eq!(asker(&[40.0, 10.0, 25.0]).regret(300.0), (10.0, 15.0));
        // One turn: the horizon is its second best.
        assert_eq!(asker(&[120.0]).regret(300.0), (120.0, 180.0));
        assert_eq!(asker(&[10.0, 10.0]).regret(300.0), (10.0, 0.0));
        // Ties between equal values go to the fewer edges, then the smaller ones.
        let mut x = asker(&[10.0, 10.0]);
        x.candidates[0].edges.push(EdgeIdx(9));
        assert_eq!(x.best(), Some(1));
    }

    #[test]
    fn the_queue_serves_the_most_urgent_then_the_best_then_the_longest_idle() {
        let k = |urgency, best, since, index| Key {
            urgency,
            best,
            since,
            at: 0.0,
            from: EdgeIdx(0),
            index,
        };
        let mut q: BinaryHeap<Key> = [
            k(5.0, 50.0, 0.0, 0),
            k(9.0, 80.0, 0.0, 1),
            k(5.0, 20.0, 3.0, 2),
            k(5.0, 20.0, 1.0, 3),
        ]
        .into_iter()
        .collect();
        let order: Vec<usize> = std::iter::from_fn(|| q.pop().map(|x| x.index)).collect();
        assert_eq!(order, [1, 3, 2, 0]);
    }
}
