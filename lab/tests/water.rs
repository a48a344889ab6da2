//! Water: GPU output against the independent f64 references (lab/src/water/reference.rs).
//! Bounds were set on Mesa lavapipe (llvmpipe, Vulkan) with a margin; each names what it covers.
#![cfg(feature = "water")]

use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};
use sfumato::effects::water::spectrum::cascade_waves;
use sfumato::effects::water::{Water, WaterNode, WaterPlane};
use sfumato::node::Slot;
use sfumato::noise::{NoiseFormat, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::{Effect, EffectNode};
use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::stability::CaseStatus;
use sfumato_lab::water::frame::{cube_face, face_cubemap, pixel_dir, render, WaterFrame};
use sfumato_lab::water::reference::{classic_image, flat_hit, ocean_fields_at};
use sfumato_lab::water::stability::{
    self, classic_alu, classic_reference, exceeding, render_case, sea_case,
};

const W: u32 = 48;
const H: u32 = 32;
const F32: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

fn ctx() -> HeadlessContext {
    HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

/// Pixels the water changed (guards against a pass that does nothing).
fn water_pixels(case: &stability::WaterCase) -> usize {
    (0..H)
        .flat_map(|y| (0..W).map(move |x| (x, y)))
        .filter(|&(x, y)| flat_hit(&case.frame, &case.planes, x, y, 1e4).is_some())
        .count()
}

#[test]
fn classic_matches_the_f64_reference() {
    let ctx = ctx();
    let case = sea_case(classic_alu(), W, H);
    let n = water_pixels(&case);
    // the lower half of the view minus the pillar
    assert!(n > (W * H / 3) as usize, "only {n} water pixels");
    let out = render_case(&ctx, &case, true).unwrap();
    let r = classic_reference(&case);
    let (bad, worst) = exceeding(&out, &r, stability::CLASSIC_TOLERANCE);
    let max = out
        .iter()
        .zip(&r)
        .flat_map(|(o, r)| (0..3).map(move |c| (f64::from(o[c]) - r[c]).abs()))
        .fold(0.0, f64::max);
    eprintln!(
        "classic ALU: {bad} of {} pixels above 1e-3, max |err| {max:.3e}",
        out.len()
    );
    // bound: 2 % silhouette pixels (stability module docs); lavapipe measured 0 pixels, max
    // error 4.6e-6 over all pixels; the max over all pixels is bounded at 1e-4 here
    assert!(
        bad as f64 <= 0.02 * out.len() as f64,
        "{bad} pixels; {worst:?}"
    );
    assert!(max < 1e-4, "max {max}");
    // the pillar occludes the water: where it stands above the water its pixels keep the host
    // colour (its submerged part is seen through the surface: water is drawn there)
    let mut above = 0;
    for y in 0..H {
        for x in 0..W {
            let i = (y * W + x) as usize;
            let c = case.frame.color[i];
            let p = case
                .frame
                .view
                .world_point(x, y, f64::from(case.frame.depth[i]));
            if c[0] == 0.5 && c[1] == 0.1 && p.y > 0.05 {
                assert_eq!(out[i], c, "water drawn over the pillar at ({x}, {y})");
                above += 1;
            }
        }
    }
    assert!(above > 3, "{above} pillar pixels above the water");
}

#[test]
fn classic_volume_path_against_analytic_noise() {
    let ctx = ctx();
    let case = sea_case(Water::CLASSIC, W, H);
    let mut composer = ShaderComposer::new().unwrap();
    let desc = NoiseVolumeDesc {
        size: 128,
        format: NoiseFormat::R8Unorm,
    };
    let vol = Arc::new(NoiseVolume::new(&ctx.device, &ctx.queue, &mut composer, desc).unwrap());
    let mut node = WaterNode::new(case.water, &case.planes, Some(vol)).unwrap();
    let out = render(&ctx, &mut composer, &mut node, &case.frame, F32, true, None).unwrap();
    let r = classic_reference(&case);
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0);
    for (o, r) in out.iter().zip(&r) {
        for c in 0..3 {
            let e = (f64::from(o[c]) - r[c]).abs();
            sum += e;
            max = max.max(e);
            n += 1;
        }
    }
    let mean = sum / f64::from(n);
    eprintln!("classic volume 128^3 R8: mean |err| {mean:.3e}, max {max:.3e}");
    // 8-bit trilinear noise against the analytic function: a quantisation step 1/255 scaled by
    // normal_scale 0.5 moves the normal by ~2e-3, the factor by less; lavapipe measured mean
    // 3.9e-4, max 6.9e-3; bounds 2e-3 and 3e-2
    assert!(mean < 2e-3 && max < 3e-2, "mean {mean}, max {max}");
    assert!(node.stats().noise_volume);
}

/// Distinct face colours, exact in f16.
const FACES: [[f32; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 1.0],
    [1.0, 0.0, 1.0],
];

/// Flat water (normal scale 0) with b = 1: every water pixel is the environment at R.
fn mirror() -> Water {
    Water {
        normal_scale: 0.0,
        b: 1.0,
        ..classic_alu()
    }
}

#[test]
fn reflection_picks_the_face_of_a_host_cubemap() {
    let ctx = ctx();
    let mut case = sea_case(mirror(), W, H);
    // a wide view so the reflections reach +Y, -Z and the side faces
    case.frame = WaterFrame::new(
        W,
        H,
        DVec3::new(0.0, 3.0, 0.0),
        DVec3::new(0.0, -6.0, -10.0),
        1.6,
        Default::default(),
    );
    let (_t, env) = face_cubemap(&ctx, 8, FACES);
    let mut composer = ShaderComposer::new().unwrap();
    let mut node = WaterNode::new(case.water, &case.planes, None).unwrap();
    let out = render(
        &ctx,
        &mut composer,
        &mut node,
        &case.frame,
        F32,
        true,
        Some(&env),
    )
    .unwrap();
    let mut faces_seen = [0usize; 6];
    for y in 0..H {
        for x in 0..W {
            let Some(_) = flat_hit(&case.frame, &case.planes, x, y, 1e4) else {
                continue;
            };
            let d = pixel_dir(&case.frame.view, x, y);
            let r = DVec3::new(d.x, -d.y, d.z);
            let (face, margin) = cube_face(r);
            // linear filtering blends faces within half a texel of an edge (8 texels: ratio
            // 7/8); keep pixels whose major axis leads by 20 %
            if margin < 0.2 {
                continue;
            }
            let o = out[(y * W + x) as usize];
            for c in 0..3 {
                assert!(
                    (o[c] - FACES[face][c]).abs() < 2e-3,
                    "pixel ({x}, {y}): R {r:?} face {face}: got {o:?}"
                );
            }
            faces_seen[face] += 1;
        }
    }
    eprintln!("faces seen: {faces_seen:?}");
    assert!(
        faces_seen.iter().filter(|&&n| n > 0).count() >= 2,
        "{faces_seen:?}"
    );
}

#[test]
fn without_an_environment_the_constant_sky_colour_is_reflected() {
    let ctx = ctx();
    let case = sea_case(mirror(), W, H);
    let out = render_case(&ctx, &case, true).unwrap();
    let sky = case.water.sky_color;
    let mut n = 0;
    for y in 0..H {
        for x in 0..W {
            if flat_hit(&case.frame, &case.planes, x, y, 1e4).is_some() {
                let o = out[(y * W + x) as usize];
                assert_eq!([o[0], o[1], o[2]], sky.to_array(), "pixel ({x}, {y})");
                n += 1;
            }
        }
    }
    assert!(n > 100);
}

fn read_buffer(ctx: &HeadlessContext, buf: &wgpu::Buffer) -> Vec<[f32; 4]> {
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: buf.size(),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buf, 0, &staging, 0, buf.size());
    ctx.queue.submit([enc.finish()]);
    let bytes = sfumato_lab::readback::map_buffer(&ctx.device, &staging).unwrap();
    bytemuck::cast_slice(&bytes).to_vec()
}

