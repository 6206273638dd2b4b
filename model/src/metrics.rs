//! The six metrics of da Silva & Santos (2019), each to be maximised (MODEL.md §5), plus κ(J).
//!
//! Condition numbers use nalgebra's SVD through `try_new` with an iteration cap (plain `SVD::new`
//! can loop forever on pathological input); a failed SVD counts as singular (κ = ∞).

use nalgebra::{Matrix3, SVD};

use crate::dynamics::Mat6;
use crate::kinematics::{Kinematics, Mat36};
use crate::robot::Robot;

const SVD_EPS: f64 = 1e-15;
const SVD_MAX_ITER: usize = 200;

/// κ(A′): A with its third column divided by L_c.
pub fn cond_a_normalised(k: &Kinematics, lc: f64) -> f64 {
    let mut a = k.a;
    for r in 0..3 {
        a[(r, 2)] /= lc;
    }
    cond3(a)
}

/// κ of a 3×3 matrix.
pub fn cond3(a: Matrix3<f64>) -> f64 {
    match SVD::try_new(a, false, false, SVD_EPS, SVD_MAX_ITER) {
        Some(svd) => ratio(svd.singular_values.as_slice()),
        None => f64::INFINITY,
    }
}

fn ratio(s: &[f64]) -> f64 {
    let mut hi: f64 = 0.0;
    let mut lo = f64::INFINITY;
    for &v in s {
        hi = hi.max(v);
        lo = lo.min(v);
    }
    if lo > 0.0 && hi.is_finite() {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// Largest singular value of a 3×3 symmetric positive semi-definite matrix's square root, i.e.
/// for S = XᵀX returns σ_max(X) and σ_min(X).
fn sv_from_gram(s: Matrix3<f64>) -> Option<(f64, f64)> {
    let svd = SVD::try_new(s, false, false, SVD_EPS, SVD_MAX_ITER)?;
    let v = svd.singular_values;
    let hi = v.max().max(0.0).sqrt();
    let lo = v.min().max(0.0).sqrt();
    Some((hi, lo))
}

/// κ(J) of the 3×n Jacobian (n = 6, or the first 3 columns for the 3RRR).
pub fn cond_j(j: &Mat36, redundant: bool) -> f64 {
    if redundant {
        // singular values of J = sqrt(eig(J Jᵀ)); computed by SVD of the 3×3 Gram matrix
        match sv_from_gram(j * j.transpose()) {
            Some((hi, lo)) if lo > 0.0 => hi / lo,
            _ => f64::INFINITY,
        }
    } else {
        cond3(j.fixed_view::<3, 3>(0, 0).into_owned())
    }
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

/// φ5 = 1/σ_max(J_d), J_d = T·M·J⁺ (redundant: J⁺ = Jᵀ(JJᵀ)⁻¹; 3RRR: J⁻¹ on the θ block).
pub fn phi5(robot: &Robot, m: &Mat6, j: &Mat36, redundant: bool) -> f64 {
    let mut t = [0.0; 6];
    for i in 0..3 {
        t[i] = robot.chains[i].revolute.transmission;
        t[3 + i] = robot.chains[i].prismatic.transmission;
    }
    if redundant {
        let jjt = j * j.transpose();
        let Some(inv) = jjt.try_inverse() else {
            return 0.0;
        };
        let pinv = j.transpose() * inv; // 6×3
        let mut jd = m * pinv;
        for r in 0..6 {
            for c in 0..3 {
                jd[(r, c)] *= t[r];
            }
        }
        match sv_from_gram(jd.transpose() * jd) {
            Some((hi, _)) if hi > 0.0 => 1.0 / hi,
            _ => 0.0,
        }
    } else {
        let j3 = j.fixed_view::<3, 3>(0, 0).into_owned();
        let Some(inv) = j3.try_inverse() else {
            return 0.0;
        };
        let m3 = m.fixed_view::<3, 3>(0, 0).into_owned();
        let mut jd = m3 * inv;
        for r in 0..3 {
            for c in 0..3 {
                jd[(r, c)] *= t[r];
            }
        }
        match SVD::try_new(jd, false, false, SVD_EPS, SVD_MAX_ITER) {
            Some(svd) if svd.singular_values.max() > 0.0 => 1.0 / svd.singular_values.max(),
            _ => 0.0,
        }
    }
}
