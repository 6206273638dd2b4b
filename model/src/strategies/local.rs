//! Local redundancy resolution by gradient projection (model/docs/MODEL.md §6): integrate
//! ζ̇ = c_H·∇_ζ φ_local(ζ, t) along the task, inside the carriage bounds.
//!
//! The flow is stiff: with c_H = 25 the barrier terms give Hessian eigenvalues of order 10⁴ s⁻¹,
//! so one explicit Euler step per 5 ms sample diverges, and explicit sub-steps would need ~40 per
//! sample. We integrate with the linearly implicit (Rosenbrock–Euler) step
//!   Δζ = h·c_H·(I − h·c_H·H₋)⁻¹·∇φ,
//! where H₋ is the negative semi-definite part of the Hessian of φ_local (the modified-Newton
//! safeguard, so the system is always positive definite). That step is stable for any h; the step
//! size adapts so that no sub-step moves a carriage by more than `max_step`.
//! Gradient and Hessian are exact, from one pass of second-order forward-mode differentiation
//! ([`crate::eval::grad::local_phi_hessian`]); the central-difference stencil they replaced is
//! kept in the tests as their oracle.

use std::time::Instant;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::carriage::Carriage;
use crate::control::{SolveControl, StopReason};
use crate::error::{Document, ModelError, Result};
#[cfg(test)]
use crate::eval::ChainPart;
use crate::eval::{grad, Actuation, Evaluator};
use crate::plan::{Plan, SolverReport, SolverStatus, StageReport};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

use super::optim::nelder_mead;

/// Stage-1 output: the sampled reference ζᴿ(k) and how it was obtained.
#[derive(Debug, Clone)]
pub struct LocalRun {
    /// ζ(k) (m), one row per task sample.
    pub zeta: Vec<[f64; 3]>,
    /// Report of the integration.
    pub report: StageReport,
}

struct Frame<'a> {
    ev: &'a Evaluator<'a>,
    settings: &'a Settings,
    pose: [f64; 3],
    pose_dot: [f64; 3],
    pose_ddot: [f64; 3],
    zd: [f64; 3],
    zdd: [f64; 3],
}

impl Frame<'_> {
    fn phi(&self, z: &[f64; 3]) -> f64 {
        self.ev.local_phi(
            self.settings,
            &self.pose,
            &self.pose_dot,
            &self.pose_ddot,
            z,
            &self.zd,
            &self.zdd,
        )
    }
}

