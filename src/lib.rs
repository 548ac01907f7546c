//! talus: smoothed particle hydrodynamics of granular flows and landslides,
//! with the viscous elasto-plastic model of Zhang et al. (Drucker-Prager
//! solid regime, artificial-viscosity or mu(I) liquid regime, artificial
//! stress, Yang-Liu kernel). See `shared/PHYSICS.md` for the equations.
//!
//! Data flows one way: a `case::Case` (TOML) builds a
//! `simulation::Simulation` (particles), the `integrator` advances it with
//! the pair sums of `physics` and the stress update of `material`, and
//! `run` writes the `output` files; `validate` runs the laboratory suite.

pub mod bench;
pub mod boundary;
pub mod case;
pub mod dissipation;
pub mod files;
pub mod integrator;
pub mod kernel;
pub mod material;
pub mod measure;
pub mod neighbours;
pub mod output;
pub mod pair;
pub mod particles;
pub mod physics;
pub mod run;
pub mod simulation;
pub mod space;
pub mod terrain;
pub mod validate;
