//! The soil pair sums on the device (`shaders/rates.wgsl`): what
//! `physics::Model::rates` sums over each particle's soil neighbours, with
//! the wall images and gravity, as a gather (each particle visits its neighbours, where the CPU
//! visits each pair once and adds it to both), so the sums differ from the
//! CPU's only by the order of the additions. Two passes: each particle's
//! artificial stress, then the sums. The pair constants are the CPU's own
//! table (`dissipation::MaterialPairs`), the kernel's constants those of
//! `kernel::Kernel`.

use super::cells::DeviceCells;
use super::codes::kernel_code;
use super::{Gpu, Passes, pass, source};
use crate::layout::shader_struct;
use talus_solver::boundary::friction::Contact;
use talus_solver::boundary::{WallCondition, WallPressure, Walls};
use talus_solver::dissipation::{MaterialPairs, RiemannPairs, Viscosity};
use talus_solver::material::DruckerPrager;
use talus_solver::particles::{Soil, State};
use talus_solver::physics::{Carried, Model, Rate};
use talus_solver::space::{Matrix, Real, Sym3, Vector};

shader_struct! {
    /// The kernel as the shaders read it (`Kernel` of `shaders/common.wgsl`).
    pub(crate) struct Kernel as Kernel {
        kind: u32,
        pad: u32,
        h: f64,
        inv_h: f64,
        norm: f64,
    }
}

shader_struct! {
    /// The constants of the pair terms (`Model` of `shaders/rates.wgsl`).
    pub(crate) struct Constants as Model {
        kernel: Kernel,
        materials: u32,
        constant_viscosity: u32,
        riemann: u32,
        hydrostatic: u32,
        wall_viscosity: u32,
        basal_share: u32,
        friction: u32,
        mu_i: u32,
        support2: f64,
        inv_w_dx: f64,
        art_epsilon: f64,
        art_n: f64,
        softening: f64,
        riemann_limiter: f64,
        riemann_wall_limiter: f64,
        wall_volume: f64,
        gravity: [f64; 3],
    }
}

impl Constants {
    fn of<const D: usize>(
        model: &Model<'_, D>,
        pairs: &MaterialPairs,
        walls: &Walls<D>,
        friction: bool,
    ) -> Self {
        let (kind, inv_h, norm) = model.kernel.parts();
        let d = &model.dissipation;
        let mut gravity = [0.0; 3];
        gravity[..D].copy_from_slice(model.gravity.as_slice());
        Self {
            kernel: Kernel {
                kind: kernel_code(kind),
                pad: 0,
                h: model.kernel.h(),
                inv_h,
                norm,
            },
            materials: model.materials.len() as u32,
            constant_viscosity: (model.viscosity == Viscosity::Constant) as u32,
            riemann: match (d.riemann, d.riemann_pairs) {
                (false, _) => 0,
                (true, RiemannPairs::Separating) => 1,
                (true, RiemannPairs::All) => 2,
            },
            hydrostatic: (model.wall_pressure == WallPressure::Hydrostatic) as u32,
            wall_viscosity: d.wall_viscosity as u32,
            basal_share: model.basal_share as u32,
            friction: friction as u32,
            mu_i: model.materials.iter().any(|m| m.mu_i.is_some()) as u32,
            support2: model.kernel.support().powi(2),
            inv_w_dx: model.inv_w_dx,
            art_epsilon: model.artificial_stress.epsilon,
            art_n: model.artificial_stress.n,
            softening: pairs.softening,
            riemann_limiter: d.riemann_limiter,
            riemann_wall_limiter: d.riemann_wall_limiter,
            wall_volume: walls.volume,
            gravity,
        }
    }
}

/// Values per particle in the rates buffer: drho, grad v, dv/dt and the
/// neighbour count.
const fn stride(d: usize) -> usize {
    2 + d * d + d
}

/// The rates of a rates buffer's values (`stride` a particle).
fn rates_of<const D: usize>(values: &[f64]) -> Vec<Rate<D>> {
    let rate = |r: &[f64]| Rate {
        drho: r[0],
        grad_v: Matrix::<D>::from_row_slice(&r[1..1 + D * D]),
        acc: Vector::<D>::from_column_slice(&r[1 + D * D..1 + D * D + D]),
        neighbours: r[1 + D * D + D] as u32,
    };
    values.chunks_exact(stride(D)).map(rate).collect()
}

/// A rates buffer's values of `rates` (`rates_of`'s inverse).
fn values_of<const D: usize>(rates: &[Rate<D>]) -> Vec<f64> {
    let row_major = |r: &Rate<D>| r.grad_v.transpose().iter().copied().collect::<Vec<f64>>();
    let each = |r: &Rate<D>| {
        let mut v = vec![r.drho];
        v.extend(row_major(r));
        v.extend(r.acc.iter());
        v.push(r.neighbours as f64);
        v
    };
    rates.iter().flat_map(each).collect()
}

