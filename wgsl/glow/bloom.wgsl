// HDR bloom: one file, one entry point per def (PASS_DOWN_FIRST, PASS_DOWN, PASS_UP,
// PASS_COMPOSITE); the node records them as dispatches of one compute pass.
//
// The chain is an exact 2x pyramid with clamp-to-edge: texel X of level k covers texels 2X and
// 2X+1 of level k-1 (clamped), so odd sizes need no special case.
//   PASS_DOWN_FIRST  target (level 0) -> level 1, 32x8 outputs per workgroup. Each 2x2 mean
//                    the 13 taps read is computed straight from the target (three
//                    textureGathers; MANUAL_BILINEAR: four textureLoads), every texel
//                    sanitized (non-finite -> 0, clamp to [0, F16_MAX]) and prefiltered
//                    (THRESHOLD: soft knee) before the mean, and stored once in shared memory;
//                    the 13-tap filter (CoD: 5 groups of 4 corner taps; KARIS: each group
//                    weighted by 1 / (1 + luma)) reads those. Without IN_PLACE the workgroup
//                    also writes its target texels to the node's copy of the color.
//   PASS_DOWN        level k-1 -> level k: the same 13 taps, as bilinear samples at texel
//                    corners (exact 2x2 means).
//   PASS_UP          U_k = D_k + tent3x3(U_{k+1}) (bilinear samples of the coarser level), for
//                    k >= 2 only (U_n = D_n).
//   PASS_COMPOSITE   out = base_scale * color + glow_scale * tent3x3(U_1) at full resolution,
//                    32x32 pixels per workgroup. It builds its own tile of U_1 = D_1 +
//                    tent3x3(U_2) (FUSE_UP: U_2, or D_2 with two levels; without FUSE_UP,
//                    one level, U_1 = D_1) in shared memory and evaluates both tents
//                    separably there (the 3x3 tent of bilinear samples is the outer product
//                    of two 4-tap 1D kernels). IN_PLACE: the color is bound read_write and
//                    loaded at the pixel written; otherwise it is read from the copy.
// FIRST_BOX (max_mip_dimension): level 1 is the target reduced by first_factor = f > 2 (a power
// of two) instead of 2. PASS_DOWN_FIRST then takes its means over f x f blocks of the target
// (tile texels are (f/2)x(f/2) block means; each texel sanitized and prefiltered before the
// mean) and applies the same 13 taps / Karis groups: the f = 2 filter
// with every step scaled by f/2, so level-1 texel X covers target texels fX..fX+f-1.
// PASS_COMPOSITE maps pixel x to level-1 coordinate (x + 0.5) / f (exact: ldexp).
// Mip outputs: MIP_RG11B10 packs texels into a storage buffer (copied into the Rg11b10Ufloat
// mip afterwards), otherwise rgba16float storage. Copy/color formats: COPY_RGBA32F, OUT_RGBA32F.
// Workgroup storage stays within WebGPU's default 16 KiB (one array per channel).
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

/// 1D weights of texels i-1, i, i+1, i+2 for the tent (1/4, 1/2, 1/4 at offsets -1, 0, +1) of
/// linear interpolations at q + {-1, 0, 1}, q = i + fr (texel-center units, i = floor(q)). The
/// 3x3 tent of bilinear samples is the outer product of two of these.
fn tent_weights(fr: f32) -> vec4<f32> {
    let g = 1.0 - fr;
    return vec4<f32>(0.25 * g, 0.25 * fr + 0.5 * g, 0.5 * fr + 0.25 * g, 0.25 * fr);
}

/// The 4 bilinear samples that evaluate the tent of bilinear samples at texel-centre coordinate
/// q (q = i + fr, i = floor(q)): each pair of the 4 1D texel weights is one linear sample at
/// the pair's weighted position. Returns (uv of sample a, uv of sample b) per axis as
/// (xa, xb, ya, yb) in texel units (texel t's centre is t + 0.5) and the pair weights
/// (ax, bx, ay, by).
struct TentPairs {
    pos: vec4<f32>,
    w: vec4<f32>,
}

