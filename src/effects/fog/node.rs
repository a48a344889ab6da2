//! The fog node: uploads, pipelines keyed by tier/format/noise source/light slots/in-place, and
//! the recorded work: one compute pass over the host color (Classic, Integrated, Marched at full
//! resolution) or two (Marched at half resolution: the march, then the upsample + composite),
//! preceded by a copy of the host color into a node-owned scratch texture only where the host
//! color cannot be bound `read_write` ([`FrameTargets::color_read_write`]).

use std::sync::Arc;

use glam::DVec4;

use super::settings::{validate_lights, Fog, FogLight, FogTier, MarchResolution};
use super::UPSAMPLE_DEPTH_TOLERANCE;
use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::node::{
    compute_pass, EffectNode, FrameTargets, NodeStats, PipelineCache, PipelineKey, PrepareContext,
    Slot,
};
use crate::noise::{NoiseSource, NoiseVolume};
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::{wrap_time, View};

const LABEL: &str = "fog";
const SHADER_PATH: &str = "wgsl/fog/fog.wgsl";
const SHADER: &str = include_str!("../../../wgsl/fog/fog.wgsl");

/// Most lights a pipeline variant specializes for (one variant per count `1..=8`: the lights sit
/// in the parameter uniform and the loops over them have a constant bound; Marched keeps their
/// per-ray terms in registers). More lights share one variant that reads the storage buffer.
pub const MAX_LIGHT_SLOTS: usize = 8;

/// Format of the half-resolution march texture (in-scattering rgb + transmittance).
pub const HALF_MARCH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the half-resolution segment-length texture.
pub const HALF_LENGTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// `FogParams.flags`: depth-buffer values grow with distance.
const FLAG_DEPTH_GROWS: u32 = 1;
/// `FogParams.flags`: wrap noise coordinates to \[0, 1) every step.
const FLAG_WRAP_NOISE: u32 = 2;
/// Largest noise coordinate (tiles) the sampler's repeat addressing is trusted with unwrapped:
/// f32 then keeps 2⁻¹⁵ tile, under 1/128 texel of a 256³ volume.
const NOISE_UNWRAPPED_MAX: f32 = 256.0;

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
    half_size: [u32; 2],
    depth_tolerance: f32,
    flags: u32,
    /// The camera-relative `world_from_clip` with the pixel → NDC map folded in (see
    /// [`ray_columns`]).
    ray_x: [f32; 4],
    ray_y: [f32; 4],
    ray_mid: [f32; 4],
    ray_depth: [f32; 4],
    /// The first `min(light_count, MAX_LIGHT_SLOTS)` lights (what the `LIGHT_SLOTS` variants
    /// read: uniform operands instead of per-pixel buffer loads).
    slots: [LightGpu; MAX_LIGHT_SLOTS],
}

/// GPU layout of one light. Must be kept in sync with `struct FogLight` in `wgsl/fog/fog.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Zeroable, bytemuck::Pod)]
pub(crate) struct LightGpu {
    position: [f32; 3],
    c: f32,
    color: [f32; 3],
    q: f32,
    sqrt_q: f32,
    pad: [f32; 3],
}

/// What a pipeline of this node records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PassKind {
    /// The tier at full resolution, writing the color.
    Full,
    /// Marched at half resolution, pass A: writes the half-resolution textures.
    MarchHalf,
    /// Pass B: upsample + composite, writing the color.
    Composite,
}

impl PassKind {
    fn of(key: &PipelineKey) -> Self {
        if key.defs.contains_key("PASS_MARCH_HALF") {
            PassKind::MarchHalf
        } else if key.defs.contains_key("PASS_COMPOSITE") {
            PassKind::Composite
        } else {
            PassKind::Full
        }
    }
}

struct FogPipeline {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
}

/// A node-owned texture.
struct Owned {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    bytes: u64,
}

impl Owned {
    fn new(
        device: &wgpu::Device,
        label: &str,
        size: wgpu::Extent3d,
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
    ) -> Self {
        let (texture, view) =
            crate::node::texture_2d(device, label, [size.width, size.height], format, usage);
        let bpp = crate::readback::texel_bytes(format).unwrap_or(16);
        let bytes = u64::from(size.width) * u64::from(size.height) * u64::from(bpp);
        Self {
            texture,
            view,
            bytes,
        }
    }

    fn matches(&self, size: wgpu::Extent3d, format: wgpu::TextureFormat) -> bool {
        self.texture.size() == size && self.texture.format() == format
    }
}

