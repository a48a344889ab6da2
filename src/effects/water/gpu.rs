//! GPU layouts shared with the WGSL of `wgsl/water/`: the surface parameters
//! (`surface.wgsl`), the spectrum/FFT parameters and one FFT stage (`fft.wgsl`). Each must be
//! kept in sync with its WGSL struct; the tests compare `size_of` with the size naga reports.

use super::settings::MAX_PLANES;

/// Format of the Ocean tier's cascade textures (displacement + foam, derivatives).
pub const CASCADE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// One plane. Must be kept in sync with `struct Plane` in `wgsl/water/surface.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct PlaneGpu {
    /// Centre relative to the camera (subtracted in f64).
    pub center: [f32; 3],
    pub pad0: f32,
    /// Half extents along x and z.
    pub half: [f32; 2],
    pub pad1: [f32; 2],
}

/// GPU layout of the surface parameters. Must be kept in sync with `struct WaterParams` in
/// `wgsl/water/surface.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct WaterUniform {
    pub ray_x: [f32; 4],
    pub ray_y: [f32; 4],
    pub ray_mid: [f32; 4],
    pub ray_depth: [f32; 4],
    pub water_color: [f32; 3],
    pub b: f32,
    pub sky_color: [f32; 3],
    pub f: f32,
    pub sun_dir: [f32; 3],
    pub normal_scale: f32,
    pub sun_color: [f32; 3],
    pub glint_power: f32,
    pub shallow_color: [f32; 3],
    pub max_distance: f32,
    pub absorption: [f32; 3],
    pub slab: f32,
    pub sss_color: [f32; 3],
    pub has_env: u32,
    pub foam_color: [f32; 3],
    pub noise_scale: f32,
    pub noise_origin: [f32; 3],
    pub plane_count: u32,
    /// Per cascade: the camera's position in patch units, wrapped in f64 (xy: cascade 0,
    /// zw: cascade 1).
    pub cam_uv01: [f32; 4],
    /// xy: cascade 2; z: 0.5 / n (texel centre offset); w: unused.
    pub cam_uv2: [f32; 4],
    /// 1 / L per cascade (w: unused).
    pub inv_patch: [f32; 4],
    pub size: [u32; 2],
    pub origin: [u32; 2],
    pub cascades: u32,
    pub steps: u32,
    pub flags: u32,
    pub pad: u32,
    pub planes: [PlaneGpu; MAX_PLANES],
}

/// `WaterParams.flags`: depth-buffer values grow with distance.
pub(crate) const FLAG_DEPTH_GROWS: u32 = 1;

/// GPU layout of the spectrum / assemble parameters. Must be kept in sync with
/// `struct OceanParams` in `wgsl/water/fft.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct OceanUniform {
    pub n: u32,
    pub cascades: u32,
    /// τ = (t mod T)/T.
    pub tau: f32,
    /// (4096 τ) mod 1.
    pub tau4096: f32,
    pub choppiness: f32,
    pub foam_threshold: f32,
    pub foam_amount: f32,
    /// e^{−decay·Δt}.
    pub foam_keep: f32,
}

/// One FFT stage (dynamic offset into a buffer of [`FFT_STAGE_STRIDE`]-byte entries). Must be
/// kept in sync with `struct FftStage` in `wgsl/water/fft.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct FftStage {
    pub n: u32,
    /// Butterfly span 2^s.
    pub span: u32,
    /// 0: along rows (x), 1: along columns (z).
    pub axis: u32,
    pub pad: u32,
}

/// Stride of the FFT stage entries (the uniform dynamic-offset alignment WebGPU guarantees).
pub(crate) const FFT_STAGE_STRIDE: u64 = 256;

#[cfg(test)]
mod tests {
    use super::*;

    fn naga_struct_size(path: &str, source: &str, name: &str) -> usize {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let m = c.compose(path, source, &Default::default()).unwrap();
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
        let (sp, ss) = super::super::plan::SURFACE;
        let (fp, fs) = super::super::plan::FFT;
        assert_eq!(
            naga_struct_size(sp, ss, "WaterParams"),
            std::mem::size_of::<WaterUniform>()
        );
        assert_eq!(
            naga_struct_size(sp, ss, "Plane"),
            std::mem::size_of::<PlaneGpu>()
        );
        assert_eq!(
            naga_struct_size(fp, fs, "OceanParams"),
            std::mem::size_of::<OceanUniform>()
        );
        assert_eq!(
            naga_struct_size(fp, fs, "FftStage"),
            std::mem::size_of::<FftStage>()
        );
    }
}
