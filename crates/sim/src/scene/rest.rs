//! The stress of an erodible layer at rest on its slope (`erodible.stress =
//! "rest"`, docs/PHYSICS.md, "A static layer on a slope"): the shape of the
//! tensor from the slope's equilibrium and the Drucker-Prager cone
//! (`rest_stress`), and, for a tank's layer of lattice rows, the normal
//! stress each row carries in the SPH's own equilibrium (`row_loads`).

use talus_solver::boundary::WallPressure;
use talus_solver::kernel::Kernel;
use talus_solver::space::{Matrix, Real, Tensor3, Vector, embed, indices};

/// The stress of a layer at rest on a slope of unit upward normal `n` under
/// gravity `g`, at a depth whose overburden has the mass `weight` per unit
/// area of the slope. The equilibrium of an infinite slope fixes the
/// traction on the planes parallel to it, `σ n = weight g`: the normal
/// stress `σ_nn = weight g·n` and the shear `weight g_t`, `g_t = g - (g·n)
/// n`, so `τ/σ_nn = tanθ`. It leaves the stresses along and across the
/// slope free; they take `k σ_nn` with `k = 1 + 2 tan²θ`, the value that
/// minimises `√J2 / (-I1)`, so that the state lies furthest inside the
/// cone: with the plane-strain fit inside it up to θ = φ (isotropic on a
/// level bed).
pub(crate) fn rest_stress<const D: usize>(g: &Vector<D>, n: &Vector<D>, weight: Real) -> Tensor3 {
    let gn = g.dot(n);
    let gt = g - gn * n;
    let tan2 = if gn != 0.0 {
        gt.norm_squared() / (gn * gn)
    } else {
        0.0
    };
    let normal = weight * gn;
    let along = (1.0 + 2.0 * tan2) * normal;
    let nn = n * n.transpose();
    let shear = weight * (gt * n.transpose() + n * gt.transpose());
    let mut sigma = embed(&(along * (Matrix::<D>::identity() - nn) + normal * nn + shear));
    if D == 2 {
        sigma[(2, 2)] = along; // across the plane of a plane-strain case
    }
    sigma
}

/// The normal stress of each row of a layer of `rows` lattice rows of
/// spacing `dx` on a wall of `layers` rows (its images, `boundary::images`,
/// showing each particle its own normal stress, plus the hydrostatic
/// pressure with `WallPressure::Hydrostatic`), bottom row first, in units
/// of `ρ |g_n| dx`: the solution of the rows' momentum balance along the
/// normal in the SPH's own sums,
/// `Σ_l a_l [(s_r + s_{r-l}) - (s_r + s_{r+l})] = 1` over the neighbours'
/// rows `r ± l` within the support (those below 0 the wall's images, those
/// above the top none), `a_l = dx V Σ |dW/dr| l dx / |x|` over a row of the
/// lattice at `l` spacings. The continuum's `r + 1/2` from the top is not
/// that balance at a free surface: the top row's own stress meets no
/// neighbour above it, which the symmetric sum reads as a push, so the SPH
/// holds the top row with about 0.4 of it and the row below with more (two
/// rows at h = 1.2 dx: 0.19 and 2.16 against 0.5 and 1.5). A layer built
/// with the continuum's stress sheds the difference in its first
/// milliseconds, and its surface row, unloaded along the elastic path,
/// leaves the cone and creeps (docs/validation.md, "a layer alone on the
/// incline"). Built with these, its rows start at rest.
pub(crate) fn row_loads<const D: usize>(
    kernel: &Kernel,
    dx: Real,
    rows: usize,
    layers: usize,
    pressure: WallPressure,
) -> Vec<Real> {
    let reach = (kernel.support() / dx).floor() as usize;
    let a: Vec<Real> = (1..=reach).map(|l| row_sum::<D>(kernel, dx, l)).collect();
    let hydrostatic = matches!(pressure, WallPressure::Hydrostatic);
    // A dense system: a layer has a few tens of rows at most.
    let mut m = nalgebra::DMatrix::<Real>::zeros(rows, rows);
    let mut b = nalgebra::DVector::<Real>::from_element(rows, 1.0);
    for r in 0..rows {
        for (l, &al) in (1..=reach).zip(&a) {
            // The row l below: a soil row, or the wall's image of r.
            if l <= r {
                m[(r, r)] += al;
                m[(r, r - l)] += al;
            } else if l - r <= layers {
                m[(r, r)] += 2.0 * al;
                if hydrostatic {
                    b[r] -= al * l as Real;
                }
            }
            // The row l above, if any.
            if r + l < rows {
                m[(r, r)] -= al;
                m[(r, r + l)] -= al;
            }
        }
    }
    m.lu()
        .solve(&b)
        .expect("a layer's rows balance: the system is regular")
        .iter()
        .copied()
        .collect()
}

