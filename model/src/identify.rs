//! Identification of a robot's friction and inertial parameters from measured motions
//! (model/docs/MODEL.md §11): the loop that makes predicted currents trustworthy.
//!
//! Every execution record holds, per input, the measured joint position and motor current at
//! the drives' SYNC instants. The model's current is linear in the friction coefficients
//! (coulomb·tanh(q̇/v_s) + viscous·q̇ per input) and in the inertial parameters (masses,
//! first moments m·s and pivot inertias of the bodies), so these are fitted by weighted least
//! squares on a regressor Y(q, q̇, q̈):
//! - q̇, q̈ come from a Savitzky–Golay fit of the measured positions ;
//! - the platform state (X, Ẋ, Ẍ) from the forward kinematics of the measured joints;
//! - the inertial columns from the model's own inverse dynamics of unit-parameter bodies
//!   ([`InertialBasis`]), so the regressor is the model and a test checks it against finite
//!   differences of [`predicted_currents`];
//! - only the base parameters (independent combinations) are fitted: which combinations those
//!   are is found numerically from the regressor's column space ([`BaseStructure`]) and
//!   reported by name.
//!
//! Nothing here does I/O: the service and the CLI convert execution records to [`Recording`].

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::dynamics::{actuator_torques, inverse_dynamics};
use crate::error::{Document, Result};
use crate::eval::{Actuation, Evaluator, Sample};
use crate::kinematics::{forward, position, rates};
use crate::robot::{Robot, RobotSpec};

/// The measured samples of one input (as the execution record's `samples[]` holds them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Channel {
    /// Input number 1..=6 (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃).
    pub input: u8,
    /// Sample times (s), increasing.
    pub t: Vec<f64>,
    /// Measured joint position (rad for θ, m for ζ), one per `t`.
    pub position: Vec<f64>,
    /// Measured motor current (A), one per `t`.
    pub current: Vec<f64>,
}

/// One measured motion: its six inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Recording {
    /// A name for the reports (the record's id or file name).
    pub name: String,
    /// The six inputs, in any order.
    pub channels: Vec<Channel>,
}

/// Options of [`identify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Also fit the identifiable inertial parameters (base parameters); else only friction,
    /// with the robot's inertial parameters taken as right.
    pub inertial: bool,
    /// Width of the Savitzky–Golay window that estimates q, q̇, q̈ from the positions (s).
    pub window: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            inertial: false,
            window: 0.4,
        }
    }
}

/// Fewest usable samples (after the window's edges) a record must have.
pub const MIN_SAMPLES: usize = 100;
/// Shortest usable duration of a record (s).
pub const MIN_DURATION: f64 = 0.5;
/// A current at or above this fraction of the drive's peak limit counts as clipped.
pub const CLIP_FRACTION: f64 = 0.99;
/// An input whose largest |q̇| is below this many smoothing rates v_s does not move.
pub const MIN_MOTION: f64 = 3.0;
/// Relative standard error above which an estimate is reported as poorly excited.
pub const POORLY_EXCITED: f64 = 0.025;

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Estimate {
    /// The parameter: a robot-document path (`chains[0].revolute_actuator.coulomb`) or, for
    /// an inertial base parameter, the combination of standard parameters it stands for.
    pub name: String,
    /// Unit of the value.
    pub unit: String,
    /// Value in the given robot.
    pub nominal: f64,
    /// Fitted value.
    pub estimate: f64,
    /// Standard error of the estimate (same unit).
    pub std_error: f64,
    /// The relative standard error exceeds [`POORLY_EXCITED`]: the records excite it poorly.
    pub poorly_excited: bool,
}

/// What the records can say of one standard inertial parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Identifiability {
    /// The standard parameter (`chains[1].link2.first_moment`: mass·com).
    pub parameter: String,
    /// `base` (the representative of a base parameter), `combined` (only in a combination
    /// with others: not identifiable alone) or `no_effect` (no current depends on it).
    pub status: String,
    /// The base parameter it enters (for `combined`), or its own (for `base`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
}

/// Fit quality on one record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RecordFit {
    /// The record's name.
    pub name: String,
    /// Whether the fit used it (`false`: a check record, unseen by the fit).
    pub fitted: bool,
    /// Samples compared (the window's edges left out).
    pub samples: usize,
    /// RMS of measured − predicted current per input θ₁..ζ₃ (A), with the given robot; the
    /// measured current low-passed as the positions are (the window's bandwidth).
    pub rms_before: Vec<f64>,
    /// The same with the calibrated robot (A).
    pub rms_after: Vec<f64>,
    /// RMS of the measured current above that bandwidth, per input (A): noise, quantisation
    /// and the loops' ringing, which no model of the mechanism predicts.
    pub rms_high: Vec<f64>,
    /// RMS of the measured current as recorded less the calibrated robot's prediction at each
    /// sample (neither low-passed), per input (A): what an overlay of the two shows; at best
    /// the noise.
    pub rms_after_raw: Vec<f64>,
}

