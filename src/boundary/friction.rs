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

use crate::kernel::Kernel;
use crate::particles::Load;
use crate::space::{Real, Vector, indices};
use serde::{Deserialize, Serialize};

/// The basal law: a friction coefficient as a function of the sliding speed
/// and, for Voellmy, a turbulent and a minimum shear stress; every law takes
/// a pore pressure ratio `r_u` that scales its Coulomb part, `tau = (1 - r_u)
/// mu(U) sigma_n + ...` (the frictional rheology of DAN3D, Hungr 1995,
/// Can. Geotech. J. 32: the pore pressure `r_u sigma_n` taken off the
/// effective normal stress).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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

/// What the friction walls do to a soil particle at one evaluation: their
/// push `N n` (`push`) and the particle's share of the bed, `basal`, its
/// basal area per volume (1/m): `2 sum_w V_w (-grad W_iw . n_w)` over the
/// friction walls in its support. Over a contact `sum_i V_i basal_i` is the
/// bed's area (the kernel gradient's normal part integrated across the
/// contact is one half on each side), so a stress `tau` on the bed is the
/// acceleration `tau basal_i / rho_i` of particle i, and the push is
/// `|sigma_nn| basal / rho` of the particle's own normal stress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact<const D: usize> {
    pub push: Vector<D>,
    pub basal: Real,
}

impl<const D: usize> Default for Contact<D> {
    /// No contact.
    fn default() -> Self {
        Contact {
            push: Vector::<D>::zeros(),
            basal: 0.0,
        }
    }
}

/// `sum_i V_i basal_i` per area of the bed, with the raw share `2 sum_w V_w
/// (-grad W_iw . n)`, for soil sliding over a plane bed of tilt theta
/// (`tan` its tangent) as talus lays them out: in each column of the plan
/// lattice (spacing dx) the soil at `(k + 1/2) dx` above the bed and the
/// wall at `(l + 1/2) dx` below it (a sheared lattice; the square lattice
/// of a tank at theta 0), averaged over the soil's offset along the bed (8
/// offsets a spacing on each plan axis). One in the continuum; on the
/// lattice, for the Yang-Liu kernel at h/dx 1.2, 0.953 (2D) and 0.967
/// (3D) at 0 degrees, 0.984 and 0.995 at 30 degrees (the same for any
/// direction of the slope in 3D, to 1e-4), because the sums over a few
/// layers sample the kernel's gradient coarsely: a Voellmy slab whose
/// stresses went through the raw share reached a terminal speed 2.4 %
/// above the block's on a tank floor, 1.6 % below it on a 30 degree
/// profile.
pub(crate) fn lattice_share<const D: usize>(kernel: &Kernel, dx: Real, tan: Real) -> Real {
    const OFFSETS: usize = 8;
    let plan_reach = (kernel.support() / dx).ceil() as usize + 1;
    let layers = ((kernel.support() + plan_reach as Real * dx * tan) / dx).ceil() as usize + 1;
    let volume = dx.powi(D as i32);
    let cos = 1.0 / (1.0 + tan * tan).sqrt();
    let mut n = Vector::<D>::zeros();
    (n[0], n[D - 1]) = (-tan * cos, cos);
    // Plan offsets of the walls (-reach..=reach on each plan axis), and the
    // soil's offsets along the bed.
    let (mut plan_hi, mut offset_hi) = ([2 * plan_reach + 1; D], [OFFSETS; D]);
    (plan_hi[D - 1], offset_hi[D - 1]) = (1, 1);
    let height = |x: &Vector<D>| x[0] * tan;
    let mut sum = 0.0;
    for offset in indices([0; D], offset_hi) {
        let mut soil = Vector::<D>::zeros();
        for a in 0..D - 1 {
            soil[a] = (offset[a] as Real + 0.5) / OFFSETS as Real * dx;
        }
        for plan in indices([0; D], plan_hi) {
            let mut wall = Vector::<D>::zeros();
            for a in 0..D - 1 {
                wall[a] = (plan[a] as Real - plan_reach as Real) * dx;
            }
            for k in 0..layers {
                for l in 0..layers {
                    let (mut xi, mut xw) = (soil, wall);
                    xi[D - 1] = height(&soil) + (k as Real + 0.5) * dx;
                    xw[D - 1] = height(&wall) - (l as Real + 0.5) * dx;
                    let xij = xi - xw;
                    let r = xij.norm();
                    sum -= volume * kernel.dw(r) * xij.dot(&n) / r;
                }
            }
        }
    }
    // Per bed area: the particles of a column stand on dx^(D-1)/cos of it.
    2.0 * dx * cos * sum / OFFSETS.pow(D as u32 - 1) as Real
}

/// The lattice share (`lattice_share`) by the bed's tilt, which
/// `Contact::basal` is divided by so that on the lattice the shares add up
/// to the bed: a tank's walls are the square lattice whatever their normal
/// (one value); terrain is sheared by its slope (a table every 2 degrees to
/// 80, interpolated, held beyond).
#[derive(Clone, Debug)]
pub struct BedShare {
    by_tilt: Vec<Real>,
}

