//! Executing a plan on the in-process simulated rig (paused tokio clock = virtual bus time):
//! tracking within tolerance, every injected fault → quick stop of all drives within 10 ms of
//! bus time and a failed record naming the cause; refusals (tampered hash, over a rig limit)
//! before any frame; records survive a service outage.

use redres_agent::config::AgentConfig;
use redres_agent::motion::{prepare, MotionPlan};
use redres_agent::plan::{example_plan, Plan};
use redres_agent::service::FakeService;
use redres_agent::{engine, plan_sha256, sim, Agent, Outcome, Pass, TransportFactory};
use redres_canopen::bus::LoggedFrame;
use redres_canopen::cia402::State;
use redres_rig_sim::{Rig, RigFault, Trigger};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

fn motion(cfg: &AgentConfig) -> MotionPlan {
    prepare(cfg, &Plan::from_json(&example_plan(261, 0.005)).unwrap()).unwrap()
}

fn is_quick_stop(l: &LoggedFrame) -> bool {
    l.frame.id() == 0x37F && l.frame.data() == [0x02, 0x00]
}

#[tokio::test(start_paused = true)]
async fn plan_runs_on_the_simulated_rig_within_tolerance() {
    let cfg = AgentConfig::example();
    let m = motion(&cfg);
    let s = sim::start(Rig::six_axes_commissioned());
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Completed, "cause: {:?}", rec.cause);
    assert!(rec.quick_stop.is_none());
    for d in &rec.drives {
        let n_motion = d.t.iter().filter(|&&t| (0.0..=1.3).contains(&t)).count();
        println!(
            "node {} {}: {} samples, max tracking error {:.3e} ({:.1} qc)",
            d.node, d.input, n_motion, d.max_tracking_error, d.max_tracking_error_counts
        );
        assert!(n_motion >= 255, "one sample per 5 ms SYNC, got {n_motion}");
        // Stated tolerance at the motor: 3 qc on θ (1.3 mrad), 15 qc on ζ (10.5 µm); 1 qc is
        // 0.44 mrad on θ and 0.70 µm on ζ with N = 3.5, K = 10 mm, 4096 qc/rev.
        let (tol_qc, tol) = if d.input.starts_with("zeta") {
            (15.0, 10.5e-6)
        } else {
            (3.0, 1.33e-3)
        };
        assert!(
            d.max_tracking_error_counts <= tol_qc,
            "{}: {} qc",
            d.input,
            d.max_tracking_error_counts
        );
        assert!(
            d.max_tracking_error <= tol,
            "{}: {}",
            d.input,
            d.max_tracking_error
        );
        // On the in-process bus (virtual time, no transport delay) the drives take the start
        // frame in the cycle it is sent: the fitted start of their clock is within a cycle.
        let delay = d.drive_start_delay.expect("a fitted drive clock");
        assert!((-0.001..=0.001).contains(&delay), "{delay}");
        assert!(d.max_tracking_error_at_sync_counts > 0.0);
        assert_eq!(d.t.len(), d.received.len());
        assert_eq!(d.t.len(), d.velocity.len());
        assert_eq!(d.t.len(), d.current.len());
    }
    // The wire form for the service: one sample series per input 1..=6, lengths matching.
    let rep = rec.to_report();
    assert_eq!(rep.status, redres_api::ExecutionStatus::Completed);
    let mut inputs: Vec<u8> = rep.samples.iter().map(|s| s.input).collect();
    inputs.sort();
    assert_eq!(inputs, [1, 2, 3, 4, 5, 6]);
    for s in &rep.samples {
        let n = s.t.len();
        assert_eq!(s.position.as_ref().unwrap().len(), n);
        assert_eq!(s.current.as_ref().unwrap().len(), n);
    }
    // The simulated axes ended at the plan's final point.
    let rig = s.rig.lock().unwrap();
    for a in &m.axes {
        let (_, actual, _) = rig.node(a.node).unwrap().snapshot();
        let fin = a.records.last().unwrap().position as f64;
        assert!(
            (actual - fin).abs() < 20.0,
            "node {}: {actual} vs {fin}",
            a.node
        );
    }
    // All six started with one frame: exactly one group controlword 0x001F on the bus.
    let starts = s
        .bus
        .log()
        .iter()
        .filter(|l| l.frame.id() == 0x37F && l.frame.data() == [0x1F, 0x00])
        .count();
    assert_eq!(starts, 1);
}

