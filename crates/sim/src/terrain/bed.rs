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
use std::path::Path;
use talus_solver::space::{Real, Vector};

/// The terrain height over the plan.
pub enum Ground {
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
    pub ground: Ground,
    pub mass: Mass,
    /// The erodible layer's depth under the mass's bed (0 where there is
    /// none), where particles resolve it.
    pub erodible: Option<ErodibleDepth>,
    /// The depth of a layer taken by the growth rate (`erodible.growth_rate`):
    /// not under the bed but in it, the bed its top.
    thin: Option<ErodibleDepth>,
    dimension: std::marker::PhantomData<[(); D]>,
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
        let mass = Mass::new::<D>(release, &ground)?;
        let depth = match erodible {
            Some(e) => Some(erodible_depth::<D>(e, &ground)?),
            None => None,
        };
        let thin = erodible.is_some_and(|e| e.growth_rate.is_some());
        let (erodible, thin) = if thin { (None, depth) } else { (depth, None) };
        Ok(Bed {
            ground,
            mass,
            erodible,
            thin,
            dimension: std::marker::PhantomData,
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
        let d = self.erodible.as_ref().map_or(0.0, |e| e.at(plan).max(0.0));
        Some((bed - d, d))
    }

    /// The depth at `plan` of a layer taken by the growth rate (0 where
    /// there is none), m.
    pub fn thin_layer_at(&self, plan: &Vector<D>) -> Real {
        self.thin.as_ref().map_or(0.0, |e| e.at(plan).max(0.0))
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
pub struct Mass {
    pub thickness: Thickness,
    pub cut_out: bool,
}

/// The release's thickness over the plan, as data (so that the device's
/// terrain contact, `gpu::terrain`, evaluates the same bed).
pub enum Thickness {
    /// `release.thickness`: the value of the raster's cell (0 off it).
    Raster(Raster),
    /// `release.thickness_profile` along x, 0 outside it and, in 3D,
    /// outside the band `across` of y where given.
    Profile {
        table: Vec<[Real; 2]>,
        across: Option<[Real; 2]>,
    },
    /// `release.after`: how far the DEM (`before`) lies above the surface
    /// after the event (bilinear both, 0 where it does not or after has
    /// no data).
    After { before: Raster, after: Raster },
    /// `release.uniform_depth` (`raster` None) or `release.depth` (its
    /// cell's value times `scale`, +-1: a depth or an elevation change), `scale`
    /// itself for a uniform depth; inside the marked cells of `polygon`
    /// only, where given.
    Depth {
        raster: Option<Raster>,
        scale: Real,
        polygon: Option<Raster>,
    },
}

/// The erodible layer's depth over the plan (0 where there is none).
pub enum ErodibleDepth {
    /// `erodible.depth`: the value of the raster's cell.
    Raster(Raster),
    /// `erodible.depth_profile` along x.
    Profile(Vec<[Real; 2]>),
}

impl ErodibleDepth {
    fn at<const D: usize>(&self, plan: &Vector<D>) -> Real {
        match self {
            ErodibleDepth::Raster(d) => Cells(d).at(plan).unwrap_or(0.0),
            ErodibleDepth::Profile(table) => Table {
                points: table,
                axis: 0,
            }
            .at(plan)
            .unwrap_or(0.0),
        }
    }
}

/// The erodible layer's depth over the plan, from its raster (cells with
/// depth must lie on the terrain) or its profile.
fn erodible_depth<const D: usize>(e: &Erodible, ground: &Ground) -> Result<ErodibleDepth, String> {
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
        return Ok(ErodibleDepth::Raster(d));
    }
    let table = e
        .depth_profile
        .clone()
        .expect("validated: a depth or a profile");
    Ok(ErodibleDepth::Profile(table))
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

impl Mass {
    fn new<const D: usize>(r: &Release, ground: &Ground) -> Result<Mass, String> {
        let raster = |path: &Path, key: &str| -> Result<Raster, String> {
            let raster = read(path, key)?;
            inside_terrain::<D>(&raster, key, path, ground)?;
            Ok(raster)
        };
        let on_top = |thickness| Mass {
            thickness,
            cut_out: false,
        };
        let cut_out = |thickness| Mass {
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
            return Ok(on_top(Thickness::Raster(t)));
        }
        if let Some(table) = &r.thickness_profile {
            let (first, last) = (table[0][0], table[table.len() - 1][0]);
            let (lo, hi) = ground.plan_box::<D>();
            if first < lo[0] || last > hi[0] {
                return Err(format!(
                    "key `release.thickness_profile`: spans x = {first} to {last}, outside the terrain's {} to {}",
                    lo[0], hi[0]
                ));
            }
            return Ok(on_top(Thickness::Profile {
                table: table.clone(),
                across: r.across,
            }));
        }
        if let Some(path) = &r.after {
            let after = read(path, "release.after")?;
            let Ground::Dem(before) = ground else {
                unreachable!("validated: `after` needs a DEM")
            };
            return Ok(cut_out(Thickness::After {
                before: before.clone(),
                after,
            }));
        }
        let polygon = match &r.polygon {
            Some(path) => Some(raster(path, "release.polygon")?),
            None => None,
        };
        if let Some(depth) = r.uniform_depth {
            return Ok(cut_out(Thickness::Depth {
                raster: None,
                scale: depth,
                polygon,
            }));
        }
        let path = r.depth.as_ref().expect("validated: one kind of release");
        let d = raster(path, "release.depth")?;
        let finite = || d.values.iter().filter(|v| v.is_finite());
        let scale = if finite().all(|v| *v <= 0.0) {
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
        Ok(cut_out(Thickness::Depth {
            raster: Some(d),
            scale,
            polygon,
        }))
    }

    /// The bed (the surface the mass lies on) and the thickness at `plan`.
    fn at<const D: usize>(&self, ground: &Ground, plan: &Vector<D>) -> Option<(Real, Real)> {
        let z = Field::<D>::at(ground, plan)?;
        let t = self.thickness.at(plan).max(0.0);
        Some((if self.cut_out { z - t } else { z }, t))
    }
}

impl Thickness {
    /// The thickness at `plan` (0 where the release has none).
    fn at<const D: usize>(&self, plan: &Vector<D>) -> Real {
        match self {
            Thickness::Raster(t) => Cells(t).at(plan).unwrap_or(0.0),
            Thickness::Profile { table, across } => {
                let across_ok = across.is_none_or(|[y0, y1]| (y0..=y1).contains(&plan[1]));
                let along = Table {
                    points: table,
                    axis: 0,
                };
                if across_ok {
                    along.at(plan).unwrap_or(0.0)
                } else {
                    0.0
                }
            }
            Thickness::After { before, after } => Bilinear(before).at(plan).map_or(0.0, |b| {
                Bilinear(after)
                    .at(plan)
                    .map_or(0.0, |a: Real| (b - a).max(0.0))
            }),
            Thickness::Depth {
                raster,
                scale,
                polygon,
            } => {
                let inside = polygon
                    .as_ref()
                    .is_none_or(|poly| Cells(poly).at(plan).is_some_and(|v| v != 0.0));
                let depth = raster
                    .as_ref()
                    .map_or(1.0, |d| Cells(d).at(plan).unwrap_or(0.0));
                if inside { depth * scale } else { 0.0 }
            }
        }
    }
}
