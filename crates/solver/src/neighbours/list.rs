//! Verlet lists: every pair within the support plus a skin, found once and
//! kept over sub-steps and steps while no particle has moved half the skin
//! (Verlet 1967; Allen & Tildesley, Computer Simulation of Liquids, 5.3.1).
//!
//! A pair outside the list was at least `support + skin` apart when the
//! list was built; two particles that have each moved less than `skin/2`
//! are still farther apart than the support, so the list holds every pair
//! inside it, and a wall particle (which does not move) likewise. The list
//! is rebuilt when the largest displacement since its build reaches half
//! the skin, when the particles change (made, removed, reordered) and when
//! it is told to (`invalidate`).
//!
//! What it keeps, both in the order of its cell list (`order`, `rank`),
//! which stays that of the build until the next one:
//! - the soil pairs, each once: the forward neighbours of each particle in
//!   the order `CellList`'s forward half-blocks give them, so that the pass
//!   (`for_each_pair`) runs by strips as before, even strips then odd ones,
//!   and the sums are the same for any number of threads;
//! - each soil particle's wall candidates, in the order the wall cell list
//!   gives them.
//!
//! Each entry is an index with, in its top two bits, the image along a
//! periodic x that gives the pair's nearest separation (a particle that
//! wraps across the seam moves by the period, which rebuilds the list).
//!
//! Finding the pairs took more of a field step than their physics (40 % in
//! `Strips::run` against 31 % in the wall pass, `perf`, the Frank Slide at
//! dx 20 m): the cell blocks hold 3.7 times the pairs inside the support in
//! 3D, the list (1 + skin/support)^3 times, and two cell builds a step
//! become one every few steps.

use super::{CellList, REACH};
use crate::space::{Real, Vector};
use rayon::prelude::*;

/// The skin, a fraction of the support: the list holds `(1 + SKIN)^D` times
/// the pairs inside the support, and lasts while the fastest particle moves
/// `SKIN/2` of the support.
pub const SKIN: Real = 0.2;

/// The entry's index bits; the two top bits name the image.
const INDEX: u32 = (1 << 30) - 1;
/// The image of an entry: `x_a + shift` along x, `shift` one of
/// `[0, L, -L]` by the entry's top bits.
const PLUS: u32 = 1 << 30;
const MINUS: u32 = 2 << 30;

/// Lists of entries per particle, compressed rows.
#[derive(Default)]
struct Rows {
    start: Vec<usize>,
    entries: Vec<u32>,
}

impl Rows {
    #[inline(always)]
    fn of(&self, k: usize) -> &[u32] {
        &self.entries[self.start[k]..self.start[k + 1]]
    }

    /// The rows of consecutive parts, each its rows' lengths and entries.
    fn assemble(&mut self, parts: Vec<(Vec<u32>, Vec<u32>)>) {
        self.start.clear();
        self.entries.clear();
        self.start.push(0);
        for (counts, entries) in parts {
            for c in counts {
                let last = *self.start.last().expect("starts at 0");
                self.start.push(last + c as usize);
            }
            self.entries.extend_from_slice(&entries);
        }
    }
}

/// What a list must be rebuilt from to be the same list: the positions it
/// was built at (by particle index), for a checkpoint.
pub type Reference<const D: usize> = Vec<Vector<D>>;

/// The soil's neighbour lists (module doc).
pub struct NeighbourList<const D: usize> {
    /// The soil's cells at the reference positions, of the support plus the
    /// skin.
    cells: CellList<D>,
    support: Real,
    /// `support + skin`: what the lists hold.
    reach: Real,
    /// The shifts of the images `[0, L, -L]` (L = 0 off a periodic x).
    shifts: [Real; 3],
    /// The positions at the build, by particle index.
    reference: Vec<Vector<D>>,
    /// Whether the lists were built and nothing changed the particles since.
    valid: bool,
    soil: Rows,
    walls: Rows,
    /// Builds so far (for the benchmark's and tests' counts).
    pub builds: u64,
}

impl<const D: usize> NeighbourList<D> {
    /// Lists over `cells` (made with radius `support + skin`, as the wall
    /// cell list the builds read) of the pairs within `support`.
    pub fn new(cells: CellList<D>, support: Real, skin: Real) -> Self {
        let length = cells.period().unwrap_or(0.0);
        Self {
            cells,
            support,
            reach: support + skin,
            shifts: [0.0, length, -length],
            reference: Vec::new(),
            valid: false,
            soil: Rows::default(),
            walls: Rows::default(),
            builds: 0,
        }
    }

    /// The skin a grid of `reach` per cell block allows on a periodic x of
    /// `length` (at least 2.5 reaches, `CellList::periodic_along_x`), at
    /// most `SKIN` of the support.
    pub fn skin(support: Real, period: Option<Real>) -> Real {
        let most = SKIN * support;
        match period {
            Some(length) => {
                let widest = 0.999 * length * REACH as Real / (2 * REACH + 1) as Real;
                most.min(widest - support).max(0.0)
            }
            None => most,
        }
    }

