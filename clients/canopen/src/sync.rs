//! SYNC (CiA 301 §7.2.5): the master's periodic COB-ID 0x080 frame that triggers synchronous
//! TPDOs (transmission types 1..=240) on every drive in the same instant.

use crate::frame::CanFrame;

/// COB-ID of SYNC.
pub const SYNC_ID: u16 = 0x080;

/// A SYNC frame, optionally with the 1-byte counter (1..=240).
pub fn frame(counter: Option<u8>) -> CanFrame {
    match counter {
        Some(c) => CanFrame::new(SYNC_ID, &[c]).expect("valid"),
        None => CanFrame::new(SYNC_ID, &[]).expect("valid"),
    }
}

/// True if `f` is a SYNC frame (0 or 1 data bytes).
pub fn is_sync(f: &CanFrame) -> bool {
    f.id() == SYNC_ID && !f.is_rtr() && f.data().len() <= 1
}
