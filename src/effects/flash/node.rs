//! The flash node: realises a plan (`plan.rs`) — the pipeline by typed key, the uploads of the
//! uniform, the beams, the touched tiles and their beam lists, the bind group — and records
//! one compute dispatch over the touched tiles only, preceded by a copy of the host color
//! where it cannot be bound `read_write`. With no beam on screen it records nothing.

use std::sync::Arc;

use super::bindings::{bind_group, BindKey, BindResources, Grow};
use super::gpu::{BeamGpu, FlashUniform, TileGpu};
use super::plan::{self, Binning, FlashPipelineKey};
use super::settings::{validate_beams, Flash, FlashBeam};
use crate::error::{Error, Result};
use crate::node::{compute_pass, EffectNode, FrameTargets, NodeStats, PrepareContext, Slot};
use crate::noise::NoiseVolume;

const LABEL: &str = "flash";

pub(super) fn missing(slot: Slot) -> Error {
    Error::MissingInput { node: LABEL, slot }
}

/// What `prepare` decided for this frame.
struct Prepared {
    key: FlashPipelineKey,
    tiles: u32,
    width: u32,
    height: u32,
    in_place: bool,
}

/// The electric flash node (see the module docs of [`crate::effects::flash`] for the formulas
/// and the tiling).
///
/// Reads [`Slot::HdrColor`] and [`Slot::Depth`] (+ [`Slot::NoiseVolume`] with
/// [`crate::noise::NoiseSource::Volume`]), writes [`Slot::HdrColor`]: adds the beams' light
/// to the pixels of the tiles they touch; pixels of other tiles are not written. The color
/// must be `Rgba16Float` or `Rgba32Float`; depth a `Depth32Float` view (sample 0 of a
/// multisampled one is read).
///
/// Per frame, when at least one beam touches the screen: where
/// [`FrameTargets::color_read_write`] is false a compute copy of the color into a node-owned
/// scratch texture (full screen), then one compute pass `flash/<tier>` with one dispatch of one
/// 16×16 workgroup per touched tile. With no beam, or none on screen, nothing is recorded.
pub struct FlashNode {
    params: Flash,
    beams: Vec<FlashBeam>,
    volume: Option<Arc<NoiseVolume>>,
    pipeline: Option<(FlashPipelineKey, wgpu::ComputePipeline)>,
    uniform: Option<wgpu::Buffer>,
    beam_buf: Grow,
    tile_buf: Grow,
    index_buf: Grow,
    binning: Binning,
    scratch: Option<(wgpu::Texture, wgpu::TextureView)>,
    copy: crate::fullscreen::CopyPass,
    generation: u64,
    bind: crate::bind_cache::BindCache<BindKey, wgpu::BindGroup>,
    prepared: Option<Prepared>,
}

impl FlashNode {
    /// Creates the node with `beams` (at most [`super::MAX_BEAMS`]). Nothing is allocated on
    /// the GPU until the first `prepare`. [`crate::noise::NoiseSource::Volume`] needs `volume`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid settings or beams, [`Error::MissingInput`] when
    /// the volume is needed but not given.
    pub fn new(
        params: Flash,
        beams: &[FlashBeam],
        volume: Option<Arc<NoiseVolume>>,
    ) -> Result<Self> {
        params.validate()?;
        validate_beams(beams)?;
        let volume = match params.volume_request() {
            None => None,
            Some(_) => Some(volume.ok_or(missing(Slot::NoiseVolume))?),
        };
        Ok(Self {
            params,
            beams: beams.to_vec(),
            volume,
            pipeline: None,
            uniform: None,
            beam_buf: Grow::default(),
            tile_buf: Grow::default(),
            index_buf: Grow::default(),
            binning: Binning::default(),
            scratch: None,
            copy: crate::fullscreen::CopyPass::new(),
            generation: 0,
            bind: Default::default(),
            prepared: None,
        })
    }

