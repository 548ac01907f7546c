//! Granular material: Drucker-Prager elasto-plasticity with non-associated
//! flow and the Jaumann stress rate (docs/PHYSICS.md section 3; paper Eq. 3-11;
//! Bui et al. 2008), plus the liquid-regime rheology: the constant artificial
//! viscosity of Eq. 17 or the mu(I) rheology (docs/PHYSICS.md section 7).
//!
//! Stress is tension-positive. `I1 = tr sigma`, `s = sigma - I1/3 I`,
//! `J2 = s:s/2`. Yield `f = sqrt(J2) + alpha_phi I1 - k_c`, plastic potential
//! `g = sqrt(J2) + alpha_psi I1`.

pub mod mu_i;

pub use mu_i::{MuI, MuIParams};

use crate::friction_law::FrictionLaw;
use crate::space::{Real, Tensor3};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// How the Drucker-Prager cone is fitted to Coulomb's c and phi.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, strum::EnumIter)]
#[serde(rename_all = "snake_case")]
pub enum DpFit {
    /// `alpha = tan(phi)/sqrt(9 + 12 tan^2 phi)`, `k_c = 3c/sqrt(9 + 12 tan^2 phi)`:
    /// Mohr-Coulomb in plane strain for associated flow (the paper's, Bui
    /// et al.'s).
    PlaneStrain,
    /// Mohr-Coulomb in plane strain for the flow rule's dilatancy angle psi:
    /// `alpha = sin(phi) S / (3 (3 + sin phi sin psi))`,
    /// `k_c = c cos(phi) S / (3 + sin phi sin psi)`, `S = sqrt(9 + 3 sin^2 psi)`
    /// (at steady plastic flow `deps_zz^p = 0` asks `s_zz = -2 alpha_psi
    /// sqrt(J2)`; docs/validation.md). `PlaneStrain` at psi = phi;
    /// `sin(phi)/3`, `c cos(phi)` for a non-dilatant material.
    PlaneStrainNonAssociated,
    /// `alpha = 2 sin(phi)/(sqrt(3)(3 - sin phi))`, `k_c = 6 c cos(phi)/(sqrt(3)(3 - sin phi))`.
    CompressionCone,
}

impl DpFit {
    /// The default fit of a dimension: plane strain in 2D, the triaxial
    /// compression cone in 3D (docs/PHYSICS.md section 3).
    pub fn default_for(dim: usize) -> Self {
        if dim == 2 {
            DpFit::PlaneStrain
        } else {
            DpFit::CompressionCone
        }
    }

    /// `(alpha, k_c)` for friction (or dilatancy) angle `angle_deg`, the
    /// flow rule's dilatancy angle `dilatancy_deg` and cohesion `c`. The
    /// potential's `alpha_psi` is `constants(psi, psi, 0).0`.
    pub fn constants(self, angle_deg: Real, dilatancy_deg: Real, c: Real) -> (Real, Real) {
        let a = angle_deg.to_radians();
        match self {
            DpFit::PlaneStrain => {
                let d = (9.0 + 12.0 * a.tan().powi(2)).sqrt();
                (a.tan() / d, 3.0 * c / d)
            }
            DpFit::PlaneStrainNonAssociated => {
                let (sin_phi, sin_psi) = (a.sin(), dilatancy_deg.to_radians().sin());
                let s = (9.0 + 3.0 * sin_psi * sin_psi).sqrt();
                let d = 3.0 + sin_phi * sin_psi;
                (sin_phi * s / (3.0 * d), c * a.cos() * s / d)
            }
            DpFit::CompressionCone => {
                let d = 3.0_f64.sqrt() * (3.0 - a.sin());
                (2.0 * a.sin() / d, 6.0 * c * a.cos() / d)
            }
        }
    }
}

