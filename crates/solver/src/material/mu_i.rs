//! The mu(I) rheology of the liquid regime (docs/PHYSICS.md section 7; Jop,
//! Forterre & Pouliquen 2006), as a viscous stress added to the
//! Drucker-Prager stress of the solid regime.

use crate::space::{Real, Tensor3};
use serde::{Deserialize, Serialize};

/// The mu(I) rheology as a case file gives it (Jop, Forterre & Pouliquen 2006):
/// `mu(I) = mu_s + (mu_2 - mu_s)/(1 + I0/I)`, `I = |gamma_dot| d / sqrt(p/rho_s)`.
/// `mu_s` is not a key: it is the Drucker-Prager friction of the material in
/// steady simple shear, `3 alpha_phi` (see `MuI`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MuIParams {
    /// Friction coefficient at large inertial number.
    pub mu_2: Real,
    /// Inertial number scale I0.
    pub i0: Real,
    /// Grain diameter d, m.
    pub grain_diameter: Real,
    /// Grain (solid) density rho_s, kg/m^3.
    pub grain_density: Real,
    /// Upper bound of the viscosity, Pa s (no bound when absent).
    #[serde(default)]
    pub max_viscosity: Option<Real>,
}

/// The derived constants of the mu(I) rheology.
///
/// The solid regime already carries the quasi-static friction: at steady simple
/// shear on the Drucker-Prager surface (`k_c = 0`, no dilatancy) the shear stress
/// is `sqrt(J2) = -3 alpha_phi I1/3 = 3 alpha_phi p`, so `mu_s = 3 alpha_phi`. The
/// viscous stress adds the rate-dependent rest, `(mu(I) - mu_s) p`, as
/// `sigma_v = 2 eta D'` with
/// `eta = (mu(I) - mu_s) p/|gamma_dot| = (mu_2 - mu_s) d sqrt(rho_s p)/(I + I0)`,
/// `|gamma_dot| = sqrt(2 D':D')`. The last form is finite as `|gamma_dot| -> 0`
/// (mu(I) - mu_s grows like I there), which is the regularisation at small
/// shear rates; `max_viscosity` caps it. Total shear stress over pressure in
/// steady simple shear is then mu(I).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MuI {
    pub mu_s: Real,
    pub mu_2: Real,
    pub i0: Real,
    pub grain_diameter: Real,
    pub grain_density: Real,
    pub max_viscosity: Real,
}

impl MuI {
    /// The rheology over a Drucker-Prager cone of slope `alpha_phi`: `mu_s = 3 alpha_phi`.
    pub fn new(p: &MuIParams, alpha_phi: Real) -> Self {
        Self {
            mu_s: 3.0 * alpha_phi,
            mu_2: p.mu_2,
            i0: p.i0,
            grain_diameter: p.grain_diameter,
            grain_density: p.grain_density,
            max_viscosity: p.max_viscosity.unwrap_or(Real::INFINITY),
        }
    }

    /// `mu(I) = mu_s + (mu_2 - mu_s)/(1 + I0/I)`.
    pub fn friction(&self, inertial: Real) -> Real {
        self.mu_s + (self.mu_2 - self.mu_s) * inertial / (inertial + self.i0)
    }

    /// Inertial number `I = |gamma_dot| d / sqrt(p/rho_s)` (zero without pressure).
    pub fn inertial_number(&self, shear_rate: Real, pressure: Real) -> Real {
        // No shear, no inertia: also where `rho_s/p` overflows (p subnormal,
        // as on a particle shedding its stress), which would give 0 x inf.
        if pressure > 0.0 && shear_rate > 0.0 {
            shear_rate * self.grain_diameter * (self.grain_density / pressure).sqrt()
        } else {
            0.0
        }
    }

