//! What the device's step needs of the ground, as one table of f64
//! (`shaders/terrain.wgsl` reads it): a field case's bed (the terrain less
//! the release cut out of it and the erodible layer, `terrain::bed::Bed`,
//! part for part: its rasters and profiles as the CPU holds them, so that
//! the device evaluates the same surface to round-off), the bed's share on
//! the lattice by tilt (`boundary::friction::BedShare`) and the basal law
//! over the map (`terrain::friction_map::FrictionMap`: its palette and
//! each cell's index).
//!
//! Every kind of terrain, release and erodible layer is encoded by an
//! exhaustive match: a new kind does not compile until the device has it.

use super::codes::law_code;
use talus_sim::scene::Site;
use talus_sim::terrain::bed::{Bed, ErodibleDepth, Ground, Thickness};
use talus_sim::terrain::friction_map::FrictionMap;
use talus_sim::terrain::raster::Raster;
use talus_solver::boundary::friction::BedShare;
use talus_solver::friction_law::FrictionLaw;
use talus_solver::space::Real;

/// The header's slots (`terrain.wgsl` names them alike).
mod slot {
    pub const GROUND: usize = 0;
    pub const GROUND_AT: usize = 1;
    pub const CROSS_SECTION_AT: usize = 2;
    pub const CUT_OUT: usize = 3;
    pub const THICKNESS: usize = 4;
    pub const THICKNESS_AT: usize = 5;
    pub const THICKNESS_ALSO_AT: usize = 6;
    pub const BAND: usize = 7;
    pub const BAND_FROM: usize = 8;
    pub const BAND_TO: usize = 9;
    pub const SCALE: usize = 10;
    pub const ERODIBLE: usize = 11;
    pub const ERODIBLE_AT: usize = 12;
    pub const NORMAL_STEP: usize = 13;
    pub const SHARE_AT: usize = 14;
    pub const FRICTION_AT: usize = 15;
    pub const LEN: usize = 16;
}

/// Marks a part that is absent.
const NONE: f64 = -1.0;

/// The table being written: the header, then the parts it points to.
struct Table(Vec<f64>);

impl Table {
    /// Appends a raster: columns, rows, x0, y0, cell, then its values row
    /// by row from the top (NaN where there is no data); its offset.
    fn raster(&mut self, r: &Raster) -> f64 {
        let at = self.0.len();
        self.0
            .extend([r.ncols as f64, r.nrows as f64, r.x0, r.y0, r.cell]);
        self.0.extend(&r.values);
        at as f64
    }

    /// Appends a profile `[[s, value], ...]`: its length, then its points;
    /// its offset.
    fn profile(&mut self, points: &[[Real; 2]]) -> f64 {
        let at = self.0.len();
        self.0.push(points.len() as f64);
        self.0.extend(points.iter().flatten());
        at as f64
    }

    fn raster_or_none(&mut self, r: Option<&Raster>) -> f64 {
        r.map_or(NONE, |r| self.raster(r))
    }

    /// Appends a list of values: its length, then the values; its offset.
    fn list(&mut self, values: &[f64]) -> f64 {
        let at = self.0.len();
        self.0.push(values.len() as f64);
        self.0.extend(values);
        at as f64
    }

    /// Sets the header's `(slot, value)` pairs.
    fn set(&mut self, values: &[(usize, f64)]) {
        for &(k, v) in values {
            self.0[k] = v;
        }
    }
}

/// The table of the ground of a step: a field case's `site` (None in a
/// tank) and the bed's share `share` where the basal law has stresses on
/// the bed, `dx` the spacing.
pub(super) fn table<const D: usize>(
    site: Option<&Site<D>>,
    share: Option<&BedShare>,
    dx: Real,
) -> Vec<f64> {
    let mut t = Table(vec![0.0; slot::LEN]);
    let share = share.map_or(NONE, |s| t.list(s.by_tilt()));
    let friction = site
        .and_then(|s| s.friction.as_ref())
        .map_or(NONE, |map| friction(&mut t, map));
    t.set(&[(slot::SHARE_AT, share), (slot::FRICTION_AT, friction)]);
    if let Some(site) = site {
        bed(&mut t, &site.bed, dx);
    }
    t.0
}

