//! Jobs: a request validated once into the model's values, its solve, and the plan's summary.
//!
//! Why it exists: `POST /v1/jobs` validates a request before it is stored, and the worker that
//! later claims it (on this replica or another) solves exactly what was accepted. Both go
//! through [`ValidJob`]: the handler builds it from the parsed body with [`ValidJob::new`] (field
//! paths, the sample bound) and hands it to this replica's pool; a worker on another replica, or
//! after a restart, has only the stored record and decodes it with [`ValidJob::from_stored`] (no
//! field paths, no bound: the request was accepted under it; the decode re-runs the model's
//! constructors because a record may predate this build's rules), and
//! [`solve`] turns it into the canonical plan text, its digest and its [`JobSummary`]. Failures
//! are a [`JobError`]; the HTTP layer and the stored job record each convert it once.

use redres_api::canon::{canonical_json, sha256_hex};
use redres_api::SubmitJob;
use redres_model::{
    Carriage, CarriageSpec, ModelError, Plan, Robot, RobotSpec, Settings, SettingsSpec,
    SolveControl, StopReason, Strategy, Task, TaskSpec,
};
use serde::{Deserialize, Serialize};

use super::FieldError;

/// Why a job (or an evaluation) could not be accepted or solved.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// A field of the request is invalid.
    #[error(transparent)]
    Invalid(#[from] FieldError),
    /// The solve was stopped by its control (cancel, deadline).
    #[error("solve stopped: {0:?}")]
    Stopped(StopReason),
    /// Anything else (a stored request that no longer decodes, a serializer failure, a panic).
    #[error("{0}")]
    Internal(String),
}

/// A model error names its own document and field (`robot.chains[1].l2`,
/// `settings.local.zeta0[1]`, `carriage`): this is its one conversion into a job error.
impl From<ModelError> for JobError {
    fn from(e: ModelError) -> JobError {
        if let ModelError::Stopped(r) = e {
            return JobError::Stopped(r);
        }
        match e.path() {
            Some(field) => JobError::Invalid(FieldError {
                detail: format!("{field}: {}", e.message()),
                field,
            }),
            None => JobError::Internal(e.to_string()),
        }
    }
}

impl JobError {
    /// As stored on a failed job (`error` of `GET /v1/jobs/{id}`): a stable code, a sentence,
    /// and the field where there is one. Internal detail is not stored (it is logged).
    pub fn to_record(&self) -> redres_api::JobError {
        match self {
            JobError::Invalid(f) => redres_api::JobError {
                code: "invalid_field".into(),
                message: f.detail.clone(),
                field: Some(f.field.clone()).filter(|f| !f.is_empty()),
            },
            JobError::Stopped(r) => redres_api::JobError {
                code: "stopped".into(),
                message: format!("the solve was stopped: {r:?}"),
                field: None,
            },
            JobError::Internal(_) => redres_api::JobError {
                code: "internal".into(),
                message: "the solver failed on this job".into(),
                field: None,
            },
        }
    }
}

/// Validated model inputs of a request.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// The robot.
    pub robot: Robot,
    /// The sampled task.
    pub task: Task,
    /// The settings.
    pub settings: Settings,
}

/// Samples a task spec will have, computed without sampling it (bounds the work before it is
/// done).
fn planned_samples(task: &TaskSpec) -> Option<f64> {
    if let Some(s) = &task.samples {
        return Some(s.pose.len() as f64);
    }
    let w = task.waypoints.as_ref()?;
    let last = w.last()?.t;
    if task.sample_period.is_finite() && task.sample_period > 0.0 && last.is_finite() {
        Some((last / task.sample_period).round() + 1.0)
    } else {
        None
    }
}

