//! A pair of particles as the pair sums see it: one side of the pair (a
//! soil particle, or a wall particle's image of one, `boundary::images`),
//! and what one pass over a particle's wall neighbours sums (`physics`; the
//! soil pairs go through `neighbours::NeighbourList::for_each_pair`
//! instead).

use crate::space::{Matrix, Real, SymD, Vector};

/// One side of a pair, as the pair function sees it.
#[derive(Clone, Copy, Debug)]
pub struct Side<const D: usize> {
    pub(crate) v: Vector<D>,
    pub(crate) rho: Real,
    /// The volume `V = m/rho` (the mass is `rho V`).
    pub(crate) volume: Real,
    /// The in-plane stress.
    pub(crate) stress: SymD<D>,
    /// Index into the material table (sound speed, viscosity alpha).
    pub(crate) material: u16,
    /// Index of the particle's artificial stress in `physics::Buffers::arts`, or
    /// `physics::NO_ART` (most particles are compressed and have none).
    pub(crate) art: u32,
}

/// A wall particle's image of a soil particle (`boundary::images`): the
/// particle's density, material and stress seen through the wall, the
/// image's velocity and the wall particle's volume.
#[derive(Clone, Copy, Debug)]
pub struct Image<const D: usize> {
    pub(crate) v: Vector<D>,
    pub(crate) volume: Real,
    /// The wall's unit normal n where the image is the mirror image, whose
    /// stress is `M sigma M` with `M = I - 2 n n^T`; none where it is the
    /// particle's own stress (no slip).
    pub(crate) mirror: Option<Vector<D>>,
}

impl<const D: usize> Image<D> {
    /// `sigma_j g` of the image of a particle of stress `sigma`: `M sigma M
    /// g` as two reflections `u - 2 n (n . u)` around one product (the two
    /// matrix products of `M sigma M` per wall pair are not formed).
    #[inline(always)]
    pub(crate) fn stress_times(&self, sigma: &SymD<D>, g: &Vector<D>) -> Vector<D> {
        match &self.mirror {
            Some(n) => reflect(n, &sigma.apply(&reflect(n, g))),
            None => sigma.apply(g),
        }
    }
}

/// `M u = u - 2 n (n . u)`, the reflection across the plane of unit normal n.
#[inline(always)]
pub(crate) fn reflect<const D: usize>(n: &Vector<D>, u: &Vector<D>) -> Vector<D> {
    u - n * (2.0 * n.dot(u))
}

/// What one pass over a particle's wall neighbours sums: `add` takes each
/// wall image inside the support, `x_ij = x_i - x_j` with `r^2 = |x_ij|^2 > 0`
/// (inlined where `boundary::add_images` calls it, so that each pass
/// compiles to loops without calls).
/// `art_j` is j's artificial stress, where it has one.
pub(crate) trait PairSum<const D: usize> {
    fn add(&mut self, xij: &Vector<D>, r2: Real, j: &Image<D>, art_j: Option<&Matrix<D>>);
    /// Called once before the wall neighbours.
    fn begin_walls(&mut self) {}
    /// Called for each friction wall neighbour, with its normal.
    fn friction_wall(&mut self, _normal: &Vector<D>) {}
    /// Called before each wall neighbour is added, with its normal.
    fn wall_normal(&mut self, _normal: &Vector<D>) {}
}
