//! The problem+json answers of each kind of operation, declared once for the OpenAPI document.
//!
//! Why it exists: every error answer of the API is the same `Problem` body under
//! `application/problem+json`, and each kind of operation can fail in a known set of ways. The
//! descriptions are declared once here ([`P`]), each operation's set once (`problems!` below),
//! and the handlers' `#[utoipa::path]` name the set (`responses((status = 200, ..),
//! ReadJobProblems)`) instead of repeating the attribute per status and handler.

use std::collections::BTreeMap;

use redres_api::PROBLEM_JSON;
use utoipa::openapi::{ContentBuilder, HeaderBuilder, Ref, RefOr, Response, ResponseBuilder};
use utoipa::PartialSchema;

/// One documented problem answer: status, description, and whether it carries `Retry-After`.
#[derive(Debug, Clone, Copy)]
pub struct P {
    /// HTTP status.
    pub status: u16,
    /// What it means for this kind of operation.
    pub description: &'static str,
    /// Whether the answer carries `Retry-After` (seconds).
    pub retry_after: bool,
}

const fn p(status: u16, description: &'static str) -> P {
    P {
        status,
        description,
        retry_after: false,
    }
}

const fn retry(status: u16, description: &'static str) -> P {
    P {
        status,
        description,
        retry_after: true,
    }
}

const MALFORMED: P = p(
    400,
    "Malformed JSON (`parse_error`): a syntax error, a truncated body, or NaN/Infinity, which JSON \
     does not have (`field` names where the parser met them)",
);
const INVALID: P = p(
    422,
    "Well-formed JSON that fails validation (`invalid_field`): a wrong type, a missing or unknown \
     field, a value out of range (including a number beyond a 64-bit float, such as 1e400), or a \
     body that is not an object; `field` names the path (`robot.chains[1].l2`)",
);
const INVALID_JOB: P = p(
    422,
    "Well-formed JSON that fails validation (`invalid_field`, including a task above the sample \
     bound): a wrong type, a missing or unknown field, a value out of range (including a number \
     beyond a 64-bit float, such as 1e400), or a body that is not an object; `field` names the \
     path (`robot.chains[1].l2`)",
);
const INVALID_STUDY: P = p(
    422,
    "Well-formed JSON that fails validation (`invalid_field`; `field` names the path), or a \
     design larger than max_study_jobs or children's requests too large (`limit_exceeded`)",
);
const BAD_QUERY: P = p(
    422,
    "Bad query parameter (`invalid_field`; `field` names it)",
);
const NOT_ACCEPTABLE: P = p(
    406,
    "No representation matches `Accept` (offered: application/json, text/csv)",
);
const UNAUTHORIZED: P = p(401, "No or unknown token");
const NOT_PLANNER: P = p(403, "Role is not planner");
const NOT_APPROVER: P = p(403, "Role is not approver");
const NOT_AGENT: P = p(403, "Role is not agent");
const NO_JOB: P = p(404, "No such job");
const NO_STUDY: P = p(404, "No such study");
const KEY_REUSED: P = p(409, "Idempotency key reused with a different body");
const NOT_SUCCEEDED: P = p(409, "The job has not succeeded (yet)");
const NOT_APPROVABLE: P = p(
    409,
    "Not succeeded, not feasible, or approved and not yet run to a final record",
);
const NOT_EXECUTABLE: P = p(
    409,
    "Not approved, rig or digest mismatch, or leased to another agent",
);
const NOT_STARTABLE: P = p(
    409,
    "Not approved, rig or digest mismatch, not leased to the caller (or its lease expired), or \
     the approval already spent on another execution",
);
const TOO_LARGE: P = p(413, "Body too large");
const NOT_JSON: P = p(415, "Not JSON");
const QUEUE_FULL: P = retry(429, "Queue full; see Retry-After");
const STUDY_QUEUE_FULL: P = retry(
    429,
    "Too many study jobs queued or running; see Retry-After",
);
const EVALUATE_BUSY: P = retry(
    429,
    "Every evaluation slot stayed busy for `evaluate_wait_ms`; see Retry-After",
);
const STORE_DOWN: P = retry(
    503,
    "Store unavailable (answered within `store.acquire_timeout_s`) or shutting down; see Retry-After",
);
const NOT_READY: P = p(503, "Not ready");

