//! Least travel times that respect turns. SUMO forbids some turns at a junction
//! (a connection is missing), so the state of the search is an edge, not a node: a
//! vehicle at the end of edge `a` can go on only along `successors(a)`. Edge costs
//! come from a closure, as in petgraph, so the same search serves free-flow times
//! and congested estimates.
//!
//! Two questions, both answered by Dijkstra over the CSR turn lists in
//! O((E + turns) log E), with one reusable [`Dijkstra`] workspace:
//! - forward, [`Dijkstra::from_origin`]: from a node or from the end of an edge,
//!   the least time to reach every node;
//! - backward, [`Dijkstra::to_node`]: for one target node `u`, the least time from
//!   the end of every edge `e` to reach `u`. This is the paper's trip duration
//!   tau_eu (a passenger picked up on `e` travels to `u`) for a few popular
//!   destinations, without an all-pairs matrix;
//! - backward from a set of edges, [`Dijkstra::to_edges`]: the least time from
//!   every edge to the nearest of them (the hotspot baseline's guide), over the
//!   turns a caller allows.

use super::{EdgeIdx, Network, NodeIdx};

/// Where a forward search starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// Standing at a junction: any edge leaving it may be taken.
    Node(NodeIdx),
    /// At the end of an edge: only its successors (SUMO connections) may be taken.
    Edge(EdgeIdx),
}

/// Free-flow travel time of each edge (length / speed), the usual cost.
pub fn free_flow(net: &Network) -> impl Fn(EdgeIdx) -> f64 + '_ {
    move |e| net.edge(e).free_flow_time()
}

/// A heap entry: the time an edge is reached at, and the edge.
#[derive(Debug, Clone, Copy)]
struct Entry {
    time: f64,
    edge: u32,
}

/// Dijkstra's queue: a radix heap (Ahuja, Mehlhorn, Orlin and Tarjan), which
/// needs what Dijkstra's search with non-negative costs guarantees, that nothing
/// is pushed below the last time popped. The times' bits order as the times do
/// (non-negative IEEE doubles), and an entry lives in the bucket of the highest
/// bit in which it differs from the last time popped, so a pop moves each entry
/// down at most 64 times in all instead of sifting a binary heap: on Luxembourg
/// City's drop-off searches the binary heap's pops were a quarter of the
/// controller. It pops the same times in the same order as any exact priority
/// queue; entries of equal time may come out in another order, which changes no
/// search's result (each edge's time is the least over its predecessors).
#[derive(Debug, Clone, Default)]
struct RadixHeap {
    /// The bits of the last time popped (0 before the first pop).
    last: u64,
    len: usize,
    buckets: Vec<Vec<(u64, u32)>>,
}

impl RadixHeap {
    fn key(time: f64) -> u64 {
        // +0.0 for -0.0, whose sign bit would sort it last.
        (time + 0.0).to_bits()
    }

    fn bucket(&self, key: u64) -> usize {
        (u64::BITS - (key ^ self.last).leading_zeros()) as usize
    }

    fn clear(&mut self) {
        self.last = 0;
        self.len = 0;
        for b in &mut self.buckets {
            b.clear();
        }
    }

    fn push(&mut self, e: Entry) {
        if self.buckets.is_empty() {
            self.buckets.resize_with(u64::BITS as usize + 1, Vec::new);
        }
        // A time below the last popped cannot come from a search with
        // non-negative costs; held at the last, it still comes out, next.
        let key = Self::key(e.time).max(self.last);
        let b = self.bucket(key);
        self.buckets[b].push((key, e.edge));
        self.len += 1;
    }

    fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        if self.buckets[0].is_empty() {
            let i = (1..self.buckets.len())
                .find(|&i| !self.buckets[i].is_empty())
                .expect("a non-empty heap has a non-empty bucket");
            let moved = std::mem::take(&mut self.buckets[i]);
            self.last = moved.iter().map(|x| x.0).min().expect("not empty");
            for &(key, edge) in &moved {
                let b = self.bucket(key);
                self.buckets[b].push((key, edge));
            }
            // Keep the emptied bucket's allocation.
            let mut moved = moved;
            moved.clear();
            self.buckets[i] = moved;
        }
        let (key, edge) = self.buckets[0].pop().expect("bucket 0 holds the least");
        self.len -= 1;
        Some(Entry {
            time: f64::from_bits(key),
            edge,
        })
    }
}

