//! The one SQL implementation of [`JobStore`], over a small [`Dialect`] per backend.
//!
//! Why it exists: SQLite (embedded) and PostgreSQL (shared by replicas) hold the same tables with
//! the same meaning, so every statement is written once, here, and the [`Dialect`] names the few
//! things the two databases spell differently: how an id is stored (TEXT or UUID), the clock
//! (`now()` in Unix milliseconds, from the database so replicas agree on lease expiry), `FOR
//! UPDATE SKIP LOCKED` on a claim, and how many rows a statement changed. Placeholders are `$N`
//! in both (SQLite accepts `$N` as the N-th parameter), booleans are bound as `bool` (SQLite
//! stores 0/1, PostgreSQL `BOOLEAN`), and one row decoder ([`record`]) reads a [`JobRecord`] from
//! either. Every state transition is one conditional `UPDATE ... RETURNING`, so a late worker
//! (cancelled job, lost lease) cannot overwrite a newer state, and two workers never claim the
//! same job.
//!
//! [`super::sqlite`] and [`super::postgres`] keep only connecting, migrating and their dialect.

use std::collections::BTreeMap;
use std::str::FromStr;
use std::time::Duration;

use redres_api::{Approval, Execution, ExecutionReport, JobError, JobStatus};
use redres_model::Strategy;
use sqlx::{Database, Row};
use uuid::Uuid;

use super::{
    backend, corrupt, counts_from, dur_ms, from_ms, to_ms, AddedExecution, ApproveOutcome,
    CancelOutcome, Claimed, Inserted, JobRecord, JobStore, ListQuery, NewJob, Outcome, Recovery,
    StartOutcome, StoreError, StoreResult, SERVICE_RECORDER,
};

/// What a backend spells its own way. Implemented by [`super::sqlite::Sqlite`] and
/// [`super::postgres::Postgres`].
pub trait Dialect: Send + Sync + 'static {
    /// The sqlx database.
    type Db: Database;
    /// How an id is bound and read (`String` in SQLite's TEXT column, `Uuid` in PostgreSQL's).
    type Id: for<'q> sqlx::Encode<'q, Self::Db>
        + for<'r> sqlx::Decode<'r, Self::Db>
        + sqlx::Type<Self::Db>
        + Send
        + Sync
        + 'static;
    /// The SQL type of an id column, for `CAST($n AS ..)` of an optional id parameter.
    const ID_TYPE: &'static str;
    /// An SQL expression for the database clock in whole Unix milliseconds (`BIGINT`).
    const NOW_MS: &'static str;
    /// Appended to the sub-select of a claim: `" FOR UPDATE SKIP LOCKED"` where rows can be
    /// locked, `""` where the single writer makes it unnecessary.
    const SKIP_LOCKED: &'static str;
    /// A statement run first in a study creation's transaction to serialise study creations
    /// (so the study queue bound holds), or `None` where the first write already does that.
    const STUDY_CREATION_LOCK: Option<&'static str>;
    /// An id as bound.
    fn id(u: Uuid) -> Self::Id;
    /// An id as read back; `Err` names what is wrong.
    fn uuid(id: Self::Id) -> Result<Uuid, String>;
    /// Rows a statement changed.
    fn rows_affected(r: &<Self::Db as Database>::QueryResult) -> u64;
}

/// A job and study store on one SQL database.
pub struct SqlStore<D: Dialect> {
    pub(crate) pool: sqlx::Pool<D::Db>,
    /// Whether this process is the database's only user: then `requeue_orphans(true, ..)` may
    /// requeue every running job. Always true of the embedded store.
    pub(crate) exclusive: bool,
}

impl<D: Dialect> Clone for SqlStore<D> {
    fn clone(&self) -> Self {
        SqlStore {
            pool: self.pool.clone(),
            exclusive: self.exclusive,
        }
    }
}

impl<D: Dialect> std::fmt::Debug for SqlStore<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SqlStore")
            .field("pool", &self.pool)
            .field("exclusive", &self.exclusive)
            .finish()
    }
}

