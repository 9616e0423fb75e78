//! What happens in a run, as a stream of timed events. The co-simulation loop emits
//! them; [`crate::metrics`] computes every statistic from them, nothing inline.
//! [`EventLog`] keeps the events in memory and writes each step's rows to
//! `events.csv` at the step's end in one write ([`EventLog::flush`]), so a run that
//! dies keeps every step it finished, each row whole.
//!
//! Ids are SUMO's (taxi vehicle ids, person ids, reservation ids, edge ids):
//! events are the boundary between the run and its outputs.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::text::csv_field;

/// A recommended path's edge ids, held as the one space-separated string
/// `events.csv` writes (SUMO's ids have no spaces): the log keeps every
/// recommendation of a run, and one string per path takes a fifth of the memory
/// of a string per edge.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EdgePath(String);

impl EdgePath {
    /// The path through edges `ids`, in order.
    pub fn from_ids<'a>(ids: impl IntoIterator<Item = &'a str>) -> EdgePath {
        let mut s = String::new();
        for id in ids {
            if !s.is_empty() {
                s.push(' ');
            }
            s.push_str(id);
        }
        EdgePath(s)
    }

    /// Its first edge, if it has one.
    pub fn first(&self) -> Option<&str> {
        self.iter().next()
    }

    /// Its edges in order.
    pub fn iter(&self) -> impl Iterator<Item = &str> {
        self.0.split(' ').filter(|e| !e.is_empty())
    }

    /// The edges, space-separated.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// One event at simulated time `time` (seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub time: f64,
    pub kind: EventKind,
}

/// Odometers are SUMO's distance driven by a taxi (`vehicle.getDistance`), metres;
/// metrics take empty kilometres from their differences.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// A passenger asks for a ride on `edge` (their SUMO departure).
    Request {
        person: String,
        edge: String,
        dest: String,
        patience: f64,
    },
    /// A taxi becomes idle: when it enters the network, and after each drop-off.
    /// Driver time to allocation runs from here to the next `Match`.
    TaxiIdle {
        taxi: String,
        edge: String,
        odometer: f64,
    },
    /// A strategy gave an idle taxi a cruising path; `expected_alloc` is the
    /// strategy's predicted E\[T_alloc\] in seconds, when it makes one (WGC does).
    Recommendation {
        taxi: String,
        path: EdgePath,
        expected_alloc: Option<f64>,
    },
    /// A taxi is assigned a passenger's reservation (patience stops running).
    Match {
        taxi: String,
        reservation: String,
        person: String,
        edge: String,
        odometer: f64,
    },
    /// The passenger is in the taxi.
    Pickup {
        taxi: String,
        person: String,
        edge: String,
        odometer: f64,
    },
    /// The passenger has left the taxi at their destination.
    DropOff {
        taxi: String,
        person: String,
        edge: String,
        odometer: f64,
    },
    /// The passenger's patience ran out before a match; removed from SUMO.
    Abandon { person: String, edge: String },
    /// The run ended; the taxi's final odometer (one per taxi, at the end time).
    TaxiEnd { taxi: String, odometer: f64 },
    /// SUMO removed the taxi before the end (it arrived: a dead end it could not
    /// leave, a teleport past its route's end): it has left the fleet, and an idle
    /// spell still open ends here, unmatched. `edge` is where it was last seen on
    /// the taxi network (empty if nowhere), `odometer` its last reading. No `end`
    /// event follows.
    TaxiGone {
        taxi: String,
        edge: String,
        odometer: f64,
    },
    /// An idle spell of `taxi` ended now (matched, picked up, or the run ended):
    /// `still` is how many of its seconds the taxi stood still (below 0.1 m/s,
    /// SUMO's halting speed). Sampled every step by the run, since SUMO's speeds are
    /// not otherwise in the events; one event per spell keeps it cheap.
    IdleStill { taxi: String, still: f64 },
    /// Over the sample period up to now, idle taxis spent `idle` taxi-seconds on
    /// `edge`, `still` of them standing still (one event per edge that had any,
    /// per period, so the size follows the network, not the fleet). Time on
    /// junctions is in no edge's count.
    IdleOnEdge { edge: String, idle: f64, still: f64 },
    /// Something could not be done as intended, and what happened instead (see
    /// [`FallbackKind`]); `taxi`, `person` and `edge` are empty where they do not
    /// apply. Counted in `summary.json`'s `fallbacks`.
    Fallback {
        kind: FallbackKind,
        taxi: String,
        person: String,
        edge: String,
        /// Why, in words (SUMO's message, the strategy's reason).
        note: String,
    },
}

