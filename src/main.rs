//! The `talus` command line: parse, call the library, report.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use talus::case::Case;
use talus::compare::observed::ObservedKind;
use talus::output::animation::{self, Quantity};
use talus::plan::Plan;
use talus::report::page;
use talus::run::summary::{Status, Summary};
use talus::run::{self, RunOptions};
use talus::stepper::Device;
use talus::sweep::vary::Vary;
use talus::sweep::{Observation, Sweep, SweepOptions};

#[derive(Parser)]
#[command(
    name = "talus",
    version,
    about = "SPH simulation of granular flows and landslides"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case; outputs go to out/<case>/ unless --out is given.
    Run {
        case: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key by its dotted path, e.g. --set resolution.dx=0.004.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Where the steps are taken: the CPU's threads, or the GPU through
        /// Vulkan (tank and field cases alike).
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Continue an interrupted run from the checkpoint in its output folder
    /// (on either device, whichever the run began on).
    Resume {
        dir: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        /// Where the steps are taken: the CPU's threads, or the GPU through
        /// Vulkan (tank and field cases alike).
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
        #[arg(long)]
        quiet: bool,
    },
    /// Measure throughput on fixed cases (particle-steps and pair interactions per second).
    Bench {
        /// A small set that runs in well under a minute.
        #[arg(long)]
        quick: bool,
        /// Also write the rows as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Thread counts to run each case with (default: 1 and all cores).
        #[arg(long, value_delimiter = ',')]
        threads: Vec<usize>,
        /// With gpu, each tank case also runs on the GPU, beside its CPU rows.
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
        /// Run only job N of the set and print its row as JSON (each job runs
        /// in a process of its own, so that its peak memory is its own).
        #[arg(long, hide = true)]
        job: Option<usize>,
    },
    /// Run the laboratory validation suite and write report.md with its plots.
    Validate {
        /// The paper's resolution (hours) instead of the coarse one (minutes).
        #[arg(long)]
        full: bool,
        /// Only the subset that CI runs.
        #[arg(long)]
        quick: bool,
        /// Only the runs whose label starts with one of these (comma-separated).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Report folder.
        #[arg(long, default_value = "out/validation")]
        out: PathBuf,
        /// Folder of the shipped cases.
        #[arg(long, default_value = "cases")]
        cases: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        quiet: bool,
    },
    /// Draw animation.gif of a finished run from its frames.
    Animate {
        /// The run folder.
        dir: PathBuf,
        /// What the colours show (default: depth for 3D field runs on a
        /// DEM, seen from above; speed for the others, seen from the side).
        #[arg(long)]
        quantity: Option<Quantity>,
        /// Frames per second.
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// The run's DEM, when its path in summary.json does not resolve from here.
        #[arg(long)]
        dem: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Write report.html of a run or sweep folder: one self-contained page
    /// with the case, the results, the maps, the series and the animation.
    Report {
        /// The run or sweep folder.
        dir: PathBuf,
    },
    /// Compare a 3D field run with an observed event: compare.json,
    /// compare.png and a table of runout, H/L, areas, hit rates and volumes.
    Compare {
        /// The run folder.
        dir: PathBuf,
        /// A deposit-thickness raster, a DEM of difference, an impact mask
        /// raster, or an outline (GeoJSON, or a CSV of x,y vertices).
        #[arg(long)]
        observed: PathBuf,
        /// What the file holds: deposit, dod, mask or outline (default:
        /// outline for .geojson/.json/.csv, deposit for rasters).
        #[arg(long = "observed-kind")]
        observed_kind: Option<ObservedKind>,
        /// Depth above which a cell is in an area (default: the run's output.depth_threshold).
        #[arg(long)]
        threshold: Option<f64>,
        /// The run's DEM, when its path in summary.json does not resolve from here.
        #[arg(long)]
        dem: Option<PathBuf>,
        /// Folder for compare.json and compare.png (default: the run folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a case over varied keys (full factorial or Latin hypercube),
    /// resumable, with sweep.csv, a ranking, plots and ensemble maps.
    Sweep {
        /// The base case (not with --collect).
        #[arg(required_unless_present = "collect")]
        case: Option<PathBuf>,
        /// KEY=v1,v2,... or KEY=a:b:n (n values from a to b), or KEY=a:b with --samples.
        #[arg(long, value_name = "KEY=VALUES")]
        vary: Vec<Vary>,
        /// Draw N members from a Latin hypercube over the ranges instead of the full factorial.
        #[arg(long)]
        samples: Option<usize>,
        /// Seed of the Latin hypercube.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Override a key of the base case for every member.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Compare every member with this observation (as talus compare).
        #[arg(long)]
        observed: Option<PathBuf>,
        #[arg(long = "observed-kind")]
        observed_kind: Option<ObservedKind>,
        /// The sweep.csv column that ranks the members, COLUMN[:max|:min|:abs]
        /// (default: compare.critical_success_index with --observed).
        #[arg(long)]
        score: Option<String>,
        /// Members run at a time.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Threads per member (default: the cores over --jobs).
        #[arg(long)]
        threads: Option<usize>,
        /// Where each member takes its steps (with gpu, each member opens the GPU).
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
        /// Sweep folder (default: out/<case>-sweep).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the member case files and jobs.txt (one talus run per line) and stop.
        #[arg(long, conflicts_with = "collect")]
        plan: bool,
        /// Gather what the members of the sweep in DIR wrote, running nothing.
        #[arg(long, value_name = "DIR")]
        collect: Option<PathBuf>,
        #[arg(long)]
        quiet: bool,
    },
    /// Validate a case and print what it would run, without running it.
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        threads: Option<usize>,
        /// Also check that this device can run the case.
        #[arg(long, value_enum, default_value_t = Device::Cpu)]
        device: Device,
    },
}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line, as every other error: clap's first, and where to look.
            let text = e.render().to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            eprintln!(
                "{} (see talus --help)",
                one_line(first.trim_end_matches('.'))
            );
            return ExitCode::from(2);
        }
    };
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&format!("{e:#}")));
            ExitCode::FAILURE
        }
    }
}

