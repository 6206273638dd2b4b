//! Box-DDP (stage 2 of the two-stage strategy) equals the exact optimum of its QP.
//!
//! The reference is independent of the DDP internals: a primal–dual active-set method on the
//! QP in ζ(1..=N), each step a sparse Cholesky solve (faer) of the pentadiagonal reduced Hessian,
//! with iterative refinement on a gradient evaluated in double-double arithmetic (the Hessian's
//! condition number is ~10⁸ at the SI defaults, so a single Cholesky solve would not be accurate
//! enough to check 1e-9). On top of that, every DDP answer is checked against the KKT
//! conditions directly.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres_model::control::{SolveControl, StopReason};
use redres_model::ddp::{carriage_cost, BoxDdp, CarriageProblem, DdpReport};
use redres_model::error::ModelError;
use redres_model::plan::SolverStatus;
use redres_model::settings::DdpOptions;

// ------------------------------------------------------------------------------------------
// Double-double helpers (for an accurate gradient).
// ------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    Dd(s, e)
}

impl Dd {
    fn from(a: f64) -> Dd {
        Dd(a, 0.0)
    }
    fn add(self, o: Dd) -> Dd {
        let s = two_sum(self.0, o.0);
        let t = s.1 + self.1 + o.1;
        two_sum(s.0, t)
    }
    fn neg(self) -> Dd {
        Dd(-self.0, -self.1)
    }
    fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }
    fn mul(self, b: f64) -> Dd {
        let p = self.0 * b;
        let e = self.0.mul_add(b, -p);
        two_sum(p, e + self.1 * b)
    }
    fn to_f64(self) -> f64 {
        self.0 + self.1
    }
}

// ------------------------------------------------------------------------------------------
// The QP in z = ζ(1..=N), written from the problem statement (not from the DDP).
// ------------------------------------------------------------------------------------------

/// Rows of the (scaled) second-difference operator D̃ = Δt²·D on ζ(0..=N) with the rest
/// conditions: a(k) = (D̃ζ)_k / Δt². Each row: up to three (index, coefficient) pairs.
fn second_difference_rows(n: usize) -> Vec<Vec<(usize, f64)>> {
    let mut rows = Vec::with_capacity(n + 1);
    // a(0) = ζ1 − 2ζ0 + ζ(−1), ζ(−1) = ζ0  →  ζ1 − ζ0
    rows.push(vec![(1, 1.0), (0, -1.0)]);
    for k in 1..n {
        rows.push(vec![(k + 1, 1.0), (k, -2.0), (k - 1, 1.0)]);
    }
    // a(N) = ζ(N+1) − 2ζN + ζ(N−1), ζ(N+1) = ζN  →  ζ(N−1) − ζN
    rows.push(vec![(n - 1, 1.0), (n, -1.0)]);
    rows
}

/// ∇J with respect to ζ(0..=N) (entry 0 is the gradient w.r.t. the fixed start; ignored),
/// evaluated in double-double: the gradient of J at exactly these doubles, to ~1 ulp of its terms.
fn gradient(p: &CarriageProblem, zeta: &[f64]) -> Vec<f64> {
    let n = zeta.len() - 1;
    let wa = 2.0 * p.c_a / (p.dt * p.dt * p.dt * p.dt);
    let mut g = vec![Dd::from(0.0); n + 1];
    // Second differences in double-double.
    let sd = |k: usize| -> Dd {
        let prev = if k == 0 { zeta[0] } else { zeta[k - 1] };
        let next = if k == n { zeta[n] } else { zeta[k + 1] };
        let d1 = two_sum(next, -zeta[k]);
        let d0 = two_sum(zeta[k], -prev);
        d1.sub(d0)
    };
    for (k, row) in second_difference_rows(n).iter().enumerate() {
        let a = sd(k).mul(wa);
        for &(j, c) in row {
            g[j] = g[j].add(a.mul(c));
        }
    }
    for i in 0..=n {
        let e = two_sum(zeta[i], -p.reference[i]).mul(2.0 * p.c_r);
        g[i] = g[i].add(e);
    }
    g.into_iter().map(Dd::to_f64).collect()
}

