// HDR bloom: one file, one entry point per def (PASS_DOWN_FIRST, PASS_DOWN, PASS_DOWN_PAIR,
// PASS_TAIL, PASS_TAIL_CHAIN, PASS_UP, PASS_UP_CHAIN, PASS_COMPOSITE); the node records them as
// dispatches of one compute pass.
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
//                    BILINEAR_MEANS (no THRESHOLD, not GATHER_ONCE): each mean is one
//                    bilinear sample at the block's shared corner, kept where every channel
//                    lies in [0, F16_MAX] and otherwise recomputed from the gathers.
//                    GATHER_ONCE: the tile texels are gathered once (3 textureGathers per
//                    aligned 2x2 block) into shared memory and every mean is taken from there
//                    (else each mean gathers its own 4 texels, so every texel is read twice).
//   PASS_DOWN        level k-1 -> level k: the same 13 taps, as bilinear samples at texel
//                    corners (exact 2x2 means).
//   PASS_DOWN_PAIR   level k-1 -> levels k and k+1 in one dispatch: a workgroup computes the
//                    36x36 level-k texels under its 16x16 level-(k+1) outputs (its 32x32 own
//                    texels plus a 2-texel halo, each as PASS_DOWN) into shared memory,
//                    stores its own ones, then the 13 taps of level k+1 from shared memory.
//   PASS_TAIL        the last two levels and the first up step in one dispatch: level t-1 ->
//                    U_t = D_t + tent3x3(D_{t+1}) (t + 1 = n), D_t and D_{t+1} only in shared
//                    memory (28x28 and 12x12 texels under 16x16 outputs).
//                    MEANS_GRID (with SMALL_TILE, pairs and tail): the first level's region
//                    from a grid of the level below's 2x2 means in shared memory (one
//                    bilinear sample each, 925 for 400 texels) instead of 13 samples a texel.
//   PASS_TAIL_CHAIN  the tail and an up chain of 3 in one dispatch (MEANS_GRID): from level
//                    t-1, D_t (20x20, from the means grid) and D_{t+1} (8x8), U_t (8x8), then
//                    U_{t-1}, U_{t-2} regions and U_{t-3} written, all under 16x16 outputs.
//   PASS_UP          U_k = D_k + tent3x3(U_{k+1}) (bilinear samples of the coarser level, as
//                    4 bilinear samples: tent_pairs), for k >= 1 (U_n = D_n); U_1 is always
//                    rgba16float (MIP_RG11B10 chains too).
//   PASS_UP_CHAIN    U_k from U_{k+m} in one dispatch (m = 2; UP_CHAIN3: 3, UP_CHAIN4: 4): the
//                    texels of U_{k+m-1} .. U_{k+1} under 16x16 outputs (12x12, 10x10, 8x8:
//                    the regions shrink toward the coarser levels) into shared memory, the
//                    coarsest as PASS_UP, each finer one as D + tent3x3 of the one above with
//                    the tent's 4x4 texel weights read from shared memory, then U_k.
// The fused passes (Rgba16Float chains) clamp every level's coordinates to its extent before
// they compute a texel, which is what the sampler's clamp-to-edge does in the unfused chain;
// their intermediate levels stay f32 (the unfused chain rounds each level to f16).
//   PASS_COMPOSITE   out = base_scale * color + glow_scale * tent3x3(U_1) at full resolution,
//                    one invocation per pixel (4 bilinear samples of U_1, or of D_1 with one
//                    level). IN_PLACE: the color is bound read_write and loaded at the pixel
//                    written; otherwise it is read from the copy. PX2 (composite and
//                    PASS_UP): 2x2 outputs per invocation, 16 apart.
// FIRST_BOX (max_mip_dimension): level 1 is the target reduced by first_factor = f > 2 (a power
// of two) instead of 2. PASS_DOWN_FIRST then takes its means over f x f blocks of the target
// (tile texels are (f/2)x(f/2) block means; each texel sanitized and prefiltered before the
// mean) and applies the same 13 taps / Karis groups: the f = 2 filter
// with every step scaled by f/2, so level-1 texel X covers target texels fX..fX+f-1.
// PASS_COMPOSITE maps pixel x to level-1 coordinate (x + 0.5) / f (exact: ldexp).
// Mip outputs: MIP_RG11B10 packs texels into a storage buffer (copied into the Rg11b10Ufloat
// mip afterwards), MIP_STORE_RG11B10 stores rg11b10ufloat directly (devices that can), otherwise
// rgba16float storage. Copy/color formats: COPY_RGBA32F, OUT_RGBA32F.
// Workgroup storage stays within WebGPU's default 16 KiB (one array per channel).
// Params (sfumato::bloom) must stay in sync with `BloomParams` in src/effects/glow/node.rs.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{
    sanitize_glow, sanitize_base, luma, tent_weights, clamp_to, region_texel, next_origin, Params,
}

@group(0) @binding(0) var<uniform> params: Params;

/// The 4 bilinear samples that evaluate the 3x3 tent of bilinear samples around texel-centre
/// coordinate q (q = i + fr, i = floor(q)): each pair of the 4 1D texel weights (tent_weights)
/// is one linear sample at the pair's weighted position (clamp-to-edge addressing clamps each
/// texel as the 9 samples would). `pos` = (xa, xb, ya, yb) in texel units (texel t's centre at
/// t + 0.5), `w` = (ax, bx, ay, by) the pair weights (each >= 1/4). Hardware sample positions
/// are quantised (8 fractional bits on most GPUs), so the pair split is exact only to ~2^-9.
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

