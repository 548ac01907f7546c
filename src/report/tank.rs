//! The report of a tank case: the free surface at each of
//! `output.profile_times` (`profiles.csv`, `profiles.png`), the velocity
//! field on the mid-plane at each of `output.field_times`, and at the end
//! the headline (front, thick front, height at the wall, errors against the
//! measured reference) with `profile.png`.

use crate::output::csv::{write_field, write_profiles};
use crate::output::plot::{
    ProfilePlot, profile_points, write_field_png, write_profile_png, write_profiles_png,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use talus_sim::case::Setup;
use talus_sim::simulation::Simulation;
use talus_solver::measure::{self, Headline, Profile, ReferenceErrors, VelocityField};
use talus_solver::space::Real;

/// What a tank case has measured so far.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TankReport {
    /// The profiles of `output.profile_times` reached so far.
    profiles: Vec<(Real, Profile)>,
}

/// The free surface at one time, as `summary.json` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct TimedProfile {
    pub t: Real,
    pub front_m: Real,
    pub height_at_wall_m: Real,
    #[serde(skip)]
    pub profile: Profile,
}

/// The end of a tank run: the headline, the timed profiles and the final surface.
pub struct TankResults {
    pub headline: Headline,
    pub profiles: Vec<TimedProfile>,
    pub final_profile: Profile,
}

impl TankReport {
    /// The front and the height at the wall now (for `series.csv`).
    pub fn front<const D: usize>(sim: &Simulation<D>) -> (Real, Real) {
        let surface = Profile::surface(&sim.soil, sim.case().resolution.dx, |i| sim.in_flow(i));
        (surface.front(), surface.height_at_wall())
    }

    /// The profile and velocity field outputs due at time `t`, into `out`.
    pub fn stop<const D: usize>(
        &mut self,
        sim: &Simulation<D>,
        t: Real,
        out: &Path,
    ) -> anyhow::Result<()> {
        let case = sim.case();
        let dx = case.resolution.dx;
        let name = &case.name;
        if case.output.profile_times.contains(&t) {
            self.profiles
                .push((t, Profile::surface(&sim.soil, dx, |i| sim.in_flow(i))));
            write_profiles(&out.join("profiles.csv"), &self.profiles)?;
            let lines: Vec<_> = self
                .profiles
                .iter()
                .map(|(t, p)| (format!("t = {t} s"), profile_points(p)))
                .collect();
            let title = format!("{name}: free-surface profiles");
            write_profiles_png(&out.join("profiles.png"), &title, &lines, None)
                .map_err(|e| anyhow::anyhow!("profiles.png: {e}"))?;
        }
        if case.output.field_times.contains(&t) {
            let Setup::Tank { domain, .. } = case.setup() else {
                unreachable!("a tank report")
            };
            let y_mid = 0.5 * domain.width.unwrap_or(0.0);
            let field = VelocityField::sample(&sim.soil, &sim.kernel, dx, y_mid);
            let stem = format!("field_{t:.3}");
            write_field(&out.join(format!("{stem}.csv")), &field)?;
            write_field_png(
                &out.join(format!("{stem}.png")),
                &format!("{name}: velocity on the mid-plane at t = {t} s"),
                &field,
            )
            .map_err(|e| anyhow::anyhow!("{stem}.png: {e}"))?;
        }
        Ok(())
    }

    /// Front, height at the wall, errors against the reference, and the
    /// profile plot (into `out`).
    pub fn finish<const D: usize>(
        &self,
        sim: &Simulation<D>,
        out: &Path,
    ) -> anyhow::Result<TankResults> {
        let case = sim.case();
        let Setup::Tank { column, .. } = case.setup() else {
            unreachable!("a tank report")
        };
        let dx = case.resolution.dx;
        let surface = Profile::surface(&sim.soil, dx, |i| sim.in_flow(i));
        let reference = case.reference.as_ref();
        let threshold = reference.map(|r| r.moved_threshold).unwrap_or(0.002);
        let failure = measure::failure_line(&sim.soil, dx, threshold);
        let read = |p: &Option<PathBuf>| -> anyhow::Result<Option<Vec<(Real, Real)>>> {
            p.as_ref()
                .map(|p| measure::read_points(p).map_err(anyhow::Error::msg))
                .transpose()
        };
        let measured_surface = reference.map(|r| read(&r.surface)).transpose()?.flatten();
        let measured_failure = reference.map(|r| read(&r.failure)).transpose()?.flatten();
        let errors = measured_surface.as_ref().map(|s| {
            ReferenceErrors::new(
                &surface,
                Some(&failure),
                s,
                measured_failure.as_deref(),
                threshold,
            )
        });
        let particles: Vec<(Real, Real, bool)> = (0..sim.soil.len())
            .map(|i| {
                let x = sim.soil.x[i];
                (x[0], x[D - 1], (x - sim.soil.x0[i]).norm() > threshold)
            })
            .collect();
        write_profile_png(
            &out.join("profile.png"),
            &ProfilePlot {
                title: &format!("{}: final deposit at t = {:.3} s", case.name, sim.time),
                particles: &particles,
                surface: &surface,
                failure: Some(&failure),
                measured_surface: measured_surface.as_deref(),
                measured_failure: measured_failure.as_deref(),
            },
        )
        .map_err(|e| anyhow::anyhow!("profile.png: {e}"))?;
        let headline = Headline {
            front_m: surface.front(),
            thick_front_m: surface.thick_front(),
            runout_ratio: (surface.front() - column.length) / column.length,
            height_at_wall_m: surface.height_at_wall(),
            final_max_speed_m_s: sim.max_speed(),
            entrained_volume_m3: case.erodible().map(|_| sim.entrained_volume()),
            unmade_volume_m3: sim.entrainment.as_ref().map(|e| e.unmade()),
            reference: errors,
        };
        Ok(TankResults {
            headline,
            profiles: self
                .profiles
                .iter()
                .map(|(t, p)| TimedProfile {
                    t: *t,
                    front_m: p.front(),
                    height_at_wall_m: p.height_at_wall(),
                    profile: p.clone(),
                })
                .collect(),
            final_profile: surface,
        })
    }
}
