//! The classic CAN 2.0A frame (11-bit identifier, 0..8 data bytes, RTR) shared by all
//! transports, plus a compact byte encoding used in logs and tests.

use crate::error::{Error, Result};
use std::fmt;

/// Largest 11-bit identifier.
pub const MAX_STD_ID: u16 = 0x7FF;

/// A classic CAN frame with an 11-bit identifier.
///
/// Invariants (enforced by the constructors): `id <= 0x7FF`, `len <= 8`; a remote (RTR) frame
/// has a DLC (`len`) but no data.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct CanFrame {
    id: u16,
    rtr: bool,
    len: u8,
    data: [u8; 8],
}

impl CanFrame {
    /// A data frame; `data.len()` must be ≤ 8 and `id` ≤ 0x7FF.
    pub fn new(id: u16, data: &[u8]) -> Result<Self> {
        if id > MAX_STD_ID {
            return Err(Error::InvalidId(id as u32));
        }
        if data.len() > 8 {
            return Err(Error::InvalidLength(data.len()));
        }
        let mut d = [0u8; 8];
        d[..data.len()].copy_from_slice(data);
        Ok(Self {
            id,
            rtr: false,
            len: data.len() as u8,
            data: d,
        })
    }

    /// A remote (RTR) frame requesting `dlc` bytes.
    pub fn remote(id: u16, dlc: u8) -> Result<Self> {
        if id > MAX_STD_ID {
            return Err(Error::InvalidId(id as u32));
        }
        if dlc > 8 {
            return Err(Error::InvalidLength(dlc as usize));
        }
        Ok(Self {
            id,
            rtr: true,
            len: dlc,
            data: [0; 8],
        })
    }

    /// The 11-bit identifier (COB-ID).
    pub fn id(&self) -> u16 {
        self.id
    }
    /// True for a remote transmission request.
    pub fn is_rtr(&self) -> bool {
        self.rtr
    }
    /// The data length code (0..=8).
    pub fn dlc(&self) -> u8 {
        self.len
    }
    /// The data bytes (empty for RTR frames).
    pub fn data(&self) -> &[u8] {
        if self.rtr {
            &[]
        } else {
            &self.data[..self.len as usize]
        }
    }

    /// Compact encoding: `u16` big-endian (bit 15 = RTR, bits 10..0 = id), `u8` DLC, then the
    /// data bytes (none for RTR). 3..=11 bytes.
    pub fn encode(&self) -> Vec<u8> {
        let word = self.id | if self.rtr { 0x8000 } else { 0 };
        let mut v = Vec::with_capacity(11);
        v.extend_from_slice(&word.to_be_bytes());
        v.push(self.len);
        v.extend_from_slice(self.data());
        v
    }

    /// Decodes one frame from the start of `bytes`; returns it and the bytes consumed.
    /// Never panics; rejects reserved id bits, DLC > 8 and truncated input.
    pub fn decode(bytes: &[u8]) -> Result<(Self, usize)> {
        if bytes.len() < 3 {
            return Err(Error::Truncated {
                need: 3,
                have: bytes.len(),
            });
        }
        let word = u16::from_be_bytes([bytes[0], bytes[1]]);
        let rtr = word & 0x8000 != 0;
        if word & 0x7800 != 0 {
            return Err(Error::InvalidId((word & 0x7FFF) as u32));
        }
        let id = word & MAX_STD_ID;
        let len = bytes[2];
        if len > 8 {
            return Err(Error::InvalidLength(len as usize));
        }
        if rtr {
            return Ok((Self::remote(id, len)?, 3));
        }
        let need = 3 + len as usize;
        if bytes.len() < need {
            return Err(Error::Truncated {
                need,
                have: bytes.len(),
            });
        }
        Ok((Self::new(id, &bytes[3..need])?, need))
    }
}

impl fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.rtr {
            write!(f, "{:03X}#R{}", self.id, self.len)
        } else {
            write!(f, "{:03X}#", self.id)?;
            for b in self.data() {
                write!(f, "{b:02X}")?;
            }
            Ok(())
        }
    }
}

impl fmt::Display for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}
