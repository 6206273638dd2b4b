//! Friction in the model and identification from measured motions (model/docs/MODEL.md §4,
//! §11): the friction fields change the checked currents, the regressor is the model (finite
//! differences of its currents), and a fit on synthetic records of a different "true" robot
//! recovers that robot's friction and predicts an unseen motion to the noise level.

use redres_model::excitation::{excitation, ExcitationOptions};
use redres_model::identify::{
    ideal_record, identify, inertial_parameters, machine_state, IdentifyOptions, InertialBasis,
    JointState, Recording, INERTIAL,
};
use redres_model::{Carriage, Robot, RobotSpec, Settings, Task};

/// Current noise of the synthetic drives (A, standard deviation).
const NOISE: f64 = 0.01;

fn spec() -> RobotSpec {
    Robot::default_prototype().spec().clone()
}

/// The "true" machine: link and carriage masses +20 %, Coulomb 0.2–0.5 A, viscous friction.
fn true_robot() -> Robot {
    Robot::from_spec(redres_model::suite::calibration_truth(&spec())).unwrap()
}

/// What six drives would record of `robot` moving along (task, carriage): positions at the
/// encoders' resolution (4096 qc per motor turn, N = 3.5, K = 10 mm), currents with Gaussian
/// noise `NOISE` at the EPOS2's 1 mA resolution.
fn record(robot: &Robot, task: &Task, car: &Carriage, name: &str, seed: u64) -> Recording {
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut uni = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut gauss = || (-2.0 * uni().ln()).sqrt() * (std::f64::consts::TAU * uni()).cos();
    let mut r = ideal_record(robot, task, car, name).unwrap();
    for c in r.channels.iter_mut() {
        let res = if c.input <= 3 {
            std::f64::consts::TAU / (4096.0 * 3.5)
        } else {
            0.01 / (4096.0 * 3.5)
        };
        for q in c.position.iter_mut() {
            *q = (*q / res).round() * res;
        }
        for i in c.current.iter_mut() {
            *i = ((*i + NOISE * gauss()) * 1000.0).round() / 1000.0;
        }
    }
    r
}

fn excitation_motion(robot: &Robot, seed: u64) -> (Task, Carriage) {
    let opts = ExcitationOptions {
        seed,
        ..ExcitationOptions::default()
    };
    let e = excitation(robot, &Settings::default(), [0.08, -0.08, 0.05], &opts).unwrap();
    (Task::from_spec(&e.task).unwrap(), e.carriage)
}

#[test]
fn friction_fields_enter_the_checked_currents_and_are_validated() {
    // today's robot documents have no friction field: this document is refused by them
    let mut s = spec();
    s.chains[0].revolute_actuator.coulomb = Some(0.4);
    s.chains[0].revolute_actuator.viscous = Some(0.1);
    let text = serde_json::to_string(&s).unwrap();
    let with = Robot::from_json(&text).expect("coulomb and viscous are robot fields");
    let without = Robot::default_prototype();
    let (task, car) = excitation_motion(&without, 1);
    let ev = |r: &Robot, settings: &Settings| {
        redres_model::eval::Evaluator::new(r, redres_model::eval::Actuation::Redundant).plan(
            &task,
            &car,
            settings,
            "evaluated",
        )
    };
    let p0 = ev(&without, &Settings::default());
    assert!(
        p0.feasible,
        "the excitation motion is feasible: {:?}",
        p0.violations
    );
    let p1 = ev(&with, &Settings::default());
    assert!(p0.current_friction.is_none());
    let fr = p1
        .current_friction
        .as_ref()
        .expect("friction trace present");
    // the friction trace is the formula at the plan's own θ̇
    let vs = with.chains[0].revolute.friction_smoothing;
    for k in [10, 100, 200] {
        let qd = p1.theta_dot[k][0];
        let want = 0.4 * (qd / vs).tanh() + 0.1 * qd;
        assert!((fr[k][0] - want).abs() < 1e-15, "sample {k}");
        assert_eq!(fr[k][1], 0.0);
    }
    // the checked RMS current of θ₁ is that of mechanism + rotor + friction; the others stay
    let n = p1.t.len() as f64;
    let rms = (0..p1.t.len())
        .map(|k| (p1.current[k][0] + p1.current_rotor[k][0] + fr[k][0]).powi(2))
        .sum::<f64>()
        / n;
    assert!((p1.summary.rms_current[0] - rms.sqrt()).abs() < 1e-12);
    assert_ne!(p1.summary.rms_current[0], p0.summary.rms_current[0]);
    assert_eq!(p1.summary.rms_current[1], p0.summary.rms_current[1]);
    // the setting turns it off; φ6 (torque) never changes
    let off = redres_model::SettingsSpec {
        include_friction: false,
        ..Default::default()
    };
    let p2 = ev(&with, &Settings::from_spec(off).unwrap());
    assert!(p2.current_friction.is_none());
    assert_eq!(p2.summary.rms_current, p0.summary.rms_current);
    assert_eq!(p1.phi6, p0.phi6);
    // the cost pass checks the same currents as the plan
    let ev1 = redres_model::eval::Evaluator::new(&with, redres_model::eval::Actuation::Redundant);
    let score = ev1.score(&task, &Settings::default(), 1, |k| {
        (car.zeta[k], car.zeta_dot[k], car.zeta_ddot[k])
    });
    assert!((score.violation - p1.violation_measure()).abs() < 1e-12);
    // bad values name the field
    for (field, v) in [
        ("coulomb", -0.1),
        ("viscous", f64::NAN),
        ("friction_smoothing", 0.0),
    ] {
        let mut b = spec();
        let a = &mut b.chains[2].prismatic_actuator;
        match field {
            "coulomb" => a.coulomb = Some(v),
            "viscous" => a.viscous = Some(v),
            _ => a.friction_smoothing = Some(v),
        }
        let e = Robot::from_spec(b).unwrap_err().to_string();
        assert!(
            e.contains(&format!("chains[2].prismatic_actuator.{field}")),
            "{e}"
        );
    }
}

