//! Field cases: the three shipped sites run coarse end to end (rasters on the
//! DEM's grid, pictures, summary numbers, volumes), a 2D profile case, a
//! killed field run resumed bit for bit, and bad terrain input.

mod common;

use common::{root, talus};
use talus::integrator::Integrator;
use talus::scene::Scene;
use talus::simulation::Simulation;

use std::path::{Path, PathBuf};

/// Runs a shipped case with overrides into `out`; returns summary.json.
fn run(case: &str, out: &Path, sets: &[&str]) -> serde_json::Value {
    let mut args = vec!["run", case, "--quiet", "--out", out.to_str().unwrap()];
    for s in sets {
        args.extend_from_slice(&["--set", s]);
    }
    let o = talus(&args);
    assert!(
        o.status.success(),
        "{case}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The header lines (`key value`) of an ESRI ASCII grid.
fn header(path: &Path) -> Vec<(String, String)> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .take(6)
        .map(|l| {
            let mut w = l.split_whitespace();
            (
                w.next().unwrap().to_lowercase(),
                w.next().unwrap().to_string(),
            )
        })
        .collect()
}

fn number(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The volume bookkeeping of a field run: what was released is on the grid
/// at the end or left the terrain.
fn check_volumes(field: &serde_json::Value) {
    let released = number(field, "released_volume_m3");
    let deposit = number(field, "deposit_volume_m3");
    let lost = number(field, "left_terrain_volume_m3");
    assert!(
        ((deposit + lost) - released).abs() < 1e-6 * released,
        "released {released}, deposit {deposit}, lost {lost}"
    );
}

/// The Frank Slide, coarse (40 m, 560 particles) and short: the rasters are
/// on the DEM's grid with its georeference, every map has its picture, and
/// the summary's numbers are consistent.
#[test]
fn frank_slide_runs_coarse_with_hazard_maps() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("frank");
    let s = run(
        "cases/frank_slide.toml",
        &out,
        &["resolution.dx=40", "time.end=30", "output.frames=\"none\""],
    );
    let dem = header(&root().join("cases/data/frank_slide/Frankslide_topography.asc"));
    for stem in [
        "deposit_thickness",
        "max_depth",
        "max_speed",
        "max_energy",
        "max_pressure",
        "arrival_time",
    ] {
        let h = header(&out.join(format!("{stem}.asc")));
        for (k, key) in ["ncols", "nrows", "xllcorner", "yllcorner", "cellsize"]
            .iter()
            .enumerate()
        {
            assert_eq!(h[k].0, *key);
            let (a, b): (f64, f64) = (h[k].1.parse().unwrap(), dem[k].1.parse().unwrap());
            assert_eq!(a, b, "{stem}: {key}");
        }
        let png = std::fs::metadata(out.join(format!("{stem}.png"))).unwrap();
        assert!(png.len() > 10_000, "{stem}.png is {} bytes", png.len());
    }
    let field = &s["field"];
    check_volumes(field);
    // The release: 36.0e6 m3 in the raster (its README), in particles within 2 %.
    let released = number(field, "released_volume_m3");
    assert!((released / 36.0e6 - 1.0).abs() < 0.02, "{released}");
    let (runout, drop) = (number(field, "runout_m"), number(field, "drop_height_m"));
    assert!(
        runout > 500.0 && drop > 100.0,
        "runout {runout}, drop {drop}"
    );
    assert!((number(field, "h_over_l") - drop / runout).abs() < 1e-12);
    assert!(number(field, "impacted_area_m2") >= number(field, "deposit_area_m2"));
    // The series carries the field columns; the front grows.
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert!(series.starts_with(
        "t,step,dt,kinetic_energy,max_speed,front,height_at_wall,mean_speed,moving_volume,entrained_volume\n"
    ));
    let fronts: Vec<f64> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect();
    assert!(fronts.last().unwrap() > &(fronts[0] + 300.0), "{fronts:?}");
}

/// The Mt St Helens slide: the mass cut out of the DEM by its depth raster
/// (an elevation change, negative) holds the raster's 22,481 m3.
#[test]
fn mt_st_helens_release_holds_the_depth_rasters_volume() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("msh");
    let s = run(
        "cases/mt_st_helens_2021.toml",
        &out,
        &["resolution.dx=5", "time.end=5", "output.frames=\"none\""],
    );
    let field = &s["field"];
    check_volumes(field);
    let by_thickness = number(field, "release_volume_by_thickness_m3");
    assert!(
        (by_thickness / 22_481.0 - 1.0).abs() < 0.01,
        "{by_thickness}"
    );
    let released = number(field, "released_volume_m3");
    assert!((released / 22_481.0 - 1.0).abs() < 0.05, "{released}");
    // The source top lies on the DEM surface (the mass is cut out of it).
    let top = field["source_top"].as_array().unwrap();
    let z = top[2].as_f64().unwrap();
    assert!(z > 189.0 && z < 582.0, "{z}");
}

