//! The durable job store: the trait every backend implements, and its record types.
//!
//! Why it exists: the service is stateless; everything accepted lives here, so any replica can
//! die at any moment without losing a job. The queue *is* the store's `queued` jobs: workers take
//! work with [`JobStore::claim_next`], which atomically marks one job `running` under a lease
//! owned by the worker; they keep the lease with [`JobStore::renew`] and finish with
//! [`JobStore::complete`]. A worker that dies stops renewing, its lease expires, and the job is
//! claimable again. Every state transition is a single conditional update, so a late worker
//! (cancelled job, lost lease) cannot overwrite a newer state.
//!
//! One implementation serves both backends ([`sql::SqlStore`] over a [`sql::Dialect`]): the
//! embedded SQLite ([`sqlite::SqliteStore`]) and a PostgreSQL shared by replicas
//! ([`postgres::PostgresStore`], claims with `FOR UPDATE SKIP LOCKED`, the same lease columns).

pub mod postgres;
pub mod sql;
pub mod sqlite;
pub mod study;

use std::collections::BTreeMap;
use std::time::Duration;

use redres_api::{Approval, Execution, ExecutionReport, JobError, JobStatus};
use redres_model::Strategy;
use time::OffsetDateTime;
use uuid::Uuid;

/// Failures of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The store cannot be reached (connection refused, pool closed, busy beyond its timeout).
    #[error("job store unavailable: {0}")]
    Unavailable(String),
    /// A record in the store could not be decoded.
    #[error("corrupt job record {id}: {message}")]
    Corrupt {
        /// Which job.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// Anything else the backend reported.
    #[error("job store error: {0}")]
    Backend(String),
}

/// Result alias of the store.
pub type StoreResult<T> = Result<T, StoreError>;

/// A job to insert.
#[derive(Debug, Clone)]
pub struct NewJob {
    /// Id (UUID v7: time-ordered, so id order is acceptance order).
    pub id: Uuid,
    /// Requested strategy.
    pub strategy: Strategy,
    /// The validated request (`SubmitJob`) as JSON text.
    pub request: String,
    /// Name of the submitting token.
    pub created_by: String,
    /// Acceptance time.
    pub created_at: OffsetDateTime,
    /// `(scoped key, request fingerprint)` when the client sent an `Idempotency-Key`.
    pub idempotency: Option<(String, String)>,
}

/// What [`JobStore::insert`] did.
#[derive(Debug, Clone)]
pub enum Inserted {
    /// A new job.
    Created(JobRecord),
    /// The idempotency key was known with the same request: the existing job.
    Existing(JobRecord),
    /// The idempotency key was known with a different request.
    KeyConflict(Uuid),
}

/// A job as stored (without its plan, which can be large).
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    /// Id.
    pub id: Uuid,
    /// State.
    pub status: JobStatus,
    /// Strategy.
    pub strategy: Strategy,
    /// Progress in `[0, 1]` as last written by the worker.
    pub progress: f64,
    /// Name of the submitting token.
    pub created_by: String,
    /// Acceptance time.
    pub created_at: OffsetDateTime,
    /// Last start by a worker.
    pub started_at: Option<OffsetDateTime>,
    /// Terminal time.
    pub finished_at: Option<OffsetDateTime>,
    /// Times a worker started it.
    pub attempts: u32,
    /// Why it failed or was cancelled.
    pub error: Option<JobError>,
    /// SHA-256 of the canonical plan JSON (succeeded jobs).
    pub plan_sha256: Option<String>,
    /// Feasibility of the plan (succeeded jobs).
    pub feasible: Option<bool>,
    /// Worker lease holder while running.
    pub lease_owner: Option<String>,
    /// Worker lease expiry while running.
    pub lease_expires_at: Option<OffsetDateTime>,
    /// The approval, once approved.
    pub approval: Option<Approval>,
    /// Agent lease holder.
    pub agent_lease_owner: Option<String>,
    /// Agent lease expiry.
    pub agent_lease_expires_at: Option<OffsetDateTime>,
    /// Whether a final execution record was posted (for the current approval).
    pub executed: bool,
    /// The execution the current approval was spent on, once an agent started it.
    pub execution_id: Option<Uuid>,
    /// When the agent started it (the service's clock).
    pub execution_started_at: Option<OffsetDateTime>,
    /// The agent token that started it.
    pub execution_started_by: Option<String>,
    /// The study this job is a child of (studies' children do not count against the
    /// interactive queue bound).
    pub study_id: Option<Uuid>,
}

/// A job claimed by a worker: its record and its request.
#[derive(Debug, Clone)]
pub struct Claimed {
    /// The job, now `running` under the caller's lease.
    pub record: JobRecord,
    /// The request JSON (`SubmitJob`).
    pub request: String,
}

