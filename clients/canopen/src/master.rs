//! An async CANopen master over any [`Transport`]: a dispatcher task routes SDO responses to
//! the waiting SDO client and everything else (heartbeats, EMCY, TPDOs, ...) to an event
//! channel, with bus-time stamps; helpers for SDO read/write, NMT, SYNC, PDO configuration and
//! the CiA 402 enable sequence.

use crate::cia402::State;
use crate::epos2::obj;
use crate::error::{Error, Result};
use crate::frame::CanFrame;
use crate::nmt::{self, NmtCommand};
use crate::pdo::PdoConfig;
use crate::sdo::{SdoClient, SdoStep, RESPONSE_BASE};
use crate::transport::Transport;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;

/// A received frame with its bus time of arrival.
#[derive(Clone, Copy, Debug)]
pub struct Received {
    /// Arrival time (tokio clock).
    pub at: Instant,
    /// The frame.
    pub frame: CanFrame,
}

type Waiters = Arc<Mutex<HashMap<u8, mpsc::UnboundedSender<CanFrame>>>>;

/// The master. SDO transfers to one node are serialised; different nodes may run concurrently.
pub struct Master {
    transport: Arc<dyn Transport>,
    waiters: Waiters,
    node_locks: Mutex<HashMap<u8, Arc<tokio::sync::Mutex<()>>>>,
    dispatcher: tokio::task::JoinHandle<()>,
    /// Timeout for each SDO response.
    pub sdo_timeout: Duration,
}

impl Drop for Master {
    fn drop(&mut self) {
        self.dispatcher.abort();
    }
}

impl Master {
    /// Starts the dispatcher; returns the master and the channel of non-SDO frames. The
    /// channel closes when the transport fails (its last item is never an SDO response).
    pub fn new(transport: Arc<dyn Transport>) -> (Self, mpsc::UnboundedReceiver<Received>) {
        let (ev_tx, ev_rx) = mpsc::unbounded_channel();
        let waiters: Waiters = Arc::new(Mutex::new(HashMap::new()));
        let w2 = waiters.clone();
        let t2 = transport.clone();
        let dispatcher = tokio::spawn(async move {
            loop {
                let f = match t2.recv().await {
                    Ok(f) => f,
                    Err(e) => {
                        tracing::warn!("master transport closed: {e}");
                        return;
                    }
                };
                let at = Instant::now();
                if (RESPONSE_BASE + 1..=RESPONSE_BASE + 127).contains(&f.id()) {
                    let node = (f.id() - RESPONSE_BASE) as u8;
                    let tx = w2
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .get(&node)
                        .cloned();
                    if let Some(tx) = tx {
                        let _ = tx.send(f);
                        continue;
                    }
                }
                if ev_tx.send(Received { at, frame: f }).is_err() {
                    return;
                }
            }
        });
        (
            Self {
                transport,
                waiters,
                node_locks: Mutex::new(HashMap::new()),
                dispatcher,
                sdo_timeout: Duration::from_millis(50),
            },
            ev_rx,
        )
    }

    /// The underlying transport.
    pub fn transport(&self) -> &Arc<dyn Transport> {
        &self.transport
    }

    /// Sends a raw frame.
    pub async fn send(&self, f: CanFrame) -> Result<()> {
        self.transport.send(f).await
    }

    /// Sends an NMT command to `node` (0 = all).
    pub async fn nmt(&self, cmd: NmtCommand, node: u8) -> Result<()> {
        self.send(nmt::command_frame(cmd, node)).await
    }

    /// Sends one SYNC.
    pub async fn sync(&self) -> Result<()> {
        self.send(crate::sync::frame(None)).await
    }

    fn node_lock(&self, node: u8) -> Arc<tokio::sync::Mutex<()>> {
        self.node_locks
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry(node)
            .or_default()
            .clone()
    }

