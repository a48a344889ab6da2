#![cfg(feature = "glow")]
//! Glow: GPU output against independent CPU f64 kernels, pruning, validation and extremes.
//! Bounds were set on Mesa lavapipe (llvmpipe, Vulkan); each comment gives the measured value.

use bevy_ecs::world::World;
use sfumato::effects::glow::{
    classic_offsets, first_mip_factor, mip_sizes, mip_sizes_max, Glow, GlowComposite, GlowNode,
    GlowTier, MipFormat, F16_MAX,
};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::{Error, Scene, View};
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::glow::reference::{bloom_sigmas_for, composite, glow_reference, glow_term};
use sfumato_lab::glow::{
    bench_scene, render_glow, render_glow_in_place, render_glow_with, RenderOptions,
};
use sfumato_lab::harness::{compare, Offscreen};
use sfumato_lab::{render_once, RenderOnce};

const F16: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const F32: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn black(n: usize) -> Vec<[f32; 4]> {
    vec![[0.0, 0.0, 0.0, 1.0]; n]
}

/// Passes a bloom of `n` levels records: Rgba16Float mips one pass `bloom` (every dispatch);
/// Rg11b10 chains one pass per dispatch (down1..n, up(n−1)..up1, composite; each mip-writing
/// one but up1 is followed by a staging copy).
fn bloom_passes(n: usize, rg11b10: bool) -> u32 {
    match (n, rg11b10) {
        (_, false) => 1,
        (1, true) => 2,
        (_, true) => 2 * n as u32,
    }
}

/// The up steps of the default fused chain of `n` levels (n ≥ 4) as the node documents them:
/// from U_{n−1} (the tail's, 1-based) chains of up to 3 steps ending at U_1 or above (a
/// single step where one is left); returns the 1-based level each up dispatch writes.
fn fused_up_writes(n: usize) -> Vec<usize> {
    let (mut t, mut v) = (n - 1, Vec::new());
    while t > 1 {
        let m = 3.min(t - 1);
        t -= if m >= 2 { m } else { 1 };
        v.push(t);
    }
    v
}

/// Dispatches of the default `n`-level Rgba16Float bloom (n ≥ 4): down1, the levels 2..n−2
/// two per dispatch, the tail (levels n−1, n and U_{n−1}), the up steps, the composite.
fn fused_dispatches(n: usize) -> usize {
    1 + (n - 3).div_ceil(2) + 1 + fused_up_writes(n).len() + 1
}

/// Texture bytes of the default fused `n`-level Rgba16Float chain (n ≥ 4), 8 bytes per texel:
/// the down levels 1..n−2 (1-based; n−1 and n live in the tail's shared memory), U_{n−1} (the
/// tail's) and the level each up dispatch writes.
fn fused_chain_bytes(levels: &[[u32; 2]]) -> u64 {
    let n = levels.len();
    let texel = |k: usize| u64::from(levels[k - 1][0] * levels[k - 1][1]) * 8;
    let down: u64 = (1..=n - 2).map(texel).sum();
    let ups: u64 = fused_up_writes(n).into_iter().map(texel).sum();
    down + texel(n - 1) + ups
}

/// Uniform bytes of a bloom of `dispatches` dispatches (one 256 B slot each).
fn uniform_bytes(dispatches: usize) -> u64 {
    dispatches as u64 * 256
}

/// The largest |rgb| of `reference` and the largest per-channel difference of `out` from it
/// over that peak; panics on a non-finite channel of either (`what` names the case).
fn diff_over_peak(out: &[[f32; 4]], reference: &[[f32; 4]], what: &str) -> (f64, f64) {
    let peak = reference
        .iter()
        .flat_map(|p| p[..3].iter().map(|&v| f64::from(v).abs()))
        .fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (i, (a, b)) in out.iter().zip(reference).enumerate() {
        for c in 0..4 {
            assert!(
                a[c].is_finite() && b[c].is_finite(),
                "{what} pixel {i}: {a:?} {b:?}"
            );
            worst = worst.max(f64::from(a[c] - b[c]).abs() / peak);
        }
    }
    (peak, worst)
}

/// The glow term alone: black color, `scene` as a separate source; returns (gpu, f64 ref).
fn glow_only(
    ctx: &HeadlessContext,
    glow: Glow,
    scene: &[[f32; 4]],
    w: u32,
    h: u32,
    format: wgpu::TextureFormat,
) -> (Vec<[f32; 4]>, Vec<[f64; 4]>) {
    let b = black(scene.len());
    let (out, _) = render_glow(ctx, glow, &b, Some(scene), w, h, format).unwrap();
    let r = composite(&b, &glow_term(scene, w, h, &glow), &glow);
    (out, r)
}

/// A smooth scene (Gaussian blobs, no sub-4-pixel detail) at `w × h`.
fn smooth(w: u32, h: u32) -> Vec<[f32; 4]> {
    let mut v = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (u, t) = (
                (f64::from(x) + 0.5) / f64::from(w),
                (f64::from(y) + 0.5) / f64::from(h),
            );
            let b1 = 12.0 * (-((u - 0.35).powi(2) + (t - 0.5).powi(2)) * 150.0).exp();
            let b2 = 3.0 * (-((u - 0.7).powi(2) + (t - 0.3).powi(2)) * 400.0).exp();
            v.push([
                (b1 + 0.2 * b2) as f32,
                (0.6 * b1 + b2) as f32,
                (0.2 * b1 + 2.0 * b2 + 0.01) as f32,
                1.0,
            ]);
        }
    }
    v
}

/// The L2 norm (over pixels and the 3 colour channels) of a per-pixel bound on how far
/// Classic's glow term `intensity · Σ_i w_i · max(bilinear(src, p + o_i), 0)` can move when
/// every bilinear tap's 1D interpolation weights are off by at most `dw` (per axis) and its
/// arithmetic rounds with a relative error of at most `eps` of the footprint's largest texel.
///
/// For one tap at texel coordinate `q` (footprint `t00, t10, t01, t11`, fractions `a`, `b`),
/// weights `â = a + α`, `b̂ = b + β` with `|α|, |β| ≤ dw` change the value by
/// `α·((1−b)(t10−t00) + b(t11−t01)) + β·((1−a)(t01−t00) + a(t11−t10)) + αβ·(t00−t10−t01+t11)`,
/// so `|Δ| ≤ dw·(Dx + Dy) + dw²·|t00 − t10 − t01 + t11|` with `Dx`, `Dy` the largest
/// differences along each axis; `max(·, 0)` is 1-Lipschitz and the taps add with weights `w_i`.
fn classic_tap_error_norm(scene: &[[f32; 4]], w: u32, h: u32, g: &Glow, dw: f64, eps: f64) -> f64 {
    let taps = classic_offsets(g.taps, f64::from(g.radius));
    let texel = |x: i64, y: i64, c: usize| {
        let (x, y) = (x.clamp(0, i64::from(w) - 1), y.clamp(0, i64::from(h) - 1));
        f64::from(scene[(y * i64::from(w) + x) as usize][c]).max(0.0)
    };
    let mut sum2 = 0.0;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut bound = 0.0;
                for t in &taps {
                    let qx = f64::from(x) + 0.5 + t[0] - 0.5;
                    let qy = f64::from(y) + 0.5 + t[1] - 0.5;
                    let (i, j) = (qx.floor() as i64, qy.floor() as i64);
                    let (t00, t10) = (texel(i, j, c), texel(i + 1, j, c));
                    let (t01, t11) = (texel(i, j + 1, c), texel(i + 1, j + 1, c));
                    let dx = (t10 - t00).abs().max((t11 - t01).abs());
                    let dy = (t01 - t00).abs().max((t11 - t10).abs());
                    let m = t00.max(t10).max(t01).max(t11);
                    bound +=
                        t[2] * (dw * (dx + dy) + dw * dw * (t00 - t10 - t01 + t11).abs() + eps * m);
                }
                sum2 += (f64::from(g.intensity) * bound).powi(2);
            }
        }
    }
    sum2.sqrt()
}

