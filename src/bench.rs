//! `talus bench`: throughput of the solver on fixed cases, one row per case
//! and thread count: particles, neighbours, particle-steps and pair
//! interactions per second, nanoseconds per particle-step, peak memory.
//!
//! A pair interaction is one soil particle meeting one neighbour (soil or
//! boundary) inside the kernel support in one evaluation of the rates; a step
//! has two evaluations.
//!
//! Every case starts from its lattice with each coordinate moved by up to
//! +-5 % of dx: on a perfect lattice every neighbour sits where it sat for
//! the previous particle, the branches of the pair loop repeat and are all
//! predicted, and the solver runs ~20 % faster than on any state a flow
//! reaches. The `shuffled` cases also store the particles in random order
//! (a flow that has mixed), with and without the reordering by cell.

use crate::report::Report;
use crate::run;
use crate::stepper::{Device, Stepper};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;
use talus_sim::case::{Case, Setup};
use talus_sim::integrator::Integrator;
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::files::atomic_write;
use talus_solver::space::{InDimension, Real, dispatch};

#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// Peak resident memory of the process during the case (Linux VmHWM;
    /// `talus bench` runs each job in a process of its own).
    pub peak_rss_bytes: u64,
    /// Peak resident memory over all (moving and boundary) particles.
    pub bytes_per_particle: Real,
    /// Wall seconds per simulated second (the case's own time step).
    pub wall_s_per_simulated_s: Real,
    /// Where the steps ran: "cpu", or "gpu: " and the adapter.
    #[serde(default = "cpu")]
    pub device: String,
    /// On a GPU: the device memory the run allocated, per particle (moving
    /// and boundary), bytes.
    #[serde(default)]
    pub device_bytes_per_particle: Option<Real>,
    /// Peak resident memory over the moving particles alone (a field
    /// case's cost with its terrain), bytes.
    #[serde(default)]
    pub bytes_per_moving_particle: Real,
}

fn cpu() -> String {
    "cpu".into()
}

/// One benchmark: a case, how many steps, on how many threads.
#[derive(Clone)]
pub struct Job {
    pub label: String,
    pub case: Case,
    pub steps: u64,
    /// Steps until this time instead (a field case's flow, from its
    /// release: its cost changes as it spreads), s.
    pub until: Option<Real>,
    pub threads: usize,
    /// Store the particles in random order before the first step.
    pub shuffle: bool,
    /// Reorder the particles by cell as the solver does (off only to measure it).
    pub reorder: bool,
    /// Where the steps are taken.
    pub device: Device,
}

impl Job {
    fn new(label: &str, case: Case, steps: u64) -> Self {
        Self {
            label: label.into(),
            case,
            steps,
            until: None,
            threads: 1,
            shuffle: false,
            reorder: true,
            device: Device::Cpu,
        }
    }
}

/// A 3D block of `n` moving particles (about twice as long as wide and high)
/// collapsing in a tank, at the model's defaults.
pub fn block3d(n: usize) -> Case {
    block(n, 0.002, LABORATORY, &[])
}

/// Sand-like laboratory material (Bui et al. 2008 scale).
const LABORATORY: &str = "density = 1500.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1";

/// The Yigong avalanche's material (the paper, section 4: phi 7.4 deg, c 38.1 kPa;
/// density and E are not in the paper: 2000 kg/m^3 and 50 MPa, a debris
/// stiffness at field scale, sound speed 183 m/s).
const YIGONG: &str = "density = 2000.0
youngs_modulus = 5.0e7
poisson_ratio = 0.3
friction_angle = 7.4
cohesion = 38100.0
viscosity_alpha = 0.1";

