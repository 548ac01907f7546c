//! The scene of a field case, built from its `[terrain]` and `[release]`
//! keys: the release mass (soil particles), the terrain under it (boundary
//! particles), the box the flow must stay in, and the grid of the hazard
//! maps. One source for 2D (a profile) and 3D (a DEM, or a profile with a
//! cross-section).
//!
//! Every surface is a `Field` over the plan: the terrain height `z_t`, the
//! depth `cut` of the mass below the terrain surface (releases cut out of a
//! DEM) and its thickness `t`. The mass lies between its bed `z_t - cut`
//! and its top `z_t - cut + t`; the terrain particles lie under the bed. Soil
//! and terrain share the plan lattice (spacing dx, columns at `(k + 1/2) dx`
//! from the terrain's lower-left corner) and, in each column, the spacing dx
//! from the bed: the soil at `bed + (k + 1/2) dx` below its top, the terrain
//! at `bed - (k + 1/2) dx` (`layer`). A column holds as many particles as
//! lattice levels lie between its bed and top, `t/dx` on average, so the
//! released volume converges with dx (`talus check` and `summary.json`
//! state it beside the release's own volume), and on a slope
//! both lie in rows parallel to the bed, not in a staircase of steps dx high
//! (which a slab sliding over it hit as a washboard: docs/PHYSICS.md
//! section 6).
//!
//! Map coordinates are used as they are (a DEM in UTM or state-plane metres
//! is 1e5-1e7 m from its origin): in f64 they resolve 1e-9 m there, so no
//! local origin is needed.

use super::layer::{TerrainParticles, plan_lattice};
use super::rest::rest_stress;
use super::{Scene, initial_stress};
use crate::case::site::{LayerStress, Release, Terrain};
use crate::case::{Case, check_friction_value};
use crate::terrain::bed::Bed;
use crate::terrain::field::normal;
use crate::terrain::friction_map::FrictionMap;
use crate::terrain::raster::Raster;
use talus_solver::boundary::Walls;
use talus_solver::particles::ERODIBLE;
use talus_solver::particles::{Soil, check_count};
use talus_solver::space::{Real, Vector};

/// A field case's site: the bed the terrain contact keeps the soil above,
/// the terrain's particles under it, and the grid of the hazard maps.
pub struct Site<const D: usize> {
    pub bed: Bed<D>,
    /// The terrain's boundary particles, held where the flow is (`cover`).
    pub terrain: TerrainParticles<D>,
    pub map: Map,
    /// The basal law over the map, where the case maps its parameters.
    pub friction: Option<FrictionMap>,
}

/// What the hazard outputs need of the site.
#[derive(Clone, Debug)]
pub struct Map {
    /// The grid of the hazard rasters (the DEM's; for a profile terrain
    /// cells of dx over the plan, one row in 2D), its values the bed height
    /// (the terrain under the mass), NaN off the terrain.
    pub ground: Raster,
    /// The extension the rasters are written with (`asc`, `tif`).
    pub extension: String,
    /// The highest point of the release's top surface (x, y, z; y = 0 in 2D).
    pub source_top: [Real; 3],
    /// The release's volume by its own definition (raster cells or profile), m^3 (m^2 in 2D).
    pub release_volume: Real,
}

