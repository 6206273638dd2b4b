//! Evaluation of a carriage trajectory on a task: every per-sample quantity, the metric traces,
//! the aggregated cost and the feasibility report (the pinocchio "Data" half of the split).
//!
//! An [`Evaluator`] is a borrowed [`Robot`] and its [`Actuation`]; it holds no buffers. Each
//! sample's quantities are a fixed-size [`Sample`] (four samples': a [`lanes::LaneOut`]) on the
//! stack, so [`Evaluator::sample`],
//! [`Evaluator::local_phi`] and the cost pass [`Evaluator::cost`] allocate nothing and optimisers
//! can call them thousands of times (a counting-allocator test proves it).
//! [`Evaluator::plan`] allocates the [`crate::Plan`] it returns and fills it.
//!
//! - [`sample`]: the state at one sample (kinematics, rates, dynamics, currents, φ1..φ5).
//! - [`feasibility`]: the one singularity tracker (sign changes between samples and the
//!   thresholds of the settings), used by the cost pass and the plan alike, and the plan's
//!   violations.
//! - [`lanes`]: the same sample evaluation over four samples at once (structure of arrays,
//!   AVX where the CPU has it), bit for bit the scalar one; the cost pass and the plan of the
//!   redundant machine run on it and hand the samples where the scalar path branches back to
//!   [`sample`].
//! - [`grad`]: the same sample evaluation generic over dual numbers, for exact derivatives of
//!   φ_local and of the cost (the local scheme, `direct_global`'s refinement).
//! - [`report`]: the plan: per-sample traces and the task aggregates (means, φ6, cost, currents).

pub mod feasibility;
pub mod grad;
pub mod lanes;
pub mod report;
pub mod sample;

use crate::robot::Robot;
use crate::settings::Settings;
use crate::task::Task;

pub use feasibility::{Singular, SingularityTracker};

#[cfg(test)]
pub(crate) mod testing {
    //! Random sample states for the unit tests that compare two builds of one evaluation.

    /// A deterministic linear congruential generator.
    pub struct Lcg(pub u64);

    impl Lcg {
        /// Uniform in [lo, hi).
        pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }

        /// [X, Ẋ, Ẍ, ζ, ζ̇, ζ̈] around and a little beyond the default robot's workspace.
        pub fn state(&mut self) -> [[f64; 3]; 6] {
            let mut r = |lo: [f64; 3], hi: [f64; 3]| {
                [
                    self.range(lo[0], hi[0]),
                    self.range(lo[1], hi[1]),
                    self.range(lo[2], hi[2]),
                ]
            };
            [
                r([-0.05, -0.2, -0.4], [0.15, 0.05, 0.4]),
                r([-0.5, -0.5, -2.0], [0.5, 0.5, 2.0]),
                r([-5.0, -5.0, -20.0], [5.0, 5.0, 20.0]),
                r([-0.2; 3], [0.2; 3]),
                r([-0.5; 3], [0.5; 3]),
                r([-5.0; 3], [5.0; 3]),
            ]
        }
    }
}
pub use sample::{ChainPart, Sample, SampleIssue};

/// Which inputs drive the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Actuation {
    /// 3PRRR: six inputs θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃; the carriages follow the given ζ(t).
    Redundant,
    /// 3RRR baseline: three inputs θ₁, θ₂, θ₃; each carriage stands at the given ζ with
    /// ζ̇ = ζ̈ = 0 (travel limits are not checked: a locked carriage is where it was built).
    Locked,
}

impl Actuation {
    /// Number of inputs n: 6 or 3.
    pub fn inputs(self) -> usize {
        match self {
            Actuation::Redundant => 6,
            Actuation::Locked => 3,
        }
    }

    /// Whether the carriages are inputs (J is 3×6, BBᵀ includes the ζ columns).
    pub fn is_redundant(self) -> bool {
        self == Actuation::Redundant
    }
}

