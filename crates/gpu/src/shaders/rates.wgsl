// The soil pair sums on the device (gpu::rates): physics::Model::rates's
// pass over the soil neighbours as a gather, one invocation per particle
// over the 5^D block of cells around it, each pair's terms those of
// physics::Model::soil_pair (docs/PHYSICS.md sections 1, 4, 5).

// `Model` is declared from the host's struct (`layout`).

@group(0) @binding(0) var<storage, read_write> model: Model;
@group(0) @binding(1) var<storage, read_write> grid: Grid;
@group(0) @binding(2) var<storage, read_write> x: array<f64>;
@group(0) @binding(3) var<storage, read_write> v: array<f64>;
@group(0) @binding(4) var<storage, read_write> rho: array<f64>;
@group(0) @binding(5) var<storage, read_write> mass: array<f64>;
// The stress as six components xx, yy, zz, xy, xz, yz (space::Sym3).
@group(0) @binding(6) var<storage, read_write> sigma: array<f64>;
@group(0) @binding(7) var<storage, read_write> material: array<u32>;
// Per pair of materials: the viscosity constant and the mean sound speed
// (dissipation::MaterialPair).
@group(0) @binding(8) var<storage, read_write> pairs: array<f64>;
// Each particle's artificial stress R (D x D, row-major), and whether it
// has one.
@group(0) @binding(9) var<storage, read_write> art: array<f64>;
@group(0) @binding(10) var<storage, read_write> has_art: array<u32>;
@group(0) @binding(11) var<storage, read_write> coord: array<u32>;
@group(0) @binding(12) var<storage, read_write> start: array<u32>;
@group(0) @binding(13) var<storage, read_write> sorted: array<u32>;
// Each particle's rates: drho, grad v (D x D, row-major), dv/dt, and the
// number of soil neighbours (gpu::rates::stride values).
@group(0) @binding(14) var<storage, read_write> rate: array<f64>;
// The wall particles (boundary::Walls) and their cell list over the same
// box.
@group(0) @binding(15) var<storage, read_write> wall_grid: Grid;
@group(0) @binding(16) var<storage, read_write> wall_x: array<f64>;
@group(0) @binding(17) var<storage, read_write> wall_normal: array<f64>;
// 0 no slip, 1 free slip, 2 friction (boundary::WallCondition).
@group(0) @binding(18) var<storage, read_write> wall_condition: array<u32>;
@group(0) @binding(19) var<storage, read_write> wall_start: array<u32>;
@group(0) @binding(20) var<storage, read_write> wall_sorted: array<u32>;
// What the friction walls do to each particle: the push N n and the basal
// share (boundary::friction::Contact), D + 1 values.
@group(0) @binding(21) var<storage, read_write> contact: array<f64>;
// Per material, the mu(I) rheology (material::MuI): whether it has one,
// mu_s, mu_2, I0, the grain diameter and density, the viscosity's cap, 0.
@group(0) @binding(22) var<storage, read_write> rheology: array<f64>;
// mu(I): each particle's velocity gradient (D x D, row-major), then its
// viscous stress (D x D) and kinematic viscosity eta/rho.
@group(0) @binding(23) var<storage, read_write> gradient: array<f64>;
@group(0) @binding(24) var<storage, read_write> viscous: array<f64>;

const STRIDE: u32 = 2u + D * D + D;
const NO_SLIP: u32 = 0u;
const FRICTION: u32 = 2u;

// The block of columns within REACH of particle i's cell, clipped to the
// occupied block of `g` (empty where lo > hi on an axis; one cell along
// the vertical, which `levels_around` gives): `block_around`.

// Along a periodic x the block's x coordinates are those of the cells plus
// the number of cells along x, so that the block may run past either end:
// `actual_x` and `image_shift` give the cell and the query's image.
fn block_around(i: u32, g: Grid) -> Block {
    var b: Block;
    b.empty = false;
    b.lo[D - 1u] = 0u;
    b.hi[D - 1u] = 0u;
    for (var a = 0u; a + 1u < D; a++) {
        let c = coord[i * D + a];
        if a == 0u && g.periodic == 1u {
            b.lo[0] = c + g.dims[0] - 2u;
            b.hi[0] = c + g.dims[0] + 2u;
            continue;
        }
        b.lo[a] = max(c, g.first[a] + 2u) - 2u;
        b.hi[a] = min(c + 2u, g.first[a] + g.extent[a] - 1u);
        b.empty = b.empty || b.lo[a] > b.hi[a];
    }
    return b;
}

