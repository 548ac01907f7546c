//! The friction laws: a friction coefficient as a function of the sliding
//! speed (Coulomb, Lucas 2014, Wang 2017, Voellmy), each with a pore
//! pressure ratio (docs/PHYSICS.md section 6). The basal friction of walls
//! and terrain applies them (`boundary::friction`), and a material with a
//! velocity-weakening internal friction takes one (`material`).

use crate::space::{Real, Vector};
use serde::{Deserialize, Serialize};
/// The basal law: a friction coefficient as a function of the sliding speed
/// and, for Voellmy, a turbulent and a minimum shear stress; every law takes
/// a pore pressure ratio `r_u` that scales its Coulomb part, `tau = (1 - r_u)
/// mu(U) sigma_n + ...` (the frictional rheology of DAN3D, Hungr 1995,
/// Can. Geotech. J. 32: the pore pressure `r_u sigma_n` taken off the
/// effective normal stress).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, strum::EnumIter)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum FrictionLaw {
    /// Constant Coulomb friction `mu`.
    Coulomb {
        mu: Real,
        #[serde(default, skip_serializing_if = "is_zero")]
        pore_pressure_ratio: Real,
    },
    /// Lucas, Mangeney & Ampuero (2014), Nat. Commun. 5:3417, Eq. 2:
    /// `mu(U) = (mu_0 - mu_w)/(1 + |U|/U_w) + mu_w`; the defaults are their
    /// constants (mu_0 0.74, mu_w 0.11, U_w 4 m/s).
    Lucas2014 {
        #[serde(default = "lucas_mu_0")]
        mu_0: Real,
        #[serde(default = "lucas_mu_w")]
        mu_w: Real,
        #[serde(default = "lucas_u_w")]
        u_w: Real,
        #[serde(default, skip_serializing_if = "is_zero")]
        pore_pressure_ratio: Real,
    },
    /// Wang et al. (2017): `mu(U) = 0.13 + 0.6 exp(-4.72 |U|)` for
    /// `|U| > 0.15 m/s`; below that speed the value at 0.15 m/s (0.4255),
    /// since the law is not stated there.
    Wang2017 {
        #[serde(default, skip_serializing_if = "is_zero")]
        pore_pressure_ratio: Real,
    },
    /// Voellmy (1955): `tau = mu sigma_n + rho g |U|^2 / xi`, xi the
    /// turbulence coefficient (m/s^2), plus a minimum shear stress `tau_0`
    /// (Pa) where given (`min_shear`, AvaFrame's VoellmyMinShear; 0 by
    /// default): the law RAMMS, DAN3D and AvaFrame calibrate.
    Voellmy {
        mu: Real,
        xi: Real,
        #[serde(default, skip_serializing_if = "is_zero")]
        min_shear: Real,
        #[serde(default, skip_serializing_if = "is_zero")]
        pore_pressure_ratio: Real,
    },
}

fn is_zero(x: &Real) -> bool {
    *x == 0.0
}

/// The acceleration of gravity in the turbulent stress `rho g U^2 / xi`,
/// m/s^2 (the law's own constant, as in RAMMS and AvaFrame, whatever the
/// case's gravity vector).
const VOELLMY_G: Real = 9.81;

fn lucas_mu_0() -> Real {
    0.74
}
fn lucas_mu_w() -> Real {
    0.11
}
fn lucas_u_w() -> Real {
    4.0
}

