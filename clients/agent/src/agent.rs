//! The agent loop: lease the next approved job, fetch its plan, verify its hash against the
//! approval, check it against the rig's limits (refusing with a reason, before any CAN frame),
//! execute it, and upload the record — keeping records in an outbox (memory, and a spool
//! directory if configured) until the service accepts them, so a service outage never stops
//! or loses an execution.
//!
//! At most one motion per approval, at least one record per motion: before the first frame
//! that can move a drive the agent writes a durable started mark ([`crate::spool`]) and the
//! service acknowledges the start (`POST /v1/jobs/{id}/start`, after which the job is never
//! leased again); without both nothing moves. A mark found at start-up is an execution that
//! never finished: it becomes a `failed` record with the same execution id (the service
//! keeps one record per id, so this and its own "agent lost" record cannot both stand).

use crate::config::AgentConfig;
use crate::engine;
use crate::error::Result;
use crate::hash;
use crate::motion;
use crate::plan::Plan;
use crate::record::ExecutionRecord;
use crate::service::ServiceClient;
use crate::spool::{Known, Spool};
use redres_api::StartRequest;
use redres_canopen::Transport;
use std::future::Future;
use std::path::PathBuf;
use std::pin::Pin;
use std::sync::Arc;
use uuid::Uuid;

/// Opens the CAN transport for one execution (called only once a plan passed every check).
pub type TransportFactory =
    Box<dyn Fn() -> Pin<Box<dyn Future<Output = Result<Arc<dyn Transport>>> + Send>> + Send + Sync>;

/// The agent.
pub struct Agent<S: ServiceClient> {
    /// Configuration.
    pub cfg: AgentConfig,
    /// The service.
    pub service: S,
    transport: TransportFactory,
    outbox: Vec<(Uuid, ExecutionRecord)>,
    spool: Option<PathBuf>,
    state: Option<Spool>,
    rejected: Vec<(Uuid, String)>,
}

/// Whether the service refused an upload for good: the same request can never succeed (400 bad
/// report, 404 no such job, 409 not approved / digest or rig mismatch / a final record exists,
/// 413, 415, 422). A token or role problem (401, 403) is fixed in the configuration and the
/// record must survive until then; 408, 429, 5xx and transport errors pass.
pub fn is_permanent(e: &crate::Error) -> bool {
    matches!(e, crate::Error::Api { status, .. } if matches!(status, 400 | 404 | 409 | 413 | 415 | 422))
}

/// What one pass of the loop did.
#[derive(Debug, Clone, PartialEq)]
pub enum Pass {
    /// No job was available (or the service was unreachable).
    Idle,
    /// A job was handled; its record (uploaded or queued).
    Handled {
        /// The job's id.
        job: Uuid,
        /// What happened (also queued for upload).
        record: Box<ExecutionRecord>,
    },
}

impl<S: ServiceClient> Agent<S> {
    /// An agent using `transport` to reach the drives.
    pub fn new(cfg: AgentConfig, service: S, transport: TransportFactory) -> Result<Self> {
        let spool = cfg.spool_dir.as_ref().map(PathBuf::from);
        let state = spool.as_ref().map(Spool::open).transpose()?;
        if state.is_none() {
            tracing::warn!(
                "no spool_dir: the started mark is not durable and records live in memory only; \
                 if this agent dies mid-motion the record comes from the service's lease expiry, \
                 without the measured samples, and the drives' state is not checked against where \
                 the agent left them"
            );
        }
        let mut a = Self {
            cfg,
            service,
            transport,
            outbox: Vec::new(),
            spool,
            state,
            rejected: Vec::new(),
        };
        a.load_spool()?;
        a.recover_interrupted()?;
        Ok(a)
    }

    /// Executions whose started mark survived the agent: each becomes a `failed` record
    /// ("agent stopped during execution", with the samples spooled), unless its record is
    /// already queued; every drive's position becomes unknown until an operator looks.
    fn recover_interrupted(&mut self) -> Result<()> {
        let Some(sp) = self.state.clone() else {
            return Ok(());
        };
        for m in sp.interrupted()? {
            let queued = self
                .outbox
                .iter()
                .any(|(j, r)| *j == m.job && r.execution_id == Some(m.execution_id));
            if !queued {
                let rec = sp.interrupted_record(&m);
                tracing::error!(
                    job = %m.job,
                    execution = %m.execution_id,
                    "{}",
                    rec.cause.as_deref().unwrap_or("agent stopped during execution")
                );
                self.enqueue(m.job, rec)?;
                let mut st = sp.rig_state();
                for a in &self.cfg.axes {
                    st.insert(
                        a.node,
                        Known::Unknown {
                            why: format!(
                                "execution {} of job {} was interrupted: the agent stopped \
                                 during execution",
                                m.execution_id, m.job
                            ),
                        },
                    );
                }
                sp.set_rig_state(&st)?;
            }
            sp.clear_started(m.job);
        }
        Ok(())
    }

