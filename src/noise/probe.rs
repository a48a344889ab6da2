//! A full-screen node that writes the noise function at every pixel: from the shared volume or
//! computed in the shader. It measures the thesis's texture-versus-computed-noise trade-off
//! (bench rows `effect=noise`) and shows the volume in the showcase.

use std::sync::Arc;

use bevy_ecs::component::Component;

use super::volume::{NoiseVolume, NoiseVolumeDesc};
use crate::bind_cache::BindCache;
use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::node::{
    compute_pass, EffectNode, FrameTargets, NodeStats, PipelineCache, PipelineKey, PrepareContext,
    Slot,
};
use crate::shader::{ShaderDef, ShaderDefs};

/// Where the probe's noise comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NoiseSource {
    /// Sample the shared volume (trilinear, explicit mip). Default.
    #[default]
    Volume,
    /// Evaluate the analytic noise in the shader ("ALU noise"); no volume is created or read.
    Alu,
}

/// How the probe lays the noise out on screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ProbeLayout {
    /// rgba = the four noise channels at every pixel. Default (used for measurement).
    #[default]
    Channels,
    /// Four grayscale panels, channel 0..3 left-to-right, top-to-bottom (for showing slices).
    Grid,
}

/// Parameters of a noise probe (a component: one node per entity).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct NoiseProbe {
    /// Noise source. Default [`NoiseSource::Volume`].
    pub source: NoiseSource,
    /// Volume this probe asks for (ignored for [`NoiseSource::Alu`]). Default 128³ RGBA8.
    pub volume: NoiseVolumeDesc,
    /// Tiles across the target in x and y, finite, in [1e-6, 1e6]. Default (1, 1).
    pub scale: [f32; 2],
    /// Tile offset in x and y, finite. Default (0, 0).
    pub offset: [f32; 2],
    /// z of the slice in tiles, finite. Default 0.
    pub slice: f32,
    /// Slice motion in tiles per second (the slice moves with `View::time`, wrapped in f64).
    /// Finite. Default 0.
    pub slice_speed: f32,
    /// Mip level sampled, in [0, 16]. Default 0.
    pub lod: f32,
    /// Layout. Default [`ProbeLayout::Channels`].
    pub layout: ProbeLayout,
}

impl NoiseProbe {
    /// Volume sampling, 128³ RGBA8, one tile across the screen.
    pub const DEFAULT: Self = Self {
        source: NoiseSource::Volume,
        volume: NoiseVolumeDesc {
            size: 128,
            format: super::volume::NoiseFormat::Rgba8Unorm,
        },
        scale: [1.0, 1.0],
        offset: [0.0, 0.0],
        slice: 0.0,
        slice_speed: 0.0,
        lod: 0.0,
        layout: ProbeLayout::Channels,
    };
    /// The same with ALU noise.
    pub const ALU: Self = Self {
        source: NoiseSource::Alu,
        ..Self::DEFAULT
    };

    /// The volume this probe needs, if any.
    pub fn volume_request(&self) -> Option<NoiseVolumeDesc> {
        (self.source == NoiseSource::Volume).then_some(self.volume)
    }

    /// Checks every parameter.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("scale.x", self.scale[0]), ("scale.y", self.scale[1])] {
            crate::error::check_range("noise_probe", name, v, 1e-6, 1e6, "finite, in [1e-6, 1e6]")?;
        }
        for (name, v) in [
            ("offset.x", self.offset[0]),
            ("offset.y", self.offset[1]),
            ("slice", self.slice),
            ("slice_speed", self.slice_speed),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid("noise_probe", name, v, "must be finite"));
            }
        }
        crate::error::check_range("noise_probe", "lod", self.lod, 0.0, 16.0, "in [0, 16]")?;
        if self.source == NoiseSource::Volume {
            self.volume.validate()?;
        }
        Ok(())
    }
}

impl Default for NoiseProbe {
    fn default() -> Self {
        Self::DEFAULT
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Zeroable, bytemuck::Pod)]
struct ProbeUniform {
    scale: [f32; 2],
    offset: [f32; 2],
    slice: f32,
    lod: f32,
    size: [u32; 2],
}

/// The probe node. Writes `targets.color` from a compute pass, so the color target must be
/// `Rgba16Float` or `Rgba32Float` with `STORAGE_BINDING`.
pub struct NoiseProbeNode {
    params: NoiseProbe,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: PipelineCache<wgpu::ComputePipeline>,
    uniform: Option<wgpu::Buffer>,
    bind: BindCache<(wgpu::TextureView, PipelineKey), wgpu::BindGroup>,
    key: Option<PipelineKey>,
}

impl NoiseProbeNode {
    /// Creates the node. Nothing is allocated on the GPU until the first `prepare`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid parameters, or when the source is
    /// [`NoiseSource::Volume`] and no volume is given.
    pub fn new(params: NoiseProbe, volume: Option<Arc<NoiseVolume>>) -> Result<Self> {
        params.validate()?;
        let volume = match params.source {
            NoiseSource::Alu => None,
            NoiseSource::Volume => Some(volume.ok_or(Error::MissingInput {
                node: "noise_probe",
                slot: Slot::NoiseVolume,
            })?),
        };
        Ok(Self {
            params,
            volume,
            pipelines: PipelineCache::default(),
            uniform: None,
            bind: BindCache::default(),
            key: None,
        })
    }

