//! The GPU path against the CPU, pass by pass, on the device `Gpu::open`
//! finds: without a GPU, Mesa's software Vulkan device (lavapipe), which
//! .ci/run installs. A machine with neither fails these tests with the line
//! that says how to get one.

use talus::boundary::Walls;
use talus::case::Case;
use talus::gpu::Gpu;
use talus::gpu::cells::DeviceCells;
use talus::gpu::rates::DeviceRates;
use talus::integrator::{Integrator, Parameters};
use talus::neighbours::CellList;
use talus::physics::{Buffers, Neighbourhood, Rate};
use talus::scene::Scene;
use talus::simulation::Simulation;
use talus::space::{Real, Sym3, Tensor3, Vector};

fn gpu() -> Gpu {
    Gpu::open().unwrap_or_else(|e| panic!("{e}"))
}

/// A generator of uniform numbers in [0, 1) (xorshift), fixed by `seed`.
fn uniform(seed: u64) -> impl FnMut() -> Real {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as Real / (1u64 << 53) as Real
    }
}

#[test]
fn the_device_sorts_particles_by_cell_in_the_cpus_order() {
    let gpu = gpu();
    let mut rnd = uniform(3);
    for d in [2, 3] {
        let n = if d == 2 { 3000 } else { 4000 };
        // A box of 0.3 m, particles spread a little past it on every side
        // (clamped into the edge cells), radius 0.024 m.
        let points: Vec<Vec<Real>> = (0..n)
            .map(|_| (0..d).map(|_| 0.36 * rnd() - 0.03).collect())
            .collect();
        match d {
            2 => check_order::<2>(&gpu, &points),
            _ => check_order::<3>(&gpu, &points),
        }
    }
}

fn check_order<const D: usize>(gpu: &Gpu, points: &[Vec<Real>]) {
    let x: Vec<Vector<D>> = points
        .iter()
        .map(|p| Vector::<D>::from_column_slice(p))
        .collect();
    let (lo, hi, radius) = (Vector::<D>::zeros(), Vector::<D>::repeat(0.3), 0.024);
    let mut cpu = CellList::new(lo, hi, radius);
    cpu.build(&x);
    let mut device = DeviceCells::new(gpu, lo, hi, radius);
    let flat: Vec<f64> = x.iter().flat_map(|p| p.iter().copied()).collect();
    // Twice, the second time over fewer particles in a smaller block: the
    // buffers are reused.
    device.build(gpu, &gpu.buffer("x", &flat), x.len());
    assert_eq!(device.order(gpu), cpu.order(), "{D}D order");
    assert_eq!(device.rank(gpu), cpu.rank(), "{D}D rank");
    let few = &x[..x.len() / 3];
    let shrunk: Vec<Vector<D>> = few.iter().map(|p| p * 0.5).collect();
    cpu.build(&shrunk);
    let flat: Vec<f64> = shrunk.iter().flat_map(|p| p.iter().copied()).collect();
    device.build(gpu, &gpu.buffer("x", &flat), shrunk.len());
    assert_eq!(device.order(gpu), cpu.order(), "{D}D order, rebuilt");
    assert_eq!(device.rank(gpu), cpu.rank(), "{D}D rank, rebuilt");
}

/// A case's soil shaken out of its lattice, with random velocities,
/// densities and stresses (a third of the particles in tension, so the
/// artificial stress takes part).
fn shaken<const D: usize>(case: &Case, seed: u64) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case).unwrap());
    let dx = case.resolution.dx;
    let mut uniform = uniform(seed);
    let mut rnd = move || uniform() - 0.5;
    let state = &mut sim.soil.state;
    for k in 0..state.x.len() {
        state.x[k] += Vector::<D>::from_fn(|_, _| rnd()) * 0.6 * dx;
        state.v[k] = Vector::<D>::from_fn(|_, _| rnd());
        state.rho[k] *= 1.0 + 0.02 * rnd();
        let bias = if k % 3 == 0 { 300.0 } else { -300.0 };
        let t = Tensor3::from_fn(|r, c| 400.0 * rnd() + if r == c { bias } else { 0.0 });
        state.sigma[k] = Sym3::from(&(t + t.transpose()));
    }
    sim
}

