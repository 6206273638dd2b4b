//! Forward-mode automatic differentiation: the scalar types that carry exact first (and second)
//! derivatives through the generic evaluation of [`crate::eval::grad`].
//!
//! Why it exists: the local scheme needs ∇φ_local and its Hessian with respect to the three
//! carriage positions, and `direct_global` needs the gradient of the plan cost with respect to
//! its six end values (model/docs/MODEL.md §6). Central differences cost 19 evaluations per
//! gradient and Hessian and are accurate to O(h²) only; dual numbers give both exact to round-off
//! in one pass.
//!
//! - [`Real`]: the arithmetic the generic evaluation uses (implemented for `f64` too, so the
//!   generic code can be checked against the plain `f64` evaluation).
//! - [`D1<N>`]: value and gradient with respect to N variables (`[f64; N]`, on the stack).
//! - [`D2<N>`]: value, gradient and Hessian (`[[f64; N]; N]`, symmetric) with respect to N
//!   variables: second-order forward mode.
//!
//! Every elementary function is applied through [`Real::chain`], the chain rule from the
//! function's value and first two derivatives at the real part, so one formula serves both
//! orders. `atan2` is written so that its value is bit for bit `f64::atan2` of the real parts.
//!
//! Hand-written rather than the `num-dual` crate: num-dual stores each derivative as an
//! `Option` of an nalgebra matrix (a branch per operation, full N×N Hessians) and asks for its
//! `DualNum` trait bounds throughout; this module is a few hundred lines of plain `Copy` arrays
//! that the compiler unrolls, with no allocation.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The scalar arithmetic of the generic evaluation: `f64`, [`D1`] or [`D2`].
pub trait Real:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign<f64>
{
    /// A constant (zero derivatives).
    fn cst(x: f64) -> Self;
    /// The real part (the value).
    fn re(&self) -> f64;
    /// f(x) given f(re), f′(re) and f″(re): the chain rule to the type's order.
    fn chain(self, f: f64, f1: f64, f2: f64) -> Self;

    /// √x.
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re().sqrt();
        self.chain(r, 0.5 / r, -0.25 / (r * self.re()))
    }
    /// 1/x.
    #[inline]
    fn recip(self) -> Self {
        let x = self.re();
        let r = 1.0 / x;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
    /// (sin x, cos x).
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re().sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }
    /// sin x (the value is `f64::sin` of the real part).
    #[inline]
    fn sin(self) -> Self {
        let x = self.re();
        let (s, c) = (x.sin(), x.cos());
        self.chain(s, c, -s)
    }
    /// cos x (the value is `f64::cos` of the real part).
    #[inline]
    fn cos(self) -> Self {
        let x = self.re();
        let (s, c) = (x.sin(), x.cos());
        self.chain(c, -s, -c)
    }
    /// acos x on (−1, 1); clamped to [−1, 1] as a constant outside.
    #[inline]
    fn acos_clamped(self) -> Self {
        let x = self.re();
        if x <= -1.0 || x >= 1.0 {
            return Self::cst(x.clamp(-1.0, 1.0).acos());
        }
        let q = 1.0 - x * x;
        let s = q.sqrt();
        self.chain(x.acos(), -1.0 / s, -x / (q * s))
    }
    /// |x| (derivative of the side of the real part).
    #[inline]
    fn abs(self) -> Self {
        if self.re() < 0.0 {
            -self
        } else {
            self
        }
    }
    /// atan2(self, x): the angle of (x, self). Its value is `f64::atan2` of the real parts; the
    /// derivatives are those of θ₀ + atan(w) with w = (y·x₀ − x·y₀)/(x·x₀ + y·y₀), zero at the
    /// real point (so atan′ = 1 and atan″ = 0 there).
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let (y0, x0) = (self.re(), x.re());
        let w = (self * x0 - x * y0) / (x * x0 + self * y0);
        let w0 = w.re();
        let q = 1.0 / (1.0 + w0 * w0);
        w.chain(y0.atan2(x0), q, -2.0 * w0 * q * q)
    }
}

