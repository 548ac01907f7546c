//! The soil pair sums on the device (`shaders/rates.wgsl`): what
//! `physics::Model::rates` sums over each particle's soil neighbours, with
//! gravity, as a gather (each particle visits its neighbours, where the CPU
//! visits each pair once and adds it to both), so the sums differ from the
//! CPU's only by the order of the additions. Two passes: each particle's
//! artificial stress, then the sums. The pair constants are the CPU's own
//! table (`dissipation::MaterialPairs`), the kernel's constants those of
//! `kernel::Kernel`.

use super::cells::DeviceCells;
use super::{Gpu, Passes, source};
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
    pad: u32,
    support2: f64,
    inv_w_dx: f64,
    art_epsilon: f64,
    art_n: f64,
    softening: f64,
    riemann_limiter: f64,
    gravity: [f64; 3],
}

impl Constants {
    fn of<const D: usize>(model: &Model<'_, D>, pairs: &MaterialPairs) -> Self {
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
            pad: 0,
            support2: model.kernel.support().powi(2),
            inv_w_dx: model.inv_w_dx,
            art_epsilon: model.artificial_stress.epsilon,
            art_n: model.artificial_stress.n,
            softening: pairs.softening,
            riemann_limiter: d.riemann_limiter,
            gravity,
        }
    }
}

/// Values per particle in the rates buffer: drho, grad v, dv/dt and the
/// neighbour count.
const fn stride(d: usize) -> usize {
    2 + d * d + d
}

/// The pair sums' passes, the cell list they search, and their buffers.
pub struct DeviceRates<const D: usize> {
    passes: Passes,
    pub cells: DeviceCells<D>,
    constants: wgpu::Buffer,
    pairs: wgpu::Buffer,
}

impl<const D: usize> DeviceRates<D> {
    /// The device's pair sums of `model` over particles in `[lo, hi]`; an
    /// error names what of `model` the device does not have yet.
    pub fn new(
        gpu: &Gpu,
        model: &Model<'_, D>,
        lo: Vector<D>,
        hi: Vector<D>,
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
        Ok(Self {
            passes: gpu.passes(&src, &["artificial", "sums"], 15),
            cells: DeviceCells::new(gpu, lo, hi, model.kernel.support()),
            constants: gpu.buffer("constants", &[Constants::of(model, &pairs)]),
            pairs: gpu.buffer("pairs", &table),
        })
    }

    /// Every soil particle's rates at `state` (`physics::Model::rates` of
    /// a case without walls), by particle index.
    pub fn rates(&mut self, gpu: &Gpu, soil: &Soil<D>, state: &State<D>) -> Vec<Rate<D>> {
        let n = state.x.len();
        let flat =
            |v: &[Vector<D>]| -> Vec<f64> { v.iter().flat_map(|x| x.iter().copied()).collect() };
        let sigma: Vec<f64> = state.sigma.iter().flat_map(|s| s.0).collect();
        let material: Vec<u32> = soil.material.iter().map(|&m| m as u32).collect();
        let x = gpu.buffer("x", &flat(&state.x));
        let rate = gpu.empty::<f64>("rate", n * stride(D));
        self.cells.build(gpu, &x, n);
        let c = &self.cells;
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
            ],
        );
        let mut encoder = gpu.encoder();
        for pipeline in &self.passes.pipelines {
            Gpu::dispatch(&mut encoder, pipeline, &group, n as u32);
        }
        gpu.submit(encoder);
        let values: Vec<f64> = gpu.read(&rate, n * stride(D));
        values
            .chunks_exact(stride(D))
            .map(|r| Rate {
                drho: r[0],
                grad_v: Matrix::<D>::from_row_slice(&r[1..1 + D * D]),
                acc: Vector::<D>::from_column_slice(&r[1 + D * D..1 + D * D + D]),
                neighbours: r[1 + D * D + D] as u32,
            })
            .collect()
    }
}
