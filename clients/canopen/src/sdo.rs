//! SDO (service data objects, CiA 301 §7.2.4): confirmed access to a node's object
//! dictionary. Client and server are sans-IO state machines: they take frames (and time) and
//! return frames, so the agent (client) and the simulated drives (server) share one tested
//! implementation. Supports expedited and segmented upload/download with the toggle bit,
//! CiA 301 abort codes and protocol timeouts. Block transfer is not supported (the server
//! answers it with "command specifier not valid").
//!
//! COB-IDs: request (client → server) 0x600 + node, response 0x580 + node.

use crate::error::Error;
use crate::frame::CanFrame;
use std::fmt;
use std::time::Duration;
use tokio::time::Instant;

/// Base COB-ID of SDO requests (client → server).
pub const REQUEST_BASE: u16 = 0x600;
/// Base COB-ID of SDO responses (server → client).
pub const RESPONSE_BASE: u16 = 0x580;

/// A CiA 301 SDO abort code.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct AbortCode(pub u32);

impl AbortCode {
    /// Toggle bit not alternated.
    pub const TOGGLE_BIT: Self = Self(0x0503_0000);
    /// SDO protocol timed out.
    pub const TIMEOUT: Self = Self(0x0504_0000);
    /// Client/server command specifier not valid or unknown.
    pub const INVALID_COMMAND: Self = Self(0x0504_0001);
    /// Out of memory.
    pub const OUT_OF_MEMORY: Self = Self(0x0504_0005);
    /// Unsupported access to an object.
    pub const UNSUPPORTED_ACCESS: Self = Self(0x0601_0000);
    /// Attempt to read a write-only object.
    pub const WRITE_ONLY: Self = Self(0x0601_0001);
    /// Attempt to write a read-only object.
    pub const READ_ONLY: Self = Self(0x0601_0002);
    /// Object does not exist in the object dictionary.
    pub const NO_OBJECT: Self = Self(0x0602_0000);
    /// Object cannot be mapped to the PDO.
    pub const NOT_MAPPABLE: Self = Self(0x0604_0041);
    /// Number and length of objects to be mapped would exceed the PDO length.
    pub const PDO_TOO_LONG: Self = Self(0x0604_0042);
    /// General parameter incompatibility.
    pub const PARAM_INCOMPATIBLE: Self = Self(0x0604_0043);
    /// Data type does not match, length of service parameter does not match.
    pub const LENGTH_MISMATCH: Self = Self(0x0607_0010);
    /// Length of service parameter too high.
    pub const LENGTH_TOO_HIGH: Self = Self(0x0607_0012);
    /// Length of service parameter too low.
    pub const LENGTH_TOO_LOW: Self = Self(0x0607_0013);
    /// Sub-index does not exist.
    pub const NO_SUBINDEX: Self = Self(0x0609_0011);
    /// Invalid value for parameter (download only).
    pub const INVALID_VALUE: Self = Self(0x0609_0030);
    /// Value of parameter written too high.
    pub const VALUE_TOO_HIGH: Self = Self(0x0609_0031);
    /// Value of parameter written too low.
    pub const VALUE_TOO_LOW: Self = Self(0x0609_0032);
    /// General error.
    pub const GENERAL: Self = Self(0x0800_0000);
    /// Data cannot be transferred or stored to the application.
    pub const CANNOT_STORE: Self = Self(0x0800_0020);
    /// ... because of local control.
    pub const LOCAL_CONTROL: Self = Self(0x0800_0021);
    /// ... because of the present device state.
    pub const DEVICE_STATE: Self = Self(0x0800_0022);

    /// Human-readable meaning.
    pub fn describe(self) -> &'static str {
        match self.0 {
            0x0503_0000 => "toggle bit not alternated",
            0x0504_0000 => "SDO protocol timed out",
            0x0504_0001 => "command specifier not valid or unknown",
            0x0504_0005 => "out of memory",
            0x0601_0000 => "unsupported access to an object",
            0x0601_0001 => "attempt to read a write only object",
            0x0601_0002 => "attempt to write a read only object",
            0x0602_0000 => "object does not exist in the object dictionary",
            0x0604_0041 => "object cannot be mapped to the PDO",
            0x0604_0042 => "number and length of objects to be mapped exceeds PDO length",
            0x0604_0043 => "general parameter incompatibility",
            0x0607_0010 => "data type does not match, length of service parameter does not match",
            0x0607_0012 => "data type does not match, length of service parameter too high",
            0x0607_0013 => "data type does not match, length of service parameter too low",
            0x0609_0011 => "sub-index does not exist",
            0x0609_0030 => "invalid value for parameter",
            0x0609_0031 => "value of parameter written too high",
            0x0609_0032 => "value of parameter written too low",
            0x0800_0000 => "general error",
            0x0800_0020 => "data cannot be transferred or stored to the application",
            0x0800_0021 => "data cannot be transferred or stored because of local control",
            0x0800_0022 => "data cannot be transferred or stored because of the device state",
            _ => "unknown abort code",
        }
    }
}

