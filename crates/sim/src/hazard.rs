//! Hazard outputs of a field case, on the grid of its terrain (the DEM's,
//! with its georeference and format): flow depth, speed, kinetic-energy
//! density, dynamic pressure and arrival time, their maxima over the run,
//! and the final
//! deposit; and the headline numbers hazard work reports (runout, H/L,
//! impacted area, time to rest).
//!
//! **Depth from particles.** Each soil particle stands for its volume at
//! the bulk density of its material, `V = m/rho_0` (not the SPH density,
//! which underestimates at free surfaces and in spray, and would inflate the
//! volume), spread evenly over a square of side dx around its plan
//! position (a segment in 2D): a cell receives `V` times the fraction of that
//! square inside it, and the flow depth of a cell is the volume it received
//! over its area (so the depth is the vertical thickness of the flow, volume
//! per plan area, and the volume on the grid is the soil's exactly). Its
//! kinetic-energy density is `sum 1/2 m |v|^2` over its area the same way
//! (J/m^2); its speed the largest `|v|` of the particles it receives from.
//! Its dynamic pressure is `rho |v|^2` of the flow in it, `sum m |v|^2 /
//! sum V` over what it receives (twice the energy density over the depth:
//! the bulk density times the mass-weighted mean of `|v|^2`), the impact
//! pressure on an obstacle that AvaFrame and RAMMS zone with (their peak
//! pressure `rho |v|^2`). The maxima are taken every time step, the
//! pressure's only while the cell is reached; a cell has been reached
//! (impacted, arrival time) once its depth exceeds `output.depth_threshold`.

use crate::case::OutputSettings;
use crate::scene::Map;
use crate::terrain::raster::Raster;
use serde::{Deserialize, Serialize};
use talus_solver::measure::THICK_LAYERS;
use talus_solver::particles::Soil;
use talus_solver::space::{Real, Vector};

/// The maps of the flow so far, cell by cell (rows from the top, as `Raster`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HazardMaps {
    pub max_depth: Vec<Real>,
    pub max_speed: Vec<Real>,
    pub max_energy: Vec<Real>,
    /// The largest dynamic pressure while the cell was reached, Pa.
    pub max_pressure: Vec<Real>,
    /// First time the depth exceeded the threshold, NaN where it never did.
    pub arrival: Vec<Real>,
    pub threshold: Real,
}

/// The flow's depth, speed and energy density on the grid at one time.
pub struct Snapshot {
    pub depth: Vec<Real>,
    pub speed: Vec<Real>,
    pub energy: Vec<Real>,
}

impl Snapshot {
    /// The dynamic pressure `rho |v|^2` of the flow in cell `k`, Pa (zero
    /// where none is).
    pub fn pressure(&self, k: usize) -> Real {
        if self.depth[k] > 0.0 {
            2.0 * self.energy[k] / self.depth[k]
        } else {
            0.0
        }
    }

    /// Spreads the footprint (side `dx`) of each particle `i` with
    /// `pick(i)` over the cells of `grid`; `density` is the bulk density of
    /// each material.
    pub fn of<const D: usize>(
        grid: &Raster,
        soil: &Soil<D>,
        dx: Real,
        density: &[Real],
        pick: impl Fn(usize) -> bool,
    ) -> Snapshot {
        let n = grid.ncols * grid.nrows;
        let mut s = Snapshot {
            depth: vec![0.0; n],
            speed: vec![0.0; n],
            energy: vec![0.0; n],
        };
        let area = grid.cell * if D == 3 { grid.cell } else { 1.0 };
        for i in (0..soil.len()).filter(|&i| pick(i)) {
            let volume = soil.mass[i] / density[soil.material[i] as usize];
            let speed = soil.v[i].norm();
            let energy = 0.5 * soil.mass[i] * speed * speed;
            footprint::<D>(grid, &soil.x[i], dx, |cell, fraction| {
                s.depth[cell] += volume * fraction / area;
                s.energy[cell] += energy * fraction / area;
                s.speed[cell] = s.speed[cell].max(speed);
            });
        }
        s
    }
}

