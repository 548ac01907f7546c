//! The dissipation terms (`src/dissipation.rs`) in the whole solver: the
//! constant viscosity is a viscosity in physical units (the same decay at
//! every resolution, near the one the Navier-Stokes equations give), the
//! artificial viscosity is not. (Momentum: `tests/physics.rs`.)

mod common;

use talus::integrator::Integrator;
use talus::simulation::Simulation;
use talus::space::{Real, Vector};

/// Depth of the sheared layer, m.
const DEPTH: Real = 0.05;

/// The decay rate of the kinetic energy of a shear mode
/// `v_x = U cos(pi z / H)` in a periodic layer of depth H on a free-slip
/// floor (zero shear stress there and at the free surface), in a material
/// with no shear strength (phi = c = 0: the deviatoric stress is returned to
/// zero, so only the viscosity resists the shearing). Navier-Stokes:
/// `E(t) = E(0) exp(-2 nu k^2 t)`, `k = pi/H`.
fn shear_decay_rate(dx: Real, h_over_dx: Real, viscosity: &str) -> Real {
    let dx_set = format!("resolution.dx={dx}");
    let h_set = format!("resolution.h_over_dx={h_over_dx}");
    let case = common::case(
        &common::COLUMN_2D.replace("viscosity_alpha = 0.1\n", ""),
        &[
            &dx_set,
            &h_set,
            viscosity,
            "domain.periodic=true",
            "column.length=0.1",
            "domain.length=0.1",
            "column.height=0.05",
            "material.friction_angle=0.0",
            "material.youngs_modulus=1.0e5",
            "boundary.condition=\"free_slip\"",
            "numerics.gravity=0.0",
            "numerics.artificial_stress.epsilon=0.0",
            "initial_stress.state=\"zero\"",
        ],
    );
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    let k = std::f64::consts::PI / DEPTH;
    for i in 0..sim.soil.len() {
        let z = sim.soil.x[i][1];
        sim.soil.v[i] = Vector::<2>::new(0.01 * (k * z).cos(), 0.0);
    }
    let energy = |sim: &Simulation<2>| -> Real {
        (0..sim.soil.len())
            .map(|i| sim.soil.mass[i] * sim.soil.v[i].norm_squared())
            .sum()
    };
    common::run_to(&mut sim, &mut integrator, 0.01);
    let (t1, e1) = (sim.time, energy(&sim));
    common::run_to(&mut sim, &mut integrator, 0.06);
    let (t2, e2) = (sim.time, energy(&sim));
    (e1 / e2).ln() / (t2 - t1)
}

/// The SPH viscous term reaches the Navier-Stokes rate as the support holds
/// more neighbours (the lattice sums of its second moment approach the
/// integrals): measured 73 % of it at h/dx = 1.2, 87 % at 1.5, 93 % at 2.0,
/// each the same at dx = 5 and 2.5 mm. The viscosity is thus a property of
/// the case (nu and h/dx), not of the spacing.
#[test]
fn constant_viscosity_decays_a_shear_mode_at_the_same_rate_at_every_resolution() {
    let nu = 1.0e-3;
    let k = std::f64::consts::PI / DEPTH;
    let exact = 2.0 * nu * k * k;
    let set = format!("material.kinematic_viscosity={nu}");
    let coarse = shear_decay_rate(0.005, 1.2, &set);
    let fine = shear_decay_rate(0.0025, 1.2, &set);
    let wide = shear_decay_rate(0.0025, 2.0, &set);
    println!(
        "constant nu: decay {coarse:.3} /s at 5 mm, {fine:.3} /s at 2.5 mm (h/dx 1.2), \
         {wide:.3} /s at h/dx 2; Navier-Stokes {exact:.3} /s"
    );
    assert!(
        (fine - coarse).abs() < 0.03 * fine,
        "coarse {coarse}, fine {fine}"
    );
    assert!(
        (wide - exact).abs() < 0.1 * exact,
        "h/dx 2: {wide} vs {exact}"
    );
    assert!(
        (fine - 0.73 * exact).abs() < 0.05 * exact,
        "h/dx 1.2: {fine} vs {exact}"
    );
}

/// The artificial viscosity acts on approaching pairs only: half the pairs
/// of a shear flow, so its viscosity is half of Monaghan's all-pairs
/// `alpha c_s h / (2(D+2))`, i.e. `alpha c_s h / (4(D+2))` (the rule the
/// laboratory cases use to state the paper's alpha as a constant nu); and it
/// halves when dx halves.
#[test]
fn artificial_viscosity_is_half_of_monaghans_and_weakens_as_the_resolution_refines() {
    let alpha = 0.1;
    let set = format!("material.viscosity_alpha={alpha}");
    let coarse = shear_decay_rate(0.005, 1.2, &set);
    let fine = shear_decay_rate(0.0025, 1.2, &set);
    // c_s of the layer's material (E 1e5 Pa, nu 0.3, rho 2000 kg/m3).
    let (e, p, rho) = (1.0e5, 0.3, 2000.0);
    let c =
        ((e / (3.0 * (1.0 - 2.0 * p)) + 4.0 / 3.0 * e / (2.0 * (1.0 + p))) / rho as Real).sqrt();
    let nu = alpha * c * 1.2 * 0.005 / 16.0;
    let equivalent = shear_decay_rate(0.005, 1.2, &format!("material.kinematic_viscosity={nu}"));
    println!(
        "alpha {alpha}: decay {coarse:.3} /s at 5 mm, {fine:.3} /s at 2.5 mm; \
         nu = alpha c h / 16 = {nu:.3e} m^2/s: {equivalent:.3} /s"
    );
    assert!(
        (coarse - equivalent).abs() < 0.1 * equivalent,
        "alpha {coarse} vs nu {equivalent}"
    );
    // Its viscosity is proportional to h: halving dx about halves the decay.
    assert!(fine < 0.7 * coarse, "coarse {coarse}, fine {fine}");
}
