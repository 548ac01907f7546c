//! talus-sim: a case set up and stepped. A `case::Case` (the TOML case
//! file, validated, never changed after) builds a `scene::Scene` (a tank,
//! or a field site on its `terrain`), which the `simulation::Simulation`
//! takes (particles, the materials the `stages` make current, the
//! `entrainment` of an erodible layer, the clock); the
//! `integrator::Integrator` advances it with the pair sums and the stress
//! update of `talus-solver`, and the terrain `contact`; `hazard` maps what
//! a field flow does on the terrain's grid.

pub mod case;
pub mod contact;
pub mod entrainment;
pub mod hazard;
pub mod integrator;
pub mod scene;
pub mod simulation;
pub mod stages;
pub mod terrain;
