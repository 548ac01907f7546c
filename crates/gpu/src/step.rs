//! The whole time step on the device (`shaders/step.wgsl`), the midpoint
//! scheme of `integrator` pass for pass: the rates at the step's start
//! where the last two half steps' do not hold (`integrator::Predictor`),
//! the stable time step (a reduction: its one number comes back
//! to the host, which lands the clock on stage and output times as the CPU
//! does), the half step predicted from the last two evaluations, the
//! rates there, the full step, the tank's contact
//! and the check of the new state (the first bad particle's index comes
//! back). The soil stays on the device between steps; `download` brings
//! it back for frames, series and checkpoints.
//!
//! The particles keep the order they were uploaded in (the CPU reorders
//! its own by cell every few steps for memory locality; the device's
//! gather reads neighbours through the sorted index instead).

use super::codes::{catch_code, fit_code, law_code};
use super::entrainment::DeviceEntrainment;
use super::hazard::DeviceHazard;
use super::rates::{DeviceRates, DeviceSoil, DeviceState};
use super::{Gpu, Passes, pass, source};
use crate::layout::shader_struct;
use talus_sim::hazard::HazardMaps;
use talus_sim::integrator::{self, Diverged, Integrator, Parameters, Prediction, Resume};
use talus_sim::simulation::Simulation;
use talus_solver::material::DruckerPrager;
use talus_solver::physics::Carried;
use talus_solver::space::{Real, Vector};

shader_struct! {
    /// The step's constants as the shader reads them (`Step` of
    /// `shaders/step.wgsl`).
    pub(crate) struct Constants as Step {
        n: u32,
        law: u32,
        contacts: u32,
        relax_isolated: u32,
        tank: u32,
        catches: [u32; 3],
        mu_i: u32,
        periodic: u32,
        terrain_contact: u32,
        pad: u32,
        dt: f64,
        keep_half: f64,
        keep_full: f64,
        predict: f64,
        time: f64,
        limit: f64,
        next_stage: f64,
        stage_time: f64,
        h: f64,
        min_density_ratio: f64,
        law_params: [f64; 4],
        pore_pressure_ratio: f64,
        stage_pore_pressure_ratio: f64,
        interior: [f64; 3],
        dx: f64,
        cfl: f64,
        force_factor: f64,
        viscous_dt: f64,
        nu_constant: f64,
        period: f64,
        lo: [f64; 3],
        hi: [f64; 3],
    }
}

/// The steps between the device's covers of the terrain (`BAND`), so that
/// no particle moves `band` in between: a step moves one at most
/// `|v| dt + |a| dt^2 / 2 <= (cfl + cf^2 / 2) h` by the time step's speed and
/// force limits (`Integrator::stable_dt`), taken twice for the half step's
/// acceleration and the terrain contact's put-back.
fn cover_every<const D: usize>(params: &Parameters<D>, h: Real, band: Real) -> u64 {
    let step = 2.0 * (params.cfl + 0.5 * params.force_factor.powi(2)) * h;
    ((band / step).floor() as u64).max(1)
}

/// Values per material in the shader's table (`MATERIAL`).
const MATERIAL: usize = 24;

/// The materials as the shader reads them: density, bulk and shear moduli,
/// alpha_phi, alpha_psi, k_c, sound speed, then a velocity-weakening
/// friction's law (a flag, `law_code`, the pore pressure ratio), the cone's
/// fit (`fit_code`), cohesion and sin(psi) (`DruckerPrager::at_speed`).
fn material_table(materials: &[DruckerPrager]) -> Vec<f64> {
    materials
        .iter()
        .flat_map(|m| {
            let mut row = [0.0; MATERIAL];
            row[..7].copy_from_slice(&[
                m.density,
                m.bulk,
                m.shear,
                m.alpha_phi,
                m.alpha_psi,
                m.k_c,
                m.sound_speed,
            ]);
            if let Some((law, fit, cohesion, psi)) = m.friction_law {
                let (code, params) = law_code(Some(law));
                row[7] = 1.0;
                row[8] = code as f64;
                row[9..13].copy_from_slice(&params);
                row[13] = law.pore_pressure_ratio();
                row[14] = fit_code(fit);
                row[15] = cohesion;
                row[16] = psi.to_radians().sin();
            }
            row
        })
        .collect()
}

