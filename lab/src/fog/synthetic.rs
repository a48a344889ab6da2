//! A deterministic synthetic host frame for the fog's tests, bench, stability cases and
//! examples: a night street (ground plane, a few boxes, sky) ray-cast analytically in f64 for a
//! camera, giving HDR color and a depth buffer; deterministic light sets; and a one-shot render.

use glam::{DVec3, DVec4, Vec3};

use super::reference::{rel_from_clip, FrameInput};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::offscreen::Offscreen;
use crate::render::{render_once, RenderOnce};
use sfumato::effects::fog::FogLight;
use sfumato::effects::fog::FogNode;
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

/// The projection of a synthetic camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Projection {
    /// wgpu depth 0 (near) .. 1 (far); sky pixels get depth 1 (the far plane).
    Standard,
    /// Reverse-Z with an infinite far plane (Bevy's): sky pixels get depth 0, which
    /// reconstructs to a non-finite point.
    ReverseInfinite,
}

/// A host frame: camera, color and depth, row-major.
#[derive(Clone, Debug)]
pub struct SyntheticFrame {
    /// The camera.
    pub view: View,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// HDR color (linear).
    pub color: Vec<[f32; 4]>,
    /// Depth-buffer values.
    pub depth: Vec<f32>,
}

/// Ground color of the street (dim, lit by the night).
const GROUND: [f64; 3] = [0.03, 0.03, 0.035];
/// Sky color.
const SKY: [f32; 3] = [0.004, 0.006, 0.012];
/// Boxes: min corner, max corner, color (relative to the scene origin).
const BOXES: [([f64; 3], [f64; 3], [f64; 3]); 4] = [
    ([-14.0, 0.0, -40.0], [-7.0, 10.0, -10.0], [0.05, 0.04, 0.03]),
    ([7.0, 0.0, -52.0], [15.0, 14.0, -16.0], [0.03, 0.035, 0.05]),
    ([-3.0, 0.0, -75.0], [3.0, 6.0, -62.0], [0.04, 0.04, 0.04]),
    ([0.5, 0.0, -7.0], [1.5, 1.2, -6.0], [0.06, 0.02, 0.02]),
];
/// Ground extends this far from the scene origin; beyond is sky.
const GROUND_RADIUS: f64 = 250.0;

fn hit_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<(f64, usize)> {
    let (mut t0, mut t1, mut axis) = (0.0f64, f64::INFINITY, 0usize);
    for a in 0..3 {
        if d[a].abs() < 1e-300 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (mut n, mut f) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        if n > f {
            std::mem::swap(&mut n, &mut f);
        }
        if n > t0 {
            t0 = n;
            axis = a;
        }
        t1 = t1.min(f);
        if t0 > t1 {
            return None;
        }
    }
    (t0 > 0.0).then_some((t0, axis))
}

impl SyntheticFrame {
    /// The street seen from `origin + (0, 2, 10)` towards `origin + (0, 1.5, −10)`, 60° vertical
    /// field of view, near 0.1, far 300 (standard) or infinite (reverse).
    pub fn street(width: u32, height: u32, origin: DVec3, projection: Projection) -> Self {
        let eye = (origin + DVec3::new(0.0, 2.0, 10.0)).as_vec3();
        let target = (origin + DVec3::new(0.0, 1.5, -10.0)).as_vec3();
        let view = Self::camera(eye, target, width, height, projection);
        Self::cast(view, width, height, origin, projection)
    }

    /// A camera at `eye` looking at `target` (60° fov, near 0.1, far 300 or infinite).
    pub fn camera(
        eye: Vec3,
        target: Vec3,
        width: u32,
        height: u32,
        projection: Projection,
    ) -> View {
        let fov = std::f32::consts::FRAC_PI_3;
        let mut view = View::look_at(eye, target, fov, [width, height], 0.1, 300.0);
        if projection == Projection::ReverseInfinite {
            let aspect = width.max(1) as f32 / height.max(1) as f32;
            view.clip_from_view =
                glam::camera::rh::proj::directx::perspective_infinite_reverse(fov, aspect, 0.1);
        }
        view
    }

