//! Extractors of the HTTP layer: the caller and its role, JSON bodies, ids in paths, the
//! idempotency key.
//!
//! Why it exists: every route authenticates the same way and reads its body the same way. The
//! caller extractors ([`Caller`], [`Planner`], [`Approver`], [`Agent`]) need only the token table
//! and read only the headers; a handler takes them before its body, so a caller without the role
//! gets 401/403 before anything else of the request is read or validated. [`JsonBody`] requires
//! `Content-Type: application/json`, bounds the size by the configuration and parses with field
//! paths; every rejection is an [`ApiError`] (problem+json), never plain text.

use std::sync::Arc;

use axum::extract::{FromRef, FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum::http::{header, HeaderMap};
use redres_api::IDEMPOTENCY_KEY;
use serde::de::DeserializeOwned;
use uuid::Uuid;

use super::problem::ApiError;
use crate::auth::{Caller, Role, Tokens};
use crate::config::Config;
use crate::json_path::{unknown_field_path, without_position};

/// Any authenticated caller (every role includes `reader`). Needs only the token table, and
/// reads only the headers: a handler that takes it before its body answers 401 without reading
/// the body.
impl<S> FromRequestParts<S> for Caller
where
    Arc<Tokens>: FromRef<S>,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Self::Rejection> {
        let h = parts
            .headers
            .get(axum::http::header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok());
        Ok(Arc::<Tokens>::from_ref(state).authenticate(h)?)
    }
}

macro_rules! role_extractor {
    ($(#[$doc:meta])* $name:ident, $role:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq, Eq)]
        pub struct $name(pub Caller);

        impl<S> FromRequestParts<S> for $name
        where
            Arc<Tokens>: FromRef<S>,
            S: Send + Sync,
        {
            type Rejection = ApiError;

            async fn from_request_parts(
                parts: &mut Parts,
                state: &S,
            ) -> Result<Self, Self::Rejection> {
                let caller = Caller::from_request_parts(parts, state).await?;
                caller.require($role)?;
                Ok($name(caller))
            }
        }
    };
}

role_extractor!(
    /// A caller whose role allows `planner` (submit, cancel, evaluate, studies): 401/403 before
    /// the body is read.
    Planner,
    Role::Planner
);
role_extractor!(
    /// A caller whose role allows `approver`: 401/403 before the body is read.
    Approver,
    Role::Approver
);
role_extractor!(
    /// A caller whose role allows `agent` (lease, executions): 401/403 before the body is read.
    Agent,
    Role::Agent
);

/// A JSON request body: `Content-Type: application/json` required, size bounded by the config,
/// parsed with field paths.
pub struct JsonBody<T>(pub T);

impl<S, T> FromRequest<S> for JsonBody<T>
where
    T: DeserializeOwned,
    Arc<Config>: FromRef<S>,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let ct = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .unwrap_or("");
        let mime = ct
            .split(';')
            .next()
            .unwrap_or("")
            .trim()
            .to_ascii_lowercase();
        if !(mime == "application/json"
            || (mime.starts_with("application/") && mime.ends_with("+json")))
        {
            return Err(ApiError::UnsupportedMediaType);
        }
        let limit = Arc::<Config>::from_ref(state).max_body_bytes;
        let bytes = axum::body::to_bytes(req.into_body(), limit)
            .await
            .map_err(|e| {
                // axum reports http-body-util's LengthLimitError ("length limit exceeded")
                let mut src: Option<&(dyn std::error::Error + 'static)> = Some(&e);
                while let Some(s) = src {
                    if s.to_string().contains("length limit exceeded") {
                        return ApiError::PayloadTooLarge(limit);
                    }
                    src = s.source();
                }
                ApiError::Parse {
                    field: String::new(),
                    detail: format!("cannot read the body: {e}"),
                }
            })?;
        Ok(JsonBody(parse_body(&bytes)?))
    }
}

