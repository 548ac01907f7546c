//! What a run measures: the free-surface profile, the front, the region that
//! moved, the velocity field on the mid-plane, and their errors against
//! measured data.
//!
//! Profile rule: bins of one dx along x from the wall (x = 0); a bin's height is
//! the highest soil particle centre in it plus dx/2 (the top of its cell), over
//! all y in 3D. Isolated particles: the deposit is the run of occupied bins
//! from the wall in which gaps of at most `GAP_BINS` empty bins are bridged;
//! bins beyond a larger gap (particles thrown ahead) do not count.

use crate::kernel::Kernel;
use crate::neighbours::CellList;
use crate::particles::Soil;
use crate::space::{Real, Vector};
use serde::{Deserialize, Serialize};

/// Empty bins bridged inside the deposit.
pub const GAP_BINS: usize = 2;

/// Height, in spacings, of a bin at least two particles thick (`Profile::thick_front`).
pub const THICK_LAYERS: Real = 1.75;

/// Heights of the deposit on bins `[k dx, (k+1) dx)`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Profile {
    pub dx: Real,
    pub heights: Vec<Real>,
}

impl Profile {
    /// Top of the particles selected by `keep`, per bin (0 where empty).
    pub fn of<const D: usize>(soil: &Soil<D>, dx: Real, keep: impl Fn(usize) -> bool) -> Self {
        let mut heights: Vec<Real> = Vec::new();
        for i in (0..soil.len()).filter(|&i| keep(i)) {
            let x = soil.x[i][0];
            if x < 0.0 {
                continue;
            }
            let k = (x / dx) as usize;
            if k >= heights.len() {
                heights.resize(k + 1, 0.0);
            }
            heights[k] = heights[k].max(soil.x[i][D - 1] + 0.5 * dx);
        }
        Self { dx, heights }
    }

    /// The free surface of the soil selected by `keep` (the flow: all of
    /// it but an erodible layer left in place, `Simulation::in_flow`).
    pub fn surface<const D: usize>(soil: &Soil<D>, dx: Real, keep: impl Fn(usize) -> bool) -> Self {
        let p = Self::of(soil, dx, keep);
        let n = p.deposit_bins();
        Self {
            dx,
            heights: p.heights[..n].to_vec(),
        }
    }

    /// Number of bins of the deposit (from the wall, gaps of `GAP_BINS` bridged).
    fn deposit_bins(&self) -> usize {
        let mut end = 0;
        let mut gap = 0;
        for (k, &h) in self.heights.iter().enumerate() {
            if h > 0.0 {
                end = k + 1;
                gap = 0;
            } else {
                gap += 1;
                if gap > GAP_BINS {
                    break;
                }
            }
        }
        end
    }

    /// The front (toe): right edge of the deposit's last bin, m.
    pub fn front(&self) -> Real {
        self.deposit_bins() as Real * self.dx
    }

    /// The front of the deposit at least two particles thick: the right
    /// edge of the deposit's last bin whose height is at least
    /// `THICK_LAYERS` dx (a second layer's top, allowing a quarter spacing
    /// of settling), m. Unlike `front` it ignores a trailing sheet one
    /// particle thick.
    pub fn thick_front(&self) -> Real {
        let n = self.deposit_bins();
        let thick = THICK_LAYERS * self.dx;
        self.heights[..n]
            .iter()
            .rposition(|&h| h >= thick)
            .map_or(0.0, |k| (k + 1) as Real * self.dx)
    }

    /// Height of the first bin (at the wall), m.
    pub fn height_at_wall(&self) -> Real {
        self.heights.first().copied().unwrap_or(0.0)
    }

    /// Height at x by linear interpolation between bin centres (0 beyond the deposit).
    pub fn height_at(&self, x: Real) -> Real {
        let n = self.heights.len();
        if n == 0 || x >= n as Real * self.dx || x < 0.0 {
            return 0.0;
        }
        let s = x / self.dx - 0.5;
        if s <= 0.0 {
            return self.heights[0];
        }
        let k = s.floor() as usize;
        if k + 1 >= n {
            return self.heights[n - 1];
        }
        let t = s - k as Real;
        self.heights[k] * (1.0 - t) + self.heights[k + 1] * t
    }

    /// RMS vertical distance to measured points `(x, z)`.
    pub fn rms_error(&self, points: &[(Real, Real)]) -> Real {
        let s: Real = points
            .iter()
            .map(|&(x, z)| (self.height_at(x) - z).powi(2))
            .sum();
        (s / points.len().max(1) as Real).sqrt()
    }
}

/// The boundary of the region that did not move: per bin, the top of the soil
/// whose displacement is at most `threshold`.
pub fn failure_line<const D: usize>(soil: &Soil<D>, dx: Real, threshold: Real) -> Profile {
    Profile::of(soil, dx, |i| (soil.x[i] - soil.x0[i]).norm() <= threshold)
}

