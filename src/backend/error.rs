/// What can go wrong in a backend, whichever it is.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The backend cannot go on: it could not start SUMO, the connection broke, or
    /// SUMO ended or failed. The source is the backend's own error.
    #[error(transparent)]
    Failed(Box<dyn std::error::Error + Send + Sync + 'static>),
    /// An answer that is not what was asked for (a value of the wrong type, a
    /// variable nobody asked for, one that is missing): what follows cannot be
    /// trusted, so the run ends.
    #[error("garbled answer from SUMO: {what}: {detail}")]
    Garbled { what: String, detail: String },
    /// SUMO answered a subscribed variable with an error, or left it out: the
    /// observation would hold a made-up value, so the run ends.
    #[error("SUMO could not give {var} of {object}: {message}")]
    Unevaluated {
        object: String,
        var: &'static str,
        message: String,
    },
    /// The simulator refused one action or query; the run can go on.
    #[error("{what} refused: {message}")]
    Refused { what: String, message: String },
}

impl SimError {
    /// A backend's fatal error.
    pub fn failed(e: impl std::error::Error + Send + Sync + 'static) -> SimError {
        SimError::Failed(Box::new(e))
    }

    pub fn garbled(what: impl Into<String>, detail: impl std::fmt::Display) -> SimError {
        SimError::Garbled {
            what: what.into(),
            detail: detail.to_string(),
        }
    }

    /// The backend's own error behind [`SimError::Failed`], if it is an `E`.
    pub fn backend_error<E: std::error::Error + 'static>(&self) -> Option<&E> {
        match self {
            SimError::Failed(e) => e.downcast_ref::<E>(),
            _ => None,
        }
    }
}