/// Runs one Ocean frame at `time` and compares its inverse-FFT fields with the direct f64 DFT
/// at 48 grid points per cascade; returns the worst error relative to each field's RMS.
fn fft_against_dft(n: u32, time: f64) -> f64 {
    let ctx = ctx();
    let water = Water {
        fft_size: n,
        cascades: 2,
        ..Water::CHOPPY
    };
    let mut case = sea_case(water, 16, 16);
    case.frame.view.time = time;
    let mut composer = ShaderComposer::new().unwrap();
    let mut node = WaterNode::new(water, &case.planes, None).unwrap();
    render(&ctx, &mut composer, &mut node, &case.frame, F32, true, None).unwrap();
    let [a, b] = node.ocean_fields().unwrap();
    let (a, b) = (read_buffer(&ctx, a), read_buffer(&ctx, b));
    let mut worst = 0.0f64;
    for c in 0..2usize {
        let waves = cascade_waves(&water, c);
        let pts: Vec<(u32, u32)> = (0..48u32)
            .map(|i| ((i * 37 + 5) % n, (i * 53 + 11) % n))
            .collect();
        let refs: Vec<[f64; 8]> = pts
            .iter()
            .map(|&(x, z)| ocean_fields_at(&waves, f64::from(water.loop_period), time, x, z))
            .collect();
        for field in 0..8 {
            let rms =
                (refs.iter().map(|r| r[field] * r[field]).sum::<f64>() / refs.len() as f64).sqrt();
            if rms == 0.0 {
                continue;
            }
            for (&(x, z), r) in pts.iter().zip(&refs) {
                let i = c * (n * n) as usize + (z * n + x) as usize;
                let g = if field < 4 {
                    a[i][field]
                } else {
                    b[i][field - 4]
                };
                let e = (f64::from(g) - r[field]).abs() / rms;
                assert!(e.is_finite());
                worst = worst.max(e);
            }
        }
    }
    worst
}

