//! A field case's hazard maps on the device (`shaders/hazard.wgsl`): the
//! maxima of depth, speed, energy density and pressure and the arrival
//! time of each cell of the map's grid, taken after every step on the
//! device (`hazard`'s definitions, cell by cell), so that the
//! soil need not come back every step; the maps come back for outputs,
//! checkpoints and the end. Each cell gathers its particles in the order
//! of the cell list, where the CPU adds them in its own order: the maps
//! agree to the round-off of their sums.

use super::rates::DeviceSoil;
use super::{Gpu, Passes, pass, source};
use crate::layout::shader_struct;
use talus_sim::hazard::{HazardMaps, Snapshot};
use talus_sim::scene::Map;
use talus_sim::simulation::Simulation;
use talus_solver::particles::ERODIBLE;
use talus_solver::space::Real;

shader_struct! {
    /// The map's constants as the shader reads them (`Hazard` of
    /// `shaders/hazard.wgsl`).
    pub(crate) struct Constants as Hazard {
        ncols: u32,
        nrows: u32,
        erodible: u32,
        pad: u32,
        x0: f64,
        y0: f64,
        cell: f64,
        area: f64,
        dx: f64,
        threshold: f64,
        time: f64,
    }
}

/// The maps on the device and their pass.
pub struct DeviceHazard {
    passes: Passes,
    constants: Constants,
    constants_buffer: wgpu::Buffer,
    /// max_depth, max_speed, max_energy, max_pressure, arrival, a map each.
    maps: wgpu::Buffer,
    x0: wgpu::Buffer,
    density: wgpu::Buffer,
    cells: usize,
}

impl DeviceHazard {
    /// The maps of `sim`'s site on the device, started from `maps` (those
    /// of t = 0, or of a checkpoint).
    pub fn new<const D: usize>(
        gpu: &Gpu,
        sim: &Simulation<D>,
        map: &Map,
        maps: &HazardMaps,
    ) -> Self {
        let grid = &map.ground;
        let constants = Constants {
            ncols: grid.ncols as u32,
            nrows: grid.nrows as u32,
            // A layer taken by the growth rate has no particles in place.
            erodible: match sim.entrainment {
                Some(_) => u32::MAX,
                None => ERODIBLE as u32,
            },
            x0: grid.x0,
            y0: grid.y0,
            cell: grid.cell,
            area: grid.cell * if D == 3 { grid.cell } else { 1.0 },
            dx: sim.case().resolution.dx,
            threshold: maps.threshold,
            ..Default::default()
        };
        let src = source::<D>(pass::HAZARD);
        Self {
            passes: gpu.passes(&src, &["hazard"], 12),
            constants,
            constants_buffer: gpu.buffer("hazard", &[constants]),
            maps: gpu.buffer("hazard maps", &flat(maps)),
            x0: gpu.buffer("x0", &super::rates::flat(&sim.soil.x0)),
            density: gpu.buffer("density", &sim.densities()),
            cells: grid.ncols * grid.nrows,
        }
    }

    /// Records into `encoder` the maps' update after a step from `time`:
    /// the soil `soil` at `x` and `v` (the step's end), the cell list of
    /// its half step (`grid`, `start`, `sorted`), the step's outcome.
    pub(super) fn record(
        &mut self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        time: Real,
        (soil, x, v): (&DeviceSoil, &wgpu::Buffer, &wgpu::Buffer),
        (grid, start, sorted): (&wgpu::Buffer, &wgpu::Buffer, &wgpu::Buffer),
        outcome: &wgpu::Buffer,
    ) {
        self.constants.time = time;
        gpu.write(&self.constants_buffer, &[self.constants]);
        let group = gpu.bind(
            &self.passes.group,
            &[
                &self.constants_buffer,
                grid,
                start,
                sorted,
                x,
                v,
                &soil.mass,
                &soil.material,
                &self.x0,
                &self.density,
                &self.maps,
                outcome,
            ],
        );
        Gpu::dispatch(
            encoder,
            &self.passes.pipelines[0],
            &group,
            self.cells as u32,
        );
    }

    /// The maps, read back into `maps` (their threshold kept).
    pub fn download(&self, gpu: &Gpu, maps: &mut HazardMaps) {
        let all: Vec<f64> = gpu.read(&self.maps, 5 * self.cells);
        let mut parts = all.chunks_exact(self.cells).map(<[f64]>::to_vec);
        maps.max_depth = parts.next().expect("five maps");
        maps.max_speed = parts.next().expect("five maps");
        maps.max_energy = parts.next().expect("five maps");
        maps.max_pressure = parts.next().expect("five maps");
        maps.arrival = parts.next().expect("five maps");
    }

    /// The update of the step just taken, by the host from `sim`'s soil
    /// (a step in which soil left the terrain, after which the device's
    /// buffers were made anew); the particles' rest positions uploaded
    /// again for the soil left.
    pub(super) fn host_update<const D: usize>(&mut self, gpu: &Gpu, sim: &Simulation<D>) {
        let site = sim.site.as_ref().expect("a field case");
        let mut maps = HazardMaps::new(&site.map.ground, self.constants.threshold);
        self.download(gpu, &mut maps);
        let dx = sim.case().resolution.dx;
        let now = Snapshot::of(&site.map.ground, &sim.soil, dx, &sim.densities(), |i| {
            sim.in_flow(i)
        });
        maps.update(&now, sim.time);
        gpu.write(&self.maps, &flat(&maps));
        self.rest_positions(gpu, sim);
    }

    /// The particles' rest positions uploaded again, for `sim`'s soil now.
    pub(super) fn rest_positions<const D: usize>(&mut self, gpu: &Gpu, sim: &Simulation<D>) {
        self.x0 = gpu.buffer("x0", &super::rates::flat(&sim.soil.x0));
    }
}

/// The five maps end to end.
fn flat(maps: &HazardMaps) -> Vec<f64> {
    [
        &maps.max_depth,
        &maps.max_speed,
        &maps.max_energy,
        &maps.max_pressure,
        &maps.arrival,
    ]
    .into_iter()
    .flatten()
    .copied()
    .collect()
}
