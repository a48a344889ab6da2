// Bloom upsamples, one entry point per kernel (the PASS_* def selects it):
//   up        (PASS_UP)        U_k = D_k + tent3x3(U_{k+1}) (the tent as 4 bilinear samples:
//                              tent_pairs); U_1 is always rgba16float.
//   up_chain  (PASS_UP_CHAIN)  U_k from U_{k+m} in one dispatch (m = 2; UP_CHAIN3: 3): the
//                              texels of U_{k+m-1} .. U_{k+1} under 16x16 outputs (12x12, 10x10)
//                              into shared memory, the coarsest as `up`, each finer one as
//                              D + tent3x3 of the one above with the tent's 4x4 texel weights
//                              read from shared memory, then U_k.
// Level stores: see sfumato::bloom_chain. Workgroup storage stays within 16 KiB.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{sanitize_glow, sanitize_base, luma, tent_weights, Params}
#import sfumato::tile::{clamp_to, region_texel, next_origin}
#import sfumato::bloom_chain::{params, tent_pairs, write_mip}

// Regions of coarser levels under a 16x16 tile of outputs, one flat array per channel, and the
// tent of bilinear samples evaluated from a region with exact texel weights. A region of level
// j+1 under the region [o, e] of level j is [((2o - 1) >> 2) - 1, ((2e - 1) >> 2) + 2] (the
// texels i-1..i+2 of the tent at i = floor((x + 0.5) / 2 - 0.5)): from the tile at 16 w,
// 12 texels from 8 w - 2, then 10 from 4 w - 3, then 8 from 2 w - 3.
// REGION: PASS_TAIL or PASS_UP_CHAIN (the exactly-one pass def excludes the others)
#ifndef PASS_UP
#import sfumato::bloom_region::{reg_ld, reg_st, tent_region}
#endif

// ---------------------------------------------------------------- upsample
// U of a level from the texture of the level above.
// UP_TEX: PASS_UP or PASS_UP_CHAIN (the exactly-one pass def excludes the others)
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

#ifdef PASS_UP
/// Output texel `x`.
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
fn up_chain(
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

// One output per invocation, 16x16 per workgroup.
#ifndef PASS_UP_CHAIN
@compute @workgroup_size(16, 16, 1)
fn up(@builtin(global_invocation_id) id: vec3<u32>) {
    px_out(id.xy);
}
#endif