impl fmt::Debug for AbortCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:#010x} ({})", self.0, self.describe())
    }
}
impl fmt::Display for AbortCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

fn frame8(id: u16, d: [u8; 8]) -> CanFrame {
    CanFrame::new(id, &d).expect("8 bytes")
}

/// The abort frame for a transfer of `index:sub`; `response` selects the server → client
/// COB-ID (0x580+node) instead of the client → server one.
pub fn abort_frame(node: u8, index: u16, sub: u8, code: AbortCode, response: bool) -> CanFrame {
    let i = index.to_le_bytes();
    let c = code.0.to_le_bytes();
    let base = if response {
        RESPONSE_BASE
    } else {
        REQUEST_BASE
    };
    frame8(
        base + node as u16,
        [0x80, i[0], i[1], sub, c[0], c[1], c[2], c[3]],
    )
}

/// One step of a client transfer.
#[derive(Debug)]
pub enum SdoStep {
    /// Send this request and wait for the next response.
    Send(CanFrame),
    /// The transfer completed; uploaded data (empty for a download).
    Done(Vec<u8>),
    /// The transfer failed; send `abort` (if any) to the server.
    Failed {
        /// Abort frame to send (when *we* abort).
        abort: Option<CanFrame>,
        /// The reason.
        error: Error,
    },
}

#[derive(Debug)]
enum ClientState {
    InitUpload,
    UploadSegments {
        toggle: bool,
        expected: Option<usize>,
    },
    InitDownload {
        segmented: bool,
    },
    DownloadSegments {
        toggle: bool,
        offset: usize,
    },
    Finished,
}

/// Client side of one SDO transfer (sans-IO).
#[derive(Debug)]
pub struct SdoClient {
    node: u8,
    index: u16,
    sub: u8,
    state: ClientState,
    data: Vec<u8>,
}

impl SdoClient {
    /// Starts an upload (read) of `index:sub` on `node`; returns the client and the first request.
    pub fn upload(node: u8, index: u16, sub: u8) -> (Self, CanFrame) {
        let i = index.to_le_bytes();
        let req = frame8(
            REQUEST_BASE + node as u16,
            [0x40, i[0], i[1], sub, 0, 0, 0, 0],
        );
        (
            Self {
                node,
                index,
                sub,
                state: ClientState::InitUpload,
                data: Vec::new(),
            },
            req,
        )
    }

    /// Starts a download (write) of `data` to `index:sub`: expedited for 1..=4 bytes, segmented
    /// otherwise (size indicated).
    pub fn download(node: u8, index: u16, sub: u8, data: &[u8]) -> (Self, CanFrame) {
        let i = index.to_le_bytes();
        let (req, segmented) = if (1..=4).contains(&data.len()) {
            let n = (4 - data.len()) as u8;
            let mut d = [0x23 | (n << 2), i[0], i[1], sub, 0, 0, 0, 0];
            d[4..4 + data.len()].copy_from_slice(data);
            (d, false)
        } else {
            let s = (data.len() as u32).to_le_bytes();
            ([0x21, i[0], i[1], sub, s[0], s[1], s[2], s[3]], true)
        };
        (
            Self {
                node,
                index,
                sub,
                state: ClientState::InitDownload { segmented },
                data: data.to_vec(),
            },
            frame8(REQUEST_BASE + node as u16, req),
        )
    }

    fn fail(&mut self, code: AbortCode) -> SdoStep {
        self.state = ClientState::Finished;
        SdoStep::Failed {
            abort: Some(abort_frame(self.node, self.index, self.sub, code, false)),
            error: self.abort_error(code),
        }
    }

    fn abort_error(&self, code: AbortCode) -> Error {
        Error::SdoAbort {
            node: self.node,
            index: self.index,
            subindex: self.sub,
            code,
        }
    }

