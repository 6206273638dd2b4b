//! The execution engine: runs one prepared plan on the six drives over a CANopen [`Master`].
//!
//! Sequence: NMT pre-operational → **check every drive's encoder resolution and sensor type**
//! (0x2210:01/02 against the configuration; a mismatch refuses the plan before any write) →
//! configure each drive by SDO (heartbeat producer 0x1017, consumer of the agent's heartbeat
//! 0x1016, RPDO1 = PVT record 0x20C1 on 0x200+node, RPDO2 = controlword on the shared *group*
//! COB-ID, TPDO1 = statusword + position, TPDO2 = current + IPM buffer status + velocity, both
//! on every SYNC, following-error window, quick-stop deceleration, profile parameters, IPM
//! underflow warning level) → NMT start → CiA 402 enable sequence → pre-position with a
//! profile-position move to the plan's sample 0 → interpolated position mode, buffers cleared
//! and pre-filled (fill checked by SDO) → **one group-RPDO frame with controlword 0x001F starts
//! all six** → stream PVT records (segment end points), one per segment, keeping each FIFO at
//! the pre-fill level → wait for every drive to leave ip mode at its final point → shutdown.
//! Every object mapped or written, with its source, is listed in [`redres_canopen::epos2`].
//!
//! Why a group RPDO: CAN is a broadcast medium, so one frame is received by all six drives in
//! the same bit time; an RPDO whose COB-ID is mapped to the controlword on every drive is the
//! CiA 301 way to make them act on one frame (NMT has no "start motion", and six SDO writes
//! would start the axes milliseconds apart). The same frame with controlword 0x0002 is the
//! quick stop of all six; a drive that is not NMT operational ignores PDOs and gets its quick
//! stop by SDO (after NMT pre-operational if it was stopped).
//!
//! The concerns live in submodules: [`configure`] (up to the pre-filled buffers),
//! [`stream`] (start, PVT streaming, end of plan), [`supervise`] (frames and checks that make a
//! fault), [`stop`] (quick stop and its confirmation), [`track`] (the record: samples, tracking
//! against the drives' own clock).
//!
//! Monitoring, at every 1 ms tick and on every received frame: EMCY (any code ≠ 0), heartbeat
//! loss (consumer timeout), reboot (boot-up frame), statusword leaving Operation enabled, IPM
//! buffer error bits, missed TPDOs, the IPM underflow warning while the agent's own count of
//! records sent and consumed says the FIFO is well above the warning level (lost PVT frames),
//! CAN send failures (bus-off). Any of them → quick stop of all six in the same tick (frames are
//! handled as they arrive, so the reaction is within the 1 ms tick of bus time), then
//! confirmation that each drive is still (see [`stop`]).

mod configure;
mod faults;
mod stop;
mod stream;
mod supervise;
mod track;

pub use configure::pdo_layout;
pub use faults::{describe_code, read_faults, reset_faults, DriveFaults, ResetReport};
pub use stop::{StillCheck, StopSample};

use crate::config::{AgentConfig, Input};
use crate::motion::MotionPlan;
use crate::record::{DriveRecord, ExecutionRecord, Outcome};
use redres_canopen::heartbeat::{self, Consumer};
use redres_canopen::master::{Master, Received};
use redres_canopen::nmt::NmtState;
use redres_canopen::{CanFrame, Transport};
use std::collections::{BTreeMap, VecDeque};
use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc::UnboundedReceiver;
use tokio::time::{Instant, MissedTickBehavior};

/// The drive's control cycle, s (EPOS2: 1 kHz position loop; the simulated rig's tick). A
/// sample's position belongs to some instant from one cycle before the SYNC it answers to its
/// reception; the drives' plan clock starts when they take the start frame.
pub const DRIVE_CYCLE_S: f64 = 0.001;

/// The IPM underflow warning level (0x20C4:02) is set this many records below the pre-fill.
/// While streaming, the agent keeps each FIFO at the pre-fill level; a drive that reports the
/// underflow warning while the agent's own count (records sent before the SYNC, minus the most
/// the drive can have consumed by then) is still above the level + [`BUFFER_CHECK_MARGIN`] has
/// lost PVT frames.
pub const BUFFER_WARNING_SLACK: usize = 4;

