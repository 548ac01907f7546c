//! Smoothing kernels W(r, h) and their radial derivatives, all with support 2h.
//!
//! - Yang & Liu (2012), the model's kernel (docs/PHYSICS.md section 2, paper Eq. 16):
//!   `W = a_D {q^3 - 6q + 6 (q<1); (2-q)^3 (1<=q<2)}`, `a_D = 1/(3 pi h^2)` (2D),
//!   `15/(62 pi h^3)` (3D). Its second derivative is non-negative.
//! - Wendland C2 (Wendland 1995): `W = a_D (1 - q/2)^4 (2q + 1)`,
//!   `a_D = 7/(4 pi h^2)`, `21/(16 pi h^3)`.
//! - Cubic B-spline (Monaghan & Lattanzio 1985):
//!   `W = a_D {1 - 1.5q^2 + 0.75q^3 (q<1); 0.25(2-q)^3 (1<=q<2)}`,
//!   `a_D = 10/(7 pi h^2)`, `1/(pi h^3)`.

use crate::space::Real;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which kernel a case uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, strum::EnumIter)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    #[default]
    YangLiu,
    WendlandC2,
    CubicSpline,
}

/// A kernel of fixed smoothing length `h` in `dim` dimensions.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    kind: KernelKind,
    h: Real,
    inv_h: Real,
    norm: Real,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: Real, dim: usize) -> Self {
        let hd = h.powi(dim as i32);
        let norm = match (kind, dim) {
            (KernelKind::YangLiu, 2) => 1.0 / (3.0 * PI),
            (KernelKind::YangLiu, _) => 15.0 / (62.0 * PI),
            (KernelKind::WendlandC2, 2) => 7.0 / (4.0 * PI),
            (KernelKind::WendlandC2, _) => 21.0 / (16.0 * PI),
            (KernelKind::CubicSpline, 2) => 10.0 / (7.0 * PI),
            (KernelKind::CubicSpline, _) => 1.0 / PI,
        } / hd;
        Self {
            kind,
            h,
            inv_h: 1.0 / h,
            norm,
        }
    }

    /// The kernel's form, `1/h` and its normalisation `a_D`, for the
    /// device's copy of these formulas (`gpu`).
    pub fn parts(&self) -> (KernelKind, Real, Real) {
        (self.kind, self.inv_h, self.norm)
    }

    pub fn h(&self) -> Real {
        self.h
    }

    /// Support radius, 2h for every kernel here.
    pub fn support(&self) -> Real {
        2.0 * self.h
    }

    /// W(r).
    #[inline(always)]
    pub fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 2.0 - q;
        self.norm
            * match self.kind {
                KernelKind::YangLiu if q < 1.0 => q * q * q - 6.0 * q + 6.0,
                KernelKind::YangLiu => t * t * t,
                KernelKind::WendlandC2 => {
                    let u = 0.5 * t;
                    u * u * u * u * (2.0 * q + 1.0)
                }
                KernelKind::CubicSpline if q < 1.0 => 1.0 - 1.5 * q * q + 0.75 * q * q * q,
                KernelKind::CubicSpline => 0.25 * t * t * t,
            }
    }

    /// dW/dr (non-positive); the gradient is `dW/dr * x_ij / r`.
    #[inline(always)]
    pub fn dw(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 2.0 - q;
        self.norm
            * self.inv_h
            * match self.kind {
                KernelKind::YangLiu if q < 1.0 => 3.0 * q * q - 6.0,
                KernelKind::YangLiu => -3.0 * t * t,
                KernelKind::WendlandC2 => {
                    let u = 0.5 * t;
                    -5.0 * q * u * u * u
                }
                KernelKind::CubicSpline if q < 1.0 => -3.0 * q + 2.25 * q * q,
                KernelKind::CubicSpline => -0.75 * t * t,
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [KernelKind; 3] = [
        KernelKind::YangLiu,
        KernelKind::WendlandC2,
        KernelKind::CubicSpline,
    ];

    /// Radial quadrature of the kernel over its support: 2 pi r dr or 4 pi r^2 dr.
    fn radial_integral(k: &Kernel, dim: usize, f: impl Fn(Real) -> Real) -> Real {
        let n = 20000;
        let dr = k.support() / n as Real;
        (0..n)
            .map(|i| {
                let r = (i as Real + 0.5) * dr;
                let shell = if dim == 2 {
                    2.0 * PI * r
                } else {
                    4.0 * PI * r * r
                };
                f(r) * shell * dr
            })
            .sum()
    }

    #[test]
    fn kernels_integrate_to_one() {
        for kind in KINDS {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 0.013, dim);
                let s = radial_integral(&k, dim, |r| k.w(r));
                assert!((s - 1.0).abs() < 1e-6, "{kind:?} {dim}D integrates to {s}");
            }
        }
    }

    #[test]
    fn derivative_matches_finite_difference_and_is_continuous() {
        for kind in KINDS {
            let k = Kernel::new(kind, 0.7, 3);
            for i in 1..400 {
                let r = i as Real * 0.005 * k.support();
                let e = 1e-6;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                assert!(
                    (fd - k.dw(r)).abs() < 1e-6 * k.dw(0.3).abs().max(1.0),
                    "{kind:?} r={r}"
                );
            }
            // Continuity of W at q = 1 and at the support edge.
            let h = k.h();
            assert!((k.w(h * (1.0 - 1e-12)) - k.w(h * (1.0 + 1e-12))).abs() < 1e-9);
            assert!(k.w(2.0 * h * (1.0 - 1e-9)).abs() < 1e-9);
            assert_eq!(k.w(2.0 * h), 0.0);
        }
    }

    /// The first moment of the gradient: `int (x - x') grad W dV = -I`,
    /// checked through its radial form `int r dW/dr dV = -dim`.
    #[test]
    fn gradient_first_moment_is_identity() {
        for kind in KINDS {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 0.02, dim);
                let m = radial_integral(&k, dim, |r| r * k.dw(r));
                assert!((m + dim as Real).abs() < 1e-5, "{kind:?} {dim}D: {m}");
            }
        }
    }

    #[test]
    fn yang_liu_second_derivative_non_negative() {
        let k = Kernel::new(KernelKind::YangLiu, 1.0, 2);
        for i in 1..199 {
            let r = i as Real * 0.01;
            let e = 1e-4;
            assert!(k.dw(r + e) - k.dw(r - e) >= -1e-12, "W'' < 0 at r = {r}");
        }
    }
}
