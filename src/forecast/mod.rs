//! The WGC forecast: the paper's delay-differential system for waiting passengers
//! Q_e, idle drivers on edges D_e and idle drivers at nodes P_u (section "WGC Model
//! and Dynamics"), integrated by forward Euler (section "Numerical Approximation").
//!
//! Inputs are plain data ([`Model`], [`InitialState`], [`Params`]) plus arrival
//! rates behind the [`Rates`] trait; [`Forecaster`] is a reusable workspace whose
//! [`Forecaster::run`] returns the trajectories as a [`Forecast`].

mod error;
mod model;
mod output;
mod shortest;
mod stepper;

pub use error::ForecastError;
pub use model::{
    default_turning, ConstantRates, EdgeExit, InitialState, KnownReturn, Model, Params,
    PerEdgeRates, Rates, TripEnds,
};
pub use output::{allocation, Forecast};
pub use stepper::Forecaster;
