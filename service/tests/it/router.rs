//! In-process router tests (`tower::ServiceExt::oneshot`): every endpoint, every denial, every
//! kind of bad input answered as problem+json, jobs, idempotency, pagination, approval and the
//! agent's lease. Tests that need real plans from the planning core are marked as such; the rest
//! use jobs put straight into the store.

use std::time::Duration;

use crate::common::*;
use axum::body::Body;
use axum::http::{Request, StatusCode};
use redres_service::server::app;
use serde_json::{json, Value};

/// Every protected call: (method, path, needed role, body).
fn protected(id: &str) -> Vec<(&'static str, String, &'static str, Option<Value>)> {
    vec![
        (
            "POST",
            "/v1/jobs".into(),
            "planner",
            Some(job_body("local")),
        ),
        ("GET", "/v1/jobs".into(), "reader", None),
        ("GET", format!("/v1/jobs/{id}"), "reader", None),
        ("GET", format!("/v1/jobs/{id}/plan"), "reader", None),
        ("GET", format!("/v1/jobs/{id}/request"), "reader", None),
        ("GET", "/v1/whoami".into(), "reader", None),
        ("POST", format!("/v1/jobs/{id}/cancel"), "planner", None),
        (
            "POST",
            format!("/v1/jobs/{id}/approval"),
            "approver",
            Some(json!({"rig": "rig-1"})),
        ),
        (
            "POST",
            "/v1/evaluate".into(),
            "planner",
            Some(
                json!({"task": small_task(), "carriage": {"quintic": {"initial": [0,0,0], "final": [0,0,0]}}}),
            ),
        ),
        (
            "POST",
            "/v1/identify".into(),
            "planner",
            Some(json!({"records": [{"samples": []}]})),
        ),
        ("GET", "/v1/robots/default".into(), "reader", None),
        (
            "POST",
            "/v1/agent/lease".into(),
            "agent",
            Some(json!({"rig": "rig-1"})),
        ),
        (
            "POST",
            format!("/v1/jobs/{id}/start"),
            "agent",
            Some(
                json!({"rig": "rig-1", "plan_sha256": "00", "execution_id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12"}),
            ),
        ),
        (
            "POST",
            format!("/v1/jobs/{id}/executions"),
            "agent",
            Some(json!({"rig": "rig-1", "plan_sha256": "00", "status": "completed"})),
        ),
        ("GET", format!("/v1/jobs/{id}/executions"), "reader", None),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_protected_call_needs_a_token() {
    let app = app(state_with(config(0)).await);
    let id = uuid::Uuid::now_v7().to_string();
    for (m, p, _, body) in protected(&id) {
        let r = call(&app, m, &p, None, body.as_ref()).await;
        r.problem(401, "unauthorized");
        assert!(r.headers.get("www-authenticate").is_some(), "{m} {p}");
        let r = call(&app, m, &p, Some("not-a-token"), body.as_ref()).await;
        r.problem(401, "unauthorized");
    }
    // a malformed Authorization header
    let req = Request::builder()
        .uri("/v1/jobs")
        .header("authorization", "Basic dXNlcjpwdw==")
        .body(Body::empty())
        .unwrap();
    send(&app, req).await.problem(401, "unauthorized");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_role_mismatch_is_forbidden() {
    let app = app(state_with(config(0)).await);
    let id = uuid::Uuid::now_v7().to_string();
    let role_tokens = [
        ("reader", READER),
        ("planner", PLANNER),
        ("approver", APPROVER),
        ("agent", AGENT),
    ];
    let mut denied = 0;
    for (m, p, need, body) in protected(&id) {
        for (role, tok) in role_tokens {
            let allowed = need == "reader" || need == role;
            let r = call(&app, m, &p, Some(tok), body.as_ref()).await;
            if allowed {
                assert!(
                    r.status != StatusCode::FORBIDDEN && r.status != StatusCode::UNAUTHORIZED,
                    "{role} on {m} {p}: {:?}",
                    r.status
                );
            } else {
                let pb = r.problem(403, "forbidden");
                assert!(pb["detail"].as_str().unwrap().contains(need), "{pb}");
                denied += 1;
            }
        }
        // admin may do everything
        let r = call(&app, m, &p, Some(ADMIN), body.as_ref()).await;
        assert!(
            r.status != StatusCode::FORBIDDEN && r.status != StatusCode::UNAUTHORIZED,
            "admin on {m} {p}"
        );
    }
    assert!(denied >= 15);
}

/// The role is checked before the body is read: a caller without the role learns nothing about
/// the body (no validation details, no media-type complaint), whatever it sent.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn role_is_checked_before_the_body() {
    let app = app(state_with(config(0)).await);
    let id = uuid::Uuid::now_v7().to_string();
    let bad_bodies = [
        json!({"strategy": "local"}),
        json!({"task": {"sample_period": -1}}),
        json!([1, 2]),
    ];
    for (m, p, need, body) in protected(&id) {
        if body.is_none() || need == "reader" {
            continue;
        }
        for (role, tok) in [("reader", READER), ("agent", AGENT), ("planner", PLANNER)] {
            if role == need {
                continue;
            }
            for b in &bad_bodies {
                let pb = call(&app, m, &p, Some(tok), Some(b))
                    .await
                    .problem(403, "forbidden");
                assert!(pb.get("field").is_none(), "{role} on {m} {p}: {pb}");
            }
            let req = Request::builder()
                .method(m)
                .uri(&p)
                .header("authorization", format!("Bearer {tok}"))
                .header("content-type", "text/plain")
                .body(Body::from("not json"))
                .unwrap();
            send(&app, req).await.problem(403, "forbidden");
        }
    }
}

/// A 413 names the configured limit, whether the body was refused by its `Content-Length`
/// (before any handler) or while it was read.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn payload_too_large_names_the_configured_limit() {
    let mut cfg = config(0);
    cfg.max_body_bytes = 4096;
    let app = app(state_with(cfg).await);
    let big = format!("{{\"pad\": \"{}\"}}", "x".repeat(5000));
    for with_length in [true, false] {
        let mut b = Request::builder()
            .method("POST")
            .uri("/v1/jobs")
            .header("authorization", format!("Bearer {PLANNER}"))
            .header("content-type", "application/json");
        if with_length {
            b = b.header("content-length", big.len());
        }
        let p = send(&app, b.body(Body::from(big.clone())).unwrap())
            .await
            .problem(413, "payload_too_large");
        let detail = p["detail"].as_str().unwrap();
        assert!(
            detail.contains("4096") && !detail.contains(" 0 bytes"),
            "content-length {with_length}: {p}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn planner_cannot_approve() {
    let st = state_with(config(0)).await;
    let (id, _) = fake_finished_job(&st.store, true).await;
    let app = app(st);
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/approval"),
        Some(PLANNER),
        Some(&json!({"rig": "rig-1"})),
    )
    .await
    .problem(403, "forbidden");
    let j = call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
        .await
        .json();
    assert!(j.get("approval").is_none(), "{j}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_bodies_are_problem_json_4xx() {
    let mut cfg = config(0);
    cfg.max_body_bytes = 64 * 1024;
    cfg.max_job_samples = 1001;
    let app = app(state_with(cfg).await);
    let post = |body: Body, ct: Option<&'static str>| {
        let mut b = Request::builder()
            .method("POST")
            .uri("/v1/jobs")
            .header("authorization", format!("Bearer {PLANNER}"));
        if let Some(ct) = ct {
            b = b.header("content-type", ct);
        }
        b.body(body).unwrap()
    };
    // malformed
    let r = send(
        &app,
        post(Body::from("{\"task\": "), Some("application/json")),
    )
    .await;
    r.problem(400, "parse_error");
    // not JSON content type / none
    send(&app, post(Body::from("{}"), Some("text/plain")))
        .await
        .problem(415, "unsupported_media_type");
    send(&app, post(Body::from("{}"), None))
        .await
        .problem(415, "unsupported_media_type");
    // unknown field, at the top and nested
    let mut b = job_body("local");
    b["priority"] = json!(1);
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "priority");
    let mut b = job_body("local");
    b["task"]["speed"] = json!(1);
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "task.speed");
    // wrong type
    let mut b = job_body("local");
    b["task"]["sample_period"] = json!("fast");
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "task.sample_period");
    // unknown strategy
    let p = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&job_body("sideways")),
    )
    .await
    .problem(422, "invalid_field");
    assert_eq!(p["field"], "strategy");
    // missing member
    let p = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&json!({"strategy": "local"})),
    )
    .await
    .problem(422, "invalid_field");
    assert!(p["detail"].as_str().unwrap().contains("task"), "{p}");
    // invalid value in the robot, with the member prefixed
    let mut robot: Value = serde_json::from_str(redres_model::robot::DEFAULT_ROBOT_JSON).unwrap();
    robot["chains"][1]["l2"] = json!(-0.1);
    let b = json!({"robot": robot, "task": small_task(), "strategy": "local"});
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "robot.chains[1].l2");
    assert_eq!(p["detail"], "robot.chains[1].l2: must be > 0 (got -0.1)");
    // invalid settings
    let b = json!({"task": small_task(), "strategy": "local", "settings": {"c_h": -1.0}});
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "settings.c_h");
    // invalid task value
    let mut b = job_body("local");
    b["task"]["sample_period"] = json!(-1.0);
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "task.sample_period");
    // too many samples
    let mut b = job_body("local");
    b["task"]["sample_period"] = json!(1e-5);
    let p = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&b))
        .await
        .problem(422, "invalid_field");
    assert!(
        p["detail"].as_str().unwrap().contains("at most 1001"),
        "{p}"
    );
    // body too large
    let big = format!("{{\"pad\": \"{}\"}}", "x".repeat(100 * 1024));
    send(&app, post(Body::from(big), Some("application/json")))
        .await
        .problem(413, "payload_too_large");
    // a body that is not an object
    call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&json!([1, 2])),
    )
    .await
    .problem(422, "invalid_field");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_routes_and_methods_are_problem_json() {
    let app = app(state_with(config(0)).await);
    call(&app, "GET", "/v2/nothing", Some(READER), None)
        .await
        .problem(404, "not_found");
    let r = call(&app, "DELETE", "/v1/jobs", Some(ADMIN), None).await;
    r.problem(405, "method_not_allowed");
    call(&app, "GET", "/v1/jobs/not-a-uuid", Some(READER), None)
        .await
        .problem(404, "not_found");
    let id = uuid::Uuid::now_v7();
    call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
        .await
        .problem(404, "not_found");
    call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/plan"),
        Some(READER),
        None,
    )
    .await
    .problem(404, "not_found");
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/cancel"),
        Some(PLANNER),
        None,
    )
    .await
    .problem(404, "not_found");
    call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/executions"),
        Some(READER),
        None,
    )
    .await
    .problem(404, "not_found");
    call(&app, "GET", "/v1/jobs?limit=0", Some(READER), None)
        .await
        .problem(422, "invalid_field");
    call(&app, "GET", "/v1/jobs?status=done", Some(READER), None)
        .await
        .problem(422, "invalid_field");
    call(&app, "GET", "/v1/jobs?cursor=zzz", Some(READER), None)
        .await
        .problem(422, "invalid_field");
    call(&app, "GET", "/v1/jobs?colour=red", Some(READER), None)
        .await
        .problem(422, "invalid_field");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn submit_queues_and_lists_with_cursor_pagination() {
    // no workers: jobs stay queued
    let app = app(state_with(config(0)).await);
    let mut ids = Vec::new();
    for _ in 0..5 {
        let r = call(
            &app,
            "POST",
            "/v1/jobs",
            Some(PLANNER),
            Some(&job_body("local")),
        )
        .await;
        assert_eq!(r.status, StatusCode::ACCEPTED);
        let a = r.json();
        assert_eq!(a["status"], "queued");
        let id = a["id"].as_str().unwrap().to_string();
        assert_eq!(r.headers["location"], format!("/v1/jobs/{id}"));
        ids.push(id);
    }
    let j = call(
        &app,
        "GET",
        &format!("/v1/jobs/{}", ids[0]),
        Some(READER),
        None,
    )
    .await
    .json();
    assert_eq!(j["status"], "queued");
    assert_eq!(j["progress"], 0.0);
    assert!(j["created_at"].is_string());
    assert!(j.get("started_at").is_none());
    // the plan does not exist yet
    call(
        &app,
        "GET",
        &format!("/v1/jobs/{}/plan", ids[0]),
        Some(READER),
        None,
    )
    .await
    .problem(409, "conflict");
    // pages of 2, newest first
    let mut seen = Vec::new();
    let mut uri = "/v1/jobs?limit=2".to_string();
    loop {
        let page = call(&app, "GET", &uri, Some(READER), None).await.json();
        let items = page["items"].as_array().unwrap();
        assert!(items.len() <= 2);
        seen.extend(items.iter().map(|j| j["id"].as_str().unwrap().to_string()));
        match page["next_cursor"].as_str() {
            Some(c) => uri = format!("/v1/jobs?limit=2&cursor={c}"),
            None => break,
        }
    }
    let mut newest_first = ids.clone();
    newest_first.reverse();
    assert_eq!(seen, newest_first);
    // status filter
    let page = call(&app, "GET", "/v1/jobs?status=succeeded", Some(READER), None)
        .await
        .json();
    assert_eq!(page["items"].as_array().unwrap().len(), 0);
    let page = call(
        &app,
        "GET",
        "/v1/jobs?status=queued&limit=200",
        Some(READER),
        None,
    )
    .await
    .json();
    assert_eq!(page["items"].as_array().unwrap().len(), 5);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_a_queued_job_frees_its_place() {
    let mut cfg = config(0);
    cfg.queue_capacity = 1;
    let st = state_with(cfg).await;
    let app = app(st.clone());
    let a = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&job_body("local")),
    )
    .await
    .json();
    let id = a["id"].as_str().unwrap();
    let r = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&job_body("local")),
    )
    .await;
    r.problem(429, "queue_full");
    assert!(r.headers.get("retry-after").is_some());
    let j = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/cancel"),
        Some(PLANNER),
        None,
    )
    .await
    .json();
    assert_eq!(j["status"], "cancelled");
    assert!(j["finished_at"].is_string());
    assert_eq!(j["error"]["code"], "cancelled");
    // cancelling again is harmless and changes nothing
    let j2 = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/cancel"),
        Some(PLANNER),
        None,
    )
    .await
    .json();
    assert_eq!(j2["status"], "cancelled");
    assert_eq!(st.pool.outstanding(), 0);
    let r = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&job_body("local")),
    )
    .await;
    assert_eq!(r.status, StatusCode::ACCEPTED);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_key_returns_the_same_job() {
    let mut cfg = config(0);
    cfg.queue_capacity = 1;
    let app = app(state_with(cfg).await);
    let submit = |key: &'static str, body: Value| {
        Request::builder()
            .method("POST")
            .uri("/v1/jobs")
            .header("authorization", format!("Bearer {PLANNER}"))
            .header("content-type", "application/json")
            .header("idempotency-key", key)
            .body(Body::from(serde_json::to_vec(&body).unwrap()))
            .unwrap()
    };
    let a = send(&app, submit("k-1", job_body("local"))).await;
    assert_eq!(a.status, StatusCode::ACCEPTED);
    // the retry is answered with the same job even though the queue is now full
    let b = send(&app, submit("k-1", job_body("local"))).await;
    assert_eq!(b.status, StatusCode::ACCEPTED);
    assert_eq!(a.json()["id"], b.json()["id"]);
    send(&app, submit("k-1", job_body("two_stage")))
        .await
        .problem(409, "conflict");
    let page = call(&app, "GET", "/v1/jobs", Some(READER), None)
        .await
        .json();
    assert_eq!(page["items"].as_array().unwrap().len(), 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn approval_records_who_when_rig_and_digest_and_is_immutable() {
    let st = state_with(config(0)).await;
    let (id, sha) = fake_finished_job(&st.store, true).await;
    let (bad, _) = fake_finished_job(&st.store, false).await;
    let app = app(st);
    // the plan is served as stored, and its digest is the approval's
    let r = call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/plan"),
        Some(READER),
        None,
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(redres_api::canon::sha256_hex(&r.body), sha);
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/approval"),
        Some(APPROVER),
        Some(&json!({"rig": "bad rig!"})),
    )
    .await
    .problem(422, "invalid_field");
    let r = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/approval"),
        Some(APPROVER),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    let a = r.json();
    assert_eq!(a["plan_sha256"], sha);
    assert_eq!(a["rig"], "rig-1");
    assert!(a["approved_by"].as_str().unwrap().starts_with("approver-"));
    assert!(a["approved_at"].is_string());
    let j = call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
        .await
        .json();
    assert_eq!(j["approval"], a);
    // immutable
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/approval"),
        Some(APPROVER),
        Some(&json!({"rig": "rig-2"})),
    )
    .await
    .problem(409, "conflict");
    // infeasible plans and unfinished jobs cannot be approved
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{bad}/approval"),
        Some(APPROVER),
        Some(&json!({"rig": "rig-1"})),
    )
    .await
    .problem(409, "conflict");
    let q = call(
        &app,
        "POST",
        "/v1/jobs",
        Some(PLANNER),
        Some(&job_body("local")),
    )
    .await
    .json();
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{}/approval", q["id"].as_str().unwrap()),
        Some(APPROVER),
        Some(&json!({"rig": "rig-1"})),
    )
    .await
    .problem(409, "conflict");
    // a finished job is not cancelled
    let j = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/cancel"),
        Some(PLANNER),
        None,
    )
    .await
    .json();
    assert_eq!(j["status"], "succeeded");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn agent_leases_executes_and_a_dead_agents_lease_expires() {
    let mut cfg = config(0);
    cfg.agent_lease_s = 0.3;
    let st = state_with(cfg).await;
    let (id, sha) = fake_finished_job(&st.store, true).await;
    let app = app(st);
    // nothing approved yet
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::NO_CONTENT);
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT),
        Some(&json!({"rig": "rig-1", "plan_sha256": sha, "status": "completed"})),
    )
    .await
    .problem(409, "conflict");
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/approval"),
        Some(APPROVER),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    // another rig gets nothing
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT),
        Some(&json!({"rig": "rig-2"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::NO_CONTENT);
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    let lease = r.json();
    assert_eq!(lease["job_id"], id.to_string());
    assert_eq!(lease["plan_sha256"], sha);
    assert_eq!(lease["approval"]["rig"], "rig-1");
    assert!(lease["lease_expires_at"].is_string());
    // held: a second agent gets nothing, and may not post
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT2),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::NO_CONTENT);
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(&json!({"rig": "rig-1", "plan_sha256": sha, "status": "running"})),
    )
    .await
    .problem(409, "conflict");
    // the first agent dies; after its lease expires the job is offered again
    tokio::time::sleep(Duration::from_millis(400)).await;
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT2),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.json()["job_id"], id.to_string());
    // mismatched digest or rig
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(&json!({"rig": "rig-1", "plan_sha256": "0000", "status": "completed"})),
    )
    .await
    .problem(409, "conflict");
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(&json!({"rig": "rig-2", "plan_sha256": sha, "status": "completed"})),
    )
    .await
    .problem(409, "conflict");
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(
            &json!({"rig": "rig-1", "plan_sha256": sha, "status": "completed",
            "samples": [{"input": 9, "t": [0.0]}]}),
        ),
    )
    .await
    .problem(422, "invalid_field");
    let rec = json!({"rig": "rig-1", "plan_sha256": sha, "status": "completed",
        "events": [{"t": 0.0, "kind": "started"}, {"t": 1.3, "kind": "finished"}],
        "samples": [{"input": 4, "t": [0.0, 0.005], "current": [0.1, 0.12]}]});
    let r = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(&rec),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::CREATED,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    let e = r.json();
    assert_eq!(e["job_id"], id.to_string());
    assert_eq!(e["samples"][0]["current"][1], 0.12);
    let list = call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/executions"),
        Some(READER),
        None,
    )
    .await
    .json();
    assert_eq!(list["items"].as_array().unwrap().len(), 1);
    assert_eq!(list["items"][0]["events"][1]["kind"], "finished");
    // executed: no longer leasable, no second final record
    let r = call(
        &app,
        "POST",
        "/v1/agent/lease",
        Some(AGENT),
        Some(&json!({"rig": "rig-1"})),
    )
    .await;
    assert_eq!(r.status, StatusCode::NO_CONTENT);
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT2),
        Some(&rec),
    )
    .await
    .problem(409, "conflict");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn operations_endpoints_need_no_token() {
    let app = app(state_with(config(1)).await);
    let r = call(&app, "GET", "/healthz", None, None).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.json()["status"], "ok");
    let r = call(&app, "GET", "/readyz", None, None).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    call(&app, "GET", "/v1/robots/default", Some(READER), None).await;
    let r = call(&app, "GET", "/metrics", None, None).await;
    assert_eq!(r.status, StatusCode::OK);
    let text = String::from_utf8(r.body).unwrap();
    for needle in [
        "redres_jobs{state=\"queued\"}",
        "redres_queue_depth 0",
        "redres_queue_capacity",
        "redres_workers_alive 1",
        "redres_http_responses_total{method=\"GET\",status=\"200\"}",
    ] {
        assert!(text.contains(needle), "missing {needle} in\n{text}");
    }
    let r = call(&app, "GET", "/openapi.json", None, None).await;
    assert_eq!(r.status, StatusCode::OK);
    assert_eq!(r.json()["openapi"], "3.1.0");
    let r = call(&app, "GET", "/docs/", None, None).await;
    assert_eq!(r.status, StatusCode::OK);
    assert!(
        String::from_utf8_lossy(&r.body).contains("swagger"),
        "docs page"
    );
    let r = call(&app, "GET", "/", None, None).await;
    assert!(r.status.is_redirection());
    assert_eq!(r.headers["location"], "/ui/");
    for (path, ct) in [
        ("/ui/", "text/html"),
        ("/ui/app.js", "text/javascript"),
        ("/ui/app.css", "text/css"),
    ] {
        let r = call(&app, "GET", path, None, None).await;
        assert_eq!(r.status, StatusCode::OK, "{path}");
        assert!(
            r.content_type().starts_with(ct),
            "{path}: {}",
            r.content_type()
        );
    }
    let robot = call(&app, "GET", "/v1/robots/default", Some(READER), None)
        .await
        .json();
    assert_eq!(robot["chains"].as_array().unwrap().len(), 3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_bounds_its_size() {
    let mut cfg = config(0);
    cfg.max_evaluate_samples = 50;
    let app = app(state_with(cfg).await);
    let body = json!({"task": default_task(), "carriage": {"quintic": {"initial": [0,0,0], "final": [0,0,0]}}});
    let p = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body))
        .await
        .problem(422, "invalid_field");
    assert!(p["detail"].as_str().unwrap().contains("at most 50"), "{p}");
    let body = json!({"task": small_task(), "carriage": {"samples": {"zeta": [[0,0,0]], "zeta_dot": [[0,0,0]], "zeta_ddot": [[0,0,0]]}}});
    let p = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "carriage.samples.zeta");
    let body = json!({"task": small_task(), "carriage": {"quintic": {"initial": [0,0,0], "final": [0,0,0]}, "x": 1}});
    let p = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body))
        .await
        .problem(422, "invalid_field");
    assert_eq!(p["field"], "carriage.x");
}

