//! The GPU path against the CPU, pass by pass, on the device `Gpu::open`
//! finds: without a GPU, Mesa's software Vulkan device (lavapipe), which
//! .ci/run installs. A machine with neither fails these tests with the line
//! that says how to get one.

mod common;

use common::talus;
use talus::boundary::friction::Contact;
use talus::boundary::{WallCondition, Walls};
use talus::case::Case;
use talus::dissipation::Viscosity;
use talus::friction_law::FrictionLaw;
use talus::gpu::Gpu;
use talus::gpu::cells::DeviceCells;
use talus::gpu::rates::DeviceRates;
use talus::gpu::step::DeviceIntegrator;
use talus::integrator::{Integrator, Parameters};
use talus::kernel::KernelKind;
use talus::material::DpFit;
use talus::neighbours::CellList;
use talus::physics::{Buffers, Neighbourhood, Rate};
use talus::report::Report;
use talus::scene::Scene;
use talus::simulation::Simulation;
use talus::space::{Real, Sym3, Tensor3, Vector};
use talus::terrain::field::Field as Surface;

use strum::IntoEnumIterator;

/// A device-facing enum's value as a case file names it (`"cubic_spline"`).
fn key(value: impl serde::Serialize) -> String {
    serde_json::to_value(value).unwrap().to_string()
}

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

