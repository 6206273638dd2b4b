//! Issue 6's, 10's and 12's must-show, end to end through real processes on loopback:
//! `redres serve` (temp data dir, dev tokens) over HTTPS with a certificate from a lab CA made
//! by this test, `redres-rig-sim` serving cannelloni TCP (strict per maxon's documents: mapping,
//! access and range aborts, commissioned encoder setting), and `redres-agent run --once` that
//! trusts the lab CA (`ca_file`) and reaches the rig over cannelloni TCP.
//!
//! 0. An agent without the lab CA refuses the service's certificate: its lease fails with an
//!    error that names the certificate problem, and it never leases the job.
//! 1. The default task's `two_stage` job is submitted, approved for `rig-1`, leased and executed
//!    by the agent on a commissioned rig: the record comes back (`GET /v1/jobs/{id}/executions`,
//!    typed as redres-api's `ExecutionList`) as `completed`, for the approved digest, with
//!    measured positions and currents of all six drives that follow the plan from t = 0 within
//!    6 qc (θ) and 100 qc (ζ); the agent's own tracking report agrees with this test's
//!    independent check within 10 %. The rig's own SDO log shows no abort.
//! 2. A second approved job, with an agent whose rig limits the plan exceeds: refused, recorded
//!    as `refused`, and a bus sniffer (a second cannelloni client on the same simulated bus) saw
//!    no frame of the agent. 2b: a rig whose node 4 is factory-fresh (500 encoder pulses):
//!    `refused` naming node, object and values, with SDO reads only.
//! 3. A third job on a rig with an injected drive fault: quick stop of all six drives (seen on
//!    the bus by the sniffer), a `failed` record naming the cause, all six confirmed still.
//! 4. A fourth on a rig whose node 5 falls silent (heartbeat loss): quick stop, `failed` record
//!    naming node 5.
//! 5. A fifth with a following error on node 4: quick stop, `failed` naming 0x8611, all six
//!    confirmed still.
//!
//! Real time on a shared machine: the loss detectors are relaxed (heartbeat 500 ms, 100 missed
//! TPDOs, 60 records queued), and the tracking check does not assume that either process runs on
//! time. The rig latches a sample somewhere between the SYNC the agent sent (`t`) and the moment
//! the agent received the answer (`received`, in the record); a descheduled rig latches late and
//! the window grows with it. The drives' clock starts when the rig takes the start frame, one
//! unknown delay for all six drives, which the check fits. No test asserts a duration; nextest
//! runs this test alone (`.config/nextest.toml`).

use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use redres_agent::config::{AgentConfig, TransportConfig};
use redres_api::{Execution, ExecutionList, ExecutionStatus, Job, JobStatus};
use redres_canopen::cannelloni::CannelloniTransport;
use redres_canopen::{CanFrame, Transport};
use redres_e2e::{binary, default_files};
use serde_json::{json, Value};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

const PLANNER: &str = "e2e-planner-token";
const APPROVER: &str = "e2e-approver-token";
const AGENT: &str = "e2e-agent-token";
const READER: &str = "e2e-reader-token";
const RIG: &str = "rig-1";

/// Position tolerance of the tracking check, quad counts (motor side): θ axes. 6 qc = 2.6 mrad
/// at the output (4096 qc/rev, N = 3.5). Measured in the sample windows: ≤ 1.6 qc, also with
/// four busy loops on the two cores (SYNC-to-answer latency then up to 22 ms).
const TOL_THETA_QC: f64 = 6.0;
/// Position tolerance of the tracking check, quad counts (motor side): ζ axes. 100 qc =
/// 70 µm of carriage travel (K = 10 mm), issue 10's bound for a drive whose trajectory is the
/// plan's from t = 0 (PVT records as segment end points). At the SYNC time alone samples can
/// be off by thousands of qc under load: at 0.2 m/s one millisecond is 287 qc.
const TOL_ZETA_QC: f64 = 100.0;
/// The agent's own tracking report (per axis, on the drives' clock) must agree with this
/// test's independent check within this fraction (plus `REPORT_AGREEMENT_QC`).
const REPORT_AGREEMENT: f64 = 0.10;
/// Plus two quad counts: at a few counts the figures are at the position quantum (whole
/// counts), and the agent measures against its PVT segments while this test measures against
/// the plan's own samples (seen at the same clock fit: 7.3 against 8.5 qc, 2.5 against 4.1 qc).
const REPORT_AGREEMENT_QC: f64 = 2.0;
/// Final point: every axis ends within this of the plan's last sample, qc (timing-free).
const TOL_FINAL_QC: f64 = 20.0;
/// The rig's drive cycle, s. When it answers a SYNC its motion state is that of its last 1 ms
/// tick, up to one cycle before it read the SYNC, so each sample's window opens one cycle early.
const CYCLE_S: f64 = 0.001;
/// Largest delay between the agent sending the group start frame and the rig taking it that
/// the fit considers, s. The fit starts one drive cycle below zero: a drive takes the start
/// frame at its next cycle and that cycle already advances the interpolation by one cycle, so
/// its plan clock may run up to one cycle ahead of the frame's arrival.
const START_LATENCY_MAX_S: f64 = 0.1;

/// One drive's measured samples during the plan, against its planned column.
struct Track {
    input: u8,
    unit: &'static str,
    /// qc per rad or per m.
    scale: f64,
    /// Tolerance, qc.
    tol: f64,
    /// Planned position at the plan's sample times (θ unwrapped).
    col: Vec<f64>,
    /// SYNC times of the samples, s since the agent sent the start frame.
    t: Vec<f64>,
    /// When the agent received each sample, same clock.
    rx: Vec<f64>,
    /// Measured positions, rad or m.
    pos: Vec<f64>,
    fin_err: f64,
    max_i: f64,
}

impl Track {
    /// Largest distance, rad or m, between a measured sample and the planned positions over the
    /// instants the drive may have latched it: from one drive cycle before its SYNC to its
    /// reception, on the drives' clock (which started `start` s after the agent's t = 0).
    fn worst_in_window(&self, t_grid: &[f64], start: f64) -> f64 {
        self.t
            .iter()
            .zip(&self.rx)
            .zip(&self.pos)
            .map(|((&t, &rx), &p)| {
                let (lo, hi) = planned_range(t_grid, &self.col, t - start - CYCLE_S, rx - start);
                (lo - p).max(p - hi).max(0.0)
            })
            .fold(0.0f64, f64::max)
    }
}

/// A child process killed when dropped (also when the test panics).
struct Proc {
    _child: Child,
}

