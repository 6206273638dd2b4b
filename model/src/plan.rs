//! The result of planning or evaluating: the plan, its violations and its solver report.
//!
//! This is the JSON contract of `service/docs/INTERFACE.md` ("Result: a plan"). Per-sample arrays have one row
//! per sample t₀..t_N. Numbers that are undefined (a sample that is unreachable, a cost of −∞) are
//! stored as NaN / −∞ internally and written as JSON `null`: a plan never contains NaN text.

use serde::{Deserialize, Serialize};

use crate::rows::Rows;

/// Which strategy produced a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// 3RRR baseline: every carriage locked at `zeta_lock`.
    NonRedundant,
    /// Quintic carriage motion, six end values optimised globally.
    DirectGlobal,
    /// Gradient projection along the task.
    Local,
    /// Local scheme, then box-constrained DDP smoothing per carriage.
    TwoStage,
    /// Every strategy above, in one budget; the best plan by Deb's rules (feasible first,
    /// then by cost). The plan names the winner; its solver report lists every candidate.
    Auto,
    /// Not a redundancy resolution: carriages that excite the friction and inertial parameters
    /// on the given task, within every limit, for identification (model/docs/MODEL.md §11).
    Excitation,
}

impl Strategy {
    /// All strategies, in the order of model/docs/MODEL.md §6.
    pub const ALL: [Strategy; 4] = [
        Strategy::NonRedundant,
        Strategy::DirectGlobal,
        Strategy::Local,
        Strategy::TwoStage,
    ];

    /// The wire name (`"two_stage"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Strategy::NonRedundant => "non_redundant",
            Strategy::DirectGlobal => "direct_global",
            Strategy::Local => "local",
            Strategy::TwoStage => "two_stage",
            Strategy::Auto => "auto",
            Strategy::Excitation => "excitation",
        }
    }
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Strategy::ALL
            .into_iter()
            .chain([Strategy::Auto, Strategy::Excitation])
            .find(|x| x.as_str() == s)
            .ok_or_else(|| {
                format!("unknown strategy {s:?}; expected one of non_redundant, direct_global, local, two_stage, auto, excitation")
            })
    }
}

/// Kind of a feasibility violation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// Chain cannot close: |l2 − l3| ≤ dᵢ ≤ l2 + l3 fails (`value` = dᵢ, `limit` = the bound crossed).
    Unreachable,
    /// det A changes sign between samples, or κ(A′) > `max_condition` (`value` = κ(A′) or det A).
    ParallelSingularity,
    /// sin(βᵢ − θᵢ) changes sign between samples, or |sin(βᵢ − θᵢ)| < `min_serial_sine`.
    SerialSingularity,
    /// A carriage outside [ζ_min, ζ_max] (`value` = ζ, `limit` = the bound), m.
    ZetaLimit,
    /// |predicted current| above the drive's peak limit at a sample (A).
    CurrentPeak,
    /// RMS predicted current over the task above the drive's continuous limit (A).
    CurrentContinuous,
    /// |joint rate| above the drive's `velocity_max` (rad/s or m/s, at the sample of the
    /// maximum).
    RateLimit,
    /// |joint acceleration| above the drive's `acceleration_max` (rad/s² or m/s², at the sample
    /// of the maximum).
    AccelerationLimit,
}

/// One reason a plan is infeasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Violation {
    /// What is violated.
    pub kind: ViolationKind,
    /// Sample index (0-based) where it happens; absent for whole-task limits (continuous current).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample: Option<usize>,
    /// Time of that sample (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// Chain number, 1..=3, for kinematic violations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<usize>,
    /// Input number, 1..=n (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃), for actuator violations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<usize>,
    /// The offending value (units of the kind).
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub value: f64,
    /// The limit it violates (units of the kind).
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub limit: f64,
    /// The margin by which it is violated, ≥ 0, in the units of the kind: |value − limit|
    /// for currents (A), travel (m), reach (m), conditioning (κ(A′) − `max_condition`) and the
    /// serial threshold; absent where a sign change is the violation (a singularity crossed
    /// between samples, or met exactly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excess: Option<f64>,
    /// Human-readable sentence: what, where, by how much.
    pub message: String,
}

/// How a solver (or one stage of it) ended. Non-convergence is a result, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SolverStatus {
    /// Tolerances met.
    Converged,
    /// Stopped by the iteration cap before the tolerances were met.
    MaxIterations,
    /// Stopped by the evaluation budget before the tolerances were met.
    MaxEvaluations,
    /// No further progress possible (line search failed, step too small, sub-step cap hit).
    Stalled,
    /// The search found no plan within every limit: the plan returned is the one that violates
    /// least (its `violations` give each limit, input, sample and margin).
    NoFeasiblePoint,
    /// Nothing to solve: the trajectory was given (evaluation, non-redundant baseline).
    Evaluated,
    /// Stopped by the caller's time limit (the service's per-job `job_time_limit_s`) before the
    /// tolerances were met: the plan is the best found so far, not converged.
    TimeLimit,
}

