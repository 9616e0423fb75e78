//! Events against SUMO's tripinfo: agreement on the committed fixture, and each
//! kind of disagreement detected.

use std::path::Path;

use wgc_sumo::events::{Event, EventKind};
use wgc_sumo::metrics::crosscheck;
use wgc_sumo::tripinfo::TripInfos;

fn fixture() -> TripInfos {
    TripInfos::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/grid10-tripinfo.xml"),
    )
    .unwrap()
}

/// The events a faithful controller would have logged for the fixture's persons,
/// each pickup seen `lag` seconds late.
fn events_of(t: &TripInfos, lag: f64) -> Vec<Event> {
    let mut out = Vec::new();
    for p in &t.persons {
        out.push(Event {
            time: p.depart,
            kind: EventKind::Request {
                person: p.id.clone(),
                edge: "e".into(),
                dest: "d".into(),
                patience: 1e9,
            },
        });
        let r = &p.rides[0];
        if let (Some(v), Some(board)) = (&r.vehicle, r.depart) {
            out.push(Event {
                time: board + lag,
                kind: EventKind::Pickup {
                    taxi: v.clone(),
                    person: p.id.clone(),
                    edge: "e".into(),
                    odometer: 0.0,
                },
            });
        }
    }
    out
}

#[test]
fn faithful_events_agree() {
    let t = fixture();
    let c = crosscheck(&events_of(&t, 1.0), &t);
    assert_eq!(c.served_events, 11);
    assert_eq!(c.served_tripinfo, 11);
    assert!(c.missing_in_tripinfo.is_empty() && c.vehicle_mismatches.is_empty());
    assert_eq!(c.max_pickup_time_diff, Some(1.0));
    // The events' waits are one second longer than SUMO's (the lag).
    let (a, b) = (c.wait_mean_events.unwrap(), c.wait_mean_tripinfo.unwrap());
    assert!((a - b - 1.0).abs() < 1e-9, "{a} vs {b}");
    assert!(c.agrees(1.0));
    assert!(!c.agrees(0.5));
}

#[test]
fn disagreements_are_found() {
    let t = fixture();
    let mut e = events_of(&t, 0.0);
    // Claim the first served person rode another taxi.
    let first = e
        .iter_mut()
        .find_map(|ev| match &mut ev.kind {
            EventKind::Pickup { taxi, person, .. } => {
                *taxi = "taxi-x".into();
                Some(person.clone())
            }
            _ => None,
        })
        .unwrap();
    // And claim someone SUMO never picked up was served.
    let never = t
        .persons
        .iter()
        .find(|p| p.rides[0].vehicle.is_none())
        .unwrap();
    e.push(Event {
        time: 500.0,
        kind: EventKind::Pickup {
            taxi: "taxi0".into(),
            person: never.id.clone(),
            edge: "e".into(),
            odometer: 0.0,
        },
    });
    let c = crosscheck(&e, &t);
    assert_eq!(c.vehicle_mismatches, vec![first]);
    assert_eq!(c.missing_in_tripinfo, vec![never.id.clone()]);
    assert_eq!(c.served_events, 12);
    assert!(!c.agrees(10.0));
}
