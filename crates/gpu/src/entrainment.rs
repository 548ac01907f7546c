//! A thin erodible layer taken by the growth rate on the device
//! (`shaders/entrainment.wgsl`): after every step the columns erode, carry
//! what they owe with the flow and test their blocks on the device, as
//! `entrainment::Entrainment::erode` does on the CPU; where a block owes
//! half a particle the flag comes back set and at the next step's start
//! the host makes the particles (`Entrainment::make_owed`) and gives the
//! device its soil anew (the pipelines compiled once, `Gpu::passes`). Each column gathers its particles in the order of the cell list,
//! where the CPU adds them in its own order: the columns agree to the
//! round-off of their sums.

use super::rates::DeviceSoil;
use super::{Gpu, Passes, pass, source};
use crate::layout::shader_struct;
use talus_sim::entrainment::Entrainment;
use talus_sim::simulation::Simulation;
use talus_solver::space::Real;

shader_struct! {
    /// The layer's constants as the shader reads them (`Layer` of
    /// `shaders/entrainment.wgsl`).
    pub(crate) struct Constants as Layer {
        columns: [u32; 2],
        blocks: [u32; 2],
        growth_rate: f64,
        dx: f64,
        origin: [f64; 2],
        particle: f64,
        area: f64,
    }
}

/// The entry points of the shader, in the order they run after a step.
const PASSES: [&str; 5] = ["erode", "carry_x", "settle", "carry_y", "blocks"];

/// The layer's columns on the device and their passes.
pub struct DeviceEntrainment {
    passes: Passes,
    constants: wgpu::Buffer,
    left: wgpu::Buffer,
    owed: wgpu::Buffer,
    next: wgpu::Buffer,
    flow: wgpu::Buffer,
    density: wgpu::Buffer,
    flag: wgpu::Buffer,
    columns: usize,
    blocks: usize,
}

impl DeviceEntrainment {
    /// The columns of `layer` (`sim`'s) on the device.
    pub fn new<const D: usize>(gpu: &Gpu, sim: &Simulation<D>, layer: &Entrainment) -> Self {
        let blocks = layer.blocks();
        let constants = Constants {
            columns: layer.columns.map(|n| n as u32),
            blocks: blocks.map(|n| n as u32),
            growth_rate: layer.growth_rate,
            dx: layer.dx,
            origin: layer.origin,
            particle: layer.particle,
            area: layer.dx.powi(D as i32 - 1),
        };
        let columns = layer.left.len();
        let src = source::<D>(pass::ENTRAINMENT);
        Self {
            passes: gpu.passes(&src, &PASSES, 15),
            constants: gpu.buffer("layer", &[constants]),
            left: gpu.buffer("layer left", &layer.left),
            owed: gpu.buffer("layer owed", &layer.owed),
            next: gpu.buffer("layer owed next", &layer.owed),
            flow: gpu.buffer("layer flow", &vec![0.0f64; columns * (D + 1)]),
            density: gpu.buffer("density", &sim.densities()),
            flag: gpu.buffer("layer flag", &[0u32]),
            columns,
            blocks: blocks[0] * blocks[1],
        }
    }

    /// Records into `encoder` the layer's step after the soil's: the soil
    /// `soil` at `x` and `v` (the step's end), the cell list of its half
    /// step (`grid`, `start`, `sorted`), the step's outcome; the flag
    /// cleared first.
    pub(super) fn record<const D: usize>(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        (soil, x, v): (&DeviceSoil, &wgpu::Buffer, &wgpu::Buffer),
        (grid, start, sorted): (&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer),
        outcome: &wgpu::Buffer,
    ) {
        gpu.write(&self.flag, &[0u32]);
        let group = gpu.bind(
            &self.passes.group,
            &[
                &self.constants,
                grid,
                start,
                sorted,
                x,
                v,
                &soil.mass,
                &soil.material,
                &self.density,
                &self.left,
                &self.owed,
                &self.next,
                &self.flow,
                outcome,
                &self.flag,
            ],
        );
        let carries = if D == 3 { 2 } else { 1 };
        let order = [0]
            .into_iter()
            .chain((0..carries).flat_map(|a| [1 + 2 * a, 2]));
        for k in order.chain([4]) {
            let items = if k == 4 { self.blocks } else { self.columns };
            Gpu::dispatch(encoder, &self.passes.pipelines[k], &group, items as u32);
        }
    }

    /// Whether the last step left a block owing half a particle or more.
    pub fn owes(&self, gpu: &Gpu) -> bool {
        gpu.read::<u32>(&self.flag, 1)[0] != 0
    }

    /// `layer`'s columns (the host's, after a step it took) to the device.
    pub fn upload(&self, gpu: &Gpu, layer: &Entrainment) {
        gpu.write(&self.left, &layer.left);
        gpu.write(&self.owed, &layer.owed);
    }

    /// The columns' layer left and what they owe, read back into `layer`.
    pub fn download(&self, gpu: &Gpu, layer: &mut Entrainment) {
        layer.left = gpu.read::<Real>(&self.left, self.columns);
        layer.owed = gpu.read::<Real>(&self.owed, self.columns);
    }
}
