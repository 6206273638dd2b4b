//! The plan of a carriage trajectory: every sample's quantities written into the [`Plan`]'s
//! traces, the task aggregates (means of φ1..φ5, φ6, the cost, peak and RMS currents) and the
//! violations found by [`Feasibility`].

use crate::carriage::Carriage;
use crate::kinematics::chain_angles;
use crate::plan::{MetricSummary, MetricTraces, Plan, SolverReport};
use crate::robot::Robot;
use crate::rows::Rows;
use crate::settings::{CurrentCheck, Settings};
use crate::task::Task;

use super::feasibility::Feasibility;
use super::lanes::{LaneIn, LaneOut, W};
use super::sample::Sample;
use super::Evaluator;

/// Running task aggregates of the samples that have quantities.
#[derive(Debug, Clone)]
struct Totals {
    /// Σ φ1..φ5 over the samples.
    sums: [f64; 5],
    /// max ‖τ‖∞ (N·m).
    max_tau: f64,
    /// max κ(A′).
    max_cond_a: f64,
    /// Per input: largest |checked current| (A) and its sample, `[n]`.
    peak: Vec<(f64, usize)>,
    /// Per input: Σ I² (A²), `[n]`.
    sq: Vec<f64>,
    /// Per input: largest |q̇| and |q̈| (rad/s, m/s; rad/s², m/s²) and their samples, `[n]`.
    rate: Vec<[(f64, usize); 2]>,
    /// θ and β of the previous sample with quantities (rad), to unwrap against.
    last_angles: Option<([f64; 3], [f64; 3])>,
}

impl Totals {
    fn new(inputs: usize) -> Self {
        Totals {
            sums: [0.0; 5],
            max_tau: 0.0,
            max_cond_a: 0.0,
            peak: vec![(0.0, 0); inputs],
            sq: vec![0.0; inputs],
            rate: vec![[(0.0, 0); 2]; inputs],
            last_angles: None,
        }
    }

    /// Write sample `k` into the plan's traces and add it to the aggregates. `unit` holds the
    /// angles of its unit vectors u(θᵢ), u(βᵢ) in (−π, π] ([`unit_angles`]), rad.
    fn record(
        &mut self,
        robot: &Robot,
        p: &mut Plan,
        k: usize,
        s: &Sample,
        unit: &[(f64, f64); 3],
        settings: &Settings,
    ) {
        let ni = self.sq.len();
        // angles continuous along the task (unwrapped against the previous valid sample), so
        // that a drive fed the plan never sees a 2π jump. Only the first valid sample's branch
        // depends on how an angle is written (θᵢ = atan2(ρ) + σᵢ·acos(x) lies in (−2π, 2π]);
        // every later one is unwrapped, so the angles of u(θᵢ), u(βᵢ) give the same trace.
        for i in 0..3 {
            let (theta, beta) = match self.last_angles {
                None => chain_angles(&robot.chains[i], &s.kin.chains[i]),
                Some((t, b)) => (unwrap(unit[i].0, Some(t[i])), unwrap(unit[i].1, Some(b[i]))),
            };
            p.theta[k][i] = theta;
            p.beta[k][i] = beta;
        }
        self.last_angles = Some((p.theta[k], p.beta[k]));
        p.theta_dot[k] = s.rates.theta_dot;
        p.theta_ddot[k] = s.rates.theta_ddot;
        p.metrics.phi1[k] = s.phi[0];
        p.metrics.phi2[k] = s.phi[1];
        p.metrics.phi3[k] = s.phi[2];
        p.metrics.phi4[k] = s.phi[3];
        p.metrics.phi5[k] = s.phi[4];
        p.metrics.cond_j[k] = s.cond_j;
        p.metrics.det_a[k] = s.kin.det_a;
        for m in 0..5 {
            self.sums[m] += s.phi[m];
        }
        self.max_cond_a = self.max_cond_a.max(s.cond_a);
        self.max_tau = self.max_tau.max(-s.phi6(ni));
        p.torque[k].copy_from_slice(&s.torque[..ni]);
        p.current[k].copy_from_slice(&s.current[..ni]);
        p.current_rotor[k].copy_from_slice(&s.current_rotor[..ni]);
        for (j, r) in self.rate.iter_mut().enumerate() {
            let (qd, qdd) = if j < 3 {
                (s.rates.theta_dot[j], s.rates.theta_ddot[j])
            } else {
                (p.zeta_dot[k][j - 3], p.zeta_ddot[k][j - 3])
            };
            for (slot, v) in r.iter_mut().zip([qd, qdd]) {
                if v.abs() > slot.0 {
                    *slot = (v.abs(), k);
                }
            }
        }
        // friction at this sample's joint rates, where the plan carries it (the same
        // Actuator::friction_current as the cost pass)
        if let Some(fr) = p.current_friction.as_mut() {
            for j in 0..ni {
                let qd = if j < 3 {
                    s.rates.theta_dot[j]
                } else {
                    p.zeta_dot[k][j - 3]
                };
                fr[k][j] = robot.actuator(j).friction_current(qd);
            }
        }
        let total_too = settings.current_check == CurrentCheck::Total;
        for (j, (peak, sq)) in self.peak.iter_mut().zip(self.sq.iter_mut()).enumerate() {
            let mut total = if total_too {
                s.current[j] + s.current_rotor[j]
            } else {
                s.current[j]
            };
            if let Some(fr) = &p.current_friction {
                total += fr[k][j];
            }
            if total.abs() > peak.0 {
                *peak = (total.abs(), k);
            }
            *sq += total * total;
        }
    }
}

