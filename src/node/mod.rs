//! The node contract: what every effect implements so a host can run it in its own frame.

use std::collections::HashMap;
use std::fmt;

use wgpu_profiler::{GpuProfiler, GpuProfilerQuery};

use crate::error::{Error, Result};
use crate::shader::{ShaderComposer, ShaderDefs};
use crate::view::View;

mod run;
pub use run::{check_inputs, encode_scoped, run_nodes};
pub(crate) use run::{run_ordered, NodeList};

/// A resource a node reads or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Slot {
    /// The host's HDR color target (read and/or written).
    HdrColor,
    /// The host's depth buffer (sampled).
    Depth,
    /// The shared tileable noise volume.
    NoiseVolume,
    /// An environment cubemap (sky output, water input).
    EnvironmentCubemap,
    /// A visibility / shadow mask.
    Visibility,
    /// A shadow map rendered from the casters (shadows output; fog's light shafts read it).
    ShadowMap,
}

impl fmt::Display for Slot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// Usages the host's color texture needs: nodes write it from compute passes
/// (`STORAGE_BINDING`), sample it (`TEXTURE_BINDING`) and copy it when it cannot be bound
/// `read_write` (`COPY_SRC | COPY_DST`).
pub const COLOR_USAGES: wgpu::TextureUsages = wgpu::TextureUsages::STORAGE_BINDING
    .union(wgpu::TextureUsages::TEXTURE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC)
    .union(wgpu::TextureUsages::COPY_DST);

/// The targets of one frame, borrowed from the host. Construct with [`FrameTargets::new`].
#[derive(Clone, Copy)]
pub struct FrameTargets<'a> {
    color: &'a wgpu::TextureView,
    color_format: wgpu::TextureFormat,
    depth: Option<&'a wgpu::TextureView>,
    environment: Option<&'a wgpu::TextureView>,
    width: u32,
    height: u32,
    profiler: Option<&'a GpuProfiler>,
    parent: Option<&'a GpuProfilerQuery>,
    pass_timing: bool,
    color_read_write: bool,
    rg11b10_storage: bool,
}

impl std::fmt::Debug for FrameTargets<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameTargets")
            .field("color_format", &self.color_format)
            .field("depth", &self.depth.is_some())
            .field("environment", &self.environment.is_some())
            .field("width", &self.width)
            .field("height", &self.height)
            .field("profiler", &self.profiler.is_some())
            .field("color_read_write", &self.color_read_write)
            .field("rg11b10_storage", &self.rg11b10_storage)
            .finish()
    }
}