impl Real for f64 {
    #[inline]
    fn cst(x: f64) -> Self {
        x
    }
    #[inline]
    fn re(&self) -> f64 {
        *self
    }
    #[inline]
    fn chain(self, f: f64, _f1: f64, _f2: f64) -> Self {
        f
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn acos_clamped(self) -> Self {
        self.clamp(-1.0, 1.0).acos()
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
}

/// A first-order dual number: value `v` and gradient `g` with respect to N variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct D1<const N: usize> {
    /// Value.
    pub v: f64,
    /// ∂/∂xⱼ, j = 0..N.
    pub g: [f64; N],
}

impl<const N: usize> D1<N> {
    /// Variable j of N at value x (unit derivative in slot j).
    #[inline]
    pub fn var(x: f64, j: usize) -> Self {
        let mut g = [0.0; N];
        g[j] = 1.0;
        D1 { v: x, g }
    }
}

impl<const N: usize> Real for D1<N> {
    #[inline]
    fn cst(x: f64) -> Self {
        D1 { v: x, g: [0.0; N] }
    }
    #[inline]
    fn re(&self) -> f64 {
        self.v
    }
    #[inline]
    fn chain(self, f: f64, f1: f64, _f2: f64) -> Self {
        let mut g = self.g;
        for x in g.iter_mut() {
            *x *= f1;
        }
        D1 { v: f, g }
    }
}

/// A second-order dual number: value `v`, gradient `g` and Hessian `h` (symmetric) with respect
/// to N variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct D2<const N: usize> {
    /// Value.
    pub v: f64,
    /// ∂/∂xⱼ.
    pub g: [f64; N],
    /// ∂²/∂xⱼ∂xₖ: only the upper triangle (k ≥ j) is kept up to date (the Hessian is
    /// symmetric); [`D2::hessian`] gives the full matrix.
    pub h: [[f64; N]; N],
}

impl<const N: usize> D2<N> {
    /// Variable j of N at value x.
    #[inline]
    pub fn var(x: f64, j: usize) -> Self {
        let mut g = [0.0; N];
        g[j] = 1.0;
        D2 {
            v: x,
            g,
            h: [[0.0; N]; N],
        }
    }
}

impl<const N: usize> D2<N> {
    /// The full (symmetric) Hessian from the kept upper triangle.
    pub fn hessian(&self) -> [[f64; N]; N] {
        let mut h = self.h;
        for j in 0..N {
            for k in 0..j {
                h[j][k] = self.h[k][j];
            }
        }
        h
    }
}

impl D2<1> {
    /// A function of one variable as a function of variable j of N (the others not entering).
    #[inline]
    pub fn lift<const N: usize>(self, j: usize) -> D2<N> {
        let mut g = [0.0; N];
        let mut h = [[0.0; N]; N];
        g[j] = self.g[0];
        h[j][j] = self.h[0][0];
        D2 { v: self.v, g, h }
    }
}

impl<const N: usize> Real for D2<N> {
    #[inline]
    fn cst(x: f64) -> Self {
        D2 {
            v: x,
            g: [0.0; N],
            h: [[0.0; N]; N],
        }
    }
    #[inline]
    fn re(&self) -> f64 {
        self.v
    }
    #[inline]
    fn chain(self, f: f64, f1: f64, f2: f64) -> Self {
        let mut out = D2 {
            v: f,
            g: [0.0; N],
            h: [[0.0; N]; N],
        };
        for j in 0..N {
            out.g[j] = f1 * self.g[j];
            for k in j..N {
                out.h[j][k] = f1 * self.h[j][k] + f2 * self.g[j] * self.g[k];
            }
        }
        out
    }
}

/// The operators every dual type derives from its compound assignments and `recip`, for
/// `[generic parameters] type, path of its value`.
macro_rules! dual_ops {
    ([$($gen:tt)*] $t:ty, $($v:tt)+) => {
        impl<$($gen)*> Add for $t {
            type Output = Self;
            #[inline(always)]
            fn add(mut self, o: Self) -> Self {
                self += o;
                self
            }
        }
        impl<$($gen)*> Sub for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(mut self, o: Self) -> Self {
                self -= o;
                self
            }
        }
        impl<$($gen)*> Neg for $t {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                self * -1.0
            }
        }
        impl<$($gen)*> Add<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn add(mut self, o: f64) -> Self {
                self.$($v)+ += o;
                self
            }
        }
        impl<$($gen)*> Sub<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn sub(mut self, o: f64) -> Self {
                self.$($v)+ -= o;
                self
            }
        }
        impl<$($gen)*> Mul<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn mul(mut self, o: f64) -> Self {
                self *= o;
                self
            }
        }
        impl<$($gen)*> Div<f64> for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: f64) -> Self {
                // the value as `f64` division rounds it; derivatives scaled by the reciprocal
                let v = self.$($v)+ / o;
                let mut r = self * (1.0 / o);
                r.$($v)+ = v;
                r
            }
        }
        impl<$($gen)*> Div for $t {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: Self) -> Self {
                let v = self.$($v)+ / o.$($v)+;
                let mut r = self * o.recip();
                r.$($v)+ = v;
                r
            }
        }
    };
}

