//! The command line: bad input, `talus check` on every shipped case, the
//! quick validation suite with all the outputs of its runs, resume, divergence
//! and the quick benchmark.

use std::path::Path;

mod common;
use common::COLUMN_2D as GOOD;
use common::{assert_rejected, check_text, root, talus};

/// Stages are checked in time order, each on the material the earlier ones
/// left (as the run applies them): a dilatancy angle above the friction
/// angle of an earlier stage is refused, naming the stage of the file.
#[test]
fn stages_are_checked_on_the_material_they_change() {
    let staged = format!(
        "{GOOD}\n[[stages]]\ntime = 0.05\ndilatancy_angle = 25.0\n\
         [[stages]]\ntime = 0.02\nfriction_angle = 20.0\n"
    );
    assert_rejected(&staged, &[], &["stages[0].dilatancy_angle", "[0, 20]"]);
    let (ok, err, _) = check_text(&staged.replace("25.0", "15.0"), &[]);
    assert!(ok, "{err}");
}

/// The keys of a field case are refused on a tank case, not ignored.
#[test]
fn gauges_on_a_tank_case_are_rejected() {
    assert_rejected(
        GOOD,
        &["--set", "output.gauges=[{name = \"g\", x = 0.1}]"],
        &["output.gauges", "only for a field case"],
    );
}

/// The friction's load time: positive, and only where a wall has friction.
#[test]
fn load_time_is_checked() {
    let friction = [
        "--set",
        "boundary.condition=\"friction\"",
        "--set",
        "boundary.friction={ law = \"coulomb\", mu = 0.3 }",
    ];
    let with = |t: &'static str| {
        let mut a = friction.to_vec();
        a.extend(["--set", t]);
        a
    };
    assert_rejected(
        GOOD,
        &with("boundary.load_time=-1.0"),
        &["boundary.load_time", "-1"],
    );
    assert_rejected(
        GOOD,
        &["--set", "boundary.load_time=0.01"],
        &["boundary.load_time", "no wall has condition"],
    );
    let (ok, err, _) = check_text(GOOD, &with("boundary.load_time=0.01"));
    assert!(ok, "{err}");
}

#[test]
fn good_case_passes_check() {
    let (ok, err, _) = check_text(GOOD, &[]);
    assert!(ok, "{err}");
}

