// HDR bloom: one file, one pass per def (PASS_DOWN_FIRST, PASS_DOWN, PASS_UP, PASS_COMPOSITE).
//
// The chain is an exact 2x pyramid with clamp-to-edge: texel X of level k covers texels 2X and
// 2X+1 of level k-1 (clamped), so odd sizes need no special case.
//   PASS_DOWN_FIRST  target (level 0) -> level 1. Workgroup tile of 20x20 texels in shared
//                    memory: each texel is loaded once, sanitized (non-finite -> 0, clamp to
//                    [0, F16_MAX]) and prefiltered (THRESHOLD: soft knee) per texel, and the
//                    interior texels are written to the node's copy of the color (fused copy).
//                    13-tap filter (CoD: 5 groups of 4 corner taps), KARIS: each group weighted
//                    by 1 / (1 + luma).
//   PASS_DOWN        level k-1 -> level k: the same 13 taps, as bilinear samples at texel
//                    corners (exact 2x2 means).
//   PASS_UP          U_k = D_k + tent3x3(U_{k+1}) (bilinear samples of the coarser level).
//   PASS_COMPOSITE   out = base_scale * copy + glow_scale * tent3x3(U_1), full resolution, the
//                    tent evaluated from a 12x12 shared-memory tile of level 1.
// FIRST_BOX (max_mip_dimension): level 1 is the target reduced by first_factor = f > 2 (a power
// of two) instead of 2. PASS_DOWN_FIRST then fills its 20x20 tile with means of (f/2)x(f/2)
// blocks of the target (each texel sanitized and prefiltered before the mean, the fused copy
// written while loading) and applies the same 13 taps / Karis groups to that tile: the f = 2
// filter with every step scaled by f/2, so level-1 texel X covers target texels fX..fX+f-1.
// PASS_COMPOSITE maps pixel x to level-1 coordinate (x + 0.5) / f (exact: ldexp).
// Mip outputs: MIP_RG11B10 packs texels into a storage buffer (copied into the Rg11b10Ufloat
// mip afterwards), otherwise rgba16float storage. Copy/color formats: COPY_RGBA32F, OUT_RGBA32F.
// Params must stay in sync with `BloomParams` in src/effects/glow/node.rs.
#import sfumato::math::{is_finite_f32, F16_MAX}

struct Params {
    src_size: vec2<u32>,
    dst_size: vec2<u32>,
    inv_src: vec2<f32>,
    glow_scale: f32,
    base_scale: f32,
    threshold: f32,
    knee: f32,
    row_words: u32,
    first_factor: u32,
}

@group(0) @binding(0) var<uniform> params: Params;

fn finite0(x: f32) -> f32 {
    return select(0.0, x, is_finite_f32(x));
}

/// A glow-source texel as the bloom sees it: non-finite -> 0, clamped to [0, F16_MAX].
fn sanitize_glow(v: vec4<f32>) -> vec3<f32> {
    let c = vec3<f32>(finite0(v.x), finite0(v.y), finite0(v.z));
    return clamp(c, vec3<f32>(0.0), vec3<f32>(F16_MAX));
}

/// A color texel as the composite passes it through: non-finite -> 0, clamped to +-F16_MAX.
fn sanitize_base(v: vec4<f32>) -> vec4<f32> {
    let c = vec4<f32>(finite0(v.x), finite0(v.y), finite0(v.z), finite0(v.w));
    return clamp(c, vec4<f32>(-F16_MAX), vec4<f32>(F16_MAX));
}

