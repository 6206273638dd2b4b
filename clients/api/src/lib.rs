//! # redres-api: the typed shapes of the redres HTTP API, version 1
//!
//! Why this crate exists: the service (`redres-service`) and its Rust clients (the edge agent, the
//! end-to-end tests, load tools) must agree on every request and response body. Defining them once
//! here, with serde and utoipa schemas, means the OpenAPI document, the server and the clients
//! cannot drift apart. Paths, verbs and field names follow `service/docs/INTERFACE.md`; fields may be added,
//! never renamed.
//!
//! Plans themselves are [`redres_model::Plan`]; robot, task, settings and carriage documents are
//! the model's spec types, re-exported here for convenience.

use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

pub use redres_model::{CarriageSpec, Plan, RobotSpec, SettingsSpec, Strategy, TaskSpec};

pub mod canon;
pub mod plan_csv;
pub mod studies;
pub use studies::*;

/// API path prefix of version 1.
pub const V1: &str = "/v1";

/// Media type of a plan as CSV (`GET /v1/jobs/{id}/plan` with `Accept: text/csv`).
pub const TEXT_CSV: &str = "text/csv";

/// Media type of every error body (RFC 9457).
pub const PROBLEM_JSON: &str = "application/problem+json";

/// Header carrying a client-chosen key that makes `POST /v1/jobs` idempotent.
pub const IDEMPOTENCY_KEY: &str = "Idempotency-Key";

/// A job's lifecycle state.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize, ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Accepted and waiting for a worker.
    Queued,
    /// A worker is solving it.
    Running,
    /// The plan is available (feasible or not).
    Succeeded,
    /// The solve failed (bad input detected late, time limit, internal error).
    Failed,
    /// Cancelled before it finished.
    Cancelled,
}

impl JobStatus {
    /// Every state, in lifecycle order.
    pub const ALL: [JobStatus; 5] = [
        JobStatus::Queued,
        JobStatus::Running,
        JobStatus::Succeeded,
        JobStatus::Failed,
        JobStatus::Cancelled,
    ];

    /// The wire name.
    pub fn as_str(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Cancelled => "cancelled",
        }
    }

    /// Whether the job can no longer change state.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }
}

impl std::fmt::Display for JobStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for JobStatus {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        JobStatus::ALL
            .into_iter()
            .find(|x| x.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown status {s:?}; expected one of queued, running, succeeded, failed, cancelled"
                )
            })
    }
}

/// `POST /v1/jobs`: plan a task with a strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "task": {"sample_period": 0.005, "waypoints": [
        {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}]},
    "strategy": "two_stage"
}))]
pub struct SubmitJob {
    /// The robot; absent = the service's default robot (the prototype).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotSpec>,
    /// The platform trajectory.
    pub task: TaskSpec,
    /// Redundancy-resolution strategy.
    pub strategy: Strategy,
    /// Planner settings; absent = defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<SettingsSpec>,
}

/// `202 Accepted` answer of `POST /v1/jobs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a11", "status": "queued"}))]
pub struct Accepted {
    /// Job id (also in the `Location` header).
    pub id: Uuid,
    /// Status at the time of the answer (`queued`, or the existing job's status on an
    /// idempotent retry).
    pub status: JobStatus,
}

/// Who approved a plan, when, for which rig, and the digest of exactly what was approved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "plan_sha256": "9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4",
    "approved_by": "alice",
    "approved_at": "2026-12-15T01:02:03Z",
    "rig": "rig-1"
}))]
pub struct Approval {
    /// SHA-256 (hex) of the plan's canonical JSON (compact, object keys sorted).
    pub plan_sha256: String,
    /// Name of the approver's token.
    pub approved_by: String,
    /// When (RFC 3339, UTC).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub approved_at: OffsetDateTime,
    /// The rig the plan may run on.
    pub rig: String,
}

