//! Running a case: the time loop with its outputs, progress and divergence
//! handling, and the dry run of `talus check`.

use crate::case::{Case, FrameFormat};
use crate::measure::{self, Headline, Profile, ReferenceErrors, VelocityField};
use crate::output::checkpoint::{self, Checkpoint};
use crate::output::csv::{SeriesRow, write_field, write_particles, write_profiles, write_series};
use crate::output::hazard::{self, FieldResults, HazardMaps, Snapshot};
use crate::output::plot::{
    ProfilePlot, profile_points, write_field_png, write_profile_png, write_profiles_png,
};
use crate::output::summary::{Particles, Status, Summary, TimedProfile};
use crate::output::{rows, vtk};
use crate::physics::Rate;
use crate::simulation::Simulation;
use crate::space::{Matrix, Real, Tensor3, Vector};
use crate::terrain::site::Map;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by Ctrl-C or SIGTERM: the run stops at the end of the step with status `interrupted`.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub struct RunOptions {
    pub out: PathBuf,
    pub quiet: bool,
}

/// Runs a case to its end time (or until it diverges or is interrupted),
/// writing every output into `opts.out`.
pub fn run(case: Case, opts: &RunOptions) -> anyhow::Result<Summary> {
    match case.dimension {
        2 => Runner::<2>::new(case, opts)?.run(),
        _ => Runner::<3>::new(case, opts)?.run(),
    }
}

/// Continues the run in `opts.out` from its checkpoint, to the same result
/// (bit for bit) as a run that was never interrupted.
pub fn resume(opts: &RunOptions) -> anyhow::Result<Summary> {
    let (dim, payload) = checkpoint::read(&opts.out).map_err(anyhow::Error::msg)?;
    match dim {
        2 => Runner::<2>::resume(
            Checkpoint::decode(&payload).map_err(anyhow::Error::msg)?,
            opts,
        )?
        .run(),
        _ => Runner::<3>::resume(
            Checkpoint::decode(&payload).map_err(anyhow::Error::msg)?,
            opts,
        )?
        .run(),
    }
}

struct Runner<'a, const D: usize> {
    sim: Simulation<D>,
    opts: &'a RunOptions,
    frames: Vec<(Real, String)>,
    series: Vec<SeriesRow>,
    /// The profiles of `output.profile_times` reached so far.
    profiles: Vec<(Real, Profile)>,
    next_output: Real,
    /// Wall seconds of earlier segments (before a resume).
    wall_before: Real,
    /// A field case's hazard maps, updated every step.
    hazard: Option<HazardMaps>,
}

impl<'a, const D: usize> Runner<'a, D> {
    fn new(case: Case, opts: &'a RunOptions) -> anyhow::Result<Self> {
        // Built before anything is written: a case that fails to build
        // leaves an earlier run's folder as it was.
        let next_output = case.time.output_interval;
        let sim = Simulation::new(case).map_err(anyhow::Error::msg)?;
        std::fs::create_dir_all(opts.out.join("frames"))
            .with_context(|| format!("cannot create {}", opts.out.display()))?;
        let hazard = sim
            .map
            .as_ref()
            .map(|m| HazardMaps::new(&m.ground, sim.case.output.depth_threshold));
        let mut runner = Self {
            next_output,
            sim,
            opts,
            frames: Vec::new(),
            series: Vec::new(),
            profiles: Vec::new(),
            wall_before: 0.0,
            hazard,
        };
        runner.update_hazard();
        runner.output("frame_0000")?;
        Ok(runner)
    }

    fn resume(c: Checkpoint<D>, opts: &'a RunOptions) -> anyhow::Result<Self> {
        let mut sim = Simulation::restore(c.case, c.soil, c.time, c.steps, c.next_stage)
            .map_err(anyhow::Error::msg)?;
        sim.dt = c.dt;
        sim.lost_volume = c.lost_volume;
        Ok(Self {
            sim,
            opts,
            frames: c.frames,
            series: c.series,
            profiles: c.profiles,
            next_output: c.next_output,
            wall_before: c.wall_seconds,
            hazard: c.hazard,
        })
    }

    fn path(&self, name: &str) -> PathBuf {
        self.opts.out.join(name)
    }

