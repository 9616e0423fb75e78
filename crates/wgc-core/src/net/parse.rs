//! Stream parser for SUMO's network format (`.net.xml`): one pass over the XML with
//! quick-xml and a reused event buffer, no document tree. It keeps what a taxi may
//! use: junctions (not SUMO's internal ones), normal edges with at least one lane
//! that permits vClass `taxi`, and the lane-to-lane connections whose two lanes both
//! permit taxis, merged into edge-to-edge turns.
//!
//! Errors found here carry byte offsets; [`super::load`] turns them into lines and
//! columns, which costs a second read only when there is an error.

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::BufRead;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use super::{DroppedEdges, Edge, EdgeIdx, Network, Node, NodeIdx};

/// A problem found while reading, located by byte offset in the XML.
#[derive(Debug)]
pub(super) enum RawError {
    Io(std::io::Error),
    Syntax {
        position: u64,
        message: String,
    },
    Content {
        position: u64,
        message: String,
    },
    MissingJunction {
        position: u64,
        edge: String,
        junction: String,
    },
    NoUsableEdge,
    /// The XML's root element is not `<net>` (`None`: no element at all).
    NotANetwork {
        root: Option<String>,
    },
    Invalid(String),
}

/// What the parse found, before any reachability restriction.
pub(super) struct Parsed {
    pub network: Network,
    pub junctions: usize,
    pub dropped: DroppedEdges,
    pub lane_connections: usize,
    /// Every lane that permits taxis, with its permission attributes as the file
    /// gives them.
    pub taxi_lanes: Vec<TaxiLane>,
}

/// A lane that permits taxis: its edge, index and the file's `allow` and
/// `disallow` (empty when absent).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct TaxiLane {
    pub edge: EdgeIdx,
    pub index: u32,
    pub allow: String,
    pub disallow: String,
}

/// SUMO's permission rule for one lane (`parseVehicleClasses` in SUMO): no
/// `allow` and no `disallow` means every class; a non-empty `allow` wins over
/// `disallow` (SUMO warns and ignores `disallow`); the keyword `all` means every class.
pub(crate) fn permits_taxi(allow: Option<&str>, disallow: Option<&str>) -> bool {
    permits(allow, disallow, "taxi")
}

/// The same rule for any vehicle class.
pub(crate) fn permits(allow: Option<&str>, disallow: Option<&str>, class: &str) -> bool {
    let names = |list: &str| {
        list.split_ascii_whitespace()
            .any(|c| c == class || c == "all")
    };
    match (
        allow.filter(|s| !s.is_empty()),
        disallow.filter(|s| !s.is_empty()),
    ) {
        (Some(a), _) => names(a),
        (None, Some(d)) => !names(d),
        (None, None) => true,
    }
}

/// How an `<edge>` element is treated, from its `function` attribute.
#[derive(Clone, Copy, PartialEq, Eq)]
enum EdgeKind {
    Normal,
    /// Inside a junction (`function="internal"`).
    Internal,
    /// Not a road a taxi can drive: `crossing`, `walkingarea`, `connector`.
    Special,
}

struct RawEdge {
    id: String,
    from: String,
    to: String,
    position: u64,
    /// Indexed by lane index: does the lane permit taxis?
    taxi_lane: Vec<bool>,
    /// The taxi lanes' (index, allow, disallow).
    permissions: Vec<(u32, String, String)>,
    lanes: u32,
    length: f64,
    speed: f64,
}

struct RawConnection {
    from: String,
    to: String,
    from_lane: u32,
    to_lane: u32,
    position: u64,
}

#[derive(Default)]
struct Collector {
    edges: Vec<RawEdge>,
    edge_ids: HashMap<String, usize>,
    junctions: Vec<Node>,
    junction_ids: HashMap<String, usize>,
    connections: Vec<RawConnection>,
    dropped: DroppedEdges,
    /// The normal `<edge>` being read, whose `<lane>` children are still coming.
    open_edge: Option<usize>,
}

