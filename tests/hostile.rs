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
        &["--set", "release.thickness_profile=[[8.0, 1e300], [12.0, 2.0]]"],
        &["release.thickness_profile", "heights within"],
    );
}

/// Runs the coarse Bui case for a few steps into `out` (its checkpoint
/// written at the end).
fn short_run(out: &std::path::Path) {
    let o = talus(&[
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
    ]);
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
    short_run(&out);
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
    use talus::run::checkpoint::{self, Checkpoint};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    short_run(&out);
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
    let cases: [(&[&str], &[&str]); 9] = [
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
        &["--set", "time.output_interval=1e-4", "--set", "time.max_frames=1000"],
    );
    assert!(ok, "{err}");
}
