//! The agent's side of the HTTP API (service/docs/INTERFACE.md): lease the next approved job for this rig,
//! fetch its plan, upload the execution record.
//!
//! Why it exists: the agent must speak exactly the service's shapes. Every request and response
//! body is a type of the shared `redres-api` crate — the same structs the service serializes and
//! documents in its OpenAPI spec ([`redres_api::LeaseRequest`], [`redres_api::Lease`],
//! [`redres_api::ExecutionReport`], [`redres_api::Execution`], [`redres_api::Problem`]) — so the
//! two cannot drift. The one document kept as raw JSON is the plan itself: its approval names
//! the SHA-256 of the plan *as received*, so the agent hashes the received document (and, over
//! HTTP, also checks that it reads as the shared [`redres_api::Plan`] type).
//!
//! Behind the [`ServiceClient`] trait so tests use [`FakeService`]; [`HttpService`] is the
//! reqwest implementation.

use crate::error::{Error, Result};
use crate::record::ExecutionRecord;
use redres_api::{
    Approval, Execution, ExecutionReport, ExecutionStart, Lease, LeaseRequest, Problem,
    StartRequest,
};
use serde_json::Value;
use std::collections::VecDeque;
use std::sync::Mutex;
use uuid::Uuid;

/// What the agent needs from the service.
#[async_trait::async_trait]
pub trait ServiceClient: Send + Sync {
    /// The next approved job for `rig` (`POST /v1/agent/lease`), or `None` (HTTP 204).
    async fn lease(&self, rig: &str) -> Result<Option<Lease>>;
    /// The plan of `job` (`GET /v1/jobs/{id}/plan`) as received (raw JSON, for hashing).
    async fn fetch_plan(&self, job: Uuid) -> Result<Value>;
    /// Uploads the execution record of `job` (`POST /v1/jobs/{id}/executions`, body
    /// [`ExecutionRecord::to_report`]).
    async fn upload_execution(&self, job: Uuid, record: &ExecutionRecord) -> Result<()>;
    /// Tells the service the execution of leased `job` starts (`POST /v1/jobs/{id}/start`):
    /// from its answer on, the approval is spent and the job never leased again.
    async fn start_execution(&self, job: Uuid, req: &StartRequest) -> Result<ExecutionStart>;
}

/// reqwest implementation against service/docs/INTERFACE.md paths, with `Authorization: Bearer TOKEN`.
pub struct HttpService {
    base: String,
    token: String,
    http: reqwest::Client,
}

impl HttpService {
    /// A client for `base_url` (e.g. `https://host:8443`) with `token`, verifying the server
    /// against the system roots only (no lab CA, no client certificate).
    pub fn new(base_url: &str, token: &str) -> Result<Self> {
        Self::build(base_url, token, reqwest::Client::builder())
    }

    /// The client `cfg` describes: its `service_url` and `token`; the server verified against
    /// the system roots plus `ca_file`; `client_cert`/`client_key` presented for mutual TLS.
    /// Unreadable or malformed files are configuration errors naming the file. Logs a warning
    /// when `allow_insecure_http` lets the token go in clear to a host that is not loopback.
    pub fn from_config(cfg: &crate::config::AgentConfig) -> Result<Self> {
        if cfg.validate_service()? {
            tracing::warn!(
                service_url = %cfg.service_url,
                "allow_insecure_http: the agent's token crosses the network in clear; use https"
            );
        }
        let read = |what: &str, path: &str| {
            std::fs::read(path).map_err(|e| Error::Config(format!("{what} {path}: {e}")))
        };
        let mut b = reqwest::Client::builder().tls_built_in_native_certs(true);
        if let Some(ca) = &cfg.ca_file {
            let certs = reqwest::Certificate::from_pem_bundle(&read("ca_file", ca)?)
                .map_err(|e| Error::Config(format!("ca_file {ca}: {e}")))?;
            if certs.is_empty() {
                return Err(Error::Config(format!(
                    "ca_file {ca}: no PEM certificate in the file"
                )));
            }
            for c in certs {
                b = b.add_root_certificate(c);
            }
        }
        if let (Some(cert), Some(key)) = (&cfg.client_cert, &cfg.client_key) {
            let mut pem = read("client_cert", cert)?;
            pem.push(b'\n');
            pem.extend(read("client_key", key)?);
            let id = reqwest::Identity::from_pem(&pem).map_err(|e| {
                Error::Config(format!("client_cert {cert} / client_key {key}: {e}"))
            })?;
            b = b.identity(id);
        }
        Self::build(&cfg.service_url, &cfg.token, b)
    }

