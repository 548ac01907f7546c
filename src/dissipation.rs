//! Dissipation in the pair sums: the liquid-regime viscosity (docs/PHYSICS.md
//! section 4, paper Eq. 17) in two forms, and the dissipative pressure jump
//! of an acoustic Riemann solver. Each is a term of the momentum equation,
//! `dv_i/dt -= sum_j m_j Pi_ij grad_i W_ij`, with a pair-symmetric `Pi_ij`
//! (so momentum is conserved pair by pair) of the sign that opposes the
//! relative normal motion (so it only takes kinetic energy out).
//!
//! - **Artificial viscosity** (the paper's, Monaghan 1992):
//!   `Pi_ij = -alpha c_ij h v_ij.x_ij / (rho_ij (r^2 + 0.01 h^2))` on
//!   approaching pairs (`v_ij.x_ij < 0`) only, bars the pair means. Taken
//!   on all pairs this term is a viscosity `alpha c_s h / (2(D+2))`
//!   (Monaghan 2005, section 4.5); on approaching pairs alone, half the
//!   pairs of a shear flow, it is `alpha c_s h / (4(D+2))` (measured: a shear
//!   mode decays within 3 % of a constant viscosity of that value,
//!   `tests/dissipation.rs`). Either way it shrinks with h, so the flow it
//!   rules changes with the resolution.
//! - **Constant viscosity** (`material.kinematic_viscosity = nu`): the same
//!   term with `alpha c_s h` replaced by `2(D+2) nu` and taken on every pair,
//!   approaching or separating: the SPH form of a Newtonian viscous stress
//!   of kinematic viscosity nu (Monaghan 2005, section 4.5), held in
//!   physical units whatever the resolution. Acting on separating pairs too,
//!   it resists the pulling apart of a flow's toe as well as its compression.
//!   At h/dx = 1.2 the lattice sums give 73 % of nu (93 % at h/dx = 2), the
//!   same at every dx. The laboratory cases state the paper's alpha as a
//!   nu by Monaghan's rule at the paper's resolution, `alpha c_s h / (2(D+2))`
//!   (twice the viscosity of the approaching-pairs form there: with that
//!   half the Bui front does not converge, docs/validation.md).
//! - **Dissipative pressure jump** (`dissipation.riemann`): the dissipation of
//!   the linearised (acoustic) Riemann problem between the two particles,
//!   `p_d = -Z u min(beta |u| / c, 1)`, `u = v_ij.x_ij / r` (the normal
//!   relative speed, positive when separating), `Z = rho_ij c_ij` the pair's
//!   acoustic impedance and beta the limiter: the low-dissipation Riemann
//!   solver of Zhang, Hu & Adams (2017, J. Comput. Phys. 335) as SPHinXsys's
//!   plastic integration applies it to granular continua
//!   (`PlasticIntegration2ndHalf`): on separating pairs only
//!   (`riemann_pairs = "separating"`, the default; `"all"` adds approaching
//!   ones), so that it resists the pulling apart of the toe and leaves
//!   compression to the stress; against walls `u = 2 v_i.n` on the wall's
//!   normal n and the jump acts along n (it holds a particle lifting off
//!   the floor, and leaves sliding along the wall to the wall condition).
//!   The limiter is the solver's default, beta = 3, on soil and wall pairs;
//!   SPHinXsys's plastic integration takes 20 D between soil particles,
//!   which damps the Bui collapse at dx 5 mm to a front 13 % short
//!   (docs/validation.md).
//!   `Pi_ij = p_d/(rho_i rho_j)`. Quadratic in u below `c/beta`
//!   (`p_d = -beta rho u^2`), so slow deformation keeps nearly all its
//!   energy, and, u being a velocity difference over one spacing, it
//!   vanishes as dx^2 under refinement: a numerical dissipation, not a
//!   rheology.
//!
//! Wall pairs see the wall image (`boundary`); `dissipation.wall_viscosity =
//! false` takes the viscosity off them, leaving the wall's tangential
//! traction to the stated basal friction law (`boundary.condition =
//! "friction"`).

use crate::material::DruckerPrager;
use crate::space::Real;
use serde::{Deserialize, Serialize};

/// The dissipation terms of a case (`[dissipation]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dissipation {
    /// The dissipative pressure jump on every pair (soil and wall).
    pub riemann: bool,
    /// Its limiter beta on soil pairs, `min(beta |u|/c, 1)`.
    pub riemann_limiter: Real,
    /// Its limiter on soil-wall pairs.
    pub riemann_wall_limiter: Real,
    /// The pairs it acts on.
    pub riemann_pairs: RiemannPairs,
    /// Whether the viscosity acts on soil-wall pairs.
    pub wall_viscosity: bool,
}

impl Default for Dissipation {
    fn default() -> Self {
        Self {
            riemann: false,
            riemann_limiter: 3.0,
            riemann_wall_limiter: 3.0,
            riemann_pairs: RiemannPairs::Separating,
            wall_viscosity: true,
        }
    }
}

/// The pairs the dissipative pressure jump acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RiemannPairs {
    /// Approaching and separating pairs.
    All,
    /// Separating pairs only (`u > 0`), as SPHinXsys's plastic integration
    /// applies it: it resists pulling apart and leaves compression to the
    /// stress.
    Separating,
}

/// The form of the liquid-regime viscosity, from the materials.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Viscosity {
    /// alpha of Eq. 17 on approaching pairs.
    Artificial,
    /// A constant kinematic viscosity on every pair.
    Constant,
}

impl Viscosity {
    /// The form of a case's materials (all of one form: `case` checks it).
    pub fn of(materials: &[DruckerPrager]) -> Self {
        if materials.iter().any(|m| m.kinematic_viscosity > 0.0) {
            Viscosity::Constant
        } else {
            Viscosity::Artificial
        }
    }

