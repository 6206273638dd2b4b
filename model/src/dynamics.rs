//! Inverse dynamics and predicted motor currents (MODEL.md §4).
//!
//! Each moving body (per chain: carriage, link 1, link 2; and the platform) contributes its
//! inertial wrench at its pivot, mapped to the inputs by the transpose of its twist map K_ij:
//! τ_g = Σ K_ijᵀ w_ij + Jᵀ Z_e Ẍ and M = Σ K_ijᵀ Z_ij K_ij + Jᵀ Z_e J. The same twists give the
//! kinetic energy E, so the exact identities τ_gᵀΘ̇ = dE/dt and E = ½Θ̇ᵀMΘ̇ can be tested.

use nalgebra::{Matrix3, SMatrix, Vector3, Vector6};

use crate::kinematics::{u, up, Kinematics, Mat36, Rates};
use crate::robot::{Link, Robot};

/// 6×6 matrix.
pub type Mat6 = SMatrix<f64, 6, 6>;

/// Inverse-dynamics result at one sample (6 inputs θ₁..θ₃, ζ₁..ζ₃).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Mass matrix M (6×6, symmetric positive definite).
    pub m: Mat6,
    /// Generalised input forces τ_g (N·m for θ, N for ζ).
    pub tau_g: Vector6<f64>,
}

/// Spatial inertia Z of a body about its pivot, CoM at distance s along angle φ (MODEL.md §4).
#[inline]
pub fn body_inertia(mass: f64, s: f64, inertia_pivot: f64, phi: f64) -> Matrix3<f64> {
    let (sn, cs) = phi.sin_cos();
    let ms = mass * s;
    Matrix3::new(
        mass,
        0.0,
        -ms * sn,
        0.0,
        mass,
        ms * cs,
        -ms * sn,
        ms * cs,
        inertia_pivot,
    )
}

/// Inertial wrench at the pivot: w = Z·[a_p, ω̇] + N·[v_p, ω].
#[inline]
pub fn body_wrench(l: &Link, phi: f64, omega: f64, acc: &Vector3<f64>) -> Vector3<f64> {
    let z = body_inertia(l.mass, l.com, l.inertia_pivot, phi);
    let (sn, cs) = phi.sin_cos();
    let ms = l.mass * l.com;
    z * acc + Vector3::new(-ms * omega * omega * cs, -ms * omega * omega * sn, 0.0)
}

/// Twist maps of the bodies of chain i (rows: v_x, v_y, ω; columns: Θ̇), given J.
struct ChainMaps {
    link1: Mat36,
    link2: Mat36,
}

fn chain_maps(robot: &Robot, k: &Kinematics, j: &Mat36, i: usize) -> ChainMaps {
    let ch = &robot.chains[i];
    let cp = &k.chains[i];
    let g = ch.guide_dir;
    let mut link1 = Mat36::zeros();
    link1[(0, 3 + i)] = g.x;
    link1[(1, 3 + i)] = g.y;
    link1[(2, i)] = 1.0;
    // link 2: v_p = Ȧ + l2·θ̇·u′(θ); ω = β̇ = −l2·u(θ)·(Ċ − Ȧ)/det W
    let ut = u(cp.theta);
    let upt = up(cp.theta);
    let mut link2 = Mat36::zeros();
    link2[(0, 3 + i)] = g.x;
    link2[(1, 3 + i)] = g.y;
    link2[(0, i)] += ch.l2 * upt.x;
    link2[(1, i)] += ch.l2 * upt.y;
    let det_w = ch.l2 * ch.l3 * cp.sin_bt;
    let perp_x = -cp.rp.y;
    let perp_y = cp.rp.x;
    for col in 0..6 {
        // Ċ = G·J·Θ̇ with G = [[1, 0, −rp_y], [0, 1, rp_x]]
        let mut cx = j[(0, col)] + perp_x * j[(2, col)];
        let mut cy = j[(1, col)] + perp_y * j[(2, col)];
        if col == 3 + i {
            cx -= g.x;
            cy -= g.y;
        }
        link2[(2, col)] = -ch.l2 * (ut.x * cx + ut.y * cy) / det_w;
    }
    ChainMaps { link1, link2 }
}