    async fn run(&self, node: u8, mut client: SdoClient, first: CanFrame) -> Result<Vec<u8>> {
        let lock = self.node_lock(node);
        let _g = lock.lock().await;
        let (tx, mut rx) = mpsc::unbounded_channel();
        self.waiters
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(node, tx);
        let result = async {
            self.transport.send(first).await?;
            loop {
                let f = match tokio::time::timeout(self.sdo_timeout, rx.recv()).await {
                    Ok(Some(f)) => f,
                    Ok(None) => return Err(Error::Closed),
                    Err(_) => {
                        let (abort, err) = client.timeout();
                        let _ = self.transport.send(abort).await;
                        return Err(err);
                    }
                };
                match client.on_frame(&f) {
                    None => continue,
                    Some(SdoStep::Send(next)) => self.transport.send(next).await?,
                    Some(SdoStep::Done(d)) => return Ok(d),
                    Some(SdoStep::Failed { abort, error }) => {
                        if let Some(a) = abort {
                            let _ = self.transport.send(a).await;
                        }
                        return Err(error);
                    }
                }
            }
        }
        .await;
        self.waiters
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&node);
        result
    }

    /// SDO upload (read) of `index:sub` from `node`.
    pub async fn sdo_read(&self, node: u8, index: u16, sub: u8) -> Result<Vec<u8>> {
        let (c, f) = SdoClient::upload(node, index, sub);
        self.run(node, c, f).await
    }

    /// SDO download (write) of `data` to `index:sub` on `node`.
    pub async fn sdo_write(&self, node: u8, index: u16, sub: u8, data: &[u8]) -> Result<()> {
        let (c, f) = SdoClient::download(node, index, sub, data);
        self.run(node, c, f).await.map(|_| ())
    }

    /// Reads a u16.
    pub async fn read_u16(&self, node: u8, index: u16, sub: u8) -> Result<u16> {
        let d = self.sdo_read(node, index, sub).await?;
        let b: [u8; 2] = d.as_slice().try_into().map_err(|_| Error::Malformed {
            what: "u16 object",
            detail: format!("{} bytes", d.len()),
        })?;
        Ok(u16::from_le_bytes(b))
    }

    /// Reads an i32.
    pub async fn read_i32(&self, node: u8, index: u16, sub: u8) -> Result<i32> {
        let d = self.sdo_read(node, index, sub).await?;
        let b: [u8; 4] = d.as_slice().try_into().map_err(|_| Error::Malformed {
            what: "i32 object",
            detail: format!("{} bytes", d.len()),
        })?;
        Ok(i32::from_le_bytes(b))
    }

    /// Applies a PDO configuration with its SDO write sequence.
    pub async fn configure_pdo(&self, node: u8, cfg: &PdoConfig) -> Result<()> {
        for w in cfg.sdo_writes() {
            self.sdo_write(node, w.index, w.sub, &w.data).await?;
        }
        Ok(())
    }

    /// Reads the CiA 402 state of `node`.
    pub async fn drive_state(&self, node: u8) -> Result<State> {
        Ok(State::from_statusword(
            self.read_u16(node, obj::STATUSWORD, 0).await?,
        ))
    }

    /// Runs the enable sequence (fault reset if needed → shutdown → switch on → enable
    /// operation) by SDO, checking the statusword after each step; gives up after `deadline`.
    pub async fn enable_drive(&self, node: u8, deadline: Duration) -> Result<()> {
        let end = Instant::now() + deadline;
        loop {
            let s = self.drive_state(node).await?;
            if s == State::OperationEnabled {
                return Ok(());
            }
            if Instant::now() > end {
                return Err(Error::Timeout(format!(
                    "node {node} stuck in {s:?} during the enable sequence"
                )));
            }
            match s.next_enable_command() {
                Some(cw) => {
                    if cw == crate::cia402::controlword::FAULT_RESET {
                        // Bit 7 acts on its rising edge.
                        self.sdo_write(node, obj::CONTROLWORD, 0, &0u16.to_le_bytes())
                            .await?;
                    }
                    self.sdo_write(node, obj::CONTROLWORD, 0, &cw.to_le_bytes())
                        .await?
                }
                None => tokio::time::sleep(Duration::from_millis(1)).await,
            }
        }
    }
}