/// Reusable buffers for the searches: after the first call on a network, a search
/// allocates nothing. Results are slices into the workspace, valid until the next
/// search.
#[derive(Debug, Default, Clone)]
pub struct Dijkstra {
    edge_time: Vec<f64>,
    node_time: Vec<f64>,
    heap: RadixHeap,
    /// Per edge, the search in which it was last a target of
    /// [`Dijkstra::to_node_for`] (compared with `search`, so never cleared).
    wanted: Vec<u32>,
    search: u32,
}

impl Dijkstra {
    pub fn new(net: &Network) -> Self {
        Dijkstra {
            edge_time: vec![f64::INFINITY; net.num_edges()],
            node_time: vec![f64::INFINITY; net.num_nodes()],
            heap: RadixHeap::default(),
            wanted: vec![0; net.num_edges()],
            search: 0,
        }
    }

    fn reset(&mut self, net: &Network) {
        self.edge_time.clear();
        self.edge_time.resize(net.num_edges(), f64::INFINITY);
        self.node_time.clear();
        self.node_time.resize(net.num_nodes(), f64::INFINITY);
        self.heap.clear();
    }

    fn offer(&mut self, e: EdgeIdx, time: f64) {
        if time < self.edge_time[e.ix()] {
            self.edge_time[e.ix()] = time;
            self.heap.push(Entry { time, edge: e.0 });
        }
    }

    /// Least time from `origin` to every node, indexed by [`NodeIdx::ix`]
    /// (`f64::INFINITY` where unreachable; 0 at the origin node, or at the end
    /// node of the origin edge). `cost(e)` is the time to traverse `e`, finite and
    /// non-negative. Afterwards [`Dijkstra::edge_times`] holds the least time to
    /// reach the end of each edge.
    pub fn from_origin(
        &mut self,
        net: &Network,
        origin: Origin,
        cost: impl Fn(EdgeIdx) -> f64,
    ) -> &[f64] {
        self.reset(net);
        match origin {
            Origin::Node(s) => {
                self.node_time[s.ix()] = 0.0;
                for &e in net.out_edges(s) {
                    self.offer(e, cost(e));
                }
            }
            Origin::Edge(e) => self.offer(e, 0.0),
        }
        while let Some(Entry { time, edge }) = self.heap.pop() {
            let e = EdgeIdx(edge);
            if time > self.edge_time[e.ix()] {
                continue; // A stale entry: e was reached sooner.
            }
            // Edges settle in order of time, so the first to reach a node sets it.
            let v = net.edge(e).to.ix();
            if time < self.node_time[v] {
                self.node_time[v] = time;
            }
            for &next in net.successors(e) {
                let c = cost(next);
                debug_assert!(c >= 0.0, "edge costs must be non-negative, got {c}");
                self.offer(next, time + c);
            }
        }
        &self.node_time
    }

    /// For target node `u`: for every edge `e`, the least time from the end of `e`
    /// to reach `u` (0 for the edges entering `u`; `f64::INFINITY` if `u` cannot be
    /// reached from `e`), indexed by [`EdgeIdx::ix`]. Add `cost(e)` for the time
    /// from the start of `e`. The search runs over the reversed turns.
    pub fn to_node(&mut self, net: &Network, u: NodeIdx, cost: impl Fn(EdgeIdx) -> f64) -> &[f64] {
        // No edges to wait for and no reach: the search runs to its end.
        self.to_node_for(net, u, &[], f64::INFINITY, cost)
    }