/// Records of margin in the lost-frame check (bus-time jitter of a record around a SYNC).
pub const BUFFER_CHECK_MARGIN: usize = 2;

type Cause = String;

/// Why a step did not complete.
#[derive(Debug)]
enum Halt {
    /// A fault: quick stop, `failed` record.
    Fault(Cause),
    /// The rig is not fit for the plan and nothing moved (e.g. encoder resolution): `refused`.
    Refused(Cause),
}

impl From<String> for Halt {
    fn from(c: String) -> Self {
        Halt::Fault(c)
    }
}

/// One SYNC the drive has not answered yet.
#[derive(Clone, Copy, Debug)]
struct PendingSync {
    /// When the agent sent it.
    at: Instant,
    /// PVT records sent to this drive before it.
    sent: usize,
}

#[derive(Debug, Default)]
struct Live {
    axis: usize,
    statusword: Option<u16>,
    position: Option<i32>,
    /// Following error actual 0x20F4 latched with `position`, qc.
    following: Option<i16>,
    velocity_rpm: Option<i32>,
    current_ma: i16,
    ipm_status: u16,
    /// Last NMT state from the drive's heartbeat.
    nmt: Option<NmtState>,
    /// Consecutive samples with the underflow warning while the agent's count says the FIFO is
    /// well above the warning level.
    buffer_deficit: u32,
    /// The SYNCs this drive has not answered yet (each SYNC yields one TPDO1 + TPDO2, in
    /// order), so samples are labelled with the SYNC that latched them even when the transport
    /// delays the answer.
    pending_syncs: VecDeque<PendingSync>,
    tpdo_seen: bool,
    missed: u32,
    fresh: bool,
    sent: usize,
    still: StillCheck,
    stopped_confirmed: bool,
    rec: DriveRecord,
    /// Per sample: the drive reported ip mode active (statusword bit 12).
    ip_active: Vec<bool>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Preposition,
    Motion,
    Stopping,
}

struct Exec<'a> {
    cfg: &'a AgentConfig,
    motion: &'a MotionPlan,
    master: Master,
    events: UnboundedReceiver<Received>,
    origin: Instant,
    motion_start: Option<Instant>,
    last_sync: Instant,
    next_sync: Instant,
    sync_enabled: bool,
    /// Whether the running [`Exec::run_loop`] has sent a SYNC yet. Between loops (enable,
    /// the buffer pre-fill by SDO) no SYNC is sent, so the loop's first SYNC tick has no SYNC
    /// of its own before it that a TPDO could have answered: it must not count as a miss.
    synced_in_loop: bool,
    hb: Consumer,
    live: BTreeMap<u8, Live>,
    events_log: Vec<(Instant, String, Option<u8>, String)>,
    quick_stop_at: Option<Instant>,
    /// When every drive was configured: a boot-up frame received after that is a reboot.
    configured_at: Option<Instant>,
    /// Where the agent last left each drive (checked before anything is written).
    last_known: crate::spool::RigState,
    /// The spool's samples journal while the plan runs.
    journal: Option<crate::spool::Journal>,
    /// SYNCs since the journal was last handed to the OS.
    journal_syncs: u32,
}

/// Called once every drive is configured and before the first frame that can move one (the
/// enable sequence and the pre-positioning move): writes the durable started mark and tells
/// the service. `Err(cause)` refuses the plan with nothing moved.
pub type BeforeMotion<'a> =
    Box<dyn FnOnce() -> Pin<Box<dyn Future<Output = Result<(), String>> + Send + 'a>> + Send + 'a>;

/// What the agent loop adds to an execution: the hook before the first motion frame, where
/// it last left each drive, and the samples journal.
#[derive(Default)]
pub struct Options<'a> {
    /// See [`BeforeMotion`].
    pub before_motion: Option<BeforeMotion<'a>>,
    /// Per node, where the agent last left it (empty: nothing known, no check).
    pub last_known: crate::spool::RigState,
    /// Append the measured samples here while the plan runs (every 20 ms).
    pub journal: Option<std::path::PathBuf>,
}