/// Parse a JSON body into `T` with field paths. What is not JSON is `parse_error` (400): a
/// syntax error, a truncated body, and `NaN`/`Infinity`, which JSON does not have (RFC 8259 §6),
/// named by the field where the parser met them. Well-formed JSON that does not fit is
/// `invalid_field` (422) with the field's path: a wrong type, a missing or unknown field, a
/// number out of the range of a 64-bit float (`1e400`: valid JSON, but no `f64`), and a body
/// that is not an object where an object is expected.
///
/// Every request body of this API is an object. serde would also fill a struct from an array
/// (by position), so a well-formed body that is not an object is refused before it is read.
pub fn parse_body<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    if let Some(kind) = top_level_kind(bytes) {
        if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok() {
            return Err(ApiError::InvalidField {
                field: String::new(),
                detail: format!("the body must be a JSON object, not {kind}"),
            });
        }
    }
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let r: Result<T, _> = serde_path_to_error::deserialize(&mut *de);
    let e = match r {
        Ok(v) => {
            de.end().map_err(|e| ApiError::Parse {
                field: String::new(),
                detail: format!("malformed JSON: {e}"),
            })?;
            return Ok(v);
        }
        Err(e) => e,
    };
    let path = e.path().to_string();
    let path = if path == "." { String::new() } else { path };
    let inner = e.into_inner();
    let at = |field: &str, what: String| {
        if field.is_empty() {
            format!("the body: {what}")
        } else {
            format!("{field}: {what}")
        }
    };
    match inner.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
            let full = inner.to_string();
            // named by its field: no line and column (see `without_position`)
            let msg = without_position(&full).to_string();
            if msg.starts_with("number out of range") {
                return Err(ApiError::InvalidField {
                    detail: at(
                        &path,
                        format!(
                            "the number is out of the range of a 64-bit float (|x| <= {:e}) ({msg})",
                            f64::MAX
                        ),
                    ),
                    field: path,
                });
            }
            if let Some(token) = non_finite_token(bytes, inner.line(), inner.column()) {
                return Err(ApiError::Parse {
                    detail: at(
                        &path,
                        format!(
                            "{token} is not a JSON number (JSON has no NaN or Infinity); send a \
                             finite number ({msg})"
                        ),
                    ),
                    field: path,
                });
            }
            // no field to name: the position is the only pointer, in the bytes as received
            // (`curl --data @file` sends the file without its newlines; --data-binary keeps them)
            Err(ApiError::Parse {
                field: String::new(),
                detail: format!("malformed JSON: {full} of the body as received"),
            })
        }
        serde_json::error::Category::Io => Err(ApiError::Parse {
            field: String::new(),
            detail: format!("cannot read the body: {inner}"),
        }),
        serde_json::error::Category::Data => {
            let msg = without_position(&inner.to_string()).to_string();
            let field = unknown_field_path(&path, &msg).unwrap_or(path);
            Err(ApiError::InvalidField {
                detail: at(&field, msg),
                field,
            })
        }
    }
}

/// The non-finite literal (`NaN`, `Infinity`, `-Infinity`) at serde_json's error position
/// (1-based line and column), if that is what the parser stopped at.
fn non_finite_token(bytes: &[u8], line: usize, column: usize) -> Option<&'static str> {
    let start = bytes
        .split_inclusive(|&b| b == b'\n')
        .take(line.saturating_sub(1))
        .map(<[u8]>::len)
        .sum::<usize>();
    let text = bytes.get(start..)?;
    let in_word = |b: u8| b.is_ascii_alphabetic() || b == b'-' || b == b'+';
    // the column names the byte the parser stopped at (or the one after it): try both
    [column.saturating_sub(1), column.saturating_sub(2)]
        .into_iter()
        .find_map(|at| {
            let mut i = at.min(text.len());
            if !text.get(i).is_some_and(|b| in_word(*b)) {
                return None;
            }
            while i > 0 && in_word(text[i - 1]) {
                i -= 1;
            }
            let rest = &text[i..];
            let len = rest.iter().position(|b| !in_word(*b)).unwrap_or(rest.len());
            let word = std::str::from_utf8(&rest[..len]).ok()?;
            match word.to_ascii_lowercase().as_str() {
                "nan" | "-nan" | "+nan" => Some("NaN"),
                "infinity" | "+infinity" | "inf" | "+inf" => Some("Infinity"),
                "-infinity" | "-inf" => Some("-Infinity"),
                _ => None,
            }
        })
}

