//! Exact derivatives of φ_local and of the plan cost (model/docs/MODEL.md §5–6), by forward-mode
//! automatic differentiation ([`crate::autodiff`]).
//!
//! Why it exists: the local scheme needs ∇φ_local and its Hessian with respect to ζ at every
//! sub-step, and `direct_global`'s refinement needs the gradient of the plan cost with respect to
//! its six end values. This module is the one sample evaluation of [`super::sample`] written
//! once more, generic over the scalar type ([`Real`]): instantiated with [`D2`] (for three variables
//! its packed form [`H3`]) it gives the value, gradient and Hessian in one pass; with [`D1`] the value and gradient. The `f64` evaluation of
//! the rest of [`super`] is untouched (the generic code is a separate path, so it cannot slow
//! it down); tests check the generic path at `f64` against it, and the derivatives against
//! central differences.
//!
//! Structure exploited:
//! - chain i's pose and rates depend on (ζᵢ, ζ̇ᵢ, ζ̈ᵢ) alone, so for the local scheme each chain
//!   is differentiated in one variable ([`D2<1>`]) and lifted into the three-variable number;
//! - φ2, φ3, φ4 are sums of per-chain terms (their Hessian is diagonal, and the lifting gives it
//!   exactly);
//! - φ6 = −‖τ‖∞ is a max: the derivative is that of the active entry (largest |τⱼ| of the real
//!   parts), the usual one-sided choice at a non-smooth point;
//! - the largest eigenvalues behind κ(A′) and φ5 are computed in `f64` by the closed form of
//!   [`metrics::sym3_eigenvalues`] and given their derivatives by one Newton step on the
//!   characteristic polynomial in the dual type (exact first derivatives) and the exact
//!   second-order correction of that step (a rank-one update with numbers), so no derivative
//!   goes through `acos` at a near-repeated spectrum;
//! - M is never formed: φ5 needs only M·J⁺, which M's structure (a per-chain 2 × 2 block, the
//!   rank-one rows of the links' coupling, and the sum of weighted outer products of the twist
//!   rows) gives directly, with J·J⁺ = I replacing the products of J's rows with J⁺. A unit test
//!   checks φ5 and the torques against the plain evaluation (which forms M) to round-off.
//!
//! Where the `f64` evaluation gives −∞ (unreachable, singular, outside the travel) these
//! functions give `None`. Everything is fixed-size and allocation-free.

use crate::autodiff::{Real, D1, D2, H3};
use crate::kinematics::rot;
use crate::metrics;
use crate::robot::{Chain, Link, Robot};
use crate::settings::Settings;

/// One chain's share of a sample in a generic scalar: what the assembly needs.
#[derive(Debug, Clone, Copy)]
pub struct ChainT<T> {
    /// R(α)·pᵢ (m): does not depend on the carriage.
    pub rp: [f64; 2],
    /// dᵢ (m).
    pub d: T,
    /// u(θᵢ).
    pub ut: [T; 2],
    /// u(βᵢ).
    pub ub: [T; 2],
    /// sin(βᵢ − θᵢ).
    pub sin_bt: T,
    /// [θ̇ᵢ, β̇ᵢ, θ̈ᵢ, β̈ᵢ] (rad/s, rad/s²).
    pub rates: [T; 4],
}

impl<T: Real> ChainT<T> {
    /// The same chain part with every scalar mapped by `f` (used to lift one-variable numbers).
    #[inline(always)]
    pub fn map<U: Real>(&self, f: impl Fn(T) -> U) -> ChainT<U> {
        ChainT {
            rp: self.rp,
            d: f(self.d),
            ut: [f(self.ut[0]), f(self.ut[1])],
            ub: [f(self.ub[0]), f(self.ub[1])],
            sin_bt: f(self.sin_bt),
            rates: [
                f(self.rates[0]),
                f(self.rates[1]),
                f(self.rates[2]),
                f(self.rates[3]),
            ],
        }
    }
}

#[inline]
fn cross<T: Real>(a: &[T; 2], b: &[T; 2]) -> T {
    a[0] * b[1] - a[1] * b[0]
}

