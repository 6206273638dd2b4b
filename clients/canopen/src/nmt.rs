//! NMT (network management, CiA 301 §7.2.8): the master's commands (COB-ID 0x000) and the
//! slave-side state machine (Initialisation → Pre-operational ⇄ Operational ⇄ Stopped).

use crate::error::{Error, Result};
use crate::frame::CanFrame;

/// COB-ID of NMT commands.
pub const NMT_ID: u16 = 0x000;

/// NMT command specifiers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NmtCommand {
    /// Start remote node → Operational.
    Start = 0x01,
    /// Stop remote node → Stopped.
    Stop = 0x02,
    /// Enter pre-operational.
    EnterPreOperational = 0x80,
    /// Reset application (and communication).
    ResetNode = 0x81,
    /// Reset communication.
    ResetCommunication = 0x82,
}

impl NmtCommand {
    /// From the command specifier byte.
    pub fn from_byte(b: u8) -> Option<Self> {
        Some(match b {
            0x01 => Self::Start,
            0x02 => Self::Stop,
            0x80 => Self::EnterPreOperational,
            0x81 => Self::ResetNode,
            0x82 => Self::ResetCommunication,
            _ => return None,
        })
    }
}

/// NMT states as reported in heartbeat/boot-up frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NmtState {
    /// Boot-up (heartbeat byte 0x00).
    BootUp = 0x00,
    /// Stopped (0x04).
    Stopped = 0x04,
    /// Operational (0x05).
    Operational = 0x05,
    /// Pre-operational (0x7F).
    PreOperational = 0x7F,
}

impl NmtState {
    /// From the heartbeat state byte (toggle bit 7 masked off).
    pub fn from_byte(b: u8) -> Option<Self> {
        Some(match b & 0x7F {
            0x00 => Self::BootUp,
            0x04 => Self::Stopped,
            0x05 => Self::Operational,
            0x7F => Self::PreOperational,
            _ => return None,
        })
    }
}

/// The NMT command frame for `node` (0 = all nodes).
pub fn command_frame(cmd: NmtCommand, node: u8) -> CanFrame {
    CanFrame::new(NMT_ID, &[cmd as u8, node]).expect("2 bytes, id 0")
}

/// Parses an NMT command frame: `(command, target node; 0 = all)`.
pub fn parse_command(frame: &CanFrame) -> Result<(NmtCommand, u8)> {
    let d = frame.data();
    if frame.id() != NMT_ID || d.len() != 2 {
        return Err(Error::Malformed {
            what: "NMT command",
            detail: format!("{frame:?}"),
        });
    }
    let cmd = NmtCommand::from_byte(d[0]).ok_or_else(|| Error::Malformed {
        what: "NMT command",
        detail: format!("specifier {:#04x}", d[0]),
    })?;
    Ok((cmd, d[1]))
}

/// Slave-side NMT state machine.
#[derive(Clone, Debug)]
pub struct NmtSlave {
    node: u8,
    state: NmtState,
}

/// What a slave must do after an NMT command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NmtAction {
    /// Nothing beyond the state change.
    None,
    /// Reset the application (re-load defaults), then send boot-up.
    ResetApplication,
    /// Reset communication parameters, then send boot-up.
    ResetCommunication,
}

impl NmtSlave {
    /// A slave that has just booted and is pre-operational (after sending its boot-up frame).
    pub fn new(node: u8) -> Self {
        Self {
            node,
            state: NmtState::PreOperational,
        }
    }
    /// Current state.
    pub fn state(&self) -> NmtState {
        self.state
    }
    /// Applies `cmd` addressed to `target` (0 = broadcast); ignores other nodes' commands.
    pub fn handle(&mut self, cmd: NmtCommand, target: u8) -> NmtAction {
        if target != 0 && target != self.node {
            return NmtAction::None;
        }
        match cmd {
            NmtCommand::Start => self.state = NmtState::Operational,
            NmtCommand::Stop => self.state = NmtState::Stopped,
            NmtCommand::EnterPreOperational => self.state = NmtState::PreOperational,
            NmtCommand::ResetNode => {
                self.state = NmtState::PreOperational;
                return NmtAction::ResetApplication;
            }
            NmtCommand::ResetCommunication => {
                self.state = NmtState::PreOperational;
                return NmtAction::ResetCommunication;
            }
        }
        NmtAction::None
    }
    /// True if PDOs may be exchanged (Operational only).
    pub fn pdo_allowed(&self) -> bool {
        self.state == NmtState::Operational
    }
    /// True if SDO is served (Pre-operational and Operational; not Stopped).
    pub fn sdo_allowed(&self) -> bool {
        self.state != NmtState::Stopped
    }
}
