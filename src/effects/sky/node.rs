//! The sky node: realises a plan (`plan.rs`): pipelines by typed key from the shared cache,
//! the uniform, the LUTs (Atmospheric), the environment cubemap (only when consumed or asked
//! for), bind groups; and records the LUT pass (only when the sun, atmosphere or camera
//! altitude changed), the cubemap pass (when due) and the screen pass.

use std::collections::HashMap;
use std::sync::Arc;

use super::bindings::{create_group, Cube, HostViews, Lut, Luts, Resources};
use super::gpu::SkyUniform;
use super::plan::{self, SkyPipelineKey, SkyPlan, TargetInfo};
use super::settings::Sky;
use crate::error::{Error, Result};
use crate::node::{compute_pass, EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::noise::NoiseVolume;

pub(super) const LABEL: &str = "sky";

pub(super) fn missing(slot: Slot) -> Error {
    Error::MissingInput { node: LABEL, slot }
}

/// Counters of the work a node has done (diagnostics and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SkyCounters {
    /// Transmittance + multiple-scattering LUT computations (the atmosphere changed).
    pub atmosphere_luts: u64,
    /// Sky-view LUT computations (atmosphere, sun elevation or camera altitude changed).
    pub sky_view_luts: u64,
    /// Cubemap renders.
    pub cubemap_updates: u64,
}

/// What `encode` records this frame (decided in `prepare`).
#[derive(Clone, Copy, Debug, Default)]
struct Pending {
    atmosphere: bool,
    sky_view: bool,
    cube: bool,
}

/// The host-independent bind groups (LUT passes and the cubemap pass).
struct OwnGroups {
    generation: u64,
    luts: Vec<wgpu::BindGroup>,
    cube: Option<wgpu::BindGroup>,
}

#[derive(Clone, PartialEq)]
struct ScreenKey {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    environment: Option<wgpu::TextureView>,
    key: SkyPipelineKey,
    generation: u64,
}

/// The procedural sky node (see [`crate::effects::sky`] for the models).
///
/// Reads [`Slot::HdrColor`] (its background pixels are replaced), [`Slot::Depth`] (which
/// pixels are background) and, when clouds read it, [`Slot::NoiseVolume`]; writes
/// [`Slot::HdrColor`] and, when consumed, [`Slot::EnvironmentCubemap`] (a 6-layer
/// `Rgba16Float` cube of [`super::CubemapSettings::face_size`]², [`EffectNode::output`]).
/// The host colour must be `Rgba16Float` or `Rgba32Float` with `STORAGE_BINDING`; it is bound
/// write-only and only background pixels are stored.
pub struct SkyNode {
    params: Sky,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: HashMap<SkyPipelineKey, wgpu::ComputePipeline>,
    uniform: Option<wgpu::Buffer>,
    sampler: Option<wgpu::Sampler>,
    luts: Option<Luts>,
    cube: Option<Cube>,
    consumed: bool,
    generation: u64,
    own: Option<OwnGroups>,
    screen: crate::bind_cache::BindCache<ScreenKey, wgpu::BindGroup>,
    atmosphere_key: Option<[u32; 24]>,
    sky_view_key: Option<[u32; 6]>,
    cube_key: Option<Sky>,
    frames_since_cube: u32,
    counters: SkyCounters,
    pending: Pending,
    plan: Option<SkyPlan>,
}

impl SkyNode {
    /// Creates the node. Nothing is allocated on the GPU until the first `prepare`. Clouds
    /// with [`crate::noise::NoiseSource::Volume`] need `volume`; otherwise it is ignored.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid settings, [`Error::MissingInput`] when the volume
    /// is needed but not given.
    pub fn new(params: Sky, volume: Option<Arc<NoiseVolume>>) -> Result<Self> {
        params.validate()?;
        let volume = match params.volume_request() {
            None => None,
            Some(_) => Some(volume.ok_or(missing(Slot::NoiseVolume))?),
        };
        Ok(Self {
            params,
            volume,
            pipelines: HashMap::new(),
            uniform: None,
            sampler: None,
            luts: None,
            cube: None,
            consumed: false,
            generation: 0,
            own: None,
            screen: Default::default(),
            atmosphere_key: None,
            sky_view_key: None,
            cube_key: None,
            frames_since_cube: 0,
            counters: SkyCounters::default(),
            pending: Pending::default(),
            plan: None,
        })
    }

