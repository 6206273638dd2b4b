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

//!
//! The module's parts: [`state`] (the machine at a measured joint state, and the model's
//! current there), [`regressor`] (the inertial columns and the base parameters), `signals`
//! (records on a grid, derivatives, the low-pass) and `fit` (weighted least squares).

mod fit;
pub mod regressor;
mod signals;
pub mod state;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{Document, Result};
use crate::robot::{Robot, RobotSpec};

use fit::solve_scaled;
pub use regressor::{inertial_names, inertial_parameters, BaseStructure, InertialBasis, INERTIAL};
pub use signals::SG_ORDER;
use signals::{machine_states, prepare};
pub use state::{
    ideal_record, machine_state, machine_state_near, predicted_currents, JointState, MachineState,
};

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

/// The input's actuator path in the robot document (`chains[1].prismatic_actuator`).
fn actuator_path(j: usize) -> String {
    if j < 3 {
        format!("chains[{j}].revolute_actuator")
    } else {
        format!("chains[{}].prismatic_actuator", j - 3)
    }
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
    // low-passed rows within a window share their errors: the window leaves about degree + 1
    // independent values, so least squares' standard errors, which count every row as one,
    // are too small by √d (d rows per independent value)
    let d = prepared
        .iter()
        .map(|(p, _, _)| (2 * p.m + 1) as f64 / (SG_ORDER + 1) as f64)
        .fold(1.0, f64::max);
    let se = |c: usize| (cov[(c, c)].max(0.0) * d).sqrt();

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
