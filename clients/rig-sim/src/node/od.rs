//! The simulated EPOS2's object dictionary *attributes*: per object and sub-index the data type,
//! access type, PDO mappability, value range and factory default, taken from maxon's documents,
//! so the SDO server and the PDO mapping checks refuse exactly what a real drive refuses.
//!
//! # Sources (cited per entry below by their short name)
//! - **EDS**: maxon's Electronic Data Sheet for the EPOS2 (`ObjectDictionary.eds`, "Electronic
//!   Data Sheet for EPOS2 70/10", file version 2.0, modified 2011-03-02, software version
//!   0x2122), read as stored in the public repository `Pejman712/CRF`
//!   (`modules/Devices/CANopenDrivers/config/MaxonEPOS2/MaxonEPOS2.eds`). It is maxon's own
//!   machine-readable form of the Firmware Specification's object tables: `AccessType`,
//!   `PDOMapping`, `DataType`, `LowLimit`/`HighLimit`, `DefaultValue` per sub-index.
//! - **AN-IPM p.N**: maxon, *EPOS Application Note "Interpolation Position Mode"*, edition
//!   December 2008 (EPOS2 50/5, firmware ≥ 0x2101), page N (public copy on manualshive.com).
//! - **CiA 306**: the EDS access codes. `rww` = read/write by SDO, *writable by an RPDO*; `rwr`
//!   = read/write, readable by a TPDO; `ro` with `PDOMapping=1` = TPDO only; `wo` with
//!   `PDOMapping=1` = RPDO only (CODESYS' CANopen device documentation states the same reading).
//!
//! Where the EDS and the application note agree (0x20C4, 0x60C4) both are cited. Where neither
//! gives a value, the entry says so and the strict choice is explained.
//!
//! Not in this table, so absent from the simulated drive (SDO → 0x06020000): everything the
//! simulator does not model. Notably **0x605A (quick stop option code) is not an object of the
//! EPOS2** — it is missing from the EDS's object lists (\[OptionalObjects\] goes 0x6041, 0x605B,
//! 0x605C, 0x605E, 0x6060); the drive's quick stop is the fixed CiA 402 ramp, see `drive.rs`.

use redres_canopen::sdo::AbortCode;

/// CANopen basic data types (CiA 301 §7.1; EDS `DataType` codes in brackets).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataType {
    /// UNSIGNED8 (0x5).
    U8,
    /// UNSIGNED16 (0x6).
    U16,
    /// UNSIGNED32 (0x7).
    U32,
    /// UNSIGNED64 (0x1B): the 8-byte PVT record 0x20C1.
    U64,
    /// INTEGER8 (0x2).
    I8,
    /// INTEGER16 (0x3).
    I16,
    /// INTEGER32 (0x4).
    I32,
    /// VISIBLE_STRING (0x9).
    Str,
}

impl DataType {
    /// Size in bytes (`None` for strings).
    pub fn size(self) -> Option<usize> {
        Some(match self {
            DataType::U8 | DataType::I8 => 1,
            DataType::U16 | DataType::I16 => 2,
            DataType::U32 | DataType::I32 => 4,
            DataType::U64 => 8,
            DataType::Str => return None,
        })
    }
    /// True for the signed integer types.
    pub fn signed(self) -> bool {
        matches!(self, DataType::I8 | DataType::I16 | DataType::I32)
    }
    /// Decodes little-endian bytes of exactly [`DataType::size`] into an integer.
    pub fn decode(self, d: &[u8]) -> i64 {
        let mut b = [0u8; 8];
        b[..d.len()].copy_from_slice(d);
        let u = u64::from_le_bytes(b);
        match self {
            DataType::I8 => d[0] as i8 as i64,
            DataType::I16 => i16::from_le_bytes([d[0], d[1]]) as i64,
            DataType::I32 => i32::from_le_bytes([d[0], d[1], d[2], d[3]]) as i64,
            _ => u as i64,
        }
    }
    /// Encodes an integer into little-endian bytes of this type's size (truncating).
    pub fn encode(self, v: i64) -> Vec<u8> {
        let n = self.size().unwrap_or(0);
        v.to_le_bytes()[..n].to_vec()
    }
    /// The type's own value range (for the default range check).
    fn natural_range(self) -> (i64, i64) {
        match self {
            DataType::U8 => (0, u8::MAX as i64),
            DataType::U16 => (0, u16::MAX as i64),
            DataType::U32 => (0, u32::MAX as i64),
            DataType::I8 => (i8::MIN as i64, i8::MAX as i64),
            DataType::I16 => (i16::MIN as i64, i16::MAX as i64),
            DataType::I32 => (i32::MIN as i64, i32::MAX as i64),
            DataType::U64 | DataType::Str => (i64::MIN, i64::MAX),
        }
    }
}