    /// Current settings.
    pub fn params(&self) -> &Sky {
        &self.params
    }

    /// Replaces the settings (LUTs and cubemap are recomputed on the next `prepare` when what
    /// they depend on changed).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`], or [`Error::MissingInput`] when the new settings read a
    /// volume this node has not got.
    pub fn set_params(&mut self, params: Sky) -> Result<()> {
        params.validate()?;
        if params.volume_request().is_some() && self.volume.is_none() {
            return Err(missing(Slot::NoiseVolume));
        }
        self.params = params;
        Ok(())
    }

    /// What the node has computed so far (LUT and cubemap updates).
    pub fn counters(&self) -> SkyCounters {
        self.counters
    }

    /// Whether the environment cubemap exists.
    pub fn has_cubemap(&self) -> bool {
        self.cube.is_some()
    }

    /// The cubemap texture (6 layers, `Rgba16Float`, with `COPY_SRC` for readback), if it exists.
    pub fn cubemap_texture(&self) -> Option<&wgpu::Texture> {
        self.cube.as_ref().map(|c| &c.texture)
    }

    fn wants_cube(&self) -> bool {
        self.consumed || self.params.cubemap.always
    }

    fn ensure_pipeline(&mut self, cx: &mut PrepareContext<'_>, key: SkyPipelineKey) -> Result<()> {
        if self.pipelines.contains_key(&key) {
            return Ok(());
        }
        let (path, source) = key.kernel.shader();
        let pipe = cx.composer.pipeline(
            cx.device,
            path,
            source,
            &key.defs(),
            key.kernel.entry_point(),
        )?;
        self.pipelines.insert(key, pipe);
        Ok(())
    }

    fn pipeline(&self, key: &SkyPipelineKey) -> Result<&wgpu::ComputePipeline> {
        self.pipelines
            .get(key)
            .ok_or(Error::NotPrepared { node: LABEL })
    }

    /// Allocates (or reallocates) the LUTs and the cubemap the plan needs; drops what it does
    /// not.
    fn ensure_resources(&mut self, device: &wgpu::Device, p: &SkyPlan) {
        let l = &self.params.luts;
        let ms = [l.multiscattering; 2];
        let fits = self.luts.as_ref().is_some_and(|x| {
            x.transmittance.size() == l.transmittance
                && x.multiscattering.size() == ms
                && x.sky_view.size() == l.sky_view
        });
        if p.luts.is_some() && !fits {
            self.luts = Some(Luts {
                transmittance: Lut::new(device, "sfumato sky transmittance", l.transmittance),
                multiscattering: Lut::new(device, "sfumato sky multiscattering", ms),
                sky_view: Lut::new(device, "sfumato sky view", l.sky_view),
            });
            self.atmosphere_key = None;
            self.sky_view_key = None;
            self.generation += 1;
        } else if p.luts.is_none() && self.luts.take().is_some() {
            self.atmosphere_key = None;
            self.sky_view_key = None;
            self.generation += 1;
        }
        let f = self.params.cubemap.face_size;
        if p.cube.is_some() {
            if self.cube.as_ref().is_none_or(|c| c.texture.width() != f) {
                self.cube = Some(Cube::new(device, f));
                self.cube_key = None;
                self.generation += 1;
            }
        } else if self.cube.take().is_some() {
            self.cube_key = None;
            self.generation += 1;
        }
    }

