//! The generated noise volume against the f64 reference (src/noise/reference.rs).

use std::sync::Arc;

use glam::DVec3;
use sfumato::noise::{NoiseFormat, NoiseProbe, NoiseProbeNode, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::View;
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::compare;
use sfumato_lab::harness::stability::{probe_reference, render_node};
use sfumato_lab::noise::reference::{noise4, texel_center};
use sfumato_lab::readback::read_rgba;

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn volume(ctx: &HeadlessContext, size: u32, format: NoiseFormat) -> NoiseVolume {
    let mut c = ShaderComposer::new().unwrap();
    let v = NoiseVolume::new(
        &ctx.device,
        &ctx.queue,
        &mut c,
        NoiseVolumeDesc { size, format },
    )
    .unwrap();
    ctx.check_errors().unwrap();
    v
}

fn reference_level0(size: u32) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity((size * size * size) as usize);
    for z in 0..size {
        for y in 0..size {
            for x in 0..size {
                out.push(noise4(DVec3::new(
                    texel_center(x, size),
                    texel_center(y, size),
                    texel_center(z, size),
                )));
            }
        }
    }
    out
}

/// Largest |gpu - ref| in units of one 8-bit LSB after rounding the reference as
/// pack4x8unorm does (floor(0.5 + 255 v)).
fn worst_lsb(gpu: &[[f32; 4]], r: &[[f64; 4]], channels: usize) -> f64 {
    let mut worst = 0.0f64;
    for (g, r) in gpu.iter().zip(r) {
        for c in 0..channels {
            let q = (0.5 + 255.0 * r[c]).floor();
            worst = worst.max((f64::from(g[c]) * 255.0 - q).abs());
        }
    }
    worst
}

#[test]
fn rgba8_texels_within_one_lsb_of_f64() {
    let ctx = ctx();
    for size in [16, 64] {
        let v = volume(&ctx, size, NoiseFormat::Rgba8Unorm);
        let gpu = read_rgba(&ctx.device, &ctx.queue, v.texture(), 0).unwrap();
        let r = reference_level0(size);
        let w = worst_lsb(&gpu, &r, 4);
        // f32 evaluation vs f64 can only move a value across a rounding boundary: <= 1 LSB.
        assert!(w <= 1.0 + 1e-3, "size {size}: worst {w} LSB");
        // and almost every texel is exact
        let exact = gpu
            .iter()
            .zip(&r)
            .flat_map(|(g, r)| {
                (0..4).map(move |c| {
                    (f64::from(g[c]) * 255.0 - (0.5 + 255.0 * r[c]).floor()).abs() < 1e-3
                })
            })
            .filter(|&e| e)
            .count();
        assert!(
            exact as f64 >= 0.999 * (gpu.len() * 4) as f64,
            "only {exact} exact"
        );
    }
}

#[test]
fn r8_and_rgba16f_texels_match_f64() {
    let ctx = ctx();
    let r = reference_level0(32);
    let v8 = volume(&ctx, 32, NoiseFormat::R8Unorm);
    let g8 = read_rgba(&ctx.device, &ctx.queue, v8.texture(), 0).unwrap();
    assert!(worst_lsb(&g8, &r, 1) <= 1.0 + 1e-3);
    let v16 = volume(&ctx, 32, NoiseFormat::Rgba16Float);
    let g16 = read_rgba(&ctx.device, &ctx.queue, v16.texture(), 0).unwrap();
    for (g, r) in g16.iter().zip(&r) {
        for c in 0..4 {
            // one f16 ulp at the value (values in [0,1]; ulp of [2^-k, 2^-k+1) is 2^-(k+10))
            let ulp = 2f64.powi(r[c].max(1e-4).log2().floor() as i32 - 10);
            assert!(
                (f64::from(g[c]) - r[c]).abs() <= ulp,
                "{} vs {} (ulp {ulp})",
                g[c],
                r[c]
            );
        }
    }
}

