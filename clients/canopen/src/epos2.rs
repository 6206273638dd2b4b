//! maxon EPOS2 specifics: object indices, operation modes, the PVT interpolation data record
//! (0x20C1) of Interpolated Position Mode, the interpolation buffer status bits, and the
//! emergency codes the agent reacts to.
//!
//! # What was verified, and where
//! Verified against maxon's *EPOS Application Note "Interpolation Position Mode"* (Edition
//! December 2008, for EPOS2 50/5 firmware ≥ 0x2101), pages 7–16, read as stored public copies
//! (manualshive.com / manualmachine.com mirrors) through the search tool:
//! - IPM is operation mode **7** (0x6060), "as specified in DSP 402 V3.0" (p. 7).
//! - Interpolation data record **0x20C1:00**, write-only, PDO-mappable, complex data structure
//!   0x0040 of 8 bytes: **position int32 (LSB) \[position units, qc], velocity int24 [velocity
//!   units, rpm\], time uint8 \[ms\] (MSB)**; "normally mapped to a RxPDO with transmission type
//!   255" (pp. 7, 11, 12).
//! - "A data record with time = 0 changes the state to Interpolation inactive without any
//!   error"; "in the Interpolation active state at least two data records have to be in the
//!   FIFO, otherwise a Queue underflow Emergency will be launched and the drive changes to
//!   Fault reaction state" (p. 12).
//! - The FIFO is a circular buffer of **64 entries** (p. 8); 0x60C4:02 actual buffer size,
//!   0x60C4:03 organisation (0 = FIFO), 0x60C4:04 buffer position (used entries, 0..64, RO in
//!   effect), 0x60C4:05 size of data record = 8 (pp. 8, 16).
//! - 0x20C4:01 interpolation buffer status (u16): bit 0 underflow warning, 1 overflow warning,
//!   2 velocity warning, 3 acceleration warning, 8 underflow error, 9 overflow error,
//!   (10, 11 velocity/acceleration error: the mirror's table is garbled there), 14 buffer
//!   enabled, 15 ip mode active; 0x20C4:02 underflow warning level (default 4), 0x20C4:03
//!   overflow warning level (default 60) (pp. 12–13).
//! - Controlword bit 4 "enable ip mode" (0 → inactive, 1 → active), bit 8 halt; statusword
//!   bit 12 "ip mode active", bit 10 target reached (p. 10).
//! - An error during interpolation makes the EPOS2 react as for that error (disable, switch on
//!   disabled); IPM restarts only through Operation enabled again (p. 21).
//!
//! Verified against the **device error-code table of the EPOS2 Firmware Specification**
//! (section 4.3, p. 4-19) as transcribed in open-source EPOS2 drivers read through the search
//! tool's code corpus: a C++ EPOS2 wrapper over maxon's VCS library (`EposMotorController.cpp`,
//! Creare 2016, `lookupDeviceError`, which cites that section), a MATLAB EPOS2 error table and
//! the libEPOS error tables (whose EPOS-1 list agrees up to 0xFF0B). All agree:
//! - **0xFF0C = "Interpolated Position Mode Error"** — one code for IPM errors; the issue's
//!   "underflow raises EMCY 0xFF0C" is right, and an overflow raises the same code (the agent
//!   tells them apart by 0x20C4:01 bits 8/9).
//! - **0xFF0B = "System Overloaded Error"**, *not* an IPM overflow (the earlier guess was wrong;
//!   fixed here and in the simulator, which now raises 0xFF0C for an overflow too).
//! - 0x8611 Following Error, 0x8130 "CAN Life Guarding Error or Heartbeat Error", 0x2310
//!   Overcurrent Error, and **0x81FD "CAN Bus Off Error"** (maxon's own code; the CiA 301
//!   0x8140 "recovered from bus off" used before was replaced).
//!
//! Verified against libEPOS as extended for EPOS2 IPM in the MRROC++ framework (ptroja/mrrocpp,
//! `epos.h`/`epos.cc`, Warsaw University of Technology), which drives EPOS2 PVT motion:
//! - **0x60C4:06 buffer clear**: writing 0 clears the input buffer and all data records and
//!   disables access, writing 1 re-enables access ("clearPvtBuffer"); 0x60C4:02 is the actual
//!   (free) buffer size in records.
//! - 0x60C0 is the interpolation sub mode selection, an INTEGER16 at sub-index 0.
//!
//! # Every object the agent maps or writes, with its attributes and source
//! Abbreviations: **AN** = maxon *EPOS Application Note "Interpolation Position Mode"*, Dec.
//! 2008 (EPOS2 50/5, firmware ≥ 0x2101), section 3.6; **EDS** = maxon's Electronic Data Sheet
//! of the EPOS2 (`ObjectDictionary.eds`, "Electronic Data Sheet for EPOS2 70/10", file version
//! 2, modified 2011-03-02, software 0x2122; public copy in `Pejman712/CRF`,
//! `modules/Devices/CANopenDrivers/config/MaxonEPOS2/MaxonEPOS2.eds`), maxon's machine-readable
//! form of the *EPOS2 Firmware Specification* tables (`AccessType`, `PDOMapping`, `DataType`,
//! limits, defaults per sub-index; cited by section, e.g. \[2210sub1\]); **XDC** = maxon's own device description of the
//! EPOS3 (file `EPOS3_Maxon_Spindel_MaschineM3_24_01_2017.xdc`, vendor 0x000000FB, a public
//! copy read through the search tool's code corpus), whose CANopen object attributes (type,
//! access, `PDOmapping`) are given per object and agree with the EPOS2 tables where both were
//! read; **libepos** = Ralf Kaestner's EPOS library (ETH Zürich ASL, 2008), `sensor.h`;
//! **CiA 301/402** = the communication / drive profiles.
//!
//! Mapped into PDOs (all four are "PDO Mapping: Yes"/`TPDO`/`RPDO` in the sources named):
//! | object | what | type | access | PDO | source |
//! |---|---|---|---|---|---|
//! | 0x20C1:00 | interpolation data record (RPDO1) | 64-bit record | WO | RPDO | EDS \[20C1\]; AN §3.6.3 p. 11–12 ("should be mapped to a RxPDO with transmission type 255") |
//! | 0x6040:00 | controlword (RPDO2, group COB-ID) | UNSIGNED16 | rww | RPDO | EDS \[6040\], \[1600sub1\] default 0x60400010; CiA 402 |
//! | 0x6041:00 | statusword (TPDO1) | UNSIGNED16 | RO | TPDO | EDS \[6041\]; XDC (TxPDO 1 default 0x60410010) |
//! | 0x6064:00 | position actual value, qc (TPDO1) | INTEGER32 | RO | TPDO | EDS \[6064\]; XDC (TxPDO 1 default 0x60640020) |
//! | 0x20F4:00 | following error actual value, qc (TPDO1): position demand − actual, latched with the position, on the drive's own clock | INTEGER16 | RO | Yes | EDS \[20F4\] (`PDOMapping=1`, as the rig-sim's object dictionary transcribes it) |
//! | 0x6078:00 | current actual value, mA (TPDO2) | INTEGER16 | RO | TPDO | EDS \[6078\]; XDC (`PDOmapping="TPDO"`) |
//! | 0x20C4:01 | interpolation buffer status (TPDO2) | UNSIGNED16 | RO | Yes | AN §3.6.4 p. 12, Table 12; EDS \[20C4sub1\] |
//! | 0x606C:00 | velocity actual value, rpm (TPDO2) | INTEGER32 | RO | TPDO | EDS \[606C\]; XDC (`PDOmapping="TPDO"`, TxPDO 1 default 0x606C0020) |
//!
//! **Not mapped**: 0x60C4:04 *buffer position* (used entries, 0..64) is "PDO Mapping: No"
//! (AN p. 16, EDS \[60C4sub4\]; XDC and other vendors' CiA 402 tables agree). The agent reads it by SDO after the
//! pre-fill, and while running watches the 0x20C4:01 underflow warning (bit 0) against its own
//! count of records sent and consumed.
//!
//! Read by SDO: 0x2210:01 *pulse number incremental encoder 1* (UNSIGNED32, RW, PDO no,
//! range 16..2 500 000, factory value 500; EDS \[2210sub1\], XDC, libepos
//! `EPOS_SENSOR_SUBINDEX_PULSES`), 0x2210:02 *position sensor type* (UNSIGNED16, RW, PDO no,
//! default 1; EDS \[2210sub2\], XDC; libepos: 1 = incremental encoder with index
//! (3-channel), 2 = without index (2-channel), 3 = Hall sensors), 0x60C4:04 (above), 0x6061:00
//! modes of operation display, 0x6041, 0x6064, 0x606C (stop confirmation of a drive that is
//! not NMT operational).
//!
//! Written by SDO (none PDO-mapped): 0x1017:00 producer heartbeat time (UNSIGNED16 ms, CiA
//! 301); 0x1016:01 consumer heartbeat time (UNSIGNED32 node << 16 | ms, CiA 301); the PDO
//! communication and mapping parameters 0x1400–0x1403, 0x1600–0x1601, 0x1800–0x1803,
//! 0x1A00–0x1A01 in the CiA 301 order (COB-ID invalid, transmission type, count 0, entries,
//! count, COB-ID valid); 0x6065:00 following error window (UNSIGNED32 qc), 0x6085:00 quick stop
//! deceleration, 0x6081:00 profile velocity, 0x6083:00/0x6084:00 profile acceleration /
//! deceleration (UNSIGNED32, rpm and rpm/s; FS, CiA 402); 0x6060:00 modes of operation
//! (INTEGER8: 1 profile position, 7 IPM; AN p. 7); 0x607A:00 target position (INTEGER32 qc,
//! EDS \[607A\]); 0x6040:00 controlword (enable sequence, profile-position set-point
//! handshake, SDO quick stop); 0x60C0:00 interpolation sub mode (INTEGER16 rw, EDS \[60C0\]
//! LowLimit = HighLimit = −1: PVT is −1, the only value the EPOS2 takes); 0x60C4:06 buffer clear
//! (UNSIGNED8 WO: 0 clears and disables, 1 enables; AN p. 16, libEPOS/MRROC++); 0x20C4:02
//! underflow warning level (UNSIGNED16 RW 0..63, PDO no, default 4; AN p. 13, EDS
//! \[20C4sub2\]). Profile and quick-stop parameters: EDS \[6065\], \[6081\], \[6083\]–\[6085\].
//!
//! # Not verified (check on the real drive or in the firmware specification)
//! - The *value* **−1** of 0x60C0 selecting PVT is now backed by the EDS (\[60C0\] limits
//!   −1..−1); the notes below predate that reading. Earlier: none of the sources read stated the value the
//!   EPOS2 expects (CiA 402 reserves negative values for manufacturer sub-modes; 0 is linear).
//!   Vendors differ (other drives' manuals: Infranor −1 "PV", Parker −1 "cubic speed+position",
//!   Kollmorgen AKD −2 "PVT"), so the agent takes the value from its configuration
//!   (`timing.pvt_submode`, default −1). If the drive answers the SDO write with an abort, the
//!   agent stops before any motion.
//! - Current actual value at **0x6078** as int16 in mA (EPOS2 may prefer 0x2027 averaged).
//! - Where the first segment starts. Each record is the *end point* of a segment and carries
//!   that segment's duration (AN p. 5; drivers that ran real EPOS2s send only end points), so
//!   the first segment runs from where the axis stands when the start frame arrives. The agent
//!   pre-positions each axis at the plan's sample 0 and sends samples 1..=N.
//! - The EPOS2 values of 0x2210:02 are taken from libepos and the XDC (EPOS3); the EPOS2
//!   firmware specification's own table was not read.

