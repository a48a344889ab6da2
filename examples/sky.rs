//! The smallest host of the sky node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a field and a wall), then the procedural sky
//! (scattered clouds over a Hillaire atmosphere) on every background pixel, and a PNG.
//!
//! `cargo run --example sky [-- --size 960x540 --out DIR]` → `DIR/sky.png`
//! (default `target/examples/sky.png`).

mod host;

use std::sync::Arc;

use sfumato::effects::sky::{Sky, SkyNode};
use sfumato::glam::Vec3;
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::noise::NoiseVolume;
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("sky.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame (cleared to magenta: every pixel left is geometry or sky) and a depth
    // buffer the sky samples (TEXTURE_BINDING) to find the background pixels.
    let clear = [1.0f32, 0.0, 1.0, 1.0];
    let frame = host.hdr_frame(width, height, &vec![clear; (width * height) as usize]);
    let color = frame.create_view(&Default::default());
    let (_depth, depth_view) = host.depth_target(frame.size());

    // The camera, once: the host's raster pass and the sky node read the same View.
    let view = View {
        time: 30.0,
        ..View::look_at(
            Vec3::new(0.0, 1.7, 6.0),
            Vec3::new(0.0, 4.0, -20.0),
            1.2,
            [width, height],
            0.1,
            500.0,
        )
    };

    // The host's own pass: a field and a low wall; the rest of the frame is background.
    let mut tris = Vec::new();
    host::quad(
        &mut tris,
        [
            [-400.0, 0.0, 20.0],
            [400.0, 0.0, 20.0],
            [400.0, 0.0, -400.0],
            [-400.0, 0.0, -400.0],
        ],
        [0.05, 0.08, 0.03],
    );
    host::quad(
        &mut tris,
        [
            [-12.0, 0.0, -30.0],
            [4.0, 0.0, -30.0],
            [4.0, 3.0, -30.0],
            [-12.0, 3.0, -30.0],
        ],
        [0.12, 0.1, 0.09],
    );
    let mut encoder = device.create_command_encoder(&Default::default());
    host.draw_scene(
        &mut encoder,
        &color,
        frame.format(),
        &depth_view,
        &view,
        &tris,
    );

    // The sky node, used alone, with the shared noise volume its clouds read.
    let settings = Sky::SCATTERED;
    let mut composer = ShaderComposer::new()?;
    let volume = match settings.volume_request() {
        Some(desc) => Some(Arc::new(NoiseVolume::new(
            device,
            &host.queue,
            &mut composer,
            desc,
        )?)),
        None => None,
    };
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(SkyNode::new(settings, volume)?)];
    let targets = FrameTargets::new(&color, frame.format(), width, height)?.with_depth(&depth_view);
    let mut cx = PrepareContext {
        device,
        queue: &host.queue,
        composer: &mut composer,
        view: &view,
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    host.queue.submit([encoder.finish()]);

    // the atmosphere is in units of the sun's illuminance (10): expose for the PNG
    let hdr: Vec<[f32; 4]> = host
        .read_hdr(&frame)?
        .into_iter()
        .map(|p| [p[0] * 0.35, p[1] * 0.35, p[2] * 0.35, 1.0])
        .collect();
    host::write_png(&out, width, height, &hdr)?;
    println!(
        "sky: {width}x{height} on {}, {} pass(es) -> {}",
        host.adapter.get_info().name,
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
