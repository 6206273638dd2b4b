//! Stage 2 of the two-stage strategy: box-constrained DDP smoothing of one carriage's reference.
//!
//! Why this module exists: MODEL.md §6 ("Two-stage global") asks for the stage-1 reference ζᴿ(k)
//! to be smoothed, per carriage, by Differential Dynamic Programming with the carriage travel
//! limits as a box on the control (control-limited DDP, Tassa, Mansard & Todorov, ICRA 2014). The
//! problem is the convex QP
//!
//! ```text
//! min  c_r Σ_{k=0..N} (ζᴿ(k) − ζ(k))² + c_a Σ_{k=0..N} a(k)²,   a(k) = (ζ(k+1) − 2ζ(k) + ζ(k−1))/Δt²
//! s.t. ζ(−1) = ζ(0), ζ(N+1) = ζ(N), ζ(0) = ζᴿ(0), lower ≤ ζ(k) ≤ upper,
//! ```
//!
//! written as an optimal-control problem with state x_k = [ζ(k), ζ(k−1)], control u_k = ζ(k+1),
//! linear dynamics x_{k+1} = [u_k, x_k[0]] and x₀ = [ζᴿ(0), ζᴿ(0)]. At its fixed point box-DDP
//! satisfies the QP's KKT conditions, so the answer is the QP optimum (the tests in
//! `tests/ddp_qp.rs` check it against an independent active-set solve and the KKT conditions).
//!
//! Algorithm. (1) Initial guess: one unconstrained DDP step from the clamped reference gives the
//! unconstrained optimum ζᵁ; it is shrunk about the box centre until it lies strictly inside.
//! (2) Warm start: primal–dual interior-point iterations on the same problem, the box entering as
//! a log barrier whose Newton model is one more residual row on the control, so each iteration is
//! one DDP backward/forward pass; they stop when the barrier parameter has fallen by 10⁷ (about
//! ten passes, independent of N). (3) Box-DDP (Tassa et al.): the backward pass solves each
//! stage's box QP (a clamp for a 1-D control) and gives clamped controls zero feedback; the
//! forward pass clamps and line-searches (Armijo on the actual cost), so the cost never
//! increases; it stops when the clamped set is unchanged and the relative decrease is below the
//! tolerance. Why (2): box-DDP alone is correct but, started from the clamped reference, its
//! active set shrinks by about one sample per iteration at each contact edge (the clamp decision
//! of a stage sees its neighbours at their nominal values), i.e. O(N) iterations; from the
//! interior-point iterate the active set is already right and box-DDP finishes in 1–4 iterations.
//!
//! Structure (after crocoddyl's problem/solver split): a [`ShootingProblem`] made of running
//! stage models and a terminal model, each giving its linear dynamics and its quadratic cost in
//! factored (residual) form ℓ = ‖r‖², r = J_x·x + J_u·u − c, which for a quadratic cost is exact
//! (ℓ_x = 2J_xᵀr, ℓ_xx = 2J_xᵀJ_x, ...). [`BoxDdp`] consumes it with buffers sized once.
//!
//! Numerics: with SI numbers (Δt = 5 ms, c_a = 0.003, c_r = 1) the acceleration weight
//! c_a/Δt⁴ ≈ 5·10⁶ dwarfs c_r, so the QP Hessian has a condition number near 10⁸. The backward
//! pass therefore runs the Riccati recursion in square-root (information-form QR) form: the value
//! function is kept as V(δx) = ‖S·δx + v‖² with S upper triangular and updated by Givens
//! rotations, never by forming and subtracting the Schur complement Q_xx − Q_xu Q_uu⁻¹ Q_ux. This
//! works with the square root of the condition number. Residuals are evaluated as differences of
//! differences, and costs are summed with compensation, so that the convergence test on the
//! relative cost decrease is meaningful down to ~1e-15.

use crate::control::SolveControl;
use crate::error::{ModelError, Result};
use crate::plan::SolverStatus;
use crate::settings::DdpOptions;

/// One carriage's stage-2 problem (MODEL.md §6). `reference.len()` = N+1 ≥ 2.
#[derive(Debug, Clone, Copy)]
pub struct CarriageProblem<'a> {
    /// Stage-1 reference ζᴿ(0..=N) (m), N+1 samples on a uniform grid.
    pub reference: &'a [f64],
    /// Sample period Δt (s), > 0.
    pub dt: f64,
    /// Tracking weight c_r (1/m², per sample), > 0.
    pub c_r: f64,
    /// Acceleration weight c_a (s⁴/m², per sample), ≥ 0.
    pub c_a: f64,
    /// Lower carriage bound ζ_min (m), < `upper`.
    pub lower: f64,
    /// Upper carriage bound ζ_max (m).
    pub upper: f64,
}

