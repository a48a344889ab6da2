//! The node's GPU objects: the textures of a [`ResKey`] and the bind groups of a plan.

use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;

use super::gpu::{BloomParams, ClassicParams, SLOT};
use super::plan::{self, Features, Step};
use super::settings::{GlowTier, MipFormat};

/// What the textures depend on.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ResKey {
    pub(super) size: [u32; 2],
    pub(super) color_format: wgpu::TextureFormat,
    pub(super) tier: GlowTier,
    pub(super) levels: Vec<[u32; 2]>,
    pub(super) mip_format: MipFormat,
    /// A full-resolution copy of the color: Classic always, Bloom without `read_write`.
    pub(super) copy: bool,
    /// An Rg11b10 chain packed into the staging buffer (no storage writes of the format).
    pub(super) rg_staging: bool,
    /// Level 1 is the target reduced by this factor ([`super::first_mip_factor`]).
    pub(super) factor: u32,
}

/// Node-owned textures, (re)allocated only when [`ResKey`] changes.
pub(super) struct Resources {
    pub(super) key: ResKey,
    /// The chain's dispatches (Bloom; empty for Classic).
    pub(super) steps: Vec<Step>,
    pub(super) copy_view: Option<wgpu::TextureView>,
    /// `D_k` and `U_k` by 0-based level, where a step writes them.
    pub(super) down: Vec<Option<(wgpu::Texture, wgpu::TextureView)>>,
    pub(super) up: Vec<Option<(wgpu::Texture, wgpu::TextureView)>>,
    pub(super) staging: Option<wgpu::Buffer>,
    pub(super) uniform: wgpu::Buffer,
    pub(super) bytes: u64,
}

/// One dispatch of a planned pass.
pub(super) struct PlannedDispatch {
    /// Its name in dispatch timing (`down1`, `down2-3`, `up3-1`, `composite`, `copy`, `blur`).
    pub(super) label: String,
    pub(super) pipeline: wgpu::ComputePipeline,
    pub(super) bind: wgpu::BindGroup,
    pub(super) groups: [u32; 3],
}

/// One compute pass: its dispatches in order (wgpu orders the storage writes of one dispatch
/// before the reads of the next), then, in a staged Rg11b10 chain, the copy of the staging
/// buffer into `D_k` (`false`) or `U_k` (`true`) of level `.1`.
pub(super) struct PlannedPass {
    pub(super) label: String,
    pub(super) dispatches: Vec<PlannedDispatch>,
    pub(super) copy_to: Option<(bool, usize)>,
}

/// What the bind groups depend on besides the textures. Compared every frame without allocating.
#[derive(Clone, PartialEq)]
pub(super) struct PlanKey {
    pub(super) color: wgpu::TextureView,
    pub(super) source: Option<wgpu::TextureView>,
    pub(super) features: Features,
}