/// What fell back. Each is logged where it happens; `summary.json` counts them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FallbackKind {
    /// The strategy had no path for an idle taxi; it cruises on SUMO's route and
    /// asks again later.
    NoRecommendation,
    /// SUMO refused the route the controller set; the taxi cruises on SUMO's.
    RouteRefused,
    /// SUMO would not tell a taxi's route; it cruises on SUMO's for a while.
    RouteUnreadable,
    /// A taxi's route runs through edges taxis may not use; left to SUMO a while.
    RouteOffNetwork,
    /// SUMO refused a dispatch; the passenger waits on, unmatched.
    DispatchRefused,
    /// A forecast failed; the strategy keeps its previous one.
    ForecastFailed,
    /// A taxi was seen on no road (teleporting): it is neither matched nor routed
    /// until it is back. Logged once per spell.
    TaxiOffRoad,
    /// A taxi was seen on an edge the taxi network does not have. Once per spell.
    TaxiOffNetwork,
    /// SUMO gave no route index for a taxi on a road; it is not routed until it
    /// does. Once per spell.
    RouteIndexUnknown,
    /// SUMO refused the parking stop where a strategy told a taxi to stand; it
    /// cruises its path at once.
    StandRefused,
    /// An idle taxi was found outside the taxis' world (an edge the taxi network
    /// has but its largest strongly connected part lacks): the controller gave it
    /// the way back in, or there was none and it is left to SUMO. Once per spell
    /// outside, counted with the recommendation attempts.
    RouteBack,
}

impl FallbackKind {
    pub const ALL: [FallbackKind; 11] = [
        FallbackKind::NoRecommendation,
        FallbackKind::RouteRefused,
        FallbackKind::RouteUnreadable,
        FallbackKind::RouteOffNetwork,
        FallbackKind::DispatchRefused,
        FallbackKind::ForecastFailed,
        FallbackKind::TaxiOffRoad,
        FallbackKind::TaxiOffNetwork,
        FallbackKind::RouteIndexUnknown,
        FallbackKind::StandRefused,
        FallbackKind::RouteBack,
    ];

    /// The name in `events.csv` and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            FallbackKind::NoRecommendation => "no_recommendation",
            FallbackKind::RouteRefused => "route_refused",
            FallbackKind::RouteUnreadable => "route_unreadable",
            FallbackKind::RouteOffNetwork => "route_off_network",
            FallbackKind::DispatchRefused => "dispatch_refused",
            FallbackKind::ForecastFailed => "forecast_failed",
            FallbackKind::TaxiOffRoad => "taxi_off_road",
            FallbackKind::TaxiOffNetwork => "taxi_off_network",
            FallbackKind::RouteIndexUnknown => "route_index_unknown",
            FallbackKind::StandRefused => "stand_refused",
            FallbackKind::RouteBack => "route_back",
        }
    }
}

impl EventKind {
    /// The `event` column of `events.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Request { .. } => "request",
            EventKind::TaxiIdle { .. } => "idle",
            EventKind::Recommendation { .. } => "recommendation",
            EventKind::Match { .. } => "match",
            EventKind::Pickup { .. } => "pickup",
            EventKind::DropOff { .. } => "dropoff",
            EventKind::Abandon { .. } => "abandon",
            EventKind::TaxiEnd { .. } => "end",
            EventKind::TaxiGone { .. } => "gone",
            EventKind::IdleStill { .. } => "idle_still",
            EventKind::IdleOnEdge { .. } => "idle_edge",
            EventKind::Fallback { .. } => "fallback",
        }
    }
}

/// The fixed columns of `events.csv`. `value` is the patience of a request, the
/// predicted E\[T_alloc\] of a recommendation or the idle taxi-seconds of an
/// `idle_edge`; `path` is space-separated edge ids; `still` is seconds standing
/// still (`idle_still`, `idle_edge`); `note` is a fallback's kind and why
/// (`route_refused: ...`).
/// Seconds between `idle_edge` samples.
pub const IDLE_SAMPLE_PERIOD: f64 = 60.0;