    fn load_spool(&mut self) -> Result<()> {
        let Some(dir) = &self.spool else {
            return Ok(());
        };
        std::fs::create_dir_all(dir)?;
        let mut files: Vec<_> = std::fs::read_dir(dir)?
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .collect();
        files.sort();
        for p in files {
            if p.extension().is_some_and(|e| e == "json") {
                let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&p)?)?;
                let job = v
                    .get("job")
                    .and_then(|j| j.as_str())
                    .and_then(|j| j.parse::<Uuid>().ok());
                if let (Some(job), Some(rec)) = (job, v.get("record")) {
                    let rec: ExecutionRecord = serde_json::from_value(rec.clone())?;
                    self.outbox.push((job, rec));
                }
            }
        }
        Ok(())
    }

    fn spool_path(&self, job: Uuid) -> Option<PathBuf> {
        self.spool.as_ref().map(|d| d.join(format!("{job}.json")))
    }

    fn enqueue(&mut self, job: Uuid, rec: ExecutionRecord) -> Result<()> {
        if let Some(p) = self.spool_path(job) {
            let v = serde_json::json!({"job": job, "record": rec});
            crate::spool::write_durable(&p, &serde_json::to_vec(&v)?)?;
        }
        self.outbox.push((job, rec));
        Ok(())
    }

    /// Records waiting for the service.
    pub fn pending(&self) -> usize {
        self.outbox.len()
    }

    /// Records the service refused for good this run (see [`is_permanent`]).
    pub fn rejected(&self) -> &[(Uuid, String)] {
        &self.rejected
    }

    /// Sets aside a record the service will never take: out of the outbox, and its spool file
    /// moved to `rejected/` in the spool directory (kept for people, not reloaded on restart).
    fn reject(&mut self, job: Uuid, why: String) {
        if let (Some(dir), Some(p)) = (&self.spool, self.spool_path(job)) {
            let to = dir.join("rejected");
            let moved = std::fs::create_dir_all(&to)
                .and_then(|()| std::fs::rename(&p, to.join(format!("{job}.json"))));
            if let Err(e) = moved {
                tracing::error!(%job, "could not move the rejected record aside: {e}");
            }
        }
        tracing::error!(%job, "the service refused the execution record, not retrying: {why}");
        self.rejected.push((job, why));
    }

    /// Tries to upload every queued record. Keeps the ones that failed for a reason that may
    /// pass (service unreachable, 401/403 token or role, 408, 429, 5xx); sets aside the ones
    /// the service refused for good, so they are not re-sent on every pass.
    pub async fn flush(&mut self) {
        let mut keep = Vec::new();
        for (job, rec) in std::mem::take(&mut self.outbox) {
            match self.service.upload_execution(job, &rec).await {
                Ok(()) => {
                    if let Some(p) = self.spool_path(job) {
                        let _ = std::fs::remove_file(p);
                    }
                    tracing::info!(%job, "execution record uploaded");
                }
                Err(e) if is_permanent(&e) => self.reject(job, e.to_string()),
                Err(e) => {
                    tracing::warn!(%job, "upload failed, will retry: {e}");
                    keep.push((job, rec));
                }
            }
        }
        self.outbox = keep;
    }

    /// Checks a leased plan; `Err(record)` is a refusal (nothing was sent on the bus).
    pub fn check(
        &self,
        plan_json: &serde_json::Value,
        approved_sha: &str,
    ) -> std::result::Result<motion::MotionPlan, Box<ExecutionRecord>> {
        let actual = hash::plan_sha256(plan_json);
        // The record names the approval it answers (the approved digest); a mismatch is
        // described in the cause.
        let approved = approved_sha.trim().to_ascii_lowercase();
        let refuse = |c: String| {
            Box::new(ExecutionRecord::refused(
                &self.cfg.rig,
                Some(approved.clone()),
                c,
            ))
        };
        if !hash::verify(plan_json, approved_sha) {
            return Err(refuse(format!(
                "plan hash mismatch: approved {approved_sha}, received plan hashes to {actual}"
            )));
        }
        let plan = Plan::from_json(plan_json).map_err(|e| refuse(e.to_string()))?;
        motion::prepare(&self.cfg, &plan).map_err(|r| refuse(r.to_string()))
    }

    /// Runs a checked plan: the drives are checked against where the agent left them, then,
    /// before the first frame that can move one, the durable started mark and the service's
    /// start; the record names the execution id when that mark was written.
    async fn execute_leased(
        &self,
        job: Uuid,
        sha: &str,
        t: Arc<dyn Transport>,
        m: &motion::MotionPlan,
    ) -> ExecutionRecord {
        let execution_id = Uuid::now_v7();
        let marked = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (spool, service, rig) = (self.state.clone(), &self.service, self.cfg.rig.clone());
        let (sha_owned, flag) = (sha.to_string(), marked.clone());
        let hook: engine::BeforeMotion<'_> = Box::new(move || {
            Box::pin(async move {
                if let Some(sp) = &spool {
                    sp.mark_started(job, execution_id, &rig, &sha_owned)
                        .map_err(|e| {
                            format!(
                                "could not write the durable started mark in {}: {e}; nothing \
                                 moved",
                                sp.dir().display()
                            )
                        })?;
                }
                flag.store(true, std::sync::atomic::Ordering::SeqCst);
                let req = StartRequest {
                    rig,
                    plan_sha256: sha_owned,
                    execution_id,
                };
                service
                    .start_execution(job, &req)
                    .await
                    .map(|_| ())
                    .map_err(|e| {
                        format!(
                        "the service did not acknowledge the start of execution {execution_id}: \
                         {e}; nothing moved"
                    )
                    })
            })
        });
        let opts = engine::Options {
            before_motion: Some(hook),
            last_known: self
                .state
                .as_ref()
                .map(|s| s.rig_state())
                .unwrap_or_default(),
            journal: self.state.as_ref().map(|s| s.samples_path(job)),
        };
        let mut rec = engine::execute_with(t, &self.cfg, m, Some(sha.to_string()), opts).await;
        if marked.load(std::sync::atomic::Ordering::SeqCst) {
            rec.execution_id = Some(execution_id);
        }
        rec
    }

    /// One pass: flush the outbox, lease, check, execute, queue + flush the record.
    pub async fn run_once(&mut self) -> Result<Pass> {
        self.flush().await;
        let lease = match self.service.lease(&self.cfg.rig).await {
            Ok(Some(l)) => l,
            Ok(None) => return Ok(Pass::Idle),
            Err(e) => {
                tracing::warn!("lease failed: {e}");
                return Ok(Pass::Idle);
            }
        };
        let job = lease.job_id;
        let refuse = |cause: String| {
            ExecutionRecord::refused(&self.cfg.rig, Some(lease.plan_sha256.clone()), cause)
        };
        // The lease must be for this rig and name one digest: the approval's.
        let lease_problem = if lease.approval.rig != self.cfg.rig {
            Some(format!(
                "the lease's approval is for rig {:?}, this agent drives {:?}",
                lease.approval.rig, self.cfg.rig
            ))
        } else if !lease
            .plan_sha256
            .eq_ignore_ascii_case(&lease.approval.plan_sha256)
        {
            Some(format!(
                "the lease names plan_sha256 {} but its approval names {}",
                lease.plan_sha256, lease.approval.plan_sha256
            ))
        } else {
            None
        };
        let record = if let Some(cause) = lease_problem {
            refuse(cause)
        } else {
            match self.service.fetch_plan(job).await {
                Err(e) => refuse(format!("could not fetch the plan: {e}")),
                Ok(plan_json) => match self.check(&plan_json, &lease.plan_sha256) {
                    Err(refusal) => *refusal,
                    Ok(m) => match (self.transport)().await {
                        Err(e) => refuse(format!("CAN transport unavailable: {e}")),
                        Ok(t) => self.execute_leased(job, &lease.plan_sha256, t, &m).await,
                    },
                },
            }
        };
        let mut record = record;
        if let Some(sp) = &self.state {
            for e in sp.take_operator_log() {
                record.events.insert(
                    0,
                    crate::record::Event {
                        t: 0.0,
                        kind: "operator".into(),
                        node: e.get("node").and_then(|n| n.as_u64()).map(|n| n as u8),
                        detail: e.to_string(),
                    },
                );
            }
        }
        tracing::info!(%job, status = record.status.as_str(), cause = ?record.cause, "job handled");
        self.enqueue(job, record.clone())?;
        if let Some(sp) = &self.state {
            // The record is durably queued: the mark has served.
            sp.clear_started(job);
            if record.drives.iter().any(|d| !d.position_counts.is_empty()) {
                sp.record_positions(&record, job)?;
            }
        }
        self.flush().await;
        Ok(Pass::Handled {
            job,
            record: Box::new(record),
        })
    }
}
