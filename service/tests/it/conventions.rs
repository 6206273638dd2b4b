//! The HTTP conventions of issue 11, one test per convention: 400 for what is not JSON and 422
//! for JSON that does not fit (NaN, Infinity and 1e400 named by their field, a top-level array
//! said to be one), the plan as CSV by `Accept` (406 otherwise), its strong ETag and 304,
//! gzip and br compression; and the progress of a job: never backwards (through a cancel),
//! with an estimate of the time left, and a job stopped by its time limit keeping its best plan.
//!
//! Independent checks: the CSV is parsed back and compared number for number with the JSON
//! plan; compressed bodies are decoded with flate2 and brotli (not tower-http) and compared
//! byte for byte with the identity body; the time-limited plan is compared with
//! `POST /v1/evaluate` of the point it reports.

use std::io::Read;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use axum::Router;
use redres_service::server::app;
use redres_service::store::JobStore;
use serde_json::{json, Value};
use uuid::Uuid;

use crate::common::*;

fn post_raw(body: &str) -> Request<Body> {
    Request::builder()
        .method("POST")
        .uri("/v1/jobs")
        .header("authorization", format!("Bearer {PLANNER}"))
        .header("content-type", "application/json")
        .body(Body::from(body.to_string()))
        .unwrap()
}

fn get_with(uri: &str, headers: &[(&str, &str)]) -> Request<Body> {
    let mut b = Request::builder()
        .method("GET")
        .uri(uri)
        .header("authorization", format!("Bearer {READER}"));
    for (k, v) in headers {
        b = b.header(*k, *v);
    }
    b.body(Body::empty()).unwrap()
}

/// A submit body as text with `settings.weights.c1` written as `number` verbatim.
fn with_c1(number: &str) -> String {
    format!(
        "{{\"task\": {}, \"strategy\": \"local\", \"settings\": {{\"weights\": {{\"c1\": {number}}}}}}}",
        small_task()
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn not_json_is_400_and_json_that_does_not_fit_is_422_naming_the_field() {
    let app = app(state_with(config(0)).await);
    // a syntax error: 400, no field
    let p = send(&app, post_raw("{\"task\": {,}}"))
        .await
        .problem(400, "parse_error");
    assert!(p.get("field").is_none(), "{p}");
    // NaN and Infinity are not JSON (400), and the answer names where they were
    for (lit, shown) in [
        ("NaN", "NaN"),
        ("Infinity", "Infinity"),
        ("-Infinity", "-Infinity"),
    ] {
        let p = send(&app, post_raw(&with_c1(lit)))
            .await
            .problem(400, "parse_error");
        assert_eq!(p["field"], "settings.weights.c1", "{lit}: {p}");
        let d = p["detail"].as_str().unwrap();
        assert!(
            d.starts_with(&format!(
                "settings.weights.c1: {shown} is not a JSON number"
            )),
            "{d}"
        );
    }
    // 1e400 is valid JSON but no 64-bit float: 422 with the field
    for lit in ["1e400", "-1e400"] {
        let p = send(&app, post_raw(&with_c1(lit)))
            .await
            .problem(422, "invalid_field");
        assert_eq!(p["field"], "settings.weights.c1", "{lit}: {p}");
        assert!(
            p["detail"].as_str().unwrap().contains("out of the range"),
            "{p}"
        );
    }
    // the largest float is accepted as a number (and then validated as a weight: fine)
    let r = send(&app, post_raw(&with_c1("1.7976931348623157e308"))).await;
    assert_eq!(
        r.status,
        StatusCode::ACCEPTED,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    // a top-level array (or other non-object) says so
    for (body, kind) in [
        ("[1, 2]", "an array"),
        ("\"x\"", "a string"),
        ("3", "a number"),
        ("null", "null"),
    ] {
        let p = send(&app, post_raw(body))
            .await
            .problem(422, "invalid_field");
        let d = p["detail"].as_str().unwrap();
        assert!(
            d.contains(&format!("must be a JSON object, not {kind}")),
            "{body}: {d}"
        );
        assert!(p.get("field").is_none(), "{p}");
    }
    // out of range by the validator: 422 with the path, the value and the limit
    let mut b = job_body("direct_global");
    b["settings"] = json!({"direct_global": {"population": 7}});
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "settings.direct_global.population");
    assert!(
        p["detail"].as_str().unwrap().contains("[8, 10000] (got 7)"),
        "{p}"
    );
    // bad query parameters are 422 too
    call(&app, "GET", "/v1/jobs?limit=0", Some(READER), None)
        .await
        .problem(422, "invalid_field");
}

/// A job that succeeded with a real plan (the evaluation of the default task, the carriages at
/// their lock positions), put straight into the store: (id, canonical plan text, digest).
async fn finished_with_a_real_plan(
    app: &Router,
    store: &Arc<dyn JobStore>,
) -> (Uuid, String, String) {
    let lock: Vec<f64> = {
        let r: Value = serde_json::from_str(redres_model::robot::DEFAULT_ROBOT_JSON).unwrap();
        (0..3)
            .map(|i| r["chains"][i]["zeta_lock"].as_f64().unwrap())
            .collect()
    };
    let body =
        json!({"task": default_task(), "carriage": {"quintic": {"initial": lock, "final": lock}}});
    let r = call(app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body)).await;
    assert_eq!(r.status, StatusCode::OK);
    let plan = redres_api::canon::canonical_json(&r.json()).unwrap();
    let (id, sha) = finished_job_with_plan(store, plan.clone(), true).await;
    (id, plan, sha)
}

fn header<'a>(r: &'a Resp, name: &str) -> &'a str {
    r.headers
        .get(name)
        .map(|v| v.to_str().unwrap())
        .unwrap_or("")
}