/// What a body is when it is not an object: `an array`, `a string`, `a number`, `a boolean`,
/// `null`, or `None` for an object (or nothing recognisable).
fn top_level_kind(bytes: &[u8]) -> Option<&'static str> {
    match bytes.iter().find(|b| !b.is_ascii_whitespace())? {
        b'[' => Some("an array"),
        b'"' => Some("a string"),
        b't' | b'f' => Some("a boolean"),
        b'n' => Some("null"),
        b'-' | b'0'..=b'9' => Some("a number"),
        _ => None,
    }
}

/// A representation a route offers, for [`negotiate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Offer {
    /// Its media type (`application/json`).
    pub media_type: &'static str,
}

/// Choose among `offers` (in the server's order of preference) by the `Accept` header (RFC 9110
/// §12.5.1): the offer with the highest quality, the most specific range deciding an offer's
/// quality; ties go to the earlier offer. No header, or an empty one, takes the first offer. No
/// acceptable offer is 406, naming what is offered.
pub fn negotiate(headers: &HeaderMap, offers: &[Offer]) -> Result<Offer, ApiError> {
    let Some(first) = offers.first().copied() else {
        return Err(ApiError::Internal("no representation offered".into()));
    };
    let accept: Vec<&str> = headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .filter(|r| !r.is_empty())
        .collect();
    if accept.is_empty() {
        return Ok(first);
    }
    // (media range, quality) pairs
    let ranges: Vec<(String, f64)> = accept
        .iter()
        .map(|r| {
            let mut parts = r.split(';');
            let range = parts.next().unwrap_or("").trim().to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q=").or(p.trim().strip_prefix("Q=")))
                .find_map(|q| q.trim().parse::<f64>().ok())
                .filter(|q| (0.0..=1.0).contains(q))
                .unwrap_or(1.0);
            (range, q)
        })
        .collect();
    let quality = |media: &str| -> f64 {
        let (ty, _) = media.split_once('/').unwrap_or((media, ""));
        // the most specific matching range decides: exact, then type/*, then */*
        let mut best: Option<(u8, f64)> = None;
        for (range, q) in &ranges {
            let specificity = if range == media {
                3
            } else if range.strip_suffix("/*") == Some(ty) {
                2
            } else if range == "*/*" || range == "*" {
                1
            } else {
                continue;
            };
            if best.is_none_or(|(s, _)| specificity > s) {
                best = Some((specificity, *q));
            }
        }
        best.map_or(0.0, |(_, q)| q)
    };
    let mut chosen: Option<(Offer, f64)> = None;
    for o in offers {
        let q = quality(o.media_type);
        if q > 0.0 && chosen.is_none_or(|(_, cq)| q > cq) {
            chosen = Some((*o, q));
        }
    }
    chosen.map(|(o, _)| o).ok_or_else(|| {
        let offered: Vec<&str> = offers.iter().map(|o| o.media_type).collect();
        ApiError::NotAcceptable(format!(
            "no representation matches Accept: {}; this resource is offered as {}",
            accept.join(", "),
            offered.join(" or ")
        ))
    })
}

/// The entity tag of `If-None-Match` that matches one of `current` (the representation's own
/// tags, quoted: `"<sha>"`, and its content-coded variants), by the weak comparison RFC 9110
/// §13.1.2 prescribes for this header: `Some(tag)` to answer 304 with, `None` to answer in full.
/// `*` matches any current representation.
pub fn if_none_match(headers: &HeaderMap, current: &[String]) -> Option<String> {
    let first = current.first()?;
    for v in headers.get_all(header::IF_NONE_MATCH) {
        let Ok(v) = v.to_str() else { continue };
        for tag in v.split(',').map(str::trim) {
            if tag == "*" {
                return Some(first.clone());
            }
            let opaque = tag.strip_prefix("W/").unwrap_or(tag);
            if let Some(c) = current.iter().find(|c| c.as_str() == opaque) {
                return Some(c.clone());
            }
        }
    }
    None
}

