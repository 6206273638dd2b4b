//! The random-case suite: planar 3PRRR machines and tasks of the kind a lab designs for itself,
//! drawn reproducibly from a seed, so that every strategy is judged on many machines and not on
//! the paper's one (model/docs/MODEL.md §10).
//!
//! A case perturbs the default prototype ([`Robot::default_prototype`]): geometry ±12 %, masses
//! and inertias ±30 %, gear ratios ±30 %, torque constants ±20 %, screw leads of 5, 10 or 20 mm,
//! rotor inertias on or off, and the elbow flipped in a quarter of the chains. Its task has three
//! waypoints (two rest-to-rest segments of 0.4–1.0 s each), sampled at 2, 5 or 10 ms; every other
//! case reaches for the edge of the workspace. Cases whose waypoints the machine cannot reach
//! with every carriage held at ζ_lock are drawn again (the same seed always gives the same case),
//! so each case has at least its three waypoints inside the held machine's workspace; whether
//! a plan exists along the whole motion is what the strategies find out.
//!
//! `tests/it/suite.rs` runs a fixed, bounded set in CI; `examples/suite.rs` runs any count and
//! prints the per-strategy table.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::kinematics::position;
use crate::robot::{Robot, RobotSpec};
use crate::task::{Task, TaskSpec, Waypoint};

/// One machine and one task.
#[derive(Debug, Clone)]
pub struct Case {
    /// The seed it was drawn from.
    pub seed: u64,
    /// The machine, as a robot document.
    pub robot: RobotSpec,
    /// The task, as a task document.
    pub task: TaskSpec,
    /// Whether the task reaches for the edge of the workspace.
    pub edge: bool,
}

impl Case {
    /// The validated machine.
    pub fn robot(&self) -> Robot {
        Robot::from_spec(self.robot.clone()).expect("suite cases are valid robots")
    }

    /// The sampled task.
    pub fn task(&self) -> Task {
        Task::from_spec(&self.task).expect("suite cases are valid tasks")
    }
}

fn factor(rng: &mut ChaCha8Rng, spread: f64) -> f64 {
    1.0 + rng.gen_range(-spread..=spread)
}

/// The machine of a case: the default prototype perturbed as the module doc says.
fn machine(rng: &mut ChaCha8Rng) -> RobotSpec {
    let mut spec = Robot::default_prototype().spec().clone();
    spec.name = Some("suite machine".into());
    let p = &mut spec.platform;
    p.mass *= factor(rng, 0.3);
    p.inertia *= factor(rng, 0.3);
    let lead = [0.005, 0.01, 0.02][rng.gen_range(0..3)];
    let rotor = rng.gen_bool(0.5);
    for c in &mut spec.chains {
        for v in c
            .guide_center
            .iter_mut()
            .chain(c.platform_anchor.iter_mut())
        {
            *v *= factor(rng, 0.12);
        }
        c.l2 *= factor(rng, 0.12);
        c.l3 *= factor(rng, 0.12);
        if rng.gen_bool(0.25) {
            c.elbow = -c.elbow;
        }
        c.carriage.mass *= factor(rng, 0.3);
        for l in [&mut c.link1, &mut c.link2] {
            l.mass *= factor(rng, 0.3);
            l.inertia_cm *= factor(rng, 0.3);
        }
        for a in [&mut c.revolute_actuator, &mut c.prismatic_actuator] {
            a.gear_ratio *= factor(rng, 0.3);
            a.torque_constant *= factor(rng, 0.2);
            if !rotor {
                a.rotor_inertia = None;
            }
        }
        c.prismatic_actuator.screw_lead = Some(lead);
    }
    spec
}

/// Whether every chain closes at `pose` with the carriages at ζ_lock.
fn reachable(robot: &Robot, pose: &[f64; 3]) -> bool {
    let lock = [
        robot.chains[0].zeta_lock,
        robot.chains[1].zeta_lock,
        robot.chains[2].zeta_lock,
    ];
    position(robot, pose, &lock).is_ok()
}

