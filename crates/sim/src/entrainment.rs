//! Entrainment of an erodible layer thinner than the particles resolve
//! (`erodible.growth_rate`), by the empirical growth rate of Hungr & Evans
//! (2004) and McDougall & Hungr (2005), as in DAN3D: under the flow the bed
//! is eroded at the bed-normal rate `E = E_s h |v|` (`h` the flow's depth,
//! `v` its depth-averaged velocity), down to the layer's depth.
//!
//! Discretised on the plan columns of side dx that the scene fills (centres
//! on `scene::layer::plan_lattice`; a tank's over its floor, the layer
//! under the floor, `Base`): after each step, in each column, `h`
//! is the flow's volume over the column's plan area (at the materials' bulk
//! densities, as the hazard maps count it) and `v` the column's
//! mass-averaged velocity. The layer left there loses `dz = min(E_s h |v|
//! dt, left)` of its vertical depth (the raster's): per unit of plan area
//! the bed-normal rate on the slope's larger area is the same volume, the
//! cosines cancel. The column then owes the flow `dz dx^(D-1)`, and what
//! the columns owe moves with the flow (`carry`); at the next step's start
//! (after the step's outputs), where a block of 3 x 3 columns (3 in 2D)
//! owes half a particle's volume `dx^D` or more, its column that owes most
//! makes one (`make`): of the layer's material, at
//! rest, on the bed's surface at the column's centre (half a
//! spacing under the flow's lowest particles, half a spacing over the
//! terrain's or the floor's top layer of boundary particles), under the
//! geostatic stress of the column's weight.
//! So the mass joins the flow at rest and the flow pays the momentum of
//! accelerating it, through the material law and the contact, as on a
//! resolved layer; the bed's surface is not lowered (the layer is thinner
//! than the four spacings a layer of particles needs, `plan::RESOLVED_LAYER`).
//!
//! Where every column's flow moves one way the eroded volume grows as
//! `dV/dt = E_s |P| / rho`, `P` the flow's momentum: `V = V_0 exp(E_s s)`
//! with `s = int |P|/M dt` the distance its centre of mass travels,
//! McDougall & Hungr's growth law (`tests/erosion.rs` checks it).

use crate::case::InitialStress;
use crate::hazard::footprint;
use crate::scene::layer::plan_lattice;
use crate::scene::{Site, initial_stress};
use crate::terrain::bed::Bed;
use crate::terrain::field::Field;
use crate::terrain::raster::Raster;
use serde::{Deserialize, Serialize};
use talus_solver::particles::Soil;
use talus_solver::space::{Real, Vector};

/// Columns along each plan axis of a block that makes particles (`make`).
pub const BLOCK: usize = 3;

/// What a thin layer lies in: a field case's bed, whose top is the
/// layer's (`Bed::thin_layer_at` its depth), or a tank's floor, the layer
/// of `erodible.thickness` under it (z = 0 in the tank's frame, normal to
/// the floor).
#[derive(Clone, Copy)]
pub enum Base<'a, const D: usize> {
    Bed(&'a Bed<D>),
    Floor(Real),
}

impl<'a, const D: usize> Base<'a, D> {
    /// The base of a case's layer: its site's bed, else its tank's floor
    /// over the layer of `case`'s `erodible.thickness`.
    pub(crate) fn of(site: Option<&'a Site<D>>, case: &crate::case::Case) -> Self {
        match site {
            Some(site) => Base::Bed(&site.bed),
            None => Base::Floor(case.erodible().and_then(|e| e.thickness).unwrap_or(0.0)),
        }
    }

    /// The layer's depth under plan point `plan`, m.
    fn layer_at(&self, plan: &Vector<D>) -> Real {
        match self {
            Base::Bed(bed) => bed.thin_layer_at(plan),
            Base::Floor(depth) => *depth,
        }
    }