#[test]
fn ocean_fft_matches_a_direct_dft_at_64_and_128() {
    for n in [64, 128] {
        let e = fft_against_dft(n, 3.7);
        eprintln!("n = {n}, t = 3.7 s: worst |fft - dft| / rms = {e:.3e}");
        // f32 butterflies: ~log2(n)·2^-24 of the field's energy per output; lavapipe measured
        // 5.1e-6 (n = 64) and 5.4e-6 (n = 128); bound 1e-4
        assert!(e < 1e-4, "n = {n}: {e}");
    }
}

#[test]
fn ocean_phases_stay_exact_at_time_1e7() {
    let e = fft_against_dft(64, 1e7);
    eprintln!("n = 64, t = 1e7 s: worst |fft - dft| / rms = {e:.3e}");
    // τ = (t mod T)/T is wrapped in f64; its f32 rounding (2^-24) times M_lo < 4096 gives
    // ≤ 2.4e-4 cycle of phase error per wave; lavapipe measured 3.0e-4 of the RMS; bound 2e-3
    assert!(e < 2e-3, "{e}");
}

#[test]
fn zero_wind_is_a_flat_sea() {
    let ctx = ctx();
    let water = Water {
        wind_speed: 0.0,
        fft_size: 32,
        ..Water::CALM_SEA
    };
    let case = sea_case(water, 16, 16);
    let mut composer = ShaderComposer::new().unwrap();
    let mut node = WaterNode::new(water, &case.planes, None).unwrap();
    let out = render(&ctx, &mut composer, &mut node, &case.frame, F32, true, None).unwrap();
    assert!(out.iter().flatten().all(|v| v.is_finite()));
    let [a, _] = node.ocean_fields().unwrap();
    assert!(read_buffer(&ctx, a).iter().flatten().all(|v| *v == 0.0));
}