fn luma(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

#ifdef THRESHOLD
/// Soft-knee threshold on brightness = max(r, g, b).
fn prefilter(c: vec3<f32>) -> vec3<f32> {
    let b = max(c.x, max(c.y, c.z));
    var soft = clamp(b - params.threshold + params.knee, 0.0, 2.0 * params.knee);
    soft = soft * soft / (4.0 * params.knee + 1e-4);
    let contribution = max(soft, b - params.threshold) / max(b, 1e-5);
    return c * contribution;
}
#endif

// ---------------------------------------------------------------- mip output
#ifdef MIP_OUT
#ifdef MIP_RG11B10
@group(0) @binding(1) var<storage, read_write> packed: array<u32>;

/// f32 in [0, max_v] -> unsigned float with a 5-bit exponent and `mbits` mantissa bits,
/// rounded to nearest (the carry runs into the exponent; max_v keeps it below 31).
fn to_ufloat(v: f32, max_v: f32, mbits: u32) -> u32 {
    let x = clamp(v, 0.0, max_v);
    let b = bitcast<u32>(x);
    let e = i32((b >> 23u) & 0xffu) - 112;
    if (e <= 0) {
        // denormal (or zero): m * 2^-14 / 2^mbits; rounding up to 2^mbits gives the smallest normal
        return u32(round(x * exp2(f32(14u + mbits))));
    }
    let shift = 23u - mbits;
    let m = b & 0x7fffffu;
    let r = (u32(e) << mbits) | (m >> shift);
    return r + ((m >> (shift - 1u)) & 1u);
}

fn write_mip(p: vec2<u32>, v: vec3<f32>) {
    let r = to_ufloat(v.x, 65024.0, 6u);
    let g = to_ufloat(v.y, 65024.0, 6u);
    let b = to_ufloat(v.z, 64512.0, 5u);
    packed[p.y * params.row_words + p.x] = r | (g << 11u) | (b << 22u);
}
#else
@group(0) @binding(1) var mip_out: texture_storage_2d<rgba16float, write>;

fn write_mip(p: vec2<u32>, v: vec3<f32>) {
    textureStore(mip_out, vec2<i32>(p), vec4<f32>(clamp(v, vec3<f32>(0.0), vec3<f32>(F16_MAX)), 1.0));
}
#endif
#endif

// ---------------------------------------------------------------- first downsample
#ifdef PASS_DOWN_FIRST
@group(0) @binding(2) var src: texture_2d<f32>;
#ifdef SEPARATE_SOURCE
@group(0) @binding(3) var color: texture_2d<f32>;
#endif
#ifdef COPY_RGBA32F
@group(0) @binding(4) var copy_out: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(4) var copy_out: texture_storage_2d<rgba16float, write>;
#endif

const TILE: u32 = 20u;
var<workgroup> tile: array<vec3<f32>, 400>;

/// Mean of the 2x2 texels around the corner at tile coordinate `c + (dx, dy)` (texels at
/// coordinates corner-1 and corner).
fn corner(c: vec2<i32>, dx: i32, dy: i32) -> vec3<f32> {
    let i = u32(c.y + dy - 1) * TILE + u32(c.x + dx - 1);
    return 0.25 * (tile[i] + tile[i + 1u] + tile[i + TILE] + tile[i + TILE + 1u]);
}

#ifdef KARIS
fn karis(v: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + luma(v));
}
#endif

