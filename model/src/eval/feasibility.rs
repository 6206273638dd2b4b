//! Feasibility of a trajectory (model/docs/MODEL.md §3, §4, §7): where it meets a singularity, leaves a
//! carriage's travel or asks a drive for more current than it gives.
//!
//! [`SingularityTracker`] is the one definition of "singular" along a task: a sign change of
//! det A or of sin(βᵢ − θᵢ) between consecutive evaluated samples, or a sample beyond the
//! settings' thresholds (κ(A′) > `max_condition`, |sin(βᵢ − θᵢ)| < `min_serial_sine`). The cost
//! pass stops at the first singular sample; the plan records each kind once, as a
//! [`Violation`], through [`Feasibility`].

use crate::plan::{Violation, ViolationKind};
use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

use super::sample::{Sample, SampleIssue};

/// A sample beyond the settings' thresholds, without regard to its neighbours: κ(A′) above
/// `max_condition`, or some |sin(βᵢ − θᵢ)| below `min_serial_sine` (or NaN).
pub fn near_singular(s: &Sample, settings: &Settings) -> bool {
    s.cond_a > settings.max_condition || (0..3).any(|i| serial_near(s, settings, i))
}

/// |sin(βᵢ − θᵢ)| below `min_serial_sine`, NaN counting as below.
fn serial_near(s: &Sample, settings: &Settings, i: usize) -> bool {
    sine_near(s.kin.chains[i].sin_bt, settings)
}

/// |sin(βᵢ − θᵢ)| = |`sin_bt`| below `min_serial_sine`, NaN counting as below.
fn sine_near(sin_bt: f64, settings: &Settings) -> bool {
    let sb = sin_bt.abs();
    sb < settings.min_serial_sine || sb.is_nan()
}

/// How a sample is parallel-singular.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParallelCause {
    /// det A changed sign since the previous evaluated sample.
    SignChange,
    /// κ(A′) exceeds `max_condition`.
    Conditioning,
}

/// The singularities of one sample, as the [`SingularityTracker`] classified it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Singular {
    /// Parallel (type II) singularity, and why (a sign change takes precedence).
    pub parallel: Option<ParallelCause>,
    /// Serial (type I) singularity of chain i (0-based): sin(βᵢ − θᵢ) changed sign, or its
    /// magnitude is below `min_serial_sine`.
    pub serial: [bool; 3],
}

impl Singular {
    /// Whether the sample is singular in any way.
    pub fn any(&self) -> bool {
        self.parallel.is_some() || self.serial.iter().any(|x| *x)
    }
}

/// Signs of det A and sin(βᵢ − θᵢ) at the previous evaluated sample; sign changes between
/// consecutive samples mark a singularity crossed in between. Fixed-size, allocation-free.
#[derive(Debug, Clone, Copy, Default)]
pub struct SingularityTracker {
    previous: Option<(f64, [f64; 3])>,
}

impl SingularityTracker {
    /// A tracker that has seen no sample yet.
    pub fn new() -> Self {
        SingularityTracker::default()
    }

    /// Classify `s`, the next evaluated sample along the task, and remember its signs.
    pub fn observe(&mut self, s: &Sample, settings: &Settings) -> Singular {
        let sin_bt = [
            s.kin.chains[0].sin_bt,
            s.kin.chains[1].sin_bt,
            s.kin.chains[2].sin_bt,
        ];
        self.observe_values(s.kin.det_a, sin_bt, s.cond_a, settings)
    }

    /// [`Self::observe`] given the sample's det A, sin(βᵢ − θᵢ) and κ(A′) alone (what it reads).
    pub fn observe_values(
        &mut self,
        det_a: f64,
        sin_bt: [f64; 3],
        cond_a: f64,
        settings: &Settings,
    ) -> Singular {
        let (par, ser) = match self.previous {
            None => (false, [false; 3]),
            Some((prev_det, prev)) => (
                prev_det * det_a < 0.0,
                [
                    prev[0] * sin_bt[0] < 0.0,
                    prev[1] * sin_bt[1] < 0.0,
                    prev[2] * sin_bt[2] < 0.0,
                ],
            ),
        };
        self.previous = Some((det_a, sin_bt));
        let parallel = if par {
            Some(ParallelCause::SignChange)
        } else if cond_a > settings.max_condition {
            Some(ParallelCause::Conditioning)
        } else {
            None
        };
        let mut serial = [false; 3];
        for i in 0..3 {
            serial[i] = ser[i] || sine_near(sin_bt[i], settings);
        }
        Singular { parallel, serial }
    }
}

