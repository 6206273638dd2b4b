//! Position, velocity and acceleration kinematics of a 3PRRR (model/docs/MODEL.md §2–3).
//!
//! Everything here is per sample, on fixed-size nalgebra types: no heap allocation. Position IK is
//! the closed-form acos solution per chain (the paper's Weierstrass form without its division by
//! e3 − e2), written without trigonometry: what the rates, dynamics and metrics need are the
//! unit vectors u(θᵢ), u(βᵢ), which are algebraic in the joint positions
//! ([`chain_pose_vectors`]); the angles themselves are only for the plan ([`chain_angles`]).
//! Rates of one chain come from one 2×2 system W·[θ̇, β̇]ᵀ = ρ̇ for velocity and acceleration
//! alike, so no J̇ is ever formed.

use nalgebra::{Matrix3, SMatrix, Vector2, Vector3};

use crate::robot::{Chain, Robot};

/// 3×6 matrix (A⁻¹B, the Jacobian J).
pub type Mat36 = SMatrix<f64, 3, 6>;

/// u(φ) = [cos φ, sin φ].
#[inline]
pub fn u(phi: f64) -> Vector2<f64> {
    Vector2::new(phi.cos(), phi.sin())
}

/// u′(φ) = [−sin φ, cos φ].
#[inline]
pub fn up(phi: f64) -> Vector2<f64> {
    Vector2::new(-phi.sin(), phi.cos())
}

/// Rotation by α applied to p.
#[inline]
pub fn rot(alpha: f64, p: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = alpha.sin_cos();
    Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// a × b = a₁b₂ − a₂b₁.
#[inline]
pub fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Position state of one chain at one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChainPose {
    /// Carriage joint Aᵢ (m).
    pub a: Vector2<f64>,
    /// Passive joint Bᵢ (m).
    pub b: Vector2<f64>,
    /// Platform joint Cᵢ (m).
    pub c: Vector2<f64>,
    /// R(α)·pᵢ (m): Cᵢ relative to the platform centroid.
    pub rp: Vector2<f64>,
    /// dᵢ = |Cᵢ − Aᵢ| (m).
    pub d: f64,
    /// θᵢ (rad); NaN when the pose comes from [`chain_pose_vectors`].
    pub theta: f64,
    /// βᵢ (rad); NaN when the pose comes from [`chain_pose_vectors`].
    pub beta: f64,
    /// sin(βᵢ − θᵢ): zero at a serial (type I) singularity.
    pub sin_bt: f64,
    /// u(θᵢ) = [cos θᵢ, sin θᵢ], kept so that rates and dynamics need no more trigonometry.
    pub u_theta: Vector2<f64>,
    /// u(βᵢ) = [cos βᵢ, sin βᵢ].
    pub u_beta: Vector2<f64>,
}

/// A chain that cannot close: dᵢ outside [|l2 − l3|, l2 + l3].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unreachable {
    /// Chain index, 0-based.
    pub chain: usize,
    /// dᵢ (m).
    pub d: f64,
    /// The bound crossed (m).
    pub limit: f64,
}

/// Position kinematics of the whole machine at one sample, with A and B.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kinematics {
    /// Per chain.
    pub chains: [ChainPose; 3],
    /// A (3×3), rows aᵢ = [l3 cos βᵢ, l3 sin βᵢ, l3 u(βᵢ)·(R(α+π/2)pᵢ)].
    pub a: Matrix3<f64>,
    /// b_ii = l2·l3·sin(βᵢ − θᵢ).
    pub b_theta: [f64; 3],
    /// b_i,i+3 = l3·cos(βᵢ − γᵢ).
    pub b_zeta: [f64; 3],
    /// det A.
    pub det_a: f64,
}

/// Position IK of one chain for pose X and carriage ζ, with the joint angles θᵢ, βᵢ (the
/// quantities of [`chain_pose_vectors`] plus [`chain_angles`]).
#[inline]
pub fn chain_pose(
    ch: &Chain,
    pose: &[f64; 3],
    zeta: f64,
    index: usize,
) -> Result<ChainPose, Unreachable> {
    let mut cp = chain_pose_vectors(ch, pose, pose[2].sin_cos(), zeta, index)?;
    (cp.theta, cp.beta) = chain_angles(ch, &cp);
    Ok(cp)
}