/// Build and validate robot, task and settings; error paths are prefixed with the request
/// member (`robot.chains[1].l2`). The task is bounded to `max_samples` (`None`: not bounded,
/// for a request accepted under the bound already).
pub fn validate_inputs(
    robot: Option<RobotSpec>,
    task: &TaskSpec,
    settings: Option<SettingsSpec>,
    max_samples: Option<usize>,
) -> Result<Inputs, JobError> {
    let robot = match robot {
        Some(spec) => Robot::from_spec(spec)?,
        None => Robot::default_prototype(),
    };
    if let (Some(n), Some(max_samples)) = (planned_samples(task), max_samples) {
        if n > max_samples as f64 {
            let field = if task.samples.is_some() {
                "task.samples.pose"
            } else {
                "task.sample_period"
            };
            return Err(FieldError::new(
                field,
                format!(
                    "the task would have {n} samples; this service accepts at most {max_samples}"
                ),
            )
            .into());
        }
    }
    let task = Task::from_spec(task)?;
    let settings = Settings::from_spec(settings.unwrap_or_default())?;
    Ok(Inputs {
        robot,
        task,
        settings,
    })
}

/// A job request validated into the model's values, with its canonical text (what is stored,
/// served by `GET /v1/jobs/{id}/request`, and fingerprinted for idempotency).
#[derive(Debug, Clone)]
pub struct ValidJob {
    /// Robot, task and settings.
    pub inputs: Inputs,
    /// The strategy.
    pub strategy: Strategy,
    /// The request as canonical JSON.
    pub canonical: String,
}

impl ValidJob {
    /// Validate a parsed request, its task bounded to `max_samples`.
    pub fn new(req: &SubmitJob, max_samples: usize) -> Result<ValidJob, JobError> {
        let inputs = validate_inputs(
            req.robot.clone(),
            &req.task,
            req.settings.clone(),
            Some(max_samples),
        )?;
        Ok(ValidJob {
            inputs,
            strategy: req.strategy,
            canonical: canonical_json(req).map_err(|e| JobError::Internal(e.to_string()))?,
        })
    }

    /// Rebuild the values of a request this service stored (its canonical text). It was
    /// validated when accepted, so there are no field paths to report and no bound to apply; a
    /// text that no longer decodes is an internal error (a corrupt record or a newer schema).
    pub fn from_stored(canonical: &str) -> Result<ValidJob, JobError> {
        let req: SubmitJob = serde_json::from_str(canonical)
            .map_err(|e| JobError::Internal(format!("stored request does not decode: {e}")))?;
        let inputs = validate_inputs(req.robot, &req.task, req.settings, None)?;
        Ok(ValidJob {
            inputs,
            strategy: req.strategy,
            canonical: canonical.to_string(),
        })
    }

    /// SHA-256 of the canonical text (the idempotency fingerprint).
    pub fn fingerprint(&self) -> String {
        sha256_hex(self.canonical.as_bytes())
    }
}

/// What a succeeded solve stores.
#[derive(Debug, Clone)]
pub struct Solved {
    /// Canonical plan JSON.
    pub plan: String,
    /// Its SHA-256 (what an approval names).
    pub sha256: String,
    /// `plan.feasible`.
    pub feasible: bool,
    /// The plan's [`JobSummary`] as JSON.
    pub summary: Option<String>,
}

/// Plan a validated job under `ctl` (cancel flag, deadline, progress).
pub fn solve(job: &ValidJob, ctl: &SolveControl) -> Result<Solved, JobError> {
    let i = &job.inputs;
    let plan = redres_model::plan(&i.robot, &i.task, job.strategy, &i.settings, ctl)?;
    let text = canonical_json(&plan).map_err(|e| JobError::Internal(e.to_string()))?;
    Ok(Solved {
        sha256: sha256_hex(text.as_bytes()),
        feasible: plan.feasible,
        summary: JobSummary::of(&plan).to_json(),
        plan: text,
    })
}

/// Evaluate a carriage trajectory on validated inputs: the plan as JSON bytes.
pub fn evaluate(inputs: &Inputs, carriage: &CarriageSpec) -> Result<Vec<u8>, JobError> {
    let carriage = Carriage::from_spec(carriage, &inputs.task)?;
    let plan = redres_model::evaluate(&inputs.robot, &inputs.task, &carriage, &inputs.settings)?;
    plan_json(&plan).map_err(|e| JobError::Internal(e.to_string()))
}