/// The L2 norm over pixels and the first `channels` channels.
fn l2(r: &[[f64; 4]], channels: usize) -> f64 {
    r.iter()
        .flat_map(|p| p[..channels].iter().map(|v| v * v))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn classic_matches_the_same_taps_in_f64() {
    let ctx = ctx();
    let (w, h) = (96, 64);
    let scene = bench_scene(w, h);
    // (format, taps, radius); lavapipe measured 4.7e-4, 4.3e-4 (F16), 3.6e-6, 4.9e-6 (F32); an
    // NVIDIA H200 (Vulkan) 5.1e-3 for the first F16 row.
    for (format, taps, radius) in [
        (F16, 13, 8.0),
        (F16, 49, 20.0),
        (F32, 13, 8.0),
        (F32, 5, 2.5),
    ] {
        let g = Glow {
            taps,
            radius,
            ..Glow::CLASSIC
        };
        // Error analysis of the path, as a relative L2 bound (the metric is ‖out − ref‖ / ‖ref‖):
        // - F16 (Rgba16Float source, hardware bilinear): the texture unit may quantise each
        //   1D weight to 8 fractional bits (NVIDIA does; lavapipe uses f32), |Δw| ≤ 2⁻⁹ per
        //   axis, giving ρ = ‖B(2⁻⁹)‖ / ‖ref‖ (classic_tap_error_norm); the f16 store rounds
        //   each value by ≤ 2⁻¹¹ of itself (≤ 2⁻¹¹ (1 + ρ) of ‖ref‖); the f32 sum of `taps`
        //   weighted taps adds ≤ (taps + 2)·2⁻²⁴ of the footprint maxima.
        // - F32 (Rgba32Float, manual bilinear in the shader): the fractions come from
        //   `p + 0.5 + o` in f32, |Δw| ≤ 2⁻²³ (max(w, h) + radius) (the position's rounding and
        //   the offset's f64 → f32 rounding); three `mix` a tap round by ≤ 9·2⁻²⁴ of the
        //   footprint maximum, the sum by (taps + 2)·2⁻²⁴; the f32 store by 2⁻²⁴.
        let (dw, eps, store) = if format == F16 {
            (
                2f64.powi(-9),
                f64::from(taps + 2) * 2f64.powi(-24),
                2f64.powi(-11),
            )
        } else {
            let pos = f64::from(w.max(h)) + f64::from(radius);
            (
                pos * 2f64.powi(-23),
                f64::from(taps + 11) * 2f64.powi(-24),
                2f64.powi(-24),
            )
        };
        let e = classic_tap_error_norm(&scene, w, h, &g, dw, eps);
        let (out, r) = glow_only(&ctx, g, &scene, w, h, format);
        let rho = e / l2(&r, 3);
        let bound = rho + store * (1.0 + rho);
        let m = compare(&out, &r, w, 3);
        println!("classic {format:?} taps {taps} r {radius}: glow-only {m:?}, bound {bound:.2e}");
        assert_eq!(m.nan_count + m.inf_count, 0);
        assert!(
            m.rel_rmse < bound,
            "{format:?} {taps} {radius}: {m:?} bound {bound}"
        );
        // the whole node (color as its own source, additive): the same absolute tap error over
        // the larger reference, the store's rounding relative to the output (4 channels; the
        // alpha passes through exactly)
        let (full, _) = render_glow(&ctx, g, &scene, None, w, h, format).unwrap();
        let rf = glow_reference(&scene, None, w, h, &g);
        let rho_f = e / l2(&rf, 4);
        let bound_f = rho_f + store * (1.0 + rho_f);
        let mf = compare(&full, &rf, w, 4);
        println!("classic {format:?} taps {taps} r {radius}: full {mf:?}, bound {bound_f:.2e}");
        assert!(
            mf.rel_rmse < bound_f,
            "full {format:?}: {mf:?} bound {bound_f}"
        );
    }
}

#[test]
fn bloom_matches_its_explicit_sum_of_gaussians() {
    let ctx = ctx();
    let (w, h) = (256, 144);
    let scene = bench_scene(w, h);
    let smooth_img = smooth(w, h);
    let linear = Glow {
        firefly_guard: false,
        ..Glow::NATURAL
    };
    // (name, glow, image, bound). Measured on lavapipe at 256×144 in the comments; the 6-mip
    // levels (σ up to 78 px) reach past this small frame, so borders dominate here. The same
    // bench scene at 960×540 measured 0.66 % (default) and at 1920×1080 0.44 % (default,
    // Karis) / 0.48 % (linear chain) on lavapipe: the 2 % target is for that row.
    let cases = [
        ("linear chain, smooth", linear, &smooth_img, 0.035), // 2.60 %
        ("linear chain, bench scene", linear, &scene, 0.06),  // 4.88 % (firefly: kernel shape)
        ("default (Karis), smooth", Glow::NATURAL, &smooth_img, 0.035), // 2.60 %
        ("default (Karis), bench scene", Glow::NATURAL, &scene, 0.045), // 3.45 %
        (
            "linear, 3 mips, bench",
            Glow { mips: 3, ..linear },
            &scene,
            0.045, // 3.56 %
        ),
        (
            "rg11b10 linear, smooth",
            Glow {
                mip_format: MipFormat::Rg11b10Ufloat,
                ..linear
            },
            &smooth_img,
            0.035, // 2.62 %
        ),
    ];
    for (name, g, img, bound) in cases {
        let (out, r) = glow_only(&ctx, g, img, w, h, F16);
        let m = compare(&out, &r, w, 3);
        println!("bloom {name}: {m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0, "{name}");
        assert!(m.rel_rmse < bound, "{name}: {m:?}");
    }
}

/// Rg11b10 chains on a device that storage-writes the format (lavapipe does) store their levels
/// directly and fuse as Rgba16Float chains do (one pass); forced onto the staging buffer they
/// take one pass per dispatch. Both agree with the f64 kernel and with each other, and stay
/// finite on f16-max input.
#[test]
fn rg11b10_direct_and_staged_chains_agree() {
    let ctx = ctx();
    assert!(
        ctx.rg11b10_storage(),
        "this test needs Rg11b10Ufloat storage writes (lavapipe has them)"
    );
    let linear = Glow {
        firefly_guard: false,
        mip_format: MipFormat::Rg11b10Ufloat,
        ..Glow::NATURAL
    };
    let f16_max: Vec<[f32; 4]> = (0..64 * 48)
        .map(|i| {
            if i % 5 == 0 {
                [F16_MAX; 4]
            } else {
                [0.5, 0.25, 0.0, 1.0]
            }
        })
        .collect();
    // (name, glow, w, h, image, bound against the kernel, bound between the paths); lavapipe
    // values in the comments (direct / staged against the kernel; between the paths). The
    // f16-max frame is judged by finiteness, bounds and the paths' agreement: its levels clamp
    // at the format's maximum, which the kernel does not model (12.5 % on both paths).
    let cases = [
        // 2.62 % / 2.62 %; 0.10 %
        (
            "smooth",
            linear,
            256,
            144,
            smooth(256, 144),
            Some(0.035),
            0.005,
        ),
        // 3.47 % / 3.47 %; 0.086 %
        (
            "bench scene, Karis",
            Glow::NATURAL_RG11B10,
            256,
            144,
            bench_scene(256, 144),
            Some(0.045),
            0.005,
        ),
        // 2.61 % / 2.63 %; 0.11 %
        (
            "odd 255x143",
            linear,
            255,
            143,
            smooth(255, 143),
            Some(0.035),
            0.005,
        ),
        // 5.1e-3: each staged level is rounded to Rg11b10's 6/6/5 mantissa bits (≤ 2⁻⁷
        // relative) where the fused chain keeps D_4, D_5 and U_3 in f32
        (
            "f16 max",
            Glow::NATURAL_RG11B10,
            64,
            48,
            f16_max,
            None,
            0.01,
        ),
    ];
    for (name, g, w, h, img, bound, between) in cases {
        let b = black(img.len());
        let r = composite(&b, &glow_term(&img, w, h, &g), &g);
        let run = |store: bool| {
            let opts = RenderOptions {
                rg11b10_storage: Some(store),
                ..RenderOptions::default()
            };
            render_glow_with(&ctx, g, &b, Some(&img), [w, h], F16, opts).unwrap()
        };
        let ((direct, sd), (staged, ss)) = (run(true), run(false));
        let levels = mip_sizes(w, h, g.mips);
        assert_eq!(
            sd.passes_per_frame,
            bloom_passes(levels.len(), false),
            "{name}"
        );
        assert_eq!(
            ss.passes_per_frame,
            bloom_passes(levels.len(), true),
            "{name}"
        );
        // the fused chain keeps its last two levels in shared memory and needs no staging
        // buffer: fewer bytes than the staged chain
        assert!(sd.gpu_bytes < ss.gpu_bytes, "{name}: {sd:?} {ss:?}");
        let md = compare(&direct, &r, w, 3);
        let ms = compare(&staged, &r, w, 3);
        let r_staged: Vec<[f64; 4]> = staged.iter().map(|p| p.map(f64::from)).collect();
        let mb = compare(&direct, &r_staged, w, 3);
        println!("rg11b10 {name}: direct {md:?}\n  staged {ms:?}\n  between {mb:?}");
        for m in [&md, &ms] {
            assert_eq!(m.nan_count + m.inf_count, 0, "{name}");
            assert!(m.max_value <= f64::from(F16_MAX), "{name}: {m:?}");
            if let Some(bound) = bound {
                assert!(m.rel_rmse < bound, "{name}: {m:?}");
            }
        }
        assert!(mb.rel_rmse < between, "{name}: {mb:?}");
    }
}

#[test]
fn intensity_zero_records_no_pass_and_leaves_color_bit_exact() {
    let ctx = ctx();
    let (w, h) = (37, 21);
    let scene = bench_scene(w, h);
    for tier in [GlowTier::Classic, GlowTier::Bloom] {
        let g = Glow {
            tier,
            intensity: 0.0,
            ..Glow::NATURAL
        };
        let (out, stats) = render_glow(&ctx, g, &scene, None, w, h, F16).unwrap();
        assert_eq!(stats.passes_per_frame, 0);
        assert_eq!(stats.pipelines, 0);
        assert_eq!(stats.gpu_bytes, 0);
        assert!(out
            .iter()
            .zip(&scene)
            .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits)));
    }
}

