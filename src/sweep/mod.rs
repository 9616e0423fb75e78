//! Many runs at once: the paper's protocol (Table I: strategies x fleet sizes x
//! seeds, 600 s each) in SUMO.
//!
//! - [`SweepRequest`]: a sweep or comparison as asked for, planned into specs,
//!   executed, and its tables written.
//! - [`spec`]: one run as a JSON file ([`RunSpec`]) and what it produced
//!   ([`RunRecord`], `result.json`).
//! - [`runner`]: runs the specs in parallel, each in its own `wgc-sumo run-spec`
//!   process, records each finished run at once, and resumes.
//! - [`stats`]: across-seed means with Student-t 95% intervals.
//! - [`table`]: the aggregation by strategy and fleet, as Markdown and CSV, beside
//!   the paper's published figures ([`paper`]).
//! - [`plots`]: SVG charts of the aggregated metrics.

mod error;
pub mod paper;
mod plan;
pub mod plots;
pub mod runner;
pub mod spec;
pub mod stats;
pub mod table;

pub use error::SweepError;
pub use plan::{times_csv, SweepPlan, SweepRequest, Tables};
pub use runner::{run_sweep, SweepConfig, SweepOutcome, INDEX_FILE};
pub use spec::{Backend, RunMetrics, RunRecord, RunSpec, RESULT_FILE};
pub use stats::{t975, Estimate};
pub use table::{aggregate, Metric, Row};
