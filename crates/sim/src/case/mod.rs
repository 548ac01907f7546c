//! Case files: the TOML schema, `--set` overrides, validation with errors that
//! name the file, the key and what was expected.
//!
//! Every key is documented in `docs/case-reference.md`.

pub mod site;

use serde::{Deserialize, Serialize};
use site::FrictionZone;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use talus_solver::boundary::{WallCondition, WallPressure};
use talus_solver::dissipation::Dissipation;
use talus_solver::friction_law::FrictionLaw;
use talus_solver::kernel::KernelKind;
use talus_solver::material::{DpFit, DruckerPrager, MaterialParams, MuI};
use talus_solver::particles::check_count;
use talus_solver::physics::ArtificialStress;
use talus_solver::space::{Real, Vector};

/// A bad case: one line naming the file, the key and what was expected.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct CaseError {
    pub file: String,
    pub message: String,
}

/// A case, validated: every key in range, every default resolved. What it
/// sets up is `Case::setup`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name; the default output folder is `out/<name>/`.
    pub name: String,
    /// 2 (plane strain in the x-z plane) or 3.
    pub dimension: usize,
    pub resolution: Resolution,
    pub time: TimeSettings,
    #[serde(default)]
    pub numerics: Numerics,
    pub material: MaterialParams,
    /// A tank case: the soil column ... (`setup`)
    #[serde(default)]
    column: Option<Column>,
    /// ... and its tank.
    #[serde(default)]
    domain: Option<Domain>,
    /// A field case: the terrain ...
    #[serde(default)]
    terrain: Option<site::Terrain>,
    /// ... and the mass released on it; an erodible layer under its surface.
    #[serde(default)]
    release: Option<site::Release>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    erodible: Option<site::Erodible>,
    #[serde(default)]
    pub boundary: BoundarySettings,
    /// Dissipation terms beside the material's viscosity (`dissipation`).
    #[serde(default)]
    pub dissipation: Dissipation,
    #[serde(default)]
    pub initial_stress: InitialStress,
    /// Parameter changes at given times, applied in time order.
    #[serde(default)]
    pub stages: Vec<Stage>,
    #[serde(default)]
    pub output: OutputSettings,
    #[serde(default)]
    pub checkpoint: CheckpointSettings,
    /// Measured data to compare the final state with.
    #[serde(default)]
    pub reference: Option<Reference>,
}

/// What a case sets up, one kind or the other (the file's `[column]` and
/// `[domain]`, or `[terrain]` and `[release]`; validation refuses any other
/// combination, naming the keys).
#[derive(Clone, Copy, Debug)]
pub enum Setup<'a> {
    /// A soil column in a tank: the laboratory collapses.
    Tank {
        column: &'a Column,
        domain: &'a Domain,
    },
    /// A mass released on real terrain.
    Field {
        terrain: &'a site::Terrain,
        release: &'a site::Release,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Initial particle spacing, m.
    pub dx: Real,
    /// Smoothing length over particle spacing, h/dx.
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: Real,
}

/// The default h/dx, chosen by the Bui et al. 2008 validation (docs/validation.md).
pub fn default_h_over_dx() -> Real {
    1.2
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSettings {
    /// Simulated time to reach, s.
    pub end: Real,
    /// Courant number C of `dt <= C h/(c_s + |v|)`.
    #[serde(default = "default_cfl")]
    pub cfl: Real,
    /// Factor C_f of `dt <= C_f sqrt(h/|a|)`.
    #[serde(default = "default_force_factor")]
    pub force_factor: Real,
    /// Interval between frames and rows of series.csv, s.
    #[serde(default = "default_output_interval")]
    pub output_interval: Real,
    /// The most time steps a run may take, estimated at `check` from the
    /// time step at rest: a case that would take more is refused (raise it
    /// when that is meant).
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// The most frames (and rows of series.csv) a run may write,
    /// `time.end / time.output_interval`: a case that would write more is
    /// refused (raise it when that is meant).
    #[serde(default = "default_max_frames")]
    pub max_frames: u64,
}

fn default_max_steps() -> u64 {
    100_000_000
}
fn default_max_frames() -> u64 {
    10_000
}

fn default_cfl() -> Real {
    0.2
}
fn default_force_factor() -> Real {
    0.25
}
fn default_output_interval() -> Real {
    0.05
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    #[serde(default)]
    pub kernel: KernelKind,
    #[serde(default)]
    pub artificial_stress: ArtificialStress,
    /// Drucker-Prager fit (plane_strain, plane_strain_non_associated,
    /// compression_cone); plane_strain in 2D and compression_cone in 3D when absent.
    #[serde(default)]
    pub dp_fit: Option<DpFit>,
    /// Gravitational acceleration, m/s^2 (along -z on a level floor).
    #[serde(default = "default_gravity")]
    pub gravity: Real,
    /// Inclination of the floor, degrees: the frame tilts with it (x runs
    /// downslope along the floor, z normal to it), see `Case::gravity`.
    #[serde(default)]
    pub slope_angle: Real,
    /// Floor of a particle's density as a fraction of its material's bulk
    /// density. The continuity equation lets the density of a particle that
    /// loses its neighbours (spray, a sheet one particle thick) fall without
    /// bound, to zero and below; a granular mass cannot dilate past its
    /// loosest packing. Reached in field cases only, never in the
    /// laboratory cases (where densities stay within a few per cent).
    #[serde(default = "default_min_density_ratio")]
    pub min_density_ratio: Real,
    /// Whether the stress of a particle with no soil neighbour relaxes to
    /// zero (`physics::Model::relax_isolated`).
    #[serde(default)]
    pub relax_isolated_stress: bool,
}

fn default_min_density_ratio() -> Real {
    0.5
}

fn default_gravity() -> Real {
    9.81
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            kernel: KernelKind::default(),
            artificial_stress: ArtificialStress::default(),
            dp_fit: None,
            gravity: default_gravity(),
            slope_angle: 0.0,
            min_density_ratio: default_min_density_ratio(),
            relax_isolated_stress: false,
        }
    }
}