impl Evaluator<'_> {
    /// A full plan for `carriage` on `task` (solver report: `evaluated`; callers overwrite it).
    /// Shapes as [`Plan`]: one row per task sample, n = [`Self::inputs`] columns of torques and
    /// currents. Every violation is reported; the plan is never an error.
    pub fn plan(
        &self,
        task: &Task,
        carriage: &Carriage,
        settings: &Settings,
        strategy: &str,
    ) -> Plan {
        let n = task.len();
        let mut p = self.blank_plan(task, carriage, strategy);
        if settings.include_friction && self.robot.has_friction() {
            p.current_friction = Some(Rows::filled(n, self.inputs(), f64::NAN));
        }
        let mut feasibility = Feasibility::new();
        let mut totals = Totals::new(self.inputs());
        let mut s = Sample::blank();
        // the redundant machine W samples at a time (lanes, bit for bit the scalar path), each
        // lane the lanes hand back and the 3RRR by the scalar path
        let redundant = self.actuation.is_redundant();
        let mut input = LaneIn::zeros();
        let mut out = LaneOut::blank();
        let mut k0 = 0;
        while k0 < n {
            let m = if redundant { W.min(n - k0) } else { 1 };
            if redundant {
                for l in 0..W {
                    let i = (k0 + l).min(n - 1);
                    input.set(
                        l,
                        &task.pose[i],
                        &task.pose_dot[i],
                        &task.pose_ddot[i],
                        &p.zeta[i],
                        &p.zeta_dot[i],
                        &p.zeta_ddot[i],
                    );
                }
                self.lanes_full(&input, &mut out);
            }
            let lane_units = if redundant {
                lane_unit_angles(&out)
            } else {
                [[(0.0, 0.0); 3]; W]
            };
            for l in 0..m {
                let k = k0 + l;
                let t = task.time(k);
                let z = p.zeta[k];
                if redundant {
                    feasibility.check_travel(self.robot, k, t, &z);
                }
                let from_lanes = redundant && out.ok[l];
                let filled = if from_lanes {
                    self.lane_sample_for_plan(&out, l, &p.zeta_ddot[k], &mut s);
                    Ok(())
                } else {
                    self.fill(
                        &task.pose[k],
                        &task.pose_dot[k],
                        &task.pose_ddot[k],
                        &z,
                        &p.zeta_dot[k],
                        &p.zeta_ddot[k],
                        true,
                        &mut s,
                    )
                };
                match filled {
                    Ok(()) => {
                        feasibility.check_singularities(&s, settings, k, t);
                        let units = if from_lanes {
                            lane_units[l]
                        } else {
                            unit_angles(&s)
                        };
                        totals.record(self.robot, &mut p, k, &s, &units, settings);
                    }
                    Err(issue) => feasibility.sample_issue(issue, k, t, &p.pose[k]),
                }
            }
            k0 += m;
        }
        let ni = self.inputs();
        let mut max_current = vec![f64::NAN; ni];
        let mut rms_current = vec![f64::NAN; ni];
        for j in 0..ni {
            max_current[j] = totals.peak[j].0;
            rms_current[j] = (totals.sq[j] / n as f64).sqrt();
            feasibility.check_current(self.robot, task, j, totals.peak[j], rms_current[j]);
            feasibility.check_rates(self.robot, task, j, totals.rate[j]);
        }
        let (violations, singular) = feasibility.finish();
        let c = settings.weights.as_array();
        let means: [f64; 5] = std::array::from_fn(|m| totals.sums[m] / n as f64);
        p.phi6 = if singular { f64::NAN } else { -totals.max_tau };
        p.cost = if singular {
            f64::NEG_INFINITY
        } else {
            let mut phi = c[5] * p.phi6;
            for m in 0..5 {
                phi += c[m] * means[m];
            }
            if phi.is_nan() {
                f64::NEG_INFINITY
            } else {
                phi
            }
        };
        let nanif = |v: f64| if singular { f64::NAN } else { v };
        p.summary = MetricSummary {
            phi1: nanif(means[0]),
            phi2: nanif(means[1]),
            phi3: nanif(means[2]),
            phi4: nanif(means[3]),
            phi5: nanif(means[4]),
            phi6: p.phi6,
            max_cond_a: if singular && totals.max_cond_a == 0.0 {
                f64::NAN
            } else {
                totals.max_cond_a
            },
            max_current,
            rms_current,
        };
        p.feasible = violations.is_empty();
        p.violations = violations;
        p
    }

    /// The plan's skeleton: the task and the carriage trajectory (ζ̇ = ζ̈ = 0 when
    /// [`super::Actuation::Locked`]), every per-sample quantity NaN until a sample fills it.
    fn blank_plan(&self, task: &Task, carriage: &Carriage, strategy: &str) -> Plan {
        let n = task.len();
        let ni = self.inputs();
        let nan3 = [f64::NAN; 3];
        let redundant = self.actuation.is_redundant();
        Plan {
            strategy: strategy.to_string(),
            robot_name: self.robot.name.clone(),
            task_name: task.name.clone(),
            feasible: true,
            violations: Vec::new(),
            sample_period: task.dt,
            t: (0..n).map(|k| task.time(k)).collect(),
            pose: task.pose.clone(),
            pose_dot: task.pose_dot.clone(),
            pose_ddot: task.pose_ddot.clone(),
            theta: vec![nan3; n],
            theta_dot: vec![nan3; n],
            theta_ddot: vec![nan3; n],
            zeta: carriage.zeta.clone(),
            zeta_dot: if redundant {
                carriage.zeta_dot.clone()
            } else {
                vec![[0.0; 3]; n]
            },
            zeta_ddot: if redundant {
                carriage.zeta_ddot.clone()
            } else {
                vec![[0.0; 3]; n]
            },
            beta: vec![nan3; n],
            metrics: MetricTraces {
                phi1: vec![f64::NAN; n],
                phi2: vec![f64::NAN; n],
                phi3: vec![f64::NAN; n],
                phi4: vec![f64::NAN; n],
                phi5: vec![f64::NAN; n],
                cond_j: vec![f64::NAN; n],
                det_a: vec![f64::NAN; n],
            },
            summary: MetricSummary::default(),
            phi6: f64::NAN,
            cost: f64::NAN,
            torque: Rows::filled(n, ni, f64::NAN),
            current: Rows::filled(n, ni, f64::NAN),
            current_rotor: Rows::filled(n, ni, f64::NAN),
            current_friction: None,
            reference_zeta: None,
            solver: SolverReport::evaluated(0.0),
        }
    }
}