/// The in-plane velocity (x and z components) on a regular grid of spacing
/// dx over the x-z plane (2D) or the mid-plane `y = y_mid` (3D), by the
/// Shepard-normalised SPH interpolation
/// `v(p) = sum_j V_j v_j W(p - x_j) / sum_j V_j W(p - x_j)`, `V_j = m_j/rho_j`.
/// A grid point counts as inside the material where the Shepard sum
/// `sum_j V_j W` is at least one half; elsewhere it has no velocity.
#[derive(Clone, Debug)]
pub struct VelocityField {
    pub dx: Real,
    /// Centre of the first grid point (x, z).
    pub origin: (Real, Real),
    pub nx: usize,
    pub nz: usize,
    /// Row-major from the bottom row: `(vx, vz)` or None outside.
    pub v: Vec<Option<(Real, Real)>>,
}

impl VelocityField {
    /// (x, z) of grid point k.
    pub fn point(&self, k: usize) -> (Real, Real) {
        let (ix, iz) = (k % self.nx, k / self.nx);
        (
            self.origin.0 + ix as Real * self.dx,
            self.origin.1 + iz as Real * self.dx,
        )
    }

    pub fn sample<const D: usize>(soil: &Soil<D>, kernel: &Kernel, dx: Real, y_mid: Real) -> Self {
        let support = kernel.support();
        let (mut lo, mut hi) = (
            Vector::<D>::repeat(Real::MAX),
            Vector::<D>::repeat(Real::MIN),
        );
        for x in &soil.x {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        if soil.is_empty() {
            (lo, hi) = (Vector::<D>::zeros(), Vector::<D>::zeros());
        }
        let pad = Vector::<D>::repeat(support);
        let mut cells = CellList::new(lo - pad, hi + pad, support);
        cells.build(&soil.x);
        let origin = (
            lo[0].div_euclid(dx) * dx + 0.5 * dx,
            lo[D - 1].max(0.0).div_euclid(dx) * dx + 0.5 * dx,
        );
        let nx = ((hi[0] - origin.0) / dx).ceil() as usize + 1;
        let nz = ((hi[D - 1] - origin.1) / dx).ceil() as usize + 1;
        let v = (0..nx * nz)
            .map(|k| {
                let mut p = Vector::<D>::zeros();
                p[0] = origin.0 + (k % nx) as Real * dx;
                p[D - 1] = origin.1 + (k / nx) as Real * dx;
                if D == 3 {
                    p[1] = y_mid;
                }
                let (mut shepard, mut sum) = (0.0, Vector::<D>::zeros());
                cells.for_each_candidate(&p, |j| {
                    let r = (p - soil.x[j]).norm();
                    if r < support {
                        let weight = soil.mass[j] / soil.rho[j] * kernel.w(r);
                        shepard += weight;
                        sum += soil.v[j] * weight;
                    }
                });
                (shepard >= 0.5).then(|| (sum[0] / shepard, sum[D - 1] / shepard))
            })
            .collect();
        Self {
            dx,
            origin,
            nx,
            nz,
            v,
        }
    }
}

/// Reads a headerless `x,z` CSV of measured points.
pub fn read_points(path: &std::path::Path) -> Result<Vec<(Real, Real)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let points = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, l)| {
            let mut it = l.split(',').map(|v| v.trim().parse::<Real>());
            match (it.next(), it.next()) {
                (Some(Ok(x)), Some(Ok(z))) if x.is_finite() && z.is_finite() => Ok((x, z)),
                _ => Err(format!(
                    "{}: line {}: expected `x,z` finite numbers",
                    path.display(),
                    n + 1
                )),
            }
        })
        .collect::<Result<Vec<_>, String>>()?;
    if points.len() < 2 {
        return Err(format!(
            "{}: {} points, expected at least two `x,z` lines",
            path.display(),
            points.len()
        ));
    }
    Ok(points)
}

/// The headline results of a column collapse, and their errors against the
/// reference where one is given.
#[derive(Clone, Debug, Serialize, Default)]
pub struct Headline {
    /// The extent of the contiguous material (`Profile::front`).
    pub front_m: Real,
    /// The extent of the deposit at least two particles thick (`Profile::thick_front`).
    pub thick_front_m: Real,
    pub runout_ratio: Real,
    pub height_at_wall_m: Real,
    pub final_max_speed_m_s: Real,
    /// On an erodible layer (`erodible.thickness`): the volume of it that
    /// moved more than a spacing (m^2 in 2D, per unit width).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub entrained_volume_m3: Option<Real>,
    /// With a growth rate: the volume eroded and carried by the flow, not
    /// yet made into particles (m^2 in 2D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unmade_volume_m3: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceErrors>,
}

#[derive(Clone, Debug, Serialize, Default)]
pub struct ReferenceErrors {
    pub reference_front_m: Real,
    pub front_error_percent: Real,
    pub thick_front_error_percent: Real,
    pub reference_height_at_wall_m: Real,
    pub height_at_wall_error_m: Real,
    pub surface_rms_m: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure_line_rms_m: Option<Real>,
    pub moved_threshold_m: Real,
}