/// Evaluates trajectories for one robot under one [`Actuation`].
#[derive(Debug, Clone)]
pub struct Evaluator<'r> {
    robot: &'r Robot,
    actuation: Actuation,
}

impl<'r> Evaluator<'r> {
    /// An evaluator for `robot` under `actuation` (tasks of any length).
    pub fn new(robot: &'r Robot, actuation: Actuation) -> Self {
        Evaluator { robot, actuation }
    }

    /// The robot.
    pub fn robot(&self) -> &'r Robot {
        self.robot
    }

    /// The actuation.
    pub fn actuation(&self) -> Actuation {
        self.actuation
    }

    /// Number of inputs n (6 or 3).
    pub fn inputs(&self) -> usize {
        self.actuation.inputs()
    }

    /// Aggregated cost φ (model/docs/MODEL.md §5) of a trajectory given sample by sample through `zeta_at(k)
    /// → (ζ, ζ̇, ζ̈)`, visiting every `stride`-th sample (and the last), each exactly once and in
    /// order. −∞ when any visited sample is singular (see [`SingularityTracker`]: between visited
    /// samples), unreachable or outside the travel. Allocation-free. The current limits do not
    /// enter it: [`Self::score`] gives the cost with its violation measure.
    ///
    /// The redundant machine is evaluated [`lanes::W`] samples at a time ([`lanes`]), with the
    /// same value to the bit as [`Self::cost_scalar`].
    pub fn cost<F>(&self, task: &Task, settings: &Settings, stride: usize, zeta_at: F) -> f64
    where
        F: FnMut(usize) -> ([f64; 3], [f64; 3], [f64; 3]),
    {
        self.score(task, settings, stride, zeta_at).cost
    }

    /// The cost φ of [`Self::cost`] and the trajectory's violation measure V
    /// (model/docs/MODEL.md §9): 0 when every visited sample is regular, inside the travel and
    /// within every drive's peak and RMS current limits; else how far from feasible it is.
    /// Allocation-free.
    pub fn score<F>(&self, task: &Task, settings: &Settings, stride: usize, zeta_at: F) -> Score
    where
        F: FnMut(usize) -> ([f64; 3], [f64; 3], [f64; 3]),
    {
        if self.actuation.is_redundant() {
            self.score_lanes(task, settings, stride, zeta_at)
        } else {
            self.score_scalar(task, settings, stride, zeta_at)
        }
    }

    /// [`Self::cost`] evaluated one sample at a time: the reference the lane path is tested
    /// against, and the 3RRR's path. Allocation-free.
    pub fn cost_scalar<F>(&self, task: &Task, settings: &Settings, stride: usize, zeta_at: F) -> f64
    where
        F: FnMut(usize) -> ([f64; 3], [f64; 3], [f64; 3]),
    {
        self.score_scalar(task, settings, stride, zeta_at).cost
    }

    /// [`Self::score`] one sample at a time.
    pub fn score_scalar<F>(
        &self,
        task: &Task,
        settings: &Settings,
        stride: usize,
        mut zeta_at: F,
    ) -> Score
    where
        F: FnMut(usize) -> ([f64; 3], [f64; 3], [f64; 3]),
    {
        let n = task.len();
        let stride = stride.max(1);
        let mut acc = CostSums::new();
        let factors = CurrentFactors::new(self.robot, settings);
        let rates = RateFactors::new(self.robot);
        let mut tracker = SingularityTracker::new();
        let mut k = 0;
        let mut s = Sample::blank();
        loop {
            let (z, zd, zdd) = zeta_at(k);
            if !self.cost_sample_scalar(
                task,
                settings,
                k,
                &z,
                &zd,
                &zdd,
                &mut s,
                &mut tracker,
                &mut acc,
                &factors,
                &rates,
            ) {
                return Score::singular(k, n);
            }
            if k + 1 >= n {
                break;
            }
            k = (k + stride).min(n - 1);
        }
        acc.score(self.robot, settings, self.inputs())
    }

    /// One visited sample of the cost pass by the scalar path: false when it is singular,
    /// unreachable or outside the travel (the cost is then −∞).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn cost_sample_scalar(
        &self,
        task: &Task,
        settings: &Settings,
        k: usize,
        z: &[f64; 3],
        zd: &[f64; 3],
        zdd: &[f64; 3],
        s: &mut Sample,
        tracker: &mut SingularityTracker,
        acc: &mut CostSums,
        factors: &CurrentFactors,
        rates: &Option<RateFactors>,
    ) -> bool {
        let (pose, pd, pdd) = (&task.pose[k], &task.pose_dot[k], &task.pose_ddot[k]);
        if self.fill(pose, pd, pdd, z, zd, zdd, false, s).is_err() {
            return false;
        }
        if tracker.observe(s, settings).any() {
            return false;
        }
        let zdd = if self.actuation.is_redundant() {
            *zdd
        } else {
            [0.0; 3]
        };
        let zd = if self.actuation.is_redundant() {
            *zd
        } else {
            [0.0; 3]
        };
        acc.add(&s.phi, &s.torque[..self.inputs()]);
        acc.add_currents(
            factors,
            &s.torque,
            &s.rates.theta_dot,
            &s.rates.theta_ddot,
            &zd,
            &zdd,
            self.inputs(),
        );
        if let Some(r) = rates {
            acc.add_rates(
                r,
                &s.rates.theta_dot,
                &s.rates.theta_ddot,
                &zd,
                &zdd,
                self.inputs(),
            );
        }
        true
    }

    /// The lane path of [`Self::score`] (redundant actuation).
    fn score_lanes<F>(
        &self,
        task: &Task,
        settings: &Settings,
        stride: usize,
        mut zeta_at: F,
    ) -> Score
    where
        F: FnMut(usize) -> ([f64; 3], [f64; 3], [f64; 3]),
    {
        use lanes::{LaneIn, LaneOut, W};
        let n = task.len();
        let stride = stride.max(1);
        let mut acc = CostSums::new();
        let factors = CurrentFactors::new(self.robot, settings);
        let rates = RateFactors::new(self.robot);
        let mut tracker = SingularityTracker::new();
        let mut s = Sample::blank();
        let mut input = LaneIn::zeros();
        let mut out = LaneOut::blank();
        let mut idx = [0usize; W];
        let mut zs = [([0.0; 3], [0.0; 3], [0.0; 3]); W];
        let mut k = 0;
        let mut done = false;
        while !done {
            // the next (up to) W visited samples; a short last batch repeats its last sample
            let mut m = 0;
            while m < W && !done {
                idx[m] = k;
                zs[m] = zeta_at(k);
                m += 1;
                if k + 1 >= n {
                    done = true;
                } else {
                    k = (k + stride).min(n - 1);
                }
            }
            for l in 0..W {
                let j = l.min(m - 1);
                let (z, zd, zdd) = &zs[j];
                let i = idx[j];
                input.set(
                    l,
                    &task.pose[i],
                    &task.pose_dot[i],
                    &task.pose_ddot[i],
                    z,
                    zd,
                    zdd,
                );
            }
            self.lanes(&input, &mut out);
            for l in 0..m {
                if out.ok[l] {
                    let sin_bt = [out.sin_bt[0].0[l], out.sin_bt[1].0[l], out.sin_bt[2].0[l]];
                    if tracker
                        .observe_values(out.det_a.0[l], sin_bt, out.cond_a.0[l], settings)
                        .any()
                    {
                        return Score::singular(idx[l], n);
                    }
                    let phi: [f64; 5] = std::array::from_fn(|m| out.phi[m].0[l]);
                    let torque: [f64; 6] = std::array::from_fn(|j| out.torque[j].0[l]);
                    let tdd: [f64; 3] = std::array::from_fn(|i| out.theta_ddot[i].0[l]);
                    let td: [f64; 3] = std::array::from_fn(|i| out.theta_dot[i].0[l]);
                    acc.add(&phi, &torque);
                    acc.add_currents(&factors, &torque, &td, &tdd, &zs[l].1, &zs[l].2, 6);
                    if let Some(r) = &rates {
                        acc.add_rates(r, &td, &tdd, &zs[l].1, &zs[l].2, 6);
                    }
                } else {
                    let (z, zd, zdd) = &zs[l];
                    if !self.cost_sample_scalar(
                        task,
                        settings,
                        idx[l],
                        z,
                        zd,
                        zdd,
                        &mut s,
                        &mut tracker,
                        &mut acc,
                        &factors,
                        &rates,
                    ) {
                        return Score::singular(idx[l], n);
                    }
                }
            }
        }
        acc.score(self.robot, settings, 6)
    }
}

