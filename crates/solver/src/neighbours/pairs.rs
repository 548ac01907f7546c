//! Each pair of neighbours once: the forward half-blocks of cells that the
//! symmetric pass of the pair sums is built from (`super::list`).
//!
//! A pair's kernel gradient, dissipation and artificial stress are the same
//! for both particles (up to sign), so a pass that visits each pair once and
//! adds to both sides does half the pair work of a gather over every
//! particle's neighbours. Each cell meets the forward half of its block of
//! cells: the cell itself (pairs `a < b`), the rest of its row along x, and
//! the rows above it in odometer order (axis `D - 1` slowest).
//!
//! Writing to both sides from several threads must neither race nor depend
//! on the thread count. The cells are cut into strips of REACH layers
//! along the last axis, whose particles are contiguous in the list's order:
//! the pairs of a strip write only to it and the next strip, so the even
//! strips run in parallel, then the odd ones. Every particle then receives
//! its contributions in an order fixed by the cell list alone (SPHinXsys and
//! GPU codes use the same colouring of cell blocks), and the sums are the
//! same for any number of threads.

use super::{CellList, REACH};
use crate::space::Real;

/// The most runs of cells in a forward half-block: the cell's own row and
/// `((2 REACH + 1)^2 - 1)/2` rows above it in 3D, each in two runs where
/// it wraps on a periodic x; and the cell itself.
const MAX_RUNS: usize = 1 + 2 * (1 + ((2 * REACH + 1) * (2 * REACH + 1) - 1) / 2);

/// A run of positions in the list's order, `from..to`, with the shift along
/// x that gives the nearest image of the pairs it makes.
type Run = (usize, usize, Real);

impl<const D: usize> CellList<D> {
    /// Strips of REACH layers of cells along the last axis.
    pub(super) fn strips(&self) -> usize {
        self.extent[D - 1].div_ceil(REACH)
    }

    /// The position in `order` of the first particle of strip `s` (the
    /// number of particles for `s` past the last strip).
    pub(super) fn strip_start(&self, s: usize) -> usize {
        let layer: usize = self.extent[1..D - 1].iter().product();
        let row = (s * REACH).min(self.extent[D - 1]) * layer;
        self.cell_start[self.row_cell[row] as usize] as usize
    }

    /// The runs of the forward half-block of `cell`, at block coordinates
    /// `k` (itself first), into `runs`; returns how many.
    fn forward_runs(&self, cell: usize, k: &[usize; D], runs: &mut [Run; MAX_RUNS]) -> usize {
        runs[0] = (
            self.cell_start[cell] as usize,
            self.cell_start[cell + 1] as usize,
            0.0,
        );
        let mut count = 1;
        let side = 2 * REACH + 1;
        let rows = side.pow(D as u32 - 1);
        // The row's own cells beyond k, then the rows above it: the row
        // offsets (axes 1.., odometer order) past the middle one.
        for row in rows / 2..rows {
            let mut r = *k;
            let mut rest = row;
            let mut inside = true;
            for a in 1..D {
                let o = k[a] + rest % side;
                rest /= side;
                inside &= o >= REACH && o - REACH < self.extent[a];
                r[a] = o.wrapping_sub(REACH);
            }
            if !inside {
                continue;
            }
            let from = if row == rows / 2 { REACH + 1 } else { 0 };
            count = self.row_runs(self.row(&r), k[0], from, runs, count);
        }
        count
    }

    /// Adds to `runs` (holding `count`) the cells of the row of block
    /// coordinates `r` (axis 0 aside) from `x + from - REACH` to `x + REACH`
    /// along x, as one run or, wrapping on a periodic x, two; returns the
    /// count. Along x the cells are counted from `-REACH` here, so that
    /// those left of the block stay unsigned.
    fn row_runs(
        &self,
        row: usize,
        x: usize,
        from: usize,
        runs: &mut [Run; MAX_RUNS],
        mut count: usize,
    ) -> usize {
        let n = self.extent[0];
        let (lo, hi) = (x + from, x + 2 * REACH);
        let mut push = |lo: usize, hi: usize, shift: Real| {
            if lo <= hi {
                let (start, end) = self.span(row, lo, hi);
                if start < end {
                    runs[count] = (start, end, shift);
                    count += 1;
                }
            }
        };
        if !self.periodic_x {
            push(lo.max(REACH) - REACH, hi.min(n - 1 + REACH) - REACH, 0.0);
            return count;
        }
        let length = self.dims[0] as Real / self.inv_cell[0];
        if lo < REACH {
            push(n + lo - REACH, n - 1, length);
        }
        push(lo.max(REACH) - REACH, hi.min(n - 1 + REACH) - REACH, 0.0);
        if hi >= n + REACH {
            push(0, hi - REACH - n, -length);
        }
        count
    }