@compute @workgroup_size(8, 8, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let size = vec2<i32>(params.src_size);
    let origin = vec2<i32>(wg.xy) * 16 - vec2<i32>(2);
#ifdef FIRST_BOX
    // Tile texels are means of hb x hb target blocks (hb = f / 2 = 2^sh), in tile coordinates
    // `origin + t` of that half-factor grid; interior ones are this workgroup's to copy.
    let sh = i32(countTrailingZeros(params.first_factor)) - 1;
    let hb = 1 << u32(sh);
    for (var i = li; i < TILE * TILE; i += 64u) {
        let t = vec2<i32>(i32(i % TILE), i32(i / TILE));
        let b0 = (origin + t) * hb;
        let inside = all(t >= vec2<i32>(2)) && all(t < vec2<i32>(18));
        var acc = vec3<f32>(0.0);
        for (var dy = 0; dy < hb; dy++) {
            for (var dx = 0; dx < hb; dx++) {
                let q = b0 + vec2<i32>(dx, dy);
                let s = textureLoad(src, clamp(q, vec2<i32>(0), size - vec2<i32>(1)), 0);
                var g = sanitize_glow(s);
#ifdef THRESHOLD
                g = prefilter(g);
#endif
                acc += g;
                if (inside && all(q < size)) {
#ifdef SEPARATE_SOURCE
                    let c = textureLoad(color, q, 0);
#else
                    let c = s;
#endif
                    textureStore(copy_out, q, sanitize_base(c));
                }
            }
        }
        tile[i] = ldexp(acc, vec3<i32>(-2 * sh));
    }
#else
    for (var i = li; i < TILE * TILE; i += 64u) {
        let t = vec2<i32>(i32(i % TILE), i32(i / TILE));
        let q = origin + t;
        let s = textureLoad(src, clamp(q, vec2<i32>(0), size - vec2<i32>(1)), 0);
        var g = sanitize_glow(s);
#ifdef THRESHOLD
        g = prefilter(g);
#endif
        tile[i] = g;
        // Fused copy: the 16x16 interior texels of this tile belong to this workgroup.
        let inside = all(t >= vec2<i32>(2)) && all(t < vec2<i32>(18)) && all(q < size);
        if (inside) {
#ifdef SEPARATE_SOURCE
            let c = textureLoad(color, q, 0);
#else
            let c = s;
#endif
            textureStore(copy_out, q, sanitize_base(c));
        }
    }
#endif
    workgroupBarrier();
    let x = wg.xy * 8u + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    // Corner 2x+1 of the level below, in tile coordinates; taps at corner offsets in [-2, 2].
    let c = vec2<i32>(lid.xy) * 2 + vec2<i32>(3);
    let a = corner(c, -2, -2);
    let b = corner(c, 0, -2);
    let cc = corner(c, 2, -2);
    let d = corner(c, -1, -1);
    let e = corner(c, 1, -1);
    let f = corner(c, -2, 0);
    let g = corner(c, 0, 0);
    let h = corner(c, 2, 0);
    let i = corner(c, -1, 1);
    let j = corner(c, 1, 1);
    let k = corner(c, -2, 2);
    let l = corner(c, 0, 2);
    let m = corner(c, 2, 2);
    let g0 = 0.25 * (d + e + i + j);
    let g1 = 0.25 * (a + b + f + g);
    let g2 = 0.25 * (b + cc + g + h);
    let g3 = 0.25 * (f + g + k + l);
    let g4 = 0.25 * (g + h + l + m);
#ifdef KARIS
    let w0 = 0.5 * karis(g0);
    let w1 = 0.125 * karis(g1);
    let w2 = 0.125 * karis(g2);
    let w3 = 0.125 * karis(g3);
    let w4 = 0.125 * karis(g4);
    let sum = g0 * w0 + g1 * w1 + g2 * w2 + g3 * w3 + g4 * w4;
    let out = sum / (w0 + w1 + w2 + w3 + w4);
#else
    let out = 0.5 * g0 + 0.125 * (g1 + g2 + g3 + g4);
#endif
    write_mip(x, out);
}
#endif

// ---------------------------------------------------------------- downsample k >= 2
#ifdef PASS_DOWN
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn tap(c: vec2<f32>, dx: f32, dy: f32) -> vec3<f32> {
    return textureSampleLevel(src, samp, (c + vec2<f32>(dx, dy)) * params.inv_src, 0.0).rgb;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    let c = vec2<f32>(id.xy) * 2.0 + vec2<f32>(1.0);
    let inner = tap(c, -1.0, -1.0) + tap(c, 1.0, -1.0) + tap(c, -1.0, 1.0) + tap(c, 1.0, 1.0);
    let cross = tap(c, 0.0, -2.0) + tap(c, -2.0, 0.0) + tap(c, 2.0, 0.0) + tap(c, 0.0, 2.0);
    let diag = tap(c, -2.0, -2.0) + tap(c, 2.0, -2.0) + tap(c, -2.0, 2.0) + tap(c, 2.0, 2.0);
    let out = 0.125 * (tap(c, 0.0, 0.0) + inner) + 0.0625 * cross + 0.03125 * diag;
    write_mip(id.xy, out);
}
#endif

// ---------------------------------------------------------------- upsample
#ifdef PASS_UP
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;
@group(0) @binding(6) var add: texture_2d<f32>;

