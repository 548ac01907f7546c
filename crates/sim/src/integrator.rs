//! Time stepping: explicit, second order (docs/PHYSICS.md section 8).
//!
//! A midpoint scheme advancing velocity, position, density and stress
//! together, one evaluation of the rates a step: the half step is predicted
//! with the rates of the last two half steps extrapolated to the step's
//! start (a predictor-corrector),
//!
//! ```text
//! f_n     = (1 + c) f(y_{h-1}) - c f(y_{h-2}),  c = dt_{n-1}/(dt_{n-1} + dt_{n-2})
//! y_h     = y_n + dt/2 f_n                     (half step, all fields)
//! v_{n+1} = v_n + dt a(y_h);   rho, sigma likewise with their rates at y_h
//! x_{n+1} = x_n + dt (v_n + v_{n+1}) / 2
//! ```
//!
//! `f_n` is `f(y_n)` to O(dt^2), so the step is second order as the midpoint
//! scheme evaluating `f(y_n)` is, at half its cost; for a wave it damps
//! what that scheme lets grow (`|g| < 1` on the imaginary axis up to
//! `|lambda dt| = 0.77`; docs/PHYSICS.md section 8). Where the last step's
//! rates do not hold for the soil as it is (the first step, a stage's new
//! material, particles made or removed, the soil changed from Python),
//! `f(y_n)` is evaluated and taken. After each stress update the stress is
//! returned to the admissible region (tension cracking, then the return to
//! the yield surface). The time step is `dt = min(C h/(c_s + |v_i|), C_f
//! sqrt(h/|a_i|))` over the soil (and the viscous limit of mu(I)), from the
//! last evaluation's rates, and never steps past a stage time or an output
//! time.

use crate::case::{Case, Setup};
use crate::contact;
use crate::scene::{Site, tank};
use crate::simulation::Simulation;
use crate::terrain::friction_map::FrictionMap;
use rayon::prelude::*;
use talus_solver::boundary::friction::{BedShare, Contact};
use talus_solver::boundary::{self, WallPressure, Walls};
use talus_solver::dissipation::{Dissipation, Viscosity};
use talus_solver::friction_law::FrictionLaw;
use talus_solver::kernel::Kernel;
use talus_solver::neighbours::{CellList, NeighbourList, Reference};
use talus_solver::particles::{Soil, State};
use talus_solver::physics::{ArtificialStress, Model, Neighbourhood, Rate};
use talus_solver::physics::{Buffers, Carried};
use talus_solver::space::{Real, Sym3, Vector};

/// Why a run stopped early.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{0}")]
pub struct Diverged(pub String);

/// The numerics of a step, gathered once from the case (the way rapier's
/// `IntegrationParameters` gathers its solver's).
#[derive(Clone, Debug)]
pub struct Parameters<const D: usize> {
    /// The end time the run never steps past, s.
    pub end: Real,
    /// Courant number C of `dt <= C h/(c_s + |v|)`.
    pub cfl: Real,
    /// Factor C_f of `dt <= C_f sqrt(h/|a|)`.
    pub force_factor: Real,
    /// Gravity in the case's frame (`Case::gravity`).
    pub gravity: Vector<D>,
    pub artificial_stress: ArtificialStress,
    pub dissipation: Dissipation,
    /// The density floor, a fraction of the bulk density.
    pub min_density_ratio: Real,
    /// The period along a periodic x.
    pub period: Option<Real>,
    /// The particle spacing, m.
    pub dx: Real,
    /// The friction law of friction walls and of the terrain contact.
    pub friction: Option<FrictionLaw>,
    /// The time over which friction's normal load follows the walls'
    /// push, s (`boundary.load_time`, resolved by the simulation).
    pub load_time: Real,
    /// The pressure of the wall images.
    pub wall_pressure: WallPressure,
    /// A tank's walls, for the contact.
    pub tank: Option<contact::Tank<D>>,
    /// Whether isolated particles shed their stress.
    pub relax_isolated: bool,
    /// The bed's share on the lattice, where the law has stresses on the
    /// bed (`boundary::friction::BedShare`).
    pub bed_share: Option<BedShare>,
}

