//! The co-simulation: observe SUMO, estimate, forecast, recommend, match, abandon, act.

pub mod matching;
