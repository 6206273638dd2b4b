//! Service configuration: defaults, a TOML file, environment overrides, command-line flags.
//!
//! Why it exists: `redres serve` must run with no configuration at all (127.0.0.1:8080, store in
//! ./redres-data), while deployments set everything from a file or the environment. Precedence,
//! lowest first: defaults, the TOML file (`--config` or `REDRES_CONFIG`), `REDRES_*` variables,
//! flags. Unknown keys in the file are errors (a misspelt limit must not silently default).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::auth::{Role, TokenConfig};
use crate::store::sqlite::Durability;

/// Why a configuration cannot be used: which file, variable or key, the value, what it must be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// The configuration file cannot be read.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The file is not valid TOML for this configuration (syntax, type, unknown key).
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// The TOML parser's message (names the key and line).
        message: String,
    },
    /// A `REDRES_*` variable has a value the service does not understand.
    #[error("{var}: expected {expected}, got {value:?}")]
    Env {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// A key has a value that cannot work.
    #[error("{key}: {message}")]
    Invalid {
        /// The key (`queue_capacity`, `tokens[2].sha256`).
        key: String,
        /// What is wrong, with the value and the limit.
        message: String,
    },
}

fn invalid(key: impl Into<String>, message: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        key: key.into(),
        message: message.into(),
    }
}

/// Log output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LogFormat {
    /// Human-readable lines.
    #[default]
    Text,
    /// One JSON object per line.
    Json,
}