/// A rectangular soil column with its left face on the wall at x = 0 and its
/// base on the floor at z = 0.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Column {
    pub length: Real,
    pub height: Real,
    /// Extent along y (3D only).
    #[serde(default)]
    pub width: Option<Real>,
}

/// The tank: floor from x = 0 to `length` with walls at both ends (and at
/// y = 0 and y = width in 3D), `height` tall.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub length: Real,
    /// Wall height, m; the column height when absent.
    #[serde(default)]
    pub height: Option<Real>,
    /// Tank width along y (3D only); the column width when absent.
    #[serde(default)]
    pub width: Option<Real>,
    /// Periodic along x over `[0, length)`: no end walls, and the column
    /// must span the whole length (uniform layers, e.g. steady flow on an incline).
    #[serde(default)]
    pub periodic: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BoundarySettings {
    /// Velocity condition of the floor and end walls.
    #[serde(default)]
    pub condition: WallCondition,
    /// Condition of the side walls at y = 0 and y = width (3D); `condition` when absent.
    #[serde(default)]
    pub side_walls: Option<WallCondition>,
    /// Layers of boundary particles; enough to fill the kernel support when absent.
    #[serde(default)]
    pub layers: Option<usize>,
    /// The friction law of walls with `condition = "friction"`.
    #[serde(default)]
    pub friction: Option<FrictionLaw>,
    /// Rasters of the basal law's parameters over the map, by parameter
    /// name (`terrain::friction_map`; a DEM terrain).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub friction_maps: BTreeMap<String, PathBuf>,
    /// Polygons with values of the basal law's parameters, later ones over
    /// earlier ones (`terrain::friction_map`; a DEM terrain).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub friction_zones: Vec<FrictionZone>,
    /// The pressure of the wall images besides the particle's own stress.
    #[serde(default)]
    pub wall_pressure: WallPressure,
    /// The time over which the normal load that basal friction acts on
    /// follows the friction walls' push, s (`boundary::friction`); two
    /// P-wave crossings of the thickest initial soil column when absent.
    #[serde(default)]
    pub load_time: Option<Real>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// `sigma_v = -rho g depth`, `sigma_h = K0 sigma_v`.
    #[default]
    Geostatic,
    Zero,
}

#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialStress {
    #[serde(default)]
    pub state: InitialState,
    /// Lateral earth pressure coefficient; Jaky's `1 - sin(phi)` when absent.
    #[serde(default)]
    pub k0: Option<Real>,
}

/// A change of material parameters at `time`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub time: Real,
    pub youngs_modulus: Option<Real>,
    pub poisson_ratio: Option<Real>,
    pub friction_angle: Option<Real>,
    pub cohesion: Option<Real>,
    pub dilatancy_angle: Option<Real>,
    pub viscosity_alpha: Option<Real>,
    pub kinematic_viscosity: Option<Real>,
    /// The pore pressure ratio r_u of the basal law (`boundary.friction`,
    /// everywhere on the map) and of the material's own friction law, from
    /// this stage on: the pore pressure that builds up or drains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pore_pressure_ratio: Option<Real>,
}

