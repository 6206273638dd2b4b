//! Scale-out on PostgreSQL: real `redres serve` child processes sharing one database (a fresh
//! one per test, see `pg/mod.rs`).
//! - two replicas, jobs submitted to both: every job succeeds, started exactly once
//!   (`attempts` = 1), result stored by exactly one worker (`completed_by`), none lost;
//! - a replica SIGKILLed mid-job: after its lease expires the other replica takes the job over
//!   (`attempts` = 2, `completed_by` = the survivor) and every job still completes.
//!
//! The benchmark (`#[ignore]`, run by hand) is at the end: N direct_global jobs on one replica,
//! then on two, over one PostgreSQL.

mod common;
mod pg;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{default_task, tokens_env, PLANNER};
use serde_json::{json, Value};
use sqlx::postgres::PgPoolOptions;
use sqlx::{PgPool, Row};

struct Replica {
    child: Child,
    base: String,
}

impl Drop for Replica {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn spawn(db_url: &str, data: &Path, workers: usize, lease_s: &str) -> Replica {
    let bin =
        std::env::var("REDRES_BENCH_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_redres").into());
    let mut child = Command::new(bin)
        .args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
        .arg(data)
        .env("REDRES_DATABASE_URL", db_url)
        .env("REDRES_TOKENS", tokens_env())
        .env("REDRES_WORKERS", workers.to_string())
        .env("REDRES_LEASE_S", lease_s)
        .env("REDRES_QUEUE_CAPACITY", "5000")
        .env("REDRES_SHUTDOWN_GRACE_S", "5")
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let out = child.stdout.take().unwrap();
    let mut line = String::new();
    BufReader::new(out).read_line(&mut line).unwrap();
    let base = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_string();
    Replica { child, base }
}

fn body(max_evaluations: u32) -> Value {
    json!({"task": default_task(), "strategy": "direct_global",
        "settings": {"direct_global": {"max_evaluations": max_evaluations}}})
}

async fn submit(c: &reqwest::Client, base: &str, body: &Value) -> String {
    let r = c
        .post(format!("{base}/v1/jobs"))
        .bearer_auth(PLANNER)
        .json(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202, "{}", r.text().await.unwrap_or_default());
    let a: Value = r.json().await.unwrap();
    a["id"].as_str().unwrap().to_string()
}

async fn db(url: &str) -> PgPool {
    PgPoolOptions::new()
        .max_connections(2)
        .connect(url)
        .await
        .unwrap()
}

