//! Two-stage global strategy (model/docs/MODEL.md §6): stage 1 is the local scheme (reference ζᴿ(k));
//! stage 2 smooths each carriage by the box-constrained DDP of [`crate::ddp`], trading tracking
//! of ζᴿ (c_r) against squared accelerations (c_a) and jerks (c_j) inside the travel limits, over
//! the task and the rest around it: the plan starts at ζᴿ(0) and ends at rest, with ζ̇ = ζ̈ = 0
//! (central differences) at both ends.

use std::time::Instant;

use crate::carriage::Carriage;
use crate::control::SolveControl;
use crate::control::StopReason;
use crate::ddp::{BoxDdp, CarriageProblem, ProblemSpec};
use crate::error::{ModelError, Result};
use crate::eval::{Actuation, Evaluator};
use crate::plan::{Plan, SolverReport, SolverStatus, StageReport};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

use super::local::local_reference;

fn worse(a: SolverStatus, b: SolverStatus) -> SolverStatus {
    let rank = |s: SolverStatus| match s {
        SolverStatus::Converged | SolverStatus::Evaluated => 0,
        SolverStatus::MaxIterations | SolverStatus::MaxEvaluations => 1,
        SolverStatus::Stalled => 2,
        SolverStatus::NoFeasiblePoint => 3,
        SolverStatus::TimeLimit => 4,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

/// Stage 2 at tracking weight `c_r`: each carriage smoothed by the box-DDP toward `reference`,
/// inside its travel less a margin of 10⁻⁶ of it (the plan requires ζ strictly inside).
fn smooth(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
    ddp: &mut BoxDdp,
    reference_zeta: &[[f64; 3]],
    c_r: f64,
) -> Result<(Vec<[f64; 3]>, StageReport)> {
    let t2 = Instant::now();
    let n = task.len();
    let mut reference = vec![0.0; n];
    let mut zeta = vec![[0.0; 3]; n];
    let mut status2 = SolverStatus::Converged;
    let mut iters2 = 0;
    let mut evals2 = 0;
    let mut notes = Vec::new();
    for i in 0..3 {
        for k in 0..n {
            reference[k] = reference_zeta[k][i];
        }
        let ch = &robot.chains[i];
        let margin = 1e-6 * (ch.zeta_max - ch.zeta_min);
        // The one check of this carriage's problem (the weights with Δt; the rest is valid by
        // construction of the settings, robot and task).
        let problem = CarriageProblem::new(ProblemSpec {
            reference: &reference,
            dt: task.dt,
            c_r,
            c_a: settings.c_a,
            c_j: settings.c_j,
            lower: ch.zeta_min + margin,
            upper: ch.zeta_max - margin,
        })?;
        let rep = ddp.solve(&problem, &settings.ddp, ctl)?;
        status2 = worse(status2, rep.status);
        iters2 = iters2.max(rep.iterations);
        evals2 += rep.evaluations;
        if rep.active_bounds > 0 || rep.start_clamped {
            notes.push(format!(
                "carriage {}: {} samples on a bound",
                i + 1,
                rep.active_bounds
            ));
        }
        for (z, &s) in zeta.iter_mut().zip(ddp.solution()) {
            z[i] = s;
        }
    }
    let report = StageReport {
        status: status2,
        iterations: iters2,
        evaluations: evals2,
        wall_time_s: t2.elapsed().as_secs_f64(),
        substeps: None,
        message: if notes.is_empty() {
            None
        } else {
            Some(notes.join("; "))
        },
    };
    Ok((zeta, report))
}

/// Multipliers of c_r tried when stage 2 at the settings' c_r breaks a limit: more tracking
/// (toward stage 1, which the local scheme kept within the peak currents) and more smoothing
/// (lower accelerations, where stage 1 itself is infeasible).
const REPAIR_WEIGHTS: [f64; 6] = [10.0, 100.0, 1e3, 1e4, 0.1, 0.01];

/// Plan by the two-stage strategy (model/docs/MODEL.md §6, §9). Stage 2 is the QP of §6 at the
/// settings' c_r wherever that plan is within every limit. Where it is not, it is solved again
/// with c_r scaled by each of [`REPAIR_WEIGHTS`] (each still that QP, at another weight, at rest
/// at both ends), and the plan is the best by Deb's rules of those, the stage-1 motion itself and
/// the held carriages (feasible first, then by cost). So stage 2 never makes a feasible
/// stage 1 infeasible, and it repairs an infeasible stage 1 where a smoother motion is feasible.
pub fn two_stage(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
) -> Result<Plan> {
    let start = Instant::now();
    let run = local_reference(robot, task, settings, ctl, |p| ctl.set_progress(0.85 * p))?;
    Ok(two_stage_from(robot, task, settings, ctl, run, start)?.0)
}

/// [`two_stage`] given its stage 1 `run` (started at `start`), and the local strategy's plan of
/// that same run, which it weighs (so `auto` need not make it again).
pub(crate) fn two_stage_from(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
    run: super::LocalRun,
    start: Instant,
) -> Result<(Plan, Plan)> {
    let n = task.len();
    let mut ddp = BoxDdp::new(n);
    let ev = Evaluator::new(robot, Actuation::Redundant);
    // The local strategy's plan of the same integration: the integrated motion, or the held
    // carriages where those rank better.
    let stage1 = super::local::local_plan(robot, task, settings, run.clone(), start);
    let stage1_held = stage1.zeta != run.zeta;
    let (zeta, mut stage2) = smooth(
        robot,
        task,
        settings,
        ctl,
        &mut ddp,
        &run.zeta,
        settings.c_r,
    )?;
    ctl.set_progress(0.95);
    let mut plan = ev.plan(
        task,
        &Carriage::from_positions(zeta, task.dt),
        settings,
        "two_stage",
    );
    let stopped = match ctl.should_stop() {
        Some(StopReason::Cancelled) => return Err(ModelError::Stopped(StopReason::Cancelled)),
        Some(StopReason::Deadline) => true,
        None => false,
    };
    if !plan.feasible && !stopped {
        let first = plan.violations[0].message.clone();
        let mut how = None;
        for w in REPAIR_WEIGHTS {
            if ctl.should_stop().is_some() {
                break;
            }
            // a weight this sample period cannot take is skipped, not an error
            let (z, rep) = match smooth(
                robot,
                task,
                settings,
                ctl,
                &mut ddp,
                &run.zeta,
                settings.c_r * w,
            ) {
                Ok(r) => r,
                Err(ModelError::Stopped(StopReason::Cancelled)) => {
                    return Err(ModelError::Stopped(StopReason::Cancelled))
                }
                Err(_) => continue,
            };
            stage2.iterations += rep.iterations;
            stage2.evaluations += rep.evaluations;
            stage2.status = worse(stage2.status, rep.status);
            let p = ev.plan(
                task,
                &Carriage::from_positions(z, task.dt),
                settings,
                "two_stage",
            );
            if p.score().better(&plan.score()) {
                plan = p;
                how = Some(format!("stage 2 solved again at c_r × {w}"));
            }
        }
        {
            if stage1.score().better(&plan.score()) {
                plan = stage1.clone();
                plan.strategy = "two_stage".into();
                how = Some("the stage-1 motion kept as it is".into());
            }
            let held = super::held_plan(robot, task, settings, "two_stage");
            if held.score().better(&plan.score()) {
                plan = held;
                how = Some("the carriages held at zeta_lock".into());
            }
        }
        let note = format!(
            "at c_r = {} stage 2 breaks a limit ({first}); {}",
            settings.c_r,
            match &how {
                Some(h) if plan.feasible => format!("{h}: feasible"),
                Some(h) => format!("{h}: violates least"),
                None => "nothing found violates less".into(),
            }
        );
        super::append_note(&mut stage2.message, note);
    }
    if stage1_held && stage1.score().at_least(&plan.score()) && !stopped {
        // the integrated motion broke limits the held carriages keep: a plan smoothed toward
        // it may be within the limits only by pressing on the travel (φ3 → −∞); the held
        // carriages are the better plan
        let note = format!(
            "stage 1 breaks limits the held carriages keep, and the held carriages rank better \
             (cost {:.6} against {:.6}): they are the plan",
            stage1.cost, plan.cost
        );
        super::append_note(&mut stage2.message, note);
        plan = stage1.clone();
        plan.strategy = "two_stage".into();
    }
    stage2.wall_time_s = start.elapsed().as_secs_f64() - run.report.wall_time_s;
    plan.reference_zeta = Some(run.zeta);
    plan.solver = SolverReport {
        status: worse(run.report.status, stage2.status),
        iterations: run.report.iterations + stage2.iterations,
        evaluations: run.report.evaluations + stage2.evaluations,
        wall_time_s: start.elapsed().as_secs_f64(),
        substeps: run.report.substeps,
        x: None,
        stage1: Some(run.report),
        stage2: Some(stage2),
        message: None,
        candidates: None,
    };
    Ok((plan, stage1))
}
