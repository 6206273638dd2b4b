//! Agent configuration (TOML): the service, the rig id, the CAN transport, and for each of the
//! six drives its node id, the input it drives, its encoder, gear, screw lead and the rig's own
//! limits. Units: SI joint units (rad, m, rad/s, m/s, rad/s², m/s², A), counts in quad counts
//! per motor revolution, times in ms.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which CAN transport the agent uses.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TransportConfig {
    /// SocketCAN interface on the lab PC.
    Socketcan {
        /// Interface name, e.g. `can0`.
        interface: String,
    },
    /// cannelloni over TCP (a gateway, or `redres-rig-sim`).
    Cannelloni {
        /// `host:port`.
        address: String,
    },
    /// The simulated rig, in-process (`--dry-run` forces this).
    Sim,
}

/// The six inputs of the 3PRRR: revolute θ1..θ3 and carriages ζ1..ζ3.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// θ1 (rad).
    Theta1,
    /// θ2 (rad).
    Theta2,
    /// θ3 (rad).
    Theta3,
    /// ζ1 (m).
    Zeta1,
    /// ζ2 (m).
    Zeta2,
    /// ζ3 (m).
    Zeta3,
}

impl Input {
    /// All six, in plan column order of `torque`/`current` (θ1..θ3, ζ1..ζ3).
    pub const ALL: [Input; 6] = [
        Input::Theta1,
        Input::Theta2,
        Input::Theta3,
        Input::Zeta1,
        Input::Zeta2,
        Input::Zeta3,
    ];
    /// True for the carriages (prismatic, metres).
    pub fn is_prismatic(self) -> bool {
        matches!(self, Input::Zeta1 | Input::Zeta2 | Input::Zeta3)
    }
    /// Chain index 0..=2.
    pub fn chain(self) -> usize {
        match self {
            Input::Theta1 | Input::Zeta1 => 0,
            Input::Theta2 | Input::Zeta2 => 1,
            Input::Theta3 | Input::Zeta3 => 2,
        }
    }
    /// Column in a six-column per-input array (θ1..θ3, ζ1..ζ3).
    pub fn column(self) -> usize {
        self.chain() + if self.is_prismatic() { 3 } else { 0 }
    }
    /// Name as in the config (`theta1` ...).
    pub fn name(self) -> &'static str {
        match self {
            Input::Theta1 => "theta1",
            Input::Theta2 => "theta2",
            Input::Theta3 => "theta3",
            Input::Zeta1 => "zeta1",
            Input::Zeta2 => "zeta2",
            Input::Zeta3 => "zeta3",
        }
    }
}

/// One drive (axis).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisConfig {
    /// The input this drive moves.
    pub input: Input,
    /// CANopen node id (1..=127).
    pub node: u8,
    /// Quad counts per motor revolution (4 × encoder lines).
    pub counts_per_rev: f64,
    /// Gear ratio N (motor turns per output turn / per screw turn).
    pub gear_ratio: f64,
    /// Screw lead K, m per screw revolution (carriages only).
    #[serde(default)]
    pub screw_lead: Option<f64>,
    /// Motor position (qc) at input value 0.
    #[serde(default)]
    pub offset_counts: i64,
    /// Lowest allowed input position (rad or m).
    pub position_min: f64,
    /// Highest allowed input position (rad or m).
    pub position_max: f64,
    /// Largest |velocity| (rad/s or m/s).
    pub velocity_max: f64,
    /// Largest |acceleration| (rad/s² or m/s²).
    pub acceleration_max: f64,
    /// Largest |predicted motor current| of the plan (A).
    pub current_max: f64,
    /// Largest motor speed (rpm).
    #[serde(default = "default_rpm_max")]
    pub motor_rpm_max: f64,
    /// Position sensor type the drive must report in 0x2210:02 (EPOS2 Firmware Specification,
    /// "Sensor Configuration": 1 = incremental encoder with index (3 channels), 2 = without
    /// index (2 channels), 3 = Hall sensors only). The pulses per turn the drive must report in
    /// 0x2210:01 are `counts_per_rev / 4` (quadrature).
    #[serde(default = "default_sensor_type")]
    pub position_sensor_type: u16,
    /// |velocity| at or below which the plan's first and last samples count as at rest (rad/s
    /// or m/s). Default: the speed of 0.5 motor rpm, the largest the PVT record's whole-rpm
    /// velocity field rounds to 0.
    #[serde(default)]
    pub rest_velocity_tolerance: Option<f64>,
    /// |acceleration| at or below which the first and last samples count as at rest (rad/s² or
    /// m/s²). Default: 100 motor rpm/s, the rate that builds up no more than 0.5 rpm (a PVT
    /// velocity of 0) within one 5 ms segment.
    #[serde(default)]
    pub rest_acceleration_tolerance: Option<f64>,
    /// Tracking figure of merit reported in the record, qc: the agent's tracking report names
    /// axes beyond it (the run is not failed for it; the drive's following-error window
    /// 0x6065 is the hard limit). Default 6 qc on θ, 100 qc on ζ.
    #[serde(default)]
    pub tracking_tolerance_counts: Option<f64>,
}