/// The CPU's rates of `sim`'s soil with no walls, by particle index.
fn cpu_rates<const D: usize>(sim: &Simulation<D>) -> Vec<Rate<D>> {
    let model = Integrator::model(&Parameters::of(sim.case()), sim);
    let mut soil_cells = sim.cell_list();
    soil_cells.build(&sim.soil.x);
    let walls = Walls::<D>::default();
    let mut wall_cells = sim.cell_list();
    wall_cells.build(&walls.x);
    let around = Neighbourhood {
        soil: &sim.soil,
        state: &sim.soil.state,
        walls: &walls,
        soil_cells: &soil_cells,
        wall_cells: &wall_cells,
    };
    let mut buffers = Buffers::default();
    model.rates(&around, &mut buffers, false);
    let rank = soil_cells.rank();
    (0..sim.soil.x.len())
        .map(|i| buffers.rates()[rank[i] as usize])
        .collect()
}

/// The device's rates of `sim`'s soil equal the CPU's within 1e-12 of each
/// field's largest value, and the neighbour counts exactly.
fn check_rates<const D: usize>(gpu: &Gpu, sim: &Simulation<D>, what: &str) {
    let expected = cpu_rates(sim);
    let model = Integrator::model(&Parameters::of(sim.case()), sim);
    let mut device = DeviceRates::new(gpu, &model, sim.lo, sim.hi).unwrap();
    let got = device.rates(gpu, &sim.soil, &sim.soil.state);
    type Field<const D: usize> = fn(&Rate<D>) -> Vec<Real>;
    let fields: [(&str, Field<D>); 3] = [
        ("drho", |s| vec![s.drho]),
        ("grad_v", |s| s.grad_v.iter().copied().collect()),
        ("acc", |s| s.acc.iter().copied().collect()),
    ];
    for (name, field) in fields {
        let scale = expected
            .iter()
            .flat_map(field)
            .map(Real::abs)
            .fold(0.0, Real::max);
        assert!(scale > 0.0, "{what}: {name}");
        let mut worst: Real = 0.0;
        for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
            assert_eq!(
                g.neighbours, e.neighbours,
                "{what}: particle {i}'s neighbours"
            );
            for (g, e) in field(g).iter().zip(field(e)) {
                worst = worst.max((g - e).abs() / scale);
            }
        }
        assert!(
            worst <= 1e-12,
            "{what}: {name} differs by {worst:.2e} of its largest value"
        );
    }
}

/// The shipped Bui case at dx 10 mm (20 x 10 soil particles), with its
/// material's keys `without` and `overrides`.
fn bui_with(without: &[&str], overrides: &[&str]) -> Case {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/bui2008.toml");
    let mut table: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    table.remove("reference");
    let material = table["material"].as_table_mut().unwrap();
    for key in without {
        material.remove(*key);
    }
    let overrides: Vec<String> = ["resolution.dx=0.01"]
        .iter()
        .chain(overrides)
        .map(|s| s.to_string())
        .collect();
    Case::parse(
        &table.to_string(),
        "bui2008",
        path.parent().unwrap(),
        &overrides,
    )
    .unwrap()
}

#[test]
fn the_devices_soil_pair_sums_are_the_cpus() {
    let gpu = gpu();
    // The Bui case as shipped: constant viscosity on every pair, the
    // pressure jump on separating pairs, the artificial stress.
    let bui = bui_with(&[], &[]);
    check_rates(
        &gpu,
        &shaken::<2>(&bui, 5),
        "2D, constant viscosity, jump on separating pairs",
    );
    // The paper's artificial viscosity (approaching pairs), the jump on
    // every pair, the Wendland kernel.
    let paper = bui_with(
        &["kinematic_viscosity"],
        &[
            "material.viscosity_alpha=0.1",
            "dissipation.riemann_pairs=\"all\"",
            "numerics.kernel=\"wendland_c2\"",
        ],
    );
    check_rates(
        &gpu,
        &shaken::<2>(&paper, 6),
        "2D, artificial viscosity, jump on all pairs",
    );
    // A 3D block, artificial viscosity, no jump.
    let block = talus::bench::block3d(600);
    check_rates(&gpu, &shaken::<3>(&block, 7), "3D, artificial viscosity");
}