/// Builds the scene of a field case. Errors name the key, the file and the problem.
pub fn build<const D: usize>(
    case: &Case,
    terrain: &Terrain,
    release: &Release,
) -> Result<Scene<D>, String> {
    let dx = case.resolution.dx;
    let bed = Bed::<D>::new(terrain, release, case.erodible())?;
    let (lo, hi) = bed.plan_box();
    let layers = case.boundary.layers.expect("resolved");
    let plan_points: Real = (0..D - 1).map(|a| ((hi[a] - lo[a]) / dx).floor()).product();
    let at_dx = |e: String| format!("key `resolution.dx` = {dx}: {e}");
    check_count(plan_points * (layers as Real + 1.0), "terrain particles").map_err(at_dx)?;
    check_count(soil_estimate(&bed, &lo, &hi, dx), "soil particles").map_err(at_dx)?;
    let (soil, release_volume, source_top) = fill(case, &bed, &lo, &hi);
    let particles = TerrainParticles::new(
        &bed,
        bed.normal_step(dx),
        (&lo, &hi),
        dx,
        layers,
        case.boundary.condition,
    );
    if !soil.material.contains(&0) {
        return Err(format!(
            "key `release`: no soil particle at resolution.dx = {dx}: the release is nowhere \
             thicker than half a spacing, or it lies off the terrain"
        ));
    }
    let up = D - 1;
    let z_lo = particles.lowest() - dx;
    let z_top = soil
        .x
        .iter()
        .map(|x| x[up])
        .fold(Real::NEG_INFINITY, Real::max);
    let (mut lo_box, mut hi_box) = (lo, hi);
    lo_box[up] = z_lo;
    hi_box[up] = z_top + (z_top - z_lo) + 2.0 * case.resolution.h_over_dx * dx;
    let grid = ground_grid(&bed, &lo, &hi, dx);
    for (k, g) in case.output.gauges.iter().enumerate() {
        if grid.cell_of(g.x, g.y).is_none() {
            return Err(format!(
                "key `output.gauges[{k}]` ({}) at ({}, {}): outside the terrain's grid, \
                 x from {} to {}, y from {} to {}",
                g.name,
                g.x,
                g.y,
                grid.x0,
                grid.x0 + grid.ncols as Real * grid.cell,
                grid.y0,
                grid.y0 + grid.nrows as Real * grid.cell
            ));
        }
    }
    let map = Map {
        ground: grid,
        extension: match &terrain.dem {
            Some(p) => p
                .extension()
                .map(|e| e.to_string_lossy().to_lowercase())
                .unwrap_or_else(|| "asc".into()),
            None => "asc".into(),
        },
        source_top,
        release_volume,
    };
    let friction = friction_map(case, &bed, &soil)?;
    Ok(Scene {
        soil,
        walls: Walls::default(),
        lo: lo_box,
        hi: hi_box,
        site: Some(Site {
            friction,
            bed,
            terrain: particles,
            map,
        }),
    })
}

impl<const D: usize> Site<D> {
    /// Makes `walls` hold the terrain's particles within `reach` of the
    /// soil at `x` (`TerrainParticles::cover`); whether they changed.
    pub fn cover(&mut self, x: &[Vector<D>], reach: Real, walls: &mut Walls<D>) -> bool {
        self.terrain.cover(&self.bed, x, reach, walls)
    }
}

/// The basal law over the DEM's grid where the case maps its parameters
/// (`terrain::friction_map`); the release's cells are those under a soil
/// particle.
fn friction_map<const D: usize>(
    case: &Case,
    bed: &Bed<D>,
    soil: &Soil<D>,
) -> Result<Option<FrictionMap>, String> {
    let b = &case.boundary;
    let (Some(law), Some(dem)) = (b.friction, bed.dem()) else {
        return Ok(None);
    };
    if b.friction_maps.is_empty() && b.friction_zones.is_empty() {
        return Ok(None);
    }
    let mut released = vec![false; dem.ncols * dem.nrows];
    for x in &soil.x {
        if let Some(k) = dem.cell_of(x[0], if D == 3 { x[1] } else { 0.0 }) {
            released[k] = true;
        }
    }
    FrictionMap::build(
        dem,
        law,
        (&b.friction_maps, &b.friction_zones),
        &|k| released[k],
        &check_friction_value,
    )
    .map(Some)
}