/// EDS access types (CiA 306).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Read only.
    Ro,
    /// Write only.
    Wo,
    /// Read/write, not process data.
    Rw,
    /// Read/write; writable through an RPDO when `PDOMapping=1`.
    Rww,
    /// Constant (read only).
    Const,
}

impl Access {
    /// Readable by SDO.
    pub fn readable(self) -> bool {
        !matches!(self, Access::Wo)
    }
    /// Writable by SDO.
    pub fn writable(self) -> bool {
        matches!(self, Access::Wo | Access::Rw | Access::Rww)
    }
}

/// The attributes of one sub-index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attr {
    /// Data type.
    pub dtype: DataType,
    /// Access type.
    pub access: Access,
    /// `PDOMapping=1` in the EDS.
    pub pdo: bool,
    /// Inclusive value range where the documents give one (`LowLimit`/`HighLimit`).
    pub range: Option<(i64, i64)>,
    /// Factory default where the documents give one.
    pub default: Option<i64>,
}

impl Attr {
    /// May be mapped into a receive PDO (written by the master's PDO): `rww` or `wo` with
    /// `PDOMapping=1` (CiA 306).
    pub fn rpdo_mappable(&self) -> bool {
        self.pdo && matches!(self.access, Access::Rww | Access::Wo)
    }
    /// May be mapped into a transmit PDO: `ro` with `PDOMapping=1` (CiA 306).
    pub fn tpdo_mappable(&self) -> bool {
        self.pdo && self.access == Access::Ro
    }
    /// The inclusive range a written value must lie in: the documented range, else the type's.
    pub fn write_range(&self) -> (i64, i64) {
        self.range.unwrap_or_else(|| self.dtype.natural_range())
    }
}

const fn a(dtype: DataType, access: Access, pdo: bool) -> Attr {
    Attr {
        dtype,
        access,
        pdo,
        range: None,
        default: None,
    }
}
const fn d(mut x: Attr, v: i64) -> Attr {
    x.default = Some(v);
    x
}
const fn r(mut x: Attr, lo: i64, hi: i64) -> Attr {
    x.range = Some((lo, hi));
    x
}

use Access::*;
use DataType::*;

/// "Number of entries" sub-index 0 of a record (EDS: `ro` or `const`, UNSIGNED8).
const fn count(access: Access, n: i64) -> Attr {
    d(a(U8, access, false), n)
}

/// Quad counts per motor turn of a factory-fresh EPOS2: 4 × 500 (EDS \[2210sub1\] default 500).
pub const FACTORY_PULSES_PER_TURN: u32 = 500;
/// Factory position sensor type (EDS \[2210sub2\] default 1).
pub const FACTORY_SENSOR_TYPE: u16 = 1;

/// Position sensor types the drive accepts at 0x2210:02. The EDS gives no range; the values
/// 1..=8 without 5 ("reserved") are those the firmware specification's table lists as
/// transcribed by an open-source EPOS2 driver (Roboy `roboy_can`, `EposPositionSensorType`:
/// 1 inc. encoder 1 with index, 2 without index, 3 Hall sensors, 4 SSI absolute, 5 reserved,
/// 6/7 inc. encoder 2, 8 sinus inc. encoder 2). 0 and 5 are refused (strict reading).
pub fn sensor_type_valid(v: i64) -> bool {
    matches!(v, 1..=4 | 6..=8)
}

