//! The fog's error-against-time sweep (bench rows `effect=fog`).
//!
//! Scene: the synthetic night street ([`SyntheticFrame::street`]) at the configured size with
//! standard depth (sky at the far plane), color quantized to f16 as the host target stores it,
//! and [`street_lights`] (1, 4, 64 lights). The node writes color in place, so every frame first
//! copies the pristine scene color into the target (outside the `fog` scope).
//!
//! Knobs (`knob` = value):
//! - `classic_lights` = 1 / 4 / 64 and `integrated_lights` = 1 / 4 / 64: both judged against
//!   the f64 closed-form integral (Integrated) on the CPU, so the Classic rows show how far the
//!   seed's approximation is from the integral.
//! - `marched_steps_l1`, `marched_steps_l4`, `marched_steps_l64` = 8 / 16 / 32 / 64 / 128
//!   ([`Fog::MARCHED`]: its 64³ R8 volume, jitter on, half resolution): judged against a
//!   brute-force GPU march of the same medium at full resolution with ALU noise,
//!   [`REFERENCE_STEPS`] steps, no jitter.
//! - `marched_reference_l<n>` = [`REFERENCE_STEPS`]/2: the brute force at half its steps against
//!   itself — its convergence (must be below the errors of the rows it judges); timed over 3
//!   frames only.
//! - `marched_volume_size` = 32 / 64 / 128 / 256 (R8, 32 steps, 4 lights) and `marched_noise_alu`
//!   = 32 (ALU noise, the exact function, 32 steps, 4 lights).
//! - `marched_resolution_l1`, `marched_resolution_l4` = full / half (32 steps, 64³ volume,
//!   jitter on, 1 / 4 lights): [`MarchResolution::Full`] against [`MarchResolution::Half`],
//!   both judged against the full-resolution brute force, so the rows show what the
//!   half-resolution march and its depth-aware upsample cost in error and save in time.
//! - `integrated_copy` = 4: Integrated with 4 lights on the copy path (the host color not
//!   `read_write`: a compute copy into the node's scratch texture first), against the same
//!   reference as `integrated_lights` = 4.
//!
//! Every other row runs where the target declares its color `read_write` when the device
//! allows it (in place, no copy). `floor_bytes` = read color + read depth + write color
//! (8 + 4 + 8 bytes per pixel); the row time is scope `fog`: the pass `fog/<tier>` (at half resolution
//! the march and the composite are two dispatches of it), plus `fog/copy` on the copy path.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::DVec3;

use super::reference;
use super::synthetic::{street_lights, write_depth, Projection, SyntheticFrame};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::offscreen::Offscreen;
use crate::harness::timing::{FrameTimer, TimingStats};
use crate::readback::{f16_to_f32, f32_to_f16};
use sfumato::effects::fog::FogNode;
use sfumato::effects::fog::{Fog, FogLight, FogTier, MarchResolution};
use sfumato::node::{check_inputs, EffectNode, PrepareContext};
use sfumato::noise::{NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;

/// Steps of the brute-force Marched reference (full sweep; quick: 256).
pub const REFERENCE_STEPS: u32 = 2048;

/// An output image and its GPU times per scope.
type Timed = (Vec<[f32; 4]>, BTreeMap<String, TimingStats>);

struct Bench<'a> {
    ctx: &'a HeadlessContext,
    cfg: &'a BenchConfig,
    frame: SyntheticFrame,
    src: Offscreen,
    target: Offscreen,
    /// Rgba32Float pair for the brute-force references (no f16 rounding in the reference).
    src32: Offscreen,
    target32: Offscreen,
    composer: ShaderComposer,
    floor_bytes: u64,
}