impl Stage {
    /// The material after this stage's changes.
    pub fn apply(&self, m: &MaterialParams) -> MaterialParams {
        MaterialParams {
            density: m.density,
            youngs_modulus: self.youngs_modulus.unwrap_or(m.youngs_modulus),
            poisson_ratio: self.poisson_ratio.unwrap_or(m.poisson_ratio),
            friction_angle: self.friction_angle.unwrap_or(m.friction_angle),
            cohesion: self.cohesion.unwrap_or(m.cohesion),
            dilatancy_angle: self.dilatancy_angle.unwrap_or(m.dilatancy_angle),
            viscosity_alpha: self.viscosity_alpha.or(m.viscosity_alpha),
            kinematic_viscosity: self.kinematic_viscosity.or(m.kinematic_viscosity),
            mu_i: m.mu_i.clone(),
            friction_law: match (m.friction_law, self.pore_pressure_ratio) {
                (Some(law), Some(r)) => Some(law.with_pore_pressure_ratio(r)),
                (law, _) => law,
            },
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FrameFormat {
    #[default]
    Vtu,
    Csv,
    Both,
    None,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    #[serde(default)]
    pub frames: FrameFormat,
    /// Times at which the free-surface profile goes into `profiles.csv`, s.
    #[serde(default)]
    pub profile_times: Vec<Real>,
    /// Times at which the velocity field on the mid-plane goes into
    /// `field_<t>.csv` and `field_<t>.png`, s.
    #[serde(default)]
    pub field_times: Vec<Real>,
    /// Field cases: the flow depth above which a cell counts as reached (and
    /// as deposit at the end), m.
    #[serde(default = "default_depth_threshold")]
    pub depth_threshold: Real,
    /// The mean speed below which the flow counts as at rest (and a particle
    /// as not moving in `series.csv`), m/s.
    #[serde(default = "default_rest_speed")]
    pub rest_speed: Real,
    /// Field cases: points whose arrival time, maximum depth and speed go
    /// into summary.json.
    #[serde(default)]
    pub gauges: Vec<Gauge>,
    /// Draw `animation.gif` from the frames at the end of the run (`talus
    /// animate` draws it for any finished run).
    #[serde(default = "default_animation")]
    pub animation: bool,
}

/// A named point of the map (x, y in the terrain's coordinates; y ignored in 2D).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    pub name: String,
    pub x: Real,
    #[serde(default)]
    pub y: Real,
}

fn default_depth_threshold() -> Real {
    0.5
}
fn default_rest_speed() -> Real {
    0.1
}
fn default_animation() -> bool {
    true
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            frames: FrameFormat::default(),
            profile_times: Vec::new(),
            field_times: Vec::new(),
            depth_threshold: default_depth_threshold(),
            rest_speed: default_rest_speed(),
            gauges: Vec::new(),
            animation: default_animation(),
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointSettings {
    /// Wall-clock seconds between checkpoints (one is also written at the end
    /// and when a run is interrupted or diverges).
    #[serde(default = "default_checkpoint_interval")]
    pub interval: Real,
}

fn default_checkpoint_interval() -> Real {
    300.0
}

impl Default for CheckpointSettings {
    fn default() -> Self {
        Self {
            interval: default_checkpoint_interval(),
        }
    }
}

/// Measured final state (x, z in metres, no header), paths relative to the case file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Final free surface.
    #[serde(default)]
    pub surface: Option<PathBuf>,
    /// Boundary of the region that moved.
    #[serde(default)]
    pub failure: Option<PathBuf>,
    /// Displacement above which a particle counts as moved, m.
    #[serde(default = "default_moved_threshold")]
    pub moved_threshold: Real,
}

fn default_moved_threshold() -> Real {
    0.002
}

impl Case {
    /// Gravity in the case's frame. The floor is inclined by theta =
    /// `numerics.slope_angle` and the frame with it (x downslope along the
    /// floor, z normal to it): `g = |g| (sin theta, 0, -cos theta)`.
    pub fn gravity<const D: usize>(&self) -> Vector<D> {
        let theta = self.numerics.slope_angle.to_radians();
        let mut g = Vector::<D>::zeros();
        g[0] = self.numerics.gravity * theta.sin();
        g[D - 1] = -self.numerics.gravity * theta.cos();
        g
    }

    /// What the case sets up.
    pub fn setup(&self) -> Setup<'_> {
        self.kind().expect("validated: a tank or a field case")
    }

    /// The kind of case its keys give, or what is wrong with them.
    fn kind(&self) -> Result<Setup<'_>, String> {
        match (&self.column, &self.domain, &self.terrain, &self.release) {
            (Some(column), Some(domain), None, None) => Ok(Setup::Tank { column, domain }),
            (None, None, Some(terrain), Some(release)) => Ok(Setup::Field { terrain, release }),
            _ => Err(
                "expected either [column] and [domain] (a soil column in a tank) or \
                 [terrain] and [release] (a field case), and not both"
                    .into(),
            ),
        }
    }

    /// The period along x of a periodic domain.
    pub fn period(&self) -> Option<Real> {
        match self.setup() {
            Setup::Tank { domain, .. } => domain.periodic.then_some(domain.length),
            Setup::Field { .. } => None,
        }
    }

    /// Times at which the run must stop exactly for an output, sorted.
    pub fn output_stops(&self) -> Vec<Real> {
        let mut t: Vec<Real> = self
            .output
            .profile_times
            .iter()
            .chain(&self.output.field_times)
            .copied()
            .collect();
        t.sort_by(Real::total_cmp);
        t.dedup();
        t
    }

