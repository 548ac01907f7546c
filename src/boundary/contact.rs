//! Terrain contact of a field case. The wall images resist penetration only
//! through the soil particle's own stress (`images`), which a particle
//! falling freely (no neighbours, no stress) does not have: spray off a
//! cliff would otherwise fall through the terrain layer. A soil particle
//! found more than half a spacing under the terrain surface (the bed the
//! terrain particles lie under) is put back at that depth, loses its
//! velocity into the ground, `Delta v_n = -min(v.n, 0)`, and, with a friction
//! law, the Coulomb impulse that goes with it: the tangential velocity loses
//! `mu(|v_t|) Delta v_n`, never more than it has (`FrictionLaw::slide` with
//! the push `Delta v_n n` over a unit time). Dense flow never reaches that
//! depth (its lowest particles rest half a spacing or more above the top
//! boundary layer).

use super::FrictionLaw;
use crate::particles::State;
use crate::space::Real;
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
            let n = normal(bed, x, step);
            let vn = v.dot(&n);
            if vn < 0.0 {
                *v -= n * vn;
                if let Some(law) = friction {
                    *v = law.slide(*v, &(n * -vn), 1.0);
                }
            }
        });
}
