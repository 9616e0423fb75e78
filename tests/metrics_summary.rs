//! The summary from a hand-made event stream with known answers, its JSON, its
//! invariants, and the errors for impossible event orders.

use std::collections::BTreeMap;

use wgc_sumo::events::{EdgePath, Event, EventKind};
use wgc_sumo::metrics::MetricsError;
use wgc_sumo::output::summary_csv;
use wgc_sumo::summary::{Accounting, Extras, Settings, Summary};

fn settings() -> Settings {
    Settings {
        strategy: wgc_core::strategy::StrategyKind::Random,
        fleet: 3,
        seed: 7,
        end: 100.0,
        warmup: 0.0,
        network: "nets/grid10.net.xml".into(),
        sumo_dispatch: "traci".into(),
        sumo_dispatch_period: 60.0,
        sumo_idle: "randomCircling".into(),
        hotspots: vec!["B1B2".into(), "C3C4".into()],
        extra: Extras {
            strategy: BTreeMap::from([("random.path_len".to_string(), "4".to_string())]),
            patience_mean: Some("90".into()),
            ..Extras::default()
        },
    }
}

fn s(x: &str) -> String {
    x.to_string()
}

fn ev(time: f64, kind: EventKind) -> Event {
    Event { time, kind }
}

fn idle(t: f64, taxi: &str, odo: f64) -> Event {
    ev(
        t,
        EventKind::TaxiIdle {
            taxi: s(taxi),
            edge: s("A0A1"),
            odometer: odo,
        },
    )
}
fn request(t: f64, p: &str) -> Event {
    ev(
        t,
        EventKind::Request {
            person: s(p),
            edge: s("B1B2"),
            dest: s("C3C4"),
            patience: 180.0,
        },
    )
}
fn matched(t: f64, taxi: &str, p: &str, odo: f64) -> Event {
    ev(
        t,
        EventKind::Match {
            taxi: s(taxi),
            reservation: format!("r{p}"),
            person: s(p),
            edge: s("B1B2"),
            odometer: odo,
        },
    )
}
fn pickup(t: f64, taxi: &str, p: &str, odo: f64) -> Event {
    ev(
        t,
        EventKind::Pickup {
            taxi: s(taxi),
            person: s(p),
            edge: s("B1B2"),
            odometer: odo,
        },
    )
}
fn dropoff(t: f64, taxi: &str, p: &str, odo: f64) -> Event {
    ev(
        t,
        EventKind::DropOff {
            taxi: s(taxi),
            person: s(p),
            edge: s("C3C4"),
            odometer: odo,
        },
    )
}

/// Three taxis, four passengers: one delivered, one in a taxi at the end, one
/// abandoned, one still waiting.
fn story() -> Vec<Event> {
    vec![
        idle(0.0, "taxi0", 0.0),
        idle(0.0, "taxi1", 0.0),
        idle(0.0, "taxi2", 0.0),
        ev(
            1.0,
            EventKind::Recommendation {
                taxi: s("taxi0"),
                path: EdgePath::from_ids(["A1A2", "A2A3"]),
                expected_alloc: Some(12.5),
            },
        ),
        ev(
            1.0,
            EventKind::Recommendation {
                taxi: s("taxi1"),
                path: EdgePath::from_ids(["A1B1"]),
                expected_alloc: None,
            },
        ),
        request(10.0, "p0"),
        request(12.0, "p1"),
        matched(15.0, "taxi0", "p0", 150.0),
        request(20.0, "p2"),
        pickup(25.0, "taxi0", "p0", 250.0),
        request(30.0, "p3"),
        matched(40.0, "taxi1", "p1", 400.0),
        ev(
            50.0,
            EventKind::Abandon {
                person: s("p2"),
                edge: s("B1B2"),
            },
        ),
        dropoff(60.0, "taxi0", "p0", 1250.0),
        idle(60.0, "taxi0", 1250.0),
        pickup(70.0, "taxi1", "p1", 700.0),
        ev(
            100.0,
            EventKind::TaxiEnd {
                taxi: s("taxi0"),
                odometer: 1500.0,
            },
        ),
        ev(
            100.0,
            EventKind::TaxiEnd {
                taxi: s("taxi1"),
                odometer: 1200.0,
            },
        ),
        ev(
            100.0,
            EventKind::TaxiEnd {
                taxi: s("taxi2"),
                odometer: 900.0,
            },
        ),
    ]
}

