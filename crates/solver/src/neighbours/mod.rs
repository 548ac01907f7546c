//! Neighbour search: a cell-linked list over a uniform grid.
//!
//! The grid covers a fixed box (the case's domain plus a margin) with cells
//! of half the search radius, so all neighbours of a particle lie in the
//! `5^D` block of cells around its own: that block holds 40 % fewer
//! candidates than the `3^D` block of cells of the full radius (in 3D,
//! 216 against 373 cell volumes of dx^3 at h = 1.2 dx); testing candidates
//! is about 40 % of the pair loop's time in 3D, and the finer cells measured
//! 13-17 % faster overall (`talus bench --quick`, back to back). Particles are bucketed by a counting sort
//! (two passes, no allocation once the buffers have grown) over the block of
//! cells they occupy, each row of the block holding only the cells between
//! its first and last particle along axis 0 (a sheet of flow or terrain
//! holds cells along it, not the block around it). A particle outside the
//! box is clamped into an edge cell: the pairs it then meets are farther than
//! the support and the kernel is zero there, so the sums stay exact; leaving
//! the domain is detected and reported by the simulation.
//!
//! Along x the grid may be periodic (`periodic_along_x`): the cells then
//! divide the box's length exactly, each at least half the radius wide, and
//! the first and last columns of cells are neighbours; `for_each_image` gives
//! each candidate with the shift of its nearest image.
//!
//! Two ways to visit neighbours: `for_each_image` gives one particle's,
//! for gathers; the step's pair sums go through `NeighbourList` (`list`),
//! the Verlet lists built over this grid's forward half-blocks (`pairs`),
//! which give each pair of soil particles once, in parallel, for sums added
//! to both sides, and each soil particle's wall neighbours.

use crate::space::{Real, Vector};

mod list;
mod pairs;

pub use list::{NeighbourList, Reference};

/// Cells per search radius: the block searched reaches this many cells to
/// each side.
pub const REACH: usize = 2;

pub struct CellList<const D: usize> {
    origin: Vector<D>,
    /// Inverse cell size per axis.
    inv_cell: Vector<D>,
    /// Whether axis 0 wraps around.
    periodic_x: bool,
    /// Whether the cells keep the box's axes (`in_box_axes`).
    box_axes: bool,
    /// The axis of the box each axis of the cells is (`build`): the last,
    /// whose layers make the strips of the pair pass (`pairs`), the longest
    /// the particles occupy, the others in the box's order; the box's own
    /// order along a periodic x. `dims`, `origin` and `inv_cell` are by
    /// the box's axes, every other per-axis array by the cells'.
    axes: [usize; D],
    /// Cells of the whole box along each axis.
    dims: [usize; D],
    /// The occupied block of the last build: first cell and extent per axis.
    /// Only it is bucketed, so a build costs what the particles occupy, not
    /// what the box spans (a small flow over a large terrain).
    first: [usize; D],
    extent: [usize; D],
    /// The block's rows, one per cell of axes 1.. (axis `D - 1` slowest),
    /// each holding cells only along the run of axis 0 its particles span:
    /// row `r` has the cells `row_cell[r]..row_cell[r + 1]`, from block
    /// coordinate `row_first[r]` along axis 0. A flow or a terrain is a
    /// sheet, and the dense block around it grew as the cube of its extent
    /// over the cell (Mt St Helens at dx 2 m, 80 s: 2.31 M cells, 9.2 MB,
    /// for the terrain's 50 k particles); by rows it grows as the sheet's
    /// area.
    row_first: Vec<u32>,
    row_cell: Vec<u32>,
    /// `cell_start[c]..cell_start[c + 1]` indexes `sorted` for cell c of the rows.
    cell_start: Vec<u32>,
    /// Particle indices ordered by cell (stable: by index within a cell).
    sorted: Vec<u32>,
    /// The position of each particle in `sorted`.
    rank: Vec<u32>,
}

impl<const D: usize> CellList<D> {
    /// A grid over `[lo, hi]` that finds the particles within `radius`.
    pub fn new(lo: Vector<D>, hi: Vector<D>, radius: Real) -> Self {
        let cell_size = radius / REACH as Real;
        let mut dims = [1usize; D];
        for (a, d) in dims.iter_mut().enumerate() {
            *d = (((hi[a] - lo[a]) / cell_size).ceil() as usize).max(1);
        }
        Self {
            origin: lo,
            inv_cell: Vector::<D>::repeat(1.0 / cell_size),
            periodic_x: false,
            box_axes: false,
            axes: std::array::from_fn(|a| a),
            dims,
            first: [0; D],
            extent: [0; D],
            row_first: vec![0],
            row_cell: vec![0, 0],
            cell_start: vec![0],
            sorted: Vec::new(),
            rank: Vec::new(),
        }
    }

