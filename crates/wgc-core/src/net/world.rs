//! The taxis' world: the part of a network where a taxi can drive on for ever.
//!
//! A SUMO network as published lets taxis onto edges from which no road leads
//! back (dead ends without a turnaround, one-way pockets): the model's network is
//! the largest strongly connected part ([`super::reach`]), so a taxi that drives
//! onto such an edge is lost to the controller and, at a dead end, removed by SUMO.
//! A [`TaxiWorld`] keeps the file's whole taxi network beside the model's part and
//! says which edges SUMO must keep taxis off (those a taxi leaving the part can
//! reach: every way out of the world; they never lead back, or they would be in
//! it), and how a taxi found outside nonetheless gets back in, where it can.
//!
//! SUMO keeps taxis off those edges when each of their taxi lanes is closed to
//! class `taxi` by a rerouter ([`TaxiWorld::closing_rerouter`], an additional
//! file): its permissions then lack `taxi` and keep every other class, so SUMO's
//! idling, its routers and its dispatchers never take a taxi there. A rerouter,
//! not TraCI's `lane.setDisallowed`: SUMO heeds permissions only in a network that
//! has some (`MSNet::hasPermissions`), which a rerouter's closing sets and TraCI's
//! call does not, and the same file serves the replay.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fmt::Write as _;
use std::path::Path;

use super::parse::TaxiLane;
use super::{EdgeIdx, LoadOptions, NetError, NetSummary, Network};

/// The model's network (the largest strongly connected part of the taxi network)
/// and what lies around it.
#[derive(Debug, Clone)]
pub struct TaxiWorld {
    /// The largest strongly connected part: the network every strategy and the
    /// controller work on.
    pub net: Network,
    /// What the load kept and dropped (the model's network).
    pub summary: NetSummary,
    /// Every taxi edge of the file.
    full: Network,
    /// Per edge of `full`: whether it is in `net`.
    inside: Vec<bool>,
    /// Edges of `full` outside `net` that a taxi in `net` can drive onto, in file
    /// order: SUMO keeps taxis off them.
    closed: Vec<EdgeIdx>,
    /// Per edge of `full` outside `net`: the next edge of the quickest way back
    /// into `net` (free flow), where there is one.
    back: Vec<Option<EdgeIdx>>,
    /// The taxi lanes of the `closed` edges, each with the permission that shuts
    /// taxis out and keeps every other class.
    closed_lanes: Vec<ClosedLane>,
    /// Edges that would be closed but are kept open ([`TaxiWorld::keep_open`]).
    kept_open: usize,
}

/// A taxi lane SUMO closes to taxis: `allow` or `disallow` as a rerouter's
/// `closingLaneReroute` takes them (SUMO's rule: a non-empty `allow` wins).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClosedLane {
    pub edge: String,
    pub lane: String,
    pub allow: Option<String>,
    pub disallow: Option<String>,
}

impl ClosedLane {
    /// The lane `<edge>_<index>` with its file's `allow` and `disallow`, taxis
    /// taken out.
    fn of(edge: &str, index: u32, allow: &str, disallow: &str) -> ClosedLane {
        let lane = format!("{edge}_{index}");
        let allowed: Vec<&str> = allow.split_ascii_whitespace().collect();
        let shut = |d: String| ClosedLane {
            edge: edge.to_string(),
            lane: lane.clone(),
            allow: None,
            disallow: Some(d),
        };
        if !allowed.is_empty() && !allowed.contains(&"all") {
            let rest: Vec<&str> = allowed.into_iter().filter(|&c| c != "taxi").collect();
            // Taxis were all it carried: nothing may use it now.
            if rest.is_empty() {
                return shut("all".into());
            }
            return ClosedLane {
                edge: edge.to_string(),
                lane: lane.clone(),
                allow: Some(rest.join(" ")),
                disallow: None,
            };
        }
        let mut d: Vec<&str> = disallow.split_ascii_whitespace().collect();
        d.push("taxi");
        shut(d.join(" "))
    }
}

impl TaxiWorld {
    /// Loads `path` (`.net.xml` or gzip-compressed) once: the whole taxi network
    /// and its largest strongly connected part.
    pub fn load(path: &Path) -> Result<TaxiWorld, NetError> {
        let mut parsed = super::load::read(path)?;
        let lanes = std::mem::take(&mut parsed.taxi_lanes);
        let (full, summary) = super::load::finish(parsed, LoadOptions::default());
        Ok(TaxiWorld::of(full, summary, &lanes))
    }

