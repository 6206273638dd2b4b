//! The part of a plan (service/docs/INTERFACE.md "Result (a plan)") the agent executes, read leniently from
//! the JSON as received (extra fields are ignored; the hash covers the whole document), plus a
//! generator of smooth test plans.

use crate::config::Input;
use crate::error::{Error, Result};
use serde_json::{json, Value};

/// Per-sample input trajectories of a plan. `t` has N+1 samples; every other array has N+1
/// rows of 3 (θ, ζ) or n = 3/6 columns (currents).
#[derive(Clone, Debug)]
pub struct Plan {
    /// Sample times, s (t₀ = 0).
    pub t: Vec<f64>,
    /// θ1..θ3, rad.
    pub theta: Vec<[f64; 3]>,
    /// θ̇, rad/s.
    pub theta_dot: Vec<[f64; 3]>,
    /// θ̈, rad/s².
    pub theta_ddot: Vec<[f64; 3]>,
    /// ζ1..ζ3, m.
    pub zeta: Vec<[f64; 3]>,
    /// ζ̇, m/s.
    pub zeta_dot: Vec<[f64; 3]>,
    /// ζ̈, m/s².
    pub zeta_ddot: Vec<[f64; 3]>,
    /// Predicted motor current, mechanism + rotor + friction parts, A (θ1..θ3, ζ1..ζ3; zeros
    /// if absent).
    pub current: Vec<[f64; 6]>,
    /// The plan's own `feasible` flag (absent = true).
    pub feasible: bool,
}

fn rows3(v: &Value, name: &str, n: usize) -> Result<Vec<[f64; 3]>> {
    let a = v
        .get(name)
        .and_then(Value::as_array)
        .ok_or_else(|| Error::Plan(format!("missing array `{name}`")))?;
    if a.len() != n {
        return Err(Error::Plan(format!(
            "`{name}` has {} rows, `t` has {n}",
            a.len()
        )));
    }
    a.iter()
        .enumerate()
        .map(|(k, r)| {
            let r = r.as_array().filter(|r| r.len() == 3).ok_or_else(|| {
                Error::Plan(format!("`{name}[{k}]` must be an array of 3 numbers"))
            })?;
            let mut o = [0.0; 3];
            for (j, x) in r.iter().enumerate() {
                o[j] = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    Error::Plan(format!("`{name}[{k}][{j}]` is not a finite number"))
                })?;
            }
            Ok(o)
        })
        .collect()
}

fn currents(v: &Value, name: &str, n: usize) -> Result<Option<Vec<[f64; 6]>>> {
    let Some(a) = v.get(name).and_then(Value::as_array) else {
        return Ok(None);
    };
    if a.len() != n {
        return Err(Error::Plan(format!(
            "`{name}` has {} rows, `t` has {n}",
            a.len()
        )));
    }
    a.iter()
        .enumerate()
        .map(|(k, r)| {
            let r = r
                .as_array()
                .filter(|r| r.len() == 6 || r.len() == 3)
                .ok_or_else(|| Error::Plan(format!("`{name}[{k}]` must have 3 or 6 columns")))?;
            let mut o = [0.0; 6];
            for (j, x) in r.iter().enumerate() {
                o[j] = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    Error::Plan(format!("`{name}[{k}][{j}]` is not a finite number"))
                })?;
            }
            Ok(o)
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

impl Plan {
    /// Reads a plan document. Errors name the offending field.
    pub fn from_json(v: &Value) -> Result<Self> {
        let t: Vec<f64> = v
            .get("t")
            .and_then(Value::as_array)
            .ok_or_else(|| Error::Plan("missing array `t`".into()))?
            .iter()
            .enumerate()
            .map(|(k, x)| {
                x.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| Error::Plan(format!("`t[{k}]` is not a finite number")))
            })
            .collect::<Result<_>>()?;
        let n = t.len();
        if n < 2 {
            return Err(Error::Plan("a plan needs at least 2 samples".into()));
        }
        let mech = currents(v, "current", n)?;
        let rotor = currents(v, "current_rotor", n)?;
        // present when the planning robot has friction (model/docs/MODEL.md §4)
        let friction = currents(v, "current_friction", n)?;
        let current = (0..n)
            .map(|k| {
                let mut c = [0.0; 6];
                for (j, cj) in c.iter_mut().enumerate() {
                    *cj = mech.as_ref().map_or(0.0, |m| m[k][j])
                        + rotor.as_ref().map_or(0.0, |r| r[k][j])
                        + friction.as_ref().map_or(0.0, |f| f[k][j]);
                }
                c
            })
            .collect();
        Ok(Self {
            theta: rows3(v, "theta", n)?,
            theta_dot: rows3(v, "theta_dot", n)?,
            theta_ddot: rows3(v, "theta_ddot", n)?,
            zeta: rows3(v, "zeta", n)?,
            zeta_dot: rows3(v, "zeta_dot", n)?,
            zeta_ddot: rows3(v, "zeta_ddot", n)?,
            current,
            feasible: v.get("feasible").and_then(Value::as_bool).unwrap_or(true),
            t,
        })
    }

    /// Number of samples (N+1).
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Always false (a plan has ≥ 2 samples).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Duration, s.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1] - self.t[0]
    }

    /// (position, velocity, acceleration) of `input` at sample `k`, SI.
    pub fn sample(&self, input: Input, k: usize) -> (f64, f64, f64) {
        let c = input.chain();
        if input.is_prismatic() {
            (self.zeta[k][c], self.zeta_dot[k][c], self.zeta_ddot[k][c])
        } else {
            (
                self.theta[k][c],
                self.theta_dot[k][c],
                self.theta_ddot[k][c],
            )
        }
    }

    /// Position of `input` at time `t` s (cubic Hermite between samples; clamped at the ends).
    pub fn position_at(&self, input: Input, t: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return self.sample(input, 0).0;
        }
        if t >= self.t[n - 1] {
            return self.sample(input, n - 1).0;
        }
        let k = self
            .t
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (p0, v0, _) = self.sample(input, k);
        let (p1, v1, _) = self.sample(input, k + 1);
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * p0
            + (s3 - 2.0 * s2 + s) * h * v0
            + (-2.0 * s3 + 3.0 * s2) * p1
            + (s3 - s2) * h * v1
    }
}