/// The error of a case whose box needs more cells (`what`) than the
/// device's cell list holds.
pub fn too_big(what: &str) -> String {
    format!("the device cannot hold the case's cell list: {what}; run it with --device cpu")
}

/// The owner of the device's step: its passes, the pair sums, the two
/// states (A, the step's start; B, the half step and then the next step)
/// and the reductions' buffers.
pub struct DeviceIntegrator<const D: usize> {
    params: Parameters<D>,
    rates: DeviceRates<D>,
    passes: Passes,
    constants: Constants,
    constants_buffer: wgpu::Buffer,
    materials: wgpu::Buffer,
    /// The ground (`terrain::table`).
    terrain: wgpu::Buffer,
    soil: DeviceSoil,
    a: DeviceState,
    b: DeviceState,
    dt: [wgpu::Buffer; 2],
    bad: wgpu::Buffer,
    result: wgpu::Buffer,
    n: usize,
    friction_walls: bool,
    /// Whether the normal loads have been started (the first step's push).
    loads_started: bool,
    /// The times of the last evaluation and the one before
    /// (`integrator::Predictor`), while their rates hold for the soil as
    /// it is.
    evaluated: (Option<Real>, Option<Real>),
    stages_applied: usize,
    /// A field case's hazard maps, where the device takes them.
    hazard: Option<DeviceHazard>,
    /// A thin erodible layer's columns (`erodible.growth_rate`), and
    /// whether its blocks may owe particles for the next step to make.
    entrainment: Option<DeviceEntrainment>,
    owes: bool,
    /// A field case: steps between covers of the terrain (`cover`), and
    /// steps since the last.
    cover_every: u64,
    since_cover: u64,
}

/// How far ahead of the soil the device holds the terrain, in supports:
/// the terrain is covered again from the soil's positions every few steps
/// (`cover_every`), not at each step, so that the positions come back to
/// the host rarely.
const BAND: Real = 2.0;

/// The entry points of `shaders/step.wgsl`, in the order of `Pass`.
const PASSES: [&str; 10] = [
    "time_step",
    "reduce_time_step",
    "final_time_step",
    "start_loads",
    "half_step",
    "full_step",
    "terrain_contact",
    "tank_contact",
    "check",
    "finish",
];

#[derive(Clone, Copy, PartialEq)]
enum Pass {
    TimeStep,
    ReduceTimeStep,
    FinalTimeStep,
    StartLoads,
    HalfStep,
    FullStep,
    TerrainContact,
    TankContact,
    Check,
    Finish,
}

