//! `talus bench`: throughput of the solver on fixed cases, one row per case
//! and thread count: particles, neighbours, particle-steps and pair
//! interactions per second, nanoseconds per particle-step, peak memory.
//!
//! A pair interaction is one soil particle meeting one neighbour (soil or
//! boundary) inside the kernel support in one evaluation of the rates; a step
//! has two evaluations.

use crate::case::Case;
use crate::simulation::Simulation;
use crate::space::Real;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub case: String,
    pub dimension: usize,
    pub moving: usize,
    pub boundary: usize,
    pub mean_neighbours: Real,
    pub threads: usize,
    pub steps: u64,
    pub particle_steps_per_s: Real,
    pub pair_interactions_per_s: Real,
    pub ns_per_particle_step: Real,
    /// Peak resident memory of the process during the case (Linux VmHWM, reset per case).
    pub peak_rss_bytes: u64,
    /// Peak resident memory over all (moving and boundary) particles.
    pub bytes_per_particle: Real,
}

/// One benchmark: a case, how many steps, on how many threads.
pub struct Job {
    pub label: String,
    pub case: Case,
    pub steps: u64,
    pub threads: usize,
}

/// A 3D block of `n` moving particles (about twice as long as wide and high)
/// collapsing in a tank, at the model's defaults.
pub fn block3d(n: usize) -> Case {
    let dx = 0.002;
    let side = ((n as Real) / 2.0).cbrt();
    let (w, h) = (side * dx, side * dx);
    let l = 2.0 * side * dx;
    let text = format!(
        r#"name = "block3d"
dimension = 3
[resolution]
dx = {dx}
[time]
end = 1.0
[material]
density = 1500.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[column]
length = {l}
height = {h}
width = {w}
[domain]
length = {d}
"#,
        d = 2.0 * l
    );
    Case::parse(&text, "block3d", Path::new("."), &[]).expect("valid bench case")
}

/// The shipped Bui et al. 2008 case at spacing `dx`.
pub fn bui2008(dx: Real) -> Case {
    let text = include_str!("../cases/bui2008.toml");
    Case::parse(
        text,
        "cases/bui2008.toml",
        Path::new("cases"),
        &[format!("resolution.dx={dx}")],
    )
    .expect("valid shipped case")
}

/// The benchmark set: `quick` runs in well under a minute (for CI).
pub fn jobs(quick: bool, threads: &[usize]) -> Vec<Job> {
    let mut cases: Vec<(String, Case, u64)> = if quick {
        vec![
            ("bui2008 (4 dx)".into(), bui2008(0.005), 100),
            ("block3d 10k".into(), block3d(10_000), 10),
        ]
    } else {
        vec![
            ("bui2008".into(), bui2008(0.00125), 200),
            ("block3d 10k".into(), block3d(10_000), 100),
            ("block3d 100k".into(), block3d(100_000), 10),
            ("block3d 200k".into(), block3d(200_000), 5),
            ("block3d 1M".into(), block3d(1_000_000), 2),
            ("block3d 2M".into(), block3d(2_000_000), 2),
        ]
    };
    let mut out = Vec::new();
    for (label, case, steps) in cases.drain(..) {
        for &t in threads {
            out.push(Job {
                label: label.clone(),
                case: case.clone(),
                steps,
                threads: t,
            });
        }
    }
    out
}

/// Runs one job in its own thread pool.
pub fn run(job: &Job) -> Row {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.threads)
        .build()
        .expect("thread pool");
    reset_peak_rss();
    pool.install(|| match job.case.dimension {
        2 => measure::<2>(job),
        _ => measure::<3>(job),
    })
}

fn measure<const D: usize>(job: &Job) -> Row {
    let mut sim = Simulation::<D>::new(job.case.clone());
    let neighbours = sim.mean_neighbours();
    sim.step().expect("bench case runs"); // warm-up: allocations, thread start
    let start = Instant::now();
    for _ in 0..job.steps {
        sim.step().expect("bench case runs");
    }
    let wall = start.elapsed().as_secs_f64();
    let moving = sim.soil.len();
    let particle_steps = moving as Real * job.steps as Real;
    let peak = peak_rss();
    Row {
        case: job.label.clone(),
        dimension: D,
        moving,
        boundary: sim.walls.len(),
        mean_neighbours: neighbours,
        threads: job.threads,
        steps: job.steps,
        particle_steps_per_s: particle_steps / wall,
        pair_interactions_per_s: 2.0 * neighbours * particle_steps / wall,
        ns_per_particle_step: 1e9 * wall / particle_steps,
        peak_rss_bytes: peak,
        bytes_per_particle: peak as Real / (moving + sim.walls.len()) as Real,
    }
}

/// Resets the kernel's peak-RSS mark of this process (Linux; a no-op elsewhere).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident set size in bytes (Linux `VmHWM`; 0 where unknown).
fn peak_rss() -> u64 {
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

/// The table `talus bench` prints.
pub fn format_table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<16} {:>3} {:>9} {:>9} {:>7} {:>3} {:>6} {:>12} {:>12} {:>10} {:>10} {:>8}\n",
        "case",
        "dim",
        "moving",
        "boundary",
        "neighb",
        "thr",
        "steps",
        "p-steps/s",
        "pairs/s",
        "ns/p-step",
        "peak MiB",
        "B/part"
    );
    for r in rows {
        s += &format!(
            "{:<16} {:>3} {:>9} {:>9} {:>7.1} {:>3} {:>6} {:>12.3e} {:>12.3e} {:>10.1} {:>10.1} {:>8.0}\n",
            r.case,
            r.dimension,
            r.moving,
            r.boundary,
            r.mean_neighbours,
            r.threads,
            r.steps,
            r.particle_steps_per_s,
            r.pair_interactions_per_s,
            r.ns_per_particle_step,
            r.peak_rss_bytes as Real / 1048576.0,
            r.bytes_per_particle
        );
    }
    s
}