#[test]
fn stiff_cases_are_finite_bounded_and_agree() {
    let ctx = ctx();
    let mut failed = Vec::new();
    for c in stability::cases() {
        let o = (c.run)(&ctx).unwrap();
        eprintln!(
            "{}: {} max {:.4} bound {:.4}",
            c.name,
            o.status.csv(),
            o.max_value,
            o.bound
        );
        let expect_rejected = c.name.starts_with("invalid_");
        match (&o.status, expect_rejected) {
            (CaseStatus::Ok, false) | (CaseStatus::Rejected(_), true) => {}
            _ => failed.push(format!("{}: {:?}", c.name, o.status)),
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
    assert!(stability::cases().len() >= 8);
}

#[test]
fn warm_frames_build_nothing_new() {
    let ctx = ctx();
    for water in [
        classic_alu(),
        Water {
            fft_size: 32,
            ..Water::CALM_SEA
        },
    ] {
        let case = sea_case(water, 16, 16);
        let mut composer = ShaderComposer::new().unwrap();
        let mut node = WaterNode::new(water, &case.planes, None).unwrap();
        let target = sfumato_lab::harness::Offscreen::new(&ctx.device, 16, 16, F32, true);
        target
            .write_depth(&ctx.device, &ctx.queue, &mut composer, &case.frame.depth)
            .unwrap();
        let mut counts = Vec::new();
        for f in 0..3 {
            let mut view = case.frame.view;
            view.time = f64::from(f) * 0.1;
            sfumato_lab::render_once(
                &ctx,
                &mut [&mut node],
                sfumato_lab::RenderOnce {
                    target: &target,
                    view: &view,
                    composer: &mut composer,
                    in_place: None,
                },
            )
            .unwrap();
            counts.push((
                composer.pipelines_created(),
                node.bind_group_builds(),
                node.stats().gpu_bytes,
            ));
        }
        assert_eq!(counts[1], counts[2], "{counts:?}");
        assert_eq!(counts[0], counts[1], "{counts:?}");
    }
}

#[test]
fn slots_and_leaving_out() {
    let w = Water::CALM_SEA;
    assert!(w.reads().contains(&Slot::EnvironmentCubemap));
    assert!(!w.reads().contains(&Slot::NoiseVolume));
    assert!(Water::CLASSIC.reads().contains(&Slot::NoiseVolume));
    assert!(classic_alu().noise_request().is_none());
    let node = WaterNode::new(w, &[WaterPlane::new(Vec3::ZERO, Vec2::ONE)], None).unwrap();
    assert_eq!(
        node.stats().gpu_bytes,
        0,
        "nothing before the first prepare"
    );
}

#[test]
fn classic_reference_is_not_trivial() {
    // the reference varies over the water (noise normals), so agreement is not vacuous
    let case = sea_case(classic_alu(), W, H);
    let sky = case.water.sky_color.as_dvec3().to_array();
    let r = classic_image(&case.water, &case.planes, &case.frame, &|_| sky);
    let water: Vec<f64> = r
        .iter()
        .zip(&case.frame.color)
        .filter(|(a, c)| (a[0] - f64::from(c[0])).abs() > 1e-9)
        .map(|(a, _)| a[2])
        .collect();
    let (lo, hi) = water
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    assert!(hi - lo > 0.05, "{lo}..{hi}");
}

/// Relative RMS difference of the colour channels.
fn rel_rms(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let (mut e, mut n) = (0.0f64, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        for c in 0..3 {
            e += (f64::from(p[c]) - f64::from(q[c])).powi(2);
            n += f64::from(q[c]).powi(2);
        }
    }
    (e / n.max(1e-30)).sqrt()
}

#[test]
fn fewer_cascades_leave_out_the_finer_bands() {
    // cascade c's waves do not depend on the cascade count, so the image with all three is
    // the reference of the others: dropping the finest band costs less than dropping two
    let ctx = ctx();
    let render_with = |cascades| {
        let water = Water {
            fft_size: 32,
            cascades,
            ..Water::CALM_SEA
        };
        render_case(&ctx, &sea_case(water, W, H), true).unwrap()
    };
    let three = render_with(3);
    let (e1, e2) = (
        rel_rms(&render_with(1), &three),
        rel_rms(&render_with(2), &three),
    );
    eprintln!("ocean rel RMS against 3 cascades: 1 cascade {e1:.4}, 2 cascades {e2:.4}");
    assert!(e1 > e2 && e2 > 1e-4, "{e1} {e2}");
}

#[test]
fn scene_runs_water_from_the_world_and_prunes_it() {
    use bevy_ecs::world::World;
    let ctx = ctx();
    let case = sea_case(classic_alu(), W, H);
    let mut world = World::new();
    let cam = world.spawn(case.water).id();
    world.spawn(case.planes[0]);
    let mut scene = sfumato::Scene::build(&mut world, &ctx.device, &ctx.queue).unwrap();
    let target = sfumato_lab::harness::Offscreen::new(&ctx.device, W, H, F32, true);
    let mut composer = ShaderComposer::new().unwrap();
    target.upload(&ctx.queue, &case.frame.color);
    target
        .write_depth(&ctx.device, &ctx.queue, &mut composer, &case.frame.depth)
        .unwrap();
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let targets = target.targets().unwrap();
    scene
        .render(
            &ctx.device,
            &ctx.queue,
            &case.frame.view,
            &mut enc,
            &targets,
        )
        .unwrap();
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue).unwrap();
    let direct = render_case(&ctx, &case, true).unwrap();
    assert_eq!(out, direct, "the scene's water is the node's water");
    assert!(scene.stats().passes_per_frame >= 1);
    world.entity_mut(cam).remove::<Water>();
    scene.update(&mut world, &ctx.device, &ctx.queue).unwrap();
    let s = scene.stats();
    assert_eq!(
        (s.pipelines, s.gpu_bytes, s.passes_per_frame),
        (0, 0, 0),
        "{s:?}"
    );
}
