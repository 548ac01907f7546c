//! What takes the steps, on either device and in either dimension: the one
//! stepping interface of `run`, `bench`, `validate` (through `run`),
//! `sweep` (whose members are runs) and the Python package. `Stepper` takes
//! a simulation's steps on the CPU's threads (`talus_sim::integrator`) or
//! on a GPU (`talus_gpu`); `Session` holds a simulation with its stepper in
//! the case's dimension, for callers that do not know it at compile time
//! (the dimension switched in one place, `space::dispatch`).

use crate::checkpoint::{self, Checkpoint};
use crate::report::Report;
use std::path::Path;
use talus_gpu::Gpu;
use talus_gpu::step::DeviceIntegrator;
use talus_sim::case::Case;
use talus_sim::integrator::{self, Diverged, Integrator};
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::space::{InDimension, Real, dispatch};

/// Where a run takes its steps (`--device`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Device {
    /// The CPU's threads.
    #[default]
    Cpu,
    /// The GPU, through Vulkan (`gpu`): the whole step on the card, the
    /// soil back on the host only for frames, series and checkpoints.
    Gpu,
}

/// What takes the steps of a simulation: the CPU's integrator, or the
/// device's with the device it runs on. Every caller steps through it, on
/// either device alike.
pub enum Stepper<const D: usize> {
    Cpu(Box<Integrator<D>>),
    Gpu(Box<(Gpu, DeviceIntegrator<D>)>),
}

impl<const D: usize> Stepper<D> {
    /// The stepper of `sim` on `device`; an error (before anything is
    /// written) where there is no adapter or the device lacks what the
    /// case needs.
    pub fn new(sim: &mut Simulation<D>, device: Device) -> anyhow::Result<Self> {
        Ok(match device {
            Device::Cpu => Stepper::Cpu(Box::new(Integrator::new(sim))),
            Device::Gpu => {
                let gpu = Gpu::open()?;
                let integrator = DeviceIntegrator::new(&gpu, sim).map_err(anyhow::Error::msg)?;
                Stepper::Gpu(Box::new((gpu, integrator)))
            }
        })
    }

    /// One time step ending at `limit` or before (`Integrator::step_until`,
    /// `DeviceIntegrator::step_until`); on divergence the diagnosis.
    pub fn step_until(&mut self, sim: &mut Simulation<D>, limit: Real) -> Result<(), Diverged> {
        match self {
            Stepper::Cpu(integrator) => integrator.step_until(sim, limit),
            Stepper::Gpu(device) => {
                let (gpu, integrator) = &mut **device;
                integrator.step_until(gpu, sim, limit)
            }
        }
    }

    /// Brings the soil into `sim` where the steps keep it elsewhere (the
    /// device's memory), before anything reads it.
    pub fn download(&self, sim: &mut Simulation<D>) {
        if let Stepper::Gpu(device) = self {
            device.1.download(&device.0, sim);
        }
    }

    /// After `sim`'s soil was changed on the host (velocities, stresses), the
    /// stepper takes it up: the device's buffers made anew from `sim`, the
    /// CPU's rates carried from the last step dropped (it reads `sim`
    /// itself).
    pub fn upload(&mut self, sim: &mut Simulation<D>) -> anyhow::Result<()> {
        match self {
            Stepper::Cpu(integrator) => integrator.soil_changed(),
            Stepper::Gpu(device) => {
                let (gpu, integrator) = &mut **device;
                anyhow::ensure!(
                    !integrator.takes_hazard(),
                    "a field case's hazard maps are taken on the device: its soil cannot be changed"
                );
                *integrator = DeviceIntegrator::new(gpu, sim).map_err(anyhow::Error::msg)?;
            }
        }
        Ok(())
    }

    /// Brings the soil into `sim` and the hazard maps into `report` where
    /// the steps keep them elsewhere (the device's memory), before
    /// anything reads them.
    pub fn sync(&self, sim: &mut Simulation<D>, report: &mut Report) {
        self.download(sim);
        if let (Stepper::Gpu(device), Some(maps)) = (self, report.hazard_mut()) {
            device.1.download_hazard(&device.0, maps);
        }
    }

