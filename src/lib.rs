//! wgc-sumo: the Wise Goose Chase cruising model (Brar, Su, Cassandras, Zardini)
//! and a co-simulation controller that runs it against Eclipse SUMO.
//!
//! Data flow, one module per stage: [`net`] reads SUMO's network, the forecast
//! integrates the paper's delay-differential system on it, and path search picks
//! the cruising path with the least expected time to allocation.

pub mod backend;
pub mod cosim;
pub mod demand;
pub mod events;
pub mod forecast;
pub mod libsumo;
pub mod locate;
pub mod metrics;
pub mod net;
pub mod offline;
pub mod output;
pub mod path;
pub mod plot;
pub mod report;
pub mod scenario;
pub mod strategy;
pub mod sweep;
pub mod traci;
pub mod tripinfo;
