//! Configure: everything up to the pre-filled IPM buffers. The encoder check (refuses a drive
//! whose 0x2210 differs from the configuration), the PDO layout and SDO configuration, the
//! enable sequence, the profile-position pre-positioning to the plan's sample 0, and IPM entry
//! with the FIFO cleared, pre-filled and its fill read back by SDO.

use super::{Cause, Exec, Halt, Phase, BUFFER_WARNING_SLACK};
use redres_canopen::cia402::{controlword as cw, statusword as sw};
use redres_canopen::epos2::{mode, obj, sensor};
use redres_canopen::nmt::NmtCommand;
use redres_canopen::pdo::{PdoConfig, PdoEntry, PdoKind, PdoMapping, COB_ID_INVALID};
use redres_canopen::CanFrame;
use std::time::Duration;
use tokio::time::Instant;

fn pdo(kind: PdoKind, number: u8, cob_id: u16, ttype: u8, entries: Vec<PdoEntry>) -> PdoConfig {
    PdoConfig {
        kind,
        number,
        cob_id,
        transmission_type: ttype,
        mapping: PdoMapping { entries },
    }
}

/// The PDO layout the agent configures on every drive. Every mapped object is PDO-mappable on
/// the EPOS2 (sources in [`redres_canopen::epos2`]); the buffer fill 0x60C4:04 is not (it is
/// read by SDO before the start, and watched through the 0x20C4:01 warning bits while running).
/// - RPDO1 (0x200+node, async 255): 0x20C1:00 PVT record (64 bits).
/// - RPDO2 (group COB-ID, async 255): 0x6040:00 controlword (16).
/// - TPDO1 (0x180+node, every SYNC): 0x6041:00 statusword (16), 0x6064:00 position actual (32),
///   0x20F4:00 following error actual (16): the drive's own tracking error, latched with the
///   position (issue 23: the record's tracking figure is the drive's, not a clock fit).
/// - TPDO2 (0x280+node, every SYNC): 0x6078:00 current actual (16, mA), 0x20C4:01 IPM buffer
///   status (16), 0x606C:00 velocity actual (32, rpm).
pub fn pdo_layout(node: u8, group_cob_id: u16) -> Vec<PdoConfig> {
    let n = node as u16;
    vec![
        pdo(
            PdoKind::Rpdo,
            1,
            0x200 + n,
            255,
            vec![PdoEntry::new(obj::INTERPOLATION_DATA_RECORD, 0, 64)],
        ),
        pdo(
            PdoKind::Rpdo,
            2,
            group_cob_id,
            255,
            vec![PdoEntry::new(obj::CONTROLWORD, 0, 16)],
        ),
        pdo(
            PdoKind::Tpdo,
            1,
            0x180 + n,
            1,
            vec![
                PdoEntry::new(obj::STATUSWORD, 0, 16),
                PdoEntry::new(obj::POSITION_ACTUAL, 0, 32),
                PdoEntry::new(obj::FOLLOWING_ERROR_ACTUAL, 0, 16),
            ],
        ),
        pdo(
            PdoKind::Tpdo,
            2,
            0x280 + n,
            1,
            vec![
                PdoEntry::new(obj::CURRENT_ACTUAL, 0, 16),
                PdoEntry::new(obj::INTERPOLATION_STATUS, 1, 16),
                PdoEntry::new(obj::VELOCITY_ACTUAL, 0, 32),
            ],
        ),
    ]
}

/// Decodes a little-endian unsigned SDO value of 1..=4 bytes.
fn le_u32(d: &[u8]) -> Option<u32> {
    (1..=4).contains(&d.len()).then(|| {
        let mut b = [0u8; 4];
        b[..d.len()].copy_from_slice(d);
        u32::from_le_bytes(b)
    })
}