fn default_rpm_max() -> f64 {
    5000.0
}

fn default_sensor_type() -> u16 {
    1
}

impl AxisConfig {
    /// Encoder pulses per motor turn the drive must hold in 0x2210:01 (`counts_per_rev / 4`);
    /// `None` if `counts_per_rev` is not 4 × a whole number (rejected by validation).
    pub fn encoder_pulses(&self) -> Option<u32> {
        let p = self.counts_per_rev / 4.0;
        ((1.0..=u32::MAX as f64).contains(&p) && p.fract() == 0.0).then_some(p as u32)
    }

    /// (velocity, acceleration) tolerances of the at-rest check, input units (see the fields).
    pub fn rest_tolerances(&self) -> (f64, f64) {
        // Motor rpm → input units per second.
        let per_rpm = 1.0 / (crate::motion::turns_per_unit(self) * 60.0);
        (
            self.rest_velocity_tolerance.unwrap_or(0.5 * per_rpm),
            self.rest_acceleration_tolerance.unwrap_or(100.0 * per_rpm),
        )
    }

    /// Tracking figure of merit, qc (see the field).
    pub fn tracking_tolerance(&self) -> f64 {
        self.tracking_tolerance_counts
            .unwrap_or(if self.input.is_prismatic() {
                100.0
            } else {
                6.0
            })
    }
}

