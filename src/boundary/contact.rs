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
//! time). Dense flow never reaches that depth (its lowest particles rest
//! half a spacing or more above the top boundary layer).

use super::FrictionLaw;
use crate::particles::State;
use crate::space::{Real, Vector};
use crate::terrain::bed::Bed;
use crate::terrain::field::{Field, normal};
use rayon::prelude::*;

/// Puts every particle that has sunk into the terrain `bed` back on it.
pub fn terrain<const D: usize>(
    state: &mut State<D>,
    bed: &Bed<D>,
    dx: Real,
    friction: Option<&FrictionLaw>,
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
            catch(v, &normal(bed, x, step), friction);
        });
}

/// Puts every particle that has gone more than half a spacing through a wall
/// of the tank `[0, interior]` (open at the top; along a `periodic` x there
/// are no end walls) back at that depth.
pub fn tank<const D: usize>(
    state: &mut State<D>,
    interior: &Vector<D>,
    periodic: bool,
    dx: Real,
    friction: Option<&FrictionLaw>,
) {
    let top = D - 1;
    (state.x.par_iter_mut(), state.v.par_iter_mut())
        .into_par_iter()
        .for_each(|(x, v)| {
            for a in (0..D).filter(|&a| a > 0 || !periodic) {
                let (lo, hi) = (-0.5 * dx, interior[a] + 0.5 * dx);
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
                catch(v, &n, friction);
            }
        });
}

/// Takes the velocity into the ground (along `-n`, n the outward normal of
/// the ground) out of `v`, with the Coulomb impulse of that change.
fn catch<const D: usize>(v: &mut Vector<D>, n: &Vector<D>, friction: Option<&FrictionLaw>) {
    let vn = v.dot(n);
    if vn < 0.0 {
        *v -= n * vn;
        if let Some(law) = friction {
            *v = law.slide(*v, &(n * -vn), 1.0);
        }
    }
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
        }
    }

    #[test]
    fn tank_contact_puts_particles_back_at_the_first_wall_layer() {
        let (interior, dx) = (Vector::<2>::new(1.0, 0.5), 0.01);
        let law = FrictionLaw::Coulomb { mu: 0.5 };
        // Through the floor, moving down and along: put back at -dx/2, the
        // downward 2 m/s taken out with 0.5 x 2 m/s of the sliding 3 m/s.
        let mut s = state(Vector::<2>::new(0.3, -0.008), Vector::<2>::new(3.0, -2.0));
        tank(&mut s, &interior, false, dx, Some(&law));
        assert_eq!(s.x[0], Vector::<2>::new(0.3, -0.005));
        assert!((s.v[0] - Vector::<2>::new(2.0, 0.0)).norm() < 1e-12);
        // Beyond the far end wall, moving away from the tank: back, at rest along x.
        let mut s = state(Vector::<2>::new(1.007, 0.1), Vector::<2>::new(1.0, 0.0));
        tank(&mut s, &interior, false, dx, None);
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
            tank(&mut s, &interior, periodic, dx, Some(&law));
            assert_eq!((s.x[0], s.v[0]), (x, Vector::<2>::new(1.0, -1.0)));
        }
    }
}
