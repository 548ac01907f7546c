//! Contact with the terrain of a field case and with the walls of a tank.
//! The wall images resist penetration only through the soil particle's own
//! stress (`images`), which a particle falling freely (no neighbours, no
//! stress) does not have: spray off a cliff would otherwise fall through the
//! terrain layer. A soil particle found more than half a spacing under the
//! terrain surface (the bed the terrain particles lie under), or beyond a
//! tank's wall face (where the first layer of wall particles lies), is put
//! back at that depth, loses its velocity into the ground, `Delta v_n =
//! -min(v.n, 0)`, and, with a friction law, the Coulomb impulse that goes
//! with it: the tangential velocity loses `mu(|v_t|) Delta v_n`, never more
//! than it has (`FrictionLaw::slide` with the push `Delta v_n n` over a unit
//! time). A tank wall catches by its own condition (`Catch`): a free-slip
//! wall keeps the tangential velocity, a no-slip wall takes it out. Dense
//! flow never reaches that depth (its lowest particles rest half a spacing
//! or more above the top boundary layer).

use crate::terrain::bed::Bed;
use crate::terrain::field::{Field, normal};
use rayon::prelude::*;
use talus_solver::boundary::WallCondition;
use talus_solver::friction_law::FrictionLaw;
use talus_solver::particles::State;
use talus_solver::space::{Real, Vector};

/// Puts every particle that has sunk into the terrain `bed` back on it,
/// with the friction of the law at its place (`friction`, none: slip).
pub fn terrain<const D: usize>(
    state: &mut State<D>,
    bed: &Bed<D>,
    dx: Real,
    friction: Option<&(dyn Fn(&Vector<D>) -> FrictionLaw + Sync)>,
) {
    let up = D - 1;
    let step = bed.normal_step(dx);
    (state.x.par_iter_mut(), state.v.par_iter_mut())
        .into_par_iter()
        .for_each(|(x, v)| {
            let Some(height) = bed.at(x) else { return };
            let floor = height - 0.5 * dx;
            if x[up] >= floor {
                return;
            }
            x[up] = floor;
            let rule = friction.map_or(Catch::Slip, |law_at| Catch::Friction(law_at(x)));
            rule.catch(v, &normal(bed, x, step));
        });
}

/// The walls of a tank for the contact: the interior `[0, interior]` between
/// the wall faces, and how the walls normal to each axis catch a particle
/// (the end walls along x, the side walls along y in 3D, the floor).
#[derive(Clone, Debug)]
pub struct Tank<const D: usize> {
    pub interior: Vector<D>,
    pub walls: [Catch; D],
}

impl<const D: usize> Tank<D> {
    /// The tank of `interior` whose floor and end walls have `condition`
    /// and whose side walls (3D) have `side_walls`, `friction` the law of
    /// the friction walls.
    pub fn new(
        interior: Vector<D>,
        condition: WallCondition,
        side_walls: Option<WallCondition>,
        friction: Option<FrictionLaw>,
    ) -> Self {
        let walls = std::array::from_fn(|a| {
            let c = match side_walls {
                Some(side) if D == 3 && a == 1 => side,
                _ => condition,
            };
            Catch::of(c, friction)
        });
        Self { interior, walls }
    }
}

/// What a wall does to the velocity along it of a particle it catches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Catch {
    /// Kept: a free-slip wall, or terrain without a friction law.
    Slip,
    /// Reduced by the Coulomb impulse of the law: a friction wall, the terrain.
    Friction(FrictionLaw),
    /// Taken out: a no-slip wall.
    Stick,
}

impl Catch {
    /// The rule of a wall with `condition`, `friction` the friction walls' law.
    pub fn of(condition: WallCondition, friction: Option<FrictionLaw>) -> Self {
        match (condition, friction) {
            (WallCondition::NoSlip, _) => Catch::Stick,
            (WallCondition::Friction, Some(law)) => Catch::Friction(law),
            (WallCondition::Friction, None) | (WallCondition::FreeSlip, _) => Catch::Slip,
        }
    }

    /// The rule with the friction law's pore pressure ratio set to `r_u`
    /// where given (a stage's: `Stages::pore_pressure_ratio`).
    fn with_pore_pressure_ratio(self, r_u: Option<Real>) -> Self {
        match (self, r_u) {
            (Catch::Friction(law), Some(r)) => Catch::Friction(law.with_pore_pressure_ratio(r)),
            _ => self,
        }
    }

    /// Takes the velocity into the ground (along `-n`, n the outward normal
    /// of the ground) out of `v`, and the velocity along it by the rule.
    fn catch<const D: usize>(&self, v: &mut Vector<D>, n: &Vector<D>) {
        let vn = v.dot(n);
        if vn >= 0.0 {
            return;
        }
        *v -= n * vn;
        match self {
            Catch::Slip => {}
            Catch::Friction(law) => *v = law.slide(*v, &(n * -vn), (0.0, 1.0), 1.0),
            Catch::Stick => *v = Vector::<D>::zeros(),
        }
    }
}

