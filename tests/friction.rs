//! Basal friction against the sliding block (docs/PHYSICS.md section 6): a
//! slab too strong to deform, on a plane inclined at theta, must move as a
//! rigid block, `dv/dt = g (sin theta - mu(v) cos theta)`, for as long as
//! it slides, and stay at rest where `mu > tan theta`. Run long enough to
//! see the breakdown the instantaneous normal load gave (from 0.2 s in 2D,
//! 2 s in 3D), on tank floors, on a profile terrain (2D) and on a DEM (3D),
//! at two resolutions and two stiffnesses: the finest and stiffest runs of
//! the tank and the DEM are the slow tests (`cargo test --release --
//! --ignored`), which CI leaves out.

mod common;

use talus::friction_law::FrictionLaw;
use talus::integrator::Integrator;
use talus::simulation::Simulation;
use talus::space::Real;

const G: Real = 9.81;

/// A slab 20 mm thick on a periodic floor inclined at `slope` degrees (the
/// test material of `COLUMN_2D`, cohesion 100 kPa), `extra` overrides.
fn tank_slab(slope: Real, extra: &[&str]) -> Simulation<2> {
    let mut set = vec![
        "resolution.dx=0.0025".to_string(),
        "domain.length=0.05".into(),
        "domain.periodic=true".into(),
        "column.height=0.02".into(),
        "material.cohesion=1.0e5".into(),
        format!("numerics.slope_angle={slope}"),
        "boundary.condition=\"friction\"".into(),
    ];
    set.extend(extra.iter().map(|s| s.to_string()));
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    common::simulation::<2>(common::case(common::COLUMN_2D, &set))
}

/// The block's speed at `times` under `law` on `slope` degrees, from rest:
/// `dv/dt = g (sin theta - mu(v) cos theta)` (never below zero), by RK4
/// with 1e5 steps a second. A Voellmy law needs the block's thickness and
/// density: `block_of`.
fn block(law: &FrictionLaw, slope: Real, times: &[Real]) -> Vec<Real> {
    block_of(law, slope, (Real::NAN, Real::NAN), times)
}

/// The block of `block`, `(thickness, density)` given: its basal shear
/// over its mass per area is the law's, `(1 - r_u) mu(v) g cos theta + g
/// v^2 / (xi H) + tau_0 / (rho H)` (the last two for Voellmy only).
fn block_of(
    law: &FrictionLaw,
    slope: Real,
    (thickness, density): (Real, Real),
    times: &[Real],
) -> Vec<Real> {
    let (s, c) = (slope.to_radians().sin(), slope.to_radians().cos());
    let resist = |v: Real| {
        let coulomb = (1.0 - law.pore_pressure_ratio()) * law.mu(v) * G * c;
        match *law {
            FrictionLaw::Voellmy { xi, min_shear, .. } => {
                coulomb + G * v * v / (xi * thickness) + min_shear / (density * thickness)
            }
            _ => coulomb,
        }
    };
    let a = |v: Real| {
        let a = G * s - resist(v);
        if v > 0.0 { a } else { a.max(0.0) }
    };
    let (mut t, mut v, h) = (0.0, 0.0, 1e-5);
    times
        .iter()
        .map(|&end| {
            while t < end - 0.5 * h {
                let k1 = a(v);
                let k2 = a(v + 0.5 * h * k1);
                let k3 = a(v + 0.5 * h * k2);
                let k4 = a(v + h * k3);
                v = (v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)).max(0.0);
                t += h;
            }
            v
        })
        .collect()
}

/// The mean velocity along `along` and the spread of the particles'
/// velocities about it (the root mean square of `v - mean`, all components).
fn mean_and_spread<const D: usize>(
    sim: &Simulation<D>,
    along: &talus::space::Vector<D>,
) -> (Real, Real) {
    let n = sim.soil.len() as Real;
    let mean = sim.soil.v.iter().sum::<talus::space::Vector<D>>() / n;
    let spread = (sim
        .soil
        .v
        .iter()
        .map(|v| (v - mean).norm_squared())
        .sum::<Real>()
        / n)
        .sqrt();
    (mean.dot(along), spread)
}