/// A job id from a path; an id that is not a UUID names no job (404).
pub fn job_id(raw: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(raw).map_err(|_| ApiError::NotFound(format!("no job {raw:?}")))
}

/// A study id from a path; an id that is not a UUID names no study (404).
pub fn study_id(raw: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(raw).map_err(|_| ApiError::NotFound(format!("no study {raw:?}")))
}

/// The idempotency key of a create request (`POST /v1/jobs`, `POST /v1/studies`), if the client
/// sent the `Idempotency-Key` header, scoped to the caller (`caller:key`) so two tokens cannot
/// collide. Bad input names the header: 1 to 200 visible ASCII characters.
pub fn idempotency_key(headers: &HeaderMap, caller: &Caller) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get(IDEMPOTENCY_KEY) else {
        return Ok(None);
    };
    let k = v.to_str().unwrap_or("");
    if k.is_empty() || k.len() > 200 {
        return Err(ApiError::InvalidField {
            field: "Idempotency-Key".into(),
            detail: "Idempotency-Key: must be 1 to 200 visible ASCII characters".into(),
        });
    }
    Ok(Some(format!("{}:{k}", caller.name)))
}

/// A page size from a query: an integer in `[1, max]`.
pub fn page_size(v: &str, max: u32) -> Result<u32, ApiError> {
    v.parse::<u32>()
        .ok()
        .filter(|n| (1..=max).contains(n))
        .ok_or_else(|| {
            invalid(
                "limit",
                format!("must be an integer in [1, {max}] (got {v:?})"),
            )
        })
}

/// A cursor from a query: an id of this API.
pub fn cursor(v: &str) -> Result<Uuid, ApiError> {
    Uuid::parse_str(v)
        .map_err(|_| invalid("cursor", format!("not a cursor of this API (got {v:?})")))
}

