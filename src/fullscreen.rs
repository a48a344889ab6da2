//! Full-screen work: one triangle for raster passes (`wgsl/common/fullscreen.wgsl`), and
//! workgroup counts for compute passes (the preferred path for full-screen effects).

/// Workgroup size of sfumato's 2D full-screen compute shaders (`@workgroup_size(8, 8)`).
pub const WORKGROUP_2D: [u32; 2] = [8, 8];

/// Workgroups to dispatch so that `width × height` pixels are covered by 8×8 groups.
pub fn workgroups_2d(width: u32, height: u32) -> [u32; 3] {
    [
        width.div_ceil(WORKGROUP_2D[0]).max(1),
        height.div_ceil(WORKGROUP_2D[1]).max(1),
        1,
    ]
}

/// Records the full-screen triangle: `draw(0..3, 0..1)` with no vertex buffer. The vertex
/// shader calls `fullscreen_vertex(vertex_index)` from `sfumato::fullscreen`.
pub fn draw_fullscreen(pass: &mut wgpu::RenderPass<'_>) {
    pass.draw(0..3, 0..1);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covers_odd_sizes() {
        assert_eq!(workgroups_2d(1, 1), [1, 1, 1]);
        assert_eq!(workgroups_2d(1919, 1079), [240, 135, 1]);
        assert_eq!(workgroups_2d(1920, 1080), [240, 135, 1]);
        assert_eq!(workgroups_2d(9, 17), [2, 3, 1]);
    }
}
