//! What a wall particle of volume `V_w` shows to a soil particle: the soil
//! particle's density, and its velocity and stress extended across the wall.
//! No slip: `v_j = -v_i`, `sigma_j = sigma_i`, `R_j = R_i`. Free slip (and
//! friction): the mirror image under the reflection `M = I - 2 n n^T` of the
//! wall normal, `v_j = M v_i`, `sigma_j = M sigma_i M`, `R_j = M R_i M`: the
//! normal velocity reverses and so does the shear stress on the wall, which
//! therefore exerts no tangential traction (mirroring the velocity alone left
//! a shear traction that made particles along free-slip walls jitter). The
//! images need no wall state and no extra pass.

use super::{WallCondition, Walls};
use crate::neighbours::NeighbourList;
use crate::pair::{Image, PairSum, Side};
use crate::space::{Matrix, Real, Vector};

impl<const D: usize> Side<D> {
    /// The no-slip image (the same for every wall particle).
    #[inline(always)]
    fn no_slip_image(&self, wall_volume: Real) -> Image<D> {
        Image {
            v: -self.v,
            volume: wall_volume,
            mirror: None,
        }
    }

    /// The free-slip image across the wall of unit normal `n`.
    #[inline(always)]
    fn mirror_image(&self, n: &Vector<D>, wall_volume: Real) -> Image<D> {
        Image {
            v: crate::pair::reflect(n, &self.v),
            volume: wall_volume,
            mirror: Some(*n),
        }
    }
}

/// Adds the image of every wall particle inside the support of the soil
/// particle `me` at position `k` of `list`, now at `xi` (with artificial
/// stress `my_art`), to `sum`, in the list's order; friction walls also
/// report their normals.
#[inline(always)]
pub(crate) fn add_images<const D: usize>(
    walls: &Walls<D>,
    list: &NeighbourList<D>,
    (k, xi): (usize, &Vector<D>),
    me: &Side<D>,
    my_art: Option<&Matrix<D>>,
    sum: &mut impl PairSum<D>,
) {
    let no_slip = me.no_slip_image(walls.volume);
    sum.begin_walls();
    list.for_each_wall(k, xi, &walls.x, |j, xij, r2| {
        let condition = walls.condition[j];
        let n = &walls.normal[j];
        sum.wall_normal(n);
        if condition == WallCondition::NoSlip {
            return sum.add(xij, r2, &no_slip, my_art);
        }
        if condition == WallCondition::Friction {
            sum.friction_wall(n);
        }
        let art = my_art.map(|r| {
            let m = Matrix::<D>::identity() - n * n.transpose() * 2.0;
            m * r * m
        });
        sum.add(xij, r2, &me.mirror_image(n, walls.volume), art.as_ref())
    });
}

/// The hydrostatic pressure `rho_i max(0, g.(x_w - x_i))` of the material
/// between a soil particle of density `rho` and a wall particle at `x_ij =
/// x_i - x_w` under gravity `g` (Adami, Hu & Adams 2012, J. Comput. Phys.
/// 231, Eq. 27, for walls at rest; `WallPressure::Hydrostatic`): added to
/// the image's stress as `-p I`, zero where the wall is not below.
#[inline(always)]
pub(crate) fn hydrostatic_pressure<const D: usize>(
    rho: Real,
    g: &Vector<D>,
    xij: &Vector<D>,
) -> Real {
    rho * (-g.dot(xij)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hydrostatic_pressure_is_the_weight_above_a_wall_below() {
        let g = Vector::<2>::new(0.0, -9.81);
        // A wall particle 3 mm below (and 1 mm aside): rho g 3 mm.
        let below = hydrostatic_pressure(2000.0, &g, &Vector::<2>::new(0.001, 0.003));
        assert!((below - 2000.0 * 9.81 * 0.003).abs() < 1e-9);
        // Level with the particle or above it: none.
        assert_eq!(
            hydrostatic_pressure(2000.0, &g, &Vector::<2>::new(0.003, 0.0)),
            0.0
        );
        assert_eq!(
            hydrostatic_pressure(2000.0, &g, &Vector::<2>::new(0.0, -0.003)),
            0.0
        );
        // On a tilted frame the depth is taken along gravity.
        let t = (16.0 as Real).to_radians();
        let tilted = Vector::<2>::new(9.81 * t.sin(), -9.81 * t.cos());
        let p = hydrostatic_pressure(1.0, &tilted, &Vector::<2>::new(-0.01, 0.003));
        assert!((p - 9.81 * (0.01 * t.sin() + 0.003 * t.cos())).abs() < 1e-12);
    }
}