/// Reads a SUMO network from decompressed XML.
pub(super) fn parse<R: BufRead>(input: R) -> Result<Parsed, RawError> {
    let mut reader = Reader::from_reader(input);
    let mut buf = Vec::with_capacity(4096);
    let mut c = Collector::default();
    let mut depth: u64 = 0;
    let mut root_seen = false;
    loop {
        let position = reader.buffer_position();
        let event = reader.read_event_into(&mut buf).map_err(|e| match e {
            quick_xml::Error::Io(io) => {
                RawError::Io(std::io::Error::new(io.kind(), io.to_string()))
            }
            other => RawError::Syntax {
                position: reader.error_position(),
                message: other.to_string(),
            },
        })?;
        match event {
            Event::Start(e) => {
                check_root(&mut root_seen, &e)?;
                depth += 1;
                c.element(&e, position, true)?;
            }
            Event::Empty(e) => {
                check_root(&mut root_seen, &e)?;
                c.element(&e, position, false)?
            }
            Event::End(e) => {
                depth = depth.saturating_sub(1);
                if e.name().as_ref() == b"edge" {
                    c.close_edge();
                }
            }
            Event::Eof => {
                if depth > 0 {
                    return Err(RawError::Syntax {
                        position: reader.buffer_position(),
                        message: format!(
                            "the file ends with {depth} element(s) still open (truncated?)"
                        ),
                    });
                }
                break;
            }
            _ => {}
        }
        buf.clear();
    }
    if !root_seen {
        return Err(RawError::NotANetwork { root: None });
    }
    c.build()
}

/// A SUMO network's root element is `<net>`: anything else is another file.
fn check_root(seen: &mut bool, e: &BytesStart<'_>) -> Result<(), RawError> {
    if !std::mem::replace(seen, true) && e.name().as_ref() != b"net" {
        return Err(RawError::NotANetwork {
            root: Some(String::from_utf8_lossy(e.name().as_ref()).into_owned()),
        });
    }
    Ok(())
}

/// The values of the attributes named in `keys`, unescaped, in the same order.
fn attributes<'a, const N: usize>(
    e: &'a BytesStart<'a>,
    keys: [&[u8]; N],
    position: u64,
) -> Result<[Option<Cow<'a, str>>; N], RawError> {
    let mut out: [Option<Cow<'a, str>>; N] = std::array::from_fn(|_| None);
    for attr in e.attributes() {
        let attr = attr.map_err(|err| RawError::Syntax {
            position,
            message: format!("bad attribute: {err}"),
        })?;
        if let Some(k) = keys.iter().position(|k| *k == attr.key.as_ref()) {
            let value = attr.unescape_value().map_err(|err| RawError::Syntax {
                position,
                message: format!("bad attribute value: {err}"),
            })?;
            out[k] = Some(value);
        }
    }
    Ok(out)
}

/// The element being read and where it starts, for error messages.
#[derive(Clone, Copy)]
struct At {
    element: &'static str,
    position: u64,
}

impl At {
    fn error(self, message: String) -> RawError {
        RawError::Content {
            position: self.position,
            message,
        }
    }

    fn required<'a>(
        self,
        value: Option<Cow<'a, str>>,
        attribute: &str,
    ) -> Result<Cow<'a, str>, RawError> {
        value.ok_or_else(|| {
            self.error(format!(
                "<{}> lacks the attribute {attribute}",
                self.element
            ))
        })
    }

    fn number<T: std::str::FromStr>(self, value: &str, attribute: &str) -> Result<T, RawError> {
        value.trim().parse().map_err(|_| {
            self.error(format!(
                "<{}> has {attribute}={value:?}, which is not a valid number",
                self.element
            ))
        })
    }

    fn required_number<T: std::str::FromStr>(
        self,
        value: Option<Cow<'_, str>>,
        attribute: &str,
    ) -> Result<T, RawError> {
        self.number(&self.required(value, attribute)?, attribute)
    }
}

impl Collector {
    fn element(
        &mut self,
        e: &BytesStart<'_>,
        position: u64,
        has_children: bool,
    ) -> Result<(), RawError> {
        match e.name().as_ref() {
            b"edge" => self.edge(e, position, has_children),
            b"lane" => self.lane(e, position),
            b"junction" => self.junction(e, position),
            b"connection" => self.connection(e, position),
            _ => Ok(()),
        }
    }

    fn edge(
        &mut self,
        e: &BytesStart<'_>,
        position: u64,
        has_children: bool,
    ) -> Result<(), RawError> {
        let [id, from, to, function] =
            attributes(e, [b"id", b"from", b"to", b"function"], position)?;
        let kind = match function.as_deref() {
            None | Some("normal") => EdgeKind::Normal,
            Some("internal") => EdgeKind::Internal,
            Some(_) => EdgeKind::Special,
        };
        match kind {
            EdgeKind::Internal => self.dropped.internal += 1,
            EdgeKind::Special => self.dropped.special += 1,
            EdgeKind::Normal => {}
        }
        if kind != EdgeKind::Normal {
            return Ok(());
        }
        let at = At {
            element: "edge",
            position,
        };
        let id = at.required(id, "id")?.into_owned();
        let from = at.required(from, "from")?.into_owned();
        let to = at.required(to, "to")?.into_owned();
        if self.edge_ids.contains_key(&id) {
            return Err(at.error(format!("edge id {id:?} is defined twice")));
        }
        self.edge_ids.insert(id.clone(), self.edges.len());
        self.edges.push(RawEdge {
            id,
            from,
            to,
            position,
            taxi_lane: Vec::new(),
            permissions: Vec::new(),
            lanes: 0,
            length: 0.0,
            speed: 0.0,
        });
        self.open_edge = Some(self.edges.len() - 1);
        if !has_children {
            self.close_edge();
        }
        Ok(())
    }