/// The result of [`identify`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Identification {
    /// The calibrated robot document: the given one with the fitted friction and, with
    /// `inertial` (and when physical), the inertial parameters.
    pub robot: RobotSpec,
    /// Every fitted parameter: friction per actuator, then the inertial base parameters.
    pub estimates: Vec<Estimate>,
    /// Condition number of the weighted regressor with its columns scaled to unit norm.
    pub condition_number: f64,
    /// Rows of the fit (samples × inputs over the fitted records).
    pub rows: usize,
    /// Per standard inertial parameter, whether it is identifiable (with `inertial`).
    pub identifiability: Vec<Identifiability>,
    /// Per record, the current residual before and after.
    pub records: Vec<RecordFit>,
    /// What the fit had to decide (estimates clamped to 0, inertial values not applied).
    pub notes: Vec<String>,
}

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

/// Number of standard inertial parameters: per chain the carriage mass and, per link, mass,
/// first moment and pivot inertia; the platform's mass and inertia.
pub const INERTIAL: usize = 3 * 7 + 2;

/// The standard inertial parameters π (kg, kg·m, kg·m²) in the order of [`inertial_names`].
pub fn inertial_parameters(robot: &Robot) -> [f64; INERTIAL] {
    let mut p = [0.0; INERTIAL];
    for (i, ch) in robot.chains.iter().enumerate() {
        let b = 7 * i;
        p[b] = ch.carriage_mass;
        p[b + 1] = ch.link1.mass;
        p[b + 2] = ch.link1.mass * ch.link1.com;
        p[b + 3] = ch.link1.inertia_pivot;
        p[b + 4] = ch.link2.mass;
        p[b + 5] = ch.link2.mass * ch.link2.com;
        p[b + 6] = ch.link2.inertia_pivot;
    }
    p[21] = robot.platform_mass;
    p[22] = robot.platform_inertia;
    p
}

/// Names and units of the standard inertial parameters.
pub fn inertial_names() -> Vec<(String, &'static str)> {
    let mut v = Vec::with_capacity(INERTIAL);
    for i in 0..3 {
        v.push((format!("chains[{i}].carriage.mass"), "kg"));
        for l in ["link1", "link2"] {
            v.push((format!("chains[{i}].{l}.mass"), "kg"));
            v.push((format!("chains[{i}].{l}.first_moment"), "kg·m"));
            v.push((format!("chains[{i}].{l}.inertia_pivot"), "kg·m²"));
        }
    }
    v.push(("platform.mass".into(), "kg"));
    v.push(("platform.inertia".into(), "kg·m²"));
    v
}

/// The inertial columns of the current regressor: per standard parameter, the robot whose
/// inverse dynamics gives that parameter's column (and the one to subtract, for a first
/// moment: mass 1 with com 1 less mass 1 with com 0).
pub struct InertialBasis {
    bodies: Vec<(Robot, Option<Robot>)>,
    /// 1/(N·η·k_t) per input: torque → mechanism current.
    mech: [f64; 6],
}

impl InertialBasis {
    /// The basis of `robot`'s geometry and actuators.
    pub fn new(robot: &Robot) -> InertialBasis {
        let mut zero = robot.clone();
        for ch in zero.chains.iter_mut() {
            ch.carriage_mass = 0.0;
            for l in [&mut ch.link1, &mut ch.link2] {
                l.mass = 0.0;
                l.com = 0.0;
                l.inertia_pivot = 0.0;
            }
        }
        zero.platform_mass = 0.0;
        zero.platform_inertia = 0.0;
        let mut bodies = Vec::with_capacity(INERTIAL);
        for i in 0..3 {
            let mut r = zero.clone();
            r.chains[i].carriage_mass = 1.0;
            bodies.push((r, None));
            for l in 0..2 {
                let set = |mass: f64, com: f64, inertia_pivot: f64| {
                    let mut r = zero.clone();
                    let link = if l == 0 {
                        &mut r.chains[i].link1
                    } else {
                        &mut r.chains[i].link2
                    };
                    *link = crate::robot::Link {
                        mass,
                        com,
                        inertia_pivot,
                    };
                    r
                };
                bodies.push((set(1.0, 0.0, 0.0), None));
                bodies.push((set(1.0, 1.0, 0.0), Some(set(1.0, 0.0, 0.0))));
                bodies.push((set(0.0, 0.0, 1.0), None));
            }
        }
        let mut r = zero.clone();
        r.platform_mass = 1.0;
        bodies.push((r, None));
        let mut r = zero;
        r.platform_inertia = 1.0;
        bodies.push((r, None));
        let mech = std::array::from_fn(|j| {
            let a = robot.actuator(j);
            1.0 / (a.gear_ratio * a.efficiency * a.torque_constant)
        });
        InertialBasis { bodies, mech }
    }

