//! GPU layouts shared with the WGSL of `wgsl/fog/common.wgsl`: the parameter uniform and one
//! light. Each must be kept in sync with its WGSL struct; the tests compare `size_of` with the
//! size naga reports for the composed struct, so a drift fails here rather than on screen.

/// Format of the half-resolution march texture (in-scattering rgb + transmittance).
pub const HALF_MARCH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the half-resolution segment-length texture.
pub const HALF_LENGTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// `FogParams.flags`: depth-buffer values grow with distance.
pub(crate) const FLAG_DEPTH_GROWS: u32 = 1;
/// `FogParams.flags`: wrap noise coordinates to \[0, 1) every step.
pub(crate) const FLAG_WRAP_NOISE: u32 = 2;

/// Most lights the uniform carries (the `LIGHT_SLOTS` variants read them from there).
pub const MAX_LIGHT_SLOTS: usize = 8;

/// GPU layout of the fog parameters. Must be kept in sync with `struct FogParams` in
/// `wgsl/fog/common.wgsl` (a test compares `size_of` with the size naga reports).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct FogUniform {
    pub mist_color: [f32; 3],
    pub density: f32,
    pub noise_origin: [f32; 3],
    pub noise_scale: f32,
    pub size: [u32; 2],
    pub light_count: u32,
    pub steps: u32,
    pub max_distance: f32,
    pub contrast: f32,
    pub jitter: u32,
    pub frame: u32,
    pub half_size: [u32; 2],
    pub depth_tolerance: f32,
    pub flags: u32,
    /// The camera-relative `world_from_clip` with the pixel → NDC map folded in (see
    /// `plan::ray_columns`).
    pub ray_x: [f32; 4],
    pub ray_y: [f32; 4],
    pub ray_mid: [f32; 4],
    pub ray_depth: [f32; 4],
    /// The first `min(light_count, MAX_LIGHT_SLOTS)` lights (what the `LIGHT_SLOTS` variants
    /// read: uniform operands instead of per-pixel buffer loads).
    pub slots: [LightGpu; MAX_LIGHT_SLOTS],
}

/// GPU layout of one light. Must be kept in sync with `struct FogLight` in
/// `wgsl/fog/common.wgsl` (48 bytes: WGSL rounds the struct to its 16-byte alignment).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct LightGpu {
    /// Position relative to the camera (subtracted in f64).
    pub position: [f32; 3],
    pub c: f32,
    pub color: [f32; 3],
    pub q: f32,
    pub sqrt_q: f32,
    pub pad: [f32; 3],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::fog::plan::{ColorIo, FogPipelineKey, Kernel};

    /// The size naga gives the composed WGSL struct whose name contains `name`.
    fn naga_struct_size(name: &str) -> usize {
        let key = FogPipelineKey {
            kernel: Kernel::Integrated,
            color: Some(ColorIo::default()),
            depth_ms: false,
            noise_volume: false,
            light_slots: 0,
        };
        let (path, source) = key.kernel.shader();
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let m = c.compose(path, source, &key.defs()).unwrap();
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
    fn fog_params_matches_wgsl() {
        assert_eq!(
            naga_struct_size("FogParams"),
            std::mem::size_of::<FogUniform>()
        );
    }

    #[test]
    fn fog_light_matches_wgsl() {
        assert_eq!(
            naga_struct_size("FogLight"),
            std::mem::size_of::<LightGpu>()
        );
        assert_eq!(std::mem::size_of::<LightGpu>(), 48);
    }
}
