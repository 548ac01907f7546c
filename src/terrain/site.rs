//! The site of a field case, built from its `[terrain]` and `[release]`
//! keys: the release mass (soil particles), the terrain under it (boundary
//! particles), the box the flow must stay in, and the grid of the hazard
//! maps. One source for 2D (a profile) and 3D (a DEM, or a profile with a
//! cross-section).
//!
//! Every surface is a `Field` over the plan: the terrain height `z_t`, the
//! depth `cut` of the mass below the terrain surface (releases cut out of a
//! DEM) and its thickness `t`. The mass lies between its bed `z_t - cut`
//! and its top `z_t - cut + t`; the terrain particles lie under the bed. Soil
//! and terrain share the case's lattice (spacing dx, points at `(k + 1/2) dx`
//! on every axis; the plan lattice starts at the terrain's lower-left corner):
//! in each plan column the soil takes the lattice levels in `[bed, top)`, so
//! a column holds `t/dx` particles give or take one and the released volume
//! converges with dx (`talus check` and `summary.json` state it beside the
//! release's own volume).
//!
//! Map coordinates are used as they are (a DEM in UTM or state-plane metres
//! is 1e5-1e7 m from its origin): in f64 they resolve 1e-9 m there, so no
//! local origin is needed.

use super::field::{Bilinear, Cells, Field, Table, interpolate};
use super::particles::{below, plan_lattice};
use super::raster::Raster;
use crate::boundary::Walls;
use crate::case::site::{Release, Terrain};
use crate::case::{Case, InitialState};
use crate::particles::Soil;
use crate::space::{Real, Tensor3, Vector};
use std::path::Path;

/// Everything a field case builds.
pub struct Site<const D: usize> {
    pub soil: Soil<D>,
    pub walls: Walls<D>,
    /// The surface the terrain particles lie under.
    pub bed: Bed<D>,
    /// The box the soil must stay in (leaving it: the flow left the terrain).
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub map: Map,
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

/// The terrain height over the plan.
enum Ground {
    Dem(Raster),
    Profile {
        profile: Vec<[Real; 2]>,
        cross_section: Option<Vec<[Real; 2]>>,
    },
}

impl<const D: usize> Field<D> for Ground {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        match self {
            Ground::Dem(r) => Field::<D>::at(&Bilinear(r), plan),
            Ground::Profile {
                profile,
                cross_section,
            } => {
                let z = interpolate(profile, plan[0])?;
                match cross_section {
                    Some(c) if D == 3 => Some(z + interpolate(c, plan[1])?),
                    _ => Some(z),
                }
            }
        }
    }
}

impl Ground {
    fn read(t: &Terrain) -> Result<Ground, String> {
        Ok(match (&t.dem, &t.profile) {
            (Some(path), _) => Ground::Dem(read(path, "terrain.dem")?),
            (_, Some(profile)) => Ground::Profile {
                profile: profile.clone(),
                cross_section: t.cross_section.clone(),
            },
            _ => unreachable!("validated: a dem or a profile"),
        })
    }

    /// The plan box `[lo, hi]` (axes before the last).
    fn plan_box<const D: usize>(&self) -> (Vector<D>, Vector<D>) {
        let (mut lo, mut hi) = (Vector::<D>::zeros(), Vector::<D>::zeros());
        match self {
            Ground::Dem(r) => {
                (lo[0], hi[0]) = (r.x0, r.x0 + r.ncols as Real * r.cell);
                if D == 3 {
                    (lo[1], hi[1]) = (r.y0, r.y0 + r.nrows as Real * r.cell);
                }
            }
            Ground::Profile {
                profile,
                cross_section,
            } => {
                (lo[0], hi[0]) = (profile[0][0], profile[profile.len() - 1][0]);
                if let (Some(c), true) = (cross_section, D == 3) {
                    (lo[1], hi[1]) = (c[0][0], c[c.len() - 1][0]);
                }
            }
        }
        (lo, hi)
    }

    /// The step of the normals' central differences: half a DEM cell (the
    /// slope of the cell), or half a spacing on a profile.
    fn normal_step(&self, dx: Real) -> Real {
        match self {
            Ground::Dem(r) => 0.5 * r.cell,
            Ground::Profile { .. } => 0.5 * dx,
        }
    }
}

