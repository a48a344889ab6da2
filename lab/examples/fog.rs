//! The smallest host embedding the fog node: its own Rgba16Float color and Depth32Float targets,
//! a synthetic night street, four lights, one frame, a PNG.
//!
//! `cargo run --example fog -- [--size 640x360] [--out DIR] [--time T]`
//! writes `DIR/fog.png` (default `target/examples/fog.png`).

#[path = "support/mod.rs"]
mod support;

use glam::DVec3;
use sfumato::effects::fog::{Fog, FogNode};
use sfumato::node::{run_nodes, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::EffectNode;
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::fog::synthetic::{street_lights, write_depth, Projection, SyntheticFrame};
use sfumato_lab::harness::Offscreen;

fn main() -> sfumato_lab::Result<()> {
    let args = support::args::parse(
        "fog [--size WxH] [--out DIR] [--time T]: renders target/examples/fog.png",
    );
    let (w, h) = args.size.unwrap_or((640, 360));
    let out_dir = args
        .out
        .unwrap_or_else(|| std::path::PathBuf::from("target/examples"));
    let ctx = HeadlessContext::new()?;
    println!("adapter: {}", ctx.adapter_line());

    // The host's frame: HDR color + depth (here a synthetic street, ray-cast on the CPU).
    let mut frame = SyntheticFrame::street(w, h, DVec3::ZERO, Projection::Standard);
    frame.view.time = args.time.unwrap_or(0.0);
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, true);
    target.upload(&ctx.queue, &frame.color);
    let mut composer = ShaderComposer::new()?;
    write_depth(&ctx, &mut composer, &target, &frame.depth)?;

    // The node, created directly (no World needed).
    let fog = FogNode::new(Fog::MIST, &street_lights(4, DVec3::ZERO), None)?;
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(fog)];
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut composer,
        view: &frame.view,
    };
    run_nodes(&mut nodes, &mut cx, &mut enc, &target.targets()?)?;
    ctx.queue.submit([enc.finish()]);

    let hdr = target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    // the street is dim: expose by 2 before the fixed tonemap
    let exposed: Vec<[f32; 4]> = hdr
        .iter()
        .map(|p| [p[0] * 2.0, p[1] * 2.0, p[2] * 2.0, p[3]])
        .collect();
    let path = out_dir.join("fog.png");
    support::image::write_png(&path, w, h, &support::image::to_srgb8(&exposed))
        .map_err(|e| sfumato_lab::Error::Readback(e.to_string()))?;
    println!("wrote {}", path.display());
    Ok(())
}