/// The value of the JSON plan that CSV column `head` holds at sample k (None: JSON null).
fn json_value(plan: &Value, head: &str, k: usize) -> Option<f64> {
    let name = head.split(' ').next().unwrap();
    let v = |x: &Value| x.as_f64();
    let idx3 = |base: &str, rest: &str| -> Option<(usize, String)> {
        let s = rest.strip_prefix(base)?;
        let d = s.chars().next()?.to_digit(10)? as usize;
        Some((d - 1, s[1..].to_string()))
    };
    match name {
        "t" => return v(&plan["t"][k]),
        "sample" => return Some(k as f64),
        _ => {}
    }
    for (i, axis) in ["x", "y", "alpha"].iter().enumerate() {
        for (suffix, field) in [("", "pose"), ("_dot", "pose_dot"), ("_ddot", "pose_ddot")] {
            if name == format!("{axis}{suffix}") {
                return v(&plan[field][k][i]);
            }
        }
    }
    for base in ["theta", "zeta", "beta", "reference_zeta"] {
        if let Some((i, rest)) = idx3(base, name) {
            let field = format!("{base}{rest}");
            return v(&plan[field.as_str()][k][i]);
        }
    }
    for what in ["torque", "current_rotor", "current"] {
        if let Some(input) = name.strip_prefix(&format!("{what}_")) {
            if input.starts_with("rotor") {
                continue;
            }
            let j = if let Some(d) = input.strip_prefix("theta") {
                d.parse::<usize>().unwrap() - 1
            } else {
                input
                    .strip_prefix("zeta")
                    .unwrap()
                    .parse::<usize>()
                    .unwrap()
                    + 2
            };
            return v(&plan[what][k][j]);
        }
    }
    v(&plan["metrics"][name][k])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_plan_as_csv_is_the_json_plan_and_other_types_are_406() {
    let st = state_with(config(0)).await;
    let app = app(st.clone());
    let (id, plan_text, sha) = finished_with_a_real_plan(&app, &st.store).await;
    let plan: Value = serde_json::from_str(&plan_text).unwrap();
    let uri = format!("/v1/jobs/{id}/plan");
    // JSON by default and for */*
    for accept in [None, Some("*/*"), Some("application/json")] {
        let h: Vec<(&str, &str)> = accept.iter().map(|a| ("accept", *a)).collect();
        let r = send(&app, get_with(&uri, &h)).await;
        assert_eq!(r.status, StatusCode::OK);
        assert_eq!(r.body, plan_text.as_bytes(), "{accept:?}");
        assert!(r.content_type().starts_with("application/json"));
    }
    // CSV
    let r = send(&app, get_with(&uri, &[("accept", "text/csv")])).await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(
        r.content_type().starts_with("text/csv"),
        "{}",
        r.content_type()
    );
    assert_eq!(header(&r, "etag"), format!("\"{sha}-csv\""));
    let text = String::from_utf8(r.body.clone()).unwrap();
    let mut lines = text.lines();
    let heads: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(heads[0], "sample");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let n = plan["t"].as_array().unwrap().len();
    assert_eq!(rows.len(), n);
    let mut compared = 0;
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), heads.len(), "row {k}");
        for (head, cell) in heads.iter().zip(row) {
            let want = json_value(&plan, head, k);
            let got = if cell.is_empty() {
                None
            } else {
                Some(cell.parse::<f64>().unwrap())
            };
            assert_eq!(got, want, "{head} at sample {k}");
            compared += 1;
        }
    }
    assert!(
        heads.len() > 50 && compared == heads.len() * n,
        "{} columns",
        heads.len()
    );
    // quality decides; text/* reaches the CSV
    let r = send(
        &app,
        get_with(&uri, &[("accept", "application/json;q=0.2, text/*;q=0.8")]),
    )
    .await;
    assert!(r.content_type().starts_with("text/csv"));
    // nothing acceptable: 406, naming what is offered
    for accept in [
        "application/xml",
        "text/html",
        "application/json;q=0, text/csv;q=0",
    ] {
        let p = send(&app, get_with(&uri, &[("accept", accept)]))
            .await
            .problem(406, "not_acceptable");
        assert!(
            p["detail"]
                .as_str()
                .unwrap()
                .contains("application/json or text/csv"),
            "{p}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn if_none_match_on_the_plans_etag_gives_304_without_a_body() {
    let st = state_with(config(0)).await;
    let app = app(st.clone());
    let (id, _, sha) = finished_with_a_real_plan(&app, &st.store).await;
    let uri = format!("/v1/jobs/{id}/plan");
    let r = send(&app, get_with(&uri, &[])).await;
    let etag = header(&r, "etag").to_string();
    assert_eq!(
        etag,
        format!("\"{sha}\""),
        "a strong ETag: the plan's digest"
    );
    assert_eq!(sha, redres_api::canon::sha256_hex(&r.body));
    for inm in [
        etag.clone(),
        format!("W/{etag}"),
        format!("\"other\", {etag}"),
        "*".into(),
    ] {
        let r = send(&app, get_with(&uri, &[("if-none-match", &inm)])).await;
        assert_eq!(r.status, StatusCode::NOT_MODIFIED, "{inm}");
        assert!(r.body.is_empty(), "304 has no body");
        assert_eq!(header(&r, "etag"), etag);
    }
    let r = send(&app, get_with(&uri, &[("if-none-match", "\"0000\"")])).await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(!r.body.is_empty());
    // the CSV is another representation: its own tag
    let csv_tag = format!("\"{sha}-csv\"");
    let r = send(
        &app,
        get_with(&uri, &[("accept", "text/csv"), ("if-none-match", &etag)]),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "the JSON's tag does not validate the CSV"
    );
    let r = send(
        &app,
        get_with(&uri, &[("accept", "text/csv"), ("if-none-match", &csv_tag)]),
    )
    .await;
    assert_eq!(r.status, StatusCode::NOT_MODIFIED);
    assert_eq!(header(&r, "etag"), csv_tag);
}

fn gunzip(b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(b)
        .read_to_end(&mut out)
        .unwrap();
    out
}

fn unbrotli(b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    brotli::Decompressor::new(b, 4096)
        .read_to_end(&mut out)
        .unwrap();
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_are_compressed_with_gzip_or_br_when_asked() {
    let st = state_with(config(0)).await;
    let app = app(st.clone());
    let (id, plan_text, sha) = finished_with_a_real_plan(&app, &st.store).await;
    let uri = format!("/v1/jobs/{id}/plan");
    let identity = send(&app, get_with(&uri, &[])).await;
    assert_eq!(header(&identity, "content-encoding"), "");
    assert_eq!(identity.body, plan_text.as_bytes());
    for (coding, decode) in [("gzip", gunzip as fn(&[u8]) -> Vec<u8>), ("br", unbrotli)] {
        let r = send(&app, get_with(&uri, &[("accept-encoding", coding)])).await;
        assert_eq!(r.status, StatusCode::OK);
        assert_eq!(header(&r, "content-encoding"), coding);
        assert!(
            r.body.len() * 2 < identity.body.len(),
            "{coding}: {} of {}",
            r.body.len(),
            identity.body.len()
        );
        assert_eq!(decode(&r.body), identity.body, "{coding}");
        let tag = header(&r, "etag").to_string();
        assert_eq!(tag, format!("\"{sha}-{coding}\""));
        assert!(header(&r, "vary")
            .to_ascii_lowercase()
            .contains("accept-encoding"));
        // the coded tag validates (304, no body) on a request for the same coding
        let r = send(
            &app,
            get_with(
                &uri,
                &[("accept-encoding", coding), ("if-none-match", &tag)],
            ),
        )
        .await;
        assert_eq!(r.status, StatusCode::NOT_MODIFIED, "{coding}");
        assert!(r.body.is_empty());
        // the CSV too
        let csv = send(&app, get_with(&uri, &[("accept", "text/csv")])).await;
        let r = send(
            &app,
            get_with(&uri, &[("accept", "text/csv"), ("accept-encoding", coding)]),
        )
        .await;
        assert_eq!(header(&r, "content-encoding"), coding);
        assert_eq!(decode(&r.body), csv.body);
    }
    // evaluate as well
    let body = json!({"task": default_task(), "carriage": {"quintic": {"initial": [0,0,0], "final": [0,0,0]}}});
    let plain = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body)).await;
    let req = Request::builder()
        .method("POST")
        .uri("/v1/evaluate")
        .header("authorization", format!("Bearer {PLANNER}"))
        .header("content-type", "application/json")
        .header("accept-encoding", "br;q=0.5, gzip")
        .body(Body::from(serde_json::to_vec(&body).unwrap()))
        .unwrap();
    let r = send(&app, req).await;
    assert_eq!(header(&r, "content-encoding"), "gzip", "quality decides");
    let a: Value = serde_json::from_slice(&gunzip(&r.body)).unwrap();
    let mut b = plain.json();
    // the wall time differs between the two evaluations
    b["solver"]["wall_time_s"] = a["solver"]["wall_time_s"].clone();
    assert_eq!(a, b);
}