/// The terrain's surface under the release mass (the DEM or profile, less
/// what the release cuts out of it): the surface the terrain particles lie
/// under, and the one the integrator's terrain contact keeps the soil above.
pub struct Bed<const D: usize> {
    ground: Ground,
    mass: Mass<D>,
}

impl<const D: usize> Field<D> for Bed<D> {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        self.mass.at(&self.ground, plan).map(|(bed, _)| bed)
    }
}

impl<const D: usize> Bed<D> {
    /// The step of the normals' central differences (see `below`).
    pub fn normal_step(&self, dx: Real) -> Real {
        self.ground.normal_step(dx)
    }
}

/// The release: its thickness over the plan (0 where there is none), and
/// whether it is cut out of the terrain (a depth below the DEM surface) or
/// placed on it.
struct Mass<const D: usize> {
    thickness: Box<dyn Field<D>>,
    cut_out: bool,
}

fn read(path: &Path, key: &str) -> Result<Raster, String> {
    Raster::read(path).map_err(|e| format!("key `{key}`: {e}"))
}

/// Refuses a release raster with mass (a value other than 0) where the
/// terrain has none.
fn inside_terrain<const D: usize>(
    r: &Raster,
    key: &str,
    path: &Path,
    ground: &Ground,
) -> Result<(), String> {
    let mut outside = 0usize;
    for row in 0..r.nrows {
        for col in 0..r.ncols {
            let v = r.get(row, col);
            let (x, y) = r.centre(row, col);
            let mut p = Vector::<D>::zeros();
            (p[0], p[1]) = (x, y);
            if v.is_finite() && v != 0.0 && Field::<D>::at(ground, &p).is_none() {
                outside += 1;
            }
        }
    }
    if outside > 0 {
        return Err(format!(
            "key `{key}`: {}: {outside} cells with mass lie outside the terrain or over its no-data cells",
            path.display()
        ));
    }
    Ok(())
}

impl<const D: usize> Mass<D> {
    fn new(r: &Release, ground: &Ground) -> Result<Mass<D>, String> {
        let raster = |path: &Path, key: &str| -> Result<Raster, String> {
            let raster = read(path, key)?;
            inside_terrain::<D>(&raster, key, path, ground)?;
            Ok(raster)
        };
        let on_top = |thickness: Box<dyn Field<D>>| Mass {
            thickness,
            cut_out: false,
        };
        let cut_out = |thickness: Box<dyn Field<D>>| Mass {
            thickness,
            cut_out: true,
        };
        if let Some(path) = &r.thickness {
            let t = raster(path, "release.thickness")?;
            if t.values.iter().any(|v| *v < 0.0) {
                return Err(format!(
                    "key `release.thickness`: {}: negative thickness, expected values >= 0",
                    path.display()
                ));
            }
            return Ok(on_top(Box::new(move |p: &Vector<D>| {
                Some(Cells(&t).at(p).unwrap_or(0.0))
            })));
        }
        if let Some(table) = &r.thickness_profile {
            let (table, across) = (table.clone(), r.across);
            let (first, last) = (table[0][0], table[table.len() - 1][0]);
            let (lo, hi) = ground.plan_box::<D>();
            if first < lo[0] || last > hi[0] {
                return Err(format!(
                    "key `release.thickness_profile`: spans x = {first} to {last}, outside the terrain's {} to {}",
                    lo[0], hi[0]
                ));
            }
            return Ok(on_top(Box::new(move |p: &Vector<D>| {
                let across_ok = across.is_none_or(|[y0, y1]| (y0..=y1).contains(&p[1]));
                let along = Table {
                    points: &table,
                    axis: 0,
                };
                Some(if across_ok {
                    along.at(p).unwrap_or(0.0)
                } else {
                    0.0
                })
            })));
        }
        if let Some(path) = &r.after {
            let after = read(path, "release.after")?;
            let Ground::Dem(before) = ground else {
                unreachable!("validated: `after` needs a DEM")
            };
            let before = before.clone();
            return Ok(cut_out(Box::new(move |p: &Vector<D>| {
                let b = Bilinear(&before).at(p)?;
                Some(Bilinear(&after).at(p).map_or(0.0, |a| (b - a).max(0.0)))
            })));
        }
        let polygon = match &r.polygon {
            Some(path) => Some(raster(path, "release.polygon")?),
            None => None,
        };
        let inside = move |p: &Vector<D>| match &polygon {
            Some(poly) => Cells(poly).at(p).is_some_and(|v| v != 0.0),
            None => true,
        };
        if let Some(depth) = r.uniform_depth {
            return Ok(cut_out(Box::new(move |p: &Vector<D>| {
                Some(if inside(p) { depth } else { 0.0 })
            })));
        }
        let path = r.depth.as_ref().expect("validated: one kind of release");
        let d = raster(path, "release.depth")?;
        let finite = || d.values.iter().filter(|v| v.is_finite());
        let sign = if finite().all(|v| *v <= 0.0) {
            -1.0
        } else if finite().all(|v| *v >= 0.0) {
            1.0
        } else {
            return Err(format!(
                "key `release.depth`: {}: values of both signs, expected depths (all >= 0) \
                 or an elevation change (all <= 0)",
                path.display()
            ));
        };
        Ok(cut_out(Box::new(move |p: &Vector<D>| {
            let depth = Cells(&d).at(p).unwrap_or(0.0) * sign;
            Some(if inside(p) { depth } else { 0.0 })
        })))
    }

