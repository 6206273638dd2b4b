//! Shared helpers of the model's integration tests.
#![allow(dead_code)]
#![allow(clippy::needless_range_loop)]

use redres_model::robot::{RobotSpec, DEFAULT_ROBOT_JSON};
use redres_model::Robot;

/// The default prototype.
pub fn default_robot() -> Robot {
    Robot::default_prototype()
}

/// An asymmetric 3PRRR: different link lengths per chain, mixed elbows, a skewed guide layout,
/// an irregular platform and different inertias.
pub fn asymmetric_robot() -> Robot {
    let mut spec: RobotSpec = serde_json::from_str(DEFAULT_ROBOT_JSON).unwrap();
    spec.name = Some("asymmetric test machine".into());
    spec.characteristic_length = None;
    let c = &mut spec.chains;
    c[0].l2 = 0.24;
    c[0].l3 = 0.27;
    c[0].elbow = 1;
    c[1].l2 = 0.28;
    c[1].l3 = 0.22;
    c[1].elbow = -1;
    c[2].l2 = 0.25;
    c[2].l3 = 0.26;
    c[2].elbow = 1;
    c[1].guide_angle += 0.15;
    c[2].guide_center = [-0.27, 0.12];
    c[0].platform_anchor = [0.01, -0.09];
    c[2].platform_anchor = [-0.095, 0.04];
    c[1].link1.mass = 0.35;
    c[1].link1.com = 0.1;
    c[2].link2.mass = 0.2;
    c[2].link2.inertia_cm = 0.0009;
    c[0].carriage.mass = 1.9;
    spec.platform.mass = 0.65;
    spec.platform.inertia = 0.0017;
    Robot::from_spec(spec).unwrap()
}

/// Deterministic pseudo-random numbers in [0, 1) (SplitMix64), so tests need no seed plumbing.
pub struct Rng(pub u64);
impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Stage 2 at the default settings' weights, solved per carriage by the box-DDP from
/// `reference` with no limit in view: MODEL.md §6's QP in the travel less 10⁻⁶ of it, as
/// 534ecc1's two_stage solved it. One row per task sample (m).
pub fn raw_stage2_zeta(
    robot: &Robot,
    task: &redres_model::Task,
    reference: &[[f64; 3]],
) -> Vec<[f64; 3]> {
    use redres_model::ddp::{BoxDdp, CarriageProblem, ProblemSpec};
    let settings = redres_model::Settings::default();
    let n = task.len();
    let mut ddp = BoxDdp::new(n);
    let mut zeta = vec![[0.0; 3]; n];
    for i in 0..3 {
        let r: Vec<f64> = reference.iter().map(|z| z[i]).collect();
        let ch = &robot.chains[i];
        let m = 1e-6 * (ch.zeta_max - ch.zeta_min);
        let problem = CarriageProblem::new(ProblemSpec {
            reference: &r,
            dt: task.dt,
            c_r: settings.c_r,
            c_a: settings.c_a,
            c_j: settings.c_j,
            lower: ch.zeta_min + m,
            upper: ch.zeta_max - m,
        })
        .unwrap();
        ddp.solve(&problem, &settings.ddp, &redres_model::SolveControl::new())
            .unwrap();
        for (z, s) in zeta.iter_mut().zip(ddp.solution()) {
            z[i] = *s;
        }
    }
    zeta
}
