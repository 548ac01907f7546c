//! CSV outputs: particles (`final.csv`, CSV frames) and `series.csv`.

use super::{Row, atomic_write};
use crate::space::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The header of `final.csv` (DESIGN.md).
pub const PARTICLE_HEADER: &str = "x,y,z,vx,vy,vz,rho,p,sxx,syy,szz,sxy,sxz,syz,adps,material,kind";

pub fn write_particles(path: &Path, rows: impl Iterator<Item = Row>) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, "{PARTICLE_HEADER}")?;
        for r in rows {
            let [x, y, z] = r.x;
            let [vx, vy, vz] = r.v;
            let [a, b, c, d, e, f] = r.s;
            let kind = if r.soil { "soil" } else { "boundary" };
            writeln!(
                w,
                "{x:e},{y:e},{z:e},{vx:e},{vy:e},{vz:e},{:e},{:e},{a:e},{b:e},{c:e},{d:e},{e:e},{f:e},{:e},{},{kind}",
                r.rho, r.p, r.adps, r.material
            )?;
        }
        Ok(())
    })
}

/// One row of `series.csv`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SeriesRow {
    pub t: Real,
    pub step: u64,
    pub dt: Real,
    pub kinetic_energy: Real,
    pub max_speed: Real,
    pub front: Real,
    pub height_at_wall: Real,
}

pub const SERIES_HEADER: &str = "t,step,dt,kinetic_energy,max_speed,front,height_at_wall";

pub fn write_series(path: &Path, rows: &[SeriesRow]) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, "{SERIES_HEADER}")?;
        for r in rows {
            writeln!(
                w,
                "{},{},{:e},{:e},{:e},{},{}",
                r.t, r.step, r.dt, r.kinetic_energy, r.max_speed, r.front, r.height_at_wall
            )?;
        }
        Ok(())
    })
}
