//! Synthetic square grids, for tests and benchmarks that must not depend on a file.

use super::{Edge, EdgeIdx, NetError, Network, Node, NodeIdx};

impl Network {
    /// An `n` x `n` grid of junctions `x{col}y{row}`, joined both ways by edges
    /// `x{c}y{r}-x{c'}y{r'}` of `length` metres at `speed` m/s. Every turn at a
    /// junction is a connection except the U-turn back onto the reverse edge, unless
    /// `u_turns` is set.
    pub fn grid(n: usize, length: f64, speed: f64, u_turns: bool) -> Result<Network, NetError> {
        if n < 2 {
            return Err(NetError::Invalid(format!(
                "a grid needs at least 2x2 junctions, not {n}x{n}"
            )));
        }
        let name = |c: usize, r: usize| format!("x{c}y{r}");
        let nodes: Vec<Node> = (0..n * n)
            .map(|i| Node {
                id: name(i % n, i / n),
                x: (i % n) as f64 * length,
                y: (i / n) as f64 * length,
            })
            .collect();
        let mut edges = Vec::new();
        for r in 0..n {
            for c in 0..n {
                let a = r * n + c;
                let mut link = |b: usize| {
                    for (f, t) in [(a, b), (b, a)] {
                        edges.push(Edge {
                            id: format!("{}-{}", nodes[f].id, nodes[t].id),
                            from: NodeIdx(f as u32),
                            to: NodeIdx(t as u32),
                            lanes: 1,
                            taxi_lane: 0,
                            length,
                            speed,
                        });
                    }
                };
                if c + 1 < n {
                    link(a + 1);
                }
                if r + 1 < n {
                    link(a + n);
                }
            }
        }
        let mut into: Vec<Vec<usize>> = vec![Vec::new(); n * n];
        for (i, e) in edges.iter().enumerate() {
            into[e.from.ix()].push(i);
        }
        let mut conns = Vec::new();
        for (i, e) in edges.iter().enumerate() {
            for &j in &into[e.to.ix()] {
                if u_turns || edges[j].to != e.from {
                    conns.push((EdgeIdx(i as u32), EdgeIdx(j as u32)));
                }
            }
        }
        Network::from_parts(nodes, edges, &conns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_counts_and_turns() {
        let g = Network::grid(10, 400.0, 13.89, false).unwrap();
        assert_eq!(g.num_nodes(), 100);
        assert_eq!(g.num_edges(), 2 * 2 * 10 * 9);
        // An edge into an interior junction has 3 onward turns without U-turns.
        let e = g.edge_by_id("x4y5-x5y5").unwrap();
        assert_eq!(g.successors(e).len(), 3);
        let corner = g.node_by_id("x0y0").unwrap();
        assert_eq!(g.out_edges(corner).len(), 2);
        assert_eq!(g.in_edges(corner).len(), 2);
        let u = Network::grid(3, 100.0, 10.0, true).unwrap();
        let e = u.edge_by_id("x0y1-x1y1").unwrap();
        assert_eq!(u.successors(e).len(), 4);
        assert!(Network::grid(1, 1.0, 1.0, false).is_err());
    }
}
