//! The fog node: uploads, pipelines keyed by tier/format/noise source, and the recorded work
//! (one copy of the host color into a node-owned scratch texture, then one compute pass).

use std::sync::Arc;

use glam::DVec4;

use super::settings::{validate_lights, Fog, FogLight, FogTier};
use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::node::{
    compute_pass, EffectNode, FrameTargets, NodeStats, PipelineCache, PipelineKey, PrepareContext,
    Slot,
};
use crate::noise::{NoiseSource, NoiseVolume};
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::{wrap_time, View, ViewUniform};

const LABEL: &str = "fog";
const SHADER_PATH: &str = "wgsl/fog/fog.wgsl";
const SHADER: &str = include_str!("../../../wgsl/fog/fog.wgsl");

/// GPU layout of the fog parameters. Must be kept in sync with `struct FogParams` in
/// `wgsl/fog/fog.wgsl` (a test compares `size_of` with the size naga reports).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct FogUniform {
    mist_color: [f32; 3],
    density: f32,
    noise_origin: [f32; 3],
    noise_scale: f32,
    size: [u32; 2],
    light_count: u32,
    steps: u32,
    max_distance: f32,
    contrast: f32,
    jitter: u32,
    frame: u32,
}

/// GPU layout of one light. Must be kept in sync with `struct FogLight` in `wgsl/fog/fog.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct LightGpu {
    position: [f32; 3],
    c: f32,
    color: [f32; 3],
    q: f32,
}

struct FogPipeline {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

struct Scratch {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    bytes: u64,
}

struct BindCache {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    key: PipelineKey,
    generation: u64,
    group: wgpu::BindGroup,
}

/// The volumetric fog node (see the module docs of [`crate::effects::fog`] for the formulas).
///
/// Reads [`Slot::HdrColor`] and [`Slot::Depth`] (+ [`Slot::NoiseVolume`] for Marched with the
/// volume), writes [`Slot::HdrColor`] in place. The color target must be `Rgba16Float` or
/// `Rgba32Float` with `STORAGE_BINDING | COPY_SRC`; depth is a `Depth32Float` view.
///
/// Per frame it records a copy of the color into a node-owned scratch texture (a compute pass
/// cannot sample and storage-write one texture; the copy costs about one read + one write of the
/// color, as a compute pass [`crate::fullscreen::CopyPass`]: a transfer copy of a storage image
/// measured 0.30 ms at 1080p on an H100, the compute copy reaches the floor) and one compute pass (`fog/<tier>`). The scratch texture
/// is (re)allocated only when the target size or format changes and is counted in
/// [`NodeStats::gpu_bytes`]. With 0 lights the pass still runs: it sanitizes the color (NaN → 0,
/// clamp to `[0, 65504]`) and, for Marched, nothing else changes either (the mist only exists
/// where lights are), so the output equals the sanitized input.
pub struct FogNode {
    params: Fog,
    lights: Vec<FogLight>,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: PipelineCache<FogPipeline>,
    view_buffer: Option<wgpu::Buffer>,
    fog_buffer: Option<wgpu::Buffer>,
    light_buffer: Option<wgpu::Buffer>,
    light_staging: Vec<LightGpu>,
    scratch: Option<Scratch>,
    copy: crate::fullscreen::CopyPass,
    generation: u64,
    /// Bind groups of the last two color/depth view pairs (hosts such as Bevy alternate two
    /// main textures), most recent last.
    bind: Vec<BindCache>,
    key: Option<PipelineKey>,
}

impl FogNode {
    /// Creates the node with `lights` (at most [`super::MAX_LIGHTS`]). Nothing is allocated on
    /// the GPU until the first `prepare`. Marched with [`NoiseSource::Volume`] needs `volume`;
    /// the other tiers ignore it (and never bind it).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid settings or lights, [`Error::MissingInput`] when
    /// the volume is needed but not given.
    pub fn new(params: Fog, lights: &[FogLight], volume: Option<Arc<NoiseVolume>>) -> Result<Self> {
        params.validate()?;
        validate_lights(lights)?;
        let volume = match params.volume_request() {
            None => None,
            Some(_) => Some(volume.ok_or(Error::MissingInput {
                node: LABEL,
                slot: Slot::NoiseVolume,
            })?),
        };
        Ok(Self {
            params,
            lights: lights.to_vec(),
            volume,
            pipelines: PipelineCache::default(),
            view_buffer: None,
            fog_buffer: None,
            light_buffer: None,
            light_staging: Vec::new(),
            scratch: None,
            copy: crate::fullscreen::CopyPass::new(),
            generation: 0,
            bind: Vec::new(),
            key: None,
        })
    }