/// Yigong, coarse (64 m): the profile terrain with its cross-section, the
/// settling stage, and the gauges' arrival times in order along the path.
#[test]
fn yigong_runs_coarse_and_reports_its_gauges() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("yigong");
    let s = run(
        "cases/yigong.toml",
        &out,
        &["resolution.dx=64", "time.end=120", "output.frames=\"none\""],
    );
    let field = &s["field"];
    check_volumes(field);
    let gauges = field["gauges"].as_array().unwrap();
    let arrival = |k: usize| gauges[k]["arrival_s"].as_f64();
    let (floor, bank) = (arrival(0).expect("reached the valley floor"), arrival(1));
    assert!(floor > 5.0, "arrived before the stage released it: {floor}");
    assert!(bank.is_none_or(|b| b >= floor), "{floor} then {bank:?}");
    // The case as given, and the stage that changed its material.
    assert_eq!(s["settings"]["material"]["friction_angle"], 40.0);
    let stage = &s["stages_applied"][0];
    assert_eq!(stage["time"], 5.0);
    assert_eq!(stage["material"]["friction_angle"], 7.4);
}

/// A 2D field case on a profile: one source for both dimensions; the maps
/// go into hazard.csv along x.
#[test]
fn profile_case_in_two_dimensions() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("slope.toml");
    std::fs::write(
        &case,
        r#"
name = "slope"
dimension = 2
[resolution]
dx = 1.0
[time]
end = 6.0
output_interval = 1.0
[material]
density = 2000.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[terrain]
profile = [[0.0, 60.0], [100.0, 2.0], [200.0, 0.0]]
[release]
thickness_profile = [[5.0, 0.0], [10.0, 6.0], [25.0, 6.0], [30.0, 0.0]]
[boundary]
condition = "friction"
friction = { law = "coulomb", mu = 0.3 }
[output]
frames = "none"
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let s = run(case.to_str().unwrap(), &out, &[]);
    let field = &s["field"];
    check_volumes(field);
    // 6 m over 15 m plus two ramps 5 m long: 120 m2.
    let by_thickness = number(field, "release_volume_by_thickness_m3");
    assert!((by_thickness - 120.0).abs() < 1.0, "{by_thickness}");
    let csv = std::fs::read_to_string(out.join("hazard.csv")).unwrap();
    assert!(csv.starts_with(
        "x,ground,deposit_thickness,max_depth,max_speed,max_energy,max_pressure,arrival_time,release_thickness\n"
    ));
    assert_eq!(csv.lines().count(), 201);
    // The flow went downslope: the front beyond the release's end.
    assert!(number(field, "runout_m") > 25.0);
}

/// A field run killed outright resumes to the same rasters and particles as
/// a run never interrupted (the hazard maps are in the checkpoint).
#[test]
fn killed_field_run_resumes_to_the_identical_result() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let args = |out: &Path| -> Vec<String> {
        [
            "run",
            "cases/frank_slide.toml",
            "--set",
            "resolution.dx=40",
            "--set",
            "time.end=40",
            "--set",
            "checkpoint.interval=0.2",
            "--set",
            "output.frames=\"none\"",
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
            "max_speed.asc",
            "arrival_time.asc",
            "deposit_thickness.asc",
        ],
    );
}