// The vertical cells within REACH of particle i's, in the box of g.
fn levels_around(i: u32, g: Grid) -> vec2<u32> {
    let c = coord[i * D + D - 1u];
    return vec2<u32>(max(c, 2u) - 2u, min(c + 2u, g.dims[D - 1u] - 1u));
}

// The vertical cell of the k-th particle of the soil's sorted list, or of
// the walls' (as their build found it).
fn level_at(k: u32, walls: bool) -> u32 {
    if walls {
        return cell_along(wall_x[wall_sorted[k] * D + D - 1u], D - 1u, wall_grid);
    }
    return coord[sorted[k] * D + D - 1u];
}

// The first k in [lo, hi) whose vertical cell is `level` or above (hi if
// none): a bisection, the column being ordered by vertical cell.
fn first_at_least(lo: u32, hi: u32, level: u32, walls: bool) -> u32 {
    var a = lo;
    var b = hi;
    while a < b {
        let m = (a + b) / 2u;
        if level_at(m, walls) < level {
            a = m + 1u;
        } else {
            b = m;
        }
    }
    return a;
}

// The part of column l of the soil (or of the walls) whose vertical cells
// lie in `levels`.
fn column_run(l: u32, levels: vec2<u32>, walls: bool) -> vec2<u32> {
    var column: vec2<u32>;
    if walls {
        column = vec2<u32>(wall_start[l], wall_start[l + 1u]);
    } else {
        column = vec2<u32>(start[l], start[l + 1u]);
    }
    let first = first_at_least(column.x, column.y, levels.x, walls);
    return vec2<u32>(first, first_at_least(first, column.y, levels.y + 1u, walls));
}

// A walk over the neighbours of particle i at xi in one cell list, the
// soil's or the walls': the candidates of the columns of the block around
// it, in each the run of the cells within its levels (`column_run`), in the
// CPU's order of cells (neighbours::CellList), those within the support
// kept. One walk serves every pass that gathers: `gather_next` moves it to
// the next neighbour.
struct Gather {
    b: Block,
    levels: vec2<u32>,
    cell: array<u32, 3>,
    xi: array<f64, 3>,
    // The query at the periodic image of the current cell.
    q: array<f64, 3>,
    // The candidate's place in the sorted list, and the end of its run.
    k: u32,
    end: u32,
    // The neighbour found (a soil or a wall particle), its offset x_i - x_j
    // from the query and its square.
    j: u32,
    xij: array<f64, 3>,
    r2: f64,
    walls: bool,
    entered: bool,
    // No candidate at all (the walls' list is empty or far).
    done: bool,
}

fn gather(i: u32, xi: array<f64, 3>, walls: bool) -> Gather {
    var g: Gather;
    g.walls = walls;
    g.xi = xi;
    if walls {
        g.b = block_around(i, wall_grid);
        g.levels = levels_around(i, wall_grid);
        g.done = g.b.empty || wall_grid.n == 0u;
    } else {
        g.b = block_around(i, grid);
        g.levels = levels_around(i, grid);
        g.done = false;
    }
    g.cell = g.b.lo;
    g.entered = false;
    return g;
}

// Whether the candidate at `g.k` lies within the support (and is not the
// particle itself), with its index, offset and squared distance in `g`.
fn within(g: ptr<function, Gather>) -> bool {
    var j: u32;
    if (*g).walls {
        j = wall_sorted[(*g).k];
    } else {
        j = sorted[(*g).k];
    }
    var xij: array<f64, 3>;
    var r2: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        if (*g).walls {
            xij[a] = (*g).q[a] - wall_x[j * D + a];
        } else {
            xij[a] = (*g).q[a] - x[j * D + a];
        }
        r2 = r2 + xij[a] * xij[a];
    }
    (*g).j = j;
    (*g).xij = xij;
    (*g).r2 = r2;
    return r2 < model.support2 && r2 > 0.0;
}

