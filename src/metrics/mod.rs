//! Statistics of a run, computed only from its events ([`crate::events`]): the
//! summary, the timeline, and the cross-check of served rides and waits against
//! SUMO's own tripinfo.

mod crosscheck;
mod error;
mod stats;
mod summary;
mod timeline;

pub use crosscheck::{crosscheck, CrossCheck};
pub use error::MetricsError;
pub use stats::{quantile, round3, Spread};
pub use summary::{
    Accounting, DistanceStats, DriverStats, FallbackStats, PassengerStats, Settings, Summary,
};
pub use timeline::Timeline;
