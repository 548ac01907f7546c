//! `talus._talus`: the Python extension over the talus library (pyo3). The
//! solver is the library's, called as the command line calls it; this layer
//! only moves values between Python and it: cases in, particle state out as
//! numpy arrays, runs and checkpoints by their folders. The pure-Python
//! package `talus` (python/talus/__init__.py) wraps it.
//!
//! **State arrays.** The solver keeps its particles double-buffered (a step
//! swaps the current and the next state) and reorders them by cell as they
//! move, so its storage cannot be handed to numpy as it is. Each
//! `Simulation` owns one numpy array per quantity, in the order of the
//! particles' ids, which Python reads without a copy (the same array object
//! every time); the simulation refreshes them in place at the end of every
//! `step` and `run` call (one copy per call, not per step), and takes the
//! writable ones (velocities, stress) back before the next step.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};
use talus::case::Case;
use talus::output::{stress_of6, stress6};
use talus::run::{self as runs, RunOptions};
use talus::simulation::Simulation;
use talus::space::{Real, Sym3};
use talus::stepper::{Device, InSession, Session, Stepped};

create_exception!(
    _talus,
    CaseError,
    PyValueError,
    "A bad case: the file, the key and what was expected."
);
create_exception!(
    _talus,
    Diverged,
    PyRuntimeError,
    "The simulation diverged: the diagnosis."
);

fn case_error(e: impl std::fmt::Display) -> PyErr {
    CaseError::new_err(e.to_string())
}

fn runtime(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("{e:#}"))
}

/// A validated case (`talus.Case` wraps it).
#[pyclass(name = "Case", module = "talus._talus", frozen)]
#[derive(Clone)]
struct PyCase {
    case: Case,
}