/// The wall particles on the device and their cell list (built once the
/// walls are uploaded: they do not move).
struct DeviceWalls<const D: usize> {
    cells: DeviceCells<D>,
    x: wgpu::Buffer,
    normal: wgpu::Buffer,
    condition: wgpu::Buffer,
}

impl<const D: usize> DeviceWalls<D> {
    /// `walls` on the device, bucketed by a cell list over `bounds` of
    /// `support` (periodic along x over `period`); an error names what the
    /// device cannot hold.
    fn upload(
        gpu: &Gpu,
        walls: &Walls<D>,
        bounds: (Vector<D>, Vector<D>),
        (support, period): (Real, Option<Real>),
    ) -> Result<Self, String> {
        let condition: Vec<u32> = walls
            .condition
            .iter()
            .map(|c| match c {
                WallCondition::NoSlip => 0,
                WallCondition::FreeSlip => 1,
                WallCondition::Friction => 2,
            })
            .collect();
        let x = gpu.buffer("wall x", &flat(&walls.x));
        let cells = DeviceCells::new(gpu, bounds, (support, period), walls.len())?;
        cells.build(gpu, &x);
        Ok(Self {
            cells,
            x,
            normal: gpu.buffer("wall normal", &flat(&walls.normal)),
            condition: gpu.buffer("wall condition", &condition),
        })
    }
}

/// The soil's state on the device (`particles::State`), a buffer per
/// field, vectors as D values each and the stress as six (`space::Sym3`).
pub(crate) struct DeviceState {
    pub x: wgpu::Buffer,
    pub v: wgpu::Buffer,
    pub rho: wgpu::Buffer,
    pub sigma: wgpu::Buffer,
    pub adps: wgpu::Buffer,
    pub load: wgpu::Buffer,
}

impl DeviceState {
    /// `state` on the device (a load of zeros where it has none yet).
    pub fn upload<const D: usize>(gpu: &Gpu, state: &State<D>) -> Self {
        let n = state.x.len();
        let sigma: Vec<f64> = state.sigma.iter().flat_map(|s| s.0).collect();
        let load: Vec<f64> = if state.load.len() == n {
            state.load.iter().flatten().copied().collect()
        } else {
            vec![0.0; 2 * n]
        };
        Self {
            x: gpu.buffer("x", &flat(&state.x)),
            v: gpu.buffer("v", &flat(&state.v)),
            rho: gpu.buffer("rho", &state.rho),
            sigma: gpu.buffer("sigma", &sigma),
            adps: gpu.buffer("adps", &state.adps),
            load: gpu.buffer("load", &load),
        }
    }

    /// The state of `n` particles read back, with the load where `load`.
    pub fn download<const D: usize>(&self, gpu: &Gpu, n: usize, load: bool) -> State<D> {
        let vectors = |b: &wgpu::Buffer| -> Vec<Vector<D>> {
            let values: Vec<f64> = gpu.read(b, n * D);
            values
                .chunks_exact(D)
                .map(Vector::<D>::from_column_slice)
                .collect()
        };
        let sigma: Vec<f64> = gpu.read(&self.sigma, n * 6);
        State {
            x: vectors(&self.x),
            v: vectors(&self.v),
            rho: gpu.read(&self.rho, n),
            sigma: sigma
                .chunks_exact(6)
                .map(|s| Sym3(s.try_into().expect("six components")))
                .collect(),
            adps: gpu.read(&self.adps, n),
            load: if load {
                let load: Vec<f64> = gpu.read(&self.load, 2 * n);
                load.chunks_exact(2).map(|l| [l[0], l[1]]).collect()
            } else {
                Vec::new()
            },
        }
    }
}

/// What a step does not change of the soil on the device.
pub(crate) struct DeviceSoil {
    pub mass: wgpu::Buffer,
    pub material: wgpu::Buffer,
}

impl DeviceSoil {
    pub fn upload<const D: usize>(gpu: &Gpu, soil: &Soil<D>) -> Self {
        let material: Vec<u32> = soil.material.iter().map(|&m| m as u32).collect();
        Self {
            mass: gpu.buffer("mass", &soil.mass),
            material: gpu.buffer("material", &material),
        }
    }
}

