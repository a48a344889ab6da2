// Full-screen noise probe: writes the noise function at every pixel, either sampled from the
// shared volume (def NOISE_VOLUME) or computed in the shader (ALU noise). Used to measure the
// texture-versus-computed trade-off and to show the volume (def LAYOUT_GRID: the four channels
// as four grayscale panels). Output format def: OUT_RGBA32F (default rgba16float).
#import sfumato::noise::noise_alu
#ifdef NOISE_VOLUME
#import sfumato::noise::sample_noise_volume
#endif
#import sfumato::math::{F16_MAX}

struct Probe {
    /// Tiles across the target (x, y).
    scale: vec2<f32>,
    /// Tile offset (x, y).
    offset: vec2<f32>,
    /// z tile coordinate of the slice.
    slice: f32,
    /// Explicit mip level for the volume path.
    lod: f32,
    /// Target size in pixels.
    size: vec2<u32>,
}

@group(0) @binding(0) var<uniform> probe: Probe;
#ifdef OUT_RGBA32F
@group(0) @binding(1) var out_tex: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(1) var out_tex: texture_storage_2d<rgba16float, write>;
#endif
#ifdef NOISE_VOLUME
@group(0) @binding(2) var volume: texture_3d<f32>;
@group(0) @binding(3) var volume_sampler: sampler;
#endif

fn noise_at(u: vec3<f32>) -> vec4<f32> {
#ifdef NOISE_VOLUME
    return sample_noise_volume(volume, volume_sampler, u, probe.lod);
#else
    return noise_alu(u);
#endif
}

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= probe.size.x || id.y >= probe.size.y) {
        return;
    }
    var uv = (vec2<f32>(id.xy) + vec2<f32>(0.5)) / vec2<f32>(probe.size);
#ifdef LAYOUT_GRID
    let quad = vec2<u32>(select(0u, 1u, uv.x >= 0.5), select(0u, 1u, uv.y >= 0.5));
    let channel = quad.x + 2u * quad.y;
    uv = fract(uv * 2.0);
    let v = noise_at(vec3<f32>(uv * probe.scale + probe.offset, probe.slice));
    let g = v[channel];
    let out = vec4<f32>(g, g, g, 1.0);
#else
    let out = noise_at(vec3<f32>(uv * probe.scale + probe.offset, probe.slice));
#endif
    textureStore(out_tex, vec2<i32>(id.xy), clamp(out, vec4<f32>(0.0), vec4<f32>(F16_MAX)));
}