/// The response map of `list` (keys: the statuses).
pub fn build(list: &[P]) -> BTreeMap<String, RefOr<Response>> {
    list.iter()
        .map(|p| {
            let mut b = ResponseBuilder::new().description(p.description).content(
                PROBLEM_JSON,
                ContentBuilder::new()
                    .schema(Some(Ref::from_schema_name("Problem")))
                    .build(),
            );
            if p.retry_after {
                b = b.header(
                    "Retry-After",
                    HeaderBuilder::new()
                        .schema(u64::schema())
                        .description(Some("seconds"))
                        .build(),
                );
            }
            (p.status.to_string(), RefOr::T(b.build()))
        })
        .collect()
}

macro_rules! problems {
    ($($(#[$doc:meta])* $name:ident => [$($p:ident),* $(,)?];)*) => {
        $(
            $(#[$doc])*
            pub struct $name;

            impl utoipa::IntoResponses for $name {
                fn responses() -> BTreeMap<String, RefOr<Response>> {
                    build(&[$($p),*])
                }
            }
        )*
    };
}

problems! {
    /// `POST /v1/jobs`.
    SubmitJobProblems => [
        MALFORMED, INVALID_JOB, UNAUTHORIZED, NOT_PLANNER, KEY_REUSED, TOO_LARGE, NOT_JSON, QUEUE_FULL,
        STORE_DOWN,
    ];
    /// `POST /v1/studies`.
    SubmitStudyProblems => [
        MALFORMED, INVALID_STUDY, UNAUTHORIZED, NOT_PLANNER, KEY_REUSED, TOO_LARGE, NOT_JSON,
        STUDY_QUEUE_FULL, STORE_DOWN,
    ];
    /// Any authenticated read that names no resource (`whoami`, the default robot).
    AuthProblems => [UNAUTHORIZED];
    /// A list with query parameters.
    ListProblems => [BAD_QUERY, UNAUTHORIZED, STORE_DOWN];
    /// A read of one job (status, request, executions).
    ReadJobProblems => [UNAUTHORIZED, NO_JOB, STORE_DOWN];
    /// The plan of a job.
    ReadPlanProblems => [UNAUTHORIZED, NO_JOB, NOT_ACCEPTABLE, NOT_SUCCEEDED, STORE_DOWN];
    /// Cancelling a job.
    CancelJobProblems => [UNAUTHORIZED, NOT_PLANNER, NO_JOB, STORE_DOWN];
    /// Approving a job's plan.
    ApproveProblems => [
        MALFORMED, INVALID, UNAUTHORIZED, NOT_APPROVER, NO_JOB, NOT_APPROVABLE, NOT_JSON,
        STORE_DOWN,
    ];
    /// `POST /v1/evaluate`.
    EvaluateProblems => [
        MALFORMED, INVALID_JOB, UNAUTHORIZED, NOT_PLANNER, TOO_LARGE, NOT_JSON, EVALUATE_BUSY,
    ];
    /// `POST /v1/identify`.
    IdentifyProblems => [
        MALFORMED, INVALID_JOB, UNAUTHORIZED, NOT_PLANNER, TOO_LARGE, NOT_JSON, EVALUATE_BUSY,
    ];
    /// The agent's lease.
    LeaseProblems => [MALFORMED, INVALID, UNAUTHORIZED, NOT_AGENT, NOT_JSON, STORE_DOWN];
    /// An execution record.
    ExecutionProblems => [
        MALFORMED, INVALID, UNAUTHORIZED, NOT_AGENT, NO_JOB, NOT_EXECUTABLE, TOO_LARGE,
        NOT_JSON, STORE_DOWN,
    ];
    /// Starting a leased job's execution.
    StartProblems => [
        MALFORMED, INVALID, UNAUTHORIZED, NOT_AGENT, NO_JOB, NOT_STARTABLE, NOT_JSON, STORE_DOWN,
    ];
    /// A read of one study (status, results as CSV).
    ReadStudyProblems => [UNAUTHORIZED, NO_STUDY, STORE_DOWN];
    /// The results of a study, with a format parameter.
    StudyResultsProblems => [BAD_QUERY, UNAUTHORIZED, NO_STUDY, STORE_DOWN];
    /// Cancelling a study.
    CancelStudyProblems => [UNAUTHORIZED, NOT_PLANNER, NO_STUDY, STORE_DOWN];
    /// Readiness.
    ReadyProblems => [NOT_READY];
}
