//! The cost pass over [`W`] samples at once: the per-sample evaluation of [`super::sample`]
//! written over lanes (structure of arrays), so that one instruction serves several samples.
//!
//! Why it exists: a sample of the cost pass is ~5 000 floating-point instructions with no
//! trigonometry but one `sin_cos` (model/src/kinematics.rs), and in scalar code they run one
//! sample at a time. Here every quantity is a [`V`], W samples' values side by side; the
//! compiler turns its element-wise operations into packed SSE2 (two lanes) or, where the CPU has
//! it, AVX (four lanes: [`Evaluator::lanes`] picks the build at run time).
//!
//! **Bit for bit the scalar evaluation.** Each lane performs exactly the operations of
//! [`Evaluator::fill`](super::Evaluator) in the same order (IEEE addition, multiplication,
//! division and square root are correctly rounded whether packed or not, and nothing is fused),
//! so a lane's φ1..φ5, torques, det A, sin(βᵢ − θᵢ) and κ(A′) are the scalar ones to the bit.
//! Where the scalar path branches (an unreachable chain, det W = 0 or det A = 0, a largest
//! eigenvalue that needs the iterative solver, a sample on a metric's barrier) the lane is
//! marked not [`LaneOut::ok`] and the caller evaluates that sample with the scalar path, so the
//! result of every branch is the scalar one too. `model/tests/it/lanes.rs` checks the cost to
//! the bit against [`Evaluator::cost_scalar`] on two robots, and each lane against the scalar
//! sample.
//!
//! `RUSTFLAGS="--cfg redres_baseline"` builds without the AVX path (for valgrind 3.19, which
//! cannot decode some AVX instructions, and to time the baseline).
//!
//! Only the redundant actuation has a lane path ([`super::Actuation::Locked`], the 3RRR
//! baseline, is evaluated sample by sample). Everything is fixed-size on the stack.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::metrics::cos_third_acos;
use crate::robot::Robot;

use super::Evaluator;

/// Samples per batch.
pub const W: usize = 4;