fn tap(p: vec2<f32>, dx: f32, dy: f32) -> vec3<f32> {
    return textureSampleLevel(src, samp, (p + vec2<f32>(dx, dy)) * params.inv_src, 0.0).rgb;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    let p = (vec2<f32>(id.xy) + vec2<f32>(0.5)) * 0.5;
    let edges = tap(p, 0.0, -1.0) + tap(p, -1.0, 0.0) + tap(p, 1.0, 0.0) + tap(p, 0.0, 1.0);
    let corners = tap(p, -1.0, -1.0) + tap(p, 1.0, -1.0) + tap(p, -1.0, 1.0) + tap(p, 1.0, 1.0);
    let tent = 0.25 * tap(p, 0.0, 0.0) + 0.125 * edges + 0.0625 * corners;
    let base = textureLoad(add, vec2<i32>(id.xy), 0).rgb;
    write_mip(id.xy, base + tent);
}
#endif

// ---------------------------------------------------------------- composite
#ifdef PASS_COMPOSITE
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(3) var copy_in: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba16float, write>;
#endif

const CT: u32 = 12u;
var<workgroup> ctile: array<vec3<f32>, 144>;

fn bilinear_tile(p: vec2<f32>) -> vec3<f32> {
    let q = p - vec2<f32>(0.5);
    let i0 = floor(q);
    let f = q - i0;
    let i = u32(i0.y) * CT + u32(i0.x);
    let top = mix(ctile[i], ctile[i + 1u], f.x);
    let bottom = mix(ctile[i + CT], ctile[i + CT + 1u], f.x);
    return mix(top, bottom, f.y);
}

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let size1 = vec2<i32>(params.src_size);
#ifdef FIRST_BOX
    // First level-1 texel the workgroup's 16 pixels reach, minus 2 (tent + bilinear): 12 texels
    // cover any f >= 2.
    let shift = countTrailingZeros(params.first_factor);
    let base_t = vec2<i32>((wg.xy * 16u) >> vec2<u32>(shift)) - vec2<i32>(2);
#else
    let base_t = vec2<i32>(wg.xy) * 8 - vec2<i32>(2);
#endif
    for (var i = li; i < CT * CT; i += 256u) {
        let t = vec2<i32>(i32(i % CT), i32(i / CT));
        let q = clamp(base_t + t, vec2<i32>(0), size1 - vec2<i32>(1));
        ctile[i] = textureLoad(src, q, 0).rgb;
    }
    workgroupBarrier();
    let x = wg.xy * 16u + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    // Pixel center in level-1 texel units, relative to the tile.
#ifdef FIRST_BOX
    let p = ldexp(vec2<f32>(x) + vec2<f32>(0.5), vec2<i32>(-i32(shift))) - vec2<f32>(base_t);
#else
    let p = (vec2<f32>(x) + vec2<f32>(0.5)) * 0.5 - vec2<f32>(base_t);
#endif
    let edges = bilinear_tile(p + vec2<f32>(0.0, -1.0)) + bilinear_tile(p + vec2<f32>(-1.0, 0.0))
        + bilinear_tile(p + vec2<f32>(1.0, 0.0)) + bilinear_tile(p + vec2<f32>(0.0, 1.0));
    let corners = bilinear_tile(p + vec2<f32>(-1.0, -1.0)) + bilinear_tile(p + vec2<f32>(1.0, -1.0))
        + bilinear_tile(p + vec2<f32>(-1.0, 1.0)) + bilinear_tile(p + vec2<f32>(1.0, 1.0));
    let bloom = 0.25 * bilinear_tile(p) + 0.125 * edges + 0.0625 * corners;
    let base = textureLoad(copy_in, vec2<i32>(x), 0);
    let rgb = base.rgb * params.base_scale + bloom * params.glow_scale;
    let out = vec4<f32>(clamp(rgb, vec3<f32>(-F16_MAX), vec3<f32>(F16_MAX)), base.a);
    textureStore(out_tex, vec2<i32>(x), out);
}
#endif
