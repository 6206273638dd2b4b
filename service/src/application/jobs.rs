//! [`Jobs`]: submit, view, cancel, approve, lease and record executions of planning jobs, and
//! evaluate at once.
//!
//! Why it exists: each of these is a rule of the service, not of HTTP — a submit refuses while
//! shutting down, sheds load when the queue is full, honours its idempotency key, validates once
//! ([`ValidJob`]), reserves a place, stores, and wakes a worker; a cancel gives the place back
//! (only for jobs that took one, [`queue::takes_place`]) and stops a running solver. The HTTP
//! handlers call these methods and translate their answers, nothing more.

use std::sync::Arc;
use std::time::Duration;

use redres_api::{
    Approval, EvaluateRequest, Execution, ExecutionEvent, ExecutionReport, ExecutionStart,
    ExecutionStatus, IdentifyRequest, Job, JobStatus, StartRequest, SubmitJob,
    MAX_IDENTIFY_RECORDS,
};
use time::OffsetDateTime;
use tokio::sync::Semaphore;
use uuid::Uuid;

use super::pool::Pool;
use super::{queue, AppError};
use crate::config::Config;
use crate::domain::agent::{check_report, check_rig};
use crate::domain::jobs::{evaluate, validate_inputs, ValidJob};
use crate::domain::FieldError;
use crate::metrics::{Metrics, Snapshot};
use crate::store::{
    AddedExecution, ApproveOutcome, CancelOutcome, Inserted, JobRecord, JobStore, ListQuery,
    NewJob, StartOutcome,
};

/// The job side of the service (cheap to clone).
#[derive(Clone)]
pub struct Jobs {
    store: Arc<dyn JobStore>,
    pool: Pool,
    metrics: Arc<Metrics>,
    config: Arc<Config>,
    eval_slots: Arc<Semaphore>,
}

impl std::fmt::Debug for Jobs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Jobs").field("pool", &self.pool).finish()
    }
}

/// A page of jobs and the cursor of the next one.
#[derive(Debug, Clone)]
pub struct Page {
    /// The jobs, newest first.
    pub items: Vec<Job>,
    /// The last id of this page when there is a next one.
    pub next_cursor: Option<String>,
}

/// An approved job leased to an agent.
#[derive(Debug, Clone)]
pub struct Leased {
    /// The job.
    pub id: Uuid,
    /// Its approval.
    pub approval: Approval,
    /// Lease end.
    pub expires: OffsetDateTime,
}

/// Readiness of this replica: each check's state, and whether all pass.
#[derive(Debug, Clone)]
pub struct Readiness {
    /// `store`, `workers` → `ok` or what is wrong.
    pub checks: std::collections::BTreeMap<String, String>,
    /// Why not ready, if not.
    pub not_ready: Option<String>,
}

/// The started execution of a job record, if any.
fn execution_start(r: &JobRecord) -> Option<ExecutionStart> {
    Some(ExecutionStart {
        execution_id: r.execution_id?,
        started_by: r.execution_started_by.clone().unwrap_or_default(),
        started_at: r.execution_started_at?,
        // After a final record the lease is gone: the start time stands in.
        lease_expires_at: r
            .agent_lease_expires_at
            .or(r.execution_started_at)
            .unwrap_or(OffsetDateTime::UNIX_EPOCH),
        recorded: r.executed,
    })
}

/// The record the service writes for a started execution whose agent lease expired without a
/// final record: `failed`, naming the execution and the last contact.
fn lost_report(r: &JobRecord) -> ExecutionReport {
    let approval = r.approval.as_ref();
    let eid = r.execution_id.map(|u| u.to_string()).unwrap_or_default();
    let started = r
        .execution_started_at
        .and_then(|t| {
            t.format(&time::format_description::well_known::Rfc3339)
                .ok()
        })
        .unwrap_or_else(|| "unknown".into());
    let by = r.execution_started_by.as_deref().unwrap_or("unknown");
    let message = format!(
        "agent stopped during execution: agent lost during execution {eid}; last contact          {started} (start by {by}); no record before its lease expired. The drives' own          supervision (consumer heartbeat, IPM buffer) is what stopped them; the last state known          to the service is \"started\""
    );
    ExecutionReport {
        rig: approval.map(|a| a.rig.clone()).unwrap_or_default(),
        plan_sha256: approval.map(|a| a.plan_sha256.clone()).unwrap_or_default(),
        status: ExecutionStatus::Failed,
        events: vec![
            ExecutionEvent {
                t: 0.0,
                kind: "agent_lost".into(),
                message: Some(message.clone()),
            },
            ExecutionEvent {
                t: 0.0,
                kind: "cause".into(),
                message: Some(message),
            },
        ],
        samples: Vec::new(),
        execution_id: r.execution_id,
    }
}