/// A field case in `dir` with the Frank Slide's files replaced as given.
fn frank_case(dir: &Path, dem: &Path, thickness: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("cases/frank_slide.toml"))
        .unwrap()
        .replace(
            "data/frank_slide/Frankslide_topography.asc",
            dem.to_str().unwrap(),
        )
        .replace(
            "data/frank_slide/Frankslide_pile.asc",
            thickness.to_str().unwrap(),
        );
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Bad terrain input is refused before anything runs, in one line naming
/// the key, the file and the problem; a failed run leaves the folder of an
/// earlier run as it was.
#[test]
fn bad_terrain_input_is_a_clear_error_and_overwrites_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let data = root().join("cases/data/frank_slide");
    let (dem, pile) = (
        data.join("Frankslide_topography.asc"),
        data.join("Frankslide_pile.asc"),
    );
    let text = std::fs::read_to_string(&dem).unwrap();
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    let truncated = write("truncated.asc", &text[..text.len() / 2]);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let all_nodata = {
        for l in lines.iter_mut().skip(6) {
            *l = l
                .split_whitespace()
                .map(|_| "-9999")
                .collect::<Vec<_>>()
                .join(" ");
        }
        write("nodata.asc", &lines.join("\n"))
    };
    // The pile moved 3 km east: most of its mass off the 4 km DEM.
    let shifted = write(
        "shifted.asc",
        &std::fs::read_to_string(&pile).unwrap().replacen(
            "xllcorner\t20.000",
            "xllcorner\t3020.000",
            1,
        ),
    );
    let missing = dir.path().join("missing.asc");
    let cases: [(&Path, &Path, &[&str]); 4] = [
        (
            &missing,
            &pile,
            &["terrain.dem", "missing.asc", "cannot read"],
        ),
        (
            &truncated,
            &pile,
            &["terrain.dem", "truncated.asc", "values"],
        ),
        (
            &all_nodata,
            &pile,
            &["terrain.dem", "nodata.asc", "no data"],
        ),
        (
            &dem,
            &shifted,
            &["release.thickness", "shifted.asc", "outside the terrain"],
        ),
    ];
    // An earlier run's folder, which a failed run must leave alone.
    let out = dir.path().join("earlier");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "earlier").unwrap();
    for (d, t, needles) in cases {
        let case = frank_case(dir.path(), d, t);
        for command in ["check", "run"] {
            let mut args = vec![command, case.to_str().unwrap()];
            if command == "run" {
                args.extend_from_slice(&["--out", out.to_str().unwrap(), "--quiet"]);
            }
            let o = talus(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{command} accepted {needles:?}");
            assert_eq!(err.trim().lines().count(), 1, "{err}");
            for n in needles {
                assert!(err.contains(n), "`{n}` not in: {err}");
            }
        }
    }
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(left.len(), 1, "the failed runs wrote into the folder");
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "earlier"
    );
}

/// A layer of soil 4 m long and 2 m thick over flat ground (a profile
/// from x = 0 to 60 m), no initial stress, thrown at velocity `v`, with the
/// terrain's `boundary` keys set.
fn thrown(boundary: &[&str], v: [f64; 2]) -> (Simulation<2>, Integrator<2>) {
    let mut set = vec!["initial_stress.state=\"zero\""];
    set.extend_from_slice(boundary);
    let mut sim = common::simulation::<2>(common::case(common::FIELD_2D, &set));
    for u in sim.soil.v.iter_mut() {
        *u = talus::space::Vector::<2>::new(v[0], v[1]);
    }
    let integrator = Integrator::new(&sim);
    (sim, integrator)
}

