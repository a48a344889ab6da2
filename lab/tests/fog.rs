//! Fog: GPU output against the independent CPU f64 reference (src/effects/fog/reference.rs).
//! Bounds were set on Mesa lavapipe (llvmpipe, Vulkan) with a margin; each names what it covers.
#![cfg(feature = "fog")]

use std::sync::Arc;

use bevy_ecs::world::World;
use glam::{DVec3, Vec3};
use sfumato::effects::fog::{Attenuation, Fog, FogLight, FogNode, FogTier, MarchResolution};
use sfumato::noise::{NoiseFormat, NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::{EffectNode, Error, Scene};
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::fog::reference::{self, FrameInput};
use sfumato_lab::fog::stability::{
    disagreement, render_case, render_case_path, run_case, with_half, with_tier, FogCase,
};
use sfumato_lab::fog::synthetic::{
    render, render_path, street_lights, write_depth, Projection, SyntheticFrame,
};
use sfumato_lab::harness::stability::CaseStatus;
use sfumato_lab::harness::{compare, ErrorMetrics, Offscreen};
use sfumato_lab::{render_once, RenderOnce};

const W: u32 = 48;
const H: u32 = 32;

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn street_case(tier: FogTier, lights: usize) -> FogCase {
    sized_case(tier, lights, W, H)
}

fn sized_case(tier: FogTier, lights: usize, w: u32, h: u32) -> FogCase {
    with_tier(
        FogCase {
            fog: Fog::INTEGRATED,
            lights: street_lights(lights, DVec3::ZERO),
            frame: SyntheticFrame::street(w, h, DVec3::ZERO, Projection::Standard),
        },
        tier,
    )
}

fn metrics(out: &[[f32; 4]], r: &[[f64; 4]]) -> ErrorMetrics {
    let m = compare(out, r, 1, 3);
    assert_eq!(m.nan_count + m.inf_count, 0);
    m
}

/// The fog must visibly change the frame (guards against a pass that does nothing).
fn assert_fog_visible(case: &FogCase, r: &[[f64; 4]]) {
    let changed = case
        .frame
        .color
        .iter()
        .zip(r)
        .filter(|(a, b)| (0..3).any(|c| (f64::from(a[c]) - b[c]).abs() > 1e-3))
        .count();
    assert!(
        changed > r.len() / 4,
        "only {changed} of {} pixels fogged",
        r.len()
    );
}

#[test]
fn classic_matches_f64() {
    let ctx = ctx();
    for lights in [1, 4, 64] {
        let case = street_case(FogTier::Classic, lights);
        let (out, r) = run_case(&ctx, &case).unwrap();
        assert_fog_visible(&case, &r);
        let m = metrics(&out, &r);
        println!("classic {lights} lights: {m:?}");
        // f32 vs f64 of the same formula from the same f32 depth: the f32 reconstruction of
        // far positions (δz/z ≈ z/near·δdepth ≈ 1e-4 at 100 units) dominates. Measured:
        // rel RMSE 3e-7 / 3.7e-6, max 1.0e-5 (1 / 4 lights).
        assert!(m.rel_rmse < 2e-5, "{lights} lights: {m:?}");
        assert!(m.max_abs < 1e-4, "{lights} lights: {m:?}");
    }
}

#[test]
fn integrated_matches_f64_closed_form() {
    let ctx = ctx();
    for lights in [1, 4, 64] {
        let case = street_case(FogTier::Integrated, lights);
        let (out, r) = run_case(&ctx, &case).unwrap();
        assert_fog_visible(&case, &r);
        let m = metrics(&out, &r);
        println!("integrated {lights} lights: {m:?}");
        // Classic's reconstruction share plus the closed form's own error: the degree-5 atan
        // polynomial (≤ 5.0e-6 relative on each τ_i) and ~20 f32 operations per light whose
        // WGSL accuracy is ≤ 2.5 ulp each (≤ 40·2⁻²⁴ = 2.4e-6), carried to the output as ≤ 2.5×
        // (see zero_lights_is_the_sanitized_input_and_256_lights_match): ≤ 2.5·7.4e-6 =
        // 1.85e-5, plus the reconstruction's 3.7e-6 (Classic's test) < 2.5e-5; the sum of up to
        // 64 lights rounds by ≤ 63·2⁻²⁴ = 3.8e-6 worst case, RMS-small. The max: values ≤ 1.3
        // here, so the same relative bound gives < 4e-5, and far-depth pixels' reconstruction
        // (≈ 1e-4 relative of the position at 100 units) is what the 1e-4 covers.
        // Measured on lavapipe: rel RMSE 1.1e-6 / 6.5e-6, max 3.1e-5 for 1 / 4 lights.
        assert!(m.rel_rmse < 2.5e-5, "{lights} lights: {m:?}");
        assert!(m.max_abs < 1e-4, "{lights} lights: {m:?}");
    }
}

#[test]
fn classic_is_the_first_order_of_integrated() {
    // The Classic row of the bench is judged against the integral: they must differ, but be the
    // same kind of image (same magnitude).
    let ctx = ctx();
    let c = street_case(FogTier::Classic, 4);
    let classic = render_case(&ctx, &c).unwrap();
    let i = street_case(FogTier::Integrated, 4);
    let r = reference::image(&i.frame.input(), &i.fog, &i.lights, 1);
    let m = metrics(&classic, &r);
    println!("classic vs integral: {m:?}");
    assert!(m.rel_rmse > 1e-3 && m.rel_rmse < 1.0, "{m:?}");
}

#[test]
fn marched_alu_matches_f64_march() {
    let ctx = ctx();
    let mut case = street_case(FogTier::Marched, 4);
    case.fog.contrast = 2.0;
    // Same steps and ξ as the f64 march: only f32 rounding and the f32 noise differ.
    for steps in [8, 32] {
        case.fog.steps = steps;
        let (out, r) = run_case(&ctx, &case).unwrap();
        assert_fog_visible(&case, &r);
        let m = metrics(&out, &r);
        println!("marched ALU {steps} steps vs f64 {steps} steps: {m:?}");
        // f32 noise at f32 positions (measured 8.7e-5 at 8 steps).
        assert!(m.rel_rmse < 5e-4, "{m:?}");
    }
    // Against the 4096-step f64 march (on a 16×12 frame: the f64 march is the cost): the
    // discretization error falls with the step count.
    let mut case = FogCase {
        fog: case.fog,
        ..sized_case(FogTier::Marched, 4, 16, 12)
    };
    let r4096 = reference::image(&case.frame.input(), &case.fog, &case.lights, 4096);
    let mut errs = Vec::new();
    for steps in [8, 32, 128] {
        case.fog.steps = steps;
        let out = render_case(&ctx, &case).unwrap();
        let m = metrics(&out, &r4096);
        println!("marched ALU {steps} steps vs f64 4096 steps: {m:?}");
        errs.push(m.rel_rmse);
    }
    assert!(
        errs[1] < 0.6 * errs[0] && errs[2] < 0.6 * errs[1],
        "{errs:?}"
    );
    assert!(errs[2] < 0.02, "{errs:?}");
}

#[test]
fn marched_volume_close_to_analytic_noise() {
    let ctx = ctx();
    let mut case = street_case(FogTier::Marched, 4);
    case.fog.noise_source = NoiseSource::Volume;
    case.fog.volume = NoiseVolumeDesc {
        size: 64,
        ..Default::default()
    };
    case.fog.steps = 32;
    let alu = Fog {
        noise_source: NoiseSource::Alu,
        ..case.fog
    };
    let r = reference::image(&case.frame.input(), &alu, &case.lights, 32);
    let out = render_case(&ctx, &case).unwrap();
    let m = metrics(&out, &r);
    println!("marched volume 64^3 vs f64 analytic, 32 steps: {m:?}");
    // Trilinear 8-bit 64³ volume vs the continuous function (measured 3.4e-3).
    assert!(m.rel_rmse < 0.015, "{m:?}");
}

#[test]
fn homogeneous_march_converges_to_the_integral() {
    let ctx = ctx();
    let mut case = street_case(FogTier::Marched, 1);
    case.lights = vec![FogLight::STREET_LIGHT.at(Vec3::new(0.5, 2.5, -3.0))];
    case.fog.contrast = 0.0;
    case.fog.density = 0.4;
    let r = reference::image(
        &case.frame.input(),
        &Fog {
            tier: FogTier::Integrated,
            ..case.fog
        },
        &case.lights,
        1,
    );
    let mut errs = Vec::new();
    for steps in [16, 256] {
        case.fog.steps = steps;
        let out = render_case(&ctx, &case).unwrap();
        let m = metrics(&out, &r);
        println!("homogeneous march {steps} steps vs closed form: {m:?}");
        errs.push(m.rel_rmse);
    }
    assert!(errs[1] < 2e-3 && errs[1] < errs[0], "{errs:?}");
}

#[test]
fn jitter_is_unbiased() {
    let ctx = ctx();
    let mut case = sized_case(FogTier::Marched, 4, 32, 24);
    case.fog.steps = 8;
    let r = reference::image(&case.frame.input(), &case.fog, &case.lights, 512);
    case.fog.jitter = true;
    let frames = 8u64;
    let mut acc = vec![[0.0f64; 4]; r.len()];
    let mut single = Vec::new();
    for f in 0..frames {
        case.frame.view.frame = f;
        let (out, r_same) = run_case(&ctx, &case).unwrap();
        // the f64 march with the same ξ per pixel agrees
        assert!(metrics(&out, &r_same).rel_rmse < 5e-4);
        single.push(metrics(&out, &r).rel_rmse);
        for (a, o) in acc.iter_mut().zip(&out) {
            for c in 0..4 {
                a[c] += f64::from(o[c]) / frames as f64;
            }
        }
    }
    let acc32: Vec<[f32; 4]> = acc.iter().map(|p| p.map(|v| v as f32)).collect();
    let m = metrics(&acc32, &r);
    let mean_single = single.iter().sum::<f64>() / single.len() as f64;
    let bias: f64 = acc
        .iter()
        .zip(&r)
        .map(|(a, b)| (0..3).map(|c| a[c] - b[c]).sum::<f64>())
        .sum::<f64>()
        / (3 * r.len()) as f64;
    let mean_ref: f64 = r.iter().map(|p| (p[0] + p[1] + p[2]) / 3.0).sum::<f64>() / r.len() as f64;
    println!(
        "8 steps: single jittered frames rel RMSE {mean_single:.4}, mean of 8 frames {:.4}, \
         bias {bias:.2e} (mean {mean_ref:.4})",
        m.rel_rmse
    );
    // Averaging jittered frames converges (error variance ~ 1/frames). Jitter makes the optical
    // depth unbiased, not the transmittance exp(−τ) (Jensen): a bias of the order of the
    // variance remains (measured −1.7 % of the mean at 8 steps).
    assert!(m.rel_rmse < 0.6 * mean_single, "{m:?} vs {mean_single}");
    assert!(bias.abs() < 0.03 * mean_ref, "bias {bias}");
}

fn scene_frame(
    ctx: &HeadlessContext,
    scene: &mut Scene,
    frame: &SyntheticFrame,
    format: wgpu::TextureFormat,
    in_place: bool,
) -> sfumato_lab::Result<Vec<[f32; 4]>> {
    let target = Offscreen::new(&ctx.device, frame.width, frame.height, format, true);
    target.upload(&ctx.queue, &frame.color);
    let mut c = ShaderComposer::new()?;
    write_depth(ctx, &mut c, &target, &frame.depth)?;
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    scene.render(
        &ctx.device,
        &ctx.queue,
        &frame.view,
        &mut enc,
        &target.targets()?.with_color_read_write(in_place),
    )?;
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(out)
}

/// The in-place path must really run in these tests: lavapipe binds Rgba16Float and
/// Rgba32Float `read_write`, and `Offscreen::targets` says so.
fn assert_in_place_supported(ctx: &HeadlessContext) {
    for format in [
        wgpu::TextureFormat::Rgba16Float,
        wgpu::TextureFormat::Rgba32Float,
    ] {
        assert!(
            ctx.color_read_write(format),
            "{format:?}: this device cannot bind the color read_write"
        );
        let t = Offscreen::new(&ctx.device, 4, 4, format, true);
        assert!(t.read_write && t.targets().unwrap().color_read_write());
    }
}

#[test]
fn only_marched_creates_and_binds_the_noise_volume() {
    let ctx = ctx();
    assert_in_place_supported(&ctx);
    let frame = SyntheticFrame::street(W, H, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
    for in_place in [true, false] {
        for (fog, wants) in [
            (Fog::CLASSIC, false),
            (Fog::INTEGRATED, false),
            (
                Fog {
                    noise_source: NoiseSource::Alu,
                    ..Fog::MARCHED
                },
                false,
            ),
            (Fog::MARCHED, true),
            (
                Fog {
                    march_resolution: MarchResolution::Full,
                    ..Fog::MARCHED
                },
                true,
            ),
        ] {
            let what = format!(
                "{:?} {:?} in place {in_place}",
                fog.tier, fog.march_resolution
            );
            let mut world = World::new();
            world.spawn(fog);
            for l in &lights {
                world.spawn(*l);
            }
            let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
            assert_eq!(scene.nodes().len(), 1);
            assert_eq!(scene.noise_volume().is_some(), wants, "{what}");
            let out = scene_frame(
                &ctx,
                &mut scene,
                &frame,
                wgpu::TextureFormat::Rgba16Float,
                in_place,
            )
            .unwrap();
            assert_eq!(out.len(), (W * H) as usize);
            let s = scene.stats();
            assert_eq!(s.noise_volume, wants);
            assert_eq!(scene.nodes()[0].stats().noise_volume, wants);
            let half =
                fog.tier == FogTier::Marched && fog.march_resolution == MarchResolution::Half;
            // the pass writing the color (+ the half-resolution march, a dispatch of the same
            // pass) (+ the compute copy)
            let pipelines = usize::from(half) + 1 + usize::from(!in_place);
            assert_eq!(s.pipelines, pipelines, "{what}");
            assert_eq!(s.passes_per_frame, 1 + u32::from(!in_place), "{what}");
            let has_volume_slot = scene.nodes()[0]
                .inputs()
                .contains(&sfumato::Slot::NoiseVolume);
            assert_eq!(has_volume_slot, wants);
            // fog uniform (144 + 8 light slots of 48 bytes; the view reaches the shader through
            // its ray columns) + 4-light buffer (48 bytes
            // a light)
            // (+ Rgba16Float scratch on the copy path) (+ the half-resolution textures,
            // Rgba16Float + R32Float at ceil(W/2) x ceil(H/2)) (+ the volume)
            let scratch = if in_place { 0 } else { u64::from(W * H) * 8 };
            let half_bytes = if half {
                u64::from(W.div_ceil(2) * H.div_ceil(2)) * 12
            } else {
                0
            };
            let node_bytes = 144 + 8 * 48 + 4 * 48 + scratch + half_bytes;
            let vol = scene.noise_volume().map_or(0, |v| v.bytes());
            assert_eq!(s.gpu_bytes, node_bytes + vol, "{what}");
        }
    }
    // no fog in the world: nothing at all
    let mut world = World::new();
    world.spawn(FogLight::default());
    let scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert!(scene.nodes().is_empty());
    assert!(scene.noise_volume().is_none());
}

#[test]
fn invalid_parameters_are_typed_errors_before_gpu_work() {
    let ctx = ctx();
    let bad_fogs = [
        (
            Fog {
                density: -1.0,
                ..Fog::INTEGRATED
            },
            "density",
        ),
        (
            Fog {
                steps: 5000,
                ..Fog::MARCHED
            },
            "steps",
        ),
        (
            Fog {
                max_distance: f32::INFINITY,
                ..Fog::INTEGRATED
            },
            "max_distance",
        ),
        (
            Fog {
                mist_color: Vec3::new(f32::NAN, 0.0, 0.0),
                ..Fog::CLASSIC
            },
            "mist_color.r",
        ),
        (
            Fog {
                volume: NoiseVolumeDesc {
                    size: 100,
                    ..Default::default()
                },
                ..Fog::MARCHED
            },
            "size",
        ),
    ];
    for (fog, field) in bad_fogs {
        let mut world = World::new();
        world.spawn(fog);
        match Scene::build(&mut world, &ctx.device, &ctx.queue) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
            Err(e) => panic!("{field}: wrong error {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    for (light, field) in [
        (
            FogLight {
                attenuation: Attenuation { c: 0.0, q: 1.0 },
                ..FogLight::default()
            },
            "attenuation.c",
        ),
        (
            FogLight {
                attenuation: Attenuation { c: 1.0, q: -1.0 },
                ..FogLight::default()
            },
            "attenuation.q",
        ),
        (
            FogLight {
                color: Vec3::new(0.0, f32::INFINITY, 0.0),
                ..FogLight::default()
            },
            "light.color.g",
        ),
    ] {
        let mut world = World::new();
        world.spawn(Fog::CLASSIC);
        world.spawn(light);
        assert!(
            matches!(Scene::build(&mut world, &ctx.device, &ctx.queue),
                Err(Error::InvalidParameter { name, .. }) if name == field),
            "{field}"
        );
    }
    let many = vec![FogLight::default(); 1025];
    assert!(matches!(
        FogNode::new(Fog::CLASSIC, &many, None),
        Err(Error::InvalidParameter { name: "lights", .. })
    ));
    assert!(matches!(
        FogNode::new(Fog::MARCHED, &[], None),
        Err(Error::MissingInput { .. })
    ));
    let mut node = FogNode::new(Fog::INTEGRATED, &[], None).unwrap();
    assert!(matches!(
        node.set_params(Fog::MARCHED),
        Err(Error::MissingInput { .. })
    ));
    // targets the node cannot use
    let mut c = ShaderComposer::new().unwrap();
    let frame = SyntheticFrame::street(8, 8, DVec3::ZERO, Projection::Standard);
    assert!(matches!(
        render(
            &ctx,
            &mut c,
            &mut node,
            &frame,
            wgpu::TextureFormat::Rgba8Unorm
        ),
        Err(sfumato_lab::Error::Sfumato(Error::UnsupportedFormat { .. }))
    ));
    let no_depth = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, false);
    let mut cx = sfumato::node::PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut c,
        view: &frame.view,
    };
    assert!(matches!(
        node.prepare(&mut cx, &no_depth.targets().unwrap()),
        Err(Error::MissingInput {
            slot: sfumato::Slot::Depth,
            ..
        })
    ));
    assert_eq!(
        node.stats().pipelines,
        0,
        "no GPU work before a valid target"
    );
    ctx.check_errors().unwrap();
}

#[test]
fn pipeline_cache_and_allocations_stable() {
    let ctx = ctx();
    assert_in_place_supported(&ctx);
    let frame = SyntheticFrame::street(16, 12, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
    let f16 = wgpu::TextureFormat::Rgba16Float;
    let f32_ = wgpu::TextureFormat::Rgba32Float;
    for in_place in [true, false] {
        let mut c = ShaderComposer::new().unwrap();
        let mut node = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
        let target = Offscreen::new(&ctx.device, 16, 12, f16, true);
        target.upload(&ctx.queue, &frame.color);
        write_depth(&ctx, &mut c, &target, &frame.depth).unwrap();
        let mut bytes = Vec::new();
        for _ in 0..3 {
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            let targets = target.targets().unwrap().with_color_read_write(in_place);
            let mut cx = sfumato::node::PrepareContext {
                device: &ctx.device,
                queue: &ctx.queue,
                composer: &mut c,
                view: &frame.view,
            };
            node.prepare(&mut cx, &targets).unwrap();
            node.encode(&mut enc, &targets).unwrap();
            ctx.queue.submit([enc.finish()]);
            bytes.push(node.stats().gpu_bytes);
        }
        ctx.check_errors().unwrap();
        let copy = usize::from(!in_place);
        assert_eq!(
            node.stats().pipelines,
            1 + copy,
            "the tier (+ the compute copy)"
        );
        assert_eq!(node.bind_group_builds(), 1, "bind groups built once");
        assert!(bytes.windows(2).all(|w| w[0] == w[1]), "{bytes:?}");
        let mut render = |node: &mut FogNode, format| {
            render_path(&ctx, &mut c, node, &frame, format, in_place).unwrap()
        };
        render(&mut node, f32_);
        render(&mut node, f16);
        assert_eq!(
            node.stats().pipelines,
            2 * (1 + copy),
            "tier (+ copy), one per format"
        );
        node.set_params(Fog::CLASSIC).unwrap();
        render(&mut node, f16);
        node.set_params(Fog::INTEGRATED).unwrap();
        render(&mut node, f16);
        assert_eq!(node.stats().pipelines, 3 + 2 * copy, "one more per tier");
        // the light buffer grows to a power of two and is reused
        node.set_lights(&street_lights(5, DVec3::ZERO)).unwrap();
        render(&mut node, f16);
        let b8 = node.stats().gpu_bytes;
        node.set_lights(&street_lights(7, DVec3::ZERO)).unwrap();
        render(&mut node, f16);
        assert_eq!(node.stats().gpu_bytes, b8);
        // half-resolution Marched: march + composite; the half textures come and go with it
        let marched = |march_resolution| Fog {
            noise_source: NoiseSource::Alu,
            march_resolution,
            ..Fog::MARCHED
        };
        let before = node.stats().pipelines;
        node.set_params(marched(MarchResolution::Half)).unwrap();
        render(&mut node, f16);
        assert_eq!(node.stats().pipelines, before + 2);
        // the march and the composite are two dispatches of one compute pass
        assert_eq!(node.stats().passes_per_frame, 1 + u32::from(!in_place));
        let half_bytes = 8u64 * 6 * 12;
        assert_eq!(node.stats().gpu_bytes, b8 + half_bytes);
        node.set_params(marched(MarchResolution::Full)).unwrap();
        render(&mut node, f16);
        assert_eq!(node.stats().pipelines, before + 3);
        assert_eq!(node.stats().gpu_bytes, b8);
    }
    // switching paths on one node: the scratch copy exists only on the copy path
    let mut c = ShaderComposer::new().unwrap();
    let mut node = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
    render_path(&ctx, &mut c, &mut node, &frame, f16, true).unwrap();
    let in_place_bytes = node.stats().gpu_bytes;
    assert_eq!(node.stats().passes_per_frame, 1);
    render_path(&ctx, &mut c, &mut node, &frame, f16, false).unwrap();
    assert_eq!(node.stats().gpu_bytes, in_place_bytes + 16 * 12 * 8);
    assert_eq!(node.stats().passes_per_frame, 2);
    render_path(&ctx, &mut c, &mut node, &frame, f16, true).unwrap();
    assert_eq!(node.stats().gpu_bytes, in_place_bytes);
    assert_eq!(node.stats().passes_per_frame, 1);
    ctx.check_errors().unwrap();
}

#[test]
fn zero_lights_is_the_sanitized_input_and_256_lights_match() {
    let ctx = ctx();
    let half = with_half(street_case(FogTier::Marched, 0));
    for case in [
        street_case(FogTier::Classic, 0),
        street_case(FogTier::Integrated, 0),
        street_case(FogTier::Marched, 0),
        half,
    ] {
        let mut case = case;
        let what = format!("{:?} {:?}", case.fog.tier, case.fog.march_resolution);
        case.frame.color[3] = [f32::NAN, 1.0, 2.0, 1.0];
        let out = render_case(&ctx, &case).unwrap();
        // Zero lights: the output is the sanitized input up to the rounding of the paths that
        // multiply it by a computed 1 (Rgba32Float target, so no f16 rounding hides it):
        // - Classic: f·max(1 − 0, 0) + m·0 is exact; Marched full: T = 1, S = 0 exactly (the
        //   march returns before its loop); alpha is passed through untouched everywhere.
        // - Integrated: f·exp2(−log2(e)·0): WGSL allows exp2 3 + 2|x| ulp, so 3 ulp of 1
        //   (≤ 3·2⁻²³) at x = 0, then the product rounds (½ ulp of f, ≤ 2⁻²⁴·|f|).
        // - Marched half: T = (Σ w_k·1) / Σ w_k, the same sum twice, but WGSL allows 2.5 ulp
        //   for x / y (NVIDIA computes x·rcp(y)), so T = 1 ± 2.5·2⁻²³, then f·T rounds.
        // Hence |out − s| ≤ (3·2⁻²³ + 2⁻²⁴)·|s| < 4·2⁻²³·|s| for every tier; s = 0 (NaN input)
        // stays exactly 0. The H200 (Vulkan) gave 0.0040000007 against 0.0040000002: 1 ulp.
        // f32::EPSILON = 2⁻²³
        let rel = 4.0 * f64::from(f32::EPSILON);
        for (o, i) in out.iter().zip(&case.frame.color) {
            let s = reference::sanitize(*i);
            for c in 0..4 {
                let o = f64::from(o[c]);
                let bound = rel * s[c].abs();
                assert!(
                    (o - s[c]).abs() <= bound,
                    "{what}: {o} vs {} (±{bound})",
                    s[c]
                );
            }
        }
    }
    for tier in [FogTier::Classic, FogTier::Integrated] {
        let case = street_case(tier, 256);
        let (out, r) = run_case(&ctx, &case).unwrap();
        let m = metrics(&out, &r);
        println!("{tier:?} 256 lights: {m:?}");
        // The storage-buffer loop. Per light, the closed form's own relative error
        // (Integrated: the degree-5 atan polynomial, 5.0e-6) plus ~20 f32 operations of which
        // the reciprocals, inverseSqrt and divisions may take 2–2.5 ulp in WGSL (≤ 40·2⁻²⁴ =
        // 2.4e-6); then a sum of 256 positive terms, whose rounding is at most (n − 1)·2⁻²⁴ =
        // 1.5e-5 of the sum in any order (FMA contraction or reassociation change which terms
        // round, not the bound): δ ≤ 2.3e-5 on τ and E (Classic: Σa and Σla).
        // Integrated: m·E·φ(τ) moves by ≤ 2δ of itself (|τφ'/φ| ≤ 1) and f·e^{−τ} by
        // f·τe^{−τ}·δ ≤ f·δ/e; Classic: f·(1 − Σa) by ≤ f·Σa·δ (clamped at Σa ≥ 1), m·Σla by δ.
        // Either way ≤ 2.5δ of the output's norm = 5.8e-5, plus the f32 reconstruction's share
        // (Classic's test: 3.7e-6): rel RMSE < 6.5e-5. Measured 6.1e-6 (Classic, lavapipe).
        assert!(m.rel_rmse < 6.5e-5, "{tier:?}: {m:?}");
    }
}

/// Alpha is never fogged: with lights on, every tier and resolution writes the host's alpha,
/// sanitized (NaN → 0, clamped to [0, 65504]). It is copied, not computed: exact on any adapter.
#[test]
fn alpha_passes_through_sanitized() {
    let ctx = ctx();
    for case in [
        street_case(FogTier::Classic, 4),
        street_case(FogTier::Integrated, 4),
        street_case(FogTier::Marched, 4),
        with_half(street_case(FogTier::Marched, 4)),
    ] {
        let mut case = case;
        for (i, p) in case.frame.color.iter_mut().enumerate() {
            p[3] = [0.25, 1.0, f32::NAN, 1e6, -3.0, 0.0][i % 6];
        }
        let out = render_case(&ctx, &case).unwrap();
        for (o, i) in out.iter().zip(&case.frame.color) {
            let want = reference::sanitize(*i)[3];
            assert_eq!(f64::from(o[3]), want, "{:?}: alpha {}", case.fog.tier, i[3]);
        }
    }
}

#[test]
fn stiff_and_extreme_cases() {
    let ctx = ctx();
    let mut failures = Vec::new();
    let cases = sfumato_lab::fog::stability_cases();
    assert!(cases.len() >= 40, "cases went missing: {}", cases.len());
    for c in cases {
        match (c.run)(&ctx) {
            Ok(o) => {
                println!("{}: {:?}", c.name, o);
                assert_eq!(o.nan_count + o.inf_count, 0, "{}", c.name);
                if let CaseStatus::Fail(w) = &o.status {
                    failures.push(format!("{}: {w}", c.name));
                }
                if c.name.ends_with("_rejected") {
                    assert!(matches!(o.status, CaseStatus::Rejected(_)), "{}", c.name);
                }
            }
            Err(e) => failures.push(format!("{}: error {e}", c.name)),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn huge_world_matches_the_same_scene_at_the_origin() {
    // Camera-relative reconstruction and lights made camera-relative in f64: far from the
    // origin the node loses nothing beyond the f32 placement of what the host gives in f32
    // (FogLight::position, and here the camera: the synthetic frame's View::look_at takes an
    // f32 eye): each coordinate x sits within 2⁻²⁴·|x| of the exact value (0.031 at 1e6).
    let ctx = ctx();
    let at = |origin: DVec3| FogCase {
        fog: Fog::INTEGRATED,
        lights: street_lights(4, origin),
        frame: SyntheticFrame::street(W, H, origin, Projection::Standard),
    };
    let (near, r_near) = run_case(&ctx, &at(DVec3::ZERO)).unwrap();
    let near64: Vec<[f64; 4]> = near.iter().map(|p| p.map(f64::from)).collect();
    // integrated_matches_f64_closed_form's bound (the GPU against the f64 reference)
    let gpu_bound = 2e-5;
    for origin in [
        // every offset of the scene exact in f32
        DVec3::new(1e6, 0.0, -1e6),
        // offsets that round differently across the 2^20 binade (ulp 0.0625 / 0.125)
        DVec3::new(1_048_574.09, 0.0, -1e6 - 0.09),
    ] {
        let (far, r_far) = run_case(&ctx, &at(origin)).unwrap();
        // 1. far away the GPU is as close to the f64 reference of its (f32-placed) scene as
        //    at the origin
        let m = metrics(&far, &r_far);
        assert!(
            m.rel_rmse < gpu_bound && m.max_abs < 1e-4,
            "{origin}: {m:?}"
        );
        // 2. the f32 placement itself, in f64: the exact scene at the origin against the
        //    f32-placed one far away
        let r_far32: Vec<[f32; 4]> = r_far.iter().map(|p| p.map(|c| c as f32)).collect();
        let shift = metrics(&r_far32, &r_near).rel_rmse;
        // 3. hence, by the triangle inequality, the two GPU images
        let m = metrics(&far, &near64);
        println!("{origin}: GPU far vs origin {m:?}; f64 placement shift {shift:.3e}");
        assert!(
            m.rel_rmse <= shift + 2.0 * gpu_bound + 1e-7,
            "{origin}: {m:?}"
        );
        // at 1e6 the placement moves lights and camera by ≤ 0.06 units relative to each
        // other and to the geometry, against corona radii 1/√q of 0.25–2.2 units: a small
        // shift of the glow and of the depth edges (measured 2.1e-2, 0 for the exact offsets)
        assert!(shift < 0.05, "{origin}: {shift}");
    }
}

#[test]
fn volume_path_reads_a_volume_of_the_requested_size() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let desc = NoiseVolumeDesc {
        size: 32,
        ..Default::default()
    };
    let vol = Arc::new(NoiseVolume::new(&ctx.device, &ctx.queue, &mut c, desc).unwrap());
    let fog = Fog {
        volume: desc,
        jitter: false,
        ..Fog::MARCHED
    };
    let mut node = FogNode::new(fog, &street_lights(2, DVec3::ZERO), Some(vol)).unwrap();
    let frame = SyntheticFrame::street(W, H, DVec3::ZERO, Projection::ReverseInfinite);
    let out = render(
        &ctx,
        &mut c,
        &mut node,
        &frame,
        wgpu::TextureFormat::Rgba16Float,
    )
    .unwrap();
    let r = reference::image(
        &FrameInput { ..frame.input() },
        &Fog {
            noise_source: NoiseSource::Alu,
            ..fog
        },
        node.lights(),
        fog.steps,
    );
    let m = metrics(&out, &r);
    println!("volume 32^3, reverse-Z, f16 target: {m:?}");
    assert!(m.rel_rmse < 0.1, "{m:?}");
}

/// The default R8 volume holds the same channel r as an RGBA8 one (the noise generator writes
/// channel 0 into r of both, quantised to 8 bits alike), so Marched gives the same pixels with
/// either, at a quarter of the memory.
#[test]
fn r8_volume_gives_the_rgba8_pixels() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    assert_eq!(Fog::MARCHED.volume.format, NoiseFormat::R8Unorm);
    let frame = SyntheticFrame::street(W, H, DVec3::ZERO, Projection::Standard);
    let mut outs = Vec::new();
    let mut bytes = Vec::new();
    for format in [NoiseFormat::R8Unorm, NoiseFormat::Rgba8Unorm] {
        let desc = NoiseVolumeDesc { size: 32, format };
        let vol = Arc::new(NoiseVolume::new(&ctx.device, &ctx.queue, &mut c, desc).unwrap());
        bytes.push(vol.bytes());
        let fog = Fog {
            volume: desc,
            jitter: false,
            ..Fog::MARCHED
        };
        let mut node = FogNode::new(fog, &street_lights(4, DVec3::ZERO), Some(vol)).unwrap();
        outs.push(
            render(
                &ctx,
                &mut c,
                &mut node,
                &frame,
                wgpu::TextureFormat::Rgba32Float,
            )
            .unwrap(),
        );
    }
    assert_eq!(bytes[0] * 4, bytes[1]);
    // the fog is visible (the comparison is not between two unlit frames)
    let diff = outs[0]
        .iter()
        .zip(&frame.color)
        .filter(|(o, f)| (o[0] - f[0]).abs() > 1e-3)
        .count();
    assert!(diff > outs[0].len() / 4, "{diff} fogged pixels");
    assert_eq!(outs[0], outs[1]);
}

/// A multisampled depth buffer (a host rendering with MSAA, e.g. a Bevy camera with
/// `Msaa::Sample4`) gives the same image as single-sample depth when every sample holds the same
/// depth, against the same f64 reference, and builds its own pipeline variant.
#[test]
fn multisampled_depth_matches_single_sample() {
    let ctx = ctx();
    let frame = SyntheticFrame::street(W, H, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
    let mut outs = Vec::new();
    for samples in [1, 4] {
        let target = Offscreen::with_depth_samples(
            &ctx.device,
            W,
            H,
            wgpu::TextureFormat::Rgba32Float,
            Some(samples),
        );
        target.upload(&ctx.queue, &frame.color);
        let mut c = ShaderComposer::new().unwrap();
        target
            .write_depth(&ctx.device, &ctx.queue, &mut c, &frame.depth)
            .unwrap();
        let mut node = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
        let once = RenderOnce {
            target: &target,
            view: &frame.view,
            composer: &mut c,
            in_place: None,
        };
        outs.push(render_once(&ctx, &mut [&mut node], once).unwrap());
    }
    let m = compare(
        &outs[1],
        &outs[0].iter().map(|p| p.map(f64::from)).collect::<Vec<_>>(),
        W,
        3,
    );
    assert_eq!(m.nan_count + m.inf_count, 0);
    // The same arithmetic on the same depth value (sample 0 of the multisampled texture is
    // the value written to the single-sampled one): only the pipelines differ, so a driver may
    // contract or schedule them differently. A few ulps of outputs ≤ 2 (max_value 1.24 here,
    // ulp 2⁻²³ below 2): ≤ 8 ulp = 9.5e-7 < 1e-6. Measured 0 on lavapipe.
    assert!(m.max_abs < 1e-6, "MSAA depth vs single-sample: {m:?}");
    // and the single-sample image is the fog, not a pass-through: it differs from the input
    let moved = outs[0]
        .iter()
        .zip(&frame.color)
        .filter(|(o, i)| (o[0] - i[0]).abs() > 1e-3)
        .count();
    assert!(moved > (W * H / 4) as usize, "only {moved} pixels changed");
}

/// The in-place path (color bound `read_write`, no copy) and the copy path give the same bits
/// for every tier and both formats, and agree with the f64 reference.
#[test]
fn in_place_and_copy_paths_give_the_same_pixels() {
    let ctx = ctx();
    assert_in_place_supported(&ctx);
    let street = |tier| street_case(tier, 4);
    // the bounds of classic_matches_f64, integrated_matches_f64_closed_form,
    // marched_alu_matches_f64_march and (f16 S and T: + half an f16 ulp, 4.9e-4)
    // half_resolution_matches_f64_on_a_smooth_scene
    let cases = [
        ("classic", street(FogTier::Classic), 2e-5),
        ("integrated", street(FogTier::Integrated), 2.5e-5),
        ("marched full", street(FogTier::Marched), 5e-4),
        (
            "marched half",
            with_half(street_case(FogTier::Marched, 4)),
            1e-3,
        ),
        (
            "marched half, 1 light",
            with_half(street_case(FogTier::Marched, 1)),
            1e-3,
        ),
        (
            "marched half, 9 lights",
            with_half(street_case(FogTier::Marched, 9)),
            1e-3,
        ),
    ];
    for (name, case, bound) in cases {
        for format in [
            wgpu::TextureFormat::Rgba16Float,
            wgpu::TextureFormat::Rgba32Float,
        ] {
            let mut outs = Vec::new();
            for in_place in [true, false] {
                let mut c = ShaderComposer::new().unwrap();
                let mut node = FogNode::new(case.fog, &case.lights, None).unwrap();
                outs.push(
                    render_path(&ctx, &mut c, &mut node, &case.frame, format, in_place).unwrap(),
                );
                assert_eq!(
                    node.stats().passes_per_frame,
                    u32::from(!in_place) + 1,
                    "{name}"
                );
            }
            let same = outs[0]
                .iter()
                .zip(&outs[1])
                .all(|(a, b)| (0..4).all(|c| a[c].to_bits() == b[c].to_bits()));
            assert!(same, "{name} {format:?}: in-place and copy paths differ");
        }
        // both paths against the f64 reference of the same algorithm (Rgba32Float)
        let r = reference::image(&case.frame.input(), &case.fog, &case.lights, case.fog.steps);
        assert_fog_visible(&case, &r);
        for in_place in [true, false] {
            let out = render_case_path(&ctx, &case, in_place).unwrap();
            let m = metrics(&out, &r);
            println!("{name}, in place {in_place}: {m:?}");
            assert!(m.rel_rmse < bound, "{name} in place {in_place}: {m:?}");
        }
    }
}

/// Hosts such as Bevy alternate two main textures: the node keeps the bind groups of both, on
/// both color paths and at half resolution (which binds two passes), and every frame is right.
#[test]
fn bind_cache_keeps_two_alternating_targets_on_both_paths() {
    let ctx = ctx();
    let frame = SyntheticFrame::street(16, 12, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
    let f16 = wgpu::TextureFormat::Rgba16Float;
    let half = Fog {
        noise_source: NoiseSource::Alu,
        ..Fog::MARCHED
    };
    assert_eq!(half.march_resolution, MarchResolution::Half);
    for fog in [Fog::INTEGRATED, half] {
        for in_place in [true, false] {
            let mut c = ShaderComposer::new().unwrap();
            let targets: Vec<Offscreen> = (0..2)
                .map(|_| {
                    let t = Offscreen::new(&ctx.device, 16, 12, f16, true);
                    t.write_depth(&ctx.device, &ctx.queue, &mut c, &frame.depth)
                        .unwrap();
                    t
                })
                .collect();
            let mut node = FogNode::new(fog, &lights, None).unwrap();
            let mut first: Vec<Vec<[f32; 4]>> = Vec::new();
            for i in 0..6 {
                let t = &targets[i % 2];
                // the node fogs the color in place: restore the scene first
                t.upload(&ctx.queue, &frame.color);
                let tg = t.targets().unwrap().with_color_read_write(in_place);
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                let mut cx = sfumato::node::PrepareContext {
                    device: &ctx.device,
                    queue: &ctx.queue,
                    composer: &mut c,
                    view: &frame.view,
                };
                node.prepare(&mut cx, &tg).unwrap();
                node.encode(&mut enc, &tg).unwrap();
                ctx.queue.submit([enc.finish()]);
                let out = t.read(&ctx.device, &ctx.queue).unwrap();
                if i < 2 {
                    first.push(out);
                } else {
                    assert_eq!(
                        out,
                        first[i % 2],
                        "{:?} in place {in_place} frame {i}",
                        fog.tier
                    );
                }
            }
            ctx.check_errors().unwrap();
            assert_eq!(first[0], first[1]);
            assert_eq!(
                node.bind_group_builds(),
                2,
                "{:?} in place {in_place}: one build per target",
                fog.tier
            );
        }
    }
}

/// A smooth scene (looking down at the ground, two lights close to it): the half-resolution
/// march against the full-resolution f64 march with the same steps (so only the upsampling
/// differs), and against the f64 model of the half-resolution algorithm itself.
#[test]
fn half_resolution_matches_f64_on_a_smooth_scene() {
    let ctx = ctx();
    let lights = vec![
        FogLight::STREET_LIGHT.at(Vec3::new(-2.0, 1.5, 24.0)),
        FogLight::LAVA.at(Vec3::new(2.5, 0.5, 21.0)),
    ];
    let mut errs = Vec::new();
    for (w, h) in [(96, 64), (192, 128)] {
        let view = SyntheticFrame::camera(
            Vec3::new(0.0, 6.0, 30.0),
            Vec3::new(0.0, 0.0, 26.0),
            w,
            h,
            Projection::Standard,
        );
        let frame = SyntheticFrame::cast(view, w, h, DVec3::ZERO, Projection::Standard);
        assert!(frame.depth.iter().all(|&d| d < 1.0), "ground only, no sky");
        let mut case = with_half(FogCase {
            fog: Fog::INTEGRATED,
            lights: lights.clone(),
            frame,
        });
        case.fog.steps = 32;
        let full = Fog {
            march_resolution: MarchResolution::Full,
            ..case.fog
        };
        let r_full = reference::image(&case.frame.input(), &full, &case.lights, 32);
        assert_fog_visible(&case, &r_full);
        let (out, r_half) = run_case(&ctx, &case).unwrap();
        let m = metrics(&out, &r_full);
        let m_model = metrics(&out, &r_half);
        println!("smooth {w}x{h}: half vs f64 full {m:?}; vs f64 half model {m_model:?}");
        // f16 storage of S and T (half an ulp: 4.9e-4) on top of the f32 march
        assert!(m_model.rel_rmse < 5e-4, "{m_model:?}");
        assert!(
            disagreement(&out, &r_half, 1e-5, 2e-3).is_none(),
            "{:?}",
            disagreement(&out, &r_half, 1e-5, 2e-3)
        );
        errs.push(m);
    }
    // measured rel RMSE 4.1e-3 / 1.6e-3, max abs 1.9e-2 / 9.6e-3 (96x64 / 192x128; the max at
    // the top border, where the ground's distance changes fastest): the upsampling error halves
    // (at least) with each doubling of the resolution
    assert!(
        errs[0].rel_rmse < 6e-3 && errs[0].max_abs < 0.03,
        "{errs:?}"
    );
    assert!(errs[1].rel_rmse < 0.6 * errs[0].rel_rmse, "{errs:?}");
}

/// A depth edge: the small box in front of the street with a bright light right behind it, so
/// rays passing the box collect far more mist than rays ending on it. Near pixels next to far
/// ones (and far next to near) must not take their neighbour's in-scattering: the leak
/// `|out − ref| / |ref(neighbour) − ref|` is small, and far below a depth-unaware bilinear
/// upsample of the same half-resolution samples.
#[test]
fn half_resolution_does_not_bleed_across_depth_edges() {
    let ctx = ctx();
    let (w, h) = (128u32, 96u32);
    let mut case = with_half(FogCase {
        fog: Fog::INTEGRATED,
        lights: vec![
            FogLight {
                position: Vec3::new(1.0, 0.8, -10.0),
                color: Vec3::splat(2.0),
                attenuation: Attenuation::MIST,
            },
            FogLight::STREET_LIGHT.at(Vec3::new(-4.5, 4.0, -4.0)),
        ],
        frame: SyntheticFrame::street(w, h, DVec3::ZERO, Projection::Standard),
    });
    case.fog.steps = 32;
    let full = Fog {
        march_resolution: MarchResolution::Full,
        ..case.fog
    };
    let input = case.frame.input();
    let r = reference::image(&input, &full, &case.lights, 32);
    let out = render_case(&ctx, &case).unwrap();
    let r_model = reference::image(&input, &case.fog, &case.lights, 32);
    let m_model = metrics(&out, &r_model);
    assert!(
        m_model.rel_rmse < 5e-4,
        "GPU vs the f64 half-resolution model: {m_model:?}"
    );
    // the depth-unaware upsample of the same samples, for comparison
    let samples = reference::half_samples(&input, &case.fog, &case.lights, 32);
    let half = reference::half_size(w, h);
    let inv = reference::rel_from_clip(&case.frame.view);
    let len: Vec<f64> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| reference::pixel_end(&input, &inv, x, y, &case.fog).length())
        .collect();
    let naive: Vec<[f64; 4]> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let f = reference::sanitize(case.frame.color[(y * w + x) as usize]);
            let mut v = [0.0; 4];
            for ((hx, hy), b) in reference::upsample_taps(x, y, half) {
                let s = &samples[(hy * half.0 + hx) as usize];
                let t = [s.inscatter.x, s.inscatter.y, s.inscatter.z, s.transmittance];
                for c in 0..4 {
                    v[c] += b * t[c];
                }
            }
            [
                f[0] * v[3] + v[0],
                f[1] * v[3] + v[1],
                f[2] * v[3] + v[2],
                f[3],
            ]
        })
        .collect();
    // every pair of 4-neighbours across a depth edge (segment lengths differing by more than
    // half the shorter) with a strong in-scattering contrast (> 0.1 in some channel): the
    // leak |out − ref|/contrast and its part towards the neighbour's value (bleeding)
    let leak = |img: &dyn Fn(usize, usize) -> f64| {
        let (mut n, mut sum, mut max, mut toward) = (0usize, 0.0f64, 0.0f64, 0.0f64);
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let i = (y * w as i64 + x) as usize;
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let (qx, qy) = (x + dx, y + dy);
                    if qx < 0 || qy < 0 || qx >= w as i64 || qy >= h as i64 {
                        continue;
                    }
                    let j = (qy * w as i64 + qx) as usize;
                    let depth_edge = (len[j] - len[i]).abs() > 0.5 * len[i].min(len[j]);
                    // the channel of the largest contrast
                    let c = (0..3)
                        .max_by(|&a, &b| {
                            (r[j][a] - r[i][a])
                                .abs()
                                .total_cmp(&(r[j][b] - r[i][b]).abs())
                        })
                        .unwrap_or(0);
                    let contrast = r[j][c] - r[i][c];
                    if depth_edge && contrast.abs() > 0.1 {
                        let e = img(i, c) - r[i][c];
                        n += 1;
                        sum += e.abs() / contrast.abs();
                        max = max.max(e.abs() / contrast.abs());
                        toward += (e / contrast).max(0.0);
                    }
                }
            }
        }
        let k = n.max(1) as f64;
        (n, sum / k, max, toward / k)
    };
    let ours = leak(&|i, c| f64::from(out[i][c]));
    let plain = leak(&|i, c| naive[i][c]);
    let m = metrics(&out, &r);
    println!(
        "edge scene vs f64 full: {m:?}; leak (pairs, mean, max, mean towards the neighbour): \
         depth-aware {ours:?}, bilinear {plain:?}"
    );
    // measured: depth-aware mean 0.077, max 0.33, towards 0.038; bilinear 0.32, 0.79, 0.31
    assert!(ours.0 > 30, "too few edge pairs: {ours:?}");
    assert!(
        ours.1 < 0.12 && ours.1 < 0.4 * plain.1,
        "{ours:?} vs {plain:?}"
    );
    assert!(
        ours.3 < 0.06 && ours.3 < 0.2 * plain.3,
        "{ours:?} vs {plain:?}"
    );
    assert!(ours.2 < 0.45, "{ours:?}");
}

