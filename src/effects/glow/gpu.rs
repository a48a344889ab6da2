//! The uniforms the glow shaders read, byte for byte (`#[repr(C)]`, Pod), one per kernel family.

use super::settings::MAX_TAPS;

/// Uniform slot stride (≥ every adapter's `min_uniform_buffer_offset_alignment`): one slot per
/// bloom dispatch in one buffer.
pub(crate) const SLOT: u64 = 256;

/// Uniform of one bloom dispatch. Must be kept in sync with `Params` in
/// `wgsl/glow/common.wgsl` (checked by a test against the size naga lays out).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct BloomParams {
    /// Size of the level read (texels).
    pub src_size: [u32; 2],
    /// Size of the level written (texels).
    pub dst_size: [u32; 2],
    /// 1 / `src_size`.
    pub inv_src: [f32; 2],
    /// Composite: multiplier of the upsampled chain (intensity / levels); 0 elsewhere.
    pub glow_scale: f32,
    /// Composite: multiplier of the color (1 or 1 − intensity); 1 elsewhere.
    pub base_scale: f32,
    /// Prefilter threshold ([`super::Glow::threshold`]).
    pub threshold: f32,
    /// Prefilter knee (threshold · softness).
    pub knee: f32,
    /// Rg11b10 staging buffer row stride in u32 words (staged chains; 0 elsewhere).
    pub row_words: u32,
    /// Reduction factor `f` of the first level (a power of two ≥ 2, see
    /// [`super::first_mip_factor`]); read by `down1` and the composite only when `f > 2`.
    pub first_factor: u32,
    /// The fused dispatches' second level (texels): the coarser level they compute in shared
    /// memory (`tail`, `up` chains) or write (`down` pairs); 0 elsewhere.
    pub aux_size: [u32; 2],
    /// The third level of an `up` chain of 3 steps (texels); 0 elsewhere.
    pub aux2_size: [u32; 2],
}

/// Uniform of the classic passes. Must be kept in sync with `Params` in
/// `wgsl/glow/classic.wgsl` (checked by a test against the size naga lays out).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct ClassicParams {
    /// Target size.
    pub size: [u32; 2],
    /// 1 / size.
    pub inv_size: [f32; 2],
    /// Taps used.
    pub taps: u32,
    /// Multiplier of the blurred glow (intensity).
    pub glow_scale: f32,
    /// Multiplier of the color.
    pub base_scale: f32,
    /// Padding.
    pub _pad: u32,
    /// Tap offsets in pixels (xy) and weights (z).
    pub offsets: [[f32; 4]; MAX_TAPS as usize],
}

#[cfg(test)]
mod tests {
    use super::super::plan::{Features, Kernel, MipStore, PipelineSpec};
    use super::*;
    use crate::shader::ShaderComposer;

    /// The size naga lays out for the `Params` struct of the kernel `spec` compiles.
    fn wgsl_params_size(spec: PipelineSpec) -> usize {
        let mut c = ShaderComposer::new().unwrap();
        let (path, src) = spec.kernel.source();
        let m = c.compose(path, src, &spec.defs()).unwrap();
        let mut layouter = wgpu::naga::proc::Layouter::default();
        layouter.update(m.to_ctx()).unwrap();
        let (handle, _) = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref().is_some_and(|n| n.starts_with("Params")))
            .expect("Params struct");
        layouter[handle].size as usize
    }

    #[test]
    fn bloom_params_match_wgsl() {
        let spec = PipelineSpec::bloom_default(Kernel::Down);
        assert_eq!(wgsl_params_size(spec), std::mem::size_of::<BloomParams>());
        assert!(std::mem::size_of::<BloomParams>() as u64 <= SLOT);
    }

    #[test]
    fn classic_params_match_wgsl() {
        let spec = PipelineSpec::bloom_default(Kernel::ClassicBlur);
        assert_eq!(wgsl_params_size(spec), std::mem::size_of::<ClassicParams>());
    }

    /// Every pipeline the plan can ask for, once each.
    fn every_spec() -> Vec<PipelineSpec> {
        use Kernel::*;
        let kernels = [
            ClassicCopy,
            ClassicBlur,
            DownFirst,
            Down,
            DownPair,
            Tail,
            Up,
            UpChain2,
            UpChain3,
            Composite,
        ];
        let mut specs = std::collections::HashSet::new();
        for bits in 0u32..128 {
            for mip in [MipStore::Direct, MipStore::Rg11b10, MipStore::Rg11b10Staged] {
                let b = |i: u32| bits & (1 << i) != 0;
                let f = Features {
                    out_f32: b(0),
                    separate_source: b(1),
                    manual_bilinear: b(2),
                    threshold: b(3),
                    karis: b(4),
                    first_box: b(5),
                    in_place: b(6),
                    mip,
                };
                for k in kernels {
                    for u0 in [false, true] {
                        specs.insert(PipelineSpec::new(k, f, u0));
                    }
                }
            }
        }
        specs.into_iter().collect()
    }

    /// Every pipeline composes and stays within WebGPU's default 16 KiB of workgroup storage.
    #[test]
    fn every_pipeline_fits_webgpu_workgroup_storage() {
        let limit = wgpu::Limits::default().max_compute_workgroup_storage_size;
        assert_eq!(limit, 16384);
        let mut c = ShaderComposer::new().unwrap();
        let specs = every_spec();
        assert!(specs.len() > 50, "{}", specs.len());
        for spec in specs {
            let (path, src) = spec.kernel.source();
            let m = c.compose(path, src, &spec.defs()).unwrap();
            let mut layouter = wgpu::naga::proc::Layouter::default();
            layouter.update(m.to_ctx()).unwrap();
            let bytes: u32 = m
                .global_variables
                .iter()
                .filter(|(_, v)| v.space == wgpu::naga::AddressSpace::WorkGroup)
                .map(|(_, v)| layouter[v.ty].size)
                .sum();
            assert!(bytes <= limit, "{spec:?}: {bytes} > {limit}");
        }
    }
}