impl Resources {
    /// The textures, staging buffer and uniform buffer of `key`.
    pub(super) fn new(device: &wgpu::Device, key: ResKey) -> Self {
        let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
        let mut bytes = 0;
        let mut make = |label, [w, h]: [u32; 2], format: wgpu::TextureFormat, usage| {
            let texel = format.block_copy_size(None).map_or(16, u64::from);
            bytes += u64::from(w) * u64::from(h) * texel;
            crate::node::texture_2d(device, label, [w, h], format, usage)
        };
        let copy_view = key
            .copy
            .then(|| make("sfumato glow color copy", key.size, key.color_format, usage).1);
        let (mut down, mut up, mut steps, mut staging) = (Vec::new(), Vec::new(), Vec::new(), None);
        if key.tier == GlowTier::Bloom {
            steps = plan::bloom_steps(key.levels.len(), !key.rg_staging);
            let mip_usage = if key.rg_staging {
                wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING
            } else {
                usage
            };
            let mip = key.mip_format.texture_format();
            // One texture per level a step writes: the levels halve with ceil (every level
            // ≥ 1×1), which a mip chain (floor) cannot hold. U_0 is Rgba16Float.
            for (k, &size) in key.levels.iter().enumerate() {
                let d = steps.iter().any(|s| s.writes_down(k));
                down.push(d.then(|| make("sfumato glow down level", size, mip, mip_usage)));
                let u = steps.iter().any(|s| s.writes_up() == Some(k));
                let (format, usage) = if k == 0 {
                    (wgpu::TextureFormat::Rgba16Float, usage)
                } else {
                    (mip, mip_usage)
                };
                up.push(u.then(|| make("sfumato glow up level", size, format, usage)));
            }
            if key.rg_staging {
                let [lw, lh] = key.levels[0];
                let size = u64::from(plan::padded_row(lw)) * u64::from(lh);
                staging = Some(device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sfumato glow rg11b10 staging"),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }));
                bytes += size;
            }
        }
        let slots = if key.tier == GlowTier::Bloom {
            steps.len() as u64
        } else {
            (std::mem::size_of::<ClassicParams>() as u64).div_ceil(SLOT)
        };
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sfumato glow params"),
            size: slots * SLOT,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        bytes += uniform.size();
        Resources {
            key,
            steps,
            copy_view,
            down,
            up,
            staging,
            uniform,
            bytes,
        }
    }

    /// Copies the staging buffer into `U_level` (`up`) or `D_level` (staged Rg11b10 chains).
    pub(super) fn copy_staging(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        up: bool,
        level: usize,
    ) -> Result<()> {
        let res = self;
        let staging = res.staging.as_ref().ok_or_else(not_prepared)?;
        let chain = if up { &res.up } else { &res.down };
        let texture = &chain
            .get(level)
            .and_then(Option::as_ref)
            .ok_or_else(not_prepared)?
            .0;
        let [lw, lh] = res.key.levels[level];
        encoder.copy_buffer_to_texture(
            wgpu::TexelCopyBufferInfo {
                buffer: staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(plan::padded_row(lw)),
                    rows_per_image: Some(lh),
                },
            },
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::Extent3d {
                width: lw,
                height: lh,
                depth_or_array_layers: 1,
            },
        );
        Ok(())
    }
}