fn tent_pairs(q: vec2<f32>) -> TentPairs {
    let i = floor(q);
    let wx = tent_weights(q.x - i.x);
    let wy = tent_weights(q.y - i.y);
    let w = vec4<f32>(wx.x + wx.y, wx.z + wx.w, wy.x + wy.y, wy.z + wy.w);
    let pos = vec4<f32>(
        i.x - 0.5 + wx.y / w.x,
        i.x + 1.5 + wx.w / w.y,
        i.y - 0.5 + wy.y / w.z,
        i.y + 1.5 + wy.w / w.w,
    );
    return TentPairs(pos, w);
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
#ifndef IN_PLACE
#ifdef SEPARATE_SOURCE
@group(0) @binding(3) var color: texture_2d<f32>;
#endif
#ifdef COPY_RGBA32F
@group(0) @binding(4) var copy_out: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(4) var copy_out: texture_storage_2d<rgba16float, write>;
#endif
#endif

#ifdef FIRST_BOX
// FIRST_BOX keeps the tile of block means: each target texel is read once.
// 16x16 outputs per workgroup: a 36x36 tile (32 texels + 2 each side), one channel per array
// (15.2 KiB, within WebGPU's 16 KiB of workgroup storage). After the tile is loaded, the same
// storage holds the 2x2 means the 13 taps read: NA x NA "aligned" means (corners at odd tile
// coordinates) from index 0, then NO x NO "odd" means (even coordinates) from index NA * NA.
const TILE: u32 = 36u;
const NA: u32 = 18u;
const NO: u32 = 17u;
var<workgroup> tile_r: array<f32, 1296>;
var<workgroup> tile_g: array<f32, 1296>;
var<workgroup> tile_b: array<f32, 1296>;

/// Mean `n` of the grids above (n < NA * NA + NO * NO): the 2x2 tile texels at coordinates
/// corner - 1 and corner, for corner (2A + 1) (aligned) or (2B + 2) (odd).
fn grid_mean(n: u32) -> vec3<f32> {
    var i: u32;
    if (n < NA * NA) {
        i = 2u * (n / NA) * TILE + 2u * (n % NA);
    } else {
        let o = n - NA * NA;
        i = (2u * (o / NO) + 1u) * TILE + 2u * (o % NO) + 1u;
    }
    return 0.25 * (tile_ld(i) + tile_ld(i + 1u) + tile_ld(i + TILE) + tile_ld(i + TILE + 1u));
}

fn aligned(a: vec2<u32>) -> vec3<f32> {
    return tile_ld(a.y * NA + a.x);
}

fn odd(b: vec2<u32>) -> vec3<f32> {
    return tile_ld(NA * NA + b.y * NO + b.x);
}

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let size = vec2<i32>(params.src_size);
    let origin = vec2<i32>(wg.xy) * 32 - vec2<i32>(2);
    // Tile texels are means of hb x hb target blocks (hb = f / 2 = 2^sh), in tile coordinates
    // `origin + t` of that half-factor grid; interior ones are this workgroup's to copy.
    let sh = i32(countTrailingZeros(params.first_factor)) - 1;
    let hb = 1 << u32(sh);
    for (var i = li; i < TILE * TILE; i += 256u) {
        let t = vec2<i32>(i32(i % TILE), i32(i / TILE));
        let b0 = (origin + t) * hb;
#ifndef IN_PLACE
        let inside = all(t >= vec2<i32>(2)) && all(t < vec2<i32>(34));
#endif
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
#ifndef IN_PLACE
                if (inside && all(q < size)) {
#ifdef SEPARATE_SOURCE
                    let c = textureLoad(color, q, 0);
#else
                    let c = s;
#endif
                    textureStore(copy_out, q, sanitize_base(c));
                }
#endif
            }
        }
        tile_st(i, ldexp(acc, vec3<i32>(-2 * sh)));
    }
    workgroupBarrier();
    // The 2x2 means (NA^2 + NO^2 = 613 < 3 * 256 of them), then the tile storage holds them.
    let n2 = li + 512u;
    let m0 = grid_mean(li);
    let m1 = grid_mean(li + 256u);
    var m2 = vec3<f32>(0.0);
    if (n2 < NA * NA + NO * NO) {
        m2 = grid_mean(n2);
    }
    workgroupBarrier();
    tile_st(li, m0);
    tile_st(li + 256u, m1);
    if (n2 < NA * NA + NO * NO) {
        tile_st(n2, m2);
    }
    workgroupBarrier();
    let x = wg.xy * 16u + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    // The 13 taps at corner offsets in [-2, 2] around corner 2x+1 of the level below: even
    // offsets are aligned means, odd ones odd means.
    write_mip(x, taps13(lid.xy));
}
#else
// 32x8 outputs per workgroup (a warp reads one row of means: no bank conflicts). The 13 taps
// read 2x2 means of the prefiltered level-0 texels over a 68x20 tile (64x16 texels + 2 each side): NA_X x NA_Y "aligned" means (top-left
// tile texel 2A) from index 0, then NO_X x NO_Y "odd" means (top-left 2B + 1) from NA. Each mean
// is computed straight from the source (3 textureGathers of its 2x2 texels; MANUAL_BILINEAR:
// textureLoads), sanitized and prefiltered per texel, and stored once: 7.5 KiB in all.
const NA_X: u32 = 34u;
const NA_Y: u32 = 10u;
const NO_X: u32 = 33u;
const NO_Y: u32 = 9u;
const NA: u32 = 340u;
const MEANS: u32 = 637u;
var<workgroup> tile_r: array<f32, 637>;
var<workgroup> tile_g: array<f32, 637>;
var<workgroup> tile_b: array<f32, 637>;
#ifndef MANUAL_BILINEAR
@group(0) @binding(5) var samp: sampler;
#endif

