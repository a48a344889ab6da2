// The seed's glow (thesis, "Glow"): the glow source blurred by N taps spread over a disk and
// added onto the color. Two passes, selected by def:
//   PASS_COPY  copy[p] = sanitize(color[p]) (non-finite -> 0, clamped to +-F16_MAX): the
//              composite needs the original color while it storage-writes the color target.
//   PASS_BLUR  out[p] = base_scale * copy[p] + glow_scale * sum_i w_i * max(bilinear(src, p + o_i), 0)
//              with clamp-to-edge bilinear taps; src = the copy or a separate glow source.
//              MANUAL_BILINEAR: the source is not filterable (rgba32float): four loads per tap,
//              each texel sanitized. Otherwise a hardware bilinear sample per tap, sanitized.
// Output format def: OUT_RGBA32F (copy and color), default rgba16float.
// Params must stay in sync with `ClassicParams` in src/effects/glow/gpu.rs.
#import sfumato::math::{is_finite_f32, F16_MAX}

struct Params {
    size: vec2<u32>,
    inv_size: vec2<f32>,
    taps: u32,
    glow_scale: f32,
    base_scale: f32,
    _pad: u32,
    /// xy: offset in pixels, z: weight.
    offsets: array<vec4<f32>, 64>,
}

@group(0) @binding(0) var<uniform> params: Params;

fn finite0(x: f32) -> f32 {
    return select(0.0, x, is_finite_f32(x));
}

fn sanitize4(v: vec4<f32>) -> vec4<f32> {
    let c = vec4<f32>(finite0(v.x), finite0(v.y), finite0(v.z), finite0(v.w));
    return clamp(c, vec4<f32>(-F16_MAX), vec4<f32>(F16_MAX));
}

#ifdef PASS_COPY
@group(0) @binding(1) var color: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(2) var copy_out: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(2) var copy_out: texture_storage_2d<rgba16float, write>;
#endif

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.size)) {
        return;
    }
    let p = vec2<i32>(id.xy);
    textureStore(copy_out, p, sanitize4(textureLoad(color, p, 0)));
}
#endif

#ifdef PASS_BLUR
@group(0) @binding(1) var copy_in: texture_2d<f32>;
@group(0) @binding(2) var src: texture_2d<f32>;
@group(0) @binding(3) var samp: sampler;
#ifdef OUT_RGBA32F
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(4) var out_tex: texture_storage_2d<rgba16float, write>;
#endif

fn tap(pos: vec2<f32>) -> vec3<f32> {
#ifdef MANUAL_BILINEAR
    let size = vec2<i32>(params.size);
    let q = pos - vec2<f32>(0.5);
    let i0 = floor(q);
    let f = q - i0;
    let a = vec2<i32>(i0);
    let hi = size - vec2<i32>(1);
    let t00 = sanitize4(textureLoad(src, clamp(a, vec2<i32>(0), hi), 0)).rgb;
    let t10 = sanitize4(textureLoad(src, clamp(a + vec2<i32>(1, 0), vec2<i32>(0), hi), 0)).rgb;
    let t01 = sanitize4(textureLoad(src, clamp(a + vec2<i32>(0, 1), vec2<i32>(0), hi), 0)).rgb;
    let t11 = sanitize4(textureLoad(src, clamp(a + vec2<i32>(1, 1), vec2<i32>(0), hi), 0)).rgb;
    let v = mix(mix(t00, t10, f.x), mix(t01, t11, f.x), f.y);
#else
    let v = sanitize4(textureSampleLevel(src, samp, pos * params.inv_size, 0.0)).rgb;
#endif
    return max(v, vec3<f32>(0.0));
}

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (any(id.xy >= params.size)) {
        return;
    }
    let center = vec2<f32>(id.xy) + vec2<f32>(0.5);
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < params.taps; i++) {
        let o = params.offsets[i];
        sum += o.z * tap(center + o.xy);
    }
    let base = textureLoad(copy_in, vec2<i32>(id.xy), 0);
    let rgb = base.rgb * params.base_scale + sum * params.glow_scale;
    let out = vec4<f32>(clamp(rgb, vec3<f32>(-F16_MAX), vec3<f32>(F16_MAX)), base.a);
    textureStore(out_tex, vec2<i32>(id.xy), out);
}
#endif