struct FaultRun {
    record: redres_agent::ExecutionRecord,
    log: Vec<LoggedFrame>,
    states: Vec<(u8, State, f64)>,
    /// Bus time the fault was injected.
    injected_at: Duration,
}

async fn run_fault(fault: RigFault) -> FaultRun {
    let cfg = AgentConfig::example();
    let m = motion(&cfg);
    let mut rig = Rig::six_axes_commissioned();
    rig.schedule(Trigger::AfterMotionStart(Duration::from_millis(300)), fault);
    let s = sim::start(rig);
    let record = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    // Let the drives finish their stop ramps.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let rig = s.rig.lock().unwrap();
    let states = rig
        .nodes()
        .iter()
        .map(|n| (n.id(), n.drive.cia.state(), n.drive.motor.velocity()))
        .collect();
    let injected_at = s.bus.at(rig.injected.first().expect("fault injected").0);
    FaultRun {
        record,
        log: s.bus.log(),
        states,
        injected_at,
    }
}

/// Asserts the run failed naming `needle`, every drive ended stopped, and the quick stop went
/// on the bus within 10 ms of `evidence` (bus time).
fn assert_stopped(r: &FaultRun, needle: &str, evidence: Duration) {
    assert_eq!(r.record.status, Outcome::Failed);
    let cause = r.record.cause.clone().unwrap_or_default();
    assert!(
        cause.contains(needle),
        "cause {cause:?} should name {needle:?}"
    );
    let qs = r
        .log
        .iter()
        .find(|l| is_quick_stop(l))
        .expect("a quick-stop frame on the bus");
    let latency = qs.at.saturating_sub(evidence);
    println!(
        "{needle}: injected at {:?}, evidence at {evidence:?}, quick stop at {:?}: {latency:?} after evidence; cause {cause:?}",
        r.injected_at, qs.at
    );
    assert!(
        qs.at >= evidence && latency <= Duration::from_millis(10),
        "latency {latency:?}"
    );
    for (node, st, v) in &r.states {
        assert!(
            matches!(
                st,
                State::QuickStopActive | State::SwitchOnDisabled | State::Fault
            ),
            "node {node} ended in {st:?}"
        );
        assert!(v.abs() < 0.05, "node {node} still moving at {v} qc/ms");
    }
    let qsr = r
        .record
        .quick_stop
        .as_ref()
        .expect("quick-stop timing in the record");
    assert!(qsr.latency_ms <= 10.0);
}

fn first_emcy(log: &[LoggedFrame], node: u16) -> Duration {
    log.iter()
        .find(|l| l.frame.id() == 0x80 + node && !l.dropped)
        .expect("an EMCY frame")
        .at
}

#[tokio::test(start_paused = true)]
async fn drive_fault_quick_stops_all() {
    let r = run_fault(RigFault::DriveFault {
        node: 2,
        code: 0x2310,
    })
    .await;
    let ev = first_emcy(&r.log, 2);
    assert_stopped(&r, "0x2310", ev);
}

#[tokio::test(start_paused = true)]
async fn following_error_quick_stops_all() {
    let r = run_fault(RigFault::FollowingError {
        node: 5,
        load_torque: 2.0,
    })
    .await;
    let ev = first_emcy(&r.log, 5);
    assert_stopped(&r, "0x8611", ev);
}

#[tokio::test(start_paused = true)]
async fn buffer_underflow_quick_stops_all() {
    let r = run_fault(RigFault::BufferUnderflow { node: 4 }).await;
    // Detected by the drive's underflow EMCY 0xFF0C at its next segment boundary, or by the
    // agent's buffer-fill check at the next SYNC, whichever comes first.
    assert_stopped(&r, "node 4", r.injected_at);
}

#[tokio::test(start_paused = true)]
async fn heartbeat_loss_quick_stops_all() {
    let r = run_fault(RigFault::HeartbeatLoss { node: 3 }).await;
    // A silent node cannot be detected at once: the absence of its answer to a SYNC is
    // established at the next SYNC tick (5 ms later); two missed TPDOs make the fault.
    assert_stopped(
        &r,
        "node 3",
        first_unanswered_sync(&r) + Duration::from_millis(5),
    );
}