fn not_found(id: Uuid) -> AppError {
    AppError::NotFound(format!("no job {id}"))
}

impl Jobs {
    /// Jobs over `store` and `pool`.
    pub fn new(
        store: Arc<dyn JobStore>,
        pool: Pool,
        metrics: Arc<Metrics>,
        config: Arc<Config>,
        eval_slots: Arc<Semaphore>,
    ) -> Jobs {
        Jobs {
            store,
            pool,
            metrics,
            config,
            eval_slots,
        }
    }

    /// The API view of a stored job: for a job running on this process, its live progress and
    /// estimate of the time left. Progress is the larger of the live value and the stored one
    /// (the furthest any attempt got, raised at cancel to what was seen live), so it never
    /// goes backwards for a reader of this process.
    pub fn view(&self, r: JobRecord) -> Job {
        let (progress, eta_s) = match r.status {
            JobStatus::Running => match self.pool.live(r.id) {
                Some((p, eta)) => (p.max(r.progress), eta),
                None => (r.progress, None),
            },
            JobStatus::Succeeded => (1.0, None),
            _ => (r.progress, None),
        };
        let execution = execution_start(&r);
        Job {
            id: r.id,
            status: r.status,
            progress,
            eta_s,
            strategy: r.strategy,
            created_at: r.created_at,
            started_at: r.started_at,
            finished_at: r.finished_at,
            error: r.error,
            feasible: r.feasible,
            approval: r.approval,
            attempts: r.attempts,
            study_id: r.study_id,
            execution,
        }
    }

    /// Accept a job for `by` (the token name), with an optional scoped idempotency key: the
    /// stored record (a new one, or the one the key already names with the same request).
    pub async fn submit(
        &self,
        by: &str,
        key: Option<String>,
        req: SubmitJob,
    ) -> Result<JobRecord, AppError> {
        if self.pool.draining() {
            return Err(AppError::ShuttingDown);
        }
        // Load shedding first: with the queue full and no key to honour, the answer is 429
        // whatever the body holds, so do not spend validation, canonical JSON and a digest on
        // it. (The reservation below is what enforces the bound; this is only the cheap early
        // refusal.)
        if key.is_none() && self.pool.outstanding() >= self.pool.capacity() {
            self.metrics.rejected("queue_full");
            return Err(AppError::QueueFull(self.pool.capacity()));
        }
        let job = ValidJob::new(&req, self.config.max_job_samples)?;
        let fingerprint = job.fingerprint();
        if let Some(k) = &key {
            if let Some((existing, fp)) = self.store.find_idempotent(k).await? {
                if fp == fingerprint {
                    return Ok(existing);
                }
                return Err(key_conflict(existing.id));
            }
        }
        let Some(slot) = self.pool.try_reserve() else {
            self.metrics.rejected("queue_full");
            return Err(AppError::QueueFull(self.pool.capacity()));
        };
        let id = Uuid::now_v7();
        let new = NewJob {
            id,
            strategy: job.strategy,
            request: job.canonical.clone(),
            created_by: by.to_string(),
            created_at: OffsetDateTime::now_utc(),
            idempotency: key.map(|k| (k, fingerprint)),
        };
        match self.store.insert(new).await? {
            Inserted::Created(r) => {
                slot.commit();
                self.pool.hand_over(id, Arc::new(job));
                self.pool.notify();
                tracing::info!(job = %r.id, strategy = r.strategy.as_str(), by, "job accepted");
                Ok(r)
            }
            Inserted::Existing(r) => Ok(r),
            Inserted::KeyConflict(id) => Err(key_conflict(id)),
        }
    }