/// A 2D slope with a release on it: the soil fills the release from the
/// bed up (the particle count is the thickness over dx, column by
/// column), the terrain particles lie under the bed, and nothing lies
/// between them but the lattice's half spacing.
#[test]
fn release_on_a_profile_fills_from_the_bed_up() {
    let case = common::case(
        common::FIELD_2D,
        &[
            "terrain.profile=[[0.0, 20.0], [40.0, 0.0], [60.0, 0.0]]",
            "release.thickness_profile=[[4.0, 3.0], [12.0, 3.0]]",
        ],
    );
    let scene = Scene::<2>::build(&case).unwrap();
    let site = scene.site.as_ref().unwrap();
    let ground = |x: f64| (20.0 - 0.5 * x).max(0.0);
    // 16 columns of 3 m: 6 levels each.
    assert_eq!(scene.soil.len(), 16 * 6);
    for x in &scene.soil.x {
        assert!(x[1] >= ground(x[0]) && x[1] < ground(x[0]) + 3.0, "{x:?}");
    }
    let terrain: Vec<_> = site.terrain.all(&site.bed).collect();
    assert_eq!(terrain.len(), site.terrain.count());
    for x in &terrain {
        assert!(x[1] < ground(x[0]), "{x:?}");
    }
    // The lowest soil particle of each column is within a spacing of the
    // highest terrain particle under it.
    for c in 8..24 {
        let xc = (c as f64 + 0.5) * 0.5;
        let column = |xs: &[talus::space::Vector<2>]| -> Vec<f64> {
            xs.iter()
                .filter(|x| (x[0] - xc).abs() < 1e-9)
                .map(|x| x[1])
                .collect()
        };
        let lowest = column(&scene.soil.x)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let highest = column(&terrain)
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (lowest - highest - 0.5).abs() < 1e-9,
            "{lowest} over {highest}"
        );
    }
    assert_eq!(site.map.source_top, [4.25, 0.0, ground(4.25) + 3.0]);
    assert!((site.map.release_volume - 16.0 * 0.5 * 3.0).abs() < 1e-9);
}

/// Terrain contact: soil thrown at the ground at 100 m/s, without the
/// stress that the wall images push back with, stays above the terrain
/// (never more than half a spacing under its surface).
#[test]
fn soil_thrown_at_the_terrain_does_not_go_through() {
    let (mut sim, mut integrator) = thrown(&[], [0.0, -100.0]);
    let mut lowest: f64 = 0.0;
    while sim.time < 0.08 {
        integrator.step(&mut sim).expect("no divergence");
        lowest = sim.soil.x.iter().map(|x| x[1]).fold(lowest, f64::min);
    }
    assert_eq!(sim.soil.len(), 32, "particles were lost");
    assert!(lowest >= -0.25 - 1e-9, "a particle reached z = {lowest}");
}

/// Terrain contact with friction: soil thrown down onto the ground at 45
/// degrees (100 m/s down, 100 m/s along) loses its sliding speed by the
/// Coulomb law of the terrain (mu 0.5: the contact impulse alone can take
/// 50 m/s; measured 40 m/s kept, 86 m/s without the contact's friction),
/// where on a free-slip terrain it keeps it.
#[test]
fn soil_thrown_onto_a_friction_terrain_loses_its_sliding_speed() {
    let along = |boundary: &[&str]| -> f64 {
        let (mut sim, mut integrator) = thrown(boundary, [100.0, -100.0]);
        while sim.time < 0.05 {
            integrator.step(&mut sim).expect("no divergence");
        }
        sim.soil.v.iter().map(|v| v[0]).sum::<f64>() / sim.soil.len() as f64
    };
    let slip = along(&["boundary.condition=\"free_slip\""]);
    let rough = along(&[
        "boundary.condition=\"friction\"",
        "boundary.friction={ law = \"coulomb\", mu = 0.5 }",
    ]);
    println!(
        "mean speed along the ground after impact: free slip {slip:.1} m/s, mu 0.5 {rough:.1} m/s"
    );
    assert!(slip > 80.0, "free slip kept {slip} m/s");
    assert!(rough < slip - 40.0, "friction kept {rough} m/s of {slip}");
}

