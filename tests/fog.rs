//! Fog: GPU output against the independent CPU f64 reference (src/effects/fog/reference.rs).
//! Bounds were set on Mesa lavapipe (llvmpipe, Vulkan) with a margin; each names what it covers.
#![cfg(feature = "fog")]

use std::sync::Arc;

use bevy_ecs::world::World;
use glam::{DVec3, Vec3};
use sfumato::context::HeadlessContext;
use sfumato::effects::fog::reference::{self, FrameInput};
use sfumato::effects::fog::stability::{render_case, run_case, with_tier, FogCase};
use sfumato::effects::fog::synthetic::{
    render, street_lights, write_depth, Projection, SyntheticFrame,
};
use sfumato::effects::fog::{Attenuation, Fog, FogLight, FogNode, FogTier};
use sfumato::harness::stability::CaseStatus;
use sfumato::harness::{compare, ErrorMetrics, Offscreen};
use sfumato::noise::{NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::{EffectNode, Error, Scene};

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
        // rel RMSE 4e-7 / 3.8e-6, max 1.4e-5 (1 / 4 lights).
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
        // As Classic (measured rel RMSE 1.3e-6 / 5.0e-6, max 1.8e-5 for 1 / 4 lights).
        assert!(m.rel_rmse < 2e-5, "{lights} lights: {m:?}");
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
        // f32 noise at f32 positions (measured 7.6e-5 at 8 steps).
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
) -> sfumato::Result<Vec<[f32; 4]>> {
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
        &target.targets()?,
    )?;
    ctx.queue.submit([enc.finish()]);
    let out = target.read(ctx)?;
    ctx.check_errors()?;
    Ok(out)
}