    /// `Pi_ij` of the pair (zero where the form does not act), for
    /// `vx = v_ij.x_ij`, `r2 = r^2`, the mean density `2 rho_ij = rho_i + rho_j`
    /// given as `rho_sum`, and dimension D.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn pi<const D: usize>(
        self,
        mi: &DruckerPrager,
        mj: &DruckerPrager,
        vx: Real,
        r2: Real,
        rho_sum: Real,
        h: Real,
    ) -> Real {
        match self {
            Viscosity::Artificial if vx < 0.0 => {
                // -alpha c h mu with the pair means, one division.
                -(mi.viscosity_alpha + mj.viscosity_alpha)
                    * (mi.sound_speed + mj.sound_speed)
                    * h
                    * vx
                    / (2.0 * (r2 + 0.01 * h * h) * rho_sum)
            }
            Viscosity::Artificial => 0.0,
            Viscosity::Constant => {
                // alpha c h -> 2 (D+2) nu_ij = (D+2)(nu_i + nu_j); rho_ij = rho_sum/2.
                -2.0 * (D as Real + 2.0) * (mi.kinematic_viscosity + mj.kinematic_viscosity) * vx
                    / ((r2 + 0.01 * h * h) * rho_sum)
            }
        }
    }
}

impl RiemannPairs {
    /// Whether the jump acts on a pair whose normal relative motion has the
    /// sign of `u` (positive apart): the separating-only test comes before
    /// anything is computed for the pair.
    #[inline(always)]
    pub fn act_on(self, u: Real) -> bool {
        self == RiemannPairs::All || u > 0.0
    }
}

/// The dissipative pressure jump `p_d = -Z u min(beta |u|/c, 1)` of a pair
/// whose normal relative speed is `u` (positive apart), `Z = rho c` with
/// `rho` and `c` the pair means and beta the `limiter`. A soil pair takes
/// `Pi_ij = p_d/(rho_i rho_j)`; a wall pair the pressure `p_d` along the
/// wall's normal (`boundary::wall_jump`). Which pairs take it is
/// `RiemannPairs::act_on`.
#[inline(always)]
pub fn riemann_jump(
    mi: &DruckerPrager,
    mj: &DruckerPrager,
    rho: Real,
    u: Real,
    limiter: Real,
) -> Real {
    let c = 0.5 * (mi.sound_speed + mj.sound_speed);
    -rho * c * u * (limiter * u.abs() / c).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{DpFit, MaterialParams};

    fn material(alpha: Option<Real>, nu: Option<Real>) -> DruckerPrager {
        DruckerPrager::new(
            &MaterialParams {
                density: 2000.0,
                youngs_modulus: 1e6,
                poisson_ratio: 0.3,
                friction_angle: 30.0,
                cohesion: 0.0,
                dilatancy_angle: 0.0,
                viscosity_alpha: alpha,
                kinematic_viscosity: nu,
                mu_i: None,
                friction_law: None,
            },
            DpFit::PlaneStrain,
        )
    }

    #[test]
    fn artificial_viscosity_acts_on_approaching_pairs_only() {
        let m = material(Some(0.1), None);
        let form = Viscosity::of(&[m]);
        assert_eq!(form, Viscosity::Artificial);
        let (r2, rho_sum, h) = (1e-6, 4000.0, 1.2e-3);
        assert!(form.pi::<2>(&m, &m, -1e-4, r2, rho_sum, h) > 0.0);
        assert_eq!(form.pi::<2>(&m, &m, 1e-4, r2, rho_sum, h), 0.0);
    }

    #[test]
    fn constant_viscosity_opposes_both_approach_and_separation_and_ignores_h() {
        let m = material(None, Some(1e-3));
        let form = Viscosity::of(&[m]);
        assert_eq!(form, Viscosity::Constant);
        let (r2, rho_sum) = (1e-6, 4000.0);
        let approach = form.pi::<2>(&m, &m, -1e-4, r2, rho_sum, 1e-9);
        let separate = form.pi::<2>(&m, &m, 1e-4, r2, rho_sum, 1e-9);
        assert!(approach > 0.0 && separate < 0.0);
        assert!((approach + separate).abs() < 1e-15 * approach);
        // 2 (D+2) nu v.x / (rho r^2), with the small h term negligible.
        let expected = 2.0 * 4.0 * 1e-3 * 1e-4 / (2000.0 * 1e-6);
        assert!((approach - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn riemann_jump_is_quadratic_when_slow_and_acoustic_when_fast() {
        let m = material(Some(0.0), None);
        let (rho, c) = (2000.0, m.sound_speed);
        let slow = 0.01 * c / 20.0;
        // Separating at u: p_d = -rho c u (20 u/c) = -20 rho u^2.
        let p = riemann_jump(&m, &m, rho, slow, 20.0);
        assert!((p + 20.0 * rho * slow * slow).abs() < 1e-12 * p.abs());
        // Approaching fast: the full acoustic impedance, p_d = rho c |u|.
        let fast = 2.0 * c / 20.0;
        let p = riemann_jump(&m, &m, rho, -fast, 20.0);
        assert!((p - rho * c * fast).abs() < 1e-12 * p);
        // Separating pairs only: approach is left to the stress.
        assert!(RiemannPairs::All.act_on(-fast) && RiemannPairs::All.act_on(slow));
        assert!(!RiemannPairs::Separating.act_on(-fast));
        assert!(!RiemannPairs::Separating.act_on(0.0));
        assert!(RiemannPairs::Separating.act_on(slow));
    }
}