// Moves `g` to its next neighbour: true with its index (`g.j`), offset
// (`g.xij`) and squared distance (`g.r2`); false past the last.
fn gather_next(g: ptr<function, Gather>) -> bool {
    if (*g).entered {
        (*g).k++;
    } else if (*g).done {
        return false;
    }
    loop {
        if (*g).entered {
            if (*g).k < (*g).end {
                if within(g) {
                    return true;
                }
                (*g).k++;
                continue;
            }
            var cell = (*g).cell;
            let more = next_cell(&cell, (*g).b);
            (*g).cell = cell;
            if !more {
                return false;
            }
        }
        (*g).entered = true;
        var l: u32;
        if (*g).walls {
            l = linear((*g).cell, wall_grid);
            (*g).q = query((*g).xi, (*g).cell, wall_grid);
        } else {
            l = linear((*g).cell, grid);
            (*g).q = query((*g).xi, (*g).cell, grid);
        }
        let run = column_run(l, (*g).levels, (*g).walls);
        (*g).k = run.x;
        (*g).end = run.y;
    }
    return false;
}

// The x coordinate of the cell of block coordinate x.
fn actual_x(x: u32, g: Grid) -> u32 {
    if g.periodic == 1u {
        return x % g.dims[0];
    }
    return x;
}

// The shift of the query to its image nearest the cell of block
// coordinate x (neighbours::CellList::for_each_image): +L past the lower
// end, -L past the upper, else none.
fn image_shift(x: u32, g: Grid) -> f64 {
    if g.periodic == 1u {
        if x < g.dims[0] {
            return g.period;
        }
        if x >= 2u * g.dims[0] {
            return -g.period;
        }
    }
    return 0.0;
}

// The query xi as seen from the cell of block coordinates `cell`.
fn query(xi: array<f64, 3>, cell: array<u32, 3>, g: Grid) -> array<f64, 3> {
    var q = xi;
    let shift = image_shift(cell[0], g);
    if shift != 0.0 {
        q[0] = xi[0] + shift;
    }
    return q;
}

// The linear index of block coordinates `cell` in the bucketed block of `g`.
fn linear(cell: array<u32, 3>, g: Grid) -> u32 {
    var index = 0u;
    for (var a = i32(D) - 1; a >= 0; a--) {
        var c = cell[a];
        if a == 0 {
            c = actual_x(c, g);
        }
        index = index * g.extent[a] + (c - g.first[a]);
    }
    return index;
}

// (a b) c of D x D matrices, row-major.
fn triple(a: array<f64, 9>, b: array<f64, 9>, c: array<f64, 9>) -> array<f64, 9> {
    var ab: array<f64, 9>;
    var abc: array<f64, 9>;
    for (var r = 0u; r < D; r++) {
        for (var k = 0u; k < D; k++) {
            var s = a[r * D] * b[k];
            for (var m = 1u; m < D; m++) {
                s = s + a[r * D + m] * b[m * D + k];
            }
            ab[r * D + k] = s;
        }
    }
    for (var r = 0u; r < D; r++) {
        for (var k = 0u; k < D; k++) {
            var s = ab[r * D] * c[k];
            for (var m = 1u; m < D; m++) {
                s = s + ab[r * D + m] * c[m * D + k];
            }
            abc[r * D + k] = s;
        }
    }
    return abc;
}

// Component of space::Sym3 holding entry (r, c).
fn sym_index(r: u32, c: u32) -> u32 {
    if r == c {
        return r;
    }
    return r + c + 2u;
}

// The in-plane stress entry (r, c) of particle i.
fn stress(i: u32, r: u32, c: u32) -> f64 {
    return sigma[i * 6u + sym_index(r, c)];
}

// The in-plane stress particle i shows its neighbours: with mu(I) its
// viscous stress added (physics::Model::add_viscous_stress).
fn side_stress(i: u32, r: u32, c: u32) -> f64 {
    if model.mu_i == 1u {
        return stress(i, r, c) + viscous[i * (D * D + 1u) + r * D + c];
    }
    return stress(i, r, c);
}

// The mirror M = I - 2 n n^T of a wall normal n (D x D, row-major).
fn mirror(n: array<f64, 3>) -> array<f64, 9> {
    var m: array<f64, 9>;
    for (var r = 0u; r < D; r++) {
        for (var c = 0u; c < D; c++) {
            m[r * D + c] = select(f64(0.0), f64(1.0), r == c) - n[r] * n[c] * 2.0;
        }
    }
    return m;
}

