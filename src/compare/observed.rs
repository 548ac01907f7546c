//! An observed event on the run's grid: a deposit-thickness raster, a DEM of
//! difference, an impact mask or an outline polygon, on any grid that
//! overlaps the run's DEM, brought onto the run's cells.
//!
//! **Resampling.** On the run's own grid the values are taken cell for cell.
//! On another grid each run cell takes the observation at its centre:
//! depths (deposit, DoD) bilinear between the four nearest observed cell
//! centres (`Raster::sample`), masks from the observed cell containing the
//! centre (nearest), outlines by whether the centre lies inside. No data
//! inside an observed raster's extent reads as no deposit, no change, not
//! impacted (GIS exports leave those cells empty); run cells whose centre
//! lies outside the extent are not covered and count in no metric.

use anyhow::bail;
use serde::Serialize;
use std::path::{Path, PathBuf};
use talus_sim::terrain::outline::Outline;
use talus_sim::terrain::raster::Raster;
use talus_solver::space::Real;

/// What an observation file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ObservedKind {
    /// Deposit thickness after the event, m (a raster).
    Deposit,
    /// A DEM of difference, after minus before: deposition positive,
    /// erosion and the source's depletion negative, m (a raster).
    Dod,
    /// Impacted cells: finite and non-zero (a raster).
    Mask,
    /// The impacted area as polygons (GeoJSON, or a CSV of vertices).
    Outline,
}

impl ObservedKind {
    /// The kind a file is read as when none is given: an outline for
    /// `.geojson`, `.json` and `.csv`, a deposit for rasters.
    pub fn of_path(path: &Path) -> ObservedKind {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("geojson" | "json" | "csv") => ObservedKind::Outline,
            _ => ObservedKind::Deposit,
        }
    }

    /// Whether it gives depths (and so volumes and thickness errors).
    pub fn has_depth(self) -> bool {
        matches!(self, ObservedKind::Deposit | ObservedKind::Dod)
    }
}

impl std::str::FromStr for ObservedKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "deposit" => Ok(ObservedKind::Deposit),
            "dod" => Ok(ObservedKind::Dod),
            "mask" => Ok(ObservedKind::Mask),
            "outline" => Ok(ObservedKind::Outline),
            _ => Err(format!("`{s}`: expected deposit, dod, mask or outline")),
        }
    }
}

impl std::fmt::Display for ObservedKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ObservedKind::Deposit => "deposit",
            ObservedKind::Dod => "dod",
            ObservedKind::Mask => "mask",
            ObservedKind::Outline => "outline",
        })
    }
}

/// An observation on the run's grid, cell by cell.
pub struct Observed {
    pub path: PathBuf,
    pub kind: ObservedKind,
    /// Whether the observation covers the cell.
    pub covered: Vec<bool>,
    /// The observed depth (deposit thickness, or the DoD's signed change),
    /// zero where not covered; None for masks and outlines.
    pub depth: Option<Vec<Real>>,
    /// The impacted cells of a mask or outline; None for depths.
    pub mask: Option<Vec<bool>>,
    /// How the values came onto the run's grid.
    pub resampling: &'static str,
}

impl Observed {
    /// Reads `path` as `kind` onto the cells of `grid` (the run's DEM).
    pub fn read(path: &Path, kind: ObservedKind, grid: &Raster) -> anyhow::Result<Observed> {
        let n = grid.nrows * grid.ncols;
        if kind == ObservedKind::Outline {
            let outline = Outline::read(path).map_err(anyhow::Error::msg)?;
            let inside = outline.cells(grid);
            if !inside.iter().any(|&c| c) {
                bail!(
                    "{}: the outline encloses no cell centre of the run's grid (x {} to {}, y {} \
                     to {}): another coordinate system?",
                    path.display(),
                    grid.x0,
                    grid.x0 + grid.ncols as Real * grid.cell,
                    grid.y0,
                    grid.y0 + grid.nrows as Real * grid.cell
                );
            }
            return Ok(Observed {
                path: path.to_path_buf(),
                kind,
                covered: vec![true; n],
                depth: None,
                mask: Some(inside),
                resampling: "cell centre inside the polygon",
            });
        }
        let raster = Raster::read(path)?;
        if let (Some(a), Some(b)) = (&raster.geokeys, &grid.geokeys)
            && a != b
        {
            bail!(
                "{}: its coordinate reference system (GeoKeys) differs from the run's DEM; \
                 reproject it onto the DEM's CRS first",
                path.display()
            );
        }
        let filled = Raster {
            values: raster
                .values
                .iter()
                .map(|&v| if v.is_finite() { v } else { 0.0 })
                .collect(),
            ..raster.clone()
        };
        let (values, covered, resampling): (Vec<Real>, Vec<bool>, &'static str) =
            if raster.same_grid(grid) {
                (
                    filled.values,
                    vec![true; n],
                    "the run's grid, cell for cell",
                )
            } else {
                let centre = |k: usize| grid.centre(k / grid.ncols, k % grid.ncols);
                let at = |k: usize| -> Option<Real> {
                    let (x, y) = centre(k);
                    if kind.has_depth() {
                        filled.sample(x, y)
                    } else {
                        filled.cell_of(x, y).map(|c| filled.values[c])
                    }
                };
                let v: Vec<Option<Real>> = (0..n).map(at).collect();
                (
                    v.iter().map(|x| x.unwrap_or(0.0)).collect(),
                    v.iter().map(Option::is_some).collect(),
                    if kind.has_depth() {
                        "bilinear between observed cell centres, at each run cell's centre"
                    } else {
                        "the observed cell containing each run cell's centre (nearest)"
                    },
                )
            };
        if !covered.iter().any(|&c| c) {
            bail!(
                "{}: does not overlap the run's DEM (x {} to {}, y {} to {}): another \
                 coordinate system?",
                path.display(),
                grid.x0,
                grid.x0 + grid.ncols as Real * grid.cell,
                grid.y0,
                grid.y0 + grid.nrows as Real * grid.cell
            );
        }
        let (depth, mask) = if kind.has_depth() {
            (Some(values), None)
        } else {
            (None, Some(values.iter().map(|&v| v != 0.0).collect()))
        };
        Ok(Observed {
            path: path.to_path_buf(),
            kind,
            covered,
            depth,
            mask,
            resampling,
        })
    }

    /// The observed area: the mask, or the cells whose depth exceeds `threshold`.
    pub fn area(&self, threshold: Real) -> Vec<bool> {
        match (&self.mask, &self.depth) {
            (Some(m), _) => m.clone(),
            (None, Some(d)) => d.iter().map(|&v| v > threshold).collect(),
            (None, None) => unreachable!("an observation has a mask or depths"),
        }
    }
}
