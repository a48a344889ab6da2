//! GPU layouts shared with `wgsl/flash/flash.wgsl`: the parameter uniform, one beam and one
//! touched tile. Each must be kept in sync with its WGSL struct; a test compares `size_of`
//! with the size naga reports, so a drift fails there rather than on screen.

/// Screen tile side in pixels (one 16×16 workgroup per touched tile).
pub const TILE: u32 = 16;
/// Workgroups per dispatch row (a tile list longer than this wraps to the next row).
pub(crate) const DISPATCH_ROW: u32 = 65535;
/// `FlashUniform.flags`: depth-buffer values grow with distance.
pub(crate) const FLAG_DEPTH_GROWS: u32 = 1;

/// GPU layout of the flash parameters. Must be kept in sync with `struct FlashParams` in
/// `wgsl/flash/flash.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct FlashUniform {
    pub clip_from_rel: [[f32; 4]; 4],
    pub rel_from_clip: [[f32; 4]; 4],
    pub size: [u32; 2],
    pub tile_count: u32,
    pub flags: u32,
    pub falloff: f32,
    pub ambient: f32,
    pub noise_scale: f32,
    pub flow: f32,
    pub flow_phase: f32,
    pub morph_phase: f32,
    pub core_width: f32,
    pub flicker: f32,
    pub bolts: u32,
    pub branches: u32,
    pub strike: u32,
    pub pix_scale: f32,
    pub near_ndc: f32,
    pub pad: [f32; 3],
}

/// GPU layout of one beam (camera-relative, computed in f64). Must be kept in sync with
/// `struct Beam` in `wgsl/flash/flash.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct BeamGpu {
    pub a: [f32; 3],
    pub inv_width: f32,
    pub dir: [f32; 3],
    pub inv_length: f32,
    pub rgb: [f32; 3],
    pub seed: u32,
}

/// One touched tile: `[x | y << 16, first index, beam count, 0]`.
pub(crate) type TileGpu = [u32; 4];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::flash::plan::SHADER;

    /// The size naga gives the composed WGSL struct named `name`.
    fn naga_struct_size(name: &str) -> usize {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let m = c.compose(SHADER.0, SHADER.1, &Default::default()).unwrap();
        let size = m
            .types
            .iter()
            .find(|(_, t)| {
                matches!(t.inner, wgpu::naga::TypeInner::Struct { .. })
                    && t.name.as_deref().is_some_and(|n| n.contains(name))
            })
            .map(|(_, t)| t.inner.size(m.to_ctx()) as usize)
            .unwrap();
        size
    }

    #[test]
    fn layouts_match_wgsl() {
        assert_eq!(
            naga_struct_size("FlashParams"),
            std::mem::size_of::<FlashUniform>()
        );
        assert_eq!(naga_struct_size("Beam"), std::mem::size_of::<BeamGpu>());
        assert_eq!(std::mem::size_of::<BeamGpu>(), 48);
    }
}