/// Encoding before any prepare, or with targets other than the prepared ones, are distinct
/// typed errors (not "missing input").
#[test]
fn unprepared_and_changed_targets_are_distinct_errors() {
    let ctx = ctx();
    let frame = SyntheticFrame::street(8, 8, DVec3::ZERO, Projection::Standard);
    let mut c = ShaderComposer::new().unwrap();
    let mut node = FogNode::new(Fog::INTEGRATED, &street_lights(2, DVec3::ZERO), None).unwrap();
    let a = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, true);
    let b = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, true);
    write_depth(&ctx, &mut c, &a, &frame.depth).unwrap();
    write_depth(&ctx, &mut c, &b, &frame.depth).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    assert!(matches!(
        node.encode(&mut enc, &a.targets().unwrap()),
        Err(Error::NotPrepared { node: "fog" })
    ));
    let mut cx = sfumato::node::PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut c,
        view: &frame.view,
    };
    node.prepare(&mut cx, &a.targets().unwrap()).unwrap();
    assert!(matches!(
        node.encode(&mut enc, &b.targets().unwrap()),
        Err(Error::TargetsChanged { node: "fog", .. })
    ));
    node.encode(&mut enc, &a.targets().unwrap()).unwrap();
    ctx.queue.submit([enc.finish()]);
    ctx.check_errors().unwrap();
}

/// Two fog nodes (two views) on one composer compile each pipeline once.
#[test]
fn two_views_share_the_pipelines() {
    let ctx = ctx();
    let frame = SyntheticFrame::street(8, 8, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(2, DVec3::ZERO);
    let mut c = ShaderComposer::new().unwrap();
    let mut first = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
    let mut second = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
    let t = Offscreen::new(&ctx.device, 8, 8, wgpu::TextureFormat::Rgba16Float, true);
    write_depth(&ctx, &mut c, &t, &frame.depth).unwrap();
    let mut cx = sfumato::node::PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut c,
        view: &frame.view,
    };
    let before = cx.composer.pipelines_created();
    first.prepare(&mut cx, &t.targets().unwrap()).unwrap();
    let one = cx.composer.pipelines_created() - before;
    second.prepare(&mut cx, &t.targets().unwrap()).unwrap();
    assert!(one >= 1);
    assert_eq!(cx.composer.pipelines_created() - before, one);
    ctx.check_errors().unwrap();
}
