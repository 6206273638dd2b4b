//! Supervise: every received frame and every tick is checked for a fault (EMCY, heartbeat loss,
//! reboot, a drive leaving Operation enabled, IPM buffer errors, lost TPDOs, lost PVT frames);
//! samples are stored for the record and fed to the stop confirmation.

use super::{
    Cause, Exec, PendingSync, Phase, StopSample, BUFFER_CHECK_MARGIN, BUFFER_WARNING_SLACK,
};
use crate::motion::from_counts;
use redres_canopen::cia402::State;
use redres_canopen::emcy;
use redres_canopen::epos2::ipm_status;
use redres_canopen::heartbeat::{self, HeartbeatEvent};
use redres_canopen::master::Received;
use redres_canopen::nmt::NmtState;
use tokio::time::Instant;

impl Exec<'_> {
    /// Handles one received frame; returns a fault cause if it reveals one.
    pub(super) fn handle(&mut self, r: Received, phase: Phase) -> Option<Cause> {
        let f = r.frame;
        let id = f.id();
        if let Ok(Some(e)) = emcy::parse(&f) {
            if e.is_reset() {
                self.event("emcy_reset", Some(e.node), "error reset".into());
                return None;
            }
            let d = format!(
                "EMCY {:#06x} ({}) from node {}",
                e.code,
                e.describe(),
                e.node
            );
            self.event("emcy", Some(e.node), d.clone());
            return (phase != Phase::Stopping).then_some(d);
        }
        if let Ok(Some((node, st))) = heartbeat::parse(&f) {
            if let Some(l) = self.live.get_mut(&node) {
                l.nmt = Some(st);
            }
            if let Some(HeartbeatEvent::Recovered { node }) = self.hb.on_frame(&f, r.at) {
                self.event("heartbeat_recovered", Some(node), "heartbeat back".into());
            }
            if st == NmtState::BootUp
                && self.configured_at.is_some_and(|c| r.at > c)
                && self.live.contains_key(&node)
                && phase != Phase::Stopping
            {
                let d = format!("node {node} rebooted (boot-up frame)");
                self.event("reboot", Some(node), d.clone());
                return Some(d);
            }
            return None;
        }
        let (base, node) = (id & 0x780, (id & 0x7F) as u8);
        let motion_start = self.motion_start;
        let quick_stop_at = self.quick_stop_at;
        let sync_t = self.last_sync;
        let l = self.live.get_mut(&node)?;
        match base {
            0x180 if f.data().len() >= 6 => {
                let d = f.data();
                l.statusword = Some(u16::from_le_bytes([d[0], d[1]]));
                l.position = Some(i32::from_le_bytes([d[2], d[3], d[4], d[5]]));
                l.following = (d.len() >= 8).then(|| i16::from_le_bytes([d[6], d[7]]));
                l.tpdo_seen = true;
                l.fresh = true;
            }
            0x280 if f.data().len() >= 8 => {
                let d = f.data();
                let ps = l.pending_syncs.pop_front().unwrap_or(PendingSync {
                    at: sync_t,
                    sent: l.sent,
                });
                l.current_ma = i16::from_le_bytes([d[0], d[1]]);
                l.ipm_status = u16::from_le_bytes([d[2], d[3]]);
                let v = i32::from_le_bytes([d[4], d[5], d[6], d[7]]);
                l.velocity_rpm = Some(v);
                let axis = l.axis;
                if let (Some(ms), Some(pos)) = (motion_start, l.position) {
                    let a = &self.cfg.axes[axis];
                    let q = from_counts(a, pos as f64);
                    let per_unit = crate::motion::turns_per_unit(a) * 60.0;
                    l.rec.t.push(super::signed_secs(ps.at, ms));
                    l.rec.received.push(super::signed_secs(r.at, ms));
                    l.rec.position.push(q);
                    l.rec.position_counts.push(pos);
                    if let Some(fe) = l.following {
                        l.rec.following_error_counts.push(fe as i32);
                    }
                    l.rec.velocity.push(v as f64 / per_unit);
                    l.rec.current.push(l.current_ma as f64 / 1000.0);
                    let active = l
                        .statusword
                        .is_some_and(|s| s & redres_canopen::cia402::statusword::BIT12_MODE != 0);
                    l.ip_active.push(active);
                }
                // Stop confirmation: only samples latched after the quick stop was sent.
                if let (Some(qs), Some(s), Some(pos)) = (quick_stop_at, l.statusword, l.position) {
                    if ps.at >= qs && !l.stopped_confirmed {
                        let sample = StopSample {
                            at: ps.at,
                            statusword: s,
                            position: pos,
                            velocity_rpm: v,
                        };
                        if l.still.on_sample(&sample) {
                            l.stopped_confirmed = true;
                        }
                    }
                }
                if phase == Phase::Motion {
                    let errs =
                        l.ipm_status & (ipm_status::UNDERFLOW_ERROR | ipm_status::OVERFLOW_ERROR);
                    if errs != 0 {
                        return Some(format!(
                            "node {node}: IPM buffer error (status {:#06x})",
                            l.ipm_status
                        ));
                    }
                    return self.check_buffer(node, ps);
                }
            }
            _ => {}
        }
        None
    }

    /// Lost PVT frames: the drive reports the underflow warning (fill below the level set in
    /// 0x20C4:02) while the agent's count says it holds well above it.
    fn check_buffer(&mut self, node: u8, ps: PendingSync) -> Option<Cause> {
        let axis = self.live.get(&node)?.axis;
        let total = self.motion.axes[axis].records.len();
        let consumed = self.consumed_at_most(ps.at, total);
        let level = self.cfg.timing.prefill.saturating_sub(BUFFER_WARNING_SLACK);
        let l = self.live.get_mut(&node)?;
        let expected = ps.sent.saturating_sub(consumed);
        let warned = l.ipm_status & ipm_status::UNDERFLOW_WARNING != 0;
        if warned && expected > level + BUFFER_CHECK_MARGIN {
            l.buffer_deficit += 1;
        } else {
            l.buffer_deficit = 0;
        }
        (l.buffer_deficit >= 2).then(|| {
            format!(
                "node {node}: IPM buffer below its warning level of {level} records (0x20C4:01 \
                 bit 0) while at least {expected} were sent and not yet due (PVT frames lost)"
            )
        })
    }

    /// Checks run at every tick.
    pub(super) fn check(&mut self, now: Instant, phase: Phase) -> Option<Cause> {
        for e in self.hb.check(now) {
            if let HeartbeatEvent::Lost { node, silent_for } = e {
                let d = format!(
                    "heartbeat of node {node} ({}) lost: silent for {} ms",
                    self.input_of(node).name(),
                    silent_for.as_millis()
                );
                self.event("heartbeat_lost", Some(node), d.clone());
                if phase != Phase::Stopping {
                    return Some(d);
                }
            }
        }
        if matches!(phase, Phase::Preposition | Phase::Motion) {
            for (&node, l) in &self.live {
                if let Some(s) = l.statusword {
                    let st = State::from_statusword(s);
                    if l.fresh && st != State::OperationEnabled {
                        return Some(format!(
                            "node {node} left Operation enabled: {st:?} (statusword {s:#06x})"
                        ));
                    }
                }
            }
        }
        None
    }

    /// At each SYNC: TPDO watchdog; remembers the SYNC for the samples that answer it.
    pub(super) fn on_sync(&mut self, now: Instant, phase: Phase) -> Option<Cause> {
        let max = self.cfg.timing.max_missed_tpdos;
        // a miss is a SYNC sent and not answered before the next: the loop's first SYNC tick
        // follows no SYNC of this loop (see `synced_in_loop`), so it counts nothing
        let counts = self.synced_in_loop;
        for (&node, l) in self.live.iter_mut() {
            if l.tpdo_seen {
                l.missed = 0;
            } else if counts {
                l.missed += 1;
            }
            l.tpdo_seen = false;
            l.pending_syncs.push_back(PendingSync {
                at: now,
                sent: l.sent,
            });
            while l.pending_syncs.len() > 32 {
                l.pending_syncs.pop_front();
            }
            if l.missed >= max && phase != Phase::Stopping {
                return Some(format!(
                    "node {node}: {} consecutive TPDOs missing (frames lost)",
                    l.missed
                ));
            }
        }
        None
    }
}
