//! The glow error-against-time sweep (`effect=glow` rows) and its deterministic HDR scene.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::offscreen::Offscreen;
use crate::harness::timing::{FrameTimer, TimingStats};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

use super::reference::{bloom_levels, composite, glow_term};
use sfumato::effects::glow::GlowNode;
use sfumato::effects::glow::{first_mip_factor, mip_sizes_max, Glow, GlowTier, MipFormat};

/// Rounds to the nearest f16 (what an Rgba16Float upload stores).
pub(crate) fn quantize_f16(v: f32) -> f32 {
    crate::readback::f16_to_f32(crate::readback::f32_to_f16(v))
}

/// The bench scene at `width × height`: a dark blue-grey background (0.02), three emissive disks
/// (values 50, 8 and 2 in warm/cool tints), a ring of value 20, and one single-pixel firefly of
/// 1e4. Sizes scale with the height; edges are anti-aliased over one pixel; values are rounded
/// to f16 (as uploaded). Alpha 1.
pub fn bench_scene(width: u32, height: u32) -> Vec<[f32; 4]> {
    let (w, h) = (f64::from(width), f64::from(height));
    let s = h.min(w);
    let disks = [
        (0.30 * w, 0.45 * h, 0.10 * s, [50.0, 38.0, 12.0]),
        (0.62 * w, 0.35 * h, 0.05 * s, [2.0, 6.0, 8.0]),
        (0.75 * w, 0.70 * h, 0.03 * s, [2.0, 1.2, 0.8]),
    ];
    let ring = (
        0.55 * w,
        0.72 * h,
        0.12 * s,
        0.012 * s + 1.0,
        [20.0, 12.0, 30.0],
    );
    let firefly = (
        (0.85 * w) as u32 % width.max(1),
        (0.20 * h) as u32 % height.max(1),
    );
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let mut c = [0.02, 0.02, 0.025];
            for (cx, cy, r, col) in disks {
                let d = ((px - cx).powi(2) + (py - cy).powi(2)).sqrt();
                let cov = (r - d + 0.5).clamp(0.0, 1.0);
                for (ck, v) in c.iter_mut().zip(col) {
                    *ck += cov * v;
                }
            }
            let d = ((px - ring.0).powi(2) + (py - ring.1).powi(2)).sqrt();
            let cov = (0.5 * ring.3 - (d - ring.2).abs() + 0.5).clamp(0.0, 1.0);
            for (ck, v) in c.iter_mut().zip(ring.4) {
                *ck += cov * v;
            }
            if (x, y) == firefly {
                c = [1e4, 1e4, 1e4];
            }
            out.push([
                quantize_f16(c[0] as f32),
                quantize_f16(c[1] as f32),
                quantize_f16(c[2] as f32),
                1.0,
            ]);
        }
    }
    out
}

/// What a row's reference depends on: (tier, taps or levels, radius bits, firefly guard,
/// first-level factor).
type RefKey = (u32, u32, u32, bool, u32);

/// RGBA16F bytes of `pixels`.
fn f16_bytes(pixels: &[[f32; 4]]) -> Vec<u8> {
    pixels
        .iter()
        .flat_map(|p| {
            p.iter()
                .flat_map(|&c| crate::readback::f32_to_f16(c).to_le_bytes())
        })
        .collect()
}

fn write_color(ctx: &HeadlessContext, target: &Offscreen, bytes: &[u8]) {
    ctx.queue.write_texture(
        target.color.as_image_copy(),
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(target.width * 8),
            rows_per_image: Some(target.height),
        },
        target.color.size(),
    );
}

/// Bench knob of the Rg11b10 rows that take the staging-buffer path on a device with Rg11b10
/// storage writes.
const STAGED_KNOB: &str = "bloom_mips_rg11b10_staged";