    fn build_own_groups(&mut self, device: &wgpu::Device, p: &SkyPlan) -> Result<()> {
        if self
            .own
            .as_ref()
            .is_some_and(|o| o.generation == self.generation)
        {
            return Ok(());
        }
        let mut luts = Vec::new();
        if let Some(l) = &p.luts {
            for (k, _) in l {
                luts.push(self.group(device, k, None)?);
            }
        }
        let cube = match &p.cube {
            Some(k) => Some(self.group(device, k, None)?),
            None => None,
        };
        self.own = Some(OwnGroups {
            generation: self.generation,
            luts,
            cube,
        });
        Ok(())
    }

    /// The bind group of `key` (screen kernels: with the host's views).
    fn group(
        &self,
        device: &wgpu::Device,
        key: &SkyPipelineKey,
        host: Option<HostViews<'_>>,
    ) -> Result<wgpu::BindGroup> {
        let res = Resources {
            uniform: self
                .uniform
                .as_ref()
                .ok_or(Error::NotPrepared { node: LABEL })?,
            sampler: self
                .sampler
                .as_ref()
                .ok_or(Error::NotPrepared { node: LABEL })?,
            luts: self.luts.as_ref(),
            cube: self.cube.as_ref(),
            volume: self.volume.as_deref(),
        };
        create_group(device, self.pipeline(key)?, key, &res, host)
    }
}