impl FrictionLaw {
    /// One law of each kind, with values to test it at, for the tests that
    /// must cover every law, the two devices' parity among them
    /// (`tests/gpu.rs`). Every kind comes from `FrictionLaw::iter` and gets
    /// its values by an exhaustive match: a new kind is in the list by
    /// itself and does not compile until it has values here (nor on the
    /// device until it has a code, `gpu::codes::law_code`).
    pub fn one_of_each() -> Vec<FrictionLaw> {
        use strum::IntoEnumIterator;
        FrictionLaw::iter()
            .map(|kind| match kind {
                FrictionLaw::Coulomb { .. } => FrictionLaw::coulomb(0.36),
                FrictionLaw::Lucas2014 { .. } => FrictionLaw::Lucas2014 {
                    mu_0: lucas_mu_0(),
                    mu_w: lucas_mu_w(),
                    u_w: lucas_u_w(),
                    pore_pressure_ratio: 0.0,
                },
                FrictionLaw::Wang2017 { .. } => FrictionLaw::Wang2017 {
                    pore_pressure_ratio: 0.2,
                },
                FrictionLaw::Voellmy { .. } => FrictionLaw::Voellmy {
                    mu: 0.3,
                    xi: 500.0,
                    min_shear: 50.0,
                    pore_pressure_ratio: 0.0,
                },
            })
            .collect()
    }

    /// Coulomb friction `mu`, dry.
    pub fn coulomb(mu: Real) -> Self {
        FrictionLaw::Coulomb {
            mu,
            pore_pressure_ratio: 0.0,
        }
    }

    /// The friction coefficient at sliding speed `u`, m/s (the Coulomb
    /// part, before the pore pressure).
    pub fn mu(&self, u: Real) -> Real {
        match *self {
            FrictionLaw::Coulomb { mu, .. } | FrictionLaw::Voellmy { mu, .. } => mu,
            FrictionLaw::Lucas2014 {
                mu_0, mu_w, u_w, ..
            } => (mu_0 - mu_w) / (1.0 + u / u_w) + mu_w,
            FrictionLaw::Wang2017 { .. } => 0.13 + 0.6 * (-4.72 * u.max(0.15)).exp(),
        }
    }

    /// The pore pressure ratio `r_u`.
    pub fn pore_pressure_ratio(&self) -> Real {
        let mut law = *self;
        *law.pore_pressure_ratio_mut()
    }

    /// The law with the pore pressure ratio `r`.
    pub fn with_pore_pressure_ratio(&self, r: Real) -> FrictionLaw {
        let mut law = *self;
        *law.pore_pressure_ratio_mut() = r;
        law
    }

    /// The law's pore pressure ratio, to set (every law has one).
    fn pore_pressure_ratio_mut(&mut self) -> &mut Real {
        match self {
            FrictionLaw::Coulomb {
                pore_pressure_ratio,
                ..
            }
            | FrictionLaw::Lucas2014 {
                pore_pressure_ratio,
                ..
            }
            | FrictionLaw::Wang2017 {
                pore_pressure_ratio,
            }
            | FrictionLaw::Voellmy {
                pore_pressure_ratio,
                ..
            } => pore_pressure_ratio,
        }
    }

    /// The coefficient on the total normal stress, `(1 - r_u) mu(u)`.
    pub fn effective_mu(&self, u: Real) -> Real {
        (1.0 - self.pore_pressure_ratio()) * self.mu(u)
    }

    /// Whether the law has shear stresses besides the Coulomb part (the
    /// contact's basal area is wanted).
    pub fn has_stresses(&self) -> bool {
        matches!(self, FrictionLaw::Voellmy { .. })
    }

    /// The Voellmy law's turbulent stress over the density at sliding speed
    /// `u`, `g u^2 / xi`, and its minimum shear stress `tau_0`, Pa; zero for
    /// the other laws.
    fn stresses(&self, u: Real) -> (Real, Real) {
        match *self {
            FrictionLaw::Voellmy { xi, min_shear, .. } => (VOELLMY_G * u * u / xi, min_shear),
            _ => (0.0, 0.0),
        }
    }

    /// Every parameter, by its key.
    pub fn parameters(&self) -> Vec<(&'static str, Real)> {
        let mut p = match *self {
            FrictionLaw::Coulomb { mu, .. } => vec![("mu", mu)],
            FrictionLaw::Lucas2014 {
                mu_0, mu_w, u_w, ..
            } => {
                vec![("mu_0", mu_0), ("mu_w", mu_w), ("u_w", u_w)]
            }
            FrictionLaw::Wang2017 { .. } => vec![],
            FrictionLaw::Voellmy {
                mu, xi, min_shear, ..
            } => vec![("mu", mu), ("xi", xi), ("min_shear", min_shear)],
        };
        p.push(("pore_pressure_ratio", self.pore_pressure_ratio()));
        p
    }

