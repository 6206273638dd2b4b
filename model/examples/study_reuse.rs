//! Can a weight study's `direct_global` points reuse their neighbours' optima (issue 13, item 6)?
//!
//! The study of the service's study benchmark: a Latin hypercube of N points over c1 ∈ [0, 0.05],
//! c2 ∈ [0.5, 1], c5 ∈ [0, 0.02] (the other weights at their defaults), on the default task.
//! Every point is solved cold (the full strategy), then once more warm
//! ([`direct_global_from`] started at the optimum of its nearest already-solved neighbour in
//! the unit-scaled weight space, visiting the points in a nearest-neighbour chain). A warm
//! point "reaches the same optimum" when its cost is within 1e-6 (relative) of the cold one,
//! or better.
//!
//! `cargo run --release -p redres-model --example study_reuse -- [N]` (default 200).

use std::time::Instant;

use redres_model::strategies::direct_global_from;
use redres_model::{Robot, Settings, SettingsSpec, SolveControl, Task};

#[path = "../tests/it/common.rs"]
mod common;

/// N points of a Latin hypercube in the unit cube (seeded, deterministic), one stratum per point
/// along each axis; [`settings_for`] maps them to weights.
fn lhs(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = common::Rng(seed);
    let mut next = move || rng.uniform();
    let mut dims: Vec<Vec<f64>> = (0..3)
        .map(|_| (0..n).map(|k| (k as f64 + next()) / n as f64).collect())
        .collect();
    for d in dims.iter_mut() {
        for k in (1..n).rev() {
            let j = (next() * (k + 1) as f64) as usize;
            d.swap(k, j.min(k));
        }
    }
    (0..n)
        .map(|k| [dims[0][k], dims[1][k], dims[2][k]])
        .collect()
}

fn settings_for(u: &[f64; 3]) -> Settings {
    let mut spec = SettingsSpec::default();
    spec.weights.c1 = 0.05 * u[0];
    spec.weights.c2 = 0.5 + 0.5 * u[1];
    spec.weights.c5 = 0.02 * u[2];
    Settings::from_spec(spec).unwrap()
}

fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(200);
    let robot = Robot::default_prototype();
    let task = Task::default_task();
    let points = lhs(n, 1);
    let ctl = SolveControl::new();

    let t0 = Instant::now();
    let cold: Vec<(f64, [f64; 6])> = points
        .iter()
        .map(|u| {
            let p = direct_global_from(&robot, &task, &settings_for(u), &ctl, None).unwrap();
            let x = p.solver.x.unwrap();
            (p.cost, std::array::from_fn(|i| x[i]))
        })
        .collect();
    let cold_s = t0.elapsed().as_secs_f64();

    // nearest-neighbour chain from point 0; each point warm-started at the optimum of its
    // nearest point solved so far (point 0 itself is solved cold)
    let mut solved: Vec<usize> = vec![0];
    let mut warm: Vec<Option<(f64, [f64; 6])>> = vec![None; n];
    warm[0] = Some(cold[0]);
    let mut left: Vec<usize> = (1..n).collect();
    let t1 = Instant::now();
    let mut at = 0;
    while !left.is_empty() {
        let (pos, &next) = left
            .iter()
            .enumerate()
            .min_by(|a, b| {
                dist2(&points[at], &points[*a.1]).total_cmp(&dist2(&points[at], &points[*b.1]))
            })
            .unwrap();
        left.swap_remove(pos);
        let from = *solved
            .iter()
            .min_by(|a, b| {
                dist2(&points[next], &points[**a]).total_cmp(&dist2(&points[next], &points[**b]))
            })
            .unwrap();
        let start = warm[from].unwrap().1;
        let p = direct_global_from(
            &robot,
            &task,
            &settings_for(&points[next]),
            &ctl,
            Some(&start),
        )
        .unwrap();
        let x = p.solver.x.unwrap();
        warm[next] = Some((p.cost, std::array::from_fn(|i| x[i])));
        solved.push(next);
        at = next;
    }
    // the warm pass includes point 0's cold solve
    let warm_s = t1.elapsed().as_secs_f64() + cold_s / n as f64;

    let (mut same, mut better, mut worse) = (0, 0, 0);
    let mut worst: f64 = 0.0;
    for k in 0..n {
        let (c, _) = cold[k];
        let (w, _) = warm[k].unwrap();
        let tol = 1e-6 * c.abs().max(1.0);
        if w > c + tol {
            better += 1;
        } else if w >= c - tol {
            same += 1;
        } else {
            worse += 1;
            worst = worst.max((c - w) / c.abs().max(1.0));
        }
    }
    println!(
        "{n} points: cold {cold_s:.2} s ({:.1} ms a point), warm {warm_s:.2} s ({:.1} ms a point, {:.2}x)",
        1e3 * cold_s / n as f64,
        1e3 * warm_s / n as f64,
        cold_s / warm_s
    );
    println!(
        "warm vs cold optimum: {same} same (1e-6), {better} better, {worse} worse (worst {worst:.3e} relative)"
    );
}