#[pymethods]
impl PyCase {
    /// Reads and validates a case file with `KEY=VALUE` overrides.
    #[staticmethod]
    #[pyo3(signature = (path, overrides = Vec::new()))]
    fn load(path: PathBuf, overrides: Vec<String>) -> PyResult<Self> {
        Ok(Self {
            case: Case::load(&path, &overrides).map_err(case_error)?,
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.case.name.clone()
    }

    #[getter]
    fn dimension(&self) -> usize {
        self.case.dimension
    }

    /// The case with every default resolved, as JSON (summary.json's `settings`).
    fn settings_json(&self) -> String {
        serde_json::to_string(&self.case).expect("a case serialises")
    }

    /// The case as a case file.
    fn to_toml(&self) -> PyResult<String> {
        self.case.to_toml().map_err(runtime)
    }

    /// `talus check`: builds the particles and times three steps.
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let case = self.case.clone();
        let plan = py
            .detach(move || talus::plan::Plan::of(&case))
            .map_err(case_error)?;
        let d = PyDict::new(py);
        d.set_item("soil_particles", plan.soil)?;
        d.set_item("boundary_particles", plan.boundary)?;
        d.set_item("mean_neighbours", plan.mean_neighbours)?;
        d.set_item("smoothing_length_m", plan.h)?;
        d.set_item("time_step_s", plan.dt)?;
        d.set_item("steps", plan.steps)?;
        d.set_item("estimated_wall_s", plan.estimated_wall_s)?;
        d.set_item("estimated_memory_bytes", plan.estimated_memory_bytes)?;
        d.set_item("threads", plan.threads)?;
        if let Some((by_thickness, in_particles)) = plan.release_volume {
            d.set_item("release_volume_by_thickness", by_thickness)?;
            d.set_item("release_volume_in_particles", in_particles)?;
        }
        if let Some(v) = plan.erodible_volume {
            d.set_item("erodible_volume_in_particles", v)?;
        }
        if let Some((median, thin)) = plan.erodible_spacings {
            d.set_item("erodible_layer_spacings", median)?;
            if let Some(thin) = thin {
                d.set_item("erodible_share_too_thin", thin)?;
            }
        }
        if let Some(v) = plan.thin_layer_volume {
            d.set_item("erodible_volume_by_growth_rate", v)?;
        }
        Ok(d)
    }

    /// A simulation at t = 0, stepped on `device` ("cpu" or "gpu").
    #[pyo3(signature = (device = "cpu"))]
    fn simulation(&self, py: Python<'_>, device: &str) -> PyResult<PySimulation> {
        let (case, device) = (self.case.clone(), device_of(device)?);
        let inner = py
            .detach(move || Session::new(case, device))
            .map_err(|e| case_error(format!("{e:#}")))?;
        PySimulation::wrap(py, inner)
    }
}

/// The state's copy into and out of the numpy arrays, in the session's
/// dimension (`talus::stepper::Session::with`).
struct WriteOut<'a, 'b>(&'a mut Buffers<'b>);

impl InSession for WriteOut<'_, '_> {
    type Output = ();
    fn call<const D: usize>(self, stepped: &mut Stepped<D>) {
        let m = self.0;
        let s = &stepped.sim().soil;
        for (k, &i) in s.by_id().iter().enumerate() {
            let i = i as usize;
            for a in 0..D {
                m.positions[k * D + a] = s.x[i][a];
                m.velocities[k * D + a] = s.v[i][a];
            }
            m.density[k] = s.rho[i];
            m.pressure[k] = -s.sigma[i].trace() / 3.0;
            m.stress[6 * k..6 * k + 6].copy_from_slice(&stress6::<D>(&s.sigma[i].tensor()));
            m.plastic_strain[k] = s.adps[i];
            m.material[k] = s.material[i];
            m.ids[k] = s.id[i];
        }
    }
}

/// The writable arrays (velocities, stresses) taken into the state.
struct ReadIn<'a>(&'a [Real], &'a [Real]);

impl InSession for ReadIn<'_> {
    type Output = ();
    fn call<const D: usize>(self, stepped: &mut Stepped<D>) {
        let (velocities, stress) = (self.0, self.1);
        let soil = &stepped.sim().soil;
        let order = soil.by_id();
        // Only a change is taken in (on the device, a change makes its
        // buffers anew).
        let same = order.iter().enumerate().all(|(k, &i)| {
            let i = i as usize;
            (0..D).all(|a| soil.v[i][a] == velocities[k * D + a])
                && stress6::<D>(&soil.sigma[i].tensor())[..] == stress[6 * k..6 * k + 6]
        });
        if same {
            return;
        }
        let s = &mut stepped.sim_mut().soil;
        for (k, &i) in order.iter().enumerate() {
            let i = i as usize;
            for a in 0..D {
                s.v[i][a] = velocities[k * D + a];
            }
            let c: [Real; 6] = stress[6 * k..6 * k + 6].try_into().expect("six components");
            s.sigma[i] = Sym3::from(&stress_of6::<D>(&c));
        }
    }
}

/// A value of the simulation in its dimension, by a function of it.
struct Read<F>(F);

impl<T, F: FnOnce(&dyn Facts) -> T> InSession for Read<F> {
    type Output = T;
    fn call<const D: usize>(self, stepped: &mut Stepped<D>) -> T {
        (self.0)(stepped.sim())
    }
}

/// What Python reads of a simulation whatever its dimension.
trait Facts {
    fn steps(&self) -> u64;
    fn dt(&self) -> Real;
    fn case(&self) -> &Case;
    fn kinetic_energy(&self) -> Real;
    fn boundary_flat(&self) -> Vec<Real>;
}

impl<const D: usize> Facts for Simulation<D> {
    fn steps(&self) -> u64 {
        self.steps
    }
    fn dt(&self) -> Real {
        self.dt
    }
    fn case(&self) -> &Case {
        Simulation::case(self)
    }
    fn kinetic_energy(&self) -> Real {
        Simulation::kinetic_energy(self)
    }
    fn boundary_flat(&self) -> Vec<Real> {
        self.boundary()
            .flat_map(|p| p.iter().copied().collect::<Vec<_>>())
            .collect()
    }
}

/// The plain buffers the numpy arrays hold, borrowed for one copy.
struct Buffers<'a> {
    positions: &'a mut [Real],
    velocities: &'a mut [Real],
    density: &'a mut [Real],
    pressure: &'a mut [Real],
    stress: &'a mut [Real],
    plastic_strain: &'a mut [Real],
    material: &'a mut [u16],
    ids: &'a mut [u32],
}

