//! What `talus check` reports: the case's particles, neighbours, time step
//! and an estimate of the run's steps and wall time (the scene's building,
//! steps timed for half a second, a frame and the final maps written), and
//! the memory a run takes, measured (`run_outputs`); nothing is written
//! into the case's folders.

use crate::output::{soil_rows, vtk};
use crate::report::Report;
use std::fmt;
use std::time::Instant;
use talus_sim::case::Case;
use talus_sim::case::FrameFormat;
use talus_sim::case::site::LayerStress;
use talus_sim::integrator::Integrator;
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::particles::ERODIBLE;
use talus_solver::space::{InDimension, Real, Vector, dispatch};

/// A case's plan: what it would run.
pub struct Plan {
    pub case: Case,
    pub soil: usize,
    pub boundary: usize,
    pub mean_neighbours: Real,
    pub h: Real,
    pub dt: Real,
    pub steps: u64,
    pub estimated_wall_s: Real,
    /// How many steps the wall time was estimated from.
    pub timed_steps: usize,
    pub estimated_memory_bytes: usize,
    pub threads: usize,
    /// A field case's release volume: by its thickness on the lattice, and in particles.
    pub release_volume: Option<(Real, Real)>,
    /// The erodible layer's volume in particles, where the case has one.
    pub erodible_volume: Option<Real>,
    /// The layer in particles by plan column: its median thickness in
    /// spacings, and for a layer built with the case's initial stress the
    /// share of its particles in columns thinner than `RESOLVED_LAYER`.
    pub erodible_spacings: Option<(usize, Option<Real>)>,
    /// A layer taken by the growth rate: its volume over the columns.
    pub thin_layer_volume: Option<Real>,
}

impl Plan {
    /// Builds the particles and times a few steps, without writing anything.
    pub fn of(case: &Case) -> Result<Plan, String> {
        struct Of<'a>(&'a Case);
        impl InDimension for Of<'_> {
            type Output = Result<Plan, String>;
            fn call<const D: usize>(self) -> Self::Output {
                plan::<D>(self.0)
            }
        }
        dispatch(case.dimension, Of(case))
    }
}

fn plan<const D: usize>(case: &Case) -> Result<Plan, String> {
    let start = Instant::now();
    let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case)?);
    let mut integrator = Integrator::new(&sim);
    let mut report = Report::new(&sim);
    let setup_s = start.elapsed().as_secs_f64();
    // One step to warm up (thread pool, first allocations), then three,
    // each with the report's maps taken as a run takes them: a fixed count,
    // so that what the check prints after them (the volumes) does not
    // depend on the machine's speed.
    for _ in 0..=FIXED_STEPS {
        let _ = integrator.step(&mut sim);
        report.update(&sim);
    }
    let mut plan = Plan {
        case: case.clone(),
        soil: sim.soil.len(),
        boundary: sim.boundary_count(),
        mean_neighbours: integrator.mean_neighbours(&sim),
        h: sim.kernel.h(),
        dt: sim.dt,
        steps: (case.time.end / sim.dt).ceil() as u64,
        estimated_wall_s: 0.0,
        timed_steps: 0,
        estimated_memory_bytes: 0,
        threads: rayon::current_num_threads(),
        release_volume: sim.site.as_ref().map(|s| {
            (
                s.map.release_volume,
                sim.soil_volume() - sim.erodible_volume(),
            )
        }),
        erodible_volume: case
            .erodible()
            .filter(|_| sim.entrainment.is_none())
            .map(|_| sim.erodible_volume()),
        erodible_spacings: layer_spacings(&sim),
        thin_layer_volume: sim.entrainment.as_ref().map(|e| e.layer_volume()),
    };
    let (per_step, timed, build_s) = time_steps(&mut integrator, &mut sim, &mut report);
    let (memory, outputs_s) = run_outputs(&sim, &report);
    let flow = Flow::of(&sim, plan.dt);
    plan.steps = (plan.steps as Real * flow.more_steps).ceil() as u64;
    plan.estimated_wall_s =
        setup_s + per_step * plan.steps as Real + build_s * flow.builds + outputs_s;
    plan.timed_steps = timed;
    plan.estimated_memory_bytes = memory;
    Ok(plan)
}

/// What flowing adds to a run, a priori: its fastest particle moves at
/// about `SPEED_OF_DROP sqrt(2 g H)` on average over the run, H the
/// case's drop (the soil's top above the boundary's lowest point, along
/// gravity), which shortens the steps (`dt = cfl h/(c + v)`) and rebuilds
/// the neighbour lists each time it has moved half their skin.
struct Flow {
    /// The steps over those at the rest time step.
    more_steps: Real,
    /// The lists' builds over the run.
    builds: Real,
}

