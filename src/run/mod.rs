//! Running a case: the time loop with its frames, series and checkpoints,
//! progress and divergence handling. What is measured of the case's kind
//! is the `report`'s; `summary` is the run's own file (`checkpoint` the state it resumes from).

pub mod summary;

use crate::checkpoint::{self, Checkpoint};
use crate::output::csv::{SeriesRow, write_particles, write_series};
use crate::output::{animation, boundary_rows, frames, rows, soil_rows, vtk};
use crate::report::{Report, Results, page};
use crate::stepper::{Device, Stepper};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use summary::{Particles, Status, Summary};
use talus_sim::case::{Case, FrameFormat};
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::files::lock_folder;
use talus_solver::space::{InDimension, Real, dispatch};

/// Set by Ctrl-C or SIGTERM: the run stops at the end of the step with status `interrupted`.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

pub struct RunOptions {
    pub out: PathBuf,
    pub quiet: bool,
    /// Where the steps are taken.
    pub device: Device,
}

/// Runs a case to its end time (or until it diverges or is interrupted),
/// writing every output into `opts.out`.
pub fn run(case: Case, opts: &RunOptions) -> anyhow::Result<Summary> {
    struct Start<'a>(Case, &'a RunOptions);
    impl InDimension for Start<'_> {
        type Output = anyhow::Result<Summary>;
        fn call<const D: usize>(self) -> Self::Output {
            Runner::<D>::new(self.0, self.1)?.run()
        }
    }
    dispatch(case.dimension, Start(case, opts))
}

/// Continues the run in `opts.out` from its checkpoint, to the same result
/// (bit for bit) as a run that was never interrupted.
pub fn resume(opts: &RunOptions) -> anyhow::Result<Summary> {
    struct Resume<'a>(Vec<u8>, &'a RunOptions);
    impl InDimension for Resume<'_> {
        type Output = anyhow::Result<Summary>;
        fn call<const D: usize>(self) -> Self::Output {
            let c = Checkpoint::<D>::decode(&self.0).map_err(anyhow::Error::msg)?;
            Runner::<D>::resume(c, self.1)?.run()
        }
    }
    let (dim, payload) = checkpoint::read(&opts.out).map_err(anyhow::Error::msg)?;
    dispatch(dim, Resume(payload, opts))
}

struct Runner<'a, const D: usize> {
    /// The run folder's lock, held for the run.
    _lock: std::fs::File,
    sim: Simulation<D>,
    stepper: Stepper<D>,
    report: Report,
    opts: &'a RunOptions,
    frames: Vec<(Real, String)>,
    series: Vec<SeriesRow>,
    next_output: Real,
    /// Wall seconds of earlier segments (before a resume).
    wall_before: Real,
}

impl<'a, const D: usize> Runner<'a, D> {
    fn new(case: Case, opts: &'a RunOptions) -> anyhow::Result<Self> {
        // Built before anything is written: a case that fails to build
        // leaves an earlier run's folder as it was.
        let next_output = case.time.output_interval;
        let scene = Scene::build(&case).map_err(anyhow::Error::msg)?;
        let mut sim = Simulation::new(case, scene);
        let stepper = Stepper::new(&mut sim, opts.device)?;
        std::fs::create_dir_all(opts.out.join("frames"))
            .with_context(|| format!("cannot create {}", opts.out.display()))?;
        Ok(Self {
            _lock: lock_folder(&opts.out).map_err(anyhow::Error::msg)?,
            next_output,
            stepper,
            report: Report::new(&sim),
            sim,
            opts,
            frames: Vec::new(),
            series: Vec::new(),
            wall_before: 0.0,
        })
    }

    fn resume(c: Checkpoint<D>, opts: &'a RunOptions) -> anyhow::Result<Self> {
        let (sim, stepper) = Stepper::resumed(&c, &opts.out, opts.device)?;
        Ok(Self {
            _lock: lock_folder(&opts.out).map_err(anyhow::Error::msg)?,
            stepper,
            sim,
            report: c.report,
            opts,
            frames: c.frames,
            series: c.series,
            next_output: c.next_output,
            wall_before: c.wall_seconds,
        })
    }

    fn path(&self, name: &str) -> PathBuf {
        self.opts.out.join(name)
    }

    fn checkpoint(&self, wall: Real) -> anyhow::Result<()> {
        let sim = &self.sim;
        Checkpoint {
            case: sim.case().clone(),
            soil: sim.soil.clone(),
            time: sim.time,
            steps: sim.steps,
            dt: sim.dt,
            stages_applied: sim.stages.applied(),
            next_output: self.next_output,
            frames: self.frames.clone(),
            series: self.series.clone(),
            report: self.report.clone(),
            lost_volume: sim.lost_volume,
            entrainment: sim.entrainment.clone(),
            wall_seconds: wall,
            integrator: self.stepper.resume_state(&self.sim),
        }
        .write(&self.opts.out)
        .context("writing the checkpoint")
    }