/// The numpy arrays of a simulation's state (see the module's doc).
struct Mirror {
    positions: Py<PyArray2<Real>>,
    velocities: Py<PyArray2<Real>>,
    density: Py<PyArray1<Real>>,
    pressure: Py<PyArray1<Real>>,
    stress: Py<PyArray2<Real>>,
    plastic_strain: Py<PyArray1<Real>>,
    material: Py<PyArray1<u16>>,
    ids: Py<PyArray1<u32>>,
}

impl Mirror {
    /// New arrays for `n` particles in `d` dimensions; the read-only ones
    /// flagged so (numpy refuses writes to them).
    fn new(py: Python<'_>, n: usize, d: usize) -> PyResult<Mirror> {
        let read_only = |a: &Bound<'_, PyAny>| a.getattr("flags")?.setattr("writeable", false);
        let m = Mirror {
            positions: PyArray2::zeros(py, [n, d], false).unbind(),
            velocities: PyArray2::zeros(py, [n, d], false).unbind(),
            density: PyArray1::zeros(py, n, false).unbind(),
            pressure: PyArray1::zeros(py, n, false).unbind(),
            stress: PyArray2::zeros(py, [n, 6], false).unbind(),
            plastic_strain: PyArray1::zeros(py, n, false).unbind(),
            material: PyArray1::zeros(py, n, false).unbind(),
            ids: PyArray1::zeros(py, n, false).unbind(),
        };
        for a in [
            m.positions.bind(py).as_any(),
            m.density.bind(py).as_any(),
            m.pressure.bind(py).as_any(),
            m.plastic_strain.bind(py).as_any(),
            m.material.bind(py).as_any(),
            m.ids.bind(py).as_any(),
        ] {
            read_only(a)?;
        }
        Ok(m)
    }

    /// Fills the arrays from the state.
    fn refresh(&self, py: Python<'_>, session: &mut Session) -> PyResult<()> {
        // Safety: the arrays are this simulation's own, contiguous, and no
        // Rust reference to them outlives this call; the GIL is held, so no
        // Python code reads them while they are written.
        unsafe {
            let mut b = Buffers {
                positions: self.positions.bind(py).as_slice_mut()?,
                velocities: self.velocities.bind(py).as_slice_mut()?,
                density: self.density.bind(py).as_slice_mut()?,
                pressure: self.pressure.bind(py).as_slice_mut()?,
                stress: self.stress.bind(py).as_slice_mut()?,
                plastic_strain: self.plastic_strain.bind(py).as_slice_mut()?,
                material: self.material.bind(py).as_slice_mut()?,
                ids: self.ids.bind(py).as_slice_mut()?,
            };
            session.with(WriteOut(&mut b));
        }
        Ok(())
    }
}

/// A simulation driven from Python (`Case.simulation()`, `talus.resume`).
#[pyclass(name = "Simulation", module = "talus._talus")]
struct PySimulation {
    inner: Session,
    mirror: Mirror,
}

impl PySimulation {
    fn wrap(py: Python<'_>, mut inner: Session) -> PyResult<PySimulation> {
        let mirror = Mirror::new(py, inner.soil_particles(), inner.dimension())?;
        mirror.refresh(py, &mut inner)?;
        Ok(PySimulation { inner, mirror })
    }

    /// A value read of the simulation, whatever its dimension.
    fn read<T>(&mut self, f: impl FnOnce(&dyn Facts) -> T) -> T {
        self.inner.with(Read(f))
    }

    /// Takes the writable arrays into the state.
    fn take_writable(&mut self, py: Python<'_>) -> PyResult<()> {
        let v = self.mirror.velocities.bind(py).readonly();
        let s = self.mirror.stress.bind(py).readonly();
        let (v, s) = (v.as_slice()?, s.as_slice()?);
        self.inner.with(ReadIn(v, s));
        Ok(())
    }

    /// After stepping: new arrays if particles left the terrain, then the values.
    fn give_back(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.mirror.ids.bind(py).len() != self.inner.soil_particles() {
            self.mirror = Mirror::new(py, self.inner.soil_particles(), self.inner.dimension())?;
        }
        self.mirror.refresh(py, &mut self.inner)
    }

