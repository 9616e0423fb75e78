//! How a run goes: SUMO's own dispatch settings, simulated time and the seed.

use serde::{Deserialize, Serialize};

/// SUMO's own dispatch settings; the defaults are SUMO 1.28's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SumoSettings {
    /// `--device.taxi.dispatch-algorithm`.
    pub dispatch_algorithm: String,
    /// `--device.taxi.dispatch-period`, seconds.
    pub dispatch_period: f64,
    /// `--device.taxi.idle-algorithm`.
    pub idle_algorithm: String,
}

impl Default for SumoSettings {
    fn default() -> Self {
        SumoSettings {
            dispatch_algorithm: "greedy".into(),
            dispatch_period: 60.0,
            idle_algorithm: "stop".into(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunParams {
    /// Simulated seconds; requests arrive in `[0, end)`.
    pub end: f64,
    /// SUMO's step length in seconds; when absent, the sumocfg's `step-length`
    /// (else 1 s).
    pub step_length: Option<f64>,
    /// The seed every random draw derives from.
    pub seed: u64,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            end: 600.0,
            step_length: None,
            seed: 1,
        }
    }
}
