//! The soil pair sums on the device (`shaders/rates.wgsl`): what
//! `physics::Model::rates` sums over each particle's soil neighbours, with
//! the wall images and gravity, as a gather (each particle visits its neighbours, where the CPU
//! visits each pair once and adds it to both), so the sums differ from the
//! CPU's only by the order of the additions. Two passes: each particle's
//! artificial stress, then the sums. The pair constants are the CPU's own
//! table (`dissipation::MaterialPairs`), the kernel's constants those of
//! `kernel::Kernel`.

use super::cells::DeviceCells;
use super::{Gpu, Passes, source};
use crate::boundary::friction::Contact;
use crate::boundary::{WallCondition, WallPressure, Walls};
use crate::dissipation::{MaterialPairs, RiemannPairs, Viscosity};
use crate::kernel::KernelKind;
use crate::particles::{Soil, State};
use crate::physics::{Model, Rate};
use crate::space::{Matrix, Vector};

/// The kernel as the shaders read it (`Kernel` of `shaders/common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Kernel {
    kind: u32,
    pad: u32,
    h: f64,
    inv_h: f64,
    norm: f64,
}

/// The constants of the pair terms (`Model` of `shaders/rates.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Constants {
    kernel: Kernel,
    materials: u32,
    constant_viscosity: u32,
    riemann: u32,
    hydrostatic: u32,
    wall_viscosity: u32,
    basal_share: u32,
    friction: u32,
    pad: u32,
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
                kind: match kind {
                    KernelKind::YangLiu => 0,
                    KernelKind::WendlandC2 => 1,
                    KernelKind::CubicSpline => 2,
                },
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
            pad: 0,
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

/// The wall particles on the device and their cell list (built once: the
/// walls do not move).
struct DeviceWalls<const D: usize> {
    cells: DeviceCells<D>,
    x: wgpu::Buffer,
    normal: wgpu::Buffer,
    condition: wgpu::Buffer,
}

/// The pair sums' passes, the cell lists they search, and their buffers.
pub struct DeviceRates<const D: usize> {
    passes: Passes,
    pub cells: DeviceCells<D>,
    walls: DeviceWalls<D>,
    /// Whether the friction walls' contacts are wanted.
    friction: bool,
    constants: wgpu::Buffer,
    pairs: wgpu::Buffer,
}

impl<const D: usize> DeviceRates<D> {
    /// The device's pair sums of `model` over particles in `[lo, hi]` beside
    /// `walls`, with `friction` the friction walls' contacts; an error
    /// names what of `model` the device does not have yet.
    pub fn new(
        gpu: &Gpu,
        model: &Model<'_, D>,
        (lo, hi): (Vector<D>, Vector<D>),
        walls: &Walls<D>,
        friction: bool,
    ) -> Result<Self, String> {
        if model.materials.iter().any(|m| m.mu_i.is_some()) {
            return Err("the device's pair sums do not have the mu(I) rheology yet".into());
        }
        let mut pairs = MaterialPairs::default();
        pairs.fill::<D>(model.materials, model.viscosity, model.kernel.h());
        let table: Vec<f64> = pairs
            .table()
            .iter()
            .flat_map(|p| [p.viscosity, p.sound_speed])
            .collect();
        let src = source::<D>(include_str!("shaders/rates.wgsl"));
        let support = model.kernel.support();
        let condition: Vec<u32> = walls
            .condition
            .iter()
            .map(|c| match c {
                WallCondition::NoSlip => 0,
                WallCondition::FreeSlip => 1,
                WallCondition::Friction => 2,
            })
            .collect();
        let walls_x = gpu.buffer("wall x", &flat(&walls.x));
        let mut wall_cells = DeviceCells::new(gpu, lo, hi, support);
        wall_cells.build(gpu, &walls_x, walls.len());
        let constants = Constants::of(model, &pairs, walls, friction);
        Ok(Self {
            passes: gpu.passes(&src, &["artificial", "sums"], 22),
            cells: DeviceCells::new(gpu, lo, hi, support),
            walls: DeviceWalls {
                cells: wall_cells,
                x: walls_x,
                normal: gpu.buffer("wall normal", &flat(&walls.normal)),
                condition: gpu.buffer("wall condition", &condition),
            },
            friction,
            constants: gpu.buffer("constants", &[constants]),
            pairs: gpu.buffer("pairs", &table),
        })
    }

    /// Every soil particle's rates at `state` (`physics::Model::rates`),
    /// and with friction walls what they do to each, by particle index.
    pub fn rates(
        &mut self,
        gpu: &Gpu,
        soil: &Soil<D>,
        state: &State<D>,
    ) -> (Vec<Rate<D>>, Vec<Contact<D>>) {
        let n = state.x.len();
        let sigma: Vec<f64> = state.sigma.iter().flat_map(|s| s.0).collect();
        let material: Vec<u32> = soil.material.iter().map(|&m| m as u32).collect();
        let x = gpu.buffer("x", &flat(&state.x));
        let rate = gpu.empty::<f64>("rate", n * stride(D));
        let contact = gpu.empty::<f64>("contact", n * (D + 1));
        self.cells.build(gpu, &x, n);
        let (c, w) = (&self.cells, &self.walls);
        let group = gpu.bind(
            &self.passes.group,
            &[
                &self.constants,
                &c.grid_buffer,
                &x,
                &gpu.buffer("v", &flat(&state.v)),
                &gpu.buffer("rho", &state.rho),
                &gpu.buffer("mass", &soil.mass),
                &gpu.buffer("sigma", &sigma),
                &gpu.buffer("material", &material),
                &self.pairs,
                &gpu.empty::<f64>("art", n * D * D),
                &gpu.empty::<u32>("has art", n),
                &c.coord,
                &c.start,
                &c.sorted,
                &rate,
                &w.cells.grid_buffer,
                &w.x,
                &w.normal,
                &w.condition,
                &w.cells.start,
                &w.cells.sorted,
                &contact,
            ],
        );
        let mut encoder = gpu.encoder();
        for pipeline in &self.passes.pipelines {
            Gpu::dispatch(&mut encoder, pipeline, &group, n as u32);
        }
        gpu.submit(encoder);
        let values: Vec<f64> = gpu.read(&rate, n * stride(D));
        let rates = values
            .chunks_exact(stride(D))
            .map(|r| Rate {
                drho: r[0],
                grad_v: Matrix::<D>::from_row_slice(&r[1..1 + D * D]),
                acc: Vector::<D>::from_column_slice(&r[1 + D * D..1 + D * D + D]),
                neighbours: r[1 + D * D + D] as u32,
            })
            .collect();
        let contacts = if self.friction {
            let values: Vec<f64> = gpu.read(&contact, n * (D + 1));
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
}

/// Vectors as the shaders read them: D values each, one after the other.
fn flat<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied()).collect()
}
