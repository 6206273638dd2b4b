//! The evaluator's trigonometry-free position IK and its other shortcuts (issue 13, item 3)
//! against the formulation they replaced, written out here: θᵢ = atan2(ρ) + σᵢ·acos(x),
//! u(θᵢ) = [cos θᵢ, sin θᵢ], Bᵢ = Aᵢ + l2·u(θᵢ), βᵢ = atan2(Cᵢ − Bᵢ), sin(βᵢ − θᵢ) of the angles;
//! A⁻¹ by nalgebra's `try_inverse`; the largest eigenvalue as the last of all three, with
//! cos(acos(r)/3) from libm (here the root of 4c³ − 3c = r, by Halley's method). On random
//! configurations of the default and an asymmetric robot (mixed elbows, unequal links), including
//! ones close to a serial singularity (x → ±1, where acos is ill-conditioned), and along the
//! default task: agreement to round-off (a few 1e-15 on unit vectors and angles).

#![allow(clippy::needless_range_loop, clippy::type_complexity)]

use crate::common::{asymmetric_robot, default_robot, Rng};
use nalgebra::{Matrix3, Vector2};
use redres_model::carriage::Carriage;
use redres_model::eval::{Actuation, Evaluator};
use redres_model::kinematics::{
    chain_angles, chain_pose, chain_pose_vectors, jacobian_and_inverse, position, Kinematics,
};
use redres_model::metrics::{cos_third_acos, sym3_eigenvalues, sym3_max_eigenvalue};
use redres_model::robot::Chain;
use redres_model::{Robot, Settings, Task};

/// The trigonometric IK of one chain: (θ, β, u(θ), u(β), sin(β − θ)), or None when unreachable.
fn reference(
    ch: &Chain,
    pose: &[f64; 3],
    zeta: f64,
) -> Option<(f64, f64, [f64; 2], [f64; 2], f64)> {
    let a = ch.guide_center + ch.guide_dir * zeta;
    let (s, c) = pose[2].sin_cos();
    let p = ch.anchor;
    // R(α)·pᵢ first, as the model adds it: near a serial singularity acos amplifies the
    // rounding of x by 1/sin(acos x), so both must see the same x to be compared
    let rp = Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y);
    let cc = Vector2::new(pose[0], pose[1]) + rp;
    let rho = cc - a;
    let d = rho.norm();
    if d < (ch.l2 - ch.l3).abs() || d > ch.l2 + ch.l3 || d == 0.0 {
        return None;
    }
    let x = ((d * d + ch.l2 * ch.l2 - ch.l3 * ch.l3) / (2.0 * ch.l2 * d)).clamp(-1.0, 1.0);
    let theta = rho.y.atan2(rho.x) + ch.elbow * x.acos();
    let b = a + Vector2::new(theta.cos(), theta.sin()) * ch.l2;
    let beta = (cc.y - b.y).atan2(cc.x - b.x);
    Some((
        theta,
        beta,
        [theta.cos(), theta.sin()],
        [beta.cos(), beta.sin()],
        (beta - theta).sin(),
    ))
}

/// Worst differences (unit vectors and sin(β − θ); angles) over random configurations, some
/// pushed towards the reach limits so that x = cos of the elbow angle comes close to ±1.
fn check_chains(robot: &Robot, seed: u64) -> (f64, f64, usize) {
    let mut rng = Rng(seed);
    let (mut worst_u, mut worst_angle, mut checked) = (0.0_f64, 0.0_f64, 0);
    let mut near_straight = 0;
    let mut attempt = 0;
    while checked < 8000 {
        attempt += 1;
        let mut pose = [
            rng.range(-0.15, 0.2),
            rng.range(-0.25, 0.15),
            rng.range(-1.0, 1.0),
        ];
        let zeta = rng.range(-0.3, 0.3);
        if attempt % 2 == 0 {
            // place Cᵢ of one chain at a distance from Aᵢ just inside a reach limit, so that
            // x = ±(1 − 10⁻ᵏ), k = 3..12
            let i = attempt % 3;
            let ch = &robot.chains[i];
            let k = (attempt / 6 % 10 + 3) as i32;
            let dist = if attempt % 4 == 0 {
                (ch.l2 + ch.l3) * (1.0 - 10f64.powi(-k))
            } else {
                (ch.l2 - ch.l3).abs().max(1e-3) * (1.0 + 10f64.powi(-k))
            };
            let psi = rng.range(-3.1, 3.1);
            let a = ch.guide_center + ch.guide_dir * zeta;
            let (s, c) = pose[2].sin_cos();
            let p = ch.anchor;
            pose[0] = a.x + dist * psi.cos() - (c * p.x - s * p.y);
            pose[1] = a.y + dist * psi.sin() - (s * p.x + c * p.y);
        }
        for (i, ch) in robot.chains.iter().enumerate() {
            let Some((theta, beta, ut, ub, sbt)) = reference(ch, &pose, zeta) else {
                assert!(chain_pose(ch, &pose, zeta, i).is_err());
                continue;
            };
            let v = chain_pose_vectors(ch, &pose, pose[2].sin_cos(), zeta, i).unwrap();
            assert!(
                v.theta.is_nan() && v.beta.is_nan(),
                "no angles without asking"
            );
            let full = chain_pose(ch, &pose, zeta, i).unwrap();
            assert_eq!(
                (full.u_theta, full.u_beta, full.sin_bt),
                (v.u_theta, v.u_beta, v.sin_bt),
                "chain_pose adds the angles and nothing else"
            );
            assert_eq!((full.theta, full.beta), chain_angles(ch, &v));
            for e in [
                v.u_theta.x - ut[0],
                v.u_theta.y - ut[1],
                v.u_beta.x - ub[0],
                v.u_beta.y - ub[1],
                v.sin_bt - sbt,
            ] {
                worst_u = worst_u.max(e.abs());
            }
            worst_angle = worst_angle
                .max((full.theta - theta).abs())
                .max((full.beta - beta).abs());
            if v.sin_bt.abs() < 1e-4 {
                near_straight += 1;
            }
            checked += 1;
        }
    }
    assert!(
        near_straight > 100,
        "too few samples near x = ±1 ({near_straight})"
    );
    (worst_u, worst_angle, checked)
}