/// The violations of a plan being filled sample by sample: each kind is recorded once per chain
/// (or once for the machine), at the first sample where it happens.
#[derive(Debug, Clone, Default)]
pub struct Feasibility {
    tracker: SingularityTracker,
    violations: Vec<Violation>,
    /// Some sample is singular, unreachable or outside the travel (the cost is then −∞).
    singular: bool,
    zeta_flagged: [bool; 3],
    unreachable_flagged: [bool; 3],
    serial_flagged: [bool; 3],
    parallel_flagged: bool,
}

impl Feasibility {
    /// Nothing seen yet.
    pub fn new() -> Self {
        Feasibility::default()
    }

    /// The violations, in the order found, and whether some sample was singular.
    pub fn finish(self) -> (Vec<Violation>, bool) {
        (self.violations, self.singular)
    }

    /// Carriage travel at sample `k` (time `t`, s): ζᵢ must lie strictly inside
    /// (ζ_min, ζ_max) (m).
    pub fn check_travel(&mut self, robot: &Robot, k: usize, t: f64, z: &[f64; 3]) {
        for i in 0..3 {
            let ch = &robot.chains[i];
            let inside = z[i] > ch.zeta_min && z[i] < ch.zeta_max;
            if !inside && !self.zeta_flagged[i] {
                self.zeta_flagged[i] = true;
                self.singular = true;
                let limit = if z[i] >= ch.zeta_max {
                    ch.zeta_max
                } else {
                    ch.zeta_min
                };
                self.violations.push(Violation {
                    kind: ViolationKind::ZetaLimit,
                    sample: Some(k),
                    t: Some(t),
                    chain: Some(i + 1),
                    input: Some(4 + i),
                    value: z[i],
                    limit,
                    excess: Some((z[i] - limit).abs()),
                    message: format!(
                        "carriage {} at {:.6} m reaches its travel limit {} m at sample {k} (t = {t:.4} s)",
                        i + 1,
                        z[i],
                        limit
                    ),
                });
            }
        }
    }

    /// A sample with no quantities (unreachable, or A or a W exactly singular) at pose `pose`.
    pub fn sample_issue(&mut self, issue: SampleIssue, k: usize, t: f64, pose: &[f64; 3]) {
        self.singular = true;
        let first = match issue {
            SampleIssue::Unreachable(u) => {
                !std::mem::replace(&mut self.unreachable_flagged[u.chain], true)
            }
            SampleIssue::SingularA => !std::mem::replace(&mut self.parallel_flagged, true),
            SampleIssue::SingularW(i) => !std::mem::replace(&mut self.serial_flagged[i], true),
        };
        if first {
            self.violations.push(issue_violation(issue, k, t, pose));
        }
    }

    /// Singularities of sample `k` (see [`SingularityTracker::observe`]).
    pub fn check_singularities(&mut self, s: &Sample, settings: &Settings, k: usize, t: f64) {
        let found = self.tracker.observe(s, settings);
        if let Some(cause) = found.parallel {
            if !self.parallel_flagged {
                self.parallel_flagged = true;
                let (value, limit, excess, why) = match cause {
                    ParallelCause::SignChange => {
                        (s.kin.det_a, 0.0, None, "det A changes sign".to_string())
                    }
                    ParallelCause::Conditioning => (
                        s.cond_a,
                        settings.max_condition,
                        Some(s.cond_a - settings.max_condition),
                        format!("κ(A′) = {:.1} exceeds max_condition", s.cond_a),
                    ),
                };
                self.violations.push(Violation {
                    kind: ViolationKind::ParallelSingularity,
                    sample: Some(k),
                    t: Some(t),
                    chain: None,
                    input: None,
                    value,
                    limit,
                    excess,
                    message: format!(
                        "parallel (type II) singularity at sample {k} (t = {t:.4} s): {why}"
                    ),
                });
            }
        }
        for i in 0..3 {
            let sb = s.kin.chains[i].sin_bt;
            if found.serial[i] && !self.serial_flagged[i] {
                self.serial_flagged[i] = true;
                self.violations.push(Violation {
                    kind: ViolationKind::SerialSingularity,
                    sample: Some(k),
                    t: Some(t),
                    chain: Some(i + 1),
                    input: None,
                    value: sb,
                    limit: settings.min_serial_sine,
                    excess: (sb.abs() < settings.min_serial_sine)
                        .then(|| settings.min_serial_sine - sb.abs()),
                    message: format!(
                        "serial (type I) singularity of chain {} at sample {k} (t = {t:.4} s): sin(β − θ) = {sb:.3e}",
                        i + 1
                    ),
                });
            }
        }
        self.singular |= found.any();
    }