/// Pentadiagonal Hessian of J in z = ζ(1..=N): H[i][d] = ∂²J/∂z_i∂z_{i+d}, d = 0, 1, 2 (0-based
/// in z, i.e. ζ index i+1).
fn hessian_band(p: &CarriageProblem, n: usize) -> Vec<[f64; 3]> {
    let wa = 2.0 * p.c_a / (p.dt * p.dt * p.dt * p.dt);
    let mut h = vec![[0.0; 3]; n];
    for row in second_difference_rows(n) {
        for &(i, ci) in &row {
            for &(j, cj) in &row {
                if i >= 1 && j >= i && j - i <= 2 {
                    h[i - 1][j - i] += wa * ci * cj;
                }
            }
        }
    }
    for hi in h.iter_mut() {
        hi[0] += 2.0 * p.c_r;
    }
    h
}

fn sparse_llt(
    band: &[[f64; 3]],
    free: &[usize],
    n: usize,
    diag: impl Fn(usize) -> f64,
) -> faer::sparse::linalg::solvers::Llt<usize, f64> {
    // `free`: ζ indices (1..=N) of the unknowns; band is indexed by ζ index − 1.
    let mut pos = vec![usize::MAX; n + 1];
    for (q, &i) in free.iter().enumerate() {
        pos[i] = q;
    }
    let mut trips = Vec::new();
    for &i in free {
        for (d, &b) in band[i - 1].iter().enumerate() {
            let j = i + d;
            if j <= n && pos[j] != usize::MAX {
                let v = b + if d == 0 { diag(i) } else { 0.0 };
                trips.push(Triplet::new(pos[i], pos[j], v));
                if d > 0 {
                    trips.push(Triplet::new(pos[j], pos[i], v));
                }
            }
        }
    }
    let m = free.len();
    let h = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trips).unwrap();
    h.sp_cholesky(Side::Lower).expect("SPD")
}

/// Primal–dual interior point on the box QP (Newton on the perturbed KKT system, fraction to the
/// boundary 0.995); returns a near-optimal ζ and the active set it indicates (+1 upper, −1 lower,
/// 0 free), the starting point of the exact active-set phase.
fn interior_point(p: &CarriageProblem, band: &[[f64; 3]]) -> (Vec<f64>, Vec<i8>) {
    let n = p.reference.len() - 1;
    let (lo, up) = (p.lower, p.upper);
    let start = p.reference[0].clamp(lo, up);
    let mid = 0.5 * (lo + up);
    let mut zeta = vec![mid; n + 1];
    zeta[0] = start;
    let g0 = kkt_scale(p, &zeta);
    let mut yl = vec![g0; n + 1];
    let mut yu = vec![g0; n + 1];
    let all: Vec<usize> = (1..=n).collect();
    for _ in 0..200 {
        let g = gradient(p, &zeta);
        let mut gap = 0.0;
        for i in 1..=n {
            gap += (zeta[i] - lo) * yl[i] + (up - zeta[i]) * yu[i];
        }
        let mu = gap / (2 * n) as f64;
        // Far enough to read off the active set; the exact phase does the rest.
        if mu < 1e-10 * g0 * (up - lo) {
            break;
        }
        let sigma = 0.1;
        let llt = sparse_llt(band, &all, n, |i| {
            yl[i] / (zeta[i] - lo) + yu[i] / (up - zeta[i])
        });
        let mut rhs = Mat::<f64>::from_fn(n, 1, |q, _| {
            let i = q + 1;
            let (sl, su) = (zeta[i] - lo, up - zeta[i]);
            -(g[i] - yl[i] + yu[i]) + sigma * mu / sl - yl[i] - sigma * mu / su + yu[i]
        });
        llt.solve_in_place(&mut rhs);
        let mut alpha = 1.0f64;
        let mut dyl = vec![0.0; n + 1];
        let mut dyu = vec![0.0; n + 1];
        for i in 1..=n {
            let dz = rhs[(i - 1, 0)];
            let (sl, su) = (zeta[i] - lo, up - zeta[i]);
            dyl[i] = (sigma * mu - sl * yl[i] - yl[i] * dz) / sl;
            dyu[i] = (sigma * mu - su * yu[i] + yu[i] * dz) / su;
            if dz < 0.0 {
                alpha = alpha.min(-0.995 * sl / dz);
            }
            if dz > 0.0 {
                alpha = alpha.min(0.995 * su / dz);
            }
            if dyl[i] < 0.0 {
                alpha = alpha.min(-0.995 * yl[i] / dyl[i]);
            }
            if dyu[i] < 0.0 {
                alpha = alpha.min(-0.995 * yu[i] / dyu[i]);
            }
        }
        for i in 1..=n {
            zeta[i] += alpha * rhs[(i - 1, 0)];
            yl[i] += alpha * dyl[i];
            yu[i] += alpha * dyu[i];
        }
    }
    let g0 = kkt_scale(p, &zeta);
    let width = up - lo;
    let set = (0..=n)
        .map(|i| {
            if i == 0 {
                0
            } else if (up - zeta[i]) / width < yu[i] / g0 {
                1
            } else if (zeta[i] - lo) / width < yl[i] / g0 {
                -1
            } else {
                0
            }
        })
        .collect();
    (zeta, set)
}