#[test]
fn scene_with_only_glow_has_no_noise_volume() {
    let ctx = ctx();
    let mut world = World::new();
    world.spawn(Glow::NATURAL);
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.noise_volume().is_none());
    assert_eq!(scene.nodes().len(), 1);
    assert_eq!(scene.stats().pipelines, 0, "built on first use");
    let (w, h) = (64, 40);
    let target = Offscreen::new(&ctx.device, w, h, F16, false);
    target.upload(&ctx.queue, &bench_scene(w, h));
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    scene
        .render(
            &ctx.device,
            &ctx.queue,
            &View::default(),
            &mut enc,
            &target.targets().unwrap(),
        )
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    ctx.check_errors().unwrap();
    let s = scene.stats();
    assert!(!s.noise_volume);
    assert!(scene.noise_volume().is_none());
    // the default 5 levels (64×40 is below 2 × 512: level 1 is the target halved)
    let levels = mip_sizes(w, h, 5);
    assert_eq!(levels.len(), 5);
    assert_eq!(s.passes_per_frame, bloom_passes(5, false));
    // down1, a down pair, the tail, an up chain ending at U_1, the composite
    assert_eq!(s.pipelines, 5);
    // [copy, only without read_write] + the fused chain's textures + uniforms
    let chain = fused_chain_bytes(&levels);
    assert_eq!(fused_dispatches(5), 5);
    assert_eq!(fused_up_writes(5), [1]);
    assert_eq!(fused_up_writes(6), [2, 1]);
    assert_eq!(fused_up_writes(4), [1]);
    let copy = if target.read_write {
        0
    } else {
        u64::from(w * h) * 8
    };
    assert_eq!(s.gpu_bytes, copy + chain + uniform_bytes(5), "{s:?}");
    // no glow resource: no node
    let mut world = World::new();
    let scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.nodes().is_empty());
}

#[test]
fn invalid_parameters_are_typed_errors_before_gpu_work() {
    let ctx = ctx();
    let bad = [
        (
            "intensity",
            Glow {
                intensity: -1.0,
                ..Glow::NATURAL
            },
        ),
        (
            "intensity",
            Glow {
                intensity: f32::NAN,
                ..Glow::CLASSIC
            },
        ),
        (
            "intensity",
            Glow {
                intensity: 2.0,
                composite: GlowComposite::EnergyConserving,
                ..Glow::NATURAL
            },
        ),
        (
            "taps",
            Glow {
                taps: 0,
                ..Glow::CLASSIC
            },
        ),
        (
            "taps",
            Glow {
                taps: 65,
                ..Glow::CLASSIC
            },
        ),
        (
            "radius",
            Glow {
                radius: f32::INFINITY,
                ..Glow::CLASSIC
            },
        ),
        (
            "threshold",
            Glow {
                threshold: f32::NAN,
                ..Glow::NATURAL
            },
        ),
        (
            "softness",
            Glow {
                softness: 1.5,
                ..Glow::NATURAL
            },
        ),
        (
            "mips",
            Glow {
                mips: 0,
                ..Glow::NATURAL
            },
        ),
        (
            "max_mip_dimension",
            Glow {
                max_mip_dimension: Some(0),
                ..Glow::NATURAL
            },
        ),
        (
            "max_mip_dimension",
            Glow {
                max_mip_dimension: Some(16385),
                ..Glow::NATURAL
            },
        ),
    ];
    for (field, g) in bad {
        match GlowNode::new(g) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
            Err(e) => panic!("{field}: wrong error {e}"),
            Ok(_) => panic!("{field}: accepted {g:?}"),
        }
        let mut world = World::new();
        world.spawn(g);
        assert!(matches!(
            Scene::build(&mut world, &ctx.device, &ctx.queue),
            Err(Error::InvalidParameter { .. })
        ));
    }
    let mut n = GlowNode::new(Glow::NATURAL).unwrap();
    assert!(n
        .set_params(Glow {
            taps: 0,
            ..Glow::NATURAL
        })
        .is_err());
    assert_eq!(*n.params(), Glow::NATURAL);
    assert_eq!(n.stats().gpu_bytes, 0);
}