#[test]
fn closed_stdout_ends_quietly() {
    // `talus check case | head -0`: the reader is gone before talus writes.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["check", "cases/bui2008.toml"])
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("talus runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_ne!(out.status.code(), Some(101), "{err}");
}

#[test]
fn malformed_toml_is_rejected() {
    assert_rejected(
        &GOOD.replace("dx = 0.005", "dx = = 0.005"),
        &[],
        &["malformed TOML", "line 5"],
    );
}

#[test]
fn unknown_key_is_rejected() {
    assert_rejected(
        &GOOD.replace("dx = 0.005", "dx = 0.005\nspacing = 2"),
        &[],
        &["resolution", "unknown field `spacing`"],
    );
    assert_rejected(
        GOOD,
        &["--set", "time.ending=1"],
        &["time", "unknown field `ending`"],
    );
}

#[test]
fn missing_key_is_rejected() {
    assert_rejected(
        &GOOD.replace("density = 2000.0\n", ""),
        &[],
        &["material", "missing field `density`"],
    );
    assert_rejected(
        &GOOD.replace("[time]\nend = 0.1\n", ""),
        &[],
        &["missing field `time`"],
    );
}

/// The Voellmy law and the pore pressure ratio: xi > 0, r_u in [0, 1), and
/// Voellmy refused inside the mass (its turbulence is a basal stress).
#[test]
fn voellmy_and_pore_pressure_are_checked() {
    let with = |law: &'static str| ["--set", "boundary.condition=\"friction\"", "--set", law];
    let good = "boundary.friction={ law = \"voellmy\", mu = 0.2, xi = 500.0, min_shear = 50.0, pore_pressure_ratio = 0.3 }";
    let (ok, err, _) = check_text(GOOD, &with(good));
    assert!(ok, "{err}");
    for (law, expected) in [
        (
            "boundary.friction={ law = \"voellmy\", mu = 0.2, xi = 0.0 }",
            ["boundary.friction.xi", "> 0"],
        ),
        (
            "boundary.friction={ law = \"coulomb\", mu = 0.2, pore_pressure_ratio = 1.0 }",
            ["boundary.friction.pore_pressure_ratio", "[0, 1)"],
        ),
        (
            "boundary.friction={ law = \"voellmy\", mu = 0.2, xi = 500.0, min_shear = -1.0 }",
            ["boundary.friction.min_shear", ">= 0"],
        ),
        (
            "boundary.friction={ law = \"voellmy\", mu = 0.2 }",
            ["boundary.friction", "xi"],
        ),
    ] {
        assert_rejected(GOOD, &with(law), &expected);
    }
    assert_rejected(
        GOOD,
        &[
            "--set",
            "material.friction_law={ law = \"voellmy\", mu = 0.2, xi = 500.0 }",
        ],
        &["material.friction_law", "acts on the bed only"],
    );
}

#[test]
fn out_of_range_values_are_rejected() {
    for (set, key, expected) in [
        ("resolution.dx=-0.01", "resolution.dx", "> 0"),
        (
            "material.friction_angle=95",
            "material.friction_angle",
            "[0, 90)",
        ),
        (
            "material.poisson_ratio=0.6",
            "material.poisson_ratio",
            "[0, 0.5)",
        ),
        (
            "material.youngs_modulus=0",
            "material.youngs_modulus",
            "> 0",
        ),
        ("dimension=4", "dimension", "2 or 3"),
        ("resolution.dx=1e-7", "resolution.dx", "u32 indices"),
        (
            "output.profile_times=[0.05, -0.2]",
            "output.profile_times[1]",
            "> 0",
        ),
        ("numerics.slope_angle=70", "numerics.slope_angle", "[0, 60)"),
        ("material.mu_i.mu_2=0.3", "material.mu_i", "missing field"),
    ] {
        assert_rejected(GOOD, &["--set", set], &[key, expected]);
    }
    let mu_i = [
        "--set",
        "material.mu_i.mu_2=0.3",
        "--set",
        "material.mu_i.i0=0.28",
        "--set",
        "material.mu_i.grain_diameter=0.001",
        "--set",
        "material.mu_i.grain_density=2500",
    ];
    assert_rejected(GOOD, &mu_i, &["material.mu_i.mu_2", "3 alpha_phi"]);
    assert_rejected(
        GOOD,
        &[
            "--set",
            "domain.periodic=true",
            "--set",
            "domain.length=0.1",
        ],
        &["column.length", "domain.length = 0.1", "periodic"],
    );
    let mut bad_i0 = mu_i;
    bad_i0[3] = "material.mu_i.i0=-1";
    bad_i0[1] = "material.mu_i.mu_2=0.8";
    assert_rejected(GOOD, &bad_i0, &["material.mu_i.i0", "> 0"]);
    assert_rejected(
        GOOD,
        &["--set", "material.density=\"heavy\""],
        &["material.density", "invalid type"],
    );
}

#[test]
fn every_shipped_case_passes_check() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("cases")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = talus(&["check", path.to_str().unwrap()]);
            assert!(
                out.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 2, "expected the shipped cases, found {n}");
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Checks a raw appended .vtu: every declared array's byte count sits at its offset.
fn assert_valid_vtu(path: &Path, points: usize) {
    let bytes = std::fs::read(path).unwrap();
    let start = bytes
        .windows(22)
        .position(|w| w == b"encoding=\"raw\">_")
        .map(|p| p + 16)
        .or_else(|| {
            bytes
                .windows(16)
                .position(|w| w == b"encoding=\"raw\">_")
                .map(|p| p + 16)
        })
        .expect("appended data");
    let head = String::from_utf8_lossy(&bytes[..start]);
    assert!(head.contains(&format!("NumberOfPoints=\"{points}\"")));
    let mut arrays = 0;
    for piece in head.split("<DataArray").skip(1) {
        let attr = |name: &str| -> String {
            let k = piece.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            piece[k..].split('"').next().unwrap().to_string()
        };
        let size = match attr("type").as_str() {
            "Float64" | "Int64" => 8,
            "Int32" => 4,
            _ => 1,
        };
        let comps: usize = attr("NumberOfComponents").parse().unwrap();
        let offset: usize = attr("offset").parse().unwrap();
        let len = u64::from_le_bytes(
            bytes[start + offset..start + offset + 8]
                .try_into()
                .unwrap(),
        ) as usize;
        assert_eq!(len, points * comps * size, "array {}", attr("Name"));
        arrays += 1;
    }
    assert!(arrays >= 10);
    assert!(bytes.ends_with(b"</AppendedData></VTKFile>\n"));
}

/// The default validation suite, `talus validate` as a user runs it: every
/// run completes and every band passes, the refined Bui runs (constant
/// viscosity and mu(I) at 2.5 mm) among them, which the quick suite leaves
/// out (about 15 minutes on 2 cores; README: before a change to the
/// physics lands).
#[test]
#[ignore = "slow: cargo test --release -- --ignored"]
fn the_default_validation_suite_passes_its_bands() {
    let dir = tempfile::tempdir().unwrap();
    let (_, report) = validation_passes(dir.path(), &[]);
    assert!(report.contains("bui2008-mu-i-refined"));
}

/// Runs `talus validate` with `mode` into `dir/validation`, asserts that it
/// succeeds and that no metric fails; the report folder and its text.
fn validation_passes(dir: &Path, mode: &[&str]) -> (std::path::PathBuf, String) {
    let report_dir = dir.join("validation");
    let out = talus(
        &[
            &["validate"][..],
            mode,
            &["--quiet", "--out", report_dir.to_str().unwrap()],
        ]
        .concat(),
    );
    let report = read(&report_dir.join("report.md"));
    println!("{report}");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!report.contains("FAIL"));
    (report_dir, report)
}