/// Starts `bin args` with `env`, waits for a stdout line starting with `prefix` and returns
/// the rest of that line.
async fn start(bin: &str, args: &[&str], env: &[(&str, &str)], prefix: &str) -> (Proc, String) {
    let mut cmd = Command::new(binary(bin));
    cmd.args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .kill_on_drop(true);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap_or_else(|e| panic!("spawn {bin}: {e}"));
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let line = tokio::time::timeout(Duration::from_secs(60), async {
        while let Some(l) = lines.next_line().await.unwrap() {
            if let Some(rest) = l.strip_prefix(prefix) {
                return rest.trim().to_string();
            }
        }
        panic!("{bin} exited before printing {prefix:?}");
    })
    .await
    .unwrap_or_else(|_| panic!("{bin} did not print {prefix:?} within 60 s"));
    // Keep draining stdout so the child never blocks on a full pipe.
    tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
    (Proc { _child: child }, line)
}

struct Api {
    base: String,
    http: reqwest::Client,
    /// The lab CA that signed the service's certificate (PEM file), for the agents.
    ca_file: std::path::PathBuf,
}

/// A lab CA and a server certificate for 127.0.0.1 / localhost signed by it, written as PEM
/// files into `dir`: (CA, certificate, key) paths.
fn lab_ca_and_server_cert(
    dir: &std::path::Path,
) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, KeyPair};
    let ca_key = KeyPair::generate().unwrap();
    let mut p = CertificateParams::new(Vec::<String>::new()).unwrap();
    p.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    p.distinguished_name
        .push(DnType::CommonName, "redres e2e lab CA");
    let ca = p.self_signed(&ca_key).unwrap();
    let key = KeyPair::generate().unwrap();
    let mut p =
        CertificateParams::new(vec!["127.0.0.1".to_string(), "localhost".to_string()]).unwrap();
    p.distinguished_name
        .push(DnType::CommonName, "redres e2e service");
    let cert = p.signed_by(&key, &ca, &ca_key).unwrap();
    let paths = (
        dir.join("lab-ca.crt"),
        dir.join("server.crt"),
        dir.join("server.key"),
    );
    std::fs::write(&paths.0, ca.pem()).unwrap();
    std::fs::write(&paths.1, cert.pem()).unwrap();
    std::fs::write(&paths.2, key.serialize_pem()).unwrap();
    paths
}

impl Api {
    async fn call(
        &self,
        method: &str,
        path: &str,
        token: &str,
        body: Option<Value>,
    ) -> (u16, Value) {
        let url = format!("{}{path}", self.base);
        let rb = match method {
            "GET" => self.http.get(url),
            _ => self.http.post(url),
        }
        .bearer_auth(token);
        let rb = match body {
            Some(b) => rb.json(&b),
            None => rb,
        };
        let r = rb.send().await.unwrap();
        let st = r.status().as_u16();
        let text = r.text().await.unwrap();
        (st, serde_json::from_str(&text).unwrap_or(Value::Null))
    }

    /// Submits the default task with `two_stage`, waits for the plan, approves it for `RIG`;
    /// returns the job id and the approved digest.
    async fn approved_two_stage_job(&self) -> (uuid::Uuid, String) {
        let (_, task_path) = default_files();
        let task: Value =
            serde_json::from_str(&std::fs::read_to_string(task_path).unwrap()).unwrap();
        let (st, acc) = self
            .call(
                "POST",
                "/v1/jobs",
                PLANNER,
                Some(json!({"task": task, "strategy": "two_stage"})),
            )
            .await;
        assert_eq!(st, 202, "{acc}");
        let acc: redres_api::Accepted = serde_json::from_value(acc).unwrap();
        let deadline = Instant::now() + Duration::from_secs(120);
        loop {
            let (st, v) = self
                .call("GET", &format!("/v1/jobs/{}", acc.id), READER, None)
                .await;
            assert_eq!(st, 200, "{v}");
            let job: Job = serde_json::from_value(v).unwrap();
            match job.status {
                JobStatus::Succeeded => {
                    assert_eq!(job.feasible, Some(true));
                    break;
                }
                s if s.is_terminal() => panic!("job {}: {s}: {:?}", acc.id, job.error),
                _ => {}
            }
            assert!(
                Instant::now() < deadline,
                "job {} not planned in 120 s",
                acc.id
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let (st, a) = self
            .call(
                "POST",
                &format!("/v1/jobs/{}/approval", acc.id),
                APPROVER,
                Some(json!({"rig": RIG})),
            )
            .await;
        assert_eq!(st, 200, "{a}");
        let a: redres_api::Approval = serde_json::from_value(a).unwrap();
        (acc.id, a.plan_sha256)
    }

    async fn executions(&self, job: uuid::Uuid) -> Vec<Execution> {
        let (st, v) = self
            .call("GET", &format!("/v1/jobs/{job}/executions"), READER, None)
            .await;
        assert_eq!(st, 200, "{v}");
        serde_json::from_value::<ExecutionList>(v).unwrap().items
    }
}

/// Every frame seen on the simulated bus by a second cannelloni client, with its arrival time.
type Seen = Arc<Mutex<Vec<(Instant, CanFrame)>>>;

async fn sniff(addr: &str) -> Seen {
    let t = CannelloniTransport::connect(addr.parse().unwrap())
        .await
        .unwrap();
    let seen: Seen = Arc::default();
    let s = seen.clone();
    tokio::spawn(async move {
        while let Ok(f) = t.recv().await {
            s.lock().unwrap().push((Instant::now(), f));
        }
    });
    seen
}

/// COB-IDs only the agent (the CANopen master) sends: NMT, SYNC, PVT RPDOs, the group
/// controlword, SDO requests, the agent's heartbeat.
fn from_agent(f: &CanFrame) -> bool {
    let id = f.id();
    id == 0x000
        || id == 0x080
        || (0x201..=0x27F).contains(&id)
        || id == 0x37F
        || (0x601..=0x67F).contains(&id)
        || id == 0x77F
}

fn agent_config(api: &Api, rig_sim: &str) -> AgentConfig {
    let mut c = AgentConfig::example();
    c.service_url = api.base.clone();
    c.ca_file = Some(api.ca_file.to_str().unwrap().to_string());
    c.token = AGENT.to_string();
    c.rig = RIG.to_string();
    c.poll_interval_ms = 100;
    c.transport = TransportConfig::Cannelloni {
        address: rig_sim.to_string(),
    };
    // Real time on a shared 2-core machine: scheduling stalls of the processes must not read
    // as a lost drive (the virtual-clock tests in clients/agent keep the tight defaults).
    // A stall of up to ~0.5 s is tolerated: 500 ms heartbeat timeout, 100 missed TPDOs (5 ms
    // SYNC), the drives' consumer of the agent's heartbeat at 2 s, and 60 PVT records (300 ms)
    // queued ahead in every drive.
    c.timing.heartbeat_timeout_ms = 500;
    c.timing.max_missed_tpdos = 100;
    c.timing.master_heartbeat_timeout_ms = 2000;
    c.timing.prefill = 60;
    c
}

/// Runs `redres-agent run --once` with `cfg` until it logs a failed lease; returns that line.
/// (A lease that fails is retried, as during an outage, so the agent is stopped here.)
async fn agent_lease_error(dir: &std::path::Path, cfg: &AgentConfig) -> String {
    let path = dir.join("untrusting.toml");
    std::fs::write(&path, toml::to_string(cfg).unwrap()).unwrap();
    let mut child = Command::new(binary("redres-agent"))
        .args(["run", "--once", "--config", path.to_str().unwrap()])
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let line = tokio::time::timeout(Duration::from_secs(60), async {
        while let Some(l) = lines.next_line().await.unwrap() {
            if l.contains("lease failed") {
                return l;
            }
        }
        panic!("the agent exited without a failed lease");
    })
    .await
    .expect("no failed lease within 60 s");
    child.kill().await.unwrap();
    line
}

/// Runs `redres-agent run --once` with `cfg` until it exits; returns its stderr.
async fn run_agent(dir: &std::path::Path, name: &str, cfg: &AgentConfig) -> String {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml::to_string(cfg).unwrap()).unwrap();
    let out = tokio::time::timeout(
        Duration::from_secs(90),
        Command::new(binary("redres-agent"))
            .args(["run", "--once", "--config", path.to_str().unwrap()])
            .env("RUST_LOG", "info")
            .kill_on_drop(true)
            .output(),
    )
    .await
    .expect("agent did not finish within 90 s")
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "agent {name} failed: {err}");
    // its log goes to a pipe, not a terminal: no colour codes
    assert!(
        !err.contains('\u{1b}'),
        "colour codes in agent {name}'s piped log: {err}"
    );
    err
}

