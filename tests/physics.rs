//! Physics checks of the whole solver: waves, rest, conservation, determinism.

mod common;

use talus::boundary::Walls;
use talus::integrator::Integrator;
use talus::simulation::Simulation;
use talus::space::{Real, Vector};

/// A plane compression pulse travels at the P-wave speed
/// c_s = sqrt((K + 4G/3)/rho) of PHYSICS.md section 4. The block has no walls
/// and is wide, so that its centre stays in uniaxial strain while measured;
/// the pulse is set up to travel one way (`v = A f`, `sigma_zz = -rho c A f`,
/// `sigma_xx = sigma_yy = nu/(1 - nu) sigma_zz`). The discrete wave is slower
/// than c_s by the lattice sum of the kernel gradient's first moment,
/// `-sum_j V_j x_ij (x) grad W_ij`, which is 0.983 I for Yang-Liu at
/// h/dx = 1.5 (0.945 I at h/dx = 1.2): measured 1.7 % slow at dx = 2.5 mm and
/// at dx = 1.25 mm alike.
#[test]
fn elastic_wave_travels_at_the_p_wave_speed() {
    let case = common::case(
        common::COLUMN_2D,
        &[
            "column.length=0.4",
            "column.height=0.3",
            "domain.length=0.4",
            "resolution.dx=0.0025",
            "resolution.h_over_dx=1.5",
            "numerics.gravity=0.0",
            "material.cohesion=1e9",
            "material.viscosity_alpha=0.0",
            "numerics.artificial_stress.epsilon=0.0",
        ],
    );
    let mut sim = common::simulation::<2>(case);
    sim.walls = Walls::default();
    let mut integrator = Integrator::new(&sim);
    let m = sim.materials[0];
    let (c, rho, nu) = (m.sound_speed, m.density, sim.case().material.poisson_ratio);
    let (z0, w, a) = (0.1, 0.024, 0.01);
    for i in 0..sim.soil.len() {
        let f = (-((sim.soil.x[i][1] - z0) / w).powi(2)).exp();
        let szz = -rho * c * a * f;
        sim.soil.v[i][1] = a * f;
        sim.soil.sigma[i] = talus::space::Tensor3::from_diagonal(&nalgebra::Vector3::new(
            nu / (1.0 - nu) * szz,
            szz,
            nu / (1.0 - nu) * szz,
        ))
        .into();
    }
    // Centroid of the pulse's momentum over the central strip.
    let peak = |sim: &Simulation<2>| -> Real {
        let (mut zv, mut v) = (0.0, 0.0);
        for i in 0..sim.soil.len() {
            let vz = sim.soil.v[i][1];
            if (sim.soil.x[i][0] - 0.2).abs() < 0.05 && vz > 0.0 {
                zv += sim.soil.x[i][1] * vz;
                v += vz;
            }
        }
        zv / v
    };
    common::run_to(&mut sim, &mut integrator, 0.001);
    let (t1, z1) = (sim.time, peak(&sim));
    common::run_to(&mut sim, &mut integrator, 0.005);
    let (t2, z2) = (sim.time, peak(&sim));
    let speed = (z2 - z1) / (t2 - t1);
    let error = (speed - c).abs() / c;
    println!(
        "pulse {z1:.4} m -> {z2:.4} m: speed {speed:.3} m/s, c_s {c:.3} m/s, error {:.2} %",
        100.0 * error
    );
    assert!(error < 0.025, "pulse speed {speed} vs c_s {c}");
}