    /// The world of a whole taxi network (`summary` what its load said, `lanes`
    /// its taxi lanes).
    pub(crate) fn of(full: Network, mut summary: NetSummary, lanes: &[TaxiLane]) -> TaxiWorld {
        let components = full.strongly_connected_components();
        let largest = components.largest();
        let inside: Vec<bool> = full
            .edge_indices()
            .map(|e| Some(components.of(e)) == largest)
            .collect();
        let net = full.restrict_to(|e| inside[e.ix()]);
        summary.dropped.outside_largest_component = full.num_edges() - net.num_edges();
        summary.nodes = net.num_nodes();
        summary.edges = net.num_edges();
        summary.turns = net.num_turns();
        // Forward from the world: every edge a taxi in it can reach.
        let mut reached = inside.clone();
        let mut stack: Vec<EdgeIdx> = full.edge_indices().filter(|e| inside[e.ix()]).collect();
        while let Some(e) = stack.pop() {
            for &f in full.successors(e) {
                if !reached[f.ix()] {
                    reached[f.ix()] = true;
                    stack.push(f);
                }
            }
        }
        let closed: Vec<EdgeIdx> = full
            .edge_indices()
            .filter(|e| reached[e.ix()] && !inside[e.ix()])
            .collect();
        let closed_lanes = lanes
            .iter()
            .filter(|l| reached[l.edge.ix()] && !inside[l.edge.ix()])
            .map(|l| ClosedLane::of(&full.edge(l.edge).id, l.index, &l.allow, &l.disallow))
            .collect();
        let back = ways_back(&full, &inside);
        TaxiWorld {
            net,
            summary,
            full,
            inside,
            closed,
            back,
            closed_lanes,
            kept_open: 0,
        }
    }

    /// Leaves `edges` open to taxis even where they lead out of the world: SUMO
    /// refuses to load a taxi customer whose ride starts or ends on an edge closed
    /// to taxis, so a scenario's own customers keep their edges (the run does not
    /// take those outside the world as requests). The ways to them stay closed.
    /// Returns how many edges that kept open.
    pub fn keep_open<'e>(&mut self, edges: impl IntoIterator<Item = &'e str>) -> usize {
        let open: std::collections::HashSet<&str> = edges.into_iter().collect();
        let full = &self.full;
        let before = self.closed.len();
        self.closed
            .retain(|&e| !open.contains(full.edge(e).id.as_str()));
        self.closed_lanes
            .retain(|l| !open.contains(l.edge.as_str()));
        let kept = before - self.closed.len();
        self.kept_open += kept;
        kept
    }

    /// The taxi lanes SUMO must close to taxis.
    pub fn closed_lanes(&self) -> &[ClosedLane] {
        &self.closed_lanes
    }

    /// An additional file for SUMO that closes every way out of the world to
    /// taxis from the start for as long as a run can last: one rerouter, its
    /// trigger the closed edges themselves (no taxi enters them; other vehicles
    /// there are not affected), one `closingLaneReroute` per taxi lane. `None`
    /// when nothing is closed.
    pub fn closing_rerouter(&self) -> Option<String> {
        if self.closed_lanes.is_empty() {
            return None;
        }
        let esc = |s: &str| {
            s.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('"', "&quot;")
        };
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        x.push_str(
            "<!-- Written by wgc-sumo: the ways out of the taxis' world (the largest strongly \
             connected part of the taxi network), from which no road leads back, closed to \
             taxis; every other vehicle class keeps its permissions. -->\n<additional>\n",
        );
        let edges: Vec<String> = self.closed().map(esc).collect();
        let _ = writeln!(
            x,
            "    <rerouter id=\"wgc_taxi_world\" edges=\"{}\">",
            edges.join(" ")
        );
        x.push_str("        <interval begin=\"0\" end=\"1e9\">\n");
        for l in &self.closed_lanes {
            let _ = write!(x, "            <closingLaneReroute id=\"{}\"", esc(&l.lane));
            if let Some(a) = &l.allow {
                let _ = write!(x, " allow=\"{}\"", esc(a));
            }
            if let Some(d) = &l.disallow {
                let _ = write!(x, " disallow=\"{}\"", esc(d));
            }
            x.push_str("/>\n");
        }
        x.push_str("        </interval>\n    </rerouter>\n</additional>\n");
        Some(x)
    }

    /// Taxi edges of the file.
    pub fn taxi_edges(&self) -> usize {
        self.full.num_edges()
    }

    /// Ids of the edges SUMO must keep taxis off: outside the world, reachable
    /// from it (none when the taxi network is strongly connected).
    pub fn closed(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.closed.iter().map(|&e| self.full.edge(e).id.as_str())
    }

    /// Whether `id` is a taxi edge of the file outside the world.
    pub fn is_outside(&self, id: &str) -> bool {
        self.full.edge_by_id(id).is_ok_and(|e| !self.inside[e.ix()])
    }

    /// A way from edge `id` (outside the world) back into it: `id` first, the
    /// first edge of the world last, quickest at free flow. `None` when there is
    /// none (an edge a taxi cannot leave, one SUMO was told to keep taxis off, or
    /// an id that is no taxi edge) or `id` is inside.
    pub fn route_back(&self, id: &str) -> Option<Vec<String>> {
        let mut e = self.full.edge_by_id(id).ok()?;
        if self.inside[e.ix()] {
            return None;
        }
        let mut out = vec![self.full.edge(e).id.clone()];
        while !self.inside[e.ix()] {
            e = self.back[e.ix()]?;
            out.push(self.full.edge(e).id.clone());
            if out.len() > self.full.num_edges() + 1 {
                return None;
            }
        }
        Some(out)
    }

    /// One line for a run's settings: how much of the taxi network is the world,
    /// and how many edges SUMO keeps taxis off. `None` when the taxi network is the
    /// world (nothing outside it).
    pub fn describe(&self) -> Option<String> {
        let outside = self.full.num_edges() - self.net.num_edges();
        if outside == 0 {
            return None;
        }
        let mut line = format!(
            "{} of {} taxi edges (the largest strongly connected part); {} outside it, \
             {} of them closed to taxis in SUMO (a taxi could drive onto them but never back)",
            self.net.num_edges(),
            self.full.num_edges(),
            outside,
            self.closed.len()
        );
        if self.kept_open > 0 {
            let _ = write!(
                line,
                "; {} more left open, as the scenario's own taxi customers ride from or to them",
                self.kept_open
            );
        }
        Some(line)
    }
}