/// A source texel as the chain sees it: sanitized, then prefiltered.
fn glow_texel(s: vec4<f32>) -> vec3<f32> {
    var g = sanitize_glow(s);
#ifdef THRESHOLD
    g = prefilter(g);
#endif
    return g;
}

/// Mean of the 2x2 tile texels with top-left tile texel `t` (global tile coordinates; texels
/// outside the target clamp to its edge).
fn block_mean(t: vec2<i32>) -> vec3<f32> {
    let size = vec2<i32>(params.src_size);
#ifdef MANUAL_BILINEAR
    let hi = size - vec2<i32>(1);
    let a = glow_texel(textureLoad(src, clamp(t, vec2<i32>(0), hi), 0));
    let b = glow_texel(textureLoad(src, clamp(t + vec2<i32>(1, 0), vec2<i32>(0), hi), 0));
    let c = glow_texel(textureLoad(src, clamp(t + vec2<i32>(0, 1), vec2<i32>(0), hi), 0));
    let d = glow_texel(textureLoad(src, clamp(t + vec2<i32>(1, 1), vec2<i32>(0), hi), 0));
    return 0.25 * (a + b + c + d);
#else
    // the 2x2 texels around the corner t + 1 (clamp-to-edge addressing clamps each texel)
    let uv = vec2<f32>(t + vec2<i32>(1)) * params.inv_src;
    let r = textureGather(0, src, samp, uv);
    let g = textureGather(1, src, samp, uv);
    let b = textureGather(2, src, samp, uv);
    let a = glow_texel(vec4<f32>(r.x, g.x, b.x, 0.0));
    let bb = glow_texel(vec4<f32>(r.y, g.y, b.y, 0.0));
    let c = glow_texel(vec4<f32>(r.z, g.z, b.z, 0.0));
    let d = glow_texel(vec4<f32>(r.w, g.w, b.w, 0.0));
    return 0.25 * (a + bb + c + d);
#endif
}

fn aligned(a: vec2<u32>) -> vec3<f32> {
    return tile_ld(a.y * NA_X + a.x);
}

fn odd(b: vec2<u32>) -> vec3<f32> {
    return tile_ld(NA + b.y * NO_X + b.x);
}

