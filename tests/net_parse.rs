//! Parsing SUMO network files: what is kept, what is dropped, the errors, and that
//! no input, however broken, makes the parser panic.

use std::io::Write;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use wgc_core::net::{LoadOptions, NetError, Network};

/// Three junctions in a row, A - B - C, plus a pedestrian-only side street B - P.
/// ab has a bus-only lane 0 and taxi lanes 1 (longer) and 2 (faster); ba has no
/// attributes (all allowed); bc permits taxis through `all`; cb disallows them;
/// bp is pedestrian only. Internal edges, a crossing and a walking area are skipped.
const SMALL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<net version="1.20">
    <location netOffset="0.00,0.00"/>
    <type id="t" priority="1" numLanes="1" speed="13.89"/>
    <edge id=":B_0" function="internal">
        <lane id=":B_0_0" index="0" speed="6.00" length="8.00" shape="0,0 1,1"/>
    </edge>
    <edge id=":B_c0" function="crossing" crossingEdges="bp">
        <lane id=":B_c0_0" index="0" allow="pedestrian" speed="2.78" length="6.00" shape="0,0 1,1"/>
    </edge>
    <edge id=":B_w0" function="walkingarea">
        <lane id=":B_w0_0" index="0" allow="pedestrian" speed="2.78" length="3.00" shape="0,0 1,1"/>
    </edge>
    <edge id="ab" from="A" to="B" priority="1">
        <lane id="ab_0" index="0" allow="bus" speed="20.00" length="200.00" shape="0,0 1,1"/>
        <lane id="ab_1" index="1" disallow="pedestrian bicycle" speed="10.00" length="101.50" shape="0,0 1,1">
            <param key="k" value="v"/>
        </lane>
        <lane id="ab_2" index="2" speed="12.50" length="100.00" shape="0,0 1,1"/>
    </edge>
    <edge id="ba" from="B" to="A" priority="1">
        <lane id="ba_0" index="0" speed="10.00" length="100.00" shape="0,0 1,1"/>
    </edge>
    <edge id="bc" from="B" to="C" priority="1">
        <lane id="bc_0" index="0" allow="all" speed="10.00" length="50.00" shape="0,0 1,1"/>
    </edge>
    <edge id="cb" from="C" to="B" priority="1">
        <lane id="cb_0" index="0" disallow="taxi" speed="10.00" length="50.00" shape="0,0 1,1"/>
    </edge>
    <edge id="bp" from="B" to="P" priority="1">
        <lane id="bp_0" index="0" allow="pedestrian" speed="2.00" length="30.00" shape="0,0 1,1"/>
    </edge>
    <junction id="A" type="dead_end" x="0.00" y="0.00" incLanes="ba_0" intLanes="" shape="0,0"/>
    <junction id="B" type="priority" x="100.00" y="0.00" incLanes="ab_0 ab_1 ab_2" intLanes=":B_0_0" shape="0,0">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="C" type="dead_end" x="150.00" y="0.00" incLanes="bc_0" intLanes="" shape="0,0"/>
    <junction id="P" type="dead_end" x="100.00" y="30.00" incLanes="bp_0" intLanes="" shape="0,0"/>
    <junction id=":B_0_0" type="internal" x="100.00" y="0.00" incLanes="" intLanes=""/>
    <connection from="ab" to="bc" fromLane="1" toLane="0" via=":B_0_0" dir="s" state="M"/>
    <connection from="ab" to="bc" fromLane="2" toLane="0" dir="s" state="M"/>
    <connection from="ab" to="ba" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from="ab" to="bp" fromLane="2" toLane="0" dir="r" state="M"/>
    <connection from="cb" to="ba" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B_0" to="bc" fromLane="0" toLane="0" dir="s" state="M"/>
</net>
"#;

fn parse(xml: &str) -> Result<(Network, wgc_core::net::NetSummary), NetError> {
    Network::from_xml(
        xml.as_bytes(),
        Path::new("fixture.net.xml"),
        LoadOptions::default(),
    )
}