    /// [`Dijkstra::to_node`], stopped once every edge of `from` is settled (with
    /// none, never) or the search has passed `reach` seconds: an edge of `from` whose time is at
    /// most `reach` has its exact time, one whose time shows more than `reach`
    /// is further than that (by how much is not known), and the other edges'
    /// times may be too large or infinite. The market's snapshot asks it for the
    /// edges its busy taxis bound for `u` are on, and only as far as the forecast
    /// looks: at 10 000 taxis a search per drop-off junction run to the end was a
    /// sixth of the controller's CPU on grid20 and two fifths on Luxembourg.
    pub fn to_node_for(
        &mut self,
        net: &Network,
        u: NodeIdx,
        from: &[EdgeIdx],
        reach: f64,
        cost: impl Fn(EdgeIdx) -> f64,
    ) -> &[f64] {
        self.reset(net);
        self.wanted.resize(net.num_edges(), 0);
        self.search = self.search.wrapping_add(1);
        if self.search == 0 {
            self.wanted.fill(0);
            self.search = 1;
        }
        let mut left = 0usize;
        for &e in from {
            if self.wanted[e.ix()] != self.search {
                self.wanted[e.ix()] = self.search;
                left += 1;
            }
        }
        for &e in net.in_edges(u) {
            self.offer(e, 0.0);
        }
        while let Some(Entry { time, edge }) = self.heap.pop() {
            let e = EdgeIdx(edge);
            if time > self.edge_time[e.ix()] {
                continue;
            }
            if time > reach {
                break; // every edge within reach is settled
            }
            // Popped at its own time: settled, as every edge popped before it.
            if self.wanted[e.ix()] == self.search {
                left -= 1;
                if left == 0 {
                    break;
                }
            }
            // From the end of p, turning into e costs e's traversal, then e's time.
            let via = time + cost(e);
            for &p in net.predecessors(e) {
                self.offer(p, via);
            }
        }
        &self.edge_time
    }

    /// For a set of target edges: for every edge `e`, the least time from entering
    /// `e` to entering one of `targets` (0 for a target; `f64::INFINITY` where none
    /// can be reached), taking only the turns `turn_ok(from, to)` allows. The
    /// search runs over the reversed turns from all targets at once.
    pub fn to_edges(
        &mut self,
        net: &Network,
        targets: &[EdgeIdx],
        cost: impl Fn(EdgeIdx) -> f64,
        mut turn_ok: impl FnMut(EdgeIdx, EdgeIdx) -> bool,
    ) -> &[f64] {
        self.reset(net);
        for &t in targets {
            self.offer(t, 0.0);
        }
        while let Some(Entry { time, edge }) = self.heap.pop() {
            let s = EdgeIdx(edge);
            if time > self.edge_time[s.ix()] {
                continue;
            }
            for &p in net.predecessors(s) {
                if turn_ok(p, s) {
                    self.offer(p, time + cost(p));
                }
            }
        }
        &self.edge_time
    }

    /// Lower bounds on [`Dijkstra::to_node`]'s times at `cost` (ALT: landmarks and
    /// the triangle inequality), for a caller that needs only the times within
    /// some reach and can skip a search whose targets are all provably beyond it.
    /// Two searches per landmark over the whole network.
    pub fn landmarks(&mut self, net: &Network, cost: impl Fn(EdgeIdx) -> f64) -> Landmarks {
        let mut lm = Landmarks::default();
        for l in landmark_nodes(net, LANDMARKS) {
            lm.to.push(self.to_node(net, l, &cost).to_vec());
            self.from_origin(net, Origin::Node(l), &cost);
            lm.from.push(self.edge_times().to_vec());
        }
        lm
    }

    /// Per edge, the result of the last search: for [`Dijkstra::from_origin`] the
    /// least time to reach the end of the edge; for [`Dijkstra::to_node`] the least
    /// time from its end to the target; for [`Dijkstra::to_edges`] the least time
    /// from entering it to entering a target.
    pub fn edge_times(&self) -> &[f64] {
        &self.edge_time
    }
}

/// Landmarks per network for [`Dijkstra::landmarks`].
pub const LANDMARKS: usize = 8;

/// Per landmark L, the least time from the end of every edge to L and from L to the
/// end of every edge, at one set of costs.
#[derive(Debug, Clone, Default)]
pub struct Landmarks {
    to: Vec<Vec<f64>>,
    from: Vec<Vec<f64>>,
}

impl Landmarks {
    /// A lower bound on the least time from the end of `e` to node `u` (what
    /// [`Dijkstra::to_node`] gives `e`): with x the last edge of that path, into
    /// `u`, d(e, L) <= d(e, u) + d(x, L) and d(L, x) <= d(L, e) + d(e, u), for every
    /// landmark L, whatever the turns allowed. 0 where no landmark tells.
    pub fn lower_bound(&self, net: &Network, e: EdgeIdx, u: NodeIdx) -> f64 {
        let into = net.in_edges(u);
        let mut lb = 0.0f64;
        for (to, from) in self.to.iter().zip(&self.from) {
            let a = to[e.ix()];
            let b = into
                .iter()
                .map(|x| to[x.ix()])
                .fold(f64::NEG_INFINITY, f64::max);
            if a.is_finite() && b.is_finite() {
                lb = lb.max(a - b);
            }
            let c = into
                .iter()
                .map(|x| from[x.ix()])
                .fold(f64::INFINITY, f64::min);
            let f = from[e.ix()];
            if c.is_finite() && f.is_finite() {
                lb = lb.max(c - f);
            }
        }
        lb
    }
}