/// Bus timing and safety parameters.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Timing {
    /// SYNC period, ms (TPDOs with position/current are sampled at each SYNC).
    pub sync_period_ms: u64,
    /// Drive heartbeat period (0x1017), ms.
    pub heartbeat_period_ms: u16,
    /// The agent declares a drive lost after this much silence, ms.
    pub heartbeat_timeout_ms: u64,
    /// Node id the agent uses for its own heartbeat (drives consume it via 0x1016).
    pub master_node_id: u8,
    /// Agent heartbeat period, ms.
    pub master_heartbeat_ms: u64,
    /// Drives fault if the agent's heartbeat is missing this long, ms.
    pub master_heartbeat_timeout_ms: u16,
    /// PVT records queued in each drive before the start, 8..=60 (the FIFO holds 64).
    pub prefill: usize,
    /// COB-ID of the group RPDO carrying the controlword to all six drives.
    pub group_cob_id: u16,
    /// A drive that misses this many consecutive TPDOs is treated as lost.
    pub max_missed_tpdos: u32,
    /// Following error window written to 0x6065, qc.
    pub following_error_window: u32,
    /// Quick-stop deceleration written to 0x6085, rpm/s. 20 000 by default: a ramp the drives
    /// can follow (4 000 rpm in 0.2 s); with 50 000 the simulated ζ3 carriage lagged its ramp
    /// into a following error during the stop, i.e. it no longer stopped on the ramp.
    pub quick_stop_deceleration: u32,
    /// Pre-positioning profile velocity (0x6081), rpm.
    pub preposition_velocity: u32,
    /// Pre-positioning acceleration/deceleration (0x6083/0x6084), rpm/s.
    pub preposition_acceleration: u32,
    /// Give up pre-positioning after this long, ms.
    pub preposition_timeout_ms: u64,
    /// Pre-positioning is done when every axis is this close to its target, qc.
    pub preposition_tolerance: f64,
    /// Value written to the interpolation sub-mode selection 0x60C0 to select PVT (cubic)
    /// interpolation. −1 by default; no source read here states the EPOS2's value (other
    /// vendors use −1 or −2), so confirm it at commissioning and set it here. Must be negative
    /// (CiA 402 manufacturer-specific sub-modes; 0 is linear interpolation). A drive that
    /// rejects the value aborts the SDO write and the agent stops before any motion.
    pub pvt_submode: i16,
    /// A drive counts as still when |velocity actual 0x606C| is at most this, rpm, on two
    /// samples latched at least two drive cycles apart whose positions agree with it. 20 rpm:
    /// above the velocity quantum of a 4096 qc/rev encoder read over 1 ms (14.6 rpm).
    pub stop_velocity_rpm: f64,
    /// At configure, a drive farther than this from where the agent last left it (its last
    /// measured position, in the spool's rig state) is refused until an operator runs
    /// `redres-agent reset-faults --node N`, qc. 50 qc by default: 4.4° of motor shaft
    /// (4096 qc/rev), far above a drive holding still (±1 qc) and far below a hand-moved axis.
    #[serde(default = "default_restart_tolerance")]
    pub restart_position_tolerance: f64,
}

fn default_restart_tolerance() -> f64 {
    50.0
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            sync_period_ms: 5,
            heartbeat_period_ms: 10,
            heartbeat_timeout_ms: 35,
            master_node_id: 127,
            master_heartbeat_ms: 10,
            master_heartbeat_timeout_ms: 100,
            prefill: 32,
            group_cob_id: 0x37F,
            max_missed_tpdos: 2,
            following_error_window: 2000,
            quick_stop_deceleration: 20_000,
            preposition_velocity: 2000,
            preposition_acceleration: 20_000,
            preposition_timeout_ms: 20_000,
            preposition_tolerance: 20.0,
            pvt_submode: redres_canopen::epos2::mode::SUBMODE_PVT,
            stop_velocity_rpm: 20.0,
            restart_position_tolerance: default_restart_tolerance(),
        }
    }
}

/// The whole agent configuration.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    /// Base URL of the redres service, e.g. `http://lab-server:8080`.
    pub service_url: String,
    /// Bearer token with the `agent` role.
    pub token: String,
    /// Rig id used for leases and approvals.
    pub rig: String,
    /// Poll interval when no job is available, ms.
    #[serde(default = "default_poll")]
    pub poll_interval_ms: u64,
    /// Directory where records wait until the service accepts them (optional).
    #[serde(default)]
    pub spool_dir: Option<String>,
    /// PEM bundle of CA certificates trusted for the service on top of the system roots (the
    /// lab CA), e.g. `/etc/redres/lab-ca.crt`. The server is always verified.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ca_file: Option<String>,
    /// Client certificate chain (PEM) for mutual TLS, with `client_key`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub client_cert: Option<String>,
    /// Private key (PEM) of `client_cert`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub client_key: Option<String>,
    /// Allow `http://` to a host that is not loopback. The bearer token then crosses the network
    /// in clear; the agent logs a warning at every start.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub allow_insecure_http: bool,
    /// CAN transport.
    pub transport: TransportConfig,
    /// Timing and safety.
    #[serde(default)]
    pub timing: Timing,
    /// The six drives.
    pub axes: Vec<AxisConfig>,
}

