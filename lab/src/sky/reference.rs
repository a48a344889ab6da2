//! The sky's independent f64 reference, written from the maths (not a port of the WGSL):
//! - Classic: the seed's formula with the analytic f64 noise (`crate::noise::reference`).
//! - Atmospheric: brute-force quadrature without any LUT: per view ray `view_steps` midpoint
//!   steps, each with the sun's transmittance integrated along the sun ray (`light_steps`
//!   steps, the planet's shadow by an exact ray–sphere test) and the multiple-scattering term
//!   `Ψ_ms(x) = L₂/(1 − f_ms)` (Hillaire 2020, eq. 5–9) integrated at that very point over
//!   `ms_dirs² ` stratified directions of `ms_steps` steps each (again with nested sun
//!   transmittance), the lit ground, the limb-darkened sun disk, and the cloud layer with
//!   analytic noise. Its own convergence (N against 2N steps) is shown by a test.

use glam::DVec3;

use crate::noise::reference::noise4;
use sfumato::effects::sky::{camera_radius, noise_phase, sun_direction, Background, Sky, SkyTier};
use sfumato::View;

/// Quadrature counts of the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Midpoint steps along the view ray.
    pub view_steps: u32,
    /// Steps along each sun ray (transmittance); the sun rays inside the `Ψ_ms` quadrature
    /// take a quarter of them.
    pub light_steps: u32,
    /// Directions per axis of the multiple-scattering sphere integral (`ms_dirs²` in all).
    pub ms_dirs: u32,
    /// Steps along each multiple-scattering ray.
    pub ms_steps: u32,
    /// `Ψ_ms` is evaluated by that quadrature on a `ms_grid²` grid of (altitude, sun cosine)
    /// (altitude and sun cosine spaced quadratically from the ground and from a grazing sun) and interpolated bilinearly in between: the one
    /// tabulation of the reference, its own convergence tested with the rest.
    pub ms_grid: u32,
}

impl Quality {
    /// The counts the tests compare the GPU against (their convergence is tested).
    pub const REFERENCE: Self = Self {
        view_steps: 64,
        light_steps: 96,
        ms_dirs: 10,
        ms_steps: 16,
        ms_grid: 12,
    };

    /// The view, sun and grid counts doubled (the convergence check of the radiance; the
    /// `Ψ_ms` quadrature itself is checked by [`AtmosphereRef::psi_at`] at [`Quality::ms_doubled`]).
    pub fn doubled(self) -> Self {
        Self {
            view_steps: self.view_steps * 2,
            light_steps: self.light_steps * 2,
            ms_grid: self.ms_grid * 2,
            ..self
        }
    }

    /// The `Ψ_ms` quadrature counts doubled.
    pub fn ms_doubled(self) -> Self {
        Self {
            ms_dirs: self.ms_dirs * 2,
            ms_steps: self.ms_steps * 2,
            light_steps: self.light_steps * 2,
            ..self
        }
    }
}

/// The unit world direction of pixel `(x, y)`'s centre (the camera ray through it).
pub fn pixel_direction(view: &View, x: u32, y: u32) -> DVec3 {
    let grows = view.depth_grows_with_distance();
    let (near, far) = if grows { (0.25, 0.75) } else { (0.75, 0.25) };
    let a = view.world_point(x, y, near);
    let b = view.world_point(x, y, far);
    (b - a).normalize()
}

/// The Classic tier's radiance in direction `d` at `view`'s time.
pub fn classic(sky: &Sky, view: &View, d: DVec3) -> DVec3 {
    let k = &sky.classic;
    let ph = noise_phase(sky, view).map(f64::from);
    let t = f64::from(k.tiling);
    // the shader forms the coordinate in f32: mirror that rounding, then evaluate in f64
    let u = DVec3::new(
        f64::from((d.x * t) as f32 + ph[0] as f32),
        f64::from((d.z * t) as f32 + ph[1] as f32),
        ph[2],
    );
    let n = noise4(u)[3];
    // clouds on the upper hemisphere only (the seed's dome)
    let s = if d.y < 0.0 {
        1.0
    } else {
        (n * f64::from(k.scale) + f64::from(k.bias)).clamp(0.0, 1.0)
    };
    let bg = match k.background {
        Background::Constant => k.zenith_color.as_dvec3(),
        _ if d.y < 0.0 => k.ground_color.as_dvec3(),
        _ => k
            .horizon_color
            .as_dvec3()
            .lerp(k.zenith_color.as_dvec3(), d.y),
    };
    k.cloud_color.as_dvec3().lerp(bg, s)
}

