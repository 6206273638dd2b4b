//! The six metrics of da Silva & Santos (2019), each to be maximised (model/docs/MODEL.md §5), plus κ(J).
//!
//! Condition numbers and φ5 need extreme singular values at every sample, thousands of times per
//! plan, and iterative SVDs were most of a sample's cost. They come instead from the structure
//! J = A⁻¹B with B = [diag(b_θ) diag(b_ζ)], so that BBᵀ = D = diag(b_θ,i² + b_ζ,i²) is diagonal:
//! - κ(A′) = σ_max(A′)·σ_max(A′⁻¹), with A⁻¹ the inverse the Jacobian needs anyway;
//! - JJᵀ = A⁻¹DA⁻ᵀ, so J has the singular values of A⁻¹D^½ and κ(J) = κ(D^−½A) (3×3);
//! - J⁺ = Jᵀ(JJᵀ)⁻¹ = BᵀD⁻¹A exactly, so φ5 needs no Gram inverse.
//!
//! Each σ_max is the square root of the largest eigenvalue of a 3×3 symmetric Gram matrix, in
//! closed form ([`sym3_eigenvalues`]). No Gram matrix of an ill-conditioned product is inverted,
//! so κ is as accurate as A⁻¹ itself. `model/tests/metrics_closed_form.rs` checks all of them
//! against nalgebra's SVD of the original matrices. A matrix that is not invertible, or any NaN,
//! gives κ = ∞ (singular), never NaN.

use nalgebra::{Matrix3, SMatrix, SymmetricEigen};

use crate::dynamics::Mat6;
use crate::kinematics::Kinematics;
use crate::robot::Robot;

/// Eigenvalues of a symmetric 3×3 matrix, ascending. Only the upper triangle of `s` is read;
/// NaN in, NaN out.
///
/// Closed form (O. K. Smith, "Eigenvalues of a symmetric 3 × 3 matrix", CACM 4(4), 1961): the
/// deviatoric scale p is a sum of squares, so the eigenvalues are accurate to a few ulps of p,
/// except where two of them nearly coincide (|r| → 1, where acos loses half the digits); there,
/// nalgebra's iterative symmetric eigensolver is used instead.
pub fn sym3_eigenvalues(s: &Matrix3<f64>) -> [f64; 3] {
    match smith(s) {
        Smith::Repeated(q) => [q; 3],
        Smith::Nan => [f64::NAN; 3],
        Smith::Close { .. } => sym3_eigenvalues_iterative(s),
        Smith::Spread { q, p, r } => {
            let phi = r.acos() / 3.0;
            let hi = q + 2.0 * p * phi.cos();
            let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
            let mid = 3.0 * q - hi - lo;
            [lo, mid.clamp(lo, hi), hi]
        }
    }
}

/// The cases of Smith's closed form for a symmetric 3×3 matrix S (upper triangle read).
enum Smith {
    /// S = qI.
    Repeated(f64),
    /// Some entry is NaN.
    Nan,
    /// Two eigenvalues nearly coincide (|r| > 1 − 1e-6): the closed form loses digits for
    /// that pair (r → 1: the two smallest; r → −1: the two largest), not for the third.
    Close { q: f64, p: f64, r: f64 },
    /// Eigenvalues q + 2p·cos(acos(r)/3 + 2πk/3), k = 0, 1, 2.
    Spread { q: f64, p: f64, r: f64 },
}

#[inline]
fn smith(s: &Matrix3<f64>) -> Smith {
    let (a00, a01, a02) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (a11, a12, a22) = (s[(1, 1)], s[(1, 2)], s[(2, 2)]);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off;
    if p2 == 0.0 {
        return Smith::Repeated(q);
    }
    let p = (p2 / 6.0).sqrt();
    // r = det((S − qI)/p)/2 ∈ [−1, 1]
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = det / (2.0 * p * p * p);
    if r.is_nan() {
        return Smith::Nan;
    }
    if r.abs() > 1.0 - 1e-6 {
        return Smith::Close { q, p, r };
    }
    Smith::Spread { q, p, r }
}