// The velocity of particle i's image across a wall particle of `condition`
// and normal n: reversed (no slip) or mirrored (boundary::images).
fn image_velocity(vi: array<f64, 3>, n: array<f64, 3>, condition: u32) -> array<f64, 3> {
    var vj: array<f64, 3>;
    if condition == NO_SLIP {
        for (var a = 0u; a < D; a++) {
            vj[a] = -vi[a];
        }
        return vj;
    }
    let m = mirror(n);
    for (var r = 0u; r < D; r++) {
        var s = m[r * D] * vi[0];
        for (var c = 1u; c < D; c++) {
            s = s + m[r * D + c] * vi[c];
        }
        vj[r] = s;
    }
    return vj;
}

// Whether every eigenvalue of the in-plane stress is <= 0 by Gershgorin
// (physics::compressed).
fn compressed(i: u32) -> bool {
    for (var r = 0u; r < D; r++) {
        var disc = stress(i, r, r);
        for (var c = 0u; c < D; c++) {
            if c != r {
                disc = disc + abs(stress(i, r, c));
            }
        }
        if disc > 0.0 {
            return false;
        }
    }
    return true;
}

// The artificial stress of Eq. 18 (physics::artificial_stress): the
// in-plane stress diagonalised by cyclic Jacobi rotations
// (space::symmetric_eigen), R_kk = -epsilon eta_k / rho^2 on eta_k > 0,
// rotated back.
@compute @workgroup_size(WORKGROUP)
fn artificial(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    var a: array<array<f64, 3>, 3>;
    var q: array<array<f64, 3>, 3>;
    var scale: f64 = 0.0;
    for (var r = 0u; r < D; r++) {
        for (var c = 0u; c < D; c++) {
            a[r][c] = stress(i, r, c);
            q[r][c] = select(f64(0.0), f64(1.0), r == c);
            scale = max(scale, abs(a[r][c]));
            art[i * D * D + r * D + c] = 0.0;
        }
    }
    has_art[i] = 0u;
    if model.art_epsilon == 0.0 || compressed(i) || scale == 0.0 {
        return;
    }
    for (var sweep = 0; sweep < 32; sweep++) {
        var off: f64 = 0.0;
        for (var p = 0u; p < D; p++) {
            for (var r = p + 1u; r < D; r++) {
                off = max(off, abs(a[p][r]));
            }
        }
        if off <= 2.220446049250313e-16 * 1e-3 * scale {
            break;
        }
        for (var p = 0u; p < D; p++) {
            for (var r = p + 1u; r < D; r++) {
                let apr = a[p][r];
                if apr == 0.0 {
                    continue;
                }
                let theta = (a[r][r] - a[p][p]) / (2.0 * apr);
                var t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
                if theta == 0.0 {
                    t = 1.0;
                }
                let cs = 1.0 / sqrt(t * t + 1.0);
                let sn = t * cs;
                for (var k = 0u; k < D; k++) {
                    let akp = a[k][p];
                    let akr = a[k][r];
                    a[k][p] = cs * akp - sn * akr;
                    a[k][r] = sn * akp + cs * akr;
                }
                for (var k = 0u; k < D; k++) {
                    let apk = a[p][k];
                    let ark = a[r][k];
                    a[p][k] = cs * apk - sn * ark;
                    a[r][k] = sn * apk + cs * ark;
                }
                for (var k = 0u; k < D; k++) {
                    let qkp = q[k][p];
                    let qkr = q[k][r];
                    q[k][p] = cs * qkp - sn * qkr;
                    q[k][r] = sn * qkp + cs * qkr;
                }
            }
        }
    }
    let rho_i = rho[i];
    var any = false;
    for (var r = 0u; r < D; r++) {
        for (var c = 0u; c < D; c++) {
            var sum: f64 = 0.0;
            for (var k = 0u; k < D; k++) {
                let eta = a[k][k];
                if eta > 0.0 {
                    sum = sum + q[r][k] * (-model.art_epsilon * eta / (rho_i * rho_i)) * q[c][k];
                }
            }
            art[i * D * D + r * D + c] = sum;
            any = any || sum != 0.0;
        }
    }
    has_art[i] = select(0u, 1u, any);
}

