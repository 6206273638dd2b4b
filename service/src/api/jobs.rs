//! HTTP handlers of planning jobs: submit, list, status, plan, request, cancel, and the
//! synchronous evaluation and default robot.
//!
//! Why it exists: these routes of service/docs/INTERFACE.md, each translating between HTTP and
//! [`Jobs`]: extract (caller and role first, then the body), call, answer. The
//! `#[utoipa::path]` attribute on each handler is the single source of the served
//! `/openapi.json` and of the committed `openapi/redres.json`.

use std::collections::HashMap;
use std::sync::Arc;

use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use redres_api::plan_csv::plan_csv;
use redres_api::{
    Accepted, EvaluateRequest, IdentifyRequest, Job, JobList, JobStatus, RobotSpec, SubmitJob,
    TEXT_CSV,
};

use super::extract::{
    cursor, idempotency_key, if_none_match, invalid, job_id, negotiate, page_size, JsonBody, Offer,
    Planner,
};
use super::problem::ApiError;
use super::responses::{
    AuthProblems, CancelJobProblems, EvaluateProblems, IdentifyProblems, ListProblems,
    ReadJobProblems, ReadPlanProblems, SubmitJobProblems,
};
use super::{accepted_at, json_text};
use crate::application::Jobs;
use crate::auth::Caller;

/// Largest page of `GET /v1/jobs`.
pub const MAX_PAGE: u32 = 200;
/// Default page of `GET /v1/jobs`.
pub const DEFAULT_PAGE: u32 = 50;

/// Submit a planning job.
#[utoipa::path(
    post, path = "/v1/jobs", tag = "jobs",
    request_body = SubmitJob,
    params(("Idempotency-Key" = Option<String>, Header, pattern = r"^[\x21-\x7E]([\x20-\x7E\t]{0,198}[\x21-\x7E])?$", min_length = 1, max_length = 200,
        description = "Client-chosen key (1 to 200 characters): a retried submit with the same key and body returns the same job")),
    responses(
        (status = 202, description = "Accepted", body = Accepted,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        SubmitJobProblems,
    ),
    security(("bearer" = []))
)]
pub async fn submit_job(
    State(jobs): State<Jobs>,
    Planner(caller): Planner,
    headers: HeaderMap,
    JsonBody(req): JsonBody<SubmitJob>,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers, &caller)?;
    let r = jobs.submit(&caller.name, key, req).await?;
    Ok(accepted_at(
        Accepted {
            id: r.id,
            status: r.status,
        },
        &format!("/v1/jobs/{}", r.id),
    ))
}