/// Position IK of one chain for pose X and carriage ζ without trigonometry, given
/// `sin_cos_alpha` = (sin α, cos α) of the platform angle α = X₂ (computed once per sample for
/// the three chains). Everything of [`ChainPose`] except the angles: `theta` and `beta` are NaN
/// (no cost needs them; [`chain_angles`] gives them).
///
/// θᵢ = atan2(ρ) + σᵢ·acos(x) with ρ = Cᵢ − Aᵢ and x = (d² + l2² − l3²)/(2·l2·d), so
/// u(θᵢ) = R(σᵢ·acos x)·ρ/d with cos(acos x) = x and sin(acos x) = √((1 − x)(1 + x)) exactly;
/// u(βᵢ) = (Cᵢ − Bᵢ)/|Cᵢ − Bᵢ| and sin(βᵢ − θᵢ) = u(θᵢ) × u(βᵢ). The values equal those of the
/// angles' sines and cosines to round-off.
#[inline]
pub fn chain_pose_vectors(
    ch: &Chain,
    pose: &[f64; 3],
    sin_cos_alpha: (f64, f64),
    zeta: f64,
    index: usize,
) -> Result<ChainPose, Unreachable> {
    let a = ch.guide_center + ch.guide_dir * zeta;
    let (s, c) = sin_cos_alpha;
    let p = &ch.anchor;
    let rp = Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y); // R(α)·pᵢ
    let c = Vector2::new(pose[0], pose[1]) + rp;
    let rho = c - a;
    let d = rho.norm();
    let lo = (ch.l2 - ch.l3).abs();
    let hi = ch.l2 + ch.l3;
    if d.is_nan() || d < lo {
        return Err(Unreachable {
            chain: index,
            d,
            limit: lo,
        });
    }
    if d > hi {
        return Err(Unreachable {
            chain: index,
            d,
            limit: hi,
        });
    }
    if d == 0.0 {
        // l2 = l3 and Cᵢ on Aᵢ: θ is undefined.
        return Err(Unreachable {
            chain: index,
            d,
            limit: lo,
        });
    }
    let x = cos_arg(ch, d);
    // (1 − x) is exact near x = 1 (Sterbenz), so the sine keeps its digits there
    let sn = ch.elbow * ((1.0 - x) * (1.0 + x)).sqrt();
    let (rx, ry) = (rho.x / d, rho.y / d);
    let u_theta = Vector2::new(rx * x - ry * sn, ry * x + rx * sn);
    let b = a + u_theta * ch.l2;
    let cb = c - b;
    let u_beta = cb / cb.norm();
    Ok(ChainPose {
        a,
        b,
        c,
        rp,
        d,
        theta: f64::NAN,
        beta: f64::NAN,
        sin_bt: cross(&u_theta, &u_beta),
        u_theta,
        u_beta,
    })
}

/// cos of the angle between ρ and link 1 at distance d: (d² + l2² − l3²)/(2·l2·d), clamped to
/// [−1, 1].
#[inline]
fn cos_arg(ch: &Chain, d: f64) -> f64 {
    ((d * d + ch.l2 * ch.l2 - ch.l3 * ch.l3) / (2.0 * ch.l2 * d)).clamp(-1.0, 1.0)
}

/// (θᵢ, βᵢ) (rad) of a chain pose from [`chain_pose_vectors`]: θᵢ = atan2(ρ) + σᵢ·acos(x) in
/// (−2π, 2π], βᵢ = atan2(Cᵢ − Bᵢ) in (−π, π] (model/docs/MODEL.md §2).
pub fn chain_angles(ch: &Chain, cp: &ChainPose) -> (f64, f64) {
    let rho = cp.c - cp.a;
    let theta = rho.y.atan2(rho.x) + ch.elbow * cos_arg(ch, cp.d).acos();
    let cb = cp.c - cp.b;
    (theta, cb.y.atan2(cb.x))
}

/// Position kinematics, A, B and det A at one sample.
pub fn position(
    robot: &Robot,
    pose: &[f64; 3],
    zeta: &[f64; 3],
) -> Result<Kinematics, Unreachable> {
    let mut chains = [ChainPose::default(); 3];
    for i in 0..3 {
        chains[i] = chain_pose(&robot.chains[i], pose, zeta[i], i)?;
    }
    Ok(assemble(robot, &chains))
}