/// Exact minimiser of the QP (to rounding) by a primal–dual active-set method. Returns ζ(0..=N)
/// and the number of active-set iterations.
fn qp_reference(p: &CarriageProblem) -> (Vec<f64>, usize) {
    let n = p.reference.len() - 1;
    let (lo, up) = (p.lower, p.upper);
    let band = hessian_band(p, n);
    let (mut zeta, mut set) = interior_point(p, &band);
    for outer in 1..=500 {
        for i in 1..=n {
            match set[i] {
                1 => zeta[i] = up,
                -1 => zeta[i] = lo,
                _ => {}
            }
        }
        let free: Vec<usize> = (1..=n).filter(|&i| set[i] == 0).collect();
        if !free.is_empty() {
            // Reduced (pentadiagonal) Hessian on the free set.
            let m = free.len();
            let llt = sparse_llt(&band, &free, n, |_| 0.0);
            // Newton on the quadratic = solve + iterative refinement with an accurate residual.
            for _ in 0..6 {
                let g = gradient(p, &zeta);
                let mut rhs = Mat::<f64>::from_fn(m, 1, |q, _| -g[free[q]]);
                llt.solve_in_place(&mut rhs);
                let mut step = 0.0f64;
                for (q, &i) in free.iter().enumerate() {
                    step = step.max(rhs[(q, 0)].abs());
                    zeta[i] += rhs[(q, 0)];
                }
                if step <= 1e-17 * (up - lo) {
                    break;
                }
            }
        }
        // New active set (Hintermüller–Ito–Kunisch): λ = −g; at a free point λ ≈ 0, so a free
        // point enters when it violates a bound; an active point leaves when its multiplier has
        // the wrong sign.
        let g = gradient(p, &zeta);
        let mut changed = false;
        for i in 1..=n {
            let lam = -g[i];
            let new = if set[i] == 0 {
                if zeta[i] > up {
                    1
                } else if zeta[i] < lo {
                    -1
                } else {
                    0
                }
            } else if set[i] == 1 {
                if lam > 0.0 {
                    1
                } else {
                    0
                }
            } else if lam < 0.0 {
                -1
            } else {
                0
            };
            if new != set[i] {
                set[i] = new;
                changed = true;
            }
        }
        if !changed {
            return (zeta, outer);
        }
    }
    panic!("reference active-set method did not terminate");
}

// ------------------------------------------------------------------------------------------
// KKT check.
// ------------------------------------------------------------------------------------------

#[derive(Debug)]
struct Kkt {
    /// max |stationarity residual| / scale over free points, and multiplier sign errors.
    stationarity: f64,
    /// max wrong-sign multiplier / scale.
    sign: f64,
    /// max bound violation (m).
    primal: f64,
    /// max |multiplier × slack| / (scale × box width).
    complementarity: f64,
}