pub const EVENTS_HEADER: &str =
    "time,event,taxi,person,reservation,edge,dest,value,odometer,path,still,note";
/// The number of columns of [`EVENTS_HEADER`].
const COLUMNS: usize = 12;

/// Writing or reading `events.csv` failed.
#[derive(Debug, thiserror::Error)]
pub enum EventsError {
    #[error("cannot write events to {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot read events from {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{origin}, line {line}: {message}")]
    Parse {
        origin: String,
        line: usize,
        message: String,
    },
}

/// Splits one CSV line into fields, undoing `csv_field`'s quoting.
fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Reads `events.csv` text back into events (the inverse of [`csv_row`]).
/// `origin` names the source in errors.
pub fn parse_csv(text: &str, origin: &str) -> Result<Vec<Event>, EventsError> {
    let mut lines = text.lines().enumerate();
    let bad = |line: usize, message: String| EventsError::Parse {
        origin: origin.to_string(),
        line: line + 1,
        message,
    };
    match lines.next() {
        Some((_, h)) if h.trim_end() == EVENTS_HEADER => {}
        Some((i, h)) => {
            return Err(bad(
                i,
                format!("expected the header {EVENTS_HEADER:?}, found {h:?}"),
            ))
        }
        None => return Err(bad(0, "empty file".into())),
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f = split_csv(line);
        if f.len() != COLUMNS {
            return Err(bad(i, format!("{} fields, expected {COLUMNS}", f.len())));
        }
        let num = |k: usize, what: &str| -> Result<f64, EventsError> {
            f[k].parse::<f64>()
                .map_err(|_| bad(i, format!("{what} {:?} is not a number", f[k])))
        };
        let time = num(0, "time")?;
        let (taxi, person, reservation, edge, dest) = (
            f[2].clone(),
            f[3].clone(),
            f[4].clone(),
            f[5].clone(),
            f[6].clone(),
        );
        let kind = match f[1].as_str() {
            "request" => EventKind::Request {
                person,
                edge,
                dest,
                patience: num(7, "patience")?,
            },
            "idle" => EventKind::TaxiIdle {
                taxi,
                edge,
                odometer: num(8, "odometer")?,
            },
            "recommendation" => EventKind::Recommendation {
                taxi,
                path: EdgePath::from_ids(f[9].split_whitespace()),
                expected_alloc: if f[7].is_empty() {
                    None
                } else {
                    Some(num(7, "expected time to allocation")?)
                },
            },
            "match" => EventKind::Match {
                taxi,
                reservation,
                person,
                edge,
                odometer: num(8, "odometer")?,
            },
            "pickup" => EventKind::Pickup {
                taxi,
                person,
                edge,
                odometer: num(8, "odometer")?,
            },
            "dropoff" => EventKind::DropOff {
                taxi,
                person,
                edge,
                odometer: num(8, "odometer")?,
            },
            "abandon" => EventKind::Abandon { person, edge },
            "end" => EventKind::TaxiEnd {
                taxi,
                odometer: num(8, "odometer")?,
            },
            "gone" => EventKind::TaxiGone {
                taxi,
                edge,
                odometer: num(8, "odometer")?,
            },
            "idle_still" => EventKind::IdleStill {
                taxi,
                still: num(10, "still")?,
            },
            "idle_edge" => EventKind::IdleOnEdge {
                edge,
                idle: num(7, "idle taxi-seconds")?,
                still: num(10, "still")?,
            },
            "fallback" => {
                let (name, note) = f[11].split_once(": ").unwrap_or((f[11].as_str(), ""));
                let kind = FallbackKind::ALL
                    .into_iter()
                    .find(|k| k.name() == name)
                    .ok_or_else(|| bad(i, format!("unknown fallback {name:?}")))?;
                EventKind::Fallback {
                    kind,
                    taxi,
                    person,
                    edge,
                    note: note.to_string(),
                }
            }
            other => return Err(bad(i, format!("unknown event {other:?}"))),
        };
        out.push(Event { time, kind });
    }
    Ok(out)
}

