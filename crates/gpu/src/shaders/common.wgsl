// Shared by every pass (after `const D` and `const WORKGROUP`, which the
// host writes): the grid of the cell list, the kernel, and f64 functions
// the Vulkan instruction set has only in 32 bits (exp, log, pow).

// `Grid` is declared from the host's struct (`layout`).

// The cell coordinate of position component `c` along axis `a` of grid g,
// clamped to the box (neighbours::CellList::coords).
fn cell_along(c: f64, a: u32, g: Grid) -> u32 {
    let top = f64(g.dims[a] - 1u);
    return u32(floor(min(max((c - g.origin[a]) * g.inv_cell[a], 0.0), top)));
}

// `Kernel` is declared from the host's struct (`layout`).

// W(r) (kernel::Kernel::w).
fn kernel_w(k: Kernel, r: f64) -> f64 {
    let q = r * k.inv_h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 2.0 - q;
    var w: f64;
    if k.kind == 0u {
        if q < 1.0 {
            w = q * q * q - 6.0 * q + 6.0;
        } else {
            w = t * t * t;
        }
    } else if k.kind == 1u {
        let u = 0.5 * t;
        w = u * u * u * u * (2.0 * q + 1.0);
    } else if k.kind == 2u {
        if q < 1.0 {
            w = 1.0 - 1.5 * q * q + 0.75 * q * q * q;
        } else {
            w = 0.25 * t * t * t;
        }
    } else {
        // A kernel the device does not know (gpu::codes::kernel_code): NaN,
        // and the first step stops with a diagnosis.
        let zero = r - r;
        w = zero / zero;
    }
    return k.norm * w;
}

// W'(r) (kernel::Kernel::dw).
fn kernel_dw(k: Kernel, r: f64) -> f64 {
    let q = r * k.inv_h;
    if q >= 2.0 {
        return 0.0;
    }
    let t = 2.0 - q;
    var w: f64;
    if k.kind == 0u {
        if q < 1.0 {
            w = 3.0 * q * q - 6.0;
        } else {
            w = -3.0 * t * t;
        }
    } else if k.kind == 1u {
        let u = 0.5 * t;
        w = -5.0 * q * u * u * u;
    } else if k.kind == 2u {
        if q < 1.0 {
            w = -3.0 * q + 2.25 * q * q;
        } else {
            w = -0.75 * t * t;
        }
    } else {
        // A kernel the device does not know: NaN, as in kernel_w.
        let zero = r - r;
        w = zero / zero;
    }
    return k.norm * k.inv_h * w;
}

// Neither NaN nor infinite (the maps and rasters hold NaN for no data).
fn finite(v: f64) -> bool {
    return abs(v) <= 1.7976931348623157e308;
}

const LN2_HI: f64 = 6.93147180369123816490e-01;
const LN2_LO: f64 = 1.90821492927058770002e-10;

// 2^k, by squaring (powers of two multiply exactly).
fn pow2(k: i32) -> f64 {
    var base: f64 = 2.0;
    if k < 0 {
        base = 0.5;
    }
    var e = abs(k);
    var result: f64 = 1.0;
    while e > 0 {
        if (e & 1) == 1 {
            result = result * base;
        }
        base = base * base;
        e = e >> 1u;
    }
    return result;
}

// ln(x) for normal x > 0: x = m 2^e with m in [sqrt(1/2), sqrt(2)) (by
// exact scalings: the shading language has no 64-bit frexp here), and
// ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| < 0.172, by its series to
// s^25 (the next term is below 1e-19 of the sum).
fn ln_f64(x: f64) -> f64 {
    var m = x;
    var e: f64 = 0.0;
    while m >= 4294967296.0 {
        m = m * 2.3283064365386963e-10;
        e = e + 32.0;
    }
    while m < 2.3283064365386963e-10 {
        m = m * 4294967296.0;
        e = e - 32.0;
    }
    while m >= 1.4142135623730951 {
        m = m * 0.5;
        e = e + 1.0;
    }
    while m < 0.7071067811865476 {
        m = m * 2.0;
        e = e - 1.0;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    var sum: f64 = 1.0 / 25.0;
    for (var k = 23; k >= 1; k = k - 2) {
        sum = sum * s2 + 1.0 / f64(k);
    }
    return e * LN2_HI + (e * LN2_LO + 2.0 * s * sum);
}

// exp(y): y = k ln2 + r, |r| <= ln2/2 (Cody-Waite, ln2 in two parts), and
// exp r by its Taylor series to r^17 (the next term is below 1e-19).
fn exp_f64(y: f64) -> f64 {
    if y < -708.0 {
        return 0.0;
    }
    let k = round(y / (LN2_HI + LN2_LO));
    let r = (y - k * LN2_HI) - k * LN2_LO;
    var sum: f64 = 1.0;
    for (var n = 17; n >= 1; n = n - 1) {
        sum = 1.0 + sum * r / f64(n);
    }
    return sum * pow2(i32(k));
}

// x^y for x >= 0 (the artificial stress's F_ij^n).
fn pow_f64(x: f64, y: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    return exp_f64(y * ln_f64(x));
}

// A block of cells by their coordinates, `lo` to `hi` along each axis
// (empty where lo > hi on one).
struct Block {
    lo: array<u32, 3>,
    hi: array<u32, 3>,
    empty: bool,
}

// The cell after `cell` in block b, axis 0 fastest; false past the last.
fn next_cell(cell: ptr<function, array<u32, 3>>, b: Block) -> bool {
    for (var a = 0u; a < D; a++) {
        (*cell)[a]++;
        if (*cell)[a] <= b.hi[a] {
            return true;
        }
        (*cell)[a] = b.lo[a];
    }
    return false;
}