impl Bench<'_> {
    /// Runs `node` for warmup + frames (copying the scene in before each) and reads the result;
    /// `in_place`: the targets declare the color `read_write` where the device allows it.
    fn time(
        &mut self,
        node: &mut FogNode,
        warmup: u32,
        frames: u32,
        f32_target: bool,
        in_place: bool,
    ) -> Result<Timed> {
        let ctx = self.ctx;
        let (src, target) = if f32_target {
            (&self.src32, &self.target32)
        } else {
            (&self.src, &self.target)
        };
        let mut timer = FrameTimer::new(&ctx.device, warmup, frames)?;
        for i in 0..timer.total() {
            // restore the scene before the node's scope (its begin timestamp is written at the
            // bottom of the pipe, after the copy); frames stay pipelined
            let mut restore = ctx.device.create_command_encoder(&Default::default());
            restore.copy_texture_to_texture(
                src.color.as_image_copy(),
                target.color.as_image_copy(),
                src.color.size(),
            );
            ctx.queue.submit([restore.finish()]);
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            timer.keep_warm(ctx, &mut enc, target)?;
            {
                let rw = in_place && target.read_write;
                let targets = timer.attach(i, target.targets()?.with_color_read_write(rw));
                check_inputs(node.label(), node.inputs(), &targets)?;
                let mut cx = PrepareContext {
                    device: &ctx.device,
                    queue: &ctx.queue,
                    composer: &mut self.composer,
                    view: &self.frame.view,
                };
                node.prepare(&mut cx, &targets)?;
                let q = timer.profiler(i).begin_query(node.label(), &mut enc);
                let r = node.encode(&mut enc, &targets.with_parent_scope(&q));
                timer.profiler(i).end_query(&mut enc, q);
                r?;
            }
            timer.submit(i, &ctx.device, &ctx.queue, enc)?;
        }
        let stats = timer.finish(&ctx.device, &ctx.queue)?;
        ctx.check_errors()?;
        Ok((target.read(&ctx.device, &ctx.queue)?, stats))
    }

    #[allow(clippy::too_many_arguments)]
    fn row(
        &mut self,
        emit: &mut dyn FnMut(BenchCase),
        fog: Fog,
        lights: &[FogLight],
        volume: Option<Arc<NoiseVolume>>,
        knob: String,
        value: String,
        is_default: bool,
        reference: &Arc<Vec<[f64; 4]>>,
    ) -> Result<()> {
        let mut node = FogNode::new(fog, lights, volume)?;
        // the brute-force convergence rows are about error, not time: few frames
        let (warmup, frames) = if knob.starts_with("marched_reference") {
            (1, 3.min(self.cfg.frames))
        } else {
            (self.cfg.warmup, self.cfg.frames)
        };
        let in_place = !knob.ends_with("_copy");
        let (output, timing) = self.time(&mut node, warmup, frames, false, in_place)?;
        emit(BenchCase {
            effect: "fog",
            scene: format!("{} lights", lights.len()),
            knob,
            value,
            is_default,
            output,
            reference: reference.clone(),
            channels: 3,
            timing,
            scope: "fog".into(),
            floor_bytes: self.floor_bytes,
        });
        Ok(())
    }

    fn volume(&mut self, size: u32) -> Result<Arc<NoiseVolume>> {
        // the fog's own request at another size (R8: the fog reads channel r)
        let desc = NoiseVolumeDesc {
            size,
            ..Fog::MARCHED.volume
        };
        Ok(Arc::new(NoiseVolume::new(
            &self.ctx.device,
            &self.ctx.queue,
            &mut self.composer,
            desc,
        )?))
    }
}