/// Unwraps an angle column (jumps of more than π are 2π wraps), independently of the agent.
fn unwrap(col: &mut [f64]) {
    let pi = std::f64::consts::PI;
    for k in 1..col.len() {
        while col[k] - col[k - 1] > pi {
            col[k] -= 2.0 * pi;
        }
        while col[k] - col[k - 1] < -pi {
            col[k] += 2.0 * pi;
        }
    }
}

/// Planned position of input `j` (0..6) at time `t` (linear between samples, clamped).
fn planned(t_grid: &[f64], col: &[f64], t: f64) -> f64 {
    if t <= t_grid[0] {
        return col[0];
    }
    let n = t_grid.len();
    if t >= t_grid[n - 1] {
        return col[n - 1];
    }
    let k = t_grid.partition_point(|&x| x <= t) - 1;
    let s = (t - t_grid[k]) / (t_grid[k + 1] - t_grid[k]);
    col[k] + s * (col[k + 1] - col[k])
}

/// Smallest and largest planned position over [a, b] (the plan linear between samples, so the
/// extremes are at the ends or at sample times inside).
fn planned_range(t_grid: &[f64], col: &[f64], a: f64, b: f64) -> (f64, f64) {
    let (pa, pb) = (planned(t_grid, col, a), planned(t_grid, col, b));
    let (mut lo, mut hi) = (pa.min(pb), pa.max(pb));
    let from = t_grid.partition_point(|&x| x <= a);
    for k in from..t_grid.len() {
        if t_grid[k] >= b {
            break;
        }
        lo = lo.min(col[k]);
        hi = hi.max(col[k]);
    }
    (lo, hi)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn service_agent_and_rig_sim_execute_refuse_and_fail_over_cannelloni_tcp() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let tokens = format!("planner:{PLANNER},approver:{APPROVER},agent:{AGENT},reader:{READER}");
    let (ca_file, cert, key) = lab_ca_and_server_cert(dir.path());
    let (_service, base) = start(
        "redres",
        &[
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--data-dir",
            data.to_str().unwrap(),
            "--tls-cert",
            cert.to_str().unwrap(),
            "--tls-key",
            key.to_str().unwrap(),
        ],
        &[("REDRES_TOKENS", &tokens), ("RUST_LOG", "warn")],
        "listening on ",
    )
    .await;
    assert!(base.starts_with("https://"), "{base}");
    let ca = reqwest::Certificate::from_pem(&std::fs::read(&ca_file).unwrap()).unwrap();
    let api = Api {
        base,
        http: reqwest::Client::builder()
            .add_root_certificate(ca)
            .build()
            .unwrap(),
        ca_file,
    };
    let sdo_log = dir.path().join("sdo.jsonl");
    let rig_events_log = dir.path().join("rig-events.jsonl");
    let (_rig, rig_addr) = start(
        "redres-rig-sim",
        &[
            "--listen",
            "127.0.0.1:0",
            "--commissioned",
            "--sdo-log",
            sdo_log.to_str().unwrap(),
            "--event-log",
            rig_events_log.to_str().unwrap(),
        ],
        &[("RUST_LOG", "warn")],
        "listening ",
    )
    .await;
    let seen = sniff(&rig_addr).await;

    // --- 0. an agent without the lab CA refuses the service's certificate --------------------
    let (job, sha) = api.approved_two_stage_job().await;
    let mut untrusting = agent_config(&api, &rig_addr);
    untrusting.ca_file = None;
    let refusal = agent_lease_error(dir.path(), &untrusting).await;
    assert!(
        refusal.contains("certificate") && refusal.contains("ca_file"),
        "{refusal}"
    );
    assert!(
        api.executions(job).await.is_empty(),
        "nothing was leased or run"
    );

    // --- 1. the default two-stage plan, executed --------------------------------------------
    let cfg = agent_config(&api, &rig_addr);
    let log = run_agent(dir.path(), "ok", &cfg).await;
    assert!(
        log.contains("job leased") || log.contains(&job.to_string()),
        "{log}"
    );
    let recs = api.executions(job).await;
    assert_eq!(recs.len(), 1, "one final record");
    let e = &recs[0];
    assert_eq!(
        e.report.status,
        ExecutionStatus::Completed,
        "{:#?}",
        e.report.events
    );
    assert_eq!(e.report.rig, RIG);
    assert_eq!(e.report.plan_sha256, sha, "the record answers the approval");
    assert!(e.recorded_by.starts_with("agent-"), "{}", e.recorded_by);
    assert!(e
        .report
        .events
        .iter()
        .all(|ev| ev.kind != "refused" && ev.kind != "fault"));
    for kind in ["configured", "prepositioned", "started", "finished"] {
        assert!(
            e.report.events.iter().any(|ev| ev.kind == kind),
            "no {kind} event"
        );
    }
    // The job is no longer offered.
    let (st, _) = api
        .call("POST", "/v1/agent/lease", AGENT, Some(json!({"rig": RIG})))
        .await;
    assert_eq!(st, 204);

    // Measured against planned, independently of the agent's own tracking numbers.
    let (st, plan) = api
        .call("GET", &format!("/v1/jobs/{job}/plan"), READER, None)
        .await;
    assert_eq!(st, 200);
    let tg: Vec<f64> = plan["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let duration = tg[tg.len() - 1];
    assert_eq!(e.report.samples.len(), 6);
    let mut inputs: Vec<u8> = e.report.samples.iter().map(|s| s.input).collect();
    inputs.sort();
    assert_eq!(inputs, [1, 2, 3, 4, 5, 6]);
    // qc per rad (θ) and per m (ζ) of the prototype rig: 4096 qc/rev, N = 3.5, K = 10 mm.
    let axis = &cfg.axes[0];
    let qc_per_rad = axis.counts_per_rev * axis.gear_ratio / std::f64::consts::TAU;
    let qc_per_m = axis.counts_per_rev * axis.gear_ratio / 0.01;
    let mut tracks = Vec::new();
    for s in &e.report.samples {
        let j = (s.input - 1) as usize;
        let (key, c, scale, tol) = if j < 3 {
            ("theta", j, qc_per_rad, TOL_THETA_QC)
        } else {
            ("zeta", j - 3, qc_per_m, TOL_ZETA_QC)
        };
        let mut col: Vec<f64> = plan[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r[c].as_f64().unwrap())
            .collect();
        if j < 3 {
            unwrap(&mut col);
        }
        let pos = s.position.clone().expect("measured positions");
        let cur = s.current.clone().expect("measured currents");
        let rx = s.received.clone().expect("reception times of the samples");
        assert_eq!(
            (pos.len(), cur.len(), rx.len()),
            (s.t.len(), s.t.len(), s.t.len())
        );
        assert!(
            s.t.iter().zip(&rx).all(|(t, r)| r >= t),
            "input {}: a sample received before its SYNC",
            s.input
        );
        // Samples during the plan (one per 5 ms SYNC over 1.3 s; a few may be lost).
        let during: Vec<usize> = (0..s.t.len())
            .filter(|&k| (0.0..=duration).contains(&s.t[k]))
            .collect();
        assert!(
            during.len() >= 200,
            "input {}: only {} samples during the plan",
            s.input,
            during.len()
        );
        assert!(cur.iter().all(|i| i.is_finite()));
        let max_i = cur.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(max_i > 0.01, "input {}: no current measured", s.input);
        let fin_err = (pos[pos.len() - 1] - col[col.len() - 1]).abs();
        assert!(
            fin_err * scale <= TOL_FINAL_QC,
            "input {}: final point off by {:.1} qc",
            s.input,
            fin_err * scale
        );
        tracks.push(Track {
            input: s.input,
            unit: if j < 3 { "rad" } else { "m" },
            scale,
            tol,
            col,
            t: during.iter().map(|&k| s.t[k]).collect(),
            rx: during.iter().map(|&k| rx[k]).collect(),
            pos: during.iter().map(|&k| pos[k]).collect(),
            fin_err,
            max_i,
        });
    }
    // The drives' clock starts when the rig receives the group start frame, an unknown
    // `start` after the agent sent it (the agent's t = 0); one rig process, so one `start`
    // for all six. Take the one that fits best, then hold every sample of every drive to its
    // own causal window.
    let fit = |start: f64| {
        tracks
            .iter()
            .map(|tr| tr.worst_in_window(&tg, start) * tr.scale / tr.tol)
            .fold(0.0f64, f64::max)
    };
    let steps = ((START_LATENCY_MAX_S + CYCLE_S) / 0.000_25).round() as usize;
    let start_delay = (0..=steps)
        .map(|i| i as f64 * 0.000_25 - CYCLE_S)
        .min_by(|a, b| fit(*a).total_cmp(&fit(*b)))
        .unwrap();
    let mut latencies: Vec<f64> = tracks
        .iter()
        .flat_map(|tr| tr.t.iter().zip(&tr.rx).map(|(t, r)| r - t))
        .collect();
    latencies.sort_by(f64::total_cmp);
    // The agent's own numbers, from its report: "node N <input>: max |measured - planned| =
    // <e> (<qc> qc, ...) on the drive's own clock ...; for comparison <qc> qc over each
    // sample's latch window on the drives' clock as fitted (started <ms> ms after ...".
    let mut reported = std::collections::BTreeMap::new();
    let mut reported_window = std::collections::BTreeMap::new();
    let mut agent_start: Option<f64> = None;
    for ev in e.report.events.iter().filter(|ev| ev.kind == "tracking") {
        let m = ev.message.as_deref().unwrap_or("");
        println!("agent's own report: {m}");
        let input = ["theta1", "theta2", "theta3", "zeta1", "zeta2", "zeta3"]
            .iter()
            .position(|n| m.contains(&format!(" {n}:")))
            .map(|i| i as u8 + 1)
            .unwrap_or_else(|| panic!("no input in {m:?}"));
        let qc: f64 = m
            .split_once(" (")
            .and_then(|(_, r)| r.split_once(" qc"))
            .and_then(|(n, _)| n.parse().ok())
            .unwrap_or_else(|| panic!("no qc figure in {m:?}"));
        reported.insert(input, qc);
        let window: f64 = m
            .split_once("for comparison ")
            .and_then(|(_, r)| r.split_once(" qc over each sample's latch window"))
            .and_then(|(n, _)| n.parse().ok())
            .unwrap_or_else(|| panic!("no latch-window figure in {m:?}"));
        reported_window.insert(input, window);
        let started: f64 = m
            .split_once("(started ")
            .and_then(|(_, r)| r.split_once(" ms after"))
            .and_then(|(n, _)| n.parse().ok())
            .unwrap_or_else(|| panic!("no start of the drives' clock in {m:?}"));
        agent_start.get_or_insert(started * 1e-3);
    }
    assert_eq!(reported.len(), 6, "a tracking report per drive");
    let agent_start = agent_start.expect("the agent reports where the drives' clock started");
    println!(
        "drives' plan clock started {:.2} ms after the start frame was sent (fitted); SYNC to sample received: median {:.2} ms, max {:.2} ms",
        start_delay * 1e3,
        latencies[latencies.len() / 2] * 1e3,
        latencies[latencies.len() - 1] * 1e3
    );
    for tr in &tracks {
        let at_t =
            tr.t.iter()
                .zip(&tr.pos)
                .map(|(&t, &p)| (p - planned(&tg, &tr.col, t)).abs())
                .fold(0.0f64, f64::max);
        let worst = tr.worst_in_window(&tg, start_delay);
        println!(
            "input {}: {} samples in the plan; max |measured - planned| in the sample's window {:.1} qc ({:.3e} {}), at the SYNC time alone {:.1} qc; final {:.1} qc; max |I| {:.2} A",
            tr.input,
            tr.t.len(),
            worst * tr.scale,
            worst,
            tr.unit,
            at_t * tr.scale,
            tr.fin_err * tr.scale,
            tr.max_i
        );
        assert!(
            worst * tr.scale <= tr.tol,
            "input {}: {:.1} qc > {} qc",
            tr.input,
            worst * tr.scale,
            tr.tol
        );
        // The agent's figure against this test's own computation (windows, plan curve) on the
        // drives' clock the agent fitted: the same quantity, computed independently. (The
        // start offset itself is an estimate: the two fits may differ by a fraction of a drive
        // cycle, worth tens of qc on a fast carriage; the tolerance check above uses this test's
        // own fit.)
        let mine = tr.worst_in_window(&tg, agent_start) * tr.scale;
        let agent = reported_window[&tr.input];
        println!(
            "input {}: agent reports {agent:.1} qc, this test {mine:.1} qc on the agent's clock fit ({:.1} qc on its own)",
            tr.input,
            worst * tr.scale
        );
        assert!(
            (agent - mine).abs() <= REPORT_AGREEMENT * mine + REPORT_AGREEMENT_QC,
            "input {}: the agent reports {agent:.1} qc, the independent check {mine:.1} qc",
            tr.input
        );
    }
    // Issue 23: the agent's figure against the drives' own truth, from the rig: the largest
    // |actual − demand| over every drive cycle of the interpolation (node n drives input n).
    let ev = json_lines(&rig_events_log);
    for input in 1..=6u8 {
        let truth = ev
            .iter()
            .find(|e| e["kind"] == "ipm_end" && e["node"] == input as u64)
            .and_then(|e| e["max_following_qc"].as_f64())
            .expect("the rig's ground truth");
        let agent = reported[&input];
        println!("input {input}: agent reports {agent:.1} qc, the rig's truth {truth:.1} qc");
        assert!(
            (agent - truth).abs() <= REPORT_AGREEMENT * truth + REPORT_AGREEMENT_QC,
            "input {input}: the agent reports {agent:.1} qc, the drive's truth is {truth:.1} qc"
        );
    }

    // --- 2. over a rig limit: refused before any frame, and recorded ------------------------
    let (job2, sha2) = api.approved_two_stage_job().await;
    let mut tight = cfg.clone();
    for a in tight.axes.iter_mut().filter(|a| a.input.is_prismatic()) {
        a.velocity_max = 0.01; // m/s; the plan's carriages move faster
    }
    let frames_before = seen.lock().unwrap().len();
    let refused_at = Instant::now();
    run_agent(dir.path(), "tight", &tight).await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    let agent_frames = seen.lock().unwrap()[frames_before..]
        .iter()
        .filter(|(at, f)| *at >= refused_at && from_agent(f))
        .count();
    assert_eq!(
        agent_frames, 0,
        "the refused plan put agent frames on the bus"
    );
    let recs = api.executions(job2).await;
    assert_eq!(recs.len(), 1);
    let r = &recs[0].report;
    assert_eq!(r.status, ExecutionStatus::Refused);
    assert_eq!(r.plan_sha256, sha2);
    assert_eq!(r.events[0].kind, "refused");
    let why = r.events[0].message.as_deref().unwrap_or("");
    assert!(
        why.contains("over a rig limit") && why.contains("zeta"),
        "{why}"
    );
    assert!(r.samples.iter().all(|s| s.t.is_empty()));

    // No configure step drew an SDO abort from the strict rig: every access it answered, as
    // logged by the rig itself (one flushed JSON line per access), succeeded.
    let lines = sdo_log_lines(&sdo_log);
    assert!(
        lines.len() > 100,
        "the rig logged only {} SDO accesses",
        lines.len()
    );
    let aborts: Vec<&Value> = lines.iter().filter(|l| !l["abort"].is_null()).collect();
    assert!(
        aborts.is_empty(),
        "SDO aborts from the strict rig: {aborts:#?}"
    );
    println!(
        "strict rig: {} SDO accesses during configure and run, no abort",
        lines.len()
    );

    // --- 2b. a factory-fresh drive (0x2210:01 = 500 pulses, the config says 1024): refused
    // before any motion, naming node, object, value read and value expected ---------------
    let fresh_log = dir.path().join("sdo-fresh.jsonl");
    let (fresh, fresh_addr) = start(
        "redres-rig-sim",
        &[
            "--listen",
            "127.0.0.1:0",
            "--commissioned",
            "--commission",
            "4:500",
            "--sdo-log",
            fresh_log.to_str().unwrap(),
        ],
        &[("RUST_LOG", "warn")],
        "listening ",
    )
    .await;
    let seen_fresh = sniff(&fresh_addr).await;
    let (job_fresh, _) = api.approved_two_stage_job().await;
    run_agent(dir.path(), "fresh", &agent_config(&api, &fresh_addr)).await;
    let recs = api.executions(job_fresh).await;
    assert_eq!(recs.len(), 1);
    let r = &recs[0].report;
    assert_eq!(r.status, ExecutionStatus::Refused, "{:#?}", r.events);
    let why = r
        .events
        .iter()
        .find(|e| e.kind == "cause")
        .and_then(|e| e.message.clone())
        .unwrap_or_default();
    assert!(
        why.contains("node 4")
            && why.contains("0x2210:01")
            && why.contains("= 500")
            && why.contains("1024"),
        "{why}"
    );
    // Nothing but SDO reads and NMT-free traffic from the agent: no PDO, no group frame, no
    // SYNC, no NMT command; and the drive log holds reads only.
    tokio::time::sleep(Duration::from_millis(200)).await;
    let motion_frames: Vec<CanFrame> = seen_fresh
        .lock()
        .unwrap()
        .iter()
        .map(|(_, f)| *f)
        .filter(|f| from_agent(f) && !(0x601..=0x67F).contains(&f.id()) && f.id() != 0x77F)
        .collect();
    assert!(
        motion_frames.is_empty(),
        "the refused plan put non-SDO agent frames on the bus: {motion_frames:?}"
    );
    drop(fresh);
    let lines = sdo_log_lines(&fresh_log);
    assert!(!lines.is_empty());
    assert!(
        lines
            .iter()
            .all(|l| l["kind"] != "write" && l["abort"].is_null()),
        "the agent wrote to (or drew an abort from) a factory-fresh rig: {lines:#?}"
    );
    println!("factory-fresh drive refused before motion: {why}");

    // --- 3. an injected drive fault: quick stop of all six, failed record naming the cause --
    let (r, frames) = run_faulty_rig(&api, dir.path(), "drive-fault:2", "fault").await;
    let cause = event(&r, "cause");
    assert!(
        cause.contains("EMCY 0x2310") && cause.contains("node 2"),
        "{cause}"
    );
    let timing = event(&r, "quick_stop_timing");
    assert!(
        timing.contains("confirmed stopped: [1, 2, 3, 4, 5, 6]"),
        "{timing}"
    );
    // On the bus: node 2's EMCY, then the one group quick-stop frame (controlword 0x0002).
    let ms = quick_stop_after_emcy(&frames, 0x082);
    println!(
        "drive fault: quick stop on the bus {ms:.1} ms after node 2's EMCY (sniffer clock); agent: {timing}"
    );
    // The record still carries what was measured up to the stop.
    assert_eq!(r.samples.len(), 6);
    assert!(r.samples.iter().all(|s| !s.t.is_empty()));

    // --- 4. heartbeat loss of node 5 (it falls silent): quick stop, failed record naming it --
    let (r, frames) = run_faulty_rig(&api, dir.path(), "heartbeat-loss:5", "silent").await;
    let cause = event(&r, "cause");
    // Whichever detector fires first: the heartbeat consumer or the TPDO watchdog.
    assert!(
        cause.contains("node 5") && (cause.contains("heartbeat") || cause.contains("TPDO")),
        "{cause}"
    );
    let qs = frames
        .iter()
        .find(|(_, f)| is_group_quick_stop(f))
        .map(|(at, _)| *at)
        .expect("group quick stop on the bus");
    let last5 = frames
        .iter()
        .filter(|(at, f)| *at < qs && [0x185, 0x285, 0x705].contains(&f.id()))
        .map(|(at, _)| *at)
        .next_back()
        .expect("node 5 was heard before it fell silent");
    println!(
        "heartbeat loss: quick stop on the bus {:.0} ms after node 5's last frame (detectors set to 500 ms); cause: {cause}",
        (qs - last5).as_secs_f64() * 1e3
    );

    // --- 5. a following error on node 4 (a load the carriage cannot move): quick stop of all
    // six, failed record naming EMCY 0x8611 and the node, every drive confirmed still ---------
    let (r, frames) = run_faulty_rig(&api, dir.path(), "following-error:4", "following").await;
    let cause = event(&r, "cause");
    assert!(
        cause.contains("0x8611") && cause.contains("node 4"),
        "{cause}"
    );
    let timing = event(&r, "quick_stop_timing");
    assert!(
        timing.contains("confirmed stopped: [1, 2, 3, 4, 5, 6]"),
        "{timing}"
    );
    let ms = quick_stop_after_emcy(&frames, 0x084);
    println!(
        "following error: quick stop on the bus {ms:.1} ms after node 4's EMCY (sniffer clock); agent: {timing}"
    );
}

/// Run the agent on an approved two_stage job against a commissioned rig-sim that injects
/// `fault` 300 ms into the motion; the one execution record must say `failed`. Returns the
/// record and every frame a second client saw on the bus.
async fn run_faulty_rig(
    api: &Api,
    dir: &std::path::Path,
    fault: &str,
    name: &str,
) -> (redres_api::ExecutionReport, Vec<(Instant, CanFrame)>) {
    let (_rig, rig_addr) = start(
        "redres-rig-sim",
        &[
            "--listen",
            "127.0.0.1:0",
            "--commissioned",
            "--fault",
            fault,
            "--fault-after-ms",
            "300",
        ],
        &[("RUST_LOG", "warn")],
        "listening ",
    )
    .await;
    let seen = sniff(&rig_addr).await;
    let (job, _) = api.approved_two_stage_job().await;
    run_agent(dir, name, &agent_config(api, &rig_addr)).await;
    let mut recs = api.executions(job).await;
    assert_eq!(recs.len(), 1, "{fault}: one execution record");
    let r = recs.remove(0).report;
    assert_eq!(r.status, ExecutionStatus::Failed, "{fault}");
    let frames = seen.lock().unwrap().clone();
    (r, frames)
}

/// The message of the record's first event of `kind` ("" if none).
fn event(r: &redres_api::ExecutionReport, kind: &str) -> String {
    r.events
        .iter()
        .find(|e| e.kind == kind)
        .and_then(|e| e.message.clone())
        .unwrap_or_default()
}

/// The group quick-stop frame: controlword 0x0002 on the agent's group RPDO.
fn is_group_quick_stop(f: &CanFrame) -> bool {
    f.id() == 0x37F && f.data() == [0x02, 0x00]
}

/// Milliseconds from the first EMCY on `emcy_id` to the group quick stop after it (sniffer
/// clock); panics if either is missing.
fn quick_stop_after_emcy(frames: &[(Instant, CanFrame)], emcy_id: u16) -> f64 {
    let emcy = frames
        .iter()
        .find(|(_, f)| f.id() == emcy_id)
        .map(|(at, _)| *at)
        .unwrap_or_else(|| panic!("EMCY {emcy_id:#x} on the bus"));
    let qs = frames
        .iter()
        .find(|(at, f)| *at >= emcy && is_group_quick_stop(f))
        .map(|(at, _)| *at)
        .expect("group quick stop on the bus after the EMCY");
    (qs - emcy).as_secs_f64() * 1e3
}

/// The rig's SDO log (`--sdo-log`): one JSON object per line.
fn sdo_log_lines(path: &std::path::Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}")))
        .collect()
}

