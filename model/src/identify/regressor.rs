//! The inertial part of the current regressor (the model's own inverse dynamics of
//! unit-parameter bodies) and which combinations of the standard parameters the currents
//! determine (the base parameters, found numerically).

use nalgebra::{DMatrix, DVector};

use super::state::{machine_state, JointState, MachineState};
use crate::dynamics::{actuator_torques, inverse_dynamics};
use crate::robot::Robot;

/// Number of standard inertial parameters: per chain the carriage mass and, per link, mass,
/// first moment and pivot inertia; the platform's mass and inertia.
pub const INERTIAL: usize = 3 * 7 + 2;

/// The standard inertial parameters π (kg, kg·m, kg·m²) in the order of [`inertial_names`].
pub fn inertial_parameters(robot: &Robot) -> [f64; INERTIAL] {
    let mut p = [0.0; INERTIAL];
    for (i, ch) in robot.chains.iter().enumerate() {
        let b = 7 * i;
        p[b] = ch.carriage_mass;
        p[b + 1] = ch.link1.mass;
        p[b + 2] = ch.link1.mass * ch.link1.com;
        p[b + 3] = ch.link1.inertia_pivot;
        p[b + 4] = ch.link2.mass;
        p[b + 5] = ch.link2.mass * ch.link2.com;
        p[b + 6] = ch.link2.inertia_pivot;
    }
    p[21] = robot.platform_mass;
    p[22] = robot.platform_inertia;
    p
}

/// Names and units of the standard inertial parameters.
pub fn inertial_names() -> Vec<(String, &'static str)> {
    let mut v = Vec::with_capacity(INERTIAL);
    for i in 0..3 {
        v.push((format!("chains[{i}].carriage.mass"), "kg"));
        for l in ["link1", "link2"] {
            v.push((format!("chains[{i}].{l}.mass"), "kg"));
            v.push((format!("chains[{i}].{l}.first_moment"), "kg·m"));
            v.push((format!("chains[{i}].{l}.inertia_pivot"), "kg·m²"));
        }
    }
    v.push(("platform.mass".into(), "kg"));
    v.push(("platform.inertia".into(), "kg·m²"));
    v
}

/// The inertial columns of the current regressor: per standard parameter, the robot whose
/// inverse dynamics gives that parameter's column (and the one to subtract, for a first
/// moment: mass 1 with com 1 less mass 1 with com 0).
pub struct InertialBasis {
    bodies: Vec<(Robot, Option<Robot>)>,
    /// 1/(N·η·k_t) per input: torque → mechanism current.
    mech: [f64; 6],
}

impl InertialBasis {
    /// The basis of `robot`'s geometry and actuators.
    pub fn new(robot: &Robot) -> InertialBasis {
        let mut zero = robot.clone();
        for ch in zero.chains.iter_mut() {
            ch.carriage_mass = 0.0;
            for l in [&mut ch.link1, &mut ch.link2] {
                l.mass = 0.0;
                l.com = 0.0;
                l.inertia_pivot = 0.0;
            }
        }
        zero.platform_mass = 0.0;
        zero.platform_inertia = 0.0;
        let mut bodies = Vec::with_capacity(INERTIAL);
        for i in 0..3 {
            let mut r = zero.clone();
            r.chains[i].carriage_mass = 1.0;
            bodies.push((r, None));
            for l in 0..2 {
                let set = |mass: f64, com: f64, inertia_pivot: f64| {
                    let mut r = zero.clone();
                    let link = if l == 0 {
                        &mut r.chains[i].link1
                    } else {
                        &mut r.chains[i].link2
                    };
                    *link = crate::robot::Link {
                        mass,
                        com,
                        inertia_pivot,
                    };
                    r
                };
                bodies.push((set(1.0, 0.0, 0.0), None));
                bodies.push((set(1.0, 1.0, 0.0), Some(set(1.0, 0.0, 0.0))));
                bodies.push((set(0.0, 0.0, 1.0), None));
            }
        }
        let mut r = zero.clone();
        r.platform_mass = 1.0;
        bodies.push((r, None));
        let mut r = zero;
        r.platform_inertia = 1.0;
        bodies.push((r, None));
        let mech = std::array::from_fn(|j| {
            let a = robot.actuator(j);
            1.0 / (a.gear_ratio * a.efficiency * a.torque_constant)
        });
        InertialBasis { bodies, mech }
    }