/// The worst case after the agent dies mid-motion ([`AgentConfig::crash_bound`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CrashBound {
    /// The queued PVT records' duration, `(prefill + 1) × sync_period_ms`, s.
    pub buffer_s: f64,
    /// The drives' consumer heartbeat time 0x1016:01, s.
    pub consumer_s: f64,
    /// Detection: min(buffer, consumer) + one drive cycle, s.
    pub detect_s: f64,
    /// Per axis.
    pub axes: Vec<AxisBound>,
}

/// One axis of a [`CrashBound`].
#[derive(Clone, Debug, PartialEq)]
pub struct AxisBound {
    /// The axis.
    pub input: Input,
    /// Its largest allowed speed, rad/s or m/s.
    pub velocity: f64,
    /// The quick-stop ramp from that speed, s.
    pub ramp_s: f64,
    /// Travel bound, rad or m.
    pub travel: f64,
    /// The same in motor qc.
    pub travel_counts: f64,
}

impl CrashBound {
    /// The stop time bound: detection plus the longest ramp, s.
    pub fn stop_s(&self) -> f64 {
        self.detect_s + self.axes.iter().map(|a| a.ramp_s).fold(0.0, f64::max)
    }
}

impl std::fmt::Display for CrashBound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "if this agent dies mid-motion the drives stop on their own within {:.0} ms: IPM \
             buffer of {:.0} ms (prefill) or consumer heartbeat of {:.0} ms (0x1016), whichever is \
             first, + 1 ms + the quick-stop ramp (≤ {:.0} ms); travel after the crash ≤",
            self.stop_s() * 1e3,
            self.buffer_s * 1e3,
            self.consumer_s * 1e3,
            self.axes.iter().map(|a| a.ramp_s).fold(0.0, f64::max) * 1e3,
        )?;
        for (i, a) in self.axes.iter().enumerate() {
            let (v, unit) = if a.input.is_prismatic() {
                (a.travel * 1e3, "mm")
            } else {
                (a.travel.to_degrees(), "°")
            };
            write!(
                f,
                "{} {} {v:.1} {unit} ({:.0} qc)",
                if i == 0 { "" } else { "," },
                a.input.name(),
                a.travel_counts
            )?;
        }
        Ok(())
    }
}

/// Whether `host` (as in a URL) names this machine: `localhost`, 127.0.0.0/8 or ::1.
pub fn is_loopback_host(host: &url::Host<&str>) -> bool {
    match host {
        url::Host::Domain(d) => d.eq_ignore_ascii_case("localhost"),
        url::Host::Ipv4(a) => a.is_loopback(),
        url::Host::Ipv6(a) => a.is_loopback(),
    }
}

impl AgentConfig {
    /// Checks `service_url` and the TLS settings: an `http` or `https` URL with a host; plain
    /// `http` only to a loopback host unless `allow_insecure_http`; `client_cert` and
    /// `client_key` together. Returns whether the connection will be plain HTTP off loopback
    /// (allowed by `allow_insecure_http`), which the caller warns about.
    pub fn validate_service(&self) -> Result<bool> {
        let bad = |m: String| Err(Error::Config(m));
        let url = match url::Url::parse(&self.service_url) {
            Ok(u) => u,
            Err(e) => return bad(format!("service_url: {:?}: {e}", self.service_url)),
        };
        let Some(host) = url.host() else {
            return bad(format!("service_url: {:?}: no host", self.service_url));
        };
        let insecure = match url.scheme() {
            "https" => false,
            "http" if is_loopback_host(&host) => false,
            "http" if self.allow_insecure_http => true,
            "http" => {
                return bad(format!(
                    "service_url: {:?}: plain http to {host}, which is not loopback: the agent's \
                     token would cross the network in clear. Use https:// (with ca_file for a lab \
                     CA), or set allow_insecure_http = true",
                    self.service_url
                ))
            }
            other => {
                return bad(format!(
                    "service_url: {:?}: scheme {other:?}, expected http or https",
                    self.service_url
                ))
            }
        };
        if self.client_cert.is_some() != self.client_key.is_some() {
            return bad("client_cert and client_key: give both or neither".into());
        }
        Ok(insecure)
    }
}