dual_ops!([const N: usize] D1<N>, v);
dual_ops!([const N: usize] D2<N>, v);

impl<const N: usize> AddAssign for D1<N> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.v += o.v;
        for j in 0..N {
            self.g[j] += o.g[j];
        }
    }
}
impl<const N: usize> SubAssign for D1<N> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        self.v -= o.v;
        for j in 0..N {
            self.g[j] -= o.g[j];
        }
    }
}
impl<const N: usize> MulAssign<f64> for D1<N> {
    #[inline]
    fn mul_assign(&mut self, o: f64) {
        self.v *= o;
        for j in 0..N {
            self.g[j] *= o;
        }
    }
}
impl<const N: usize> Mul for D1<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut g = [0.0; N];
        for j in 0..N {
            g[j] = self.v * o.g[j] + o.v * self.g[j];
        }
        D1 { v: self.v * o.v, g }
    }
}

impl<const N: usize> AddAssign for D2<N> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.v += o.v;
        for j in 0..N {
            self.g[j] += o.g[j];
            for k in j..N {
                self.h[j][k] += o.h[j][k];
            }
        }
    }
}
impl<const N: usize> SubAssign for D2<N> {
    #[inline]
    fn sub_assign(&mut self, o: Self) {
        self.v -= o.v;
        for j in 0..N {
            self.g[j] -= o.g[j];
            for k in j..N {
                self.h[j][k] -= o.h[j][k];
            }
        }
    }
}
impl<const N: usize> MulAssign<f64> for D2<N> {
    #[inline]
    fn mul_assign(&mut self, o: f64) {
        self.v *= o;
        for j in 0..N {
            self.g[j] *= o;
            for k in j..N {
                self.h[j][k] *= o;
            }
        }
    }
}
impl<const N: usize> Mul for D2<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut out = D2 {
            v: self.v * o.v,
            g: [0.0; N],
            h: [[0.0; N]; N],
        };
        // the upper triangle only
        for j in 0..N {
            out.g[j] = self.v * o.g[j] + o.v * self.g[j];
            for k in j..N {
                out.h[j][k] = self.v * o.h[j][k]
                    + o.v * self.h[j][k]
                    + self.g[j] * o.g[k]
                    + o.g[j] * self.g[k];
            }
        }
        out
    }
}

/// [`D2<3>`] packed for wide registers: `[v, g0, g1, g2 | h00, h01, h02, h11 | h12, h22, 0, 0]`,
/// three aligned groups of four `f64`.
///
/// Why it exists: the local scheme's Hessian pass (92 % of the scheme before this type) is
/// nothing but these numbers' arithmetic. [`D2<3>`] keeps a 3 × 3 Hessian array of which six
/// entries are live, at strided places, so the compiler moves and multiplies them one or two
/// at a time. Here every operation is a loop over 12 contiguous lanes plus, for products and
/// the chain rule, six fixed gathers of gradient entries, which the compiler turns into
/// whole-register arithmetic and shuffles. The two padding lanes hold no derivative and are
/// never read.
///
/// Every operation performs [`D2<3>`]'s floating-point operations in [`D2<3>`]'s order, so the
/// two agree to the bit (a unit test checks it on a long random expression).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct H3(pub [f64; 12]);

/// Lane of x in [`H3`]'s upper-triangle slot p (4..10), first index: ∂x_j.
const H3_J: [usize; 6] = [1, 1, 1, 2, 2, 3];
/// The same, second index: ∂x_k (k ≥ j).
const H3_K: [usize; 6] = [1, 2, 3, 2, 3, 3];
/// [`H3`]'s lane of the Hessian's diagonal entry (j, j).
const H3_DIAG: [usize; 3] = [4, 7, 9];

impl H3 {
    /// Variable j of 3 at value x.
    #[inline(always)]
    pub fn var(x: f64, j: usize) -> Self {
        let mut r = [0.0; 12];
        r[0] = x;
        r[1 + j] = 1.0;
        H3(r)
    }

    /// As [`D2<3>`] (the full symmetric Hessian filled in).
    pub fn to_d2(&self) -> D2<3> {
        let x = &self.0;
        let mut h = [[0.0; 3]; 3];
        for p in 0..6 {
            let (j, k) = (H3_J[p] - 1, H3_K[p] - 1);
            h[j][k] = x[4 + p];
            h[k][j] = x[4 + p];
        }
        D2 {
            v: x[0],
            g: [x[1], x[2], x[3]],
            h,
        }
    }
}