/// The cloud amount `1 − s` of the Classic tier in direction `d`.
pub fn classic_cloud_amount(sky: &Sky, view: &View, d: DVec3) -> f64 {
    let k = &sky.classic;
    let ph = noise_phase(sky, view).map(f64::from);
    let t = f64::from(k.tiling);
    let u = DVec3::new(d.x * t + ph[0], d.z * t + ph[1], ph[2]);
    if d.y < 0.0 {
        return 0.0;
    }
    1.0 - (noise4(u)[3] * f64::from(k.scale) + f64::from(k.bias)).clamp(0.0, 1.0)
}

/// The f64 atmosphere of one [`Sky`].
pub struct AtmosphereRef {
    sky: Sky,
    q: Quality,
    sun: DVec3,
    r_planet: f64,
    r_top: f64,
    /// `Ψ_ms` on the grid, row-major in altitude.
    psi: Vec<DVec3>,
}

struct Coeffs {
    rayleigh: DVec3,
    mie: DVec3,
    extinction: DVec3,
}

/// Distance along `d` from `p` to the ground (radius `r`) ahead: only rays heading down
/// (`p·d < 0`) can meet it (a camera on the ground looking up does not).
fn ground_hit(p: DVec3, d: DVec3, r: f64) -> Option<f64> {
    if p.dot(d) >= 0.0 {
        return None;
    }
    sphere_hit(p, d, r)
}

/// Distance along `d` from `p` to the nearest crossing ahead of the sphere of radius `r`.
fn sphere_hit(p: DVec3, d: DVec3, r: f64) -> Option<f64> {
    let b = p.dot(d);
    let c = p.length_squared() - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let (t0, t1) = (-b - s, -b + s);
    if t0 >= 0.0 {
        Some(t0)
    } else if t1 >= 0.0 {
        Some(t1)
    } else {
        None
    }
}

fn exp3(v: DVec3) -> DVec3 {
    DVec3::new(v.x.exp(), v.y.exp(), v.z.exp())
}

impl AtmosphereRef {
    /// The reference of `sky` at quality `q`.
    pub fn new(sky: &Sky, q: Quality) -> Self {
        let mut a = Self {
            sky: *sky,
            q,
            sun: sun_direction(sky),
            r_planet: f64::from(sky.atmosphere.planet_radius),
            r_top: f64::from(sky.atmosphere.top_radius),
            psi: Vec::new(),
        };
        if sky.tier == SkyTier::Atmospheric {
            let n = q.ms_grid.max(2);
            let mut psi = Vec::with_capacity((n * n) as usize);
            for i in 0..n {
                let x = f64::from(i) / f64::from(n - 1);
                let r = a.r_planet + (a.r_top - a.r_planet) * x * x;
                for j in 0..n {
                    // denser toward the grazing sun, where the planet's shadow moves fastest
                    let y = -1.0 + 2.0 * f64::from(j) / f64::from(n - 1);
                    let mu = y * y.abs();
                    psi.push(a.psi_at(r.max(a.r_planet + 1e-6), mu));
                }
            }
            a.psi = psi;
        }
        a
    }

