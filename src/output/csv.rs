//! CSV outputs: particles (`final.csv`, CSV frames), `series.csv`,
//! `profiles.csv` and the velocity fields `field_<t>.csv`.

use super::Row;
use serde::{Deserialize, Serialize};
use std::path::Path;
use talus_solver::files::atomic_write;
use talus_solver::measure::{Profile, VelocityField};
use talus_solver::space::Real;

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
    /// Tank cases: the front's x; field cases: the largest horizontal
    /// distance of a soil particle from the top of the source.
    pub front: Real,
    /// Tank cases only (NaN, written empty, for field cases).
    pub height_at_wall: Real,
    pub mean_speed: Real,
    /// Volume of the soil moving faster than `output.rest_speed`, m^3 (m^2 in 2D).
    pub moving_volume: Real,
    /// Volume the flow has entrained from an erodible layer so far
    /// (`Simulation::entrained_volume`; 0 without one), m^3 (m^2 in 2D).
    pub entrained_volume: Real,
}

pub const SERIES_HEADER: &str = "t,step,dt,kinetic_energy,max_speed,front,height_at_wall,mean_speed,moving_volume,entrained_volume";

pub fn write_series(path: &Path, rows: &[SeriesRow]) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, "{SERIES_HEADER}")?;
        for r in rows {
            writeln!(
                w,
                "{},{},{:e},{:e},{:e},{},{},{:e},{:e},{:e}",
                r.t,
                r.step,
                r.dt,
                r.kinetic_energy,
                r.max_speed,
                r.front,
                if r.height_at_wall.is_nan() {
                    String::new()
                } else {
                    r.height_at_wall.to_string()
                },
                r.mean_speed,
                r.moving_volume,
                r.entrained_volume
            )?;
        }
        Ok(())
    })
}

/// `profiles.csv`: `t,x,height`, one row per bin (x its centre) of each saved profile.
pub fn write_profiles(path: &Path, profiles: &[(Real, Profile)]) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, "t,x,height")?;
        for (t, p) in profiles {
            for (k, h) in p.heights.iter().enumerate() {
                writeln!(w, "{t},{:e},{h:e}", (k as Real + 0.5) * p.dx)?;
            }
        }
        Ok(())
    })
}

/// `field_<t>.csv`: `x,z,vx,vz` on every grid point, the velocity empty outside the material.
pub fn write_field(path: &Path, field: &VelocityField) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, "x,z,vx,vz")?;
        for (k, v) in field.v.iter().enumerate() {
            let (x, z) = field.point(k);
            match v {
                Some((vx, vz)) => writeln!(w, "{x:e},{z:e},{vx:e},{vz:e}")?,
                None => writeln!(w, "{x:e},{z:e},,")?,
            }
        }
        Ok(())
    })
}