/// A, B and det A from the three chains' poses (each from [`chain_pose`] at the same platform
/// pose). Chain i's pose depends on ζᵢ alone, so callers that vary one ζᵢ at a time (finite
/// differences) can reuse the other chains' poses.
pub fn assemble(robot: &Robot, chains: &[ChainPose; 3]) -> Kinematics {
    let mut k = Kinematics::default();
    for i in 0..3 {
        let ch = &robot.chains[i];
        let cp = chains[i];
        let perp = Vector2::new(-cp.rp.y, cp.rp.x); // R(α + π/2)·pᵢ
        let ub = cp.u_beta;
        k.a[(i, 0)] = ch.l3 * ub.x;
        k.a[(i, 1)] = ch.l3 * ub.y;
        k.a[(i, 2)] = ch.l3 * ub.dot(&perp);
        k.b_theta[i] = ch.l2 * ch.l3 * cp.sin_bt;
        // cos(βᵢ − γᵢ) = u(βᵢ)·u(γᵢ)
        k.b_zeta[i] = ch.l3 * ub.dot(&ch.guide_dir);
        k.chains[i] = cp;
    }
    k.det_a = k.a.determinant();
    k
}

/// J = A⁻¹B (3×6; columns θ₁..θ₃, ζ₁..ζ₃), or None when A is not invertible.
pub fn jacobian(k: &Kinematics) -> Option<Mat36> {
    jacobian_and_inverse(k).map(|(j, _)| j)
}

/// J = A⁻¹B (3×6) together with A⁻¹ (3×3, which κ(A′) reuses), or None when A is not
/// invertible (det A = 0).
pub fn jacobian_and_inverse(k: &Kinematics) -> Option<(Mat36, Matrix3<f64>)> {
    let inv = inverse3(&k.a)?;
    let mut j = Mat36::zeros();
    for r in 0..3 {
        for i in 0..3 {
            j[(r, i)] = inv[(r, i)] * k.b_theta[i];
            j[(r, i + 3)] = inv[(r, i)] * k.b_zeta[i];
        }
    }
    Some((j, inv))
}

/// A⁻¹ of a 3×3 matrix by its adjugate: the cofactors once, det A from the first row (the
/// expansion nalgebra's `determinant` uses), one division. None when det A = 0 exactly.
#[inline]
fn inverse3(a: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let m = |r: usize, c: usize| a[(r, c)];
    let c00 = m(1, 1) * m(2, 2) - m(2, 1) * m(1, 2);
    let c01 = m(1, 0) * m(2, 2) - m(2, 0) * m(1, 2);
    let c02 = m(1, 0) * m(2, 1) - m(2, 0) * m(1, 1);
    let det = m(0, 0) * c00 - m(0, 1) * c01 + m(0, 2) * c02;
    if det == 0.0 {
        return None;
    }
    let f = 1.0 / det;
    let c10 = m(0, 1) * m(2, 2) - m(2, 1) * m(0, 2);
    let c11 = m(0, 0) * m(2, 2) - m(2, 0) * m(0, 2);
    let c12 = m(0, 0) * m(2, 1) - m(2, 0) * m(0, 1);
    let c20 = m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2);
    let c21 = m(0, 0) * m(1, 2) - m(1, 0) * m(0, 2);
    let c22 = m(0, 0) * m(1, 1) - m(1, 0) * m(0, 1);
    // A⁻¹ = adj(A)/det A, adj(A)[r][c] = (−1)^(r+c)·minor(c, r)
    Some(Matrix3::new(
        c00 * f,
        -c10 * f,
        c20 * f,
        -c01 * f,
        c11 * f,
        -c21 * f,
        c02 * f,
        -c12 * f,
        c22 * f,
    ))
}

