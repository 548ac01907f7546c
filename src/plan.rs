//! What `talus check` reports: the case's particles, neighbours, time step
//! and an estimate of the run's steps and wall time, from a few timed
//! steps, and the memory a run takes, measured (`run_memory`); nothing is
//! written into the case's folders.

use crate::case::Case;
use crate::integrator::Integrator;
use crate::report::Report;
use crate::scene::Scene;
use crate::simulation::{ERODIBLE, Simulation};
use crate::space::{InDimension, Real, dispatch};
use std::fmt;
use std::time::Instant;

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
    /// spacings, and the share of its particles in columns thinner than
    /// `RESOLVED_LAYER`.
    pub erodible_spacings: Option<(usize, Real)>,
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
    let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case)?);
    let mut integrator = Integrator::new(&sim);
    let mut report = Report::new(&sim);
    // One step to warm up (thread pool, first allocations), then three
    // timed, each with the report's maps taken as a run takes them (a
    // fixed count: what the check prints after them, the volumes, must
    // not depend on the machine's speed).
    let _ = integrator.step(&mut sim);
    report.update(&sim);
    let start = Instant::now();
    let timed = 3;
    for _ in 0..timed {
        let _ = integrator.step(&mut sim);
        report.update(&sim);
    }
    let per_step = start.elapsed().as_secs_f64() / timed as Real;
    let dt = sim.dt;
    let steps = (case.time.end / dt).ceil() as u64;
    let memory = run_memory(&sim, &report);
    Ok(Plan {
        case: case.clone(),
        soil: sim.soil.len(),
        boundary: sim.boundary_count(),
        mean_neighbours: integrator.mean_neighbours(&sim),
        h: sim.kernel.h(),
        dt,
        steps,
        estimated_wall_s: per_step * steps as Real,
        timed_steps: timed,
        estimated_memory_bytes: memory,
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
    })
}

/// The most memory a run of `sim` holds, measured in this process: the
/// scene built, the lists and buffers of the steps, the report's maps
/// (`Plan::of` has made them), a checkpoint's copy of the soil and the
/// maps and its bytes, and the maps and pictures the run ends with
/// (written into a folder of the system's temporary directory, removed).
fn run_memory<const D: usize>(sim: &Simulation<D>, report: &Report) -> usize {
    let copy = (sim.soil.clone(), report.clone());
    let bytes = postcard::to_stdvec(&copy).unwrap_or_default();
    drop((copy, bytes));
    let dir = std::env::temp_dir().join(format!("talus-check-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = report.finish(sim, &dir, &[]);
        let _ = std::fs::remove_dir_all(&dir);
    }
    crate::bench::peak_rss() as usize
}

/// How many spacings thick a layer of particles must be to hold on a
/// slope below its material's critical angle: on the Mangeney incline a
/// layer of two spacings creeps at 19 degrees (its top row, barely
/// confined, slides on the row below), one of three fails at 22, one of
/// four holds at both (docs/validation.md, "a layer alone on the incline").
pub const RESOLVED_LAYER: usize = 4;

/// The erodible layer's particles counted by plan column of dx (where they
/// lay): the median count, and the share of the particles in columns of
/// fewer than `RESOLVED_LAYER`. None without a layer in particles (a
/// growth rate's particles, made during the timed steps, are not one).
fn layer_spacings<const D: usize>(sim: &Simulation<D>) -> Option<(usize, Real)> {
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
    Some((median, thin as Real / counts.iter().sum::<usize>() as Real))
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
            writeln!(
                f,
                "    {median} spacings thick (median over its columns), {:.0} % of it in columns of fewer than {RESOLVED_LAYER}",
                100.0 * thin
            )?;
            if thin > 0.5 {
                writeln!(
                    f,
                    "    note: a layer under {RESOLVED_LAYER} spacings creeps or fails on slopes below its material's angle \
                     (docs/validation.md): refine resolution.dx or take it by erodible.growth_rate"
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
            "  time step {:.3e} s at rest -> about {} steps to t = {} s",
            self.dt, self.steps, case.time.end
        )?;
        write!(
            f,
            "  estimated wall time {:.0} s on {} threads (from {} timed steps at rest), memory about {:.1} MiB \
             (measured: the scene, the steps, a checkpoint and the final maps)",
            self.estimated_wall_s,
            self.threads,
            self.timed_steps,
            self.estimated_memory_bytes as f64 / 1048576.0
        )
    }
}