#[test]
fn the_inertial_regressor_is_the_derivative_of_the_model_currents() {
    // d I / d p by central differences of the model's own currents, p a robot-document field,
    // against the regressor columns in (m, m·s, I_pivot) mapped by the chain rule
    let robot = Robot::default_prototype();
    let (task, car) = excitation_motion(&robot, 1);
    let basis = InertialBasis::new(&robot);
    let state = |r: &Robot, k: usize| {
        let ev = redres_model::eval::Evaluator::new(r, redres_model::eval::Actuation::Redundant);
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
        redres_model::identify::MachineState {
            pose: task.pose[k],
            pose_dot: task.pose_dot[k],
            pose_ddot: task.pose_ddot[k],
            zeta_ddot: car.zeta_ddot[k],
            sample: s,
        }
    };
    let mech = |r: &Robot, k: usize| state(r, k).sample.current;
    for k in [60, 250, 420] {
        let y = basis.columns(&state(&robot, k));
        // the regressor reproduces the mechanism currents: Y·π = I
        let pi = inertial_parameters(&robot);
        let i = mech(&robot, k);
        for j in 0..6 {
            let yp: f64 = (0..INERTIAL).map(|c| y[j][c] * pi[c]).sum();
            assert!(
                (yp - i[j]).abs() < 1e-12 * (1.0 + i[j].abs()),
                "Y·π ≠ I at {k}, {j}"
            );
        }
        let fd = |f: &dyn Fn(&mut RobotSpec, f64)| {
            let h = 1e-6;
            let mut a = spec();
            f(&mut a, h);
            let mut b = spec();
            f(&mut b, -h);
            let (ia, ib) = (
                mech(&Robot::from_spec(a).unwrap(), k),
                mech(&Robot::from_spec(b).unwrap(), k),
            );
            std::array::from_fn::<f64, 6, _>(|j| (ia[j] - ib[j]) / (2.0 * h))
        };
        for ci in 0..3 {
            let b = 7 * ci;
            let check = |name: &str, got: [f64; 6], want: [f64; 6]| {
                for j in 0..6 {
                    assert!(
                        (got[j] - want[j]).abs() <= 1e-6 * (1.0 + want[j].abs()),
                        "{name} at sample {k}, input {j}: regressor {} vs fd {}",
                        got[j],
                        want[j]
                    );
                }
            };
            check(
                "carriage.mass",
                std::array::from_fn(|j| y[j][b]),
                fd(&|s, h| s.chains[ci].carriage.mass += h),
            );
            for l in 0..2 {
                let spec_link = spec();
                let ls = if l == 0 {
                    &spec_link.chains[ci].link1
                } else {
                    &spec_link.chains[ci].link2
                };
                let (m, c) = (ls.mass, ls.com);
                let (ym, yh, yi) = (b + 1 + 3 * l, b + 2 + 3 * l, b + 3 + 3 * l);
                // h = m·s, I = I_cm + m·s²
                check(
                    "link.mass",
                    std::array::from_fn(|j| y[j][ym] + c * y[j][yh] + c * c * y[j][yi]),
                    fd(&|s, h| link_mut(s, ci, l).mass += h),
                );
                check(
                    "link.com",
                    std::array::from_fn(|j| m * y[j][yh] + 2.0 * m * c * y[j][yi]),
                    fd(&|s, h| link_mut(s, ci, l).com += h),
                );
                check(
                    "link.inertia_cm",
                    std::array::from_fn(|j| y[j][yi]),
                    fd(&|s, h| link_mut(s, ci, l).inertia_cm += h),
                );
            }
        }
        check_platform(&y, &fd);
    }
}

