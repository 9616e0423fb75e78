/// Events that cannot have happened in this order: a bug in the loop that emitted
/// them, reported rather than silently miscounted.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("t={time}: {event} event for person {person:?}, who never made a request")]
    UnknownPerson {
        time: f64,
        event: &'static str,
        person: String,
    },
    #[error("t={time}: person {person:?} requested twice")]
    DuplicateRequest { time: f64, person: String },
    #[error("t={time}: {event} event for person {person:?}, who is already {state}")]
    BadTransition {
        time: f64,
        event: &'static str,
        person: String,
        state: &'static str,
    },
    #[error("accounting broken: {requests} requests != {served} served + {abandoned} abandoned + {still_waiting} still waiting")]
    Accounting {
        requests: usize,
        served: usize,
        abandoned: usize,
        still_waiting: usize,
    },
}
