//! Where idle taxis spend their time and how long they stand still: the one thing
//! the events need from SUMO's speeds. Each step adds the step's length to every
//! idle taxi (and to its edge), standing still or not; an `idle_still` event closes
//! each idle spell with the taxi's total, and an `idle_edge` event per edge per
//! period carries the edges' totals. The cost is one pass over the fleet per step
//! and a few events per spell and per edge, never one per taxi per step, so it
//! stays cheap at 5000 taxis.

use super::book::Book;
use crate::backend::Observation;
use crate::events::{EventKind, EventLog, EventsError};
use wgc_core::net::Network;

pub use crate::events::IDLE_SAMPLE_PERIOD;
/// Below this speed (m/s) a taxi stands still (SUMO's halting threshold).
pub const STILL_SPEED: f64 = 0.1;

#[derive(Debug, Default)]
pub struct IdleSampler {
    last: Option<f64>,
    window_start: f64,
    was_idle: Vec<bool>,
    still: Vec<f64>,
    speed: Vec<f64>,
    edge_idle: Vec<f64>,
    edge_still: Vec<f64>,
}

impl IdleSampler {
    pub fn new(net: &Network) -> IdleSampler {
        IdleSampler {
            edge_idle: vec![0.0; net.num_edges()],
            edge_still: vec![0.0; net.num_edges()],
            ..IdleSampler::default()
        }
    }

    /// After each step: the book and the observation of that step.
    pub fn after_step(
        &mut self,
        book: &Book,
        obs: &Observation,
        net: &Network,
        log: &mut EventLog,
    ) -> Result<(), EventsError> {
        let now = obs.time;
        let dt = self.last.map_or(0.0, |l| (now - l).max(0.0));
        self.last = Some(now);
        let n = book.num_taxis();
        self.was_idle.resize(n, false);
        self.still.resize(n, 0.0);
        self.speed.resize(n, 0.0);
        let mut next = 0;
        for t in &obs.taxis {
            if let Some(i) = book.taxi_from(&t.id, &mut next) {
                self.speed[i.ix()] = t.speed;
            }
        }
        for (ti, taxi) in book.taxis() {
            let i = ti.ix();
            let idle = taxi.is_idle();
            if self.was_idle[i] && !idle {
                log.log(
                    now,
                    EventKind::IdleStill {
                        taxi: taxi.id.clone(),
                        still: self.still[i],
                    },
                )?;
                self.still[i] = 0.0;
            }
            self.was_idle[i] = idle;
            if !idle {
                continue;
            }
            let standing = self.speed[i] < STILL_SPEED;
            if standing {
                self.still[i] += dt;
            }
            if let Some(e) = taxi.road {
                self.edge_idle[e.ix()] += dt;
                if standing {
                    self.edge_still[e.ix()] += dt;
                }
            }
        }
        if now - self.window_start >= IDLE_SAMPLE_PERIOD - 1e-9 {
            self.flush(now, net, log)?;
        }
        Ok(())
    }

    fn flush(&mut self, now: f64, net: &Network, log: &mut EventLog) -> Result<(), EventsError> {
        for (k, e) in net.edges().iter().enumerate() {
            let idle = std::mem::take(&mut self.edge_idle[k]);
            let still = std::mem::take(&mut self.edge_still[k]);
            if idle > 0.0 {
                log.log(
                    now,
                    EventKind::IdleOnEdge {
                        edge: e.id.clone(),
                        idle,
                        still,
                    },
                )?;
            }
        }
        self.window_start = now;
        Ok(())
    }

    /// At the end (time `now`): the last partial period, and the spells still open.
    pub fn finish(
        &mut self,
        now: f64,
        book: &Book,
        net: &Network,
        log: &mut EventLog,
    ) -> Result<(), EventsError> {
        self.flush(now, net, log)?;
        for (ti, taxi) in book.taxis() {
            let i = ti.ix();
            if self.was_idle.get(i).copied().unwrap_or(false) {
                log.log(
                    now,
                    EventKind::IdleStill {
                        taxi: taxi.id.clone(),
                        still: self.still[i],
                    },
                )?;
                self.was_idle[i] = false;
                self.still[i] = 0.0;
            }
        }
        Ok(())
    }
}