impl<D: Dialect> SqlStore<D> {
    /// The connection pool (tests and tools).
    pub fn pool(&self) -> &sqlx::Pool<D::Db> {
        &self.pool
    }

    /// Declare that this process is the database's only user, so `requeue_orphans(true, ..)`
    /// may requeue every running job (as the embedded store does). Off by default for a shared
    /// database: with several replicas it would steal jobs other replicas are running.
    pub fn exclusive(mut self, exclusive: bool) -> Self {
        self.exclusive = exclusive;
        self
    }
}

/// Columns of a [`JobRecord`] (everything but the request and the plan).
pub(crate) const COLS: &str = "id, status, strategy, progress, created_by, created_at, \
    started_at, finished_at, attempts, error, plan_sha256, feasible, lease_owner, \
    lease_expires_at, approval, agent_lease_owner, agent_lease_expires_at, executed, study_id, \
    execution_id, execution_started_at, execution_started_by";

/// An id column of `row` as a [`Uuid`].
pub(crate) fn read_id<D, R>(row: &R, col: &str) -> StoreResult<Uuid>
where
    D: Dialect,
    R: Row<Database = D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<R>,
{
    let raw: D::Id = row.try_get(col).map_err(backend)?;
    D::uuid(raw).map_err(|e| corrupt(col, e))
}

/// An optional id column of `row`.
pub(crate) fn read_opt_id<D, R>(row: &R, col: &str, of: &str) -> StoreResult<Option<Uuid>>
where
    D: Dialect,
    R: Row<Database = D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<R>,
{
    let raw: Option<D::Id> = row.try_get(col).map_err(|e| corrupt(of, e))?;
    raw.map(|r| D::uuid(r).map_err(|e| corrupt(of, e)))
        .transpose()
}

/// The one row decoder of a [`JobRecord`] (columns [`COLS`]).
pub(crate) fn record<D, R>(row: &R) -> StoreResult<JobRecord>
where
    D: Dialect,
    R: Row<Database = D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<R>,
    for<'r> String: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
    for<'r> i64: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
    for<'r> i32: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
    for<'r> f64: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
    for<'r> bool: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
{
    let uid = read_id::<D, R>(row, "id")?;
    let id = uid.to_string();
    let g = |e: sqlx::Error| corrupt(&id, e);
    let status: String = row.try_get("status").map_err(g)?;
    let strategy: String = row.try_get("strategy").map_err(g)?;
    let error: Option<String> = row.try_get("error").map_err(g)?;
    let approval: Option<String> = row.try_get("approval").map_err(g)?;
    let opt_t = |c: &str| -> StoreResult<Option<time::OffsetDateTime>> {
        Ok(row
            .try_get::<Option<i64>, _>(c)
            .map_err(|e| corrupt(&id, e))?
            .map(from_ms))
    };
    Ok(JobRecord {
        id: uid,
        status: JobStatus::from_str(&status).map_err(|e| corrupt(&id, e))?,
        strategy: Strategy::from_str(&strategy).map_err(|e| corrupt(&id, e))?,
        progress: row.try_get("progress").map_err(g)?,
        created_by: row.try_get("created_by").map_err(g)?,
        created_at: from_ms(row.try_get("created_at").map_err(g)?),
        started_at: opt_t("started_at")?,
        finished_at: opt_t("finished_at")?,
        attempts: row.try_get::<i32, _>("attempts").map_err(g)?.max(0) as u32,
        error: match error {
            Some(t) => Some(serde_json::from_str::<JobError>(&t).map_err(|e| corrupt(&id, e))?),
            None => None,
        },
        plan_sha256: row.try_get("plan_sha256").map_err(g)?,
        feasible: row.try_get("feasible").map_err(g)?,
        lease_owner: row.try_get("lease_owner").map_err(g)?,
        lease_expires_at: opt_t("lease_expires_at")?,
        approval: match approval {
            Some(t) => Some(serde_json::from_str::<Approval>(&t).map_err(|e| corrupt(&id, e))?),
            None => None,
        },
        agent_lease_owner: row.try_get("agent_lease_owner").map_err(g)?,
        agent_lease_expires_at: opt_t("agent_lease_expires_at")?,
        executed: row.try_get("executed").map_err(g)?,
        study_id: read_opt_id::<D, R>(row, "study_id", &id)?,
        execution_id: read_opt_id::<D, R>(row, "execution_id", &id)?,
        execution_started_at: opt_t("execution_started_at")?,
        execution_started_by: row.try_get("execution_started_by").map_err(g)?,
    })
}

