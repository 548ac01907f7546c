// The time step on the device (gpu::step): the stable time step's
// reduction, the midpoint scheme's two sub-steps (the half step's rates
// predicted from the last two evaluations, integrator::Predictor) with the
// Drucker-Prager stress update and basal friction (integrator::advance),
// the tank's contact (contact::tank) or a field's terrain contact
// (contact::terrain) and the check of the new state
// (integrator::Integrator::check). State A is the step's start y_n, state
// B the half step, then the next step.

// `Step` is declared from the host's struct (`layout`).

@group(0) @binding(0) var<storage, read_write> step: Step;
// Per material (material::DruckerPrager, gpu::step::material_table):
// density, bulk, shear, alpha_phi, alpha_psi, k_c, sound speed, then a
// velocity-weakening friction's: whether it has one, its law's code and
// four parameters, its pore pressure ratio, the cone's fit (0 plane strain,
// 1 plane strain non-associated, 2 compression cone), the cohesion and
// sin(psi); 0 to the stride.
@group(0) @binding(1) var<storage, read_write> materials: array<f64>;
@group(0) @binding(2) var<storage, read_write> material: array<u32>;
// The rates (gpu::rates) and the contacts of the last evaluation.
@group(0) @binding(3) var<storage, read_write> rate: array<f64>;
@group(0) @binding(4) var<storage, read_write> contact: array<f64>;
@group(0) @binding(5) var<storage, read_write> x_a: array<f64>;
@group(0) @binding(6) var<storage, read_write> v_a: array<f64>;
@group(0) @binding(7) var<storage, read_write> rho_a: array<f64>;
@group(0) @binding(8) var<storage, read_write> sigma_a: array<f64>;
@group(0) @binding(9) var<storage, read_write> adps_a: array<f64>;
@group(0) @binding(10) var<storage, read_write> load_a: array<f64>;
@group(0) @binding(11) var<storage, read_write> x_b: array<f64>;
@group(0) @binding(12) var<storage, read_write> v_b: array<f64>;
@group(0) @binding(13) var<storage, read_write> rho_b: array<f64>;
@group(0) @binding(14) var<storage, read_write> sigma_b: array<f64>;
@group(0) @binding(15) var<storage, read_write> adps_b: array<f64>;
@group(0) @binding(16) var<storage, read_write> load_b: array<f64>;
// Each particle's time step, then each workgroup's least; the step's.
@group(0) @binding(17) var<storage, read_write> dt_part: array<f64>;
@group(0) @binding(18) var<storage, read_write> dt_min: array<f64>;
// The first particle whose new state is bad (u32 max: none).
@group(0) @binding(19) var<storage, read_write> bad: atomic<u32>;
// What the host reads back: dt, the time the clock lands on (-1: none),
// the first bad particle.
@group(0) @binding(20) var<storage, read_write> result: array<f64, 3>;
// mu(I): each particle's viscous stress and kinematic viscosity (gpu::rates).
@group(0) @binding(21) var<storage, read_write> viscous: array<f64>;
// The ground: a field case's bed, the bed's share, the law over the map
// (gpu::terrain, shaders/terrain.wgsl).
@group(0) @binding(22) var<storage, read_write> terrain: array<f64>;
// The rates of the evaluation before the last (the half step's prediction).
@group(0) @binding(23) var<storage, read_write> older: array<f64>;

const STRIDE: u32 = 2u + D * D + D;
const MATERIAL: u32 = 24u;

fn norm(v: array<f64, 3>) -> f64 {
    var s: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        s = s + v[a] * v[a];
    }
    return sqrt(s);
}

fn acc_of(i: u32) -> array<f64, 3> {
    var acc: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        acc[a] = rate[i * STRIDE + 1u + D * D + a];
    }
    return acc;
}