    /// Advances by `steps` steps, or until `until`, with the GIL released;
    /// checks for Ctrl-C after every step; `progress` writes a line to
    /// Python's stderr twice a second.
    fn drive(
        &mut self,
        py: Python<'_>,
        steps: Option<u64>,
        until: Option<Real>,
        progress: bool,
    ) -> PyResult<()> {
        self.take_writable(py)?;
        let inner = &mut self.inner;
        let outcome = py.detach(|| -> PyResult<()> {
            let start = Instant::now();
            let (t0, mut shown) = (inner.time(), Instant::now());
            let mut done = 0u64;
            loop {
                let t = inner.time();
                let finished = match (steps, until) {
                    (Some(n), _) => done >= n,
                    (None, Some(u)) => t >= u * (1.0 - 1e-12),
                    (None, None) => true,
                };
                if finished {
                    return Ok(());
                }
                inner
                    .advance(until)
                    .map_err(|e| Diverged::new_err(e.to_string()))?;
                done += 1;
                Python::attach(|py| py.check_signals())?;
                if progress && shown.elapsed() > Duration::from_millis(500) {
                    shown = Instant::now();
                    let t = inner.time();
                    let line = match until {
                        Some(u) => {
                            let rate = (t - t0) / start.elapsed().as_secs_f64();
                            format!(
                                "\rt = {t:.4} of {u} s ({:.0} %), {done} steps, ETA {:.0} s   ",
                                100.0 * t / u,
                                (u - t) / rate.max(1e-30)
                            )
                        }
                        None => {
                            format!("\rt = {t:.4} s, {done} of {} steps   ", steps.unwrap_or(0))
                        }
                    };
                    Python::attach(|py| -> PyResult<()> {
                        py.import("sys")?
                            .getattr("stderr")?
                            .call_method1("write", (line,))?;
                        Ok(())
                    })?;
                }
            }
        });
        // Whatever happened, the arrays show the state reached.
        self.give_back(py)?;
        if progress {
            py.import("sys")?
                .getattr("stderr")?
                .call_method1("write", ("\n",))?;
        }
        outcome
    }
}