/// The half-resolution march's textures (Marched with [`MarchResolution::Half`]).
struct HalfTextures {
    march: Owned,
    length: Owned,
}

struct BindCache {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    key: PipelineKey,
    march_key: Option<PipelineKey>,
    generation: u64,
    /// The pass that writes the color (the tier's, or the composite).
    group: wgpu::BindGroup,
    /// The half-resolution march (pass A), with [`MarchResolution::Half`].
    march_group: Option<wgpu::BindGroup>,
}

/// What the last `prepare` set up for `encode`.
struct Plan {
    /// What the keys were built from (warm frames reuse them without rebuilding their defs).
    inputs: KeyInputs,
    /// The pass writing the color.
    main: PipelineKey,
    /// The half-resolution march, if any.
    march: Option<PipelineKey>,
    /// The color is read and written in place (no copy).
    in_place: bool,
    width: u32,
    height: u32,
    half: [u32; 2],
}

/// Everything [`FogNode::pipeline_keys`] depends on.
#[derive(Clone, Copy, PartialEq)]
struct KeyInputs {
    format: wgpu::TextureFormat,
    depth_samples: u32,
    in_place: bool,
    tier: FogTier,
    half_res: bool,
    noise_source: NoiseSource,
    light_count: usize,
}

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
///   more read + write of the color, as a compute pass [`crate::fullscreen::CopyPass`]: a
///   transfer copy of a storage image measured 0.30 ms at 1080p on an H100, the compute copy
///   reaches the floor). The scratch texture is (re)allocated only when the target size or
///   format changes, dropped when the targets turn `read_write`, and counted in
///   [`NodeStats::gpu_bytes`];
/// - then one compute pass `fog/<tier>`: one dispatch, or for Marched with
///   [`MarchResolution::Half`] two: the march (one ray per 2×2 block into two node-owned
///   ⌈w/2⌉×⌈h/2⌉ textures, [`HALF_MARCH_FORMAT`] and [`HALF_LENGTH_FORMAT`], 12 bytes per
///   block) and the composite (the depth-aware upsample and `out = f·T + S`); wgpu orders the
///   march's writes before the composite's reads, and the second pass boundary is saved.
///
/// Both color paths give the same pixels. With 0 lights the pass still runs: it sanitizes the
/// color (NaN → 0, clamp to `[0, 65504]`) and, for Marched, nothing else changes either (the
/// mist only exists where lights are), so the output equals the sanitized input.
///
/// Pipelines: one per tier × color format × depth sample count × in-place or copy, and a
/// variant per light count `1..=`[`MAX_LIGHT_SLOTS`] (the lights are read from the parameter
/// uniform with a constant loop bound; Marched keeps their per-ray terms in registers; more
/// lights share one variant that reads the storage buffer), built on first use.
pub struct FogNode {
    params: Fog,
    lights: Vec<FogLight>,
    volume: Option<Arc<NoiseVolume>>,
    pipelines: PipelineCache<FogPipeline>,
    fog_buffer: Option<wgpu::Buffer>,
    light_buffer: Option<wgpu::Buffer>,
    light_staging: Vec<LightGpu>,
    scratch: Option<Owned>,
    half: Option<HalfTextures>,
    copy: crate::fullscreen::CopyPass,
    generation: u64,
    /// Bind groups of the last two color/depth view pairs (hosts such as Bevy alternate two
    /// main textures), most recent last.
    bind: Vec<BindCache>,
    bind_builds: u64,
    plan: Option<Plan>,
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
            fog_buffer: None,
            light_buffer: None,
            light_staging: Vec::new(),
            scratch: None,
            half: None,
            copy: crate::fullscreen::CopyPass::new(),
            generation: 0,
            bind: Vec::new(),
            bind_builds: 0,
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

    /// How many times `prepare` has built bind groups (diagnostics, starts at 0): it stays
    /// constant while a host alternates between two target view pairs (the node keeps the bind
    /// groups of the last two) and grows by one per new view pair, size or settings change.
    pub fn bind_group_builds(&self) -> u64 {
        self.bind_builds
    }

    fn reads_volume(&self) -> bool {
        self.params.volume_request().is_some()
    }

    /// Whether this frame's Marched march runs at half resolution.
    fn half_res(&self) -> bool {
        self.params.tier == FogTier::Marched
            && self.params.march_resolution == MarchResolution::Half
    }