#[test]
fn nan_and_inf_pixels_do_not_spread() {
    let ctx = ctx();
    let (w, h) = (64, 48);
    let mut img = smooth(w, h);
    let bad = [(20, 20), (21, 20), (40, 10), (5, 40)];
    img[20 * 64 + 20] = [f32::NAN; 4];
    img[20 * 64 + 21] = [f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1.0];
    img[10 * 64 + 40] = [f32::INFINITY; 4];
    img[40 * 64 + 5] = [f32::NEG_INFINITY, 1.0, 1.0, 1.0];
    for g in [
        Glow::CLASSIC,
        Glow::NATURAL,
        Glow {
            firefly_guard: false,
            ..Glow::NATURAL
        },
        Glow::NATURAL_RG11B10,
    ] {
        for format in [F16, F32] {
            let (out, _) = render_glow(&ctx, g, &img, None, w, h, format).unwrap();
            let r = glow_reference(&img, None, w, h, &g);
            let m = compare(&out, &r, w, 4);
            assert_eq!(m.nan_count + m.inf_count, 0, "{g:?} {format:?}");
            assert!(m.max_value <= f64::from(F16_MAX));
            // where the input was non-finite the output is finite: the glow alone (NaN) or the
            // clamped color plus glow (+Inf -> 65504).
            for (x, y) in bad {
                let i = y * 64 + x;
                assert!(
                    out[i].iter().all(|v| v.is_finite()),
                    "{x},{y}: {:?}",
                    out[i]
                );
            }
            let (o, e) = (f64::from(out[10 * 64 + 40][0]), r[10 * 64 + 40][0]);
            assert!((o - e).abs() <= 1e-3 * e + 64.0, "+Inf pixel: {o} vs {e}");
            // The sanitized image and the GPU agree everywhere. lavapipe: Classic 3.7e-4 (f16)
            // / 5e-8 (f32); Bloom 7.5e-3..7.9e-3.
            let bound = if g.tier == GlowTier::Classic {
                2e-3
            } else {
                5e-2
            };
            // +Inf -> 65504 dominates the norm; compare away from it as well.
            let masked: Vec<usize> = (0..out.len())
                .filter(|&i| {
                    let (x, y) = ((i % 64) as i32, (i / 64) as i32);
                    (x - 40).abs() > 12 || (y - 10).abs() > 12
                })
                .collect();
            let o2: Vec<[f32; 4]> = masked.iter().map(|&i| out[i]).collect();
            let r2: Vec<[f64; 4]> = masked.iter().map(|&i| r[i]).collect();
            let m2 = compare(&o2, &r2, w, 3);
            println!(
                "nan/inf {:?} {:?} {format:?}: {m:?} masked {m2:?}",
                g.tier, g.firefly_guard
            );
            assert!(
                m.rel_rmse < bound && m2.rel_rmse < 10.0 * bound,
                "{m:?} {m2:?}"
            );
        }
    }
}

#[test]
fn f16_max_input_stays_finite_and_bounded() {
    let ctx = ctx();
    let (w, h) = (33, 17);
    let img: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            if i % 3 == 0 {
                [F16_MAX; 4]
            } else {
                [0.5, 0.25, 0.0, 1.0]
            }
        })
        .collect();
    for g in [
        Glow::CLASSIC,
        Glow::NATURAL,
        Glow::NATURAL_RG11B10,
        Glow {
            intensity: 1e4,
            composite: GlowComposite::Additive,
            ..Glow::NATURAL
        },
    ] {
        for format in [F16, F32] {
            let (out, _) = render_glow(&ctx, g, &img, None, w, h, format).unwrap();
            let m = compare(&out, &glow_reference(&img, None, w, h, &g), w, 4);
            assert_eq!(m.nan_count + m.inf_count, 0);
            assert!(m.max_value <= f64::from(F16_MAX), "{m:?}");
        }
    }
}

#[test]
fn tiny_and_thin_targets_and_too_many_mips() {
    let ctx = ctx();
    for (w, h) in [(1, 1), (1, 45), (45, 1), (2, 3), (255, 143)] {
        let img = smooth(w, h);
        let g = Glow {
            mips: 16,
            firefly_guard: false,
            ..Glow::NATURAL
        };
        let levels = mip_sizes(w, h, 16);
        assert!(levels.iter().all(|l| l[0] >= 1 && l[1] >= 1));
        assert_eq!(*levels.last().unwrap(), [1, 1]);
        let (out, stats) = render_glow(&ctx, g, &img, None, w, h, F32).unwrap();
        assert_eq!(stats.passes_per_frame, bloom_passes(levels.len(), false));
        let m = compare(&out, &glow_reference(&img, None, w, h, &g), w, 3);
        println!("{w}x{h}: {} levels, {m:?}", levels.len());
        assert_eq!(m.nan_count + m.inf_count, 0);
        // full output (color passes through); lavapipe: ≤ 1.5e-2 (1×45)
        assert!(m.rel_rmse < 3e-2, "{w}x{h}: {m:?}");
        let c = Glow {
            taps: 13,
            ..Glow::CLASSIC
        };
        let (out, _) = render_glow(&ctx, c, &img, None, w, h, F32).unwrap();
        let m = compare(&out, &glow_reference(&img, None, w, h, &c), w, 3);
        assert!(m.rel_rmse < 1e-5, "classic {w}x{h}: {m:?}");
    }
}

#[test]
fn pipelines_and_memory_stable_over_frames() {
    let ctx = ctx();
    let mut composer = ShaderComposer::new().unwrap();
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(GlowNode::new(Glow::NATURAL).unwrap())];
    let a = Offscreen::new(&ctx.device, 40, 30, F16, false);
    let b = Offscreen::new(&ctx.device, 41, 29, F16, false);
    let view = View::default();
    let mut frame = |t: &Offscreen, nodes: &mut [Box<dyn EffectNode>]| {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let mut cx = PrepareContext {
            device: &ctx.device,
            queue: &ctx.queue,
            composer: &mut composer,
            view: &view,
        };
        run_nodes(nodes, &mut cx, &mut enc, &t.targets().unwrap()).unwrap();
        ctx.queue.submit([enc.finish()]);
        ctx.check_errors().unwrap();
        nodes[0].stats()
    };
    let s1 = frame(&a, &mut nodes);
    for _ in 0..3 {
        assert_eq!(frame(&a, &mut nodes), s1);
    }
    assert_eq!(s1.pipelines, 5);
    let s2 = frame(&b, &mut nodes);
    assert_eq!(s2.pipelines, 5, "a size change builds no pipeline");
    assert_ne!(s2.gpu_bytes, s1.gpu_bytes, "textures follow the size");
    assert_eq!(frame(&b, &mut nodes), s2);
}