    /// Forgets the lists: the next `update` builds them.
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Whether the lists hold every pair within the support of particles
    /// at `x`: built, for as many particles, none moved half the skin.
    pub fn holds(&self, x: &[Vector<D>]) -> bool {
        let limit = (0.5 * (self.reach - self.support)).powi(2);
        self.valid
            && x.len() == self.reference.len()
            && x.par_iter()
                .zip(&self.reference)
                .all(|(x, r)| (x - r).norm_squared() < limit)
    }

    /// Builds the lists at `x` unless they hold there (`holds`); the wall
    /// particles at `walls` are bucketed by `wall_cells`. Whether it built.
    pub fn update(
        &mut self,
        x: &[Vector<D>],
        walls: &[Vector<D>],
        wall_cells: &CellList<D>,
    ) -> bool {
        if self.holds(x) {
            return false;
        }
        self.build(x, walls, wall_cells);
        true
    }

    /// Builds the lists at the reference positions `reference` of a
    /// checkpoint, so that the run goes on with the lists it had.
    pub fn restore(
        &mut self,
        reference: &[Vector<D>],
        walls: &[Vector<D>],
        wall_cells: &CellList<D>,
    ) {
        self.build(reference, walls, wall_cells);
    }

    /// The positions the lists were built at, where they are valid.
    pub fn reference(&self) -> Option<&Reference<D>> {
        self.valid.then_some(&self.reference)
    }

    /// Builds the lists at `x` (the wall particles at `walls` bucketed by
    /// `wall_cells`).
    pub fn build(&mut self, x: &[Vector<D>], walls: &[Vector<D>], wall_cells: &CellList<D>) {
        self.cells.build(x);
        self.reference.clear();
        self.reference.extend_from_slice(x);
        self.valid = true;
        self.builds += 1;
        let cells = &self.cells;
        let sorted: Vec<Vector<D>> = cells.order().par_iter().map(|&i| x[i as usize]).collect();
        let r2 = self.reach * self.reach;
        let code = |shift: Real| match shift.partial_cmp(&0.0) {
            Some(std::cmp::Ordering::Greater) => PLUS,
            Some(std::cmp::Ordering::Less) => MINUS,
            _ => 0,
        };
        let soil = (0..cells.strips())
            .into_par_iter()
            .map(|s| {
                let from = cells.strip_start(s);
                let mut counts = vec![0u32; cells.strip_start(s + 1) - from];
                let mut entries = Vec::new();
                cells.for_each_forward_pair(s, |a, b, shift| {
                    let mut xa = sorted[a];
                    xa[0] += shift;
                    if (xa - sorted[b]).norm_squared() < r2 {
                        counts[a - from] += 1;
                        entries.push(b as u32 | code(shift));
                    }
                });
                (counts, entries)
            })
            .collect();
        self.soil.assemble(soil);
        const CHUNK: usize = 512;
        let walls = sorted
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut counts = Vec::with_capacity(chunk.len());
                let mut entries = Vec::new();
                for xi in chunk {
                    let before = entries.len();
                    wall_cells.for_each_image(xi, |j, xq| {
                        if (xq - walls[j]).norm_squared() < r2 {
                            entries.push(j as u32 | code(xq[0] - xi[0]));
                        }
                    });
                    counts.push((entries.len() - before) as u32);
                }
                (counts, entries)
            })
            .collect();
        self.walls.assemble(walls);
    }

    /// The soil after `Soil::permute` by `order()`: particle k is now the
    /// one at position k, so the order is the identity and the lists hold
    /// as they did.
    pub fn permuted(&mut self) {
        let cells = &mut self.cells;
        let reference: Vec<Vector<D>> = cells
            .sorted
            .iter()
            .map(|&i| self.reference[i as usize])
            .collect();
        self.reference = reference;
        for (k, (s, r)) in cells
            .sorted
            .iter_mut()
            .zip(cells.rank.iter_mut())
            .enumerate()
        {
            (*s, *r) = (k as u32, k as u32);
        }
    }

    /// The cell list of the build, its `order` and `rank` those of the lists.
    pub fn cells(&self) -> &CellList<D> {
        &self.cells
    }

    /// The particle indices by position in the lists (`CellList::order`).
    pub fn order(&self) -> &[u32] {
        self.cells.order()
    }

    /// The position of each particle in `order`.
    pub fn rank(&self) -> &[u32] {
        self.cells.rank()
    }

    /// Calls `f(j, x_ij, r^2)` for every wall particle j (at `walls[j]`)
    /// within the support of the soil particle at position `k`, now at `x`
    /// (`0 < r^2`), in the order of its list.
    #[inline(always)]
    pub fn for_each_wall(
        &self,
        k: usize,
        x: &Vector<D>,
        walls: &[Vector<D>],
        mut f: impl FnMut(usize, &Vector<D>, Real),
    ) {
        let s2 = self.support * self.support;
        for &e in self.walls.of(k) {
            let j = (e & INDEX) as usize;
            let mut xi = *x;
            xi[0] += self.shifts[(e >> 30) as usize];
            let xij = xi - walls[j];
            let r2 = xij.norm_squared();
            if r2 < s2 && r2 > 0.0 {
                f(j, &xij, r2);
            }
        }
    }

    /// Calls `f(x_ab, r^2, a, b, sum_a, sum_b)` once for every pair of
    /// soil particles closer than the support (and apart), `x_ab = x_a -
    /// x_b` its nearest image, with the sums of its two particles:
    /// `positions` and `sums` are in the lists' order. In parallel by
    /// strips of the cell list (`neighbours::pairs`), the same sums for any
    /// number of threads.
    pub fn for_each_pair<A: Send>(
        &self,
        positions: &[Vector<D>],
        sums: &mut [A],
        f: &(impl Fn(&Vector<D>, Real, usize, usize, &mut A, &mut A) + Sync),
    ) {
        let strips = self.cells.strips();
        for colour in 0..2.min(strips) {
            let count = (strips - colour).div_ceil(2);
            let offset = self.cells.strip_start(colour);
            let pass = Strips {
                list: self,
                positions,
                s2: self.support * self.support,
            };
            pass.run(colour, count, &mut sums[offset..], offset, f);
        }
    }

    /// The mean number of neighbours, soil and wall, within the support of
    /// a soil particle at `x` (the lists built at `x`).
    pub fn mean_neighbours(
        &mut self,
        x: &[Vector<D>],
        walls: &[Vector<D>],
        wall_cells: &CellList<D>,
    ) -> Real {
        self.build(x, walls, wall_cells);
        let sorted: Vec<Vector<D>> = self.order().iter().map(|&i| x[i as usize]).collect();
        let mut counts = vec![0usize; x.len()];
        self.for_each_pair(&sorted, &mut counts, &|_, _, _, _, a, b| {
            *a += 1;
            *b += 1;
        });
        for (k, count) in counts.iter_mut().enumerate() {
            self.for_each_wall(k, &sorted[k], walls, |_, _, _| *count += 1);
        }
        counts.iter().sum::<usize>() as Real / x.len().max(1) as Real
    }
}