    /// Current parameters.
    pub fn params(&self) -> &NoiseProbe {
        &self.params
    }

    /// Replaces the parameters (source and volume must stay as created).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid values, a changed source or a changed volume
    /// description (the node samples the volume it was created with).
    pub fn set_params(&mut self, params: NoiseProbe) -> Result<()> {
        params.validate()?;
        if params.source != self.params.source {
            return Err(Error::invalid(
                "noise_probe",
                "source",
                format!("{:?}", params.source),
                "cannot change after creation: create a new node",
            ));
        }
        if params.volume_request() != self.params.volume_request() {
            return Err(Error::invalid(
                "noise_probe",
                "volume",
                format!("{:?}", params.volume_request()),
                "cannot change after creation: create a new node with the new volume",
            ));
        }
        self.params = params;
        Ok(())
    }
}

const INPUTS_VOLUME: &[Slot] = &[Slot::NoiseVolume];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

impl EffectNode for NoiseProbeNode {
    fn label(&self) -> &'static str {
        "noise_probe"
    }

    fn inputs(&self) -> &'static [Slot] {
        if self.volume.is_some() {
            INPUTS_VOLUME
        } else {
            &[]
        }
    }

    fn outputs(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        let format = targets.color_format();
        let mut defs = ShaderDefs::new();
        match format {
            wgpu::TextureFormat::Rgba32Float => {
                defs.insert("OUT_RGBA32F", ShaderDef::Bool(true));
            }
            wgpu::TextureFormat::Rgba16Float => {}
            _ => return Err(Error::UnsupportedFormat {
                node: "noise_probe",
                format,
                reason:
                    "the probe writes from compute: Rgba16Float or Rgba32Float with STORAGE_BINDING",
            }),
        }
        if self.volume.is_some() {
            defs.insert("NOISE_VOLUME", ShaderDef::Bool(true));
        }
        if self.params.layout == ProbeLayout::Grid {
            defs.insert("LAYOUT_GRID", ShaderDef::Bool(true));
        }
        let key = PipelineKey {
            format,
            samples: 1,
            defs,
        };
        let device = cx.device;
        let composer = &mut *cx.composer;
        // compiled once per device (shared by every probe node through the composer)
        let pipeline = self.pipelines.get_or_try_insert(key.clone(), |k| {
            composer.pipeline(
                device,
                "wgsl/noise/probe.wgsl",
                include_str!("../../wgsl/noise/probe.wgsl"),
                &k.defs,
                "main",
            )
        })?;
        let uniform = self.uniform.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato noise probe params"),
                size: std::mem::size_of::<ProbeUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let p = &self.params;
        let slice = p.slice + cx.view.phase(f64::from(p.slice_speed));
        let u = ProbeUniform {
            scale: p.scale,
            offset: p.offset,
            slice,
            lod: p.lod,
            size: [targets.width(), targets.height()],
        };
        cx.queue.write_buffer(uniform, 0, bytemuck::bytes_of(&u));
        let volume = &self.volume;
        self.bind
            .get_or_try_insert((targets.color().clone(), key.clone()), |(color, _)| {
                let mut entries = vec![
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(color),
                    },
                ];
                if let Some(vol) = volume {
                    entries.push(wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(vol.view()),
                    });
                    entries.push(wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::Sampler(vol.sampler()),
                    });
                }
                Ok::<_, Error>(device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("sfumato noise probe"),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &entries,
                }))
            })?;
        self.key = Some(key);
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let key = self.key.as_ref().ok_or(Error::NotPrepared {
            node: "noise_probe",
        })?;
        let changed = Error::TargetsChanged {
            node: "noise_probe",
            what: "color view or format",
        };
        let pipeline = self.pipelines.get(key).ok_or(Error::NotPrepared {
            node: "noise_probe",
        })?;
        let bg = self
            .bind
            .get(&(targets.color().clone(), key.clone()))
            .ok_or(changed)?;
        let [x, y, z] = workgroups_2d(targets.width(), targets.height());
        compute_pass(encoder, targets, "noise_probe", |pass| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        NodeStats {
            pipelines: self.pipelines.len(),
            gpu_bytes: self.uniform.as_ref().map_or(0, |b| b.size()),
            passes_per_frame: 1,
            noise_volume: self.volume.is_some(),
        }
    }
}

/// The noise probe as an effect: a debug view, one node per [`NoiseProbe`] entity, that
/// overwrites the color with the noise function.
impl crate::effects::Effect for NoiseProbe {
    const NAME: &'static str = "noise_probe";
    const SPAN: &'static str = "sfumato_noise_probe";
    const STAGE: crate::effects::Stage = crate::effects::Stage::Debug;
    type Inputs = ();
    type Node = NoiseProbeNode;

    fn reads(&self) -> &'static [Slot] {
        match self.source {
            NoiseSource::Volume => INPUTS_VOLUME,
            NoiseSource::Alu => &[],
        }
    }

    fn writes(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn validate(&self, _: &()) -> Result<()> {
        NoiseProbe::validate(self)
    }

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn create(&self, _: &(), noise: Option<Arc<NoiseVolume>>) -> Result<NoiseProbeNode> {
        NoiseProbeNode::new(*self, noise)
    }

    fn update(&self, _: &(), node: &mut NoiseProbeNode) -> Result<()> {
        node.set_params(*self)
    }
}
