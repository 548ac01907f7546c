// The ground of the step (gpu::terrain's table, `terrain` below): a field
// case's bed (terrain::bed::Bed), its normal (terrain::field::normal), the
// bed's share on the lattice by tilt (boundary::friction::BedShare) and the
// basal law over the map (terrain::friction_map::FrictionMap), each as the
// CPU computes it.

// The header's slots (gpu::terrain::slot).
const GROUND: u32 = 0u;
const GROUND_AT: u32 = 1u;
const CROSS_SECTION_AT: u32 = 2u;
const CUT_OUT: u32 = 3u;
const THICKNESS: u32 = 4u;
const THICKNESS_AT: u32 = 5u;
const THICKNESS_ALSO_AT: u32 = 6u;
const BAND: u32 = 7u;
const BAND_FROM: u32 = 8u;
const BAND_TO: u32 = 9u;
const SCALE: u32 = 10u;
const ERODIBLE: u32 = 11u;
const ERODIBLE_AT: u32 = 12u;
const NORMAL_STEP: u32 = 13u;
const SHARE_AT: u32 = 14u;
const FRICTION_AT: u32 = 15u;
// Values per law of the friction map's palette (gpu::terrain::LAW).
const LAW: u32 = 6u;

// A value or none (an Option<f64>).
struct Maybe {
    ok: bool,
    v: f64,
}

fn some(v: f64) -> Maybe {
    return Maybe(true, v);
}

fn none() -> Maybe {
    return Maybe(false, 0.0);
}

fn or_zero(m: Maybe) -> f64 {
    return select(0.0, m.v, m.ok);
}

// The value of raster `o`'s cell (row from the top, column) at index
// `from_bottom` rows up.
fn raster_value(o: u32, col: u32, from_bottom: u32) -> f64 {
    let ncols = u32(terrain[o]);
    let nrows = u32(terrain[o + 1u]);
    return terrain[o + 5u + (nrows - 1u - from_bottom) * ncols + col];
}

// Raster::sample (terrain::field::Bilinear): bilinear between the four
// nearest cell centres, the nearest along an edge half a cell wide; none
// outside or where a cell it needs has no data.
fn raster_sample(o: u32, x: f64, y: f64) -> Maybe {
    if D != 3u {
        return none();
    }
    let ncols = u32(terrain[o]);
    let nrows = u32(terrain[o + 1u]);
    let cell = terrain[o + 4u];
    let c = (x - terrain[o + 2u]) / cell - 0.5;
    let b = (y - terrain[o + 3u]) / cell - 0.5;
    let last_c = f64(ncols - 1u);
    let last_b = f64(nrows - 1u);
    if !(c >= -0.5 && c <= last_c + 0.5 && b >= -0.5 && b <= last_b + 0.5) {
        return none();
    }
    let cc = min(max(c, 0.0), last_c);
    let bb = min(max(b, 0.0), last_b);
    let c0 = u32(floor(cc));
    let b0 = u32(floor(bb));
    let c1 = min(c0 + 1u, ncols - 1u);
    let b1 = min(b0 + 1u, nrows - 1u);
    let fc = cc - f64(c0);
    let fb = bb - f64(b0);
    let v = (1.0 - fb) * ((1.0 - fc) * raster_value(o, c0, b0) + fc * raster_value(o, c1, b0))
        + fb * ((1.0 - fc) * raster_value(o, c0, b1) + fc * raster_value(o, c1, b1));
    if finite(v) {
        return some(v);
    }
    return none();
}

// terrain::field::Cells: the value of the raster cell that contains the
// point, none off the raster or where the cell has no data.
fn raster_cell(o: u32, x: f64, y: f64) -> Maybe {
    if D != 3u {
        return none();
    }
    let cell = terrain[o + 4u];
    let col = floor((x - terrain[o + 2u]) / cell);
    let from_bottom = floor((y - terrain[o + 3u]) / cell);
    if !(col >= 0.0 && from_bottom >= 0.0) {
        return none();
    }
    if col >= terrain[o] || from_bottom >= terrain[o + 1u] {
        return none();
    }
    let v = raster_value(o, u32(col), u32(from_bottom));
    if finite(v) {
        return some(v);
    }
    return none();
}