/// A job as `GET /v1/jobs/{id}` returns it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a11", "status": "running", "progress": 0.42, "eta_s": 3.1,
    "strategy": "two_stage", "created_at": "2026-12-15T01:00:00Z", "started_at": "2026-12-15T01:00:01Z"
}))]
pub struct Job {
    /// Job id.
    pub id: Uuid,
    /// Lifecycle state.
    pub status: JobStatus,
    /// Progress of the solve in `[0, 1]` (1 once succeeded). It never decreases: a cancelled
    /// job keeps the progress it had reached, and a job restarted after a lost worker shows the
    /// furthest any attempt got.
    #[schema(minimum = 0.0, maximum = 1.0)]
    pub progress: f64,
    /// Estimated time left (s) while the job runs, where the solver can give one: the elapsed
    /// time of the attempt times (1 − p)/p, p being the used fraction of the solver's budget
    /// (direct_global: cost evaluations out of `max_evaluations`; local and two_stage: task
    /// samples integrated), at most the time to the job's time limit. `null` for
    /// non_redundant, before 1 % of the budget, on a replica that is not running the job, and
    /// once finished. A solve that converges before its budget is used ends sooner.
    #[serde(default)]
    #[schema(minimum = 0.0)]
    pub eta_s: Option<f64>,
    /// Requested strategy.
    pub strategy: Strategy,
    /// When the job was accepted.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: OffsetDateTime,
    /// When a worker last started it.
    #[serde(
        default,
        with = "time::serde::rfc3339::option",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub started_at: Option<OffsetDateTime>,
    /// When it reached a terminal state.
    #[serde(
        default,
        with = "time::serde::rfc3339::option",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub finished_at: Option<OffsetDateTime>,
    /// Why it failed (for `failed`), or who cancelled it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<JobError>,
    /// Whether the plan is feasible (once succeeded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub feasible: Option<bool>,
    /// The approval, once approved.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approval: Option<Approval>,
    /// How many times a worker started it (more than 1 after a crash or a lost lease).
    #[serde(default)]
    pub attempts: u32,
    /// The study this job is a child of (`GET /v1/studies/{id}`); absent for a job submitted
    /// on its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study_id: Option<Uuid>,
    /// The execution the current approval was spent on, once an agent started it
    /// (`POST /v1/jobs/{id}/start`): from then on the job is never leased again, and a new run
    /// needs a new approval (possible once the execution has a final record).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<ExecutionStart>,
}

/// `POST /v1/jobs/{id}/start` `{rig, plan_sha256, execution_id}`: the agent tells the service,
/// before its first motion frame, that it starts executing the job it leased. The approval is
/// spent: the job is never leased again. The execution's record (from the agent, or from the
/// service when the started lease expires without one) carries the same `execution_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "rig": "rig-1", "plan_sha256": "9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4",
    "execution_id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12"
}))]
pub struct StartRequest {
    /// The rig (must match the approval).
    #[schema(pattern = r"^[A-Za-z0-9._-]{1,64}$", min_length = 1, max_length = 64)]
    pub rig: String,
    /// Digest of the plan about to run (must match the approval).
    pub plan_sha256: String,
    /// The agent's id for this execution (a UUID it spooled with its "started" mark); its
    /// record must name the same id.
    pub execution_id: Uuid,
}

/// A started execution of a job (`200` answer of `POST /v1/jobs/{id}/start`, and
/// `Job.execution`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ExecutionStart {
    /// The execution's id (the id of its record).
    pub execution_id: Uuid,
    /// Name of the agent token that started it.
    pub started_by: String,
    /// When the service took the start (RFC 3339, UTC).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub started_at: OffsetDateTime,
    /// Until when the started execution is the agent's: without a final record by then the
    /// service records it `failed` ("agent lost during execution").
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub lease_expires_at: OffsetDateTime,
    /// Whether a final record exists.
    pub recorded: bool,
}

/// Why a job failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobError {
    /// Stable code (`invalid_field`, `abandoned`, `internal`, `cancelled`; `time_limit` only for
    /// a solver that could not return its best plan at the limit).
    pub code: String,
    /// Human-readable detail.
    pub message: String,
    /// Field path for bad input detected by the solver.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

/// `GET /v1/jobs`: one page, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobList {
    /// The jobs of this page.
    pub items: Vec<Job>,
    /// Pass as `cursor` for the next page; absent on the last page.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_cursor: Option<String>,
}

/// `POST /v1/jobs/{id}/approval`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"rig": "rig-1"}))]
pub struct ApprovalRequest {
    /// The rig the plan is approved for (1 to 64 characters: letters, digits, `-`, `_`, `.`).
    #[schema(pattern = r"^[A-Za-z0-9._-]{1,64}$", min_length = 1, max_length = 64)]
    pub rig: String,
}

