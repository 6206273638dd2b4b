//! [`AppState`]: everything the service is made of, put together once at startup.
//!
//! Why it exists: the router, the tests and `redres serve` need the same parts (store, worker
//! pool, tokens, metrics, configuration) wired the same way. Startup recovers the store first:
//! the embedded SQLite store belongs to this process alone, so every job still marked `running`
//! was being solved by a process that no longer exists (killed, crashed, power lost). Those jobs
//! are **requeued**, not failed: a solve is a pure function of the stored request, so running it
//! again is safe and gives the client the answer it asked for, while failing it would turn an
//! infrastructure accident into a user-visible error. A job whose worker died `max_attempts`
//! times is failed (`abandoned`), so one poisonous job cannot crash-loop the service. (A shared
//! PostgreSQL store requeues only jobs whose lease expired.)

use std::sync::Arc;
use std::time::Duration;

use axum::extract::FromRef;
use redres_api::RobotSpec;
use redres_model::Robot;
use tokio::sync::Semaphore;

use crate::application::pool::{Pool, PoolConfig};
use crate::application::{queue, Jobs, Studies};
use crate::auth::Tokens;
use crate::config::{Config, StoreKind};
use crate::metrics::Metrics;
use crate::store::postgres::PostgresStore;
use crate::store::sqlite::SqliteStore;
use crate::store::{JobStore, StoreError};

/// Everything a handler needs (cheap to clone).
#[derive(Clone)]
pub struct AppState {
    /// The durable job store.
    pub store: Arc<dyn JobStore>,
    /// The solver pool.
    pub pool: Pool,
    /// Known tokens.
    pub tokens: Arc<Tokens>,
    /// Counters.
    pub metrics: Arc<Metrics>,
    /// The configuration in force.
    pub config: Arc<Config>,
    /// `GET /v1/robots/default`.
    pub default_robot: Arc<RobotSpec>,
    /// Evaluations allowed at once.
    pub eval_slots: Arc<Semaphore>,
    /// Jobs: submit, view, cancel, approve, lease, executions, evaluate.
    pub jobs: Jobs,
    /// Weight studies.
    pub studies: Studies,
}

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("pool", &self.pool)
            .finish()
    }
}

impl FromRef<AppState> for Arc<Tokens> {
    fn from_ref(state: &AppState) -> Arc<Tokens> {
        state.tokens.clone()
    }
}

impl FromRef<AppState> for Jobs {
    fn from_ref(state: &AppState) -> Jobs {
        state.jobs.clone()
    }
}

impl FromRef<AppState> for Studies {
    fn from_ref(state: &AppState) -> Studies {
        state.studies.clone()
    }
}

impl FromRef<AppState> for Arc<Config> {
    fn from_ref(state: &AppState) -> Arc<Config> {
        state.config.clone()
    }
}

impl FromRef<AppState> for Arc<RobotSpec> {
    fn from_ref(state: &AppState) -> Arc<RobotSpec> {
        state.default_robot.clone()
    }
}

impl AppState {
    /// Recover the store (requeue orphaned running jobs), then start the worker pool. Call
    /// from within a tokio runtime.
    pub async fn start(config: Config, store: Arc<dyn JobStore>) -> Result<AppState, StoreError> {
        let rec = store.requeue_orphans(true, config.max_attempts).await?;
        if rec.requeued > 0 || rec.abandoned > 0 {
            tracing::warn!(
                requeued = rec.requeued,
                abandoned = rec.abandoned,
                "recovered jobs left running by a previous process"
            );
        }
        let outstanding = queue::interactive_open(&store).await?;
        let metrics = Arc::new(Metrics::default());
        let pool = Pool::new(
            store.clone(),
            tokio::runtime::Handle::current(),
            PoolConfig {
                workers: config.worker_count(),
                capacity: config.queue_capacity,
                job_time_limit: Duration::from_secs_f64(config.job_time_limit_s),
                lease: Duration::from_secs_f64(config.lease_s),
            },
            metrics.clone(),
            outstanding,
        );
        pool.start();
        if config.tokens.is_empty() {
            tracing::warn!("no tokens configured: every /v1 call will answer 401 (set REDRES_TOKENS or `tokens` in the config)");
        }
        let config = Arc::new(config);
        let eval_slots = Arc::new(Semaphore::new(config.evaluate_slots()));
        let jobs = Jobs::new(
            store.clone(),
            pool.clone(),
            metrics.clone(),
            config.clone(),
            eval_slots.clone(),
        );
        // Started executions whose agent went quiet past its lease become `failed` records.
        jobs.supervise_started();
        Ok(AppState {
            jobs,
            studies: Studies::new(store.clone(), pool.clone(), metrics.clone(), config.clone()),
            store,
            pool,
            tokens: Arc::new(Tokens::new(&config.tokens)),
            metrics,
            eval_slots,
            default_robot: Arc::new(Robot::default_prototype().spec().clone()),
            config,
        })
    }

    /// Open the configured store (SQLite in the data dir, or PostgreSQL, waiting at most
    /// `store.acquire_timeout_s` for a connection) and [`start`](Self::start).
    pub async fn open(config: Config) -> Result<AppState, StoreError> {
        let store: Arc<dyn JobStore> = match (config.store.kind, &config.store.url) {
            (StoreKind::Postgres, Some(url)) => Arc::new(
                PostgresStore::connect_with(
                    url,
                    config.store.max_connections,
                    Duration::from_secs_f64(config.store.acquire_timeout_s),
                )
                .await?,
            ),
            _ => Arc::new(SqliteStore::open(&config.data_dir, config.synchronous).await?),
        };
        let shared = config.store.kind == StoreKind::Postgres;
        let state = Self::start(config, store).await?;
        if shared {
            // other replicas finish jobs accepted here: the bound is the shared queue's depth
            state.pool.track_shared_queue();
        }
        Ok(state)
    }
}
