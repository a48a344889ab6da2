//! Electric flash: GPU output against the independent CPU f64 reference
//! (lab/src/flash/reference.rs), the copy path, the tiling's cost, and what the node leaves
//! out. Bounds were set on Mesa lavapipe (llvmpipe, Vulkan) with a margin; each names what it
//! covers.
#![cfg(feature = "flash")]

use glam::Vec3;
use sfumato::effects::flash::{Flash, FlashBeam, FlashNode};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;
use sfumato::EffectNode;
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::flash::reference::{self, Frame};
use sfumato_lab::flash::{render, target};
use sfumato_lab::harness::{compare, ErrorMetrics};
use sfumato_lab::{render_once, RenderOnce};

const W: u32 = 64;
const H: u32 = 48;

/// Relative RMSE bound of the ALU-noise tiers against the f64 reference. Error sources: the
/// f32 camera-relative geometry (≈1e-6 relative in x and y), the noise's f32 evaluation
/// (≤ 4.5e-5 absolute, the noise test's ALU bound) moving `b`, and f32 shading. lavapipe
/// measured 4.4e-6 (Classic, standard depth), 9e-7 (Classic, reverse-Z) and 1.1e-5 (Tesla
/// coil Bolt, reverse-Z); 1e-4 leaves a margin of about 10.
const REL_RMSE_ALU: f64 = 1e-4;
/// Largest single-pixel error over the brightest reference value (Bolt): the core's slope
/// (4·2/core_width ≈ 270 per y unit, times rgb ≤ 3) times the y error above (≈2e-5) and the
/// noise error (9e-5·slope) is ≤ 0.1 of a 40-unit peak = 2.5e-3. lavapipe: 2.8e-5 (Bolt),
/// 2e-5 (Classic).
const MAX_REL_ALU: f64 = 2.5e-3;

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn alu(p: Flash) -> Flash {
    Flash {
        noise: NoiseSource::Alu,
        ..p
    }
}

/// GPU against reference for the test beams; returns the metrics and the peak reference value.
fn check(p: Flash, frame: &Frame, in_place: Option<bool>) -> (ErrorMetrics, f64, Vec<[f32; 4]>) {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let beams = reference::beams();
    let out = render(&ctx, &mut c, p, &beams, frame, in_place).unwrap();
    let r = reference::image(&p, &beams, frame);
    let m = compare(&out, &r, frame.width, 3);
    let peak = r.iter().flat_map(|p| p[..3].to_vec()).fold(0.0, f64::max);
    let lit = r.iter().filter(|p| p[0] > 1e-3).count();
    eprintln!("{:?}: {m:?}, peak {peak}, {lit} lit pixels", p.tier);
    assert_eq!(m.nan_count + m.inf_count, 0);
    // the scene must exercise the effect: a fifth of the frame lit, some of it behind the wall
    assert!(lit > (W * H / 8) as usize, "{lit} lit pixels");
    (m, peak, out)
}

#[test]
fn classic_matches_the_f64_reference() {
    let mut frame = Frame::new(W, H, false, true);
    frame.view.time = 3.7;
    let (m, peak, _) = check(alu(Flash::CLASSIC), &frame, None);
    assert!(m.rel_rmse <= REL_RMSE_ALU, "{m:?}");
    assert!(m.max_abs <= MAX_REL_ALU * peak, "{m:?}");
}

#[test]
fn classic_matches_the_f64_reference_reverse_z() {
    let mut frame = Frame::new(W, H, true, true);
    frame.view.time = 1e4 + 0.25;
    let (m, peak, _) = check(alu(Flash::CLASSIC), &frame, None);
    assert!(m.rel_rmse <= REL_RMSE_ALU, "{m:?}");
    assert!(m.max_abs <= MAX_REL_ALU * peak, "{m:?}");
}

#[test]
fn bolt_matches_the_f64_reference_reverse_z_and_the_copy_path_agrees() {
    let mut frame = Frame::new(W, H, true, true);
    frame.view.time = 1.3;
    let p = alu(Flash::TESLA_COIL);
    let (m, peak, in_place) = check(p, &frame, None);
    assert!(m.rel_rmse <= REL_RMSE_ALU, "{m:?}");
    assert!(m.max_abs <= MAX_REL_ALU * peak, "{m:?}");
    // the copy path runs the same arithmetic on a scratch copy: the same pixels
    let (_, _, copied) = check(p, &frame, Some(false));
    let d = in_place
        .iter()
        .zip(&copied)
        .flat_map(|(a, b)| (0..4).map(move |k| (a[k] - b[k]).abs()))
        .fold(0.0f32, f32::max);
    assert!(d <= 1e-6 * peak as f32, "copy path differs by {d}");
}