/// `POST /v1/evaluate`: the plan implied by a given carriage trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "task": {"sample_period": 0.005, "waypoints": [
        {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}]},
    "carriage": {"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}}
}))]
pub struct EvaluateRequest {
    /// The robot; absent = the default robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotSpec>,
    /// The platform trajectory.
    pub task: TaskSpec,
    /// The carriage trajectory to evaluate.
    pub carriage: CarriageSpec,
    /// Settings; absent = defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<SettingsSpec>,
}

/// `POST /v1/identify`: fit a robot's friction (and inertial base parameters) to execution
/// records (model/docs/MODEL.md §11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "records": [{"id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12", "samples": [
        {"input": 1, "t": [0.0, 0.005], "position": [0.52, 0.521], "current": [0.11, 0.12]}
    ]}],
    "inertial": true
}))]
pub struct IdentifyRequest {
    /// The robot the records were planned with; absent = the default robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotSpec>,
    /// The records to fit: stored execution records as `GET /v1/jobs/{id}/executions`
    /// returns them (their `samples` with `t`, `position` and `current` of all six inputs).
    #[schema(min_items = 1, max_items = 16)]
    pub records: Vec<IdentifyRecord>,
    /// Records the fit does not see, to check its prediction on.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(max_items = 16)]
    pub check: Vec<IdentifyRecord>,
    /// Also fit the identifiable inertial base parameters.
    #[serde(default)]
    pub inertial: bool,
    /// Width of the window that differentiates the positions (s), > 0; default 0.4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(exclusive_minimum = 0.0)]
    pub window: Option<f64>,
}

/// One record of [`IdentifyRequest`]: a stored execution record, of which `id` and `samples`
/// are read (its other fields are ignored, so a record from `GET /v1/jobs/{id}/executions` goes
/// in as it is).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"id": "01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12", "samples": [
    {"input": 4, "t": [0.0, 0.005], "position": [0.0, 0.00001], "current": [0.3, 0.31]}
]}))]
pub struct IdentifyRecord {
    /// A name for the report (the record's id).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<String>,
    /// Measured samples per drive.
    pub samples: Vec<DriveSamples>,
}

/// Largest number of records (fitted or checked) in one `POST /v1/identify`.
pub const MAX_IDENTIFY_RECORDS: usize = 16;

/// `POST /v1/agent/lease`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"rig": "rig-1"}))]
pub struct LeaseRequest {
    /// The rig this agent drives.
    #[schema(pattern = r"^[A-Za-z0-9._-]{1,64}$", min_length = 1, max_length = 64)]
    pub rig: String,
}

/// `200` answer of `POST /v1/agent/lease`: an approved job to execute, leased to the caller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Lease {
    /// The job to execute; fetch its plan at `plan_url`.
    pub job_id: Uuid,
    /// Digest the agent must check the fetched plan against.
    pub plan_sha256: String,
    /// The approval this execution relies on.
    pub approval: Approval,
    /// Until when the job is reserved for this agent; post an execution record before then
    /// (or lease again to renew), or the job is offered to another agent.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub lease_expires_at: OffsetDateTime,
    /// Where to fetch the plan (`/v1/jobs/{id}/plan`).
    pub plan_url: String,
}

/// How an execution on the rig ended (or how far it got).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ExecutionStatus {
    /// Still running (a progress report; the lease stays).
    Running,
    /// Ran to the end.
    Completed,
    /// Stopped by the agent or an operator.
    Aborted,
    /// A fault stopped it (drive fault, limit, communication).
    Failed,
    /// The agent refused the plan before sending any motion frame (hash mismatch, a rig limit,
    /// an unreadable plan); the first event (kind `refused`) says why.
    Refused,
}

impl ExecutionStatus {
    /// Whether this record closes the execution (releases the lease, job no longer leasable).
    pub fn is_final(self) -> bool {
        !matches!(self, ExecutionStatus::Running)
    }
}

