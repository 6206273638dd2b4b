//! CAN over TCP in the cannelloni format, so the agent can reach a CAN-Ethernet gateway running
//! cannelloni, and the simulated rig can run as a separate process.
//!
//! Wire format (verified against mguentner/cannelloni `doc/tcp_protocol.md` and `decoder.cpp`,
//! read through the search tool): after connecting, each peer sends the 12 ASCII bytes
//! `CANNELLONIv1` (no terminator); then frames follow back to back with no delimiter, each
//! `can_id: u32` big-endian (Linux `canid_t`: bit 31 EFF, bit 30 RTR, bit 29 ERR), `len: u8`,
//! then — only when `len & 0x80` marks CAN FD — a `flags: u8`, then `len` data bytes. RTR frames
//! carry their DLC in `len` but no data section.
//!
//! This crate only handles classic 11-bit frames: extended, error and CAN FD frames received
//! from a gateway are consumed and skipped (counted in [`Decoder::skipped`]), never a panic.

use crate::error::{Error, Result};
use crate::frame::CanFrame;
use crate::transport::Transport;
use std::net::SocketAddr;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc;

/// The handshake both peers send first.
pub const HANDSHAKE: &[u8; 12] = b"CANNELLONIv1";
const EFF_FLAG: u32 = 0x8000_0000;
const RTR_FLAG: u32 = 0x4000_0000;
const ERR_FLAG: u32 = 0x2000_0000;
const FD_FLAG: u8 = 0x80;

/// Appends the cannelloni TCP encoding of `frame` to `out` (5..=13 bytes).
pub fn encode_frame(frame: &CanFrame, out: &mut Vec<u8>) {
    let mut id = frame.id() as u32;
    if frame.is_rtr() {
        id |= RTR_FLAG;
    }
    out.extend_from_slice(&id.to_be_bytes());
    out.push(frame.dlc());
    out.extend_from_slice(frame.data());
}

/// A streaming decoder: push bytes as they arrive, pull complete frames.
#[derive(Default, Debug)]
pub struct Decoder {
    buf: Vec<u8>,
    skipped: u64,
}

impl Decoder {
    /// A new decoder with an empty buffer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }
    /// Frames that were well-formed but not classic 11-bit frames (EFF, error, CAN FD).
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Next complete classic frame, `Ok(None)` if more bytes are needed. An `Err` means the
    /// stream is corrupt (length > 64, or > 8 for a classic frame) and cannot be resynchronised.
    pub fn next_frame(&mut self) -> Result<Option<CanFrame>> {
        loop {
            if self.buf.len() < 5 {
                return Ok(None);
            }
            let id = u32::from_be_bytes([self.buf[0], self.buf[1], self.buf[2], self.buf[3]]);
            let len_byte = self.buf[4];
            let fd = len_byte & FD_FLAG != 0;
            let len = (len_byte & !FD_FLAG) as usize;
            let header = if fd { 6 } else { 5 };
            if (fd && len > 64) || (!fd && len > 8) {
                return Err(Error::Malformed {
                    what: "cannelloni frame",
                    detail: format!("length byte {len_byte:#04x}"),
                });
            }
            let rtr = id & RTR_FLAG != 0;
            let data_len = if rtr { 0 } else { len };
            let total = header + data_len;
            if self.buf.len() < total {
                return Ok(None);
            }
            let frame_bytes: Vec<u8> = self.buf.drain(..total).collect();
            if fd || id & (EFF_FLAG | ERR_FLAG) != 0 || (id & 0x1FFF_FFFF) > 0x7FF {
                self.skipped += 1;
                continue;
            }
            let sid = (id & 0x7FF) as u16;
            let frame = if rtr {
                CanFrame::remote(sid, len as u8)?
            } else {
                CanFrame::new(sid, &frame_bytes[header..])?
            };
            return Ok(Some(frame));
        }
    }
}

/// Decodes a whole byte string into frames (test and tooling helper).
pub fn decode_all(bytes: &[u8]) -> Result<Vec<CanFrame>> {
    let mut d = Decoder::new();
    d.push(bytes);
    let mut v = Vec::new();
    while let Some(f) = d.next_frame()? {
        v.push(f);
    }
    Ok(v)
}

/// A cannelloni TCP connection as a [`Transport`]. A reader task decodes incoming frames into
/// a channel; sends are written (TCP_NODELAY) under a lock.
pub struct CannelloniTransport {
    writer: tokio::sync::Mutex<tokio::net::tcp::OwnedWriteHalf>,
    rx: tokio::sync::Mutex<mpsc::UnboundedReceiver<Result<CanFrame>>>,
    peer: SocketAddr,
    reader: tokio::task::JoinHandle<()>,
}