impl<const D: usize> DeviceIntegrator<D> {
    /// The device's integrator of `sim`, its soil uploaded; an error where
    /// the device cannot hold the case's cell list (`too_big`) or one of
    /// its buffers (`Gpu::fault`).
    pub fn new(gpu: &Gpu, sim: &mut Simulation<D>) -> Result<Self, String> {
        let params = Parameters::<D>::of(sim.case());
        let reach = (1.0 + BAND) * sim.kernel.support();
        if let Some(site) = &mut sim.site {
            site.cover(&sim.soil.state.x, reach, &mut sim.walls);
        }
        let sim = &*sim;
        let model = Integrator::model(&params, sim);
        let friction_walls = sim.friction_walls();
        let n = sim.soil.len();
        let rates = DeviceRates::new(
            gpu,
            &model,
            (sim.lo, sim.hi),
            &sim.walls,
            (n, friction_walls, params.period),
        )
        .map_err(|what| too_big(&what))?;
        let h = sim.kernel.h();
        let nu = sim
            .materials
            .iter()
            .map(|m| m.kinematic_viscosity)
            .fold(0.0, Real::max);
        let mut constants = Constants {
            n: n as u32,
            contacts: friction_walls as u32,
            relax_isolated: params.relax_isolated as u32,
            h,
            min_density_ratio: params.min_density_ratio,
            terrain_contact: sim.site.is_some() as u32,
            dx: params.dx,
            cfl: params.cfl,
            force_factor: params.force_factor,
            viscous_dt: 0.125 * h * h / nu,
            nu_constant: nu,
            mu_i: rates.mu_i as u32,
            periodic: params.period.is_some() as u32,
            period: params.period.unwrap_or(0.0),
            stage_time: talus_solver::boundary::friction::stage_time(params.load_time),
            ..Default::default()
        };
        if let Some(tank) = &params.tank {
            constants.tank = 1;
            for a in 0..D {
                constants.catches[a] = catch_code(tank.walls[a]);
                constants.interior[a] = tank.interior[a];
            }
        }
        for a in 0..D {
            constants.lo[a] = sim.lo[a];
            constants.hi[a] = sim.hi[a];
        }
        let src = source::<D>(pass::STEP);
        let terrain =
            super::terrain::table(sim.site.as_ref(), params.bed_share.as_ref(), params.dx);
        let groups = (n as u32).div_ceil(super::WORKGROUP) as usize;
        let integrator = Self {
            rates,
            passes: gpu.passes(&src, &PASSES, 24),
            constants,
            constants_buffer: gpu.buffer("step", &[constants]),
            materials: gpu.buffer("materials", &material_table(&sim.materials)),
            terrain: gpu.buffer("terrain", &terrain),
            soil: DeviceSoil::upload(gpu, &sim.soil),
            a: DeviceState::upload(gpu, &sim.soil.state),
            b: DeviceState::upload(gpu, &sim.soil.state),
            dt: [
                gpu.empty::<f64>("dt", n),
                gpu.empty::<f64>("dt min", groups + 1),
            ],
            bad: gpu.empty::<u32>("bad", 1),
            result: gpu.empty::<f64>("result", 3),
            n,
            loads_started: !friction_walls || sim.soil.load.len() == n,
            evaluated: (None, None),
            friction_walls,
            stages_applied: sim.stages.applied(),
            cover_every: cover_every(&params, h, BAND * sim.kernel.support()),
            params,
            hazard: None,
            entrainment: sim
                .entrainment
                .as_ref()
                .map(|layer| DeviceEntrainment::new(gpu, sim, layer)),
            owes: sim.entrainment.is_some(),
            since_cover: 0,
        };
        gpu.fault()?;
        Ok(integrator)
    }

    /// The bind group of the step's passes over the current states.
    fn group(&self, gpu: &Gpu) -> wgpu::BindGroup {
        let (a, b) = (&self.a, &self.b);
        gpu.bind(
            &self.passes.group,
            &[
                &self.constants_buffer,
                &self.materials,
                &self.soil.material,
                &self.rates.rate,
                &self.rates.contact,
                &a.x,
                &a.v,
                &a.rho,
                &a.sigma,
                &a.adps,
                &a.load,
                &b.x,
                &b.v,
                &b.rho,
                &b.sigma,
                &b.adps,
                &b.load,
                &self.dt[0],
                &self.dt[1],
                &self.bad,
                &self.result,
                &self.rates.viscous,
                &self.terrain,
                &self.rates.older,
            ],
        )
    }

    /// Records `passes` into `encoder`.
    fn record(&self, gpu: &Gpu, encoder: &mut wgpu::CommandEncoder, passes: &[Pass]) {
        let group = self.group(gpu);
        for &pass in passes {
            let items = match pass {
                Pass::FinalTimeStep | Pass::Finish => 1,
                _ => self.n as u32,
            };
            Gpu::dispatch(
                encoder,
                &self.passes.pipelines[pass as usize],
                &group,
                items,
            );
        }
    }