impl ReferenceErrors {
    /// Errors of `surface` (and of the unmoved region's boundary) against the measured points.
    pub fn new(
        surface: &Profile,
        failure: Option<&Profile>,
        measured_surface: &[(Real, Real)],
        measured_failure: Option<&[(Real, Real)]>,
        moved_threshold: Real,
    ) -> Self {
        let toe = measured_surface.iter().map(|p| p.0).fold(0.0, Real::max);
        let wall = measured_surface
            .iter()
            .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap())
            .map(|p| p.1)
            .unwrap_or(0.0);
        Self {
            reference_front_m: toe,
            front_error_percent: 100.0 * (surface.front() - toe) / toe,
            thick_front_error_percent: 100.0 * (surface.thick_front() - toe) / toe,
            reference_height_at_wall_m: wall,
            height_at_wall_error_m: surface.height_at_wall() - wall,
            surface_rms_m: surface.rms_error(measured_surface),
            failure_line_rms_m: failure.zip(measured_failure).map(|(f, m)| f.rms_error(m)),
            moved_threshold_m: moved_threshold,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Tensor3, Vector};

    #[test]
    fn thick_front_stops_where_the_deposit_thins_to_one_particle() {
        // Two layers over x in [0, 0.1), then a sheet one particle thick to 0.2.
        let dx = 0.01;
        let mut soil = Soil::<2>::default();
        let mut put = |x: Real, z: Real| {
            soil.push(Vector::<2>::new(x, z), 1.0, 1.0, Tensor3::zeros(), 0);
        };
        for k in 0..20 {
            let x = (k as Real + 0.5) * dx;
            put(x, 0.5 * dx);
            if k < 10 {
                put(x, 1.5 * dx);
            }
        }
        let p = Profile::surface(&soil, dx, |_| true);
        assert!((p.front() - 0.2).abs() < 1e-12);
        assert!((p.thick_front() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn profile_front_ignores_thrown_particles() {
        let mut soil = Soil::<2>::default();
        for k in 0..10 {
            soil.push(
                Vector::<2>::new(0.005 + 0.01 * k as Real, 0.005),
                1.0,
                1.0,
                Tensor3::zeros(),
                0,
            );
        }
        soil.push(Vector::<2>::new(0.5, 0.005), 1.0, 1.0, Tensor3::zeros(), 0);
        let p = Profile::surface(&soil, 0.01, |_| true);
        assert!((p.front() - 0.1).abs() < 1e-12);
        // One particle thick everywhere: no thick deposit.
        assert_eq!(p.thick_front(), 0.0);
        assert!((p.height_at_wall() - 0.01).abs() < 1e-12);
        assert!((p.height_at(0.05) - 0.01).abs() < 1e-12);
        assert_eq!(p.height_at(0.2), 0.0);
        assert!((p.rms_error(&[(0.05, 0.01), (0.2, 0.0)])).abs() < 1e-12);
    }

    #[test]
    fn velocity_field_reproduces_a_linear_field_inside_and_is_empty_outside() {
        let dx = 0.01;
        let kernel = Kernel::new(crate::kernel::KernelKind::YangLiu, 1.2 * dx, 3);
        let mut soil = Soil::<3>::default();
        for i in 0..20 {
            for j in 0..10 {
                for k in 0..10 {
                    let x =
                        Vector::<3>::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * dx;
                    soil.push(x, 1000.0, 1000.0 * dx.powi(3), Tensor3::zeros(), 0);
                }
            }
        }
        // One thrown particle far ahead widens the grid over empty space.
        soil.push(
            Vector::<3>::new(0.405, 0.055, 0.005),
            1000.0,
            1e-3,
            Tensor3::zeros(),
            0,
        );
        let state = &mut soil.state;
        for (x, v) in state.x.iter().zip(state.v.iter_mut()) {
            *v = Vector::<3>::new(1.0 + x[2], 0.0, -2.0 * x[0]);
        }
        let f = VelocityField::sample(&soil, &kernel, dx, 0.05);
        // Interior points: a linear field is exact for the Shepard interpolation
        // of a symmetric lattice, up to the lattice's residual first moment.
        let inside = f.v.iter().filter(|v| v.is_some()).count();
        assert!(inside >= 18 * 8, "{inside} points inside");
        let (ix, iz) = (10, 5);
        let (px, pz) = (f.origin.0 + ix as Real * dx, f.origin.1 + iz as Real * dx);
        let (vx, vz) = f.v[iz * f.nx + ix].expect("inside");
        assert!((vx - (1.0 + pz)).abs() < 1e-9, "{vx}");
        assert!((vz + 2.0 * px).abs() < 1e-9, "{vz}");
        // Empty space, and the lone particle (a Shepard sum of V W(0) < 1/2): no material.
        assert_eq!(f.v.len(), f.nx * f.nz);
        assert!(f.v[30].is_none(), "empty space");
        assert!(f.v[40].is_none(), "lone particle");
        assert!(f.v[19].is_some(), "last column of the block");
    }
}
