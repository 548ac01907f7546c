//! The SPH pair sums (docs/PHYSICS.md sections 1, 4, 5, 7; paper Eq. 12-18): one
//! pass over the pairs of soil particles, each pair once and added to both
//! (`neighbours::NeighbourList::for_each_pair`, whose order does not depend
//! on the thread count), two with mu(I); then each particle's wall
//! neighbours, from the same lists.
//!
//! - Continuity: `drho_i/dt = sum_j m_j v_ij . grad_i W_ij`.
//! - Velocity gradient: `L_i = sum_j (m_j/rho_j) (v_j - v_i) (x) grad_i W_ij`.
//! - Momentum: `dv_i/dt = sum_j m_j [(sigma_i + sigma_j)/(rho_i rho_j) - Pi_ij I
//!   + F_ij^n (R_i + R_j)] . grad_i W_ij + g`.
//! - With the mu(I) rheology the stress in the momentum sum is `sigma + sigma_v`
//!   (`material::MuI`), from a velocity-gradient pass over the same state.
//! - `Pi_ij` is the dissipation of `dissipation`: the artificial or constant
//!   viscosity, and optionally the dissipative pressure jump.
//!
//! Wall neighbours enter as images of the soil particle (`boundary`).

use crate::boundary::friction::Contact;
use crate::boundary::{self, WallPressure, Walls};
use crate::dissipation::{Dissipation, MaterialPairs, Viscosity, riemann_jump};
use crate::kernel::Kernel;
use crate::material::DruckerPrager;
use crate::neighbours::NeighbourList;
use crate::pair::{Image, PairSum, Side};
use crate::particles::{Soil, State};
use crate::space::{Matrix, Real, SymD, Tensor3, Vector, embed, in_plane, symmetric_eigen};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Artificial stress against the tensile instability (Gray, Monaghan & Swift 2001).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArtificialStress {
    /// epsilon of `R = -epsilon sigma'/rho^2` on positive principal stresses.
    pub epsilon: Real,
    /// Exponent n of `F_ij^n`, `F_ij = W(r_ij)/W(dx)`.
    pub n: Real,
}

impl Default for ArtificialStress {
    fn default() -> Self {
        Self {
            epsilon: 0.3,
            n: 2.55,
        }
    }
}

/// Everything the pair sums need besides the particles.
pub struct Model<'a, const D: usize> {
    pub kernel: Kernel,
    pub materials: &'a [DruckerPrager],
    pub gravity: Vector<D>,
    pub artificial_stress: ArtificialStress,
    /// `1/W(dx)` for the artificial-stress factor F_ij.
    pub inv_w_dx: Real,
    /// The form of the liquid-regime viscosity.
    pub viscosity: Viscosity,
    pub dissipation: Dissipation,
    /// The pressure of the wall images (`boundary::WallPressure`).
    pub wall_pressure: WallPressure,
    /// Whether a particle with no soil neighbour sheds its stress,
    /// `dsigma/dt = -sigma c_s/h` (over one acoustic time of the support): a
    /// grain in flight has no contacts, and a stress kept from the bulk would
    /// throw it off the first wall it meets. Such a particle then rests on
    /// the wall contact (`contact`), half a spacing into the wall.
    pub relax_isolated: bool,
    /// Whether the friction walls' share of the bed is wanted (a basal law
    /// with stresses: `boundary::friction::Contact::basal`).
    pub basal_share: bool,
}

/// The time derivatives of one soil particle at the state evaluated: the
/// pair sums over its neighbours, soil then walls. The density rate, the
/// acceleration `dv_i/dt = sum_j m_j f_ij + g` with `f_ij = [(sigma_i +
/// sigma_j)/(rho_i rho_j) - Pi_ij I + F_ij^n (R_i + R_j)] grad_i W_ij`, the
/// bracket of the momentum equation (`f_ji = -f_ij`, so one pair's bracket
/// serves both particles), and the velocity gradient, from which
/// `Model::stress_rate` gives the stress rate where the step is taken.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Rate<const D: usize> {
    pub drho: Real,
    pub grad_v: Matrix<D>,
    pub acc: Vector<D>,
    /// How many soil neighbours it has (none: the isolated-stress
    /// relaxation sheds its stress).
    pub neighbours: u32,
}

