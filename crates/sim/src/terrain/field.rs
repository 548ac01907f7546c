//! Scalar fields over the plan (the axes before the vertical one): terrain
//! heights, release thickness and depth. One trait for rasters (3D), tables
//! along x (profiles, 2D and 3D) and their combinations, so that the site is
//! built by one source for both dimensions.

use super::raster::Raster;
use talus_solver::space::{Real, Vector};

/// A value at each plan position (the last component of the argument is
/// ignored), or None where the field is not defined.
pub trait Field<const D: usize>: Send + Sync {
    fn at(&self, plan: &Vector<D>) -> Option<Real>;
}

impl<const D: usize, F: Fn(&Vector<D>) -> Option<Real> + Send + Sync> Field<D> for F {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        self(plan)
    }
}

/// A raster's bilinear value (`Raster::sample`) at map point (x, y): a DEM.
/// A raster covers the plan of a 3D case only; in 2D it is nowhere defined
/// (case validation refuses rasters there).
pub struct Bilinear<'a>(pub &'a Raster);

impl<const D: usize> Field<D> for Bilinear<'_> {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        (D == 3).then(|| self.0.sample(plan[0], plan[1])).flatten()
    }
}

/// The value of the raster cell that contains the point (a thickness or
/// a mask: sums over lattice columns then keep the raster's volume).
pub struct Cells<'a>(pub &'a Raster);

impl<const D: usize> Field<D> for Cells<'_> {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        if D != 3 {
            return None;
        }
        let r = self.0;
        let col = ((plan[0] - r.x0) / r.cell).floor();
        let from_bottom = ((plan[1] - r.y0) / r.cell).floor();
        if col < 0.0 || from_bottom < 0.0 {
            return None;
        }
        let (col, from_bottom) = (col as usize, from_bottom as usize);
        if col >= r.ncols || from_bottom >= r.nrows {
            return None;
        }
        let v = r.get(r.nrows - 1 - from_bottom, col);
        v.is_finite().then_some(v)
    }
}

/// A piecewise-linear table `[[s, value], ...]` (s increasing) along plan
/// axis `axis`; None outside its range.
#[derive(Clone, Debug)]
pub struct Table<'a> {
    pub points: &'a [[Real; 2]],
    pub axis: usize,
}

impl<const D: usize> Field<D> for Table<'_> {
    fn at(&self, plan: &Vector<D>) -> Option<Real> {
        interpolate(self.points, plan[self.axis])
    }
}

/// Linear interpolation in `[[s, value], ...]`, None outside `[s_0, s_last]`.
pub fn interpolate(points: &[[Real; 2]], s: Real) -> Option<Real> {
    let k = points.partition_point(|p| p[0] < s);
    if k == 0 {
        return points.first().filter(|p| p[0] == s).map(|p| p[1]);
    }
    let [s1, v1] = *points.get(k)?;
    let [s0, v0] = points[k - 1];
    Some(v0 + (v1 - v0) * (s - s0) / (s1 - s0))
}

/// The unit upward normal of the surface `z = field(plan)` at `plan`, from
/// central differences over `step` along each plan axis (one-sided where
/// the field ends, level where it is defined at `plan` alone).
pub fn normal<const D: usize>(field: &impl Field<D>, plan: &Vector<D>, step: Real) -> Vector<D> {
    let up = D - 1;
    let mut n = Vector::<D>::zeros();
    n[up] = 1.0;
    let Some(z) = field.at(plan) else {
        return n;
    };
    for a in 0..up {
        let shifted = |d: Real| {
            let mut p = *plan;
            p[a] += d;
            field.at(&p)
        };
        n[a] = -match (shifted(-step), shifted(step)) {
            (Some(lo), Some(hi)) => (hi - lo) / (2.0 * step),
            (None, Some(hi)) => (hi - z) / step,
            (Some(lo), None) => (z - lo) / step,
            (None, None) => 0.0,
        };
    }
    n.normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_interpolate_inside_their_range_only() {
        let t = [[0.0, 1.0], [2.0, 3.0], [3.0, 0.0]];
        assert_eq!(interpolate(&t, 0.0), Some(1.0));
        assert_eq!(interpolate(&t, 1.0), Some(2.0));
        assert_eq!(interpolate(&t, 2.5), Some(1.5));
        assert_eq!(interpolate(&t, 3.0), Some(0.0));
        assert_eq!(interpolate(&t, -0.1), None);
        assert_eq!(interpolate(&t, 3.1), None);
    }

    #[test]
    fn cells_take_the_value_of_the_cell_containing_the_point() {
        // 2 x 3 cells of 10 m from (100, 200); rows from the top.
        let r = Raster {
            ncols: 3,
            nrows: 2,
            x0: 100.0,
            y0: 200.0,
            cell: 10.0,
            values: vec![1.0, 2.0, 3.0, 4.0, Real::NAN, 6.0],
            nodata: -9999.0,
            geokeys: None,
        };
        let at = |x: Real, y: Real| Field::<3>::at(&Cells(&r), &Vector::<3>::new(x, y, 0.0));
        assert_eq!(at(101.0, 219.0), Some(1.0));
        assert_eq!(at(129.9, 219.0), Some(3.0));
        assert_eq!(at(101.0, 201.0), Some(4.0));
        assert_eq!(at(115.0, 205.0), None);
        assert_eq!(at(99.0, 205.0), None);
        assert_eq!(at(131.0, 205.0), None);
        assert_eq!(
            Field::<2>::at(&Cells(&r), &Vector::<2>::new(101.0, 0.0)),
            None
        );
    }

    #[test]
    fn the_normal_of_a_plane_is_exact() {
        let plane = |p: &Vector<3>| Some(1.0 + 0.5 * p[0] - 0.25 * p[1]);
        let n = normal(&plane, &Vector::<3>::new(2.0, 3.0, 0.0), 0.1);
        assert!((n - Vector::<3>::new(-0.5, 0.25, 1.0).normalize()).norm() < 1e-12);
        let line = |p: &Vector<2>| (p[0] >= 0.0).then(|| 2.0 * p[0]);
        // One-sided at the end of the field.
        let n = normal(&line, &Vector::<2>::new(0.0, 0.0), 0.1);
        assert!((n - Vector::<2>::new(-2.0, 1.0).normalize()).norm() < 1e-12);
    }
}