/// Near-repeated spectra: nalgebra's symmetric QR iteration (capped; NaN if it fails).
#[cold]
fn sym3_eigenvalues_iterative(s: &Matrix3<f64>) -> [f64; 3] {
    let full = Matrix3::from_fn(|r, c| if r <= c { s[(r, c)] } else { s[(c, r)] });
    match SymmetricEigen::try_new(full, f64::EPSILON, 1000) {
        Some(e) => {
            let mut v = [e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]];
            v.sort_by(|a, b| a.total_cmp(b));
            v
        }
        None => [f64::NAN; 3],
    }
}

/// Largest eigenvalue of a symmetric 3×3 matrix: [`sym3_eigenvalues`]`(s)[2]` to round-off,
/// without computing the other two and without trigonometry ([`cos_third_acos`]).
///
/// Where the two *smallest* eigenvalues nearly coincide (r → 1) the largest one is still
/// well-conditioned in the closed form: c = cos(acos(r)/3) → 1 is a simple root of 4c³ − 3c = r
/// (slope 9), so an error δr in r moves λ_max by only 2p·δr/9. Only where the two *largest*
/// coincide (r → −1, c → ½, a double root) does it take the iterative solver. Symmetric
/// configurations of the machine (the home pose, where x and y are alike) sit on the first
/// case, so this keeps them off the slow path.
#[inline]
pub fn sym3_max_eigenvalue(s: &Matrix3<f64>) -> f64 {
    match smith(s) {
        Smith::Repeated(q) => q,
        Smith::Nan => f64::NAN,
        Smith::Close { q, p, r } if r > 0.0 => q + 2.0 * p * cos_third_acos(r.min(1.0)),
        Smith::Close { .. } => sym3_eigenvalues_iterative(s)[2],
        Smith::Spread { q, p, r } => q + 2.0 * p * cos_third_acos(r),
    }
}

/// cos(acos(r)/3) for r in [−1 + 1e-6, 1] (Smith's spread case, and r → 1), without trigonometry:
/// the largest root c ∈ [½, 1] of the triple-angle identity 4c³ − 3c = r, by one Halley step
/// from a degree-6 polynomial in √(1 + r) fitted to it (least squares on a dense grid of
/// √(1 + r) ∈ [1e-4, √2]; error below 4e-7). Halley's cubic convergence then gives round-off:
/// relative 1e-16, up to 1e-14 as r → −1 where the root is nearly double and cos(acos(r)/3)
/// itself is as ill-conditioned. The earlier form (a cubic fit, error 1.5e-4, and two Halley
/// steps) had one more division in the chain: each largest eigenvalue is a latency chain of
/// square roots and divisions, and there are three to five of them a sample. Tested against
/// the libm form in `model/tests/it/trig_free.rs`.
#[inline]
pub fn cos_third_acos(r: f64) -> f64 {
    let s = (1.0 + r).sqrt();
    let c = 0.5
        + s * (0.408_241_009_132_205_35
            + s * (-0.055_442_871_214_993_22
                + s * (0.018_313_191_352_874_97
                    + s * (-0.006_753_023_392_755_247
                        + s * (0.001_953_135_644_333_948_5 + s * -0.000_286_082_989_594_188_1)))));
    let f = (4.0 * c * c - 3.0) * c - r;
    let fp = 12.0 * c * c - 3.0;
    c - 2.0 * f * fp / (2.0 * fp * fp - 24.0 * c * f)
}

/// σ_max² of an R×3 matrix: the largest eigenvalue of XᵀX (only its upper triangle is formed).
#[inline]
fn sigma_max_sq<const R: usize>(x: &SMatrix<f64, R, 3>) -> f64 {
    let mut g = Matrix3::zeros();
    for a in 0..3 {
        for b in a..3 {
            let mut acc = 0.0;
            for r in 0..R {
                acc += x[(r, a)] * x[(r, b)];
            }
            g[(a, b)] = acc;
        }
    }
    sym3_max_eigenvalue(&g)
}