// --- issue 23: a lab PC that dies mid-motion ---------------------------------------------------

/// The JSON lines of `path` so far (none while it does not exist; a line cut mid-write skipped).
fn json_lines(path: &std::path::Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

/// Polls `f` every 20 ms until it gives a value; panics naming `what` after `secs` s.
async fn wait_for<T>(secs: u64, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < deadline, "no {what} within {secs} s");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The rig's events of `kind` after index `from` of its event log.
fn rig_events<'a>(ev: &'a [Value], from: usize, kind: &str) -> Vec<&'a Value> {
    ev.iter().skip(from).filter(|e| e["kind"] == kind).collect()
}

/// `redres serve` over HTTPS on `data` (the same certificate each time), with a short agent
/// lease so a started execution whose agent is gone is presumed lost within seconds.
async fn serve(
    data: &std::path::Path,
    ca_file: &std::path::Path,
    cert: &std::path::Path,
    key: &std::path::Path,
) -> (Proc, Api) {
    let tokens = format!("planner:{PLANNER},approver:{APPROVER},agent:{AGENT},reader:{READER}");
    let (p, base) = start(
        "redres",
        &[
            "serve",
            "--bind",
            "127.0.0.1:0",
            "--data-dir",
            data.to_str().unwrap(),
            "--tls-cert",
            cert.to_str().unwrap(),
            "--tls-key",
            key.to_str().unwrap(),
        ],
        &[
            ("REDRES_TOKENS", &tokens),
            ("RUST_LOG", "warn"),
            ("REDRES_AGENT_LEASE_S", &AGENT_LEASE_S.to_string()),
        ],
        "listening on ",
    )
    .await;
    let ca = reqwest::Certificate::from_pem(&std::fs::read(ca_file).unwrap()).unwrap();
    let api = Api {
        base,
        http: reqwest::Client::builder()
            .add_root_certificate(ca)
            .build()
            .unwrap(),
        ca_file: ca_file.to_path_buf(),
    };
    (p, api)
}

