//! The water's independent f64 references, written from the maths (module docs of
//! `sfumato::effects::water`), not from the WGSL:
//! - [`classic_image`]: the seed's surface shaded per pixel in f64 with the analytic noise
//!   ([`crate::noise::reference`]);
//! - [`ocean_fields_at`]: the Ocean tier's height, displacement and derivative fields at a grid
//!   point as a direct f64 sum over every wave of the spectrum (a DFT), with the phase `ωt`
//!   evaluated in f64 from the unwrapped time.

use glam::DVec3;

use super::frame::{pixel_dir, WaterFrame};
use crate::noise::reference::noise4;
use sfumato::effects::water::spectrum::{signed_index, CascadeWaves, GRAVITY};
use sfumato::effects::water::{Water, WaterPlane};

/// The environment the reference reflects: direction → colour.
pub type Env<'a> = &'a dyn Fn(DVec3) -> [f64; 3];

/// The distance along pixel `(x, y)`'s ray to the host surface, `max_distance` for the sky
/// (far plane, reverse-Z 0, non-finite) and points behind the camera.
pub fn scene_distance(frame: &WaterFrame, x: u32, y: u32, max_distance: f64) -> f64 {
    let i = (y * frame.width + x) as usize;
    let d = f64::from(frame.depth[i]);
    let far = if frame.view.depth_grows_with_distance() {
        d >= 1.0
    } else {
        d <= 0.0
    };
    let p = frame.view.world_point(x, y, d) - frame.view.camera_position;
    let t = p.dot(pixel_dir(&frame.view, x, y));
    if far || !t.is_finite() || t < 0.0 || t > max_distance {
        max_distance
    } else {
        t
    }
}

/// The nearest flat-plane hit of pixel `(x, y)` nearer than the host surface: the world point.
pub fn flat_hit(
    frame: &WaterFrame,
    planes: &[WaterPlane],
    x: u32,
    y: u32,
    max: f64,
) -> Option<DVec3> {
    let cam = frame.view.camera_position;
    let d = pixel_dir(&frame.view, x, y);
    let scene = scene_distance(frame, x, y, max);
    let mut best: Option<f64> = None;
    for p in planes {
        let c = p.center.as_dvec3();
        let t = (c.y - cam.y) / d.y;
        if !(t > 0.0 && t < scene) {
            continue;
        }
        let q = cam + d * t;
        let half = p.size.as_dvec2() * 0.5;
        if (q.x - c.x).abs() <= half.x && (q.z - c.z).abs() <= half.y && best.is_none_or(|b| t < b)
        {
            best = Some(t);
        }
    }
    best.map(|t| cam + d * t)
}

/// The seed's normal at world point `p` at time `t`.
pub fn classic_normal(w: &Water, p: DVec3, t: f64) -> DVec3 {
    let s = f64::from(w.noise_scale);
    let dir = w.wind_direction.as_dvec2().normalize();
    let v = f64::from(w.wave_speed);
    let u = DVec3::new(
        p.x * s - dir.x * v * t,
        p.z * s - dir.y * v * t,
        f64::from(w.morph_speed) * t,
    );
    let k = f64::from(w.normal_scale);
    let x = k * (noise4(u)[0] - 0.5);
    let z = k * (noise4(u + DVec3::splat(0.5))[0] - 0.5);
    let y = (1.0 - x * x - z * z).max(0.0).sqrt();
    DVec3::new(x, y, z).normalize()
}

/// `saturate(b + (1 − V·N)^f)` with `1 − V·N` clamped to \[0, 2\] and `x^0 = 1`.
pub fn reflection_factor(b: f64, f: f64, vn: f64) -> f64 {
    let x = (1.0 - vn).clamp(0.0, 2.0);
    let p = if f == 0.0 { 1.0 } else { x.powf(f) };
    (b + p).clamp(0.0, 1.0)
}