// dt_i = min(C h/(c_s + |v_i|), C_f sqrt(h/|a_i|)), with mu(I) also
// 0.125 h^2/(nu_i + nu_max), whose least is the CPU's 0.125 h^2/(max nu_i +
// nu_max) (Integrator::stable_dt): rounding keeps the order.
@compute @workgroup_size(WORKGROUP)
fn time_step(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= step.n {
        return;
    }
    let c = materials[material[i] * MATERIAL + 6u];
    var v: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        v[a] = v_a[i * D + a];
    }
    let by_speed = step.cfl * step.h / (c + norm(v));
    let acc = norm(acc_of(i));
    var dt = by_speed;
    if acc > 0.0 {
        dt = min(dt, step.force_factor * sqrt(step.h / acc));
    }
    if step.mu_i == 1u {
        let nu = viscous[i * (D * D + 1u) + D * D];
        dt = min(dt, 0.125 * step.h * step.h / (nu + step.nu_constant));
    }
    dt_part[i] = dt;
}

var<workgroup> least: array<f64, WORKGROUP>;

// Each workgroup's least time step.
@compute @workgroup_size(WORKGROUP)
fn reduce_time_step(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_id) local: vec3<u32>,
    @builtin(workgroup_id) group: vec3<u32>,
) {
    var dt = step.viscous_dt;
    if id.x < step.n {
        dt = dt_part[id.x];
    }
    least[local.x] = dt;
    workgroupBarrier();
    for (var half = WORKGROUP / 2u; half > 0u; half = half / 2u) {
        if local.x < half {
            least[local.x] = min(least[local.x], least[local.x + half]);
        }
        workgroupBarrier();
    }
    if local.x == 0u {
        dt_min[1u + group.x] = least[0];
    }
}

// The step's time step (Integrator::step_until): the least, shortened to
// land the clock on the first of the next stage's time and the limit that
// it reaches; with the load's decay over each sub-step.
@compute @workgroup_size(1)
fn final_time_step() {
    let groups = (step.n + WORKGROUP - 1u) / WORKGROUP;
    var dt = step.viscous_dt;
    for (var g = 0u; g < groups; g++) {
        dt = min(dt, dt_min[1u + g]);
    }
    var lands: f64 = -1.0;
    let times = array<f64, 2>(step.next_stage, step.limit);
    for (var k = 0u; k < 2u; k++) {
        let t = times[k];
        if t > step.time && t - step.time <= dt {
            dt = t - step.time;
            lands = t;
        }
    }
    dt = max(dt, 2.2250738585072014e-308);
    step.dt = dt;
    step.keep_half = exp_f64(-0.5 * dt / step.stage_time);
    step.keep_full = exp_f64(-dt / step.stage_time);
    result[0] = dt;
    result[1] = lands;
    atomicStore(&bad, 4294967295u);
}

// The first step's normal loads: the walls' push (Integrator::start_loads).
@compute @workgroup_size(WORKGROUP)
fn start_loads(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= step.n {
        return;
    }
    var push: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        push[a] = contact[i * (D + 1u) + a];
    }
    load_a[2u * i] = norm(push);
    load_a[2u * i + 1u] = norm(push);
}

// A symmetric 3x3 tensor from its six components (space::Sym3).
fn tensor(s: array<f64, 6>) -> mat3x3<f64> {
    return mat3x3<f64>(
        vec3<f64>(s[0], s[3], s[4]),
        vec3<f64>(s[3], s[1], s[5]),
        vec3<f64>(s[4], s[5], s[2]),
    );
}

// m[r][c] of a matrix stored by columns.
fn at(m: mat3x3<f64>, r: u32, c: u32) -> f64 {
    return m[c][r];
}

// (r, c) of the product a b, summed in k order (as nalgebra does).
fn product(a: mat3x3<f64>, b: mat3x3<f64>) -> mat3x3<f64> {
    var p: mat3x3<f64>;
    for (var c = 0u; c < 3u; c++) {
        for (var r = 0u; r < 3u; r++) {
            var s = at(a, r, 0u) * at(b, 0u, c);
            for (var k = 1u; k < 3u; k++) {
                s = s + at(a, r, k) * at(b, k, c);
            }
            p[c][r] = s;
        }
    }
    return p;
}

fn trace(m: mat3x3<f64>) -> f64 {
    return m[0][0] + m[1][1] + m[2][2];
}

// s:t, summed by columns (nalgebra's dot).
fn ddot(s: mat3x3<f64>, t: mat3x3<f64>) -> f64 {
    var sum: f64 = 0.0;
    for (var c = 0u; c < 3u; c++) {
        for (var r = 0u; r < 3u; r++) {
            sum = sum + s[c][r] * t[c][r];
        }
    }
    return sum;
}