use crate::error::{Error, Result};

/// Object indices used by the agent and the simulator.
pub mod obj {
    /// Device type (u32).
    pub const DEVICE_TYPE: u16 = 0x1000;
    /// Error register (u8).
    pub const ERROR_REGISTER: u16 = 0x1001;
    /// Manufacturer device name (visible string; read with a segmented upload).
    pub const DEVICE_NAME: u16 = 0x1008;
    /// Consumer heartbeat time (array of u32: node << 16 | ms).
    pub const HEARTBEAT_CONSUMER: u16 = 0x1016;
    /// Producer heartbeat time (u16 ms).
    pub const HEARTBEAT_PRODUCER: u16 = 0x1017;
    /// Identity object.
    pub const IDENTITY: u16 = 0x1018;
    /// First RPDO communication parameter.
    pub const RPDO_COMM: u16 = 0x1400;
    /// First RPDO mapping parameter.
    pub const RPDO_MAP: u16 = 0x1600;
    /// First TPDO communication parameter.
    pub const TPDO_COMM: u16 = 0x1800;
    /// First TPDO mapping parameter.
    pub const TPDO_MAP: u16 = 0x1A00;
    /// Interpolation data record (8 bytes, PVT).
    pub const INTERPOLATION_DATA_RECORD: u16 = 0x20C1;
    /// Interpolation status (sub 1 status u16, sub 2 underflow warning level, sub 3 overflow).
    pub const INTERPOLATION_STATUS: u16 = 0x20C4;
    /// Controlword (u16).
    pub const CONTROLWORD: u16 = 0x6040;
    /// Statusword (u16).
    pub const STATUSWORD: u16 = 0x6041;
    /// Modes of operation (i8).
    pub const MODES_OF_OPERATION: u16 = 0x6060;
    /// Modes of operation display (i8).
    pub const MODES_OF_OPERATION_DISPLAY: u16 = 0x6061;
    /// Position demand value (i32 qc).
    pub const POSITION_DEMAND: u16 = 0x6062;
    /// Position actual value (i32 qc).
    pub const POSITION_ACTUAL: u16 = 0x6064;
    /// Following error actual value (i16 qc): the drive's own position demand minus actual.
    pub const FOLLOWING_ERROR_ACTUAL: u16 = 0x20F4;
    /// Following error window (u32 qc).
    pub const FOLLOWING_ERROR_WINDOW: u16 = 0x6065;
    /// Velocity actual value (i32 rpm).
    pub const VELOCITY_ACTUAL: u16 = 0x606C;
    /// Current actual value (i16 mA).
    pub const CURRENT_ACTUAL: u16 = 0x6078;
    /// Target position (i32 qc, profile position mode).
    pub const TARGET_POSITION: u16 = 0x607A;
    /// Maximal profile velocity (u32 rpm).
    pub const MAX_PROFILE_VELOCITY: u16 = 0x607F;
    /// Profile velocity (u32 rpm).
    pub const PROFILE_VELOCITY: u16 = 0x6081;
    /// Profile acceleration (u32 rpm/s).
    pub const PROFILE_ACCELERATION: u16 = 0x6083;
    /// Profile deceleration (u32 rpm/s).
    pub const PROFILE_DECELERATION: u16 = 0x6084;
    /// Quick stop deceleration (u32 rpm/s).
    pub const QUICK_STOP_DECELERATION: u16 = 0x6085;
    /// Interpolation sub mode select (i16).
    pub const INTERPOLATION_SUBMODE: u16 = 0x60C0;
    /// Interpolation data configuration (sub 1..6).
    pub const INTERPOLATION_DATA_CONFIG: u16 = 0x60C4;
    /// Sensor configuration (sub 1 pulses per turn u32, sub 2 position sensor type u16).
    pub const SENSOR_CONFIGURATION: u16 = 0x2210;
}

