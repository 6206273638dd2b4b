//! Plans start and end at rest and ramp up from it (issue 10, model/docs/MODEL.md §6 revised), on the
//! default task and on an asymmetric robot's own task, for `two_stage` and `direct_global`:
//!
//! - at t₀ and t_N: ζ̇, ζ̈ (and θ̇, θ̈, since the task is at rest at its waypoints) vanish, and so
//!   does every motor current (mechanism + rotor part, what the drive supplies);
//! - no motor current changes by more than 0.3 A between consecutive samples, counting the rest
//!   before t₀ and after t_N (current 0 there): a drive at rest can follow the plan;
//! - `two_stage`'s stage 2 is the exact optimum of the revised §6 QP on its own stage-1 reference
//!   (the independent reference of `support/qp.rs`, gap ≤ 1e-8), and the default task's cost
//!   stays within 0.05 of the paper-cost optimum −24.5298.

#![allow(clippy::needless_range_loop)]

use crate::common;

use crate::support::qp;

use std::sync::OnceLock;

use redres_model::ddp::ProblemSpec;
use redres_model::{plan, Plan, Robot, Settings, SolveControl, Strategy, Task};

/// Ends at rest: |ζ̇|, |ζ̈|, |θ̇|, |θ̈| (m/s, m/s², rad/s, rad/s²) at most this.
const REST_TOL: f64 = 1e-9;
/// Ends at rest: |i| (A) at most this.
const CURRENT_TOL: f64 = 1e-6;
/// Largest change of any motor current between consecutive samples (A).
const CURRENT_STEP: f64 = 0.3;

/// The asymmetric robot of `common` made more so: every guide moved and turned differently, so
/// that no symmetry of the default prototype is left (link lengths, elbows, anchors, inertias
/// already differ per chain).
fn asymmetric_robot() -> Robot {
    let base = common::asymmetric_robot();
    let mut spec = base.spec().clone();
    spec.chains[0].guide_angle += 0.08;
    spec.chains[0].guide_center = [0.02, -0.31];
    spec.chains[1].guide_center = [0.25, 0.16];
    spec.chains[2].guide_angle -= 0.05;
    Robot::from_spec(spec).expect("valid asymmetric robot")
}

/// A pick-and-place task of its own for the asymmetric robot: three waypoints, rest at each.
fn asymmetric_task() -> Task {
    Task::from_json(
        r#"{"name": "asymmetric pick-and-place", "sample_period": 0.005,
            "waypoints": [{"t": 0.0, "pose": [0.05, 0.02, 0.05]},
                          {"t": 0.7, "pose": [0.09, -0.06, -0.04]},
                          {"t": 1.5, "pose": [0.03, -0.12, 0.08]}]}"#,
    )
    .expect("valid task")
}

struct Case {
    robot: Robot,
    task: Task,
    plan: Plan,
}

fn solve(robot: Robot, task: Task, strategy: Strategy) -> Case {
    let plan = plan(
        &robot,
        &task,
        strategy,
        &Settings::default(),
        &SolveControl::new(),
    )
    .expect("valid input");
    Case { robot, task, plan }
}

fn two_stage_default() -> &'static Case {
    static C: OnceLock<Case> = OnceLock::new();
    C.get_or_init(|| {
        solve(
            common::default_robot(),
            Task::default_task(),
            Strategy::TwoStage,
        )
    })
}

/// Total current (mechanism + rotor) of input j at sample k (A).
fn current(p: &Plan, k: usize, j: usize) -> f64 {
    p.current[k][j] + p.current_rotor[k][j]
}

/// Rest at both ends; returns the largest |value| found there (for the record).
fn check_at_rest(name: &str, c: &Case) -> f64 {
    let p = &c.plan;
    assert!(p.feasible, "{name}: infeasible: {:?}", p.violations);
    let n = p.t.len() - 1;
    let mut worst = 0.0f64;
    for k in [0, n] {
        for i in 0..3 {
            for (what, v) in [
                ("ζ̇", p.zeta_dot[k][i]),
                ("ζ̈", p.zeta_ddot[k][i]),
                ("θ̇", p.theta_dot[k][i]),
                ("θ̈", p.theta_ddot[k][i]),
            ] {
                worst = worst.max(v.abs());
                assert!(
                    v.abs() <= REST_TOL,
                    "{name}: {what}{} = {v:e} at sample {k}",
                    i + 1
                );
            }
        }
        for j in 0..p.current[k].len() {
            let i = current(p, k, j);
            assert!(
                i.abs() <= CURRENT_TOL,
                "{name}: current of input {} = {i} A at sample {k}",
                j + 1
            );
        }
    }
    worst
}