fn identity() -> mat3x3<f64> {
    return mat3x3<f64>(vec3<f64>(1.0, 0.0, 0.0), vec3<f64>(0.0, 1.0, 0.0), vec3<f64>(0.0, 0.0, 1.0));
}

// The deviator and sqrt(J2) (material::invariants).
struct Invariants {
    i1: f64,
    s: mat3x3<f64>,
    sqrt_j2: f64,
}

fn invariants(sigma: mat3x3<f64>) -> Invariants {
    var inv: Invariants;
    inv.i1 = trace(sigma);
    inv.s = sigma - identity() * (inv.i1 / 3.0);
    inv.sqrt_j2 = sqrt(max(0.5 * ddot(inv.s, inv.s), 0.0));
    return inv;
}

// The stress rate and plastic multiplier rate (DruckerPrager::stress_rate):
// dsigma/dt = omega sigma - sigma omega + 2G e + K tr(eps) I
//             - lambda_dot (3 alpha_psi K I + G/sqrt(J2) s).
struct StressRate {
    rate: mat3x3<f64>,
    lambda_dot: f64,
}

// The yield cone alpha_phi, k_c of material m for a particle at `speed`
// (DruckerPrager::at_speed): the material's own, or with a
// velocity-weakening friction the cone of tan(phi) = mu(speed)
// (DpFit::constants with sin and cos of phi from its tangent).
fn cone(m: u32, speed: f64) -> vec2<f64> {
    let t = m * MATERIAL;
    if materials[t + 7u] == 0.0 {
        return vec2<f64>(materials[t + 3u], materials[t + 5u]);
    }
    var p: array<f64, 4>;
    for (var k = 0u; k < 4u; k++) {
        p[k] = materials[t + 9u + k];
    }
    let mu = effective_mu(u32(materials[t + 8u]), p, materials[t + 13u], speed);
    let c = materials[t + 15u];
    let sin_phi = mu / sqrt(1.0 + mu * mu);
    let cos_phi = 1.0 / sqrt(1.0 + mu * mu);
    let fit = materials[t + 14u];
    if fit == 0.0 {
        let d = sqrt(9.0 + 12.0 * mu * mu);
        return vec2<f64>(mu / d, 3.0 * c / d);
    }
    if fit == 1.0 {
        let sin_psi = materials[t + 16u];
        let s = sqrt(9.0 + 3.0 * sin_psi * sin_psi);
        let d = 3.0 + sin_phi * sin_psi;
        return vec2<f64>(sin_phi * s / (3.0 * d), c * cos_phi * s / d);
    }
    if fit == 2.0 {
        let d = sqrt(3.0) * (3.0 - sin_phi);
        return vec2<f64>(2.0 * sin_phi / d, 6.0 * c * cos_phi / d);
    }
    // A fit the device does not know (gpu::codes::fit_code): NaN, and the
    // step stops with a diagnosis.
    let zero = speed - speed;
    return vec2<f64>(zero / zero, zero / zero);
}

fn stress_rate(m: u32, sigma: mat3x3<f64>, l: mat3x3<f64>, cone: vec2<f64>) -> StressRate {
    let bulk = materials[m * MATERIAL + 1u];
    let shear = materials[m * MATERIAL + 2u];
    let alpha_phi = cone.x;
    let alpha_psi = materials[m * MATERIAL + 4u];
    let k_c = cone.y;
    let eps = (l + transpose(l)) * 0.5;
    let omega = (l - transpose(l)) * 0.5;
    let tr = trace(eps);
    let e = eps - identity() * (tr / 3.0);
    var out: StressRate;
    out.rate = product(omega, sigma) - product(sigma, omega) + e * (2.0 * shear) + identity() * (bulk * tr);
    let inv = invariants(sigma);
    let f = inv.sqrt_j2 + alpha_phi * inv.i1 - k_c;
    let scale = alpha_phi * abs(inv.i1) + k_c;
    out.lambda_dot = 0.0;
    if inv.sqrt_j2 > 0.0 && f >= -1e-8 * scale {
        let g_over = shear / inv.sqrt_j2;
        let num = 3.0 * alpha_phi * bulk * tr + g_over * ddot(inv.s, eps);
        let den = 27.0 * alpha_phi * bulk * alpha_psi + shear;
        out.lambda_dot = max(num / den, 0.0);
        out.rate = out.rate - (identity() * (3.0 * alpha_psi * bulk) + inv.s * g_over) * out.lambda_dot;
    }
    return out;
}