impl<'a> FrameTargets<'a> {
    /// Wraps the host's color view (a view of mip 0 of a 2D texture). Any size ≥ 1×1 works,
    /// odd sizes included. The texture is checked here, before any node records work:
    /// `color_format` must be the texture's format, `width × height` its size, and its usages
    /// must contain [`COLOR_USAGES`] (the nodes write it from compute, sample it and copy it).
    /// Which formats a node can write it checks itself at `prepare`
    /// ([`Error::UnsupportedFormat`]; every node writes `Rgba16Float` and `Rgba32Float`).
    ///
    /// # Errors
    /// [`Error::InvalidTargetSize`] when `width` or `height` is 0, [`Error::InvalidTarget`] when
    /// the format, size or usages do not match the texture.
    pub fn new(
        color: &'a wgpu::TextureView,
        color_format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidTargetSize { width, height });
        }
        let texture = color.texture();
        if texture.format() != color_format {
            return Err(Error::InvalidTarget {
                target: "color",
                reason: "`color_format` must be the texture's format",
                got: format!("{color_format:?} for a {:?} texture", texture.format()),
            });
        }
        if (texture.width(), texture.height()) != (width, height) {
            return Err(Error::InvalidTarget {
                target: "color",
                reason: "`width × height` must be the texture's size",
                got: format!(
                    "{width}x{height} for a {}x{} texture",
                    texture.width(),
                    texture.height()
                ),
            });
        }
        if !texture.usage().contains(COLOR_USAGES) {
            return Err(Error::InvalidTarget {
                target: "color",
                reason: "the texture needs STORAGE_BINDING | TEXTURE_BINDING | COPY_SRC | COPY_DST",
                got: format!("{:?}", texture.usage()),
            });
        }
        Ok(Self {
            color,
            color_format,
            depth: None,
            environment: None,
            width,
            height,
            profiler: None,
            parent: None,
            pass_timing: true,
            color_read_write: false,
            rg11b10_storage: false,
        })
    }

    /// Declares that the color texture can be bound as a `read_write` storage texture on this
    /// device (check with [`color_read_write_supported`]). Default false. When true, nodes that
    /// read and write the color in one pass (fog, the glow composite) do it in place; when
    /// false they first copy the color into a node-owned texture (one extra full-screen read +
    /// write). Setting it on a device that cannot bind the format `read_write` is a validation
    /// error at `prepare`.
    pub fn with_color_read_write(mut self, on: bool) -> Self {
        self.color_read_write = on;
        self
    }

    /// Whether the color may be bound `read_write` (see [`FrameTargets::with_color_read_write`]).
    pub fn color_read_write(&self) -> bool {
        self.color_read_write
    }

    /// Declares that `Rg11b10Ufloat` textures can be written as storage textures on this device
    /// (check with [`storage_write_supported`]). Default false. When true, glow's
    /// `MipFormat::Rg11b10Ufloat` chains store their levels directly
    /// and fuse levels as Rgba16Float chains do; when false each level is packed into a
    /// staging buffer and copied into its texture (one pass and one copy per level). Setting it
    /// on a device that cannot write the format is a validation error at `prepare`.
    pub fn with_rg11b10_storage(mut self, on: bool) -> Self {
        self.rg11b10_storage = on;
        self
    }

    /// Whether `Rg11b10Ufloat` storage writes are declared (see
    /// [`FrameTargets::with_rg11b10_storage`]).
    pub fn rg11b10_storage(&self) -> bool {
        self.rg11b10_storage
    }

    /// Adds the host's depth view (sampled as `texture_depth_2d`). Default: none.
    pub fn with_depth(mut self, depth: &'a wgpu::TextureView) -> Self {
        self.depth = Some(depth);
        self
    }

    /// Gives the nodes an environment cubemap ([`Slot::EnvironmentCubemap`]; water reflects it):
    /// a [`wgpu::TextureViewDimension::Cube`] view of a 6-layer filterable float texture
    /// (`Rgba16Float` recommended) with `TEXTURE_BINDING`. Default none: consumers fall back to
    /// what their settings say (water: its constant sky colour). A producer in the same
    /// [`crate::Scene`] or Bevy view (the sky) replaces it for the nodes after it.
    pub fn with_environment(mut self, environment: &'a wgpu::TextureView) -> Self {
        self.environment = Some(environment);
        self
    }

    /// Times every node and pass with this profiler (GPU timestamp scopes). Default: none.
    pub fn with_profiler(mut self, profiler: &'a GpuProfiler) -> Self {
        self.profiler = Some(profiler);
        self
    }

    /// Whether passes get their own timestamp writes under a profiler (default true). Turn it
    /// off to time whole nodes only: per-pass timestamps serialise the GPU at every pass
    /// boundary, which inflates chains of small passes.
    pub fn with_pass_timing(mut self, on: bool) -> Self {
        self.pass_timing = on;
        self
    }

    /// The color view.
    pub fn color(&self) -> &'a wgpu::TextureView {
        self.color
    }
    /// The color format.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }
    /// The depth view, if the host gave one.
    pub fn depth(&self) -> Option<&'a wgpu::TextureView> {
        self.depth
    }
    /// The environment cubemap, if the host or a producer node gave one.
    pub fn environment(&self) -> Option<&'a wgpu::TextureView> {
        self.environment
    }
    /// Width in pixels (≥ 1).
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Height in pixels (≥ 1).
    pub fn height(&self) -> u32 {
        self.height
    }
    /// The profiler, if timing is on.
    pub fn profiler(&self) -> Option<&'a GpuProfiler> {
        self.profiler
    }

    /// The same targets with pass scopes nested under `parent` (set by [`run_nodes`] so a
    /// node's passes appear as `node/pass` in the timing results).
    pub fn with_parent_scope<'b>(&self, parent: &'b GpuProfilerQuery) -> FrameTargets<'b>
    where
        'a: 'b,
    {
        FrameTargets {
            parent: Some(parent),
            ..*self
        }
    }

    /// The enclosing timing scope, if any.
    pub fn parent_scope(&self) -> Option<&'a GpuProfilerQuery> {
        self.parent
    }
}

