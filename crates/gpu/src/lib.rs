//! The GPU path (issue 27, ARCHITECTURE.md "GPU"): the pieces of the step
//! as WGSL compute shaders run through wgpu's Vulkan backend, on the same
//! physics as the CPU. The state stays in f64 on the device, as on the CPU
//! (`space` says why); the constants of every law are computed by the CPU
//! code (`dissipation::MaterialPairs`, `kernel::Kernel`) and handed over as
//! tables, so the shaders hold the pair and particle formulas only, and
//! each pass is tested against its CPU counterpart term by term
//! (`tests/gpu.rs`).
//!
//! Landed so far: the device (`Gpu`), the neighbour sort by cell
//! (`cells::DeviceCells`, by column, each cell's particles in the CPU's order) and the soil pair sums
//! (`rates::DeviceRates`) with the wall images, and the whole step of a
//! case (`step::DeviceIntegrator`), tank or field (the terrain contact and
//! the basal law over the map, `terrain`; the hazard maps, `hazard`):
//! `talus run --device gpu`.
//!
//! Without a GPU, the software Vulkan device of Mesa (lavapipe; Debian's
//! `mesa-vulkan-drivers` and `libvulkan1`) runs the same shaders on the
//! CPU, exactly but slowly: the tests use it.

pub mod cells;
mod codes;
pub mod entrainment;
pub mod hazard;
mod layout;
pub mod rates;
pub mod step;
mod terrain;

use bytemuck::Pod;
use talus_sim::case::Case;
use talus_sim::scene::Scene;
use talus_sim::simulation::Simulation;
use talus_solver::space::{InDimension, dispatch};
use wgpu::util::DeviceExt;

/// What to tell a user whose machine offers no adapter.
pub const NO_ADAPTER_HELP: &str = "no GPU adapter with 64-bit floats was found through Vulkan: \
install the GPU's driver with Vulkan support, or Mesa's software device \
(Debian/Ubuntu: apt install mesa-vulkan-drivers libvulkan1)";

/// The device and its queue.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// The adapter's name and type, for the bench and the run's header.
    pub name: String,
    /// The bytes of the buffers created so far (the bench's device memory).
    allocated: std::sync::atomic::AtomicU64,
    /// The pipelines compiled so far, by source and entry points: a step
    /// made anew for a new particle count (soil off the terrain, particles
    /// entrained) compiles nothing again.
    compiled: std::sync::Mutex<std::collections::HashMap<String, Passes>>,
    /// The device's limits: a buffer or a dispatch past them is refused.
    limits: wgpu::Limits,
    /// The first thing the device could not do (`fault`): a buffer or a
    /// dispatch past its limits, or an error the device reported (wgpu's
    /// default would panic).
    fault: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// Why no device could be opened.
#[derive(Debug, thiserror::Error)]
pub enum NoGpu {
    #[error("{NO_ADAPTER_HELP}")]
    NoAdapter,
    #[error("the adapter {0} cannot open a device: {1}")]
    Device(String, String),
}

/// The pipelines of one shader's entry points and their common bind
/// group layout.
#[derive(Clone)]
struct Passes {
    pipelines: Vec<wgpu::ComputePipeline>,
    group: wgpu::BindGroupLayout,
}

/// Invocations per workgroup of the one-dimensional passes.
const WORKGROUP: u32 = 256;