/// A column in a tank, under gravity with a geostatic initial stress, stays put:
/// no spurious motion and the vertical stress stays close to rho g depth.
#[test]
fn column_at_rest_stays_at_rest() {
    let case = common::case(common::COLUMN_2D, &["resolution.dx=0.0025"]);
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    common::run_to(&mut sim, &mut integrator, 0.2);
    let g = sim.case().numerics.gravity;
    let rho = sim.case().material.density;
    let h = common::column(sim.case()).height;
    let max_disp = (0..sim.soil.len())
        .map(|i| (sim.soil.x[i] - sim.soil.x0[i]).norm())
        .fold(0.0, Real::max);
    println!(
        "max speed {:.2e} m/s, max displacement {max_disp:.2e} m",
        sim.max_speed()
    );
    assert!(sim.max_speed() < 5e-3, "max speed {}", sim.max_speed());
    assert!(
        max_disp < 0.2 * sim.case().resolution.dx,
        "max displacement {max_disp}"
    );
    // Vertical stress against the geostatic profile, over the interior particles.
    let mut err2 = 0.0;
    let mut n = 0.0;
    for i in 0..sim.soil.len() {
        let x = sim.soil.x0[i];
        let geo = -rho * g * (h - x[1]);
        if x[1] < h - 0.01 {
            err2 += (sim.soil.sigma[i][(1, 1)] - geo).powi(2);
            n += 1.0;
        }
    }
    let rms = (err2 / n).sqrt() / (rho * g * h);
    println!(
        "vertical stress RMS deviation from geostatic: {:.2} % of rho g H",
        100.0 * rms
    );
    assert!(
        rms < 0.05,
        "stress deviates {rms} of rho g H from geostatic"
    );
}

/// Without walls and gravity, the pair forces are antisymmetric: total momentum
/// is conserved to rounding while the block deforms plastically; mass is
/// constant. Checked with the paper's artificial viscosity and with the
/// constant viscosity plus the dissipative pressure jump (`dissipation`).
#[test]
fn momentum_and_mass_are_conserved() {
    let constant = common::COLUMN_2D.replace("viscosity_alpha = 0.1\n", "");
    for (text, dissipation) in [
        (common::COLUMN_2D, &[][..]),
        (
            constant.as_str(),
            &[
                "material.kinematic_viscosity=1e-3",
                "dissipation.riemann=true",
            ][..],
        ),
    ] {
        let mut set = vec!["numerics.gravity=0.0", "initial_stress.state=\"zero\""];
        set.extend_from_slice(dissipation);
        let mut sim = common::simulation::<2>(common::case(text, &set));
        sim.walls = Walls::default();
        let mut integrator = Integrator::new(&sim);
        let mut seed: u64 = 99;
        for i in 0..sim.soil.len() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let a = (seed >> 11) as Real / (1u64 << 53) as Real;
            let x = sim.soil.x[i];
            // A shearing, spinning, expanding field plus noise.
            sim.soil.v[i] = Vector::<2>::new(2.0 * x[1] - x[0], 0.5 * x[0] + (a - 0.5) * 0.1);
        }
        let p0 = sim.momentum();
        let m0: Real = sim.soil.mass.iter().sum();
        let scale: Real = sim
            .soil
            .mass
            .iter()
            .zip(&sim.soil.v)
            .map(|(m, v)| m * v.norm())
            .sum();
        common::run_to(&mut sim, &mut integrator, 0.02);
        let p1 = sim.momentum();
        let m1: Real = sim.soil.mass.iter().sum();
        println!(
            "{dissipation:?}: momentum drift {:.2e} of sum m|v|",
            (p1 - p0).norm() / scale
        );
        assert!((p1 - p0).norm() < 1e-11 * scale, "momentum {p0} -> {p1}");
        assert_eq!(m0, m1);
        assert!(
            sim.soil.adps.iter().any(|&e| e > 0.0),
            "the block should yield somewhere"
        );
    }
}

/// In a closed tank without gravity, stirred soil keeps its mass, stays inside
/// and loses kinetic energy (plastic and viscous dissipation).
#[test]
fn closed_box_keeps_mass_and_dissipates() {
    let case = common::case(
        common::COLUMN_2D,
        &[
            "numerics.gravity=0.0",
            "initial_stress.state=\"zero\"",
            "domain.height=0.2",
        ],
    );
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    for i in 0..sim.soil.len() {
        let x = sim.soil.x[i];
        sim.soil.v[i] = Vector::<2>::new((x[1] - 0.025) * 20.0, -(x[0] - 0.025) * 20.0);
    }
    let e0 = sim.kinetic_energy();
    let m0: Real = sim.soil.mass.iter().sum();
    common::run_to(&mut sim, &mut integrator, 0.05);
    let e1 = sim.kinetic_energy();
    println!("kinetic energy {e0:.3e} -> {e1:.3e} J/m");
    assert!(e1 < 0.5 * e0);
    assert_eq!(m0, sim.soil.mass.iter().sum::<Real>());
    let (lo, hi) = sim.soil.x.iter().fold(
        (Vector::<2>::repeat(1.0), Vector::<2>::repeat(-1.0)),
        |(lo, hi), x| (lo.inf(x), hi.sup(x)),
    );
    println!("soil spans {lo:?} to {hi:?}");
    assert!(lo[0] > -0.001 && hi[0] < 0.051 && lo[1] > -0.001);
}

