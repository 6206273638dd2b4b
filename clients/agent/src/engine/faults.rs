//! Before anything is written: is each drive as the agent left it? And, while the plan runs,
//! the measured samples handed to the spool.
//!
//! Why it exists: a drive found in FAULT stopped for a reason nobody has looked at yet (an
//! agent that died mid-motion and left the drives to their IPM underflow or heartbeat
//! supervision, a power cut, a cable). Resetting it silently and moving on would run a plan
//! from wherever the last one stopped, with the cause unknown. So the agent reads each drive's
//! statusword (0x6041, CiA 402 §6.3.2: bit 3 = fault), error register (0x1001, CiA 301
//! §7.5.2.2), error history (0x1003, CiA 301 §7.5.2.3: sub 0 the number of entries, sub 1 the
//! newest, the error code in the low 16 bits) and error code (0x603F, CiA 402: the code of the
//! last error that caused the fault), and refuses the plan naming drive and code. Only the
//! operator's `redres-agent reset-faults --node N` clears it. The same holds for a drive whose
//! position actual (0x6064) is not where the agent last left it (someone may have moved the
//! rig), or whose last motion was interrupted (the agent does not know where it stopped).

use super::{Exec, Halt};
use crate::spool::{Known, SpooledSample};
use redres_canopen::cia402::statusword as sw;
use redres_canopen::epos2::obj;

/// CiA 301 pre-defined error field (error history).
pub const ERROR_HISTORY: u16 = 0x1003;
/// CiA 402 error code: the last error that caused the drive's fault.
pub const ERROR_CODE: u16 = 0x603F;

/// SYNCs between two hand-overs of the samples journal to the OS (20 ms at 5 ms: six drives'
/// four samples, about 2 KB, one write).
const JOURNAL_EVERY_SYNCS: u32 = 4;

fn le(d: &[u8]) -> u32 {
    let mut b = [0u8; 4];
    let n = d.len().min(4);
    b[..n].copy_from_slice(&d[..n]);
    u32::from_le_bytes(b)
}

/// What one drive reports about its faults.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriveFaults {
    /// Statusword 0x6041.
    pub statusword: u16,
    /// Error register 0x1001.
    pub error_register: u8,
    /// Error code 0x603F.
    pub error_code: u16,
    /// Error history 0x1003:01.. (newest first), each entry as read (code in the low 16 bits).
    pub history: Vec<u32>,
    /// Position actual 0x6064, qc.
    pub position: i32,
}

impl DriveFaults {
    /// Whether the drive is in FAULT (or its fault reaction): statusword bit 3.
    pub fn in_fault(&self) -> bool {
        self.statusword & sw::FAULT != 0
    }

    /// For people: `statusword 0x0208 (fault), error code 0xFF0C, error register 0x01,
    /// history [0xFF0C]`.
    pub fn describe(&self) -> String {
        let hist: Vec<String> = self
            .history
            .iter()
            .map(|h| format!("{:#06X}", h & 0xFFFF))
            .collect();
        format!(
            "statusword {:#06x}{}, error code 0x603F = {:#06X} ({}), error register 0x1001 = \
             {:#04x}, error history 0x1003 = [{}]",
            self.statusword,
            if self.in_fault() { " (FAULT)" } else { "" },
            self.error_code,
            describe_code(self.error_code),
            self.error_register,
            hist.join(", ")
        )
    }
}

/// Names of the EMCY/error codes the agent meets (EPOS2 Firmware Specification error table,
/// as listed in [`redres_canopen::epos2`]; 0x8130 also CiA 301 "life guard error or heartbeat
/// error").
pub fn describe_code(code: u16) -> &'static str {
    use redres_canopen::epos2::emcy;
    match code {
        0 => "no error",
        emcy::IPM_ERROR => "interpolated position mode error (IPM buffer underflow/overflow)",
        emcy::HEARTBEAT_ERROR => "CAN life guarding or heartbeat error",
        emcy::FOLLOWING_ERROR => "following error",
        emcy::OVERCURRENT => "overcurrent",
        emcy::CAN_BUS_OFF => "CAN bus off",
        emcy::SYSTEM_OVERLOADED => "system overloaded",
        _ => "see the EPOS2 firmware specification's error table",
    }
}

/// Reads statusword, error register, error code, error history and position of `node`.
pub async fn read_faults(
    m: &redres_canopen::master::Master,
    node: u8,
) -> Result<DriveFaults, String> {
    let r = |index: u16, sub: u8| async move {
        m.sdo_read(node, index, sub)
            .await
            .map(|d| le(&d))
            .map_err(|e| format!("node {node}: SDO read {index:#06x}:{sub}: {e}"))
    };
    let statusword = r(obj::STATUSWORD, 0).await? as u16;
    let error_register = r(obj::ERROR_REGISTER, 0).await? as u8;
    let error_code = r(ERROR_CODE, 0).await? as u16;
    let n = r(ERROR_HISTORY, 0).await?.min(16) as u8;
    let mut history = Vec::new();
    for sub in 1..=n {
        history.push(r(ERROR_HISTORY, sub).await?);
    }
    let position = r(obj::POSITION_ACTUAL, 0).await? as i32;
    Ok(DriveFaults {
        statusword,
        error_register,
        error_code,
        history,
        position,
    })
}

