//! Sweeps (`talus sweep`): the members of a case over varied keys (`vary`),
//! each a complete run folder with its own case file, run `--jobs` at a time
//! as child processes (finished members skipped, killed ones resumed), and
//! what they give collected: `sweep.csv` (one row per member: its values,
//! its headline results and, with an observation, every compare metric), a
//! ranking by a stated score, a plot of each metric against each varied
//! key, for 3D field cases the ensemble maps (`ensemble`), and the sweep's
//! `report.html` linking each member's.
//!
//! The members are independent: `Sweep::write` writes their case files and
//! `jobs.txt` (one `talus run` command per member) for any scheduler, and
//! `collect` gathers whatever they wrote.

pub mod ensemble;
pub mod page;
pub mod table;
pub mod vary;

use crate::compare::observed::ObservedKind;
use crate::folder::flatten;
use crate::report::page as run_page;
use crate::stepper::Device;
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use talus_sim::case::Case;
use talus_solver::files::atomic_write;
use vary::Vary;

/// An observation to compare every member with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    pub path: PathBuf,
    /// `deposit`, `dod`, `mask` or `outline` (from the file's extension when absent).
    pub kind: Option<String>,
}

impl Observation {
    pub fn kind(&self) -> anyhow::Result<ObservedKind> {
        match &self.kind {
            Some(k) => k
                .parse()
                .map_err(|e| anyhow::anyhow!("--observed-kind {e}")),
            None => Ok(ObservedKind::of_path(&self.path)),
        }
    }
}

/// One member: its folder name and the value of each varied key (TOML text).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Member {
    pub name: String,
    pub values: Vec<String>,
}

/// `sweep.json`: what the sweep is, so that it can be resumed and collected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The base case file (absolute).
    pub case: PathBuf,
    /// `--set` overrides of the base case.
    pub set: Vec<String>,
    /// The varied keys, in order, and the `--vary` texts.
    pub keys: Vec<String>,
    pub vary: Vec<String>,
    /// Latin hypercube samples (None: the full factorial) and the seed.
    pub samples: Option<usize>,
    pub seed: u64,
    pub members: Vec<Member>,
    pub observed: Option<Observation>,
    /// The column of `sweep.csv` that ranks the members, with `:max`,
    /// `:min` or `:abs` (smallest magnitude).
    pub score: Option<String>,
}

/// What `talus sweep` was asked.
pub struct SweepOptions {
    pub case: PathBuf,
    pub set: Vec<String>,
    pub vary: Vec<Vary>,
    pub samples: Option<usize>,
    pub seed: u64,
    pub observed: Option<Observation>,
    pub score: Option<String>,
}

/// The folder name of member `index` with `values` of `keys`: its index and
/// each key (its last part, unless two keys share it) with its value.
fn member_name(index: usize, keys: &[String], values: &[String]) -> String {
    let last = |k: &String| k.rsplit('.').next().unwrap_or(k).to_string();
    let short: Vec<String> = keys.iter().map(last).collect();
    let unique = (0..short.len()).all(|i| !short[..i].contains(&short[i]));
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._+-".contains(c) {
                    c
                } else {
                    '-'
                }
            })
            .collect::<String>()
            .trim_matches('-')
            .to_string()
    };
    let mut name = format!("m{index:03}");
    for (k, v) in keys.iter().zip(values) {
        let key = if unique { last(k) } else { k.clone() };
        name += &format!("_{}-{}", clean(&key), clean(v));
    }
    name.chars().take(200).collect()
}

