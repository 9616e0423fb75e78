//! Step 7, act: every action of the step in one call to SUMO. What an action did is
//! logged after SUMO took it (a match, a recommendation); where SUMO refused, the
//! book is put back and a fallback logged instead.

use super::book::{Book, ReqIdx, ReqState, TaxiIdx};
use super::RunError;
use crate::backend::{Action, Simulation};
use crate::events::{EventKind, EventLog, FallbackKind};
use wgc_core::scenario::ControllerParams;

/// What an action was for: the event to log when SUMO takes it, and what to undo
/// when SUMO refuses it.
#[derive(Debug, Clone, PartialEq)]
pub enum Intent {
    /// `matched` is the [`EventKind::Match`].
    Dispatch {
        taxi: TaxiIdx,
        req: ReqIdx,
        since: f64,
        matched: EventKind,
    },
    /// `recommended` is the [`EventKind::Recommendation`].
    Route {
        taxi: TaxiIdx,
        recommended: EventKind,
    },
    /// An abandonment, logged when it was decided (the patience ran out either way).
    Remove,
    /// A parking stop where the taxi stands before cruising on.
    Stand { taxi: TaxiIdx, edge: String },
    /// A way back into the taxis' world for a taxi found outside it (logged as a
    /// `route_back` fallback when it was decided).
    RouteBack { taxi: TaxiIdx },
}

/// The step's actions so far, each with its intent.
#[derive(Debug, Default)]
pub struct Pending {
    pub actions: Vec<Action>,
    pub intents: Vec<Intent>,
}

impl Pending {
    pub fn push(&mut self, action: Action, intent: Intent) {
        self.actions.push(action);
        self.intents.push(intent);
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    pub fn clear(&mut self) {
        self.actions.clear();
        self.intents.clear();
    }
}

/// Applies the step's actions in their order, logs each outcome in that order;
/// the taxis whose match SUMO took are pushed onto `matched`.
pub fn act<S: Simulation>(
    book: &mut Book,
    sim: &mut S,
    params: &ControllerParams,
    now: f64,
    log: &mut EventLog,
    pending: &mut Pending,
    matched: &mut Vec<TaxiIdx>,
) -> Result<(), RunError> {
    if pending.is_empty() {
        return Ok(());
    }
    let results = sim.apply(&pending.actions)?;
    for (intent, res) in pending.intents.drain(..).zip(results) {
        let refused = match res {
            Ok(()) => None,
            Err(e) => Some(e.to_string()),
        };
        match (intent, refused) {
            (
                Intent::Dispatch {
                    taxi, matched: m, ..
                },
                None,
            ) => {
                matched.push(taxi);
                log.log(now, m)?
            }
            (Intent::Route { recommended, .. }, None) => log.log(now, recommended)?,
            (
                Intent::Dispatch {
                    taxi,
                    req,
                    since,
                    matched,
                },
                Some(why),
            ) => {
                book[req].state = ReqState::Waiting { since };
                book.open.push(req);
                let t = &mut book[taxi];
                t.dispatched = false;
                t.customers.retain(|&c| c != req);
                let (taxi, person, edge) = match matched {
                    EventKind::Match {
                        taxi, person, edge, ..
                    } => (taxi, person, edge),
                    _ => (t.id.clone(), book[req].id.clone(), String::new()),
                };
                log.log(
                    now,
                    EventKind::Fallback {
                        kind: FallbackKind::DispatchRefused,
                        taxi,
                        person,
                        edge,
                        note: why,
                    },
                )?;
            }
            (Intent::Route { taxi, recommended }, Some(why)) => {
                let t = &mut book[taxi];
                t.route = None;
                t.retry_at = Some(now + params.retry_after_refusal);
                let edge = match &recommended {
                    EventKind::Recommendation { path, .. } => path.first().map(str::to_string),
                    _ => None,
                };
                log.log(
                    now,
                    EventKind::Fallback {
                        kind: FallbackKind::RouteRefused,
                        taxi: t.id.clone(),
                        person: String::new(),
                        edge: edge.unwrap_or_default(),
                        note: why,
                    },
                )?;
            }
            // The person had already left (arrived or removed): nothing to undo.
            (Intent::Remove, _) => {}
            (Intent::RouteBack { .. }, None) => {}
            (Intent::RouteBack { taxi }, Some(why)) => {
                // Once per spell outside: it stays SUMO's until it is back.
                let t = &book[taxi];
                log.log(
                    now,
                    EventKind::Fallback {
                        kind: FallbackKind::RouteRefused,
                        taxi: t.id.clone(),
                        person: String::new(),
                        edge: t.foreign_road.clone(),
                        note: format!("the way back into the taxis' world: {why}"),
                    },
                )?;
            }
            (Intent::Stand { .. }, None) => {}
            (Intent::Stand { taxi, edge }, Some(why)) => {
                let t = &mut book[taxi];
                t.stand = None;
                log.log(
                    now,
                    EventKind::Fallback {
                        kind: FallbackKind::StandRefused,
                        taxi: t.id.clone(),
                        person: String::new(),
                        edge,
                        note: why,
                    },
                )?;
            }
        }
    }
    pending.clear();
    Ok(())
}