/// The pair pass adds each pair to both particles, in an order fixed by the
/// cell list (`neighbours::pairs`: strips of cells, even then odd), and the
/// wall pass gathers per particle: 1 and 2 threads give bit-identical states.
#[test]
fn results_do_not_depend_on_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = common::simulation::<2>(common::bui2008(&["resolution.dx=0.01"]));
            let mut integrator = Integrator::new(&sim);
            for _ in 0..300 {
                integrator.step(&mut sim).unwrap();
            }
            (sim.soil.x.clone(), sim.soil.sigma.clone(), sim.time)
        })
    };
    let (x1, s1, t1) = run(1);
    let (x2, s2, t2) = run(2);
    assert_eq!(t1, t2);
    assert!(
        x1 == x2 && s1 == s2,
        "states differ between 1 and 2 threads"
    );
}

/// The order the particles are stored in (the reordering by cell, a random
/// start) changes only the order of the terms of each sum, so the state only
/// by round-off: after 300 steps of a collapsing column (some particles in
/// tension, so the artificial stress takes part) each particle, found by its
/// id, is within 1e-4 dx of where the unreordered run puts it. (Measured:
/// bit-identical positions for 20 steps, then up to 2.6e-5 dx by step 300, as
/// round-off tips particles at the yield or tension cut-off either way; a
/// wrong permutation would be off by a spacing at once.)
#[test]
fn particle_order_changes_only_round_off() {
    let run = |reorder: Option<u64>, shuffle: bool| {
        let mut sim = common::simulation::<2>(common::bui2008(&["resolution.dx=0.01"]));
        let mut integrator = Integrator::new(&sim);
        integrator.reorder_interval = reorder;
        if shuffle {
            let n = sim.soil.len() as u32;
            // A fixed permutation that scatters neighbours: k -> 37 k mod n.
            assert!(!n.is_multiple_of(37));
            let order: Vec<u32> = (0..n).map(|k| (37 * k as u64 % n as u64) as u32).collect();
            sim.soil.permute(&order, &mut Vec::new());
        }
        let mut tension = false;
        for _ in 0..300 {
            integrator.step(&mut sim).unwrap();
            tension |= sim.soil.sigma.iter().any(|s| s.trace() > 0.0);
        }
        assert!(tension, "some particle in tension");
        let at = sim.soil.by_id();
        at.iter()
            .map(|&k| sim.soil.x[k as usize])
            .collect::<Vec<_>>()
    };
    let plain = run(None, false);
    for (label, x) in [
        ("reordered every step", run(Some(1), false)),
        ("shuffled, reordered every 10 steps", run(Some(10), true)),
        ("shuffled, never reordered", run(None, true)),
    ] {
        let worst = plain
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, Real::max);
        assert!(worst < 1e-4 * 0.01, "{label}: a particle moved {worst:e} m");
    }
}

/// A non-finite state stops the step with a diagnosis and keeps the last good state.
#[test]
fn divergence_is_reported_and_the_last_state_kept() {
    let mut sim = common::simulation::<2>(common::bui2008(&["resolution.dx=0.01"]));
    let mut integrator = Integrator::new(&sim);
    integrator.step(&mut sim).unwrap();
    let good = sim.soil.x.clone();
    sim.soil.v[5][0] = Real::NAN;
    let err = integrator.step(&mut sim).unwrap_err();
    assert!(err.0.contains("soil particle"), "{}", err.0);
    assert_eq!(sim.steps, 1);
    assert_eq!(sim.soil.x[0], good[0]);
}