/// A closed standard output (`talus check case.toml | head -1`) ends the
/// process quietly, as it ends other Unix tools, instead of the panic of
/// `println!` (Rust starts programs with SIGPIPE ignored). Files being written
/// are unaffected: outputs are written atomically and checkpoints stay whole.
fn default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: sets the default disposition of one signal, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// An error message on one line, every word longer than `LONGEST` bytes
/// cut (a 4 kB token or a 300-digit number is echoed by its start and its length).
fn one_line(message: &str) -> String {
    const LONGEST: usize = 60;
    message
        .split_whitespace()
        .map(|word| {
            if word.len() <= LONGEST {
                return word.to_string();
            }
            let cut = (0..=32)
                .rev()
                .find(|&k| word.is_char_boundary(k))
                .unwrap_or(0);
            format!("{}...({} bytes)", &word[..cut], word.len())
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn threads(n: Option<usize>) -> anyhow::Result<()> {
    if let Some(n) = n {
        anyhow::ensure!(n > 0, "--threads: expected a number >= 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()?;
    }
    Ok(())
}

/// Ctrl-C and SIGTERM end the run cleanly at the end of the current step.
fn on_signal() {
    let _ = ctrlc::set_handler(|| run::INTERRUPTED.store(true, Ordering::Relaxed));
}

fn execute(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Run {
            case,
            out,
            set,
            threads: n,
            device,
            quiet,
        } => {
            threads(n)?;
            let path = case.display().to_string();
            let case = Case::load(&case, &set)?;
            let out = run::default_out(&case, out.as_deref());
            on_signal();
            let summary = run::run(
                case,
                &RunOptions {
                    out: out.clone(),
                    quiet,
                    device,
                },
            )
            .with_context(|| path)?;
            report(&summary, &out)
        }
        Command::Resume {
            dir,
            threads: n,
            device,
            quiet,
        } => {
            threads(n)?;
            on_signal();
            report(
                &run::resume(&RunOptions {
                    out: dir.clone(),
                    quiet,
                    device,
                })?,
                &dir,
            )
        }
        Command::Bench {
            quick,
            json,
            threads,
            device,
            job,
        } => match job {
            Some(k) => talus::bench::run_job(quick, &threads, device, k),
            None => talus::bench::drive(quick, &threads, device, json.as_deref()),
        },
        Command::Validate {
            full,
            quick,
            only,
            out,
            cases,
            threads: n,
            quiet,
        } => {
            threads(n)?;
            anyhow::ensure!(
                cases.is_dir(),
                "--cases {}: not a folder (expected the project's cases/)",
                cases.display()
            );
            on_signal();
            let failures = talus::validate::validate(&talus::validate::ValidateOptions {
                cases,
                out: out.clone(),
                full,
                quick,
                only,
                quiet,
            })?;
            println!("report: {}", out.join("report.md").display());
            anyhow::ensure!(
                failures == 0,
                "{failures} metric(s) outside their band: see {}",
                out.join("report.md").display()
            );
            Ok(())
        }
        Command::Animate {
            dir,
            quantity,
            fps,
            dem,
            quiet,
        } => {
            let opts = animation::Options {
                quantity,
                fps,
                dem,
                quiet,
            };
            let path = animation::animate(&dir, &opts)?;
            println!("written: {}", path.display());
            Ok(())
        }
        Command::Report { dir } => {
            let path = talus::sweep::page::write_folder(&dir)?;
            println!("written: {}", path.display());
            Ok(())
        }
        Command::Compare {
            dir,
            observed,
            observed_kind,
            threshold,
            dem,
            out,
        } => {
            let out = out.unwrap_or_else(|| dir.clone());
            let c = talus::compare::compare_folder(
                &dir,
                &observed,
                observed_kind,
                threshold,
                dem.as_deref(),
                &out,
            )?;
            println!("{c}");
            println!("written: {}", out.join("compare.json").display());
            // The run's page shows the comparison written into its folder.
            if out == dir && dir.join(page::FILE).is_file() {
                println!("written: {}", page::write(&dir)?.display());
            }
            Ok(())
        }
        Command::Sweep {
            case,
            vary,
            samples,
            seed,
            set,
            observed,
            observed_kind,
            score,
            jobs,
            threads,
            device,
            out,
            plan,
            collect,
            quiet,
        } => {
            let observed = observed.map(|path| Observation {
                path,
                kind: observed_kind.map(|k| k.to_string()),
            });
            if let Some(dir) = collect {
                return collected(&dir, observed, score);
            }
            let case = case.expect("clap requires CASE without --collect");
            let case_path = case.display().to_string();
            let base = Case::load(&case, &set)?;
            let out =
                out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-sweep", base.name)));
            let sweep = Sweep::new(&SweepOptions {
                case,
                set,
                vary,
                samples,
                seed,
                observed: observed.clone(),
                score: score.clone(),
            })?;
            if device == Device::Gpu {
                talus::gpu::check(&base).with_context(|| case_path.clone())?;
            }
            sweep.write(&out, device)?;
            println!(
                "{} members in {} (sweep.json, jobs.txt, a case.toml in each member's folder)",
                sweep.members.len(),
                out.display()
            );
            if plan {
                return Ok(());
            }
            anyhow::ensure!(jobs > 0, "--jobs: expected a number >= 1");
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let threads = threads.unwrap_or((cores / jobs).max(1));
            anyhow::ensure!(threads > 0, "--threads: expected a number >= 1");
            on_signal();
            talus::sweep::run_members(&sweep, &out, (jobs, threads, device), quiet)?;
            anyhow::ensure!(
                !run::INTERRUPTED.load(Ordering::Relaxed),
                "sweep interrupted; run the same command again to go on"
            );
            collected(&out, None, None)
        }
        Command::Check {
            case,
            set,
            threads: n,
            device,
        } => {
            threads(n)?;
            let path = case.display().to_string();
            let case = Case::load(&case, &set)?;
            let plan = Plan::of(&case).map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
            let on_device = match device {
                Device::Cpu => None,
                Device::Gpu => Some(talus::gpu::check(&case).with_context(|| path.clone())?),
            };
            println!("{path}: ok");
            println!("{plan}");
            if let Some(adapter) = on_device {
                println!("device: runs on {adapter}");
            }
            Ok(())
        }
    }
}

/// Collects the sweep in `dir` and prints its table; members that did not
/// complete make it an error (after everything is written).
fn collected(
    dir: &std::path::Path,
    observed: Option<Observation>,
    score: Option<String>,
) -> anyhow::Result<()> {
    let c = talus::sweep::collect(dir, observed, score)?;
    println!("{c}");
    println!("written: {}", dir.join("sweep.csv").display());
    if let Some(e) = &c.ensemble {
        println!("ensemble maps: {}", e.display());
    }
    let left = c.rows.iter().filter(|r| r.status != "completed").count();
    anyhow::ensure!(
        left == 0,
        "{left} member(s) did not complete (status in sweep.csv; their log.txt says why)"
    );
    Ok(())
}

/// Prints the outcome; a run that did not complete is an error.
fn report(s: &Summary, out: &std::path::Path) -> anyhow::Result<()> {
    println!(
        "{}: {} at t = {:.4} s after {} steps in {:.1} s ({:.3e} particle-steps/s); outputs in {}",
        s.case,
        s.status,
        s.simulated_time_s,
        s.steps,
        s.wall_seconds,
        s.particle_steps_per_second,
        out.display()
    );
    if let Some(h) = &s.headline {
        println!(
            "  front {:.4} m, height at wall {:.4} m",
            h.front_m, h.height_at_wall_m
        );
        if let Some(r) = &h.reference {
            println!(
                "  vs experiment: front {:+.2} % (reference {:.4} m), surface RMS {:.2} mm, height at wall {:+.2} mm{}",
                r.front_error_percent,
                r.reference_front_m,
                r.surface_rms_m * 1e3,
                r.height_at_wall_error_m * 1e3,
                r.failure_line_rms_m
                    .map(|f| format!(", failure line RMS {:.2} mm", f * 1e3))
                    .unwrap_or_default()
            );
        }
    }
    if let Some(f) = &s.field {
        println!(
            "  runout {:.0} m, drop height {:.0} m, H/L {:.3}, impacted area {:.3e} m2, deposit {:.3e} of {:.3e} m3{}, at rest {}",
            f.runout_m,
            f.drop_height_m,
            f.h_over_l,
            f.impacted_area_m2,
            f.deposit_volume_m3,
            f.released_volume_m3,
            f.entrained_volume_m3
                .map(|e| format!(" released + {e:.3e} m3 entrained"))
                .unwrap_or_default(),
            f.time_to_rest_s
                .map(|t| format!("from t = {t:.1} s"))
                .unwrap_or_else(|| "not reached".into())
        );
        for g in &f.gauges {
            println!(
                "  gauge {}: arrival {}, max depth {:.1} m, max speed {:.1} m/s",
                g.name,
                g.arrival_s
                    .map(|t| format!("t = {t:.1} s"))
                    .unwrap_or_else(|| "never".into()),
                g.max_depth_m,
                g.max_speed_m_s
            );
        }
    }
    match s.status {
        Status::Completed => Ok(()),
        status => anyhow::bail!(
            "run {status}: {}",
            s.diagnosis.clone().unwrap_or_else(|| {
                format!(
                    "stopped by a signal; continue with `talus resume {}`",
                    out.display()
                )
            })
        ),
    }
}
