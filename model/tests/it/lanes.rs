//! The lane path of the cost pass (`redres_model::eval::lanes`, W samples an instruction)
//! against the scalar evaluation it replaces, to the bit: each lane's φ1..φ5, torques, det A,
//! sin(βᵢ − θᵢ) and κ(A′) against `Evaluator::sample`, and the cost against
//! `Evaluator::cost_scalar` over feasible and infeasible trajectories, strides and a task whose
//! length leaves a short last batch. Bit equality, not a tolerance: the lanes perform the scalar
//! operations in the scalar order, and where the scalar path branches the lane must hand the
//! sample back (a lane that claims an unreachable or singular sample fails here).

use crate::common::{asymmetric_robot, default_robot, Rng};
use redres_model::carriage::Carriage;
use redres_model::eval::lanes::{LaneIn, LaneOut, W};
use redres_model::eval::{Actuation, Evaluator, Sample};
use redres_model::{Robot, Settings, Task};

fn bits(x: f64) -> u64 {
    x.to_bits()
}

/// Random states over (and a little beyond) the workspace, W at a time: returns (lanes ok and
/// equal, lanes handed back, of which the scalar path refused).
fn check_lanes(robot: &Robot, seed: u64, batches: usize) -> (usize, usize, usize) {
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut rng = Rng(seed);
    let (mut ok, mut back, mut refused, mut full_ok) = (0, 0, 0, 0);
    for _ in 0..batches {
        let mut input = LaneIn::zeros();
        let mut states = Vec::new();
        for l in 0..W {
            let pose = [
                rng.range(-0.1, 0.3),
                rng.range(-0.3, 0.1),
                rng.range(-0.4, 0.4),
            ];
            let pd = [
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-2.0, 2.0),
            ];
            let pdd = [
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(-20.0, 20.0),
            ];
            let z = [
                rng.range(-0.27, 0.27),
                rng.range(-0.27, 0.27),
                rng.range(-0.27, 0.27),
            ];
            let zd = [
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
                rng.range(-0.5, 0.5),
            ];
            let zdd = [
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
            ];
            input.set(l, &pose, &pd, &pdd, &z, &zd, &zdd);
            states.push((pose, pd, pdd, z, zd, zdd));
        }
        let mut out = LaneOut::blank();
        ev.lanes(&input, &mut out);
        let mut full = LaneOut::blank();
        ev.lanes_full(&input, &mut full);
        for (l, (pose, pd, pdd, z, zd, zdd)) in states.iter().enumerate() {
            let scalar = ev.sample(pose, pd, pdd, z, zd, zdd);
            if full.ok[l] {
                assert!(out.ok[l], "a full lane is a cost lane");
                let s = scalar
                    .as_ref()
                    .expect("the scalar path evaluates a full lane");
                let mut from_lane = Sample::blank();
                ev.lane_sample(&full, l, zdd, &mut from_lane);
                same_sample(&from_lane, s);
                full_ok += 1;
            }
            if !out.ok[l] {
                back += 1;
                if scalar.is_err() {
                    refused += 1;
                }
                continue;
            }
            let s = scalar.unwrap_or_else(|e| {
                panic!("lane {l} claims a sample the scalar path refuses: {e:?}")
            });
            for m in 0..5 {
                assert_eq!(
                    bits(out.phi[m].0[l]),
                    bits(s.phi[m]),
                    "φ{} at {pose:?} {z:?}: {} vs {}",
                    m + 1,
                    out.phi[m].0[l],
                    s.phi[m]
                );
            }
            for j in 0..6 {
                assert_eq!(bits(out.torque[j].0[l]), bits(s.torque[j]), "τ{j}");
            }
            assert_eq!(bits(out.det_a.0[l]), bits(s.kin.det_a), "det A");
            assert_eq!(bits(out.cond_a.0[l]), bits(s.cond_a), "κ(A′)");
            for i in 0..3 {
                assert_eq!(
                    bits(out.sin_bt[i].0[l]),
                    bits(s.kin.chains[i].sin_bt),
                    "sin(β−θ) {i}"
                );
            }
            ok += 1;
        }
    }
    assert!(full_ok > ok * 9 / 10, "{full_ok} full lanes of {ok}");
    (ok, back, refused)
}