/// Runs `sim` to each of `times` and asserts the mean speed along `along`
/// within `tolerance` of the block's `expected` (absolute below 1 % of the
/// final speed) and, from `spread_from` s on, the spread below 1 % of the
/// mean; `label` names the run.
fn assert_slides_as_the_block<const D: usize>(
    label: &str,
    mut sim: Simulation<D>,
    along: talus::space::Vector<D>,
    times: &[Real],
    expected: &[Real],
    (tolerance, spread_from): (Real, Real),
) {
    let mut integrator = Integrator::new(&sim);
    let scale = expected.last().copied().unwrap_or(1.0);
    for (&t, &e) in times.iter().zip(expected) {
        common::run_to(&mut sim, &mut integrator, t);
        let (v, spread) = mean_and_spread(&sim, &along);
        println!(
            "{label}: t {t:.2} s mean speed {v:.4} m/s, block {e:.4} ({:+.2} %), spread {:.2} %",
            100.0 * (v - e) / e.max(1e-12),
            100.0 * spread / v.abs().max(1e-12)
        );
        assert!(
            (v - e).abs() <= tolerance * e.max(0.01 * scale),
            "{label}: at {t} s {v} m/s against the block's {e}"
        );
        assert!(
            t < spread_from || spread <= 0.01 * v.abs().max(0.01 * scale),
            "{label}: at {t} s the velocities spread {spread} m/s about {v}"
        );
    }
}

/// Coulomb mu 0.2 on 30 degrees (3.21 m/s^2) for 1 s, each run a `(dx,
/// E)` of the tank slab.
fn tank_slab_slides_as_the_coulomb_block(runs: &[(&str, &str)]) {
    let law = FrictionLaw::coulomb(0.2);
    let times = [0.25, 0.5, 0.75, 1.0];
    let expected = block(&law, 30.0, &times);
    let a = G * (0.5 - 0.2 * (30.0 as Real).to_radians().cos());
    assert!((expected[3] - a).abs() < 1e-6 * a, "the block's ODE");
    for (dx, e) in runs {
        let sim = tank_slab(
            30.0,
            &[
                &format!("resolution.dx={dx}"),
                &format!("material.youngs_modulus={e}"),
                "boundary.friction={ law = \"coulomb\", mu = 0.2 }",
            ],
        );
        let along = talus::space::Vector::<2>::new(1.0, 0.0);
        let label = format!("tank dx {dx} E {e}");
        assert_slides_as_the_block(&label, sim, along, &times, &expected, (0.01, 0.0));
    }
}

/// The Coulomb block at dx 5 and 2.5 mm with E 1 MPa and at 5 mm with
/// 10 MPa. Before the relaxed load the 2.5 mm slab stopped accelerating at
/// 0.85 m/s (0.40 m/s at 0.5 s against 1.60).
#[test]
fn tank_slab_slides_as_the_coulomb_block_for_a_second() {
    tank_slab_slides_as_the_coulomb_block(&[
        ("0.005", "1.0e6"),
        ("0.0025", "1.0e6"),
        ("0.005", "1.0e7"),
    ]);
}

/// The Coulomb block at dx 2.5 mm with E 10 MPa, which broke at 0.1 s and
/// came to rest before the relaxed load.
#[test]
#[ignore = "slow: cargo test --release -- --ignored"]
fn stiff_fine_tank_slab_slides_as_the_coulomb_block() {
    tank_slab_slides_as_the_coulomb_block(&[("0.0025", "1.0e7")]);
}

