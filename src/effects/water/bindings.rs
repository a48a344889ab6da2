//! The bind group layout of each water kernel (from its typed key), the Ocean tier's
//! node-owned buffers and textures, and the bind groups over them.

use super::gpu::{FftStage, OceanUniform, CASCADE_FORMAT, FFT_STAGE_STRIDE};
use super::plan::{Kernel, WaterPipelineKey};
use crate::error::{Error, Result};
use crate::node::Slot;
use crate::noise::NoiseVolume;

#[derive(Clone)]
pub(super) struct WaterPipeline {
    pub layout: wgpu::BindGroupLayout,
    pub pipeline: wgpu::ComputePipeline,
}

fn missing(slot: Slot) -> Error {
    Error::MissingInput {
        node: "water",
        slot,
    }
}

const CS: wgpu::ShaderStages = wgpu::ShaderStages::COMPUTE;

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: CS,
        ty,
        count: None,
    }
}

fn buffer(ty: wgpu::BufferBindingType, dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

fn texture(
    filterable: bool,
    dim: wgpu::TextureViewDimension,
    depth_ms: Option<bool>,
) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type: match depth_ms {
            Some(_) => wgpu::TextureSampleType::Depth,
            None => wgpu::TextureSampleType::Float { filterable },
        },
        view_dimension: dim,
        multisampled: depth_ms.unwrap_or(false),
    }
}

fn layout_entries(key: &WaterPipelineKey) -> Vec<wgpu::BindGroupLayoutEntry> {
    use wgpu::BufferBindingType::{Storage, Uniform};
    use wgpu::TextureViewDimension as Dim;
    let filtering = wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering);
    let storage_tex = |access, format, dim| wgpu::BindingType::StorageTexture {
        access,
        format,
        view_dimension: dim,
    };
    let mut e = Vec::new();
    match key.kernel {
        Kernel::Classic | Kernel::Ocean => {
            e.push(entry(0, buffer(Uniform, false)));
            e.push(entry(1, texture(false, Dim::D2, Some(key.depth_ms))));
            let format = if key.rgba32f {
                wgpu::TextureFormat::Rgba32Float
            } else {
                wgpu::TextureFormat::Rgba16Float
            };
            let access = if key.in_place {
                wgpu::StorageTextureAccess::ReadWrite
            } else {
                wgpu::StorageTextureAccess::WriteOnly
            };
            e.push(entry(2, storage_tex(access, format, Dim::D2)));
            if key.kernel == Kernel::Ocean && !key.in_place {
                e.push(entry(3, texture(false, Dim::D2, None)));
            }
            e.push(entry(4, texture(true, Dim::Cube, None)));
            e.push(entry(5, filtering));
            if key.noise_volume {
                e.push(entry(6, texture(true, Dim::D3, None)));
                e.push(entry(7, filtering));
            }
            if key.kernel == Kernel::Ocean {
                e.push(entry(8, texture(true, Dim::D2Array, None)));
                e.push(entry(9, texture(true, Dim::D2Array, None)));
                e.push(entry(10, filtering));
            }
        }
        Kernel::Spectrum => {
            e.push(entry(0, buffer(Uniform, false)));
            e.push(entry(1, buffer(Storage { read_only: true }, false)));
            e.push(entry(3, buffer(Storage { read_only: false }, false)));
            e.push(entry(4, buffer(Storage { read_only: false }, false)));
        }
        Kernel::FftStage => {
            e.push(entry(3, buffer(Storage { read_only: false }, false)));
            e.push(entry(4, buffer(Storage { read_only: false }, false)));
            e.push(entry(5, buffer(Uniform, true)));
            e.push(entry(6, buffer(Storage { read_only: true }, false)));
            e.push(entry(7, buffer(Storage { read_only: true }, false)));
        }
        Kernel::Assemble => {
            let w = wgpu::StorageTextureAccess::WriteOnly;
            e.push(entry(0, buffer(Uniform, false)));
            e.push(entry(6, buffer(Storage { read_only: true }, false)));
            e.push(entry(7, buffer(Storage { read_only: true }, false)));
            e.push(entry(8, buffer(Storage { read_only: false }, false)));
            e.push(entry(9, storage_tex(w, CASCADE_FORMAT, Dim::D2Array)));
            e.push(entry(10, storage_tex(w, CASCADE_FORMAT, Dim::D2Array)));
        }
    }
    e
}