/// The first SYNC at or after the injection (the first one a silent node cannot answer).
fn first_unanswered_sync(r: &FaultRun) -> Duration {
    r.log
        .iter()
        .find(|l| l.frame.id() == 0x80 && l.at >= r.injected_at)
        .unwrap()
        .at
}

#[tokio::test(start_paused = true)]
async fn node_bus_off_quick_stops_all() {
    let r = run_fault(RigFault::BusOff {
        node: 6,
        duration: Duration::from_millis(200),
    })
    .await;
    assert_stopped(
        &r,
        "node 6",
        first_unanswered_sync(&r) + Duration::from_millis(5),
    );
}

#[tokio::test(start_paused = true)]
async fn dropped_frames_quick_stop_all() {
    let r = run_fault(RigFault::DroppedFrames { node: 1, every: 2 }).await;
    assert_eq!(r.record.status, Outcome::Failed);
    let cause = r.record.cause.clone().unwrap();
    assert!(cause.contains("node 1"), "{cause}");
    // Lost TPDOs are established at the SYNC after the first unanswered one.
    assert_stopped(
        &r,
        "node 1",
        first_unanswered_sync(&r) + Duration::from_millis(5),
    );
}

/// A transport that, once the group quick-stop frame has gone out, holds every SYNC until the
/// next one and sends both together: the rig answers both from the same drive cycle, as when
/// a loaded agent catches up and sends two SYNCs 0.6 ms apart. Two answers then carry equal
/// positions while the motor still turns.
struct PairedSyncsAfterQuickStop {
    inner: Arc<dyn redres_canopen::Transport>,
    stopping: std::sync::atomic::AtomicBool,
    held: std::sync::Mutex<Option<redres_canopen::CanFrame>>,
}

#[async_trait::async_trait]
impl redres_canopen::Transport for PairedSyncsAfterQuickStop {
    async fn send(&self, frame: redres_canopen::CanFrame) -> redres_canopen::Result<()> {
        if frame.id() == 0x37F && frame.data() == [0x02, 0x00] {
            self.stopping.store(true, Ordering::SeqCst);
        }
        if frame.id() == 0x080 && self.stopping.load(Ordering::SeqCst) {
            let held = self.held.lock().unwrap().take();
            match held {
                None => {
                    *self.held.lock().unwrap() = Some(frame);
                    return Ok(());
                }
                Some(first) => self.inner.send(first).await?,
            }
        }
        self.inner.send(frame).await
    }

    async fn recv(&self) -> redres_canopen::Result<redres_canopen::CanFrame> {
        self.inner.recv().await
    }
}

/// "Stopped" means still: when the agent returns (its last confirmation), every drive it
/// reports as confirmed turns at no more than `timing.stop_velocity_rpm`, by the simulated
/// motor's own velocity, and every drive is confirmed. The plan is fast (0.5 s, carriages up to
/// 0.19 m/s ≈ 4 000 motor rpm) and the fault comes at its fastest point, so the quick-stop
/// ramps last ~80 ms; SYNCs after the quick stop reach the rig in pairs (see
/// [`PairedSyncsAfterQuickStop`]). Today's agent confirms a ramping drive from two equal
/// positions and returns while carriages still turn.
#[tokio::test(start_paused = true)]
async fn a_drive_is_confirmed_stopped_only_when_its_motor_is_still() {
    let cfg = AgentConfig::example();
    let m = prepare(&cfg, &Plan::from_json(&example_plan(101, 0.005)).unwrap()).unwrap();
    // rpm → qc per ms of the simulated motor (4096 qc/rev).
    let thr_qc_per_ms = cfg.timing.stop_velocity_rpm / 60_000.0 * 4096.0;
    for fault in [
        RigFault::DriveFault {
            node: 2,
            code: 0x2310,
        },
        RigFault::FollowingError {
            node: 5,
            load_torque: 2.0,
        },
    ] {
        let mut rig = Rig::six_axes_commissioned();
        rig.schedule(
            Trigger::AfterMotionStart(Duration::from_millis(250)),
            fault.clone(),
        );
        let s = sim::start(rig);
        let port: Arc<dyn redres_canopen::Transport> = Arc::new(PairedSyncsAfterQuickStop {
            inner: s.agent_port.clone(),
            stopping: Default::default(),
            held: Default::default(),
        });
        let rec = engine::execute(port, &cfg, &m, None).await;
        assert_eq!(rec.status, Outcome::Failed, "{fault:?}");
        let qs = rec.quick_stop.clone().expect("a quick stop");
        for e in &rec.events {
            println!("  event {:.4} {} {:?} {}", e.t, e.kind, e.node, e.detail);
        }
        let rig = s.rig.lock().unwrap();
        for n in rig.nodes() {
            let v = n.drive.motor.velocity();
            println!(
                "{fault:?}: node {} at return: {:?}, {:.3} qc/ms, confirmed {}",
                n.id(),
                n.drive.cia.state(),
                v,
                qs.confirmed.contains(&n.id())
            );
            assert!(
                qs.confirmed.contains(&n.id()),
                "{fault:?}: node {} not confirmed",
                n.id()
            );
            assert!(
                v.abs() <= thr_qc_per_ms,
                "{fault:?}: node {} confirmed stopped while turning at {v:.2} qc/ms",
                n.id()
            );
        }
    }
}

