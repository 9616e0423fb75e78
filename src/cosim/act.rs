//! Step 7, act: every action of the step in one call to SUMO, and the book put
//! back where SUMO refused.

use super::book::{Book, ReqIdx, ReqState, TaxiIdx};
use super::RunError;
use crate::backend::{Action, SimError, Simulation};
use crate::scenario::ControllerParams;

/// What an action was for, to undo the book when SUMO refuses it.
#[derive(Debug, Clone, PartialEq)]
pub enum Intent {
    Dispatch {
        taxi: TaxiIdx,
        req: ReqIdx,
        since: f64,
    },
    Route {
        taxi: TaxiIdx,
    },
    Remove,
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

fn refused(r: &Result<(), SimError>) -> Option<String> {
    r.as_ref().err().map(|e| e.to_string())
}

pub fn act<S: Simulation>(
    book: &mut Book,
    sim: &mut S,
    params: &ControllerParams,
    now: f64,
    pending: &mut Pending,
) -> Result<(), RunError> {
    if pending.is_empty() {
        return Ok(());
    }
    let results = sim.apply(&pending.actions)?;
    for (intent, res) in pending.intents.drain(..).zip(results.iter()) {
        let Some(_why) = refused(res) else { continue };
        match intent {
            Intent::Dispatch { taxi, req, since } => {
                book[req].state = ReqState::Waiting { since };
                book.open.push(req);
                let t = &mut book[taxi];
                t.dispatched = false;
                t.customers.retain(|&c| c != req);
            }
            Intent::Route { taxi } => {
                let t = &mut book[taxi];
                t.route = None;
                t.retry_at = Some(now + params.retry_after_refusal);
            }
            // The person had already left (arrived or removed): nothing to undo.
            Intent::Remove => {}
        }
    }
    pending.clear();
    Ok(())
}