/// Report of one stage of a two-stage solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct StageReport {
    /// How the stage ended.
    pub status: SolverStatus,
    /// Iterations (stage 1: samples integrated; stage 2: DDP iterations, max over carriages).
    pub iterations: u64,
    /// Objective evaluations (stage 1: φ_local evaluations; stage 2: cost evaluations).
    pub evaluations: u64,
    /// Wall time of the stage (s).
    pub wall_time_s: f64,
    /// Stage 1 only: integration sub-steps in total.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substeps: Option<u64>,
    /// Free text (e.g. which carriage stalled).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
}

/// Solver report carried by every plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SolverReport {
    /// Overall status (two-stage: the worse of its stages).
    pub status: SolverStatus,
    /// Iterations of the outer method.
    pub iterations: u64,
    /// Objective evaluations in total.
    pub evaluations: u64,
    /// Wall time of the whole solve, including the final evaluation (s).
    pub wall_time_s: f64,
    /// Local and two-stage: integration sub-steps in total.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substeps: Option<u64>,
    /// Direct global: the optimum [ζ₁ᴵ, ζ₂ᴵ, ζ₃ᴵ, ζ₁ᶠ, ζ₂ᶠ, ζ₃ᶠ] (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<Vec<f64>>,
    /// Two-stage: stage 1 (local scheme).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage1: Option<StageReport>,
    /// Two-stage: stage 2 (box-DDP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stage2: Option<StageReport>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// `auto` only: every strategy it ran, in order, and how each plan ranked; the plan is
    /// the winner's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub candidates: Option<Vec<Candidate>>,
}

/// One strategy's plan as `auto` weighed it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Candidate {
    /// `non_redundant`, `direct_global`, `local` or `two_stage`.
    pub strategy: String,
    /// Within every limit.
    pub feasible: bool,
    /// Its cost φ; null (−∞) where a sample is singular or unreachable.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub cost: f64,
    /// Its violation measure V (model/docs/MODEL.md §9), 0 when feasible.
    pub violation: f64,
    /// Its solver status.
    pub status: SolverStatus,
    /// Whether it is the plan returned.
    pub chosen: bool,
}

impl SolverReport {
    /// Report for a plan that needed no solve.
    pub fn evaluated(wall_time_s: f64) -> Self {
        SolverReport {
            status: SolverStatus::Evaluated,
            iterations: 0,
            evaluations: 1,
            wall_time_s,
            substeps: None,
            x: None,
            stage1: None,
            stage2: None,
            message: None,
            candidates: None,
        }
    }
}

/// Per-sample metric traces (model/docs/MODEL.md §5), one value per sample; `null` where undefined.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MetricTraces {
    /// φ1 = −κ(A′).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub phi1: Vec<f64>,
    /// φ2: workspace-boundary distance term.
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub phi2: Vec<f64>,
    /// φ3: carriage travel barrier.
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub phi3: Vec<f64>,
    /// φ4: carriage-to-platform distance term.
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub phi4: Vec<f64>,
    /// φ5 = 1/σ_max(T M J⁺).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub phi5: Vec<f64>,
    /// κ(J), the condition number of the 3×n Jacobian J = A⁻¹B (Kotlarski et al.'s index).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub cond_j: Vec<f64>,
    /// det A (m³·…; sign changes mark parallel singularities).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub det_a: Vec<f64>,
}

/// The task-level aggregates that enter the cost (model/docs/MODEL.md §5): means of φ1..φ5, and φ6.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MetricSummary {
    /// Mean of φ1 over the samples (null if −∞).
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi1: f64,
    /// Mean of φ2.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi2: f64,
    /// Mean of φ3.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi3: f64,
    /// Mean of φ4.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi4: f64,
    /// Mean of φ5.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi5: f64,
    /// φ6 = −max |τ| over samples and inputs.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi6: f64,
    /// Worst (largest) κ(A′) over the task.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub max_cond_a: f64,
    /// Largest |current| (mechanism + rotor) per input over the task (A).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub max_current: Vec<f64>,
    /// RMS current (mechanism + rotor) per input over the task (A).
    #[serde(deserialize_with = "crate::num::de_vec")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Option<f64>>, required = true))]
    pub rms_current: Vec<f64>,
}