/// A block of `n` particles at spacing `dx`, twice as long as wide and high.
fn block(n: usize, dx: Real, material: &str, overrides: &[String]) -> Case {
    let side = ((n as Real) / 2.0).cbrt();
    let (w, h) = (side * dx, side * dx);
    let l = 2.0 * side * dx;
    let text = format!(
        r#"name = "block3d"
dimension = 3
[resolution]
dx = {dx}
[time]
end = 1000.0
output_interval = 1000.0
[material]
{material}
[column]
length = {l}
height = {h}
width = {w}
[domain]
length = {d}
"#,
        d = 2.0 * l
    );
    Case::parse(&text, "block3d", Path::new("."), overrides).expect("valid bench case")
}

/// The paper's Yigong size: about 70,000 moving particles at dx 16 m (a
/// source of about 3e8 m^3) in a tank whose floor is a flat terrain, as long
/// and wide as makes about `boundary` boundary particles in all: what the pair
/// loops see of a DEM terrain (its far parts are never visited).
pub fn yigong_size(boundary: usize) -> Case {
    let case = block(70_000, 16.0, YIGONG, &[]);
    let dx = case.resolution.dx;
    let layers = case.boundary.layers.expect("resolved") as Real;
    let Setup::Tank { column, .. } = case.setup() else {
        unreachable!("a block in a tank")
    };
    let walls = column.height / dx;
    // Floor `layers (m + 2 layers)(m/2 + 2 layers)` plus the walls around it,
    // `2 layers walls (1.5 m)`, for a floor m by m/2 spacings.
    let (a, b) = (layers / 2.0, layers * (3.0 * walls + 3.0 * layers));
    let m = (-b + (b * b + 4.0 * a * boundary as Real).sqrt()) / (2.0 * a);
    let tank = [
        format!("domain.length={}", m * dx),
        format!("domain.width={}", 0.5 * m * dx),
    ];
    block(70_000, 16.0, YIGONG, &tank)
}

/// The shipped Bui et al. 2008 case at spacing `dx`, without its measured
/// deposit: the bench needs only its physics, and so runs in any directory
/// (the deposit's files lie beside the case in the checkout).
pub fn bui2008(dx: Real) -> Case {
    let mut table: toml::Table = include_str!("../cases/bui2008.toml")
        .parse()
        .expect("the shipped case is TOML");
    table.remove("reference");
    Case::parse(
        &table.to_string(),
        "cases/bui2008.toml",
        Path::new("cases"),
        &[format!("resolution.dx={dx}")],
    )
    .expect("valid shipped case")
}

/// The shipped Yigong case at spacing `dx`: a field case (the profile
/// terrain with its cross-section, inline in the case file, so the bench
/// runs in any directory), whose rows take the hazard maps every step as a
/// run does; at 16 m (the case's own) 68,445 moving particles over 482,537
/// of terrain, the paper's size of moving mass.
pub fn yigong_field(dx: Real) -> Case {
    Case::parse(
        include_str!("../cases/yigong.toml"),
        "cases/yigong.toml",
        Path::new("cases"),
        &[format!("resolution.dx={dx}")],
    )
    .expect("valid shipped case")
}

/// The shipped field cases the full set times from their release, where
/// the checkout's `cases/` folder is at hand (their DEMs lie beside them):
/// the Frank Slide with Voellmy's law at dx 20 m to 30 s, Mt St Helens at
/// dx 2 m to 20 s.
fn field_jobs() -> Vec<Job> {
    let shipped = [
        ("frank voellmy 20 m", "frank_slide_voellmy.toml", 20.0, 30.0),
        ("mt st helens 2 m", "mt_st_helens_2021.toml", 2.0, 20.0),
    ];
    let mut jobs = Vec::new();
    for (label, file, dx, until) in shipped {
        let path = Path::new("cases").join(file);
        let set = [format!("resolution.dx={dx}"), format!("time.end={until}")];
        match Case::load(&path, &set) {
            Ok(case) => jobs.push(Job {
                until: Some(until),
                ..Job::new(label, case, 0)
            }),
            Err(_) if !path.is_file() => {
                eprintln!(
                    "note: {} is not here (run the bench from the checkout): no {label} row",
                    path.display()
                );
            }
            Err(e) => eprintln!("note: {}: {e}: no {label} row", path.display()),
        }
    }
    jobs
}

