//! A simulation: the particles of a case (its scene), the materials its
//! stages have made current, and the clock. The case is read and completed
//! once with what only its scene tells (the basal friction's load time),
//! never changed after; the `integrator` advances the simulation.

use crate::case::{Case, Setup};
use crate::entrainment::{Base, Entrainment};
use crate::scene::{Scene, Site, tank};
use crate::stages::Stages;
use talus_solver::boundary::{WallCondition, Walls};
use talus_solver::kernel::Kernel;
use talus_solver::material::DruckerPrager;
use talus_solver::neighbours::{CellList, NeighbourList};
use talus_solver::particles::{ERODIBLE, Soil};
use talus_solver::space::{Real, Vector};

pub struct Simulation<const D: usize> {
    case: Case,
    pub soil: Soil<D>,
    /// The boundary particles: a tank's walls in cell order (a soil
    /// particle's boundary neighbours sit together in memory); the part of
    /// a field case's terrain held near the flow, by tiles
    /// (`scene::layer::TerrainParticles`).
    pub walls: Walls<D>,
    /// The stages and the material they have made current.
    pub stages: Stages,
    /// The constants of the current materials.
    pub materials: Vec<DruckerPrager>,
    pub kernel: Kernel,
    pub time: Real,
    pub steps: u64,
    /// The last time step taken.
    pub dt: Real,
    /// The box the soil must stay in.
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    /// A field case's site (the bed of the terrain contact and the hazard
    /// maps' grid); None for a tank.
    pub site: Option<Site<D>>,
    /// Volume of the soil that left the terrain (field cases), m^3.
    pub lost_volume: Real,
    /// A thin erodible layer taken by the growth rate (`erodible.growth_rate`).
    pub entrainment: Option<Entrainment>,
}

impl<const D: usize> Simulation<D> {
    /// A simulation of `case` from its `scene` at t = 0.
    pub fn new(case: Case, scene: Scene<D>) -> Self {
        assert_eq!(
            case.dimension, D,
            "case dimension and solver dimension differ"
        );
        let h = case.resolution.h_over_dx * case.resolution.dx;
        let kernel = Kernel::new(case.numerics.kernel, h, D);
        let stages = Stages::new(&case);
        // A field case's layer spans its box, a tank's its floor.
        let plan = match case.setup() {
            Setup::Tank { domain, .. } => (Vector::zeros(), tank::interior::<D>(domain)),
            Setup::Field { .. } => (scene.lo, scene.hi),
        };
        let base = Base::of(scene.site.as_ref(), &case);
        let entrainment = Entrainment::new(&case, base, (&plan.0, &plan.1), scene.soil.len());
        let mut sim = Self {
            materials: std::iter::once(stages.current().clone())
                .chain(case.erodible_material())
                .map(|m| DruckerPrager::new(&m, dp_fit(&case)))
                .collect(),
            stages,
            soil: scene.soil,
            walls: Walls::default(),
            kernel,
            time: 0.0,
            steps: 0,
            dt: 0.0,
            lo: scene.lo,
            hi: scene.hi,
            site: scene.site,
            lost_volume: 0.0,
            entrainment,
            case,
        };
        let mut cells = sim.cell_list();
        cells.build(&scene.walls.x);
        sim.walls = scene.walls.permuted(cells.order());
        let reach = sim.list_reach();
        if let Some(site) = &mut sim.site {
            site.cover(&sim.soil.x, reach, &mut sim.walls);
        }
        if sim.friction_walls() {
            let auto = sim.default_load_time();
            sim.case.boundary.load_time.get_or_insert(auto);
        }
        sim
    }

    /// The default `boundary.load_time`: two crossings of the thickest
    /// initial soil column (the most particles stacked over one plan cell
    /// of side dx, times dx) at the slowest material's P-wave speed, the
    /// time over which the column's normal stress settles to its weight
    /// (`boundary::friction`).
    fn default_load_time(&self) -> Real {
        let dx = self.case.resolution.dx;
        let mut columns = std::collections::HashMap::<[i64; 2], u32>::new();
        for x in &self.soil.x {
            let mut plan = [0i64; 2];
            for a in 0..D - 1 {
                plan[a] = (x[a] / dx).floor() as i64;
            }
            *columns.entry(plan).or_default() += 1;
        }
        let thickest = columns.values().copied().max().unwrap_or(1) as Real * dx;
        let slowest = self
            .materials
            .iter()
            .map(|m| m.sound_speed)
            .fold(Real::INFINITY, Real::min);
        2.0 * thickest / slowest
    }