/// A plan: the carriage trajectory chosen by a strategy (or given), everything it implies, and
/// how it was found. Shapes: N+1 samples; n = 6 inputs (θ₁..θ₃, ζ₁..ζ₃) or 3 for `non_redundant`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Plan {
    /// `non_redundant`, `direct_global`, `local`, `two_stage`, or `evaluation`.
    pub strategy: String,
    /// The robot's `name`, echoed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_name: Option<String>,
    /// The task's `name`, echoed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task_name: Option<String>,
    /// No sample unreachable or singular, and every limit respected.
    pub feasible: bool,
    /// Why not feasible (empty when feasible).
    pub violations: Vec<Violation>,
    /// Sample period Δt (s).
    pub sample_period: f64,
    /// Sample times (s), `[N+1]`.
    pub t: Vec<f64>,
    /// Platform pose [x (m), y (m), α (rad)], `[N+1][3]`.
    pub pose: Vec<[f64; 3]>,
    /// Platform velocity [ẋ, ẏ, α̇], `[N+1][3]`.
    pub pose_dot: Vec<[f64; 3]>,
    /// Platform acceleration [ẍ, ÿ, α̈], `[N+1][3]`.
    pub pose_ddot: Vec<[f64; 3]>,
    /// Active revolute angles θ (rad), `[N+1][3]`; null at unreachable samples.
    #[serde(deserialize_with = "crate::num::de_rows")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub theta: Vec<[f64; 3]>,
    /// θ̇ (rad/s), `[N+1][3]`.
    #[serde(deserialize_with = "crate::num::de_rows")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub theta_dot: Vec<[f64; 3]>,
    /// θ̈ (rad/s²), `[N+1][3]`.
    #[serde(deserialize_with = "crate::num::de_rows")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub theta_ddot: Vec<[f64; 3]>,
    /// Carriage positions ζ (m), `[N+1][3]`; the locked values for `non_redundant`.
    pub zeta: Vec<[f64; 3]>,
    /// ζ̇ (m/s), `[N+1][3]`.
    pub zeta_dot: Vec<[f64; 3]>,
    /// ζ̈ (m/s²), `[N+1][3]`.
    pub zeta_ddot: Vec<[f64; 3]>,
    /// Passive absolute angles β of link 2 (rad), `[N+1][3]`.
    #[serde(deserialize_with = "crate::num::de_rows")]
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub beta: Vec<[f64; 3]>,
    /// Metric traces.
    pub metrics: MetricTraces,
    /// Task aggregates of the metrics and currents.
    pub summary: MetricSummary,
    /// φ6 = −max |τ| over the task (N·m); null when undefined.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub phi6: f64,
    /// Weighted cost φ = Σ c_k φ_k (model/docs/MODEL.md §5); null (−∞) when a sample is singular or unreachable.
    #[serde(deserialize_with = "crate::num::de_f64")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<f64>, required = true))]
    pub cost: f64,
    /// Actuator torques τ = T·τ_g (N·m), `[N+1][n]`.
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub torque: Rows,
    /// Predicted motor currents, mechanism part (A), `[N+1][n]`.
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub current: Rows,
    /// Predicted motor currents, rotor-inertia part (A), `[N+1][n]`.
    #[cfg_attr(feature = "openapi", schema(value_type = Vec<Vec<Option<f64>>>, required = true))]
    pub current_rotor: Rows,
    /// Predicted friction currents coulomb·tanh(q̇/v_s) + viscous·q̇ (A), `[N+1][n]`
    /// (model/docs/MODEL.md §4); present when the robot has friction and
    /// `settings.include_friction`. The checked current of a sample is `current` (+
    /// `current_rotor` where `current_check` is `total`) + `current_friction`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "openapi", schema(value_type = Option<Vec<Vec<Option<f64>>>>))]
    pub current_friction: Option<Rows>,
    /// Two-stage only: the stage-1 reference ζᴿ (m), `[N+1][3]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_zeta: Option<Vec<[f64; 3]>>,
    /// How the plan was found.
    pub solver: SolverReport,
}

impl Plan {
    /// The plan's carriage trajectory (ζ, ζ̇, ζ̈ per sample), e.g. to evaluate it again with
    /// another robot or to build on it.
    pub fn carriage(&self) -> crate::Carriage {
        crate::Carriage {
            zeta: self.zeta.clone(),
            zeta_dot: self.zeta_dot.clone(),
            zeta_ddot: self.zeta_ddot.clone(),
        }
    }

    /// The violation measure V of this plan (model/docs/MODEL.md §9), from its violations: 0
    /// when feasible; the sum of the current excesses relative to their limits; or, where a
    /// sample is singular, unreachable or outside the travel,
    /// [`crate::eval::SINGULAR_VIOLATION`] × (1 + the fraction of the task after the first such
    /// sample). The measure the strategies rank plans by.
    pub fn violation_measure(&self) -> f64 {
        let n = self.t.len().max(2);
        let mut current = 0.0;
        let mut first_singular: Option<usize> = None;
        for v in &self.violations {
            match v.kind {
                ViolationKind::CurrentPeak
                | ViolationKind::CurrentContinuous
                | ViolationKind::RateLimit
                | ViolationKind::AccelerationLimit => {
                    current += (v.value / v.limit - 1.0).max(0.0);
                }
                _ => {
                    let k = v.sample.unwrap_or(0);
                    first_singular = Some(first_singular.map_or(k, |f| f.min(k)));
                }
            }
        }
        match first_singular {
            Some(k) => crate::eval::Score::singular(k, n).violation,
            None if current.is_nan() => crate::eval::SINGULAR_VIOLATION,
            None => current,
        }
    }

    /// The plan's cost and violation measure, to rank plans by Deb's rules
    /// ([`crate::eval::Score::at_least`]).
    pub fn score(&self) -> crate::eval::Score {
        crate::eval::Score {
            cost: self.cost,
            violation: if self.feasible {
                0.0
            } else {
                self.violation_measure().max(f64::MIN_POSITIVE)
            },
        }
    }
}