/// Central-difference gradient and Hessian of φ_local at z (19 evaluations), or None where a
/// stencil point is infeasible: the formulation the local scheme used before
/// [`grad_hess_exact`], kept as a test oracle.
///
/// Every stencil point moves each ζᵢ by −h, 0 or +h, and chain i's pose and joint rates depend
/// on ζᵢ alone, so the 3 × 3 chain parts are computed once and shared by the 19 points (the
/// trigonometry of the position IK is most of a chain's cost). The values are those of
/// [`Evaluator::local_phi`] at each point, bit for bit.
#[cfg(test)]
fn grad_hess(
    fr: &Frame,
    z: &[f64; 3],
    h: f64,
    evals: &mut u64,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    // offset index o: 0 → ζᵢ − h, 1 → ζᵢ, 2 → ζᵢ + h (the same roundings as z ± h below)
    let zv = |c: usize, o: usize| match o {
        0 => z[c] - h,
        1 => z[c],
        _ => z[c] + h,
    };
    let mut parts: [[Option<ChainPart>; 3]; 3] = [[None; 3]; 3];
    for c in 0..3 {
        for o in 0..3 {
            parts[c][o] = fr
                .ev
                .chain_part(
                    c,
                    &fr.pose,
                    &fr.pose_dot,
                    &fr.pose_ddot,
                    zv(c, o),
                    fr.zd[c],
                    fr.zdd[c],
                )
                .ok();
        }
    }
    let phi = |o: [usize; 3]| -> f64 {
        let (Some(p0), Some(p1), Some(p2)) = (parts[0][o[0]], parts[1][o[1]], parts[2][o[2]])
        else {
            return f64::NEG_INFINITY;
        };
        let zeta = [zv(0, o[0]), zv(1, o[1]), zv(2, o[2])];
        fr.ev.local_phi_from_parts(
            fr.settings,
            &[p0, p1, p2],
            &fr.pose,
            &fr.pose_ddot,
            &zeta,
            &fr.zdd,
        )
    };
    let f0 = phi([1, 1, 1]);
    *evals += 1;
    if !f0.is_finite() {
        return None;
    }
    let mut g = Vector3::zeros();
    let mut hm = Matrix3::zeros();
    for i in 0..3 {
        let mut a = [1; 3];
        a[i] = 2;
        let mut b = [1; 3];
        b[i] = 0;
        let fp = phi(a);
        let fm = phi(b);
        *evals += 2;
        if !fp.is_finite() || !fm.is_finite() {
            return None;
        }
        g[i] = (fp - fm) / (2.0 * h);
        hm[(i, i)] = (fp - 2.0 * f0 + fm) / (h * h);
    }
    for i in 0..3 {
        for j in (i + 1)..3 {
            let mut v = [0.0; 4];
            for (s, (si, sj)) in [(2, 2), (2, 0), (0, 2), (0, 0)].iter().enumerate() {
                let mut x = [1; 3];
                x[i] = *si;
                x[j] = *sj;
                v[s] = phi(x);
            }
            *evals += 4;
            if v.iter().any(|x| !x.is_finite()) {
                return None;
            }
            let hij = (v[0] - v[1] - v[2] + v[3]) / (4.0 * h * h);
            hm[(i, j)] = hij;
            hm[(j, i)] = hij;
        }
    }
    Some((g, hm))
}

/// Exact gradient (1/m) and Hessian (1/m²) of φ_local at z, or None where φ_local is −∞ there
/// (one second-order forward-mode pass, counted as one evaluation).
fn grad_hess_exact(
    fr: &Frame,
    z: &[f64; 3],
    evals: &mut u64,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    *evals += 1;
    let d = grad::local_phi_hessian(
        fr.ev.robot(),
        fr.settings,
        &fr.pose,
        &fr.pose_dot,
        &fr.pose_ddot,
        z,
        &fr.zd,
        &fr.zdd,
    )?;
    let g = Vector3::new(d.g[0], d.g[1], d.g[2]);
    let h = Matrix3::from_fn(|r, c| d.h[r][c]);
    if d.v.is_finite() && g.iter().all(|x| x.is_finite()) && h.iter().all(|x| x.is_finite()) {
        Some((g, h))
    } else {
        None
    }
}

/// Negative semi-definite part of a symmetric 3×3 matrix: the matrix itself where it is
/// negative definite (the usual case near the ridge the flow follows: one Cholesky factorisation
/// tells), otherwise its eigen-decomposition with the positive eigenvalues set to zero.
fn neg_part(h: &Matrix3<f64>) -> Matrix3<f64> {
    if (-h).cholesky().is_some() {
        return *h;
    }
    match SymmetricEigen::try_new(*h, 1e-14, 200) {
        Some(e) => {
            let mut d = e.eigenvalues;
            for v in d.iter_mut() {
                *v = v.min(0.0);
            }
            e.eigenvectors * Matrix3::from_diagonal(&d) * e.eigenvectors.transpose()
        }
        None => Matrix3::zeros(),
    }
}

fn bounds(robot: &Robot) -> ([f64; 3], [f64; 3]) {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    for i in 0..3 {
        let c = &robot.chains[i];
        let m = 1e-6 * (c.zeta_max - c.zeta_min);
        lo[i] = c.zeta_min + m;
        hi[i] = c.zeta_max - m;
    }
    (lo, hi)
}