impl Exec<'_> {
    fn t_rel(&self, at: Instant) -> f64 {
        signed_secs(at, self.motion_start.unwrap_or(self.origin))
    }

    fn event(&mut self, kind: &str, node: Option<u8>, detail: String) {
        tracing::info!(kind, ?node, "{detail}");
        self.events_log
            .push((Instant::now(), kind.to_string(), node, detail));
    }

    fn input_of(&self, node: u8) -> Input {
        self.live
            .get(&node)
            .map(|l| self.cfg.axes[l.axis].input)
            .unwrap_or(Input::Theta1)
    }

    fn nodes(&self) -> Vec<u8> {
        self.live.keys().copied().collect()
    }

    async fn send(&self, f: CanFrame) -> Result<(), Cause> {
        self.master.send(f).await.map_err(|e| match e {
            redres_canopen::Error::BusOff => "CAN bus-off: the agent cannot transmit".to_string(),
            e => format!("CAN send failed: {e}"),
        })
    }

    async fn group_controlword(&self, value: u16) -> Result<(), Cause> {
        let f = CanFrame::new(self.cfg.timing.group_cob_id, &value.to_le_bytes())
            .map_err(|e| e.to_string())?;
        self.send(f).await
    }

    async fn sdo_w(&self, node: u8, index: u16, sub: u8, data: &[u8]) -> Result<(), Cause> {
        self.master
            .sdo_write(node, index, sub, data)
            .await
            .map_err(|e| format!("node {node}: SDO write {index:#06x}:{sub}: {e}"))
    }

    async fn sdo_r(&self, node: u8, index: u16, sub: u8) -> Result<Vec<u8>, Cause> {
        self.master
            .sdo_read(node, index, sub)
            .await
            .map_err(|e| format!("node {node}: SDO read {index:#06x}:{sub}: {e}"))
    }

    /// Runs ticks until `phase` completes (Ok), a fault appears (Err) or `deadline` passes.
    async fn run_loop(&mut self, phase: Phase, deadline: Instant) -> Result<(), Cause> {
        let mut tick = tokio::time::interval(Duration::from_millis(1));
        tick.set_missed_tick_behavior(MissedTickBehavior::Skip);
        let sync_period = Duration::from_millis(self.cfg.timing.sync_period_ms);
        self.synced_in_loop = false;
        loop {
            tokio::select! {
                biased;
                ev = self.events.recv() => match ev {
                    Some(r) => {
                        if let Some(c) = self.handle(r, phase) {
                            return Err(c);
                        }
                    }
                    None => return Err("CAN transport closed".into()),
                },
                _ = tick.tick() => {
                    let now = Instant::now();
                    if self.sync_enabled && now >= self.next_sync {
                        if let Some(c) = self.on_sync(now, phase) {
                            return Err(c);
                        }
                        let r = self.send(redres_canopen::sync::frame(None)).await;
                        if phase != Phase::Stopping {
                            r?;
                        }
                        self.synced_in_loop = true;
                        self.last_sync = now;
                        self.spool_samples();
                        // Fixed cadence; after a long stall, restart it rather than burst.
                        self.next_sync += sync_period;
                        if now > self.next_sync + sync_period {
                            self.next_sync = now + sync_period;
                        }
                    }
                    if phase == Phase::Motion {
                        self.stream(now).await?;
                    }
                    if let Some(c) = self.check(now, phase) {
                        return Err(c);
                    }
                    if self.phase_done(phase, now) {
                        return Ok(());
                    }
                    if now >= deadline {
                        return Err(match phase {
                            Phase::Preposition => "pre-positioning did not reach the first sample in time".into(),
                            Phase::Motion => "the drives did not finish the plan in time".into(),
                            Phase::Stopping => "not every drive confirmed the quick stop".into(),
                        });
                    }
                }
            }
        }
    }

    fn phase_done(&self, phase: Phase, now: Instant) -> bool {
        match phase {
            Phase::Preposition => self.prepositioned(),
            Phase::Motion => self.plan_finished(now),
            Phase::Stopping => self.live.values().all(|l| l.stopped_confirmed),
        }
    }
}

/// `at − base` in seconds, negative when `at` is earlier.
fn signed_secs(at: Instant, base: Instant) -> f64 {
    if at >= base {
        (at - base).as_secs_f64()
    } else {
        -(base - at).as_secs_f64()
    }
}