@compute @workgroup_size(32, 8, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    // first tile texel of the tile (2 before the workgroup's 64x16)
    let origin = vec2<i32>(wg.xy) * vec2<i32>(64, 16) - vec2<i32>(2);
    for (var n = li; n < MEANS; n += 256u) {
        var t: vec2<i32>;
        if (n < NA) {
            t = 2 * vec2<i32>(i32(n % NA_X), i32(n / NA_X));
        } else {
            let o = n - NA;
            t = 2 * vec2<i32>(i32(o % NO_X), i32(o / NO_X)) + vec2<i32>(1);
        }
        tile_st(n, block_mean(origin + t));
    }
#ifndef IN_PLACE
    // Fused copy: the target texels under the workgroup's 64x16 interior tile texels.
    {
        let size = vec2<i32>(params.src_size);
        let span = vec2<i32>(64, 16);
        let q0 = origin + vec2<i32>(2);
        for (var i = i32(li); i < span.x * span.y; i += 256) {
            let q = q0 + vec2<i32>(i % span.x, i / span.x);
            if (all(q < size)) {
#ifdef SEPARATE_SOURCE
                let c = textureLoad(color, q, 0);
#else
                let c = textureLoad(src, q, 0);
#endif
                textureStore(copy_out, q, sanitize_base(c));
            }
        }
    }
#endif
    workgroupBarrier();
    let x = wg.xy * vec2<u32>(32u, 8u) + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    // The 13 taps at corner offsets in [-2, 2] around corner 2x+1 of the level below: even
    // offsets are aligned means, odd ones odd means.
    write_mip(x, taps13(lid.xy));
}
#endif

// Shared by both variants (each declares tile_r/g/b, aligned and odd).
fn tile_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(tile_r[i], tile_g[i], tile_b[i]);
}

fn tile_st(i: u32, v: vec3<f32>) {
    tile_r[i] = v.x;
    tile_g[i] = v.y;
    tile_b[i] = v.z;
}

#ifdef KARIS
fn karis(v: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + luma(v));
}
#endif

/// The 13 taps of the output at local position `p` from the 2x2 means in shared memory
/// (`aligned`, `odd` of either variant above): 5 groups of 4 corner taps, weights 0.5 and
/// 4 x 0.125 (KARIS: each group also weighted by 1 / (1 + luma)).
fn taps13(p: vec2<u32>) -> vec3<f32> {
    let a = aligned(p);
    let b = aligned(p + vec2<u32>(1u, 0u));
    let cc = aligned(p + vec2<u32>(2u, 0u));
    let d = odd(p);
    let e = odd(p + vec2<u32>(1u, 0u));
    let f = aligned(p + vec2<u32>(0u, 1u));
    let g = aligned(p + vec2<u32>(1u, 1u));
    let h = aligned(p + vec2<u32>(2u, 1u));
    let i = odd(p + vec2<u32>(0u, 1u));
    let j = odd(p + vec2<u32>(1u, 1u));
    let k = aligned(p + vec2<u32>(0u, 2u));
    let l = aligned(p + vec2<u32>(1u, 2u));
    let m = aligned(p + vec2<u32>(2u, 2u));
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
    return out;
}
#endif

// ---------------------------------------------------------------- downsample k >= 2
#ifdef PASS_DOWN
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn tap(c: vec2<f32>, dx: f32, dy: f32) -> vec3<f32> {
    return textureSampleLevel(src, samp, (c + vec2<f32>(dx, dy)) * params.inv_src, 0.0).rgb;
}

@compute @workgroup_size(16, 16, 1)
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

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    let p = (vec2<f32>(id.xy) + vec2<f32>(0.5)) * 0.5;
#ifdef UP_PAIRS
    // the same tent as 4 bilinear samples (probe, see tent_pairs)
    let t = tent_pairs(p - vec2<f32>(0.5));
    let s = params.inv_src;
    let tent = t.w.z * (t.w.x * textureSampleLevel(src, samp, t.pos.xz * s, 0.0).rgb
        + t.w.y * textureSampleLevel(src, samp, t.pos.yz * s, 0.0).rgb)
        + t.w.w * (t.w.x * textureSampleLevel(src, samp, t.pos.xw * s, 0.0).rgb
        + t.w.y * textureSampleLevel(src, samp, t.pos.yw * s, 0.0).rgb);
#else
    let edges = tap(p, 0.0, -1.0) + tap(p, -1.0, 0.0) + tap(p, 1.0, 0.0) + tap(p, 0.0, 1.0);
    let corners = tap(p, -1.0, -1.0) + tap(p, 1.0, -1.0) + tap(p, -1.0, 1.0) + tap(p, 1.0, 1.0);
    let tent = 0.25 * tap(p, 0.0, 0.0) + 0.125 * edges + 0.0625 * corners;