/// Times `glow` on the default path (the color is its own glow source): the scene is copied
/// from `scene` on the GPU before every frame (outside the timing scopes, no CPU upload that
/// would leave the GPU idle), then the node's passes are timed.
fn time_glow(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    (glow, rg_store): (Glow, bool),
    target: &Offscreen,
    scene: &Offscreen,
    cfg: &BenchConfig,
) -> Result<BTreeMap<String, TimingStats>> {
    let node = GlowNode::new(glow)?;
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
    let mut timer = FrameTimer::new(&ctx.device, cfg.warmup, cfg.frames)?;
    let view = View::default();
    for i in 0..timer.total() {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        // restore the scene, then the clock warmer (ordered after the copy through the target)
        enc.copy_texture_to_texture(
            scene.color.as_image_copy(),
            target.color.as_image_copy(),
            scene.color.size(),
        );
        timer.keep_warm(ctx, &mut enc, target)?;
        {
            let targets = timer.attach(i, target.targets()?.with_rg11b10_storage(rg_store));
            let mut cx = PrepareContext {
                device: &ctx.device,
                queue: &ctx.queue,
                composer,
                view: &view,
            };
            run_nodes(&mut nodes, &mut cx, &mut enc, &targets)?;
        }
        timer.submit(i, &ctx.device, &ctx.queue, enc)?;
    }
    let stats = timer.finish(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(stats)
}

/// The glow term measured alone: the node runs once over a black color with the scene as a
/// separate glow source, so the output is `intensity · glow` (the exact color pass-through would
/// otherwise hide the kernel's error behind the much larger color).
fn glow_only(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    (glow, rg_store): (Glow, bool),
    black: &Offscreen,
    black_bytes: &[u8],
    source: &Offscreen,
) -> Result<Vec<[f32; 4]>> {
    let node = GlowNode::new(glow)?.with_glow_source(Some(&source.color))?;
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
    write_color(ctx, black, black_bytes);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let view = View::default();
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer,
        view: &view,
    };
    let targets = black.targets()?.with_rg11b10_storage(rg_store);
    run_nodes(&mut nodes, &mut cx, &mut enc, &targets)?;
    ctx.queue.submit([enc.finish()]);
    let out = black.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(out)
}