    /// Drive current limits of input `j` (0-based: θ₁..θ₃, ζ₁..ζ₃): `peak` = (largest |I| (A),
    /// its sample), `rms` (A) over the task.
    pub fn check_current(
        &mut self,
        robot: &Robot,
        task: &Task,
        j: usize,
        peak: (f64, usize),
        rms: f64,
    ) {
        let (chain, act, name) = if j < 3 {
            (j, &robot.chains[j].revolute, "θ")
        } else {
            (j - 3, &robot.chains[j - 3].prismatic, "ζ")
        };
        if peak.0 > act.current_peak {
            let k = peak.1;
            self.violations.push(Violation {
                kind: ViolationKind::CurrentPeak,
                sample: Some(k),
                t: Some(task.time(k)),
                chain: Some(chain + 1),
                input: Some(j + 1),
                value: peak.0,
                limit: act.current_peak,
                excess: Some(peak.0 - act.current_peak),
                message: format!(
                    "motor {name}{} needs {:.2} A at sample {k}, above its peak limit {} A",
                    chain + 1,
                    peak.0,
                    act.current_peak
                ),
            });
        }
        if rms > act.current_continuous {
            self.violations.push(Violation {
                kind: ViolationKind::CurrentContinuous,
                sample: None,
                t: None,
                chain: Some(chain + 1),
                input: Some(j + 1),
                value: rms,
                limit: act.current_continuous,
                excess: Some(rms - act.current_continuous),
                message: format!(
                    "motor {name}{} needs {:.2} A RMS over the task, above its continuous limit {} A",
                    chain + 1,
                    rms,
                    act.current_continuous
                ),
            });
        }
    }
}

impl Feasibility {
    /// Rate and acceleration limits of input `j` (0-based: θ₁..θ₃, ζ₁..ζ₃): `peaks` = the
    /// largest |q̇| and |q̈| over the task and their samples.
    pub fn check_rates(&mut self, robot: &Robot, task: &Task, j: usize, peaks: [(f64, usize); 2]) {
        let (chain, act, name, unit) = if j < 3 {
            (j, &robot.chains[j].revolute, "θ", "rad")
        } else {
            (j - 3, &robot.chains[j - 3].prismatic, "ζ", "m")
        };
        for (kind, (value, k), limit, what, per) in [
            (
                ViolationKind::RateLimit,
                peaks[0],
                act.velocity_max,
                "rate",
                "/s",
            ),
            (
                ViolationKind::AccelerationLimit,
                peaks[1],
                act.acceleration_max,
                "acceleration",
                "/s²",
            ),
        ] {
            if value > limit {
                self.violations.push(Violation {
                    kind,
                    sample: Some(k),
                    t: Some(task.time(k)),
                    chain: Some(chain + 1),
                    input: Some(j + 1),
                    value,
                    limit,
                    excess: Some(value - limit),
                    message: format!(
                        "{name}{} needs a {what} of {value:.4} {unit}{per} at sample {k}, above its limit {limit} {unit}{per}",
                        chain + 1
                    ),
                });
            }
        }
    }
}

fn issue_violation(issue: SampleIssue, k: usize, t: f64, pose: &[f64; 3]) -> Violation {
    match issue {
        SampleIssue::Unreachable(u) => Violation {
            kind: ViolationKind::Unreachable,
            sample: Some(k),
            t: Some(t),
            chain: Some(u.chain + 1),
            input: None,
            value: u.d,
            limit: u.limit,
            excess: Some((u.d - u.limit).abs()),
            message: format!(
                "chain {} cannot reach pose [{:.4}, {:.4}, {:.4}] at sample {k} (t = {t:.4} s): |C − A| = {:.4} m, limit {:.4} m (off by {:.4} m)",
                u.chain + 1,
                pose[0],
                pose[1],
                pose[2],
                u.d,
                u.limit,
                (u.d - u.limit).abs()
            ),
        },
        SampleIssue::SingularA => Violation {
            kind: ViolationKind::ParallelSingularity,
            sample: Some(k),
            t: Some(t),
            chain: None,
            input: None,
            value: 0.0,
            limit: 0.0,
            excess: None,
            message: format!("parallel (type II) singularity at sample {k} (t = {t:.4} s): A is not invertible"),
        },
        SampleIssue::SingularW(i) => Violation {
            kind: ViolationKind::SerialSingularity,
            sample: Some(k),
            t: Some(t),
            chain: Some(i + 1),
            input: None,
            value: 0.0,
            limit: 0.0,
            excess: None,
            message: format!("serial (type I) singularity of chain {} at sample {k} (t = {t:.4} s): links aligned", i + 1),
        },
    }
}