/// A bad query parameter.
pub fn invalid(field: &str, why: impl std::fmt::Display) -> ApiError {
    ApiError::InvalidField {
        field: field.into(),
        detail: format!("{field}: {why}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        a: Inner,
    }
    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        b: f64,
    }

    /// Issue 25: a 422 names the field, and no line or column: `curl --data @file` sends a
    /// pretty-printed file as one line, so a position would point into another text than the
    /// file. A syntax error (no field to name) keeps its position, said to be in the body as
    /// received.
    #[test]
    fn invalid_fields_carry_no_position_syntax_errors_say_where_in_the_body() {
        let pretty = "{\n  \"a\": {\n    \"b\": \"x\"\n  }\n}\n";
        for body in [pretty.to_string(), pretty.replace('\n', "")] {
            let e = parse_body::<Doc>(body.as_bytes()).unwrap_err();
            let p = e.problem();
            assert_eq!(p.field.as_deref(), Some("a.b"));
            let detail = p.detail.unwrap_or_default();
            assert!(
                !detail.contains("line") && !detail.contains("column"),
                "{detail}"
            );
            assert!(detail.starts_with("a.b: invalid type"), "{detail}");
        }
        let e = parse_body::<Doc>(b"{\n  \"a\": {\n    \"b\": 1,\n  }\n}").unwrap_err();
        let detail = e.problem().detail.unwrap_or_default();
        assert_eq!(e.code(), "parse_error");
        assert!(
            detail.contains("at line 4 column 3 of the body as received"),
            "{detail}"
        );
    }

    #[test]
    fn body_errors_are_classified() {
        let e = parse_body::<Doc>(b"{\"a\": {\"b\": 1, \"zz\": 2}}").unwrap_err();
        assert_eq!(e.code(), "invalid_field");
        assert_eq!(e.problem().field.as_deref(), Some("a.zz"));
        let e = parse_body::<Doc>(b"{\"a\": {\"b\": \"x\"}}").unwrap_err();
        assert_eq!(e.problem().field.as_deref(), Some("a.b"));
        let e = parse_body::<Doc>(b"{\"a\": ").unwrap_err();
        assert_eq!(e.code(), "parse_error");
        assert_eq!(e.status(), axum::http::StatusCode::BAD_REQUEST);
        let e = parse_body::<Doc>(b"[1]").unwrap_err();
        assert_eq!(e.code(), "invalid_field");
        assert_eq!(e.status(), axum::http::StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            e.to_string()
                .contains("must be a JSON object, not an array"),
            "{e}"
        );
    }

    fn accept(v: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ACCEPT, v.parse().unwrap());
        h
    }

    #[test]
    fn accept_is_negotiated_by_quality_and_specificity() {
        const JSON: Offer = Offer {
            media_type: "application/json",
        };
        const CSV: Offer = Offer {
            media_type: "text/csv",
        };
        let offers = [JSON, CSV];
        assert_eq!(negotiate(&HeaderMap::new(), &offers).unwrap(), JSON);
        for (h, want) in [
            ("*/*", JSON),
            ("application/json", JSON),
            ("text/csv", CSV),
            ("text/*", CSV),
            ("text/csv;q=0.9, application/json;q=0.5", CSV),
            ("application/json;q=0.5, text/csv;q=0.9", CSV),
            ("*/*;q=0.1, text/csv", CSV),
            ("text/csv, application/json", JSON),
            ("*/*, application/json;q=0", CSV),
            ("TEXT/CSV", CSV),
        ] {
            assert_eq!(negotiate(&accept(h), &offers).unwrap(), want, "{h}");
        }
        for h in [
            "application/xml",
            "text/csv;q=0, application/json;q=0",
            "image/*",
        ] {
            let e = negotiate(&accept(h), &offers).unwrap_err();
            assert_eq!(e.status(), axum::http::StatusCode::NOT_ACCEPTABLE, "{h}");
            assert!(
                e.to_string().contains("application/json or text/csv"),
                "{e}"
            );
        }
    }

    #[test]
    fn if_none_match_uses_the_weak_comparison() {
        let current = ["\"abc\"".to_string(), "\"abc-gzip\"".to_string()];
        let h = |v: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::IF_NONE_MATCH, v.parse().unwrap());
            h
        };
        assert_eq!(
            if_none_match(&h("\"abc\""), &current).as_deref(),
            Some("\"abc\"")
        );
        assert_eq!(
            if_none_match(&h("W/\"abc\""), &current).as_deref(),
            Some("\"abc\"")
        );
        assert_eq!(
            if_none_match(&h("\"x\", \"abc-gzip\""), &current).as_deref(),
            Some("\"abc-gzip\"")
        );
        assert_eq!(if_none_match(&h("*"), &current).as_deref(), Some("\"abc\""));
        assert_eq!(if_none_match(&h("\"abd\""), &current), None);
        assert_eq!(if_none_match(&HeaderMap::new(), &current), None);
    }

    #[test]
    fn non_finite_numbers_name_their_field() {
        for (body, token) in [
            ("{\"a\": {\"b\": NaN}}", "NaN"),
            ("{\"a\": {\"b\": Infinity}}", "Infinity"),
            ("{\"a\": {\"b\": -Infinity}}", "-Infinity"),
            ("{\"a\":\n  {\"b\":NaN }}", "NaN"),
        ] {
            let e = parse_body::<Doc>(body.as_bytes()).unwrap_err();
            assert_eq!(e.code(), "parse_error", "{body}");
            assert_eq!(e.problem().field.as_deref(), Some("a.b"), "{body}: {e}");
            assert!(
                e.to_string().starts_with(&format!("a.b: {token} is not")),
                "{e}"
            );
        }
        for body in ["{\"a\": {\"b\": 1e400}}", "{\"a\": {\"b\": -1e400}}"] {
            let e = parse_body::<Doc>(body.as_bytes()).unwrap_err();
            assert_eq!(e.code(), "invalid_field", "{body}");
            assert_eq!(e.status(), axum::http::StatusCode::UNPROCESSABLE_ENTITY);
            assert_eq!(e.problem().field.as_deref(), Some("a.b"), "{body}: {e}");
        }
        // a plain syntax error names no field
        let e = parse_body::<Doc>(b"{\"a\": {\"b\": 1,}}").unwrap_err();
        assert_eq!(e.code(), "parse_error");
        assert_eq!(e.problem().field, None);
    }
}