/// The attributes of `index:sub`, or the abort a real EPOS2 gives for an address it does not
/// have: 0x06020000 for a missing object, 0x06090011 for a missing sub-index (CiA 301 §7.2.4.3.17;
/// maxon's own table of these codes: *EPOS4 Communication Guide*, 2019-11, Table 6-20 — the
/// EPOS2 Communication Guide itself was not in the corpus read).
pub fn attr(index: u16, sub: u8) -> Result<Attr, AbortCode> {
    let sub0 = |x: Attr| {
        if sub == 0 {
            Ok(x)
        } else {
            Err(AbortCode::NO_SUBINDEX)
        }
    };
    let pick = |subs: &[Attr]| {
        subs.get(sub as usize)
            .copied()
            .ok_or(AbortCode::NO_SUBINDEX)
    };
    match index {
        // EDS [1000] RO u32; value 0x00020192 (CiA 402 servo drive, as maxon's EPOS3 XDC
        // shows as actualValue; the EDS leaves it to the device).
        0x1000 => sub0(d(a(U32, Ro, false), 0x0002_0192)),
        // EDS [1001] ro u8, PDOMapping=0: the error register is NOT mappable on the EPOS2.
        0x1001 => sub0(a(U8, Ro, false)),
        // Pre-defined error field (CiA 301 §7.5.2.3, "error history" in maxon's documents):
        // sub 0 the number of errors recorded, rw u8, only 0 may be written (deletes the
        // history; another value aborts 0x06090030); sub 1 the newest error, older ones
        // shifted up, ro u32 (error code in the low 16 bits). Not PDO-mappable. The sim keeps
        // five entries; that number is not verified against the EPOS2 EDS.
        0x1003 => pick(&[
            d(a(U8, Rw, false), 0),
            a(U32, Ro, false),
            a(U32, Ro, false),
            a(U32, Ro, false),
            a(U32, Ro, false),
            a(U32, Ro, false),
        ]),
        // EDS [1008] Const visible string.
        0x1008 => sub0(a(Str, Const, false)),
        // EDS [1016] sub0 ro = 2; sub1/sub2 rw u32 default 0 (two consumer entries).
        0x1016 => pick(&[
            count(Ro, 2),
            d(a(U32, Rw, false), 0),
            d(a(U32, Rw, false), 0),
        ]),
        // EDS [1017] rw u16 default 0 (no heartbeat until configured).
        0x1017 => sub0(d(a(U16, Rw, false), 0)),
        // EDS [1018] sub0 ro = 4; vendor, product, revision, serial ro u32. Vendor 0xFB and
        // product/revision 0x64200000 / 0x21220000 are the EDS's [DeviceInfo] (EPOS2 70/10,
        // the drive this EDS describes; the 50/5's own codes are not in the documents read).
        0x1018 => pick(&[
            count(Ro, 4),
            d(a(U32, Ro, false), 0x0000_00FB),
            d(a(U32, Ro, false), 0x6420_0000),
            d(a(U32, Ro, false), 0x2122_0000),
            d(a(U32, Ro, false), 0),
        ]),
        // EDS [1400..1403]: sub0 ro = 2; COB-ID rw u32 (default $NODEID+0x200/0x300/0x400/
        // 0x500, valid); transmission type rw u8 default 0xFF. Defaults depend on the node and
        // live in `pdo.rs`.
        0x1400..=0x1403 => pick(&[count(Ro, 2), a(U32, Rw, false), a(U8, Rw, false)]),
        // EDS [1800..1803]: sub0 ro = 3; COB-ID rw u32 (TPDO1 $NODEID+0x40000180 valid,
        // TPDO2..4 $NODEID+0xC0000x80 invalid); transmission type rw u8 0xFF; inhibit time
        // rw u16 default 10 (× 100 µs). No event timer (sub 5 absent).
        0x1800..=0x1803 => pick(&[
            count(Ro, 3),
            a(U32, Rw, false),
            a(U8, Rw, false),
            d(a(U16, Rw, false), 10),
        ]),
        // EDS [1600..1603], [1A00..1A03]: sub0 rw u8 LowLimit 0 HighLimit 8; sub1..8 rw u32.
        0x1600..=0x1603 | 0x1A00..=0x1A03 => {
            if sub == 0 {
                Ok(r(a(U8, Rw, false), 0, 8))
            } else if sub <= 8 {
                Ok(a(U32, Rw, false))
            } else {
                Err(AbortCode::NO_SUBINDEX)
            }
        }
        // EDS [2027] Current Actual Value Averaged, INTEGER16 ro, PDOMapping=1 (mA).
        0x2027 => sub0(a(I16, Ro, true)),
        // EDS [2028] Velocity Actual Value Averaged, INTEGER32 ro, PDOMapping=1 (rpm).
        0x2028 => sub0(a(I32, Ro, true)),
        // EDS [20C1] Interpolation Data Record, UNSIGNED64 wo, PDOMapping=1; AN-IPM p.11–12
        // (write-only, "normally mapped to a RxPDO with transmission type 255").
        0x20C1 => sub0(a(U64, Wo, true)),
        // EDS [20C4] / AN-IPM p.12–13: sub0 ro = 3; sub1 buffer status u16 RO, PDO Yes;
        // sub2 underflow warning level u16 RW 0..63 default 4, PDO No; sub3 overflow warning
        // level u16 RW 1..64 default 60, PDO No.
        0x20C4 => pick(&[
            count(Ro, 3),
            a(U16, Ro, true),
            d(r(a(U16, Rw, false), 0, 63), 4),
            d(r(a(U16, Rw, false), 1, 64), 60),
        ]),
        // EDS [20F4] Following Error Actual Value, INTEGER16 ro, PDOMapping=1 (qc).
        0x20F4 => sub0(a(I16, Ro, true)),
        // EDS [2210] Sensor Configuration: sub0 ro = 4; sub1 Pulse Number Incremental Encoder 1
        // u32 rw 16..2500000 default 500, PDO No; sub2 Position Sensor Type u16 rw default 1,
        // PDO No (values: `sensor_type_valid`); sub3 Internal Absolute Position Offset u16 rw
        // default 0; sub4 Position Sensor Polarity u16 rw default 0 (stored, no effect here).
        0x2210 => pick(&[
            count(Ro, 4),
            d(
                r(a(U32, Rw, false), 16, 2_500_000),
                FACTORY_PULSES_PER_TURN as i64,
            ),
            d(a(U16, Rw, false), FACTORY_SENSOR_TYPE as i64),
            d(a(U16, Rw, false), 0),
            d(a(U16, Rw, false), 0),
        ]),
        // EDS [6040] Controlword u16 rww PDO 1; [6041] Statusword u16 ro PDO 1.
        0x6040 => sub0(a(U16, Rww, true)),
        0x6041 => sub0(a(U16, Ro, true)),
        // CiA 402 error code 0x603F, ro u16: the code of the last error that caused a fault
        // (0 when none). Its PDO attribute is not verified; the agent reads it by SDO.
        0x603F => sub0(a(U16, Ro, false)),
        // EDS [6060] Modes of Operation i8 rww default 1 PDO 1; [6061] display i8 ro PDO 1.
        0x6060 => sub0(d(a(I8, Rww, true), 1)),
        0x6061 => sub0(a(I8, Ro, true)),
        // EDS [6062] Position Demand Value, [6064] Position Actual Value: i32 ro PDO 1 (qc).
        0x6062 | 0x6064 => sub0(a(I32, Ro, true)),
        // EDS [6065] Max Following Error u32 rww default 2000 PDO 1 (qc).
        0x6065 => sub0(d(a(U32, Rww, true), 2000)),
        // EDS [6067] Position Window u32 rw default 4294967295 (= window off, CiA 402);
        // [6068] Position Window Time u16 rw default 0 (ms).
        0x6067 => sub0(d(a(U32, Rw, false), 0xFFFF_FFFF)),
        0x6068 => sub0(d(a(U16, Rw, false), 0)),
        // EDS [606B] Velocity Demand Value, [606C] Velocity Actual Value: i32 ro PDO 1 (rpm).
        0x606B | 0x606C => sub0(a(I32, Ro, true)),
        // EDS [6078] Current Actual Value: INTEGER16 ro PDO 1 (mA). This is the EPOS2's current
        // actual value; 0x2027 is its averaged form (both mappable).
        0x6078 => sub0(a(I16, Ro, true)),
        // EDS [607A] Target Position i32 rww PDO 1 (no default given; 0 chosen).
        0x607A => sub0(d(a(I32, Rww, true), 0)),
        // EDS [607F] Max Profile Velocity u32 rw 0..25000 default 25000, PDO No (rpm).
        0x607F => sub0(d(r(a(U32, Rw, false), 0, 25_000), 25_000)),
        // EDS [6081] Profile Velocity default 1000 rpm, [6083] Profile Acceleration default
        // 10000 rpm/s, [6084] Profile Deceleration default 10000 rpm/s, [6085] QuickStop
        // Deceleration default 10000 rpm/s: u32 rww PDO 1.
        0x6081 => sub0(d(a(U32, Rww, true), 1000)),
        0x6083..=0x6085 => sub0(d(a(U32, Rww, true), 10_000)),
        // EDS [60C0] Interpolation Sub Mode Selection: INTEGER16 rw, LowLimit -1 HighLimit -1,
        // PDO No. So −1 (PVT) is the only value the EPOS2 takes; 0 (linear) is refused. No
        // default is given: the sim reads −1, the only legal value.
        0x60C0 => sub0(d(r(a(I16, Rw, false), -1, -1), -1)),
        // EDS [60C4] / AN-IPM p.15–16: sub0 const 6; sub1 maximum buffer size u32 ro (64,
        // AN-IPM p.8); sub2 actual buffer size u32 ro (free records); sub3 buffer organisation
        // u8 rw 0..0 default 0; sub4 buffer position u16 rw 0..64 default 0, **PDO Mapping No**
        // ("writing to this object has no effect", AN-IPM p.16); sub5 size of data record u8
        // wo 8..8; sub6 buffer clear u8 wo 0..1, PDOMapping=1 (EDS).
        0x60C4 => pick(&[
            count(Const, 6),
            d(a(U32, Ro, false), 64),
            a(U32, Ro, false),
            d(r(a(U8, Rw, false), 0, 0), 0),
            d(r(a(U16, Rw, false), 0, 64), 0),
            r(a(U8, Wo, false), 8, 8),
            r(a(U8, Wo, true), 0, 1),
        ]),
        // EDS [60C5] Max Acceleration u32 rw default 4294967295, PDO No (rpm/s); AN-IPM p.13:
        // an IPM acceleration above it aborts the trajectory.
        0x60C5 => sub0(d(a(U32, Rw, false), 0xFFFF_FFFF)),
        _ => Err(AbortCode::NO_OBJECT),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_position_is_not_mappable_and_the_buffer_status_is() {
        // AN-IPM p.16: 0x60C4:04 "PDO Mapping: No"; p.12: 0x20C4:01 "PDO Mapping: Yes".
        assert!(!attr(0x60C4, 4).unwrap().tpdo_mappable());
        assert!(attr(0x20C4, 1).unwrap().tpdo_mappable());
        // rww objects go into RPDOs only, ro objects into TPDOs only (CiA 306).
        assert!(attr(0x6040, 0).unwrap().rpdo_mappable());
        assert!(!attr(0x6040, 0).unwrap().tpdo_mappable());
        assert!(!attr(0x6041, 0).unwrap().rpdo_mappable());
    }

    #[test]
    fn integer_round_trip() {
        for t in [U8, U16, U32, I8, I16, I32] {
            let (lo, hi) = t.natural_range();
            for v in [lo, hi, 0] {
                assert_eq!(t.decode(&t.encode(v)), v, "{t:?}");
            }
        }
    }
}
