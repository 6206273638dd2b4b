//! A simple motor and position-loop model of one EPOS2 axis: rigid inertia at the motor shaft,
//! Coulomb + viscous friction, a PD position loop with velocity and acceleration
//! feed-forward producing a current command limited to the drive's peak current, integrated at
//! 10 kHz inside each 1 ms drive cycle. Units: positions in quad counts (qc), velocities in
//! qc/ms, accelerations in qc/ms², current in A.

use std::f64::consts::TAU;

/// Physical and controller parameters of one axis.
#[derive(Clone, Debug)]
pub struct MotorParams {
    /// Quad counts per motor revolution.
    pub counts_per_rev: f64,
    /// Inertia at the motor shaft (rotor + reflected load), kg·m².
    pub inertia: f64,
    /// Torque constant, N·m/A.
    pub torque_constant: f64,
    /// Drive current limit, A.
    pub current_limit: f64,
    /// Coulomb friction torque, N·m.
    pub coulomb: f64,
    /// Viscous friction, N·m/(rad/s).
    pub viscous: f64,
    /// Position-loop bandwidth, Hz (PD gains derive from it).
    pub bandwidth_hz: f64,
    /// Damping ratio of the position loop.
    pub damping: f64,
    /// Whether the loop feeds the demand's velocity and acceleration forward. Without them the
    /// loop (a PD on position) low-passes the demand: the PVT records' whole-rpm velocities and
    /// whole-qc positions make the demand's velocity swing by ±1 motor rpm within each 5 ms
    /// segment (≈ 40 rad/s² at the motor), which a mechanism's currents would otherwise show.
    pub feedforward: bool,
}

impl Default for MotorParams {
    fn default() -> Self {
        // EC 60 flat-like motor (model/docs/PARAMETERS.md: kt 0.0534 N·m/A, rotor 1e-4 kg·m²) with an
        // equal reflected load, 4096 qc/rev encoder, EPOS2 50/5 10 A peak.
        Self {
            counts_per_rev: 4096.0,
            inertia: 2.0e-4,
            torque_constant: 0.0534,
            current_limit: 10.0,
            coulomb: 0.01,
            viscous: 1.0e-5,
            bandwidth_hz: 30.0,
            damping: 0.9,
            feedforward: true,
        }
    }
}

/// The axis state and its controller.
#[derive(Clone, Debug)]
pub struct Motor {
    /// Parameters.
    pub p: MotorParams,
    /// Shaft angle, rad.
    angle: f64,
    /// Shaft speed, rad/s.
    speed: f64,
    /// Last current, A.
    current: f64,
    /// External load torque, N·m (fault injection: a brake).
    pub load_torque: f64,
    /// Mean shaft acceleration over the last millisecond, rad/s².
    accel: f64,
    /// The current the drive reports instead of this motor's own (A): the mechanism's, where a
    /// [`crate::mechanism::Mechanism`] drives the rig's currents.
    pub reported_current: Option<f64>,
}

impl Motor {
    /// An axis at rest at `position` qc.
    pub fn new(p: MotorParams, position: f64) -> Self {
        let angle = position * TAU / p.counts_per_rev;
        Self {
            p,
            angle,
            speed: 0.0,
            current: 0.0,
            load_torque: 0.0,
            accel: 0.0,
            reported_current: None,
        }
    }
    fn qc_per_rad(&self) -> f64 {
        self.p.counts_per_rev / TAU
    }
    /// Actual position, qc.
    pub fn position(&self) -> f64 {
        self.angle * self.qc_per_rad()
    }
    /// Actual velocity, qc/ms.
    pub fn velocity(&self) -> f64 {
        self.speed * self.qc_per_rad() / 1000.0
    }
    /// Actual velocity, rpm.
    pub fn rpm(&self) -> f64 {
        self.speed * 60.0 / TAU
    }
    /// The drive's current actual (A): the mechanism's where one is set, else this motor's own.
    pub fn current(&self) -> f64 {
        self.reported_current.unwrap_or(self.current)
    }
    /// Shaft angle (rad), speed (rad/s) and mean acceleration over the last millisecond
    /// (rad/s²).
    pub fn shaft(&self) -> (f64, f64, f64) {
        (self.angle, self.speed, self.accel)
    }

    /// Advances 1 ms. `demand` = Some((position qc, velocity qc/ms, acceleration qc/ms²)) for
    /// the *end* of this millisecond, with the power stage enabled; inside the millisecond the
    /// reference is the demand's Taylor expansion backwards in time (the drive's fine
    /// interpolation between position-loop samples). `None` when disabled (the shaft coasts).
    pub fn step_1ms(&mut self, demand: Option<(f64, f64, f64)>) {
        const N: usize = 10;
        let dt = 1e-3 / N as f64;
        let k = self.qc_per_rad();
        let wn = TAU * self.p.bandwidth_hz;
        let j = self.p.inertia;
        let kt = self.p.torque_constant;
        let kp = j * wn * wn / kt;
        let kd = 2.0 * self.p.damping * wn * j / kt;
        let speed0 = self.speed;
        for step in 0..N {
            let i = match demand {
                Some((pe, ve, ae)) => {
                    // Time before the end of the millisecond, ms.
                    let back = 1.0 - (step + 1) as f64 / N as f64;
                    let (pd, vd, ad) =
                        (pe - ve * back + 0.5 * ae * back * back, ve - ae * back, ae);
                    let (pd, vd, ad) = (pd / k, vd * 1000.0 / k, ad * 1e6 / k);
                    let (vd, ad) = if self.p.feedforward {
                        (vd, ad)
                    } else {
                        (0.0, 0.0)
                    };
                    let ff = (j * ad
                        + self.p.viscous * vd
                        + self.p.coulomb * vd.signum() * f64::from(vd.abs() > 1e-6))
                        / kt;
                    (kp * (pd - self.angle) + kd * (vd - self.speed) + ff)
                        .clamp(-self.p.current_limit, self.p.current_limit)
                }
                None => 0.0,
            };
            self.current = i;
            let fric = self.p.viscous * self.speed
                + if self.speed.abs() > 1e-6 {
                    self.p.coulomb * self.speed.signum()
                } else {
                    0.0
                };
            let load = self.load_torque * if self.speed >= 0.0 { 1.0 } else { -1.0 };
            let acc = (kt * i - fric - load) / j;
            let holding = (kt * i).abs() <= self.p.coulomb + self.load_torque;
            let new_speed = self.speed + acc * dt;
            // Friction and a brake-like load stop the shaft; they never reverse it.
            if holding && (self.speed == 0.0 || new_speed.signum() != self.speed.signum()) {
                self.speed = 0.0;
            } else {
                self.speed = new_speed;
            }
            self.angle += self.speed * dt;
        }
        self.accel = (self.speed - speed0) / 1e-3;
    }
}
