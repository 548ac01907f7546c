//! Time stepping: explicit, second order (PHYSICS.md section 8).
//!
//! A symplectic midpoint scheme (the "symplectic" integrator of DualSPHysics,
//! Monaghan 2005) advancing velocity, position, density and stress together:
//!
//! ```text
//! y_h     = y_n + dt/2 f(y_n)                 (half step, all fields)
//! v_{n+1} = v_n + dt a(y_h);   rho, sigma likewise with their rates at y_h
//! x_{n+1} = x_n + dt (v_n + v_{n+1}) / 2
//! ```
//!
//! After each stress update the stress is returned to the admissible region
//! (tension cracking, then the return to the yield surface). The time step is
//! `dt = min(C h/(c_s + |v_i|), C_f sqrt(h/|a_i|))` over the soil (and the
//! viscous limit of mu(I)), from the rates at the start of the step, and
//! never steps past a stage time or an output time.

use crate::boundary::{FrictionLaw, contact};
use crate::particles::{Soil, State};
use crate::physics::{Neighbourhood, Rate};
use crate::simulation::Simulation;
use crate::space::{Real, Sym3, Vector};
use rayon::prelude::*;

/// Why a run stopped early.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{0}")]
pub struct Diverged(pub String);

impl<const D: usize> Simulation<D> {
    /// Fills `self.rates` for the current state or, with `scratch`, the scratch state.
    fn evaluate(&mut self, scratch: bool) {
        let state = if scratch {
            &self.scratch
        } else {
            &self.soil.state
        };
        self.soil_cells.build(&state.x);
        let around = Neighbourhood {
            soil: &self.soil,
            state,
            walls: &self.walls,
            soil_cells: &self.soil_cells,
            wall_cells: &self.wall_cells,
        };
        Self::model(&self.case, self.kernel, &self.materials).rates(
            &around,
            &mut self.scratch_space,
            &mut self.rates,
            &mut self.pushes,
        );
    }

    /// Writes the sub-step from the current state into the scratch state.
    fn advance(&mut self, dt: Real, substep: Substep) {
        advance(
            &self.soil,
            &mut self.scratch,
            Rates {
                rates: &self.rates,
                pushes: &self.pushes,
                friction: self.case.boundary.friction,
            },
            &self.materials,
            dt,
            substep,
            Limits {
                period: self.case.period(),
                min_density_ratio: self.case.numerics.min_density_ratio,
            },
        );
    }

    /// The stable time step for the current rates (PHYSICS.md section 8),
    /// with a constant viscosity or mu(I) also the viscous limit
    /// `dt <= 0.125 h^2 / nu_max` (Morris, Fox & Zhu 1997).
    pub fn stable_dt(&self) -> Real {
        let h = self.kernel.h();
        let cfl = self.case.time.cfl;
        let cf = self.case.time.force_factor;
        let soil = &self.soil;
        (0..soil.len())
            .into_par_iter()
            .map(|i| {
                let c = self.materials[soil.material[i] as usize].sound_speed;
                let by_speed = cfl * h / (c + soil.v[i].norm());
                let a = self.rates[i].acc.norm();
                let by_force = if a > 0.0 {
                    cf * (h / a).sqrt()
                } else {
                    Real::INFINITY
                };
                by_speed.min(by_force)
            })
            .reduce(|| Real::INFINITY, Real::min)
            .min(0.125 * h * h / self.max_kinematic_viscosity())
    }

    /// The largest kinematic viscosity of the last evaluation: the
    /// materials' constant one plus mu(I)'s, m^2/s.
    fn max_kinematic_viscosity(&self) -> Real {
        let constant = self.materials.iter().map(|m| m.kinematic_viscosity);
        self.scratch_space.max_kinematic_viscosity + constant.fold(0.0, Real::max)
    }

    /// Advances one time step. On divergence the state is left at the last
    /// good step and the reason is returned.
    pub fn step(&mut self) -> Result<(), Diverged> {
        self.step_until(self.case.time.end)
    }

    /// Advances one time step that ends at `limit` or before (and never past
    /// a stage time or the end time).
    pub fn step_until(&mut self, limit: Real) -> Result<(), Diverged> {
        self.apply_stages();
        self.reorder_when_due();
        self.evaluate(false);
        let mut dt = self.stable_dt();
        // The clock lands exactly on the first of these times the step reaches.
        let mut lands_on = None;
        let limit = limit.min(self.case.time.end);
        for t in self.next_stage_time().into_iter().chain([limit]) {
            if t > self.time && t - self.time <= dt {
                dt = t - self.time;
                lands_on = Some(t);
            }
        }
        dt = dt.max(Real::MIN_POSITIVE);
        if !dt.is_finite() {
            return Err(Diverged(format!("time step is {dt} at t = {}", self.time)));
        }
        self.advance(dt, Substep::Half);
        self.evaluate(true);
        self.advance(dt, Substep::Full);
        if let Some(bed) = &self.bed {
            contact::terrain(
                &mut self.scratch,
                bed,
                self.case.resolution.dx,
                self.case.boundary.friction.as_ref(),
            );
            self.drop_off_terrain();
        }
        self.check(&self.scratch)?;
        std::mem::swap(&mut self.soil.state, &mut self.scratch);
        self.time = lands_on.unwrap_or(self.time + dt);
        self.steps += 1;
        self.dt = dt;
        Ok(())
    }