impl<const D: usize> Parameters<D> {
    pub fn of(case: &Case) -> Self {
        Self {
            end: case.time.end,
            cfl: case.time.cfl,
            force_factor: case.time.force_factor,
            gravity: case.gravity::<D>(),
            artificial_stress: case.numerics.artificial_stress,
            dissipation: case.dissipation,
            min_density_ratio: case.numerics.min_density_ratio,
            period: case.period(),
            dx: case.resolution.dx,
            friction: case.boundary.friction,
            load_time: case.boundary.load_time.unwrap_or(0.0),
            wall_pressure: case.boundary.wall_pressure,
            tank: match case.setup() {
                Setup::Tank { domain, .. } => Some(contact::Tank::new(
                    tank::interior(domain),
                    case.boundary.condition,
                    case.boundary.side_walls,
                    case.boundary.friction,
                )),
                Setup::Field { .. } => None,
            },
            relax_isolated: case.numerics.relax_isolated_stress,
            bed_share: match case.boundary.friction {
                Some(law) if law.has_stresses() => {
                    let dx = case.resolution.dx;
                    let kernel =
                        Kernel::new(case.numerics.kernel, case.resolution.h_over_dx * dx, D);
                    Some(match case.setup() {
                        Setup::Tank { .. } => BedShare::tank::<D>(&kernel, dx),
                        Setup::Field { .. } => BedShare::terrain::<D>(&kernel, dx),
                    })
                }
                _ => None,
            },
        }
    }
}

/// The fewest steps between reorderings of the soil by cell: often enough
/// that neighbours stay close in memory as the flow mixes, rarely enough
/// that the copy costs nothing measurable (`talus bench`). A reordering
/// waits for the step whose start rebuilds the neighbour lists anyway.
const REORDER_INTERVAL: u64 = 10;

/// What a checkpoint keeps of the integrator, so that a resumed run takes
/// the steps the run would have taken: the positions its neighbour lists
/// were built at (the order of the pair sums follows from them), the step
/// of the last reordering and the rates the next half step is predicted
/// from.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Resume<const D: usize> {
    pub neighbours: Option<Reference<D>>,
    pub reordered: u64,
    pub prediction: Option<Prediction<D>>,
}

/// The rates the next half step is predicted from (`Predictor`), in the
/// soil's order, each evaluation's with the time of its state: what a
/// checkpoint keeps of them, on either device.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Prediction<const D: usize> {
    pub newer: (Carried<D>, Real),
    pub older: Option<(Vec<Rate<D>>, Real)>,
}

/// What a step's half step is predicted from: the rates of the last
/// evaluation (in the integrator's buffers, in the lists' order of then)
/// and those of the one before (in the soil's order), each with the time of
/// the state they were evaluated at.
#[derive(Default)]
struct Predictor<const D: usize> {
    /// Each soil particle's place in the buffers.
    rank: Vec<u32>,
    /// The last evaluation's time, while its rates hold for the soil as
    /// it is (None: the next step evaluates them at its start).
    newer: Option<Real>,
    older: Option<(Vec<Rate<D>>, Real)>,
    /// The buffers of a reordering (`permute`), kept so that it allocates
    /// nothing.
    reordered: (Vec<u32>, Vec<Rate<D>>),
}

impl<const D: usize> Predictor<D> {
    /// The rates no longer hold (the soil's particles or materials changed).
    fn forget(&mut self) {
        self.newer = None;
        self.older = None;
    }

    /// The older rates and the coefficient `c` extrapolating both to time
    /// `t` (`f(t) = (1 + c) f_newer - c f_older`, `Rate::extrapolated`);
    /// none where there is one evaluation, or it is at `t`.
    fn older(&self, t: Real) -> Option<(&[Rate<D>], Real)> {
        let (rates, older) = self.older.as_ref()?;
        let newer = self.newer?;
        (newer < t).then(|| (rates.as_slice(), (t - newer) / (newer - older)))
    }

