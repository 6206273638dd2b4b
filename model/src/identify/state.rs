//! The machine at a measured joint state: the platform's pose and rates from the joints (forward
//! kinematics and the rate relations of model/docs/MODEL.md §3), the model's sample there, and the
//! current each drive supplies. The rig-sim's mechanism uses the same functions.

use nalgebra::{Matrix3, Vector3};

use crate::eval::{Actuation, Evaluator, Sample};
use crate::kinematics::{forward, position, rates};
use crate::robot::Robot;

/// The joint state of the machine at one instant: q = [θ₁..θ₃, ζ₁..ζ₃] (rad, m) and its rates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// q (rad, m).
    pub q: [f64; 6],
    /// q̇ (rad/s, m/s).
    pub qd: [f64; 6],
    /// q̈ (rad/s², m/s²).
    pub qdd: [f64; 6],
}

/// The machine at a joint state: the platform's pose and rates and the model's sample.
#[derive(Debug, Clone, Copy)]
pub struct MachineState {
    /// X (m, m, rad).
    pub pose: [f64; 3],
    /// Ẋ.
    pub pose_dot: [f64; 3],
    /// Ẍ.
    pub pose_ddot: [f64; 3],
    /// ζ̈ (m/s²).
    pub zeta_ddot: [f64; 3],
    /// The model's quantities at (X, Ẋ, Ẍ, ζ, ζ̇, ζ̈).
    pub sample: Sample,
}

/// The platform state at joint state `js`: forward kinematics from `guess` (the previous
/// pose along a motion), then Ẋ and Ẍ from θ̇ = D·Ẋ + θ̇(0; ζ̇) and the same for θ̈, D = ∂θ/∂X.
/// None where the joints do not assemble the mechanism.
pub fn machine_state(robot: &Robot, js: &JointState, guess: &[f64; 3]) -> Option<MachineState> {
    let theta = [js.q[0], js.q[1], js.q[2]];
    let zeta = [js.q[3], js.q[4], js.q[5]];
    let zd = [js.qd[3], js.qd[4], js.qd[5]];
    let zdd = [js.qdd[3], js.qdd[4], js.qdd[5]];
    let pose = forward(robot, &theta, &zeta, guess)?;
    let k = position(robot, &pose, &zeta).ok()?;
    let z3 = [0.0; 3];
    let mut d = Matrix3::zeros();
    for a in 0..3 {
        let mut e = [0.0; 3];
        e[a] = 1.0;
        let r = rates(robot, &k, &pose, &e, &z3, &z3, &z3);
        for i in 0..3 {
            d[(i, a)] = r.theta_dot[i];
        }
    }
    let lu = d.lu();
    let r0 = rates(robot, &k, &pose, &z3, &z3, &zd, &z3);
    let pd = lu.solve(&Vector3::from_fn(|i, _| js.qd[i] - r0.theta_dot[i]))?;
    let pose_dot = [pd.x, pd.y, pd.z];
    let r1 = rates(robot, &k, &pose, &pose_dot, &z3, &zd, &zdd);
    let pdd = lu.solve(&Vector3::from_fn(|i, _| js.qdd[i] - r1.theta_ddot[i]))?;
    let pose_ddot = [pdd.x, pdd.y, pdd.z];
    let sample = Evaluator::new(robot, Actuation::Redundant)
        .sample(&pose, &pose_dot, &pose_ddot, &zeta, &zd, &zdd)
        .ok()?;
    Some(MachineState {
        pose,
        pose_dot,
        pose_ddot,
        zeta_ddot: zdd,
        sample,
    })
}

/// The current each drive supplies at a machine state (A): mechanism + rotor inertia +
/// friction at the joint rates `qd` (model/docs/MODEL.md §4).
pub fn predicted_currents(robot: &Robot, m: &MachineState, qd: &[f64; 6]) -> [f64; 6] {
    let s = &m.sample;
    std::array::from_fn(|j| {
        s.current[j] + s.current_rotor[j] + robot.actuator(j).friction_current(qd[j])
    })
}

/// [`machine_state`] from `guess` where given, else (or where that fails) from the origin
/// and a coarse grid of poses: for a caller that may lose the assembly (a simulator whose axes
/// move independently).
pub fn machine_state_near(
    robot: &Robot,
    js: &JointState,
    guess: Option<[f64; 3]>,
) -> Option<MachineState> {
    guess
        .and_then(|g| machine_state(robot, js, &g))
        .or_else(|| start_guesses(robot).find_map(|g| machine_state(robot, js, &g)))
}

/// Poses to start the first forward kinematics from: the origin, then a coarse grid.
fn start_guesses(robot: &Robot) -> impl Iterator<Item = [f64; 3]> + '_ {
    let scale = robot.characteristic_length;
    std::iter::once([0.0; 3]).chain((0..27).map(move |n| {
        let f = |d: usize| (d as f64 - 1.0) * 0.5;
        [
            f(n % 3) * scale,
            f((n / 3) % 3) * scale,
            f(n / 9) * std::f64::consts::FRAC_PI_2,
        ]
    }))
}

/// What six ideal drives would record of `robot` moving along `task` with the carriages on
/// `carriage`: at every task sample its time, the joint positions (θ continuous as the plan
/// writes it, ζ) and the currents the drives supply ([`predicted_currents`]), exact. The record a
/// test, a bench or a design study starts from (add encoder quantisation and current noise as
/// the case needs); None where a sample is singular or unreachable.
pub fn ideal_record(
    robot: &Robot,
    task: &crate::task::Task,
    carriage: &crate::carriage::Carriage,
    name: &str,
) -> Option<super::Recording> {
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut ch: Vec<super::Channel> = (1..=6)
        .map(|input| super::Channel {
            input,
            t: Vec::with_capacity(task.len()),
            position: Vec::with_capacity(task.len()),
            current: Vec::with_capacity(task.len()),
        })
        .collect();
    for k in 0..task.len() {
        let (z, zd, zdd) = (
            &carriage.zeta[k],
            &carriage.zeta_dot[k],
            &carriage.zeta_ddot[k],
        );
        let s = ev
            .sample(
                &task.pose[k],
                &task.pose_dot[k],
                &task.pose_ddot[k],
                z,
                zd,
                zdd,
            )
            .ok()?;
        let m = MachineState {
            pose: task.pose[k],
            pose_dot: task.pose_dot[k],
            pose_ddot: task.pose_ddot[k],
            zeta_ddot: *zdd,
            sample: s,
        };
        let qd: [f64; 6] = std::array::from_fn(|j| {
            if j < 3 {
                s.rates.theta_dot[j]
            } else {
                zd[j - 3]
            }
        });
        let i = predicted_currents(robot, &m, &qd);
        for (j, c) in ch.iter_mut().enumerate() {
            c.t.push(task.time(k));
            c.position.push(if j < 3 {
                s.kin.chains[j].theta
            } else {
                z[j - 3]
            });
            c.current.push(i[j]);
        }
    }
    Some(super::Recording {
        name: name.into(),
        channels: ch,
    })
}
