//! The CiA 402 device control of the simulated EPOS2: the statusword, the controlword's state
//! transitions (via `redres_canopen::cia402::DriveStateMachine`), errors with their EMCY and
//! fault reaction, and the 1 ms motion step that dispatches to the operation modes.
//!
//! # Quick stop and fault reaction
//! The EPOS2 has no quick stop option code: 0x605A is not among the objects of maxon's EDS (see
//! `od.rs`), so its reaction is fixed. The sim takes the CiA 402 default reading (option code 2,
//! "slow down on quick stop ramp and transit into Switch On Disabled"): in Quick Stop Active the
//! demand decelerates with the quick stop deceleration 0x6085 (rpm/s, EDS default 10000, read
//! with the drive's encoder setting), and only when the demand has stopped *and* the shaft is
//! still does the drive enter Switch On Disabled. The fault reaction 0x605E has EDS default 2,
//! CiA 402 "slow down on quick stop ramp": the same ramp, then Fault.
//!
//! # Statusword (CiA 402 §10.3.2; AN-IPM p.10)
//! Bits 0..6 the state; bit 4 voltage enabled; bit 5 quick stop (0 while Quick Stop Active);
//! bit 8 "offset current measured", set from power-up (EPOS2 Firmware Specification Table 3-4,
//! as cited by the open-source `BURC-Agrobot/epos2-emulator`); bit 9 remote; bit 10 target
//! reached; bit 12 the mode's bit (PPM set-point acknowledge, IPM ip mode active); bit 13 the
//! following error flag while the fault is a following error.

use super::DriveState;
use redres_canopen::cia402::{controlword as cw, statusword as sw, State};
use redres_canopen::emcy::Emcy;
use redres_canopen::epos2::{emcy as ecode, ipm_status, mode};

/// Statusword bit 8, "offset current measured" (EPOS2 specific).
const OFFSET_CURRENT_MEASURED: u16 = 1 << 8;

impl DriveState {
    /// The operation mode in force (0x6060 as written; EDS default 1).
    pub(super) fn mode(&self) -> i8 {
        self.val(0x6060, 0) as i8
    }

    /// The statusword (0x6041).
    pub fn statusword(&self) -> u16 {
        let st = self.cia.state();
        let mut w = st.statusword_bits() | sw::REMOTE | OFFSET_CURRENT_MEASURED;
        if st != State::NotReadyToSwitchOn {
            w |= sw::VOLTAGE_ENABLED;
        }
        if st != State::QuickStopActive {
            w |= sw::QUICK_STOP;
        }
        if st == State::OperationEnabled {
            match self.mode() {
                mode::INTERPOLATED_POSITION => {
                    if self.ipm.active {
                        w |= sw::BIT12_MODE;
                    }
                    if self.ipm_target_reached() {
                        w |= sw::TARGET_REACHED;
                    }
                }
                mode::PROFILE_POSITION => {
                    if self.ppm.ack {
                        w |= sw::BIT12_MODE;
                    }
                    if self.ppm_target_reached() {
                        w |= sw::TARGET_REACHED;
                    }
                }
                _ => {}
            }
        }
        if st == State::QuickStopActive && self.demand.1 == 0.0 {
            // CiA 402: in Quick Stop Active, bit 10 says the ramp has brought the axis to rest.
            w |= sw::TARGET_REACHED;
        }
        if self.errors.last() == Some(&ecode::FOLLOWING_ERROR)
            && matches!(st, State::Fault | State::FaultReactionActive)
        {
            w |= sw::FOLLOWING_ERROR;
        }
        w
    }

    /// The position window check shared by the modes' target reached bit: with 0x6067 at its
    /// default 0xFFFFFFFF the window is off (CiA 402) and reaching the demand suffices;
    /// otherwise the actual position must stay within ±0x6067 of `target` for 0x6068 ms.
    pub(super) fn in_position_window(&self, target: f64) -> bool {
        self.window_inside(target)
            && (self.val(0x6067, 0) == 0xFFFF_FFFF
                || self.ppm.in_window_ms >= self.val(0x6068, 0) as u32)
    }

    fn window_inside(&self, target: f64) -> bool {
        let win = self.val(0x6067, 0);
        win == 0xFFFF_FFFF || (self.motor.position() - target).abs() <= win as f64
    }