/// Whether `format` can be bound as a `read_write` storage texture on `device` (created from
/// `adapter`): the device must have [`wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES`]
/// (Bevy requests it by default; `sfumato_lab::HeadlessContext` does where the adapter has
/// it) and the adapter must report [`wgpu::TextureFormatFeatureFlags::STORAGE_READ_WRITE`] and
/// [`wgpu::TextureUsages::STORAGE_BINDING`] for the format. Pass the result to
/// [`FrameTargets::with_color_read_write`].
pub fn color_read_write_supported(
    adapter: &wgpu::Adapter,
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
) -> bool {
    storage_flag(
        adapter,
        device,
        format,
        wgpu::TextureFormatFeatureFlags::STORAGE_READ_WRITE,
    )
}

/// Whether the device has adapter-specific format features and the adapter reports `flag` and
/// `STORAGE_BINDING` usage for `format`.
fn storage_flag(
    adapter: &wgpu::Adapter,
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    flag: wgpu::TextureFormatFeatureFlags,
) -> bool {
    let f = adapter.get_texture_format_features(format);
    device
        .features()
        .contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES)
        && f.flags.contains(flag)
        && f.allowed_usages
            .contains(wgpu::TextureUsages::STORAGE_BINDING)
}

/// Whether `format` can be bound as a write-only storage texture on `device` (created from
/// `adapter`): the device must have [`wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES`]
/// and the adapter must report [`wgpu::TextureFormatFeatureFlags::STORAGE_WRITE_ONLY`] and
/// [`wgpu::TextureUsages::STORAGE_BINDING`] for the format. For `Rg11b10Ufloat`, pass the result
/// to [`FrameTargets::with_rg11b10_storage`].
pub fn storage_write_supported(
    adapter: &wgpu::Adapter,
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
) -> bool {
    storage_flag(
        adapter,
        device,
        format,
        wgpu::TextureFormatFeatureFlags::STORAGE_WRITE_ONLY,
    )
}

/// What a pipeline depends on: target format, sample count and shader defs. Pipelines are cached
/// by it, so a format change builds one new pipeline and nothing else.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// The format the pipeline writes.
    pub format: wgpu::TextureFormat,
    /// MSAA sample count (1 for compute).
    pub samples: u32,
    /// Shader defs the module was composed with.
    pub defs: ShaderDefs,
}

/// A cache of pipelines (or any per-key GPU object) by [`PipelineKey`].
#[derive(Debug)]
pub struct PipelineCache<P> {
    map: HashMap<PipelineKey, P>,
}

impl<P> Default for PipelineCache<P> {
    fn default() -> Self {
        Self {
            map: HashMap::new(),
        }
    }
}

impl<P> PipelineCache<P> {
    /// Returns the pipeline for `key`, creating it with `create` on first use.
    ///
    /// # Errors
    /// Whatever `create` returns.
    pub fn get_or_try_insert(
        &mut self,
        key: PipelineKey,
        create: impl FnOnce(&PipelineKey) -> Result<P>,
    ) -> Result<&P> {
        use std::collections::hash_map::Entry;
        match self.map.entry(key) {
            Entry::Occupied(e) => Ok(e.into_mut()),
            Entry::Vacant(v) => {
                let p = create(v.key())?;
                Ok(v.insert(p))
            }
        }
    }

    /// The pipeline for `key`, if created.
    pub fn get(&self, key: &PipelineKey) -> Option<&P> {
        self.map.get(key)
    }

    /// Number of pipelines created.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether no pipeline was created yet.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }
}

