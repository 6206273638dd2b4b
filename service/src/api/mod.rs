//! The HTTP layer: the router, its layers, and the handlers by resource.
//!
//! Why it exists: one [`app`] builds the router used by `redres serve` and by every test, so the
//! tests exercise exactly what runs. Handlers only translate between HTTP and the application
//! ([`crate::application::Jobs`], [`crate::application::Studies`]); this folder is the only
//! place where errors become problem+json ([`problem`]). Layers, outermost first:
//! 1. HTTP status counting (Prometheus), so even shed and timed-out requests are counted;
//! 2. a catch-all that turns any error answer that is not yet problem+json (a 404 of an unknown
//!    path, a 405, a 413 refused by its `Content-Length`) into one, naming the configured limit;
//! 3. request tracing;
//! 4. one GLOBAL in-flight limit with load shedding (`GlobalConcurrencyLimitLayer`, shared by all
//!    routes — not a limit per route): beyond it a request is answered 429 at once;
//! 5. a whole-request timeout;
//! 6. a body-size limit.

pub mod agent;
pub mod approval;
pub mod extract;
pub mod jobs;
pub mod openapi;
pub mod operations;
pub mod problem;
pub mod responses;
pub mod studies;

use std::sync::Arc;
use std::time::Duration;

use axum::error_handling::HandleErrorLayer;
use axum::extract::{Request, State};
use axum::http::{header, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{BoxError, Json, Router};
use redres_api::PROBLEM_JSON;
use tower::ServiceBuilder;
use tower_http::compression::CompressionLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::trace::TraceLayer;
use utoipa_swagger_ui::SwaggerUi;

pub use openapi::openapi_json;
pub use problem::ApiError;

use crate::config::Config;
use crate::metrics::Metrics;
use crate::state::AppState;
use crate::web;

/// `202 Accepted` with `body` as JSON and a `Location` header naming the created resource.
pub(crate) fn accepted_at(body: impl serde::Serialize, location: &str) -> Response {
    let mut resp = (StatusCode::ACCEPTED, Json(body)).into_response();
    if let Ok(v) = HeaderValue::from_str(location) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    resp
}

/// `200 OK` with a body that is JSON text already (a stored plan or request, an evaluation).
pub(crate) fn json_text(body: impl Into<axum::body::Body>) -> Response {
    let mut resp = (StatusCode::OK, body.into()).into_response();
    resp.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    resp
}

/// A tower layer's error (load shed, timeout) as the service's error, naming the configured
/// limit.
fn layer_error(err: BoxError, cfg: &Config) -> ApiError {
    if err.is::<tower::load_shed::error::Overloaded>() {
        ApiError::Overloaded
    } else if err.is::<tower::timeout::error::Elapsed>() {
        ApiError::Timeout(cfg.request_timeout_s)
    } else {
        ApiError::Internal(err.to_string())
    }
}

/// The error answer for a bare status produced below the handlers (unknown path, method, a body
/// over the limit refused by its `Content-Length`), naming the configured limit where there is
/// one.
fn problem_for(status: StatusCode, cfg: &Config) -> ApiError {
    match status {
        StatusCode::NOT_FOUND => ApiError::NotFound("no such resource".into()),
        StatusCode::METHOD_NOT_ALLOWED => ApiError::MethodNotAllowed,
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::PayloadTooLarge(cfg.max_body_bytes),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ApiError::UnsupportedMediaType,
        StatusCode::TOO_MANY_REQUESTS => ApiError::Overloaded,
        StatusCode::REQUEST_TIMEOUT => ApiError::Timeout(cfg.request_timeout_s),
        StatusCode::SERVICE_UNAVAILABLE => {
            ApiError::NotReady("the service cannot answer now; retry later".into())
        }
        StatusCode::NOT_ACCEPTABLE => {
            ApiError::NotAcceptable("no representation matches the Accept header".into())
        }
        s if s.is_client_error() => ApiError::Parse {
            field: String::new(),
            detail: format!("bad request ({})", s.canonical_reason().unwrap_or("error")),
        },
        _ => ApiError::Internal(format!("status {status}")),
    }
}

async fn problemize(State(cfg): State<Arc<Config>>, resp: Response) -> Response {
    let status = resp.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return resp;
    }
    let is_problem = resp
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if is_problem {
        return resp;
    }
    let mut out = problem_for(status, &cfg).into_response();
    *out.status_mut() = status;
    if let Some(allow) = resp.headers().get(header::ALLOW) {
        out.headers_mut().insert(header::ALLOW, allow.clone());
    }
    out
}

async fn count_status(State(metrics): State<Arc<Metrics>>, req: Request, next: Next) -> Response {
    let method = req.method().as_str().to_string();
    let resp = next.run(req).await;
    metrics.http(&method, resp.status().as_u16());
    resp
}

async fn fallback() -> ApiError {
    ApiError::NotFound("no such resource".into())
}