    /// Current settings.
    pub fn params(&self) -> &Flash {
        &self.params
    }

    /// Current beams.
    pub fn beams(&self) -> &[FlashBeam] {
        &self.beams
    }

    /// Replaces the settings (any change, except one that needs a volume the node lacks).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`], or [`Error::MissingInput`] for a volume this node has not.
    pub fn set_params(&mut self, params: Flash) -> Result<()> {
        params.validate()?;
        if params.volume_request().is_some() && self.volume.is_none() {
            return Err(missing(Slot::NoiseVolume));
        }
        self.params = params;
        Ok(())
    }

    /// Replaces the beams (uploaded on the next `prepare`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for more than [`super::MAX_BEAMS`] or an invalid beam.
    pub fn set_beams(&mut self, beams: &[FlashBeam]) -> Result<()> {
        validate_beams(beams)?;
        self.beams.clear();
        self.beams.extend_from_slice(beams);
        Ok(())
    }

    /// Touched tiles of the last `prepare` (0: nothing is recorded).
    pub fn touched_tiles(&self) -> u32 {
        self.prepared.as_ref().map_or(0, |p| p.tiles)
    }

    /// How many times `prepare` has built bind groups (diagnostics).
    pub fn bind_group_builds(&self) -> u64 {
        self.bind.builds()
    }

    fn reads_volume(&self) -> bool {
        self.params.volume_request().is_some()
    }
}

const INPUTS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const INPUTS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