#[tokio::test(start_paused = true)]
async fn agent_bus_off_is_a_failure_and_the_drives_stop() {
    let cfg = AgentConfig::example();
    let m = motion(&cfg);
    let s = sim::start(Rig::six_axes_commissioned());
    let (bus, rig, agent_id) = (s.bus.clone(), s.rig.clone(), s.agent_id);
    tokio::spawn(async move {
        loop {
            if rig.lock().unwrap().motion_start().is_some() {
                break;
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
        bus.set_bus_off(agent_id, Duration::from_millis(30));
    });
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(rec.status, Outcome::Failed);
    assert!(
        rec.cause.as_deref().unwrap_or("").contains("bus-off"),
        "{:?}",
        rec.cause
    );
    let qs = rec.quick_stop.unwrap();
    // Nothing can be sent while bus-off: the quick stop goes out when the controller recovers.
    println!(
        "agent bus-off: quick stop {} ms after detection",
        qs.latency_ms
    );
    assert!(qs.latency_ms <= 31.0);
    for n in s.rig.lock().unwrap().nodes() {
        let st = n.drive.cia.state();
        assert!(
            matches!(
                st,
                State::QuickStopActive | State::SwitchOnDisabled | State::Fault
            ),
            "{st:?}"
        );
    }
}

/// A PVT sub-mode value the drive does not accept: its SDO abort stops the agent before the
/// start frame; the record says which object and which node refused.
#[tokio::test(start_paused = true)]
async fn a_pvt_submode_the_drive_rejects_stops_before_any_motion() {
    let mut cfg = AgentConfig::example();
    cfg.timing.pvt_submode = -2;
    cfg.validate().unwrap();
    let m = motion(&cfg);
    let s = sim::start(Rig::six_axes_commissioned());
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Failed);
    let cause = rec.cause.clone().unwrap_or_default();
    assert!(
        cause.contains("0x60c0") && cause.contains("node 1"),
        "{cause}"
    );
    assert!(
        s.rig.lock().unwrap().motion_start().is_none(),
        "no drive started"
    );
    let start_frames = s
        .bus
        .log()
        .iter()
        .filter(|l| l.from == s.agent_id && l.frame.id() == cfg.timing.group_cob_id)
        .filter(|l| l.frame.data().first().is_some_and(|b| b & 0x10 != 0))
        .count();
    assert_eq!(
        start_frames, 0,
        "no start frame (controlword bit 4) was sent"
    );
}

/// A drive left at maxon's factory encoder setting (0x2210:01 = 500 pulses; the rig's
/// encoders give 4096 qc = 4 × 1024) is refused before anything is written: the record is
/// `refused`, names node, object, value read and value expected, and the drive log holds SDO
/// reads only. Today's agent never reads 0x2210 (on this strict rig it fails instead at the
/// TPDO2 mapping with abort 0x06040041; with that fixed it would start motion and trip a
/// following error).
#[tokio::test(start_paused = true)]
async fn a_drive_at_its_factory_encoder_setting_is_refused_before_any_write() {
    let cfg = AgentConfig::example();
    let m = motion(&cfg);
    let mut rig = Rig::six_axes_commissioned();
    assert!(rig.commission(
        4,
        redres_rig_sim::Commissioning {
            pulses_per_turn: 500,
            sensor_type: 1,
        },
    ));
    let s = sim::start(rig);
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Refused, "{:?}", rec.cause);
    let cause = rec.cause.clone().unwrap_or_default();
    assert!(
        cause.contains("node 4 (zeta1)")
            && cause.contains("0x2210:01 = 500")
            && cause.contains("expects 1024"),
        "{cause}"
    );
    assert!(rec.quick_stop.is_none());
    {
        let rig = s.rig.lock().unwrap();
        assert!(rig.motion_start().is_none(), "no drive started");
        let log = rig.sdo_log();
        assert!(!log.is_empty());
        assert!(
            log.iter()
                .all(|e| e.kind == redres_rig_sim::SdoKind::Read && e.abort.is_none()),
            "the agent wrote to a drive it refused: {log:?}"
        );
    }
    // A sensor type that differs is refused as well, naming it.
    let mut rig = Rig::six_axes_commissioned();
    rig.commission(
        2,
        redres_rig_sim::Commissioning {
            pulses_per_turn: 1024,
            sensor_type: 2,
        },
    );
    let s = sim::start(rig);
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Refused, "{:?}", rec.cause);
    let cause = rec.cause.unwrap_or_default();
    assert!(
        cause.contains("node 2 (theta2)") && cause.contains("0x2210:02 = 2"),
        "{cause}"
    );
    // The wire form: `refused`, its first event the refusal.
    let rep = engine::execute(
        sim::start(Rig::six_axes()).agent_port.clone(),
        &cfg,
        &m,
        None,
    )
    .await
    .to_report();
    assert_eq!(rep.status, redres_api::ExecutionStatus::Refused);
    assert_eq!(rep.events[0].kind, "refused");
}

