//! Scale-out on PostgreSQL: real `redres serve` child processes sharing one database (a fresh
//! one per test, see `pg/mod.rs`).
//! - two replicas, jobs submitted to both: every job succeeds, started exactly once
//!   (`attempts` = 1), result stored by exactly one worker (`completed_by`), none lost;
//! - a replica SIGKILLed mid-job: after its lease expires the other replica takes the job over
//!   (`attempts` = 2, `completed_by` = the survivor) and every job still completes.
//!
//! - a study on two replicas: every child once, none lost, both replicas ran children and give
//!   the same results; a replica SIGKILLed mid-study: the study still completes (the killed
//!   replica's child taken over, `attempts` = 2).
//!
//! - the database killed under two replicas mid-study and restarted (a private PostgreSQL of the
//!   test's own): every answer during the outage is a prompt 503 or 429, the study completes with
//!   every child run once.
//!
//! The benchmarks (`#[ignore]`, run by hand) are at the end: N direct_global jobs, and an
//! N-point direct_global study, on one replica, then on two, over one PostgreSQL.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{default_task, tokens_env, PLANNER};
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
    crate::pg::with_db(|url| async move {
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
        // Exactly once each, by some replica; how the 24 split between the two is a race (one
        // replica may take them all on a busy machine), so it is not asserted.
        for id in &ids {
            let j = done
                .iter()
                .find(|j| &j.id == id)
                .unwrap_or_else(|| panic!("{id} lost"));
            assert_eq!(j.status, "succeeded", "{id}");
            assert_eq!(j.attempts, 1, "job {id} was started more than once");
            assert!(j.completed_by.is_some(), "job {id} has no completer");
        }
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
    crate::pg::with_db(|url| async move {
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
/// `REDRES_BENCH_JOBS=1000 cargo test -p redres-service --test it -- --ignored --nocapture replicas::bench`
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
        crate::pg::with_db(move |url| async move {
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

// ---------------------------------------------------------------- studies on two replicas

async fn submit_study(c: &reqwest::Client, base: &str, body: &Value) -> (String, u64) {
    let r = c
        .post(format!("{base}/v1/studies"))
        .bearer_auth(PLANNER)
        .json(body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202, "{}", r.text().await.unwrap_or_default());
    let a: Value = r.json().await.unwrap();
    (
        a["id"].as_str().unwrap().to_string(),
        a["total_jobs"].as_u64().unwrap(),
    )
}

async fn get_json(c: &reqwest::Client, url: String) -> Value {
    let r = c.get(url).bearer_auth(PLANNER).send().await.unwrap();
    assert_eq!(r.status(), 200);
    r.json().await.unwrap()
}

/// Poll a study until it is no longer running (bounded iterations, not a time assertion).
async fn wait_study(c: &reqwest::Client, base: &str, id: &str) -> Value {
    for _ in 0..12_000 {
        let s = get_json(c, format!("{base}/v1/studies/{id}")).await;
        if s["status"] != "running" {
            return s;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("study {id} did not finish");
}

fn study(points_c1: &[f64], points_c2: &[f64], settings: Value) -> Value {
    json!({"task": default_task(), "strategies": ["direct_global"], "settings": settings,
        "design": {"grid": {"c1": points_c1, "c2": points_c2}}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_run_a_study_no_job_twice_none_lost() {
    crate::pg::with_db(|url| async move {
        let dir = tempfile::tempdir().unwrap();
        let a = spawn(&url, &dir.path().join("a"), 1, "2");
        let b = spawn(&url, &dir.path().join("b"), 1, "2");
        let c = reqwest::Client::new();
        let body = study(
            &[0.0, 0.01, 0.02, 0.04],
            &[0.5, 0.7, 0.95, 1.2],
            json!({"direct_global": {"max_evaluations": 200}}),
        );
        let (id, total) = submit_study(&c, &a.base, &body).await;
        assert_eq!(total, 16);
        let s = wait_study(&c, &b.base, &id).await;
        assert_eq!(s["status"], "done", "{s}");
        assert_eq!(s["progress"]["by_status"]["succeeded"], 16, "{s}");
        let pool = db(&url).await;
        let done = jobs(&pool).await;
        assert_eq!(done.len(), 16, "no child lost, none added");
        // What the design guarantees: every child ran exactly once, by some replica. Which
        // replica takes how many is a race (the one that polls first may take all 16 on a busy
        // machine), so it is not asserted; the takeover test below shows the second replica
        // running children once the first is gone.
        for j in &done {
            assert_eq!(j.status, "succeeded", "{}", j.id);
            assert_eq!(j.attempts, 1, "child {} was started more than once", j.id);
            assert!(j.completed_by.is_some(), "child {} has no completer", j.id);
        }
        // both replicas give the same results table, one row per child, every one with numbers
        let ra = get_json(&c, format!("{}/v1/studies/{id}/results", a.base)).await;
        let rb = get_json(&c, format!("{}/v1/studies/{id}/results", b.base)).await;
        assert_eq!(ra["rows"], rb["rows"]);
        let rows = ra["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 16);
        let mut ids: Vec<&str> = rows.iter().map(|r| r["job_id"].as_str().unwrap()).collect();
        ids.sort();
        let mut want: Vec<&str> = done.iter().map(|j| j.id.as_str()).collect();
        want.sort();
        assert_eq!(ids, want);
        assert!(rows
            .iter()
            .all(|r| r["cost"].is_number() || r["feasible"] == false));
        pool.close().await;
        drop((a, b));
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_one_replica_mid_study_and_the_study_completes() {
    crate::pg::with_db(|url| async move {
        let dir = tempfile::tempdir().unwrap();
        let pool = db(&url).await;
        let c = reqwest::Client::new();
        let mut a = spawn(&url, &dir.path().join("a"), 1, "1.5");
        let body = study(
            &[0.0, 0.02, 0.04],
            &[0.5, 0.95],
            json!({"direct_global": {"max_evaluations": 3000, "coarse_stride": 1}}),
        );
        let (id, total) = submit_study(&c, &a.base, &body).await;
        assert_eq!(total, 6);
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
        let a_instance = a_instance.expect("replica A started a child");
        let b = spawn(&url, &dir.path().join("b"), 1, "1.5");
        for _ in 0..2000 {
            let rows =
                sqlx::query("SELECT id FROM jobs WHERE status = 'running' AND lease_owner LIKE $1")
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
        let victims: Vec<String> = sqlx::query(
            "SELECT id::TEXT AS id FROM jobs WHERE status = 'running' AND lease_owner LIKE $1",
        )
        .bind(format!("{a_instance}-%"))
        .fetch_all(&pool)
        .await
        .unwrap()
        .iter()
        .map(|r| r.get("id"))
        .collect();
        assert!(!victims.is_empty(), "A was killed while holding a child");
        let s = wait_study(&c, &b.base, &id).await;
        assert_eq!(s["status"], "done", "{s}");
        assert_eq!(s["progress"]["by_status"]["succeeded"], 6, "{s}");
        for j in jobs(&pool).await {
            assert_eq!(j.status, "succeeded", "{}", j.id);
            let by = j.completed_by.as_deref().unwrap();
            if victims.contains(&j.id) {
                assert_eq!(
                    j.attempts, 2,
                    "the killed replica's child ran again once: {}",
                    j.id
                );
                assert_ne!(instance(by), a_instance, "taken over by the survivor");
            } else {
                assert_eq!(j.attempts, 1, "child {} started more than once", j.id);
            }
        }
        let r = get_json(&c, format!("{}/v1/studies/{id}/results", b.base)).await;
        let rows = r["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 6);
        assert!(rows.iter().all(|r| r["status"] == "succeeded"));
        pool.close().await;
        drop(b);
    })
    .await;
}

/// Benchmark, by hand:
/// `REDRES_BENCH_POINTS=1000 cargo test --release -p redres-service --test it -- --ignored --nocapture replicas::bench_study`
/// One Latin-hypercube study of N points (c1, c2, c5 varied), `direct_global` with its default
/// settings, on one replica with one worker, then on two replicas with one worker each over one
/// PostgreSQL (a replica stands for a one-core machine; the machine has two cores). Time from
/// `POST /v1/studies` to the study done. `REDRES_BENCH_LAYOUTS=1x2,2x1` compares one replica
/// with two workers against two replicas instead (same cores: the shared-store overhead).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn bench_study_direct_global_one_vs_two_replicas() {
    let n: u64 = std::env::var("REDRES_BENCH_POINTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let layouts: Vec<(usize, usize)> = match std::env::var("REDRES_BENCH_LAYOUTS").ok().as_deref() {
        // e.g. "1x1,2x1": replicas x workers
        Some(s) => s
            .split(',')
            .filter_map(|p| p.split_once('x'))
            .map(|(r, w)| (r.parse().unwrap(), w.parse().unwrap()))
            .collect(),
        None => vec![(1, 1), (2, 1)],
    };
    let mut rates = Vec::new();
    for (replicas, workers) in layouts.clone() {
        let rate = std::sync::Arc::new(std::sync::Mutex::new(0.0));
        let out = rate.clone();
        crate::pg::with_db(move |url| async move {
            let dir = tempfile::tempdir().unwrap();
            let rs: Vec<Replica> = (0..replicas)
                .map(|i| spawn(&url, &dir.path().join(i.to_string()), workers, "30"))
                .collect();
            let c = reqwest::Client::new();
            let body = json!({"task": default_task(), "strategies": ["direct_global"],
                "design": {"latin_hypercube": {"points": n, "seed": 1,
                    "ranges": {"c1": [0.0, 0.05], "c2": [0.5, 1.0], "c5": [0.0, 0.02]}}}});
            let t0 = Instant::now();
            let (id, total) = submit_study(&c, &rs[0].base, &body).await;
            let created = t0.elapsed().as_secs_f64();
            assert_eq!(total, n);
            let s = wait_study(&c, &rs[replicas - 1].base, &id).await;
            let secs = t0.elapsed().as_secs_f64();
            assert_eq!(s["progress"]["by_status"]["succeeded"], n, "{s}");
            let pool = db(&url).await;
            let done = jobs(&pool).await;
            assert!(done.iter().all(|j| j.status == "succeeded" && j.attempts == 1));
            let t1 = Instant::now();
            let r = get_json(&c, format!("{}/v1/studies/{id}/results", rs[0].base)).await;
            let results_ms = t1.elapsed().as_secs_f64() * 1e3;
            let front = r["pareto"].as_array().unwrap().len();
            let rate = n as f64 / secs;
            eprintln!(
                "{replicas} replica(s) x {workers} worker(s): {n} points in {secs:.1} s = {rate:.2} jobs/s \
                 (create {:.0} ms, results {results_ms:.0} ms, Pareto front {front} points)",
                created * 1e3
            );
            *out.lock().unwrap() = rate;
            pool.close().await;
            drop(rs);
        })
        .await;
        rates.push(*rate.lock().unwrap());
    }
    if rates.len() == 2 {
        eprintln!(
            "throughput ratio {:?} / {:?} = {:.2}",
            layouts[1],
            layouts[0],
            rates[1] / rates[0]
        );
    }
}

// ---------------------------------------------------------------- a store outage

/// A PostgreSQL server of this test's own: its own data directory and port, started with
/// `initdb`/`pg_ctl` from the Debian packages (as the `postgres` user when the test runs as
/// root, which PostgreSQL refuses), stopped and removed when dropped.
struct PrivatePg {
    dir: tempfile::TempDir,
    bin: std::path::PathBuf,
    port: u16,
}

impl PrivatePg {
    fn run(&self, tool: &str, args: &[&str]) -> std::process::Output {
        let exe = self.bin.join(tool);
        // SAFETY: geteuid has no preconditions and no effects
        let as_root = unsafe { libc::geteuid() } == 0;
        let mut cmd = if as_root {
            let mut c = Command::new("runuser");
            c.args(["-u", "postgres", "--"]).arg(&exe);
            c
        } else {
            Command::new(&exe)
        };
        cmd.args(args).output().unwrap()
    }

    fn data(&self) -> String {
        self.dir.path().join("data").display().to_string()
    }

    fn start() -> PrivatePg {
        let bin = std::fs::read_dir("/usr/lib/postgresql")
            .expect("PostgreSQL server binaries in /usr/lib/postgresql/*/bin")
            .filter_map(|e| e.ok())
            .map(|e| e.path().join("bin"))
            .find(|p| p.join("initdb").exists())
            .expect("initdb");
        let dir = tempfile::tempdir().unwrap();
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let _ = Command::new("chown")
            .args(["-R", "postgres:postgres"])
            .arg(dir.path())
            .status();
        let pg = PrivatePg { dir, bin, port };
        let out = pg.run(
            "initdb",
            &[
                "-D",
                &pg.data(),
                "-A",
                "trust",
                "-U",
                "postgres",
                "--no-sync",
            ],
        );
        assert!(out.status.success(), "initdb: {out:?}");
        pg.up();
        pg
    }

    fn up(&self) {
        let opts = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1",
            self.port,
            self.dir.path().display()
        );
        let log = self.dir.path().join("log").display().to_string();
        let out = self.run(
            "pg_ctl",
            &["-D", &self.data(), "-o", &opts, "-l", &log, "-w", "start"],
        );
        assert!(out.status.success(), "pg_ctl start: {out:?}");
    }

    /// Stop at once, as a crash would: no checkpoint, connections cut.
    fn kill(&self) {
        let out = self.run(
            "pg_ctl",
            &["-D", &self.data(), "-m", "immediate", "-w", "stop"],
        );
        assert!(out.status.success(), "pg_ctl stop: {out:?}");
    }

    fn url(&self) -> String {
        format!("postgres://postgres@127.0.0.1:{}/postgres", self.port)
    }
}

impl Drop for PrivatePg {
    fn drop(&mut self) {
        let _ = self.run("pg_ctl", &["-D", &self.data(), "-m", "immediate", "stop"]);
    }
}

/// The database goes away under two replicas in the middle of a study, then comes back. While
/// it is down every answer that needs it is a prompt 503 (or 429) with `Retry-After`, and
/// `/readyz` says not ready; once it is back the workers resume by themselves and the study
/// completes with every child run once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_store_outage_fails_fast_and_the_study_completes() {
    let pg = PrivatePg::start();
    let url = pg.url();
    let dir = tempfile::tempdir().unwrap();
    // leases far longer than the outage: no child is taken over, so each runs once
    let a = spawn(&url, &dir.path().join("a"), 1, "30");
    let b = spawn(&url, &dir.path().join("b"), 1, "30");
    let c = reqwest::Client::builder()
        .timeout(Duration::from_secs(10))
        .build()
        .unwrap();
    let body = study(
        &[0.0, 0.01, 0.02, 0.04],
        &[0.5, 0.95],
        json!({"direct_global": {"max_evaluations": 1500, "coarse_stride": 1}}),
    );
    let (id, total) = submit_study(&c, &a.base, &body).await;
    assert_eq!(total, 8);
    // wait until the study is under way (some child done or running), then cut the database
    for _ in 0..2000 {
        let s = get_json(&c, format!("{}/v1/studies/{id}", a.base)).await;
        if s["progress"]["by_status"]["running"].as_u64().unwrap_or(0) > 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    pg.kill();
    let mut answers = Vec::new();
    let outage = Instant::now();
    while outage.elapsed() < Duration::from_secs(4) {
        for base in [&a.base, &b.base] {
            let reqs = [
                c.get(format!("{base}/v1/studies/{id}"))
                    .bearer_auth(PLANNER),
                c.get(format!("{base}/readyz")),
                c.post(format!("{base}/v1/jobs"))
                    .bearer_auth(PLANNER)
                    .json(&body_small()),
            ];
            for r in reqs {
                let t = Instant::now();
                let resp = r.send().await.expect("an answer, not a hang");
                let took = t.elapsed();
                let status = resp.status().as_u16();
                let retry = resp.headers().get("retry-after").is_some();
                let text = resp.text().await.unwrap_or_default();
                answers.push((status, took, retry, text));
            }
        }
    }
    pg.up();
    for (status, took, retry, text) in &answers {
        assert!(
            took < &Duration::from_secs(2),
            "an answer during the outage took {took:?}: {status} {text}"
        );
        assert!(
            *status == 503 || *status == 429,
            "during the outage: {status} {text}"
        );
        assert!(retry, "{status} without Retry-After: {text}");
    }
    assert!(answers.len() >= 6, "{} answers", answers.len());
    let s = wait_study(&c, &b.base, &id).await;
    assert_eq!(s["status"], "done", "{s}");
    assert_eq!(s["progress"]["by_status"]["succeeded"], 8, "{s}");
    let pool = db(&url).await;
    let done = jobs(&pool).await;
    assert_eq!(done.len(), 8, "no child lost, none added: {}", done.len());
    for j in &done {
        assert_eq!(j.status, "succeeded", "{}", j.id);
        assert_eq!(j.attempts, 1, "child {} was started more than once", j.id);
    }
    let r = c
        .get(format!("{}/readyz", a.base))
        .send()
        .await
        .unwrap()
        .status();
    assert_eq!(r, 200, "ready again once the database is back");
    pool.close().await;
    drop((a, b));
}

fn body_small() -> Value {
    json!({"task": crate::common::small_task(), "strategy": "local"})
}
