//! The glow node: realises the [plan](super::plan) (textures, pipelines, bind groups, passes).

use std::collections::HashMap;

use crate::error::{Error, Result};
use crate::node::{compute_pass, EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::shader::ShaderComposer;

use super::gpu::{BloomParams, SLOT};
use super::passes::{bind_passes, not_prepared, PlanKey, PlannedPass, ResKey, Resources};
use super::plan::{self, Kernel, PipelineSpec};
use super::settings::{
    mip_sizes_into, mip_sizes_max, Glow, GlowTier, MipFormat, MAX_MIPS, MAX_TAPS,
};
use crate::bind_cache::BindCache;

/// A separate glow source (e.g. emissive only), see [`GlowNode::with_glow_source`].
struct GlowSource {
    view: wgpu::TextureView,
    format: wgpu::TextureFormat,
    size: [u32; 2],
}

/// Classic's tap offsets and weights as the uniform holds them.
type TapTable = [[f32; 4]; MAX_TAPS as usize];

/// The glow node. Reads the host's HDR color (and optionally a separate glow source) and writes
/// the color with glow added, from compute passes: the color target must be `Rgba16Float` or
/// `Rgba32Float` with `STORAGE_BINDING | TEXTURE_BINDING`.
///
/// With [`FrameTargets::color_read_write`] (default false) Bloom composites in place and owns
/// no full-resolution texture; without it, it keeps a copy of the color (see the
/// [module docs](super)). Both give the same pixels. The plans (bind groups) of the last two
/// color views are kept, so a host alternating two textures rebuilds nothing when warm.
///
/// The glow source is part of the node: give it with [`GlowNode::with_glow_source`] before the
/// node is boxed as a `dyn EffectNode` (or keep the concrete node and call
/// [`GlowNode::set_glow_source`]). Nothing is allocated on the GPU until the first `prepare`
/// with `intensity > 0`.
pub struct GlowNode {
    params: Glow,
    source: Option<GlowSource>,
    pipelines: HashMap<PipelineSpec, wgpu::ComputePipeline>,
    sampler: Option<wgpu::Sampler>,
    res: Option<Resources>,
    /// Plans (passes and bind groups) of the last two color views (same resources).
    plans: BindCache<PlanKey, Vec<PlannedPass>>,
    plan_builds: u64,
    uniform_bytes: Vec<u8>,
    /// Classic's tap table and the (taps, radius bits) it was built for.
    classic_table: Option<(u32, u32, Box<TapTable>)>,
    /// This frame's [`ResKey`], rebuilt in place (its `levels` keep their capacity).
    res_scratch: ResKey,
}

impl GlowNode {
    /// Creates the node; the color is its own glow source.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid parameters (before any GPU work).
    pub fn new(params: Glow) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            source: None,
            pipelines: HashMap::new(),
            sampler: None,
            res: None,
            plans: BindCache::default(),
            plan_builds: 0,
            uniform_bytes: Vec::new(),
            classic_table: None,
            res_scratch: ResKey {
                size: [0, 0],
                color_format: wgpu::TextureFormat::Rgba16Float,
                tier: GlowTier::Bloom,
                levels: Vec::with_capacity(MAX_MIPS as usize),
                mip_format: MipFormat::Rgba16Float,
                copy: true,
                rg_staging: false,
                factor: 2,
            },
        })
    }

    /// Current parameters.
    pub fn params(&self) -> &Glow {
        &self.params
    }

    /// Replaces the parameters (any change is allowed; textures follow at the next `prepare`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid values; the old parameters stay.
    pub fn set_params(&mut self, params: Glow) -> Result<()> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// The node with `texture` as its glow source: the builder form of
    /// [`GlowNode::set_glow_source`], for hosts that box the node right away.
    ///
    /// # Errors
    /// As [`GlowNode::set_glow_source`].
    pub fn with_glow_source(mut self, texture: Option<&wgpu::Texture>) -> Result<Self> {
        self.set_glow_source(texture)?;
        Ok(self)
    }

    /// Uses `texture` (same size as the color target, `Rgba16Float` or `Rgba32Float`, with
    /// `TEXTURE_BINDING`) as the glow source instead of the color itself — the seed's "glow
    /// render" of only the glowing parts. `None` (default): the color is its own glow source.
    /// Takes effect at the next `prepare`; the texture's size is checked there. What its texels
    /// contribute (NaN, ±Inf, negative) is stated in the [module docs](super#nan-rule).
    ///
    /// # Errors
    /// [`Error::UnsupportedFormat`] for other formats (the old source stays).
    pub fn set_glow_source(&mut self, texture: Option<&wgpu::Texture>) -> Result<()> {
        self.source = match texture {
            None => None,
            Some(t) => {
                let format = t.format();
                if !matches!(
                    format,
                    wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
                ) {
                    return Err(Error::UnsupportedFormat {
                        node: "glow",
                        format,
                        reason: "the glow source must be Rgba16Float or Rgba32Float",
                    });
                }
                Some(GlowSource {
                    view: t.create_view(&Default::default()),
                    format,
                    size: [t.width(), t.height()],
                })
            }
        };
        Ok(())
    }

    /// The bloom levels this node uses at `width × height` (after clamping `mips`, with
    /// [`Glow::max_mip_dimension`]).
    pub fn levels(&self, width: u32, height: u32) -> Vec<[u32; 2]> {
        mip_sizes_max(
            width,
            height,
            self.params.mips,
            self.params.max_mip_dimension,
        )
    }

    /// How many times the node built a plan (bind groups for one color view) since it was
    /// created: warm frames build none. Starts at 0.
    pub fn plan_builds(&self) -> u64 {
        self.plan_builds
    }

    /// The dispatches of the current plan by label, in order: e.g. `down1`, `down2-3`,
    /// `tail4-5`, `up3-1`, `composite` for the default Bloom, `copy`, `blur` for Classic; empty
    /// before the first `prepare` or while `intensity == 0`.
    pub fn planned_dispatches(&self) -> Vec<String> {
        self.current()
            .flat_map(|q| q.dispatches.iter().map(|d| d.label.clone()))
            .collect()
    }

    /// The passes the node records with its current plan: (label, dispatches) in order (one
    /// pass `bloom` for a Bloom without staging, one pass per dispatch otherwise); empty before
    /// the first `prepare` or while `intensity == 0`.
    pub fn planned_passes(&self) -> Vec<(String, usize)> {
        self.current()
            .map(|q| (q.label.clone(), q.dispatches.len()))
            .collect()
    }

    fn current(&self) -> impl Iterator<Item = &PlannedPass> {
        let plan = self.plans.last().filter(|_| self.params.is_active());
        plan.into_iter().flatten()
    }

    fn ensure_resources(&mut self, device: &wgpu::Device, key: ResKey) {
        if matches!(&self.res, Some(r) if r.key == key) {
            return;
        }
        self.plans.clear();
        self.res = Some(Resources::new(device, key));
    }

    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        composer: &mut ShaderComposer,
        spec: PipelineSpec,
    ) -> Result<wgpu::ComputePipeline> {
        if let Some(p) = self.pipelines.get(&spec) {
            return Ok(p.clone());
        }
        // compiled once per device: every glow node and view shares it through the composer
        let (path, src) = spec.kernel.source();
        let p = composer.pipeline(device, path, src, &spec.defs(), spec.kernel.entry_point())?;
        self.pipelines.insert(spec, p.clone());
        Ok(p)
    }

    /// Builds the passes and bind groups for `key` (this frame's color view) and keeps them as
    /// the most recent plan (the cache keeps two).
    fn build_plan(&mut self, cx: &mut PrepareContext<'_>, key: PlanKey) -> Result<()> {
        let device = cx.device;
        let sampler = self
            .sampler
            .get_or_insert_with(|| {
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("sfumato glow linear clamp"),
                    address_mode_u: wgpu::AddressMode::ClampToEdge,
                    address_mode_v: wgpu::AddressMode::ClampToEdge,
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    ..Default::default()
                })
            })
            .clone();
        let (tier, steps) = match &self.res {
            Some(r) => (r.key.tier, r.steps.clone()),
            None => return Err(not_prepared()),
        };
        let f = key.features;
        let specs: Vec<PipelineSpec> = if tier == GlowTier::Classic {
            [Kernel::ClassicCopy, Kernel::ClassicBlur]
                .map(|k| PipelineSpec::new(k, f, false))
                .to_vec()
        } else {
            steps.iter().map(|&s| plan::bloom_spec(s, f)).collect()
        };
        let pipes = specs
            .iter()
            .map(|&s| self.pipeline(device, cx.composer, s))
            .collect::<Result<Vec<_>>>()?;
        let res = self.res.as_ref().ok_or_else(not_prepared)?;
        let passes = bind_passes(device, res, &key, &sampler, &steps, &pipes)?;
        self.plans.insert(key, passes);
        self.plan_builds += 1;
        Ok(())
    }

    /// Fills the per-dispatch uniforms (no allocation once warm): one slot per [`Step`].
    fn write_uniforms(&mut self, queue: &wgpu::Queue, size: [u32; 2]) {
        let Some(res) = &self.res else { return };
        let p = &self.params;
        let buf = &mut self.uniform_bytes;
        buf.clear();
        if res.key.tier == GlowTier::Classic {
            let table = match &mut self.classic_table {
                Some((t, r, table)) if *t == p.taps && *r == p.radius.to_bits() => table,
                slot => {
                    let table = Box::new(plan::classic_table(p.taps, p.radius));
                    &mut slot.insert((p.taps, p.radius.to_bits(), table)).2
                }
            };
            let u = plan::classic_params(p, size, table);
            buf.extend_from_slice(bytemuck::bytes_of(&u));
        } else {
            for &step in &res.steps {
                let u: BloomParams =
                    plan::bloom_params(step, &res.key.levels, size, p, res.key.rg_staging);
                let start = buf.len();
                buf.extend_from_slice(bytemuck::bytes_of(&u));
                buf.resize(start + SLOT as usize, 0);
            }
        }
        queue.write_buffer(&res.uniform, 0, buf);
    }
}