    /// Raises an error: EMCY, error register, fault reaction.
    pub fn raise(&mut self, code: u16) {
        self.errors.push(code);
        // Error register bit 0 generic, bit 4 communication for 0x81xx (CiA 301 §7.5.2.2).
        self.error_register |= 0x01 | if code >> 8 == 0x81 { 0x10 } else { 0 };
        self.pending_emcy.push(Emcy {
            node: self.id,
            code,
            register: self.error_register,
            vendor: [0; 5],
        });
        self.ipm.stop();
        self.ppm.clear();
        self.cia.fault();
    }

    pub(super) fn set_controlword(&mut self, c: u16) {
        let before = self.cia.state();
        let after = self.cia.on_controlword(c);
        if before == State::Fault && after != State::Fault {
            // Fault reset clears the error register and the IPM error bits.
            self.ipm.sticky &= !(ipm_status::UNDERFLOW_ERROR | ipm_status::OVERFLOW_ERROR);
            self.error_register = 0;
            self.pending_emcy.push(Emcy {
                node: self.id,
                code: 0,
                register: 0,
                vendor: [0; 5],
            });
        }
        if after != State::OperationEnabled {
            self.ipm.stop();
            if after != State::QuickStopActive {
                self.ppm.clear();
            }
        }
        if before != State::OperationEnabled && after == State::OperationEnabled {
            // Take over the actual position without a jump.
            self.demand = (self.motor.position(), 0.0, 0.0);
            self.ppm.clear();
        }
        if after == State::OperationEnabled {
            match self.mode() {
                mode::INTERPOLATED_POSITION => self.ipm_controlword(c),
                mode::PROFILE_POSITION => self.ppm_controlword(c),
                _ => {}
            }
        }
        self.prev_bit4 = c & cw::BIT4_MODE != 0;
    }

    /// 0x6060 was written: the new mode starts idle, and a bit 4 already set is not an edge.
    pub(super) fn mode_changed(&mut self) {
        self.ppm.clear();
        self.prev_bit4 = self.cia.controlword() & cw::BIT4_MODE != 0;
    }

    /// One 1 ms drive cycle of the motion: the active mode's trajectory, the position loop,
    /// the following error supervision, and the quick stop / fault reaction ramps.
    pub(super) fn step_motion(&mut self) {
        let state = self.cia.state();
        match state {
            State::OperationEnabled => {
                match self.mode() {
                    mode::INTERPOLATED_POSITION if self.ipm.active => self.step_ipm(),
                    mode::PROFILE_POSITION if self.ppm.moving() => self.step_ppm(),
                    _ => {
                        self.demand.1 = 0.0;
                        self.demand.2 = 0.0;
                    }
                }
                if self.cia.state() == State::OperationEnabled {
                    let dm = self.demand;
                    self.motor.step_1ms(Some(dm));
                    let inside = self.window_inside(self.ppm_target_or_demand());
                    self.ppm.track_window(inside);
                    let fe = (self.motor.position() - self.demand.0).abs();
                    if self.ipm.active {
                        self.ipm_following_max = self.ipm_following_max.max(fe);
                    }
                    if fe > self.val(0x6065, 0) as f64 {
                        self.raise(ecode::FOLLOWING_ERROR);
                    }
                } else {
                    self.motor.step_1ms(None);
                }
            }
            State::QuickStopActive | State::FaultReactionActive => {
                let dec = self.rpm(self.val(0x6085, 0) as f64) / 1000.0;
                let v = self.demand.1;
                let nv = if v.abs() <= dec {
                    0.0
                } else {
                    v - dec * v.signum()
                };
                self.demand = (self.demand.0 + 0.5 * (v + nv), nv, nv - v);
                let dm = self.demand;
                self.motor.step_1ms(Some(dm));
                let still = nv == 0.0 && self.motor.velocity().abs() < 0.05;
                if still {
                    if state == State::QuickStopActive {
                        self.cia.quick_stop_done();
                    } else {
                        self.cia.fault_reaction_done();
                    }
                }
                if state == State::FaultReactionActive
                    && (self.motor.position() - self.demand.0).abs()
                        > 4.0 * self.val(0x6065, 0) as f64
                {
                    // Cannot hold (e.g. a brake-like load): give up, disable.
                    self.cia.fault_reaction_done();
                }
            }
            _ => self.motor.step_1ms(None),
        }
    }
}