#[test]
fn energy_conserving_composite_keeps_total_energy() {
    let ctx = ctx();
    let (w, h) = (128, 96);
    // content well inside the frame, so clamp-to-edge adds (almost) nothing
    let img: Vec<[f32; 4]> = (0..w * h)
        .map(|i| {
            let (x, y) = (f64::from(i % w) - 64.0, f64::from(i / w) - 48.0);
            let v = 20.0 * (-(x * x + y * y) / 30.0).exp();
            [v as f32, (0.5 * v) as f32, 0.0, 1.0]
        })
        .collect();
    let total = |p: &[[f32; 4]]| -> f64 { p.iter().map(|c| f64::from(c[0] + c[1])).sum() };
    let e_in = total(&img);
    for g in [
        Glow {
            intensity: 1.0,
            ..Glow::NATURAL
        },
        Glow {
            intensity: 0.5,
            firefly_guard: false,
            mips: 4,
            ..Glow::NATURAL
        },
        Glow {
            intensity: 1.0,
            composite: GlowComposite::EnergyConserving,
            ..Glow::CLASSIC
        },
    ] {
        let (out, _) = render_glow(&ctx, g, &img, None, w, h, F32).unwrap();
        let ratio = total(&out) / e_in;
        println!(
            "{:?} karis {} i {}: energy ratio {ratio}",
            g.tier, g.firefly_guard, g.intensity
        );
        // documented: ≤ 1 + 1e-3 away from the borders (the Karis guard only removes energy).
        // lavapipe: 0.925 (Karis, i = 1), 0.9982 (linear, 4 mips, i = 0.5), 1.0000001 (Classic).
        assert!(ratio <= 1.0 + 1e-3, "{g:?}: {ratio}");
        if g.mips <= 4 || g.tier == GlowTier::Classic {
            assert!(ratio > 0.995, "{g:?}: {ratio}");
        }
    }
}

#[test]
fn separate_glow_source_is_blurred_onto_the_color() {
    let ctx = ctx();
    let (w, h) = (160, 96);
    let color = smooth(w, h);
    let source = bench_scene(w, h);
    let thresholded = Glow {
        mips: 4,
        ..Glow::THRESHOLDED
    };
    for g in [Glow::CLASSIC, thresholded] {
        let (out, _) = render_glow(&ctx, g, &color, Some(&source), w, h, F32).unwrap();
        let r = glow_reference(&color, Some(&source), w, h, &g);
        let m = compare(&out, &r, w, 3);
        println!("separate source {:?}: {m:?}", g.tier);
        // lavapipe: 8.5e-6 (Classic), 2.1e-2 (thresholded bloom, 4 mips)
        let bound = if g.tier == GlowTier::Classic {
            5e-5
        } else {
            0.04
        };
        assert!(m.rel_rmse < bound, "{m:?}");
    }
}

