//! events.csv: fixed columns, quoting, and rows on disk as soon as they are logged.

use wgc_sumo::events::{csv_row, EdgePath, Event, EventKind, EventLog, EVENTS_HEADER};
use wgc_sumo::output::write_events_csv;

fn s(x: &str) -> String {
    x.to_string()
}

fn sample() -> Vec<Event> {
    vec![
        Event {
            time: 0.0,
            kind: EventKind::TaxiIdle {
                taxi: s("taxi0"),
                edge: s("A0A1"),
                odometer: 0.0,
            },
        },
        Event {
            time: 3.5,
            kind: EventKind::Request {
                person: s("p0"),
                edge: s("B1B2"),
                dest: s("C3C4"),
                patience: 12.3456,
            },
        },
        Event {
            time: 4.0,
            kind: EventKind::Recommendation {
                taxi: s("taxi0"),
                path: EdgePath::from_ids(["A1A2", "A2A3", "A3B3"]),
                expected_alloc: Some(41.25),
            },
        },
        Event {
            time: 9.0,
            kind: EventKind::Match {
                taxi: s("taxi0"),
                reservation: s("0"),
                person: s("p0"),
                edge: s("B1B2"),
                odometer: 812.345,
            },
        },
        Event {
            time: 9.0,
            kind: EventKind::Abandon {
                person: s("odd,\"id\""),
                edge: s("B1B2"),
            },
        },
        Event {
            time: 600.0,
            kind: EventKind::TaxiEnd {
                taxi: s("taxi0"),
                odometer: 4000.0,
            },
        },
    ]
}

#[test]
fn rows_have_fixed_columns() {
    assert_eq!(
        EVENTS_HEADER,
        "time,event,taxi,person,reservation,edge,dest,value,odometer,path,still,note"
    );
    let rows: Vec<String> = sample().iter().map(csv_row).collect();
    assert_eq!(rows[0], "0.00,idle,taxi0,,,A0A1,,,0.00,,,");
    assert_eq!(rows[1], "3.50,request,,p0,,B1B2,C3C4,12.346,,,,");
    assert_eq!(
        rows[2],
        "4.00,recommendation,taxi0,,,A1A2,,41.250,,A1A2 A2A3 A3B3,,"
    );
    assert_eq!(rows[3], "9.00,match,taxi0,p0,0,B1B2,,,812.35,,,");
    assert_eq!(rows[4], "9.00,abandon,,\"odd,\"\"id\"\"\",,B1B2,,,,,,");
    assert_eq!(rows[5], "600.00,end,taxi0,,,,,,4000.00,,,");
    let idle = [
        Event {
            time: 30.0,
            kind: EventKind::IdleStill {
                taxi: "taxi0".into(),
                still: 12.5,
            },
        },
        Event {
            time: 60.0,
            kind: EventKind::IdleOnEdge {
                edge: "A0A1".into(),
                idle: 120.0,
                still: 40.25,
            },
        },
    ];
    assert_eq!(csv_row(&idle[0]), "30.00,idle_still,taxi0,,,,,,,,12.50,");
    assert_eq!(
        csv_row(&idle[1]),
        "60.00,idle_edge,,,,A0A1,,120.00,,,40.25,"
    );
    // Twelve columns in every row (quoted commas aside).
    for r in rows[..4]
        .iter()
        .chain(&[csv_row(&idle[0]), csv_row(&idle[1])])
    {
        assert_eq!(r.split(',').count(), 12, "{r}");
    }
    let fallback = Event {
        time: 12.0,
        kind: EventKind::Fallback {
            kind: wgc_sumo::events::FallbackKind::RouteRefused,
            taxi: s("taxi0"),
            person: String::new(),
            edge: s("A1A2"),
            note: s("vehicle set 0x57 refused: no connection, really"),
        },
    };
    assert_eq!(
        csv_row(&fallback),
        "12.00,fallback,taxi0,,,A1A2,,,,,,\"route_refused: vehicle set 0x57 refused: no connection, really\""
    );
}

#[test]
fn each_flush_puts_every_row_so_far_on_disk_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("events.csv");
    let lines = || std::fs::read_to_string(&path).unwrap().lines().count();
    let mut log = EventLog::create(&path).unwrap();
    assert_eq!(log.path(), Some(path.as_path()));
    assert_eq!(lines(), 1, "the header is written at once");
    let events = sample();
    let (first, rest) = events.split_at(2);
    for e in first {
        log.push(e.clone()).unwrap();
    }
    // Within a step the rows wait; the step's flush writes them all.
    assert_eq!(lines(), 1);
    log.flush().unwrap();
    assert_eq!(lines(), 3);
    for e in rest {
        log.push(e.clone()).unwrap();
    }
    log.flush().unwrap();
    // A run killed now would leave every row logged so far, each ending its line.
    let streamed = std::fs::read_to_string(&path).unwrap();
    assert!(streamed.ends_with('\n'));
    assert_eq!(lines(), events.len() + 1);
    assert_eq!(log.events(), events.as_slice());
    let batch = dir.path().join("batch.csv");
    write_events_csv(&batch, log.events()).unwrap();
    assert_eq!(std::fs::read_to_string(&batch).unwrap(), streamed);
}

#[test]
fn a_log_dropped_before_its_flush_still_writes_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("events.csv");
    let mut log = EventLog::create(&path).unwrap();
    for e in sample() {
        log.push(e).unwrap();
    }
    drop(log);
    let rows = std::fs::read_to_string(&path).unwrap().lines().count();
    assert_eq!(rows, sample().len() + 1);
}

#[test]
fn unwritable_path_is_an_error_naming_it() {
    let err = EventLog::create(std::path::Path::new("/nonexistent/dir/events.csv")).unwrap_err();
    assert!(
        err.to_string().contains("/nonexistent/dir/events.csv"),
        "{err}"
    );
    let mut mem = EventLog::in_memory();
    mem.log(
        1.0,
        EventKind::Abandon {
            person: s("p"),
            edge: s("e"),
        },
    )
    .unwrap();
    assert_eq!(mem.events().len(), 1);
    assert_eq!(mem.path(), None);
}
