//! wgc-service: Wise Goose Chase as a recommendation service. A fleet posts its
//! drivers' states and its passengers' requests; the service keeps a forecast of
//! waiting passengers and idle drivers on every road, refreshed on its period,
//! and answers each idle driver with a cruising path and the expected time to
//! its next match.
//!
//! - [`api`]: the messages (JSON), from which the OpenAPI document is generated;
//! - [`engine`]: the state and the decisions, with no I/O and no clock of its own;
//! - [`server`]: `wgc-sumo serve` ([`serve`]): the engine over HTTP ([`http`]),
//!   with its clock and shared state ([`state`]), bearer tokens ([`auth`]),
//!   metrics ([`metrics`]) and what survives a crash ([`store`]).
//!
//! docs/service.md describes the API, its security and how to run it.

pub mod api;
pub mod auth;
pub mod config;
pub mod engine;
pub mod http;
pub mod metrics;
pub mod server;
pub mod state;
pub mod store;

pub use config::{ClockKind, Limits, ServeConfig, ServeError, StandsKept};
pub use server::serve;
