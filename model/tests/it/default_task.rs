//! The default task (model/docs/MODEL.md §7, model/docs/PARAMETERS.md): the 3RRR crosses a parallel singularity; the
//! three redundant strategies return feasible plans; every plan, re-evaluated on its own ζ
//! samples, reproduces its own cost and currents.

#![allow(clippy::needless_range_loop)]

use crate::common;

use redres_model::carriage::{Carriage, CarriageSamples, CarriageSpec};
use redres_model::{evaluate, plan, Plan, Settings, SolveControl, Strategy, Task, ViolationKind};

fn run(strategy: Strategy) -> Plan {
    let robot = common::default_robot();
    let task = Task::default_task();
    plan(
        &robot,
        &task,
        strategy,
        &Settings::default(),
        &SolveControl::new(),
    )
    .unwrap()
}

fn reevaluate(p: &Plan) -> Plan {
    let robot = common::default_robot();
    let task = Task::default_task();
    let spec = CarriageSpec {
        quintic: None,
        samples: Some(CarriageSamples {
            zeta: p.zeta.clone(),
            zeta_dot: p.zeta_dot.clone(),
            zeta_ddot: p.zeta_ddot.clone(),
        }),
    };
    let c = Carriage::from_spec(&spec, &task).unwrap();
    evaluate(&robot, &task, &c, &Settings::default()).unwrap()
}

fn assert_continuous_angles(p: &Plan) {
    // θ and β are unwrapped along the task: no sample-to-sample jump near 2π
    for k in 1..p.t.len() {
        for i in 0..3 {
            let dt = (p.theta[k][i] - p.theta[k - 1][i]).abs();
            let db = (p.beta[k][i] - p.beta[k - 1][i]).abs();
            assert!(
                dt < 0.5 && db < 0.5,
                "angle jump at sample {k}, chain {i}: Δθ {dt}, Δβ {db}"
            );
            // and θ̇ agrees with the sampled θ (trapezoidal rule over one period)
            let mid = 0.5 * (p.theta_dot[k][i] + p.theta_dot[k - 1][i]) * p.sample_period;
            assert!(
                (p.theta[k][i] - p.theta[k - 1][i] - mid).abs() < 1e-3,
                "θ̇ inconsistent with θ at {k}"
            );
        }
    }
}

fn assert_reproduces(p: &Plan) {
    assert_continuous_angles(p);
    let e = reevaluate(p);
    assert_eq!(e.feasible, p.feasible);
    assert!(
        (e.cost - p.cost).abs() <= 1e-12 * p.cost.abs(),
        "cost {} vs re-evaluated {}",
        p.cost,
        e.cost
    );
    for k in 0..p.t.len() {
        for j in 0..6 {
            assert_eq!(e.current[k][j], p.current[k][j]);
            assert_eq!(e.current_rotor[k][j], p.current_rotor[k][j]);
        }
    }
    // and through JSON, as `redres evaluate` would see it
    let text = serde_json::to_string(p).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"));
    let back: Plan = serde_json::from_str(&text).unwrap();
    let e2 = reevaluate(&back);
    assert!((e2.cost - p.cost).abs() <= 1e-12 * p.cost.abs());
}

#[test]
fn non_redundant_crosses_a_parallel_singularity() {
    let p = run(Strategy::NonRedundant);
    assert!(!p.feasible);
    let v = p
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::ParallelSingularity)
        .expect("a parallel_singularity violation");
    let k = v.sample.unwrap();
    // det A really changes sign at that sample
    assert!(
        p.metrics.det_a[k - 1] * p.metrics.det_a[k] < 0.0,
        "det A {} -> {}",
        p.metrics.det_a[k - 1],
        p.metrics.det_a[k]
    );
    assert!(p.cost.is_infinite() && p.cost < 0.0);
    assert_eq!(p.torque[0].len(), 3);
    let text = serde_json::to_string(&p).unwrap();
    assert!(text.contains("\"cost\":null"));
    for v in &p.violations {
        eprintln!(
            "  {:?} sample {:?} chain {:?}: {}",
            v.kind, v.sample, v.chain, v.message
        );
    }
    eprintln!(
        "non_redundant: {} violations, first parallel singularity at sample {k}",
        p.violations.len()
    );
}

