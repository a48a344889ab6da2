//! Sky: GPU output against the independent f64 reference (`sfumato_lab::sky::reference`), the
//! seed's parameter meanings, LUT recomputation, the environment cubemap on demand, huge
//! times. Bounds were set on Mesa lavapipe (llvmpipe, Vulkan); each says what it covers.
#![cfg(feature = "sky")]

use glam::{DVec3, Mat3, Vec3};
use sfumato::effects::sky::{Background, Sky, SkyNode, SkyTier};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;
use sfumato::{EffectNode, View};
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::compare;
use sfumato_lab::sky::reference::{self, AtmosphereRef, Quality};
use sfumato_lab::sky::{
    camera, cube_direction, read_cubemap, render, render_with, volume_for, SkyFrame,
};

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn alu(sky: Sky) -> Sky {
    Sky {
        noise_source: NoiseSource::Alu,
        ..sky
    }
}

fn full_reference(sky: &Sky, view: &View, q: Quality) -> Vec<[f64; 4]> {
    let [w, h] = view.viewport;
    let px: Vec<(u32, u32)> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).collect();
    reference::pixels(sky, view, &px, q)
}

/// A Classic sky whose output is the cloud amount `1 − s` itself: black background, white
/// clouds.
fn amount_sky(scale: f32, bias: f32) -> Sky {
    let mut s = alu(Sky::CLASSIC);
    s.classic.background = Background::Constant;
    s.classic.zenith_color = Vec3::ZERO;
    s.classic.cloud_color = Vec3::ONE;
    s.classic.scale = scale;
    s.classic.bias = bias;
    s
}

fn up_view(n: u32) -> View {
    camera(Vec3::new(0.0, 1.0, -0.3), 1.6, [n, n], false, 2.0)
}

#[test]
fn classic_matches_its_f64_formula() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    for reverse in [false, true] {
        let mut view = camera(Vec3::new(0.3, 0.5, -1.0), 1.3, [40, 24], reverse, 2.0);
        view.time = 123.4;
        let sky = alu(Sky::CLASSIC);
        let out = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(view), false)
            .unwrap()
            .pixels;
        let m = compare(
            &out,
            &full_reference(&sky, &view, Quality::REFERENCE),
            40,
            3,
        );
        // f32 noise against f64 at f32-rounded coordinates: the turbulence differs by ~1e-6,
        // times the gain 5 and colours ≤ 1; 1e-4 leaves a margin (lavapipe: ~2e-6)
        assert!(m.max_abs < 1e-4, "reverse {reverse}: {m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0);
    }
    // the shared volume (128³ RGBA8, trilinear) against analytic noise: 8-bit quantisation
    // (≤ 1/510) and trilinear interpolation error of the turbulence, times the gain 5
    let view = camera(Vec3::new(0.3, 0.5, -1.0), 1.3, [40, 24], false, 2.0);
    let out = render(&ctx, &mut c, &Sky::CLASSIC, &SkyFrame::all_sky(view), false)
        .unwrap()
        .pixels;
    let m = compare(
        &out,
        &full_reference(&Sky::CLASSIC, &view, Quality::REFERENCE),
        40,
        3,
    );
    println!("classic volume vs analytic: {m:?}");
    assert!(m.rel_rmse < 0.05, "{m:?}");
}

/// Mean and standard deviation of the cloud amount, and the opaque share of the cloudy
/// pixels (amount ≥ 0.99 among those > 0.05).
fn amount_stats(out: &[[f32; 4]]) -> (f64, f64, f64) {
    let v: Vec<f64> = out.iter().map(|p| f64::from(p[0])).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    let cloudy = v.iter().filter(|x| **x > 0.05).count().max(1) as f64;
    let opaque = v.iter().filter(|x| **x >= 0.99).count() as f64 / cloudy;
    (mean, sd, opaque)
}