/// Chain i's pose and rates (model/docs/MODEL.md §2–3) for ζᵢ (m), ζ̇ᵢ (m/s), ζ̈ᵢ (m/s²) at the
/// platform state (X, Ẋ, Ẍ); `None` where the chain cannot close.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn chain_t<T: Real>(
    ch: &Chain,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: T,
    zeta_dot: T,
    zeta_ddot: T,
) -> Option<ChainT<T>> {
    let gd = ch.guide_dir;
    let a = [
        zeta * gd.x + ch.guide_center.x,
        zeta * gd.y + ch.guide_center.y,
    ];
    let rpv = rot(pose[2], &ch.anchor);
    let rp = [rpv.x, rpv.y];
    let c = [pose[0] + rp[0], pose[1] + rp[1]];
    let rho = [T::cst(c[0]) - a[0], T::cst(c[1]) - a[1]];
    let d = (rho[0] * rho[0] + rho[1] * rho[1]).sqrt();
    let dv = d.re();
    let lo = (ch.l2 - ch.l3).abs();
    let hi = ch.l2 + ch.l3;
    if dv.is_nan() || dv < lo || dv > hi || dv == 0.0 {
        return None;
    }
    let cos_arg = (d * d + (ch.l2 * ch.l2 - ch.l3 * ch.l3)) / (d * (2.0 * ch.l2));
    let theta = rho[1].atan2(rho[0]) + cos_arg.acos_clamped() * ch.elbow;
    let (st, ct) = theta.sin_cos();
    let ut = [ct, st];
    let cb = [
        T::cst(c[0]) - (a[0] + ct * ch.l2),
        T::cst(c[1]) - (a[1] + st * ch.l2),
    ];
    let beta = cb[1].atan2(cb[0]);
    let sin_bt = (beta - theta).sin();
    let ub = [beta.cos(), beta.sin()];
    // rates: W·[θ̇, β̇]ᵀ = Ċ − Ȧ, W·[θ̈, β̈]ᵀ = C̈ − Ä + l2·θ̇²·u(θ) + l3·β̇²·u(β)
    let (ad, add) = (pose_dot[2], pose_ddot[2]);
    let perp = [-rp[1], rp[0]];
    let c_dot = [pose_dot[0] + perp[0] * ad, pose_dot[1] + perp[1] * ad];
    let c_ddot = [
        pose_ddot[0] + perp[0] * add - rp[0] * (ad * ad),
        pose_ddot[1] + perp[1] * add - rp[1] * (ad * ad),
    ];
    let w1 = [-ut[1] * ch.l2, ut[0] * ch.l2];
    let w2 = [-ub[1] * ch.l3, ub[0] * ch.l3];
    let det = cross(&w1, &w2);
    let inv_det = det.recip();
    let r1 = [
        T::cst(c_dot[0]) - zeta_dot * gd.x,
        T::cst(c_dot[1]) - zeta_dot * gd.y,
    ];
    let td = cross(&r1, &w2) * inv_det;
    let bd = cross(&w1, &r1) * inv_det;
    let (t2, b2) = (td * td * ch.l2, bd * bd * ch.l3);
    let r2 = [
        T::cst(c_ddot[0]) - zeta_ddot * gd.x + ut[0] * t2 + ub[0] * b2,
        T::cst(c_ddot[1]) - zeta_ddot * gd.y + ut[1] * t2 + ub[1] * b2,
    ];
    let tdd = cross(&r2, &w2) * inv_det;
    let bdd = cross(&w1, &r2) * inv_det;
    Some(ChainT {
        rp,
        d,
        ut,
        ub,
        sin_bt,
        rates: [td, bd, tdd, bdd],
    })
}

/// Largest eigenvalue of a symmetric 3×3 matrix `s` (upper triangle read): the `f64` closed form
/// at the real parts, then one Newton step on p(λ) = det(S − λI) = 0 in `T` and the exact
/// second-order correction. Where the top eigenvalue is repeated (no derivative exists) the
/// `f64` value is returned as a constant.
///
/// From the root λ₀ held constant, the step λ₁ = λ₀ − p/p_λ has the exact gradient
/// λ_i = −p_i/p_λ, and its Hessian lacks only the curvature of p in λ: differentiating
/// p(S(ζ), λ(ζ)) = 0 twice, λ_ij = λ₁,ij − (p_λλ/p_λ)·λ_i·λ_j, with p_λ = −Σ (principal 2 × 2
/// minors of S − λI) (a function of ζ in the step) and p_λλ = 2·tr(S − λI) (its value). A
/// second Newton step gives the same to round-off, at twice the cost; without the correction
/// the derivative tests fail.
#[inline(always)]
fn lam_max<T: Real>(s: &[[T; 3]; 3]) -> T {
    let re = nalgebra::Matrix3::from_fn(|r, c| if r <= c { s[r][c].re() } else { s[c][r].re() });
    let l0 = metrics::sym3_max_eigenvalue(&re);
    let a00 = s[0][0] - l0;
    let a11 = s[1][1] - l0;
    let a22 = s[2][2] - l0;
    let (a01, a02, a12) = (s[0][1], s[0][2], s[1][2]);
    let m0 = a11 * a22 - a12 * a12;
    let m1 = a00 * a22 - a02 * a02;
    let m2 = a00 * a11 - a01 * a01;
    let p = a00 * m0 - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02);
    let dp = -(m0 + m1 + m2);
    if !(dp.re() != 0.0 && dp.re().is_finite()) {
        return T::cst(l0);
    }
    let ddp = 2.0 * (a00.re() + a11.re() + a22.re());
    let l1 = -(p / dp) + l0;
    l1.chain(l1.re(), 1.0, -ddp / dp.re())
}