/// A material as a case file gives it (SI units, angles in degrees).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialParams {
    /// Bulk density, kg/m^3.
    pub density: Real,
    /// Young's modulus E, Pa.
    pub youngs_modulus: Real,
    /// Poisson's ratio nu.
    pub poisson_ratio: Real,
    /// Internal friction angle phi, degrees.
    pub friction_angle: Real,
    /// Cohesion c, Pa.
    #[serde(default)]
    pub cohesion: Real,
    /// Dilatancy angle psi, degrees (0: no volume change at failure).
    #[serde(default)]
    pub dilatancy_angle: Real,
    /// Artificial viscosity alpha of Eq. 17, the liquid-regime rheology as
    /// the paper writes it: it acts on approaching pairs only, and its
    /// viscosity `alpha c_s h / (2(D+2))` shrinks with the resolution.
    /// Exactly one of this and `kinematic_viscosity` is given.
    #[serde(default)]
    pub viscosity_alpha: Option<Real>,
    /// The liquid-regime rheology as a constant kinematic viscosity nu, m^2/s,
    /// held in physical units whatever the resolution (`physics`: the same
    /// pair term with `alpha c_s h` replaced by `2(D+2) nu`, on approaching
    /// and separating pairs alike).
    #[serde(default)]
    pub kinematic_viscosity: Option<Real>,
    /// The mu(I) rheology, in place of (or beside) the artificial viscosity.
    #[serde(default)]
    pub mu_i: Option<MuIParams>,
    /// A velocity-weakening internal friction: at each particle `tan phi =
    /// (1 - r_u) mu(|v|)` by this law (`friction_law::FrictionLaw`, r_u its
    /// pore pressure ratio: the cone of the effective pressure `(1 - r_u) p`
    /// of a cohesionless material), the particle's speed standing for the
    /// sliding speed; `friction_angle` then sets only the initial stress's
    /// K0.
    #[serde(default)]
    pub friction_law: Option<FrictionLaw>,
}

/// The derived constants of one material, ready for the hot loop.
#[derive(Clone, Copy, Debug)]
pub struct DruckerPrager {
    pub density: Real,
    /// Bulk modulus `K = E / (3(1 - 2 nu))`.
    pub bulk: Real,
    /// Shear modulus `G = E / (2(1 + nu))`.
    pub shear: Real,
    pub alpha_phi: Real,
    pub alpha_psi: Real,
    pub k_c: Real,
    /// P-wave speed `c_s = sqrt((4G/3 + K)/rho)`, the speed of Eq. 17 and of the CFL limit.
    pub sound_speed: Real,
    /// alpha of Eq. 17 (0 with a constant viscosity).
    pub viscosity_alpha: Real,
    /// The constant kinematic viscosity nu, m^2/s (0 with alpha).
    pub kinematic_viscosity: Real,
    pub mu_i: Option<MuI>,
    /// With a velocity-weakening friction: the law, and what refits the
    /// cone (the fit, the cohesion and the dilatancy angle).
    pub friction_law: Option<(FrictionLaw, DpFit, Real, Real)>,
}

impl DruckerPrager {
    pub fn new(p: &MaterialParams, fit: DpFit) -> Self {
        let bulk = p.youngs_modulus / (3.0 * (1.0 - 2.0 * p.poisson_ratio));
        let shear = p.youngs_modulus / (2.0 * (1.0 + p.poisson_ratio));
        let psi = p.dilatancy_angle;
        let (alpha_phi, k_c) = fit.constants(p.friction_angle, psi, p.cohesion);
        let (alpha_psi, _) = fit.constants(psi, psi, 0.0);
        Self {
            density: p.density,
            bulk,
            shear,
            alpha_phi,
            alpha_psi,
            k_c,
            sound_speed: ((4.0 * shear / 3.0 + bulk) / p.density).sqrt(),
            viscosity_alpha: p.viscosity_alpha.unwrap_or(0.0),
            kinematic_viscosity: p.kinematic_viscosity.unwrap_or(0.0),
            mu_i: p.mu_i.as_ref().map(|m| MuI::new(m, alpha_phi)),
            friction_law: p
                .friction_law
                .map(|law| (law, fit, p.cohesion, p.dilatancy_angle)),
        }
    }