    /// A simulation continued from a saved state: the soil, the clock, the
    /// number of stages applied and the entrainment's layer. Fails when the
    /// soil or the stages do not fit the case (a checkpoint of another
    /// version).
    pub fn restore(
        case: Case,
        scene: Scene<D>,
        soil: Soil<D>,
        (time, steps): (Real, u64),
        stages_applied: usize,
        entrainment: Option<Entrainment>,
    ) -> Result<Self, String> {
        let mut sim = Self::new(case, scene);
        if sim.entrainment.is_some() != entrainment.is_some() {
            return Err("the checkpoint's erodible layer does not fit its case".into());
        }
        // A field case may have lost particles off its terrain, and made
        // some of its layer (`entrainment`).
        let fits = soil.len() == sim.soil.len()
            || (sim.site.is_some() && soil.len() < sim.soil.len())
            || entrainment.is_some();
        if !fits {
            return Err(format!(
                "the checkpoint holds {} soil particles where its case builds {}",
                soil.len(),
                sim.soil.len()
            ));
        }
        sim.stages = Stages::restored(&sim.case, stages_applied)?;
        sim.materials[0] = DruckerPrager::new(sim.stages.current(), dp_fit(&sim.case));
        sim.soil = soil;
        sim.time = time;
        sim.steps = steps;
        sim.entrainment = entrainment;
        Ok(sim)
    }

    /// The case, as validated.
    pub fn case(&self) -> &Case {
        &self.case
    }

    /// An empty cell list over the simulation's box, with the kernel's
    /// support as its cell size (periodic along a periodic x).
    pub fn cell_list(&self) -> CellList<D> {
        self.cell_list_reaching(self.kernel.support())
    }

    /// A cell list over the box that finds the particles within `radius`
    /// (periodic along x where the case is).
    fn cell_list_reaching(&self, radius: Real) -> CellList<D> {
        let grid = CellList::new(self.lo, self.hi, radius);
        match self.case.period() {
            Some(length) => grid.periodic_along_x(length, radius),
            None => grid,
        }
    }

    /// Whether a wall or the terrain has the friction condition.
    pub fn friction_walls(&self) -> bool {
        let friction = WallCondition::Friction;
        self.walls.condition.contains(&friction)
            || self
                .site
                .as_ref()
                .is_some_and(|s| s.terrain.condition() == friction)
    }

    /// How many boundary particles the case has: its walls, or its whole
    /// terrain (of which `walls` holds the part near the flow).
    pub fn boundary_count(&self) -> usize {
        match &self.site {
            Some(site) => site.terrain.count(),
            None => self.walls.len(),
        }
    }

    /// The most boundary particles held at once: the walls, or the most of
    /// the terrain held near the flow.
    pub fn boundary_held(&self) -> usize {
        match &self.site {
            Some(site) => site.terrain.peak,
            None => self.walls.len(),
        }
    }

