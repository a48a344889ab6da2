// Writes a depth buffer from a storage buffer of f32 values (row-major): WebGPU forbids copies
// into Depth32Float, so tests and benches of depth-reading nodes write depth with a full-screen
// triangle and @builtin(frag_depth). Values are clamped to [0, 1] by the viewport depth range.
#import sfumato::fullscreen::{fullscreen_vertex, FullscreenVertex}

@group(0) @binding(0) var<uniform> width: vec4<u32>;
@group(0) @binding(1) var<storage, read> depth_values: array<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> FullscreenVertex {
    return fullscreen_vertex(i);
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @builtin(frag_depth) f32 {
    let p = vec2<u32>(pos.xy);
    return depth_values[p.y * width.x + p.x];
}