/// The maximiser of φ_local at t₀ with the task at rest: best point of a 5×5×5 grid, refined by
/// Nelder–Mead.
fn initial_zeta(
    ev: &Evaluator,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
    evals: &mut u64,
) -> Result<[f64; 3]> {
    let robot = ev.robot();
    let (lo, hi) = bounds(robot);
    let fr = Frame {
        ev,
        settings,
        pose: task.pose[0],
        pose_dot: [0.0; 3],
        pose_ddot: [0.0; 3],
        zd: [0.0; 3],
        zdd: [0.0; 3],
    };
    let mut best = (
        [
            robot.chains[0].zeta_lock,
            robot.chains[1].zeta_lock,
            robot.chains[2].zeta_lock,
        ],
        f64::NEG_INFINITY,
    );
    best.1 = fr.phi(&best.0);
    let grid = 5;
    for a in 0..grid {
        for b in 0..grid {
            for c in 0..grid {
                let idx = [a, b, c];
                let mut z = [0.0; 3];
                for i in 0..3 {
                    z[i] = lo[i] + (hi[i] - lo[i]) * (idx[i] as f64 + 0.5) / grid as f64;
                }
                let v = fr.phi(&z);
                *evals += 1;
                if v > best.1 {
                    best = (z, v);
                }
            }
        }
    }
    let step = [
        0.05 * (hi[0] - lo[0]),
        0.05 * (hi[1] - lo[1]),
        0.05 * (hi[2] - lo[2]),
    ];
    let r = nelder_mead(
        |z| fr.phi(z),
        &best.0,
        Some(best.1),
        &step,
        &lo,
        &hi,
        1e-13,
        1e-9,
        settings.local.initial_ascent_steps,
        ctl,
    )
    .map_err(ModelError::Stopped)?;
    *evals += r.evaluations;
    Ok(if r.f >= best.1 { r.x } else { best.0 })
}