pub(super) fn create_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    key: &WaterPipelineKey,
) -> WaterPipeline {
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("sfumato water"),
        entries: &layout_entries(key),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("sfumato water"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("sfumato water"),
        layout: Some(&pipeline_layout),
        module,
        entry_point: Some(key.kernel.entry_point()),
        compilation_options: Default::default(),
        cache: None,
    });
    WaterPipeline { layout, pipeline }
}

/// The Ocean tier's buffers and textures for one `(n, cascades)`.
pub(super) struct OceanResources {
    pub n: u32,
    pub cascades: u32,
    pub uniform: wgpu::Buffer,
    pub init: wgpu::Buffer,
    pub stages: wgpu::Buffer,
    /// Ping-pong field buffers: (a, b) twice.
    pub fields: [wgpu::Buffer; 4],
    pub foam: wgpu::Buffer,
    pub disp: wgpu::Texture,
    pub disp_view: wgpu::TextureView,
    pub deriv: wgpu::Texture,
    pub deriv_view: wgpu::TextureView,
    pub sampler: wgpu::Sampler,
    pub bytes: u64,
}

impl OceanResources {
    pub fn new(device: &wgpu::Device, n: u32, cascades: u32) -> Self {
        let elems = u64::from(n) * u64::from(n) * u64::from(cascades);
        let buf = |label, size, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let storage = U::STORAGE | U::COPY_DST;
        let uniform = buf(
            "sfumato water ocean params",
            std::mem::size_of::<OceanUniform>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let init = buf("sfumato water spectrum", elems * 32, storage);
        let stage_count = 2 * u64::from(n.ilog2());
        let stages = buf(
            "sfumato water fft stages",
            stage_count * FFT_STAGE_STRIDE,
            U::UNIFORM | U::COPY_DST,
        );
        let fields = std::array::from_fn(|_| {
            buf("sfumato water fft field", elems * 16, storage | U::COPY_SRC)
        });
        let foam = buf("sfumato water foam", elems * 4, storage);
        let tex = |label| {
            let t = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: n,
                    height: n,
                    depth_or_array_layers: cascades,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: CASCADE_FORMAT,
                usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let v = t.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            });
            (t, v)
        };
        let (disp, disp_view) = tex("sfumato water displacement");
        let (deriv, deriv_view) = tex("sfumato water derivatives");
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("sfumato water cascades"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let bytes = std::mem::size_of::<OceanUniform>() as u64
            + elems * (32 + 4 * 16 + 4 + 2 * 8)
            + stage_count * FFT_STAGE_STRIDE;
        Self {
            n,
            cascades,
            uniform,
            init,
            stages,
            fields,
            foam,
            disp,
            disp_view,
            deriv,
            deriv_view,
            sampler,
            bytes,
        }
    }

    /// Writes the stage table (once per size).
    pub fn write_stages(&self, queue: &wgpu::Queue) {
        for (i, s) in super::plan::fft_stages(self.n).enumerate() {
            let s: FftStage = s;
            queue.write_buffer(
                &self.stages,
                i as u64 * FFT_STAGE_STRIDE,
                bytemuck::bytes_of(&s),
            );
        }
    }
}

/// The FFT chain's bind groups (target independent).
pub(super) struct FftGroups {
    pub spectrum: wgpu::BindGroup,
    /// Stage reading fields 0/1, writing 2/3; and the reverse.
    pub stage: [wgpu::BindGroup; 2],
    pub assemble: wgpu::BindGroup,
}

fn bentry(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: b.as_entire_binding(),
    }
}

fn tentry(binding: u32, v: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(v),
    }
}