/// What a node (or a whole scene) has created and records.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NodeStats {
    /// Pipelines created (render + compute).
    pub pipelines: usize,
    /// GPU memory owned: buffers + textures, in bytes.
    pub gpu_bytes: u64,
    /// Passes recorded per frame with the current parameters.
    pub passes_per_frame: u32,
    /// Whether the shared noise volume exists (for a scene) / is read (for a node).
    pub noise_volume: bool,
}

impl std::ops::Add for NodeStats {
    type Output = NodeStats;
    fn add(self, o: NodeStats) -> NodeStats {
        NodeStats {
            pipelines: self.pipelines + o.pipelines,
            gpu_bytes: self.gpu_bytes + o.gpu_bytes,
            passes_per_frame: self.passes_per_frame + o.passes_per_frame,
            noise_volume: self.noise_volume || o.noise_volume,
        }
    }
}

/// Device, queue and composer lent to [`EffectNode::prepare`].
pub struct PrepareContext<'a> {
    /// The host's device.
    pub device: &'a wgpu::Device,
    /// The host's queue (uniform uploads).
    pub queue: &'a wgpu::Queue,
    /// The shader composer (pipelines are built on first use of a key).
    pub composer: &'a mut ShaderComposer,
    /// This frame's camera and clock.
    pub view: &'a View,
}

/// An effect node: declared slots, `prepare` (uploads; no per-frame allocation once warm) and
/// `encode` (records passes into the host's encoder).
pub trait EffectNode {
    /// Short name, used for timing scopes and reports (e.g. `"glow"`).
    fn label(&self) -> &'static str;
    /// Slots read.
    fn inputs(&self) -> &'static [Slot];
    /// Slots written.
    fn outputs(&self) -> &'static [Slot];
    /// Uploads this frame's uniforms and (re)builds pipelines and bind groups when the key or the
    /// target views changed. Warm frames allocate nothing.
    ///
    /// # Errors
    /// Validation errors of the node's parameters, [`Error::MissingInput`], shader errors.
    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()>;
    /// Records the node's passes. Must follow a successful `prepare` with the same targets.
    ///
    /// # Errors
    /// [`Error::MissingInput`] if `prepare` was not called for these targets.
    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()>;
    /// What the node has created and records per frame.
    fn stats(&self) -> NodeStats;
    /// A resource this node produced in its last `prepare`, for the nodes after it in the same
    /// view ([`Slot::EnvironmentCubemap`]: a cube view, handed on through
    /// [`FrameTargets::with_environment`]). Default: none.
    fn output(&self, slot: Slot) -> Option<wgpu::TextureView> {
        let _ = slot;
        None
    }
    /// Tells the node which slots the other nodes of its view read, before `prepare` (the
    /// [`crate::Scene`] and the Bevy plugin call it whenever that set may have changed). A
    /// producer creates an optional output only when it is consumed (the sky's cubemap only
    /// with a consumer or a host request). Default: ignored.
    fn set_consumed(&mut self, slots: &[Slot]) {
        let _ = slots;
    }
}

/// A single-sample 2D texture of one mip level and its default view (node-owned resources).
#[cfg_attr(
    not(any(
        feature = "fog",
        feature = "glow",
        feature = "flash",
        feature = "water"
    )),
    allow(dead_code)
)]
pub(crate) fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    [width, height]: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> (wgpu::Texture, wgpu::TextureView) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    (texture, view)
}

/// Begins a compute pass labelled `label`, with timestamp writes when `targets` carry a profiler,
/// runs `record` on it and closes the timing query.
pub fn compute_pass(
    encoder: &mut wgpu::CommandEncoder,
    targets: &FrameTargets<'_>,
    label: &str,
    record: impl FnOnce(&mut wgpu::ComputePass<'_>),
) {
    match targets.profiler().filter(|_| targets.pass_timing) {
        Some(p) => {
            let q = p
                .begin_pass_query(label, encoder)
                .with_parent(targets.parent_scope());
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes: q.compute_pass_timestamp_writes(),
                });
                record(&mut pass);
            }
            p.end_query(encoder, q);
        }
        None => {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            record(&mut pass);
        }
    }
}