/// The benchmark set: `quick` runs in well under a minute (for CI).
/// With `device` a GPU, each case also runs on it (one host thread),
/// after its CPU rows.
pub fn jobs(quick: bool, threads: &[usize], device: Device) -> Vec<Job> {
    let cases = if quick {
        vec![
            Job::new("bui2008 (4 dx)", bui2008(0.005), 100),
            Job::new("block3d 10k", block3d(10_000), 10),
            Job::new("yigong 70k/200k", yigong_size(200_000), 2),
            Job::new("yigong field 64 m", yigong_field(64.0), 10),
        ]
    } else {
        let shuffled = Job {
            shuffle: true,
            ..Job::new("block3d 200k shuf", block3d(200_000), 5)
        };
        vec![
            Job::new("bui2008", bui2008(0.00125), 200),
            Job::new("block3d 10k", block3d(10_000), 100),
            Job::new("block3d 100k", block3d(100_000), 10),
            Job::new("block3d 200k", block3d(200_000), 5),
            Job::new("block3d 1M", block3d(1_000_000), 2),
            Job::new("block3d 2M", block3d(2_000_000), 2),
            Job {
                reorder: false,
                label: "200k shuf, no reorder".into(),
                ..shuffled.clone()
            },
            shuffled,
            Job::new("yigong 70k/1.4M", yigong_size(1_400_000), 10),
            Job::new("yigong 70k/2.8M", yigong_size(2_800_000), 10),
            Job::new("yigong field 16 m", yigong_field(16.0), 10),
        ]
        .into_iter()
        .chain(field_jobs())
        .collect()
    };
    let mut out = Vec::new();
    for case in cases {
        for &threads in threads {
            out.push(Job {
                threads,
                ..case.clone()
            });
        }
        if device == Device::Gpu && case.reorder {
            out.push(Job { device, ..case });
        }
    }
    out
}

/// `talus bench`: runs every job of the set, each in a process of its own
/// (`--job`, so that its peak memory is its own), prints the table and,
/// with `json`, writes the rows.
pub fn drive(
    quick: bool,
    threads: &[usize],
    device: Device,
    json: Option<&Path>,
) -> anyhow::Result<()> {
    let threads = thread_counts(threads)?;
    // No adapter: one line before any job starts.
    if device == Device::Gpu {
        talus_gpu::Gpu::open()?;
    }
    let jobs = jobs(quick, &threads, device);
    let list = threads.iter().map(|t| t.to_string()).collect::<Vec<_>>();
    let mut rows: Vec<Row> = Vec::new();
    for (k, job) in jobs.iter().enumerate() {
        if std::io::stderr().is_terminal() {
            let on = match job.device {
                Device::Cpu => format!("{} threads", job.threads),
                Device::Gpu => "the GPU".into(),
            };
            eprintln!("[{}/{}] {} on {on}", k + 1, jobs.len(), job.label);
        }
        let mut child = std::process::Command::new(std::env::current_exe()?);
        child.args([
            "bench",
            "--threads",
            &list.join(","),
            "--job",
            &k.to_string(),
        ]);
        if quick {
            child.arg("--quick");
        }
        if device == Device::Gpu {
            child.args(["--device", "gpu"]);
        }
        let out = child.output().context("starting a benchmark process")?;
        anyhow::ensure!(
            out.status.success(),
            "benchmark {} on {} threads failed: {}",
            job.label,
            job.threads,
            String::from_utf8_lossy(&out.stderr)
        );
        rows.push(serde_json::from_slice(&out.stdout)?);
    }
    print!("{}", format_table(&rows));
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&rows)?;
        atomic_write(path, |w| w.write_all(text.as_bytes()))
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
}