    /// Calls `f(a, b, shift)` for every pair of particles of strip `s` and
    /// their forward half-blocks, as positions in `order` (`b > a` but
    /// across a periodic seam within a row), with the shift along x of
    /// `x_a` that gives the pair's nearest image.
    #[inline(always)]
    pub(super) fn for_each_forward_pair(&self, s: usize, mut f: impl FnMut(usize, usize, Real)) {
        let layer: usize = self.extent[1..D - 1].iter().product();
        let layers = s * REACH..((s + 1) * REACH).min(self.extent[D - 1]);
        let mut runs = [(0, 0, 0.0); MAX_RUNS];
        for row in layers.start * layer..layers.end * layer {
            let mut k = self.row_coords(row);
            let begin = self.row_cell[row] as usize;
            for cell in begin..self.row_cell[row + 1] as usize {
                let (start, end) = (self.cell_start[cell], self.cell_start[cell + 1]);
                if start == end {
                    continue;
                }
                k[0] = self.row_first[row] as usize + (cell - begin);
                let count = self.forward_runs(cell, &k, &mut runs);
                for a in start as usize..end as usize {
                    for (r, &(from, to, shift)) in runs[..count].iter().enumerate() {
                        let from = if r == 0 { a + 1 } else { from };
                        for b in from..to {
                            f(a, b, shift);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::NeighbourList;
    use crate::neighbours::tests::random;
    use crate::space::Vector;
    use std::sync::Mutex;

    /// Every pair within the radius from the lists' `for_each_pair` (built
    /// over `cl`, with a skin), as particle indices `(i, j)`, `i < j`, with
    /// `x_i - x_j`; asserts that each particle's sum counted its pairs.
    fn pairs<const D: usize>(
        cl: CellList<D>,
        pts: &[Vector<D>],
        radius: Real,
        skin: Real,
    ) -> Vec<(usize, usize, Vector<D>)> {
        let mut list = NeighbourList::new(cl, radius, skin);
        let mut walls = CellList::new(
            Vector::<D>::zeros(),
            Vector::<D>::repeat(1.0),
            radius + skin,
        );
        walls.build(&[]);
        assert!(list.update(pts, &[], &walls));
        let cl = list.cells();
        let order = cl.order();
        let sorted: Vec<Vector<D>> = order.iter().map(|&i| pts[i as usize]).collect();
        let mut sums = vec![0usize; pts.len()];
        let found = Mutex::new(Vec::new());
        list.for_each_pair(&sorted, &mut sums, &|xab, r2, a, b, sa, sb| {
            *sa += 1;
            *sb += 1;
            assert_eq!(xab.norm_squared(), r2);
            let (i, j) = (order[a] as usize, order[b] as usize);
            let pair = if i < j { (i, j, *xab) } else { (j, i, -xab) };
            found.lock().unwrap().push(pair);
        });
        let mut found = found.into_inner().unwrap();
        found.sort_by_key(|p| (p.0, p.1));
        for i in 0..pts.len() {
            let n = found.iter().filter(|p| p.0 == i || p.1 == i).count();
            assert_eq!(sums[cl.rank()[i] as usize], n, "particle {i}'s sum");
        }
        found
    }

    /// The pairs within the radius by brute force, with the separation
    /// `image(x_i - x_j)`.
    fn brute<const D: usize>(
        pts: &[Vector<D>],
        radius: Real,
        image: impl Fn(Vector<D>) -> Vector<D>,
    ) -> Vec<(usize, usize, Vector<D>)> {
        let mut all = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let x = image(pts[i] - pts[j]);
                if x.norm() < radius {
                    all.push((i, j, x));
                }
            }
        }
        all
    }

    fn assert_same<const D: usize>(
        found: &[(usize, usize, Vector<D>)],
        expected: &[(usize, usize, Vector<D>)],
    ) {
        assert_eq!(found.len(), expected.len());
        for (f, e) in found.iter().zip(expected) {
            assert_eq!((f.0, f.1), (e.0, e.1));
            assert!((f.2 - e.2).norm() < 1e-12, "pair {}, {}", e.0, e.1);
        }
    }

    #[test]
    fn each_pair_comes_once_in_3d() {
        let mut rnd = random(11);
        let pts: Vec<Vector<3>> = (0..1500)
            .map(|_| Vector::<3>::new(rnd(), rnd() * 0.5, 0.1 + rnd() * 0.4))
            .collect();
        let (radius, skin) = (0.08, 0.016);
        let hi = Vector::<3>::new(1.0, 0.5, 1.0);
        let cl = CellList::new(Vector::<3>::zeros(), hi, radius + skin);
        let expected = brute(&pts, radius, |x| x);
        assert!(expected.len() > 1000);
        assert_same(&pairs(cl, &pts, radius, skin), &expected);
    }

    #[test]
    fn each_pair_comes_once_across_a_periodic_seam() {
        let mut rnd = random(5);
        let length = 0.5;
        let pts: Vec<Vector<2>> = (0..1200)
            .map(|_| Vector::<2>::new(rnd() * length, rnd() * 0.6))
            .collect();
        let radius = 0.1;
        let skin = NeighbourList::<2>::skin(radius, Some(length));
        assert!(skin > 0.0 && skin < radius);
        let hi = Vector::<2>::new(length, 0.6);
        let cl = CellList::new(Vector::<2>::zeros(), hi, radius + skin)
            .periodic_along_x(length, radius + skin);
        let nearest =
            |d: Vector<2>| Vector::<2>::new(d[0] - length * (d[0] / length).round(), d[1]);
        let expected = brute(&pts, radius, nearest);
        assert!(
            expected
                .iter()
                .any(|&(i, j, _)| (pts[i] - pts[j])[0].abs() > radius)
        );
        assert_same(&pairs(cl, &pts, radius, skin), &expected);
    }

    /// Built at one layout, the lists hold every pair and wall neighbour of
    /// the particles moved by up to just under half the skin (the pairs
    /// that came into the support among them), and are rebuilt once one
    /// particle has moved half the skin.
    #[test]
    fn the_lists_hold_while_no_particle_has_moved_half_the_skin() {
        let mut rnd = random(23);
        let pts: Vec<Vector<3>> = (0..1200)
            .map(|_| Vector::<3>::new(rnd(), rnd() * 0.5, 0.2 + rnd() * 0.3))
            .collect();
        let walls: Vec<Vector<3>> = (0..40 * 20)
            .map(|k| Vector::<3>::new(0.025 * (k % 40) as Real, 0.025 * (k / 40) as Real, 0.19))
            .collect();
        let (radius, skin) = (0.08, 0.02);
        let hi = Vector::<3>::new(1.0, 0.5, 1.0);
        let mut wall_cells = CellList::new(Vector::<3>::zeros(), hi, radius + skin);
        wall_cells.build(&walls);
        let mut list = NeighbourList::new(
            CellList::new(Vector::<3>::zeros(), hi, radius + skin),
            radius,
            skin,
        );
        assert!(list.update(&pts, &walls, &wall_cells));
        let moved: Vec<Vector<3>> = pts
            .iter()
            .map(|x| {
                let d = Vector::<3>::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
                x + d.normalize() * (0.4999 * skin * rnd().sqrt())
            })
            .collect();
        assert!(!list.update(&moved, &walls, &wall_cells), "still holds");
        let order = list.order().to_vec();
        let sorted: Vec<Vector<3>> = order.iter().map(|&i| moved[i as usize]).collect();
        let found = Mutex::new(Vec::new());
        let mut sums = vec![(); pts.len()];
        list.for_each_pair(&sorted, &mut sums, &|_, _, a, b, _, _| {
            let (i, j) = (order[a] as usize, order[b] as usize);
            found.lock().unwrap().push((i.min(j), i.max(j)));
        });
        let mut found = found.into_inner().unwrap();
        found.sort();
        let expected: Vec<(usize, usize)> = brute(&moved, radius, |x| x)
            .iter()
            .map(|p| (p.0, p.1))
            .collect();
        let before = brute(&pts, radius, |x| x).len();
        assert!(expected.len() != before, "the moves changed the pairs");
        assert_eq!(found, expected);
        for (k, x) in sorted.iter().enumerate() {
            let mut seen = Vec::new();
            list.for_each_wall(k, x, &walls, |j, _, _| seen.push(j));
            seen.sort();
            let brute: Vec<usize> = (0..walls.len())
                .filter(|&j| (x - walls[j]).norm() < radius)
                .collect();
            assert_eq!(seen, brute, "particle at {x:?}");
        }
        let mut pushed = moved.clone();
        pushed[7] = pts[7] + Vector::<3>::new(0.5001 * skin, 0.0, 0.0);
        assert!(list.update(&pushed, &walls, &wall_cells), "rebuilt");
        assert_eq!(list.builds, 2);
    }
}