/// One event during an execution (state change, fault, emergency stop).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"t": 0.0, "kind": "started"}))]
#[serde(deny_unknown_fields)]
pub struct ExecutionEvent {
    /// Seconds since the start of the execution.
    pub t: f64,
    /// Short kind (`started`, `fault`, `estop`, `finished`, ...).
    pub kind: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// Measured samples of one drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"input": 4, "t": [0.0, 0.005], "position": [0.0, 0.0001], "current": [0.1, 0.2]}))]
#[serde(deny_unknown_fields)]
pub struct DriveSamples {
    /// Input number 1..=6 (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃).
    #[schema(minimum = 1, maximum = 6)]
    pub input: u8,
    /// Sample times (s since the start).
    pub t: Vec<f64>,
    /// Measured position (rad or m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Vec<f64>>,
    /// Measured velocity (rad/s or m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Measured motor current (A).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<Vec<f64>>,
    /// When the agent received each sample (s since the start, same clock as `t`). The drive
    /// latched sample k between `t[k]` (the SYNC it answers) and `received[k]`, so the pair
    /// bounds the instant a measurement belongs to even when a bus or a simulated rig is late.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub received: Option<Vec<f64>>,
}

/// `POST /v1/jobs/{id}/executions`: what happened on the rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "rig": "rig-1", "plan_sha256": "9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4",
    "status": "completed",
    "events": [{"t": 0.0, "kind": "started"}, {"t": 1.3, "kind": "finished"}],
    "samples": [{"input": 4, "t": [0.0, 0.005], "current": [0.1, 0.12]}]
}))]
pub struct ExecutionReport {
    /// The rig it ran on (must match the approval).
    #[schema(pattern = r"^[A-Za-z0-9._-]{1,64}$", min_length = 1, max_length = 64)]
    pub rig: String,
    /// Digest of the plan that was executed (must match the approval).
    pub plan_sha256: String,
    /// How it ended.
    pub status: ExecutionStatus,
    /// Events in time order.
    #[serde(default)]
    pub events: Vec<ExecutionEvent>,
    /// Measured samples per drive.
    #[serde(default)]
    pub samples: Vec<DriveSamples>,
    /// The execution this record closes (the id given to `POST /v1/jobs/{id}/start`); it
    /// becomes the record's `id`. One record per execution id: a record posted again with the
    /// same id is answered with the stored one, and an agent's record replaces the one the
    /// service wrote when it presumed the agent lost. Absent for a refusal before any start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution_id: Option<Uuid>,
}

/// A stored execution record (`201` answer, and items of `GET /v1/jobs/{id}/executions`).
/// Its OpenAPI schema is [`ExecutionSchema`]'s: one flat object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Execution {
    /// Record id.
    pub id: Uuid,
    /// The job executed.
    pub job_id: Uuid,
    /// Name of the agent token that posted it.
    pub recorded_by: String,
    /// When it was stored.
    #[serde(with = "time::serde::rfc3339")]
    pub recorded_at: OffsetDateTime,
    /// The report as posted.
    #[serde(flatten)]
    pub report: ExecutionReport,
}

/// The OpenAPI schema of [`Execution`] (named `Execution`), written out flat. utoipa renders the
/// `#[serde(flatten)]` report as an `allOf` with [`ExecutionReport`], whose
/// `additionalProperties: false` (it denies unknown fields) then rejects the record's own `id`,
/// `job_id`, `recorded_by`, `recorded_at`: every real record violated the spec (schemathesis).
/// A test checks that the fields here are exactly the serialized record's.
#[derive(ToSchema)]
#[schema(as = Execution)]
#[allow(dead_code)]
pub struct ExecutionSchema {
    /// Record id.
    id: Uuid,
    /// The job executed.
    job_id: Uuid,
    /// Name of the agent token that posted it.
    recorded_by: String,
    /// When it was stored (RFC 3339, UTC).
    #[schema(value_type = String, format = DateTime)]
    recorded_at: String,
    /// The rig it ran on.
    rig: String,
    /// Digest of the plan that was executed.
    plan_sha256: String,
    /// How it ended.
    status: ExecutionStatus,
    /// Events in time order.
    events: Vec<ExecutionEvent>,
    /// Measured samples per drive.
    samples: Vec<DriveSamples>,
    /// The execution this record closes (equal to `id`), when it was started.
    execution_id: Option<Uuid>,
}

impl utoipa::PartialSchema for Execution {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        ExecutionSchema::schema()
    }
}

impl ToSchema for Execution {
    fn name() -> std::borrow::Cow<'static, str> {
        ExecutionSchema::name()
    }

    fn schemas(
        schemas: &mut Vec<(
            String,
            utoipa::openapi::RefOr<utoipa::openapi::schema::Schema>,
        )>,
    ) {
        ExecutionSchema::schemas(schemas)
    }
}

/// `GET /v1/jobs/{id}/executions`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ExecutionList {
    /// Oldest first.
    pub items: Vec<Execution>,
}

