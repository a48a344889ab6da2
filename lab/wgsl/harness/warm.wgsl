// Keeps a real GPU at its working clock between timed frames, as the rest of a game's frame
// would: `iterations` dependent FMA rounds per thread (ALU only, no memory traffic), then one
// thread rewrites texel (0, 0) of the timed target with its own value. That read_write binding
// orders the load after the previous frame's passes and before the next ones (wgpu inserts the
// barriers), so it never overlaps a timed scope. Def OUT_RGBA32F: rgba32float target.
struct Params {
    iterations: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read_write> sink: array<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(2) var target_color: texture_storage_2d<rgba32float, read_write>;
#else
@group(0) @binding(2) var target_color: texture_storage_2d<rgba16float, read_write>;
#endif

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    var a = f32(id.x) * 1e-7;
    var b = 1.0 - a;
    var c = 0.5 + a;
    var d = 0.25 - a;
    for (var i = 0u; i < params.iterations; i++) {
        a = fma(a, 0.9999, 1e-6);
        b = fma(b, 0.9999, 1e-6);
        c = fma(c, 0.9999, 1e-6);
        d = fma(d, 0.9999, 1e-6);
    }
    let s = a + b + c + d;
    if (s == 12345.0) {
        // never true for these seeds; keeps the loop from being removed
        sink[0] = s;
    }
    if (id.x == 0u) {
        textureStore(target_color, vec2<i32>(0, 0), textureLoad(target_color, vec2<i32>(0, 0)));
    }
}