#endif
    let base = textureLoad(add, vec2<i32>(id.xy), 0).rgb;
    write_mip(id.xy, base + tent);
}
#endif

// ---------------------------------------------------------------- composites
// COMPOSITING: PASS_COMPOSITE or PASS_BLEND (the node sets it for both).
#ifdef COMPOSITING
#ifdef IN_PLACE
#ifdef OUT_RGBA32F
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba32float, read_write>;
#else
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba16float, read_write>;
#endif
#else
@group(0) @binding(3) var copy_in: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba16float, write>;
#endif
#endif

/// Tile-relative level-1 coordinate minus 0.5 of pixel coordinate `x` (pixel centers at x + 0.5).
fn level1_q(x: u32, base: i32) -> f32 {
#ifdef FIRST_BOX
    return ldexp(f32(x) + 0.5, -i32(countTrailingZeros(params.first_factor))) - f32(base) - 0.5;
#else
    return (f32(x) + 0.5) * 0.5 - f32(base) - 0.5;
#endif
}

/// The color at `x` as the composite passes it through.
fn load_base(x: vec2<i32>) -> vec4<f32> {
#ifdef PROBE_NO_BASE
    // measurement probe: no color load (wrong pixels)
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
#endif
#ifdef IN_PLACE
    return sanitize_base(textureLoad(out_tex, x));
#else
    return textureLoad(copy_in, x, 0);
#endif
}

/// out = base_scale * color + glow_scale * bloom at pixel `x` (skipped outside the target).
fn composite_store(x: vec2<u32>, base: vec4<f32>, bloom: vec3<f32>) {
    if (any(x >= params.dst_size)) {
        return;
    }
    let rgb = base.rgb * params.base_scale + bloom * params.glow_scale;
    let out = vec4<f32>(clamp(rgb, vec3<f32>(-F16_MAX), vec3<f32>(F16_MAX)), base.a);
#ifdef PROBE_NO_STORE
    // measurement probe: (almost) no stores, the work kept alive by a test the compiler cannot
    // decide
    if (out.x != -1.2345e-30) {
        return;
    }
#endif
    textureStore(out_tex, vec2<i32>(x), out);
}
#endif

#ifdef PASS_BLEND
// The blend composite (probe): U_1 built by its own up1 dispatch, its tent of bilinear samples
// evaluated per pixel as 4 bilinear samples (each pair of the 4 1D texel weights is one linear
// sample at the pair's weighted position; clamp-to-edge addressing clamps texels as the
// shared-memory composite does). Hardware sample positions are quantised (8 fractional bits
// on most GPUs), so the pair weights are exact only to ~2^-9.
@group(0) @binding(2) var u1: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn u1_at(x: f32, y: f32) -> vec3<f32> {
    return textureSampleLevel(u1, samp, vec2<f32>(x, y) * params.inv_src, 0.0).rgb;
}

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    let base = load_base(vec2<i32>(id.xy));
    let t = tent_pairs(vec2<f32>(level1_q(id.x, 0), level1_q(id.y, 0)));
    let bloom = t.w.z * (t.w.x * u1_at(t.pos.x, t.pos.z) + t.w.y * u1_at(t.pos.y, t.pos.z))
        + t.w.w * (t.w.x * u1_at(t.pos.x, t.pos.w) + t.w.y * u1_at(t.pos.y, t.pos.w));
    composite_store(id.xy, base, bloom);
}
#endif

#ifdef PASS_COMPOSITE
@group(0) @binding(2) var d1: texture_2d<f32>;
#ifdef FUSE_UP
@group(0) @binding(5) var u2: texture_2d<f32>;
#endif

