// Bloom downsamples of level k >= 2, one entry point per kernel (the PASS_* def selects it):
//   down       (PASS_DOWN)       level k-1 -> k: the 13 taps as bilinear samples at texel
//                                corners (exact 2x2 means); one dispatch per level.
//   down_pair  (PASS_DOWN_PAIR)  level k-1 -> levels k and k+1: a workgroup computes the 20x20
//                                level-k texels under its 8x8 level-(k+1) outputs from a grid of
//                                the level below's 2x2 means in shared memory (one bilinear
//                                sample each, 925 for 400 texels), stores its own ones, then the
//                                13 taps of level k+1 from shared memory.
//   tail       (PASS_TAIL)       the last two levels and the first up step: level t-1 ->
//                                U_t = D_t + tent3x3(D_{t+1}) (t + 1 = n), D_t and D_{t+1} only in
//                                shared memory (20x20 and 8x8 texels under 8x8 outputs).
// The fused kernels clamp every level's coordinates to its extent before they compute a texel,
// which is what the sampler's clamp-to-edge does for `down`; their intermediate levels stay f32.
// Level stores: see sfumato::bloom_chain. Workgroup storage stays within 16 KiB.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{sanitize_glow, sanitize_base, luma, tent_weights, Params}
#import sfumato::tile::{clamp_to, region_texel, next_origin}
#import sfumato::bloom_chain::{params, tent_pairs, write_mip, mip_texel}

// down_pair: the 13 taps from a grid of 2x2 means in shared memory, through `aligned` and
// `odd`.
#ifdef PASS_DOWN_PAIR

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
    let out = 0.5 * g0 + 0.125 * (g1 + g2 + g3 + g4);
    return out;
}
#endif

// ---------------------------------------------------------------- downsample k >= 2
// The 13 taps of a level from the texture of the level below.
// DOWN_TEX: PASS_DOWN or PASS_DOWN_PAIR or PASS_TAIL (the exactly-one pass def excludes the others)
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

// A square region of the finer level, FINE_W texels a side, one array per channel; down6x6
// applies the 13 taps to it.
// FINE_REGION: PASS_DOWN_PAIR or PASS_TAIL (the exactly-one pass def excludes the others)
#ifndef PASS_DOWN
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

#ifdef PASS_DOWN_PAIR
// down_pair (FINE_W = 20): the fine region from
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
#ifndef PASS_DOWN
#ifndef PASS_DOWN_PAIR
#import sfumato::bloom_region::{reg_ld, reg_st, tent_region}
#endif
#endif

#ifdef PASS_DOWN
@compute @workgroup_size(16, 16, 1)
fn down(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.dst_size)) {
        return;
    }
    write_mip(id.xy, down13_tex(id.xy));
}
#endif

// down_pair and tail: OUT_TILE x OUT_TILE outputs per workgroup of 256 invocations.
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
fn down_pair(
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
fn tail(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let a = wg.xy * OUT_TILE;
    let f0 = vec2<i32>(a) - vec2<i32>(6);
#ifdef PASS_DOWN_PAIR
    fine_from_grid(f0, li, params.dst_size);
#else
    // FINE_W^2 = 400, both texels' samples issued before the stores (the second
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