#[test]
fn keeps_taxi_lanes_edges_and_connections() {
    let (net, s) = parse(SMALL).unwrap();
    assert_eq!(s.junctions, 4);
    assert_eq!(net.num_nodes(), 3, "P is touched by no taxi edge");
    assert!(net.node_by_id("P").is_err());
    let ids: Vec<&str> = net.edges().iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["ab", "ba", "bc"]);
    assert_eq!(s.dropped.internal, 1);
    assert_eq!(s.dropped.special, 2);
    assert_eq!(s.dropped.no_taxi_lane, 2, "cb and bp");
    let ab = net.edge(net.edge_by_id("ab").unwrap());
    assert_eq!(ab.lanes, 2, "the bus lane does not count");
    assert_eq!(
        ab.taxi_lane, 1,
        "a taxi stops on lane 1, not on the bus lane"
    );
    let ba = net.edge(net.edge_by_id("ba").unwrap());
    assert_eq!(ba.taxi_lane, 0);
    assert_eq!(
        ab.length, 101.5,
        "the longest taxi lane, not the bus lane's 200"
    );
    assert_eq!(
        ab.speed, 12.5,
        "the fastest taxi lane, not the bus lane's 20"
    );
    let b = net.node(net.node_by_id("B").unwrap());
    assert_eq!((b.x, b.y), (100.0, 0.0));
    // ab -> bc by two taxi lane pairs (one turn); ab -> ba only from the bus lane,
    // ab -> bp into a pedestrian edge, cb is dropped, :B_0 is internal.
    assert_eq!(s.lane_connections, 2);
    assert_eq!(s.turns, 1);
    let (ab, bc) = (net.edge_by_id("ab").unwrap(), net.edge_by_id("bc").unwrap());
    assert_eq!(net.successors(ab), &[bc]);
    assert!(net.successors(bc).is_empty());
    assert_eq!(s.components, 3);
    assert_eq!(s.largest_component, 1);
}

#[test]
fn unknown_ids_are_errors() {
    let (net, _) = parse(SMALL).unwrap();
    assert!(matches!(net.edge_by_id("nope"), Err(NetError::UnknownEdge(id)) if id == "nope"));
    assert!(matches!(net.node_by_id("Z"), Err(NetError::UnknownNode(id)) if id == "Z"));
}

#[test]
fn missing_file_names_the_path() {
    let err = Network::load(Path::new("/no/such/dir/x.net.xml")).unwrap_err();
    match &err {
        NetError::Io { path, .. } => assert_eq!(path, Path::new("/no/such/dir/x.net.xml")),
        other => panic!("expected Io, got {other:?}"),
    }
    assert!(err.to_string().contains("/no/such/dir/x.net.xml"));
}

#[test]
fn malformed_xml_gives_line_and_column() {
    let xml = SMALL.replace(
        r#"<lane id="ba_0" index="0" speed="10.00" length="100.00" shape="0,0 1,1"/>"#,
        r#"<lane id="ba_0" index="0" speed="10.00" length="100.00" shape="0,0 1,1">"#,
    );
    let line = xml
        .lines()
        .position(|l| l.contains("ba_0\" index"))
        .unwrap() as u64
        + 1;
    match parse(&xml).unwrap_err() {
        NetError::Xml {
            line: l,
            column,
            message,
            ..
        } => {
            // The unclosed <lane> is noticed at the </edge> on the next line.
            assert_eq!(l, line + 1, "{message}");
            assert_eq!(column, 5, "{message}");
            assert!(
                message.contains("lane") || message.contains("edge"),
                "{message}"
            );
        }
        other => panic!("expected Xml, got {other:?}"),
    }
}

#[test]
fn truncated_file_is_an_error() {
    let cut = &SMALL[..SMALL.find("<connection").unwrap()];
    let err = parse(cut).unwrap_err();
    assert!(matches!(err, NetError::Xml { .. }), "{err:?}");
    assert!(err.to_string().contains("still open"), "{err}");
}