    /// Defs of a march (Marched full-resolution pass or pass A): noise source and light slots.
    fn march_defs(&self, defs: &mut ShaderDefs) {
        defs.insert("TIER_MARCHED", ShaderDef::Bool(true));
        if self.params.noise_source == NoiseSource::Volume {
            defs.insert("NOISE_VOLUME", ShaderDef::Bool(true));
        }
        let n = self.lights.len();
        if (1..=MAX_LIGHT_SLOTS).contains(&n) {
            defs.insert("LIGHT_SLOTS", ShaderDef::UInt(n as u32));
            if n == 1 {
                defs.insert("SINGLE_LIGHT", ShaderDef::Bool(true));
            }
            if n > 4 {
                defs.insert("LIGHT_LANES_8", ShaderDef::Bool(true));
            }
        }
    }

    /// The key of the pass writing the color and, at half resolution, of the march (pass A).
    fn pipeline_keys(
        &self,
        format: wgpu::TextureFormat,
        depth_samples: u32,
        in_place: bool,
    ) -> Result<(PipelineKey, Option<PipelineKey>)> {
        let mut base = ShaderDefs::new();
        if depth_samples > 1 {
            // multisampled depth (e.g. a Bevy camera with MSAA): sample 0 is read
            base.insert("DEPTH_MS", ShaderDef::Bool(true));
        }
        let mut defs = base.clone();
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
                             STORAGE_BINDING (+ TEXTURE_BINDING without read_write)",
                })
            }
        }
        if in_place {
            defs.insert("COLOR_RW", ShaderDef::Bool(true));
        }
        let samples = depth_samples.max(1);
        let march = if self.half_res() {
            defs.insert("PASS_COMPOSITE", ShaderDef::Bool(true));
            let mut m = base;
            m.insert("PASS_MARCH_HALF", ShaderDef::Bool(true));
            self.march_defs(&mut m);
            Some(PipelineKey {
                format: HALF_MARCH_FORMAT,
                samples,
                defs: m,
            })
        } else {
            match self.params.tier {
                FogTier::Classic | FogTier::Integrated => {
                    let tier = if self.params.tier == FogTier::Classic {
                        "TIER_CLASSIC"
                    } else {
                        "TIER_INTEGRATED"
                    };
                    defs.insert(tier, ShaderDef::Bool(true));
                    let n = self.lights.len();
                    if (1..=MAX_LIGHT_SLOTS).contains(&n) {
                        defs.insert("LIGHT_SLOTS", ShaderDef::UInt(n as u32));
                    }
                }
                FogTier::Marched => self.march_defs(&mut defs),
            }
            None
        };
        Ok((
            PipelineKey {
                format,
                samples,
                defs,
            },
            march,
        ))
    }
}

/// The columns `(ray_x, ray_y, ray_mid, ray_depth)` of the camera-relative `world_from_clip`
/// M with the map from target position `(x, y)` (pixels, `w × h`) to NDC
/// `(2x/w − 1, 1 − 2y/h)` folded in, in f64:
/// `M·(ndc, d, 1) = ray_x·x + ray_y·y + ray_mid + ray_depth·(d − 0.5)` (`ray_mid`: the point at
/// depth 0.5, which gives the ray's direction).
fn ray_columns(view: &View, w: u32, h: u32) -> [[f32; 4]; 4] {
    // camera-relative: the view matrix without its translation
    let mut v = view.view_from_world.as_dmat4();
    v.w_axis = DVec4::new(0.0, 0.0, 0.0, 1.0);
    let m = (view.clip_from_view.as_dmat4() * v).inverse();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let f = |v: DVec4| v.as_vec4().to_array();
    [
        f(m.x_axis * (2.0 / w)),
        f(m.y_axis * (-2.0 / h)),
        // the point at depth 0.5 (the shader adds ray_depth (d − 0.5))
        f(m.w_axis - m.x_axis + m.y_axis + m.z_axis * 0.5),
        f(m.z_axis),
    ]
}