/// No current changes by more than `CURRENT_STEP` between samples, the rest before and after
/// included; returns the largest change and where (input, sample: the step into that sample,
/// N+1 = the step into the rest after).
fn check_current_steps(name: &str, c: &Case) -> (f64, usize, usize) {
    let p = &c.plan;
    let n1 = p.t.len();
    let mut worst = (0.0f64, 0, 0);
    for j in 0..p.current[0].len() {
        for k in 0..=n1 {
            let before = if k == 0 { 0.0 } else { current(p, k - 1, j) };
            let after = if k == n1 { 0.0 } else { current(p, k, j) };
            let step = (after - before).abs();
            if step > worst.0 {
                worst = (step, j + 1, k);
            }
        }
    }
    assert!(
        worst.0 <= CURRENT_STEP,
        "{name}: current of input {} changes by {:.3} A into sample {}",
        worst.1,
        worst.0,
        worst.2
    );
    worst
}

/// Stage 2 of a two-stage plan equals the exact QP optimum on its own stage-1 reference; returns
/// the largest gap max|ζ − ζ_qp| / max|ζ_qp| over the carriages.
fn check_stage2_is_the_qp(name: &str, c: &Case) -> f64 {
    let p = &c.plan;
    let s = Settings::default();
    let reference = p.reference_zeta.as_ref().expect("two_stage reports ζᴿ");
    let mut worst = 0.0f64;
    for i in 0..3 {
        let r: Vec<f64> = reference.iter().map(|z| z[i]).collect();
        let zeta: Vec<f64> = p.zeta.iter().map(|z| z[i]).collect();
        let ch = &c.robot.chains[i];
        let problem = ProblemSpec {
            reference: &r,
            dt: c.task.dt,
            c_r: s.c_r,
            c_a: s.c_a,
            c_j: s.c_j,
            // stage 2's box: the travel less 10⁻⁶ of it (a plan needs ζ strictly inside)
            lower: ch.zeta_min + 1e-6 * (ch.zeta_max - ch.zeta_min),
            upper: ch.zeta_max - 1e-6 * (ch.zeta_max - ch.zeta_min),
        };
        let (exact, _) = qp::qp_reference(&problem);
        let scale = exact.iter().fold(1e-3, |m: f64, z| m.max(z.abs()));
        let gap = zeta
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
        let k = qp::kkt(&problem, &zeta);
        assert!(
            gap <= 1e-8,
            "{name}: carriage {}: gap to the exact QP {gap:e} (stage 2: {:?})",
            i + 1,
            p.solver.stage2.as_ref().and_then(|s| s.message.as_deref())
        );
        assert!(k.worst() <= 1e-8, "{name}: carriage {}: KKT {k:?}", i + 1);
        worst = worst.max(gap);
    }
    worst
}

#[test]
fn two_stage_default_task_starts_and_ends_at_rest() {
    let c = two_stage_default();
    let rest = check_at_rest("two_stage default", c);
    let step = check_current_steps("two_stage default", c);
    let gap = check_stage2_is_the_qp("two_stage default", c);
    eprintln!(
        "two_stage default: cost {:.6}, max |rate| at the ends {rest:e}, largest current step \
         {:.3} A (input {}, into sample {}), stage-2 gap to the QP {gap:.1e}",
        c.plan.cost, step.0, step.1, step.2
    );
}

#[test]
fn two_stage_default_cost_stays_near_the_paper_cost_optimum() {
    let c = two_stage_default();
    assert!(
        (c.plan.cost - (-24.5298)).abs() <= 0.05,
        "cost {}",
        c.plan.cost
    );
}