    /// Y such that the mechanism currents at `m` are Y·π (A per unit of each parameter),
    /// `[6][INERTIAL]`.
    pub fn columns(&self, m: &MachineState) -> [[f64; INERTIAL]; 6] {
        let s = &m.sample;
        let zdd = m.zeta_ddot;
        let mut y = [[0.0; INERTIAL]; 6];
        for (p, (plus, minus)) in self.bodies.iter().enumerate() {
            let tau = |r: &Robot| {
                let d = inverse_dynamics(r, &s.kin, &s.j, &s.rates, &m.pose_ddot, &zdd);
                actuator_torques(r, &d.tau_g)
            };
            let mut t = tau(plus);
            if let Some(minus) = minus {
                let t0 = tau(minus);
                for j in 0..6 {
                    t[j] -= t0[j];
                }
            }
            for j in 0..6 {
                y[j][p] = t[j] * self.mech[j];
            }
        }
        y
    }
}

/// Degree of the Savitzky–Golay polynomial. Measured on synthetic records of 4096-qc encoders
/// at 5 ms with 10 mA current noise (model/tests/it/identify.rs): a cubic over 0.1 s leaves
/// 70–120 mA of θ residual from quantisation, degree 7 over 0.4 s about 12–18 mA.
pub const SG_ORDER: usize = 7;

/// Savitzky–Golay weights of a degree-[`SG_ORDER`] fit over 2m+1 samples h apart: the centre's value, first
/// and second derivatives, each a dot product with the window.
fn savitzky_golay(m: usize, h: f64) -> [Vec<f64>; 3] {
    let n = 2 * m + 1;
    let v = DMatrix::from_fn(n, SG_ORDER + 1, |r, c| {
        ((r as f64 - m as f64) * h).powi(c as i32)
    });
    let vt = v.transpose();
    let pinv = (&vt * &v)
        .try_inverse()
        .expect("the cubic design matrix of a window of ≥ 5 distinct points is invertible")
        * vt;
    [
        pinv.row(0).iter().copied().collect(),
        pinv.row(1).iter().copied().collect(),
        pinv.row(2).iter().map(|w| 2.0 * w).collect(),
    ]
}

/// A record made ready to fit: on a uniform grid, the window's edges left out.
struct Prepared {
    name: String,
    /// Per sample with a whole window: the joint state (the window's fit) and the measured
    /// currents (A).
    states: Vec<(JointState, [f64; 6])>,
    /// The window's low-pass (the fit's value weights), 2m+1 long: the regressor and the
    /// current go through it alike before the fit (parallel filtering).
    lowpass: Vec<f64>,
    /// Half the window, samples.
    m: usize,
}

impl Prepared {
    /// `x` (one value per state) through the low-pass: samples m..len−m of the states.
    fn filter<const N: usize>(&self, x: &[[f64; N]]) -> Vec<[f64; N]> {
        let m = self.m;
        (m..x.len().saturating_sub(m))
            .map(|k| {
                let mut out = [0.0; N];
                for (w, row) in self.lowpass.iter().zip(&x[k - m..=k + m]) {
                    for c in 0..N {
                        out[c] += w * row[c];
                    }
                }
                out
            })
            .collect()
    }
}