// The workgroup covers 32x32 pixels (each thread a 2x2 quad); level-1 tile CT x CT from
// base_t (f = 2: 16 texels + 2 each side; FIRST_BOX: fewer, 20 cover any f >= 2).
const CT: u32 = 20u;
// Two workgroup buffers, one channel per array (12.4 KiB in all, within WebGPU's 16 KiB):
//   X: the coarser level's tile u2t (FUSE_UP: U_2, or D_2 with two levels; C2 x C2 texels
//      clamp(base2 + s)), then the U_1 tile ut (CT x CT texels clamp(base_t + t));
//   Y: u2t filtered horizontally at ut's CT columns (hu, C2 rows x CT), then ut filtered
//      horizontally at the workgroup's 32 pixel columns (hc, CT rows of HS: the padding keeps
//      the two rows a warp reads in distinct banks).
const C2: u32 = 14u;
const HS: u32 = 33u;
var<workgroup> x_r: array<f32, 400>;
var<workgroup> x_g: array<f32, 400>;
var<workgroup> x_b: array<f32, 400>;
var<workgroup> y_r: array<f32, 660>;
var<workgroup> y_g: array<f32, 660>;
var<workgroup> y_b: array<f32, 660>;

fn x_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(x_r[i], x_g[i], x_b[i]);
}

fn x_st(i: u32, v: vec3<f32>) {
    x_r[i] = v.x;
    x_g[i] = v.y;
    x_b[i] = v.z;
}

fn y_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(y_r[i], y_g[i], y_b[i]);
}

fn y_st(i: u32, v: vec3<f32>) {
    y_r[i] = v.x;
    y_g[i] = v.y;
    y_b[i] = v.z;
}

/// w . (v0, v1, v2, v3) when `shift` is false, w . (v1, v2, v3, v4) when true.
fn dot5(w: vec4<f32>, shift: bool, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, v3: vec3<f32>,
        v4: vec3<f32>) -> vec3<f32> {
    let a0 = select(v0, v1, shift);
    let a1 = select(v1, v2, shift);
    let a2 = select(v2, v3, shift);
    let a3 = select(v3, v4, shift);
    return w.x * a0 + w.y * a1 + w.z * a2 + w.w * a3;
}

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let size1 = vec2<i32>(params.src_size);
    let origin = wg.xy * 32u;
    // This thread's 2x2 pixels of the color, loaded before the tile work so their latency
    // overlaps it (coordinates clamped into the target; pixels outside are not stored).
    let quad = origin + lid.xy * 2u;
    let last = vec2<i32>(params.dst_size) - vec2<i32>(1);
    let b00 = load_base(min(vec2<i32>(quad), last));
    let b10 = load_base(min(vec2<i32>(quad + vec2<u32>(1u, 0u)), last));
    let b01 = load_base(min(vec2<i32>(quad + vec2<u32>(0u, 1u)), last));
    let b11 = load_base(min(vec2<i32>(quad + vec2<u32>(1u, 1u)), last));
#ifdef FIRST_BOX
    // First level-1 texel the workgroup's 32 pixels reach, minus 2 (tent + bilinear).
    let shift = countTrailingZeros(params.first_factor);
    let base_t = vec2<i32>(origin >> vec2<u32>(shift)) - vec2<i32>(2);
#else
    let base_t = vec2<i32>(wg.xy) * 16 - vec2<i32>(2);
#endif
    // This thread's (at most 2) texels of the D_1 tile, also loaded up front.
    var d1_tex: array<vec3<f32>, 2>;
    for (var k = 0u; k < 2u; k++) {
        let n = li + 256u * k;
        let t = vec2<i32>(i32(n % CT), i32(n / CT));
        let c = clamp(base_t + t, vec2<i32>(0), size1 - vec2<i32>(1));
        d1_tex[k] = textureLoad(d1, c, 0).rgb;
    }
#ifdef FUSE_UP
    // U_1 = D_1 + tent3x3(U_2) (what PASS_UP computes, with bilinear samples at (c + 0.5) / 2
    // in U_2 texels), built here for the tile only. The level-2 texels any tile texel reaches
    // (clamped to the level) lie in [base2, base2 + C2).
    let size2 = vec2<i32>(textureDimensions(u2));
    let base2 = (base_t >> vec2<u32>(1u)) - vec2<i32>(2);
    if (li < C2 * C2) {
        let s = vec2<i32>(i32(li % C2), i32(li / C2));
        let q = clamp(base2 + s, vec2<i32>(0), size2 - vec2<i32>(1));
        x_st(li, textureLoad(u2, q, 0).rgb);
    }
    workgroupBarrier();
    for (var n = li; n < C2 * CT; n += 256u) {
        let r = n / CT;
        let cx = clamp(base_t.x + i32(n % CT), 0, size1.x - 1);
        let q = f32(cx) * 0.5 - 0.25;
        let i = i32(floor(q));
        let w = tent_weights(q - f32(i));
        var acc = vec3<f32>(0.0);
        for (var j = 0; j < 4; j++) {
            let k = clamp(i - 1 + j, 0, size2.x - 1) - base2.x;
            acc += w[j] * x_ld(r * C2 + u32(k));
        }
        y_st(n, acc);
    }
    workgroupBarrier();