#[test]
fn mips_present_and_box_averaged() {
    let ctx = ctx();
    let size = 32;
    let v = volume(&ctx, size, NoiseFormat::Rgba8Unorm);
    assert_eq!(v.texture().mip_level_count(), 6);
    let mut prev = read_rgba(&ctx.device, &ctx.queue, v.texture(), 0).unwrap();
    for level in 1..6u32 {
        let s = size >> level;
        let ps = s * 2;
        let cur = read_rgba(&ctx.device, &ctx.queue, v.texture(), level).unwrap();
        assert_eq!(cur.len(), (s * s * s) as usize);
        for z in 0..s {
            for y in 0..s {
                for x in 0..s {
                    let mut avg = [0.0f64; 4];
                    for d in 0..8u32 {
                        let (dx, dy, dz) = (d & 1, (d >> 1) & 1, d >> 2);
                        let i = ((2 * z + dz) * ps * ps + (2 * y + dy) * ps + 2 * x + dx) as usize;
                        for (c, a) in avg.iter_mut().enumerate() {
                            *a += f64::from(prev[i][c]) / 8.0;
                        }
                    }
                    let g = cur[(z * s * s + y * s + x) as usize];
                    for c in 0..4 {
                        let lsb = (f64::from(g[c]) - avg[c]).abs() * 255.0;
                        assert!(lsb <= 1.0, "level {level} ({x},{y},{z}) c{c}: {lsb} LSB");
                    }
                }
            }
        }
        prev = cur;
    }
    // the last level is the mean of the whole volume: close to 0.5 for the fBm channels
    assert!(
        (f64::from(prev[0][0]) - 0.5).abs() < 0.05,
        "mean {}",
        prev[0][0]
    );
}

#[test]
fn channels_independent_and_in_range() {
    let ctx = ctx();
    let v = volume(&ctx, 64, NoiseFormat::Rgba8Unorm);
    let g = read_rgba(&ctx.device, &ctx.queue, v.texture(), 0).unwrap();
    let n = g.len() as f64;
    let mean: Vec<f64> = (0..4)
        .map(|c| g.iter().map(|p| f64::from(p[c])).sum::<f64>() / n)
        .collect();
    let cov = |a: usize, b: usize| {
        g.iter()
            .map(|p| (f64::from(p[a]) - mean[a]) * (f64::from(p[b]) - mean[b]))
            .sum::<f64>()
            / n
    };
    for a in 0..4 {
        for b in (a + 1)..4 {
            let corr = cov(a, b) / (cov(a, a) * cov(b, b)).sqrt();
            assert!(corr.abs() < 0.1, "channels {a},{b}: correlation {corr}");
        }
    }
    for c in 0..4 {
        let lo = g.iter().map(|p| p[c]).fold(f32::MAX, f32::min);
        let hi = g.iter().map(|p| p[c]).fold(f32::MIN, f32::max);
        assert!(lo >= 0.0 && hi <= 1.0);
        let want = if c < 3 { 0.4 } else { 0.25 };
        assert!(hi - lo > want, "channel {c} spans only [{lo}, {hi}]");
    }
    // 64^3 RGBA8 with mips: sum of (64>>l)^3 * 4 bytes
    let expect: u64 = (0..7).map(|l| (64u64 >> l).pow(3) * 4).sum();
    assert_eq!(v.bytes(), expect);
}

fn probe_error(ctx: &HeadlessContext, vol: &Arc<NoiseVolume>, offset: [f32; 2], slice: f32) -> f64 {
    let mut c = ShaderComposer::new().unwrap();
    let p = NoiseProbe {
        volume: vol.desc(),
        scale: [0.25, 0.25],
        offset,
        slice,
        ..NoiseProbe::DEFAULT
    };
    let node = NoiseProbeNode::new(p, Some(vol.clone())).unwrap();
    let (w, h) = (64, 64);
    let out = render_node(ctx, &mut c, Box::new(node), w, h, &View::default()).unwrap();
    let r = probe_reference(&p, w, h, f64::from(slice));
    let m = compare(&out, &r, w, 4);
    assert_eq!(m.nan_count + m.inf_count, 0);
    m.max_abs
}