#[test]
fn trig_free_ik_equals_the_trigonometric_one_on_both_robots() {
    for (robot, seed) in [(default_robot(), 5), (asymmetric_robot(), 6)] {
        let (u, angle, n) = check_chains(&robot, seed);
        assert!(u < 1e-14, "unit vectors differ by {u} ({n} chains)");
        assert!(angle < 1e-14, "angles differ by {angle} ({n} chains)");
    }
}

#[test]
fn adjugate_inverse_equals_nalgebra_and_largest_eigenvalue_equals_the_full_spectrum() {
    let mut rng = Rng(17);
    let robot = asymmetric_robot();
    let mut checked = 0;
    while checked < 2000 {
        let pose = [
            rng.range(-0.08, 0.12),
            rng.range(-0.15, 0.08),
            rng.range(-0.3, 0.3),
        ];
        let zeta = [
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
        ];
        let Ok(k) = position(&robot, &pose, &zeta) else {
            continue;
        };
        let (_, inv) = jacobian_and_inverse(&k).unwrap();
        let reference = k.a.try_inverse().unwrap();
        // both are backward stable: they agree to round-off times the condition number
        let scale = reference.amax();
        let cond = 9.0 * k.a.amax() * scale;
        assert!(
            (inv - reference).amax() <= 1e-15 * scale * cond,
            "A⁻¹ differs by {:e}",
            (inv - reference).amax()
        );
        // σ_max² of A and A⁻¹ as the closed form computes them, against the full spectrum
        for m in [k.a, inv] {
            let g = m.transpose() * m;
            let (fast, full) = (sym3_max_eigenvalue(&g), sym3_eigenvalues(&g)[2]);
            assert!((fast - full).abs() <= 1e-14 * full, "{fast} vs {full}");
        }
        checked += 1;
    }
    // the trigonometry-free cos(acos(r)/3) on its whole domain, dense near both ends
    let mut worst: f64 = 0.0;
    for i in 0..=200_000 {
        let t = i as f64 / 200_000.0;
        for r in [
            -1.0 + 1e-6 + (2.0 - 2e-6) * t,
            -1.0 + 1e-6 + 1e-3 * t,
            1.0 - 1e-6 - 1e-3 * t,
            // r → 1, where sym3_max_eigenvalue also takes it (the two smallest coincide)
            1.0 - 1e-6 * t,
        ] {
            // both are round-off from the root, which is as sensitive to r as
            // 1/(dr/dc) = 1/(12c² − 3) (→ ∞ at the double root c = ½, r = −1)
            let reference = (r.acos() / 3.0).cos();
            let tol = 4.0 * f64::EPSILON * (1.0 + 1.0 / (12.0 * reference * reference - 3.0));
            worst = worst.max((cos_third_acos(r) - reference).abs() / reference / tol);
        }
    }
    assert!(
        worst <= 1.0,
        "cos(acos(r)/3) off by {worst} × its tolerance"
    );
    // and the special cases: repeated, nearly repeated (r → ±1), NaN
    for s in [
        Matrix3::identity() * 2.0,
        Matrix3::from_diagonal(&[1.0, 1.0 + 1e-9, 3.0].into()),
        Matrix3::from_diagonal(&[1.0, 3.0, 3.0 + 1e-9].into()),
    ] {
        let (fast, full) = (sym3_max_eigenvalue(&s), sym3_eigenvalues(&s)[2]);
        assert!(
            (fast - full).abs() <= 2.0 * f64::EPSILON * full,
            "{fast} vs {full}"
        );
    }
    // nearly repeated pairs in general position: Q·diag(λ)·Qᵀ with a random rotation Q, the
    // smallest two (closed form, r → 1) or the largest two (iterative, r → −1) within 1e-12..1e-6
    // of each other, against nalgebra's symmetric eigensolver of the same matrix
    let mut rng = Rng(7);
    for case in 0..4000 {
        let q = nalgebra::Rotation3::from_euler_angles(
            rng.range(-3.0, 3.0),
            rng.range(-1.5, 1.5),
            rng.range(-3.0, 3.0),
        )
        .into_inner();
        let base = 10f64.powf(rng.range(-3.0, 3.0));
        let gap = 10f64.powf(rng.range(-12.0, -6.0));
        let far = base * rng.range(1.5, 20.0);
        let lambda = if case % 2 == 0 {
            [base, base * (1.0 + gap), far]
        } else {
            [base / 20.0, base, base * (1.0 + gap)]
        };
        let s = q * Matrix3::from_diagonal(&lambda.into()) * q.transpose();
        let s = (s + s.transpose()) * 0.5;
        let reference = nalgebra::SymmetricEigen::new(s).eigenvalues.max();
        let fast = sym3_max_eigenvalue(&s);
        assert!(
            (fast - reference).abs() <= 1e-14 * reference,
            "case {case}: λ_max {fast} vs {reference} (λ = {lambda:?})"
        );
    }
    let mut bad = Matrix3::identity();
    bad[(0, 1)] = f64::NAN;
    assert!(sym3_max_eigenvalue(&bad).is_nan());
    // A exactly singular: no inverse
    let k = Kinematics {
        a: Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0),
        ..Default::default()
    };
    assert!(jacobian_and_inverse(&k).is_none());
}

