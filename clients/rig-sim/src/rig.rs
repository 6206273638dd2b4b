//! The simulated rig: six [`Epos2Node`]s on one CAN bus, a 1 ms drive cycle, scheduled fault
//! injection, the log of the SDO traffic the drives answered, and the async loop that connects
//! the rig to any [`Transport`]. Time is the tokio clock: virtual (deterministic, steppable)
//! under a paused runtime in tests, real time in the binary.
//!
//! A rig starts **factory-fresh**: every drive has maxon's default encoder setting (0x2210:01 =
//! 500 pulses, EDS), as a drive out of the box. [`Rig::commission_all`] (the binary's
//! `--commissioned`) sets each drive for its motor's encoder, as EPOS Studio does at
//! commissioning; [`Rig::commission`] sets one drive to given values.

use crate::error::Error;
use crate::motor::MotorParams;
use crate::node::{Commissioning, Epos2Node, SdoLogEntry};
use redres_canopen::bus::Bus;
use redres_canopen::cannelloni::CannelloniTransport;
use redres_canopen::{CanFrame, Transport};
use std::io::Write;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

/// A fault to inject into one node.
#[derive(Clone, Debug, PartialEq)]
pub enum RigFault {
    /// The drive raises emergency `code` and goes to Fault (e.g. 0x2310 overcurrent).
    DriveFault { node: u8, code: u16 },
    /// The node stops transmitting (heartbeats, PDOs, SDO answers) but still receives.
    HeartbeatLoss { node: u8 },
    /// The node's IPM FIFO is flushed and further PVT records are discarded → underflow.
    BufferUnderflow { node: u8 },
    /// A brake-like load torque (N·m) the axis cannot overcome → following error.
    FollowingError { node: u8, load_torque: f64 },
    /// The node's CAN controller goes bus-off (no TX, no RX) for `duration`.
    BusOff { node: u8, duration: Duration },
    /// Every `every`-th frame to and from the node is lost.
    DroppedFrames { node: u8, every: u32 },
}

impl RigFault {
    /// The node the fault applies to.
    pub fn node(&self) -> u8 {
        match *self {
            RigFault::DriveFault { node, .. }
            | RigFault::HeartbeatLoss { node }
            | RigFault::BufferUnderflow { node }
            | RigFault::FollowingError { node, .. }
            | RigFault::BusOff { node, .. }
            | RigFault::DroppedFrames { node, .. } => node,
        }
    }

    /// Parses `kind:node`, e.g. `following-error:4`, `drive-fault:2`, `heartbeat-loss:1`,
    /// `underflow:3`, `bus-off:5`, `dropped-frames:6`.
    pub fn parse(s: &str) -> Result<Self, Error> {
        let bad = |m: &str| Error::BadFault(s.to_string(), m.to_string());
        let (kind, node) = s.split_once(':').ok_or_else(|| bad("expected kind:node"))?;
        let node: u8 = node.parse().map_err(|_| bad("node must be 1..=127"))?;
        Ok(match kind {
            "drive-fault" => RigFault::DriveFault { node, code: 0x2310 },
            "heartbeat-loss" => RigFault::HeartbeatLoss { node },
            "underflow" => RigFault::BufferUnderflow { node },
            "following-error" => RigFault::FollowingError {
                node,
                load_torque: 2.0,
            },
            "bus-off" => RigFault::BusOff {
                node,
                duration: Duration::from_millis(200),
            },
            "dropped-frames" => RigFault::DroppedFrames { node, every: 2 },
            _ => return Err(bad("unknown kind")),
        })
    }
}

/// When a scheduled fault fires.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trigger {
    /// This long after the rig was created.
    AfterStart(Duration),
    /// This long after the first node entered interpolation (the plan started).
    AfterMotionStart(Duration),
}

/// The rig: nodes plus the fault schedule.
#[derive(Debug)]
pub struct Rig {
    nodes: Vec<Epos2Node>,
    schedule: Vec<(Trigger, RigFault)>,
    start: Instant,
    motion_start: Option<Instant>,
    /// Faults injected so far, with the bus time they fired.
    pub injected: Vec<(Instant, RigFault)>,
    sdo_log: Vec<SdoLogEntry>,
    sdo_sink: Option<SdoSink>,
    event_sink: Option<SdoSink>,
    watch: Vec<Watch>,
    /// The true mechanism behind the drives' currents, when the rig has one.
    mechanism: Option<crate::mechanism::Mechanism>,
}