/// One job's status.
#[utoipa::path(
    get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = Job),
        ReadJobProblems,
    ),
    security(("bearer" = []))
)]
pub async fn get_job(
    State(jobs): State<Jobs>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<Job>, ApiError> {
    Ok(Json(jobs.get(job_id(&id)?).await?))
}

/// List jobs, newest first.
#[utoipa::path(
    get, path = "/v1/jobs", tag = "jobs",
    params(
        ("limit" = Option<u32>, Query, description = "Page size, 1 to 200 (default 50)", minimum = 1, maximum = 200),
        ("cursor" = Option<String>, Query, description = "`next_cursor` of the previous page"),
        ("status" = Option<JobStatus>, Query, description = "Only jobs in this state"),
    ),
    responses(
        (status = 200, description = "A page of jobs", body = JobList),
        ListProblems,
    ),
    security(("bearer" = []))
)]
pub async fn list_jobs(
    State(jobs): State<Jobs>,
    _caller: Caller,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Json<JobList>, ApiError> {
    let (mut limit, mut before, mut status) = (DEFAULT_PAGE, None, None);
    for (k, v) in &q {
        match k.as_str() {
            "limit" => limit = page_size(v, MAX_PAGE)?,
            "cursor" => before = Some(cursor(v)?),
            "status" => {
                status = Some(
                    v.parse::<JobStatus>()
                        .map_err(|e: String| invalid("status", e))?,
                )
            }
            other => return Err(invalid(other, "unknown query parameter")),
        }
    }
    let page = jobs.list(status, before, limit).await?;
    Ok(Json(JobList {
        items: page.items,
        next_cursor: page.next_cursor,
    }))
}

/// The JSON representation of a plan.
const PLAN_JSON: Offer = Offer {
    media_type: "application/json",
};
/// The CSV representation of a plan (`redres_api::plan_csv`).
const PLAN_CSV: Offer = Offer {
    media_type: TEXT_CSV,
};

/// The representations of a plan (`Accept`): the JSON (the default), the CSV, or either.
// Only for the spec: the handler negotiates the header itself (media ranges, quality values).
#[derive(utoipa::ToSchema)]
#[allow(dead_code)]
pub enum PlanAccept {
    /// The plan JSON.
    #[serde(rename = "application/json")]
    Json,
    /// The CSV table.
    #[serde(rename = "text/csv")]
    Csv,
    /// Any: the JSON.
    #[serde(rename = "*/*")]
    Any,
}

/// The plan of a succeeded job.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/plan", tag = "jobs",
    params(
        ("id" = String, Path, description = "Job id"),
        ("Accept" = inline(Option<PlanAccept>), Header, description = "`application/json` (default) or `text/csv` (one row per sample, units in the headers); also any media range with quality values that selects one of them (`text/*`, `*/*;q=0.1`); anything else is 406"),
        ("If-None-Match" = Option<String>, Header, description = "An ETag of this plan from an earlier answer: 304 without a body if it still matches"),
        ("Accept-Encoding" = Option<String>, Header, description = "`gzip` or `br` for a compressed answer"),
    ),
    responses(
        (status = 200, description = "The plan. JSON: canonical (keys sorted), its SHA-256 is what an approval names and its strong ETag (`\"<sha256>\"`; `\"<sha256>-csv\"` for the CSV; a compressed answer appends `-gzip` or `-br`). Compressed with gzip or br when asked (`Accept-Encoding`).",
            content(
                (redres_model::Plan = "application/json"),
                (String = "text/csv", example = "sample,t [s],x [m],y [m],alpha [rad],...\n0,0.0,0.0,0.0,0.0,...\n"),
            ),
            headers(
                ("ETag" = String, description = "Strong entity tag from the plan's SHA-256"),
                ("Vary" = String, description = "Accept, Accept-Encoding"),
            )),
        (status = 304, description = "Not modified: `If-None-Match` names this plan's ETag (no body)",
            headers(("ETag" = String, description = "The matched entity tag"))),
        ReadPlanProblems,
    ),
    security(("bearer" = []))
)]
pub async fn get_plan(
    State(jobs): State<Jobs>,
    _caller: Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = job_id(&id)?;
    let format = negotiate(&headers, &[PLAN_JSON, PLAN_CSV])?;
    let (plan, sha) = jobs.plan(id).await?;
    let tag = sha.map(|sha| {
        if format == PLAN_CSV {
            format!("\"{sha}-csv\"")
        } else {
            format!("\"{sha}\"")
        }
    });
    let vary = HeaderValue::from_static("accept, accept-encoding");
    if let Some(tag) = &tag {
        let current: Vec<String> = std::iter::once(tag.clone())
            .chain(ETAG_CODINGS.iter().map(|c| coded_etag(tag, c)))
            .collect();
        if let Some(matched) = if_none_match(&headers, &current) {
            let mut resp = StatusCode::NOT_MODIFIED.into_response();
            if let Ok(v) = HeaderValue::from_str(&matched) {
                resp.headers_mut().insert(header::ETAG, v);
            }
            resp.headers_mut().insert(header::VARY, vary);
            return Ok(resp);
        }
    }
    let mut resp = if format == PLAN_CSV {
        let plan: redres_model::Plan = serde_json::from_str(&plan).map_err(|e| {
            ApiError::Internal(format!("stored plan of job {id} does not decode: {e}"))
        })?;
        let mut resp = (StatusCode::OK, plan_csv(&plan)).into_response();
        resp.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/csv; charset=utf-8; header=present"),
        );
        resp
    } else {
        json_text(plan)
    };
    if let Some(v) = tag.and_then(|t| HeaderValue::from_str(&t).ok()) {
        resp.headers_mut().insert(header::ETAG, v);
    }
    resp.headers_mut().insert(header::VARY, vary);
    Ok(resp)
}