    /// The law with the parameter `name` (a key of `parameters`) set to
    /// `value`; None where the law has no such parameter.
    pub fn with_parameter(&self, name: &str, value: Real) -> Option<FrictionLaw> {
        let mut law = *self;
        let slot = match (&mut law, name) {
            (law, "pore_pressure_ratio") => law.pore_pressure_ratio_mut(),
            (FrictionLaw::Coulomb { mu, .. } | FrictionLaw::Voellmy { mu, .. }, "mu") => mu,
            (FrictionLaw::Voellmy { xi, .. }, "xi") => xi,
            (FrictionLaw::Voellmy { min_shear, .. }, "min_shear") => min_shear,
            (FrictionLaw::Lucas2014 { mu_0, .. }, "mu_0") => mu_0,
            (FrictionLaw::Lucas2014 { mu_w, .. }, "mu_w") => mu_w,
            (FrictionLaw::Lucas2014 { u_w, .. }, "u_w") => u_w,
            _ => return None,
        };
        *slot = value;
        Some(law)
    }

    /// The velocity after friction over `dt` from a wall pushing with `push`
    /// (`N n`, an acceleration along the wall's outward normal; zero: no
    /// contact) on a particle of density `rho` whose share of the bed is
    /// `basal` (its basal area per volume, 1/m: `Contact::basal`). The
    /// stresses on the bed become accelerations through that share, `tau
    /// basal / rho`; the Coulomb part acts on the load, `mu N`. The
    /// rate-independent part (Coulomb, the minimum shear) stops the sliding
    /// but never reverses it; the turbulent part, `g U^2 basal / xi`, is
    /// taken implicitly in the sliding speed, `U' = U_c / (1 + dt g U_c
    /// basal / xi)`, so that it slows the particle for any dt and never
    /// reverses it (as AvaFrame's com1DFA does).
    pub fn slide<const D: usize>(
        &self,
        v: Vector<D>,
        push: &Vector<D>,
        (basal, rho): (Real, Real),
        dt: Real,
    ) -> Vector<D> {
        let n_push = push.norm();
        if n_push == 0.0 {
            return v;
        }
        let n = push / n_push;
        let vt = v - n * n.dot(&v);
        let u = vt.norm();
        if u == 0.0 {
            return v;
        }
        let (turbulent, min_shear) = self.stresses(u);
        let mut stop = self.effective_mu(u) * n_push;
        if min_shear > 0.0 {
            stop += min_shear * basal / rho;
        }
        let mut keep = (1.0 - stop * dt / u).max(0.0);
        if turbulent > 0.0 {
            // The drag g U / xi per unit speed, at the speed Coulomb leaves.
            keep /= 1.0 + dt * turbulent / u * keep * basal;
        }
        v - vt * (1.0 - keep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_take_their_published_values() {
        let lucas = FrictionLaw::Lucas2014 {
            mu_0: lucas_mu_0(),
            mu_w: lucas_mu_w(),
            u_w: lucas_u_w(),
            pore_pressure_ratio: 0.0,
        };
        assert_eq!(lucas.mu(0.0), 0.74);
        // At U = U_w halfway between mu_0 and mu_w.
        assert!((lucas.mu(4.0) - 0.425).abs() < 1e-12);
        assert!((lucas.mu(1e9) - 0.11).abs() < 1e-6);
        let wang = FrictionLaw::Wang2017 {
            pore_pressure_ratio: 0.0,
        };
        assert!((wang.mu(1.0) - (0.13 + 0.6 * (-4.72 as Real).exp())).abs() < 1e-15);
        assert_eq!(wang.mu(0.0), wang.mu(0.15));
        assert!((wang.mu(0.15) - 0.4255).abs() < 1e-4);
    }

    /// Voellmy: the Coulomb part and the minimum shear come off the
    /// sliding speed, the turbulent part implicitly, `U' = U_c / (1 + dt g
    /// U_c basal / xi)`; it never reverses the sliding however long the step.
    #[test]
    fn voellmy_takes_its_three_parts_and_never_reverses() {
        let law = FrictionLaw::Voellmy {
            mu: 0.2,
            xi: 500.0,
            min_shear: 100.0,
            pore_pressure_ratio: 0.5,
        };
        let push = Vector::<2>::new(0.0, 10.0);
        let (basal, rho, dt) = (40.0, 2000.0, 1e-3);
        let v = Vector::<2>::new(5.0, -0.5);
        // Coulomb 0.5 * 0.2 * 10 = 1 m/s^2, minimum shear 100 * 40 / 2000 = 2 m/s^2.
        let u_c = 5.0 - 3.0 * dt;
        let expected = u_c / (1.0 + dt * 9.81 * u_c * basal / 500.0);
        let after = law.slide(v, &push, (basal, rho), dt);
        assert!((after[0] - expected).abs() < 1e-12, "{after:?}");
        assert_eq!(after[1], -0.5);
        let stopped = law.slide(v, &push, (basal, rho), 100.0);
        assert_eq!(stopped, Vector::<2>::new(0.0, -0.5));
        // A turbulent drag alone slows but never stops or reverses.
        let fluid = FrictionLaw::Voellmy {
            mu: 0.0,
            xi: 500.0,
            min_shear: 0.0,
            pore_pressure_ratio: 0.0,
        };
        let slowed = fluid.slide(v, &push, (basal, rho), 100.0);
        assert!((slowed[0] - 5.0 / (1.0 + 100.0 * 9.81 * 5.0 * basal / 500.0)).abs() < 1e-12);
    }

    /// Every parameter a law lists can be set by its name, and no other.
    #[test]
    fn parameters_are_set_by_name() {
        let laws = [
            FrictionLaw::coulomb(0.3),
            FrictionLaw::Lucas2014 {
                mu_0: 0.7,
                mu_w: 0.1,
                u_w: 4.0,
                pore_pressure_ratio: 0.0,
            },
            FrictionLaw::Wang2017 {
                pore_pressure_ratio: 0.0,
            },
            FrictionLaw::Voellmy {
                mu: 0.2,
                xi: 500.0,
                min_shear: 0.0,
                pore_pressure_ratio: 0.0,
            },
        ];
        for law in laws {
            for (name, _) in law.parameters() {
                let set = law.with_parameter(name, 0.125).unwrap();
                let value = set
                    .parameters()
                    .into_iter()
                    .find(|p| p.0 == name)
                    .unwrap()
                    .1;
                assert_eq!(value, 0.125, "{law:?} {name}");
            }
            assert!(law.with_parameter("nonsense", 1.0).is_none());
        }
        assert!(laws[0].with_parameter("xi", 1.0).is_none());
    }

    #[test]
    fn friction_slows_the_tangential_velocity_only_and_never_reverses_it() {
        let law = FrictionLaw::coulomb(0.5);
        let push = Vector::<3>::new(0.0, 0.0, 10.0);
        let v = Vector::<3>::new(3.0, 4.0, -1.0);
        // mu N dt = 0.5 * 10 * 0.1 = 0.5 m/s off the 5 m/s tangential speed.
        let after = law.slide(v, &push, (0.0, 1.0), 0.1);
        assert!((after - Vector::<3>::new(2.7, 3.6, -1.0)).norm() < 1e-12);
        // A long step stops the sliding exactly.
        let stopped = law.slide(v, &push, (0.0, 1.0), 10.0);
        assert!((stopped - Vector::<3>::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        // No contact, no friction.
        assert_eq!(law.slide(v, &Vector::<3>::zeros(), (1.0, 1.0), 1.0), v);
    }
}