    /// One job.
    pub async fn get(&self, id: Uuid) -> Result<Job, AppError> {
        let r = self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        Ok(self.view(r))
    }

    /// A page of `limit` jobs, newest first, optionally in one state and older than a cursor.
    pub async fn list(
        &self,
        status: Option<JobStatus>,
        before: Option<Uuid>,
        limit: u32,
    ) -> Result<Page, AppError> {
        // one more than asked, to know whether there is a next page
        let query = ListQuery {
            status,
            before,
            limit: limit + 1,
        };
        let mut rows = self.store.list(&query).await?;
        let next_cursor = if rows.len() > limit as usize {
            rows.truncate(limit as usize);
            rows.last().map(|r| r.id.to_string())
        } else {
            None
        };
        Ok(Page {
            items: rows.into_iter().map(|r| self.view(r)).collect(),
            next_cursor,
        })
    }

    /// The canonical plan text of a succeeded job and its digest.
    pub async fn plan(&self, id: Uuid) -> Result<(String, Option<String>), AppError> {
        let r = self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        if r.status != JobStatus::Succeeded {
            return Err(AppError::Conflict(format!(
                "job {id} is {}; its plan exists once it has succeeded",
                r.status
            )));
        }
        let plan = self
            .store
            .plan(id)
            .await?
            .ok_or_else(|| AppError::Internal(format!("succeeded job {id} has no plan")))?;
        Ok((plan, r.plan_sha256))
    }

    /// The request of a job as it was accepted (canonical text).
    pub async fn request(&self, id: Uuid) -> Result<String, AppError> {
        self.store.request(id).await?.ok_or_else(|| not_found(id))
    }

    /// Cancel a job: a queued or running job becomes `cancelled`, gives back its place in the
    /// queue and its running solver stops at its next check; a finished job is unchanged.
    pub async fn cancel(&self, id: Uuid, by: &str) -> Result<Job, AppError> {
        let seen = self.pool.progress(id).unwrap_or(0.0);
        match self.store.cancel(id, by, seen).await? {
            CancelOutcome::NotFound => Err(not_found(id)),
            CancelOutcome::AlreadyFinished(r) => Ok(self.view(r)),
            CancelOutcome::Cancelled { record, was } => {
                if queue::takes_place(&record) {
                    self.pool.finished();
                }
                if was == JobStatus::Running {
                    self.pool.cancel_local(id);
                }
                tracing::info!(job = %id, by, "job cancelled");
                Ok(self.view(record))
            }
        }
    }

    /// Approve a succeeded, feasible plan for `rig`, by `by`.
    pub async fn approve(&self, id: Uuid, by: &str, rig: String) -> Result<Approval, AppError> {
        check_rig("rig", &rig)?;
        let r = self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        if let Some(a) = &r.approval {
            if !r.executed {
                let why = match r.execution_id {
                    Some(e) => format!("its execution {e} has started and has no final record yet"),
                    None => "it has not run yet".to_string(),
                };
                return Err(AppError::Conflict(format!(
                    "job {id} is approved by {} for rig {} and {why}; a new approval is \
                     possible once that run has a final record",
                    a.approved_by, a.rig
                )));
            }
        }
        if r.status != JobStatus::Succeeded {
            return Err(AppError::Conflict(format!(
                "job {id} is {}; only succeeded plans can be approved",
                r.status
            )));
        }
        if r.feasible != Some(true) {
            return Err(AppError::Conflict(format!(
                "the plan of job {id} is not feasible; it cannot be approved"
            )));
        }
        let sha = r
            .plan_sha256
            .ok_or_else(|| AppError::Internal(format!("succeeded job {id} has no digest")))?;
        let approval = Approval {
            plan_sha256: sha,
            approved_by: by.to_string(),
            approved_at: OffsetDateTime::now_utc()
                .replace_nanosecond(0)
                .unwrap_or(OffsetDateTime::now_utc()),
            rig,
        };
        match self.store.approve(id, approval.clone()).await? {
            ApproveOutcome::Approved(_) => {
                tracing::info!(job = %id, by, rig = %approval.rig, "plan approved");
                Ok(approval)
            }
            ApproveOutcome::NotFound => Err(not_found(id)),
            ApproveOutcome::AlreadyApproved(_) => Err(AppError::Conflict(format!(
                "job {id} is approved and has not finished a run; a new approval is possible \
                 once that run has a final record"
            ))),
            ApproveOutcome::NotApprovable(r) => Err(AppError::Conflict(format!(
                "job {id} is {} (feasible: {:?}); it cannot be approved",
                r.status, r.feasible
            ))),
        }
    }