/// `a_l = dx V Σ_j |dW/dr| (l dx)/r_j` over the particles `j` of a lattice
/// row (2D) or plane (3D) at `l` spacings from a particle: the SPH weight
/// of that row's stresses in the particle's momentum balance along the
/// normal.
fn row_sum<const D: usize>(kernel: &Kernel, dx: Real, l: usize) -> Real {
    let reach = (kernel.support() / dx).ceil() as usize;
    let width = 2 * reach + 1;
    let z = l as Real * dx;
    let mut sum = 0.0;
    for k in indices([0; 2], [width, if D == 3 { width } else { 1 }]) {
        let along = |a: usize| (k[a] as Real - if a < D - 1 { reach as Real } else { 0.0 }) * dx;
        let r = (along(0).powi(2) + along(1).powi(2) + z * z).sqrt();
        if r < kernel.support() {
            sum += -kernel.dw(r) * z / r;
        }
    }
    sum * dx * dx.powi(D as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_solver::kernel::KernelKind;

    /// Drucker-Prager's `√J2 / (-I1)`.
    fn cone_ratio(s: &Tensor3) -> Real {
        let i1 = s.trace();
        let dev = s - Tensor3::identity() * (i1 / 3.0);
        (0.5 * dev.component_mul(&dev).sum()).sqrt() / -i1
    }

    #[test]
    fn the_rest_state_carries_the_slopes_weight_furthest_inside_the_cone() {
        let theta: Real = 22.0_f64.to_radians();
        let g = Vector::<2>::new(9.81 * theta.sin(), -9.81 * theta.cos());
        let n = Vector::<2>::new(0.0, 1.0);
        let s = rest_stress(&g, &n, 15.5);
        // The traction on the slope's planes is the weight above them.
        let traction = s.fixed_view::<2, 2>(0, 0) * n;
        assert!((traction - g * 15.5).norm() < 1e-12);
        // Any other stress along or across the slope is nearer the cone.
        let best = cone_ratio(&s);
        for (dxx, dyy) in [
            (0.05, 0.0),
            (-0.05, 0.0),
            (0.0, 0.05),
            (0.0, -0.05),
            (0.03, 0.03),
        ] {
            let mut t = s;
            t[(0, 0)] *= 1.0 + dxx;
            t[(2, 2)] *= 1.0 + dyy;
            assert!(cone_ratio(&t) > best, "{dxx} {dyy}");
        }
        // At the friction angle of the plane-strain fit it reaches the cone:
        // alpha = tan(phi) / sqrt(9 + 12 tan^2 phi).
        let phi: Real = 25.5_f64.to_radians();
        let alpha = phi.tan() / (9.0 + 12.0 * phi.tan().powi(2)).sqrt();
        let g = Vector::<2>::new(phi.sin(), -phi.cos());
        assert!((cone_ratio(&rest_stress(&g, &n, 1.0)) - alpha).abs() < 1e-12);
        // A level bed rests isotropic; a tilted normal in 3D keeps the weight.
        let level = rest_stress(&Vector::<2>::new(0.0, -9.81), &n, 1.0);
        assert!((level - Tensor3::identity() * -9.81).norm() < 1e-12);
        let n3 = Vector::<3>::new(0.3, -0.2, 1.0).normalize();
        let g3 = Vector::<3>::new(0.0, 0.0, -9.81);
        let s3 = rest_stress(&g3, &n3, 2.0);
        assert!((s3 * n3 - g3 * 2.0).norm() < 1e-12);
    }

    #[test]
    fn rows_in_the_sph_balance_carry_the_layers_weight() {
        let dx = 0.005;
        for d in [2, 3] {
            let kernel = Kernel::new(KernelKind::YangLiu, 1.2 * dx, d);
            let loads = |rows| match d {
                2 => row_loads::<2>(&kernel, dx, rows, 3, WallPressure::Image),
                _ => row_loads::<3>(&kernel, dx, rows, 3, WallPressure::Image),
            };
            // Two rows: the top one carries well under the continuum's 1/2.
            let two = loads(2);
            assert!(two[1] < 0.3 && two[0] > 1.8, "{d}D {two:?}");
            // Deep in a thick layer the load grows by one row's weight per
            // row, to the lattice's normalisation of the kernel gradient
            // (over two rows: the collocated sums couple rows of one parity).
            let deep = loads(40);
            let step = 0.5 * (deep[10] - deep[12]);
            assert!((step - 1.0).abs() < 0.1, "{d}D {step}");
            assert!(deep.iter().all(|&s| s > 0.0));
        }
    }
}