#[test]
fn bloom_max_mip_dimension_matches_its_kernel() {
    let ctx = ctx();
    let (w, h) = (256, 144);
    let scene = bench_scene(w, h);
    let smooth_img = smooth(w, h);
    let max64 = Glow {
        max_mip_dimension: Some(64),
        mips: 6,
        ..Glow::NATURAL
    };
    // 256×144 with max 64: f = 4, level 1 is 64×36, six levels down to 2×2.
    assert_eq!(first_mip_factor(w, h, Some(64)), 4);
    let levels = mip_sizes_max(w, h, 6, Some(64));
    assert_eq!(levels[0], [64, 36]);
    assert_eq!(levels.len(), 6);
    let linear = Glow {
        firefly_guard: false,
        ..max64
    };
    // (name, glow, image, bound), measured on lavapipe in the comments. The six levels reach
    // σ_6 = 157 px here (f/2 = 2 times the default chain's), past this 256×144 frame, so the
    // clamp-to-edge borders dominate, as for the default chain on a 128×72 frame (same level
    // sizes: 10.9 %). The same scene at 1024×576 with max 256 (f = 4) measured 0.96 % (Karis),
    // and 960×540 with max 240 (f = 4) 1.01 % against 0.66 % for the default chain.
    let cases = [
        ("max 64 (Karis), bench scene", max64, &scene, 0.10), // 8.24 %
        ("max 64 linear, smooth", linear, &smooth_img, 0.09), // 7.02 %
        (
            "max 64, 3 mips (Karis), bench scene",
            Glow { mips: 3, ..max64 },
            &scene,
            0.03, // 2.18 %
        ),
        (
            "max 64 rg11b10 linear, smooth",
            Glow {
                mip_format: MipFormat::Rg11b10Ufloat,
                ..linear
            },
            &smooth_img,
            0.09, // 7.18 %
        ),
    ];
    for (name, g, img, bound) in cases {
        let (out, r) = glow_only(&ctx, g, img, w, h, F16);
        let m = compare(&out, &r, w, 3);
        println!("bloom {name}: {m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0, "{name}");
        assert!(m.rel_rmse < bound, "{name}: {m:?}");
    }
    // the whole node and its stats (both composite paths): 3 passes, the smaller chain in
    // gpu_bytes
    let chain = fused_chain_bytes(&levels);
    for in_place in [true, false] {
        if in_place && !ctx.color_read_write(F16) {
            continue;
        }
        let (full, stats) =
            render_glow_in_place(&ctx, max64, &scene, None, w, h, F16, in_place).unwrap();
        let mf = compare(&full, &glow_reference(&scene, None, w, h, &max64), w, 4);
        println!("bloom max 64 full node (in place {in_place}): {mf:?}");
        assert!(mf.rel_rmse < 2e-3, "{mf:?}"); // 7.2e-4 (the color passes through)
        assert_eq!(stats.passes_per_frame, bloom_passes(levels.len(), false));
        assert_eq!(stats.pipelines, 7);
        let copy = if in_place { 0 } else { u64::from(w * h) * 8 };
        assert_eq!(
            stats.gpu_bytes,
            copy + chain + uniform_bytes(fused_dispatches(6)),
            "{stats:?}"
        );
    }
    // a max that the target already fits (f = 2) is the default chain, bit for bit
    let fits = Glow {
        max_mip_dimension: Some(128),
        ..Glow::NATURAL
    };
    let (a, _) = render_glow(&ctx, fits, &scene, None, w, h, F16).unwrap();
    let (b, _) = render_glow(&ctx, Glow::NATURAL, &scene, None, w, h, F16).unwrap();
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
}

/// The chain's impulse response has the documented widths at first-level factors 4 and 8:
/// `σ_k² = (f/2)² · 4.5 (4^k − 1)/3` (averaged over the `f` sub-texel phases of the impulse),
/// mass 1 and no shift. One 2048×1 frame per (f, mips) holds an impulse at every phase.
#[test]
fn bloom_max_mip_dimension_impulse_widths() {
    let ctx = ctx();
    let (w, h) = (2048u32, 1u32);
    for (max, f) in [(512u32, 4u32), (256, 8)] {
        assert_eq!(first_mip_factor(w, h, Some(max)), f);
        let centers: Vec<usize> = (0..f).map(|i| (128 + 240 * i + i % f) as usize).collect();
        let mut img = black(w as usize);
        for &c in &centers {
            img[c] = [1.0, 1.0, 1.0, 1.0];
        }
        // (variance, its error bound) of the mean-of-levels response of n − 1 levels
        let (mut prev, mut prev_err) = (0.0, 0.0);
        for n in 1..=2u32 {
            let g = Glow {
                intensity: 1.0,
                composite: GlowComposite::Additive,
                firefly_guard: false,
                mips: n,
                max_mip_dimension: Some(max),
                ..Glow::NATURAL
            };
            let (out, _) = render_glow(&ctx, g, &black(w as usize), Some(&img), w, h, F32).unwrap();
            let (mut var, mut mass, mut shift) = (0.0, 0.0, 0.0f64);
            for &c in &centers {
                let win = (c - 120..=c + 120).map(|x| (x as f64 - c as f64, f64::from(out[x][0])));
                let m: f64 = win.clone().map(|(_, v)| v).sum();
                mass += m / f64::from(f);
                shift += win.clone().map(|(d, v)| d * v).sum::<f64>() / m / f64::from(f);
                var += win.map(|(d, v)| d * d * v).sum::<f64>() / m / f64::from(f);
            }
            // mean variance of n levels → variance of level n
            let sigma2 = f64::from(n) * var - f64::from(n - 1) * prev;
            let expect = bloom_sigmas_for(n as usize, f)[n as usize - 1].powi(2);
            // Error bound of the measured variance `var` of this n-level response (1D: the
            // target is one row, so only x positions matter; down1 loads the Rgba32Float
            // source's texels and the downsamples sample at texel corners, fraction ½, exact
            // in any fixed-point format):
            // - every linear sample at a non-corner position (the composite's 4-sample tent of
            //   U_1, whose texels are f px wide, and each up step's tent of level k + 1, texels
            //   2^k·f px) may land up to 2⁻⁹ of a texel off (8-bit sample fractions, NVIDIA;
            //   lavapipe is exact). A pixel's value is then the response sampled up to
            //   ε = 2⁻⁹·f·(1 + 2 + … + 2^(n−1)) = 2⁻⁹·f·(2ⁿ − 1) px away. For a response of
            //   variance v (σ = √v, near-Gaussian) a displacement ≤ ε moves Σd²O by
            //   ≤ ε·Σd²|O'| ≈ 1.60·σ·ε of the mass and the mass by ≤ ε·Σ|O'| ≈ 0.80·ε/σ of
            //   itself, so |Δv| ≤ 2.4·σ·ε.
            // - each f16 store (D_1 .. D_n, U_1 .. U_(n−1): 2n − 1 of them) rounds every texel by
            //   ≤ 2⁻¹¹ of itself, moving Σd²O and the mass by ≤ 2⁻¹¹ each: |Δv| ≤ 2·2⁻¹¹·v per
            //   store.
            // σ_n² = n·v_n − (n − 1)·v_(n−1), so its bound is n·Δv_n + (n − 1)·Δv_(n−1).
            let eps = 2f64.powi(-9) * f64::from(f) * f64::from((1u32 << n) - 1);
            let stores = f64::from(2 * n - 1);
            let err = 2.4 * var.sqrt() * eps + stores * 2.0 * 2f64.powi(-11) * var;
            let bound = f64::from(n) * err + f64::from(n - 1) * prev_err;
            (prev, prev_err) = (var, err);
            println!(
                "f {f} level {n}: σ² {sigma2:.4} (expect {expect}, bound ±{bound:.3}), mass \
                 {mass}, shift {shift}"
            );
            // lavapipe (here and at 85532a6): σ² 18.0000, 90.0021 (f = 4), 72.0001, 360.0067
            // (f = 8); mass ≥ 0.9996, |shift| ≤ 1.5e-4. NVIDIA H200 (85532a6): 90.14 for 90.
            assert!(
                (sigma2 - expect).abs() < bound,
                "f {f} n {n}: {sigma2} (bound ±{bound})"
            );
            // the mass moves by ≤ 0.80·ε/σ + 2⁻¹¹ a store, the centroid by ≤ ε + 2·2⁻¹¹·σ a
            // store (same analysis)
            let sigma = var.sqrt();
            let mass_bound = 0.8 * eps / sigma + stores * 2f64.powi(-11);
            let shift_bound = eps + stores * 2.0 * 2f64.powi(-11) * sigma;
            assert!(
                (mass - 1.0).abs() < mass_bound && shift.abs() < shift_bound,
                "{mass} (±{mass_bound}) {shift} (±{shift_bound})"
            );
        }
    }
}

#[test]
fn max_mip_dimension_sizes_on_thin_and_odd_targets() {
    let ctx = ctx();
    // every level ≥ 1×1 and level 1 within the max, for 1×N, N×1 and 1919×1079 (max 512)
    for (w, h) in [
        (1, 1),
        (1, 4097),
        (4097, 1),
        (1, 1079),
        (1919, 1),
        (1919, 1079),
    ] {
        for max in [1, 3, 512] {
            let s = mip_sizes_max(w, h, 16, Some(max));
            assert!(
                s.iter().all(|l| l[0] >= 1 && l[1] >= 1),
                "{w}x{h} {max}: {s:?}"
            );
            assert!(s[0][0].max(s[0][1]) <= max, "{w}x{h} {max}: {s:?}");
            assert_eq!(*s.last().unwrap(), [1, 1]);
        }
    }
    assert_eq!(mip_sizes_max(1919, 1079, 6, Some(512))[0], [480, 270]);
    // the GPU at 1×N and N×1 with a small max (f = 32: level 1 is 1×3 / 3×1; 1×1 fits, f = 2)
    for (w, h) in [(1u32, 77u32), (77, 1), (1, 1)] {
        let g = Glow {
            mips: 16,
            max_mip_dimension: Some(4),
            firefly_guard: false,
            ..Glow::NATURAL
        };
        let img = smooth(w, h);
        let levels = mip_sizes_max(w, h, 16, Some(4));
        let (out, stats) = render_glow(&ctx, g, &img, None, w, h, F32).unwrap();
        assert_eq!(stats.passes_per_frame, bloom_passes(levels.len(), false));
        let m = compare(&out, &glow_reference(&img, None, w, h, &g), w, 3);
        println!("{w}x{h} max 4: {levels:?} {m:?}");
        assert_eq!(m.nan_count + m.inf_count, 0);
        // full output; lavapipe: 2.4e-2 (1×77), 1.9e-2 (77×1), 6.8e-5 (1×1)
        assert!(m.rel_rmse < 4e-2, "{w}x{h}: {m:?}");
    }
}

/// Largest |a − b| / max(|b|, 1) over two outputs (every value finite).
fn max_rel_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(&x, &y)| {
            assert!(x.is_finite() && y.is_finite(), "{x} {y}");
            f64::from((x - y).abs()) / f64::from(y.abs()).max(1.0)
        })
        .fold(0.0, f64::max)
}

