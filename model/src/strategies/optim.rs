//! Derivative-free bounded optimisers for the direct global strategy and the local scheme's
//! initial point: differential evolution (global phase) and Nelder–Mead (local refinement).
//!
//! Both maximise, cope with −∞ (infeasible) objective values, keep every point inside the box,
//! and stop on a budget, a tolerance or the owner's [`SolveControl`]: cancel is an error, the
//! deadline returns the best point evaluated so far (`time_limit`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::control::{SolveControl, StopReason};
use crate::eval::Score;

/// Outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimResult<const D: usize> {
    /// Best point.
    pub x: [f64; D],
    /// Its objective value (−∞ if no feasible point was seen).
    pub f: f64,
    /// Objective evaluations used.
    pub evaluations: u64,
    /// Iterations (generations / simplex steps).
    pub iterations: u64,
    /// Tolerance met (NM) / population converged (DE).
    pub converged: bool,
    /// Stopped by the control's deadline: `x` is the best point evaluated so far.
    pub time_limit: bool,
}

fn clamp_box<const D: usize>(x: &mut [f64; D], lo: &[f64; D], hi: &[f64; D]) {
    for i in 0..D {
        x[i] = x[i].clamp(lo[i], hi[i]);
    }
}

/// Differential evolution DE/rand/1/bin, maximising `f` in the box [lo, hi] (−∞: infeasible).
/// `seeds` are added to the initial population (the rest is Latin-hypercube sampled).
/// [`differential_evolution_ranked`] with every finite value feasible.
#[allow(clippy::too_many_arguments)]
pub fn differential_evolution<const D: usize, F: FnMut(&[f64; D]) -> f64>(
    mut f: F,
    lo: &[f64; D],
    hi: &[f64; D],
    seeds: &[[f64; D]],
    population: usize,
    generations: u64,
    max_evaluations: u64,
    seed: u64,
    ctl: &SolveControl,
    progress: impl FnMut(f64),
) -> Result<OptimResult<D>, StopReason> {
    differential_evolution_ranked(
        |x| Score::unconstrained(f(x)),
        lo,
        hi,
        seeds,
        population,
        generations,
        max_evaluations,
        seed,
        ctl,
        progress,
    )
    .map(|r| r.best)
}

/// What [`differential_evolution_ranked`] ends with.
#[derive(Debug, Clone)]
pub struct Ranked<const D: usize> {
    /// The best member (`f`: its cost).
    pub best: OptimResult<D>,
    /// Its score (cost and violation measure).
    pub score: Score,
    /// The final population and scores, best first by Deb's rules.
    pub population: Vec<([f64; D], Score)>,
}