    /// The abort frame to send when the caller gives up waiting (protocol timeout), and the
    /// matching error.
    pub fn timeout(&mut self) -> (CanFrame, Error) {
        self.state = ClientState::Finished;
        (
            abort_frame(self.node, self.index, self.sub, AbortCode::TIMEOUT, false),
            Error::Timeout(format!(
                "SDO node {} object {:#06x}:{}",
                self.node, self.index, self.sub
            )),
        )
    }

    /// Feeds a received frame. `None` if it is not this transfer's response COB-ID.
    pub fn on_frame(&mut self, f: &CanFrame) -> Option<SdoStep> {
        if f.id() != RESPONSE_BASE + self.node as u16 || f.is_rtr() {
            return None;
        }
        let d = f.data();
        if d.len() != 8 {
            return Some(self.fail(AbortCode::GENERAL));
        }
        let cs = d[0] >> 5;
        if cs == 4 {
            self.state = ClientState::Finished;
            let code = AbortCode(u32::from_le_bytes([d[4], d[5], d[6], d[7]]));
            return Some(SdoStep::Failed {
                abort: None,
                error: self.abort_error(code),
            });
        }
        let mux_ok = u16::from_le_bytes([d[1], d[2]]) == self.index && d[3] == self.sub;
        let req_id = REQUEST_BASE + self.node as u16;
        let step = match &mut self.state {
            ClientState::InitUpload => {
                if cs != 2 || !mux_ok {
                    return Some(self.fail(AbortCode::INVALID_COMMAND));
                }
                let (e, s) = (d[0] & 0x02 != 0, d[0] & 0x01 != 0);
                if e {
                    let n = if s { ((d[0] >> 2) & 0x03) as usize } else { 0 };
                    self.state = ClientState::Finished;
                    SdoStep::Done(d[4..8 - n].to_vec())
                } else {
                    let expected = s.then(|| u32::from_le_bytes([d[4], d[5], d[6], d[7]]) as usize);
                    self.state = ClientState::UploadSegments {
                        toggle: false,
                        expected,
                    };
                    SdoStep::Send(frame8(req_id, [0x60, 0, 0, 0, 0, 0, 0, 0]))
                }
            }
            ClientState::UploadSegments { toggle, expected } => {
                if cs != 0 {
                    return Some(self.fail(AbortCode::INVALID_COMMAND));
                }
                let t = d[0] & 0x10 != 0;
                if t != *toggle {
                    return Some(self.fail(AbortCode::TOGGLE_BIT));
                }
                let n = ((d[0] >> 1) & 0x07) as usize;
                self.data.extend_from_slice(&d[1..8 - n]);
                let last = d[0] & 0x01 != 0;
                let expected = *expected;
                if let Some(exp) = expected {
                    if self.data.len() > exp {
                        return Some(self.fail(AbortCode::LENGTH_TOO_HIGH));
                    }
                }
                if last {
                    if expected.is_some_and(|e| e != self.data.len()) {
                        return Some(self.fail(AbortCode::LENGTH_TOO_LOW));
                    }
                    self.state = ClientState::Finished;
                    SdoStep::Done(std::mem::take(&mut self.data))
                } else {
                    *toggle = !*toggle;
                    let cmd = 0x60 | if *toggle { 0x10 } else { 0 };
                    SdoStep::Send(frame8(req_id, [cmd, 0, 0, 0, 0, 0, 0, 0]))
                }
            }
            ClientState::InitDownload { segmented } => {
                if cs != 3 || !mux_ok {
                    return Some(self.fail(AbortCode::INVALID_COMMAND));
                }
                if !*segmented {
                    self.state = ClientState::Finished;
                    SdoStep::Done(Vec::new())
                } else {
                    self.state = ClientState::DownloadSegments {
                        toggle: false,
                        offset: 0,
                    };
                    SdoStep::Send(self.next_segment())
                }
            }
            ClientState::DownloadSegments { toggle, offset } => {
                if cs != 1 {
                    return Some(self.fail(AbortCode::INVALID_COMMAND));
                }
                let t = d[0] & 0x10 != 0;
                if t != *toggle {
                    return Some(self.fail(AbortCode::TOGGLE_BIT));
                }
                *offset = (*offset + 7).min(self.data.len());
                if *offset >= self.data.len() {
                    self.state = ClientState::Finished;
                    SdoStep::Done(Vec::new())
                } else {
                    *toggle = !*toggle;
                    SdoStep::Send(self.next_segment())
                }
            }
            ClientState::Finished => return None,
        };
        Some(step)
    }