fn close(a: Option<f64>, b: f64) {
    let a = a.unwrap();
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

#[test]
fn known_numbers() {
    let sum = Summary::from_events(&story(), settings()).unwrap();
    let d = &sum.drivers.time_to_allocation;
    // Allocations after 15 s (taxi0) and 40 s (taxi1).
    assert_eq!(d.count, 2);
    close(d.mean, 27.5);
    close(d.p50, 27.5);
    close(d.p95, 15.0 + 0.95 * 25.0);
    close(d.worst, 40.0);
    // Open at the end: taxi0 idle since 60, taxi2 since 0.
    let c = &sum.drivers.censored;
    assert_eq!(c.count, 2);
    close(c.mean, 70.0);
    close(c.worst, 100.0);

    let p = &sum.passengers;
    assert_eq!(
        (p.requests, p.served, p.delivered, p.in_vehicle),
        (4, 2, 1, 1)
    );
    assert_eq!(
        (p.abandoned, p.still_waiting, p.assigned, p.waiting),
        (1, 1, 0, 1)
    );
    p.accounting().check().unwrap();
    // Request to pickup: p0 15 s, p1 58 s. Request to match: 5 s and 28 s.
    assert_eq!(p.wait.count, 2);
    close(p.wait.mean, 36.5);
    close(p.wait.worst, 58.0);
    close(p.wait_for_match.mean, 16.5);

    // Odometers: 3.6 km in all; occupied 1.0 km (taxi0) + 0.5 km (taxi1, still
    // aboard at the end); empty 2.1 km over 2 served.
    let x = &sum.distance;
    assert!((x.total_km - 3.6).abs() < 1e-9);
    assert!((x.occupied_km - 1.5).abs() < 1e-9);
    assert!((x.empty_km - 2.1).abs() < 1e-9);
    close(x.empty_km_per_served, 1.05);
    assert_eq!(sum.recommendations, 2);
}

#[test]
fn json_is_stable_and_rounded() {
    let mut events = story();
    // Out-of-order input gives the same answer (events are sorted by time).
    events.reverse();
    let a = Summary::from_events(&story(), settings())
        .unwrap()
        .to_json();
    let b = Summary::from_events(&events, settings()).unwrap();
    // Reversal also reverses same-time events, which does not change this story.
    assert_eq!(a, b.to_json());
    assert!(a.ends_with("}\n"));
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["drivers"]["time_to_allocation"]["p95"], 38.75);
    assert_eq!(v["passengers"]["wait"]["mean"], 36.5);
    assert_eq!(v["distance"]["empty_km_per_served"], 1.05);
    assert_eq!(v["settings"]["sumo_idle"], "randomCircling");
    assert_eq!(v["settings"]["extra"]["random.path_len"], "4");
    // One flat object, its keys sorted, whichever field they come from.
    let keys: Vec<&String> = v["settings"]["extra"].as_object().unwrap().keys().collect();
    assert_eq!(keys, ["patience.mean", "random.path_len"]);
    // Field order is the declaration order.
    let order: Vec<usize> = [
        "\"settings\"",
        "\"drivers\"",
        "\"passengers\"",
        "\"distance\"",
        "\"recommendations\"",
    ]
    .iter()
    .map(|k| a.find(k).unwrap())
    .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{a}");
    // Thirds are rounded to thousandths.
    let mut e = story();
    e.push(matched(90.0 + 1.0 / 3.0, "taxi2", "p3", 900.0));
    let j = Summary::from_events(&e, settings()).unwrap().to_json();
    assert!(j.contains("90.333"), "{j}");
    assert!(!j.contains("90.3333"), "{j}");
}

#[test]
fn empty_run_has_no_statistics_but_holds_accounting() {
    let sum = Summary::from_events(&[], settings()).unwrap();
    assert_eq!(sum.drivers.time_to_allocation.count, 0);
    assert_eq!(sum.drivers.time_to_allocation.mean, None);
    assert_eq!(sum.distance.empty_km_per_served, None);
    sum.passengers.accounting().check().unwrap();
    let v: serde_json::Value = serde_json::from_str(&sum.to_json()).unwrap();
    assert!(v["drivers"]["time_to_allocation"]["mean"].is_null());
}

