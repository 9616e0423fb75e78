//! How much memory a run's in-memory event log needs at given simulated times:
//! reads a run's `events.csv` back into the same `Event`s the controller kept,
//! pushing them into a `Vec` as the `EventLog` does, under a counting allocator,
//! and prints the bytes held once the events up to each time are in. Used by
//! `scripts/long-run` to tell the event log's growth from any other.
//!   cargo run --release --example event_log_bytes -- out/long-run/run/events.csv 600 7200

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use wgc_sumo::events::{EdgePath, Event, EventKind, FallbackKind};

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);

// SAFETY: delegates to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LIVE.fetch_add(l.size(), Ordering::Relaxed);
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LIVE.fetch_add(new, Ordering::Relaxed);
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        System.realloc(p, l, new)
    }
}

#[global_allocator]
static A: Counting = Counting;

/// The fields of one CSV line (double quotes around fields that need them).
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

fn event(f: &[String]) -> Option<Event> {
    let s = |i: usize| f.get(i).cloned().unwrap_or_default();
    let x = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    let kind = match f.get(1)?.as_str() {
        "request" => EventKind::Request {
            person: s(3),
            edge: s(5),
            dest: s(6),
            patience: x(7),
        },
        "idle" => EventKind::TaxiIdle {
            taxi: s(2),
            edge: s(5),
            odometer: x(8),
        },
        "recommendation" => EventKind::Recommendation {
            taxi: s(2),
            path: EdgePath::from_ids(s(9).split_whitespace()),
            expected_alloc: f.get(7).and_then(|v| v.parse().ok()),
        },
        "match" => EventKind::Match {
            taxi: s(2),
            reservation: s(4),
            person: s(3),
            edge: s(5),
            odometer: x(8),
        },
        "pickup" => EventKind::Pickup {
            taxi: s(2),
            person: s(3),
            edge: s(5),
            odometer: x(8),
        },
        "dropoff" => EventKind::DropOff {
            taxi: s(2),
            person: s(3),
            edge: s(5),
            odometer: x(8),
        },
        "abandon" => EventKind::Abandon {
            person: s(3),
            edge: s(5),
        },
        "end" => EventKind::TaxiEnd {
            taxi: s(2),
            odometer: x(8),
        },
        "fallback" => EventKind::Fallback {
            kind: FallbackKind::NoRecommendation,
            taxi: s(2),
            person: s(3),
            edge: s(5),
            note: s(10)
                .split_once(": ")
                .map(|(_, n)| n.to_string())
                .unwrap_or_default(),
        },
        _ => return None,
    };
    Some(Event { time: x(0), kind })
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: event_log_bytes EVENTS.csv T1 [T2 ...]");
    let mut cuts: Vec<f64> = args
        .map(|a| a.parse().expect("a time in seconds"))
        .collect();
    cuts.sort_by(f64::total_cmp);
    let text = std::fs::read_to_string(&path).expect("readable events.csv");
    let base = LIVE.load(Ordering::Relaxed);
    let mut log: Vec<Event> = Vec::new();
    let mut next = 0;
    for line in text.lines().skip(1) {
        let Some(ev) = event(&fields(line)) else {
            continue;
        };
        while next < cuts.len() && ev.time > cuts[next] {
            report(cuts[next], log.len(), log.capacity(), base);
            next += 1;
        }
        log.push(ev);
    }
    for &t in &cuts[next..] {
        report(t, log.len(), log.capacity(), base);
    }
}

/// Prints what the log holds after the events up to `t`: all its allocations, and
/// those less the `Vec`'s spare capacity (never written, so not resident: the
/// figure to set beside an RSS).
fn report(t: f64, n: usize, capacity: usize, base: usize) {
    let held = LIVE.load(Ordering::Relaxed).saturating_sub(base);
    let spare = (capacity - n) * std::mem::size_of::<Event>();
    let mib = |b: usize| b as f64 / (1 << 20) as f64;
    println!(
        "t = {t:.0} s: {n} events, {:.1} MiB held by the event log ({:.0} bytes each), \
         {:.1} MiB of it written (less the Vec's spare capacity)",
        mib(held),
        held as f64 / n.max(1) as f64,
        mib(held.saturating_sub(spare))
    );
}