/// Puts every particle that has gone more than half a spacing through a wall
/// of the `tank` (open at the top; along a `periodic` x there are no end
/// walls) back at that depth, caught by that wall's rule (its friction law
/// with the pore pressure ratio `r_u` where a stage has set one).
pub fn tank<const D: usize>(
    state: &mut State<D>,
    tank: &Tank<D>,
    periodic: bool,
    dx: Real,
    r_u: Option<Real>,
) {
    let top = D - 1;
    let walls = tank.walls.map(|w| w.with_pore_pressure_ratio(r_u));
    (state.x.par_iter_mut(), state.v.par_iter_mut())
        .into_par_iter()
        .for_each(|(x, v)| {
            for a in (0..D).filter(|&a| a > 0 || !periodic) {
                let (lo, hi) = (-0.5 * dx, tank.interior[a] + 0.5 * dx);
                let inward = if x[a] < lo {
                    x[a] = lo;
                    1.0
                } else if x[a] > hi && a != top {
                    x[a] = hi;
                    -1.0
                } else {
                    continue;
                };
                let mut n = Vector::<D>::zeros();
                n[a] = inward;
                walls[a].catch(v, &n);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(x: Vector<2>, v: Vector<2>) -> State<2> {
        State {
            x: vec![x],
            v: vec![v],
            rho: vec![1.0],
            sigma: vec![Default::default()],
            adps: vec![0.0],
            load: vec![],
        }
    }

    #[test]
    fn tank_contact_puts_particles_back_at_the_first_wall_layer() {
        let dx = 0.01;
        let law = FrictionLaw::coulomb(0.5);
        let friction = WallCondition::Friction;
        let tank_of = |c| Tank::new(Vector::<2>::new(1.0, 0.5), c, None, Some(law));
        let rough = tank_of(friction);
        // Through the floor, moving down and along: put back at -dx/2, the
        // downward 2 m/s taken out with 0.5 x 2 m/s of the sliding 3 m/s.
        let mut s = state(Vector::<2>::new(0.3, -0.008), Vector::<2>::new(3.0, -2.0));
        tank(&mut s, &rough, false, dx, None);
        assert_eq!(s.x[0], Vector::<2>::new(0.3, -0.005));
        assert!((s.v[0] - Vector::<2>::new(2.0, 0.0)).norm() < 1e-12);
        // A stage's pore pressure ratio 0.5 halves the friction: 0.5 m/s taken.
        let mut s = state(Vector::<2>::new(0.3, -0.008), Vector::<2>::new(3.0, -2.0));
        tank(&mut s, &rough, false, dx, Some(0.5));
        assert!((s.v[0] - Vector::<2>::new(2.5, 0.0)).norm() < 1e-12);
        // Beyond the far end wall, moving away from the tank: back, at rest along x.
        let mut s = state(Vector::<2>::new(1.007, 0.1), Vector::<2>::new(1.0, 0.0));
        tank(&mut s, &tank_of(WallCondition::FreeSlip), false, dx, None);
        assert_eq!(s.x[0], Vector::<2>::new(1.005, 0.1));
        assert_eq!(s.v[0], Vector::<2>::zeros());
        // Less than half a spacing in, above the top, or along a periodic x: left alone.
        for (x, periodic) in [
            ((0.3, -0.004), false),
            ((0.3, 0.9), false),
            ((1.2, 0.1), true),
        ] {
            let x = Vector::<2>::new(x.0, x.1);
            let mut s = state(x, Vector::<2>::new(1.0, -1.0));
            tank(&mut s, &rough, periodic, dx, None);
            assert_eq!((s.x[0], s.v[0]), (x, Vector::<2>::new(1.0, -1.0)));
        }
    }

    #[test]
    fn each_tank_wall_catches_by_its_own_condition() {
        let dx = 0.01;
        // A 3D tank with no-slip floor and end walls and free-slip side walls.
        let tank = Tank::new(
            Vector::<3>::new(1.0, 0.05, 0.5),
            WallCondition::NoSlip,
            Some(WallCondition::FreeSlip),
            None,
        );
        assert_eq!(tank.walls, [Catch::Stick, Catch::Slip, Catch::Stick]);
        let run = |x: (Real, Real, Real), v: (Real, Real, Real)| {
            let mut s = State {
                x: vec![Vector::<3>::new(x.0, x.1, x.2)],
                v: vec![Vector::<3>::new(v.0, v.1, v.2)],
                rho: vec![1.0],
                sigma: vec![Default::default()],
                adps: vec![0.0],
                load: vec![],
            };
            super::tank(&mut s, &tank, false, dx, None);
            (s.x[0], s.v[0])
        };
        // Through a glass side wall: only the velocity into it goes.
        let (x, v) = run((0.3, -0.007, 0.2), (1.0, -1.0, 0.5));
        assert_eq!(x, Vector::<3>::new(0.3, -0.005, 0.2));
        assert_eq!(v, Vector::<3>::new(1.0, 0.0, 0.5));
        // Through the no-slip floor: stopped.
        let (x, v) = run((0.3, 0.02, -0.006), (1.0, 0.2, -1.0));
        assert_eq!(x, Vector::<3>::new(0.3, 0.02, -0.005));
        assert_eq!(v, Vector::<3>::zeros());
        // Under the floor but leaving it: put back, the velocity kept.
        let (_, v) = run((0.3, 0.02, -0.006), (1.0, 0.2, 0.3));
        assert_eq!(v, Vector::<3>::new(1.0, 0.2, 0.3));
    }
}