/// tent_pairs at the texel-centre coordinate q = (x + 0.5) / 2 - 0.5 of texel `x` of the level
/// twice as fine (the exact 2x upsample), without its divisions: even x = 2j has i = j - 1,
/// fr = 3/4 (pairs at j - 2/3 and j + 4/5, weights 3/8 and 5/8), odd x = 2j + 1 has i = j,
/// fr = 1/4 (j + 1/5 and j + 5/3, weights 5/8 and 3/8).
fn tent_pairs_2x(x: vec2<u32>) -> TentPairs {
    let j = vec2<f32>(x >> vec2<u32>(1u));
    let odd = (x & vec2<u32>(1u)) == vec2<u32>(1u);
    let pa = j + select(vec2<f32>(-2.0 / 3.0), vec2<f32>(0.2), odd);
    let pb = j + select(vec2<f32>(0.8), vec2<f32>(5.0 / 3.0), odd);
    let wa = select(vec2<f32>(0.375), vec2<f32>(0.625), odd);
    let wb = vec2<f32>(1.0) - wa;
    return TentPairs(vec4<f32>(pa.x, pb.x, pa.y, pb.y), vec4<f32>(wa.x, wb.x, wa.y, wb.y));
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
#ifdef MIP_STORE_RG11B10
/// Non-negative finite `x` rounded to `mbits` mantissa bits (half up), so the store's own
/// conversion (round-to-nearest or toward zero: implementation-defined) has nothing to round.
fn round_mantissa(x: f32, mbits: u32) -> f32 {
    let drop = 23u - mbits;
    let b = bitcast<u32>(x) + (1u << (drop - 1u));
    return bitcast<f32>(b & ~((1u << drop) - 1u));
}
#endif

/// A level texel as stored: clamped to [0, the format's largest finite value] (MIP_STORE_RG11B10:
/// 65024 for red and green, 64512 for blue, so no store rounds up to +Inf, and rounded to the
/// format's 6/6/5 mantissa bits; below 2^-14 the format's denormals take the store's rounding).
fn mip_texel(v: vec3<f32>) -> vec4<f32> {
#ifdef MIP_STORE_RG11B10
    let c = clamp(v, vec3<f32>(0.0), vec3<f32>(65024.0, 65024.0, 64512.0));
    let r = vec3<f32>(round_mantissa(c.x, 6u), round_mantissa(c.y, 6u), round_mantissa(c.z, 5u));
    return vec4<f32>(r, 1.0);
#else
    return vec4<f32>(clamp(v, vec3<f32>(0.0), vec3<f32>(F16_MAX)), 1.0);
#endif
}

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
#ifdef MIP_STORE_RG11B10
@group(0) @binding(1) var mip_out: texture_storage_2d<rg11b10ufloat, write>;
#else
@group(0) @binding(1) var mip_out: texture_storage_2d<rgba16float, write>;
#endif

fn write_mip(p: vec2<u32>, v: vec3<f32>) {
    textureStore(mip_out, vec2<i32>(p), mip_texel(v));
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

/// The fused copy: the color texels of the span.x x span.y block from `q0` that lie in the
/// target, sanitized, into the node's copy (invocation `li` of 256 takes every 256th).
fn copy_block(q0: vec2<i32>, span: vec2<i32>, li: u32) {
    let size = vec2<i32>(params.src_size);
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

#ifdef FIRST_BOX
// FIRST_BOX keeps the tile of block means: each target texel is read once.
// 16x16 outputs per workgroup: a 36x36 tile (32 texels + 2 each side), one channel per array
// (15.2 KiB, within WebGPU's 16 KiB of workgroup storage). After the tile is loaded, the same
// storage holds the 2x2 means the 13 taps read: NA x NA "aligned" means (corners at odd tile
// coordinates) from index 0, then NO x NO "odd" means (even coordinates) from index NA * NA.
// FIRST_BOX_SMALL: 8x8 outputs per workgroup of the same 256 invocations, a 20x20 tile
// (4.7 KiB): four times the workgroups, 1.6 tile texels an invocation where 16x16 take 5.1 (more
// halo: 400 tile texels for 64 outputs where 1296 serve 256), the 13 taps on 64 invocations.
const OUT_SIDE: u32 = 8u;
const TILE: u32 = 20u;
const NA: u32 = 10u;
const NO: u32 = 9u;
const TILE_LEN: u32 = 400u;
const MEANS_N: u32 = NA * NA + NO * NO;
var<workgroup> tile_r: array<f32, TILE_LEN>;
var<workgroup> tile_g: array<f32, TILE_LEN>;
var<workgroup> tile_b: array<f32, TILE_LEN>;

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

#ifdef BILINEAR_MEANS
// BILINEAR_MEANS: each 2x2 block of a tile texel's hb x hb target texels is one bilinear
// sample at the block's shared corner, kept where every channel lies in [0, F16_MAX] and
// otherwise recomputed from the block's sanitized loads (as PASS_DOWN_FIRST's gathers do).
@group(0) @binding(5) var samp: sampler;

/// Mean of the sanitized target texels t .. t + (1, 1) (each clamped to the target): what
/// checked_mean falls back to.
fn block_mean(t: vec2<i32>) -> vec3<f32> {
    let hi = vec2<i32>(params.src_size) - vec2<i32>(1);
    let a = sanitize_glow(textureLoad(src, clamp(t, vec2<i32>(0), hi), 0));
    let b = sanitize_glow(textureLoad(src, clamp(t + vec2<i32>(1, 0), vec2<i32>(0), hi), 0));
    let c = sanitize_glow(textureLoad(src, clamp(t + vec2<i32>(0, 1), vec2<i32>(0), hi), 0));
    let d = sanitize_glow(textureLoad(src, clamp(t + vec2<i32>(1, 1), vec2<i32>(0), hi), 0));
    return 0.25 * (a + b + c + d);
}

/// Tile texel `i` (tile coordinates from `origin`; hb x hb target texels from (origin + t) hb,
/// hb = 2^sh >= 2): the mean of its (hb / 2)^2 checked block samples.
fn box_texel(origin: vec2<i32>, i: u32, sh: i32) -> vec3<f32> {
    let hb = 1 << u32(sh);
    let b0 = (origin + vec2<i32>(i32(i % TILE), i32(i / TILE))) * hb;
    var acc = vec3<f32>(0.0);
    for (var dy = 0; dy < hb; dy += 2) {
        for (var dx = 0; dx < hb; dx += 2) {
            let t = b0 + vec2<i32>(dx, dy);
            acc += checked_mean(corner_sample(t), t);
        }
    }
    return ldexp(acc, vec3<i32>(-2 * (sh - 1)));
}
#endif

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let size = vec2<i32>(params.src_size);
    // the workgroup's interior tile texels (2 * OUT_SIDE a side) and the tile's 2-texel halo
    let inner = i32(2u * OUT_SIDE);
    let origin = vec2<i32>(wg.xy) * inner - vec2<i32>(2);
    // Tile texels are means of hb x hb target blocks (hb = f / 2 = 2^sh), in tile coordinates
    // `origin + t` of that half-factor grid; interior ones are this workgroup's to copy.
    let sh = i32(countTrailingZeros(params.first_factor)) - 1;
    let hb = 1 << u32(sh);
#ifdef BILINEAR_MEANS
    if (sh == 1) {
        // f = 4: one sample a tile texel, all of the invocation's (the last round's beyond
        // the tile clamped to its last texel) issued before any check
        let last = TILE_LEN - 1u;
        let rounds = 2u;
        var c: array<vec2<i32>, 2>;
        var s: array<vec3<f32>, 2>;
        for (var k = 0u; k < rounds; k++) {
            let i = min(li + 256u * k, last);
            c[k] = (origin + vec2<i32>(i32(i % TILE), i32(i / TILE))) * 2;
            s[k] = corner_sample(c[k]);
        }
        for (var k = 0u; k < rounds; k++) {
            if (li + 256u * k <= last) {
                tile_st(li + 256u * k, checked_mean(s[k], c[k]));
            }
        }
    } else {
        for (var i = li; i < TILE_LEN; i += 256u) {
            tile_st(i, box_texel(origin, i, sh));
        }
    }
#ifndef IN_PLACE
    // the copy of the target texels under the workgroup's interior tile texels
    copy_block((origin + vec2<i32>(2)) * hb, vec2<i32>(inner * hb), li);
#endif
#else
    for (var i = li; i < TILE_LEN; i += 256u) {
        let t = vec2<i32>(i32(i % TILE), i32(i / TILE));
        let b0 = (origin + t) * hb;
#ifndef IN_PLACE
        let inside = all(t >= vec2<i32>(2)) && all(t < vec2<i32>(inner + 2));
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
#endif
    workgroupBarrier();
    // The 2x2 means (MEANS_N: 613 < 3 * 256 of them; FIRST_BOX_SMALL: 181 < 256), then the
    // tile storage holds them.
    var m0 = vec3<f32>(0.0);
    if (li < MEANS_N) {
        m0 = grid_mean(li);
    }
    workgroupBarrier();
    if (li < MEANS_N) {
        tile_st(li, m0);
    }
    workgroupBarrier();
    // the 8x8 outputs on the first 64 invocations
    let lp = vec2<u32>(li % OUT_SIDE, li / OUT_SIDE);
    let x = wg.xy * OUT_SIDE + lp;
    if (li >= OUT_SIDE * OUT_SIDE || any(x >= params.dst_size)) {
        return;
    }
    // The 13 taps at corner offsets in [-2, 2] around corner 2x+1 of the level below: even
    // offsets are aligned means, odd ones odd means.
    write_mip(x, taps13(lp));
}
#else
// 32x8 outputs per workgroup (a warp reads one row of means: no bank conflicts; FIRST_TALL:
// 32x16). The 13 taps read 2x2 means of the prefiltered level-0 texels over a 68x20 tile (64x16 texels + 2 each side): NA_X x NA_Y "aligned" means (top-left
// tile texel 2A) from index 0, then NO_X x NO_Y "odd" means (top-left 2B + 1) from NA. Each mean
// is computed straight from the source (3 textureGathers of its 2x2 texels; MANUAL_BILINEAR:
// textureLoads), sanitized and prefiltered per texel, and stored once: 7.5 KiB in all.
// FIRST_TALL: 32x16 outputs per workgroup, two per invocation (rows lid.y and lid.y + 8), over a
// 68x36 tile: 612 aligned + 561 odd means (13.7 KiB), 4.6 per invocation where 32x8 take 2.5.
const NA_X: u32 = 34u;
const NO_X: u32 = 33u;
const ROWS: u32 = 8u;
const NA_Y: u32 = 10u;
const NO_Y: u32 = 9u;
const NA: u32 = 340u;
const MEANS: u32 = 637u;
const TILE_LEN: u32 = MEANS;
var<workgroup> tile_r: array<f32, TILE_LEN>;
var<workgroup> tile_g: array<f32, TILE_LEN>;
var<workgroup> tile_b: array<f32, TILE_LEN>;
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

#ifdef BILINEAR_MEANS
/// block_mean through the bilinear sample (checked_mean).
fn fast_mean(t: vec2<i32>) -> vec3<f32> {
    return checked_mean(corner_sample(t), t);
}
#endif


/// Top-left tile texel of mean `n`: aligned (2A) for n < NA, odd (2B + 1) after.
fn mean_corner(n: u32) -> vec2<i32> {
    if (n < NA) {
        return 2 * vec2<i32>(i32(n % NA_X), i32(n / NA_X));
    }
    let o = n - NA;
    return 2 * vec2<i32>(i32(o % NO_X), i32(o / NO_X)) + vec2<i32>(1);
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
    let origin = vec2<i32>(wg.xy) * vec2<i32>(64, 2 * i32(ROWS)) - vec2<i32>(2);
    // all three means' gathers issued before any store (the third clamped to the last mean:
    // MEANS = 637 < 3 * 256)
    let n2 = li + 512u;
#ifdef BILINEAR_MEANS
    // the three samples issued before any check (a failed check gathers that block)
    let c0 = origin + mean_corner(li);
    let c1 = origin + mean_corner(li + 256u);
    let c2 = origin + mean_corner(min(n2, MEANS - 1u));
    let s0 = corner_sample(c0);
    let s1 = corner_sample(c1);
    let s2 = corner_sample(c2);
    let m0 = checked_mean(s0, c0);
    let m1 = checked_mean(s1, c1);
    let m2 = checked_mean(s2, c2);
#else
    let m0 = block_mean(origin + mean_corner(li));
    let m1 = block_mean(origin + mean_corner(li + 256u));
    let m2 = block_mean(origin + mean_corner(min(n2, MEANS - 1u)));
#endif
    tile_st(li, m0);
    tile_st(li + 256u, m1);
    if (n2 < MEANS) {
        tile_st(n2, m2);
    }
#ifndef IN_PLACE
    // Fused copy: the target texels under the workgroup's 64x16 interior tile texels.
    copy_block(origin + vec2<i32>(2), vec2<i32>(64, 2 * i32(ROWS)), li);
#endif
    workgroupBarrier();
    let x = wg.xy * vec2<u32>(32u, ROWS) + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    // The 13 taps at corner offsets in [-2, 2] around corner 2x+1 of the level below: even
    // offsets are aligned means, odd ones odd means.
    write_mip(x, taps13(lid.xy));
}
#endif

#ifdef BILINEAR_MEANS
// Shared by both variants (each declares samp and its block_mean).
/// The bilinear sample at the corner shared by the 2x2 tile texels from `t` (global tile
/// coordinates, clamp-to-edge as block_mean): their exact mean, one texture instruction where
/// block_mean takes three gathers (FIRST_BOX: four loads).
fn corner_sample(t: vec2<i32>) -> vec3<f32> {
    let uv = vec2<f32>(t + vec2<i32>(1)) * params.inv_src;
    return textureSampleLevel(src, samp, uv, 0.0).rgb;
}

/// `m` (corner_sample(t)) where each channel lies in [0, F16_MAX] (a NaN fails both tests),
/// else the mean of the block's sanitized texels (block_mean): a negative, NaN or infinite
/// texel never reaches the chain through a mean it spoils.
fn checked_mean(m: vec3<f32>, t: vec2<i32>) -> vec3<f32> {
    if (all(m >= vec3<f32>(0.0)) && all(m <= vec3<f32>(F16_MAX))) {
        return m;
    }
    return block_mean(t);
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
#endif

// MEANS_13 (set by the node for PASS_DOWN_FIRST and MEANS_GRID passes): the 13 taps from a
// grid of 2x2 means in shared memory, through the pass's `aligned` and `odd`.
#ifdef MEANS_13
#ifdef KARIS
fn karis(v: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + luma(v));
}
#endif

/// The 13 taps of the output at local position `p` from the 2x2 means in shared memory
/// (the pass's `aligned`, `odd`): 5 groups of 4 corner taps, weights 0.5 and 4 x 0.125 (KARIS:
/// each group also weighted by 1 / (1 + luma)).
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
// The 13 taps of a level from the texture of the level below.
// DOWN_TEX: PASS_DOWN or PASS_DOWN_PAIR or PASS_TAIL (the exactly-one pass def excludes the others)
#ifndef PASS_DOWN_FIRST
#ifndef PASS_UP
#ifndef PASS_UP_CHAIN
#ifndef PASS_COMPOSITE
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn tap(c: vec2<f32>, dx: f32, dy: f32) -> vec3<f32> {
    return textureSampleLevel(src, samp, (c + vec2<f32>(dx, dy)) * params.inv_src, 0.0).rgb;
}

/// Texel `x` of the level above `src`: the 13 taps as bilinear samples at the corners of
/// `src`'s texels (exact 2x2 means; clamp-to-edge addressing clamps each texel).
fn down13_tex(x: vec2<u32>) -> vec3<f32> {
    let c = vec2<f32>(x) * 2.0 + vec2<f32>(1.0);
    let inner = tap(c, -1.0, -1.0) + tap(c, 1.0, -1.0) + tap(c, -1.0, 1.0) + tap(c, 1.0, 1.0);
    let cross = tap(c, 0.0, -2.0) + tap(c, -2.0, 0.0) + tap(c, 2.0, 0.0) + tap(c, 0.0, 2.0);
    let diag = tap(c, -2.0, -2.0) + tap(c, 2.0, -2.0) + tap(c, -2.0, 2.0) + tap(c, 2.0, 2.0);
    return 0.125 * (tap(c, 0.0, 0.0) + inner) + 0.0625 * cross + 0.03125 * diag;
}
#endif
#endif
#endif
#endif

// A square region of the finer level, FINE_W texels a side, one array per channel; down6x6
// applies the 13 taps to it.
// FINE_REGION: PASS_DOWN_PAIR or PASS_TAIL (the exactly-one pass def excludes the others)
#ifndef PASS_DOWN_FIRST
#ifndef PASS_DOWN
#ifndef PASS_UP
#ifndef PASS_UP_CHAIN
#ifndef PASS_COMPOSITE
#ifdef PASS_DOWN_PAIR
const FINE_LEN: u32 = GRID_LEN;
#else
const FINE_LEN: u32 = FINE_W * FINE_W;
#endif
var<workgroup> fine_r: array<f32, FINE_LEN>;
var<workgroup> fine_g: array<f32, FINE_LEN>;
var<workgroup> fine_b: array<f32, FINE_LEN>;

fn fine_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(fine_r[i], fine_g[i], fine_b[i]);
}

fn fine_st(i: u32, v: vec3<f32>) {
    fine_r[i] = v.x;
    fine_g[i] = v.y;
    fine_b[i] = v.z;
}

/// The 13 taps over the 6x6 region texels from index `o` (top-left): texel X of the coarser
/// level reads texels 2X-2..2X+3. As texel weights the 13 taps are separable sums,
/// W = (a a^T + b b^T) / 8 with a = (1, 1, 2, 2, 1, 1) / 4 (the 3x3 corner grid, weights 1/2,
/// 1, 1/2, each corner the mean of 2 texels) and b = (0, 1, 1, 1, 1, 0) / 2 (the 4 inner
/// corners).
fn down6x6(o: u32) -> vec3<f32> {
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < 6u; j++) {
        let r = o + j * FINE_W;
        let x0 = fine_ld(r);
        let x1 = fine_ld(r + 1u);
        let x2 = fine_ld(r + 2u);
        let x3 = fine_ld(r + 3u);
        let x4 = fine_ld(r + 4u);
        let x5 = fine_ld(r + 5u);
        let ra = 0.25 * (x0 + x1 + x4 + x5) + 0.5 * (x2 + x3);
        let rb = 0.5 * (x1 + x2 + x3 + x4);
        let aj = select(0.25, 0.5, j == 2u || j == 3u);
        let bj = select(0.5, 0.0, j == 0u || j == 5u);
        acc += aj * ra + bj * rb;
    }
    return 0.125 * acc;
}
#endif
#endif
#endif
#endif
#endif

#ifdef PASS_DOWN_PAIR
// MEANS_GRID (PASS_DOWN_PAIR and PASS_TAIL with SMALL_TILE: FINE_W = 20): the fine region from
// a grid of the 2x2 means of the level below it, one bilinear sample at a texel corner each,
// where the 13 taps per texel take 13 samples: GA x GA "aligned" means (corner 2A + 1, A from
// f0 - 1) from index 0, GO x GO "odd" ones (corner 2B + 2, B from f0 - 1) from GA^2 (925
// samples for the 400 texels). The region then replaces the grid in the same storage
// (10.8 KiB).
const GA: u32 = FINE_W + 2u;
const GO: u32 = FINE_W + 1u;
const GRID_LEN: u32 = GA * GA + GO * GO;

fn aligned(a: vec2<u32>) -> vec3<f32> {
    return fine_ld(a.y * GA + a.x);
}

fn odd(b: vec2<u32>) -> vec3<f32> {
    return fine_ld(GA * GA + b.y * GO + b.x);
}

/// Fine texel `i` of the region from `f0` (its coordinate clamped to the level of size `size`,
/// as clamp-to-edge): its grid position (the coordinate relative to f0).
fn grid_pos(f0: vec2<i32>, i: u32, size: vec2<u32>) -> vec2<u32> {
    let x = clamp_to(f0 + vec2<i32>(i32(i % FINE_W), i32(i / FINE_W)), size);
    return vec2<u32>(vec2<i32>(x) - f0);
}

/// Mean `n` of the grid from `f0`: one bilinear sample at its texel corner.
fn grid_mean(f0: vec2<i32>, n: u32) -> vec3<f32> {
    var c: vec2<i32>;
    if (n < GA * GA) {
        c = 2 * (f0 + vec2<i32>(i32(n % GA), i32(n / GA))) - vec2<i32>(1);
    } else {
        let o = n - GA * GA;
        c = 2 * (f0 + vec2<i32>(i32(o % GO), i32(o / GO)));
    }
    return textureSampleLevel(src, samp, vec2<f32>(c) * params.inv_src, 0.0).rgb;
}

/// Fills fine[0..FINE_W^2) with the region from `f0` of the level of size `size` above `src`
/// (each texel as down13_tex gives it), for the whole workgroup (ends with a barrier).
fn fine_from_grid(f0: vec2<i32>, li: u32, size: vec2<u32>) {
    // all four samples issued before any store (the fourth clamped: GRID_LEN = 925 < 4 * 256)
    let n3 = li + 768u;
    let s0 = grid_mean(f0, li);
    let s1 = grid_mean(f0, li + 256u);
    let s2 = grid_mean(f0, li + 512u);
    let s3 = grid_mean(f0, min(n3, GRID_LEN - 1u));
    fine_st(li, s0);
    fine_st(li + 256u, s1);
    fine_st(li + 512u, s2);
    if (n3 < GRID_LEN) {
        fine_st(n3, s3);
    }
    workgroupBarrier();
    // FINE_W^2 = 400 texels: two per invocation at most
    let n1 = li + 256u;
    let v0 = taps13(grid_pos(f0, li, size));
    var v1 = vec3<f32>(0.0);
    if (n1 < FINE_W * FINE_W) {
        v1 = taps13(grid_pos(f0, n1, size));
    }
    workgroupBarrier();
    fine_st(li, v0);
    if (n1 < FINE_W * FINE_W) {
        fine_st(n1, v1);
    }
    workgroupBarrier();
}
#endif

// Regions of coarser levels under a 16x16 tile of outputs, one flat array per channel, and the
// tent of bilinear samples evaluated from a region with exact texel weights. A region of level
// j+1 under the region [o, e] of level j is [((2o - 1) >> 2) - 1, ((2e - 1) >> 2) + 2] (the
// texels i-1..i+2 of the tent at i = floor((x + 0.5) / 2 - 0.5)): from the tile at 16 w,
// 12 texels from 8 w - 2, then 10 from 4 w - 3, then 8 from 2 w - 3.
// REGION: PASS_TAIL or PASS_UP_CHAIN (the exactly-one pass def excludes the others)
#ifndef PASS_DOWN_FIRST
#ifndef PASS_DOWN
#ifndef PASS_DOWN_PAIR
#ifndef PASS_UP
#ifndef PASS_COMPOSITE
#ifdef PASS_TAIL
const REG_LEN: u32 = 144u;
#endif
#ifdef PASS_UP_CHAIN
const REG_LEN: u32 = 308u;
#endif
var<workgroup> reg_r: array<f32, REG_LEN>;
var<workgroup> reg_g: array<f32, REG_LEN>;
var<workgroup> reg_b: array<f32, REG_LEN>;

fn reg_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(reg_r[i], reg_g[i], reg_b[i]);
}