    /// Runs to the end (or a divergence, an interruption, a failed write),
    /// then writes the checkpoint and the summary. A write that fails stops
    /// the run with status `failed`, its diagnosis naming the file; the
    /// last checkpoint that could be written is kept.
    fn run(mut self) -> anyhow::Result<Summary> {
        let start = Instant::now();
        let (status, diagnosis) = match self.time_loop(&start) {
            Ok(ended) => ended,
            Err(e) => (Status::Failed, Some(format!("{e:#}"))),
        };
        self.stepper.sync(&mut self.sim, &mut self.report);
        let wall = self.wall_before + start.elapsed().as_secs_f64();
        let saved = self.checkpoint(wall);
        if status != Status::Failed {
            saved?;
        }
        let summary = self.finish(status, diagnosis.clone(), wall);
        match (summary, status) {
            (Err(e), Status::Failed) => Err(anyhow::anyhow!(
                "{}; summary.json could not be written either: {e:#}",
                diagnosis.unwrap_or_default()
            )),
            (Ok(summary), s) if s != Status::Failed => self.pages(summary),
            (summary, _) => summary,
        }
    }

    /// The animation (unless `output.animation = false`, or there are no
    /// frames: `output.frames = "none"`) and `report.html`,
    /// drawn from the folder as `talus animate` and `talus report` draw
    /// them. Where one cannot be written the run is `failed`, its
    /// summary.json rewritten with the diagnosis.
    fn pages(&self, mut summary: Summary) -> anyhow::Result<Summary> {
        let out = &self.opts.out;
        let drawn = (|| {
            let output = &self.sim.case().output;
            if output.animation && output.frames != FrameFormat::None {
                let quiet = self.opts.quiet;
                animation::animate(
                    out,
                    &animation::Options {
                        quiet,
                        ..Default::default()
                    },
                )?;
            }
            page::write(out)
        })();
        if let Err(e) = drawn {
            summary.status = Status::Failed;
            let before = summary
                .diagnosis
                .take()
                .map(|d| format!("{d}; then "))
                .unwrap_or_default();
            summary.diagnosis = Some(format!("{before}{e:#}"));
            summary.write(&self.path("summary.json"))?;
        }
        Ok(summary)
    }

    /// The time loop: steps, reports, frames, series and periodic
    /// checkpoints, until the end time, a divergence or an interruption.
    fn time_loop(&mut self, start: &Instant) -> anyhow::Result<(Status, Option<String>)> {
        if self.sim.steps == 0 && self.frames.is_empty() && self.series.is_empty() {
            self.report.update(&self.sim);
            self.output("frame_0000")?;
        }
        let case = self.sim.case();
        let end = case.time.end;
        let interval = case.time.output_interval;
        let every = case.checkpoint.interval;
        let stops = case.output_stops();
        let mut last_checkpoint = Instant::now();
        let bar = progress_bar(end, self.opts.quiet);
        self.stepper.take_hazard(&self.sim, &self.report);
        let host_hazard = self.sim.site.is_some() && !self.stepper.takes_hazard();
        while self.sim.time < end * (1.0 - 1e-12) {
            if INTERRUPTED.load(Ordering::Relaxed) {
                bar.finish_and_clear();
                return Ok((Status::Interrupted, None));
            }
            let stop = stops.iter().copied().find(|&s| s > self.sim.time);
            let stepped = self
                .stepper
                .step_until(&mut self.sim, stop.unwrap_or(end).min(end));
            if let Err(d) = stepped {
                bar.finish_and_clear();
                self.stepper.sync(&mut self.sim, &mut self.report);
                self.output("last_good")?;
                return Ok((Status::Diverged, Some(d.0)));
            }
            let t = self.sim.time;
            let frame = t >= self.next_output * (1.0 - 1e-9) || t >= end * (1.0 - 1e-12);
            let checkpoint = last_checkpoint.elapsed().as_secs_f64() >= every;
            // A field report takes every step (its hazard maps), on the
            // device by the steps themselves.
            if stop == Some(t) || frame || checkpoint || host_hazard {
                self.stepper.sync(&mut self.sim, &mut self.report);
            }
            if !self.stepper.takes_hazard() {
                self.report.update(&self.sim);
            }
            if stop == Some(t) {
                self.report.stop(&self.sim, t, &self.opts.out)?;
            }
            if frame {
                let name = format!("frame_{:04}", self.frames.len());
                self.output(&name)?;
                self.next_output += interval;
            }
            if checkpoint {
                self.checkpoint(self.wall_before + start.elapsed().as_secs_f64())?;
                last_checkpoint = Instant::now();
            }
            bar.set_position((t * 1e3) as u64);
            bar.set_message(format!("step {}, dt {:.2e} s", self.sim.steps, self.sim.dt));
        }
        bar.finish_and_clear();
        Ok((Status::Completed, None))
    }

