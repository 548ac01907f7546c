//! The boundary: fixed wall and terrain particles, what they show the soil
//! (images) and the basal friction they apply (docs/PHYSICS.md section 6;
//! the terrain contact that catches what gets past them is `contact`). One mechanism serves
//! the tank walls of laboratory cases and the terrain of field cases: both
//! are `Walls`, both take one of the `WallCondition`s, and friction acts on
//! the walls' normal push in both.
//!
//! - `images`: in each soil-wall pair the wall side is an image of the soil
//!   particle (Bui et al. 2008 style, as docs/PHYSICS.md section 6 suggests):
//!   its density, stress and artificial stress, and its velocity reversed
//!   (no slip) or mirrored across the wall (free slip, friction).
//! - `friction`: the normal load and the Coulomb impulse on it, by the
//!   case's law (`friction_law`).
//! - `dissipation`: the viscosity and the dissipative pressure jump on
//!   soil-wall pairs (the jump along the wall's normal).

mod dissipation;
pub mod friction;
mod images;
mod walls;

pub(crate) use dissipation::wall_jump;
pub(crate) use images::{add_images, hydrostatic_pressure};
pub use walls::Walls;

use serde::{Deserialize, Serialize};

/// Velocity condition on walls and floors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, strum::EnumIter)]
#[serde(rename_all = "snake_case")]
pub enum WallCondition {
    /// The image's velocity is `-v_i`: the wall drags through the viscosity.
    #[default]
    NoSlip,
    /// The image is the mirror image: no tangential traction.
    FreeSlip,
    /// Free slip plus Coulomb friction on the normal push by the case's
    /// friction law (`friction`).
    Friction,
}

/// The pressure a wall image shows besides the soil particle's own stress.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallPressure {
    /// The particle's own stress only (Bui et al. 2008): a particle must hold
    /// a compressive stress to stand on the wall.
    #[default]
    Image,
    /// The particle's stress plus the hydrostatic pressure of the material
    /// between it and the wall particle, `rho_i max(0, g.(x_w - x_i))`
    /// (Adami, Hu & Adams 2012, Eq. 27, the walls at rest): a stress-free
    /// particle rests on the wall, as a grain does.
    Hydrostatic,
}