/// The device buckets by column (`gpu::cells`): its order is the CPU's
/// (cells by linear index, the vertical axis slowest; by index inside a
/// cell) regrouped by column, which is the CPU's order sorted stably by
/// the plan's cell.
#[test]
fn the_device_sorts_particles_by_column_in_the_cpus_order_of_cells() {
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

/// The CPU's order and rank by cell, regrouped by column: `plan` gives a
/// point's cell coordinates along the plan axes (the CPU may store its
/// cells along other axes; within a column they come by vertical cell
/// whatever the axes).
fn by_column<const D: usize>(
    cpu: &CellList<D>,
    x: &[Vector<D>],
    plan: impl Fn(&Vector<D>) -> Vec<usize>,
) -> (Vec<u32>, Vec<u32>) {
    let column = |i: u32| {
        let c = plan(&x[i as usize]);
        c.iter().rev().fold(0, |l, &c| l * 100_000 + c)
    };
    let mut order = cpu.order().to_vec();
    order.sort_by_key(|&i| column(i));
    let mut rank = vec![0; order.len()];
    for (k, &i) in order.iter().enumerate() {
        rank[i as usize] = k as u32;
    }
    (order, rank)
}

fn check_order<const D: usize>(gpu: &Gpu, points: &[Vec<Real>]) {
    let x: Vec<Vector<D>> = points
        .iter()
        .map(|p| Vector::<D>::from_column_slice(p))
        .collect();
    let (lo, hi, radius) = (Vector::<D>::zeros(), Vector::<D>::repeat(0.3), 0.024);
    let mut cpu = CellList::new(lo, hi, radius);
    cpu.build(&x);
    let device = DeviceCells::new(gpu, (lo, hi), (radius, None), x.len()).unwrap();
    let flat = |x: &[Vector<D>]| -> Vec<f64> { x.iter().flat_map(|p| p.iter().copied()).collect() };
    device.build(gpu, &gpu.buffer("x", &flat(&x)));
    // Cells of half the radius from the origin, along the box's plan axes,
    // the particles beyond its sides in its edge cells (as
    // `CellList::coords` works them out).
    let (cell, inv_cell) = (radius / 2.0, 1.0 / (radius / 2.0));
    let last = ((hi[0] - lo[0]) / cell).ceil() as usize - 1;
    let plan = |p: &Vector<D>| {
        (0..D - 1)
            .map(|a| ((p[a] * inv_cell).max(0.0) as usize).min(last))
            .collect()
    };
    let (order, rank) = by_column(&cpu, &x, plan);
    assert_ne!(order, cpu.order(), "{D}D: the columns regroup the cells");
    assert_eq!(device.order(gpu), order, "{D}D order");
    assert_eq!(device.rank(gpu), rank, "{D}D rank");
    // Rebuilt over the same particles moved into half the box.
    let moved: Vec<Vector<D>> = x.iter().map(|p| p * 0.5).collect();
    cpu.build(&moved);
    device.build(gpu, &gpu.buffer("x", &flat(&moved)));
    let (order, rank) = by_column(&cpu, &moved, plan);
    assert_eq!(device.order(gpu), order, "{D}D order, rebuilt");
    assert_eq!(device.rank(gpu), rank, "{D}D rank, rebuilt");
    // Periodic along x over 0.29 m (cells that do not divide the box).
    let mut cpu = CellList::new(lo, hi, radius).periodic_along_x(0.29, radius);
    cpu.build(&x);
    let device = DeviceCells::new(gpu, (lo, hi), (radius, Some(0.29)), x.len()).unwrap();
    device.build(gpu, &gpu.buffer("x", &flat(&x)));
    assert_eq!(
        device.order(gpu),
        // Along a periodic x the cells keep the box's axes.
        by_column(&cpu, &x, |p| cpu.coords(p)[..D - 1].to_vec()).0,
        "{D}D order, periodic"
    );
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

/// Whether `sim` has friction walls (their contacts are wanted).
fn friction<const D: usize>(sim: &Simulation<D>) -> bool {
    sim.walls.condition.contains(&WallCondition::Friction)
}

/// The CPU's rates of `sim`'s soil beside `walls`, and with `friction` the
/// friction walls' contacts, by particle index.
fn cpu_rates<const D: usize>(
    sim: &Simulation<D>,
    walls: &Walls<D>,
    friction: bool,
) -> (Vec<Rate<D>>, Vec<Contact<D>>) {
    let model = Integrator::model(&Parameters::of(sim.case()), sim);
    let (mut list, wall_cells) = sim.neighbour_lists(&walls.x);
    list.update(&sim.soil.x, &walls.x, &wall_cells);
    let around = Neighbourhood {
        soil: &sim.soil,
        state: &sim.soil.state,
        walls,
        list: &list,
    };
    let mut buffers = Buffers::default();
    model.rates(&around, &mut buffers, friction);
    let rank = list.rank();
    let by_index = |k: usize| rank[k] as usize;
    let n = sim.soil.x.len();
    let contacts = buffers.contacts();
    (
        (0..n).map(|k| buffers.rates()[by_index(k)]).collect(),
        (0..contacts.len()).map(|k| contacts[by_index(k)]).collect(),
    )
}

/// A named field of a per-particle record, as numbers.
type Field<T> = (&'static str, fn(&T) -> Vec<Real>);

/// The largest difference between `got` and `expected` relative to the
/// largest magnitude of `expected`, in each of `fields`.
fn worst<T>(got: &[T], expected: &[T], fields: &[Field<T>]) -> Vec<(String, Real)> {
    fields
        .iter()
        .map(|(name, field)| {
            let scale = expected
                .iter()
                .flat_map(field)
                .map(Real::abs)
                .fold(0.0, Real::max);
            let mut worst: Real = 0.0;
            for (g, e) in got.iter().zip(expected) {
                for (g, e) in field(g).iter().zip(field(e)) {
                    worst = worst.max((g - e).abs() / scale);
                }
            }
            assert!(
                scale > 0.0,
                "{name} is zero everywhere: the test tests nothing"
            );
            (name.to_string(), worst)
        })
        .collect()
}

/// The device's rates of `sim`'s soil (beside its walls, or none with
/// `no_walls`) equal the CPU's within 1e-12 of each field's largest value,
/// the neighbour counts exactly, and so do the friction walls' contacts.
fn check_rates<const D: usize>(gpu: &Gpu, sim: &Simulation<D>, no_walls: bool, what: &str) {
    let walls = if no_walls {
        Walls::default()
    } else {
        sim.walls.clone()
    };
    let friction = friction(sim) && !no_walls;
    let (expected, expected_contacts) = cpu_rates(sim, &walls, friction);
    let model = Integrator::model(&Parameters::of(sim.case()), sim);
    let n = sim.soil.len();
    let period = sim.case().period();
    let device =
        DeviceRates::new(gpu, &model, (sim.lo, sim.hi), &walls, (n, friction, period)).unwrap();
    let (got, contacts) = device.rates(gpu, &sim.soil, &sim.soil.state);
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(
            g.neighbours, e.neighbours,
            "{what}: particle {i}'s neighbours"
        );
    }
    let mut worsts = worst(
        &got,
        &expected,
        &[
            ("drho", |s| vec![s.drho]),
            ("grad_v", |s| s.grad_v.iter().copied().collect()),
            ("acc", |s| s.acc.iter().copied().collect()),
        ],
    );
    assert_eq!(contacts.len(), expected_contacts.len(), "{what}: contacts");
    if !contacts.is_empty() {
        worsts.extend(worst(
            &contacts,
            &expected_contacts,
            &[
                ("push", |c| c.push.iter().copied().collect()),
                ("basal", |c| vec![c.basal]),
            ],
        ));
    }
    for (name, worst) in worsts {
        assert!(
            worst <= 1e-12,
            "{what}: {name} differs by {worst:.2e} of its largest value"
        );
    }
}

/// The shipped Bui case at dx 10 mm (20 x 10 soil particles), without the
/// keys `without` ("section.key") and with `overrides`.
fn bui_with(without: &[&str], overrides: &[&str]) -> Case {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/bui2008.toml");
    let mut table: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
    table.remove("reference");
    for path in without {
        let (section, key) = path.split_once('.').unwrap();
        table[section].as_table_mut().unwrap().remove(key);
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
fn the_devices_pair_sums_are_the_cpus() {
    let gpu = gpu();
    // The Bui case as shipped: constant viscosity on every pair, the
    // pressure jump on separating pairs, the artificial stress, friction
    // walls with a law of stresses on the bed (their basal share), the
    // wall viscosity off.
    let voellmy = [
        "boundary.friction.law=\"voellmy\"",
        "boundary.friction.xi=500",
        "boundary.friction.mu=0.3",
    ];
    let bui = bui_with(&[], &voellmy);
    let sim = shaken::<2>(&bui, 5);
    check_rates(&gpu, &sim, true, "2D, soil alone");
    check_rates(&gpu, &sim, false, "2D, friction walls");
    // The paper's artificial viscosity (approaching pairs, on the walls
    // too), the jump on every pair, the Wendland kernel, no-slip walls
    // with the hydrostatic wall pressure.
    let paper = bui_with(
        &["material.kinematic_viscosity", "boundary.friction"],
        &[
            "material.viscosity_alpha=0.1",
            "dissipation.riemann_pairs=\"all\"",
            "dissipation.wall_viscosity=true",
            "numerics.kernel=\"wendland_c2\"",
            "boundary.condition=\"no_slip\"",
            "boundary.wall_pressure=\"hydrostatic\"",
        ],
    );
    check_rates(&gpu, &shaken::<2>(&paper, 6), false, "2D, no-slip walls");
    // The mu(I) rheology: its viscous stress in every pair, from a velocity
    // gradient over the soil and the wall images.
    check_rates(&gpu, &shaken::<2>(&with_mu_i(bui), 8), false, "2D, mu(I)");
    // A 3D block on free-slip walls, artificial viscosity, no jump.
    let block = talus::bench::block3d(600);
    let mut sim = shaken::<3>(&block, 7);
    for c in &mut sim.walls.condition {
        *c = WallCondition::FreeSlip;
    }
    check_rates(&gpu, &sim, false, "3D, free-slip walls");
    // Every kernel (the cubic spline among them: the list is the enum's).
    for kind in KernelKind::iter() {
        let kernel = format!("numerics.kernel={}", key(kind));
        let case = bui_with(&[], &[&voellmy[..], &[kernel.as_str()]].concat());
        check_rates(&gpu, &shaken::<2>(&case, 9), false, &kernel);
    }
}

/// Runs `case` for `steps` steps on the CPU and on the device, the soil
/// started at velocity `kick` along x, and returns the largest difference
/// of every particle's state between the two, relative to each field's
/// largest value, by field.
fn parity_after<const D: usize>(
    gpu: &Gpu,
    case: &Case,
    steps: usize,
    kick: Real,
) -> Vec<(String, Real)> {
    let start = || {
        let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case).unwrap());
        for v in &mut sim.soil.state.v {
            v[0] = kick;
        }
        sim
    };
    parity_from(gpu, start, steps)
}

/// Runs `steps` steps on the CPU and on the device from the simulation
/// `start` makes: the largest difference of every particle's state between
/// the two, relative to each field's largest value, by field.
fn parity_from<const D: usize>(
    gpu: &Gpu,
    start: impl Fn() -> Simulation<D>,
    steps: usize,
) -> Vec<(String, Real)> {
    let case = start().case().clone();
    let (mut cpu, mut device) = (start(), start());
    let mut integrator = Integrator::new(&cpu);
    let mut on_device = DeviceIntegrator::new(gpu, &mut device).unwrap();
    for _ in 0..steps {
        integrator.step(&mut cpu).unwrap();
        on_device
            .step_until(gpu, &mut device, case.time.end)
            .unwrap();
    }
    on_device.download(gpu, &mut device);
    assert_eq!(
        cpu.lost_volume.to_bits(),
        device.lost_volume.to_bits(),
        "the volume that left the terrain"
    );
    differences(&cpu, &device)
}

/// The largest difference of every particle's state between `cpu` and
/// `device` (matched by id: the CPU reorders its particles by cell),
/// relative to each field's largest value, by field.
fn differences<const D: usize>(cpu: &Simulation<D>, device: &Simulation<D>) -> Vec<(String, Real)> {
    assert_eq!(cpu.steps, device.steps);
    assert!(
        (cpu.time - device.time).abs() <= 1e-12 * cpu.time,
        "the clocks: {} against {}",
        cpu.time,
        device.time
    );
    assert_eq!(cpu.soil.len(), device.soil.len(), "the particles left");
    let ids = cpu.soil.id.iter().max().map_or(0, |&m| m as usize + 1);
    let mut by_id = vec![0; ids];
    for (k, &id) in cpu.soil.id.iter().enumerate() {
        by_id[id as usize] = k;
    }
    let (c, g) = (&cpu.soil, &device.soil);
    let pick = |k: usize| by_id[device.soil.id[k] as usize];
    type Of<const D: usize> = fn(&talus::particles::State<D>, usize) -> Vec<Real>;
    let fields: [(&str, Of<D>); 6] = [
        ("x", |s, i| s.x[i].iter().copied().collect()),
        ("v", |s, i| s.v[i].iter().copied().collect()),
        ("rho", |s, i| vec![s.rho[i]]),
        ("sigma", |s, i| s.sigma[i].0.to_vec()),
        ("adps", |s, i| vec![s.adps[i]]),
        ("load", |s, i| s.load.get(i).map_or(vec![], |l| l.to_vec())),
    ];
    fields
        .iter()
        .map(|(name, field)| {
            let scale = (0..c.len())
                .flat_map(|i| field(c, i))
                .map(Real::abs)
                .fold(0.0, Real::max);
            let worst = (0..g.len())
                .flat_map(|k| {
                    let (e, d) = (field(c, pick(k)), field(g, k));
                    e.into_iter()
                        .zip(d)
                        .map(|(e, d)| (e - d).abs() / scale.max(Real::MIN_POSITIVE))
                })
                .fold(0.0, Real::max);
            (name.to_string(), worst)
        })
        .collect()
}

/// Asserts that after 100 steps every particle's state on the device is
/// the CPU's within 1e-9 of each field's largest value, the soil started
/// sliding along the floor at 1 m/s (so that the basal law acts).
fn check_hundred_steps<const D: usize>(gpu: &Gpu, case: &Case, what: &str) {
    for (name, worst) in parity_after::<D>(gpu, case, 100, 1.0) {
        assert!(
            worst <= 1e-9,
            "{what}, 100 steps: {name} differs by {worst:.2e}"
        );
    }
}

/// The Bui column with a cohesion of 100 kPa: it stands and sways
/// elastically, nowhere near the yield surface. In a collapse the
/// particles of the free surface, at nearly zero stress, cross the yield
/// condition by the round-off of their sums: the CPU alone, its initial
/// positions moved by 2e-16 of themselves, then ends 100 steps 3e-7 of the
/// box apart (positions) and 3 % of the largest plastic strain apart; the
/// device's different order of summation does the same. An elastic column
/// has no such branch, and its states agree to round-off.
fn elastic_bui(overrides: &[&str]) -> Case {
    let mut all = vec!["material.cohesion=1e5"];
    all.extend(overrides);
    bui_with(&[], &all)
}

#[test]
fn a_hundred_steps_on_the_device_are_the_cpus_with_every_basal_law() {
    let gpu = gpu();
    for law in FrictionLaw::one_of_each() {
        let mut case = elastic_bui(&[]);
        case.boundary.friction = Some(law);
        check_hundred_steps::<2>(&gpu, &case, &format!("{law:?}"));
    }
}

/// `case` with the mu(I) rheology of tests/rheology.rs (glass beads).
fn with_mu_i(mut case: Case) -> Case {
    case.material.mu_i = Some(talus::material::MuIParams {
        mu_2: 0.64,
        i0: 0.28,
        grain_diameter: 0.002,
        grain_density: 2500.0,
        max_viscosity: None,
    });
    case
}

/// The slab of tests/friction.rs: 20 mm of the cohesive test material on a
/// periodic floor tilted 20 degrees, sliding on Coulomb friction 0.2.
#[test]
fn a_hundred_steps_on_the_device_are_the_cpus_along_a_periodic_x() {
    let gpu = gpu();
    let slab = common::case(
        common::COLUMN_2D,
        &[
            "resolution.dx=0.0025",
            "domain.length=0.05",
            "domain.periodic=true",
            "column.height=0.02",
            "material.cohesion=1.0e5",
            "numerics.slope_angle=20",
            "boundary.condition=\"friction\"",
            "boundary.friction.law=\"coulomb\"",
            "boundary.friction.mu=0.2",
        ],
    );
    // Started at 1 m/s: in 100 steps particles cross the period's ends.
    check_hundred_steps::<2>(&gpu, &slab, "periodic slab");
}

/// An erodible layer built at rest (`erodible.stress = "rest"`) on the
/// Mangeney incline at 23.5 degrees, two spacings thick under a column of
/// one particle: run 10 ms from rest on the device and on the CPU, still
/// at rest on both away from the end walls (its shear held elastically: a
/// plastic strain under 1e-4, where the layer built geostatic crept with
/// 0.2), their positions within 1 nm and stresses within 1e-4. At rest the friction's stop (a particle stopped or not by
/// round-off) sets the velocities at 1e-5 m/s and the adaptive step with
/// them (the clocks 3e-7 apart after 200 steps), so the two run to one
/// time and compare each particle.
#[test]
fn a_layer_at_rest_on_a_slope_stays_at_rest_on_the_device_as_on_the_cpu() {
    let layer = Case::load(
        &common::root().join("cases/mangeney2010_incline16.toml"),
        &[
            "resolution.dx=0.005",
            "erodible.thickness=0.01",
            "column.length=0.005",
            "column.height=0.005",
            "domain.length=0.3",
            "numerics.slope_angle=23.5",
        ]
        .map(String::from),
    )
    .unwrap();
    let gpu = gpu();
    let start = || Simulation::<2>::new(layer.clone(), Scene::build(&layer).unwrap());
    let (mut cpu, mut device) = (start(), start());
    let mut integrator = Integrator::new(&cpu);
    let mut on_device = DeviceIntegrator::new(&gpu, &mut device).unwrap();
    let end = 0.01;
    common::run_to(&mut cpu, &mut integrator, end);
    while device.time < end * (1.0 - 1e-12) {
        on_device.step_until(&gpu, &mut device, end).unwrap();
    }
    on_device.download(&gpu, &mut device);
    // The layer away from the end walls (within 3 cm of them it yields a
    // little: the mirror images carry no shear), by particle id.
    let middle = |sim: &Simulation<2>| {
        let mut of: Vec<(u32, usize)> = (0..sim.soil.len())
            .filter(|&i| {
                sim.soil.material[i] == talus::particles::ERODIBLE
                    && (0.05..0.25).contains(&sim.soil.x0[i][0])
            })
            .map(|i| (sim.soil.id[i], i))
            .collect();
        of.sort_unstable();
        of
    };
    let (on_cpu, on_gpu) = (middle(&cpu), middle(&device));
    assert_eq!(on_cpu.len(), on_gpu.len());
    let scale = on_cpu
        .iter()
        .map(|&(_, i)| cpu.soil.state.sigma[i].tensor().norm())
        .fold(0.0, Real::max);
    for (&(id, i), &(other, k)) in on_cpu.iter().zip(&on_gpu) {
        assert_eq!(id, other);
        let (c, g) = (&cpu.soil.state, &device.soil.state);
        for (s, on) in [(c, "cpu"), (g, "device")] {
            let j = if on == "cpu" { i } else { k };
            assert!(
                s.v[j].norm() < 1e-3 && s.adps[j] < 1e-4,
                "{on}: particle {id} at {} m/s, plastic strain {}",
                s.v[j].norm(),
                s.adps[j]
            );
        }
        let dsigma = (c.sigma[i].tensor() - g.sigma[k].tensor()).norm() / scale;
        assert!(
            (c.x[i] - g.x[k]).norm() < 1e-9 && dsigma < 1e-4,
            "particle {id}: stress {dsigma}"
        );
    }
}

/// A velocity-weakening friction inside the mass (Lucas et al. 2014, as
/// the Frank Slide has it) needs the column to yield, and a yielding
/// column kicked to 1 m/s is chaotic: the CPU alone, its positions moved by
/// 2e-16 of themselves, ends 40 steps 2.4e-5 apart in position and 2 % in
/// stress, and the device as much (2.6e-5). Over the first 20 steps the
/// two agree to round-off, except the plastic strain, which the particles
/// of the free surface at nearly zero stress gain or not by round-off
/// (docs/gpu.md); each fit of the cone in turn.
#[test]
fn twenty_steps_of_a_yielding_column_with_velocity_weakening_friction_are_the_cpus() {
    let gpu = gpu();
    for fit in DpFit::iter().map(key) {
        let mut case = bui_with(
            &[],
            &[
                "material.dilatancy_angle=5",
                &format!("numerics.dp_fit={fit}"),
            ],
        );
        case.material.friction_law = Some(FrictionLaw::one_of_each()[1]);
        for (name, worst) in parity_after::<2>(&gpu, &case, 20, 1.0) {
            if name != "adps" {
                assert!(
                    worst <= 1e-9,
                    "{fit}, 20 steps: {name} differs by {worst:.2e}"
                );
            }
        }
    }
}

/// Every form of the liquid-regime viscosity (the list is the enum's, each
/// set by an exhaustive match), and mu(I) beside the constant one.
#[test]
fn a_hundred_steps_on_the_device_are_the_cpus_with_every_rheology() {
    let gpu = gpu();
    for form in Viscosity::iter() {
        let case = match form {
            Viscosity::Artificial => bui_with(
                &["material.kinematic_viscosity"],
                &["material.cohesion=1e5", "material.viscosity_alpha=0.1"],
            ),
            Viscosity::Constant => elastic_bui(&[]),
        };
        check_hundred_steps::<2>(&gpu, &case, &format!("{form:?} viscosity"));
    }
    check_hundred_steps::<2>(&gpu, &with_mu_i(elastic_bui(&[])), "mu(I)");
}

#[test]
fn a_hundred_steps_on_the_device_are_the_cpus_on_every_wall() {
    let gpu = gpu();
    let no_slip = bui_with(
        &["boundary.friction"],
        &[
            "material.cohesion=1e5",
            "boundary.condition=\"no_slip\"",
            "boundary.wall_pressure=\"hydrostatic\"",
            "dissipation.wall_viscosity=true",
        ],
    );
    check_hundred_steps::<2>(&gpu, &no_slip, "no-slip walls");
    // Every wall condition (the list is the enum's), on the elastic column.
    for condition in WallCondition::iter() {
        let without: &[&str] = match condition {
            WallCondition::Friction => &[],
            WallCondition::NoSlip | WallCondition::FreeSlip => &["boundary.friction"],
        };
        let set = format!("boundary.condition={}", key(condition));
        let case = bui_with(without, &["material.cohesion=1e5", &set]);
        check_hundred_steps::<2>(&gpu, &case, &set);
    }
    let mut block = talus::bench::block3d(400);
    block.material.cohesion = 1e5;
    check_hundred_steps::<3>(&gpu, &block, "3D block");
}

/// A shipped case with `--set` overrides.
fn shipped(name: &str, overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Case::load(&common::root().join("cases").join(name), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// The simulation of a field case with every fifth soil particle put 3/4
/// of a spacing under the bed, moving into it at 2 m/s, and the rest
/// sliding along x at `kick`: the terrain contact acts on the first step,
/// the basal law on every one.
fn sunk<const D: usize>(case: &Case, kick: Real) -> Simulation<D> {
    let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case).unwrap());
    let dx = case.resolution.dx;
    let site = sim.site.as_ref().expect("a field case");
    for i in 0..sim.soil.len() {
        let x = sim.soil.state.x[i];
        let v = &mut sim.soil.state.v[i];
        v[0] = kick;
        if i % 5 == 0
            && let Some(bed) = Surface::<D>::at(&site.bed, &x)
        {
            sim.soil.state.x[i][D - 1] = bed - 0.75 * dx;
            v[D - 1] = -2.0;
        }
    }
    sim
}

/// Asserts that 100 steps of the field case `case` (from `sunk`) end alike
/// on both devices, within 1e-9 of each field's largest value, and that
/// the terrain contact put particles back on the first step.
fn check_field<const D: usize>(gpu: &Gpu, case: &Case, kick: Real, what: &str) {
    let mut once = sunk::<D>(case, kick);
    let mut integrator = Integrator::new(&once);
    integrator.step(&mut once).unwrap();
    let site = once.site.as_ref().unwrap();
    let dx = case.resolution.dx;
    let caught = (0..once.soil.len())
        .filter(|&i| {
            let x = once.soil.x[i];
            Surface::<D>::at(&site.bed, &x).is_some_and(|bed| x[D - 1] == bed - 0.5 * dx)
        })
        .count();
    assert!(caught > 0, "{what}: the contact caught no particle");
    for (name, worst) in parity_from::<D>(gpu, || sunk(case, kick), 100) {
        assert!(
            worst <= 1e-9,
            "{what}, 100 steps: {name} differs by {worst:.2e}"
        );
    }
}

/// Field cases: the DEM's bilinear surface and every kind of release on it
/// (a thickness raster; a depth raster in a polygon; a uniform depth; the
/// DEM above a surface after), an erodible layer, a friction zone over
/// part of the release, the profile with a cross-section, each elastic (a
/// cohesion of 1 GPa, no stage: a yielding free surface is chaotic, see
/// `elastic_bui`).
#[test]
fn a_hundred_steps_of_field_cases_on_the_device_are_the_cpus() {
    let gpu = gpu();
    let dir = tempfile::tempdir().unwrap();
    let elastic = "material.cohesion=1e9";
    // The Frank release spans x = 300 to 1300 m: the zone takes its west part.
    let west = dir.path().join("west.csv");
    std::fs::write(&west, "x,y\n20,20\n800,20\n800,4040\n20,4040\n").unwrap();
    let zone = format!(
        "boundary.friction_zones=[{{ polygon = {:?}, mu_0 = 0.6 }}]",
        west.to_str().unwrap()
    );
    let frank = shipped("frank_slide.toml", &["resolution.dx=80", elastic, &zone]);
    check_field::<3>(&gpu, &frank, 1.0, "Frank Slide, thickness raster, a zone");
    let msh = |release: &[&str]| {
        let mut sets = vec!["resolution.dx=8", elastic];
        sets.extend(release);
        shipped("mt_st_helens_2021.toml", &sets)
    };
    let polygon = "data/mt_st_helens_2021/landslide_polygon.asc";
    let erodible = "erodible.depth=\"data/mt_st_helens_2021/example_erodible.asc\"";
    check_field::<3>(
        &gpu,
        &msh(&[erodible]),
        1.0,
        "Mt St Helens, depth in a polygon, erodible",
    );
    check_field::<3>(
        &gpu,
        &msh(&[&format!(
            "release={{ uniform_depth = 6.0, polygon = {polygon:?} }}"
        )]),
        1.0,
        "Mt St Helens, uniform depth in a polygon",
    );
    let data = common::root().join("cases/data/mt_st_helens_2021");
    let mut after = talus::terrain::raster::Raster::read(&data.join("pre_runout_DEM.asc")).unwrap();
    let depth = talus::terrain::raster::Raster::read(&data.join("landslide_depth.asc")).unwrap();
    assert!(after.same_grid(&depth));
    for (z, d) in after.values.iter_mut().zip(&depth.values) {
        if d.is_finite() {
            *z -= d.abs();
        }
    }
    let after_path = dir.path().join("after.asc");
    after.write(&after_path).unwrap();
    let after_set = format!("release={{ after = {:?} }}", after_path.to_str().unwrap());
    check_field::<3>(
        &gpu,
        &msh(&[&after_set]),
        1.0,
        "Mt St Helens, the DEM above a surface after",
    );
    let yigong = shipped("yigong.toml", &["resolution.dx=128", elastic, "stages=[]"]);
    check_field::<3>(&gpu, &yigong, 1.0, "Yigong, a profile with a cross-section");
}

/// A 2D field case on a profile, with an erodible layer and a stage's pore
/// pressure ratio, under every basal law.
#[test]
fn a_hundred_steps_of_a_profile_case_on_the_device_are_the_cpus_with_every_basal_law() {
    let gpu = gpu();
    for law in FrictionLaw::one_of_each() {
        let mut case = common::case(
            common::FIELD_2D,
            &[
                "material.cohesion=1e9",
                "terrain.profile=[[0.0, 12.0], [30.0, 0.0], [60.0, 0.0]]",
                "release.thickness_profile=[[4.0, 2.0], [10.0, 2.0]]",
                "erodible.depth_profile=[[12.0, 0.0], [14.0, 1.0], [30.0, 1.0]]",
                "stages=[{ time = 0.02, pore_pressure_ratio = 0.3 }]",
                "boundary.condition=\"friction\"",
                "boundary.friction={ law = \"coulomb\", mu = 0.3 }",
            ],
        );
        case.boundary.friction = Some(law);
        check_field::<2>(&gpu, &case, 1.0, &format!("{law:?}"));
    }
}

/// Soil that leaves the terrain (off the end of the profile) is removed on
/// both devices alike: the same particles, the same volume lost.
#[test]
fn soil_leaves_the_terrain_alike_on_both_devices() {
    let gpu = gpu();
    let case = common::case(
        common::FIELD_2D,
        &[
            "material.cohesion=1e9",
            "terrain.profile=[[0.0, 0.0], [14.0, 0.0]]",
            "boundary.condition=\"friction\"",
            "boundary.friction={ law = \"coulomb\", mu = 0.1 }",
        ],
    );
    let start = || sunk::<2>(&case, 20.0);
    let released = start().soil.len();
    let differences = parity_from::<2>(&gpu, start, 100);
    let mut cpu = start();
    let mut integrator = Integrator::new(&cpu);
    for _ in 0..100 {
        integrator.step(&mut cpu).unwrap();
    }
    assert!(
        cpu.soil.len() < released && cpu.lost_volume > 0.0,
        "{} of {released} left, {} m2 lost",
        cpu.soil.len(),
        cpu.lost_volume
    );
    for (name, worst) in differences {
        assert!(
            worst <= 1e-9,
            "after leaving: {name} differs by {worst:.2e}"
        );
    }
}

/// A layer thrown at 20 m/s along a profile, past the terrain the device
/// held at its start: the device holds the terrain again where the flow
/// goes (`DeviceIntegrator::cover`), and 200 steps end as the CPU's (a
/// device that kept its first terrain leaves the layer on none: the
/// friction then acts on the contact alone).
#[test]
fn the_device_holds_the_terrain_where_the_flow_goes() {
    let gpu = gpu();
    let case = common::case(
        common::FIELD_2D,
        &[
            "material.cohesion=1e9",
            "time.end=5.0",
            "boundary.condition=\"friction\"",
            "boundary.friction={ law = \"coulomb\", mu = 0.1 }",
        ],
    );
    let start = || {
        let mut sim = common::simulation::<2>(case.clone());
        for v in &mut sim.soil.state.v {
            v[0] = 20.0;
        }
        sim
    };
    let (mut cpu, mut device) = (start(), start());
    let mut integrator = Integrator::new(&cpu);
    let mut on_device = DeviceIntegrator::new(&gpu, &mut device).unwrap();
    let held = device.walls.x.clone();
    let edge = held.iter().map(|x| x[0]).fold(0.0, Real::max);
    for _ in 0..200 {
        integrator.step(&mut cpu).unwrap();
        on_device
            .step_until(&gpu, &mut device, case.time.end)
            .unwrap();
    }
    on_device.download(&gpu, &mut device);
    let front = device.soil.x.iter().map(|x| x[0]).fold(0.0, Real::max);
    assert!(
        front > edge,
        "the front at {front} m, the terrain first held up to {edge} m"
    );
    assert_ne!(held, device.walls.x, "the device's terrain did not change");
    for (name, worst) in differences(&cpu, &device) {
        assert!(worst <= 1e-9, "200 steps: {name} differs by {worst:.2e}");
    }
}

/// Asserts that the hazard maps the device takes over `steps` steps of
/// `case` (started sliding at `kick`) are those the host takes of the same
/// states (`Report::update` on the soil brought back every step): each map
/// within 1e-12 of its largest value, the cells reached the same. The
/// volume that left the terrain.
fn check_hazard<const D: usize>(
    gpu: &Gpu,
    case: &Case,
    kick: Real,
    steps: usize,
    what: &str,
) -> Real {
    let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case).unwrap());
    for v in &mut sim.soil.state.v {
        v[0] = kick;
    }
    let mut host = Report::new(&sim);
    host.update(&sim);
    let mut device = DeviceIntegrator::new(gpu, &mut sim).unwrap();
    device.take_hazard(gpu, &sim, host.hazard().unwrap());
    for _ in 0..steps {
        device.step_until(gpu, &mut sim, case.time.end).unwrap();
        device.download(gpu, &mut sim);
        host.update(&sim);
    }
    let expected = host.hazard().unwrap();
    let mut got = expected.clone();
    device.download_hazard(gpu, &mut got);
    let maps = [
        ("max_depth", &got.max_depth, &expected.max_depth),
        ("max_speed", &got.max_speed, &expected.max_speed),
        ("max_energy", &got.max_energy, &expected.max_energy),
        ("max_pressure", &got.max_pressure, &expected.max_pressure),
        ("arrival", &got.arrival, &expected.arrival),
    ];
    for (name, g, e) in maps {
        let scale = e
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, Real::max);
        assert!(scale > 0.0, "{what}: {name} is empty");
        for (k, (g, e)) in g.iter().zip(e).enumerate() {
            assert_eq!(g.is_nan(), e.is_nan(), "{what}: {name} reached at cell {k}");
            if e.is_finite() {
                assert!(
                    (g - e).abs() <= 1e-12 * scale,
                    "{what}: {name} at cell {k}: {g} against {e}"
                );
            }
        }
    }
    sim.lost_volume
}