/// The Classic tier over `frame` in f64: water pixels `lerp(w, env(R), factor)` with alpha 1,
/// other pixels the host colour.
pub fn classic_image(
    w: &Water,
    planes: &[WaterPlane],
    frame: &WaterFrame,
    env: Env<'_>,
) -> Vec<[f64; 4]> {
    let cam = frame.view.camera_position;
    let t = frame.view.time;
    let mut out = Vec::with_capacity((frame.width * frame.height) as usize);
    for y in 0..frame.height {
        for x in 0..frame.width {
            let host = frame.color[(y * frame.width + x) as usize].map(f64::from);
            let Some(p) = flat_hit(frame, planes, x, y, f64::from(w.max_distance)) else {
                out.push(host);
                continue;
            };
            let n = classic_normal(w, p, t);
            let d = (p - cam).normalize();
            let r = d - n * (2.0 * d.dot(n));
            let s = reflection_factor(f64::from(w.b), f64::from(w.f), (-d).dot(n));
            let e = env(r);
            let wc = w.water_color.as_dvec3();
            let c = wc + (DVec3::from(e) - wc) * s;
            out.push([c.x, c.y, c.z, 1.0]);
        }
    }
    out
}

/// The eight real fields at grid point `(jx, jz)` of a cascade at time `t` (s):
/// `[h, D_x, D_z, ∂D_x/∂z, ∂h/∂x, ∂h/∂z, ∂D_x/∂x, ∂D_z/∂z]`, summed directly over every wave
/// `k = 2π m / L` with `h̃ = h₀(k) e^{iωt} + conj(h₀(−k)) e^{−iωt}`,
/// `ω = ⌊√(g|k|)/ω₀⌋ ω₀`, `ω₀ = 2π/T`, the phase `ωt` taken in f64 without wrapping.
pub fn ocean_fields_at(c: &CascadeWaves, loop_period: f64, t: f64, jx: u32, jz: u32) -> [f64; 8] {
    let n = c.size;
    let dk = std::f64::consts::TAU / c.patch;
    let w0 = std::f64::consts::TAU / loop_period;
    let (x, z) = (
        f64::from(jx) * c.patch / f64::from(n),
        f64::from(jz) * c.patch / f64::from(n),
    );
    let mut f = [0.0; 8];
    for v in 0..n {
        for u in 0..n {
            let a = c.h0[(v * n + u) as usize];
            let b = c.h0[(((n - v) % n) * n + (n - u) % n) as usize];
            if a == [0.0, 0.0] && b == [0.0, 0.0] {
                continue;
            }
            let (kx, kz) = (
                signed_index(u, n) as f64 * dk,
                signed_index(v, n) as f64 * dk,
            );
            let k = kx.hypot(kz);
            let omega = ((GRAVITY * k).sqrt() / w0).floor() * w0;
            let (s, co) = (omega * t).sin_cos();
            // h~ = a e^{i w t} + conj(b) e^{-i w t}
            let hr = a[0] * co - a[1] * s + b[0] * co - b[1] * s;
            let hi = a[0] * s + a[1] * co - b[0] * s - b[1] * co;
            let (ps, pc) = (kx * x + kz * z).sin_cos();
            // Re(g e^{i k x}) for a complex g
            let re = |gr: f64, gi: f64| gr * pc - gi * ps;
            let ik = if k > 0.0 { 1.0 / k } else { 0.0 };
            f[0] += re(hr, hi);
            // D = -i k/|k| h~: (-i)(hr + i hi) = hi - i hr
            f[1] += re(kx * ik * hi, -kx * ik * hr);
            f[2] += re(kz * ik * hi, -kz * ik * hr);
            f[3] += re(kx * kz * ik * hr, kx * kz * ik * hi);
            // i k h~ = -k hi + i k hr
            f[4] += re(-kx * hi, kx * hr);
            f[5] += re(-kz * hi, kz * hr);
            f[6] += re(kx * kx * ik * hr, kx * kx * ik * hi);
            f[7] += re(kz * kz * ik * hr, kz * kz * ik * hi);
        }
    }
    f
}