/// Wait until no job is queued or running (bounded by a generous iteration count, not a time
/// assertion).
async fn wait_all_done(db: &PgPool, n: usize) {
    for _ in 0..12_000 {
        let row = sqlx::query(
            "SELECT COUNT(*) FILTER (WHERE status IN ('queued','running')) AS open, \
                    COUNT(*) AS total FROM jobs",
        )
        .fetch_one(db)
        .await
        .unwrap();
        let open: i64 = row.get("open");
        let total: i64 = row.get("total");
        if open == 0 && total as usize == n {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("jobs did not finish");
}

struct Done {
    id: String,
    status: String,
    attempts: i32,
    completed_by: Option<String>,
}

async fn jobs(db: &PgPool) -> Vec<Done> {
    sqlx::query("SELECT id::TEXT AS id, status, attempts, completed_by FROM jobs ORDER BY id")
        .fetch_all(db)
        .await
        .unwrap()
        .iter()
        .map(|r| Done {
            id: r.get("id"),
            status: r.get("status"),
            attempts: r.get("attempts"),
            completed_by: r.get("completed_by"),
        })
        .collect()
}

/// `<instance>-w<i>` → instance.
fn instance(worker: &str) -> &str {
    worker.rsplit_once("-w").map(|(i, _)| i).unwrap_or(worker)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_run_every_job_exactly_once() {
    pg::with_db(|url| async move {
        let dir = tempfile::tempdir().unwrap();
        let a = spawn(&url, &dir.path().join("a"), 1, "2");
        let b = spawn(&url, &dir.path().join("b"), 1, "2");
        let c = reqwest::Client::new();
        let n = 24;
        let mut ids = Vec::new();
        for i in 0..n {
            let base = if i % 2 == 0 { &a.base } else { &b.base };
            ids.push(submit(&c, base, &body(200)).await);
        }
        let pool = db(&url).await;
        wait_all_done(&pool, n).await;
        let done = jobs(&pool).await;
        assert_eq!(done.len(), n, "no job lost, none added");
        let mut instances = std::collections::HashSet::new();
        for id in &ids {
            let j = done
                .iter()
                .find(|j| &j.id == id)
                .unwrap_or_else(|| panic!("{id} lost"));
            assert_eq!(j.status, "succeeded", "{id}");
            assert_eq!(j.attempts, 1, "job {id} was started more than once");
            let by = j.completed_by.as_deref().unwrap();
            instances.insert(instance(by).to_string());
        }
        assert_eq!(instances.len(), 2, "both replicas ran jobs: {instances:?}");
        // every replica answers for every job (the store is shared)
        for base in [&a.base, &b.base] {
            let r: Value = c
                .get(format!("{base}/v1/jobs/{}", ids[0]))
                .bearer_auth(PLANNER)
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            assert_eq!(r["status"], "succeeded");
        }
        pool.close().await;
        drop((a, b));
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_one_replica_mid_job_and_the_other_takes_over() {
    pg::with_db(|url| async move {
        let dir = tempfile::tempdir().unwrap();
        let pool = db(&url).await;
        let c = reqwest::Client::new();
        // A alone first, so every lease seen now is A's
        let mut a = spawn(&url, &dir.path().join("a"), 1, "1.5");
        let n = 8;
        let heavy = json!({"task": default_task(), "strategy": "direct_global",
            "settings": {"direct_global": {"max_evaluations": 3000, "coarse_stride": 1}}});
        for _ in 0..n {
            submit(&c, &a.base, &heavy).await;
        }
        let mut a_instance = None;
        for _ in 0..2000 {
            let r = sqlx::query("SELECT lease_owner FROM jobs WHERE status = 'running'")
                .fetch_optional(&pool)
                .await
                .unwrap();
            if let Some(r) = r {
                let w: String = r.get("lease_owner");
                a_instance = Some(instance(&w).to_string());
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        let a_instance = a_instance.expect("replica A started a job");
        let b = spawn(&url, &dir.path().join("b"), 1, "1.5");
        // wait until A is mid-job again (B may have taken some by now), then SIGKILL it
        let mut victims: Vec<String> = Vec::new();
        for _ in 0..2000 {
            let rows = sqlx::query(
                "SELECT id::TEXT AS id FROM jobs WHERE status = 'running' AND lease_owner LIKE $1",
            )
            .bind(format!("{a_instance}-%"))
            .fetch_all(&pool)
            .await
            .unwrap();
            if !rows.is_empty() {
                a.child.kill().unwrap(); // SIGKILL
                a.child.wait().unwrap();
                break;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        // what A held when it died (read after the kill: it can no longer change)
        for r in sqlx::query(
            "SELECT id::TEXT AS id FROM jobs WHERE status = 'running' AND lease_owner LIKE $1",
        )
        .bind(format!("{a_instance}-%"))
        .fetch_all(&pool)
        .await
        .unwrap()
        {
            victims.push(r.get("id"));
        }
        assert!(!victims.is_empty(), "A was killed while holding a job");
        wait_all_done(&pool, n).await;
        let done = jobs(&pool).await;
        assert_eq!(done.len(), n);
        for j in &done {
            assert_eq!(j.status, "succeeded", "{}", j.id);
            let by = j.completed_by.as_deref().unwrap();
            if victims.contains(&j.id) {
                assert_eq!(
                    j.attempts, 2,
                    "the killed replica's job ran again once: {}",
                    j.id
                );
                assert_ne!(instance(by), a_instance, "taken over by the survivor");
            } else {
                assert_eq!(j.attempts, 1, "job {} started more than once", j.id);
            }
        }
        // the survivor lists every job
        let r: Value = c
            .get(format!("{}/v1/jobs?limit=100", b.base))
            .bearer_auth(PLANNER)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(r["items"].as_array().unwrap().len(), n);
        pool.close().await;
        drop(b);
    })
    .await;
}

/// Benchmark, by hand:
/// `REDRES_BENCH_JOBS=1000 cargo test -p redres-service --test replicas -- --ignored --nocapture bench`
/// N direct_global jobs (`max_evaluations` 200) on one replica with one worker, then on two
/// replicas with one worker each (the machine has two cores), one PostgreSQL.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn bench_direct_global_one_vs_two_replicas() {
    let n: usize = std::env::var("REDRES_BENCH_JOBS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let mut rates = Vec::new();
    for replicas in [1usize, 2] {
        let rate = std::sync::Arc::new(std::sync::Mutex::new(0.0));
        let out = rate.clone();
        pg::with_db(move |url| async move {
            let dir = tempfile::tempdir().unwrap();
            let rs: Vec<Replica> = (0..replicas)
                .map(|i| spawn(&url, &dir.path().join(i.to_string()), 1, "30"))
                .collect();
            let c = reqwest::Client::new();
            let pool = db(&url).await;
            let b = body(200);
            let t0 = Instant::now();
            for i in 0..n {
                submit(&c, &rs[i % replicas].base, &b).await;
            }
            wait_all_done(&pool, n).await;
            let secs = t0.elapsed().as_secs_f64();
            let done = jobs(&pool).await;
            assert!(done
                .iter()
                .all(|j| j.status == "succeeded" && j.attempts == 1));
            let r = n as f64 / secs;
            eprintln!("{replicas} replica(s) x 1 worker: {n} jobs in {secs:.1} s = {r:.2} jobs/s");
            *out.lock().unwrap() = r;
            pool.close().await;
            drop(rs);
        })
        .await;
        rates.push(*rate.lock().unwrap());
    }
    eprintln!("throughput ratio two/one = {:.2}", rates[1] / rates[0]);
}