/// The passes of a plan: bind groups for `pipes` (one per step, or Classic's two).
pub(super) fn bind_passes(
    device: &wgpu::Device,
    res: &Resources,
    key: &PlanKey,
    sampler: &wgpu::Sampler,
    steps: &[Step],
    pipes: &[wgpu::ComputePipeline],
) -> Result<Vec<PlannedPass>> {
    let [w, h] = res.key.size;
    let uniform = |i: u64, size: usize| {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: &res.uniform,
            offset: i * SLOT,
            size: wgpu::BufferSize::new(size as u64),
        })
    };
    let tv = wgpu::BindingResource::TextureView;
    let entry = |binding: u32, resource| wgpu::BindGroupEntry { binding, resource };
    let samp = || entry(5, wgpu::BindingResource::Sampler(sampler));
    let single = |label: String,
                  p: &wgpu::ComputePipeline,
                  e: &[wgpu::BindGroupEntry<'_>],
                  groups,
                  copy_to| {
        PlannedPass {
            label: label.clone(),
            dispatches: vec![PlannedDispatch {
                label,
                pipeline: p.clone(),
                bind: device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("sfumato glow"),
                    layout: &p.get_bind_group_layout(0),
                    entries: e,
                }),
                groups,
            }],
            copy_to,
        }
    };
    let copy = res.copy_view.as_ref();
    let mut passes = Vec::new();
    if res.key.tier == GlowTier::Classic {
        let copy = copy.ok_or_else(not_prepared)?;
        let size = std::mem::size_of::<ClassicParams>();
        let e = [
            entry(0, uniform(0, size)),
            entry(1, tv(&key.color)),
            entry(2, tv(copy)),
        ];
        passes.push(single(
            "copy".into(),
            &pipes[0],
            &e,
            workgroups_2d(w, h),
            None,
        ));
        let src = key.source.as_ref().unwrap_or(copy);
        let mut e = vec![
            entry(0, uniform(0, size)),
            entry(1, tv(copy)),
            entry(2, tv(src)),
            entry(4, tv(&key.color)),
        ];
        if !key.features.manual_bilinear {
            e.push(entry(3, wgpu::BindingResource::Sampler(sampler)));
        }
        passes.push(single(
            "blur".into(),
            &pipes[1],
            &e,
            workgroups_2d(w, h),
            None,
        ));
        return Ok(passes);
    }
    let levels = &res.key.levels;
    let n = levels.len();
    let staged = res.key.rg_staging;
    let factor = res.key.factor;
    let d = |k: usize| -> Result<&wgpu::TextureView> {
        res.down
            .get(k)
            .and_then(Option::as_ref)
            .map(|t| &t.1)
            .ok_or_else(not_prepared)
    };
    // U_k (the last level's is its D)
    let u = |k: usize| -> Result<&wgpu::TextureView> {
        match res.up.get(k).and_then(Option::as_ref) {
            Some(t) => Ok(&t.1),
            None if k + 1 == n => d(k),
            None => Err(not_prepared()),
        }
    };
    // the binding a mip-writing dispatch stores into: the view, or the staging buffer
    let out = |view, level0_up: bool| out_binding(res.staging.as_ref(), staged && !level0_up, view);
    let in_place = key.features.in_place;
    let copy = if in_place {
        None
    } else {
        Some(copy.ok_or_else(not_prepared)?)
    };
    let source = key.source.as_ref().unwrap_or(&key.color);
    let psize = std::mem::size_of::<BloomParams>();
    for (i, (&step, pipe)) in steps.iter().zip(pipes).enumerate() {
        let mut e = vec![entry(0, uniform(i as u64, psize))];
        let mut copy_to = None;
        match step {
            Step::Down1 => {
                e.extend([entry(1, out(d(0)?, false)?), entry(2, tv(source))]);
                if let Some(c) = copy {
                    e.push(entry(4, tv(c)));
                    if key.source.is_some() {
                        e.push(entry(3, tv(&key.color)));
                    }
                }
                // textureGather or bilinear samples of the source (FIRST_BOX with a threshold
                // loads its texels)
                let f = key.features;
                if !(f.manual_bilinear || f.first_box && f.threshold) {
                    e.push(samp());
                }
                copy_to = staged.then_some((false, 0));
            }
            Step::Down(k) => {
                e.extend([
                    entry(1, out(d(k)?, false)?),
                    entry(2, tv(d(k - 1)?)),
                    samp(),
                ]);
                copy_to = staged.then_some((false, k));
            }
            Step::DownPair(k) => e.extend([
                entry(1, tv(d(k)?)),
                entry(7, tv(d(k + 1)?)),
                entry(2, tv(d(k - 1)?)),
                samp(),
            ]),
            Step::Tail(k) => e.extend([entry(1, tv(u(k)?)), entry(2, tv(d(k - 1)?)), samp()]),
            Step::Up(k) => {
                e.extend([
                    entry(1, out(u(k)?, k == 0)?),
                    entry(2, tv(u(k + 1)?)),
                    samp(),
                    entry(6, tv(d(k)?)),
                ]);
                copy_to = (staged && k > 0).then_some((true, k));
            }
            Step::UpChain(k, m) => {
                e.extend([
                    entry(1, tv(u(k)?)),
                    entry(2, tv(u(k + m)?)),
                    samp(),
                    entry(6, tv(d(k)?)),
                ]);
                // D_{k+1}..D_{k+m−1} at bindings 8, 9
                for j in 1..m {
                    e.push(entry(7 + j as u32, tv(d(k + j)?)));
                }
            }
            Step::Composite => {
                // tent(U_0) (D_0 with one level) onto the color
                let src = if n > 1 { u(0)? } else { d(0)? };
                e.extend([entry(2, tv(src)), entry(4, tv(&key.color)), samp()]);
                if let Some(c) = copy {
                    e.push(entry(3, tv(c)));
                }
            }
        }
        let groups = plan::bloom_groups(step, levels, [w, h], factor);
        passes.push(single(step.label(), pipe, &e, groups, copy_to));
    }
    if !staged {
        // every dispatch in one compute pass; staged: one pass per dispatch (a staging copy
        // follows each level)
        let dispatches = passes.drain(..).flat_map(|p| p.dispatches).collect();
        passes.push(PlannedPass {
            label: "bloom".into(),
            dispatches,
            copy_to: None,
        });
    }
    Ok(passes)
}

/// The binding a mip-writing dispatch stores into: `view`, or the Rg11b10 staging buffer.
fn out_binding<'a>(
    staging: Option<&'a wgpu::Buffer>,
    staged: bool,
    view: &'a wgpu::TextureView,
) -> Result<wgpu::BindingResource<'a>> {
    match (staging, staged) {
        (Some(b), true) => Ok(b.as_entire_binding()),
        (None, true) => Err(not_prepared()),
        (_, false) => Ok(wgpu::BindingResource::TextureView(view)),
    }
}

pub(super) fn not_prepared() -> Error {
    Error::NotPrepared { node: "glow" }
}