/// Every quantity of two samples equal to the bit, but the joint angles (the lanes leave
/// them NaN, as the scalar cost and plan paths do).
fn same_sample(a: &Sample, b: &Sample) {
    let eq = |x: f64, y: f64, what: &str| assert_eq!(bits(x), bits(y), "{what}: {x} vs {y}");
    for i in 0..3 {
        let (p, q) = (&a.kin.chains[i], &b.kin.chains[i]);
        for (u, v, what) in [
            (p.a, q.a, "A"),
            (p.b, q.b, "B"),
            (p.c, q.c, "C"),
            (p.rp, q.rp, "R(α)p"),
            (p.u_theta, q.u_theta, "u(θ)"),
            (p.u_beta, q.u_beta, "u(β)"),
        ] {
            eq(u.x, v.x, what);
            eq(u.y, v.y, what);
        }
        eq(p.d, q.d, "d");
        eq(p.sin_bt, q.sin_bt, "sin(β−θ)");
        eq(a.kin.b_theta[i], b.kin.b_theta[i], "b_θ");
        eq(a.kin.b_zeta[i], b.kin.b_zeta[i], "b_ζ");
        eq(a.rates.theta_dot[i], b.rates.theta_dot[i], "θ̇");
        eq(a.rates.beta_dot[i], b.rates.beta_dot[i], "β̇");
        eq(a.rates.theta_ddot[i], b.rates.theta_ddot[i], "θ̈");
        eq(a.rates.beta_ddot[i], b.rates.beta_ddot[i], "β̈");
    }
    for (x, y) in a.kin.a.iter().zip(b.kin.a.iter()) {
        eq(*x, *y, "A matrix");
    }
    eq(a.kin.det_a, b.kin.det_a, "det A");
    for (x, y) in a.j.iter().zip(b.j.iter()) {
        eq(*x, *y, "J");
    }
    for (x, y) in a.dynamics.m.iter().zip(b.dynamics.m.iter()) {
        eq(*x, *y, "M");
    }
    for (x, y) in a.dynamics.tau_g.iter().zip(b.dynamics.tau_g.iter()) {
        eq(*x, *y, "τ_g");
    }
    for j in 0..6 {
        eq(a.torque[j], b.torque[j], "τ");
        eq(a.current[j], b.current[j], "I");
        eq(a.current_rotor[j], b.current_rotor[j], "I_rotor");
    }
    for m in 0..5 {
        eq(a.phi[m], b.phi[m], "φ");
    }
    eq(a.cond_a, b.cond_a, "κ(A′)");
    eq(a.cond_j, b.cond_j, "κ(J)");
}

#[test]
fn every_lane_is_the_scalar_sample_to_the_bit_or_is_handed_back() {
    for (robot, seed) in [(default_robot(), 11), (asymmetric_robot(), 12)] {
        let (ok, back, refused) = check_lanes(&robot, seed, 2_000);
        let n = 2_000 * W;
        // the region straddles the workspace's edge: both kinds occur, and most lanes that are
        // handed back are samples the scalar path refuses too (unreachable, outside the travel)
        assert!(ok > n / 4, "{ok} of {n} lanes evaluated");
        assert!(back > n / 20, "{back} of {n} lanes handed back");
        assert!(
            refused > back / 2,
            "{refused} of {back} handed-back lanes refused"
        );
    }
}

#[test]
fn the_symmetric_home_pose_stays_on_the_lanes() {
    // the start of the default task with the carriages at and near 0, as `POST /v1/evaluate`'s
    // example sends it: a nearly symmetric pose, which must not leave the lanes
    let robot = default_robot();
    let ev = Evaluator::new(&robot, Actuation::Redundant);
    let mut input = LaneIn::zeros();
    let pose = [0.08, 0.0, 0.0];
    for l in 0..W {
        let z = [0.01 * l as f64, 0.0, -0.01 * l as f64];
        input.set(l, &pose, &[0.0; 3], &[0.0; 3], &z, &[0.0; 3], &[0.0; 3]);
    }
    let mut out = LaneOut::blank();
    ev.lanes(&input, &mut out);
    for l in 0..W {
        assert!(out.ok[l], "lane {l}");
        let z = [0.01 * l as f64, 0.0, -0.01 * l as f64];
        let s = ev
            .sample(&pose, &[0.0; 3], &[0.0; 3], &z, &[0.0; 3], &[0.0; 3])
            .unwrap();
        for m in 0..5 {
            assert_eq!(bits(out.phi[m].0[l]), bits(s.phi[m]), "φ{}", m + 1);
        }
    }
}

