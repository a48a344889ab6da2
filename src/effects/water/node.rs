//! The water node: realises a plan (`plan.rs`) — pipelines by typed key, uploads, the Ocean
//! tier's FFT resources, the fallback environment, bind groups — and records it.

use std::collections::HashMap;
use std::sync::Arc;

use super::bindings::{
    create_pipeline, fft_groups, surface_group, BindCache, BindKey, FftGroups, OceanResources,
    SurfaceResources, WaterPipeline,
};
use super::gpu::{WaterUniform, FFT_STAGE_STRIDE};
use super::plan::{self, Kernel, TargetInfo, WaterPipelineKey, WaterPlan};
use super::settings::{validate_planes, Water, WaterPlane, WaterTier};
use crate::error::{Error, Result};
use crate::node::{compute_pass, EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::noise::NoiseVolume;

const LABEL: &str = "water";

fn missing(slot: Slot) -> Error {
    Error::MissingInput { node: LABEL, slot }
}

/// The settings the Ocean tier's initial spectrum depends on.
fn spectrum_key(w: &Water) -> Water {
    Water {
        spectrum: w.spectrum,
        wind_speed: w.wind_speed,
        wind_direction: w.wind_direction,
        fetch: w.fetch,
        amplitude: w.amplitude,
        cascades: w.cascades,
        fft_size: w.fft_size,
        patch_sizes: w.patch_sizes,
        loop_period: w.loop_period,
        seed: w.seed,
        ..Water::CALM_SEA
    }
}

/// The water node (see the module docs of [`crate::effects::water`] for the formulas).
///
/// Reads [`Slot::HdrColor`], [`Slot::Depth`] and [`Slot::EnvironmentCubemap`] (+
/// [`Slot::NoiseVolume`] for Classic with the volume), writes [`Slot::HdrColor`]: only the
/// pixels where a water plane is the nearest surface. Without an environment in the frame
/// ([`FrameTargets::environment`] `None`) it reflects [`Water::sky_color`] and binds a 1×1×6
/// cube of its own (created once, 48 bytes) so that the pipeline layout stays the same.
///
/// Per frame it records nothing when no plane's box is in the view frustum (or there are no
/// planes); otherwise, over the screen rectangle the planes can cover:
/// - Classic: one compute pass `water/classic` (write-only color: no copy ever);
/// - Ocean: a compute pass `water/fft` (spectrum, `2 log2 n` FFT stages over every cascade,
///   assemble with foam), the copy of the color into a node-owned scratch texture where the
///   color cannot be bound `read_write`, then `water/ocean`.
pub struct WaterNode {
    params: Water,
    planes: Vec<WaterPlane>,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: HashMap<WaterPipelineKey, WaterPipeline>,
    params_buffer: Option<wgpu::Buffer>,
    dummy_env: Option<(wgpu::Texture, wgpu::TextureView)>,
    env_sampler: Option<wgpu::Sampler>,
    ocean: Option<OceanResources>,
    fft: Option<FftGroups>,
    spectrum: Option<(Water, f64)>,
    init_staging: Vec<[f32; 4]>,
    scratch: Option<(wgpu::Texture, wgpu::TextureView)>,
    copy: crate::fullscreen::CopyPass,
    generation: u64,
    bind: BindCache,
    plan: Option<WaterPlan>,
}

impl WaterNode {
    /// Creates the node with `planes` (at most [`super::MAX_PLANES`]). Nothing is allocated on
    /// the GPU until the first `prepare`. Classic with [`crate::noise::NoiseSource::Volume`]
    /// needs `volume`; otherwise it is ignored.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid settings or planes, [`Error::MissingInput`] when
    /// the volume is needed but not given.
    pub fn new(
        params: Water,
        planes: &[WaterPlane],
        volume: Option<Arc<NoiseVolume>>,
    ) -> Result<Self> {
        params.validate()?;
        validate_planes(planes)?;
        let volume = match params.volume_request() {
            None => None,
            Some(_) => Some(volume.ok_or(missing(Slot::NoiseVolume))?),
        };
        Ok(Self {
            params,
            planes: planes.to_vec(),
            volume,
            pipelines: HashMap::new(),
            params_buffer: None,
            dummy_env: None,
            env_sampler: None,
            ocean: None,
            fft: None,
            spectrum: None,
            init_staging: Vec::new(),
            scratch: None,
            copy: crate::fullscreen::CopyPass::new(),
            generation: 0,
            bind: BindCache::default(),
            plan: None,
        })
    }

    /// Current settings.
    pub fn params(&self) -> &Water {
        &self.params
    }

    /// Current planes.
    pub fn planes(&self) -> &[WaterPlane] {
        &self.planes
    }

    /// Replaces the settings (any change but one that needs a volume the node lacks).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`], or [`Error::MissingInput`] for a volume this node has not got.
    pub fn set_params(&mut self, params: Water) -> Result<()> {
        params.validate()?;
        if params.volume_request().is_some() && self.volume.is_none() {
            return Err(missing(Slot::NoiseVolume));
        }
        self.params = params;
        Ok(())
    }

    /// Replaces the planes.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for more than [`super::MAX_PLANES`] or an invalid plane.
    pub fn set_planes(&mut self, planes: &[WaterPlane]) -> Result<()> {
        validate_planes(planes)?;
        self.planes.clear();
        self.planes.extend_from_slice(planes);
        Ok(())
    }

    /// The half height of the Ocean tier's wave slab (a strict bound on |h|, m) for the current
    /// spectrum, once prepared; 0 for Classic.
    pub fn slab(&self) -> f64 {
        self.spectrum.as_ref().map_or(0.0, |s| s.1)
    }

    /// Diagnostics (tests, probes): the Ocean tier's inverse-FFT output of the last frame, two
    /// `COPY_SRC` storage buffers of `vec4<f32>` per element (cascade-major, then row-major
    /// `n × n`): `a = (h, D_x, D_z, ∂D_x/∂z)` and `b = (∂h/∂x, ∂h/∂z, ∂D_x/∂x, ∂D_z/∂z)`
    /// (before the choppiness λ is applied). `None` before the first Ocean frame.
    pub fn ocean_fields(&self) -> Option<[&wgpu::Buffer; 2]> {
        self.ocean.as_ref().map(|o| [&o.fields[0], &o.fields[1]])
    }

    /// Diagnostics: the Ocean tier's cascade textures (displacement + foam, derivatives;
    /// [`super::CASCADE_FORMAT`] 2D arrays, one layer per cascade). `None` before the first
    /// Ocean frame.
    pub fn cascade_textures(&self) -> Option<[&wgpu::Texture; 2]> {
        self.ocean.as_ref().map(|o| [&o.disp, &o.deriv])
    }

    /// How many times `prepare` has built the surface bind group (diagnostics).
    pub fn bind_group_builds(&self) -> u64 {
        self.bind.builds()
    }

    fn ensure_pipeline(
        &mut self,
        cx: &mut PrepareContext<'_>,
        key: WaterPipelineKey,
    ) -> Result<()> {
        if self.pipelines.contains_key(&key) {
            return Ok(());
        }
        let device = cx.device;
        let pipe = cx.composer.cached(device, key, |c| {
            let (path, source) = key.kernel.shader();
            let module = c.create_module(device, path, source, &key.defs())?;
            Ok(create_pipeline(device, &module, &key))
        })?;
        self.pipelines.insert(key, pipe);
        Ok(())
    }

    /// Recomputes the Ocean's initial spectrum when its settings changed (CPU, f64).
    fn refresh_spectrum(&mut self) {
        let key = spectrum_key(&self.params);
        if self.spectrum.as_ref().is_some_and(|s| s.0 == key) {
            return;
        }
        let (init, slab) = plan::ocean_init(&self.params);
        self.init_staging = init;
        self.spectrum = Some((key, slab));
    }

    /// Ocean resources, FFT pipelines and groups; uploads the spectrum when it changed.
    fn prepare_ocean(&mut self, cx: &mut PrepareContext<'_>, p: &plan::OceanPlan) -> Result<()> {
        let keys =
            [Kernel::Spectrum, Kernel::FftStage, Kernel::Assemble].map(WaterPipelineKey::fft);
        for k in keys {
            self.ensure_pipeline(cx, k)?;
        }
        let device = cx.device;
        if !self
            .ocean
            .as_ref()
            .is_some_and(|o| o.n == p.n && o.cascades == p.cascades)
        {
            let o = OceanResources::new(device, p.n, p.cascades);
            o.write_stages(cx.queue);
            let get = |k: &WaterPipelineKey| self.pipelines.get(k).ok_or(missing(Slot::HdrColor));
            self.fft = Some(fft_groups(
                device,
                [get(&keys[0])?, get(&keys[1])?, get(&keys[2])?],
                &o,
            ));
            self.ocean = Some(o);
            self.generation += 1;
            // a new init buffer: upload the spectrum again
            self.init_staging.clear();
            self.spectrum = None;
        }
        self.refresh_spectrum();
        let o = self.ocean.as_ref().ok_or(missing(Slot::HdrColor))?;
        if !self.init_staging.is_empty() {
            cx.queue
                .write_buffer(&o.init, 0, bytemuck::cast_slice(&self.init_staging));
            self.init_staging.clear();
        }
        let u = plan::ocean_uniform(&self.params, cx.view);
        cx.queue.write_buffer(&o.uniform, 0, bytemuck::bytes_of(&u));
        Ok(())
    }
}

const INPUTS: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::EnvironmentCubemap];
const INPUTS_VOLUME: &[Slot] = &[
    Slot::HdrColor,
    Slot::Depth,
    Slot::EnvironmentCubemap,
    Slot::NoiseVolume,
];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