/// The device's hazard maps against the host's: on a DEM (the Frank Slide
/// at dx 80 m), with an erodible layer whose particles count only once
/// entrained (Mt St Helens at dx 8 m), and through soil leaving the
/// terrain (a step the host then takes itself, the device's buffers made
/// anew).
#[test]
fn the_devices_hazard_maps_are_the_hosts() {
    let gpu = gpu();
    let frank = shipped("frank_slide.toml", &["resolution.dx=80"]);
    check_hazard::<3>(&gpu, &frank, 1.0, 100, "Frank Slide");
    let erodible = "erodible.depth=\"data/mt_st_helens_2021/example_erodible.asc\"";
    let msh = shipped("mt_st_helens_2021.toml", &["resolution.dx=8", erodible]);
    check_hazard::<3>(&gpu, &msh, 5.0, 100, "Mt St Helens, erodible");
    let leaving = common::case(
        common::FIELD_2D,
        &[
            "terrain.profile=[[0.0, 0.0], [14.0, 0.0]]",
            "boundary.condition=\"friction\"",
            "boundary.friction={ law = \"coulomb\", mu = 0.1 }",
        ],
    );
    let lost = check_hazard::<2>(&gpu, &leaving, 20.0, 100, "soil leaving the terrain");
    assert!(lost > 0.0, "no soil left the terrain");
}