fn link_mut(s: &mut RobotSpec, ci: usize, l: usize) -> &mut redres_model::robot::LinkSpec {
    if l == 0 {
        &mut s.chains[ci].link1
    } else {
        &mut s.chains[ci].link2
    }
}

/// A robot-document edit by ±h.
type Edit<'a> = &'a dyn Fn(&mut RobotSpec, f64);

fn check_platform(y: &[[f64; INERTIAL]; 6], fd: &dyn Fn(Edit) -> [f64; 6]) {
    let m = fd(&|s, h| s.platform.mass += h);
    let i = fd(&|s, h| s.platform.inertia += h);
    for j in 0..6 {
        assert!((y[j][21] - m[j]).abs() <= 1e-6 * (1.0 + m[j].abs()));
        assert!((y[j][22] - i[j]).abs() <= 1e-6 * (1.0 + i[j].abs()));
    }
}

#[test]
fn identification_recovers_a_true_robot_and_predicts_an_unseen_motion() {
    let nominal = Robot::default_prototype();
    let truth = true_robot();
    // two records to fit (the excitation and the default task with moving carriages), one
    // unseen to check
    let (t1, c1) = excitation_motion(&nominal, 1);
    let t2 = Task::default_task();
    let c2 = Carriage::quintic(&t2, [0.0; 3], [0.05, -0.05, 0.04]);
    let (t3, c3) = excitation_motion(&nominal, 7);
    let r1 = record(&truth, &t1, &c1, "excitation", 1);
    let r2 = record(&truth, &t2, &c2, "default", 2);
    let r3 = record(&truth, &t3, &c3, "unseen", 3);
    let opts = IdentifyOptions {
        inertial: true,
        ..IdentifyOptions::default()
    };
    let t0 = std::time::Instant::now();
    let id = identify(&nominal, &[r1, r2], std::slice::from_ref(&r3), &opts).unwrap();
    eprintln!(
        "identify: {:.3} s, {} rows, condition {:.1}",
        t0.elapsed().as_secs_f64(),
        id.rows,
        id.condition_number
    );
    for e in &id.estimates {
        eprintln!(
            "{:60} nominal {:>10.5} estimate {:>10.5} ± {:.5}{}",
            e.name,
            e.nominal,
            e.estimate,
            e.std_error,
            if e.poorly_excited {
                " (poorly excited)"
            } else {
                ""
            }
        );
    }
    for r in &id.records {
        eprintln!(
            "{} fitted={} before {:.4?} after {:.4?} after against the raw current {:.4?}",
            r.name, r.fitted, r.rms_before, r.rms_after, r.rms_after_raw
        );
    }
    for n in &id.notes {
        eprintln!("note: {n}");
    }
    // friction within 5 %, or within 2 standard errors where reported poorly excited
    for j in 0..6 {
        let a = truth.actuator(j);
        for (what, want) in [("coulomb", a.coulomb), ("viscous", a.viscous)] {
            let e = id
                .estimates
                .iter()
                .find(|e| e.name.ends_with(what) && e.name.starts_with(&path(j)))
                .unwrap();
            let err = (e.estimate - want).abs();
            assert!(
                err <= 0.05 * want || (e.poorly_excited && err <= 2.0 * e.std_error),
                "{}: {} vs true {want} (± {})",
                e.name,
                e.estimate,
                e.std_error
            );
        }
    }
    // on the unseen motion the calibrated robot's prediction against the current as measured
    // (neither low-passed): the carriages within 1.5× the noise, the revolute inputs within 2×
    // (1.3–1.7× measured: their θ̈ from 4096-qc encoders at 5 ms, model/docs/MODEL.md §11);
    // at the window's bandwidth every input at a tenth of the given robot's error or less
    let unseen = id.records.iter().find(|r| !r.fitted).unwrap();
    for j in 0..6 {
        let bar = if j < 3 { 2.0 } else { 1.5 };
        assert!(
            unseen.rms_after_raw[j] <= bar * NOISE,
            "input {j}: RMS {} against the measurement after (low-passed: {} after, {} before)",
            unseen.rms_after_raw[j],
            unseen.rms_after[j],
            unseen.rms_before[j]
        );
        assert!(unseen.rms_after[j] < 0.1 * unseen.rms_before[j]);
    }
    // the calibrated document is a valid robot with the fitted friction
    let cal = Robot::from_spec(id.robot.clone()).unwrap();
    assert!(cal.has_friction());
    // and the identifiability report names each standard parameter once
    assert_eq!(id.identifiability.len(), INERTIAL);
    assert!(id.identifiability.iter().any(|i| i.status == "combined"));
}