    /// On the device, a field case's hazard maps are taken there from now
    /// on, started from `report`'s.
    pub fn take_hazard(&mut self, sim: &Simulation<D>, report: &Report) {
        if let (Stepper::Gpu(device), Some(maps)) = (&mut *self, report.hazard()) {
            let (gpu, integrator) = &mut **device;
            integrator.take_hazard(gpu, sim, maps);
        }
    }

    /// Whether the report's hazard maps are taken by the steps (on the
    /// device), not by `Report::update`.
    pub fn takes_hazard(&self) -> bool {
        matches!(self, Stepper::Gpu(device) if device.1.takes_hazard())
    }

    /// What a checkpoint of `sim` keeps of the stepper (`resumed` takes it
    /// up): the CPU integrator's state, or the device's rates its next half
    /// step is predicted from (it keeps no lists).
    pub fn resume_state(&self, sim: &Simulation<D>) -> Option<integrator::Resume<D>> {
        match self {
            Stepper::Cpu(integrator) => Some(integrator.resume_state()),
            Stepper::Gpu(device) => Some(device.1.resume_state(&device.0, sim)),
        }
    }

    /// The simulation of checkpoint `c`, read from run folder `dir`, and
    /// its stepper on `device`, taken up where the checkpoint left off (the
    /// case checked again as a case file is).
    pub fn resumed(
        c: &Checkpoint<D>,
        dir: &Path,
        device: Device,
    ) -> anyhow::Result<(Simulation<D>, Self)> {
        let file = dir.join(checkpoint::FILE);
        c.case
            .revalidate(&format!("{} (its case)", file.display()))?;
        let mut sim = c.simulation().map_err(anyhow::Error::msg)?;
        let mut stepper = Stepper::new(&mut sim, device)?;
        match (&mut stepper, &c.integrator) {
            (Stepper::Cpu(integrator), Some(state)) => integrator.resume(&mut sim, state),
            (Stepper::Gpu(device), Some(state)) => {
                let (gpu, integrator) = &mut **device;
                integrator.resume(gpu, state);
            }
            _ => {}
        }
        Ok((sim, stepper))
    }

    /// What `summary.json` names the device by.
    pub fn name(&self) -> String {
        match self {
            Stepper::Cpu(_) => "cpu".into(),
            Stepper::Gpu(device) => format!("gpu: {}", device.0.name),
        }
    }
}

/// A simulation and its stepper, in one dimension.
pub struct Stepped<const D: usize> {
    sim: Simulation<D>,
    stepper: Stepper<D>,
    /// Whether the host's soil was changed since the stepper last took it.
    changed: bool,
    /// Whether the steps since the soil was last on the host kept it
    /// elsewhere (the device's memory).
    stale: bool,
}

impl<const D: usize> Stepped<D> {
    fn of(sim: Simulation<D>, stepper: Stepper<D>) -> Box<Self> {
        Box::new(Self {
            sim,
            stepper,
            changed: false,
            stale: false,
        })
    }

    /// The simulation as of its last step, its soil brought to the host
    /// where the steps kept it elsewhere.
    pub fn sim(&mut self) -> &Simulation<D> {
        if std::mem::take(&mut self.stale) {
            self.stepper.download(&mut self.sim);
        }
        &self.sim
    }

    /// The simulation, to change its soil's state: the stepper takes the
    /// change up before the next step.
    pub fn sim_mut(&mut self) -> &mut Simulation<D> {
        self.sim();
        self.changed = true;
        &mut self.sim
    }

    /// One step, ending at `t` or before (landing on it), or with no limit
    /// when `t` is None.
    fn advance(&mut self, t: Option<Real>) -> anyhow::Result<()> {
        if std::mem::take(&mut self.changed) {
            self.stepper.upload(&mut self.sim)?;
        }
        let stepped = self
            .stepper
            .step_until(&mut self.sim, t.unwrap_or(Real::INFINITY));
        self.stale = matches!(self.stepper, Stepper::Gpu(_));
        stepped
            .map_err(|d: Diverged| anyhow::anyhow!("diverged at t = {} s: {}", self.sim.time, d.0))
    }
}

