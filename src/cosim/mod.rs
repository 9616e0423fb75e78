//! The co-simulation: observe SUMO, estimate, forecast, recommend, match en route,
//! abandon, act ([`controller`]), driven to the end of a run ([`run`]).

pub mod controller;
pub mod fleet;
pub mod matching;
pub mod run;
pub mod sumocfg;

use std::path::PathBuf;

pub use run::{run, OutputFiles, RunConfig, RunReport};

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot read {what} {path}: {source}")]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("SUMO configuration {path}: {message}")]
    Config { path: PathBuf, message: String },
    #[error(transparent)]
    Net(#[from] crate::net::NetError),
    #[error(transparent)]
    Demand(#[from] crate::demand::DemandError),
    #[error(transparent)]
    Strategy(#[from] crate::strategy::StrategyError),
    #[error("WGC forecast: {0}")]
    Forecast(#[from] crate::forecast::ForecastError),
    #[error("SUMO: {0}")]
    Sim(#[from] crate::backend::SimError),
    #[error(transparent)]
    Events(#[from] crate::events::EventsError),
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}
