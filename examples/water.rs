//! The smallest host of the water node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a sandy sea floor 3 m down and a wall standing
//! out of the water), then the Ocean tier over one water plane (no environment cubemap: it
//! reflects its constant sky colour), and a PNG.
//!
//! `cargo run --example water [-- --size 960x540 --out DIR]` → `DIR/water.png`
//! (default `target/examples/water.png`).

mod host;

use sfumato::effects::water::{Water, WaterNode, WaterPlane};
use sfumato::glam::{Vec2, Vec3};
use sfumato::node::{color_read_write_supported, run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("water.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame: sky colour, and a depth buffer the water samples (TEXTURE_BINDING).
    let sky = [0.45f32, 0.6, 0.8, 1.0];
    let frame = host.hdr_frame(width, height, &vec![sky; (width * height) as usize]);
    let color = frame.create_view(&Default::default());
    let (_depth, depth_view) = host.depth_target(frame.size());

    // The camera, once: the host's raster pass and the water node read the same View.
    let view = View {
        time: 1.5,
        ..View::look_at(
            Vec3::new(0.0, 4.0, 6.0),
            Vec3::new(0.0, 0.0, -30.0),
            1.0,
            [width, height],
            0.1,
            200.0,
        )
    };

    // The host's own pass: a sea floor 3 m under the water and a wall standing out of it.
    let mut tris = Vec::new();
    let (sand, wall) = ([0.35, 0.3, 0.2], [0.4, 0.12, 0.1]);
    host::quad(
        &mut tris,
        [
            [-60.0, -3.0, 10.0],
            [60.0, -3.0, 10.0],
            [60.0, -3.0, -200.0],
            [-60.0, -3.0, -200.0],
        ],
        sand,
    );
    host::quad(
        &mut tris,
        [
            [4.0, -3.0, -20.0],
            [12.0, -3.0, -20.0],
            [12.0, 5.0, -20.0],
            [4.0, 5.0, -20.0],
        ],
        wall,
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

    // The water node, used alone: one 400 m plane at height 0, in the same encoder.
    let planes = [WaterPlane::new(Vec3::ZERO, Vec2::splat(400.0))];
    let mut nodes: Vec<Box<dyn EffectNode>> =
        vec![Box::new(WaterNode::new(Water::CALM_SEA, &planes, None)?)];
    let mut composer = ShaderComposer::new()?;
    let read_write = color_read_write_supported(&host.adapter, device, frame.format());
    let targets = FrameTargets::new(&color, frame.format(), width, height)?
        .with_color_read_write(read_write)
        .with_depth(&depth_view);
    let mut cx = PrepareContext {
        device,
        queue: &host.queue,
        composer: &mut composer,
        view: &view,
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    host.queue.submit([encoder.finish()]);

    let hdr = host.read_hdr(&frame)?;
    host::write_png(&out, width, height, &hdr)?;
    println!(
        "water: {width}x{height} on {}, {} plane(s), {} pass(es) -> {}",
        host.adapter.get_info().name,
        planes.len(),
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