/// The agent lease of the crash test's service, s: long enough to lease, fetch, check and
/// configure on a loaded machine (about 1 s), short enough that the service presumes a dead
/// agent lost within seconds.
const AGENT_LEASE_S: u64 = 8;

/// Margin on the documented stop bound for the rig's own "still" threshold (|v| < 0.02 qc/ms
/// after the fault reaction's ramp reached zero demand) and its event log's 1 ms cycle.
const STILL_MARGIN_MS: f64 = 50.0;

/// `redres-agent run` (no `--once`: the loop a lab PC runs) with `cfg`, stderr to `name.log`.
fn spawn_agent(
    dir: &std::path::Path,
    name: &str,
    cfg: &AgentConfig,
) -> (Child, std::path::PathBuf) {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml::to_string(cfg).unwrap()).unwrap();
    let log = dir.join(format!("{name}.log"));
    let child = Command::new(binary("redres-agent"))
        .args(["run", "--config", path.to_str().unwrap()])
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    (child, log)
}

/// Approves `job` again (its last run has a final record): a new run needs a new approval.
async fn reapprove(api: &Api, job: uuid::Uuid) {
    let (st, a) = api
        .call(
            "POST",
            &format!("/v1/jobs/{job}/approval"),
            APPROVER,
            Some(json!({"rig": RIG})),
        )
        .await;
    assert_eq!(
        st, 200,
        "a new approval after a run with a final record: {a}"
    );
}