/// `k` junctions spread over the network's extent: each the farthest (in the
/// plane) from those chosen before, the first the farthest from the centre.
/// Deterministic (ties to the lower index).
fn landmark_nodes(net: &Network, k: usize) -> Vec<NodeIdx> {
    let nodes = net.nodes();
    if nodes.is_empty() {
        return Vec::new();
    }
    let n = nodes.len() as f64;
    let (cx, cy) = nodes
        .iter()
        .fold((0.0, 0.0), |(x, y), v| (x + v.x / n, y + v.y / n));
    let d2 = |i: usize, x: f64, y: f64| (nodes[i].x - x).powi(2) + (nodes[i].y - y).powi(2);
    let farthest = |near: &[f64]| {
        (0..nodes.len()).fold(0, |best, i| if near[i] > near[best] { i } else { best })
    };
    // First the farthest from the centre, then each the farthest from the chosen.
    let centre: Vec<f64> = (0..nodes.len()).map(|i| d2(i, cx, cy)).collect();
    let mut out = vec![NodeIdx(farthest(&centre) as u32)];
    let first = &nodes[out[0].ix()];
    let mut near: Vec<f64> = (0..nodes.len()).map(|i| d2(i, first.x, first.y)).collect();
    while out.len() < k.min(nodes.len()) {
        let next = farthest(&near);
        out.push(NodeIdx(next as u32));
        let (x, y) = (nodes[next].x, nodes[next].y);
        for (i, m) in near.iter_mut().enumerate() {
            *m = m.min(d2(i, x, y));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{Edge, Node};

    #[test]
    fn the_radix_heap_pops_in_order_of_time() {
        // A Dijkstra-like sequence: each push at or after the last time popped.
        let mut h = RadixHeap::default();
        let mut popped = Vec::new();
        let mut x = 12345u64;
        let mut rand = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as f64 / (1u64 << 31) as f64
        };
        h.push(Entry { time: 0.0, edge: 0 });
        h.push(Entry {
            time: -0.0,
            edge: 1,
        });
        let mut last = 0.0;
        let mut edge = 2;
        while let Some(e) = h.pop() {
            assert!(e.time >= last, "{} after {last}", e.time);
            last = e.time;
            popped.push(e.time);
            for _ in 0..3 {
                if edge < 5000 {
                    // Ties included: a cost of 0 now and then.
                    let c = if rand() < 0.1 { 0.0 } else { rand() * 50.0 };
                    h.push(Entry {
                        time: last + c,
                        edge,
                    });
                    edge += 1;
                }
            }
        }
        assert_eq!(popped.len(), 5000);
        let mut sorted = popped.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(popped, sorted);
    }

    #[test]
    fn landmarks_never_bound_above_the_true_time() {
        let g = Network::grid(7, 100.0, 10.0, false).unwrap();
        // Uneven costs; the landmarks spread over the grid's corners and sides.
        let cost = |e: EdgeIdx| 3.0 + (e.ix() * 7919 % 17) as f64;
        let mut d = Dijkstra::new(&g);
        let lm = d.landmarks(&g, cost);
        assert_eq!(lm.to.len(), LANDMARKS);
        let mut tight = 0;
        for u in 0..g.num_nodes() {
            let u = NodeIdx(u as u32);
            let truth = d.to_node(&g, u, cost).to_vec();
            for e in 0..g.num_edges() {
                let e = EdgeIdx(e as u32);
                let lb = lm.lower_bound(&g, e, u);
                assert!(lb <= truth[e.ix()] + 1e-9, "{lb} > {}", truth[e.ix()]);
                if truth[e.ix()] > 0.0 && lb >= 0.5 * truth[e.ix()] {
                    tight += 1;
                }
            }
        }
        // Not a bound of 0 everywhere: it is worth the searches it costs.
        assert!(tight > g.num_nodes() * g.num_edges() / 4, "{tight}");
    }

    #[test]
    fn grid_corner_to_corner_is_manhattan() {
        let g = Network::grid(5, 100.0, 10.0, false).unwrap();
        let mut d = Dijkstra::new(&g);
        let a = g.node_by_id("x0y0").unwrap();
        let b = g.node_by_id("x4y4").unwrap();
        let times = d.from_origin(&g, Origin::Node(a), free_flow(&g));
        assert_eq!(times[a.ix()], 0.0);
        assert!((times[b.ix()] - 8.0 * 10.0).abs() < 1e-9);
        let back = d.to_node(&g, b, free_flow(&g));
        let e = g.edge_by_id("x0y1-x0y0").unwrap();
        // From the end of x0y1-x0y0 (at x0y0) to x4y4: 8 blocks.
        assert!((back[e.ix()] - 80.0).abs() < 1e-9);
        let last = g.edge_by_id("x4y3-x4y4").unwrap();
        assert_eq!(back[last.ix()], 0.0);
    }

    /// A forbidden turn forces a detour that node-based Dijkstra would miss.
    #[test]
    fn a_missing_connection_forces_a_detour() {
        let node = |id: &str| Node {
            id: id.into(),
            x: 0.0,
            y: 0.0,
        };
        let edge = |id: &str, from: u32, to: u32, length: f64| Edge {
            id: id.into(),
            from: NodeIdx(from),
            to: NodeIdx(to),
            lanes: 1,
            taxi_lane: 0,
            length,
            speed: 1.0,
        };
        // A -ab-> B -bc-> C, but the turn ab -> bc is forbidden; the detour goes
        // B -bd-> D -db-> B, then bc.
        let nodes = vec![node("A"), node("B"), node("C"), node("D")];
        let edges = vec![
            edge("ab", 0, 1, 1.0),
            edge("bc", 1, 2, 1.0),
            edge("bd", 1, 3, 5.0),
            edge("db", 3, 1, 5.0),
        ];
        let turns = [
            (EdgeIdx(0), EdgeIdx(2)),
            (EdgeIdx(2), EdgeIdx(3)),
            (EdgeIdx(3), EdgeIdx(1)),
        ];
        let net = Network::from_parts(nodes, edges, &turns).unwrap();
        let mut d = Dijkstra::new(&net);
        let t = d.from_origin(&net, Origin::Node(NodeIdx(0)), free_flow(&net));
        assert_eq!(t[2], 1.0 + 5.0 + 5.0 + 1.0);
        // From the end of db (at B) the turn into bc is allowed: one edge.
        let t = d.from_origin(&net, Origin::Edge(EdgeIdx(3)), free_flow(&net));
        assert_eq!(t[2], 1.0);
        assert_eq!(t[0], f64::INFINITY);
        let back = d.to_node(&net, NodeIdx(2), free_flow(&net));
        assert_eq!(back[0], 5.0 + 5.0 + 1.0);
        assert_eq!(back[1], 0.0);
    }

    /// Stopped early, the search still gives its targets the times of the full
    /// one, for any set of targets, repeats included; with a reach, those
    /// within it.
    #[test]
    fn a_search_stopped_at_its_targets_gives_them_the_full_times() {
        let g = Network::grid(6, 100.0, 10.0, false).unwrap();
        // Uneven costs, so that the order of settling is not the grid's.
        let cost = |e: EdgeIdx| 5.0 + (e.ix() * 7919 % 13) as f64;
        let mut full = Dijkstra::new(&g);
        let mut part = Dijkstra::new(&g);
        for u in 0..g.num_nodes() {
            let u = NodeIdx(u as u32);
            let want = full.to_node(&g, u, cost).to_vec();
            for k in [1usize, 3, 17, g.num_edges()] {
                let from: Vec<EdgeIdx> = (0..k)
                    .map(|i| EdgeIdx(((i * 31 + u.ix() * 11) % g.num_edges()) as u32))
                    .chain([EdgeIdx(0)])
                    .collect();
                let got = part.to_node_for(&g, u, &from, f64::INFINITY, cost);
                for e in &from {
                    assert_eq!(got[e.ix()], want[e.ix()], "{u:?}, {k} targets, edge {e:?}");
                }
                // Within reach exact, beyond it shown beyond.
                let reach = 60.0;
                let got = part.to_node_for(&g, u, &from, reach, cost);
                for e in &from {
                    let (g, w) = (got[e.ix()], want[e.ix()]);
                    if w <= reach {
                        assert_eq!(g, w, "{u:?}, {k} targets, edge {e:?} within reach");
                    } else {
                        assert!(g > reach, "{u:?}, edge {e:?}: {g} for {w} beyond reach");
                    }
                }
            }
        }
    }
}