/// Run the local scheme and return the sampled ζ(k). `progress` receives values in `[0, 1]`
/// (samples integrated out of N). Cancel is an error; at the deadline the samples integrated so
/// far are kept and the carriages hold their last position for the rest (status `TimeLimit`).
pub fn local_reference(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
    mut progress: impl FnMut(f64),
) -> Result<LocalRun> {
    let start = Instant::now();
    let o = &settings.local;
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let (lo, hi) = bounds(robot);
    let mut evals = 0u64;
    let z0 = match o.zeta0 {
        Some(z) => {
            for i in 0..3 {
                if !(z[i] > robot.chains[i].zeta_min && z[i] < robot.chains[i].zeta_max) {
                    return Err(Document::Settings.invalid(
                        format!("local.zeta0[{i}]"),
                        z[i],
                        format!(
                            "must lie strictly inside the carriage travel ({}, {})",
                            robot.chains[i].zeta_min, robot.chains[i].zeta_max
                        ),
                    ));
                }
            }
            z
        }
        None => initial_zeta(&ev, task, settings, ctl, &mut evals)?,
    };
    let n = task.len();
    let dt = task.dt;
    let ch = settings.c_h;
    let mut zeta = Vec::with_capacity(n);
    zeta.push(z0);
    let mut z = z0;
    let mut substeps = 0u64;
    let mut status = SolverStatus::Converged;
    let mut message = None;
    let mut integrated = n - 1;
    let mut limited_samples = 0u64;
    let mut first_limited: Option<usize> = None;
    let mut capped_samples = 0u64;
    let mut first_capped: Option<usize> = None;
    ctl.set_budgeted();
    for k in 0..n - 1 {
        match ctl.should_stop() {
            Some(StopReason::Cancelled) => {
                return Err(ModelError::Stopped(StopReason::Cancelled));
            }
            Some(StopReason::Deadline) => {
                // The best plan so far: the samples integrated, then the carriages held.
                zeta.resize(n, z);
                integrated = k;
                status = SolverStatus::TimeLimit;
                message = Some(format!(
                    "stopped by the time limit at sample {k} of {}; the carriages hold their \
                     position from there",
                    n - 1
                ));
                break;
            }
            None => {}
        }
        // carriage rate estimates for φ6 (backward differences of the samples so far)
        let zd_est;
        let zdd_est;
        {
            let p1 = zeta[k.saturating_sub(1)];
            let p2 = zeta[k.saturating_sub(2)];
            let cur = zeta[k];
            let mut a = [0.0; 3];
            let mut b = [0.0; 3];
            for i in 0..3 {
                a[i] = (cur[i] - p1[i]) / dt;
                b[i] = (cur[i] - 2.0 * p1[i] + p2[i]) / (dt * dt);
            }
            zd_est = a;
            zdd_est = b;
        }
        let mut tau = 0.0;
        let mut steps_here = 0u64;
        while tau < dt * (1.0 - 1e-12) {
            let remaining = dt - tau;
            let mut h = remaining;
            // task state at the end of the candidate sub-step (linear interpolation between samples)
            let w = ((tau + h) / dt).min(1.0);
            let lerp = |a: &[f64; 3], b: &[f64; 3]| {
                [
                    a[0] + w * (b[0] - a[0]),
                    a[1] + w * (b[1] - a[1]),
                    a[2] + w * (b[2] - a[2]),
                ]
            };
            let fr = Frame {
                ev: &ev,
                settings,
                pose: lerp(&task.pose[k], &task.pose[k + 1]),
                pose_dot: lerp(&task.pose_dot[k], &task.pose_dot[k + 1]),
                pose_ddot: lerp(&task.pose_ddot[k], &task.pose_ddot[k + 1]),
                zd: zd_est,
                zdd: zdd_est,
            };
            let step = match grad_hess_exact(&fr, &z, &mut evals) {
                Some((g, hm)) => {
                    let hn = neg_part(&hm);
                    loop {
                        let sys = Matrix3::identity() - hn * (h * ch);
                        let d = match sys.cholesky() {
                            Some(c) => c.solve(&(g * (h * ch))),
                            None => g * (h * ch),
                        };
                        let dmax = d.amax();
                        if dmax <= o.max_step || h < 1e-12 {
                            break d;
                        }
                        h *= (o.max_step / dmax).clamp(0.1, 0.9);
                    }
                }
                None => {
                    // φ_local is −∞ at ζ: no step (the carriages hold), flagged.
                    if message.is_none() {
                        message = Some(format!(
                            "φ_local not finite at ζ at sample {k}; carriages held"
                        ));
                    }
                    status = SolverStatus::Stalled;
                    Vector3::zeros()
                }
            };
            for i in 0..3 {
                z[i] = (z[i] + step[i]).clamp(lo[i], hi[i]);
            }
            tau += h;
            steps_here += 1;
            substeps += 1;
            if steps_here >= o.max_substeps_per_sample && tau < dt * (1.0 - 1e-12) {
                // the cap is a rate limit: the carriages move at most max_substeps_per_sample ×
                // max_step per sample, and the rest of this sample's flow is dropped
                capped_samples += 1;
                first_capped.get_or_insert(k);
                break;
            }
        }
        // The drives' peak currents bound the step (model/docs/MODEL.md §9): sample k's ζ̈ is
        // now known, and a proposal that asks too much current is scaled back toward coasting.
        let (chosen, limited) = limit_step(&ev, settings, task, k, &zeta, z, &lo, &hi);
        if limited {
            limited_samples += 1;
            first_limited.get_or_insert(k);
        }
        z = chosen;
        zeta.push(z);
        if k % 16 == 0 {
            progress((k + 1) as f64 / (n - 1) as f64);
        }
    }
    progress(1.0);
    let mut notes: Vec<String> = message.into_iter().collect();
    if let Some(k) = first_capped {
        notes.push(format!(
            "the sub-step cap limited the carriage rate on {capped_samples} samples (first at {k})"
        ));
    }
    if let Some(k) = first_limited {
        notes.push(format!(
            "the peak current limits scaled the step back on {limited_samples} samples (first at {k})"
        ));
    }
    let message = if notes.is_empty() {
        None
    } else {
        Some(notes.join("; "))
    };
    Ok(LocalRun {
        zeta,
        report: StageReport {
            status,
            iterations: integrated as u64,
            evaluations: evals,
            wall_time_s: start.elapsed().as_secs_f64(),
            substeps: Some(substeps),
            message,
        },
    })
}