impl<D> SqlStore<D>
where
    D: Dialect,
    for<'c> &'c mut <D::Db as Database>::Connection: sqlx::Executor<'c, Database = D::Db>,
    for<'q> <D::Db as Database>::Arguments<'q>: sqlx::IntoArguments<'q, D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<<D::Db as Database>::Row>,
    for<'q> String: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> &'q str: sqlx::Encode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> Option<&'q str>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<String>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<bool>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<D::Id>: sqlx::Encode<'q, D::Db>,
    for<'q> i64: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> i32: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> f64: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> bool: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
{
    async fn get_with(&self, id: Uuid) -> StoreResult<Option<JobRecord>> {
        let row = sqlx::query::<D::Db>(&format!("SELECT {COLS} FROM jobs WHERE id = $1"))
            .bind(D::id(id))
            .fetch_optional(&self.pool)
            .await
            .map_err(backend)?;
        row.as_ref().map(record::<D, _>).transpose()
    }
}

#[async_trait::async_trait]
impl<D> JobStore for SqlStore<D>
where
    D: Dialect,
    Self: super::study::StudyStore,
    for<'c> &'c mut <D::Db as Database>::Connection: sqlx::Executor<'c, Database = D::Db>,
    for<'q> <D::Db as Database>::Arguments<'q>: sqlx::IntoArguments<'q, D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<<D::Db as Database>::Row>,
    for<'q> String: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> &'q str: sqlx::Encode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> Option<&'q str>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<String>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<bool>: sqlx::Encode<'q, D::Db>,
    for<'q> Option<D::Id>: sqlx::Encode<'q, D::Db>,
    for<'q> i64: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> i32: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> f64: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> bool: sqlx::Encode<'q, D::Db> + sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
{
    async fn ping(&self) -> StoreResult<()> {
        sqlx::query::<D::Db>("SELECT 1")
            .execute(&self.pool)
            .await
            .map_err(|e| StoreError::Unavailable(e.to_string()))?;
        Ok(())
    }

    async fn insert(&self, job: NewJob) -> StoreResult<Inserted> {
        let mut tx = self.pool.begin().await.map_err(backend)?;
        sqlx::query::<D::Db>(
            "INSERT INTO jobs (id, status, strategy, request, created_by, created_at) \
             VALUES ($1, 'queued', $2, $3, $4, $5)",
        )
        .bind(D::id(job.id))
        .bind(job.strategy.as_str())
        .bind(job.request.clone())
        .bind(job.created_by.clone())
        .bind(to_ms(job.created_at))
        .execute(&mut *tx)
        .await
        .map_err(backend)?;
        if let Some((key, fingerprint)) = &job.idempotency {
            // a concurrent insert of the same key waits here for the other transaction (or for
            // SQLite's single writer), then does nothing: exactly one job per key
            let r = sqlx::query::<D::Db>(&format!(
                "INSERT INTO idempotency (key, job_id, fingerprint, created_at) \
                 VALUES ($1, $2, $3, {}) ON CONFLICT (key) DO NOTHING",
                D::NOW_MS
            ))
            .bind(key.clone())
            .bind(D::id(job.id))
            .bind(fingerprint.clone())
            .execute(&mut *tx)
            .await
            .map_err(backend)?;
            if D::rows_affected(&r) == 0 {
                // the key won a race with us: drop our job, answer with the other one
                tx.rollback().await.map_err(backend)?;
                let (existing, fp) = self
                    .find_idempotent(key)
                    .await?
                    .ok_or_else(|| StoreError::Backend("idempotency key vanished".into()))?;
                return Ok(if &fp == fingerprint {
                    Inserted::Existing(existing)
                } else {
                    Inserted::KeyConflict(existing.id)
                });
            }
        }
        tx.commit().await.map_err(backend)?;
        let rec = self
            .get_with(job.id)
            .await?
            .ok_or_else(|| StoreError::Backend("inserted job not found".into()))?;
        Ok(Inserted::Created(rec))
    }

    async fn find_idempotent(&self, key: &str) -> StoreResult<Option<(JobRecord, String)>> {
        let row =
            sqlx::query::<D::Db>("SELECT job_id, fingerprint FROM idempotency WHERE key = $1")
                .bind(key.to_string())
                .fetch_optional(&self.pool)
                .await
                .map_err(backend)?;
        let Some(row) = row else { return Ok(None) };
        let job_id = read_id::<D, _>(&row, "job_id")?;
        let fp: String = row.try_get("fingerprint").map_err(backend)?;
        Ok(self.get_with(job_id).await?.map(|r| (r, fp)))
    }

    async fn get(&self, id: Uuid) -> StoreResult<Option<JobRecord>> {
        self.get_with(id).await
    }

    async fn plan(&self, id: Uuid) -> StoreResult<Option<String>> {
        let row = sqlx::query::<D::Db>("SELECT plan FROM jobs WHERE id = $1")
            .bind(D::id(id))
            .fetch_optional(&self.pool)
            .await
            .map_err(backend)?;
        match row {
            Some(r) => r.try_get::<Option<String>, _>("plan").map_err(backend),
            None => Ok(None),
        }
    }

    async fn request(&self, id: Uuid) -> StoreResult<Option<String>> {
        let row = sqlx::query::<D::Db>("SELECT request FROM jobs WHERE id = $1")
            .bind(D::id(id))
            .fetch_optional(&self.pool)
            .await
            .map_err(backend)?;
        match row {
            Some(r) => r.try_get::<String, _>("request").map(Some).map_err(backend),
            None => Ok(None),
        }
    }

    async fn list(&self, q: &ListQuery) -> StoreResult<Vec<JobRecord>> {
        let rows = sqlx::query::<D::Db>(&format!(
            "SELECT {COLS} FROM jobs WHERE (CAST($1 AS TEXT) IS NULL OR status = $1) \
               AND (CAST($2 AS {}) IS NULL OR id < $2) ORDER BY id DESC LIMIT $3",
            D::ID_TYPE
        ))
        .bind(q.status.map(|s| s.as_str()))
        .bind(q.before.map(D::id))
        .bind(q.limit as i64)
        .fetch_all(&self.pool)
        .await
        .map_err(backend)?;
        rows.iter().map(record::<D, _>).collect()
    }

    async fn counts(&self) -> StoreResult<BTreeMap<JobStatus, u64>> {
        let rows = sqlx::query::<D::Db>("SELECT status, COUNT(*) AS n FROM jobs GROUP BY status")
            .fetch_all(&self.pool)
            .await
            .map_err(backend)?;
        Ok(counts_from(status_counts::<D>(&rows)?))
    }

    async fn claim_next(&self, worker: &str, lease: Duration) -> StoreResult<Option<Claimed>> {
        // With SKIP LOCKED, a row another worker is claiming right now is skipped, not waited
        // for; under READ COMMITTED the locked row is re-checked against the WHERE clause, so a
        // row claimed and committed by someone else between our snapshot and our lock is not
        // taken. SQLite has one writer: the sub-select and the update are one atomic step.
        // Interactive jobs first: study children sort after them.
        let now = D::NOW_MS;
        let row = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET status = 'running', lease_owner = $1, lease_expires_at = {now} + $2, \
               started_at = {now}, attempts = attempts + 1 \
             WHERE id = (SELECT id FROM jobs \
                         WHERE status = 'queued' \
                            OR (status = 'running' AND lease_expires_at < {now}) \
                         ORDER BY (study_id IS NOT NULL), id LIMIT 1{}) \
             RETURNING {COLS}, request",
            D::SKIP_LOCKED
        ))
        .bind(worker.to_string())
        .bind(dur_ms(lease))
        .fetch_optional(&self.pool)
        .await
        .map_err(backend)?;
        match row {
            Some(r) => Ok(Some(Claimed {
                record: record::<D, _>(&r)?,
                request: r.try_get("request").map_err(backend)?,
            })),
            None => Ok(None),
        }
    }

    async fn renew(
        &self,
        id: Uuid,
        worker: &str,
        lease: Duration,
        progress: f64,
    ) -> StoreResult<bool> {
        let r = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET lease_expires_at = {} + $1, \
               progress = CASE WHEN progress < CAST($2 AS DOUBLE PRECISION) \
                               THEN CAST($2 AS DOUBLE PRECISION) ELSE progress END \
             WHERE id = $3 AND status = 'running' AND lease_owner = $4",
            D::NOW_MS
        ))
        .bind(dur_ms(lease))
        .bind(progress.clamp(0.0, 1.0))
        .bind(D::id(id))
        .bind(worker.to_string())
        .execute(&self.pool)
        .await
        .map_err(backend)?;
        Ok(D::rows_affected(&r) == 1)
    }

    async fn complete(&self, id: Uuid, worker: &str, outcome: Outcome) -> StoreResult<bool> {
        let (status, progress, error, plan, sha, feasible, summary) = match outcome {
            Outcome::Succeeded {
                plan,
                sha256,
                feasible,
                summary,
            } => (
                "succeeded",
                1.0,
                None,
                Some(plan),
                Some(sha256),
                Some(feasible),
                summary,
            ),
            Outcome::Failed(e) => (
                "failed",
                -1.0,
                Some(serde_json::to_string(&e).unwrap_or_default()),
                None,
                None,
                None,
                None,
            ),
            Outcome::Cancelled => ("cancelled", -1.0, None, None, None, None, None),
        };
        let r = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET status = $1, \
               progress = CASE WHEN CAST($2 AS DOUBLE PRECISION) < 0 THEN progress \
                               ELSE CAST($2 AS DOUBLE PRECISION) END, \
               error = $3, plan = $4, plan_sha256 = $5, feasible = $6, finished_at = {}, \
               lease_owner = NULL, lease_expires_at = NULL, completed_by = $8, summary = $9 \
             WHERE id = $7 AND status = 'running' AND lease_owner = $8",
            D::NOW_MS
        ))
        .bind(status)
        .bind(progress)
        .bind(error)
        .bind(plan)
        .bind(sha)
        .bind(feasible)
        .bind(D::id(id))
        .bind(worker.to_string())
        .bind(summary)
        .execute(&self.pool)
        .await
        .map_err(backend)?;
        Ok(D::rows_affected(&r) == 1)
    }

    async fn release(&self, id: Uuid, worker: &str) -> StoreResult<bool> {
        let r = sqlx::query::<D::Db>(
            "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL \
             WHERE id = $1 AND status = 'running' AND lease_owner = $2",
        )
        .bind(D::id(id))
        .bind(worker.to_string())
        .execute(&self.pool)
        .await
        .map_err(backend)?;
        Ok(D::rows_affected(&r) == 1)
    }

    async fn cancel(&self, id: Uuid, by: &str, progress: f64) -> StoreResult<CancelOutcome> {
        let Some(before) = self.get_with(id).await? else {
            return Ok(CancelOutcome::NotFound);
        };
        if before.status.is_terminal() {
            return Ok(CancelOutcome::AlreadyFinished(before));
        }
        let err = JobError {
            code: "cancelled".into(),
            message: format!("cancelled by {by}"),
            field: None,
        };
        let row = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET status = 'cancelled', finished_at = {}, error = $1, \
               lease_owner = NULL, lease_expires_at = NULL, \
               progress = CASE WHEN progress < CAST($3 AS DOUBLE PRECISION) \
                               THEN CAST($3 AS DOUBLE PRECISION) ELSE progress END \
             WHERE id = $2 AND status IN ('queued', 'running') RETURNING {COLS}",
            D::NOW_MS
        ))
        .bind(serde_json::to_string(&err).unwrap_or_default())
        .bind(D::id(id))
        .bind(progress.clamp(0.0, 1.0))
        .fetch_optional(&self.pool)
        .await
        .map_err(backend)?;
        match row {
            Some(r) => Ok(CancelOutcome::Cancelled {
                record: record::<D, _>(&r)?,
                was: before.status,
            }),
            // finished between our read and our write
            None => match self.get_with(id).await? {
                Some(r) => Ok(CancelOutcome::AlreadyFinished(r)),
                None => Ok(CancelOutcome::NotFound),
            },
        }
    }

    async fn requeue_orphans(&self, all_running: bool, max_attempts: u32) -> StoreResult<Recovery> {
        // `all_running` is a promise that no other process runs jobs: kept only when this
        // process is the database's only user (see [`SqlStore::exclusive`])
        let all = all_running && self.exclusive;
        let now = D::NOW_MS;
        let err = JobError {
            code: "abandoned".into(),
            message: format!(
                "the worker running this job died {max_attempts} times; not retried again"
            ),
            field: None,
        };
        let mut tx = self.pool.begin().await.map_err(backend)?;
        let abandoned = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET status = 'failed', finished_at = {now}, error = $1, \
               lease_owner = NULL, lease_expires_at = NULL \
             WHERE status = 'running' AND ($3 OR lease_expires_at < {now}) AND attempts >= $2"
        ))
        .bind(serde_json::to_string(&err).unwrap_or_default())
        .bind(max_attempts.min(i32::MAX as u32) as i32)
        .bind(all)
        .execute(&mut *tx)
        .await
        .map_err(backend)?;
        let requeued = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL \
             WHERE status = 'running' AND ($1 OR lease_expires_at < {now})"
        ))
        .bind(all)
        .execute(&mut *tx)
        .await
        .map_err(backend)?;
        tx.commit().await.map_err(backend)?;
        Ok(Recovery {
            requeued: D::rows_affected(&requeued),
            abandoned: D::rows_affected(&abandoned),
        })
    }

    async fn approve(&self, id: Uuid, approval: Approval) -> StoreResult<ApproveOutcome> {
        let text = serde_json::to_string(&approval).unwrap_or_default();
        let row = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET approval = $1, approval_rig = $2, approved_at = $3, \
               executed = FALSE, execution_id = NULL, execution_started_at = NULL, \
               execution_started_by = NULL, agent_lease_owner = NULL, \
               agent_lease_expires_at = NULL \
             WHERE id = $4 AND status = 'succeeded' AND feasible = TRUE \
               AND (approval IS NULL OR executed = TRUE) AND plan_sha256 = $5 \
             RETURNING {COLS}"
        ))
        .bind(text)
        .bind(approval.rig.clone())
        .bind(to_ms(approval.approved_at))
        .bind(D::id(id))
        .bind(approval.plan_sha256.clone())
        .fetch_optional(&self.pool)
        .await
        .map_err(backend)?;
        if let Some(r) = row {
            return Ok(ApproveOutcome::Approved(record::<D, _>(&r)?));
        }
        Ok(match self.get_with(id).await? {
            None => ApproveOutcome::NotFound,
            Some(r) if r.approval.is_some() => ApproveOutcome::AlreadyApproved(r),
            Some(r) => ApproveOutcome::NotApprovable(r),
        })
    }

    async fn lease_for_agent(
        &self,
        rig: &str,
        agent: &str,
        lease: Duration,
    ) -> StoreResult<Option<JobRecord>> {
        let now = D::NOW_MS;
        let row = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET agent_lease_owner = $1, agent_lease_expires_at = {now} + $2 \
             WHERE id = (SELECT id FROM jobs WHERE approval_rig = $3 AND executed = FALSE \
                           AND execution_started_at IS NULL \
                           AND (agent_lease_owner IS NULL OR agent_lease_expires_at < {now} \
                                OR agent_lease_owner = $1) \
                         ORDER BY approved_at, id LIMIT 1{}) \
             RETURNING {COLS}",
            D::SKIP_LOCKED
        ))
        .bind(agent.to_string())
        .bind(dur_ms(lease))
        .bind(rig.to_string())
        .fetch_optional(&self.pool)
        .await
        .map_err(backend)?;
        row.as_ref().map(record::<D, _>).transpose()
    }

    async fn start_execution(
        &self,
        id: Uuid,
        agent: &str,
        execution_id: Uuid,
        lease: Duration,
    ) -> StoreResult<StartOutcome> {
        let now = D::NOW_MS;
        // Only the holder of an unexpired agent lease, on a job without a final record, and
        // either not started yet or started by the same agent with the same id (a retry whose
        // answer was lost).
        let row = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET execution_id = $1, \
               execution_started_at = COALESCE(execution_started_at, {now}), \
               execution_started_by = $2, agent_lease_expires_at = {now} + $3 \
             WHERE id = $4 AND executed = FALSE AND approval IS NOT NULL \
               AND agent_lease_owner = $2 AND agent_lease_expires_at >= {now} \
               AND (execution_id IS NULL OR (execution_id = $1 AND execution_started_by = $2)) \
             RETURNING {COLS}"
        ))
        .bind(D::id(execution_id))
        .bind(agent.to_string())
        .bind(dur_ms(lease))
        .bind(D::id(id))
        .fetch_optional(&self.pool)
        .await
        .map_err(backend)?;
        if let Some(r) = row {
            return Ok(StartOutcome::Started(record::<D, _>(&r)?));
        }
        Ok(match self.get_with(id).await? {
            None => StartOutcome::NotFound,
            Some(r) => StartOutcome::Refused(r),
        })
    }

    async fn expire_started(
        &self,
        report: for<'j> fn(&'j JobRecord) -> ExecutionReport,
    ) -> StoreResult<Vec<Execution>> {
        let now = D::NOW_MS;
        let mut tx = self.pool.begin().await.map_err(backend)?;
        // One conditional UPDATE claims each expired started execution; an agent record that
        // lands first makes `executed` TRUE and the row no longer matches.
        let rows = sqlx::query::<D::Db>(&format!(
            "UPDATE jobs SET executed = TRUE, agent_lease_owner = NULL, \
               agent_lease_expires_at = NULL \
             WHERE executed = FALSE AND execution_id IS NOT NULL \
               AND agent_lease_expires_at < {now} \
             RETURNING {COLS}"
        ))
        .fetch_all(&mut *tx)
        .await
        .map_err(backend)?;
        let mut out = Vec::new();
        for row in &rows {
            let r = record::<D, _>(row)?;
            let Some(eid) = r.execution_id else { continue };
            let exec = Execution {
                id: eid,
                job_id: r.id,
                recorded_by: SERVICE_RECORDER.to_string(),
                recorded_at: time::OffsetDateTime::now_utc(),
                report: report(&r),
            };
            // An agent record with this id already stored wins (nothing inserted).
            sqlx::query::<D::Db>(
                "INSERT INTO executions (id, job_id, recorded_by, recorded_at, report) \
                 VALUES ($1, $2, $3, $4, $5) ON CONFLICT (id) DO NOTHING",
            )
            .bind(D::id(exec.id))
            .bind(D::id(exec.job_id))
            .bind(exec.recorded_by.clone())
            .bind(to_ms(exec.recorded_at))
            .bind(serde_json::to_string(&exec.report).unwrap_or_default())
            .execute(&mut *tx)
            .await
            .map_err(backend)?;
            out.push(exec);
        }
        tx.commit().await.map_err(backend)?;
        Ok(out)
    }

    async fn add_execution(&self, exec: &Execution, is_final: bool) -> StoreResult<AddedExecution> {
        let mut tx = self.pool.begin().await.map_err(backend)?;
        let before = sqlx::query::<D::Db>("SELECT recorded_by FROM executions WHERE id = $1")
            .bind(D::id(exec.id))
            .fetch_optional(&mut *tx)
            .await
            .map_err(backend)?
            .map(|r| r.try_get::<String, _>("recorded_by"))
            .transpose()
            .map_err(backend)?;
        // One record per id: insert, or replace the service's presumption ("agent lost") by
        // the agent's own final account; anything else keeps the stored record.
        let changed = sqlx::query::<D::Db>(
            "INSERT INTO executions (id, job_id, recorded_by, recorded_at, report) \
             VALUES ($1, $2, $3, $4, $5) \
             ON CONFLICT (id) DO UPDATE SET recorded_by = excluded.recorded_by, \
               recorded_at = excluded.recorded_at, report = excluded.report \
             WHERE executions.recorded_by = $6 AND $7 AND executions.job_id = excluded.job_id",
        )
        .bind(D::id(exec.id))
        .bind(D::id(exec.job_id))
        .bind(exec.recorded_by.clone())
        .bind(to_ms(exec.recorded_at))
        .bind(serde_json::to_string(&exec.report).unwrap_or_default())
        .bind(SERVICE_RECORDER.to_string())
        .bind(is_final)
        .execute(&mut *tx)
        .await
        .map_err(backend)?;
        let changed = D::rows_affected(&changed) > 0;
        if is_final && changed {
            sqlx::query::<D::Db>(
                "UPDATE jobs SET executed = TRUE, agent_lease_owner = NULL, \
                   agent_lease_expires_at = NULL WHERE id = $1",
            )
            .bind(D::id(exec.job_id))
            .execute(&mut *tx)
            .await
            .map_err(backend)?;
        }
        let row = sqlx::query::<D::Db>(
            "SELECT id, job_id, recorded_by, recorded_at, report FROM executions WHERE id = $1",
        )
        .bind(D::id(exec.id))
        .fetch_one(&mut *tx)
        .await
        .map_err(backend)?;
        tx.commit().await.map_err(backend)?;
        let stored = execution_row::<D, _>(&row)?;
        Ok(match (changed, before) {
            (true, None) => AddedExecution::Created(stored),
            (true, Some(_)) => AddedExecution::Replaced(stored),
            (false, _) => AddedExecution::Existing(stored),
        })
    }

    async fn executions(&self, job: Uuid) -> StoreResult<Vec<Execution>> {
        let rows = sqlx::query::<D::Db>(
            "SELECT id, job_id, recorded_by, recorded_at, report FROM executions \
             WHERE job_id = $1 ORDER BY recorded_at, id",
        )
        .bind(D::id(job))
        .fetch_all(&self.pool)
        .await
        .map_err(backend)?;
        rows.iter().map(execution_row::<D, _>).collect()
    }

    async fn close(&self) {
        self.pool.close().await;
    }
}

