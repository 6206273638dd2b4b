//! Excitation motions for identification (model/docs/MODEL.md §11): a platform task and a
//! carriage motion that excite every friction and inertial base parameter, inside the
//! workspace and every limit, at rest at both ends, so that a lab can calibrate its machine
//! with one run.
//!
//! Each coordinate (x, y, α and ζ₁..ζ₃) moves by e(t)·Σₖ (aₖ sin 2πkt/T + bₖ cos 2πkt/T) about
//! its centre, with the envelope e(t) = sin³(πt/T): position, velocity and acceleration are 0
//! at t = 0 and t = T. Candidates with random coefficients (a fixed seed: the same robot gives
//! the same motion) are scaled down until the plan is feasible, and the one whose regressor
//! has the lowest condition number wins.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::carriage::Carriage;
use crate::error::{Document, Result};
use crate::eval::{Actuation, Evaluator};
use crate::identify::{BaseStructure, InertialBasis, JointState, MachineState, INERTIAL};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::{Task, TaskSamples, TaskSpec};

/// Options of the excitation design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExcitationOptions {
    /// Duration T (s), ≥ 1.
    pub duration: f64,
    /// Sample period Δt (s).
    pub sample_period: f64,
    /// Harmonics per coordinate, 1..=6.
    pub harmonics: usize,
    /// Random candidates tried, 1..=200.
    pub candidates: usize,
    /// Seed of the candidates.
    pub seed: u64,
}

impl Default for ExcitationOptions {
    fn default() -> Self {
        ExcitationOptions {
            duration: 3.0,
            sample_period: 0.005,
            harmonics: 3,
            candidates: 24,
            seed: 1,
        }
    }
}

/// The designed motion.
#[derive(Debug, Clone)]
pub struct Excitation {
    /// The platform task.
    pub task: TaskSpec,
    /// The carriage motion on it.
    pub carriage: Carriage,
    /// Condition number of its regressor (friction and inertial base parameters, unit-norm
    /// columns).
    pub condition_number: f64,
    /// Amplitude scale of the winner (1 = the largest amplitudes tried).
    pub scale: f64,
}

/// e(t)·Σ (a sin + b cos) and its first two derivatives at time t of a T-long motion.
fn series(c: &[(f64, f64)], t: f64, tt: f64) -> (f64, f64, f64) {
    use std::f64::consts::PI;
    let w = PI / tt;
    let (s, co) = (w * t).sin_cos();
    let e = s * s * s;
    let ed = 3.0 * s * s * co * w;
    let edd = (6.0 * s * co * co - 3.0 * s * s * s) * w * w;
    let (mut f, mut fd, mut fdd) = (0.0, 0.0, 0.0);
    for (k, (a, b)) in c.iter().enumerate() {
        let wk = 2.0 * PI * (k + 1) as f64 / tt;
        let (sk, ck) = (wk * t).sin_cos();
        f += a * sk + b * ck;
        fd += wk * (a * ck - b * sk);
        fdd += -wk * wk * (a * sk + b * ck);
    }
    (e * f, ed * f + e * fd, edd * f + 2.0 * ed * fd + e * fdd)
}

