//! The backward pass: the Riccati recursion of the stage models in square-root (QR) form, with
//! the control rule of the pass (Tassa's box clamp, a given active set, or the interior phase's
//! barrier) applied stage by stage.
//!
//! Why square-root: at the SI defaults (Δt = 5 ms, c_a = 0.003, c_j = 1e-5, c_r = 1) the weights
//! per unit of ζ are c_a/Δt⁴ ≈ 5·10⁶ and c_j/Δt⁶ ≈ 6·10⁸ against c_r = 1, so the QP Hessian has a
//! condition number near 10¹⁰. Forming and subtracting the Schur complement
//! Q_xx − Q_xu Q_uu⁻¹ Q_ux would lose about ten digits; keeping the value function as
//! V(δx) = ‖S·δx + v‖² (S upper triangular 3×3) and updating it by orthogonal transformations of
//! the residual rows works with the square root of the condition number (about 10⁵).
//!
//! Each stage is one small QR on fixed-size arrays, by Householder reflections (one square root
//! per eliminated column; Givens rotations would take one per eliminated entry): the stage's
//! rows over `[δu, δx0, δx1, δx2 | rhs]` are the three cost residuals, S applied to the next state
//! [δu, δx0, δx1] (the dynamics are a shift) and, in the interior phase, the barrier row. The
//! control column is eliminated first, from the four rows that hold it; the value function is
//! then the triangular factor of what is left, after the stage's control rule has been
//! substituted.

use super::problem::{CarriageProblem, ControlConstraint, State, NX};
use super::BoxDdp;

/// How the backward pass chooses each free (box) stage's control.
#[derive(Debug, Clone, Copy)]
pub(super) enum Rule {
    /// Tassa's box-QP for a 1-D control: the unconstrained minimiser of the stage's Q-function,
    /// clamped to [lo − ū, hi − ū] with zero feedback when it leaves the box (the bounds may be
    /// ±∞: an unconstrained pass).
    Clamp(f64, f64),
    /// A given active set (`BoxDdp::active`: −1 on `lo`, +1 on `hi`, 0 free): an active stage's
    /// control goes to its bound with zero feedback, a free one is unconstrained.
    Set(f64, f64),
    /// Interior phase: the primal–dual barrier term ½ Σ_k δu² + b_k δu of the box
    /// (Σ_k = y_l/s_l + y_u/s_u, b_k = σμ/s_u − σμ/s_l, s_l = u − lo, s_u = hi − u) added as one
    /// more residual row; `(σμ, lo, hi)`. No clamp.
    Barrier(f64, f64, f64),
}

/// Reflect rows `first..M` of `rows` so that column `col` is zero below row `first`
/// (a Householder reflection, columns `col..W`). Rows are [coefficients..., rhs].
#[inline(always)]
fn reflect<const W: usize, const M: usize>(rows: &mut [[f64; W]; M], col: usize, first: usize) {
    let mut sq = 0.0;
    for r in first..M {
        sq += rows[r][col] * rows[r][col];
    }
    if sq == 0.0 {
        return;
    }
    let sigma = sq.sqrt();
    let a0 = rows[first][col];
    // α = −sign(a0)·σ; v = a − α e_first; vᵀv = 2σ(σ + |a0|).
    let alpha = if a0 >= 0.0 { -sigma } else { sigma };
    let v0 = a0 - alpha;
    let beta = 1.0 / (sigma * (sigma + a0.abs()));
    for c in col + 1..W {
        let mut dot = v0 * rows[first][c];
        for r in first + 1..M {
            dot += rows[r][col] * rows[r][c];
        }
        let f = dot * beta;
        rows[first][c] -= f * v0;
        for r in first + 1..M {
            rows[r][c] -= f * rows[r][col];
        }
    }
    rows[first][col] = alpha;
    for r in first + 1..M {
        rows[r][col] = 0.0;
    }
}

/// QR of the first `cols` columns of `rows` (each [coefficients..., rhs]): afterwards row i <
/// `cols` has zeros left of column i and every row ≥ `cols` is zero in those columns.
#[inline(always)]
pub(super) fn triangularise<const W: usize, const M: usize>(rows: &mut [[f64; W]; M], cols: usize) {
    for c in 0..cols {
        reflect(rows, c, c);
    }
}

/// Value function V(δx) = ‖S δx + v‖² (+ a constant), S upper triangular 3×3.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SqrtValue {
    pub(super) s: [[f64; NX]; NX],
    pub(super) v: State,
}

impl SqrtValue {
    /// Triangularise rows [j0, j1, j2 | e] (at least three) into S, v.
    #[inline(always)]
    pub(super) fn from_rows<const M: usize>(mut rows: [[f64; NX + 1]; M]) -> Self {
        triangularise(&mut rows, NX);
        let mut value = SqrtValue::default();
        for i in 0..NX {
            value.s[i] = [rows[i][0], rows[i][1], rows[i][2]];
            value.v[i] = rows[i][NX];
        }
        value
    }
}