/// The per-sample limit terms of V ([`Evaluator::sample_excess`]) at sample `k` of `task` with
/// the carriages at `cur` and their rates by the central differences of
/// [`Carriage::from_positions`] (`prev`, `next`: the neighbouring samples).
#[allow(clippy::too_many_arguments)]
fn peak_excess(
    ev: &Evaluator,
    settings: &Settings,
    task: &Task,
    k: usize,
    prev: &[f64; 3],
    cur: &[f64; 3],
    next: &[f64; 3],
) -> f64 {
    let dt = task.dt;
    let zd: [f64; 3] = std::array::from_fn(|i| (next[i] - prev[i]) / (2.0 * dt));
    let zdd: [f64; 3] = std::array::from_fn(|i| (next[i] - 2.0 * cur[i] + prev[i]) / (dt * dt));
    ev.sample_excess(
        settings,
        &task.pose[k],
        &task.pose_dot[k],
        &task.pose_ddot[k],
        cur,
        &zd,
        &zdd,
    )
}

/// The carriage position at sample k + 1 given the flow's `proposal` (model/docs/MODEL.md §9):
/// the proposal where sample k (and, when k + 1 is the last sample, that one too) stays within
/// every drive's peak current; else the first of the proposal scaled back toward coasting
/// (ζ̈ = 0 at sample k) by ½ and ¼, coasting, half-braking and holding that does; else the one
/// that exceeds least. It looks at sample k alone, whose ζ̈ the choice sets: no look-ahead.
/// Returns the position and whether it was limited.
#[allow(clippy::too_many_arguments)]
fn limit_step(
    ev: &Evaluator,
    settings: &Settings,
    task: &Task,
    k: usize,
    zeta: &[[f64; 3]],
    proposal: [f64; 3],
    lo: &[f64; 3],
    hi: &[f64; 3],
) -> ([f64; 3], bool) {
    let cur = zeta[k];
    let prev = zeta[k.saturating_sub(1)];
    let last = k + 2 == task.len();
    let excess = |next: &[f64; 3]| {
        let mut v = peak_excess(ev, settings, task, k, &prev, &cur, next);
        if last {
            // the last sample rests on ζ(N+1) = ζ(N)
            v += peak_excess(ev, settings, task, k + 1, &cur, next, next);
        }
        v
    };
    let v0 = excess(&proposal);
    if v0 == 0.0 {
        return (proposal, false);
    }
    let coast: [f64; 3] = std::array::from_fn(|i| (2.0 * cur[i] - prev[i]).clamp(lo[i], hi[i]));
    let toward = |a: &[f64; 3], b: &[f64; 3], w: f64| -> [f64; 3] {
        std::array::from_fn(|i| a[i] + w * (b[i] - a[i]))
    };
    let mut best = (proposal, v0);
    for c in [
        toward(&coast, &proposal, 0.5),
        toward(&coast, &proposal, 0.25),
        coast,
        toward(&cur, &coast, 0.5),
        cur,
    ] {
        let v = excess(&c);
        if v == 0.0 {
            return (c, true);
        }
        if v < best.1 {
            best = (c, v);
        }
    }
    (best.0, true)
}

/// The local strategy: stage 1 alone, ζ̇ and ζ̈ by central differences of the samples.
pub fn local(robot: &Robot, task: &Task, settings: &Settings, ctl: &SolveControl) -> Result<Plan> {
    let start = Instant::now();
    let run = local_reference(robot, task, settings, ctl, |p| ctl.set_progress(0.95 * p))?;
    Ok(local_plan(robot, task, settings, run, start))
}