impl Kkt {
    fn worst(&self) -> f64 {
        self.stationarity.max(self.sign).max(self.complementarity)
    }
}

/// Gradient scale of the KKT check: 2 c_r max(|ζᴿ| + |ζ|), the size of the tracking gradient of
/// a trajectory of this magnitude (normwise scales ‖H‖‖ζ‖ ~ 10⁸ would hide errors of the size
/// c_r·δζ that matter here).
fn kkt_scale(p: &CarriageProblem, zeta: &[f64]) -> f64 {
    let m = zeta
        .iter()
        .zip(p.reference)
        .map(|(z, r)| z.abs() + r.abs())
        .fold(0.0, f64::max);
    2.0 * p.c_r * m.max(1e-3 * (p.upper - p.lower))
}

/// Rounding floor of the gradient: 4ε (|H| |ζ|)_i per sample. Even the exact optimum rounded to
/// doubles has |∇J|_i up to ε/2 (|H||ζ|)_i, which at Δt = 0.5 ms is ~10⁻⁵ of `kkt_scale`.
fn rounding_floor(p: &CarriageProblem, zeta: &[f64]) -> Vec<f64> {
    let n = zeta.len() - 1;
    let wa = 2.0 * p.c_a / (p.dt * p.dt * p.dt * p.dt);
    let mut acc: Vec<f64> = zeta.iter().map(|z| 2.0 * p.c_r * z.abs()).collect();
    for row in second_difference_rows(n) {
        let mag: f64 = row.iter().map(|&(j, c)| c.abs() * zeta[j].abs()).sum();
        for &(i, ci) in &row {
            acc[i] += wa * ci.abs() * mag;
        }
    }
    acc.into_iter().map(|a| 4.0 * f64::EPSILON * a).collect()
}

fn kkt(p: &CarriageProblem, zeta: &[f64]) -> Kkt {
    let g0 = gradient(p, zeta);
    let scale = kkt_scale(p, zeta);
    // Residuals below the rounding floor are not resolvable in double precision: discount them.
    let floor = rounding_floor(p, zeta);
    let g: Vec<f64> = g0
        .iter()
        .zip(&floor)
        .map(|(&gi, &f)| gi.signum() * (gi.abs() - f).max(0.0))
        .collect();
    let width = p.upper - p.lower;
    let on = 1e-12 * width; // "on the bound"
    let mut k = Kkt {
        stationarity: 0.0,
        sign: 0.0,
        primal: 0.0,
        complementarity: 0.0,
    };
    for i in 1..zeta.len() {
        let z = zeta[i];
        k.primal = k.primal.max(p.lower - z).max(z - p.upper);
        if z >= p.upper - on {
            // g = −μ, μ ≥ 0; complementarity μ (upper − z) = 0.
            let mu = -g[i];
            k.sign = k.sign.max(-mu / scale);
            k.complementarity = k
                .complementarity
                .max((mu * (p.upper - z)).abs() / (scale * width));
        } else if z <= p.lower + on {
            let nu = g[i];
            k.sign = k.sign.max(-nu / scale);
            k.complementarity = k
                .complementarity
                .max((nu * (z - p.lower)).abs() / (scale * width));
        } else {
            k.stationarity = k.stationarity.max(g[i].abs() / scale);
        }
    }
    k
}

// ------------------------------------------------------------------------------------------
// Cases.
// ------------------------------------------------------------------------------------------

const KKT_TOL: f64 = 1e-8;
const QP_TOL: f64 = 1e-9;

struct Outcome {
    report: DdpReport,
    zeta: Vec<f64>,
    deviation: f64,
}

fn solve(p: &CarriageProblem) -> (DdpReport, Vec<f64>) {
    let mut ddp = BoxDdp::new(p.reference.len());
    let mut out = vec![0.0; p.reference.len()];
    let report = ddp
        .solve(p, &DdpOptions::default(), &SolveControl::new(), &mut out)
        .expect("valid problem");
    (report, out)
}