/// The same model in 3D: a thin slab of the 2D column, periodic-free, with
/// walls on the sides, collapses and stays bounded.
#[test]
fn three_dimensional_column_collapses() {
    let case = common::case(
        common::COLUMN_2D,
        &[
            "dimension=3",
            "column.width=0.02",
            "domain.length=0.15",
            "resolution.dx=0.005",
            "boundary.condition=\"free_slip\"",
        ],
    );
    let mut sim = common::simulation::<3>(case);
    let mut integrator = Integrator::new(&sim);
    common::run_to(&mut sim, &mut integrator, 0.15);
    let front = sim.soil.x.iter().map(|x| x[0]).fold(0.0, Real::max);
    println!("3D front after 0.15 s: {front:.4} m ({} steps)", sim.steps);
    assert!(front > 0.06, "the column should spread, front {front}");
    assert!(
        sim.soil
            .x
            .iter()
            .all(|x| x[1] > -0.001 && x[1] < 0.021 && x[2] > -0.001)
    );
}

/// A stage changes the material at its time, and the step lands on that time.
#[test]
fn stages_change_the_material_at_their_time() {
    let text = format!(
        "{}\n[[stages]]\ntime = 0.01\nfriction_angle = 10.0\ncohesion = 500.0\n",
        common::COLUMN_2D
    );
    let mut sim = common::simulation::<2>(common::case(&text, &[]));
    let mut integrator = Integrator::new(&sim);
    let before = sim.materials[0];
    let mut hit = false;
    while sim.time < 0.02 {
        integrator.step(&mut sim).unwrap();
        hit |= (sim.time - 0.01).abs() < 1e-15;
        if sim.time < 0.01 {
            assert_eq!(sim.materials[0].alpha_phi, before.alpha_phi);
        }
    }
    integrator.step(&mut sim).unwrap();
    let (alpha, k_c) = talus::material::DpFit::PlaneStrain.constants(10.0, 0.0, 500.0);
    assert!(hit, "no step ended at the stage time");
    assert_eq!(sim.materials[0].alpha_phi, alpha);
    assert_eq!(sim.materials[0].k_c, k_c);
    assert_eq!(sim.stages.current().friction_angle, 10.0);
    assert_eq!(
        sim.case().material.friction_angle,
        30.0,
        "the case is never changed"
    );
}

/// A layer sliding on a free-slip floor (periodic, so that no end wall
/// holds it) feels no tangential traction (the wall images mirror the shear
/// stress; the dissipative pressure jump acts along the wall's normal
/// only), while a no-slip floor brakes it.
#[test]
fn free_slip_floor_exerts_no_friction_no_slip_does() {
    let slide = |condition: &str, riemann: bool| -> Real {
        let case = common::case(
            common::COLUMN_2D,
            &[
                "domain.periodic=true",
                "column.height=0.02",
                &format!("boundary.condition=\"{condition}\""),
                &format!("dissipation.riemann={riemann}"),
            ],
        );
        let mut sim = common::simulation::<2>(case);
        let mut integrator = Integrator::new(&sim);
        for v in sim.soil.v.iter_mut() {
            v[0] = 0.5;
        }
        let p0 = sim.momentum()[0];
        common::run_to(&mut sim, &mut integrator, 0.05);
        sim.momentum()[0] / p0
    };
    let (free, stuck) = (slide("free_slip", false), slide("no_slip", false));
    let riemann = slide("free_slip", true);
    println!(
        "momentum kept after 0.05 s: free slip {free:.4} ({riemann:.4} with the \
         pressure jump), no slip {stuck:.4}"
    );
    assert!(free > 0.999, "free slip lost momentum: {free}");
    assert!(riemann > 0.999, "the pressure jump braked: {riemann}");
    assert!(stuck < 0.8, "no slip did not brake: {stuck}");
}