/// Calls `f(cell index, fraction)` for every cell the footprint of a
/// particle at `x` overlaps. The fractions sum to 1 whenever the footprint
/// touches the grid: the part beyond the grid's edge is shared among the
/// cells inside, so a particle on the terrain keeps its whole volume on the
/// maps (deposit + lost = released, as `summary.json` states).
pub fn footprint<const D: usize>(
    grid: &Raster,
    x: &Vector<D>,
    dx: Real,
    mut f: impl FnMut(usize, Real),
) {
    // Overlaps of [c - dx/2, c + dx/2] with the cells along one axis:
    // (cell index from the axis' origin, fraction of the overlap inside).
    let along = |c: Real, origin: Real, count: usize| {
        let (a, b) = (
            (c - 0.5 * dx - origin) / grid.cell,
            (c + 0.5 * dx - origin) / grid.cell,
        );
        let inside = b.min(count as Real) - a.max(0.0);
        let first = a.floor().max(0.0) as usize;
        let last = (b.ceil() as isize).clamp(0, count as isize) as usize;
        (first..last).filter_map(move |k| {
            let overlap = (b.min(k as Real + 1.0) - a.max(k as Real)) / inside;
            (overlap > 0.0).then_some((k, overlap))
        })
    };
    for (col, fx) in along(x[0], grid.x0, grid.ncols) {
        if D == 2 {
            f(col, fx);
            continue;
        }
        for (from_bottom, fy) in along(x[1], grid.y0, grid.nrows) {
            f((grid.nrows - 1 - from_bottom) * grid.ncols + col, fx * fy);
        }
    }
}

impl HazardMaps {
    pub fn new(grid: &Raster, threshold: Real) -> Self {
        let n = grid.ncols * grid.nrows;
        Self {
            max_depth: vec![0.0; n],
            max_speed: vec![0.0; n],
            max_energy: vec![0.0; n],
            max_pressure: vec![0.0; n],
            arrival: vec![Real::NAN; n],
            threshold,
        }
    }

    /// Takes the maxima and arrivals of the state at time `t`.
    pub fn update(&mut self, now: &Snapshot, t: Real) {
        // The maxima first, each a loop of its own (they vectorise), then
        // the cells reached, few of a DEM's.
        let max = |to: &mut [Real], from: &[Real]| {
            to.iter_mut().zip(from).for_each(|(m, v)| *m = m.max(*v));
        };
        max(&mut self.max_depth, &now.depth);
        max(&mut self.max_speed, &now.speed);
        max(&mut self.max_energy, &now.energy);
        for (k, d) in now.depth.iter().enumerate() {
            if *d > self.threshold {
                self.max_pressure[k] = self.max_pressure[k].max(now.pressure(k));
                if self.arrival[k].is_nan() {
                    self.arrival[k] = t;
                }
            }
        }
    }
}