    /// The height of the surface a particle made at `plan` lies on (None
    /// off the terrain).
    fn surface_at(&self, plan: &Vector<D>) -> Option<Real> {
        match self {
            Base::Bed(bed) => bed.at(plan),
            Base::Floor(_) => Some(0.0),
        }
    }
}

/// The layer taken by the growth rate, column by column.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Entrainment {
    /// `E_s`, 1/m.
    pub growth_rate: Real,
    pub dx: Real,
    /// The plan corner of the first column and the columns along each plan
    /// axis (one across in 2D).
    pub origin: [Real; 2],
    pub columns: [usize; 2],
    /// The layer's bulk density and a particle's volume `dx^D`.
    density: Real,
    pub particle: Real,
    gravity: Real,
    initial_stress: InitialStress,
    /// Depth of the layer left in each column, m.
    pub left: Vec<Real>,
    /// Volume eroded in each column and not yet made a particle, m^3 (m^2
    /// in 2D), within half a particle either way (`make`).
    pub owed: Vec<Real>,
    /// Particles made in each column so far.
    pub made: Vec<u32>,
    /// The id of the next particle made (`Soil::id`).
    next_id: u32,
}

/// What a column of the flow holds after a step.
#[derive(Clone, Copy)]
struct Column<const D: usize> {
    volume: Real,
    mass: Real,
    momentum: Vector<D>,
}

impl Entrainment {
    /// The layer of a case with `erodible.growth_rate` over the plan of
    /// `[lo, hi]` (a field case's box, a tank's floor), its depth from
    /// `base`; `particles` the soil's count at t = 0.
    pub fn new<const D: usize>(
        case: &crate::case::Case,
        base: Base<'_, D>,
        (lo, hi): (&Vector<D>, &Vector<D>),
        particles: usize,
    ) -> Option<Self> {
        let growth_rate = case.erodible()?.growth_rate?;
        let dx = case.resolution.dx;
        let mut columns = [1usize; 2];
        for a in 0..D - 1 {
            columns[a] = ((hi[a] - lo[a]) / dx).floor().max(0.0) as usize;
        }
        let mut left = Vec::with_capacity(columns[0] * columns[1]);
        plan_lattice(lo, hi, dx, |plan| left.push(base.layer_at(&plan)));
        let n = left.len();
        Some(Self {
            growth_rate,
            dx,
            origin: [lo[0], if D == 3 { lo[1] } else { 0.0 }],
            columns,
            density: case.erodible_material()?.density,
            particle: dx.powi(D as i32),
            gravity: case.numerics.gravity,
            initial_stress: case.initial_stress.clone(),
            left,
            owed: vec![0.0; n],
            made: vec![0; n],
            next_id: particles as u32,
        })
    }

    /// How far apart in the columns' order neighbours along plan axis `a`
    /// are (`plan_lattice`'s order: the first axis fastest).
    fn stride(&self, a: usize) -> usize {
        if a == 0 { 1 } else { self.columns[0] }
    }

    /// The column holding plan point `x`, None outside the columns (the
    /// strip of less than dx the lattice leaves at the box's far edges).
    fn column_of<const D: usize>(&self, x: &Vector<D>) -> Option<usize> {
        let mut c = 0;
        for a in 0..D - 1 {
            let k = ((x[a] - self.origin[a]) / self.dx).floor();
            if !(k >= 0.0 && k < self.columns[a] as Real) {
                return None;
            }
            c += k as usize * self.stride(a);
        }
        Some(c)
    }

    /// The plan centre of column `c` (the last coordinate 0).
    fn centre<const D: usize>(&self, c: usize) -> Vector<D> {
        let mut x = Vector::<D>::zeros();
        for a in 0..D - 1 {
            let k = (c / self.stride(a)) % self.columns[a];
            x[a] = self.origin[a] + (k as Real + 0.5) * self.dx;
        }
        x
    }