/// Condition number of the friction + inertial-base regressor along a planned motion (exact
/// rates, no measurement): how well a record of it would determine the parameters. Infinite
/// where a sample has no quantities or an input does not move.
pub fn regressor_condition(robot: &Robot, task: &Task, carriage: &Carriage) -> f64 {
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let basis = InertialBasis::new(robot);
    let mut states = Vec::with_capacity(task.len());
    for k in 0..task.len() {
        let Ok(s) = ev.sample(
            &task.pose[k],
            &task.pose_dot[k],
            &task.pose_ddot[k],
            &carriage.zeta[k],
            &carriage.zeta_dot[k],
            &carriage.zeta_ddot[k],
        ) else {
            return f64::INFINITY;
        };
        let mut js = JointState::default();
        for i in 0..3 {
            js.q[i] = s.kin.chains[i].theta;
            js.qd[i] = s.rates.theta_dot[i];
            js.qdd[i] = s.rates.theta_ddot[i];
            js.q[3 + i] = carriage.zeta[k][i];
            js.qd[3 + i] = carriage.zeta_dot[k][i];
            js.qdd[3 + i] = carriage.zeta_ddot[k][i];
        }
        states.push((
            js,
            MachineState {
                pose: task.pose[k],
                pose_dot: task.pose_dot[k],
                pose_ddot: task.pose_ddot[k],
                zeta_ddot: carriage.zeta_ddot[k],
                sample: s,
            },
        ));
    }
    let step = (states.len() / 80).max(1);
    let poses: Vec<(JointState, [f64; 3])> = states
        .iter()
        .step_by(step)
        .map(|(js, m)| (*js, m.pose))
        .collect();
    let st = BaseStructure::new(robot, &basis, &poses);
    let nb = st.independent.len();
    let ncol = 12 + nb;
    let mut a = DMatrix::zeros(6 * states.len(), ncol);
    for (k, (js, m)) in states.iter().enumerate() {
        let y: [[f64; INERTIAL]; 6] = basis.columns(m);
        for j in 0..6 {
            let r = 6 * k + j;
            let act = robot.actuator(j);
            a[(r, 2 * j)] = (js.qd[j] / act.friction_smoothing).tanh();
            a[(r, 2 * j + 1)] = js.qd[j];
            for (b, &c) in st.independent.iter().enumerate() {
                a[(r, 12 + b)] = y[j][c];
            }
        }
    }
    for c in 0..ncol {
        let n = a.column(c).norm();
        if n == 0.0 {
            return f64::INFINITY;
        }
        a.column_mut(c).scale_mut(1.0 / n);
    }
    let sv = a.singular_values();
    sv.max() / sv.min()
}

/// The carriages' excitation on a given task about a given carriage trajectory: ζᵢ = ζᵢ(t) +
/// e(t)·series, amplitudes up to 40 % of the half travel, the lowest-condition feasible
/// candidate. With `platform`, the
/// platform moves too (about the task's first pose, up to 4 cm and 0.25 rad): the
/// excitation task. Errors when no candidate is feasible at any scale down to 1/64.
pub fn design(
    robot: &Robot,
    settings: &Settings,
    base: &Task,
    carriage: &Carriage,
    platform: bool,
    opts: &ExcitationOptions,
) -> Result<(Task, Carriage, f64, f64)> {
    let n = base.len();
    let tt = base.duration();
    let mut seed = opts
        .seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(1);
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    let x0 = base.pose[0];
    let amp_pose = [0.04, 0.04, 0.25];
    let amp_zeta: [f64; 3] = std::array::from_fn(|i| {
        let c = &robot.chains[i];
        0.4 * (c.zeta_max - c.zeta_min) / 2.0
    });
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut best: Option<(Task, Carriage, f64, f64)> = None;
    for _ in 0..opts.candidates.max(1) {
        // six coordinates' coefficients, each normalised to a peak of 1 over the grid
        let mut coef: Vec<Vec<(f64, f64)>> = (0..6)
            .map(|_| (0..opts.harmonics).map(|_| (rnd(), rnd())).collect())
            .collect();
        for c in coef.iter_mut() {
            let peak = (0..n)
                .map(|k| series(c, base.time(k), tt).0.abs())
                .fold(0.0, f64::max);
            for (a, b) in c.iter_mut() {
                *a /= peak.max(1e-12);
                *b /= peak.max(1e-12);
            }
        }
        let build = |scale: f64| {
            let mut task = base.clone();
            let mut car = carriage.clone();
            for k in 0..n {
                let t = base.time(k);
                if platform {
                    for d in 0..3 {
                        let (f, fd, fdd) = series(&coef[d], t, tt);
                        task.pose[k][d] = x0[d] + scale * amp_pose[d] * f;
                        task.pose_dot[k][d] = scale * amp_pose[d] * fd;
                        task.pose_ddot[k][d] = scale * amp_pose[d] * fdd;
                    }
                }
                for i in 0..3 {
                    let (f, fd, fdd) = series(&coef[3 + i], t, tt);
                    car.zeta[k][i] = carriage.zeta[k][i] + scale * amp_zeta[i] * f;
                    car.zeta_dot[k][i] = carriage.zeta_dot[k][i] + scale * amp_zeta[i] * fd;
                    car.zeta_ddot[k][i] = carriage.zeta_ddot[k][i] + scale * amp_zeta[i] * fdd;
                }
            }
            (task, car)
        };
        let mut scale = 1.0;
        while scale >= 1.0 / 64.0 {
            let (task, car) = build(scale);
            if ev.plan(&task, &car, settings, "excitation").feasible {
                let cond = regressor_condition(robot, &task, &car);
                if cond.is_finite() && best.as_ref().is_none_or(|b| cond < b.2) {
                    best = Some((task, car, cond, scale));
                }
                break;
            }
            scale *= 0.7;
        }
    }
    best.ok_or_else(|| {
        Document::Task.invalid(
            "",
            "excitation",
            "no excitation motion about this task's first pose is feasible (singular, out of \
             travel or over a limit at every amplitude tried)",
        )
    })
}

