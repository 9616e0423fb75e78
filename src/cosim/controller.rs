//! One step of the co-simulation, in the order [`Controller::step`] runs it:
//!
//! 1. observe ([`super::observe`]): SUMO's observation into the book;
//! 2. read SUMO's assignments ([`super::assign`], under SUMO's dispatcher only);
//! 3. abandon ([`super::abandon`]): passengers out of patience leave;
//! 4. match en route ([`super::matching`]);
//! 5. estimate ([`super::estimate`]), when the strategy wants a snapshot: travel
//!    times and the market, handed to [`Strategy::observe`];
//! 6. recommend ([`super::recommend`]): every asking idle taxi in one batch, each
//!    answer extended into a route ([`super::route`]);
//! 7. act ([`super::act`]): every action in one call, the book put back where SUMO
//!    refused.
//!
//! Steps 4 to 6 run only when the controller cruises (not under SUMO's own
//! dispatch). SUMO moves every vehicle; the controller only reads its state and
//! sends routes, dispatches and removals.

use super::act::{act, Pending};
use super::book::{Book, ReqIdx, TaxiIdx};
use super::RunError;
use crate::backend::Simulation;
use crate::events::{EventKind, EventLog, FallbackKind};
use wgc_core::calibration::{CalibrationLog, ForecastBins, LoggedPrediction};
use wgc_core::demand::{Belief, Demand};
use wgc_core::net::paths::Dijkstra;
use wgc_core::net::{Network, TaxiWorld};
use wgc_core::scenario::ControllerParams;
use wgc_core::strategy::{Built, SnapshotUse, Strategy, StrategyCost, StrategyCtx};

/// The cruising strategy a run drives.
pub enum Cruiser {
    /// One of the list of strategies, built in process.
    Local(Box<Built>),
    /// WGC behind the recommendation service, over a socket.
    Service(Box<super::remote::RemoteWgc>),
    /// Any other implementation of the trait (a test's, a user's own).
    Custom(Box<dyn Strategy>),
}

impl Cruiser {
    pub fn strategy(&mut self) -> &mut dyn Strategy {
        match self {
            Cruiser::Local(b) => b.strategy(),
            Cruiser::Service(s) => s.as_mut(),
            Cruiser::Custom(s) => s.as_mut(),
        }
    }

    /// What the strategy's own computation cost, where it tracks it (WGC).
    pub fn cost(&self) -> Option<StrategyCost> {
        match self {
            Cruiser::Local(b) => b.wgc().map(|w| w.cost()),
            Cruiser::Service(s) => s.cost(),
            Cruiser::Custom(_) => None,
        }
    }

    /// The predictions and forecasts logged in process since the last drain, once
    /// there is a forecast among them or `batch` predictions (WGC run here; the
    /// service keeps its own log, bounded).
    pub fn drain_log(
        &mut self,
        batch: usize,
    ) -> Option<(Vec<LoggedPrediction>, Vec<ForecastBins>)> {
        let w = match self {
            Cruiser::Local(b) => b.wgc_mut()?,
            _ => return None,
        };
        let log = w.calibration_log();
        (!log.forecasts.forecasts.is_empty() || log.predictions.len() >= batch)
            .then(|| w.drain_log())
    }

    /// Its predictions and forecasts, for the calibration instrument (WGC).
    pub fn calibration_log(&self) -> Option<&CalibrationLog> {
        match self {
            Cruiser::Local(b) => b.wgc().map(|w| w.calibration_log()),
            Cruiser::Service(s) => s.calibration_log(),
            Cruiser::Custom(_) => None,
        }
    }
}

/// Who matches passengers to taxis.
pub enum Mode {
    /// The controller: en-route matching, and a cruising strategy for idle taxis.
    Cruise(Cruiser),
    /// SUMO's own dispatcher; the controller only watches and applies patience.
    SumoDispatch,
}

pub struct Controller<'a> {
    pub net: &'a Network,
    pub demand: &'a Demand,
    pub mode: Mode,
    pub book: Book,
    pub log: EventLog,
    /// The matching margin, retry delays and fallback threshold.
    pub params: ControllerParams,
    edge_ids: Vec<String>,
    pending: Pending,
    pairs: Vec<(TaxiIdx, ReqIdx)>,
    /// The taxis whose match SUMO took this step, told to the strategy.
    matched: Vec<TaxiIdx>,
    dijkstra: Dijkstra,
    /// The current travel time per edge: free flow until SUMO's are read.
    travel_time: Vec<f64>,
    /// Vehicles per edge at the last snapshot (SUMO's count), for the turn room of
    /// a replan; empty before the first.
    vehicles: Vec<i32>,
    /// What the strategies know of the rates when it is not the truth
    /// (`demand.knowledge`); they read `demand` otherwise.
    pub belief: Option<Belief>,
    /// The whole taxi network around `net` (the taxis' world), for a taxi found
    /// outside it: its way back in.
    pub world: Option<&'a TaxiWorld>,
}

impl<'a> Controller<'a> {
    pub fn new(
        net: &'a Network,
        demand: &'a Demand,
        mode: Mode,
        book: Book,
        log: EventLog,
        params: ControllerParams,
    ) -> Self {
        Controller {
            net,
            demand,
            mode,
            book,
            log,
            params,
            edge_ids: net.edges().iter().map(|e| e.id.clone()).collect(),
            pending: Pending::default(),
            pairs: Vec::new(),
            matched: Vec::new(),
            dijkstra: Dijkstra::new(net),
            travel_time: net.edges().iter().map(|e| e.free_flow_time()).collect(),
            vehicles: Vec::new(),
            belief: None,
            world: None,
        }
    }

