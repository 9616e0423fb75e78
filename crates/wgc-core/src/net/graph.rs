use std::collections::HashMap;

use super::NetError;

/// Dense index of an edge in [`Network::edges`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgeIdx(pub u32);

/// Dense index of a node (SUMO junction) in [`Network::nodes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeIdx(pub u32);

impl EdgeIdx {
    #[inline]
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

impl NodeIdx {
    #[inline]
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// SUMO junction id.
    pub id: String,
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// SUMO edge id.
    pub id: String,
    pub from: NodeIdx,
    pub to: NodeIdx,
    pub lanes: u32,
    /// The rightmost lane that permits taxis (SUMO's lane index): where a taxi
    /// may be given a stop. Lane 0 is often a sidewalk or a bus lane.
    pub taxi_lane: u32,
    /// Metres (the longest lane's length).
    pub length: f64,
    /// Metres per second (the fastest lane's speed limit).
    pub speed: f64,
}

impl Edge {
    /// Free-flow travel time in seconds.
    #[inline]
    pub fn free_flow_time(&self) -> f64 {
        self.length / self.speed
    }
}

/// Nodes, edges and four CSR adjacency lists built once: successor edges of an edge
/// (SUMO connections), predecessor edges (the same turns reversed, for searches
/// toward a target), edges leaving a node and edges entering a node.
#[derive(Debug, Clone)]
pub struct Network {
    nodes: Vec<Node>,
    edges: Vec<Edge>,
    succ_start: Vec<u32>,
    succ: Vec<EdgeIdx>,
    pred_start: Vec<u32>,
    pred: Vec<EdgeIdx>,
    out_start: Vec<u32>,
    out: Vec<EdgeIdx>,
    in_start: Vec<u32>,
    inc: Vec<EdgeIdx>,
    edge_ids: HashMap<String, EdgeIdx>,
    node_ids: HashMap<String, NodeIdx>,
}

fn csr(n: usize, pairs: &mut [(u32, EdgeIdx)]) -> (Vec<u32>, Vec<EdgeIdx>) {
    pairs.sort_unstable();
    let mut start = vec![0u32; n + 1];
    for &(k, _) in pairs.iter() {
        start[k as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    (start, pairs.iter().map(|&(_, e)| e).collect())
}

impl Network {
    /// Builds a network from its parts. `connections` are (from edge, to edge) turns;
    /// duplicates (several lane-to-lane connections between one pair) are merged.
    pub fn from_parts(
        nodes: Vec<Node>,
        edges: Vec<Edge>,
        connections: &[(EdgeIdx, EdgeIdx)],
    ) -> Result<Self, NetError> {
        let (nn, ne) = (nodes.len(), edges.len());
        for e in &edges {
            if e.from.ix() >= nn || e.to.ix() >= nn {
                return Err(NetError::Invalid(format!(
                    "edge {} names a missing node",
                    e.id
                )));
            }
            if !(e.length > 0.0 && e.speed > 0.0 && e.length.is_finite() && e.speed.is_finite()) {
                return Err(NetError::Invalid(format!(
                    "edge {} has length {} and speed {}; both must be positive",
                    e.id, e.length, e.speed
                )));
            }
        }
        let mut conn: Vec<(u32, EdgeIdx)> = Vec::with_capacity(connections.len());
        for &(a, b) in connections {
            if a.ix() >= ne || b.ix() >= ne {
                return Err(NetError::Invalid("connection names a missing edge".into()));
            }
            if edges[a.ix()].to != edges[b.ix()].from {
                return Err(NetError::Invalid(format!(
                    "connection {} -> {} does not meet at a junction",
                    edges[a.ix()].id,
                    edges[b.ix()].id
                )));
            }
            conn.push((a.0, b));
        }
        conn.sort_unstable();
        conn.dedup();
        let mut rev: Vec<(u32, EdgeIdx)> = conn.iter().map(|&(a, b)| (b.0, EdgeIdx(a))).collect();
        let (succ_start, succ) = csr(ne, &mut conn);
        let (pred_start, pred) = csr(ne, &mut rev);
        let mut outs: Vec<(u32, EdgeIdx)> = edges
            .iter()
            .enumerate()
            .map(|(i, e)| (e.from.0, EdgeIdx(i as u32)))
            .collect();
        let (out_start, out) = csr(nn, &mut outs);
        let mut ins: Vec<(u32, EdgeIdx)> = edges
            .iter()
            .enumerate()
            .map(|(i, e)| (e.to.0, EdgeIdx(i as u32)))
            .collect();
        let (in_start, inc) = csr(nn, &mut ins);
        let mut edge_ids = HashMap::with_capacity(ne);
        for (i, e) in edges.iter().enumerate() {
            if edge_ids.insert(e.id.clone(), EdgeIdx(i as u32)).is_some() {
                return Err(NetError::Invalid(format!("duplicate edge id {}", e.id)));
            }
        }
        let mut node_ids = HashMap::with_capacity(nn);
        for (i, n) in nodes.iter().enumerate() {
            if node_ids.insert(n.id.clone(), NodeIdx(i as u32)).is_some() {
                return Err(NetError::Invalid(format!("duplicate junction id {}", n.id)));
            }
        }
        Ok(Network {
            nodes,
            edges,
            succ_start,
            succ,
            pred_start,
            pred,
            out_start,
            out,
            in_start,
            inc,
            edge_ids,
            node_ids,
        })
    }

    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }
    #[inline]
    pub fn edge(&self, e: EdgeIdx) -> &Edge {
        &self.edges[e.ix()]
    }
    #[inline]
    pub fn node(&self, n: NodeIdx) -> &Node {
        &self.nodes[n.ix()]
    }
    pub fn edge_indices(&self) -> impl ExactSizeIterator<Item = EdgeIdx> {
        (0..self.edges.len() as u32).map(EdgeIdx)
    }
    pub fn node_indices(&self) -> impl ExactSizeIterator<Item = NodeIdx> {
        (0..self.nodes.len() as u32).map(NodeIdx)
    }
    /// Edges a vehicle on `e` may turn into (SUMO connections).
    #[inline]
    pub fn successors(&self, e: EdgeIdx) -> &[EdgeIdx] {
        let (a, b) = (self.succ_start[e.ix()], self.succ_start[e.ix() + 1]);
        &self.succ[a as usize..b as usize]
    }
    /// Edges from which a vehicle may turn into `e` (reverse SUMO connections).
    #[inline]
    pub fn predecessors(&self, e: EdgeIdx) -> &[EdgeIdx] {
        let (a, b) = (self.pred_start[e.ix()], self.pred_start[e.ix() + 1]);
        &self.pred[a as usize..b as usize]
    }
    /// Number of distinct (from edge, to edge) turns.
    pub fn num_turns(&self) -> usize {
        self.succ.len()
    }
    /// Every turn as (from edge, to edge), ordered by from edge.
    pub fn turns(&self) -> impl Iterator<Item = (EdgeIdx, EdgeIdx)> + '_ {
        self.edge_indices()
            .flat_map(move |e| self.successors(e).iter().map(move |&s| (e, s)))
    }
    /// Edges leaving node `n`.
    #[inline]
    pub fn out_edges(&self, n: NodeIdx) -> &[EdgeIdx] {
        let (a, b) = (self.out_start[n.ix()], self.out_start[n.ix() + 1]);
        &self.out[a as usize..b as usize]
    }
    /// Edges entering node `n`.
    #[inline]
    pub fn in_edges(&self, n: NodeIdx) -> &[EdgeIdx] {
        let (a, b) = (self.in_start[n.ix()], self.in_start[n.ix() + 1]);
        &self.inc[a as usize..b as usize]
    }
    pub fn edge_by_id(&self, id: &str) -> Result<EdgeIdx, NetError> {
        self.edge_ids
            .get(id)
            .copied()
            .ok_or_else(|| NetError::UnknownEdge(id.to_string()))
    }
    pub fn node_by_id(&self, id: &str) -> Result<NodeIdx, NetError> {
        self.node_ids
            .get(id)
            .copied()
            .ok_or_else(|| NetError::UnknownNode(id.to_string()))
    }
}