/// `talus bench --job K`: runs job K of the set and prints its row as JSON.
pub fn run_job(quick: bool, threads: &[usize], device: Device, k: usize) -> anyhow::Result<()> {
    let jobs = jobs(quick, &thread_counts(threads)?, device);
    let job = jobs.get(k).context("--job: no such job")?;
    println!("{}", serde_json::to_string(&run(job)?)?);
    Ok(())
}

/// The thread counts asked for: 1 and all cores by default.
fn thread_counts(threads: &[usize]) -> anyhow::Result<Vec<usize>> {
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut threads = if threads.is_empty() {
        vec![1, all]
    } else {
        threads.to_vec()
    };
    threads.dedup();
    anyhow::ensure!(
        threads.iter().all(|&t| t > 0),
        "--threads: expected numbers >= 1"
    );
    Ok(threads)
}

/// Runs one job in its own thread pool.
pub fn run(job: &Job) -> anyhow::Result<Row> {
    struct Measure<'a>(&'a Job);
    impl InDimension for Measure<'_> {
        type Output = anyhow::Result<Row>;
        fn call<const D: usize>(self) -> Self::Output {
            measure::<D>(self.0)
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.threads)
        .build()
        .expect("thread pool");
    run::reset_peak_rss();
    pool.install(|| dispatch(job.case.dimension, Measure(job)))
}

/// One job's row: its case's steps taken on the job's device through the
/// stepping interface as a run takes them (a field case's hazard maps
/// every step, on the device where it takes them; there the soil stays on
/// the device, and the last step's read-back of three numbers ends the
/// timing).
fn measure<const D: usize>(job: &Job) -> anyhow::Result<Row> {
    let scene = Scene::build(&job.case).expect("the bench's cases build");
    let mut sim = Simulation::<D>::new(job.case.clone(), scene);
    disorder(&mut sim, job);
    let neighbours = Integrator::new(&sim).mean_neighbours(&sim);
    let mut stepper = Stepper::new(&mut sim, job.device)?;
    if let (Stepper::Cpu(integrator), false) = (&mut stepper, job.reorder) {
        integrator.reorder_interval = None;
    }
    let mut report = Report::new(&sim);
    stepper.take_hazard(&sim, &report);
    let end = sim.case().time.end;
    // Warm-up: allocations, thread start, shader compilation.
    stepper.step_until(&mut sim, end)?;
    let (start_time, start_steps) = (sim.time, sim.steps);
    let start = Instant::now();
    let more = |sim: &Simulation<D>| match job.until {
        Some(t) => sim.time < t,
        None => sim.steps - start_steps < job.steps,
    };
    let mut particle_steps = 0.0;
    while more(&sim) {
        particle_steps += sim.soil.len() as Real;
        stepper.step_until(&mut sim, end)?;
        if !stepper.takes_hazard() {
            report.update(&sim);
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let simulated = sim.time - start_time;
    let moving = sim.soil.len();
    let particles = (moving + sim.boundary_held()) as Real;
    let steps = sim.steps - start_steps;
    let peak = run::peak_rss();
    let (threads, device_bytes_per_particle) = match &stepper {
        Stepper::Cpu(_) => (job.threads, None),
        Stepper::Gpu(device) => (1, Some(device.0.allocated() as Real / particles)),
    };
    Ok(Row {
        case: job.label.clone(),
        dimension: D,
        moving,
        boundary: sim.boundary_held(),
        mean_neighbours: neighbours,
        threads,
        steps,
        particle_steps_per_s: particle_steps / wall,
        pair_interactions_per_s: 2.0 * neighbours * particle_steps / wall,
        ns_per_particle_step: 1e9 * wall / particle_steps,
        peak_rss_bytes: peak,
        bytes_per_particle: peak as Real / particles,
        wall_s_per_simulated_s: wall / simulated,
        device: stepper.name(),
        device_bytes_per_particle,
        bytes_per_moving_particle: peak as Real / moving as Real,
    })
}

/// Moves every soil coordinate by up to +-5 % of dx (seeded, the same in
/// every run) and, with `shuffle`, stores the particles in random order;
/// a job that runs a flow from its release (`Job::until`) is left as the
/// case makes it.
fn disorder<const D: usize>(sim: &mut Simulation<D>, job: &Job) {
    if job.until.is_some() {
        return;
    }
    let shuffle = job.shuffle;
    let mut seed: u64 = 0x7a15;
    let mut uniform = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as Real / (1u64 << 53) as Real
    };
    let dx = sim.case().resolution.dx;
    for x in &mut sim.soil.x {
        for c in x.iter_mut() {
            *c += (uniform() - 0.5) * 0.1 * dx;
        }
    }
    if shuffle {
        let mut order: Vec<u32> = (0..sim.soil.len() as u32).collect();
        for k in (1..order.len()).rev() {
            let j = ((uniform() * (k + 1) as Real) as usize).min(k);
            order.swap(k, j);
        }
        sim.soil.permute(&order, &mut Vec::new());
    }
}

/// The table `talus bench` prints.
pub fn format_table(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<22} {:>3} {:>9} {:>9} {:>7} {:>3} {:>6} {:>12} {:>12} {:>10} {:>10} {:>8} {:>9} {:>11}\n",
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
        "B/part",
        "B/moving",
        "wall/sim s"
    );
    for r in rows {
        let label = if r.device == "cpu" {
            r.case.clone()
        } else {
            format!("{} GPU", r.case)
        };
        s += &format!(
            "{:<22} {:>3} {:>9} {:>9} {:>7.1} {:>3} {:>6} {:>12.3e} {:>12.3e} {:>10.1} {:>10.1} {:>8.0} {:>9.0} {:>11.3e}\n",
            label,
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
            r.bytes_per_particle,
            r.bytes_per_moving_particle,
            r.wall_s_per_simulated_s
        );
    }
    for r in rows.iter().filter(|r| r.device != "cpu") {
        s += &format!(
            "{} GPU: {}, {:.0} bytes of device memory per particle\n",
            r.case,
            r.device.trim_start_matches("gpu: "),
            r.device_bytes_per_particle.unwrap_or(Real::NAN)
        );
    }
    s + &memory_and_projection(rows)
}