/// The velocity-weakening laws against the block's ODE integrated
/// numerically, within 2 %: Lucas et al. (2014) with mu_0 0.4, mu_w 0.1,
/// U_w 1 m/s and Wang et al. (2017), on 30 degrees for 1 s. (Wang's start,
/// held at mu 0.4255 below 0.15 m/s, is the least exact: +1.5 % at 0.25 s.)
#[test]
fn tank_slab_follows_the_velocity_weakening_block() {
    let times = [0.25, 0.5, 0.75, 1.0];
    for (key, law) in [
        (
            "{ law = \"lucas2014\", mu_0 = 0.4, mu_w = 0.1, u_w = 1.0 }",
            FrictionLaw::Lucas2014 {
                mu_0: 0.4,
                mu_w: 0.1,
                u_w: 1.0,
                pore_pressure_ratio: 0.0,
            },
        ),
        (
            "{ law = \"wang2017\" }",
            FrictionLaw::Wang2017 {
                pore_pressure_ratio: 0.0,
            },
        ),
    ] {
        let expected = block(&law, 30.0, &times);
        let sim = tank_slab(
            30.0,
            &["resolution.dx=0.005", &format!("boundary.friction={key}")],
        );
        let along = talus::space::Vector::<2>::new(1.0, 0.0);
        assert_slides_as_the_block(
            &format!("{law:?}"),
            sim,
            along,
            &times,
            &expected,
            (0.02, 0.0),
        );
    }
}

/// Voellmy (mu 0.2, xi 500 m/s^2) on 30 degrees: the 20 mm slab tends to
/// its terminal speed `sqrt(xi H (sin - mu cos))` = 1.81 m/s, `v_inf
/// tanh(a t / v_inf)`, 94 % of it at 1 s; each run a `(dx, min_shear)`.
/// The stresses reach the particles through their share of the bed
/// (`boundary::friction::Contact`): this checks that the shares add up to
/// the bed.
fn tank_slab_reaches_the_voellmy_terminal_speed_at(runs: &[(&str, Real)]) {
    let times = [0.25, 0.5, 0.75, 1.0];
    let voellmy = |min_shear: Real| FrictionLaw::Voellmy {
        mu: 0.2,
        xi: 500.0,
        min_shear,
        pore_pressure_ratio: 0.0,
    };
    for &(dx, min_shear) in runs {
        let expected = block_of(&voellmy(min_shear), 30.0, (0.02, 2000.0), &times);
        let key = format!("{{ law = \"voellmy\", mu = 0.2, xi = 500.0, min_shear = {min_shear} }}");
        let sim = tank_slab(
            30.0,
            &[
                &format!("resolution.dx={dx}"),
                &format!("boundary.friction={key}"),
            ],
        );
        let along = talus::space::Vector::<2>::new(1.0, 0.0);
        let label = format!("{key} dx {dx}");
        assert_slides_as_the_block(&label, sim, along, &times, &expected, (0.01, 0.0));
    }
}

/// The Voellmy slab at dx 5 mm, and with a minimum shear of 20 Pa (0.5
/// m/s^2 less).
#[test]
fn tank_slab_reaches_the_voellmy_terminal_speed() {
    tank_slab_reaches_the_voellmy_terminal_speed_at(&[("0.005", 0.0), ("0.005", 20.0)]);
}

/// The Voellmy slab at dx 2.5 mm: the shares add up to the bed at any
/// spacing.
#[test]
#[ignore = "slow: cargo test --release -- --ignored"]
fn fine_tank_slab_reaches_the_voellmy_terminal_speed() {
    tank_slab_reaches_the_voellmy_terminal_speed_at(&[("0.0025", 0.0)]);
}