// The stress returned to the admissible region (DruckerPrager::admissible):
// tension cracking beyond the apex, then the return to the yield surface.
fn admissible(trial: mat3x3<f64>, cone: vec2<f64>) -> mat3x3<f64> {
    let alpha_phi = cone.x;
    let k_c = cone.y;
    var sigma = trial;
    let i1 = trace(sigma);
    if alpha_phi > 0.0 && -alpha_phi * i1 + k_c < 0.0 {
        let target_i1 = k_c / alpha_phi;
        sigma = sigma - identity() * ((i1 - target_i1) / 3.0);
    }
    let inv = invariants(sigma);
    let limit = -alpha_phi * inv.i1 + k_c;
    if inv.sqrt_j2 > limit {
        var r: f64 = 0.0;
        if inv.sqrt_j2 > 0.0 {
            r = limit / inv.sqrt_j2;
        }
        sigma = inv.s * r + identity() * (inv.i1 / 3.0);
    }
    return sigma;
}

// The friction coefficient of law `law` (gpu::codes::law_code) with
// parameters p at sliding speed u, times (1 - r_u)
// (FrictionLaw::effective_mu).
fn effective_mu(law: u32, p: array<f64, 4>, r_u: f64, u: f64) -> f64 {
    var mu: f64 = 0.0;
    if law == 1u || law == 4u {
        mu = p[0];
    } else if law == 2u {
        mu = (p[0] - p[1]) / (1.0 + u / p[2]) + p[1];
    } else if law == 3u {
        mu = 0.13 + 0.6 * exp_f64(-4.72 * max(u, 0.15));
    } else {
        // A law the device does not know: the run stops at once (check).
        let zero = step.dt - step.dt;
        mu = zero / zero;
    }
    return (1.0 - r_u) * mu;
}

// The velocity after friction of `law` over dt from a push N n on a
// particle of density rho with bed share `basal` (FrictionLaw::slide).
fn slide(law: Law, v: array<f64, 3>, push: array<f64, 3>, basal: f64, rho: f64, dt: f64) -> array<f64, 3> {
    let n_push = norm(push);
    if n_push == 0.0 {
        return v;
    }
    var n: array<f64, 3>;
    var nv: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        n[a] = push[a] / n_push;
        nv = nv + n[a] * v[a];
    }
    var vt: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        vt[a] = v[a] - n[a] * nv;
    }
    let u = norm(vt);
    if u == 0.0 {
        return v;
    }
    var turbulent: f64 = 0.0;
    var min_shear: f64 = 0.0;
    if law.code == 4u {
        turbulent = 9.81 * u * u / law.p[1];
        min_shear = law.p[2];
    }
    var stop = effective_mu(law.code, law.p, law.r_u, u) * n_push;
    if min_shear > 0.0 {
        stop = stop + min_shear * basal / rho;
    }
    var keep = max(1.0 - stop * dt / u, 0.0);
    if turbulent > 0.0 {
        keep = keep / (1.0 + dt * turbulent / u * keep * basal);
    }
    var out: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        out[a] = v[a] - vt[a] * (1.0 - keep);
    }
    return out;
}

// Entry k of the rates a sub-step takes: the last evaluation's, or for the
// half step those extrapolated from the two last, (1 + c) newer - c older
// (Rate::extrapolated; c = 0: one evaluation).
fn rate_of(k: u32, full: bool) -> f64 {
    if full || step.predict == 0.0 {
        return rate[k];
    }
    return (1.0 + step.predict) * rate[k] - step.predict * older[k];
}