fn default_poll() -> u64 {
    1000
}

impl AgentConfig {
    /// Reads and validates a TOML file.
    pub fn load(path: &Path) -> Result<Self> {
        let s = std::fs::read_to_string(path)
            .map_err(|e| Error::Config(format!("{}: {e}", path.display())))?;
        Self::from_toml(&s).map_err(|e| Error::Config(format!("{}: {e}", path.display())))
    }

    /// Parses and validates TOML text.
    pub fn from_toml(s: &str) -> Result<Self> {
        let c: Self = toml::from_str(s).map_err(|e| Error::Config(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }

    /// Checks the six axes: each input once, distinct node ids in 1..=126, positive scales,
    /// a screw lead exactly for the carriages, sane limits.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(m));
        self.validate_service()?;
        if self.axes.len() != 6 {
            return bad(format!("need 6 axes, have {}", self.axes.len()));
        }
        for inp in Input::ALL {
            if self.axes.iter().filter(|a| a.input == inp).count() != 1 {
                return bad(format!(
                    "input {} must be driven by exactly one axis",
                    inp.name()
                ));
            }
        }
        let mut ids: Vec<u8> = self.axes.iter().map(|a| a.node).collect();
        ids.sort();
        ids.dedup();
        if ids.len() != 6
            || ids
                .iter()
                .any(|&n| n == 0 || n > 126 || n == self.timing.master_node_id)
        {
            return bad("node ids must be distinct, 1..=126, and not the agent's".into());
        }
        for a in &self.axes {
            let name = a.input.name();
            if !(a.counts_per_rev > 0.0 && a.gear_ratio > 0.0) {
                return bad(format!("{name}: counts_per_rev and gear_ratio must be > 0"));
            }
            if a.encoder_pulses().is_none() {
                return bad(format!(
                    "{name}: counts_per_rev = {} is not 4 × a whole number of encoder pulses \
                     (quadrature counts of an incremental encoder, 0x2210:01)",
                    a.counts_per_rev
                ));
            }
            for (field, v) in [
                ("rest_velocity_tolerance", a.rest_velocity_tolerance),
                ("rest_acceleration_tolerance", a.rest_acceleration_tolerance),
                ("tracking_tolerance_counts", a.tracking_tolerance_counts),
            ] {
                if let Some(v) = v {
                    if !(v.is_finite() && v >= 0.0) {
                        return bad(format!("{name}.{field}: must be finite and >= 0, got {v}"));
                    }
                }
            }
            match (a.input.is_prismatic(), a.screw_lead) {
                (true, Some(k)) if k > 0.0 => {}
                (true, _) => return bad(format!("{name}: a carriage needs screw_lead > 0")),
                (false, Some(_)) => return bad(format!("{name}: screw_lead only for carriages")),
                (false, None) => {}
            }
            if !(a.position_min < a.position_max
                && a.velocity_max > 0.0
                && a.acceleration_max > 0.0
                && a.current_max > 0.0
                && a.motor_rpm_max > 0.0)
            {
                return bad(format!("{name}: limits must be ordered and positive"));
            }
        }
        let t = &self.timing;
        if t.prefill < 8 || t.prefill > 60 || t.sync_period_ms == 0 {
            return bad(format!(
                "timing: prefill must be 8..=60 (the underflow warning level 0x20C4:02 is set \
                 {} below it) and sync_period_ms > 0; got prefill = {}, sync_period_ms = {}",
                crate::engine::BUFFER_WARNING_SLACK,
                t.prefill,
                t.sync_period_ms
            ));
        }
        if !(t.stop_velocity_rpm.is_finite() && t.stop_velocity_rpm > 0.0) {
            return bad(format!(
                "timing.stop_velocity_rpm: must be > 0, got {}",
                t.stop_velocity_rpm
            ));
        }
        if t.master_heartbeat_ms == 0
            || t.master_heartbeat_timeout_ms == 0
            || (t.master_heartbeat_timeout_ms as u64) < 2 * t.master_heartbeat_ms
        {
            return bad(format!(
                "timing.master_heartbeat_timeout_ms: the drives' consumer time 0x1016:01 must be \
                 > 0 (0 disables it: a dead agent would not stop them) and at least twice \
                 master_heartbeat_ms = {}; got {}",
                t.master_heartbeat_ms, t.master_heartbeat_timeout_ms
            ));
        }
        if t.quick_stop_deceleration == 0 {
            return bad("timing.quick_stop_deceleration: must be > 0 rpm/s, got 0".into());
        }
        if !(t.restart_position_tolerance.is_finite() && t.restart_position_tolerance >= 0.0) {
            return bad(format!(
                "timing.restart_position_tolerance: must be finite and >= 0 qc, got {}",
                t.restart_position_tolerance
            ));
        }
        if t.pvt_submode >= 0 {
            return bad(format!(
                "timing.pvt_submode: must be a negative (manufacturer-specific) 0x60C0 value for \
                 PVT interpolation, got {} (0 is linear interpolation)",
                t.pvt_submode
            ));
        }
        Ok(())
    }

    /// How far the rig can move after the agent dies mid-motion, by design (README, "When
    /// the lab PC dies"). Each drive keeps following the PVT records it has queued, about
    /// `prefill` records, until its own supervision stops it: the IPM buffer runs dry after
    /// at most `(prefill + 1) × sync_period_ms` (EMCY 0xFF0C and fault reaction), or the consumer
    /// heartbeat 0x1016:01 times out after `master_heartbeat_timeout_ms` (EMCY 0x8130),
    /// whichever is first; one drive cycle (1 ms) to react; then the fault reaction ramps it
    /// down with the quick-stop deceleration 0x6085. At an axis's largest allowed speed v
    /// (the smaller of `velocity_max` and `motor_rpm_max`; a plan above either is refused):
    /// travel ≤ v·t_detect + v²/(2·a_qs).
    pub fn crash_bound(&self) -> CrashBound {
        let t = &self.timing;
        // The agent keeps at most `prefill + 1` records queued (the pre-fill plus the one of
        // the segment starting).
        let buffer_s = (t.prefill + 1) as f64 * t.sync_period_ms as f64 / 1000.0;
        let consumer_s = t.master_heartbeat_timeout_ms as f64 / 1000.0;
        let detect_s = buffer_s.min(consumer_s) + 0.001;
        let axes = self
            .axes
            .iter()
            .map(|a| {
                let tpu = crate::motion::turns_per_unit(a);
                let v = a.velocity_max.min(a.motor_rpm_max / 60.0 / tpu);
                let dec = t.quick_stop_deceleration as f64 / 60.0 / tpu;
                let ramp_s = v / dec;
                let travel = v * detect_s + v * v / (2.0 * dec);
                AxisBound {
                    input: a.input,
                    velocity: v,
                    ramp_s,
                    travel,
                    travel_counts: travel * tpu * a.counts_per_rev,
                }
            })
            .collect();
        CrashBound {
            buffer_s,
            consumer_s,
            detect_s,
            axes,
        }
    }

    /// The axis of `input`.
    pub fn axis(&self, input: Input) -> &AxisConfig {
        // validate() guarantees exactly one.
        self.axes
            .iter()
            .find(|a| a.input == input)
            .unwrap_or(&self.axes[0])
    }

    /// The prototype rig (model/docs/PARAMETERS.md: N = 3.5, K = 10 mm, 4096 qc/rev assumed, 5 A
    /// continuous / 10 A peak, ζ within ±0.25 m) on the simulated transport, nodes 1..=6 =
    /// θ1, θ2, θ3, ζ1, ζ2, ζ3.
    pub fn example() -> Self {
        let axes = Input::ALL
            .iter()
            .enumerate()
            .map(|(i, &input)| {
                let p = input.is_prismatic();
                AxisConfig {
                    input,
                    node: i as u8 + 1,
                    counts_per_rev: 4096.0,
                    gear_ratio: 3.5,
                    screw_lead: p.then_some(0.01),
                    offset_counts: 0,
                    // θ: two output turns either way (the prototype's revolute range is not
                    // documented; replace with the rig's cable/stop limits).
                    position_min: if p {
                        -0.25
                    } else {
                        -2.0 * std::f64::consts::TAU
                    },
                    position_max: if p { 0.25 } else { 2.0 * std::f64::consts::TAU },
                    velocity_max: if p { 0.5 } else { 6.0 },
                    acceleration_max: if p { 5.0 } else { 60.0 },
                    current_max: 10.0,
                    motor_rpm_max: 6000.0,
                    position_sensor_type: default_sensor_type(),
                    rest_velocity_tolerance: None,
                    rest_acceleration_tolerance: None,
                    tracking_tolerance_counts: None,
                }
            })
            .collect();
        Self {
            service_url: "http://127.0.0.1:8080".into(),
            token: "agent-token".into(),
            rig: "rig-1".into(),
            poll_interval_ms: 1000,
            spool_dir: None,
            transport: TransportConfig::Sim,
            timing: Timing::default(),
            axes,
            ca_file: None,
            client_cert: None,
            client_key: None,
            allow_insecure_http: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_round_trips_through_toml_and_validates() {
        let c = AgentConfig::example();
        let s = toml::to_string(&c).unwrap();
        assert_eq!(AgentConfig::from_toml(&s).unwrap(), c);
    }

    #[test]
    fn a_consumer_heartbeat_that_cannot_stop_the_drives_is_refused_naming_it() {
        let mut c = AgentConfig::example();
        c.timing.master_heartbeat_timeout_ms = 0;
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("timing.master_heartbeat_timeout_ms") && e.contains("got 0"),
            "{e}"
        );
        c.timing.master_heartbeat_timeout_ms = 15; // < 2 × the 10 ms period
        assert!(c.validate().is_err());
        c.timing.master_heartbeat_timeout_ms = 100;
        c.timing.restart_position_tolerance = f64::NAN;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("timing.restart_position_tolerance"), "{e}");
    }

    #[test]
    fn the_crash_bound_is_the_first_supervision_plus_the_ramp() {
        let mut c = AgentConfig::example();
        // defaults: consumer 100 ms beats the 33 × 5 ms buffer
        let b = c.crash_bound();
        assert!((b.detect_s - 0.101).abs() < 1e-9, "{b:?}");
        // a longer consumer: the buffer bounds it
        c.timing.master_heartbeat_timeout_ms = 2000;
        c.timing.prefill = 60;
        let b = c.crash_bound();
        assert!((b.detect_s - 0.306).abs() < 1e-9, "{b:?}");
        for a in &b.axes {
            let ramp = a.velocity * a.velocity / (2.0 * a.velocity / a.ramp_s);
            assert!((a.travel - (a.velocity * b.detect_s + ramp)).abs() < 1e-9);
        }
        let text = b.to_string();
        assert!(text.contains("606 ms") && text.contains("zeta3"), "{text}");
    }

    #[test]
    fn counts_per_rev_must_be_four_times_whole_pulses() {
        let mut c = AgentConfig::example();
        c.axes[2].counts_per_rev = 4095.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("theta3") && e.contains("4095"), "{e}");
        assert_eq!(AgentConfig::example().axes[0].encoder_pulses(), Some(1024));
    }

