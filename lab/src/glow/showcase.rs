//! Showcase panel `glow.png`: the seed's scene idea — a shiny golden coin with a specular rim
//! and a few emissive sparks on a dark background, slowly spinning with `time`. Left half:
//! `Glow::CLASSIC`-style glow (13 taps, glow source = the specular part only, as in the seed);
//! right half: `Glow::NATURAL` bloom (the color is its own glow source). Timing keys are the
//! nodes' scopes prefixed `classic:` and `bloom:` (e.g. `bloom:glow`, `bloom:glow/down1`).

use std::collections::BTreeMap;

use crate::context::HeadlessContext;
use crate::harness::bench::{time_nodes, BenchConfig};
use crate::harness::Offscreen;
use sfumato::effects::glow::{Glow, GlowNode};
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::View;

/// The coin scene at `w × h`: (full color, specular-only glow source).
fn coin(w: u32, h: u32, time: f64) -> (Vec<[f32; 4]>, Vec<[f32; 4]>) {
    let spin = (0.35 + 0.65 * (0.6 * time).cos().abs()).max(0.05);
    let light = 0.8 * (0.6 * time).sin();
    let (fw, fh) = (f64::from(w), f64::from(h));
    let r = 0.28 * fh.min(fw);
    let (cx, cy) = (0.5 * fw, 0.52 * fh);
    let mut color = Vec::with_capacity((w * h) as usize);
    let mut spec = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let v = py / fh;
            let mut c = [0.012 + 0.01 * v, 0.012 + 0.008 * v, 0.02 + 0.015 * v];
            let mut s = [0.0; 3];
            // coin: an ellipse (spinning disk) with concentric grooves and a bevelled rim
            let (dx, dy) = ((px - cx) / (r * spin), (py - cy) / r);
            let d = (dx * dx + dy * dy).sqrt();
            let cover = ((1.0 - d) * r * spin.min(1.0) + 0.5).clamp(0.0, 1.0);
            if cover > 0.0 {
                let groove = 0.5 + 0.5 * (d * 42.0).sin();
                let rim = ((d - 0.86) / 0.14).clamp(0.0, 1.0);
                // fake normal: tilt grows towards the rim, grooves wobble it
                let nx = dx * (0.15 + 0.85 * rim) + 0.08 * groove * dx;
                let ny = dy * (0.15 + 0.85 * rim) + 0.08 * groove * dy;
                let hl = ((nx - light).powi(2) + (ny + 0.25).powi(2)).sqrt();
                let specular = 30.0 * (-hl * hl * 18.0).exp() + 12.0 * rim.powi(4);
                let diffuse = 0.2 + 0.15 * groove;
                let gold = [1.0, 0.62, 0.2];
                for k in 0..3 {
                    let sp = specular * gold[k] * cover;
                    c[k] = c[k] * (1.0 - cover) + (diffuse * gold[k]) * cover + sp;
                    s[k] = sp;
                }
            }
            // sparks
            for i in 0..5 {
                let a = f64::from(i) * 1.7 + 0.3 * time;
                let (sx, sy) = (cx + 1.6 * r * a.cos(), cy + 1.2 * r * (1.3 * a).sin());
                if (px - sx).hypot(py - sy) < 1.5 + 0.008 * fh {
                    let e = 20.0 + 10.0 * f64::from(i);
                    c = [c[0] + e, c[1] + 0.6 * e, c[2] + 0.3 * e];
                    s = [s[0] + e, s[1] + 0.6 * e, s[2] + 0.3 * e];
                }
            }
            color.push([c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
            spec.push([s[0] as f32, s[1] as f32, s[2] as f32, 1.0]);
        }
    }
    (color, spec)
}

/// GPU time per scope.
type Timings = BTreeMap<String, crate::harness::TimingStats>;

/// Runs `node` on `scene` at `w × h`: timed frames, then one clean frame whose output is kept.
fn run(
    ctx: &HeadlessContext,
    node: GlowNode,
    scene: &[[f32; 4]],
    w: u32,
    h: u32,
) -> crate::Result<(Vec<[f32; 4]>, Timings)> {
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba16Float, false);
    let mut composer = ShaderComposer::new()?;
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(node)];
    let view = View::default();
    let cfg = BenchConfig {
        width: w,
        height: h,
        quick: true,
        warmup: 2,
        frames: 5,
    };
    target.upload(&ctx.queue, scene);
    let timings = time_nodes(ctx, &mut composer, &mut nodes, &target, &view, &cfg)?;
    // time_nodes glows the target in place every frame: start the kept frame from the scene.
    target.upload(&ctx.queue, scene);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: &mut composer,
        view: &view,
    };
    run_nodes(&mut nodes, &mut cx, &mut enc, &target.targets()?)?;
    ctx.queue.submit([enc.finish()]);
    let out = target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok((out, timings))
}

/// Renders the panel: Classic on the left half, Bloom on the right half.
///
/// # Errors
/// Node, device and readback errors.
pub fn render(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<crate::showcase::ShowcaseImage> {
    let (wl, wr) = ((width / 2).max(1), (width - width / 2).max(1));
    let h = height.max(1);

    let (color_l, spec_l) = coin(wl, h, time);
    let classic = Glow {
        radius: (0.02 * f64::from(h)).clamp(2.0, 256.0) as f32,
        intensity: 1.0,
        ..Glow::CLASSIC
    };
    let mut node = GlowNode::new(classic)?;
    let source = Offscreen::new(&ctx.device, wl, h, wgpu::TextureFormat::Rgba16Float, false);
    source.upload(&ctx.queue, &spec_l);
    node.set_glow_source(Some(&source.color))?;
    let (left, t_left) = run(ctx, node, &color_l, wl, h)?;

    let (color_r, _) = coin(wr, h, time);
    let (right, t_right) = run(ctx, GlowNode::new(Glow::NATURAL)?, &color_r, wr, h)?;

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
        timings.insert(format!("bloom:{k}"), v);
    }
    Ok(crate::showcase::ShowcaseImage {
        name: "glow",
        width,
        height: h,
        hdr,
        timings,
    })
}
