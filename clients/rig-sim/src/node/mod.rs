//! One simulated maxon EPOS2 at frame level, held to maxon's documents rather than to what the
//! agent expects: an object dictionary with the EDS's access types, PDO mappability, ranges and
//! factory defaults ([`od`]); an SDO server that aborts as the EPOS2 does and logs what it
//! answered ([`sdo`]); PDOs configured through the CiA 301 mapping procedure and processed only
//! in NMT OPERATIONAL ([`pdo`]); NMT and heartbeats ([`nmt`]); the CiA 402 state machine with the
//! quick-stop ramp ([`drive`]); profile position mode with the set-point handshake ([`ppm`]);
//! interpolated position mode with PVT end-point records and the 64-entry FIFO ([`ipm`]); fault
//! injection ([`faults`]); and the [`Motor`] model.
//!
//! Velocities are the drive's rpm: it converts them to quad counts with its *own* encoder
//! setting 0x2210:01 (4 × pulses per turn), so a drive left at its factory 500 pulses moves the
//! real 1024-line encoder at the wrong scale, as a real one would. See [`Commissioning`].

pub mod drive;
pub mod faults;
pub mod ipm;
pub mod nmt;
pub mod od;
pub mod pdo;
pub mod ppm;
pub mod sdo;

use crate::motor::{Motor, MotorParams};
pub use faults::NodeFaults;
use redres_canopen::cia402::DriveStateMachine;
use redres_canopen::emcy::Emcy;
use redres_canopen::epos2::PvtRecord;
use redres_canopen::heartbeat::{Consumer, Producer};
use redres_canopen::nmt::NmtSlave;
use redres_canopen::sdo::SdoServer;
use redres_canopen::CanFrame;
pub use sdo::{SdoKind, SdoLogEntry};
use std::collections::{BTreeMap, VecDeque};
use std::time::Duration;
use tokio::time::Instant;

/// Default following error window, qc (EDS \[6065\] Max Following Error default 2000).
pub const DEFAULT_FOLLOWING_ERROR_WINDOW: u32 = 2000;

/// rpm → qc/ms for a drive whose encoder gives `counts_per_rev` quad counts per motor turn.
pub fn rpm_to_qc_per_ms(rpm: f64, counts_per_rev: f64) -> f64 {
    rpm * counts_per_rev / 60_000.0
}

/// The commissioned encoder settings of one drive (0x2210:01 and :02). A factory-fresh EPOS2
/// has 500 pulses per turn and sensor type 1 (EDS \[2210sub1\], \[2210sub2\] defaults); a drive
/// commissioned for the rig's 1024-line encoders (4096 qc per turn) has 1024. The values
/// survive NMT resets, as values stored in the drive's EEPROM do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Commissioning {
    /// 0x2210:01 Pulse Number Incremental Encoder 1 (lines per turn; 16..=2 500 000).
    pub pulses_per_turn: u32,
    /// 0x2210:02 Position Sensor Type (1 = incremental encoder 1 with index, 3 channels).
    pub sensor_type: u16,
}

impl Commissioning {
    /// The factory defaults (EDS): 500 pulses, sensor type 1.
    pub fn factory() -> Self {
        Self {
            pulses_per_turn: od::FACTORY_PULSES_PER_TURN,
            sensor_type: od::FACTORY_SENSOR_TYPE,
        }
    }
    /// Commissioned for the motor's encoder: pulses = quad counts per turn / 4, type 1.
    pub fn for_motor(p: &MotorParams) -> Self {
        Self {
            pulses_per_turn: (p.counts_per_rev / 4.0).round() as u32,
            sensor_type: 1,
        }
    }
}