/// The soil: in each plan column the levels `(k + 1/2) dx` above the solid
/// bed up to the top, at rest, with the case's initial stress (geostatic:
/// `sigma_v = -g` times the overburden's mass per area, `sigma_h = K0
/// sigma_v`; or zero): the erodible layer's particles (material 1) below
/// the release's bed, at rest on the slope of the layer's top
/// (`scene::rest_stress`, the overburden's mass per area of that slope) or
/// with the case's initial stress (`erodible.stress`), the release's
/// (material 0) above it, on one spacing.
/// Also returns the release's thickness integrated over the lattice columns
/// (its volume as the lattice samples it) and the highest point of its top
/// surface.
fn fill<const D: usize>(
    case: &Case,
    bed: &Bed<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
) -> (Soil<D>, Real, [Real; 3]) {
    let dx = case.resolution.dx;
    let released = case.material.density;
    let eroded = case.erodible_material().map_or(released, |m| m.density);
    let g = case.numerics.gravity;
    let up = D - 1;
    let mut soil = Soil::default();
    let mut volume = 0.0;
    let mut top_point = [0.0, 0.0, Real::NEG_INFINITY];
    // The layer's top, whose slope a layer at rest takes (`erodible.stress`).
    let rest = case
        .erodible()
        .is_some_and(|e| e.stress == LayerStress::Rest);
    let top = |p: &Vector<D>| bed.release_at(p).map(|(b, _)| b);
    let step = bed.normal_step(dx);
    plan_lattice(lo, hi, dx, |plan| {
        let (Some((base, t)), Some((floor, _))) = (bed.release_at(&plan), bed.erodible_at(&plan))
        else {
            return;
        };
        if t > 0.0 {
            volume += t * dx.powi(up as i32);
            if base + t > top_point[2] {
                top_point = [plan[0], if D == 3 { plan[1] } else { 0.0 }, base + t];
            }
        }
        let count = column_count(floor, base + t.max(0.0), dx);
        let layer = column_count(floor, base, dx).min(count);
        let above = (count - layer) as Real * dx;
        let slope = (layer > 0 && rest).then(|| normal(&top, &plan, step));
        for k in 0..count {
            let mut x = plan;
            x[up] = floor + (k as Real + 0.5) * dx;
            // The overburden of the particles above (the column's top at
            // `count dx`, within dx/2 of the release's).
            let (material, density, over) = if k >= layer {
                let depth = (count - k) as Real * dx - 0.5 * dx;
                (0, released, [(released, depth), (0.0, 0.0)])
            } else {
                let own = (layer - k) as Real * dx - 0.5 * dx;
                (ERODIBLE, eroded, [(released, above), (eroded, own)])
            };
            let sigma = match slope {
                Some(n) if material == ERODIBLE => {
                    // The overburden's mass per area of the slope.
                    let weight = over.iter().map(|&(rho, t)| rho * t).sum::<Real>() * n[up];
                    rest_stress(&case.gravity::<D>(), &n, weight)
                }
                _ => initial_stress::<D>(&case.initial_stress, g, &over),
            };
            soil.push(x, density, density * dx.powi(D as i32), sigma, material);
        }
    });
    (soil, volume, top_point)
}

/// How many soil particles a plan column from `base` to `top` holds: as
/// many as the lattice levels `(j + 1/2) dx` in `[base, top)`, `t/dx` on
/// average over the bed's height whatever the thickness (rounding `t/dx`
/// in each column instead took 2.4 % off the Frank Slide's release at
/// 40 m, most of its columns at the margins thinner than dx/2).
fn column_count(base: Real, top: Real, dx: Real) -> usize {
    let level = |z: Real| (z / dx - 0.5).ceil();
    (level(top) - level(base)).max(0.0) as usize
}

/// How many soil particles `fill` makes, counted before anything is allocated.
fn soil_estimate<const D: usize>(bed: &Bed<D>, lo: &Vector<D>, hi: &Vector<D>, dx: Real) -> Real {
    let mut count = 0.0;
    plan_lattice(lo, hi, dx, |plan| {
        if let (Some((base, t)), Some((floor, _))) = (bed.release_at(&plan), bed.erodible_at(&plan))
        {
            count += column_count(floor, base + t.max(0.0), dx) as Real;
        }
    });
    count
}

/// The hazard maps' grid with the bed height in each cell: the DEM's own
/// grid, or cells of dx over the plan of a profile terrain (one row in 2D),
/// as many as cover it (the last may reach past its end, with no bed
/// height there), so that every particle on the terrain is on the maps.
fn ground_grid<const D: usize>(bed: &Bed<D>, lo: &Vector<D>, hi: &Vector<D>, dx: Real) -> Raster {
    let cells = |a: usize| ((hi[a] - lo[a]) / dx * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let mut grid = match bed.dem() {
        Some(dem) => dem.clone(),
        None => {
            let ncols = cells(0);
            let nrows = if D == 3 { cells(1) } else { 1 };
            Raster {
                ncols,
                nrows,
                x0: lo[0],
                y0: if D == 3 { lo[1] } else { -0.5 * dx },
                cell: dx,
                values: vec![Real::NAN; ncols * nrows],
                nodata: -9999.0,
                geokeys: None,
            }
        }
    };
    for row in 0..grid.nrows {
        for col in 0..grid.ncols {
            let (x, y) = grid.centre(row, col);
            let mut p = Vector::<D>::zeros();
            p[0] = x;
            if D == 3 {
                p[1] = y;
            }
            grid.values[row * grid.ncols + col] =
                bed.release_at(&p).map_or(Real::NAN, |(top, _)| top);
        }
    }
    grid
}