const INPUTS: &[Slot] = &[Slot::HdrColor];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

impl EffectNode for GlowNode {
    fn label(&self) -> &'static str {
        "glow"
    }

    fn inputs(&self) -> &'static [Slot] {
        INPUTS
    }

    fn outputs(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        self.params.validate()?;
        if !self.params.is_active() {
            return Ok(());
        }
        let format = targets.color_format();
        if !matches!(
            format,
            wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
        ) {
            return Err(Error::UnsupportedFormat {
                node: "glow",
                format,
                reason: "glow writes from compute: Rgba16Float or Rgba32Float with \
                         STORAGE_BINDING | TEXTURE_BINDING",
            });
        }
        let size = [targets.width(), targets.height()];
        if let Some(s) = &self.source {
            if s.size != size {
                return Err(Error::invalid(
                    "glow",
                    "glow_source",
                    format!("{}x{}", s.size[0], s.size[1]),
                    "must have the size of the color target",
                ));
            }
        }
        // Warm frames compare the keys in place and allocate nothing on the CPU.
        let p = self.params;
        let bloom = p.tier == GlowTier::Bloom;
        let k = &mut self.res_scratch;
        k.size = size;
        k.color_format = format;
        k.tier = p.tier;
        k.mip_format = p.mip_format;
        k.copy = !bloom || !targets.color_read_write();
        k.levels.clear();
        if bloom {
            mip_sizes_into(&mut k.levels, size[0], size[1], p.mips, p.max_mip_dimension);
        }
        k.rg_staging =
            bloom && p.mip_format == MipFormat::Rg11b10Ufloat && !targets.rg11b10_storage();
        k.factor = super::first_mip_factor(size[0], size[1], p.max_mip_dimension);
        if !matches!(&self.res, Some(r) if r.key == self.res_scratch) {
            self.ensure_resources(cx.device, self.res_scratch.clone());
        }
        let features = plan::features(
            &p,
            size,
            format,
            self.source.as_ref().map(|s| s.format),
            targets.color_read_write(),
            targets.rg11b10_storage(),
        );
        let source = self.source.as_ref().map(|s| &s.view);
        let key = PlanKey {
            color: targets.color().clone(),
            source: source.cloned(),
            features,
        };
        if !self.plans.touch(&key) {
            self.build_plan(cx, key)?;
        }
        self.write_uniforms(cx.queue, size);
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        if !self.params.is_active() {
            return Ok(());
        }
        let (key, passes) = self.plans.last_entry().ok_or_else(not_prepared)?;
        if key.color != *targets.color() {
            return Err(Error::TargetsChanged {
                node: "glow",
                what: "color view",
            });
        }
        let res = self.res.as_ref().ok_or_else(not_prepared)?;
        for pass in passes {
            compute_pass(encoder, targets, &pass.label, |cp| {
                for d in &pass.dispatches {
                    cp.set_pipeline(&d.pipeline);
                    cp.set_bind_group(0, &d.bind, &[]);
                    cp.dispatch_workgroups(d.groups[0], d.groups[1], d.groups[2]);
                }
            });
            if let Some((up, level)) = pass.copy_to {
                res.copy_staging(encoder, up, level)?;
            }
        }
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let passes = if self.params.is_active() {
            self.plans.last().map_or(0, |p| p.len() as u32)
        } else {
            0
        };
        NodeStats {
            pipelines: self.pipelines.len(),
            gpu_bytes: self.res.as_ref().map_or(0, |r| r.bytes),
            passes_per_frame: passes,
            noise_volume: false,
        }
    }
}