/// How a worker finished a job.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// A plan (feasible or not), as canonical JSON with its digest.
    Succeeded {
        /// Canonical plan JSON.
        plan: String,
        /// Its SHA-256.
        sha256: String,
        /// `plan.feasible`.
        feasible: bool,
        /// The plan's small summary (the domain's `JobSummary` as JSON) for study results.
        summary: Option<String>,
    },
    /// Failed with this error.
    Failed(JobError),
    /// Stopped by a cancel request.
    Cancelled,
}

/// Filter and page of [`JobStore::list`].
#[derive(Debug, Clone, Default)]
pub struct ListQuery {
    /// Only jobs in this state.
    pub status: Option<JobStatus>,
    /// Only jobs older than this id (the cursor).
    pub before: Option<Uuid>,
    /// Page size.
    pub limit: u32,
}

/// What [`JobStore::cancel`] found.
#[derive(Debug, Clone)]
pub enum CancelOutcome {
    /// No such job.
    NotFound,
    /// It was queued or running and is now cancelled (`was` = the previous state).
    Cancelled {
        /// The job after the change.
        record: JobRecord,
        /// Its state before.
        was: JobStatus,
    },
    /// It had already finished; unchanged.
    AlreadyFinished(JobRecord),
}

/// What [`JobStore::approve`] found.
#[derive(Debug, Clone)]
pub enum ApproveOutcome {
    /// No such job.
    NotFound,
    /// Approved now.
    Approved(JobRecord),
    /// Not approvable (not succeeded, or not feasible); the job as it is.
    NotApprovable(JobRecord),
    /// Already approved and not yet run (an approval is immutable; a new one is possible once
    /// the execution it was spent on has a final record).
    AlreadyApproved(JobRecord),
}

/// What [`JobStore::start_execution`] found.
#[derive(Debug, Clone)]
pub enum StartOutcome {
    /// No such job.
    NotFound,
    /// Started now, or already started with this execution id by this agent (a retry).
    Started(JobRecord),
    /// Not startable by this agent with this id; the job as it is (the caller says why).
    Refused(JobRecord),
}

/// What [`JobStore::add_execution`] did.
#[derive(Debug, Clone)]
pub enum AddedExecution {
    /// Stored as a new record.
    Created(Execution),
    /// Replaced the record the service wrote when it presumed the agent lost (same id).
    Replaced(Execution),
    /// A record with this id exists (a retry, or the service's presumption answered by a
    /// record that is not final): the stored one, unchanged.
    Existing(Execution),
}

/// `recorded_by` of the records the service writes itself (an agent lost during execution).
pub const SERVICE_RECORDER: &str = "service";

/// Startup recovery result.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Recovery {
    /// Running jobs put back in the queue.
    pub requeued: u64,
    /// Running jobs that had used up their attempts and were marked failed.
    pub abandoned: u64,
}