// ---- with the planning core ----

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn evaluate_answers_a_plan() {
    let app = app(state_with(config(0)).await);
    let body = json!({"task": default_task(), "carriage": {"quintic": {"initial": [0,0,0], "final": [0,0,0]}}});
    let r = call(&app, "POST", "/v1/evaluate", Some(PLANNER), Some(&body)).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    let p = r.json();
    assert_eq!(p["strategy"], "evaluation");
    assert_eq!(p["t"].as_array().unwrap().len(), 261);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_runs_to_a_plan_whose_digest_is_approved() {
    let st = state_with(config(1)).await;
    let app = app(st);
    let body = json!({"task": default_task(), "strategy": "two_stage"});
    let a = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&body))
        .await
        .json();
    let id = a["id"].as_str().unwrap().to_string();
    let j = wait_terminal(&app, &id).await;
    assert_eq!(j["status"], "succeeded", "{j}");
    assert_eq!(j["progress"], 1.0);
    assert!(j["started_at"].is_string() && j["finished_at"].is_string());
    assert!(
        j.get("study_id").is_none(),
        "a job of its own has no study: {j}"
    );
    let plan = call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/plan"),
        Some(READER),
        None,
    )
    .await;
    assert_eq!(plan.status, StatusCode::OK);
    let pv = plan.json();
    assert_eq!(pv["strategy"], "two_stage");
    // the served text is canonical: re-canonicalising it changes nothing
    assert_eq!(
        redres_api::canon::canonical_json(&pv).unwrap().as_bytes(),
        &plan.body[..]
    );
    if pv["feasible"] == true {
        let ap = call(
            &app,
            "POST",
            &format!("/v1/jobs/{id}/approval"),
            Some(APPROVER),
            Some(&json!({"rig": "rig-1"})),
        )
        .await
        .json();
        assert_eq!(ap["plan_sha256"], redres_api::canon::sha256_hex(&plan.body));
    }
}