/// atan2(y, x) of four points at once (rad, in [−π, π]), by `wide`'s f64x4 (Agner Fog's vector
/// class library: the Cephes rational approximation after reduction to the first octant).
/// Within 2 ulp of libm's `atan2` (a test counts: 89 % of angles equal, the rest 1 ulp, a few
/// in 10⁵ 2 ulp), and about 3.6× faster than four libm calls; the plan's joint angles took 15 %
/// of a full evaluation through libm. Only the plan's angle traces use it; no cost does.
fn atan2_x4(y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
    wide::f64x4::from(y).atan2(wide::f64x4::from(x)).into()
}

/// The angles of u(θᵢ) and u(βᵢ) of one sample (rad), as [`Totals::record`] takes them.
fn unit_angles(s: &Sample) -> [(f64, f64); 3] {
    let c = &s.kin.chains;
    let a = atan2_x4(
        [
            c[0].u_theta.y,
            c[1].u_theta.y,
            c[2].u_theta.y,
            c[0].u_beta.y,
        ],
        [
            c[0].u_theta.x,
            c[1].u_theta.x,
            c[2].u_theta.x,
            c[0].u_beta.x,
        ],
    );
    let b = atan2_x4(
        [c[1].u_beta.y, c[2].u_beta.y, 0.0, 0.0],
        [c[1].u_beta.x, c[2].u_beta.x, 1.0, 1.0],
    );
    [(a[0], a[3]), (a[1], b[0]), (a[2], b[1])]
}