impl Gpu {
    /// The first Vulkan adapter with 64-bit floats (a hardware one before
    /// a software one), with its own limits.
    pub fn open() -> Result<Self, NoGpu> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let mut adapters: Vec<_> =
            pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN))
                .into_iter()
                .filter(|a| a.features().contains(wgpu::Features::SHADER_F64))
                .collect();
        adapters.sort_by_key(|a| a.get_info().device_type == wgpu::DeviceType::Cpu);
        let adapter = adapters.into_iter().next().ok_or(NoGpu::NoAdapter)?;
        let info = adapter.get_info();
        let name = format!("{} ({:?})", info.name, info.device_type);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("talus"),
            required_features: wgpu::Features::SHADER_F64,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| NoGpu::Device(name.clone(), e.to_string()))?;
        let fault = std::sync::Arc::new(std::sync::Mutex::new(None));
        let first = fault.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            let mut fault = first.lock().unwrap_or_else(|p| p.into_inner());
            fault.get_or_insert_with(|| e.to_string().replace('\n', " "));
        }));
        Ok(Self {
            limits: device.limits(),
            device,
            queue,
            name,
            allocated: std::sync::atomic::AtomicU64::new(0),
            compiled: Default::default(),
            fault,
        })
    }

    /// Nothing refused or reported so far, or an error that says what the
    /// device could not do.
    pub fn fault(&self) -> Result<(), String> {
        match &*self.fault.lock().unwrap_or_else(|p| p.into_inner()) {
            None => Ok(()),
            Some(what) => Err(format!(
                "the device {} cannot run the case: {what}; run it with --device cpu",
                self.name
            )),
        }
    }

    /// Records the first thing the device cannot do.
    fn refuse(&self, what: String) {
        let mut fault = self.fault.lock().unwrap_or_else(|p| p.into_inner());
        fault.get_or_insert(what);
    }

    /// `bytes` for the buffer `label` where the device binds that many, or
    /// the least a buffer holds (8) with the refusal recorded (`fault`).
    fn room(&self, label: &str, bytes: u64) -> u64 {
        let most = self.most_bytes();
        if bytes <= most {
            return bytes;
        }
        let mib = |b: u64| b as f64 / 1048576.0;
        self.refuse(format!(
            "its buffer `{label}` takes {:.0} MiB where the device binds at most {:.0} MiB",
            mib(bytes),
            mib(most)
        ));
        8
    }

    /// The most bytes a buffer may take: what the device binds.
    fn most_bytes(&self) -> u64 {
        self.limits
            .max_buffer_size
            .min(self.limits.max_storage_buffer_binding_size)
    }

    /// The compute pipelines of `entries` in `source`, over one bind group
    /// of `bindings` storage buffers (read-write, at bindings 0, 1, ...),
    /// and that group's layout: an explicit layout, so that a pass may
    /// leave some of the buffers unused. Compiled once per device.
    fn passes(&self, source: &str, entries: &[&str], bindings: u32) -> Passes {
        let key = format!("{}\n{bindings}\n{source}", entries.join(","));
        let mut compiled = self.compiled.lock().unwrap_or_else(|p| p.into_inner());
        compiled
            .entry(key)
            .or_insert_with(|| self.compile(source, entries, bindings))
            .clone()
    }

    /// `passes` compiled.
    fn compile(&self, source: &str, entries: &[&str], bindings: u32) -> Passes {
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: entries.first().copied(),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let layout_entries: Vec<_> = (0..bindings)
            .map(|binding| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: false },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            })
            .collect();
        let group = self
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: None,
                entries: &layout_entries,
            });
        let layout = self
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(&group)],
                immediate_size: 0,
            });
        let pipelines = entries
            .iter()
            .map(|entry| {
                self.device
                    .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(entry),
                        layout: Some(&layout),
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        cache: None,
                    })
            })
            .collect();
        Passes { pipelines, group }
    }

    /// A bind group of `layout` over `buffers`, at bindings 0, 1, ...
    fn bind(&self, layout: &wgpu::BindGroupLayout, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<_> = buffers
            .iter()
            .enumerate()
            .map(|(n, b)| wgpu::BindGroupEntry {
                binding: n as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout,
            entries: &entries,
        })
    }

    /// A storage buffer holding `data` (at least one element's room: a
    /// binding may not be empty).
    pub fn buffer<T: Pod>(&self, label: &str, data: &[T]) -> wgpu::Buffer {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let padded;
        let contents =
            if bytes.is_empty() || self.room(label, bytes.len() as u64) < bytes.len() as u64 {
                padded = vec![0u8; 8];
                &padded[..]
            } else {
                bytes
            };
        self.count(contents.len() as u64);
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
            })
    }

    /// An uninitialised storage buffer of `len` elements of T.
    fn empty<T: Pod>(&self, label: &str, len: usize) -> wgpu::Buffer {
        let size = self.room(
            label,
            (len.max(1) * size_of::<T>()).next_multiple_of(8) as u64,
        );
        self.count(size);
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A buffer of the three workgroup counts of an indirect dispatch,
    /// copied in from a buffer a pass wrote.
    fn indirect(&self, label: &str) -> wgpu::Buffer {
        self.count(16);
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 16,
            usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    fn count(&self, bytes: u64) {
        self.allocated
            .fetch_add(bytes, std::sync::atomic::Ordering::Relaxed);
    }

    /// The bytes of every storage buffer created on the device so far
    /// (those dropped since included: the bench's runs drop none).
    pub fn allocated(&self) -> u64 {
        self.allocated.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Overwrites the start of `buffer` with `data`.
    fn write<T: Pod>(&self, buffer: &wgpu::Buffer, data: &[T]) {
        if !data.is_empty() {
            self.queue
                .write_buffer(buffer, 0, bytemuck::cast_slice(data));
        }
    }

    /// The first `len` elements of `buffer`, once the work submitted has run.
    fn read<T: Pod>(&self, buffer: &wgpu::Buffer, len: usize) -> Vec<T> {
        if len == 0 {
            return Vec::new();
        }
        let size = (len * size_of::<T>()) as u64;
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read back"),
            size: size.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, Some(staging.size()));
        self.queue.submit([encoder.finish()]);
        let slice = staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |result| {
            result.expect("a read-back buffer maps");
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .expect("the device finishes its work");
        let view = slice.get_mapped_range().expect("a mapped buffer reads");
        bytemuck::cast_slice::<u8, T>(&view[..size as usize]).to_vec()
    }

    /// Records a dispatch of `pipeline` over `items` invocations (in
    /// workgroups of `WORKGROUP`) into `encoder`.
    fn dispatch(
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        items: u32,
    ) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(items.div_ceil(WORKGROUP).max(1), 1, 1);
    }

    /// Records a dispatch of `pipeline` over the workgroups `groups` holds
    /// (written by an earlier pass) into `encoder`.
    fn dispatch_indirect(
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        groups: &wgpu::Buffer,
    ) {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups_indirect(groups, 0);
    }

    fn encoder(&self) -> wgpu::CommandEncoder {
        self.device.create_command_encoder(&Default::default())
    }

    fn submit(&self, encoder: wgpu::CommandEncoder) {
        self.queue.submit([encoder.finish()]);
    }
}

/// Whether the device can run `case`: the adapter's name, or an error that
/// says there is none or what of the case the device cannot hold (its
/// step is built on the device, as a run's first).
pub fn check(case: &Case) -> anyhow::Result<String> {
    struct Fits<'a>(&'a Case, &'a Gpu);
    impl InDimension for Fits<'_> {
        type Output = anyhow::Result<()>;
        fn call<const D: usize>(self) -> Self::Output {
            let scene = Scene::build(self.0).map_err(anyhow::Error::msg)?;
            let mut sim = Simulation::<D>::new(self.0.clone(), scene);
            step::DeviceIntegrator::new(self.1, &mut sim).map_err(anyhow::Error::msg)?;
            Ok(())
        }
    }
    let gpu = Gpu::open()?;
    dispatch(case.dimension, Fits(case, &gpu))?;
    Ok(gpu.name)
}

