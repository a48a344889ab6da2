//! The f64 reference of the electric flash: each beam shaded on the CPU from the formulas of
//! `sfumato::effects::flash` (module docs) with the analytic noise of
//! [`crate::noise::reference`], written from the maths, not from the WGSL: the closest
//! approach of a pixel's ray to a beam's line is solved with the unnormalised two-line
//! system, visibility with the near plane and depth test in clip space.

use glam::{DMat4, DVec3, DVec4, Vec3};
use sfumato::effects::flash::{strike, Flash, FlashBeam, FlashTier};
use sfumato::view::{wrap_time, View};

use crate::noise::reference::{noise4, pcg_hash};

/// A host frame for the flash: a camera, its depth buffer (a background and an occluding wall
/// over the right third of the frame at world z = [`Frame::WALL_Z`]) and a black color.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Camera and clock.
    pub view: View,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Host depth per pixel, row-major.
    pub depth: Vec<f32>,
}

impl Frame {
    /// World z of the occluding wall.
    pub const WALL_Z: f64 = 0.3;

    /// The camera at (0, 0.3, 4) looking at the origin (fov 1 rad), standard depth with near
    /// 0.1 and far 100, or (`reverse`) infinite reverse-Z with near 0.1; `wall` adds the
    /// occluder.
    pub fn new(width: u32, height: u32, reverse: bool, wall: bool) -> Self {
        let eye = Vec3::new(0.0, 0.3, 4.0);
        let mut view = View::look_at(eye, Vec3::ZERO, 1.0, [width, height], 0.1, 100.0);
        if reverse {
            let aspect = width.max(1) as f32 / height.max(1) as f32;
            view.clip_from_view =
                glam::camera::rh::proj::directx::perspective_infinite_reverse(1.0, aspect, 0.1);
        }
        let mut f = Self {
            view,
            width,
            height,
            depth: Vec::new(),
        };
        f.fill_depth(wall);
        f
    }

    /// Recomputes the depth for the current view: background, and with `wall` the plane
    /// z = [`Frame::WALL_Z`] over the right third.
    pub fn fill_depth(&mut self, wall: bool) {
        let grows = self.view.depth_grows_with_distance();
        let background = if grows { 1.0 } else { 0.0 };
        let m = clip_from_rel(&self.view);
        let cam = self.view.camera_position;
        self.depth.clear();
        for y in 0..self.height {
            for x in 0..self.width {
                let mut d = background;
                if wall && 3 * x >= 2 * self.width {
                    let (o, r) = ray(&self.view, x, y);
                    let t = (Self::WALL_Z - cam.z - o.z) / r.z;
                    if t > 0.0 {
                        let c = m * (o + t * r).extend(1.0);
                        d = (c.z / c.w) as f32;
                    }
                }
                self.depth.push(d);
            }
        }
    }
}

/// Clip from camera-relative world space, f64.
pub fn clip_from_rel(view: &View) -> DMat4 {
    view.clip_from_view.as_dmat4() * DMat4::from_mat3(view.view_rotation.as_dmat3())
}

/// The camera-relative ray of pixel `(x, y)`'s centre: a point on it and its unit direction
/// (away from the camera).
pub fn ray(view: &View, x: u32, y: u32) -> (DVec3, DVec3) {
    let inv = clip_from_rel(view).inverse();
    let uv = view.pixel_uv(x, y);
    let ndc = |z: f64| {
        let p = inv * DVec4::new(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, z, 1.0);
        p.truncate() / p.w
    };
    // the farther of the two depths second: depth grows with distance unless reverse-Z
    let (near, far) = if view.depth_grows_with_distance() {
        (0.25, 0.75)
    } else {
        (0.75, 0.25)
    };
    let (p0, p1) = (ndc(near), ndc(far));
    (p0, (p1 - p0).normalize())
}

fn unit(h: u32) -> f64 {
    f64::from(h >> 8) / 16777216.0
}

fn noise(u: DVec3) -> f64 {
    noise4(u)[0]
}

/// `max(0, 1 − d^g)²` with `d⁰ = 1`.
fn glow(d: f64, g: f64) -> f64 {
    let p = if g == 0.0 { 1.0 } else { d.powf(g) };
    let s = (1.0 - p).max(0.0);
    s * s
}

/// The frame's per-tier constants.
struct Consts {
    phase: f64,
    strike: u32,
}

