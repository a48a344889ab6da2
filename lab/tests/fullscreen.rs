//! The compute copy used to snapshot the host color.

use sfumato::fullscreen::CopyPass;
use sfumato::shader::ShaderComposer;
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::Offscreen;

#[test]
fn compute_copy_is_exact_at_odd_sizes() {
    let ctx = HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut composer = ShaderComposer::new().unwrap();
    for (w, h, format) in [
        (1, 1, wgpu::TextureFormat::Rgba32Float),
        (17, 9, wgpu::TextureFormat::Rgba32Float),
        (13, 5, wgpu::TextureFormat::Rgba16Float),
    ] {
        let a = Offscreen::new(&ctx.device, w, h, format, false);
        let b = Offscreen::new(&ctx.device, w, h, format, false);
        // values exactly representable in f16, incl. the f16 maximum and a negative
        let px: Vec<[f32; 4]> = (0..w * h)
            .map(|i| [i as f32 * 0.25, -(i as f32), 65504.0, 0.5])
            .collect();
        a.upload(&ctx.queue, &px);
        let mut copy = CopyPass::new();
        copy.prepare(
            &ctx.device,
            &mut composer,
            &a.color_view,
            &b.color_view,
            format,
        )
        .unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        copy.encode(&mut enc, &b.targets().unwrap(), "copy", w, h);
        ctx.queue.submit([enc.finish()]);
        assert_eq!(
            b.read(&ctx.device, &ctx.queue).unwrap(),
            px,
            "{w}x{h} {format:?}"
        );
        ctx.check_errors().unwrap();
        assert_eq!(copy.pipelines(), 1);
    }
    // an 8-bit target is a typed error
    let c = Offscreen::new(&ctx.device, 4, 4, wgpu::TextureFormat::Rgba8Unorm, false);
    let mut copy = CopyPass::new();
    assert!(copy
        .prepare(
            &ctx.device,
            &mut composer,
            &c.color_view,
            &c.color_view,
            c.color.format()
        )
        .is_err());
}

/// Hosts that alternate two targets (Bevy's main textures) get the right bind group each frame.
#[test]
fn compute_copy_alternating_sources() {
    let ctx = HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut composer = ShaderComposer::new().unwrap();
    let f = wgpu::TextureFormat::Rgba32Float;
    let a = Offscreen::new(&ctx.device, 4, 3, f, false);
    let b = Offscreen::new(&ctx.device, 4, 3, f, false);
    let c = Offscreen::new(&ctx.device, 4, 3, f, false);
    let pa: Vec<[f32; 4]> = (0..12).map(|i| [i as f32, 1.0, 2.0, 3.0]).collect();
    let pb: Vec<[f32; 4]> = (0..12).map(|i| [-(i as f32), 5.0, 6.0, 7.0]).collect();
    a.upload(&ctx.queue, &pa);
    b.upload(&ctx.queue, &pb);
    let mut copy = CopyPass::new();
    for round in 0..6 {
        let (src, want) = if round % 2 == 0 { (&a, &pa) } else { (&b, &pb) };
        copy.prepare(
            &ctx.device,
            &mut composer,
            &src.color_view,
            &c.color_view,
            f,
        )
        .unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        copy.encode(&mut enc, &c.targets().unwrap(), "copy", 4, 3);
        ctx.queue.submit([enc.finish()]);
        assert_eq!(
            &c.read(&ctx.device, &ctx.queue).unwrap(),
            want,
            "round {round}"
        );
    }
    ctx.check_errors().unwrap();
}
