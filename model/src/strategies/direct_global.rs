//! Direct global strategy (model/docs/MODEL.md §6): ζᵢ(t) = ζᵢᴵ + (ζᵢᶠ − ζᵢᴵ)·s(t/T) with the quintic s,
//! and the six end values chosen to maximise the task cost φ inside the carriage travel.
//!
//! The limits are constraints (model/docs/MODEL.md §9): the search maximises φ among the end
//! values whose motion is regular, inside the travel and within every drive's peak and RMS
//! current, and only where it finds none returns the one that violates least.
//!
//! φ is −∞ wherever the motion meets a singularity and has several local maxima, so the search
//! starts global: differential evolution over the box on a coarse sub-grid of the task (every
//! `coarse_stride`-th sample), ranked by Deb's feasibility rules ([`Score::at_least`]). Its best
//! members and its seeds (the held carriages, the box centre) are then ranked again on every
//! sample, so that a limit broken between coarse samples cannot hide the held carriages'
//! feasible plan. A feasible start is refined on every sample by projected BFGS ([`super::qn`])
//! with the exact gradient of φ with respect to the six end values ([`grad::cost_gradient`],
//! forward-mode dual numbers seeded through the quintic), under an extreme barrier: a trial
//! point that breaks a limit is rejected like one that lowers φ, so every iterate stays
//! feasible. An infeasible start is first moved by Nelder–Mead on the violation measure alone.
//! The reported cost is always that of the `f64` full-resolution evaluation of the returned
//! point.

use std::time::Instant;

use crate::autodiff::{Real, D1};
use crate::carriage::Carriage;
use crate::control::SolveControl;
use crate::error::{ModelError, Result};
use crate::eval::{grad, Actuation, Evaluator, Score};
use crate::plan::{Plan, SolverReport, SolverStatus};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::{quintic, Task};

use super::optim::{differential_evolution_ranked, nelder_mead, OptimResult};
use super::qn::projected_bfgs;

/// How many of the global phase's best members are ranked again on every sample.
const RERANKED: usize = 4;

/// Plan by the direct global strategy.
pub fn direct_global(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
) -> Result<Plan> {
    direct_global_from(robot, task, settings, ctl, None)
}

