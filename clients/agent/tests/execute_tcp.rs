//! The same plan over cannelloni TCP on 127.0.0.1: the simulated rig runs in its own task in
//! real time, served by `redres_rig_sim::serve_tcp`, and the agent connects as a cannelloni
//! client — the path the agent takes to a CAN gateway or to the `redres-rig-sim` binary.

use redres_agent::config::AgentConfig;
use redres_agent::motion::prepare;
use redres_agent::plan::{example_plan, Plan};
use redres_agent::{engine, Outcome};
use redres_canopen::cannelloni::CannelloniTransport;
use redres_rig_sim::{serve_tcp, Rig};
use std::sync::Arc;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_runs_over_cannelloni_tcp_within_tolerance() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let rig = Rig::six_axes().into_handle();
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
    assert_eq!(rec.status, Outcome::Succeeded, "cause: {:?}", rec.cause);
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
