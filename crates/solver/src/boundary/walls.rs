//! Fixed boundary particles.

use super::WallCondition;
use crate::space::{Real, Vector};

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
    /// The same particles in the order `order` (indices into `self`).
    pub fn permuted(&self, order: &[u32]) -> Self {
        let pick = |k: &u32| *k as usize;
        Self {
            x: order.iter().map(|k| self.x[pick(k)]).collect(),
            normal: order.iter().map(|k| self.normal[pick(k)]).collect(),
            condition: order.iter().map(|k| self.condition[pick(k)]).collect(),
            volume: self.volume,
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}
