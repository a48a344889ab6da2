//! The smallest host of the glow node: its own device, its own Rgba16Float frame texture, its own
//! command encoder. Draws a few emissive shapes, adds bloom, tonemaps and writes a PNG.
//!
//! `cargo run --example glow [-- --size 960x540 --out DIR]` → `DIR/glow.png`
//! (default `target/examples/glow.png`).

mod support;

use sfumato::context::HeadlessContext;
use sfumato::effects::glow::{Glow, GlowNode};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::{FrameTargets, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = support::args::parse("glow [--size WxH] [--out DIR]");
    let (width, height) = args.size.unwrap_or((960, 540));
    let out = args
        .out
        .unwrap_or_else(|| "target/examples".into())
        .join("glow.png");

    // The host's device and HDR frame (the glow node writes it from compute, so it needs
    // STORAGE_BINDING; it samples it too, so TEXTURE_BINDING).
    let ctx = HeadlessContext::new()?;
    let format = wgpu::TextureFormat::Rgba16Float;
    let frame = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host frame"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = frame.create_view(&Default::default());

    // "Render" the scene: emissive disks on a dark background, uploaded as f16.
    let shapes = [
        (0.3, 0.5, 0.08, [40.0f32, 20.0, 4.0]),
        (0.6, 0.4, 0.04, [4.0, 12.0, 30.0]),
        (0.75, 0.65, 0.02, [25.0, 25.0, 25.0]),
    ];
    let mut texels = Vec::with_capacity((width * height * 8) as usize);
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
            for ch in c {
                texels.extend_from_slice(&sfumato::readback::f32_to_f16(ch).to_le_bytes());
            }
        }
    }
    ctx.queue.write_texture(
        frame.as_image_copy(),
        &texels,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width * 8),
            rows_per_image: Some(height),
        },
        frame.size(),
    );

    // The glow node, used alone: no World needed.
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(GlowNode::new(Glow::NATURAL)?)];
    let mut composer = ShaderComposer::new()?;
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    // In place where the device allows it (the host's device needs
    // TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES; the headless context requests it), and
    // Rg11b10 chains (`Glow::NATURAL_RG11B10`) stored directly where the device can.
    let targets = FrameTargets::new(&view, format, width, height)?
        .with_color_read_write(ctx.color_read_write(format))
        .with_rg11b10_storage(ctx.rg11b10_storage());
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut composer,
        view: &View::default(),
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    ctx.queue.submit([encoder.finish()]);

    let hdr = sfumato::readback::read_rgba(&ctx.device, &ctx.queue, &frame, 0)?;
    ctx.check_errors()?;
    support::image::write_png(&out, width, height, &support::image::to_srgb8(&hdr))?;
    println!(
        "glow: {width}x{height} on {}, {} passes -> {}",
        ctx.adapter_line(),
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