    /// Field cases: removes the soil particles that have left the terrain
    /// (off the edge of the DEM or profile, or below the box: fallen past an
    /// edge of no data), adding their volume to `lost_volume`.
    fn drop_off_terrain(&mut self) {
        let up = D - 1;
        let (lo, hi) = (self.lo, self.hi);
        let on = |x: &Vector<D>| {
            (0..up).all(|a| x[a] >= lo[a] && x[a] <= hi[a]) && (x[up] >= lo[up] || x[up].is_nan())
        };
        if self.scratch.x.par_iter().all(on) {
            return;
        }
        let keep: Vec<bool> = self.scratch.x.iter().map(on).collect();
        let densities = self.densities();
        self.lost_volume += (0..keep.len())
            .filter(|&i| !keep[i])
            .map(|i| self.soil.mass[i] / densities[self.soil.material[i] as usize])
            .sum::<Real>();
        self.scratch.retain(&keep);
        self.soil.retain(&keep);
        let n = self.soil.len();
        self.rates.truncate(n);
        if !self.pushes.is_empty() {
            self.pushes.truncate(n);
        }
    }

    /// Every soil particle finite and inside the domain box.
    fn check(&self, s: &State<D>) -> Result<(), Diverged> {
        let bad = (0..s.len()).into_par_iter().find_first(|&i| {
            let finite = s.x[i].iter().chain(s.v[i].iter()).all(|c| c.is_finite())
                && s.rho[i].is_finite()
                && s.sigma[i].iter().all(|c| c.is_finite());
            let inside = (0..D).all(|a| s.x[i][a] >= self.lo[a] && s.x[i][a] <= self.hi[a]);
            !(finite && inside) || s.rho[i] <= 0.0
        });
        match bad {
            None => Ok(()),
            Some(i) => {
                let left = s.x[i].iter().all(|c| c.is_finite()) && s.rho[i] > 0.0;
                let (what, advice) = if left && self.map.is_some() {
                    (
                        "left the terrain's box",
                        "it went off the edge of the terrain (give a larger DEM or profile) or \
                         through it (more boundary.layers, a finer resolution.dx, or a lower time.cfl)",
                    )
                } else if left {
                    (
                        "left the domain",
                        "it went through or over a wall: check domain.length, domain.height \
                         and material.youngs_modulus, or lower time.cfl",
                    )
                } else {
                    (
                        "has a non-finite or non-positive state",
                        "lower time.cfl or raise numerics.artificial_stress.epsilon",
                    )
                };
                Err(Diverged(format!(
                    "soil particle {id} {what} during step {} at t = {:.6} s \
                     (x = {:?}, v = {:?}, rho = {}); {advice}",
                    self.steps + 1,
                    self.time,
                    s.x[i].as_slice(),
                    s.v[i].as_slice(),
                    s.rho[i],
                    id = self.soil.id[i]
                )))
            }
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Substep {
    /// `y_h = y_n + dt/2 f(y_n)`, positions with the old velocity.
    Half,
    /// `y_{n+1} = y_n + dt f(y_h)`, positions with the mean of old and new
    /// velocities; the plastic strain accumulates `dt lambda_dot / sqrt(3)`
    /// (`sqrt(2/3 e_p:e_p)` with `e_p = lambda_dot s/(2 sqrt(J2))`).
    Full,
}

/// The rates of an evaluation: every particle's, and the friction walls'
/// pushes with their law (empty without friction walls).
struct Rates<'a, const D: usize> {
    rates: &'a [Rate<D>],
    pushes: &'a [Vector<D>],
    friction: Option<FrictionLaw>,
}

/// What bounds the advanced state: the period along a periodic x, and the
/// density floor (`numerics.min_density_ratio` of the bulk density).
struct Limits {
    period: Option<Real>,
    min_density_ratio: Real,
}

/// `out = from + dt * rates` for every advanced field (positions wrapped
/// into `[0, period)` along a periodic x), the velocity with basal friction
/// applied (`boundary`) before it moves the particle.
fn advance<const D: usize>(
    from: &Soil<D>,
    out: &mut State<D>,
    rates: Rates<'_, D>,
    materials: &[crate::material::DruckerPrager],
    dt: Real,
    substep: Substep,
    limits: Limits,
) {
    let Limits {
        period,
        min_density_ratio,
    } = limits;
    let full = substep == Substep::Full;
    let dt = if full { dt } else { 0.5 * dt };
    let inv_sqrt3 = 1.0 / (3.0 as Real).sqrt();
    (
        out.x.par_iter_mut(),
        out.v.par_iter_mut(),
        out.rho.par_iter_mut(),
        out.sigma.par_iter_mut(),
        out.adps.par_iter_mut(),
    )
        .into_par_iter()
        .enumerate()
        .for_each(|(i, (x, v, rho, sigma, adps))| {
            let r = &rates.rates[i];
            let mut v_new = from.v[i] + r.acc * dt;
            if let (Some(law), Some(push)) = (rates.friction, rates.pushes.get(i)) {
                v_new = law.slide(v_new, push, dt);
            }
            *x = from.x[i]
                + if full {
                    (from.v[i] + v_new) * (0.5 * dt)
                } else {
                    from.v[i] * dt
                };
            if let Some(length) = period {
                x[0] = x[0].rem_euclid(length);
            }
            *v = v_new;
            let m = materials[from.material[i] as usize].at_speed(v_new.norm());
            *rho = (from.rho[i] + r.drho * dt).max(min_density_ratio * m.density);
            *sigma = Sym3::from(&m.admissible(&from.sigma[i].add_scaled(&r.dsigma, dt).tensor()));
            *adps = from.adps[i]
                + if full {
                    r.dlambda * dt * inv_sqrt3
                } else {
                    0.0
                };
        });
}
