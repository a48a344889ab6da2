//! The fog node: realises a plan (`plan.rs`) — pipelines by typed key, the uploads, the
//! node-owned textures, bind groups — and records it: one compute pass over the host color
//! (one dispatch, or at half resolution the march then the upsample), preceded by a copy of
//! the host color into a node-owned scratch texture only where the host color cannot be bound
//! `read_write` ([`FrameTargets::color_read_write`]).

use std::collections::HashMap;
use std::sync::Arc;

use super::bindings::{
    create_bind_group, create_pipeline, BindCache, BindGroups, BindKey, BindResources, FogPipeline,
    HalfTextures, Owned,
};
use super::plan::{self, FogPipelineKey, FogPlan, TargetInfo};
use super::settings::{validate_lights, Fog, FogLight};
use crate::error::{Error, Result};
use crate::node::{compute_pass, EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::noise::NoiseVolume;

use super::gpu::{FogUniform, LightGpu};
pub use super::gpu::{HALF_LENGTH_FORMAT, HALF_MARCH_FORMAT, MAX_LIGHT_SLOTS};

const LABEL: &str = "fog";

/// The volumetric fog node (see the module docs of [`crate::effects::fog`] for the formulas).
///
/// Reads [`Slot::HdrColor`] and [`Slot::Depth`] (+ [`Slot::NoiseVolume`] for Marched with the
/// volume), writes [`Slot::HdrColor`] in place. The color target must be `Rgba16Float` or
/// `Rgba32Float` with `STORAGE_BINDING` (and `TEXTURE_BINDING` on the copy path, which samples
/// it); depth is a `Depth32Float` view (single- or multisampled: sample 0 is read).
///
/// Per frame it records:
/// - where [`FrameTargets::color_read_write`] is true: no copy. The pass binds the host color
///   as a `read_write` storage texture, loads its own pixel and stores the result (one read +
///   one write of the color: the bandwidth floor);
/// - otherwise first a compute copy of the color into a node-owned scratch texture (a compute
///   pass cannot sample and storage-write one texture without `read_write`; the copy costs one
///   more read + write of the color, [`crate::fullscreen::CopyPass`]). The scratch texture is
///   (re)allocated only when the target size or format changes, dropped when the targets turn
///   `read_write`, and counted in [`NodeStats::gpu_bytes`];
/// - then one compute pass `fog/<tier>`: one dispatch, or for Marched with
///   [`super::MarchResolution::Half`] two: the march (one ray per 2×2 block into two
///   node-owned ⌈w/2⌉×⌈h/2⌉ textures, [`HALF_MARCH_FORMAT`] and [`HALF_LENGTH_FORMAT`], 12
///   bytes per block) and the upsample (the depth-aware upsample and `out = f·T + S`); wgpu
///   orders the march's writes before the upsample's reads.
///
/// Both color paths give the same pixels.
///
/// # Zero lights
/// With no light there is no mist: every tier writes the *sanitized input* — each channel,
/// alpha included, with NaN → 0 and clamped to `[0, 65504]`, and nothing else changed (the
/// pass still runs; a test asserts this for every tier and resolution).
///
/// # Alpha
/// The host's alpha is passed through, sanitized like the color channels (NaN → 0, clamped to
/// `[0, 65504]`); fog never reads it as coverage or opacity.
///
/// Pipelines: one per kernel × color format × depth sample count × in-place or copy, and a
/// variant per light count `1..=`[`MAX_LIGHT_SLOTS`] (the lights are read from the parameter
/// uniform with a constant loop bound; more lights share one variant that reads the storage
/// buffer), built on first use.
pub struct FogNode {
    params: Fog,
    lights: Vec<FogLight>,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: HashMap<FogPipelineKey, FogPipeline>,
    fog_buffer: Option<wgpu::Buffer>,
    light_buffer: Option<wgpu::Buffer>,
    light_staging: Vec<LightGpu>,
    scratch: Option<Owned>,
    half: Option<HalfTextures>,
    copy: crate::fullscreen::CopyPass,
    generation: u64,
    bind: BindCache,
    plan: Option<FogPlan>,
}

pub(super) fn missing(slot: Slot) -> Error {
    Error::MissingInput { node: LABEL, slot }
}

impl FogNode {
    /// Creates the node with `lights` (at most [`super::MAX_LIGHTS`]). Nothing is allocated on
    /// the GPU until the first `prepare`. Marched with [`crate::noise::NoiseSource::Volume`]
    /// needs `volume`; the other tiers ignore it (and never bind it).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid settings or lights, [`Error::MissingInput`] when
    /// the volume is needed but not given.
    pub fn new(params: Fog, lights: &[FogLight], volume: Option<Arc<NoiseVolume>>) -> Result<Self> {
        params.validate()?;
        validate_lights(lights)?;
        let volume = match params.volume_request() {
            None => None,
            Some(_) => Some(volume.ok_or(missing(Slot::NoiseVolume))?),
        };
        Ok(Self {
            params,
            lights: lights.to_vec(),
            volume,
            pipelines: HashMap::new(),
            fog_buffer: None,
            light_buffer: None,
            light_staging: Vec::new(),
            scratch: None,
            half: None,
            copy: crate::fullscreen::CopyPass::new(),
            generation: 0,
            bind: BindCache::default(),
            plan: None,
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
            return Err(missing(Slot::NoiseVolume));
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

    /// How many times `prepare` has built bind groups (diagnostics, starts at 0): it stays
    /// constant while a host alternates between two target view pairs (the node keeps the bind
    /// groups of the last two) and grows by one per new view pair, size or settings change.
    pub fn bind_group_builds(&self) -> u64 {
        self.bind.builds()
    }

    fn reads_volume(&self) -> bool {
        self.params.volume_request().is_some()
    }

    /// Creates the pipeline of `key` if this node has not got it yet.
    fn ensure_pipeline(&mut self, cx: &mut PrepareContext<'_>, key: FogPipelineKey) -> Result<()> {
        if self.pipelines.contains_key(&key) {
            return Ok(());
        }
        // compiled once per device: every fog node and view shares it through the composer
        let device = cx.device;
        let pipe = cx.composer.cached(device, key, |c| {
            let (path, source) = key.kernel.shader();
            let module = c.create_module(device, path, source, &key.defs())?;
            Ok(create_pipeline(device, &module, &key))
        })?;
        self.pipelines.insert(key, pipe);
        Ok(())
    }
}

const INPUTS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const INPUTS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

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
        // typed error for the format before any GPU work
        plan::ColorFormat::of(format)?;
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let (width, height) = (targets.width(), targets.height());
        let target = TargetInfo {
            format,
            depth_samples: depth.texture().sample_count(),
            in_place: targets.color_read_write(),
            width,
            height,
        };
        self.plan = None;
        let p = plan::plan(&self.params, self.lights.len(), target)?;
        let march_key = p.march.map(|(k, _, _)| k);
        for key in std::iter::once(p.main).chain(march_key) {
            self.ensure_pipeline(cx, key)?;
        }
        let device = cx.device;

        // uniforms: the lights relative to the camera in f64, the view as ray columns
        let cam = cx.view.camera_position;
        self.light_staging.clear();
        let staged = self.lights.iter().map(|l| plan::light_gpu(l, cam));
        self.light_staging.extend(staged);
        let fog_u = plan::uniform(&self.params, cx.view, width, height, &self.light_staging);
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
        // 1..=MAX_LIGHT_SLOTS lights: every variant reads the uniform's slots, and the buffer
        // (still bound: one layout for all light counts) is not read
        if self.light_staging.len() > MAX_LIGHT_SLOTS {
            cx.queue
                .write_buffer(light_buffer, 0, bytemuck::cast_slice(&self.light_staging));
        }

        // scratch copy of the color: only where it cannot be read and written in place
        let size = [width, height];
        if !p.scratch {
            if self.scratch.take().is_some() {
                // the copy pass's bind groups hold the scratch view: release them too
                self.copy = crate::fullscreen::CopyPass::new();
                self.generation += 1;
            }
        } else {
            if !self
                .scratch
                .as_ref()
                .is_some_and(|s| s.matches(size, format))
            {
                self.scratch = Some(Owned::new(device, "sfumato fog scratch", size, format));
                self.generation += 1;
            }
            if let Some(scratch) = &self.scratch {
                self.copy
                    .prepare(device, cx.composer, targets.color(), &scratch.view, format)?;
            }
        }

        // half-resolution march textures
        if let Some((_, _, hsize)) = p.march {
            if !self
                .half
                .as_ref()
                .is_some_and(|h| h.march.matches(hsize, HALF_MARCH_FORMAT))
            {
                self.half = Some(HalfTextures {
                    march: Owned::new(device, "sfumato fog half march", hsize, HALF_MARCH_FORMAT),
                    length: Owned::new(
                        device,
                        "sfumato fog half length",
                        hsize,
                        HALF_LENGTH_FORMAT,
                    ),
                });
                self.generation += 1;
            }
        } else if self.half.take().is_some() {
            self.generation += 1;
        }

        let key = BindKey {
            color: targets.color().clone(),
            depth: depth.clone(),
            main: p.main,
            march: march_key,
            generation: self.generation,
        };
        let (pipelines, scratch, volume, half) =
            (&self.pipelines, &self.scratch, &self.volume, &self.half);
        self.bind.get_or_try_insert(key, |key| {
            let res = BindResources {
                fog: fog_buffer,
                lights: light_buffer,
                scratch: scratch.as_ref().map(|s| &s.view),
                depth: &key.depth,
                color: &key.color,
                volume: volume.as_deref(),
                half: half.as_ref(),
            };
            let group_of = |k: &FogPipelineKey| {
                let pipe = pipelines.get(k).ok_or_else(|| missing(Slot::HdrColor))?;
                create_bind_group(device, pipe, k, &res)
            };
            Ok::<_, Error>(BindGroups {
                group: group_of(&key.main)?,
                march_group: key.march.as_ref().map(group_of).transpose()?,
            })
        })?;
        self.plan = Some(p);
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let p = self
            .plan
            .as_ref()
            .ok_or(Error::NotPrepared { node: LABEL })?;
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let march_key = p.march.map(|(k, _, _)| k);
        let bind = self
            .bind
            .get(&BindKey {
                color: targets.color().clone(),
                depth: depth.clone(),
                main: p.main,
                march: march_key,
                generation: self.generation,
            })
            .ok_or(Error::TargetsChanged {
                node: LABEL,
                what: "color or depth view",
            })?;
        let color_texture = targets.color().texture();
        let (width, height) = (targets.width(), targets.height());
        let t = &p.target;
        if t.in_place != targets.color_read_write()
            || (t.width, t.height) != (width, height)
            || color_texture.format() != t.format
        {
            return Err(Error::TargetsChanged {
                node: LABEL,
                what: "size, format or read_write",
            });
        }
        if p.scratch {
            let scratch = self
                .scratch
                .as_ref()
                .ok_or_else(|| missing(Slot::HdrColor))?;
            if color_texture.size() != scratch.texture.size() {
                return Err(Error::TargetsChanged {
                    node: LABEL,
                    what: "size",
                });
            }
            self.copy.encode(encoder, targets, "copy", width, height);
        }
        let get = |key: &FogPipelineKey| {
            self.pipelines
                .get(key)
                .ok_or_else(|| missing(Slot::HdrColor))
        };
        let main = get(&p.main)?;
        // half resolution: the march as the first dispatch of the same compute pass
        let march = match p.march {
            Some((key, dispatch, _)) => {
                let group = bind
                    .march_group
                    .as_ref()
                    .ok_or_else(|| missing(Slot::HdrColor))?;
                Some((get(&key)?, group, dispatch))
            }
            None => None,
        };
        let [x, y, z] = p.main_dispatch;
        compute_pass(encoder, targets, self.params.tier.name(), |pass| {
            if let Some((pipe, group, [mx, my, mz])) = march {
                pass.set_pipeline(&pipe.pipeline);
                pass.set_bind_group(0, group, &[]);
                pass.dispatch_workgroups(mx, my, mz);
            }
            pass.set_pipeline(&main.pipeline);
            pass.set_bind_group(0, &bind.group, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let buf = |b: &Option<wgpu::Buffer>| b.as_ref().map_or(0, |b| b.size());
        let in_place = self.plan.as_ref().is_some_and(|p| !p.scratch);
        NodeStats {
            pipelines: self.pipelines.len() + self.copy.pipelines(),
            gpu_bytes: buf(&self.fog_buffer)
                + buf(&self.light_buffer)
                + self.scratch.as_ref().map_or(0, |s| s.bytes)
                + self
                    .half
                    .as_ref()
                    .map_or(0, |h| h.march.bytes + h.length.bytes),
            passes_per_frame: u32::from(!in_place) + 1,
            noise_volume: self.volume.is_some() && self.reads_volume(),
        }
    }
}