impl Evaluator<'_> {
    /// The terms of the violation measure V that one sample can break (model/docs/MODEL.md §9):
    /// its peak currents, joint rates and accelerations against the drives' limits, with the
    /// same currents as [`Self::score`]. 0 where the sample has no quantities (a singular or
    /// unreachable position is no excess of these; the plan reports it). The local scheme's
    /// per-step limit. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_excess(
        &self,
        settings: &Settings,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
    ) -> f64 {
        let mut s = Sample::blank();
        if self
            .fill(
                pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot, false, &mut s,
            )
            .is_err()
        {
            return 0.0;
        }
        let (zd, zdd) = if self.actuation.is_redundant() {
            (*zeta_dot, *zeta_ddot)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let mut acc = CostSums::new();
        let ni = self.inputs();
        acc.add_currents(
            &CurrentFactors::new(self.robot, settings),
            &s.torque,
            &s.rates.theta_dot,
            &s.rates.theta_ddot,
            &zd,
            &zdd,
            ni,
        );
        if let Some(r) = RateFactors::new(self.robot) {
            acc.add_rates(&r, &s.rates.theta_dot, &s.rates.theta_ddot, &zd, &zdd, ni);
        }
        acc.excess(self.robot, ni, false)
    }
}

/// The violation measure of a trajectory that meets a singularity, leaves the workspace or the
/// travel: larger than any current excess, so that every such trajectory ranks below every one
/// that only asks too much current (model/docs/MODEL.md §9).
pub const SINGULAR_VIOLATION: f64 = 1e6;