    /// One step `dt` of erosion under the soil (every particle is flow in
    /// such a case: the layer has none in place), what the columns owe
    /// carried with the flow; the particles they owe are made at the next
    /// step's start (`make_owed`), after the step's outputs, on either device.
    pub fn erode<const D: usize>(&mut self, soil: &Soil<D>, densities: &[Real], dt: Real) {
        let columns = self.columns_of(soil, densities);
        self.erode_columns(&columns, dt);
    }

    /// The particles the columns owe, appended to `soil` at rest on
    /// `base`. How many were made.
    pub fn make_owed<const D: usize>(
        &mut self,
        soil: &mut Soil<D>,
        base: Base<'_, D>,
        densities: &[Real],
    ) -> usize {
        let owing = self.owing();
        if owing.is_empty() {
            return 0;
        }
        let columns = self.columns_of(soil, densities);
        self.make(soil, base, &columns, &owing)
    }

    /// The blocks that owe half a particle or more: each block's sum in its
    /// columns' order (`block`), in one pass.
    fn owing(&self) -> Vec<usize> {
        let blocks = self.blocks();
        let mut owed = vec![0.0; blocks[0] * blocks[1]];
        for (c, o) in self.owed.iter().enumerate() {
            owed[self.block_of(c)] += o;
        }
        let half = 0.5 * self.particle;
        (0..owed.len()).filter(|&b| owed[b] >= half).collect()
    }

    /// A step `dt` of erosion under the flow's `columns`, what they owe
    /// carried with it.
    fn erode_columns<const D: usize>(&mut self, columns: &[Column<D>], dt: Real) {
        let area = self.dx.powi(D as i32 - 1);
        for (c, col) in columns.iter().enumerate() {
            if col.mass > 0.0 {
                let (h, v) = (col.volume / area, col.momentum.norm() / col.mass);
                let dz = (self.growth_rate * h * v * dt).min(self.left[c]);
                self.left[c] -= dz;
                self.owed[c] += dz * area;
            }
        }
        for a in 0..D - 1 {
            self.carry(columns, a, dt);
        }
    }

    /// Carries what the columns owe along plan axis `a` with the flow, by
    /// the donor cell (upwind) scheme at the column's mass-averaged
    /// velocity: the eroded material moves with the flow until it makes a
    /// particle, so that a layer thinner than a spacing, whose columns
    /// could never owe a whole particle each, still joins the flow.
    fn carry<const D: usize>(&mut self, columns: &[Column<D>], a: usize, dt: Real) {
        let stride = self.stride(a);
        let along = |c: usize| (c / stride) % self.columns[a];
        let mut moved = vec![0.0; self.owed.len()];
        for (c, col) in columns.iter().enumerate() {
            if col.mass <= 0.0 || self.owed[c] == 0.0 {
                continue;
            }
            let courant = (col.momentum[a] / col.mass * dt / self.dx).clamp(-1.0, 1.0);
            let to = match courant > 0.0 {
                true if along(c) + 1 < self.columns[a] => c + stride,
                false if along(c) > 0 => c - stride,
                _ => continue,
            };
            let flux = self.owed[c] * courant.abs();
            moved[c] -= flux;
            moved[to] += flux;
        }
        for (owed, m) in self.owed.iter_mut().zip(moved) {
            *owed += m;
        }
    }

    /// The flow's volume, mass and momentum in each column.
    fn columns_of<const D: usize>(&self, soil: &Soil<D>, densities: &[Real]) -> Vec<Column<D>> {
        let empty = Column {
            volume: 0.0,
            mass: 0.0,
            momentum: Vector::<D>::zeros(),
        };
        let mut columns = vec![empty; self.left.len()];
        for i in 0..soil.len() {
            if let Some(c) = self.column_of(&soil.x[i]) {
                let m = soil.mass[i];
                let col = &mut columns[c];
                col.volume += m / densities[soil.material[i] as usize];
                col.mass += m;
                col.momentum += soil.v[i] * m;
            }
        }
        columns
    }