impl Sweep {
    /// The plan of a sweep: the members and their values; every member's
    /// case is loaded and validated here, before anything runs.
    pub fn new(opts: &SweepOptions) -> anyhow::Result<Sweep> {
        if opts.vary.is_empty() {
            bail!("nothing to sweep: give at least one --vary KEY=v1,v2,...");
        }
        let case = std::path::absolute(&opts.case)
            .with_context(|| format!("{}: cannot resolve", opts.case.display()))?;
        let values = match opts.samples {
            Some(0) => bail!("--samples: expected a number >= 1"),
            Some(n) => vary::latin_hypercube(&opts.vary, n, opts.seed),
            None => vary::factorial(&opts.vary),
        }
        .map_err(anyhow::Error::msg)?;
        if values.len() > 10_000 {
            bail!("{} members: at most 10,000 in one sweep", values.len());
        }
        let keys: Vec<String> = opts.vary.iter().map(|v| v.key.clone()).collect();
        let members = values
            .iter()
            .enumerate()
            .map(|(k, v)| Member {
                name: member_name(k, &keys, v),
                values: v.clone(),
            })
            .collect();
        let plan = Sweep {
            case,
            set: opts.set.clone(),
            keys,
            vary: opts.vary.iter().map(|v| v.text.clone()).collect(),
            samples: opts.samples,
            seed: opts.seed,
            members,
            observed: opts.observed.clone(),
            score: opts.score.clone(),
        };
        for m in &plan.members {
            plan.member_case(m)?;
        }
        if let Some(o) = &plan.observed {
            o.kind()?;
            let base = plan.member_case(&plan.members[0])?;
            let field = matches!(base.setup(), talus_sim::case::Setup::Field { .. });
            if !(field && base.dimension == 3) {
                bail!(
                    "--observed: compares the rasters of 3D field runs; {} is a {}",
                    plan.case.display(),
                    if field { "2D field case" } else { "tank case" }
                );
            }
        }
        Ok(plan)
    }

    /// The case of member `m`: the base case with the sweep's overrides and
    /// the member's values (paths in it absolute), named after the member.
    pub fn member_case(&self, m: &Member) -> anyhow::Result<Case> {
        let mut overrides = self.set.clone();
        overrides.extend(
            self.keys
                .iter()
                .zip(&m.values)
                .map(|(k, v)| format!("{k}={v}")),
        );
        overrides.push(format!("name=\"{}\"", m.name));
        Case::load(&self.case, &overrides).map_err(|e| anyhow::anyhow!("member {}: {e}", m.name))
    }

    /// Reads `DIR/sweep.json`.
    pub fn read(dir: &Path) -> anyhow::Result<Sweep> {
        let path = dir.join("sweep.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read (not a sweep folder?)", path.display()))?;
        serde_json::from_str(&text)
            .with_context(|| format!("{}: not a talus sweep", path.display()))
    }

    /// Writes `sweep.json`, every member's `case.toml` and `jobs.txt` (its
    /// lines on `device`) into `dir`; a folder that holds another sweep is
    /// refused.
    pub fn write(&self, dir: &Path, device: Device) -> anyhow::Result<()> {
        if dir.join("sweep.json").is_file() {
            let old = Sweep::read(dir)?;
            if (&old.case, &old.set, &old.keys, &old.members)
                != (&self.case, &self.set, &self.keys, &self.members)
            {
                bail!(
                    "{}: holds another sweep (its sweep.json differs in the case, --set, --vary or \
                     --samples); give another --out",
                    dir.display()
                );
            }
        }
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let text = serde_json::to_string_pretty(self).expect("a plan serialises");
        atomic_write(&dir.join("sweep.json"), |w| w.write_all(text.as_bytes()))?;
        let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("talus"));
        let mut jobs = String::new();
        for m in &self.members {
            let folder = std::path::absolute(dir.join(&m.name))?;
            std::fs::create_dir_all(&folder)
                .with_context(|| format!("cannot create {}", folder.display()))?;
            let case = self.member_case(m)?;
            let text = format!(
                "# Member {} of the sweep in {}: {} with {}\n{}",
                m.name,
                dir.display(),
                self.case.display(),
                self.keys
                    .iter()
                    .zip(&m.values)
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                case.to_toml().map_err(anyhow::Error::msg)?
            );
            atomic_write(&folder.join("case.toml"), |w| w.write_all(text.as_bytes()))?;
            jobs += &format!(
                "{} run {} --out {} --quiet{}\n",
                exe.display(),
                folder.join("case.toml").display(),
                folder.display(),
                device_arg(device).map_or(String::new(), |a| format!(" {}", a.join(" ")))
            );
        }
        atomic_write(&dir.join("jobs.txt"), |w| w.write_all(jobs.as_bytes()))?;
        Ok(())
    }
}

/// The arguments that put a member's run on `device` (none for the CPU,
/// the default).
fn device_arg(device: Device) -> Option<[&'static str; 2]> {
    (device == Device::Gpu).then_some(["--device", "gpu"])
}