    /// Current settings.
    pub fn params(&self) -> &Fog {
        &self.params
    }

    /// Current lights.
    pub fn lights(&self) -> &[FogLight] {
        &self.lights
    }

    /// Replaces the settings. Any change is allowed except one that needs a noise volume the
    /// node was created without.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid values, [`Error::MissingInput`] when the new
    /// settings read a volume this node has not got.
    pub fn set_params(&mut self, params: Fog) -> Result<()> {
        params.validate()?;
        if params.volume_request().is_some() && self.volume.is_none() {
            return Err(Error::MissingInput {
                node: LABEL,
                slot: Slot::NoiseVolume,
            });
        }
        self.params = params;
        Ok(())
    }

    /// Replaces the lights (uploaded on the next `prepare`; the buffer grows to the next power
    /// of two when needed and never shrinks).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for more than [`super::MAX_LIGHTS`] or an invalid light.
    pub fn set_lights(&mut self, lights: &[FogLight]) -> Result<()> {
        validate_lights(lights)?;
        self.lights.clear();
        self.lights.extend_from_slice(lights);
        Ok(())
    }

    fn reads_volume(&self) -> bool {
        self.params.volume_request().is_some()
    }

    fn pipeline_key(&self, format: wgpu::TextureFormat, depth_samples: u32) -> Result<PipelineKey> {
        let mut defs = ShaderDefs::new();
        if depth_samples > 1 {
            // multisampled depth (e.g. a Bevy camera with MSAA): sample 0 is read
            defs.insert("DEPTH_MS", ShaderDef::Bool(true));
        }
        match format {
            wgpu::TextureFormat::Rgba32Float => {
                defs.insert("OUT_RGBA32F", ShaderDef::Bool(true));
            }
            wgpu::TextureFormat::Rgba16Float => {}
            _ => {
                return Err(Error::UnsupportedFormat {
                    node: LABEL,
                    format,
                    reason: "fog writes from compute: Rgba16Float or Rgba32Float with \
                             STORAGE_BINDING | COPY_SRC",
                })
            }
        }
        let tier = match self.params.tier {
            FogTier::Classic => "TIER_CLASSIC",
            FogTier::Integrated => "TIER_INTEGRATED",
            FogTier::Marched => "TIER_MARCHED",
        };
        defs.insert(tier, ShaderDef::Bool(true));
        if self.params.tier == FogTier::Marched && self.params.noise_source == NoiseSource::Volume {
            defs.insert("NOISE_VOLUME", ShaderDef::Bool(true));
        }
        Ok(PipelineKey {
            format,
            samples: depth_samples.max(1),
            defs,
        })
    }
}

/// A camera-relative copy of the view: `world_from_clip` maps clip space to world positions
/// minus the camera position, computed in f64 (so 1e6 world coordinates keep their precision).
fn relative_view_uniform(view: &View) -> ViewUniform {
    let mut u = view.uniform();
    let mut v = view.view_from_world.as_dmat4();
    v.w_axis = DVec4::new(0.0, 0.0, 0.0, 1.0);
    let clip = view.clip_from_view.as_dmat4() * v;
    let f = |m: glam::DMat4| m.as_mat4().to_cols_array_2d();
    u.view_from_world = f(v);
    u.clip_from_world = f(clip);
    u.world_from_view = f(v.inverse());
    u.world_from_clip = f(clip.inverse());
    u.camera_position = [0.0, 0.0, 0.0, 1.0];
    u
}

/// Noise tile coordinates of the camera, `camera·scale + offset + phase(scroll)`, wrapped to
/// \[0, 1) in f64.
fn noise_origin(view: &View, fog: &Fog) -> [f32; 3] {
    let s = f64::from(fog.noise_scale);
    let c = view.camera_position.to_array();
    let o = fog.noise_offset.to_array();
    let v = fog.noise_scroll.to_array();
    std::array::from_fn(|i| {
        let t = wrap_time(c[i] * s, 1.0)
            + wrap_time(f64::from(o[i]), 1.0)
            + f64::from(view.phase(f64::from(v[i])));
        wrap_time(t, 1.0) as f32
    })
}

fn storage_format_ok(format: wgpu::TextureFormat) -> bool {
    matches!(
        format,
        wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
    )
}

fn create_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    key: &PipelineKey,
    with_volume: bool,
) -> FogPipeline {
    let cs = wgpu::ShaderStages::COMPUTE;
    let uniform = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: cs,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let mut entries = vec![
        uniform(0),
        uniform(1),
        wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: cs,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 3,
            visibility: cs,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: false },
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 4,
            visibility: cs,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: key.samples > 1,
            },
            count: None,
        },
        wgpu::BindGroupLayoutEntry {
            binding: 5,
            visibility: cs,
            ty: wgpu::BindingType::StorageTexture {
                access: wgpu::StorageTextureAccess::WriteOnly,
                format: key.format,
                view_dimension: wgpu::TextureViewDimension::D2,
            },
            count: None,
        },
    ];
    if with_volume {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 6,
            visibility: cs,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable: true },
                view_dimension: wgpu::TextureViewDimension::D3,
                multisampled: false,
            },
            count: None,
        });
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 7,
            visibility: cs,
            ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            count: None,
        });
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
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    FogPipeline { layout, pipeline }
}