    /// Keeps the last evaluation's `rates` as the older ones, before the
    /// next evaluation writes over them.
    fn keep_older(&mut self, rates: &[Rate<D>]) {
        let Some(newer) = self.newer else { return };
        let (older, at) = self.older.get_or_insert_with(|| (Vec::new(), newer));
        older.clear();
        older.extend(self.rank.iter().map(|&k| rates[k as usize]));
        *at = newer;
    }

    /// The soil was stored in the order `order` (`Soil::permute`).
    fn permute(&mut self, order: &[u32]) {
        if self.newer.is_none() {
            return;
        }
        let (rank, rates) = &mut self.reordered;
        rank.clear();
        rank.extend(order.iter().map(|&p| self.rank[p as usize]));
        std::mem::swap(&mut self.rank, rank);
        if let Some((older, _)) = &mut self.older {
            rates.clear();
            rates.extend(order.iter().map(|&p| older[p as usize]));
            std::mem::swap(older, rates);
        }
    }
}

/// The owner of the step: the parameters, the neighbour lists and every
/// buffer a step writes, so that stepping allocates nothing.
pub struct Integrator<const D: usize> {
    params: Parameters<D>,
    /// The soil's neighbour lists, kept over sub-steps and steps.
    list: NeighbourList<D>,
    /// The walls' cells, of the lists' reach (built again when the
    /// terrain held changes).
    wall_cells: CellList<D>,
    /// The step of the last reordering of the soil.
    reordered: u64,
    /// The state being computed (the half step, then the next step).
    next: State<D>,
    /// The buffer of the reordering.
    seen: Vec<bool>,
    /// Whether a wall has the friction condition (its push is wanted).
    friction_walls: bool,
    /// The buffers of the pair sums, the rates among them.
    buffers: Buffers<D>,
    /// What the half step is predicted from (`Predictor`).
    predictor: Predictor<D>,
    /// Steps between reorderings of the soil by cell (None: never; for the
    /// benchmark that measures what reordering buys).
    pub reorder_interval: Option<u64>,
}

impl<const D: usize> Integrator<D> {
    /// The integrator of `sim` (its boundary's cell list built once).
    pub fn new(sim: &Simulation<D>) -> Self {
        let (list, wall_cells) = sim.neighbour_lists(&sim.walls.x);
        Self {
            params: Parameters::of(sim.case()),
            list,
            wall_cells,
            reordered: sim.steps,
            next: sim.soil.state.clone(),
            seen: Vec::new(),
            friction_walls: sim.friction_walls(),
            buffers: Buffers::default(),
            predictor: Predictor::default(),
            reorder_interval: Some(REORDER_INTERVAL),
        }
    }

