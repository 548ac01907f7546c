//! Dimension-generic vectors and tensors.
//!
//! Positions and velocities live in the simulation plane or volume: `D = 2`
//! holds (x, z) of the x-z plane, `D = 3` holds (x, y, z). The vertical axis
//! is always the last component, so gravity acts along `-e_{D-1}`.
//!
//! Stress is always a full symmetric 3x3 tensor: in 2D plane strain the
//! out-of-plane normal stress is not zero and enters the invariants of the
//! Drucker-Prager model (Bui et al. 2008). Its first `D` indices are the
//! simulation axes; in 2D index 2 is the out-of-plane (y) direction.

use nalgebra::{Matrix3, SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// The one floating-point type of the solver (f64 throughout: the elastic
/// stress update integrates small increments over ~10^5 steps).
pub type Real = f64;
/// A point or velocity in D dimensions.
pub type Vector<const D: usize> = SVector<Real, D>;
/// A D x D matrix (velocity gradient, in-plane stress block).
pub type Matrix<const D: usize> = SMatrix<Real, D, D>;
/// A symmetric 3x3 tensor (stress, strain rate).
pub type Tensor3 = Matrix3<Real>;

/// A symmetric 3x3 tensor stored as its six independent components
/// `xx, yy, zz, xy, xz, yz`: how particles store stress and its rate (48
/// bytes where a `Tensor3` takes 72), converted to `Tensor3` to compute.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sym3(pub [Real; 6]);

/// Component of `Sym3` holding entry (r, c).
const SYM_INDEX: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];

impl Sym3 {
    /// The full tensor.
    #[inline]
    pub fn tensor(&self) -> Tensor3 {
        Tensor3::from_fn(|r, c| self.0[SYM_INDEX[r][c]])
    }

    pub fn trace(&self) -> Real {
        self.0[0] + self.0[1] + self.0[2]
    }

    /// `self + k b`.
    #[inline]
    pub fn add_scaled(&self, b: &Sym3, k: Real) -> Sym3 {
        Sym3(std::array::from_fn(|n| self.0[n] + k * b.0[n]))
    }

    pub fn iter(&self) -> impl Iterator<Item = &Real> {
        self.0.iter()
    }
}

impl From<&Tensor3> for Sym3 {
    /// The upper triangle of `t` (a symmetric tensor loses nothing).
    #[inline]
    fn from(t: &Tensor3) -> Self {
        Sym3([
            t[(0, 0)],
            t[(1, 1)],
            t[(2, 2)],
            t[(0, 1)],
            t[(0, 2)],
            t[(1, 2)],
        ])
    }
}

impl From<Tensor3> for Sym3 {
    fn from(t: Tensor3) -> Self {
        Sym3::from(&t)
    }
}

impl std::ops::Index<(usize, usize)> for Sym3 {
    type Output = Real;
    fn index(&self, (r, c): (usize, usize)) -> &Real {
        &self.0[SYM_INDEX[r][c]]
    }
}

/// A symmetric D x D tensor stored as its diagonal and the entries above
/// it, `upper = (xy, xz, yz)` in 3D and `(xz, unused)` in 2D: the in-plane
/// stress the pair loops read of each particle (48 bytes in 3D where a
/// `Matrix<3>` takes 72; as much as a `Matrix<2>` in 2D).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymD<const D: usize> {
    diag: Vector<D>,
    upper: Vector<D>,
}

impl<const D: usize> SymD<D> {
    /// Entry (r, c).
    #[inline(always)]
    fn at(&self, r: usize, c: usize) -> Real {
        match r.cmp(&c) {
            std::cmp::Ordering::Equal => self.diag[r],
            _ => self.upper[r + c - 1],
        }
    }

    /// The upper triangle of `m` (a symmetric `m` loses nothing).
    #[inline(always)]
    pub fn from_upper(m: &Matrix<D>) -> Self {
        let mut upper = Vector::<D>::zeros();
        for r in 0..D {
            for c in r + 1..D {
                upper[r + c - 1] = m[(r, c)];
            }
        }
        Self {
            diag: m.diagonal(),
            upper,
        }
    }

    /// The full matrix.
    #[inline(always)]
    pub fn matrix(&self) -> Matrix<D> {
        Matrix::<D>::from_fn(|r, c| self.at(r, c))
    }

    /// `self - p I`.
    #[inline(always)]
    pub fn minus_pressure(&self, p: Real) -> Self {
        Self {
            diag: self.diag.add_scalar(-p),
            upper: self.upper,
        }
    }

    /// `self v`, row by row as `Matrix * Vector` sums it.
    #[inline(always)]
    pub fn apply(&self, v: &Vector<D>) -> Vector<D> {
        Vector::<D>::from_fn(|r, _| {
            let mut sum = self.at(r, 0) * v[0];
            for c in 1..D {
                sum += self.at(r, c) * v[c];
            }
            sum
        })
    }
}

