//! Particle storage: the moving soil particles as a structure of arrays
//! (the fixed boundary particles are `boundary::Walls`).

use crate::space::{Real, Sym3, Tensor3, Vector};
use serde::{Deserialize, Serialize};

/// The material index of an erodible layer's particles (`[erodible]`; the
/// release's is 0).
pub const ERODIBLE: u16 = 1;

/// A particle's normal load for basal friction: the walls' push relaxed
/// once and twice over the load time, `[N_1, N_2]`
/// (`boundary::friction::acting_load` gives the load friction acts on).
pub type Load = [Real; 2];

/// The evolving state of the soil particles: what a time step advances
/// (the integrator keeps a second one for its half step).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct State<const D: usize> {
    pub x: Vec<Vector<D>>,
    pub v: Vec<Vector<D>>,
    pub rho: Vec<Real>,
    /// Total (elasto-plastic) Cauchy stress, tension-positive, 3x3.
    pub sigma: Vec<Sym3>,
    /// Accumulated deviatoric plastic strain.
    pub adps: Vec<Real>,
    /// The normal load basal friction acts on, `[N_1, N_2]` of
    /// `boundary::friction` (accelerations, m/s^2; zero out of contact);
    /// empty in a case without friction walls.
    pub load: Vec<Load>,
}

/// Moving (soil) particles: their state (read through `Deref`: `soil.x`)
/// and what a step does not change. The simulation reorders them by cell as
/// they move (`id` is each particle's index in the order the case built them).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Soil<const D: usize> {
    pub state: State<D>,
    /// Initial positions, for displacements and the moved region.
    pub x0: Vec<Vector<D>>,
    pub mass: Vec<Real>,
    /// Index into the simulation's material table.
    pub material: Vec<u16>,
    /// Index of the particle in the order the case built them.
    pub id: Vec<u32>,
}

impl<const D: usize> std::ops::Deref for Soil<D> {
    type Target = State<D>;
    fn deref(&self) -> &State<D> {
        &self.state
    }
}

impl<const D: usize> std::ops::DerefMut for Soil<D> {
    fn deref_mut(&mut self) -> &mut State<D> {
        &mut self.state
    }
}

impl<const D: usize> State<D> {
    /// Keeps the particles with `keep[i]`, in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        retain(&mut self.x, keep);
        retain(&mut self.v, keep);
        retain(&mut self.rho, keep);
        retain(&mut self.sigma, keep);
        retain(&mut self.adps, keep);
        retain(&mut self.load, keep);
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

impl<const D: usize> Soil<D> {
    /// Appends a particle at rest.
    pub fn push(&mut self, x: Vector<D>, rho: Real, mass: Real, sigma: Tensor3, material: u16) {
        self.state.x.push(x);
        self.state.v.push(Vector::<D>::zeros());
        self.state.rho.push(rho);
        self.state.sigma.push(Sym3::from(&sigma));
        self.state.adps.push(0.0);
        self.x0.push(x);
        self.mass.push(mass);
        self.material.push(material);
        self.id.push(self.id.len() as u32);
    }

    /// Puts the particles in the order `order` (`new[k] = old[order[k]]`, a
    /// permutation), in place; `seen` is scratch space.
    pub fn permute(&mut self, order: &[u32], seen: &mut Vec<bool>) {
        assert_eq!(order.len(), self.len(), "a permutation of every particle");
        let s = &mut self.state;
        permute(&mut s.x, order, seen);
        permute(&mut s.v, order, seen);
        permute(&mut s.rho, order, seen);
        permute(&mut s.sigma, order, seen);
        permute(&mut s.adps, order, seen);
        permute(&mut s.load, order, seen);
        permute(&mut self.x0, order, seen);
        permute(&mut self.mass, order, seen);
        permute(&mut self.material, order, seen);
        permute(&mut self.id, order, seen);
    }

    /// The indices of the particles in the order of their ids (while every
    /// id is there, `by_id()[id]` is where particle `id` is now).
    pub fn by_id(&self) -> Vec<u32> {
        let mut at: Vec<u32> = (0..self.len() as u32).collect();
        at.sort_unstable_by_key(|&k| self.id[k as usize]);
        at
    }

    /// Keeps the particles with `keep[i]`, in their order.
    pub fn retain(&mut self, keep: &[bool]) {
        self.state.retain(keep);
        retain(&mut self.x0, keep);
        retain(&mut self.mass, keep);
        retain(&mut self.material, keep);
        retain(&mut self.id, keep);
    }
}

fn retain<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// `v[k] = old v[order[k]]` in place, one cycle of the permutation at a time.
fn permute<T: Copy>(v: &mut [T], order: &[u32], seen: &mut Vec<bool>) {
    seen.clear();
    seen.resize(v.len(), false);
    for start in 0..v.len() {
        if seen[start] {
            continue;
        }
        let first = v[start];
        let mut k = start;
        loop {
            seen[k] = true;
            let from = order[k] as usize;
            if from == start {
                v[k] = first;
                break;
            }
            v[k] = v[from];
            k = from;
        }
    }
}

/// About how many bytes a particle takes in a run (a soil particle in 3D:
/// its state and the integrator's copy, its rates and pair-sum buffers, its
/// share of the cell lists; `talus check` prints the estimate of a case).
pub const BYTES_PER_PARTICLE: Real = 600.0;

/// Refuses `count` particles of a kind (`what`) beyond the u32 indices of
/// the neighbour search or beyond this machine's memory, before any is made.
pub fn check_count(count: Real, what: &str) -> Result<(), String> {
    if count > u32::MAX as Real {
        return Err(format!(
            "gives about {count:.2e} {what}, expected at most {} (u32 indices)",
            u32::MAX
        ));
    }
    let needed = count * BYTES_PER_PARTICLE;
    match memory_bytes() {
        Some(total) if needed > total => Err(format!(
            "gives about {count:.2e} {what}, which need about {:.1} GiB, more than the {:.1} GiB \
             of memory of this machine",
            needed / 1073741824.0,
            total / 1073741824.0
        )),
        _ => Ok(()),
    }
}

/// The machine's physical memory (Linux `MemTotal`), None where unknown.
fn memory_bytes() -> Option<Real> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: Real = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_puts_every_field_in_the_new_order() {
        let mut soil = Soil::<2>::default();
        for k in 0..7 {
            let x = Vector::<2>::new(k as Real, 0.0);
            soil.push(
                x,
                1000.0 + k as Real,
                k as Real,
                Tensor3::identity() * k as Real,
                k,
            );
        }
        // Two cycles (0 3 5) (1 6) and fixed points 2, 4.
        let order = [3u32, 6, 2, 5, 4, 0, 1];
        soil.permute(&order, &mut Vec::new());
        for (k, &from) in order.iter().enumerate() {
            let f = from as Real;
            assert_eq!(soil.id[k], from);
            assert_eq!(soil.x[k][0], f);
            assert_eq!(soil.x0[k][0], f);
            assert_eq!(soil.rho[k], 1000.0 + f);
            assert_eq!(soil.mass[k], f);
            assert_eq!(soil.sigma[k][(1, 1)], f);
            assert_eq!(soil.material[k], from as u16);
        }
        assert_eq!(soil.by_id(), vec![5, 6, 2, 0, 4, 3, 1]);
    }
}
