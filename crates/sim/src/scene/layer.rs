//! Terrain boundary particles below a surface (a DEM in 3D, a profile in
//! 2D), one source for both dimensions.
//!
//! In each column of the plan lattice (spacing dx, cell centres) the
//! particles lie at `(k + 1/2) dx` under the surface, down to a depth that
//! fills the kernel support measured along the surface normal: `layers dx /
//! cos(theta)` vertically, theta the local slope. Every particle then stands
//! for the same volume dx^D (what the boundary treatment assumes), the layer
//! is as thick across a steep slope as across a flat one, and its rows
//! follow the surface: a sheared lattice, not the staircase of steps up to dx
//! high that lattice levels make under a slope (a slab sliding over that
//! staircase rang at the steps' frequency and broke up at about 10 m/s on a
//! 30 degree plane, with free slip as well: docs/PHYSICS.md section 6). Each
//! particle's normal is the surface normal above it.

use crate::terrain::field::{Field, normal};
use talus_solver::boundary::{WallCondition, Walls};
use talus_solver::space::{Real, Vector, indices};

/// Plan columns along each side of a tile: the terrain's particles are
/// made and let go by tiles of `TILE^(D-1)` columns (`TerrainParticles::cover`).
const TILE: usize = 8;

/// The boundary particles under a surface `z = surface(plan)` over a plan
/// box, `layers` deep, held only where the flow can meet them.
///
/// The whole terrain of a field case is most of its particles (770,580 under
/// the 2,793 of Mt St Helens at dx 2 m) and of its memory (its bench row
/// peaked at 200.6 MB with the whole terrain, 15.1 MB with the terrain held
/// near the flow), and a flow meets a few per cent of it. The particles are
/// made by tiles of the plan lattice: `cover` holds the tiles within a reach
/// of the soil (the neighbour lists' support plus skin) and half a tile
/// more, made as the flow comes near, let go once it has gone, and copied
/// over while it stays. A tile's particles are the same wherever and
/// whenever they are made, and held in the order of their tiles, so that a
/// particle meets its terrain neighbours in the same order however much of
/// the terrain is held: a run gives the same numbers, to the bit, as with
/// the whole terrain held (tests/field.rs,
/// `the_terrain_held_near_the_flow_gives_the_run_of_the_whole_terrain`).
#[derive(Clone, Debug)]
pub struct TerrainParticles<const D: usize> {
    /// The plan box's lower corner.
    lo: Vector<D>,
    dx: Real,
    /// The step of the normals' central differences.
    step: Real,
    layers: usize,
    condition: WallCondition,
    /// Lattice columns along each plan axis (1 along the last axis).
    columns: [usize; D],
    /// Tiles along each plan axis (1 along the last).
    tiles: [usize; D],
    /// The tiles held, ascending, each with where its particles start in
    /// the walls.
    held: Vec<(usize, usize)>,
    /// Particles of the whole terrain.
    count: usize,
    /// The height of the lowest particle of the whole terrain.
    lowest: Real,
    /// Reach added to every cover's, m (0: what the lists need; infinite
    /// holds the whole terrain).
    pub band: Real,
    /// The most particles held at once.
    pub peak: usize,
}

impl<const D: usize> TerrainParticles<D> {
    /// The terrain under `surface` over the plan box `[lo, hi]` (axes
    /// before the last; the last components are ignored), `layers` deep;
    /// the normals from central differences over `step` (half a DEM cell:
    /// the slope of the cell the point is in). None held yet.
    pub fn new(
        surface: &impl Field<D>,
        step: Real,
        (lo, hi): (&Vector<D>, &Vector<D>),
        dx: Real,
        layers: usize,
        condition: WallCondition,
    ) -> Self {
        let up = D - 1;
        let columns = lattice_columns(lo, hi, dx);
        let tiles = std::array::from_fn(|a| if a < up { columns[a].div_ceil(TILE) } else { 1 });
        let mut terrain = Self {
            lo: *lo,
            dx,
            step,
            layers,
            condition,
            columns,
            tiles,
            held: Vec::new(),
            count: 0,
            lowest: Real::INFINITY,
            band: 0.0,
            peak: 0,
        };
        let (mut count, mut lowest) = (0, Real::INFINITY);
        for t in 0..terrain.tile_count() {
            terrain.each_in_tile(surface, t, |x, _| {
                count += 1;
                lowest = lowest.min(x[up]);
            });
        }
        (terrain.count, terrain.lowest) = (count, lowest);
        terrain
    }