    fn close_edge(&mut self) {
        if let Some(k) = self.open_edge.take() {
            if self.edges[k].lanes == 0 {
                self.dropped.no_taxi_lane += 1;
            }
        }
    }

    fn lane(&mut self, e: &BytesStart<'_>, position: u64) -> Result<(), RawError> {
        let Some(k) = self.open_edge else {
            // Lanes of skipped edges, or stray lanes outside any edge.
            return Ok(());
        };
        let [index, speed, length, allow, disallow] = attributes(
            e,
            [b"index", b"speed", b"length", b"allow", b"disallow"],
            position,
        )?;
        let at = At {
            element: "lane",
            position,
        };
        let edge = &mut self.edges[k];
        let index: usize = match index {
            Some(v) => at.number(&v, "index")?,
            None => edge.taxi_lane.len(),
        };
        // SUMO numbers lanes 0..n; refuse absurd indices rather than allocate for them.
        if index > 1024 {
            return Err(at.error(format!(
                "lane index {index} of edge {:?} is out of range",
                edge.id
            )));
        }
        if edge.taxi_lane.len() <= index {
            edge.taxi_lane.resize(index + 1, false);
        }
        if !permits_taxi(allow.as_deref(), disallow.as_deref()) {
            return Ok(());
        }
        let speed: f64 = at.required_number(speed, "speed")?;
        let length: f64 = at.required_number(length, "length")?;
        if !(speed > 0.0 && speed.is_finite() && length > 0.0 && length.is_finite()) {
            return Err(at.error(format!(
                "lane {index} of edge {:?} has speed {speed} and length {length}; both must be positive",
                edge.id
            )));
        }
        if edge.taxi_lane[index] {
            return Err(at.error(format!("edge {:?} defines lane {index} twice", edge.id)));
        }
        edge.taxi_lane[index] = true;
        edge.permissions.push((
            index as u32,
            allow.map(Cow::into_owned).unwrap_or_default(),
            disallow.map(Cow::into_owned).unwrap_or_default(),
        ));
        edge.lanes += 1;
        edge.length = edge.length.max(length);
        edge.speed = edge.speed.max(speed);
        Ok(())
    }

    fn junction(&mut self, e: &BytesStart<'_>, position: u64) -> Result<(), RawError> {
        let [id, kind, x, y] = attributes(e, [b"id", b"type", b"x", b"y"], position)?;
        if kind.as_deref() == Some("internal") {
            return Ok(());
        }
        let at = At {
            element: "junction",
            position,
        };
        let id = at.required(id, "id")?.into_owned();
        let x = at.required_number(x, "x")?;
        let y = at.required_number(y, "y")?;
        if self.junction_ids.contains_key(&id) {
            return Err(at.error(format!("junction id {id:?} is defined twice")));
        }
        self.junction_ids.insert(id.clone(), self.junctions.len());
        self.junctions.push(Node { id, x, y });
        Ok(())
    }

    fn connection(&mut self, e: &BytesStart<'_>, position: u64) -> Result<(), RawError> {
        let [from, to, from_lane, to_lane] =
            attributes(e, [b"from", b"to", b"fromLane", b"toLane"], position)?;
        let at = At {
            element: "connection",
            position,
        };
        let from = at.required(from, "from")?;
        let to = at.required(to, "to")?;
        // Connections from or into internal, crossing and walking-area edges (ids
        // ":...") describe movements inside junctions, not turns between roads.
        if from.starts_with(':') || to.starts_with(':') {
            return Ok(());
        }
        let from_lane = at.required_number(from_lane, "fromLane")?;
        let to_lane = at.required_number(to_lane, "toLane")?;
        self.connections.push(RawConnection {
            from: from.into_owned(),
            to: to.into_owned(),
            from_lane,
            to_lane,
            position,
        });
        Ok(())
    }