#[test]
fn lane_cost_is_the_scalar_cost_to_the_bit() {
    let settings = Settings::default();
    // 261 samples (65 batches and one sample), and an odd length with strides
    let short = Task::from_json(
        r#"{"sample_period": 0.01, "waypoints": [{"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 0.57, "pose": [0.05, -0.12, 0.2]}]}"#,
    )
    .unwrap();
    let tasks = [Task::default_task(), short];
    let mut rng = Rng(99);
    let (mut finite, mut infinite, mut over) = (0, 0, 0);
    for robot in [default_robot(), asymmetric_robot()] {
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        for task in &tasks {
            for trial in 0..40 {
                let mut ends = [[0.0; 3]; 2];
                for e in ends.iter_mut() {
                    for z in e.iter_mut() {
                        *z = rng.range(-0.22, 0.22);
                    }
                }
                let c = Carriage::quintic(task, ends[0], ends[1]);
                let stride = [1, 1, 2, 3, 5, 7][trial % 6];
                let at = |k: usize| (c.zeta[k], c.zeta_dot[k], c.zeta_ddot[k]);
                let lanes = ev.cost(task, &settings, stride, at);
                let scalar = ev.cost_scalar(task, &settings, stride, at);
                assert_eq!(
                    bits(lanes),
                    bits(scalar),
                    "cost {lanes} vs {scalar} (stride {stride})"
                );
                // the violation measure too, and at full resolution it is the plan's own
                // (computed from the report's peaks and RMS, an independent pass)
                let (sl, ss) = (
                    ev.score(task, &settings, stride, at),
                    ev.score_scalar(task, &settings, stride, at),
                );
                assert_eq!(bits(sl.violation), bits(ss.violation), "stride {stride}");
                assert_eq!(bits(sl.cost), bits(lanes));
                if stride == 1 {
                    let p = ev.plan(task, &c, &settings, "evaluation");
                    let v = p.violation_measure();
                    if lanes.is_finite() {
                        assert!(
                            (sl.violation - v).abs() <= 1e-12 * v.max(1.0),
                            "measure {} vs the plan's {v}",
                            sl.violation
                        );
                        assert_eq!(p.feasible, sl.is_feasible());
                        over += (v > 0.0) as usize;
                    } else {
                        assert!(sl.violation >= redres_model::eval::SINGULAR_VIOLATION);
                    }
                }
                if lanes.is_finite() {
                    finite += 1;
                } else {
                    infinite += 1;
                }
            }
        }
    }
    assert!(
        finite > 20 && infinite > 20 && over > 0,
        "{finite} finite, {infinite} infinite costs, {over} over a current limit"
    );
}

#[test]
fn the_cost_visits_each_sample_once_in_order() {
    let robot = default_robot();
    let task = Task::default_task();
    let settings = Settings::default();
    let ev = Evaluator::new(&robot, Actuation::Redundant);
    let c = Carriage::quintic(&task, [0.05, -0.03, 0.01], [0.07, -0.02, 0.0]);
    for stride in [1, 4, 7, 300] {
        let mut seen = Vec::new();
        let v = ev.cost(&task, &settings, stride, |k| {
            seen.push(k);
            (c.zeta[k], c.zeta_dot[k], c.zeta_ddot[k])
        });
        assert!(v.is_finite());
        let mut expect: Vec<usize> = (0..task.len()).step_by(stride).collect();
        if *expect.last().unwrap() != task.len() - 1 {
            expect.push(task.len() - 1);
        }
        assert_eq!(seen, expect, "stride {stride}");
    }
}

#[test]
fn plan_traces_are_the_scalar_samples_to_the_bit() {
    // the plan goes through the lanes; every trace entry must be what the scalar sample gives
    let settings = Settings::default();
    let task = Task::default_task();
    let mut rng = Rng(5);
    for robot in [default_robot(), asymmetric_robot()] {
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        for _ in 0..6 {
            let mut ends = [[0.0; 3]; 2];
            for e in ends.iter_mut() {
                for z in e.iter_mut() {
                    *z = rng.range(-0.2, 0.2);
                }
            }
            let c = Carriage::quintic(&task, ends[0], ends[1]);
            let p = ev.plan(&task, &c, &settings, "evaluation");
            let mut valid = 0;
            for k in 0..task.len() {
                let s = ev.sample(
                    &task.pose[k],
                    &task.pose_dot[k],
                    &task.pose_ddot[k],
                    &c.zeta[k],
                    &c.zeta_dot[k],
                    &c.zeta_ddot[k],
                );
                let Ok(s) = s else {
                    assert!(p.metrics.phi1[k].is_nan(), "sample {k} has no quantities");
                    continue;
                };
                valid += 1;
                let m = &p.metrics;
                for (trace, v) in [
                    (m.phi1[k], s.phi[0]),
                    (m.phi2[k], s.phi[1]),
                    (m.phi3[k], s.phi[2]),
                    (m.phi4[k], s.phi[3]),
                    (m.phi5[k], s.phi[4]),
                    (m.cond_j[k], s.cond_j),
                    (m.det_a[k], s.kin.det_a),
                ] {
                    assert_eq!(bits(trace), bits(v), "sample {k}");
                }
                for j in 0..6 {
                    assert_eq!(bits(p.torque[k][j]), bits(s.torque[j]), "τ at {k}");
                    assert_eq!(bits(p.current[k][j]), bits(s.current[j]), "I at {k}");
                    assert_eq!(bits(p.current_rotor[k][j]), bits(s.current_rotor[j]));
                }
                for i in 0..3 {
                    assert_eq!(bits(p.theta_dot[k][i]), bits(s.rates.theta_dot[i]));
                    assert_eq!(bits(p.theta_ddot[k][i]), bits(s.rates.theta_ddot[i]));
                }
            }
            assert!(valid > 0);
        }
    }
}