    /// Viscous stress `2 eta D'` for stress `sigma` and velocity gradient `l`
    /// (3x3), and the viscosity eta; both zero without compression.
    pub fn viscous_stress(&self, sigma: &Tensor3, l: &Tensor3) -> (Tensor3, Real) {
        let p = -sigma.trace() / 3.0;
        if p <= 0.0 {
            return (Tensor3::zeros(), 0.0);
        }
        let d = (l + l.transpose()) * 0.5;
        let dev = d - Tensor3::identity() * (d.trace() / 3.0);
        let rate = (2.0 * dev.dot(&dev)).sqrt();
        let inertial = self.inertial_number(rate, p);
        let eta = ((self.mu_2 - self.mu_s) * self.grain_diameter * (self.grain_density * p).sqrt()
            / (inertial + self.i0))
            .min(self.max_viscosity);
        (dev * (2.0 * eta), eta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{DpFit, DruckerPrager, MaterialParams};

    /// Drives one material point in steady simple shear (`v_x = gamma_dot z`)
    /// at constant volume from an isotropic pressure: the Drucker-Prager stress
    /// settles on the yield surface and the total shear stress over pressure,
    /// with the mu(I) viscous stress added, must follow mu(I).
    #[test]
    fn simple_shear_stress_ratio_follows_mu_of_i() {
        let mut params = MaterialParams {
            density: 1550.0,
            youngs_modulus: 5.0e6,
            poisson_ratio: 0.3,
            friction_angle: 22.9,
            cohesion: 0.0,
            dilatancy_angle: 0.0,
            viscosity_alpha: Some(0.0),
            kinematic_viscosity: None,
            mu_i: None,
            friction_law: None,
        };
        params.mu_i = Some(MuIParams {
            mu_2: 0.64,
            i0: 0.28,
            grain_diameter: 0.5e-3,
            grain_density: 2500.0,
            max_viscosity: None,
        });
        let m = DruckerPrager::new(&params, DpFit::PlaneStrain);
        let rheology = m.mu_i.unwrap();
        assert!(
            (rheology.mu_s - 0.38).abs() < 0.01,
            "mu_s {}",
            rheology.mu_s
        );
        let p = 1000.0;
        for inertial in [0.001, 0.01, 0.1, 0.3, 1.0, 3.0] {
            // gamma_dot for this I at pressure p.
            let rate = inertial / (rheology.grain_diameter * (rheology.grain_density / p).sqrt());
            let mut l = Tensor3::zeros();
            l[(0, 2)] = rate;
            let mut sigma = Tensor3::from_diagonal_element(-p);
            // Shear to 2 % strain: far past the yield strain (~5e-4).
            let steps = 4000;
            let dt = 0.02 / rate / steps as Real;
            for _ in 0..steps {
                sigma = m.admissible(&(sigma + m.stress_rate(&sigma, &l).0 * dt));
            }
            let total = sigma + rheology.viscous_stress(&sigma, &l).0;
            let pressure = -total.trace() / 3.0;
            let ratio = total[(0, 2)] / pressure;
            let expected = rheology.friction(inertial);
            assert!(
                (ratio - expected).abs() < 2e-3 * expected,
                "I = {inertial}: tau/p = {ratio}, mu(I) = {expected}"
            );
        }
    }

    #[test]
    fn mu_of_i_viscosity_is_bounded_and_vanishes_without_pressure() {
        let rheology = MuI {
            mu_s: 0.38,
            mu_2: 0.64,
            i0: 0.28,
            grain_diameter: 1e-3,
            grain_density: 2500.0,
            max_viscosity: 0.5,
        };
        let mut l = Tensor3::zeros();
        l[(0, 2)] = 1e-9;
        let sigma = Tensor3::from_diagonal_element(-1e5);
        // The capped viscosity: sigma_v,xz = eta gamma_dot with eta = 0.5.
        let (v, eta) = rheology.viscous_stress(&sigma, &l);
        assert_eq!(eta, 0.5);
        assert!((v[(0, 2)] - 0.5e-9).abs() < 1e-20);
        assert_eq!(v.trace(), 0.0);
        assert_eq!(
            rheology.viscous_stress(&Tensor3::from_diagonal_element(10.0), &l),
            (Tensor3::zeros(), 0.0)
        );
        // A vanishing pressure (a particle shedding its stress) with no
        // shear, uncapped: finite, where rho_s/p overflows.
        let uncapped = MuI {
            max_viscosity: Real::INFINITY,
            ..rheology
        };
        let faint = Tensor3::from_diagonal_element(-1e-310);
        let (v, eta) = uncapped.viscous_stress(&faint, &Tensor3::zeros());
        assert!(
            eta.is_finite() && v.iter().all(|x| x.is_finite()),
            "{eta} {v}"
        );
        let (v, eta) = uncapped.viscous_stress(&faint, &l);
        assert!(
            eta.is_finite() && v.iter().all(|x| x.is_finite()),
            "{eta} {v}"
        );
    }
}
