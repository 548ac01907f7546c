//! Hostile input and damaged files (issue 12): every one is refused with one
//! line naming the file and the key or problem, before anything large is
//! allocated and before a run starts; nothing panics or aborts.

mod common;

use common::{FIELD_2D, assert_rejected, talus};

/// Terrain heights beyond what the lattice can resolve (a profile point at
/// z = 9.2e18 m made `check` loop, allocating until the process aborted).
#[test]
fn absurd_terrain_heights_are_refused() {
    assert_rejected(
        FIELD_2D,
        &[
            "--set",
            "terrain.profile=[[0.0, 0.0], [30.0, 9.2e18], [60.0, 0.0]]",
        ],
        &["terrain.profile", "heights within +-1e5 m"],
    );
    assert_rejected(
        FIELD_2D,
        &[
            "--set",
            "release.thickness_profile=[[8.0, 1e300], [12.0, 2.0]]",
        ],
        &["release.thickness_profile", "heights within"],
    );
}

/// Runs the coarse Bui case for a few steps into `out` (its checkpoint
/// written at the end).
fn short_run(out: &std::path::Path) -> std::process::Output {
    talus(&[
        "run",
        "cases/bui2008.toml",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "resolution.dx=0.01",
        "--set",
        "time.end=0.01",
        "--set",
        "output.frames=\"none\"",
    ])
}