/// Gram matrix XᵀX (3×3, upper triangle) of an R×3 matrix given by rows.
#[inline(always)]
fn gram<T: Real, const R: usize>(x: &[[T; 3]; R]) -> [[T; 3]; 3] {
    let mut g = [[T::cst(0.0); 3]; 3];
    for a in 0..3 {
        for b in a..3 {
            let mut s = x[0][a] * x[0][b];
            for r in 1..R {
                s += x[r][a] * x[r][b];
            }
            g[a][b] = s;
        }
    }
    g
}

/// Inertial wrench at the pivot w = Z·[a_p, ω̇] + N·[v_p, ω] given (sin φ, cos φ) (§4).
#[inline(always)]
fn wrench<T: Real>(l: &Link, sn: T, cs: T, omega: T, acc: [T; 3]) -> [T; 3] {
    let ms = l.mass * l.com;
    let (cx, cy) = (sn * -ms, cs * ms);
    let w2 = omega * omega * ms;
    [
        acc[0] * l.mass + cx * acc[2] - w2 * cs,
        acc[1] * l.mass + cy * acc[2] - w2 * sn,
        cx * acc[0] + cy * acc[1] + acc[2] * l.inertia_pivot,
    ]
}

/// Per-sample terms of the cost: φ1..φ5 and the actuator torques τ (N·m, six inputs), the
/// redundant machine, from the three chain parts; `None` where the `f64` evaluation is −∞
/// (singular by the thresholds of `settings`, A not invertible, outside the travel).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn sample_terms<T: Real>(
    robot: &Robot,
    settings: &Settings,
    parts: &[ChainT<T>; 3],
    pose: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[T; 3],
    zeta_ddot: &[T; 3],
) -> Option<([T; 5], [T; 6])> {
    let zero = T::cst(0.0);
    let mut a = [[zero; 3]; 3];
    let mut b_theta = [zero; 3];
    let mut b_zeta = [zero; 3];
    for i in 0..3 {
        let ch = &robot.chains[i];
        let p = &parts[i];
        let sb = p.sin_bt.re();
        if sb == 0.0 || sb.is_nan() || sb.abs() < settings.min_serial_sine {
            return None;
        }
        let perp = [-p.rp[1], p.rp[0]];
        a[i] = [
            p.ub[0] * ch.l3,
            p.ub[1] * ch.l3,
            (p.ub[0] * perp[0] + p.ub[1] * perp[1]) * ch.l3,
        ];
        b_theta[i] = p.sin_bt * (ch.l2 * ch.l3);
        b_zeta[i] = (p.ub[0] * ch.guide_dir.x + p.ub[1] * ch.guide_dir.y) * ch.l3;
    }
    // A⁻¹ by the adjugate
    #[inline(always)]
    fn minor<T: Real>(a: &[[T; 3]; 3], r0: usize, r1: usize, c0: usize, c1: usize) -> T {
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    }
    let adj = [
        [
            minor(&a, 1, 2, 1, 2),
            -minor(&a, 0, 2, 1, 2),
            minor(&a, 0, 1, 1, 2),
        ],
        [
            -minor(&a, 1, 2, 0, 2),
            minor(&a, 0, 2, 0, 2),
            -minor(&a, 0, 1, 0, 2),
        ],
        [
            minor(&a, 1, 2, 0, 1),
            -minor(&a, 0, 2, 0, 1),
            minor(&a, 0, 1, 0, 1),
        ],
    ];
    let det = a[0][0] * adj[0][0] + a[0][1] * adj[1][0] + a[0][2] * adj[2][0];
    if det.re() == 0.0 || !det.re().is_finite() {
        return None;
    }
    let inv_det = det.recip();
    let mut inv = adj;
    for row in inv.iter_mut() {
        for x in row.iter_mut() {
            *x = *x * inv_det;
        }
    }
    // κ(A′) = σ_max(A′)·σ_max(A′⁻¹)
    let lc = robot.characteristic_length;
    let mut an = a;
    let mut invn = inv;
    for r in 0..3 {
        an[r][2] = an[r][2] / lc;
        invn[2][r] *= lc;
    }
    let kappa = (lam_max(&gram(&an)) * lam_max(&gram(&invn))).sqrt();
    if kappa.re().is_nan() || kappa.re() > settings.max_condition {
        return None;
    }
    // J = A⁻¹B
    let mut j = [[zero; 6]; 3];
    for r in 0..3 {
        for i in 0..3 {
            j[r][i] = inv[r][i] * b_theta[i];
            j[r][i + 3] = inv[r][i] * b_zeta[i];
        }
    }
    // φ2, φ3, φ4: per-chain terms
    let mut phi2 = zero;
    let mut phi3 = zero;
    let mut phi4 = zero;
    for i in 0..3 {
        let ch = &robot.chains[i];
        let d = parts[i].d;
        let lt = (ch.l2 * ch.l2 + ch.l3 * ch.l3).sqrt();
        let lo = d - (ch.l2 - ch.l3).abs();
        let hi = -d + (ch.l2 + ch.l3);
        if lo.re() <= 0.0 || hi.re() <= 0.0 {
            return None;
        }
        let e = -d + lt;
        phi2 -= e * e + lo.recip() + hi.recip();
        let z = zeta[i];
        if !(z.re() > ch.zeta_min && z.re() < ch.zeta_max) {
            return None;
        }
        phi3 += (z - ch.zeta_max).recip() - (z - ch.zeta_min).recip();
        let gap = (z - metrics::zeta_s(robot, pose, i)).abs();
        if gap.re() == 0.0 {
            return None;
        }
        phi4 -= gap.recip();
    }
    // inverse dynamics (model/docs/MODEL.md §4), the structured sums of dynamics::inverse_dynamics.
    // M itself is never formed: only M·J⁺ enters the cost (φ5), and M's structure gives that
    // product directly (below). M = Mc + N + Nᵀ + Σₖ αₖ·rₖᵀ·rₖ, where per chain i:
    // - Mc: the 2 × 2 block of (θᵢ, ζᵢ), m_θθ and m_ζζ constant, m_θζ a function of θᵢ;
    // - N: rows θᵢ and ζᵢ are e_θ,ᵢ·wᵢ and e_ζ,ᵢ·wᵢ, wᵢ the twist row of β̇ᵢ;
    // - rₖ: w₀, w₁, w₂ with αₖ the links' 2 pivot inertias, then J's rows with the platform's
    //   mass, mass, inertia.
    let mut rows = [[zero; 6]; 3];
    let mut m_tz = [zero; 3];
    let mut m_tt = [0.0_f64; 3];
    let mut m_zz = [0.0_f64; 3];
    let mut e_t = [zero; 3];
    let mut e_z = [zero; 3];
    // wᵢ·J⁺ = fᵢ·[cos θᵢ, sin θᵢ, uᵣ] − hᵢ·J⁺[ζᵢ] (the row's J part times J·J⁺ = I)
    let mut w_pinv_f = [[zero; 3]; 3];
    let mut w_h = [zero; 3];
    let mut alpha = [0.0_f64; 6];
    let mut tau = [zero; 6];
    for i in 0..3 {
        let ch = &robot.chains[i];
        let p = &parts[i];
        let (ti, zi) = (i, 3 + i);
        let g = ch.guide_dir;
        let gg = g.norm_squared();
        let [td, bd, tdd, bdd] = p.rates;
        tau[zi] += zeta_ddot[i] * ch.carriage_mass;
        let l1 = &ch.link1;
        let (ct, st) = (p.ut[0], p.ut[1]);
        let ms1 = l1.mass * l1.com;
        let a_acc = [zeta_ddot[i] * g.x, zeta_ddot[i] * g.y];
        let w1 = wrench(l1, st, ct, td, [a_acc[0], a_acc[1], tdd]);
        tau[ti] += w1[2];
        tau[zi] += w1[0] * g.x + w1[1] * g.y;
        // link 2
        let l2b = &ch.link2;
        let vt = [st * -ch.l2, ct * ch.l2];
        let (cb, sb) = (p.ub[0], p.ub[1]);
        let ms2 = l2b.mass * l2b.com;
        let c2 = [sb * -ms2, cb * ms2];
        // β̇ᵢ = wᵢ·Θ̇ (the twist-map row of dynamics::beta_rate_row)
        let f = (p.sin_bt * (ch.l2 * ch.l3)).recip() * -ch.l2;
        let ur = ct * -p.rp[1] + st * p.rp[0];
        let h = f * (ct * g.x + st * g.y);
        let mut w = [zero; 6];
        for col in 0..6 {
            w[col] = f * (ct * j[0][col] + st * j[1][col] + ur * j[2][col]);
        }
        w[3 + i] -= h;
        m_tt[i] = l1.inertia_pivot + l2b.mass * ch.l2 * ch.l2;
        m_zz[i] = ch.carriage_mass + l1.mass * gg + l2b.mass * gg;
        m_tz[i] = st * (-ms1 * g.x) + ct * (ms1 * g.y) + (vt[0] * g.x + vt[1] * g.y) * l2b.mass;
        e_t[i] = vt[0] * c2[0] + vt[1] * c2[1];
        e_z[i] = c2[0] * g.x + c2[1] * g.y;
        w_pinv_f[i] = [f * ct, f * st, f * ur];
        w_h[i] = h;
        rows[i] = w;
        alpha[i] = l2b.inertia_pivot;
        let ltd = td * td * ch.l2;
        let ltdd = tdd * ch.l2;
        let b_acc = [
            a_acc[0] - st * ltdd - ct * ltd,
            a_acc[1] + ct * ltdd - st * ltd,
        ];
        let w2 = wrench(l2b, sb, cb, bd, [b_acc[0], b_acc[1], bdd]);
        tau[ti] += vt[0] * w2[0] + vt[1] * w2[1];
        tau[zi] += w2[0] * g.x + w2[1] * g.y;
        for b in 0..6 {
            tau[b] += w[b] * w2[2];
        }
    }
    let ze = [
        robot.platform_mass,
        robot.platform_mass,
        robot.platform_inertia,
    ];
    for row in 0..3 {
        let f = ze[row] * pose_ddot[row];
        for col in 0..6 {
            tau[col] += j[row][col] * f;
        }
        alpha[3 + row] = ze[row];
    }
    // torques τ = T·τ_g
    let mut torque = [zero; 6];
    let mut tr = [0.0; 6];
    for i in 0..3 {
        tr[i] = robot.chains[i].revolute.transmission;
        tr[3 + i] = robot.chains[i].prismatic.transmission;
    }
    for r in 0..6 {
        torque[r] = tau[r] * tr[r];
    }
    // φ5 = 1/σ_max(T·M·J⁺), J⁺ = BᵀD⁻¹A (6 × 3), J·J⁺ = I
    let mut pinv = [[zero; 3]; 6];
    for i in 0..3 {
        let di = (b_theta[i] * b_theta[i] + b_zeta[i] * b_zeta[i]).recip();
        let (ft, fz) = (b_theta[i] * di, b_zeta[i] * di);
        for c in 0..3 {
            pinv[i][c] = ft * a[i][c];
            pinv[3 + i][c] = fz * a[i][c];
        }
    }
    // M·J⁺ = Mc·J⁺ + N·J⁺ + Nᵀ·J⁺ + Σₖ αₖ·rₖᵀ·(rₖ·J⁺), with
    // - N·J⁺: rows θᵢ, ζᵢ are e_θ,ᵢ·(wᵢ·J⁺), e_ζ,ᵢ·(wᵢ·J⁺);
    // - Nᵀ·J⁺ = Σᵢ wᵢᵀ·(e_θ,ᵢ·J⁺[θᵢ] + e_ζ,ᵢ·J⁺[ζᵢ]);
    // - J's rows: (J[r]·J⁺) = e_r, so their term is entry (c, ρ) ↦ α₃₊ρ·J[ρ][c].
    let mut w_pinv = [[zero; 3]; 3];
    let mut s = [[zero; 3]; 3];
    for i in 0..3 {
        for c in 0..3 {
            let u = w_pinv_f[i][c] - w_h[i] * pinv[3 + i][c];
            w_pinv[i][c] = u;
            s[i][c] = u * alpha[i] + e_t[i] * pinv[i][c] + e_z[i] * pinv[3 + i][c];
        }
    }
    let mut jd = [[zero; 3]; 6];
    for r in 0..6 {
        for c in 0..3 {
            let mut x = j[c][r] * alpha[3 + c];
            for k in 0..3 {
                x += rows[k][r] * s[k][c];
            }
            jd[r][c] = x;
        }
    }
    for i in 0..3 {
        let (ti, zi) = (i, 3 + i);
        for c in 0..3 {
            jd[ti][c] += pinv[ti][c] * m_tt[i] + m_tz[i] * pinv[zi][c] + e_t[i] * w_pinv[i][c];
            jd[zi][c] += m_tz[i] * pinv[ti][c] + pinv[zi][c] * m_zz[i] + e_z[i] * w_pinv[i][c];
        }
    }
    for r in 0..6 {
        for c in 0..3 {
            jd[r][c] *= tr[r];
        }
    }
    let s2 = lam_max(&gram(&jd));
    let phi5 = if s2.re() > 0.0 && s2.re().is_finite() {
        s2.sqrt().recip()
    } else {
        zero
    };
    Some(([-kappa, phi2, phi3, phi4, phi5], torque))
}