    fn checkpoint(&self, wall: Real) -> anyhow::Result<()> {
        let sim = &self.sim;
        Checkpoint {
            case: sim.case.clone(),
            soil: sim.soil.clone(),
            time: sim.time,
            steps: sim.steps,
            dt: sim.dt,
            next_stage: sim.next_stage,
            next_output: self.next_output,
            frames: self.frames.clone(),
            series: self.series.clone(),
            profiles: self.profiles.clone(),
            hazard: self.hazard.clone(),
            lost_volume: sim.lost_volume,
            wall_seconds: wall,
        }
        .write(&self.opts.out)
        .context("writing the checkpoint")
    }

    fn run(mut self) -> anyhow::Result<Summary> {
        let start = Instant::now();
        let wall = |start: &Instant, before: Real| before + start.elapsed().as_secs_f64();
        let end = self.sim.case.time.end;
        let interval = self.sim.case.time.output_interval;
        let every = self.sim.case.checkpoint.interval;
        let mut last_checkpoint = Instant::now();
        let bar = progress_bar(end, self.opts.quiet);
        let mut status = Status::Completed;
        let mut diagnosis = None;
        let stops = self.sim.case.output_stops();
        while self.sim.time < end * (1.0 - 1e-12) {
            if INTERRUPTED.load(Ordering::Relaxed) {
                status = Status::Interrupted;
                break;
            }
            let stop = stops.iter().copied().find(|&s| s > self.sim.time);
            if let Err(d) = self.sim.step_until(stop.unwrap_or(end)) {
                status = Status::Diverged;
                diagnosis = Some(d.0);
                self.output("last_good")?;
                break;
            }
            self.update_hazard();
            let t = self.sim.time;
            if stop == Some(t) {
                self.stop_outputs(t)?;
            }
            if t >= self.next_output * (1.0 - 1e-9) || t >= end * (1.0 - 1e-12) {
                let name = format!("frame_{:04}", self.frames.len());
                self.output(&name)?;
                self.next_output += interval;
            }
            if last_checkpoint.elapsed().as_secs_f64() >= every {
                self.checkpoint(wall(&start, self.wall_before))?;
                last_checkpoint = Instant::now();
            }
            bar.set_position((t * 1e3) as u64);
            bar.set_message(format!("step {}, dt {:.2e} s", self.sim.steps, self.sim.dt));
        }
        bar.finish_and_clear();
        let wall = wall(&start, self.wall_before);
        self.checkpoint(wall)?;
        self.finish(status, diagnosis, wall)
    }

    /// Takes the current state into the hazard maps (field cases).
    fn update_hazard(&mut self) {
        let sim = &self.sim;
        if let (Some(maps), Some(map)) = (&mut self.hazard, &sim.map) {
            let now = Snapshot::of(
                &map.ground,
                &sim.soil,
                sim.case.resolution.dx,
                &sim.densities(),
            );
            maps.update(&now, sim.time);
        }
    }

    /// A frame and a row of the series at the current time.
    fn output(&mut self, name: &str) -> anyhow::Result<()> {
        let sim = &self.sim;
        let dx = sim.case.resolution.dx;
        let (front, height_at_wall) = match &sim.map {
            Some(map) => (sim.travel(map.source_top), Real::NAN),
            None => {
                let surface = Profile::surface(&sim.soil, dx);
                (surface.front(), surface.height_at_wall())
            }
        };
        let rest = sim.case.output.rest_speed;
        self.series.push(SeriesRow {
            t: sim.time,
            step: sim.steps,
            dt: sim.dt,
            kinetic_energy: sim.kinetic_energy(),
            max_speed: sim.max_speed(),
            front,
            height_at_wall,
            mean_speed: sim.mean_speed(),
            moving_volume: sim.moving_volume(rest),
        });
        write_series(&self.path("series.csv"), &self.series)?;
        let all = || rows(&sim.soil, &sim.walls, sim.case.material.density);
        let format = sim.case.output.frames;
        if matches!(format, FrameFormat::Vtu | FrameFormat::Both) {
            let file = format!("{name}.vtu");
            vtk::write_vtu(&self.path("frames").join(&file), all())?;
            self.frames.push((sim.time, format!("frames/{file}")));
            vtk::write_pvd(&self.path("frames.pvd"), &self.frames)?;
        }
        if matches!(format, FrameFormat::Csv | FrameFormat::Both) {
            write_particles(&self.path("frames").join(format!("{name}.csv")), all())?;
            if format == FrameFormat::Csv {
                self.frames.push((sim.time, format!("frames/{name}.csv")));
            }
        }
        Ok(())
    }