impl BoxDdp {
    /// Backward pass around the nominal (xs, us). Fills kff, kfb, clamped and the control rows
    /// (ρ, t, g) of every stage (Q(δx, δu) = (ρ δu + t·δx + g)² + terms in δx only); returns
    /// the model's expected change coefficients (d1, d2): ΔJ(α) = α d1 + α² d2.
    ///
    /// A fixed control (stage 0) enters with δu = c, c = value − ū, and no feedback; the control
    /// tied to the state (stage N−1) with δu = δx`[0]` + c, c = x̄`[0]` − ū. The nominal always
    /// satisfies both (every nominal comes from a rollout), so c = 0.
    pub(super) fn backward(&mut self, problem: &CarriageProblem, rule: Rule) -> (f64, f64) {
        let n = problem.horizon();
        let term = problem.terminal();
        let e = term.residuals(self.xs[n]);
        let j = term.jacobians();
        let mut rows = [[0.0; NX + 1]; 4];
        for (row, (ji, ei)) in rows.iter_mut().zip(j.iter().zip(e)) {
            *row = [ji[0], ji[1], ji[2], ei];
        }
        let mut value = SqrtValue::from_rows(rows);
        let (mut d1, mut d2) = (0.0, 0.0);
        for k in (0..n).rev() {
            let m = problem.running(k);
            let (xb, ub) = (self.xs[k], self.us[k]);
            let e = m.residuals(xb, ub);
            let jac = m.jacobians();
            let s = &value.s;
            // The rows that hold δu: a(k), j(k), S's first row on [δu, δx0, δx1], the barrier.
            let mut top = [
                [jac[1][0], jac[1][1], jac[1][2], jac[1][3], e[1]],
                [jac[2][0], jac[2][1], jac[2][2], jac[2][3], e[2]],
                [s[0][0], s[0][1], s[0][2], 0.0, value.v[0]],
                [0.0; NX + 2],
            ];
            if let (Rule::Barrier(sm, bl, bu), ControlConstraint::Box) = (rule, m.constraint) {
                let (sl, su) = (ub - bl, bu - ub);
                let sigma = self.yl[k] / sl + self.yu[k] / su;
                let a = (0.5 * sigma).sqrt();
                top[3] = [a, 0.0, 0.0, 0.0, (sm / su - sm / sl) / (2.0 * a)];
            }
            // Eliminate δu into row 0: Q(δx, δu) = (ρ δu + t·δx + g)² + ‖rows 1..(δx)‖² + the
            // rows without δu (tracking, S's other rows).
            reflect(&mut top, 0, 0);
            let rho = top[0][0];
            let t = [top[0][1], top[0][2], top[0][3]];
            let g = top[0][NX + 1];
            self.qrho[k] = rho;
            self.qt[k] = t;
            self.qg[k] = g;
            let q_u = 2.0 * rho * g;
            let q_uu = 2.0 * rho * rho;
            // δu = kc + fb·δx for this stage, and whether it is a clamped box control.
            let unclamped = |rho: f64| (-g / rho, [-t[0] / rho, -t[1] / rho, -t[2] / rho]);
            let (kc, fb, clamped) = match (m.constraint, rule) {
                (ControlConstraint::Box, Rule::Clamp(lower, upper)) => {
                    let (lo, hi) = (lower - ub, upper - ub);
                    let k_free = -g / rho;
                    if k_free < lo || k_free > hi {
                        // Clamped (Tassa's rule): feed-forward to the bound, zero feedback.
                        (k_free.clamp(lo, hi), [0.0; NX], true)
                    } else {
                        let (kc, fb) = unclamped(rho);
                        (kc, fb, false)
                    }
                }
                (ControlConstraint::Box, Rule::Set(lower, upper)) => match self.active[k] {
                    0 => {
                        let (kc, fb) = unclamped(rho);
                        (kc, fb, false)
                    }
                    a => (if a < 0 { lower } else { upper } - ub, [0.0; NX], true),
                },
                (ControlConstraint::Box, Rule::Barrier(..)) => {
                    let (kc, fb) = unclamped(rho);
                    (kc, fb, false)
                }
                (ControlConstraint::Fixed(v), _) => (v - ub, [0.0; NX], false),
                (ControlConstraint::TiedToState, _) => (xb[0] - ub, [1.0, 0.0, 0.0], false),
            };
            self.clamped[k] = clamped;
            self.kff[k] = kc;
            self.kfb[k] = fb;
            d1 += q_u * kc;
            d2 += 0.5 * q_uu * kc * kc;
            // Value function: substitute δu = kc + fb·δx into row 0 (the only one left with δu)
            // and triangularise in δx with the other rows. For a free, unclamped control row 0
            // then vanishes identically (that is the minimisation over δu): drop the rounding.
            let row0 = if !clamped && m.constraint == ControlConstraint::Box {
                [0.0; NX + 1]
            } else {
                [
                    t[0] + rho * fb[0],
                    t[1] + rho * fb[1],
                    t[2] + rho * fb[2],
                    g + rho * kc,
                ]
            };
            let x = |r: &[f64; NX + 2]| [r[1], r[2], r[3], r[4]];
            let vrows = [
                x(&top[1]),
                x(&top[2]),
                x(&top[3]),
                [jac[0][1], 0.0, 0.0, e[0]],
                [s[1][1], s[1][2], 0.0, value.v[1]],
                [0.0, s[2][2], 0.0, value.v[2]],
                row0,
            ];
            value = SqrtValue::from_rows(vrows);
        }
        (d1, d2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_zeroes_the_column_and_keeps_norms() {
        let mut rows = [[3.0, 1.0, 2.0], [4.0, -1.0, 0.5], [0.0, 2.0, -3.0]];
        let col_norm =
            |rows: &[[f64; 3]; 3], c: usize| rows.iter().map(|r| r[c] * r[c]).sum::<f64>();
        let before: Vec<f64> = (0..3).map(|c| col_norm(&rows, c)).collect();
        let gram = |rows: &[[f64; 3]; 3]| rows.iter().map(|r| r[1] * r[2]).sum::<f64>();
        let g0 = gram(&rows);
        reflect(&mut rows, 0, 0);
        assert_eq!(rows[1][0], 0.0);
        assert_eq!(rows[2][0], 0.0);
        assert!((rows[0][0].abs() - 5.0).abs() < 1e-15);
        for c in 0..3 {
            assert!((before[c] - col_norm(&rows, c)).abs() < 1e-13);
        }
        assert!((g0 - gram(&rows)).abs() < 1e-13);
    }
}
