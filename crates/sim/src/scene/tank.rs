//! The scene of a column-collapse case: a lattice-filled soil column against
//! the wall at x = 0 on the floor at z = 0, and boundary particles filling
//! `layers` spacings outside the tank (floor, end walls, and the side walls
//! at y = 0 and y = width in 3D).

use super::rest::{rest_stress, row_loads};
use super::{Scene, initial_stress};
use crate::case::site::LayerStress;
use crate::case::{Case, Column, Domain};
use talus_solver::boundary::Walls;
use talus_solver::kernel::Kernel;
use talus_solver::particles::ERODIBLE;
use talus_solver::particles::Soil;
use talus_solver::space::{Real, Vector, indices};

/// Builds the scene of a tank case.
pub fn build<const D: usize>(case: &Case, column: &Column, domain: &Domain) -> Scene<D> {
    let (lo, hi) = domain_box::<D>(case, column, domain);
    Scene {
        soil: soil::<D>(case, column, domain),
        walls: walls::<D>(case, domain),
        lo,
        hi,
        site: None,
    }
}

/// Extent of the tank interior: `[0, length] x [0, width] x [0, height]`
/// (the y extent only in 3D). The last axis is vertical.
pub fn interior<const D: usize>(domain: &Domain) -> Vector<D> {
    let mut e = Vector::<D>::zeros();
    e[0] = domain.length;
    if D == 3 {
        e[1] = domain.width.expect("resolved");
    }
    e[D - 1] = domain.height.expect("resolved");
    e
}

/// Extent of the column: `length x width x height`.
fn extent<const D: usize>(column: &Column) -> Vector<D> {
    let mut e = Vector::<D>::zeros();
    e[0] = column.length;
    if D == 3 {
        e[1] = column.width.expect("validated");
    }
    e[D - 1] = column.height;
    e
}

/// Calls `f` at every cell centre `(k + 1/2) dx` of the lattice over `[lo, hi)`,
/// each extent rounded to whole spacings (at least one where it is not
/// empty), so that every centre lies in the box and a box that ends on a
/// wall ends a spacing short of the wall's first particle. (Rounded up, a
/// layer on a floor of 1800.00002 spacings, dx = 0.0033333333 under 6 m,
/// put its last particle on the end wall's first one and the run diverged.)
fn lattice<const D: usize>(lo: Vector<D>, hi: Vector<D>, dx: Real, mut f: impl FnMut(Vector<D>)) {
    let n: [usize; D] = std::array::from_fn(|a| {
        let cells = (hi[a] - lo[a]) / dx;
        if cells > 0.0 {
            cells.round().max(1.0) as usize
        } else {
            0
        }
    });
    for k in indices([0; D], n) {
        f(Vector::<D>::from_fn(|a, _| {
            lo[a] + (k[a] as Real + 0.5) * dx
        }));
    }
}

