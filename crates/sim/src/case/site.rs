//! The keys of a field case: the terrain (a DEM, or a longitudinal profile
//! with a cross-section) and the release mass on it. `scene::field` builds
//! the particles from them.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use talus_solver::space::Real;

/// The ground: a DEM (3D) or a profile (2D; 3D with a cross-section).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Terrain {
    /// DEM file, ESRI ASCII grid (`.asc`) or GeoTIFF (`.tif`, `.tiff`):
    /// heights in m over map coordinates in m, z up (3D only).
    #[serde(default)]
    pub dem: Option<PathBuf>,
    /// Longitudinal profile `[[x, z], ...]`, x increasing, m: the height along x.
    #[serde(default)]
    pub profile: Option<Vec<[Real; 2]>>,
    /// 3D profile terrains: the height added across y, `[[y, dz], ...]`, y
    /// increasing (its y range is the terrain's width).
    #[serde(default)]
    pub cross_section: Option<Vec<[Real; 2]>>,
}

/// The mass released at t = 0, between the surface it slides on (the bed)
/// and its top. Exactly one of `thickness`, `thickness_profile`, `depth`,
/// `uniform_depth`, `after`.
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Release {
    /// Raster of the mass's vertical thickness, m, placed on the terrain.
    #[serde(default)]
    pub thickness: Option<PathBuf>,
    /// Profile terrains: the vertical thickness along x, `[[x, t], ...]`, m,
    /// placed on the terrain.
    #[serde(default)]
    pub thickness_profile: Option<Vec<[Real; 2]>>,
    /// Raster of the depth of the mass below the terrain's surface, m (the
    /// mass is cut out of the DEM). A raster of elevation change (every value
    /// <= 0, as from a post- minus pre-event DEM) is read as minus the depth.
    #[serde(default)]
    pub depth: Option<PathBuf>,
    /// A depth below the terrain's surface, m, the same inside all of `polygon`.
    #[serde(default)]
    pub uniform_depth: Option<Real>,
    /// Raster marking the source: cells with a value other than 0 or no
    /// data. Required with `uniform_depth`; with `depth`, it masks the depth.
    #[serde(default)]
    pub polygon: Option<PathBuf>,
    /// DEM after the failure: the mass is where the terrain's DEM lies above it.
    #[serde(default)]
    pub after: Option<PathBuf>,
    /// 3D profile terrains: the release's extent across y, `[y0, y1]`, m
    /// (the whole cross-section when absent).
    #[serde(default)]
    pub across: Option<[Real; 2]>,
}

/// An erodible layer under the terrain's surface (`[erodible]`): its depth
/// below the surface (exactly one of `depth`, `depth_profile`), filled with
/// soil particles of its own material (the case's, with the keys given
/// here) at rest (`stress`), which the flow mobilises through
/// the material law and the contact; the terrain's particles lie under it.
/// With `growth_rate` the layer is not filled: the flow takes it at the
/// empirical rate (`entrainment`), for layers thinner than the particles
/// resolve.
#[derive(Clone, Debug, Serialize, Deserialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Erodible {
    /// Raster of the layer's vertical depth below the DEM's surface, m
    /// (>= 0; no data: none).
    #[serde(default)]
    pub depth: Option<PathBuf>,
    /// Profile terrains: the depth along x, `[[x, d], ...]`, m (across the
    /// whole cross-section in 3D).
    #[serde(default)]
    pub depth_profile: Option<Vec<[Real; 2]>>,
    /// Tank cases: a layer of this thickness (m) on the whole floor, the
    /// column standing on it (with `growth_rate`: the layer's depth under
    /// the floor, which the flow takes at the growth rate).
    #[serde(default)]
    pub thickness: Option<Real>,
    /// The layer's bulk density, kg/m^3 (default: `material.density`).
    #[serde(default)]
    pub density: Option<Real>,
    /// Its friction angle, degrees (default: `material.friction_angle`).
    #[serde(default)]
    pub friction_angle: Option<Real>,
    /// Its cohesion, Pa (default: `material.cohesion`).
    #[serde(default)]
    pub cohesion: Option<Real>,
    /// The growth rate `E_s` of Hungr & Evans (2004) and McDougall & Hungr
    /// (2005), 1/m: the layer is eroded at `E_s h |v|` under the flow and
    /// its material joins the flow as new particles (`entrainment`)
    /// instead of being filled with particles at t = 0.
    #[serde(default)]
    pub growth_rate: Option<Real>,
    /// The stress the layer's particles are built with (`LayerStress`).
    #[serde(default)]
    pub stress: LayerStress,
}