    /// The profile and velocity field outputs due at time `t`.
    fn stop_outputs(&mut self, t: Real) -> anyhow::Result<()> {
        let sim = &self.sim;
        let dx = sim.case.resolution.dx;
        let name = &sim.case.name;
        if sim.case.output.profile_times.contains(&t) {
            self.profiles.push((t, Profile::surface(&sim.soil, dx)));
            write_profiles(&self.path("profiles.csv"), &self.profiles)?;
            let lines: Vec<_> = self
                .profiles
                .iter()
                .map(|(t, p)| (format!("t = {t} s"), profile_points(p)))
                .collect();
            let title = format!("{name}: free-surface profiles");
            write_profiles_png(&self.path("profiles.png"), &title, &lines, None)
                .map_err(|e| anyhow::anyhow!("profiles.png: {e}"))?;
        }
        if sim.case.output.field_times.contains(&t) {
            let y_mid = 0.5 * sim.case.domain().width.unwrap_or(0.0);
            let field = VelocityField::sample(&sim.soil, &sim.kernel, dx, y_mid);
            let stem = format!("field_{t:.3}");
            write_field(&self.path(&format!("{stem}.csv")), &field)?;
            write_field_png(
                &self.path(&format!("{stem}.png")),
                &format!("{name}: velocity on the mid-plane at t = {t} s"),
                &field,
            )
            .map_err(|e| anyhow::anyhow!("{stem}.png: {e}"))?;
        }
        Ok(())
    }

    fn finish(
        &self,
        status: Status,
        diagnosis: Option<String>,
        wall: Real,
    ) -> anyhow::Result<Summary> {
        let sim = &self.sim;
        write_particles(
            &self.path("final.csv"),
            rows(&sim.soil, &sim.walls, sim.case.material.density),
        )?;
        let (headline, field) = match &sim.map {
            Some(map) => (None, Some(self.field_results(map)?)),
            None => (Some(self.headline()?), None),
        };
        let summary = Summary {
            case: sim.case.name.clone(),
            dimension: D,
            particles: Particles {
                soil: sim.soil.len(),
                boundary: sim.walls.len(),
            },
            steps: sim.steps,
            simulated_time_s: sim.time,
            wall_seconds: wall,
            particle_steps_per_second: sim.soil.len() as Real * sim.steps as Real / wall.max(1e-9),
            threads: rayon::current_num_threads(),
            status,
            diagnosis,
            smoothing_length_m: sim.kernel.h(),
            last_dt_s: sim.dt,
            headline,
            field,
            profiles: self
                .profiles
                .iter()
                .map(|(t, p)| TimedProfile {
                    t: *t,
                    front_m: p.front(),
                    height_at_wall_m: p.height_at_wall(),
                    profile: p.clone(),
                })
                .collect(),
            final_profile: if sim.map.is_some() {
                Profile::default()
            } else {
                Profile::surface(&sim.soil, sim.case.resolution.dx)
            },
            settings: sim.case.clone(),
        };
        summary.write(&self.path("summary.json"))?;
        Ok(summary)
    }

    /// A field case's hazard maps (rasters and pictures) and headline numbers.
    fn field_results(&self, map: &Map) -> anyhow::Result<FieldResults> {
        let sim = &self.sim;
        let maps = self.hazard.as_ref().expect("a field case has hazard maps");
        let deposit = Snapshot::of(
            &map.ground,
            &sim.soil,
            sim.case.resolution.dx,
            &sim.densities(),
        );
        hazard::write::<D>(&self.opts.out, &sim.case.name, map, maps, &deposit)?;
        let mean_speeds: Vec<(Real, Real)> =
            self.series.iter().map(|r| (r.t, r.mean_speed)).collect();
        Ok(FieldResults::new(
            map,
            maps,
            &deposit,
            sim.initial_volume() + sim.lost_volume,
            sim.lost_volume,
            &mean_speeds,
            &sim.case.output,
            sim.case.resolution.dx,
        ))
    }