// mu(I): particle i's velocity gradient over its soil neighbours and the
// images of its wall neighbours, L_i = -sum_j V_j v_ij (x) grad_i W_ij
// (physics::Model::add_viscous_stress, its GradientSum).
@compute @workgroup_size(WORKGROUP)
fn velocity_gradient(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= grid.n {
        return;
    }
    let i = sorted[id.x];
    var xi: array<f64, 3>;
    var vi: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        xi[a] = x[i * D + a];
        vi[a] = v[i * D + a];
    }
    var grad_v: array<f64, 9>;
    var g = gather(i, xi, false);
    while gather_next(&g) {
        let j = g.j;
        let xij = g.xij;
        let r2 = g.r2;
        let r = sqrt(r2);
        let dw = kernel_dw(model.kernel, r);
        let volume_j = mass[j] / rho[j];
        for (var a = 0u; a < D; a++) {
            let vij = vi[a] - v[j * D + a];
            for (var c = 0u; c < D; c++) {
                grad_v[a * D + c] = grad_v[a * D + c] + (-(vij * volume_j)) * (xij[c] * (dw / r));
            }
        }
    }
    var wg = gather(i, xi, true);
    while gather_next(&wg) {
        let w = wg.j;
        let xij = wg.xij;
        let r2 = wg.r2;
        var n: array<f64, 3>;
        for (var a = 0u; a < D; a++) {
            n[a] = wall_normal[w * D + a];
        }
        let vj = image_velocity(vi, n, wall_condition[w]);
        let r = sqrt(r2);
        let dw = kernel_dw(model.kernel, r);
        for (var a = 0u; a < D; a++) {
            let vij = vi[a] - vj[a];
            for (var c = 0u; c < D; c++) {
                grad_v[a * D + c] = grad_v[a * D + c] + (-(vij * model.wall_volume)) * (xij[c] * (dw / r));
            }
        }
    }
    for (var c = 0u; c < D * D; c++) {
        gradient[i * D * D + c] = grad_v[c];
    }
}

// mu(I): particle i's viscous stress 2 eta D' and eta/rho
// (material::MuI::viscous_stress), zero without compression or rheology.
@compute @workgroup_size(WORKGROUP)
fn viscous_stress(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= grid.n {
        return;
    }
    let out = i * (D * D + 1u);
    for (var c = 0u; c <= D * D; c++) {
        viscous[out + c] = 0.0;
    }
    let m = material[i] * 8u;
    let p = -(sigma[i * 6u] + sigma[i * 6u + 1u] + sigma[i * 6u + 2u]) / 3.0;
    if rheology[m] == 0.0 || p <= 0.0 {
        return;
    }
    let mu_s = rheology[m + 1u];
    let mu_2 = rheology[m + 2u];
    let i0 = rheology[m + 3u];
    let d = rheology[m + 4u];
    let rho_s = rheology[m + 5u];
    let cap = rheology[m + 6u];
    var l: array<f64, 9>;
    for (var r = 0u; r < D; r++) {
        for (var c = 0u; c < D; c++) {
            l[r * 3u + c] = gradient[i * D * D + r * D + c];
        }
    }
    var dev: array<f64, 9>;
    for (var r = 0u; r < 3u; r++) {
        for (var c = 0u; c < 3u; c++) {
            dev[r * 3u + c] = (l[r * 3u + c] + l[c * 3u + r]) * 0.5;
        }
    }
    let tr = dev[0] + dev[4] + dev[8];
    var dd: f64 = 0.0;
    for (var c = 0u; c < 3u; c++) {
        dev[c * 4u] = dev[c * 4u] - tr / 3.0;
    }
    for (var c = 0u; c < 3u; c++) {
        for (var r = 0u; r < 3u; r++) {
            dd = dd + dev[r * 3u + c] * dev[r * 3u + c];
        }
    }
    let rate = sqrt(2.0 * dd);
    var inertial: f64 = 0.0;
    if p > 0.0 && rate > 0.0 {
        inertial = rate * d * sqrt(rho_s / p);
    }
    let eta = min((mu_2 - mu_s) * d * sqrt(rho_s * p) / (inertial + i0), cap);
    for (var r = 0u; r < D; r++) {
        for (var c = 0u; c < D; c++) {
            viscous[out + r * D + c] = dev[r * 3u + c] * (2.0 * eta);
        }
    }
    viscous[out + D * D] = eta / rho[i];
}