    /// `Ψ_ms` at radius `r` with the sun at cosine `mu_s` from the local up (the quadrature).
    pub fn psi_at(&self, r: f64, mu_s: f64) -> DVec3 {
        let up = DVec3::Y;
        let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), mu_s, 0.0);
        self.psi_ms_with(up * r, sun, up)
    }

    fn psi_lookup(&self, x: DVec3) -> DVec3 {
        let n = self.q.ms_grid.max(2) as usize;
        let r = x.length();
        let mu = (x.dot(self.sun) / r).clamp(-1.0, 1.0);
        let fx = ((r - self.r_planet) / (self.r_top - self.r_planet))
            .clamp(0.0, 1.0)
            .sqrt()
            * (n - 1) as f64;
        let fy = (mu.signum() * mu.abs().sqrt() + 1.0) * 0.5 * (n - 1) as f64;
        let (i0, j0) = ((fx as usize).min(n - 2), (fy as usize).min(n - 2));
        let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
        let g = |i: usize, j: usize| self.psi[i * n + j];
        let a = g(i0, j0).lerp(g(i0, j0 + 1), ty);
        let b = g(i0 + 1, j0).lerp(g(i0 + 1, j0 + 1), ty);
        a.lerp(b, tx)
    }

    fn coeffs(&self, r: f64) -> Coeffs {
        let a = &self.sky.atmosphere;
        let h = (r - self.r_planet).max(0.0);
        let dr = (-h / f64::from(a.rayleigh_scale_height)).exp();
        let dm = (-h / f64::from(a.mie_scale_height)).exp();
        let o = (1.0 - (h - f64::from(a.ozone_center)).abs() / f64::from(a.ozone_width)).max(0.0);
        let rayleigh = a.rayleigh_scattering.as_dvec3() * dr;
        let mie = a.mie_scattering.as_dvec3() * dm;
        let extinction =
            rayleigh + mie + a.mie_absorption.as_dvec3() * dm + a.ozone_absorption.as_dvec3() * o;
        Coeffs {
            rayleigh,
            mie,
            extinction,
        }
    }

    /// Transmittance from `p` along `d` to space (zero when the ray meets the ground).
    fn transmittance_to_space(&self, p: DVec3, d: DVec3, steps: u32) -> DVec3 {
        if ground_hit(p, d, self.r_planet).is_some() && p.length() >= self.r_planet - 1e-9 {
            return DVec3::ZERO;
        }
        let (t0, t1) = match self.segment(p, d) {
            Some(s) => s,
            None => return DVec3::ONE,
        };
        let dt = (t1 - t0) / f64::from(steps);
        let mut tau = DVec3::ZERO;
        for i in 0..steps {
            let x = p + d * (t0 + (f64::from(i) + 0.5) * dt);
            tau += self.coeffs(x.length()).extinction * dt;
        }
        exp3(-tau)
    }

    /// The part of the ray `p + t d` (t ≥ 0) inside the atmosphere, without the ground test.
    fn segment(&self, p: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let b = p.dot(d);
        let c = p.length_squared() - self.r_top * self.r_top;
        let disc = b * b - c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let (t0, t1) = ((-b - s).max(0.0), -b + s);
        (t1 > t0).then_some((t0, t1))
    }

    /// Integrates radiance along `p + t d` (per unit sun illuminance) with `steps` steps: the
    /// in-scattering `scatter(x, coeffs)` and the lit ground; returns (radiance, transmittance).
    fn march(
        &self,
        p: DVec3,
        d: DVec3,
        steps: u32,
        scatter: &dyn Fn(DVec3, &Coeffs) -> DVec3,
    ) -> (DVec3, DVec3) {
        self.march_sun(p, d, steps, self.sun, scatter)
    }

    fn march_sun(
        &self,
        p: DVec3,
        d: DVec3,
        steps: u32,
        sun: DVec3,
        scatter: &dyn Fn(DVec3, &Coeffs) -> DVec3,
    ) -> (DVec3, DVec3) {
        let Some((t0, mut t1)) = self.segment(p, d) else {
            return (DVec3::ZERO, DVec3::ONE);
        };
        let ground = ground_hit(p, d, self.r_planet);
        if let Some(tg) = ground {
            t1 = t1.min(tg);
        }
        let dt = (t1 - t0).max(0.0) / f64::from(steps);
        let mut tr = DVec3::ONE;
        let mut l = DVec3::ZERO;
        for i in 0..steps {
            let x = p + d * (t0 + (f64::from(i) + 0.5) * dt);
            let c = self.coeffs(x.length());
            let s = scatter(x, &c);
            let st = exp3(-c.extinction * dt);
            // the exact integral of a step with constant coefficients
            let w = DVec3::new(
                step_weight(c.extinction.x, dt),
                step_weight(c.extinction.y, dt),
                step_weight(c.extinction.z, dt),
            );
            l += tr * s * w;
            tr *= st;
        }
        if let Some(tg) = ground {
            let g = p + d * tg;
            let n = g.normalize();
            let mu = n.dot(sun);
            let ts = self.transmittance_to_space(
                n * self.r_planet * (1.0 + 1e-12),
                sun,
                self.q.light_steps,
            );
            let albedo = self.sky.atmosphere.ground_albedo.as_dvec3();
            l += tr * ts * mu.max(0.0) * albedo / std::f64::consts::PI;
        }
        (l, tr)
    }

    /// `Ψ_ms` at point `x`: the second-order luminance `L₂` over the sphere (isotropic phase)
    /// times the geometric series `1/(1 − f_ms)`.
    fn psi_ms_with(&self, x: DVec3, sun: DVec3, up: DVec3) -> DVec3 {
        let n = self.q.ms_dirs;
        let iso = 1.0 / (4.0 * std::f64::consts::PI);
        let (mut l2, mut fms) = (DVec3::ZERO, DVec3::ZERO);
        // a frame around the local up
        let t = if up.x.abs() < 0.9 { DVec3::X } else { DVec3::Z };
        let e1 = up.cross(t).normalize();
        let e2 = up.cross(e1);
        for a in 0..n {
            for b in 0..n {
                let ct = 1.0 - 2.0 * (f64::from(a) + 0.5) / f64::from(n);
                let st = (1.0 - ct * ct).max(0.0).sqrt();
                let phi = 2.0 * std::f64::consts::PI * (f64::from(b) + 0.5) / f64::from(n);
                let d = up * ct + e1 * (st * phi.cos()) + e2 * (st * phi.sin());
                let (l, _) = self.march_sun(x, d, self.q.ms_steps, sun, &|y, c| {
                    let ts = self.transmittance_to_space(y, sun, (self.q.light_steps / 4).max(1));
                    (c.rayleigh + c.mie) * ts * iso
                });
                let (f, _) = self.march_no_ground(x, d, self.q.ms_steps);
                l2 += l;
                fms += f;
            }
        }
        let nd = f64::from(n * n);
        let (l2, fms) = (l2 / nd, fms / nd);
        l2 / (DVec3::ONE - fms).max(DVec3::splat(1e-3))
    }

    /// `f_ms` along one ray: `∫ σ_s T dt` (unit isotropic source, no ground).
    fn march_no_ground(&self, p: DVec3, d: DVec3, steps: u32) -> (DVec3, DVec3) {
        let Some((t0, mut t1)) = self.segment(p, d) else {
            return (DVec3::ZERO, DVec3::ONE);
        };
        if let Some(tg) = ground_hit(p, d, self.r_planet) {
            t1 = t1.min(tg);
        }
        let dt = (t1 - t0).max(0.0) / f64::from(steps);
        let (mut tr, mut f) = (DVec3::ONE, DVec3::ZERO);
        for i in 0..steps {
            let x = p + d * (t0 + (f64::from(i) + 0.5) * dt);
            let c = self.coeffs(x.length());
            let w = DVec3::new(
                step_weight(c.extinction.x, dt),
                step_weight(c.extinction.y, dt),
                step_weight(c.extinction.z, dt),
            );
            f += tr * (c.rayleigh + c.mie) * w;
            tr *= exp3(-c.extinction * dt);
        }
        (f, tr)
    }

    /// The camera's planet-centred position for `view`.
    pub fn camera(&self, view: &View) -> DVec3 {
        DVec3::new(0.0, camera_radius(&self.sky, view), 0.0)
    }

    /// Sky radiance (sun illuminance applied) in direction `d` from `view`'s camera: single +
    /// multiple scattering, ground, sun disk, clouds; clamped to \[0, 65504\] as the node's
    /// output.
    pub fn radiance(&self, view: &View, d: DVec3) -> DVec3 {
        let cam = self.camera(view);
        let a = &self.sky.atmosphere;
        let c = d.dot(self.sun);
        let pr = 3.0 / (16.0 * std::f64::consts::PI) * (1.0 + c * c);
        let g = f64::from(a.mie_g);
        let pm = 3.0 / (8.0 * std::f64::consts::PI) * (1.0 - g * g) * (1.0 + c * c)
            / ((2.0 + g * g) * (1.0 + g * g - 2.0 * g * c).powf(1.5));
        let (l, tr) = self.march(cam, d, self.q.view_steps, &|x, co| {
            let ts = self.transmittance_to_space(x, self.sun, self.q.light_steps);
            ts * (co.rayleigh * pr + co.mie * pm) + self.psi_lookup(x) * (co.rayleigh + co.mie)
        });
        let e = self.sky.sun.illuminance.as_dvec3();
        let mut out = l * e;
        // the sun disk (tr is 0 behind the ground)
        let s = &self.sky.sun;
        let alpha = f64::from(s.angular_radius);
        let ang = c.clamp(-1.0, 1.0).acos();
        if ang < alpha && ground_hit(cam, d, self.r_planet).is_none() {
            let rho = ang / alpha;
            let mu = (1.0 - rho * rho).max(0.0).sqrt();
            let u = f64::from(s.limb_darkening);
            let disk =
                (1.0 - u * (1.0 - mu)) / ((1.0 - u / 3.0) * std::f64::consts::PI * alpha * alpha);
            out += tr * e * disk;
        }
        if self.sky.clouds.enabled() {
            out = self.clouds(view, cam, d, out);
        }
        out.clamp(DVec3::ZERO, DVec3::splat(65504.0))
    }

    fn coverage(&self, view: &View, p: DVec3) -> f64 {
        let c = &self.sky.clouds;
        let ph = noise_phase(&self.sky, view).map(f64::from);
        let s = f64::from(c.noise_scale);
        let u = DVec3::new(p.x * s + ph[0], p.z * s + ph[1], ph[2]);
        1.0 - (noise4(u)[3] * f64::from(c.scale) + f64::from(c.bias)).clamp(0.0, 1.0)
    }

    fn clouds(&self, view: &View, cam: DVec3, d: DVec3, behind: DVec3) -> DVec3 {
        let c = &self.sky.clouds;
        let rb = self.r_planet + f64::from(c.bottom);
        let half = 0.5 * f64::from(c.thickness);
        let rm = rb + half;
        let Some(tc) = sphere_hit(cam, d, rm) else {
            return behind;
        };
        if ground_hit(cam, d, self.r_planet).is_some_and(|tg| tg < tc) {
            return behind;
        }
        let p = cam + d * tc;
        let up = p / rm;
        let (f0, f1) = (f64::from(c.fade_start), f64::from(c.fade_end));
        let x = ((tc - f0) / (f1 - f0)).clamp(0.0, 1.0);
        let fade = 1.0 - x * x * (3.0 - 2.0 * x);
        let dens = self.coverage(view, p) * fade;
        if dens <= 0.0 {
            return behind;
        }
        let sigma = f64::from(c.density);
        let tau_v = sigma * dens * (2.0 * half / d.dot(up).abs().max(1e-4)).min(40.0 * half);
        let mu_l = self.sun.dot(up);
        let len = (half / mu_l.abs().max(1e-4)).min(20.0 * half);
        let n = c.light_samples;
        let mut tau_s = 0.0;
        for i in 0..n {
            let q = p + self.sun * ((f64::from(i) + 0.5) / f64::from(n) * len);
            tau_s += self.coverage(view, q) * fade;
        }
        tau_s *= sigma * len / f64::from(n.max(1));
        let ts = self.transmittance_to_space(p, self.sun, self.q.light_steps);
        let g = f64::from(c.g);
        let cos = d.dot(self.sun);
        let hg = (1.0 - g * g) / (1.0 + g * g - 2.0 * g * cos).max(1e-6).powf(1.5);
        let e = self.sky.sun.illuminance.as_dvec3();
        let lc = f64::from(c.albedo) / std::f64::consts::PI
            * e
            * ts
            * ((-tau_s).exp() * hg + f64::from(c.ambient));
        let tv = (-tau_v).exp();
        behind * tv + lc * (1.0 - tv)
    }
}