    /// The basal law now: the case's with the stages' pore pressure ratio.
    fn set_law(&mut self, sim: &Simulation<D>) {
        let r_u = sim.stages.pore_pressure_ratio();
        let law = self
            .params
            .friction
            .map(|law| r_u.map_or(law, |r| law.with_pore_pressure_ratio(r)));
        (self.constants.law, self.constants.law_params) = law_code(law);
        self.constants.pore_pressure_ratio = law.map_or(0.0, |l| l.pore_pressure_ratio());
        self.constants.stage_pore_pressure_ratio = r_u.unwrap_or(-1.0);
    }

    /// Advances one time step ending at `limit` or before, as
    /// `Integrator::step_until` does, in one submission to the device;
    /// three numbers come back (the time step, where the clock landed, the
    /// check). The simulation's clock advances, its soil stays on the
    /// device (`download`). On divergence the device's state is left at
    /// the last good step and the diagnosis returned.
    pub fn step_until(
        &mut self,
        gpu: &Gpu,
        sim: &mut Simulation<D>,
        limit: Real,
    ) -> Result<(), Diverged> {
        gpu.fault().map_err(Diverged)?;
        sim.apply_stages();
        self.make_entrained(gpu, sim)?;
        if sim.stages.applied() != self.stages_applied {
            self.stages_applied = sim.stages.applied();
            gpu.write(&self.materials, &material_table(&sim.materials));
            self.rates
                .set_materials(gpu, &Integrator::model(&self.params, sim));
            self.evaluated = (None, None);
        }
        self.set_law(sim);
        let start = sim.time;
        let fresh = self.evaluated.0.is_none();
        if fresh {
            self.evaluated = (Some(start), None);
        }
        self.constants.predict = match self.evaluated {
            (Some(newer), Some(older)) if newer < start => (start - newer) / (newer - older),
            _ => 0.0,
        };
        self.constants.time = sim.time;
        self.constants.limit = limit;
        self.constants.next_stage = sim.stages.next_time().unwrap_or(Real::INFINITY);
        gpu.write(&self.constants_buffer, &[self.constants]);
        let mut encoder = gpu.encoder();
        if fresh {
            self.rates.record(gpu, &mut encoder, &self.soil, &self.a);
        }
        if !self.loads_started {
            self.record(gpu, &mut encoder, &[Pass::StartLoads]);
            self.loads_started = true;
        }
        use Pass::*;
        self.record(
            gpu,
            &mut encoder,
            &[TimeStep, ReduceTimeStep, FinalTimeStep, HalfStep],
        );
        self.rates.keep_older(&mut encoder);
        self.rates.record(gpu, &mut encoder, &self.soil, &self.b);
        self.record(
            gpu,
            &mut encoder,
            &[FullStep, TerrainContact, TankContact, Check, Finish],
        );
        if let Some(hazard) = &mut self.hazard {
            let cells = &self.rates.cells;
            hazard.record(
                gpu,
                &mut encoder,
                sim.time,
                (&self.soil, &self.b.x, &self.b.v),
                (&cells.grid_buffer, &cells.start, &cells.sorted),
                &self.result,
            );
        }
        if let Some(layer) = &self.entrainment {
            let cells = &self.rates.cells;
            layer.record::<D>(
                gpu,
                &mut encoder,
                (&self.soil, &self.b.x, &self.b.v),
                (&cells.grid_buffer, &cells.start, &cells.sorted),
                &self.result,
            );
        }
        gpu.submit(encoder);
        let [dt, lands_on, bad] = gpu.read::<f64>(&self.result, 3)[..] else {
            unreachable!("three numbers")
        };
        gpu.fault().map_err(Diverged)?;
        if !dt.is_finite() {
            return Err(Diverged(format!("time step is {dt} at t = {}", sim.time)));
        }
        let left = bad != u32::MAX as f64 && self.leave_terrain_or_stop(gpu, sim)?;
        if !left {
            // (Where particles left, the buffers were made anew for the rest.)
            self.evaluated = (Some(start + 0.5 * dt), self.evaluated.0);
        }
        std::mem::swap(&mut self.a, &mut self.b);
        sim.time = if lands_on >= 0.0 {
            lands_on
        } else {
            sim.time + dt
        };
        sim.steps += 1;
        sim.dt = dt;
        if let (true, Some(hazard)) = (left, &mut self.hazard) {
            // The device's pass skipped the step; the host has its soil.
            hazard.host_update(gpu, sim);
        }
        self.cover(gpu, sim).map_err(Diverged)?;
        if let Some(layer) = &self.entrainment {
            if left {
                // So did the layer's: the host erodes, the device takes it.
                integrator::erode(sim, dt);
                let host = sim.entrainment.as_ref().expect("a layer on both");
                layer.upload(gpu, host);
                self.owes = true;
            } else {
                self.owes = layer.owes(gpu);
            }
        }
        Ok(())
    }