impl<const D: usize> Default for Rate<D> {
    fn default() -> Self {
        Self {
            drho: 0.0,
            grad_v: Matrix::<D>::zeros(),
            acc: Vector::<D>::zeros(),
            neighbours: 0,
        }
    }
}

impl<const D: usize> Rate<D> {
    /// The rates extrapolated linearly from `older` through these to `c` of
    /// the interval between them beyond these, `(1 + c) self - c older`
    /// (the neighbours these have).
    pub fn extrapolated(&self, older: &Rate<D>, c: Real) -> Rate<D> {
        Rate {
            drho: (1.0 + c) * self.drho - c * older.drho,
            grad_v: self.grad_v * (1.0 + c) - older.grad_v * c,
            acc: self.acc * (1.0 + c) - older.acc * c,
            neighbours: self.neighbours,
        }
    }

    /// Adds neighbour j of density `rho_j` and volume `V_j`, with `grad =
    /// grad_i W_ij`, `v_ij = v_i - v_j` and the bracket `f_ij`. Pair ij adds
    /// to j what it adds to i with `grad`, `v_ij` and `f_ij` reversed.
    #[inline(always)]
    fn add(
        &mut self,
        grad: &Vector<D>,
        vij: &Vector<D>,
        (rho_j, volume_j): (Real, Real),
        f: &Vector<D>,
    ) {
        let mass = rho_j * volume_j;
        self.drho += mass * vij.dot(grad);
        self.grad_v += Model::velocity_gradient(vij, volume_j, grad);
        self.acc += f * mass;
    }
}

/// `Side::art` of a particle without artificial stress.
const NO_ART: u32 = u32::MAX;
/// `Side::art` of a particle the cheap test could not clear (pre-pass only).
const MAYBE_ART: u32 = u32::MAX - 1;

/// The sums of soil particle i: those of its soil neighbours (the pair
/// pass), to which its wall neighbours are added.
struct Sums<'a, 'm, const D: usize> {
    model: &'a Model<'m, D>,
    pairs: &'a MaterialPairs,
    me: Side<D>,
    my_art: Option<&'a Matrix<D>>,
    sums: Rate<D>,
    /// The acceleration before the wall neighbours were added.
    before_walls: Vector<D>,
    /// The sum of the normals of the friction walls in the support.
    friction_normal: Vector<D>,
    /// The particle's basal area per volume (`boundary::friction::Contact`).
    basal: Real,
    /// Whether the walls' push is wanted (a case with friction walls).
    friction: bool,
    /// The normal of the wall neighbour being added, and whether it is a
    /// friction wall.
    wall_normal: Vector<D>,
    at_friction_wall: bool,
}

impl<const D: usize> Sums<'_, '_, D> {
    /// What the friction walls do (`boundary::friction::Contact`): their
    /// push `N n` (`boundary::friction::push`) and the basal share.
    fn contact(&self) -> Contact<D> {
        Contact {
            push: boundary::friction::push(
                &self.friction_normal,
                &(self.sums.acc - self.before_walls),
            ),
            basal: self.basal,
        }
    }
}

impl<const D: usize> PairSum<D> for Sums<'_, '_, D> {
    #[inline(always)]
    fn add(&mut self, xij: &Vector<D>, r2: Real, j: &Image<D>, art_j: Option<&Matrix<D>>) {
        self.model.wall_pair(xij, r2, j, art_j, self);
    }

    fn begin_walls(&mut self) {
        if self.friction {
            self.before_walls = self.sums.acc;
        }
    }

    fn friction_wall(&mut self, normal: &Vector<D>) {
        self.friction_normal += normal;
        self.at_friction_wall = true;
    }

    #[inline(always)]
    fn wall_normal(&mut self, normal: &Vector<D>) {
        self.wall_normal = *normal;
        self.at_friction_wall = false;
    }
}

/// The velocity gradient of particle i alone (the mu(I) pass's walls).
struct GradientSum<'a, 'm, const D: usize> {
    model: &'a Model<'m, D>,
    me: Side<D>,
    grad_v: Matrix<D>,
}

impl<const D: usize> PairSum<D> for GradientSum<'_, '_, D> {
    #[inline(always)]
    fn add(&mut self, xij: &Vector<D>, r2: Real, j: &Image<D>, _: Option<&Matrix<D>>) {
        let (_, _, grad) = self.model.gradient(xij, r2);
        self.grad_v += Model::velocity_gradient(&(self.me.v - j.v), j.volume, &grad);
    }
}