fn classic(p: &Flash, seed: u32, x: f64, y: f64, c: &Consts) -> f64 {
    let h = pcg_hash(seed);
    let o = DVec3::new(
        unit(h),
        unit(pcg_hash(h.wrapping_add(1))),
        unit(pcg_hash(h.wrapping_add(2))),
    );
    let bow = 1.0 - x * x;
    let u = DVec3::new(
        o.x + 0.5 * f64::from(p.noise_scale) * (x + 1.0),
        o.y + f64::from(p.flow) * y.abs() - c.phase,
        o.z + c.phase,
    );
    let b = (2.0 * noise(u) - 1.0) * bow;
    glow((y - b).abs(), f64::from(p.falloff)) + f64::from(p.ambient) * bow * (1.0 - y.abs())
}

fn bolt(p: &Flash, seed: u32, x: f64, y: f64, pix: f64, c: &Consts) -> f64 {
    let r = f64::from(p.core_width).max(0.75 * pix);
    let bow = 1.0 - x * x;
    let ns = f64::from(p.noise_scale);
    let g = f64::from(p.falloff);
    let mut acc = f64::from(p.ambient) * bow * (1.0 - y.abs()).powi(2);
    let hs = pcg_hash(c.strike.wrapping_add(pcg_hash(seed)));
    for j in 0..p.bolts {
        let hj = pcg_hash(j.wrapping_add(hs));
        let ox = unit(hj);
        let oy = unit(pcg_hash(hj.wrapping_add(1)));
        let oz = unit(pcg_hash(hj.wrapping_add(2))) + c.phase;
        let path =
            |x: f64| (2.0 * noise(DVec3::new(ox + ns * (x + 1.0), oy, oz)) - 1.0) * (1.0 - x * x);
        let f = 1.0 - f64::from(p.flicker) * unit(pcg_hash(hj.wrapping_add(3)));
        let d = (y - path(x)).abs();
        let core = (1.0 - d / r).max(0.0);
        let mut v = 4.0 * core * core + glow(d, g);
        for m in 0..p.branches {
            let hm = pcg_hash(hj.wrapping_add(16 + m));
            let x0 = -0.7 + 1.4 * unit(hm);
            let dir = if unit(pcg_hash(hm.wrapping_add(1))) < 0.5 {
                -1.0
            } else {
                1.0
            };
            let len = 0.15 + 0.35 * unit(pcg_hash(hm.wrapping_add(2)));
            let slope = 1.5 * (2.0 * unit(pcg_hash(hm.wrapping_add(3))) - 1.0);
            let t = (x - x0) * dir;
            if (0.0..=len).contains(&t) {
                let u = DVec3::new(
                    ox + 0.5 + 2.0 * ns * t,
                    oy + unit(pcg_hash(hm.wrapping_add(4))),
                    oz,
                );
                let yb = path(x0) + slope * t + 0.5 * t * (2.0 * noise(u) - 1.0);
                let cb = (1.0 - (y - yb).abs() / r).max(0.0);
                v += 2.0 * (1.0 - t / len) * cb * cb;
            }
        }
        acc += f * v;
    }
    acc
}

/// A pixel's (x, y, pixel size in y units) on `beam`, or `None` off its ribbon, behind the
/// near plane or hidden by `host_depth`.
pub fn beam_space(
    view: &View,
    beam: &FlashBeam,
    px: u32,
    py: u32,
    host_depth: f64,
) -> Option<(f64, f64, f64)> {
    beam_space_within(view, beam, px, py, host_depth, 1.0)
}

/// [`beam_space`] with the ribbon's ends at `|x| ≤ x_limit` (1 is the effect's; the stiff case
/// at x = ±1 accepts either side of the cut).
pub fn beam_space_within(
    view: &View,
    beam: &FlashBeam,
    px: u32,
    py: u32,
    host_depth: f64,
    x_limit: f64,
) -> Option<(f64, f64, f64)> {
    on_beam(view, beam, ray(view, px, py), host_depth, x_limit)
}

