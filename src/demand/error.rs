use std::path::PathBuf;

/// Everything that can be wrong with binding a scenario to a network, or with the
/// files written from it.
#[derive(Debug, thiserror::Error)]
pub enum DemandError {
    #[error("cannot read {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error("scenario field {field} names edge {id:?}, which network {network} does not have")]
    UnknownEdge {
        field: &'static str,
        id: String,
        network: String,
    },
    #[error("scenario field {field} names junction {id:?}, which network {network} does not have")]
    UnknownNode {
        field: &'static str,
        id: String,
        network: String,
    },
    #[error("scenario field {field} = {value}: {reason}")]
    Invalid {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error(
        "scenario asks for {wanted} {what} but network {network} has only {available} eligible"
    )]
    TooFew {
        what: &'static str,
        wanted: usize,
        available: usize,
        network: String,
    },
    #[error("network {network} has no strongly connected set of edges to put demand on")]
    NoUsableEdges { network: String },
    #[error("cannot write {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}