    /// The positions of the case's boundary particles: its walls, or its
    /// whole terrain (made as they are read).
    pub fn boundary(&self) -> Box<dyn Iterator<Item = Vector<D>> + '_> {
        match &self.site {
            Some(site) => Box::new(site.terrain.all(&site.bed)),
            None => Box::new(self.walls.x.iter().copied()),
        }
    }

    /// What the neighbour lists hold: the support plus their skin.
    pub fn list_reach(&self) -> Real {
        let support = self.kernel.support();
        support + NeighbourList::<D>::skin(support, self.case.period())
    }

    /// The soil's neighbour lists, not yet built, with the skin
    /// `NeighbourList::skin` allows, and the cell list of the wall
    /// particles at `walls` they are built from (built, as walls do not
    /// move). The terrain's cells keep the box's axes (`CellList::in_box_axes`):
    /// which of its particles are held changes with the flow, and the
    /// order a soil particle meets them in must not.
    pub fn neighbour_lists(&self, walls: &[Vector<D>]) -> (NeighbourList<D>, CellList<D>) {
        let support = self.kernel.support();
        let reach = self.list_reach();
        let mut wall_cells = self.cell_list_reaching(reach);
        if self.site.is_some() {
            wall_cells = wall_cells.in_box_axes();
        }
        wall_cells.build(walls);
        let list = NeighbourList::new(self.cell_list_reaching(reach), support, reach - support);
        (list, wall_cells)
    }

    /// Applies every stage whose time has come (docs/PHYSICS.md section 6).
    pub fn apply_stages(&mut self) {
        if self.stages.apply_due(self.time) {
            self.materials[0] = DruckerPrager::new(self.stages.current(), dp_fit(&self.case));
        }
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

    /// Volume of the soil of an erodible layer (`ERODIBLE`), `sum m/rho`.
    pub fn erodible_volume(&self) -> Real {
        (0..self.soil.len())
            .filter(|&i| self.soil.material[i] == ERODIBLE)
            .map(|i| self.soil.mass[i] / self.soil.rho[i])
            .sum()
    }

    /// Volume at the bulk density of the erodible layer's particles that
    /// are part of the flow (`in_flow`): what the flow has entrained.
    pub fn entrained_volume(&self) -> Real {
        (0..self.soil.len())
            .filter(|&i| self.soil.material[i] == ERODIBLE && self.in_flow(i))
            .map(|i| self.soil.mass[i] / self.materials[ERODIBLE as usize].density)
            .fold(0.0, |a, b| a + b)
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

    /// Whether soil particle `i` is part of the flow: released, or of an
    /// erodible layer (`ERODIBLE`) and moved more than a spacing from where
    /// it lay (entrained), or made by the growth rate (`entrainment`). The
    /// rest of the layer is ground, not flow: the hazard maps, the front
    /// and the mean speed leave it out.
    pub fn in_flow(&self, i: usize) -> bool {
        self.soil.material[i] != ERODIBLE
            || self.entrainment.is_some()
            || (self.soil.x[i] - self.soil.x0[i]).norm() > self.case.resolution.dx
    }

    /// At a step's start: the particles a thin layer owes (`entrainment`,
    /// eroded by `integrator::erode` after the step before), made at rest
    /// on its base. How many were made.
    pub fn make_entrained(&mut self) -> usize {
        let Some(layer) = &mut self.entrainment else {
            return 0;
        };
        let base = Base::of(self.site.as_ref(), &self.case);
        let densities: Vec<Real> = self.materials.iter().map(|m| m.density).collect();
        layer.make_owed(&mut self.soil, base, &densities)
    }

    /// Mean speed of the flow's particles (`in_flow`), m/s.
    pub fn mean_speed(&self) -> Real {
        let (n, sum) = (0..self.soil.len())
            .filter(|&i| self.in_flow(i))
            .fold((0usize, 0.0), |(n, s), i| {
                (n + 1, s + self.soil.v[i].norm())
            });
        sum / n.max(1) as Real
    }

    /// Volume (at the bulk density, as the hazard maps count it) of the soil
    /// moving faster than `speed`.
    pub fn moving_volume(&self, speed: Real) -> Real {
        (0..self.soil.len())
            .filter(|&i| self.soil.v[i].norm() > speed)
            .map(|i| self.soil.mass[i] / self.materials[self.soil.material[i] as usize].density)
            .sum()
    }

    /// The largest horizontal distance of a particle of the flow from the plan
    /// point of `from` (x, y, z; y ignored in 2D).
    pub fn travel(&self, from: [Real; 3]) -> Real {
        (0..self.soil.len())
            .filter(|&i| self.in_flow(i))
            .map(|i| &self.soil.x[i])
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
}

/// The case's Drucker-Prager fit (resolved at validation).
fn dp_fit(case: &Case) -> talus_solver::material::DpFit {
    case.numerics.dp_fit.expect("resolved")
}