/// An execution record from a row of `id, job_id, recorded_by, recorded_at, report`.
pub(crate) fn execution_row<D, R>(r: &R) -> StoreResult<Execution>
where
    D: Dialect,
    R: Row<Database = D::Db>,
    for<'a> &'a str: sqlx::ColumnIndex<R>,
    for<'r> String: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
    for<'r> i64: sqlx::Decode<'r, D::Db> + sqlx::Type<D::Db>,
{
    let id = read_id::<D, R>(r, "id")?;
    let report: String = r.try_get("report").map_err(backend)?;
    let report: ExecutionReport =
        serde_json::from_str(&report).map_err(|e| corrupt(&id.to_string(), e))?;
    Ok(Execution {
        id,
        job_id: read_id::<D, R>(r, "job_id")?,
        recorded_by: r.try_get("recorded_by").map_err(backend)?,
        recorded_at: from_ms(r.try_get("recorded_at").map_err(backend)?),
        report,
    })
}

/// `(status, n)` rows of a `GROUP BY status` count.
pub(crate) fn status_counts<D>(rows: &[<D::Db as Database>::Row]) -> StoreResult<Vec<(String, i64)>>
where
    D: Dialect,
    for<'a> &'a str: sqlx::ColumnIndex<<D::Db as Database>::Row>,
    for<'q> String: sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
    for<'q> i64: sqlx::Decode<'q, D::Db> + sqlx::Type<D::Db>,
{
    rows.iter()
        .map(|r| Ok((r.try_get("status")?, r.try_get("n")?)))
        .collect::<Result<Vec<(String, i64)>, sqlx::Error>>()
        .map_err(backend)
}