    /// Resolves ids into indices and builds the network of taxi edges. Nodes are the
    /// junctions that a kept edge touches, in file order; edges keep file order.
    fn build(mut self) -> Result<Parsed, RawError> {
        let junction_of = |edge: &RawEdge, id: &str, ids: &HashMap<String, usize>| {
            ids.get(id)
                .copied()
                .ok_or_else(|| RawError::MissingJunction {
                    position: edge.position,
                    edge: edge.id.clone(),
                    junction: id.to_string(),
                })
        };
        let mut node_of_junction: Vec<Option<NodeIdx>> = vec![None; self.junctions.len()];
        let mut ends = Vec::with_capacity(self.edges.len());
        for edge in &self.edges {
            let f = junction_of(edge, &edge.from, &self.junction_ids)?;
            let t = junction_of(edge, &edge.to, &self.junction_ids)?;
            ends.push((f, t));
        }
        let mut used: Vec<bool> = vec![false; self.junctions.len()];
        for (edge, &(f, t)) in self.edges.iter().zip(&ends) {
            if edge.lanes > 0 {
                used[f] = true;
                used[t] = true;
            }
        }
        let mut nodes = Vec::new();
        for (j, junction) in std::mem::take(&mut self.junctions).into_iter().enumerate() {
            if used[j] {
                node_of_junction[j] = Some(NodeIdx(nodes.len() as u32));
                nodes.push(junction);
            }
        }
        let mut edge_of_raw: Vec<Option<EdgeIdx>> = vec![None; self.edges.len()];
        let mut edges = Vec::new();
        for (k, (raw, &(f, t))) in self.edges.iter().zip(&ends).enumerate() {
            // A kept edge (some taxi lane) has both its junctions marked used above.
            if raw.lanes == 0 {
                continue;
            }
            let (Some(from), Some(to)) = (node_of_junction[f], node_of_junction[t]) else {
                continue;
            };
            edge_of_raw[k] = Some(EdgeIdx(edges.len() as u32));
            edges.push(Edge {
                id: raw.id.clone(),
                from,
                to,
                lanes: raw.lanes,
                taxi_lane: raw.permissions.iter().map(|p| p.0).min().unwrap_or(0),
                length: raw.length,
                speed: raw.speed,
            });
        }
        if edges.is_empty() {
            return Err(RawError::NoUsableEdge);
        }
        let mut turns = Vec::with_capacity(self.connections.len());
        let mut lane_connections = 0;
        for conn in &self.connections {
            let raw_of = |id: &str| {
                let at = At {
                    element: "connection",
                    position: conn.position,
                };
                self.edge_ids.get(id).copied().ok_or_else(|| {
                    at.error(format!(
                        "connection names edge {id:?}, which the file does not define"
                    ))
                })
            };
            let (a, b) = (raw_of(&conn.from)?, raw_of(&conn.to)?);
            let taxi_lane = |raw: usize, lane: u32| {
                let edge = &self.edges[raw];
                edge.taxi_lane.get(lane as usize).copied().unwrap_or(false)
            };
            if let (Some(ea), Some(eb)) = (edge_of_raw[a], edge_of_raw[b]) {
                if taxi_lane(a, conn.from_lane) && taxi_lane(b, conn.to_lane) {
                    lane_connections += 1;
                    turns.push((ea, eb));
                }
            }
        }
        let network = Network::from_parts(nodes, edges, &turns)
            .map_err(|e| RawError::Invalid(e.to_string()))?;
        let mut taxi_lanes = Vec::new();
        for (raw, e) in self.edges.iter_mut().zip(&edge_of_raw) {
            let Some(edge) = *e else { continue };
            for (index, allow, disallow) in std::mem::take(&mut raw.permissions) {
                taxi_lanes.push(TaxiLane {
                    edge,
                    index,
                    allow,
                    disallow,
                });
            }
        }
        Ok(Parsed {
            network,
            junctions: node_of_junction.len(),
            dropped: self.dropped,
            lane_connections,
            taxi_lanes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::permits_taxi;

    #[test]
    fn sumo_permission_rules() {
        assert!(permits_taxi(None, None));
        assert!(
            permits_taxi(Some(""), None),
            "an empty attribute counts as absent"
        );
        assert!(permits_taxi(Some("bus taxi"), None));
        assert!(permits_taxi(Some("all"), None));
        assert!(!permits_taxi(Some("pedestrian bicycle"), None));
        assert!(!permits_taxi(None, Some("taxi bus")));
        assert!(!permits_taxi(None, Some("all")));
        assert!(permits_taxi(None, Some("pedestrian tram rail")));
        // SUMO ignores disallow when allow is given too.
        assert!(permits_taxi(Some("taxi"), Some("taxi")));
        assert!(!permits_taxi(Some("bus"), Some("pedestrian")));
        // "taxis" is not "taxi".
        assert!(!permits_taxi(Some("taxis"), None));
    }
}
