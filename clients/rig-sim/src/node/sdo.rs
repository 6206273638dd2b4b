//! The SDO face of the simulated EPOS2: every read and write is checked against the attribute
//! table ([`super::od`]) before any object-specific behaviour, in the order a CANopen server
//! checks (CiA 301 §7.2.4.3.17 abort codes; maxon's own list of the codes it uses: *EPOS4
//! Communication Guide*, 2019-11, Table 6-20 — the EPOS2 Communication Guide was not in the
//! corpus read, and the EPOS4's table is the closest maxon document):
//!
//! | condition | abort |
//! |---|---|
//! | object does not exist | 0x06020000 |
//! | sub-index does not exist | 0x06090011 |
//! | read of a write-only object | 0x06010001 |
//! | write to a read-only or const object | 0x06010002 |
//! | data length ≠ the object's type size | 0x06070010 |
//! | value outside the documented range (or an enumerated value the drive lacks) | 0x06090030 |
//!
//! maxon's table lists only 0x06090030 for range errors (not the CiA 301 variants 0x06090031 /
//! 0x06090032 "too high / too low"), so the sim uses 0x06090030 for every range error.
//! PDO-specific codes (0x06040041, 0x06040042, 0x06010003, 0x08000022) are in [`super::pdo`].
//!
//! Every access answered at this level is recorded in an [`SdoLogEntry`] (the rig writes them
//! as JSON lines with `--sdo-log`), so a test can assert that a configuration drew no abort.

use super::od::{self, DataType};
use super::DriveState;
use redres_canopen::epos2::{ipm_status, mode};
use redres_canopen::sdo::{AbortCode, ObjectDictionary};
use tokio::time::Instant;

/// Manufacturer device name (0x1008, EDS: Const visible string; the text is the sim's own).
pub const DEVICE_NAME: &[u8] = b"EPOS2 (redres-rig-sim)";

/// Kind of SDO access.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SdoKind {
    /// Upload (the master reads).
    Read,
    /// Download (the master writes).
    Write,
}

impl SdoKind {
    /// "read" / "write".
    pub fn as_str(self) -> &'static str {
        match self {
            SdoKind::Read => "read",
            SdoKind::Write => "write",
        }
    }
}

/// One SDO access the drive answered (at object-dictionary level; protocol-level aborts such as
/// a toggle error are not included).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SdoLogEntry {
    /// Bus time of the request's last frame.
    pub at: Option<Instant>,
    /// Node id.
    pub node: u8,
    /// Object index.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Read or write.
    pub kind: SdoKind,
    /// Little-endian value bytes: written, or read back (empty when aborted).
    pub data: Vec<u8>,
    /// The abort code, if the access was refused.
    pub abort: Option<u32>,
}

/// Entries of the error history 0x1003 the sim keeps (newest first).
const HISTORY_LEN: usize = 5;

