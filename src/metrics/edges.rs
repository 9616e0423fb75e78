//! Per edge, from the events: requests made, served (picked up) and abandoned there,
//! and where idle taxis spent their time (from the `idle_edge` samples). This is what
//! the report's map draws: aggregates, never one mark per event.

use std::collections::BTreeMap;

use crate::events::{Event, EventKind};

/// One edge's totals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeTotals {
    pub requests: usize,
    /// Requests made on this edge that were picked up.
    pub served: usize,
    pub abandoned: usize,
    /// Idle taxi-seconds on the edge, and those standing still.
    pub idle_s: f64,
    pub idle_still_s: f64,
}

/// Totals by edge id (sorted). A request's edge is where it was made, so served and
/// abandoned counts are by the passenger's edge.
pub fn edge_totals(events: &[Event]) -> BTreeMap<String, EdgeTotals> {
    let mut out: BTreeMap<String, EdgeTotals> = BTreeMap::new();
    let mut origin: std::collections::HashMap<&str, &str> = Default::default();
    for ev in events {
        match &ev.kind {
            EventKind::Request { person, edge, .. } => {
                origin.insert(person, edge);
                out.entry(edge.clone()).or_default().requests += 1;
            }
            EventKind::Pickup { person, edge, .. } => {
                let e = origin.get(person.as_str()).copied().unwrap_or(edge);
                out.entry(e.to_string()).or_default().served += 1;
            }
            EventKind::Abandon { person, edge } => {
                let e = origin.get(person.as_str()).copied().unwrap_or(edge);
                out.entry(e.to_string()).or_default().abandoned += 1;
            }
            EventKind::IdleOnEdge { edge, idle, still } => {
                let t = out.entry(edge.clone()).or_default();
                t.idle_s += idle;
                t.idle_still_s += still;
            }
            _ => {}
        }
    }
    out
}