impl<const D: usize> std::ops::Add for SymD<D> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            diag: self.diag + b.diag,
            upper: self.upper + b.upper,
        }
    }
}

/// Embeds a D x D tensor in the top-left block of a 3x3 tensor (zero elsewhere):
/// a plane-strain velocity gradient has no out-of-plane components.
pub fn embed<const D: usize>(m: &Matrix<D>) -> Tensor3 {
    let mut t = Tensor3::zeros();
    t.fixed_view_mut::<D, D>(0, 0).copy_from(m);
    t
}

/// The in-plane D x D block of a 3x3 tensor: what the momentum equation sees.
pub fn in_plane<const D: usize>(t: &Tensor3) -> Matrix<D> {
    t.fixed_view::<D, D>(0, 0).into_owned()
}

/// Eigen-decomposition of a symmetric D x D matrix by cyclic Jacobi rotations:
/// returns the eigenvalues and the matrix whose columns are the eigenvectors,
/// `a = Q diag(eta) Q^T`. Exact (no rotation at all) on diagonal input, robust on
/// repeated eigenvalues, one rotation in 2D. Written by hand because it runs per
/// particle per step and must not allocate.
pub fn symmetric_eigen<const D: usize>(a: &Matrix<D>) -> (Vector<D>, Matrix<D>) {
    let mut a = *a;
    let mut q = Matrix::<D>::identity();
    let scale = a.iter().fold(0.0 as Real, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return (Vector::<D>::zeros(), q);
    }
    for _sweep in 0..32 {
        let mut off: Real = 0.0;
        for p in 0..D {
            for r in (p + 1)..D {
                off = off.max(a[(p, r)].abs());
            }
        }
        if off <= Real::EPSILON * 1e-3 * scale {
            break;
        }
        for p in 0..D {
            for r in (p + 1)..D {
                let apr = a[(p, r)];
                if apr == 0.0 {
                    continue;
                }
                // Rotation angle that annihilates a[p][r] (Golub & Van Loan 8.4).
                let theta = (a[(r, r)] - a[(p, p)]) / (2.0 * apr);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..D {
                    let akp = a[(k, p)];
                    let akr = a[(k, r)];
                    a[(k, p)] = c * akp - s * akr;
                    a[(k, r)] = s * akp + c * akr;
                }
                for k in 0..D {
                    let apk = a[(p, k)];
                    let ark = a[(r, k)];
                    a[(p, k)] = c * apk - s * ark;
                    a[(r, k)] = s * apk + c * ark;
                }
                for k in 0..D {
                    let qkp = q[(k, p)];
                    let qkr = q[(k, r)];
                    q[(k, p)] = c * qkp - s * qkr;
                    q[(k, r)] = s * qkp + c * qkr;
                }
            }
        }
    }
    (a.diagonal(), q)
}

/// Work generic over the dimension, called by `dispatch` with the
/// dimension of a case: the one place the dimension is switched at run time.
pub trait InDimension {
    type Output;
    fn call<const D: usize>(self) -> Self::Output;
}

/// Calls `work` in `dimension` (2 or 3, validated with the case).
pub fn dispatch<W: InDimension>(dimension: usize, work: W) -> W::Output {
    match dimension {
        2 => work.call::<2>(),
        3 => work.call::<3>(),
        d => unreachable!("validated dimension, got {d}"),
    }
}

/// The multi-indices `k` with `lo[a] <= k[a] < hi[a]` on every axis, in
/// odometer order (axis 0 fastest); none if any range is empty. The one
/// D-dimensional index loop of the project: lattices of particles, blocks
/// of cells.
pub fn indices<const N: usize>(lo: [usize; N], hi: [usize; N]) -> Indices<N> {
    Indices {
        lo,
        hi,
        next: (0..N).all(|a| lo[a] < hi[a]).then_some(lo),
    }
}

/// The iterator of `indices`.
pub struct Indices<const N: usize> {
    lo: [usize; N],
    hi: [usize; N],
    next: Option<[usize; N]>,
}

impl<const N: usize> Iterator for Indices<N> {
    type Item = [usize; N];

