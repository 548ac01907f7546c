//! The file formats of a run's outputs (DESIGN.md "Outputs"): frames
//! (`frames/*.vtu` + `frames.pvd`, or CSV), `series.csv`, `final.csv`,
//! profiles and velocity fields, and the plots. Every file is written
//! atomically (`files::atomic_write`).

pub mod animation;
pub mod csv;
pub mod frames;
pub mod plot;
pub mod vtk;

use talus_solver::particles::Soil;
use talus_solver::space::{Real, Tensor3, Vector};

/// The physical (x, y, z) of a simulation vector: in 2D the plane is x-z and y = 0.
pub fn xyz<const D: usize>(v: &Vector<D>) -> [Real; 3] {
    if D == 2 {
        [v[0], 0.0, v[1]]
    } else {
        [v[0], v[1], v[2]]
    }
}

/// Stress components in the order `sxx, syy, szz, sxy, sxz, syz`. In 2D the
/// solver's axes are (x, z, y): y is the out-of-plane direction, whose normal
/// stress `syy` is the plane-strain out-of-plane stress and whose shears are 0.
pub fn stress6<const D: usize>(s: &Tensor3) -> [Real; 6] {
    let (x, y, z) = if D == 2 { (0, 2, 1) } else { (0, 1, 2) };
    [
        s[(x, x)],
        s[(y, y)],
        s[(z, z)],
        s[(x, y)],
        s[(x, z)],
        s[(y, z)],
    ]
}

/// The tensor of the six components `stress6` gives (the inverse of
/// `stress6`: the tensor is symmetric).
pub fn stress_of6<const D: usize>(c: &[Real; 6]) -> Tensor3 {
    let (x, y, z) = if D == 2 { (0, 2, 1) } else { (0, 1, 2) };
    let mut s = Tensor3::zeros();
    for (k, (r, col)) in [(x, x), (y, y), (z, z), (x, y), (x, z), (y, z)]
        .into_iter()
        .enumerate()
    {
        s[(r, col)] = c[k];
        s[(col, r)] = c[k];
    }
    s
}

/// One particle as the output files see it.
pub struct Row {
    pub x: [Real; 3],
    pub v: [Real; 3],
    pub rho: Real,
    pub p: Real,
    pub s: [Real; 6],
    pub adps: Real,
    pub material: u16,
    pub soil: bool,
}

/// Soil particles then the boundary particles at `boundary` (at rest,
/// reference density, no stress).
pub fn rows<'a, const D: usize>(
    soil: &'a Soil<D>,
    boundary: impl Iterator<Item = Vector<D>> + 'a,
    wall_density: Real,
) -> impl Iterator<Item = Row> + 'a {
    soil_rows(soil).chain(boundary_rows(boundary, wall_density))
}

/// The soil particles, in the order of their ids.
pub fn soil_rows<const D: usize>(soil: &Soil<D>) -> impl Iterator<Item = Row> + '_ {
    soil.by_id()
        .into_iter()
        .map(move |i| i as usize)
        .map(move |i| Row {
            x: xyz(&soil.x[i]),
            v: xyz(&soil.v[i]),
            rho: soil.rho[i],
            p: -soil.sigma[i].trace() / 3.0,
            s: stress6::<D>(&soil.sigma[i].tensor()),
            adps: soil.adps[i],
            material: soil.material[i],
            soil: true,
        })
}

/// The boundary particles at `boundary`: at rest, at `wall_density`,
/// without stress.
pub fn boundary_rows<const D: usize>(
    boundary: impl Iterator<Item = Vector<D>>,
    wall_density: Real,
) -> impl Iterator<Item = Row> {
    boundary.map(move |x| Row {
        x: xyz(&x),
        v: [0.0; 3],
        rho: wall_density,
        p: 0.0,
        s: [0.0; 6],
        adps: 0.0,
        material: 0,
        soil: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The six output components give back the tensor, in 2D (x, z in the
    /// plane, y out of it) and in 3D.
    #[test]
    fn stress_components_round_trip() {
        let t = Tensor3::new(1.0, 4.0, 5.0, 4.0, 2.0, 6.0, 5.0, 6.0, 3.0);
        assert_eq!(stress_of6::<3>(&stress6::<3>(&t)), t);
        assert_eq!(stress_of6::<2>(&stress6::<2>(&t)), t);
        // 2D: syy is the out-of-plane entry (2, 2), szz the plane's (1, 1).
        assert_eq!(stress6::<2>(&t)[1], 3.0);
        assert_eq!(stress6::<2>(&t)[2], 2.0);
    }
}