/// W values of one quantity, one per sample (lane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct V(pub [f64; W]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                let (a, b) = (self.0, o.0);
                V([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $tr<f64> for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: f64) -> V {
                let a = self.0;
                V([a[0] $op o, a[1] $op o, a[2] $op o, a[3] $op o])
            }
        }
        impl $tr<V> for f64 {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                let b = o.0;
                V([self $op b[0], self $op b[1], self $op b[2], self $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        let a = self.0;
        V([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl V {
    /// Every lane `x`.
    #[inline(always)]
    pub const fn splat(x: f64) -> V {
        V([x; W])
    }

    /// Lane-wise `f`.
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> V {
        let a = self.0;
        V([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }

    /// Lane-wise square root (correctly rounded, as `f64::sqrt`).
    #[inline(always)]
    fn sqrt(self) -> V {
        self.map(f64::sqrt)
    }

    /// Lane-wise |x|.
    #[inline(always)]
    fn abs(self) -> V {
        self.map(f64::abs)
    }

    /// Lane-wise predicate.
    #[inline(always)]
    fn test(self, f: impl Fn(f64) -> bool) -> [bool; W] {
        let a = self.0;
        [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
    }
}

/// `ok &= cond`, lane by lane.
#[inline(always)]
fn and(ok: &mut [bool; W], cond: [bool; W]) {
    for l in 0..W {
        ok[l] &= cond[l];
    }
}

const ZERO: V = V::splat(0.0);

/// The platform state and the carriages of W samples (units as [`Evaluator::cost`]).
#[derive(Debug, Clone, Copy)]
pub struct LaneIn {
    /// X = [x, y, α] (m, m, rad).
    pub pose: [V; 3],
    /// Ẋ.
    pub pose_dot: [V; 3],
    /// Ẍ.
    pub pose_ddot: [V; 3],
    /// ζ (m).
    pub zeta: [V; 3],
    /// ζ̇ (m/s).
    pub zeta_dot: [V; 3],
    /// ζ̈ (m/s²).
    pub zeta_ddot: [V; 3],
}

impl LaneIn {
    /// Every input zero.
    pub fn zeros() -> Self {
        LaneIn {
            pose: [ZERO; 3],
            pose_dot: [ZERO; 3],
            pose_ddot: [ZERO; 3],
            zeta: [ZERO; 3],
            zeta_dot: [ZERO; 3],
            zeta_ddot: [ZERO; 3],
        }
    }

    /// Lane `l` set from one sample's arrays.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn set(
        &mut self,
        l: usize,
        pose: &[f64; 3],
        pose_dot: &[f64; 3],
        pose_ddot: &[f64; 3],
        zeta: &[f64; 3],
        zeta_dot: &[f64; 3],
        zeta_ddot: &[f64; 3],
    ) {
        for c in 0..3 {
            self.pose[c].0[l] = pose[c];
            self.pose_dot[c].0[l] = pose_dot[c];
            self.pose_ddot[c].0[l] = pose_ddot[c];
            self.zeta[c].0[l] = zeta[c];
            self.zeta_dot[c].0[l] = zeta_dot[c];
            self.zeta_ddot[c].0[l] = zeta_ddot[c];
        }
    }
}

/// What the cost pass needs of W samples. Lanes not [`Self::ok`] hold meaningless values.
#[derive(Debug, Clone, Copy)]
pub struct LaneOut {
    /// φ1..φ5.
    pub phi: [V; 5],
    /// τ = T·τ_g (N·m), six inputs.
    pub torque: [V; 6],
    /// det A.
    pub det_a: V,
    /// sin(βᵢ − θᵢ) per chain.
    pub sin_bt: [V; 3],
    /// κ(A′).
    pub cond_a: V,
    /// θ̈ᵢ per chain (rad/s²): with the torques, what the predicted currents need.
    pub theta_ddot: [V; 3],
    /// θ̇ᵢ per chain (rad/s), for the rate limits.
    pub theta_dot: [V; 3],
    /// Whether the lane took the scalar path's ordinary branches throughout (so its values are
    /// the scalar ones); a lane not ok must be evaluated by the scalar path.
    pub ok: [bool; W],
    /// The rest of a full sample (only from [`Evaluator::lanes_full`]).
    pub full: LaneFull,
}

/// What a plan needs of W samples beyond the cost pass (see [`super::Sample`]).
#[derive(Debug, Clone, Copy)]
pub struct LaneFull {
    /// Per chain: Aᵢ, Bᵢ, Cᵢ, R(α)·pᵢ (m).
    pub points: [[[V; 2]; 4]; 3],
    /// Per chain: dᵢ (m).
    pub d: [V; 3],
    /// Per chain: u(θᵢ), u(βᵢ).
    pub units: [[[V; 2]; 2]; 3],
    /// Per chain: θ̇ᵢ, β̇ᵢ, θ̈ᵢ, β̈ᵢ.
    pub rates: [[V; 4]; 3],
    /// A (3×3, by rows).
    pub a: [[V; 3]; 3],
    /// b_θ, b_ζ.
    pub b: [[V; 3]; 2],
    /// J (3×6, by rows).
    pub j: [[V; 6]; 3],
    /// M (6×6).
    pub m: [[V; 6]; 6],
    /// τ_g.
    pub tau_g: [V; 6],
    /// κ(J).
    pub cond_j: V,
}

impl LaneOut {
    /// Every value zero, no lane ok.
    pub fn blank() -> Self {
        LaneOut {
            phi: [ZERO; 5],
            torque: [ZERO; 6],
            det_a: ZERO,
            sin_bt: [ZERO; 3],
            cond_a: ZERO,
            theta_ddot: [ZERO; 3],
            theta_dot: [ZERO; 3],
            ok: [false; W],
            full: LaneFull {
                points: [[[ZERO; 2]; 4]; 3],
                d: [ZERO; 3],
                units: [[[ZERO; 2]; 2]; 3],
                rates: [[ZERO; 4]; 3],
                a: [[ZERO; 3]; 3],
                b: [[ZERO; 3]; 2],
                j: [[ZERO; 6]; 3],
                m: [[ZERO; 6]; 6],
                tau_g: [ZERO; 6],
                cond_j: ZERO,
            },
        }
    }
}

/// One chain's pose and rates over the lanes (see [`crate::kinematics::ChainPose`]).
#[derive(Clone, Copy)]
struct ChainL {
    a: [V; 2],
    b: [V; 2],
    c: [V; 2],
    rp: [V; 2],
    d: V,
    ut: [V; 2],
    ub: [V; 2],
    sin_bt: V,
    /// θ̇, β̇, θ̈, β̈.
    rates: [V; 4],
}

/// Cramer's rule for W = [l2·u′(θ), l3·u′(β)] (as `kinematics::solve_w`).
#[inline(always)]
fn solve_w(w1: &[V; 2], w2: &[V; 2], rhs: &[V; 2]) -> (V, V) {
    let det = w1[0] * w2[1] - w1[1] * w2[0];
    (
        (rhs[0] * w2[1] - rhs[1] * w2[0]) / det,
        (w1[0] * rhs[1] - w1[1] * rhs[0]) / det,
    )
}

/// Largest eigenvalue of symmetric 3×3 matrices (upper triangle `[a00, a01, a02, a11, a12,
/// a22]`), as `metrics::sym3_max_eigenvalue`; lanes that need its iterative branch are
/// cleared in `ok`.
#[inline(always)]
fn max_eigenvalue(s: [V; 6], ok: &mut [bool; W]) -> V {
    let [a00, a01, a02, a11, a12, a22] = s;
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let q = (a00 + a11 + a22) / 3.0;
    let (b00, b11, b22) = (a00 - q, a11 - q, a22 - q);
    let p2 = b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off;
    let p = (p2 / 6.0).sqrt();
    let det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02);
    let r = det / (2.0 * p * p * p);
    let c = r.map(|r| cos_third_acos(r.min(1.0)));
    let hi = q + 2.0 * p * c;
    let mut out = hi;
    for l in 0..W {
        let (p2, r) = (p2.0[l], r.0[l]);
        if p2 == 0.0 {
            out.0[l] = q.0[l];
        } else if r.is_nan() {
            out.0[l] = f64::NAN;
        } else if r.abs() > 1.0 - 1e-6 && r <= 0.0 {
            ok[l] = false;
        }
    }
    out
}

/// σ_max² of an R×3 matrix given by rows (as `metrics::sigma_max_sq`).
#[inline(always)]
fn sigma_max_sq<const R: usize>(x: &[[V; 3]; R], ok: &mut [bool; W]) -> V {
    let mut g = [ZERO; 6];
    let mut n = 0;
    for a in 0..3 {
        for b in a..3 {
            let mut acc = ZERO;
            for row in x.iter() {
                acc = acc + row[a] * row[b];
            }
            g[n] = acc;
            n += 1;
        }
    }
    max_eigenvalue(g, ok)
}

/// κ from σ_max² of a matrix and of its inverse (as `metrics::kappa_from`).
#[inline(always)]
fn kappa_from(s2: V, inv_s2: V) -> V {
    (s2 * inv_s2).sqrt().map(|k| {
        if k.is_finite() {
            k.max(1.0)
        } else {
            f64::INFINITY
        }
    })
}

/// Inertial wrench at a pivot (as `dynamics::wrench_cs`).
#[inline(always)]
fn wrench(mass: f64, com: f64, inertia_pivot: f64, sn: V, cs: V, omega: V, acc: [V; 3]) -> [V; 3] {
    let ms = mass * com;
    let (cx, cy) = (-ms * sn, ms * cs);
    let w2 = omega * omega;
    [
        mass * acc[0] + cx * acc[2] - ms * w2 * cs,
        mass * acc[1] + cy * acc[2] - ms * w2 * sn,
        cx * acc[0] + cy * acc[1] + inertia_pivot * acc[2],
    ]
}

impl Evaluator<'_> {
    /// Chain i's pose and rates over the lanes (as `kinematics::chain_pose_vectors` and
    /// `chain_rates`), clearing `ok` where the chain cannot close.
    #[inline(always)]
    fn chain_lanes(
        &self,
        i: usize,
        x: &LaneIn,
        sc: &([f64; W], [f64; W]),
        ok: &mut [bool; W],
    ) -> ChainL {
        let ch = &self.robot.chains[i];
        let (gd, gc, p) = (ch.guide_dir, ch.guide_center, ch.anchor);
        let z = x.zeta[i];
        let a = [gc.x + gd.x * z, gc.y + gd.y * z];
        let (s, c) = (V(sc.0), V(sc.1));
        let rp = [c * p.x - s * p.y, s * p.x + c * p.y];
        let cpos = [x.pose[0] + rp[0], x.pose[1] + rp[1]];
        let rho = [cpos[0] - a[0], cpos[1] - a[1]];
        let d = (rho[0] * rho[0] + rho[1] * rho[1]).sqrt();
        let lo = (ch.l2 - ch.l3).abs();
        let hi = ch.l2 + ch.l3;
        and(ok, d.test(|d| d >= lo && d <= hi && d != 0.0));
        let x_arg = ((d * d + ch.l2 * ch.l2 - ch.l3 * ch.l3) / (2.0 * ch.l2 * d))
            .map(|v| v.clamp(-1.0, 1.0));
        let sn = ch.elbow * ((1.0 - x_arg) * (1.0 + x_arg)).sqrt();
        let (rx, ry) = (rho[0] / d, rho[1] / d);
        let ut = [rx * x_arg - ry * sn, ry * x_arg + rx * sn];
        let b = [a[0] + ut[0] * ch.l2, a[1] + ut[1] * ch.l2];
        let cb = [cpos[0] - b[0], cpos[1] - b[1]];
        let nb = (cb[0] * cb[0] + cb[1] * cb[1]).sqrt();
        let ub = [cb[0] / nb, cb[1] / nb];
        let sin_bt = ut[0] * ub[1] - ut[1] * ub[0];
        // rates (kinematics::chain_rates)
        let (ad, add) = (x.pose_dot[2], x.pose_ddot[2]);
        let perp = [-rp[1], rp[0]];
        let c_dot = [x.pose_dot[0] + perp[0] * ad, x.pose_dot[1] + perp[1] * ad];
        let c_ddot = [
            x.pose_ddot[0] + perp[0] * add - rp[0] * (ad * ad),
            x.pose_ddot[1] + perp[1] * add - rp[1] * (ad * ad),
        ];
        let (zd, zdd) = (x.zeta_dot[i], x.zeta_ddot[i]);
        let a_dot = [gd.x * zd, gd.y * zd];
        let a_ddot = [gd.x * zdd, gd.y * zdd];
        let w1 = [-ut[1] * ch.l2, ut[0] * ch.l2];
        let w2 = [-ub[1] * ch.l3, ub[0] * ch.l3];
        let (td, bd) = solve_w(&w1, &w2, &[c_dot[0] - a_dot[0], c_dot[1] - a_dot[1]]);
        let (ft, fb) = (ch.l2 * td * td, ch.l3 * bd * bd);
        let rhs = [
            c_ddot[0] - a_ddot[0] + ut[0] * ft + ub[0] * fb,
            c_ddot[1] - a_ddot[1] + ut[1] * ft + ub[1] * fb,
        ];
        let (tdd, bdd) = solve_w(&w1, &w2, &rhs);
        ChainL {
            a,
            b,
            c: cpos,
            rp,
            d,
            ut,
            ub,
            sin_bt,
            rates: [td, bd, tdd, bdd],
        }
    }

    /// The cost pass's quantities of W samples (redundant actuation), bit for bit those of
    /// the scalar `fill(.., full = false, ..)` in every lane marked ok. Allocation-free.
    #[inline]
    pub fn lanes(&self, x: &LaneIn, out: &mut LaneOut) {
        self.lanes_dispatch::<false>(x, out)
    }

    /// [`Self::lanes`] and the rest of a full sample ([`LaneOut::full`], κ(J) included), as
    /// the scalar `fill(.., full = true, ..)`; [`Self::lane_sample`] writes a lane out as a
    /// [`super::Sample`]. Allocation-free.
    #[inline]
    pub fn lanes_full(&self, x: &LaneIn, out: &mut LaneOut) {
        self.lanes_dispatch::<true>(x, out)
    }

    /// [`Self::lanes_core`] compiled for AVX when the CPU has it (four lanes an instruction),
    /// else for the baseline (SSE2, two).
    #[inline]
    fn lanes_dispatch<const FULL: bool>(&self, x: &LaneIn, out: &mut LaneOut) {
        #[cfg(all(target_arch = "x86_64", not(redres_baseline)))]
        {
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX, checked just above.
                unsafe { self.lanes_avx::<FULL>(x, out) };
                return;
            }
        }
        self.lanes_core::<FULL>(x, out)
    }

    /// [`Self::lanes_core`] with AVX enabled (no FMA: nothing may be fused, see the module doc).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(all(target_arch = "x86_64", not(redres_baseline)))]
    #[target_feature(enable = "avx")]
    unsafe fn lanes_avx<const FULL: bool>(&self, x: &LaneIn, out: &mut LaneOut) {
        self.lanes_core::<FULL>(x, out)
    }

    /// Lane `l` of `out` (from [`Self::lanes_full`], `out.ok[l]`) as the [`super::Sample`]
    /// the scalar path gives, without the joint angles (θᵢ, βᵢ NaN), the currents computed
    /// here from its torques. Allocation-free.
    pub fn lane_sample(
        &self,
        out: &LaneOut,
        l: usize,
        zeta_ddot: &[f64; 3],
        s: &mut super::Sample,
    ) {
        self.lane_sample_fields::<true>(out, l, zeta_ddot, s)
    }

    /// [`Self::lane_sample`] of the fields a plan reads ([`Evaluator::plan`]): the chain
    /// points, d and sin(β−θ), the rates, det A, the torques and currents, φ1..φ5, κ(A′) and
    /// κ(J). A, B, u(θ), u(β), J, M and τ_g are left as they were (the plan reads none of them,
    /// and gathering them from the lanes was a third of this copy).
    pub(crate) fn lane_sample_for_plan(
        &self,
        out: &LaneOut,
        l: usize,
        zeta_ddot: &[f64; 3],
        s: &mut super::Sample,
    ) {
        self.lane_sample_fields::<false>(out, l, zeta_ddot, s)
    }

    #[inline(always)]
    fn lane_sample_fields<const ALL: bool>(
        &self,
        out: &LaneOut,
        l: usize,
        zeta_ddot: &[f64; 3],
        s: &mut super::Sample,
    ) {
        use nalgebra::{Matrix3, Vector2};
        let f = &out.full;
        let v2 = |p: &[V; 2]| Vector2::new(p[0].0[l], p[1].0[l]);
        for i in 0..3 {
            let cp = &mut s.kin.chains[i];
            cp.a = v2(&f.points[i][0]);
            cp.b = v2(&f.points[i][1]);
            cp.c = v2(&f.points[i][2]);
            cp.d = f.d[i].0[l];
            cp.theta = f64::NAN;
            cp.beta = f64::NAN;
            cp.sin_bt = out.sin_bt[i].0[l];
            if ALL {
                cp.rp = v2(&f.points[i][3]);
                cp.u_theta = v2(&f.units[i][0]);
                cp.u_beta = v2(&f.units[i][1]);
                s.kin.b_theta[i] = f.b[0][i].0[l];
                s.kin.b_zeta[i] = f.b[1][i].0[l];
            }
            let [td, bd, tdd, bdd] = f.rates[i];
            s.rates.theta_dot[i] = td.0[l];
            s.rates.beta_dot[i] = bd.0[l];
            s.rates.theta_ddot[i] = tdd.0[l];
            s.rates.beta_ddot[i] = bdd.0[l];
        }
        if ALL {
            s.kin.a = Matrix3::from_fn(|r, c| f.a[r][c].0[l]);
            s.j = crate::kinematics::Mat36::from_fn(|r, c| f.j[r][c].0[l]);
            s.dynamics.m = crate::dynamics::Mat6::from_fn(|r, c| f.m[r][c].0[l]);
            s.dynamics.tau_g = nalgebra::Vector6::from_fn(|r, _| f.tau_g[r].0[l]);
        }
        s.kin.det_a = out.det_a.0[l];
        s.torque = std::array::from_fn(|j| out.torque[j].0[l]);
        (s.current, s.current_rotor) =
            crate::dynamics::currents(self.robot, &s.torque, &s.rates.theta_ddot, zeta_ddot);
        s.phi = std::array::from_fn(|m| out.phi[m].0[l]);
        s.cond_a = out.cond_a.0[l];
        s.cond_j = f.cond_j.0[l];
    }

    /// The body of [`Self::lanes`] (and with `FULL` of [`Self::lanes_full`]).
    #[inline(always)]
    fn lanes_core<const FULL: bool>(&self, x: &LaneIn, out: &mut LaneOut) {
        let robot: &Robot = self.robot;
        let mut ok = [true; W];
        let mut sc = ([0.0; W], [0.0; W]);
        for l in 0..W {
            (sc.0[l], sc.1[l]) = x.pose[2].0[l].sin_cos();
        }
        let ch = [
            self.chain_lanes(0, x, &sc, &mut ok),
            self.chain_lanes(1, x, &sc, &mut ok),
            self.chain_lanes(2, x, &sc, &mut ok),
        ];
        // A, B, det A (kinematics::assemble)
        let mut a = [[ZERO; 3]; 3];
        let mut b_theta = [ZERO; 3];
        let mut b_zeta = [ZERO; 3];
        for i in 0..3 {
            let c = &robot.chains[i];
            let cp = &ch[i];
            let perp = [-cp.rp[1], cp.rp[0]];
            let ub = cp.ub;
            a[i] = [
                c.l3 * ub[0],
                c.l3 * ub[1],
                c.l3 * (ub[0] * perp[0] + ub[1] * perp[1]),
            ];
            b_theta[i] = c.l2 * c.l3 * cp.sin_bt;
            b_zeta[i] = c.l3 * (ub[0] * c.guide_dir.x + ub[1] * c.guide_dir.y);
            and(&mut ok, cp.sin_bt.test(|s| s != 0.0));
        }
        let m = |r: usize, c: usize| a[r][c];
        let c00 = m(1, 1) * m(2, 2) - m(2, 1) * m(1, 2);
        let c01 = m(1, 0) * m(2, 2) - m(2, 0) * m(1, 2);
        let c02 = m(1, 0) * m(2, 1) - m(2, 0) * m(1, 1);
        let det = m(0, 0) * c00 - m(0, 1) * c01 + m(0, 2) * c02;
        and(&mut ok, det.test(|d| d != 0.0));
        let f = 1.0 / det;
        let c10 = m(0, 1) * m(2, 2) - m(2, 1) * m(0, 2);
        let c11 = m(0, 0) * m(2, 2) - m(2, 0) * m(0, 2);
        let c12 = m(0, 0) * m(2, 1) - m(2, 0) * m(0, 1);
        let c20 = m(0, 1) * m(1, 2) - m(1, 1) * m(0, 2);
        let c21 = m(0, 0) * m(1, 2) - m(1, 0) * m(0, 2);
        let c22 = m(0, 0) * m(1, 1) - m(1, 0) * m(0, 1);
        let inv = [
            [c00 * f, -c10 * f, c20 * f],
            [-c01 * f, c11 * f, -c21 * f],
            [c02 * f, -c12 * f, c22 * f],
        ];
        // J = A⁻¹B, by rows
        let mut j = [[ZERO; 6]; 3];
        for r in 0..3 {
            for i in 0..3 {
                j[r][i] = inv[r][i] * b_theta[i];
                j[r][i + 3] = inv[r][i] * b_zeta[i];
            }
        }
        // M and τ_g (dynamics::inverse_dynamics)
        let mut mm = [[ZERO; 6]; 6];
        let mut nt = [[ZERO; 6]; 6];
        let mut rows = [[ZERO; 6]; 6];
        let mut alpha = [0.0_f64; 6];
        let mut tau = [ZERO; 6];
        for i in 0..3 {
            let c = &robot.chains[i];
            let cp = &ch[i];
            let (ti, zi) = (i, 3 + i);
            let g = c.guide_dir;
            let gg = g.norm_squared();
            let zdd = x.zeta_ddot[i];
            let [td, bd, tdd, bdd] = cp.rates;
            mm[zi][zi] = mm[zi][zi] + c.carriage_mass;
            tau[zi] = tau[zi] + c.carriage_mass * zdd;
            let l1 = &c.link1;
            let (ct, st) = (cp.ut[0], cp.ut[1]);
            let c1 = [-l1.mass * l1.com * st, l1.mass * l1.com * ct];
            mm[ti][ti] = mm[ti][ti] + l1.inertia_pivot;
            mm[ti][zi] = mm[ti][zi] + (c1[0] * g.x + c1[1] * g.y);
            mm[zi][zi] = mm[zi][zi] + l1.mass * gg;
            let a_acc = [zdd * g.x, zdd * g.y];
            let w1 = wrench(
                l1.mass,
                l1.com,
                l1.inertia_pivot,
                st,
                ct,
                td,
                [a_acc[0], a_acc[1], tdd],
            );
            tau[ti] = tau[ti] + w1[2];
            tau[zi] = tau[zi] + (g.x * w1[0] + g.y * w1[1]);
            let l2b = &c.link2;
            let vt = [-st * c.l2, ct * c.l2];
            let (cb, sb) = (cp.ub[0], cp.ub[1]);
            let c2 = [-l2b.mass * l2b.com * sb, l2b.mass * l2b.com * cb];
            // β̇ᵢ's row (dynamics::beta_rate_row)
            let fr = -c.l2 / (c.l2 * c.l3 * cp.sin_bt);
            let ur = ct * -cp.rp[1] + st * cp.rp[0];
            let mut w = [ZERO; 6];
            for col in 0..6 {
                w[col] = fr * (ct * j[0][col] + st * j[1][col] + ur * j[2][col]);
            }
            w[3 + i] = w[3 + i] - fr * (ct * g.x + st * g.y);
            mm[ti][ti] = mm[ti][ti] + l2b.mass * (vt[0] * vt[0] + vt[1] * vt[1]);
            mm[ti][zi] = mm[ti][zi] + l2b.mass * (vt[0] * g.x + vt[1] * g.y);
            mm[zi][zi] = mm[zi][zi] + l2b.mass * gg;
            let et = vt[0] * c2[0] + vt[1] * c2[1];
            let ez = g.x * c2[0] + g.y * c2[1];
            for b in 0..6 {
                nt[ti][b] = nt[ti][b] + et * w[b];
                nt[zi][b] = nt[zi][b] + ez * w[b];
            }
            rows[i] = w;
            alpha[i] = l2b.inertia_pivot;
            let b_acc = [
                a_acc[0] + -st * (c.l2 * tdd) - ct * (c.l2 * td * td),
                a_acc[1] + ct * (c.l2 * tdd) - st * (c.l2 * td * td),
            ];
            let w2 = wrench(
                l2b.mass,
                l2b.com,
                l2b.inertia_pivot,
                sb,
                cb,
                bd,
                [b_acc[0], b_acc[1], bdd],
            );
            tau[ti] = tau[ti] + (vt[0] * w2[0] + vt[1] * w2[1]);
            tau[zi] = tau[zi] + (g.x * w2[0] + g.y * w2[1]);
            for b in 0..6 {
                tau[b] = tau[b] + w[b] * w2[2];
            }
        }
        let ze = [
            robot.platform_mass,
            robot.platform_mass,
            robot.platform_inertia,
        ];
        for row in 0..3 {
            let f = ze[row] * x.pose_ddot[row];
            for a in 0..6 {
                rows[3 + row][a] = j[row][a];
                tau[a] = tau[a] + j[row][a] * f;
            }
            alpha[3 + row] = ze[row];
        }
        let mut sum = [[ZERO; 6]; 6];
        for k in 0..6 {
            for a in 0..6 {
                let xk = alpha[k] * rows[k][a];
                for b in a..6 {
                    sum[a][b] = sum[a][b] + xk * rows[k][b];
                }
            }
        }
        // M, full (upper triangle mirrored)
        let mut mf = [[ZERO; 6]; 6];
        for a in 0..6 {
            for b in a..6 {
                let v = mm[a][b] + sum[a][b] + nt[a][b] + nt[b][a];
                mf[a][b] = v;
                mf[b][a] = v;
            }
        }
        for i in 0..3 {
            out.torque[i] = tau[i] * robot.chains[i].revolute.transmission;
            out.torque[3 + i] = tau[3 + i] * robot.chains[i].prismatic.transmission;
        }
        // κ(A′) (metrics::cond_a_with_inverse)
        let lc = robot.characteristic_length;
        let mut an = a;
        let mut invn = inv;
        for r in 0..3 {
            an[r][2] = an[r][2] / lc;
            invn[2][r] = invn[2][r] * lc;
        }
        let s_a = sigma_max_sq(&an, &mut ok);
        let s_inv = sigma_max_sq(&invn, &mut ok);
        let cond_a = kappa_from(s_a, s_inv);
        // φ2 (metrics::phi2)
        // Σ of the barrier terms; φ2 is its negative
        let mut sum2 = ZERO;
        for i in 0..3 {
            let c = &robot.chains[i];
            let d = ch[i].d;
            let lt = (c.l2 * c.l2 + c.l3 * c.l3).sqrt();
            let lo = d - (c.l2 - c.l3).abs();
            let hi = c.l2 + c.l3 - d;
            and(&mut ok, lo.test(|v| v > 0.0));
            and(&mut ok, hi.test(|v| v > 0.0));
            sum2 = sum2 + ((lt - d) * (lt - d) + 1.0 / lo + 1.0 / hi);
        }
        // φ3, φ4 (metrics::phi3, phi4)
        let mut phi3 = ZERO;
        let mut sum4 = ZERO; // φ4 = −Σ 1/|ζᵢ − ζ_s,i|
        for i in 0..3 {
            let c = &robot.chains[i];
            let z = x.zeta[i];
            and(&mut ok, z.test(|z| z > c.zeta_min && z < c.zeta_max));
            phi3 = phi3 + (1.0 / (z - c.zeta_max) - 1.0 / (z - c.zeta_min));
            let zs = (x.pose[0] - c.guide_center.x) * c.guide_dir.x
                + (x.pose[1] - c.guide_center.y) * c.guide_dir.y;
            let gap = (z - zs).abs();
            and(&mut ok, gap.test(|g| g != 0.0));
            sum4 = sum4 + 1.0 / gap;
        }
        // φ5 (metrics::phi5, redundant): J_d = T·M·J⁺ = T·V·A
        let mut t = [0.0; 6];
        for i in 0..3 {
            t[i] = robot.chains[i].revolute.transmission;
            t[3 + i] = robot.chains[i].prismatic.transmission;
        }
        let mut v = [[ZERO; 3]; 6];
        for i in 0..3 {
            let dd = b_theta[i] * b_theta[i] + b_zeta[i] * b_zeta[i];
            let (ft, fz) = (b_theta[i] / dd, b_zeta[i] / dd);
            for r in 0..6 {
                v[r][i] = ft * mf[r][i] + fz * mf[r][3 + i];
            }
        }
        let mut jd = [[ZERO; 3]; 6];
        for r in 0..6 {
            for c in 0..3 {
                jd[r][c] = t[r] * (v[r][0] * a[0][c] + v[r][1] * a[1][c] + v[r][2] * a[2][c]);
            }
        }
        let s2 = sigma_max_sq(&jd, &mut ok);
        let phi5 = s2.map(|s2| {
            if s2 > 0.0 && s2.is_finite() {
                1.0 / s2.sqrt()
            } else {
                0.0
            }
        });
        out.phi = [-cond_a, -sum2, phi3, -sum4, phi5];
        out.cond_a = cond_a;
        out.det_a = det;
        out.sin_bt = [ch[0].sin_bt, ch[1].sin_bt, ch[2].sin_bt];
        out.theta_ddot = [ch[0].rates[2], ch[1].rates[2], ch[2].rates[2]];
        out.theta_dot = [ch[0].rates[0], ch[1].rates[0], ch[2].rates[0]];
        if FULL {
            // κ(J) = κ(D^−½·A) (metrics::cond_j, redundant: D = b_θ² + b_ζ²)
            let mut xd = a;
            let mut xi = inv;
            for i in 0..3 {
                let sd = (b_theta[i] * b_theta[i] + b_zeta[i] * b_zeta[i]).sqrt();
                for c in 0..3 {
                    xd[i][c] = xd[i][c] / sd;
                    xi[c][i] = xi[c][i] * sd;
                }
            }
            let cond_j = kappa_from(sigma_max_sq(&xd, &mut ok), sigma_max_sq(&xi, &mut ok));
            let f = &mut out.full;
            for i in 0..3 {
                f.points[i] = [ch[i].a, ch[i].b, ch[i].c, ch[i].rp];
                f.d[i] = ch[i].d;
                f.units[i] = [ch[i].ut, ch[i].ub];
                f.rates[i] = ch[i].rates;
            }
            f.a = a;
            f.b = [b_theta, b_zeta];
            f.j = j;
            f.m = mf;
            f.tau_g = tau;
            f.cond_j = cond_j;
        }
        out.ok = ok;
    }
}

#[cfg(test)]
mod tests {
    //! The baseline build of the lanes against the dispatched one (AVX on CPUs that have it):
    //! `model/tests/it/lanes.rs` checks the dispatched build against the scalar path, so this
    //! makes the baseline the scalar path's too.
    use super::*;
    use crate::eval::Actuation;

    fn all(o: &LaneOut) -> Vec<u64> {
        let f = &o.full;
        let mut v: Vec<V> = Vec::new();
        v.extend(o.phi);
        v.extend(o.torque);
        v.push(o.det_a);
        v.extend(o.sin_bt);
        v.push(o.cond_a);
        for c in &f.points {
            for p in c {
                v.extend(p);
            }
        }
        v.extend(f.d);
        for c in &f.units {
            for p in c {
                v.extend(p);
            }
        }
        for r in &f.rates {
            v.extend(r);
        }
        for r in &f.a {
            v.extend(r);
        }
        for r in &f.b {
            v.extend(r);
        }
        for r in &f.j {
            v.extend(r);
        }
        for r in &f.m {
            v.extend(r);
        }
        v.extend(f.tau_g);
        v.push(f.cond_j);
        v.iter().flat_map(|x| x.0.map(f64::to_bits)).collect()
    }

    #[test]
    fn the_baseline_build_equals_the_dispatched_one_to_the_bit() {
        let robot = Robot::default_prototype();
        let ev = Evaluator::new(&robot, Actuation::Redundant);
        let mut rng = crate::eval::testing::Lcg(0x9E37_79B9_7F4A_7C15);
        let mut ok = 0;
        for _ in 0..500 {
            let mut x = LaneIn::zeros();
            for l in 0..W {
                let [pose, pd, pdd, z, zd, zdd] = rng.state();
                x.set(l, &pose, &pd, &pdd, &z, &zd, &zdd);
            }
            let mut base = LaneOut::blank();
            ev.lanes_core::<true>(&x, &mut base);
            let mut dispatched = LaneOut::blank();
            ev.lanes_full(&x, &mut dispatched);
            assert_eq!(base.ok, dispatched.ok);
            assert_eq!(all(&base), all(&dispatched));
            ok += base.ok.iter().filter(|o| **o).count();
        }
        assert!(ok > 1000, "{ok} lanes ok");
    }
}