#[test]
fn a_checkpoint_written_on_one_device_resumes_on_the_other() {
    let gpu = gpu();
    let case = elastic_bui(&[]);
    let start = || Simulation::<2>::new(case.clone(), Scene::build(&case).unwrap());
    let end = case.time.end;
    // The CPU alone, 60 steps.
    let mut reference = start();
    let mut integrator = Integrator::new(&reference);
    for _ in 0..60 {
        integrator.step(&mut reference).unwrap();
    }
    // 30 on the device, then 30 on the CPU from its checkpoint.
    let mut sim = start();
    let mut device = DeviceIntegrator::new(&gpu, &mut sim).unwrap();
    for _ in 0..30 {
        device.step_until(&gpu, &mut sim, end).unwrap();
    }
    device.download(&gpu, &mut sim);
    let state = Some(device.resume_state(&gpu, &sim));
    let (mut resumed, _, state) = common::through_file(&sim, &Report::new(&sim), state);
    let mut integrator = Integrator::new(&resumed);
    integrator.resume(&mut resumed, &state.unwrap());
    for _ in 0..30 {
        integrator.step(&mut resumed).unwrap();
    }
    for (name, worst) in differences(&reference, &resumed) {
        assert!(
            worst <= 1e-9,
            "device then CPU: {name} differs by {worst:.2e}"
        );
    }
    // 30 on the CPU, then 30 on the device from its checkpoint.
    let mut sim = start();
    let mut integrator = Integrator::new(&sim);
    for _ in 0..30 {
        integrator.step(&mut sim).unwrap();
    }
    let state = Some(integrator.resume_state());
    let (mut resumed, _, state) = common::through_file(&sim, &Report::new(&sim), state);
    let mut device = DeviceIntegrator::new(&gpu, &mut resumed).unwrap();
    device.resume(&gpu, &state.unwrap());
    for _ in 0..30 {
        device.step_until(&gpu, &mut resumed, end).unwrap();
    }
    device.download(&gpu, &mut resumed);
    for (name, worst) in differences(&reference, &resumed) {
        assert!(
            worst <= 1e-9,
            "CPU then device: {name} differs by {worst:.2e}"
        );
    }
}

