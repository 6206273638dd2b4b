//! Weighted least squares with unit-norm column scaling: the one solver of identification.

use nalgebra::{DMatrix, DVector};

/// Weighted least squares with unit-norm column scaling: the solution, its covariance
/// s²·(AᵀA)⁻¹ and the scaled matrix's condition number.
pub(super) fn solve_scaled(
    a: &DMatrix<f64>,
    y: &DVector<f64>,
) -> (DVector<f64>, DMatrix<f64>, f64) {
    let (rows, cols) = a.shape();
    let d: Vec<f64> = (0..cols)
        .map(|c| {
            let n = a.column(c).norm();
            if n > 0.0 {
                1.0 / n
            } else {
                1.0
            }
        })
        .collect();
    let mut s = a.clone();
    for (c, dc) in d.iter().enumerate() {
        s.column_mut(c).scale_mut(*dc);
    }
    let svd = s.svd(true, true);
    let sv = &svd.singular_values;
    let (smax, smin) = (sv.max(), sv.min());
    let cond = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let xs = svd
        .solve(y, smax * 1e-13)
        .unwrap_or_else(|_| DVector::zeros(cols));
    let x = DVector::from_fn(cols, |c, _| xs[c] * d[c]);
    let resid = y - a * &x;
    let s2 = resid.norm_squared() / (rows.saturating_sub(cols)).max(1) as f64;
    let v_t = svd.v_t.as_ref().expect("V requested");
    // (AᵀA)⁻¹ = D·V·Σ⁻²·Vᵀ·D
    let mut cov = DMatrix::zeros(cols, cols);
    for a_ in 0..cols {
        for b in 0..cols {
            let mut acc = 0.0;
            for (k, sk) in sv.iter().enumerate() {
                if *sk > smax * 1e-13 {
                    acc += v_t[(k, a_)] * v_t[(k, b)] / (sk * sk);
                }
            }
            cov[(a_, b)] = s2 * d[a_] * d[b] * acc;
        }
    }
    (x, cov, cond)
}
