//! Which edges can reach each other through SUMO connections: strongly connected
//! components of the edge graph (a turn is an arc from one edge to the next), and
//! the restriction of a network to its largest component. A taxi cruising inside
//! that component can always get back to any edge of it; an edge outside it is a
//! trap (a dead end without a turnaround) or unreachable.

use super::{Edge, EdgeIdx, Network, Node, NodeIdx};

/// The strongly connected components of a network's edge graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Component number of each edge, indexed by [`EdgeIdx::ix`].
    of_edge: Vec<u32>,
    /// Number of edges in each component.
    sizes: Vec<usize>,
}

impl Components {
    pub fn count(&self) -> usize {
        self.sizes.len()
    }
    /// The component `e` belongs to.
    pub fn of(&self, e: EdgeIdx) -> u32 {
        self.of_edge[e.ix()]
    }
    /// The number of edges in each component.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    /// The largest component; among equals, the one holding the lowest edge index,
    /// so the choice does not depend on the order Tarjan completes components in.
    pub fn largest(&self) -> Option<u32> {
        let size = self.largest_size();
        self.of_edge
            .iter()
            .copied()
            .find(|&c| self.sizes[c as usize] == size)
    }
    pub fn largest_size(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }
}

const UNSEEN: u32 = u32::MAX;

/// Tarjan's bookkeeping over edges.
struct Tarjan {
    index: Vec<u32>,
    low: Vec<u32>,
    on_stack: Vec<bool>,
    stack: Vec<u32>,
    /// The explicit call stack: (edge, how many of its successors were visited).
    calls: Vec<(u32, usize)>,
    next: u32,
}

impl Tarjan {
    fn visit(&mut self, v: u32) {
        self.index[v as usize] = self.next;
        self.low[v as usize] = self.next;
        self.next += 1;
        self.stack.push(v);
        self.on_stack[v as usize] = true;
        self.calls.push((v, 0));
    }
}

impl Network {
    /// Tarjan's algorithm, iterative (a city has paths thousands of edges deep, too
    /// deep for recursion), in O(E + turns).
    pub fn strongly_connected_components(&self) -> Components {
        let n = self.num_edges();
        let mut t = Tarjan {
            index: vec![UNSEEN; n],
            low: vec![0; n],
            on_stack: vec![false; n],
            stack: Vec::new(),
            calls: Vec::new(),
            next: 0,
        };
        let mut of_edge = vec![UNSEEN; n];
        let mut sizes = Vec::new();
        for root in 0..n as u32 {
            if t.index[root as usize] != UNSEEN {
                continue;
            }
            t.visit(root);
            while let Some(&(v, i)) = t.calls.last() {
                if let Some(&w) = self.successors(EdgeIdx(v)).get(i) {
                    if let Some(top) = t.calls.last_mut() {
                        top.1 += 1;
                    }
                    let w = w.0 as usize;
                    if t.index[w] == UNSEEN {
                        t.visit(w as u32);
                    } else if t.on_stack[w] {
                        t.low[v as usize] = t.low[v as usize].min(t.index[w]);
                    }
                    continue;
                }
                // All successors of v are done: pass its low link up, and close a
                // component if v is its root.
                t.calls.pop();
                if let Some(&(parent, _)) = t.calls.last() {
                    t.low[parent as usize] = t.low[parent as usize].min(t.low[v as usize]);
                }
                if t.low[v as usize] == t.index[v as usize] {
                    let c = sizes.len() as u32;
                    let mut size = 0;
                    while let Some(w) = t.stack.pop() {
                        t.on_stack[w as usize] = false;
                        of_edge[w as usize] = c;
                        size += 1;
                        if w == v {
                            break;
                        }
                    }
                    sizes.push(size);
                }
            }
        }
        Components { of_edge, sizes }
    }

    /// The network restricted to its largest strongly connected component (see
    /// [`Components::largest`]); the nodes kept are those its edges touch.
    pub fn restrict_to_largest_component(&self, components: &Components) -> Network {
        let Some(largest) = components.largest() else {
            return self.clone();
        };
        self.restrict_to(|e| components.of(e) == largest)
    }

