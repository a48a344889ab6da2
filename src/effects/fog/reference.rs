//! The CPU f64 reference of the fog effect, written independently of the WGSL (plain formulas,
//! no shared code with the shader): the seed's Classic formula, the closed-form integral
//! (Integrated) and a many-step march over the analytic noise (Marched). Tests and the bench
//! judge the GPU against it.

use glam::{DMat4, DVec3, DVec4};

use super::settings::{Fog, FogLight, FogTier};
use crate::noise::reference as noise;
use crate::view::{wrap_time, View};

/// Largest finite f16: every output channel is clamped to `[0, F16_MAX]`.
pub const F16_MAX: f64 = 65504.0;

/// A light in camera-relative f64 coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightF64 {
    /// Position minus the camera position.
    pub position: DVec3,
    /// Linear color `l_col`.
    pub color: DVec3,
    /// Constant attenuation `c`.
    pub c: f64,
    /// Quadratic attenuation `q`.
    pub q: f64,
}

/// The lights relative to `view`'s camera, in f64.
pub fn lights_relative(view: &View, lights: &[FogLight]) -> Vec<LightF64> {
    lights
        .iter()
        .map(|l| LightF64 {
            position: l.position.as_dvec3() - view.camera_position,
            color: l.color.as_dvec3(),
            c: f64::from(l.attenuation.c),
            q: f64::from(l.attenuation.q),
        })
        .collect()
}

/// Clip space → camera-relative world space, in f64: the inverse of
/// `clip_from_view · view_from_world` with the translation of `view_from_world` removed.
pub fn rel_from_clip(view: &View) -> DMat4 {
    let mut v = view.view_from_world.as_dmat4();
    v.w_axis = DVec4::new(0.0, 0.0, 0.0, 1.0);
    (view.clip_from_view.as_dmat4() * v).inverse()
}

/// The camera-relative end point of the segment of the pixel at `uv` (in \[0,1\], y down) with
/// depth-buffer value `depth`: the reconstructed position, or — when that is non-finite, behind
/// the camera or farther than `max_distance` — the point at `max_distance` along the pixel's
/// view direction (the direction through the reconstruction at depth 0.5).
pub fn segment_end(rel_from_clip: &DMat4, uv: [f64; 2], depth: f64, max_distance: f64) -> DVec3 {
    let ndc = |z: f64| DVec4::new(uv[0] * 2.0 - 1.0, 1.0 - uv[1] * 2.0, z, 1.0);
    let h = *rel_from_clip * ndc(depth);
    let p = h.truncate() / h.w;
    let hd = *rel_from_clip * ndc(0.5);
    let dir = (hd.truncate() / hd.w).normalize();
    let len = p.length();
    if !len.is_finite() || len > max_distance || p.dot(dir) < 0.0 {
        dir * max_distance
    } else {
        p
    }
}

/// The input color as the node reads it: NaN → 0, each channel clamped to `[0, F16_MAX]`.
pub fn sanitize(c: [f32; 4]) -> [f64; 4] {
    c.map(|x| {
        if x.is_nan() {
            0.0
        } else {
            f64::from(x).clamp(0.0, F16_MAX)
        }
    })
}