fn reg_st(i: u32, v: vec3<f32>) {
    reg_r[i] = v.x;
    reg_g[i] = v.y;
    reg_b[i] = v.z;
}

/// tent3x3 of the coarser level at texel `x` of the finer one, from the coarser level's region
/// at origin `o`, `w` texels a row, from array index `base`: the 4x4 texels i-1..i+2 around
/// i = floor(q), q = (x + 0.5) / 2 - 0.5, with the weights of tent_weights.
fn tent_region(x: vec2<u32>, o: vec2<i32>, w: u32, base: u32) -> vec3<f32> {
    let q = (vec2<f32>(x) + vec2<f32>(0.5)) * 0.5 - vec2<f32>(0.5);
    let i = floor(q);
    let wx = tent_weights(q.x - i.x);
    let wy = tent_weights(q.y - i.y);
    let t = vec2<u32>(vec2<i32>(i) - vec2<i32>(1) - o);
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < 4u; j++) {
        let r = base + (t.y + j) * w + t.x;
        let row = wx.x * reg_ld(r) + wx.y * reg_ld(r + 1u) + wx.z * reg_ld(r + 2u)
            + wx.w * reg_ld(r + 3u);
        acc += wy[j] * row;
    }
    return acc;
}
#endif
#endif
#endif
#endif
#endif

