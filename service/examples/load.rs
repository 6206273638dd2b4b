//! A small load tool for the three service benchmarks of the planning-service issue:
//! - `evaluate`: `POST /v1/evaluate` on the default task, closed loop, N connections → req/s;
//! - `latency`: submit a small job and poll its plan, one at a time → submit-to-plan latency;
//! - `overload`: a server with a tiny queue, bursts of submits → latency of the 429 answers.
//!
//! It starts its own server on 127.0.0.1 (a temporary SQLite store; `--workers` threads) and
//! drives it over loopback. Run in release mode:
//! `cargo run --release -p redres-service --example load -- all`

use std::sync::Arc;
use std::time::{Duration, Instant};

use redres_service::config::Config;
use redres_service::server::{serve, AppState};
use serde_json::{json, Value};

const TOKEN: &str = "bench-planner";

/// A server under test; dropping it does not stop it, [`Server::stop`] does (and drains its
/// worker pool, so that no worker outlives the runtime when the tool exits).
struct Server {
    base: String,
    stop: tokio::sync::oneshot::Sender<()>,
    task: tokio::task::JoinHandle<()>,
    _dir: tempfile::TempDir,
}

impl Server {
    async fn stop(self) {
        let _ = self.stop.send(());
        let _ = self.task.await;
    }
}

async fn server(mut cfg: Config) -> Server {
    let dir = tempfile::tempdir().unwrap();
    cfg.data_dir = dir.path().to_path_buf();
    // at the end, requeue what still runs (the overload bench's long jobs) instead of waiting
    cfg.shutdown_grace_s = 0.5;
    cfg.apply_env(|k| (k == "REDRES_TOKENS").then(|| format!("admin:{TOKEN}")))
        .unwrap();
    let state = AppState::open(cfg).await.unwrap();
    let l = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", l.local_addr().unwrap());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        let _ = serve(l, state, async move {
            let _ = stopped.await;
        })
        .await;
    });
    Server {
        base,
        stop,
        task,
        _dir: dir,
    }
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    v[i]
}

async fn bench_evaluate(conns: usize, secs: f64) {
    let srv = server(Config::default()).await;
    let base = srv.base.clone();
    let task: Value = serde_json::from_str(redres_model::robot::DEFAULT_TASK_JSON).unwrap();
    let body = Arc::new(json!({"task": task,
        "carriage": {"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}}}));
    let c = reqwest::Client::new();
    // warm-up
    let r = c
        .post(format!("{base}/v1/evaluate"))
        .bearer_auth(TOKEN)
        .json(&*body)
        .send()
        .await
        .unwrap();
    let st = r.status();
    let bytes = r.bytes().await.unwrap().len();
    println!("evaluate warm-up: {st}, {bytes} bytes");
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let start = Instant::now();
    let mut tasks = Vec::new();
    for _ in 0..conns {
        let (c, base, body) = (c.clone(), base.clone(), body.clone());
        tasks.push(tokio::spawn(async move {
            let (mut ok, mut other) = (0u64, 0u64);
            while Instant::now() < end {
                let r = c
                    .post(format!("{base}/v1/evaluate"))
                    .bearer_auth(TOKEN)
                    .json(&*body)
                    .send()
                    .await
                    .unwrap();
                let s = r.status();
                let _ = r.bytes().await;
                if s == 200 {
                    ok += 1
                } else {
                    other += 1
                }
            }
            (ok, other)
        }));
    }
    let (mut ok, mut other) = (0, 0);
    for t in tasks {
        let (a, b) = t.await.unwrap();
        ok += a;
        other += b;
    }
    let el = start.elapsed().as_secs_f64();
    println!(
        "evaluate: {conns} connections, {el:.1} s: {ok} x 200, {other} other -> {:.0} req/s",
        ok as f64 / el
    );
    srv.stop().await;
}

async fn bench_latency(n: usize) {
    let cfg = Config {
        workers: Some(1),
        ..Config::default()
    };
    let srv = server(cfg).await;
    let base = srv.base.clone();
    let body = json!({"task": {"sample_period": 0.01, "waypoints": [
        {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 0.2, "pose": [0.08, -0.02, 0.01]}]},
        "strategy": "non_redundant"});
    let c = reqwest::Client::new();
    let mut lat = Vec::new();
    for i in 0..n + 10 {
        let t0 = Instant::now();
        let r = c
            .post(format!("{base}/v1/jobs"))
            .bearer_auth(TOKEN)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
        let a: Value = r.json().await.unwrap();
        let id = a["id"].as_str().unwrap().to_string();
        loop {
            let r = c
                .get(format!("{base}/v1/jobs/{id}/plan"))
                .bearer_auth(TOKEN)
                .send()
                .await
                .unwrap();
            let s = r.status();
            let _ = r.bytes().await;
            if s == 200 {
                break;
            }
            assert_eq!(s, 409, "plan of {id}");
        }
        if i >= 10 {
            lat.push(t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    let med = pct(&mut lat, 0.5);
    let p90 = pct(&mut lat, 0.9);
    println!("submit-to-plan (non_redundant, 21 samples, polling): n={n} median {med:.2} ms, p90 {p90:.2} ms");
    srv.stop().await;
}

async fn bench_overload(n: usize) {
    let cfg = Config {
        workers: Some(1),
        queue_capacity: 2,
        ..Config::default()
    };
    let srv = server(cfg).await;
    let base = srv.base.clone();
    let task: Value = serde_json::from_str(redres_model::robot::DEFAULT_TASK_JSON).unwrap();
    let body = Arc::new(json!({"task": task, "strategy": "direct_global",
        "settings": {"direct_global": {"max_evaluations": 10000000, "population": 200, "generations": 100000}}}));
    let c = reqwest::Client::new();
    // fill the queue
    for _ in 0..2 {
        let _ = c
            .post(format!("{base}/v1/jobs"))
            .bearer_auth(TOKEN)
            .json(&*body)
            .send()
            .await
            .unwrap();
    }
    let mut tasks = Vec::new();
    for _ in 0..8 {
        let (c, base, body) = (c.clone(), base.clone(), body.clone());
        tasks.push(tokio::spawn(async move {
            let mut lat = Vec::new();
            let mut codes = std::collections::BTreeMap::new();
            for _ in 0..n / 8 {
                let t0 = Instant::now();
                let r = c
                    .post(format!("{base}/v1/jobs"))
                    .bearer_auth(TOKEN)
                    .json(&*body)
                    .send()
                    .await
                    .unwrap();
                let s = r.status().as_u16();
                let _ = r.bytes().await;
                *codes.entry(s).or_insert(0u64) += 1;
                if s == 429 {
                    lat.push(t0.elapsed().as_secs_f64() * 1e3);
                }
            }
            (lat, codes)
        }));
    }
    let mut lat = Vec::new();
    let mut codes = std::collections::BTreeMap::new();
    for t in tasks {
        let (l, cs) = t.await.unwrap();
        lat.extend(l);
        for (k, v) in cs {
            *codes.entry(k).or_insert(0) += v;
        }
    }
    let p50 = pct(&mut lat, 0.5);
    let p99 = pct(&mut lat, 0.99);
    println!(
        "overload: 8 connections, statuses {codes:?}; 429 latency p50 {p50:.3} ms, p99 {p99:.3} ms"
    );
    srv.stop().await;
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map(String::as_str).unwrap_or("all");
    if matches!(what, "evaluate" | "all") {
        bench_evaluate(4, 10.0).await;
    }
    if matches!(what, "latency" | "all") {
        bench_latency(200).await;
    }
    if matches!(what, "overload" | "all") {
        bench_overload(4000).await;
    }
}