/// Artificial stress of Eq. 18: diagonalise the in-plane stress,
/// `R'_kk = -epsilon eta_k / rho^2` for `eta_k > 0`, rotate back.
pub fn artificial_stress<const D: usize>(sigma: &Tensor3, rho: Real, epsilon: Real) -> Matrix<D> {
    let s = in_plane::<D>(sigma);
    if compressed(&s) || epsilon == 0.0 {
        return Matrix::<D>::zeros();
    }
    let (eta, q) = symmetric_eigen(&s);
    let r = eta.map(|e| {
        if e > 0.0 {
            -epsilon * e / (rho * rho)
        } else {
            0.0
        }
    });
    q * Matrix::<D>::from_diagonal(&r) * q.transpose()
}

/// Whether every eigenvalue of `s` is <= 0 by Gershgorin's theorem (every
/// disc left of zero): the common compressed state needs no decomposition.
fn compressed<const D: usize>(s: &Matrix<D>) -> bool {
    (0..D).all(|r| {
        s[(r, r)]
            + (0..D)
                .filter(|&c| c != r)
                .map(|c| s[(r, c)].abs())
                .sum::<Real>()
            <= 0.0
    })
}

/// The buffers of `Model::rates`, kept between calls so that a step allocates
/// nothing. The per-particle ones are in the soil cell list's order.
#[derive(Default)]
pub struct Buffers<const D: usize> {
    sides: Vec<Side<D>>,
    positions: Vec<Vector<D>>,
    /// Each particle's rates (its sums over its neighbours).
    rates: Vec<Rate<D>>,
    /// What the friction walls do to each particle (`boundary`); empty in
    /// a case without friction walls.
    contacts: Vec<Contact<D>>,
    /// The particles that may carry artificial stress, and their `R`.
    stretched: Vec<u32>,
    arts: Vec<Matrix<D>>,
    /// mu(I): each particle's velocity gradient over its soil neighbours,
    /// then its viscous stress and kinematic viscosity `eta/rho`.
    gradients: Vec<Matrix<D>>,
    viscous: Vec<(Matrix<D>, Real)>,
    /// The largest kinematic viscosity of the last evaluation, m^2/s.
    pub max_kinematic_viscosity: Real,
    /// The constants of every two materials' pair terms.
    pairs: MaterialPairs,
}

/// The particles around a soil particle: the soil (its masses and
/// materials), the state being evaluated (the soil's own or the half step's),
/// the boundary, and the neighbour lists that hold every pair within the
/// support at that state (`NeighbourList::update`).
pub struct Neighbourhood<'a, const D: usize> {
    pub soil: &'a Soil<D>,
    pub state: &'a State<D>,
    pub walls: &'a Walls<D>,
    pub list: &'a NeighbourList<D>,
}

impl<const D: usize> Neighbourhood<'_, D> {
    /// Adds the image of every wall particle inside the kernel support of
    /// the soil particle at position `k` of the lists (seen as `me`, with
    /// artificial stress `my_art`) to `sum`, in a fixed order.
    #[inline(always)]
    fn add_walls(
        &self,
        k: usize,
        me: &Side<D>,
        my_art: Option<&Matrix<D>>,
        sum: &mut impl PairSum<D>,
    ) {
        let xi = &self.state.x[self.list.order()[k] as usize];
        boundary::add_images(self.walls, self.list, (k, xi), me, my_art, sum);
    }
}