// One sub-step from state A into state B (integrator::advance): the load
// relaxed toward the push, the velocity with basal friction, the position,
// the density with its floor, the stress with the rate evaluated at A
// (half) or B (full) and returned to the admissible region, the plastic
// strain.
fn advance(i: u32, full: bool) {
    var dt = step.dt;
    var keep_load = step.keep_full;
    if !full {
        dt = 0.5 * dt;
        keep_load = step.keep_half;
    }
    let m = material[i];
    let r = i * STRIDE;
    var l = mat3x3<f64>();
    for (var a = 0u; a < D; a++) {
        for (var c = 0u; c < D; c++) {
            l[c][a] = rate_of(r + 1u + a * D + c, full);
        }
    }
    var s_from: array<f64, 6>;
    var s_at: array<f64, 6>;
    for (var k = 0u; k < 6u; k++) {
        s_from[k] = sigma_a[i * 6u + k];
        s_at[k] = select(s_from[k], sigma_b[i * 6u + k], full);
    }
    var v_from: array<f64, 3>;
    var v_new: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        v_from[a] = v_a[i * D + a];
        v_new[a] = v_from[a] + rate_of(r + 1u + D * D + a, full) * dt;
    }
    var ds: StressRate;
    let neighbours = rate[r + 1u + D * D + D];
    if step.relax_isolated == 1u && neighbours == 0.0 {
        ds.rate = tensor(s_at) * (-materials[m * MATERIAL + 6u] / step.h);
        ds.lambda_dot = 0.0;
    } else {
        var v_at: array<f64, 3>;
        for (var a = 0u; a < D; a++) {
            v_at[a] = select(v_from[a], v_b[i * D + a], full);
        }
        ds = stress_rate(m, tensor(s_at), l, cone(m, norm(v_at)));
    }
    if step.contacts == 1u {
        var push: array<f64, 3>;
        for (var a = 0u; a < D; a++) {
            push[a] = contact[i * (D + 1u) + a];
        }
        let p = norm(push);
        // boundary::friction::relax_load and acting_load: two relaxations,
        // the load acting their extrapolation.
        let once = p + (load_a[2u * i] - p) * keep_load;
        let twice = once + (load_a[2u * i + 1u] - once) * keep_load;
        load_b[2u * i] = once;
        load_b[2u * i + 1u] = twice;
        let load = max(2.0 * once - twice, 0.0);
        if step.law != 0u && p > 0.0 {
            // boundary::friction::loaded: N n with the acting load.
            var loaded: array<f64, 3>;
            for (var a = 0u; a < D; a++) {
                loaded[a] = push[a] * (load / p);
            }
            let ln = norm(loaded);
            if ln > 0.0 {
                var x: array<f64, 3>;
                for (var a = 0u; a < D; a++) {
                    x[a] = x_a[i * D + a];
                }
                var basal: f64 = 0.0;
                let c = contact[i * (D + 1u) + D];
                if has_share() && c > 0.0 {
                    var n: array<f64, 3>;
                    for (var a = 0u; a < D; a++) {
                        n[a] = loaded[a] / ln;
                    }
                    basal = c / share_at(n);
                }
                v_new = slide(law_at(x), v_new, loaded, basal, rho_a[i], dt);
            }
        }
    }
    for (var a = 0u; a < D; a++) {
        if full {
            x_b[i * D + a] = x_a[i * D + a] + (v_from[a] + v_new[a]) * (0.5 * dt);
        } else {
            x_b[i * D + a] = x_a[i * D + a] + v_from[a] * dt;
        }
        v_b[i * D + a] = v_new[a];
    }
    if step.periodic == 1u {
        // rem_euclid into [0, L), exactly as the CPU's for |x| < 2L (a step
        // moves a particle far less than a period).
        let x = x_b[i * D];
        if x >= step.period {
            x_b[i * D] = x - step.period;
        } else if x < 0.0 {
            x_b[i * D] = x + step.period;
        }
    }
    let density = materials[m * MATERIAL];
    rho_b[i] = max(rho_a[i] + rate_of(r, full) * dt, step.min_density_ratio * density);
    var trial: array<f64, 6>;
    let d = ds.rate;
    let upper = array<f64, 6>(d[0][0], d[1][1], d[2][2], d[1][0], d[2][0], d[2][1]);
    for (var k = 0u; k < 6u; k++) {
        trial[k] = s_from[k] + dt * upper[k];
    }
    let sigma = admissible(tensor(trial), cone(m, norm(v_new)));
    let out = array<f64, 6>(sigma[0][0], sigma[1][1], sigma[2][2], sigma[1][0], sigma[2][0], sigma[2][1]);
    for (var k = 0u; k < 6u; k++) {
        sigma_b[i * 6u + k] = out[k];
    }
    if full {
        adps_b[i] = adps_a[i] + ds.lambda_dot * dt * (1.0 / sqrt(3.0));
    } else {
        adps_b[i] = adps_a[i];
    }
}