/// One colour's strips of a pass (`NeighbourList::for_each_pair`).
struct Strips<'a, const D: usize> {
    list: &'a NeighbourList<D>,
    positions: &'a [Vector<D>],
    s2: Real,
}

impl<const D: usize> Strips<'_, D> {
    /// Runs the `count` strips from `s` of one colour (every other strip),
    /// `sums` holding the positions from `offset` on: splits them in two
    /// halves at a strip boundary and runs the halves side by side. The
    /// pairs of a strip write only to it and the next (`neighbours::pairs`).
    fn run<A: Send>(
        &self,
        s: usize,
        count: usize,
        sums: &mut [A],
        offset: usize,
        f: &(impl Fn(&Vector<D>, Real, usize, usize, &mut A, &mut A) + Sync),
    ) {
        let cells = &self.list.cells;
        if count > 1 {
            let middle = s + 2 * (count / 2);
            let split = cells.strip_start(middle);
            let (low, high) = sums.split_at_mut(split - offset);
            rayon::join(
                || self.run(s, count / 2, low, offset, f),
                || self.run(middle, count - count / 2, high, split, f),
            );
            return;
        }
        let (positions, shifts) = (self.positions, &self.list.shifts);
        for a in cells.strip_start(s)..cells.strip_start(s + 1) {
            let x = positions[a];
            for &e in self.list.soil.of(a) {
                let b = (e & INDEX) as usize;
                let mut xa = x;
                xa[0] += shifts[(e >> 30) as usize];
                let xab = xa - positions[b];
                let r2 = xab.norm_squared();
                if r2 < self.s2 && r2 > 0.0 {
                    let (sa, sb) = two(sums, a - offset, b - offset);
                    f(&xab, r2, a, b, sa, sb);
                }
            }
        }
    }
}

/// The elements `a` and `b != a` of `sums`, both mutable.
#[inline(always)]
fn two<A>(sums: &mut [A], a: usize, b: usize) -> (&mut A, &mut A) {
    if a < b {
        let (low, high) = sums.split_at_mut(b);
        (&mut low[a], &mut high[0])
    } else {
        let (low, high) = sums.split_at_mut(a);
        (&mut high[0], &mut low[b])
    }
}