impl CannelloniTransport {
    /// Connects to a cannelloni TCP server (a gateway or `redres-rig-sim`) and handshakes.
    pub async fn connect(addr: SocketAddr) -> Result<Self> {
        let s = TcpStream::connect(addr).await?;
        Self::handshake(s).await
    }

    /// Accepts one client on `listener` and handshakes.
    pub async fn accept(listener: &TcpListener) -> Result<Self> {
        let (s, _) = listener.accept().await?;
        Self::handshake(s).await
    }

    /// Runs the handshake on an established stream.
    pub async fn handshake(mut s: TcpStream) -> Result<Self> {
        s.set_nodelay(true)?;
        let peer = s.peer_addr()?;
        s.write_all(HANDSHAKE).await?;
        let mut hs = [0u8; 12];
        s.read_exact(&mut hs).await?;
        if &hs != HANDSHAKE {
            return Err(Error::Handshake(hs.to_vec()));
        }
        let (mut rd, wr) = s.into_split();
        let (tx, rx) = mpsc::unbounded_channel();
        let reader = tokio::spawn(async move {
            let mut dec = Decoder::new();
            let mut buf = [0u8; 4096];
            loop {
                match rd.read(&mut buf).await {
                    Ok(0) => {
                        let _ = tx.send(Err(Error::Closed));
                        return;
                    }
                    Ok(n) => {
                        dec.push(&buf[..n]);
                        loop {
                            match dec.next_frame() {
                                Ok(Some(f)) => {
                                    if tx.send(Ok(f)).is_err() {
                                        return;
                                    }
                                }
                                Ok(None) => break,
                                Err(e) => {
                                    let _ = tx.send(Err(e));
                                    return;
                                }
                            }
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(Err(Error::Io(e)));
                        return;
                    }
                }
            }
        });
        Ok(Self {
            writer: tokio::sync::Mutex::new(wr),
            rx: tokio::sync::Mutex::new(rx),
            peer,
            reader,
        })
    }

    /// The remote address.
    pub fn peer(&self) -> SocketAddr {
        self.peer
    }
}

impl Drop for CannelloniTransport {
    fn drop(&mut self) {
        self.reader.abort();
    }
}

#[async_trait::async_trait]
impl Transport for CannelloniTransport {
    async fn send(&self, frame: CanFrame) -> Result<()> {
        let mut v = Vec::with_capacity(13);
        encode_frame(&frame, &mut v);
        self.writer.lock().await.write_all(&v).await?;
        Ok(())
    }

    async fn recv(&self) -> Result<CanFrame> {
        match self.rx.lock().await.recv().await {
            Some(r) => r,
            None => Err(Error::Closed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skips_extended_and_fd_frames() {
        let mut b = Vec::new();
        b.extend_from_slice(&(0x1234_5678u32 | EFF_FLAG).to_be_bytes());
        b.push(2);
        b.extend_from_slice(&[1, 2]);
        b.extend_from_slice(&0x123u32.to_be_bytes());
        b.push(FD_FLAG | 12);
        b.push(0);
        b.extend_from_slice(&[0; 12]);
        encode_frame(&CanFrame::new(0x701, &[5]).unwrap(), &mut b);
        encode_frame(&CanFrame::remote(0x181, 8).unwrap(), &mut b);
        let mut d = Decoder::new();
        d.push(&b);
        assert_eq!(
            d.next_frame().unwrap(),
            Some(CanFrame::new(0x701, &[5]).unwrap())
        );
        assert_eq!(
            d.next_frame().unwrap(),
            Some(CanFrame::remote(0x181, 8).unwrap())
        );
        assert_eq!(d.next_frame().unwrap(), None);
        assert_eq!(d.skipped(), 2);
    }

    #[test]
    fn byte_by_byte_feeding() {
        let f = CanFrame::new(0x601, &[0x40, 0x41, 0x60, 0, 0, 0, 0, 0]).unwrap();
        let mut b = Vec::new();
        encode_frame(&f, &mut b);
        assert_eq!(&b[..5], &[0, 0, 0x06, 0x01, 8]);
        let mut d = Decoder::new();
        for (i, x) in b.iter().enumerate() {
            d.push(&[*x]);
            let r = d.next_frame().unwrap();
            if i + 1 < b.len() {
                assert!(r.is_none());
            } else {
                assert_eq!(r, Some(f));
            }
        }
    }

    #[test]
    fn rejects_bad_length() {
        let mut b = 0x100u32.to_be_bytes().to_vec();
        b.push(9);
        assert!(decode_all(&b).is_err());
    }
}