/// What the cost pass says of a trajectory: its cost φ (−∞ where a sample is singular,
/// unreachable or outside the travel) and its violation measure V ≥ 0 (0: feasible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// φ (dimensionless; larger is better).
    pub cost: f64,
    /// V (dimensionless): 0 when feasible; the sum over inputs of the relative excesses of the
    /// peak and RMS currents over their limits; [`SINGULAR_VIOLATION`] plus the fraction of
    /// the task left after the first singular sample.
    pub violation: f64,
}

impl Score {
    /// An unconstrained objective value: feasible where finite, infinitely violating where −∞
    /// or NaN (two such points rank equal).
    pub fn unconstrained(cost: f64) -> Score {
        Score {
            cost: if cost.is_nan() {
                f64::NEG_INFINITY
            } else {
                cost
            },
            violation: if cost.is_finite() { 0.0 } else { f64::INFINITY },
        }
    }

    /// A trajectory singular (or out of reach or travel) first at sample `k` of `n`.
    pub fn singular(k: usize, n: usize) -> Score {
        let left = if n > 1 {
            (n - 1 - k.min(n - 1)) as f64 / (n - 1) as f64
        } else {
            1.0
        };
        Score {
            cost: f64::NEG_INFINITY,
            violation: SINGULAR_VIOLATION * (1.0 + left),
        }
    }

    /// Within every limit.
    pub fn is_feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Deb's feasibility rules (model/docs/MODEL.md §9): a feasible point beats an infeasible
    /// one, two feasible points rank by cost, two infeasible ones by violation. True when
    /// `self` ranks at least as well as `other`.
    pub fn at_least(&self, other: &Score) -> bool {
        match (self.is_feasible(), other.is_feasible()) {
            (true, true) => self.cost >= other.cost,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.violation <= other.violation,
        }
    }