#[pymethods]
impl PySimulation {
    /// Advances `n` steps (each the stable step the case's CFL gives).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.drive(py, Some(n), None, false)
    }

    /// Advances to time `until` (landing on it exactly).
    #[pyo3(signature = (until, progress = false))]
    fn run(&mut self, py: Python<'_>, until: Real, progress: bool) -> PyResult<()> {
        if !until.is_finite() {
            return Err(PyValueError::new_err(format!(
                "until = {until}: expected a finite time in s"
            )));
        }
        self.drive(py, None, Some(until), progress)
    }

    #[getter]
    fn time(&self) -> Real {
        self.inner.time()
    }

    #[getter]
    fn steps(&mut self) -> u64 {
        self.read(|s| s.steps())
    }

    /// The last time step, s.
    #[getter]
    fn dt(&mut self) -> Real {
        self.read(|s| s.dt())
    }

    #[getter]
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }

    fn __len__(&self) -> usize {
        self.inner.soil_particles()
    }

    #[getter]
    fn case(&mut self) -> PyCase {
        PyCase {
            case: self.read(|s| s.case().clone()),
        }
    }

    /// Where the steps are taken: "cpu", or "gpu: " and the adapter's name.
    #[getter]
    fn device(&self) -> String {
        self.inner.device()
    }

    /// Kinetic energy of the soil, J (J/m in 2D).
    #[getter]
    fn kinetic_energy(&mut self) -> Real {
        self.read(|s| s.kinetic_energy())
    }

    /// Soil positions, (n, D) (2D: x and z), read-only.
    #[getter]
    fn positions(&self, py: Python<'_>) -> Py<PyArray2<Real>> {
        self.mirror.positions.clone_ref(py)
    }

    /// Soil velocities, (n, D), writable: taken in before the next step.
    #[getter]
    fn velocities(&self, py: Python<'_>) -> Py<PyArray2<Real>> {
        self.mirror.velocities.clone_ref(py)
    }

    #[setter]
    fn set_velocities(&self, py: Python<'_>, value: Bound<'_, PyAny>) -> PyResult<()> {
        assign(
            py,
            self.mirror.velocities.bind(py).as_any(),
            &value,
            "velocities",
        )
    }

    /// Density, (n,), read-only.
    #[getter]
    fn density(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.mirror.density.clone_ref(py)
    }

    /// Pressure -tr(sigma)/3, (n,), read-only.
    #[getter]
    fn pressure(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.mirror.pressure.clone_ref(py)
    }

    /// Cauchy stress (tension positive), (n, 6): sxx, syy, szz, sxy, sxz,
    /// syz as in final.csv (2D: syy out of plane, sxy = syz = 0); writable.
    #[getter]
    fn stress(&self, py: Python<'_>) -> Py<PyArray2<Real>> {
        self.mirror.stress.clone_ref(py)
    }

    #[setter]
    fn set_stress(&self, py: Python<'_>, value: Bound<'_, PyAny>) -> PyResult<()> {
        assign(py, self.mirror.stress.bind(py).as_any(), &value, "stress")
    }

    /// Accumulated deviatoric plastic strain, (n,), read-only.
    #[getter]
    fn plastic_strain(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.mirror.plastic_strain.clone_ref(py)
    }

    /// Material index of each particle (into the case's materials), read-only.
    #[getter]
    fn material(&self, py: Python<'_>) -> Py<PyArray1<u16>> {
        self.mirror.material.clone_ref(py)
    }

    /// Each particle's id (its index in the order the case built them; the
    /// arrays are in this order), read-only.
    #[getter]
    fn ids(&self, py: Python<'_>) -> Py<PyArray1<u32>> {
        self.mirror.ids.clone_ref(py)
    }

    /// Boundary (wall and terrain) particle positions, (m, D): a copy (they never move).
    #[getter]
    fn boundary_positions<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray2<Real>> {
        let d = self.inner.dimension();
        let flat = self.read(|s| s.boundary_flat());
        let a = PyArray2::zeros(py, [flat.len() / d, d], false);
        // Safety: a new array no one else holds.
        unsafe { a.as_slice_mut().expect("contiguous") }.copy_from_slice(&flat);
        a
    }
}