/// Per edge outside the world, the next edge on the quickest way (free flow) into
/// it: Dijkstra backwards from every edge of the world.
fn ways_back(full: &Network, inside: &[bool]) -> Vec<Option<EdgeIdx>> {
    let n = full.num_edges();
    let mut cost = vec![f64::INFINITY; n];
    let mut next: Vec<Option<EdgeIdx>> = vec![None; n];
    // Costs as integer milliseconds keep the heap's order total.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    for e in full.edge_indices().filter(|e| inside[e.ix()]) {
        cost[e.ix()] = 0.0;
        heap.push(Reverse((0, e.0)));
    }
    while let Some(Reverse((_, f))) = heap.pop() {
        let f = EdgeIdx(f);
        for &e in full.predecessors(f) {
            if inside[e.ix()] {
                continue;
            }
            // Leaving e and entering f: e's own time counts once the taxi is on it.
            let c = cost[f.ix()] + full.edge(e).free_flow_time();
            if c < cost[e.ix()] {
                cost[e.ix()] = c;
                next[e.ix()] = Some(f);
                heap.push(Reverse(((c * 1000.0).round() as u64, e.0)));
            }
        }
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::{Edge, Node, NodeIdx};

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

    /// A loop a <-> b, a dead end bd off b, a pocket bp -> pp -> bp' that never
    /// returns, and a source sa leading into a.
    fn world() -> TaxiWorld {
        let nodes = vec![node("A"), node("B"), node("D"), node("P"), node("S")];
        let edges = vec![
            edge("ab", 0, 1),
            edge("ba", 1, 0),
            edge("bd", 1, 2),
            edge("bp", 1, 3),
            edge("pp", 3, 3),
            edge("sa", 4, 0),
        ];
        let i = |k: u32| EdgeIdx(k);
        let turns = [
            (i(0), i(1)),
            (i(1), i(0)),
            (i(0), i(2)),
            (i(0), i(3)),
            (i(3), i(4)),
            (i(4), i(4)),
            (i(5), i(0)),
        ];
        let full = Network::from_parts(nodes, edges, &turns).unwrap();
        let summary = NetSummary {
            junctions: 5,
            nodes: 5,
            edges: 6,
            dropped: Default::default(),
            lane_connections: 7,
            turns: 7,
            components: 0,
            largest_component: 0,
        };
        let lane = |edge: u32, allow: &str, disallow: &str| TaxiLane {
            edge: EdgeIdx(edge),
            index: 0,
            allow: allow.into(),
            disallow: disallow.into(),
        };
        let lanes = [
            lane(0, "", ""),
            lane(2, "", "pedestrian"),
            lane(3, "bus taxi", ""),
            lane(4, "taxi", ""),
            lane(5, "", ""),
        ];
        TaxiWorld::of(full, summary, &lanes)
    }

    #[test]
    fn the_world_is_the_loop_and_every_way_out_of_it_is_closed() {
        let w = world();
        assert_eq!(w.net.num_edges(), 2);
        assert_eq!(w.taxi_edges(), 6);
        assert_eq!(w.summary.dropped.outside_largest_component, 4);
        // The dead end and the pocket can be reached from the loop; the source
        // cannot, so SUMO need not close it.
        let closed: Vec<&str> = w.closed().collect();
        assert_eq!(closed, ["bd", "bp", "pp"]);
        assert!(w.is_outside("sa") && w.is_outside("pp") && !w.is_outside("ab"));
        assert!(!w.is_outside("no such edge"));
        assert!(w.describe().unwrap().contains("2 of 6 taxi edges"));
    }

    #[test]
    fn a_way_back_exists_only_from_where_one_leads_back() {
        let w = world();
        assert_eq!(w.route_back("sa").unwrap(), ["sa", "ab"]);
        assert_eq!(w.route_back("bd"), None);
        assert_eq!(w.route_back("pp"), None);
        assert_eq!(w.route_back("ab"), None, "already inside");
        assert_eq!(w.route_back("nowhere"), None);
    }

    #[test]
    fn a_strongly_connected_network_is_its_own_world() {
        let g = Network::grid(3, 100.0, 10.0, false).unwrap();
        let summary = NetSummary {
            junctions: 9,
            nodes: 9,
            edges: g.num_edges(),
            dropped: Default::default(),
            lane_connections: 0,
            turns: g.num_turns(),
            components: 1,
            largest_component: g.num_edges(),
        };
        let w = TaxiWorld::of(g.clone(), summary, &[]);
        assert_eq!(w.net.num_edges(), g.num_edges());
        assert_eq!(w.closed().len(), 0);
        assert_eq!(w.describe(), None);
        assert_eq!(w.closing_rerouter(), None);
    }

    #[test]
    fn closing_a_lane_takes_taxis_out_and_leaves_every_other_class() {
        let w = world();
        let by_lane = |id: &str| w.closed_lanes().iter().find(|l| l.lane == id).cloned();
        // Only lanes of closed edges: not the loop's, not the source's.
        assert_eq!(w.closed_lanes().len(), 3);
        assert!(by_lane("ab_0").is_none() && by_lane("sa_0").is_none());
        let dead_end = by_lane("bd_0").unwrap();
        assert_eq!(dead_end.disallow.as_deref(), Some("pedestrian taxi"));
        assert_eq!(dead_end.allow, None);
        let bus_lane = by_lane("bp_0").unwrap();
        assert_eq!(bus_lane.allow.as_deref(), Some("bus"));
        let taxi_only = by_lane("pp_0").unwrap();
        assert_eq!(taxi_only.disallow.as_deref(), Some("all"));
        assert_eq!(
            ClosedLane::of("e", 1, "all", "").disallow.as_deref(),
            Some("taxi")
        );
        let xml = w.closing_rerouter().unwrap();
        assert!(xml.contains(r#"<rerouter id="wgc_taxi_world" edges="bd bp pp">"#));
        assert!(xml.contains(r#"<closingLaneReroute id="bp_0" allow="bus"/>"#));
        assert!(xml.contains(r#"<closingLaneReroute id="bd_0" disallow="pedestrian taxi"/>"#));
    }

    #[test]
    fn edges_a_scenario_s_own_customers_use_stay_open() {
        let mut w = world();
        assert_eq!(w.keep_open(["pp", "ab", "nowhere"]), 1);
        let closed: Vec<&str> = w.closed().collect();
        assert_eq!(closed, ["bd", "bp"]);
        assert!(w.closed_lanes().iter().all(|l| l.edge != "pp"));
        assert!(w.describe().unwrap().ends_with(
            "1 more left open, as the scenario's own taxi customers ride from or to them"
        ));
    }
}