/// The seed's attenuation `a = 1/(c + q·d²)` with `d` the distance from the light to the
/// closest point `p0 + t·(p1 − p0)`, `t` clamped to \[0, 1\] (`t = 0` for a zero-length segment).
pub fn classic_a(end: DVec3, l: &LightF64) -> f64 {
    let len2 = end.dot(end);
    let t = if len2 > 0.0 {
        (l.position.dot(end) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d2 = (l.position - end * t).length_squared();
    1.0 / (l.c + l.q * d2)
}

/// `∫₀^L dx / (c + q·r(x)²)` along the segment camera → `end`, closed form:
/// with `x0` the (unclamped) projection of the light on the ray and `h` its distance from the
/// line, `A = c + q·h²`, `k = √(q/A)`: `(atan(k(L − x0)) − atan(−k·x0)) / √(qA)`; `L/c` for `q = 0`.
pub fn attenuation_integral(end: DVec3, l: &LightF64) -> f64 {
    let len = end.length();
    if len == 0.0 {
        return 0.0;
    }
    if l.q == 0.0 {
        return len / l.c;
    }
    let dir = end / len;
    let x0 = l.position.dot(dir);
    let h2 = (l.position - dir * x0).length_squared();
    let a = l.c + l.q * h2;
    let k = (l.q / a).sqrt();
    ((k * (len - x0)).atan() - (-k * x0).atan()) / (l.q * a).sqrt()
}

/// The same integral by the midpoint rule with `n` steps (for the convergence test).
pub fn attenuation_riemann(end: DVec3, l: &LightF64, n: u32) -> f64 {
    let len = end.length();
    let dx = len / f64::from(n);
    (0..n)
        .map(|j| {
            let p = end * ((f64::from(j) + 0.5) / f64::from(n));
            dx / (l.c + l.q * (l.position - p).length_squared())
        })
        .sum()
}

/// `(1 − e^{−τ})/τ`, 1 at τ = 0.
pub fn phi(tau: f64) -> f64 {
    if tau < 1e-8 {
        1.0 - 0.5 * tau
    } else {
        -(-tau).exp_m1() / tau
    }
}

fn finish(f: [f64; 4], transmittance: f64, inscatter: DVec3) -> [f64; 4] {
    let c = |x: f64| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(0.0, F16_MAX)
        }
    };
    [
        c(f[0] * transmittance + inscatter.x),
        c(f[1] * transmittance + inscatter.y),
        c(f[2] * transmittance + inscatter.z),
        f[3],
    ]
}

/// Classic: `out = f·max(0, 1 − Σa_i) + m·Σ l_i·a_i` (see the module docs).
pub fn classic(f: [f64; 4], end: DVec3, lights: &[LightF64], fog: &Fog) -> [f64; 4] {
    let (mut sum_a, mut sum_la) = (0.0, DVec3::ZERO);
    for l in lights {
        let a = classic_a(end, l);
        sum_a += a;
        sum_la += l.color * a;
    }
    let m = fog.mist_color.as_dvec3();
    finish(f, (1.0 - sum_a).max(0.0), m * sum_la)
}

/// Integrated: `τ_i = σ·∫ 1/(c_i + q_i r²) dx`, `τ = Στ_i`, `E = Σ l_i τ_i`;
/// `out = f·e^{−τ} + m·E·(1 − e^{−τ})/τ`.
pub fn integrated(f: [f64; 4], end: DVec3, lights: &[LightF64], fog: &Fog) -> [f64; 4] {
    let sigma = f64::from(fog.density);
    let (mut tau, mut e) = (0.0, DVec3::ZERO);
    for l in lights {
        let t = sigma * attenuation_integral(end, l);
        tau += t;
        e += l.color * t;
    }
    let m = fog.mist_color.as_dvec3();
    finish(f, (-tau).exp(), m * e * phi(tau))
}

/// Tile coordinates of the camera in the noise: `camera·noise_scale + offset + time·scroll`,
/// each wrapped to \[0, 1) in f64.
pub fn noise_origin(view: &View, fog: &Fog) -> DVec3 {
    let s = f64::from(fog.noise_scale);
    let o = fog.noise_offset.as_dvec3();
    let v = fog.noise_scroll.as_dvec3();
    let c = view.camera_position;
    let w = |cam: f64, off: f64, vel: f64| {
        wrap_time(cam * s, 1.0) + wrap_time(off, 1.0) + wrap_time(view.time * vel, 1.0)
    };
    let u = DVec3::new(w(c.x, o.x, v.x), w(c.y, o.y, v.y), w(c.z, o.z, v.z));
    DVec3::new(
        wrap_time(u.x, 1.0),
        wrap_time(u.y, 1.0),
        wrap_time(u.z, 1.0),
    )
}