/// The slots water reads with `params`.
pub(super) fn reads(params: &Water) -> &'static [Slot] {
    if params.volume_request().is_some() {
        INPUTS_VOLUME
    } else {
        INPUTS
    }
}

impl EffectNode for WaterNode {
    fn label(&self) -> &'static str {
        LABEL
    }

    fn inputs(&self) -> &'static [Slot] {
        reads(&self.params)
    }

    fn outputs(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        self.plan = None;
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let (width, height) = (targets.width(), targets.height());
        let target = TargetInfo {
            format: targets.color_format(),
            depth_samples: depth.texture().sample_count(),
            in_place: targets.color_read_write(),
            width,
            height,
        };
        // typed format error before any GPU work
        plan::plan(&self.params, target, None)?;
        let slab = if self.params.tier == WaterTier::Ocean {
            self.refresh_spectrum();
            self.slab()
        } else {
            0.0
        };
        let rect = plan::screen_rect(cx.view, &self.planes, slab, width, height);
        let p = plan::plan(&self.params, target, rect)?;
        let Some(rect) = p.rect else {
            // no water in view: nothing is recorded
            self.plan = Some(p);
            return Ok(());
        };
        self.ensure_pipeline(cx, p.surface)?;
        if let Some(o) = p.ocean {
            self.prepare_ocean(cx, &o)?;
        }
        let device = cx.device;
        let has_env = targets.environment().is_some();
        let u = plan::uniform(
            &self.params,
            cx.view,
            width,
            height,
            &self.planes,
            slab,
            has_env,
            rect,
        );
        let params_buffer = self.params_buffer.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato water params"),
                size: std::mem::size_of::<WaterUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        cx.queue
            .write_buffer(params_buffer, 0, bytemuck::bytes_of(&u));
        let env_sampler = self.env_sampler.get_or_insert_with(|| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("sfumato water environment"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            })
        });
        if !has_env && self.dummy_env.is_none() {
            self.dummy_env = Some(dummy_cube(device));
        }
        // scratch copy of the color (Ocean without read_write)
        let format = targets.color_format();
        if p.scratch {
            let size = wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            };
            if !self
                .scratch
                .as_ref()
                .is_some_and(|(t, _)| t.size() == size && t.format() == format)
            {
                let usage =
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
                self.scratch = Some(crate::node::texture_2d(
                    device,
                    "sfumato water scratch",
                    [width, height],
                    format,
                    usage,
                ));
                self.generation += 1;
            }
            if let Some((_, view)) = &self.scratch {
                self.copy
                    .prepare(device, cx.composer, targets.color(), view, format)?;
            }
        } else if self.scratch.take().is_some() {
            self.copy = crate::fullscreen::CopyPass::new();
            self.generation += 1;
        }
        let env = match targets.environment() {
            Some(v) => v,
            None => {
                &self
                    .dummy_env
                    .as_ref()
                    .ok_or(missing(Slot::EnvironmentCubemap))?
                    .1
            }
        };
        let key = BindKey {
            color: targets.color().clone(),
            depth: depth.clone(),
            env: targets.environment().cloned(),
            key: p.surface,
            generation: self.generation,
        };
        let pipe = self
            .pipelines
            .get(&p.surface)
            .ok_or(missing(Slot::HdrColor))?;
        let res = SurfaceResources {
            params: params_buffer,
            depth,
            color: targets.color(),
            scratch: self.scratch.as_ref().map(|s| &s.1),
            env,
            env_sampler,
            volume: self.volume.as_deref(),
            ocean: self.ocean.as_ref(),
        };
        self.bind
            .get_or_try_insert(key, |k| surface_group(device, pipe, &k.key, &res))?;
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
        if p.rect.is_none() {
            return Ok(());
        }
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let t = &p.target;
        if t.in_place != targets.color_read_write()
            || (t.width, t.height) != (targets.width(), targets.height())
            || targets.color_format() != t.format
        {
            return Err(Error::TargetsChanged {
                node: LABEL,
                what: "size, format or read_write",
            });
        }
        let group = self
            .bind
            .get(&BindKey {
                color: targets.color().clone(),
                depth: depth.clone(),
                env: targets.environment().cloned(),
                key: p.surface,
                generation: self.generation,
            })
            .ok_or(Error::TargetsChanged {
                node: LABEL,
                what: "color, depth or environment view",
            })?;
        let get = |k: &WaterPipelineKey| self.pipelines.get(k).ok_or(missing(Slot::HdrColor));
        if let Some(o) = p.ocean {
            let fft = self.fft.as_ref().ok_or(missing(Slot::HdrColor))?;
            let spectrum = get(&WaterPipelineKey::fft(Kernel::Spectrum))?;
            let stage = get(&WaterPipelineKey::fft(Kernel::FftStage))?;
            let assemble = get(&WaterPipelineKey::fft(Kernel::Assemble))?;
            compute_pass(encoder, targets, "fft", |pass| {
                let [x, y, z] = o.field_dispatch;
                pass.set_pipeline(&spectrum.pipeline);
                pass.set_bind_group(0, &fft.spectrum, &[]);
                pass.dispatch_workgroups(x, y, z);
                pass.set_pipeline(&stage.pipeline);
                let [sx, sy, sz] = o.stage_dispatch;
                for s in 0..o.stages {
                    let offset = (u64::from(s) * FFT_STAGE_STRIDE) as u32;
                    pass.set_bind_group(0, &fft.stage[(s % 2) as usize], &[offset]);
                    pass.dispatch_workgroups(sx, sy, sz);
                }
                pass.set_pipeline(&assemble.pipeline);
                pass.set_bind_group(0, &fft.assemble, &[]);
                pass.dispatch_workgroups(x, y, z);
            });
        }
        if p.scratch {
            self.copy
                .encode(encoder, targets, "copy", targets.width(), targets.height());
        }
        let surface = get(&p.surface)?;
        let [x, y, z] = p.surface_dispatch;
        compute_pass(encoder, targets, self.params.tier.name(), |pass| {
            pass.set_pipeline(&surface.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let buf = |b: &Option<wgpu::Buffer>| b.as_ref().map_or(0, |b| b.size());
        let scratch = self.scratch.as_ref().map_or(0, |(t, _)| {
            let bpp = t.format().block_copy_size(None).unwrap_or(16);
            u64::from(t.width()) * u64::from(t.height()) * u64::from(bpp)
        });
        let passes = self.plan.as_ref().map_or(0, |p| {
            if p.rect.is_none() {
                0
            } else {
                1 + u32::from(p.ocean.is_some()) + u32::from(p.scratch)
            }
        });
        NodeStats {
            pipelines: self.pipelines.len() + self.copy.pipelines(),
            gpu_bytes: buf(&self.params_buffer)
                + self.dummy_env.as_ref().map_or(0, |_| 48)
                + self.ocean.as_ref().map_or(0, |o| o.bytes)
                + scratch,
            passes_per_frame: passes,
            noise_volume: self.volume.is_some() && self.params.volume_request().is_some(),
        }
    }
}

/// The fallback environment: a 1×1×6 Rgba16Float cube (never read: the shader selects
/// [`Water::sky_color`] when the frame has no environment).
fn dummy_cube(device: &wgpu::Device) -> (wgpu::Texture, wgpu::TextureView) {
    let t = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("sfumato water fallback environment"),
        size: wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 6,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let v = t.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    (t, v)
}