#[test]
fn impossible_orders_are_errors() {
    let base = vec![idle(0.0, "taxi0", 0.0), request(1.0, "p0")];
    let cases: Vec<(Vec<Event>, &str)> = vec![
        (
            vec![matched(2.0, "taxi0", "p9", 0.0)],
            "never made a request",
        ),
        (vec![request(2.0, "p0")], "requested twice"),
        (
            vec![
                matched(2.0, "taxi0", "p0", 0.0),
                matched(3.0, "taxi1", "p0", 0.0),
            ],
            "already assigned",
        ),
        (
            vec![
                pickup(2.0, "taxi0", "p0", 0.0),
                ev(
                    3.0,
                    EventKind::Abandon {
                        person: s("p0"),
                        edge: s("e"),
                    },
                ),
            ],
            "already in a vehicle",
        ),
        (vec![dropoff(2.0, "taxi0", "p0", 0.0)], "already waiting"),
    ];
    for (extra, msg) in cases {
        let mut e = base.clone();
        e.extend(extra);
        let err = Summary::from_events(&e, settings()).unwrap_err();
        assert!(err.to_string().contains(msg), "{err} should say {msg}");
    }
}

#[test]
fn pickup_without_match_counts_as_matched_then() {
    // SUMO's own dispatchers are seen only at pickup.
    let e = vec![
        idle(0.0, "taxi0", 0.0),
        request(5.0, "p0"),
        pickup(30.0, "taxi0", "p0", 200.0),
    ];
    let sum = Summary::from_events(&e, settings()).unwrap();
    close(sum.drivers.time_to_allocation.mean, 30.0);
    close(sum.passengers.wait.mean, 25.0);
    close(sum.passengers.wait_for_match.mean, 25.0);
}

#[test]
fn accounting_check() {
    let ok = Accounting {
        requests: 10,
        served: 4,
        abandoned: 3,
        still_waiting: 3,
    };
    ok.check().unwrap();
    let bad = Accounting {
        requests: 10,
        served: 4,
        abandoned: 3,
        still_waiting: 2,
    };
    let err = bad.check().unwrap_err();
    assert!(matches!(err, MetricsError::Accounting { requests: 10, .. }));
    assert!(err.to_string().contains("10 requests"), "{err}");
}

#[test]
fn summary_csv_flattens_in_a_fixed_order() {
    let sum = Summary::from_events(&story(), settings()).unwrap();
    let csv = summary_csv(&sum);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2);
    let header: Vec<&str> = lines[0].split(',').collect();
    let row: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(header.len(), row.len());
    let get = |k: &str| row[header.iter().position(|h| *h == k).unwrap()];
    assert_eq!(get("passengers.requests"), "4");
    assert_eq!(get("drivers.time_to_allocation.mean"), "27.5");
    assert_eq!(get("settings.strategy"), "random");
    assert_eq!(csv, summary_csv(&sum));
}

fn fallback(t: f64, kind: wgc_sumo::events::FallbackKind) -> Event {
    ev(
        t,
        EventKind::Fallback {
            kind,
            taxi: s("taxi0"),
            person: String::new(),
            edge: s("A0A1"),
            note: s("why"),
        },
    )
}

fn recommendation(t: f64) -> Event {
    ev(
        t,
        EventKind::Recommendation {
            taxi: s("taxi0"),
            path: EdgePath::from_ids(["A1A2"]),
            expected_alloc: None,
        },
    )
}

#[test]
fn fallbacks_are_counted_by_kind_with_their_attempts() {
    use wgc_sumo::events::FallbackKind as F;
    let mut events = vec![idle(0.0, "taxi0", 0.0)];
    events.extend((0..8).map(|k| recommendation(f64::from(k))));
    events.push(fallback(1.0, F::RouteRefused));
    events.push(fallback(2.0, F::NoRecommendation));
    events.push(fallback(3.0, F::TaxiOffRoad));
    events.push(fallback(4.0, F::ForecastFailed));
    let f = Summary::from_events(&events, settings()).unwrap().fallbacks;
    assert_eq!(f.total, 4);
    assert_eq!((f.route_refused, f.no_recommendation), (1, 1));
    assert_eq!((f.taxi_off_road, f.forecast_failed), (1, 1));
    assert_eq!(f.recommendation_attempts, 10, "8 made and 2 fallen back");
    assert_eq!(f.dispatch_attempts, 0);
    let json = Summary::from_events(&events, settings()).unwrap().to_json();
    assert!(
        json.contains("\"fallbacks\": {\n    \"total\": 4,"),
        "{json}"
    );
}