/// What the event log compares from one drive cycle to the next, per node.
#[derive(Debug, Default, Clone)]
struct Watch {
    state: Option<redres_canopen::cia402::State>,
    ip_active: bool,
    setpoint: bool,
    errors: usize,
    moving: bool,
}

/// Above this |velocity| (qc/ms) a drive counts as moving, below [`STILL_QC_PER_MS`] as still
/// again (0.2 qc/ms = 2.9 rpm, 0.02 qc/ms = 0.3 rpm at 4096 qc/rev).
const MOVING_QC_PER_MS: f64 = 0.2;
/// See [`MOVING_QC_PER_MS`].
const STILL_QC_PER_MS: f64 = 0.02;

/// Where the SDO log's JSON lines go.
struct SdoSink(Box<dyn Write + Send>);

impl std::fmt::Debug for SdoSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SdoSink")
    }
}

/// Shared handle to a rig (tests inspect and inject through it while it runs).
pub type RigHandle = Arc<Mutex<Rig>>;

impl Rig {
    /// Nodes 1..=6 with default motor parameters, all axes at 0 qc, drives factory-fresh
    /// (0x2210:01 = 500 pulses: not commissioned for the rig's 1024-line encoders).
    pub fn six_axes() -> Self {
        Self::new(
            (1..=6)
                .map(|id| (id, MotorParams::default(), 0.0))
                .collect(),
        )
    }

    /// [`Rig::six_axes`] with every drive commissioned for its encoder ([`Rig::commission_all`]).
    pub fn six_axes_commissioned() -> Self {
        let mut r = Self::six_axes();
        r.commission_all();
        r
    }

    /// Commissions every drive for its motor's encoder (0x2210:01 = quad counts per turn / 4,
    /// 0x2210:02 = 1), as stored values that survive NMT resets.
    pub fn commission_all(&mut self) {
        for n in self.nodes.iter_mut() {
            let c = Commissioning::for_motor(&n.drive.motor.p);
            n.drive.commission(c);
        }
    }

    /// Commissions drive `node` with `c`; false if there is no such node.
    pub fn commission(&mut self, node: u8, c: Commissioning) -> bool {
        match self.node_mut(node) {
            Some(n) => {
                n.drive.commission(c);
                true
            }
            None => false,
        }
    }

    /// Writes every SDO access the drives answer to `sink`, one JSON object per line:
    /// `{"t_ms", "node", "index", "sub", "object", "kind", "data", "value", "abort"}` (see
    /// [`sdo_log_line`]).
    pub fn set_sdo_log(&mut self, sink: Box<dyn Write + Send>) {
        self.sdo_sink = Some(SdoSink(sink));
    }

    /// Every SDO access the drives answered so far, oldest first.
    pub fn sdo_log(&self) -> &[SdoLogEntry] {
        &self.sdo_log
    }

    /// A rig of `(node id, motor params, initial position qc)`, drives factory-fresh.
    pub fn new(nodes: Vec<(u8, MotorParams, f64)>) -> Self {
        Self {
            nodes: nodes
                .into_iter()
                .map(|(id, p, pos)| Epos2Node::new(id, p, pos))
                .collect(),
            schedule: Vec::new(),
            start: Instant::now(),
            motion_start: None,
            injected: Vec::new(),
            sdo_log: Vec::new(),
            sdo_sink: None,
            event_sink: None,
            watch: Vec::new(),
            mechanism: None,
        }
    }

    /// Nodes 1..=6 (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃) with default motor parameters, factory-fresh,
    /// whose currents come from `mechanism` ([`crate::mechanism`]), the axes standing at its
    /// assembled configuration at platform pose `home` (m, m, rad) with the carriages at their
    /// `zeta_lock`. None where that pose does not assemble the mechanism.
    pub fn with_mechanism(mechanism: crate::mechanism::Mechanism, home: [f64; 3]) -> Option<Self> {
        let angles = mechanism.home(home)?;
        let mut rig = Self::new(
            (1..=6u8)
                .map(|id| {
                    let j = id as usize - 1;
                    let p = mechanism.motor_params(j);
                    let qc = angles[j] * p.counts_per_rev / std::f64::consts::TAU;
                    (id, p, qc)
                })
                .collect(),
        );
        rig.mechanism = Some(mechanism);
        Some(rig)
    }

    /// The mechanism behind the currents, if any (tests read its counters).
    pub fn mechanism(&self) -> Option<&crate::mechanism::Mechanism> {
        self.mechanism.as_ref()
    }

