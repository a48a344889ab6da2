//! The clock warmer of the timing harness must not change the timed image.

use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::{ClockWarmer, Offscreen};

#[test]
fn clock_warmer_leaves_the_target_unchanged() {
    let ctx = HeadlessContext::new().expect("adapter");
    for format in [
        wgpu::TextureFormat::Rgba16Float,
        wgpu::TextureFormat::Rgba32Float,
    ] {
        let (w, h) = (7u32, 5u32);
        let target = Offscreen::new(&ctx.device, w, h, format, false);
        assert!(target.read_write, "lavapipe binds {format:?} read_write");
        // distinct values, texel (0, 0) included (the warmer rewrites it), plus a NaN and -Inf
        let mut px: Vec<[f32; 4]> = (0..w * h)
            .map(|i| {
                let v = i as f32;
                [v * 0.5 - 3.0, 1.0 / (v + 1.0), v * v, -v]
            })
            .collect();
        px[0] = [1.25, -2.5, 65504.0, 0.125];
        px[3] = [f32::NAN, f32::NEG_INFINITY, 0.0, 1.0];
        target.upload(&ctx.queue, &px);
        let before = target.read(&ctx.device, &ctx.queue).expect("read");
        let mut warmer = ClockWarmer::with_iterations(&ctx, 16)
            .expect("shader")
            .expect("read_write support");
        assert_eq!(warmer.iterations(), 16);
        for _ in 0..3 {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            warmer
                .encode(&ctx.device, &mut enc, &target)
                .expect("encode");
            ctx.queue.submit([enc.finish()]);
        }
        let after = target.read(&ctx.device, &ctx.queue).expect("read");
        ctx.check_errors().expect("no validation errors");
        assert_eq!(before.len(), after.len());
        for (i, (a, b)) in before.iter().zip(&after).enumerate() {
            for c in 0..4 {
                assert!(
                    a[c].to_bits() == b[c].to_bits() || (a[c].is_nan() && b[c].is_nan()),
                    "{format:?} texel {i} channel {c}: {} became {}",
                    a[c],
                    b[c]
                );
            }
        }
        assert_eq!(after[0], [1.25, -2.5, 65504.0, 0.125]);
    }
}