#ifdef PASS_DOWN
@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    write_mip(id.xy, down13_tex(id.xy));
}
#endif

// PASS_DOWN_PAIR and PASS_TAIL: OUT_TILE x OUT_TILE outputs per workgroup of 256 invocations (16; with
// SMALL_TILE 8: four times the workgroups, each with less of its region per invocation).
// (OUT_TILE is declared for every pass; only these two read it.)
const OUT_TILE: u32 = 8u;

/// Output `n` (n < OUT_TILE^2) of the workgroup's tile, relative to the tile.
fn tile_pos(n: u32) -> vec2<u32> {
    return vec2<u32>(n % OUT_TILE, n / OUT_TILE);
}

#ifdef PASS_DOWN_PAIR
// dst_size: level k (written from the region), aux_size: level k+1 (mip_out2). The region of
// level k under the tile: 2 OUT_TILE + 4 texels a side from 2 OUT_TILE w - 2 (36: 15.2 KiB; 20).
const FINE_W: u32 = 2u * OUT_TILE + 4u;
#ifdef MIP_STORE_RG11B10
@group(0) @binding(7) var mip_out2: texture_storage_2d<rg11b10ufloat, write>;
#else
@group(0) @binding(7) var mip_out2: texture_storage_2d<rgba16float, write>;
#endif

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let origin = vec2<i32>(wg.xy * (2u * OUT_TILE)) - vec2<i32>(2);
#ifdef PASS_DOWN_PAIR
    fine_from_grid(origin, li, params.dst_size);