    /// Writes the rig's own events to `sink`, one JSON object per line with `t_ms` (bus time
    /// since the rig was created) and `kind`: `ipm_start` (a drive entered interpolation),
    /// `ipm_end` (it left interpolation; `max_following_qc`, the largest |actual − demand|
    /// over its drive cycles: the ground truth of its tracking on its own clock),
    /// `profile_move` (a profile-position set-point was taken), `emcy` (with `code`),
    /// `state` (CiA 402 state change, `from`/`to`), `moving`/`still` (|velocity| above 0.2 or
    /// below 0.02 qc/ms, with `position`), `client_connected`/`client_gone` (cannelloni).
    /// The independent record of what the drives did, for tests and for people.
    pub fn set_event_log(&mut self, sink: Box<dyn Write + Send>) {
        self.event_sink = Some(SdoSink(sink));
    }

    /// Logs one rig event (see [`Rig::set_event_log`]).
    pub fn note(&mut self, now: Instant, mut ev: serde_json::Value) {
        let t_ms = now.saturating_duration_since(self.start).as_secs_f64() * 1000.0;
        if let Some(o) = ev.as_object_mut() {
            o.insert("t_ms".into(), serde_json::json!(t_ms));
        }
        if let Some(SdoSink(w)) = self.event_sink.as_mut() {
            if writeln!(w, "{ev}").and_then(|_| w.flush()).is_err() {
                tracing::warn!("event log write failed; not logging events");
                self.event_sink = None;
            }
        }
    }

    fn watch_events(&mut self, now: Instant) {
        if self.event_sink.is_none() {
            return;
        }
        if self.watch.len() != self.nodes.len() {
            self.watch = vec![Watch::default(); self.nodes.len()];
        }
        let mut evs = Vec::new();
        for (n, w) in self.nodes.iter_mut().zip(self.watch.iter_mut()) {
            let node = n.id();
            if n.drive.ip_active() && !w.ip_active {
                n.drive.reset_ipm_following_max();
            }
            let d = &n.drive;
            let st = d.cia.state();
            if w.state != Some(st) {
                if let Some(from) = w.state {
                    evs.push(serde_json::json!({"node": node, "kind": "state",
                        "from": format!("{from:?}"), "to": format!("{st:?}")}));
                }
                w.state = Some(st);
            }
            if d.ip_active() && !w.ip_active {
                evs.push(serde_json::json!({"node": node, "kind": "ipm_start"}));
            }
            if !d.ip_active() && w.ip_active {
                // Ground truth for the agent's tracking figure: on the drive's own clock.
                evs.push(serde_json::json!({"node": node, "kind": "ipm_end",
                    "max_following_qc": d.ipm_following_max()}));
            }
            w.ip_active = d.ip_active();
            let sp = d.setpoint_acknowledged();
            if sp && !w.setpoint {
                evs.push(serde_json::json!({"node": node, "kind": "profile_move",
                    "target": d.demand_position()}));
            }
            w.setpoint = sp;
            if d.errors.len() > w.errors {
                for &c in &d.errors[w.errors..] {
                    evs.push(serde_json::json!({"node": node, "kind": "emcy",
                        "code": format!("0x{c:04X}")}));
                }
            }
            w.errors = d.errors.len();
            let v = d.motor.velocity().abs();
            let pos = d.motor.position();
            if !w.moving && v > MOVING_QC_PER_MS {
                w.moving = true;
                evs.push(serde_json::json!({"node": node, "kind": "moving", "position": pos}));
            } else if w.moving && v < STILL_QC_PER_MS {
                w.moving = false;
                evs.push(serde_json::json!({"node": node, "kind": "still", "position": pos}));
            }
        }
        for e in evs {
            self.note(now, e);
        }
    }

    fn drain_sdo_logs(&mut self) {
        let start = self.start;
        for n in self.nodes.iter_mut() {
            for e in n.drive.take_sdo_log() {
                if let Some(SdoSink(w)) = self.sdo_sink.as_mut() {
                    let line = sdo_log_line(&e, start);
                    if writeln!(w, "{line}").and_then(|_| w.flush()).is_err() {
                        tracing::warn!("SDO log write failed; logging to memory only");
                        self.sdo_sink = None;
                    }
                }
                self.sdo_log.push(e);
            }
        }
    }