/// Everything `redres serve` can be told.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Listen address (`REDRES_BIND`).
    pub bind: String,
    /// Store directory (`REDRES_DATA_DIR`).
    pub data_dir: PathBuf,
    /// SQLite durability (`REDRES_SYNCHRONOUS` = normal | full).
    pub synchronous: Durability,
    /// Solver worker threads; absent = number of cores; 0 = none, an API-only replica
    /// (`REDRES_WORKERS`).
    pub workers: Option<usize>,
    /// Bound on jobs accepted and not finished; beyond it submits get 429
    /// (`REDRES_QUEUE_CAPACITY`).
    pub queue_capacity: usize,
    /// Per-job solve time limit, s (`REDRES_JOB_TIME_LIMIT_S`).
    pub job_time_limit_s: f64,
    /// Worker lease, s: a job whose worker stops renewing is claimable again after this
    /// (`REDRES_LEASE_S`).
    pub lease_s: f64,
    /// Starts after which a job whose worker keeps dying is failed (`REDRES_MAX_ATTEMPTS`).
    pub max_attempts: u32,
    /// Agent lease, s (`REDRES_AGENT_LEASE_S`).
    pub agent_lease_s: f64,
    /// Whole-request timeout, s (`REDRES_REQUEST_TIMEOUT_S`).
    pub request_timeout_s: f64,
    /// Largest request body, bytes (`REDRES_MAX_BODY_BYTES`).
    pub max_body_bytes: usize,
    /// Requests in flight at once over the whole service; beyond it 429 (`REDRES_MAX_IN_FLIGHT`).
    pub max_in_flight: usize,
    /// Largest task (samples) of a job (`REDRES_MAX_JOB_SAMPLES`).
    pub max_job_samples: usize,
    /// Largest task (samples) of `POST /v1/evaluate` (`REDRES_MAX_EVALUATE_SAMPLES`).
    pub max_evaluate_samples: usize,
    /// Evaluations computed at once; 0 = twice the number of cores
    /// (`REDRES_EVALUATE_CONCURRENCY`). A slot covers an evaluation's CPU part (decode, plan,
    /// its JSON) and not its HTTP part (reading the body, writing the 237 kB answer), which
    /// runs on the runtime's threads: with one slot a core the cores sat about 22 % idle under
    /// the load tool while requests waited for a slot, with two a core they are busy
    /// (BENCHMARKS.md).
    pub evaluate_concurrency: usize,
    /// How long `POST /v1/evaluate` waits for a free evaluation slot before it answers 429, ms
    /// (`REDRES_EVALUATE_WAIT_MS`; 0 = refuse at once). The wait is asynchronous: it holds no
    /// thread.
    pub evaluate_wait_ms: u64,
    /// On SIGTERM, how long running jobs may go on before they are requeued, s
    /// (`REDRES_SHUTDOWN_GRACE_S`).
    pub shutdown_grace_s: f64,
    /// Log format (`REDRES_LOG_FORMAT` = text | json).
    pub log_format: LogFormat,
    /// Bearer tokens, as SHA-256 digests. `REDRES_TOKENS="role:token,..."` adds plain tokens
    /// (development and tests).
    pub tokens: Vec<TokenConfig>,
    /// Largest study: design points × strategies, i.e. child jobs; above it `POST /v1/studies`
    /// answers 422 (`REDRES_MAX_STUDY_JOBS`).
    pub max_study_jobs: usize,
    /// Bound on study child jobs queued or running over all studies; a study that would go
    /// beyond it gets 429 (`REDRES_STUDY_QUEUE_CAPACITY`). Study children do not count against
    /// `queue_capacity` (the interactive queue).
    pub study_queue_capacity: usize,
    /// Which job store (`[store]`): embedded SQLite in `data_dir` (default) or a shared
    /// PostgreSQL for several replicas.
    pub store: StoreConfig,
    /// TLS certificate chain, PEM, end-entity first (`REDRES_TLS_CERT`, `--tls-cert`). With
    /// `tls_key`, the service terminates TLS itself and re-reads both files on SIGHUP.
    pub tls_cert: Option<PathBuf>,
    /// Private key of `tls_cert`, PEM: PKCS#8, PKCS#1 or SEC1 (`REDRES_TLS_KEY`, `--tls-key`).
    pub tls_key: Option<PathBuf>,
    /// CA bundle, PEM, that client certificates must chain to: mutual TLS, on top of the bearer
    /// tokens (`REDRES_TLS_CLIENT_CA`). Needs `tls_cert`.
    pub tls_client_ca: Option<PathBuf>,
    /// A proxy in front of the service terminates TLS (a Kubernetes Ingress): plain HTTP on a
    /// non-loopback `bind` is then allowed (`REDRES_BEHIND_TLS_PROXY` = true | false). Without
    /// it, and without `tls_cert`, only a loopback `bind` serves plain HTTP, so that bearer
    /// tokens never cross a network in clear.
    pub behind_tls_proxy: bool,
}

/// Job store backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StoreKind {
    /// Embedded SQLite in `data_dir`.
    #[default]
    Sqlite,
    /// Shared PostgreSQL at `store.url`.
    Postgres,
}

/// `[store]`: `kind` (`REDRES_STORE` = sqlite | postgres), `url` (`REDRES_DATABASE_URL`, which
/// alone selects postgres), `max_connections` (`REDRES_DATABASE_MAX_CONNECTIONS`),
/// `acquire_timeout_s` (`REDRES_DATABASE_ACQUIRE_TIMEOUT_S`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StoreConfig {
    /// Backend.
    pub kind: StoreKind,
    /// PostgreSQL URL (`postgres://user:password@host:5432/db`).
    pub url: Option<String>,
    /// PostgreSQL connections per replica.
    pub max_connections: u32,
    /// How long a request or a worker waits for a store connection before the store counts as
    /// unavailable, s: while the database is down, requests that need it answer 503 with
    /// `Retry-After` after at most about this long, instead of hanging.
    pub acquire_timeout_s: f64,
}