// The time limit keeps the best plan: conventions.rs.

/// A deliberately huge search.
fn heavy_job() -> Value {
    json!({"task": {"sample_period": 0.0005, "waypoints": [
            {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}]},
        "strategy": "direct_global",
        "settings": {"direct_global": {"max_evaluations": 10000000, "population": 200, "generations": 100000, "coarse_stride": 1}}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_a_running_solve() {
    let st = state_with(config(1)).await;
    let app = app(st.clone());
    let heavy = heavy_job();
    let a = call(&app, "POST", "/v1/jobs", Some(PLANNER), Some(&heavy))
        .await
        .json();
    let id = a["id"].as_str().unwrap().to_string();
    for _ in 0..500 {
        let j = call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
            .await
            .json();
        if j["status"] == "running" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let j = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/cancel"),
        Some(PLANNER),
        None,
    )
    .await
    .json();
    assert_eq!(j["status"], "cancelled");
    // the worker notices the flag and becomes free
    for _ in 0..500 {
        if st.pool.running_local() == 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(st.pool.running_local(), 0);
    let j = call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
        .await
        .json();
    assert_eq!(j["status"], "cancelled");
}

/// Issue 23 over HTTP: a started execution spends the approval (never leased again); the start
/// is idempotent for the same id, refused for another; a record must name the started
/// execution, becomes the record with that id, and a retry answers 200 with it; the started
/// lease expiring without a record makes the service's "agent lost" record, which the agent's
/// own record then replaces; a new approval is possible once the run has its record.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_started_execution_spends_the_approval_and_has_one_record() {
    let mut cfg = config(0);
    cfg.agent_lease_s = 0.3;
    let st = state_with(cfg).await;
    let (id, sha) = fake_finished_job(&st.store, true).await;
    let app = app(st);
    let approve = |app: axum::Router| async move {
        call(
            &app,
            "POST",
            &format!("/v1/jobs/{id}/approval"),
            Some(APPROVER),
            Some(&json!({"rig": "rig-1"})),
        )
        .await
    };
    assert_eq!(approve(app.clone()).await.status, StatusCode::OK);
    let lease = |app: axum::Router| async move {
        call(
            &app,
            "POST",
            "/v1/agent/lease",
            Some(AGENT),
            Some(&json!({"rig": "rig-1"})),
        )
        .await
        .status
    };
    let start = |app: axum::Router, eid: &'static str| {
        let sha = sha.clone();
        async move {
            call(
                &app,
                "POST",
                &format!("/v1/jobs/{id}/start"),
                Some(AGENT),
                Some(&json!({"rig": "rig-1", "plan_sha256": sha, "execution_id": eid})),
            )
            .await
        }
    };
    const E1: &str = "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12";
    const E2: &str = "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a13";
    // Not leased: refused; bad body: 422 naming the field.
    start(app.clone(), E1).await.problem(409, "conflict");
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/start"),
        Some(AGENT),
        Some(&json!({"rig": "rig-1", "plan_sha256": sha, "execution_id": "nope"})),
    )
    .await
    .problem(422, "invalid_field");
    assert_eq!(lease(app.clone()).await, StatusCode::OK);
    let r = start(app.clone(), E1).await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    assert_eq!(r.json()["execution_id"], E1);
    assert_eq!(
        start(app.clone(), E1).await.status,
        StatusCode::OK,
        "a retry"
    );
    start(app.clone(), E2).await.problem(409, "conflict");
    assert_eq!(lease(app.clone()).await, StatusCode::NO_CONTENT, "spent");
    approve(app.clone()).await.problem(409, "conflict");
    let j = call(&app, "GET", &format!("/v1/jobs/{id}"), Some(READER), None)
        .await
        .json();
    assert_eq!(j["execution"]["execution_id"], E1);
    assert_eq!(j["execution"]["recorded"], false);
    // A record naming another execution: 409.
    call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT),
        Some(
            &json!({"rig": "rig-1", "plan_sha256": sha, "status": "completed", "execution_id": E2}),
        ),
    )
    .await
    .problem(409, "conflict");
    // The lease expires: the service records the execution failed ("agent lost").
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let recs = loop {
        let recs = call(
            &app,
            "GET",
            &format!("/v1/jobs/{id}/executions"),
            Some(READER),
            None,
        )
        .await
        .json();
        if !recs["items"].as_array().unwrap().is_empty() {
            break recs;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no 'agent lost' record in 30 s"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let items = recs["items"].as_array().unwrap();
    assert_eq!(items.len(), 1, "{recs}");
    assert_eq!(items[0]["id"], E1);
    assert_eq!(items[0]["recorded_by"], "service");
    assert_eq!(items[0]["status"], "failed");
    let msg = items[0]["events"][0]["message"].as_str().unwrap();
    assert!(
        msg.contains("agent lost during execution") && msg.contains("last contact"),
        "{msg}"
    );
    // The agent's own record replaces it (201), a retry answers 200 with the stored one.
    let mine = json!({"rig": "rig-1", "plan_sha256": sha, "status": "failed", "execution_id": E1,
        "events": [{"t": 0.0, "kind": "cause", "message": "agent stopped during execution"}]});
    let r = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT),
        Some(&mine),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::CREATED,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    let r = call(
        &app,
        "POST",
        &format!("/v1/jobs/{id}/executions"),
        Some(AGENT),
        Some(&mine),
    )
    .await;
    assert_eq!(r.status, StatusCode::OK);
    let recs = call(
        &app,
        "GET",
        &format!("/v1/jobs/{id}/executions"),
        Some(READER),
        None,
    )
    .await
    .json();
    let items = recs["items"].as_array().unwrap();
    assert_eq!(items.len(), 1, "one record per execution: {recs}");
    assert!(items[0]["recorded_by"]
        .as_str()
        .unwrap()
        .starts_with("agent-"));
    // A new run needs a new approval, possible now.
    assert_eq!(approve(app.clone()).await.status, StatusCode::OK);
    assert_eq!(lease(app.clone()).await, StatusCode::OK);
}
