// HDR bloom: the whole down chain and the tail in one dispatch (BloomFusion::cascade).
//
// Every workgroup first computes one 32x8 tile of level 1 from the target, as PASS_DOWN_FIRST
// in bloom.wgsl does (the same 2x2 means, 13 taps, Karis groups, prefilter, fused copy). Each
// later step of the chain (the `stages` table: a down pair, a single down level or the tail,
// each as the bloom.wgsl pass of that name with SMALL_TILE and MEANS_GRID) is a grid of tiles
// whose inputs are a known set of tiles of the step before. A workgroup that finishes a tile
// counts it in each dependent tile's counter (one atomic add); the workgroup whose add
// completes a counter runs that tile itself, then counts it in turn. No workgroup waits for
// another, so the dispatch needs no forward-progress guarantee, and a level's tiles start as
// soon as their inputs exist while the rest of the level before is still being written: the
// dependent dispatches of the unfused chain and their drains are gone.
//
// The levels a later step reads (D_1 .. D_{t-1}, 0-based D_0 .. here 1-based) live in one
// storage buffer, two words a texel in two planes (pack_rgb: f16 bits of r, g; of b: each
// store of a warp one contiguous run), written and read with
// atomics (device-coherent: L2, never a stale cache line) and ordered by the device-scope
// storage barriers around the counters (release before the add, acquire after it). The
// counters reset themselves: the workgroup that completes one stores 0. The tail writes U_t
// (rgba16float texture) for the up chain; the up steps read the D levels from the buffer
// (D_BUF in bloom.wgsl).
//
// Params (sfumato::bloom) must stay in sync with `BloomParams` in src/effects/glow/node.rs,
// the stage table with `cascade_layout` there.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{
    sanitize_glow, sanitize_base, luma, tent_weights, clamp_to, region_texel, next_origin, pack_rgb,
    unpack_rgb, Params,
}

// down1's: src_size the target, dst_size D_0, inv_src, threshold, knee
@group(0) @binding(0) var<uniform> params: Params;
// U_t, written by the tail
@group(0) @binding(1) var u_out: texture_storage_2d<rgba16float, write>;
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
#ifndef MANUAL_BILINEAR
@group(0) @binding(5) var samp: sampler;
#endif
// the chain's D levels from each level's texel offset: the rg words (pack_rgb) of every texel,
// then the b words from lv_plane()
@group(0) @binding(11) var<storage, read_write> lv: array<atomic<u32>>;
// one counter per tile of every stage after the first
@group(0) @binding(12) var<storage, read_write> cnt: array<atomic<u32>>;
// stage s at 4 s: (kind, tiles x, tiles y, first counter), (read level w, h, offset, 0),
// (level w, h, offset, 0), (second level w, h, offset, 0); stage 0's second word's w: the
// texels of the level buffer (its b plane's first word)
@group(0) @binding(13) var<uniform> stages: array<vec4<u32>, 64>;

const KIND_DOWN1: u32 = 0u;
const KIND_PAIR: u32 = 1u;
const KIND_SINGLE: u32 = 2u;
const KIND_TAIL: u32 = 3u;

#ifdef KARIS
const KARIS_ON: bool = true;
#else
const KARIS_ON: bool = false;
#endif

// ---------------------------------------------------------------- shared memory
// One region for every stage: down1's 637 means, the grid's 925 means, then the 20x20 fine
// region in the same storage; reg: the tail's 8x8 of the last level. 13.3 KiB with the queue.
const SH_LEN: u32 = 925u;
var<workgroup> sh_r: array<f32, SH_LEN>;
var<workgroup> sh_g: array<f32, SH_LEN>;
var<workgroup> sh_b: array<f32, SH_LEN>;
var<workgroup> reg_r: array<f32, 64>;
var<workgroup> reg_g: array<f32, 64>;
var<workgroup> reg_b: array<f32, 64>;