const JOB_TAMPERED: uuid::Uuid = uuid::Uuid::from_u128(0x7a3);
const JOB_OVER_LIMIT: uuid::Uuid = uuid::Uuid::from_u128(0x7a4);
const JOB_OTHER_RIG: uuid::Uuid = uuid::Uuid::from_u128(0x7a5);
const JOB_1: uuid::Uuid = uuid::Uuid::from_u128(0x7a1);

fn counting_factory(s: &sim::SimRig, calls: Arc<AtomicUsize>) -> TransportFactory {
    let port = s.agent_port.clone();
    Box::new(move || {
        calls.fetch_add(1, Ordering::SeqCst);
        let p = port.clone();
        Box::pin(async move { Ok::<_, redres_agent::Error>(p) })
    })
}

#[tokio::test(start_paused = true)]
async fn tampered_and_over_limit_plans_are_refused_before_any_frame() {
    let s = sim::start(Rig::six_axes_commissioned());
    let calls = Arc::new(AtomicUsize::new(0));
    let plan = example_plan(261, 0.005);
    let sha = plan_sha256(&plan);
    let svc = FakeService::default();
    // Tampered: approved hash of the original, served plan changed by 1 µm.
    let mut tampered = plan.clone();
    tampered["zeta"][100][0] = serde_json::json!(tampered["zeta"][100][0].as_f64().unwrap() + 1e-6);
    svc.add_job(JOB_TAMPERED, "rig-1", tampered, &sha);
    // Over a rig limit: honest hash, but ζ3 reaches 0.05 m and this rig allows 0.04 m.
    svc.add_job(JOB_OVER_LIMIT, "rig-1", plan.clone(), &sha);
    // A lease whose approval is for another rig (honest plan and hash).
    svc.add_job(JOB_OTHER_RIG, "rig-2", plan.clone(), &sha);
    let mut cfg = AgentConfig::example();
    cfg.axes[5].position_max = 0.04;
    let mut agent = Agent::new(cfg, svc, counting_factory(&s, calls.clone())).unwrap();
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    assert_eq!(record.status, Outcome::Refused);
    assert!(
        record.cause.as_ref().unwrap().contains("hash mismatch"),
        "{:?}",
        record.cause
    );
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    assert_eq!(record.status, Outcome::Refused);
    let cause = record.cause.unwrap();
    assert!(
        cause.contains("over a rig limit") && cause.contains("zeta3"),
        "{cause}"
    );
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    assert_eq!(record.status, Outcome::Refused);
    let cause = record.cause.unwrap();
    assert!(cause.contains("\"rig-2\""), "{cause}");
    // No transport was opened, and the agent put no frame on the bus.
    assert_eq!(calls.load(Ordering::SeqCst), 0);
    tokio::time::sleep(Duration::from_millis(50)).await;
    assert!(
        s.bus.log().iter().all(|l| l.from != s.agent_id),
        "agent sent frames"
    );
    // Every refusal was reported to the service, as `refused` on the wire.
    let up = agent.service.uploaded();
    assert_eq!(up.len(), 3);
    for (_, r) in &up {
        let rep = r.to_report();
        assert_eq!(rep.status, redres_api::ExecutionStatus::Refused);
        assert_eq!(rep.events[0].kind, "refused");
        assert!(rep.samples.is_empty());
    }
    assert_eq!(up[0].0, JOB_TAMPERED);
}

