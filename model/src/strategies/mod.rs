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
use crate::plan::{Plan, SolverReport};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

pub use direct_global::{direct_global, direct_global_from};
pub use local::{local, local_reference, LocalRun};
pub use two_stage::two_stage;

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