/// The record `r` (index `ri`) resampled on a uniform grid, with q̇, q̈ from the positions, or
/// the reason it is too poor to identify from.
fn prepare(robot: &Robot, r: &Recording, ri: usize, window: f64) -> Result<Prepared> {
    let field = |f: String| format!("records[{ri}].{f}");
    let bad = |f: String, v: String, why: String| Document::Record.invalid(field(f), v, why);
    let mut ch: [Option<&Channel>; 6] = [None; 6];
    for c in &r.channels {
        if !(1..=6).contains(&c.input) {
            return Err(bad(
                "samples[].input".into(),
                c.input.to_string(),
                "must be 1..=6".into(),
            ));
        }
        ch[c.input as usize - 1] = Some(c);
    }
    let mut cs = Vec::with_capacity(6);
    for (j, c) in ch.iter().enumerate() {
        let Some(c) = c else {
            return Err(bad(
                "samples".into(),
                format!("no input {}", j + 1),
                "identification needs position and current of all six inputs".into(),
            ));
        };
        let f = |what: &str| format!("samples[input {}].{what}", j + 1);
        if c.position.len() != c.t.len() || c.current.len() != c.t.len() {
            return Err(bad(
                f("position"),
                format!(
                    "{} positions, {} currents, {} times",
                    c.position.len(),
                    c.current.len(),
                    c.t.len()
                ),
                "needs one position and one current per time".into(),
            ));
        }
        if let Some(k) = (0..c.t.len()).find(|&k| {
            !(c.t[k].is_finite() && c.position[k].is_finite() && c.current[k].is_finite())
                || (k > 0 && c.t[k] <= c.t[k - 1])
        }) {
            return Err(bad(
                f("t"),
                format!("sample {k}"),
                "times must increase and every value be finite".into(),
            ));
        }
        let peak = robot.actuator(j).current_peak;
        let clipped = c
            .current
            .iter()
            .filter(|i| i.abs() >= CLIP_FRACTION * peak)
            .count();
        if clipped > 0 {
            return Err(bad(
                f("current"),
                format!("{clipped} samples at ≥ {:.2} A", CLIP_FRACTION * peak),
                format!(
                    "the drive's peak limit is {peak} A: clipped currents are not the mechanism's"
                ),
            ));
        }
        cs.push(c);
    }
    let t0 = cs.iter().map(|c| c.t[0]).fold(f64::NEG_INFINITY, f64::max);
    let t1 = cs
        .iter()
        .map(|c| *c.t.last().unwrap_or(&f64::NAN))
        .fold(f64::INFINITY, f64::min);
    let mut steps: Vec<f64> = cs[0].t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    let m = ((0.5 * window / dt).round() as usize).max(2);
    let n = if dt > 0.0 && t1 > t0 {
        ((t1 - t0) / dt + 1e-9).floor() as usize + 1
    } else {
        0
    };
    // one window for the derivatives, one more for the low-pass of the fit
    let used = n.saturating_sub(4 * m);
    if used < MIN_SAMPLES || (used as f64) * dt < MIN_DURATION {
        return Err(bad(
            "samples[].t".into(),
            format!("{used} samples over {:.3} s", used as f64 * dt),
            format!(
                "too short: identification needs ≥ {MIN_SAMPLES} samples over ≥ {MIN_DURATION} s \
                 beyond the {window} s window's edges"
            ),
        ));
    }
    // linear interpolation onto t0 + k·dt
    let grid = |c: &Channel, v: &[f64]| -> Vec<f64> {
        let mut out = Vec::with_capacity(n);
        let mut a = 0;
        for k in 0..n {
            let t = t0 + k as f64 * dt;
            while a + 2 < c.t.len() && c.t[a + 1] < t {
                a += 1;
            }
            let (ta, tb) = (c.t[a], c.t[(a + 1).min(c.t.len() - 1)]);
            let w = if tb > ta {
                ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push(v[a] + w * (v[(a + 1).min(v.len() - 1)] - v[a]));
        }
        out
    };
    let pos: Vec<Vec<f64>> = cs.iter().map(|c| grid(c, &c.position)).collect();
    let cur: Vec<Vec<f64>> = cs.iter().map(|c| grid(c, &c.current)).collect();
    let [w0, w1, w2] = savitzky_golay(m, dt);
    let mut states = Vec::with_capacity(n - 2 * m);
    let mut peak_rate = [0.0_f64; 6];
    for k in m..n - m {
        let mut js = JointState::default();
        let mut i = [0.0; 6];
        for j in 0..6 {
            let win = &pos[j][k - m..=k + m];
            let dot = |w: &[f64]| w.iter().zip(win).map(|(a, b)| a * b).sum::<f64>();
            js.q[j] = dot(&w0);
            js.qd[j] = dot(&w1);
            js.qdd[j] = dot(&w2);
            i[j] = cur[j][k];
            peak_rate[j] = peak_rate[j].max(js.qd[j].abs());
        }
        states.push((js, i));
    }
    for (j, rate) in peak_rate.iter().enumerate() {
        let vs = robot.actuator(j).friction_smoothing;
        if *rate < MIN_MOTION * vs {
            return Err(bad(
                format!("samples[input {}].position", j + 1),
                format!("largest |rate| {rate:.3e}"),
                format!(
                    "the input does not move (needs ≥ {MIN_MOTION}·v_s = {:.3e}): its friction \
                     cannot be identified",
                    MIN_MOTION * vs
                ),
            ));
        }
    }
    Ok(Prepared {
        name: r.name.clone(),
        states,
        lowpass: w0,
        m,
    })
}

/// The machine states along a prepared record (forward kinematics followed from sample to
/// sample), or which sample does not assemble.
fn machine_states(robot: &Robot, p: &Prepared, ri: usize) -> Result<Vec<MachineState>> {
    let mut out = Vec::with_capacity(p.states.len());
    let mut guess: Option<[f64; 3]> = None;
    for (k, (js, _)) in p.states.iter().enumerate() {
        let m = match guess {
            Some(g) => machine_state(robot, js, &g),
            None => start_guesses(robot).find_map(|g| machine_state(robot, js, &g)),
        };
        let Some(m) = m else {
            return Err(Document::Record.invalid(
                format!("records[{ri}].samples[].position"),
                format!("sample {k}: q = {:?}", js.q),
                "these joint positions do not assemble the robot (wrong robot document, or \
                 position offsets)",
            ));
        };
        guess = Some(m.pose);
        out.push(m);
    }
    Ok(out)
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

/// Which combinations of the standard inertial parameters the currents determine: a
/// representative per base parameter and each other parameter's coefficients on them.
pub struct BaseStructure {
    /// Standard-parameter index of each base parameter's representative.
    pub independent: Vec<usize>,
    /// P (r × [`INERTIAL`]): base parameters b = P·π.
    pub p: DMatrix<f64>,
    /// Parameters no current depends on.
    pub no_effect: Vec<usize>,
}

/// The order in which standard parameters are tried as base representatives: the platform,
/// then per chain the carriage, link 1's first moment and inertia, link 2's, then the masses
/// that usually only combine with those.
const PREFERENCE: [usize; INERTIAL] = [
    21, 22, 0, 2, 3, 5, 6, 1, 4, 7, 9, 10, 12, 13, 8, 11, 14, 16, 17, 19, 20, 15, 18,
];

impl BaseStructure {
    /// From the inertial columns at `states` with random rates (structural: the combinations
    /// hold whatever the motion, not only for this one). Greedy Gram–Schmidt in
    /// [`PREFERENCE`] order on unit-norm columns, a column dependent where less than 1e-7 of
    /// it is left; the coefficients of the dependent ones by least squares.
    pub fn new(robot: &Robot, basis: &InertialBasis, poses: &[(JointState, [f64; 3])]) -> Self {
        let mut rows: Vec<[f64; INERTIAL]> = Vec::new();
        let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            2.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        };
        for (js, guess) in poses {
            let mut j = *js;
            for v in j.qd.iter_mut().chain(j.qdd.iter_mut()) {
                *v = rnd();
            }
            if let Some(m) = machine_state(robot, &j, guess) {
                rows.extend(basis.columns(&m));
            }
        }
        let w = DMatrix::from_fn(rows.len(), INERTIAL, |r, c| rows[r][c]);
        let norms: Vec<f64> = (0..INERTIAL).map(|c| w.column(c).norm()).collect();
        let top = norms.iter().copied().fold(0.0, f64::max);
        let mut q: Vec<DVector<f64>> = Vec::new();
        let mut independent = Vec::new();
        let mut no_effect = Vec::new();
        for &c in PREFERENCE.iter() {
            if norms[c] <= 1e-12 * top {
                no_effect.push(c);
                continue;
            }
            let mut v = w.column(c) / norms[c];
            for _ in 0..2 {
                for b in &q {
                    let d = b.dot(&v);
                    v -= b * d;
                }
            }
            let left = v.norm();
            if left > 1e-7 {
                q.push(v / left);
                independent.push(c);
            }
        }
        let r = independent.len();
        let sel = DMatrix::from_fn(w.nrows(), r, |row, k| w[(row, independent[k])]);
        let svd = sel.clone().svd(true, true);
        let mut p = DMatrix::zeros(r, INERTIAL);
        for (k, &c) in independent.iter().enumerate() {
            p[(k, c)] = 1.0;
        }
        for c in 0..INERTIAL {
            if independent.contains(&c) || no_effect.contains(&c) {
                continue;
            }
            let beta = svd
                .solve(&w.column(c).into_owned(), 1e-12)
                .unwrap_or_else(|_| DVector::zeros(r));
            for k in 0..r {
                if beta[k].abs() > 1e-9 {
                    p[(k, c)] = beta[k];
                }
            }
        }
        BaseStructure {
            independent,
            p,
            no_effect,
        }
    }

    /// Base parameter k written as its combination of standard parameters.
    pub fn name(&self, k: usize) -> String {
        let names = inertial_names();
        let mut s = names[self.independent[k]].0.clone();
        for c in 0..INERTIAL {
            let b = self.p[(k, c)];
            if c != self.independent[k] && b != 0.0 {
                s.push_str(&format!(
                    " {} {:.6}·{}",
                    if b < 0.0 { "-" } else { "+" },
                    b.abs(),
                    names[c].0
                ));
            }
        }
        s
    }
}

/// The input's actuator path in the robot document (`chains[1].prismatic_actuator`).
fn actuator_path(j: usize) -> String {
    if j < 3 {
        format!("chains[{j}].revolute_actuator")
    } else {
        format!("chains[{}].prismatic_actuator", j - 3)
    }
}

/// Weighted least squares with unit-norm column scaling: the solution, its covariance
/// s²·(AᵀA)⁻¹ and the scaled matrix's condition number.
fn solve_scaled(a: &DMatrix<f64>, y: &DVector<f64>) -> (DVector<f64>, DMatrix<f64>, f64) {
    let (rows, cols) = a.shape();
    let d: Vec<f64> = (0..cols)
        .map(|c| {
            let n = a.column(c).norm();
            if n > 0.0 {
                1.0 / n
            } else {
                1.0
            }
        })
        .collect();
    let mut s = a.clone();
    for (c, dc) in d.iter().enumerate() {
        s.column_mut(c).scale_mut(*dc);
    }
    let svd = s.svd(true, true);
    let sv = &svd.singular_values;
    let (smax, smin) = (sv.max(), sv.min());
    let cond = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let xs = svd
        .solve(y, smax * 1e-13)
        .unwrap_or_else(|_| DVector::zeros(cols));
    let x = DVector::from_fn(cols, |c, _| xs[c] * d[c]);
    let resid = y - a * &x;
    let s2 = resid.norm_squared() / (rows.saturating_sub(cols)).max(1) as f64;
    let v_t = svd.v_t.as_ref().expect("V requested");
    // (AᵀA)⁻¹ = D·V·Σ⁻²·Vᵀ·D
    let mut cov = DMatrix::zeros(cols, cols);
    for a_ in 0..cols {
        for b in 0..cols {
            let mut acc = 0.0;
            for (k, sk) in sv.iter().enumerate() {
                if *sk > smax * 1e-13 {
                    acc += v_t[(k, a_)] * v_t[(k, b)] / (sk * sk);
                }
            }
            cov[(a_, b)] = s2 * d[a_] * d[b] * acc;
        }
    }
    (x, cov, cond)
}

/// Identifies `robot`'s friction (and, with `opts.inertial`, its inertial base parameters) from
/// the records `fit`; reports the current residual on those and on the unseen `check` records
/// before and after. Errors name the record and field that make it impossible (too short, an
/// input that does not move, clipped currents, joints that do not assemble the robot).
pub fn identify(
    robot: &Robot,
    fit: &[Recording],
    check: &[Recording],
    opts: &IdentifyOptions,
) -> Result<Identification> {
    if fit.is_empty() {
        return Err(Document::Record.invalid(
            "records",
            "none",
            "identification needs at least one record",
        ));
    }
    if !(opts.window.is_finite() && opts.window > 0.0) {
        return Err(Document::Record.invalid(
            "window",
            opts.window,
            "must be a positive number of seconds",
        ));
    }
    let mut prepared = Vec::with_capacity(fit.len() + check.len());
    for (ri, r) in fit.iter().chain(check.iter()).enumerate() {
        let p = prepare(robot, r, ri, opts.window)?;
        let m = machine_states(robot, &p, ri)?;
        prepared.push((p, m, ri < fit.len()));
    }
    let basis = opts.inertial.then(|| InertialBasis::new(robot));
    let structure = basis.as_ref().map(|b| {
        let all: Vec<(JointState, [f64; 3])> = prepared
            .iter()
            .filter(|(_, _, f)| *f)
            .flat_map(|(p, m, _)| p.states.iter().zip(m).map(|((js, _), m)| (*js, m.pose)))
            .collect();
        let step = (all.len() / 80).max(1);
        let poses: Vec<_> = all.into_iter().step_by(step).collect();
        BaseStructure::new(robot, b, &poses)
    });
    let nb = structure.as_ref().map_or(0, |s| s.independent.len());
    let ncol = 12 + nb;
    // per input and sample the regressor row and the measured less the known current, then
    // both through the window's low-pass (parallel filtering)
    const W: usize = 12 + INERTIAL + 1;
    let mut rows: Vec<(usize, Vec<f64>, f64)> = Vec::new();
    for (p, ms, fitted) in &prepared {
        if !fitted {
            continue;
        }
        let mut per_input: [Vec<[f64; W]>; 6] = std::array::from_fn(|_| Vec::new());
        for ((js, meas), m) in p.states.iter().zip(ms) {
            let y_in = basis.as_ref().map(|b| b.columns(m));
            for (j, seq) in per_input.iter_mut().enumerate() {
                let act = robot.actuator(j);
                let mut row = [0.0; W];
                row[2 * j] = (js.qd[j] / act.friction_smoothing).tanh();
                row[2 * j + 1] = js.qd[j];
                let known = match (&y_in, &structure) {
                    (Some(y), Some(st)) => {
                        for (k, &c) in st.independent.iter().enumerate() {
                            row[12 + k] = y[j][c];
                        }
                        m.sample.current_rotor[j]
                    }
                    _ => m.sample.current[j] + m.sample.current_rotor[j],
                };
                row[W - 1] = meas[j] - known;
                seq.push(row);
            }
        }
        for (j, seq) in per_input.iter().enumerate() {
            for f in p.filter(seq) {
                rows.push((j, f[..ncol].to_vec(), f[W - 1]));
            }
        }
    }
    let nrows = rows.len();
    let build = |w: &[f64; 6]| {
        let a = DMatrix::from_fn(nrows, ncol, |r, c| rows[r].1[c] * w[rows[r].0]);
        let y = DVector::from_fn(nrows, |r, _| rows[r].2 * w[rows[r].0]);
        (a, y)
    };
    // pass 1 unweighted; pass 2 weighted by each input's residual spread
    let (a, y) = build(&[1.0; 6]);
    let (x1, _, _) = solve_scaled(&a, &y);
    let res = &y - &a * &x1;
    let mut ss = [0.0; 6];
    let mut cnt = [0usize; 6];
    for (r, (j, _, _)) in rows.iter().enumerate() {
        ss[*j] += res[r] * res[r];
        cnt[*j] += 1;
    }
    let w: [f64; 6] =
        std::array::from_fn(|j| 1.0 / (ss[j] / cnt[j].max(1) as f64).sqrt().max(1e-6));
    let (a, y) = build(&w);
    let (x, cov, cond) = solve_scaled(&a, &y);
    let se = |c: usize| cov[(c, c)].max(0.0).sqrt();

    let mut estimates = Vec::with_capacity(ncol);
    let mut notes = Vec::new();
    let mut spec = robot.spec().clone();
    for j in 0..6 {
        let act = robot.actuator(j);
        let path = actuator_path(j);
        let unit_v = if j < 3 { "A/(rad/s)" } else { "A/(m/s)" };
        for (c, what, unit, nominal) in [
            (2 * j, "coulomb", "A", act.coulomb),
            (2 * j + 1, "viscous", unit_v, act.viscous),
        ] {
            let est = x[c];
            estimates.push(Estimate {
                name: format!("{path}.{what}"),
                unit: unit.into(),
                nominal,
                estimate: est,
                std_error: se(c),
                poorly_excited: se(c) > POORLY_EXCITED * est.abs(),
            });
            let value = if est < 0.0 {
                notes.push(format!(
                    "{path}.{what} fitted {est:.4e} {unit} < 0 (not physical): written as 0"
                ));
                0.0
            } else {
                est
            };
            let ch = &mut spec.chains[if j < 3 { j } else { j - 3 }];
            let a = if j < 3 {
                &mut ch.revolute_actuator
            } else {
                &mut ch.prismatic_actuator
            };
            if what == "coulomb" {
                a.coulomb = Some(value);
            } else {
                a.viscous = Some(value);
            }
        }
    }
    let mut identifiability = Vec::new();
    if let Some(st) = &structure {
        let names = inertial_names();
        let nominal = inertial_parameters(robot);
        let pn = DVector::from_column_slice(&nominal);
        let b_nom = &st.p * &pn;
        let b_hat = DVector::from_fn(nb, |k, _| x[12 + k]);
        for k in 0..nb {
            estimates.push(Estimate {
                name: st.name(k),
                unit: names[st.independent[k]].1.into(),
                nominal: b_nom[k],
                estimate: b_hat[k],
                std_error: se(12 + k),
                poorly_excited: se(12 + k) > POORLY_EXCITED * b_hat[k].abs(),
            });
        }
        for (c, (name, _)) in names.iter().enumerate() {
            let (status, base) = if st.no_effect.contains(&c) {
                ("no_effect", None)
            } else if let Some(k) = st.independent.iter().position(|&i| i == c) {
                ("base", Some(st.name(k)))
            } else {
                let k = (0..nb)
                    .max_by(|&a, &b| st.p[(a, c)].abs().total_cmp(&st.p[(b, c)].abs()))
                    .unwrap_or(0);
                ("combined", (nb > 0).then(|| st.name(k)))
            };
            identifiability.push(Identifiability {
                parameter: name.clone(),
                status: status.into(),
                base,
            });
        }
        // the least change of the standard parameters (relative to their size) that gives the
        // fitted base parameters: unidentifiable directions stay as given
        let scale = DMatrix::from_diagonal(&DVector::from_fn(INERTIAL, |c, _| {
            nominal[c].abs().max(1e-6)
        }));
        let ps = &st.p * &scale;
        let gram = &ps * ps.transpose();
        let delta = gram
            .clone()
            .try_inverse()
            .map(|g| &scale * ps.transpose() * g * (&b_hat - &b_nom));
        let applied = delta.and_then(|d| {
            let pi: Vec<f64> = (0..INERTIAL).map(|c| nominal[c] + d[c]).collect();
            let mut s2 = spec.clone();
            for (i, ch) in s2.chains.iter_mut().enumerate() {
                let b = 7 * i;
                ch.carriage.mass = pi[b];
                for (l, link) in [&mut ch.link1, &mut ch.link2].into_iter().enumerate() {
                    let (m, h, ip) = (pi[b + 1 + 3 * l], pi[b + 2 + 3 * l], pi[b + 3 + 3 * l]);
                    link.mass = m;
                    link.com = if m != 0.0 { h / m } else { f64::NAN };
                    link.inertia_cm = ip - m * link.com * link.com;
                }
            }
            s2.platform.mass = pi[21];
            s2.platform.inertia = pi[22];
            match Robot::from_spec(s2.clone()) {
                Ok(_) => Some(s2),
                Err(e) => {
                    notes.push(format!(
                        "the fitted inertial parameters are not physical ({e}): the calibrated \
                         robot keeps the given inertial parameters"
                    ));
                    None
                }
            }
        });
        if let Some(s2) = applied {
            spec = s2;
        }
    }
    // the document says what it is: plans and the review page show the name they used
    let base = robot.name.clone().unwrap_or_else(|| "robot".into());
    spec.name = Some(if base.ends_with("(calibrated)") {
        base
    } else {
        format!("{base} (calibrated)")
    });
    let calibrated = Robot::from_spec(spec.clone())?;
    let mut records = Vec::with_capacity(prepared.len());
    for (p, ms, fitted) in &prepared {
        // measured, predicted before and after, per sample; compared through the low-pass
        let mut series: Vec<[f64; 18]> = Vec::with_capacity(p.states.len());
        for ((js, meas), m) in p.states.iter().zip(ms) {
            let before = predicted_currents(robot, m, &js.qd);
            let after = machine_state(&calibrated, js, &m.pose)
                .map(|m2| predicted_currents(&calibrated, &m2, &js.qd))
                .unwrap_or([f64::NAN; 6]);
            let mut row = [0.0; 18];
            row[..6].copy_from_slice(meas);
            row[6..12].copy_from_slice(&before);
            row[12..].copy_from_slice(&after);
            series.push(row);
        }
        let filtered = p.filter(&series);
        let mut sq = [[0.0; 6]; 4];
        for (k, f) in filtered.iter().enumerate() {
            let raw = &series[k + p.m];
            for j in 0..6 {
                sq[0][j] += (f[j] - f[6 + j]).powi(2);
                sq[1][j] += (f[j] - f[12 + j]).powi(2);
                sq[2][j] += (raw[j] - f[j]).powi(2);
                sq[3][j] += (raw[j] - raw[12 + j]).powi(2);
            }
        }
        let n = filtered.len().max(1) as f64;
        let rms = |v: &[f64; 6]| v.iter().map(|s| (s / n).sqrt()).collect();
        records.push(RecordFit {
            name: p.name.clone(),
            fitted: *fitted,
            samples: filtered.len(),
            rms_before: rms(&sq[0]),
            rms_after: rms(&sq[1]),
            rms_high: rms(&sq[2]),
            rms_after_raw: rms(&sq[3]),
        });
    }
    Ok(Identification {
        robot: spec,
        estimates,
        condition_number: cond,
        rows: nrows,
        identifiability,
        records,
        notes,
    })
}