/// Condition number from σ_max² of a matrix and of its inverse; ∞ unless both are finite.
#[inline]
fn kappa_from(s2: f64, inv_s2: f64) -> f64 {
    let k = (s2 * inv_s2).sqrt();
    if k.is_finite() {
        k.max(1.0)
    } else {
        f64::INFINITY
    }
}

/// κ(A′): A with its third column divided by L_c (m); dimensionless, ≥ 1, ∞ when A is singular.
pub fn cond_a_normalised(k: &Kinematics, lc: f64) -> f64 {
    match k.a.try_inverse() {
        Some(inv) => cond_a_with_inverse(&k.a, &inv, lc),
        None => f64::INFINITY,
    }
}

/// κ(A′) given A and A⁻¹ (both 3×3): A′ = A·diag(1, 1, 1/L_c), A′⁻¹ = diag(1, 1, L_c)·A⁻¹.
pub fn cond_a_with_inverse(a: &Matrix3<f64>, a_inv: &Matrix3<f64>, lc: f64) -> f64 {
    let mut an = *a;
    let mut inv = *a_inv;
    for r in 0..3 {
        an[(r, 2)] /= lc;
        inv[(2, r)] *= lc;
    }
    kappa_from(sigma_max_sq(&an), sigma_max_sq(&inv))
}

/// κ of a 3×3 matrix (∞ when it is not invertible).
pub fn cond3(a: Matrix3<f64>) -> f64 {
    match a.try_inverse() {
        Some(inv) => kappa_from(sigma_max_sq(&a), sigma_max_sq(&inv)),
        None => f64::INFINITY,
    }
}

/// d_i = b_θ,i² + b_ζ,i² (redundant: BBᵀ = diag(d)) or b_θ,i² (3RRR).
#[inline]
fn bbt(k: &Kinematics, redundant: bool) -> [f64; 3] {
    let mut d = [0.0; 3];
    for i in 0..3 {
        d[i] = k.b_theta[i] * k.b_theta[i];
        if redundant {
            d[i] += k.b_zeta[i] * k.b_zeta[i];
        }
    }
    d
}

/// κ(J) of the 3×6 Jacobian J = A⁻¹B (3RRR: of its θ block A⁻¹diag(b_θ)), given A⁻¹ (3×3):
/// κ(J) = κ(D^−½A) with D = BBᵀ diagonal. Dimensionless; ∞ when rank-deficient.
pub fn cond_j(k: &Kinematics, a_inv: &Matrix3<f64>, redundant: bool) -> f64 {
    let d = bbt(k, redundant);
    let mut x = k.a; // D^−½·A
    let mut xi = *a_inv; // (D^−½·A)⁻¹ = A⁻¹·D^½
    for i in 0..3 {
        let s = d[i].sqrt();
        for c in 0..3 {
            x[(i, c)] /= s;
            xi[(c, i)] *= s;
        }
    }
    kappa_from(sigma_max_sq(&x), sigma_max_sq(&xi))
}

/// φ2 = −Σ [(l_t − dᵢ)² + 1/(dᵢ − |l2 − l3|) + 1/(l2 + l3 − dᵢ)].
pub fn phi2(robot: &Robot, k: &Kinematics) -> f64 {
    let mut s = 0.0;
    for i in 0..3 {
        let ch = &robot.chains[i];
        let d = k.chains[i].d;
        let lt = (ch.l2 * ch.l2 + ch.l3 * ch.l3).sqrt();
        let lo = d - (ch.l2 - ch.l3).abs();
        let hi = ch.l2 + ch.l3 - d;
        if lo <= 0.0 || hi <= 0.0 {
            return f64::NEG_INFINITY;
        }
        s += (lt - d) * (lt - d) + 1.0 / lo + 1.0 / hi;
    }
    -s
}