    /// Lease the oldest approved, not yet executed job of `rig` to `agent`, if any.
    pub async fn lease(&self, rig: &str, agent: &str) -> Result<Option<Leased>, AppError> {
        check_rig("rig", rig)?;
        self.expire_started().await?;
        let lease = Duration::from_secs_f64(self.config.agent_lease_s);
        let Some(r) = self.store.lease_for_agent(rig, agent, lease).await? else {
            return Ok(None);
        };
        let approval = r
            .approval
            .clone()
            .ok_or_else(|| AppError::Internal("leased job without approval".into()))?;
        let expires = r
            .agent_lease_expires_at
            .ok_or_else(|| AppError::Internal("lease without expiry".into()))?;
        tracing::info!(job = %r.id, agent, rig, "job leased to agent");
        Ok(Some(Leased {
            id: r.id,
            approval,
            expires,
        }))
    }

    /// Records `failed` every started execution whose agent lease expired without a final
    /// record ("agent lost during execution"); run on every lease, every read of executions
    /// and once a second ([`Jobs::supervise_started`]).
    pub async fn expire_started(&self) -> Result<(), AppError> {
        for e in self.store.expire_started(lost_report).await? {
            tracing::error!(
                job = %e.job_id,
                execution = %e.id,
                "agent lost during execution: no record before its lease expired; recorded failed"
            );
        }
        Ok(())
    }

    /// Runs [`Jobs::expire_started`] every second until the process ends.
    pub fn supervise_started(&self) {
        let me = self.clone();
        tokio::spawn(async move {
            let mut iv = tokio::time::interval(Duration::from_secs(1));
            loop {
                iv.tick().await;
                if me.pool.draining() {
                    return;
                }
                if let Err(e) = me.expire_started().await {
                    tracing::warn!("checking started executions: {e}");
                }
            }
        });
    }

    /// The agent `agent`, holding the agent lease on job `id`, starts execution
    /// `req.execution_id` before its first motion frame: the approval is spent (the job is
    /// never leased again) and the lease is renewed for `agent_lease_s`. A retry with the same
    /// id by the same agent answers the same start.
    pub async fn start(
        &self,
        id: Uuid,
        agent: &str,
        req: StartRequest,
    ) -> Result<ExecutionStart, AppError> {
        check_rig("rig", &req.rig)?;
        let r = self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        let Some(approval) = &r.approval else {
            return Err(AppError::Conflict(format!("job {id} is not approved")));
        };
        if approval.rig != req.rig {
            return Err(AppError::Conflict(format!(
                "job {id} is approved for rig {}, not {}",
                approval.rig, req.rig
            )));
        }
        if !approval.plan_sha256.eq_ignore_ascii_case(&req.plan_sha256) {
            return Err(AppError::Conflict(format!(
                "plan_sha256 {} does not match the approved plan of job {id} ({})",
                req.plan_sha256, approval.plan_sha256
            )));
        }
        let lease = Duration::from_secs_f64(self.config.agent_lease_s);
        match self
            .store
            .start_execution(id, agent, req.execution_id, lease)
            .await?
        {
            StartOutcome::NotFound => Err(not_found(id)),
            StartOutcome::Started(r) => {
                tracing::info!(job = %id, agent, execution = %req.execution_id, "execution started; approval spent");
                execution_start(&r)
                    .ok_or_else(|| AppError::Internal("started job without a start".into()))
            }
            StartOutcome::Refused(r) => {
                let now = OffsetDateTime::now_utc();
                let why = if r.executed {
                    "it already has a final execution record; a new run needs a new approval"
                        .to_string()
                } else if let Some(e) = r.execution_id {
                    format!("its approval was already spent on execution {e}; a new run needs a new approval")
                } else if r.agent_lease_owner.as_deref() != Some(agent) {
                    "it is not leased to this agent (lease it first)".to_string()
                } else if r.agent_lease_expires_at.is_none_or(|t| t < now) {
                    "this agent's lease on it expired; lease it again".to_string()
                } else {
                    "it cannot be started".to_string()
                };
                Err(AppError::Conflict(format!("job {id}: not started: {why}")))
            }
        }
    }