    fn build(base_url: &str, token: &str, b: reqwest::ClientBuilder) -> Result<Self> {
        let http = b
            .timeout(std::time::Duration::from_secs(10))
            .build()
            .map_err(|e| Error::Service(e.to_string()))?;
        Ok(Self {
            base: base_url.trim_end_matches('/').to_string(),
            token: token.to_string(),
            http,
        })
    }

    /// `POST /v1/jobs/{id}/executions`; the stored record as the service answers it (`201`).
    pub async fn post_report(&self, job: Uuid, report: &ExecutionReport) -> Result<Execution> {
        let r = self
            .http
            .post(format!("{}/v1/jobs/{job}/executions", self.base))
            .bearer_auth(&self.token)
            .json(report)
            .send()
            .await
            .map_err(http_err)?;
        check(r).await?.json().await.map_err(http_err)
    }
}

/// The whole cause chain of a transport error, so that a refused certificate says why
/// ("invalid peer certificate: UnknownIssuer") instead of only "error sending request".
fn http_err(e: reqwest::Error) -> Error {
    let mut msg = e.to_string();
    let mut src = std::error::Error::source(&e);
    while let Some(s) = src {
        msg.push_str(": ");
        msg.push_str(&s.to_string());
        src = s.source();
    }
    if msg.contains("certificate") {
        msg.push_str(" (TLS: the service's certificate is not trusted; is its CA in ca_file?)");
    }
    Error::Service(msg)
}

/// Passes a 2xx answer through; otherwise reads the `application/problem+json` body
/// ([`redres_api::Problem`]) into [`Error::Api`].
async fn check(r: reqwest::Response) -> Result<reqwest::Response> {
    let st = r.status();
    if st.is_success() {
        return Ok(r);
    }
    let body = r.text().await.unwrap_or_default();
    let problem = serde_json::from_str::<Problem>(&body).ok();
    Err(Error::Api {
        status: st.as_u16(),
        detail: match &problem {
            Some(p) => format!(
                "{} ({}{})",
                p.detail.as_deref().unwrap_or(&p.title),
                p.code,
                p.field
                    .as_deref()
                    .map(|f| format!(" at {f}"))
                    .unwrap_or_default()
            ),
            None => body.chars().take(500).collect(),
        },
        problem: problem.map(Box::new),
    })
}

#[async_trait::async_trait]
impl ServiceClient for HttpService {
    async fn lease(&self, rig: &str) -> Result<Option<Lease>> {
        let r = self
            .http
            .post(format!("{}/v1/agent/lease", self.base))
            .bearer_auth(&self.token)
            .json(&LeaseRequest {
                rig: rig.to_string(),
            })
            .send()
            .await
            .map_err(http_err)?;
        if r.status() == reqwest::StatusCode::NO_CONTENT {
            return Ok(None);
        }
        let lease: Lease = check(r).await?.json().await.map_err(http_err)?;
        Ok(Some(lease))
    }

    async fn fetch_plan(&self, job: Uuid) -> Result<Value> {
        let r = self
            .http
            .get(format!("{}/v1/jobs/{job}/plan", self.base))
            .bearer_auth(&self.token)
            .send()
            .await
            .map_err(http_err)?;
        let v: Value = check(r).await?.json().await.map_err(http_err)?;
        // The shared plan type is the contract; a document that does not read as one is not a
        // plan of this service (the agent then refuses it). The raw document is what is hashed.
        serde_json::from_value::<redres_api::Plan>(v.clone()).map_err(|e| {
            Error::Plan(format!(
                "the service's plan of job {job} does not read as redres-api's Plan: {e}"
            ))
        })?;
        Ok(v)
    }

    async fn upload_execution(&self, job: Uuid, record: &ExecutionRecord) -> Result<()> {
        self.post_report(job, &record.to_report()).await.map(|_| ())
    }

    async fn start_execution(&self, job: Uuid, req: &StartRequest) -> Result<ExecutionStart> {
        let r = self
            .http
            .post(format!("{}/v1/jobs/{job}/start", self.base))
            .bearer_auth(&self.token)
            .json(req)
            .send()
            .await
            .map_err(http_err)?;
        check(r).await?.json().await.map_err(http_err)
    }
}