const INPUTS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const INPUTS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

fn missing(slot: Slot) -> Error {
    Error::MissingInput { node: LABEL, slot }
}

impl EffectNode for FogNode {
    fn label(&self) -> &'static str {
        LABEL
    }

    fn inputs(&self) -> &'static [Slot] {
        if self.reads_volume() {
            INPUTS_VOLUME
        } else {
            INPUTS
        }
    }

    fn outputs(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        let format = targets.color_format();
        if !storage_format_ok(format) {
            // typed error before any GPU work
            self.pipeline_key(format, 1)?;
        }
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let key = self.pipeline_key(format, depth.texture().sample_count())?;
        let device = cx.device;
        let with_volume = self.reads_volume();
        let composer = &mut *cx.composer;
        self.pipelines.get_or_try_insert(key.clone(), |k| {
            let module = composer.create_module(device, SHADER_PATH, SHADER, &k.defs)?;
            Ok(create_pipeline(device, &module, k, with_volume))
        })?;

        // uniforms
        let view_u = relative_view_uniform(cx.view);
        let view_buffer = self.view_buffer.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato fog view"),
                size: std::mem::size_of::<ViewUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        cx.queue
            .write_buffer(view_buffer, 0, bytemuck::bytes_of(&view_u));
        let p = &self.params;
        let fog_u = FogUniform {
            mist_color: p.mist_color.to_array(),
            density: p.density,
            noise_origin: noise_origin(cx.view, p),
            noise_scale: p.noise_scale,
            size: [targets.width(), targets.height()],
            light_count: self.lights.len() as u32,
            steps: p.steps,
            max_distance: p.max_distance,
            contrast: p.contrast,
            jitter: u32::from(p.jitter),
            frame: (cx.view.frame % (1 << 24)) as u32,
        };
        let fog_buffer = self.fog_buffer.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato fog params"),
                size: std::mem::size_of::<FogUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        cx.queue
            .write_buffer(fog_buffer, 0, bytemuck::bytes_of(&fog_u));

        // lights, relative to the camera in f64
        let cam = cx.view.camera_position;
        self.light_staging.clear();
        self.light_staging
            .extend(self.lights.iter().map(|l| LightGpu {
                position: (l.position.as_dvec3() - cam).as_vec3().to_array(),
                c: l.attenuation.c,
                color: l.color.to_array(),
                q: l.attenuation.q,
            }));
        let needed = self.lights.len().max(1).next_power_of_two() as u64
            * std::mem::size_of::<LightGpu>() as u64;
        if self.light_buffer.as_ref().is_none_or(|b| b.size() < needed) {
            self.light_buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato fog lights"),
                size: needed,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
            self.generation += 1;
        }
        let light_buffer = self
            .light_buffer
            .as_ref()
            .ok_or_else(|| missing(Slot::HdrColor))?;
        if !self.light_staging.is_empty() {
            cx.queue
                .write_buffer(light_buffer, 0, bytemuck::cast_slice(&self.light_staging));
        }

        // scratch copy of the color
        let size = wgpu::Extent3d {
            width: targets.width(),
            height: targets.height(),
            depth_or_array_layers: 1,
        };
        let scratch_ok = self
            .scratch
            .as_ref()
            .is_some_and(|s| s.texture.size() == size && s.texture.format() == format);
        if !scratch_ok {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("sfumato fog scratch"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            let bpp = crate::readback::texel_bytes(format).unwrap_or(16);
            let bytes = u64::from(size.width) * u64::from(size.height) * u64::from(bpp);
            self.scratch = Some(Scratch {
                texture,
                view,
                bytes,
            });
            self.generation += 1;
        }
        if let Some(scratch) = &self.scratch {
            self.copy
                .prepare(device, cx.composer, targets.color(), &scratch.view, format)?;
        }

        let generation = self.generation;
        let hit = self.bind.iter().position(|b| {
            b.color == *targets.color()
                && b.depth == *depth
                && b.key == key
                && b.generation == generation
        });
        if let Some(i) = hit {
            // most recent last, so the other entry is the one evicted next
            let b = self.bind.remove(i);
            self.bind.push(b);
        } else {
            let pipe = self
                .pipelines
                .get(&key)
                .ok_or_else(|| missing(Slot::HdrColor))?;
            let scratch = self
                .scratch
                .as_ref()
                .ok_or_else(|| missing(Slot::HdrColor))?;
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: view_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: fog_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: light_buffer.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(&scratch.view),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(depth),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(targets.color()),
                },
            ];
            if with_volume {
                let vol = self
                    .volume
                    .as_ref()
                    .ok_or_else(|| missing(Slot::NoiseVolume))?;
                entries.push(wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::TextureView(vol.view()),
                });
                entries.push(wgpu::BindGroupEntry {
                    binding: 7,
                    resource: wgpu::BindingResource::Sampler(vol.sampler()),
                });
            }
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sfumato fog"),
                layout: &pipe.layout,
                entries: &entries,
            });
            self.bind.retain(|b| b.generation == generation);
            if self.bind.len() >= 2 {
                self.bind.remove(0);
            }
            self.bind.push(BindCache {
                color: targets.color().clone(),
                depth: depth.clone(),
                key: key.clone(),
                generation,
                group,
            });
        }
        self.key = Some(key);
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let key = self.key.as_ref().ok_or_else(|| missing(Slot::HdrColor))?;
        let pipe = self
            .pipelines
            .get(key)
            .ok_or_else(|| missing(Slot::HdrColor))?;
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let bind = match self.bind.last() {
            Some(b)
                if b.color == *targets.color()
                    && b.depth == *depth
                    && b.key == *key
                    && b.generation == self.generation =>
            {
                &b.group
            }
            _ => return Err(missing(Slot::HdrColor)),
        };
        let scratch = self
            .scratch
            .as_ref()
            .ok_or_else(|| missing(Slot::HdrColor))?;
        let color_texture = targets.color().texture();
        if color_texture.size() != scratch.texture.size()
            || color_texture.format() != scratch.texture.format()
        {
            return Err(missing(Slot::HdrColor));
        }
        self.copy
            .encode(encoder, targets, "copy", targets.width(), targets.height());
        let [x, y, z] = workgroups_2d(targets.width(), targets.height());
        compute_pass(encoder, targets, self.params.tier.name(), |pass| {
            pass.set_pipeline(&pipe.pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let buf = |b: &Option<wgpu::Buffer>| b.as_ref().map_or(0, |b| b.size());
        NodeStats {
            pipelines: self.pipelines.len() + self.copy.pipelines(),
            gpu_bytes: buf(&self.view_buffer)
                + buf(&self.fog_buffer)
                + buf(&self.light_buffer)
                + self.scratch.as_ref().map_or(0, |s| s.bytes),
            passes_per_frame: 2,
            noise_volume: self.volume.is_some() && self.reads_volume(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naga_struct_size(name: &str) -> usize {
        let mut defs = ShaderDefs::new();
        defs.insert("TIER_INTEGRATED", ShaderDef::Bool(true));
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let m = c.compose(SHADER_PATH, SHADER, &defs).unwrap();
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
    fn uniform_layouts_match_wgsl() {
        assert_eq!(
            naga_struct_size("FogParams"),
            std::mem::size_of::<FogUniform>()
        );
        assert_eq!(
            naga_struct_size("FogLight"),
            std::mem::size_of::<LightGpu>()
        );
    }

    #[test]
    fn every_tier_composes() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        for defs in [
            &["TIER_CLASSIC"][..],
            &["TIER_INTEGRATED", "OUT_RGBA32F"],
            &["TIER_MARCHED"],
            &["TIER_MARCHED", "NOISE_VOLUME"],
        ] {
            let d: ShaderDefs = defs.iter().map(|k| (*k, ShaderDef::Bool(true))).collect();
            c.compose(SHADER_PATH, SHADER, &d).unwrap();
        }
    }
}
