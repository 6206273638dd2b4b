//! The domain: what a job and a study are, independent of HTTP and of storage.
//!
//! Why it exists: validation, solving, summaries, design expansion, the Pareto front and the
//! results table are the service's own logic; keeping them here, free of axum and of the store,
//! lets the HTTP layer only translate and lets the worker use the same code as the handlers
//! without reaching up into them. Errors are this layer's own ([`FieldError`],
//! [`jobs::JobError`], [`studies::StudyError`]); the HTTP layer turns them into problem+json.

pub mod agent;
pub mod jobs;
pub mod json_text;
pub mod studies;

/// A field of the input is invalid: its path from the document root (`robot.chains[1].l2`) and
/// a sentence that names the field, the value and the limit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{detail}")]
pub struct FieldError {
    /// Path from the document root; empty for the body as a whole.
    pub field: String,
    /// Human-readable sentence including the path.
    pub detail: String,
}

impl FieldError {
    /// `field: why`.
    pub fn new(field: impl Into<String>, why: impl std::fmt::Display) -> FieldError {
        let field = field.into();
        FieldError {
            detail: format!("{field}: {why}"),
            field,
        }
    }
}
