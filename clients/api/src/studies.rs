//! Weight studies: the request and response shapes of `/v1/studies`.
//!
//! Why it exists: the paper leaves open which cost weights to use; a study plans one task for
//! every point of a weight design (a full grid, or a seeded Latin hypercube) and every requested
//! strategy, as ordinary child jobs, and tabulates what came out (feasibility, peak currents,
//! worst conditioning, mean metrics, cost) with the Pareto front of peak current against worst
//! conditioning. These types are shared by the service and its Rust clients.

use std::collections::BTreeMap;

use redres_model::settings::Weights;
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

use crate::{JobStatus, RobotSpec, SettingsSpec, Strategy, TaskSpec};

/// Values of each weight for a full-grid design. An absent weight keeps the value of the
/// request's `settings.weights` (or the default); the grid is the Cartesian product of the given
/// lists, in the order c1 (slowest) … c6 (fastest).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"c1": [0.01, 0.02, 0.05], "c2": [0.5, 0.95]}))]
pub struct GridDesign {
    /// Values of c1 (each finite, ≥ 0; 1 to 1 000 values).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c1: Option<Vec<f64>>,
    /// Values of c2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c2: Option<Vec<f64>>,
    /// Values of c3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c3: Option<Vec<f64>>,
    /// Values of c4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c4: Option<Vec<f64>>,
    /// Values of c5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c5: Option<Vec<f64>>,
    /// Values of c6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c6: Option<Vec<f64>>,
}

/// Ranges `[low, high]` of each weight for a Latin-hypercube design. An absent weight keeps the
/// value of the request's `settings.weights` (or the default).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"c1": [0.0, 0.1], "c6": [0.0, 0.01]}))]
pub struct WeightRanges {
    /// Range of c1 (finite, 0 ≤ low ≤ high).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c1: Option<[f64; 2]>,
    /// Range of c2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c2: Option<[f64; 2]>,
    /// Range of c3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c3: Option<[f64; 2]>,
    /// Range of c4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c4: Option<[f64; 2]>,
    /// Range of c5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c5: Option<[f64; 2]>,
    /// Range of c6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 2, max_items = 2)]
    pub c6: Option<[f64; 2]>,
}

/// A Latin hypercube of `points` points over `ranges`: each range is cut into `points` equal
/// strata and every stratum of every weight is used exactly once; the pairing of strata and the
/// position inside each stratum come from `seed` (same seed, same points).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"points": 16, "seed": 1, "ranges": {"c1": [0.0, 0.1], "c6": [0.0, 0.01]}}))]
pub struct LatinHypercubeDesign {
    /// Number of design points, ≥ 1 (and at most the service's `max_study_jobs` with the
    /// strategies).
    #[schema(minimum = 1)]
    pub points: u32,
    /// Seed of the sampler (ChaCha8).
    #[serde(default)]
    pub seed: u64,
    /// The weights that vary, with their ranges.
    pub ranges: WeightRanges,
}

/// How the weight points of a study are chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[schema(example = json!({"grid": {"c1": [0.01, 0.02, 0.05], "c2": [0.5, 0.95]}}))]
pub enum WeightDesign {
    /// Full grid: the Cartesian product of per-weight value lists.
    Grid(GridDesign),
    /// Latin hypercube of N points over per-weight ranges (seeded, reproducible).
    LatinHypercube(LatinHypercubeDesign),
}

/// `POST /v1/studies`: plan one task for every weight point × strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "name": "c1 vs c2",
    "task": {"sample_period": 0.005, "waypoints": [
        {"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}]},
    "strategies": ["direct_global"],
    "design": {"grid": {"c1": [0.01, 0.02, 0.04], "c2": [0.5, 0.95]}}
}))]
pub struct SubmitStudy {
    /// A label (at most 200 characters), echoed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The robot; absent = the service's default robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotSpec>,
    /// The platform trajectory (one task for the whole study).
    pub task: TaskSpec,
    /// Strategies to run at every design point (1 to 4, no repeats).
    #[schema(min_items = 1, max_items = 4)]
    pub strategies: Vec<Strategy>,
    /// Base settings; every child job uses them with `weights` replaced by its design point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<SettingsSpec>,
    /// The weight design.
    pub design: WeightDesign,
}

