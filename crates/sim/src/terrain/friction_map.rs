//! Basal friction that varies over the map, as RAMMS and AvaFrame take it:
//! any parameter of the case's basal law (`mu`, `xi`, `pore_pressure_ratio`,
//! the Lucas constants, ...) given by a raster (`boundary.friction_maps`,
//! the value of the raster's cell under each DEM cell) or by polygons with
//! values (`boundary.friction_zones`, GeoJSON or a CSV ring, later zones
//! over earlier ones); the case's value everywhere else. Resolved once onto
//! the DEM's grid as a palette of the distinct laws and, per cell, the
//! index of its law (4 bytes a cell, where a law is 40: a 4,000 x 4,000 DEM
//! takes 64 MB, not 640), so a step looks a particle's law up by its cell
//! (no cost without maps: the integrator then keeps the case's law).

use crate::case::site::FrictionZone;
use crate::terrain::outline::Outline;
use crate::terrain::raster::Raster;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use talus_solver::friction_law::FrictionLaw;
use talus_solver::space::{Real, Vector};

/// The basal law of every DEM cell.
#[derive(Clone, Debug)]
pub struct FrictionMap {
    grid: Raster,
    /// The distinct laws over the grid.
    palette: Vec<FrictionLaw>,
    /// The palette's index of each cell's law.
    index: Vec<u32>,
}

/// The palette and the cells' indices while the map is built: a law set
/// anew in a cell is looked up by its parameters' bits, so that cells of
/// the same law share one entry.
struct Palette {
    laws: Vec<FrictionLaw>,
    index: Vec<u32>,
    known: HashMap<Vec<u64>, u32>,
}

impl Palette {
    fn new(law: FrictionLaw, cells: usize) -> Self {
        Palette {
            laws: vec![law],
            index: vec![0; cells],
            known: HashMap::from([(Self::key(&law), 0)]),
        }
    }

    fn key(law: &FrictionLaw) -> Vec<u64> {
        law.parameters().iter().map(|(_, v)| v.to_bits()).collect()
    }

    /// Cell `k`'s law with the parameter `name` set to `v`.
    fn set(&mut self, k: usize, name: &str, v: Real) {
        let law = self.laws[self.index[k] as usize]
            .with_parameter(name, v)
            .expect("validated name");
        let next = self.laws.len() as u32;
        let i = *self.known.entry(Self::key(&law)).or_insert(next);
        if i == next {
            self.laws.push(law);
        }
        self.index[k] = i;
    }
}

impl FrictionMap {
    /// The laws over `dem`'s grid: `law` with the zones' values inside their
    /// polygons and the rasters' values where they have data. `released`
    /// tells the DEM cells under the release mass. Errors name the key and
    /// the file: a raster that overlaps no DEM cell, a value out of its
    /// range (`check`: the parameter and value, an error or none), a raster
    /// without data under the release where it covers it, a polygon over no
    /// DEM cell.
    pub fn build(
        dem: &Raster,
        law: FrictionLaw,
        (maps, zones): (&BTreeMap<String, PathBuf>, &[FrictionZone]),
        released: &dyn Fn(usize) -> bool,
        check: &dyn Fn(&str, Real) -> Result<(), String>,
    ) -> Result<FrictionMap, String> {
        let cells = dem.ncols * dem.nrows;
        let mut palette = Palette::new(law, cells);
        for (z, zone) in zones.iter().enumerate() {
            let key = format!("boundary.friction_zones[{z}].polygon");
            let outline = Outline::read(&zone.polygon).map_err(|e| format!("key `{key}`: {e}"))?;
            let inside = outline.cells(dem);
            if !inside.iter().any(|&i| i) {
                return Err(format!(
                    "key `{key}`: {}: the polygon covers no cell of the DEM (expected its \
                     map coordinates)",
                    zone.polygon.display()
                ));
            }
            for (k, _) in inside.iter().enumerate().filter(|(_, i)| **i) {
                for (name, &v) in &zone.values {
                    palette.set(k, name, v);
                }
            }
        }
        for (name, path) in maps {
            let key = format!("boundary.friction_maps.{name}");
            let at = |e: String| format!("key `{key}`: {}: {e}", path.display());
            let raster = Raster::read(path).map_err(|e| format!("key `{key}`: {e}"))?;
            let (mut covered, mut holes) = (0usize, 0usize);
            for k in 0..cells {
                let (x, y) = dem.centre(k / dem.ncols, k % dem.ncols);
                // (`cell_of` reads a one-row raster as a profile's, whatever y.)
                let in_rows =
                    (raster.y0..raster.y0 + raster.nrows as Real * raster.cell).contains(&y);
                let Some(cell) = raster.cell_of(x, y).filter(|_| in_rows) else {
                    continue;
                };
                let v = raster.values[cell];
                if !v.is_finite() {
                    holes += usize::from(released(k));
                    continue;
                }
                check(name, v).map_err(|e| at(format!("{e} (at x = {x}, y = {y})")))?;
                palette.set(k, name, v);
                covered += 1;
            }
            if covered == 0 {
                return Err(at(
                    "no value over the DEM: the grids do not overlap (expected a raster in \
                     the DEM's map coordinates)"
                        .into(),
                ));
            }
            if holes > 0 {
                return Err(at(format!(
                    "no data under the release in {holes} DEM cells it covers (expected a value \
                     wherever the mass starts)"
                )));
            }
        }
        Ok(FrictionMap {
            grid: Raster {
                values: Vec::new(),
                ..dem.clone()
            },
            palette: palette.laws,
            index: palette.index,
        })
    }