#[tokio::test(start_paused = true)]
async fn service_outage_does_not_stop_the_plan_and_the_record_is_uploaded_later() {
    let s = sim::start(Rig::six_axes_commissioned());
    let calls = Arc::new(AtomicUsize::new(0));
    let plan = example_plan(261, 0.005);
    let svc = FakeService::default();
    svc.add_job(JOB_1, "rig-1", plan.clone(), &plan_sha256(&plan));
    // The service becomes unreachable right after acknowledging the start (before it the
    // agent must not move: issue 23, at most one motion per approval).
    svc.down_after_start.store(true, Ordering::SeqCst);
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = AgentConfig::example();
    cfg.spool_dir = Some(dir.path().to_string_lossy().into_owned());
    let mut agent = Agent::new(cfg.clone(), svc, counting_factory(&s, calls.clone())).unwrap();
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    assert_eq!(record.status, Outcome::Completed, "{:?}", record.cause);
    assert_eq!(agent.pending(), 1);
    assert!(agent.service.uploaded().is_empty());
    assert_eq!(spooled_records(dir.path()), 1, "record spooled to disk");
    // The agent restarts (new process) while the service is still down: the spool is reloaded.
    let svc = FakeService::default();
    svc.down.store(true, Ordering::SeqCst);
    let mut agent = Agent::new(cfg, svc, counting_factory(&s, calls.clone())).unwrap();
    assert_eq!(agent.pending(), 1);
    assert_eq!(agent.run_once().await.unwrap(), Pass::Idle);
    assert_eq!(agent.pending(), 1);
    // Service back: the next pass uploads it and clears the spool.
    agent.service.down.store(false, Ordering::SeqCst);
    assert_eq!(agent.run_once().await.unwrap(), Pass::Idle);
    assert_eq!(agent.pending(), 0);
    let up = agent.service.uploaded();
    assert_eq!(up.len(), 1);
    assert_eq!(up[0].0, JOB_1);
    assert_eq!(up[0].1.status, Outcome::Completed);
    assert_eq!(spooled_records(dir.path()), 0);
}

/// Records waiting in a spool directory (`{job}.json`; not the rig state or the marks).
fn spooled_records(dir: &std::path::Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.ends_with(".json") && n.trim_end_matches(".json").parse::<uuid::Uuid>().is_ok()
        })
        .count()
}

