//! What a run measures of its kind of case and reports at the end (the run
//! loop, `run`, calls it): a tank case's free-surface profiles, velocity
//! fields and headline (`tank`); a field case's hazard maps and results
//! (`field`, on the maps of `hazard`).

pub mod field;
pub mod page;
pub mod tank;

use crate::output::csv::SeriesRow;
use field::FieldReport;
use serde::{Deserialize, Serialize};
use std::path::Path;
use talus_sim::hazard::{FieldResults, HazardMaps};
use talus_sim::simulation::Simulation;
use talus_solver::measure::{Headline, Profile};
use talus_solver::space::Real;
use tank::{TankReport, TimedProfile};

/// The report of a run, by the kind of its case (kept in the checkpoint).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Report {
    Tank(TankReport),
    Field(FieldReport),
}

/// What a finished run reports, as `summary.json` holds it.
#[derive(Default)]
pub struct Results {
    /// Tank cases: front, height at the wall, errors against the reference.
    pub headline: Option<Headline>,
    /// Field cases: runout, H/L, areas, volumes, time to rest, gauges.
    pub field: Option<FieldResults>,
    /// Tank cases: the free surface at each of `output.profile_times`.
    pub profiles: Vec<TimedProfile>,
    /// Tank cases: the free surface at the end.
    pub final_profile: Profile,
}

impl Report {
    /// Nothing measured yet: a field case's report when the simulation has a site.
    pub fn new<const D: usize>(sim: &Simulation<D>) -> Self {
        match &sim.site {
            Some(site) => Report::Field(FieldReport::new(sim, site)),
            None => Report::Tank(TankReport::default()),
        }
    }

    /// Takes the state after a step.
    pub fn update<const D: usize>(&mut self, sim: &Simulation<D>) {
        if let (Report::Field(r), Some(site)) = (self, &sim.site) {
            r.update(sim, site);
        }
    }

    /// A field case's hazard maps so far (None in a tank).
    pub fn hazard(&self) -> Option<&HazardMaps> {
        match self {
            Report::Field(r) => Some(r.hazard()),
            Report::Tank(_) => None,
        }
    }

    /// The same, to be replaced (by the device's).
    pub fn hazard_mut(&mut self) -> Option<&mut HazardMaps> {
        match self {
            Report::Field(r) => Some(r.hazard_mut()),
            Report::Tank(_) => None,
        }
    }

    /// The outputs due at the output stop `t`, into `out`.
    pub fn stop<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        t: Real,
        out: &Path,
    ) -> anyhow::Result<()> {
        match self {
            Report::Tank(r) => r.stop(sim, t, out),
            Report::Field(_) => Ok(()),
        }
    }

    /// The front and the height at the wall (NaN on terrain) for `series.csv`.
    pub fn front<const D: usize>(&self, sim: &Simulation<D>) -> (Real, Real) {
        match (self, &sim.site) {
            (Report::Field(_), Some(site)) => (FieldReport::front(sim, site), Real::NAN),
            _ => TankReport::front(sim),
        }
    }

    /// The results at the end, with their files written into `out`.
    pub fn finish<const D: usize>(
        &self,
        sim: &Simulation<D>,
        out: &Path,
        series: &[SeriesRow],
    ) -> anyhow::Result<Results> {
        Ok(match (self, &sim.site) {
            (Report::Field(r), Some(site)) => Results {
                field: Some(r.finish(sim, site, out, series)?),
                ..Results::default()
            },
            (Report::Tank(r), _) => {
                let t = r.finish(sim, out)?;
                Results {
                    headline: Some(t.headline),
                    profiles: t.profiles,
                    final_profile: t.final_profile,
                    field: None,
                }
            }
            (Report::Field(_), None) => unreachable!("a field report has a site"),
        })
    }
}
