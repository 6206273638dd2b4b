//! Record: the execution record from what the drives reported, with each drive's tracking
//! error measured against the drives' own plan clock.
//!
//! The drives start their plan clock when they take the group start frame, an unknown delay
//! after the agent's t = 0, the same for all six (one frame, one bus). The agent bounds it from
//! the drives' own reports (the last sample still out of ip mode and the first one in it,
//! statusword bit 12) and takes, within those bounds, the delay that fits all six best. Each
//! sample is then held to its latch window on that clock: the drive latched it between one
//! drive cycle before the SYNC it answers and its reception.

use super::{Exec, DRIVE_CYCLE_S};
use crate::record::{Event, ExecutionRecord, Outcome, QuickStop};

/// Largest start delay considered, s (a stalled process on a loaded machine).
const START_DELAY_MAX_S: f64 = 0.1;

/// One drive's samples during the plan, for the fit.
struct Series<'p> {
    input: crate::config::Input,
    scale: f64,
    tol: f64,
    t: &'p [f64],
    rx: &'p [f64],
    q: &'p [f64],
    /// Samples latched after this (the quick stop, s) are not the plan's.
    until: f64,
}

impl Series<'_> {
    /// Largest distance (input units) from a sample to the plan over its latch window, with
    /// the drives' clock started `d` s after the agent's t = 0; samples outside the plan are
    /// skipped.
    fn worst(&self, plan: &crate::plan::Plan, d: f64) -> f64 {
        let dur = plan.duration();
        let mut w = 0.0f64;
        for k in 0..self.t.len() {
            let (a, b) = (self.t[k] - d - DRIVE_CYCLE_S, self.rx[k] - d);
            if b < 0.0 || a > dur || self.t[k] > self.until {
                continue;
            }
            w = w.max(plan.distance_over(self.input, self.q[k], a, b));
        }
        w
    }
}

impl Exec<'_> {
    /// Bounds of the drives' start delay from their ip-mode bits: it started after the last
    /// sample latched out of ip mode (after t = 0) and before the first one in ip mode.
    fn start_delay_bounds(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (-DRIVE_CYCLE_S, START_DELAY_MAX_S);
        for l in self.live.values() {
            let r = &l.rec;
            for k in 0..r.t.len().min(l.ip_active.len()) {
                if r.t[k] < 0.0 {
                    continue;
                }
                if l.ip_active[k] {
                    hi = hi.min(r.received[k]);
                    break;
                }
                lo = lo.max(r.t[k] - DRIVE_CYCLE_S);
            }
        }
        (lo, hi.max(lo))
    }

    /// The fitted start delay and each drive's worst error at it (input units).
    fn fit_tracking(&self) -> Option<(f64, Vec<f64>)> {
        self.motion_start?;
        let plan = &self.motion.plan;
        let until = self.quick_stop_at.map_or(f64::INFINITY, |q| self.t_rel(q));
        let series: Vec<Series> = self
            .live
            .values()
            .map(|l| {
                let a = &self.cfg.axes[l.axis];
                Series {
                    input: a.input,
                    scale: crate::motion::turns_per_unit(a) * a.counts_per_rev,
                    tol: a.tracking_tolerance().max(1e-9),
                    t: &l.rec.t,
                    rx: &l.rec.received,
                    q: &l.rec.position,
                    until,
                }
            })
            .collect();
        let (lo, hi) = self.start_delay_bounds();
        let score = |d: f64| {
            series
                .iter()
                .map(|s| s.worst(plan, d) * s.scale / s.tol)
                .fold(0.0f64, f64::max)
        };
        // Coarse grid (0.5 ms), then refine around the best (0.05 ms).
        let grid = |a: f64, b: f64, step: f64| {
            let n = ((b - a) / step).ceil().max(0.0) as usize;
            (0..=n).map(move |i| (a + i as f64 * step).min(b))
        };
        let best = |it: &mut dyn Iterator<Item = f64>| {
            it.map(|d| (d, score(d)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map(|x| x.0)
                .unwrap_or(0.0)
        };
        let coarse = best(&mut grid(lo, hi, 0.0005));
        let fine = best(&mut grid(
            (coarse - 0.0005).max(lo),
            (coarse + 0.0005).min(hi),
            0.00005,
        ));
        Some((fine, series.iter().map(|s| s.worst(plan, fine)).collect()))
    }

    /// Builds the record: events, per-drive samples and tracking.
    pub(super) fn into_record(
        mut self,
        status: Outcome,
        cause: Option<String>,
        quick_stop: Option<QuickStop>,
        plan_sha256: Option<String>,
    ) -> ExecutionRecord {
        let plan = &self.motion.plan;
        let fit = self.fit_tracking();
        let until = self.quick_stop_at.map_or(f64::INFINITY, |q| self.t_rel(q));
        if let Some((d, worst)) = &fit {
            let mut beyond = Vec::new();
            for (l, w) in self.live.values_mut().zip(worst) {
                let a = &self.cfg.axes[l.axis];
                let scale = crate::motion::turns_per_unit(a) * a.counts_per_rev;
                l.rec.drive_start_delay = Some(*d);
                l.rec.max_tracking_error_window_counts = w * scale;
                // The drive's own figure: |0x20F4| while it interpolated, before a quick stop.
                let r = &l.rec;
                let n = r.following_error_counts.len();
                let own = (n == r.t.len()).then(|| {
                    (0..n)
                        .filter(|&k| {
                            l.ip_active.get(k).copied().unwrap_or(false) && r.t[k] <= until
                        })
                        .map(|k| r.following_error_counts[k].unsigned_abs() as f64)
                        .fold(0.0f64, f64::max)
                });
                let counts = own.unwrap_or(w * scale);
                l.rec.max_tracking_error_counts = counts;
                l.rec.max_tracking_error = counts / scale;
                l.rec.tracking_tolerance_counts = a.tracking_tolerance();
                // For comparison: against the agent's clock at the SYNC time alone.
                let mut at_sync = 0.0f64;
                for k in 0..l.rec.t.len() {
                    let t = l.rec.t[k];
                    if (0.0..=plan.duration().min(until)).contains(&t) {
                        let e = (l.rec.position[k] - plan.position_at(a.input, t)).abs();
                        at_sync = at_sync.max(e * scale);
                    }
                }
                l.rec.max_tracking_error_at_sync_counts = at_sync;
                if counts > a.tracking_tolerance() {
                    beyond.push(format!(
                        "{} {:.1} qc > {} qc",
                        a.input.name(),
                        counts,
                        a.tracking_tolerance()
                    ));
                }
            }
            let detail = format!(
                "drives' plan clock started {:.2} ms after the agent's t = 0 (fitted within the \
                 drives' ip-mode bits); {}",
                d * 1e3,
                if beyond.is_empty() {
                    "every axis within its tracking tolerance".to_string()
                } else {
                    format!("beyond tolerance: {}", beyond.join(", "))
                }
            );
            self.event("drive_clock", None, detail);
        }
        let events = self
            .events_log
            .iter()
            .map(|(at, k, n, d)| Event {
                t: self.t_rel(*at),
                kind: k.clone(),
                node: *n,
                detail: d.clone(),
            })
            .collect();
        ExecutionRecord {
            status,
            cause,
            rig: self.cfg.rig.clone(),
            plan_sha256,
            sample_period: Some(self.motion.period_ms as f64 / 1000.0),
            events,
            drives: std::mem::take(&mut self.live)
                .into_values()
                .map(|l| l.rec)
                .collect(),
            quick_stop,
            execution_id: None,
        }
    }
}