/// The step of `BedShare`'s table, degrees.
const TILT_STEP: Real = 2.0;

impl BedShare {
    /// A tank's walls.
    pub fn tank<const D: usize>(kernel: &Kernel, dx: Real) -> Self {
        BedShare {
            by_tilt: vec![lattice_share::<D>(kernel, dx, 0.0)],
        }
    }

    /// Terrain.
    pub fn terrain<const D: usize>(kernel: &Kernel, dx: Real) -> Self {
        let steps = (80.0 / TILT_STEP) as usize;
        BedShare {
            by_tilt: (0..=steps)
                .map(|k| {
                    let tilt = (k as Real * TILT_STEP).to_radians();
                    lattice_share::<D>(kernel, dx, tilt.tan())
                })
                .collect(),
        }
    }

    /// The table: the share at tilts 0, 2, 4, ... degrees (one value: a tank's).
    pub fn by_tilt(&self) -> &[Real] {
        &self.by_tilt
    }

    /// The share at a bed of unit normal `n` (its last component the
    /// vertical).
    pub fn at<const D: usize>(&self, n: &Vector<D>) -> Real {
        if self.by_tilt.len() == 1 {
            return self.by_tilt[0];
        }
        let at = n[D - 1].abs().min(1.0).acos().to_degrees() / TILT_STEP;
        let k = (at.floor() as usize).min(self.by_tilt.len() - 1);
        let next = (k + 1).min(self.by_tilt.len() - 1);
        let f = (at - k as Real).clamp(0.0, 1.0);
        self.by_tilt[k] * (1.0 - f) + self.by_tilt[next] * f
    }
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

/// The load after a (sub-)step from `load` toward the push `push` just
/// evaluated (`|P n|`, zero out of contact), `keep = exp(-dt/T)`: the exact
/// solutions over the step of `dN_1/dt = (P - N_1)/T` with the push held and
/// of `dN_2/dt = (N_1 - N_2)/T` with the new `N_1` held (neither overshoots,
/// whatever dt/T).
#[inline(always)]
pub(crate) fn relax_load(load: Load, push: Real, keep: Real) -> Load {
    let once = push + (load[0] - push) * keep;
    [once, once + (load[1] - once) * keep]
}

/// The time of each of the load's two relaxations (`relax_load`) for the
/// load time T, `sqrt(3) T`: a change of frequency `ω >> 1/T` then reaches
/// friction in phase reduced by `(1/(ωT))^2`, as through one relaxation of
/// T (the two stages of time τ pass `3/(ωτ)^2` of it in phase). With τ = T
/// the tank slab at dx 2.5 mm and E 10 MPa stalled at 0.1 m/s, and the DEM
/// slab's velocities spread 1 % (tests/friction.rs).
#[inline]
pub fn stage_time(load_time: Real) -> Real {
    (3.0 as Real).sqrt() * load_time
}

/// The load friction acts on, `N = 2 N_1 - N_2` (never below zero): the
/// once-relaxed push carried forward by the lag the second relaxation
/// measures, so that a load changing steadily reaches friction at once
/// (`N_1` alone lags by T, and a flow's front slid on by `v T`), while a
/// change faster than T is still reduced by `~2/(ωT)` and a quarter period
/// late (docs/PHYSICS.md section 6). The two stages are the transfer
/// `(1 + 2 sT)/(1 + sT)^2`: unit gain and no delay at low frequency.
#[inline(always)]
pub(crate) fn acting_load(load: &Load) -> Real {
    (2.0 * load[0] - load[1]).max(0.0)
}

/// The push of a friction wall with the magnitude of the acting normal
/// load: `N n`, n the direction of the evaluated `push` (zero: no contact).
#[inline(always)]
pub(crate) fn loaded<const D: usize>(push: &Vector<D>, load: &Load) -> Vector<D> {
    let norm = push.norm();
    if norm == 0.0 {
        return *push;
    }
    push * (acting_load(load) / norm)
}

impl FrictionLaw {
    /// One law of each kind, for the tests that must cover every law, the
    /// two devices' parity among them (`tests/gpu.rs`): a new kind belongs
    /// here (the device's `gpu::step::law_code` does not compile without it).
    pub fn one_of_each() -> [FrictionLaw; 4] {
        [
            FrictionLaw::coulomb(0.36),
            FrictionLaw::Lucas2014 {
                mu_0: lucas_mu_0(),
                mu_w: lucas_mu_w(),
                u_w: lucas_u_w(),
                pore_pressure_ratio: 0.0,
            },
            FrictionLaw::Wang2017 {
                pore_pressure_ratio: 0.2,
            },
            FrictionLaw::Voellmy {
                mu: 0.3,
                xi: 500.0,
                min_shear: 50.0,
                pore_pressure_ratio: 0.0,
            },
        ]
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

    /// The acting load of a push sampled every `dt` by `push(t)` to `end`,
    /// with the load time `t_load`, started at the push (as a run starts it).
    fn acting(push: impl Fn(Real) -> Real, t_load: Real, dt: Real, end: Real) -> Vec<(Real, Real)> {
        let keep = (-dt / stage_time(t_load)).exp();
        let mut load = [push(0.0); 2];
        (1..=(end / dt).round() as usize)
            .map(|k| {
                let t = k as Real * dt;
                load = relax_load(load, push(t), keep);
                (t, acting_load(&load))
            })
            .collect()
    }

    /// A load that changes steadily reaches friction at once (one relaxation
    /// lags it by T: a flow's front slid on by `v T`), a step overshoots by
    /// `e^-2` at most and settles, and the acting load is never negative.
    #[test]
    fn the_acting_load_follows_a_steady_change_without_lag() {
        let (t_load, dt) = (0.01, 1e-4);
        let ramp = |t: Real| 100.0 + 2000.0 * t;
        let (t, n) = *acting(ramp, t_load, dt, 0.5).last().expect("steps");
        assert!(
            (n - ramp(t)).abs() < 1e-9 * ramp(t),
            "{n} against {}",
            ramp(t)
        );
        let step = |t: Real| if t < 0.1 { 10.0 } else { 20.0 };
        let loads = acting(step, t_load, dt, 0.5);
        let most = loads.iter().map(|l| l.1).fold(0.0, Real::max);
        assert!(
            most > 20.0 && most <= 20.0 * (1.0 + (-2.0 as Real).exp()) + 1e-9,
            "{most}"
        );
        assert!((loads.last().expect("steps").1 - 20.0).abs() < 1e-6);
        let lift = |t: Real| if t < 0.1 { 10.0 } else { 0.0 };
        assert!(acting(lift, t_load, dt, 0.5).iter().all(|l| l.1 >= 0.0));
    }

    /// A fast change of the push (a stress wave of the contact layer)
    /// reaches friction in phase reduced by `(1/(ωT))^2`, as through one
    /// relaxation of T: the in-phase part of a sinusoidal push's response,
    /// measured over whole periods, against `(1 + 3u^2)/(1 + u^2)^2` at
    /// `u = ωτ`, τ the stage time.
    #[test]
    fn a_fast_change_of_the_push_reaches_friction_reduced_and_late() {
        let (t_load, dt) = (0.01, 1e-6);
        for omega_t in [5.0, 20.0] {
            let omega = omega_t / t_load;
            let period = 2.0 * std::f64::consts::PI / omega;
            let push = |t: Real| 1.0 + 0.1 * (omega * t).sin();
            // After ten load times, twenty whole periods.
            let settle = 10.0 * stage_time(t_load);
            let from = (settle / period).ceil() * period;
            let end = from + 20.0 * period;
            let loads = acting(push, t_load, dt, end);
            let (mut in_phase, mut norm) = (0.0, 0.0);
            for &(t, n) in loads.iter().filter(|l| l.0 > from) {
                in_phase += (n - 1.0) * (omega * t).sin();
                norm += 0.1 * (omega * t).sin().powi(2);
            }
            let gain = in_phase / norm;
            let u = omega * stage_time(t_load);
            let expected = (1.0 + 3.0 * u * u) / (1.0 + u * u).powi(2);
            assert!(
                (gain - expected).abs() < 0.03 * expected,
                "ωT {omega_t}: {gain} against {expected}"
            );
            let one_relaxation = 1.0 / (1.0 + omega_t * omega_t);
            assert!(
                gain < 1.1 * one_relaxation,
                "ωT {omega_t}: {gain} against {one_relaxation}"
            );
        }
    }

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

    /// The lattice share is near one (the continuum's), independent of the
    /// spacing at a fixed h/dx and, in 3D, of the slope's direction; the
    /// values of Python sums over the same layout (8 to 16 offsets).
    #[test]
    fn lattice_share_is_near_one() {
        use crate::kernel::KernelKind;
        for dx in [0.005, 2.0] {
            let k2 = Kernel::new(KernelKind::YangLiu, 1.2 * dx, 2);
            let k3 = Kernel::new(KernelKind::YangLiu, 1.2 * dx, 3);
            let tan30 = (30.0 as Real).to_radians().tan();
            for (got, expected) in [
                (lattice_share::<2>(&k2, dx, 0.0), 0.953),
                (lattice_share::<2>(&k2, dx, tan30), 0.984),
                (lattice_share::<3>(&k3, dx, 0.0), 0.967),
                (lattice_share::<3>(&k3, dx, tan30), 0.995),
            ] {
                assert!((got - expected).abs() < 0.002, "{got} against {expected}");
            }
            let terrain = BedShare::terrain::<3>(&k3, dx);
            let c = (30.0 as Real).to_radians();
            let along_x = Vector::<3>::new(-c.sin(), 0.0, c.cos());
            let along_y = Vector::<3>::new(0.0, c.sin(), c.cos());
            assert!((terrain.at(&along_x) - terrain.at(&along_y)).abs() < 1e-12);
            assert!((terrain.at(&along_x) - 0.995).abs() < 0.002);
            let tank = BedShare::tank::<3>(&k3, dx);
            assert_eq!(tank.at(&Vector::<3>::new(1.0, 0.0, 0.0)), tank.at(&along_x));
        }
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