/// The in-place composite (color bound `read_write`, no node-owned copy) and the fallback
/// (fused copy in down1) give the same pixels, both within the f64 reference's bounds, and the
/// in-place path owns one full-resolution texture less.
#[test]
fn in_place_and_fallback_composites_agree() {
    let ctx = ctx();
    // (a device without it would pass this test vacuously: lavapipe has it)
    assert!(
        ctx.color_read_write(F16) && ctx.color_read_write(F32),
        "this test needs Rgba16Float and Rgba32Float storage read_write (lavapipe has both)"
    );
    let with_nan = |w: u32, h: u32| {
        let mut v = bench_scene(w, h);
        for (i, p) in v.iter_mut().enumerate() {
            match i % 89 {
                3 => *p = [f32::NAN, 1.0, f32::INFINITY, 1.0],
                40 => *p = [f32::NEG_INFINITY, 2.0, 0.5, f32::NAN],
                _ => {}
            }
        }
        v
    };
    let lin = Glow {
        firefly_guard: false,
        ..Glow::NATURAL
    };
    // (name, glow, w, h, format, separate source, bound on the full output vs f64); measured
    // on lavapipe in the comments (the same for both paths).
    let cases = [
        ("default", Glow::NATURAL, 256, 144, F16, false, 2e-3), // 9.7e-4
        (
            "default f32 odd, NaN/Inf",
            Glow::NATURAL,
            255,
            143,
            F32,
            false,
            1e-3,
        ), // 2.5e-4
        (
            "rg11b10 odd",
            Glow::NATURAL_RG11B10,
            97,
            61,
            F16,
            false,
            3e-3,
        ), // 1.0e-3
        (
            "max 64",
            Glow {
                max_mip_dimension: Some(64),
                ..Glow::NATURAL
            },
            256,
            144,
            F16,
            false,
            2e-3, // 7.2e-4
        ),
        (
            "thresholded, separate source",
            Glow {
                mips: 4,
                ..Glow::THRESHOLDED
            },
            160,
            96,
            F32,
            true,
            1e-4, // 1.4e-5
        ),
        ("1 level", Glow { mips: 1, ..lin }, 37, 21, F32, false, 5e-3), // 1.6e-3
        (
            "2 levels",
            Glow { mips: 2, ..lin },
            37,
            21,
            F16,
            false,
            5e-3,
        ), // 1.7e-3
        ("1x1", Glow { mips: 16, ..lin }, 1, 1, F32, false, 1e-6),      // 3.0e-8
        ("1x45", Glow { mips: 16, ..lin }, 1, 45, F32, false, 2e-2),    // 6.1e-3
        ("45x1", Glow { mips: 16, ..lin }, 45, 1, F16, false, 2e-2),    // 7.9e-3
    ];
    for (name, g, w, h, format, separate, bound) in cases {
        let color = if format == F32 && name.contains("NaN") {
            with_nan(w, h)
        } else {
            bench_scene(w, h)
        };
        let source = separate.then(|| smooth(w, h));
        let r = glow_reference(&color, source.as_deref(), w, h, &g);
        let mut outs = Vec::new();
        for in_place in [true, false] {
            let (out, stats) =
                render_glow_in_place(&ctx, g, &color, source.as_deref(), w, h, format, in_place)
                    .unwrap();
            let m = compare(&out, &r, w, 4);
            println!("{name} (in place {in_place}): {m:?}");
            assert_eq!(m.nan_count + m.inf_count, 0, "{name}");
            assert!(m.rel_rmse < bound, "{name} in place {in_place}: {m:?}");
            outs.push((out, stats));
        }
        let d = max_rel_diff(&outs[0].0, &outs[1].0);
        println!("{name}: in place vs fallback {d:.3e}");
        assert!(d <= 1e-6, "{name}: {d}");
        let texel = if format == F32 { 16 } else { 8 };
        assert_eq!(
            outs[1].1.gpu_bytes - outs[0].1.gpu_bytes,
            u64::from(w * h) * texel,
            "{name}: the fallback owns the copy, the in-place path does not"
        );
        assert_eq!(outs[0].1.passes_per_frame, outs[1].1.passes_per_frame);
    }
}

/// One frame of `node` on `target` (re-uploading `pixels` first); returns the output.
fn node_frame(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    node: &mut GlowNode,
    target: &Offscreen,
    pixels: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    target.upload(&ctx.queue, pixels);
    let frame = RenderOnce {
        target,
        view: &View::default(),
        composer,
        in_place: None,
    };
    render_once(ctx, &mut [node], frame).unwrap()
}

/// The default Bloom records one compute pass `bloom` holding its dispatches (fused: 7 for 6
/// levels, named by the levels they cover; 3 levels are not fused); unfused and Rg11b10 chains have `2n` (Rg11b10:
/// one pass each).
#[test]
fn bloom_records_one_pass_of_dispatches() {
    let ctx = ctx();
    let mut composer = ShaderComposer::new().unwrap();
    let (w, h) = (64, 40);
    let scene = bench_scene(w, h);
    let p = |v: &[(&str, usize)]| -> Vec<(String, usize)> {
        v.iter().map(|(l, n)| (l.to_string(), *n)).collect()
    };
    for rw in [true, false] {
        let mut t = Offscreen::new(&ctx.device, w, h, F16, false);
        t.read_write = rw && ctx.color_read_write(F16);
        for (g, want) in [
            (Glow::NATURAL, p(&[("bloom", 5)])),
            (
                Glow {
                    mips: 6,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 7)]),
            ),
            (
                Glow {
                    mips: 3,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 6)]),
            ),
            (
                Glow {
                    mips: 4,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 5)]),
            ),
            (
                Glow {
                    mips: 5,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 5)]),
            ),
            (
                Glow {
                    mips: 2,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 4)]),
            ),
            (
                Glow {
                    mips: 1,
                    ..Glow::NATURAL
                },
                p(&[("bloom", 2)]),
            ),
            (
                Glow::NATURAL_RG11B10,
                p(&[
                    ("down1", 1),
                    ("down2", 1),
                    ("down3", 1),
                    ("down4", 1),
                    ("down5", 1),
                    ("up4", 1),
                    ("up3", 1),
                    ("up2", 1),
                    ("up1", 1),
                    ("composite", 1),
                ]),
            ),
        ] {
            let mut node = GlowNode::new(g).unwrap();
            assert!(node.planned_passes().is_empty());
            node_frame(&ctx, &mut composer, &mut node, &t, &scene);
            assert_eq!(node.planned_passes(), want, "{g:?} rw {}", t.read_write);
            assert_eq!(node.stats().passes_per_frame, want.len() as u32);
        }
        let mut node = GlowNode::new(Glow::NATURAL).unwrap();
        node_frame(&ctx, &mut composer, &mut node, &t, &scene);
        assert_eq!(
            node.planned_dispatches(),
            ["down1", "down2-3", "tail4-5", "up3-1", "composite"]
        );
        let six = Glow {
            mips: 6,
            ..Glow::NATURAL
        };
        let mut node = GlowNode::new(six).unwrap();
        node_frame(&ctx, &mut composer, &mut node, &t, &scene);
        assert_eq!(
            node.planned_dispatches(),
            [
                "down1",
                "down2-3",
                "down4",
                "tail5-6",
                "up4-2",
                "up1",
                "composite"
            ]
        );
    }
}