/// What the rows imply: bytes per boundary particle (two rows with the same
/// moving mass, different terrain), bytes per moving particle (two sizes of
/// block, less their boundary), and the time of a 360 s Yigong run.
fn memory_and_projection(rows: &[Row]) -> String {
    let find = |label: &str| {
        rows.iter()
            .find(|r| r.case == label && r.threads == 1 && r.device == "cpu")
    };
    let slope = |a: &Row, b: &Row, other: Real, per: usize| {
        (b.peak_rss_bytes as Real - a.peak_rss_bytes as Real - other) / per as Real
    };
    let mut s = String::new();
    if let (Some(a), Some(b)) = (find("yigong 70k/1.4M"), find("yigong 70k/2.8M")) {
        let per_boundary = slope(a, b, 0.0, b.boundary - a.boundary);
        s += &format!(
            "memory: {per_boundary:.0} bytes per boundary particle (yigong 1.4M -> 2.8M)\n"
        );
        if let (Some(c), Some(d)) = (find("block3d 1M"), find("block3d 2M")) {
            let walls = (d.boundary as Real - c.boundary as Real) * per_boundary;
            let per_moving = slope(c, d, walls, d.moving - c.moving);
            s += &format!("memory: {per_moving:.0} bytes per moving particle (block3d 1M -> 2M)\n");
        }
    }
    for r in rows.iter().filter(|r| r.case.starts_with("yigong")) {
        let on = if r.device == "cpu" {
            format!("{} threads", r.threads)
        } else {
            format!("the GPU ({})", r.device.trim_start_matches("gpu: "))
        };
        s += &format!(
            "{} on {on}: 360 s of flow would take {:.0} min at this time step\n",
            r.case,
            360.0 * r.wall_s_per_simulated_s / 60.0
        );
    }
    s
}