    /// A frame and a row of the series at the current time.
    fn output(&mut self, name: &str) -> anyhow::Result<()> {
        let sim = &self.sim;
        let (front, height_at_wall) = self.report.front(sim);
        let rest = sim.case().output.rest_speed;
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
            entrained_volume: sim.entrained_volume(),
        });
        write_series(&self.path("series.csv"), &self.series)?;
        let format = sim.case().output.frames;
        let vtu = matches!(format, FrameFormat::Vtu | FrameFormat::Both);
        let csv = matches!(format, FrameFormat::Csv | FrameFormat::Both);
        if self.frames.is_empty() {
            self.write_boundary(vtu, csv)?;
        }
        if vtu {
            let file = format!("{name}.vtu");
            vtk::write_vtu(&self.path("frames").join(&file), || soil_rows(&sim.soil))?;
            self.frames.push((sim.time, format!("frames/{file}")));
            let boundary = format!("frames/{}.vtu", frames::BOUNDARY);
            vtk::write_pvd(&self.path("frames.pvd"), &self.frames, Some(&boundary))?;
        }
        if csv {
            let path = self.path("frames").join(format!("{name}.csv"));
            write_particles(&path, soil_rows(&sim.soil))?;
            if format == FrameFormat::Csv {
                self.frames.push((sim.time, format!("frames/{name}.csv")));
            }
        }
        Ok(())
    }

    /// The boundary's particles, once, beside the frames (`frames/boundary.vtu`
    /// or `.csv`): the walls and the terrain do not move, and a field case's
    /// terrain is most of its particles (97 % of a frame of the Frank Slide
    /// at dx 20 m when every frame held it).
    fn write_boundary(&self, vtu: bool, csv: bool) -> anyhow::Result<()> {
        let sim = &self.sim;
        let boundary = || boundary_rows(sim.boundary(), sim.case().material.density);
        let path = self.path("frames").join(frames::BOUNDARY);
        if vtu {
            vtk::write_vtu(&path.with_extension("vtu"), boundary)?;
        }
        if csv {
            write_particles(&path.with_extension("csv"), boundary())?;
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
        let outputs = write_particles(
            &self.path("final.csv"),
            rows(&sim.soil, sim.boundary(), sim.case().material.density),
        )
        .map_err(anyhow::Error::from)
        .and_then(|()| self.report.finish(sim, &self.opts.out, &self.series));
        let results = match (outputs, status) {
            (Ok(results), _) => results,
            // A failed run's disk may be full: the small summary.json that
            // says what happened comes before the large final outputs.
            (Err(_), Status::Failed) => Results::default(),
            (Err(e), _) => return Err(e),
        };
        let summary = Summary {
            case: sim.case().name.clone(),
            dimension: D,
            particles: Particles {
                soil: sim.soil.len(),
                boundary: sim.boundary_count(),
                boundary_held: sim.site.as_ref().map(|_| sim.boundary_held()),
            },
            steps: sim.steps,
            simulated_time_s: sim.time,
            wall_seconds: wall,
            peak_resident_bytes: peak_rss(),
            particle_steps_per_second: sim.soil.len() as Real * sim.steps as Real / wall.max(1e-9),
            threads: rayon::current_num_threads(),
            device: self.stepper.name(),
            status,
            diagnosis,
            smoothing_length_m: sim.kernel.h(),
            last_dt_s: sim.dt,
            headline: results.headline,
            field: results.field,
            profiles: results.profiles,
            final_profile: results.final_profile,
            settings: sim.case().clone(),
            stages_applied: sim.stages.history(),
        };
        summary.write(&self.path("summary.json"))?;
        Ok(summary)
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

/// `out/<case name>` unless `--out` says otherwise.
pub fn default_out(case: &Case, out: Option<&Path>) -> PathBuf {
    out.map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("out").join(&case.name))
}

/// Resets the kernel's peak-RSS mark of this process (Linux; a no-op elsewhere).
pub fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident set size in bytes (Linux `VmHWM`; 0 where unknown).
pub fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map(|kib| kib * 1024)
        .unwrap_or(0)
}