    /// The material of a particle moving at `speed`: itself, or with a
    /// velocity-weakening friction the cone of `phi = atan mu(speed)`.
    #[inline]
    pub fn at_speed(&self, speed: Real) -> Cow<'_, DruckerPrager> {
        match self.friction_law {
            None => Cow::Borrowed(self),
            Some((law, fit, cohesion, psi)) => {
                let phi = law.effective_mu(speed).atan().to_degrees();
                let (alpha_phi, k_c) = fit.constants(phi, psi, cohesion);
                Cow::Owned(DruckerPrager {
                    alpha_phi,
                    k_c,
                    ..*self
                })
            }
        }
    }

    /// Yield function `f = sqrt(J2) + alpha_phi I1 - k_c`.
    pub fn yield_function(&self, sigma: &Tensor3) -> Real {
        let (i1, _, sqrt_j2) = invariants(sigma);
        sqrt_j2 + self.alpha_phi * i1 - self.k_c
    }

    /// Stress rate and plastic multiplier rate for velocity gradient `l`
    /// (`l[a][b] = dv_a/dx_b`, embedded in 3x3):
    ///
    /// `dsigma/dt = omega sigma - sigma omega + 2G e + K tr(eps) I
    ///              - lambda_dot (3 alpha_psi K I + G/sqrt(J2) s)`,
    /// with `eps = (l + l^T)/2`, `omega = (l - l^T)/2`, `e` the deviator of eps
    /// (the Jaumann terms `sigma^{ag} w^{bg} + sigma^{gb} w^{ag}` of Eq. 11 in
    /// matrix form), and, on the yield surface and loading,
    /// `lambda_dot = (3 alpha_phi K tr(eps) + G/sqrt(J2) s:eps) / (27 alpha_phi K alpha_psi + G)`
    /// (Eq. 10), zero otherwise.
    pub fn stress_rate(&self, sigma: &Tensor3, l: &Tensor3) -> (Tensor3, Real) {
        let eps = (l + l.transpose()) * 0.5;
        let omega = (l - l.transpose()) * 0.5;
        let tr = eps.trace();
        let e = eps - Tensor3::identity() * (tr / 3.0);
        let mut rate = omega * sigma - sigma * omega
            + e * (2.0 * self.shear)
            + Tensor3::identity() * (self.bulk * tr);
        let (i1, s, sqrt_j2) = invariants(sigma);
        let f = sqrt_j2 + self.alpha_phi * i1 - self.k_c;
        let scale = self.alpha_phi * i1.abs() + self.k_c;
        let mut lambda_dot = 0.0;
        if sqrt_j2 > 0.0 && f >= -1e-8 * scale {
            let g_over = self.shear / sqrt_j2;
            let num = 3.0 * self.alpha_phi * self.bulk * tr + g_over * s.dot(&eps);
            let den = 27.0 * self.alpha_phi * self.bulk * self.alpha_psi + self.shear;
            lambda_dot = (num / den).max(0.0);
            rate -= (Tensor3::identity() * (3.0 * self.alpha_psi * self.bulk) + s * g_over)
                * lambda_dot;
        }
        (rate, lambda_dot)
    }

    /// Returns the stress to the admissible region after an update (Bui et al. 2008):
    /// tension cracking (beyond the apex, `-alpha I1 + k_c < 0`: shift the normal
    /// stresses so that `I1 = k_c/alpha`), then the return to the yield surface
    /// (`-alpha I1 + k_c < sqrt(J2)`: scale `s` by `(-alpha I1 + k_c)/sqrt(J2)`).
    pub fn admissible(&self, sigma: &Tensor3) -> Tensor3 {
        let mut sigma = *sigma;
        let i1 = sigma.trace();
        if self.alpha_phi > 0.0 && -self.alpha_phi * i1 + self.k_c < 0.0 {
            let target = self.k_c / self.alpha_phi;
            sigma -= Tensor3::identity() * ((i1 - target) / 3.0);
        }
        let (i1, s, sqrt_j2) = invariants(&sigma);
        let limit = -self.alpha_phi * i1 + self.k_c;
        if sqrt_j2 > limit {
            let r = if sqrt_j2 > 0.0 { limit / sqrt_j2 } else { 0.0 };
            sigma = s * r + Tensor3::identity() * (i1 / 3.0);
        }
        sigma
    }
}