/// The headline numbers of a field case (summary.json `field`).
#[derive(Clone, Debug, Serialize)]
pub struct FieldResults {
    /// Depth above which a cell counts as reached or covered by the deposit, m.
    pub depth_threshold_m: Real,
    /// Horizontal distance from the top of the source to the farthest cell
    /// of the final deposit thicker than the threshold, m.
    pub runout_m: Real,
    /// The same to the farthest cell of the deposit at least two particles
    /// thick (depth >= `measure::THICK_LAYERS` dx), m: unlike `runout_m` it
    /// ignores a trailing sheet one particle thick.
    pub runout_thick_m: Real,
    /// Height of the top of the source above the terrain at that cell, m.
    pub drop_height_m: Real,
    /// `drop_height / runout` (the Fahrboeschung).
    pub h_over_l: Real,
    /// Plan area of the cells the flow reached (m^2; m in 2D).
    pub impacted_area_m2: Real,
    /// Plan area of the final deposit thicker than the threshold.
    pub deposit_area_m2: Real,
    /// Volume of the soil at the start and on the grid at the end (m^3; m^2 in 2D).
    pub released_volume_m3: Real,
    pub deposit_volume_m3: Real,
    /// Volume the flow took from the erodible layer (`[erodible]`): the
    /// deposit and what left the terrain are the released and this.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub entrained_volume_m3: Option<Real>,
    /// A layer taken by the growth rate (`entrainment`): the part of the
    /// entrained volume the flow carries that is not yet a particle, not in
    /// the deposit (within half a particle per column either way: negative
    /// where particles were made ahead of the erosion).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unmade_volume_m3: Option<Real>,
    /// Volume of the soil that left the terrain (off its edge), removed from the run.
    pub left_terrain_volume_m3: Real,
    /// The release's volume by its thickness on the particle lattice.
    pub release_volume_by_thickness_m3: Real,
    /// Speed below which the flow counts as at rest (the mean speed), m/s.
    pub rest_speed_m_s: Real,
    /// First output time after which the mean speed stayed below the rest
    /// speed to the end; None if it did not come to rest.
    pub time_to_rest_s: Option<Real>,
    /// The top of the source (x, y, z).
    pub source_top: [Real; 3],
    /// The farthest deposit cell's centre (x, y) and terrain height.
    pub toe: [Real; 3],
    /// What passed each of `output.gauges`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gauges: Vec<GaugeResult>,
}

/// The flow at one gauge (its cell of the grid).
#[derive(Clone, Debug, Serialize)]
pub struct GaugeResult {
    pub name: String,
    pub x: Real,
    pub y: Real,
    /// First time the depth there exceeded the threshold; None if never.
    pub arrival_s: Option<Real>,
    pub max_depth_m: Real,
    pub max_speed_m_s: Real,
}

/// The horizontal distance from the top of the source to the farthest cell
/// whose `depth` exceeds `threshold`, and that cell's centre and terrain height.
fn farthest(map: &Map, depth: &[Real], threshold: Real) -> (Real, [Real; 3]) {
    let g = &map.ground;
    let [sx, sy, _] = map.source_top;
    let mut best = (0.0, map.source_top);
    for row in 0..g.nrows {
        for col in 0..g.ncols {
            let k = row * g.ncols + col;
            if depth[k] <= threshold {
                continue;
            }
            let (x, y) = g.centre(row, col);
            let y = if g.nrows > 1 { y } else { sy };
            let d = (x - sx).hypot(y - sy);
            if d > best.0 {
                best = (d, [x, y, g.values[k]]);
            }
        }
    }
    best
}

