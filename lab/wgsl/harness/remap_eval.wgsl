// Evaluates the WGSL remap functions on an input array (stability cases and tests compare them
// with the f64 twins in src/remap.rs). Output: 5 values per input.
#import sfumato::remap::{bounce, s_curve, smoothbump, smoothstep_safe, plywood}

struct Params {
    count: u32,
    x0: f32,
    x1: f32,
    a_minus_1: f32,
    inv_fmax: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> xs: array<f32>;
@group(0) @binding(2) var<storage, read_write> ys: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= params.count) {
        return;
    }
    let x = xs[id.x];
    ys[id.x * 5u + 0u] = bounce(x);
    ys[id.x * 5u + 1u] = s_curve(x);
    ys[id.x * 5u + 2u] = smoothbump(x);
    ys[id.x * 5u + 3u] = smoothstep_safe(params.x0, params.x1, x);
    ys[id.x * 5u + 4u] = plywood(x, params.a_minus_1, params.inv_fmax);
}