    /// The distinct laws over the map.
    pub fn palette(&self) -> &[FrictionLaw] {
        &self.palette
    }

    /// The palette's index of each cell's law, cells as `grid`'s.
    pub fn index(&self) -> &[u32] {
        &self.index
    }

    /// The grid of the map (the DEM's).
    pub fn grid(&self) -> &Raster {
        &self.grid
    }

    /// The law at a particle at `x` (its plan position), `base` off the grid.
    #[inline]
    pub fn law_at<const D: usize>(&self, base: FrictionLaw, x: &Vector<D>) -> FrictionLaw {
        let y = if D == 3 { x[1] } else { 0.0 };
        self.grid
            .cell_of(x[0], y)
            .map_or(base, |k| self.palette[self.index[k] as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Raster {
        Raster {
            ncols: 4,
            nrows: 3,
            x0: 100.0,
            y0: 200.0,
            cell: 10.0,
            values: vec![0.0; 12],
            nodata: -9999.0,
            geokeys: None,
        }
    }

    fn ok(_: &str, _: Real) -> Result<(), String> {
        Ok(())
    }

    /// A zone sets its cells, a raster on another grid sets the cells it
    /// covers over the zone, the rest keep the case's law; a particle takes
    /// its cell's law.
    #[test]
    fn zones_and_rasters_set_their_cells() {
        let dir = tempfile::tempdir().unwrap();
        let poly = dir.path().join("zone.csv");
        // The west half (x 100..120).
        std::fs::write(&poly, "x,y\n100,200\n120,200\n120,230\n100,230\n").unwrap();
        let map = dir.path().join("mu.asc");
        // One 20 m cell over the north-east corner (x 120..140, y 210..230).
        std::fs::write(
            &map,
            "ncols 1\nnrows 1\nxllcorner 120\nyllcorner 210\ncellsize 20\nNODATA_value -9999\n0.5\n",
        )
        .unwrap();
        let base = FrictionLaw::coulomb(0.2);
        let zones = [FrictionZone {
            polygon: poly,
            values: BTreeMap::from([("mu".to_string(), 0.3)]),
        }];
        let maps = BTreeMap::from([("mu".to_string(), map)]);
        let built = FrictionMap::build(&grid(), base, (&maps, &zones), &|_| false, &ok).unwrap();
        let mu = |x: Real, y: Real| built.law_at(base, &Vector::<3>::new(x, y, 0.0)).mu(0.0);
        assert_eq!(mu(105.0, 205.0), 0.3);
        assert_eq!(mu(135.0, 225.0), 0.5);
        assert_eq!(mu(135.0, 205.0), 0.2);
        assert_eq!(mu(95.0, 205.0), 0.2, "off the grid: the case's law");
        // Twelve cells, three laws: the cells of a law share its entry.
        assert_eq!(built.palette.len(), 3);
        assert_eq!(built.index.len(), 12);
    }

    /// The one-line errors: no overlap, a value out of range, no data under
    /// the release, a polygon off the DEM.
    #[test]
    fn bad_maps_are_refused_with_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let base = FrictionLaw::coulomb(0.2);
        let raster = |name: &str, x0: Real, value: &str| {
            let path = dir.path().join(name);
            std::fs::write(
                &path,
                format!("ncols 2\nnrows 1\nxllcorner {x0}\nyllcorner 200\ncellsize 20\nNODATA_value -9999\n{value}\n"),
            )
            .unwrap();
            BTreeMap::from([("mu".to_string(), path)])
        };
        let range = |_: &str, v: Real| {
            if v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{v}, expected >= 0"))
            }
        };
        let err = |maps: &BTreeMap<String, PathBuf>,
                   zones: &[FrictionZone],
                   released: &dyn Fn(usize) -> bool| {
            FrictionMap::build(&grid(), base, (maps, zones), released, &range).unwrap_err()
        };
        let far = err(&raster("far.asc", 9000.0, "0.3 0.3"), &[], &|_| false);
        assert!(
            far.contains("far.asc") && far.contains("do not overlap"),
            "{far}"
        );
        let negative = err(&raster("neg.asc", 100.0, "0.3 -0.1"), &[], &|_| false);
        assert!(
            negative.contains("neg.asc") && negative.contains("-0.1"),
            "{negative}"
        );
        let holes = err(&raster("holes.asc", 100.0, "0.3 -9999"), &[], &|_| true);
        assert!(
            holes.contains("holes.asc") && holes.contains("under the release"),
            "{holes}"
        );
        let poly = dir.path().join("away.csv");
        std::fs::write(&poly, "0,0\n10,0\n10,10\n").unwrap();
        let zone = FrictionZone {
            polygon: poly,
            values: BTreeMap::from([("mu".to_string(), 0.3)]),
        };
        let away = err(&BTreeMap::new(), &[zone], &|_| false);
        assert!(
            away.contains("away.csv") && away.contains("covers no cell"),
            "{away}"
        );
    }
}