#[test]
fn storm_bolt_and_arc_match_the_f64_reference() {
    let frame = Frame::new(W, H, false, true);
    for p in [Flash::STORM_BOLT, Flash::ARC] {
        let (m, peak, _) = check(alu(p), &frame, None);
        assert!(m.rel_rmse <= REL_RMSE_ALU, "{m:?}");
        assert!(m.max_abs <= MAX_REL_ALU * peak, "{m:?}");
    }
}

/// The shared volume (64³ R8, trilinear) against the analytic noise: the 8-bit quantisation
/// (≤ 1/510) and the trilinear interpolation of a 4-octave fBm at 64 texels per tile (the
/// finest octave has 4 texels per period) move `b` by a few hundredths, which the steep
/// glow turns into a relative RMSE of a few hundredths on lavapipe (0.022 Classic, 0.056
/// Arc); bound 0.2. The ALU tests above hold the formulas; this holds the volume's binding and
/// coordinates (a wrong mapping gives errors of order 1).
#[test]
fn volume_noise_tracks_the_alu_reference() {
    let frame = Frame::new(W, H, false, false);
    for p in [Flash::CLASSIC, Flash::ARC] {
        let (m, _, _) = check(p, &frame, None);
        assert!(m.rel_rmse <= 0.2, "{m:?}");
    }
}

#[test]
fn nothing_on_screen_records_and_creates_nothing() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let frame = Frame::new(32, 24, false, false);
    let behind = [
        FlashBeam::new(Vec3::new(-1.0, 0.0, 6.0), Vec3::new(1.0, 0.0, 6.0)),
        FlashBeam::new(Vec3::new(40.0, 0.0, 0.0), Vec3::new(41.0, 0.0, 0.0)),
        FlashBeam::new(Vec3::ONE, Vec3::ONE),
    ];
    for beams in [&[][..], &behind[..]] {
        let mut node = FlashNode::new(alu(Flash::ARC), beams, None).unwrap();
        let t = target(&ctx, &mut c, &frame, wgpu::TextureFormat::Rgba16Float).unwrap();
        let out = render_once(
            &ctx,
            &mut [&mut node],
            RenderOnce {
                target: &t,
                view: &frame.view,
                composer: &mut c,
                in_place: Some(false),
            },
        )
        .unwrap();
        let s = node.stats();
        assert_eq!(node.touched_tiles(), 0);
        assert_eq!(
            (s.passes_per_frame, s.pipelines, s.gpu_bytes),
            (0, 0, 0),
            "{s:?}"
        );
        assert!(out.iter().all(|p| *p == [0.0, 0.0, 0.0, 1.0]));
    }
    assert_eq!(c.pipelines_created(), 0, "no pipeline compiled");
}

#[test]
fn cost_scales_with_covered_tiles_and_warm_frames_allocate_nothing() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let frame = Frame::new(256, 192, false, false);
    let t = target(&ctx, &mut c, &frame, wgpu::TextureFormat::Rgba16Float).unwrap();
    let tiles = |beams: &[FlashBeam], c: &mut ShaderComposer| {
        let mut node = FlashNode::new(alu(Flash::CLASSIC), beams, None).unwrap();
        let mut last = None;
        for _ in 0..3 {
            render_once(
                &ctx,
                &mut [&mut node],
                RenderOnce {
                    target: &t,
                    view: &frame.view,
                    composer: c,
                    in_place: None,
                },
            )
            .unwrap();
            let now = (
                node.stats(),
                node.bind_group_builds(),
                c.pipelines_created(),
            );
            if let Some(l) = last {
                assert_eq!(l, now, "a warm frame created something");
            }
            last = Some(now);
        }
        node.touched_tiles()
    };
    let small = FlashBeam {
        width: 0.05,
        ..FlashBeam::new(Vec3::new(-0.1, 0.0, 0.0), Vec3::new(0.1, 0.0, 0.0))
    };
    let wide = FlashBeam {
        width: 0.05,
        ..FlashBeam::new(Vec3::new(-2.0, -1.5, 0.0), Vec3::new(2.0, 1.5, 0.0))
    };
    let (n_small, n_wide) = (tiles(&[small], &mut c), tiles(&[wide], &mut c));
    // 256×192 has 16×12 = 192 tiles. The small beam spans ±0.1 of a ±1.85 half-view (about
    // 14 × 4 px): at most 2×2 tiles. The diagonal spans the frame's bounding box (192
    // tiles) but covers a strip about 3 tiles wide along its 20-tile diagonal.
    assert!((1..=4).contains(&n_small), "{n_small}");
    assert!((16..=80).contains(&n_wide), "{n_wide}");
}