/// The soil column, at rest, with the case's initial stress at its depth
/// `H - z` (`scene::initial_stress`, with g_z the component of gravity
/// normal to the floor); on an erodible layer (`erodible.thickness`) the
/// column stands on the layer, whose particles (material 1) fill the
/// floor's whole length under it, with the column's weight on them where
/// it stands, at rest on the floor's slope (`scene::rest_stress`) or with
/// the case's initial stress (`erodible.stress`). A layer taken by the growth rate lies under the floor
/// (`entrainment`): the column stands on the floor.
fn soil<const D: usize>(case: &Case, column: &Column, domain: &Domain) -> Soil<D> {
    let dx = case.resolution.dx;
    let released = case.material.density;
    let g = -case.gravity::<D>()[D - 1];
    let h = column.height;
    let mut soil = Soil::default();
    let resolved = case.erodible().filter(|e| e.growth_rate.is_none());
    // The layer in whole spacings: its rows and the column's meet at dx.
    let levels = resolved
        .and_then(|e| e.thickness)
        .map_or(0.0, |t| (t / dx).round());
    let base = levels * dx;
    let column_extent = extent::<D>(column);
    if let (Some(m), Some(layer)) = (case.erodible_material(), resolved) {
        let mut extent = interior::<D>(domain);
        extent[D - 1] = base;
        let floor = Vector::<D>::from_fn(|a, _| if a == D - 1 { 1.0 } else { 0.0 });
        let kernel = Kernel::new(case.numerics.kernel, case.resolution.h_over_dx * dx, D);
        let layers = case.boundary.layers.expect("resolved");
        let rows = row_loads::<D>(
            &kernel,
            dx,
            levels as usize,
            layers,
            case.boundary.wall_pressure,
        );
        lattice(Vector::<D>::zeros(), extent, dx, |x| {
            let under_column = (0..D - 1).all(|a| x[a] < column_extent[a]);
            let over = if under_column { h } else { 0.0 };
            let own = base - x[D - 1];
            // Under the column the continuum's weight; in the open the
            // rows' own balance (`rest::row_loads`).
            let weight = if under_column {
                released * over + m.density * own
            } else {
                m.density * dx * rows[(x[D - 1] / dx) as usize]
            };
            let sigma = match layer.stress {
                LayerStress::Rest => rest_stress(&case.gravity::<D>(), &floor, weight),
                LayerStress::InitialStress => initial_stress::<D>(
                    &case.initial_stress,
                    g,
                    &[(released, over), (m.density, own)],
                ),
            };
            soil.push(x, m.density, m.density * dx.powi(D as i32), sigma, ERODIBLE);
        });
    }
    lattice(Vector::<D>::zeros(), column_extent, dx, |mut x| {
        let sigma = initial_stress::<D>(&case.initial_stress, g, &[(released, h - x[D - 1])]);
        x[D - 1] += base;
        soil.push(x, released, released * dx.powi(D as i32), sigma, 0);
    });
    soil
}

/// Boundary particles: every lattice point of the box grown by `layers`
/// spacings (open at the top; not along a periodic x) that lies outside the interior. The normal of
/// each points to the nearest interior point (floor: +z, walls: inwards,
/// edges and corners: diagonal). Side-wall particles (3D: outside only in y)
/// take `boundary.side_walls`, all others `boundary.condition`.
fn walls<const D: usize>(case: &Case, domain: &Domain) -> Walls<D> {
    let dx = case.resolution.dx;
    let pad = case.boundary.layers.expect("resolved") as Real * dx;
    let inner = interior::<D>(domain);
    let (mut lo, mut hi) = (Vector::<D>::repeat(-pad), inner + Vector::<D>::repeat(pad));
    hi[D - 1] = inner[D - 1];
    if domain.periodic {
        (lo[0], hi[0]) = (0.0, inner[0]);
    }
    let mut walls = Walls {
        volume: dx.powi(D as i32),
        ..Default::default()
    };
    lattice(lo, hi, dx, |x| {
        let nearest = Vector::<D>::from_fn(|a, _| x[a].clamp(0.0, inner[a]));
        let d = nearest - x;
        if d.norm() > 0.0 {
            let side = D == 3 && (0..D).all(|a| (a == 1) == (d[a] != 0.0));
            walls.x.push(x);
            walls.normal.push(d.normalize());
            walls.condition.push(match case.boundary.side_walls {
                Some(c) if side => c,
                _ => case.boundary.condition,
            });
        }
    });
    walls
}

/// The box a soil particle must stay in: the tank grown by the boundary layers,
/// twice as tall as the walls; leaving it means the run has diverged.
fn domain_box<const D: usize>(
    case: &Case,
    column: &Column,
    domain: &Domain,
) -> (Vector<D>, Vector<D>) {
    let pad = case.boundary.layers.expect("resolved") as Real * case.resolution.dx;
    let inner = interior::<D>(domain);
    let mut lo = Vector::<D>::repeat(-pad);
    let mut hi = inner + Vector::<D>::repeat(pad);
    hi[D - 1] = 2.0 * inner[D - 1].max(column.height) + pad;
    if domain.periodic {
        (lo[0], hi[0]) = (0.0, inner[0]);
    }
    (lo, hi)
}