    #[test]
    fn rejects_duplicate_inputs_and_missing_lead() {
        let mut c = AgentConfig::example();
        c.axes[1].input = Input::Theta1;
        assert!(c.validate().is_err());
        let mut c = AgentConfig::example();
        c.axes[4].screw_lead = None;
        assert!(c.validate().unwrap_err().to_string().contains("zeta2"));
    }

    #[test]
    fn plain_http_off_loopback_is_refused_unless_allowed() {
        let mut c = AgentConfig::example();
        for ok in [
            "http://127.0.0.1:8080",
            "http://127.3.4.5:8080",
            "http://localhost:8080",
            "http://[::1]:8080",
            "https://redres.lab.example",
            "https://192.0.2.10:8443",
        ] {
            c.service_url = ok.into();
            assert!(!c.validate_service().unwrap(), "{ok}");
        }
        for lan in ["http://redres.lab.example:8080", "http://192.0.2.10:8080"] {
            c.service_url = lan.into();
            let e = c.validate().unwrap_err().to_string();
            assert!(
                e.contains("service_url") && e.contains("allow_insecure_http"),
                "{e}"
            );
        }
        c.allow_insecure_http = true;
        assert!(
            c.validate_service().unwrap(),
            "allowed, and reported for the warning"
        );
        c.validate().unwrap();
        c.service_url = "ftp://127.0.0.1".into();
        assert!(c.validate().unwrap_err().to_string().contains("scheme"));
        c.service_url = "not a url".into();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("service_url"));
    }

    #[test]
    fn tls_files_are_checked_naming_the_file() {
        let mut c = AgentConfig::example();
        c.service_url = "https://redres.lab.example".into();
        c.client_cert = Some("/etc/redres/agent.crt".into());
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("client_key"), "{e}");
        c.client_cert = None;
        c.ca_file = Some("/nonexistent/lab-ca.crt".into());
        c.validate().unwrap();
        let e = crate::service::HttpService::from_config(&c)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("/nonexistent/lab-ca.crt"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let junk = dir.path().join("junk.crt");
        std::fs::write(&junk, "not a certificate\n").unwrap();
        c.ca_file = Some(junk.to_str().unwrap().into());
        let e = crate::service::HttpService::from_config(&c)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("junk.crt"), "{e}");
        // a TLS setting survives the TOML round trip
        let s = toml::to_string(&c).unwrap();
        assert_eq!(AgentConfig::from_toml(&s).unwrap(), c);
    }

    /// deploy/config/agent.toml is what the lab PC starts from: it must load and validate.
    #[test]
    fn deploy_example_config_loads_and_validates() {
        let p =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/config/agent.toml");
        let c = AgentConfig::from_toml(&std::fs::read_to_string(&p).unwrap()).unwrap();
        c.validate().unwrap();
        assert_eq!(c.timing.pvt_submode, -1);
        assert!(matches!(c.transport, TransportConfig::Socketcan { .. }));
        // The at-rest tolerances written there are the documented defaults (0.5 motor rpm,
        // 100 motor rpm/s), rounded down.
        for a in &c.axes {
            let mut d = a.clone();
            d.rest_velocity_tolerance = None;
            d.rest_acceleration_tolerance = None;
            let (v0, a0) = d.rest_tolerances();
            let (v, acc) = a.rest_tolerances();
            assert!(v <= v0 && v >= 0.99 * v0, "{}: {v} vs {v0}", a.input.name());
            assert!(
                acc <= a0 && acc >= 0.99 * a0,
                "{}: {acc} vs {a0}",
                a.input.name()
            );
            assert_eq!(a.encoder_pulses(), Some(1024));
            assert_eq!(a.position_sensor_type, 1);
        }
    }

    #[test]
    fn pvt_submode_defaults_to_minus_one_and_must_be_negative() {
        // A configuration written before the field existed reads with the default.
        let mut v: toml::Value =
            toml::from_str(&toml::to_string(&AgentConfig::example()).unwrap()).unwrap();
        v["timing"].as_table_mut().unwrap().remove("pvt_submode");
        let c = AgentConfig::from_toml(&toml::to_string(&v).unwrap()).unwrap();
        assert_eq!(c.timing.pvt_submode, -1);
        for bad in [0, 1] {
            let mut c = AgentConfig::example();
            c.timing.pvt_submode = bad;
            let e = c.validate().unwrap_err().to_string();
            assert!(
                e.contains("timing.pvt_submode") && e.contains(&format!("got {bad}")),
                "{e}"
            );
        }
        let mut c = AgentConfig::example();
        c.timing.pvt_submode = -2;
        c.validate().unwrap();
    }
}