/// Sub-indices and values of the sensor configuration 0x2210 (see the module docs).
pub mod sensor {
    /// 0x2210:01 pulse number of incremental encoder 1, pulses per turn (u32).
    pub const PULSE_NUMBER: u8 = 1;
    /// 0x2210:02 position sensor type (u16).
    pub const POSITION_SENSOR_TYPE: u8 = 2;
    /// The factory value of 0x2210:01 (XDC default).
    pub const FACTORY_PULSE_NUMBER: u32 = 500;

    /// What a 0x2210:02 value means.
    pub fn describe_type(v: u32) -> &'static str {
        match v {
            1 => "incremental encoder with index, 3 channels",
            2 => "incremental encoder without index, 2 channels",
            3 => "Hall sensors only",
            _ => "unknown sensor type",
        }
    }
}

/// Operation modes (0x6060).
pub mod mode {
    /// Profile position mode.
    pub const PROFILE_POSITION: i8 = 1;
    /// Interpolated position mode (verified: 7).
    pub const INTERPOLATED_POSITION: i8 = 7;
    /// 0x60C0 value for PVT cubic interpolation (the value is not verified; see the module docs).
    pub const SUBMODE_PVT: i16 = -1;
}

/// 0x20C4:01 interpolation buffer status bits.
pub mod ipm_status {
    /// Bit 0: underflow warning level reached.
    pub const UNDERFLOW_WARNING: u16 = 1 << 0;
    /// Bit 1: overflow warning level reached.
    pub const OVERFLOW_WARNING: u16 = 1 << 1;
    /// Bit 8: underflow error (trajectory aborted).
    pub const UNDERFLOW_ERROR: u16 = 1 << 8;
    /// Bit 9: overflow error (trajectory aborted).
    pub const OVERFLOW_ERROR: u16 = 1 << 9;
    /// Bit 14: buffer enabled.
    pub const BUFFER_ENABLED: u16 = 1 << 14;
    /// Bit 15: ip mode active.
    pub const IP_MODE_ACTIVE: u16 = 1 << 15;
}

