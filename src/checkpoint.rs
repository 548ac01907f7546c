//! Checkpoints: everything a run needs to continue bit-identically (the
//! resolved case, how many of its stages have been applied, the soil state,
//! the clock, the report so far, the output bookkeeping and, from the CPU,
//! where its neighbour lists were built and the rates its next step starts
//! from), as
//! `checkpoint.bin` in the run folder: the magic `TALUSCKE` (the format's
//! version), one byte for the dimension, the CRC-32 of the payload (4 bytes,
//! little-endian), then the payload, the state encoded by postcard (serde).
//! Written atomically; read only when the checksum matches, so a damaged
//! file is refused rather than resumed into different results.

use crate::output::csv::SeriesRow;
use crate::report::Report;
use serde::{Deserialize, Serialize};
use std::path::Path;
use talus_sim::case::Case;
use talus_sim::entrainment::Entrainment;
use talus_sim::integrator::Resume;
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::files::atomic_write;
use talus_solver::particles::Soil;
use talus_solver::space::Real;

const MAGIC: &[u8; 8] = b"TALUSCKE";
pub const FILE: &str = "checkpoint.bin";

#[derive(Serialize, Deserialize)]
pub struct Checkpoint<const D: usize> {
    /// As JSON inside the postcard payload: the case has internally tagged
    /// enums (friction laws), which postcard cannot decode.
    #[serde(with = "json")]
    pub case: Case,
    pub soil: Soil<D>,
    pub time: Real,
    pub steps: u64,
    pub dt: Real,
    pub stages_applied: usize,
    pub next_output: Real,
    pub frames: Vec<(Real, String)>,
    pub series: Vec<SeriesRow>,
    pub report: Report,
    /// Volume of the soil that left the terrain so far.
    pub lost_volume: Real,
    /// A thin erodible layer's columns (`erodible.growth_rate`).
    pub entrainment: Option<Entrainment>,
    /// Wall seconds of all earlier segments of the run.
    pub wall_seconds: Real,
    /// The stepper's state (`integrator::Resume`): the CPU's lists and
    /// either device's rates the next half step is predicted from.
    pub integrator: Option<Resume<D>>,
}

impl<const D: usize> Checkpoint<D> {
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let bytes = postcard::to_stdvec(self).map_err(std::io::Error::other)?;
        atomic_write(&dir.join(FILE), |w| {
            w.write_all(MAGIC)?;
            w.write_all(&[D as u8])?;
            w.write_all(&crc32fast::hash(&bytes).to_le_bytes())?;
            w.write_all(&bytes)
        })
    }

    pub fn decode(payload: &[u8]) -> Result<Self, String> {
        postcard::from_bytes(payload).map_err(|e| format!("corrupt checkpoint: {e}"))
    }

    /// The simulation saved: its case's scene built anew, then the soil,
    /// the clock, the stages applied, the volume lost and the erodible
    /// layer's columns restored.
    pub fn simulation(&self) -> Result<Simulation<D>, String> {
        let scene = Scene::build(&self.case)?;
        let mut sim = Simulation::restore(
            self.case.clone(),
            scene,
            self.soil.clone(),
            (self.time, self.steps),
            self.stages_applied,
            self.entrainment.clone(),
        )?;
        sim.dt = self.dt;
        sim.lost_volume = self.lost_volume;
        Ok(sim)
    }
}

/// Serde of a value as a JSON string.
mod json {
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::DeserializeOwned};

    pub fn serialize<T: Serialize, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        serde_json::to_string(v)
            .map_err(serde::ser::Error::custom)?
            .serialize(s)
    }

    pub fn deserialize<'de, T: DeserializeOwned, D: Deserializer<'de>>(
        d: D,
    ) -> Result<T, D::Error> {
        serde_json::from_str(&String::deserialize(d)?).map_err(serde::de::Error::custom)
    }
}

/// Reads a checkpoint file: its dimension and its encoded payload, the
/// checksum verified.
pub fn read(dir: &Path) -> Result<(usize, Vec<u8>), String> {
    let path = dir.join(FILE);
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() < 13 || &bytes[..5] != b"TALUS" || !matches!(bytes[8], 2 | 3) {
        return Err(format!("{}: not a talus checkpoint", path.display()));
    }
    if &bytes[..8] != MAGIC {
        return Err(format!(
            "{}: a checkpoint of another version of talus (format {}, expected {}); \
             run the case again",
            path.display(),
            String::from_utf8_lossy(&bytes[5..8]),
            String::from_utf8_lossy(&MAGIC[5..])
        ));
    }
    let stored = u32::from_le_bytes(bytes[9..13].try_into().expect("4 bytes"));
    let payload = bytes[13..].to_vec();
    if crc32fast::hash(&payload) != stored {
        return Err(format!(
            "{}: damaged (its checksum does not match its contents): it was changed or \
             truncated after it was written; run the case again",
            path.display()
        ));
    }
    Ok((bytes[8] as usize, payload))
}
