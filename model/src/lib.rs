//! # redres-model: the planning core
//!
//! Kinematics, singularities, inverse dynamics and predicted motor currents of any planar 3PRRR
//! (model/docs/MODEL.md §1–4), the six metrics of da Silva & Santos (2019) (§5), and four redundancy-resolution
//! strategies (§6). A library: no I/O, no async, no global state.
//!
//! Structure (after pinocchio's Model/Data and crocoddyl's problem/solver splits):
//! - [`Robot`], [`Task`] and [`Settings`] are validated, immutable inputs, each built once from its
//!   JSON document ([`RobotSpec`], [`TaskSpec`], [`SettingsSpec`]); [`Carriage`] is a given ζ(t).
//!   Errors name their [`Document`] and field ([`ModelError`]).
//! - [`eval::Evaluator`] evaluates a trajectory on a borrowed robot; a sample's quantities live on
//!   the stack, so its per-sample hot loop and cost pass allocate nothing.
//! - [`strategies`] pick ζ(t); [`ddp`] is the stage-2 box-DDP solver over a problem of stage models.
//! - [`plan()`] and [`evaluate()`] are the two entry points, returning a [`Plan`].
//!
//! Units are SI everywhere (m, rad, s, kg, N, N·m, A).

// Index loops over chains (i = 0..3), inputs and metrics mirror model/docs/MODEL.md's subscripts; iterator
// rewrites of them would obscure which row of which formula is being computed.
#![allow(clippy::needless_range_loop)]

pub mod autodiff;
pub mod carriage;
pub mod control;
pub mod ddp;
pub mod dynamics;
pub mod error;
pub mod eval;
#[cfg(feature = "openapi")]
mod examples;
pub mod excitation;
pub mod identify;
pub mod kinematics;
pub mod metrics;
pub mod num;
pub mod plan;
pub mod robot;
pub mod rows;
pub mod settings;
pub mod strategies;
pub mod suite;
pub mod task;

pub use carriage::{Carriage, CarriageSpec};
pub use control::{SolveControl, StopReason};
pub use error::{Document, ModelError, Result};
pub use plan::{Candidate, Plan, SolverReport, SolverStatus, Strategy, Violation, ViolationKind};
pub use robot::{Robot, RobotSpec};
pub use rows::Rows;
pub use settings::{Settings, SettingsSpec};
pub use task::{Task, TaskSpec};

/// Parse a JSON document, reporting the document and the field path of a type error or unknown
/// field.
pub(crate) fn parse_document<T: serde::de::DeserializeOwned>(
    document: Document,
    text: &str,
) -> Result<T> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        ModelError::Parse {
            document,
            field: if path == "." { String::new() } else { path },
            message: e.into_inner().to_string(),
        }
    })
}

/// Parse any serde value (already JSON) with field paths; used by callers holding a
/// `serde_json::Value` (the service's request bodies).
pub fn from_value<T: serde::de::DeserializeOwned>(
    document: Document,
    value: serde_json::Value,
) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        ModelError::Parse {
            document,
            field: if path == "." { String::new() } else { path },
            message: e.into_inner().to_string(),
        }
    })
}

/// Plan a carriage trajectory for `task` with `strategy`.
///
/// Returns a plan whether or not it is feasible (`plan.feasible`, `plan.violations`), and whether
/// or not its solver converged (`plan.solver.status`). The inputs are validated types and are not
/// checked again. At `ctl`'s deadline it returns the best plan found so far, with solver
/// status `time_limit`. Errors only when `ctl` was cancelled ([`ModelError::Stopped`]), or on a
/// settings field that is valid alone but not for this robot and task (`local.zeta0` outside
/// the carriage travel; stage-2 weights that overflow at this sample period).
pub fn plan(
    robot: &Robot,
    task: &Task,
    strategy: Strategy,
    settings: &Settings,
    ctl: &SolveControl,
) -> Result<Plan> {
    let plan = match strategy {
        Strategy::NonRedundant => strategies::non_redundant(robot, task, settings, ctl),
        Strategy::DirectGlobal => strategies::direct_global(robot, task, settings, ctl),
        Strategy::Local => strategies::local(robot, task, settings, ctl),
        Strategy::TwoStage => strategies::two_stage(robot, task, settings, ctl),
        Strategy::Auto => strategies::auto(robot, task, settings, ctl),
        Strategy::Excitation => excitation::excitation_plan(robot, task, settings, ctl),
    }?;
    ctl.set_progress(1.0);
    Ok(plan)
}

/// Evaluate a given carriage trajectory on `task`: the plan it implies (strategy `"evaluation"`).
/// Errors only on a carriage whose length is not the task's ([`Document::Carriage`]).
pub fn evaluate(
    robot: &Robot,
    task: &Task,
    carriage: &Carriage,
    settings: &Settings,
) -> Result<Plan> {
    if carriage.zeta.len() != task.len() {
        return Err(Document::Carriage.invalid(
            "",
            format!("{} samples", carriage.zeta.len()),
            format!("must have one sample per task sample ({})", task.len()),
        ));
    }
    let start = std::time::Instant::now();
    let ev = eval::Evaluator::new(robot, eval::Actuation::Redundant);
    let mut plan = ev.plan(task, carriage, settings, "evaluation");
    plan.solver = SolverReport::evaluated(start.elapsed().as_secs_f64());
    Ok(plan)
}
