//! The sky's error-against-time sweep (bench rows `effect=sky`).
//!
//! Scene: a camera 20 m up looking 15° above the horizon toward the sun's azimuth with a 60°
//! vertical field of view, every pixel background (the full sky view: the worst case). Times
//! are of the configured size (1920×1080 by default); the error of each row is measured on a
//! 32×18 render of the same view against the f64 reference ([`reference`](mod@super::reference), [`BENCH_QUALITY`];
//! the brute-force multiple scattering is too slow for 2 million pixels), both nearest-upscaled
//! to the bench size for the CSV contract, so it is the error of the method at that knob, not
//! of the bench's resolution.
//!
//! Knobs (`knob` = value):
//! - `tier` = classic / atmospheric (Classic against its own f64 formula with analytic noise;
//!   Atmospheric = [`Sky::SCATTERED`], the default);
//! - `lut_size` = small (128×32, 16, 96×54, 16 steps) / default (256×64, 32, 192×108, 32) /
//!   large (512×128, 64, 384×216, 64), clear sky. The LUTs are computed once, in the warm-up
//!   (nothing changes between the timed frames), so these rows time the sky pass reading LUTs
//!   of that size; a per-frame LUT refresh timing is not in this sweep yet;
//! - `cloud_light_samples` = 0 / 2 / 4 / 8;
//! - `noise_volume` = 32_rgba8 / 64_rgba8 / 128_rgba8 / 128_rgba16f (and `noise_alu`): the
//!   volume's error against analytic noise shows in the cloud error;
//! - `cubemap` = 64 / 128 / 256 per face (always on, every frame, scope `sky/cubemap`).
//!
//! `floor_bytes` = read depth + write colour (4 + 8 bytes per pixel).

use std::sync::Arc;

use glam::Vec3;

use super::reference::{self, Quality};
use super::{camera, far_depth};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{time_nodes, BenchCase, BenchConfig};
use crate::harness::Offscreen;
use sfumato::effects::sky::{CubemapSettings, LutSizes, Sky, SkyNode};
use sfumato::noise::{NoiseFormat, NoiseSource, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::{EffectNode, View};

/// The reference quality of the bench's error images.
pub const BENCH_QUALITY: Quality = Quality {
    view_steps: 48,
    light_steps: 24,
    ms_dirs: 6,
    ms_steps: 12,
    ms_grid: 8,
};

fn view(size: [u32; 2]) -> View {
    let f = Vec3::new(0.0, 0.27, -1.0);
    camera(f, 1.05, size, false, 20.0)
}

fn run_row(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    composer: &mut ShaderComposer,
    sky: Sky,
    (knob, value, is_default): (&str, &str, bool),
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let (w, h) = (cfg.width, cfg.height);
    let v = view([w, h]);
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, true);
    target.write_depth(
        &ctx.device,
        &ctx.queue,
        composer,
        &vec![far_depth(&v); (w * h) as usize],
    )?;
    let volume = super::volume_for(ctx, composer, &sky)?;
    let node = SkyNode::new(sky, volume.clone())?;
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
    let timing = time_nodes(ctx, composer, &mut nodes, &target, &v, cfg)?;
    // the error image: the same view at 32×18
    let small = view([32, 18]);
    let frame = super::SkyFrame::all_sky(small);
    let out = super::render(ctx, composer, &sky, &frame, false)?.pixels;
    let px: Vec<(u32, u32)> = (0..18).flat_map(|y| (0..32).map(move |x| (x, y))).collect();
    let reference = reference::pixels(&sky, &small, &px, BENCH_QUALITY);
    // the CSV contract compares images of the bench size: both are nearest-upscaled, which
    // keeps the relative RMSE, max error and FLIP of the 32×18 images (each pixel repeated)
    let up = |x: u32, y: u32| ((y * 18 / h).min(17) * 32 + (x * 32 / w).min(31)) as usize;
    let out: Vec<[f32; 4]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| out[up(x, y)])
        .collect();
    let reference: Vec<[f64; 4]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| reference[up(x, y)])
        .collect();
    emit(BenchCase {
        effect: "sky",
        scene: "full sky view".into(),
        knob: knob.into(),
        value: value.into(),
        is_default,
        output: out,
        reference: Arc::new(reference),
        channels: 3,
        timing,
        scope: "sky".into(),
        floor_bytes: u64::from(w) * u64::from(h) * 12,
    });
    Ok(())
}

/// Runs the sweep (see the module docs).
///
/// # Errors
/// Node, profiler and device errors.
pub fn run(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let mut c = ShaderComposer::new()?;
    let d = Sky::default();
    run_row(
        ctx,
        cfg,
        &mut c,
        Sky::CLASSIC,
        ("tier", "classic", false),
        emit,
    )?;
    run_row(ctx, cfg, &mut c, d, ("tier", "atmospheric", true), emit)?;
    let sizes = [
        (
            "small",
            LutSizes {
                transmittance: [128, 32],
                multiscattering: 16,
                sky_view: [96, 54],
                sky_view_steps: 16,
            },
        ),
        ("default", LutSizes::DEFAULT),
        (
            "large",
            LutSizes {
                transmittance: [512, 128],
                multiscattering: 64,
                sky_view: [384, 216],
                sky_view_steps: 64,
            },
        ),
    ];
    for (name, luts) in sizes {
        if cfg.quick && name == "large" {
            continue;
        }
        let s = Sky {
            luts,
            ..Sky::CLEAR_NOON
        };
        run_row(
            ctx,
            cfg,
            &mut c,
            s,
            ("lut_size", name, name == "default"),
            emit,
        )?;
    }
    for n in [0u32, 2, 4, 8] {
        let mut s = d;
        s.clouds.light_samples = n;
        run_row(
            ctx,
            cfg,
            &mut c,
            s,
            ("cloud_light_samples", &n.to_string(), n == 4),
            emit,
        )?;
    }
    let vols = [
        (32, NoiseFormat::Rgba8Unorm),
        (64, NoiseFormat::Rgba8Unorm),
        (128, NoiseFormat::Rgba8Unorm),
        (128, NoiseFormat::Rgba16Float),
    ];
    for (size, format) in vols {
        let s = Sky {
            volume: NoiseVolumeDesc { size, format },
            ..d
        };
        let value = format!("{size}_{}", format.name());
        let def = size == 128 && format == NoiseFormat::Rgba8Unorm;
        run_row(ctx, cfg, &mut c, s, ("noise_volume", &value, def), emit)?;
    }
    let alu = Sky {
        noise_source: NoiseSource::Alu,
        ..d
    };
    run_row(ctx, cfg, &mut c, alu, ("noise_alu", "alu", false), emit)?;
    for f in [64u32, 128, 256] {
        let s = Sky {
            cubemap: CubemapSettings {
                face_size: f,
                update_interval: 1,
                always: true,
            },
            ..d
        };
        run_row(
            ctx,
            cfg,
            &mut c,
            s,
            ("cubemap", &f.to_string(), f == 128),
            emit,
        )?;
    }
    Ok(())
}