// terrain::field::interpolate: linear in the profile at `o` ([s, value]
// points, s increasing), none outside [s_0, s_last].
fn profile_at(o: u32, s: f64) -> Maybe {
    let len = u32(terrain[o]);
    // partition_point: the first point with s_k >= s.
    var lo = 0u;
    var hi = len;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if terrain[o + 1u + 2u * mid] < s {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    let k = lo;
    if k == 0u {
        if len > 0u && terrain[o + 1u] == s {
            return some(terrain[o + 2u]);
        }
        return none();
    }
    if k >= len {
        return none();
    }
    let s1 = terrain[o + 1u + 2u * k];
    let v1 = terrain[o + 2u + 2u * k];
    let s0 = terrain[o + 2u * k - 1u];
    let v0 = terrain[o + 2u * k];
    return some(v0 + (v1 - v0) * (s - s0) / (s1 - s0));
}

fn at_slot(slot: u32) -> u32 {
    return u32(terrain[slot]);
}

// The terrain height (bed::Ground): the DEM's, or the profile's plus the
// cross-section's.
fn ground_at(p: array<f64, 3>) -> Maybe {
    if terrain[GROUND] == 1.0 {
        return raster_sample(at_slot(GROUND_AT), p[0], p[1]);
    }
    let z = profile_at(at_slot(GROUND_AT), p[0]);
    if !z.ok {
        return none();
    }
    if terrain[CROSS_SECTION_AT] >= 0.0 && D == 3u {
        let c = profile_at(at_slot(CROSS_SECTION_AT), p[1]);
        if !c.ok {
            return none();
        }
        return some(z.v + c.v);
    }
    return z;
}

// The release's thickness (bed::Thickness::at), 0 where it has none.
fn thickness_at(p: array<f64, 3>) -> f64 {
    let kind = terrain[THICKNESS];
    let also = terrain[THICKNESS_ALSO_AT];
    if kind == 1.0 {
        return or_zero(raster_cell(at_slot(THICKNESS_AT), p[0], p[1]));
    }
    if kind == 2.0 {
        if terrain[BAND] == 1.0 && !(terrain[BAND_FROM] <= p[1] && p[1] <= terrain[BAND_TO]) {
            return 0.0;
        }
        return or_zero(profile_at(at_slot(THICKNESS_AT), p[0]));
    }
    if kind == 3.0 {
        let before = raster_sample(at_slot(THICKNESS_AT), p[0], p[1]);
        let after = raster_sample(u32(also), p[0], p[1]);
        if !before.ok || !after.ok {
            return 0.0;
        }
        return max(before.v - after.v, 0.0);
    }
    var inside = true;
    if also >= 0.0 {
        let mark = raster_cell(u32(also), p[0], p[1]);
        inside = mark.ok && mark.v != 0.0;
    }
    var depth: f64 = 1.0;
    if terrain[THICKNESS_AT] >= 0.0 {
        depth = or_zero(raster_cell(at_slot(THICKNESS_AT), p[0], p[1]));
    }
    return select(0.0, depth * terrain[SCALE], inside);
}

// The erodible layer's depth (bed::ErodibleDepth::at), 0 where none.
fn erodible_at(p: array<f64, 3>) -> f64 {
    let kind = terrain[ERODIBLE];
    if kind == 1.0 {
        return or_zero(raster_cell(at_slot(ERODIBLE_AT), p[0], p[1]));
    }
    if kind == 2.0 {
        return or_zero(profile_at(at_slot(ERODIBLE_AT), p[0]));
    }
    return 0.0;
}

// The solid bed (Bed::at): the ground, less the release where it is cut
// out of it, less the erodible layer; none off the terrain.
fn bed_at(p: array<f64, 3>) -> Maybe {
    let z = ground_at(p);
    if !z.ok {
        return none();
    }
    let t = max(thickness_at(p), 0.0);
    var bed = z.v;
    if terrain[CUT_OUT] == 1.0 {
        bed = z.v - t;
    }
    return some(bed - max(erodible_at(p), 0.0));
}

// The unit upward normal of the bed at plan point p where it is `z`
// (terrain::field::normal): central differences over the normal step,
// one-sided where the bed ends.
fn bed_normal(p: array<f64, 3>, z: f64) -> array<f64, 3> {
    let up = D - 1u;
    let h = terrain[NORMAL_STEP];
    var n: array<f64, 3>;
    n[up] = 1.0;
    for (var a = 0u; a < up; a++) {
        var lo = p;
        var hi = p;
        lo[a] = p[a] - h;
        hi[a] = p[a] + h;
        let zl = bed_at(lo);
        let zh = bed_at(hi);
        var slope: f64 = 0.0;
        if zl.ok && zh.ok {
            slope = (zh.v - zl.v) / (2.0 * h);
        } else if zh.ok {
            slope = (zh.v - z) / h;
        } else if zl.ok {
            slope = (z - zl.v) / h;
        }
        n[a] = -slope;
    }
    var s: f64 = 0.0;
    for (var a = 0u; a < D; a++) {
        s = s + n[a] * n[a];
    }
    let norm = sqrt(s);
    for (var a = 0u; a < D; a++) {
        n[a] = n[a] / norm;
    }
    return n;
}

// asin(s) for s in [0, 1/2] by its series, to round-off.
fn asin_series(s: f64) -> f64 {
    let s2 = s * s;
    var term = s;
    var sum = s;
    for (var k = 0; k < 40; k++) {
        let n = f64(k);
        term = term * s2 * (2.0 * n + 1.0) * (2.0 * n + 1.0) / ((2.0 * n + 2.0) * (2.0 * n + 3.0));
        sum = sum + term;
    }
    return sum;
}

// acos(z) for z in [0, 1] in f64 (the shading language has it in 32 bits
// only): 2 asin(sqrt((1 - z)/2)), with asin(w) = pi/2 - 2 asin(sqrt((1 -
// w)/2)) for w above 1/2.
fn acos_f64(z: f64) -> f64 {
    let w = sqrt((1.0 - z) * 0.5);
    if w <= 0.5 {
        return 2.0 * asin_series(w);
    }
    return 2.0 * (1.5707963267948966 - 2.0 * asin_series(sqrt((1.0 - w) * 0.5)));
}

// Whether the basal law has stresses on the bed (a share to divide by).
fn has_share() -> bool {
    return terrain[SHARE_AT] >= 0.0;
}

// The bed's share on the lattice at a bed of unit normal n (BedShare::at):
// the table by tilt every 2 degrees, interpolated, held beyond.
fn share_at(n: array<f64, 3>) -> f64 {
    let o = at_slot(SHARE_AT);
    let len = u32(terrain[o]);
    if len == 1u {
        return terrain[o + 1u];
    }
    let at = acos_f64(min(abs(n[D - 1u]), 1.0)) * 57.29577951308232 / 2.0;
    let k = min(u32(floor(at)), len - 1u);
    let next = min(k + 1u, len - 1u);
    let f = min(max(at - f64(k), 0.0), 1.0);
    return terrain[o + 1u + k] * (1.0 - f) + terrain[o + 1u + next] * f;
}

// A basal law: its code (gpu::codes::law_code), parameters and pore
// pressure ratio.
struct Law {
    code: u32,
    p: array<f64, 4>,
    r_u: f64,
}

// The case's basal law, with a stage's pore pressure ratio.
fn case_law() -> Law {
    return Law(step.law, step.law_params, step.pore_pressure_ratio);
}

// The basal law at plan point x (FrictionMap::law_at, then a stage's pore
// pressure ratio): the map's where it has one, the case's elsewhere.
fn law_at(x: array<f64, 3>) -> Law {
    let base = case_law();
    if terrain[FRICTION_AT] < 0.0 {
        return base;
    }
    let o = at_slot(FRICTION_AT);
    let g = o + 1u + u32(terrain[o]);
    let ncols = terrain[g];
    let nrows = terrain[g + 1u];
    let cell = terrain[g + 4u];
    var y: f64 = 0.0;
    if D == 3u {
        y = x[1];
    }
    let col = floor((x[0] - terrain[g + 2u]) / cell);
    var from_bottom: f64 = 0.0;
    if nrows != 1.0 {
        from_bottom = floor((y - terrain[g + 3u]) / cell);
    }
    if !(col >= 0.0 && from_bottom >= 0.0 && col < ncols && from_bottom < nrows) {
        return base;
    }
    let k = u32(nrows - 1.0 - from_bottom) * u32(ncols) + u32(col);
    let e = o + 1u + u32(terrain[g + 5u + k]) * LAW;
    var law = Law(
        u32(terrain[e]),
        array<f64, 4>(terrain[e + 1u], terrain[e + 2u], terrain[e + 3u], terrain[e + 4u]),
        terrain[e + 5u],
    );
    if step.stage_pore_pressure_ratio >= 0.0 {
        law.r_u = step.stage_pore_pressure_ratio;
    }
    return law;
}