/// `(I1, s, sqrt(J2))` of a stress tensor.
pub fn invariants(sigma: &Tensor3) -> (Real, Tensor3, Real) {
    let i1 = sigma.trace();
    let s = sigma - Tensor3::identity() * (i1 / 3.0);
    let j2 = 0.5 * s.dot(&s);
    (i1, s, j2.max(0.0).sqrt())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The Bui et al. (2008) case's material (the paper's Table 1).
    pub(crate) fn sand_params() -> MaterialParams {
        MaterialParams {
            density: 2080.0,
            youngs_modulus: 0.7e6,
            poisson_ratio: 0.3,
            friction_angle: 19.8,
            cohesion: 0.0,
            dilatancy_angle: 0.0,
            viscosity_alpha: Some(0.1),
            kinematic_viscosity: None,
            mu_i: None,
            friction_law: None,
        }
    }

    fn sand() -> DruckerPrager {
        DruckerPrager::new(&sand_params(), DpFit::PlaneStrain)
    }

    #[test]
    fn fits_match_their_formulas() {
        let (a, k) = DpFit::PlaneStrain.constants(30.0, 0.0, 1000.0);
        let t = 30f64.to_radians().tan();
        assert!((a - t / (9.0 + 12.0 * t * t).sqrt()).abs() < 1e-15);
        assert!((k - 3000.0 / (9.0 + 12.0 * t * t).sqrt()).abs() < 1e-12);
        let (a, k) = DpFit::CompressionCone.constants(30.0, 0.0, 1000.0);
        assert!((a - 2.0 * 0.5 / (3f64.sqrt() * 2.5)).abs() < 1e-15);
        assert!((k - 6000.0 * 30f64.to_radians().cos() / (3f64.sqrt() * 2.5)).abs() < 1e-10);
        let m = sand();
        assert!((m.sound_speed - ((4.0 * m.shear / 3.0 + m.bulk) / 2080.0).sqrt()).abs() < 1e-12);
    }

    /// The non-associated plane-strain fit: the paper's at psi = phi,
    /// `sin phi / 3` and `c cos phi` at psi = 0, and in between a cone
    /// through the Mohr-Coulomb failure state of plane-strain flow
    /// (`s_zz = -2 alpha_psi sqrt(J2)`, `sqrt(J2) = tau/sqrt(1 - 3 alpha_psi^2)`).
    #[test]
    fn the_non_associated_plane_strain_fit_meets_mohr_coulomb() {
        let fit = DpFit::PlaneStrainNonAssociated;
        for phi in [19.8, 30.0, 41.0] {
            let (a, k) = fit.constants(phi, phi, 1000.0);
            let (a0, k0) = DpFit::PlaneStrain.constants(phi, phi, 1000.0);
            assert!(
                (a - a0).abs() < 1e-15 && (k - k0).abs() < 1e-10,
                "phi {phi}"
            );
            let (a, k) = fit.constants(phi, 0.0, 1000.0);
            let r = Real::to_radians(phi);
            assert!((a - r.sin() / 3.0).abs() < 1e-15 && (k - 1000.0 * r.cos()).abs() < 1e-10);
            for psi in [0.0, 5.0, 0.5 * phi, phi] {
                let (a, k) = fit.constants(phi, psi, 1000.0);
                let (a_psi, _) = fit.constants(psi, psi, 0.0);
                // Mohr-Coulomb failure at in-plane mean stress sigma_m = -5 kPa.
                let sigma_m = -5000.0;
                let tau = -sigma_m * r.sin() + 1000.0 * r.cos();
                let sqrt_j2 = tau / (1.0 - 3.0 * a_psi * a_psi).sqrt();
                let i1 = 3.0 * sigma_m - 3.0 * a_psi * sqrt_j2;
                let f = sqrt_j2 + a * i1 - k;
                assert!(f.abs() < 1e-9 * tau, "phi {phi}, psi {psi}: f = {f}");
            }
        }
    }

    /// Steady plane-strain simple shear of a non-dilatant, cohesionless
    /// material: the in-plane Mohr circle ends on the Mohr-Coulomb line,
    /// `tau/(-sigma_m) = sin phi` (to round-off) with the non-associated fit; with the
    /// paper's fit it ends at `3 alpha = 0.332`, 1.9 % weaker, at 19.8 deg.
    #[test]
    fn steady_plane_strain_shear_reaches_mohr_coulomb_with_the_flow_rules_fit() {
        let ratio = |fit: DpFit| {
            let m = DruckerPrager::new(
                &MaterialParams {
                    cohesion: 0.0,
                    dilatancy_angle: 0.0,
                    ..sand_params()
                },
                fit,
            );
            let mut sigma = Tensor3::identity() * -1000.0;
            let mut l = Tensor3::zeros();
            l[(0, 1)] = 1.0;
            let dt = 1e-6;
            for _ in 0..20_000 {
                let (rate, _) = m.stress_rate(&sigma, &l);
                sigma = m.admissible(&(sigma + rate * dt));
            }
            let sigma_m = 0.5 * (sigma[(0, 0)] + sigma[(1, 1)]);
            let tau =
                (0.25 * (sigma[(0, 0)] - sigma[(1, 1)]).powi(2) + sigma[(0, 1)].powi(2)).sqrt();
            tau / -sigma_m
        };
        let sin_phi = Real::to_radians(19.8).sin();
        let flow = ratio(DpFit::PlaneStrainNonAssociated);
        assert!(
            (flow / sin_phi - 1.0).abs() < 1e-6,
            "{flow} against {sin_phi}"
        );
        let paper = ratio(DpFit::PlaneStrain);
        assert!(
            (paper / sin_phi - 1.0) < -0.015,
            "{paper} against {sin_phi}"
        );
    }

    #[test]
    fn return_mapping_lands_on_the_yield_surface() {
        let m = sand();
        let sigma = Tensor3::new(-100.0, 40.0, 0.0, 40.0, -300.0, 10.0, 0.0, 10.0, -50.0);
        assert!(
            m.yield_function(&sigma) > 0.0,
            "test stress must start outside"
        );
        let back = m.admissible(&sigma);
        assert!(m.yield_function(&back).abs() < 1e-10 * 450.0);
        // The mean stress is kept; only the deviator is scaled.
        assert!((back.trace() - sigma.trace()).abs() < 1e-10);
        let (_, s0, _) = invariants(&sigma);
        let (_, s1, _) = invariants(&back);
        let ratio = s1[(0, 1)] / s0[(0, 1)];
        assert!((s1 - s0 * ratio).norm() < 1e-10 * s0.norm());
        // An admissible stress is left alone.
        let inside = Tensor3::from_diagonal(&nalgebra::Vector3::new(-100.0, -110.0, -105.0));
        assert_eq!(m.admissible(&inside), inside);
    }

    #[test]
    fn tension_is_cut_at_the_apex() {
        let m = sand();
        let sigma = Tensor3::new(50.0, 5.0, 0.0, 5.0, 20.0, 0.0, 0.0, 0.0, 10.0);
        let back = m.admissible(&sigma);
        // c = 0: the apex is the origin, I1 = 0 and no deviator left.
        assert!(back.trace().abs() < 1e-12);
        assert!(back.norm() < 1e-12);
        let mut cohesive = m;
        cohesive.k_c = 30.0;
        // Beyond the apex at I1 = k_c/alpha = 271 Pa: cut back to it.
        let sigma = Tensor3::new(500.0, 5.0, 0.0, 5.0, 400.0, 0.0, 0.0, 0.0, 300.0);
        let back = cohesive.admissible(&sigma);
        assert!((back.trace() - 30.0 / m.alpha_phi).abs() < 1e-9 * back.trace());
        assert!(cohesive.yield_function(&back) <= 1e-9);
    }

    #[test]
    fn plastic_flow_keeps_the_stress_on_the_surface() {
        // Shearing a stress state on the yield surface: the consistency condition
        // df/dt = 0 must hold for the rate with lambda_dot (to first order).
        let m = sand();
        let sigma = m.admissible(&Tensor3::new(
            -200.0, 80.0, 0.0, 80.0, -300.0, 0.0, 0.0, 0.0, -250.0,
        ));
        let mut l = Tensor3::zeros();
        l[(0, 1)] = 0.02;
        l[(0, 0)] = -0.003;
        let (rate, lambda_dot) = m.stress_rate(&sigma, &l);
        assert!(lambda_dot > 0.0);
        // df/dt along a rate, by central differences (second-order accurate).
        let dfdt = |r: &Tensor3| {
            let dt = 1e-5;
            (m.yield_function(&(sigma + r * dt)) - m.yield_function(&(sigma - r * dt))) / (2.0 * dt)
        };
        let (_, s, sj) = invariants(&sigma);
        let elastic = rate
            + (Tensor3::identity() * (3.0 * m.alpha_psi * m.bulk) + s * (m.shear / sj))
                * lambda_dot;
        let (plastic_rate, elastic_rate) = (dfdt(&rate), dfdt(&elastic));
        assert!(elastic_rate > 0.0, "the trial must leave the surface");
        assert!(
            plastic_rate.abs() < 1e-6 * elastic_rate,
            "df/dt {plastic_rate} with plastic flow vs {elastic_rate} elastic"
        );
    }

    #[test]
    fn jaumann_rate_is_objective_under_rigid_rotation() {
        // A rigid spin (l antisymmetric) must rotate the stress without changing it
        // in the co-rotating frame: sigma(t) = Q(t) sigma0 Q(t)^T.
        let m = sand();
        let sigma0 = Tensor3::new(-300.0, 20.0, 5.0, 20.0, -200.0, -8.0, 5.0, -8.0, -250.0);
        let w = 3.0; // rad/s about the axis normal to the first two axes
        let mut l = Tensor3::zeros();
        l[(0, 1)] = -w;
        l[(1, 0)] = w;
        let steps = 2000;
        let t_end = 0.5;
        let dt = t_end / steps as Real;
        let mut sigma = sigma0;
        for _ in 0..steps {
            // Classical RK4 on dsigma/dt = rate(sigma).
            let f = |s: &Tensor3| m.stress_rate(s, &l).0;
            let k1 = f(&sigma);
            let k2 = f(&(sigma + k1 * (dt / 2.0)));
            let k3 = f(&(sigma + k2 * (dt / 2.0)));
            let k4 = f(&(sigma + k3 * dt));
            sigma += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        let q = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), w * t_end);
        let expected = q.matrix() * sigma0 * q.matrix().transpose();
        assert!(
            (sigma - expected).norm() < 1e-9 * sigma0.norm(),
            "{sigma} vs {expected}"
        );
        assert!(m.stress_rate(&sigma0, &l).1 == 0.0);
    }
}
