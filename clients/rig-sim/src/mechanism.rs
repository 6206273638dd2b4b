//! The 3PRRR behind the six drives: each drive's current actual (0x6078) is the current the
//! true mechanism needs along the axes' actual motion (redres-model's inverse dynamics of the
//! whole machine, coupled over all six axes, plus that robot's friction), with Gaussian
//! measurement noise; the drive rounds it to its 1 mA resolution. The position loops stay per
//! drive ([`crate::motor`]): the mechanism decides what is measured, not how the axes move.
//!
//! The robot given here is the *true* one and may differ from the robot the plans were made
//! with: that difference is what identification (`redres identify`) recovers. Where the six
//! axes' positions do not assemble the mechanism (the sim's axes are independent, a real rig's
//! are not), each drive reports its own motor's current, and [`Mechanism::unassembled`]
//! counts those cycles.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use redres_model::identify::{machine_state_near, predicted_currents, JointState};
use redres_model::Robot;

/// Position-loop bandwidth of a drive tuned for its loaded axis (Hz): a θ axis carries about ten
/// times its rotor's inertia through the links. At the unloaded sim's 30 Hz, a one-qc step of
/// the demand (a slow motion's staircase) accelerates the shaft by ~50 rad/s², a current spike
/// of several amperes through the mechanism.
pub const LOADED_BANDWIDTH_HZ: f64 = 20.0;

/// The true mechanism and the current sensor's noise.
pub struct Mechanism {
    robot: Robot,
    noise: f64,
    rng: ChaCha8Rng,
    pose: Option<[f64; 3]>,
    /// Drive cycles whose joints did not assemble the mechanism.
    pub unassembled: u64,
}

impl std::fmt::Debug for Mechanism {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mechanism")
            .field("robot", &self.robot.name)
            .field("noise", &self.noise)
            .field("unassembled", &self.unassembled)
            .finish()
    }
}

impl Mechanism {
    /// `robot` (the true machine) with current noise of standard deviation `noise` (A),
    /// reproducible from `seed`.
    pub fn new(robot: Robot, noise: f64, seed: u64) -> Self {
        Mechanism {
            robot,
            noise,
            rng: ChaCha8Rng::seed_from_u64(seed),
            pose: None,
            unassembled: 0,
        }
    }

    /// The position loop's plant of input j: the default motor with the robot's rotor inertia
    /// (the mechanism's own inertia is in the currents it reports, not in how the axes follow
    /// their demand), no friction of its own (the robot's is in the currents), the drive's
    /// peak current as its limit; on the revolute axes no feed-forward and
    /// [`LOADED_BANDWIDTH_HZ`]: with
    /// feed-forward the axes follow the PVT records' 200 Hz velocity swings (±1 motor rpm,
    /// ≈ 12 rad/s² on θ), which the mechanism turns into current spikes of 5–10 A. The price is
    /// a lag of 2ζ/ω ≈ 29 ms behind the demand.
    pub fn motor_params(&self, j: usize) -> crate::motor::MotorParams {
        let a = self.robot.actuator(j);
        crate::motor::MotorParams {
            inertia: a.rotor_inertia.max(1e-5),
            current_limit: a.current_peak,
            coulomb: 0.0,
            viscous: 0.0,
            // the revolute axes only: a carriage's motor turns ~2200 times faster than its
            // joint, and without feed-forward would lag by thousands of qc
            feedforward: j >= 3,
            bandwidth_hz: if j < 3 {
                LOADED_BANDWIDTH_HZ
            } else {
                crate::motor::MotorParams::default().bandwidth_hz
            },
            ..crate::motor::MotorParams::default()
        }
    }

    /// Motor shaft angle (rad) of input j at joint position q (rad or m): q·N·(2π/K).
    pub fn motor_angle(&self, j: usize, q: f64) -> f64 {
        let a = self.robot.actuator(j);
        q * a.gear_ratio * a.to_rotor
    }

    /// The motor angles (rad) of the assembled configuration at pose `pose` with the carriages
    /// at their `zeta_lock`: where a rig that starts with this mechanism stands.
    pub fn home(&self, pose: [f64; 3]) -> Option<[f64; 6]> {
        let zeta: [f64; 3] = std::array::from_fn(|i| self.robot.chains[i].zeta_lock);
        let k = redres_model::kinematics::position(&self.robot, &pose, &zeta).ok()?;
        Some(std::array::from_fn(|j| {
            let q = if j < 3 {
                k.chains[j].theta
            } else {
                zeta[j - 3]
            };
            self.motor_angle(j, q)
        }))
    }

    /// The six drives' currents (A) for shafts at (angle rad, speed rad/s, acceleration
    /// rad/s²), inputs θ₁..ζ₃ in order; None where they do not assemble the mechanism.
    pub fn currents(&mut self, shafts: &[(f64, f64, f64); 6]) -> Option<[f64; 6]> {
        let mut js = JointState::default();
        for (j, (a, w, dw)) in shafts.iter().enumerate() {
            let f = self.motor_angle(j, 1.0);
            js.q[j] = a / f;
            js.qd[j] = w / f;
            js.qdd[j] = dw / f;
        }
        let Some(m) = machine_state_near(&self.robot, &js, self.pose) else {
            self.unassembled += 1;
            self.pose = None;
            return None;
        };
        self.pose = Some(m.pose);
        let mut i = predicted_currents(&self.robot, &m, &js.qd);
        for (j, v) in i.iter_mut().enumerate() {
            if self.noise > 0.0 {
                *v += self.noise * gauss(&mut self.rng);
            }
            // the drive delivers no more than its output current limit (EPOS2 Firmware
            // Specification, 0x6410:02 "Output Current Limit", mA; the prototype's drives are
            // set to the robot document's `current_peak`, 10 A, model/docs/PARAMETERS.md)
            let lim = self.robot.actuator(j).current_peak;
            *v = v.clamp(-lim, lim);
        }
        Some(i)
    }
}

/// A standard normal sample (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    use rand::Rng;
    let u: f64 = rng.gen_range(f64::EPSILON..1.0);
    let v: f64 = rng.r#gen();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}