/// Each pass's own WGSL (`source` puts the prelude above it), as its
/// pipeline compiles it: the pair sums' and step's passes with what they
/// share (the terrain's functions; the flow's bindings).
mod pass {
    pub const CELLS: &str = include_str!("shaders/cells.wgsl");
    pub const RATES: &str = include_str!("shaders/rates.wgsl");
    pub const STEP: &str = concat!(
        include_str!("shaders/step.wgsl"),
        include_str!("shaders/terrain.wgsl")
    );
    pub const HAZARD: &str = concat!(
        include_str!("shaders/flow.wgsl"),
        include_str!("shaders/hazard.wgsl")
    );
    pub const ENTRAINMENT: &str = concat!(
        include_str!("shaders/flow.wgsl"),
        include_str!("shaders/entrainment.wgsl")
    );
    /// Every pass, by name.
    #[cfg(test)]
    pub const ALL: [(&str, &str); 5] = [
        ("cells", CELLS),
        ("rates", RATES),
        ("step", STEP),
        ("hazard", HAZARD),
        ("entrainment", ENTRAINMENT),
    ];
}

/// The WGSL source of a pass in `D` dimensions: the constants (the
/// dimension, the workgroup, the entrainment's block), the structs shared
/// with the host (`layout`), the shared functions (`shaders/common.wgsl`),
/// then the pass's own (`pass`).
fn source<const D: usize>(pass: &str) -> String {
    let block = talus_sim::entrainment::BLOCK;
    format!(
        "const D: u32 = {D}u;\nconst WORKGROUP: u32 = {WORKGROUP}u;\nconst BLOCK: u32 = {block}u;\n{}{}\n{pass}",
        layout::structs(),
        include_str!("shaders/common.wgsl")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gpu() -> Gpu {
        Gpu::open().unwrap_or_else(|e| panic!("{e}"))
    }

    /// A buffer past what the device binds is refused by name, before the
    /// device sees it (nothing allocated, nothing panics).
    #[test]
    fn a_buffer_past_the_devices_limits_is_refused_by_name() {
        let gpu = gpu();
        let _small = gpu.empty::<u8>("small", 1024);
        assert_eq!(gpu.fault(), Ok(()));
        let _big = gpu.empty::<u8>("big", gpu.most_bytes() as usize + 1);
        let error = gpu.fault().unwrap_err();
        assert!(error.contains("its buffer `big` takes"), "{error}");
        assert!(error.ends_with("run it with --device cpu"), "{error}");
        assert!(gpu.allocated() < 2048, "{} bytes", gpu.allocated());
    }

    /// An error the device reports (here a read past a buffer's end) is
    /// the device's fault, where wgpu's default handler would panic.
    #[test]
    fn an_error_the_device_reports_is_a_fault_not_a_panic() {
        let gpu = gpu();
        let small = gpu.buffer("small", &[1.0f64]);
        assert_eq!(gpu.read::<f64>(&small, 1), vec![1.0]);
        assert_eq!(gpu.fault(), Ok(()));
        gpu.read::<f64>(&small, 4);
        let error = gpu.fault().unwrap_err();
        assert!(error.starts_with("the device "), "{error}");
    }
}
