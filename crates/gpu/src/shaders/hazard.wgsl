// A field case's hazard maps on the device (gpu::hazard): after each step,
// each cell of the map's grid gathers the flow's particles whose footprint
// overlaps it (hazard::Snapshot::of, footprint) and takes the
// maxima and the arrival (HazardMaps::update). Its candidates come from
// the soil's cell list of the step's half step, one cell wider each way
// (a particle moves far less than a cell in half a step).

// `Hazard` is declared from the host's struct (`layout`).

@group(0) @binding(0) var<storage, read_write> hz: Hazard;
// Bindings 1-7: the flow by column (flow.wgsl).
@group(0) @binding(8) var<storage, read_write> x0: array<f64>;
// The bulk density of each material.
@group(0) @binding(9) var<storage, read_write> density: array<f64>;
// max_depth, max_speed, max_energy, max_pressure, arrival: a map each.
@group(0) @binding(10) var<storage, read_write> maps: array<f64>;
// The step's outcome (gpu::step): dt, the time the clock landed on (-1:
// none), the first bad particle (u32 max: none).
@group(0) @binding(11) var<storage, read_write> outcome: array<f64, 3>;

// Simulation::in_flow: released, or of the erodible layer and moved more
// than a spacing from where it lay.
fn in_flow(i: u32) -> bool {
    if material[i] != hz.erodible {
        return true;
    }
    var s: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        let d = x[i * D + a] - x0[i * D + a];
        s = s + d * d;
    }
    return sqrt(s) > hz.dx;
}

// The fraction of the footprint [c - dx/2, c + dx/2] in cell k of `count`
// along an axis from `origin` (footprint's `along`: the part beyond the
// grid shared among the cells inside), 0 where it does not overlap.
fn fraction(c: f64, origin: f64, count: u32, k: u32) -> f64 {
    let a = (c - 0.5 * hz.dx - origin) / hz.cell;
    let b = (c + 0.5 * hz.dx - origin) / hz.cell;
    let inside = min(b, f64(count)) - max(a, 0.0);
    let first = max(floor(a), 0.0);
    let last = min(max(ceil(b), 0.0), f64(count));
    let kk = f64(k);
    if kk < first || kk >= last {
        return 0.0;
    }
    let overlap = (min(b, kk + 1.0) - max(a, kk)) / inside;
    return max(overlap, 0.0);
}

// The range of the soil's cells along axis `a` that can hold particles
// whose footprint meets [lo, hi], clamped to the bucketed block.
fn cells_along(a: u32, lo: f64, hi: f64) -> vec2<i32> {
    let first = i32(grid.first[a]);
    let last = first + i32(grid.extent[a]) - 1;
    let low = i32(floor((lo - 0.5 * hz.dx - grid.origin[a]) * grid.inv_cell[a])) - 1;
    let high = i32(floor((hi + 0.5 * hz.dx - grid.origin[a]) * grid.inv_cell[a])) + 1;
    return vec2<i32>(max(low, first), min(high, last));
}

@compute @workgroup_size(WORKGROUP)
fn hazard(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    let cells = hz.ncols * hz.nrows;
    if k >= cells || outcome[2] != 4294967295.0 {
        return;
    }
    let col = k % hz.ncols;
    let from_bottom = hz.nrows - 1u - k / hz.ncols;
    let xa = hz.x0 + f64(col) * hz.cell;
    var range: array<vec2<i32>, 3>;
    range[0] = cells_along(0u, xa, xa + hz.cell);
    if D == 3u {
        let ya = hz.y0 + f64(from_bottom) * hz.cell;
        range[1] = cells_along(1u, ya, ya + hz.cell);
    }
    let up = D - 1u;
    range[up] = vec2<i32>(i32(grid.first[up]), i32(grid.first[up] + grid.extent[up]) - 1);
    var b: Block;
    for (var a = 0u; a < D; a++) {
        if range[a].x > range[a].y {
            return;
        }
        b.lo[a] = u32(range[a].x);
        b.hi[a] = u32(range[a].y);
    }
    var depth: f64 = 0.0;
    var energy: f64 = 0.0;
    var speed: f64 = 0.0;
    var c = b.lo;
    loop {
        var cell = 0u;
        for (var a = i32(D) - 1; a >= 0; a--) {
            cell = cell * grid.extent[a] + (c[a] - grid.first[a]);
        }
        for (var s = start[cell]; s < start[cell + 1u]; s++) {
            let i = sorted[s];
            if !in_flow(i) {
                continue;
            }
            var f = fraction(x[i * D], hz.x0, hz.ncols, col);
            if D == 3u {
                f = f * fraction(x[i * D + 1u], hz.y0, hz.nrows, from_bottom);
            }
            if f <= 0.0 {
                continue;
            }
            var v2: f64 = 0.0;
            for (var a = 0u; a < D; a++) {
                v2 = v2 + v[i * D + a] * v[i * D + a];
            }
            let u = sqrt(v2);
            let volume = mass[i] / density[material[i]];
            depth = depth + volume * f / hz.area;
            energy = energy + 0.5 * mass[i] * u * u * f / hz.area;
            speed = max(speed, u);
        }
        if !next_cell(&c, b) {
            break;
        }
    }
    maps[k] = max(maps[k], depth);
    maps[cells + k] = max(maps[cells + k], speed);
    maps[2u * cells + k] = max(maps[2u * cells + k], energy);
    if depth > hz.threshold {
        var pressure: f64 = 0.0;
        if depth > 0.0 {
            pressure = 2.0 * energy / depth;
        }
        maps[3u * cells + k] = max(maps[3u * cells + k], pressure);
        if !finite(maps[4u * cells + k]) {
            var t = hz.time + outcome[0];
            if outcome[1] >= 0.0 {
                t = outcome[1];
            }
            maps[4u * cells + k] = t;
        }
    }
}
