//! The report of a field case: the hazard maps (`hazard`) taken after every
//! step, and at the end their rasters and pictures with the field's headline
//! numbers (runout, H/L, areas, volumes, time to rest, gauges).

use super::hazard::{self, FieldResults, HazardMaps, Snapshot};
use crate::output::csv::SeriesRow;
use crate::scene::Site;
use crate::simulation::Simulation;
use crate::space::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;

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
        hazard::write::<D>(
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