    /// Wraps the rig in a shared handle.
    pub fn into_handle(self) -> RigHandle {
        Arc::new(Mutex::new(self))
    }

    /// The node with id `id`.
    pub fn node(&self, id: u8) -> Option<&Epos2Node> {
        self.nodes.iter().find(|n| n.id() == id)
    }

    /// Mutable access to node `id`.
    pub fn node_mut(&mut self, id: u8) -> Option<&mut Epos2Node> {
        self.nodes.iter_mut().find(|n| n.id() == id)
    }

    /// All nodes.
    pub fn nodes(&self) -> &[Epos2Node] {
        &self.nodes
    }

    /// When the first node entered interpolation.
    pub fn motion_start(&self) -> Option<Instant> {
        self.motion_start
    }

    /// Schedules `fault` to fire at `trigger`.
    pub fn schedule(&mut self, trigger: Trigger, fault: RigFault) {
        self.schedule.push((trigger, fault));
    }

    /// Injects `fault` now.
    pub fn inject(&mut self, fault: RigFault, now: Instant) {
        self.injected.push((now, fault.clone()));
        let Some(n) = self.node_mut(fault.node()) else {
            return;
        };
        match fault {
            RigFault::DriveFault { code, .. } => n.inject_drive_fault(code),
            RigFault::HeartbeatLoss { .. } => n.faults.silent = true,
            RigFault::BufferUnderflow { .. } => {
                n.faults.starve_ipm = true;
                n.drive.buffer.clear();
            }
            RigFault::FollowingError { load_torque, .. } => n.drive.motor.load_torque = load_torque,
            RigFault::BusOff { duration, .. } => n.faults.bus_off_until = Some(now + duration),
            RigFault::DroppedFrames { every, .. } => n.faults.drop_every = every,
        }
    }

    /// Delivers a received frame to every node; returns their responses.
    pub fn on_frame(&mut self, f: &CanFrame, now: Instant) -> Vec<CanFrame> {
        let mut out = Vec::new();
        for n in self.nodes.iter_mut() {
            n.on_frame(f, now, &mut out);
        }
        self.drain_sdo_logs();
        out
    }

    /// One 1 ms drive cycle of every node (and due faults); returns the frames produced.
    pub fn tick(&mut self, now: Instant) -> Vec<CanFrame> {
        if self.motion_start.is_none() && self.nodes.iter().any(|n| n.drive.ip_active()) {
            self.motion_start = Some(now);
        }
        let due: Vec<RigFault> = {
            let (start, ms) = (self.start, self.motion_start);
            let mut due = Vec::new();
            self.schedule.retain(|(t, f)| {
                let fire = match *t {
                    Trigger::AfterStart(d) => now >= start + d,
                    Trigger::AfterMotionStart(d) => ms.is_some_and(|m| now >= m + d),
                };
                if fire {
                    due.push(f.clone());
                }
                !fire
            });
            due
        };
        for f in due {
            self.inject(f, now);
        }
        let mut out = Vec::new();
        for n in self.nodes.iter_mut() {
            n.tick(now, &mut out);
        }
        // the currents the next SYNC latches: the mechanism's along this cycle's motion
        if let (Some(m), true) = (self.mechanism.as_mut(), self.nodes.len() == 6) {
            let shafts: [(f64, f64, f64); 6] =
                std::array::from_fn(|j| self.nodes[j].drive.motor.shaft());
            let currents = m.currents(&shafts);
            for (j, n) in self.nodes.iter_mut().enumerate() {
                n.drive.motor.reported_current = currents.map(|i| i[j]);
            }
        }
        self.drain_sdo_logs();
        self.watch_events(now);
        out
    }
}

/// One SDO log entry as a JSON object: `t_ms` (bus time since the rig was created), `node`,
/// `index` and `sub` (numbers), `object` (`"0x1A01:03"`), `kind` (`"read"`/`"write"`), `data`
/// (the little-endian bytes in hex), `value` (those bytes as an unsigned integer, null for
/// strings) and `abort` (`"0x06040041"`, or null when the access succeeded).
pub fn sdo_log_line(e: &SdoLogEntry, start: Instant) -> serde_json::Value {
    let value = (e.data.len() <= 8 && !e.data.is_empty()).then(|| {
        let mut b = [0u8; 8];
        b[..e.data.len()].copy_from_slice(&e.data);
        u64::from_le_bytes(b)
    });
    serde_json::json!({
        "t_ms": e.at.map(|t| t.saturating_duration_since(start).as_secs_f64() * 1000.0),
        "node": e.node,
        "index": e.index,
        "sub": e.sub,
        "object": format!("0x{:04X}:{:02X}", e.index, e.sub),
        "kind": e.kind.as_str(),
        "data": e.data.iter().map(|b| format!("{b:02x}")).collect::<String>(),
        "value": value,
        "abort": e.abort.map(|c| format!("0x{c:08X}")),
    })
}