/// A pore pressure ratio takes its share off the Coulomb friction: mu 0.4
/// with r_u 0.5 slides as mu 0.2 dry, and Lucas et al. with r_u 0.3 as its
/// block with `0.7 mu(v)`.
#[test]
fn pore_pressure_takes_its_share_off_the_friction() {
    let times = [0.25, 0.5, 0.75, 1.0];
    for (key, law) in [
        (
            "{ law = \"coulomb\", mu = 0.4, pore_pressure_ratio = 0.5 }",
            FrictionLaw::coulomb(0.2),
        ),
        (
            "{ law = \"lucas2014\", mu_0 = 0.6, mu_w = 0.2, u_w = 1.0, pore_pressure_ratio = 0.3 }",
            FrictionLaw::Lucas2014 {
                mu_0: 0.6,
                mu_w: 0.2,
                u_w: 1.0,
                pore_pressure_ratio: 0.3,
            },
        ),
    ] {
        let expected = block(&law, 30.0, &times);
        let sim = tank_slab(
            30.0,
            &["resolution.dx=0.005", &format!("boundary.friction={key}")],
        );
        let along = talus::space::Vector::<2>::new(1.0, 0.0);
        assert_slides_as_the_block(key, sim, along, &times, &expected, (0.01, 0.0));
    }
}

/// A stage raises the pore pressure: mu 0.7 holds the tank slab at rest on
/// 30 degrees until r_u 0.5 at 0.5 s makes it 0.35, after which it slides
/// at `g (sin 30 - 0.35 cos 30)`, 1.93 m/s^2.
#[test]
fn a_stage_raises_the_pore_pressure_and_the_slab_slides() {
    let mut sim = tank_slab(
        30.0,
        &[
            "resolution.dx=0.005",
            "boundary.friction={ law = \"coulomb\", mu = 0.7 }",
            "stages=[{ time = 0.5, pore_pressure_ratio = 0.5 }]",
        ],
    );
    let mut integrator = Integrator::new(&sim);
    let along = talus::space::Vector::<2>::new(1.0, 0.0);
    common::run_to(&mut sim, &mut integrator, 0.5);
    let (at_rest, _) = mean_and_spread(&sim, &along);
    assert!(
        at_rest.abs() < 1e-3,
        "moving at {at_rest} m/s before the stage"
    );
    let a = G * (0.5 - 0.35 * (30.0 as Real).to_radians().cos());
    for t in [0.75, 1.0] {
        common::run_to(&mut sim, &mut integrator, t);
        let (v, _) = mean_and_spread(&sim, &along);
        let expected = a * (t - 0.5);
        println!("staged r_u, t {t}: {v:.4} m/s against {expected:.4}");
        assert!(
            (v - expected).abs() < 0.01 * expected,
            "{v} against {expected}"
        );
    }
}

/// On 20 degrees with mu 0.5 (> tan 20 = 0.36) the slab stays at rest for
/// a second: no creep, no drift.
#[test]
fn tank_slab_below_its_friction_angle_stays_at_rest() {
    let mut sim = tank_slab(
        20.0,
        &[
            "resolution.dx=0.005",
            "boundary.friction={ law = \"coulomb\", mu = 0.5 }",
        ],
    );
    let mut integrator = Integrator::new(&sim);
    let x0 = sim.soil.x.clone();
    for t in [0.25, 0.5, 0.75, 1.0] {
        common::run_to(&mut sim, &mut integrator, t);
        let along = sim.momentum()[0] / sim.soil.mass.iter().sum::<Real>();
        let moved = sim
            .soil
            .x
            .iter()
            .zip(&x0)
            .map(|(x, x0)| (x[0] - x0[0]).abs())
            .fold(0.0, Real::max);
        println!(
            "at rest on 20 deg, t {t}: mean speed {along:.2e} m/s, largest move {moved:.2e} m"
        );
        assert!(along.abs() < 1e-3, "it slid at {along} m/s");
        assert!(moved < 1e-4, "a particle moved {moved} m along the slope");
    }
}

