//! Heartbeat (CiA 301 §7.2.8.3.2.2): producer frames on COB-ID 0x700+node carrying the NMT
//! state, and a consumer that declares a node lost when no heartbeat arrived within its
//! consumer time. All times are `tokio::time::Instant` (virtual under a paused clock).

use crate::error::{Error, Result};
use crate::frame::CanFrame;
use crate::nmt::NmtState;
use std::collections::BTreeMap;
use std::time::Duration;
use tokio::time::Instant;

/// Base COB-ID of heartbeat / boot-up frames.
pub const HEARTBEAT_BASE: u16 = 0x700;

/// The heartbeat (or, with [`NmtState::BootUp`], boot-up) frame of `node` (1..=127).
pub fn frame(node: u8, state: NmtState) -> CanFrame {
    CanFrame::new(HEARTBEAT_BASE + (node as u16 & 0x7F), &[state as u8]).expect("valid")
}

/// Parses a heartbeat frame: `(node, state)`. `Ok(None)` if it is not a heartbeat COB-ID.
pub fn parse(f: &CanFrame) -> Result<Option<(u8, NmtState)>> {
    if !(0x701..=0x77F).contains(&f.id()) || f.is_rtr() {
        return Ok(None);
    }
    let node = (f.id() - HEARTBEAT_BASE) as u8;
    match f.data() {
        [b] => NmtState::from_byte(*b)
            .map(|s| Some((node, s)))
            .ok_or_else(|| Error::Malformed {
                what: "heartbeat",
                detail: format!("state {b:#04x}"),
            }),
        d => Err(Error::Malformed {
            what: "heartbeat",
            detail: format!("{} bytes", d.len()),
        }),
    }
}

/// Heartbeat producer: says when the next frame is due.
#[derive(Clone, Debug)]
pub struct Producer {
    period: Duration,
    next: Option<Instant>,
}

impl Producer {
    /// Period `period` (0 = disabled, as object 0x1017 = 0).
    pub fn new(period: Duration) -> Self {
        Self { period, next: None }
    }
    /// Changes the period (restarts the schedule).
    pub fn set_period(&mut self, period: Duration) {
        self.period = period;
        self.next = None;
    }
    /// True if a heartbeat must be sent at `now` (then schedules the next one).
    pub fn poll(&mut self, now: Instant) -> bool {
        if self.period.is_zero() {
            return false;
        }
        match self.next {
            Some(t) if now < t => false,
            _ => {
                self.next = Some(now + self.period);
                true
            }
        }
    }
}

#[derive(Clone, Debug)]
struct Watched {
    timeout: Duration,
    since: Instant,
    last_state: Option<NmtState>,
    lost: bool,
}

/// A loss or recovery detected by the [`Consumer`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeartbeatEvent {
    /// No heartbeat from `node` for longer than its timeout; `silent_for` is the bus time since
    /// the last heartbeat (or since watching began).
    Lost { node: u8, silent_for: Duration },
    /// A lost node's heartbeat came back.
    Recovered { node: u8 },
}

/// Heartbeat consumer. Unlike the bare CiA 301 rule (monitoring starts at the first
/// heartbeat), a node is monitored from the moment it is watched: a node that never speaks is
/// also lost — the safer choice for motion.
#[derive(Clone, Debug, Default)]
pub struct Consumer {
    nodes: BTreeMap<u8, Watched>,
}

impl Consumer {
    /// An empty consumer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Starts watching `node` with consumer time `timeout` from `now`.
    pub fn watch(&mut self, node: u8, timeout: Duration, now: Instant) {
        self.nodes.insert(
            node,
            Watched {
                timeout,
                since: now,
                last_state: None,
                lost: false,
            },
        );
    }
    /// Feeds a received frame; returns a recovery event if a lost node came back.
    pub fn on_frame(&mut self, f: &CanFrame, now: Instant) -> Option<HeartbeatEvent> {
        let (node, state) = parse(f).ok().flatten()?;
        let w = self.nodes.get_mut(&node)?;
        w.since = now;
        w.last_state = Some(state);
        if w.lost {
            w.lost = false;
            return Some(HeartbeatEvent::Recovered { node });
        }
        None
    }
    /// Checks every watched node at `now`; reports each loss once.
    pub fn check(&mut self, now: Instant) -> Vec<HeartbeatEvent> {
        let mut ev = Vec::new();
        for (&node, w) in self.nodes.iter_mut() {
            let silent = now.saturating_duration_since(w.since);
            if !w.lost && silent > w.timeout {
                w.lost = true;
                ev.push(HeartbeatEvent::Lost {
                    node,
                    silent_for: silent,
                });
            }
        }
        ev
    }
    /// Last NMT state heard from `node`.
    pub fn state(&self, node: u8) -> Option<NmtState> {
        self.nodes.get(&node).and_then(|w| w.last_state)
    }
    /// True if `node` is currently considered lost.
    pub fn is_lost(&self, node: u8) -> bool {
        self.nodes.get(&node).is_some_and(|w| w.lost)
    }
}