/// A field case's checkpoint (the soil and the hazard maps) written on one
/// device resumes on the other: the elastic Frank Slide at dx 80 m sliding
/// at 1 m/s, 30 + 30 steps against 60 on the CPU, the soil within 1e-9
/// and every map within 1e-9 of its largest value.
#[test]
fn a_field_checkpoint_written_on_one_device_resumes_on_the_other() {
    let gpu = gpu();
    let case = shipped(
        "frank_slide.toml",
        &["resolution.dx=80", "material.cohesion=1e9"],
    );
    let end = case.time.end;
    let start = || {
        let mut sim = Simulation::<3>::new(case.clone(), Scene::build(&case).unwrap());
        for v in &mut sim.soil.state.v {
            v[0] = 1.0;
        }
        let mut report = Report::new(&sim);
        report.update(&sim);
        (sim, report)
    };
    let on_cpu = |sim: &mut Simulation<3>, report: &mut Report| {
        let mut integrator = Integrator::new(sim);
        for _ in 0..30 {
            integrator.step(sim).unwrap();
            report.update(sim);
        }
    };
    let on_device = |sim: &mut Simulation<3>, report: &mut Report| {
        let mut device = DeviceIntegrator::new(&gpu, sim).unwrap();
        device.take_hazard(&gpu, sim, report.hazard().unwrap());
        for _ in 0..30 {
            device.step_until(&gpu, sim, end).unwrap();
        }
        device.download(&gpu, sim);
        device.download_hazard(&gpu, report.hazard_mut().unwrap());
    };
    let (mut reference, mut expected) = start();
    on_cpu(&mut reference, &mut expected);
    on_cpu(&mut reference, &mut expected);
    let compare = |sim: &Simulation<3>, report: &Report, what: &str| {
        for (name, worst) in differences(&reference, sim) {
            assert!(worst <= 1e-9, "{what}: {name} differs by {worst:.2e}");
        }
        let (e, g) = (expected.hazard().unwrap(), report.hazard().unwrap());
        for (name, e, g) in [
            ("max_depth", &e.max_depth, &g.max_depth),
            ("max_speed", &e.max_speed, &g.max_speed),
            ("max_energy", &e.max_energy, &g.max_energy),
            ("max_pressure", &e.max_pressure, &g.max_pressure),
            ("arrival", &e.arrival, &g.arrival),
        ] {
            let scale = e
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(0.0, Real::max);
            for (e, g) in e.iter().zip(g) {
                assert_eq!(e.is_nan(), g.is_nan(), "{what}: {name}, the cells reached");
                if e.is_finite() {
                    assert!(
                        (e - g).abs() <= 1e-9 * scale,
                        "{what}: {name}: {e} against {g}"
                    );
                }
            }
        }
    };
    let (mut sim, mut report) = start();
    on_device(&mut sim, &mut report);
    let (mut resumed, mut report) = common::through_checkpoint_with(&sim, &report);
    on_cpu(&mut resumed, &mut report);
    compare(&resumed, &report, "device then CPU");
    let (mut sim, mut report) = start();
    on_cpu(&mut sim, &mut report);
    let (mut resumed, mut report) = common::through_checkpoint_with(&sim, &report);
    on_device(&mut resumed, &mut report);
    compare(&resumed, &report, "CPU then device");
}