    /// Particles of the whole terrain.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The height of the lowest particle of the whole terrain (infinite
    /// where there is none).
    pub fn lowest(&self) -> Real {
        self.lowest
    }

    /// The walls' condition.
    pub fn condition(&self) -> WallCondition {
        self.condition
    }

    fn tile_count(&self) -> usize {
        self.tiles.iter().product()
    }

    /// Calls `f(x, normal)` for every particle of tile `t`, column by column
    /// (the first axis fastest), from the top down: in each column of the
    /// plan lattice (spacing dx, cell centres) the particles at `(k + 1/2)
    /// dx` under the surface, down to `layers dx / cos(theta)`, with the
    /// surface normal above them.
    fn each_in_tile(
        &self,
        surface: &impl Field<D>,
        t: usize,
        mut f: impl FnMut(Vector<D>, Vector<D>),
    ) {
        let up = D - 1;
        let mut rest = t;
        let (mut first, mut end) = ([0; D], [1; D]);
        for a in 0..up {
            let tile = rest % self.tiles[a];
            rest /= self.tiles[a];
            first[a] = tile * TILE;
            end[a] = ((tile + 1) * TILE).min(self.columns[a]);
        }
        for k in indices(first, end) {
            let mut plan = Vector::<D>::zeros();
            for a in 0..up {
                plan[a] = self.lo[a] + (k[a] as Real + 0.5) * self.dx;
            }
            let Some(height) = surface.at(&plan) else {
                continue;
            };
            let normal = normal(surface, &plan, self.step);
            let depth = self.layers as Real * self.dx / normal[up].max(1e-3);
            for level in 0..levels_within(depth, self.dx) {
                let mut x = plan;
                x[up] = height - (level as Real + 0.5) * self.dx;
                f(x, normal);
            }
        }
    }

    /// The tiles with a column within `reach` of a point of `x` along each
    /// plan axis, ascending.
    fn tiles_near(&self, x: &[Vector<D>], reach: Real) -> Vec<usize> {
        let up = D - 1;
        let width = TILE as Real * self.dx;
        let mut near = vec![false; self.tile_count()];
        'points: for p in x {
            let (mut first, mut end) = ([0; D], [1; D]);
            for a in 0..up {
                let from = ((p[a] - reach - self.lo[a]) / width).floor();
                let to = ((p[a] + reach - self.lo[a]) / width).floor();
                let last = (self.tiles[a] - 1) as Real;
                if !(to >= 0.0 && from <= last) {
                    continue 'points;
                }
                first[a] = from.max(0.0) as usize;
                end[a] = to.min(last) as usize + 1;
            }
            for k in indices(first, end) {
                let t = (0..up).rev().fold(0, |t, a| t * self.tiles[a] + k[a]);
                near[t] = true;
            }
        }
        (0..near.len()).filter(|&t| near[t]).collect()
    }

    /// Makes `walls` hold the particles of the tiles within `reach` (plus
    /// `band`) of a point of `x` in the plan, in the order of their tiles.
    /// Where they do not, the tiles within half a tile more are held: those
    /// held before copied, the others made, the rest let go (so that a
    /// moving flow covers its terrain again every few tiles it crosses, not
    /// at every build of the lists). Whether the walls changed.
    pub fn cover(
        &mut self,
        surface: &impl Field<D>,
        x: &[Vector<D>],
        reach: Real,
        walls: &mut Walls<D>,
    ) -> bool {
        let needed = self.tiles_near(x, reach + self.band);
        let held = |t: &usize| self.held.binary_search_by_key(t, |&(u, _)| u).is_ok();
        if needed.iter().all(held) {
            return false;
        }
        let margin = 0.5 * TILE as Real * self.dx;
        let wanted = self.tiles_near(x, reach + self.band + margin);
        let mut next = Walls {
            volume: self.dx.powi(D as i32),
            ..Default::default()
        };
        let mut held = Vec::with_capacity(wanted.len());
        let mut old = 0;
        for t in wanted {
            while old < self.held.len() && self.held[old].0 < t {
                old += 1;
            }
            let start = next.len();
            if self.held.get(old).is_some_and(|&(u, _)| u == t) {
                let from = self.held[old].1;
                let to = self.held.get(old + 1).map_or(walls.len(), |&(_, s)| s);
                next.x.extend_from_slice(&walls.x[from..to]);
                next.normal.extend_from_slice(&walls.normal[from..to]);
            } else {
                self.each_in_tile(surface, t, |x, n| {
                    next.x.push(x);
                    next.normal.push(n);
                });
            }
            held.push((t, start));
        }
        next.condition = vec![self.condition; next.len()];
        self.held = held;
        self.peak = self.peak.max(next.len());
        *walls = next;
        true
    }

    /// The positions of every particle of the whole terrain, tile by tile
    /// (made as they are read: for the outputs that show the terrain).
    pub fn all<'a>(&'a self, surface: &'a impl Field<D>) -> impl Iterator<Item = Vector<D>> + 'a {
        (0..self.tile_count()).flat_map(move |t| {
            let mut tile = Vec::new();
            self.each_in_tile(surface, t, |x, _| tile.push(x));
            tile
        })
    }
}

