//! A simulation: the particles of a case, its materials and numerics, and the
//! clock. Built from a `Case`, advanced by the integrator.

use crate::boundary::{WallCondition, Walls};
use crate::case::{Case, geometry};
use crate::dissipation::Viscosity;
use crate::kernel::Kernel;
use crate::material::DruckerPrager;
use crate::neighbours::CellList;
use crate::particles::{Soil, State};
use crate::physics::{Model, Rate, Scratch};
use crate::space::{Real, Vector};
use crate::terrain::site::{self, Bed, Map};

pub struct Simulation<const D: usize> {
    pub case: Case,
    pub soil: Soil<D>,
    pub walls: Walls<D>,
    /// Current material constants (stages replace them).
    pub materials: Vec<DruckerPrager>,
    pub kernel: Kernel,
    pub time: Real,
    pub steps: u64,
    /// The last time step taken.
    pub dt: Real,
    /// Index of the next stage to apply.
    pub(crate) next_stage: usize,
    pub(crate) lo: Vector<D>,
    pub(crate) hi: Vector<D>,
    pub(crate) soil_cells: CellList<D>,
    pub(crate) wall_cells: CellList<D>,
    /// The state being computed (the half step, then the next step).
    pub(crate) scratch: State<D>,
    /// Scratch space of the reordering.
    seen: Vec<bool>,
    pub(crate) rates: Vec<Rate<D>>,
    /// The friction walls' push on each soil particle (`boundary`); empty
    /// when no wall has the friction condition.
    pub(crate) pushes: Vec<Vector<D>>,
    /// Scratch space of the pair sums.
    pub(crate) scratch_space: Scratch<D>,
    /// Steps between reorderings of the soil by cell (None: never; for the
    /// benchmark that measures what reordering buys).
    pub reorder_interval: Option<u64>,
    /// A field case's grid and source (for the hazard outputs).
    pub map: Option<Map>,
    /// Volume of the soil that left the terrain (field cases), m^3.
    pub lost_volume: Real,
    /// A field case's terrain surface (for the terrain contact).
    pub(crate) bed: Option<Bed<D>>,
}

/// Steps between reorderings of the soil by cell: often enough that
/// neighbours stay close in memory as the flow mixes, rarely enough that the
/// copy costs nothing measurable (`talus bench`).
const REORDER_INTERVAL: u64 = 10;

impl<const D: usize> Simulation<D> {
    /// Builds the particles of a case: a column in its tank, or a field
    /// case's release on its terrain (which reads the case's rasters: the
    /// error names the key, the file and the problem).
    pub fn new(case: Case) -> Result<Self, String> {
        assert_eq!(
            case.dimension, D,
            "case dimension and solver dimension differ"
        );
        let (soil, walls, (lo, hi), map, bed) = if case.is_field() {
            let site = site::build::<D>(&case)?;
            let (lo, hi) = (site.lo, site.hi);
            (
                site.soil,
                site.walls,
                (lo, hi),
                Some(site.map),
                Some(site.bed),
            )
        } else {
            (
                geometry::soil::<D>(&case),
                geometry::walls::<D>(&case),
                geometry::domain_box::<D>(&case),
                None,
                None,
            )
        };
        let h = case.resolution.h_over_dx * case.resolution.dx;
        let kernel = Kernel::new(case.numerics.kernel, h, D);
        let cells = || {
            let grid = CellList::new(lo, hi, kernel.support());
            match case.period() {
                Some(length) => grid.periodic_along_x(length, kernel.support()),
                None => grid,
            }
        };
        let fit = case.numerics.dp_fit.expect("resolved");
        let materials = vec![DruckerPrager::new(&case.material, fit)];
        let n = soil.len();
        let mut sim = Self {
            soil_cells: cells(),
            wall_cells: cells(),
            scratch: soil.state.clone(),
            seen: Vec::new(),
            rates: vec![Rate::default(); n],
            pushes: Vec::new(),
            scratch_space: Scratch::default(),
            reorder_interval: Some(REORDER_INTERVAL),
            case,
            soil,
            walls: Walls::default(),
            materials,
            kernel,
            time: 0.0,
            steps: 0,
            dt: 0.0,
            next_stage: 0,
            lo,
            hi,
            map,
            bed,
            lost_volume: 0.0,
        };
        sim.set_walls(walls);
        Ok(sim)
    }

    /// A simulation continued from a saved state: the case (with its stages
    /// applied up to `next_stage`), the soil, the clock.
    /// Fails when the soil does not fit the case (a checkpoint of another version).
    pub fn restore(
        case: Case,
        soil: Soil<D>,
        time: Real,
        steps: u64,
        next_stage: usize,
    ) -> Result<Self, String> {
        let mut sim = Self::new(case)?;
        // A field case may have lost particles off its terrain.
        let fits =
            soil.len() == sim.soil.len() || (sim.map.is_some() && soil.len() < sim.soil.len());
        if !fits {
            return Err(format!(
                "the checkpoint holds {} soil particles where its case builds {}",
                soil.len(),
                sim.soil.len()
            ));
        }
        sim.scratch = soil.state.clone();
        sim.rates.truncate(soil.len());
        if !sim.pushes.is_empty() {
            sim.pushes.truncate(soil.len());
        }
        sim.soil = soil;
        sim.time = time;
        sim.steps = steps;
        sim.next_stage = next_stage;
        Ok(sim)
    }

