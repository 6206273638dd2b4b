//! Limits as constraints (model/docs/MODEL.md §9), on cases of the random suite
//! (`redres_model::suite`) where 534ecc1's strategies returned infeasible plans although a
//! feasible one was within their reach, and over a bounded run of the suite:
//! - direct_global is feasible wherever the held carriages are (its quintic contains them);
//! - local is never worse than holding the carriages;
//! - two_stage never makes a feasible stage 1 infeasible: the stage-1 motion and the raw QP
//!   smoothing of it are computed here independently of the strategy;
//! - auto returns the best of the four by Deb's rules;
//! - a plan that violates carries each violation's margin.
//!
//! The failing-before figures (from `examples/suite.rs` on 534ecc1) are in each test's doc.

use redres_model::plan::ViolationKind;
use redres_model::strategies::local_reference;
use redres_model::{
    evaluate, plan, suite, Carriage, Plan, Robot, Settings, SolveControl, Strategy, Task,
};

fn run(robot: &Robot, task: &Task, s: Strategy) -> Plan {
    plan(robot, task, s, &Settings::default(), &SolveControl::new()).unwrap()
}

/// The six-input machine with the carriages held at ζ_lock.
fn held(robot: &Robot, task: &Task) -> Plan {
    let lock = [0, 1, 2].map(|i| robot.chains[i].zeta_lock);
    evaluate(
        robot,
        task,
        &Carriage::constant(task.len(), lock),
        &Settings::default(),
    )
    .unwrap()
}