#[test]
fn edge_with_missing_junction_is_named() {
    let xml = SMALL.replace(r#"from="C" to="B""#, r#"from="Q" to="B""#);
    match parse(&xml).unwrap_err() {
        NetError::MissingJunction {
            edge,
            junction,
            line,
            ..
        } => {
            assert_eq!((edge.as_str(), junction.as_str()), ("cb", "Q"));
            let expected = xml.lines().position(|l| l.contains(r#"id="cb""#)).unwrap() as u64 + 1;
            assert_eq!(line, expected);
        }
        other => panic!("expected MissingJunction, got {other:?}"),
    }
}

#[test]
fn connection_to_undefined_edge_is_located() {
    let xml = SMALL.replace(r#"from="cb" to="ba""#, r#"from="cb" to="zz""#);
    match parse(&xml).unwrap_err() {
        NetError::Content { line, message, .. } => {
            assert!(message.contains("zz"), "{message}");
            let expected = xml.lines().position(|l| l.contains(r#"to="zz""#)).unwrap() as u64 + 1;
            assert_eq!(line, expected);
        }
        other => panic!("expected Content, got {other:?}"),
    }
}

#[test]
fn bad_numbers_and_missing_attributes_are_content_errors() {
    let xml = SMALL.replace(r#"length="50.00""#, r#"length="fifty""#);
    let err = parse(&xml).unwrap_err();
    assert!(
        matches!(err, NetError::Content { .. }) && err.to_string().contains("fifty"),
        "{err}"
    );
    let xml = SMALL.replace(
        r#"id="C" type="dead_end" x="150.00""#,
        r#"id="C" type="dead_end""#,
    );
    let err = parse(&xml).unwrap_err();
    assert!(err.to_string().contains("lacks the attribute x"), "{err}");
}

#[test]
fn no_taxi_edge_is_an_error() {
    let xml = r#"<net><edge id="e" from="A" to="B"><lane index="0" allow="bicycle" speed="5" length="10"/></edge>
        <junction id="A" x="0" y="0"/><junction id="B" x="1" y="0"/></net>"#;
    assert!(matches!(
        parse(xml).unwrap_err(),
        NetError::NoUsableEdge { .. }
    ));
    assert!(matches!(
        parse("<net/>").unwrap_err(),
        NetError::NoUsableEdge { .. }
    ));
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    enc.write_all(bytes).unwrap();
    enc.finish().unwrap()
}

#[test]
fn gzip_is_detected_by_magic_bytes_not_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("small.net.xml");
    std::fs::write(&plain, SMALL).unwrap();
    let packed = dir.path().join("packed.xml"); // no .gz on purpose
    std::fs::write(&packed, gzip(SMALL.as_bytes())).unwrap();
    let a = Network::load(&plain).unwrap();
    let b = Network::load(&packed).unwrap();
    assert_eq!(a.edges(), b.edges());
    assert_eq!(a.nodes(), b.nodes());
    // A broken line inside the compressed file is still located.
    let broken = SMALL.replace("<junction id=\"C\"", "<junction id=\"C\" id=\"C\"");
    std::fs::write(&packed, gzip(broken.as_bytes())).unwrap();
    match Network::load(&packed).unwrap_err() {
        NetError::Xml { line, path, .. } => {
            assert_eq!(path, packed);
            assert_eq!(
                line,
                broken
                    .lines()
                    .position(|l| l.contains("id=\"C\" id"))
                    .unwrap() as u64
                    + 1
            );
        }
        other => panic!("expected Xml, got {other:?}"),
    }
    // Truncated compressed data is an error, not a panic.
    let full = gzip(SMALL.as_bytes());
    std::fs::write(&packed, &full[..full.len() / 2]).unwrap();
    assert!(Network::load(&packed).is_err());
}

fn grid10() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("nets/grid10.net.xml")
}

#[test]
fn committed_grid10_parses() {
    let (net, s) = Network::load_with(&grid10(), LoadOptions::default()).unwrap();
    assert_eq!(net.num_nodes(), 100);
    assert_eq!(net.num_edges(), 360);
    assert_eq!(s.components, 1);
    let e = net.edge(net.edge_by_id("B1C1").unwrap());
    assert_eq!(net.node(e.from).id, "B1");
    assert_eq!(net.node(e.to).id, "C1");
    assert!(e.length > 350.0 && e.length <= 400.0, "{e:?}");
    assert!((e.speed - 13.89).abs() < 1e-9);
    // Into an interior junction: straight, left, right, and netgenerate's U-turn.
    let succ: Vec<&str> = net
        .successors(net.edge_by_id("B1C1").unwrap())
        .iter()
        .map(|&s| net.edge(s).id.as_str())
        .collect();
    let mut sorted = succ.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, ["C1B1", "C1C0", "C1C2", "C1D1"]);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A file cut anywhere before the root's end tag is rejected, never a panic.
    /// (quick-xml accepts a file that ends inside that last tag, "</ne": all the
    /// content was read by then.)
    #[test]
    fn truncations_are_rejected(cut in 0..SMALL.rfind("</net>").unwrap() + 1) {
        let r = Network::from_xml(&SMALL.as_bytes()[..cut], Path::new("cut"), LoadOptions::default());
        prop_assert!(r.is_err(), "accepted a file cut at byte {}", cut);
    }

    /// Random byte edits and garbage never make the parser panic.
    #[test]
    fn garbage_never_panics(
        edits in prop::collection::vec((0usize..SMALL.len(), any::<u8>()), 1..8),
        garbage in prop::collection::vec(any::<u8>(), 0..200),
    ) {
        let mut bytes = SMALL.as_bytes().to_vec();
        for (i, b) in edits {
            bytes[i] = b;
        }
        let _ = Network::from_xml(&bytes, Path::new("edited"), LoadOptions { largest_component_only: true });
        let _ = Network::from_xml(&garbage, Path::new("garbage"), LoadOptions::default());
    }
}