/// Emergency codes the agent reacts to (EPOS2 Firmware Specification §4.3; see the module
/// docs for the sources).
pub mod emcy {
    /// "Interpolated Position Mode Error": IPM buffer underflow or overflow (0x20C4:01 says
    /// which).
    pub const IPM_ERROR: u16 = 0xFF0C;
    /// "System Overloaded Error".
    pub const SYSTEM_OVERLOADED: u16 = 0xFF0B;
    /// Following error.
    pub const FOLLOWING_ERROR: u16 = 0x8611;
    /// "CAN Life Guarding Error or Heartbeat Error".
    pub const HEARTBEAT_ERROR: u16 = 0x8130;
    /// Overcurrent.
    pub const OVERCURRENT: u16 = 0x2310;
    /// "CAN Bus Off Error" (maxon's code).
    pub const CAN_BUS_OFF: u16 = 0x81FD;
}

/// Number of entries of the EPOS2 IPM FIFO (verified: 64).
pub const IPM_BUFFER_SIZE: usize = 64;

/// Limits of the int24 velocity field.
pub const VELOCITY_MIN: i32 = -(1 << 23);
/// See [`VELOCITY_MIN`].
pub const VELOCITY_MAX: i32 = (1 << 23) - 1;

/// One PVT reference point: the end point of a segment and that segment's duration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PvtRecord {
    /// Absolute position, quad counts.
    pub position: i32,
    /// Velocity at the point, motor rpm (int24 on the wire).
    pub velocity: i32,
    /// Duration of the segment ending here, ms (0 = end of motion).
    pub time_ms: u8,
}