/// A slab 20 m long and 2 m thick (vertically) on a 2D profile terrain
/// inclined at `slope` degrees (a field case: gravity vertical, the
/// terrain's particles below the bed), cohesion 1 MPa, at `dx` with
/// Young's modulus `e`, basal law `friction` (a TOML table), for `end` s.
fn profile_slab(slope: Real, (dx, e): (&str, &str), friction: &str, end: Real) -> Simulation<2> {
    let top = 200.0 * slope.to_radians().tan();
    let text = format!(
        "name = \"profile_slab\"\ndimension = 2\n[resolution]\ndx = {dx}\n[time]\nend = {end}\n\
         [material]\ndensity = 2000.0\nyoungs_modulus = {e}\npoisson_ratio = 0.3\n\
         friction_angle = 30.0\ncohesion = 1.0e6\nviscosity_alpha = 0.1\n\
         [terrain]\nprofile = [[0.0, {top}], [200.0, 0.0]]\n\
         [release]\nthickness_profile = [[10.0, 2.0], [30.0, 2.0]]\n\
         [boundary]\ncondition = \"friction\"\nfriction = {friction}\n"
    );
    common::simulation::<2>(common::case(&text, &[]))
}

/// The profile slab on 30 degrees, Coulomb mu 0.2, for 5 s, at dx 0.5 and
/// 0.25 m with E 10 MPa and at dx 0.5 m with 100 MPa (at 0.25 m it takes
/// 40 s and stays within 0.13 %: docs/validation.md); and Voellmy (mu 0.2,
/// xi 100 m/s^2) at dx 0.5 m, 100 MPa, for 10 s, toward its terminal speed
/// 7.52 m/s (the slab 1.73 m thick across the bed). Its ends are free and
/// start with the geostatic stress, so the slab rings along its length at
/// about `sigma/(rho c)` (0.07 m/s at E 10 MPa, 2.2 % of the mean at 1 s,
/// as much with free slip): the spread is held to 1 % from 2.5 s. On the
/// staircase of lattice levels the terrain had before, the 0.5 m slab
/// broke up at 2.2 s, with mu 0 as well.
#[test]
fn profile_slab_slides_as_the_block() {
    let c = (30.0 as Real).to_radians();
    let along = talus::space::Vector::<2>::new(c.cos(), -c.sin());
    let coulomb = FrictionLaw::coulomb(0.2);
    let times = [1.0, 2.5, 5.0];
    let expected = block(&coulomb, 30.0, &times);
    for run in [("0.5", "1.0e7"), ("0.25", "1.0e7"), ("0.5", "1.0e8")] {
        let sim = profile_slab(30.0, run, "{ law = \"coulomb\", mu = 0.2 }", 5.0);
        let label = format!("profile dx {} E {}", run.0, run.1);
        assert_slides_as_the_block(&label, sim, along, &times, &expected, (0.01, 2.5));
    }
    let voellmy = FrictionLaw::Voellmy {
        mu: 0.2,
        xi: 100.0,
        min_shear: 0.0,
        pore_pressure_ratio: 0.0,
    };
    let times = [2.5, 5.0, 10.0];
    let expected = block_of(&voellmy, 30.0, (2.0 * c.cos(), 2000.0), &times);
    let key = "{ law = \"voellmy\", mu = 0.2, xi = 100.0 }";
    let sim = profile_slab(30.0, ("0.5", "1.0e8"), key, 10.0);
    assert_slides_as_the_block(key, sim, along, &times, &expected, (0.01, 2.5));
}

/// On a 20 degree profile terrain with mu 0.5 (> tan 20 = 0.36) the slab
/// of `profile_slab` (dx 0.5 m, E 10 MPa) stays at rest for 5 s: its
/// centre moves a few mm as the slab takes the slope's shear elastically
/// (`rho g H sin 20 / G` over the thickness), then no further than 0.1 mm:
/// no creep.
#[test]
fn profile_slab_below_its_friction_angle_stays_at_rest() {
    let friction = "{ law = \"coulomb\", mu = 0.5 }";
    let mut sim = profile_slab(20.0, ("0.5", "1.0e7"), friction, 5.0);
    let c = (20.0 as Real).to_radians();
    let along = talus::space::Vector::<2>::new(c.cos(), -c.sin());
    assert_stays_at_rest(&mut sim, &along, &[1.0, 2.5, 5.0], (0.01, 1e-4));
}

