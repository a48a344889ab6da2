// The Ocean tier's FFT chain, one entry point per kernel: `spectrum` (the time evolution of the
// initial amplitudes into four packed complex fields), `fft_stage` (one radix-2 Stockham stage
// of an inverse FFT along rows or columns, every cascade at once) and `assemble` (the real
// fields into the cascade textures, with the Jacobian foam). Formulas: src/effects/water/mod.rs
// and src/effects/water/spectrum.rs. Must be kept in sync with src/effects/water/gpu.rs.

const TAU: f32 = 6.283185307179586;
const PI: f32 = 3.141592653589793;

/// Must be kept in sync with `OceanUniform` in src/effects/water/gpu.rs.
struct OceanParams {
    n: u32,
    cascades: u32,
    /// (t mod T) / T, wrapped in f64 on the CPU.
    tau: f32,
    /// (4096 tau) mod 1, wrapped in f64 on the CPU.
    tau4096: f32,
    choppiness: f32,
    foam_threshold: f32,
    foam_amount: f32,
    /// exp(-decay dt).
    foam_keep: f32,
}

/// Must be kept in sync with `FftStage` in src/effects/water/gpu.rs.
struct FftStage {
    n: u32,
    /// Butterfly span 2^s.
    span: u32,
    /// 0: rows (x), 1: columns (z).
    axis: u32,
    pad: u32,
}

@group(0) @binding(0) var<uniform> ocean: OceanParams;
/// Two vec4 per element: (h0(k), conj(h0(-k))), (kx, kz, M_hi, M_lo).
@group(0) @binding(1) var<storage, read> init: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> dst_a: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> dst_b: array<vec4<f32>>;
@group(0) @binding(5) var<uniform> stage: FftStage;
@group(0) @binding(6) var<storage, read> src_a: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> src_b: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> foam: array<f32>;
@group(0) @binding(9) var disp_out: texture_storage_2d_array<rgba16float, write>;
@group(0) @binding(10) var deriv_out: texture_storage_2d_array<rgba16float, write>;

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

/// i * a.
fn ci(a: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(-a.y, a.x);
}

/// h~(k, t) = h0 e^{i w t} + conj(h0(-k)) e^{-i w t} and the packed fields
/// a = (h + i Dx, Dz + i dDx/dz), b = (dh/dx + i dh/dz, dDx/dx + i dDz/dz), with
/// Dx~ = -i kx/k h~, dh/dx~ = i kx h~, dDx/dx~ = kx^2/k h~, dDx/dz~ = kx kz/k h~.
@compute @workgroup_size(8, 8, 1)
fn spectrum(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = ocean.n;
    if (gid.x >= n || gid.y >= n || gid.z >= ocean.cascades) {
        return;
    }
    let idx = gid.z * n * n + gid.y * n + gid.x;
    let a = init[2u * idx];
    let w = init[2u * idx + 1u];
    // phase in cycles: fract(M_hi tau4096 + M_lo tau), each part < 2^12 cycles
    let cycles = fract(fract(w.z * ocean.tau4096) + fract(w.w * ocean.tau));
    let e = vec2<f32>(cos(TAU * cycles), sin(TAU * cycles));
    let ec = vec2<f32>(e.x, -e.y);
    let h = cmul(a.xy, e) + cmul(a.zw, ec);
    let kx = w.x;
    let kz = w.y;
    let k = sqrt(kx * kx + kz * kz);
    let ik = select(0.0, 1.0 / k, k > 0.0);
    let dx = (kx * ik) * vec2<f32>(h.y, -h.x);
    let dz = (kz * ik) * vec2<f32>(h.y, -h.x);
    let dxz = (kx * kz * ik) * h;
    let hx = kx * ci(h);
    let hz = kz * ci(h);
    let dxx = (kx * kx * ik) * h;
    let dzz = (kz * kz * ik) * h;
    dst_a[idx] = vec4<f32>(h + ci(dx), dz + ci(dxz));
    dst_b[idx] = vec4<f32>(hx + ci(hz), dxx + ci(dzz));
}

/// Element j of line `line` of cascade c along the stage's axis.
fn at(c: u32, line: u32, j: u32) -> u32 {
    let n = stage.n;
    return c * n * n + select(line * n + j, j * n + line, stage.axis == 1u);
}

/// One Stockham radix-2 stage of the inverse DFT x_j = sum_u X_u e^{+2 pi i u j / n}
/// (unnormalised): thread i < n/2, k = i mod span, w = e^{i pi k / span};
/// out[(i - k) 2 + k] = x_i + w x_{i+n/2}, out[(i - k) 2 + k + span] = x_i - w x_{i+n/2}.
@compute @workgroup_size(64, 1, 1)
fn fft_stage(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = stage.n;
    let half = n / 2u;
    let i = gid.x;
    if (i >= half || gid.y >= n) {
        return;
    }
    let c = gid.z;
    let line = gid.y;
    let p = stage.span;
    let k = i & (p - 1u);
    let ang = PI * f32(k) / f32(p);
    let w = vec2<f32>(cos(ang), sin(ang));
    let j = (i - k) * 2u + k;
    let i0 = at(c, line, i);
    let i1 = at(c, line, i + half);
    let o0 = at(c, line, j);
    let o1 = at(c, line, j + p);
    let a0 = src_a[i0];
    let a1 = src_a[i1];
    let ta = vec4<f32>(cmul(w, a1.xy), cmul(w, a1.zw));
    dst_a[o0] = a0 + ta;
    dst_a[o1] = a0 - ta;
    let b0 = src_b[i0];
    let b1 = src_b[i1];
    let tb = vec4<f32>(cmul(w, b1.xy), cmul(w, b1.zw));
    dst_b[o0] = b0 + tb;
    dst_b[o1] = b0 - tb;
}

/// The real fields: displacement (lambda Dx, h, lambda Dz, foam) and derivatives
/// (dh/dx, dh/dz, lambda dDx/dx, lambda dDz/dz); the Jacobian
/// J = (1 + lambda dDx/dx)(1 + lambda dDz/dz) - (lambda dDx/dz)^2 adds foam
/// saturate((threshold - J) amount) to the decayed foam of the last frame.
@compute @workgroup_size(8, 8, 1)
fn assemble(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = ocean.n;
    if (gid.x >= n || gid.y >= n || gid.z >= ocean.cascades) {
        return;
    }
    let idx = gid.z * n * n + gid.y * n + gid.x;
    let a = src_a[idx];
    let b = src_b[idx];
    let l = ocean.choppiness;
    let jxx = 1.0 + l * b.z;
    let jzz = 1.0 + l * b.w;
    let jxz = l * a.w;
    let jac = jxx * jzz - jxz * jxz;
    let fresh = clamp((ocean.foam_threshold - jac) * ocean.foam_amount, 0.0, 1.0);
    // NaN-safe: max/min with finite operands
    let f = clamp(max(foam[idx] * ocean.foam_keep, fresh), 0.0, 1.0);
    foam[idx] = f;
    let p = vec2<i32>(gid.xy);
    let layer = i32(gid.z);
    textureStore(disp_out, p, layer, vec4<f32>(l * a.y, a.x, l * a.z, f));
    textureStore(deriv_out, p, layer, vec4<f32>(b.x, b.y, l * b.z, l * b.w));
}