#endif
    for (var i = li; i < FINE_W * FINE_W; i += 256u) {
        let r = vec2<u32>(i % FINE_W, i / FINE_W);
        let c = origin + vec2<i32>(r);
#ifdef PASS_DOWN_PAIR
        let v = fine_ld(i);
#else
        let v = down13_tex(clamp_to(c, params.dst_size));
        fine_st(i, v);
#endif
        let own = all(r >= vec2<u32>(2u)) && all(r < vec2<u32>(FINE_W - 2u));
        if (own && all(c < vec2<i32>(params.dst_size))) {
            write_mip(vec2<u32>(c), v);
        }
    }
#ifndef PASS_DOWN_PAIR
    workgroupBarrier();
#endif
    if (li >= OUT_TILE * OUT_TILE) {
        return;
    }
    let t = tile_pos(li);
    let x = wg.xy * OUT_TILE + t;
    if (any(x >= params.aux_size)) {
        return;
    }
    let v = down6x6(2u * t.y * FINE_W + 2u * t.x);
    textureStore(mip_out2, vec2<i32>(x), mip_texel(v));
}
#endif

#ifdef PASS_TAIL
/// Texel `i` of the fine region, relative to its origin.
fn tile_texel(i: u32) -> vec2<i32> {
    return vec2<i32>(i32(i % FINE_W), i32(i / FINE_W));
}

