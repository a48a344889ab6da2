// Bloom `down_first`: the target (level 0) -> level 1, the one kernel that reads the
// full-resolution glow source. f = 2: 32x8 outputs per workgroup; each 2x2 mean the 13 taps
// read is computed straight from the target (three textureGathers; MANUAL_BILINEAR, an
// Rgba32Float source: four textureLoads), every texel sanitized (non-finite -> 0, clamp to
// [0, F16_MAX]) and prefiltered (THRESHOLD: soft knee) before the mean, and stored once in
// shared memory; the 13-tap filter (CoD: 5 groups of 4 corner taps; KARIS: each group
// weighted by 1 / (1 + luma)) reads those. BILINEAR_MEANS (no THRESHOLD, a filterable source):
// each mean is one bilinear sample at the block's shared corner, kept where every channel lies
// in [0, F16_MAX] and otherwise recomputed from the gathers. Without IN_PLACE the workgroup also
// writes its target texels to the node's copy of the color (SEPARATE_SOURCE: read from the
// color, not the glow source).
// FIRST_BOX (max_mip_dimension): level 1 is the target reduced by first_factor = f > 2; 8x8
// outputs per workgroup from a 20x20 tile of (f/2)x(f/2) block means (each texel sanitized and
// prefiltered first), then the same 13 taps / Karis groups: the f = 2 filter with every step
// scaled by f/2, so level-1 texel X covers target texels fX..fX+f-1.
// Level stores: see sfumato::bloom_chain. Workgroup storage stays within 16 KiB.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{sanitize_glow, sanitize_base, luma, tent_weights, Params}
#import sfumato::tile::{clamp_to, region_texel, next_origin}
#import sfumato::bloom_chain::{params, write_mip}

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

// ---------------------------------------------------------------- first downsample
@group(0) @binding(2) var src: texture_2d<f32>;
#ifndef IN_PLACE
#ifdef SEPARATE_SOURCE
@group(0) @binding(3) var color: texture_2d<f32>;
#endif
#ifdef OUT_RGBA32F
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
// FIRST_BOX keeps the tile of block means: each target texel is read once. 8x8 outputs per
// workgroup of 256 invocations: a 20x20 tile (16 texels + 2 each side), one channel per array
// (4.7 KiB), 1.6 tile texels an invocation; the 13 taps on 64 invocations. After the tile is
// loaded, the same storage holds the 2x2 means the 13 taps read: NA x NA "aligned" means
// (corners at odd tile coordinates) from index 0, then NO x NO "odd" means (even coordinates)
// from index NA * NA.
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
fn down_first(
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
    // The 2x2 means (MEANS_N: 181 < 256 of them), then the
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
// 32x8 outputs per workgroup (a warp reads one row of means: no bank conflicts). The 13 taps read 2x2 means of the prefiltered level-0 texels over a 68x20 tile (64x16 texels + 2 each side): NA_X x NA_Y "aligned" means (top-left
// tile texel 2A) from index 0, then NO_X x NO_Y "odd" means (top-left 2B + 1) from NA. Each mean
// is computed straight from the source (3 textureGathers of its 2x2 texels; MANUAL_BILINEAR:
// textureLoads), sanitized and prefiltered per texel, and stored once: 7.5 KiB in all.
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
fn down_first(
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

// The 13 taps from the 2x2 means in shared memory, through `aligned` and `odd`.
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

