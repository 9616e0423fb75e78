//! A small reverse Dijkstra for trip times, kept here until `net` offers one:
//! the least time from the end of every edge to a node, moving only through SUMO
//! connections (so a forbidden turn is never taken).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::net::{Network, NodeIdx};

#[derive(PartialEq)]
struct Item(f64, u32);

impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    // Min-heap on time; times are finite and non-negative, so total_cmp is exact.
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Fills `dist[e]` with the least time from the end of edge `e` to `target`
/// (0 when `e` ends there, infinity when it cannot be reached).
pub(crate) fn time_to_node(net: &Network, edge_time: &[f64], target: NodeIdx, dist: &mut Vec<f64>) {
    let ne = net.num_edges();
    // Predecessors through connections: pred[s] = edges that may turn into s.
    let mut start = vec![0usize; ne + 1];
    for e in net.edge_indices() {
        for s in net.successors(e) {
            start[s.ix() + 1] += 1;
        }
    }
    for i in 0..ne {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut pred = vec![0u32; start[ne]];
    for e in net.edge_indices() {
        for s in net.successors(e) {
            pred[fill[s.ix()]] = e.0;
            fill[s.ix()] += 1;
        }
    }
    dist.clear();
    dist.resize(ne, f64::INFINITY);
    let mut heap = BinaryHeap::new();
    for e in net.in_edges(target) {
        dist[e.ix()] = 0.0;
        heap.push(Item(0.0, e.0));
    }
    while let Some(Item(d, s)) = heap.pop() {
        let s = s as usize;
        if d > dist[s] {
            continue;
        }
        // Reaching the end of s from the end of e costs the whole of s.
        let via = d + edge_time[s];
        for &e in &pred[start[s]..start[s + 1]] {
            if via < dist[e as usize] {
                dist[e as usize] = via;
                heap.push(Item(via, e));
            }
        }
    }
}
