//! Particle storage: moving soil particles and fixed boundary particles, each
//! as a structure of arrays.

use crate::physics::WallCondition;
use crate::space::{Real, Tensor3, Vector};
use serde::{Deserialize, Serialize};

/// Moving (soil) particles.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Soil<const D: usize> {
    pub x: Vec<Vector<D>>,
    pub v: Vec<Vector<D>>,
    pub rho: Vec<Real>,
    /// Total (elasto-plastic) Cauchy stress, tension-positive, 3x3.
    pub sigma: Vec<Tensor3>,
    /// Accumulated deviatoric plastic strain.
    pub adps: Vec<Real>,
    /// Initial positions, for displacements and the moved region.
    pub x0: Vec<Vector<D>>,
    pub mass: Vec<Real>,
    /// Index into the simulation's material table.
    pub material: Vec<u16>,
}

impl<const D: usize> Soil<D> {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a particle at rest.
    pub fn push(&mut self, x: Vector<D>, rho: Real, mass: Real, sigma: Tensor3, material: u16) {
        self.x.push(x);
        self.v.push(Vector::<D>::zeros());
        self.rho.push(rho);
        self.sigma.push(sigma);
        self.adps.push(0.0);
        self.x0.push(x);
        self.mass.push(mass);
        self.material.push(material);
    }
}

/// Fixed boundary (wall, floor) particles. Their density, stress and velocity
/// are not stored: each soil particle lends them its own (see `physics`).
#[derive(Clone, Debug, Default)]
pub struct Walls<const D: usize> {
    pub x: Vec<Vector<D>>,
    /// Unit outward normal of the wall surface (into the soil), for free slip.
    pub normal: Vec<Vector<D>>,
    /// Velocity condition of each boundary particle.
    pub condition: Vec<WallCondition>,
    /// Volume of one boundary particle, dx^D.
    pub volume: Real,
}

impl<const D: usize> Walls<D> {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}