/// Waits until `job` has `n` execution records; returns them.
async fn wait_records(api: &Api, job: uuid::Uuid, n: usize, what: &str) -> Vec<Execution> {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let recs = api.executions(job).await;
        if recs.len() >= n {
            return recs;
        }
        assert!(
            Instant::now() < deadline,
            "no {what} within 120 s: {recs:#?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The execution id the job's current approval was spent on (`GET /v1/jobs/{id}`).
async fn started_execution(api: &Api, job: uuid::Uuid) -> Option<redres_api::ExecutionStart> {
    let (st, v) = api
        .call("GET", &format!("/v1/jobs/{job}"), READER, None)
        .await;
    assert_eq!(st, 200, "{v}");
    serde_json::from_value::<Job>(v).unwrap().execution
}

/// Kills the agent with SIGKILL once every drive is in interpolation and one is moving; then
/// waits for the rig to see the client gone and every drive still. Returns (stop time after
/// the agent's connection dropped, ms; per node the travel after it, qc; per node the EMCY
/// codes raised after it).
async fn kill_mid_motion(
    agent: &mut Child,
    events: &std::path::Path,
    from: usize,
    spool: &std::path::Path,
) -> (f64, Vec<(u8, f64)>, Vec<(u8, Vec<String>)>) {
    wait_for(180, "motion (ipm_start on six drives, one moving)", || {
        let ev = json_lines(events);
        let started = rig_events(&ev, from, "ipm_start").len() >= 6;
        let at = ev
            .iter()
            .skip(from)
            .position(|e| e["kind"] == "ipm_start")
            .map(|k| k + from)?;
        (started && !rig_events(&ev, at, "moving").is_empty()).then_some(())
    })
    .await;
    // Mid-motion, about 0.3 s into the plan as in the issue: sixty samples per drive (300 ms
    // at 5 ms) in the agent's journal.
    wait_for(60, "360 samples in the agent's journal", || {
        let n: usize = std::fs::read_dir(spool.join("started"))
            .ok()?
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".samples.jsonl"))
            .map(|e| json_lines(&e.path()).len())
            .sum();
        (n >= 360).then_some(())
    })
    .await;
    agent.start_kill().unwrap();
    agent.wait().await.unwrap();
    let gone_at = wait_for(30, "client_gone on the rig", || {
        let ev = json_lines(events);
        ev.iter()
            .skip(from)
            .position(|e| e["kind"] == "client_gone")
            .map(|k| k + from)
    })
    .await;
    // Every drive still after the agent's connection dropped.
    let ev = wait_for(30, "all six drives still", || {
        let ev = json_lines(events);
        let still: std::collections::BTreeSet<u64> = rig_events(&ev, gone_at, "still")
            .iter()
            .filter_map(|e| e["node"].as_u64())
            .collect();
        (still.len() == 6).then_some(ev)
    })
    .await;
    let gone = &ev[gone_at];
    let t_gone = gone["t_ms"].as_f64().unwrap();
    let mut stop_ms = 0.0f64;
    let mut travel = Vec::new();
    let mut emcys = Vec::new();
    for node in 1..=6u8 {
        let still = rig_events(&ev, gone_at, "still")
            .into_iter()
            .rfind(|e| e["node"] == node as u64)
            .unwrap();
        stop_ms = stop_ms.max(still["t_ms"].as_f64().unwrap() - t_gone);
        let p0 = gone["positions"][node.to_string()].as_f64().unwrap();
        travel.push((node, (still["position"].as_f64().unwrap() - p0).abs()));
        emcys.push((
            node,
            rig_events(&ev, gone_at, "emcy")
                .iter()
                .filter(|e| e["node"] == node as u64)
                .map(|e| e["code"].as_str().unwrap().to_string())
                .collect(),
        ));
    }
    (stop_ms, travel, emcys)
}