#[test]
fn classic_parameters_mean_what_the_seed_says() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let view = up_view(48);
    let mut stats = |scale, bias| {
        let sky = amount_sky(scale, bias);
        let out = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(view), false)
            .unwrap()
            .pixels;
        // the image is the f64 cloud amount (checked at every pixel)
        for (i, p) in out.iter().enumerate() {
            let (x, y) = (i as u32 % 48, i as u32 / 48);
            let d = reference::pixel_direction(&view, x, y);
            let want = reference::classic_cloud_amount(&sky, &view, d);
            assert!(
                (f64::from(p[0]) - want).abs() < 1e-3,
                "{scale} {bias} at {x},{y}"
            );
        }
        let s = amount_stats(&out);
        println!(
            "scale {scale} bias {bias}: mean {:.3} sd {:.3} opaque {:.3}",
            s.0, s.1, s.2
        );
        s
    };
    // low scale, small bias: an almost even layer (small spread), never opaque
    let (mean, sd, opaque_low) = stats(0.3, 0.05);
    assert!(sd < 0.05 && mean > 0.7, "even layer: mean {mean} sd {sd}");
    assert!(opaque_low == 0.0);
    // high scale: thick clouds, i.e. the clouds have opaque cores
    let (_, _, opaque) = stats(12.0, -1.0);
    // (lavapipe: 0.23 opaque at scale 12 against 0 at scale 0.3)
    assert!(opaque > 0.15, "thick: opaque share {opaque}");
    // high scale, bias near zero: a few clouds
    let (few, _, _) = stats(12.0, 0.0);
    assert!(few < 0.15, "few clouds: mean {few}");
    // high scale, larger negative bias: clouds nearly everywhere
    let (most, _, _) = stats(12.0, -3.0);
    assert!(most > 0.75, "clouds everywhere: mean {most}");
    assert!(few < most);
}

#[test]
fn reference_converges() {
    // the f64 atmosphere at the test quality against the view, sun and Ψ-grid counts doubled,
    // in a few directions of the clear and the sunset sky, and the Ψ_ms quadrature against its
    // counts doubled; both must stay below the GPU bounds below
    let view = camera(Vec3::new(0.0, 0.2, -1.0), 1.0, [8, 8], false, 20.0);
    for sky in [Sky::CLEAR_NOON, alu(Sky::SUNSET)] {
        let a = AtmosphereRef::new(&sky, Quality::REFERENCE);
        let b = AtmosphereRef::new(&sky, Quality::REFERENCE.doubled());
        for d in [
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.05, -1.0).normalize(),
            DVec3::new(1.0, 0.3, 0.2).normalize(),
            DVec3::new(0.0, -0.2, -1.0).normalize(),
        ] {
            let (x, y) = (a.radiance(&view, d), b.radiance(&view, d));
            let rel = (x - y).length() / y.length().max(1e-9);
            println!("convergence {:?} {d:?}: {rel:.2e}", sky.tier);
            // f64 figures (no GPU involved): ≤ 2.5e-3 at noon; at sunset 6.7e-3 toward the sun
            // and 4.0e-2 sideways (a sky lit mostly by Ψ_ms with the sun grazing, where the Ψ
            // grid interpolates across the planet's shadow edge). The GPU bound below (0.05)
            // is set above this: the sunset agreement is only as good as the reference there.
            assert!(rel < 5e-2, "N vs 2N: {rel} at {d:?}");
        }
        let m = AtmosphereRef::new(
            &Sky {
                tier: SkyTier::Classic,
                ..sky
            },
            Quality::REFERENCE,
        );
        let m2 = AtmosphereRef::new(
            &Sky {
                tier: SkyTier::Classic,
                ..sky
            },
            Quality::REFERENCE.ms_doubled(),
        );
        for (r, mu) in [(6360.5, 0.8), (6365.0, 0.05), (6380.0, 0.3)] {
            let (x, y) = (m.psi_at(r, mu), m2.psi_at(r, mu));
            let rel = (x - y).length() / y.length().max(1e-12);
            println!("psi convergence r {r} mu {mu}: {rel:.2e}");
            // the planet's shadow edge makes the sphere integrand discontinuous for a grazing
            // sun (μ_s ≈ 0): lavapipe-independent f64 figures 1.4e-2 (μ_s 0.8), 6.7e-2
            // (μ_s 0.05); Ψ_ms is ≤ 30 % of the radiance there, so ≤ 2 % of the image
            assert!(rel < 0.1, "Ψ N vs 2N: {rel}");
        }
    }
}