/// Runs `sim` to each of `times` and asserts that the centre of its soil
/// has moved along `along` less than `settle` m from the start and less
/// than `creep` m from the first of `times` on.
fn assert_stays_at_rest<const D: usize>(
    sim: &mut Simulation<D>,
    along: &talus::space::Vector<D>,
    times: &[Real],
    (settle, creep): (Real, Real),
) {
    let centre = |sim: &Simulation<D>| {
        sim.soil.x.iter().map(|x| x.dot(along)).sum::<Real>() / sim.soil.len() as Real
    };
    let start = centre(sim);
    let mut integrator = Integrator::new(sim);
    let mut settled = None;
    for &t in times {
        common::run_to(sim, &mut integrator, t);
        let moved = centre(sim) - start;
        let since = moved - *settled.get_or_insert(moved);
        println!(
            "at rest on a {D}D terrain, t {t}: centre moved {moved:.2e} m, {since:.2e} m since {} s",
            times[0]
        );
        assert!(moved.abs() < settle, "the slab slid {moved} m");
        assert!(
            since.abs() < creep,
            "the slab crept {since} m from {} s to {t} s",
            times[0]
        );
    }
}

/// An ESRI ASCII grid of `nrows x ncols` cells of `cell` m from (0, 0),
/// `value(x, y)` at each cell's centre, rows from the north.
fn ascii_grid(
    path: &std::path::Path,
    (ncols, nrows, cell): (usize, usize, Real),
    value: impl Fn(Real, Real) -> Real,
) {
    let mut text = format!(
        "ncols {ncols}\nnrows {nrows}\nxllcorner 0\nyllcorner 0\ncellsize {cell}\nNODATA_value -9999\n"
    );
    for r in 0..nrows {
        let y = (nrows - r) as Real * cell - 0.5 * cell;
        let row: Vec<String> = (0..ncols)
            .map(|c| format!("{}", value((c as Real + 0.5) * cell, y)))
            .collect();
        text += &row.join(" ");
        text += "\n";
    }
    std::fs::write(path, text).unwrap();
}

/// A slab 30 m x 30 m, 6 m thick (vertically), on a planar DEM inclined at
/// `slope` degrees (10 m cells, 1.2 km long) written into `dir`, cohesion
/// 1 MPa, at `dx` with Young's modulus `e`, basal law `friction` (a TOML
/// table), for 20 s; `overrides` as `--set` takes them.
fn dem_slab(
    dir: &std::path::Path,
    slope: Real,
    (dx, e): (&str, &str),
    friction: &str,
    overrides: &[&str],
) -> Simulation<3> {
    let tan = slope.to_radians().tan();
    let (dem, release) = (dir.join("plane.asc"), dir.join("slab.asc"));
    ascii_grid(&dem, (120, 10, 10.0), |x, _| (1200.0 - x) * tan);
    ascii_grid(&release, (120, 10, 10.0), |x, y| {
        if (50.0..80.0).contains(&x) && (30.0..60.0).contains(&y) {
            6.0
        } else {
            0.0
        }
    });
    let text = format!(
        "name = \"dem_slab\"\ndimension = 3\n[resolution]\ndx = {dx}\n[time]\nend = 20.0\n\
         [material]\ndensity = 2000.0\nyoungs_modulus = {e}\npoisson_ratio = 0.3\n\
         friction_angle = 30.0\ncohesion = 1.0e6\nviscosity_alpha = 0.1\n\
         [terrain]\ndem = {dem:?}\n[release]\nthickness = {release:?}\n\
         [boundary]\ncondition = \"friction\"\nfriction = {friction}\n"
    );
    common::simulation::<3>(common::case(&text, overrides))
}