/// The drive's internal state and object dictionary.
#[derive(Debug)]
pub struct DriveState {
    /// Node id.
    pub id: u8,
    /// NMT state machine.
    pub nmt: NmtSlave,
    /// CiA 402 state machine.
    pub cia: DriveStateMachine,
    /// The IPM FIFO (queued PVT records; the one being executed is not in it).
    pub buffer: VecDeque<PvtRecord>,
    /// The axis model.
    pub motor: Motor,
    /// Emergency codes raised so far (newest last).
    pub errors: Vec<u16>,
    /// Values of the plain (stored) objects, keyed by (index, sub); absent = factory default.
    values: BTreeMap<(u16, u8), i64>,
    /// Encoder settings kept across NMT resets.
    stored: Commissioning,
    pdo: pdo::Pdos,
    ipm: ipm::Ipm,
    ppm: ppm::Ppm,
    /// Demand (position qc, velocity qc/ms, acceleration qc/ms²).
    demand: (f64, f64, f64),
    error_register: u8,
    /// Controlword bit 4 as last written (the modes act on its rising edge).
    prev_bit4: bool,
    pending_emcy: Vec<Emcy>,
    hb_changed: bool,
    /// SDO accesses answered since the rig last drained them.
    sdo_log: Vec<SdoLogEntry>,
    /// Bus time of the frame being handled (for the SDO log).
    now: Option<Instant>,
    /// Largest |position actual − position demand| over the drive cycles of the current
    /// interpolation, qc: the ground truth of how well the drive tracked its PVT trajectory
    /// (the plan, on the drive's own clock).
    ipm_following_max: f64,
}

impl DriveState {
    fn new(id: u8, params: MotorParams, position: f64, stored: Commissioning) -> Self {
        let mut s = Self {
            id,
            nmt: NmtSlave::new(id),
            cia: DriveStateMachine::new(),
            buffer: VecDeque::new(),
            motor: Motor::new(params, position),
            errors: Vec::new(),
            values: BTreeMap::new(),
            stored,
            pdo: pdo::Pdos::defaults(id),
            ipm: ipm::Ipm::default(),
            ppm: ppm::Ppm::default(),
            demand: (position, 0.0, 0.0),
            error_register: 0,
            prev_bit4: false,
            pending_emcy: Vec::new(),
            hb_changed: true,
            sdo_log: Vec::new(),
            now: None,
            ipm_following_max: 0.0,
        };
        s.load_stored();
        s
    }

    fn load_stored(&mut self) {
        self.values
            .insert((0x2210, 1), self.stored.pulses_per_turn as i64);
        self.values
            .insert((0x2210, 2), self.stored.sensor_type as i64);
    }

    /// Commissions the drive: sets and stores 0x2210:01/:02 (as EPOS Studio does).
    pub fn commission(&mut self, c: Commissioning) {
        self.stored = c;
        self.load_stored();
    }

    /// The encoder setting in use (0x2210:01/:02 as currently written).
    pub fn commissioning(&self) -> Commissioning {
        Commissioning {
            pulses_per_turn: self.val(0x2210, 1) as u32,
            sensor_type: self.val(0x2210, 2) as u16,
        }
    }

    /// Value of a plain object: as written, else its factory default, else 0.
    fn val(&self, index: u16, sub: u8) -> i64 {
        self.values.get(&(index, sub)).copied().unwrap_or_else(|| {
            od::attr(index, sub)
                .ok()
                .and_then(|a| a.default)
                .unwrap_or(0)
        })
    }

    /// Quad counts per motor turn *as the drive computes them*: 4 × 0x2210:01.
    pub fn drive_counts_per_rev(&self) -> f64 {
        4.0 * self.val(0x2210, 1) as f64
    }

    /// rpm (or rpm/s) → qc/ms (or qc/ms per s) at the drive's own encoder setting.
    fn rpm(&self, rpm: f64) -> f64 {
        rpm_to_qc_per_ms(rpm, self.drive_counts_per_rev())
    }

    /// qc/ms → rpm at the drive's own encoder setting.
    fn to_rpm(&self, qc_per_ms: f64) -> f64 {
        qc_per_ms * 60_000.0 / self.drive_counts_per_rev()
    }

    /// True while interpolation is active (statusword bit 12 in IPM).
    pub fn ip_active(&self) -> bool {
        self.ipm.active
    }

    /// True in profile position mode with the set-point acknowledged (statusword bit 12 in
    /// PPM): a profile move was taken.
    pub fn setpoint_acknowledged(&self) -> bool {
        self.mode() == 1 && self.ppm.ack
    }

    /// The ground truth of the current (or last) interpolation's tracking: largest |actual −
    /// demand| over its drive cycles, qc.
    pub fn ipm_following_max(&self) -> f64 {
        self.ipm_following_max
    }

