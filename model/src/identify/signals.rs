//! Records made ready to fit: resampled on a uniform grid, positions differentiated by a
//! Savitzky–Golay fit, the window's low-pass for parallel filtering, the refusals of records too
//! poor to identify from, and the machine states along a record.

use nalgebra::DMatrix;

use super::state::{machine_state_near, JointState, MachineState};
use super::{Channel, Recording, CLIP_FRACTION, MIN_DURATION, MIN_MOTION, MIN_SAMPLES};
use crate::error::{Document, Result};
use crate::robot::Robot;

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
pub(super) struct Prepared {
    pub(super) name: String,
    /// Per sample with a whole window: the joint state (the window's fit) and the measured
    /// currents (A).
    pub(super) states: Vec<(JointState, [f64; 6])>,
    /// The window's low-pass (the fit's value weights), 2m+1 long: the regressor and the
    /// current go through it alike before the fit (parallel filtering).
    pub(super) lowpass: Vec<f64>,
    /// Half the window, samples.
    pub(super) m: usize,
}

impl Prepared {
    /// `x` (one value per state) through the low-pass: samples m..len−m of the states.
    pub(super) fn filter<const N: usize>(&self, x: &[[f64; N]]) -> Vec<[f64; N]> {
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
pub(super) fn prepare(robot: &Robot, r: &Recording, ri: usize, window: f64) -> Result<Prepared> {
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
pub(super) fn machine_states(robot: &Robot, p: &Prepared, ri: usize) -> Result<Vec<MachineState>> {
    let mut out = Vec::with_capacity(p.states.len());
    let mut guess: Option<[f64; 3]> = None;
    for (k, (js, _)) in p.states.iter().enumerate() {
        let m = machine_state_near(robot, js, guess);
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
