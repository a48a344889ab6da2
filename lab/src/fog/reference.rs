//! The CPU f64 reference of the fog effect, written independently of the WGSL (plain formulas,
//! no shared code with the shader): the seed's Classic formula, the closed-form integral
//! (Integrated) and a many-step march over the analytic noise (Marched). Tests and the bench
//! judge the GPU against it.

use glam::{DMat4, DVec3, DVec4};

use crate::noise::reference as noise;
use sfumato::effects::fog::{Fog, FogLight, FogTier, MarchResolution, UPSAMPLE_DEPTH_TOLERANCE};
use sfumato::view::{wrap_time, View};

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
/// `clip_from_view · view_from_world` without the camera translation
/// ([`sfumato::View::view_from_world_relative`]).
pub fn rel_from_clip(view: &View) -> DMat4 {
    (view.clip_from_view.as_dmat4() * view.view_from_world_relative()).inverse()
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
    let (tr, s) = march_terms(end, lights, fog, origin, steps, xi);
    finish(f, tr, s)
}

/// The march of [`marched`] alone: transmittance `T` and in-scattering `S` (mist color
/// included) of the segment camera → `end`.
pub fn march_terms(
    end: DVec3,
    lights: &[LightF64],
    fog: &Fog,
    origin: DVec3,
    steps: u32,
    xi: f64,
) -> (f64, DVec3) {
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
    (tr, fog.mist_color.as_dvec3() * s)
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
/// `fog.jitter`, at `fog.march_resolution`: [`MarchResolution::Half`] is [`image_half`]), on
/// all cores.
pub fn image(
    frame: &FrameInput<'_>,
    fog: &Fog,
    lights: &[FogLight],
    march_steps: u32,
) -> Vec<[f64; 4]> {
    if fog.tier == FogTier::Marched && fog.march_resolution == MarchResolution::Half {
        return image_half(frame, fog, lights, march_steps);
    }
    let inv = rel_from_clip(frame.view);
    let ls = lights_relative(frame.view, lights);
    let origin = noise_origin(frame.view, fog);
    let (w, h) = (frame.width, frame.height);
    crate::harness::bench::par_image(w, h, |x, y| {
        let i = (y * w + x) as usize;
        let end = pixel_end(frame, &inv, x, y, fog);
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

/// The segment end of pixel (x, y) of `frame` (uv computed in f32, as the shader does).
pub fn pixel_end(frame: &FrameInput<'_>, inv: &DMat4, x: u32, y: u32, fog: &Fog) -> DVec3 {
    let (w, h) = (frame.width, frame.height);
    let uv = [
        f64::from((x as f32 + 0.5) / w as f32),
        f64::from((y as f32 + 0.5) / h as f32),
    ];
    let i = (y * w + x) as usize;
    segment_end(
        inv,
        uv,
        f64::from(frame.depth[i]),
        f64::from(fog.max_distance),
    )
}

/// Size of the half-resolution march of a `width × height` target: ⌈w/2⌉ × ⌈h/2⌉.
pub fn half_size(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(2), height.div_ceil(2))
}

/// The pixel whose depth (and jitter) the ray of block (bx, by) takes: of the block's pixels
/// inside the image, in the order (0,0), (1,0), (0,1), (1,1), the farthest (even `bx + by`) or
/// the nearest (odd) by the depth-buffer value (`grows`: values grow with distance); ties keep
/// the first.
pub fn block_pixel(frame: &FrameInput<'_>, grows: bool, bx: u32, by: u32) -> (u32, u32) {
    let far = (bx + by).is_multiple_of(2);
    let depth = |x: u32, y: u32| frame.depth[(y * frame.width + x) as usize];
    let mut best = (2 * bx, 2 * by);
    let mut bd = depth(best.0, best.1);
    for k in 1..4u32 {
        let c = (2 * bx + (k & 1), 2 * by + (k >> 1));
        if c.0 < frame.width && c.1 < frame.height {
            let d = depth(c.0, c.1);
            let farther = if grows { d > bd } else { d < bd };
            let nearer = if grows { d < bd } else { d > bd };
            if (far && farther) || (!far && nearer) {
                best = c;
                bd = d;
            }
        }
    }
    best
}

/// One half-resolution sample: in-scattering `S` (mist color included, clamped to
/// `[0, F16_MAX]`), transmittance `T` (in \[0, 1\]) and the segment length of its ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSample {
    /// In-scattering `S`.
    pub inscatter: DVec3,
    /// Transmittance `T`.
    pub transmittance: f64,
    /// Segment length `L` of the block's ray.
    pub length: f64,
}

/// The half-resolution march of [`MarchResolution::Half`]: one sample per 2×2 block, row-major
/// over [`half_size`]: the ray through the block's centre (full-resolution coordinates
/// `2b + 1`, uv in f32 as the shader computes it) to the depth of [`block_pixel`], with that
/// pixel's jitter.
pub fn half_samples(
    frame: &FrameInput<'_>,
    fog: &Fog,
    lights: &[FogLight],
    march_steps: u32,
) -> Vec<HalfSample> {
    let inv = rel_from_clip(frame.view);
    let ls = lights_relative(frame.view, lights);
    let origin = noise_origin(frame.view, fog);
    let grows = frame.view.depth_grows_with_distance();
    let (hw, hh) = half_size(frame.width, frame.height);
    let block_end = |bx: u32, by: u32| {
        let (x, y) = block_pixel(frame, grows, bx, by);
        let uv = [
            f64::from((2 * bx + 1) as f32 / frame.width as f32),
            f64::from((2 * by + 1) as f32 / frame.height as f32),
        ];
        let depth = f64::from(frame.depth[(y * frame.width + x) as usize]);
        (
            (x, y),
            segment_end(&inv, uv, depth, f64::from(fog.max_distance)),
        )
    };
    let terms = crate::harness::bench::par_image(hw, hh, |bx, by| {
        let ((x, y), end) = block_end(bx, by);
        let xi = jitter_offset(x, y, frame.view.frame, fog.jitter);
        let (tr, s) = march_terms(end, &ls, fog, origin, march_steps, xi);
        let c = |v: f64| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(0.0, F16_MAX)
            }
        };
        [c(s.x), c(s.y), c(s.z), tr.clamp(0.0, 1.0)]
    });
    terms
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (bx, by) = (i as u32 % hw, i as u32 / hw);
            HalfSample {
                inscatter: DVec3::new(t[0], t[1], t[2]),
                transmittance: t[3],
                length: block_end(bx, by).1.length(),
            }
        })
        .collect()
}

