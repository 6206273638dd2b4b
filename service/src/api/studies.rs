//! HTTP handlers of weight studies: create, list, status, results (JSON or CSV), cancel.
//!
//! Why it exists: the study routes of service/docs/INTERFACE.md, each translating between HTTP and
//! [`Studies`]; the design, the children and the results table are the domain's.

use std::collections::HashMap;

use axum::extract::{Path, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use redres_api::{
    Study, StudyAccepted, StudyList, StudyResults, StudyRow, StudyStatus, SubmitStudy,
};
use utoipa::OpenApi;

use super::accepted_at;
use super::extract::{cursor, idempotency_key, invalid, page_size, study_id, JsonBody, Planner};
use super::problem::ApiError;
use super::responses::{
    CancelStudyProblems, ListProblems, ReadStudyProblems, StudyResultsProblems, SubmitStudyProblems,
};
use crate::application::Studies;
use crate::auth::Caller;

/// Largest page of `GET /v1/studies`.
pub const MAX_PAGE: u32 = 200;

/// Create a study: one child job per design point × strategy.
#[utoipa::path(
    post, path = "/v1/studies", tag = "studies",
    request_body = SubmitStudy,
    params(("Idempotency-Key" = Option<String>, Header, pattern = r"^[\x21-\x7E]([\x20-\x7E\t]{0,198}[\x21-\x7E])?$", min_length = 1, max_length = 200,
        description = "Client-chosen key (1 to 200 characters): a retried create with the same key and body returns the same study")),
    responses(
        (status = 202, description = "Accepted: the study and all its child jobs are stored", body = StudyAccepted,
            headers(("Location" = String, description = "/v1/studies/{id}"))),
        SubmitStudyProblems,
    ),
    security(("bearer" = []))
)]
pub async fn submit_study(
    State(studies): State<Studies>,
    Planner(caller): Planner,
    headers: HeaderMap,
    JsonBody(req): JsonBody<SubmitStudy>,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers, &caller)?;
    let a = studies.submit(&caller.name, key, req).await?;
    let r = a.record;
    Ok(accepted_at(
        StudyAccepted {
            id: r.id,
            points: r.points,
            total_jobs: r.total_jobs,
            status: a.status,
        },
        &format!("/v1/studies/{}", r.id),
    ))
}

/// One study and its progress.
#[utoipa::path(
    get, path = "/v1/studies/{id}", tag = "studies",
    params(("id" = String, Path, description = "Study id")),
    responses(
        (status = 200, description = "The study", body = Study),
        ReadStudyProblems,
    ),
    security(("bearer" = []))
)]
pub async fn get_study(
    State(studies): State<Studies>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Json<Study>, ApiError> {
    Ok(Json(studies.get(study_id(&id)?).await?))
}

/// List studies, newest first.
#[utoipa::path(
    get, path = "/v1/studies", tag = "studies",
    params(
        ("limit" = Option<u32>, Query, description = "Page size, 1 to 200 (default 50)", minimum = 1, maximum = 200),
        ("cursor" = Option<String>, Query, description = "`next_cursor` of the previous page"),
    ),
    responses(
        (status = 200, description = "A page of studies", body = StudyList),
        ListProblems,
    ),
    security(("bearer" = []))
)]
pub async fn list_studies(
    State(studies): State<Studies>,
    _caller: Caller,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Json<StudyList>, ApiError> {
    let (mut limit, mut before) = (50, None);
    for (k, v) in &q {
        match k.as_str() {
            "limit" => limit = page_size(v, MAX_PAGE)?,
            "cursor" => before = Some(cursor(v)?),
            other => return Err(invalid(other, "unknown query parameter")),
        }
    }
    let page = studies.list(before, limit).await?;
    Ok(Json(StudyList {
        items: page.items,
        next_cursor: page.next_cursor,
    }))
}

async fn results(studies: &Studies, raw: &str, csv: bool) -> Result<Response, ApiError> {
    let id = study_id(raw)?;
    let results = studies.results(id).await?;
    if csv {
        let mut resp = (StatusCode::OK, Studies::csv(&results)).into_response();
        resp.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/csv; charset=utf-8; header=present"),
        );
        if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"study-{id}.csv\"")) {
            resp.headers_mut().insert(header::CONTENT_DISPOSITION, v);
        }
        return Ok(resp);
    }
    Ok(Json(results).into_response())
}

/// The representation of the results: `json` (the default) or `csv`.
// Only for the spec: the handler reads the query itself (and names an unknown value or
// parameter in a 422).
#[derive(utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
#[allow(dead_code)]
pub enum ResultsFormat {
    /// The JSON table and Pareto front (the default).
    Json,
    /// The CSV table.
    Csv,
}

/// The results table of a study and its Pareto front (JSON, or CSV with `?format=csv`).
#[utoipa::path(
    get, path = "/v1/studies/{id}/results", tag = "studies",
    params(
        ("id" = String, Path, description = "Study id"),
        ("format" = inline(Option<ResultsFormat>), Query, description = "`json` (default) or `csv`"),
    ),
    responses(
        (status = 200, description = "One row per child job; rows of unfinished jobs have null numbers",
            content((StudyResults = "application/json"), (String = "text/csv"))),
        StudyResultsProblems,
    ),
    security(("bearer" = []))
)]
pub async fn study_results(
    State(studies): State<Studies>,
    _caller: Caller,
    Path(id): Path<String>,
    Query(q): Query<HashMap<String, String>>,
) -> Result<Response, ApiError> {
    let mut csv = false;
    for (k, v) in &q {
        match (k.as_str(), v.as_str()) {
            ("format", "json") => csv = false,
            ("format", "csv") => csv = true,
            ("format", other) => {
                return Err(invalid(
                    "format",
                    format!("expected json or csv (got {other:?})"),
                ))
            }
            (other, _) => return Err(invalid(other, "unknown query parameter")),
        }
    }
    results(&studies, &id, csv).await
}

/// The results table of a study as CSV (same as `results?format=csv`).
#[utoipa::path(
    get, path = "/v1/studies/{id}/results.csv", tag = "studies",
    params(("id" = String, Path, description = "Study id")),
    responses(
        (status = 200, description = "CSV with a header line", body = String, content_type = "text/csv"),
        ReadStudyProblems,
    ),
    security(("bearer" = []))
)]
pub async fn study_results_csv(
    State(studies): State<Studies>,
    _caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    results(&studies, &id, true).await
}

/// Cancel a study: its queued children are cancelled; running ones finish.
#[utoipa::path(
    post, path = "/v1/studies/{id}/cancel", tag = "studies",
    params(("id" = String, Path, description = "Study id")),
    responses(
        (status = 200, description = "The study, cancelled", body = Study),
        CancelStudyProblems,
    ),
    security(("bearer" = []))
)]
pub async fn cancel_study(
    State(studies): State<Studies>,
    Planner(caller): Planner,
    Path(id): Path<String>,
) -> Result<Json<Study>, ApiError> {
    Ok(Json(studies.cancel(study_id(&id)?, &caller.name).await?))
}

/// The OpenAPI paths of studies (merged into [`super::openapi::ApiDoc`]).
#[derive(OpenApi)]
#[openapi(
    paths(submit_study, list_studies, get_study, study_results, study_results_csv, cancel_study),
    components(schemas(StudyStatus, StudyRow)),
    tags((name = "studies", description = "Weight studies: one child job per weight point × strategy, results table, Pareto front"))
)]
pub struct StudiesDoc;