// src: level t-1, dst_size: level t (= U_t, written), aux_size: level t+1 = n. D_t over
// texels a - 6 .. a + OUT_TILE + 5 (OUT_TILE + 12 a side: 28 or 20), the 13 taps of D_{t+1}'s region
// (OUT_TILE / 2 + 4 a side from a / 2 - 2: 12 or 8).
const FINE_W: u32 = OUT_TILE + 12u;
const COARSE_W: u32 = OUT_TILE / 2u + 4u;

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let a = wg.xy * OUT_TILE;
    let f0 = vec2<i32>(a) - vec2<i32>(6);
#ifdef PASS_DOWN_PAIR
    fine_from_grid(f0, li, params.dst_size);
#else
    // SMALL_TILE: FINE_W^2 = 400, both texels' samples issued before the stores (the second
    // clamped to the last texel)
    let i1 = li + 256u;
    let v0 = down13_tex(clamp_to(f0 + tile_texel(li), params.dst_size));
    let v1 = down13_tex(clamp_to(f0 + tile_texel(min(i1, FINE_W * FINE_W - 1u)), params.dst_size));
    fine_st(li, v0);
    if (i1 < FINE_W * FINE_W) {
        fine_st(i1, v1);
    }
    workgroupBarrier();
#endif
    let o1 = next_origin(vec2<i32>(a));
    if (li < COARSE_W * COARSE_W) {
        let cx = region_texel(li, COARSE_W, o1, params.aux_size);
        // its 6x6 texels of D_t start at 2 cx - 2
        let o = vec2<u32>(2 * vec2<i32>(cx) - vec2<i32>(2) - f0);
        reg_st(li, down6x6(o.y * FINE_W + o.x));
    }
    workgroupBarrier();
    if (li >= OUT_TILE * OUT_TILE) {
        return;
    }
    let t = tile_pos(li);
    let x = a + t;
    if (any(x >= params.dst_size)) {
        return;
    }
    let d = fine_ld((t.y + 6u) * FINE_W + t.x + 6u);
    write_mip(x, d + tent_region(x, o1, COARSE_W, 0u));
}
#endif