impl EffectNode for FlashNode {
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
        self.prepared = None;
        let format = targets.color_format();
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let in_place = targets.color_read_write();
        let depth_ms = depth.texture().sample_count() > 1;
        let key = plan::key(&self.params, format, in_place, depth_ms)?;
        let (width, height) = (targets.width(), targets.height());
        plan::bin(
            &self.beams,
            &self.params,
            cx.view,
            width,
            height,
            &mut self.binning,
        )?;
        let tiles = self.binning.tiles.len() as u32;
        if tiles == 0 {
            // nothing on screen: nothing created, uploaded or recorded
            self.prepared = Some(Prepared {
                key,
                tiles,
                width,
                height,
                in_place,
            });
            return Ok(());
        }
        let device = cx.device;
        if self.pipeline.as_ref().is_none_or(|(k, _)| *k != key) {
            let pipe = cx.composer.pipeline(
                device,
                plan::SHADER.0,
                plan::SHADER.1,
                &key.defs(),
                key.entry_point(),
            )?;
            self.pipeline = Some((key, pipe));
            self.generation += 1;
        }
        let u = plan::uniform(&self.params, cx.view, width, height, tiles);
        let uniform = self.uniform.get_or_insert_with(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sfumato flash params"),
                size: std::mem::size_of::<FlashUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        cx.queue.write_buffer(uniform, 0, bytemuck::bytes_of(&u));
        let b = &self.binning;
        let sizes = [
            std::mem::size_of_val(b.beams.as_slice()),
            std::mem::size_of_val(b.tiles.as_slice()),
            std::mem::size_of_val(b.indices.as_slice()),
        ]
        .map(|s| s as u64);
        let mut grew = self
            .beam_buf
            .ensure(device, "sfumato flash beams", sizes[0]);
        grew |= self
            .tile_buf
            .ensure(device, "sfumato flash tiles", sizes[1]);
        grew |= self
            .index_buf
            .ensure(device, "sfumato flash indices", sizes[2]);
        if grew {
            self.generation += 1;
        }
        let (Some(bb), Some(tb), Some(ib)) = (
            &self.beam_buf.buffer,
            &self.tile_buf.buffer,
            &self.index_buf.buffer,
        ) else {
            return Err(missing(Slot::HdrColor));
        };
        cx.queue
            .write_buffer(bb, 0, bytemuck::cast_slice::<BeamGpu, u8>(&b.beams));
        cx.queue
            .write_buffer(tb, 0, bytemuck::cast_slice::<TileGpu, u8>(&b.tiles));
        cx.queue
            .write_buffer(ib, 0, bytemuck::cast_slice::<u32, u8>(&b.indices));

        // scratch copy of the color: only where it cannot be read and written in place
        if in_place {
            if self.scratch.take().is_some() {
                self.copy = crate::fullscreen::CopyPass::new();
                self.generation += 1;
            }
        } else {
            let fits = self.scratch.as_ref().is_some_and(|(t, _)| {
                (t.width(), t.height(), t.format()) == (width, height, format)
            });
            if !fits {
                let usage =
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
                let size = [width, height];
                self.scratch = Some(crate::node::texture_2d(
                    device,
                    "sfumato flash scratch",
                    size,
                    format,
                    usage,
                ));
                self.generation += 1;
            }
            if let Some((_, view)) = &self.scratch {
                self.copy
                    .prepare(device, cx.composer, targets.color(), view, format)?;
            }
        }

        let bind_key = BindKey {
            color: targets.color().clone(),
            depth: depth.clone(),
            key,
            generation: self.generation,
        };
        let (pipeline, scratch, volume) = (&self.pipeline, &self.scratch, &self.volume);
        self.bind.get_or_try_insert(bind_key, |k| {
            let (_, pipe) = pipeline.as_ref().ok_or(missing(Slot::HdrColor))?;
            let res = BindResources {
                uniform,
                beams: bb,
                tiles: tb,
                indices: ib,
                scratch: scratch.as_ref().map(|(_, v)| v),
                volume: volume.as_deref(),
            };
            bind_group(device, pipe, k, &res)
        })?;
        self.prepared = Some(Prepared {
            key,
            tiles,
            width,
            height,
            in_place,
        });
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let p = self
            .prepared
            .as_ref()
            .ok_or(Error::NotPrepared { node: LABEL })?;
        if (p.width, p.height) != (targets.width(), targets.height())
            || p.in_place != targets.color_read_write()
        {
            return Err(Error::TargetsChanged {
                node: LABEL,
                what: "size or read_write",
            });
        }
        if p.tiles == 0 {
            return Ok(());
        }
        let depth = targets.depth().ok_or_else(|| missing(Slot::Depth))?;
        let bind = self
            .bind
            .get(&BindKey {
                color: targets.color().clone(),
                depth: depth.clone(),
                key: p.key,
                generation: self.generation,
            })
            .ok_or(Error::TargetsChanged {
                node: LABEL,
                what: "color or depth view",
            })?;
        let (_, pipe) = self
            .pipeline
            .as_ref()
            .ok_or(Error::NotPrepared { node: LABEL })?;
        if !p.in_place {
            self.copy
                .encode(encoder, targets, "copy", p.width, p.height);
        }
        let [x, y, z] = plan::dispatch(p.tiles);
        compute_pass(encoder, targets, self.params.tier.name(), |pass| {
            pass.set_pipeline(pipe);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(x, y, z);
        });
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let tex = self.scratch.as_ref().map_or(0, |(t, _)| {
            let bpp = t.format().block_copy_size(None).unwrap_or(16);
            u64::from(t.width()) * u64::from(t.height()) * u64::from(bpp)
        });
        let recorded = self.prepared.as_ref().map_or(0, |p| {
            if p.tiles == 0 {
                0
            } else {
                1 + u32::from(!p.in_place)
            }
        });
        NodeStats {
            pipelines: usize::from(self.pipeline.is_some()) + self.copy.pipelines(),
            gpu_bytes: self.uniform.as_ref().map_or(0, |b| b.size())
                + self.beam_buf.size()
                + self.tile_buf.size()
                + self.index_buf.size()
                + tex,
            passes_per_frame: recorded,
            noise_volume: self.volume.is_some() && self.reads_volume(),
        }
    }
}