/// gzip and br on request (`Accept-Encoding`), at level 4 of both: brotli's own default (11) is
/// meant for static files and is far slower on a body made per request. tower-http's predicate
/// otherwise
/// (bodies of 32 bytes or less, images and event streams are left alone).
fn compression() -> CompressionLayer {
    CompressionLayer::new()
        .gzip(true)
        .br(true)
        .no_deflate()
        .no_zstd()
        .quality(tower_http::CompressionLevel::Precise(4))
}

/// The router of the whole service: API v1, operations, docs and the review page.
pub fn app(state: AppState) -> Router {
    let cfg = state.config.clone();
    let metrics = state.metrics.clone();
    let doc = Arc::new(openapi::openapi_json());
    let v1 = Router::new()
        .route("/v1/jobs", post(jobs::submit_job).get(jobs::list_jobs))
        .route("/v1/jobs/{id}", get(jobs::get_job))
        // plans (hundreds of kB of JSON) are compressed when the client asks (gzip, br); the
        // ETag then names the coding. Only these routes: nothing else is large, none streams.
        .route(
            "/v1/jobs/{id}/plan",
            get(jobs::get_plan)
                .layer(compression())
                .layer(middleware::map_response(jobs::etag_per_coding)),
        )
        .route("/v1/jobs/{id}/request", get(jobs::get_request))
        .route("/v1/whoami", get(operations::whoami))
        .route("/v1/jobs/{id}/cancel", post(jobs::cancel_job))
        .route("/v1/jobs/{id}/approval", post(approval::approve_job))
        .route(
            "/v1/jobs/{id}/executions",
            post(agent::post_execution).get(agent::list_executions),
        )
        .route(
            "/v1/evaluate",
            post(jobs::evaluate)
                .layer(compression())
                .layer(middleware::map_response(jobs::etag_per_coding)),
        )
        .route("/v1/identify", post(jobs::identify))
        .route("/v1/robots/default", get(jobs::default_robot))
        .route("/v1/agent/lease", post(agent::agent_lease))
        .route("/v1/jobs/{id}/start", post(agent::start_execution))
        .route(
            "/v1/studies",
            post(studies::submit_study).get(studies::list_studies),
        )
        .route("/v1/studies/{id}", get(studies::get_study))
        .route("/v1/studies/{id}/results", get(studies::study_results))
        .route(
            "/v1/studies/{id}/results.csv",
            get(studies::study_results_csv),
        )
        .route("/v1/studies/{id}/cancel", post(studies::cancel_study))
        .route("/healthz", get(operations::healthz))
        .route("/readyz", get(operations::readyz))
        .route("/metrics", get(operations::metrics))
        .with_state(state);
    let site = Router::new()
        .route("/openapi.json", get(openapi::openapi_handler))
        .with_state(doc)
        .route("/", get(web::to_ui))
        .route("/ui", get(web::to_ui))
        .route("/ui/", get(web::index))
        .route("/ui/index.html", get(web::index))
        .route("/ui/app.js", get(web::app_js))
        .route("/ui/app.css", get(web::app_css))
        .route("/ui/js/{name}", get(web::module))
        .merge(
            SwaggerUi::new("/docs")
                .config(utoipa_swagger_ui::Config::from("/openapi.json").try_it_out_enabled(true)),
        );
    let routes = v1
        .merge(site)
        .fallback(fallback)
        .method_not_allowed_fallback(|| async { ApiError::MethodNotAllowed });
    let layer_cfg = cfg.clone();
    let guarded = ServiceBuilder::new()
        .layer(HandleErrorLayer::new(move |err: BoxError| {
            let cfg = layer_cfg.clone();
            async move { layer_error(err, &cfg) }
        }))
        .load_shed()
        .layer(tower::limit::GlobalConcurrencyLimitLayer::new(
            cfg.max_in_flight,
        ))
        .timeout(Duration::from_secs_f64(cfg.request_timeout_s))
        .layer(RequestBodyLimitLayer::new(cfg.max_body_bytes))
        .service(routes);
    Router::new()
        .fallback_service(guarded)
        .layer(TraceLayer::new_for_http())
        .layer(middleware::map_response_with_state(cfg, problemize))
        .layer(middleware::from_fn_with_state(metrics, count_status))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layer_errors_name_the_configured_limits() {
        let cfg = Config {
            request_timeout_s: 2.5,
            max_body_bytes: 1234,
            ..Config::default()
        };
        let e = layer_error(Box::new(tower::timeout::error::Elapsed::new()), &cfg);
        assert_eq!(e.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert!(e.to_string().contains("2.5 s"), "{e}");
        let e = problem_for(StatusCode::PAYLOAD_TOO_LARGE, &cfg);
        assert!(e.to_string().contains("1234 bytes"), "{e}");
        let e = problem_for(StatusCode::REQUEST_TIMEOUT, &cfg);
        assert!(e.to_string().contains("2.5 s"), "{e}");
        for s in [StatusCode::SERVICE_UNAVAILABLE, StatusCode::GATEWAY_TIMEOUT] {
            let m = problem_for(s, &cfg).to_string();
            assert!(!m.contains(" 0 "), "{s}: {m}");
        }
    }
}