// ---------------------------------------------------------------- upsample
// U of a level from the texture of the level above.
// UP_TEX: PASS_UP or PASS_UP_CHAIN (the exactly-one pass def excludes the others)
#ifndef PASS_DOWN_FIRST
#ifndef PASS_DOWN
#ifndef PASS_DOWN_PAIR
#ifndef PASS_TAIL
#ifndef PASS_COMPOSITE
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;
@group(0) @binding(6) var add: texture_2d<f32>;

/// D_k (the level written) at `x`.
fn d_at0(x: vec2<u32>) -> vec3<f32> {
    return textureLoad(add, vec2<i32>(x), 0).rgb;
}

/// tent3x3 of `src` (the coarser level) at texel `x` of the finer level: the tent of 9
/// bilinear samples at p + {-1, 0, 1}^2 as 4 bilinear samples (tent_pairs).
fn up_tex(x: vec2<u32>) -> vec3<f32> {
    let p = (vec2<f32>(x) + vec2<f32>(0.5)) * 0.5;
    let t = tent_pairs(p - vec2<f32>(0.5));
    let s = params.inv_src;
    return t.w.z * (t.w.x * textureSampleLevel(src, samp, t.pos.xz * s, 0.0).rgb
        + t.w.y * textureSampleLevel(src, samp, t.pos.yz * s, 0.0).rgb)
        + t.w.w * (t.w.x * textureSampleLevel(src, samp, t.pos.xw * s, 0.0).rgb
        + t.w.y * textureSampleLevel(src, samp, t.pos.yw * s, 0.0).rgb);
}
#endif
#endif
#endif
#endif
#endif