/// Differential evolution DE/rand/1/bin in the box [lo, hi] under Deb's feasibility rules
/// ([`Score::at_least`]): a trial replaces its target when it ranks at least as well, so the
/// population first moves toward feasibility (smaller violation) and then, among feasible
/// points, toward larger cost. `seeds` are added to the initial population (the rest is
/// Latin-hypercube sampled).
#[allow(clippy::too_many_arguments)]
pub fn differential_evolution_ranked<const D: usize, F: FnMut(&[f64; D]) -> Score>(
    mut f: F,
    lo: &[f64; D],
    hi: &[f64; D],
    seeds: &[[f64; D]],
    population: usize,
    generations: u64,
    max_evaluations: u64,
    seed: u64,
    ctl: &SolveControl,
    mut progress: impl FnMut(f64),
) -> Result<Ranked<D>, StopReason> {
    let np = population.max(4);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pop: Vec<[f64; D]> = Vec::with_capacity(np);
    // Latin hypercube: one stratum per member and dimension.
    let mut perms: Vec<Vec<usize>> = (0..D)
        .map(|_| {
            let mut p: Vec<usize> = (0..np).collect();
            for i in (1..np).rev() {
                p.swap(i, rng.gen_range(0..=i));
            }
            p
        })
        .collect();
    for m in 0..np {
        let mut x = [0.0; D];
        if m < seeds.len() {
            x = seeds[m];
        } else {
            for d in 0..D {
                let stratum = perms[d][m] as f64;
                let r: f64 = rng.gen();
                x[d] = lo[d] + (hi[d] - lo[d]) * (stratum + r) / np as f64;
            }
        }
        clamp_box(&mut x, lo, hi);
        pop.push(x);
    }
    perms.clear();
    let mut evals = 0u64;
    let mut fit: Vec<Score> = Vec::with_capacity(np);
    let mut time_limit = false;
    for x in &pop {
        match ctl.should_stop() {
            Some(StopReason::Cancelled) => return Err(StopReason::Cancelled),
            Some(StopReason::Deadline) => {
                time_limit = true;
                break;
            }
            None => {}
        }
        fit.push(f(x));
        evals += 1;
    }
    // members not evaluated before the deadline count as infeasible (never the best unless
    // none was evaluated)
    fit.resize(np, Score::unconstrained(f64::NEG_INFINITY));
    let (cr, fw) = (0.9, 0.7);
    let mut gens = 0;
    let mut converged = false;
    'generations: while !time_limit && gens < generations && evals + np as u64 <= max_evaluations {
        gens += 1;
        for m in 0..np {
            match ctl.should_stop() {
                Some(StopReason::Cancelled) => return Err(StopReason::Cancelled),
                Some(StopReason::Deadline) => {
                    time_limit = true;
                    break 'generations;
                }
                None => {}
            }
            let (mut a, mut b, mut c);
            loop {
                a = rng.gen_range(0..np);
                if a != m {
                    break;
                }
            }
            loop {
                b = rng.gen_range(0..np);
                if b != m && b != a {
                    break;
                }
            }
            loop {
                c = rng.gen_range(0..np);
                if c != m && c != a && c != b {
                    break;
                }
            }
            let jr = rng.gen_range(0..D);
            let mut y = pop[m];
            for d in 0..D {
                if d == jr || rng.gen::<f64>() < cr {
                    let v = pop[a][d] + fw * (pop[b][d] - pop[c][d]);
                    // bounce back into the box instead of sticking to its faces
                    y[d] = if v < lo[d] {
                        lo[d] + rng.gen::<f64>() * (pop[m][d] - lo[d])
                    } else if v > hi[d] {
                        hi[d] - rng.gen::<f64>() * (hi[d] - pop[m][d])
                    } else {
                        v
                    };
                }
            }
            clamp_box(&mut y, lo, hi);
            let fy = f(&y);
            evals += 1;
            if fy.at_least(&fit[m]) {
                pop[m] = y;
                fit[m] = fy;
            }
        }
        progress(gens as f64 / generations as f64);
        // converged when every member is feasible and the costs agree to 1e-10 relative
        if fit.iter().all(|s| s.is_feasible() && s.cost.is_finite()) {
            let finite = fit.iter().map(|s| s.cost);
            let best = finite.clone().fold(f64::NEG_INFINITY, f64::max);
            let worst = finite.fold(f64::INFINITY, f64::min);
            if (best - worst).abs() <= 1e-10 * best.abs().max(1e-12) {
                converged = true;
                break;
            }
        }
    }
    let mut ranked: Vec<([f64; D], Score)> = pop.into_iter().zip(fit).collect();
    // best first; a stable sort keeps the earlier member among equals
    ranked.sort_by(|a, b| {
        if a.1.better(&b.1) {
            std::cmp::Ordering::Less
        } else if b.1.better(&a.1) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    let (x, score) = ranked[0];
    Ok(Ranked {
        best: OptimResult {
            x,
            f: score.cost,
            evaluations: evals,
            iterations: gens,
            converged,
            time_limit,
        },
        score,
        population: ranked,
    })
}

/// Bounded Nelder–Mead (maximising), started from `x0` with initial step `step` per dimension.
/// Converges when the simplex's values agree to `tol` relative and its size is below `xtol`.
#[allow(clippy::too_many_arguments)]
pub fn nelder_mead<const D: usize, F: FnMut(&[f64; D]) -> f64>(
    mut f: F,
    x0: &[f64; D],
    f0: Option<f64>,
    step: &[f64; D],
    lo: &[f64; D],
    hi: &[f64; D],
    tol: f64,
    xtol: f64,
    max_evaluations: u64,
    ctl: &SolveControl,
) -> Result<OptimResult<D>, StopReason> {
    // Work on −f so the textbook minimisation reads as written.
    let mut evals = 0u64;
    let mut g = |x: &[f64; D], evals: &mut u64| -> f64 {
        *evals += 1;
        let v = f(x);
        if v.is_nan() {
            f64::INFINITY
        } else {
            -v
        }
    };
    let mut simplex = [[0.0; D]; 16];
    let mut vals = [0.0; 16];
    assert!(D < 16, "nelder_mead supports up to 15 dimensions");
    simplex[0] = *x0;
    clamp_box(&mut simplex[0], lo, hi);
    vals[0] = match f0 {
        Some(v) => -v,
        None => g(&simplex[0], &mut evals),
    };
    for d in 0..D {
        let mut x = simplex[0];
        x[d] += step[d];
        if x[d] > hi[d] {
            x[d] = simplex[0][d] - step[d];
        }
        clamp_box(&mut x, lo, hi);
        simplex[d + 1] = x;
        vals[d + 1] = g(&x, &mut evals);
    }
    let n = D + 1;
    let mut iters = 0u64;
    let mut converged = false;
    let mut time_limit = false;
    loop {
        match ctl.should_stop() {
            Some(StopReason::Cancelled) => return Err(StopReason::Cancelled),
            // every vertex is evaluated here: the best one is the answer
            Some(StopReason::Deadline) => {
                time_limit = true;
                break;
            }
            None => {}
        }
        // order
        let mut idx: [usize; 16] = [0; 16];
        for (i, v) in idx.iter_mut().enumerate().take(n) {
            *v = i;
        }
        idx[..n].sort_by(|a, b| {
            vals[*a]
                .partial_cmp(&vals[*b])
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let s2: Vec<[f64; D]> = idx[..n].iter().map(|&i| simplex[i]).collect();
        let v2: Vec<f64> = idx[..n].iter().map(|&i| vals[i]).collect();
        simplex[..n].copy_from_slice(&s2);
        vals[..n].copy_from_slice(&v2);
        let best = vals[0];
        let worst = vals[n - 1];
        let mut size: f64 = 0.0;
        for i in 1..n {
            for d in 0..D {
                size = size.max((simplex[i][d] - simplex[0][d]).abs());
            }
        }
        if best.is_finite()
            && worst.is_finite()
            && (worst - best).abs() <= tol * best.abs().max(1e-12)
            && size <= xtol
        {
            converged = true;
            break;
        }
        if size <= 1e-15 || evals >= max_evaluations {
            break;
        }
        iters += 1;
        let mut cen = [0.0; D];
        for i in 0..n - 1 {
            for d in 0..D {
                cen[d] += simplex[i][d] / (n - 1) as f64;
            }
        }
        let point = |t: f64, cen: &[f64; D], w: &[f64; D]| -> [f64; D] {
            let mut x = [0.0; D];
            for d in 0..D {
                x[d] = cen[d] + t * (w[d] - cen[d]);
            }
            clamp_box(&mut x, lo, hi);
            x
        };
        let w = simplex[n - 1];
        let xr = point(-1.0, &cen, &w);
        let fr = g(&xr, &mut evals);
        if fr < vals[0] {
            let xe = point(-2.0, &cen, &w);
            let fe = g(&xe, &mut evals);
            if fe < fr {
                simplex[n - 1] = xe;
                vals[n - 1] = fe;
            } else {
                simplex[n - 1] = xr;
                vals[n - 1] = fr;
            }
        } else if fr < vals[n - 2] {
            simplex[n - 1] = xr;
            vals[n - 1] = fr;
        } else {
            let (xc, fc) = if fr < vals[n - 1] {
                let x = point(-0.5, &cen, &w);
                (x, g(&x, &mut evals))
            } else {
                let x = point(0.5, &cen, &w);
                (x, g(&x, &mut evals))
            };
            if fc < vals[n - 1].min(fr) {
                simplex[n - 1] = xc;
                vals[n - 1] = fc;
            } else {
                // shrink towards the best
                for i in 1..n {
                    for d in 0..D {
                        simplex[i][d] = simplex[0][d] + 0.5 * (simplex[i][d] - simplex[0][d]);
                    }
                    let x = simplex[i];
                    vals[i] = g(&x, &mut evals);
                }
            }
        }
    }
    let mut bi = 0;
    for i in 1..n {
        if vals[i] < vals[bi] {
            bi = i;
        }
    }
    Ok(OptimResult {
        x: simplex[bi],
        f: -vals[bi],
        evaluations: evals,
        iterations: iters,
        converged,
        time_limit,
    })
}