/// Execution records (their `id` and `samples`) as identification's input, the list named
/// `which` in error paths (`records[1].samples[input 5].current`): a record needs the measured
/// position and current of every drive. `POST /v1/identify` and `redres identify` alike.
pub fn recordings(
    which: &str,
    list: &[redres_api::IdentifyRecord],
) -> Result<Vec<redres_model::identify::Recording>, JobError> {
    use redres_model::identify::{Channel, Recording};
    list.iter()
        .enumerate()
        .map(|(i, r)| {
            let channels = r
                .samples
                .iter()
                .map(|d| {
                    let need = |what: &str, v: &Option<Vec<f64>>| {
                        v.clone().ok_or_else(|| {
                            JobError::Invalid(FieldError {
                                field: format!("{which}[{i}].samples[input {}].{what}", d.input),
                                detail: format!(
                                    "{which}[{i}].samples[input {}]: identification needs the \
                                     measured {what}",
                                    d.input
                                ),
                            })
                        })
                    };
                    Ok(Channel {
                        input: d.input,
                        t: d.t.clone(),
                        position: need("position", &d.position)?,
                        current: need("current", &d.current)?,
                    })
                })
                .collect::<Result<Vec<_>, JobError>>()?;
            Ok(Recording {
                name: r.id.clone().unwrap_or_else(|| format!("{which}[{i}]")),
                channels,
            })
        })
        .collect()
}

/// `POST /v1/identify` on its request: the identification report as JSON bytes. Bad input
/// (a robot field, a record without positions or currents, a record too poor to identify from)
/// is an error naming the field as sent (`records[1].samples[input 5].current`).
pub fn identify(req: redres_api::IdentifyRequest) -> Result<Vec<u8>, JobError> {
    use redres_model::identify::IdentifyOptions;
    let robot = match req.robot {
        Some(spec) => Robot::from_spec(spec)?,
        None => Robot::default_prototype(),
    };
    let fit = recordings("records", &req.records)?;
    let check = recordings("check", &req.check)?;
    let opts = IdentifyOptions {
        inertial: req.inertial,
        window: req.window.unwrap_or(IdentifyOptions::default().window),
    };
    // the model numbers checked records after the fitted ones
    let id = redres_model::identify::identify(&robot, &fit, &check, &opts).map_err(|e| {
        let e = JobError::from(e);
        match e {
            JobError::Invalid(mut f) if f.field.starts_with("records[") => {
                if let Some(k) = f.field[8..]
                    .split(']')
                    .next()
                    .and_then(|k| k.parse::<usize>().ok())
                    .filter(|k| *k >= fit.len())
                {
                    let renamed = format!("check[{}]", k - fit.len());
                    f.field = f.field.replacen(&format!("records[{k}]"), &renamed, 1);
                    f.detail = f.detail.replacen(&format!("records[{k}]"), &renamed, 1);
                }
                JobError::Invalid(f)
            }
            other => other,
        }
    })?;
    serde_json::to_vec(&id).map_err(|e| JobError::Internal(e.to_string()))
}

/// The JSON bytes of a plan, as `POST /v1/evaluate` answers it: serde_json's compact text, byte
/// for byte, so every float round-trips exactly (written by [`json_text::to_vec`], which skips
/// the float formatter for zeros). The buffer is sized for the plan up front, about 1 kB a
/// sample (the default task's 261-sample plan is 237 kB): grown by doubling instead, it was
/// reallocated and copied some fifteen times on the way.
///
/// [`json_text::to_vec`]: super::json_text::to_vec
pub fn plan_json(plan: &Plan) -> serde_json::Result<Vec<u8>> {
    super::json_text::to_vec(plan, 1024 * plan.t.len() + 4096)
}

/// What the results table needs of a plan, stored per job when it succeeds. Non-finite values
/// are `None` (JSON null).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JobSummary {
    /// Peak |current| (mechanism + rotor) per motor θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃ (A); the carriage
    /// entries are `None` for a 3-input (`non_redundant`) plan.
    pub max_current: Vec<Option<f64>>,
    /// Worst κ(A′) over the task.
    pub worst_cond_a: Option<f64>,
    /// Means of φ1..φ5, then φ6.
    pub metrics: Vec<Option<f64>>,
    /// Weighted cost.
    pub cost: Option<f64>,
}