/// The fastest particle's mean speed over a run over the free-fall speed
/// of its drop, measured from the step counts and list builds of the runs
/// it estimates (this VM, 2026-12-24): 0.20 over the Bui collapse at dx
/// 5 mm (1 s; 249 builds in 17,983 steps), 0.19 and 0.30 over the Frank
/// Slide at dx 40 m (150 s) with Voellmy and Coulomb friction (2,996 and
/// 3,145 steps where the rest step gives 2,608 and 2,583).
const SPEED_OF_DROP: Real = 0.2;

impl Flow {
    /// The flow of `sim`, whose time step at rest is `dt`.
    fn of<const D: usize>(sim: &Simulation<D>, dt: Real) -> Flow {
        let g = sim.case().gravity::<D>();
        if g.norm() == 0.0 {
            return Flow {
                more_steps: 1.0,
                builds: 0.0,
            };
        }
        let down = g.normalize();
        let depth = |x: Vector<D>| x.dot(&down);
        let top = sim
            .soil
            .x
            .iter()
            .map(|&x| depth(x))
            .fold(Real::INFINITY, Real::min);
        let bottom = sim
            .boundary()
            .map(depth)
            .fold(Real::NEG_INFINITY, Real::max);
        let drop = (bottom - top).max(0.0);
        let speed = SPEED_OF_DROP * (2.0 * g.norm() * drop).sqrt();
        let c = sim
            .materials
            .iter()
            .map(|m| m.sound_speed)
            .fold(0.0, Real::max);
        let skin = sim.list_reach() - sim.kernel.support();
        let by_speed = sim.case().time.cfl * sim.kernel.h() / (c + speed);
        Flow {
            more_steps: (dt / by_speed).max(1.0),
            builds: speed * sim.case().time.end / (0.5 * skin).max(Real::MIN_POSITIVE),
        }
    }
}

/// The steps taken before the timed ones (`plan`).
const FIXED_STEPS: usize = 3;

/// How long the check times steps for, s: a step of a small case takes
/// well under a millisecond, and three of them read 6 to 69 s for a Bui
/// run of 12 s (a thread woken late, another process on the core).
const TIMING_S: Real = 2.0;

/// Steps `sim` as a run does, for at least `TIMING_S` and three steps
/// (or to the case's end), then builds the neighbour lists once: the mean
/// wall time of a step without the lists' builds, how many steps were
/// timed, and the wall time of a build. The builds are counted apart: a
/// flow rebuilds them as it moves (`Flow`), and the timed steps fall at
/// rest or in the fastest flow, depending on the case.
fn time_steps<const D: usize>(
    integrator: &mut Integrator<D>,
    sim: &mut Simulation<D>,
    report: &mut Report,
) -> (Real, usize, Real) {
    let end = sim.case().time.end;
    let builds = integrator.neighbour_builds();
    let start = Instant::now();
    let mut timed = 0;
    while timed < 3 || (start.elapsed().as_secs_f64() < TIMING_S && sim.time < end) {
        let _ = integrator.step(sim);
        report.update(sim);
        timed += 1;
    }
    let steps_s = start.elapsed().as_secs_f64();
    let built = (integrator.neighbour_builds() - builds) as Real;
    let start = Instant::now();
    integrator.build_lists(sim);
    let build_s = start.elapsed().as_secs_f64();
    let per_step = (steps_s - built * build_s).max(0.5 * steps_s) / timed as Real;
    (per_step, timed, build_s)
}

/// What a run of `sim` holds and spends beyond its steps, measured in this
/// process: the most memory (the scene built, the lists and buffers of the
/// steps, the report's maps, which `plan` has made, a checkpoint's copy of
/// the soil and the maps and its bytes, and the maps and pictures the run
/// ends with), and the wall time of its outputs (a frame of the soil
/// written, times the frames the case writes, and the final maps and
/// pictures), s. Written into a folder of the system's temporary
/// directory, removed. The animation, drawn from the frames at the end, is
/// not in the time (Frank Slide at dx 40 m: 1.0 s for 77 frames).
fn run_outputs<const D: usize>(sim: &Simulation<D>, report: &Report) -> (usize, Real) {
    let copy = (sim.soil.clone(), report.clone());
    let bytes = postcard::to_stdvec(&copy).unwrap_or_default();
    drop((copy, bytes));
    let dir = std::env::temp_dir().join(format!("talus-check-{}", std::process::id()));
    let mut seconds = 0.0;
    if std::fs::create_dir_all(&dir).is_ok() {
        let case = sim.case();
        let frames = match case.output.frames {
            FrameFormat::None => 0.0,
            _ => (case.time.end / case.time.output_interval).floor() + 1.0,
        };
        let start = Instant::now();
        let _ = vtk::write_vtu(&dir.join("frame.vtu"), || soil_rows(&sim.soil));
        seconds += frames * start.elapsed().as_secs_f64();
        let start = Instant::now();
        let _ = report.finish(sim, &dir, &[]);
        seconds += start.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&dir);
    }
    (crate::run::peak_rss() as usize, seconds)
}

