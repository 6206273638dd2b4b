//! The same plan over cannelloni TCP on 127.0.0.1: the simulated rig runs in its own task,
//! served by `redres_rig_sim::serve_tcp`, and the agent connects as a cannelloni client — the
//! path the agent takes to a CAN gateway or to the `redres-rig-sim` binary.
//!
//! The first test runs on the paused tokio clock (bytes really cross loopback TCP and the
//! cannelloni codec; a loopback write is readable before the runtime next parks, so virtual
//! time only advances when both sides are idle), with the same tolerance as in-process. The
//! second runs in real time; on a shared, loaded machine scheduling stalls of several ms
//! distort the samples, so it is `#[ignore]`d (run with `--ignored` on an idle machine).

use redres_agent::config::AgentConfig;
use redres_agent::motion::prepare;
use redres_agent::plan::{example_plan, Plan};
use redres_agent::{engine, Outcome};
use redres_canopen::cannelloni::CannelloniTransport;
use redres_rig_sim::{serve_tcp, Rig};
use std::sync::Arc;

#[tokio::test(start_paused = true)]
async fn plan_runs_over_cannelloni_tcp_on_the_virtual_clock() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let rig = Rig::six_axes_commissioned().into_handle();
    let server = tokio::spawn(serve_tcp(listener, rig.clone()));
    let t = CannelloniTransport::connect(addr).await.unwrap();
    let cfg = AgentConfig::example();
    let m = prepare(&cfg, &Plan::from_json(&example_plan(261, 0.005)).unwrap()).unwrap();
    let rec = engine::execute(Arc::new(t), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Completed, "cause: {:?}", rec.cause);
    for d in &rec.drives {
        println!(
            "tcp/virtual node {} {}: {} samples, max tracking error {:.3e} ({:.1} qc)",
            d.node,
            d.input,
            d.t.len(),
            d.max_tracking_error,
            d.max_tracking_error_counts
        );
        let tol_qc = if d.input.starts_with("zeta") {
            15.0
        } else {
            3.0
        };
        assert!(
            d.max_tracking_error_counts <= tol_qc,
            "{}: {} qc",
            d.input,
            d.max_tracking_error_counts
        );
        assert!(d.t.iter().filter(|&&t| (0.0..=1.3).contains(&t)).count() >= 255);
    }
    server.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "real time: needs an idle machine"]
async fn plan_runs_over_cannelloni_tcp_in_real_time() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let rig = Rig::six_axes_commissioned().into_handle();
    let server = tokio::spawn(serve_tcp(listener, rig.clone()));
    let t = CannelloniTransport::connect(addr).await.unwrap();
    // Real time on a shared 2-core machine: relax the loss detectors so scheduling stalls of
    // the test process are not mistaken for a lost drive (the virtual-clock tests keep the
    // tight defaults).
    let mut cfg = AgentConfig::example();
    cfg.timing.heartbeat_timeout_ms = 300;
    cfg.timing.max_missed_tpdos = 40;
    cfg.timing.master_heartbeat_timeout_ms = 1000;
    let m = prepare(&cfg, &Plan::from_json(&example_plan(261, 0.005)).unwrap()).unwrap();
    let rec = engine::execute(Arc::new(t), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Completed, "cause: {:?}", rec.cause);
    for d in &rec.drives {
        println!(
            "tcp node {} {}: {} samples, max tracking error {:.3e} ({:.1} qc)",
            d.node,
            d.input,
            d.t.len(),
            d.max_tracking_error,
            d.max_tracking_error_counts
        );
        // Real time on a shared machine: allow a few ms of scheduling jitter in the sampling.
        let tol = if d.input.starts_with("zeta") {
            0.2e-3
        } else {
            2e-3
        };
        assert!(
            d.max_tracking_error < tol,
            "{}: {}",
            d.input,
            d.max_tracking_error
        );
    }
    let r = rig.lock().unwrap();
    for a in &m.axes {
        let (_, actual, _) = r.node(a.node).unwrap().snapshot();
        let fin = a.records.last().unwrap().position as f64;
        assert!(
            (actual - fin).abs() < 20.0,
            "node {}: {actual} vs {fin}",
            a.node
        );
    }
    server.abort();
}