pub(super) fn fft_groups(
    device: &wgpu::Device,
    [spectrum, stage, assemble]: [&WaterPipeline; 3],
    r: &OceanResources,
) -> FftGroups {
    let group = |p: &WaterPipeline, entries: &[wgpu::BindGroupEntry<'_>]| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sfumato water fft"),
            layout: &p.layout,
            entries,
        })
    };
    let f = &r.fields;
    let stage_entry = wgpu::BindGroupEntry {
        binding: 5,
        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &r.stages,
            offset: 0,
            size: wgpu::BufferSize::new(std::mem::size_of::<FftStage>() as u64),
        }),
    };
    FftGroups {
        spectrum: group(
            spectrum,
            &[
                bentry(0, &r.uniform),
                bentry(1, &r.init),
                bentry(3, &f[0]),
                bentry(4, &f[1]),
            ],
        ),
        stage: [
            group(
                stage,
                &[
                    bentry(6, &f[0]),
                    bentry(7, &f[1]),
                    bentry(3, &f[2]),
                    bentry(4, &f[3]),
                    stage_entry.clone(),
                ],
            ),
            group(
                stage,
                &[
                    bentry(6, &f[2]),
                    bentry(7, &f[3]),
                    bentry(3, &f[0]),
                    bentry(4, &f[1]),
                    stage_entry,
                ],
            ),
        ],
        assemble: group(
            assemble,
            &[
                bentry(0, &r.uniform),
                bentry(6, &f[0]),
                bentry(7, &f[1]),
                bentry(8, &r.foam),
                tentry(9, &r.disp_view),
                tentry(10, &r.deriv_view),
            ],
        ),
    }
}

/// What the surface bind group binds.
pub(super) struct SurfaceResources<'a> {
    pub params: &'a wgpu::Buffer,
    pub depth: &'a wgpu::TextureView,
    pub color: &'a wgpu::TextureView,
    pub scratch: Option<&'a wgpu::TextureView>,
    pub env: &'a wgpu::TextureView,
    pub env_sampler: &'a wgpu::Sampler,
    pub volume: Option<&'a NoiseVolume>,
    pub ocean: Option<&'a OceanResources>,
}

pub(super) fn surface_group(
    device: &wgpu::Device,
    pipe: &WaterPipeline,
    key: &WaterPipelineKey,
    r: &SurfaceResources<'_>,
) -> Result<wgpu::BindGroup> {
    let mut e = vec![
        bentry(0, r.params),
        tentry(1, r.depth),
        tentry(2, r.color),
        tentry(4, r.env),
        wgpu::BindGroupEntry {
            binding: 5,
            resource: wgpu::BindingResource::Sampler(r.env_sampler),
        },
    ];
    if key.kernel == Kernel::Ocean && !key.in_place {
        e.push(tentry(3, r.scratch.ok_or_else(|| missing(Slot::HdrColor))?));
    }
    if key.noise_volume {
        let v = r.volume.ok_or_else(|| missing(Slot::NoiseVolume))?;
        e.push(tentry(6, v.view()));
        e.push(wgpu::BindGroupEntry {
            binding: 7,
            resource: wgpu::BindingResource::Sampler(v.sampler()),
        });
    }
    if key.kernel == Kernel::Ocean {
        let o = r.ocean.ok_or_else(|| missing(Slot::HdrColor))?;
        e.push(tentry(8, &o.disp_view));
        e.push(tentry(9, &o.deriv_view));
        e.push(wgpu::BindGroupEntry {
            binding: 10,
            resource: wgpu::BindingResource::Sampler(&o.sampler),
        });
    }
    Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("sfumato water"),
        layout: &pipe.layout,
        entries: &e,
    }))
}

/// What one surface bind group binds.
#[derive(Clone, PartialEq)]
pub(super) struct BindKey {
    pub color: wgpu::TextureView,
    pub depth: wgpu::TextureView,
    pub env: Option<wgpu::TextureView>,
    pub key: WaterPipelineKey,
    pub generation: u64,
}

pub(super) type BindCache = crate::bind_cache::BindCache<BindKey, wgpu::BindGroup>;