fn lock(r: &RigHandle) -> std::sync::MutexGuard<'_, Rig> {
    r.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs the rig on `transport` until the transport closes: every 1 ms of (tokio) time each node
/// runs one drive cycle, and received frames are handled at once. The drives keep their own
/// clock, as real ones do: before a frame is handled, every cycle that is due has run (at its
/// nominal time), so a SYNC latches the state of the last cycle before it arrived, never an
/// older one. (A plain interval would leave that to the timer, which fires at millisecond
/// granularity and late when the process was descheduled.) Frames the rig cannot send because
/// its own port is bus-off are lost, as on a real bus.
pub async fn run(rig: RigHandle, transport: Arc<dyn Transport>) -> Result<(), Error> {
    const CYCLE: Duration = Duration::from_millis(1);
    let mut next = Instant::now(); // the first cycle (boot-up) at once
    loop {
        let mut out = Vec::new();
        tokio::select! {
            biased;
            _ = tokio::time::sleep_until(next) => catch_up(&rig, &mut next, CYCLE, &mut out),
            r = transport.recv() => {
                let f = r?;
                // Drive cycles first: a SYNC arriving at the same instant as a cycle samples that
                // cycle's position (and a start frame takes effect from the next cycle).
                catch_up(&rig, &mut next, CYCLE, &mut out);
                out.extend(lock(&rig).on_frame(&f, Instant::now()));
            }
        }
        for f in out {
            match transport.send(f).await {
                Ok(()) | Err(redres_canopen::Error::BusOff) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

/// Runs every drive cycle due by now, each at its nominal time, and advances `next`.
fn catch_up(rig: &RigHandle, next: &mut Instant, cycle: Duration, out: &mut Vec<CanFrame>) {
    let now = Instant::now();
    if *next > now {
        return;
    }
    let mut r = lock(rig);
    while *next <= now {
        out.extend(r.tick(*next));
        *next += cycle;
    }
}

/// Serves the rig over cannelloni TCP: the rig sits on an internal bus and every accepted
/// client is bridged onto it (several clients see each other's frames, as on one CAN bus).
pub async fn serve_tcp(listener: tokio::net::TcpListener, rig: RigHandle) -> Result<(), Error> {
    let bus = Bus::new();
    bus.set_logging(false);
    let port: Arc<dyn Transport> = Arc::new(bus.attach("rig"));
    let sim = tokio::spawn(run(rig.clone(), port));
    loop {
        if sim.is_finished() {
            return Ok(());
        }
        let t = match CannelloniTransport::accept(&listener).await {
            Ok(t) => t,
            Err(e) => {
                tracing::warn!("cannelloni client rejected: {e}");
                continue;
            }
        };
        tracing::info!("cannelloni client {} connected", t.peer());
        let peer = t.peer().to_string();
        lock(&rig).note(
            Instant::now(),
            serde_json::json!({"kind": "client_connected", "peer": peer}),
        );
        let p = bus.attach("tcp client");
        let rig2 = rig.clone();
        tokio::spawn(async move {
            loop {
                let r = tokio::select! {
                    r = t.recv() => match r { Ok(f) => p.send(f).await, Err(e) => Err(e) },
                    r = p.recv() => match r { Ok(f) => t.send(f).await, Err(e) => Err(e) },
                };
                if let Err(e) = r {
                    // The drives keep running: only their own supervision (IPM buffer,
                    // consumer heartbeat 0x1016) stops them, as on a bus whose master died.
                    tracing::info!("cannelloni client {} gone: {e}", t.peer());
                    let mut r = lock(&rig2);
                    let positions: serde_json::Map<String, serde_json::Value> = r
                        .nodes()
                        .iter()
                        .map(|n| {
                            (
                                n.id().to_string(),
                                serde_json::json!(n.drive.motor.position()),
                            )
                        })
                        .collect();
                    r.note(
                        Instant::now(),
                        serde_json::json!({"kind": "client_gone", "peer": peer,
                            "positions": positions}),
                    );
                    return;
                }
            }
        });
    }
}