/// Coulomb friction on the floor (`boundary`): a stiff layer on a floor
/// inclined at 20 degrees (periodic along the slope, so that no end wall
/// holds it) slides with the acceleration of a rigid block,
/// `g (sin theta - mu cos theta)`, when mu < tan theta, and sticks when
/// mu > tan theta.
#[test]
fn coulomb_floor_friction_gives_the_rigid_block_acceleration() {
    let mean_speed = |mu: Real| -> Real {
        let case = common::case(
            common::COLUMN_2D,
            &[
                "resolution.dx=0.0025",
                "domain.length=0.05",
                "domain.periodic=true",
                "column.height=0.02",
                "material.cohesion=1.0e5",
                "numerics.slope_angle=20.0",
                "boundary.condition=\"friction\"",
                "boundary.friction.law=\"coulomb\"",
                &format!("boundary.friction.mu={mu}"),
            ],
        );
        let mut sim = common::simulation::<2>(case);
        let mut integrator = Integrator::new(&sim);
        common::run_to(&mut sim, &mut integrator, 0.2);
        sim.momentum()[0] / sim.soil.mass.iter().sum::<Real>()
    };
    let theta = (20.0 as Real).to_radians();
    for mu in [0.0, 0.2] {
        let expected = 9.81 * (theta.sin() - mu * theta.cos()) * 0.2;
        let v = mean_speed(mu);
        println!("mu {mu}: mean speed after 0.2 s {v:.4} m/s, rigid block {expected:.4}");
        assert!(
            (v - expected).abs() < 0.03 * expected,
            "mu {mu}: {v} against {expected}"
        );
    }
    let stuck = mean_speed(0.5);
    println!("mu 0.5 (> tan 20 deg): mean speed {stuck:.2e} m/s");
    assert!(stuck.abs() < 0.005, "the block did not stick: {stuck} m/s");
}

/// The time integrator is second order: on a smooth elastic problem (a block
/// released without initial stress, ringing under gravity) the error of the
/// positions falls four-fold when the Courant number halves.
#[test]
fn time_integration_converges_at_second_order() {
    let positions = |cfl: Real| {
        let case = common::case(
            common::COLUMN_2D,
            &[
                "material.cohesion=1e9",
                "initial_stress.state=\"zero\"",
                "resolution.dx=0.005",
                "time.force_factor=1.0",
                &format!("time.cfl={cfl}"),
            ],
        );
        let mut sim = common::simulation::<2>(case);
        let mut integrator = Integrator::new(&sim);
        common::run_to(&mut sim, &mut integrator, 0.004);
        sim.soil.state.x
    };
    let reference = positions(0.025);
    let error = |cfl: Real| -> Real {
        positions(cfl)
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm_squared())
            .sum::<Real>()
            .sqrt()
    };
    let (e1, e2, e3) = (error(0.4), error(0.2), error(0.1));
    println!("position errors at C = 0.4, 0.2, 0.1: {e1:.3e}, {e2:.3e}, {e3:.3e}");
    assert!(
        e1 / e2 > 3.5 && e2 / e3 > 3.5,
        "not second order: {e1} {e2} {e3}"
    );
}

/// A periodic layer is the same in every column: after a collapse-free
/// settling under gravity, particles of one layer carry the same stress and
/// velocity whatever their x, the seam included (the nearest-image pairs of
/// the cell list), and none leaves its column.
#[test]
fn periodic_layer_is_the_same_in_every_column() {
    let case = common::case(
        common::COLUMN_2D,
        &[
            "domain.periodic=true",
            "column.length=0.05",
            "domain.length=0.05",
            "column.height=0.03",
            "initial_stress.state=\"zero\"",
        ],
    );
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    common::run_to(&mut sim, &mut integrator, 0.05);
    let dx = sim.case().resolution.dx;
    let layers = (0.03 / dx).round() as usize;
    for k in 0..layers {
        let row: Vec<usize> = (0..sim.soil.len())
            .filter(|&i| ((sim.soil.x0[i][1] / dx) as usize) == k)
            .collect();
        assert_eq!(row.len(), 10);
        let szz: Vec<Real> = row.iter().map(|&i| sim.soil.sigma[i][(1, 1)]).collect();
        let scale = szz.iter().map(|s| s.abs()).fold(1e-6, Real::max);
        let spread = szz.iter().fold(Real::MIN, |a, &b| a.max(b))
            - szz.iter().fold(Real::MAX, |a, &b| a.min(b));
        assert!(spread < 1e-9 * scale, "layer {k}: sigma_zz {szz:?}");
        for &i in &row {
            assert!(sim.soil.v[i][0].abs() < 1e-9, "vx {}", sim.soil.v[i][0]);
            let moved = sim.soil.x[i][0] - sim.soil.x0[i][0];
            assert!(moved.abs() < 1e-9, "particle {i} moved along x by {moved}");
        }
    }
    // The layer settled under its weight: stress at the bottom is compressive.
    assert!(sim.soil.sigma[0][(1, 1)] < -0.5 * 2000.0 * 9.81 * 0.03);
}