fn fin(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl JobSummary {
    /// The summary of a plan.
    pub fn of(plan: &Plan) -> JobSummary {
        let s = &plan.summary;
        let mut max_current: Vec<Option<f64>> = s.max_current.iter().map(|&x| fin(x)).collect();
        max_current.resize(6, None);
        JobSummary {
            max_current,
            worst_cond_a: fin(s.max_cond_a),
            metrics: [s.phi1, s.phi2, s.phi3, s.phi4, s.phi5, s.phi6]
                .into_iter()
                .map(fin)
                .collect(),
            cost: fin(plan.cost),
        }
    }

    /// As stored (compact JSON).
    pub fn to_json(&self) -> Option<String> {
        serde_json::to_string(self).ok()
    }

    /// Largest per-motor peak current (A).
    pub fn peak_current(&self) -> Option<f64> {
        self.max_current
            .iter()
            .flatten()
            .copied()
            .fold(None, |m, x| Some(m.map_or(x, |m: f64| m.max(x))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_errors_get_prefixed() {
        let e = JobError::from(redres_model::Document::Robot.invalid(
            "chains[1].l2",
            -0.1,
            "must be > 0",
        ));
        match e {
            JobError::Invalid(f) => {
                assert_eq!(f.field, "robot.chains[1].l2");
                assert_eq!(f.detail, "robot.chains[1].l2: must be > 0 (got -0.1)");
            }
            other => panic!("{other:?}"),
        }
    }

    /// The evaluate answer is serde_json's own text of the plan, byte for byte, on plans of
    /// the default task with the carriages held (zeros) and moving.
    #[test]
    fn plan_json_is_serde_jsons_text() {
        let task: TaskSpec = serde_json::from_str(redres_model::robot::DEFAULT_TASK_JSON).unwrap();
        let inputs = validate_inputs(None, &task, None, None).unwrap();
        for carriage in [
            serde_json::json!({"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}}),
            serde_json::json!({"quintic": {"initial": [0.01, -0.02, 0.03], "final": [-0.04, 0.05, 0.0]}}),
        ] {
            let spec: CarriageSpec = serde_json::from_value(carriage).unwrap();
            let c = Carriage::from_spec(&spec, &inputs.task).unwrap();
            let plan =
                redres_model::evaluate(&inputs.robot, &inputs.task, &c, &inputs.settings).unwrap();
            let ours = plan_json(&plan).unwrap();
            assert!(ours.len() > 200_000, "{} bytes", ours.len());
            assert!(ours == serde_json::to_vec(&plan).unwrap());
        }
    }

    /// The stored text of an accepted request rebuilds the same job, and its canonical text is
    /// the shared definition's.
    #[test]
    fn stored_request_rebuilds_the_same_job() {
        let req: SubmitJob = serde_json::from_value(serde_json::json!({
            "task": serde_json::from_str::<serde_json::Value>(
                redres_model::robot::DEFAULT_TASK_JSON).unwrap(),
            "strategy": "local",
        }))
        .unwrap();
        let a = ValidJob::new(&req, 100_001).unwrap();
        let v: serde_json::Value = serde_json::from_str(&a.canonical).unwrap();
        assert_eq!(redres_api::canon::canonical_text(&v), a.canonical);
        let b = ValidJob::from_stored(&a.canonical).unwrap();
        assert_eq!(b.strategy, Strategy::Local);
        assert_eq!(b.fingerprint(), a.fingerprint());
        assert_eq!(b.inputs.task.len(), a.inputs.task.len());
        // the bound applies when accepting, not when rebuilding what was accepted
        let e = ValidJob::new(&req, 3).unwrap_err();
        assert!(
            matches!(&e, JobError::Invalid(f) if f.field == "task.sample_period"),
            "{e:?}"
        );
        assert!(ValidJob::from_stored("{not json").is_err());
    }
}
