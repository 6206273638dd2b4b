//! The agent's side of the HTTP API (INTERFACE.md): lease the next approved job for this rig,
//! fetch its plan, upload the execution record. Behind the [`ServiceClient`] trait so tests use
//! [`FakeService`]; [`HttpService`] is the reqwest implementation. The request/response structs
//! mirror INTERFACE.md and are deliberately local (to be swapped for `redres-api` later).

use crate::error::{Error, Result};
use crate::record::ExecutionRecord;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::VecDeque;
use std::sync::Mutex;

/// `POST /v1/agent/lease` request body.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LeaseRequest {
    /// Rig id.
    pub rig: String,
}

/// A leased job.
#[derive(Clone, Debug, PartialEq)]
pub struct Lease {
    /// Job id.
    pub job_id: String,
    /// The approved plan hash (hex SHA-256 of the canonical plan JSON).
    pub plan_sha256: String,
    /// The lease object as sent by the service (opaque to the agent).
    pub lease: Value,
}

impl Lease {
    /// Reads a 200 lease answer: `{job_id, plan_sha256, approval, ...}` (redres-api), or
    /// `{job, plan_sha256, lease, ...}` where `job` may be the id or a job
    /// object `{id, approval: {plan_sha256}}`; `plan_sha256` may sit at the top level or in the
    /// job's approval.
    pub fn from_json(v: &Value) -> Result<Self> {
        if let Some(id) = v.get("job_id").and_then(Value::as_str) {
            // redres-api's Lease: {job_id, plan_sha256, approval, lease_expires_at, plan_url}.
            let sha = v
                .get("plan_sha256")
                .or_else(|| v.get("approval").and_then(|a| a.get("plan_sha256")))
                .and_then(Value::as_str)
                .ok_or_else(|| Error::Service("lease without `plan_sha256`".into()))?;
            return Ok(Self {
                job_id: id.to_string(),
                plan_sha256: sha.to_string(),
                lease: v.clone(),
            });
        }
        let job = v
            .get("job")
            .ok_or_else(|| Error::Service("lease without `job`".into()))?;
        let job_id = match job {
            Value::String(s) => s.clone(),
            Value::Object(o) => o
                .get("id")
                .and_then(Value::as_str)
                .ok_or_else(|| Error::Service("lease `job` without `id`".into()))?
                .to_string(),
            _ => {
                return Err(Error::Service(
                    "lease `job` is neither id nor object".into(),
                ))
            }
        };
        let sha = v
            .get("plan_sha256")
            .or_else(|| job.get("approval").and_then(|a| a.get("plan_sha256")))
            .and_then(Value::as_str)
            .ok_or_else(|| Error::Service("lease without `plan_sha256`".into()))?
            .to_string();
        Ok(Self {
            job_id,
            plan_sha256: sha,
            lease: v.get("lease").cloned().unwrap_or(Value::Null),
        })
    }
}

/// What the agent needs from the service.
#[async_trait::async_trait]
pub trait ServiceClient: Send + Sync {
    /// The next approved job for `rig`, or `None` (HTTP 204).
    async fn lease(&self, rig: &str) -> Result<Option<Lease>>;
    /// The plan of `job` as received (raw JSON, for hashing).
    async fn fetch_plan(&self, job: &str) -> Result<Value>;
    /// Uploads the execution record of `job`.
    async fn upload_execution(&self, job: &str, record: &ExecutionRecord) -> Result<()>;
}

/// reqwest implementation against INTERFACE.md paths, with `Authorization: Bearer TOKEN`.
pub struct HttpService {
    base: String,
    token: String,
    http: reqwest::Client,
}

impl HttpService {
    /// A client for `base_url` (e.g. `http://host:8080`) with `token`.
    pub fn new(base_url: &str, token: &str) -> Result<Self> {
        let http = reqwest::Client::builder()
            .timeout(std::time::Duration::from_secs(10))
            .build()
            .map_err(|e| Error::Service(e.to_string()))?;
        Ok(Self {
            base: base_url.trim_end_matches('/').to_string(),
            token: token.to_string(),
            http,
        })
    }
}

