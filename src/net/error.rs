use std::path::PathBuf;

/// Everything that can be wrong with a network file or a lookup in it.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    #[error("cannot read network file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("malformed network XML in {path} at byte {position}: {message}")]
    Xml {
        path: PathBuf,
        position: u64,
        message: String,
    },
    #[error("network {path} has no edge a taxi may use")]
    NoUsableEdge { path: PathBuf },
    #[error("unknown edge id {0:?}")]
    UnknownEdge(String),
    #[error("unknown junction id {0:?}")]
    UnknownNode(String),
    #[error("invalid network: {0}")]
    Invalid(String),
}