    /// Store an execution record of an approved job, posted by `agent` (`admin`: may post for a
    /// job leased to another agent). One record per execution id: `Ok((record, true))` when
    /// stored or when it replaced the service's presumption, `Ok((stored, false))` when a
    /// record with this execution id already existed (a retry).
    pub async fn record_execution(
        &self,
        id: Uuid,
        agent: &str,
        admin: bool,
        mut report: ExecutionReport,
    ) -> Result<(Execution, bool), AppError> {
        check_report(&report)?;
        let r = self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        let Some(approval) = &r.approval else {
            return Err(AppError::Conflict(format!("job {id} is not approved")));
        };
        if approval.rig != report.rig {
            return Err(AppError::Conflict(format!(
                "job {id} is approved for rig {}, not {}",
                approval.rig, report.rig
            )));
        }
        if approval.plan_sha256 != report.plan_sha256 {
            return Err(AppError::Conflict(format!(
                "plan_sha256 does not match the approved plan of job {id}"
            )));
        }
        match (r.execution_id, report.execution_id) {
            (Some(started), Some(named)) if started != named => {
                return Err(AppError::Conflict(format!(
                    "job {id} was started as execution {started}; this record names execution \
                     {named}"
                )));
            }
            // An agent that does not name its execution answers the one it started.
            (Some(started), None) => report.execution_id = Some(started),
            _ => {}
        }
        let same_execution = report.execution_id.is_some() && report.execution_id == r.execution_id;
        if r.executed && !same_execution {
            return Err(AppError::Conflict(format!(
                "job {id} already has a final execution record"
            )));
        }
        let now = OffsetDateTime::now_utc();
        if let (Some(owner), Some(exp)) = (&r.agent_lease_owner, r.agent_lease_expires_at) {
            if owner != agent && exp > now && !admin {
                return Err(AppError::Conflict(format!(
                    "job {id} is leased to another agent until {exp}"
                )));
            }
        }
        let exec = Execution {
            id: report.execution_id.unwrap_or_else(Uuid::now_v7),
            job_id: id,
            recorded_by: agent.to_string(),
            recorded_at: now,
            report,
        };
        let is_final = exec.report.status.is_final();
        Ok(match self.store.add_execution(&exec, is_final).await? {
            AddedExecution::Created(e) => {
                tracing::info!(job = %id, agent, status = ?e.report.status, "execution recorded");
                (e, true)
            }
            AddedExecution::Replaced(e) => {
                tracing::warn!(job = %id, agent, execution = %e.id, status = ?e.report.status,
                    "the agent's record replaced the service's 'agent lost' record");
                (e, true)
            }
            AddedExecution::Existing(e) => {
                if e.job_id != id {
                    return Err(AppError::Conflict(format!(
                        "execution {} is a record of job {}, not {id}",
                        e.id, e.job_id
                    )));
                }
                (e, false)
            }
        })
    }

    /// The execution records of a job, oldest first.
    pub async fn executions(&self, id: Uuid) -> Result<Vec<Execution>, AppError> {
        self.store.get(id).await?.ok_or_else(|| not_found(id))?;
        self.expire_started().await?;
        Ok(self.store.executions(id).await?)
    }