@compute @workgroup_size(WORKGROUP)
fn half_step(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < step.n {
        advance(id.x, false);
    }
}

@compute @workgroup_size(WORKGROUP)
fn full_step(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < step.n {
        advance(id.x, true);
    }
}

// A particle more than half a spacing through a tank wall put back at that
// depth and caught by the wall's rule (contact::tank).
@compute @workgroup_size(WORKGROUP)
fn tank_contact(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= step.n || step.tank == 0u {
        return;
    }
    let catches = step.catches;
    for (var a = 0u; a < D; a++) {
        if a == 0u && step.periodic == 1u {
            continue;
        }
        let lo = -0.5 * step.dx;
        let hi = step.interior[a] + 0.5 * step.dx;
        var inward: f64 = 0.0;
        if x_b[i * D + a] < lo {
            x_b[i * D + a] = lo;
            inward = 1.0;
        } else if x_b[i * D + a] > hi && a != D - 1u {
            x_b[i * D + a] = hi;
            inward = -1.0;
        } else {
            continue;
        }
        let vn = v_b[i * D + a] * inward;
        if vn >= 0.0 {
            continue;
        }
        var v: array<f64, 3>;
        var n: array<f64, 3>;
        for (var b = 0u; b < D; b++) {
            v[b] = v_b[i * D + b];
        }
        n[a] = inward;
        v[a] = v[a] - n[a] * vn;
        if catches[a] == 1u {
            var push: array<f64, 3>;
            push[a] = n[a] * -vn;
            v = slide(case_law(), v, push, 0.0, 1.0, 1.0);
        } else if catches[a] == 2u {
            v = array<f64, 3>(0.0, 0.0, 0.0);
        }
        for (var b = 0u; b < D; b++) {
            v_b[i * D + b] = v[b];
        }
    }
}

// A particle more than half a spacing under the terrain's bed put back at
// that depth, its velocity into the ground taken out and, with a basal
// law, the Coulomb impulse that goes with it (contact::terrain).
@compute @workgroup_size(WORKGROUP)
fn terrain_contact(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= step.n || step.terrain_contact == 0u {
        return;
    }
    let up = D - 1u;
    var x: array<f64, 3>;
    var v: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        x[a] = x_b[i * D + a];
        v[a] = v_b[i * D + a];
    }
    let height = bed_at(x);
    if !height.ok {
        return;
    }
    let lowest = height.v - 0.5 * step.dx;
    if x[up] >= lowest {
        return;
    }
    x[up] = lowest;
    x_b[i * D + up] = lowest;
    let n = bed_normal(x, height.v);
    var vn: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        vn = vn + v[a] * n[a];
    }
    if vn >= 0.0 {
        return;
    }
    var push: array<f64, 3>;
    for (var a = 0u; a < D; a++) {
        v[a] = v[a] - n[a] * vn;
        push[a] = n[a] * -vn;
    }
    if step.law != 0u {
        v = slide(law_at(x), v, push, 0.0, 1.0, 1.0);
    }
    for (var a = 0u; a < D; a++) {
        v_b[i * D + a] = v[a];
    }
}

// The first particle of state B that is not finite, not inside the box or
// of density <= 0 (Integrator::check).
@compute @workgroup_size(WORKGROUP)
fn check(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= step.n {
        return;
    }
    var good = rho_b[i] > 0.0 && rho_b[i] < 1.0e300;
    for (var a = 0u; a < D; a++) {
        let x = x_b[i * D + a];
        let v = v_b[i * D + a];
        // A NaN fails every comparison; an infinity fails the bound.
        good = good && x >= step.lo[a] && x <= step.hi[a] && abs(v) <= 1.0e300;
    }
    for (var k = 0u; k < 6u; k++) {
        good = good && abs(sigma_b[i * 6u + k]) <= 1.0e300;
    }
    if !good {
        atomicMin(&bad, i);
    }
}

// The step's outcome for the host.
@compute @workgroup_size(1)
fn finish() {
    result[2] = f64(atomicLoad(&bad));
}