/// A thick flow on a no-slip slope stays a flow on its bed (the Yigong
/// regime: phi 7.4 degrees, c 38.1 kPa, a slab 100 m thick, dx 8 m, on
/// 23 degrees for 30 s, reaching 47 m/s): no particle rises above the
/// release's thickness over the bed, and none runs at twice the mean speed.
/// On the staircase of lattice levels the terrain had before its rows
/// (`scene::layer`), the flow rode the steps' tips about a spacing above
/// the bed and threw a front ahead: particles 170 m up and at 130 m/s
/// (2.7 times the mean), the front 800 m ahead (docs/field.md).
#[test]
fn a_thick_flow_on_a_no_slip_slope_stays_on_its_bed() {
    let tan = 23.0_f64.to_radians().tan();
    let text = format!(
        "name = \"no_slip_slope\"\ndimension = 2\n[resolution]\ndx = 8.0\n[time]\nend = 30.0\n\
         [material]\ndensity = 2000.0\nyoungs_modulus = 5.0e7\npoisson_ratio = 0.3\n\
         friction_angle = 7.4\ncohesion = 38.1e3\nviscosity_alpha = 0.1\n\
         [terrain]\nprofile = [[0.0, {}], [6000.0, 0.0]]\n\
         [release]\nthickness_profile = [[100.0, 100.0], [500.0, 100.0]]\n\
         [boundary]\ncondition = \"no_slip\"\n",
        6000.0 * tan
    );
    let mut sim = common::simulation::<2>(common::case(&text, &[]));
    let mut integrator = Integrator::new(&sim);
    common::run_to(&mut sim, &mut integrator, 30.0);
    let cos = 23.0_f64.to_radians().cos();
    let above_bed = |x: &talus::space::Vector<2>| (x[1] - (6000.0 - x[0]) * tan) * cos;
    let highest = sim.soil.x.iter().map(above_bed).fold(f64::MIN, f64::max);
    let speeds: Vec<f64> = sim.soil.v.iter().map(|v| v.norm()).collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let fastest = speeds.iter().copied().fold(0.0, f64::max);
    println!(
        "no-slip slope at 30 s: mean speed {mean:.1} m/s, fastest {fastest:.1}, \
         highest particle {highest:.1} m above the bed"
    );
    assert!(mean > 30.0, "the flow hardly moved: {mean} m/s");
    assert!(
        highest < 100.0 * cos,
        "a particle {highest} m above the bed"
    );
    assert!(
        fastest < 2.0 * mean,
        "a particle at {fastest} m/s, the mean {mean}"
    );
}

/// Entrainment (`[erodible]`): a release of 100 m^2 (2D) on a 30 degree
/// slope runs onto a cohesionless layer 2 m deep (phi 25) on the flat
/// below and takes part of it along; the same layer with a cohesion of 1
/// MPa stays where it is but for its tapered edge. The volumes add up
/// (released + entrained = deposit + left the terrain), the erosion map
/// shows the entrained volume within the layer, no deeper than it.
#[test]
fn a_flow_entrains_a_weak_erodible_layer_and_not_a_strong_one() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("erodible.toml");
    std::fs::write(
        &case,
        "name = \"erodible\"\ndimension = 2\n[resolution]\ndx = 0.5\n[time]\nend = 9.0\n\
         output_interval = 1.0\n[material]\ndensity = 2000.0\nyoungs_modulus = 2.0e7\n\
         poisson_ratio = 0.3\nfriction_angle = 30.0\ncohesion = 0.0\nviscosity_alpha = 0.1\n\
         [terrain]\nprofile = [[0.0, 57.7], [100.0, 0.0], [160.0, 0.0]]\n\
         [release]\nthickness_profile = [[10.0, 0.0], [12.0, 5.0], [30.0, 5.0], [32.0, 0.0]]\n\
         [erodible]\ndepth_profile = [[100.0, 0.0], [102.0, 2.0], [146.0, 2.0], [150.0, 0.0]]\n\
         friction_angle = 25.0\n\
         [boundary]\ncondition = \"friction\"\nfriction = { law = \"coulomb\", mu = 0.3 }\n",
    )
    .unwrap();
    let entrained = |cohesion: &str| -> f64 {
        let out = dir.path().join(format!("c{cohesion}"));
        let summary = run(
            case.to_str().unwrap(),
            &out,
            &[&format!("erodible.cohesion={cohesion}")],
        );
        let f = &summary["field"];
        let e = number(f, "entrained_volume_m3");
        let (released, deposit, left) = (
            number(f, "released_volume_m3"),
            number(f, "deposit_volume_m3"),
            number(f, "left_terrain_volume_m3"),
        );
        assert!(
            (released + e - deposit - left).abs() < 1e-9 * released,
            "released {released} + entrained {e} against deposit {deposit} + left {left}"
        );
        let csv = std::fs::read_to_string(out.join("hazard.csv")).unwrap();
        let mut rows = csv.lines();
        let head: Vec<&str> = rows.next().unwrap().split(',').collect();
        let col = head.iter().position(|h| *h == "erosion_depth").unwrap();
        let mut on_map = 0.0;
        for row in rows {
            let cells: Vec<&str> = row.split(',').collect();
            let (x, d): (f64, f64) = (cells[0].parse().unwrap(), cells[col].parse().unwrap_or(0.0));
            assert!(
                d <= 2.0 + 1e-9,
                "{d} m eroded at x = {x}, the layer is 2 m deep"
            );
            assert!(d <= 0.0 || (99.5..=150.5).contains(&x), "eroded at x = {x}");
            on_map += d * 0.5;
        }
        // The map shows what was taken (the layer left in place shifts by
        // less than a spacing, which moves a little volume between cells).
        assert!(
            (on_map - e).abs() < 0.05 * e + 1.0,
            "map {on_map} against {e}"
        );
        println!("erodible layer with cohesion {cohesion} Pa: {e:.2} m^2 entrained");
        e
    };
    let weak = entrained("0.0");
    let strong = entrained("1.0e6");
    assert!(weak > 25.0, "the flow entrained {weak} m^2");
    assert!(
        strong < 0.25 * weak,
        "the strong layer lost {strong} m^2, the weak {weak}"
    );
}