impl<const D: usize> Model<'_, D> {
    /// The constants of each pair of the model's materials
    /// (`dissipation::MaterialPairs`).
    pub fn material_pairs(&self) -> MaterialPairs {
        let mut pairs = MaterialPairs::default();
        pairs.fill::<D>(self.materials, self.viscosity, self.kernel.h());
        pairs
    }

    /// r, `W'(r)` and `grad_i W_ij` at `x_ij`, `r^2 = |x_ij|^2` inside the support.
    #[inline(always)]
    fn gradient(&self, xij: &Vector<D>, r2: Real) -> (Real, Real, Vector<D>) {
        let r = r2.sqrt();
        let dw = self.kernel.dw(r);
        (r, dw, xij * (dw / r))
    }

    /// Velocity-gradient term `-(m_j/rho_j) v_ij (x) grad_i W_ij` of pair
    /// ij, `V_j = m_j/rho_j`.
    #[inline(always)]
    fn velocity_gradient(vij: &Vector<D>, volume_j: Real, grad: &Vector<D>) -> Matrix<D> {
        -(vij * volume_j) * grad.transpose()
    }

    /// The artificial-stress term `F_ij^n (R_i + R_j) grad_i W_ij` (per unit
    /// mass of j), where either particle has an `R`.
    #[inline(always)]
    fn artificial_stress_term(
        &self,
        r: Real,
        grad: &Vector<D>,
        art_i: Option<&Matrix<D>>,
        art_j: Option<&Matrix<D>>,
    ) -> Option<Vector<D>> {
        if art_i.is_none() && art_j.is_none() {
            return None;
        }
        let zero = Matrix::<D>::zeros();
        let art = art_i.unwrap_or(&zero) + art_j.unwrap_or(&zero);
        let f = self.kernel.w(r) * self.inv_w_dx;
        Some(art * grad * f.powf(self.artificial_stress.n))
    }

    /// Adds pair ij of soil particles, at `x_ij = x_i - x_j`, to the sums of
    /// both (`Rate`), `Pi_ij` the viscosity and the dissipative pressure
    /// jump `p_ij/(rho_i rho_j)`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn soil_pair(
        &self,
        pairs: &MaterialPairs,
        xij: &Vector<D>,
        r2: Real,
        (i, art_i): (&Side<D>, Option<&Matrix<D>>),
        (j, art_j): (&Side<D>, Option<&Matrix<D>>),
        sum_i: &mut Rate<D>,
        sum_j: &mut Rate<D>,
    ) {
        let (r, _, grad) = self.gradient(xij, r2);
        let vij = i.v - j.v;
        let vx = vij.dot(xij);
        let pair = pairs.get(i.material, j.material);
        let inv_rho2 = 1.0 / (i.rho * j.rho);
        let mut pi = 0.0;
        if self.viscosity.acts_on(vx) {
            pi += pair.pi(vx, r2, i.rho + j.rho, pairs.softening);
        }
        let d = &self.dissipation;
        if d.riemann && d.riemann_pairs.act_on(vx) {
            let rho = 0.5 * (i.rho + j.rho);
            let p = riemann_jump(pair.sound_speed, rho, vx / r, d.riemann_limiter);
            pi += p * inv_rho2;
        }
        let mut f = (i.stress + j.stress).apply(&grad) * inv_rho2 - grad * pi;
        if let Some(art) = self.artificial_stress_term(r, &grad, art_i, art_j) {
            f += art;
        }
        sum_i.add(&grad, &vij, (j.rho, j.volume), &f);
        sum_j.add(&-grad, &-vij, (i.rho, i.volume), &-f);
        sum_i.neighbours += 1;
        sum_j.neighbours += 1;
    }

    /// Adds the wall image j at `x_ij` to soil particle i's sums: the pair
    /// terms of `soil_pair` with the walls' own (`boundary`): the image has
    /// i's density and material, its stress `sigma_j` enters as `sigma_j
    /// grad` (`Image::stress_times`); the viscosity only with
    /// `Dissipation::wall_viscosity`, the wall's pressure jump
    /// (`boundary::wall_jump`), and the hydrostatic wall pressure.
    #[inline(always)]
    fn wall_pair(
        &self,
        xij: &Vector<D>,
        r2: Real,
        j: &Image<D>,
        art_j: Option<&Matrix<D>>,
        sums: &mut Sums<'_, '_, D>,
    ) {
        let i = &sums.me;
        let (r, dw, grad) = self.gradient(xij, r2);
        let vij = i.v - j.v;
        let d = &self.dissipation;
        let mut traction = i.stress.apply(&grad) + j.stress_times(&i.stress, &grad);
        if self.wall_pressure == WallPressure::Hydrostatic {
            let p = boundary::hydrostatic_pressure(i.rho, &self.gravity, xij);
            traction -= grad * p;
        }
        let mut f = traction / (i.rho * i.rho);
        let vx = vij.dot(xij);
        if d.wall_viscosity && self.viscosity.acts_on(vx) {
            let pair = sums.pairs.get(i.material, i.material);
            f -= grad * pair.pi(vx, r2, i.rho + i.rho, sums.pairs.softening);
        }
        if let Some(art) = self.artificial_stress_term(r, &grad, sums.my_art, art_j) {
            f += art;
        }
        sums.sums.add(&grad, &vij, (i.rho, j.volume), &f);
        if self.basal_share && sums.at_friction_wall {
            sums.basal -= 2.0 * j.volume * grad.dot(&sums.wall_normal);
        }
        if d.riemann {
            let mi = &self.materials[i.material as usize];
            let n = &sums.wall_normal;
            sums.sums.acc += boundary::wall_jump(d, mi, &i.v, i.rho, n, j.volume, dw);
        }
    }

    /// Adds the mu(I) viscous stress (docs/PHYSICS.md section 7) to the stress the
    /// neighbours see, from the velocity gradient at the same state (one more
    /// pass over the neighbours, taken only when a material uses mu(I)).
    /// Returns the largest kinematic viscosity.
    fn add_viscous_stress(&self, around: &Neighbourhood<'_, D>, buffers: &mut Buffers<D>) -> Real {
        let (soil, state) = (around.soil, around.state);
        let sides = &buffers.sides;
        buffers.gradients.clear();
        buffers.gradients.resize(sides.len(), Matrix::<D>::zeros());
        let pair =
            |xab: &Vector<D>, r2, a: usize, b: usize, ga: &mut Matrix<D>, gb: &mut Matrix<D>| {
                let (_, _, grad) = self.gradient(xab, r2);
                let vab = sides[a].v - sides[b].v;
                *ga += Self::velocity_gradient(&vab, sides[b].volume, &grad);
                *gb += Self::velocity_gradient(&-vab, sides[a].volume, &-grad);
            };
        let positions = &buffers.positions;
        around
            .list
            .for_each_pair(positions, &mut buffers.gradients, &pair);
        let (order, gradients) = (around.list.order(), &buffers.gradients);
        (0..sides.len())
            .into_par_iter()
            .map(|k| {
                let i = order[k] as usize;
                let Some(rheology) = self.materials[soil.material[i] as usize].mu_i else {
                    return (Matrix::<D>::zeros(), 0.0);
                };
                let mut sum = GradientSum {
                    model: self,
                    me: sides[k],
                    grad_v: gradients[k],
                };
                around.add_walls(k, &sides[k], None, &mut sum);
                let (stress, eta) =
                    rheology.viscous_stress(&state.sigma[i].tensor(), &embed(&sum.grad_v));
                (in_plane::<D>(&stress), eta / state.rho[i])
            })
            .collect_into_vec(&mut buffers.viscous);
        buffers
            .sides
            .par_iter_mut()
            .zip(buffers.viscous.par_iter())
            .for_each(|(side, v)| side.stress = side.stress + SymD::from_upper(&v.0));
        buffers
            .viscous
            .par_iter()
            .map(|v| v.1)
            .reduce(|| 0.0, Real::max)
    }

    /// Decomposes the stress of the particles the pre-pass marked
    /// `MAYBE_ART` (in parallel, into `buffers.arts`, reusing its buffers)
    /// and points each that has artificial stress at its `R`: only those
    /// particles store one.
    fn gather_artificial_stress(&self, around: &Neighbourhood<'_, D>, buffers: &mut Buffers<D>) {
        let (order, sigma) = (around.list.order(), &around.state.sigma);
        buffers.stretched.clear();
        buffers.stretched.extend(
            (0..order.len() as u32).filter(|&k| buffers.sides[k as usize].art == MAYBE_ART),
        );
        let eps = self.artificial_stress.epsilon;
        let sides = &buffers.sides;
        buffers
            .stretched
            .par_iter()
            .map(|&k| {
                let k = k as usize;
                artificial_stress::<D>(&sigma[order[k] as usize].tensor(), sides[k].rho, eps)
            })
            .collect_into_vec(&mut buffers.arts);
        for (n, &k) in buffers.stretched.iter().enumerate() {
            buffers.sides[k as usize].art = if buffers.arts[n] == Matrix::<D>::zeros() {
                NO_ART
            } else {
                n as u32
            };
        }
    }

    /// Gathers what the pair loops read of each soil particle, in the soil
    /// cell list's order (`Buffers`).
    fn gather_sides(&self, around: &Neighbourhood<'_, D>, buffers: &mut Buffers<D>) {
        let (soil, state) = (around.soil, around.state);
        let order = around.list.order();
        let eps = self.artificial_stress.epsilon;
        order
            .par_iter()
            .map(|&j| {
                let j = j as usize;
                let sigma = in_plane::<D>(&state.sigma[j].tensor());
                let volume = soil.mass[j] / state.rho[j];
                Side {
                    v: state.v[j],
                    rho: state.rho[j],
                    volume,
                    stress: SymD::from_upper(&sigma),
                    material: soil.material[j],
                    art: if eps == 0.0 || compressed(&sigma) {
                        NO_ART
                    } else {
                        MAYBE_ART
                    },
                }
            })
            .collect_into_vec(&mut buffers.sides);
        order
            .par_iter()
            .map(|&j| state.x[j as usize])
            .collect_into_vec(&mut buffers.positions);
        self.gather_artificial_stress(around, buffers);
    }

    /// Sums every soil particle's soil neighbours into `buffers.rates`, in
    /// the soil cell list's order (each pair once, `CellList::for_each_pair`).
    fn soil_sums(&self, around: &Neighbourhood<'_, D>, buffers: &mut Buffers<D>) {
        self.gather_sides(around, buffers);
        buffers.max_kinematic_viscosity = if self.materials.iter().any(|m| m.mu_i.is_some()) {
            self.add_viscous_stress(around, buffers)
        } else {
            0.0
        };
        buffers
            .pairs
            .fill::<D>(self.materials, self.viscosity, self.kernel.h());
        let (pairs, sides, arts) = (&buffers.pairs, &buffers.sides, &buffers.arts);
        buffers.rates.clear();
        buffers.rates.resize(sides.len(), Rate::default());
        let art = |side: &Side<D>| arts.get(side.art as usize);
        let pair = |xab: &Vector<D>, r2, a: usize, b: usize, sa: &mut _, sb: &mut _| {
            let (i, j) = (&sides[a], &sides[b]);
            self.soil_pair(pairs, xab, r2, (i, art(i)), (j, art(j)), sa, sb);
        };
        let (positions, rates) = (&buffers.positions, &mut buffers.rates);
        around.list.for_each_pair(positions, rates, &pair);
    }

    /// Computes every soil particle's rates at the current state into
    /// `buffers` (`Buffers::rates`), and with `friction` (a case with
    /// friction walls) the push of the friction walls on each. The
    /// neighbour lists of `around` must hold at its state.
    pub fn rates(&self, around: &Neighbourhood<'_, D>, buffers: &mut Buffers<D>, friction: bool) {
        self.soil_sums(around, buffers);
        let (pairs, sides, arts) = (&buffers.pairs, &buffers.sides, &buffers.arts);
        let add_walls = |k: usize, rate: &mut Rate<D>| {
            let me = sides[k];
            let mut sums = Sums {
                model: self,
                pairs,
                me,
                my_art: arts.get(me.art as usize),
                sums: *rate,
                before_walls: Vector::<D>::zeros(),
                friction_normal: Vector::<D>::zeros(),
                basal: 0.0,
                friction,
                wall_normal: Vector::<D>::zeros(),
                at_friction_wall: false,
            };
            around.add_walls(k, &me, sums.my_art, &mut sums);
            *rate = sums.sums;
            rate.acc += self.gravity;
            sums.contact()
        };
        let (rates, contacts) = (&mut buffers.rates, &mut buffers.contacts);
        contacts.clear();
        if friction {
            contacts.resize(rates.len(), Contact::default());
            rates
                .par_iter_mut()
                .zip(contacts.par_iter_mut())
                .enumerate()
                .for_each(|(k, (rate, contact))| *contact = add_walls(k, rate));
        } else {
            rates.par_iter_mut().enumerate().for_each(|(k, rate)| {
                add_walls(k, rate);
            });
        }
    }

    /// The stress rate `dsigma/dt` and plastic multiplier rate of a particle
    /// of `material` with `rate`, at stress `sigma` and `speed`
    /// (`DruckerPrager::stress_rate` with the velocity gradient of `rate`),
    /// or, with the isolated-stress relaxation and no soil neighbour,
    /// `-sigma c_s/h`.
    #[inline]
    pub fn stress_rate(
        &self,
        rate: &Rate<D>,
        material: &DruckerPrager,
        sigma: &Tensor3,
        speed: Real,
    ) -> (Tensor3, Real) {
        if self.relax_isolated && rate.neighbours == 0 {
            return (sigma * (-material.sound_speed / self.kernel.h()), 0.0);
        }
        material
            .at_speed(speed)
            .stress_rate(sigma, &embed(&rate.grad_v))
    }
}