    fn next_segment(&self) -> CanFrame {
        let (toggle, offset) = match self.state {
            ClientState::DownloadSegments { toggle, offset } => (toggle, offset),
            _ => (false, 0),
        };
        let rest = &self.data[offset..];
        let k = rest.len().min(7);
        let last = offset + k >= self.data.len();
        let n = (7 - k) as u8;
        let mut d = [0u8; 8];
        d[0] = (if toggle { 0x10 } else { 0 }) | (n << 1) | u8::from(last);
        d[1..1 + k].copy_from_slice(&rest[..k]);
        frame8(REQUEST_BASE + self.node as u16, d)
    }
}

/// The object dictionary a [`SdoServer`] serves.
pub trait ObjectDictionary {
    /// Reads `index:sub` (little-endian bytes of the value).
    fn read(&mut self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode>;
    /// Writes `index:sub`; must check the length and access rights.
    fn write(&mut self, index: u16, sub: u8, data: &[u8]) -> Result<(), AbortCode>;
}

#[derive(Debug)]
enum ServerState {
    Idle,
    Uploading {
        index: u16,
        sub: u8,
        data: Vec<u8>,
        offset: usize,
        toggle: bool,
    },
    Downloading {
        index: u16,
        sub: u8,
        size: Option<usize>,
        buf: Vec<u8>,
        toggle: bool,
    },
}

/// Largest segmented download the server buffers (bytes).
pub const MAX_SEGMENTED: usize = 4096;

/// Server side of SDO for one node (sans-IO).
#[derive(Debug)]
pub struct SdoServer {
    node: u8,
    state: ServerState,
    last: Option<Instant>,
    timeout: Duration,
}

impl SdoServer {
    /// A server for `node` whose segmented transfers time out after `timeout` of silence.
    pub fn new(node: u8, timeout: Duration) -> Self {
        Self {
            node,
            state: ServerState::Idle,
            last: None,
            timeout,
        }
    }

    fn resp(&self, d: [u8; 8]) -> CanFrame {
        frame8(RESPONSE_BASE + self.node as u16, d)
    }

    fn abort(&mut self, index: u16, sub: u8, code: AbortCode) -> Option<CanFrame> {
        self.state = ServerState::Idle;
        Some(abort_frame(self.node, index, sub, code, true))
    }

    /// Aborts a stalled segmented transfer (0x05040000) if it has been silent for longer than
    /// the timeout at `now`; returns the abort frame to send.
    pub fn poll(&mut self, now: Instant) -> Option<CanFrame> {
        let (index, sub) = match &self.state {
            ServerState::Idle => return None,
            ServerState::Uploading { index, sub, .. }
            | ServerState::Downloading { index, sub, .. } => (*index, *sub),
        };
        if self
            .last
            .is_some_and(|t| now.saturating_duration_since(t) > self.timeout)
        {
            return self.abort(index, sub, AbortCode::TIMEOUT);
        }
        None
    }

