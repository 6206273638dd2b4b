//! Identification of one 1.3 s, six-input record (the default task, 5 ms, 261 samples of the
//! "true" robot `suite::calibration_truth`: +20 % masses and friction): friction only, and with
//! the inertial base parameters (model/docs/MODEL.md §11).
//! `cargo bench -p redres-model --bench identify`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use redres_model::identify::{ideal_record, identify, IdentifyOptions, Recording};
use redres_model::{Carriage, Robot, Task};

fn truth() -> Robot {
    Robot::from_spec(redres_model::suite::calibration_truth(
        Robot::default_prototype().spec(),
    ))
    .unwrap()
}

/// The record of `robot` along the default task with moving carriages (exact, no noise: the
/// cost of a fit does not depend on the data's noise).
fn record(robot: &Robot) -> Recording {
    let task = Task::default_task();
    let car = Carriage::quintic(&task, [0.0; 3], [0.05, -0.05, 0.04]);
    ideal_record(robot, &task, &car, "default task").unwrap()
}

fn identification(c: &mut Criterion) {
    let nominal = Robot::default_prototype();
    let rec = record(&truth());
    let mut g = c.benchmark_group("identify");
    for (name, inertial) in [("friction_1.3s", false), ("inertial_1.3s", true)] {
        let opts = IdentifyOptions {
            inertial,
            ..IdentifyOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(identify(&nominal, std::slice::from_ref(&rec), &[], &opts).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, identification);
criterion_main!(benches);
