//! The four redundancy-resolution strategies of model/docs/MODEL.md §6. Each returns a full [`Plan`]
//! (feasible or not) whose `solver` report says how the search ended.

mod direct_global;
mod local;
pub mod optim;
pub mod qn;
mod two_stage;

use std::time::Instant;

use crate::carriage::Carriage;
use crate::control::SolveControl;
use crate::error::Result;
use crate::eval::{Actuation, Evaluator};
use crate::plan::{Candidate, Plan, SolverReport};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

pub use direct_global::{direct_global, direct_global_from};
pub use local::{local, local_reference, LocalRun};
pub use two_stage::two_stage;

/// The `auto` strategy (model/docs/MODEL.md §9): non_redundant, direct_global, local and
/// two_stage on one budget (the local integration is shared by local and two_stage's stage 1),
/// and the best plan by Deb's rules: a feasible plan before any infeasible one, the larger cost
/// among feasible ones, the smaller violation among infeasible ones; ties go to the earlier.
/// The plan is the winner's, under its own name; `solver.candidates` lists all four.
pub fn auto(robot: &Robot, task: &Task, settings: &Settings, ctl: &SolveControl) -> Result<Plan> {
    let start = Instant::now();
    let mut plans = Vec::with_capacity(4);
    plans.push(non_redundant(robot, task, settings, ctl)?);
    plans.push(direct_global(robot, task, settings, ctl)?);
    let t_local = Instant::now();
    let run = local_reference(robot, task, settings, ctl, |_| {})?;
    let (two, local) = two_stage::two_stage_from(robot, task, settings, ctl, run, t_local)?;
    // in the order of model/docs/MODEL.md §6
    plans.push(local);
    plans.push(two);
    let mut best = 0;
    for i in 1..plans.len() {
        if plans[i].score().better(&plans[best].score()) {
            best = i;
        }
    }
    let candidates: Vec<Candidate> = plans
        .iter()
        .enumerate()
        .map(|(i, p)| Candidate {
            strategy: p.strategy.clone(),
            feasible: p.feasible,
            cost: p.cost,
            violation: p.violation_measure(),
            status: p.solver.status,
            chosen: i == best,
        })
        .collect();
    let mut plan = plans.swap_remove(best);
    let summary = candidates
        .iter()
        .map(|c| {
            format!(
                "{} {}",
                c.strategy,
                if c.feasible {
                    format!("feasible, cost {:.6}", c.cost)
                } else if c.violation >= crate::eval::SINGULAR_VIOLATION {
                    "infeasible (singular, out of reach or out of travel)".to_string()
                } else {
                    format!("infeasible, current excess {:.4}", c.violation)
                }
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let won = format!("auto chose {} of: {summary}", plan.strategy);
    plan.solver.message = Some(match plan.solver.message.take() {
        Some(m) => format!("{won}. {}: {m}", plan.strategy),
        None => won,
    });
    plan.solver.wall_time_s = start.elapsed().as_secs_f64();
    plan.solver.candidates = Some(candidates);
    Ok(plan)
}

/// Add `note` to a solver report's free-text message, after what it already says.
pub(crate) fn append_note(message: &mut Option<String>, note: String) {
    *message = Some(match message.take() {
        Some(m) => format!("{m}; {note}"),
        None => note,
    });
}

/// The six-input machine with every carriage held at `zeta_lock` (ζ̇ = ζ̈ = 0), evaluated as a
/// plan named `name`: the fallback no strategy may do worse than (model/docs/MODEL.md §9).
/// Unlike [`non_redundant`] its carriage drives are inputs, so their holding currents are
/// checked too.
pub(crate) fn held_plan(robot: &Robot, task: &Task, settings: &Settings, name: &str) -> Plan {
    let lock = [
        robot.chains[0].zeta_lock,
        robot.chains[1].zeta_lock,
        robot.chains[2].zeta_lock,
    ];
    Evaluator::new(robot, Actuation::Redundant).plan(
        task,
        &Carriage::constant(task.len(), lock),
        settings,
        name,
    )
}

/// 3RRR baseline: every ζᵢ locked at `zeta_lock`; reports where the task meets a singularity or
/// leaves the workspace.
pub fn non_redundant(
    robot: &Robot,
    task: &Task,
    settings: &Settings,
    ctl: &SolveControl,
) -> Result<Plan> {
    let start = Instant::now();
    // One evaluation, nothing to search: only cancel stops it (a deadline has nothing to cut).
    if ctl.is_cancelled() {
        return Err(crate::ModelError::Stopped(crate::StopReason::Cancelled));
    }
    let lock = [
        robot.chains[0].zeta_lock,
        robot.chains[1].zeta_lock,
        robot.chains[2].zeta_lock,
    ];
    let carriage = Carriage::constant(task.len(), lock);
    let ev = Evaluator::new(robot, Actuation::Locked);
    let mut plan = ev.plan(task, &carriage, settings, "non_redundant");
    plan.solver = SolverReport::evaluated(start.elapsed().as_secs_f64());
    Ok(plan)
}
