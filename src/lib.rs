//! talus: smoothed particle hydrodynamics of granular flows and landslides,
//! with the viscous elasto-plastic model of Zhang et al. (Drucker-Prager
//! solid regime, artificial-viscosity or mu(I) liquid regime, artificial
//! stress, Yang-Liu kernel). See `docs/PHYSICS.md` for the equations and
//! `ARCHITECTURE.md` for the map of the modules.
//!
//! Data flows one way: a `case::Case` (TOML, validated, never changed
//! after) builds a `scene::Scene` (a tank or a field site), which the
//! `simulation::Simulation` takes (particles, materials, clock); the
//! `integrator::Integrator` advances it with the pair sums of `physics` and
//! the stress update of `material`; `run` drives the time loop, the
//! `report` of the case's kind measures it, and `output` writes the files.

pub mod bench;
pub mod boundary;
pub mod case;
pub mod compare;
pub mod contact;
pub mod dissipation;
pub mod entrainment;
pub mod files;
pub mod folder;
pub mod friction_law;
pub mod gpu;
pub mod hazard;
pub mod integrator;
pub mod kernel;
pub mod material;
pub mod measure;
pub mod neighbours;
pub mod output;
pub mod pair;
pub mod particles;
pub mod physics;
pub mod plan;
pub mod report;
pub mod run;
pub mod scene;
pub mod simulation;
pub mod space;
pub mod stages;
pub mod sweep;
pub mod terrain;
pub mod validate;
