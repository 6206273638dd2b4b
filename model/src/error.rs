//! The planning core's one error type.
//!
//! Bad input is an error that names its document ([`Document`]: robot, task, settings or
//! carriage), the field path inside it, the offending value and the limit it breaks, so that a
//! caller (the service, the CLI) reports it without guessing where it came from. A solver that
//! does not converge is *not* an error: its status travels inside the plan
//! ([`crate::plan::SolverReport`]). The service converts [`ModelError`] to problem+json once, at
//! its edge.

use crate::control::StopReason;

/// The input document an error is about: the four documents of a request (service/docs/INTERFACE.md), named
/// as the request members are (`robot`, `task`, `settings`, `carriage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Document {
    /// The robot description (`robot.default.json`).
    Robot,
    /// The task (waypoints or samples).
    Task,
    /// The planner settings.
    Settings,
    /// A given carriage trajectory (evaluation).
    Carriage,
    /// A measured motion (an execution record) given to identification.
    Record,
}

impl Document {
    /// The document's name as a request member: `"robot"`, `"task"`, `"settings"`, `"carriage"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Document::Robot => "robot",
            Document::Task => "task",
            Document::Settings => "settings",
            Document::Carriage => "carriage",
            Document::Record => "record",
        }
    }

    /// An [`ModelError::Invalid`] about `field` (a path inside this document, `""` for the
    /// document as a whole) holding `value`, with `reason` stating the limit (`must be > 0`).
    pub fn invalid(
        self,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> ModelError {
        ModelError::Invalid {
            document: self,
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// `field` prefixed with this document's name: `robot.chains[1].l2`, `carriage` for `""`.
    pub fn path(self, field: &str) -> String {
        let doc = self.as_str();
        if self == Document::Record {
            // identification's input is the request itself (`records[0].samples…`)
            return if field.is_empty() {
                "records".into()
            } else {
                field.to_string()
            };
        }
        if field.is_empty() {
            doc.to_string()
        } else if field.starts_with('[') {
            format!("{doc}{field}")
        } else {
            format!("{doc}.{field}")
        }
    }
}

impl std::fmt::Display for Document {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Errors of the planning core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// An input field is invalid.
    #[error("invalid {}: {reason} (got {value})", document.path(field))]
    Invalid {
        /// Which document the field belongs to.
        document: Document,
        /// Path of the offending field inside `document` (`chains[0].zeta_min`,
        /// `waypoints[1].t`, `weights.c1`, `samples.zeta`); `""` for the document as a whole.
        field: String,
        /// The offending value, rendered for humans (`-0.1`, `259 samples`, `missing`).
        value: String,
        /// Why it is invalid, including the limit (e.g. `must be > 0`, `must be in [1, 1000]`).
        reason: String,
    },
    /// The document could not be parsed at all (syntax, wrong type, unknown field).
    #[error("cannot parse {}: {message}", document.path(field))]
    Parse {
        /// Which document.
        document: Document,
        /// Field path inside `document` where known (`chains[0].l2`), else empty.
        field: String,
        /// The parser's message.
        message: String,
    },
    /// The solve was stopped by its owner before it finished.
    #[error("solve stopped: {0:?}")]
    Stopped(StopReason),
}

impl ModelError {
    /// The document this error is about; `None` for [`ModelError::Stopped`].
    pub fn document(&self) -> Option<Document> {
        match self {
            ModelError::Invalid { document, .. } | ModelError::Parse { document, .. } => {
                Some(*document)
            }
            ModelError::Stopped(_) => None,
        }
    }

    /// The field path inside [`Self::document`], if the error names one (`chains[1].l2`).
    pub fn field(&self) -> Option<&str> {
        match self {
            ModelError::Invalid { field, .. } | ModelError::Parse { field, .. }
                if !field.is_empty() =>
            {
                Some(field)
            }
            _ => None,
        }
    }

    /// The field path prefixed with its document (`robot.chains[1].l2`, or `carriage` for an
    /// error about the document as a whole); `None` for [`ModelError::Stopped`].
    pub fn path(&self) -> Option<String> {
        let doc = self.document()?;
        Some(doc.path(self.field().unwrap_or("")))
    }

    /// What is wrong, without the path: `must be > 0 (got -0.1)` for an invalid value, the
    /// parser's message for a parse error.
    pub fn message(&self) -> String {
        match self {
            ModelError::Invalid { value, reason, .. } => format!("{reason} (got {value})"),
            ModelError::Parse { message, .. } => message.clone(),
            ModelError::Stopped(r) => format!("solve stopped: {r:?}"),
        }
    }
}

/// Result alias of the planning core.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;

impl ModelError {
    /// A [`Document::Settings`] error: the form `settings.rs` and the DDP's option checks use.
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Document::Settings.invalid(field, value, reason)
    }
}
