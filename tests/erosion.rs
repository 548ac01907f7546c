//! Entrainment of an erodible layer (`[erodible]`): a tank's column on a
//! layer over the floor. The layer is soil of its own material at rest; the
//! flow takes it along through the mechanics alone, and what moved more
//! than a spacing counts as entrained (docs/PHYSICS.md section 7). The
//! field case's test is in tests/field.rs. A layer thinner than the
//! particles resolve, taken by the growth rate (`erodible.growth_rate`):
//! the last tests.

mod common;

use common::talus;
use talus::integrator::Integrator;
use talus::particles::ERODIBLE;
use talus::scene::Scene;
use talus::simulation::Simulation;
use talus::space::Vector;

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

/// A layer over a floor that is not a whole number of spacings (0.1 m at
/// dx 0.0033333333: 30.000003 of them) fills it in whole spacings, every
/// particle within the tank and a spacing from the nearest wall particle
/// (rounded up, its last particle lay on the end wall's first and a run at
/// 22 degrees diverged).
#[test]
fn a_layer_on_a_floor_of_no_whole_number_of_spacings_keeps_off_the_walls() {
    let text = format!(
        "{}[erodible]\nthickness = 0.01\n",
        common::COLUMN_2D
            .replace("dx = 0.005", "dx = 0.0033333333")
            .replace("[domain]\nlength = 0.05", "[domain]\nlength = 0.1")
    );
    let case = common::case(&text, &[]);
    let sim = Simulation::<2>::new(case.clone(), Scene::build(&case).unwrap());
    let dx = case.resolution.dx;
    let layer = sim.soil.material.iter().filter(|&&k| k == ERODIBLE).count();
    assert_eq!(layer, 30 * 3, "30 columns of 3 rows");
    assert_eq!(
        sim.soil.len() - layer,
        15 * 15,
        "the column of 0.05 m, 15 spacings"
    );
    for x in &sim.soil.x {
        assert!((0.0..=0.1).contains(&x[0]), "a particle at x = {}", x[0]);
        let nearest = sim
            .walls
            .x
            .iter()
            .map(|w| (w - x).norm())
            .fold(f64::MAX, f64::min);
        assert!(
            nearest > 0.99 * dx,
            "a particle at {x:?} lies {nearest} m from a wall particle"
        );
    }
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
        // series.csv follows what the flow has taken: none at first, the
        // summary's at the end.
        let series = std::fs::read_to_string(dir.path().join("out/series.csv")).unwrap();
        let taken: Vec<f64> = (series.lines().skip(1))
            .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(taken[0], 0.0);
        assert!((taken.last().unwrap() - entrained).abs() <= 1e-9 * entrained.max(1e-9));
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

/// A block 18 m long and 4 m thick released on a 30 degree slope (Coulomb
/// floor, mu 0.3) over an erodible layer 10 m deep, taken at the growth rate
/// `E_s` (1/m), with `overrides`.
const GROWING_BLOCK: &[&str] = &[
    "material.cohesion=0.0",
    "terrain.profile=[[0.0, 57.7], [100.0, 0.0], [160.0, 0.0]]",
    "release.thickness_profile=[[10.0, 0.0], [12.0, 4.0], [30.0, 4.0], [32.0, 0.0]]",
    "erodible.depth_profile=[[0.0, 10.0], [160.0, 10.0]]",
    "erodible.growth_rate=0.02",
    "boundary.condition=\"friction\"",
    "boundary.friction={ law = \"coulomb\", mu = 0.3 }",
];

/// McDougall & Hungr's growth law, `V = V_0 exp(E_s s)` with `s` the
/// distance the flow's centre of mass travels (`entrainment` says why the
/// columns give it where the flow moves one way), over 4 s of the sliding
/// block (it grows by some 40 %): the eroded volume is `E_s int |P|/rho dt`
/// within 1 %, and the law within 1 % (measured 0.2 % under it: what the
/// columns owe, carried by the flow but not yet particles, does not erode). The
/// bookkeeping is exact: the layer's
/// depth lost is the particles made plus what the columns still owe, the
/// soil holds the release and the particles made, each of the layer's
/// material and mass, and none is made where the layer is used up.
#[test]
fn a_block_grows_on_a_thin_layer_as_mcdougall_and_hungrs_law() {
    let case = common::case(common::FIELD_2D, GROWING_BLOCK);
    let (dx, rate, end) = (case.resolution.dx, 0.02, 4.0);
    let scene = Scene::build(&case).unwrap();
    let mut sim = Simulation::<2>::new(case, scene);
    let (released, v0) = (sim.soil.len(), sim.initial_volume());
    let depth: f64 = sim.entrainment.as_ref().unwrap().left.iter().sum::<f64>() * dx;
    let mut integrator = Integrator::new(&sim);
    let (mut s, mut predicted) = (0.0, 0.0);
    while sim.time < end {
        integrator.step(&mut sim).unwrap();
        // The flow the step's erosion saw (the particles owed are made at
        // the next step's start).
        let soil = &sim.soil;
        let (mass, momentum) = (0..soil.len()).fold((0.0, Vector::<2>::zeros()), |(m, p), i| {
            (m + soil.mass[i], p + soil.v[i] * soil.mass[i])
        });
        s += momentum.norm() / mass * sim.dt;
        predicted += rate * momentum.norm() / 2000.0 * sim.dt;
    }
    let layer = sim.entrainment.as_ref().unwrap();
    let eroded = depth - layer.left.iter().sum::<f64>() * dx;
    let owed: f64 = layer.owed.iter().sum();
    let count: u32 = layer.made.iter().sum();
    let particle = dx * dx;
    assert!(
        (eroded - (count as f64 * particle + owed)).abs() < 1e-9 * eroded,
        "eroded {eroded} m^2 against {count} particles made and {owed} m^2 owed"
    );
    assert_eq!(sim.soil.len(), released + count as usize);
    let of_layer = sim.soil.material.iter().filter(|&&k| k == ERODIBLE).count();
    assert_eq!(of_layer, count as usize);
    assert!((sim.entrained_volume() - count as f64 * particle).abs() < 1e-9);
    let law = v0 * (rate * s).exp();
    let grown = v0 + eroded;
    println!(
        "V0 {v0:.2} m^2, eroded {eroded:.2} m^2 ({count} particles, {owed:.2} owed) after the \
         centre of mass travelled {s:.2} m: V0 + eroded {grown:.2} against V0 exp(E_s s) \
         {law:.2}; E_s int |P|/rho dt {predicted:.2}"
    );
    // The columns' sum of |P_c| is the flow's |P| where it moves one way.
    assert!(
        (eroded - predicted).abs() < 0.01 * eroded,
        "eroded {eroded} m^2 against E_s int |P|/rho dt = {predicted}"
    );
    assert!(grown > 1.3 * v0, "the block grew to {grown} m^2 from {v0}");
    assert!(
        (grown - law).abs() < 0.01 * law,
        "V0 + eroded {grown} m^2 against the law's {law}"
    );
}

/// The same block through `talus run` on a layer 0.3 m deep (less than a
/// spacing: no particle could resolve it), to 6 s: the volumes of the
/// summary add up (released + entrained = deposit + left the terrain +
/// entrained but not yet made into particles), the erosion map holds the
/// entrained volume and is nowhere deeper than the layer, and the layer is
/// used up under the path (the block is 4 m thick).
#[test]
fn a_run_on_a_thin_layer_accounts_for_what_it_entrains() {
    let dir = tempfile::tempdir().unwrap();
    let mut sets: Vec<&str> = GROWING_BLOCK.to_vec();
    sets.extend([
        "erodible.depth_profile=[[0.0, 0.3], [160.0, 0.3]]",
        "time.end=6.0",
        "time.output_interval=1.0",
    ]);
    let summary = run(dir.path(), common::FIELD_2D, &sets);
    let (released, entrained, unmade) = volumes_add_up(&summary["field"]);
    assert!((released - 80.0).abs() < 1e-9, "released {released} m^2");
    let csv = std::fs::read_to_string(dir.path().join("out/hazard.csv")).unwrap();
    let mut rows = csv.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = head.iter().position(|h| *h == "erosion_depth").unwrap();
    let depths: Vec<f64> = rows
        .map(|r| r.split(',').nth(col).unwrap().parse().unwrap_or(0.0))
        .collect();
    // What is owed lies within half a particle (dx^2 = 0.25 m^2) per block
    // of three columns the flow eroded, either way (one block of margin for
    // the map's columns against the layer's). Measured 1.2 % of the
    // entrained volume on one build, 4.6 to 7.3 % on this and the one
    // before with the spacing scaled by 1 +- 1e-8 (the run's outcome is
    // as chaotic as a collapse's: docs/validation.md).
    let blocks: std::collections::BTreeSet<usize> = (0..depths.len())
        .filter(|&k| depths[k] > 0.0)
        .map(|k| k / 3)
        .collect();
    let bound = 0.5 * 0.25 * (blocks.len() + 1) as f64;
    assert!(
        unmade.abs() < bound,
        "{unmade} of {entrained} m^2 not made, over {} blocks",
        blocks.len()
    );
    let on_map: f64 = depths.iter().sum::<f64>() * 0.5;
    assert!(
        (on_map - entrained).abs() < 1e-9 * entrained,
        "map {on_map} against {entrained}"
    );
    let deepest = depths.iter().copied().fold(0.0, f64::max);
    assert!(
        deepest <= 0.3 + 1e-9,
        "{deepest} m eroded from a layer of 0.3 m"
    );
    let used_up = depths.iter().filter(|&&d| d >= 0.3 - 1e-9).count();
    assert!(
        entrained > 5.0 && used_up > 20,
        "{entrained} m^2, {used_up} cells used up"
    );
}

/// In a tank the growth rate takes a layer under the floor (its depth
/// `erodible.thickness`, here 2 mm: less than half a spacing, which no
/// particle could resolve). The column stands on the floor, no particle of
/// the layer there at t = 0; as the column (5 cm by 10 cm, dx 5 mm)
/// collapses over 0.3 s the flow erodes the layer where it runs (E_s 1 /m)
/// and not beyond its front, the books close (the depth lost is the
/// particles made plus what the columns owe), the particles are the
/// layer's, made on the floor, and the entrained volume is theirs.
#[test]
fn a_tank_collapse_grows_on_a_layer_under_the_floor() {
    let text = format!(
        "{}[erodible]\nthickness = 0.002\ngrowth_rate = 1.0\nfriction_angle = 20.0\n",
        common::COLUMN_2D
            .replace("height = 0.05", "height = 0.1")
            .replace("[domain]\nlength = 0.05", "[domain]\nlength = 0.3")
    );
    let case = common::case(&text, &[]);
    let dx = case.resolution.dx;
    let mut sim = Simulation::<2>::new(case.clone(), Scene::build(&case).unwrap());
    let released = sim.soil.len();
    assert_eq!(released, 200, "the column alone");
    assert!(sim.soil.material.iter().all(|&k| k != ERODIBLE));
    let lowest = sim.soil.x.iter().map(|x| x[1]).fold(f64::MAX, f64::min);
    assert!(
        (lowest - 0.5 * dx).abs() < 1e-12,
        "the column stands on the floor at {lowest}"
    );
    let layer = sim.entrainment.as_ref().unwrap();
    assert_eq!(layer.left.len(), 60, "a column per spacing of the floor");
    let mut integrator = Integrator::new(&sim);
    let mut reach = 0.0f64;
    while sim.time < 0.3 {
        integrator.step(&mut sim).unwrap();
        reach = sim.soil.x.iter().map(|x| x[0]).fold(reach, f64::max);
    }
    let layer = sim.entrainment.as_ref().unwrap();
    let eroded = (0.002 * 60.0 - layer.left.iter().sum::<f64>()) * dx;
    let owed = layer.unmade();
    let count: u32 = layer.made.iter().sum();
    println!(
        "eroded {eroded:.3e} m^2: {count} particles made, {owed:.3e} owed; the flow reached \
         {reach:.3} m"
    );
    assert!(count >= 5, "{count} particles made");
    assert!(
        (eroded - (count as f64 * dx * dx + owed)).abs() < 1e-12,
        "eroded {eroded} m^2 against {count} particles made and {owed} owed"
    );
    assert_eq!(sim.soil.len(), released + count as usize);
    let of_layer = sim.soil.material.iter().filter(|&&k| k == ERODIBLE).count();
    assert_eq!(of_layer, count as usize);
    assert!((sim.entrained_volume() - count as f64 * dx * dx).abs() < 1e-12);
    for (c, &left) in layer.left.iter().enumerate() {
        assert!((0.0..=0.002).contains(&left), "column {c}: {left} m left");
        if (c as f64) * dx > reach + dx {
            assert_eq!(left, 0.002, "column {c} beyond the flow's reach {reach} m");
        }
    }
}

/// The growth rate takes a tank's layer by its thickness, and is within
/// (0, 100] per metre.
#[test]
fn a_growth_rate_needs_a_tanks_thickness_and_a_range() {
    let text = format!("{}[erodible]\ngrowth_rate = 0.01\n", common::COLUMN_2D);
    common::assert_rejected(&text, &[], &["erodible.thickness", "missing"]);
    let field = format!(
        "{}[erodible]\ndepth_profile = [[0.0, 1.0], [60.0, 1.0]]\n",
        common::FIELD_2D
    );
    for bad in ["0.0", "200.0"] {
        let set = format!("erodible.growth_rate={bad}");
        common::assert_rejected(
            &field,
            &["--set", &set],
            &["erodible.growth_rate", "(0, 100]"],
        );
    }
}

/// A growing block checkpointed after 1,000 steps and resumed from the file
/// ends the next 1,000 bit for bit as the run never stopped: the columns'
/// layer, what they owe and the particles made are in the checkpoint.
#[test]
fn a_growing_run_resumes_from_its_checkpoint_bit_for_bit() {
    let case = common::case(common::FIELD_2D, GROWING_BLOCK);
    let mut straight = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&straight);
    for _ in 0..1000 {
        integrator.step(&mut straight).unwrap();
    }
    let (mut resumed, mut again) = common::through_checkpoint_of(&straight, &integrator);
    for _ in 0..1000 {
        integrator.step(&mut straight).unwrap();
        again.step(&mut resumed).unwrap();
    }
    let made = straight
        .entrainment
        .as_ref()
        .unwrap()
        .made
        .iter()
        .sum::<u32>();
    assert!(made > 10, "{made} particles made");
    let bits = |sim: &Simulation<2>| -> Vec<u64> {
        let layer = sim.entrainment.as_ref().unwrap();
        let x = sim.soil.x.iter().flat_map(|x| x.iter().copied());
        let v = sim.soil.v.iter().flat_map(|v| v.iter().copied());
        x.chain(v)
            .chain(layer.left.iter().copied())
            .chain(layer.owed.iter().copied())
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(straight.soil.id, resumed.soil.id);
    assert!(bits(&straight) == bits(&resumed), "the resumed run differs");
}

/// In 3D on a DEM (Mt St Helens 2021 at dx 8 m, 20 s, the example layer
/// 4 m deep taken by a growth rate of 0.01 /m), the volumes add up
/// (released + entrained = deposit + left + not yet made) and the erosion
/// map's volume is the columns' loss, nowhere deeper than the layer.
/// (Measured: 3,165 m^3 entrained, four particles of 512 m^3 made, 1,117
/// m^3 carried unmade: at dx 8 m a particle is a tenth of the layer under
/// a block.)
#[test]
fn a_growth_rate_on_a_dem_accounts_for_what_it_entrains() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = talus(&[
        "run",
        "cases/mt_st_helens_2021.toml",
        "--set",
        "resolution.dx=8",
        "--set",
        "time.end=20",
        "--set",
        "erodible.depth=\"data/mt_st_helens_2021/example_erodible.asc\"",
        "--set",
        "erodible.growth_rate=0.01",
        "--set",
        "output.frames=\"none\"",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (released, entrained, _) = volumes_add_up(&summary["field"]);
    assert!(
        entrained > 0.1 * released && entrained < 9.0e4,
        "{entrained} m^3"
    );
    let erosion = talus::terrain::raster::Raster::read(&out.join("erosion_depth.asc")).unwrap();
    let deepest = erosion
        .values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    assert!(
        deepest <= 4.0 + 1e-9,
        "{deepest} m eroded from a layer 4 m deep"
    );
}

/// A field summary's volumes with a growth rate: released + entrained =
/// deposit + left the terrain + not yet made into particles (to 1e-9);
/// (released, entrained, unmade).
fn volumes_add_up(f: &serde_json::Value) -> (f64, f64, f64) {
    let number = |k: &str| f[k].as_f64().unwrap_or_else(|| panic!("{k} in {f}"));
    let (released, entrained) = (number("released_volume_m3"), number("entrained_volume_m3"));
    let (deposit, left) = (
        number("deposit_volume_m3"),
        number("left_terrain_volume_m3"),
    );
    let unmade = number("unmade_volume_m3");
    println!(
        "released {released} + entrained {entrained} = deposit {deposit} + left {left} + \
         unmade {unmade}"
    );
    assert!(
        (released + entrained - deposit - left - unmade).abs() < 1e-9 * released,
        "released {released} + entrained {entrained} against deposit {deposit} + left {left} \
         + unmade {unmade}"
    );
    (released, entrained, unmade)
}

/// `talus check` counts a layer's particles by plan column and says when it
/// is too thin to hold on a slope (`plan::RESOLVED_LAYER`; a layer of two
/// spacings creeps at 19 degrees, one of three fails at 22, one of four
/// holds: docs/validation.md).
#[test]
fn check_says_when_a_layer_is_too_thin_to_hold_on_a_slope() {
    let geostatic = "stress = \"initial_stress\"\n";
    for (thickness, spacings, thin, stress) in [
        (0.015, 3, Some(1.0), geostatic),
        (0.02, 4, Some(0.0), geostatic),
        (0.015, 3, None, ""),
    ] {
        let text = format!(
            "{}[erodible]\nthickness = {thickness}\n{stress}",
            common::COLUMN_2D
        );
        let plan = talus::plan::Plan::of(&common::case(&text, &[])).unwrap();
        assert_eq!(plan.erodible_spacings, Some((spacings, thin)));
        let says = plan.to_string();
        assert!(
            says.contains(&format!("{spacings} spacings thick")),
            "{says}"
        );
        assert_eq!(
            says.contains("note: a layer under 4 spacings"),
            thin.is_some_and(|t| t > 0.5),
            "{says}"
        );
        assert_eq!(
            says.contains("at rest on its slope"),
            thin.is_none(),
            "{says}"
        );
    }
}

/// The Mangeney beads' layer of `thickness` m alone on a 3 m plane at
/// `slope` degrees (`cases/mangeney2010_incline16.toml`, dx 5 mm, a column
/// of one particle at the back wall), built with `erodible.stress =
/// stress`, after 3 s: the share of the layer moved more than dx, and the
/// largest mean displacement along the slope of a row of it over the
/// plane's middle third, in spacings.
fn layer_alone(thickness: f64, slope: f64, stress: &str) -> (f64, f64) {
    let dx = 0.005;
    let sets: Vec<String> = vec![
        format!("erodible.thickness={thickness}"),
        format!("erodible.stress=\"{stress}\""),
        format!("column.length={dx}"),
        format!("column.height={dx}"),
        "domain.length=3.0".into(),
        format!("numerics.slope_angle={slope}"),
        format!("resolution.dx={dx}"),
    ];
    let case = talus::case::Case::load(
        &common::root().join("cases/mangeney2010_incline16.toml"),
        &sets,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    // A layer that fails runs off the plane: what moved by then is read.
    while sim.time < 3.0 * (1.0 - 1e-12) && integrator.step_until(&mut sim, 3.0).is_ok() {}
    let layer: Vec<usize> = (0..sim.soil.len())
        .filter(|&i| sim.soil.material[i] == ERODIBLE)
        .collect();
    let moved = layer
        .iter()
        .filter(|&&i| (sim.soil.x[i] - sim.soil.x0[i]).norm() > dx)
        .count();
    let mut rows = std::collections::BTreeMap::<i64, (f64, usize)>::new();
    for &i in layer
        .iter()
        .filter(|&&i| (1.0..2.0).contains(&sim.soil.x0[i][0]))
    {
        let row = rows
            .entry((sim.soil.x0[i][1] / dx).floor() as i64)
            .or_default();
        row.0 += sim.soil.x[i][0] - sim.soil.x0[i][0];
        row.1 += 1;
    }
    let largest = rows
        .values()
        .map(|(s, n)| (s / *n as f64).abs() / dx)
        .fold(0.0, f64::max);
    (moved as f64 / layer.len() as f64, largest)
}

/// A layer of two spacings holds at the beads' repose angle, 23.5 degrees
/// (`erodible.stress = "rest"`, `scene::rest`): over 3 s under 1 % of it
/// moves more than dx and its rows less than 0.1 dx. Built with the case's
/// geostatic stress, the same layer fails there (the slow test below).
#[test]
fn a_layer_of_two_spacings_rests_at_the_repose_angle() {
    let (moved, rows) = layer_alone(0.01, 23.5, "rest");
    assert!(moved < 0.01 && rows < 0.1, "moved {moved}, rows {rows} dx");
}

/// What the test above rests on, both ways (slow: `cargo test --release --
/// --ignored`): the layer built with the case's initial stress fails at
/// 23.5 degrees, where the one at rest holds (62 % of it moved, rows 6.7
/// dx in 3 s; it holds at 19 and 22 degrees, rows 0.002 and 0.012 dx,
/// where with the two-evaluation midpoint step it crept at 19,
/// docs/PHYSICS.md section 8); the one at rest fails above the material's
/// friction angle (26 degrees against 25.5), where no stress holds it.
#[test]
#[ignore]
fn a_layer_with_the_geostatic_stress_fails_where_one_at_rest_holds_and_that_fails_above_phi() {
    let (moved, rows) = layer_alone(0.01, 23.5, "initial_stress");
    assert!(
        moved > 0.2 && rows > 0.5,
        "geostatic: moved {moved}, rows {rows} dx"
    );
    let (moved, _) = layer_alone(0.01, 26.0, "rest");
    assert!(moved > 0.2, "at 26 degrees: moved {moved}");
}