/// The excitation task of a robot: the platform about `center` for `opts.duration` seconds,
/// sampled every `opts.sample_period`, with its carriage motion ([`design`]).
pub fn excitation(
    robot: &Robot,
    settings: &Settings,
    center: [f64; 3],
    opts: &ExcitationOptions,
) -> Result<Excitation> {
    if !(opts.duration.is_finite() && opts.duration >= 1.0) {
        return Err(Document::Task.invalid("duration", opts.duration, "must be ≥ 1 s"));
    }
    if !(opts.sample_period > 0.0 && opts.sample_period <= 0.05) {
        return Err(Document::Task.invalid(
            "sample_period",
            opts.sample_period,
            "must be in (0, 0.05] s",
        ));
    }
    if !(1..=6).contains(&opts.harmonics) || !(1..=200).contains(&opts.candidates) {
        return Err(Document::Task.invalid(
            "harmonics",
            format!(
                "{} harmonics, {} candidates",
                opts.harmonics, opts.candidates
            ),
            "harmonics must be 1..=6 and candidates 1..=200",
        ));
    }
    let n = (opts.duration / opts.sample_period).round() as usize + 1;
    let spec = TaskSpec {
        name: Some("excitation".into()),
        sample_period: opts.sample_period,
        waypoints: None,
        samples: Some(TaskSamples {
            pose: vec![center; n],
            pose_dot: vec![[0.0; 3]; n],
            pose_ddot: vec![[0.0; 3]; n],
        }),
    };
    let base = Task::from_spec(&spec)?;
    let held = Carriage::constant(
        base.len(),
        std::array::from_fn(|i| robot.chains[i].zeta_lock),
    );
    let (task, carriage, cond, scale) = design(robot, settings, &base, &held, true, opts)?;
    Ok(Excitation {
        task: TaskSpec {
            name: Some(format!(
                "excitation, {:.1} s, regressor condition {:.0}",
                opts.duration, cond
            )),
            sample_period: opts.sample_period,
            waypoints: None,
            samples: Some(TaskSamples {
                pose: task.pose,
                pose_dot: task.pose_dot,
                pose_ddot: task.pose_ddot,
            }),
        },
        carriage,
        condition_number: cond,
        scale,
    })
}

/// The strategy `excitation` (model/docs/MODEL.md §11): on the given task, the carriages of
/// `direct_global`'s plan (which keeps the task clear of singularities and within every limit)
/// with the excitation of [`design`] on top, so that a job can be approved and executed to
/// calibrate from. Where no excited candidate is feasible, the plan is `direct_global`'s, with
/// solver status `no_feasible_point` and a message saying so: like every strategy's, the plan
/// is a result, not an error.
pub fn excitation_plan(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &crate::SolveControl,
) -> Result<crate::plan::Plan> {
    let t0 = std::time::Instant::now();
    let opts = ExcitationOptions::default();
    let base = crate::strategies::direct_global(robot, task, settings, ctl)?;
    let carriage = base.carriage();
    let (mut plan, status, message) = match design(robot, settings, task, &carriage, false, &opts) {
        Ok((task, carriage, cond, scale)) => (
            Evaluator::new(robot, Actuation::Redundant).plan(
                &task,
                &carriage,
                settings,
                "excitation",
            ),
            crate::plan::SolverStatus::Converged,
            format!(
                "direct_global's carriages with the excitation of {} candidates on top: regressor \
                 condition number {cond:.1} at amplitude scale {scale:.3}",
                opts.candidates
            ),
        ),
        Err(e) => {
            let mut p = base;
            p.strategy = "excitation".into();
            (
                p,
                crate::plan::SolverStatus::NoFeasiblePoint,
                format!(
                    "no carriage excitation is feasible on this task ({}): direct_global's plan",
                    e.message()
                ),
            )
        }
    };
    plan.solver = crate::plan::SolverReport {
        status,
        iterations: opts.candidates as u64,
        message: Some(message),
        ..crate::plan::SolverReport::evaluated(t0.elapsed().as_secs_f64())
    };
    Ok(plan)
}
