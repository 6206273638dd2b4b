//! The execution record the agent uploads (`POST /v1/jobs/{id}/executions`): outcome and
//! cause, timestamped events, and per drive the measured position and current samples the
//! review page overlays on the plan's predictions. Times are seconds of bus time relative to
//! the start of the plan's motion (negative before it); positions in input units (rad / m)
//! and quad counts; currents in A.
//!
//! [`ExecutionRecord::to_report`] renders the wire form the service accepts (service/docs/INTERFACE.md
//! `POST /v1/jobs/{id}/executions`): the shared `redres-api` type [`ExecutionReport`]
//! (`{rig, plan_sha256, status, events: [{t, kind, message}], samples: [{input, t, position,
//! current}]}`), folding cause, quick-stop timing and tracking errors into events.

use redres_api::{DriveSamples, ExecutionEvent, ExecutionReport, ExecutionStatus};
use serde::{Deserialize, Serialize};

/// Outcome of a job on the rig, in the service's words (redres-api's `ExecutionStatus`): the
/// local record (`execute`, the spool) says `completed`, `failed` or `refused`, as the record
/// the service stores does.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The whole plan ran and every drive ended at its final point. (`succeeded` in spool
    /// files written before issue 25 reads as this.)
    #[serde(alias = "succeeded")]
    Completed,
    /// Motion started (or was being prepared) and was stopped by a fault.
    Failed,
    /// Refused before any motion frame (hash mismatch, rig limit, bad plan).
    Refused,
}

impl Outcome {
    /// The wire word: `completed`, `failed`, `refused`.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Failed => "failed",
            Outcome::Refused => "refused",
        }
    }
}

/// One event.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Event {
    /// Seconds relative to motion start.
    pub t: f64,
    /// Short machine-readable kind (`configured`, `prepositioned`, `started`, `emcy`,
    /// `heartbeat_lost`, `quick_stop`, `finished`, ...).
    pub kind: String,
    /// Node concerned, if any.
    pub node: Option<u8>,
    /// Details for people.
    pub detail: String,
}

/// Measurements of one drive.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct DriveRecord {
    /// Node id.
    pub node: u8,
    /// Input name (`theta1` ... `zeta3`).
    pub input: String,
    /// Sample times, s since motion start (one per SYNC).
    pub t: Vec<f64>,
    /// Measured position, rad or m.
    pub position: Vec<f64>,
    /// Measured position, qc.
    pub position_counts: Vec<i32>,
    /// Measured motor current, A (sampled at the SYNC following the position sample).
    pub current: Vec<f64>,
    /// When each sample's last TPDO arrived, s since motion start: the drive latched the sample
    /// between `t` (its SYNC) and this.
    #[serde(default)]
    pub received: Vec<f64>,
    /// Measured velocity (velocity actual 0x606C), rad/s or m/s.
    #[serde(default)]
    pub velocity: Vec<f64>,
    /// Following error actual 0x20F4 latched with each sample (demand − actual), qc: the
    /// drive's own tracking error on its own clock.
    #[serde(default)]
    pub following_error_counts: Vec<i32>,
    /// The tracking figure: the largest |following error 0x20F4| the drive reported with its
    /// samples while it interpolated the plan (statusword bit 12) and before any quick stop,
    /// rad or m. The drive's demand is the PVT trajectory of the plan on the drive's own
    /// clock, so this is the drive's truth, whatever the bus or the lab PC's scheduler did to
    /// the frames' arrival times. (Without 0x20F4 samples: the latch-window figure below.)
    pub max_tracking_error: f64,
    /// The same in qc.
    pub max_tracking_error_counts: f64,
    /// For comparison: the largest distance between a measured position and the plan over the
    /// instants the drive may have latched it (one drive cycle before its SYNC to its
    /// reception), on the drives' plan clock as fitted (`drive_start_delay`), qc. A lower
    /// bound that widens with late frames and depends on the fit.
    #[serde(default)]
    pub max_tracking_error_window_counts: f64,
    /// Largest |measured − planned(SYNC time)|, qc, on the agent's clock: also counts how
    /// late samples were latched and how late the drives started.
    #[serde(default)]
    pub max_tracking_error_at_sync_counts: f64,
    /// When the drives' plan clock started, s after the agent's t = 0 (fitted within the bounds
    /// the drives' ip-mode bits give; the same for all six).
    #[serde(default)]
    pub drive_start_delay: Option<f64>,
    /// The axis's tracking figure of merit, qc (config `tracking_tolerance_counts`).
    #[serde(default)]
    pub tracking_tolerance_counts: f64,
}

/// Quick-stop timing.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct QuickStop {
    /// When the fault was detected, s (bus time, relative to motion start).
    pub detected_at: f64,
    /// When the quick-stop frame went on the bus, s.
    pub sent_at: f64,
    /// `sent_at − detected_at`, ms.
    pub latency_ms: f64,
    /// Nodes confirmed stopped (quick stop active, switch on disabled or fault).
    pub confirmed: Vec<u8>,
}