/// The stress a layer in particles starts from (`erodible.stress`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LayerStress {
    /// At rest on its slope (`scene::rest`): the shear and normal
    /// stress of the slope's equilibrium, and the stresses along and across
    /// it furthest inside the material's cone, so that a layer holds up to
    /// the friction angle (docs/PHYSICS.md, "The layer talus builds").
    #[default]
    Rest,
    /// The case's `[initial_stress]`, as the mass above it (geostatic about
    /// the vertical, with no shear: on a slope it must yield to carry its
    /// own weight).
    InitialStress,
}

impl Erodible {
    pub(crate) fn resolve(&mut self, dir: &Path) {
        resolve(&mut self.depth, dir);
    }

    pub(crate) fn validate(&self, terrain: &Terrain, dimension: usize) -> Result<(), String> {
        if self.thickness.is_some() {
            return Err(
                "key `erodible.thickness`: only for a tank case (on a terrain give \
                 `erodible.depth` or `erodible.depth_profile`)"
                    .into(),
            );
        }
        match (&self.depth, &self.depth_profile) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(
                    "key `erodible`: expected exactly one of `depth` (a raster) and \
                     `depth_profile` ([[x, d], ...])"
                        .into(),
                );
            }
            (Some(_), None) if terrain.dem.is_none() || dimension != 3 => {
                return Err(
                    "key `erodible.depth`: a raster needs a DEM terrain (on a profile give \
                     `erodible.depth_profile`)"
                        .into(),
                );
            }
            (None, Some(p)) => {
                increasing("erodible.depth_profile", p)?;
                if p.iter().any(|q| q[1] < 0.0) {
                    return Err("key `erodible.depth_profile`: expected depths >= 0".into());
                }
                if terrain.profile.is_none() {
                    return Err("key `erodible.depth_profile`: needs `terrain.profile`".into());
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// A tank case's layer: its thickness on the floor, m.
    pub(crate) fn validate_tank(&self) -> Result<Real, String> {
        if self.depth.is_some() || self.depth_profile.is_some() {
            return Err(
                "key `erodible.depth`: only for a field case (in a tank give \
                        `erodible.thickness`, a layer on the floor)"
                    .into(),
            );
        }
        self.thickness.ok_or_else(|| {
            "key `erodible.thickness`: missing, expected the layer's thickness on the \
             tank's floor in m"
                .into()
        })
    }

    /// The layer's material: `base` with the keys given here.
    pub fn material(
        &self,
        base: &talus_solver::material::MaterialParams,
    ) -> talus_solver::material::MaterialParams {
        let mut m = base.clone();
        m.density = self.density.unwrap_or(m.density);
        if let Some(phi) = self.friction_angle {
            // Its own angle, not the case's velocity-weakening law.
            m.friction_angle = phi;
            m.friction_law = None;
        }
        m.cohesion = self.cohesion.unwrap_or(m.cohesion);
        m
    }
}

impl Terrain {
    /// Paths relative to the case file's folder.
    pub(crate) fn resolve(&mut self, dir: &Path) {
        resolve(&mut self.dem, dir);
    }

    pub(crate) fn validate(&self, dimension: usize) -> Result<(), String> {
        match (&self.dem, &self.profile) {
            (Some(_), Some(_)) => {
                return Err(
                    "key `terrain.dem`: given with `terrain.profile`, expected one of them".into(),
                );
            }
            (None, None) => {
                return Err(
                    "key `terrain`: expected `dem` (a DEM file) or `profile` ([[x, z], ...])"
                        .into(),
                );
            }
            (Some(_), None) if dimension != 3 => {
                return Err(
                    "key `terrain.dem`: a DEM needs dimension = 3 (in 2D give `terrain.profile`)"
                        .into(),
                );
            }
            _ => {}
        }
        if let Some(p) = &self.profile {
            increasing("terrain.profile", p)?;
        }
        match (&self.profile, &self.cross_section, dimension) {
            (Some(_), None, 3) => Err(
                "key `terrain.cross_section`: missing, expected [[y, dz], ...] (the valley across y) for a 3D profile terrain".into(),
            ),
            (_, Some(_), 2) => Err("key `terrain.cross_section`: only for dimension = 3".into()),
            (None, Some(_), _) => {
                Err("key `terrain.cross_section`: only with `terrain.profile`".into())
            }
            (_, Some(c), _) => increasing("terrain.cross_section", c),
            _ => Ok(()),
        }
    }
}

impl Release {
    pub(crate) fn resolve(&mut self, dir: &Path) {
        for p in [
            &mut self.thickness,
            &mut self.depth,
            &mut self.polygon,
            &mut self.after,
        ] {
            resolve(p, dir);
        }
    }

    pub(crate) fn validate(&self, terrain: &Terrain, dimension: usize) -> Result<(), String> {
        let given: Vec<&str> = [
            ("thickness", self.thickness.is_some()),
            ("thickness_profile", self.thickness_profile.is_some()),
            ("depth", self.depth.is_some()),
            ("uniform_depth", self.uniform_depth.is_some()),
            ("after", self.after.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, g)| g.then_some(k))
        .collect();
        if given.len() != 1 {
            return Err(format!(
                "key `release`: expected exactly one of `thickness`, `thickness_profile`, `depth`, \
                 `uniform_depth`, `after`; got {}",
                if given.is_empty() {
                    "none".to_string()
                } else {
                    given.join(", ")
                }
            ));
        }
        let rasters = self.thickness.is_some()
            || self.depth.is_some()
            || self.polygon.is_some()
            || self.after.is_some();
        if rasters && dimension != 3 {
            return Err(format!(
                "key `release.{}`: a raster needs dimension = 3 (in 2D give `release.thickness_profile`)",
                given[0]
            ));
        }
        if self.uniform_depth.is_some() && self.polygon.is_none() {
            return Err("key `release.polygon`: missing, expected the raster of the source for `release.uniform_depth`".into());
        }
        if self.polygon.is_some() && !(self.depth.is_some() || self.uniform_depth.is_some()) {
            return Err(
                "key `release.polygon`: only with `release.depth` or `release.uniform_depth`"
                    .into(),
            );
        }
        if self.after.is_some() && terrain.dem.is_none() {
            return Err("key `release.after`: needs `terrain.dem` (the DEM before)".into());
        }
        if let Some(d) = self.uniform_depth
            && !(d > 0.0 && d.is_finite())
        {
            return Err(format!(
                "key `release.uniform_depth` = {d}: expected a number > 0"
            ));
        }
        if let Some(t) = &self.thickness_profile {
            increasing("release.thickness_profile", t)?;
            if t.iter().any(|p| p[1] < 0.0) {
                return Err("key `release.thickness_profile`: expected thicknesses >= 0".into());
            }
            if terrain.profile.is_none() {
                return Err("key `release.thickness_profile`: needs `terrain.profile`".into());
            }
        }
        match (self.across, dimension, &terrain.profile) {
            (Some(_), 3, Some(_)) => {}
            (Some(_), _, _) => {
                return Err("key `release.across`: only for a 3D profile terrain".into());
            }
            _ => {}
        }
        if let Some([y0, y1]) = self.across
            && y1.partial_cmp(&y0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(format!(
                "key `release.across` = [{y0}, {y1}]: expected [y0, y1] with y1 > y0"
            ));
        }
        Ok(())
    }
}

fn resolve(path: &mut Option<PathBuf>, dir: &Path) {
    if let Some(p) = path
        && p.is_relative()
    {
        *p = dir.join(&*p);
    }
}

/// A table `[[s, value], ...]` with at least two points, s strictly increasing.
fn increasing(key: &str, points: &[[Real; 2]]) -> Result<(), String> {
    if points.len() < 2 {
        return Err(format!(
            "key `{key}`: expected at least two points [[s, value], ...]"
        ));
    }
    if let Some(k) = (1..points.len())
        .find(|&k| points[k][0].partial_cmp(&points[k - 1][0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(format!(
            "key `{key}`: point {k} at {} does not follow {}: expected increasing positions",
            points[k][0],
            points[k - 1][0]
        ));
    }
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(format!("key `{key}`: expected finite numbers"));
    }
    if let Some(p) = points
        .iter()
        .find(|p| p[0].abs() > MAX_COORDINATE || p[1].abs() > MAX_HEIGHT)
    {
        return Err(format!(
            "key `{key}`: point [{}, {}]: expected positions within +-{MAX_COORDINATE:e} m \
             and heights within +-{MAX_HEIGHT:e} m",
            p[0], p[1]
        ));
    }
    Ok(())
}

/// The largest terrain height, release thickness or depth a case may give,
/// m: beyond it the lattice of spacing dx cannot be resolved in f64 (a height
/// of 9e18 m made the terrain layer loop without end).
pub const MAX_HEIGHT: Real = 1.0e5;

/// The largest map coordinate a case may give, m (UTM and state-plane
/// coordinates are below 1e7 m).
pub const MAX_COORDINATE: Real = 1.0e9;

/// A polygon with values of basal parameters inside it
/// (`[[boundary.friction_zones]]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrictionZone {
    /// GeoJSON (`.geojson`, `.json`) or a CSV of `x,y` vertices, in the
    /// DEM's map coordinates.
    pub polygon: PathBuf,
    /// Parameter name to value, e.g. `mu = 0.3`.
    #[serde(flatten)]
    pub values: BTreeMap<String, Real>,
}
