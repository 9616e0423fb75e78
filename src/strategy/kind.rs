//! The strategies a run can use, by name: the one list every command, file format
//! and table reads (`--strategy`, `strategy.name`, run specs, sweeps).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Who decides where idle taxis go (and, for `Sumo`, who matches them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum StrategyKind {
    /// Wise Goose Chase: the paper's forecast and path search.
    Wgc,
    /// A uniformly random turn at every junction.
    Random,
    /// The outgoing edge with the highest arrival rate.
    Greedy,
    /// The fastest way to the nearest hotspot, then circling through hotspots.
    Hotspot,
    /// SUMO's own taxi dispatch; the controller only watches.
    Sumo,
}

impl StrategyKind {
    /// Every strategy, in the order commands list them.
    pub const ALL: [StrategyKind; 5] = [
        StrategyKind::Wgc,
        StrategyKind::Random,
        StrategyKind::Greedy,
        StrategyKind::Hotspot,
        StrategyKind::Sumo,
    ];

    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Wgc => "wgc",
            StrategyKind::Random => "random",
            StrategyKind::Greedy => "greedy",
            StrategyKind::Hotspot => "hotspot",
            StrategyKind::Sumo => "sumo",
        }
    }

    /// `wgc, random, greedy, hotspot, sumo`, for messages.
    pub fn names() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
        names.join(", ")
    }

    /// SUMO dispatches (no cruising strategy, no en-route matching by the controller).
    pub fn is_sumo_dispatch(self) -> bool {
        self == StrategyKind::Sumo
    }
}

impl fmt::Display for StrategyKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not a strategy.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown strategy {name:?}; choose one of {}", StrategyKind::names())]
pub struct UnknownStrategy {
    pub name: String,
}

impl FromStr for StrategyKind {
    type Err = UnknownStrategy;
    fn from_str(s: &str) -> Result<Self, UnknownStrategy> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownStrategy {
                name: s.to_string(),
            })
    }
}

impl TryFrom<String> for StrategyKind {
    type Error = UnknownStrategy;
    fn try_from(s: String) -> Result<Self, UnknownStrategy> {
        s.parse()
    }
}

impl From<StrategyKind> for &'static str {
    fn from(k: StrategyKind) -> &'static str {
        k.name()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_list_the_choices() {
        for k in StrategyKind::ALL {
            assert_eq!(k.name().parse::<StrategyKind>(), Ok(k));
            assert_eq!(k.to_string(), k.name());
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<StrategyKind>(&json).unwrap(), k);
        }
        let e = "teleport".parse::<StrategyKind>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown strategy \"teleport\"; choose one of wgc, random, greedy, hotspot, sumo"
        );
        let e = serde_json::from_str::<StrategyKind>("\"WGC\"").unwrap_err();
        assert!(e.to_string().contains("unknown strategy \"WGC\""), "{e}");
    }
}