/// The task of a case: three waypoints reachable by the held machine.
fn task(rng: &mut ChaCha8Rng, robot: &Robot, edge: bool) -> Option<TaskSpec> {
    let dt = [0.002, 0.005, 0.01][rng.gen_range(0..3)];
    let mut waypoints = Vec::with_capacity(3);
    let mut t = 0.0;
    for w in 0..3 {
        let mut found = None;
        for _ in 0..200 {
            // the default task works around (0.08, -0.085); the edge reaches out to 0.2 m from it
            let r = if edge && w > 0 {
                rng.gen_range(0.12..0.22)
            } else {
                rng.gen_range(0.0..0.1)
            };
            let a = rng.gen_range(0.0..std::f64::consts::TAU);
            let pose = [
                0.04 + r * a.cos(),
                -0.05 + r * a.sin(),
                rng.gen_range(-0.2..0.2),
            ];
            if reachable(robot, &pose) {
                found = Some(pose);
                break;
            }
        }
        let pose = found?;
        if w > 0 {
            // whole samples, so that every waypoint time is on the grid
            let seconds: f64 = rng.gen_range(0.4..=1.0);
            t += (seconds / dt).round() * dt;
        }
        waypoints.push(Waypoint { t, pose });
    }
    Some(TaskSpec {
        name: Some(format!(
            "suite task ({} ms{})",
            dt * 1e3,
            if edge { ", edge" } else { "" }
        )),
        sample_period: dt,
        waypoints: Some(waypoints),
        samples: None,
    })
}

/// Case number `seed`: the same seed always gives the same case. Even seeds reach for the edge.
pub fn case(seed: u64) -> Case {
    let mut rng =
        ChaCha8Rng::seed_from_u64(0x3_5052_5252 ^ seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let edge = seed.is_multiple_of(2);
    loop {
        let spec = machine(&mut rng);
        let Ok(robot) = Robot::from_spec(spec.clone()) else {
            continue;
        };
        if let Some(task) = task(&mut rng, &robot, edge) {
            if Task::from_spec(&task).is_ok() {
                return Case {
                    seed,
                    robot: spec,
                    task,
                    edge,
                };
            }
        }
    }
}

/// The calibration case (model/docs/MODEL.md §11): the "true" machine behind a nominal robot
/// document, as identification must recover it: link and carriage masses +20 % and friction on
/// every actuator (Coulomb 0.20/0.25/0.30 A on θ₁..θ₃ and 0.35/0.40/0.45 A on ζ₁..ζ₃, viscous
/// 0.05/0.06/0.07 A per rad/s and 2.0/2.5/3.0 A per m/s). The model's, the agent's and the
/// bench's identification cases all start from it.
pub fn calibration_truth(nominal: &RobotSpec) -> RobotSpec {
    let mut s = nominal.clone();
    for (i, ch) in s.chains.iter_mut().enumerate() {
        let i = i as f64;
        ch.carriage.mass *= 1.2;
        ch.link1.mass *= 1.2;
        ch.link2.mass *= 1.2;
        ch.revolute_actuator.coulomb = Some(0.2 + 0.05 * i);
        ch.revolute_actuator.viscous = Some(0.05 + 0.01 * i);
        ch.prismatic_actuator.coulomb = Some(0.35 + 0.05 * i);
        ch.prismatic_actuator.viscous = Some(2.0 + 0.5 * i);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_reproducible_valid_and_varied() {
        let a = case(7);
        let b = case(7);
        assert_eq!(a.robot, b.robot);
        assert_eq!(a.task, b.task);
        let c = case(8);
        assert_ne!(a.robot, c.robot);
        let mut periods = std::collections::BTreeSet::new();
        let mut flipped = 0;
        for s in 0..24 {
            let k = case(s);
            let _ = k.robot();
            let t = k.task();
            periods.insert((t.dt * 1e6).round() as i64);
            flipped += k.robot.chains.iter().filter(|c| c.elbow < 0).count();
            let w = k.task.waypoints.as_ref().unwrap();
            assert_eq!(w.len(), 3);
            for seg in w.windows(2) {
                let d = seg[1].t - seg[0].t;
                assert!((0.39..=1.01).contains(&d), "segment of {d} s");
            }
        }
        assert_eq!(periods.len(), 3, "{periods:?}");
        assert!(flipped > 0);
    }
}