    /// The sub-network of the edges for which `keep` holds, with the turns between
    /// them and the nodes they touch, in the original order.
    pub fn restrict_to(&self, keep: impl Fn(EdgeIdx) -> bool) -> Network {
        let mut new_node: Vec<Option<NodeIdx>> = vec![None; self.num_nodes()];
        let mut new_edge: Vec<Option<EdgeIdx>> = vec![None; self.num_edges()];
        let kept: Vec<EdgeIdx> = self.edge_indices().filter(|&e| keep(e)).collect();
        let mut touched = vec![false; self.num_nodes()];
        for &e in &kept {
            touched[self.edge(e).from.ix()] = true;
            touched[self.edge(e).to.ix()] = true;
        }
        let mut nodes: Vec<Node> = Vec::new();
        for (i, slot) in new_node.iter_mut().enumerate() {
            if touched[i] {
                *slot = Some(NodeIdx(nodes.len() as u32));
                nodes.push(self.nodes()[i].clone());
            }
        }
        let mut edges: Vec<Edge> = Vec::with_capacity(kept.len());
        for &e in &kept {
            let old = self.edge(e);
            new_edge[e.ix()] = Some(EdgeIdx(edges.len() as u32));
            let remap = |n: NodeIdx| new_node[n.ix()].unwrap_or(n);
            edges.push(Edge {
                from: remap(old.from),
                to: remap(old.to),
                ..old.clone()
            });
        }
        let turns: Vec<(EdgeIdx, EdgeIdx)> = self
            .turns()
            .filter_map(|(a, b)| Some((new_edge[a.ix()]?, new_edge[b.ix()]?)))
            .collect();
        // A subset of a valid network is valid: same ids, nodes and turn geometry.
        Network::from_parts(nodes, edges, &turns)
            .unwrap_or_else(|e| panic!("restricting a valid network broke it: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: &str) -> Node {
        Node {
            id: id.into(),
            x: 0.0,
            y: 0.0,
        }
    }
    fn edge(id: &str, from: u32, to: u32) -> Edge {
        Edge {
            id: id.into(),
            from: NodeIdx(from),
            to: NodeIdx(to),
            lanes: 1,
            taxi_lane: 0,
            length: 100.0,
            speed: 10.0,
        }
    }

    /// a <-> b as a loop with U-turns at both ends, plus a dead end d off b.
    #[test]
    fn dead_end_is_its_own_component_and_is_dropped() {
        let nodes = vec![node("A"), node("B"), node("D")];
        let edges = vec![edge("ab", 0, 1), edge("ba", 1, 0), edge("bd", 1, 2)];
        let (ab, ba, bd) = (EdgeIdx(0), EdgeIdx(1), EdgeIdx(2));
        let turns = [(ab, ba), (ba, ab), (ab, bd)];
        let net = Network::from_parts(nodes, edges, &turns).unwrap();
        let c = net.strongly_connected_components();
        assert_eq!(c.count(), 2);
        assert_eq!(c.largest_size(), 2);
        assert_eq!(c.of(ab), c.of(ba));
        assert_ne!(c.of(ab), c.of(bd));
        let r = net.restrict_to_largest_component(&c);
        assert_eq!(r.num_edges(), 2);
        assert_eq!(r.num_nodes(), 2);
        assert!(r.node_by_id("D").is_err());
        let ab = r.edge_by_id("ab").unwrap();
        assert_eq!(r.successors(ab), &[r.edge_by_id("ba").unwrap()]);
        assert_eq!(r.strongly_connected_components().count(), 1);
    }

    #[test]
    fn grid_without_u_turns_is_one_component() {
        let g = Network::grid(4, 100.0, 10.0, false).unwrap();
        let c = g.strongly_connected_components();
        assert_eq!(c.count(), 1);
        assert_eq!(c.largest_size(), g.num_edges());
    }
}
