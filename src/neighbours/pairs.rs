//! Each pair of neighbours once: the symmetric pass of the pair sums.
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
use crate::space::{Real, Vector};

/// The most runs of cells in a forward half-block: the cell's own row and
/// `((2 REACH + 1)^2 - 1)/2` rows above it in 3D, each in two runs where
/// it wraps on a periodic x; and the cell itself.
const MAX_RUNS: usize = 1 + 2 * (1 + ((2 * REACH + 1) * (2 * REACH + 1) - 1) / 2);

/// A run of positions in the list's order, `from..to`, with the shift along
/// x that gives the nearest image of the pairs it makes.
type Run = (usize, usize, Real);

impl<const D: usize> CellList<D> {
    /// Strips of REACH layers of cells along the last axis.
    fn strips(&self) -> usize {
        self.extent[D - 1].div_ceil(REACH)
    }

    /// The position in `order` of the first particle of strip `s` (the
    /// number of particles for `s` past the last strip).
    fn strip_start(&self, s: usize) -> usize {
        let layer: usize = self.extent[..D - 1].iter().product();
        let cell = (s * REACH).min(self.extent[D - 1]) * layer;
        self.cell_start[cell] as usize
    }

    /// The runs of the forward half-block of the cell at block coordinates
    /// `k` (itself first), into `runs`; returns how many.
    fn forward_runs(&self, k: &[usize; D], runs: &mut [Run; MAX_RUNS]) -> usize {
        let cell = self.linear_in_block(k);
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
            count = self.row_runs(&r, k[0], from, runs, count);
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
        r: &[usize; D],
        x: usize,
        from: usize,
        runs: &mut [Run; MAX_RUNS],
        mut count: usize,
    ) -> usize {
        let n = self.extent[0];
        let (lo, hi) = (x + from, x + 2 * REACH);
        let mut push = |lo: usize, hi: usize, shift: Real| {
            if lo <= hi {
                let mut c = *r;
                c[0] = lo;
                let first = self.linear_in_block(&c);
                let last = first + (hi - lo);
                let (start, end) = (self.cell_start[first], self.cell_start[last + 1]);
                runs[count] = (start as usize, end as usize, shift);
                count += 1;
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
    fn for_each_forward_pair(&self, s: usize, mut f: impl FnMut(usize, usize, Real)) {
        let layer: usize = self.extent[..D - 1].iter().product();
        let layers = s * REACH..((s + 1) * REACH).min(self.extent[D - 1]);
        let mut runs = [(0, 0, 0.0); MAX_RUNS];
        for cell in layers.start * layer..layers.end * layer {
            let (start, end) = (self.cell_start[cell], self.cell_start[cell + 1]);
            if start == end {
                continue;
            }
            let count = self.forward_runs(&self.block_coords(cell), &mut runs);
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

    /// Calls `f(x_ab, r^2, sum_a, sum_b)` once for every pair of particles
    /// closer than `support` (and apart), `x_ab = x_a - x_b` its nearest
    /// image, with the sums of its two particles: `positions` and `sums` are
    /// in the list's `order`. In parallel by strips (module doc), the same
    /// sums for any number of threads.
    pub fn for_each_pair<A: Send>(
        &self,
        positions: &[Vector<D>],
        support: Real,
        sums: &mut [A],
        f: &(impl Fn(&Vector<D>, Real, usize, usize, &mut A, &mut A) + Sync),
    ) {
        let strips = self.strips();
        for colour in 0..2.min(strips) {
            let count = (strips - colour).div_ceil(2);
            let offset = self.strip_start(colour);
            let pass = Strips {
                cells: self,
                positions,
                s2: support * support,
            };
            pass.run(colour, count, &mut sums[offset..], offset, f);
        }
    }
}

/// One colour's strips of a pass (`CellList::for_each_pair`).
struct Strips<'a, const D: usize> {
    cells: &'a CellList<D>,
    positions: &'a [Vector<D>],
    s2: Real,
}

impl<const D: usize> Strips<'_, D> {
    /// Runs the `count` strips from `s` of one colour (every other strip),
    /// `sums` holding the positions from `offset` on: splits them in two
    /// halves at a strip boundary and runs the halves side by side.
    fn run<A: Send>(
        &self,
        s: usize,
        count: usize,
        sums: &mut [A],
        offset: usize,
        f: &(impl Fn(&Vector<D>, Real, usize, usize, &mut A, &mut A) + Sync),
    ) {
        if count > 1 {
            let middle = s + 2 * (count / 2);
            let split = self.cells.strip_start(middle);
            let (low, high) = sums.split_at_mut(split - offset);
            rayon::join(
                || self.run(s, count / 2, low, offset, f),
                || self.run(middle, count - count / 2, high, split, f),
            );
            return;
        }
        let positions = self.positions;
        self.cells.for_each_forward_pair(s, |a, b, shift| {
            let mut xa = positions[a];
            xa[0] += shift;
            let xab = xa - positions[b];
            let r2 = xab.norm_squared();
            if r2 < self.s2 && r2 > 0.0 {
                let (sa, sb) = two(sums, a - offset, b - offset);
                f(&xab, r2, a, b, sa, sb);
            }
        });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::tests::random;
    use std::sync::Mutex;

    /// Every pair within the radius from `for_each_pair`, as particle
    /// indices `(i, j)`, `i < j`, with `x_i - x_j`; asserts that each
    /// particle's sum counted its pairs.
    fn pairs<const D: usize>(
        cl: &CellList<D>,
        pts: &[Vector<D>],
        radius: Real,
    ) -> Vec<(usize, usize, Vector<D>)> {
        let order = cl.order();
        let sorted: Vec<Vector<D>> = order.iter().map(|&i| pts[i as usize]).collect();
        let mut sums = vec![0usize; pts.len()];
        let found = Mutex::new(Vec::new());
        cl.for_each_pair(&sorted, radius, &mut sums, &|xab, r2, a, b, sa, sb| {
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
        let radius = 0.08;
        let hi = Vector::<3>::new(1.0, 0.5, 1.0);
        let mut cl = CellList::new(Vector::<3>::zeros(), hi, radius);
        cl.build(&pts);
        let expected = brute(&pts, radius, |x| x);
        assert!(expected.len() > 1000);
        assert_same(&pairs(&cl, &pts, radius), &expected);
    }

    #[test]
    fn each_pair_comes_once_across_a_periodic_seam() {
        let mut rnd = random(5);
        let length = 0.5;
        let pts: Vec<Vector<2>> = (0..1200)
            .map(|_| Vector::<2>::new(rnd() * length, rnd() * 0.6))
            .collect();
        let radius = 0.1;
        let hi = Vector::<2>::new(length, 0.6);
        let mut cl =
            CellList::new(Vector::<2>::zeros(), hi, radius).periodic_along_x(length, radius);
        cl.build(&pts);
        let nearest =
            |d: Vector<2>| Vector::<2>::new(d[0] - length * (d[0] / length).round(), d[1]);
        let expected = brute(&pts, radius, nearest);
        assert!(
            expected
                .iter()
                .any(|&(i, j, _)| (pts[i] - pts[j])[0].abs() > radius)
        );
        assert_same(&pairs(&cl, &pts, radius), &expected);
    }
}