/// As `short_run`, which must succeed.
fn completed_run(out: &std::path::Path) {
    let o = short_run(out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Resumes `dir`; returns whether it succeeded and its stderr.
fn resume(dir: &std::path::Path) -> (bool, String) {
    let o = talus(&["resume", dir.to_str().unwrap(), "--quiet"]);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A checkpoint with any bit flipped is refused with one line, never
/// resumed (13 of 20 one-bit flips resumed to different results before
/// the checksum).
#[test]
fn a_damaged_checkpoint_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    completed_run(&out);
    let file = out.join("checkpoint.bin");
    let good = std::fs::read(&file).unwrap();
    let mut seed: u64 = 0x1234_5678;
    for _ in 0..20 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let bit = (seed >> 11) as usize % (8 * good.len());
        let mut bad = good.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        std::fs::write(&file, &bad).unwrap();
        let (ok, err) = resume(&out);
        assert!(!ok, "bit {bit} flipped: resumed");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains("checkpoint.bin"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    std::fs::write(&file, &good[..good.len() / 2]).unwrap();
    let (ok, err) = resume(&out);
    assert!(!ok && err.contains("damaged"), "truncated: {err}");
    std::fs::write(&file, &good).unwrap();
    let (ok, err) = resume(&out);
    assert!(ok, "the intact checkpoint: {err}");
}

/// The case inside a checkpoint goes through the checks of a case file
/// (a Poisson ratio of 9.3 written into a checkpoint was resumed before).
#[test]
fn the_case_in_a_checkpoint_is_checked_on_resume() {
    use talus::checkpoint::{self, Checkpoint};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    completed_run(&out);
    let (dim, payload) = checkpoint::read(&out).unwrap();
    assert_eq!(dim, 2);
    let mut c = Checkpoint::<2>::decode(&payload).unwrap();
    c.case.material.poisson_ratio = 9.3;
    c.write(&out).unwrap();
    let (ok, err) = resume(&out);
    assert!(!ok, "resumed a Poisson ratio of 9.3");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for needle in ["checkpoint.bin", "material.poisson_ratio", "9.3"] {
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
}

/// What `run` cannot do is refused by `check`: non-finite numbers, step and
/// frame counts beyond their stated limits, no boundary layer, reference
/// files that are empty or missing (each was accepted before, and failed
/// or filled the disk only once running).
#[test]
fn check_refuses_what_run_cannot_do() {
    use common::COLUMN_2D as GOOD;
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    let empty = format!("reference.surface=\"{}\"", empty.display());
    let cases: [(&[&str], &[&str]); 11] = [
        // The fuzz campaign's finding: a boundary lattice of 1e5 layers
        // took the process down by memory before (docs/usage.md "Reliability").
        (&["boundary.layers=100000"], &["boundary.layers", "[1, 20]"]),
        (&["resolution.dx=2e-6"], &["resolution.dx", "GiB"]),
        (&["initial_stress.k0=nan"], &["initial_stress.k0", "NaN"]),
        (&["checkpoint.interval=nan"], &["checkpoint.interval"]),
        (&["checkpoint.interval=-1"], &["checkpoint.interval", "> 0"]),
        (&["boundary.layers=0"], &["boundary.layers", "[1, 20]"]),
        (
            &[
                "material.youngs_modulus=1e308",
                "material.density=1e-300",
                "time.end=1e8",
                "time.output_interval=1e5",
            ],
            &["time.max_steps", "material.youngs_modulus"],
        ),
        (
            &["time.output_interval=1e-300"],
            &["time.output_interval", "time.max_frames"],
        ),
        (&[&empty], &["reference.surface", "at least two"]),
        (&["reference.failure=\"\""], &["reference.failure"]),
        (&["time.end=1e308"], &["time.output_interval"]),
    ];
    for (sets, needles) in cases {
        let args: Vec<&str> = sets.iter().flat_map(|s| ["--set", s]).collect();
        assert_rejected(GOOD, &args, needles);
    }
    // The limits are overrides, not walls: raised, the same case passes.
    let (ok, err, _) = common::check_text(
        GOOD,
        &[
            "--set",
            "time.output_interval=1e-4",
            "--set",
            "time.max_frames=1000",
        ],
    );
    assert!(ok, "{err}");
}

/// A case name is one folder name: `out/<name>` never escapes `out/` nor
/// is `out/` itself.
#[test]
fn case_names_are_single_folder_names() {
    use common::COLUMN_2D as GOOD;
    for name in ["../../escape", "", "a/b", ".."] {
        let set = format!("name={name:?}");
        assert_rejected(
            GOOD,
            &["--set", &set],
            &["key `name`", "single folder name"],
        );
    }
}

/// Command-line errors are one line, and long values are cut.
#[test]
fn argument_errors_are_one_line_and_cut_long_values() {
    let o = talus(&["run", "cases/bui2008.toml", "--threads", "-1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("error:"), "{err}");
    let long = format!("name=\"{}\"", "x".repeat(4096));
    let o = talus(&["check", "cases/bui2008.toml", "--set", &long]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.len() < 400, "a {} byte line: {err}", err.len());
    assert!(
        err.contains("key `name`") && err.contains("bytes)"),
        "{err}"
    );
}

/// A second run into a folder a run is writing is refused (two runs
/// interleaved their files before), and the first is not disturbed.
#[test]
fn a_run_folder_is_taken_by_one_run_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let args = |out: &std::path::Path| {
        vec![
            "run".to_string(),
            "cases/bui2008.toml".into(),
            "--quiet".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
            "--set".into(),
            "resolution.dx=0.005".into(),
        ]
    };
    let mut first = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args(&out))
        .current_dir(common::root())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !out.join("series.csv").exists() && started.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args(&out))
        .current_dir(common::root())
        .output()
        .unwrap();
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().unwrap();
    first.wait().unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        still_running,
        "the first run ended before the second started"
    );
    assert!(!second.status.success(), "the second run was let in");
    assert!(err.contains("another talus run"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

/// An output that cannot be written stops the run with status `failed`,
/// the file named, no temporary left behind (here `series.csv` is blocked
/// by a folder where its temporary goes, as a full disk would refuse it).
#[test]
fn a_failed_write_names_the_file_and_ends_the_run_as_failed() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir_all(out.join("series.csv.tmp")).unwrap();
    let o = short_run(&out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "a run with an unwritable series.csv succeeded"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("series.csv") && err.contains("failed"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert!(
        summary["diagnosis"]
            .as_str()
            .unwrap()
            .contains("series.csv")
    );
    assert!(out.join("checkpoint.bin").exists(), "no checkpoint kept");
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .chain(std::fs::read_dir(out.join("frames")).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") && n != "series.csv.tmp")
        .collect();
    assert!(stray.is_empty(), "temporaries left: {stray:?}");
}

/// A DEM with no-data cells under the release is named as the problem
/// (the error blamed the release raster before).
#[test]
fn a_dem_with_holes_under_the_release_names_the_dem() {
    let dir = tempfile::tempdir().unwrap();
    let grid = |values: &dyn Fn(usize, usize) -> f64| {
        let mut text =
            "ncols 10\nnrows 10\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n"
                .to_string();
        for row in 0..10 {
            let line: Vec<String> = (0..10).map(|col| values(row, col).to_string()).collect();
            text += &(line.join(" ") + "\n");
        }
        text
    };
    let centre = |row: usize, col: usize| (3..7).contains(&row) && (3..7).contains(&col);
    let dem = dir.path().join("dem.asc");
    let thickness = dir.path().join("thickness.asc");
    std::fs::write(
        &dem,
        grid(&|r, c| if r == 5 && c == 5 { -9999.0 } else { 100.0 }),
    )
    .unwrap();
    std::fs::write(
        &thickness,
        grid(&|r, c| if centre(r, c) { 5.0 } else { 0.0 }),
    )
    .unwrap();
    let text = format!(
        r#"
name = "holes"
dimension = 3
[resolution]
dx = 5.0
[time]
end = 1.0
[material]
density = 2000.0
youngs_modulus = 1.0e7
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[terrain]
dem = "{}"
[release]
thickness = "{}"
"#,
        dem.display(),
        thickness.display()
    );
    assert_rejected(
        &text,
        &[],
        &["terrain.dem", "no-data cells under the release"],
    );
}

/// `talus animate` and `talus report` on folders that are not finished
/// runs, or whose files are damaged: one line naming the file, no panic.
#[test]
fn damaged_run_folders_are_refused_by_animate_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let o = talus(&[
        "run",
        "cases/bui2008.toml",
        "--quiet",
        "--out",
        run.to_str().unwrap(),
        "--set",
        "resolution.dx=0.02",
        "--set",
        "time.end=0.05",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let refused = |args: &[&str], want: &[&str]| {
        let o = talus(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: `{w}` not in {err}");
        }
    };
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let e = empty.to_str().unwrap();
    refused(
        &["report", e],
        &["summary.json", "not a finished run folder"],
    );
    refused(&["animate", e], &["summary.json"]);
    let r = run.to_str().unwrap();
    refused(&["animate", r, "--fps", "0"], &["--fps"]);
    // A frame cut short, a series with a row of garbage, a summary that is not one.
    let frame = run.join("frames/frame_0001.vtu");
    let bytes = std::fs::read(&frame).unwrap();
    std::fs::write(&frame, &bytes[..bytes.len() / 2]).unwrap();
    refused(&["animate", r], &["frame_0001.vtu", "truncated"]);
    let series = std::fs::read_to_string(run.join("series.csv")).unwrap();
    std::fs::write(run.join("series.csv"), format!("{series}x,y\n")).unwrap();
    refused(&["report", r], &["series.csv", "row"]);
    std::fs::write(run.join("summary.json"), "{\"settings\": 3}").unwrap();
    refused(&["report", r], &["summary.json", "settings"]);
}