/// A GeoTIFF DEM gives GeoTIFF hazard rasters with its georeference.
#[test]
fn geotiff_dem_gives_geotiff_maps() {
    use talus::terrain::raster::Raster;
    let dir = tempfile::tempdir().unwrap();
    let data = root().join("cases/data/frank_slide");
    let dem = Raster::read(&data.join("Frankslide_topography.asc")).unwrap();
    let tif = dir.path().join("dem.tif");
    dem.write(&tif).unwrap();
    let case = frank_case(dir.path(), &tif, &data.join("Frankslide_pile.asc"));
    let out = dir.path().join("out");
    run(
        case.to_str().unwrap(),
        &out,
        &["resolution.dx=40", "time.end=4", "output.frames=\"none\""],
    );
    let map = Raster::read(&out.join("max_speed.tif")).unwrap();
    assert!(map.same_grid(&dem));
    assert!(map.values.iter().any(|v| v.is_finite() && *v > 0.0));
}

/// The Mt St Helens case with its `[release]` table replaced.
fn msh_case(dir: &Path, release: &str) -> PathBuf {
    let data = root().join("cases/data/mt_st_helens_2021");
    let text = std::fs::read_to_string(root().join("cases/mt_st_helens_2021.toml"))
        .unwrap()
        .replace(
            "data/mt_st_helens_2021/pre_runout_DEM.asc",
            data.join("pre_runout_DEM.asc").to_str().unwrap(),
        );
    let start = text.find("[release]").unwrap();
    let end = text[start..].find("\n\n").unwrap() + start;
    let path = dir.join("case.toml");
    std::fs::write(
        &path,
        format!("{}{release}{}", &text[..start], &text[end..]),
    )
    .unwrap();
    path
}