/// Executes `motion` on the drives reachable through `transport` and returns the record.
/// Never panics on bus errors: every failure after the first write ends in a quick stop and a
/// `failed` record; a drive whose encoder configuration differs from the agent's is `refused`
/// before anything is written to any drive.
pub async fn execute(
    transport: Arc<dyn Transport>,
    cfg: &AgentConfig,
    motion: &MotionPlan,
    plan_sha256: Option<String>,
) -> ExecutionRecord {
    execute_with(transport, cfg, motion, plan_sha256, Options::default()).await
}

/// [`execute`] with the agent loop's [`Options`]: the drives' state, error register, error
/// history and position are checked first (a drive in FAULT, or elsewhere than the agent left
/// it, refuses the plan before any write); `before_motion` runs after the configuration and
/// before the first frame that can move a drive.
pub async fn execute_with(
    transport: Arc<dyn Transport>,
    cfg: &AgentConfig,
    motion: &MotionPlan,
    plan_sha256: Option<String>,
    opts: Options<'_>,
) -> ExecutionRecord {
    let Options {
        before_motion,
        last_known,
        journal,
    } = opts;
    let (mut master, events) = Master::new(transport.clone());
    master.sdo_timeout = Duration::from_millis(100);
    let now = Instant::now();
    let live = cfg
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            (
                a.node,
                Live {
                    axis: i,
                    rec: DriveRecord {
                        node: a.node,
                        input: a.input.name().to_string(),
                        ..Default::default()
                    },
                    ..Default::default()
                },
            )
        })
        .collect();
    // The agent's own heartbeat, consumed by the drives (0x1016).
    let hb_t = transport.clone();
    let (hb_id, hb_ms) = (cfg.timing.master_node_id, cfg.timing.master_heartbeat_ms);
    let hb_task = tokio::spawn(async move {
        let mut iv = tokio::time::interval(Duration::from_millis(hb_ms.max(1)));
        loop {
            iv.tick().await;
            let _ = hb_t
                .send(heartbeat::frame(hb_id, NmtState::Operational))
                .await;
        }
    });
    let mut ex = Exec {
        cfg,
        motion,
        master,
        events,
        origin: now,
        motion_start: None,
        last_sync: now,
        next_sync: now,
        sync_enabled: false,
        synced_in_loop: false,
        hb: Consumer::new(),
        live,
        events_log: Vec::new(),
        quick_stop_at: None,
        configured_at: None,
        last_known,
        journal: None,
        journal_syncs: 0,
    };
    let result: Result<(), Halt> = async {
        ex.check_drive_states().await?;
        ex.check_encoders().await?;
        ex.configure().await?;
        if let Some(hook) = before_motion {
            hook().await.map_err(Halt::Refused)?;
            ex.event(
                "execution_started",
                None,
                "started mark written (fsync) and the start acknowledged by the service".into(),
            );
        }
        if let Some(p) = &journal {
            ex.journal = match crate::spool::Journal::open(p) {
                Ok(j) => Some(j),
                Err(e) => {
                    tracing::warn!(path = %p.display(), "samples journal unavailable: {e}");
                    None
                }
            };
        }
        ex.enable_and_preposition().await?;
        ex.prepare_ipm().await?;
        ex.start_and_run().await?;
        Ok(())
    }
    .await;
    let (status, cause, qs) = match result {
        Ok(()) => {
            ex.finish().await;
            (Outcome::Completed, None, None)
        }
        Err(Halt::Refused(cause)) => {
            ex.event("refused", None, cause.clone());
            // The wire form's rule: a refusal's first event says why.
            if let Some(e) = ex.events_log.pop() {
                let at = ex.events_log.first().map_or(e.0, |f| f.0);
                ex.events_log.insert(0, (at, e.1, e.2, e.3));
            }
            (Outcome::Refused, Some(cause), None)
        }
        Err(Halt::Fault(cause)) => {
            let qs = ex.quick_stop(&cause).await;
            (Outcome::Failed, Some(cause), Some(qs))
        }
    };
    hb_task.abort();
    ex.into_record(status, cause, qs, plan_sha256)
}