    /// A field case, every `cover_every` steps: the terrain held within
    /// `BAND` supports beyond the support of the soil's positions
    /// (`scene::Site::cover`), uploaded where it has changed.
    fn cover(&mut self, gpu: &Gpu, sim: &mut Simulation<D>) -> Result<(), String> {
        self.since_cover += 1;
        let Some(site) = &mut sim.site else {
            return Ok(());
        };
        if self.since_cover < self.cover_every {
            return Ok(());
        }
        self.since_cover = 0;
        let x: Vec<Vector<D>> = gpu
            .read::<f64>(&self.a.x, self.n * D)
            .chunks_exact(D)
            .map(Vector::<D>::from_column_slice)
            .collect();
        let reach = (1.0 + BAND) * sim.kernel.support();
        if site.cover(&x, reach, &mut sim.walls) {
            self.rates.set_walls(gpu, &sim.walls)?;
        }
        Ok(())
    }

    /// A thin layer's particles owed, made at the step's start by the host
    /// as on the CPU (`Simulation::make_entrained`), the device's buffers
    /// then made anew for the soil.
    fn make_entrained(&mut self, gpu: &Gpu, sim: &mut Simulation<D>) -> Result<(), Diverged> {
        if !std::mem::take(&mut self.owes) {
            return Ok(());
        }
        self.download(gpu, sim);
        if sim.make_entrained() > 0 {
            let hazard = self.hazard.take();
            *self = Self::new(gpu, sim).map_err(Diverged)?;
            self.owes = false;
            self.hazard = hazard;
            if let Some(hazard) = &mut self.hazard {
                hazard.rest_positions(gpu, sim);
            }
        }
        Ok(())
    }

    /// The check has found a particle outside the box: in a field case,
    /// those that have left the terrain are removed as on the CPU
    /// (`integrator::drop_off_terrain`, rare: a few times a run) and the
    /// device's buffers made anew for the soil left; then the rest is
    /// checked. On divergence the soil is left at the step's start.
    /// Whether particles were removed (the soil is then `sim`'s).
    fn leave_terrain_or_stop(
        &mut self,
        gpu: &Gpu,
        sim: &mut Simulation<D>,
    ) -> Result<bool, Diverged> {
        let load = self.friction_walls && self.loads_started;
        let mut next = self.b.download::<D>(gpu, self.n, load);
        if sim.site.is_some() {
            sim.soil.state = self.a.download::<D>(gpu, self.n, load);
            if let (Some(device), Some(host)) = (&self.entrainment, &mut sim.entrainment) {
                // The layer as the step found it (its passes skipped it).
                device.download(gpu, host);
            }
            if integrator::drop_off_terrain(&mut next, sim).is_some() {
                let checked = integrator::check(&next, sim);
                if checked.is_ok() {
                    sim.soil.state = next;
                }
                let hazard = self.hazard.take();
                *self = Self::new(gpu, sim).map_err(Diverged)?;
                self.hazard = hazard;
                return checked.map(|()| true);
            }
        }
        integrator::check(&next, sim).map(|()| false)
    }