/// Solve with DDP, compare with the reference QP solve and the KKT conditions; panics on failure.
fn check_case(name: &str, p: &CarriageProblem) -> Outcome {
    let (report, zeta) = solve(p);
    let (qp, qp_iters) = qp_reference(p);
    let zmax = qp
        .iter()
        .fold(0.0f64, |m, z| m.max(z.abs()))
        .max(1e-3 * (p.upper - p.lower));
    let deviation = zeta
        .iter()
        .zip(&qp)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let k_ddp = kkt(p, &zeta);
    let k_qp = kkt(p, &qp);
    let j_ddp = carriage_cost(p, &zeta);
    let j_qp = carriage_cost(p, &qp);
    eprintln!(
        "{name}: N={} status={:?} it={} ev={} active={} | max|ζ−ζqp|={:.2e} m (rel {:.2e}) | \
         KKT ddp {:.2e} qp {:.2e} | J={:.12e} ΔJ/J={:.1e} | qp iters {qp_iters}",
        p.reference.len() - 1,
        report.status,
        report.iterations,
        report.evaluations,
        report.active_bounds,
        deviation,
        deviation / zmax,
        k_ddp.worst(),
        k_qp.worst(),
        j_ddp,
        (j_ddp - j_qp) / j_qp.max(f64::MIN_POSITIVE),
    );
    assert_eq!(report.status, SolverStatus::Converged, "{name}: {report:?}");
    assert!(
        deviation <= QP_TOL * zmax,
        "{name}: deviation {deviation:e} (scale {zmax:e})"
    );
    assert!(
        k_qp.worst() <= KKT_TOL,
        "{name}: reference QP solve fails KKT: {k_qp:?}"
    );
    assert!(k_ddp.worst() <= KKT_TOL, "{name}: DDP fails KKT: {k_ddp:?}");
    assert!(k_ddp.primal <= 0.0, "{name}: DDP infeasible: {k_ddp:?}");
    assert!(
        (report.cost - j_ddp).abs() <= 1e-12 * j_ddp.max(f64::MIN_POSITIVE),
        "{name}: reported cost {} vs carriage_cost {j_ddp}",
        report.cost
    );
    assert!(
        j_ddp <= j_qp * (1.0 + 1e-11) + f64::MIN_POSITIVE,
        "{name}: J {j_ddp} > J_qp {j_qp}"
    );
    let on_bound = zeta[1..]
        .iter()
        .filter(|&&z| z == p.lower || z == p.upper)
        .count();
    assert_eq!(report.active_bounds, on_bound, "{name}");
    assert_eq!(
        zeta[0],
        p.reference[0].clamp(p.lower, p.upper),
        "{name}: start moved"
    );
    Outcome {
        report,
        zeta,
        deviation,
    }
}

/// The default-scale reference: T = 1.3 s sampled at Δt, a swing that crosses `upper`, then
/// `lower` (2 sin²(πs)(1 − 2s), about ±0.52 m against ±0.25 m bounds), plus a little ripple.
fn swing(n1: usize, t_total: f64) -> Vec<f64> {
    (0..n1)
        .map(|k| {
            let s = k as f64 / (n1 - 1) as f64;
            let t = s * t_total;
            2.0 * (std::f64::consts::PI * s).sin().powi(2) * (1.0 - 2.0 * s)
                + 0.01 * (40.0 * t).sin()
        })
        .collect()
}

/// A reference that dwells far outside one bound for a quarter of the samples, then outside the
/// other (±0.6 m against ±0.25 m), twice.
fn square(n1: usize) -> Vec<f64> {
    let period = (n1 - 1) as f64 / 2.0;
    (0..n1)
        .map(|k| {
            let s = (k as f64 / period).fract();
            if s < 0.5 {
                0.6
            } else {
                -0.6
            }
        })
        .collect()
}

fn problem(reference: &[f64], dt: f64) -> CarriageProblem<'_> {
    CarriageProblem {
        reference,
        dt,
        c_r: 1.0,
        c_a: 0.003,
        lower: -0.25,
        upper: 0.25,
    }
}