    /// Strictly better than `other` by Deb's rules.
    pub fn better(&self, other: &Score) -> bool {
        !other.at_least(self)
    }
}

/// Per input, the factors that turn a sample's torque and acceleration into the current the
/// plan checks (`dynamics::currents`, with its divisions done once per pass): I = τ·`mech` +
/// q̈·`rotor`, `rotor` zero where `current_check` is `mechanism`.
struct CurrentFactors {
    mech: [f64; 6],
    rotor: [f64; 6],
    /// The friction term of each input (its actuator), where `settings.include_friction` and
    /// the robot has friction; else `None` and the pass adds nothing.
    friction: Option<[crate::robot::Actuator; 6]>,
}

/// The drive limits of a sample's rates, per input: 1/velocity_max, 1/acceleration_max (0 where
/// unlimited).
struct RateFactors {
    rate: [f64; 6],
    accel: [f64; 6],
}

impl RateFactors {
    fn new(robot: &Robot) -> Option<Self> {
        let mut f = RateFactors {
            rate: [0.0; 6],
            accel: [0.0; 6],
        };
        for i in 0..3 {
            let ch = &robot.chains[i];
            for (slot, act) in [(i, &ch.revolute), (3 + i, &ch.prismatic)] {
                f.rate[slot] = 1.0 / act.velocity_max;
                f.accel[slot] = 1.0 / act.acceleration_max;
            }
        }
        // no limit given: the pass skips the rates altogether
        (f.rate.iter().chain(f.accel.iter()).any(|x| *x > 0.0)).then_some(f)
    }
}

impl CurrentFactors {
    fn new(robot: &Robot, settings: &Settings) -> Self {
        let total = settings.current_check == crate::settings::CurrentCheck::Total;
        let mut f = CurrentFactors {
            mech: [0.0; 6],
            rotor: [0.0; 6],
            friction: (settings.include_friction && robot.has_friction())
                .then(|| std::array::from_fn(|j| *robot.actuator(j))),
        };
        for i in 0..3 {
            let ch = &robot.chains[i];
            for (slot, act) in [(i, &ch.revolute), (3 + i, &ch.prismatic)] {
                f.mech[slot] = 1.0 / (act.gear_ratio * act.efficiency * act.torque_constant);
                if total {
                    f.rotor[slot] =
                        act.rotor_inertia * act.gear_ratio * act.to_rotor / act.torque_constant;
                }
            }
        }
        f
    }
}

/// The running sums of the cost pass: Σ φ1..φ5, the count of samples, max ‖τ‖∞ and, per
/// input, the largest |I| and Σ I² of the checked currents and the largest |q̇|/q̇_max and
/// |q̈|/q̈_max.
struct CostSums {
    sums: [f64; 5],
    count: usize,
    max_tau: f64,
    peak: [f64; 6],
    sq: [f64; 6],
    rate: [f64; 6],
    accel: [f64; 6],
}

impl CostSums {
    fn new() -> Self {
        CostSums {
            sums: [0.0; 5],
            count: 0,
            max_tau: 0.0,
            peak: [0.0; 6],
            sq: [0.0; 6],
            rate: [0.0; 6],
            accel: [0.0; 6],
        }
    }

    /// One more sample: its φ1..φ5 and its n actuator torques.
    #[inline]
    fn add(&mut self, phi: &[f64; 5], torque: &[f64]) {
        for m in 0..5 {
            self.sums[m] += phi[m];
        }
        self.count += 1;
        // φ6 = −‖τ‖∞ at this sample (Sample::phi6)
        let t = torque.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        self.max_tau = self.max_tau.max(t);
    }