/// `(1 − e^{−σΔ})/σ`, → Δ as σ → 0.
fn step_weight(sigma: f64, dt: f64) -> f64 {
    let x = sigma * dt;
    if x < 1e-8 {
        dt * (1.0 - 0.5 * x)
    } else {
        -(-x).exp_m1() / sigma
    }
}

/// The reference radiance of `sky` in direction `d` from `view` (either tier).
pub fn radiance(sky: &Sky, view: &View, d: DVec3, q: Quality) -> DVec3 {
    match sky.tier {
        SkyTier::Classic => classic(sky, view, d),
        SkyTier::Atmospheric => AtmosphereRef::new(sky, q).radiance(view, d),
    }
}

/// The reference at a list of pixels of `view` (its viewport), as `[r, g, b, 1]`.
pub fn pixels(sky: &Sky, view: &View, px: &[(u32, u32)], q: Quality) -> Vec<[f64; 4]> {
    let r = AtmosphereRef::new(sky, q);
    px.iter()
        .map(|&(x, y)| {
            let d = pixel_direction(view, x, y);
            let v = match sky.tier {
                SkyTier::Classic => classic(sky, view, d),
                SkyTier::Atmospheric => r.radiance(view, d),
            };
            [v.x, v.y, v.z, 1.0]
        })
        .collect()
}