#[test]
fn no_active_bounds() {
    let r: Vec<f64> = (0..261)
        .map(|k| 0.1 * (k as f64 * 0.005 * 3.0).sin() + 0.02 * (k as f64 * 0.005 * 30.0).cos())
        .collect();
    let p = problem(&r, 0.005);
    let o = check_case("no_active", &p);
    assert_eq!(o.report.active_bounds, 0);
    assert!(!o.report.start_clamped);
}

#[test]
fn default_scale_swing_past_both_bounds() {
    let r = swing(261, 1.3);
    assert!(r.iter().any(|&z| z > 0.25) && r.iter().any(|&z| z < -0.25));
    let p = problem(&r, 0.005);
    let o = check_case("swing_261", &p);
    assert!(o.report.active_bounds > 0);
}

#[test]
fn many_active_bounds_square_wave() {
    // A reference that jumps between far outside both bounds: most samples end on a bound.
    // 8 s with 2 s dwells: the optimum lies on the bounds for most of each dwell.
    let r = square(401);
    let p = problem(&r, 0.02);
    let o = check_case("square_401", &p);
    assert!(o.report.active_bounds > 200, "{:?}", o.report);
    assert!(o.report.start_clamped);
}

#[test]
fn tiny_horizons() {
    for (name, r) in [
        ("N=1", vec![0.1, 0.4]),
        ("N=1 in", vec![0.1, -0.1]),
        ("N=2", vec![0.0, 0.3, -0.3]),
        ("N=2 in", vec![0.0, 0.1, 0.05]),
        ("N=5", vec![0.2, 0.3, -0.4, 0.5, 0.24, -0.26]),
    ] {
        for dt in [0.005, 0.1, 1.0] {
            let p = problem(&r, dt);
            check_case(&format!("{name} dt={dt}"), &p);
        }
    }
}

#[test]
fn long_horizon_2600() {
    let r = swing(2601, 1.3);
    let p = problem(&r, 1.3 / 2600.0);
    let o = check_case("swing_2601", &p);
    assert!(o.report.active_bounds > 0);
    let r = square(2601);
    let p = problem(&r, 8.0 / 2600.0);
    let o = check_case("square_2601", &p);
    assert!(o.report.active_bounds > 1000, "{:?}", o.report);
}

#[test]
fn no_acceleration_weight_is_the_clamped_reference() {
    let r = swing(261, 1.3);
    let p = CarriageProblem {
        c_a: 0.0,
        ..problem(&r, 0.005)
    };
    let o = check_case("c_a=0", &p);
    for (z, r) in o.zeta.iter().zip(&r) {
        assert!((z - r.clamp(-0.25, 0.25)).abs() <= 1e-15, "{z} vs {r}");
    }
}

#[test]
fn start_outside_the_box_is_clamped() {
    let mut r = swing(261, 1.3);
    r[0] = 0.4;
    let p = problem(&r, 0.005);
    let o = check_case("start_clamped", &p);
    assert!(o.report.start_clamped);
    assert_eq!(o.zeta[0], 0.25);
}

#[test]
fn random_references_seeded() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x05ee_ddd9);
    let mut worst = 0.0f64;
    let mut max_it = 0;
    for case in 0..40 {
        let n1 = rng.gen_range(2..400usize);
        let dt = [0.005, 0.001, 0.01, 0.05][rng.gen_range(0..4)];
        let c_r = 10f64.powf(rng.gen_range(-1.0..1.0));
        let c_a = if rng.gen_bool(0.1) {
            0.0
        } else {
            c_r * 10f64.powf(rng.gen_range(-5.0..-1.0))
        };
        let half = rng.gen_range(0.05..0.5);
        let centre = rng.gen_range(-0.5..0.5);
        // Random walk with jumps, often crossing the bounds.
        let mut z = centre + rng.gen_range(-1.5..1.5) * half;
        let step = rng.gen_range(0.001..0.05);
        let r: Vec<f64> = (0..n1)
            .map(|_| {
                z += rng.gen_range(-1.0..1.0) * step;
                if rng.gen_bool(0.01) {
                    z += rng.gen_range(-1.0..1.0) * half;
                }
                z
            })
            .collect();
        let p = CarriageProblem {
            reference: &r,
            dt,
            c_r,
            c_a,
            lower: centre - half,
            upper: centre + half,
        };
        let o = check_case(&format!("random#{case}"), &p);
        let zmax = o
            .zeta
            .iter()
            .fold(1e-3 * 2.0 * half, |m: f64, z| m.max(z.abs()));
        worst = worst.max(o.deviation / zmax);
        max_it = max_it.max(o.report.iterations);
    }
    eprintln!("random: worst relative deviation {worst:.2e}, max iterations {max_it}");
}