    /// The physics of the simulation's current materials (an associated
    /// function, so that it borrows only the parameters of the integrator).
    pub fn model<'a>(p: &Parameters<D>, sim: &'a Simulation<D>) -> Model<'a, D> {
        Model {
            kernel: sim.kernel,
            materials: &sim.materials,
            gravity: p.gravity,
            artificial_stress: p.artificial_stress,
            inv_w_dx: 1.0 / sim.kernel.w(p.dx),
            viscosity: Viscosity::of(&sim.materials),
            dissipation: p.dissipation,
            wall_pressure: p.wall_pressure,
            relax_isolated: p.relax_isolated,
            basal_share: p.bed_share.is_some(),
        }
    }

    /// What a checkpoint keeps of the integrator (`Resume`).
    pub fn resume_state(&self) -> Resume<D> {
        Resume {
            neighbours: self.list.reference().cloned(),
            reordered: self.reordered,
            prediction: self.predictor.newer.map(|at| Prediction {
                newer: (self.buffers.carried(&self.predictor.rank), at),
                older: self.predictor.older.clone(),
            }),
        }
    }

    /// The soil's state was changed between steps (from Python): the next
    /// step evaluates its rates afresh.
    pub fn soil_changed(&mut self) {
        self.predictor.forget();
    }

    /// Takes up where the integrator of a checkpoint left off (`Resume`):
    /// its neighbour lists built anew where they were built, over the
    /// terrain held there.
    pub fn resume(&mut self, sim: &mut Simulation<D>, state: &Resume<D>) {
        self.reordered = state.reordered;
        self.predictor.forget();
        if let Some(p) = &state.prediction {
            let (carried, at) = &p.newer;
            if carried.rates.len() == sim.soil.len() {
                self.buffers.restore(carried);
                self.predictor.rank = (0..carried.rates.len() as u32).collect();
                self.predictor.newer = Some(*at);
                self.predictor.older = p.older.clone();
            }
        }
        match &state.neighbours {
            Some(reference) if reference.len() == sim.soil.len() => {
                let reach = sim.list_reach();
                cover(
                    &mut self.wall_cells,
                    sim.site.as_mut(),
                    &mut sim.walls,
                    reference,
                    reach,
                );
                self.list.restore(reference, &sim.walls.x, &self.wall_cells)
            }
            _ => self.list.invalidate(),
        }
    }

    /// Builds the neighbour lists at the soil's state or, with
    /// `half_step`, at the half step's, unless they hold there
    /// (`NeighbourList::holds`); a field case's terrain covered first.
    /// Whether they were built.
    fn update_lists(&mut self, sim: &mut Simulation<D>, half_step: bool) -> bool {
        let reach = sim.list_reach();
        let x = if half_step { &self.next.x } else { &sim.soil.x };
        if self.list.holds(x) {
            return false;
        }
        cover(
            &mut self.wall_cells,
            sim.site.as_mut(),
            &mut sim.walls,
            x,
            reach,
        );
        self.list.build(x, &sim.walls.x, &self.wall_cells);
        true
    }

    /// Builds the neighbour lists now, whether they hold or not (`talus
    /// check` times a build).
    pub fn build_lists(&mut self, sim: &mut Simulation<D>) {
        self.list.invalidate();
        self.update_lists(sim, false);
    }

    /// How many times the neighbour lists have been built.
    pub fn neighbour_builds(&self) -> u64 {
        self.list.builds
    }

    /// Computes the rates (in `self.buffers`) at the simulation's state or,
    /// with `half_step`, at the half step's (in `self.next`).
    fn evaluate(&mut self, sim: &mut Simulation<D>, half_step: bool) {
        self.update_lists(sim, half_step);
        let state = if half_step {
            &self.next
        } else {
            &sim.soil.state
        };
        let around = Neighbourhood {
            soil: &sim.soil,
            state,
            walls: &sim.walls,
            list: &self.list,
        };
        Self::model(&self.params, sim).rates(&around, &mut self.buffers, self.friction_walls);
        self.predictor.rank.clear();
        self.predictor.rank.extend_from_slice(self.list.rank());
    }

    /// Writes the sub-step from the simulation's state into `self.next`.
    fn advance(&mut self, sim: &Simulation<D>, dt: Real, substep: Substep) {
        let older = match substep {
            Substep::Half => self.predictor.older(sim.time),
            Substep::Full => None,
        };
        advance(
            &sim.soil,
            &mut self.next,
            Rates {
                rates: self.buffers.rates(),
                older,
                contacts: self.buffers.contacts(),
                rank: &self.predictor.rank,
                friction: self.params.friction,
                pore_pressure_ratio: sim.stages.pore_pressure_ratio(),
                load_time: self.params.load_time,
                bed_share: self.params.bed_share.as_ref(),
                friction_map: sim.site.as_ref().and_then(|s| s.friction.as_ref()),
            },
            &Self::model(&self.params, sim),
            dt,
            substep,
            Limits {
                period: self.params.period,
                min_density_ratio: self.params.min_density_ratio,
            },
        );
    }

    /// The stable time step for the current rates (docs/PHYSICS.md section 8),
    /// with a constant viscosity or mu(I) also the viscous limit
    /// `dt <= 0.125 h^2 / nu_max` (Morris, Fox & Zhu 1997).
    pub fn stable_dt(&self, sim: &Simulation<D>) -> Real {
        let h = sim.kernel.h();
        let (cfl, cf) = (self.params.cfl, self.params.force_factor);
        let (soil, rates, rank) = (&sim.soil, self.buffers.rates(), &self.predictor.rank);
        (0..soil.len())
            .into_par_iter()
            .map(|i| {
                let c = sim.materials[soil.material[i] as usize].sound_speed;
                let by_speed = cfl * h / (c + soil.v[i].norm());
                let a = rates[rank[i] as usize].acc.norm();
                let by_force = if a > 0.0 {
                    cf * (h / a).sqrt()
                } else {
                    Real::INFINITY
                };
                by_speed.min(by_force)
            })
            .reduce(|| Real::INFINITY, Real::min)
            .min(0.125 * h * h / self.max_kinematic_viscosity(sim))
    }

    /// The largest kinematic viscosity of the last evaluation: the
    /// materials' constant one plus mu(I)'s, m^2/s.
    fn max_kinematic_viscosity(&self, sim: &Simulation<D>) -> Real {
        let constant = sim.materials.iter().map(|m| m.kinematic_viscosity);
        self.buffers.max_kinematic_viscosity + constant.fold(0.0, Real::max)
    }

    /// Advances one time step. On divergence the state is left at the last
    /// good step and the reason is returned.
    pub fn step(&mut self, sim: &mut Simulation<D>) -> Result<(), Diverged> {
        self.step_until(sim, self.params.end)
    }

    /// Advances one time step that ends at `limit` or before (and never past
    /// a stage time).
    ///
    /// The step runs on one of rayon's workers: started from another thread,
    /// each of its parallel loops (some thirty) would hand its work to the
    /// pool and sleep until it is done, a wake-up through the kernel each;
    /// that took half of the wall time of an 800-particle run on one thread.
    pub fn step_until(&mut self, sim: &mut Simulation<D>, limit: Real) -> Result<(), Diverged> {
        rayon::scope(|_| self.take_step(sim, limit))
    }

    fn take_step(&mut self, sim: &mut Simulation<D>, limit: Real) -> Result<(), Diverged> {
        let applied = sim.stages.applied();
        sim.apply_stages();
        if sim.stages.applied() != applied {
            self.predictor.forget();
        }
        if sim.make_entrained() > 0 {
            self.next.clone_from(&sim.soil.state);
            self.list.invalidate();
            self.predictor.forget();
        }
        self.reorder_when_due(sim);
        if self.predictor.newer.is_none() {
            self.evaluate(sim, false);
            self.predictor.newer = Some(sim.time);
            self.start_loads(sim);
        }
        let mut dt = self.stable_dt(sim);
        // The clock lands exactly on the first of these times the step reaches.
        let mut lands_on = None;
        for t in sim.stages.next_time().into_iter().chain([limit]) {
            if t > sim.time && t - sim.time <= dt {
                dt = t - sim.time;
                lands_on = Some(t);
            }
        }
        dt = dt.max(Real::MIN_POSITIVE);
        if !dt.is_finite() {
            return Err(Diverged(format!("time step is {dt} at t = {}", sim.time)));
        }
        self.advance(sim, dt, Substep::Half);
        self.predictor.keep_older(self.buffers.rates());
        self.evaluate(sim, true);
        self.predictor.newer = Some(sim.time + 0.5 * dt);
        self.advance(sim, dt, Substep::Full);
        let (dx, friction) = (self.params.dx, self.params.friction.as_ref());
        let r_u = sim.stages.pore_pressure_ratio();
        if let Some(site) = &sim.site {
            let law_at = |x: &Vector<D>| {
                let law = friction.copied().expect("only with a law");
                let law = site.friction.as_ref().map_or(law, |m| m.law_at(law, x));
                r_u.map_or(law, |r| law.with_pore_pressure_ratio(r))
            };
            let law_at = friction.map(|_| &law_at as &(dyn Fn(&Vector<D>) -> FrictionLaw + Sync));
            contact::terrain(&mut self.next, &site.bed, dx, law_at);
            if drop_off_terrain(&mut self.next, sim).is_some() {
                self.list.invalidate();
                self.predictor.forget();
            }
        } else if let Some(tank) = &self.params.tank {
            let periodic = self.params.period.is_some();
            contact::tank(&mut self.next, tank, periodic, dx, r_u);
        }
        check(&self.next, sim)?;
        std::mem::swap(&mut sim.soil.state, &mut self.next);
        sim.time = lands_on.unwrap_or(sim.time + dt);
        sim.steps += 1;
        sim.dt = dt;
        erode(sim, dt);
        Ok(())
    }

    /// With friction walls, a run's first step starts every particle's
    /// normal load (`State::load`) at the walls' push then.
    fn start_loads(&mut self, sim: &mut Simulation<D>) {
        let n = sim.soil.len();
        if !self.friction_walls || sim.soil.load.len() == n {
            return;
        }
        let (contacts, rank) = (self.buffers.contacts(), &self.predictor.rank);
        sim.soil.load = (0..n)
            .map(|i| [contacts[rank[i] as usize].push.norm(); 2])
            .collect();
        self.next.load.resize(n, [0.0; 2]);
    }

    /// Stores the soil in cell order when a reordering is due and the
    /// neighbour lists are rebuilt at this step's start: the pair loops then
    /// read neighbours from nearby memory however far the flow has mixed
    /// (`talus bench` measures a shuffled block 2.6x slower without it).
    fn reorder_when_due(&mut self, sim: &mut Simulation<D>) {
        let due = self
            .reorder_interval
            .is_some_and(|k| sim.steps >= self.reordered + k);
        if !due || !self.update_lists(sim, false) {
            return;
        }
        // `self.next` is rewritten from the soil before it is read.
        sim.soil.permute(self.list.order(), &mut self.seen);
        self.predictor.permute(self.list.order());
        self.list.permuted();
        self.reordered = sim.steps;
    }

    /// Mean number of neighbours (soil and boundary) within the kernel
    /// support of a soil particle of `sim`.
    pub fn mean_neighbours(&mut self, sim: &Simulation<D>) -> Real {
        self.list
            .mean_neighbours(&sim.soil.x, &sim.walls.x, &self.wall_cells)
    }
}