/// φ6 = −‖τ‖∞ with the derivative of the active entry (the largest |τⱼ| of the real parts).
#[inline(always)]
pub fn phi6<T: Real>(torque: &[T; 6]) -> T {
    let mut best = 0;
    for r in 1..6 {
        if torque[r].re().abs() > torque[best].re().abs() {
            best = r;
        }
    }
    -torque[best].abs()
}

/// φ_local (model/docs/MODEL.md §5) in `T` from the chain parts: Σ c_k φ_k + c6·φ6.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn local_phi<T: Real>(
    robot: &Robot,
    settings: &Settings,
    parts: &[ChainT<T>; 3],
    pose: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[T; 3],
    zeta_ddot: &[T; 3],
) -> Option<T> {
    let (phi, torque) = sample_terms(robot, settings, parts, pose, pose_ddot, zeta, zeta_ddot)?;
    let c = settings.weights.as_array();
    let mut v = phi6(&torque) * c[5];
    for k in 0..5 {
        v += phi[k] * c[k];
    }
    if v.re().is_nan() {
        None
    } else {
        Some(v)
    }
}

/// φ_local, its gradient (∂/∂ζ, 1/m) and its Hessian (3×3, 1/m²) at ζ (m), with the carriage
/// rates ζ̇ (m/s), ζ̈ (m/s²) held fixed (the local scheme's backward-difference estimates), at
/// the platform state (X, Ẋ, Ẍ); `None` where φ_local is −∞. One pass of second-order forward
/// mode: each chain in one variable, lifted. The result's `h` is the full symmetric Hessian.
///
/// The three-variable numbers are [`H3`], [`D2<3>`] packed into three groups of four lanes
/// (the same operations in the same order: a unit test checks the two agree to the bit).
/// Compiled twice: for AVX, taken when the CPU has it (the packed lanes fill its registers),
/// and for the baseline. Both perform the same operations (nothing is fused), so they agree to
/// the bit; a unit test checks it.
#[allow(clippy::too_many_arguments)]
pub fn local_phi_hessian(
    robot: &Robot,
    settings: &Settings,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[f64; 3],
    zeta_dot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Option<D2<3>> {
    #[cfg(all(target_arch = "x86_64", not(redres_baseline)))]
    {
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX, checked just above.
            return unsafe {
                local_phi_hessian_avx(
                    robot, settings, pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot,
                )
            };
        }
    }
    local_phi_hessian_body(
        robot, settings, pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot,
    )
}

