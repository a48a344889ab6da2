// Regions of coarser levels in shared memory, one flat array per channel, and the tent of
// bilinear samples evaluated from a region with exact texel weights: the shared part of the
// two kernels that keep such regions (`tail` in down.wgsl, `up_chain` in up.wgsl; the
// exactly-one pass def picks the size).
#define_import_path sfumato::bloom_region
#import sfumato::bloom::tent_weights

#ifdef PASS_TAIL
const REG_LEN: u32 = 144u;
#else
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