/// Hosts that alternate two color textures (Bevy's main textures) keep both plans: after the
/// first two frames no plan is rebuilt, and every frame's output is the one-shot output of its
/// input. A third target evicts the least recently used plan.
#[test]
fn alternating_targets_keep_two_plans() {
    let ctx = ctx();
    let mut composer = ShaderComposer::new().unwrap();
    let (w, h) = (64, 48);
    let inputs = [bench_scene(w, h), smooth(w, h), {
        let mut v = smooth(w, h);
        v.reverse();
        v
    }];
    for rw in [true, false] {
        let rw = rw && ctx.color_read_write(F16);
        let targets: Vec<Offscreen> = (0..3)
            .map(|_| {
                let mut t = Offscreen::new(&ctx.device, w, h, F16, false);
                t.read_write = rw;
                t
            })
            .collect();
        let want: Vec<Vec<[f32; 4]>> = inputs
            .iter()
            .map(|i| {
                render_glow_in_place(&ctx, Glow::NATURAL, i, None, w, h, F16, rw)
                    .unwrap()
                    .0
            })
            .collect();
        let mut node = GlowNode::new(Glow::NATURAL).unwrap();
        let mut frame = |node: &mut GlowNode, k: usize| {
            let out = node_frame(&ctx, &mut composer, node, &targets[k], &inputs[k]);
            let same = out
                .iter()
                .zip(&want[k])
                .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
            assert!(
                same,
                "target {k} (rw {rw}): output differs from one frame alone"
            );
        };
        let mut stats = None;
        for f in 0..8 {
            frame(&mut node, f % 2);
            let s = node.stats();
            assert_eq!(*stats.get_or_insert(s), s, "frame {f}");
            assert_eq!(
                node.plan_builds(),
                (f as u64 + 1).min(2),
                "frame {f} (rw {rw})"
            );
        }
        // [A, B] held (B most recent); C evicts A, B is still warm, A is built again.
        frame(&mut node, 2);
        assert_eq!(node.plan_builds(), 3);
        frame(&mut node, 1);
        assert_eq!(node.plan_builds(), 3);
        frame(&mut node, 0);
        assert_eq!(node.plan_builds(), 4);
        // a parameter change that keeps the textures rebuilds the plan, not the memory
        let before = node.stats().gpu_bytes;
        node.set_params(Glow {
            threshold: 0.5,
            ..Glow::NATURAL
        })
        .unwrap();
        node_frame(&ctx, &mut composer, &mut node, &targets[1], &inputs[1]);
        assert_eq!(node.plan_builds(), 5);
        assert_eq!(node.stats().gpu_bytes, before);
    }
}

/// Under a profiler with per-pass timing the default Bloom shows one scope `glow/bloom` (its
/// seven dispatches share one pass), and the frames still validate.
#[test]
fn pass_timing_scope_is_one_bloom_pass() {
    let ctx = ctx();
    assert!(
        ctx.has_timestamps(),
        "this test needs timestamp queries (lavapipe has them)"
    );
    let mut composer = ShaderComposer::new().unwrap();
    let (w, h) = (64, 40);
    let target = Offscreen::new(&ctx.device, w, h, F16, false);
    let scene = bench_scene(w, h);
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(GlowNode::new(Glow::NATURAL).unwrap())];
    let mut timer = sfumato_lab::harness::FrameTimer::new(&ctx.device, 1, 3).unwrap();
    let view = View::default();
    for i in 0..timer.total() {
        target.upload(&ctx.queue, &scene);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let targets = timer.attach(i, target.targets().unwrap());
            let mut cx = PrepareContext {
                device: &ctx.device,
                queue: &ctx.queue,
                composer: &mut composer,
                view: &view,
            };
            run_nodes(&mut nodes, &mut cx, &mut enc, &targets).unwrap();
        }
        timer.submit(i, &ctx.device, &ctx.queue, enc).unwrap();
    }
    let stats = timer.finish(&ctx.device, &ctx.queue).unwrap();
    ctx.check_errors().unwrap();
    let keys: Vec<&str> = stats.keys().map(String::as_str).collect();
    println!("{keys:?}");
    assert_eq!(keys, ["glow", "glow/bloom"], "{keys:?}");
}

/// The NaN rule of the bloom's glow source (module docs): a NaN, ±Inf or negative channel
/// contributes 0, so a frame with such texels gives the glow of the same frame with them set to
/// 0. down1 takes its 2×2 means as one bilinear sample where every channel of the sample lies
/// in `[0, F16_MAX]` and recomputes them texel by texel (each sanitized) elsewhere; this checks
/// the fallback at f = 2 (the gathers), f = 4 (one checked sample a tile texel) and f = 8
/// (four), in place and through the copy. The glow source is separate, so the color (passed
/// through sanitized, which keeps a finite negative value) is the same in both frames.
#[test]
fn nan_inf_and_negative_glow_texels_count_as_zero() {
    let ctx = ctx();
    let (w, h) = (67, 35);
    let clean = bench_scene(w, h);
    let mut spoiled = clean.clone();
    let mut zeroed = clean.clone();
    let at = |x: u32, y: u32| (y * w + x) as usize;
    for (x, y, v) in [
        (10, 10, [f32::NAN, f32::NAN, f32::NAN, 1.0]),
        (20, 5, [f32::INFINITY, 1.0, 1.0, 1.0]),
        (30, 20, [1.0, f32::NEG_INFINITY, f32::NAN, 1.0]),
        (40, 12, [-1.0e4, -1.0e4, -1.0e4, 1.0]),
    ] {
        spoiled[at(x, y)] = v;
        zeroed[at(x, y)] = v.map(|c| if c.is_finite() && c > 0.0 { c } else { 0.0 });
    }
    spoiled[at(50, 30)] = [65504.0, 65504.0, 65504.0, 1.0];
    zeroed[at(50, 30)] = [65504.0, 65504.0, 65504.0, 1.0];
    assert_eq!(first_mip_factor(w, h, Some(17)), 4);
    assert_eq!(first_mip_factor(w, h, Some(9)), 8);
    let black = vec![[0.0, 0.0, 0.0, 1.0]; clean.len()];
    for max in [None, Some(17), Some(9)] {
        for in_place in [true, false] {
            if in_place && !ctx.color_read_write(F16) {
                continue;
            }
            let g = Glow {
                intensity: 1.0,
                max_mip_dimension: max,
                ..Glow::NATURAL
            };
            let opts = RenderOptions {
                in_place: Some(in_place),
                ..RenderOptions::default()
            };
            let frame = |src: &[[f32; 4]]| {
                render_glow_with(&ctx, g, &black, Some(src), [w, h], F16, opts)
                    .unwrap()
                    .0
            };
            let a = frame(&spoiled);
            let b = frame(&zeroed);
            let (peak, worst) = diff_over_peak(&a, &b, "spoiled against zeroed");
            assert!(peak > 1.0, "peak {peak}");
            println!("NaN rule (max {max:?}, in place {in_place}): max diff / peak {worst:.2e}");
            // the same means through the sampler or the texel loads: rounding only
            assert!(worst < 1e-3, "max {max:?} in place {in_place}: {worst}");
        }
    }
}