impl Default for StoreConfig {
    fn default() -> Self {
        StoreConfig {
            kind: StoreKind::Sqlite,
            url: None,
            max_connections: 8,
            acquire_timeout_s: 1.0,
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config {
            bind: "127.0.0.1:8080".into(),
            data_dir: PathBuf::from("./redres-data"),
            synchronous: Durability::Normal,
            workers: None,
            queue_capacity: 64,
            job_time_limit_s: 300.0,
            lease_s: 30.0,
            max_attempts: 3,
            agent_lease_s: 120.0,
            request_timeout_s: 30.0,
            max_body_bytes: 8 << 20,
            max_in_flight: 512,
            max_job_samples: 100_001,
            max_evaluate_samples: 20_001,
            evaluate_concurrency: 0,
            evaluate_wait_ms: 200,
            shutdown_grace_s: 20.0,
            log_format: LogFormat::Text,
            tokens: Vec::new(),
            max_study_jobs: 5_000,
            study_queue_capacity: 20_000,
            store: StoreConfig::default(),
            tls_cert: None,
            tls_key: None,
            tls_client_ca: None,
            behind_tls_proxy: false,
        }
    }
}

fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

impl Config {
    /// Read a TOML file.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Read {
            path: path.into(),
            message: e.to_string(),
        })?;
        toml::from_str(&text).map_err(|e| ConfigError::File {
            path: path.into(),
            message: e.to_string(),
        })
    }

    /// Defaults, then the file (`file`, else `REDRES_CONFIG`), then `REDRES_*` from `env`.
    pub fn load(
        file: Option<&Path>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Config, ConfigError> {
        let file = file
            .map(Path::to_path_buf)
            .or_else(|| env("REDRES_CONFIG").map(PathBuf::from));
        let mut c = match file {
            Some(f) => Config::from_file(&f)?,
            None => Config::default(),
        };
        c.apply_env(env)?;
        c.check()?;
        Ok(c)
    }

    /// Apply `REDRES_*` overrides.
    pub fn apply_env(&mut self, env: impl Fn(&str) -> Option<String>) -> Result<(), ConfigError> {
        fn num<T: std::str::FromStr>(var: &'static str, v: &str) -> Result<T, ConfigError> {
            v.trim().parse().map_err(|_| ConfigError::Env {
                var,
                value: v.to_string(),
                expected: "a number",
            })
        }
        let bad = |var: &'static str, value: &str, expected: &'static str| ConfigError::Env {
            var,
            value: value.to_string(),
            expected,
        };
        if let Some(v) = env("REDRES_BIND") {
            self.bind = v;
        }
        if let Some(v) = env("REDRES_DATA_DIR") {
            self.data_dir = PathBuf::from(v);
        }
        if let Some(v) = env("REDRES_SYNCHRONOUS") {
            self.synchronous = match v.as_str() {
                "normal" => Durability::Normal,
                "full" => Durability::Full,
                _ => return Err(bad("REDRES_SYNCHRONOUS", &v, "normal or full")),
            };
        }
        if let Some(v) = env("REDRES_DATABASE_URL").filter(|v| !v.is_empty()) {
            self.store.url = Some(v);
            self.store.kind = StoreKind::Postgres;
        }
        if let Some(v) = env("REDRES_STORE") {
            self.store.kind = match v.as_str() {
                "sqlite" => StoreKind::Sqlite,
                "postgres" => StoreKind::Postgres,
                _ => return Err(bad("REDRES_STORE", &v, "sqlite or postgres")),
            };
        }
        macro_rules! n {
            ($var:literal, $field:ident) => {
                if let Some(v) = env($var) {
                    self.$field = num($var, &v)?;
                }
            };
        }
        if let Some(v) = env("REDRES_WORKERS") {
            self.workers = Some(num("REDRES_WORKERS", &v)?);
        }
        n!("REDRES_QUEUE_CAPACITY", queue_capacity);
        n!("REDRES_JOB_TIME_LIMIT_S", job_time_limit_s);
        n!("REDRES_LEASE_S", lease_s);
        n!("REDRES_MAX_ATTEMPTS", max_attempts);
        n!("REDRES_AGENT_LEASE_S", agent_lease_s);
        n!("REDRES_REQUEST_TIMEOUT_S", request_timeout_s);
        n!("REDRES_MAX_BODY_BYTES", max_body_bytes);
        n!("REDRES_MAX_IN_FLIGHT", max_in_flight);
        n!("REDRES_MAX_JOB_SAMPLES", max_job_samples);
        n!("REDRES_MAX_EVALUATE_SAMPLES", max_evaluate_samples);
        n!("REDRES_EVALUATE_CONCURRENCY", evaluate_concurrency);
        n!("REDRES_EVALUATE_WAIT_MS", evaluate_wait_ms);
        n!("REDRES_SHUTDOWN_GRACE_S", shutdown_grace_s);
        n!("REDRES_MAX_STUDY_JOBS", max_study_jobs);
        n!("REDRES_STUDY_QUEUE_CAPACITY", study_queue_capacity);
        if let Some(v) = env("REDRES_DATABASE_MAX_CONNECTIONS") {
            self.store.max_connections = num("REDRES_DATABASE_MAX_CONNECTIONS", &v)?;
        }
        if let Some(v) = env("REDRES_DATABASE_ACQUIRE_TIMEOUT_S") {
            self.store.acquire_timeout_s = num("REDRES_DATABASE_ACQUIRE_TIMEOUT_S", &v)?;
        }
        for (var, field) in [
            ("REDRES_TLS_CERT", &mut self.tls_cert),
            ("REDRES_TLS_KEY", &mut self.tls_key),
            ("REDRES_TLS_CLIENT_CA", &mut self.tls_client_ca),
        ] {
            if let Some(v) = env(var).filter(|v| !v.is_empty()) {
                *field = Some(PathBuf::from(v));
            }
        }
        if let Some(v) = env("REDRES_BEHIND_TLS_PROXY") {
            self.behind_tls_proxy = match v.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("REDRES_BEHIND_TLS_PROXY", &v, "true or false")),
            };
        }
        if let Some(v) = env("REDRES_LOG_FORMAT") {
            self.log_format = match v.as_str() {
                "text" => LogFormat::Text,
                "json" => LogFormat::Json,
                _ => return Err(bad("REDRES_LOG_FORMAT", &v, "text or json")),
            };
        }
        if let Some(v) = env("REDRES_TOKENS") {
            for item in v.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let (role, token) = item
                    .split_once(':')
                    .ok_or_else(|| bad("REDRES_TOKENS", item, "role:token[,role:token...]"))?;
                let role: Role = role.parse().map_err(|_| {
                    bad(
                        "REDRES_TOKENS",
                        role,
                        "a role: reader, planner, approver, agent or admin",
                    )
                })?;
                self.tokens.push(TokenConfig::plain(role, token));
            }
        }
        Ok(())
    }

    /// Reject values that cannot work.
    pub fn check(&self) -> Result<(), ConfigError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(name, format!("must be > 0 (got {v})")))
            }
        };
        pos("job_time_limit_s", self.job_time_limit_s)?;
        pos("lease_s", self.lease_s)?;
        pos("agent_lease_s", self.agent_lease_s)?;
        pos("request_timeout_s", self.request_timeout_s)?;
        pos("shutdown_grace_s", self.shutdown_grace_s)?;
        pos("store.acquire_timeout_s", self.store.acquire_timeout_s)?;
        for (name, v) in [
            ("queue_capacity", self.queue_capacity),
            ("max_body_bytes", self.max_body_bytes),
            ("max_in_flight", self.max_in_flight),
            ("max_job_samples", self.max_job_samples),
            ("max_evaluate_samples", self.max_evaluate_samples),
            ("max_attempts", self.max_attempts as usize),
            ("max_study_jobs", self.max_study_jobs),
            ("study_queue_capacity", self.study_queue_capacity),
        ] {
            if v == 0 {
                return Err(invalid(name, "must be > 0 (got 0)"));
            }
        }
        if self.evaluate_wait_ms as f64 >= self.request_timeout_s * 1000.0 {
            return Err(invalid(
                "evaluate_wait_ms",
                format!(
                    "must be below request_timeout_s ({} ms) (got {})",
                    self.request_timeout_s * 1000.0,
                    self.evaluate_wait_ms
                ),
            ));
        }
        if self.store.kind == StoreKind::Postgres && self.store.url.is_none() {
            return Err(invalid(
                "store.url (or REDRES_DATABASE_URL)",
                "required when store.kind = \"postgres\"",
            ));
        }
        match (&self.tls_cert, &self.tls_key) {
            (Some(_), None) => {
                return Err(invalid(
                    "tls_key (or REDRES_TLS_KEY, --tls-key)",
                    "required with tls_cert",
                ))
            }
            (None, Some(_)) => {
                return Err(invalid(
                    "tls_cert (or REDRES_TLS_CERT, --tls-cert)",
                    "required with tls_key",
                ))
            }
            _ => {}
        }
        for (i, t) in self.tokens.iter().enumerate() {
            if t.sha256.len() != 64 || !t.sha256.bytes().all(|b| b.is_ascii_hexdigit()) {
                return Err(invalid(
                    format!("tokens[{i}].sha256"),
                    format!("must be 64 hex digits (got {} characters)", t.sha256.len()),
                ));
            }
        }
        Ok(())
    }

    /// `tls_client_ca` needs the service to terminate TLS. Checked once the command line's
    /// `--tls-cert`/`--tls-key` are applied (they may supply the certificate).
    pub fn check_client_ca(&self) -> Result<(), ConfigError> {
        if self.tls_client_ca.is_some() && self.tls_cert.is_none() {
            return Err(invalid(
                "tls_client_ca",
                "needs tls_cert and tls_key (the service terminates TLS)",
            ));
        }
        Ok(())
    }

    /// The TLS files, when the service terminates TLS itself.
    pub fn tls_files(&self) -> Option<crate::tls::TlsFiles> {
        match (&self.tls_cert, &self.tls_key) {
            (Some(cert), Some(key)) => Some(crate::tls::TlsFiles {
                cert: cert.clone(),
                key: key.clone(),
                client_ca: self.tls_client_ca.clone(),
            }),
            _ => None,
        }
    }

    /// Refuse plain HTTP on a non-loopback address (`addr`, the address actually bound), unless
    /// TLS is terminated by the service (`tls_cert`) or by a proxy in front (`behind_tls_proxy`).
    pub fn check_transport(&self, addr: std::net::SocketAddr) -> Result<(), ConfigError> {
        if self.tls_cert.is_some() || self.behind_tls_proxy || addr.ip().is_loopback() {
            return Ok(());
        }
        Err(invalid(
            "bind",
            format!(
                "{addr} is not a loopback address and the service has no TLS: bearer tokens \
                 would cross the network in clear. Set tls_cert and tls_key (REDRES_TLS_CERT, \
                 REDRES_TLS_KEY, --tls-cert, --tls-key), or behind_tls_proxy = true \
                 (REDRES_BEHIND_TLS_PROXY=true) when a proxy or Ingress in front terminates TLS"
            ),
        ))
    }

    /// Worker threads to start.
    pub fn worker_count(&self) -> usize {
        self.workers.unwrap_or_else(cores)
    }

    /// Evaluations at once: `evaluate_concurrency`, or twice the cores for 0.
    pub fn evaluate_slots(&self) -> usize {
        if self.evaluate_concurrency == 0 {
            2 * cores()
        } else {
            self.evaluate_concurrency
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn evaluate_slots_default_to_two_a_core() {
        let mut c = Config::default();
        assert_eq!(c.evaluate_slots(), 2 * cores());
        c.evaluate_concurrency = 3;
        assert_eq!(c.evaluate_slots(), 3);
    }

    #[test]
    fn defaults_run_without_config() {
        let c = Config::load(None, |_| None).unwrap();
        assert_eq!(c.bind, "127.0.0.1:8080");
        assert_eq!(c.data_dir, PathBuf::from("./redres-data"));
        assert!(c.worker_count() >= 1);
    }

    #[test]
    fn env_overrides_file() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.toml");
        std::fs::write(&f, "bind = \"0.0.0.0:9\"\nqueue_capacity = 5\n").unwrap();
        let env: HashMap<&str, &str> = [
            ("REDRES_QUEUE_CAPACITY", "7"),
            ("REDRES_TOKENS", "planner:abc,admin:xyz"),
        ]
        .into();
        let c = Config::load(Some(&f), |k| env.get(k).map(|s| s.to_string())).unwrap();
        assert_eq!(c.bind, "0.0.0.0:9");
        assert_eq!(c.queue_capacity, 7);
        assert_eq!(c.tokens.len(), 2);
    }

    /// The example configurations under deploy/config are what operators copy: they must load
    /// (the PostgreSQL one with its URL from the environment, as it says).
    #[test]
    fn deploy_example_configs_load_and_check() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/config");
        let c = Config::load(Some(&dir.join("service.sqlite.toml")), |_| None).unwrap();
        assert_eq!(c.store.kind, StoreKind::Sqlite);
        assert!(!c.tokens.is_empty(), "the SQLite example lists its tokens");
        let env: HashMap<&str, &str> =
            [("REDRES_DATABASE_URL", "postgres://redres@db:5432/redres")].into();
        let c = Config::load(Some(&dir.join("service.postgres.toml")), |k| {
            env.get(k).map(|s| s.to_string())
        })
        .unwrap();
        assert_eq!(c.store.kind, StoreKind::Postgres);
        assert_eq!(c.store.max_connections, 8);
        let any: std::net::SocketAddr = "0.0.0.0:8080".parse().unwrap();
        c.check_transport(any).unwrap();
        let c = Config::load(Some(&dir.join("service.tls.toml")), |_| None).unwrap();
        let tls = c.tls_files().expect("the TLS example terminates TLS");
        assert_eq!(tls.cert, PathBuf::from("/etc/redres/tls/server.crt"));
        c.check_transport(any).unwrap();
    }

    #[test]
    fn plain_http_is_refused_off_loopback_unless_a_proxy_terminates_tls() {
        let mut c = Config::load(None, |_| None).unwrap();
        let lan: std::net::SocketAddr = "192.0.2.10:8080".parse().unwrap();
        let e = c.check_transport(lan).unwrap_err().to_string();
        assert!(
            e.contains("192.0.2.10:8080") && e.contains("behind_tls_proxy"),
            "{e}"
        );
        c.check_transport("127.0.0.1:8080".parse().unwrap())
            .unwrap();
        c.check_transport("[::1]:8080".parse().unwrap()).unwrap();
        c.behind_tls_proxy = true;
        c.check_transport(lan).unwrap();
        let env: HashMap<&str, &str> = [("REDRES_TLS_CERT", "/x.crt")].into();
        let e = Config::load(None, |k| env.get(k).map(|s| s.to_string()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("tls_key"), "{e}");
        let env: HashMap<&str, &str> = [("REDRES_BEHIND_TLS_PROXY", "yes")].into();
        let e = Config::load(None, |k| env.get(k).map(|s| s.to_string()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("REDRES_BEHIND_TLS_PROXY"), "{e}");
    }

    #[test]
    fn unknown_key_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.toml");
        std::fs::write(&f, "queue_capacty = 5\n").unwrap();
        let e = Config::load(Some(&f), |_| None).unwrap_err();
        assert!(matches!(e, ConfigError::File { .. }), "{e:?}");
        assert!(e.to_string().contains("queue_capacty"), "{e}");
    }
}