fn path(j: usize) -> String {
    if j < 3 {
        format!("chains[{j}].revolute_actuator")
    } else {
        format!("chains[{}].prismatic_actuator", j - 3)
    }
}

#[test]
fn records_too_poor_to_identify_from_are_refused_with_the_reason() {
    let nominal = Robot::default_prototype();
    let (t1, c1) = excitation_motion(&nominal, 1);
    let good = record(&nominal, &t1, &c1, "good", 1);
    let opts = IdentifyOptions::default();
    let refuse = |r: Recording, what: &str| {
        let e = identify(&nominal, &[r], &[], &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{e}");
    };
    // too short
    let mut short = good.clone();
    for c in short.channels.iter_mut() {
        c.t.truncate(60);
        c.position.truncate(60);
        c.current.truncate(60);
    }
    refuse(short, "too short");
    // an input that does not move
    let mut still = good.clone();
    let p0 = still.channels[4].position[0];
    still.channels[4].position.iter_mut().for_each(|p| *p = p0);
    refuse(still, "does not move");
    // clipped currents
    let mut clipped = good.clone();
    clipped.channels[0].current[300] = 10.0;
    refuse(clipped, "clipped");
    // a missing input
    let mut five = good.clone();
    five.channels.pop();
    refuse(five, "all six inputs");
    // no records at all
    assert!(identify(&nominal, &[], &[], &opts)
        .unwrap_err()
        .to_string()
        .contains("at least one record"));
    let _ = JointState::default();
    let _ = machine_state;
}

#[test]
fn the_excitation_strategy_moves_the_carriages_within_every_limit_on_a_given_task() {
    // what a lab submits as a job to calibrate: the default task, strategy "excitation"
    let robot = Robot::default_prototype();
    let task = Task::default_task();
    let strategy: redres_model::Strategy = "excitation".parse().unwrap();
    let p = redres_model::plan(
        &robot,
        &task,
        strategy,
        &Settings::default(),
        &redres_model::SolveControl::new(),
    )
    .unwrap();
    assert_eq!(p.strategy, "excitation");
    assert!(p.feasible, "{:?}", p.violations);
    assert!(
        p.solver
            .message
            .as_deref()
            .unwrap()
            .contains("condition number"),
        "{:?}",
        p.solver.message
    );
    // at rest at both ends, every carriage moving in between
    for i in 0..3 {
        assert!(p.zeta_dot[0][i].abs() < 1e-12 && p.zeta_dot.last().unwrap()[i].abs() < 1e-12);
        let span = p
            .zeta
            .iter()
            .map(|z| z[i])
            .fold(f64::NEG_INFINITY, f64::max)
            - p.zeta.iter().map(|z| z[i]).fold(f64::INFINITY, f64::min);
        assert!(span > 0.01, "carriage {i} moves {span} m");
    }
    // and it excites the parameters: its regressor is well conditioned (direct_global's own
    // carriages, barely moving, give a worse one)
    let base = redres_model::plan(
        &robot,
        &task,
        redres_model::Strategy::DirectGlobal,
        &Settings::default(),
        &redres_model::SolveControl::new(),
    )
    .unwrap();
    let excited = redres_model::excitation::regressor_condition(&robot, &task, &p.carriage());
    let plain = redres_model::excitation::regressor_condition(&robot, &task, &base.carriage());
    assert!(
        excited.is_finite() && excited < plain,
        "{excited} vs {plain}"
    );
}