/// [`local_phi_hessian`] with AVX enabled (no FMA).
///
/// # Safety
/// The CPU must have AVX.
#[cfg(all(target_arch = "x86_64", not(redres_baseline)))]
#[target_feature(enable = "avx")]
#[allow(clippy::too_many_arguments)]
unsafe fn local_phi_hessian_avx(
    robot: &Robot,
    settings: &Settings,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[f64; 3],
    zeta_dot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Option<D2<3>> {
    local_phi_hessian_body(
        robot, settings, pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot,
    )
}

/// The body of [`local_phi_hessian`].
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn local_phi_hessian_body(
    robot: &Robot,
    settings: &Settings,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[f64; 3],
    zeta_dot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Option<D2<3>> {
    let mut parts = [ChainT {
        rp: [0.0; 2],
        d: H3::cst(0.0),
        ut: [H3::cst(0.0); 2],
        ub: [H3::cst(0.0); 2],
        sin_bt: H3::cst(0.0),
        rates: [H3::cst(0.0); 4],
    }; 3];
    let mut z = [H3::cst(0.0); 3];
    for i in 0..3 {
        let p = chain_t(
            &robot.chains[i],
            pose,
            pose_dot,
            pose_ddot,
            D2::<1>::var(zeta[i], 0),
            D2::<1>::cst(zeta_dot[i]),
            D2::<1>::cst(zeta_ddot[i]),
        )?;
        parts[i] = p.map(|x| x.lift_h3(i));
        z[i] = H3::var(zeta[i], i);
    }
    let zdd = [
        H3::cst(zeta_ddot[0]),
        H3::cst(zeta_ddot[1]),
        H3::cst(zeta_ddot[2]),
    ];
    local_phi(robot, settings, &parts, pose, pose_ddot, &z, &zdd).map(|d| d.to_d2())
}

/// The same in `f64` (no derivatives): for tests against the plain evaluation.
#[allow(clippy::too_many_arguments)]
pub fn local_phi_value(
    robot: &Robot,
    settings: &Settings,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[f64; 3],
    zeta_dot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Option<f64> {
    let mut parts = [None; 3];
    for i in 0..3 {
        parts[i] = Some(chain_t(
            &robot.chains[i],
            pose,
            pose_dot,
            pose_ddot,
            zeta[i],
            zeta_dot[i],
            zeta_ddot[i],
        )?);
    }
    let parts = [parts[0]?, parts[1]?, parts[2]?];
    local_phi(robot, settings, &parts, pose, pose_ddot, zeta, zeta_ddot)
}

/// φ1..φ5 and τ (N·m) of one sample as first-order dual numbers, with det A (m⁴) and
/// sin(βᵢ − θᵢ) of the real parts for the singularity tracker.
pub type TermsD1<const N: usize> = ([D1<N>; 5], [D1<N>; 6], f64, [f64; 3]);

/// Per-sample cost terms of a sample with carriage motion given as first-order dual numbers in
/// N variables (for `direct_global`: ζ, ζ̇, ζ̈ linear in the six end values): φ1..φ5 and τ with
/// their gradients; `None` where the sample is −∞.
#[allow(clippy::too_many_arguments)]
pub fn sample_terms_d1<const N: usize>(
    robot: &Robot,
    settings: &Settings,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta: &[D1<N>; 3],
    zeta_dot: &[D1<N>; 3],
    zeta_ddot: &[D1<N>; 3],
) -> Option<TermsD1<N>> {
    let mut parts = [None; 3];
    for i in 0..3 {
        parts[i] = Some(chain_t(
            &robot.chains[i],
            pose,
            pose_dot,
            pose_ddot,
            zeta[i],
            zeta_dot[i],
            zeta_ddot[i],
        )?);
    }
    let parts = [parts[0]?, parts[1]?, parts[2]?];
    let sin_bt = [
        parts[0].sin_bt.re(),
        parts[1].sin_bt.re(),
        parts[2].sin_bt.re(),
    ];
    // det A's sign for the tracker: the real parts' rows
    let mut a = nalgebra::Matrix3::zeros();
    for i in 0..3 {
        let ch = &robot.chains[i];
        let p = &parts[i];
        let perp = [-p.rp[1], p.rp[0]];
        a[(i, 0)] = ch.l3 * p.ub[0].re();
        a[(i, 1)] = ch.l3 * p.ub[1].re();
        a[(i, 2)] = ch.l3 * (p.ub[0].re() * perp[0] + p.ub[1].re() * perp[1]);
    }
    let (phi, torque) = sample_terms(robot, settings, &parts, pose, pose_ddot, zeta, zeta_ddot)?;
    Some((phi, torque, a.determinant(), sin_bt))
}

/// The plan cost φ (model/docs/MODEL.md §5) and its gradient with respect to N parameters, for a
/// carriage trajectory given sample by sample as first-order dual numbers by `zeta_at(k) → (ζ,
/// ζ̇, ζ̈)`, visiting every `stride`-th sample (and the last), like [`super::Evaluator::cost`]:
/// means of φ1..φ5 and −max |τ| (the derivative of the active sample and input). (−∞, 0) where
/// the `f64` cost is −∞ (a sign change of det A or of a sin(βᵢ − θᵢ) between visited samples
/// included). Allocation-free.
pub fn cost_gradient<const N: usize, F>(
    robot: &Robot,
    settings: &Settings,
    task: &crate::task::Task,
    stride: usize,
    mut zeta_at: F,
) -> (f64, [f64; N])
where
    F: FnMut(usize) -> ([D1<N>; 3], [D1<N>; 3], [D1<N>; 3]),
{
    let infeasible = (f64::NEG_INFINITY, [0.0; N]);
    let n = task.len();
    let stride = stride.max(1);
    let c = settings.weights.as_array();
    let mut sums = [D1::<N>::cst(0.0); 5];
    let mut count = 0usize;
    let mut max_tau = D1::<N>::cst(0.0);
    let mut previous: Option<(f64, [f64; 3])> = None;
    let mut k = 0;
    loop {
        let (z, zd, zdd) = zeta_at(k);
        let Some((phi, torque, det_a, sin_bt)) = sample_terms_d1(
            robot,
            settings,
            &task.pose[k],
            &task.pose_dot[k],
            &task.pose_ddot[k],
            &z,
            &zd,
            &zdd,
        ) else {
            return infeasible;
        };
        if let Some((d0, s0)) = previous {
            if d0 * det_a < 0.0 || (0..3).any(|i| s0[i] * sin_bt[i] < 0.0) {
                return infeasible;
            }
        }
        previous = Some((det_a, sin_bt));
        for m in 0..5 {
            sums[m] += phi[m];
        }
        count += 1;
        let t = -phi6(&torque);
        if t.v > max_tau.v {
            max_tau = t;
        }
        if k + 1 >= n {
            break;
        }
        k = (k + stride).min(n - 1);
    }
    let mut phi = max_tau * -c[5];
    for m in 0..5 {
        phi += sums[m] * (c[m] / count as f64);
    }
    if phi.v.is_nan() || phi.g.iter().any(|x| !x.is_finite()) {
        infeasible
    } else {
        (phi.v, phi.g)
    }
}

#[cfg(test)]
mod tests {
    //! The baseline build of [`local_phi_hessian`] against the dispatched one (AVX on CPUs
    //! that have it), and its packed numbers ([`H3`]) against [`D2<3>`], to the bit; the
    //! structured M·J⁺ of [`sample_terms`] against the plain evaluation's φ5 and torques.
    //! `model/tests/it/derivatives.rs` checks the derivatives against central differences.
    use super::*;
    use crate::eval::{Actuation, Evaluator};

    /// [`local_phi_hessian_body`] in [`D2<3>`] instead of [`H3`].
    #[allow(clippy::too_many_arguments)]
    fn local_phi_hessian_d2(
        robot: &Robot,
        settings: &Settings,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
    ) -> Option<D2<3>> {
        let mut parts = Vec::new();
        for i in 0..3 {
            let p = chain_t(
                &robot.chains[i],
                pose,
                pose_dot,
                pose_ddot,
                D2::<1>::var(zeta[i], 0),
                D2::<1>::cst(zeta_dot[i]),
                D2::<1>::cst(zeta_ddot[i]),
            )?;
            parts.push(p.map(|x| x.lift::<3>(i)));
        }
        let parts = [parts[0], parts[1], parts[2]];
        let z = [0, 1, 2].map(|i| D2::<3>::var(zeta[i], i));
        let zdd = zeta_ddot.map(D2::<3>::cst);
        local_phi(robot, settings, &parts, pose, pose_ddot, &z, &zdd).map(|mut d| {
            d.h = d.hessian();
            d
        })
    }

    fn bits(d: &D2<3>) -> Vec<u64> {
        let mut v = vec![d.v.to_bits()];
        v.extend(d.g.map(f64::to_bits));
        v.extend(d.h.iter().flatten().map(|x| x.to_bits()));
        v
    }

    /// The signature of [`local_phi_hessian`] and of the builds compared with it.
    type Pass = fn(
        &Robot,
        &Settings,
        &[f64; 3],
        &[f64; 3],
        &[f64; 3],
        &[f64; 3],
        &[f64; 3],
        &[f64; 3],
    ) -> Option<D2<3>>;

    /// `a` and `b` agree to the bit (`None` included) on 2 000 random states, of which more
    /// than 500 are feasible.
    fn assert_same_bits(seed: u64, a: Pass, b: Pass) {
        let robot = Robot::default_prototype();
        let settings = Settings::default();
        let mut rng = crate::eval::testing::Lcg(seed);
        let mut some = 0;
        for _ in 0..2_000 {
            let [pose, pd, pdd, z, zd, zdd] = rng.state();
            let x = a(&robot, &settings, &pose, &pd, &pdd, &z, &zd, &zdd);
            let y = b(&robot, &settings, &pose, &pd, &pdd, &z, &zd, &zdd);
            assert_eq!(x.is_some(), y.is_some(), "at X {pose:?} ζ {z:?}");
            if let (Some(x), Some(y)) = (x, y) {
                assert_eq!(bits(&x), bits(&y), "at X {pose:?} ζ {z:?}");
                some += 1;
            }
        }
        assert!(some > 500, "{some} samples evaluated");
    }

    #[test]
    fn packed_numbers_equal_d2_to_the_bit() {
        assert_same_bits(
            0x9E37_79B9_7F4A_7C15,
            local_phi_hessian_body,
            local_phi_hessian_d2,
        );
    }

    /// φ5 comes from M·J⁺ assembled from M's structure (M never formed): it must be the plain
    /// evaluation's φ5 (M formed, then M·J⁺) to round-off, and so must the torques.
    #[test]
    fn structured_phi5_and_torques_equal_the_plain_evaluation() {
        let robot = Robot::default_prototype();
        let settings = Settings::default();
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        let mut rng = crate::eval::testing::Lcg(0xD1B5_4A32_D192_ED03);
        let (mut some, mut worst) = (0, 0.0_f64);
        for _ in 0..4_000 {
            let [pose, pd, pdd, z, zd, zdd] = rng.state();
            let Ok(plain) = ev.sample(&pose, &pd, &pdd, &z, &zd, &zdd) else {
                continue;
            };
            let parts =
                [0, 1, 2].map(|i| chain_t(&robot.chains[i], &pose, &pd, &pdd, z[i], zd[i], zdd[i]));
            let [Some(p0), Some(p1), Some(p2)] = parts else {
                continue;
            };
            let Some((phi, torque)) =
                sample_terms(&robot, &settings, &[p0, p1, p2], &pose, &pdd, &z, &zdd)
            else {
                continue;
            };
            let e = (phi[4] - plain.phi[4]).abs() / plain.phi[4].abs();
            worst = worst.max(e);
            assert!(
                e < 1e-11,
                "φ5 {} against {} (rel {e:e})",
                phi[4],
                plain.phi[4]
            );
            let scale = plain.torque.iter().fold(1e-3_f64, |m, t| m.max(t.abs()));
            for r in 0..6 {
                let e = (torque[r] - plain.torque[r]).abs() / scale;
                assert!(e < 1e-12, "τ{r} {} against {}", torque[r], plain.torque[r]);
            }
            some += 1;
        }
        eprintln!("{some} samples, worst relative φ5 difference {worst:.1e}");
        assert!(some > 500, "{some} samples evaluated");
    }

    #[test]
    fn the_baseline_build_equals_the_dispatched_one_to_the_bit() {
        assert_same_bits(
            0x2545_F491_4F6C_DD1D,
            local_phi_hessian_body,
            local_phi_hessian,
        );
    }
}
