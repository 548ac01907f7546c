//! The report of a field case: the hazard maps (`hazard`) taken after every
//! step, and at the end their rasters and pictures with the field's headline
//! numbers (runout, H/L, areas, volumes, time to rest, gauges).

use crate::output::csv::SeriesRow;
use crate::output::plot;
use serde::{Deserialize, Serialize};
use std::path::Path;
use talus_sim::hazard::{FieldResults, HazardMaps, Snapshot};
use talus_sim::scene::Map;
use talus_sim::scene::Site;
use talus_sim::simulation::Simulation;
use talus_sim::terrain::raster::Raster;
use talus_solver::space::Real;

/// What a field case has measured so far.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FieldReport {
    hazard: HazardMaps,
    /// The depth at t = 0 on the grid (the release thickness).
    release: Vec<Real>,
    /// The erodible layer's depth at t = 0 on the grid (empty: none).
    erodible: Vec<Real>,
}

impl FieldReport {
    /// Nothing reached yet, on the grid of `site`.
    pub fn new<const D: usize>(sim: &Simulation<D>, site: &Site<D>) -> Self {
        Self {
            hazard: HazardMaps::new(&site.map.ground, sim.case().output.depth_threshold),
            release: snapshot(sim, site).depth,
            erodible: match sim.case().erodible() {
                Some(_) => ground(sim, site).depth,
                None => Vec::new(),
            },
        }
    }

    /// The travel of the front from the top of the source now (for `series.csv`).
    pub fn front<const D: usize>(sim: &Simulation<D>, site: &Site<D>) -> Real {
        sim.travel(site.map.source_top)
    }

    /// Takes the current state into the hazard maps.
    /// The hazard maps so far.
    pub fn hazard(&self) -> &HazardMaps {
        &self.hazard
    }

    pub fn hazard_mut(&mut self) -> &mut HazardMaps {
        &mut self.hazard
    }

    pub fn update<const D: usize>(&mut self, sim: &Simulation<D>, site: &Site<D>) {
        let now = snapshot(sim, site);
        self.hazard.update(&now, sim.time);
    }

    /// The hazard maps (rasters and pictures, into `out`) and the headline numbers.
    pub fn finish<const D: usize>(
        &self,
        sim: &Simulation<D>,
        site: &Site<D>,
        out: &Path,
        series: &[SeriesRow],
    ) -> anyhow::Result<FieldResults> {
        let case = sim.case();
        let deposit = snapshot(sim, site);
        let area = site.map.ground.cell * if D == 3 { site.map.ground.cell } else { 1.0 };
        // What the flow took from the erodible layer, and the layer's
        // volume in the soil's: taken by the growth rate, the bed's loss
        // and the particles made of it; resolved, its depth at t = 0 less
        // what is left in place, and the whole layer.
        let (erosion, layer) = match &sim.entrainment {
            Some(thin) => {
                let loss = thin.erosion_on::<D>(&site.map.ground, &site.bed);
                (Some(loss), thin.entrained())
            }
            None => {
                let erosion = (!self.erodible.is_empty()).then(|| {
                    let left = ground(sim, site).depth;
                    let taken = self.erodible.iter().zip(&left);
                    taken.map(|(a, b)| a - b).collect()
                });
                (erosion, self.erodible.iter().sum::<Real>() * area)
            }
        };
        let erosion = erosion.as_deref();
        write_maps::<D>(
            out,
            &case.name,
            &site.map,
            &self.hazard,
            &deposit,
            (&self.release, erosion),
        )?;
        let mean_speeds: Vec<(Real, Real)> = series.iter().map(|r| (r.t, r.mean_speed)).collect();
        let mut results = FieldResults::new(
            &site.map,
            &self.hazard,
            &deposit,
            (
                sim.initial_volume() + sim.lost_volume - layer,
                sim.lost_volume,
                erosion,
            ),
            &mean_speeds,
            &case.output,
            case.resolution.dx,
        );
        results.unmade_volume_m3 = sim.entrainment.as_ref().map(|e| e.unmade());
        Ok(results)
    }
}

/// Depth, speed and energy of the flow now on the site's grid
/// (`Simulation::in_flow`).
fn snapshot<const D: usize>(sim: &Simulation<D>, site: &Site<D>) -> Snapshot {
    let dx = sim.case().resolution.dx;
    Snapshot::of(&site.map.ground, &sim.soil, dx, &sim.densities(), |i| {
        sim.in_flow(i)
    })
}