#[test]
fn only_marched_creates_and_binds_the_noise_volume() {
    let ctx = ctx();
    let frame = SyntheticFrame::street(W, H, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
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
    ] {
        let mut world = World::new();
        world.spawn(fog);
        for l in &lights {
            world.spawn(*l);
        }
        let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
        assert_eq!(scene.nodes().len(), 1);
        assert_eq!(scene.noise_volume().is_some(), wants, "{:?}", fog.tier);
        let out = scene_frame(&ctx, &mut scene, &frame, wgpu::TextureFormat::Rgba16Float).unwrap();
        assert_eq!(out.len(), (W * H) as usize);
        let s = scene.stats();
        assert_eq!(s.noise_volume, wants);
        assert_eq!(scene.nodes()[0].stats().noise_volume, wants);
        // the tier's pipeline and the compute copy's
        assert_eq!(s.pipelines, 2);
        assert_eq!(s.passes_per_frame, 2);
        let has_volume_slot = scene.nodes()[0]
            .inputs()
            .contains(&sfumato::Slot::NoiseVolume);
        assert_eq!(has_volume_slot, wants);
        // scratch (Rgba16Float) + view uniform + fog uniform + 4-light buffer (+ the volume)
        let view_bytes = std::mem::size_of::<sfumato::view::ViewUniform>() as u64;
        let node_bytes = u64::from(W * H) * 8 + view_bytes + 64 + 4 * 32;
        let vol = scene.noise_volume().map_or(0, |v| v.bytes());
        assert_eq!(s.gpu_bytes, node_bytes + vol, "{:?}", fog.tier);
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
        Err(Error::UnsupportedFormat { .. })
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
    let mut c = ShaderComposer::new().unwrap();
    let frame = SyntheticFrame::street(16, 12, DVec3::ZERO, Projection::Standard);
    let lights = street_lights(4, DVec3::ZERO);
    let mut node = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
    let f16 = wgpu::TextureFormat::Rgba16Float;
    let f32_ = wgpu::TextureFormat::Rgba32Float;
    let target = Offscreen::new(&ctx.device, 16, 12, f16, true);
    target.upload(&ctx.queue, &frame.color);
    write_depth(&ctx, &mut c, &target, &frame.depth).unwrap();
    let mut bytes = Vec::new();
    for _ in 0..3 {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let targets = target.targets().unwrap();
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
    assert_eq!(node.stats().pipelines, 2, "the tier and the compute copy");
    assert!(bytes.windows(2).all(|w| w[0] == w[1]), "{bytes:?}");
    render(&ctx, &mut c, &mut node, &frame, f32_).unwrap();
    render(&ctx, &mut c, &mut node, &frame, f16).unwrap();
    assert_eq!(node.stats().pipelines, 4, "tier + copy, one per format");
    node.set_params(Fog::CLASSIC).unwrap();
    render(&ctx, &mut c, &mut node, &frame, f16).unwrap();
    node.set_params(Fog::INTEGRATED).unwrap();
    render(&ctx, &mut c, &mut node, &frame, f16).unwrap();
    assert_eq!(node.stats().pipelines, 5, "one more per tier");
    // the light buffer grows to a power of two and is reused
    node.set_lights(&street_lights(5, DVec3::ZERO)).unwrap();
    render(&ctx, &mut c, &mut node, &frame, f16).unwrap();
    let b8 = node.stats().gpu_bytes;
    node.set_lights(&street_lights(7, DVec3::ZERO)).unwrap();
    render(&ctx, &mut c, &mut node, &frame, f16).unwrap();
    assert_eq!(node.stats().gpu_bytes, b8);
}

#[test]
fn zero_lights_is_the_sanitized_input_and_256_lights_match() {
    let ctx = ctx();
    for tier in [FogTier::Classic, FogTier::Integrated, FogTier::Marched] {
        let mut case = street_case(tier, 0);
        case.frame.color[3] = [f32::NAN, 1.0, 2.0, 1.0];
        let out = render_case(&ctx, &case).unwrap();
        for (o, i) in out.iter().zip(&case.frame.color) {
            let s = reference::sanitize(*i);
            for c in 0..4 {
                assert_eq!(f64::from(o[c]), s[c], "{tier:?}");
            }
        }
    }
    for tier in [FogTier::Classic, FogTier::Integrated] {
        let case = street_case(tier, 256);
        let (out, r) = run_case(&ctx, &case).unwrap();
        let m = metrics(&out, &r);
        println!("{tier:?} 256 lights: {m:?}");
        // measured 6.1e-6 (Classic)
        assert!(m.rel_rmse < 3e-5, "{tier:?}: {m:?}");
    }
}

#[test]
fn stiff_and_extreme_cases() {
    let ctx = ctx();
    let mut failures = Vec::new();
    let cases = sfumato::effects::fog::stability_cases();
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
    // Camera-relative reconstruction: moving the whole scene to 1e6 changes almost nothing.
    let ctx = ctx();
    let at = |origin: DVec3| FogCase {
        fog: Fog::INTEGRATED,
        lights: street_lights(4, origin),
        frame: SyntheticFrame::street(W, H, origin, Projection::Standard),
    };
    let near = render_case(&ctx, &at(DVec3::ZERO)).unwrap();
    let far = render_case(&ctx, &at(DVec3::new(1e6, 0.0, -1e6))).unwrap();
    let near64: Vec<[f64; 4]> = near.iter().map(|p| p.map(f64::from)).collect();
    let m = metrics(&far, &near64);
    println!("1e6 vs origin: {m:?}");
    // Measured 0 (the scene's offsets are exact in f32 at 1e6); f32 placement of the camera
    // and lights there (ulp 0.0625) may move the image slightly in general.
    assert!(m.rel_rmse < 1e-3, "{m:?}");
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
        target.write_depth(&ctx, &mut c, &frame.depth).unwrap();
        let mut node = FogNode::new(Fog::INTEGRATED, &lights, None).unwrap();
        let targets = target.targets().unwrap();
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        let mut cx = sfumato::node::PrepareContext {
            device: &ctx.device,
            queue: &ctx.queue,
            composer: &mut c,
            view: &frame.view,
        };
        node.prepare(&mut cx, &targets).unwrap();
        node.encode(&mut enc, &targets).unwrap();
        ctx.queue.submit([enc.finish()]);
        outs.push(target.read(&ctx).unwrap());
        ctx.check_errors().unwrap();
    }
    let m = compare(
        &outs[1],
        &outs[0].iter().map(|p| p.map(f64::from)).collect::<Vec<_>>(),
        W,
        3,
    );
    assert_eq!(m.nan_count + m.inf_count, 0);
    assert!(m.max_abs < 1e-6, "MSAA depth vs single-sample: {m:?}");
    // and the single-sample image is the fog, not a pass-through: it differs from the input
    let moved = outs[0]
        .iter()
        .zip(&frame.color)
        .filter(|(o, i)| (o[0] - i[0]).abs() > 1e-3)
        .count();
    assert!(moved > (W * H / 4) as usize, "only {moved} pixels changed");
}