/// Whether depth-buffer values grow with distance for `view`'s projection (standard depth:
/// true; reverse-Z: false), from the depths of two view-space points on the axis.
pub fn depth_grows_with_distance(view: &View) -> bool {
    let p = view.clip_from_view.as_dmat4();
    let depth = |z: f64| {
        let c = p * DVec4::new(0.0, 0.0, z, 1.0);
        c.z / c.w
    };
    // NaN (a degenerate projection) counts as growing
    depth(-2.0).partial_cmp(&depth(-1.0)) != Some(std::cmp::Ordering::Less)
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
) -> FogPipeline {
    let kind = PassKind::of(key);
    let in_place = key.defs.contains_key("COLOR_RW");
    let with_volume = key.defs.contains_key("NOISE_VOLUME");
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
    let texture = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: cs,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    let storage = |binding, access, format| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: cs,
        ty: wgpu::BindingType::StorageTexture {
            access,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    };
    let mut entries = vec![uniform(1)];
    if kind != PassKind::Composite {
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 2,
            visibility: cs,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        });
    }
    if kind != PassKind::MarchHalf && !in_place {
        entries.push(texture(3));
    }
    entries.push(wgpu::BindGroupLayoutEntry {
        binding: 4,
        visibility: cs,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Depth,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: key.samples > 1,
        },
        count: None,
    });
    if kind != PassKind::MarchHalf {
        let access = if in_place {
            wgpu::StorageTextureAccess::ReadWrite
        } else {
            wgpu::StorageTextureAccess::WriteOnly
        };
        entries.push(storage(5, access, key.format));
    }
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
    match kind {
        PassKind::MarchHalf => {
            let w = wgpu::StorageTextureAccess::WriteOnly;
            entries.push(storage(8, w, HALF_MARCH_FORMAT));
            entries.push(storage(9, w, HALF_LENGTH_FORMAT));
        }
        PassKind::Composite => {
            entries.push(texture(8));
            entries.push(texture(9));
        }
        PassKind::Full => {}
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

/// The resources a bind group of this node may use.
struct BindResources<'a> {
    fog: &'a wgpu::Buffer,
    lights: &'a wgpu::Buffer,
    /// The scratch copy of the color (copy path).
    scratch: Option<&'a wgpu::TextureView>,
    depth: &'a wgpu::TextureView,
    color: &'a wgpu::TextureView,
    volume: Option<&'a NoiseVolume>,
    half: Option<&'a HalfTextures>,
}