impl DriveState {
    /// The value the drive holds for a readable `index:sub`, encoded (no logging, no checks
    /// beyond existence). Used by SDO uploads and TPDOs.
    pub(super) fn read_value(&self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode> {
        let at = od::attr(index, sub)?;
        if at.dtype == DataType::Str {
            return Ok(DEVICE_NAME.to_vec());
        }
        let v = self
            .live(index, sub)
            .unwrap_or_else(|| self.val(index, sub));
        Ok(at.dtype.encode(v))
    }

    /// Values computed from the drive's state rather than stored.
    fn live(&self, index: u16, sub: u8) -> Option<i64> {
        let m = &self.motor;
        Some(match (index, sub) {
            (0x1001, 0) => self.error_register as i64,
            (0x1003, 0) => self.errors.len().min(HISTORY_LEN) as i64,
            (0x1003, k) => self
                .errors
                .iter()
                .rev()
                .nth(k as usize - 1)
                .map_or(0, |&c| c as i64),
            (0x603F, 0) => match self.cia.state() {
                redres_canopen::cia402::State::Fault
                | redres_canopen::cia402::State::FaultReactionActive => {
                    self.errors.last().copied().unwrap_or(0) as i64
                }
                _ => 0,
            },
            (0x1400..=0x1403 | 0x1600..=0x1603 | 0x1800..=0x1803 | 0x1A00..=0x1A03, _) => {
                self.pdo.read(index, sub)?
            }
            (0x2027, 0) | (0x6078, 0) => {
                (m.current() * 1000.0).round().clamp(-32768.0, 32767.0) as i64
            }
            // The averaging filter of 0x2027/0x2028 is not described in the documents read;
            // the sim reports the 1 ms value.
            (0x2028, 0) | (0x606C, 0) => self.to_rpm(m.velocity()).round() as i64,
            (0x20C4, 1) => self.interp_status() as i64,
            (0x20F4, 0) => (self.demand.0 - m.position())
                .round()
                .clamp(-32768.0, 32767.0) as i64,
            (0x6040, 0) => self.cia.controlword() as i64,
            (0x6041, 0) => self.statusword() as i64,
            (0x6061, 0) => self.val(0x6060, 0),
            (0x6062, 0) => self.demand.0.round() as i64,
            (0x6064, 0) => m.position().round() as i64,
            (0x606B, 0) => self.to_rpm(self.demand.1).round() as i64,
            (0x60C4, 2) => (od::attr(0x60C4, 1).ok()?.default? - self.buffer.len() as i64).max(0),
            (0x60C4, 4) => self.buffer.len() as i64,
            _ => return None,
        })
    }

    fn log(&mut self, kind: SdoKind, index: u16, sub: u8, data: &[u8], abort: Option<AbortCode>) {
        self.sdo_log.push(SdoLogEntry {
            at: self.now,
            node: self.id,
            index,
            sub,
            kind,
            data: data.to_vec(),
            abort: abort.map(|c| c.0),
        });
    }

    fn sdo_read(&mut self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode> {
        if !od::attr(index, sub)?.access.readable() {
            return Err(AbortCode::WRITE_ONLY);
        }
        self.read_value(index, sub)
    }

    /// The checked write path shared by SDO downloads and RPDOs (which are checked for
    /// mappability when mapped, and reach here with the right length).
    pub(super) fn write_checked(&mut self, index: u16, sub: u8, d: &[u8]) -> Result<(), AbortCode> {
        let at = od::attr(index, sub)?;
        if !at.access.writable() {
            return Err(AbortCode::READ_ONLY);
        }
        let n = at.dtype.size().ok_or(AbortCode::READ_ONLY)?;
        if d.len() != n {
            return Err(AbortCode::LENGTH_MISMATCH);
        }
        let v = at.dtype.decode(d);
        let (lo, hi) = at.write_range();
        if at.dtype != DataType::U64 && !(lo..=hi).contains(&v) {
            return Err(AbortCode::INVALID_VALUE);
        }
        self.apply_write(index, sub, v, d)
    }

    /// Object-specific behaviour of a write that passed the generic checks.
    fn apply_write(&mut self, index: u16, sub: u8, v: i64, d: &[u8]) -> Result<(), AbortCode> {
        match (index, sub) {
            // CiA 301 §7.5.2.3: writing 0 to sub 0 deletes the error history; any other
            // value is refused.
            (0x1003, 0) if v != 0 => return Err(AbortCode::INVALID_VALUE),
            (0x1003, 0) => self.errors.clear(),
            (0x1016, _) | (0x1017, 0) => {
                self.values.insert((index, sub), v);
                self.hb_changed = true;
            }
            (0x1400..=0x1403 | 0x1600..=0x1603 | 0x1800..=0x1803 | 0x1A00..=0x1A03, _) => {
                self.write_pdo_param(index, sub, v as u32)?;
            }
            (0x20C1, 0) => self.push_record(d, true)?,
            (0x2210, 2) if !od::sensor_type_valid(v) => return Err(AbortCode::INVALID_VALUE),
            (0x6040, 0) => self.set_controlword(v as u16),
            (0x6060, 0) => {
                // The sim models profile position (1) and interpolated position (7) only; a
                // real EPOS2 also has 3, 6 and the maxon modes −1..−6. Refused here rather than
                // accepted and ignored.
                let m = v as i8;
                if m != mode::PROFILE_POSITION && m != mode::INTERPOLATED_POSITION {
                    return Err(AbortCode::INVALID_VALUE);
                }
                if self.ipm.active || self.ppm.moving() {
                    return Err(AbortCode::DEVICE_STATE);
                }
                self.values.insert((index, sub), v);
                self.mode_changed();
            }
            // AN-IPM p.16: "Writing to this object has no effect."
            (0x60C4, 4) => {}
            // Size of data record: 8 is the only value (range 8..8); nothing to store.
            (0x60C4, 5) => {}
            (0x60C4, 6) => self.buffer_clear(v != 0),
            _ => {
                self.values.insert((index, sub), v);
            }
        }
        Ok(())
    }

    /// 0x20C4:01 as the drive reports it (AN-IPM p.12–13, Table 13).
    pub(super) fn interp_status(&self) -> u16 {
        let mut s = self.ipm.sticky;
        let n = self.buffer.len();
        if self.ipm.enabled {
            s |= ipm_status::BUFFER_ENABLED;
        }
        if self.ipm.active {
            s |= ipm_status::IP_MODE_ACTIVE;
        }
        if n < self.val(0x20C4, 2) as usize {
            s |= ipm_status::UNDERFLOW_WARNING;
        }
        if n > self.val(0x20C4, 3) as usize {
            s |= ipm_status::OVERFLOW_WARNING;
        }
        s
    }
}

impl ObjectDictionary for DriveState {
    fn read(&mut self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode> {
        let r = self.sdo_read(index, sub);
        match &r {
            Ok(v) => {
                let v = v.clone();
                self.log(SdoKind::Read, index, sub, &v, None)
            }
            Err(c) => self.log(SdoKind::Read, index, sub, &[], Some(*c)),
        }
        r
    }

    fn write(&mut self, index: u16, sub: u8, d: &[u8]) -> Result<(), AbortCode> {
        let r = self.write_checked(index, sub, d);
        self.log(SdoKind::Write, index, sub, d, r.err());
        r
    }
}