/// The local strategy's plan from its integration `run` (started at `start`): the integrated
/// motion, or the held carriages where that is better by Deb's rules.
pub(crate) fn local_plan(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    run: LocalRun,
    start: Instant,
) -> Plan {
    let carriage = Carriage::from_positions(run.zeta, task.dt);
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut plan = ev.plan(task, &carriage, settings, "local");
    let mut message = run.report.message;
    if !plan.feasible {
        // never worse than holding the carriages (model/docs/MODEL.md §9)
        let held = super::held_plan(robot, task, settings, "local");
        if held.score().better(&plan.score()) {
            let why = format!(
                "the integrated motion breaks {} limit(s) (first: {}); the carriages hold at \
                 zeta_lock instead, which {}",
                plan.violations.len(),
                plan.violations[0].message,
                if held.feasible {
                    "is feasible"
                } else {
                    "violates less"
                }
            );
            super::append_note(&mut message, why);
            plan = held;
        }
    }
    plan.solver = SolverReport {
        status: run.report.status,
        iterations: run.report.iterations,
        evaluations: run.report.evaluations,
        wall_time_s: start.elapsed().as_secs_f64(),
        substeps: run.report.substeps,
        x: None,
        stage1: None,
        stage2: None,
        message,
        candidates: None,
    };
    plan
}

#[cfg(test)]
mod tests {
    //! The shared-chain stencil of [`grad_hess`] against the plain one: 19 independent calls of
    //! [`Evaluator::local_phi`] (the formulation it replaced). They must agree bit for bit.
    use super::*;

    fn grad_hess_plain(fr: &Frame, z: &[f64; 3], h: f64) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        let f0 = fr.phi(z);
        if !f0.is_finite() {
            return None;
        }
        let mut g = Vector3::zeros();
        let mut hm = Matrix3::zeros();
        for i in 0..3 {
            let mut a = *z;
            a[i] += h;
            let mut b = *z;
            b[i] -= h;
            let (fp, fm) = (fr.phi(&a), fr.phi(&b));
            if !fp.is_finite() || !fm.is_finite() {
                return None;
            }
            g[i] = (fp - fm) / (2.0 * h);
            hm[(i, i)] = (fp - 2.0 * f0 + fm) / (h * h);
        }
        for i in 0..3 {
            for j in (i + 1)..3 {
                let mut v = [0.0; 4];
                for (s, (si, sj)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
                    .iter()
                    .enumerate()
                {
                    let mut x = *z;
                    x[i] += si * h;
                    x[j] += sj * h;
                    v[s] = fr.phi(&x);
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return None;
                }
                let hij = (v[0] - v[1] - v[2] + v[3]) / (4.0 * h * h);
                hm[(i, j)] = hij;
                hm[(j, i)] = hij;
            }
        }
        Some((g, hm))
    }

    #[test]
    fn shared_chain_stencil_equals_nineteen_plain_evaluations() {
        let robot = Robot::default_prototype();
        let task = Task::default_task();
        let settings = Settings::default();
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        let mut finite = 0;
        let mut none = 0;
        for k in (0..task.len()).step_by(13) {
            for (n, z) in [
                [0.05, -0.03, 0.01],
                [-0.1, 0.12, 0.2],
                [0.2, 0.2, -0.2],
                [0.249_999, 0.0, 0.0], // the +h point leaves the travel: None
            ]
            .iter()
            .enumerate()
            {
                let fr = Frame {
                    ev: &ev,
                    settings: &settings,
                    pose: task.pose[k],
                    pose_dot: task.pose_dot[k],
                    pose_ddot: task.pose_ddot[k],
                    zd: [0.01 * n as f64, -0.02, 0.03],
                    zdd: [0.5, 0.1 * n as f64, -0.3],
                };
                let mut evals = 0;
                let fast = grad_hess(&fr, z, 1e-5, &mut evals);
                let plain = grad_hess_plain(&fr, z, 1e-5);
                assert_eq!(fast, plain, "sample {k}, ζ {z:?}");
                if fast.is_some() {
                    finite += 1;
                    assert_eq!(evals, 19);
                } else {
                    none += 1;
                }
            }
        }
        assert!(
            finite > 20 && none > 0,
            "{finite} finite, {none} infeasible stencils"
        );
    }
}