    /// The bed (the surface the mass lies on) and the thickness at `plan`.
    fn at(&self, ground: &Ground, plan: &Vector<D>) -> Option<(Real, Real)> {
        let z = Field::<D>::at(ground, plan)?;
        let t = self.thickness.at(plan).unwrap_or(0.0).max(0.0);
        Some((if self.cut_out { z - t } else { z }, t))
    }
}

/// Builds the site of a field case. Errors name the key, the file and the problem.
pub fn build<const D: usize>(case: &Case) -> Result<Site<D>, String> {
    let terrain = case.terrain.as_ref().expect("a field case");
    let release = case.release.as_ref().expect("a field case");
    let dx = case.resolution.dx;
    let ground = Ground::read(terrain)?;
    let mass = Mass::<D>::new(release, &ground)?;
    let (lo, hi) = ground.plan_box::<D>();
    let layers = case.boundary.layers.expect("resolved");
    let plan_points: Real = (0..D - 1).map(|a| ((hi[a] - lo[a]) / dx).floor()).product();
    let estimate = plan_points * (layers as Real + 1.0);
    if estimate > u32::MAX as Real {
        return Err(format!(
            "key `resolution.dx` = {dx}: gives about {estimate:.2e} terrain particles, expected at most {} (u32 indices)",
            u32::MAX
        ));
    }
    let (soil, release_volume, source_top) = fill(case, &ground, &mass, &lo, &hi);
    let bed = Bed { ground, mass };
    let walls = below(
        &bed,
        bed.normal_step(dx),
        &lo,
        &hi,
        dx,
        layers,
        case.boundary.condition,
    );
    if soil.is_empty() {
        return Err(format!(
            "key `release`: no soil particle at resolution.dx = {dx}: the release is nowhere \
             thicker than half a spacing, or it lies off the terrain"
        ));
    }
    let up = D - 1;
    let z_lo = walls
        .x
        .iter()
        .map(|x| x[up])
        .fold(Real::INFINITY, Real::min)
        - dx;
    let z_top = soil
        .x
        .iter()
        .map(|x| x[up])
        .fold(Real::NEG_INFINITY, Real::max);
    let (mut lo_box, mut hi_box) = (lo, hi);
    lo_box[up] = z_lo;
    hi_box[up] = z_top + (z_top - z_lo) + 2.0 * case.resolution.h_over_dx * dx;
    let grid = ground_grid(&bed.ground, &bed, &lo, &hi, dx);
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
    Ok(Site {
        soil,
        walls,
        bed,
        lo: lo_box,
        hi: hi_box,
        map,
    })
}