    /// Takes a field case's hazard maps on the device from now on, started
    /// from `maps` (the host's so far); none in a tank.
    pub fn take_hazard(&mut self, gpu: &Gpu, sim: &Simulation<D>, maps: &HazardMaps) {
        if let Some(site) = &sim.site {
            self.hazard = Some(DeviceHazard::new(gpu, sim, &site.map, maps));
        }
    }

    /// Whether the device takes the hazard maps (`take_hazard`).
    pub fn takes_hazard(&self) -> bool {
        self.hazard.is_some()
    }

    /// The device's hazard maps, read back into `maps` (where it takes them).
    pub fn download_hazard(&self, gpu: &Gpu, maps: &mut HazardMaps) {
        if let Some(hazard) = &self.hazard {
            hazard.download(gpu, maps);
        }
    }

    /// What a checkpoint of `sim` keeps of the device's step
    /// (`Integrator::resume_state`): the rates the next half step is
    /// predicted from, read back; no neighbour lists (it keeps none).
    pub fn resume_state(&self, gpu: &Gpu, sim: &Simulation<D>) -> Resume<D> {
        Resume {
            neighbours: None,
            reordered: sim.steps,
            prediction: self.prediction(gpu),
        }
    }

    /// Takes up the rates a checkpoint kept (`resume_state`), where they
    /// are the soil's.
    pub fn resume(&mut self, gpu: &Gpu, state: &Resume<D>) {
        let Some(p) = &state.prediction else { return };
        let (carried, newer) = &p.newer;
        if carried.rates.len() == self.n {
            let older = p.older.as_ref().map(|(rates, _)| rates.as_slice());
            self.rates.write(gpu, carried, older);
            self.evaluated = (Some(*newer), p.older.as_ref().map(|(_, at)| *at));
        }
    }

    /// The rates the next half step is predicted from (`Prediction`);
    /// none where the next step evaluates them at its start.
    fn prediction(&self, gpu: &Gpu) -> Option<Prediction<D>> {
        let (Some(newer), older) = self.evaluated else {
            return None;
        };
        let (rates, contacts) = self.rates.read(gpu);
        let max_kinematic_viscosity = self.rates.max_viscosity(gpu);
        Some(Prediction {
            newer: (
                Carried {
                    rates,
                    contacts,
                    max_kinematic_viscosity,
                },
                newer,
            ),
            older: older.map(|at| (self.rates.read_older(gpu), at)),
        })
    }

    /// Brings the device's soil back into `sim` (the state of its clock),
    /// with a thin layer's columns.
    pub fn download(&self, gpu: &Gpu, sim: &mut Simulation<D>) {
        let load = self.friction_walls && self.loads_started;
        sim.soil.state = self.a.download(gpu, self.n, load);
        if let (Some(device), Some(host)) = (&self.entrainment, &mut sim.entrainment) {
            device.download(gpu, host);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use talus_sim::case::Case;
    use talus_sim::scene::Scene;

    /// A kernel code the shaders do not know (a kernel added on the host
    /// without its formula on the device): NaN, and the step stops with a
    /// divergence the host reports, never a silent wrong kernel.
    #[test]
    fn an_unknown_kernel_code_stops_the_step() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/bui2008.toml");
        let case = Case::load(std::path::Path::new(path), &["resolution.dx=0.01".into()]).unwrap();
        let mut sim = Simulation::<2>::new(case.clone(), Scene::build(&case).unwrap());
        let gpu = Gpu::open().unwrap_or_else(|e| panic!("{e}"));
        let mut device = DeviceIntegrator::new(&gpu, &mut sim).unwrap();
        device.step_until(&gpu, &mut sim, 1.0).unwrap();
        // The kernel's code is the first field of the pair terms' constants.
        gpu.write(&device.rates.constants, &[99u32]);
        let stopped = device.step_until(&gpu, &mut sim, 1.0);
        assert!(stopped.is_err(), "a step with an unknown kernel went on");
        assert_eq!(sim.steps, 1, "the clock moved past the stopped step");
    }
}