    /// The case as a case file (every default written out, paths as
    /// resolved): loading it gives this case again.
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("case {}: cannot write as TOML: {e}", self.name))
    }

    /// Reads, overrides (`KEY=VALUE` by dotted path), parses, resolves and
    /// validates a case file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.display().to_string(),
            message: format!("cannot read: {e}"),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, &path.display().to_string(), dir, overrides)
    }

    /// As `load`, from the text of a case; `file` names it in errors and
    /// `dir` resolves its relative paths.
    pub fn parse(
        text: &str,
        file: &str,
        dir: &Path,
        overrides: &[String],
    ) -> Result<Case, CaseError> {
        let err = |message: String| CaseError {
            file: file.to_string(),
            message,
        };
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map(|s| text[..s.start].lines().count().max(1))
                .unwrap_or(0);
            err(format!(
                "line {line}: malformed TOML: {}",
                one_line(e.message())
            ))
        })?;
        for o in overrides {
            apply_override(&mut table, o).map_err(|m| err(format!("--set {o}: {m}")))?;
        }
        let mut case: Case =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let key = e.path().to_string();
                let inner = one_line(&e.into_inner().to_string());
                if key == "." {
                    err(inner)
                } else {
                    err(format!("key `{key}`: {inner}"))
                }
            })?;
        case.validate().map_err(err)?;
        case.resolve(dir);
        case.check_reference().map_err(err)?;
        Ok(case)
    }

    /// The reference files are readable and hold at least two points, before
    /// a run that would compare with them only at its end.
    fn check_reference(&self) -> Result<(), String> {
        let Some(r) = &self.reference else {
            return Ok(());
        };
        for (key, path) in [("surface", &r.surface), ("failure", &r.failure)] {
            if let Some(p) = path {
                talus_solver::measure::read_points(p)
                    .map_err(|e| format!("key `reference.{key}`: {e}"))?;
            }
        }
        Ok(())
    }

    /// Checks a case that did not come from a case file (a checkpoint's)
    /// as a case file is checked; `file` names where it came from.
    pub fn revalidate(&self, file: &str) -> Result<(), CaseError> {
        self.validate().map_err(|message| CaseError {
            file: file.to_string(),
            message,
        })
    }

    /// Fills every default that depends on other keys, so that the summary
    /// records exactly what ran.
    fn resolve(&mut self, case_dir: &Path) {
        self.numerics
            .dp_fit
            .get_or_insert(DpFit::default_for(self.dimension));
        let support = 2.0 * self.resolution.h_over_dx;
        self.boundary
            .layers
            .get_or_insert((support - 1e-9).ceil() as usize);
        if let (Some(column), Some(domain)) = (&self.column, &mut self.domain) {
            // A resolved layer raises the column; a growth rate's lies under the floor.
            let layer = self.erodible.as_ref().filter(|e| e.growth_rate.is_none());
            let layer = layer.and_then(|e| e.thickness);
            domain
                .height
                .get_or_insert(column.height + layer.unwrap_or(0.0));
            if self.dimension == 3 {
                let c = self.boundary.condition;
                self.boundary.side_walls.get_or_insert(c);
                domain.width.get_or_insert(column.width.unwrap_or(0.0));
            }
        }
        if let Some(t) = &mut self.terrain {
            t.resolve(case_dir);
        }
        if let Some(r) = &mut self.release {
            r.resolve(case_dir);
        }
        if let Some(e) = &mut self.erodible {
            e.resolve(case_dir);
        }
        let b = &mut self.boundary;
        let paths = b.friction_maps.values_mut();
        for p in paths.chain(b.friction_zones.iter_mut().map(|z| &mut z.polygon)) {
            if p.is_relative() {
                *p = case_dir.join(&*p);
            }
        }
        let phi = self.material.friction_angle.to_radians();
        self.initial_stress.k0.get_or_insert(1.0 - phi.sin());
        self.stages.sort_by(|a, b| a.time.total_cmp(&b.time));
        if let Some(r) = &mut self.reference {
            for p in [&mut r.surface, &mut r.failure].into_iter().flatten() {
                if p.is_relative() {
                    *p = case_dir.join(&*p);
                }
            }
        }
    }

    /// Every material a run uses, named by its key in the file: the case's
    /// (`material`), then the one after each stage in time order, each stage
    /// changing the material the earlier ones left (as `stages::Stages`
    /// applies them).
    fn materials(&self) -> Vec<(String, MaterialParams)> {
        let mut order: Vec<usize> = (0..self.stages.len()).collect();
        order.sort_by(|&a, &b| self.stages[a].time.total_cmp(&self.stages[b].time));
        let mut m = self.material.clone();
        let staged = order.into_iter().map(|k| {
            m = self.stages[k].apply(&m);
            (format!("stages[{k}]"), m.clone())
        });
        let erodible = self
            .erodible_material()
            .map(|m| ("erodible".to_string(), m));
        std::iter::once(("material".to_string(), self.material.clone()))
            .chain(staged)
            .chain(erodible)
            .collect()
    }

    /// The erodible layer, if the case has one.
    pub fn erodible(&self) -> Option<&site::Erodible> {
        self.erodible.as_ref()
    }

    /// The erodible layer's material (the case's with the layer's keys;
    /// stages do not change it).
    pub fn erodible_material(&self) -> Option<MaterialParams> {
        self.erodible.as_ref().map(|e| e.material(&self.material))
    }

    /// Range checks of every value; the message names the key and the expected range.
    fn validate(&self) -> Result<(), String> {
        let mut checks: Vec<(String, Real, Range)> = [
            ("resolution.dx", self.resolution.dx, Range::Positive),
            (
                "resolution.h_over_dx",
                self.resolution.h_over_dx,
                Range::Closed(0.5, 3.0),
            ),
            ("time.end", self.time.end, Range::Positive),
            ("time.cfl", self.time.cfl, Range::OpenClosed(0.0, 1.0)),
            (
                "time.force_factor",
                self.time.force_factor,
                Range::OpenClosed(0.0, 1.0),
            ),
            (
                "time.output_interval",
                self.time.output_interval,
                Range::Positive,
            ),
            (
                "numerics.gravity",
                self.numerics.gravity,
                Range::NonNegative,
            ),
            (
                "numerics.slope_angle",
                self.numerics.slope_angle,
                Range::ClosedOpen(0.0, 60.0),
            ),
            (
                "numerics.min_density_ratio",
                self.numerics.min_density_ratio,
                Range::Closed(0.0, 1.0),
            ),
            (
                "numerics.artificial_stress.epsilon",
                self.numerics.artificial_stress.epsilon,
                Range::NonNegative,
            ),
            (
                "numerics.artificial_stress.n",
                self.numerics.artificial_stress.n,
                Range::Positive,
            ),
            (
                "dissipation.riemann_limiter",
                self.dissipation.riemann_limiter,
                Range::Positive,
            ),
            (
                "dissipation.riemann_wall_limiter",
                self.dissipation.riemann_wall_limiter,
                Range::Positive,
            ),
        ]
        .into_iter()
        .map(|(k, v, r)| (k.to_string(), v, r))
        .collect();
        checks.push((
            "checkpoint.interval".into(),
            self.checkpoint.interval,
            Range::Positive,
        ));
        if let Some(k0) = self.initial_stress.k0 {
            checks.push(("initial_stress.k0".into(), k0, Range::NonNegative));
        }
        if let Some(t) = self.boundary.load_time {
            checks.push(("boundary.load_time".into(), t, Range::Positive));
        }
        if let Some(layers) = self.boundary.layers {
            checks.push((
                "boundary.layers".into(),
                layers as Real,
                Range::Closed(1.0, 20.0),
            ));
        }
        let materials = self.materials();
        for (k, s) in self.stages.iter().enumerate() {
            checks.push((format!("stages[{k}].time"), s.time, Range::NonNegative));
            if let Some(r) = s.pore_pressure_ratio {
                let key = format!("stages[{k}].pore_pressure_ratio");
                if self.boundary.friction.is_none() && self.material.friction_law.is_none() {
                    return Err(format!(
                        "key `{key}`: given, but the case has no friction law \
                         (`boundary.friction`, `material.friction_law`) for it to act in"
                    ));
                }
                checks.push((key, r, friction_range("pore_pressure_ratio")));
            }
        }
        for (prefix, m) in &materials {
            checks.extend(material_checks(prefix, m));
        }
        if let Some(rate) = self.erodible.as_ref().and_then(|e| e.growth_rate) {
            // E_s is per metre of travel (E_s = ln(V_f/V_0)/S): a flow
            // doubled over 700 m has 1e-3 /m, a laboratory column grown by
            // a quarter over a quarter of a metre 1 /m; past 100 /m it is a
            // slip of units.
            let range = Range::OpenClosed(0.0, 100.0);
            checks.push(("erodible.growth_rate".into(), rate, range));
        }
        checks.push((
            "output.depth_threshold".into(),
            self.output.depth_threshold,
            Range::Positive,
        ));
        checks.push((
            "output.rest_speed".into(),
            self.output.rest_speed,
            Range::Positive,
        ));
        for (key, times) in [
            ("output.profile_times", &self.output.profile_times),
            ("output.field_times", &self.output.field_times),
        ] {
            for (k, &t) in times.iter().enumerate() {
                // Times after time.end are allowed (a case run shorter with
                // `--set time.end=...` just does not reach them).
                checks.push((format!("{key}[{k}]"), t, Range::Positive));
            }
        }
        if let Some(r) = &self.reference {
            checks.push((
                "reference.moved_threshold".into(),
                r.moved_threshold,
                Range::Positive,
            ));
        }
        check_name(&self.name)?;
        if !matches!(self.dimension, 2 | 3) {
            return Err(format!(
                "key `dimension` = {}: expected 2 or 3",
                self.dimension
            ));
        }
        if self.dimension == 2 && self.boundary.side_walls.is_some() {
            return Err("key `boundary.side_walls`: only for dimension = 3".into());
        }
        match self.kind()? {
            Setup::Tank { column, domain } => self.validate_tank(column, domain, &mut checks)?,
            Setup::Field { terrain, release } => self.validate_field(terrain, release)?,
        }
        if let Some(law) = &self.boundary.friction {
            checks.extend(friction_checks("boundary.friction", law));
        }
        checks.extend(self.check_friction_maps()?);
        for (key, value, range) in checks {
            range.check(&key, value)?;
        }
        self.check_friction()?;
        for (prefix, m) in &materials {
            if m.friction_law.is_some_and(|law| law.has_stresses()) {
                return Err(format!(
                    "key `{prefix}.friction_law`: law = \"voellmy\" acts on the bed only \
                     (its turbulent stress is a basal shear), expected \"coulomb\", \
                     \"lucas2014\" or \"wang2017\" inside the mass"
                ));
            }
        }
        self.check_counts()?;
        let fit = self
            .numerics
            .dp_fit
            .unwrap_or(DpFit::default_for(self.dimension));
        for (prefix, m) in materials {
            match (m.viscosity_alpha, m.kinematic_viscosity) {
                (Some(_), Some(_)) => {
                    return Err(format!(
                        "key `{prefix}.kinematic_viscosity`: given with `{prefix}.viscosity_alpha`, \
                         expected one of them"
                    ));
                }
                (None, None) => {
                    return Err(format!(
                        "key `{prefix}.viscosity_alpha`: missing, expected it (the artificial \
                         viscosity of Eq. 17) or `{prefix}.kinematic_viscosity` (m^2/s)"
                    ));
                }
                _ => {}
            }
            if m.mu_i.is_some() && m.friction_law.is_some() {
                return Err(format!(
                    "key `{prefix}.friction_law`: given with `{prefix}.mu_i`, expected one of them"
                ));
            }
            if let Some(r) = &m.mu_i {
                let mu_s =
                    MuI::new(r, fit.constants(m.friction_angle, m.dilatancy_angle, 0.0).0).mu_s;
                if r.mu_2 <= mu_s {
                    return Err(format!(
                        "key `{prefix}.mu_i.mu_2` = {}: expected more than mu_s = 3 alpha_phi = {mu_s:.4}, \
                         the Drucker-Prager friction in simple shear (friction_angle {} deg)",
                        r.mu_2, m.friction_angle
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Case {
    /// The tank case's checks: ranges into `checks`, the rest at once.
    fn validate_tank(
        &self,
        column: &Column,
        domain: &Domain,
        checks: &mut Vec<(String, Real, Range)>,
    ) -> Result<(), String> {
        if let Some(e) = &self.erodible {
            // At least one row of particles (the layer is rounded to whole spacings).
            let t = e.validate_tank()?;
            let dx = self.resolution.dx;
            let range = match e.growth_rate {
                Some(_) => Range::Positive,
                None => Range::AtLeast(0.5 * dx),
            };
            checks.push(("erodible.thickness".into(), t, range));
        }
        checks.push(("column.length".into(), column.length, Range::Positive));
        checks.push(("column.height".into(), column.height, Range::Positive));
        checks.push((
            "domain.length".into(),
            domain.length,
            Range::AtLeast(column.length),
        ));
        if let Some(h) = domain.height {
            checks.push(("domain.height".into(), h, Range::Positive));
        }
        if self.dimension == 2 {
            if column.width.is_some() || domain.width.is_some() {
                return Err("key `column.width` / `domain.width`: only for dimension = 3".into());
            }
        } else {
            let w = column.width.ok_or(
                "key `column.width`: missing, expected the column's extent along y in m for dimension = 3",
            )?;
            checks.push(("column.width".into(), w, Range::Positive));
            if let Some(dw) = domain.width {
                checks.push(("domain.width".into(), dw, Range::AtLeast(w)));
            }
        }
        for (key, value, range) in checks.drain(..) {
            range.check(&key, value)?;
        }
        if !self.output.gauges.is_empty() {
            return Err(
                "key `output.gauges`: only for a field case (a tank case reports \
                 its front and profiles)"
                    .into(),
            );
        }
        if domain.periodic {
            if (column.length - domain.length).abs() > 1e-12 * domain.length {
                return Err(format!(
                    "key `column.length` = {}: expected domain.length = {} for a periodic domain",
                    column.length, domain.length
                ));
            }
            let support = 2.0 * self.resolution.h_over_dx * self.resolution.dx;
            if domain.length < 3.0 * support {
                return Err(format!(
                    "key `domain.length` = {}: expected at least three kernel supports ({}) for a periodic domain",
                    domain.length,
                    3.0 * support
                ));
            }
        }
        if column.length < self.resolution.dx || column.height < self.resolution.dx {
            return Err(format!(
                "key `resolution.dx` = {}: expected at most the column's length and height",
                self.resolution.dx
            ));
        }
        // Bound the lattice of the tank with its boundary layers (an
        // over-estimate) by the u32 indices and the memory.
        let dx = self.resolution.dx;
        let pad = 2.0 * (2.0 * self.resolution.h_over_dx).ceil() * dx;
        let w = domain.width.or(column.width).unwrap_or(dx);
        let h = domain.height.unwrap_or(column.height).max(column.height);
        let mut cells = (domain.length + pad) / dx * (h + pad) / dx;
        if self.dimension == 3 {
            cells *= (w + pad) / dx;
        }
        check_count(cells, "particles").map_err(|e| format!("key `resolution.dx` = {dx}: {e}"))
    }

    /// The field case's checks (the files are read when the site is built).
    fn validate_field(
        &self,
        terrain: &site::Terrain,
        release: &site::Release,
    ) -> Result<(), String> {
        terrain.validate(self.dimension)?;
        release.validate(terrain, self.dimension)?;
        if let Some(e) = &self.erodible {
            e.validate(terrain, self.dimension)?;
        }
        if self.numerics.slope_angle != 0.0 {
            return Err(format!(
                "key `numerics.slope_angle` = {}: expected 0 for a field case (the terrain carries the slope)",
                self.numerics.slope_angle
            ));
        }
        if self.boundary.side_walls.is_some() {
            return Err("key `boundary.side_walls`: only for a tank case".into());
        }
        for (key, given) in [
            (
                "output.profile_times",
                !self.output.profile_times.is_empty(),
            ),
            ("output.field_times", !self.output.field_times.is_empty()),
            ("reference", self.reference.is_some()),
        ] {
            if given {
                return Err(format!(
                    "key `{key}`: only for a tank case (a field case reports hazard maps)"
                ));
            }
        }
        Ok(())
    }

    /// The step and frame counts stay within `time.max_steps` and
    /// `time.max_frames`: the step from the time step at rest of every
    /// material (`dt = C h/c_s`, and the viscous `0.125 h^2/nu`), before a
    /// run is started on a case that could never finish.
    fn check_counts(&self) -> Result<(), String> {
        let t = &self.time;
        let frames = t.end / t.output_interval;
        if frames.is_nan() || frames > t.max_frames as Real {
            return Err(format!(
                "key `time.output_interval` = {}: gives {frames:.3e} frames to time.end = {}, \
                 more than time.max_frames = {} (raise it if that is meant)",
                t.output_interval, t.end, t.max_frames
            ));
        }
        let h = self.resolution.h_over_dx * self.resolution.dx;
        let fit = self
            .numerics
            .dp_fit
            .unwrap_or(DpFit::default_for(self.dimension));
        for (prefix, m) in self.materials() {
            let c = DruckerPrager::new(&m, fit).sound_speed;
            let viscous = 0.125 * h * h / m.kinematic_viscosity.unwrap_or(0.0);
            let dt = (t.cfl * h / c).min(viscous);
            let steps = t.end / dt;
            if steps.is_nan() || steps > t.max_steps as Real {
                return Err(format!(
                    "key `time.max_steps` = {}: the case needs about {steps:.3e} steps of {dt:.3e} s \
                     to time.end = {} (sound speed {c:.3e} m/s of `{prefix}` at h = {h:.3e} m); \
                     check {prefix}.youngs_modulus, {prefix}.density and resolution.dx, \
                     or raise time.max_steps if that is meant",
                    t.max_steps, t.end
                ));
            }
        }
        Ok(())
    }

    /// Friction maps and zones: with a friction law and a DEM terrain, naming
    /// parameters of the law (each by a raster or by zones, not both), the
    /// zones' values in range.
    fn check_friction_maps(&self) -> Result<Vec<(String, Real, Range)>, String> {
        let b = &self.boundary;
        if b.friction_maps.is_empty() && b.friction_zones.is_empty() {
            return Ok(Vec::new());
        }
        let key = if b.friction_maps.is_empty() {
            "boundary.friction_zones"
        } else {
            "boundary.friction_maps"
        };
        let Some(law) = b.friction else {
            return Err(format!(
                "key `{key}`: given without `boundary.friction` (the law whose parameters it maps)"
            ));
        };
        if self.terrain.as_ref().is_none_or(|t| t.dem.is_none()) {
            return Err(format!(
                "key `{key}`: expected a field case with `terrain.dem` (the maps lie on its grid)"
            ));
        }
        let known = |at: String, name: &str| {
            if law.with_parameter(name, 0.0).is_some() {
                return Ok(());
            }
            let names: Vec<&str> = law.parameters().iter().map(|p| p.0).collect();
            Err(format!(
                "key `{at}`: the basal law has no parameter `{name}`, expected one of {}",
                names.join(", ")
            ))
        };
        for name in b.friction_maps.keys() {
            known(format!("boundary.friction_maps.{name}"), name)?;
        }
        let mut checks = Vec::new();
        for (k, zone) in b.friction_zones.iter().enumerate() {
            for (name, &v) in &zone.values {
                let at = format!("boundary.friction_zones[{k}].{name}");
                known(at.clone(), name)?;
                if b.friction_maps.contains_key(name) {
                    return Err(format!(
                        "key `{at}`: `{name}` is also given by `boundary.friction_maps.{name}`; \
                         expected one of the two"
                    ));
                }
                checks.push((at, v, friction_range(name)));
            }
        }
        Ok(checks)
    }

    /// A friction law is given exactly when some wall has the friction condition.
    fn check_friction(&self) -> Result<(), String> {
        let b = &self.boundary;
        let used = [Some(b.condition), b.side_walls]
            .into_iter()
            .flatten()
            .any(|c| c == WallCondition::Friction);
        match (used, &b.friction) {
            (true, None) => Err("key `boundary.friction`: missing, expected a table with \
                 law = \"coulomb\", \"lucas2014\", \"wang2017\" or \"voellmy\" for a wall with \
                 condition = \"friction\""
                .into()),
            (false, Some(_)) => Err("key `boundary.friction`: given, but no wall has \
                 condition = \"friction\" (boundary.condition, boundary.side_walls)"
                .into()),
            (false, None) if b.load_time.is_some() => Err("key `boundary.load_time`: given, \
                 but no wall has condition = \"friction\" (the load is friction's)"
                .into()),
            _ => Ok(()),
        }
    }
}

/// A case name is one folder name (the default output folder is
/// `out/<name>/`): not empty, no path separator, not `.` or `..`.
fn check_name(name: &str) -> Result<(), String> {
    let single = !name.is_empty()
        && name.len() <= 200
        && !name.contains(['/', '\\', '\0'])
        && name != "."
        && name != "..";
    if single {
        Ok(())
    } else {
        Err(format!(
            "key `name` = {name:?}: expected a single folder name (not empty, no `/` or `\\`, \
             not `.` or `..`, at most 200 bytes)"
        ))
    }
}

/// The parameters of a friction law: every one >= 0, the speed scale and
/// the turbulence coefficient > 0, the pore pressure ratio in [0, 1).
fn friction_checks(prefix: &str, law: &FrictionLaw) -> Vec<(String, Real, Range)> {
    law.parameters()
        .into_iter()
        .map(|(name, value)| (format!("{prefix}.{name}"), value, friction_range(name)))
        .collect()
}

/// The range of the friction law's parameter `name`.
fn friction_range(name: &str) -> Range {
    match name {
        "u_w" | "xi" => Range::Positive,
        "pore_pressure_ratio" => Range::ClosedOpen(0.0, 1.0),
        _ => Range::NonNegative,
    }
}

/// Checks the value `v` of the friction law's parameter `name` (a value of
/// a friction map), the error saying what was expected.
pub(crate) fn check_friction_value(name: &str, v: Real) -> Result<(), String> {
    friction_range(name)
        .admits(v)
        .map_err(|expected| format!("a value of {v}, expected {expected}"))
}

fn material_checks(prefix: &str, m: &MaterialParams) -> Vec<(String, Real, Range)> {
    let k = |name: &str| format!("{prefix}.{name}");
    vec![
        (k("density"), m.density, Range::Positive),
        (k("youngs_modulus"), m.youngs_modulus, Range::Positive),
        (
            k("poisson_ratio"),
            m.poisson_ratio,
            Range::ClosedOpen(0.0, 0.5),
        ),
        (
            k("friction_angle"),
            m.friction_angle,
            Range::ClosedOpen(0.0, 90.0),
        ),
        (k("cohesion"), m.cohesion, Range::NonNegative),
        (
            k("dilatancy_angle"),
            m.dilatancy_angle,
            Range::Closed(0.0, m.friction_angle),
        ),
    ]
    .into_iter()
    .chain(
        [
            ("viscosity_alpha", m.viscosity_alpha),
            ("kinematic_viscosity", m.kinematic_viscosity),
        ]
        .into_iter()
        .filter_map(|(name, v)| v.map(|v| (k(name), v, Range::NonNegative))),
    )
    .chain(
        m.friction_law
            .iter()
            .flat_map(|law| friction_checks(&format!("{prefix}.friction_law"), law)),
    )
    .chain(m.mu_i.iter().flat_map(|r| {
        [
            (k("mu_i.mu_2"), r.mu_2, Range::Positive),
            (k("mu_i.i0"), r.i0, Range::Positive),
            (k("mu_i.grain_diameter"), r.grain_diameter, Range::Positive),
            (k("mu_i.grain_density"), r.grain_density, Range::Positive),
            (
                k("mu_i.max_viscosity"),
                r.max_viscosity.unwrap_or(1.0),
                Range::Positive,
            ),
        ]
    }))
    .collect()
}

enum Range {
    Positive,
    NonNegative,
    AtLeast(Real),
    Closed(Real, Real),
    ClosedOpen(Real, Real),
    OpenClosed(Real, Real),
}

impl Range {
    fn check(&self, key: &str, v: Real) -> Result<(), String> {
        self.admits(v)
            .map_err(|expected| format!("key `{key}` = {v}: expected {expected}"))
    }

    /// Whether the range holds `v` (finite); the error says what it expected.
    fn admits(&self, v: Real) -> Result<(), String> {
        let (ok, expected) = match *self {
            Range::Positive => (v > 0.0, "a number > 0".to_string()),
            Range::NonNegative => (v >= 0.0, "a number >= 0".to_string()),
            Range::AtLeast(a) => (v >= a, format!("a number >= {a}")),
            Range::Closed(a, b) => (v >= a && v <= b, format!("a number in [{a}, {b}]")),
            Range::ClosedOpen(a, b) => (v >= a && v < b, format!("a number in [{a}, {b})")),
            Range::OpenClosed(a, b) => (v > a && v <= b, format!("a number in ({a}, {b}]")),
        };
        if ok && v.is_finite() {
            Ok(())
        } else {
            Err(expected)
        }
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Sets `KEY=VALUE` in the table; VALUE is read as a TOML value (a bare word
/// that is not one becomes a string).
fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, raw) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("expected a dotted key such as resolution.dx".into());
    }
    let mut node = table;
    for p in &parts[..parts.len() - 1] {
        node = node
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}
