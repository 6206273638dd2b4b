//! The CiA 402 (IEC 61800-7-201) drive state machine: statusword (0x6041) decoding,
//! controlword (0x6040) commands, the drive-side transition logic used by the simulator, and
//! the master-side enable sequence (shutdown → switch on → enable operation), quick stop and
//! fault reset.

/// Controlword values and bits (object 0x6040).
pub mod controlword {
    /// Shutdown: → Ready to switch on.
    pub const SHUTDOWN: u16 = 0x0006;
    /// Switch on: → Switched on.
    pub const SWITCH_ON: u16 = 0x0007;
    /// Enable operation: → Operation enabled.
    pub const ENABLE_OPERATION: u16 = 0x000F;
    /// Disable voltage: → Switch on disabled.
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    /// Quick stop: → Quick stop active (bit 2 low, bit 1 high).
    pub const QUICK_STOP: u16 = 0x0002;
    /// Disable operation: Operation enabled → Switched on.
    pub const DISABLE_OPERATION: u16 = 0x0007;
    /// Fault reset (acts on the rising edge of bit 7).
    pub const FAULT_RESET: u16 = 0x0080;
    /// Bit 4: operation-mode specific — "enable ip mode" in interpolated position mode,
    /// "new set-point" in profile position mode.
    pub const BIT4_MODE: u16 = 0x0010;
    /// Bit 5: "change set immediately" (profile position mode).
    pub const CHANGE_IMMEDIATELY: u16 = 0x0020;
    /// Bit 6: relative target (profile position mode).
    pub const RELATIVE: u16 = 0x0040;
    /// Bit 8: halt.
    pub const HALT: u16 = 0x0100;
}

/// Statusword bits (object 0x6041).
pub mod statusword {
    /// Bit 3: fault.
    pub const FAULT: u16 = 0x0008;
    /// Bit 4: voltage enabled.
    pub const VOLTAGE_ENABLED: u16 = 0x0010;
    /// Bit 5: quick stop (active low: 1 = not quick-stopping).
    pub const QUICK_STOP: u16 = 0x0020;
    /// Bit 7: warning.
    pub const WARNING: u16 = 0x0080;
    /// Bit 9: remote.
    pub const REMOTE: u16 = 0x0200;
    /// Bit 10: target reached.
    pub const TARGET_REACHED: u16 = 0x0400;
    /// Bit 11: internal limit active.
    pub const INTERNAL_LIMIT: u16 = 0x0800;
    /// Bit 12: mode specific — "ip mode active" (IPM), "set-point acknowledge" (PPM).
    pub const BIT12_MODE: u16 = 0x1000;
    /// Bit 13: mode specific — "following error" (position modes).
    pub const FOLLOWING_ERROR: u16 = 0x2000;
}

/// The CiA 402 power states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// Not ready to switch on.
    NotReadyToSwitchOn,
    /// Switch on disabled.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on.
    SwitchedOn,
    /// Operation enabled (motor controlled).
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Fault reaction active.
    FaultReactionActive,
    /// Fault.
    Fault,
}

impl State {
    /// Decodes the state from a statusword (CiA 402 masks 0x4F / 0x6F).
    pub fn from_statusword(sw: u16) -> Self {
        if sw & 0x4F == 0x00 {
            State::NotReadyToSwitchOn
        } else if sw & 0x4F == 0x40 {
            State::SwitchOnDisabled
        } else if sw & 0x6F == 0x21 {
            State::ReadyToSwitchOn
        } else if sw & 0x6F == 0x23 {
            State::SwitchedOn
        } else if sw & 0x6F == 0x27 {
            State::OperationEnabled
        } else if sw & 0x6F == 0x07 {
            State::QuickStopActive
        } else if sw & 0x4F == 0x0F {
            State::FaultReactionActive
        } else if sw & 0x4F == 0x08 {
            State::Fault
        } else {
            // Remaining bit patterns are not defined; treat as not ready (safe).
            State::NotReadyToSwitchOn
        }
    }

    /// The state bits (0..6) of the statusword for this state.
    pub fn statusword_bits(self) -> u16 {
        match self {
            State::NotReadyToSwitchOn => 0x00,
            State::SwitchOnDisabled => 0x40,
            State::ReadyToSwitchOn => 0x21,
            State::SwitchedOn => 0x23,
            State::OperationEnabled => 0x27,
            State::QuickStopActive => 0x07,
            State::FaultReactionActive => 0x0F,
            State::Fault => 0x08,
        }
    }

    /// The next controlword the master sends to move towards Operation enabled, or `None` when
    /// already there (or in a transient state it must wait out).
    pub fn next_enable_command(self) -> Option<u16> {
        match self {
            State::Fault => Some(controlword::FAULT_RESET),
            State::SwitchOnDisabled | State::QuickStopActive => Some(controlword::SHUTDOWN),
            State::ReadyToSwitchOn => Some(controlword::SWITCH_ON),
            State::SwitchedOn => Some(controlword::ENABLE_OPERATION),
            State::OperationEnabled | State::NotReadyToSwitchOn | State::FaultReactionActive => {
                None
            }
        }
    }
}