/// The DEM slab for 20 s under Coulomb mu 0.2 on 30 degrees (64 m/s at
/// the end, 640 m down the plane), each run a `(dx, E)`.
fn dem_slab_slides_as_the_coulomb_block(runs: &[(&str, &str)]) {
    let dir = tempfile::tempdir().unwrap();
    let c = (30.0 as Real).to_radians();
    let along = talus::space::Vector::<3>::new(c.cos(), 0.0, -c.sin());
    let times = [2.0, 5.0, 10.0, 20.0];
    let expected = block(&FrictionLaw::coulomb(0.2), 30.0, &times);
    for &run in runs {
        let friction = "{ law = \"coulomb\", mu = 0.2 }";
        let sim = dem_slab(dir.path(), 30.0, run, friction, &[]);
        let label = format!("DEM dx {} E {}", run.0, run.1);
        assert_slides_as_the_block(&label, sim, along, &times, &expected, (0.01, 0.0));
    }
}

/// The DEM slab at dx 3 m, E 50 MPa, under Coulomb; and under Voellmy
/// (mu 0.2, xi 200 m/s^2), toward its terminal speed 18.4 m/s (5.2 m
/// thick across the bed). Before the relaxed load a 60 m slab at dx 2 m,
/// E 50 MPa, was exact to 2 s and 47 % slow at 8 s; on the staircase of
/// lattice levels, the velocities of this one spread 4.5 % at 2 s (dx 3
/// m, E 5 MPa).
#[test]
fn dem_slab_slides_as_the_block_for_twenty_seconds() {
    dem_slab_slides_as_the_coulomb_block(&[("3.0", "5.0e7")]);
    let c = (30.0 as Real).to_radians();
    let along = talus::space::Vector::<3>::new(c.cos(), 0.0, -c.sin());
    let times = [2.0, 5.0, 10.0, 20.0];
    let voellmy = FrictionLaw::Voellmy {
        mu: 0.2,
        xi: 200.0,
        min_shear: 0.0,
        pore_pressure_ratio: 0.0,
    };
    let expected = block_of(&voellmy, 30.0, (6.0 * c.cos(), 2000.0), &times);
    let key = "{ law = \"voellmy\", mu = 0.2, xi = 200.0 }";
    let dir = tempfile::tempdir().unwrap();
    let sim = dem_slab(dir.path(), 30.0, ("3.0", "5.0e7"), key, &[]);
    assert_slides_as_the_block(key, sim, along, &times, &expected, (0.01, 0.0));
}

/// The Coulomb DEM slab at dx 2 m (E 50 MPa) and with E 500 MPa (dx 3
/// m); at 2 m and 500 MPa it takes minutes more (docs/validation.md).
#[test]
#[ignore = "slow: cargo test --release -- --ignored"]
fn fine_and_stiff_dem_slabs_slide_as_the_block() {
    dem_slab_slides_as_the_coulomb_block(&[("2.0", "5.0e7"), ("3.0", "5.0e8")]);
}

/// On a 20 degree DEM plane with mu 0.5 the slab (dx 3 m, E 50 MPa) stays
/// at rest for 20 s: its centre moves by the slope's elastic shear in the
/// first seconds, then no further than 1 mm.
#[test]
fn dem_slab_below_its_friction_angle_stays_at_rest() {
    let dir = tempfile::tempdir().unwrap();
    let friction = "{ law = \"coulomb\", mu = 0.5 }";
    let mut sim = dem_slab(dir.path(), 20.0, ("3.0", "5.0e7"), friction, &[]);
    let c = (20.0 as Real).to_radians();
    let along = talus::space::Vector::<3>::new(c.cos(), 0.0, -c.sin());
    assert_stays_at_rest(&mut sim, &along, &[2.0, 5.0, 20.0], (0.01, 1e-3));
}

