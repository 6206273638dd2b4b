//! An in-process CAN bus: many endpoints, broadcast delivery, a frame log with bus timestamps,
//! and fault-injection hooks (dropping frames, bus-off of one endpoint).
//!
//! Why: this machine has no kernel CAN (no vcan), and tests need to see every frame on the bus
//! with its (virtual) time to assert e.g. "no motion frame before refusal" or "quick stop within
//! 10 ms". Delivery is instantaneous; timestamps are `tokio::time::Instant` offsets from the
//! bus's creation, so they are virtual under a paused tokio clock.

use crate::error::{Error, Result};
use crate::frame::CanFrame;
use crate::transport::Transport;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;

/// A frame as seen on the bus.
#[derive(Clone, Debug)]
pub struct LoggedFrame {
    /// Bus time since the bus was created.
    pub at: Duration,
    /// Endpoint id of the sender (see [`BusPort::id`]).
    pub from: usize,
    /// The frame.
    pub frame: CanFrame,
    /// True if a drop filter discarded it (no endpoint received it).
    pub dropped: bool,
}

/// Decides, for a frame sent by endpoint `from`, whether to drop it (`true` = drop).
pub type DropFilter = Box<dyn FnMut(usize, &CanFrame) -> bool + Send>;

struct Endpoint {
    id: usize,
    name: String,
    tx: mpsc::UnboundedSender<CanFrame>,
    bus_off_until: Option<Instant>,
}

struct Inner {
    start: Instant,
    endpoints: Vec<Endpoint>,
    log: Vec<LoggedFrame>,
    log_enabled: bool,
    drop_filter: Option<DropFilter>,
    next_id: usize,
}

/// The bus. Cheap to clone (shared handle).
#[derive(Clone)]
pub struct Bus {
    inner: Arc<Mutex<Inner>>,
}

impl Default for Bus {
    fn default() -> Self {
        Self::new()
    }
}

impl Bus {
    /// A new, empty bus with logging on.
    pub fn new() -> Self {
        Self {
            inner: Arc::new(Mutex::new(Inner {
                start: Instant::now(),
                endpoints: Vec::new(),
                log: Vec::new(),
                log_enabled: true,
                drop_filter: None,
                next_id: 0,
            })),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A poisoned lock only means a panicking test thread; the data is still consistent.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Attaches a new endpoint named `name` (names only appear in [`Bus::endpoint_name`]).
    pub fn attach(&self, name: &str) -> BusPort {
        let (tx, rx) = mpsc::unbounded_channel();
        let mut g = self.lock();
        let id = g.next_id;
        g.next_id += 1;
        g.endpoints.push(Endpoint {
            id,
            name: name.to_string(),
            tx,
            bus_off_until: None,
        });
        BusPort {
            id,
            bus: self.clone(),
            rx: tokio::sync::Mutex::new(rx),
        }
    }

    /// Name of endpoint `id`, if attached.
    pub fn endpoint_name(&self, id: usize) -> Option<String> {
        self.lock()
            .endpoints
            .iter()
            .find(|e| e.id == id)
            .map(|e| e.name.clone())
    }

    /// Bus time now (since creation).
    pub fn now(&self) -> Duration {
        Instant::now() - self.lock().start
    }

    /// Bus time of a tokio instant (saturating at 0).
    pub fn at(&self, t: Instant) -> Duration {
        t.saturating_duration_since(self.lock().start)
    }

    /// A copy of the frame log.
    pub fn log(&self) -> Vec<LoggedFrame> {
        self.lock().log.clone()
    }

    /// Turns logging on or off (long real-time runs).
    pub fn set_logging(&self, on: bool) {
        self.lock().log_enabled = on;
    }

    /// Installs a drop filter (replaces any previous one).
    pub fn set_drop_filter(&self, f: DropFilter) {
        self.lock().drop_filter = Some(f);
    }

    /// Removes the drop filter.
    pub fn clear_drop_filter(&self) {
        self.lock().drop_filter = None;
    }

    /// Puts endpoint `id` bus-off for `dur` of bus time: its sends fail with [`Error::BusOff`]
    /// and it receives nothing.
    pub fn set_bus_off(&self, id: usize, dur: Duration) {
        let until = Instant::now() + dur;
        if let Some(e) = self.lock().endpoints.iter_mut().find(|e| e.id == id) {
            e.bus_off_until = Some(until);
        }
    }

    fn deliver(&self, from: usize, frame: CanFrame) -> Result<()> {
        let now = Instant::now();
        let mut g = self.lock();
        let off = |e: &Endpoint| e.bus_off_until.is_some_and(|u| now < u);
        match g.endpoints.iter().find(|e| e.id == from) {
            Some(e) if off(e) => return Err(Error::BusOff),
            Some(_) => {}
            None => return Err(Error::Closed),
        }
        let dropped = match g.drop_filter.as_mut() {
            Some(f) => f(from, &frame),
            None => false,
        };
        if g.log_enabled {
            let at = now - g.start;
            g.log.push(LoggedFrame {
                at,
                from,
                frame,
                dropped,
            });
        }
        if !dropped {
            for e in g.endpoints.iter() {
                if e.id != from && !off(e) {
                    // A closed receiver is a detached endpoint; ignore it.
                    let _ = e.tx.send(frame);
                }
            }
        }
        Ok(())
    }

    fn detach(&self, id: usize) {
        self.lock().endpoints.retain(|e| e.id != id);
    }
}

/// One endpoint on a [`Bus`]; implements [`Transport`]. Detaches when dropped.
pub struct BusPort {
    id: usize,
    bus: Bus,
    rx: tokio::sync::Mutex<mpsc::UnboundedReceiver<CanFrame>>,
}

impl BusPort {
    /// This endpoint's id (as in [`LoggedFrame::from`]).
    pub fn id(&self) -> usize {
        self.id
    }
    /// The bus this endpoint is attached to.
    pub fn bus(&self) -> &Bus {
        &self.bus
    }
}

impl Drop for BusPort {
    fn drop(&mut self) {
        self.bus.detach(self.id);
    }
}

#[async_trait::async_trait]
impl Transport for BusPort {
    async fn send(&self, frame: CanFrame) -> Result<()> {
        self.bus.deliver(self.id, frame)
    }

    async fn recv(&self) -> Result<CanFrame> {
        self.rx.lock().await.recv().await.ok_or(Error::Closed)
    }
}