#[test]
fn cost_decreases_monotonically_over_iterations() {
    for (r, dt) in [
        (swing(261, 1.3), 0.005),
        (square(401), 0.02),
        (square(2601), 8.0 / 2600.0),
    ] {
        let p = problem(&r, dt);
        let (full, _) = solve(&p);
        let mut ddp = BoxDdp::new(r.len());
        let mut out = vec![0.0; r.len()];
        let initial: Vec<f64> = r.iter().map(|z| z.clamp(-0.25, 0.25)).collect();
        let mut prev = carriage_cost(&p, &initial);
        let mut costs = vec![prev];
        for m in 1..=full.iterations {
            let opts = DdpOptions {
                max_iterations: m,
                ..DdpOptions::default()
            };
            let rep = ddp
                .solve(&p, &opts, &SolveControl::new(), &mut out)
                .unwrap();
            assert_eq!(rep.iterations, m);
            if m < full.iterations {
                assert_eq!(rep.status, SolverStatus::MaxIterations);
            } else {
                assert_eq!(rep.status, SolverStatus::Converged);
            }
            // Non-increasing; a step the model rates below rounding may add ≤ 8ε of the cost.
            assert!(
                rep.cost <= prev * (1.0 + 8.0 * f64::EPSILON),
                "iteration {m}: {} > {prev}",
                rep.cost
            );
            assert!((carriage_cost(&p, &out) - rep.cost).abs() <= 1e-12 * rep.cost);
            prev = rep.cost;
            costs.push(rep.cost);
        }
        eprintln!("costs per iteration: {costs:?}");
        assert!(costs.len() >= 2, "expected iterations: {costs:?}");
        assert!(costs[1] < costs[0]);
    }
}

#[test]
fn kkt_check_rejects_suboptimal_points() {
    // The checks above can fail: a point 1 µm off the optimum, or the clamped reference, fail
    // (the deviation check resolves 1e-9 of ‖ζ‖, ~0.3 nm; the KKT check ~0.1 µm at Δt = 5 ms).
    let r = swing(261, 1.3);
    let p = problem(&r, 0.005);
    let (_, mut zeta) = solve(&p);
    let free = (1..zeta.len())
        .find(|&i| zeta[i].abs() < 0.2)
        .expect("a free sample");
    // A smooth bump of 1 µm around a free sample.
    for (i, z) in zeta.iter_mut().enumerate().skip(1) {
        let d = (i as f64 - free as f64) / 20.0;
        if z.abs() < 0.249 {
            *z += 1e-6 * (-d * d).exp();
        }
    }
    assert!(kkt(&p, &zeta).worst() > KKT_TOL, "{:?}", kkt(&p, &zeta));
    let clamped: Vec<f64> = r.iter().map(|z| z.clamp(-0.25, 0.25)).collect();
    assert!(kkt(&p, &clamped).worst() > KKT_TOL);
}

#[test]
fn smaller_problem_reuses_buffers_larger_is_rejected() {
    let r = swing(261, 1.3);
    let mut ddp = BoxDdp::new(300);
    let mut out = vec![0.0; 261];
    let p = problem(&r, 0.005);
    let a = ddp
        .solve(&p, &DdpOptions::default(), &SolveControl::new(), &mut out)
        .unwrap();
    let (b, zb) = solve(&p);
    assert_eq!(a, b);
    assert_eq!(out, zb);
    let mut small = BoxDdp::new(100);
    let err = small
        .solve(&p, &DdpOptions::default(), &SolveControl::new(), &mut out)
        .unwrap_err();
    assert_eq!(err.field(), Some("reference"), "{err}");
}

