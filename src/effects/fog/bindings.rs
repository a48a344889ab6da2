//! The bind group layout of each fog kernel (from its typed key), its bind groups, and the
//! node-owned textures they bind.

use super::gpu::{HALF_LENGTH_FORMAT, HALF_MARCH_FORMAT};
use super::node::missing;
use super::plan::{FogPipelineKey, Kernel};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::NoiseVolume;

#[derive(Clone)]
pub(super) struct FogPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

/// A node-owned texture.
pub(super) struct Owned {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub bytes: u64,
}

impl Owned {
    pub fn new(
        device: &wgpu::Device,
        label: &str,
        size: [u32; 2],
        format: wgpu::TextureFormat,
    ) -> Self {
        let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
        let (texture, view) = crate::node::texture_2d(device, label, size, format, usage);
        let bpp = format.block_copy_size(None).unwrap_or(16);
        let bytes = u64::from(size[0]) * u64::from(size[1]) * u64::from(bpp);
        Self {
            texture,
            view,
            bytes,
        }
    }

    pub fn matches(&self, size: [u32; 2], format: wgpu::TextureFormat) -> bool {
        let s = self.texture.size();
        [s.width, s.height] == size && self.texture.format() == format
    }
}

/// The half-resolution march's textures (Marched with [`super::MarchResolution::Half`]).
pub(super) struct HalfTextures {
    pub march: Owned,
    pub length: Owned,
}

pub(super) fn create_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    key: &FogPipelineKey,
) -> FogPipeline {
    let cs = wgpu::ShaderStages::COMPUTE;
    let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: cs,
        ty,
        count: None,
    };
    let buffer = |ty| wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    let texture = |sample_type, view_dimension, multisampled| wgpu::BindingType::Texture {
        sample_type,
        view_dimension,
        multisampled,
    };
    let plain = texture(
        wgpu::TextureSampleType::Float { filterable: false },
        wgpu::TextureViewDimension::D2,
        false,
    );
    let storage = |access, format| wgpu::BindingType::StorageTexture {
        access,
        format,
        view_dimension: wgpu::TextureViewDimension::D2,
    };
    let write = wgpu::StorageTextureAccess::WriteOnly;
    let mut entries = vec![entry(1, buffer(wgpu::BufferBindingType::Uniform))];
    if key.kernel != Kernel::Upsample {
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        entries.push(entry(2, buffer(ro)));
    }
    if key.color.is_some_and(|c| !c.in_place) {
        entries.push(entry(3, plain));
    }
    let depth_dim = wgpu::TextureViewDimension::D2;
    let depth = texture(wgpu::TextureSampleType::Depth, depth_dim, key.depth_ms);
    entries.push(entry(4, depth));
    if let Some(c) = key.color {
        let access = if c.in_place {
            wgpu::StorageTextureAccess::ReadWrite
        } else {
            write
        };
        entries.push(entry(5, storage(access, c.format.format())));
    }
    if key.noise_volume {
        let filterable = wgpu::TextureSampleType::Float { filterable: true };
        let d3 = wgpu::TextureViewDimension::D3;
        entries.push(entry(6, texture(filterable, d3, false)));
        let sampler = wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering);
        entries.push(entry(7, sampler));
    }
    match key.kernel {
        Kernel::MarchHalf => {
            entries.push(entry(8, storage(write, HALF_MARCH_FORMAT)));
            entries.push(entry(9, storage(write, HALF_LENGTH_FORMAT)));
        }
        Kernel::Upsample => {
            entries.push(entry(8, plain));
            entries.push(entry(9, plain));
        }
        Kernel::Classic | Kernel::Integrated | Kernel::March => {}
    }
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("sfumato fog"),
        entries: &entries,
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("sfumato fog"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("sfumato fog"),
        layout: Some(&pipeline_layout),
        module,
        entry_point: Some(key.kernel.entry_point()),
        compilation_options: Default::default(),
        cache: None,
    });
    FogPipeline { layout, pipeline }
}

/// The resources a bind group of this node may use.
pub(super) struct BindResources<'a> {
    pub fog: &'a wgpu::Buffer,
    pub lights: &'a wgpu::Buffer,
    /// The scratch copy of the color (copy path).
    pub scratch: Option<&'a wgpu::TextureView>,
    pub depth: &'a wgpu::TextureView,
    pub color: &'a wgpu::TextureView,
    pub volume: Option<&'a NoiseVolume>,
    pub half: Option<&'a HalfTextures>,
}

pub(super) fn create_bind_group(
    device: &wgpu::Device,
    pipe: &FogPipeline,
    key: &FogPipelineKey,
    r: &BindResources<'_>,
) -> Result<wgpu::BindGroup> {
    let view = |binding, v| wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(v),
    };
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 1,
        resource: r.fog.as_entire_binding(),
    }];
    if key.kernel != Kernel::Upsample {
        entries.push(wgpu::BindGroupEntry {
            binding: 2,
            resource: r.lights.as_entire_binding(),
        });
    }
    if key.color.is_some_and(|c| !c.in_place) {
        entries.push(view(3, r.scratch.ok_or_else(|| missing(Slot::HdrColor))?));
    }
    entries.push(view(4, r.depth));
    if key.color.is_some() {
        entries.push(view(5, r.color));
    }
    if key.noise_volume {
        let vol = r.volume.ok_or_else(|| missing(Slot::NoiseVolume))?;
        entries.push(view(6, vol.view()));
        entries.push(wgpu::BindGroupEntry {
            binding: 7,
            resource: wgpu::BindingResource::Sampler(vol.sampler()),
        });
    }
    if matches!(key.kernel, Kernel::MarchHalf | Kernel::Upsample) {
        let half = r.half.ok_or_else(|| missing(Slot::HdrColor))?;
        entries.push(view(8, &half.march.view));
        entries.push(view(9, &half.length.view));
    }
    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sfumato fog"),
        layout: &pipe.layout,
        entries: &entries,
    }))
}

/// What one pair of bind groups binds: the host's color and depth views, the pipeline keys
/// and the node's resource generation (bumped when node-owned textures are rebuilt).
#[derive(Clone, PartialEq)]
pub(super) struct BindKey {
    pub color: wgpu::TextureView,
    pub depth: wgpu::TextureView,
    pub main: FogPipelineKey,
    pub march: Option<FogPipelineKey>,
    pub generation: u64,
}

/// The bind groups of one [`BindKey`].
pub(super) struct BindGroups {
    /// The kernel that writes the color.
    pub group: wgpu::BindGroup,
    /// The half-resolution march.
    pub march_group: Option<wgpu::BindGroup>,
}

/// The bind groups of the last two keys (hosts such as Bevy alternate two main textures).
pub(super) type BindCache = crate::bind_cache::BindCache<BindKey, BindGroups>;
