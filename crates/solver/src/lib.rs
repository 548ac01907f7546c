//! talus-solver: the SPH formulas of talus, generic over the dimension `D`
//! (2 or 3). The kernel and its gradient (`kernel`), the neighbour search
//! and the pair pass (`neighbours`, `pair`), the particles (`particles`),
//! the material (`material`: Drucker-Prager, the Jaumann rate, the return
//! mapping, mu(I)), the pair sums of the step (`physics`: continuity,
//! velocity gradient, momentum, artificial stress), the dissipation
//! (`dissipation`), the walls and their friction (`boundary`,
//! `friction_law`), and what is measured of the soil (`measure`). Nothing
//! here knows a case file: `talus-sim` assembles these into a simulation.
//! The equations are in docs/PHYSICS.md.

pub mod boundary;
pub mod dissipation;
pub mod files;
pub mod friction_law;
pub mod kernel;
pub mod material;
pub mod measure;
pub mod neighbours;
pub mod pair;
pub mod particles;
pub mod physics;
pub mod space;
