//! Electric flash in the lab: the f64 reference, the error-against-time sweep, the stiff
//! cases and the showcase frame.

pub mod bench;
pub mod reference;
pub mod showcase;
pub mod stability;

use std::sync::Arc;

use sfumato::effects::flash::{Flash, FlashBeam, FlashNode};
use sfumato::noise::NoiseVolume;
use sfumato::shader::ShaderComposer;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::stability::StabilityCase;
use crate::harness::Offscreen;
use reference::Frame;

/// Flash's entry in the lab's list ([`crate::effects::entries`]).
pub const LAB: crate::effects::LabEffect = crate::effects::LabEffect {
    name: "flash",
    bench: bench_flash,
    stability: stability_cases,
    showcase: showcase::render,
};

/// Stiff and extreme cases of the flash effect (see [`stability`]).
pub fn stability_cases() -> Vec<StabilityCase> {
    stability::cases()
}

/// Error-against-time sweep of the flash effect (see [`bench`](mod@bench)).
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_flash(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    bench::run(ctx, cfg, emit)
}

/// The frame's target: `format` color (black, alpha 1) and its depth written.
///
/// # Errors
/// Shader errors of the depth writer.
pub fn target(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    frame: &Frame,
    format: wgpu::TextureFormat,
) -> Result<Offscreen> {
    let t = Offscreen::new(&ctx.device, frame.width, frame.height, format, true);
    t.write_depth(&ctx.device, &ctx.queue, composer, &frame.depth)?;
    let black = vec![[0.0, 0.0, 0.0, 1.0]; (frame.width * frame.height) as usize];
    t.upload(&ctx.queue, &black);
    Ok(t)
}

/// Renders `beams` with `params` once over `frame` (black color, Rgba32Float; `in_place`:
/// `Some(false)` forces the copy path) and reads the color back.
///
/// # Errors
/// Node, readback and device errors.
pub fn render(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    params: Flash,
    beams: &[FlashBeam],
    frame: &Frame,
    in_place: Option<bool>,
) -> Result<Vec<[f32; 4]>> {
    let volume = match params.volume_request() {
        Some(d) => Some(Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            composer,
            d,
        )?)),
        None => None,
    };
    let mut node = FlashNode::new(params, beams, volume)?;
    let t = target(ctx, composer, frame, wgpu::TextureFormat::Rgba32Float)?;
    crate::render_once(
        ctx,
        &mut [&mut node],
        crate::RenderOnce {
            target: &t,
            view: &frame.view,
            composer,
            in_place,
        },
    )
}