/// The record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ExecutionRecord {
    /// Outcome.
    pub status: Outcome,
    /// Why it failed or was refused.
    pub cause: Option<String>,
    /// Rig id.
    pub rig: String,
    /// Hash of the plan executed (as verified).
    pub plan_sha256: Option<String>,
    /// Plan sample period, s.
    pub sample_period: Option<f64>,
    /// Events in time order.
    pub events: Vec<Event>,
    /// Per-drive measurements.
    pub drives: Vec<DriveRecord>,
    /// Quick-stop timing, if one happened.
    pub quick_stop: Option<QuickStop>,
    /// The execution this record closes (spooled with the started mark and given to the
    /// service's start); `None` for a refusal before any start.
    #[serde(default)]
    pub execution_id: Option<uuid::Uuid>,
}

impl ExecutionRecord {
    /// A refusal: no motion, no measurements.
    pub fn refused(rig: &str, plan_sha256: Option<String>, cause: String) -> Self {
        Self {
            status: Outcome::Refused,
            cause: Some(cause.clone()),
            rig: rig.to_string(),
            plan_sha256,
            sample_period: None,
            events: vec![Event {
                t: 0.0,
                kind: "refused".into(),
                node: None,
                detail: cause,
            }],
            drives: Vec::new(),
            quick_stop: None,
            execution_id: None,
        }
    }
}

/// Input number 1..=6 (θ1, θ2, θ3, ζ1, ζ2, ζ3) of an input name.
fn input_number(name: &str) -> u8 {
    match name {
        "theta1" => 1,
        "theta2" => 2,
        "theta3" => 3,
        "zeta1" => 4,
        "zeta2" => 5,
        "zeta3" => 6,
        _ => 0,
    }
}

impl ExecutionRecord {
    /// The service's wire form, redres-api's [`ExecutionReport`]. `status`: the same word
    /// (`completed`, `failed`, `refused`) (its first event has kind
    /// `refused`). `plan_sha256` is the approved digest (the record's `plan_sha256`). Cause,
    /// quick-stop timing and per-drive tracking errors become events; per drive the samples
    /// carry `t` (s), `position` (rad or m) and `current` (A).
    pub fn to_report(&self) -> ExecutionReport {
        let status = match self.status {
            Outcome::Completed => ExecutionStatus::Completed,
            Outcome::Failed => ExecutionStatus::Failed,
            Outcome::Refused => ExecutionStatus::Refused,
        };
        let ev = |t: f64, kind: &str, message: String| ExecutionEvent {
            t,
            kind: kind.to_string(),
            message: Some(message),
        };
        let mut events: Vec<ExecutionEvent> = self
            .events
            .iter()
            .map(|e| {
                let message = match e.node {
                    Some(n) => format!("node {n}: {}", e.detail),
                    None => e.detail.clone(),
                };
                ev(e.t, &e.kind, message)
            })
            .collect();
        let t_end = self.events.last().map_or(0.0, |e| e.t);
        if let Some(q) = &self.quick_stop {
            events.push(ev(
                q.sent_at,
                "quick_stop_timing",
                format!(
                    "fault detected at {:.4} s, quick stop sent at {:.4} s ({:.1} ms), confirmed stopped: {:?}",
                    q.detected_at, q.sent_at, q.latency_ms, q.confirmed
                ),
            ));
        }
        for d in &self.drives {
            if !d.t.is_empty() {
                events.push(ev(
                    t_end,
                    "tracking",
                    format!(
                        "node {} {}: max |measured - planned| = {:.3e} ({:.1} qc, tolerance {} qc) on the drive's own clock (its following error 0x20F4, latched with each sample); for comparison {:.1} qc over each sample's latch window on the drives' clock as fitted (started {:.2} ms after t = 0) and {:.1} qc at the SYNC times on the agent's clock",
                        d.node,
                        d.input,
                        d.max_tracking_error,
                        d.max_tracking_error_counts,
                        d.tracking_tolerance_counts,
                        d.max_tracking_error_window_counts,
                        d.drive_start_delay.unwrap_or(0.0) * 1e3,
                        d.max_tracking_error_at_sync_counts
                    ),
                ));
            }
        }
        if let Some(c) = &self.cause {
            events.push(ev(t_end, "cause", c.clone()));
        }
        // Stable: events at the same time keep their order.
        events.sort_by(|a, b| a.t.total_cmp(&b.t));
        let samples = self
            .drives
            .iter()
            .filter(|d| input_number(&d.input) != 0)
            .map(|d| DriveSamples {
                input: input_number(&d.input),
                t: d.t.clone(),
                position: Some(d.position.clone()),
                velocity: (d.velocity.len() == d.t.len()).then(|| d.velocity.clone()),
                current: Some(d.current.clone()),
                received: (d.received.len() == d.t.len()).then(|| d.received.clone()),
            })
            .collect();
        ExecutionReport {
            rig: self.rig.clone(),
            plan_sha256: self.plan_sha256.clone().unwrap_or_default(),
            status,
            events,
            samples,
            execution_id: self.execution_id,
        }
    }
}
