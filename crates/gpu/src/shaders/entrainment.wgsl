// A thin erodible layer taken by the growth rate on the device
// (gpu::entrainment, the CPU's entrainment::Entrainment step by step):
// after each step each plan column gathers the flow's particles from the
// soil's cell list of the step's half step, one cell wider each way (a
// particle moves far less than a cell in half a step), erodes its layer
// (`erode`), what the columns owe moves with the flow along each plan axis
// (`carry_x`, `carry_y`, each followed by `settle`), and a block that owes
// half a particle or more raises the flag (`blocks`): the host then makes
// the particles (Entrainment::make_owed).

// `Layer` is declared from the host's struct (`layout`).

@group(0) @binding(0) var<storage, read_write> layer: Layer;
// Bindings 1-7: the flow by column (flow.wgsl).
// The bulk density of each material.
@group(0) @binding(8) var<storage, read_write> density: array<f64>;
// Each column's layer left (m) and what it owes (m^D), and the carry's
// scratch for the latter.
@group(0) @binding(9) var<storage, read_write> left: array<f64>;
@group(0) @binding(10) var<storage, read_write> owed: array<f64>;
@group(0) @binding(11) var<storage, read_write> next: array<f64>;
// Each column's flow after the step: its mass and momentum (D + 1 each).
@group(0) @binding(12) var<storage, read_write> flow: array<f64>;
// The step's outcome (gpu::step): dt, the time the clock landed on, the
// first bad particle (u32 max: none).
@group(0) @binding(13) var<storage, read_write> outcome: array<f64, 3>;
// Whether a block owes half a particle or more.
@group(0) @binding(14) var<storage, read_write> flag: atomic<u32>;

fn columns() -> u32 {
    return layer.columns[0] * layer.columns[1];
}

// Entrainment::stride.
fn stride(a: u32) -> u32 {
    if a == 0u {
        return 1u;
    }
    return layer.columns[0];
}

// Whether the step went through (else the host takes it over).
fn stepped() -> bool {
    return outcome[2] == 4294967295.0;
}

// The range of the soil's cells along plan axis `a` holding points of
// [lo, hi), one cell wider each way, clamped to the bucketed block.
fn cells_along(a: u32, lo: f64, hi: f64) -> vec2<i32> {
    let first = i32(grid.first[a]);
    let last = first + i32(grid.extent[a]) - 1;
    let low = i32(floor((lo - grid.origin[a]) * grid.inv_cell[a])) - 1;
    let high = i32(floor((hi - grid.origin[a]) * grid.inv_cell[a])) + 1;
    return vec2<i32>(max(low, first), min(high, last));
}

// Whether particle `i` lies in the column `k` (Entrainment::column_of).
fn in_column(i: u32, k: array<u32, 2>) -> bool {
    for (var a = 0u; a < D - 1u; a++) {
        let c = floor((x[i * D + a] - layer.origin[a]) / layer.dx);
        if !(c >= 0.0 && c < f64(layer.columns[a])) || u32(c) != k[a] {
            return false;
        }
    }
    return true;
}

