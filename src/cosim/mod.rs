//! The co-simulation: observe SUMO, estimate, forecast, recommend, match en route,
//! abandon, act ([`controller`]), driven to the end of a run ([`run`]).

pub mod controller;
pub mod fleet;
pub mod matching;
mod report;
mod request;
pub mod run;
pub mod sumocfg;

use std::path::PathBuf;

pub use request::{RunRequest, DEFAULT_SUMO_DISPATCH_TIMEOUT, DEFAULT_TIMEOUT};
pub use run::{run, OutputFiles, RunConfig, RunReport};

/// An error and its causes on one line, as `anyhow`'s `{:#}` prints them.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cause = c.source();
    }
    s
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot read {what} {path}")]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("SUMO configuration {path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error("{flag} {message}")]
    Flag { flag: &'static str, message: String },
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Net(#[from] crate::net::NetError),
    #[error(transparent)]
    Demand(#[from] crate::demand::DemandError),
    #[error(transparent)]
    Background(#[from] crate::background::BackgroundError),
    #[error(transparent)]
    Strategy(#[from] crate::strategy::StrategyError),
    #[error("WGC forecast")]
    Forecast(#[from] crate::forecast::ForecastError),
    #[error("SUMO")]
    Sim(#[from] crate::backend::SimError),
    #[error(transparent)]
    Events(#[from] crate::events::EventsError),
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}