/// A field case: the terrain held within `reach` of the soil at `x`
/// (`scene::Site::cover`), and the walls' cells built again where it changed.
fn cover<const D: usize>(
    wall_cells: &mut CellList<D>,
    site: Option<&mut Site<D>>,
    walls: &mut Walls<D>,
    x: &[Vector<D>],
    reach: Real,
) {
    if site.is_some_and(|site| site.cover(x, reach, walls)) {
        wall_cells.build(&walls.x);
    }
}

/// Field cases: removes the soil particles of the state `next` computed
/// for `sim`'s next step that have left the terrain (off the edge of the
/// DEM or profile, or below the box: fallen past an edge of no data), from
/// `next` and from `sim`'s soil, adding their volume to `lost_volume`;
/// which were kept, where any was removed.
pub fn drop_off_terrain<const D: usize>(
    next: &mut State<D>,
    sim: &mut Simulation<D>,
) -> Option<Vec<bool>> {
    let up = D - 1;
    let (lo, hi) = (sim.lo, sim.hi);
    let on = |x: &Vector<D>| {
        (0..up).all(|a| x[a] >= lo[a] && x[a] <= hi[a]) && (x[up] >= lo[up] || x[up].is_nan())
    };
    if next.x.par_iter().all(on) {
        return None;
    }
    let keep: Vec<bool> = next.x.iter().map(on).collect();
    let densities = sim.densities();
    sim.lost_volume += (0..keep.len())
        .filter(|&i| !keep[i])
        .map(|i| sim.soil.mass[i] / densities[sim.soil.material[i] as usize])
        .sum::<Real>();
    next.retain(&keep);
    sim.soil.retain(&keep);
    Some(keep)
}

