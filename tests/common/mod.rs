//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use talus::case::{Case, Column, Setup};
use talus::checkpoint::{self, Checkpoint};
use talus::integrator::{Integrator, Resume};
use talus::report::Report;
use talus::scene::Scene;
use talus::simulation::Simulation;
use talus::space::Real;

/// The project's root (where `cases/` is).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the `talus` binary from the project's root.
pub fn talus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("talus runs")
}

/// Runs `talus check` on a case written from `text` and returns (success, stderr).
pub fn check_text(text: &str, extra: &[&str]) -> (bool, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let mut args = vec!["check", p];
    args.extend_from_slice(extra);
    let out = talus(&args);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        p.to_string(),
    )
}

/// Asserts a failure whose stderr is one line naming the file and containing `needles`.
pub fn assert_rejected(text: &str, extra: &[&str], needles: &[&str]) {
    let (ok, err, file) = check_text(text, extra);
    assert!(!ok, "accepted: {needles:?}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(&file), "file not named: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// The simulation of a case at t = 0 (its scene built).
pub fn simulation<const D: usize>(case: Case) -> Simulation<D> {
    let scene = Scene::build(&case).unwrap_or_else(|e| panic!("{e}"));
    Simulation::new(case, scene)
}

/// Runs until `t` (stepping exactly onto it).
pub fn run_to<const D: usize>(sim: &mut Simulation<D>, integrator: &mut Integrator<D>, t: Real) {
    while sim.time < t * (1.0 - 1e-12) {
        integrator.step_until(sim, t).expect("no divergence");
    }
}

/// The soil column of a tank case.
pub fn column(case: &Case) -> &Column {
    match case.setup() {
        Setup::Tank { column, .. } => column,
        Setup::Field { .. } => panic!("a tank case"),
    }
}

/// A case from TOML text with `--set` style overrides.
pub fn case(text: &str, overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Case::parse(text, "test.toml", Path::new("."), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// A small 2D column of elastic-plastic sand in a tank.
pub const COLUMN_2D: &str = r#"
name = "test"
dimension = 2
[resolution]
dx = 0.005
[time]
end = 0.1
[material]
density = 2000.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[column]
length = 0.05
height = 0.05
[domain]
length = 0.05
"#;

/// A small 2D field case: a layer 4 m long and 2 m thick on flat ground
/// (a profile from x = 0 to 60 m), of the material of `COLUMN_2D`.
pub const FIELD_2D: &str = r#"
name = "field"
dimension = 2
[resolution]
dx = 0.5
[time]
end = 0.2
[material]
density = 2000.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[terrain]
profile = [[0.0, 0.0], [60.0, 0.0]]
[release]
thickness_profile = [[8.0, 2.0], [12.0, 2.0]]
"#;

/// The shipped Bui et al. 2008 case.
pub fn bui2008(overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Case::load(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/bui2008.toml")),
        &o,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Runs `talus ARGS` (the run writing into `a`) to the end; runs it again
/// into `b`, kills it outright (SIGKILL) once a periodic checkpoint is there,
/// resumes it, and asserts that `files` end bit-identical in both.
pub fn kill_and_resume(args: impl Fn(&Path) -> Vec<String>, a: &Path, b: &Path, files: &[&str]) {
    use std::process::Command;
    let bin = env!("CARGO_BIN_EXE_talus");
    let dir = env!("CARGO_MANIFEST_DIR");
    let whole = Command::new(bin)
        .args(args(a))
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        whole.status.success(),
        "{}",
        String::from_utf8_lossy(&whole.stderr)
    );
    let mut child = Command::new(bin)
        .args(args(b))
        .current_dir(dir)
        .spawn()
        .unwrap();
    let checkpoint = b.join("checkpoint.bin");
    let start = std::time::Instant::now();
    while !checkpoint.exists() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(400));
    let finished_early = child.try_wait().unwrap().is_some();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(checkpoint.exists(), "no checkpoint was written");
    let resumed = Command::new(bin)
        .args(["resume", b.to_str().unwrap(), "--quiet"])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    for file in files {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file} differs"
        );
    }
    if finished_early {
        println!("note: the run finished before it could be killed");
    }
}

/// `sim` through its checkpoint file and back, as `talus resume` reads it.
pub fn through_checkpoint<const D: usize>(sim: &Simulation<D>) -> Simulation<D> {
    through_checkpoint_with(sim, &Report::new(sim)).0
}

/// `sim` stepped by `integrator` through its checkpoint file and back, with
/// the integrator `talus resume` makes of it.
pub fn through_checkpoint_of<const D: usize>(
    sim: &Simulation<D>,
    integrator: &Integrator<D>,
) -> (Simulation<D>, Integrator<D>) {
    let (mut sim, _, state) = through_file(sim, &Report::new(sim), Some(integrator.resume_state()));
    let mut resumed = Integrator::new(&sim);
    resumed.resume(&mut sim, state.as_ref().unwrap());
    (sim, resumed)
}

/// `sim` and its `report` through the checkpoint file and back.
pub fn through_checkpoint_with<const D: usize>(
    sim: &Simulation<D>,
    report: &Report,
) -> (Simulation<D>, Report) {
    let (sim, report, _) = through_file(sim, report, None);
    (sim, report)
}

/// `sim`, its `report` and an integrator's state through the checkpoint
/// file and back.
pub fn through_file<const D: usize>(
    sim: &Simulation<D>,
    report: &Report,
    integrator: Option<Resume<D>>,
) -> (Simulation<D>, Report, Option<Resume<D>>) {
    let dir = tempfile::tempdir().unwrap();
    Checkpoint {
        case: sim.case().clone(),
        soil: sim.soil.clone(),
        time: sim.time,
        steps: sim.steps,
        dt: sim.dt,
        stages_applied: sim.stages.applied(),
        next_output: 0.0,
        frames: Vec::new(),
        series: Vec::new(),
        report: report.clone(),
        lost_volume: sim.lost_volume,
        entrainment: sim.entrainment.clone(),
        wall_seconds: 0.0,
        integrator,
    }
    .write(dir.path())
    .unwrap();
    let (_, payload) = checkpoint::read(dir.path()).unwrap();
    let c = Checkpoint::<D>::decode(&payload).unwrap();
    (c.simulation().unwrap(), c.report, c.integrator)
}
