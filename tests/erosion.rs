//! Entrainment of an erodible layer (`[erodible]`): a tank's column on a
//! layer over the floor. The layer is soil of its own material at rest; the
//! flow takes it along through the mechanics alone, and what moved more
//! than a spacing counts as entrained (docs/PHYSICS.md section 7). The
//! field case's test is in tests/field.rs.

mod common;

use common::talus;

/// The summary of the tank case `text` run with `sets` into `dir`.
fn run(dir: &std::path::Path, text: &str, sets: &[&str]) -> serde_json::Value {
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    for s in sets {
        args.extend_from_slice(&["--set", s]);
    }
    let o = talus(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// A column 5 cm wide and 10 cm high on a cohesionless layer 1 cm thick
/// (two spacings, phi 20) over a 30 cm floor collapses into the layer and
/// takes part of it along (measured: 7.0e-4 m^2, front 0.21 m); with 100
/// kPa of cohesion the layer holds (nothing entrained, front 0.18 m). The
/// front is the flow's, not the layer's (which covers the whole floor).
#[test]
fn a_collapse_entrains_a_weak_layer_on_the_floor() {
    let text = format!(
        "{}[erodible]\nthickness = 0.01\nfriction_angle = 20.0\n",
        common::COLUMN_2D
            .replace("height = 0.05", "height = 0.1")
            .replace("[domain]\nlength = 0.05", "[domain]\nlength = 0.3")
            .replace("end = 0.1", "end = 0.4")
    );
    let dir = tempfile::tempdir().unwrap();
    let headline = |cohesion: &str| {
        let s = run(
            dir.path(),
            &text,
            &[&format!("erodible.cohesion={cohesion}")],
        );
        let h = s["headline"].clone();
        let (front, entrained) = (
            h["front_m"].as_f64().unwrap(),
            h["entrained_volume_m3"].as_f64().unwrap(),
        );
        println!("layer cohesion {cohesion} Pa: front {front} m, entrained {entrained:.3e} m^2");
        (front, entrained)
    };
    let (front, weak) = headline("0.0");
    let (_, strong) = headline("1.0e5");
    // The column holds 0.005 m^2; the layer 0.003.
    assert!(weak > 2e-4, "entrained {weak} m^2");
    assert!(
        strong < 0.1 * weak,
        "the strong layer lost {strong} m^2, the weak {weak}"
    );
    assert!(front > 0.06 && front < 0.29, "front {front} m");
}

/// A tank's layer thinner than half a spacing would hold no particle: a
/// one-line error naming the key, not a silent rigid floor.
#[test]
fn a_tank_layer_thinner_than_half_a_spacing_is_refused() {
    let text = format!("{}[erodible]\nthickness = 0.001\n", common::COLUMN_2D);
    common::assert_rejected(&text, &[], &["erodible.thickness", "0.001"]);
}