/// A durable job store. All methods are atomic; state transitions are conditional. The study
/// methods are in [`study::StudyStore`].
#[async_trait::async_trait]
pub trait JobStore: study::StudyStore + Send + Sync + 'static {
    /// Check that the store answers.
    async fn ping(&self) -> StoreResult<()>;

    /// Insert a new job, honouring its idempotency key.
    async fn insert(&self, job: NewJob) -> StoreResult<Inserted>;

    /// The job with an idempotency key (scoped), if any, with its fingerprint.
    async fn find_idempotent(&self, key: &str) -> StoreResult<Option<(JobRecord, String)>>;

    /// One job.
    async fn get(&self, id: Uuid) -> StoreResult<Option<JobRecord>>;

    /// The plan JSON of a job, if it has one.
    async fn plan(&self, id: Uuid) -> StoreResult<Option<String>>;

    /// The request JSON (`SubmitJob`, as accepted) of a job; `None` when there is no such job.
    async fn request(&self, id: Uuid) -> StoreResult<Option<String>>;

    /// A page of jobs, newest first.
    async fn list(&self, q: &ListQuery) -> StoreResult<Vec<JobRecord>>;

    /// Number of jobs per state (every state present, 0 if none).
    async fn counts(&self) -> StoreResult<BTreeMap<JobStatus, u64>>;

    /// Claim the oldest claimable job — `queued`, or `running` with an expired lease — for
    /// `worker`, with a lease of `lease`: it becomes `running`, `attempts` + 1.
    async fn claim_next(&self, worker: &str, lease: Duration) -> StoreResult<Option<Claimed>>;

    /// Extend `worker`'s lease on a running job and record progress (the record keeps the
    /// largest progress any attempt reported: what readers see never goes backwards). `false`
    /// when the job is no longer running under that lease (cancelled, or lease lost): the
    /// worker must stop.
    async fn renew(
        &self,
        id: Uuid,
        worker: &str,
        lease: Duration,
        progress: f64,
    ) -> StoreResult<bool>;

    /// Finish a running job held by `worker`. `false` (and no change) when the job is no longer
    /// running under that lease.
    async fn complete(&self, id: Uuid, worker: &str, outcome: Outcome) -> StoreResult<bool>;

    /// Give a running job back to the queue (graceful shutdown). `false` if not held.
    async fn release(&self, id: Uuid, worker: &str) -> StoreResult<bool>;

    /// Cancel a queued or running job. `progress` is the live progress the canceller has seen
    /// (0 if none): the record keeps the larger of it and its own, so a reader never sees the
    /// cancelled job behind what it saw running.
    async fn cancel(&self, id: Uuid, by: &str, progress: f64) -> StoreResult<CancelOutcome>;

    /// Requeue running jobs whose worker is gone. With `all_running`, every running job (an
    /// embedded store at startup: no other process can be running them); otherwise only jobs
    /// whose lease expired. Jobs that already had `max_attempts` starts are marked failed
    /// (`abandoned`) instead, so a job that crashes the process cannot crash it forever.
    async fn requeue_orphans(&self, all_running: bool, max_attempts: u32) -> StoreResult<Recovery>;

    /// Approve a succeeded, feasible, not yet approved job.
    async fn approve(&self, id: Uuid, approval: Approval) -> StoreResult<ApproveOutcome>;

    /// Lease the oldest approved, not yet executed job for `rig` to `agent` (a job whose agent
    /// lease expired, or that `agent` itself holds, counts as free).
    async fn lease_for_agent(
        &self,
        rig: &str,
        agent: &str,
        lease: Duration,
    ) -> StoreResult<Option<JobRecord>>;

    /// Mark the approval of job `id` spent: `agent`, holding an unexpired agent lease on it,
    /// starts execution `execution_id`; the agent lease is renewed for `lease`. A job that
    /// is started is never leased again. Idempotent for the same agent and id.
    async fn start_execution(
        &self,
        id: Uuid,
        agent: &str,
        execution_id: Uuid,
        lease: Duration,
    ) -> StoreResult<StartOutcome>;

    /// Started executions whose agent lease expired without a final record: each gets a
    /// `failed` record (id = its execution id, `recorded_by` [`SERVICE_RECORDER`]) built by
    /// `report(job record)`, and its job is marked executed. Returns the records written.
    async fn expire_started(
        &self,
        report: for<'j> fn(&'j JobRecord) -> ExecutionReport,
    ) -> StoreResult<Vec<Execution>>;

    /// Store an execution record; a final one marks the job executed and ends the agent lease.
    /// One record per id: a record whose id exists replaces it only when the existing one was
    /// written by the service ([`SERVICE_RECORDER`]) and the new one is final.
    async fn add_execution(&self, exec: &Execution, is_final: bool) -> StoreResult<AddedExecution>;

    /// The execution records of a job, oldest first.
    async fn executions(&self, job: Uuid) -> StoreResult<Vec<Execution>>;

    /// Close connections (graceful shutdown).
    async fn close(&self);
}

/// Milliseconds since the Unix epoch, as both SQL backends store times.
pub(crate) fn to_ms(t: OffsetDateTime) -> i64 {
    (t.unix_timestamp_nanos() / 1_000_000) as i64
}

/// Inverse of [`to_ms`] (the epoch for an out-of-range value).
pub(crate) fn from_ms(ms: i64) -> OffsetDateTime {
    OffsetDateTime::from_unix_timestamp_nanos(ms as i128 * 1_000_000)
        .unwrap_or(OffsetDateTime::UNIX_EPOCH)
}

/// A duration in whole milliseconds, saturating.
pub(crate) fn dur_ms(d: Duration) -> i64 {
    d.as_millis().min(i64::MAX as u128) as i64
}

/// Jobs by state from `(status, count)` rows of a `GROUP BY status` query: every state present,
/// zero where no row names it; unknown status strings (a newer schema) are ignored.
pub(crate) fn counts_from(rows: Vec<(String, i64)>) -> BTreeMap<JobStatus, u64> {
    let mut out: BTreeMap<JobStatus, u64> = JobStatus::ALL.iter().map(|s| (*s, 0)).collect();
    for (s, n) in rows {
        if let Ok(s) = s.parse::<JobStatus>() {
            out.insert(s, n.max(0) as u64);
        }
    }
    out
}

/// An sqlx error as a store error: pool/IO trouble and a server going away are `Unavailable`
/// (retryable; the service answers 503), the rest `Backend`.
pub(crate) fn backend(e: sqlx::Error) -> StoreError {
    match e {
        sqlx::Error::PoolTimedOut | sqlx::Error::PoolClosed | sqlx::Error::Io(_) => {
            StoreError::Unavailable(e.to_string())
        }
        // the server is going away or cannot take connections: SQLSTATE class 08 (connection
        // exception) and 57P01..57P03 (admin shutdown, crash shutdown, cannot connect now)
        sqlx::Error::Database(ref d)
            if d.code()
                .is_some_and(|c| c.starts_with("08") || c.starts_with("57P")) =>
        {
            StoreError::Unavailable(e.to_string())
        }
        other => StoreError::Backend(other.to_string()),
    }
}

/// A stored row that cannot be read back.
pub(crate) fn corrupt(id: &str, m: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        id: id.to_string(),
        message: m.to_string(),
    }
}