/// A repeated run on the device is bit-identical: the order of every sum
/// is fixed (the cells' by particle index, not by how the atomics fell).
#[test]
fn a_run_on_the_device_repeats_bit_for_bit() {
    let gpu = gpu();
    let case = bui_with(&[], &[]);
    let run = || {
        let mut sim = Simulation::<2>::new(case.clone(), Scene::build(&case).unwrap());
        let mut device = DeviceIntegrator::new(&gpu, &mut sim).unwrap();
        for _ in 0..150 {
            device.step_until(&gpu, &mut sim, case.time.end).unwrap();
        }
        device.download(&gpu, &mut sim);
        sim
    };
    let (a, b) = (run(), run());
    assert_eq!(a.time.to_bits(), b.time.to_bits());
    assert_eq!(a.soil.x, b.soil.x);
    assert_eq!(a.soil.v, b.soil.v);
    assert_eq!(a.soil.sigma, b.soil.sigma);
    assert_eq!(a.soil.adps, b.soil.adps);
}

/// `talus run` of the Bui case at dx 10 mm to `end` on `device`, into
/// `out`: its summary.json.
fn bui_run(device: &str, end: &str, out: &std::path::Path) -> serde_json::Value {
    run_on("cases/bui2008.toml", "0.01", end, device, out)
}