/// The same of what is left in place of an erodible layer.
fn ground<const D: usize>(sim: &Simulation<D>, site: &Site<D>) -> Snapshot {
    let dx = sim.case().resolution.dx;
    Snapshot::of(&site.map.ground, &sim.soil, dx, &sim.densities(), |i| {
        !sim.in_flow(i)
    })
}

/// A map's file stem, title and unit.
type MapName = (&'static str, &'static str, &'static str);

/// The hazard maps' files.
const MAPS: [MapName; 7] = [
    ("deposit_thickness", "final deposit thickness", "m"),
    ("max_depth", "maximum flow depth", "m"),
    ("max_speed", "maximum speed", "m/s"),
    ("max_energy", "maximum kinetic-energy density", "J/m2"),
    ("max_pressure", "maximum dynamic pressure rho |v|^2", "kPa"),
    ("arrival_time", "arrival time", "s"),
    ("release_thickness", "release thickness at t = 0", "m"),
];

/// The map of what the flow took from an erodible layer.
const EROSION: MapName = ("erosion_depth", "erosion depth (entrained)", "m");

/// Writes every map as a raster on the terrain's grid (in its format and
/// georeference; in 2D as `hazard.csv` along x) and as a PNG over a
/// hillshade. Cells the flow never reached hold no data; `release` is the
/// depth at t = 0 (the release thickness, which `talus compare` subtracts
/// from the deposit for a DEM of difference).
fn write_maps<const D: usize>(
    dir: &Path,
    case_name: &str,
    map: &Map,
    maps: &HazardMaps,
    deposit: &Snapshot,
    (release, erosion): (&[Real], Option<&[Real]>),
) -> anyhow::Result<()> {
    let reached = |k: usize| maps.max_depth[k] > maps.threshold;
    let masked = |values: &[Real]| -> Vec<Real> {
        (0..values.len())
            .map(|k| if reached(k) { values[k] } else { Real::NAN })
            .collect()
    };
    let thicker = |depth: &[Real]| -> Vec<Real> {
        depth
            .iter()
            .map(|&d| if d > maps.threshold { d } else { Real::NAN })
            .collect()
    };
    let layers = [
        thicker(&deposit.depth),
        masked(&maps.max_depth),
        masked(&maps.max_speed),
        masked(&maps.max_energy),
        masked(
            &maps
                .max_pressure
                .iter()
                .map(|p| 1e-3 * p)
                .collect::<Vec<_>>(),
        ),
        maps.arrival.clone(),
        thicker(release),
    ];
    let mut layers: Vec<_> = MAPS.iter().zip(layers).collect();
    if let Some(erosion) = erosion {
        // Every cell something was taken from (one particle is a depth of
        // dx^D over the cell's area), the threshold being the flow's.
        let taken = erosion
            .iter()
            .map(|&d| if d > 1e-9 { d } else { Real::NAN });
        layers.push((&EROSION, taken.collect()));
    }
    if D == 2 {
        return write_profile_csv(&dir.join("hazard.csv"), &map.ground, &layers);
    }
    for ((stem, title, unit), values) in &layers {
        let raster = Raster {
            values: values.clone(),
            ..map.ground.clone()
        };
        let file = dir.join(format!("{stem}.{}", map.extension));
        raster
            .write(&file)
            .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
        let png = dir.join(format!("{stem}.png"));
        plot::write_map_png(
            &png,
            &format!("{case_name}: {title}"),
            &map.ground,
            values,
            (unit, None),
        )
        .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))?;
    }
    Ok(())
}

/// The 2D maps, one row per cell along x.
fn write_profile_csv(
    path: &Path,
    ground: &Raster,
    layers: &[(&MapName, Vec<Real>)],
) -> anyhow::Result<()> {
    talus_solver::files::atomic_write(path, |w| {
        let names: Vec<&str> = layers.iter().map(|(m, _)| m.0).collect();
        writeln!(w, "x,ground,{}", names.join(","))?;
        for col in 0..ground.ncols {
            let (x, _) = ground.centre(0, col);
            let values: Vec<String> = layers
                .iter()
                .map(|(_, l)| {
                    if l[col].is_finite() {
                        format!("{:e}", l[col])
                    } else {
                        String::new()
                    }
                })
                .collect();
            writeln!(w, "{x:e},{:e},{}", ground.values[col], values.join(","))?;
        }
        Ok(())
    })
    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}
