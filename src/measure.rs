//! What a run measures: the free-surface profile, the front, the region that
//! moved, and their errors against measured data.
//!
//! Profile rule: bins of one dx along x from the wall (x = 0); a bin's height is
//! the highest soil particle centre in it plus dx/2 (the top of its cell), over
//! all y in 3D. Isolated particles: the deposit is the run of occupied bins
//! from the wall in which gaps of at most `GAP_BINS` empty bins are bridged;
//! bins beyond a larger gap (particles thrown ahead) do not count.

use crate::particles::Soil;
use crate::space::Real;
use serde::Serialize;

/// Empty bins bridged inside the deposit.
pub const GAP_BINS: usize = 2;

/// Heights of the deposit on bins `[k dx, (k+1) dx)`.
#[derive(Clone, Debug)]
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

    /// The free surface of all soil.
    pub fn surface<const D: usize>(soil: &Soil<D>, dx: Real) -> Self {
        let p = Self::of(soil, dx, |_| true);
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

/// Reads a headerless `x,z` CSV of measured points.
pub fn read_points(path: &std::path::Path) -> Result<Vec<(Real, Real)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, l)| {
            let mut it = l.split(',').map(|v| v.trim().parse::<Real>());
            match (it.next(), it.next()) {
                (Some(Ok(x)), Some(Ok(z))) => Ok((x, z)),
                _ => Err(format!(
                    "{}: line {}: expected `x,z` numbers",
                    path.display(),
                    n + 1
                )),
            }
        })
        .collect()
}

/// The headline results of a column collapse, and their errors against the
/// reference where one is given.
#[derive(Clone, Debug, Serialize, Default)]
pub struct Headline {
    pub front_m: Real,
    pub runout_ratio: Real,
    pub height_at_wall_m: Real,
    pub final_max_speed_m_s: Real,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceErrors>,
}

#[derive(Clone, Debug, Serialize, Default)]
pub struct ReferenceErrors {
    pub reference_front_m: Real,
    pub front_error_percent: Real,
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
        let p = Profile::surface(&soil, 0.01);
        assert!((p.front() - 0.1).abs() < 1e-12);
        assert!((p.height_at_wall() - 0.01).abs() < 1e-12);
        assert!((p.height_at(0.05) - 0.01).abs() < 1e-12);
        assert_eq!(p.height_at(0.2), 0.0);
        assert!((p.rms_error(&[(0.05, 0.01), (0.2, 0.0)])).abs() < 1e-12);
    }
}