    /// Y such that the mechanism currents at `m` are Y·π (A per unit of each parameter),
    /// `[6][INERTIAL]`.
    pub fn columns(&self, m: &MachineState) -> [[f64; INERTIAL]; 6] {
        let s = &m.sample;
        let zdd = m.zeta_ddot;
        let mut y = [[0.0; INERTIAL]; 6];
        for (p, (plus, minus)) in self.bodies.iter().enumerate() {
            let tau = |r: &Robot| {
                let d = inverse_dynamics(r, &s.kin, &s.j, &s.rates, &m.pose_ddot, &zdd);
                actuator_torques(r, &d.tau_g)
            };
            let mut t = tau(plus);
            if let Some(minus) = minus {
                let t0 = tau(minus);
                for j in 0..6 {
                    t[j] -= t0[j];
                }
            }
            for j in 0..6 {
                y[j][p] = t[j] * self.mech[j];
            }
        }
        y
    }
}

/// Which combinations of the standard inertial parameters the currents determine: a
/// representative per base parameter and each other parameter's coefficients on them.
pub struct BaseStructure {
    /// Standard-parameter index of each base parameter's representative.
    pub independent: Vec<usize>,
    /// P (r × [`INERTIAL`]): base parameters b = P·π.
    pub p: DMatrix<f64>,
    /// Parameters no current depends on.
    pub no_effect: Vec<usize>,
}

/// The order in which standard parameters are tried as base representatives: the platform,
/// then per chain the carriage, link 1's first moment and inertia, link 2's, then the masses
/// that usually only combine with those.
const PREFERENCE: [usize; INERTIAL] = [
    21, 22, 0, 2, 3, 5, 6, 1, 4, 7, 9, 10, 12, 13, 8, 11, 14, 16, 17, 19, 20, 15, 18,
];

impl BaseStructure {
    /// From the inertial columns at `states` with random rates (structural: the combinations
    /// hold whatever the motion, not only for this one). Greedy Gram–Schmidt in
    /// [`PREFERENCE`] order on unit-norm columns, a column dependent where less than 1e-7 of
    /// it is left; the coefficients of the dependent ones by least squares.
    pub fn new(robot: &Robot, basis: &InertialBasis, poses: &[(JointState, [f64; 3])]) -> Self {
        let mut rows: Vec<[f64; INERTIAL]> = Vec::new();
        let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            2.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        };
        for (js, guess) in poses {
            let mut j = *js;
            for v in j.qd.iter_mut().chain(j.qdd.iter_mut()) {
                *v = rnd();
            }
            if let Some(m) = machine_state(robot, &j, guess) {
                rows.extend(basis.columns(&m));
            }
        }
        let w = DMatrix::from_fn(rows.len(), INERTIAL, |r, c| rows[r][c]);
        let norms: Vec<f64> = (0..INERTIAL).map(|c| w.column(c).norm()).collect();
        let top = norms.iter().copied().fold(0.0, f64::max);
        let mut q: Vec<DVector<f64>> = Vec::new();
        let mut independent = Vec::new();
        let mut no_effect = Vec::new();
        for &c in PREFERENCE.iter() {
            if norms[c] <= 1e-12 * top {
                no_effect.push(c);
                continue;
            }
            let mut v = w.column(c) / norms[c];
            for _ in 0..2 {
                for b in &q {
                    let d = b.dot(&v);
                    v -= b * d;
                }
            }
            let left = v.norm();
            if left > 1e-7 {
                q.push(v / left);
                independent.push(c);
            }
        }
        let r = independent.len();
        let sel = DMatrix::from_fn(w.nrows(), r, |row, k| w[(row, independent[k])]);
        let svd = sel.clone().svd(true, true);
        let mut p = DMatrix::zeros(r, INERTIAL);
        for (k, &c) in independent.iter().enumerate() {
            p[(k, c)] = 1.0;
        }
        for c in 0..INERTIAL {
            if independent.contains(&c) || no_effect.contains(&c) {
                continue;
            }
            let beta = svd
                .solve(&w.column(c).into_owned(), 1e-12)
                .unwrap_or_else(|_| DVector::zeros(r));
            for k in 0..r {
                if beta[k].abs() > 1e-9 {
                    p[(k, c)] = beta[k];
                }
            }
        }
        BaseStructure {
            independent,
            p,
            no_effect,
        }
    }

    /// Base parameter k written as its combination of standard parameters.
    pub fn name(&self, k: usize) -> String {
        let names = inertial_names();
        let mut s = names[self.independent[k]].0.clone();
        for c in 0..INERTIAL {
            let b = self.p[(k, c)];
            if c != self.independent[k] && b != 0.0 {
                s.push_str(&format!(
                    " {} {:.6}·{}",
                    if b < 0.0 { "-" } else { "+" },
                    b.abs(),
                    names[c].0
                ));
            }
        }
        s
    }
}