fn sh_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(sh_r[i], sh_g[i], sh_b[i]);
}

fn sh_st(i: u32, v: vec3<f32>) {
    sh_r[i] = v.x;
    sh_g[i] = v.y;
    sh_b[i] = v.z;
}

fn reg_ld(i: u32) -> vec3<f32> {
    return vec3<f32>(reg_r[i], reg_g[i], reg_b[i]);
}

// ---------------------------------------------------------------- the level buffer
/// The word plane of the b values (the rg words fill the first: one word a texel each).
fn lv_plane() -> u32 {
    return stages[1].w;
}

fn lv_store(off: u32, w: u32, x: vec2<u32>, v: vec3<f32>) {
    let p = pack_rgb(clamp(v, vec3<f32>(0.0), vec3<f32>(F16_MAX)));
    let i = off + x.y * w + x.x;
    atomicStore(&lv[i], p.x);
    atomicStore(&lv[lv_plane() + i], p.y);
}

fn lv_load(off: u32, w: u32, x: vec2<u32>) -> vec3<f32> {
    let i = off + x.y * w + x.x;
    return unpack_rgb(vec2<u32>(atomicLoad(&lv[i]), atomicLoad(&lv[lv_plane() + i])));
}

// ---------------------------------------------------------------- the 13 taps
fn karis(v: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + luma(v));
}

/// The 13 taps of the output at local position `p` from 2x2 means in shared memory: aligned
/// means `ax` a row from index 0, odd ones `ox` a row from `ob` (bloom.wgsl's taps13; `k`:
/// the Karis group weights).
fn taps13(p: vec2<u32>, ax: u32, ob: u32, ox: u32, k: bool) -> vec3<f32> {
    let r0 = p.y * ax + p.x;
    let r1 = r0 + ax;
    let r2 = r1 + ax;
    let a = sh_ld(r0);
    let b = sh_ld(r0 + 1u);
    let cc = sh_ld(r0 + 2u);
    let f = sh_ld(r1);
    let g = sh_ld(r1 + 1u);
    let h = sh_ld(r1 + 2u);
    let kk = sh_ld(r2);
    let l = sh_ld(r2 + 1u);
    let m = sh_ld(r2 + 2u);
    let o0 = ob + p.y * ox + p.x;
    let d = sh_ld(o0);
    let e = sh_ld(o0 + 1u);
    let i = sh_ld(o0 + ox);
    let j = sh_ld(o0 + ox + 1u);
    let g0 = 0.25 * (d + e + i + j);
    let g1 = 0.25 * (a + b + f + g);
    let g2 = 0.25 * (b + cc + g + h);
    let g3 = 0.25 * (f + g + kk + l);
    let g4 = 0.25 * (g + h + l + m);
    if (k) {
        let w0 = 0.5 * karis(g0);
        let w1 = 0.125 * karis(g1);
        let w2 = 0.125 * karis(g2);
        let w3 = 0.125 * karis(g3);
        let w4 = 0.125 * karis(g4);
        let sum = g0 * w0 + g1 * w1 + g2 * w2 + g3 * w3 + g4 * w4;
        return sum / (w0 + w1 + w2 + w3 + w4);
    }
    return 0.5 * g0 + 0.125 * (g1 + g2 + g3 + g4);
}

// ---------------------------------------------------------------- stage 0: down1
// 32x8 outputs of D_0 per workgroup from a 68x20 tile of target texels: 34x10 aligned 2x2
// means (top-left 2A) from index 0, 33x9 odd ones (2B + 1) from 340 (bloom.wgsl's down1).
const NA_X: u32 = 34u;
const NO_X: u32 = 33u;
const NA: u32 = 340u;
const MEANS: u32 = 637u;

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

/// A source texel as the chain sees it: sanitized, then prefiltered.
fn glow_texel(s: vec4<f32>) -> vec3<f32> {
    var g = sanitize_glow(s);
#ifdef THRESHOLD
    g = prefilter(g);
#endif
    return g;
}