/// Runs the sweep (see the module docs for the rows).
///
/// # Errors
/// Node, profiler and device errors.
pub fn run(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let (w, h) = (cfg.width, cfg.height);
    let mut frame = SyntheticFrame::street(w, h, DVec3::ZERO, Projection::Standard);
    // the reference reads what the Rgba16Float target holds
    for p in &mut frame.color {
        *p = p.map(|c| f16_to_f32(f32_to_f16(c)));
    }
    let format = wgpu::TextureFormat::Rgba16Float;
    let src = Offscreen::new(&ctx.device, w, h, format, false);
    src.upload(&ctx.queue, &frame.color);
    let target = Offscreen::new(&ctx.device, w, h, format, true);
    let f32_format = wgpu::TextureFormat::Rgba32Float;
    let src32 = Offscreen::new(&ctx.device, w, h, f32_format, false);
    src32.upload(&ctx.queue, &frame.color);
    let target32 = Offscreen::new(&ctx.device, w, h, f32_format, true);
    let mut composer = ShaderComposer::new()?;
    write_depth(ctx, &mut composer, &target, &frame.depth)?;
    write_depth(ctx, &mut composer, &target32, &frame.depth)?;
    let mut b = Bench {
        ctx,
        cfg,
        frame,
        src,
        target,
        src32,
        target32,
        composer,
        floor_bytes: u64::from(w) * u64::from(h) * (8 + 4 + 8),
    };
    let light_counts: &[usize] = if cfg.quick { &[1, 4] } else { &[1, 4, 64] };
    let steps: &[u32] = if cfg.quick {
        &[8, 32]
    } else {
        &[8, 16, 32, 64, 128]
    };
    let ref_steps = if cfg.quick { 256 } else { REFERENCE_STEPS };

    // Classic and Integrated against the f64 closed-form integral.
    for &n in light_counts {
        let lights = street_lights(n, DVec3::ZERO);
        let r = Arc::new(reference::image(
            &b.frame.input(),
            &Fog::INTEGRATED,
            &lights,
            1,
        ));
        for (tier, knob) in [
            (FogTier::Classic, "classic_lights"),
            (FogTier::Integrated, "integrated_lights"),
        ] {
            let fog = Fog {
                tier,
                ..Fog::INTEGRATED
            };
            let is_default = tier == FogTier::Integrated && n == 4;
            b.row(
                emit,
                fog,
                &lights,
                None,
                knob.into(),
                n.to_string(),
                is_default,
                &r,
            )?;
        }
        if n == 4 {
            b.row(
                emit,
                Fog::INTEGRATED,
                &lights,
                None,
                "integrated_copy".into(),
                n.to_string(),
                false,
                &r,
            )?;
        }
    }

    // Marched against the brute-force GPU march (ALU noise, no jitter).
    let default_size = Fog::MARCHED.volume.size;
    let vol_default = b.volume(default_size)?;
    let brute = Fog {
        noise_source: NoiseSource::Alu,
        jitter: false,
        steps: ref_steps,
        march_resolution: MarchResolution::Full,
        ..Fog::MARCHED
    };
    for &n in light_counts {
        let lights = street_lights(n, DVec3::ZERO);
        let mut node = FogNode::new(brute, &lights, None)?;
        let (r, _) = b.time(&mut node, 0, 1, true, true)?;
        let r = Arc::new(r.iter().map(|p| p.map(f64::from)).collect::<Vec<_>>());
        let half = Fog {
            steps: ref_steps / 2,
            ..brute
        };
        b.row(
            emit,
            half,
            &lights,
            None,
            format!("marched_reference_l{n}"),
            half.steps.to_string(),
            false,
            &r,
        )?;
        for &s in steps {
            let fog = Fog {
                steps: s,
                ..Fog::MARCHED
            };
            b.row(
                emit,
                fog,
                &lights,
                Some(vol_default.clone()),
                format!("marched_steps_l{n}"),
                s.to_string(),
                n == 4 && s == 32,
                &r,
            )?;
        }
        if n <= 4 {
            for res in [MarchResolution::Full, MarchResolution::Half] {
                let fog = Fog {
                    march_resolution: res,
                    ..Fog::MARCHED
                };
                b.row(
                    emit,
                    fog,
                    &lights,
                    Some(vol_default.clone()),
                    format!("marched_resolution_l{n}"),
                    res.name().into(),
                    n == 4 && res == Fog::MARCHED.march_resolution,
                    &r,
                )?;
            }
        }
        if n == 4 {
            let sizes: &[u32] = if cfg.quick {
                &[32, 128]
            } else {
                &[32, 64, 128, 256]
            };
            for &size in sizes {
                let vol = if size == default_size {
                    vol_default.clone()
                } else {
                    b.volume(size)?
                };
                let fog = Fog {
                    volume: vol.desc(),
                    ..Fog::MARCHED
                };
                b.row(
                    emit,
                    fog,
                    &lights,
                    Some(vol),
                    "marched_volume_size".into(),
                    size.to_string(),
                    size == default_size,
                    &r,
                )?;
            }
            let alu = Fog {
                noise_source: NoiseSource::Alu,
                ..Fog::MARCHED
            };
            b.row(
                emit,
                alu,
                &lights,
                None,
                "marched_noise_alu".into(),
                alu.steps.to_string(),
                false,
                &r,
            )?;
        }
    }
    Ok(())
}
