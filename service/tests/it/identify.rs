//! `POST /v1/identify` in process: execution records (as `GET /v1/jobs/{id}/executions` returns
//! them) of a "true" robot with friction, fitted against the default robot; bad records are 422
//! naming the field as sent.

use crate::common::*;
use axum::http::StatusCode;
use redres_model::excitation::{excitation, ExcitationOptions};
use redres_model::identify::ideal_record;
use redres_model::{Robot, Settings, Task};
use redres_service::server::app;
use serde_json::{json, Value};

/// The default robot with friction on every actuator.
fn truth() -> Robot {
    let mut s = Robot::default_prototype().spec().clone();
    for ch in s.chains.iter_mut() {
        ch.revolute_actuator.coulomb = Some(0.3);
        ch.revolute_actuator.viscous = Some(0.05);
        ch.prismatic_actuator.coulomb = Some(0.4);
        ch.prismatic_actuator.viscous = Some(2.0);
    }
    Robot::from_spec(s).unwrap()
}

/// An execution record (the stored JSON shape) of `robot` along the prototype's excitation,
/// exact values every 5 ms.
fn record(robot: &Robot) -> Value {
    let nominal = Robot::default_prototype();
    let e = excitation(
        &nominal,
        &Settings::default(),
        [0.08, -0.08, 0.05],
        &ExcitationOptions::default(),
    )
    .unwrap();
    let task = Task::from_spec(&e.task).unwrap();
    let rec = ideal_record(robot, &task, &e.carriage, "synthetic").unwrap();
    json!({
        "id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12",
        "job_id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a13",
        "recorded_by": "agent",
        "recorded_at": "2026-12-25T12:00:00Z",
        "rig": "rig-1",
        "plan_sha256": "00",
        "status": "completed",
        "events": [],
        "samples": rec.channels.iter().map(|c| json!({
            "input": c.input, "t": c.t, "position": c.position, "current": c.current
        })).collect::<Vec<_>>(),
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn identify_fits_friction_to_stored_records_and_names_bad_fields() {
    let app = app(state_with(config(0)).await);
    let truth = truth();
    let rec = record(&truth);
    let r = call(
        &app,
        "POST",
        "/v1/identify",
        Some(PLANNER),
        Some(&json!({"records": [rec.clone()]})),
    )
    .await;
    assert_eq!(
        r.status,
        StatusCode::OK,
        "{}",
        String::from_utf8_lossy(&r.body)
    );
    let id = r.json();
    // friction only, from exact data of a robot whose inertia is the default's
    for (j, e) in id["estimates"].as_array().unwrap().iter().enumerate() {
        let want = if j % 2 == 0 {
            if j < 6 {
                0.3
            } else {
                0.4
            }
        } else if j < 6 {
            0.05
        } else {
            2.0
        };
        let got = e["estimate"].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 0.05 * want,
            "{}: {got} vs {want}",
            e["name"]
        );
    }
    assert!(id["condition_number"].as_f64().unwrap() > 1.0);
    assert_eq!(
        id["robot"]["chains"][0]["revolute_actuator"]["coulomb"]
            .as_f64()
            .map(|c| (c - 0.3).abs() < 0.015),
        Some(true)
    );
    let fit = &id["records"][0];
    assert_eq!(fit["fitted"], true);
    assert_eq!(fit["name"], "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12");
    // a record without currents: 422 naming the field as sent
    let mut bad = rec.clone();
    bad["samples"][1].as_object_mut().unwrap().remove("current");
    let r = call(
        &app,
        "POST",
        "/v1/identify",
        Some(PLANNER),
        Some(&json!({"records": [rec.clone()], "check": [bad]})),
    )
    .await;
    let p = r.problem(422, "invalid_field");
    assert_eq!(p["field"], "check[0].samples[input 2].current", "{p}");
    // too short a check record: the model's refusal, renumbered to the request's list
    let mut short = rec.clone();
    for s in short["samples"].as_array_mut().unwrap() {
        for key in ["t", "position", "current"] {
            s[key].as_array_mut().unwrap().truncate(50);
        }
    }
    let r = call(
        &app,
        "POST",
        "/v1/identify",
        Some(PLANNER),
        Some(&json!({"records": [rec], "check": [short]})),
    )
    .await;
    let p = r.problem(422, "invalid_field");
    assert!(p["field"].as_str().unwrap().starts_with("check[0]."), "{p}");
    assert!(p["detail"].as_str().unwrap().contains("too short"), "{p}");
}
