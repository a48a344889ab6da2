//! The smallest host of the flash node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a floor and two posts), then two electric
//! beams between the posts' tops (the Bolt tier, ALU noise: no noise volume), and a PNG.
//!
//! `cargo run --example flash [-- --size 960x540 --out DIR]` → `DIR/flash.png`
//! (default `target/examples/flash.png`).

mod host;

use sfumato::effects::flash::{Flash, FlashBeam, FlashNode};
use sfumato::glam::Vec3;
use sfumato::node::{color_read_write_supported, run_nodes, EffectNode, PrepareContext};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("flash.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame: a dark room, and a depth buffer the flash tests against (TEXTURE_BINDING).
    let sky = [0.004f32, 0.006, 0.012, 1.0];
    let frame = host.hdr_frame(width, height, &vec![sky; (width * height) as usize]);
    let color = frame.create_view(&Default::default());
    let (_depth, depth_view) = host.depth_target(frame.size());

    // The camera, once: the host's raster pass and the flash node read the same View.
    let view = View {
        time: 1.5,
        ..View::look_at(
            Vec3::new(0.0, 1.4, 5.0),
            Vec3::new(0.0, 1.0, 0.0),
            0.9,
            [width, height],
            0.1,
            100.0,
        )
    };

    // The host's own pass: a floor and two posts (the nodes the beams connect).
    let mut tris = Vec::new();
    let (floor, post) = ([0.03, 0.03, 0.035], [0.12, 0.12, 0.14]);
    host::quad(
        &mut tris,
        [
            [-6.0, 0.0, 4.0],
            [6.0, 0.0, 4.0],
            [6.0, 0.0, -6.0],
            [-6.0, 0.0, -6.0],
        ],
        floor,
    );
    for x in [-1.8f32, 1.8] {
        host::quad(
            &mut tris,
            [
                [x - 0.12, 0.0, 0.0],
                [x + 0.12, 0.0, 0.0],
                [x + 0.12, 1.6, 0.0],
                [x - 0.12, 1.6, 0.0],
            ],
            post,
        );
    }
    let mut encoder = device.create_command_encoder(&Default::default());
    host.draw_scene(
        &mut encoder,
        &color,
        frame.format(),
        &depth_view,
        &view,
        &tris,
    );

    // The flash node, used alone: two beams between the posts' tops, in the same encoder.
    let beams = [
        FlashBeam {
            width: 0.3,
            ..FlashBeam::new(Vec3::new(-1.75, 1.6, 0.0), Vec3::new(1.75, 1.6, 0.0))
        },
        FlashBeam {
            width: 0.2,
            seed: 1,
            ..FlashBeam::new(Vec3::new(-1.75, 1.2, 0.0), Vec3::new(1.75, 1.0, 0.0))
        },
    ];
    let params = Flash {
        noise: NoiseSource::Alu,
        ..Flash::TESLA_COIL
    };
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(FlashNode::new(params, &beams, None)?)];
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
        "flash: {width}x{height} on {}, {} beam(s), {} pass(es) -> {}",
        host.adapter.get_info().name,
        beams.len(),
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