/// NaN and huge host colors: the touched tiles' pixels are read with NaN → 0 and clamped to
/// 65504, so everything the node writes is finite; pixels of untouched tiles are not written
/// (they keep the host's values).
#[test]
fn nan_host_color_is_sanitized_where_written() {
    let ctx = ctx();
    let mut c = ShaderComposer::new().unwrap();
    let frame = Frame::new(48, 32, false, false);
    let beam = FlashBeam {
        width: 0.2,
        ..FlashBeam::new(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0))
    };
    let mut node = FlashNode::new(alu(Flash::ARC), &[beam], None).unwrap();
    let t = target(&ctx, &mut c, &frame, wgpu::TextureFormat::Rgba32Float).unwrap();
    let host: Vec<[f32; 4]> = (0..48 * 32)
        .map(|i| match i % 3 {
            0 => [f32::NAN, 1.0, 2.0, 1.0],
            1 => [f32::INFINITY, 0.5, 0.0, f32::NAN],
            _ => [0.1, 0.1, 0.1, 1.0],
        })
        .collect();
    t.upload(&ctx.queue, &host);
    let out = render_once(
        &ctx,
        &mut [&mut node],
        RenderOnce {
            target: &t,
            view: &frame.view,
            composer: &mut c,
            in_place: None,
        },
    )
    .unwrap();
    let tiles = node.touched_tiles();
    assert!(tiles > 0);
    // the beam is in the middle: its tile row, columns 1 and 2 of the 3×2 tiles, is written
    let (mut written, mut kept) = (0, 0);
    for (i, (o, h)) in out.iter().zip(&host).enumerate() {
        let (x, y) = (i as u32 % 48, i as u32 / 48);
        let changed = o.iter().zip(h).any(|(a, b)| a.to_bits() != b.to_bits());
        if changed {
            written += 1;
            assert!(
                o.iter().all(|v| v.is_finite() && *v <= 65504.0),
                "({x}, {y}): {o:?}"
            );
        } else {
            kept += 1;
        }
    }
    assert!(
        written > 0 && written <= tiles as usize * 256,
        "{written} written, {tiles} tiles"
    );
    assert!(kept > 0, "pixels outside the touched tiles are not written");
}

/// Through `sfumato::Scene`: beams are gathered from the world's `FlashBeam` entities at each
/// update, the Bolt tier with the volume asks for the shared noise volume (64³ R8), ALU noise
/// does not, and the image matches the node run by hand.
#[test]
fn scene_gathers_beams_and_the_volume_follows_the_noise_source() {
    use bevy_ecs::world::World;
    use sfumato::Scene;
    let ctx = ctx();
    let mut world = World::new();
    let cam = world.spawn(alu(Flash::CLASSIC)).id();
    let mut scene = Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(scene.node_mut::<Flash>(cam).unwrap().beams().len(), 0);
    for b in reference::beams() {
        world.spawn(b);
    }
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    assert_eq!(scene.node_mut::<Flash>(cam).unwrap().beams().len(), 3);
    assert!(scene.noise_volume().is_none(), "ALU noise reads no volume");
    *world.get_mut::<Flash>(cam).unwrap() = Flash::ARC;
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    let v = scene.noise_volume().expect("the Bolt tier's volume");
    assert_eq!(
        (v.desc().size, v.desc().format),
        (64, sfumato::noise::NoiseFormat::R8Unorm)
    );

    let frame = Frame::new(W, H, false, true);
    let mut c = ShaderComposer::new().unwrap();
    let t = target(&ctx, &mut c, &frame, wgpu::TextureFormat::Rgba32Float).unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    scene
        .render(
            &ctx.device,
            &ctx.queue,
            &frame.view,
            &mut enc,
            &t.targets().unwrap(),
        )
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    let out = t.read(&ctx.device, &ctx.queue).unwrap();
    let by_hand = render(&ctx, &mut c, Flash::ARC, &reference::beams(), &frame, None).unwrap();
    assert_eq!(
        out, by_hand,
        "the scene's node draws what the node draws by hand"
    );
}