#[test]
fn direct_global_is_feasible_and_reproducible() {
    let p = run(Strategy::DirectGlobal);
    assert!(p.feasible, "violations: {:?}", p.violations);
    assert!(p.cost.is_finite());
    assert!(p.solver.evaluations > 100);
    assert!(p.solver.x.as_ref().unwrap().len() == 6);
    eprintln!(
        "direct_global: cost {:.6}, status {:?}, {} evals, max κ(A′) {:.3}, max currents {:?}, x {:?}",
        p.cost, p.solver.status, p.solver.evaluations, p.summary.max_cond_a, p.summary.max_current, p.solver.x
    );
    assert_reproduces(&p);
}

/// The best direct-global cost known on the default task (BENCHMARKS.md, issue 13): the global
/// phase and the gradient refinement must reach it from the default seed and from ten others.
#[test]
fn direct_global_reaches_the_best_known_cost_from_eleven_seeds() {
    let robot = common::default_robot();
    let task = Task::default_task();
    let best = -24.2325;
    let default_seed = Settings::default().direct_global.seed;
    let seeds: Vec<u64> = std::iter::once(default_seed)
        .chain((100..110).map(|s| s * 7919))
        .collect();
    for seed in seeds {
        let mut spec = redres_model::SettingsSpec::default();
        spec.direct_global.seed = seed;
        let settings = Settings::from_spec(spec).unwrap();
        let p = plan(
            &robot,
            &task,
            Strategy::DirectGlobal,
            &settings,
            &SolveControl::new(),
        )
        .unwrap();
        eprintln!(
            "seed {seed}: cost {:.6}, {} evaluations, {:?}",
            p.cost, p.solver.evaluations, p.solver.message
        );
        assert!(
            (p.cost - best).abs() <= 0.01,
            "seed {seed}: cost {} is not within 0.01 of {best}",
            p.cost
        );
    }
}

/// A warm start (a weight study's reuse of a neighbour's optimum, issue 13 item 6): started at
/// the default weights' optimum, the refinement alone finds it again with a fraction of the
/// evaluations; started at it under other weights, it finds a point at least as good as the cold
/// solve of those weights; a start outside the travel is clamped into it.
#[test]
fn direct_global_warm_start_reaches_the_cold_optimum() {
    use redres_model::strategies::direct_global_from;
    let robot = common::default_robot();
    let task = Task::default_task();
    let ctl = SolveControl::new();
    let cold = run(Strategy::DirectGlobal);
    let x: [f64; 6] = std::array::from_fn(|i| cold.solver.x.as_ref().unwrap()[i]);
    let again = direct_global_from(&robot, &task, &Settings::default(), &ctl, Some(&x)).unwrap();
    assert!(
        (again.cost - cold.cost).abs() <= 1e-9 * cold.cost.abs(),
        "warm {} vs cold {}",
        again.cost,
        cold.cost
    );
    assert!(again.solver.evaluations * 5 < cold.solver.evaluations);
    assert!(again
        .solver
        .message
        .as_deref()
        .unwrap()
        .starts_with("warm start"));
    // a neighbouring point of a study: other weights, started at the default weights' optimum
    let mut spec = redres_model::SettingsSpec::default();
    spec.weights.c1 *= 1.2;
    spec.weights.c2 *= 0.9;
    let other = Settings::from_spec(spec).unwrap();
    let other_cold = plan(&robot, &task, Strategy::DirectGlobal, &other, &ctl).unwrap();
    let other_warm = direct_global_from(&robot, &task, &other, &ctl, Some(&x)).unwrap();
    assert!(
        other_warm.cost >= other_cold.cost - 1e-6 * other_cold.cost.abs(),
        "warm {} vs cold {}",
        other_warm.cost,
        other_cold.cost
    );
    assert!(other_warm.feasible, "{:?}", other_warm.violations);
    // outside the travel: clamped into the box, still a feasible plan
    let far = [10.0, -10.0, 10.0, -10.0, 10.0, -10.0];
    let p = direct_global_from(&robot, &task, &Settings::default(), &ctl, Some(&far)).unwrap();
    let px = p.solver.x.unwrap();
    for i in 0..3 {
        let ch = &robot.chains[i];
        assert!(px[i] > ch.zeta_min && px[i] < ch.zeta_max, "{px:?}");
    }
}