impl Exec<'_> {
    /// Reads 0x2210:01 (encoder pulses per turn) and 0x2210:02 (position sensor type) of every
    /// drive and compares them with the configuration. A drive left at its factory value
    /// would read every rpm of the PVT records and every profile parameter at the wrong scale,
    /// so a mismatch refuses the plan; nothing has been written to any drive yet.
    pub(super) async fn check_encoders(&mut self) -> Result<(), Halt> {
        let mut wrong = Vec::new();
        for node in self.nodes() {
            let a = &self.cfg.axes[self.live[&node].axis];
            let name = a.input.name();
            let pulses = self
                .sdo_r(node, obj::SENSOR_CONFIGURATION, sensor::PULSE_NUMBER)
                .await?;
            let pulses = le_u32(&pulses).ok_or_else(|| {
                format!(
                    "node {node} ({name}): 0x2210:01 answered {} bytes",
                    pulses.len()
                )
            })?;
            let expected = a.encoder_pulses().unwrap_or(0);
            if pulses != expected {
                wrong.push(format!(
                    "node {node} ({name}): encoder pulses per turn 0x2210:01 = {pulses}, the \
                     agent's config expects {expected} (counts_per_rev = {} qc = 4 × {expected})",
                    a.counts_per_rev
                ));
            }
            let st = self
                .sdo_r(
                    node,
                    obj::SENSOR_CONFIGURATION,
                    sensor::POSITION_SENSOR_TYPE,
                )
                .await?;
            let st = le_u32(&st).ok_or_else(|| {
                format!(
                    "node {node} ({name}): 0x2210:02 answered {} bytes",
                    st.len()
                )
            })?;
            if st != a.position_sensor_type as u32 {
                wrong.push(format!(
                    "node {node} ({name}): position sensor type 0x2210:02 = {st} ({}), the \
                     agent's config expects {} ({})",
                    sensor::describe_type(st),
                    a.position_sensor_type,
                    sensor::describe_type(a.position_sensor_type as u32)
                ));
            }
        }
        if !wrong.is_empty() {
            return Err(Halt::Refused(format!(
                "encoder configuration differs from the agent's (commission the drives or fix \
                 the config): {}",
                wrong.join("; ")
            )));
        }
        self.event(
            "encoders_checked",
            None,
            "0x2210:01/02 of every drive match the configuration".into(),
        );
        Ok(())
    }

    pub(super) async fn configure(&mut self) -> Result<(), Cause> {
        let t = self.cfg.timing.clone();
        self.master
            .nmt(NmtCommand::EnterPreOperational, 0)
            .await
            .map_err(|e| format!("NMT: {e}"))?;
        let uw_level = (t.prefill.saturating_sub(BUFFER_WARNING_SLACK)) as u16;
        for node in self.nodes() {
            self.sdo_w(
                node,
                obj::HEARTBEAT_PRODUCER,
                0,
                &t.heartbeat_period_ms.to_le_bytes(),
            )
            .await?;
            for cfg in pdo_layout(node, t.group_cob_id) {
                self.master
                    .configure_pdo(node, &cfg)
                    .await
                    .map_err(|e| format!("node {node}: PDO {:?}{}: {e}", cfg.kind, cfg.number))?;
            }
            // RPDO3/4 and TPDO3/4 unused: invalid (COB-ID bit 31).
            for (comm, base) in [
                (0x1402u16, 0x400u16),
                (0x1403, 0x500),
                (0x1802, 0x380),
                (0x1803, 0x480),
            ] {
                let v = COB_ID_INVALID | (base + node as u16) as u32;
                self.sdo_w(node, comm, 1, &v.to_le_bytes()).await?;
            }
            let u32s = [
                (obj::FOLLOWING_ERROR_WINDOW, t.following_error_window),
                (obj::QUICK_STOP_DECELERATION, t.quick_stop_deceleration),
                (obj::PROFILE_VELOCITY, t.preposition_velocity),
                (obj::PROFILE_ACCELERATION, t.preposition_acceleration),
                (obj::PROFILE_DECELERATION, t.preposition_acceleration),
            ];
            for (index, v) in u32s {
                self.sdo_w(node, index, 0, &v.to_le_bytes()).await?;
            }
            self.sdo_w(node, obj::INTERPOLATION_STATUS, 2, &uw_level.to_le_bytes())
                .await?;
            let hb = (t.master_node_id as u32) << 16 | t.master_heartbeat_timeout_ms as u32;
            self.sdo_w(node, obj::HEARTBEAT_CONSUMER, 1, &hb.to_le_bytes())
                .await?;
        }
        self.master
            .nmt(NmtCommand::Start, 0)
            .await
            .map_err(|e| format!("NMT: {e}"))?;
        let now = Instant::now();
        let nodes = self.nodes();
        for &node in &nodes {
            self.hb
                .watch(node, Duration::from_millis(t.heartbeat_timeout_ms), now);
        }
        self.sync_enabled = true;
        self.configured_at = Some(now);
        self.next_sync = now;
        self.event(
            "configured",
            None,
            format!(
                "{} drives configured (IPM underflow warning level {uw_level}), NMT operational",
                nodes.len()
            ),
        );
        Ok(())
    }

    pub(super) async fn enable_and_preposition(&mut self) -> Result<(), Cause> {
        let nodes = self.nodes();
        for &node in &nodes {
            self.sdo_w(
                node,
                obj::MODES_OF_OPERATION,
                0,
                &[mode::PROFILE_POSITION as u8],
            )
            .await?;
            self.master
                .enable_drive(node, Duration::from_millis(500))
                .await
                .map_err(|e| format!("node {node}: enable: {e}"))?;
        }
        self.event("enabled", None, "all drives in Operation enabled".into());
        // Profile position mode: target, then a new set-point on the rising edge of
        // controlword bit 4 (absolute, change immediately); bit 4 back to 0 afterwards.
        for &node in &nodes {
            let target = self.motion.axes[self.live[&node].axis].start_counts;
            self.sdo_w(node, obj::TARGET_POSITION, 0, &target.to_le_bytes())
                .await?;
            self.sdo_w(
                node,
                obj::CONTROLWORD,
                0,
                &cw::ENABLE_OPERATION.to_le_bytes(),
            )
            .await?;
            let go = cw::ENABLE_OPERATION | cw::BIT4_MODE | cw::CHANGE_IMMEDIATELY;
            self.sdo_w(node, obj::CONTROLWORD, 0, &go.to_le_bytes())
                .await?;
        }
        for l in self.live.values_mut() {
            l.fresh = false;
        }
        for &node in &nodes {
            self.sdo_w(
                node,
                obj::CONTROLWORD,
                0,
                &cw::ENABLE_OPERATION.to_le_bytes(),
            )
            .await?;
        }
        let deadline =
            Instant::now() + Duration::from_millis(self.cfg.timing.preposition_timeout_ms);
        self.run_loop(Phase::Preposition, deadline).await?;
        self.event(
            "prepositioned",
            None,
            "every axis at the plan's first sample".into(),
        );
        Ok(())
    }

    /// Every axis reports target reached, no set-point pending, at the plan's sample 0.
    pub(super) fn prepositioned(&self) -> bool {
        let tol = self.cfg.timing.preposition_tolerance;
        self.live.values().all(|l| {
            let target = self.motion.axes[l.axis].start_counts as f64;
            l.fresh
                && l.statusword
                    .is_some_and(|s| s & sw::TARGET_REACHED != 0 && s & sw::BIT12_MODE == 0)
                && l.position.is_some_and(|p| (p as f64 - target).abs() <= tol)
        })
    }

    pub(super) async fn prepare_ipm(&mut self) -> Result<(), Cause> {
        let nodes = self.nodes();
        let prefill = self.cfg.timing.prefill;
        for &node in &nodes {
            self.sdo_w(
                node,
                obj::MODES_OF_OPERATION,
                0,
                &[mode::INTERPOLATED_POSITION as u8],
            )
            .await?;
            self.sdo_w(
                node,
                obj::INTERPOLATION_SUBMODE,
                0,
                &self.cfg.timing.pvt_submode.to_le_bytes(),
            )
            .await?;
            // Buffer clear: 0 clears and disables access, 1 enables it again.
            self.sdo_w(node, obj::INTERPOLATION_DATA_CONFIG, 6, &[0])
                .await?;
            self.sdo_w(node, obj::INTERPOLATION_DATA_CONFIG, 6, &[1])
                .await?;
            let m = self.sdo_r(node, obj::MODES_OF_OPERATION_DISPLAY, 0).await?;
            if m != [mode::INTERPOLATED_POSITION as u8] {
                return Err(format!(
                    "node {node} did not enter interpolated position mode ({m:?})"
                ));
            }
        }
        for &node in &nodes {
            let axis = self.live[&node].axis;
            let n = prefill.min(self.motion.axes[axis].records.len());
            for r in &self.motion.axes[axis].records[..n] {
                let f =
                    CanFrame::new(0x200 + node as u16, &r.encode()).map_err(|e| e.to_string())?;
                self.send(f).await?;
            }
            if let Some(l) = self.live.get_mut(&node) {
                l.sent = n;
            }
        }
        // The fill by SDO (0x60C4:04 is not PDO-mappable), before the 5 ms loop runs.
        for &node in &nodes {
            let n = self.live[&node].sent;
            let fill = self
                .master
                .read_u16(node, obj::INTERPOLATION_DATA_CONFIG, 4)
                .await
                .map_err(|e| format!("node {node}: SDO read 0x60c4:4: {e}"))?;
            if fill as usize != n {
                return Err(format!(
                    "node {node} buffered {fill} of {n} PVT records (frames lost)"
                ));
            }
        }
        self.event(
            "buffered",
            None,
            format!("{prefill} PVT records queued per drive"),
        );
        Ok(())
    }
}