/// Forward position kinematics: the platform pose X = (x, y, α) (m, m, rad) at which the
/// chains' revolute joints stand at `theta` (rad) with the carriages at `zeta` (m), found by
/// Newton's method on θ(X) − θ from `guess` (the robot's elbow modes; the assembly mode is
/// the one Newton reaches from `guess`, so a caller following a motion passes the previous
/// pose). Angles compare modulo 2π. None when no pose within 1e-10 rad is found in 40 steps
/// (the joints do not assemble the mechanism, or the guess is too far).
pub fn forward(
    robot: &Robot,
    theta: &[f64; 3],
    zeta: &[f64; 3],
    guess: &[f64; 3],
) -> Option<[f64; 3]> {
    let wrap = |a: f64| {
        let t = a.rem_euclid(std::f64::consts::TAU);
        if t > std::f64::consts::PI {
            t - std::f64::consts::TAU
        } else {
            t
        }
    };
    let mut x = *guess;
    for _ in 0..40 {
        let k = position(robot, &x, zeta).ok()?;
        let r = Vector3::from_fn(|i, _| wrap(k.chains[i].theta - theta[i]));
        if r.amax() < 1e-10 {
            return Some(x);
        }
        // dθ/dX: column a = θ̇ at Ẋ = e_a (ζ̇ = 0)
        let mut d = Matrix3::zeros();
        for a in 0..3 {
            let mut e = [0.0; 3];
            e[a] = 1.0;
            let rt = rates(robot, &k, &x, &e, &[0.0; 3], &[0.0; 3], &[0.0; 3]);
            for i in 0..3 {
                d[(i, a)] = rt.theta_dot[i];
            }
        }
        let mut dx = d.lu().solve(&r)?;
        // a step of at most 2 cm / 0.1 rad keeps Newton in the guess's assembly mode
        let scale = (dx.x.hypot(dx.y) / 0.02).max(dx.z.abs() / 0.1).max(1.0);
        dx /= scale;
        x = [x[0] - dx.x, x[1] - dx.y, x[2] - dx.z];
    }
    None
}

/// Joint rates of all chains at one sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rates {
    /// θ̇ (rad/s).
    pub theta_dot: [f64; 3],
    /// β̇ (rad/s).
    pub beta_dot: [f64; 3],
    /// θ̈ (rad/s²).
    pub theta_ddot: [f64; 3],
    /// β̈ (rad/s²).
    pub beta_ddot: [f64; 3],
}

#[inline]
fn solve_w(l2ut: &Vector2<f64>, l3ub: &Vector2<f64>, rhs: &Vector2<f64>) -> (f64, f64) {
    // W = [l2·u′(θ), l3·u′(β)]; Cramer's rule.
    let det = cross(l2ut, l3ub);
    (cross(rhs, l3ub) / det, cross(l2ut, rhs) / det)
}

/// θ̇, β̇, θ̈, β̈ from the task's (Ẋ, Ẍ) and the carriages' (ζ̇, ζ̈) by the 2×2 solves of model/docs/MODEL.md §3.
pub fn rates(
    robot: &Robot,
    k: &Kinematics,
    pose: &[f64; 3],
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta_dot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Rates {
    let _ = pose;
    let mut r = Rates::default();
    for i in 0..3 {
        let [td, bd, tdd, bdd] = chain_rates(
            &robot.chains[i],
            &k.chains[i],
            pose_dot,
            pose_ddot,
            zeta_dot[i],
            zeta_ddot[i],
        );
        r.theta_dot[i] = td;
        r.beta_dot[i] = bd;
        r.theta_ddot[i] = tdd;
        r.beta_ddot[i] = bdd;
    }
    r
}

/// [θ̇ᵢ, β̇ᵢ, θ̈ᵢ, β̈ᵢ] (rad/s, rad/s²) of one chain: they depend on that chain's pose and
/// carriage motion (ζ̇ᵢ in m/s, ζ̈ᵢ in m/s²) and on the platform's (Ẋ, Ẍ) only.
#[inline]
pub fn chain_rates(
    ch: &Chain,
    cp: &ChainPose,
    pose_dot: &[f64; 3],
    pose_ddot: &[f64; 3],
    zeta_dot: f64,
    zeta_ddot: f64,
) -> [f64; 4] {
    let ad = pose_dot[2];
    let add = pose_ddot[2];
    let perp = Vector2::new(-cp.rp.y, cp.rp.x);
    let c_dot = Vector2::new(pose_dot[0], pose_dot[1]) + perp * ad;
    let c_ddot = Vector2::new(pose_ddot[0], pose_ddot[1]) + perp * add - cp.rp * (ad * ad);
    let a_dot = ch.guide_dir * zeta_dot;
    let a_ddot = ch.guide_dir * zeta_ddot;
    let (ut, ub) = (cp.u_theta, cp.u_beta);
    let w1 = Vector2::new(-ut.y, ut.x) * ch.l2; // l2·u′(θ)
    let w2 = Vector2::new(-ub.y, ub.x) * ch.l3; // l3·u′(β)
    let (td, bd) = solve_w(&w1, &w2, &(c_dot - a_dot));
    let rhs = c_ddot - a_ddot + ut * (ch.l2 * td * td) + ub * (ch.l3 * bd * bd);
    let (tdd, bdd) = solve_w(&w1, &w2, &rhs);
    [td, bd, tdd, bdd]
}