fn create_bind_group(
    device: &wgpu::Device,
    pipe: &FogPipeline,
    key: &PipelineKey,
    r: &BindResources<'_>,
) -> Result<wgpu::BindGroup> {
    let kind = PassKind::of(key);
    let in_place = key.defs.contains_key("COLOR_RW");
    let view = |binding, v| wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(v),
    };
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 1,
        resource: r.fog.as_entire_binding(),
    }];
    if kind != PassKind::Composite {
        entries.push(wgpu::BindGroupEntry {
            binding: 2,
            resource: r.lights.as_entire_binding(),
        });
    }
    if kind != PassKind::MarchHalf && !in_place {
        entries.push(view(3, r.scratch.ok_or_else(|| missing(Slot::HdrColor))?));
    }
    entries.push(view(4, r.depth));
    if kind != PassKind::MarchHalf {
        entries.push(view(5, r.color));
    }
    if key.defs.contains_key("NOISE_VOLUME") {
        let vol = r.volume.ok_or_else(|| missing(Slot::NoiseVolume))?;
        entries.push(view(6, vol.view()));
        entries.push(wgpu::BindGroupEntry {
            binding: 7,
            resource: wgpu::BindingResource::Sampler(vol.sampler()),
        });
    }
    if kind != PassKind::Full {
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
        let in_place = targets.color_read_write();
        if !storage_format_ok(format) {
            // typed error before any GPU work
            self.pipeline_keys(format, 1, in_place)?;
        }
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let inputs = KeyInputs {
            format,
            depth_samples: depth.texture().sample_count(),
            in_place,
            tier: self.params.tier,
            half_res: self.half_res(),
            noise_source: self.params.noise_source,
            light_count: self.lights.len(),
        };
        // warm frames take the keys of the last plan (no defs rebuilt, nothing allocated)
        let (key, march_key) = match self.plan.take() {
            Some(plan) if plan.inputs == inputs => (plan.main, plan.march),
            _ => self.pipeline_keys(format, inputs.depth_samples, in_place)?,
        };
        let device = cx.device;
        for k in std::iter::once(&key).chain(march_key.as_ref()) {
            if self.pipelines.get(k).is_some() {
                continue;
            }
            let composer = &mut *cx.composer;
            self.pipelines.get_or_try_insert(k.clone(), |k| {
                let module = composer.create_module(device, SHADER_PATH, SHADER, &k.defs)?;
                Ok(create_pipeline(device, &module, k))
            })?;
        }

        // uniforms (the view reaches the shader through the ray columns of FogParams)
        let (width, height) = (targets.width(), targets.height());
        let half = [width.div_ceil(2), height.div_ceil(2)];
        let p = &self.params;
        let mut flags = 0;
        if depth_grows_with_distance(cx.view) {
            flags |= FLAG_DEPTH_GROWS;
        }
        // validated finite, so a plain comparison
        if 1.0 + p.max_distance * p.noise_scale > NOISE_UNWRAPPED_MAX {
            flags |= FLAG_WRAP_NOISE;
        }
        // lights, relative to the camera in f64
        let cam = cx.view.camera_position;
        self.light_staging.clear();
        self.light_staging.extend(self.lights.iter().map(|l| {
            let rel = l.position.as_dvec3() - cam;
            LightGpu {
                position: rel.as_vec3().to_array(),
                c: l.attenuation.c,
                color: l.color.to_array(),
                q: l.attenuation.q,
                sqrt_q: l.attenuation.q.sqrt(),
                pad: [0.0; 3],
            }
        }));
        let rays = ray_columns(cx.view, width, height);
        let mut fog_u = FogUniform {
            mist_color: p.mist_color.to_array(),
            density: p.density,
            noise_origin: noise_origin(cx.view, p),
            noise_scale: p.noise_scale,
            size: [width, height],
            light_count: self.lights.len() as u32,
            steps: p.steps,
            max_distance: p.max_distance,
            contrast: p.contrast,
            jitter: u32::from(p.jitter),
            frame: (cx.view.frame % (1 << 24)) as u32,
            half_size: half,
            depth_tolerance: UPSAMPLE_DEPTH_TOLERANCE,
            flags,
            ray_x: rays[0],
            ray_y: rays[1],
            ray_mid: rays[2],
            ray_depth: rays[3],
            slots: [LightGpu::default(); MAX_LIGHT_SLOTS],
        };
        for (slot, l) in fog_u.slots.iter_mut().zip(&self.light_staging) {
            *slot = *l;
        }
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
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        if in_place {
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
                self.scratch = Some(Owned::new(
                    device,
                    "sfumato fog scratch",
                    size,
                    format,
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING,
                ));
                self.generation += 1;
            }
            if let Some(scratch) = &self.scratch {
                self.copy
                    .prepare(device, cx.composer, targets.color(), &scratch.view, format)?;
            }
        }

        // half-resolution march textures
        if march_key.is_some() {
            let hsize = wgpu::Extent3d {
                width: half[0],
                height: half[1],
                depth_or_array_layers: 1,
            };
            if !self
                .half
                .as_ref()
                .is_some_and(|h| h.march.matches(hsize, HALF_MARCH_FORMAT))
            {
                let usage =
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
                self.half = Some(HalfTextures {
                    march: Owned::new(
                        device,
                        "sfumato fog half march",
                        hsize,
                        HALF_MARCH_FORMAT,
                        usage,
                    ),
                    length: Owned::new(
                        device,
                        "sfumato fog half length",
                        hsize,
                        HALF_LENGTH_FORMAT,
                        usage,
                    ),
                });
                self.generation += 1;
            }
        } else if self.half.take().is_some() {
            self.generation += 1;
        }

        let generation = self.generation;
        let hit = self.bind.iter().position(|b| {
            b.color == *targets.color()
                && b.depth == *depth
                && b.key == key
                && b.march_key == march_key
                && b.generation == generation
        });
        if let Some(i) = hit {
            // most recent last, so the other entry is the one evicted next
            let b = self.bind.remove(i);
            self.bind.push(b);
        } else {
            let res = BindResources {
                fog: fog_buffer,
                lights: light_buffer,
                scratch: self.scratch.as_ref().map(|s| &s.view),
                depth,
                color: targets.color(),
                volume: self.volume.as_deref(),
                half: self.half.as_ref(),
            };
            let pipe = self
                .pipelines
                .get(&key)
                .ok_or_else(|| missing(Slot::HdrColor))?;
            let group = create_bind_group(device, pipe, &key, &res)?;
            let march_group = match &march_key {
                Some(mk) => {
                    let pipe = self
                        .pipelines
                        .get(mk)
                        .ok_or_else(|| missing(Slot::HdrColor))?;
                    Some(create_bind_group(device, pipe, mk, &res)?)
                }
                None => None,
            };
            self.bind_builds += 1;
            self.bind.retain(|b| b.generation == generation);
            if self.bind.len() >= 2 {
                self.bind.remove(0);
            }
            self.bind.push(BindCache {
                color: targets.color().clone(),
                depth: depth.clone(),
                key: key.clone(),
                march_key: march_key.clone(),
                generation,
                group,
                march_group,
            });
        }
        self.plan = Some(Plan {
            inputs,
            main: key,
            march: march_key,
            in_place,
            width,
            height,
            half,
        });
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let plan = self.plan.as_ref().ok_or_else(|| missing(Slot::HdrColor))?;
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let bind = match self.bind.last() {
            Some(b)
                if b.color == *targets.color()
                    && b.depth == *depth
                    && b.key == plan.main
                    && b.march_key == plan.march
                    && b.generation == self.generation =>
            {
                b
            }
            _ => return Err(missing(Slot::HdrColor)),
        };
        let color_texture = targets.color().texture();
        let (width, height) = (targets.width(), targets.height());
        if plan.in_place != targets.color_read_write()
            || (plan.width, plan.height) != (width, height)
            || color_texture.format() != plan.main.format
        {
            return Err(missing(Slot::HdrColor));
        }
        if !plan.in_place {
            let scratch = self
                .scratch
                .as_ref()
                .ok_or_else(|| missing(Slot::HdrColor))?;
            if color_texture.size() != scratch.texture.size() {
                return Err(missing(Slot::HdrColor));
            }
            self.copy.encode(encoder, targets, "copy", width, height);
        }
        let main = self
            .pipelines
            .get(&plan.main)
            .ok_or_else(|| missing(Slot::HdrColor))?;
        // half resolution: the march (pass A) as the first dispatch of the same compute pass
        let march = match &plan.march {
            Some(mk) => {
                let pipe = self
                    .pipelines
                    .get(mk)
                    .ok_or_else(|| missing(Slot::HdrColor))?;
                let group = bind
                    .march_group
                    .as_ref()
                    .ok_or_else(|| missing(Slot::HdrColor))?;
                Some((pipe, group, workgroups_2d(plan.half[0], plan.half[1])))
            }
            None => None,
        };
        let [x, y, z] = workgroups_2d(width, height);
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
        let in_place = self.plan.as_ref().is_some_and(|p| p.in_place);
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
            &["TIER_CLASSIC", "COLOR_RW"],
            &["TIER_INTEGRATED", "OUT_RGBA32F"],
            &["TIER_INTEGRATED", "OUT_RGBA32F", "COLOR_RW", "DEPTH_MS"],
            &["TIER_MARCHED"],
            &["TIER_MARCHED", "NOISE_VOLUME"],
            &["TIER_MARCHED", "PASS_MARCH_HALF"],
            &[
                "TIER_MARCHED",
                "PASS_MARCH_HALF",
                "NOISE_VOLUME",
                "DEPTH_MS",
            ],
            &["PASS_COMPOSITE"],
            &["PASS_COMPOSITE", "COLOR_RW", "OUT_RGBA32F"],
        ] {
            let mut d: ShaderDefs = defs.iter().map(|k| (*k, ShaderDef::Bool(true))).collect();
            c.compose(SHADER_PATH, SHADER, &d).unwrap();
            if defs[0] != "PASS_COMPOSITE" {
                for n in [1u32, 3, 8] {
                    d.insert("LIGHT_SLOTS", ShaderDef::UInt(n));
                    if n == 8 && defs[0] == "TIER_MARCHED" {
                        d.insert("LIGHT_LANES_8", ShaderDef::Bool(true));
                    }
                    if n == 1 && defs[0] == "TIER_MARCHED" {
                        d.insert("SINGLE_LIGHT", ShaderDef::Bool(true));
                    } else {
                        d.remove("SINGLE_LIGHT");
                    }
                    c.compose(SHADER_PATH, SHADER, &d).unwrap();
                }
            }
        }
    }

    #[test]
    fn depth_direction_of_the_projections() {
        let mut v = View::look_at(
            glam::Vec3::ZERO,
            glam::Vec3::NEG_Z,
            1.0,
            [16, 16],
            0.1,
            100.0,
        );
        assert!(depth_grows_with_distance(&v));
        v.clip_from_view =
            glam::camera::rh::proj::directx::perspective_infinite_reverse(1.0, 1.0, 0.1);
        assert!(!depth_grows_with_distance(&v));
    }
}
