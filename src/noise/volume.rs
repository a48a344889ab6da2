//! The shared noise volume: a tileable, mipmapped 3D texture generated on the GPU.

use crate::error::{Error, Result};
use crate::shader::{ShaderComposer, ShaderDef, ShaderDefs};

/// Storage format of the noise volume, ordered from cheapest to most precise (the scene picks
/// the maximum any consumer asks for).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NoiseFormat {
    /// One channel (r = channel 0 only), 1 byte per texel. 128³: 2 MiB (+ mips).
    R8Unorm,
    /// Four channels, 8 bits each. The default; 128³: 8 MiB (+ mips).
    #[default]
    Rgba8Unorm,
    /// Four channels, half floats. 128³: 16 MiB (+ mips).
    Rgba16Float,
}

impl NoiseFormat {
    /// All formats, cheapest first.
    pub const ALL: [NoiseFormat; 3] = [Self::R8Unorm, Self::Rgba8Unorm, Self::Rgba16Float];

    /// The wgpu texture format.
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            Self::R8Unorm => wgpu::TextureFormat::R8Unorm,
            Self::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
            Self::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
        }
    }

    /// Bytes per texel.
    pub fn bytes_per_texel(self) -> u32 {
        match self {
            Self::R8Unorm => 1,
            Self::Rgba8Unorm => 4,
            Self::Rgba16Float => 8,
        }
    }

    /// Number of noise channels stored (1 or 4).
    pub fn channels(self) -> usize {
        match self {
            Self::R8Unorm => 1,
            _ => 4,
        }
    }

    /// Short lowercase name (`r8`, `rgba8`, `rgba16f`) used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::R8Unorm => "r8",
            Self::Rgba8Unorm => "rgba8",
            Self::Rgba16Float => "rgba16f",
        }
    }
}

/// Smallest volume side accepted.
pub const MIN_SIZE: u32 = 16;
/// Largest volume side accepted.
pub const MAX_SIZE: u32 = 256;

/// What a consumer asks of the noise volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct NoiseVolumeDesc {
    /// Texels per side: a power of two in [16, 256]. Default 128 ("usually more than enough",
    /// thesis Appendix B). The noise period equals the size, so the volume tiles exactly.
    pub size: u32,
    /// Storage format. Default [`NoiseFormat::Rgba8Unorm`].
    pub format: NoiseFormat,
}

impl Default for NoiseVolumeDesc {
    fn default() -> Self {
        Self {
            size: 128,
            format: NoiseFormat::Rgba8Unorm,
        }
    }
}

impl NoiseVolumeDesc {
    /// The combined request of two consumers: the larger size and the more precise format.
    pub fn merge(self, other: Self) -> Self {
        Self {
            size: self.size.max(other.size),
            format: self.format.max(other.format),
        }
    }

    /// Checks the size range.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `size` is a power of two in [16, 256].
    pub fn validate(&self) -> Result<()> {
        if !(MIN_SIZE..=MAX_SIZE).contains(&self.size) || !self.size.is_power_of_two() {
            return Err(Error::invalid(
                "noise",
                "size",
                self.size,
                "must be a power of two in [16, 256]",
            ));
        }
        Ok(())
    }

    /// Number of mip levels (full chain down to 1³).
    pub fn mip_levels(&self) -> u32 {
        self.size.max(1).ilog2() + 1
    }

    /// GPU bytes of the texture with its full mip chain.
    pub fn bytes(&self) -> u64 {
        (0..self.mip_levels())
            .map(|l| {
                let s = u64::from((self.size >> l).max(1));
                s * s * s * u64::from(self.format.bytes_per_texel())
            })
            .sum()
    }
}

/// The shared noise volume: four independent tileable noise functions (r, g, b: fBm gradient
/// noise; a: turbulence) with period equal to the volume size, full mip chain, and a
/// repeat-addressed trilinear sampler. Generated on the GPU when created.
#[derive(Debug)]
pub struct NoiseVolume {
    desc: NoiseVolumeDesc,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

/// Staging budget for one generation slab (bytes).
const SLAB_BYTES: u64 = 8 << 20;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Zeroable, bytemuck::Pod)]
struct GenParams {
    base_size: u32,
    level_size: u32,
    z0: u32,
    depth: u32,
    row_words: u32,
    slice_words: u32,
    units_per_row: u32,
    _pad: u32,
}