#[test]
fn a_run_fails_past_the_threshold_and_its_floor() {
    use wgc_sumo::summary::FallbackStats;
    let f = FallbackStats {
        recommendation_attempts: 100,
        route_refused: 6,
        ..FallbackStats::default()
    };
    // 6 of 100 is past 5%, but not past a floor of 10.
    assert!(f.excess(0, 0.05, 10).is_empty());
    let e = f.excess(0, 0.05, 5);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].contains("6 of 100 recommendation attempts"), "{e:?}");
    assert!(f.excess(0, 0.10, 0).is_empty());
    // Forecasts have no floor: 2 failed of 20 is 10%.
    let f = FallbackStats {
        forecast_failed: 2,
        ..FallbackStats::default()
    };
    assert_eq!(f.excess(18, 0.05, 10).len(), 1);
    assert!(f.excess(18, 0.10, 10).is_empty());
    let f = FallbackStats {
        dispatch_attempts: 40,
        dispatch_refused: 12,
        ..FallbackStats::default()
    };
    assert!(f.excess(0, 0.05, 10)[0].contains("12 of 40 dispatches"));
}

#[test]
fn a_warmup_window_counts_what_starts_in_it_and_reports_the_run_without_it() {
    let mut st = settings();
    st.warmup = 30.0;
    let sum = Summary::from_events(&story(), st).unwrap();
    assert_eq!((sum.window.from, sum.window.to), (30.0, 100.0));
    // In [30, 100]: only taxi0's spell from 60 starts there (open, 40 s), and only
    // p3's request (still waiting).
    assert_eq!(sum.drivers.time_to_allocation.count, 0);
    assert_eq!(sum.drivers.censored.count, 1);
    close(sum.drivers.censored.mean, 40.0);
    let p = &sum.passengers;
    assert_eq!((p.requests, p.waiting, p.served), (1, 1, 0));
    p.accounting().check().unwrap();
    // Without warm-up: [0, 70], what a 70 s run would report.
    let nw = sum
        .no_warmup
        .as_ref()
        .expect("a warm-up gives the other window");
    assert_eq!((nw.window.from, nw.window.to), (0.0, 70.0));
    assert_eq!(nw.drivers.time_to_allocation.count, 2);
    close(nw.drivers.time_to_allocation.mean, 27.5);
    // Open at 70: taxi0 since 60, taxi2 since 0.
    assert_eq!(nw.drivers.censored.count, 2);
    close(nw.drivers.censored.mean, 40.0);
    let q = &nw.passengers;
    assert_eq!(
        (
            q.requests,
            q.served,
            q.delivered,
            q.in_vehicle,
            q.abandoned,
            q.waiting
        ),
        (4, 2, 1, 1, 1, 1)
    );
    // Without a warm-up there is no second window.
    assert!(Summary::from_events(&story(), settings())
        .unwrap()
        .no_warmup
        .is_none());
}

#[test]
fn idle_per_match_counts_all_idle_time_inside_the_window_even_of_spells_begun_before_it() {
    let mut st = settings();
    st.warmup = 30.0;
    let sum = Summary::from_events(&story(), st).unwrap();
    // In [30, 100]: taxi0 idle 60..100 (40 s), taxi1 30..40 (10 s, of its spell from
    // 0), taxi2 30..100 (70 s, idle since 0 and never matched, which the spells
    // that start in the window leave out); one match (taxi1 at 40).
    let d = &sum.drivers;
    close(Some(d.idle_in_window_s), 120.0);
    assert_eq!(d.matches_in_window, 1);
    close(d.idle_per_match_s, 120.0);
    // [0, 70]: 15 + 10 (taxi0), 40 (taxi1), 70 (taxi2); matches at 15 and 40.
    let nw = &sum
        .no_warmup
        .as_ref()
        .expect("the window without warm-up")
        .drivers;
    close(Some(nw.idle_in_window_s), 135.0);
    assert_eq!(nw.matches_in_window, 2);
    close(nw.idle_per_match_s, 67.5);

    // SUMO's dispatcher is seen only at the pickup: that is the match. Nobody
    // matched: no figure, not zero.
    let sumo = vec![
        idle(0.0, "taxi0", 0.0),
        idle(0.0, "taxi1", 0.0),
        request(10.0, "p0"),
        pickup(50.0, "taxi0", "p0", 100.0),
    ];
    let d = Summary::from_events(&sumo, settings()).unwrap().drivers;
    assert_eq!(d.matches_in_window, 1);
    close(d.idle_per_match_s, 150.0);
    let none = vec![idle(0.0, "taxi0", 0.0)];
    let d = Summary::from_events(&none, settings()).unwrap().drivers;
    assert_eq!((d.matches_in_window, d.idle_per_match_s), (0, None));
    close(Some(d.idle_in_window_s), 100.0);
}