impl PvtRecord {
    /// A record; fails if `velocity` does not fit int24.
    pub fn new(position: i32, velocity: i32, time_ms: u8) -> Result<Self> {
        if !(VELOCITY_MIN..=VELOCITY_MAX).contains(&velocity) {
            return Err(Error::OutOfRange {
                what: "PVT velocity (int24 rpm)",
                value: velocity as i64,
            });
        }
        Ok(Self {
            position,
            velocity,
            time_ms,
        })
    }

    /// The 8-byte little-endian wire form: bytes 0..4 position, 4..7 velocity, 7 time.
    pub fn encode(&self) -> [u8; 8] {
        let p = self.position.to_le_bytes();
        let v = self.velocity.to_le_bytes();
        [p[0], p[1], p[2], p[3], v[0], v[1], v[2], self.time_ms]
    }

    /// Decodes the wire form; exactly 8 bytes are required.
    pub fn decode(b: &[u8]) -> Result<Self> {
        let b: [u8; 8] = b.try_into().map_err(|_| Error::Malformed {
            what: "PVT record",
            detail: format!("{} bytes, need 8", b.len()),
        })?;
        let position = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        // Sign-extend the 24-bit velocity.
        let velocity = i32::from_le_bytes([b[4], b[5], b[6], 0]) << 8 >> 8;
        Ok(Self {
            position,
            velocity,
            time_ms: b[7],
        })
    }
}