#endif
    for (var k = 0u; k < 2u; k++) {
        let n = li + 256u * k;
        if (n >= CT * CT) {
            break;
        }
        let t = vec2<i32>(i32(n % CT), i32(n / CT));
        let c = clamp(base_t + t, vec2<i32>(0), size1 - vec2<i32>(1));
        var u = d1_tex[k];
#ifdef FUSE_UP
        let q = f32(c.y) * 0.5 - 0.25;
        let i = i32(floor(q));
        let w = tent_weights(q - f32(i));
        var acc = vec3<f32>(0.0);
        for (var j = 0; j < 4; j++) {
            let k = clamp(i - 1 + j, 0, size2.y - 1) - base2.y;
            acc += w[j] * y_ld(u32(k) * CT + u32(t.x));
        }
        // as PASS_UP stores it (rgba16float storage clamps to [0, F16_MAX])
        u = clamp(u + acc, vec3<f32>(0.0), vec3<f32>(F16_MAX));
#endif
        x_st(n, u);
    }
    workgroupBarrier();
    // Tent of bilinear samples of U_1 at full resolution, separably: rows first, two adjacent
    // pixel columns per item (their taps span 5 tile texels).
    for (var n = li; n < CT * 16u; n += 256u) {
        let r = n / 16u;
        let px = (n % 16u) * 2u;
        let q0 = level1_q(origin.x + px, base_t.x);
        let q1 = level1_q(origin.x + px + 1u, base_t.x);
        let i0 = i32(floor(q0));
        let i1 = i32(floor(q1));
        let row = r * CT + u32(i0 - 1);
        let v0 = x_ld(row);
        let v1 = x_ld(row + 1u);
        let v2 = x_ld(row + 2u);
        let v3 = x_ld(row + 3u);
        let v4 = x_ld(min(row + 4u, r * CT + CT - 1u));
        let w0 = tent_weights(q0 - f32(i0));
        let w1 = tent_weights(q1 - f32(i1));
        y_st(r * HS + px, dot5(w0, false, v0, v1, v2, v3, v4));
        y_st(r * HS + px + 1u, dot5(w1, i1 > i0, v0, v1, v2, v3, v4));
    }
    workgroupBarrier();
    // Columns, one 2x2 quad per thread.
    let cx = lid.x * 2u;
    let y0 = origin.y + lid.y * 2u;
    let q0 = level1_q(y0, base_t.y);
    let q1 = level1_q(y0 + 1u, base_t.y);
    let i0 = i32(floor(q0));
    let i1 = i32(floor(q1));
    let w0 = tent_weights(q0 - f32(i0));
    let w1 = tent_weights(q1 - f32(i1));
    let s1 = i1 > i0;
    let top = u32(i0 - 1) * HS + cx;
    let last_row = (CT - 1u) * HS + cx;
    var top_base = array<vec4<f32>, 2>(b00, b10);
    var bottom_base = array<vec4<f32>, 2>(b01, b11);
    for (var k = 0u; k < 2u; k++) {
        let col = top + k;
        let v0 = y_ld(col);
        let v1 = y_ld(col + HS);
        let v2 = y_ld(col + 2u * HS);
        let v3 = y_ld(col + 3u * HS);
        let v4 = y_ld(min(col + 4u * HS, last_row + k));
        let x = vec2<u32>(origin.x + cx + k, y0);
        composite_store(x, top_base[k], dot5(w0, false, v0, v1, v2, v3, v4));
        composite_store(x + vec2<u32>(0u, 1u), bottom_base[k], dot5(w1, s1, v0, v1, v2, v3, v4));
    }
}

#endif
