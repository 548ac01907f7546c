//! `talus check`'s estimates against the runs they estimate. Alone in
//! its binary: a wall time measured beside other tests measures them too.

mod common;
use common::talus;
use std::path::Path;
use std::time::Instant;

/// The number after `before` and up to the next space in `text`.
fn number_after(text: &str, before: &str) -> Option<f64> {
    text.split(before).nth(1)?.split(' ').next()?.parse().ok()
}

/// `talus check`'s estimates of `case` with `sets` and what its run into
/// `out` took: the memory (check, run's peak, MiB) and the wall time
/// (check, run measured around it, s).
fn estimate_and_run(case: &str, sets: &[&str], out: &Path) -> ((f64, f64), (f64, f64)) {
    let mut args = vec![case];
    for s in sets {
        args.extend(["--set", s]);
    }
    let check = talus(&[&["check"][..], &args].concat());
    let text = String::from_utf8_lossy(&check.stdout).into_owned()
        + &String::from_utf8_lossy(&check.stderr);
    let memory = number_after(&text, "memory about ")
        .unwrap_or_else(|| panic!("{case}: no memory in {text}"));
    let wall = number_after(&text, "estimated wall time ")
        .unwrap_or_else(|| panic!("{case}: no wall time in {text}"));
    let out = out.to_str().unwrap();
    let start = Instant::now();
    let run = talus(&[&["run"][..], &args, &["--out", out, "--quiet"]].concat());
    let took = start.elapsed().as_secs_f64();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{out}/summary.json")).unwrap())
            .unwrap();
    let peak = summary["peak_resident_bytes"].as_f64().unwrap() / 1048576.0;
    println!("{case}: memory {memory} / {peak:.1} MiB, wall {wall} / {took:.2} s");
    ((memory, peak), (wall, took))
}

/// `talus check` estimates the memory and the wall time a run takes:
/// within 25 % of the peak resident memory the run reports
/// (`summary.json`) and of the run's wall time measured around it, back to
/// back, on a tank (Bui et al. 2008 at dx 5 mm, to rest) and on a field
/// case (the Frank Slide at dx 40 m, to rest), the animation, which the
/// estimate leaves out, off. A flow that spreads far grows the terrain
/// held beyond what the first steps show (docs/field.md). This VM's speed
/// moves by up to a third within a minute (the same check read 7.3 to
/// 12.3 s): a wall time outside the bound is measured once more, check
/// and run, and the second pair decides; an estimate that is wrong fails
/// both.
#[test]
fn check_estimates_the_memory_and_the_wall_time_a_run_takes() {
    let dir = tempfile::tempdir().unwrap();
    for (case, sets) in [
        (
            "cases/bui2008.toml",
            ["resolution.dx=0.005", "output.animation=false"],
        ),
        (
            "cases/frank_slide.toml",
            ["resolution.dx=40", "output.animation=false"],
        ),
    ] {
        let out = dir.path().join(case.replace('/', "_"));
        let ((memory, peak), (mut wall, mut took)) = estimate_and_run(case, &sets, &out);
        assert!(
            (memory / peak - 1.0).abs() <= 0.25,
            "{case}: check says {memory} MiB, the run took {peak:.1} MiB"
        );
        if (wall / took - 1.0).abs() > 0.25 {
            (_, (wall, took)) = estimate_and_run(case, &sets, &out.with_extension("again"));
        }
        assert!(
            (wall / took - 1.0).abs() <= 0.25,
            "{case}: check says {wall} s, the run took {took:.2} s"
        );
    }
}
