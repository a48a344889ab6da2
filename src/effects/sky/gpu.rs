//! GPU layout shared with `wgsl/sky/atmosphere.wgsl`: the parameter uniform. Must be kept in
//! sync with `struct SkyParams` there; a test compares `size_of` with the size naga reports.

/// Format of the LUTs and of the environment cubemap.
pub const LUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// `SkyParams.flags`: depth-buffer values grow with distance.
pub(crate) const FLAG_DEPTH_GROWS: u32 = 1;
/// `SkyParams.flags`: the Classic background is the constant zenith colour.
pub(crate) const FLAG_CONSTANT_BG: u32 = 2;

/// GPU layout of the sky parameters. Must be kept in sync with `struct SkyParams` in
/// `wgsl/sky/atmosphere.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct SkyUniform {
    pub ray_x: [f32; 4],
    pub ray_y: [f32; 4],
    pub ray_mid: [f32; 4],
    pub ray_depth: [f32; 4],
    pub size: [u32; 2],
    pub flags: u32,
    pub cube_size: u32,
    pub sun_dir: [f32; 3],
    pub sun_cos_radius: f32,
    pub sun_illuminance: [f32; 3],
    pub sun_radius: f32,
    pub zenith_color: [f32; 3],
    pub limb_darkening: f32,
    pub horizon_color: [f32; 3],
    pub tiling: f32,
    pub ground_color: [f32; 3],
    pub gain: f32,
    pub cloud_color: [f32; 3],
    pub bias: f32,
    pub noise_phase: [f32; 3],
    pub cloud_noise_scale: f32,
    pub rayleigh: [f32; 3],
    pub rayleigh_h: f32,
    pub mie_scat: [f32; 3],
    pub mie_h: f32,
    pub mie_abs: [f32; 3],
    pub mie_g: f32,
    pub ozone: [f32; 3],
    pub ozone_center: f32,
    pub albedo: [f32; 3],
    pub ozone_width: f32,
    pub planet_r: f32,
    pub top_r: f32,
    pub camera_r: f32,
    pub cloud_bottom_r: f32,
    pub cloud_top_r: f32,
    pub cloud_density: f32,
    pub cloud_fade_start: f32,
    pub cloud_fade_end: f32,
    pub cloud_ambient: f32,
    pub cloud_g: f32,
    pub cloud_albedo: f32,
    pub light_samples: u32,
    pub transmittance_size: [u32; 2],
    pub sky_view_size: [u32; 2],
    pub ms_size: u32,
    pub sky_view_steps: u32,
    pub cloud_gain: f32,
    pub cloud_bias: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sky_params_matches_wgsl() {
        let (path, source) = crate::effects::sky::plan::SKY_SHADER;
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let m = c.compose(path, source, &Default::default()).unwrap();
        let size = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref().is_some_and(|n| n.contains("SkyParams")))
            .map(|(_, t)| t.inner.size(m.to_ctx()) as usize)
            .unwrap();
        assert_eq!(size, std::mem::size_of::<SkyUniform>());
    }
}