impl D2<1> {
    /// A function of one variable as an [`H3`] in variable j (the others not entering).
    #[inline(always)]
    pub fn lift_h3(self, j: usize) -> H3 {
        let mut r = [0.0; 12];
        r[0] = self.v;
        r[1 + j] = self.g[0];
        r[H3_DIAG[j]] = self.h[0][0];
        H3(r)
    }
}

impl Real for H3 {
    #[inline(always)]
    fn cst(x: f64) -> Self {
        let mut r = [0.0; 12];
        r[0] = x;
        H3(r)
    }
    #[inline(always)]
    fn re(&self) -> f64 {
        self.0[0]
    }
    #[inline(always)]
    fn chain(self, f: f64, f1: f64, f2: f64) -> Self {
        let x = &self.0;
        let mut r = [0.0; 12];
        for i in 0..12 {
            r[i] = f1 * x[i];
        }
        r[0] = f;
        for p in 0..6 {
            r[4 + p] += f2 * x[H3_J[p]] * x[H3_K[p]];
        }
        H3(r)
    }
}

dual_ops!([] H3, 0[0]);

impl AddAssign for H3 {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        for i in 0..12 {
            self.0[i] += o.0[i];
        }
    }
}
impl SubAssign for H3 {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        for i in 0..12 {
            self.0[i] -= o.0[i];
        }
    }
}
impl MulAssign<f64> for H3 {
    #[inline(always)]
    fn mul_assign(&mut self, o: f64) {
        for i in 0..12 {
            self.0[i] *= o;
        }
    }
}
impl Mul for H3 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let (a, b) = (&self.0, &o.0);
        let (va, vb) = (a[0], b[0]);
        let mut r = [0.0; 12];
        for i in 0..12 {
            r[i] = va * b[i] + vb * a[i];
        }
        r[0] = va * vb;
        for p in 0..6 {
            let (j, k) = (H3_J[p], H3_K[p]);
            r[4 + p] = r[4 + p] + a[j] * b[k] + b[j] * a[k];
        }
        H3(r)
    }
}

#[cfg(test)]
mod tests {
    //! Each elementary function against its closed-form derivatives.
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + b.abs())
    }

    #[test]
    fn second_order_rules_match_closed_forms() {
        // f(x, y) = atan2(y, x)·sqrt(x² + y²) + acos(x·y)/y + sin(x)cos(y)
        let (x0, y0) = (0.3, 0.7);
        let x = D2::<2>::var(x0, 0);
        let y = D2::<2>::var(y0, 1);
        let f =
            y.atan2(x) * (x * x + y * y).sqrt() + (x * y).acos_clamped() / y + x.sin() * y.cos();
        let r = (x0 * x0 + y0 * y0).sqrt();
        let th = y0.atan2(x0);
        assert_eq!(y.atan2(x).v, th);
        // value
        let v = th * r + (x0 * y0).acos() / y0 + x0.sin() * y0.cos();
        assert!(close(f.v, v));
        // central differences of the value as the oracle (step 1e-4, 4th-order stencil)
        let fv = |a: f64, b: f64| {
            b.atan2(a) * (a * a + b * b).sqrt() + (a * b).acos() / b + a.sin() * b.cos()
        };
        let h = 1e-4;
        let d = |i: usize, a: f64, b: f64| -> f64 {
            let (ea, eb) = if i == 0 { (h, 0.0) } else { (0.0, h) };
            (-fv(a + 2.0 * ea, b + 2.0 * eb) + 8.0 * fv(a + ea, b + eb) - 8.0 * fv(a - ea, b - eb)
                + fv(a - 2.0 * ea, b - 2.0 * eb))
                / (12.0 * h)
        };
        for i in 0..2 {
            assert!((f.g[i] - d(i, x0, y0)).abs() < 1e-9, "g[{i}]");
            for j in 0..2 {
                let (ea, eb) = if j == 0 { (h, 0.0) } else { (0.0, h) };
                let hij = (d(i, x0 + ea, y0 + eb) - d(i, x0 - ea, y0 - eb)) / (2.0 * h);
                let fh = f.hessian()[i][j];
                assert!((fh - hij).abs() < 1e-6, "h[{i}][{j}] {fh} {hij}");
            }
        }
        // first order agrees with second order's gradient
        let x1 = D1::<2>::var(x0, 0);
        let y1 = D1::<2>::var(y0, 1);
        let f1 = y1.atan2(x1) * (x1 * x1 + y1 * y1).sqrt()
            + (x1 * y1).acos_clamped() / y1
            + x1.sin() * y1.cos();
        assert_eq!(f1.v, f.v);
        for i in 0..2 {
            assert!(close(f1.g[i], f.g[i]));
        }
    }
}