/// The 4 half-resolution samples nearest to pixel (x, y) (block centres at full-resolution
/// coordinates `2b + 1`, indices clamped to the half image) and their bilinear weights.
pub fn upsample_taps(x: u32, y: u32, half: (u32, u32)) -> [((u32, u32), f64); 4] {
    let hc = [f64::from(x) * 0.5 - 0.25, f64::from(y) * 0.5 - 0.25];
    let fl = [hc[0].floor(), hc[1].floor()];
    let fr = [hc[0] - fl[0], hc[1] - fl[1]];
    let c = |v: f64, n: u32| (v.max(0.0) as u32).min(n - 1);
    let (x0, x1) = (c(fl[0], half.0), c(fl[0] + 1.0, half.0));
    let (y0, y1) = (c(fl[1], half.1), c(fl[1] + 1.0, half.1));
    [
        ((x0, y0), (1.0 - fr[0]) * (1.0 - fr[1])),
        ((x1, y0), fr[0] * (1.0 - fr[1])),
        ((x0, y1), (1.0 - fr[0]) * fr[1]),
        ((x1, y1), fr[0] * fr[1]),
    ]
}

/// Marched at [`MarchResolution::Half`]: [`half_samples`], then per pixel the depth-aware
/// upsample — the 4 [`upsample_taps`] weighted bilinearly times
/// `max(0, 1 − |L_i − L|/(tol·L))` ([`UPSAMPLE_DEPTH_TOLERANCE`]), normalized; the tap of the
/// nearest length when every weight vanishes — and `out = f·T + S`.
pub fn image_half(
    frame: &FrameInput<'_>,
    fog: &Fog,
    lights: &[FogLight],
    march_steps: u32,
) -> Vec<[f64; 4]> {
    let samples = half_samples(frame, fog, lights, march_steps);
    let half = half_size(frame.width, frame.height);
    let inv = rel_from_clip(frame.view);
    let tol = f64::from(UPSAMPLE_DEPTH_TOLERANCE);
    let w = frame.width;
    crate::harness::bench::par_image(w, frame.height, |x, y| {
        let f = sanitize(frame.color[(y * w + x) as usize]);
        let lp = pixel_end(frame, &inv, x, y, fog).length();
        let mut acc = [0.0f64; 4];
        let mut wsum = 0.0;
        let mut nearest = (f64::INFINITY, [0.0f64; 4]);
        for ((hx, hy), b) in upsample_taps(x, y, half) {
            let s = &samples[(hy * half.0 + hx) as usize];
            let v = [s.inscatter.x, s.inscatter.y, s.inscatter.z, s.transmittance];
            let dl = (s.length - lp).abs();
            let wt = b * (1.0 - dl / (tol * lp + 1e-30)).max(0.0);
            for c in 0..4 {
                acc[c] += wt * v[c];
            }
            wsum += wt;
            if dl < nearest.0 {
                nearest = (dl, v);
            }
        }
        let v = if wsum > 0.0 {
            acc.map(|a| a / wsum)
        } else {
            nearest.1
        };
        finish(f, v[3], DVec3::new(v[0], v[1], v[2]))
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