#ifdef PASS_UP
/// Output texel `x` (the entry point is shared with the composite: PX_MAIN).
fn px_out(x: vec2<u32>) {
    if (any(x >= params.dst_size)) {
        return;
    }
    write_mip(x, d_at0(x) + up_tex(x));
}

#endif

#ifdef PASS_UP_CHAIN
// src: U_{k+m}; add: D_k, add2: D_{k+1}, add3: D_{k+2}, add4: D_{k+3}; dst_size: level k,
// aux_size, aux2_size, aux3_size: levels k+1, k+2, k+3. Regions in reg_*: U_{k+1} 12x12 from
// index 0, U_{k+2} 10x10 from 144, U_{k+3} 8x8 from 244.
@group(0) @binding(8) var add2: texture_2d<f32>;

/// D_{k+1}, D_{k+2}, D_{k+3} at `x`.
fn d_at1(x: vec2<u32>) -> vec3<f32> {
    return textureLoad(add2, vec2<i32>(x), 0).rgb;
}
#ifdef UP_CHAIN3
@group(0) @binding(9) var add3: texture_2d<f32>;

fn d_at2(x: vec2<u32>) -> vec3<f32> {
    return textureLoad(add3, vec2<i32>(x), 0).rgb;
}
#endif

@compute @workgroup_size(16, 16, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let a = wg.xy * 16u;
    let o1 = next_origin(vec2<i32>(a));
#ifdef UP_CHAIN3
    let o2 = next_origin(o1);
    if (li < 100u) {
        let cx = region_texel(li, 10u, o2, params.aux2_size);
        reg_st(144u + li, d_at2(cx) + up_tex(cx));
    }
    workgroupBarrier();
    if (li < 144u) {
        let cx = region_texel(li, 12u, o1, params.aux_size);
        reg_st(li, d_at1(cx) + tent_region(cx, o2, 10u, 144u));
    }
#else
    if (li < 144u) {
        let cx = region_texel(li, 12u, o1, params.aux_size);
        reg_st(li, d_at1(cx) + up_tex(cx));
    }
#endif
    workgroupBarrier();
    let x = a + lid.xy;
    if (any(x >= params.dst_size)) {
        return;
    }
    let base = d_at0(x);
    write_mip(x, base + tent_region(x, o1, 12u, 0u));
}
#endif

// ---------------------------------------------------------------- composite
#ifdef PASS_COMPOSITE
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

/// Level-1 texel-centre coordinate of pixel coordinate `x` (pixel centres at x + 0.5; level-1
/// texel t's centre at t): (x + 0.5) / f - 0.5.
fn level1_q(x: u32) -> f32 {
#ifdef FIRST_BOX
    return ldexp(f32(x) + 0.5, -i32(countTrailingZeros(params.first_factor))) - 0.5;
#else
    return (f32(x) + 0.5) * 0.5 - 0.5;
#endif
}

/// The color at `x` as the composite passes it through.
fn load_base(x: vec2<i32>) -> vec4<f32> {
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
    textureStore(out_tex, vec2<i32>(x), out);
}

// U_1 (D_1 with one level), its tent of bilinear samples evaluated per pixel as 4 bilinear
// samples (tent_pairs). One invocation per pixel, no workgroup memory: on an H100 this took
// 0.012 ms at 1920x1080 where a 32x32-pixel workgroup building the U_1 tile in shared memory
// took 0.050.
@group(0) @binding(2) var u1: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn u1_at(x: f32, y: f32) -> vec3<f32> {
    return textureSampleLevel(u1, samp, vec2<f32>(x, y) * params.inv_src, 0.0).rgb;
}

/// Output pixel `x` (the entry point is shared with PASS_UP: PX_MAIN).
fn px_out(x: vec2<u32>) {
    if (any(x >= params.dst_size)) {
        return;
    }
    let base = load_base(vec2<i32>(x));
    let t = tent_pairs(vec2<f32>(level1_q(x.x), level1_q(x.y)));
    let bloom = t.w.z * (t.w.x * u1_at(t.pos.x, t.pos.z) + t.w.y * u1_at(t.pos.y, t.pos.z))
        + t.w.w * (t.w.x * u1_at(t.pos.x, t.pos.w) + t.w.y * u1_at(t.pos.y, t.pos.w));
    composite_store(x, base, bloom);
}


#endif

// PX_MAIN: PASS_UP or PASS_COMPOSITE (the exactly-one pass def excludes the others): the entry
// point over the pass's `px_out`, one output per invocation or (PX2) 2x2 outputs 16 apart (each
// step's loads of a workgroup stay contiguous), 32x32 per workgroup.
#ifndef PASS_DOWN_FIRST
#ifndef PASS_DOWN
#ifndef PASS_DOWN_PAIR
#ifndef PASS_TAIL
#ifndef PASS_UP_CHAIN
@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    px_out(id.xy);
}
#endif
#endif
#endif
#endif
#endif