#[test]
fn plan_angles_equal_the_trigonometric_ones_unwrapped_along_the_task() {
    let task = Task::default_task();
    let settings = Settings::default();
    for robot in [default_robot(), asymmetric_robot()] {
        let carriage = Carriage::quintic(&task, [0.05, -0.03, 0.01], [0.07, -0.02, 0.0]);
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        let p = ev.plan(&task, &carriage, &settings, "evaluation");
        let mut prev: Option<([f64; 3], [f64; 3])> = None;
        let mut valid = 0;
        for k in 0..task.len() {
            let mut angles = ([0.0; 3], [0.0; 3]);
            let mut ok = true;
            for i in 0..3 {
                match reference(&robot.chains[i], &task.pose[k], carriage.zeta[k][i]) {
                    Some((t, b, ..)) => angles = set(angles, i, t, b),
                    None => ok = false,
                }
            }
            if !ok || p.theta[k][0].is_nan() {
                continue;
            }
            // the reference unwrapped as the plan documents it: within π of the previous
            // valid sample, the first as computed
            if let Some((pt, pb)) = prev {
                for i in 0..3 {
                    angles.0[i] = unwrap(angles.0[i], pt[i]);
                    angles.1[i] = unwrap(angles.1[i], pb[i]);
                }
            }
            for i in 0..3 {
                assert!((p.theta[k][i] - angles.0[i]).abs() < 1e-13, "θ at {k}");
                assert!((p.beta[k][i] - angles.1[i]).abs() < 1e-13, "β at {k}");
            }
            prev = Some(angles);
            valid += 1;
        }
        assert!(valid > task.len() / 2, "{valid} valid samples");
        // and Evaluator::sample reports the angles as chain_pose does
        let k = 40;
        let s = ev
            .sample(
                &task.pose[k],
                &task.pose_dot[k],
                &task.pose_ddot[k],
                &carriage.zeta[k],
                &carriage.zeta_dot[k],
                &carriage.zeta_ddot[k],
            )
            .unwrap();
        let kin = position(&robot, &task.pose[k], &carriage.zeta[k]).unwrap();
        for i in 0..3 {
            assert_eq!(s.kin.chains[i].theta, kin.chains[i].theta);
            assert_eq!(s.kin.chains[i].beta, kin.chains[i].beta);
        }
    }
}

fn set(mut a: ([f64; 3], [f64; 3]), i: usize, t: f64, b: f64) -> ([f64; 3], [f64; 3]) {
    a.0[i] = t;
    a.1[i] = b;
    a
}

fn unwrap(angle: f64, previous: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    angle + tau * ((previous - angle) / tau).round()
}
