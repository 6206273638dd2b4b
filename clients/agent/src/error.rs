//! The one error type of the agent crate.

/// Errors of `redres-agent`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad configuration file or value.
    #[error("config: {0}")]
    Config(String),
    /// The plan JSON does not have the expected shape.
    #[error("plan: {0}")]
    Plan(String),
    /// CAN / CANopen failure.
    #[error(transparent)]
    Can(#[from] redres_canopen::Error),
    /// The CAN transport cannot be opened; the message names the transport and its address
    /// (`cannelloni tcp 127.0.0.1:20000: Connection refused (os error 111)`).
    #[error("{0}")]
    Transport(String),
    /// The simulated rig failed.
    #[error(transparent)]
    Sim(#[from] redres_rig_sim::Error),
    /// The service could not be reached or answered unexpectedly.
    #[error("service: {0}")]
    Service(String),
    /// The service answered with an error status; `problem` is its `application/problem+json`
    /// body (redres-api's `Problem`) when it sent one.
    #[error("service: HTTP {status}: {detail}")]
    Api {
        /// HTTP status code.
        status: u16,
        /// Detail, code and field of the problem (or the start of the body).
        detail: String,
        /// The parsed problem body.
        problem: Option<Box<redres_api::Problem>>,
    },
    /// File I/O.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// JSON (de)serialisation.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// `Result` with the agent's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
