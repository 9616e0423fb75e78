//! Which edges demand may use: the largest set of edges that can all reach each
//! other through SUMO connections. A request between two such edges always has a
//! route, and a taxi that drops off there can always come back.

use crate::net::{EdgeIdx, Network};

/// Marks the edges of the largest strongly connected component of the edge graph
/// (edges are vertices, connections are arcs). Kosaraju's algorithm, iterative so
/// that large city networks cannot overflow the stack.
pub fn largest_scc(net: &Network) -> Vec<bool> {
    let n = net.num_edges();
    // Reverse arcs in CSR form.
    let mut pred_start = vec![0u32; n + 1];
    for e in net.edge_indices() {
        for s in net.successors(e) {
            pred_start[s.ix() + 1] += 1;
        }
    }
    for i in 0..n {
        pred_start[i + 1] += pred_start[i];
    }
    let mut fill = pred_start.clone();
    let mut pred = vec![0u32; pred_start[n] as usize];
    for e in net.edge_indices() {
        for s in net.successors(e) {
            pred[fill[s.ix()] as usize] = e.0;
            fill[s.ix()] += 1;
        }
    }

    // Pass 1: finish order of a depth-first search on the forward arcs.
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut stack: Vec<(u32, usize)> = Vec::new();
    for root in 0..n as u32 {
        if seen[root as usize] {
            continue;
        }
        seen[root as usize] = true;
        stack.push((root, 0));
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            let succ = net.successors(EdgeIdx(v));
            if let Some(&s) = succ.get(*next) {
                *next += 1;
                if !seen[s.ix()] {
                    seen[s.ix()] = true;
                    stack.push((s.0, 0));
                }
            } else {
                order.push(v);
                stack.pop();
            }
        }
    }

    // Pass 2: components on the reverse arcs, in reverse finish order.
    let mut comp = vec![u32::MAX; n];
    let mut sizes: Vec<usize> = Vec::new();
    let mut todo: Vec<u32> = Vec::new();
    for &root in order.iter().rev() {
        if comp[root as usize] != u32::MAX {
            continue;
        }
        let c = sizes.len() as u32;
        let mut size = 0;
        comp[root as usize] = c;
        todo.push(root);
        while let Some(v) = todo.pop() {
            size += 1;
            let (a, b) = (pred_start[v as usize], pred_start[v as usize + 1]);
            for &p in &pred[a as usize..b as usize] {
                if comp[p as usize] == u32::MAX {
                    comp[p as usize] = c;
                    todo.push(p);
                }
            }
        }
        sizes.push(size);
    }
    // The first largest component wins ties, so the result is deterministic.
    let best = sizes
        .iter()
        .enumerate()
        .fold(
            (0usize, 0usize),
            |acc, (i, &s)| if s > acc.1 { (i, s) } else { acc },
        )
        .0 as u32;
    comp.iter()
        .map(|&c| c == best && !sizes.is_empty())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{Edge, Node, NodeIdx};

    #[test]
    fn grid_is_one_component() {
        let g = Network::grid(4, 100.0, 10.0, false).unwrap();
        assert!(largest_scc(&g).iter().all(|&b| b));
    }

    #[test]
    fn dangling_edge_is_excluded() {
        // A two-way pair a<->b plus a one-way spur b->c that leads nowhere.
        let nodes = ["a", "b", "c"]
            .iter()
            .enumerate()
            .map(|(i, id)| Node {
                id: id.to_string(),
                x: i as f64,
                y: 0.0,
            })
            .collect();
        let edge = |id: &str, f: u32, t: u32| Edge {
            id: id.into(),
            from: NodeIdx(f),
            to: NodeIdx(t),
            lanes: 1,
            length: 10.0,
            speed: 10.0,
        };
        let edges = vec![edge("ab", 0, 1), edge("ba", 1, 0), edge("bc", 1, 2)];
        let conns = [
            (EdgeIdx(0), EdgeIdx(1)),
            (EdgeIdx(1), EdgeIdx(0)),
            (EdgeIdx(0), EdgeIdx(2)),
        ];
        let net = Network::from_parts(nodes, edges, &conns).unwrap();
        assert_eq!(largest_scc(&net), vec![true, true, false]);
    }
}