/// The pair sums' passes, the cell lists they search, and their buffers:
/// each particle's artificial stress, rates and contact, by particle index.
pub struct DeviceRates<const D: usize> {
    passes: Passes,
    pub cells: DeviceCells<D>,
    walls: DeviceWalls<D>,
    /// The box, support and period of the cell lists.
    grid: ((Vector<D>, Vector<D>), (Real, Option<Real>)),
    /// Whether the friction walls' contacts are wanted.
    friction: bool,
    pub(crate) constants: wgpu::Buffer,
    pairs: wgpu::Buffer,
    art: wgpu::Buffer,
    has_art: wgpu::Buffer,
    pub(crate) rate: wgpu::Buffer,
    /// The rates of the evaluation before the last (`keep_older`), which
    /// the half step's prediction takes (`integrator::Predictor`).
    pub(crate) older: wgpu::Buffer,
    pub(crate) contact: wgpu::Buffer,
    rheology: wgpu::Buffer,
    gradient: wgpu::Buffer,
    /// mu(I): each particle's viscous stress and kinematic viscosity.
    pub(crate) viscous: wgpu::Buffer,
    /// Whether a material has the mu(I) rheology (its passes run).
    pub(crate) mu_i: bool,
    /// The number of soil particles.
    n: usize,
}

impl<const D: usize> DeviceRates<D> {
    /// The device's pair sums of `model` over `n` particles in the box
    /// `bounds` beside `walls`, with `friction` the friction walls'
    /// contacts, periodic along x over `period` where given; an error
    /// names what the device cannot hold.
    pub fn new(
        gpu: &Gpu,
        model: &Model<'_, D>,
        bounds: (Vector<D>, Vector<D>),
        walls: &Walls<D>,
        (n, friction, period): (usize, bool, Option<Real>),
    ) -> Result<Self, String> {
        let pairs = model.material_pairs();
        let src = source::<D>(pass::RATES);
        let support = model.kernel.support();
        let constants = Constants::of(model, &pairs, walls, friction);
        Ok(Self {
            passes: gpu.passes(&src, &PASSES, 25),
            cells: DeviceCells::new(gpu, bounds, (support, period), n)?,
            walls: DeviceWalls::upload(gpu, walls, bounds, (support, period))?,
            grid: (bounds, (support, period)),
            friction,
            constants: gpu.buffer("constants", &[constants]),
            pairs: gpu.buffer("pairs", &pair_table(&pairs)),
            art: gpu.empty::<f64>("art", n * D * D),
            has_art: gpu.empty::<u32>("has art", n),
            rate: gpu.empty::<f64>("rate", n * stride(D)),
            older: gpu.empty::<f64>("older rates", n * stride(D)),
            contact: gpu.empty::<f64>("contact", n * (D + 1)),
            rheology: gpu.buffer("rheology", &rheology_table(model.materials)),
            gradient: gpu.empty::<f64>("velocity gradient", n * D * D),
            viscous: gpu.empty::<f64>("viscous stress", n * (D * D + 1)),
            mu_i: constants.mu_i == 1,
            n,
        })
    }

    /// The wall particles `walls` in place of those uploaded (the terrain
    /// held has changed); an error names what the device cannot hold.
    pub(crate) fn set_walls(&mut self, gpu: &Gpu, walls: &Walls<D>) -> Result<(), String> {
        let (bounds, search) = self.grid;
        self.walls = DeviceWalls::upload(gpu, walls, bounds, search)?;
        Ok(())
    }

    /// The materials' pair constants again (a stage has changed a material).
    pub(crate) fn set_materials(&self, gpu: &Gpu, model: &Model<'_, D>) {
        gpu.write(&self.pairs, &pair_table(&model.material_pairs()));
        gpu.write(&self.rheology, &rheology_table(model.materials));
    }