#[tokio::test(start_paused = true)]
async fn a_record_the_service_refuses_for_good_is_set_aside_not_resent() {
    let s = sim::start(Rig::six_axes_commissioned());
    let calls = Arc::new(AtomicUsize::new(0));
    let plan = example_plan(261, 0.005);
    let sha = plan_sha256(&plan);
    let svc = FakeService::default();
    // Both are refused before motion (other rig), so no CAN traffic is involved.
    svc.add_job(JOB_1, "rig-2", plan.clone(), &sha);
    svc.add_job(JOB_OTHER_RIG, "rig-2", plan.clone(), &sha);
    // JOB_1: the service will never take it (409: a final record exists).
    // JOB_OTHER_RIG: 403 (this agent's token lost its role), which an operator can fix.
    svc.refuse_uploads
        .lock()
        .unwrap()
        .extend([(JOB_1, 409), (JOB_OTHER_RIG, 403)]);
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = AgentConfig::example();
    cfg.spool_dir = Some(dir.path().to_string_lossy().into_owned());
    let mut agent = Agent::new(cfg.clone(), svc, counting_factory(&s, calls.clone())).unwrap();
    for _ in 0..2 {
        assert!(matches!(
            agent.run_once().await.unwrap(),
            Pass::Handled { .. }
        ));
    }
    assert_eq!(agent.run_once().await.unwrap(), Pass::Idle);
    // JOB_1 went up once and was set aside; JOB_OTHER_RIG is retried on every pass.
    assert_eq!(agent.rejected().len(), 1);
    assert_eq!(agent.rejected()[0].0, JOB_1);
    assert!(
        agent.rejected()[0].1.contains("HTTP 409"),
        "{:?}",
        agent.rejected()
    );
    assert_eq!(agent.pending(), 1);
    // Attempts: JOB_1 once; JOB_OTHER_RIG at its own pass and again at the next one.
    assert_eq!(agent.service.upload_attempts.load(Ordering::SeqCst), 1 + 2);
    let rejected = dir.path().join("rejected").join(format!("{JOB_1}.json"));
    assert!(rejected.exists(), "the refused record is kept for people");
    assert!(!dir.path().join(format!("{JOB_1}.json")).exists());
    assert!(dir.path().join(format!("{JOB_OTHER_RIG}.json")).exists());
    // A restart reloads only what may still go up.
    let svc = FakeService::default();
    let mut agent = Agent::new(cfg, svc, counting_factory(&s, calls.clone())).unwrap();
    assert_eq!(agent.pending(), 1);
    assert_eq!(agent.run_once().await.unwrap(), Pass::Idle);
    assert_eq!(agent.pending(), 0);
    let up = agent.service.uploaded();
    assert_eq!(up.len(), 1);
    assert_eq!(up[0].0, JOB_OTHER_RIG);
    assert!(rejected.exists());
    assert_eq!(calls.load(Ordering::SeqCst), 0, "no transport was opened");
}

/// The service's own two-stage plan of the default task (fetched from `redres serve` on
/// 2026-12-15, stored compact): its θ2 wraps by 2π mid-plan, which the agent unwraps.
#[tokio::test(start_paused = true)]
async fn the_services_default_two_stage_plan_runs_within_tolerance() {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("../data/two_stage_default_plan.json")).unwrap();
    let cfg = AgentConfig::example();
    let m = prepare(&cfg, &Plan::from_json(&v).unwrap()).unwrap();
    let s = sim::start(Rig::six_axes_commissioned());
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, Some(plan_sha256(&v))).await;
    assert_eq!(rec.status, Outcome::Completed, "cause: {:?}", rec.cause);
    for d in &rec.drives {
        println!(
            "two-stage node {} {}: {} samples, max tracking error {:.3e} ({:.1} qc), max |I| {:.2} A",
            d.node,
            d.input,
            d.t.len(),
            d.max_tracking_error,
            d.max_tracking_error_counts,
            d.current.iter().fold(0.0f64, |a, b| a.max(b.abs()))
        );
        // Faster carriages (up to 0.2 m/s, 6 A) than the example plan: 40 qc = 28 µm on ζ.
        let tol_qc = if d.input.starts_with("zeta") {
            40.0
        } else {
            3.0
        };
        assert!(
            d.max_tracking_error_counts <= tol_qc,
            "{}: {} qc",
            d.input,
            d.max_tracking_error_counts
        );
    }
}

const JOB_CRASHED: uuid::Uuid = uuid::Uuid::from_u128(0x7b1);

/// Issue 23: the service does not take the start: nothing moves, the record is `refused`.
#[tokio::test(start_paused = true)]
async fn a_start_the_service_refuses_moves_nothing() {
    let s = sim::start(Rig::six_axes_commissioned());
    let calls = Arc::new(AtomicUsize::new(0));
    let plan = example_plan(261, 0.005);
    let svc = FakeService::default();
    svc.add_job(JOB_1, "rig-1", plan.clone(), &plan_sha256(&plan));
    svc.refuse_starts.store(true, Ordering::SeqCst);
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = AgentConfig::example();
    cfg.spool_dir = Some(dir.path().to_string_lossy().into_owned());
    let mut agent = Agent::new(cfg, svc, counting_factory(&s, calls.clone())).unwrap();
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    assert_eq!(record.status, Outcome::Refused, "{:?}", record.cause);
    let cause = record.cause.unwrap();
    assert!(cause.contains("did not acknowledge the start"), "{cause}");
    let rig = s.rig.lock().unwrap();
    assert!(rig.motion_start().is_none(), "no drive started");
    for n in rig.nodes() {
        assert_ne!(
            n.snapshot().0,
            State::OperationEnabled,
            "node {} enabled",
            n.id()
        );
    }
    assert!(
        redres_agent::spool::Spool::open(dir.path())
            .unwrap()
            .interrupted()
            .unwrap()
            .is_empty(),
        "no mark left"
    );
}