/// `talus run` of `case` at spacing `dx` to `end` on `device`, into `out`:
/// its summary.json.
fn run_on(
    case: &str,
    dx: &str,
    end: &str,
    device: &str,
    out: &std::path::Path,
) -> serde_json::Value {
    let run = talus(&[
        "run",
        case,
        "--set",
        &format!("resolution.dx={dx}"),
        "--set",
        &format!("time.end={end}"),
        "--device",
        device,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The Bui collapse run by `talus run` on both devices to `end`: the fronts
/// within one spacing (10 mm), the surfaces' RMS against the experiment
/// within 1 mm of each other, the heights at the wall within one spacing.
fn bui_on_both_devices(end: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cpu = bui_run("cpu", end, &dir.path().join("cpu"));
    let gpu = bui_run("gpu", end, &dir.path().join("gpu"));
    assert_eq!(cpu["device"], "cpu");
    assert!(
        gpu["device"].as_str().unwrap().starts_with("gpu: "),
        "{}",
        gpu["device"]
    );
    let at = |s: &serde_json::Value, path: &[&str]| {
        path.iter()
            .fold(s, |v, k| &v[*k])
            .as_f64()
            .unwrap_or_else(|| panic!("{path:?}"))
    };
    for (path, tolerance) in [
        (&["headline", "front_m"][..], 0.01),
        (&["headline", "height_at_wall_m"][..], 0.01),
        (&["headline", "reference", "surface_rms_m"][..], 0.001),
    ] {
        let (c, g) = (at(&cpu, path), at(&gpu, path));
        assert!(
            (c - g).abs() <= tolerance,
            "{path:?} at t = {end} s: {c} (CPU) against {g} (GPU)"
        );
    }
}

#[test]
fn the_bui_collapse_runs_alike_on_both_devices_while_it_flows() {
    bui_on_both_devices("0.1");
}

/// The whole collapse to rest (t = 1 s): about two minutes on the software
/// device (`cargo test --release -- --ignored`).
#[test]
#[ignore]
fn the_bui_collapse_ends_alike_on_both_devices() {
    bui_on_both_devices("1.0");
}

/// The 3D column of `cases/column3d.toml` at dx 10 mm (300 particles) to
/// its end (0.8 s) on both devices: the fronts and the heights at the wall
/// within one spacing. About ten minutes on the software device
/// (`cargo test --release -- --ignored`).
#[test]
#[ignore]
fn the_3d_column_ends_alike_on_both_devices() {
    let dir = tempfile::tempdir().unwrap();
    let run = |device: &str| {
        let out = dir.path().join(device);
        run_on("cases/column3d.toml", "0.01", "0.8", device, &out)["headline"].clone()
    };
    let (cpu, gpu) = (run("cpu"), run("gpu"));
    for key in ["front_m", "height_at_wall_m"] {
        let (c, g) = (cpu[key].as_f64().unwrap(), gpu[key].as_f64().unwrap());
        assert!((c - g).abs() <= 0.01, "{key}: {c} (CPU) against {g} (GPU)");
    }
}

/// The Frank Slide at dx 80 m (69 particles over 8,032 of terrain) run by
/// `talus run` on both devices to `end` (the device's hazard maps taken on
/// the device): the runouts within one DEM cell
/// (20 m), the volumes left on the terrain and lost off it equal (to the
/// round-off of their sums), the impacted areas within 1 %.
fn frank_on_both_devices(end: &str) {
    let dir = tempfile::tempdir().unwrap();
    let run = |device: &str| {
        let out = dir.path().join(device);
        run_on("cases/frank_slide.toml", "80", end, device, &out)["field"].clone()
    };
    let (cpu, gpu) = (run("cpu"), run("gpu"));
    let at = |s: &serde_json::Value, key: &str| s[key].as_f64().unwrap_or_else(|| panic!("{key}"));
    let runout = (at(&cpu, "runout_m"), at(&gpu, "runout_m"));
    assert!(
        (runout.0 - runout.1).abs() <= 20.0,
        "runout at t = {end} s: {runout:?}"
    );
    // Equal but for the order of their sums (the device keeps its own).
    for key in ["deposit_volume_m3", "left_terrain_volume_m3"] {
        let (c, g) = (at(&cpu, key), at(&gpu, key));
        assert!(
            (c - g).abs() <= 1e-12 * c.max(1.0),
            "{key} at t = {end} s: {c} against {g}"
        );
    }
    let area = (at(&cpu, "impacted_area_m2"), at(&gpu, "impacted_area_m2"));
    assert!(
        (area.0 - area.1).abs() <= 0.01 * area.0,
        "impacted area at t = {end} s: {area:?}"
    );
}

#[test]
fn the_coarse_frank_slide_runs_alike_on_both_devices_while_it_flows() {
    frank_on_both_devices("20");
}

/// The whole run to t = 150 s: about a minute on the software device
/// (`cargo test --release -- --ignored`). Measured 2026-12-22: runout
/// 3,875 (CPU) and 3,891 m (device), deposit and lost volumes equal,
/// impacted area 4.847 and 4.852 km^2.
#[test]
#[ignore]
fn the_coarse_frank_slide_ends_alike_on_both_devices() {
    frank_on_both_devices("150");
}

#[test]
fn without_an_adapter_a_gpu_run_says_how_to_get_one_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(["run", "cases/bui2008.toml", "--device", "gpu", "--out"])
        .arg(&out)
        .current_dir(common::root())
        .env("VK_ICD_FILENAMES", dir.path().join("no-driver.json"))
        .env("VK_DRIVER_FILES", dir.path().join("no-driver.json"))
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.contains("no GPU adapter") && last.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn check_names_the_device_a_tank_or_a_field_case_runs_on() {
    for case in ["cases/bui2008.toml", "cases/yigong.toml"] {
        let check = talus(&["check", case, "--device", "gpu"]);
        assert!(
            check.status.success(),
            "{case}: {}",
            String::from_utf8_lossy(&check.stderr)
        );
        assert!(String::from_utf8_lossy(&check.stdout).contains("device: runs on"));
    }
}

/// Runs `case` 100 steps on both devices from the soil sliding along x at
/// `kick` and asserts that the particles its thin layer made (at least
/// one) are the same and every particle's state and every column's layer
/// left and owed agree within 1e-9 of their largest values.
fn check_growing<const D: usize>(gpu: &Gpu, case: &Case, kick: Real, what: &str) {
    let start = || {
        let mut sim = Simulation::<D>::new(case.clone(), Scene::build(case).unwrap());
        for v in &mut sim.soil.state.v {
            v[0] = kick;
        }
        sim
    };
    let (mut cpu, mut device) = (start(), start());
    let released = cpu.soil.len();
    let mut integrator = Integrator::new(&cpu);
    let mut on_device = DeviceIntegrator::new(gpu, &mut device).unwrap();
    for _ in 0..100 {
        integrator.step(&mut cpu).unwrap();
        on_device
            .step_until(gpu, &mut device, case.time.end)
            .unwrap();
    }
    on_device.download(gpu, &mut device);
    let (c, g) = (
        cpu.entrainment.as_ref().unwrap(),
        device.entrainment.as_ref().unwrap(),
    );
    let made: u32 = c.made.iter().sum();
    println!("{what}: {made} particles made over {released}");
    assert!(made > 0, "{what}: no particle made");
    assert_eq!(c.made, g.made, "{what}: the particles made");
    for (name, a, b) in [("left", &c.left, &g.left), ("owed", &c.owed, &g.owed)] {
        let scale = a
            .iter()
            .map(|v| v.abs())
            .fold(Real::MIN_POSITIVE, Real::max);
        let worst = a
            .iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs() / scale)
            .fold(0.0, Real::max);
        println!("{what}: the layer's {name} differs by {worst:.2e}");
        assert!(
            worst <= 1e-9,
            "{what}: the layer {name} differs by {worst:.2e}"
        );
    }
    for (name, worst) in differences(&cpu, &device) {
        println!("{what}: {name} differs by {worst:.2e}");
        assert!(
            worst <= 1e-9,
            "{what}, 100 steps: {name} differs by {worst:.2e}"
        );
    }
}

/// The entrainment by the growth rate (`erodible.growth_rate`) on both
/// devices: elastic flows (see `elastic_bui`) sliding at 8 m/s over a thin
/// layer, in a tank (the Bui column on the friction floor over a layer 1
/// cm deep), on a 2D profile and on the Mt St Helens DEM at dx 8 m (a layer
/// 2 m deep everywhere), 100 steps: the same particles made, the states and
/// the columns within 1e-9.
#[test]
fn a_hundred_steps_of_a_growing_flow_on_the_device_are_the_cpus() {
    let gpu = gpu();
    let tank = elastic_bui(&[
        "boundary.condition=\"friction\"",
        "boundary.friction={ law = \"coulomb\", mu = 0.3 }",
        "erodible.thickness=0.01",
        "erodible.growth_rate=1.0",
    ]);
    check_growing::<2>(&gpu, &tank, 8.0, "tank");
    let profile = common::case(
        common::FIELD_2D,
        &[
            "material.cohesion=1e9",
            "terrain.profile=[[0.0, 12.0], [30.0, 0.0], [60.0, 0.0]]",
            "release.thickness_profile=[[4.0, 2.0], [10.0, 2.0]]",
            "erodible.depth_profile=[[0.0, 0.4], [60.0, 0.4]]",
            "erodible.growth_rate=0.2",
            "boundary.condition=\"friction\"",
            "boundary.friction={ law = \"coulomb\", mu = 0.3 }",
        ],
    );
    check_growing::<2>(&gpu, &profile, 8.0, "profile");
    let dir = tempfile::tempdir().unwrap();
    let data = common::root().join("cases/data/mt_st_helens_2021");
    let ground = talus::terrain::raster::Raster::read(&data.join("pre_runout_DEM.asc")).unwrap();
    let (w, h) = (ground.ncols as i64, ground.nrows as i64);
    let height =
        |c: i64, r: i64| ground.values[(r.clamp(0, h - 1) * w + c.clamp(0, w - 1)) as usize];
    let mut layer = ground.clone();
    for (k, v) in layer.values.iter_mut().enumerate() {
        let (c, r) = (k as i64 % w, k as i64 / w);
        // 2 m wherever the DEM has heights all around.
        let held = (-1..=1).all(|i| (-1..=1).all(|j| height(c + i, r + j).is_finite()));
        *v = if held { 2.0 } else { Real::NAN };
    }
    let depth = dir.path().join("layer.asc");
    layer.write(&depth).unwrap();
    let dem = shipped(
        "mt_st_helens_2021.toml",
        &[
            "resolution.dx=8",
            "material.cohesion=1e9",
            &format!("erodible.depth={:?}", depth.to_str().unwrap()),
            "erodible.growth_rate=0.05",
        ],
    );
    check_growing::<3>(&gpu, &dem, 8.0, "Mt St Helens");
}