    /// Records into `encoder` the passes that evaluate the rates (and
    /// contacts) of `soil` at `state`, both on the device.
    pub(crate) fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        soil: &DeviceSoil,
        state: &DeviceState,
    ) {
        self.cells.record(gpu, encoder, &state.x);
        let (c, w) = (&self.cells, &self.walls);
        let group = gpu.bind(
            &self.passes.group,
            &[
                &self.constants,
                &c.grid_buffer,
                &state.x,
                &state.v,
                &state.rho,
                &soil.mass,
                &state.sigma,
                &soil.material,
                &self.pairs,
                &self.art,
                &self.has_art,
                &c.coord,
                &c.start,
                &c.sorted,
                &self.rate,
                &w.cells.grid_buffer,
                &w.x,
                &w.normal,
                &w.condition,
                &w.cells.start,
                &w.cells.sorted,
                &self.contact,
                &self.rheology,
                &self.gradient,
                &self.viscous,
            ],
        );
        for (pass, pipeline) in PASSES.iter().zip(&self.passes.pipelines) {
            if self.mu_i || !MU_I_PASSES.contains(pass) {
                Gpu::dispatch(encoder, pipeline, &group, self.n as u32);
            }
        }
    }

    /// Records into `encoder` the copy of the last evaluation's rates into
    /// the older ones, before the next evaluation writes over them.
    pub(crate) fn keep_older(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_buffer_to_buffer(&self.rate, 0, &self.older, 0, self.older.size());
    }

    /// The older rates (`keep_older`), read back by particle index.
    pub(crate) fn read_older(&self, gpu: &Gpu) -> Vec<Rate<D>> {
        rates_of(&gpu.read::<f64>(&self.older, self.n * stride(D)))
    }

    /// The largest kinematic viscosity of mu(I) in the last evaluation
    /// (none without it), m^2/s.
    pub(crate) fn max_viscosity(&self, gpu: &Gpu) -> Real {
        if !self.mu_i {
            return 0.0;
        }
        let values: Vec<f64> = gpu.read(&self.viscous, self.n * (D * D + 1));
        let nu = values.chunks_exact(D * D + 1).map(|v| v[D * D]);
        nu.fold(0.0, Real::max)
    }

    /// Takes up an evaluation kept by index (`read`'s inverse, a
    /// checkpoint's) and the older rates: with mu(I) every particle's
    /// kinematic viscosity the evaluation's largest, which is all the step
    /// reads of it (the time step's least, `step.wgsl`).
    pub(crate) fn write(&self, gpu: &Gpu, carried: &Carried<D>, older: Option<&[Rate<D>]>) {
        gpu.write(&self.rate, &values_of(&carried.rates));
        if let Some(older) = older {
            gpu.write(&self.older, &values_of(older));
        }
        if self.friction {
            let values = carried.contacts.iter();
            let values = values.flat_map(|c| c.push.iter().copied().chain([c.basal]));
            gpu.write(&self.contact, &values.collect::<Vec<f64>>());
        }
        if self.mu_i {
            let mut values = vec![0.0; self.n * (D * D + 1)];
            for v in values.chunks_exact_mut(D * D + 1) {
                v[D * D] = carried.max_kinematic_viscosity;
            }
            gpu.write(&self.viscous, &values);
        }
    }

    /// The rates and, with friction walls, the contacts of the last
    /// evaluation, read back by particle index.
    pub(crate) fn read(&self, gpu: &Gpu) -> (Vec<Rate<D>>, Vec<Contact<D>>) {
        let n = self.n;
        let rates = rates_of(&gpu.read::<f64>(&self.rate, n * stride(D)));
        let contacts = if self.friction {
            let values: Vec<f64> = gpu.read(&self.contact, n * (D + 1));
            values
                .chunks_exact(D + 1)
                .map(|c| Contact {
                    push: Vector::<D>::from_column_slice(&c[..D]),
                    basal: c[D],
                })
                .collect()
        } else {
            Vec::new()
        };
        (rates, contacts)
    }

    /// Every soil particle's rates at `state` (`physics::Model::rates`),
    /// and with friction walls what they do to each, by particle index.
    pub fn rates(
        &self,
        gpu: &Gpu,
        soil: &Soil<D>,
        state: &State<D>,
    ) -> (Vec<Rate<D>>, Vec<Contact<D>>) {
        let device = DeviceState::upload(gpu, state);
        let mut encoder = gpu.encoder();
        self.record(gpu, &mut encoder, &DeviceSoil::upload(gpu, soil), &device);
        gpu.submit(encoder);
        self.read(gpu)
    }
}

/// The passes of an evaluation, in order (`shaders/rates.wgsl`).
const PASSES: [&str; 4] = ["artificial", "velocity_gradient", "viscous_stress", "sums"];

/// The passes only the mu(I) rheology needs.
const MU_I_PASSES: [&str; 2] = ["velocity_gradient", "viscous_stress"];

/// The mu(I) rheology of each material as the shaders read it: whether it
/// has one, then `material::MuI`'s constants.
fn rheology_table(materials: &[DruckerPrager]) -> Vec<f64> {
    materials
        .iter()
        .flat_map(|m| match m.mu_i {
            None => [0.0; 8],
            Some(r) => {
                let (d, rho_s) = (r.grain_diameter, r.grain_density);
                [1.0, r.mu_s, r.mu_2, r.i0, d, rho_s, r.max_viscosity, 0.0]
            }
        })
        .collect()
}

/// The pair constants as the shaders read them: the viscosity constant and
/// the sound speed of each pair of materials.
fn pair_table(pairs: &MaterialPairs) -> Vec<f64> {
    pairs
        .table()
        .iter()
        .flat_map(|p| [p.viscosity, p.sound_speed])
        .collect()
}

/// Vectors as the shaders read them: D values each, one after the other.
pub(crate) fn flat<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied()).collect()
}