/// A simulation with its stepper in the case's dimension, on either device.
pub enum Session {
    Two(Box<Stepped<2>>),
    Three(Box<Stepped<3>>),
}

/// What is done with a session in its own dimension `D` (`Session::with`).
pub trait InSession {
    type Output;
    fn call<const D: usize>(self, stepped: &mut Stepped<D>) -> Self::Output;
}

impl Session {
    /// The simulation of `case` at t = 0, stepped on `device`.
    pub fn new(case: Case, device: Device) -> anyhow::Result<Session> {
        struct New(Case, Device);
        impl InDimension for New {
            type Output = anyhow::Result<Session>;
            fn call<const D: usize>(self) -> Self::Output {
                let scene = Scene::build(&self.0).map_err(anyhow::Error::msg)?;
                let mut sim = Simulation::<D>::new(self.0, scene);
                let stepper = Stepper::new(&mut sim, self.1)?;
                Session::of(Stepped::of(sim, stepper))
            }
        }
        dispatch(case.dimension, New(case, device))
    }

    /// The simulation of the checkpoint in run folder `dir`, stepped on
    /// `device`.
    pub fn restore(dir: &Path, device: Device) -> anyhow::Result<Session> {
        struct Restore<'a>(Vec<u8>, &'a Path, Device);
        impl InDimension for Restore<'_> {
            type Output = anyhow::Result<Session>;
            fn call<const D: usize>(self) -> Self::Output {
                let c = Checkpoint::<D>::decode(&self.0).map_err(anyhow::Error::msg)?;
                let (sim, stepper) = Stepper::resumed(&c, self.1, self.2)?;
                Session::of(Stepped::of(sim, stepper))
            }
        }
        let (dim, payload) = checkpoint::read(dir).map_err(anyhow::Error::msg)?;
        dispatch(dim, Restore(payload, dir, device))
    }

    /// The session of a simulation in dimension `D` (2 or 3, as `dispatch`
    /// gives it): a const generic cannot pick an enum's variant by itself,
    /// so `Any` names the one the box is.
    fn of<const D: usize>(stepped: Box<Stepped<D>>) -> anyhow::Result<Session> {
        let any: Box<dyn std::any::Any> = stepped;
        match D {
            2 => Ok(Session::Two(any.downcast().expect("D is 2"))),
            _ => Ok(Session::Three(any.downcast().expect("D is 3"))),
        }
    }

    /// Does `f` with the session in its dimension.
    pub fn with<F: InSession>(&mut self, f: F) -> F::Output {
        match self {
            Session::Two(s) => f.call(s),
            Session::Three(s) => f.call(s),
        }
    }

    /// One step, ending at `t` or before, or with no limit when `t` is
    /// None (`Stepped::sim` brings the soil to the host).
    pub fn advance(&mut self, t: Option<Real>) -> anyhow::Result<()> {
        match self {
            Session::Two(s) => s.advance(t),
            Session::Three(s) => s.advance(t),
        }
    }

    pub fn dimension(&self) -> usize {
        match self {
            Session::Two(_) => 2,
            Session::Three(_) => 3,
        }
    }

    /// How many soil particles the simulation has.
    pub fn soil_particles(&self) -> usize {
        match self {
            Session::Two(s) => s.sim.soil.len(),
            Session::Three(s) => s.sim.soil.len(),
        }
    }

    /// The simulation's clock, s.
    pub fn time(&self) -> Real {
        match self {
            Session::Two(s) => s.sim.time,
            Session::Three(s) => s.sim.time,
        }
    }

    /// What `summary.json` names the device by.
    pub fn device(&self) -> String {
        match self {
            Session::Two(s) => s.stepper.name(),
            Session::Three(s) => s.stepper.name(),
        }
    }
}