/// Mean of the 2x2 target texels with top-left texel `t` (clamped to the target's edge).
fn block_mean(t: vec2<i32>) -> vec3<f32> {
#ifdef MANUAL_BILINEAR
    let hi = vec2<i32>(params.src_size) - vec2<i32>(1);
    let a = glow_texel(textureLoad(src, clamp(t, vec2<i32>(0), hi), 0));
    let b = glow_texel(textureLoad(src, clamp(t + vec2<i32>(1, 0), vec2<i32>(0), hi), 0));
    let c = glow_texel(textureLoad(src, clamp(t + vec2<i32>(0, 1), vec2<i32>(0), hi), 0));
    let d = glow_texel(textureLoad(src, clamp(t + vec2<i32>(1, 1), vec2<i32>(0), hi), 0));
    return 0.25 * (a + b + c + d);
#else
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

/// Top-left tile texel of mean `n`: aligned (2A) for n < NA, odd (2B + 1) after.
fn mean_corner(n: u32) -> vec2<i32> {
    if (n < NA) {
        return 2 * vec2<i32>(i32(n % NA_X), i32(n / NA_X));
    }
    let o = n - NA;
    return 2 * vec2<i32>(i32(o % NO_X), i32(o / NO_X)) + vec2<i32>(1);
}

fn run_down1(wg: vec2<u32>, lid: vec2<u32>, li: u32) {
    let origin = vec2<i32>(wg) * vec2<i32>(64, 16) - vec2<i32>(2);
    // all three means' gathers issued before any store (the third clamped to the last mean)
    let n2 = li + 512u;
    let m0 = block_mean(origin + mean_corner(li));
    let m1 = block_mean(origin + mean_corner(li + 256u));
    let m2 = block_mean(origin + mean_corner(min(n2, MEANS - 1u)));
    sh_st(li, m0);
    sh_st(li + 256u, m1);
    if (n2 < MEANS) {
        sh_st(n2, m2);
    }
#ifndef IN_PLACE
    // the fused copy: the target texels under the workgroup's 64x16 interior tile texels
    {
        let size = vec2<i32>(params.src_size);
        let q0 = origin + vec2<i32>(2);
        for (var i = i32(li); i < 64 * 16; i += 256) {
            let q = q0 + vec2<i32>(i % 64, i / 64);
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
    let x = wg * vec2<u32>(32u, 8u) + lid;
    if (all(x < params.dst_size)) {
        lv_store(0u, params.dst_size.x, x, taps13(lid, NA_X, NA, NO_X, KARIS_ON));
    }
}

// ---------------------------------------------------------------- the grid stages
// The 20x20 region of a level under an 8x8 tile from a grid of 2x2 means of the level it reads
// (bloom.wgsl's MEANS_GRID): GA x GA aligned means (corner 2A + 1 from f0 - 1) from index 0,
// GO x GO odd ones (corner 2B + 2) from GA^2; the region then replaces the grid.
const FINE_W: u32 = 20u;
const GA: u32 = 22u;
const GO: u32 = 21u;
const GRID_LEN: u32 = 925u;

/// Mean `n` of the grid from `f0` over the level at `roff` of size `rsize`: the 2x2 texels
/// around its corner, each clamped to the level (as a clamp-to-edge bilinear sample).
fn grid_mean(f0: vec2<i32>, n: u32, roff: u32, rsize: vec2<u32>) -> vec3<f32> {
    var c: vec2<i32>;
    if (n < GA * GA) {
        c = 2 * (f0 + vec2<i32>(i32(n % GA), i32(n / GA))) - vec2<i32>(1);
    } else {
        let o = n - GA * GA;
        c = 2 * (f0 + vec2<i32>(i32(o % GO), i32(o / GO)));
    }
    let a = clamp_to(c - vec2<i32>(1), rsize);
    let b = clamp_to(c, rsize);
    let w = rsize.x;
    return 0.25 * (lv_load(roff, w, a) + lv_load(roff, w, vec2<u32>(b.x, a.y))
        + lv_load(roff, w, vec2<u32>(a.x, b.y)) + lv_load(roff, w, b));
}

/// Region texel `i` from `f0` (its coordinate clamped to the level of size `size`): its grid
/// position.
fn grid_pos(f0: vec2<i32>, i: u32, size: vec2<u32>) -> vec2<u32> {
    let x = clamp_to(f0 + vec2<i32>(i32(i % FINE_W), i32(i / FINE_W)), size);
    return vec2<u32>(vec2<i32>(x) - f0);
}

/// Fills sh[0..400) with the 20x20 region from `f0` of the level of size `size` (the 13 taps of
/// the level at `roff`, size `rsize`), for the whole workgroup (ends with a barrier).
fn fine_from_grid(f0: vec2<i32>, li: u32, size: vec2<u32>, roff: u32, rsize: vec2<u32>) {
    let n3 = li + 768u;
    let s0 = grid_mean(f0, li, roff, rsize);
    let s1 = grid_mean(f0, li + 256u, roff, rsize);
    let s2 = grid_mean(f0, li + 512u, roff, rsize);
    let s3 = grid_mean(f0, min(n3, GRID_LEN - 1u), roff, rsize);
    sh_st(li, s0);
    sh_st(li + 256u, s1);
    sh_st(li + 512u, s2);
    if (n3 < GRID_LEN) {
        sh_st(n3, s3);
    }
    workgroupBarrier();
    let n1 = li + 256u;
    let v0 = taps13(grid_pos(f0, li, size), GA, GA * GA, GO, false);
    var v1 = vec3<f32>(0.0);
    if (n1 < FINE_W * FINE_W) {
        v1 = taps13(grid_pos(f0, n1, size), GA, GA * GA, GO, false);
    }
    workgroupBarrier();
    sh_st(li, v0);
    if (n1 < FINE_W * FINE_W) {
        sh_st(n1, v1);
    }
    workgroupBarrier();
}

/// The 13 taps over the 6x6 region texels from index `o` (bloom.wgsl's down6x6).
fn down6x6(o: u32) -> vec3<f32> {
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < 6u; j++) {
        let r = o + j * FINE_W;
        let x0 = sh_ld(r);
        let x1 = sh_ld(r + 1u);
        let x2 = sh_ld(r + 2u);
        let x3 = sh_ld(r + 3u);
        let x4 = sh_ld(r + 4u);
        let x5 = sh_ld(r + 5u);
        let ra = 0.25 * (x0 + x1 + x4 + x5) + 0.5 * (x2 + x3);
        let rb = 0.5 * (x1 + x2 + x3 + x4);
        let aj = select(0.25, 0.5, j == 2u || j == 3u);
        let bj = select(0.5, 0.0, j == 0u || j == 5u);
        acc += aj * ra + bj * rb;
    }
    return 0.125 * acc;
}

/// tent3x3 of the coarser level at texel `x` of the finer one from its 8x8 region at `o` in reg
/// (bloom.wgsl's tent_region).
fn tent_reg(x: vec2<u32>, o: vec2<i32>) -> vec3<f32> {
    let q = (vec2<f32>(x) + vec2<f32>(0.5)) * 0.5 - vec2<f32>(0.5);
    let i = floor(q);
    let wx = tent_weights(q.x - i.x);
    let wy = tent_weights(q.y - i.y);
    let t = vec2<u32>(vec2<i32>(i) - vec2<i32>(1) - o);
    var acc = vec3<f32>(0.0);
    for (var j = 0u; j < 4u; j++) {
        let r = (t.y + j) * 8u + t.x;
        let row = wx.x * reg_ld(r) + wx.y * reg_ld(r + 1u) + wx.z * reg_ld(r + 2u)
            + wx.w * reg_ld(r + 3u);
        acc += wy[j] * row;
    }
    return acc;
}

/// Tile `tile` of stage `s` (a pair, a single level or the tail), for the whole workgroup.
fn run_stage(s: u32, tile: u32, li: u32) {
    let e0 = stages[4u * s];
    let e1 = stages[4u * s + 1u];
    let e2 = stages[4u * s + 2u];
    let e3 = stages[4u * s + 3u];
    let w = vec2<u32>(tile % e0.y, tile / e0.y);
    let size = e2.xy;
    if (e0.x == KIND_TAIL) {
        // U_t = D_t + tent3x3(D_{t+1}) for 8x8 outputs: D_t over 20x20 from a - 6, D_{t+1} 8x8
        let a = w * 8u;
        let f0 = vec2<i32>(a) - vec2<i32>(6);
        fine_from_grid(f0, li, size, e1.z, e1.xy);
        let o1 = next_origin(vec2<i32>(a));
        if (li < 64u) {
            // its 6x6 texels of D_t start at 2 cx - 2
            let cx = region_texel(li, 8u, o1, e3.xy);
            let o = vec2<u32>(2 * vec2<i32>(cx) - vec2<i32>(2) - f0);
            let v = down6x6(o.y * FINE_W + o.x);
            reg_r[li] = v.x;
            reg_g[li] = v.y;
            reg_b[li] = v.z;
        }
        workgroupBarrier();
        if (li < 64u) {
            let t = vec2<u32>(li % 8u, li / 8u);
            let x = a + t;
            if (all(x < size)) {
                let d = sh_ld((t.y + 6u) * FINE_W + t.x + 6u);
                let u = clamp(d + tent_reg(x, o1), vec3<f32>(0.0), vec3<f32>(F16_MAX));
                textureStore(u_out, vec2<i32>(x), vec4<f32>(u, 1.0));
            }
        }
    } else {
        // D_k's 16x16 texels from 16 w (the 20x20 region from 16 w - 2), and for a pair D_{k+1}'s
        // 8x8 from 8 w
        let origin = vec2<i32>(w * 16u) - vec2<i32>(2);
        fine_from_grid(origin, li, size, e1.z, e1.xy);
        for (var i = li; i < FINE_W * FINE_W; i += 256u) {
            let r = vec2<u32>(i % FINE_W, i / FINE_W);
            let c = origin + vec2<i32>(r);
            let own = all(r >= vec2<u32>(2u)) && all(r < vec2<u32>(FINE_W - 2u));
            if (own && all(c < vec2<i32>(size))) {
                lv_store(e2.z, size.x, vec2<u32>(c), sh_ld(i));
            }
        }
        if (e0.x == KIND_PAIR && li < 64u) {
            let t = vec2<u32>(li % 8u, li / 8u);
            let x = w * 8u + t;
            if (all(x < e3.xy)) {
                lv_store(e3.z, e3.x, x, down6x6(2u * t.y * FINE_W + 2u * t.x));
            }
        }
    }
}

// ---------------------------------------------------------------- the cascade
// Footprint of tile c of a stage on the level it reads: texels A c + B .. A c + C (before
// clamping to the level): the pairs and single levels (f0 = 16 c - 2) read 2 f0 - 2 .. 2 f0 +
// 41, the tail (f0 = 8 c - 6) the same from its f0.
fn footprint(kind: u32) -> vec3<i32> {
    if (kind == KIND_TAIL) {
        return vec3<i32>(16, -14, 29);
    }
    return vec3<i32>(32, -6, 37);
}

/// The tile a stage's tiles write of the level the next stage reads (texels a side).
fn written(kind: u32) -> vec2<u32> {
    if (kind == KIND_DOWN1) {
        return vec2<u32>(32u, 8u);
    }
    if (kind == KIND_SINGLE) {
        return vec2<u32>(16u);
    }
    return vec2<u32>(8u);
}

/// floor(a / b) for b > 0.
fn div_floor(a: i32, b: i32) -> i32 {
    if (a >= 0) {
        return a / b;
    }
    return -((-a + b - 1) / b);
}

/// The child tiles (first, last) along one axis whose footprint `f` meets parent tile `p`
/// (`wd` texels from wd p, clamped to the level's `len`), of `tiles`.
fn children(p: u32, wd: u32, len: u32, tiles: u32, f: vec3<i32>) -> vec2<i32> {
    let p0 = i32(p * wd);
    let p1 = min(p0 + i32(wd) - 1, i32(len) - 1);
    let lo = max(-div_floor(f.z - p0, f.x), 0);
    let hi = min(div_floor(p1 - f.y, f.x), i32(tiles) - 1);
    return vec2<i32>(lo, hi);
}

/// How many parent tiles (`wd` texels a side) child `c`'s footprint `f` meets along one axis
/// of a level of `len` texels.
fn parents(c: i32, wd: u32, len: u32, f: vec3<i32>) -> u32 {
    let lo = max(f.x * c + f.y, 0);
    let hi = min(f.x * c + f.z, i32(len) - 1);
    return u32(hi) / wd - u32(lo) / wd + 1u;
}

const QMAX: u32 = 160u;
var<workgroup> q_stage: array<u32, QMAX>;
var<workgroup> q_tile: array<u32, QMAX>;
var<workgroup> q_len: u32;
var<workgroup> cur_stage: u32;
var<workgroup> cur_tile: u32;

/// After tile `tile` of stage `s`: its writes released, one count in each dependent tile of
/// stage s + 1, the tiles this completes queued (thread 0), for the whole workgroup.
fn complete(s: u32, tile: u32, li: u32) {
    workgroupBarrier();
    storageBarrier();
    let e0 = stages[4u * s];
    if (e0.x != KIND_TAIL && li == 0u) {
        let c = s + 1u;
        let ce0 = stages[4u * c];
        let ce1 = stages[4u * c + 1u];
        let f = footprint(ce0.x);
        let wd = written(e0.x);
        let p = vec2<u32>(tile % e0.y, tile / e0.y);
        let rx = children(p.x, wd.x, ce1.x, ce0.y, f);
        let ry = children(p.y, wd.y, ce1.y, ce0.z, f);
        for (var cy = ry.x; cy <= ry.y; cy++) {
            for (var cx = rx.x; cx <= rx.y; cx++) {
                let ct = u32(cy) * ce0.y + u32(cx);
                let need = parents(cx, wd.x, ce1.x, f) * parents(cy, wd.y, ce1.y, f);
                let idx = ce0.w + ct;
                let old = atomicAdd(&cnt[idx], 1u);
                if (old + 1u == need) {
                    atomicStore(&cnt[idx], 0u);
                    let n = q_len;
                    if (n < QMAX) {
                        q_stage[n] = c;
                        q_tile[n] = ct;
                        q_len = n + 1u;
                    }
                }
            }
        }
    }
    workgroupBarrier();
}

@compute @workgroup_size(32, 8, 1)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    if (li == 0u) {
        q_len = 0u;
    }
    run_down1(wg.xy, lid.xy, li);
    complete(0u, wg.y * stages[0].y + wg.x, li);
    loop {
        let n = workgroupUniformLoad(&q_len);
        if (n == 0u) {
            break;
        }
        if (li == 0u) {
            cur_stage = q_stage[n - 1u];
            cur_tile = q_tile[n - 1u];
            q_len = n - 1u;
        }
        let s = workgroupUniformLoad(&cur_stage);
        let t = workgroupUniformLoad(&cur_tile);
        // acquire: the counted tiles' writes before this tile's reads
        storageBarrier();
        run_stage(s, t, li);
        complete(s, t, li);
    }
}