/// φ3 = Σ [1/(ζᵢ − ζ_max) − 1/(ζᵢ − ζ_min)]; −∞ on or outside the travel.
pub fn phi3(robot: &Robot, zeta: &[f64; 3]) -> f64 {
    let mut s = 0.0;
    for i in 0..3 {
        let ch = &robot.chains[i];
        let z = zeta[i];
        if !(z > ch.zeta_min && z < ch.zeta_max) {
            return f64::NEG_INFINITY;
        }
        s += 1.0 / (z - ch.zeta_max) - 1.0 / (z - ch.zeta_min);
    }
    s
}

/// ζ_s,i = ([x, y] − gᵢ)·u(γᵢ): the guide coordinate of the platform centroid's projection.
#[inline]
pub fn zeta_s(robot: &Robot, pose: &[f64; 3], i: usize) -> f64 {
    let ch = &robot.chains[i];
    (pose[0] - ch.guide_center.x) * ch.guide_dir.x + (pose[1] - ch.guide_center.y) * ch.guide_dir.y
}

/// φ4 = −Σ 1/|ζᵢ − ζ_s,i|.
pub fn phi4(robot: &Robot, pose: &[f64; 3], zeta: &[f64; 3]) -> f64 {
    let mut s = 0.0;
    for (i, z) in zeta.iter().enumerate() {
        let gap = (z - zeta_s(robot, pose, i)).abs();
        if gap == 0.0 {
            return f64::NEG_INFINITY;
        }
        s += 1.0 / gap;
    }
    -s
}

/// φ5 = 1/σ_max(J_d), J_d = T·M·J⁺ (redundant: J⁺ = BᵀD⁻¹A, 6×3; 3RRR: J⁻¹ = diag(1/b_θ)·A
/// on the θ block, 3×3). `m` is the 6×6 mass matrix (kg, kg·m), `k` the sample's kinematics.
/// 0 where J is rank-deficient.
pub fn phi5(robot: &Robot, m: &Mat6, k: &Kinematics, redundant: bool) -> f64 {
    let mut t = [0.0; 6];
    for i in 0..3 {
        t[i] = robot.chains[i].revolute.transmission;
        t[3 + i] = robot.chains[i].prismatic.transmission;
    }
    let d = bbt(k, redundant);
    let s2 = if redundant {
        // J⁺ rows: θᵢ → (b_θ,i/dᵢ)·aᵢ, ζᵢ → (b_ζ,i/dᵢ)·aᵢ (aᵢ the rows of A), so
        // M·J⁺ = V·A with V's column i = (b_θ,i/dᵢ)·M[:, i] + (b_ζ,i/dᵢ)·M[:, 3 + i] (6×3)
        let mut v = [[0.0_f64; 3]; 6];
        for i in 0..3 {
            let (ft, fz) = (k.b_theta[i] / d[i], k.b_zeta[i] / d[i]);
            for r in 0..6 {
                v[r][i] = ft * m[(r, i)] + fz * m[(r, 3 + i)];
            }
        }
        let mut jd = SMatrix::<f64, 6, 3>::zeros();
        for r in 0..6 {
            for c in 0..3 {
                let x = v[r][0] * k.a[(0, c)] + v[r][1] * k.a[(1, c)] + v[r][2] * k.a[(2, c)];
                jd[(r, c)] = t[r] * x;
            }
        }
        sigma_max_sq(&jd)
    } else {
        let mut inv = k.a; // J₃⁻¹ = diag(1/b_θ)·A
        for i in 0..3 {
            for c in 0..3 {
                inv[(i, c)] /= k.b_theta[i];
            }
        }
        let m3 = m.fixed_view::<3, 3>(0, 0).into_owned();
        let mut jd = m3 * inv;
        for r in 0..3 {
            for c in 0..3 {
                jd[(r, c)] *= t[r];
            }
        }
        sigma_max_sq(&jd)
    };
    if s2 > 0.0 && s2.is_finite() {
        1.0 / s2.sqrt()
    } else {
        0.0
    }
}