    /// Front, height at the wall, errors against the reference, and the profile plot.
    fn headline(&self) -> anyhow::Result<Headline> {
        let sim = &self.sim;
        let dx = sim.case.resolution.dx;
        let surface = Profile::surface(&sim.soil, dx);
        let reference = sim.case.reference.as_ref();
        let threshold = reference.map(|r| r.moved_threshold).unwrap_or(0.002);
        let failure = measure::failure_line(&sim.soil, dx, threshold);
        let read = |p: &Option<PathBuf>| -> anyhow::Result<Option<Vec<(Real, Real)>>> {
            p.as_ref()
                .map(|p| measure::read_points(p).map_err(anyhow::Error::msg))
                .transpose()
        };
        let measured_surface = reference.map(|r| read(&r.surface)).transpose()?.flatten();
        let measured_failure = reference.map(|r| read(&r.failure)).transpose()?.flatten();
        let errors = measured_surface.as_ref().map(|s| {
            ReferenceErrors::new(
                &surface,
                Some(&failure),
                s,
                measured_failure.as_deref(),
                threshold,
            )
        });
        let particles: Vec<(Real, Real, bool)> = (0..sim.soil.len())
            .map(|i| {
                let x = sim.soil.x[i];
                (x[0], x[D - 1], (x - sim.soil.x0[i]).norm() > threshold)
            })
            .collect();
        write_profile_png(
            &self.path("profile.png"),
            &ProfilePlot {
                title: &format!("{}: final deposit at t = {:.3} s", sim.case.name, sim.time),
                particles: &particles,
                surface: &surface,
                failure: Some(&failure),
                measured_surface: measured_surface.as_deref(),
                measured_failure: measured_failure.as_deref(),
            },
        )
        .map_err(|e| anyhow::anyhow!("profile.png: {e}"))?;
        Ok(Headline {
            front_m: surface.front(),
            thick_front_m: surface.thick_front(),
            runout_ratio: (surface.front() - sim.case.column().length) / sim.case.column().length,
            height_at_wall_m: surface.height_at_wall(),
            final_max_speed_m_s: sim.max_speed(),
            reference: errors,
        })
    }
}

fn progress_bar(end: Real, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new((end * 1e3).ceil() as u64);
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} ms simulated ({per_sec})  [{elapsed_precise}, ETA {eta}]  {msg}",
        )
        .expect("valid template"),
    );
    bar
}

/// What `talus check` reports.
pub struct Plan {
    pub soil: usize,
    pub boundary: usize,
    pub mean_neighbours: Real,
    pub h: Real,
    pub dt: Real,
    pub steps: u64,
    pub estimated_wall_s: Real,
    pub estimated_memory_bytes: usize,
    /// A field case's release volume: by its thickness on the lattice, and in particles.
    pub release_volume: Option<(Real, Real)>,
}

/// Builds the particles and times a few steps, without writing anything.
pub fn plan(case: &Case) -> Result<Plan, String> {
    match case.dimension {
        2 => plan_dim::<2>(case),
        _ => plan_dim::<3>(case),
    }
}

fn plan_dim<const D: usize>(case: &Case) -> Result<Plan, String> {
    let mut sim = Simulation::<D>::new(case.clone())?;
    // One step to warm up (thread pool, first allocations), then three timed.
    let _ = sim.step();
    let start = Instant::now();
    for _ in 0..3 {
        let _ = sim.step();
    }
    let per_step = start.elapsed().as_secs_f64() / 3.0;
    let dt = sim.dt;
    let steps = (case.time.end / dt).ceil() as u64;
    let neighbours = sim.mean_neighbours();
    let per_soil = 2
        * (std::mem::size_of::<Vector<D>>() * 3
            + std::mem::size_of::<Tensor3>()
            + 3 * std::mem::size_of::<Real>()
            + 2)
        + std::mem::size_of::<Rate<D>>()
        + std::mem::size_of::<Matrix<D>>()
        + 8;
    let per_wall = 2 * std::mem::size_of::<Vector<D>>() + 8;
    Ok(Plan {
        soil: sim.soil.len(),
        boundary: sim.walls.len(),
        mean_neighbours: neighbours,
        h: sim.kernel.h(),
        dt,
        steps,
        estimated_wall_s: per_step * steps as Real,
        estimated_memory_bytes: per_soil * sim.soil.len() + per_wall * sim.walls.len(),
        release_volume: sim
            .map
            .as_ref()
            .map(|m| (m.release_volume, sim.soil_volume())),
    })
}

/// `out/<case name>` unless `--out` says otherwise.
pub fn default_out(case: &Case, out: Option<&Path>) -> PathBuf {
    out.map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out").join(&case.name))
}
