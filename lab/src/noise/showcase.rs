//! The shared noise volume: a slice through its four channels (r, g, b: fBm noise; a:
//! turbulence), moving through the volume with time so the pattern morphs.

use std::sync::Arc;

use crate::context::HeadlessContext;
use crate::harness::bench::{time_nodes, BenchConfig};
use crate::harness::Offscreen;
use sfumato::noise::{NoiseProbe, NoiseProbeNode, NoiseVolume, NoiseVolumeDesc, ProbeLayout};
use sfumato::shader::ShaderComposer;
use sfumato::{EffectNode, View};

use crate::showcase::ShowcaseImage;

/// Renders the four channels as a 2×2 grid of grayscale slices (one tile high each) at
/// z = 0.05·time.
pub fn render(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    let mut composer = ShaderComposer::new()?;
    let desc = NoiseVolumeDesc::default();
    let volume = Arc::new(NoiseVolume::new(
        &ctx.device,
        &ctx.queue,
        &mut composer,
        desc,
    )?);
    let probe = NoiseProbe {
        volume: desc,
        layout: ProbeLayout::Grid,
        scale: [width as f32 / height as f32, 1.0],
        slice_speed: 0.05,
        ..NoiseProbe::DEFAULT
    };
    let mut nodes: Vec<Box<dyn EffectNode>> =
        vec![Box::new(NoiseProbeNode::new(probe, Some(volume))?)];
    let target = Offscreen::new(
        &ctx.device,
        width,
        height,
        wgpu::TextureFormat::Rgba16Float,
        false,
    );
    let view = View {
        time,
        viewport: [width, height],
        ..View::default()
    };
    let cfg = BenchConfig {
        width,
        height,
        quick: true,
        warmup: 2,
        frames: 5,
    };
    let timings = time_nodes(ctx, &mut composer, &mut nodes, &target, &view, &cfg)?;
    Ok(ShowcaseImage {
        name: "noise",
        width,
        height,
        hdr: target.read(&ctx.device, &ctx.queue)?,
        timings,
    })
}