#[test]
fn two_stage_asymmetric_task_starts_and_ends_at_rest() {
    let c = solve(asymmetric_robot(), asymmetric_task(), Strategy::TwoStage);
    let rest = check_at_rest("two_stage asymmetric", &c);
    let step = check_current_steps("two_stage asymmetric", &c);
    // Here the local integration breaks current limits the held carriages keep (MODEL.md §9),
    // and the QP smoothing of it presses on the travel (cost ≈ −208): two_stage holds the
    // carriages instead, and says so. The QP is still what stage 2 solves: checked on the
    // plan's own reference with the hold replaced by that QP's solution.
    let note = c
        .plan
        .solver
        .stage2
        .as_ref()
        .unwrap()
        .message
        .clone()
        .unwrap();
    assert!(note.contains("the held carriages rank better"), "{note}");
    let lock = [0, 1, 2].map(|i| c.robot.chains[i].zeta_lock);
    assert!(c.plan.zeta.iter().all(|z| *z == lock));
    let raw = Case {
        plan: {
            let mut p = c.plan.clone();
            let reference = p.reference_zeta.clone().unwrap();
            let zeta = common::raw_stage2_zeta(&c.robot, &c.task, &reference);
            p.zeta = zeta;
            p
        },
        robot: c.robot.clone(),
        task: c.task.clone(),
    };
    let gap = check_stage2_is_the_qp("two_stage asymmetric", &raw);
    eprintln!(
        "two_stage asymmetric: cost {:.6}, max |rate| at the ends {rest:e}, largest current step \
         {:.3} A (input {}, into sample {}), stage-2 gap to the QP {gap:.1e}",
        c.plan.cost, step.0, step.1, step.2
    );
}

#[test]
fn direct_global_default_task_starts_and_ends_at_rest() {
    let c = solve(
        common::default_robot(),
        Task::default_task(),
        Strategy::DirectGlobal,
    );
    let rest = check_at_rest("direct_global default", &c);
    let step = check_current_steps("direct_global default", &c);
    eprintln!(
        "direct_global default: cost {:.6}, max |rate| at the ends {rest:e}, largest current step \
         {:.3} A (input {}, into sample {})",
        c.plan.cost, step.0, step.1, step.2
    );
}

#[test]
fn direct_global_asymmetric_task_starts_and_ends_at_rest() {
    let c = solve(
        asymmetric_robot(),
        asymmetric_task(),
        Strategy::DirectGlobal,
    );
    let rest = check_at_rest("direct_global asymmetric", &c);
    let step = check_current_steps("direct_global asymmetric", &c);
    eprintln!(
        "direct_global asymmetric: cost {:.6}, max |rate| at the ends {rest:e}, largest current \
         step {:.3} A (input {}, into sample {})",
        c.plan.cost, step.0, step.1, step.2
    );
}

#[test]
fn the_asymmetric_robot_is_asymmetric() {
    // No two chains alike: guide angles relative to the 120° layout, guide radii, link lengths
    // and anchors all differ.
    let s = asymmetric_robot().spec().clone();
    for a in 0..3 {
        for b in a + 1..3 {
            let (ca, cb) = (&s.chains[a], &s.chains[b]);
            let ra = ca.guide_center[0].hypot(ca.guide_center[1]);
            let rb = cb.guide_center[0].hypot(cb.guide_center[1]);
            assert!((ra - rb).abs() > 1e-3, "guide radii {a} {b}");
            assert!((ca.l2 - cb.l2).abs() > 1e-3 || (ca.l3 - cb.l3).abs() > 1e-3);
            let pa = ca.platform_anchor[0].hypot(ca.platform_anchor[1]);
            let pb = cb.platform_anchor[0].hypot(cb.platform_anchor[1]);
            assert!((pa - pb).abs() > 1e-3, "anchor radii {a} {b}");
            let rel = |c: &redres_model::robot::ChainSpec, k: usize| {
                c.guide_angle - k as f64 * 2.0 * std::f64::consts::PI / 3.0
            };
            let tau = 2.0 * std::f64::consts::PI;
            let d = (rel(ca, a) - rel(cb, b)).rem_euclid(tau);
            assert!(d > 1e-3 && d < tau - 1e-3, "guide angles {a} {b}");
        }
    }
}