/// How one stage-2 solve ended.
#[derive(Debug, Clone, PartialEq)]
pub struct DdpReport {
    /// `Converged` (clamped set unchanged and relative cost decrease < tolerance, or no
    /// decrease above the cost's rounding left),
    /// `MaxIterations` (cap hit; the returned trajectory is feasible and the best found) or
    /// `Stalled` (the line search found no decrease; same guarantee).
    pub status: SolverStatus,
    /// Box-DDP iterations (backward passes), not counting the unconstrained pass and the
    /// interior-point passes of the warm start.
    pub iterations: u64,
    /// Cost evaluations: all forward rollouts (initial guess, warm start, line searches).
    pub evaluations: u64,
    /// Final value of the QP objective (dimensionless), equal to [`carriage_cost`] of the output.
    pub cost: f64,
    /// Number of samples ζ(1..=N) lying exactly on a bound.
    pub active_bounds: usize,
    /// Whether ζᴿ(0) was outside [lower, upper] and the fixed start was clamped into it.
    pub start_clamped: bool,
}

/// The QP's objective c_r Σ (ζᴿ(k) − ζ(k))² + c_a Σ a(k)² for a candidate ζ(0..=N) (m), with the
/// rest conditions at both ends. Independent of the DDP internals. `zeta.len()` must equal
/// `p.reference.len()` (else NaN).
pub fn carriage_cost(p: &CarriageProblem, zeta: &[f64]) -> f64 {
    let n1 = zeta.len();
    if n1 == 0 || n1 != p.reference.len() {
        return f64::NAN;
    }
    let inv_dt2 = 1.0 / (p.dt * p.dt);
    let mut sum = Sum::default();
    for k in 0..n1 {
        let e = p.reference[k] - zeta[k];
        sum.add(p.c_r * e * e);
        let prev = if k == 0 { zeta[0] } else { zeta[k - 1] };
        let next = if k + 1 == n1 { zeta[k] } else { zeta[k + 1] };
        let a = ((next - zeta[k]) - (zeta[k] - prev)) * inv_dt2;
        sum.add(p.c_a * a * a);
    }
    sum.value()
}

// ---------------------------------------------------------------------------------------------
// Problem: stage models (crocoddyl's ActionModel / ShootingProblem).
// ---------------------------------------------------------------------------------------------

/// Compensated (Neumaier) sum.
#[derive(Debug, Default, Clone, Copy)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }
    #[inline]
    fn value(&self) -> f64 {
        self.s + self.c
    }
}

/// Jacobian of one residual row, r = jx·x + ju·u − c: jx (per m of state), ju (per m of control).
#[derive(Debug, Clone, Copy)]
struct ResidualJacobian {
    jx: [f64; 2],
    ju: f64,
}

/// Running model of stage k = 0..N−1: dynamics x_{k+1} = fx·x_k + fu·u_k, cost ℓ = r₀² + r₁² with
/// r₀ = √c_r (x[0] − ζᴿ(k)) (tracking) and r₁ = √c_a (u − 2x[0] + x[1])/Δt² (acceleration a(k)).
#[derive(Debug, Clone, Copy)]
struct RunningModel {
    /// State transition (2×2, row-major), x_{k+1} = fx x_k + fu u_k.
    fx: [[f64; 2]; 2],
    /// Control input (2).
    fu: [f64; 2],
    /// √c_r.
    wr: f64,
    /// √c_a / Δt².
    wa: f64,
    /// ζᴿ(k) (m).
    reference: f64,
}

impl RunningModel {
    /// Next state (m).
    #[inline]
    fn next(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        [
            self.fx[0][0] * x[0] + self.fx[0][1] * x[1] + self.fu[0] * u,
            self.fx[1][0] * x[0] + self.fx[1][1] * x[1] + self.fu[1] * u,
        ]
    }

    /// Residuals at (x, u); the acceleration as a difference of differences (no cancellation of
    /// large terms).
    #[inline]
    fn residuals(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        [
            self.wr * (x[0] - self.reference),
            self.wa * ((u - x[0]) - (x[0] - x[1])),
        ]
    }

