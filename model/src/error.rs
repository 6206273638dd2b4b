//! The planning core's one error type.
//!
//! Bad input is an error (it names the field path, the offending value and the limit); a solver
//! that does not converge is *not* an error: its status travels inside the plan
//! ([`crate::plan::SolverReport`]). The service converts [`ModelError`] to problem+json once, at
//! its edge.

use crate::control::StopReason;

/// Errors of the planning core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// An input field is invalid. `field` is a JSON-pointer-like dotted path
    /// (`chains[1].l2`, `task.sample_period`, `settings.weights.c1`).
    #[error("invalid {field}: {reason} (got {value})")]
    Invalid {
        /// Path of the offending field, e.g. `chains[0].zeta_min`.
        field: String,
        /// The offending value, rendered for humans.
        value: String,
        /// Why it is invalid, including the limit (e.g. `must be > 0`).
        reason: String,
    },
    /// The input could not be parsed at all (syntax, wrong type, unknown field).
    #[error("cannot parse {what}: {message}")]
    Parse {
        /// Which document (`robot`, `task`, `settings`, `carriage`).
        what: String,
        /// Field path where known (`chains[0].l2`), else empty.
        field: String,
        /// The parser's message.
        message: String,
    },
    /// The solve was stopped by its owner before it finished.
    #[error("solve stopped: {0:?}")]
    Stopped(StopReason),
}

impl ModelError {
    /// Shorthand for [`ModelError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        ModelError::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// The field path this error names, if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            ModelError::Invalid { field, .. } => Some(field),
            ModelError::Parse { field, .. } if !field.is_empty() => Some(field),
            _ => None,
        }
    }
}

/// Result alias of the planning core.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;
