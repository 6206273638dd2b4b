//! The OpenAPI 3.1 document of the service, assembled from the handlers' attributes.
//!
//! Why it exists: the `#[utoipa::path]` attribute on each handler is the single source of the
//! served `/openapi.json` and of the committed `openapi/redres.json`; this module lists the
//! handlers, the shared schemas and the bearer scheme once.

use std::sync::Arc;

use axum::extract::State;
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};
use redres_api::{Health, JobStatus, Problem};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::{Modify, OpenApi};

use super::{agent, approval, jobs, operations, studies};

struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "A token with one role: reader, planner, approver, agent or admin \
                         (every role includes reader; admin includes all).",
                    ))
                    .build(),
            ),
        );
    }
}

/// The OpenAPI 3.1 document of the service.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "redres planning service",
        description = "Redundancy-resolution planning for a kinematically redundant planar 3PRRR robot: \
            jobs on a bounded solver pool, durable records, approval, and the edge agent's lease. \
            Errors are application/problem+json (RFC 9457) with a stable `code`.",
        license(name = "MIT OR Apache-2.0")
    ),
    paths(
        jobs::submit_job, jobs::list_jobs, jobs::get_job, jobs::get_plan, jobs::get_request,
        jobs::cancel_job, approval::approve_job, jobs::evaluate, jobs::identify, jobs::default_robot,
        agent::agent_lease, agent::start_execution, agent::post_execution, agent::list_executions, operations::whoami,
        operations::healthz, operations::readyz, operations::metrics
    ),
    components(schemas(Problem, JobStatus, Health)),
    modifiers(&BearerAuth),
    tags(
        (name = "jobs", description = "Planning jobs"),
        (name = "plans", description = "Synchronous evaluation and robots"),
        (name = "approval", description = "Approving plans for a rig"),
        (name = "agent", description = "The edge agent: leases and execution records"),
        (name = "operations", description = "Health, readiness, metrics"),
    )
)]
pub struct ApiDoc;

/// The OpenAPI document as pretty JSON (what `/openapi.json` serves and `openapi/redres.json`
/// holds).
pub fn openapi_json() -> String {
    let mut doc = ApiDoc::openapi();
    doc.merge(studies::StudiesDoc::openapi());
    doc.to_pretty_json()
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// Serve `/openapi.json` from one pre-rendered copy.
pub async fn openapi_handler(State(doc): State<Arc<String>>) -> Response {
    let mut resp = (*doc).clone().into_response();
    resp.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    resp
}