    /// Steps SUMO once and does everything the controller does in that step.
    pub fn step<S: Simulation>(&mut self, sim: &mut S) -> Result<f64, RunError> {
        let obs = sim.step()?;
        let now = obs.time;
        // A drop-off's event carries the odometer of now.
        let ids: Vec<String> = super::observe::dropoffs_to_read(&self.book, obs)
            .into_iter()
            .map(String::from)
            .collect();
        if !ids.is_empty() {
            let refs: Vec<&str> = ids.iter().map(String::as_str).collect();
            sim.read_taxis(&refs)?;
        }
        let obs = sim.observation();
        // A learning belief counts every request as it appears.
        if let Some(b) = &mut self.belief {
            for p in &obs.departed_persons {
                if let Some(r) = self.book.req_by_id(p) {
                    b.observe(self.book[r].edge, now);
                }
            }
        }
        let changed = super::observe::observe(&mut self.book, self.net, obs, &mut self.log)?;
        if let Mode::SumoDispatch = self.mode {
            super::assign::read_assignments(
                &mut self.book,
                self.net,
                sim,
                &changed,
                now,
                &mut self.log,
            )?;
        }
        super::abandon::abandon(
            &mut self.book,
            self.net,
            now,
            &mut self.log,
            &mut self.pending,
        )?;
        if let Some(b) = &mut self.belief {
            b.refresh(now);
        }
        if let Mode::Cruise(_) = self.mode {
            // Who may be matched: their lane position and odometer of now.
            let candidates = super::matching::candidates(&self.book);
            self.read_fully(sim, now, candidates)?;
            super::matching::match_waiting(
                &mut self.book,
                self.net,
                self.params.match_margin,
                &mut self.pending,
                &mut self.pairs,
            );
            self.estimate(sim, now)?;
            self.recommend(sim, now)?;
        }
        self.matched.clear();
        act(
            &mut self.book,
            sim,
            &self.params,
            now,
            &mut self.log,
            &mut self.pending,
            &mut self.matched,
        )?;
        if let Mode::Cruise(strategy) = &mut self.mode {
            for &t in &self.matched {
                strategy.strategy().matched(t, now);
            }
        }
        Ok(now)
    }

    /// Step 5: the snapshot, when the strategy wants one.
    fn estimate<S: Simulation>(&mut self, sim: &mut S, now: f64) -> Result<(), RunError> {
        let Mode::Cruise(strategy) = &mut self.mode else {
            return Ok(());
        };
        // Taxis show up one step after they depart; a forecast before that would
        // see demand and no competition.
        let seen = self.book.taxis().any(|(_, t)| t.state.is_some());
        if !seen || !strategy.strategy().wants_snapshot(now) {
            return Ok(());
        }
        let all: Vec<TaxiIdx> = self.book.taxi_indices().collect();
        self.read_fully(sim, now, all)?;
        let Mode::Cruise(strategy) = &mut self.mode else {
            return Ok(());
        };
        let stats = sim.edge_stats(&self.edge_ids)?;
        super::estimate::travel_times(self.net, &stats, &mut self.travel_time);
        self.vehicles.clear();
        self.vehicles.extend(stats.iter().map(|s| s.vehicles));
        if let Cruiser::Service(remote) = strategy {
            // The service is told the market itself, as a fleet would tell it.
            let market = super::estimate::market(&self.book, self.net, now);
            let waiting = super::estimate::waiting_ids(&self.book);
            remote.note_events(self.log.events());
            let used = remote.observe(&market, waiting, &self.travel_time, now);
            let used = used.map_err(|e| RunError::Service(Box::new(e)))?;
            return self.log_kept_previous(now, used);
        }
        let snap = super::estimate::snapshot(
            &self.book,
            self.net,
            &self.travel_time,
            &mut self.dijkstra,
            strategy.strategy().snapshot_reach(),
            now,
        );
        let ctx = StrategyCtx {
            net: self.net,
            demand: self.belief.as_ref().map_or(self.demand, Belief::demand),
            travel_time: &self.travel_time,
            now,
        };
        let used = strategy.strategy().observe(&ctx, &snap)?;
        self.log_kept_previous(now, used)
    }

    /// A forecast that could not be used is a fallback.
    fn log_kept_previous(&mut self, now: f64, used: SnapshotUse) -> Result<(), RunError> {
        if let SnapshotUse::KeptPrevious { why } = used {
            self.log.log(
                now,
                EventKind::Fallback {
                    kind: FallbackKind::ForecastFailed,
                    taxi: String::new(),
                    person: String::new(),
                    edge: String::new(),
                    note: why,
                },
            )?;
        }
        Ok(())
    }

    /// Reads `taxis` in full where this step did not ([`super::observe::read_fully`]).
    pub fn read_fully<S: Simulation>(
        &mut self,
        sim: &mut S,
        now: f64,
        taxis: impl IntoIterator<Item = TaxiIdx>,
    ) -> Result<(), RunError> {
        super::observe::read_fully(&mut self.book, self.net, sim, now, &mut self.log, taxis)
    }

    /// Step 6: paths for the idle taxis that ask.
    fn recommend<S: Simulation>(&mut self, sim: &mut S, now: f64) -> Result<(), RunError> {
        let Mode::Cruise(strategy) = &mut self.mode else {
            return Ok(());
        };
        if let Cruiser::Service(remote) = strategy {
            remote.note_events(self.log.events());
        }
        let ctx = StrategyCtx {
            net: self.net,
            demand: self.belief.as_ref().map_or(self.demand, Belief::demand),
            travel_time: &self.travel_time,
            now,
        };
        super::recommend::recommend(
            &mut self.book,
            self.net,
            self.world,
            strategy.strategy(),
            &ctx,
            sim,
            &self.params,
            &self.vehicles,
            now,
            &mut self.log,
            &mut self.pending,
        )
    }
}
