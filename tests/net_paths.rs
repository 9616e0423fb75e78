//! Turn-respecting Dijkstra and strongly connected components against brute force
//! (Bellman-Ford relaxation and transitive closure) on small random networks.

use proptest::prelude::*;
use wgc_core::net::paths::{Dijkstra, Origin};
use wgc_core::net::{Edge, EdgeIdx, Network, Node, NodeIdx};

/// A random network: up to 6 nodes, up to 14 edges (loops and parallel edges
/// allowed), a random subset of the geometrically possible turns, and a cost per edge.
fn network() -> impl Strategy<Value = (Network, Vec<f64>)> {
    (2usize..7)
        .prop_flat_map(|n| {
            (
                Just(n),
                prop::collection::vec((0..n, 0..n, 0.1f64..10.0), 1..15),
            )
        })
        .prop_flat_map(|(n, raw)| {
            let m = raw.len();
            (
                Just(n),
                Just(raw),
                prop::collection::vec(any::<bool>(), m * m),
            )
        })
        .prop_map(|(n, raw, keep)| {
            let nodes = (0..n)
                .map(|i| Node {
                    id: format!("n{i}"),
                    x: 0.0,
                    y: 0.0,
                })
                .collect();
            let edges: Vec<Edge> = raw
                .iter()
                .enumerate()
                .map(|(i, &(f, t, _))| Edge {
                    id: format!("e{i}"),
                    from: NodeIdx(f as u32),
                    to: NodeIdx(t as u32),
                    lanes: 1,
                    taxi_lane: 0,
                    length: 1.0,
                    speed: 1.0,
                })
                .collect();
            let m = edges.len();
            let mut turns = Vec::new();
            for a in 0..m {
                for b in 0..m {
                    if keep[a * m + b] && edges[a].to == edges[b].from {
                        turns.push((EdgeIdx(a as u32), EdgeIdx(b as u32)));
                    }
                }
            }
            let cost = raw.iter().map(|r| r.2).collect();
            (Network::from_parts(nodes, edges, &turns).unwrap(), cost)
        })
}

/// Least time to the end of each edge, by relaxing every turn |E| times.
fn bellman_ford_forward(net: &Network, cost: &[f64], origin: Origin) -> (Vec<f64>, Vec<f64>) {
    let mut at_end = vec![f64::INFINITY; net.num_edges()];
    let mut node = vec![f64::INFINITY; net.num_nodes()];
    match origin {
        Origin::Node(s) => {
            node[s.ix()] = 0.0;
            for &e in net.out_edges(s) {
                at_end[e.ix()] = at_end[e.ix()].min(cost[e.ix()]);
            }
        }
        Origin::Edge(e) => at_end[e.ix()] = 0.0,
    }
    for _ in 0..net.num_edges() {
        for (a, b) in net.turns() {
            let t = at_end[a.ix()] + cost[b.ix()];
            if t < at_end[b.ix()] {
                at_end[b.ix()] = t;
            }
        }
    }
    for e in net.edge_indices() {
        let v = net.edge(e).to.ix();
        node[v] = node[v].min(at_end[e.ix()]);
    }
    (node, at_end)
}

/// Least time from the end of each edge to node `u`.
fn bellman_ford_backward(net: &Network, cost: &[f64], u: NodeIdx) -> Vec<f64> {
    let mut h = vec![f64::INFINITY; net.num_edges()];
    for &e in net.in_edges(u) {
        h[e.ix()] = 0.0;
    }
    for _ in 0..net.num_edges() {
        for (a, b) in net.turns() {
            let t = cost[b.ix()] + h[b.ix()];
            if t < h[a.ix()] {
                h[a.ix()] = t;
            }
        }
    }
    h
}

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x.is_infinite() && y.is_infinite() && x == y) || (x - y).abs() < 1e-9)
}

proptest! {
    #[test]
    fn dijkstra_matches_bellman_ford((net, cost) in network()) {
        let mut d = Dijkstra::new(&net);
        let c = |e: EdgeIdx| cost[e.ix()];
        // One workspace for every query: reuse must not leak state between them.
        for s in net.node_indices() {
            let (node, at_end) = bellman_ford_forward(&net, &cost, Origin::Node(s));
            let got = d.from_origin(&net, Origin::Node(s), c).to_vec();
            prop_assert!(close(&got, &node), "from {s:?}: {got:?} vs {node:?}");
            prop_assert!(close(d.edge_times(), &at_end));
            let back = bellman_ford_backward(&net, &cost, s);
            let got = d.to_node(&net, s, c);
            prop_assert!(close(got, &back), "to {s:?}: {got:?} vs {back:?}");
        }
        for e in net.edge_indices() {
            let (node, _) = bellman_ford_forward(&net, &cost, Origin::Edge(e));
            let got = d.from_origin(&net, Origin::Edge(e), c);
            prop_assert!(close(got, &node), "from end of {e:?}: {got:?} vs {node:?}");
        }
    }

    #[test]
    fn components_match_transitive_closure((net, _) in network()) {
        let m = net.num_edges();
        // reach[a][b]: b can be reached from a by zero or more turns.
        let mut reach = vec![vec![false; m]; m];
        for (a, row) in reach.iter_mut().enumerate() {
            row[a] = true;
        }
        for (a, b) in net.turns() {
            reach[a.ix()][b.ix()] = true;
        }
        for k in 0..m {
            for i in 0..m {
                for j in 0..m {
                    if reach[i][k] && reach[k][j] {
                        reach[i][j] = true;
                    }
                }
            }
        }
        let c = net.strongly_connected_components();
        prop_assert_eq!(c.sizes().iter().sum::<usize>(), m);
        for a in net.edge_indices() {
            for b in net.edge_indices() {
                let mutual = reach[a.ix()][b.ix()] && reach[b.ix()][a.ix()];
                prop_assert_eq!(c.of(a) == c.of(b), mutual, "edges {:?} {:?}", a, b);
            }
        }
        let r = net.restrict_to_largest_component(&c);
        prop_assert_eq!(r.num_edges(), c.largest_size());
        prop_assert_eq!(r.strongly_connected_components().count(), 1);
    }
}