/// Error-against-time sweep of the glow effect on [`bench_scene`] at `cfg.width × cfg.height`,
/// Rgba16Float target. Knobs: `classic_taps` (radius 8), `classic_radius` (13 taps),
/// `bloom_mips_rgba16f`, `bloom_mips_rg11b10` (the rest as [`Glow::NATURAL`]; quick: 5;
/// Rg11b10 stored directly where [`HeadlessContext::rg11b10_storage`]),
/// `bloom_mips_rg11b10_staged` = 3, 6 (quick: 6; the staging-buffer path, only on devices that
/// have the direct one), `bloom_firefly_guard` = `off` (the default otherwise), and, full sweep
/// only: `bloom_max_mip_dim` = `256`, `512` (6 levels under that first-level cap), `512_m4` (4
/// levels). The row time is the node scope `glow` (every pass and copy); the error is that of
/// the glow term alone against the f64 kernel (see `glow_only`). (The fusion and per-pass
/// variant rows, `bloom_fusion` and the `bloom_max_mip_dim` variants, were measured at commits
/// where those variants still build, the last being `85532a6`: BENCHMARKS.md.)
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_glow(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let (w, h) = (cfg.width, cfg.height);
    let scene = bench_scene(w, h);
    let scene_bytes = f16_bytes(&scene);
    let black_px = vec![[0.0, 0.0, 0.0, 1.0]; scene.len()];
    let black_bytes = f16_bytes(&black_px);
    let fmt = wgpu::TextureFormat::Rgba16Float;
    let target = Offscreen::new(&ctx.device, w, h, fmt, false);
    let black = Offscreen::new(&ctx.device, w, h, fmt, false);
    let source = Offscreen::new(&ctx.device, w, h, fmt, false);
    write_color(ctx, &source, &scene_bytes);

    let mut settings: Vec<(String, String, Glow)> = Vec::new();
    let classic = |taps: u32, radius: f32| Glow {
        taps,
        radius,
        ..Glow::CLASSIC
    };
    let bloom = |mips: u32, mip_format: MipFormat| Glow {
        mips,
        mip_format,
        ..Glow::NATURAL
    };
    let (taps, radii, mips): (&[u32], &[f32], &[u32]) = if cfg.quick {
        (&[13], &[], &[5])
    } else {
        (
            &[7, 13, 25, 49],
            &[4.0, 16.0, 32.0],
            &[1, 2, 3, 4, 5, 6, 7, 8],
        )
    };
    for &t in taps {
        settings.push(("classic_taps".into(), t.to_string(), classic(t, 8.0)));
    }
    for &r in radii {
        settings.push(("classic_radius".into(), r.to_string(), classic(13, r)));
    }
    for f in [MipFormat::Rgba16Float, MipFormat::Rg11b10Ufloat] {
        for &m in mips {
            settings.push((
                format!("bloom_mips_{}", f.name()),
                m.to_string(),
                bloom(m, f),
            ));
        }
    }
    if !cfg.quick {
        let g = Glow {
            firefly_guard: false,
            ..Glow::NATURAL
        };
        settings.push(("bloom_firefly_guard".into(), "off".into(), g));
        // 6 levels under a first level of at most 256 or 512 texels a side, and 4 under 512
        for (name, m, mips) in [("256", 256u32, 6), ("512", 512, 6), ("512_m4", 512, 4)] {
            let g = Glow {
                max_mip_dimension: Some(m),
                mips,
                ..Glow::NATURAL
            };
            settings.push(("bloom_max_mip_dim".into(), name.into(), g));
        }
    }
    // the Rg11b10 chain through its staging buffer (what devices without Rg11b10 storage
    // writes run; the `bloom_mips_rg11b10` rows store directly where the device can)
    if ctx.rg11b10_storage() {
        let staged: &[u32] = if cfg.quick { &[6] } else { &[3, 6] };
        for &m in staged {
            settings.push((
                STAGED_KNOB.into(),
                m.to_string(),
                bloom(m, MipFormat::Rg11b10Ufloat),
            ));
        }
    }

    // Bloom references share the per-level blurs (threshold 0 in every bloom row) of the default
    // first level (f = 2); rows whose `max_mip_dimension` reduces level 1 further get their own.
    let max_levels = settings
        .iter()
        .filter(|s| {
            s.2.tier == GlowTier::Bloom && first_mip_factor(w, h, s.2.max_mip_dimension) == 2
        })
        .map(|s| mip_sizes_max(w, h, s.2.mips, s.2.max_mip_dimension).len())
        .max()
        .unwrap_or(0);
    // Karis reference levels of a halved first level (the f = 2 rows; the default's
    // max_mip_dimension would reduce it further at this size) and linear ones (a guard-off
    // row at f = 2).
    let halved = Glow {
        max_mip_dimension: None,
        ..Glow::NATURAL
    };
    let levels = bloom_levels(&scene, w, h, &halved, max_levels);
    let mut linear_levels: Option<Vec<Vec<[f64; 3]>>> = None;
    let mut refs: BTreeMap<RefKey, Arc<Vec<[f64; 4]>>> = BTreeMap::new();

    let mut composer = ShaderComposer::new()?;
    for (knob, value, glow) in settings {
        let factor = first_mip_factor(w, h, glow.max_mip_dimension);
        let rkey = match glow.tier {
            GlowTier::Classic => (0, glow.taps, glow.radius.to_bits(), false, 0),
            GlowTier::Bloom => (
                1,
                mip_sizes_max(w, h, glow.mips, glow.max_mip_dimension).len() as u32,
                0,
                glow.firefly_guard,
                factor,
            ),
        };
        let reference = refs
            .entry(rkey)
            .or_insert_with(|| {
                let term = match glow.tier {
                    GlowTier::Classic => glow_term(&scene, w, h, &glow),
                    GlowTier::Bloom if factor > 2 => glow_term(&scene, w, h, &glow),
                    GlowTier::Bloom => {
                        let n = rkey.1 as usize;
                        let set = if glow.firefly_guard {
                            &levels
                        } else {
                            linear_levels.get_or_insert_with(|| {
                                let g = Glow {
                                    max_mip_dimension: None,
                                    ..glow
                                };
                                bloom_levels(&scene, w, h, &g, n)
                            })
                        };
                        let mut acc = vec![[0.0; 3]; scene.len()];
                        for l in &set[..n] {
                            for (a, v) in acc.iter_mut().zip(l) {
                                for c in 0..3 {
                                    a[c] += v[c] / n as f64;
                                }
                            }
                        }
                        acc
                    }
                };
                Arc::new(composite(&black_px, &term, &glow))
            })
            .clone();
        // Rg11b10 storage writes where the device has them, but not in the staged rows
        let config = (glow, ctx.rg11b10_storage() && knob != STAGED_KNOB);
        let is_default = glow == Glow::default();
        let timing = time_glow(ctx, &mut composer, config, &target, &source, cfg)?;
        let output = glow_only(ctx, &mut composer, config, &black, &black_bytes, &source)?;
        emit(BenchCase {
            effect: "glow",
            scene: "bench scene".into(),
            knob,
            value,
            is_default,
            output,
            reference,
            channels: 3,
            timing,
            scope: "glow".into(),
            floor_bytes: 2 * u64::from(w) * u64::from(h) * 8,
        });
    }
    Ok(())
}
