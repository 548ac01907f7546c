//! Ensemble maps of a sweep of a 3D field case, over its completed
//! members, on the DEM's grid: the impact probability (the fraction of
//! members whose maximum flow depth exceeded the threshold in the cell),
//! and the per-cell median and 90th percentile of the maximum depth, the
//! maximum speed and the maximum dynamic pressure (zero for a member that
//! never reached the cell; the percentiles interpolate linearly between
//! order statistics, as numpy's default). Written as rasters in the DEM's format with PNG maps.

use crate::folder::FieldRun;
use crate::output::plot;
use std::path::Path;
use talus_sim::terrain::raster::Raster;
use talus_solver::space::Real;

/// The `q` quantile (0..1) of `sorted` values, linear between order statistics.
pub fn quantile(sorted: &[Real], q: Real) -> Real {
    let pos = q * (sorted.len() - 1) as Real;
    let (k, f) = (pos.floor() as usize, pos.fract());
    match sorted.get(k + 1) {
        Some(next) => sorted[k] + f * (next - sorted[k]),
        None => sorted[k],
    }
}

/// The ensemble's maps, each on the grid of the runs.
pub struct Maps {
    pub impact_probability: Vec<Real>,
    /// The median and 90th percentile of each hazard quantity.
    pub spreads: Vec<Spread>,
}

/// The per-cell median and 90th percentile over the members of one hazard
/// raster.
pub struct Spread {
    /// The raster's stem (`max_depth`): the maps are `<stem>_median` and
    /// `<stem>_p90`.
    pub stem: &'static str,
    /// What it is, for the map's title.
    pub what: &'static str,
    pub unit: &'static str,
    pub median: Vec<Real>,
    pub p90: Vec<Real>,
}

/// The hazard rasters the ensemble spreads: stem, what, unit, and the
/// member's raster (None where a member lacks it: a run of an earlier
/// talus; the quantity is then left out).
type Quantity = (
    &'static str,
    &'static str,
    &'static str,
    fn(&FieldRun) -> Option<&[Real]>,
);
const QUANTITIES: [Quantity; 3] = [
    ("max_depth", "maximum depth", "m", |r| Some(&r.max_depth)),
    ("max_speed", "maximum speed", "m/s", |r| Some(&r.max_speed)),
    ("max_pressure", "maximum dynamic pressure", "kPa", |r| {
        r.max_pressure.as_deref()
    }),
];

impl Maps {
    /// Over `runs` (at least one, all on one grid).
    pub fn of(runs: &[FieldRun]) -> Maps {
        let n = runs[0].max_depth.len();
        let m = runs.len() as Real;
        let impact_probability = (0..n)
            .map(|k| runs.iter().filter(|r| r.max_depth[k] > r.threshold).count() as Real / m)
            .collect();
        let spreads = QUANTITIES
            .iter()
            .filter_map(|&(stem, what, unit, raster)| {
                let rasters: Option<Vec<&[Real]>> = runs.iter().map(raster).collect();
                let (median, p90) = spread(&rasters?, n);
                Some(Spread {
                    stem,
                    what,
                    unit,
                    median,
                    p90,
                })
            })
            .collect();
        Maps {
            impact_probability,
            spreads,
        }
    }

    /// Writes each map into `dir` as `<name>.<extension>` on `grid` (no data
    /// where no member reached the cell) with its PNG.
    pub fn write(
        &self,
        dir: &Path,
        grid: &Raster,
        extension: &str,
        title: &str,
    ) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
        let mut layers: Vec<(String, String, &str, &[Real])> = vec![(
            "impact_probability".into(),
            "impact probability".into(),
            "-",
            &self.impact_probability,
        )];
        for s in &self.spreads {
            layers.push((
                format!("{}_median", s.stem),
                format!("median of the {}", s.what),
                s.unit,
                &s.median,
            ));
            layers.push((
                format!("{}_p90", s.stem),
                format!("90th percentile of the {}", s.what),
                s.unit,
                &s.p90,
            ));
        }
        for (stem, what, unit, values) in layers {
            let values: Vec<Real> = values
                .iter()
                .zip(&self.impact_probability)
                .map(|(&v, &p)| if p > 0.0 { v } else { Real::NAN })
                .collect();
            let file = dir.join(format!("{stem}.{extension}"));
            Raster {
                values: values.clone(),
                ..grid.clone()
            }
            .write(&file)
            .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            let png = dir.join(format!("{stem}.png"));
            // Probabilities on 0..1, whatever the members reached.
            let range = (stem == "impact_probability").then_some((0.0, 1.0));
            plot::write_map_png(
                &png,
                &format!("{title}: {what}"),
                grid,
                &values,
                (unit, range),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))?;
        }
        Ok(())
    }
}

/// The median and 90th percentile at each of the `n` cells over the
/// members' `rasters` (zero where a member never reached the cell).
fn spread(rasters: &[&[Real]], n: usize) -> (Vec<Real>, Vec<Real>) {
    let mut column = Vec::with_capacity(rasters.len());
    (0..n)
        .map(|k| {
            column.clear();
            column.extend(rasters.iter().map(|r| r[k]));
            column.sort_by(Real::total_cmp);
            (quantile(&column, 0.5), quantile(&column, 0.9))
        })
        .unzip()
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [0.0, 1.0, 2.0, 3.0, 10.0];
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert!((quantile(&v, 0.9) - 7.2).abs() < 1e-12); // 3 + 0.6 (10 - 3)
        assert_eq!(quantile(&[4.0], 0.9), 4.0);
        assert_eq!(quantile(&v, 1.0), 10.0);
    }
}
