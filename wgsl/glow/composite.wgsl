// Bloom `composite`: out = base_scale * color + glow_scale * tent3x3(U_1) at full
// resolution, one invocation per pixel (4 bilinear samples of U_1, or of D_1 with one level).
// IN_PLACE: the color is bound read_write and loaded at the pixel written; otherwise it is read
// from the node's copy. FIRST_BOX: pixel x maps to level-1 coordinate (x + 0.5) / f (exact:
// ldexp). The alpha channel passes through sanitized.
#import sfumato::math::F16_MAX
#import sfumato::bloom::{sanitize_glow, sanitize_base, luma, tent_weights, Params}
#import sfumato::tile::{clamp_to, region_texel, next_origin}
#import sfumato::bloom_chain::{params, tent_pairs}

// ---------------------------------------------------------------- composite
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
// samples (tent_pairs). One invocation per pixel, no workgroup memory.
@group(0) @binding(2) var u1: texture_2d<f32>;
@group(0) @binding(5) var samp: sampler;

fn u1_at(x: f32, y: f32) -> vec3<f32> {
    return textureSampleLevel(u1, samp, vec2<f32>(x, y) * params.inv_src, 0.0).rgb;
}

/// Output pixel `x`.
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

// One output per invocation, 16x16 per workgroup.
@compute @workgroup_size(16, 16, 1)
fn composite(@builtin(global_invocation_id) id: vec3<u32>) {
    px_out(id.xy);
}
