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
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::EnumIter)]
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

    /// Whether the form acts on a pair with `vx = v_ij.x_ij` (the artificial
    /// viscosity on approaching pairs only).
    #[inline(always)]
    pub fn acts_on(self, vx: Real) -> bool {
        self == Viscosity::Constant || vx < 0.0
    }

    /// The constants of the pair terms between materials `mi` and `mj` at
    /// smoothing length h, in dimension D.
    pub fn pair<const D: usize>(
        self,
        mi: &DruckerPrager,
        mj: &DruckerPrager,
        h: Real,
    ) -> MaterialPair {
        let viscosity = match self {
            // -2 alpha_ij c_ij h with the pair means (rho_sum = 2 rho_ij).
            Viscosity::Artificial => {
                -(mi.viscosity_alpha + mj.viscosity_alpha)
                    * (mi.sound_speed + mj.sound_speed)
                    * h
                    * 0.5
            }
            // alpha c h -> 2 (D+2) nu_ij = (D+2)(nu_i + nu_j), times 2 likewise.
            Viscosity::Constant => {
                -2.0 * (D as Real + 2.0) * (mi.kinematic_viscosity + mj.kinematic_viscosity)
            }
        };
        MaterialPair {
            viscosity,
            sound_speed: 0.5 * (mi.sound_speed + mj.sound_speed),
        }
    }
}

/// What the pair terms of two materials share, worked out once per
/// evaluation (`MaterialPairs`) rather than once per pair: looking up both
/// materials and combining their constants per pair cost 7 % of the Bui
/// case's instructions per step (callgrind, dx 2.5 mm; the sums are bit for
/// bit the same).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaterialPair {
    /// `k` of `Pi_ij = k v_ij.x_ij / ((r^2 + 0.01 h^2)(rho_i + rho_j))`.
    pub viscosity: Real,
    /// The mean sound speed `c_ij`.
    pub sound_speed: Real,
}

impl MaterialPair {
    /// `Pi_ij` of a pair the form acts on (`Viscosity::acts_on`), for
    /// `vx = v_ij.x_ij`, `r2 = r^2`, `rho_sum = rho_i + rho_j` and
    /// `softening = 0.01 h^2`.
    #[inline(always)]
    pub fn pi(&self, vx: Real, r2: Real, rho_sum: Real, softening: Real) -> Real {
        self.viscosity * vx / ((r2 + softening) * rho_sum)
    }
}

/// The `MaterialPair` of every two of a case's materials, and the
/// viscosity's softening `0.01 h^2`.
#[derive(Clone, Debug, Default)]
pub struct MaterialPairs {
    materials: usize,
    table: Vec<MaterialPair>,
    pub softening: Real,
}

impl MaterialPairs {
    /// Refills the table for `materials` (no allocation once it has grown).
    pub fn fill<const D: usize>(&mut self, materials: &[DruckerPrager], form: Viscosity, h: Real) {
        self.materials = materials.len();
        self.table.clear();
        for mi in materials {
            self.table
                .extend(materials.iter().map(|mj| form.pair::<D>(mi, mj, h)));
        }
        self.softening = 0.01 * h * h;
    }

    /// Every pair's constants, row by row (material a's row, b's column).
    pub fn table(&self) -> &[MaterialPair] {
        &self.table
    }

    /// The pair of materials `a` and `b`.
    #[inline(always)]
    pub fn get(&self, a: u16, b: u16) -> &MaterialPair {
        &self.table[a as usize * self.materials + b as usize]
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
pub fn riemann_jump(c: Real, rho: Real, u: Real, limiter: Real) -> Real {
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
        assert!(form.acts_on(-1e-4) && !form.acts_on(1e-4));
        let pair = form.pair::<2>(&m, &m, h);
        assert!(pair.pi(-1e-4, r2, rho_sum, 0.01 * h * h) > 0.0);
        // -alpha c h v.x / (rho_ij (r^2 + 0.01 h^2)).
        let expected = 0.1 * m.sound_speed * h * 1e-4 / (2000.0 * (r2 + 0.01 * h * h));
        let pi = pair.pi(-1e-4, r2, rho_sum, 0.01 * h * h);
        assert!((pi - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn constant_viscosity_opposes_both_approach_and_separation_and_ignores_h() {
        let m = material(None, Some(1e-3));
        let form = Viscosity::of(&[m]);
        assert_eq!(form, Viscosity::Constant);
        let (r2, rho_sum) = (1e-6, 4000.0);
        assert!(form.acts_on(-1e-4) && form.acts_on(1e-4));
        let pair = form.pair::<2>(&m, &m, 1e-9);
        let approach = pair.pi(-1e-4, r2, rho_sum, 1e-20);
        let separate = pair.pi(1e-4, r2, rho_sum, 1e-20);
        assert!(approach > 0.0 && separate < 0.0);
        assert!((approach + separate).abs() < 1e-15 * approach);
        // 2 (D+2) nu v.x / (rho r^2), with the small h term negligible.
        let expected = 2.0 * 4.0 * 1e-3 * 1e-4 / (2000.0 * 1e-6);
        assert!((approach - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn the_table_holds_each_pair_of_materials_either_way_round() {
        let (a, b) = (material(Some(0.1), None), material(Some(0.3), None));
        let b = DruckerPrager {
            sound_speed: 2.0 * b.sound_speed,
            ..b
        };
        let mut pairs = MaterialPairs::default();
        let h = 1e-3;
        pairs.fill::<3>(&[a, b], Viscosity::Artificial, h);
        assert_eq!(*pairs.get(0, 1), Viscosity::Artificial.pair::<3>(&a, &b, h));
        assert_eq!(pairs.get(0, 1), pairs.get(1, 0));
        assert_ne!(pairs.get(0, 0), pairs.get(1, 1));
        // -2 alpha_ij c_ij h (rho_sum = 2 rho_ij), with the pair means.
        let (alpha, c) = (0.2, 0.5 * (a.sound_speed + b.sound_speed));
        let k = pairs.get(1, 0).viscosity;
        assert!((k + 2.0 * alpha * c * h).abs() < 1e-12 * k.abs());
        assert_eq!(pairs.get(1, 0).sound_speed, c);
        assert_eq!(pairs.softening, 0.01 * h * h);
    }

    #[test]
    fn riemann_jump_is_quadratic_when_slow_and_acoustic_when_fast() {
        let m = material(Some(0.0), None);
        let (rho, c) = (2000.0, m.sound_speed);
        let slow = 0.01 * c / 20.0;
        // Separating at u: p_d = -rho c u (20 u/c) = -20 rho u^2.
        let p = riemann_jump(c, rho, slow, 20.0);
        assert!((p + 20.0 * rho * slow * slow).abs() < 1e-12 * p.abs());
        // Approaching fast: the full acoustic impedance, p_d = rho c |u|.
        let fast = 2.0 * c / 20.0;
        let p = riemann_jump(c, rho, -fast, 20.0);
        assert!((p - rho * c * fast).abs() < 1e-12 * p);
        // Separating pairs only: approach is left to the stress.
        assert!(RiemannPairs::All.act_on(-fast) && RiemannPairs::All.act_on(slow));
        assert!(!RiemannPairs::Separating.act_on(-fast));
        assert!(!RiemannPairs::Separating.act_on(0.0));
        assert!(RiemannPairs::Separating.act_on(slow));
    }
}