/// Density modulation `D = 2·saturate(0.5 + contrast·(n − 0.5))`, `n` = channel r of the
/// analytic noise at tile coordinates `u`.
pub fn density_modulation(u: DVec3, contrast: f64) -> f64 {
    let n = noise::noise4(u)[0];
    2.0 * (0.5 + contrast * (n - 0.5)).clamp(0.0, 1.0)
}

/// The march's start offset ξ: 0.5 without jitter, else the PCG hash of (x, y, frame) as the
/// shader computes it: `pcg(x + pcg(y + pcg(frame))) >> 8` / 2²⁴.
pub fn jitter_offset(x: u32, y: u32, frame: u64, jitter: bool) -> f64 {
    if !jitter {
        return 0.5;
    }
    let f = (frame % (1 << 24)) as u32;
    let h = noise::pcg_hash(x.wrapping_add(noise::pcg_hash(y.wrapping_add(noise::pcg_hash(f)))));
    f64::from(h >> 8) / 16_777_216.0
}

/// Marched: `steps` samples at `(j + ξ)/steps` of the segment; per step of length Δ with
/// `ρ = Σρ_i`, `ρ_i = 1/(c_i + q_i r_i²)`, `k = σ·D·ρ`: in-scattering
/// `T·σ·D·Δ·φ(kΔ)·m·Σ l_i ρ_i` (the exact solution of a step with constant coefficients),
/// `T *= e^{−kΔ}`; `out = f·T + in-scattering`.
#[allow(clippy::too_many_arguments)]
pub fn marched(
    f: [f64; 4],
    end: DVec3,
    lights: &[LightF64],
    fog: &Fog,
    origin: DVec3,
    steps: u32,
    xi: f64,
) -> [f64; 4] {
    let sigma = f64::from(fog.density);
    let scale = f64::from(fog.noise_scale);
    let contrast = f64::from(fog.contrast);
    let n = f64::from(steps.max(1));
    let delta = end.length() / n;
    let (mut tr, mut s) = (1.0f64, DVec3::ZERO);
    if delta > 0.0 {
        for j in 0..steps.max(1) {
            let p = end * ((f64::from(j) + xi) / n);
            let d = density_modulation(origin + p * scale, contrast);
            let (mut rho, mut lrho) = (0.0, DVec3::ZERO);
            for l in lights {
                let w = 1.0 / (l.c + l.q * (l.position - p).length_squared());
                rho += w;
                lrho += l.color * w;
            }
            let opt = sigma * d * rho * delta;
            s += lrho * (tr * sigma * d * delta * phi(opt));
            tr *= (-opt).exp();
        }
    }
    finish(f, tr, fog.mist_color.as_dvec3() * s)
}

/// A host frame for the reference: camera, per-pixel color and depth, row-major.
#[derive(Clone, Copy, Debug)]
pub struct FrameInput<'a> {
    /// The camera.
    pub view: &'a View,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Input HDR color (as uploaded; the reference reads it as the node does).
    pub color: &'a [[f32; 4]],
    /// Depth-buffer values.
    pub depth: &'a [f32],
}