    /// Makes the particles the columns owe (`owing`, the blocks that owe
    /// any), in blocks of `BLOCK` columns
    /// along each plan axis (about the kernel's support): where a block
    /// owes half a particle's volume or more, one particle at the centre of
    /// its column that owes most (which then owes a particle less), until
    /// the block owes less than half, down to minus half: rounded to the
    /// nearest whole particle. A whole particle held back in each column
    /// instead kept half of a thin layer's entrained volume out of the flow
    /// in a test, and a thin flow over columns of dx never owes one. More
    /// than one made in a column in a step are stacked by a spacing.
    fn make<const D: usize>(
        &mut self,
        soil: &mut Soil<D>,
        base: Base<'_, D>,
        columns: &[Column<D>],
        owing: &[usize],
    ) -> usize {
        let (dx, up, particle) = (self.dx, D - 1, self.particle);
        let mut count = 0;
        let blocks = self.blocks();
        for &b in owing {
            let block: Vec<usize> = self.block(b % blocks[0], b / blocks[0]);
            let mut stacked = std::collections::HashMap::<usize, usize>::new();
            while block.iter().map(|&c| self.owed[c]).sum::<Real>() >= 0.5 * particle {
                let c = block
                    .iter()
                    .copied()
                    .max_by(|&p, &q| self.owed[p].total_cmp(&self.owed[q]))
                    .expect("a block has columns");
                let mut x = self.centre::<D>(c);
                let Some(z) = base.surface_at(&x) else {
                    break;
                };
                let k = stacked.entry(c).or_default();
                x[up] = z + *k as Real * dx;
                *k += 1;
                let over = columns[c].mass / dx.powi(up as i32);
                let sigma = initial_stress::<D>(&self.initial_stress, self.gravity, &[(over, 1.0)]);
                let mass = self.density * particle;
                soil.push(
                    x,
                    self.density,
                    mass,
                    sigma,
                    talus_solver::particles::ERODIBLE,
                );
                *soil.id.last_mut().expect("just pushed") = self.next_id;
                self.next_id += 1;
                self.owed[c] -= particle;
                self.made[c] += 1;
                count += 1;
            }
        }
        if count > 0 && !soil.load.is_empty() {
            let n = soil.len();
            soil.state.load.resize(n, [0.0; 2]);
        }
        count
    }

    /// The blocks along each plan axis.
    pub fn blocks(&self) -> [usize; 2] {
        [0, 1].map(|a| self.columns[a].div_ceil(BLOCK))
    }

    /// The block of column `c`.
    fn block_of(&self, c: usize) -> usize {
        let (i, j) = (c % self.columns[0], c / self.columns[0]);
        i / BLOCK + j / BLOCK * self.blocks()[0]
    }

    /// The columns of block `(i, j)` (`j` 0 in 2D).
    fn block(&self, i: usize, j: usize) -> Vec<usize> {
        let span = |k: usize, n: usize| k * BLOCK..((k + 1) * BLOCK).min(n);
        let rows = span(j, self.columns[1]);
        let stride = self.columns[0];
        rows.flat_map(|r| span(i, stride).map(move |c| r * stride + c))
            .collect()
    }

    /// The layer's volume left in the columns, m^3 (m^2 in 2D).
    pub fn layer_volume(&self) -> Real {
        // A column's plan area is a particle's volume dx^D over dx.
        self.left.iter().sum::<Real>() * self.particle / self.dx
    }

    /// The volume made into particles so far (what the flow entrained), m^3.
    pub fn entrained(&self) -> Real {
        self.made.iter().map(|&k| k as Real).sum::<Real>() * self.particle
    }

    /// The volume eroded and carried by the flow but not yet made into
    /// particles (within half a particle per block either way), m^3.
    pub fn unmade(&self) -> Real {
        self.owed.iter().sum()
    }