/// A bearer token's role (service/docs/INTERFACE.md): every role includes `reader`; `admin` includes all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TokenRole {
    /// Read jobs, plans and executions.
    Reader,
    /// Submit, cancel, evaluate.
    Planner,
    /// Approve plans for a rig.
    Approver,
    /// Lease approved jobs, post execution records.
    Agent,
    /// Everything.
    Admin,
}

/// `GET /v1/whoami`: who the presented token is and what it may do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({"subject": "alice", "role": "approver", "roles": ["approver", "reader"]}))]
pub struct Whoami {
    /// The token's name: what approvals (`approved_by`), executions (`recorded_by`) and jobs
    /// record as the caller.
    pub subject: String,
    /// The token's role.
    pub role: TokenRole,
    /// Every role the token may act as (its role, plus `reader`; every role for `admin`).
    pub roles: Vec<TokenRole>,
}

/// An error body (RFC 9457 `application/problem+json`) with redres extensions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "https://redres.dev/problems/invalid_field", "title": "Unprocessable Entity", "status": 422,
    "detail": "robot.chains[1].l2: must be > 0 (got -0.1)", "code": "invalid_field",
    "field": "robot.chains[1].l2"
}))]
pub struct Problem {
    /// URI naming the problem type.
    #[serde(rename = "type")]
    pub type_: String,
    /// Short summary of the problem type.
    pub title: String,
    /// HTTP status code.
    pub status: u16,
    /// This occurrence, for humans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// Stable machine-readable code (`invalid_field`, `limit_exceeded`, `parse_error`, `not_found`, `conflict`,
    /// `queue_full`, `overloaded`, `unauthorized`, `forbidden`, `payload_too_large`,
    /// `unsupported_media_type`, `method_not_allowed`, `timeout`, `not_ready`, `internal`).
    pub code: String,
    /// Path of the offending field, for bad input (`robot.chains[1].l2`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

/// `GET /healthz` and `GET /readyz`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ok`, or `not_ready`.
    pub status: String,
    /// Per-check detail (`store`, `workers`).
    #[serde(default)]
    pub checks: std::collections::BTreeMap<String, String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_round_trips() {
        for s in JobStatus::ALL {
            assert_eq!(s.as_str().parse::<JobStatus>().unwrap(), s);
            let j = serde_json::to_string(&s).unwrap();
            assert_eq!(j, format!("\"{}\"", s.as_str()));
        }
        assert!("done".parse::<JobStatus>().is_err());
    }

    #[test]
    fn submit_rejects_unknown_field() {
        let v = serde_json::json!({"task": {"sample_period": 0.01, "waypoints": []},
            "strategy": "local", "bogus": 1});
        assert!(serde_json::from_value::<SubmitJob>(v).is_err());
    }

    #[test]
    fn execution_flattens_report() {
        let e = Execution {
            id: Uuid::nil(),
            job_id: Uuid::nil(),
            recorded_by: "agent".into(),
            recorded_at: OffsetDateTime::UNIX_EPOCH,
            report: ExecutionReport {
                rig: "r".into(),
                plan_sha256: "x".into(),
                status: ExecutionStatus::Completed,
                events: vec![],
                samples: vec![],
                execution_id: None,
            },
        };
        let v = serde_json::to_value(&e).unwrap();
        assert_eq!(v["rig"], "r");
        assert_eq!(v["status"], "completed");
        let back: Execution = serde_json::from_value(v).unwrap();
        assert_eq!(back, e);
    }

    #[test]
    fn execution_schema_is_flat_and_has_exactly_the_records_fields() {
        let e = Execution {
            id: Uuid::nil(),
            job_id: Uuid::nil(),
            recorded_by: "agent".into(),
            recorded_at: OffsetDateTime::UNIX_EPOCH,
            report: ExecutionReport {
                rig: "r".into(),
                plan_sha256: "x".into(),
                status: ExecutionStatus::Running,
                events: vec![],
                samples: vec![],
                execution_id: Some(Uuid::nil()),
            },
        };
        let v = serde_json::to_value(&e).unwrap();
        let mut fields: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        fields.sort();
        let schema = serde_json::to_value(<Execution as utoipa::PartialSchema>::schema()).unwrap();
        assert!(schema.get("allOf").is_none(), "{schema}");
        assert!(schema.get("additionalProperties").is_none(), "{schema}");
        let mut props: Vec<String> = schema["properties"]
            .as_object()
            .unwrap()
            .keys()
            .cloned()
            .collect();
        props.sort();
        assert_eq!(props, fields);
        assert_eq!(<Execution as ToSchema>::name(), "Execution");
    }
}
