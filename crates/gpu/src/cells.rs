//! The cell list on the device: the counting sort of `neighbours::CellList`
//! (the same grid: cells of half the search radius over the case's box)
//! by column (the cells stacked along the vertical over one cell of the
//! plan), as ten passes, `shaders/cells.wgsl`: cell coordinates, their
//! bounds in the plan, the block of columns the particles occupy (as the
//! CPU buckets its cells), the count per column, a two-level scan, the
//! scatter, the particles of each column ordered by vertical cell and
//! index (so that the order does not depend on how the atomics fell, and
//! a cell's particles come in the CPU's order), and each particle's rank.
//! A query visits the columns around its own and, in each, the run of the
//! cells around its own (`rates.wgsl`, two bisections).
//!
//! The buffers per column take the plan of the box only: a field case's
//! box holds its relief (some hundred cells up) over the terrain's plan,
//! and per cell of the whole box they took more than a software device
//! binds (Mt St Helens at 2 m, Yigong) and more than a GPU's dispatch
//! reaches (Yigong at the paper's resolution, 5e8 cells). The block is
//! found on the device, and the passes over its columns are dispatched
//! indirectly, so a build needs nothing back from the host.

use super::{Gpu, Passes, WORKGROUP, pass, source};
use crate::layout::shader_struct;
use talus_solver::neighbours::REACH;
use talus_solver::space::{Real, Vector};

shader_struct! {
    /// The grid as the shaders read it (`Grid` of `shaders/common.wgsl`).
    pub(super) struct Grid as Grid {
        pub n: u32,
        pub cells: u32,
        pub dims: [u32; 3],
        pub first: [u32; 3],
        pub extent: [u32; 3],
        pub periodic: u32,
        pub origin: [f64; 3],
        pub inv_cell: [f64; 3],
        pub period: f64,
    }
}

/// The most columns the device's grid may have: the passes over a block
/// of columns are dispatched in workgroups of `WORKGROUP`, at most 65,535
/// of them (the least a device must allow).
const MAX_COLUMNS: usize = 65_535 * WORKGROUP as usize;

/// The passes of a build, in order.
const PASSES: [&str; 10] = [
    "coords",
    "bounds_of",
    "occupied_block",
    "count_cells",
    "scan_blocks",
    "scan_sums",
    "add_offsets",
    "scatter",
    "order_cells",
    "ranks",
];

/// The cell list's passes and buffers on the device.
pub struct DeviceCells<const D: usize> {
    passes: Passes,
    grid: Grid,
    pub(super) grid_buffer: wgpu::Buffer,
    pub(super) coord: wgpu::Buffer,
    key: wgpu::Buffer,
    count: wgpu::Buffer,
    pub(super) start: wgpu::Buffer,
    block_sum: wgpu::Buffer,
    pub(super) sorted: wgpu::Buffer,
    pub(super) rank: wgpu::Buffer,
    bounds: wgpu::Buffer,
    /// The workgroups of the passes over the block's cells, as the block
    /// pass writes them and as the indirect dispatches read them (a buffer
    /// may not be both in one dispatch).
    block_groups: wgpu::Buffer,
    indirect: wgpu::Buffer,
}

/// How a pass of the build is dispatched.
#[derive(Clone, Copy, PartialEq)]
enum Over {
    Particles,
    One,
    /// One invocation, which finds the block.
    FindBlock,
    Block,
}

/// The dispatch of each pass of `PASSES`.
const OVER: [Over; 10] = [
    Over::Particles,
    Over::Particles,
    Over::FindBlock,
    Over::Particles,
    Over::Block,
    Over::One,
    Over::Block,
    Over::Particles,
    Over::Block,
    Over::Particles,
];