/// Content codings a compressed answer may carry; its strong ETag gets `-<coding>` appended
/// (a compressed body is a different representation, RFC 9110 §8.8.3).
pub const ETAG_CODINGS: [&str; 2] = ["gzip", "br"];

/// `"<tag>"` with a content coding: `"<tag>-gzip"`.
pub fn coded_etag(tag: &str, coding: &str) -> String {
    match tag.strip_suffix('"') {
        Some(t) => format!("{t}-{coding}\""),
        None => tag.to_string(),
    }
}

/// Outside the compression layer: an answer it compressed gets its ETag marked with the coding,
/// so the gzip, br and identity bodies have distinct strong validators.
pub async fn etag_per_coding(mut resp: Response) -> Response {
    let coding = resp
        .headers()
        .get(header::CONTENT_ENCODING)
        .and_then(|v| v.to_str().ok())
        .and_then(|c| {
            ETAG_CODINGS
                .iter()
                .find(|k| k.eq_ignore_ascii_case(c.trim()))
        });
    if let (Some(coding), Some(tag)) = (
        coding,
        resp.headers()
            .get(header::ETAG)
            .and_then(|v| v.to_str().ok())
            .map(str::to_string),
    ) {
        if let Ok(v) = HeaderValue::from_str(&coded_etag(&tag, coding)) {
            resp.headers_mut().insert(header::ETAG, v);
        }
    }
    resp
}

/// The request of a job, as it was accepted (robot, task, strategy, settings): what the plan was
/// made from. A request without `robot` was planned for the service's default robot
/// (`GET /v1/robots/default`).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/request", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The request (canonical JSON: keys sorted)", body = SubmitJob),
        ReadJobProblems,
    ),
    security(("bearer" = []))
)]
pub async fn get_request(
    State(jobs): State<Jobs>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    Ok(json_text(jobs.request(job_id(&id)?).await?))
}

/// Cancel a job (running solvers stop at their next check).
#[utoipa::path(
    post, path = "/v1/jobs/{id}/cancel", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job, cancelled if it had not finished", body = Job),
        CancelJobProblems,
    ),
    security(("bearer" = []))
)]
pub async fn cancel_job(
    State(jobs): State<Jobs>,
    Planner(caller): Planner,
    Path(id): Path<String>,
) -> Result<Json<Job>, ApiError> {
    Ok(Json(jobs.cancel(job_id(&id)?, &caller.name).await?))
}

/// Evaluate a carriage trajectory at once.
#[utoipa::path(
    post, path = "/v1/evaluate", tag = "plans",
    request_body = EvaluateRequest,
    responses(
        (status = 200, description = "The plan of that carriage trajectory; compressed with gzip or br when asked (`Accept-Encoding`)", body = redres_model::Plan),
        EvaluateProblems,
    ),
    security(("bearer" = []))
)]
pub async fn evaluate(
    State(jobs): State<Jobs>,
    _caller: Planner,
    JsonBody(req): JsonBody<EvaluateRequest>,
) -> Result<Response, ApiError> {
    Ok(json_text(jobs.evaluate(req).await?))
}

/// Identify a robot's friction (and inertial base parameters) from execution records.
#[utoipa::path(
    post, path = "/v1/identify", tag = "plans",
    request_body = IdentifyRequest,
    responses(
        (status = 200, description = "The calibrated robot and the report: each estimate with its standard error, the regressor's condition number, which inertial combinations are identifiable, the current residual per input before and after (model/docs/MODEL.md §11)", body = redres_model::identify::Identification),
        IdentifyProblems,
    ),
    security(("bearer" = []))
)]
pub async fn identify(
    State(jobs): State<Jobs>,
    _caller: Planner,
    JsonBody(req): JsonBody<IdentifyRequest>,
) -> Result<Response, ApiError> {
    Ok(json_text(jobs.identify(req).await?))
}

/// The service's default robot.
#[utoipa::path(
    get, path = "/v1/robots/default", tag = "plans",
    responses(
        (status = 200, description = "The default robot (robot.default.json)", body = RobotSpec),
        AuthProblems,
    ),
    security(("bearer" = []))
)]
pub async fn default_robot(
    State(robot): State<Arc<RobotSpec>>,
    _caller: Caller,
) -> Json<RobotSpec> {
    Json((*robot).clone())
}
