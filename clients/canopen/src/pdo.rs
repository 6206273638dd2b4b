//! PDO configuration (CiA 301 §7.2.2): the sequence of SDO writes that (re)maps an RPDO or a
//! TPDO — disable, set transmission type, clear mapping, write entries, set count, enable —
//! and packing/unpacking of mapped values. The simulator decodes its PDOs with the same
//! [`PdoMapping`] type, so the agent's configuration is exercised end to end.

use crate::error::{Error, Result};

/// Receive or transmit PDO.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PdoKind {
    /// Receive PDO (master → drive).
    Rpdo,
    /// Transmit PDO (drive → master).
    Tpdo,
}

/// One mapped object: `index:sub` of `bits` (multiple of 8, ≤ 64).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PdoEntry {
    /// Object index.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Length in bits.
    pub bits: u8,
}

impl PdoEntry {
    /// A mapping entry.
    pub const fn new(index: u16, sub: u8, bits: u8) -> Self {
        Self { index, sub, bits }
    }
    /// The u32 mapping-object value `index << 16 | sub << 8 | bits`.
    pub fn to_u32(self) -> u32 {
        (self.index as u32) << 16 | (self.sub as u32) << 8 | self.bits as u32
    }
    /// From the mapping-object value.
    pub fn from_u32(v: u32) -> Self {
        Self {
            index: (v >> 16) as u16,
            sub: (v >> 8) as u8,
            bits: v as u8,
        }
    }
}

/// An ordered list of mapped objects (≤ 64 bits in all).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PdoMapping {
    /// The entries in frame order.
    pub entries: Vec<PdoEntry>,
}

impl PdoMapping {
    /// Validates the entries (byte-aligned, ≤ 8 bytes total).
    pub fn new(entries: Vec<PdoEntry>) -> Result<Self> {
        let total: u32 = entries.iter().map(|e| e.bits as u32).sum();
        if entries.iter().any(|e| e.bits == 0 || e.bits % 8 != 0) || total > 64 {
            return Err(Error::Malformed {
                what: "PDO mapping",
                detail: format!("{entries:?}"),
            });
        }
        Ok(Self { entries })
    }
    /// Total length in bytes.
    pub fn len_bytes(&self) -> usize {
        self.entries.iter().map(|e| e.bits as usize / 8).sum()
    }
    /// Splits a PDO payload into `(entry, bytes)` pairs; fails if the payload is shorter than
    /// the mapping.
    pub fn unpack<'a>(&self, data: &'a [u8]) -> Result<Vec<(PdoEntry, &'a [u8])>> {
        if data.len() < self.len_bytes() {
            return Err(Error::Truncated {
                need: self.len_bytes(),
                have: data.len(),
            });
        }
        let mut off = 0;
        Ok(self
            .entries
            .iter()
            .map(|e| {
                let n = e.bits as usize / 8;
                let s = &data[off..off + n];
                off += n;
                (*e, s)
            })
            .collect())
    }
    /// Concatenates the values (each must have its entry's length).
    pub fn pack(&self, values: &[&[u8]]) -> Result<Vec<u8>> {
        if values.len() != self.entries.len() {
            return Err(Error::Malformed {
                what: "PDO values",
                detail: format!("{} values for {} entries", values.len(), self.entries.len()),
            });
        }
        let mut v = Vec::with_capacity(8);
        for (e, x) in self.entries.iter().zip(values) {
            if x.len() != e.bits as usize / 8 {
                return Err(Error::Malformed {
                    what: "PDO value",
                    detail: format!("{} bytes for {e:?}", x.len()),
                });
            }
            v.extend_from_slice(x);
        }
        Ok(v)
    }
}

/// One SDO write of a configuration sequence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SdoWrite {
    /// Object index.
    pub index: u16,
    /// Sub-index.
    pub sub: u8,
    /// Little-endian value bytes.
    pub data: Vec<u8>,
}

/// Full configuration of one PDO.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PdoConfig {
    /// RPDO or TPDO.
    pub kind: PdoKind,
    /// PDO number, 1..=4 (EPOS2 has 4 of each).
    pub number: u8,
    /// 11-bit COB-ID.
    pub cob_id: u16,
    /// Transmission type: 1..=240 synchronous every n-th SYNC, 254/255 asynchronous.
    pub transmission_type: u8,
    /// The mapping.
    pub mapping: PdoMapping,
}

/// Bit 31 of a PDO COB-ID entry: PDO not valid (disabled).
pub const COB_ID_INVALID: u32 = 0x8000_0000;

impl PdoConfig {
    /// Index of the communication parameter object (0x1400+n-1 / 0x1800+n-1).
    pub fn comm_index(&self) -> u16 {
        let base = match self.kind {
            PdoKind::Rpdo => 0x1400,
            PdoKind::Tpdo => 0x1800,
        };
        base + self.number.saturating_sub(1) as u16
    }
    /// Index of the mapping parameter object (0x1600+n-1 / 0x1A00+n-1).
    pub fn map_index(&self) -> u16 {
        self.comm_index() + 0x200
    }
    /// The SDO writes that apply this configuration, in the order CiA 301 requires.
    pub fn sdo_writes(&self) -> Vec<SdoWrite> {
        let c = self.comm_index();
        let m = self.map_index();
        let w = |index, sub, data: Vec<u8>| SdoWrite { index, sub, data };
        let mut v = vec![
            w(
                c,
                1,
                (COB_ID_INVALID | self.cob_id as u32).to_le_bytes().to_vec(),
            ),
            w(c, 2, vec![self.transmission_type]),
            w(m, 0, vec![0]),
        ];
        for (k, e) in self.mapping.entries.iter().enumerate() {
            v.push(w(m, k as u8 + 1, e.to_u32().to_le_bytes().to_vec()));
        }
        v.push(w(m, 0, vec![self.mapping.entries.len() as u8]));
        v.push(w(c, 1, (self.cob_id as u32).to_le_bytes().to_vec()));
        v
    }
}