impl<const D: usize> DeviceCells<D> {
    /// The device's cell list of `n` particles over `[lo, hi]` finding the
    /// particles within `radius` (`CellList::new`), periodic along x over
    /// `period` where given (`CellList::periodic_along_x`); an error where
    /// the box has more cells than the device's grid may.
    pub fn new(
        gpu: &Gpu,
        bounds: (Vector<D>, Vector<D>),
        search: (Real, Option<Real>),
        n: usize,
    ) -> Result<Self, String> {
        let mut grid = grid::<D>(bounds, search)?;
        grid.n = n as u32;
        let cells = grid.cells as usize;
        let src = source::<D>(pass::CELLS);
        Ok(Self {
            passes: gpu.passes(&src, &PASSES, 11),
            grid,
            grid_buffer: gpu.buffer("grid", &[grid]),
            coord: gpu.empty::<u32>("coord", n * D),
            key: gpu.empty::<u32>("key", n),
            count: gpu.empty::<u32>("count", cells),
            start: gpu.empty::<u32>("start", cells + 1),
            block_sum: gpu.empty::<u32>("block sums", cells.div_ceil(WORKGROUP as usize)),
            sorted: gpu.empty::<u32>("sorted", n),
            rank: gpu.empty::<u32>("rank", n),
            bounds: gpu.buffer("bounds", &[u32::MAX, u32::MAX, u32::MAX, 0, 0, 0]),
            block_groups: gpu.empty::<u32>("block's workgroups", 4),
            indirect: gpu.indirect("block's workgroups, indirect"),
        })
    }

    /// Records into `encoder` the passes that bucket the particles whose
    /// positions `x` holds (n D f64) by cell, into `sorted` and `rank`
    /// (`CellList::build`).
    pub fn record(&self, gpu: &Gpu, encoder: &mut wgpu::CommandEncoder, x: &wgpu::Buffer) {
        encoder.clear_buffer(&self.count, 0, None);
        let group = gpu.bind(
            &self.passes.group,
            &[
                &self.grid_buffer,
                x,
                &self.coord,
                &self.key,
                &self.count,
                &self.start,
                &self.block_sum,
                &self.sorted,
                &self.rank,
                &self.bounds,
                &self.block_groups,
            ],
        );
        for (pipeline, over) in self.passes.pipelines.iter().zip(OVER) {
            match over {
                Over::Particles => Gpu::dispatch(encoder, pipeline, &group, self.grid.n),
                Over::One | Over::FindBlock => Gpu::dispatch(encoder, pipeline, &group, 1),
                Over::Block => Gpu::dispatch_indirect(encoder, pipeline, &group, &self.indirect),
            }
            if over == Over::FindBlock {
                encoder.copy_buffer_to_buffer(&self.block_groups, 0, &self.indirect, 0, Some(12));
            }
        }
    }

    /// Buckets the particles of `x` by cell at once (`record` submitted).
    pub fn build(&self, gpu: &Gpu, x: &wgpu::Buffer) {
        let mut encoder = gpu.encoder();
        self.record(gpu, &mut encoder, x);
        gpu.submit(encoder);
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

/// The grid of a cell list over `[lo, hi]` finding the particles within
/// `radius`, periodic along x over `period` where given; an error where the
/// box's plan has more columns than the device's grid may.
pub(super) fn grid<const D: usize>(
    (lo, hi): (Vector<D>, Vector<D>),
    (radius, period): (Real, Option<Real>),
) -> Result<Grid, String> {
    let cell_size = radius / REACH as Real;
    let mut grid = Grid {
        dims: [1; 3],
        extent: [1; 3],
        ..Grid::default()
    };
    let mut cells = 1usize;
    for a in 0..D {
        grid.dims[a] = (((hi[a] - lo[a]) / cell_size).ceil() as u32).max(1);
        grid.extent[a] = grid.dims[a];
        grid.origin[a] = lo[a];
        grid.inv_cell[a] = 1.0 / cell_size;
    }
    if let Some(length) = period {
        let along = (length / cell_size).floor() as u32;
        grid.dims[0] = along;
        grid.extent[0] = along;
        grid.inv_cell[0] = along as Real / length;
        grid.periodic = 1;
        grid.period = along as Real / grid.inv_cell[0];
    }
    grid.extent[D - 1] = 1;
    for a in 0..D - 1 {
        cells = cells.saturating_mul(grid.dims[a] as usize);
    }
    if cells > MAX_COLUMNS {
        return Err(format!(
            "a plan of {cells} columns of cells (the device's cell list holds at most {MAX_COLUMNS})"
        ));
    }
    grid.cells = cells as u32;
    Ok(grid)
}
