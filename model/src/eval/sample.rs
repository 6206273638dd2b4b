//! The state of the machine at one sample: position kinematics, A and B, J = A⁻¹B, joint rates,
//! M and τ_g, actuator torques, predicted currents and φ1..φ5 (model/docs/MODEL.md §2–5), or why a sample
//! has none ([`SampleIssue`]). Everything here is fixed-size and lives on the stack: no function
//! of this module allocates.

use crate::dynamics::{actuator_torques, currents, inverse_dynamics, Dynamics};
use crate::kinematics::{
    assemble, chain_angles, chain_pose_vectors, chain_rates, jacobian_and_inverse, ChainPose,
    Kinematics, Mat36, Rates, Unreachable,
};
use crate::metrics;
use crate::settings::Settings;

use super::feasibility::near_singular;
use super::Evaluator;

/// Why a sample has no finite cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleIssue {
    /// A chain cannot close.
    Unreachable(Unreachable),
    /// A is not invertible (det A = 0 exactly).
    SingularA,
    /// Chain i (0-based) has det W = 0 (links aligned).
    SingularW(usize),
}

/// Everything computed at one sample. Fixed-size: lives on the stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Position kinematics, A, B.
    pub kin: Kinematics,
    /// J = A⁻¹B.
    pub j: Mat36,
    /// Joint rates.
    pub rates: Rates,
    /// M and τ_g.
    pub dynamics: Dynamics,
    /// τ = T·τ_g (N·m), six inputs.
    pub torque: [f64; 6],
    /// Mechanism currents (A).
    pub current: [f64; 6],
    /// Rotor currents (A).
    pub current_rotor: [f64; 6],
    /// φ1..φ5 at this sample.
    pub phi: [f64; 5],
    /// κ(A′).
    pub cond_a: f64,
    /// κ(J).
    pub cond_j: f64,
}

impl Sample {
    /// Every quantity zero: a buffer to fill.
    pub fn blank() -> Sample {
        Sample {
            kin: Kinematics::default(),
            j: Mat36::zeros(),
            rates: Rates::default(),
            dynamics: Dynamics {
                m: crate::dynamics::Mat6::zeros(),
                tau_g: nalgebra::Vector6::zeros(),
            },
            torque: [0.0; 6],
            current: [0.0; 6],
            current_rotor: [0.0; 6],
            phi: [0.0; 5],
            cond_a: 0.0,
            cond_j: 0.0,
        }
    }

    /// φ6 at this sample: −‖τ‖∞ over the machine's n inputs.
    pub fn phi6(&self, n: usize) -> f64 {
        -self.torque[..n].iter().fold(0.0_f64, |m, t| m.max(t.abs()))
    }
}

/// One chain's share of a sample: its pose and [θ̇ᵢ, β̇ᵢ, θ̈ᵢ, β̈ᵢ] (rad/s, rad/s²).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChainPart {
    /// Position IK of the chain, without the angles (θᵢ, βᵢ NaN: see
    /// [`crate::kinematics::chain_pose_vectors`]).
    pub pose: ChainPose,
    /// [θ̇ᵢ, β̇ᵢ, θ̈ᵢ, β̈ᵢ].
    pub rates: [f64; 4],
}