/// How far a member's run folder has got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Nothing run yet.
    New,
    /// Started and stopped before its end: a checkpoint to resume from.
    Killed,
    /// Ended: completed, or diverged (a result, not rerun).
    Ended,
}

/// The state of the member run folder `dir`.
pub fn progress(dir: &Path) -> Progress {
    let status = crate::folder::read_summary(dir)
        .ok()
        .and_then(|s| s["status"].as_str().map(str::to_string));
    match status.as_deref() {
        Some("completed" | "diverged") => Progress::Ended,
        _ if dir.join("checkpoint.bin").is_file() => Progress::Killed,
        _ => Progress::New,
    }
}

/// Runs every member of the plan in `dir` that has not ended, `jobs` at a
/// time, each a child `talus run` (or `talus resume`) with `threads`
/// threads on `device`, its output in the member's `log.txt`. Stops
/// launching members once interrupted.
pub fn run_members(
    plan: &Sweep,
    dir: &Path,
    (jobs, threads, device): (usize, usize, Device),
    quiet: bool,
) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("cannot find the talus executable")?;
    let todo: Vec<&Member> = plan
        .members
        .iter()
        .filter(|m| progress(&dir.join(&m.name)) != Progress::Ended)
        .collect();
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(todo.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} members, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .expect("a valid template"),
    );
    let next = AtomicUsize::new(0);
    let errors = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    if crate::run::INTERRUPTED.load(Ordering::Relaxed) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(m) = todo.get(k) else { break };
                    if let Err(e) = run_member(&exe, &dir.join(&m.name), threads, device) {
                        errors
                            .lock()
                            .expect("not poisoned")
                            .push(format!("{}: {e:#}", m.name));
                    }
                    bar.inc(1);
                    bar.set_message(m.name.clone());
                }
            });
        }
    });
    bar.finish_and_clear();
    let errors = errors.into_inner().expect("not poisoned");
    if let Some(first) = errors.first() {
        bail!(
            "{} member(s) could not be run; the first: {first}",
            errors.len()
        );
    }
    Ok(())
}

/// Runs (or resumes) one member in its folder; its output goes to `log.txt`.
fn run_member(exe: &Path, folder: &Path, threads: usize, device: Device) -> anyhow::Result<()> {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(folder.join("log.txt"))
        .with_context(|| format!("cannot write {}", folder.join("log.txt").display()))?;
    let mut command = std::process::Command::new(exe);
    match progress(folder) {
        Progress::Killed => command.arg("resume").arg(folder),
        _ => command
            .arg("run")
            .arg(folder.join("case.toml"))
            .arg("--out")
            .arg(folder),
    };
    command
        .args(["--quiet", "--threads", &threads.to_string()])
        .args(device_arg(device).into_iter().flatten())
        .stdout(log.try_clone()?)
        .stderr(log);
    // A member that ends diverged or interrupted has its status in its
    // summary; only a member that could not start is an error here.
    let status = command.status().context("cannot start talus")?;
    if !status.success() && !folder.join("summary.json").is_file() {
        bail!(
            "failed before writing summary.json (see {})",
            folder.join("log.txt").display()
        );
    }
    Ok(())
}

/// What `collect` gathered.
pub struct Collected {
    pub rows: Vec<table::Row>,
    /// The score column and its goal, and each row's rank.
    pub score: Option<(String, table::Goal)>,
    pub ranks: Vec<Option<usize>>,
    /// The folder of the ensemble maps (3D field sweeps).
    pub ensemble: Option<PathBuf>,
}

