//! talus: smoothed particle hydrodynamics of granular flows and landslides,
//! with the viscous elasto-plastic model of Zhang et al. (Drucker-Prager
//! solid regime, artificial-viscosity or mu(I) liquid regime, artificial
//! stress, Yang-Liu kernel). See `docs/PHYSICS.md` for the equations and
//! `ARCHITECTURE.md` for the map of the crates and modules.
//!
//! This crate is the workflow over the layers below it: `run` drives the
//! time loop of a `talus_sim` simulation on either device (`talus_gpu`),
//! the `report` of the case's kind measures it and `output` writes the
//! files; `folder` reads a finished run back, for `compare`, `sweep` and
//! the pages; `validate` runs the laboratory suite, `bench` the benchmarks
//! and `plan` is `talus check`. The lower layers' modules are re-exported
//! under their names (`talus::case`, `talus::integrator`, ...), so the
//! command line, the tests and the Python package read one library.

pub use talus_gpu as gpu;
pub use talus_sim::{
    case, contact, entrainment, hazard, integrator, scene, simulation, stages, terrain,
};
pub use talus_solver::{
    boundary, dissipation, files, friction_law, kernel, material, measure, neighbours, pair,
    particles, physics, space,
};

pub mod bench;
pub mod checkpoint;
pub mod compare;
pub mod folder;
pub mod output;
pub mod plan;
pub mod report;
pub mod run;
pub mod stepper;
pub mod sweep;
pub mod validate;