/// Writes the bed's parts: the ground (kind 1 a DEM, bilinear; 2 a
/// profile along x with an optional cross-section along y), the release's
/// thickness (kind 1 a raster's cells, 2 a profile in a band, 3 the DEM
/// above the surface after, 4 a depth: uniform or a raster's cells, in a
/// polygon's marked cells) and the erodible depth (kind 1 a raster's
/// cells, 2 a profile).
fn bed<const D: usize>(t: &mut Table, bed: &Bed<D>, dx: Real) {
    let (kind, at, cross) = match &bed.ground {
        Ground::Dem(r) => (1.0, t.raster(r), NONE),
        Ground::Profile {
            profile,
            cross_section,
        } => (
            2.0,
            t.profile(profile),
            cross_section.as_deref().map_or(NONE, |c| t.profile(c)),
        ),
    };
    t.set(&[
        (slot::GROUND, kind),
        (slot::GROUND_AT, at),
        (slot::CROSS_SECTION_AT, cross),
        (slot::CUT_OUT, bed.mass.cut_out as u8 as f64),
        (slot::SCALE, 1.0),
        (slot::NORMAL_STEP, bed.normal_step(dx)),
    ]);
    let (kind, at, also) = match &bed.mass.thickness {
        Thickness::Raster(r) => (1.0, t.raster(r), NONE),
        Thickness::Profile { table, across } => {
            if let Some([from, to]) = across {
                t.set(&[
                    (slot::BAND, 1.0),
                    (slot::BAND_FROM, *from),
                    (slot::BAND_TO, *to),
                ]);
            }
            (2.0, t.profile(table), NONE)
        }
        Thickness::After { before, after } => (3.0, t.raster(before), t.raster(after)),
        Thickness::Depth {
            raster,
            scale,
            polygon,
        } => {
            t.set(&[(slot::SCALE, *scale)]);
            let at = t.raster_or_none(raster.as_ref());
            (4.0, at, t.raster_or_none(polygon.as_ref()))
        }
    };
    t.set(&[
        (slot::THICKNESS, kind),
        (slot::THICKNESS_AT, at),
        (slot::THICKNESS_ALSO_AT, also),
    ]);
    let (kind, at) = match &bed.erodible {
        None => (0.0, NONE),
        Some(ErodibleDepth::Raster(r)) => (1.0, t.raster(r)),
        Some(ErodibleDepth::Profile(p)) => (2.0, t.profile(p)),
    };
    t.set(&[(slot::ERODIBLE, kind), (slot::ERODIBLE_AT, at)]);
}

/// Values per law of a friction map's palette: the law's code and four
/// parameters (`codes::law_code`), its pore pressure ratio.
const LAW: usize = 6;

/// A law as the device's table holds it.
fn law_row(law: &FrictionLaw) -> [f64; LAW] {
    let (code, p) = law_code(Some(*law));
    [
        code as f64,
        p[0],
        p[1],
        p[2],
        p[3],
        law.pore_pressure_ratio(),
    ]
}

/// Appends a friction map: the palette (its values' count, then the
/// laws), the grid (a raster's header), each cell's index into the
/// palette; its offset.
fn friction(t: &mut Table, map: &FrictionMap) -> f64 {
    let laws: Vec<f64> = map.palette().iter().flat_map(law_row).collect();
    let at = t.list(&laws);
    let grid = map.grid();
    t.0.extend([
        grid.ncols as f64,
        grid.nrows as f64,
        grid.x0,
        grid.y0,
        grid.cell,
    ]);
    t.0.extend(map.index().iter().map(|&k| k as f64));
    at
}
