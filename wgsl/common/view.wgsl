// The per-view uniform. Must be kept in sync with `ViewUniform` in src/view.rs (a test compares
// the sizes naga reports).
#define_import_path sfumato::view

struct View {
    /// World to view space.
    view_from_world: mat4x4<f32>,
    /// World to clip space (projection * view).
    clip_from_world: mat4x4<f32>,
    /// View to world space.
    world_from_view: mat4x4<f32>,
    /// Clip to world space (inverse of clip_from_world).
    world_from_clip: mat4x4<f32>,
    /// Camera position in world space (w = 1).
    camera_position: vec4<f32>,
    /// Viewport: width, height, 1/width, 1/height in pixels.
    viewport: vec4<f32>,
    /// x: time in seconds wrapped to the period (on the CPU, in f64); y: frame delta seconds;
    /// z: the wrap period in seconds; w: frame index modulo 2^24.
    time: vec4<f32>,
}

/// The uv of pixel `pixel`'s centre, ((x + 0.5) / width, (y + 0.5) / height), y down: the
/// pixel-centre convention every node follows (`View` in src/view.rs documents it).
fn pixel_uv(view: View, pixel: vec2<u32>) -> vec2<f32> {
    return (vec2<f32>(pixel) + 0.5) * view.viewport.zw;
}

/// World position of a pixel from its uv in [0,1] (y down) and its depth-buffer value.
fn world_from_uv_depth(view: View, uv: vec2<f32>, depth: f32) -> vec3<f32> {
    let ndc = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, depth, 1.0);
    let w = view.world_from_clip * ndc;
    return w.xyz / w.w;
}
