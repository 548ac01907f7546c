//! The dissipation of soil-wall pairs. The viscosity sees the wall image like
//! any neighbour (`images`), unless `dissipation.wall_viscosity = false`
//! leaves the wall's tangential traction to the friction law (`friction`).
//! The dissipative pressure jump takes SPHinXsys's wall form
//! (`PlasticIntegration2ndHalf<Contact<Wall>>`): the normal relative speed
//! is `u = 2 (v_i - v_w).n` on the wall's normal n, the walls at rest, and
//! the jump `p_d` (`dissipation::riemann_jump`, the wall limiter) acts
//! along n,
//!
//! ```text
//! dv_i/dt -= n V_w p_d W'(r_iw) / rho_i,
//! ```
//!
//! so it holds a particle lifting off the wall (`u > 0`: `p_d < 0`, `W' < 0`,
//! a pull towards it) and never brakes sliding along it.

use crate::dissipation::{Dissipation, riemann_jump};
use crate::material::DruckerPrager;
use crate::space::{Real, Vector};

/// The acceleration of the pressure jump of a wall particle of volume
/// `wall_volume`, normal `n` and kernel slope `dw = W'(r)` on a soil
/// particle of velocity `v`, density `rho` and material `material`.
#[inline(always)]
pub(crate) fn wall_jump<const D: usize>(
    dissipation: &Dissipation,
    material: &DruckerPrager,
    v: &Vector<D>,
    rho: Real,
    n: &Vector<D>,
    wall_volume: Real,
    dw: Real,
) -> Vector<D> {
    let u = 2.0 * v.dot(n);
    if !dissipation.riemann_pairs.act_on(u) {
        return Vector::<D>::zeros();
    }
    let limiter = dissipation.riemann_wall_limiter;
    let p = riemann_jump(material.sound_speed, rho, u, limiter);
    n * (-wall_volume * p * dw / rho)
}