/// The soil: in each plan column the lattice levels from the bed up to the
/// top, at rest, with the case's initial stress (geostatic: `sigma_v = -rho
/// g (top - z)`, `sigma_h = K0 sigma_v`; or zero). Also returns the
/// thickness integrated over the lattice columns (the release's volume as
/// the lattice samples it) and the highest point of the top surface.
fn fill<const D: usize>(
    case: &Case,
    ground: &Ground,
    mass: &Mass<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
) -> (Soil<D>, Real, [Real; 3]) {
    let dx = case.resolution.dx;
    let m = &case.material;
    let particle_mass = m.density * dx.powi(D as i32);
    let k0 = case.initial_stress.k0.expect("resolved");
    let g = case.numerics.gravity;
    let up = D - 1;
    let mut soil = Soil::default();
    let mut volume = 0.0;
    let mut top_point = [0.0, 0.0, Real::NEG_INFINITY];
    plan_lattice(lo, hi, dx, |plan| {
        let Some((bed, t)) = mass.at(ground, &plan) else {
            return;
        };
        if t <= 0.0 {
            return;
        }
        let top = bed + t;
        volume += t * dx.powi(up as i32);
        if top > top_point[2] {
            top_point = [plan[0], if D == 3 { plan[1] } else { 0.0 }, top];
        }
        let mut level = (bed / dx - 0.5).ceil();
        while (level + 0.5) * dx < top {
            let mut x = plan;
            x[up] = (level + 0.5) * dx;
            let sigma = match case.initial_stress.state {
                InitialState::Geostatic => {
                    let sv = -m.density * g * (top - x[up]);
                    let mut s = Tensor3::from_diagonal_element(k0 * sv);
                    s[(up, up)] = sv;
                    s
                }
                InitialState::Zero => Tensor3::zeros(),
            };
            soil.push(x, m.density, particle_mass, sigma, 0);
            level += 1.0;
        }
    });
    (soil, volume, top_point)
}

/// The hazard maps' grid with the bed height in each cell: the DEM's own
/// grid, or cells of dx over the plan of a profile terrain (one row in 2D).
fn ground_grid<const D: usize>(
    ground: &Ground,
    bed: &impl Field<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    dx: Real,
) -> Raster {
    let mut grid = match ground {
        Ground::Dem(r) => r.clone(),
        Ground::Profile { .. } => {
            let ncols = ((hi[0] - lo[0]) / dx).floor().max(1.0) as usize;
            let nrows = if D == 3 {
                ((hi[1] - lo[1]) / dx).floor().max(1.0) as usize
            } else {
                1
            };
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
            grid.values[row * grid.ncols + col] = bed.at(&p).unwrap_or(Real::NAN);
        }
    }
    grid
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;

    /// A 2D slope with a release on it: the soil fills the release from the
    /// bed up (the particle count is the thickness over dx, column by
    /// column), the terrain particles lie under the bed, and nothing lies
    /// between them but the lattice's half spacing.
    #[test]
    fn release_on_a_profile_fills_from_the_bed_up() {
        let text = r#"
name = "t"
dimension = 2
[resolution]
dx = 0.5
[time]
end = 1.0
[material]
density = 2000.0
youngs_modulus = 1.0e6
poisson_ratio = 0.3
friction_angle = 30.0
viscosity_alpha = 0.1
[terrain]
profile = [[0.0, 20.0], [40.0, 0.0], [60.0, 0.0]]
[release]
thickness_profile = [[4.0, 3.0], [12.0, 3.0]]
"#;
        let case = Case::parse(text, "t.toml", Path::new("."), &[]).unwrap();
        let site = build::<2>(&case).unwrap();
        let ground = |x: Real| (20.0 - 0.5 * x).max(0.0);
        // 16 columns of 3 m: 6 levels each.
        assert_eq!(site.soil.len(), 16 * 6);
        for x in &site.soil.x {
            assert!(x[1] >= ground(x[0]) && x[1] < ground(x[0]) + 3.0, "{x:?}");
        }
        for x in &site.walls.x {
            assert!(x[1] < ground(x[0]), "{x:?}");
        }
        // The lowest soil particle of each column is within a spacing of the
        // highest terrain particle under it.
        for c in 8..24 {
            let xc = (c as Real + 0.5) * 0.5;
            let column = |xs: &[Vector<2>]| -> Vec<Real> {
                xs.iter()
                    .filter(|x| (x[0] - xc).abs() < 1e-9)
                    .map(|x| x[1])
                    .collect()
            };
            let lowest = column(&site.soil.x)
                .into_iter()
                .fold(Real::INFINITY, Real::min);
            let highest = column(&site.walls.x)
                .into_iter()
                .fold(Real::NEG_INFINITY, Real::max);
            assert!(
                (lowest - highest - 0.5).abs() < 1e-9,
                "{lowest} over {highest}"
            );
        }
        assert_eq!(site.map.source_top, [4.25, 0.0, ground(4.25) + 3.0]);
        assert!((site.map.release_volume - 16.0 * 0.5 * 3.0).abs() < 1e-9);
    }
}