/// M and τ_g at one sample. `j` must be the Jacobian of `k`.
pub fn inverse_dynamics(
    robot: &Robot,
    k: &Kinematics,
    j: &Mat36,
    r: &Rates,
    pose_ddot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> Dynamics {
    let mut m = Mat6::zeros();
    let mut tau = Vector6::zeros();
    for i in 0..3 {
        let ch = &robot.chains[i];
        let cp = &k.chains[i];
        let maps = chain_maps(robot, k, j, i);
        let g = ch.guide_dir;
        // carriage: point mass, v = ζ̇·u(γ)
        m[(3 + i, 3 + i)] += ch.carriage_mass;
        tau[3 + i] += ch.carriage_mass * zeta_ddot[i];
        // link 1: pivot A, angle θ
        let a_acc = g * zeta_ddot[i];
        let z1 = body_inertia(
            ch.link1.mass,
            ch.link1.com,
            ch.link1.inertia_pivot,
            cp.theta,
        );
        m += maps.link1.transpose() * z1 * maps.link1;
        let w1 = body_wrench(
            &ch.link1,
            cp.theta,
            r.theta_dot[i],
            &Vector3::new(a_acc.x, a_acc.y, r.theta_ddot[i]),
        );
        tau += maps.link1.transpose() * w1;
        // link 2: pivot B, angle β
        let td = r.theta_dot[i];
        let b_acc =
            a_acc + up(cp.theta) * (ch.l2 * r.theta_ddot[i]) - u(cp.theta) * (ch.l2 * td * td);
        let z2 = body_inertia(ch.link2.mass, ch.link2.com, ch.link2.inertia_pivot, cp.beta);
        m += maps.link2.transpose() * z2 * maps.link2;
        let w2 = body_wrench(
            &ch.link2,
            cp.beta,
            r.beta_dot[i],
            &Vector3::new(b_acc.x, b_acc.y, r.beta_ddot[i]),
        );
        tau += maps.link2.transpose() * w2;
    }
    let ze = Matrix3::from_diagonal(&Vector3::new(
        robot.platform_mass,
        robot.platform_mass,
        robot.platform_inertia,
    ));
    m += j.transpose() * ze * j;
    tau += j.transpose() * (ze * Vector3::new(pose_ddot[0], pose_ddot[1], pose_ddot[2]));
    Dynamics { m, tau_g: tau }
}

/// Kinetic energy E = ½ Σ [v_p, ω]ᵀ Z [v_p, ω] from the bodies' twists (J).
pub fn kinetic_energy(
    robot: &Robot,
    k: &Kinematics,
    r: &Rates,
    pose_dot: &[f64; 3],
    zeta_dot: &[f64; 3],
) -> f64 {
    let mut e = 0.0;
    for i in 0..3 {
        let ch = &robot.chains[i];
        let cp = &k.chains[i];
        let va = ch.guide_dir * zeta_dot[i];
        e += 0.5 * ch.carriage_mass * va.norm_squared();
        let t1 = Vector3::new(va.x, va.y, r.theta_dot[i]);
        e += 0.5
            * t1.dot(
                &(body_inertia(
                    ch.link1.mass,
                    ch.link1.com,
                    ch.link1.inertia_pivot,
                    cp.theta,
                ) * t1),
            );
        let vb = va + up(cp.theta) * (ch.l2 * r.theta_dot[i]);
        let t2 = Vector3::new(vb.x, vb.y, r.beta_dot[i]);
        e += 0.5
            * t2.dot(
                &(body_inertia(ch.link2.mass, ch.link2.com, ch.link2.inertia_pivot, cp.beta) * t2),
            );
    }
    e += 0.5 * robot.platform_mass * (pose_dot[0] * pose_dot[0] + pose_dot[1] * pose_dot[1]);
    e += 0.5 * robot.platform_inertia * pose_dot[2] * pose_dot[2];
    e
}

/// Actuator torques τ = T·τ_g (N·m): θ entries unchanged, ζ entries × K/(2π).
#[inline]
pub fn actuator_torques(robot: &Robot, tau_g: &Vector6<f64>) -> [f64; 6] {
    let mut t = [0.0; 6];
    for i in 0..3 {
        t[i] = tau_g[i] * robot.chains[i].revolute.transmission;
        t[3 + i] = tau_g[3 + i] * robot.chains[i].prismatic.transmission;
    }
    t
}

/// Predicted currents (A): (mechanism part τ/(N·η·k_t), rotor part J_rotor·N·q̈/k_t).
#[inline]
pub fn currents(
    robot: &Robot,
    tau: &[f64; 6],
    theta_ddot: &[f64; 3],
    zeta_ddot: &[f64; 3],
) -> ([f64; 6], [f64; 6]) {
    let mut mech = [0.0; 6];
    let mut rotor = [0.0; 6];
    for i in 0..3 {
        let ch = &robot.chains[i];
        for (slot, act, qdd) in [
            (i, &ch.revolute, theta_ddot[i]),
            (3 + i, &ch.prismatic, zeta_ddot[i]),
        ] {
            mech[slot] = tau[slot] / (act.gear_ratio * act.efficiency * act.torque_constant);
            rotor[slot] =
                act.rotor_inertia * act.gear_ratio * (act.to_rotor * qdd) / act.torque_constant;
        }
    }
    (mech, rotor)
}