/// With `boundary.wall_pressure = "hydrostatic"` a wall image carries the
/// particle's stress plus the weight of the material between them (Adami, Hu
/// & Adams 2012), so a thin layer needs less stress of its own to stand on
/// the floor: a layer two particles thick, released without stress, sinks
/// less into the floor before it holds (measured: 0.28 um with the image
/// alone, 0.20 um with the hydrostatic pressure; a wrong sign would sink it
/// further).
#[test]
fn hydrostatic_wall_pressure_holds_a_thin_layer_higher() {
    let sinking = |pressure: &str| -> Real {
        let case = common::case(
            common::COLUMN_2D,
            &[
                "resolution.dx=0.0025",
                "column.height=0.005",
                "initial_stress.state=\"zero\"",
                &format!("boundary.wall_pressure=\"{pressure}\""),
            ],
        );
        let mut sim = common::simulation::<2>(case);
        let mut integrator = Integrator::new(&sim);
        common::run_to(&mut sim, &mut integrator, 0.05);
        let n = sim.soil.len() as Real;
        -(0..sim.soil.len())
            .map(|i| sim.soil.x[i][1] - sim.soil.x0[i][1])
            .sum::<Real>()
            / n
    };
    let image = sinking("image");
    let hydrostatic = sinking("hydrostatic");
    println!("mean settlement of the layer: image {image:.4e} m, hydrostatic {hydrostatic:.4e} m");
    assert!(
        hydrostatic > 0.0 && hydrostatic < 0.85 * image,
        "image {image}, hydrostatic {hydrostatic}"
    );
}

/// A particle alone, dropped with a stress it kept from a bulk (a frozen
/// 1 kPa pressure), on a Coulomb floor. With `numerics.relax_isolated_stress`
/// it sheds that stress in flight, lands, and the wall contact holds it at
/// rest half a spacing into the floor (`contact`); without, the
/// wall images push on its frozen stress and it does not settle on the floor.
#[test]
fn isolated_particle_sheds_its_stress_and_comes_to_rest_on_the_floor() {
    let drop = |relax: bool| -> (Real, Real, Real) {
        let case = common::case(
            common::COLUMN_2D,
            &[
                "resolution.dx=0.005",
                "column.length=0.005",
                "column.height=0.005",
                "domain.length=0.1",
                "boundary.condition=\"friction\"",
                "boundary.friction.law=\"coulomb\"",
                "boundary.friction.mu=0.5",
                &format!("numerics.relax_isolated_stress={relax}"),
            ],
        );
        let mut sim = common::simulation::<2>(case);
        assert_eq!(sim.soil.len(), 1);
        sim.soil.state.x[0] = Vector::<2>::new(0.05, 0.02);
        sim.soil.state.v[0] = Vector::<2>::new(0.2, 0.0);
        let pressure = nalgebra::Matrix3::from_diagonal_element(-1000.0);
        sim.soil.state.sigma[0] = talus::space::Sym3::from(&pressure);
        let mut integrator = Integrator::new(&sim);
        common::run_to(&mut sim, &mut integrator, 0.5);
        let stress = sim.soil.sigma[0].tensor().norm();
        (sim.soil.v[0].norm(), sim.soil.x[0][1], stress)
    };
    let (speed, z, stress) = drop(true);
    println!("relaxed: speed {speed:.2e} m/s, height {z:.4} m, |sigma| {stress:.2e} Pa");
    assert!(speed < 1e-6, "still moving at {speed} m/s");
    assert!(
        (z + 0.0025).abs() < 1e-9,
        "rests at z = {z}, not half a spacing into the floor"
    );
    assert!(stress < 1e-3, "kept a stress of {stress} Pa");
    let (speed, z, stress) = drop(false);
    println!("frozen: speed {speed:.2e} m/s, height {z:.4} m, |sigma| {stress:.2e} Pa");
    assert!(
        z > 0.0,
        "the frozen stress did not hold it above the floor: z = {z}"
    );
}