/// Lattice columns along each plan axis of `[lo, hi]` at spacing dx (1
/// along the last axis), as `plan_lattice` visits them.
fn lattice_columns<const D: usize>(lo: &Vector<D>, hi: &Vector<D>, dx: Real) -> [usize; D] {
    std::array::from_fn(|a| {
        if a + 1 < D {
            ((hi[a] - lo[a]) / dx).floor().max(0.0) as usize
        } else {
            1
        }
    })
}

/// How many of the levels `(k + 1/2) dx`, k = 0, 1, ..., lie within
/// `extent` of a surface: `ceil(extent/dx - 1/2)`, none for no extent.
fn levels_within(extent: Real, dx: Real) -> usize {
    (extent / dx - 0.5).ceil().max(0.0) as usize
}

/// Calls `f` at the plan points `lo + (k + 1/2) dx` of the lattice over the
/// plan box `[lo, hi]` (axes before the last; the last component of each
/// point is 0), the first axis fastest.
pub fn plan_lattice<const D: usize>(
    lo: &Vector<D>,
    hi: &Vector<D>,
    dx: Real,
    mut f: impl FnMut(Vector<D>),
) {
    let up = D - 1;
    for k in indices([0; D], lattice_columns(lo, hi, dx)) {
        let mut plan = Vector::<D>::zeros();
        for a in 0..up {
            plan[a] = lo[a] + (k[a] as Real + 0.5) * dx;
        }
        f(plan);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::field::Bilinear;
    use crate::terrain::raster::Raster;

    /// The whole terrain under `surface`, held.
    fn below<const D: usize>(
        surface: &impl Field<D>,
        step: Real,
        lo: &Vector<D>,
        hi: &Vector<D>,
        dx: Real,
        layers: usize,
        condition: WallCondition,
    ) -> Walls<D> {
        let mut terrain = TerrainParticles::new(surface, step, (lo, hi), dx, layers, condition);
        let mut walls = Walls::default();
        terrain.cover(surface, &[*lo], Real::INFINITY, &mut walls);
        assert_eq!(walls.len(), terrain.count());
        walls
    }

    /// A plane `z = z0 + s . x` (s the slope along each plan axis).
    struct Plane<const D: usize> {
        z0: Real,
        slope: Vector<D>,
    }

    impl<const D: usize> Field<D> for Plane<D> {
        fn at(&self, plan: &Vector<D>) -> Option<Real> {
            let mut p = *plan;
            p[D - 1] = 0.0;
            Some(self.z0 + self.slope.dot(&p))
        }
    }

    impl<const D: usize> Plane<D> {
        fn normal(&self) -> Vector<D> {
            let mut n = -self.slope;
            n[D - 1] = 1.0;
            n.normalize()
        }
    }

    /// Every particle lies below the plane, within the layer measured along
    /// the normal, a whole number of spacings and a half under it (so the
    /// top layer follows the plane, no staircase); each column is filled
    /// without a gap, and the normal is the plane's.
    fn check<const D: usize>(slope: Vector<D>) {
        let (dx, layers) = (0.1, 3);
        let plane = Plane { z0: 1.23, slope };
        let lo = Vector::<D>::zeros();
        let hi = Vector::<D>::repeat(2.0);
        let walls = below(&plane, dx, &lo, &hi, dx, layers, WallCondition::NoSlip);
        let normal = plane.normal();
        let columns = 20usize.pow(D as u32 - 1);
        let cos = normal[D - 1];
        let per_column = walls.len() as Real / columns as Real;
        // Vertical depth layers dx / cos holds that many lattice levels, give or take one.
        assert!(
            (per_column - layers as Real / cos).abs() <= 1.0,
            "{per_column}"
        );
        for (x, n) in walls.x.iter().zip(&walls.normal) {
            let h = plane.at(x).unwrap();
            let depth_along_normal = (h - x[D - 1]) * cos;
            assert!(x[D - 1] < h, "{x:?} not under the surface {h}");
            assert!(
                depth_along_normal <= layers as Real * dx + 1e-9,
                "{x:?} too deep"
            );
            let level = (h - x[D - 1]) / dx - 0.5;
            assert!(
                (level - level.round()).abs() < 1e-9,
                "{x:?} not (k + 1/2) dx under the surface"
            );
            assert!((n - normal).norm() < 1e-12);
        }
        // The normal layer is filled: every level (k + 1/2) dx under the
        // surface within layers dx - dx of it, along the normal, is there.
        let inside = |x: &Vector<D>| {
            let h = plane.at(x).unwrap();
            x[D - 1] < h - 1e-9 && (h - x[D - 1]) * cos <= (layers as Real - 1.0) * dx
        };
        let first_column: Vec<&Vector<D>> = walls
            .x
            .iter()
            .filter(|x| (0..D - 1).all(|a| (x[a] - 0.5 * dx).abs() < 1e-9))
            .collect();
        let h = plane.at(first_column[0]).unwrap();
        let mut probe = *first_column[0];
        for level in 0..((h / dx) as usize + 1) {
            probe[D - 1] = h - (level as Real + 0.5) * dx;
            if inside(&probe) {
                assert!(
                    first_column
                        .iter()
                        .any(|x| (x[D - 1] - probe[D - 1]).abs() < 1e-9)
                );
            }
        }
    }

    #[test]
    fn fills_the_support_under_flat_and_sloping_ground() {
        check(Vector::<2>::zeros());
        check(Vector::<2>::new(0.7, 0.0));
        check(Vector::<3>::zeros());
        check(Vector::<3>::new(0.5, -0.9, 0.0));
    }

    /// A DEM of a plane gives the plane's heights and normal.
    #[test]
    fn a_dem_is_a_surface() {
        let (ncols, nrows) = (6, 5);
        let mut dem = Raster {
            ncols,
            nrows,
            x0: 1000.0,
            y0: 2000.0,
            cell: 20.0,
            values: vec![0.0; ncols * nrows],
            nodata: -9999.0,
            geokeys: None,
        };
        let plane = |x: Real, y: Real| 500.0 + 0.3 * (x - 1000.0) - 0.6 * (y - 2000.0);
        for row in 0..nrows {
            for col in 0..ncols {
                let (x, y) = dem.centre(row, col);
                dem.values[row * ncols + col] = plane(x, y);
            }
        }
        let expected = Vector::<3>::new(-0.3, 0.6, 1.0).normalize();
        // Points a cell inside the edge (the outer half cell samples flat).
        for (x, y) in [(1045.0, 2033.0), (1031.0, 2069.0), (1089.0, 2021.0)] {
            let p = Vector::<3>::new(x, y, 0.0);
            let z = Bilinear(&dem).at(&p).unwrap();
            let n = normal(&Bilinear(&dem), &p, 0.5 * dem.cell);
            assert!((z - plane(x, y)).abs() < 1e-9);
            assert!((n - expected).norm() < 1e-9, "{n:?} at ({x}, {y})");
        }
        assert!(
            Bilinear(&dem)
                .at(&Vector::<3>::new(990.0, 2033.0, 0.0))
                .is_none()
        );
        let walls = below(
            &Bilinear(&dem),
            10.0,
            &Vector::<3>::new(1000.0, 2000.0, 0.0),
            &Vector::<3>::new(1120.0, 2100.0, 0.0),
            10.0,
            3,
            WallCondition::NoSlip,
        );
        assert!(!walls.is_empty());
        assert!(
            walls
                .x
                .iter()
                .all(|x| x[2] < dem.sample(x[0], x[1]).unwrap())
        );
    }

    #[test]
    fn no_terrain_no_particles() {
        let nowhere = |_: &Vector<3>| None;
        let walls = below(
            &nowhere,
            0.1,
            &Vector::<3>::zeros(),
            &Vector::<3>::repeat(1.0),
            0.1,
            3,
            WallCondition::NoSlip,
        );
        assert!(walls.is_empty());
    }
}

/// Covering holds every particle of the whole terrain within the reach of
/// a point, and only tiles near one; a tile held again is the same (made
/// or copied), in the order of the whole terrain's.
#[cfg(test)]
mod cover {
    use super::*;

    fn slope(plan: &Vector<3>) -> Option<Real> {
        Some(10.0 - 0.3 * plan[0] + 0.1 * plan[1] + 0.02 * plan[0] * plan[1])
    }

    #[test]
    fn holds_the_terrain_within_reach_in_the_order_of_the_whole() {
        let (dx, reach) = (0.5, 1.7);
        let (lo, hi) = (Vector::<3>::zeros(), Vector::<3>::new(40.0, 30.0, 0.0));
        let mut terrain =
            TerrainParticles::new(&slope, dx, (&lo, &hi), dx, 3, WallCondition::Friction);
        let whole: Vec<Vector<3>> = terrain.all(&slope).collect();
        assert_eq!(whole.len(), terrain.count());
        let lowest = whole.iter().map(|x| x[2]).fold(Real::INFINITY, Real::min);
        assert_eq!(lowest, terrain.lowest());
        let mut walls = Walls::default();
        for points in [
            vec![Vector::<3>::new(5.0, 5.0, 9.0)],
            vec![
                Vector::<3>::new(5.0, 5.0, 9.0),
                Vector::<3>::new(20.0, 12.0, 4.0),
            ],
            vec![Vector::<3>::new(35.0, 25.0, 4.0)],
        ] {
            assert!(terrain.cover(&slope, &points, reach, &mut walls));
            assert!(!terrain.cover(&slope, &points, reach, &mut walls));
            assert!(
                !terrain.cover(&slope, &points, reach + 1.0, &mut walls),
                "the margin held"
            );
            let plan = |x: &Vector<3>, p: &Vector<3>| (x[0] - p[0]).abs().max((x[1] - p[1]).abs());
            for x in &whole {
                if points.iter().any(|p| plan(x, p) <= reach) {
                    assert!(walls.x.contains(x), "{x:?} within reach, not held");
                }
            }
            // Held: a few tiles of 8 x 8 columns around each point.
            assert!(walls.len() <= points.len() * 9 * 64 * 8, "{}", walls.len());
            assert!(
                walls
                    .condition
                    .iter()
                    .all(|&c| c == WallCondition::Friction)
            );
            // In the whole terrain's order, each with its own normal.
            let at: Vec<usize> = walls
                .x
                .iter()
                .map(|x| {
                    whole
                        .iter()
                        .position(|w| w == x)
                        .expect("a terrain particle")
                })
                .collect();
            assert!(at.windows(2).all(|w| w[0] < w[1]));
            for (x, n) in walls.x.iter().zip(&walls.normal) {
                assert_eq!(*n, normal(&slope, x, dx));
            }
            assert!(terrain.peak >= walls.len());
        }
        // The tiles the points have left are let go.
        assert!(walls.x.iter().all(|x| x[0] > 20.0 && x[1] > 12.0));
    }
}
