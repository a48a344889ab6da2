//! The smallest host of the glow node: its own device, its own Rgba16Float frame texture, its own
//! command encoder. Draws a few emissive shapes, adds bloom, tonemaps and writes a PNG.
//!
//! `cargo run --example glow [-- --size 960x540 --out DIR]` → `DIR/glow.png`
//! (default `target/examples/glow.png`).

mod host;

use sfumato::effects::glow::{Glow, GlowNode};
use sfumato::node::{color_read_write_supported, run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("glow.png");

    // "Render" the scene: emissive disks on a dark background.
    let shapes = [
        (0.3, 0.5, 0.08, [40.0f32, 20.0, 4.0]),
        (0.6, 0.4, 0.04, [4.0, 12.0, 30.0]),
        (0.75, 0.65, 0.02, [25.0, 25.0, 25.0]),
    ];
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (u, v) = (
                (x as f32 + 0.5) / width as f32,
                (y as f32 + 0.5) / height as f32,
            );
            let mut c = [0.01f32, 0.012, 0.02, 1.0];
            for (cx, cy, r, col) in shapes {
                let d = ((u - cx) * width as f32 / height as f32).hypot(v - cy);
                if d < r {
                    for k in 0..3 {
                        c[k] += col[k];
                    }
                }
            }
            pixels.push(c);
        }
    }
    // The host's device and its HDR frame (STORAGE_BINDING: the glow node writes it from
    // compute; TEXTURE_BINDING: it samples it).
    let host = host::Host::new()?;
    let format = wgpu::TextureFormat::Rgba16Float;
    let frame = host.hdr_frame(width, height, &pixels);
    let view = frame.create_view(&Default::default());

    // The glow node, used alone: no World needed.
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(GlowNode::new(Glow::NATURAL)?)];
    let mut composer = ShaderComposer::new()?;
    let mut encoder = host.device.create_command_encoder(&Default::default());
    // In place where the device allows it (computed once by a real host).
    let read_write = color_read_write_supported(&host.adapter, &host.device, format);
    let targets =
        FrameTargets::new(&view, format, width, height)?.with_color_read_write(read_write);
    let mut cx = PrepareContext {
        device: &host.device,
        queue: &host.queue,
        composer: &mut composer,
        view: &View::default(),
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    host.queue.submit([encoder.finish()]);

    let hdr = host.read_hdr(&frame)?;
    host::write_png(&out, width, height, &hdr)?;
    println!(
        "glow: {width}x{height} on {}, {} passes -> {}",
        host.adapter.get_info().name,
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