/// Friction over the map: a zone (a polygon) or a raster of mu 0.7 (> tan
/// 30) under the DEM slab holds it at rest on 30 degrees where the case's
/// mu 0.2 lets it slide (`dem_slab_slides_as_the_block_for_twenty_seconds`).
#[test]
fn a_friction_map_holds_the_slab_where_it_is_rough() {
    let dir = tempfile::tempdir().unwrap();
    let zone = dir.path().join("rough.geojson");
    std::fs::write(
        &zone,
        r#"{"type": "Polygon", "coordinates": [[[40, 20], [90, 20], [90, 70], [40, 70], [40, 20]]]}"#,
    )
    .unwrap();
    let raster = dir.path().join("mu.asc");
    ascii_grid(&raster, (12, 1, 100.0), |_, _| 0.7);
    let c = (30.0 as Real).to_radians();
    let along = talus::space::Vector::<3>::new(c.cos(), 0.0, -c.sin());
    let coulomb = "{ law = \"coulomb\", mu = 0.2 }";
    for map in [
        format!("boundary.friction_zones=[{{ polygon = {zone:?}, mu = 0.7 }}]"),
        format!("boundary.friction_maps={{ mu = {raster:?} }}"),
    ] {
        let mut sim = dem_slab(dir.path(), 30.0, ("3.0", "5.0e7"), coulomb, &[&map]);
        println!("{map}");
        assert_stays_at_rest(&mut sim, &along, &[2.0, 5.0], (0.02, 1e-3));
    }
}

/// The keys of friction over the map: checked (a DEM terrain, parameters
/// of the law, each by a raster or by zones, values in range) and written
/// back by `Case::to_toml` as the same case.
#[test]
fn friction_map_keys_are_checked_and_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let (dem, release) = (dir.path().join("plane.asc"), dir.path().join("slab.asc"));
    ascii_grid(&dem, (12, 10, 10.0), |x, _| 100.0 - 0.5 * x);
    ascii_grid(
        &release,
        (12, 10, 10.0),
        |x, _| if x < 50.0 { 4.0 } else { 0.0 },
    );
    let text = format!(
        "name = \"maps\"\ndimension = 3\n[resolution]\ndx = 5.0\n[time]\nend = 1.0\n\
         [material]\ndensity = 2000.0\nyoungs_modulus = 5.0e7\npoisson_ratio = 0.3\n\
         friction_angle = 30.0\nviscosity_alpha = 0.1\n[terrain]\ndem = {dem:?}\n[release]\nthickness = {release:?}\n\
         [boundary]\ncondition = \"friction\"\n\
         friction = {{ law = \"voellmy\", mu = 0.2, xi = 500.0 }}\n\
         friction_maps = {{ xi = \"xi.asc\" }}\n\
         [[boundary.friction_zones]]\npolygon = \"forest.geojson\"\nmu = 0.3\n"
    );
    let parse = |text: &str, set: &[&str]| {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        talus::case::Case::parse(text, "maps.toml", dir.path(), &set)
    };
    let case = parse(&text, &[]).unwrap();
    let zones = &case.boundary.friction_zones;
    assert_eq!(zones[0].polygon, dir.path().join("forest.geojson"));
    assert_eq!(case.boundary.friction_maps["xi"], dir.path().join("xi.asc"));
    let again = parse(&case.to_toml().unwrap(), &[]).unwrap();
    assert_eq!(
        serde_json::to_value(&case).unwrap(),
        serde_json::to_value(&again).unwrap()
    );
    for (set, expected) in [
        (
            "boundary.friction_zones=[{ polygon = \"f.geojson\", u_w = 1.0 }]",
            "no parameter `u_w`",
        ),
        (
            "boundary.friction_zones=[{ polygon = \"f.geojson\", mu = -0.1 }]",
            "boundary.friction_zones[0].mu",
        ),
        (
            "boundary.friction_zones=[{ polygon = \"f.geojson\", xi = 100.0 }]",
            "also given by `boundary.friction_maps.xi`",
        ),
    ] {
        let err = parse(&text, &[set]).unwrap_err().to_string();
        assert!(err.contains(expected), "{set}: {err}");
    }
    let profile = common::FIELD_2D.to_string()
        + "[boundary]\ncondition = \"friction\"\nfriction = { law = \"coulomb\", mu = 0.3 }\n\
           friction_maps = { mu = \"mu.asc\" }\n";
    let err = parse(&profile, &[]).unwrap_err().to_string();
    assert!(err.contains("terrain.dem"), "{err}");
}