#[test]
fn volume_wraps_seamlessly_on_every_face() {
    let ctx = ctx();
    let vol = Arc::new(volume(&ctx, 64, NoiseFormat::Rgba8Unorm));
    // interior window: u in [0.375, 0.625]^2, z = 0.5
    let interior = probe_error(&ctx, &vol, [0.375, 0.375], 0.5);
    // windows straddling the x = 0/1 face, the y face, both, and the z face
    let faces = [
        probe_error(&ctx, &vol, [-0.125, 0.375], 0.5),
        probe_error(&ctx, &vol, [0.375, -0.125], 0.5),
        probe_error(&ctx, &vol, [0.875, 0.875], 0.5),
        probe_error(&ctx, &vol, [0.375, 0.375], 0.0),
        probe_error(&ctx, &vol, [0.375, 0.375], 1.0 - 1.0 / 128.0),
    ];
    eprintln!("interior {interior}, faces {faces:?}");
    // Trilinear reconstruction of a 64^3 volume vs the continuous function: a few hundredths.
    assert!(interior < 0.08, "interior error {interior}");
    for (i, f) in faces.iter().enumerate() {
        assert!(
            *f < 1.5 * interior.max(0.02),
            "face window {i}: {f} vs interior {interior}"
        );
    }
}

#[test]
fn alu_probe_matches_f64_at_odd_size() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let p = NoiseProbe {
        scale: [1.7, 0.9],
        offset: [-3.25, 11.5],
        slice: 0.3,
        ..NoiseProbe::ALU
    };
    let node = NoiseProbeNode::new(p, None).unwrap();
    let (w, h) = (67, 45);
    let out = render_node(&ctx, &mut c, Box::new(node), w, h, &View::default()).unwrap();
    let r = probe_reference(&p, w, h, 0.3);
    let m = compare(&out, &r, w, 4);
    assert_eq!(m.nan_count + m.inf_count, 0);
    eprintln!("ALU vs f64: {m:?}");
    // Error analysis (the bound must hold on any conforming adapter, not one driver's figure):
    // - the coordinate u = uv·scale + offset is f32 on both sides, but the GPU may fuse the
    //   multiply-add (one rounding where the reference mirrors two) and WGSL allows 2.5 ulp for
    //   the division uv = (x + 0.5)/w: |δu| ≤ 1.5·ulp(|u|max) + |scale|·2.5·ulp(1);
    // - the noise moves by at most G·|δu|, G the largest |∂f/∂ux| + |∂f/∂uy| of any channel
    //   over the image, measured here on the f64 reference (central differences);
    // - evaluating the four octaves in f32: ≈ 30 rounded operations per octave on values ≤ 1,
    //   E ≤ 4·32·2⁻²⁴.
    // lavapipe measures 3.4e-7 max abs, 9.2e-8 rel RMSE; an NVIDIA H200 (85532a6) 6.1e-6.
    let ulp = |x: f64| 2f64.powi(x.abs().max(f64::MIN_POSITIVE).log2().floor() as i32 - 23);
    let u_max =
        f64::from(p.offset[0].abs() + p.scale[0]).max(f64::from(p.offset[1].abs() + p.scale[1]));
    let s_max = f64::from(p.scale[0].max(p.scale[1]));
    let du = 1.5 * ulp(u_max) + s_max * 2.5 * ulp(1.0);
    let d = 1e-4;
    let mut g = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let ux = f64::from(((x as f32 + 0.5) / w as f32) * p.scale[0] + p.offset[0]);
            let uy = f64::from(((y as f32 + 0.5) / h as f32) * p.scale[1] + p.offset[1]);
            let at = |dx: f64, dy: f64| noise4(DVec3::new(ux + dx, uy + dy, 0.3));
            let (xp, xm, yp, ym) = (at(d, 0.0), at(-d, 0.0), at(0.0, d), at(0.0, -d));
            for c in 0..4 {
                g = g.max(((xp[c] - xm[c]).abs() + (yp[c] - ym[c]).abs()) / (2.0 * d));
            }
        }
    }
    let bound = g * du + 128.0 * 2f64.powi(-24);
    let rms_ref = (r.iter().flatten().map(|v| v * v).sum::<f64>() / (r.len() * 4) as f64).sqrt();
    eprintln!("G = {g:.2}, |δu| ≤ {du:.2e}: max abs bound {bound:.2e}");
    assert!(
        m.max_abs < bound,
        "ALU vs f64 max abs {} ≥ {bound}",
        m.max_abs
    );
    assert!(
        m.rel_rmse < bound / rms_ref,
        "rel rmse {} ≥ {}",
        m.rel_rmse,
        bound / rms_ref
    );
    // and the bound still tells a wrong coordinate: half a pixel off moves the noise by ~G/2w
    assert!(bound < 0.5 * g * f64::from(p.scale[0]) / f64::from(w));
}
