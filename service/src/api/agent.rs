//! HTTP handlers of the edge agent: leasing an approved job, and its execution records.
//!
//! Why it exists: the agent's routes of service/docs/INTERFACE.md, translating between HTTP and [`Jobs`].

use axum::extract::{Path, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use redres_api::{
    Execution, ExecutionList, ExecutionReport, ExecutionStart, Lease, LeaseRequest, StartRequest,
};

use super::extract::{job_id, Agent, JsonBody};
use super::problem::ApiError;
use super::responses::{ExecutionProblems, LeaseProblems, ReadJobProblems, StartProblems};
use crate::application::Jobs;
use crate::auth::{Caller, Role};

/// Lease the next approved job for a rig.
#[utoipa::path(
    post, path = "/v1/agent/lease", tag = "agent",
    request_body = LeaseRequest,
    responses(
        (status = 200, description = "A job leased to the caller", body = Lease),
        (status = 204, description = "Nothing to execute for this rig"),
        LeaseProblems,
    ),
    security(("bearer" = []))
)]
pub async fn agent_lease(
    State(jobs): State<Jobs>,
    Agent(caller): Agent,
    JsonBody(req): JsonBody<LeaseRequest>,
) -> Result<Response, ApiError> {
    let Some(l) = jobs.lease(&req.rig, &caller.name).await? else {
        return Ok(StatusCode::NO_CONTENT.into_response());
    };
    Ok(Json(Lease {
        job_id: l.id,
        plan_sha256: l.approval.plan_sha256.clone(),
        approval: l.approval,
        lease_expires_at: l.expires,
        plan_url: format!("/v1/jobs/{}/plan", l.id),
    })
    .into_response())
}

/// Start the execution of a leased job, before the first motion frame: the approval is spent.
#[utoipa::path(
    post, path = "/v1/jobs/{id}/start", tag = "agent",
    params(("id" = String, Path, description = "Job id")),
    request_body = StartRequest,
    responses(
        (status = 200, description = "Started (or this agent's retry of the same start): the \
            job is never leased again; its record must name this execution_id", body = ExecutionStart),
        StartProblems,
    ),
    security(("bearer" = []))
)]
pub async fn start_execution(
    State(jobs): State<Jobs>,
    Agent(caller): Agent,
    Path(id): Path<String>,
    JsonBody(req): JsonBody<StartRequest>,
) -> Result<Json<ExecutionStart>, ApiError> {
    let id = job_id(&id)?;
    Ok(Json(jobs.start(id, &caller.name, req).await?))
}

/// Store an execution record of an approved job.
#[utoipa::path(
    post, path = "/v1/jobs/{id}/executions", tag = "agent",
    params(("id" = String, Path, description = "Job id")),
    request_body = ExecutionReport,
    responses(
        (status = 201, description = "Stored (or it replaced the service's 'agent lost' record of the same execution_id)", body = Execution),
        (status = 200, description = "A record of this execution_id was already stored: that record, unchanged", body = Execution),
        ExecutionProblems,
    ),
    security(("bearer" = []))
)]
pub async fn post_execution(
    State(jobs): State<Jobs>,
    Agent(caller): Agent,
    Path(id): Path<String>,
    JsonBody(report): JsonBody<ExecutionReport>,
) -> Result<Response, ApiError> {
    let id = job_id(&id)?;
    let (exec, created) = jobs
        .record_execution(id, &caller.name, caller.role == Role::Admin, report)
        .await?;
    let status = if created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    let mut resp = (status, Json(exec)).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/jobs/{id}/executions")) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    Ok(resp)
}

/// The execution records of a job.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/executions", tag = "agent",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "Execution records, oldest first", body = ExecutionList),
        ReadJobProblems,
    ),
    security(("bearer" = []))
)]
pub async fn list_executions(
    State(jobs): State<Jobs>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<ExecutionList>, ApiError> {
    Ok(Json(ExecutionList {
        items: jobs.executions(job_id(&id)?).await?,
    }))
}