impl Exec<'_> {
    /// Refuses the plan, before anything is written, when a drive is in FAULT, its last
    /// motion was interrupted, or it is farther than `timing.restart_position_tolerance` from
    /// where the agent last left it.
    pub(super) async fn check_drive_states(&mut self) -> Result<(), Halt> {
        let tol = self.cfg.timing.restart_position_tolerance;
        let mut wrong = Vec::new();
        for node in self.nodes() {
            let name = self.input_of(node).name();
            let f = read_faults(&self.master, node).await?;
            if f.in_fault() {
                wrong.push(format!(
                    "node {node} ({name}) is in FAULT: {}; find the cause, then clear it with \
                     `redres-agent reset-faults --node {node}`",
                    f.describe()
                ));
                continue;
            }
            match self.last_known.get(&node) {
                Some(Known::Unknown { why }) => wrong.push(format!(
                    "node {node} ({name}): where it stopped is unknown ({why}); it is at {} qc \
                     now; check the rig, then `redres-agent reset-faults --node {node}`",
                    f.position
                )),
                Some(Known::At { position, since }) => {
                    let d = (f.position as f64 - *position as f64).abs();
                    if d > tol {
                        wrong.push(format!(
                            "node {node} ({name}): position actual 0x6064 = {} qc, {d:.0} qc from \
                             where the agent left it ({position} qc, {since}; limit \
                             timing.restart_position_tolerance = {tol} qc): someone may have moved \
                             the rig; check it, then `redres-agent reset-faults --node {node}`",
                            f.position
                        ));
                    }
                }
                None => {}
            }
            if f.error_register != 0 || !f.history.is_empty() {
                self.event(
                    "drive_errors",
                    Some(node),
                    format!("not in fault; {}", f.describe()),
                );
            }
        }
        if !wrong.is_empty() {
            return Err(Halt::Refused(format!(
                "drives not as the agent left them, nothing was written or moved: {}",
                wrong.join("; ")
            )));
        }
        self.event(
            "drives_checked",
            None,
            "no drive in FAULT; every position where the agent left it".into(),
        );
        Ok(())
    }

    /// Every [`JOURNAL_EVERY_SYNCS`] SYNCs, appends the samples measured since to the spool's
    /// journal and hands it to the OS.
    pub(super) fn spool_samples(&mut self) {
        let Some(j) = self.journal.as_mut() else {
            return;
        };
        self.journal_syncs += 1;
        if self.journal_syncs < JOURNAL_EVERY_SYNCS {
            return;
        }
        self.journal_syncs = 0;
        for (&node, l) in &self.live {
            let from = j.written.get(&node).copied().unwrap_or(0);
            let r = &l.rec;
            let n = r.t.len().min(r.position.len()).min(r.current.len());
            for k in from..n {
                j.push(&SpooledSample {
                    node,
                    input: r.input.clone(),
                    t: r.t[k],
                    position: r.position[k],
                    counts: r.position_counts.get(k).copied().unwrap_or_default(),
                    current: r.current[k],
                });
            }
            j.written.insert(node, n.max(from));
        }
        j.flush();
    }
}

/// What `redres-agent reset-faults` found and did on one drive.
#[derive(Clone, Debug, PartialEq)]
pub struct ResetReport {
    /// Node.
    pub node: u8,
    /// Before the reset.
    pub before: DriveFaults,
    /// After it.
    pub after: DriveFaults,
    /// Whether a fault reset was sent (the drive was in FAULT).
    pub reset_sent: bool,
}

/// The operator's explicit fault reset of `nodes`: reads each drive's faults, sends the CiA 402
/// fault reset (controlword bit 7 rising edge, 0x0080, then 0x0000 to leave the bit low) by
/// SDO to a drive in FAULT, and reads it back. Nothing is enabled and nothing moves. `Err`
/// names a drive that stays in FAULT or does not answer.
pub async fn reset_faults(
    transport: std::sync::Arc<dyn redres_canopen::Transport>,
    nodes: &[u8],
) -> Result<Vec<ResetReport>, String> {
    use redres_canopen::cia402::controlword as cw;
    let (mut m, _events) = redres_canopen::master::Master::new(transport);
    m.sdo_timeout = std::time::Duration::from_millis(200);
    let mut out = Vec::new();
    for &node in nodes {
        let before = read_faults(&m, node).await?;
        let reset_sent = before.in_fault();
        if reset_sent {
            for c in [cw::FAULT_RESET, cw::DISABLE_VOLTAGE] {
                m.sdo_write(node, obj::CONTROLWORD, 0, &c.to_le_bytes())
                    .await
                    .map_err(|e| format!("node {node}: SDO write controlword {c:#06x}: {e}"))?;
            }
        }
        let after = read_faults(&m, node).await?;
        if after.in_fault() {
            return Err(format!(
                "node {node} is still in FAULT after the fault reset: {}",
                after.describe()
            ));
        }
        out.push(ResetReport {
            node,
            before,
            after,
            reset_sent,
        });
    }
    Ok(out)
}
