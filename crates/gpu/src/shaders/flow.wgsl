// The flow's particles by column, as the soil's cell list of the step's
// half step holds them (gpu::cells): bindings 1-7 of the passes that
// gather the flow over a grid of the plan (hazard.wgsl, entrainment.wgsl),
// each of which binds its own constants at 0 and its own buffers from 8.
@group(0) @binding(1) var<storage, read_write> grid: Grid;
@group(0) @binding(2) var<storage, read_write> start: array<u32>;
@group(0) @binding(3) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(4) var<storage, read_write> x: array<f64>;
@group(0) @binding(5) var<storage, read_write> v: array<f64>;
@group(0) @binding(6) var<storage, read_write> mass: array<f64>;
@group(0) @binding(7) var<storage, read_write> material: array<u32>;