/// Issue 23: a started mark left by a killed agent becomes exactly one `failed` record at the
/// next start, with the same execution id; the drives' positions become unknown and the next
/// plan is refused until `reset-faults`.
#[tokio::test(start_paused = true)]
async fn a_mark_left_by_a_killed_agent_is_one_failed_record_and_blocks_the_next_run() {
    let s = sim::start(Rig::six_axes_commissioned());
    let calls = Arc::new(AtomicUsize::new(0));
    let dir = tempfile::tempdir().unwrap();
    let sp = redres_agent::spool::Spool::open(dir.path()).unwrap();
    let eid = uuid::Uuid::now_v7();
    sp.mark_started(JOB_CRASHED, eid, "rig-1", "ab").unwrap();
    let plan = example_plan(261, 0.005);
    let svc = FakeService::default();
    svc.add_job(JOB_1, "rig-1", plan.clone(), &plan_sha256(&plan));
    let mut cfg = AgentConfig::example();
    cfg.spool_dir = Some(dir.path().to_string_lossy().into_owned());
    let mut agent = Agent::new(cfg.clone(), svc, counting_factory(&s, calls.clone())).unwrap();
    assert_eq!(agent.pending(), 1);
    let Pass::Handled { record, .. } = agent.run_once().await.unwrap() else {
        panic!("no job")
    };
    let up = agent.service.uploaded();
    assert_eq!(up[0].0, JOB_CRASHED);
    assert_eq!(up[0].1.status, Outcome::Failed);
    assert_eq!(up[0].1.execution_id, Some(eid));
    assert!(up[0]
        .1
        .cause
        .as_deref()
        .unwrap()
        .contains("agent stopped during execution"));
    // The next plan: refused, every drive's position unknown, nothing written.
    assert_eq!(record.status, Outcome::Refused, "{:?}", record.cause);
    let cause = record.cause.unwrap();
    assert!(
        cause.contains("node 1 (theta1): where it stopped is unknown")
            && cause.contains("reset-faults --node 1"),
        "{cause}"
    );
    assert!(
        agent.service.starts.lock().unwrap().is_empty(),
        "never started"
    );
    // A restart does not post it again.
    let agent = Agent::new(cfg, FakeService::default(), counting_factory(&s, calls)).unwrap();
    assert_eq!(agent.pending(), 0);
    let rig = s.rig.lock().unwrap();
    assert!(rig.motion_start().is_none());
    assert!(rig
        .sdo_log()
        .iter()
        .all(|e| e.kind == redres_rig_sim::SdoKind::Read));
}

/// Issue 23: a drive found in FAULT refuses the plan naming drive and code, with SDO reads
/// only; `reset_faults` clears it, and then the plan runs.
#[tokio::test(start_paused = true)]
async fn a_drive_in_fault_is_refused_until_reset_faults() {
    let cfg = AgentConfig::example();
    let m = motion(&cfg);
    let s = sim::start(Rig::six_axes_commissioned());
    s.rig
        .lock()
        .unwrap()
        .node_mut(3)
        .unwrap()
        .inject_drive_fault(0x2310);
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Refused, "{:?}", rec.cause);
    let cause = rec.cause.clone().unwrap();
    assert!(
        cause.contains("node 3 (theta3) is in FAULT")
            && cause.contains("error code 0x603F = 0x2310")
            && cause.contains("error history 0x1003 = [0x2310]"),
        "{cause}"
    );
    assert!(s
        .rig
        .lock()
        .unwrap()
        .sdo_log()
        .iter()
        .all(|e| e.kind == redres_rig_sim::SdoKind::Read && e.abort.is_none()));
    let r = engine::reset_faults(s.agent_port.clone(), &[3])
        .await
        .unwrap();
    assert!(r[0].reset_sent);
    assert!(!r[0].after.in_fault());
    assert_eq!(r[0].after.history.len(), 1, "the history is kept");
    let rec = engine::execute(s.agent_port.clone(), &cfg, &m, None).await;
    assert_eq!(rec.status, Outcome::Completed, "{:?}", rec.cause);
}