    /// The same sample's currents (A) as the plan checks them (`settings.current_check`, in
    /// `f`), from its torques τ (N·m or N), θ̈ and ζ̈ (ζ̈ zero for the 3RRR), for the first
    /// `ni` inputs.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn add_currents(
        &mut self,
        f: &CurrentFactors,
        torque: &[f64; 6],
        theta_dot: &[f64; 3],
        theta_ddot: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
        ni: usize,
    ) {
        let qdd = [
            theta_ddot[0],
            theta_ddot[1],
            theta_ddot[2],
            zeta_ddot[0],
            zeta_ddot[1],
            zeta_ddot[2],
        ];
        match &f.friction {
            None => {
                for j in 0..ni {
                    let i = torque[j] * f.mech[j] + qdd[j] * f.rotor[j];
                    self.peak[j] = self.peak[j].max(i.abs());
                    self.sq[j] += i * i;
                }
            }
            Some(act) => {
                let qd = [
                    theta_dot[0],
                    theta_dot[1],
                    theta_dot[2],
                    zeta_dot[0],
                    zeta_dot[1],
                    zeta_dot[2],
                ];
                for j in 0..ni {
                    let i = torque[j] * f.mech[j]
                        + qdd[j] * f.rotor[j]
                        + act[j].friction_current(qd[j]);
                    self.peak[j] = self.peak[j].max(i.abs());
                    self.sq[j] += i * i;
                }
            }
        }
    }

    /// The same sample's joint rates q̇ = [θ̇, ζ̇] and accelerations q̈ against the drives'
    /// limits (`r`), for the first `ni` inputs.
    #[inline]
    fn add_rates(
        &mut self,
        r: &RateFactors,
        theta_dot: &[f64; 3],
        theta_ddot: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
        ni: usize,
    ) {
        for j in 0..ni {
            let (qd, qdd) = if j < 3 {
                (theta_dot[j], theta_ddot[j])
            } else {
                (zeta_dot[j - 3], zeta_ddot[j - 3])
            };
            self.rate[j] = self.rate[j].max(qd.abs() * r.rate[j]);
            self.accel[j] = self.accel[j].max(qdd.abs() * r.accel[j]);
        }
    }

    /// φ = Σ c_k·mean(φ_k) − c6·max ‖τ‖∞, −∞ for NaN.
    fn cost(&self, settings: &Settings) -> f64 {
        let c = settings.weights.as_array();
        let mut phi = -c[5] * self.max_tau;
        for m in 0..5 {
            phi += c[m] * self.sums[m] / self.count as f64;
        }
        if phi.is_nan() {
            f64::NEG_INFINITY
        } else {
            phi
        }
    }

    /// The cost and the current part of the violation measure over the first `ni` inputs:
    /// Σⱼ max(0, peakⱼ/I_peak,ⱼ − 1) + max(0, rmsⱼ/I_cont,ⱼ − 1).
    fn score(&self, robot: &Robot, settings: &Settings, ni: usize) -> Score {
        Score {
            cost: self.cost(settings),
            violation: self.excess(robot, ni, true),
        }
    }

    /// The limit part of V over the first `ni` inputs: the peak-current, rate and acceleration
    /// terms, and with `rms` the RMS-current term (a whole-task limit, not a sample's).
    fn excess(&self, robot: &Robot, ni: usize, rms: bool) -> f64 {
        let mut v = 0.0;
        for j in 0..ni {
            let act = if j < 3 {
                &robot.chains[j].revolute
            } else {
                &robot.chains[j - 3].prismatic
            };
            v += (self.peak[j] / act.current_peak - 1.0).max(0.0);
            if rms {
                let rms = (self.sq[j] / self.count.max(1) as f64).sqrt();
                v += (rms / act.current_continuous - 1.0).max(0.0);
            }
            v += (self.rate[j] - 1.0).max(0.0);
            v += (self.accel[j] - 1.0).max(0.0);
        }
        if v.is_nan() {
            SINGULAR_VIOLATION
        } else {
            v
        }
    }
}