/// The quick validation suite (what CI runs of `talus validate`): every run
/// completes, every metric stays in its band, the report and its plots are
/// written, and a run folder holds every output of a run.
#[test]
fn quick_validation_suite_passes_its_bands_and_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let (report_dir, report) = validation_passes(dir.path(), &["--quick"]);
    // Each run's page is linked from the report, and there, with its animation.
    let pages: Vec<&str> = report
        .split("](")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .filter(|l| l.ends_with("report.html"))
        .collect();
    assert_eq!(pages.len(), 6, "{pages:?}");
    for page in pages {
        assert!(report_dir.join(page).is_file(), "{page}");
        let run = report_dir.join(page).parent().unwrap().to_path_buf();
        assert!(run.join("animation.gif").is_file(), "{page}");
    }
    // Six runs complete; both Bui runs pass their four bands.
    assert!(report.matches("| pass |").count() >= 6 + 2 * 4);
    for plot in [
        "bui2008_final.png",
        "nguyen2017_t0.109.png",
        "nguyen2017_t0.235.png",
        "mangeney2010_incline16_t0.24.png",
        "mangeney2010_incline16_t0.48.png",
        "column3d_field_0.300.png",
    ] {
        assert!(report.contains(plot), "{plot} not in the report");
        assert!(report_dir.join(plot).metadata().unwrap().len() > 10_000);
    }

    // The coarse Bui run and all its outputs.
    let out_dir = report_dir.join("runs/bui2008");
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out_dir.join("summary.json"))).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["particles"]["soil"], 800);
    let last_speed = summary["headline"]["final_max_speed_m_s"].as_f64().unwrap();
    assert!(last_speed < 0.01, "not at rest: {last_speed} m/s");
    let fin = read(&out_dir.join("final.csv"));
    let mut lines = fin.lines();
    assert_eq!(
        lines.next().unwrap(),
        "x,y,z,vx,vy,vz,rho,p,sxx,syy,szz,sxy,sxz,syz,adps,material,kind"
    );
    let rows: Vec<&str> = lines.collect();
    let boundary = summary["particles"]["boundary"].as_u64().unwrap() as usize;
    assert_eq!(rows.len(), 800 + boundary);
    assert!(rows.iter().all(|r| r.split(',').count() == 17));
    assert_eq!(rows.iter().filter(|r| r.ends_with(",soil")).count(), 800);
    let series = read(&out_dir.join("series.csv"));
    assert!(series.starts_with("t,step,dt,kinetic_energy,max_speed,front"));
    assert_eq!(
        series.lines().count(),
        1 + 21,
        "frames at 0, 0.05, ..., 1 s"
    );
    // Frames of the soil; the boundary once, beside them, part 1 of every time.
    let pvd = read(&out_dir.join("frames.pvd"));
    assert_eq!(pvd.matches(r#"part="0""#).count(), 21);
    let walls = r#"part="1" file="frames/boundary.vtu""#;
    assert_eq!(pvd.matches(walls).count(), 21);
    assert_valid_vtu(&out_dir.join("frames/frame_0020.vtu"), 800);
    assert_valid_vtu(&out_dir.join("frames/boundary.vtu"), boundary);
    assert!(out_dir.join("profile.png").metadata().unwrap().len() > 10_000);
    for e in std::fs::read_dir(&out_dir).unwrap() {
        assert!(!e.unwrap().file_name().to_string_lossy().contains(".tmp"));
    }

    // Profiles at the case's times, exactly.
    let profiles = read(&report_dir.join("runs/nguyen2017-alpha0.05/profiles.csv"));
    assert!(profiles.starts_with("t,x,height\n"));
    let times: std::collections::BTreeSet<&str> = profiles
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(times.into_iter().collect::<Vec<_>>(), ["0.109", "0.235"]);
    // The mid-plane velocity field of the 3D column.
    let field = read(&report_dir.join("runs/column3d/field_0.300.csv"));
    assert!(field.starts_with("x,z,vx,vz\n"));
    let moving = field
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(2).and_then(|v| v.parse::<f64>().ok()))
        .filter(|vx| *vx > 0.05)
        .count();
    assert!(moving > 5, "the column flows at 0.3 s: {moving} points");
}