/// How many spacings thick a layer built with the case's initial stress
/// (`erodible.stress = "initial_stress"`) must be to hold on a slope below
/// its material's critical angle: on the Mangeney incline such a layer of
/// two spacings creeps at 19 degrees (its top row, barely confined, slides
/// on the row below), one of three fails at 22, one of four holds at both
/// (docs/validation.md, "a layer alone on the incline"; measured with the
/// two-evaluation midpoint step: with one evaluation a step the layer of
/// two holds at 19 and 22 degrees and fails at 23.5). A layer built at
/// rest (the default) holds from one spacing (tests/erosion.rs).
pub const RESOLVED_LAYER: usize = 4;

/// The erodible layer's particles counted by plan column of dx (where they
/// lay): the median count, and for a layer built with the case's initial
/// stress the share of the particles in columns of fewer than
/// `RESOLVED_LAYER`. None without a layer in particles (a growth rate's
/// particles, made during the timed steps, are not one).
fn layer_spacings<const D: usize>(sim: &Simulation<D>) -> Option<(usize, Option<Real>)> {
    if sim.entrainment.is_some() {
        return None;
    }
    let dx = sim.case().resolution.dx;
    let mut columns = std::collections::BTreeMap::<[i64; 2], usize>::new();
    for (x, _) in (sim.soil.x0.iter().zip(&sim.soil.material)).filter(|(_, k)| **k == ERODIBLE) {
        let cell = |a: usize| (x[a] / dx).floor() as i64;
        *columns
            .entry([cell(0), if D == 3 { cell(1) } else { 0 }])
            .or_default() += 1;
    }
    let mut counts: Vec<usize> = columns.into_values().collect();
    counts.sort_unstable();
    let median = *counts.get(counts.len() / 2)?;
    let thin: usize = counts.iter().filter(|&&n| n < RESOLVED_LAYER).sum();
    let geostatic = sim.case().erodible().map(|e| e.stress) == Some(LayerStress::InitialStress);
    let share = thin as Real / counts.iter().sum::<usize>() as Real;
    Some((median, geostatic.then_some(share)))
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let case = &self.case;
        writeln!(
            f,
            "  case {} ({}D), kernel {:?}, h = {:.4e} m (h/dx = {}), Drucker-Prager fit {:?}",
            case.name,
            case.dimension,
            case.numerics.kernel,
            self.h,
            case.resolution.h_over_dx,
            case.numerics.dp_fit.expect("resolved")
        )?;
        writeln!(
            f,
            "  particles: {} soil, {} boundary; {:.1} neighbours per soil particle",
            self.soil, self.boundary, self.mean_neighbours
        )?;
        if let Some((sampled, particles)) = self.release_volume {
            writeln!(
                f,
                "  release: {particles:.4e} m^{d} in particles, {sampled:.4e} m^{d} by the release's thickness on the lattice",
                d = case.dimension
            )?;
        }
        if let Some(v) = self.erodible_volume {
            writeln!(
                f,
                "  erodible layer: {v:.4e} m^{d} in particles",
                d = case.dimension
            )?;
        }
        if let Some((median, thin)) = self.erodible_spacings {
            write!(f, "    {median} spacings thick (median over its columns)")?;
            match thin {
                Some(thin) => writeln!(
                    f,
                    ", {:.0} % of it in columns of fewer than {RESOLVED_LAYER}",
                    100.0 * thin
                )?,
                None => writeln!(f, ", at rest on its slope")?,
            }
            if thin.is_some_and(|thin| thin > 0.5) {
                writeln!(
                    f,
                    "    note: a layer under {RESOLVED_LAYER} spacings built with the case's initial stress creeps or fails \
                     on slopes below its material's angle (docs/validation.md): build it at rest (erodible.stress = \"rest\"), \
                     refine resolution.dx or take it by erodible.growth_rate"
                )?;
            }
        }
        if let Some(v) = self.thin_layer_volume {
            writeln!(
                f,
                "  erodible layer: {v:.4e} m^{d}, taken by the growth rate",
                d = case.dimension
            )?;
        }
        writeln!(
            f,
            "  time step {:.3e} s at rest -> about {} steps to t = {} s (the flow's speed shortens them)",
            self.dt, self.steps, case.time.end
        )?;
        write!(
            f,
            "  estimated wall time {:.*} s on {} threads (the scene, {} timed steps at rest, the frames and the final maps; \
             the animation not in it), memory about {:.1} MiB (measured: the scene, the steps, a checkpoint and the \
             final maps)",
            if self.estimated_wall_s < 100.0 { 1 } else { 0 },
            self.estimated_wall_s,
            self.threads,
            self.timed_steps,
            self.estimated_memory_bytes as f64 / 1048576.0
        )
    }
}