/// The whole reference image for `fog` (its tier; Marched with `march_steps` f64 steps, ξ from
/// `fog.jitter`), on all cores.
pub fn image(
    frame: &FrameInput<'_>,
    fog: &Fog,
    lights: &[FogLight],
    march_steps: u32,
) -> Vec<[f64; 4]> {
    let inv = rel_from_clip(frame.view);
    let ls = lights_relative(frame.view, lights);
    let origin = noise_origin(frame.view, fog);
    let (w, h) = (frame.width, frame.height);
    crate::harness::bench::par_image(w, h, |x, y| {
        let i = (y * w + x) as usize;
        // the shader computes uv in f32
        let uv = [
            f64::from((x as f32 + 0.5) / w as f32),
            f64::from((y as f32 + 0.5) / h as f32),
        ];
        let end = segment_end(
            &inv,
            uv,
            f64::from(frame.depth[i]),
            f64::from(fog.max_distance),
        );
        let f = sanitize(frame.color[i]);
        match fog.tier {
            FogTier::Classic => classic(f, end, &ls, fog),
            FogTier::Integrated => integrated(f, end, &ls, fog),
            FogTier::Marched => {
                let xi = jitter_offset(x, y, frame.view.frame, fog.jitter);
                marched(f, end, &ls, fog, origin, march_steps, xi)
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(p: DVec3, c: f64, q: f64) -> LightF64 {
        LightF64 {
            position: p,
            color: DVec3::ONE,
            c,
            q,
        }
    }

    #[test]
    fn closed_form_matches_riemann_sum() {
        let ends = [
            DVec3::new(0.0, 0.0, -10.0),
            DVec3::new(3.0, -1.0, -40.0),
            DVec3::new(0.5, 0.2, 0.1),
        ];
        let lights = [
            light(DVec3::new(0.3, 0.1, -5.0), 1.0, 0.5),
            light(DVec3::new(0.0, 0.0, -5.0), 2.0, 8.0),
            light(DVec3::new(-4.0, 2.0, 3.0), 0.5, 0.05),
            light(DVec3::new(1.0, 1.0, -20.0), 2.0, 0.0),
            light(DVec3::new(0.0, 0.0, -60.0), 1e-3, 1e3),
        ];
        for e in ends {
            for l in &lights {
                let cf = attenuation_integral(e, l);
                let rs = attenuation_riemann(e, l, 4096);
                assert!(
                    (cf - rs).abs() <= 1e-5 * cf.abs().max(1e-3),
                    "end {e} light {l:?}: closed {cf} vs riemann {rs}"
                );
            }
        }
    }

    #[test]
    fn integral_limits() {
        let e = DVec3::new(0.0, 0.0, -8.0);
        // q = 0: L / c
        assert_eq!(attenuation_integral(e, &light(DVec3::X, 2.0, 0.0)), 4.0);
        // zero-length segment
        assert_eq!(
            attenuation_integral(DVec3::ZERO, &light(DVec3::X, 1.0, 1.0)),
            0.0
        );
        // the integral never exceeds L times the seed's a (the integrand's maximum)
        let l = light(DVec3::new(0.5, 0.0, -3.0), 1.0, 2.0);
        assert!(attenuation_integral(e, &l) <= 8.0 * classic_a(e, &l));
        // a line through the light, long on both sides: pi / sqrt(q c)
        let long = DVec3::new(0.0, 0.0, -2e6);
        let through = light(DVec3::new(0.0, 0.0, -1e6), 2.0, 0.5);
        let v = attenuation_integral(long, &through);
        assert!((v - std::f64::consts::PI).abs() < 1e-5, "{v}");
    }

    #[test]
    fn classic_clamps_t() {
        let e = DVec3::new(0.0, 0.0, -10.0);
        // behind the camera: distance to the camera
        let behind = light(DVec3::new(0.0, 0.0, 4.0), 1.0, 1.0);
        assert!((classic_a(e, &behind) - 1.0 / 17.0).abs() < 1e-15);
        // behind the fragment (occluded): distance to the fragment
        let occluded = light(DVec3::new(0.0, 0.0, -13.0), 1.0, 1.0);
        assert!((classic_a(e, &occluded) - 1.0 / 10.0).abs() < 1e-15);
        // zero-length segment: distance to the camera
        assert!((classic_a(DVec3::ZERO, &behind) - 1.0 / 17.0).abs() < 1e-15);
    }

    #[test]
    fn homogeneous_march_converges_to_the_closed_form() {
        let fog = Fog {
            contrast: 0.0,
            ..Fog::MARCHED
        };
        let e = DVec3::new(1.0, 0.5, -30.0);
        let ls = [LightF64 {
            position: DVec3::new(0.2, 0.0, -12.0),
            color: DVec3::new(1.0, 0.5, 0.25),
            c: 1.0,
            q: 0.5,
        }];
        let f = [0.3, 0.2, 0.1, 1.0];
        let r = integrated(f, e, &ls, &fog);
        let m = marched(f, e, &ls, &fog, DVec3::ZERO, 4096, 0.5);
        for c in 0..3 {
            assert!((r[c] - m[c]).abs() < 1e-6, "{r:?} vs {m:?}");
        }
    }
}