// Particle i's sums over its soil neighbours j (0 < r_ij < 2h), then over
// the images of its wall neighbours (physics::Model::rates):
// drho_i/dt = sum_j m_j v_ij . grad_i W_ij,
// L_i = -sum_j V_j v_ij (x) grad_i W_ij,
// dv_i/dt = sum_j m_j f_ij + g, f_ij = [(sigma_i + sigma_j)/(rho_i rho_j)
// - Pi_ij I + F_ij^n (R_i + R_j)] grad_i W_ij.
@compute @workgroup_size(WORKGROUP)
fn sums(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= grid.n {
        return;
    }
    let i = sorted[id.x];
    let mi = material[i];
    let rho_i = rho[i];
    let art_i = has_art[i] != 0u;
    var xi: array<f64, 3>;
    var vi: array<f64, 3>;
    var si: array<f64, 9>;
    var ri: array<f64, 9>;
    for (var a = 0u; a < D; a++) {
        xi[a] = x[i * D + a];
        vi[a] = v[i * D + a];
        for (var c = 0u; c < D; c++) {
            si[a * D + c] = side_stress(i, a, c);
            ri[a * D + c] = art[i * D * D + a * D + c];
        }
    }
    var drho: f64 = 0.0;
    var grad_v: array<f64, 9>;
    var acc: array<f64, 3>;
    var neighbours = 0u;
    var g = gather(i, xi, false);
    while gather_next(&g) {
        let j = g.j;
        let xij = g.xij;
        let r2 = g.r2;
        let r = sqrt(r2);
        let dw = kernel_dw(model.kernel, r);
        var grad: array<f64, 3>;
        var vij: array<f64, 3>;
        var vx: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            grad[a] = xij[a] * (dw / r);
            vij[a] = vi[a] - v[j * D + a];
            vx = vx + vij[a] * xij[a];
        }
        let rho_j = rho[j];
        let volume_j = mass[j] / rho_j;
        let pair = (mi * model.materials + material[j]) * 2u;
        let inv_rho2 = 1.0 / (rho_i * rho_j);
        var pi: f64 = 0.0;
        if model.constant_viscosity == 1u || vx < 0.0 {
            pi = pi + pairs[pair] * vx / ((r2 + model.softening) * (rho_i + rho_j));
        }
        if model.riemann == 2u || (model.riemann == 1u && vx > 0.0) {
            let c = pairs[pair + 1u];
            let u = vx / r;
            let p = -(0.5 * (rho_i + rho_j)) * c * u * min(model.riemann_limiter * abs(u) / c, 1.0);
            pi = pi + p * inv_rho2;
        }
        let art_pair = art_i || has_art[j] != 0u;
        var fw: f64 = 0.0;
        if art_pair {
            fw = pow_f64(kernel_w(model.kernel, r) * model.inv_w_dx, model.art_n);
        }
        let m_j = rho_j * volume_j;
        var dot: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            var f = (si[a * D] + side_stress(j, a, 0u)) * grad[0];
            for (var c = 1u; c < D; c++) {
                f = f + (si[a * D + c] + side_stress(j, a, c)) * grad[c];
            }
            f = f * inv_rho2 - grad[a] * pi;
            if art_pair {
                var s: f64 = 0.0;
                for (var c = 0u; c < D; c++) {
                    s = s + (ri[a * D + c] + art[j * D * D + a * D + c]) * grad[c];
                }
                f = f + s * fw;
            }
            acc[a] = acc[a] + f * m_j;
            dot = dot + vij[a] * grad[a];
            for (var c = 0u; c < D; c++) {
                grad_v[a * D + c] = grad_v[a * D + c] + (-(vij[a] * volume_j)) * grad[c];
            }
        }
        drho = drho + m_j * dot;
        neighbours++;
    }

    // The wall images (boundary::images, physics::Model::wall_pair): the
    // image of i across each wall particle w, its density and material
    // i's, its volume the walls', its velocity reversed (no slip) or
    // mirrored by M = I - 2 n n^T with its stress and artificial stress
    // (free slip, friction).
    let soil_acc = acc;
    var friction_normal: array<f64, 3>;
    var basal: f64 = 0.0;
    let vw = model.wall_volume;
    var wg = gather(i, xi, true);
    while gather_next(&wg) {
        let w = wg.j;
        let xij = wg.xij;
        let r2 = wg.r2;
        var n: array<f64, 3>;
        for (var a = 0u; a < D; a++) {
            n[a] = wall_normal[w * D + a];
        }
        let condition = wall_condition[w];
        let vj = image_velocity(vi, n, condition);
        var sj = si;
        var rj = ri;
        if condition != NO_SLIP {
            if condition == FRICTION {
                for (var a = 0u; a < D; a++) {
                    friction_normal[a] = friction_normal[a] + n[a];
                }
            }
            let m = mirror(n);
            let full = triple(m, si, m);
            for (var r = 0u; r < D; r++) {
                for (var c = 0u; c < D; c++) {
                    sj[r * D + c] = full[min(r, c) * D + max(r, c)];
                }
            }
            if art_i {
                rj = triple(m, ri, m);
            }
        }
        let r = sqrt(r2);
        let dw = kernel_dw(model.kernel, r);
        var grad: array<f64, 3>;
        var vij: array<f64, 3>;
        var vx: f64 = 0.0;
        var gx: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            grad[a] = xij[a] * (dw / r);
            vij[a] = vi[a] - vj[a];
            vx = vx + vij[a] * xij[a];
            gx = gx + model.gravity[a] * xij[a];
        }
        var p: f64 = 0.0;
        if model.hydrostatic == 1u {
            p = rho_i * max(-gx, 0.0);
        }
        var pi: f64 = 0.0;
        if model.wall_viscosity == 1u && (model.constant_viscosity == 1u || vx < 0.0) {
            let pair = (mi * model.materials + mi) * 2u;
            pi = pairs[pair] * vx / ((r2 + model.softening) * (rho_i + rho_i));
        }
        var fw: f64 = 0.0;
        if art_i {
            fw = pow_f64(kernel_w(model.kernel, r) * model.inv_w_dx, model.art_n);
        }
        let m_j = rho_i * vw;
        var dot: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            var f: f64 = 0.0;
            for (var c = 0u; c < D; c++) {
                var s = si[a * D + c] + sj[a * D + c];
                if a == c {
                    s = s - p;
                }
                f = select(f + s * grad[c], s * grad[c], c == 0u);
            }
            f = f / (rho_i * rho_i);
            if model.wall_viscosity == 1u {
                f = f - grad[a] * pi;
            }
            if art_i {
                var s: f64 = 0.0;
                for (var c = 0u; c < D; c++) {
                    s = s + (ri[a * D + c] + rj[a * D + c]) * grad[c];
                }
                f = f + s * fw;
            }
            acc[a] = acc[a] + f * m_j;
            dot = dot + vij[a] * grad[a];
            for (var c = 0u; c < D; c++) {
                grad_v[a * D + c] = grad_v[a * D + c] + (-(vij[a] * vw)) * grad[c];
            }
        }
        drho = drho + m_j * dot;
        var gn: f64 = 0.0;
        var un: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            gn = gn + grad[a] * n[a];
            un = un + vi[a] * n[a];
        }
        if model.basal_share == 1u && condition == FRICTION {
            basal = basal - 2.0 * vw * gn;
        }
        // The wall's pressure jump along n (boundary::wall_jump).
        let u = 2.0 * un;
        if model.riemann == 2u || (model.riemann == 1u && u > 0.0) {
            let cs = pairs[(mi * model.materials + mi) * 2u + 1u];
            let pj = -rho_i * cs * u * min(model.riemann_wall_limiter * abs(u) / cs, 1.0);
            for (var a = 0u; a < D; a++) {
                acc[a] = acc[a] + n[a] * (-vw * pj * dw / rho_i);
            }
        }
    }
    if model.friction == 1u {
        // The push N n (boundary::friction::push) and the basal share.
        var norm2: f64 = 0.0;
        for (var a = 0u; a < D; a++) {
            norm2 = norm2 + friction_normal[a] * friction_normal[a];
        }
        let norm = sqrt(norm2);
        var along: f64 = 0.0;
        var unit: array<f64, 3>;
        if norm > 0.0 {
            for (var a = 0u; a < D; a++) {
                unit[a] = friction_normal[a] / norm;
                along = along + (acc[a] - soil_acc[a]) * unit[a];
            }
        }
        let out = i * (D + 1u);
        for (var a = 0u; a < D; a++) {
            contact[out + a] = unit[a] * max(along, 0.0);
        }
        contact[out + D] = basal;
    }
    let out = i * STRIDE;
    rate[out] = drho;
    for (var c = 0u; c < D * D; c++) {
        rate[out + 1u + c] = grad_v[c];
    }
    for (var a = 0u; a < D; a++) {
        rate[out + 1u + D * D + a] = acc[a] + model.gravity[a];
    }
    rate[out + 1u + D * D + D] = f64(neighbours);
}
