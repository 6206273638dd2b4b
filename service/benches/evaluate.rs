//! The parts of `POST /v1/evaluate` that are not HTTP, on the load tool's request (the default
//! task, carriages held at 0): decoding and validating the request, the evaluation itself, and
//! writing the 237 kB plan as JSON. `examples/load.rs evaluate` measures the whole request; this
//! says which part of it is which. `cargo bench -p redres-service --bench evaluate`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use redres_api::EvaluateRequest;
use redres_model::Carriage;
use redres_service::domain::jobs::{evaluate, plan_json, validate_inputs};

fn request() -> String {
    let task = redres_model::robot::DEFAULT_TASK_JSON;
    format!(
        r#"{{"task": {task}, "carriage": {{"quintic": {{"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}}}}}}"#
    )
}

fn evaluate_path(c: &mut Criterion) {
    let text = request();
    let req: EvaluateRequest = serde_json::from_str(&text).unwrap();
    let inputs = validate_inputs(req.robot.clone(), &req.task, req.settings.clone(), None).unwrap();
    let carriage = Carriage::from_spec(&req.carriage, &inputs.task).unwrap();
    let plan =
        redres_model::evaluate(&inputs.robot, &inputs.task, &carriage, &inputs.settings).unwrap();
    let mut g = c.benchmark_group("evaluate_request");
    g.bench_function("decode_and_validate", |b| {
        b.iter(|| {
            let req: EvaluateRequest = serde_json::from_str(black_box(&text)).unwrap();
            black_box(validate_inputs(req.robot, &req.task, req.settings, None).unwrap())
        })
    });
    g.bench_function("plan", |b| {
        b.iter(|| {
            let carriage = Carriage::from_spec(&req.carriage, &inputs.task).unwrap();
            black_box(
                redres_model::evaluate(&inputs.robot, &inputs.task, &carriage, &inputs.settings)
                    .unwrap(),
            )
        })
    });
    g.bench_function("plan_json", |b| {
        b.iter(|| black_box(plan_json(black_box(&plan)).unwrap()))
    });
    // serde_json's own writer, which `plan_json` replaced: the same bytes (a test checks)
    g.bench_function("plan_json_serde", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(1024 * plan.t.len() + 4096);
            serde_json::to_writer(&mut out, black_box(&plan)).unwrap();
            black_box(out)
        })
    });
    g.bench_function("whole", |b| {
        b.iter(|| {
            let req: EvaluateRequest = serde_json::from_str(black_box(&text)).unwrap();
            let inputs = validate_inputs(req.robot, &req.task, req.settings, None).unwrap();
            black_box(evaluate(&inputs, &req.carriage).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, evaluate_path);
criterion_main!(benches);
