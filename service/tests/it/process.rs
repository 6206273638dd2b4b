//! The service as a child process: SIGKILL with jobs queued and running, restart on the same
//! data directory, and every accepted job is listed again and completes; SIGTERM drains
//! gracefully and loses no record.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use crate::common::*;
use serde_json::{json, Value};

struct Proc {
    child: Child,
    base: String,
}

fn spawn(data: &Path, workers: usize) -> Proc {
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["serve", "--bind", "127.0.0.1:0", "--data-dir"])
        .arg(data)
        .env("REDRES_TOKENS", tokens_env())
        .env("REDRES_WORKERS", workers.to_string())
        .env("REDRES_SHUTDOWN_GRACE_S", "10")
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
    Proc { child, base }
}

async fn list_all(c: &reqwest::Client, base: &str) -> Vec<Value> {
    let mut out = Vec::new();
    let mut url = format!("{base}/v1/jobs?limit=200");
    loop {
        let page: Value = c
            .get(&url)
            .bearer_auth(READER)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        out.extend(page["items"].as_array().unwrap().iter().cloned());
        match page["next_cursor"].as_str() {
            Some(cur) => url = format!("{base}/v1/jobs?limit=200&cursor={cur}"),
            None => return out,
        }
    }
}

async fn submit_many(c: &reqwest::Client, base: &str, n: usize, body: &Value) -> Vec<String> {
    let mut ids = Vec::new();
    for _ in 0..n {
        let r = c
            .post(format!("{base}/v1/jobs"))
            .bearer_auth(PLANNER)
            .json(body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
        let a: Value = r.json().await.unwrap();
        ids.push(a["id"].as_str().unwrap().to_string());
    }
    ids
}

async fn wait_all_terminal(c: &reqwest::Client, base: &str, ids: &[String]) -> Vec<Value> {
    for _ in 0..1200 {
        let jobs = list_all(c, base).await;
        let done = ids.iter().all(|id| {
            jobs.iter().any(|j| {
                j["id"] == id.as_str()
                    && ["succeeded", "failed", "cancelled"].contains(&j["status"].as_str().unwrap())
            })
        });
        if done {
            return jobs;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("jobs did not finish after restart");
}

fn heavy() -> Value {
    // a few hundred milliseconds to seconds of solving each
    json!({"task": default_task(), "strategy": "direct_global",
        "settings": {"direct_global": {"max_evaluations": 400}}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_with_jobs_queued_and_running_then_restart_finds_and_finishes_them() {
    let dir = tempfile::tempdir().unwrap();
    let c = reqwest::Client::new();
    let mut p = spawn(dir.path(), 1);
    let ids = submit_many(&c, &p.base, 6, &heavy()).await;
    // wait until one is running (the others are queued)
    let mut running = None;
    for _ in 0..500 {
        let jobs = list_all(&c, &p.base).await;
        if let Some(j) = jobs.iter().find(|j| j["status"] == "running") {
            running = Some(j["id"].as_str().unwrap().to_string());
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let before = list_all(&c, &p.base).await;
    p.child.kill().unwrap(); // SIGKILL
    p.child.wait().unwrap();
    let queued_before = before.iter().filter(|j| j["status"] == "queued").count();
    eprintln!("at SIGKILL: running {running:?}, queued {queued_before}");

    let mut p = spawn(dir.path(), 1);
    let after = list_all(&c, &p.base).await;
    for id in &ids {
        assert!(
            after.iter().any(|j| j["id"] == id.as_str()),
            "job {id} lost after SIGKILL"
        );
    }
    let done = wait_all_terminal(&c, &p.base, &ids).await;
    if let Some(r) = running {
        let j = done.iter().find(|j| j["id"] == r.as_str()).unwrap();
        // it was started again after the restart
        assert!(j["attempts"].as_u64().unwrap() >= 2, "{j}");
    }
    for id in &ids {
        let j = done.iter().find(|j| j["id"] == id.as_str()).unwrap();
        assert_ne!(j["error"]["code"], "abandoned", "{j}");
    }
    // issue 25: `progress` is written one way, a JSON float (`1.0`, `0.0`), before the SIGKILL
    // (live and stored values) and after the restart (read back from SQLite): serde_json reads
    // `1` as an integer, `1.0` as a float
    for j in before.iter().chain(&after).chain(&done) {
        assert!(
            j["progress"].is_f64(),
            "progress not written as a float: {j}"
        );
    }
    p.child.kill().unwrap();
    p.child.wait().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_drains_and_loses_no_record() {
    let dir = tempfile::tempdir().unwrap();
    let c = reqwest::Client::new();
    let mut p = spawn(dir.path(), 1);
    let ids = submit_many(&c, &p.base, 4, &heavy()).await;
    tokio::time::sleep(Duration::from_millis(100)).await;
    let pid = p.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let status = p.child.wait().unwrap();
    assert!(status.success(), "exit status after SIGTERM: {status:?}");
    let mut p = spawn(dir.path(), 1);
    let after = list_all(&c, &p.base).await;
    for id in &ids {
        let j = after
            .iter()
            .find(|j| j["id"] == id.as_str())
            .unwrap_or_else(|| panic!("job {id} lost"));
        // nothing is left half-running: finished, or back in the queue
        assert_ne!(j["error"]["code"], "abandoned", "{j}");
    }
    wait_all_terminal(&c, &p.base, &ids).await;
    p.child.kill().unwrap();
    p.child.wait().unwrap();
}
