// One full-screen triangle, for the raster passes a host may need. Compute passes dispatch
// ceil(size / workgroup) instead (src/fullscreen.rs).
#define_import_path sfumato::fullscreen

struct FullscreenVertex {
    @builtin(position) position: vec4<f32>,
    /// uv in [0,1]^2, y down (texture convention).
    @location(0) uv: vec2<f32>,
}

/// Vertex `vertex_index` (0, 1, 2) of a triangle covering the viewport: draw(0..3, 0..1).
fn fullscreen_vertex(vertex_index: u32) -> FullscreenVertex {
    let uv = vec2<f32>(f32((vertex_index << 1u) & 2u), f32(vertex_index & 2u));
    var out: FullscreenVertex;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}
