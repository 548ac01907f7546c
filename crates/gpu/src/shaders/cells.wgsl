// The cell list on the device (gpu::cells): a counting sort of the
// particles by column, the cells stacked along the last (vertical) axis
// over one cell of the plan, over the grid's block of columns: columns by
// linear index, axis 0 fastest; inside a column by vertical cell, then by
// particle index (neighbours::CellList's order inside a cell). The buffers
// per column take the plan only, so a field case's relief costs nothing.

@group(0) @binding(0) var<storage, read_write> grid: Grid;
@group(0) @binding(1) var<storage, read_write> x: array<f64>;
// Each particle's cell coordinates in the whole box (n D).
@group(0) @binding(2) var<storage, read_write> coord: array<u32>;
// Each particle's cell in the block.
@group(0) @binding(3) var<storage, read_write> key: array<u32>;
// Particles per cell, then how many are placed.
@group(0) @binding(4) var<storage, read_write> count: array<atomic<u32>>;
// cell_start: start[c]..start[c + 1] indexes `sorted` for cell c.
@group(0) @binding(5) var<storage, read_write> start: array<u32>;
// The sums of each workgroup's cells, then their exclusive scan.
@group(0) @binding(6) var<storage, read_write> block_sum: array<u32>;
@group(0) @binding(7) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(8) var<storage, read_write> rank: array<u32>;
// The least and largest cell coordinates of the particles (lo, then hi).
@group(0) @binding(9) var<storage, read_write> bounds: array<atomic<u32>, 6>;
// The workgroups of the passes over the block's cells (an indirect dispatch).
@group(0) @binding(10) var<storage, read_write> block_groups: array<u32, 3>;

// Cell coordinates, clamped to the box (CellList::coords).
@compute @workgroup_size(WORKGROUP)
fn coords(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    for (var a = 0u; a < D; a++) {
        coord[i * D + a] = cell_along(x[i * D + a], a, grid);
    }
}

// The bounds of the particles' cell coordinates in the plan.
@compute @workgroup_size(WORKGROUP)
fn bounds_of(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    for (var a = 0u; a + 1u < D; a++) {
        atomicMin(&bounds[a], coord[i * D + a]);
        atomicMax(&bounds[3u + a], coord[i * D + a]);
    }
}

// The block of columns the particles occupy (CellList::build in the
// plan; one cell along the vertical): its first cell, extent and column
// count (the whole period along a periodic x; one column without
// particles), the workgroups of the passes over it; the bounds reset for
// the next build.
@compute @workgroup_size(1)
fn occupied_block() {
    var cells = 1u;
    grid.first[D - 1u] = 0u;
    grid.extent[D - 1u] = 1u;
    for (var a = 0u; a + 1u < D; a++) {
        var lo = atomicLoad(&bounds[a]);
        var hi = atomicLoad(&bounds[3u + a]);
        if grid.n == 0u {
            lo = 0u;
        }
        if a == 0u && grid.periodic == 1u {
            lo = 0u;
            hi = grid.dims[0] - 1u;
        }
        grid.first[a] = lo;
        grid.extent[a] = max(hi, lo) - lo + 1u;
        cells = cells * grid.extent[a];
        atomicStore(&bounds[a], 4294967295u);
        atomicStore(&bounds[3u + a], 0u);
    }
    grid.cells = cells;
    block_groups[0] = max((cells + WORKGROUP - 1u) / WORKGROUP, 1u);
    block_groups[1] = 1u;
    block_groups[2] = 1u;
}

// Each particle's column in the block, counted.
@compute @workgroup_size(WORKGROUP)
fn count_cells(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    var cell = 0u;
    for (var a = i32(D) - 2; a >= 0; a--) {
        cell = cell * grid.extent[a] + (coord[i * D + u32(a)] - grid.first[a]);
    }
    key[i] = cell;
    atomicAdd(&count[cell], 1u);
}

var<workgroup> partial: array<u32, WORKGROUP>;

// The inclusive scan of each workgroup's counts into start[c + 1]
// (Hillis-Steele), and the workgroup's total.
@compute @workgroup_size(WORKGROUP)
fn scan_blocks(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
) {
    let c = id.x;
    var value = 0u;
    if c < grid.cells {
        value = atomicLoad(&count[c]);
    }
    partial[local.x] = value;
    workgroupBarrier();
    for (var offset = 1u; offset < WORKGROUP; offset = offset * 2u) {
        var add = 0u;
        if local.x >= offset {
            add = partial[local.x - offset];
        }
        workgroupBarrier();
        partial[local.x] = partial[local.x] + add;
        workgroupBarrier();
    }
    if c < grid.cells {
        start[c + 1u] = partial[local.x];
    }
    if local.x == WORKGROUP - 1u {
        block_sum[group.x] = partial[local.x];
    }
}

// The exclusive scan of the workgroups' totals, by one invocation.
@compute @workgroup_size(1)
fn scan_sums() {
    let blocks = (grid.cells + WORKGROUP - 1u) / WORKGROUP;
    var total = 0u;
    for (var b = 0u; b < blocks; b++) {
        let s = block_sum[b];
        block_sum[b] = total;
        total = total + s;
    }
}

// Each cell's start offset by its workgroup's, and the counts cleared for
// the scatter.
@compute @workgroup_size(WORKGROUP)
fn add_offsets(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>) {
    let c = id.x;
    if c < grid.cells {
        start[c + 1u] = start[c + 1u] + block_sum[group.x];
        atomicStore(&count[c], 0u);
    }
    if c == 0u {
        start[0] = 0u;
    }
}

// Each particle into its cell, in whatever order the atomics give.
@compute @workgroup_size(WORKGROUP)
fn scatter(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    let cell = key[i];
    sorted[start[cell] + atomicAdd(&count[cell], 1u)] = i;
}

// Whether particle p goes before q in a column: by vertical cell, then by
// index.
fn before(p: u32, q: u32) -> bool {
    let lp = coord[p * D + D - 1u];
    let lq = coord[q * D + D - 1u];
    return lp < lq || (lp == lq && p < q);
}

// Each column's particles by vertical cell and index (insertion sort: a
// column holds some tens).
@compute @workgroup_size(WORKGROUP)
fn order_cells(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = id.x;
    if c >= grid.cells {
        return;
    }
    let first = start[c];
    let end = start[c + 1u];
    for (var k = first + 1u; k < end; k++) {
        let p = sorted[k];
        var m = k;
        while m > first && before(p, sorted[m - 1u]) {
            sorted[m] = sorted[m - 1u];
            m = m - 1u;
        }
        sorted[m] = p;
    }
}

// The position of each particle in `sorted`.
@compute @workgroup_size(WORKGROUP)
fn ranks(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    if k < grid.n {
        rank[sorted[k]] = k;
    }
}
