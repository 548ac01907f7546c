//! Basal friction on walls and terrain (docs/PHYSICS.md section 6).
//!
//! A wall particle with the `friction` condition shows the soil the
//! free-slip mirror image (`images`: no tangential traction from the pair
//! sums), and the soil particle records the push of those walls along their
//! mean normal, `P n` (an acceleration: the normal contact force per unit
//! mass, the wall part of the momentum sum projected on the normal, kept
//! where it pushes away from the wall). Friction acts on a normal load `N`
//! that follows that push over the load time T (`boundary.load_time`),
//! `dN/dt = (P - N)/T`, a state of the particle (`State::load`), rather
//! than on the push itself: the push carries the particle's own stress, and
//! with it the stress waves of the contact layer, which friction acting at
//! once turns into tangential forces that grow those waves (the sliding
//! slab that stalled; docs/PHYSICS.md section 6). The integrator applies
//! Coulomb friction on `N` to the velocity it has just updated, as an
//! impulse that can stop the sliding but never reverse it:
//!
//! ```text
//! v_t <- v_t max(0, 1 - mu(|v_t|) N dt / |v_t|)
//! ```
//!
//! (v_t the velocity along the wall, dt the sub-step), in contact only (a
//! friction wall in the particle's support). A particle held by a
//! tangential force below `mu N` thus sticks; above it, it slides with
//! acceleration `a_t - mu N`. The friction coefficient follows the local
//! sliding speed `U = |v_t|` by one of the laws below.

use crate::space::{Real, Vector};
use serde::{Deserialize, Serialize};

/// Friction coefficient as a function of the sliding speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum FrictionLaw {
    /// Constant Coulomb friction `mu`.
    Coulomb { mu: Real },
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
    },
    /// Wang et al. (2017): `mu(U) = 0.13 + 0.6 exp(-4.72 |U|)` for
    /// `|U| > 0.15 m/s`; below that speed the value at 0.15 m/s (0.4255),
    /// since the law is not stated there.
    Wang2017,
}

fn lucas_mu_0() -> Real {
    0.74
}
fn lucas_mu_w() -> Real {
    0.11
}
fn lucas_u_w() -> Real {
    4.0
}

/// The push `N n` of the friction walls on a soil particle: `walls_part`,
/// the walls' part of its acceleration, projected on `n`, the direction of
/// `normal_sum` (the sum of the normals of the friction walls in its
/// support), kept where it pushes away from the walls; zero out of contact.
#[inline(always)]
pub(crate) fn push<const D: usize>(normal_sum: &Vector<D>, walls_part: &Vector<D>) -> Vector<D> {
    let norm = normal_sum.norm();
    if norm == 0.0 {
        return Vector::<D>::zeros();
    }
    let n = normal_sum / norm;
    n * walls_part.dot(&n).max(0.0)
}

/// The normal load `N` after a (sub-)step from `load` toward the push `push`
/// just evaluated (`|N n|`, zero out of contact), `keep = exp(-dt/T)` for
/// the load time T: the exact solution over the step of `dN/dt = (push -
/// N)/T` with the push held (it never overshoots, whatever dt/T).
#[inline(always)]
pub(crate) fn relax_load(load: Real, push: Real, keep: Real) -> Real {
    push + (load - push) * keep
}

/// The push of a friction wall with the magnitude of the relaxed normal
/// load: `N n`, n the direction of the evaluated `push` (zero: no contact).
#[inline(always)]
pub(crate) fn loaded<const D: usize>(push: &Vector<D>, load: Real) -> Vector<D> {
    let norm = push.norm();
    if norm == 0.0 {
        return *push;
    }
    push * (load / norm)
}

impl FrictionLaw {
    /// The friction coefficient at sliding speed `u`, m/s.
    pub fn mu(&self, u: Real) -> Real {
        match *self {
            FrictionLaw::Coulomb { mu } => mu,
            FrictionLaw::Lucas2014 { mu_0, mu_w, u_w } => (mu_0 - mu_w) / (1.0 + u / u_w) + mu_w,
            FrictionLaw::Wang2017 => 0.13 + 0.6 * (-4.72 * u.max(0.15)).exp(),
        }
    }

    /// Every parameter, by its key.
    pub fn parameters(&self) -> Vec<(&'static str, Real)> {
        match *self {
            FrictionLaw::Coulomb { mu } => vec![("mu", mu)],
            FrictionLaw::Lucas2014 { mu_0, mu_w, u_w } => {
                vec![("mu_0", mu_0), ("mu_w", mu_w), ("u_w", u_w)]
            }
            FrictionLaw::Wang2017 => vec![],
        }
    }

    /// The velocity after friction over `dt` from a wall pushing with `push`
    /// (`N n`, an acceleration along the wall's outward normal; zero: no
    /// contact).
    pub fn slide<const D: usize>(&self, v: Vector<D>, push: &Vector<D>, dt: Real) -> Vector<D> {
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
        let keep = (1.0 - self.mu(u) * n_push * dt / u).max(0.0);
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
        };
        assert_eq!(lucas.mu(0.0), 0.74);
        // At U = U_w halfway between mu_0 and mu_w.
        assert!((lucas.mu(4.0) - 0.425).abs() < 1e-12);
        assert!((lucas.mu(1e9) - 0.11).abs() < 1e-6);
        let wang = FrictionLaw::Wang2017;
        assert!((wang.mu(1.0) - (0.13 + 0.6 * (-4.72 as Real).exp())).abs() < 1e-15);
        assert_eq!(wang.mu(0.0), wang.mu(0.15));
        assert!((wang.mu(0.15) - 0.4255).abs() < 1e-4);
    }

    #[test]
    fn friction_slows_the_tangential_velocity_only_and_never_reverses_it() {
        let law = FrictionLaw::Coulomb { mu: 0.5 };
        let push = Vector::<3>::new(0.0, 0.0, 10.0);
        let v = Vector::<3>::new(3.0, 4.0, -1.0);
        // mu N dt = 0.5 * 10 * 0.1 = 0.5 m/s off the 5 m/s tangential speed.
        let after = law.slide(v, &push, 0.1);
        assert!((after - Vector::<3>::new(2.7, 3.6, -1.0)).norm() < 1e-12);
        // A long step stops the sliding exactly.
        let stopped = law.slide(v, &push, 10.0);
        assert!((stopped - Vector::<3>::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        // No contact, no friction.
        assert_eq!(law.slide(v, &Vector::<3>::zeros(), 1.0), v);
    }
}