    /// Evaluate a carriage trajectory at once: the plan as JSON bytes. Takes a free evaluation
    /// slot at once, or waits (asynchronously: this task yields, the runtime goes on) up to
    /// `evaluate_wait_ms` for one; the semaphore is fair, so waiters are served in arrival order.
    /// Still none: [`AppError::Busy`].
    pub async fn evaluate(&self, req: EvaluateRequest) -> Result<Vec<u8>, AppError> {
        let permit = match self.eval_slots.clone().try_acquire_owned() {
            Ok(p) => p,
            Err(_) => {
                let wait = Duration::from_millis(self.config.evaluate_wait_ms);
                let acquired = if wait.is_zero() {
                    None
                } else {
                    let _waiting = self.metrics.evaluate_waiting();
                    tokio::time::timeout(wait, self.eval_slots.clone().acquire_owned())
                        .await
                        .ok()
                        .and_then(Result::ok)
                };
                match acquired {
                    Some(p) => p,
                    None => {
                        self.metrics.rejected("evaluate_busy");
                        return Err(AppError::Busy);
                    }
                }
            }
        };
        let max = self.config.max_evaluate_samples;
        tokio::task::spawn_blocking(move || -> Result<Vec<u8>, AppError> {
            let _permit = permit;
            let inputs = validate_inputs(req.robot, &req.task, req.settings, Some(max))?;
            Ok(evaluate(&inputs, &req.carriage)?)
        })
        .await
        .map_err(|e| AppError::Internal(format!("evaluation task: {e}")))?
    }

    /// Identification at once (model/docs/MODEL.md §11): the report as JSON bytes. Takes an
    /// evaluation slot as [`Self::evaluate`] does (a fit of a few records takes well under a
    /// second); each record's inputs at most `max_evaluate_samples` samples.
    pub async fn identify(&self, req: IdentifyRequest) -> Result<Vec<u8>, AppError> {
        let n = req.records.len() + req.check.len();
        if n > MAX_IDENTIFY_RECORDS {
            return Err(AppError::Limit(FieldError {
                field: "records".into(),
                detail: format!(
                    "records: {n} records (fitted and checked) is more than this service fits \
                     at once ({MAX_IDENTIFY_RECORDS})"
                ),
            }));
        }
        let max = self.config.max_evaluate_samples;
        for (which, list) in [("records", &req.records), ("check", &req.check)] {
            for (i, r) in list.iter().enumerate() {
                if let Some(d) = r.samples.iter().find(|d| d.t.len() > max) {
                    return Err(AppError::Limit(FieldError {
                        field: format!("{which}[{i}].samples"),
                        detail: format!(
                            "{which}[{i}].samples: input {} has {} samples, more than this \
                             service accepts ({max}, max_evaluate_samples)",
                            d.input,
                            d.t.len()
                        ),
                    }));
                }
            }
        }
        let permit = self.eval_slots.clone().try_acquire_owned().map_err(|_| {
            self.metrics.rejected("evaluate_busy");
            AppError::Busy
        })?;
        tokio::task::spawn_blocking(move || -> Result<Vec<u8>, AppError> {
            let _permit = permit;
            Ok(crate::domain::jobs::identify(req)?)
        })
        .await
        .map_err(|e| AppError::Internal(format!("identification task: {e}")))?
    }

    /// Readiness: the store answers, every worker thread is alive, not shutting down.
    pub async fn readiness(&self) -> Readiness {
        let mut checks = std::collections::BTreeMap::new();
        let store = self.store.ping().await;
        checks.insert(
            "store".to_string(),
            match &store {
                Ok(()) => "ok".to_string(),
                Err(e) => e.to_string(),
            },
        );
        let alive = self.pool.alive();
        let workers = self.pool.workers();
        checks.insert("workers".to_string(), format!("{alive}/{workers} alive"));
        let not_ready = if let Err(e) = store {
            Some(format!("store: {e}"))
        } else if alive < workers {
            Some(format!("only {alive} of {workers} workers alive"))
        } else if self.pool.draining() {
            Some("shutting down".into())
        } else {
            None
        };
        Readiness { checks, not_ready }
    }

    /// The Prometheus text of this replica's counters and the store's job counts.
    pub async fn metrics_text(&self) -> String {
        let jobs = self.store.counts().await.unwrap_or_default();
        let snap = Snapshot {
            jobs,
            outstanding: self.pool.outstanding(),
            capacity: self.pool.capacity(),
            running_local: self.pool.running_local(),
            workers_alive: self.pool.alive(),
            workers: self.pool.workers(),
        };
        self.metrics.render(&snap)
    }
}

/// The one answer to an `Idempotency-Key` that names job `id` with a different request: found
/// before the insert, or by the store's insert racing another submit with the same key.
fn key_conflict(id: Uuid) -> AppError {
    AppError::Conflict(format!(
        "Idempotency-Key already used for job {id} with a different request"
    ))
}