#[test]
fn invalid_inputs_name_their_field() {
    let r = swing(11, 1.3);
    let mut ddp = BoxDdp::new(11);
    let ctl = SolveControl::new();
    let opts = DdpOptions::default();
    let mut out = vec![0.0; 11];
    let base = problem(&r, 0.005);
    let nan_ref = {
        let mut v = r.clone();
        v[3] = f64::NAN;
        v
    };
    let cases: Vec<(CarriageProblem, &str)> = vec![
        (
            CarriageProblem {
                reference: &r[..1],
                ..base
            },
            "reference",
        ),
        (
            CarriageProblem {
                reference: &nan_ref,
                ..base
            },
            "reference[3]",
        ),
        (CarriageProblem { dt: 0.0, ..base }, "dt"),
        (
            CarriageProblem {
                dt: f64::NAN,
                ..base
            },
            "dt",
        ),
        (CarriageProblem { c_r: 0.0, ..base }, "c_r"),
        (CarriageProblem { c_a: -1.0, ..base }, "c_a"),
        (
            CarriageProblem {
                lower: f64::INFINITY,
                ..base
            },
            "lower",
        ),
        (
            CarriageProblem {
                upper: -0.3,
                ..base
            },
            "upper",
        ),
    ];
    for (p, field) in cases {
        let mut o = vec![0.0; p.reference.len()];
        let err = ddp.solve(&p, &opts, &ctl, &mut o).unwrap_err();
        assert_eq!(err.field(), Some(field), "{err}");
    }
    let err = ddp.solve(&base, &opts, &ctl, &mut out[..5]).unwrap_err();
    assert_eq!(err.field(), Some("out"));
    let bad = DdpOptions {
        max_iterations: 0,
        ..DdpOptions::default()
    };
    assert_eq!(
        ddp.solve(&base, &bad, &ctl, &mut out).unwrap_err().field(),
        Some("ddp.max_iterations")
    );
    let bad = DdpOptions {
        tolerance: 0.0,
        ..DdpOptions::default()
    };
    assert_eq!(
        ddp.solve(&base, &bad, &ctl, &mut out).unwrap_err().field(),
        Some("ddp.tolerance")
    );
}

#[test]
fn cancelled_control_stops_the_solve() {
    let r = swing(261, 1.3);
    let p = problem(&r, 0.005);
    let ctl = SolveControl::new();
    ctl.cancel();
    let mut ddp = BoxDdp::new(261);
    let mut out = vec![0.0; 261];
    let err = ddp
        .solve(&p, &DdpOptions::default(), &ctl, &mut out)
        .unwrap_err();
    assert_eq!(err, ModelError::Stopped(StopReason::Cancelled));
    let past = SolveControl::with_deadline(std::time::Instant::now());
    let err = ddp
        .solve(&p, &DdpOptions::default(), &past, &mut out)
        .unwrap_err();
    assert_eq!(err, ModelError::Stopped(StopReason::Deadline));
}

#[test]
fn carriage_cost_matches_a_direct_formula() {
    let r = [0.1, 0.2, -0.1, 0.05];
    let z = [0.1, 0.15, 0.0, 0.02];
    let p = problem(&r, 0.1);
    let dt2 = 0.01;
    let acc = [
        (z[1] - z[0]) / dt2,
        (z[2] - 2.0 * z[1] + z[0]) / dt2,
        (z[3] - 2.0 * z[2] + z[1]) / dt2,
        (z[2] - z[3]) / dt2,
    ];
    let want: f64 = (0..4)
        .map(|k| (r[k] - z[k]).powi(2) + 0.003 * acc[k] * acc[k])
        .sum();
    approx::assert_relative_eq!(carriage_cost(&p, &z), want, max_relative = 1e-14);
    assert!(carriage_cost(&p, &z[..3]).is_nan());
}