/// Reads a run's `events.csv`.
pub fn read_csv(path: &Path) -> Result<Vec<Event>, EventsError> {
    let text = std::fs::read_to_string(path).map_err(|source| EventsError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_csv(&text, &path.display().to_string())
}

/// Formats one event as a CSV row (without the line break).
pub fn csv_row(ev: &Event) -> String {
    let (mut taxi, mut person, mut reservation, mut edge, mut dest) = ("", "", "", "", "");
    let (mut value, mut odometer) = (String::new(), String::new());
    let mut path = "";
    let mut still = String::new();
    let mut note = String::new();
    let odo = |m: f64| format!("{m:.2}");
    match &ev.kind {
        EventKind::Request {
            person: p,
            edge: e,
            dest: d,
            patience,
        } => {
            (person, edge, dest) = (p, e, d);
            value = format!("{patience:.3}");
        }
        EventKind::TaxiIdle {
            taxi: t,
            edge: e,
            odometer: o,
        } => {
            (taxi, edge) = (t, e);
            odometer = odo(*o);
        }
        EventKind::Recommendation {
            taxi: t,
            path: p,
            expected_alloc,
        } => {
            taxi = t;
            if let Some(p) = p.first() {
                edge = p;
            }
            path = p.as_str();
            if let Some(x) = expected_alloc {
                value = format!("{x:.3}");
            }
        }
        EventKind::Match {
            taxi: t,
            reservation: r,
            person: p,
            edge: e,
            odometer: o,
        } => {
            (taxi, reservation, person, edge) = (t, r, p, e);
            odometer = odo(*o);
        }
        EventKind::Pickup {
            taxi: t,
            person: p,
            edge: e,
            odometer: o,
        }
        | EventKind::DropOff {
            taxi: t,
            person: p,
            edge: e,
            odometer: o,
        } => {
            (taxi, person, edge) = (t, p, e);
            odometer = odo(*o);
        }
        EventKind::Abandon { person: p, edge: e } => (person, edge) = (p, e),
        EventKind::TaxiEnd {
            taxi: t,
            odometer: o,
        } => {
            taxi = t;
            odometer = odo(*o);
        }
        EventKind::TaxiGone {
            taxi: t,
            edge: e,
            odometer: o,
        } => {
            (taxi, edge) = (t, e);
            odometer = odo(*o);
        }
        EventKind::IdleStill { taxi: t, still: s } => {
            taxi = t;
            still = format!("{s:.2}");
        }
        EventKind::IdleOnEdge {
            edge: e,
            idle,
            still: s,
        } => {
            edge = e;
            value = format!("{idle:.2}");
            still = format!("{s:.2}");
        }
        EventKind::Fallback {
            kind,
            taxi: t,
            person: p,
            edge: e,
            note: n,
        } => {
            (taxi, person, edge) = (t, p, e);
            note = format!("{}: {n}", kind.name());
        }
    }
    format!(
        "{:.2},{},{},{},{},{},{},{},{},{},{},{}",
        ev.time,
        ev.kind.name(),
        csv_field(taxi),
        csv_field(person),
        csv_field(reservation),
        csv_field(edge),
        csv_field(dest),
        value,
        odometer,
        csv_field(path),
        still,
        csv_field(&note)
    )
}

/// Events of one run: kept for metrics, and streamed to a file a step at a time.
#[derive(Debug)]
pub struct EventLog {
    sink: Option<Sink>,
    events: Vec<Event>,
}

/// The file, and the rows pushed since the last flush. One write per step instead
/// of one per event: a run makes some fifteen thousand events, a few dozen a step.
#[derive(Debug)]
struct Sink {
    path: PathBuf,
    file: File,
    pending: String,
}

impl Sink {
    fn write(&mut self) -> Result<(), EventsError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let written = self.file.write_all(self.pending.as_bytes());
        // Gone either way: after a failed write a retry would repeat the part that
        // did reach the file.
        self.pending.clear();
        written.map_err(|source| EventsError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

impl EventLog {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<EventLog, EventsError> {
        let file = File::create(path).map_err(|source| EventsError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        let mut sink = Sink {
            path: path.to_path_buf(),
            file,
            pending: format!("{EVENTS_HEADER}\n"),
        };
        sink.write()?;
        Ok(EventLog {
            sink: Some(sink),
            events: Vec::new(),
        })
    }

    /// A log that only keeps events in memory (tests, dry runs).
    pub fn in_memory() -> EventLog {
        EventLog {
            sink: None,
            events: Vec::new(),
        }
    }

    /// Records one event; its row reaches the file at the next [`EventLog::flush`].
    pub fn push(&mut self, ev: Event) -> Result<(), EventsError> {
        if let Some(sink) = &mut self.sink {
            sink.pending.push_str(&csv_row(&ev));
            sink.pending.push('\n');
        }
        self.events.push(ev);
        Ok(())
    }

    /// Writes the rows pushed since the last call, whole, in one write. The run
    /// calls it after every step and once more after its last events.
    pub fn flush(&mut self) -> Result<(), EventsError> {
        match &mut self.sink {
            Some(sink) => sink.write(),
            None => Ok(()),
        }
    }

    /// Shorthand for `push(Event { time, kind })`.
    pub fn log(&mut self, time: f64, kind: EventKind) -> Result<(), EventsError> {
        self.push(Event { time, kind })
    }

    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The file being written, if any.
    pub fn path(&self) -> Option<&Path> {
        self.sink.as_ref().map(|s| s.path.as_path())
    }
}

impl Drop for EventLog {
    /// A run flushes explicitly and reports a failed write; this only keeps the
    /// rows of a step cut short by a panic.
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind of event, written as `events.csv` writes it, reads back the same
    /// (times and numbers at the precision the file keeps).
    #[test]
    fn every_event_kind_round_trips_through_csv() {
        let s = String::from;
        let kinds = vec![
            EventKind::Request {
                person: s("p0"),
                edge: s("A0A1"),
                dest: s("B1B2"),
                patience: 440.761,
            },
            EventKind::TaxiIdle {
                taxi: s("taxi0"),
                edge: s("A0A1"),
                odometer: 12.5,
            },
            EventKind::Recommendation {
                taxi: s("taxi0"),
                path: EdgePath::from_ids(["A1A2", "A2B2"]),
                expected_alloc: Some(35.25),
            },
            EventKind::Recommendation {
                taxi: s("taxi1"),
                path: EdgePath::from_ids(["A1A2"]),
                expected_alloc: None,
            },
            EventKind::Match {
                taxi: s("taxi0"),
                reservation: s("r7"),
                person: s("p0"),
                edge: s("A1A2"),
                odometer: 250.0,
            },
            EventKind::Pickup {
                taxi: s("taxi0"),
                person: s("p0"),
                edge: s("A1A2"),
                odometer: 300.0,
            },
            EventKind::DropOff {
                taxi: s("taxi0"),
                person: s("p0"),
                edge: s("B1B2"),
                odometer: 1300.0,
            },
            EventKind::Abandon {
                person: s("p1"),
                edge: s("C0C1"),
            },
            EventKind::TaxiEnd {
                taxi: s("taxi0"),
                odometer: 1400.0,
            },
            EventKind::TaxiGone {
                taxi: s("taxi3"),
                edge: s("C0C1"),
                odometer: 90.25,
            },
            EventKind::IdleStill {
                taxi: s("taxi0"),
                still: 42.5,
            },
            EventKind::IdleOnEdge {
                edge: s("A0A1"),
                idle: 120.25,
                still: 30.5,
            },
            EventKind::Fallback {
                kind: FallbackKind::RouteRefused,
                taxi: s("taxi2"),
                person: String::new(),
                edge: s("A0A1"),
                note: s("SUMO said: no route, \"A0A1\" unreachable"),
            },
            EventKind::Fallback {
                kind: FallbackKind::RouteBack,
                taxi: s("taxi4"),
                person: String::new(),
                edge: s("x"),
                note: s("routed back via x y"),
            },
        ];
        let events: Vec<Event> = kinds
            .into_iter()
            .enumerate()
            .map(|(i, kind)| Event {
                time: i as f64 + 0.5,
                kind,
            })
            .collect();
        let mut text = format!("{EVENTS_HEADER}\n");
        for e in &events {
            text.push_str(&csv_row(e));
            text.push('\n');
        }
        let back = parse_csv(&text, "test").unwrap();
        assert_eq!(back, events);
    }

    #[test]
    fn a_row_with_missing_columns_is_an_error_naming_its_line() {
        let text = format!("{EVENTS_HEADER}\n1.00,request,,p0,,A0A1,B1B2,440.761,,\n");
        let e = parse_csv(&text, "events.csv").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("expected 12"), "{e}");
    }
}
