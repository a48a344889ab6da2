// The bloom kernels' shared bindings and helpers (down_first.wgsl, down.wgsl, up.wgsl,
// composite.wgsl): the uniform, the tent of 4 bilinear samples and the level stores.
// Params (sfumato::bloom) must stay in sync with `BloomParams` in src/effects/glow/gpu.rs.
#define_import_path sfumato::bloom_chain
#import sfumato::math::F16_MAX
#import sfumato::bloom::{tent_weights, Params}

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