/// A device-control command decoded from a controlword (CiA 402 table "device control
/// commands"); "enable operation" and "disable operation" differ only by bit 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Bits 2,1 = x,1,1,0 → shutdown.
    Shutdown,
    /// 0,1,1,1 → switch on / disable operation.
    SwitchOn,
    /// 1,1,1,1 → enable operation.
    EnableOperation,
    /// Bit 1 = 0 → disable voltage.
    DisableVoltage,
    /// Bits 2,1 = 0,1 → quick stop.
    QuickStop,
    /// Rising edge of bit 7.
    FaultReset,
    /// Nothing decodable / bit 7 held.
    None,
}

/// Decodes the command of `cw`, given the previous controlword (for the bit-7 edge).
pub fn decode_command(cw: u16, prev: u16) -> Command {
    if cw & 0x80 != 0 {
        return if prev & 0x80 == 0 {
            Command::FaultReset
        } else {
            Command::None
        };
    }
    if cw & 0x02 == 0 {
        Command::DisableVoltage
    } else if cw & 0x06 == 0x02 {
        Command::QuickStop
    } else if cw & 0x07 == 0x06 {
        Command::Shutdown
    } else if cw & 0x0F == 0x07 {
        Command::SwitchOn
    } else if cw & 0x0F == 0x0F {
        Command::EnableOperation
    } else {
        Command::None
    }
}

/// Drive-side state machine (used by the simulator). Transitions per CiA 402 figure "state
/// machine"; the quick-stop option is "decelerate, then Switch on disabled" once the caller
/// reports standstill via [`DriveStateMachine::quick_stop_done`].
#[derive(Clone, Debug)]
pub struct DriveStateMachine {
    state: State,
    prev_cw: u16,
}

impl Default for DriveStateMachine {
    fn default() -> Self {
        Self::new()
    }
}

impl DriveStateMachine {
    /// After power-up and self-test: Switch on disabled.
    pub fn new() -> Self {
        Self {
            state: State::SwitchOnDisabled,
            prev_cw: 0,
        }
    }
    /// Current state.
    pub fn state(&self) -> State {
        self.state
    }
    /// Applies a newly written controlword; returns the new state.
    pub fn on_controlword(&mut self, cw: u16) -> State {
        use State::*;
        let cmd = decode_command(cw, self.prev_cw);
        self.prev_cw = cw;
        self.state = match (self.state, cmd) {
            (Fault, Command::FaultReset) => SwitchOnDisabled,
            (Fault | FaultReactionActive | NotReadyToSwitchOn, _) => self.state,
            (_, Command::DisableVoltage) => SwitchOnDisabled,
            (QuickStopActive, _) => QuickStopActive,
            (OperationEnabled, Command::QuickStop) => QuickStopActive,
            (ReadyToSwitchOn | SwitchedOn, Command::QuickStop) => SwitchOnDisabled,
            (SwitchOnDisabled, Command::Shutdown) => ReadyToSwitchOn,
            (SwitchedOn | OperationEnabled, Command::Shutdown) => ReadyToSwitchOn,
            (ReadyToSwitchOn, Command::SwitchOn) => SwitchedOn,
            (ReadyToSwitchOn, Command::EnableOperation) => OperationEnabled,
            (SwitchedOn, Command::EnableOperation) => OperationEnabled,
            (OperationEnabled, Command::SwitchOn) => SwitchedOn,
            (s, _) => s,
        };
        self.state
    }
    /// A fault occurred: → Fault reaction active.
    pub fn fault(&mut self) {
        if self.state != State::Fault {
            self.state = State::FaultReactionActive;
        }
    }
    /// The fault reaction finished: → Fault.
    pub fn fault_reaction_done(&mut self) {
        if self.state == State::FaultReactionActive {
            self.state = State::Fault;
        }
    }
    /// The quick-stop ramp reached standstill: → Switch on disabled.
    pub fn quick_stop_done(&mut self) {
        if self.state == State::QuickStopActive {
            self.state = State::SwitchOnDisabled;
        }
    }
    /// The last controlword written.
    pub fn controlword(&self) -> u16 {
        self.prev_cw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enable_sequence_reaches_operation_enabled() {
        let mut d = DriveStateMachine::new();
        let mut steps = 0;
        while let Some(cw) = d.state().next_enable_command() {
            d.on_controlword(cw);
            steps += 1;
            assert!(steps < 5);
        }
        assert_eq!(d.state(), State::OperationEnabled);
        assert_eq!(steps, 3);
        // Statusword round trip for every state.
        for s in [
            State::NotReadyToSwitchOn,
            State::SwitchOnDisabled,
            State::ReadyToSwitchOn,
            State::SwitchedOn,
            State::OperationEnabled,
            State::QuickStopActive,
            State::FaultReactionActive,
            State::Fault,
        ] {
            assert_eq!(State::from_statusword(s.statusword_bits() | 0x0210), s);
        }
    }

    #[test]
    fn quick_stop_and_fault_reset() {
        let mut d = DriveStateMachine::new();
        for cw in [0x06, 0x07, 0x0F] {
            d.on_controlword(cw);
        }
        assert_eq!(
            d.on_controlword(controlword::QUICK_STOP),
            State::QuickStopActive
        );
        d.quick_stop_done();
        assert_eq!(d.state(), State::SwitchOnDisabled);
        d.fault();
        d.fault_reaction_done();
        assert_eq!(d.state(), State::Fault);
        // Enable is ignored in fault; only the rising edge of bit 7 resets.
        assert_eq!(d.on_controlword(0x0F), State::Fault);
        assert_eq!(d.on_controlword(0x80), State::SwitchOnDisabled);
        assert_eq!(decode_command(0x80, 0x80), Command::None);
    }
}
