//! The mu(I) rheology in the whole solver: steady uniform flow down an
//! inclined plane (periodic along the slope) against Bagnold's profile.

mod common;

use talus::integrator::Integrator;
use talus::simulation::Simulation;
use talus::space::Real;

/// A granular layer of depth H on a rough plane inclined at theta, periodic
/// along the slope. With mu(I) = mu_s + (mu_2 - mu_s)/(1 + I0/I), steady
/// uniform flow has tau/p = tan(theta) at every depth, so the inertial number
/// is the constant `I_theta = I0 (tan theta - mu_s)/(mu_2 - tan theta)` and,
/// with `p = rho g cos(theta) (H - z)` and `I = gamma_dot d/sqrt(p/rho_s)`, the
/// velocity is Bagnold's
/// `u(z) = (2/3) (I_theta/d) sqrt(rho g cos(theta)/rho_s) (H^1.5 - (H - z)^1.5)`
/// (GDR MiDi 2004; Jop, Forterre & Pouliquen 2006). mu_s is the
/// Drucker-Prager friction in simple shear, `3 alpha_phi`.
///
/// Ten particle layers (dx = 2 mm, h/dx = 1.5, tan(theta) = 0.5, I_theta =
/// 0.24), averaged over 2.0-2.5 s and 2.5-3.0 s. Measured: the seven inner
/// layers within 2.3 % of Bagnold, the depth mean 2.6 % fast; the two layers
/// next to the floor run 22-24 % fast (the wall images carry no tangential
/// gradient, so the floor lets the flow slip a little) and the top layer 11 %
/// (free-surface kernel truncation). At h/dx = 1.2 (lattice gradient moment
/// 0.945) the inner layers ran about 10 % fast.
#[test]
fn inclined_plane_flow_has_the_bagnold_profile() {
    let text = r#"
name = "bagnold"
dimension = 2
[resolution]
dx = 0.002
h_over_dx = 1.5
[time]
end = 3.0
[numerics]
slope_angle = 26.565051177
[material]
density = 1500.0
youngs_modulus = 0.1e6
poisson_ratio = 0.3
friction_angle = 22.9
viscosity_alpha = 0.0
[material.mu_i]
mu_2 = 0.64
i0 = 0.28
grain_diameter = 0.002
grain_density = 2500.0
[column]
length = 0.02
height = 0.02
[domain]
length = 0.02
periodic = true
"#;
    let case = common::case(text, &[]);
    let theta = case.numerics.slope_angle.to_radians();
    let (g, rho, depth) = (
        case.numerics.gravity,
        case.material.density,
        common::column(&case).height,
    );
    let mut sim = common::simulation::<2>(case);
    let mut integrator = Integrator::new(&sim);
    let rheology = sim.materials[0].mu_i.expect("mu(I) material");
    let tan = theta.tan();
    let i_theta = rheology.i0 * (tan - rheology.mu_s) / (rheology.mu_2 - tan);
    let bagnold = |z: Real| {
        (2.0 / 3.0)
            * (i_theta / rheology.grain_diameter)
            * (rho * g * theta.cos() / rheology.grain_density).sqrt()
            * (depth.powf(1.5) - (depth - z).max(0.0).powf(1.5))
    };
    let dx = sim.case().resolution.dx;
    let layers = (depth / dx).round() as usize;
    let mean_speed = |sim: &Simulation<2>| -> Vec<Real> {
        let mut sum = vec![0.0; layers];
        let mut count = vec![0usize; layers];
        for (x, v) in sim.soil.x.iter().zip(&sim.soil.v) {
            let k = ((x[1] / dx) as usize).min(layers - 1);
            sum[k] += v[0];
            count[k] += 1;
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| s / c.max(1) as Real)
            .collect()
    };
    // Time-average the layer speeds over two windows of 0.5 s: steady when they agree.
    let mut windows = Vec::new();
    for start in [2.0, 2.5] {
        let mut mean = vec![0.0; layers];
        let samples = 10;
        for s in 1..=samples {
            let t = start + 0.05 * s as Real;
            common::run_to(&mut sim, &mut integrator, t);
            for (m, u) in mean.iter_mut().zip(mean_speed(&sim)) {
                *m += u / samples as Real;
            }
        }
        windows.push(mean);
    }
    let (early, late) = (&windows[0], &windows[1]);
    let surface = bagnold(depth);
    let mut sum = (0.0, 0.0);
    for (k, u) in late.iter().enumerate() {
        let z = (k as Real + 0.5) * dx;
        let exact = bagnold(z);
        println!(
            "z = {z:.3} m: u = {u:.4} m/s (0.5 s earlier {:.4}), Bagnold {exact:.4}, ratio {:.3}",
            early[k],
            u / exact
        );
        assert!(
            (u - early[k]).abs() < 0.05 * surface,
            "not steady at z = {z}: {} then {u}",
            early[k]
        );
        // Inside the layer, away from the floor's and the free surface's kernel support.
        if k >= 2 && k + 1 < layers {
            assert!(
                (u / exact - 1.0).abs() < 0.05,
                "z = {z}: u = {u}, Bagnold {exact}"
            );
        }
        sum.0 += u;
        sum.1 += exact;
    }
    let mean = sum.0 / sum.1;
    println!("depth-mean speed over Bagnold's: {mean:.3}");
    assert!((mean - 1.0).abs() < 0.05, "depth-mean ratio {mean}");
}

/// A viscous material takes the viscous time-step limit
/// `dt <= 0.125 h^2 eta_max / rho` when it is below the acoustic one.
#[test]
fn large_mu_i_viscosity_limits_the_time_step() {
    let mu_i = [
        "material.viscosity_alpha=0.0",
        "material.mu_i.mu_2=0.9",
        "material.mu_i.i0=0.28",
        "material.mu_i.grain_density=2500",
    ];
    let dt_with = |d: &str| {
        let mut set = mu_i.to_vec();
        let key = format!("material.mu_i.grain_diameter={d}");
        set.push(&key);
        let mut sim = common::simulation::<2>(common::case(common::COLUMN_2D, &set));
        let mut integrator = Integrator::new(&sim);
        integrator.step(&mut sim).unwrap();
        sim.dt
    };
    let small = dt_with("1e-4");
    let large = dt_with("1.0");
    // eta <= (mu_2 - mu_s) d sqrt(rho_s p) / I0 = 2.3e3 Pa s at the base for
    // d = 1 m (p = 981 Pa, mu_s = 0.48), so 0.125 h^2 rho/eta >= 3.8e-6 s,
    // far below the acoustic 0.2 h/c_s = 4.6e-5 s.
    assert!((small - 4.6e-5).abs() < 0.1e-5, "acoustic limit {small}");
    assert!(
        large < 0.2 * small && large > 3.7e-6,
        "viscous limit {large}"
    );
}