/// A direct_global search of 100 000 full-task evaluations on the default task (minutes in a
/// debug build): 1 % of its budget, where the estimate of the time left starts, comes within
/// seconds, and it is cancelled or stopped by the time limit long before its end.
/// A direct_global search that runs for seconds on any machine: a large population keeps the
/// differential evolution from converging early (with 16 members it converged in 0.49 s on a
/// fast machine, inside a 0.5 s time limit meant to stop it).
fn long_search() -> Value {
    json!({"task": default_task(), "strategy": "direct_global",
        "settings": {"direct_global": {"max_evaluations": 100000, "population": 400,
            "generations": 10000000, "coarse_stride": 1}}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn progress_never_goes_backwards_through_a_cancel_and_carries_an_eta() {
    let st = state_with(config(1)).await;
    let app = app(st.clone());
    let a = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&long_search()),
    )
    .await
    .json();
    let id = a["id"].as_str().unwrap().to_string();
    let uri = format!("/v1/jobs/{id}");
    let mut seen: Vec<f64> = Vec::new();
    let mut eta = None;
    // watch it run until the estimate of the time left appears (1 % of the budget)
    for _ in 0..20_000 {
        let j = call(&app, "GET", &uri, Some(READER), None).await.json();
        seen.push(j["progress"].as_f64().unwrap());
        assert!(
            j.get("eta_s").is_some(),
            "eta_s is always present (null or a number): {j}"
        );
        if j["status"] == "running" {
            if let Some(e) = j["eta_s"].as_f64() {
                eta = Some(e);
                break;
            }
        } else {
            assert!(j["eta_s"].is_null(), "{j}");
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let eta = eta.expect("a running direct_global job gives an estimate of the time left");
    assert!(eta > 0.0, "{eta}");
    // the estimate is the linear extrapolation, capped by the time limit (300 s by default)
    assert!(eta <= 300.0, "{eta}");
    let c = call(&app, "POST", &format!("{uri}/cancel"), Some(PLANNER), None)
        .await
        .json();
    assert_eq!(c["status"], "cancelled");
    seen.push(c["progress"].as_f64().unwrap());
    for _ in 0..20 {
        let j = call(&app, "GET", &uri, Some(READER), None).await.json();
        assert_eq!(j["status"], "cancelled");
        assert!(j["eta_s"].is_null());
        seen.push(j["progress"].as_f64().unwrap());
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let max_running = seen.iter().copied().fold(0.0, f64::max);
    assert!(
        max_running >= 0.01,
        "the estimate appeared at 1 %: {max_running}"
    );
    for w in seen.windows(2) {
        assert!(
            w[1] >= w[0],
            "progress went back from {} to {}: {seen:?}",
            w[0],
            w[1]
        );
    }
    // the stored record kept the largest progress observed
    let stored = st.store.get(id.parse().unwrap()).await.unwrap().unwrap();
    assert_eq!(stored.progress, *seen.last().unwrap());
    assert!(stored.progress >= max_running);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_stopped_by_its_time_limit_keeps_its_best_plan_marked_not_converged() {
    let mut cfg = config(1);
    cfg.job_time_limit_s = 0.5;
    let st = state_with(cfg).await;
    let app = app(st.clone());
    let req = long_search();
    let a = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&req))
        .await
        .json();
    let id = a["id"].as_str().unwrap().to_string();
    let j = wait_terminal(&app, &id).await;
    assert_eq!(j["status"], "succeeded", "{j}");
    assert!(j.get("error").is_none(), "{j}");
    let plan = call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/plan"),
        Some(READER),
        None,
    )
    .await
    .json();
    assert_eq!(plan["solver"]["status"], "time_limit", "{}", plan["solver"]);
    assert_eq!(plan["t"].as_array().unwrap().len(), 261);
    assert_eq!(j["feasible"], plan["feasible"]);
    // the best point so far, fully evaluated: the evaluation of that point is the same plan
    let x: Vec<f64> = serde_json::from_value(plan["solver"]["x"].clone()).unwrap();
    let body = json!({"task": req["task"], "settings": req["settings"],
        "carriage": {"quintic": {"initial": &x[..3], "final": &x[3..]}}});
    let e = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body))
        .await
        .json();
    assert_eq!(e["cost"], plan["cost"]);
    assert_eq!(e["zeta"], plan["zeta"]);
    assert_eq!(e["feasible"], plan["feasible"]);
}