impl Plan {
    /// Smallest and largest position of `input` over [a, b] s (a ≤ b) on the same cubic Hermite
    /// curve as [`Plan::position_at`], exactly: per segment the extremes are at the ends of its
    /// part of [a, b] or where the cubic's derivative vanishes inside. No allocation.
    pub fn position_range(&self, input: Input, a: f64, b: f64) -> (f64, f64) {
        let (pa, pb) = (self.position_at(input, a), self.position_at(input, b));
        let (mut lo, mut hi) = (pa.min(pb), pa.max(pb));
        let n = self.t.len();
        let first = self.t.partition_point(|&x| x <= a).saturating_sub(1);
        for k in first..n - 1 {
            let (t0, t1) = (self.t[k], self.t[k + 1]);
            if t0 >= b {
                break;
            }
            let h = t1 - t0;
            let (p0, v0, _) = self.sample(input, k);
            let (p1, v1, _) = self.sample(input, k + 1);
            // d/ds of the Hermite cubic = qa s² + qb s + qc on s ∈ [0, 1]
            let qa = 6.0 * p0 + 3.0 * h * v0 - 6.0 * p1 + 3.0 * h * v1;
            let qb = -6.0 * p0 - 4.0 * h * v0 + 6.0 * p1 - 2.0 * h * v1;
            let qc = h * v0;
            let (s_lo, s_hi) = (((a - t0) / h).max(0.0), ((b - t0) / h).min(1.0));
            let mut roots = [f64::NAN; 2];
            if qa.abs() > 1e-15 * (qb.abs() + qc.abs()).max(f64::MIN_POSITIVE) {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    let r = disc.sqrt();
                    roots = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)];
                }
            } else if qb != 0.0 {
                roots[0] = -qc / qb;
            }
            for s in roots {
                if s > s_lo && s < s_hi {
                    let p = self.position_at(input, t0 + s * h);
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
            // sample points inside [a, b] are segment ends
            if t1 > a && t1 < b {
                lo = lo.min(p1);
                hi = hi.max(p1);
            }
        }
        (lo, hi)
    }

    /// Distance from `q` to the positions of `input` over [a, b] s: 0 when the curve passes
    /// through `q` there.
    pub fn distance_over(&self, input: Input, q: f64, a: f64, b: f64) -> f64 {
        let (lo, hi) = self.position_range(input, a, b.max(a));
        (lo - q).max(q - hi).max(0.0)
    }
}