impl Evaluator<'_> {
    /// All per-sample quantities (the joint angles θᵢ, βᵢ included), or why there are none.
    /// Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &self,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
    ) -> Result<Sample, SampleIssue> {
        let mut s = Sample::blank();
        self.fill(
            pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot, true, &mut s,
        )?;
        for (ch, cp) in self.robot.chains.iter().zip(s.kin.chains.iter_mut()) {
            (cp.theta, cp.beta) = chain_angles(ch, cp);
        }
        Ok(s)
    }

    /// [`Self::sample`] written into `out` (a buffer reused from sample to sample, so that the
    /// hot loops copy no `Sample` around), without the joint angles (θᵢ, βᵢ NaN: no cost needs
    /// them, and the plan unwraps its own); with `full = false` the other quantities no cost
    /// needs (κ(J), currents) are skipped too: `cond_j` is NaN and the currents zero. On an
    /// error `out` holds a partial sample.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn fill(
        &self,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
        full: bool,
        out: &mut Sample,
    ) -> Result<(), SampleIssue> {
        let mut parts = [ChainPart::default(); 3];
        let sin_cos_alpha = pose[2].sin_cos();
        for i in 0..3 {
            parts[i] = self
                .chain_part_with(
                    i,
                    pose,
                    sin_cos_alpha,
                    pose_dot,
                    pose_ddot,
                    zeta[i],
                    zeta_dot[i],
                    zeta_ddot[i],
                )
                .map_err(SampleIssue::Unreachable)?;
        }
        self.fill_from_parts(&parts, pose, pose_ddot, zeta, zeta_ddot, full, out)
    }

    /// The part of a sample that depends on one chain's carriage only: chain i's pose (without
    /// the angles) and joint rates for ζᵢ (m), ζ̇ᵢ (m/s), ζ̈ᵢ (m/s²) at the platform state
    /// (X, Ẋ, Ẍ). Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn chain_part(
        &self,
        i: usize,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: f64,
        zeta_dot: f64,
        zeta_ddot: f64,
    ) -> Result<ChainPart, Unreachable> {
        self.chain_part_with(
            i,
            pose,
            pose[2].sin_cos(),
            pose_dot,
            pose_ddot,
            zeta,
            zeta_dot,
            zeta_ddot,
        )
    }

    /// [`Self::chain_part`] given (sin α, cos α) of the platform angle α = X₂.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn chain_part_with(
        &self,
        i: usize,
        pose: &[f64; 3],
        sin_cos_alpha: (f64, f64),
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: f64,
        zeta_dot: f64,
        zeta_ddot: f64,
    ) -> Result<ChainPart, Unreachable> {
        let ch = &self.robot.chains[i];
        let pose_i = chain_pose_vectors(ch, pose, sin_cos_alpha, zeta, i)?;
        let (zd, zdd) = if self.actuation.is_redundant() {
            (zeta_dot, zeta_ddot)
        } else {
            (0.0, 0.0)
        };
        Ok(ChainPart {
            pose: pose_i,
            rates: chain_rates(ch, &pose_i, pose_dot, pose_ddot, zd, zdd),
        })
    }

    /// A sample from its three chain parts (each from [`Self::chain_part`] at this platform
    /// state and the matching ζᵢ, ζ̇ᵢ, ζ̈ᵢ), written into `out`. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    fn fill_from_parts(
        &self,
        parts: &[ChainPart; 3],
        pose: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_ddot: &[f64; 3],
        full: bool,
        out: &mut Sample,
    ) -> Result<(), SampleIssue> {
        let robot = self.robot;
        out.kin = assemble(robot, &[parts[0].pose, parts[1].pose, parts[2].pose]);
        let kin = &out.kin;
        for i in 0..3 {
            if kin.chains[i].sin_bt == 0.0 {
                return Err(SampleIssue::SingularW(i));
            }
        }
        let (j, a_inv) = jacobian_and_inverse(kin).ok_or(SampleIssue::SingularA)?;
        out.j = j;
        let zdd = if self.actuation.is_redundant() {
            *zeta_ddot
        } else {
            [0.0; 3]
        };
        let r = &mut out.rates;
        for i in 0..3 {
            let [td, bd, tdd, bdd] = parts[i].rates;
            r.theta_dot[i] = td;
            r.beta_dot[i] = bd;
            r.theta_ddot[i] = tdd;
            r.beta_ddot[i] = bdd;
        }
        out.dynamics = inverse_dynamics(robot, &out.kin, &out.j, &out.rates, pose_ddot, &zdd);
        out.torque = actuator_torques(robot, &out.dynamics.tau_g);
        (out.current, out.current_rotor) = if full {
            currents(robot, &out.torque, &out.rates.theta_ddot, &zdd)
        } else {
            ([0.0; 6], [0.0; 6])
        };
        let kin = &out.kin;
        out.cond_a = metrics::cond_a_with_inverse(&kin.a, &a_inv, robot.characteristic_length);
        out.phi = [
            -out.cond_a,
            metrics::phi2(robot, kin),
            metrics::phi3(robot, zeta),
            metrics::phi4(robot, pose, zeta),
            metrics::phi5(robot, &out.dynamics.m, kin, self.actuation.is_redundant()),
        ];
        out.cond_j = if full {
            metrics::cond_j(kin, &a_inv, self.actuation.is_redundant())
        } else {
            f64::NAN
        };
        Ok(())
    }

    /// φ_local at one sample: Σ c_k φ_k with φ6 = −‖τ‖∞ at this sample; −∞ where singular,
    /// unreachable or outside the travel. Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn local_phi(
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
        let r = self.fill(
            pose, pose_dot, pose_ddot, zeta, zeta_dot, zeta_ddot, false, &mut s,
        );
        self.local_phi_of(settings, r.map(|()| &s))
    }

    /// [`Self::local_phi`] from the three chain parts of the sample (see
    /// [`Self::chain_part`]); equal to it bit for bit. Allocation-free.
    pub fn local_phi_from_parts(
        &self,
        settings: &Settings,
        parts: &[ChainPart; 3],
        pose: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_ddot: &[f64; 3],
    ) -> f64 {
        let mut s = Sample::blank();
        let r = self.fill_from_parts(parts, pose, pose_ddot, zeta, zeta_ddot, false, &mut s);
        self.local_phi_of(settings, r.map(|()| &s))
    }

    fn local_phi_of(&self, settings: &Settings, s: Result<&Sample, SampleIssue>) -> f64 {
        match s {
            Ok(s) => {
                if near_singular(s, settings) {
                    return f64::NEG_INFINITY;
                }
                let c = settings.weights.as_array();
                let mut v = c[5] * s.phi6(self.inputs());
                for k in 0..5 {
                    v += c[k] * s.phi[k];
                }
                if v.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    v
                }
            }
            Err(_) => f64::NEG_INFINITY,
        }
    }
}