/// Cases with a thin erodible layer (`entrainment`): the step `dt` just
/// taken erodes it under the flow.
pub fn erode<const D: usize>(sim: &mut Simulation<D>, dt: Real) {
    if let Some(layer) = &mut sim.entrainment {
        let densities: Vec<Real> = sim.materials.iter().map(|m| m.density).collect();
        layer.erode(&sim.soil, &densities, dt);
    }
}

/// Every soil particle of the state `s` computed for `sim`'s next step finite
/// and inside the box; else the diagnosis of the first that is not.
pub fn check<const D: usize>(s: &State<D>, sim: &Simulation<D>) -> Result<(), Diverged> {
    let bad = (0..s.len()).into_par_iter().find_first(|&i| {
        let finite = s.x[i].iter().chain(s.v[i].iter()).all(|c| c.is_finite())
            && s.rho[i].is_finite()
            && s.sigma[i].iter().all(|c| c.is_finite());
        let inside = (0..D).all(|a| s.x[i][a] >= sim.lo[a] && s.x[i][a] <= sim.hi[a]);
        !(finite && inside) || s.rho[i] <= 0.0
    });
    let Some(i) = bad else { return Ok(()) };
    let left = s.x[i].iter().all(|c| c.is_finite()) && s.rho[i] > 0.0;
    let (what, advice) = if left && sim.site.is_some() {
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
    } else if sim.steps == 0 {
        (
            "has a non-finite or non-positive state",
            "in the first step, from the case's values: check its initial_stress and \
             material keys (a value that is finite but absurd)",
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
        sim.steps + 1,
        sim.time,
        s.x[i].as_slice(),
        s.v[i].as_slice(),
        s.rho[i],
        id = sim.soil.id[i]
    )))
}