/// A run killed outright (SIGKILL, no chance to clean up) and resumed from its
/// last periodic checkpoint ends bit-identical to a run never interrupted.
#[test]
fn killed_run_resumes_to_the_identical_result() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let args = |out: &Path| -> Vec<String> {
        [
            "run",
            "cases/bui2008.toml",
            "--set",
            "resolution.dx=0.005",
            "--set",
            "time.end=0.3",
            "--set",
            "checkpoint.interval=0.3",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    common::kill_and_resume(
        args,
        &a,
        &b,
        &[
            "final.csv",
            "series.csv",
            "frames.pvd",
            "frames/frame_0006.vtu",
        ],
    );
}

#[test]
fn resume_without_checkpoint_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = talus(&["resume", dir.path().to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("checkpoint.bin") && err.lines().count() == 1,
        "{err}"
    );
}

/// A run that goes wrong (a column released with a lateral stress a thousand
/// times its weight bursts out over the walls) stops as `diverged` with a
/// diagnosis and its last good frame. (A material too soft to hold itself
/// up no longer serves: the tank walls' contact keeps it in the tank.)
#[test]
fn diverging_run_stops_with_a_diagnosis_and_the_last_good_frame() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("div");
    let out = talus(&[
        "run",
        "cases/bui2008.toml",
        "--set",
        "resolution.dx=0.01",
        "--set",
        "initial_stress.k0=1000",
        "--set",
        "time.end=0.5",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("diverged") && err.contains("left the domain"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&out_dir.join("summary.json"))).unwrap();
    assert_eq!(summary["status"], "diverged");
    assert!(
        summary["diagnosis"]
            .as_str()
            .unwrap()
            .contains("soil particle")
    );
    assert!(out_dir.join("frames/last_good.vtu").exists());
    assert!(read(&out_dir.join("final.csv")).lines().count() > 50);
}

/// Run outside the checkout: the bench carries its cases.
#[test]
fn quick_bench_writes_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("bench.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["bench", "--quick", "--threads", "1,2", "--json"])
        .arg(&json)
        .current_dir(dir.path())
        .output()
        .expect("talus runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("pairs/s"));
    let rows: serde_json::Value = serde_json::from_str(&read(&json)).unwrap();
    let rows = rows.as_array().unwrap();
    // Four cases (2D, 3D, 3D on a flat terrain, the Yigong field case) on
    // 1 and 2 threads.
    assert_eq!(rows.len(), 8);
    for r in rows {
        assert!(r["particle_steps_per_s"].as_f64().unwrap() > 0.0);
        assert!(r["mean_neighbours"].as_f64().unwrap() > 10.0);
        assert!(r["peak_rss_bytes"].as_u64().unwrap() > 0);
        assert!(r["wall_s_per_simulated_s"].as_f64().unwrap() > 0.0);
    }
    let terrain = rows
        .iter()
        .find(|r| r["case"] == "yigong 70k/200k")
        .unwrap();
    assert!(terrain["boundary"].as_u64().unwrap() > 2 * terrain["moving"].as_u64().unwrap());
    let field = rows
        .iter()
        .find(|r| r["case"] == "yigong field 64 m")
        .unwrap();
    // The terrain held near the flow: some, not the whole (ten times the soil).
    let held = field["boundary"].as_u64().unwrap();
    assert!(
        held > 0 && held < 10 * field["moving"].as_u64().unwrap(),
        "{held}"
    );
}