/// In-memory service for tests: queued leases, plans by job id, uploaded records, and a switch
/// to make it "down".
#[derive(Default)]
pub struct FakeService {
    /// Leases handed out in order.
    pub leases: Mutex<VecDeque<Lease>>,
    /// Plans by job id.
    pub plans: Mutex<Vec<(Uuid, Value)>>,
    /// Records received, by job id.
    pub uploads: Mutex<Vec<(Uuid, ExecutionRecord)>>,
    /// While true every call fails like an unreachable service.
    pub down: std::sync::atomic::AtomicBool,
    /// Upload attempts (including failed ones).
    pub upload_attempts: std::sync::atomic::AtomicUsize,
    /// If set, the service goes down right after serving a plan (an outage during execution).
    pub down_after_fetch: std::sync::atomic::AtomicBool,
    /// Uploads for these jobs are answered with this HTTP status (a problem+json error).
    pub refuse_uploads: Mutex<Vec<(Uuid, u16)>>,
    pub starts: Mutex<Vec<(Uuid, StartRequest)>>,
    pub refuse_starts: std::sync::atomic::AtomicBool,
    /// The service becomes unreachable right after acknowledging a start.
    pub down_after_start: std::sync::atomic::AtomicBool,
}

impl FakeService {
    /// Queues a job approved for `rig` whose approval carries `sha` and whose plan is `plan`.
    pub fn add_job(&self, job: Uuid, rig: &str, plan: Value, sha: &str) {
        self.plans
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((job, plan));
        let now = time::OffsetDateTime::now_utc();
        self.leases
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push_back(Lease {
                job_id: job,
                plan_sha256: sha.into(),
                approval: Approval {
                    plan_sha256: sha.into(),
                    approved_by: "fake-approver".into(),
                    approved_at: now,
                    rig: rig.into(),
                },
                lease_expires_at: now + time::Duration::minutes(10),
                plan_url: format!("/v1/jobs/{job}/plan"),
            });
    }
    fn is_down(&self) -> Result<()> {
        if self.down.load(std::sync::atomic::Ordering::SeqCst) {
            Err(Error::Service(
                "connection refused (fake service down)".into(),
            ))
        } else {
            Ok(())
        }
    }
    /// Records uploaded so far.
    pub fn uploaded(&self) -> Vec<(Uuid, ExecutionRecord)> {
        self.uploads
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }
}

#[async_trait::async_trait]
impl ServiceClient for FakeService {
    async fn lease(&self, _rig: &str) -> Result<Option<Lease>> {
        self.is_down()?;
        Ok(self
            .leases
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop_front())
    }
    async fn fetch_plan(&self, job: Uuid) -> Result<Value> {
        self.is_down()?;
        self.plans
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .find(|(j, _)| *j == job)
            .map(|(_, p)| p.clone())
            .ok_or_else(|| Error::Service(format!("HTTP 404: no job {job}")))
            .inspect(|_| {
                if self
                    .down_after_fetch
                    .load(std::sync::atomic::Ordering::SeqCst)
                {
                    self.down.store(true, std::sync::atomic::Ordering::SeqCst);
                }
            })
    }
    async fn upload_execution(&self, job: Uuid, record: &ExecutionRecord) -> Result<()> {
        self.upload_attempts
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        self.is_down()?;
        let refused = self
            .refuse_uploads
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .find(|(j, _)| *j == job)
            .map(|(_, st)| *st);
        if let Some(status) = refused {
            return Err(Error::Api {
                status,
                detail: format!("fake service refuses the record of job {job}"),
                problem: None,
            });
        }
        self.uploads
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((job, record.clone()));
        Ok(())
    }

    async fn start_execution(&self, job: Uuid, req: &StartRequest) -> Result<ExecutionStart> {
        self.is_down()?;
        if self.refuse_starts.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(Error::Api {
                status: 409,
                detail: format!("fake service refuses the start of job {job}"),
                problem: None,
            });
        }
        self.starts
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((job, req.clone()));
        if self
            .down_after_start
            .load(std::sync::atomic::Ordering::SeqCst)
        {
            self.down.store(true, std::sync::atomic::Ordering::SeqCst);
        }
        let now = time::OffsetDateTime::now_utc();
        Ok(ExecutionStart {
            execution_id: req.execution_id,
            started_by: "fake-agent".into(),
            started_at: now,
            lease_expires_at: now + time::Duration::minutes(10),
            recorded: false,
        })
    }
}
