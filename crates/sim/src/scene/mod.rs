//! The scene a case starts from: its soil particles at rest, the boundary
//! particles of its walls or terrain, and the box the soil must stay in.
//! One builder per kind of case (`case::Setup`): `tank` (a soil column in a
//! tank) and `field` (a release on real terrain, whose site also carries the
//! bed for the terrain contact and the grid of the hazard maps).

pub mod field;
pub mod layer;
pub mod rest;
pub mod tank;

use crate::case::{Case, InitialState, InitialStress, Setup};
use talus_solver::boundary::Walls;
use talus_solver::particles::Soil;
use talus_solver::space::{Real, Tensor3, Vector};

pub use field::{Map, Site};

/// The particles of a case at t = 0 and the space they move in.
pub struct Scene<const D: usize> {
    pub soil: Soil<D>,
    pub walls: Walls<D>,
    /// The box the soil must stay in: leaving it means the run diverged (a
    /// tank) or the flow left the terrain (a field case).
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    /// A field case's site; None for a tank.
    pub site: Option<Site<D>>,
}

impl<const D: usize> Scene<D> {
    /// Builds the scene of a case (a field case reads its rasters: the
    /// error names the key, the file and the problem).
    pub fn build(case: &Case) -> Result<Self, String> {
        assert_eq!(
            case.dimension, D,
            "case dimension and scene dimension differ"
        );
        match case.setup() {
            Setup::Tank { column, domain } => Ok(tank::build(case, column, domain)),
            Setup::Field { terrain, release } => field::build(case, terrain, release),
        }
    }
}

/// The initial stress under an overburden of `layers` (`(density,
/// thickness)` from the top of the soil down; `initial_stress` keys):
/// geostatic `sigma_v = -g sum rho_k t_k` on the vertical axis and
/// `sigma_h = K0 sigma_v` on the others (the out-of-plane one included), g
/// the gravity normal to the ground; or zero.
pub(crate) fn initial_stress<const D: usize>(
    keys: &InitialStress,
    g: Real,
    layers: &[(Real, Real)],
) -> Tensor3 {
    match keys.state {
        InitialState::Geostatic => {
            let k0 = keys.k0.expect("resolved");
            let sv = layers.iter().map(|&(rho, t)| -rho * g * t).sum::<Real>();
            let mut s = Tensor3::from_diagonal_element(k0 * sv);
            s[(D - 1, D - 1)] = sv;
            s
        }
        InitialState::Zero => Tensor3::zeros(),
    }
}