    /// Handles one frame addressed to this server (COB-ID 0x600+node; others are ignored) and
    /// returns the response, if any (none after a client abort).
    pub fn handle(
        &mut self,
        f: &CanFrame,
        od: &mut dyn ObjectDictionary,
        now: Instant,
    ) -> Option<CanFrame> {
        if f.id() != REQUEST_BASE + self.node as u16 || f.is_rtr() {
            return None;
        }
        self.last = Some(now);
        let d = f.data();
        if d.len() != 8 {
            return self.abort(0, 0, AbortCode::GENERAL);
        }
        let cs = d[0] >> 5;
        let index = u16::from_le_bytes([d[1], d[2]]);
        let sub = d[3];
        let i = index.to_le_bytes();
        match cs {
            4 => {
                self.state = ServerState::Idle;
                None
            }
            2 => {
                // Initiate upload.
                let data = match od.read(index, sub) {
                    Ok(v) => v,
                    Err(c) => return self.abort(index, sub, c),
                };
                if (1..=4).contains(&data.len()) {
                    let n = (4 - data.len()) as u8;
                    let mut r = [0x43 | (n << 2), i[0], i[1], sub, 0, 0, 0, 0];
                    r[4..4 + data.len()].copy_from_slice(&data);
                    self.state = ServerState::Idle;
                    Some(self.resp(r))
                } else {
                    let s = (data.len() as u32).to_le_bytes();
                    self.state = ServerState::Uploading {
                        index,
                        sub,
                        data,
                        offset: 0,
                        toggle: false,
                    };
                    Some(self.resp([0x41, i[0], i[1], sub, s[0], s[1], s[2], s[3]]))
                }
            }
            3 => {
                // Upload segment.
                let (index, sub, seg) = match &mut self.state {
                    ServerState::Uploading {
                        index,
                        sub,
                        data,
                        offset,
                        toggle,
                    } => {
                        let t = d[0] & 0x10 != 0;
                        if t != *toggle {
                            let (ix, sb) = (*index, *sub);
                            return self.abort(ix, sb, AbortCode::TOGGLE_BIT);
                        }
                        let rest = &data[*offset..];
                        let k = rest.len().min(7);
                        let last = *offset + k >= data.len();
                        let mut r = [0u8; 8];
                        r[0] = (if t { 0x10 } else { 0 }) | (((7 - k) as u8) << 1) | u8::from(last);
                        r[1..1 + k].copy_from_slice(&rest[..k]);
                        *offset += k;
                        *toggle = !*toggle;
                        (*index, *sub, (r, last))
                    }
                    _ => return self.abort(index, sub, AbortCode::INVALID_COMMAND),
                };
                let _ = (index, sub);
                if seg.1 {
                    self.state = ServerState::Idle;
                }
                Some(self.resp(seg.0))
            }
            1 => {
                // Initiate download.
                let (e, s) = (d[0] & 0x02 != 0, d[0] & 0x01 != 0);
                if e {
                    let n = if s { ((d[0] >> 2) & 0x03) as usize } else { 0 };
                    self.state = ServerState::Idle;
                    match od.write(index, sub, &d[4..8 - n]) {
                        Ok(()) => Some(self.resp([0x60, i[0], i[1], sub, 0, 0, 0, 0])),
                        Err(c) => self.abort(index, sub, c),
                    }
                } else {
                    let size = s.then(|| u32::from_le_bytes([d[4], d[5], d[6], d[7]]) as usize);
                    if size.is_some_and(|z| z > MAX_SEGMENTED) {
                        return self.abort(index, sub, AbortCode::OUT_OF_MEMORY);
                    }
                    self.state = ServerState::Downloading {
                        index,
                        sub,
                        size,
                        buf: Vec::new(),
                        toggle: false,
                    };
                    Some(self.resp([0x60, i[0], i[1], sub, 0, 0, 0, 0]))
                }
            }
            0 => {
                // Download segment.
                let (ix, sb, done, t) = match &mut self.state {
                    ServerState::Downloading {
                        index,
                        sub,
                        size,
                        buf,
                        toggle,
                    } => {
                        let t = d[0] & 0x10 != 0;
                        if t != *toggle {
                            let (ix, sb) = (*index, *sub);
                            return self.abort(ix, sb, AbortCode::TOGGLE_BIT);
                        }
                        let n = ((d[0] >> 1) & 0x07) as usize;
                        buf.extend_from_slice(&d[1..8 - n]);
                        if buf.len() > MAX_SEGMENTED || size.is_some_and(|z| buf.len() > z) {
                            let (ix, sb) = (*index, *sub);
                            return self.abort(ix, sb, AbortCode::LENGTH_TOO_HIGH);
                        }
                        *toggle = !*toggle;
                        let done = if d[0] & 0x01 != 0 {
                            if size.is_some_and(|z| buf.len() != z) {
                                let (ix, sb) = (*index, *sub);
                                return self.abort(ix, sb, AbortCode::LENGTH_TOO_LOW);
                            }
                            Some(std::mem::take(buf))
                        } else {
                            None
                        };
                        (*index, *sub, done, t)
                    }
                    _ => return self.abort(index, sub, AbortCode::INVALID_COMMAND),
                };
                let ack = [0x20 | if t { 0x10 } else { 0 }, 0, 0, 0, 0, 0, 0, 0];
                match done {
                    None => Some(self.resp(ack)),
                    Some(data) => {
                        self.state = ServerState::Idle;
                        match od.write(ix, sb, &data) {
                            Ok(()) => Some(self.resp(ack)),
                            Err(c) => self.abort(ix, sb, c),
                        }
                    }
                }
            }
            _ => self.abort(index, sub, AbortCode::INVALID_COMMAND),
        }
    }
}