/// The beam space of the ray `(o, v)` (camera-relative point, unit direction away from the
/// camera).
fn on_beam(
    view: &View,
    beam: &FlashBeam,
    (o, v): (DVec3, DVec3),
    host_depth: f64,
    x_limit: f64,
) -> Option<(f64, f64, f64)> {
    let cam = view.camera_position;
    let a = beam.a.as_dvec3() - cam;
    let u = beam.b.as_dvec3() - beam.a.as_dvec3();
    let w0 = a - o;
    let (aa, b, cc) = (u.dot(u), u.dot(v), v.dot(v));
    let (d, e) = (u.dot(w0), v.dot(w0));
    let den = aa * cc - b * b;
    if den.is_nan() || den <= 1e-12 * aa * cc {
        return None;
    }
    let sc = (b * e - cc * d) / den;
    let tc = (aa * e - b * d) / den;
    let ps = a + sc * u;
    let qt = o + tc * v;
    let n = u.cross(v).normalize();
    let x = 2.0 * sc - 1.0;
    let y = (qt - ps).dot(n) / f64::from(beam.width);
    if x.abs() > x_limit || y.abs() > 1.0 {
        return None;
    }
    let c = clip_from_rel(view) * qt.extend(1.0);
    let grows = view.depth_grows_with_distance();
    let in_front = if grows { c.z >= 0.0 } else { c.z <= c.w };
    if !in_front || c.w.is_nan() || c.w <= 0.0 {
        return None;
    }
    let depth = c.z / c.w;
    let visible = if grows {
        depth <= host_depth
    } else {
        depth >= host_depth
    };
    if !visible {
        return None;
    }
    let p11 = f64::from(view.clip_from_view.y_axis.y).abs();
    let pix = c.w * 2.0 / (p11 * f64::from(view.viewport[1].max(1))) / f64::from(beam.width);
    Some((x, y, pix))
}

/// The light the flash adds to pixel `(px, py)` (rgb), before the final clamp.
pub fn pixel(p: &Flash, beams: &[FlashBeam], frame: &Frame, px: u32, py: u32) -> [f64; 3] {
    pixel_within(p, beams, frame, px, py, 1.0)
}

/// [`pixel`] with the ribbon's ends at `|x| ≤ x_limit`.
pub fn pixel_within(
    p: &Flash,
    beams: &[FlashBeam],
    frame: &Frame,
    px: u32,
    py: u32,
    x_limit: f64,
) -> [f64; 3] {
    let view = &frame.view;
    let c = Consts {
        phase: wrap_time(view.time * f64::from(p.noise_speed), 1.0),
        strike: strike(view.time, p.strike_rate),
    };
    let host = f64::from(frame.depth[(py * frame.width + px) as usize]);
    let mut out = [0.0; 3];
    let r = ray(view, px, py);
    for beam in beams {
        if beam.a == beam.b {
            continue;
        }
        let Some((x, y, pix)) = on_beam(view, beam, r, host, x_limit) else {
            continue;
        };
        let seed = p.seed.wrapping_add(beam.seed);
        let v = match p.tier {
            FlashTier::Classic => classic(p, seed, x, y, &c),
            FlashTier::Bolt => bolt(p, seed, x, y, pix, &c),
        };
        let rgb = beam.tint * p.color * p.intensity;
        for k in 0..3 {
            out[k] += f64::from(rgb[k]) * v;
        }
    }
    out
}

/// The whole image over a black host color (alpha 1), clamped to `[0, 65504]` as the node
/// writes it.
pub fn image(p: &Flash, beams: &[FlashBeam], frame: &Frame) -> Vec<[f64; 4]> {
    image_within(p, beams, frame, 1.0)
}

/// [`image`] with the ribbon's ends at `|x| ≤ x_limit`.
pub fn image_within(p: &Flash, beams: &[FlashBeam], frame: &Frame, x_limit: f64) -> Vec<[f64; 4]> {
    let mut img = Vec::with_capacity((frame.width * frame.height) as usize);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let l = pixel_within(p, beams, frame, x, y, x_limit);
            img.push([l[0].min(65504.0), l[1].min(65504.0), l[2].min(65504.0), 1.0]);
        }
    }
    img
}

/// The test scene's beams: a horizontal arc across the frame (partly behind the wall), a
/// slanted one in front of the wall and a short one receding in depth.
pub fn beams() -> Vec<FlashBeam> {
    vec![
        FlashBeam {
            width: 0.35,
            ..FlashBeam::new(Vec3::new(-1.6, 0.0, 0.0), Vec3::new(1.6, 0.1, 0.0))
        },
        FlashBeam {
            width: 0.25,
            tint: Vec3::new(1.0, 0.6, 0.4),
            seed: 7,
            ..FlashBeam::new(Vec3::new(-1.0, 0.9, 0.8), Vec3::new(0.6, -0.5, 1.0))
        },
        FlashBeam {
            width: 0.2,
            seed: 3,
            ..FlashBeam::new(Vec3::new(-0.8, -0.7, 1.2), Vec3::new(-0.3, -0.6, -2.0))
        },
    ]
}