#[derive(Clone, Copy, PartialEq)]
enum Substep {
    /// `y_h = y_n + dt/2 f_n`, positions with the old velocity.
    Half,
    /// `y_{n+1} = y_n + dt f(y_h)`, positions with the mean of old and new
    /// velocities; the plastic strain accumulates `dt lambda_dot / sqrt(3)`
    /// (`sqrt(2/3 e_p:e_p)` with `e_p = lambda_dot s/(2 sqrt(J2))`).
    Full,
}

/// The rates of an evaluation: every particle's, and the friction walls'
/// contacts with their law and load time (empty without friction walls),
/// both in the cell list's order, `rank` giving each particle's place in it.
struct Rates<'a, const D: usize> {
    rates: &'a [Rate<D>],
    /// The half step's: the older rates, in the soil's order, and the
    /// coefficient of the prediction (`Predictor::older`).
    older: Option<(&'a [Rate<D>], Real)>,
    contacts: &'a [Contact<D>],
    rank: &'a [u32],
    friction: Option<FrictionLaw>,
    /// The pore pressure ratio a stage has set (over the law's and the map's).
    pore_pressure_ratio: Option<Real>,
    load_time: Real,
    bed_share: Option<&'a BedShare>,
    /// The law over the map, where the case maps its parameters.
    friction_map: Option<&'a FrictionMap>,
}

/// What bounds the advanced state: the period along a periodic x, and the
/// density floor (`numerics.min_density_ratio` of the bulk density).
struct Limits {
    period: Option<Real>,
    min_density_ratio: Real,
}

