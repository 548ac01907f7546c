//! The cell list on the device: the counting sort of `neighbours::CellList`
//! (the same grid: cells of half the search radius over the case's box,
//! only the block the particles occupy bucketed) as six passes,
//! `shaders/cells.wgsl`: cell coordinates and the occupied block, the
//! count per cell, a two-level scan, the scatter, and the particles of each
//! cell ordered by index, so that the order is the CPU's exactly and does
//! not depend on how the atomics fell. The block's bounds are the one
//! read-back (six numbers) of a build: the host sizes the cell buffers
//! from them.

use super::{Gpu, Passes, WORKGROUP, source};
use crate::neighbours::REACH;
use crate::space::{Real, Vector};

/// The grid as the shaders read it (`Grid` of `shaders/common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Grid {
    pub n: u32,
    pub cells: u32,
    pub dims: [u32; 3],
    pub first: [u32; 3],
    pub extent: [u32; 3],
    pub pad: u32,
    pub origin: [f64; 3],
    pub inv_cell: [f64; 3],
}

/// The passes of a build, in order.
const PASSES: [&str; 8] = [
    "coords",
    "count_cells",
    "scan_blocks",
    "scan_sums",
    "add_offsets",
    "scatter",
    "order_cells",
    "ranks",
];

/// The cell list's passes and buffers on the device, grown as needed.
pub struct DeviceCells<const D: usize> {
    passes: Passes,
    pub(super) grid: Grid,
    pub(super) grid_buffer: wgpu::Buffer,
    pub(super) coord: wgpu::Buffer,
    bounds: wgpu::Buffer,
    key: wgpu::Buffer,
    count: wgpu::Buffer,
    pub(super) start: wgpu::Buffer,
    block_sum: wgpu::Buffer,
    pub(super) sorted: wgpu::Buffer,
    pub(super) rank: wgpu::Buffer,
    /// The particles and cells the buffers have room for.
    particles: usize,
    cells: usize,
}

impl<const D: usize> DeviceCells<D> {
    /// The device's cell list over `[lo, hi]` finding the particles within
    /// `radius` (`CellList::new`).
    pub fn new(gpu: &Gpu, lo: Vector<D>, hi: Vector<D>, radius: Real) -> Self {
        let cell_size = radius / REACH as Real;
        let mut grid = Grid::default();
        for a in 0..3 {
            grid.dims[a] = 1;
            grid.extent[a] = 1;
        }
        for a in 0..D {
            grid.dims[a] = (((hi[a] - lo[a]) / cell_size).ceil() as u32).max(1);
            grid.origin[a] = lo[a];
            grid.inv_cell[a] = 1.0 / cell_size;
        }
        let src = source::<D>(include_str!("shaders/cells.wgsl"));
        Self {
            passes: gpu.passes(&src, &PASSES, 10),
            grid,
            grid_buffer: gpu.buffer("grid", &[grid]),
            coord: gpu.empty::<u32>("coord", 0),
            bounds: gpu.empty::<u32>("bounds", 6),
            key: gpu.empty::<u32>("key", 0),
            count: gpu.empty::<u32>("count", 0),
            start: gpu.empty::<u32>("start", 1),
            block_sum: gpu.empty::<u32>("block sums", 0),
            sorted: gpu.empty::<u32>("sorted", 0),
            rank: gpu.empty::<u32>("rank", 0),
            particles: 0,
            cells: 0,
        }
    }

    /// Buckets the `n` particles whose positions `x` holds (n D f64) by
    /// cell, into `sorted` and `rank` (`CellList::build`).
    pub fn build(&mut self, gpu: &Gpu, x: &wgpu::Buffer, n: usize) {
        self.grid.n = n as u32;
        if n > self.particles {
            self.particles = n.next_power_of_two();
            let len = self.particles;
            self.coord = gpu.empty::<u32>("coord", len * D);
            self.key = gpu.empty::<u32>("key", len);
            self.sorted = gpu.empty::<u32>("sorted", len);
            self.rank = gpu.empty::<u32>("rank", len);
        }
        gpu.write(&self.grid_buffer, &[self.grid]);
        gpu.write(&self.bounds, &[u32::MAX, u32::MAX, u32::MAX, 0, 0, 0]);
        let mut encoder = gpu.encoder();
        let group = self.group(gpu, x);
        let pipelines = &self.passes.pipelines;
        Gpu::dispatch(&mut encoder, &pipelines[0], &group, n as u32);
        gpu.submit(encoder);
        let bounds: Vec<u32> = gpu.read(&self.bounds, 6);
        let mut cells = 1usize;
        for a in 0..D {
            let (lo, hi) = if n == 0 {
                (0, 0)
            } else {
                (bounds[a], bounds[3 + a])
            };
            self.grid.first[a] = lo;
            self.grid.extent[a] = hi - lo + 1;
            cells *= self.grid.extent[a] as usize;
        }
        self.grid.cells = cells as u32;
        if cells > self.cells {
            self.cells = cells.next_power_of_two();
            self.count = gpu.empty::<u32>("count", self.cells);
            self.start = gpu.empty::<u32>("start", self.cells + 1);
            self.block_sum =
                gpu.empty::<u32>("block sums", self.cells.div_ceil(WORKGROUP as usize));
        }
        gpu.write(&self.grid_buffer, &[self.grid]);
        let mut encoder = gpu.encoder();
        encoder.clear_buffer(&self.count, 0, None);
        let group = self.group(gpu, x);
        let (n, cells) = (n as u32, cells as u32);
        let items = [n, cells, 1, cells, n, cells, n];
        for (pipeline, items) in self.passes.pipelines[1..].iter().zip(items) {
            Gpu::dispatch(&mut encoder, pipeline, &group, items);
        }
        gpu.submit(encoder);
    }

    /// The bind group of the passes over the current buffers.
    fn group(&self, gpu: &Gpu, x: &wgpu::Buffer) -> wgpu::BindGroup {
        gpu.bind(
            &self.passes.group,
            &[
                &self.grid_buffer,
                x,
                &self.coord,
                &self.bounds,
                &self.key,
                &self.count,
                &self.start,
                &self.block_sum,
                &self.sorted,
                &self.rank,
            ],
        )
    }

    /// The particle indices of the last build, cell by cell
    /// (`CellList::order`), read back.
    pub fn order(&self, gpu: &Gpu) -> Vec<u32> {
        gpu.read(&self.sorted, self.grid.n as usize)
    }

    /// The position of each particle in `order` (`CellList::rank`), read back.
    pub fn rank(&self, gpu: &Gpu) -> Vec<u32> {
        gpu.read(&self.rank, self.grid.n as usize)
    }
}