/// Gathers what the members in `dir` wrote: each member's summary (and,
/// with an observation, its comparison, written into its folder), then
/// `sweep.csv`, `sweep.png` and the ensemble maps. `observed` and `score`
/// replace the plan's.
pub fn collect(
    dir: &Path,
    observed: Option<Observation>,
    score: Option<String>,
) -> anyhow::Result<Collected> {
    let plan = Sweep::read(dir)?;
    let observed = observed.or(plan.observed.clone());
    let mut rows = Vec::new();
    let mut field_runs = Vec::new();
    for m in &plan.members {
        let folder = dir.join(&m.name);
        let summary = crate::folder::read_summary(&folder).ok();
        let status = summary
            .as_ref()
            .and_then(|s| s["status"].as_str())
            .unwrap_or("not run")
            .to_string();
        let mut metrics = Vec::new();
        if let Some(s) = &summary {
            for key in ["steps", "simulated_time_s", "wall_seconds"] {
                flatten(key, &s[key], &mut metrics);
            }
            flatten("", &s["headline"], &mut metrics);
            flatten("", &s["field"], &mut metrics);
        }
        let field_3d = summary
            .as_ref()
            .is_some_and(|s| s["field"].is_object() && s["dimension"] == 3);
        if status == "completed" && field_3d {
            if let Some(o) = &observed {
                let c = crate::compare::compare_folder(
                    &folder,
                    &o.path,
                    Some(o.kind()?),
                    None,
                    None,
                    &folder,
                )
                .with_context(|| format!("member {}", m.name))?;
                flatten("compare", &serde_json::to_value(&c)?, &mut metrics);
                // The member's page shows its comparison.
                if folder.join(run_page::FILE).is_file() {
                    run_page::write(&folder).with_context(|| format!("member {}", m.name))?;
                }
            }
            field_runs.push(crate::folder::FieldRun::read(&folder, None)?);
        }
        rows.push(table::Row {
            name: m.name.clone(),
            values: m.values.clone(),
            status,
            metrics,
        });
    }
    let score = score.or(plan.score.clone()).or_else(|| {
        if observed.is_some() {
            Some("compare.critical_success_index".into())
        } else {
            rows.iter()
                .any(|r| r.metric("reference.surface_rms_m").is_some())
                .then(|| "reference.surface_rms_m".into())
        }
    });
    let score = score
        .map(|s| table::parse_score(&s))
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let ranks = match &score {
        Some((column, goal)) => table::rank(&rows, column, *goal),
        None => vec![None; rows.len()],
    };
    let csv = dir.join("sweep.csv");
    table::write_csv(
        &csv,
        &plan.keys,
        &rows,
        score.as_ref().map(|(c, _)| (c.as_str(), ranks.as_slice())),
    )?;
    let png = dir.join("sweep.png");
    table::write_plot(
        &png,
        &plan.keys,
        &rows,
        score.as_ref().map(|(c, _)| c.as_str()),
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))?;
    let ensemble = match field_runs.first() {
        Some(first) => {
            let folder = dir.join("ensemble");
            let title = format!("{} members", field_runs.len());
            ensemble::Maps::of(&field_runs).write(
                &folder,
                &first.ground,
                &first.extension,
                &title,
            )?;
            Some(folder)
        }
        None => None,
    };
    page::write(dir)?;
    Ok(Collected {
        rows,
        score,
        ranks,
        ensemble,
    })
}

impl std::fmt::Display for Collected {
    /// The members best first by the score (all, in order, without one).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        order.sort_by_key(|&k| self.ranks[k].unwrap_or(usize::MAX));
        let column = self.score.as_ref().map(|(c, _)| c.as_str());
        let shown: Vec<&str> = [
            "runout_m",
            "h_over_l",
            "front_m",
            "compare.runout_m.error_percent",
        ]
        .into_iter()
        .filter(|c| self.rows.iter().any(|r| r.metric(c).is_some()))
        .collect();
        writeln!(
            f,
            "{:<5} {:<40} {:<12} {:>14} {}",
            "rank",
            "member",
            "status",
            column.unwrap_or("-"),
            shown.join(" ")
        )?;
        for &k in &order {
            let r = &self.rows[k];
            let number = |c: &str| {
                r.metric(c)
                    .map(|v| format!("{v:.4}"))
                    .unwrap_or_else(|| "-".into())
            };
            writeln!(
                f,
                "{:<5} {:<40} {:<12} {:>14} {}",
                self.ranks[k]
                    .map(|x| x.to_string())
                    .unwrap_or_else(|| "-".into()),
                r.name,
                r.status,
                column.map(number).unwrap_or_else(|| "-".into()),
                shown
                    .iter()
                    .map(|c| number(c))
                    .collect::<Vec<_>>()
                    .join(" ")
            )?;
        }
        let ended = self.rows.iter().filter(|r| r.status == "completed").count();
        write!(f, "{ended} of {} members completed", self.rows.len())
    }
}