#[test]
fn atmosphere_matches_the_brute_force_reference() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let px = [
        (2, 1),
        (8, 3),
        (13, 5),
        (4, 7),
        (10, 9),
        (15, 11),
        (1, 10),
        (7, 6),
    ];
    for (sky, dir) in [
        (Sky::CLEAR_NOON, Vec3::new(0.0, 0.15, -1.0)),
        (alu(Sky::SCATTERED), Vec3::new(0.5, 0.35, -1.0)),
        (alu(Sky::SUNSET), Vec3::new(0.0, 0.05, -1.0)),
        (Sky::FROM_ORBIT, Vec3::new(0.0, -0.2, -1.0)),
    ] {
        let view = camera(dir, 1.4, [16, 12], true, 20.0);
        let out = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(view), false)
            .unwrap()
            .pixels;
        let r = reference::pixels(&sky, &view, &px, Quality::REFERENCE);
        let o: Vec<[f32; 4]> = px
            .iter()
            .map(|&(x, y)| out[(y * 16 + x) as usize])
            .collect();
        let m = compare(&o, &r, px.len() as u32, 3);
        println!("{:?} origin {}: {m:?}", sky.tier, sky.origin_altitude);
        // LUT discretisation (sky-view 192×108 bilinear, 32 steps; transmittance 256×64;
        // multiple scattering 32², 64 directions) and f32 against the f64 quadrature
        // (lavapipe: 0.0019 to 0.0071 over these four skies; the bound is the reference's own
        // convergence at sunset, see `reference_converges`)
        assert!(m.rel_rmse < 0.05, "{m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0);
    }
}

#[test]
fn luts_are_recomputed_only_when_sun_atmosphere_or_altitude_change() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let mut view = camera(Vec3::new(0.0, 0.3, -1.0), 1.0, [8, 8], false, 2.0);
    let sky = Sky::CLEAR_NOON;
    let mut node = SkyNode::new(sky, None).unwrap();
    let frame = |v: View| SkyFrame::all_sky(v);
    for i in 0..3 {
        view.time = f64::from(i) * 10.0;
        render_with(&ctx, &mut c, &mut node, &frame(view), false).unwrap();
    }
    let k = node.counters();
    assert_eq!(
        (k.atmosphere_luts, k.sky_view_luts),
        (1, 1),
        "time alone: {k:?}"
    );
    let mut s2 = sky;
    s2.sun.direction = Vec3::new(0.0, 0.5, -0.8);
    node.set_params(s2).unwrap();
    render_with(&ctx, &mut c, &mut node, &frame(view), false).unwrap();
    render_with(&ctx, &mut c, &mut node, &frame(view), false).unwrap();
    let k = node.counters();
    assert_eq!((k.atmosphere_luts, k.sky_view_luts), (1, 2), "sun: {k:?}");
    view.camera_position.y = 500.0;
    render_with(&ctx, &mut c, &mut node, &frame(view), false).unwrap();
    let k = node.counters();
    assert_eq!(
        (k.atmosphere_luts, k.sky_view_luts),
        (1, 3),
        "altitude: {k:?}"
    );
    let mut s3 = s2;
    s3.atmosphere.mie_scattering *= 2.0;
    node.set_params(s3).unwrap();
    render_with(&ctx, &mut c, &mut node, &frame(view), false).unwrap();
    let k = node.counters();
    assert_eq!(
        (k.atmosphere_luts, k.sky_view_luts),
        (2, 4),
        "atmosphere: {k:?}"
    );
    assert_eq!(
        node.stats().passes_per_frame,
        1,
        "a warm frame records the sky pass only"
    );
}

