//! `summary.json`: what ran, how fast, how it ended, and its headline results.

use crate::report::tank::TimedProfile;
use serde::Serialize;
use std::path::Path;
use talus_sim::case::Case;
use talus_sim::hazard::FieldResults;
use talus_sim::stages::AppliedStage;
use talus_solver::files::atomic_write;
use talus_solver::measure::{Headline, Profile};
use talus_solver::space::Real;

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Completed,
    Diverged,
    Interrupted,
    /// An output could not be written (a full disk, a folder taken away):
    /// the diagnosis names the file; the last checkpoint is kept.
    Failed,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Status::Completed => "completed",
            Status::Diverged => "diverged",
            Status::Interrupted => "interrupted",
            Status::Failed => "failed",
        })
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Particles {
    pub soil: usize,
    /// The case's boundary particles: its walls, or its whole terrain.
    pub boundary: usize,
    /// A field case: the most of its terrain's particles held at once,
    /// near the flow (`scene::layer::TerrainParticles`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boundary_held: Option<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub case: String,
    pub dimension: usize,
    pub particles: Particles,
    pub steps: u64,
    pub simulated_time_s: Real,
    pub wall_seconds: Real,
    /// The process's peak resident memory when its steps ended, bytes
    /// (Linux `VmHWM`; 0 where unknown): what `talus check` estimates.
    /// The animation and the page are drawn after it.
    pub peak_resident_bytes: u64,
    /// Soil particle-steps per wall second.
    pub particle_steps_per_second: Real,
    pub threads: usize,
    /// Where the steps were taken: "cpu", or "gpu: " and the adapter.
    pub device: String,
    pub status: Status,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diagnosis: Option<String>,
    pub smoothing_length_m: Real,
    pub last_dt_s: Real,
    /// Tank cases: front, height at the wall, errors against the reference.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub headline: Option<Headline>,
    /// Field cases: runout, H/L, areas, volumes, time to rest, gauges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldResults>,
    /// The free surface at each of `output.profile_times` (heights in profiles.csv).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub profiles: Vec<TimedProfile>,
    /// The free surface at the end (its front and height are in `headline`).
    #[serde(skip)]
    pub final_profile: Profile,
    /// The case as it was given, with every default filled in: exactly
    /// what ran (stages change the material, never this).
    pub settings: Case,
    /// The stages applied, in time order, each with the whole material it made.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stages_applied: Vec<AppliedStage>,
}

impl Summary {
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("summary serialises");
        atomic_write(path, |w| w.write_all(json.as_bytes()))
    }
}