/// Coarse state of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StudyStatus {
    /// Some child jobs are queued or running.
    Running,
    /// Every child job reached a terminal state.
    Done,
    /// Cancelled: queued children were cancelled; running ones may still finish.
    Cancelled,
    /// The store holds fewer child jobs than the study was created with (never expected:
    /// creation is one transaction); the study says so instead of pretending to be whole.
    Incomplete,
}

/// `202 Accepted` answer of `POST /v1/studies`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StudyAccepted {
    /// Study id (also in the `Location` header).
    pub id: Uuid,
    /// Design points.
    pub points: u32,
    /// Child jobs created (points × strategies).
    pub total_jobs: u32,
    /// State at the time of the answer.
    pub status: StudyStatus,
}

/// Children of a study per state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StudyProgress {
    /// Child jobs (points × strategies).
    pub total: u64,
    /// Child jobs in a terminal state.
    pub done: u64,
    /// Child jobs per state (every state present).
    pub by_status: BTreeMap<JobStatus, u64>,
}

/// A study as `GET /v1/studies/{id}` returns it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Study {
    /// Study id.
    pub id: Uuid,
    /// Its label.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Coarse state.
    pub status: StudyStatus,
    /// Strategies run at every point.
    pub strategies: Vec<Strategy>,
    /// The design as submitted.
    pub design: WeightDesign,
    /// Design points.
    pub points: u32,
    /// Child jobs created.
    pub total_jobs: u32,
    /// Progress of the children.
    pub progress: StudyProgress,
    /// Name of the submitting token.
    pub created_by: String,
    /// When it was accepted.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: OffsetDateTime,
    /// When it was cancelled.
    #[serde(
        default,
        with = "time::serde::rfc3339::option",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub cancelled_at: Option<OffsetDateTime>,
}

/// `GET /v1/studies`: one page, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StudyList {
    /// The studies of this page.
    pub items: Vec<Study>,
    /// Pass as `cursor` for the next page; absent on the last page.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next_cursor: Option<String>,
}

/// One child job of a study: its weights and what its plan scored. Numbers are null where the
/// job has no plan (not finished, failed, cancelled) or the value is undefined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StudyRow {
    /// Design point index (0-based; the same for every strategy at that point).
    pub point: u32,
    /// Strategy of this child.
    pub strategy: Strategy,
    /// The cost weights of this child.
    pub weights: Weights,
    /// The child job.
    pub job_id: Uuid,
    /// Its state.
    pub status: JobStatus,
    /// Whether its plan is feasible.
    pub feasible: Option<bool>,
    /// Peak |current| (mechanism + rotor) per motor over the task (A), 6 entries
    /// (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃); the carriage entries are null for `non_redundant` (locked).
    pub max_current: Vec<Option<f64>>,
    /// Largest entry of `max_current` (A): the x axis of the Pareto front.
    pub peak_current: Option<f64>,
    /// Worst (largest) κ(A′) over the task: the y axis of the Pareto front.
    pub worst_cond_a: Option<f64>,
    /// Means of φ1..φ5 over the samples, then φ6 (−max |τ|, N·m): 6 entries.
    pub metrics: Vec<Option<f64>>,
    /// The weighted cost φ of the plan.
    pub cost: Option<f64>,
    /// On the Pareto front (feasible, and no other feasible row is at least as good on both
    /// peak current and worst conditioning and better on one).
    pub pareto: bool,
    /// Why the job failed, for failed jobs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// `GET /v1/studies/{id}/results`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StudyResults {
    /// The study.
    pub study: Study,
    /// One row per child job, by point then strategy.
    pub rows: Vec<StudyRow>,
    /// Indices into `rows` of the Pareto front, by increasing peak current.
    pub pareto: Vec<u32>,
}
