//! A small driver for instruction-count profiling (`valgrind --tool=callgrind`) of the planning
//! core's hot paths, where wall-clock benchmarks are too noisy on a shared machine.
//!
//! `cargo build --release -p redres-model --example profile`, then
//! `valgrind --tool=callgrind target/release/examples/profile <what> [repeats]` with `<what>` one
//! of `cost` (allocation-free cost pass, 261 samples), `plan` (full evaluation → Plan),
//! `direct_global`, `local`, `two_stage` (the strategies on the default task), `ddp` (stage-2
//! box-DDP, the `ddp` bench's three 261-sample carriages, one solver).
//!
//! The evaluation and the local scheme take AVX paths on CPUs that have it; valgrind 3.19
//! cannot decode some of their instructions (SIGILL in `local`, `two_stage`). Count those on a
//! baseline build: `CARGO_TARGET_DIR=target/baseline RUSTFLAGS="--cfg redres_baseline" cargo
//! build --release -p redres-model --example profile`.

use std::hint::black_box;

use redres_model::eval::{Actuation, Evaluator};
use redres_model::{plan, Carriage, Robot, Settings, SolveControl, Strategy, Task};

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "cost".into());
    let repeats: usize = args.next().map(|s| s.parse().unwrap()).unwrap_or(1);
    let robot = Robot::default_prototype();
    let settings = Settings::default();
    let strategy = match what.as_str() {
        "direct_global" => Some(Strategy::DirectGlobal),
        "local" => Some(Strategy::Local),
        "two_stage" => Some(Strategy::TwoStage),
        "cost" | "plan" => None,
        "ddp" => return ddp(repeats),
        other => panic!("unknown target {other}"),
    };
    if let Some(s) = strategy {
        let task = Task::default_task();
        for _ in 0..repeats {
            let p = plan(&robot, &task, s, &settings, &SolveControl::new()).unwrap();
            println!(
                "{}: cost {:.12}, feasible {}, evaluations {}, substeps {:?}",
                s.as_str(),
                p.cost,
                p.feasible,
                p.solver.evaluations,
                p.solver.substeps
            );
        }
        return;
    }
    // the benchmark's 261-sample task and carriage (benches/model.rs)
    let text = r#"{"sample_period": 0.005, "waypoints": [{"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}]}"#;
    let task = Task::from_json(text).unwrap();
    let carriage = Carriage::quintic(&task, [0.05, -0.03, 0.01], [0.07, -0.02, 0.0]);
    let ev = Evaluator::new(&robot, Actuation::Redundant);
    let mut acc = 0.0;
    for _ in 0..repeats {
        if what == "plan" {
            acc += black_box(ev.plan(&task, &carriage, &settings, "evaluation")).cost;
        } else {
            acc += black_box(ev.cost(&task, &settings, 1, |k| {
                (
                    carriage.zeta[k],
                    carriage.zeta_dot[k],
                    carriage.zeta_ddot[k],
                )
            }));
        }
    }
    println!("{what}: mean cost {:.12}", acc / repeats as f64);
}

/// The `ddp` bench's problem (benches/ddp.rs): three carriages, 261 samples, a swing past both
/// bounds.
fn ddp(repeats: usize) {
    use redres_model::ddp::{BoxDdp, CarriageProblem, ProblemSpec};
    let n1 = 261;
    let refs: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..n1)
                .map(|k| {
                    let s = k as f64 / (n1 - 1) as f64;
                    let phase = i as f64 * 0.7;
                    0.05 + 0.9
                        * (std::f64::consts::PI * s).sin().powi(2)
                        * (1.0 - 2.0 * s)
                        * (1.0 + 0.2 * phase)
                        + 0.01 * (40.0 * s * 1.3 + phase).sin()
                })
                .collect()
        })
        .collect();
    let problems: Vec<CarriageProblem> = refs
        .iter()
        .map(|r| {
            CarriageProblem::new(ProblemSpec {
                reference: r,
                dt: 1.3 / 260.0,
                c_r: 1.0,
                c_a: 0.003,
                c_j: 1e-5,
                lower: -0.25,
                upper: 0.25,
            })
            .unwrap()
        })
        .collect();
    let settings = Settings::default();
    let ctl = SolveControl::new();
    let mut ddp = BoxDdp::new(n1);
    let mut acc = 0.0;
    for _ in 0..repeats {
        for p in &problems {
            let rep = black_box(ddp.solve(p, &settings.ddp, &ctl).unwrap());
            acc += rep.cost;
            if repeats == 1 {
                eprintln!("{rep:?}");
            }
        }
    }
    println!("ddp: {acc:.15e} {:.15e}", ddp.solution()[100]);
}