fn http_err(e: reqwest::Error) -> Error {
    Error::Service(e.to_string())
}

async fn check(r: reqwest::Response) -> Result<reqwest::Response> {
    let st = r.status();
    if st.is_success() {
        Ok(r)
    } else {
        let body = r.text().await.unwrap_or_default();
        Err(Error::Service(format!(
            "HTTP {st}: {}",
            body.chars().take(500).collect::<String>()
        )))
    }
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
        let v: Value = check(r).await?.json().await.map_err(http_err)?;
        Lease::from_json(&v).map(Some)
    }

    async fn fetch_plan(&self, job: &str) -> Result<Value> {
        let r = self
            .http
            .get(format!("{}/v1/jobs/{job}/plan", self.base))
            .bearer_auth(&self.token)
            .send()
            .await
            .map_err(http_err)?;
        check(r).await?.json().await.map_err(http_err)
    }

    async fn upload_execution(&self, job: &str, record: &ExecutionRecord) -> Result<()> {
        let r = self
            .http
            .post(format!("{}/v1/jobs/{job}/executions", self.base))
            .bearer_auth(&self.token)
            .json(&record.to_report())
            .send()
            .await
            .map_err(http_err)?;
        check(r).await.map(|_| ())
    }
}

/// In-memory service for tests: queued leases, plans by job id, uploaded records, and a switch
/// to make it "down".
#[derive(Default)]
pub struct FakeService {
    /// Leases handed out in order.
    pub leases: Mutex<VecDeque<Lease>>,
    /// Plans by job id.
    pub plans: Mutex<Vec<(String, Value)>>,
    /// Records received, by job id.
    pub uploads: Mutex<Vec<(String, ExecutionRecord)>>,
    /// While true every call fails like an unreachable service.
    pub down: std::sync::atomic::AtomicBool,
    /// Upload attempts (including failed ones).
    pub upload_attempts: std::sync::atomic::AtomicUsize,
    /// If set, the service goes down right after serving a plan (an outage during execution).
    pub down_after_fetch: std::sync::atomic::AtomicBool,
}

impl FakeService {
    /// Queues a job whose approval carries `sha` and whose plan is `plan`.
    pub fn add_job(&self, job: &str, plan: Value, sha: &str) {
        self.plans
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((job.into(), plan));
        self.leases
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push_back(Lease {
                job_id: job.into(),
                plan_sha256: sha.into(),
                lease: Value::Null,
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
    pub fn uploaded(&self) -> Vec<(String, ExecutionRecord)> {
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
    async fn fetch_plan(&self, job: &str) -> Result<Value> {
        self.is_down()?;
        self.plans
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .find(|(j, _)| j == job)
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
    async fn upload_execution(&self, job: &str, record: &ExecutionRecord) -> Result<()> {
        self.upload_attempts
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        self.is_down()?;
        self.uploads
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((job.into(), record.clone()));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn lease_shapes() {
        let a = Lease::from_json(&json!({"job": "j1", "plan_sha256": "ab", "lease": {"id": "l"}}))
            .unwrap();
        assert_eq!((a.job_id.as_str(), a.plan_sha256.as_str()), ("j1", "ab"));
        let b = Lease::from_json(&json!({"job": {"id": "j2", "approval": {"plan_sha256": "cd"}}}))
            .unwrap();
        assert_eq!((b.job_id.as_str(), b.plan_sha256.as_str()), ("j2", "cd"));
        assert!(Lease::from_json(&json!({"job": 3})).is_err());
        let c = Lease::from_json(&json!({"job_id": "0190-x", "plan_sha256": "ef",
            "approval": {"rig": "r"}, "plan_url": "/v1/jobs/0190-x/plan"}))
        .unwrap();
        assert_eq!(
            (c.job_id.as_str(), c.plan_sha256.as_str()),
            ("0190-x", "ef")
        );
        assert!(Lease::from_json(&json!({"job": "j"})).is_err());
    }
}