// Entrainment::erode for column `c`: the flow's volume, mass and momentum
// there, and the layer it takes in the step.
@compute @workgroup_size(WORKGROUP)
fn erode(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = id.x;
    if c >= columns() || !stepped() {
        return;
    }
    let k = array<u32, 2>(c % layer.columns[0], c / layer.columns[0]);
    var range: array<vec2<i32>, 3>;
    for (var a = 0u; a < D - 1u; a++) {
        let lo = layer.origin[a] + f64(k[a]) * layer.dx;
        range[a] = cells_along(a, lo, lo + layer.dx);
    }
    let up = D - 1u;
    range[up] = vec2<i32>(i32(grid.first[up]), i32(grid.first[up] + grid.extent[up]) - 1);
    var b: Block;
    b.empty = false;
    for (var a = 0u; a < D; a++) {
        b.empty = b.empty || range[a].x > range[a].y;
        b.lo[a] = u32(max(range[a].x, 0));
        b.hi[a] = u32(max(range[a].y, 0));
    }
    var volume: f64 = 0.0;
    var m: f64 = 0.0;
    var p: array<f64, 3> = array<f64, 3>(0.0, 0.0, 0.0);
    var cell_at = b.lo;
    loop {
        if b.empty {
            break;
        }
        var cell = 0u;
        for (var a = i32(D) - 1; a >= 0; a--) {
            cell = cell * grid.extent[a] + (cell_at[a] - grid.first[a]);
        }
        for (var s = start[cell]; s < start[cell + 1u]; s++) {
            let i = sorted[s];
            if !in_column(i, k) {
                continue;
            }
            volume = volume + mass[i] / density[material[i]];
            m = m + mass[i];
            for (var a = 0u; a < D; a++) {
                p[a] = p[a] + v[i * D + a] * mass[i];
            }
        }
        b.empty = !next_cell(&cell_at, b);
    }
    flow[c * (D + 1u)] = m;
    var p2: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        flow[c * (D + 1u) + 1u + a] = p[a];
        p2 = p2 + p[a] * p[a];
    }
    if m > 0.0 {
        let h = volume / layer.area;
        let speed = sqrt(p2) / m;
        let dz = min(layer.growth_rate * h * speed * outcome[0], left[c]);
        left[c] = left[c] - dz;
        owed[c] = owed[c] + dz * layer.area;
    }
}

// The flux column `c` sends along axis `a` (Entrainment::carry), with the
// column it goes to (u32 max: none).
fn flux(c: u32, a: u32) -> vec2<f64> {
    let m = flow[c * (D + 1u)];
    if m <= 0.0 || owed[c] == 0.0 {
        return vec2<f64>(-1.0, 0.0);
    }
    let courant = clamp(flow[c * (D + 1u) + 1u + a] / m * outcome[0] / layer.dx, -1.0, 1.0);
    let along = (c / stride(a)) % layer.columns[a];
    var to: f64 = -1.0;
    if courant > 0.0 {
        if along + 1u < layer.columns[a] {
            to = f64(c + stride(a));
        }
    } else if along > 0u {
        to = f64(c - stride(a));
    }
    return vec2<f64>(to, owed[c] * abs(courant));
}

// The carry along axis `a` into `next`, as the CPU adds it: the fluxes
// that reach column `c` in the order of the columns they come from.
fn carry(c: u32, a: u32) {
    if c >= columns() || !stepped() {
        return;
    }
    let s = stride(a);
    let along = (c / s) % layer.columns[a];
    var moved: f64 = 0.0;
    if along > 0u {
        let f = flux(c - s, a);
        if f.x == f64(c) {
            moved = moved + f.y;
        }
    }
    let own = flux(c, a);
    if own.x >= 0.0 {
        moved = moved - own.y;
    }
    if along + 1u < layer.columns[a] {
        let f = flux(c + s, a);
        if f.x == f64(c) {
            moved = moved + f.y;
        }
    }
    next[c] = owed[c] + moved;
}

@compute @workgroup_size(WORKGROUP)
fn carry_x(@builtin(global_invocation_id) id: vec3<u32>) {
    carry(id.x, 0u);
}

@compute @workgroup_size(WORKGROUP)
fn carry_y(@builtin(global_invocation_id) id: vec3<u32>) {
    carry(id.x, 1u);
}

@compute @workgroup_size(WORKGROUP)
fn settle(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < columns() && stepped() {
        owed[id.x] = next[id.x];
    }
}

// Entrainment::make's test of block `b`: its columns' sum in their order.
@compute @workgroup_size(WORKGROUP)
fn blocks(@builtin(global_invocation_id) id: vec3<u32>) {
    let b = id.x;
    if b >= layer.blocks[0] * layer.blocks[1] || !stepped() {
        return;
    }
    let i = (b % layer.blocks[0]) * BLOCK;
    let j = (b / layer.blocks[0]) * BLOCK;
    var sum: f64 = 0.0;
    for (var r = j; r < min(j + BLOCK, layer.columns[1]); r++) {
        for (var q = i; q < min(i + BLOCK, layer.columns[0]); q++) {
            sum = sum + owed[r * layer.columns[0] + q];
        }
    }
    if sum >= 0.5 * layer.particle {
        atomicMax(&flag, 1u);
    }
}