impl FieldResults {
    /// `released_volume` is the soil's volume at the start, `lost_volume`
    /// what left the terrain, `erosion` the depth taken from an erodible
    /// layer on the grid; `mean_speeds` (t, mean speed) the series' rows;
    /// `dx` the particle spacing.
    pub fn new(
        map: &Map,
        maps: &HazardMaps,
        deposit: &Snapshot,
        (released_volume, lost_volume, erosion): (Real, Real, Option<&[Real]>),
        mean_speeds: &[(Real, Real)],
        output: &OutputSettings,
        dx: Real,
    ) -> FieldResults {
        let rest_speed = output.rest_speed;
        let g = &map.ground;
        let area = g.cell * if g.nrows > 1 { g.cell } else { 1.0 };
        let (runout, toe) = farthest(map, &deposit.depth, maps.threshold);
        let (runout_thick, _) = farthest(map, &deposit.depth, THICK_LAYERS * dx);
        let count = |f: &dyn Fn(usize) -> bool| (0..g.values.len()).filter(|&k| f(k)).count();
        let drop = map.source_top[2] - toe[2];
        let rest_from = mean_speeds
            .iter()
            .rposition(|&(_, v)| v >= rest_speed)
            .map_or(Some(0), |k| (k + 1 < mean_speeds.len()).then_some(k + 1));
        FieldResults {
            depth_threshold_m: maps.threshold,
            runout_m: runout,
            runout_thick_m: runout_thick,
            drop_height_m: drop,
            h_over_l: drop / runout,
            impacted_area_m2: count(&|k| maps.max_depth[k] > maps.threshold) as Real * area,
            deposit_area_m2: count(&|k| deposit.depth[k] > maps.threshold) as Real * area,
            released_volume_m3: released_volume,
            left_terrain_volume_m3: lost_volume,
            deposit_volume_m3: deposit.depth.iter().sum::<Real>() * area,
            entrained_volume_m3: erosion.map(|e| e.iter().sum::<Real>() * area),
            unmade_volume_m3: None,
            release_volume_by_thickness_m3: map.release_volume,
            rest_speed_m_s: rest_speed,
            time_to_rest_s: rest_from.and_then(|k| mean_speeds.get(k)).map(|s| s.0),
            source_top: map.source_top,
            toe,
            gauges: output
                .gauges
                .iter()
                .map(|gauge| {
                    let k = g
                        .cell_of(gauge.x, gauge.y)
                        .expect("gauges validated on the grid");
                    GaugeResult {
                        name: gauge.name.clone(),
                        x: gauge.x,
                        y: gauge.y,
                        arrival_s: Some(maps.arrival[k]).filter(|t| t.is_finite()),
                        max_depth_m: maps.max_depth[k],
                        max_speed_m_s: maps.max_speed[k],
                    }
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(ncols: usize, nrows: usize) -> Raster {
        Raster {
            ncols,
            nrows,
            x0: 100.0,
            y0: 200.0,
            cell: 10.0,
            values: vec![0.0; ncols * nrows],
            nodata: -9999.0,
            geokeys: None,
        }
    }

    /// The footprint's fractions sum to one on the grid, for particles
    /// smaller and larger than a cell, on and off cell boundaries and across
    /// the grid's edge.
    #[test]
    fn footprints_keep_the_volume() {
        let g = grid(8, 6);
        for dx in [3.0, 10.0, 25.0] {
            for (x, y) in [(135.0, 235.0), (140.0, 230.0), (151.3, 227.9)] {
                let mut sum = 0.0;
                let mut cells = 0;
                footprint::<3>(&g, &Vector::<3>::new(x, y, 0.0), dx, |k, f| {
                    assert!(k < 48 && f > 0.0);
                    sum += f;
                    cells += 1;
                });
                assert!((sum - 1.0).abs() < 1e-12, "dx {dx} at ({x}, {y}): {sum}");
                assert!(cells <= ((dx / 10.0).ceil() as usize + 1).pow(2));
            }
        }
        // Half outside the grid: the whole volume lands, in the edge cell.
        let mut sum = 0.0;
        footprint::<3>(&g, &Vector::<3>::new(100.0, 235.0, 0.0), 4.0, |k, f| {
            assert_eq!(k % 8, 0);
            sum += f
        });
        assert!((sum - 1.0).abs() < 1e-12);
        // Across a corner, and larger than the cells it overlaps there.
        let mut sum = 0.0;
        footprint::<3>(&g, &Vector::<3>::new(178.0, 258.0, 0.0), 25.0, |_, f| {
            sum += f
        });
        assert!((sum - 1.0).abs() < 1e-12);
        // Wholly beyond the edge: nothing lands.
        footprint::<3>(&g, &Vector::<3>::new(190.0, 235.0, 0.0), 4.0, |k, f| {
            panic!("cell {k} took {f}")
        });
        // 2D: along the single row.
        let line = grid(8, 1);
        let mut sum = 0.0;
        footprint::<2>(&line, &Vector::<2>::new(141.0, 5.0), 7.0, |k, f| {
            assert!(k == 3 || k == 4);
            sum += f;
        });
        assert!((sum - 1.0).abs() < 1e-12);
    }

    /// A block of particles of known volume gives its thickness and volume
    /// on the grid, the maxima keep the deepest state, and the arrival time
    /// is the first time over the threshold.
    #[test]
    fn depth_and_maxima_from_particles() {
        let g = grid(8, 6);
        let dx = 5.0;
        let mut soil = Soil::<3>::default();
        // 4 x 4 columns of 3 particles over the cells (2..4, rows from the bottom 1..3).
        for i in 0..4 {
            for j in 0..4 {
                for k in 0..3 {
                    let x = Vector::<3>::new(
                        120.0 + (i as Real + 0.5) * dx,
                        210.0 + (j as Real + 0.5) * dx,
                        (k as Real + 0.5) * dx,
                    );
                    soil.push(x, 2000.0, 2000.0 * dx.powi(3), Default::default(), 0);
                }
            }
        }
        let s = Snapshot::of(&g, &soil, dx, &[2000.0], |_| true);
        let total: Real = s.depth.iter().sum::<Real>() * 100.0;
        assert!((total - 48.0 * 125.0).abs() < 1e-9);
        // Each covered cell holds 4 columns of 3 particles of 125 m^3 on 100 m^2.
        let row_from_top = |b: usize| g.nrows - 1 - b;
        assert!((s.depth[row_from_top(1) * 8 + 2] - 15.0).abs() < 1e-12);
        let mut maps = HazardMaps::new(&g, 1.0);
        maps.update(&s, 2.0);
        let empty = Snapshot::of(&g, &Soil::<3>::default(), dx, &[2000.0], |_| true);
        maps.update(&empty, 3.0);
        assert_eq!(
            maps.max_depth[row_from_top(1) * 8 + 2],
            s.depth[row_from_top(1) * 8 + 2]
        );
        assert_eq!(maps.arrival[row_from_top(1) * 8 + 2], 2.0);
        assert!(maps.arrival[0].is_nan());
    }

    /// The dynamic pressure of a cell is `rho <|v|^2>` (mass-weighted) of
    /// what it receives, and its maximum is taken only while the cell is
    /// reached: a thin spray over it does not count.
    #[test]
    fn pressure_is_rho_v_squared_of_the_flow() {
        let g = grid(8, 6);
        let dx = 10.0;
        let mut soil = Soil::<3>::default();
        // Two particles in one cell (centre (125, 215)), at 3 and 4 m/s.
        for (k, speed) in [3.0, 4.0].into_iter().enumerate() {
            let x = Vector::<3>::new(125.0, 215.0, (k as Real + 0.5) * dx);
            soil.push(x, 2000.0, 2000.0 * dx.powi(3), Default::default(), 0);
            soil.v[k] = Vector::<3>::new(0.0, speed, 0.0);
        }
        let s = Snapshot::of(&g, &soil, dx, &[2000.0], |_| true);
        let cell = (g.nrows - 2) * 8 + 2;
        assert!((s.pressure(cell) - 2000.0 * 12.5).abs() < 1e-9);
        assert_eq!(s.pressure(0), 0.0);
        let mut maps = HazardMaps::new(&g, 1.0);
        maps.update(&s, 1.0);
        assert!((maps.max_pressure[cell] - 25_000.0).abs() < 1e-9);
        // A faster state below the threshold depth leaves the maximum.
        let mut spray = Soil::<3>::default();
        spray.push(
            soil.x[0],
            2000.0,
            2000.0 * dx.powi(3) * 0.05,
            Default::default(),
            0,
        );
        spray.v[0] = Vector::<3>::new(50.0, 0.0, 0.0);
        maps.update(&Snapshot::of(&g, &spray, dx, &[2000.0], |_| true), 2.0);
        assert!((maps.max_pressure[cell] - 25_000.0).abs() < 1e-9);
    }
}
