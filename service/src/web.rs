//! The review page, embedded in the binary.
//!
//! Why it exists: the page must work offline and ship with the service, so its three static
//! files (`service/web/`, written by the front-end engineer) are compiled in with
//! `include_str!` and served with their content types at `/ui/`.

use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Redirect, Response};

const INDEX_HTML: &str = include_str!("../web/index.html");
const APP_JS: &str = include_str!("../web/app.js");
const APP_CSS: &str = include_str!("../web/app.css");

fn file(body: &'static str, content_type: &'static str) -> Response {
    let mut r = body.into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    r.headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    r
}

/// `GET /` and `GET /ui`: to the page.
pub async fn to_ui() -> Redirect {
    Redirect::temporary("/ui/")
}

/// `GET /ui/`.
pub async fn index() -> Response {
    file(INDEX_HTML, "text/html; charset=utf-8")
}

/// `GET /ui/app.js`.
pub async fn app_js() -> Response {
    file(APP_JS, "text/javascript; charset=utf-8")
}

/// `GET /ui/app.css`.
pub async fn app_css() -> Response {
    file(APP_CSS, "text/css; charset=utf-8")
}