/// A 90° square view whose pixel directions are exactly the texel directions of cube face
/// `face` (rows of the view rotation: right = the face's s axis, up = −t axis, back = −c).
fn face_view(face: usize, n: u32) -> View {
    let (c, a, b) = match face {
        0 => (Vec3::X, Vec3::NEG_Z, Vec3::NEG_Y),
        1 => (Vec3::NEG_X, Vec3::Z, Vec3::NEG_Y),
        2 => (Vec3::Y, Vec3::X, Vec3::Z),
        3 => (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
        4 => (Vec3::Z, Vec3::X, Vec3::NEG_Y),
        _ => (Vec3::NEG_Z, Vec3::NEG_X, Vec3::NEG_Y),
    };
    let mut v = camera(Vec3::NEG_Z, std::f32::consts::FRAC_PI_2, [n, n], false, 2.0);
    v.view_rotation = Mat3::from_cols(a, -b, -c).transpose();
    v
}

#[test]
fn cubemap_exists_only_when_consumed_and_its_faces_match_the_sky_pass() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let n = 16;
    for sky in [alu(Sky::CLASSIC), alu(Sky::SCATTERED)] {
        let mut sky = sky;
        sky.cubemap.face_size = n;
        let view = face_view(4, n);
        let lone = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(view), false).unwrap();
        assert!(
            !lone.node.has_cubemap()
                && lone
                    .node
                    .output(sfumato::Slot::EnvironmentCubemap)
                    .is_none()
        );
        let bytes_without = lone.node.stats().gpu_bytes;
        let fed = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(view), true).unwrap();
        assert!(fed.node.has_cubemap());
        let cube = fed.node.output(sfumato::Slot::EnvironmentCubemap).unwrap();
        assert_eq!(cube.texture().depth_or_array_layers(), 6);
        assert_eq!(
            fed.node.stats().gpu_bytes - bytes_without,
            u64::from(n * n) * 6 * 8
        );
        let faces = read_cubemap(&ctx, &fed.node).unwrap();
        for (f, face) in faces.iter().enumerate() {
            // the texel directions of the readback helper are the face's (sanity)
            let d = cube_direction(f, 3, 5, n);
            let vd = reference::pixel_direction(&face_view(f, n), 3, 5);
            assert!((d - vd).length() < 1e-5, "face {f}: {d} vs {vd}");
            let screen = render(
                &ctx,
                &mut c,
                &sky,
                &SkyFrame::all_sky(face_view(f, n)),
                false,
            )
            .unwrap()
            .pixels;
            let (mut worst, mut sum) = (0.0f64, 0.0f64);
            for (a, b) in face.iter().zip(&screen) {
                for ch in 0..3 {
                    let (a, b) = (f64::from(a[ch]), f64::from(b[ch]));
                    let rel = (a - b).abs() / (b.abs() + 1e-3);
                    worst = worst.max(rel);
                    sum += rel;
                }
            }
            let mean = sum / (face.len() * 3) as f64;
            // Classic: f16 storage of the cube (2⁻¹¹ relative) plus f32 direction rounding.
            // Atmospheric: the same on average; the worst texel (lavapipe: 1.7e-2) sits where
            // the clouds' steep coverage (gain 12) and the sky-view LUT's azimuth (an acos,
            // steep in the sun's vertical plane) amplify the f32 direction differences of the
            // two paths (a normalised face vector against the inverse view-projection)
            let (tol_worst, tol_mean) = if sky.tier == SkyTier::Classic {
                (2e-3, 1e-3)
            } else {
                (3e-2, 2e-3)
            };
            assert!(
                worst < tol_worst && mean < tol_mean,
                "{:?} face {f}: worst relative difference {worst}, mean {mean}",
                sky.tier
            );
        }
    }
}

#[test]
fn clouds_move_smoothly_at_1e7_seconds() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    for sky in [alu(Sky::CLASSIC), alu(Sky::SCATTERED)] {
        let mut sky = sky;
        // a fast wind so one frame moves the clouds visibly
        sky.wind.velocity *= 50.0;
        let mut a = camera(Vec3::new(0.0, 0.7, -1.0), 1.2, [24, 16], false, 2.0);
        a.time = 1e7;
        let mut b = a;
        b.time = 1e7 + 1.0 / 60.0;
        let oa = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(a), false)
            .unwrap()
            .pixels;
        let ob = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(b), false)
            .unwrap()
            .pixels;
        // Classic: every pixel; Atmospheric: 8 pixels (the brute-force reference is slow)
        let px: Vec<(u32, u32)> = if sky.tier == SkyTier::Classic {
            (0..16).flat_map(|y| (0..24).map(move |x| (x, y))).collect()
        } else {
            vec![
                (2, 2),
                (7, 3),
                (12, 5),
                (20, 4),
                (5, 9),
                (15, 11),
                (22, 13),
                (9, 14),
            ]
        };
        let ra = reference::pixels(&sky, &a, &px, Quality::REFERENCE);
        let rb = reference::pixels(&sky, &b, &px, Quality::REFERENCE);
        let oa: Vec<[f32; 4]> = px.iter().map(|&(x, y)| oa[(y * 24 + x) as usize]).collect();
        let ob: Vec<[f32; 4]> = px.iter().map(|&(x, y)| ob[(y * 24 + x) as usize]).collect();
        let (mut gd, mut rd, mut mismatch) = (0.0, 0.0, 0.0f64);
        for i in 0..oa.len() {
            for ch in 0..3 {
                let g = f64::from(ob[i][ch] - oa[i][ch]);
                let r = rb[i][ch] - ra[i][ch];
                gd += g.abs();
                rd += r.abs();
                mismatch = mismatch.max((g - r).abs());
            }
        }
        let n = (oa.len() * 3) as f64;
        println!(
            "{:?}: mean |frame diff| gpu {:.4} ref {:.4}, worst mismatch {mismatch:.4}",
            sky.tier,
            gd / n,
            rd / n
        );
        // the clouds moved (not frozen by f32 time) and by what the f64 reference says
        assert!(rd / n > 1e-4 && gd / n > 0.5 * rd / n && gd / n < 2.0 * rd / n);
        let tol = if sky.tier == SkyTier::Classic {
            2e-3
        } else {
            0.08 * ra.iter().map(|p| p[2]).fold(0.0, f64::max)
        };
        assert!(mismatch < tol, "{mismatch} >= {tol}");
    }
}