    /// Replaces the boundary particles (and their cell list), stored in cell
    /// order so that a soil particle's boundary neighbours sit together.
    pub fn set_walls(&mut self, walls: Walls<D>) {
        self.wall_cells.build(&walls.x);
        self.walls = walls.permuted(self.wall_cells.order());
        self.wall_cells.build(&self.walls.x);
        self.wall_cells.mark_reach();
        let friction = self.walls.condition.contains(&WallCondition::Friction);
        self.pushes = vec![Vector::<D>::zeros(); if friction { self.soil.len() } else { 0 }];
    }

    /// Stores the soil in cell order when the step count is due: the pair
    /// loops then read neighbours from nearby memory however far the flow has
    /// mixed (`talus bench` measures a shuffled block 2.6x slower without it).
    pub(crate) fn reorder_when_due(&mut self) {
        if self
            .reorder_interval
            .is_none_or(|k| !self.steps.is_multiple_of(k))
        {
            return;
        }
        self.soil_cells.build(&self.soil.x);
        // The scratch state is rewritten from the soil before it is read.
        self.soil.permute(self.soil_cells.order(), &mut self.seen);
    }

    /// The physics of a case's current materials (an associated function, so
    /// that it borrows only what it reads).
    pub(crate) fn model<'a>(
        case: &Case,
        kernel: Kernel,
        materials: &'a [DruckerPrager],
    ) -> Model<'a, D> {
        Model {
            kernel,
            materials,
            gravity: case.gravity::<D>(),
            artificial_stress: case.numerics.artificial_stress,
            inv_w_dx: 1.0 / kernel.w(case.resolution.dx),
            viscosity: Viscosity::of(materials),
            dissipation: case.dissipation,
        }
    }

    /// Applies every stage whose time has come (PHYSICS.md section 6).
    pub fn apply_stages(&mut self) {
        let fit = self.case.numerics.dp_fit.expect("resolved");
        while let Some(stage) = self.case.stages.get(self.next_stage) {
            if stage.time > self.time {
                break;
            }
            let params = stage.apply(&self.case.material);
            self.case.material = params.clone();
            self.materials[0] = DruckerPrager::new(&params, fit);
            self.next_stage += 1;
        }
    }

    /// The time of the next stage, if any (the integrator does not step past it).
    pub fn next_stage_time(&self) -> Option<Real> {
        self.case.stages.get(self.next_stage).map(|s| s.time)
    }

    /// Total kinetic energy of the soil, J (per metre of width in 2D).
    pub fn kinetic_energy(&self) -> Real {
        self.soil
            .v
            .iter()
            .zip(&self.soil.mass)
            .map(|(v, m)| 0.5 * m * v.norm_squared())
            .sum()
    }

    /// Volume of the soil, `sum m/rho`, m^3 (m^2 in 2D).
    pub fn soil_volume(&self) -> Real {
        self.soil
            .mass
            .iter()
            .zip(&self.soil.rho)
            .map(|(m, r)| m / r)
            .sum()
    }

    /// The bulk density of each material, kg/m^3.
    pub fn densities(&self) -> Vec<Real> {
        self.materials.iter().map(|m| m.density).collect()
    }

    /// Volume of the soil at its initial density, `sum m/rho_0`.
    pub fn initial_volume(&self) -> Real {
        self.soil
            .mass
            .iter()
            .zip(&self.soil.material)
            .map(|(m, k)| m / self.materials[*k as usize].density)
            .sum()
    }

    /// Mean soil speed, m/s.
    pub fn mean_speed(&self) -> Real {
        let n = self.soil.len().max(1) as Real;
        self.soil.v.iter().map(|v| v.norm()).sum::<Real>() / n
    }

    /// Volume (at the bulk density, as the hazard maps count it) of the soil
    /// moving faster than `speed`.
    pub fn moving_volume(&self, speed: Real) -> Real {
        (0..self.soil.len())
            .filter(|&i| self.soil.v[i].norm() > speed)
            .map(|i| self.soil.mass[i] / self.materials[self.soil.material[i] as usize].density)
            .sum()
    }

    /// The largest horizontal distance of a soil particle from the plan
    /// point of `from` (x, y, z; y ignored in 2D).
    pub fn travel(&self, from: [Real; 3]) -> Real {
        self.soil
            .x
            .iter()
            .map(|x| {
                let dy = if D == 3 { x[1] - from[1] } else { 0.0 };
                (x[0] - from[0]).hypot(dy)
            })
            .fold(0.0, Real::max)
    }

    /// Largest soil speed, m/s.
    pub fn max_speed(&self) -> Real {
        self.soil.v.iter().map(|v| v.norm()).fold(0.0, Real::max)
    }

    /// Total momentum of the soil.
    pub fn momentum(&self) -> Vector<D> {
        self.soil
            .v
            .iter()
            .zip(&self.soil.mass)
            .map(|(v, m)| v * *m)
            .sum()
    }

    /// Mean number of neighbours (soil and boundary) within the kernel support of a soil particle.
    pub fn mean_neighbours(&mut self) -> Real {
        self.soil_cells.build(&self.soil.x);
        let r2 = self.kernel.support().powi(2);
        let mut count = 0usize;
        for xi in &self.soil.x {
            self.soil_cells.for_each_image(xi, |j, xi| {
                let d = (xi - self.soil.x[j]).norm_squared();
                count += (d < r2 && d > 0.0) as usize;
            });
            self.wall_cells.for_each_image(xi, |j, xi| {
                count += ((xi - self.walls.x[j]).norm_squared() < r2) as usize;
            });
        }
        count as Real / self.soil.len().max(1) as Real
    }
}
