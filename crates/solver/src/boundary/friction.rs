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

/// What the friction walls do to a soil particle at one evaluation: their
/// push `N n` (`push`) and the particle's share of the bed, `basal`, its
/// basal area per volume (1/m): `2 sum_w V_w (-grad W_iw . n_w)` over the
/// friction walls in its support. Over a contact `sum_i V_i basal_i` is the
/// bed's area (the kernel gradient's normal part integrated across the
/// contact is one half on each side), so a stress `tau` on the bed is the
/// acceleration `tau basal_i / rho_i` of particle i, and the push is
/// `|sigma_nn| basal / rho` of the particle's own normal stress.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
pub fn relax_load(load: Load, push: Real, keep: Real) -> Load {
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
pub fn loaded<const D: usize>(push: &Vector<D>, load: &Load) -> Vector<D> {
    let norm = push.norm();
    if norm == 0.0 {
        return *push;
    }
    push * (acting_load(load) / norm)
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
}