    #[inline(always)]
    fn next(&mut self) -> Option<[usize; N]> {
        let k = self.next?;
        let mut n = k;
        self.next = None;
        for a in 0..N {
            n[a] += 1;
            if n[a] < self.hi[a] {
                self.next = Some(n);
                break;
            }
            n[a] = self.lo[a];
        }
        Some(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reconstruct<const D: usize>(eta: &Vector<D>, q: &Matrix<D>) -> Matrix<D> {
        q * Matrix::<D>::from_diagonal(eta) * q.transpose()
    }

    /// The symmetric storage holds a symmetric matrix exactly, and its
    /// product, sum and pressure shift are bit for bit the full matrix's.
    fn symmetric_storage_is_exact<const D: usize>() {
        let mut u = crate::neighbours::tests::random(3 + D as u64);
        let mut rnd = move || u() - 0.5;
        for _ in 0..1000 {
            let (a, b) = (
                Matrix::<D>::from_fn(|_, _| rnd()),
                Matrix::<D>::from_fn(|_, _| rnd()),
            );
            let (a, b) = (a + a.transpose(), b + b.transpose());
            let v = Vector::<D>::from_fn(|_, _| rnd());
            let (sa, sb) = (SymD::from_upper(&a), SymD::from_upper(&b));
            assert_eq!(sa.matrix(), a);
            assert_eq!(sa.apply(&v), a * v);
            assert_eq!((sa + sb).matrix(), a + b);
            let p = v[0];
            assert_eq!(
                sa.minus_pressure(p).matrix(),
                a - Matrix::<D>::identity() * p
            );
        }
    }

    #[test]
    fn symmetric_storage_is_exact_in_2d_and_3d() {
        symmetric_storage_is_exact::<2>();
        symmetric_storage_is_exact::<3>();
    }

    #[test]
    fn eigen_exact_on_diagonal() {
        let a = Matrix::<3>::from_diagonal(&Vector::<3>::new(3.0, -1.0, 2.0));
        let (eta, q) = symmetric_eigen(&a);
        assert_eq!(eta, Vector::<3>::new(3.0, -1.0, 2.0));
        assert_eq!(q, Matrix::<3>::identity());
    }

    #[test]
    fn eigen_repeated_eigenvalues() {
        // A rotated diag(2, 2, -5): the double eigenvalue must come back to rounding.
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let r = rot.matrix();
        let a = r * Matrix::<3>::from_diagonal(&Vector::<3>::new(2.0, 2.0, -5.0)) * r.transpose();
        let (eta, q) = symmetric_eigen(&a);
        let mut e: Vec<Real> = eta.iter().copied().collect();
        e.sort_by(|x, y| x.partial_cmp(y).unwrap());
        assert!(
            (e[0] + 5.0).abs() < 1e-12 && (e[1] - 2.0).abs() < 1e-12 && (e[2] - 2.0).abs() < 1e-12
        );
        assert!((reconstruct(&eta, &q) - a).norm() < 1e-12);
        assert!((q.transpose() * q - Matrix::<3>::identity()).norm() < 1e-12);
        // All three equal: a multiple of the identity is returned untouched.
        let (eta, _) = symmetric_eigen(&(Matrix::<3>::identity() * 4.0));
        assert_eq!(eta, Vector::<3>::repeat(4.0));
    }

    #[test]
    fn eigen_random_symmetric_matches_nalgebra() {
        let mut seed: u64 = 12345;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
        };
        for _ in 0..1000 {
            let mut a = Matrix::<3>::zeros();
            for i in 0..3 {
                for j in i..3 {
                    let x = rnd() * 1e5;
                    a[(i, j)] = x;
                    a[(j, i)] = x;
                }
            }
            let (eta, q) = symmetric_eigen(&a);
            assert!((reconstruct(&eta, &q) - a).norm() < 1e-9 * a.norm());
            let mut mine: Vec<Real> = eta.iter().copied().collect();
            let mut theirs: Vec<Real> = a.symmetric_eigenvalues().iter().copied().collect();
            mine.sort_by(|x, y| x.partial_cmp(y).unwrap());
            theirs.sort_by(|x, y| x.partial_cmp(y).unwrap());
            for (m, t) in mine.iter().zip(&theirs) {
                assert!((m - t).abs() < 1e-8 * a.norm());
            }
            let mut b = Matrix::<2>::zeros();
            b[(0, 0)] = rnd();
            b[(1, 1)] = rnd();
            b[(0, 1)] = rnd();
            b[(1, 0)] = b[(0, 1)];
            let (eta, q) = symmetric_eigen(&b);
            assert!((reconstruct(&eta, &q) - b).norm() < 1e-13);
        }
    }

    #[test]
    fn embed_and_in_plane_round_trip() {
        let m = Matrix::<2>::new(1.0, 2.0, 3.0, 4.0);
        let t = embed(&m);
        assert_eq!(t[(2, 2)], 0.0);
        assert_eq!(in_plane::<2>(&t), m);
    }

    #[test]
    fn indices_visit_every_point_of_the_box_once_axis_0_fastest() {
        let all: Vec<[usize; 3]> = indices([1, 0, 2], [3, 2, 4]).collect();
        assert_eq!(all.len(), 2 * 2 * 2);
        assert_eq!(&all[..3], &[[1, 0, 2], [2, 0, 2], [1, 1, 2]]);
        assert_eq!(all.last(), Some(&[2, 1, 3]));
        assert_eq!(indices([0, 5], [4, 5]).count(), 0);
        assert_eq!(indices::<0>([], []).count(), 1);
    }
}
