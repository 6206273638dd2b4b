//! The one error type of this crate: frame/encoding problems, transport failures, protocol
//! failures (SDO aborts, timeouts). Decoders return these instead of panicking on bad bytes.

use crate::sdo::AbortCode;

/// Errors of `redres-canopen`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An 11-bit identifier above 0x7FF.
    #[error("CAN identifier {0:#x} does not fit in 11 bits")]
    InvalidId(u32),
    /// More than 8 data bytes, or a DLC above 8.
    #[error("CAN frame length {0} exceeds 8 bytes")]
    InvalidLength(usize),
    /// Fewer bytes than a complete encoding needs.
    #[error("truncated input: need {need} bytes, have {have}")]
    Truncated { need: usize, have: usize },
    /// A payload of the wrong size or content for what it claims to be.
    #[error("malformed {what}: {detail}")]
    Malformed { what: &'static str, detail: String },
    /// A value that does not fit its wire field (e.g. rpm outside int24).
    #[error("{what} out of range: {value}")]
    OutOfRange { what: &'static str, value: i64 },
    /// No answer within the allotted time.
    #[error("timed out: {0}")]
    Timeout(String),
    /// The transport (or its peer) went away.
    #[error("transport closed")]
    Closed,
    /// The CAN controller is bus-off: nothing can be sent.
    #[error("CAN controller is bus-off")]
    BusOff,
    /// Cannelloni handshake did not match.
    #[error("cannelloni handshake failed: got {0:?}")]
    Handshake(Vec<u8>),
    /// An OS-level I/O error (TCP, SocketCAN).
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// The SDO peer aborted the transfer, or we aborted it.
    #[error("SDO abort on node {node} object {index:#06x}:{subindex}: {code}")]
    SdoAbort {
        node: u8,
        index: u16,
        subindex: u8,
        code: AbortCode,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