/// `out = from + dt * rates` for every advanced field (positions wrapped
/// into `[0, period)` along a periodic x), the velocity with basal friction
/// applied (`boundary::friction`: the normal load relaxed toward the
/// evaluated push first, `relax_load`) before it moves the particle, the
/// stress with the rate of `model` at the state the rates were evaluated
/// at: `from` for the half step, the half step (in `out`) for the full one.
fn advance<const D: usize>(
    from: &Soil<D>,
    out: &mut State<D>,
    rates: Rates<'_, D>,
    model: &Model<'_, D>,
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
    if !rates.contacts.is_empty() {
        let keep = (-dt / boundary::friction::stage_time(rates.load_time)).exp();
        out.load.par_iter_mut().enumerate().for_each(|(i, load)| {
            let push = rates.contacts[rates.rank[i] as usize].push.norm();
            *load = boundary::friction::relax_load(from.load[i], push, keep);
        });
    }
    let loads = &out.load;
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
            let k = rates.rank[i] as usize;
            let r = &match rates.older {
                Some((older, c)) => rates.rates[k].extrapolated(&older[i], c),
                None => rates.rates[k],
            };
            let material = &model.materials[from.material[i] as usize];
            let (sigma_at, v_at) = if full {
                (*sigma, *v)
            } else {
                (from.sigma[i], from.v[i])
            };
            let (dsigma, dlambda) = model.stress_rate(r, material, &sigma_at.tensor(), v_at.norm());
            let mut v_new = from.v[i] + r.acc * dt;
            let contact = rates.friction.zip(rates.contacts.get(k));
            if let Some((law, c)) = contact {
                let loaded = boundary::friction::loaded(&c.push, &loads[i]);
                // Out of contact (most particles) friction does nothing.
                if loaded != Vector::<D>::zeros() {
                    let law = rates
                        .friction_map
                        .map_or(law, |m| m.law_at(law, &from.x[i]));
                    let law = rates
                        .pore_pressure_ratio
                        .map_or(law, |r| law.with_pore_pressure_ratio(r));
                    let basal = match rates.bed_share {
                        Some(share) if c.basal > 0.0 => c.basal / share.at(&loaded.normalize()),
                        _ => 0.0,
                    };
                    v_new = law.slide(v_new, &loaded, (basal, from.rho[i]), dt);
                }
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
            let m = material.at_speed(v_new.norm());
            *rho = (from.rho[i] + r.drho * dt).max(min_density_ratio * m.density);
            let trial = from.sigma[i].add_scaled(&Sym3::from(&dsigma), dt);
            *sigma = Sym3::from(&m.admissible(&trial.tensor()));
            *adps = from.adps[i] + if full { dlambda * dt * inv_sqrt3 } else { 0.0 };
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rate that changes linearly in time, `r(t) = r0 + t r1`, for one
    /// particle.
    fn linear(t: Real) -> Rate<2> {
        Rate {
            drho: 3.0 - 2.0 * t,
            grad_v: nalgebra::Matrix2::new(1.0, t, -t, 2.0 + 5.0 * t),
            acc: Vector::<2>::new(-9.81 + t, 4.0 * t),
            neighbours: 7,
        }
    }

    /// The half step's prediction is the linear extrapolation of the last
    /// two evaluations to the step's start, so it is exact for rates
    /// linear in time whatever the steps (here a fresh evaluation at the
    /// start, then steps of 1e-3, 4e-4 and 2e-3 s), and none right after a
    /// fresh evaluation or once the predictor has forgotten.
    #[test]
    fn the_half_step_takes_the_rates_extrapolated_to_the_steps_start() {
        let mut p = Predictor::<2> {
            rank: vec![0],
            newer: Some(0.0),
            ..Default::default()
        };
        assert!(p.older(0.0).is_none(), "one evaluation, at the start");
        let mut t = 0.0;
        let mut last = linear(0.0);
        for dt in [1e-3, 4e-4, 2e-3] {
            p.keep_older(&[last]);
            let half = t + 0.5 * dt;
            last = linear(half);
            p.newer = Some(half);
            t += dt;
            let (older, c) = p.older(t).expect("two evaluations");
            let predicted = last.extrapolated(&older[0], c);
            let exact = linear(t);
            assert!((predicted.drho - exact.drho).abs() < 1e-12);
            assert!((predicted.grad_v - exact.grad_v).norm() < 1e-12);
            assert!((predicted.acc - exact.acc).norm() < 1e-12);
            assert_eq!(predicted.neighbours, 7);
        }
        p.forget();
        assert!(p.older(t).is_none());
    }
}