    /// Starts a new [`DriveState::ipm_following_max`].
    pub fn reset_ipm_following_max(&mut self) {
        self.ipm_following_max = 0.0;
    }

    /// The position demand value, qc.
    pub fn demand_position(&self) -> f64 {
        self.demand.0
    }

    /// SDO accesses answered and not yet drained (see [`crate::Rig::sdo_log`]).
    pub fn take_sdo_log(&mut self) -> Vec<SdoLogEntry> {
        std::mem::take(&mut self.sdo_log)
    }
}

/// One simulated EPOS2 node.
#[derive(Debug)]
pub struct Epos2Node {
    /// Drive state and object dictionary.
    pub drive: DriveState,
    sdo: SdoServer,
    producer: Producer,
    consumer: Consumer,
    /// Injected faults.
    pub faults: NodeFaults,
    booted: bool,
}

impl Epos2Node {
    /// A factory-fresh node with id `id` (1..=127) whose axis rests at `position` qc.
    pub fn new(id: u8, params: MotorParams, position: f64) -> Self {
        Self::with_commissioning(id, params, position, Commissioning::factory())
    }

    /// A node whose encoder settings are `c` (see [`Commissioning`]).
    pub fn with_commissioning(
        id: u8,
        params: MotorParams,
        position: f64,
        c: Commissioning,
    ) -> Self {
        Self {
            drive: DriveState::new(id, params, position, c),
            sdo: SdoServer::new(id, Duration::from_millis(500)),
            producer: Producer::new(Duration::ZERO),
            consumer: Consumer::new(),
            faults: NodeFaults::default(),
            booted: false,
        }
    }

    /// Node id.
    pub fn id(&self) -> u8 {
        self.drive.id
    }

    fn emit(&mut self, f: CanFrame, now: Instant, out: &mut Vec<CanFrame>) {
        if self.faults.blocks_tx(now) {
            return;
        }
        out.push(f);
    }

    /// Handles one received frame; appends responses to `out`.
    pub fn on_frame(&mut self, f: &CanFrame, now: Instant, out: &mut Vec<CanFrame>) {
        if self.faults.blocks_rx(now) {
            return;
        }
        if self.on_nmt(f) {
            return;
        }
        if redres_canopen::sync::is_sync(f) {
            self.on_sync(now, out);
            return;
        }
        if self.drive.nmt.sdo_allowed() {
            self.drive.now = Some(now);
            if let Some(r) = self.sdo.handle(f, &mut self.drive, now) {
                self.emit(r, now, out);
                return;
            }
        }
        if (0x701..=0x77F).contains(&f.id()) {
            let _ = self.consumer.on_frame(f, now);
            return;
        }
        self.on_rpdo(f);
    }

    /// Advances the drive by 1 ms at bus time `now`.
    pub fn tick(&mut self, now: Instant, out: &mut Vec<CanFrame>) {
        self.tick_nmt(now, out);
        if let Some(r) = self.sdo.poll(now) {
            self.emit(r, now, out);
        }
        self.drive.step_motion();
        self.tick_async_tpdos(now, out);
        // EMCY is produced in PRE-OPERATIONAL and OPERATIONAL, not in STOPPED (CiA 301
        // §7.3.2 "NMT state dependencies": EMCY is not allowed in Stopped).
        let emcys: Vec<Emcy> = std::mem::take(&mut self.drive.pending_emcy);
        if self.drive.nmt.state() != redres_canopen::nmt::NmtState::Stopped {
            for e in emcys {
                self.emit(e.to_frame(), now, out);
            }
        }
    }

    /// State for tests and the execution record: (CiA 402 state, actual qc, demand qc).
    pub fn snapshot(&self) -> (redres_canopen::cia402::State, f64, f64) {
        (
            self.drive.cia.state(),
            self.drive.motor.position(),
            self.drive.demand.0,
        )
    }

    /// Injects a drive fault with emergency `code` (e.g. 0x2310 overcurrent).
    pub fn inject_drive_fault(&mut self, code: u16) {
        self.drive.raise(code);
    }
}

/// Re-exported for tests: CiA 402 helpers.
pub use redres_canopen::cia402::State as DriveCiaState;