#[test]
fn camera_below_the_ground_renders_as_on_the_ground() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let sky = Sky {
        origin_altitude: 0.0,
        ..Sky::CLEAR_NOON
    };
    let at = camera(Vec3::new(0.0, 0.1, -1.0), 1.0, [12, 12], false, 0.0);
    let below = camera(Vec3::new(0.0, 0.1, -1.0), 1.0, [12, 12], false, -1.0);
    let a = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(at), false)
        .unwrap()
        .pixels;
    let b = render(&ctx, &mut c, &sky, &SkyFrame::all_sky(below), false)
        .unwrap()
        .pixels;
    assert_eq!(a, b);
}

#[test]
fn a_volume_is_asked_only_by_clouds() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    assert!(volume_for(&ctx, &mut c, &Sky::CLEAR_NOON)
        .unwrap()
        .is_none());
    assert!(Sky::SCATTERED.volume_request().is_some());
    assert!(Sky::CLASSIC.volume_request().is_some());
    assert!(SkyNode::new(Sky::SCATTERED, None).is_err());
    let r = render(
        &ctx,
        &mut c,
        &Sky::CLEAR_NOON,
        &SkyFrame::all_sky(up_view(8)),
        false,
    )
    .unwrap();
    assert!(!r.node.stats().noise_volume);
    assert_eq!(r.node.stats().pipelines, 4, "3 LUT kernels + the sky pass");
}

#[test]
fn classic_background_from_the_host_cubemap() {
    use sfumato::node::PrepareContext;
    use sfumato_lab::harness::Offscreen;
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    // a host cube of one colour per face (Rgba16Float: filterable, 4² per face)
    let cube = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host cube"),
        size: wgpu::Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 6,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let colors: Vec<[f32; 4]> = (0..6).map(|f| [0.1 * f as f32, 0.5, 1.0, 1.0]).collect();
    let data: Vec<u16> = colors
        .iter()
        .flat_map(|c| [*c; 16])
        .flat_map(|p| p.map(sfumato_lab::readback::f32_to_f16))
        .collect();
    ctx.queue.write_texture(
        cube.as_image_copy(),
        bytemuck::cast_slice(&data),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * 8),
            rows_per_image: Some(4),
        },
        cube.size(),
    );
    let cube_view = cube.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    // scale 0, bias 1: s = 1, the background alone
    let mut sky = alu(Sky::CLASSIC);
    sky.classic.background = Background::HostCubemap;
    sky.classic.scale = 0.0;
    sky.classic.bias = 1.0;
    let view = face_view(4, 8);
    let frame = SkyFrame::all_sky(view);
    let target = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba32Float, true);
    target.upload(&ctx.queue, &frame.color);
    target
        .write_depth(&ctx.device, &ctx.queue, &mut c, &frame.depth)
        .unwrap();
    let mut node = SkyNode::new(sky, None).unwrap();
    let targets = target.targets().unwrap();
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut c,
        view: &view,
    };
    // without the host's cubemap: a typed error
    assert!(matches!(
        node.prepare(&mut cx, &targets),
        Err(sfumato::Error::MissingInput { .. })
    ));
    let targets = targets.with_environment(&cube_view);
    node.prepare(&mut cx, &targets).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    node.encode(&mut enc, &targets).unwrap();
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue).unwrap();
    // the +Z face's view sees face 4's colour (0.4 in f16: 2⁻¹² relative) away from the face
    // borders, where filtering blends the neighbouring faces (seamless cube sampling)
    for y in 2..6 {
        for x in 2..6 {
            let p = out[y * 8 + x];
            assert!(
                (p[0] - 0.4).abs() < 2e-4 && (p[1] - 0.5).abs() < 1e-6,
                "{x},{y}: {p:?}"
            );
        }
    }
    ctx.check_errors().unwrap();
}