/// The other two ways to cut a release out of a DEM: a uniform depth in a
/// polygon (5 m on 30 cells of 100 m2: 15,000 m3 exactly), and the
/// difference from a DEM after the event (here the DEM plus the depth
/// raster; bilinear in both, the difference integrates to the cells' sum,
/// 22,481 m3: measured to 1 m3).
#[test]
fn releases_from_a_polygon_and_from_a_dem_after() {
    use talus::terrain::raster::Raster;
    let dir = tempfile::tempdir().unwrap();
    let data = root().join("cases/data/mt_st_helens_2021");
    let polygon = data.join("landslide_polygon.asc");
    let volume = |case: &Path| -> f64 {
        let out = dir.path().join("out");
        let s = run(
            case.to_str().unwrap(),
            &out,
            &[
                "resolution.dx=2.5",
                "time.end=0.01",
                "output.frames=\"none\"",
            ],
        );
        number(&s["field"], "release_volume_by_thickness_m3")
    };
    let uniform = msh_case(
        dir.path(),
        &format!(
            "[release]\nuniform_depth = 5.0\npolygon = \"{}\"",
            polygon.display()
        ),
    );
    let v = volume(&uniform);
    assert!((v - 15_000.0).abs() < 1e-6 * 15_000.0, "{v}");
    let pre = Raster::read(&data.join("pre_runout_DEM.asc")).unwrap();
    let depth = Raster::read(&data.join("landslide_depth.asc")).unwrap();
    let mut after = pre.clone();
    for (a, d) in after.values.iter_mut().zip(&depth.values) {
        if d.is_finite() {
            *a += d;
        }
    }
    let after_path = dir.path().join("after.asc");
    after.write(&after_path).unwrap();
    let difference = msh_case(
        dir.path(),
        &format!("[release]\nafter = \"{}\"", after_path.display()),
    );
    let v = volume(&difference);
    println!("release from the DEM after: {v:.0} m3");
    assert!((v / 22_481.0 - 1.0).abs() < 0.01, "{v}");
}

/// The other bad field inputs `talus check` refuses, each in one line
/// naming the key and the problem.
#[test]
fn bad_release_and_terrain_keys_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let data = root().join("cases/data/frank_slide");
    let pile = std::fs::read_to_string(data.join("Frankslide_pile.asc")).unwrap();
    let write = |name: &str, body: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap();
        p
    };
    // A negative thickness in one cell.
    let negative = write("negative.asc", &pile.replacen("0.000 ", "-1.000 ", 1));
    let dem = data.join("Frankslide_topography.asc");
    let check = |case: &Path, sets: &[&str], needles: &[&str]| {
        let mut args = vec!["check", case.to_str().unwrap()];
        for s in sets {
            args.extend_from_slice(&["--set", s]);
        }
        let o = talus(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "accepted {sets:?}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "`{n}` not in: {err}");
        }
    };
    let frank = frank_case(dir.path(), &dem, &negative);
    check(&frank, &[], &["release.thickness", "negative thickness"]);
    let frank = frank_case(dir.path(), &dem, &data.join("Frankslide_pile.asc"));
    check(
        &frank,
        &["release.uniform_depth=5.0"],
        &["exactly one of", "thickness, uniform_depth"],
    );
    check(
        &frank,
        &["output.gauges=[{name = \"far\", x = 9000.0, y = 100.0}]"],
        &["output.gauges[0]", "outside the terrain's grid"],
    );
    check(
        &frank,
        &["resolution.dx=1000"],
        &["no soil particle at resolution.dx = 1000"],
    );
    check(&frank, &["dimension=2"], &["terrain.dem", "dimension = 3"]);
    // The keys of a tank case are refused on a field case, not ignored.
    for key in [
        "output.profile_times=[1.0]",
        "output.field_times=[1.0]",
        "reference.moved_threshold=0.1",
    ] {
        let name = key
            .split('=')
            .next()
            .unwrap()
            .trim_end_matches(".moved_threshold");
        check(&frank, &[key], &[name, "only for a tank case"]);
    }
    // An erodible layer: a negative depth, a profile on a DEM, both kinds,
    // on a tank case.
    let negative = negative.to_str().unwrap();
    check(
        &frank,
        &[&format!("erodible.depth={negative:?}")],
        &["erodible.depth", "negative depth"],
    );
    let profile = "erodible.depth_profile=[[0.0, 1.0], [9000.0, 1.0]]";
    check(
        &frank,
        &[profile],
        &["erodible.depth_profile", "terrain.profile"],
    );
    check(
        &frank,
        &[profile, &format!("erodible.depth={negative:?}")],
        &["erodible", "exactly one of"],
    );
    check(
        &root().join("cases/bui2008.toml"),
        &[profile],
        &["erodible", "only for a field case"],
    );
    // A depth raster of both signs.
    let data = root().join("cases/data/mt_st_helens_2021");
    let depth = std::fs::read_to_string(data.join("landslide_depth.asc")).unwrap();
    let mixed = write("mixed.asc", &depth.replacen("-9999 ", "3.0 ", 7));
    let msh = msh_case(
        dir.path(),
        &format!("[release]\ndepth = \"{}\"", mixed.display()),
    );
    check(&msh, &[], &["release.depth", "values of both signs"]);
    // A profile that turns back.
    let yigong = root().join("cases/yigong.toml");
    check(
        &yigong,
        &["terrain.profile=[[0.0, 10.0], [5.0, 8.0], [4.0, 7.0]]"],
        &["terrain.profile", "increasing"],
    );
}