fn describe(p: &Plan) -> String {
    p.violations
        .iter()
        .map(|v| v.message.clone())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Case 2: holding is feasible (peak 9.4 A of 10 A); 534ecc1's direct_global returned cost
/// −27.813 with θ₁ at 11.6 A of 10 A.
#[test]
fn direct_global_is_feasible_where_the_held_carriages_are() {
    let case = suite::case(2);
    let (robot, task) = (case.robot(), case.task());
    let h = held(&robot, &task);
    assert!(h.feasible, "{}", describe(&h));
    let p = run(&robot, &task, Strategy::DirectGlobal);
    assert!(p.feasible, "{}", describe(&p));
    assert!(p.cost >= h.cost, "{} < {}", p.cost, h.cost);
    for (j, i) in p.summary.max_current.iter().enumerate() {
        let limit = if j < 3 {
            robot.chains[j].revolute.current_peak
        } else {
            robot.chains[j - 3].prismatic.current_peak
        };
        assert!(*i <= limit, "input {} at {i} A of {limit} A", j + 1);
    }
}

/// Case 2 again: 534ecc1's local asked θ₂ for 20.0 A and θ₃ for 16.1 A of 10 A where holding
/// the carriages stays within every limit.
#[test]
fn local_never_exceeds_a_current_limit_the_held_carriages_keep() {
    for seed in [2, 9, 16] {
        let case = suite::case(seed);
        let (robot, task) = (case.robot(), case.task());
        let h = held(&robot, &task);
        assert!(h.feasible, "case {seed}: {}", describe(&h));
        let p = run(&robot, &task, Strategy::Local);
        assert!(p.feasible, "case {seed}: {}", describe(&p));
    }
}

/// Stage 2 at the settings' c_r, solved here from the stage-1 reference exactly as 534ecc1's
/// two_stage did (and as MODEL.md §6 states it), with no limit in view.
fn raw_stage2(robot: &Robot, task: &Task, reference: &[[f64; 3]]) -> Plan {
    let zeta = crate::common::raw_stage2_zeta(robot, task, reference);
    evaluate(
        robot,
        task,
        &Carriage::from_positions(zeta, task.dt),
        &Settings::default(),
    )
    .unwrap()
}

/// Case 120: stage 1 is feasible; the QP smoothing of it crosses a parallel singularity (det A
/// changes sign at t = 0.30 s). Case 33: the same smoothing asks θ₁ for 25.4 A of 10 A.
#[test]
fn two_stage_never_makes_a_feasible_stage_1_infeasible() {
    for (seed, broken) in [
        (120, ViolationKind::ParallelSingularity),
        (33, ViolationKind::CurrentPeak),
    ] {
        let case = suite::case(seed);
        let (robot, task) = (case.robot(), case.task());
        let settings = Settings::default();
        let stage1 =
            local_reference(&robot, &task, &settings, &SolveControl::new(), |_| {}).unwrap();
        let p1 = evaluate(
            &robot,
            &task,
            &Carriage::from_positions(stage1.zeta.clone(), task.dt),
            &settings,
        )
        .unwrap();
        assert!(p1.feasible, "case {seed} stage 1: {}", describe(&p1));
        let raw = raw_stage2(&robot, &task, &stage1.zeta);
        assert!(
            raw.violations.iter().any(|v| v.kind == broken),
            "case {seed}: the raw smoothing was meant to break {broken:?}: {}",
            describe(&raw)
        );
        let p = run(&robot, &task, Strategy::TwoStage);
        assert!(p.feasible, "case {seed}: {}", describe(&p));
        assert_eq!(p.reference_zeta.as_ref(), Some(&stage1.zeta));
        let note = p.solver.stage2.unwrap().message.unwrap();
        assert!(note.contains("breaks a limit"), "{note}");
    }
}

/// Where no limit binds, stage 2 is exactly the raw QP: the default task's plan is the raw
/// smoothing of its stage 1, bit for bit.
#[test]
fn two_stage_is_the_raw_qp_where_no_limit_binds() {
    let robot = Robot::default_prototype();
    let task = Task::default_task();
    let settings = Settings::default();
    let stage1 = local_reference(&robot, &task, &settings, &SolveControl::new(), |_| {}).unwrap();
    let raw = raw_stage2(&robot, &task, &stage1.zeta);
    assert!(raw.feasible);
    let p = run(&robot, &task, Strategy::TwoStage);
    assert_eq!(p.zeta, raw.zeta);
    assert_eq!(p.cost.to_bits(), raw.cost.to_bits());
}

/// A bounded run of the suite (the full table is `examples/suite.rs`): every guarantee of
/// MODEL.md §9 on every case, and auto is the best plan of the four.
#[test]
fn every_strategy_keeps_its_guarantees_over_the_suite() {
    let mut feasible_cases = 0;
    for seed in 100..112 {
        let case = suite::case(seed);
        let (robot, task) = (case.robot(), case.task());
        let h = held(&robot, &task);
        let plans: Vec<Plan> = Strategy::ALL
            .iter()
            .map(|s| run(&robot, &task, *s))
            .collect();
        let [_, dg, local, ts] = &plans[..] else {
            unreachable!()
        };
        if h.feasible {
            assert!(dg.feasible, "case {seed} direct_global: {}", describe(dg));
            assert!(local.feasible, "case {seed} local: {}", describe(local));
        }
        assert!(
            local.score().at_least(&h.score()),
            "case {seed}: local {:?} worse than holding {:?}",
            local.score(),
            h.score()
        );
        if local.feasible {
            assert!(ts.feasible, "case {seed} two_stage: {}", describe(ts));
        }
        let auto = run(&robot, &task, Strategy::Auto);
        for p in &plans {
            assert!(
                auto.score().at_least(&p.score()),
                "case {seed}: auto {:?} below {} {:?}",
                auto.score(),
                p.strategy,
                p.score()
            );
        }
        let cands = auto.solver.candidates.as_ref().unwrap();
        assert_eq!(cands.len(), 4);
        assert_eq!(cands.iter().filter(|c| c.chosen).count(), 1);
        let chosen = cands.iter().find(|c| c.chosen).unwrap();
        assert_eq!(chosen.strategy, auto.strategy);
        feasible_cases += auto.feasible as usize;
        for p in plans.iter().chain([&auto]) {
            // every violation of a current or the travel carries its margin
            for v in &p.violations {
                if matches!(
                    v.kind,
                    ViolationKind::CurrentPeak
                        | ViolationKind::CurrentContinuous
                        | ViolationKind::ZetaLimit
                ) {
                    let e = v.excess.expect("a margin");
                    assert!(
                        e >= 0.0 && (e - (v.value - v.limit).abs()).abs() < 1e-12,
                        "{v:?}"
                    );
                }
            }
            assert_eq!(p.feasible, p.violation_measure() == 0.0, "{}", p.strategy);
        }
    }
    assert!(feasible_cases >= 10, "{feasible_cases} of 12 feasible");
}

/// On the default task auto is direct_global's plan, bit for bit.
#[test]
fn auto_on_the_default_task_is_direct_global() {
    let robot = Robot::default_prototype();
    let task = Task::default_task();
    let dg = run(&robot, &task, Strategy::DirectGlobal);
    let auto = run(&robot, &task, Strategy::Auto);
    assert_eq!(auto.strategy, "direct_global");
    assert_eq!(auto.cost.to_bits(), dg.cost.to_bits());
    assert_eq!(auto.zeta, dg.zeta);
    assert!(auto
        .solver
        .message
        .as_deref()
        .unwrap()
        .starts_with("auto chose direct_global"));
}

/// Rate and acceleration limits (`velocity_max`, `acceleration_max` of each actuator) are
/// constraints like the currents: halve the carriages' rate limit below what the default task's
/// direct_global plan uses, and the plan moves them slower and stays feasible; an evaluation over
/// the limit reports it with its margin. Absent limits change nothing.
#[test]
fn rate_and_acceleration_limits_are_constraints() {
    let robot = Robot::default_prototype();
    let task = Task::default_task();
    let free = run(&robot, &task, Strategy::DirectGlobal);
    let fastest = free
        .zeta_dot
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        fastest > 0.01,
        "the default plan moves its carriages ({fastest} m/s)"
    );
    let mut spec = robot.spec().clone();
    for c in &mut spec.chains {
        c.prismatic_actuator.velocity_max = Some(0.5 * fastest);
        c.revolute_actuator.acceleration_max = Some(1e4);
    }
    let limited = Robot::from_spec(spec.clone()).unwrap();
    // the free plan's carriages, evaluated on the limited machine: over the rate limit
    let x = free.solver.x.clone().unwrap();
    let c = Carriage::quintic(&task, [x[0], x[1], x[2]], [x[3], x[4], x[5]]);
    let e = evaluate(&limited, &task, &c, &Settings::default()).unwrap();
    assert!(!e.feasible);
    let v = e
        .violations
        .iter()
        .find(|v| v.kind == ViolationKind::RateLimit)
        .expect("a rate violation");
    assert!((v.limit - 0.5 * fastest).abs() < 1e-15 && v.input.unwrap() >= 4);
    assert!((v.excess.unwrap() - (v.value - v.limit)).abs() < 1e-15);
    let p = run(&limited, &task, Strategy::DirectGlobal);
    assert!(p.feasible, "{}", describe(&p));
    let top = p
        .zeta_dot
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(top <= 0.5 * fastest, "{top} m/s over {}", 0.5 * fastest);
    assert!(p.cost <= free.cost);
    // local, a scheme without look-ahead, cannot brake for the end of the task at this rate
    // limit, and the held carriages cross a singularity here: it is only never worse than them
    let q = run(&limited, &task, Strategy::Local);
    assert!(q.score().at_least(&held(&limited, &task).score()));
    // the global ones honour it
    for s in [Strategy::TwoStage, Strategy::Auto] {
        let q = run(&limited, &task, s);
        assert!(q.feasible, "{s:?}: {}", describe(&q));
        let top = q
            .zeta_dot
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(top <= 0.5 * fastest, "{s:?}: {top} m/s");
    }
    // a limit must be a positive number, named by its field
    spec.chains[1].prismatic_actuator.velocity_max = Some(0.0);
    let err = Robot::from_spec(spec).unwrap_err().to_string();
    assert!(
        err.contains("chains[1].prismatic_actuator.velocity_max"),
        "{err}"
    );
}