    /// The grid made periodic along x over its box's length, which must be
    /// at least 2.5 times the radius it was made with.
    pub fn periodic_along_x(mut self, length: Real, radius: Real) -> Self {
        let n = (length / (radius / REACH as Real)).floor() as usize;
        assert!(
            n > 2 * REACH,
            "a periodic length of at least 2.5 search radii"
        );
        self.dims[0] = n;
        self.inv_cell[0] = n as Real / length;
        self.periodic_x = true;
        self
    }

    /// The grid with its cells in the box's axes whatever the particles
    /// occupy (`build` otherwise puts the occupied block's longest axis
    /// last): the order `for_each_image` visits candidates in then depends
    /// on where they are, not on which others there are.
    pub fn in_box_axes(mut self) -> Self {
        self.box_axes = true;
        self
    }

    /// Cell coordinates in the whole box (clamped to it), by the cells' axes.
    #[inline]
    pub fn coords(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0usize; D];
        for (c, &b) in c.iter_mut().zip(&self.axes) {
            // Truncation is the floor for the non-negative values kept here.
            let f = ((x[b] - self.origin[b]) * self.inv_cell[b]).max(0.0);
            *c = (f as usize).min(self.dims[b] - 1);
        }
        c
    }

    /// The row of a cell of the occupied block, from its coordinates
    /// within the block (axis 0 aside).
    #[inline]
    fn row(&self, k: &[usize; D]) -> usize {
        let mut row = 0;
        for a in (1..D).rev() {
            row = row * self.extent[a] + k[a];
        }
        row
    }

    /// Block coordinates of row `row` (axis 0 left at zero).
    #[inline]
    fn row_coords(&self, row: usize) -> [usize; D] {
        let mut k = [0usize; D];
        let mut rest = row;
        for (k, extent) in k.iter_mut().zip(&self.extent).skip(1) {
            *k = rest % extent;
            rest /= extent;
        }
        k
    }

    /// The positions in `order` of the particles in the cells `from..=to`
    /// along axis 0 (block coordinates) of row `row`, clipped to the cells
    /// the row holds.
    #[inline(always)]
    fn span(&self, row: usize, from: usize, to: usize) -> (usize, usize) {
        let first = self.row_first[row] as usize;
        let (begin, end) = (self.row_cell[row] as usize, self.row_cell[row + 1] as usize);
        let lo = begin + from.saturating_sub(first);
        let hi = (begin + (to + 1).saturating_sub(first)).min(end);
        if lo >= hi {
            return (0, 0);
        }
        (self.cell_start[lo] as usize, self.cell_start[hi] as usize)
    }

    /// How many cells the rows of the last build hold.
    pub fn cells_held(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// Buckets `positions` by cell (counting sort over the rows' cells),
    /// the strips' axis the block's longest (`axes`): a flow spread over a
    /// plain lies in two or three strips along the vertical, and the pair
    /// pass's two colours then ran on one thread each (the Frank Slide's
    /// deposit at dx 20 m: 2,168 and 1,859 of its 4,510 particles in two
    /// strips).
    pub fn build(&mut self, positions: &[Vector<D>]) {
        self.axes = std::array::from_fn(|a| a);
        let n = positions.len();
        let mut lo = [usize::MAX; D];
        let mut hi = [0usize; D];
        for x in positions {
            let c = self.coords(x);
            for a in 0..D {
                lo[a] = lo[a].min(c[a]);
                hi[a] = hi[a].max(c[a]);
            }
        }
        if n == 0 {
            lo = [0; D];
        }
        if !self.periodic_x && !self.box_axes && n > 0 {
            // On a tie the last axis: the box's own order.
            let longest = (0..D).max_by_key(|&a| hi[a] - lo[a]).expect("D > 0");
            let mut axes = (0..D).filter(|&a| a != longest).chain([longest]);
            self.axes = std::array::from_fn(|_| axes.next().expect("D axes"));
            (lo, hi) = (self.axes.map(|b| lo[b]), self.axes.map(|b| hi[b]));
        }
        if self.periodic_x {
            (lo[0], hi[0]) = (0, self.dims[0] - 1);
        }
        self.first = lo;
        for a in 0..D {
            self.extent[a] = hi[a].max(lo[a]) - lo[a] + 1;
        }
        self.build_rows(positions);
        let cells = *self.row_cell.last().expect("rows + 1 entries") as usize;
        self.sorted.resize(n, 0);
        self.rank.resize(n, 0);
        zeroed(&mut self.cell_start, cells + 1);
        // `rank` holds each particle's cell until the fill below.
        for (i, x) in positions.iter().enumerate() {
            let c = self.cell(&self.coords(x)) as u32;
            self.rank[i] = c;
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 1..self.cell_start.len() {
            self.cell_start[c] += self.cell_start[c - 1];
        }
        // Fill with a moving cursor per cell; `cell_start` is restored after.
        for i in 0..n {
            let c = self.rank[i] as usize;
            self.sorted[self.cell_start[c] as usize] = i as u32;
            self.rank[i] = self.cell_start[c];
            self.cell_start[c] += 1;
        }
        for c in (1..self.cell_start.len()).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }

    /// The rows of the block (`row_first`, `row_cell`): each row's cells
    /// from the first to the last along axis 0 that a particle occupies.
    fn build_rows(&mut self, positions: &[Vector<D>]) {
        let rows: usize = self.extent[1..].iter().product();
        zeroed(&mut self.row_first, rows);
        self.row_first.fill(u32::MAX);
        // `row_cell[r + 1]` holds the end of row r's run until the sum below.
        zeroed(&mut self.row_cell, rows + 1);
        for x in positions {
            let k = self.block(&self.coords(x));
            let r = self.row(&k);
            self.row_first[r] = self.row_first[r].min(k[0] as u32);
            self.row_cell[r + 1] = self.row_cell[r + 1].max(k[0] as u32 + 1);
        }
        for r in 0..rows {
            let held = match self.row_first[r] {
                u32::MAX => {
                    self.row_first[r] = 0;
                    0
                }
                first => self.row_cell[r + 1] - first,
            };
            self.row_cell[r + 1] = self.row_cell[r] + held;
        }
    }

    /// Coordinates within the occupied block, from coordinates in the whole box.
    #[inline]
    fn block(&self, c: &[usize; D]) -> [usize; D] {
        std::array::from_fn(|a| c[a] - self.first[a])
    }

    /// The index of the cell of whole-box coordinates `c`, occupied at the
    /// last build.
    #[inline]
    fn cell(&self, c: &[usize; D]) -> usize {
        let k = self.block(c);
        let r = self.row(&k);
        (self.row_cell[r] + k[0] as u32 - self.row_first[r]) as usize
    }

    /// The period along x, where the grid wraps.
    pub fn period(&self) -> Option<Real> {
        self.periodic_x
            .then(|| self.dims[0] as Real / self.inv_cell[0])
    }

    /// The particle indices of the last build, cell by cell (by index within
    /// a cell): the order that puts neighbours close in memory.
    pub fn order(&self) -> &[u32] {
        &self.sorted
    }

    /// The position of each particle in `order`.
    pub fn rank(&self) -> &[u32] {
        &self.rank
    }

    /// Calls `f(j)` for every particle in the cells around `x` (a superset of
    /// those within the radius), in a fixed order: the `(2 REACH + 1)^D` block
    /// in odometer order, axis 0 innermost, by index within a cell.
    #[inline(always)]
    pub fn for_each_candidate(&self, x: &Vector<D>, mut f: impl FnMut(usize)) {
        self.for_each_image(x, |j, _| f(j));
    }

    /// As `for_each_candidate`, with `x` moved to where `x - x_j` is the
    /// nearest image of the separation on a periodic x (`x` itself off the
    /// seam, `x -+ L e_x` across it; a block that wraps is visited as its two
    /// runs of cells).
    #[inline(always)]
    pub fn for_each_image(&self, x: &Vector<D>, mut f: impl FnMut(usize, &Vector<D>)) {
        let c = self.coords(x);
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for a in 0..D {
            let end = self.first[a] + self.extent[a] - 1;
            lo[a] = c[a].saturating_sub(REACH).max(self.first[a]);
            hi[a] = (c[a] + REACH).min(end);
            if lo[a] > hi[a] {
                return; // the block misses every occupied cell
            }
        }
        // Runs of cells along x, each with the query's image: one run, and on
        // a periodic x a second where the block wraps past either end (an
        // empty one otherwise; the length holds more than 2 REACH cells, so
        // the block never wraps both ways).
        let n = self.dims[0];
        let length = n as Real / self.inv_cell[0];
        let mut shifted = *x;
        shifted[0] += length;
        let mut back = *x;
        back[0] -= length;
        let runs = if !self.periodic_x {
            [(lo[0], hi[0], x), (1, 0, x)]
        } else if c[0] < REACH {
            [(lo[0], hi[0], x), (n + c[0] - REACH, n - 1, &shifted)]
        } else if c[0] + REACH >= n {
            [(lo[0], hi[0], x), (0, c[0] + REACH - n, &back)]
        } else {
            [(lo[0], hi[0], x), (1, 0, x)]
        };
        // The block's rows along x (axes 1.. in odometer order), each row as
        // its runs; one call site of `f`, so that it inlines into the loop.
        // The odometer is written out here rather than taken from
        // `space::indices`: this is the pair loop's innermost block, and the
        // iterator measured 4 % more instructions in `Model::rates`
        // (callgrind, the Bui case at 5 mm on one thread).
        let mut k = lo;
        loop {
            let row = self.row(&self.block(&k));
            for &(from, to, query) in &runs {
                if from > to {
                    continue;
                }
                let first = self.first[0];
                let (start, end) = self.span(row, from - first, to - first);
                for &j in &self.sorted[start..end] {
                    f(j as usize, query);
                }
            }
            let mut a = 1;
            loop {
                if a >= D {
                    return;
                }
                if k[a] < hi[a] {
                    k[a] += 1;
                    break;
                }
                k[a] = lo[a];
                a += 1;
            }
        }
    }
}

/// `v` as `n` zeros, growing to twice that when it must grow (as `Vec` does): the
/// rows and their cells follow the flow's shape, and a count that drifts
/// up by a few would otherwise allocate at each new maximum (a step
/// allocates nothing once warm, tests/allocation.rs).
fn zeroed(v: &mut Vec<u32>, n: usize) {
    v.clear();
    if n > v.capacity() {
        v.reserve_exact(2 * n);
    }
    v.resize(n, 0);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A seeded uniform generator on [0, 1) (a 64-bit LCG) for test layouts.
    pub(crate) fn random(mut seed: u64) -> impl FnMut() -> Real {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            (seed >> 11) as Real / (1u64 << 53) as Real
        }
    }

    #[test]
    fn finds_exactly_the_brute_force_neighbours() {
        let mut rnd = random(7);
        let pts: Vec<Vector<3>> = (0..2000)
            .map(|_| Vector::<3>::new(rnd(), rnd() * 0.5, rnd() * 0.3))
            .collect();
        let radius = 0.07;
        let mut cl = CellList::new(
            Vector::<3>::zeros(),
            Vector::<3>::new(1.0, 0.5, 0.3),
            radius,
        );
        cl.build(&pts);
        assert_finds_the_brute_force_neighbours(&cl, &pts, radius, 37);
    }

    /// Every `step`-th particle of `pts` finds, among its candidates, the
    /// particles within `radius` that a search over all of them finds.
    fn assert_finds_the_brute_force_neighbours(
        cl: &CellList<3>,
        pts: &[Vector<3>],
        radius: Real,
        step: usize,
    ) {
        for (i, xi) in pts.iter().enumerate().step_by(step) {
            let mut found = Vec::new();
            cl.for_each_candidate(xi, |j| {
                if (xi - pts[j]).norm() < radius {
                    found.push(j)
                }
            });
            found.sort();
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&j| (xi - pts[j]).norm() < radius)
                .collect();
            assert_eq!(found, brute, "particle {i}");
        }
    }

    #[test]
    fn queries_away_from_the_occupied_block_find_nothing() {
        let pts = vec![Vector::<2>::new(0.05, 0.05), Vector::<2>::new(0.12, 0.05)];
        let mut cl = CellList::new(Vector::<2>::zeros(), Vector::<2>::new(10.0, 10.0), 0.1);
        cl.build(&pts);
        let mut seen = Vec::new();
        cl.for_each_candidate(&Vector::<2>::new(5.0, 5.0), |j| seen.push(j));
        assert!(seen.is_empty());
        cl.for_each_candidate(&Vector::<2>::new(0.2, 0.05), |j| seen.push(j));
        assert_eq!(seen, vec![1]);
        cl.build(&[]);
        cl.for_each_candidate(&Vector::<2>::new(0.05, 0.05), |j| seen.push(j));
        assert_eq!(seen, vec![1]);
    }

    /// A sheet lying across the box's diagonal, as a flow on a slope or a
    /// terrain does, holds cells along the sheet, not the block around it,
    /// and every neighbour is still found, in the box's axes and in the
    /// strips' (open and periodic grids).
    #[test]
    fn a_sheet_across_the_box_holds_the_cells_along_it() {
        let mut rnd = random(41);
        let pts: Vec<Vector<3>> = (0..4000)
            .map(|_| {
                let (u, v) = (rnd(), rnd());
                Vector::<3>::new(u, v, 0.9 * (1.0 - u) + 0.05 * rnd())
            })
            .collect();
        let radius = 0.05;
        let hi = Vector::<3>::repeat(1.0);
        for (box_axes, periodic) in [(false, false), (true, false), (false, true)] {
            let mut cl = CellList::new(Vector::<3>::zeros(), hi, radius);
            if box_axes {
                cl = cl.in_box_axes();
            }
            if periodic {
                cl = cl.periodic_along_x(1.0, radius);
            }
            cl.build(&pts);
            let block: usize = cl.extent.iter().product();
            assert!(block > 30_000, "{block} cells in the block");
            assert!(
                cl.cells_held() * 10 < block,
                "{} of {block} cells held, box axes {box_axes}, periodic {periodic}",
                cl.cells_held()
            );
            assert_finds_the_brute_force_neighbours(&cl, &pts, radius, 17);
        }
    }

    /// A layer spread wide and thin is cut into strips along its longest
    /// axis (the pair pass's parallelism), not along the vertical, and
    /// still finds every neighbour.
    #[test]
    fn a_flat_layer_is_cut_into_strips_along_its_longest_axis() {
        let mut rnd = random(31);
        let pts: Vec<Vector<3>> = (0..3000)
            .map(|_| Vector::<3>::new(rnd() * 0.5, rnd(), 0.5 + 0.04 * rnd()))
            .collect();
        let radius = 0.05;
        let hi = Vector::<3>::new(0.5, 1.0, 1.0);
        let mut cl = CellList::new(Vector::<3>::zeros(), hi, radius);
        cl.build(&pts);
        assert_eq!(cl.axes, [0, 2, 1], "strips along y, runs along x");
        assert_eq!(cl.strips(), 20, "1 m of cells of 0.025 m, two a strip");
        assert_finds_the_brute_force_neighbours(&cl, &pts, radius, 29);
    }

    #[test]
    fn particles_outside_the_box_are_clamped_not_lost() {
        let pts = vec![Vector::<2>::new(-5.0, 0.5), Vector::<2>::new(0.05, 0.5)];
        let mut cl = CellList::new(Vector::<2>::zeros(), Vector::<2>::new(1.0, 1.0), 0.1);
        cl.build(&pts);
        let mut seen = Vec::new();
        cl.for_each_candidate(&pts[1], |j| seen.push(j));
        assert_eq!(seen.len(), 2);
    }

    #[test]
    fn periodic_grid_finds_the_neighbours_across_the_seam() {
        let mut rnd = random(3);
        let length = 1.0;
        let pts: Vec<Vector<2>> = (0..1500)
            .map(|_| Vector::<2>::new(rnd() * length, rnd() * 0.3))
            .collect();
        let radius = 0.09;
        let mut cl = CellList::new(Vector::<2>::zeros(), Vector::<2>::new(length, 0.3), radius)
            .periodic_along_x(length, radius);
        cl.build(&pts);
        let nearest =
            |d: Vector<2>| Vector::<2>::new(d[0] - length * (d[0] / length).round(), d[1]);
        for (i, xi) in pts.iter().enumerate().step_by(13) {
            let mut found = Vec::new();
            cl.for_each_candidate(xi, |j| {
                if nearest(xi - pts[j]).norm() < radius {
                    found.push(j)
                }
            });
            found.sort();
            let brute: Vec<usize> = (0..pts.len())
                .filter(|&j| nearest(xi - pts[j]).norm() < radius)
                .collect();
            assert_eq!(found, brute, "particle {i} at {xi:?}");
        }
    }
}
