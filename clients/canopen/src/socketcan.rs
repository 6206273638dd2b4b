//! SocketCAN transport for the lab PC (Linux `can0` etc.), through the `socketcan` crate.
//!
//! The socket is used in blocking mode on two dedicated threads (a reader with a 50 ms read
//! timeout so it notices shutdown, and a writer fed by a channel), which keeps this independent
//! of the crate's optional async back-ends. This machine has no AF_CAN, so the transport is
//! compiled and its frame conversions unit-tested, but opening an interface only works on the
//! lab PC. Extended and error frames are skipped; an error frame whose class is bus-off is
//! reported as [`Error::BusOff`].

use crate::error::{Error, Result};
use crate::frame::CanFrame;
use crate::transport::Transport;
use socketcan::{EmbeddedFrame, Id, Socket, StandardId};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, oneshot};

type Job = (CanFrame, oneshot::Sender<Result<()>>);

/// A SocketCAN interface as a [`Transport`].
pub struct SocketCanTransport {
    jobs: mpsc::UnboundedSender<Job>,
    rx: tokio::sync::Mutex<mpsc::UnboundedReceiver<Result<CanFrame>>>,
    stop: Arc<AtomicBool>,
}

/// Converts to the `socketcan` crate's frame.
pub fn to_socketcan(f: &CanFrame) -> Result<socketcan::CanFrame> {
    let id = StandardId::new(f.id()).ok_or(Error::InvalidId(f.id() as u32))?;
    let out = if f.is_rtr() {
        socketcan::CanFrame::new_remote(id, f.dlc() as usize)
    } else {
        socketcan::CanFrame::new(id, f.data())
    };
    out.ok_or(Error::InvalidLength(f.dlc() as usize))
}

/// Converts from the `socketcan` crate's frame; `Ok(None)` for extended/error frames.
pub fn from_socketcan(f: &socketcan::CanFrame) -> Result<Option<CanFrame>> {
    if let socketcan::CanFrame::Error(e) = f {
        if e.error_bits() & 0x40 != 0 {
            // CAN_ERR_BUSOFF
            return Err(Error::BusOff);
        }
        return Ok(None);
    }
    let id = match f.id() {
        Id::Standard(s) => s.as_raw(),
        Id::Extended(_) => return Ok(None),
    };
    if f.is_remote_frame() {
        Ok(Some(CanFrame::remote(id, f.dlc() as u8)?))
    } else {
        Ok(Some(CanFrame::new(id, f.data())?))
    }
}

impl SocketCanTransport {
    /// Opens interface `ifname` (e.g. `can0`).
    pub fn open(ifname: &str) -> Result<Self> {
        let sock = Arc::new(socketcan::CanSocket::open(ifname)?);
        sock.set_read_timeout(Duration::from_millis(50))?;
        let stop = Arc::new(AtomicBool::new(false));
        let (ftx, frx) = mpsc::unbounded_channel();
        let (jtx, mut jrx) = mpsc::unbounded_channel::<Job>();
        let rs = sock.clone();
        let rstop = stop.clone();
        std::thread::spawn(move || {
            while !rstop.load(Ordering::Relaxed) {
                match rs.read_frame() {
                    Ok(f) => match from_socketcan(&f) {
                        Ok(Some(f)) => {
                            if ftx.send(Ok(f)).is_err() {
                                return;
                            }
                        }
                        Ok(None) => {}
                        Err(e) => {
                            let _ = ftx.send(Err(e));
                        }
                    },
                    Err(e)
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) => {}
                    Err(e) => {
                        let _ = ftx.send(Err(Error::Io(e)));
                        return;
                    }
                }
            }
        });
        std::thread::spawn(move || {
            while let Some((f, done)) = jrx.blocking_recv() {
                let r = to_socketcan(&f).and_then(|sf| {
                    sock.write_frame(&sf).map_err(|e| {
                        // ENOBUFS on a bus-off controller.
                        if e.raw_os_error() == Some(105) {
                            Error::BusOff
                        } else {
                            Error::Io(e)
                        }
                    })
                });
                let _ = done.send(r);
            }
        });
        Ok(Self {
            jobs: jtx,
            rx: tokio::sync::Mutex::new(frx),
            stop,
        })
    }
}

impl Drop for SocketCanTransport {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[async_trait::async_trait]
impl Transport for SocketCanTransport {
    async fn send(&self, frame: CanFrame) -> Result<()> {
        let (tx, rx) = oneshot::channel();
        self.jobs.send((frame, tx)).map_err(|_| Error::Closed)?;
        rx.await.map_err(|_| Error::Closed)?
    }

    async fn recv(&self) -> Result<CanFrame> {
        self.rx
            .lock()
            .await
            .recv()
            .await
            .unwrap_or(Err(Error::Closed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_round_trip() {
        for f in [
            CanFrame::new(0x201, &[1, 2, 3, 4, 5, 6, 7, 8]).unwrap(),
            CanFrame::new(0x000, &[]).unwrap(),
            CanFrame::remote(0x701, 1).unwrap(),
        ] {
            let s = to_socketcan(&f).unwrap();
            assert_eq!(from_socketcan(&s).unwrap(), Some(f));
        }
    }

    #[test]
    fn open_fails_cleanly_without_can() {
        // No AF_CAN / no such interface here: must be an error, not a panic.
        assert!(SocketCanTransport::open("redres-nonexistent0").is_err());
    }
}