impl EffectNode for SkyNode {
    fn label(&self) -> &'static str {
        LABEL
    }

    fn inputs(&self) -> &'static [Slot] {
        super::reads(&self.params)
    }

    fn outputs(&self) -> &'static [Slot] {
        super::writes()
    }

    fn set_consumed(&mut self, slots: &[Slot]) {
        self.consumed = slots.contains(&Slot::EnvironmentCubemap);
    }

    fn output(&self, slot: Slot) -> Option<wgpu::TextureView> {
        (slot == Slot::EnvironmentCubemap)
            .then(|| self.cube.as_ref().map(|c| c.cube.clone()))
            .flatten()
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let target = TargetInfo {
            format: targets.color_format(),
            depth_samples: depth.texture().sample_count(),
            width: targets.width(),
            height: targets.height(),
        };
        self.plan = None;
        let p = plan::plan(&self.params, target, self.wants_cube())?;
        let env = if p.screen.host_cubemap {
            Some(
                targets
                    .environment()
                    .ok_or(missing(Slot::EnvironmentCubemap))?,
            )
        } else {
            None
        };
        let luts = p.luts.map(|l| l.map(|(k, _)| k));
        let keys = [Some(p.screen), p.cube]
            .into_iter()
            .chain(luts.into_iter().flatten().map(Some));
        for k in keys.flatten() {
            self.ensure_pipeline(cx, k)?;
        }
        let device = cx.device;
        self.ensure_resources(device, &p);
        if self.sampler.is_none() {
            self.sampler = Some(device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("sfumato sky lut"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            }));
        }
        let u: SkyUniform = plan::uniform(&self.params, cx.view, target.width, target.height);
        let buffer = self.uniform.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato sky params"),
                size: std::mem::size_of::<SkyUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        cx.queue.write_buffer(buffer, 0, bytemuck::bytes_of(&u));

        // what to recompute this frame
        let mut pending = Pending::default();
        if p.luts.is_some() {
            let ak = plan::atmosphere_key(&u);
            let sk = plan::sky_view_key(&u);
            pending.atmosphere = self.atmosphere_key != Some(ak);
            pending.sky_view = pending.atmosphere || self.sky_view_key != Some(sk);
            if pending.atmosphere {
                self.atmosphere_key = Some(ak);
            }
            self.sky_view_key = Some(sk);
        }
        if p.cube.is_some() {
            let interval = self.params.cubemap.update_interval;
            let changed = self.cube_key != Some(self.params) || pending.sky_view;
            self.frames_since_cube = self.frames_since_cube.saturating_add(1);
            let due = interval > 0 && self.frames_since_cube >= interval;
            pending.cube = changed || due;
            if pending.cube {
                self.cube_key = Some(self.params);
                self.frames_since_cube = 0;
            }
        }
        self.build_own_groups(device, &p)?;
        let skey = ScreenKey {
            color: targets.color().clone(),
            depth: depth.clone(),
            environment: env.cloned(),
            key: p.screen,
            generation: self.generation,
        };
        if !self.screen.touch(&skey) {
            let g = self.group(
                device,
                &skey.key,
                Some((&skey.color, &skey.depth, skey.environment.as_ref())),
            )?;
            self.screen.insert(skey, g);
        }
        self.pending = pending;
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
        let t = &p.target;
        if (t.width, t.height) != (targets.width(), targets.height())
            || t.format != targets.color_format()
        {
            return Err(Error::TargetsChanged {
                node: LABEL,
                what: "size or format",
            });
        }
        let skey = ScreenKey {
            color: targets.color().clone(),
            depth: depth.clone(),
            environment: p
                .screen
                .host_cubemap
                .then(|| targets.environment().cloned())
                .flatten(),
            key: p.screen,
            generation: self.generation,
        };
        let screen_group = self.screen.get(&skey).ok_or(Error::TargetsChanged {
            node: LABEL,
            what: "color, depth or environment view",
        })?;
        let own = self
            .own
            .as_ref()
            .ok_or(Error::NotPrepared { node: LABEL })?;
        let pending = self.pending;
        if let Some(luts) = &p.luts {
            if pending.atmosphere || pending.sky_view {
                let mut work = Vec::new();
                for (i, (k, d)) in luts.iter().enumerate() {
                    let run = if i < 2 {
                        pending.atmosphere
                    } else {
                        pending.sky_view
                    };
                    if run {
                        work.push((self.pipeline(k)?, &own.luts[i], *d));
                    }
                }
                compute_pass(encoder, targets, "luts", |pass| {
                    for (pipe, group, [x, y, z]) in &work {
                        pass.set_pipeline(pipe);
                        pass.set_bind_group(0, *group, &[]);
                        pass.dispatch_workgroups(*x, *y, *z);
                    }
                });
                if pending.atmosphere {
                    self.counters.atmosphere_luts += 1;
                }
                self.counters.sky_view_luts += 1;
            }
        }
        if let (Some(k), Some(g), true) = (&p.cube, &own.cube, pending.cube) {
            let pipe = self.pipeline(k)?;
            let [x, y, z] = p.cube_dispatch;
            compute_pass(encoder, targets, "cubemap", |pass| {
                pass.set_pipeline(pipe);
                pass.set_bind_group(0, g, &[]);
                pass.dispatch_workgroups(x, y, z);
            });
            self.counters.cubemap_updates += 1;
        }
        let pipe = self.pipeline(&p.screen)?;
        let [x, y, z] = p.screen_dispatch;
        compute_pass(encoder, targets, self.params.tier.name(), |pass| {
            pass.set_pipeline(pipe);
            pass.set_bind_group(0, screen_group, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        // the LUTs and the cubemap are up to date once recorded
        self.pending = Pending::default();
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let luts = self.luts.as_ref().map_or(0, |l| {
            l.transmittance.bytes() + l.multiscattering.bytes() + l.sky_view.bytes()
        });
        NodeStats {
            pipelines: self.pipelines.len(),
            gpu_bytes: self.uniform.as_ref().map_or(0, |b| b.size())
                + luts
                + self.cube.as_ref().map_or(0, Cube::bytes),
            passes_per_frame: 1
                + u32::from(self.pending.atmosphere || self.pending.sky_view)
                + u32::from(self.pending.cube),
            noise_volume: self.volume.is_some() && self.params.volume_request().is_some(),
        }
    }
}
