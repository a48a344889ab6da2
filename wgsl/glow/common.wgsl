// Pure helpers of the bloom shaders (down_first, down, up, composite.wgsl): sanitizing, luma
// and the tent's texel weights. Tile and region coordinates: sfumato::tile.
#define_import_path sfumato::bloom
#import sfumato::math::{is_finite_f32, F16_MAX}

/// The uniform of every bloom pass (its binding: sfumato::bloom_chain). Must be kept in sync
/// with `BloomParams` in src/effects/glow/gpu.rs (checked by the uniform-layout test).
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
    aux_size: vec2<u32>,
    aux2_size: vec2<u32>,
}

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