/// The angles of u(θᵢ) and u(βᵢ) of the W samples of a lane batch (rad), the same values as
/// [`unit_angles`] of each sample (the same function, lane by lane).
fn lane_unit_angles(out: &LaneOut) -> [[(f64, f64); 3]; W] {
    let u = &out.full.units;
    let mut r = [[(0.0, 0.0); 3]; W];
    for i in 0..3 {
        let th = atan2_x4(u[i][0][1].0, u[i][0][0].0);
        let be = atan2_x4(u[i][1][1].0, u[i][1][0].0);
        for l in 0..W {
            r[l][i] = (th[l], be[l]);
        }
    }
    r
}

/// `angle` shifted by a multiple of 2π to lie within π of `previous` (unchanged without one).
fn unwrap(angle: f64, previous: Option<f64>) -> f64 {
    match previous {
        Some(p) => {
            let tau = std::f64::consts::TAU;
            let r = (p - angle) / tau;
            // `r.round()`, without the libm call in the usual case of a step under π: a value
            // of magnitude below ½ rounds to zero of its own sign (so the sum below, and the
            // angle, are those of the rounded form to the bit, −0.0 included).
            let q = if r.abs() < 0.5 {
                0.0f64.copysign(r)
            } else {
                r.round()
            };
            angle + tau * q
        }
        None => angle,
    }
}

#[cfg(test)]
mod tests {
    use super::{atan2_x4, unwrap};
    use crate::eval::testing::Lcg;

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64).abs_diff(b.to_bits() as i64)
    }

    /// The plan's atan2 against libm's: within 2 ulp around the whole circle (unit vectors, as
    /// the plan has them, and unnormalised points), and exact on the axes and at the zeros.
    #[test]
    fn atan2_x4_is_within_two_ulp_of_libm() {
        let mut rng = Lcg(0x9e37_79b9_7f4a_7c15);
        let pi = std::f64::consts::PI;
        let mut worst = 0;
        let mut pts = Vec::new();
        for _ in 0..400_000 {
            let (s, c) = rng.range(-pi, pi).sin_cos();
            let r = rng.range(1e-3, 65_536.0);
            pts.extend([(s, c), (r * s, r * c)]);
        }
        for chunk in pts.chunks_exact(4) {
            let got = atan2_x4(
                std::array::from_fn(|l| chunk[l].0),
                std::array::from_fn(|l| chunk[l].1),
            );
            for l in 0..4 {
                let (y, x) = chunk[l];
                worst = worst.max(ulps(got[l], y.atan2(x)));
            }
        }
        assert!(worst <= 2, "{worst} ulp");
        let axes = [
            (0.0, 1.0),
            (1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (-1.0, 0.0),
            (0.0, 0.0),
        ];
        for (y, x) in axes {
            assert_eq!(
                atan2_x4([y; 4], [x; 4])[0].to_bits(),
                y.atan2(x).to_bits(),
                "({y}, {x})"
            );
        }
    }

    /// The unwrap's fast path gives `angle + 2π·round((previous − angle)/2π)` to the bit:
    /// steps around ±π (where the rounding turns), ±0, several turns, NaN.
    #[test]
    fn unwrap_is_the_rounded_form_to_the_bit() {
        let tau = std::f64::consts::TAU;
        let reference = |a: f64, p: f64| a + tau * ((p - a) / tau).round();
        let mut cases = vec![
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (f64::NAN, 1.0),
        ];
        let mut rng = Lcg(0x2545_f491_4f6c_dd1d);
        let three_pi = 3.0 * std::f64::consts::PI;
        for _ in 0..100_000 {
            let a = rng.range(-2.0 * tau, 2.0 * tau);
            let p = a + rng.range(-three_pi, three_pi);
            cases.push((a, p));
            // exactly half a turn apart, and the neighbours of it
            let h = a + std::f64::consts::PI;
            let (up, down) = (
                f64::from_bits(h.to_bits() + 1),
                f64::from_bits(h.to_bits() - 1),
            );
            cases.extend([(a, h), (a, up), (a, down)]);
        }
        for (a, p) in cases {
            let (got, want) = (unwrap(a, Some(p)), reference(a, p));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "unwrap({a:e}, {p:e}) = {got:e}, rounded form {want:e}"
            );
        }
    }
}
