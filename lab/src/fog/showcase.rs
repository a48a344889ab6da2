//! Volumetric fog: a dim night street in mist with gray-white street lights and a red-orange
//! lava glow (the seed's "chilly night" and "hot burning lava"), the three tiers side by side:
//! Classic (the seed), Integrated (the exact integral), Marched (noise medium, morphing with
//! time).

use crate::context::HeadlessContext;
use crate::fog::synthetic::{street_lights, write_depth, Projection, SyntheticFrame};
use crate::harness::bench::{time_nodes, BenchConfig};
use crate::harness::Offscreen;
use glam::{DVec3, Vec3};
use sfumato::effects::fog::{Attenuation, Fog, FogLight, FogNode, FogTier};
use sfumato::node::{run_nodes, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::EffectNode;

use crate::showcase::ShowcaseImage;

/// The showcase's lights: the street's lamps with tighter coronas, a bright lava glow, and a
/// few colored lights down the street.
fn lights() -> Vec<FogLight> {
    street_lights(8, DVec3::ZERO)
        .into_iter()
        .enumerate()
        .map(|(i, l)| {
            if i == 1 {
                FogLight {
                    color: Vec3::new(3.0, 0.8, 0.12),
                    attenuation: Attenuation { c: 1.0, q: 0.5 },
                    ..l
                }
            } else {
                FogLight {
                    color: Vec3::new(1.1, 1.15, 1.25),
                    attenuation: Attenuation { c: 1.5, q: 2.0 },
                    ..l
                }
            }
        })
        .collect()
}

/// The mist of the showcase.
fn fog(tier: FogTier) -> Fog {
    Fog {
        tier,
        mist_color: Vec3::new(0.8, 0.84, 0.9),
        density: 0.25,
        max_distance: 150.0,
        noise_scale: 0.04,
        noise_scroll: Vec3::new(0.02, 0.004, 0.01),
        contrast: 2.0,
        ..Fog::INTEGRATED
    }
}

/// Renders the three tiers (each `width/3` wide) side by side at `time`.
pub fn render(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    let pw = (width / 3).max(1);
    let mut frame = SyntheticFrame::street(pw, height, DVec3::ZERO, Projection::ReverseInfinite);
    frame.view.time = time;
    let lights = lights();
    let mut hdr = vec![[0.0f32, 0.0, 0.0, 1.0]; (width * height) as usize];
    let mut timings = std::collections::BTreeMap::new();
    let mut composer = ShaderComposer::new()?;
    let target = Offscreen::new(
        &ctx.device,
        pw,
        height,
        wgpu::TextureFormat::Rgba16Float,
        true,
    );
    write_depth(ctx, &mut composer, &target, &frame.depth)?;
    let volume = std::sync::Arc::new(sfumato::noise::NoiseVolume::new(
        &ctx.device,
        &ctx.queue,
        &mut composer,
        Fog::MARCHED.volume,
    )?);
    for (panel, tier) in [FogTier::Classic, FogTier::Integrated, FogTier::Marched]
        .into_iter()
        .enumerate()
    {
        let vol = (tier == FogTier::Marched).then(|| volume.clone());
        let node = FogNode::new(fog(tier), &lights, vol)?;
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
        // timing: the node works in place, so the timed frames fog an already fogged image;
        // the picture is rendered afterwards from a fresh upload.
        target.upload(&ctx.queue, &frame.color);
        let cfg = BenchConfig {
            width: pw,
            height,
            quick: true,
            warmup: 2,
            frames: 5,
        };
        let t = time_nodes(ctx, &mut composer, &mut nodes, &target, &frame.view, &cfg)?;
        for (k, v) in t {
            timings.insert(format!("{}:{k}", tier.name()), v);
        }
        target.upload(&ctx.queue, &frame.color);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let mut cx = PrepareContext {
            device: &ctx.device,
            queue: &ctx.queue,
            composer: &mut composer,
            view: &frame.view,
        };
        run_nodes(&mut nodes, &mut cx, &mut enc, &target.targets()?)?;
        ctx.queue.submit([enc.finish()]);
        let img = target.read(&ctx.device, &ctx.queue)?;
        let x0 = panel as u32 * pw;
        for y in 0..height {
            for x in 0..pw {
                if x0 + x < width {
                    hdr[(y * width + x0 + x) as usize] = img[(y * pw + x) as usize];
                }
            }
        }
    }
    ctx.check_errors()?;
    Ok(ShowcaseImage {
        name: "fog",
        width,
        height,
        hdr,
        timings,
    })
}