/// Issue 23's must-show: SIGKILL of `redres-agent run` mid-motion on the strict rig-sim (which
/// keeps its drives running without a master): every drive stops by itself within the bound
/// the agent prints; the restarted agent posts exactly one `failed` record for the interrupted
/// execution (id = the execution id the service holds, "agent stopped during execution") and
/// moves nothing (no IPM start, no profile move in the rig's own event log); drives left in
/// FAULT make it refuse a newly approved run, naming node and code; after `reset-faults` a new
/// approval runs to `completed`; the same kill with the service killed and restarted while the
/// agent is down: the service records "agent lost during execution" at its lease expiry, the
/// restarted agent's record replaces it, still one record for that execution.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn agent_killed_mid_motion_moves_the_rig_at_most_once_and_leaves_one_record() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let (ca_file, cert, key) = lab_ca_and_server_cert(dir.path());
    let (service, api) = serve(&data, &ca_file, &cert, &key).await;
    let events = dir.path().join("rig-events.jsonl");
    let (_rig, rig_addr) = start(
        "redres-rig-sim",
        &[
            "--listen",
            "127.0.0.1:0",
            "--commissioned",
            "--event-log",
            events.to_str().unwrap(),
        ],
        &[("RUST_LOG", "warn")],
        "listening ",
    )
    .await;
    let spool = dir.path().join("spool");
    let mut cfg = agent_config(&api, &rig_addr);
    cfg.spool_dir = Some(spool.to_str().unwrap().to_string());
    let bound = cfg.crash_bound();
    let bound_ms = bound.stop_s() * 1e3;

    // --- a. SIGKILL mid-motion; the drives stop by themselves ------------------------------
    let (job, _sha) = api.approved_two_stage_job().await;
    let from = json_lines(&events).len();
    let (mut agent, log) = spawn_agent(dir.path(), "crash", &cfg);
    let (stop_ms, travel, emcys) = kill_mid_motion(&mut agent, &events, from, &spool).await;
    eprintln!(
        "issue 23 a: stop {stop_ms:.1} ms after the agent's connection dropped (bound {bound_ms:.1} ms + \
         {STILL_MARGIN_MS} ms); travel {travel:?}; EMCY {emcys:?}"
    );
    let printed = std::fs::read_to_string(&log).unwrap();
    assert!(
        printed.contains("drives stop on their own within"),
        "the bound is printed at start: {printed}"
    );
    assert!(
        stop_ms <= bound_ms + STILL_MARGIN_MS,
        "drives still {stop_ms:.1} ms after the crash, bound {bound_ms:.1} ms"
    );
    for ((node, d), a) in travel.iter().zip(&bound.axes) {
        assert!(
            *d <= a.travel_counts,
            "node {node}: {d:.0} qc after the crash, bound {:.0} qc",
            a.travel_counts
        );
    }
    for (node, codes) in &emcys {
        assert!(
            codes.iter().any(|c| c == "0xFF0C" || c == "0x8130"),
            "node {node} stopped by its own supervision (IPM underflow or heartbeat): {codes:?}"
        );
    }
    let started = started_execution(&api, job)
        .await
        .expect("the service holds the started execution");
    assert!(!started.recorded);
    let (st, _) = api
        .call("POST", "/v1/agent/lease", AGENT, Some(json!({"rig": RIG})))
        .await;
    assert_eq!(st, 204, "a started job is never leased again");

    // --- restart: exactly one failed record, no second motion ------------------------------
    let restart_at = json_lines(&events).len();
    let (agent2, _) = spawn_agent(dir.path(), "restart", &cfg);
    let recs = wait_records(&api, job, 1, "record of the interrupted execution").await;
    // The agent's account (it may have replaced the service's presumption; one record either
    // way). Wait until it is the agent's.
    let recs = {
        let deadline = Instant::now() + Duration::from_secs(60);
        let mut recs = recs;
        while !recs[0].recorded_by.starts_with("agent-") {
            assert!(Instant::now() < deadline, "{recs:#?}");
            tokio::time::sleep(Duration::from_millis(100)).await;
            recs = api.executions(job).await;
        }
        recs
    };
    assert_eq!(recs.len(), 1, "exactly one record: {recs:#?}");
    let r = &recs[0];
    assert_eq!(r.report.status, ExecutionStatus::Failed);
    assert_eq!(r.id, started.execution_id, "the record names the execution");
    assert_eq!(r.report.execution_id, Some(started.execution_id));
    let cause = event(&r.report, "cause");
    assert!(cause.contains("agent stopped during execution"), "{cause}");
    assert!(cause.contains(&started.execution_id.to_string()), "{cause}");
    assert!(
        r.report.samples.iter().any(|s| !s.t.is_empty()),
        "the samples it spooled"
    );
    drop(agent2);
    let ev = json_lines(&events);
    assert!(
        rig_events(&ev, restart_at, "ipm_start").is_empty(),
        "no IPM start after the restart"
    );
    assert!(
        rig_events(&ev, restart_at, "profile_move").is_empty(),
        "no profile move after the restart"
    );
    assert!(started_execution(&api, job).await.unwrap().recorded);

    // --- b. drives left in FAULT: a newly approved run is refused --------------------------
    reapprove(&api, job).await;
    let b_at = json_lines(&events).len();
    let (agent3, _) = spawn_agent(dir.path(), "faulted", &cfg);
    let recs = wait_records(&api, job, 2, "refusal of the faulted rig").await;
    drop(agent3);
    let r = &recs[1];
    assert_eq!(
        r.report.status,
        ExecutionStatus::Refused,
        "{:#?}",
        r.report.events
    );
    let cause = event(&r.report, "cause");
    assert!(
        cause.contains("node 1 (theta1) is in FAULT") && cause.contains("reset-faults --node 1"),
        "{cause}"
    );
    assert!(
        cause.contains("0xFF0C") || cause.contains("0x8130"),
        "{cause}"
    );
    let ev = json_lines(&events);
    assert!(rig_events(&ev, b_at, "ipm_start").is_empty());
    assert!(rig_events(&ev, b_at, "profile_move").is_empty());

    // --- c. the operator's reset-faults; a new approval completes --------------------------
    let cfg_path = dir.path().join("faulted.toml");
    let nodes: Vec<String> = (1..=6).map(|n| n.to_string()).collect();
    let mut argv: Vec<&str> = vec!["reset-faults", "--config", cfg_path.to_str().unwrap()];
    for n in &nodes {
        argv.extend(["--node", n.as_str()]);
    }
    let out = Command::new(binary("redres-agent"))
        .args(&argv)
        .env("RUST_LOG", "warn")
        .output()
        .await
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "reset-faults: {err}");
    assert!(err.contains("fault reset sent"), "{err}");
    reapprove(&api, job).await;
    let (agent4, _) = spawn_agent(dir.path(), "after-reset", &cfg);
    let recs = wait_records(&api, job, 3, "run after reset-faults").await;
    drop(agent4);
    let r = &recs[2];
    assert_eq!(
        r.report.status,
        ExecutionStatus::Completed,
        "{:#?}",
        r.report.events
    );
    assert!(
        r.report.events.iter().any(|e| e.kind == "operator"),
        "the reset is in the record"
    );

    // --- d. the same kill, with the service killed and restarted while the agent is down ---
    reapprove(&api, job).await;
    let d_at = json_lines(&events).len();
    let (mut agent5, _) = spawn_agent(dir.path(), "crash2", &cfg);
    let (stop_ms, travel, _) = kill_mid_motion(&mut agent5, &events, d_at, &spool).await;
    eprintln!("issue 23 d: stop {stop_ms:.1} ms, travel {travel:?}");
    assert!(stop_ms <= bound_ms + STILL_MARGIN_MS);
    let started = started_execution(&api, job).await.expect("started");
    drop(service);
    let (_service2, api2) = serve(&data, &ca_file, &cert, &key).await;
    // The restarted service presumes the agent lost at the started lease's expiry.
    let recs = wait_records(&api2, job, 4, "the service's 'agent lost' record").await;
    let r = &recs[3];
    assert_eq!(r.id, started.execution_id);
    assert_eq!(r.recorded_by, "service");
    assert_eq!(r.report.status, ExecutionStatus::Failed);
    let cause = event(&r.report, "cause");
    assert!(
        cause.contains("agent lost during execution") && cause.contains("last contact"),
        "{cause}"
    );
    // The agent comes back (to the restarted service): its record replaces that one.
    let restart_at = json_lines(&events).len();
    let mut cfg2 = agent_config(&api2, &rig_addr);
    cfg2.spool_dir = cfg.spool_dir.clone();
    let (agent6, _) = spawn_agent(dir.path(), "restart2", &cfg2);
    let deadline = Instant::now() + Duration::from_secs(60);
    let recs = loop {
        let recs = api2.executions(job).await;
        if recs
            .iter()
            .any(|e| e.id == started.execution_id && e.recorded_by.starts_with("agent-"))
        {
            break recs;
        }
        assert!(Instant::now() < deadline, "{recs:#?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    drop(agent6);
    assert_eq!(recs.len(), 4, "one record per execution: {recs:#?}");
    let r = &recs[3];
    assert_eq!(r.id, started.execution_id);
    assert_eq!(r.report.status, ExecutionStatus::Failed);
    assert!(event(&r.report, "cause").contains("agent stopped during execution"));
    let ev = json_lines(&events);
    assert!(rig_events(&ev, restart_at, "ipm_start").is_empty());
    assert!(rig_events(&ev, restart_at, "profile_move").is_empty());
}
