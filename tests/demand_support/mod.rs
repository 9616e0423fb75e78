//! Shared by the demand, metrics and strategy tests: the committed grid10 network
//! with its real SUMO ids, lane lengths and connections (a minimal reader for this
//! one file; the library's own `.net.xml` parser lives in `src/net/`), and the SUMO
//! binary of the project's `.venv`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use quick_xml::events::Event;
use quick_xml::Reader;
use wgc_sumo::net::{Edge, EdgeIdx, Network, Node, NodeIdx};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn grid10_path() -> PathBuf {
    root().join("nets/grid10.net.xml")
}

fn attr(e: &quick_xml::events::BytesStart, k: &str) -> Option<String> {
    e.try_get_attribute(k)
        .ok()
        .flatten()
        .map(|a| a.unescape_value().unwrap().into_owned())
}

/// nets/grid10.net.xml as a `Network`: junctions, non-internal edges (length and
/// speed of their first lane), and connections between them.
pub fn grid10() -> Network {
    let text = std::fs::read_to_string(grid10_path()).expect("nets/grid10.net.xml");
    let mut r = Reader::from_str(&text);
    let (mut nodes, mut raw_edges, mut conns) = (Vec::new(), Vec::new(), Vec::new());
    let mut current: Option<(String, String, String, u32)> = None;
    loop {
        match r.read_event().expect("valid XML") {
            Event::Start(e) | Event::Empty(e) => match e.local_name().as_ref() {
                b"edge" if attr(&e, "function").is_none() => {
                    current = Some((
                        attr(&e, "id").unwrap(),
                        attr(&e, "from").unwrap(),
                        attr(&e, "to").unwrap(),
                        0,
                    ));
                }
                b"edge" => current = None,
                b"lane" => {
                    if let Some((id, f, t, lanes)) = current.as_mut() {
                        if *lanes == 0 {
                            let len: f64 = attr(&e, "length").unwrap().parse().unwrap();
                            let speed: f64 = attr(&e, "speed").unwrap().parse().unwrap();
                            raw_edges.push((id.clone(), f.clone(), t.clone(), len, speed));
                        }
                        *lanes += 1;
                    }
                }
                b"junction" if attr(&e, "type").as_deref() != Some("internal") => {
                    nodes.push(Node {
                        id: attr(&e, "id").unwrap(),
                        x: attr(&e, "x").unwrap().parse().unwrap(),
                        y: attr(&e, "y").unwrap().parse().unwrap(),
                    });
                }
                b"connection" => {
                    let (f, t) = (attr(&e, "from").unwrap(), attr(&e, "to").unwrap());
                    if !f.starts_with(':') && !t.starts_with(':') {
                        conns.push((f, t));
                    }
                }
                _ => {}
            },
            Event::End(e) if e.local_name().as_ref() == b"edge" => current = None,
            Event::Eof => break,
            _ => {}
        }
    }
    let node_ix = |id: &str| NodeIdx(nodes.iter().position(|n: &Node| n.id == id).unwrap() as u32);
    let edges: Vec<Edge> = raw_edges
        .iter()
        .map(|(id, f, t, len, speed)| Edge {
            id: id.clone(),
            from: node_ix(f),
            to: node_ix(t),
            lanes: 2,
            length: *len,
            speed: *speed,
        })
        .collect();
    let edge_ix = |id: &str| EdgeIdx(edges.iter().position(|e| e.id == id).unwrap() as u32);
    let conns: Vec<(EdgeIdx, EdgeIdx)> = conns
        .iter()
        .map(|(f, t)| (edge_ix(f), edge_ix(t)))
        .collect();
    Network::from_parts(nodes, edges, &conns).expect("grid10 builds")
}

/// The real SUMO binary of the project's `.venv` (`scripts/setup-sumo`). Panics
/// with instructions when it is missing: SUMO tests fail, they never skip.
pub fn sumo_bin() -> PathBuf {
    let venv = std::env::var_os("WGC_SUMO_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv"));
    let bin = venv.join("lib/python3.11/site-packages/sumo/bin/sumo");
    if let Ok(entries) = std::fs::read_dir(venv.join("lib")) {
        for e in entries.flatten() {
            let cand = e.path().join("site-packages/sumo/bin/sumo");
            if cand.is_file() {
                return cand;
            }
        }
    }
    panic!(
        "SUMO not found at {}: run scripts/setup-sumo (SUMO tests never skip)",
        bin.display()
    );
}

/// Runs SUMO with `args` in `dir`; panics with SUMO's output when it fails.
pub fn run_sumo(dir: &Path, args: &[&str]) -> String {
    let bin = sumo_bin();
    let sumo_home = bin.parent().and_then(|p| p.parent()).unwrap().to_path_buf();
    let out = Command::new(&bin)
        .current_dir(dir)
        .env("SUMO_HOME", sumo_home)
        .args(args)
        .output()
        .expect("SUMO starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "sumo {args:?} failed:\n{text}");
    text
}
