//! The terrain surface of a field case and the release mass on it, over the
//! plan: the terrain height `z_t` (a DEM, or a profile with an optional
//! cross-section), the release's thickness `t`, and whether the mass is cut
//! out of the terrain (a depth below the DEM surface) or placed on it. The
//! bed, the surface the mass lies on, is `z_t - t` for a cut-out mass and
//! `z_t` otherwise. An erodible layer of depth `d` lies under the bed: the
//! terrain particles lie under the solid bed `bed - d` and the terrain
//! contact keeps the soil above it.

use super::field::{Bilinear, Cells, Field, Table, interpolate};
use super::raster::Raster;
use crate::case::site::{Erodible, MAX_HEIGHT, Release, Terrain};
use crate::space::{Real, Vector};
use std::path::Path;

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
    /// The erodible layer's depth under the mass's bed (0 where there is none).
    erodible: Option<Box<dyn Field<D>>>,
}

/// The solid bed: under the mass and under the erodible layer.
impl<const D: usize> Field<D> for Bed<D> {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        self.erodible_at(plan).map(|(base, _)| base)
    }
}

impl<const D: usize> Bed<D> {
    /// Reads the terrain and the release mass of a field case's keys.
    /// Errors name the key, the file and the problem.
    pub fn new(
        terrain: &Terrain,
        release: &Release,
        erodible: Option<&Erodible>,
    ) -> Result<Self, String> {
        let ground = Ground::read(terrain)?;
        let mass = Mass::new(release, &ground)?;
        let erodible = match erodible {
            Some(e) => Some(erodible_depth::<D>(e, &ground)?),
            None => None,
        };
        Ok(Bed {
            ground,
            mass,
            erodible,
        })
    }

    /// The step of the normals' central differences (see `scene::layer`).
    pub fn normal_step(&self, dx: Real) -> Real {
        self.ground.normal_step(dx)
    }

    /// The terrain's plan box `[lo, hi]` (axes before the last).
    pub fn plan_box(&self) -> (Vector<D>, Vector<D>) {
        self.ground.plan_box::<D>()
    }

    /// The bed height and the release's thickness at `plan`, None off the
    /// terrain (the bed: the top of the erodible layer where there is one).
    pub fn release_at(&self, plan: &Vector<D>) -> Option<(Real, Real)> {
        self.mass.at(&self.ground, plan)
    }

    /// The erodible layer's base (the solid bed) and its depth at `plan`
    /// (0 where there is none), None off the terrain.
    pub fn erodible_at(&self, plan: &Vector<D>) -> Option<(Real, Real)> {
        let (bed, _) = self.release_at(plan)?;
        let d = self
            .erodible
            .as_ref()
            .map_or(0.0, |e| e.at(plan).unwrap_or(0.0).max(0.0));
        Some((bed - d, d))
    }

    /// The terrain's DEM, None for a profile terrain.
    pub fn dem(&self) -> Option<&Raster> {
        match &self.ground {
            Ground::Dem(r) => Some(r),
            Ground::Profile { .. } => None,
        }
    }
}

/// The release: its thickness over the plan (0 where there is none), and
/// whether it is cut out of the terrain (a depth below the DEM surface) or
/// placed on it.
struct Mass<const D: usize> {
    thickness: Box<dyn Field<D>>,
    cut_out: bool,
}

/// The erodible layer's depth over the plan, from its raster (cells with
/// depth must lie on the terrain) or its profile.
fn erodible_depth<const D: usize>(
    e: &Erodible,
    ground: &Ground,
) -> Result<Box<dyn Field<D>>, String> {
    if let Some(path) = &e.depth {
        let key = "erodible.depth";
        let d = read(path, key)?;
        inside_terrain::<D>(&d, key, path, ground)?;
        if d.values.iter().any(|v| *v < 0.0) {
            return Err(format!(
                "key `{key}`: {}: negative depth, expected values >= 0",
                path.display()
            ));
        }
        return Ok(Box::new(move |p: &Vector<D>| {
            Some(Cells(&d).at(p).unwrap_or(0.0))
        }));
    }
    let table = e
        .depth_profile
        .clone()
        .expect("validated: a depth or a profile");
    Ok(Box::new(move |p: &Vector<D>| {
        Table {
            points: &table,
            axis: 0,
        }
        .at(p)
        .or(Some(0.0))
    }))
}

/// Reads the raster of `key`; heights, thicknesses and depths (every raster
/// but a polygon's marks) must lie within `MAX_HEIGHT` of zero.
fn read(path: &Path, key: &str) -> Result<Raster, String> {
    let raster = Raster::read(path).map_err(|e| format!("key `{key}`: {e}"))?;
    let outside = raster.values.iter().find(|v| v.abs() > MAX_HEIGHT);
    if let (Some(v), false) = (outside, key == "release.polygon") {
        return Err(format!(
            "key `{key}`: {}: a value of {v} m, expected heights within +-{MAX_HEIGHT:e} m",
            path.display()
        ));
    }
    Ok(raster)
}

/// Refuses a release raster with mass (a value other than 0) where the
/// terrain has none, telling cells off the terrain from cells over the
/// DEM's no-data cells (a DEM with holes under the release).
fn inside_terrain<const D: usize>(
    r: &Raster,
    key: &str,
    path: &Path,
    ground: &Ground,
) -> Result<(), String> {
    let (mut outside, mut holes) = (0usize, 0usize);
    for row in 0..r.nrows {
        for col in 0..r.ncols {
            let v = r.get(row, col);
            let (x, y) = r.centre(row, col);
            let mut p = Vector::<D>::zeros();
            (p[0], p[1]) = (x, y);
            if v.is_finite() && v != 0.0 && Field::<D>::at(ground, &p).is_none() {
                match ground {
                    Ground::Dem(dem) if dem.cell_of(x, y).is_some() => holes += 1,
                    _ => outside += 1,
                }
            }
        }
    }
    if holes > 0 {
        return Err(format!(
            "key `terrain.dem`: no-data cells under the release: {holes} cells with mass of \
             `{key}` ({}) lie over cells of the DEM without a height (or next to them); \
             expected heights wherever the release has mass",
            path.display()
        ));
    }
    if outside > 0 {
        return Err(format!(
            "key `{key}`: {}: {outside} cells with mass lie outside the terrain",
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
