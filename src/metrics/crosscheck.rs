//! Served rides and waits from the events, compared with SUMO's tripinfo: the two
//! must tell the same story, or the loop misread SUMO's state.

use std::collections::HashMap;

use serde::Serialize;

use super::stats::ser_opt_f64;
use crate::events::{Event, EventKind};
use crate::tripinfo::TripInfos;

/// How events and tripinfo agree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossCheck {
    /// Pickups in the events.
    pub served_events: usize,
    /// The run's passengers whose first ride has a vehicle in tripinfo.
    pub served_tripinfo: usize,
    /// Picked up per the events, but with no vehicle (or no record) in tripinfo.
    pub missing_in_tripinfo: Vec<String>,
    /// Picked up by a different taxi than the events say.
    pub vehicle_mismatches: Vec<String>,
    /// Largest |pickup time in events - boarding time in tripinfo|, seconds.
    #[serde(serialize_with = "ser_opt_f64")]
    pub max_pickup_time_diff: Option<f64>,
    /// Mean request-to-pickup wait of the served, from events and from tripinfo's
    /// `waitingTime`, over the persons both count as served.
    #[serde(serialize_with = "ser_opt_f64")]
    pub wait_mean_events: Option<f64>,
    #[serde(serialize_with = "ser_opt_f64")]
    pub wait_mean_tripinfo: Option<f64>,
}

impl CrossCheck {
    /// True when every pickup is in tripinfo with the same taxi, within `tolerance`
    /// seconds (a step or two: the controller sees a pickup one step late).
    pub fn agrees(&self, tolerance: f64) -> bool {
        self.missing_in_tripinfo.is_empty()
            && self.vehicle_mismatches.is_empty()
            && self.served_events == self.served_tripinfo
            && self.max_pickup_time_diff.map_or(true, |d| d <= tolerance)
    }
}

/// The cross-check as `summary.json` keeps it: whether events and tripinfo tell
/// the same story of who was served by whom, and by how much they differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TripinfoAgreement {
    pub agrees: bool,
    pub served_events: usize,
    pub served_tripinfo: usize,
    pub missing_in_tripinfo: usize,
    pub vehicle_mismatches: usize,
}

impl CrossCheck {
    /// What the summary keeps. SUMO's ride `depart` is when the taxi pulls away
    /// with the passenger, which in traffic can be a minute after boarding: only
    /// who and how many must agree, as the run report says.
    pub fn agreement(&self) -> TripinfoAgreement {
        TripinfoAgreement {
            agrees: self.agrees(f64::INFINITY),
            served_events: self.served_events,
            served_tripinfo: self.served_tripinfo,
            missing_in_tripinfo: self.missing_in_tripinfo.len(),
            vehicle_mismatches: self.vehicle_mismatches.len(),
        }
    }
}

/// Compares the pickups in `events` with the rides in `trips`.
pub fn crosscheck(events: &[Event], trips: &TripInfos) -> CrossCheck {
    let mut requested: HashMap<&str, f64> = HashMap::new();
    let mut pickups: Vec<(&str, &str, f64)> = Vec::new();
    for ev in events {
        match &ev.kind {
            EventKind::Request { person, .. } => {
                requested.insert(person, ev.time);
            }
            EventKind::Pickup { taxi, person, .. } => pickups.push((person, taxi, ev.time)),
            _ => {}
        }
    }
    let persons: HashMap<&str, _> = trips.persons.iter().map(|p| (p.id.as_str(), p)).collect();
    // Only the run's passengers: a scenario's own persons (bus riders) are not.
    let served_tripinfo = trips
        .persons
        .iter()
        .filter(|p| requested.contains_key(p.id.as_str()))
        .filter(|p| p.rides.first().is_some_and(|r| r.vehicle.is_some()))
        .count();
    let (mut missing, mut mismatched) = (Vec::new(), Vec::new());
    let mut max_diff: Option<f64> = None;
    let (mut sum_ev, mut sum_ti, mut n) = (0.0, 0.0, 0usize);
    for &(person, taxi, t) in &pickups {
        let ride = persons.get(person).and_then(|p| p.rides.first());
        match ride.and_then(|r| r.vehicle.as_deref().map(|v| (r, v))) {
            None => missing.push(person.to_string()),
            Some((r, v)) => {
                if v != taxi {
                    mismatched.push(person.to_string());
                }
                if let Some(board) = r.depart {
                    let d = (board - t).abs();
                    max_diff = Some(max_diff.map_or(d, |m: f64| m.max(d)));
                }
                if let Some(&req) = requested.get(person) {
                    sum_ev += t - req;
                    sum_ti += r.waiting_time;
                    n += 1;
                }
            }
        }
    }
    missing.sort();
    mismatched.sort();
    CrossCheck {
        served_events: pickups.len(),
        served_tripinfo,
        missing_in_tripinfo: missing,
        vehicle_mismatches: mismatched,
        max_pickup_time_diff: max_diff,
        wait_mean_events: (n > 0).then(|| sum_ev / n as f64),
        wait_mean_tripinfo: (n > 0).then(|| sum_ti / n as f64),
    }
}