    /// The depth the flow took from the bed (`bed`'s layer less what is
    /// left) on the hazard maps' `grid`: each column's spread over the cells
    /// its plan square covers (the map's volume is the columns').
    pub fn erosion_on<const D: usize>(&self, grid: &Raster, bed: &Bed<D>) -> Vec<Real> {
        let mut depth = vec![0.0; grid.ncols * grid.nrows];
        let area = grid.cell * if D == 3 { grid.cell } else { 1.0 };
        for (c, left) in self.left.iter().enumerate() {
            let centre = self.centre::<D>(c);
            let volume = (bed.thin_layer_at(&centre) - left) * self.dx.powi(D as i32 - 1);
            if volume > 0.0 {
                footprint::<D>(grid, &centre, self.dx, |cell, fraction| {
                    depth[cell] += volume * fraction / area;
                });
            }
        }
        depth
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A layer of `columns` plan columns of 2 m from (10, 20), 1 m deep.
    fn layer(columns: [usize; 2]) -> Entrainment {
        let n = columns[0] * columns[1];
        Entrainment {
            growth_rate: 0.01,
            dx: 2.0,
            origin: [10.0, 20.0],
            columns,
            density: 2000.0,
            particle: 8.0,
            gravity: 9.81,
            initial_stress: InitialStress::default(),
            left: vec![1.0; n],
            owed: vec![0.0; n],
            made: vec![0; n],
            next_id: 0,
        }
    }

    /// The columns are in `plan_lattice`'s order (the layer's depth is
    /// sampled there), every point of a column maps to it, and nothing
    /// maps outside them.
    #[test]
    fn columns_are_the_plan_lattices_in_its_order() {
        let e = layer([3, 2]);
        let (lo, hi) = (
            Vector::<3>::new(10.0, 20.0, 0.0),
            Vector::<3>::new(16.5, 24.9, 1.0),
        );
        let mut lattice = Vec::new();
        plan_lattice(&lo, &hi, 2.0, |plan| lattice.push(plan));
        assert_eq!(lattice.len(), 6);
        for (c, plan) in lattice.iter().enumerate() {
            assert_eq!(e.centre::<3>(c), *plan, "column {c}");
            for corner in [[-0.99, -0.99], [0.99, 0.99], [0.99, -0.99]] {
                let x = plan + Vector::<3>::new(corner[0], corner[1], 5.0);
                assert_eq!(e.column_of(&x), Some(c));
            }
        }
        assert_eq!(e.column_of(&Vector::<3>::new(16.1, 21.0, 0.0)), None);
        assert_eq!(e.column_of(&Vector::<3>::new(11.0, 19.9, 0.0)), None);
        let two = layer([4, 1]);
        assert_eq!(two.column_of(&Vector::<2>::new(15.0, 0.0)), Some(2));
        assert_eq!(two.centre::<2>(3), Vector::<2>::new(17.0, 0.0));
    }

    /// What the columns owe moves downstream with the flow, by the donor
    /// cell scheme, along either plan axis, and none is lost.
    #[test]
    fn what_is_owed_moves_with_the_flow() {
        let mut e = layer([3, 2]);
        e.owed[0] = 4.0;
        let still = Column {
            volume: 0.0,
            mass: 0.0,
            momentum: Vector::<3>::zeros(),
        };
        let mut columns = vec![still; 6];
        // Column 0 moves at 5 m/s along y: a quarter of its debt in 0.1 s.
        columns[0] = Column {
            volume: 1.0,
            mass: 2000.0,
            momentum: Vector::<3>::new(0.0, 1.0e4, 0.0),
        };
        e.carry(&columns, 0, 0.1);
        assert_eq!(e.owed[0], 4.0);
        e.carry(&columns, 1, 0.1);
        assert_eq!((e.owed[0], e.owed[3]), (3.0, 1.0));
        assert_eq!(e.owed.iter().sum::<Real>(), 4.0);
    }
}
