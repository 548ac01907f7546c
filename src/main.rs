//! The `talus` command line: parse, call the library, report.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use talus::case::Case;
use talus::plan::Plan;
use talus::run::summary::{Status, Summary};
use talus::run::{self, RunOptions};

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
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Continue an interrupted run from the checkpoint in its output folder.
    Resume {
        dir: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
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
    /// Validate a case and print what it would run, without running it.
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long)]
        threads: Option<usize>,
    },
}

fn main() -> ExitCode {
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
                },
            )
            .with_context(|| path)?;
            report(&summary, &out)
        }
        Command::Resume {
            dir,
            threads: n,
            quiet,
        } => {
            threads(n)?;
            on_signal();
            report(
                &run::resume(&RunOptions {
                    out: dir.clone(),
                    quiet,
                })?,
                &dir,
            )
        }
        Command::Bench {
            quick,
            json,
            threads,
            job,
        } => match job {
            Some(k) => talus::bench::run_job(quick, &threads, k),
            None => talus::bench::drive(quick, &threads, json.as_deref()),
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
        Command::Check {
            case,
            set,
            threads: n,
        } => {
            threads(n)?;
            let path = case.display().to_string();
            let case = Case::load(&case, &set)?;
            let plan = Plan::of(&case).map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
            println!("{path}: ok");
            println!("{plan}");
            Ok(())
        }
    }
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
            "  runout {:.0} m, drop height {:.0} m, H/L {:.3}, impacted area {:.3e} m2, deposit {:.3e} of {:.3e} m3, at rest {}",
            f.runout_m,
            f.drop_height_m,
            f.h_over_l,
            f.impacted_area_m2,
            f.deposit_volume_m3,
            f.released_volume_m3,
            f.time_to_rest_s
                .map(|t| format!("from t = {t} s"))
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