    /// Residual Jacobians (constant: the cost is quadratic).
    #[inline]
    fn jacobians(&self) -> [ResidualJacobian; 2] {
        [
            ResidualJacobian {
                jx: [self.wr, 0.0],
                ju: 0.0,
            },
            ResidualJacobian {
                jx: [-2.0 * self.wa, self.wa],
                ju: self.wa,
            },
        ]
    }
}

/// Terminal model: ℓ_N = r₀² + r₁², r₀ = √c_r (x[0] − ζᴿ(N)), r₁ = √c_a (x[1] − x[0])/Δt² (a(N)
/// with the rest condition ζ(N+1) = ζ(N)).
#[derive(Debug, Clone, Copy)]
struct TerminalModel {
    wr: f64,
    wa: f64,
    reference: f64,
}

impl TerminalModel {
    #[inline]
    fn residuals(&self, x: [f64; 2]) -> [f64; 2] {
        [self.wr * (x[0] - self.reference), self.wa * (x[1] - x[0])]
    }

    #[inline]
    fn jacobians(&self) -> [[f64; 2]; 2] {
        [[self.wr, 0.0], [-self.wa, self.wa]]
    }
}

/// The optimal-control problem: initial state, N running models (made on the fly from the
/// reference, so building the problem allocates nothing) and a terminal model.
#[derive(Debug, Clone, Copy)]
struct ShootingProblem<'a> {
    x0: [f64; 2],
    reference: &'a [f64],
    wr: f64,
    wa: f64,
}

impl<'a> ShootingProblem<'a> {
    fn new(p: &CarriageProblem<'a>, start: f64) -> Self {
        ShootingProblem {
            x0: [start, start],
            reference: p.reference,
            wr: p.c_r.sqrt(),
            wa: p.c_a.sqrt() / (p.dt * p.dt),
        }
    }

    /// N, the number of running stages.
    #[inline]
    fn horizon(&self) -> usize {
        self.reference.len() - 1
    }

    #[inline]
    fn running(&self, k: usize) -> RunningModel {
        RunningModel {
            fx: [[0.0, 0.0], [1.0, 0.0]],
            fu: [1.0, 0.0],
            wr: self.wr,
            wa: self.wa,
            reference: self.reference[k],
        }
    }