#[test]
fn local_is_feasible_and_reproducible() {
    let p = run(Strategy::Local);
    assert!(p.feasible, "violations: {:?}", p.violations);
    eprintln!(
        "local: cost {:.6}, status {:?}, substeps {:?}, max κ(A′) {:.3}, max currents {:?}",
        p.cost, p.solver.status, p.solver.substeps, p.summary.max_cond_a, p.summary.max_current
    );
    assert_reproduces(&p);
}

#[test]
fn two_stage_is_feasible_and_reproducible() {
    let p = run(Strategy::TwoStage);
    assert!(p.feasible, "violations: {:?}", p.violations);
    let r = p.reference_zeta.as_ref().unwrap();
    assert_eq!(r.len(), p.t.len());
    // stage 2 keeps the start at the reference's start
    for i in 0..3 {
        assert!((p.zeta[0][i] - r[0][i]).abs() < 1e-12);
    }
    assert!(p.solver.stage1.is_some() && p.solver.stage2.is_some());
    eprintln!(
        "two_stage: cost {:.6}, status {:?}, stage2 {:?}, max κ(A′) {:.3}, max currents {:?}",
        p.cost, p.solver.status, p.solver.stage2, p.summary.max_cond_a, p.summary.max_current
    );
    assert_reproduces(&p);
}

/// Largest κ(A′) over the task for constant carriages (∞ where unreachable or det A changes sign).
fn max_cond_constant(robot: &redres_model::Robot, task: &Task, z: &[f64; 3]) -> f64 {
    let mut worst: f64 = 0.0;
    let mut sign = 0.0;
    for pose in &task.pose {
        let Ok(k) = redres_model::kinematics::position(robot, pose, z) else {
            return f64::INFINITY;
        };
        if sign * k.det_a < 0.0 {
            return f64::INFINITY;
        }
        sign = k.det_a;
        worst = worst.max(redres_model::metrics::cond_a_normalised(
            &k,
            robot.characteristic_length,
        ));
    }
    worst
}

#[test]
fn constant_carriages_exist_that_keep_conditioning_below_two() {
    // model/docs/PARAMETERS.md: "Constant carriage positions exist that keep κ(A′) below 2 over the whole
    // task", and with every carriage locked at 0 κ(A′) "reaches the hundreds" near the crossing.
    let robot = common::default_robot();
    let task = Task::default_task();
    let locked = max_cond_constant(&robot, &task, &[0.0; 3]);
    assert!(locked > 100.0, "3RRR max κ(A′) = {locked}");
    let mut best = ([0.0; 3], f64::INFINITY);
    let g = 11;
    for a in 0..g {
        for b in 0..g {
            for c in 0..g {
                let z = [
                    -0.24 + 0.48 * a as f64 / (g - 1) as f64,
                    -0.24 + 0.48 * b as f64 / (g - 1) as f64,
                    -0.24 + 0.48 * c as f64 / (g - 1) as f64,
                ];
                let v = max_cond_constant(&robot, &task, &z);
                if v < best.1 {
                    best = (z, v);
                }
            }
        }
    }
    let r = redres_model::strategies::optim::nelder_mead(
        |z| -max_cond_constant(&robot, &task, z),
        &best.0,
        None,
        &[0.02; 3],
        &[-0.2499; 3],
        &[0.2499; 3],
        1e-10,
        1e-7,
        4000,
        &SolveControl::new(),
    )
    .unwrap();
    eprintln!(
        "3RRR at ζ = 0: max κ(A′) = {locked:.1}; best constant ζ = {:?}: max κ(A′) = {:.4}",
        r.x, -r.f
    );
    assert!(
        -r.f < 2.0,
        "best constant carriages give max κ(A′) = {}",
        -r.f
    );
}