/// A smooth rest-to-rest test plan in the service/docs/INTERFACE.md shape: `samples` samples at `dt` s,
/// each θ and ζ following a quintic from its start to start + amplitude (θ: 0.10, 0.20, −0.15
/// rad from 0; ζ: 0.03, −0.04, 0.05 m from 0.01, −0.01, 0.0). Currents are a simple inertial
/// estimate (A), so the limit check has something real to check.
pub fn example_plan(samples: usize, dt: f64) -> Value {
    let n = samples.max(2);
    let tf = dt * (n - 1) as f64;
    let th0 = [0.0, 0.0, 0.0];
    let th_a = [0.10, 0.20, -0.15];
    let z0 = [0.01, -0.01, 0.0];
    let z_a = [0.03, -0.04, 0.05];
    let q = |s: f64| 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
    let dq = |s: f64| (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / tf;
    let ddq = |s: f64| (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / (tf * tf);
    let mut t = Vec::new();
    let (mut th, mut thd, mut thdd, mut z, mut zd, mut zdd, mut cur) =
        (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let tk = dt * k as f64;
        let s = (tk / tf).clamp(0.0, 1.0);
        t.push(tk);
        th.push((0..3).map(|i| th0[i] + th_a[i] * q(s)).collect::<Vec<_>>());
        thd.push((0..3).map(|i| th_a[i] * dq(s)).collect::<Vec<_>>());
        thdd.push((0..3).map(|i| th_a[i] * ddq(s)).collect::<Vec<_>>());
        z.push((0..3).map(|i| z0[i] + z_a[i] * q(s)).collect::<Vec<_>>());
        zd.push((0..3).map(|i| z_a[i] * dq(s)).collect::<Vec<_>>());
        zdd.push((0..3).map(|i| z_a[i] * ddq(s)).collect::<Vec<_>>());
        let mut c: Vec<f64> = (0..3).map(|i| 0.2 * th_a[i] * ddq(s)).collect();
        c.extend((0..3).map(|i| 8.0 * z_a[i] * ddq(s)));
        cur.push(c);
    }
    let zeros: Vec<Vec<f64>> = vec![vec![0.0; 6]; n];
    json!({
        "strategy": "two_stage",
        "feasible": true,
        "violations": [],
        "t": t,
        "pose": vec![vec![0.0, 0.0, 0.0]; n],
        "theta": th, "theta_dot": thd, "theta_ddot": thdd,
        "zeta": z, "zeta_dot": zd, "zeta_ddot": zdd,
        "beta": vec![vec![0.0, 0.0, 0.0]; n],
        "current": cur,
        "current_rotor": zeros,
        "cost": 0.0,
        "solver": {"status": "test-plan", "iterations": 0, "evaluations": 0, "wall_time_s": 0.0},
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact range against a dense sampling of the same curve, over windows inside one
    /// segment, across several, at the ends and beyond them.
    #[test]
    fn position_range_matches_dense_sampling() {
        // ζ1 oscillates (3 Hz, 10 mm), so windows around t = 1/12, 3/12 s hold interior extremes
        // of the cubic that no sample hits.
        let mut v = example_plan(261, 0.005);
        for k in 0..261 {
            let t = k as f64 * 0.005;
            let w = std::f64::consts::TAU * 3.0;
            v["zeta"][k][0] = serde_json::json!(0.01 * (w * t + 0.1).sin());
            v["zeta_dot"][k][0] = serde_json::json!(0.01 * w * (w * t + 0.1).cos());
        }
        let p = Plan::from_json(&v).unwrap();
        let mut worst: f64 = 0.0;
        for input in Input::ALL {
            for &(a, b) in &[
                (0.1001, 0.1013),
                (0.3, 0.3149),
                (0.0, 0.02),
                (-0.01, 0.004),
                (1.29, 1.4),
                (0.6512, 0.6512),
                (0.2, 0.9),
                (0.0751, 0.0782),
                (0.2430, 0.2470),
            ] {
                let (lo, hi) = p.position_range(input, a, b);
                let m = 20_000;
                let (mut dlo, mut dhi) = (f64::INFINITY, f64::NEG_INFINITY);
                for i in 0..=m {
                    let x = p.position_at(input, a + (b - a) * i as f64 / m as f64);
                    dlo = dlo.min(x);
                    dhi = dhi.max(x);
                }
                // the exact range contains the samples and is no wider than sampling resolves
                assert!(
                    lo <= dlo + 1e-15 && hi >= dhi - 1e-15,
                    "{input:?} [{a}, {b}]"
                );
                worst = worst.max((dlo - lo).max(hi - dhi));
                let mid = p.position_at(input, 0.5 * (a + b));
                assert_eq!(p.distance_over(input, mid, a, b), 0.0);
                assert!((p.distance_over(input, hi + 1e-3, a, b) - 1e-3).abs() < 1e-12);
            }
        }
        assert!(worst < 1e-9, "range wider than the curve by {worst}");
    }

    #[test]
    fn example_plan_parses_and_interpolates() {
        let v = example_plan(261, 0.005);
        let p = Plan::from_json(&v).unwrap();
        assert_eq!(p.len(), 261);
        assert!((p.duration() - 1.3).abs() < 1e-12);
        let (z, _, _) = p.sample(Input::Zeta3, 260);
        assert!((z - 0.05).abs() < 1e-12);
        let mid = p.position_at(Input::Theta2, 0.65);
        assert!((mid - 0.1).abs() < 1e-6, "{mid}");
    }

    #[test]
    fn shape_errors_name_the_field() {
        let mut v = example_plan(5, 0.005);
        v["zeta_dot"][3] = json!([1.0, 2.0]);
        let e = Plan::from_json(&v).unwrap_err().to_string();
        assert!(e.contains("zeta_dot[3]"), "{e}");
        let mut v = example_plan(5, 0.005);
        v["theta"] = json!([[0, 0, 0]]);
        assert!(Plan::from_json(&v)
            .unwrap_err()
            .to_string()
            .contains("`theta` has 1 rows"));
    }
}
