//! A criterion measurement of this thread's CPU time (from
//! /proc/thread-self/schedstat, in ns), so that figures hold on a machine shared
//! with other jobs: wall time there counts the waits for a core, CPU time does not.
//! Falls back to wall time where the file is missing.

use std::time::Instant;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};

pub struct CpuTime {
    wall: WallTime,
}

impl CpuTime {
    pub fn new() -> Self {
        CpuTime { wall: WallTime }
    }
}

pub enum Mark {
    Cpu(u64),
    Wall(Instant),
}

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

impl Measurement for CpuTime {
    type Intermediate = Mark;
    type Value = u64;

    fn start(&self) -> Mark {
        match cpu_ns() {
            Some(t) => Mark::Cpu(t),
            None => Mark::Wall(Instant::now()),
        }
    }
    fn end(&self, m: Mark) -> u64 {
        match m {
            Mark::Cpu(t0) => cpu_ns().unwrap_or(t0).saturating_sub(t0),
            Mark::Wall(t0) => t0.elapsed().as_nanos() as u64,
        }
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}