/// [`direct_global`], or, given `warm` = six end values [ζᴵ₁..ζᴵ₃, ζᶠ₁..ζᶠ₃] (m), only its
/// refinement started there (no global phase; the point is clamped into the travel box). A warm
/// start finds the local optimum nearest `warm`, which is the global one only if `warm` lies
/// in its basin: e.g. the optimum of a neighbouring point of a weight study
/// (`examples/study_reuse.rs` measures how often it is).
pub fn direct_global_from(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
    warm: Option<&[f64; 6]>,
) -> Result<Plan> {
    let start = Instant::now();
    let o = &settings.direct_global;
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let n = task.len();
    let total = task.duration();
    let blend: Vec<(f64, f64, f64)> = (0..n)
        .map(|k| {
            let (s, sd, sdd) = quintic(task.time(k) / total);
            (s, sd / total, sdd / (total * total))
        })
        .collect();
    let mut lo = [0.0; 6];
    let mut hi = [0.0; 6];
    for i in 0..3 {
        let c = &robot.chains[i];
        let m = 1e-6 * (c.zeta_max - c.zeta_min);
        lo[i] = c.zeta_min + m;
        hi[i] = c.zeta_max - m;
        lo[i + 3] = lo[i];
        hi[i + 3] = hi[i];
    }
    let global_budget = (o.max_evaluations as f64 * 0.6) as u64;
    let stride = o.coarse_stride.min(n.saturating_sub(1).max(1));
    // Progress: the work done out of the budget's, in full-task evaluations (a coarse one of the
    // global phase is 1/stride of a full one), scaled to 0.97 (the final evaluation is the rest).
    let total_work = global_budget.max(o.population as u64 * 2) as f64 / stride as f64
        + o.max_evaluations.saturating_sub(global_budget) as f64;
    let work = std::cell::Cell::new(0.0f64);
    ctl.set_budgeted();
    let score = |x: &[f64; 6], stride: usize| -> Score {
        work.set(work.get() + 1.0 / stride as f64);
        ctl.set_progress(0.97 * work.get() / total_work);
        ev.score(task, settings, stride, |k| {
            let (s, sd, sdd) = blend[k];
            let mut z = [0.0; 3];
            let mut zd = [0.0; 3];
            let mut zdd = [0.0; 3];
            for i in 0..3 {
                let d = x[i + 3] - x[i];
                z[i] = x[i] + d * s;
                zd[i] = d * sd;
                zdd[i] = d * sdd;
            }
            (z, zd, zdd)
        })
    };
    // the cost and its exact gradient with respect to the six end values: every sample's ζ, ζ̇, ζ̈
    // is linear in them, so they are seeded as first-order dual numbers. A point that breaks a
    // limit is −∞ (the extreme barrier of the refinement), found by the cheaper f64 pass first.
    let cost_grad = |x: &[f64; 6]| -> (f64, [f64; 6]) {
        if !score(x, 1).is_feasible() {
            return (f64::NEG_INFINITY, [0.0; 6]);
        }
        grad::cost_gradient::<6, _>(robot, settings, task, 1, |k| {
            let (s, sd, sdd) = blend[k];
            let zero = D1::<6>::cst(0.0);
            let mut z = [zero; 3];
            let mut zd = [zero; 3];
            let mut zdd = [zero; 3];
            for i in 0..3 {
                let a = D1::<6>::var(x[i], i);
                let d = D1::<6>::var(x[i + 3], i + 3) - a;
                z[i] = a + d * s;
                zd[i] = d * sd;
                zdd[i] = d * sdd;
            }
            (z, zd, zdd)
        })
    };
    let lock = [
        robot.chains[0].zeta_lock,
        robot.chains[1].zeta_lock,
        robot.chains[2].zeta_lock,
    ];
    let mut mid = [0.0; 6];
    for i in 0..6 {
        mid[i] = 0.5 * (lo[i] + hi[i]);
    }
    let seeds = [[lock[0], lock[1], lock[2], lock[0], lock[1], lock[2]], mid];
    let clamp = |w: &[f64; 6]| -> [f64; 6] { std::array::from_fn(|i| w[i].clamp(lo[i], hi[i])) };
    let (g, population) = match warm {
        None => {
            let r = differential_evolution_ranked(
                |x| score(x, stride),
                &lo,
                &hi,
                &seeds,
                o.population,
                o.generations,
                global_budget.max(o.population as u64 * 2),
                o.seed,
                ctl,
                |_| {},
            )
            .map_err(ModelError::Stopped)?;
            (r.best, r.population)
        }
        Some(w) => (
            OptimResult {
                x: clamp(w),
                f: f64::NAN,
                evaluations: 0,
                iterations: 0,
                converged: false,
                time_limit: false,
            },
            Vec::new(),
        ),
    };
    let mut evaluations = g.evaluations;
    let mut iterations = g.iterations;
    // The global phase's best, checked on every sample. Where a limit breaks between its coarse
    // samples, rank again on every sample: its next best members, then the seeds, so that the
    // held carriages' plan is never lost.
    let mut start_x = g.x;
    let mut start_s = score(&g.x, 1);
    evaluations += 1;
    let mut candidates: Vec<[f64; 6]> = Vec::new();
    if warm.is_none() && !g.time_limit && !start_s.is_feasible() {
        candidates.extend(population.iter().skip(1).take(RERANKED - 1).map(|m| m.0));
        candidates.extend(seeds.iter().map(clamp));
    }
    for c in &candidates {
        let sc = score(c, 1);
        evaluations += 1;
        if sc.better(&start_s) {
            start_x = *c;
            start_s = sc;
        }
    }
    let mut notes = Vec::new();
    // At the deadline in the global phase there is no refinement: its best point is the plan.
    let mut time_limit = g.time_limit;
    if !start_s.is_feasible() && !time_limit {
        // No feasible member: move toward feasibility by the violation measure alone.
        let before = start_s.violation;
        let step: [f64; 6] = std::array::from_fn(|i| 0.05 * (hi[i] - lo[i]));
        let budget = o.max_evaluations.saturating_sub(evaluations).max(7) / 2;
        let r = nelder_mead(
            |x| -score(x, 1).violation,
            &start_x,
            Some(-start_s.violation),
            &step,
            &lo,
            &hi,
            1e-12,
            1e-9,
            budget,
            ctl,
        )
        .map_err(ModelError::Stopped)?;
        evaluations += r.evaluations;
        iterations += r.iterations;
        time_limit |= r.time_limit;
        let sc = score(&r.x, 1);
        evaluations += 1;
        if sc.better(&start_s) {
            start_x = r.x;
            start_s = sc;
        }
        notes.push(format!(
            "no feasible member: Nelder–Mead on the violation measure took it from {before:.4} to {:.4}",
            start_s.violation
        ));
    }
    let remaining = o.max_evaluations.saturating_sub(evaluations).max(7);
    let l = if time_limit || !start_s.is_feasible() {
        None
    } else {
        Some(
            projected_bfgs(cost_grad, &start_x, &lo, &hi, o.tolerance, remaining, ctl)
                .map_err(ModelError::Stopped)?,
        )
    };
    let (l_iterations, l_evaluations, converged) = match &l {
        Some(l) => {
            time_limit |= l.time_limit;
            (l.iterations, l.evaluations, l.converged)
        }
        None => (0, 0, false),
    };
    evaluations += l_evaluations;
    iterations += l_iterations;
    // the refined point by the f64 evaluation (the dual pass agrees to round-off); it is kept
    // only if it ranks at least as well as the start
    let (x, fx) = match &l {
        Some(l) => {
            evaluations += 1;
            let sc = score(&l.x, 1);
            if sc.at_least(&start_s) {
                (l.x, sc)
            } else {
                (start_x, start_s)
            }
        }
        None => (start_x, start_s),
    };
    let status = if time_limit {
        SolverStatus::TimeLimit
    } else if !fx.is_feasible() {
        SolverStatus::NoFeasiblePoint
    } else if converged {
        SolverStatus::Converged
    } else {
        SolverStatus::MaxEvaluations
    };
    ctl.set_progress(0.97);
    let carriage = Carriage::quintic(task, [x[0], x[1], x[2]], [x[3], x[4], x[5]]);
    let ev = Evaluator::new(robot, Actuation::Redundant);
    let mut plan = ev.plan(task, &carriage, settings, "direct_global");
    plan.solver = SolverReport {
        status,
        iterations,
        evaluations,
        wall_time_s: start.elapsed().as_secs_f64(),
        substeps: None,
        x: Some(x.to_vec()),
        stage1: None,
        stage2: None,
        message: Some(
            if warm.is_some() {
                "warm start at the given end values (no global phase)".to_string()
            } else {
                format!(
                "differential evolution: {} generations, {} coarse evaluations (every {stride}th sample)",
                g.iterations, g.evaluations
            )
            } + &notes.iter().map(|n| format!("; {n}")).collect::<String>()
                + &format!(
                    "; projected BFGS: {l_iterations} iterations, {l_evaluations} gradient evaluations"
                )
                + if time_limit {
                    "; stopped by the time limit: the best point so far"
                } else if !fx.is_feasible() {
                    "; no feasible point found: the plan violates least"
                } else {
                    ""
                },
        ),
        candidates: None,
    };
    Ok(plan)
}
