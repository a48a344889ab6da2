//! The flash's error-against-time rows (`effect=flash`): Classic and Bolt with 1, 8 and 64
//! beams (the volume noise the node ships with, and ALU noise), and the noise-volume size.
//! Each row's reference is the f64 image ([`super::reference::image`], analytic noise) of the
//! same beams; the row's floor is one read + write of the touched tiles' pixels.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::Vec3;
use sfumato::effects::flash::{touched_tiles, Flash, FlashBeam, FlashNode, FlashTier, TILE};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::noise::{NoiseFormat, NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;

use super::reference::{self, Frame};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{par_image, time_nodes, BenchCase, BenchConfig};

/// The bench beams: one beam covering about a tenth of a 16:9 frame (width 0.5 across 3.2
/// units at distance 4), or `n` smaller beams (length 1, width 0.12) on a grid of rows at
/// depths from −1 to 1.
pub fn bench_beams(n: usize) -> Vec<FlashBeam> {
    if n == 1 {
        return vec![FlashBeam {
            width: 0.5,
            ..FlashBeam::new(Vec3::new(-1.6, 0.0, 0.0), Vec3::new(1.6, 0.1, 0.0))
        }];
    }
    let cols = (n as f32).sqrt().ceil() as usize;
    (0..n)
        .map(|i| {
            let (c, r) = ((i % cols) as f32, (i / cols) as f32);
            let rows = n.div_ceil(cols) as f32;
            let x = -3.0 + 6.0 * (c + 0.5) / cols as f32;
            let y = -1.8 + 3.6 * (r + 0.5) / rows;
            let z = -1.0 + 2.0 * ((i * 7) % n) as f32 / n as f32;
            FlashBeam {
                width: 0.12,
                seed: i as u32,
                ..FlashBeam::new(
                    Vec3::new(x - 0.5, y - 0.1, z),
                    Vec3::new(x + 0.5, y + 0.1, z),
                )
            }
        })
        .collect()
}

/// Runs the sweep.
///
/// # Errors
/// Node, profiler and device errors.
pub fn run(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let mut frame = Frame::new(cfg.width, cfg.height, true, false);
    frame.view.time = 2.5;
    let mut composer = ShaderComposer::new()?;
    let counts: &[usize] = if cfg.quick { &[1, 8] } else { &[1, 8, 64] };
    let mut refs: BTreeMap<(u8, usize), Arc<Vec<[f64; 4]>>> = BTreeMap::new();
    let mut reference_of = |tier: FlashTier, p: &Flash, beams: &[FlashBeam]| {
        let key = (tier as u8, beams.len());
        refs.entry(key)
            .or_insert_with(|| {
                let f = &frame;
                Arc::new(par_image(f.width, f.height, |x, y| {
                    let l = reference::pixel(p, beams, f, x, y);
                    [l[0].min(65504.0), l[1].min(65504.0), l[2].min(65504.0), 1.0]
                }))
            })
            .clone()
    };
    let default_volume = Flash::ARC.volume;
    let mut rows: Vec<(Flash, usize, String, String, bool)> = Vec::new();
    for (tier, base) in [
        (FlashTier::Classic, Flash::CLASSIC),
        (FlashTier::Bolt, Flash::ARC),
    ] {
        for &n in counts {
            let scene = format!("{} beams", n);
            rows.push((
                base,
                n,
                format!("{}_beams", tier.name()),
                scene.clone(),
                tier == FlashTier::Bolt && n == 1,
            ));
            let alu = Flash {
                noise: NoiseSource::Alu,
                ..base
            };
            rows.push((alu, n, format!("{}_alu_beams", tier.name()), scene, false));
        }
    }
    let sizes: &[u32] = if cfg.quick {
        &[32, 64]
    } else {
        &[16, 32, 64, 128]
    };
    for &s in sizes {
        let p = Flash {
            volume: NoiseVolumeDesc {
                size: s,
                format: NoiseFormat::R8Unorm,
            },
            ..Flash::ARC
        };
        rows.push((p, 8, format!("bolt_volume_r8_{s}"), "8 beams".into(), false));
    }
    let black = vec![[0.0, 0.0, 0.0, 1.0]; (cfg.width * cfg.height) as usize];
    let target = super::target(ctx, &mut composer, &frame, wgpu::TextureFormat::Rgba16Float)?;
    for (p, n, knob, scene, is_default) in rows {
        let beams = bench_beams(n);
        let reference = reference_of(
            p.tier,
            &Flash {
                noise: NoiseSource::Alu,
                ..p
            },
            &beams,
        );
        let volume = match p.volume_request() {
            Some(d) => Some(Arc::new(NoiseVolume::new(
                &ctx.device,
                &ctx.queue,
                &mut composer,
                d,
            )?)),
            None => None,
        };
        let node = FlashNode::new(p, &beams, volume)?;
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
        // timing adds light frame after frame; the kept output is one frame over black
        target.upload(&ctx.queue, &black);
        let timing = time_nodes(ctx, &mut composer, &mut nodes, &target, &frame.view, cfg)?;
        target.upload(&ctx.queue, &black);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let mut cx = PrepareContext {
            device: &ctx.device,
            queue: &ctx.queue,
            composer: &mut composer,
            view: &frame.view,
        };
        run_nodes(&mut nodes, &mut cx, &mut enc, &target.targets()?)?;
        ctx.queue.submit([enc.finish()]);
        let output = target.read(&ctx.device, &ctx.queue)?;
        let pixels =
            u64::from(nodes[0].stats().passes_per_frame.min(1)) * covered(&frame, &p, &beams);
        emit(BenchCase {
            effect: "flash",
            knob,
            value: if p.noise == NoiseSource::Alu {
                format!("{n}")
            } else {
                format!("{n}_vol{}", p.volume.size)
            },
            is_default: is_default && p.volume == default_volume,
            scene,
            output,
            reference,
            channels: 3,
            timing,
            scope: "flash".into(),
            floor_bytes: 2 * 8 * pixels,
        });
    }
    ctx.check_errors()?;
    Ok(())
}

/// Pixels of the touched tiles (what the node reads and writes).
fn covered(frame: &Frame, p: &Flash, beams: &[FlashBeam]) -> u64 {
    let tiles = touched_tiles(beams, p, &frame.view, frame.width, frame.height).unwrap_or(0);
    u64::from(TILE * TILE) * tiles as u64
}