/// Runs `steps` steps of `case` with the soil started at `kick` along x,
/// once with the terrain held near the flow and once with the whole
/// terrain held: the two runs' soil, bit for bit, the most terrain
/// particles the first held and the terrain's count.
fn held_and_whole<const D: usize>(
    case: &talus::case::Case,
    kick: f64,
    steps: usize,
) -> ([Simulation<D>; 2], usize) {
    let runs = [0.0, f64::INFINITY].map(|band| {
        let mut sim = common::simulation::<D>(case.clone());
        sim.site.as_mut().unwrap().terrain.band = band;
        for v in sim.soil.v.iter_mut() {
            v[0] = kick;
        }
        let mut integrator = Integrator::new(&sim);
        let first = sim.walls.x.clone();
        for _ in 0..steps {
            integrator.step(&mut sim).expect("no divergence");
        }
        if band == 0.0 {
            assert_ne!(first, sim.walls.x, "the terrain held did not change");
        }
        sim
    });
    let whole = runs[1].boundary_count();
    assert_eq!(runs[1].walls.len(), whole, "the whole terrain held");
    (runs, whole)
}

/// Every number of the soil's state, as bits.
fn bits<const D: usize>(sim: &Simulation<D>) -> Vec<u64> {
    let s = &sim.soil.state;
    let vectors = s.x.iter().chain(&s.v).flat_map(|x| x.iter().copied());
    let stress = s.sigma.iter().flat_map(|t| t.0);
    vectors
        .chain(stress)
        .chain(s.rho.iter().copied())
        .map(f64::to_bits)
        .collect()
}

/// The terrain's particles held only near the flow (`TerrainParticles`:
/// made as the flow comes, let go once it has gone) give the run of the
/// whole terrain to the bit: a layer thrown along a 2D profile at 20 m/s
/// past several tiles, and the Frank Slide's release slid at 30 m/s over
/// its DEM; a third of the terrain held at most.
#[test]
fn the_terrain_held_near_the_flow_gives_the_run_of_the_whole_terrain() {
    let elastic = "material.cohesion=1e9";
    let profile = common::case(
        common::FIELD_2D,
        &[elastic, "boundary.condition=\"free_slip\""],
    );
    let ([held, all], whole) = held_and_whole::<2>(&profile, 20.0, 150);
    let front = held.soil.x.iter().map(|x| x[0]).fold(0.0, f64::max);
    assert!(front > 16.0, "the layer's front reached {front} m only");
    assert!(bits(&held) == bits(&all), "2D: the runs differ");
    assert!(
        held.boundary_held() * 3 < whole,
        "2D: {} of {whole} held",
        held.boundary_held()
    );
    let overrides = ["resolution.dx=40".to_string(), elastic.to_string()];
    let frank = talus::case::Case::load(&root().join("cases/frank_slide.toml"), &overrides)
        .unwrap_or_else(|e| panic!("{e}"));
    let ([held, all], whole) = held_and_whole::<3>(&frank, 30.0, 400);
    assert!(bits(&held) == bits(&all), "3D: the runs differ");
    assert!(
        held.boundary_held() * 3 < whole,
        "3D: {} of {whole} held",
        held.boundary_held()
    );
}