impl<const D: usize> Buffers<D> {
    /// Every soil particle's rates from the last evaluation, in the soil
    /// cell list's order (`CellList::rank` finds a particle's).
    pub fn rates(&self) -> &[Rate<D>] {
        &self.rates
    }

    /// What the friction walls do to each particle, in the same order;
    /// empty in a case without friction walls.
    pub fn contacts(&self) -> &[Contact<D>] {
        &self.contacts
    }

    /// The last evaluation in the soil's order, particle i's at `rank[i]`.
    pub fn carried(&self, rank: &[u32]) -> Carried<D> {
        let contacts = match self.contacts.is_empty() {
            true => Vec::new(),
            false => rank.iter().map(|&k| self.contacts[k as usize]).collect(),
        };
        Carried {
            rates: rank.iter().map(|&k| self.rates[k as usize]).collect(),
            contacts,
            max_kinematic_viscosity: self.max_kinematic_viscosity,
        }
    }

    /// Takes up an evaluation `carried` kept (in the soil's order).
    pub fn restore(&mut self, carried: &Carried<D>) {
        self.rates.clone_from(&carried.rates);
        self.contacts.clone_from(&carried.contacts);
        self.max_kinematic_viscosity = carried.max_kinematic_viscosity;
    }
}

/// An evaluation's rates in the soil's order (`Buffers::carried`): what a
/// checkpoint keeps of the rates a step carries to the next.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Carried<const D: usize> {
    pub rates: Vec<Rate<D>>,
    pub contacts: Vec<Contact<D>>,
    pub max_kinematic_viscosity: Real,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Walls;
    use crate::dissipation::RiemannPairs;
    use crate::kernel::KernelKind;
    use crate::material::{DpFit, MaterialParams};
    use crate::neighbours::CellList;
    use crate::space::Sym3;

    /// The pair pass adds to each particle what a gather over all the other
    /// particles adds (each pair's i side of `soil_pair`, brute force): so
    /// the j sides and the strips are right. A column of the Bui et al.
    /// (2008) case's sand, 20 by 10 particles at 1 cm with its numerics
    /// (h = 1.2 dx, its viscosity, the pressure jump), shaken out of its
    /// lattice, with random velocities and stresses (some particles in
    /// tension, so the artificial stress takes part).
    #[test]
    fn the_pair_pass_adds_what_a_gather_adds() {
        let dx = 0.01;
        let sand = MaterialParams {
            viscosity_alpha: None,
            kinematic_viscosity: Some(4.0e-4),
            ..crate::material::tests::sand_params()
        };
        let materials = [DruckerPrager::new(&sand, DpFit::PlaneStrain)];
        let kernel = Kernel::new(KernelKind::YangLiu, 1.2 * dx, 2);
        let mut soil = Soil::<2>::default();
        for (i, j) in (0..20).flat_map(|i| (0..10).map(move |j| (i, j))) {
            let x = Vector::<2>::new((i as Real + 0.5) * dx, (j as Real + 0.5) * dx);
            let mass = sand.density * dx * dx;
            soil.push(x, sand.density, mass, Tensor3::zeros(), 0);
        }
        let model = Model {
            kernel,
            materials: &materials,
            gravity: Vector::<2>::new(0.0, -9.81),
            artificial_stress: ArtificialStress::default(),
            inv_w_dx: 1.0 / kernel.w(dx),
            viscosity: Viscosity::of(&materials),
            dissipation: Dissipation {
                riemann: true,
                riemann_pairs: RiemannPairs::Separating,
                ..Dissipation::default()
            },
            wall_pressure: WallPressure::Image,
            relax_isolated: false,
            basal_share: false,
        };
        let walls = Walls::<2>::default();
        let (lo, hi) = (Vector::<2>::new(-0.1, -0.1), Vector::<2>::new(0.3, 0.2));
        let support = kernel.support();
        let mut wall_cells = CellList::new(lo, hi, 1.1 * support);
        wall_cells.build(&walls.x);
        let mut list =
            NeighbourList::new(CellList::new(lo, hi, 1.1 * support), support, 0.1 * support);
        let mut uniform = crate::neighbours::tests::random(17);
        let mut rnd = move || uniform() - 0.5;
        let state = &mut soil.state;
        for k in 0..state.len() {
            state.x[k] += Vector::<2>::new(rnd(), rnd()) * 0.006;
            state.v[k] = Vector::<2>::new(rnd(), rnd());
            state.rho[k] *= 1.0 + 0.02 * rnd();
            let t =
                Tensor3::from_fn(|r, c| 400.0 * rnd() + if r == c { 100.0 * rnd() } else { 0.0 });
            state.sigma[k] = Sym3::from(&(t + t.transpose()));
        }
        list.update(&soil.x, &walls.x, &wall_cells);
        let around = Neighbourhood {
            soil: &soil,
            state: &soil.state,
            walls: &walls,
            list: &list,
        };
        let n = soil.len();
        let mut buffers = Buffers::default();
        model.soil_sums(&around, &mut buffers);
        assert!(
            !buffers.arts.is_empty(),
            "some particles carry artificial stress"
        );
        let (sides, rank) = (&buffers.sides, list.rank());
        let side = |i: usize| {
            let s = &sides[rank[i] as usize];
            (s, buffers.arts.get(s.art as usize))
        };
        let s2 = model.kernel.support().powi(2);
        let expected: Vec<Rate<2>> = (0..n)
            .map(|i| {
                let (mut sum, mut ignored) = (Rate::default(), Rate::default());
                for j in (0..n).filter(|&j| j != i) {
                    let xij = soil.x[i] - soil.x[j];
                    let r2 = xij.norm_squared();
                    if r2 < s2 {
                        let pairs = &buffers.pairs;
                        model.soil_pair(pairs, &xij, r2, side(i), side(j), &mut sum, &mut ignored);
                    }
                }
                sum
            })
            .collect();
        type Field = fn(&Rate<2>) -> Vec<Real>;
        let fields: [(&str, Field); 3] = [
            ("drho", |s| vec![s.drho]),
            ("grad_v", |s| s.grad_v.iter().copied().collect()),
            ("acc", |s| s.acc.iter().copied().collect()),
        ];
        for (name, field) in fields {
            let scale = expected
                .iter()
                .flat_map(field)
                .map(Real::abs)
                .fold(0.0, Real::max);
            assert!(scale > 0.0, "{name}");
            for i in 0..n {
                let got = &buffers.rates[rank[i] as usize];
                assert_eq!(
                    got.neighbours, expected[i].neighbours,
                    "particle {i}'s neighbours"
                );
                for (g, e) in field(got).iter().zip(field(&expected[i])) {
                    assert!(
                        (g - e).abs() <= 1e-12 * scale,
                        "particle {i}'s {name}: {g} against {e}"
                    );
                }
            }
        }
    }

    #[test]
    fn artificial_stress_acts_on_tensile_principal_stresses_only() {
        let rho = 2.0;
        // Compression: nothing.
        let c = Tensor3::from_diagonal(&nalgebra::Vector3::new(-3.0, -1.0, -2.0));
        assert_eq!(artificial_stress::<2>(&c, rho, 0.3), Matrix::<2>::zeros());
        // Diagonal, one tensile axis: R = -eps sigma / rho^2 on that axis.
        let t = Tensor3::from_diagonal(&nalgebra::Vector3::new(4.0, -1.0, 7.0));
        let r = artificial_stress::<2>(&t, rho, 0.3);
        assert_eq!(r, Matrix::<2>::new(-0.3 * 4.0 / 4.0, 0.0, 0.0, 0.0));
        // The out-of-plane stress (index 2 in 2D) does not enter the 2D decomposition...
        // ...but in 3D all three principal stresses do.
        let r3 = artificial_stress::<3>(&t, rho, 0.3);
        assert!(
            (r3 - Matrix::<3>::from_diagonal(&Vector::<3>::new(-0.3, 0.0, -0.3 * 7.0 / 4.0)))
                .norm()
                < 1e-15
        );
        // Rotated input: R rotates with the stress.
        let q = nalgebra::Rotation3::from_euler_angles(0.4, 1.0, -0.3);
        let q = q.matrix();
        let rotated = q * t * q.transpose();
        let rr = artificial_stress::<3>(&rotated, rho, 0.3);
        assert!((rr - q * r3 * q.transpose()).norm() < 1e-12);
    }
}
