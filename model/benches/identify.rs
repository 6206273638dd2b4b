//! Identification of one 1.3 s, six-input record (the default task, 5 ms, 261 samples of a
//! "true" robot with +20 % masses and friction): friction only, and with the inertial base
//! parameters (model/docs/MODEL.md §11). `cargo bench -p redres-model --bench identify`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use redres_model::eval::{Actuation, Evaluator};
use redres_model::identify::{
    identify, predicted_currents, Channel, IdentifyOptions, MachineState, Recording,
};
use redres_model::{Carriage, Robot, Task};

fn truth() -> Robot {
    let mut s = Robot::default_prototype().spec().clone();
    for ch in s.chains.iter_mut() {
        ch.carriage.mass *= 1.2;
        ch.link1.mass *= 1.2;
        ch.link2.mass *= 1.2;
        ch.revolute_actuator.coulomb = Some(0.3);
        ch.revolute_actuator.viscous = Some(0.05);
        ch.prismatic_actuator.coulomb = Some(0.4);
        ch.prismatic_actuator.viscous = Some(2.0);
    }
    Robot::from_spec(s).unwrap()
}

/// The record of `robot` along the default task with moving carriages (exact, no noise: the
/// cost of a fit does not depend on the data's noise).
fn record(robot: &Robot) -> Recording {
    let task = Task::default_task();
    let car = Carriage::quintic(&task, [0.0; 3], [0.05, -0.05, 0.04]);
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut ch: Vec<Channel> = (1..=6)
        .map(|input| Channel {
            input,
            t: vec![],
            position: vec![],
            current: vec![],
        })
        .collect();
    for k in 0..task.len() {
        let s = ev
            .sample(
                &task.pose[k],
                &task.pose_dot[k],
                &task.pose_ddot[k],
                &car.zeta[k],
                &car.zeta_dot[k],
                &car.zeta_ddot[k],
            )
            .unwrap();
        let m = MachineState {
            pose: task.pose[k],
            pose_dot: task.pose_dot[k],
            pose_ddot: task.pose_ddot[k],
            zeta_ddot: car.zeta_ddot[k],
            sample: s,
        };
        let qd: [f64; 6] = std::array::from_fn(|j| {
            if j < 3 {
                s.rates.theta_dot[j]
            } else {
                car.zeta_dot[k][j - 3]
            }
        });
        let i = predicted_currents(robot, &m, &qd);
        for j in 0..6 {
            ch[j].t.push(task.time(k));
            ch[j].position.push(if j < 3 {
                s.kin.chains[j].theta
            } else {
                car.zeta[k][j - 3]
            });
            ch[j].current.push(i[j]);
        }
    }
    Recording {
        name: "default task".into(),
        channels: ch,
    }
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