/// `target[...] = value` after checking its shape and dtype (float64).
fn assign(
    py: Python<'_>,
    target: &Bound<'_, PyAny>,
    value: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<()> {
    let np = py.import("numpy")?;
    let array = np.call_method1("asarray", (value,))?;
    let shape: Vec<usize> = array.getattr("shape")?.extract()?;
    let want: Vec<usize> = target.getattr("shape")?.extract()?;
    if shape != want {
        return Err(PyValueError::new_err(format!(
            "{name}: shape {shape:?}, expected {want:?} (particles x components)"
        )));
    }
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "f" && kind != "i" && kind != "u" {
        return Err(PyValueError::new_err(format!(
            "{name}: dtype {}, expected float64",
            array.getattr("dtype")?.str()?
        )));
    }
    let finite: bool = np
        .call_method1("isfinite", (&array,))?
        .call_method0("all")?
        .extract()?;
    if !finite {
        return Err(PyValueError::new_err(format!(
            "{name}: NaN or infinite values"
        )));
    }
    np.call_method1("copyto", (target, array))?;
    Ok(())
}

/// The simulation of the checkpoint in a run folder, stepped on `device`.
#[pyfunction]
#[pyo3(signature = (dir, device = "cpu"))]
fn resume(py: Python<'_>, dir: PathBuf, device: &str) -> PyResult<PySimulation> {
    let device = device_of(device)?;
    let inner = py
        .detach(move || Session::restore(&dir, device))
        .map_err(|e| runtime(format!("{e:#}")))?;
    PySimulation::wrap(py, inner)
}

/// `device` as the stepping interface names it.
fn device_of(device: &str) -> PyResult<Device> {
    match device {
        "cpu" => Ok(Device::Cpu),
        "gpu" => Ok(Device::Gpu),
        other => Err(PyValueError::new_err(format!(
            "device: expected \"cpu\" or \"gpu\", got {other:?}"
        ))),
    }
}

/// Runs a case as `talus run` does, into `out`; returns summary.json's
/// text. Ctrl-C stops it at the end of a step (status `interrupted`, then
/// KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (case, out, quiet = true, device = "cpu"))]
fn run_case(
    py: Python<'_>,
    case: &PyCase,
    out: PathBuf,
    quiet: bool,
    device: &str,
) -> PyResult<String> {
    let device = device_of(device)?;
    let case = case.case.clone();
    let worker = std::thread::spawn(move || {
        runs::run(case, &RunOptions { out, quiet, device })
            .map(|s| serde_json::to_string(&s).expect("a summary serialises"))
    });
    let mut interrupted = None;
    while !worker.is_finished() {
        py.detach(|| std::thread::sleep(Duration::from_millis(50)));
        if let Err(e) = py.check_signals() {
            runs::INTERRUPTED.store(true, Ordering::Relaxed);
            interrupted = Some(e);
        }
    }
    let result = worker.join().map_err(|_| runtime("the run panicked"))?;
    runs::INTERRUPTED.store(false, Ordering::Relaxed);
    if let Some(e) = interrupted {
        return Err(e);
    }
    result.map_err(runtime)
}

/// Draws `dir/animation.gif` as `talus animate` does; returns its path.
#[pyfunction]
#[pyo3(signature = (dir, quantity = None, fps = 10.0, dem = None))]
fn animate(
    py: Python<'_>,
    dir: PathBuf,
    quantity: Option<&str>,
    fps: f64,
    dem: Option<PathBuf>,
) -> PyResult<PathBuf> {
    use talus::output::animation::{self, Quantity};
    let quantity = quantity
        .map(|q| match q {
            "depth" => Ok(Quantity::Depth),
            "speed" => Ok(Quantity::Speed),
            "strain" => Ok(Quantity::Strain),
            other => Err(PyValueError::new_err(format!(
                "quantity {other:?}: expected \"depth\", \"speed\" or \"strain\""
            ))),
        })
        .transpose()?;
    let opts = animation::Options {
        quantity,
        fps,
        dem,
        quiet: true,
    };
    py.detach(|| animation::animate(&dir, &opts))
        .map_err(runtime)
}

/// Writes `dir/report.html` (a run or a sweep folder) as `talus report`
/// does; returns its path.
#[pyfunction]
fn report(py: Python<'_>, dir: PathBuf) -> PyResult<PathBuf> {
    py.detach(|| talus::sweep::page::write_folder(&dir))
        .map_err(runtime)
}

/// A raster (ESRI ASCII or GeoTIFF) as a dict: `values` (rows from the
/// north, NaN for no data), `x0`, `y0` (lower-left corner), `cell`,
/// `nodata` and `epsg` (None when unknown).
#[pyfunction]
fn read_raster<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let r = talus::terrain::raster::Raster::read(&path)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    let values = PyArray1::from_vec(py, r.values.clone()).reshape([r.nrows, r.ncols])?;
    d.set_item("values", values)?;
    d.set_item("x0", r.x0)?;
    d.set_item("y0", r.y0)?;
    d.set_item("cell", r.cell)?;
    d.set_item("nodata", r.nodata)?;
    d.set_item("epsg", r.geokeys.as_ref().and_then(|g| g.epsg()))?;
    Ok(d)
}

/// The number of worker threads of the solver (once, before anything runs).
#[pyfunction]
fn set_threads(n: usize) -> PyResult<()> {
    if n == 0 {
        return Err(PyValueError::new_err("threads: expected a number >= 1"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| {
            PyRuntimeError::new_err(format!("threads: {e} (set them before anything runs)"))
        })
}

#[pymodule]
fn _talus(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCase>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(run_case, m)?)?;
    m.add_function(wrap_pyfunction!(read_raster, m)?)?;
    m.add_function(wrap_pyfunction!(animate, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(set_threads, m)?)?;
    m.add("CaseError", m.py().get_type::<CaseError>())?;
    m.add("Diverged", m.py().get_type::<Diverged>())?;
    Ok(())
}