impl NoiseVolume {
    /// Creates the texture and generates every mip level on the GPU (one compute dispatch and
    /// one copy per slab of ≤ 8 MiB). Submits its own command buffers on `queue`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an invalid `desc`, [`Error::Shader`] if the generator
    /// fails to compose.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        composer: &mut ShaderComposer,
        desc: NoiseVolumeDesc,
    ) -> Result<Self> {
        desc.validate()?;
        let format = desc.format;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sfumato noise volume"),
            size: wgpu::Extent3d {
                width: desc.size,
                height: desc.size,
                depth_or_array_layers: desc.size,
            },
            mip_level_count: desc.mip_levels(),
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format: format.texture_format(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_DST
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });

        let mut defs = ShaderDefs::new();
        match format {
            NoiseFormat::R8Unorm => {
                defs.insert("FORMAT_R8", ShaderDef::Bool(true));
            }
            NoiseFormat::Rgba16Float => {
                defs.insert("FORMAT_RGBA16F", ShaderDef::Bool(true));
            }
            NoiseFormat::Rgba8Unorm => {}
        }
        let src = include_str!("../../wgsl/noise/generate.wgsl");
        let path = "wgsl/noise/generate.wgsl";
        let base_pipe =
            composer.compute_pipeline(device, path, src, &defs, "sfumato noise generate")?;
        defs.insert("MIP", ShaderDef::Bool(true));
        let mip_pipe = composer.compute_pipeline(device, path, src, &defs, "sfumato noise mip")?;

        let bpp = format.bytes_per_texel();
        let row_bytes = (desc.size * bpp).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let slice_bytes = u64::from(row_bytes) * u64::from(desc.size);
        let slab_depth = (SLAB_BYTES / slice_bytes).clamp(1, u64::from(desc.size)) as u32;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sfumato noise staging"),
            size: slice_bytes * u64::from(slab_depth),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sfumato noise params"),
            size: std::mem::size_of::<GenParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });

        for level in 0..desc.mip_levels() {
            let ls = (desc.size >> level).max(1);
            let lrow = (ls * bpp).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
                * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
            let lslice = lrow * ls;
            let units = if format == NoiseFormat::R8Unorm {
                ls.div_ceil(4)
            } else {
                ls
            };
            let pipe = if level == 0 { &base_pipe } else { &mip_pipe };
            let src_view = (level > 0).then(|| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("sfumato noise mip source"),
                    base_mip_level: level - 1,
                    mip_level_count: Some(1),
                    ..Default::default()
                })
            });
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: staging.as_entire_binding(),
                },
            ];
            if let Some(v) = &src_view {
                entries.push(wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(v),
                });
            }
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sfumato noise generate"),
                layout: &pipe.get_bind_group_layout(0),
                entries: &entries,
            });
            let mut z0 = 0;
            while z0 < ls {
                let depth = slab_depth.min(ls - z0);
                let p = GenParams {
                    base_size: desc.size,
                    level_size: ls,
                    z0,
                    depth,
                    row_words: lrow / 4,
                    slice_words: lslice / 4,
                    units_per_row: units,
                    _pad: 0,
                };
                queue.write_buffer(&params, 0, bytemuck::bytes_of(&p));
                let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("sfumato noise generate"),
                });
                {
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("sfumato noise generate"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(pipe);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups(units.div_ceil(8), ls.div_ceil(8), depth);
                }
                enc.copy_buffer_to_texture(
                    wgpu::TexelCopyBufferInfo {
                        buffer: &staging,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(lrow),
                            rows_per_image: Some(ls),
                        },
                    },
                    wgpu::TexelCopyTextureInfo {
                        texture: &texture,
                        mip_level: level,
                        origin: wgpu::Origin3d { x: 0, y: 0, z: z0 },
                        aspect: wgpu::TextureAspect::All,
                    },
                    wgpu::Extent3d {
                        width: ls,
                        height: ls,
                        depth_or_array_layers: depth,
                    },
                );
                queue.submit([enc.finish()]);
                z0 += depth;
            }
        }

        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("sfumato noise volume"),
            ..Default::default()
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sfumato noise repeat trilinear"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        Ok(Self {
            desc,
            texture,
            view,
            sampler,
        })
    }

    /// Size and format.
    pub fn desc(&self) -> NoiseVolumeDesc {
        self.desc
    }
    /// The 3D texture (all mips).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }
    /// A view of all mips, for `texture_3d<f32>` bindings.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }
    /// The repeat-addressed trilinear (mipmapped) sampler.
    pub fn sampler(&self) -> &wgpu::Sampler {
        &self.sampler
    }
    /// GPU memory of the texture and its mip chain, in bytes (the staging buffers are freed
    /// after creation).
    pub fn bytes(&self) -> u64 {
        self.desc.bytes()
    }
}
