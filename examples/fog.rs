//! The smallest host of the fog node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a street: ground and two walls), then
//! volumetric fog over it from four street lights, and a PNG.
//!
//! `cargo run --example fog [-- --size 960x540 --out DIR]` → `DIR/fog.png`
//! (default `target/examples/fog.png`).

mod host;

use sfumato::effects::fog::{Fog, FogLight, FogNode};
use sfumato::glam::Vec3;
use sfumato::node::{color_read_write_supported, run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("fog.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame: night-sky colour, and a depth buffer the fog samples (TEXTURE_BINDING).
    let sky = [0.004f32, 0.006, 0.012, 1.0];
    let frame = host.hdr_frame(width, height, &vec![sky; (width * height) as usize]);
    let color = frame.create_view(&Default::default());
    let (_depth, depth_view) = host.depth_target(frame.size());

    // The camera, once: the host's raster pass and the fog node read the same View.
    let view = View {
        time: 1.5,
        ..View::look_at(
            Vec3::new(0.0, 1.7, 6.0),
            Vec3::new(0.0, 1.2, -20.0),
            1.0,
            [width, height],
            0.1,
            200.0,
        )
    };

    // The host's own pass: ground and two walls along a street.
    let mut tris = Vec::new();
    let (ground, wall) = ([0.05, 0.05, 0.06], [0.09, 0.07, 0.06]);
    host::quad(
        &mut tris,
        [
            [-8.0, 0.0, 8.0],
            [8.0, 0.0, 8.0],
            [8.0, 0.0, -60.0],
            [-8.0, 0.0, -60.0],
        ],
        ground,
    );
    host::quad(
        &mut tris,
        [
            [-5.0, 0.0, 8.0],
            [-5.0, 0.0, -60.0],
            [-5.0, 9.0, -60.0],
            [-5.0, 9.0, 8.0],
        ],
        wall,
    );
    host::quad(
        &mut tris,
        [
            [5.0, 0.0, -60.0],
            [5.0, 0.0, 8.0],
            [5.0, 9.0, 8.0],
            [5.0, 9.0, -60.0],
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

    // The fog node, used alone: four street lights along the street, in the same encoder.
    let lights: Vec<FogLight> = [-4.0f32, -12.0, -20.0, -28.0]
        .iter()
        .enumerate()
        .map(|(i, &z)| FogLight {
            position: Vec3::new(if i % 2 == 0 { -3.5 } else { 3.5 }, 4.0, z),
            ..FogLight::STREET_LIGHT
        })
        .collect();
    let mut nodes: Vec<Box<dyn EffectNode>> =
        vec![Box::new(FogNode::new(Fog::INTEGRATED, &lights, None)?)];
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
        "fog: {width}x{height} on {}, {} light(s), {} pass(es) -> {}",
        host.adapter.get_info().name,
        lights.len(),
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
