//! Showcase panel `flash.png`: two metal nodes with a sparkling ray between them, the seed's
//! Classic beam on the left and the Bolt tier (tesla coil) on the right; with feature `glow`
//! the frame then goes through the glow node (`Glow::NATURAL`), so the HDR bolts bloom. With
//! `--frames` the noise flows and morphs and the bolts strike anew. Timing keys are the
//! nodes' scopes prefixed `classic:` and `bolt:`.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::{DVec3, Vec3};
use sfumato::effects::flash::{Flash, FlashBeam, FlashNode, FlashTier};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::noise::NoiseVolume;
use sfumato::shader::ShaderComposer;

use super::reference::{clip_from_rel, ray, Frame};
use crate::context::HeadlessContext;
use crate::harness::bench::{time_nodes, BenchConfig};
use crate::harness::Offscreen;
use crate::showcase::ShowcaseImage;

/// The nodes' centres and radius.
const NODES: [DVec3; 2] = [DVec3::new(-1.45, -0.1, 0.0), DVec3::new(1.45, 0.1, 0.0)];
const RADIUS: f64 = 0.28;

/// The scene's color and depth: a dark room and two shaded metal spheres.
fn scene(frame: &mut Frame) -> Vec<[f32; 4]> {
    let m = clip_from_rel(&frame.view);
    let cam = frame.view.camera_position;
    let light = DVec3::new(0.4, 0.8, 0.5).normalize();
    let mut color = Vec::with_capacity((frame.width * frame.height) as usize);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let (o, r) = ray(&frame.view, x, y);
            let v = f64::from(y) / f64::from(frame.height.max(1));
            let mut c = [0.010 + 0.006 * v, 0.010 + 0.006 * v, 0.018 + 0.01 * v];
            let mut best = f64::INFINITY;
            for n in NODES {
                let oc = o - (n - cam);
                let b = oc.dot(r);
                let disc = b * b - (oc.length_squared() - RADIUS * RADIUS);
                if disc >= 0.0 {
                    let t = -b - disc.sqrt();
                    if t > 0.0 && t < best {
                        best = t;
                        let p = o + t * r;
                        let nrm = (p - (n - cam)).normalize();
                        let diff = nrm.dot(light).max(0.0);
                        let spec = (nrm.dot((light - r).normalize())).max(0.0).powi(40);
                        let k = 0.05 + 0.25 * diff;
                        c = [
                            k * 0.8 + 2.0 * spec,
                            k * 0.82 + 2.0 * spec,
                            k * 0.9 + 2.2 * spec,
                        ];
                    }
                }
            }
            let i = (y * frame.width + x) as usize;
            if best.is_finite() {
                let cl = m * (o + best * r).extend(1.0);
                frame.depth[i] = (cl.z / cl.w) as f32;
            }
            color.push([c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
        }
    }
    color
}

/// The ray between the nodes' facing surfaces.
fn beams() -> Vec<FlashBeam> {
    let a = NODES[0] + DVec3::new(RADIUS * 0.8, 0.0, 0.0);
    let b = NODES[1] - DVec3::new(RADIUS * 0.8, 0.0, 0.0);
    vec![FlashBeam {
        width: 0.45,
        ..FlashBeam::new(a.as_vec3(), b.as_vec3())
    }]
}

type Timings = BTreeMap<String, crate::harness::TimingStats>;

/// One panel: the scene, the flash node (and glow when compiled in), timed, then one frame.
fn panel(
    ctx: &HeadlessContext,
    params: Flash,
    w: u32,
    h: u32,
    time: f64,
) -> crate::Result<(Vec<[f32; 4]>, Timings)> {
    let mut frame = Frame::new(w, h, true, false);
    frame.view.time = time;
    let color = scene(&mut frame);
    let mut composer = ShaderComposer::new()?;
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, true);
    target.write_depth(&ctx.device, &ctx.queue, &mut composer, &frame.depth)?;
    let volume = match params.volume_request() {
        Some(d) => Some(Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            &mut composer,
            d,
        )?)),
        None => None,
    };
    let mut nodes: Vec<Box<dyn EffectNode>> =
        vec![Box::new(FlashNode::new(params, &beams(), volume)?)];
    let cfg = BenchConfig {
        width: w,
        height: h,
        quick: true,
        warmup: 2,
        frames: 5,
    };
    target.upload(&ctx.queue, &color);
    let timings = time_nodes(ctx, &mut composer, &mut nodes, &target, &frame.view, &cfg)?;
    // the timed frames add light again and again: the kept frame starts from the scene, and
    // (feature `glow`) goes through the glow node after the flash (untimed here: on lavapipe,
    // `time_nodes` with two nodes, two glow nodes included, crashes in a debug-label push;
    // glow's own panel times it)
    #[cfg(feature = "glow")]
    nodes.push(Box::new(sfumato::effects::glow::GlowNode::new(
        sfumato::effects::glow::Glow::NATURAL,
    )?));
    target.upload(&ctx.queue, &color);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut composer,
        view: &frame.view,
    };
    run_nodes(&mut nodes, &mut cx, &mut enc, &target.targets()?)?;
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok((out, timings))
}

/// Renders the panel: Classic on the left half, Bolt on the right half, at `time`.
///
/// # Errors
/// Node, device and readback errors.
pub fn render(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    let (wl, wr) = ((width / 2).max(1), (width - width / 2).max(1));
    let h = height.max(1);
    let classic = Flash {
        intensity: 1.5,
        falloff: 0.2,
        ambient: 0.35,
        ..Flash::CLASSIC
    };
    let bolt = Flash {
        tier: FlashTier::Bolt,
        color: Vec3::new(0.5, 0.4, 1.0),
        ..Flash::TESLA_COIL
    };
    let (left, t_left) = panel(ctx, classic, wl, h, time)?;
    let (right, t_right) = panel(ctx, bolt, wr, h, time)?;
    let mut hdr = Vec::with_capacity((width * h) as usize);
    for y in 0..h as usize {
        hdr.extend_from_slice(&left[y * wl as usize..(y + 1) * wl as usize]);
        if width > 1 {
            hdr.extend_from_slice(&right[y * wr as usize..(y + 1) * wr as usize]);
        }
    }
    hdr.truncate((width * h) as usize);
    let mut timings = BTreeMap::new();
    for (k, v) in t_left {
        timings.insert(format!("classic:{k}"), v);
    }
    for (k, v) in t_right {
        timings.insert(format!("bolt:{k}"), v);
    }
    Ok(ShowcaseImage {
        name: "flash",
        width,
        height: h,
        hdr,
        timings,
    })
}