    /// Ray-casts the street geometry (placed at `origin`) for `view`.
    pub fn cast(
        view: View,
        width: u32,
        height: u32,
        origin: DVec3,
        projection: Projection,
    ) -> Self {
        let inv = rel_from_clip(&view);
        let clip_from_rel = inv.inverse();
        let cam = view.camera_position;
        let base = origin - cam; // scene origin relative to the camera
        let sky_depth = match projection {
            Projection::Standard => 1.0,
            Projection::ReverseInfinite => 0.0,
        };
        let mut color = Vec::with_capacity((width * height) as usize);
        let mut depth = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let uv = [
                    f64::from((x as f32 + 0.5) / width as f32),
                    f64::from((y as f32 + 0.5) / height as f32),
                ];
                let h = inv * DVec4::new(uv[0] * 2.0 - 1.0, 1.0 - uv[1] * 2.0, 0.5, 1.0);
                let dir = (h.truncate() / h.w).normalize();
                // relative to the scene origin: the camera is at -base
                let o = -base;
                let mut best: Option<(f64, [f64; 3])> = None;
                if dir.y < 0.0 && o.y > 0.0 {
                    let t = -o.y / dir.y;
                    let p = o + dir * t;
                    if p.x.hypot(p.z) < GROUND_RADIUS {
                        let checker = ((p.x / 2.0).floor() + (p.z / 2.0).floor()).rem_euclid(2.0);
                        let k = 1.0 + 0.35 * checker;
                        best = Some((t, GROUND.map(|g| g * k)));
                    }
                }
                for (lo, hi, c) in BOXES {
                    if let Some((t, axis)) = hit_box(o, dir, DVec3::from(lo), DVec3::from(hi)) {
                        if best.is_none_or(|(b, _)| t < b) {
                            let shade = [0.8, 1.0, 0.6][axis];
                            best = Some((t, c.map(|v| v * shade)));
                        }
                    }
                }
                match best {
                    Some((t, c)) => {
                        let rel = dir * t;
                        let clip = clip_from_rel * rel.extend(1.0);
                        depth.push((clip.z / clip.w) as f32);
                        color.push([c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
                    }
                    None => {
                        depth.push(sky_depth);
                        color.push([SKY[0], SKY[1], SKY[2], 1.0]);
                    }
                }
            }
        }
        Self {
            view,
            width,
            height,
            color,
            depth,
        }
    }

    /// The frame as the f64 reference reads it.
    pub fn input(&self) -> FrameInput<'_> {
        FrameInput {
            view: &self.view,
            width: self.width,
            height: self.height,
            color: &self.color,
            depth: &self.depth,
        }
    }
}

/// `n` deterministic lights of the street placed at `origin`: gray-white street lights on both
/// sides (c = 2, q = 0.5), a red-orange lava glow near the ground as the second light, and past
/// eight lights a field of small colored lights (hash-placed).
pub fn street_lights(n: usize, origin: DVec3) -> Vec<FogLight> {
    let at = |p: [f64; 3]| (origin + DVec3::from(p)).as_vec3();
    (0..n)
        .map(|i| {
            if i == 1 {
                return FogLight::LAVA.at(at([3.0, 0.4, -26.0]));
            }
            if i < 8 {
                let k = if i == 0 { 0 } else { i - 1 };
                let side = if k % 2 == 0 { -4.5 } else { 4.5 };
                return FogLight::STREET_LIGHT.at(at([side, 4.0, -4.0 - 8.0 * k as f64]));
            }
            let h = |s: u32| {
                f64::from(crate::noise::reference::pcg_hash(i as u32 * 7 + s) >> 8) / 16_777_216.0
            };
            let p = [-20.0 + 40.0 * h(1), 0.5 + 7.5 * h(2), -100.0 + 100.0 * h(3)];
            let color = Vec3::new(
                (0.2 + 0.8 * h(4)) as f32,
                (0.2 + 0.8 * h(5)) as f32,
                (0.2 + 0.8 * h(6)) as f32,
            ) * 0.5;
            FogLight {
                position: at(p),
                color,
                attenuation: sfumato::effects::fog::Attenuation::CORONA,
            }
        })
        .collect()
}

/// Renders `node` once over `frame` into a fresh offscreen target of `format` (with depth) and
/// reads the color back. The targets declare the color `read_write` where the device allows it
/// ([`Offscreen::read_write`]), so the node works in place there.
///
/// # Errors
/// Node, readback and device validation errors.
pub fn render(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    node: &mut FogNode,
    frame: &SyntheticFrame,
    format: wgpu::TextureFormat,
) -> Result<Vec<[f32; 4]>> {
    render_path(ctx, composer, node, frame, format, true)
}

/// As [`render`], choosing the color path: `in_place` true declares the color `read_write`
/// where the device allows it (the node then reads and writes it in place), false never (the
/// node copies the color first).
///
/// # Errors
/// Node, readback and device validation errors.
pub fn render_path(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    node: &mut FogNode,
    frame: &SyntheticFrame,
    format: wgpu::TextureFormat,
    in_place: bool,
) -> Result<Vec<[f32; 4]>> {
    let target = Offscreen::new(&ctx.device, frame.width, frame.height, format, true);
    target.upload(&ctx.queue, &frame.color);
    write_depth(ctx, composer, &target, &frame.depth)?;
    render_once(
        ctx,
        &mut [node],
        RenderOnce {
            target: &target,
            view: &frame.view,
            composer,
            in_place: Some(in_place),
        },
    )
}

/// Writes `depth` into `target`'s depth texture ([`Offscreen::write_depth`]).
///
/// # Errors
/// [`sfumato::Error::Shader`] if the writer fails to compose.
pub fn write_depth(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    target: &Offscreen,
    depth: &[f32],
) -> Result<()> {
    target.write_depth(&ctx.device, &ctx.queue, composer, depth)
}