    #[inline]
    fn terminal(&self) -> TerminalModel {
        TerminalModel {
            wr: self.wr,
            wa: self.wa,
            reference: self.reference[self.horizon()],
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Square-root Riccati helpers.
// ---------------------------------------------------------------------------------------------

/// Apply a Givens rotation to rows `a` (pivot) and `b` so that `b[col]` becomes 0 and
/// `a[col]` ≥ 0. Rows are [coefficients..., rhs].
#[inline]
fn givens<const W: usize>(a: &mut [f64; W], b: &mut [f64; W], col: usize) {
    let (p, q) = (a[col], b[col]);
    if q == 0.0 {
        if p < 0.0 {
            a.iter_mut().for_each(|v| *v = -*v);
        }
        return;
    }
    let r = (p * p + q * q).sqrt();
    let (c, s) = (p / r, q / r);
    for j in col..W {
        let (x, y) = (a[j], b[j]);
        a[j] = c * x + s * y;
        b[j] = c * y - s * x;
    }
    b[col] = 0.0;
}

/// Value function V(δx) = ‖S δx + v‖² (+ a constant), S upper triangular 2×2.
#[derive(Debug, Clone, Copy, Default)]
struct SqrtValue {
    s: [[f64; 2]; 2],
    v: [f64; 2],
}

impl SqrtValue {
    /// Triangularise two rows [j0, j1 | e] into S, v.
    fn from_rows(mut r0: [f64; 3], mut r1: [f64; 3]) -> Self {
        givens(&mut r0, &mut r1, 0);
        if r1[1] < 0.0 {
            r1.iter_mut().for_each(|v| *v = -*v);
        }
        SqrtValue {
            s: [[r0[0], r0[1]], [0.0, r1[1]]],
            v: [r0[2], r1[2]],
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Solver.
// ---------------------------------------------------------------------------------------------

/// Armijo constant of the line search: accept a step when the actual decrease is at least this
/// fraction of the decrease the quadratic model predicts.
const ARMIJO: f64 = 1e-4;
/// Line-search trials (step halvings from α = 1).
const LINE_SEARCH_TRIALS: u32 = 40;
/// Interior warm start: iteration cap, centring parameter σ, fraction to the boundary, and the
/// barrier parameter (relative to its start) at which the box-DDP iterations take over.
const INTERIOR_ITERATIONS: u32 = 60;
const INTERIOR_SIGMA: f64 = 0.1;
const FRACTION_TO_BOUNDARY: f64 = 0.995;
const INTERIOR_TARGET: f64 = 1e-7;
/// Interior phase: multipliers are kept within [μ/κ, κμ]/slack.
const KAPPA: f64 = 1e3;
/// A predicted relative decrease below this is rounding noise of the cost.
const ROUNDING_DECREASE: f64 = 1e-10;
/// Relative rounding of the (compensated) cost: a negligible step may raise it by this much.
const COST_ROUNDING: f64 = 8.0 * f64::EPSILON;

/// Box-DDP solver with buffers sized once for `n_samples` (= N+1) samples.
///
/// [`solve`](Self::solve) allocates nothing. It accepts any problem with 2 ≤ N+1 ≤ `n_samples`
/// (using a prefix of the buffers); a larger problem is rejected with
/// [`ModelError::Invalid`] (field `reference`) rather than resized, so that the no-allocation
/// guarantee holds for every successful call. Create the solver once per task and reuse it for
/// the three carriages.
#[derive(Debug, Clone)]
pub struct BoxDdp {
    capacity: usize,
    /// Nominal states x_0..x_N (m), [N+1][2].
    xs: Vec<[f64; 2]>,
    /// Nominal controls u_0..u_{N−1} = ζ(1..=N) (m), [N].
    us: Vec<f64>,
    /// Trial states and controls of the line search.
    xs_try: Vec<[f64; 2]>,
    us_try: Vec<f64>,
    /// Feed-forward terms k (m), [N].
    kff: Vec<f64>,
    /// Feedback gains K (m/m), [N][2]; zero for clamped controls.
    kfb: Vec<[f64; 2]>,
    /// Backward-pass box-QP active set (clamped controls), this and the previous iteration.
    clamped: Vec<bool>,
    clamped_prev: Vec<bool>,
    /// Interior phase: multipliers of u ≥ lower and u ≤ upper, [N].
    yl: Vec<f64>,
    yu: Vec<f64>,
}

impl BoxDdp {
    /// A solver for problems of up to `n_samples` samples (N+1). Allocates all buffers.
    pub fn new(n_samples: usize) -> Self {
        let n = n_samples.max(2);
        BoxDdp {
            capacity: n,
            xs: vec![[0.0; 2]; n],
            us: vec![0.0; n - 1],
            xs_try: vec![[0.0; 2]; n],
            us_try: vec![0.0; n - 1],
            kff: vec![0.0; n - 1],
            kfb: vec![[0.0; 2]; n - 1],
            clamped: vec![false; n - 1],
            clamped_prev: vec![false; n - 1],
            yl: vec![0.0; n - 1],
            yu: vec![0.0; n - 1],
        }
    }

    /// Largest number of samples N+1 this solver accepts.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Solve one carriage's problem; writes ζ(0..=N) (m) into `out` (len N+1).
    ///
    /// Errors: [`ModelError::Invalid`] on bad sizes or values (field `reference`, `out`, `dt`,
    /// `c_r`, `c_a`, `lower`, `upper`, `ddp.max_iterations`, `ddp.tolerance`);
    /// [`ModelError::Stopped`] if `ctl.should_stop()` returns `Some` (checked before every
    /// iteration). Non-convergence is not an error: see [`DdpReport::status`].
    pub fn solve(
        &mut self,
        p: &CarriageProblem,
        opts: &DdpOptions,
        ctl: &SolveControl,
        out: &mut [f64],
    ) -> Result<DdpReport> {
        validate(p, opts, out.len(), self.capacity)?;
        let n = p.reference.len() - 1;
        let start = p.reference[0].clamp(p.lower, p.upper);
        let start_clamped = start != p.reference[0];
        let problem = ShootingProblem::new(p, start);

        // Initial guess. First the reference clamped into the box, as the nominal of one
        // unconstrained DDP step (bounds at ±∞): that is the unconstrained optimum ζᵁ. Then ζᵁ
        // shrunk about the box centre until it fits: smooth, feasible, and with no control on a
        // bound, so that the box-DDP iterations only have to add bounds, which Tassa's clamp does
        // many at a time (starting from the clamped reference instead makes the active set
        // shrink by about one sample per iteration at each contact edge).
        for k in 0..n {
            self.us[k] = p.reference[k + 1].clamp(p.lower, p.upper);
            self.kff[k] = 0.0;
            self.kfb[k] = [0.0; 2];
        }
        let _ = self.rollout(&problem, p.lower, p.upper, 0.0);
        std::mem::swap(&mut self.xs, &mut self.xs_try);
        std::mem::swap(&mut self.us, &mut self.us_try);
        let _ = self.backward(&problem, f64::NEG_INFINITY, f64::INFINITY, None);
        let _ = self.rollout(&problem, f64::NEG_INFINITY, f64::INFINITY, 1.0);
        let mid = 0.5 * (p.lower + p.upper);
        let half = 0.5 * (p.upper - p.lower);
        let reach = self.us_try[..n]
            .iter()
            .fold(0.0f64, |m, u| m.max((u - mid).abs()));
        // Strictly inside unless the unconstrained optimum already is (the start is inside).
        let shrink = if reach >= 0.9 * half {
            0.9 * half / reach
        } else {
            1.0
        };
        for k in 0..n {
            self.us[k] = (mid + shrink * (self.us_try[k] - mid)).clamp(p.lower, p.upper);
            self.kff[k] = 0.0;
            self.kfb[k] = [0.0; 2];
        }
        let _ = self.rollout(&problem, p.lower, p.upper, 0.0);
        std::mem::swap(&mut self.xs, &mut self.xs_try);
        std::mem::swap(&mut self.us, &mut self.us_try);
        // Rollouts so far: clamped reference, unconstrained optimum, initial guess.
        let mut evaluations = 3u64;
        evaluations += self.interior_phase(&problem, p, ctl)?;
        let mut cost = self.rollout(&problem, p.lower, p.upper, 0.0);
        std::mem::swap(&mut self.xs, &mut self.xs_try);
        std::mem::swap(&mut self.us, &mut self.us_try);
        evaluations += 1;
        for k in 0..n {
            self.clamped_prev[k] = self.us[k] == p.lower || self.us[k] == p.upper;
        }

        let mut status = SolverStatus::MaxIterations;
        let mut iterations = 0u64;
        while iterations < opts.max_iterations {
            if let Some(reason) = ctl.should_stop() {
                return Err(ModelError::Stopped(reason));
            }
            iterations += 1;
            let (d1, d2) = self.backward(&problem, p.lower, p.upper, None);
            let same_set = self.clamped[..n] == self.clamped_prev[..n];
            self.clamped_prev[..n].copy_from_slice(&self.clamped[..n]);
            let scale = cost.max(f64::MIN_POSITIVE);
            let predicted = -(d1 + d2);
            if same_set && predicted <= 0.0 {
                status = SolverStatus::Converged;
                break;
            }
            // A decrease the model puts at rounding level cannot be checked on the cost: take
            // the full step (the exact minimiser for this active set) unless the cost grows by
            // more than its own rounding.
            let negligible = predicted <= ROUNDING_DECREASE * scale;
            let slack = if negligible {
                COST_ROUNDING * scale
            } else {
                0.0
            };
            // Line search (Armijo on the actual cost).
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..LINE_SEARCH_TRIALS {
                let trial = self.rollout(&problem, p.lower, p.upper, alpha);
                evaluations += 1;
                let expected = -(alpha * d1 + alpha * alpha * d2);
                if trial <= cost + slack && (negligible || cost - trial >= ARMIJO * expected) {
                    accepted = Some(trial);
                    break;
                }
                if negligible {
                    break;
                }
                alpha *= 0.5;
            }
            let Some(trial) = accepted else {
                // No decrease found. If even the model promises nothing above rounding, the
                // current point is optimal to working precision.
                status = if negligible {
                    SolverStatus::Converged
                } else {
                    SolverStatus::Stalled
                };
                break;
            };
            std::mem::swap(&mut self.xs, &mut self.xs_try);
            std::mem::swap(&mut self.us, &mut self.us_try);
            let relative_decrease = (cost - trial).max(0.0) / scale;
            cost = trial;
            if same_set && relative_decrease < opts.tolerance {
                status = SolverStatus::Converged;
                break;
            }
        }

        out[0] = start;
        out[1..=n].copy_from_slice(&self.us[..n]);
        let active_bounds = out[1..=n]
            .iter()
            .filter(|&&z| z == p.lower || z == p.upper)
            .count();
        Ok(DdpReport {
            status,
            iterations,
            evaluations,
            cost,
            active_bounds,
            start_clamped,
        })
    }

    /// Warm start: primal–dual interior-point iterations on the same problem (the box as a
    /// log barrier, each Newton step one DDP backward/forward pass), stopped once the barrier
    /// parameter is small enough that the iterate — strictly inside the box and near the
    /// optimum — shows which bounds are active. Returns the rollouts done. Leaves the nominal
    /// (xs, us) at the last iterate and the gains zeroed.
    fn interior_phase(
        &mut self,
        problem: &ShootingProblem,
        p: &CarriageProblem,
        ctl: &SolveControl,
    ) -> Result<u64> {
        let n = problem.horizon();
        let (lower, upper) = (p.lower, p.upper);
        let half = 0.5 * (upper - lower);
        // Barrier parameter scale: the tracking cost of one sample a half-box away.
        let mu0 = 0.1 * p.c_r * half * half;
        for k in 0..n {
            self.yl[k] = mu0 / (self.us[k] - lower);
            self.yu[k] = mu0 / (upper - self.us[k]);
        }
        let mut rollouts = 0;
        for _ in 0..INTERIOR_ITERATIONS {
            if let Some(reason) = ctl.should_stop() {
                return Err(ModelError::Stopped(reason));
            }
            let mut gap = Sum::default();
            for k in 0..n {
                gap.add((self.us[k] - lower) * self.yl[k] + (upper - self.us[k]) * self.yu[k]);
            }
            let mu = gap.value() / (2 * n) as f64;
            if mu <= INTERIOR_TARGET * mu0 {
                break;
            }
            let sm = INTERIOR_SIGMA * mu;
            let _ = self.backward(
                problem,
                f64::NEG_INFINITY,
                f64::INFINITY,
                Some((sm, lower, upper)),
            );
            let _ = self.rollout(problem, f64::NEG_INFINITY, f64::INFINITY, 1.0);
            rollouts += 1;
            // Newton direction Δu = us_try − us; dual directions; fraction to the boundary,
            // separately for the primal and the dual step.
            let (mut ap, mut ad) = (1.0f64, 1.0f64);
            for k in 0..n {
                let du = self.us_try[k] - self.us[k];
                let (sl, su) = (self.us[k] - lower, upper - self.us[k]);
                let dyl = (sm - sl * self.yl[k] - self.yl[k] * du) / sl;
                let dyu = (sm - su * self.yu[k] + self.yu[k] * du) / su;
                if du < 0.0 {
                    ap = ap.min(-FRACTION_TO_BOUNDARY * sl / du);
                } else if du > 0.0 {
                    ap = ap.min(FRACTION_TO_BOUNDARY * su / du);
                }
                if dyl < 0.0 {
                    ad = ad.min(-FRACTION_TO_BOUNDARY * self.yl[k] / dyl);
                }
                if dyu < 0.0 {
                    ad = ad.min(-FRACTION_TO_BOUNDARY * self.yu[k] / dyu);
                }
            }
            for k in 0..n {
                let du = self.us_try[k] - self.us[k];
                let (sl, su) = (self.us[k] - lower, upper - self.us[k]);
                let dyl = (sm - sl * self.yl[k] - self.yl[k] * du) / sl;
                let dyu = (sm - su * self.yu[k] + self.yu[k] * du) / su;
                self.us[k] += ap * du;
                let (sl, su) = (self.us[k] - lower, upper - self.us[k]);
                // Keep y·s within a factor KAPPA of μ (IPOPT's safeguard on the barrier Hessian).
                self.yl[k] = (self.yl[k] + ad * dyl).clamp(mu / (KAPPA * sl), KAPPA * mu / sl);
                self.yu[k] = (self.yu[k] + ad * dyu).clamp(mu / (KAPPA * su), KAPPA * mu / su);
                self.kff[k] = 0.0;
                self.kfb[k] = [0.0; 2];
            }
            let _ = self.rollout(problem, lower, upper, 0.0);
            rollouts += 1;
            std::mem::swap(&mut self.xs, &mut self.xs_try);
            std::mem::swap(&mut self.us, &mut self.us_try);
        }
        Ok(rollouts)
    }

    /// Forward pass: u_k = clamp(ū_k + α k_k + K_k (x_k − x̄_k)) into `xs_try`, `us_try`;
    /// returns the cost (compensated sum).
    fn rollout(&mut self, problem: &ShootingProblem, lower: f64, upper: f64, alpha: f64) -> f64 {
        let n = problem.horizon();
        let mut x = problem.x0;
        self.xs_try[0] = x;
        let mut sum = Sum::default();
        for k in 0..n {
            let m = problem.running(k);
            let xb = self.xs[k];
            let kk = self.kfb[k];
            let u =
                self.us[k] + alpha * self.kff[k] + kk[0] * (x[0] - xb[0]) + kk[1] * (x[1] - xb[1]);
            let u = u.clamp(lower, upper);
            self.us_try[k] = u;
            let r = m.residuals(x, u);
            sum.add(r[0] * r[0]);
            sum.add(r[1] * r[1]);
            x = m.next(x, u);
            self.xs_try[k + 1] = x;
        }
        let r = problem.terminal().residuals(x);
        sum.add(r[0] * r[0]);
        sum.add(r[1] * r[1]);
        sum.value()
    }

    /// Backward pass around the nominal (xs, us) in square-root form. Fills kff, kfb, clamped;
    /// returns the model's expected change coefficients (d1, d2): ΔJ(α) = α d1 + α² d2.
    ///
    /// With `barrier = Some((σμ, lower, upper))` (interior phase; the clamp bounds are then ±∞) each stage's control model also gets the
    /// primal–dual barrier term ½ Σ_k δu² + b_k δu, Σ_k = y_l/s_l + y_u/s_u,
    /// b_k = σμ/s_u − σμ/s_l (s_l = u − lower, s_u = upper − u), as one more residual row.
    fn backward(
        &mut self,
        problem: &ShootingProblem,
        lower: f64,
        upper: f64,
        barrier: Option<(f64, f64, f64)>,
    ) -> (f64, f64) {
        let n = problem.horizon();
        let term = problem.terminal();
        let e = term.residuals(self.xs[n]);
        let j = term.jacobians();
        let mut value = SqrtValue::from_rows([j[0][0], j[0][1], e[0]], [j[1][0], j[1][1], e[1]]);
        let (mut d1, mut d2) = (0.0, 0.0);
        for k in (0..n).rev() {
            let m = problem.running(k);
            let (xb, ub) = (self.xs[k], self.us[k]);
            let e = m.residuals(xb, ub);
            let jac = m.jacobians();
            // Rows over [δu, δx0, δx1 | rhs]: the stage residuals, then S (fx δx + fu δu) + v.
            let s = value.s;
            let sfu = [s[0][0] * m.fu[0] + s[0][1] * m.fu[1], s[1][1] * m.fu[1]];
            let sfx = [
                [
                    s[0][0] * m.fx[0][0] + s[0][1] * m.fx[1][0],
                    s[0][0] * m.fx[0][1] + s[0][1] * m.fx[1][1],
                ],
                [s[1][1] * m.fx[1][0], s[1][1] * m.fx[1][1]],
            ];
            let mut r0 = [jac[0].ju, jac[0].jx[0], jac[0].jx[1], e[0]];
            let mut r1 = [jac[1].ju, jac[1].jx[0], jac[1].jx[1], e[1]];
            let mut r2 = [sfu[0], sfx[0][0], sfx[0][1], value.v[0]];
            let mut r3 = [sfu[1], sfx[1][0], sfx[1][1], value.v[1]];
            let mut r4 = [0.0; 4];
            if let Some((sm, bl, bu)) = barrier {
                let (sl, su) = (ub - bl, bu - ub);
                let sigma = self.yl[k] / sl + self.yu[k] / su;
                let a = (0.5 * sigma).sqrt();
                r4 = [a, 0.0, 0.0, (sm / su - sm / sl) / (2.0 * a)];
            }
            // QR by Givens: eliminate δu from r0, r2, r3, r4 into r1 (the row that carries it).
            givens(&mut r1, &mut r0, 0);
            givens(&mut r1, &mut r2, 0);
            givens(&mut r1, &mut r3, 0);
            givens(&mut r1, &mut r4, 0);
            // Remaining rows r0, r2, r3, r4 are in δx only; triangularise to 2 rows.
            givens(&mut r0, &mut r2, 1);
            givens(&mut r0, &mut r3, 1);
            givens(&mut r0, &mut r4, 1);
            givens(&mut r2, &mut r3, 2);
            givens(&mut r2, &mut r4, 2);
            // r1 = [ρ, t01, t02 | g]: Q(δx, δu) = (ρ δu + t·δx + g)² + ‖rows(δx)‖².
            let rho = r1[0];
            let g = r1[3];
            let (lo, hi) = (lower - ub, upper - ub);
            let k_free = -g / rho;
            let q_u = 2.0 * rho * g;
            let q_uu = 2.0 * rho * rho;
            if k_free < lo || k_free > hi {
                // Clamped (Tassa's rule): feed-forward to the bound, zero feedback; fold the
                // u-row with δu fixed back into the value function.
                let kc = k_free.clamp(lo, hi);
                self.clamped[k] = true;
                self.kff[k] = kc;
                self.kfb[k] = [0.0; 2];
                let mut a = [r1[1], r1[2], g + rho * kc];
                let mut b = [r0[1], r0[2], r0[3]];
                let mut c = [r2[1], r2[2], r2[3]];
                givens(&mut b, &mut a, 0);
                givens(&mut c, &mut a, 1);
                value = SqrtValue {
                    s: [[b[0], b[1]], [0.0, c[1]]],
                    v: [b[2], c[2]],
                };
                d1 += q_u * kc;
                d2 += 0.5 * q_uu * kc * kc;
            } else {
                self.clamped[k] = false;
                self.kff[k] = k_free;
                self.kfb[k] = [-r1[1] / rho, -r1[2] / rho];
                value = SqrtValue {
                    s: [[r0[1], r0[2]], [0.0, r2[2]]],
                    v: [r0[3], r2[3]],
                };
                d1 += q_u * k_free;
                d2 += 0.5 * q_uu * k_free * k_free;
            }
        }
        (d1, d2)
    }
}

fn validate(p: &CarriageProblem, opts: &DdpOptions, out_len: usize, capacity: usize) -> Result<()> {
    let n1 = p.reference.len();
    if n1 < 2 {
        return Err(ModelError::invalid(
            "reference",
            format!("{n1} samples"),
            "must have at least 2 samples (N ≥ 1)",
        ));
    }
    if n1 > capacity {
        return Err(ModelError::invalid(
            "reference",
            format!("{n1} samples"),
            format!("must have at most {capacity} samples (the BoxDdp capacity given to new)"),
        ));
    }
    if let Some((k, v)) = p.reference.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ModelError::invalid(
            format!("reference[{k}]"),
            v,
            "must be finite",
        ));
    }
    if out_len != n1 {
        return Err(ModelError::invalid(
            "out",
            format!("{out_len} samples"),
            format!("must have one sample per reference sample ({n1})"),
        ));
    }
    let check = |field: &str, v: f64, ok: bool, reason: &str| {
        if v.is_finite() && ok {
            Ok(())
        } else {
            Err(ModelError::invalid(field, v, reason))
        }
    };
    check("dt", p.dt, p.dt > 0.0, "must be > 0")?;
    check("c_r", p.c_r, p.c_r > 0.0, "must be > 0")?;
    check("c_a", p.c_a, p.c_a >= 0.0, "must be ≥ 0")?;
    check("lower", p.lower, true, "must be finite")?;
    check(
        "upper",
        p.upper,
        p.upper > p.lower,
        "must be finite and > lower",
    )?;
    if p.c_a.sqrt() / (p.dt * p.dt) > 1e150 || p.c_r.sqrt() > 1e150 {
        return Err(ModelError::invalid(
            "c_a",
            p.c_a,
            "√c_a/dt² and √c_r must be ≤ 1e150 (overflow)",
        ));
    }
    if opts.max_iterations < 1 {
        return Err(ModelError::invalid(
            "ddp.max_iterations",
            opts.max_iterations,
            "must be ≥ 1",
        ));
    }
    check(
        "ddp.tolerance",
        opts.tolerance,
        opts.tolerance > 0.0,
        "must be > 0",
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn givens_zeroes_and_keeps_norm() {
        let mut a = [3.0, 1.0, 2.0];
        let mut b = [4.0, -1.0, 0.5];
        let before: f64 = a.iter().chain(b.iter()).map(|v| v * v).sum();
        givens(&mut a, &mut b, 0);
        let after: f64 = a.iter().chain(b.iter()).map(|v| v * v).sum();
        assert_eq!(b[0], 0.0);
        assert!((a[0] - 5.0).abs() < 1e-15);
        assert!((before - after).abs() < 1e-13);
    }
}
