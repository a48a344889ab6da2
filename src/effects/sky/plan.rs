//! The sky's plan, pure CPU: from settings, view and target to pipeline keys (typed), dispatch
//! sizes, the parameter uniform (wind phases wrapped in f64) and the LUT keys that decide when
//! the LUTs are recomputed. Tested without a GPU.

use glam::{DVec3, DVec4};

use super::gpu::{SkyUniform, FLAG_CONSTANT_BG, FLAG_DEPTH_GROWS};
use super::settings::{Background, Sky, SkyTier};
use crate::error::{Error, Result};
use crate::noise::NoiseSource;
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::{wrap_time, View};

/// The sky kernels' file.
pub(crate) const SKY_SHADER: (&str, &str) = (
    "wgsl/sky/sky.wgsl",
    include_str!("../../../wgsl/sky/sky.wgsl"),
);
/// The LUT kernels' file.
pub(crate) const LUT_SHADER: (&str, &str) = (
    "wgsl/sky/lut.wgsl",
    include_str!("../../../wgsl/sky/lut.wgsl"),
);

/// Colour formats the sky writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ColorFormat {
    Rgba16Float,
    Rgba32Float,
}

impl ColorFormat {
    pub fn of(format: wgpu::TextureFormat) -> Result<Self> {
        match format {
            wgpu::TextureFormat::Rgba16Float => Ok(Self::Rgba16Float),
            wgpu::TextureFormat::Rgba32Float => Ok(Self::Rgba32Float),
            other => Err(Error::UnsupportedFormat {
                node: "sky",
                format: other,
                reason:
                    "the sky writes from compute: Rgba16Float or Rgba32Float with STORAGE_BINDING",
            }),
        }
    }
}

/// Which kernel a pipeline runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kernel {
    ClassicScreen,
    AtmosphericScreen,
    ClassicCube,
    AtmosphericCube,
    Transmittance,
    Multiscattering,
    SkyView,
}

impl Kernel {
    pub fn entry_point(self) -> &'static str {
        match self {
            Kernel::ClassicScreen => "classic_screen",
            Kernel::AtmosphericScreen => "atmospheric_screen",
            Kernel::ClassicCube => "classic_cube",
            Kernel::AtmosphericCube => "atmospheric_cube",
            Kernel::Transmittance => "transmittance",
            Kernel::Multiscattering => "multiscattering",
            Kernel::SkyView => "sky_view",
        }
    }

    pub fn shader(self) -> (&'static str, &'static str) {
        match self {
            Kernel::Transmittance | Kernel::Multiscattering | Kernel::SkyView => LUT_SHADER,
            _ => SKY_SHADER,
        }
    }

    pub fn is_screen(self) -> bool {
        matches!(self, Kernel::ClassicScreen | Kernel::AtmosphericScreen)
    }
}

/// What a sky pipeline depends on: kernel, colour format (screen), depth samples (screen),
/// clouds, noise source and the Classic background source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct SkyPipelineKey {
    pub kernel: Kernel,
    /// Screen kernels: the host colour's format.
    pub color: Option<ColorFormat>,
    /// Screen kernels: multisampled depth.
    pub depth_ms: bool,
    /// Whether the kernel reads cloud noise (Classic always; Atmospheric with a cloud layer).
    pub clouds: bool,
    /// Whether that noise comes from the shared volume.
    pub noise_volume: bool,
    /// Classic: the background is the host's cubemap.
    pub host_cubemap: bool,
}

impl SkyPipelineKey {
    /// The shader defs this key composes with (only the ones its kernel reads).
    pub fn defs(&self) -> ShaderDefs {
        let mut d = ShaderDefs::new();
        let on = ShaderDef::Bool(true);
        if self.color == Some(ColorFormat::Rgba32Float) {
            d.insert("COLOR_F32", on);
        }
        if self.depth_ms {
            d.insert("DEPTH_MS", on);
        }
        if self.clouds
            && matches!(
                self.kernel,
                Kernel::AtmosphericScreen | Kernel::AtmosphericCube
            )
        {
            d.insert("CLOUDS", on);
        }
        if self.clouds && self.noise_volume {
            d.insert("NOISE_VOLUME", on);
        }
        if self.host_cubemap {
            d.insert("HOST_CUBEMAP", on);
        }
        d
    }

    /// Bindings of the kernel's automatic layout (what its entry point statically uses).
    pub fn bindings(&self) -> Vec<u32> {
        let mut b = vec![0];
        match self.kernel {
            Kernel::Transmittance => b.push(11),
            Kernel::Multiscattering => b.extend([6, 9, 12]),
            Kernel::SkyView => b.extend([6, 7, 9, 13]),
            k => {
                if k.is_screen() {
                    b.extend([1, 2]);
                } else {
                    b.push(3);
                }
                if self.clouds && self.noise_volume {
                    b.extend([4, 5]);
                }
                let atmos = matches!(k, Kernel::AtmosphericScreen | Kernel::AtmosphericCube);
                if atmos {
                    b.extend([6, 8, 9]);
                } else if self.host_cubemap {
                    b.extend([9, 10]);
                }
            }
        }
        b
    }
}

/// The target the screen pass runs over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TargetInfo {
    pub format: wgpu::TextureFormat,
    pub depth_samples: u32,
    pub width: u32,
    pub height: u32,
}

/// What one frame records.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SkyPlan {
    pub target: TargetInfo,
    pub screen: SkyPipelineKey,
    pub screen_dispatch: [u32; 3],
    /// The cubemap kernel, when the cubemap exists.
    pub cube: Option<SkyPipelineKey>,
    pub cube_dispatch: [u32; 3],
    /// Atmospheric: the three LUT kernels with their dispatches.
    pub luts: Option<[(SkyPipelineKey, [u32; 3]); 3]>,
}

fn groups(n: u32) -> u32 {
    n.div_ceil(8).max(1)
}

fn key(kernel: Kernel, sky: &Sky) -> SkyPipelineKey {
    SkyPipelineKey {
        kernel,
        color: None,
        depth_ms: false,
        clouds: sky.reads_noise(),
        noise_volume: sky.noise_source == NoiseSource::Volume,
        host_cubemap: sky.tier == SkyTier::Classic
            && sky.classic.background == Background::HostCubemap,
    }
}

/// The plan of one frame of `sky` over `target`, with the cubemap when `cubemap` is true.
///
/// # Errors
/// [`Error::UnsupportedFormat`] for a colour format other than Rgba16Float / Rgba32Float.
pub(crate) fn plan(sky: &Sky, target: TargetInfo, cubemap: bool) -> Result<SkyPlan> {
    let color = ColorFormat::of(target.format)?;
    let (screen_k, cube_k) = match sky.tier {
        SkyTier::Classic => (Kernel::ClassicScreen, Kernel::ClassicCube),
        SkyTier::Atmospheric => (Kernel::AtmosphericScreen, Kernel::AtmosphericCube),
    };
    let screen = SkyPipelineKey {
        color: Some(color),
        depth_ms: target.depth_samples > 1,
        ..key(screen_k, sky)
    };
    let f = sky.cubemap.face_size;
    let luts = (sky.tier == SkyTier::Atmospheric).then(|| {
        let l = &sky.luts;
        let t = l.transmittance;
        let v = l.sky_view;
        let lut = |k| SkyPipelineKey {
            clouds: false,
            noise_volume: false,
            host_cubemap: false,
            ..key(k, sky)
        };
        [
            (lut(Kernel::Transmittance), [groups(t[0]), groups(t[1]), 1]),
            (
                lut(Kernel::Multiscattering),
                [groups(l.multiscattering), groups(l.multiscattering), 1],
            ),
            (lut(Kernel::SkyView), [groups(v[0]), groups(v[1]), 1]),
        ]
    });
    Ok(SkyPlan {
        target,
        screen,
        screen_dispatch: [groups(target.width), groups(target.height), 1],
        cube: cubemap.then(|| key(cube_k, sky)),
        cube_dispatch: [groups(f), groups(f), 6],
        luts,
    })
}

/// The camera's distance from the planet's centre in km: `planet_radius + max(altitude, 0)`
/// with `altitude = camera.y · meters_per_unit / 1000 + origin_altitude` (a camera below the
/// ground is clamped to it), computed in f64.
pub fn camera_radius(sky: &Sky, view: &View) -> f64 {
    let alt = view.camera_position.y * f64::from(sky.meters_per_unit) / 1000.0
        + f64::from(sky.origin_altitude);
    let alt = if alt.is_finite() { alt.max(0.0) } else { 0.0 };
    f64::from(sky.atmosphere.planet_radius) + alt
}

/// The noise phase: Classic the wind phases `(vx·t, vz·t, morph·t)` wrapped to one tile in
/// f64; Atmospheric adds the noise tile of the camera's horizontal position in km
/// (`camera.xz · meters_per_unit/1000 · noise_scale`), wrapped the same way.
pub fn noise_phase(sky: &Sky, view: &View) -> [f32; 3] {
    let w = &sky.wind;
    let mut p = [
        wrap_time(view.time * f64::from(w.velocity.x), 1.0),
        wrap_time(view.time * f64::from(w.velocity.y), 1.0),
        wrap_time(view.time * f64::from(w.morph), 1.0),
    ];
    if sky.tier == SkyTier::Atmospheric {
        let s = f64::from(sky.meters_per_unit) / 1000.0 * f64::from(sky.clouds.noise_scale);
        p[0] += wrap_time(view.camera_position.x * s, 1.0);
        p[1] += wrap_time(view.camera_position.z * s, 1.0);
    }
    p.map(|v| wrap_time(v, 1.0) as f32)
}

/// The unit direction toward the sun.
pub fn sun_direction(sky: &Sky) -> DVec3 {
    let d = sky.sun.direction.as_dvec3();
    d.normalize_or(DVec3::Y)
}

/// The camera-relative world_from_clip columns with the pixel -> NDC map folded in (as fog's).
fn ray_columns(view: &View, w: u32, h: u32) -> [[f32; 4]; 4] {
    let m = (view.clip_from_view.as_dmat4() * view.view_from_world_relative()).inverse();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let f = |v: DVec4| {
        let a = v.as_vec4().to_array();
        a.map(|x| if x.is_finite() { x } else { 0.0 })
    };
    [
        f(m.x_axis * (2.0 / w)),
        f(m.y_axis * (-2.0 / h)),
        f(m.w_axis - m.x_axis + m.y_axis + m.z_axis * 0.5),
        f(m.z_axis),
    ]
}

/// The parameter uniform of `sky` for `view`, a `width × height` screen pass and cube faces
/// of `sky.cubemap.face_size`.
pub(crate) fn uniform(sky: &Sky, view: &View, width: u32, height: u32) -> SkyUniform {
    let [rx, ry, rm, rd] = ray_columns(view, width, height);
    let a = &sky.atmosphere;
    let c = &sky.clouds;
    let k = &sky.classic;
    let mut flags = 0;
    if view.depth_grows_with_distance() {
        flags |= FLAG_DEPTH_GROWS;
    }
    if k.background == Background::Constant {
        flags |= FLAG_CONSTANT_BG;
    }
    let v3 = |v: glam::Vec3| v.to_array();
    let sun = sun_direction(sky).as_vec3();
    SkyUniform {
        ray_x: rx,
        ray_y: ry,
        ray_mid: rm,
        ray_depth: rd,
        size: [width, height],
        flags,
        cube_size: sky.cubemap.face_size,
        sun_dir: sun.to_array(),
        sun_cos_radius: sky.sun.angular_radius.cos(),
        sun_illuminance: v3(sky.sun.illuminance),
        sun_radius: sky.sun.angular_radius,
        zenith_color: v3(k.zenith_color),
        limb_darkening: sky.sun.limb_darkening,
        horizon_color: v3(k.horizon_color),
        tiling: k.tiling,
        ground_color: v3(k.ground_color),
        gain: k.scale,
        cloud_color: v3(k.cloud_color),
        bias: k.bias,
        noise_phase: noise_phase(sky, view),
        cloud_noise_scale: c.noise_scale,
        rayleigh: v3(a.rayleigh_scattering),
        rayleigh_h: a.rayleigh_scale_height,
        mie_scat: v3(a.mie_scattering),
        mie_h: a.mie_scale_height,
        mie_abs: v3(a.mie_absorption),
        mie_g: a.mie_g,
        ozone: v3(a.ozone_absorption),
        ozone_center: a.ozone_center,
        albedo: v3(a.ground_albedo),
        ozone_width: a.ozone_width,
        planet_r: a.planet_radius,
        top_r: a.top_radius,
        camera_r: camera_radius(sky, view) as f32,
        cloud_bottom_r: a.planet_radius + c.bottom,
        cloud_top_r: a.planet_radius + c.bottom + c.thickness,
        cloud_density: c.density,
        cloud_fade_start: c.fade_start,
        cloud_fade_end: c.fade_end,
        cloud_ambient: c.ambient,
        cloud_g: c.g,
        cloud_albedo: c.albedo,
        light_samples: c.light_samples,
        transmittance_size: sky.luts.transmittance,
        sky_view_size: sky.luts.sky_view,
        ms_size: sky.luts.multiscattering,
        sky_view_steps: sky.luts.sky_view_steps,
        cloud_gain: c.scale,
        cloud_bias: c.bias,
    }
}

/// What the transmittance and multiple-scattering LUTs depend on (the atmosphere and the LUT
/// sizes, bit for bit).
pub(crate) fn atmosphere_key(u: &SkyUniform) -> [u32; 24] {
    let mut k = [0u32; 24];
    let vals = [u.rayleigh, u.mie_scat, u.mie_abs, u.ozone, u.albedo]
        .into_iter()
        .flatten()
        .chain([
            u.rayleigh_h,
            u.mie_h,
            u.ozone_center,
            u.ozone_width,
            u.planet_r,
            u.top_r,
        ])
        .map(f32::to_bits)
        .chain(u.transmittance_size)
        .chain([u.ms_size]);
    for (slot, v) in k.iter_mut().zip(vals) {
        *slot = v;
    }
    k
}

/// What the sky-view LUT depends on besides the atmosphere: the sun's elevation, the Mie
/// anisotropy, the camera radius and its own size and steps.
pub(crate) fn sky_view_key(u: &SkyUniform) -> [u32; 6] {
    [
        u.sun_dir[1].to_bits(),
        u.mie_g.to_bits(),
        u.camera_r.to_bits(),
        u.sky_view_size[0],
        u.sky_view_size[1],
        u.sky_view_steps,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target() -> TargetInfo {
        TargetInfo {
            format: wgpu::TextureFormat::Rgba16Float,
            depth_samples: 1,
            width: 1920,
            height: 1080,
        }
    }

    #[test]
    fn clear_sky_needs_no_noise_and_classic_no_luts() {
        let p = plan(&Sky::CLEAR_NOON, target(), false).unwrap();
        assert!(!p.screen.clouds && p.luts.is_some() && p.cube.is_none());
        assert_eq!(p.screen_dispatch, [240, 135, 1]);
        assert!(!p.screen.bindings().contains(&4));
        let c = plan(&Sky::CLASSIC, target(), true).unwrap();
        assert!(c.luts.is_none() && c.screen.clouds);
        assert_eq!(c.cube_dispatch, [16, 16, 6]);
        assert!(!c.screen.bindings().contains(&6));
        let d = plan(&Sky::SCATTERED, target(), false).unwrap();
        assert!(d.screen.defs().contains_key("CLOUDS"));
        assert!(d.screen.defs().contains_key("NOISE_VOLUME"));
    }

    #[test]
    fn every_variant_composes() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        for sky in [Sky::CLEAR_NOON, Sky::SCATTERED, Sky::CLASSIC] {
            for (format, samples) in [
                (wgpu::TextureFormat::Rgba16Float, 1),
                (wgpu::TextureFormat::Rgba32Float, 4),
            ] {
                let t = TargetInfo {
                    format,
                    depth_samples: samples,
                    ..target()
                };
                let p = plan(&sky, t, true).unwrap();
                let keys = [p.screen]
                    .into_iter()
                    .chain(p.cube)
                    .chain(p.luts.iter().flatten().map(|(k, _)| *k));
                for k in keys {
                    let (path, src) = k.kernel.shader();
                    let m = c.compose(path, src, &k.defs()).unwrap();
                    assert!(m
                        .entry_points
                        .iter()
                        .any(|e| e.name == k.kernel.entry_point()));
                }
            }
        }
        let host = Sky {
            classic: crate::effects::sky::ClassicSky {
                background: Background::HostCubemap,
                ..Sky::CLASSIC.classic
            },
            ..Sky::CLASSIC
        };
        let p = plan(&host, target(), false).unwrap();
        let (path, src) = p.screen.kernel.shader();
        c.compose(path, src, &p.screen.defs()).unwrap();
    }

    #[test]
    fn unsupported_format_is_typed() {
        let t = TargetInfo {
            format: wgpu::TextureFormat::Rgba8Unorm,
            ..target()
        };
        assert!(matches!(
            plan(&Sky::SCATTERED, t, false),
            Err(Error::UnsupportedFormat { .. })
        ));
    }

    #[test]
    fn wind_phase_is_wrapped_in_f64_at_huge_times() {
        // at t = 1e7 s a frame later (1/60 s) the phase must advance by v/60 exactly (f64),
        // not by the f32 spacing of 1e7·v
        let sky = Sky::CLASSIC;
        let mut v = View {
            time: 1e7,
            ..View::default()
        };
        let a = noise_phase(&sky, &v);
        v.time += 1.0 / 60.0;
        let b = noise_phase(&sky, &v);
        let dx = f64::from(b[0] - a[0]).rem_euclid(1.0);
        let want = f64::from(sky.wind.velocity.x) / 60.0;
        assert!((dx - want).abs() < 1e-6, "{dx} vs {want}");
        assert!(a.iter().all(|p| (0.0..1.0).contains(p)));
    }

    #[test]
    fn camera_below_ground_is_clamped() {
        let sky = Sky {
            origin_altitude: 0.0,
            ..Sky::CLEAR_NOON
        };
        let v = View {
            camera_position: DVec3::new(0.0, -1.0, 0.0),
            ..View::default()
        };
        assert_eq!(camera_radius(&sky, &v), 6360.0);
    }

    #[test]
    fn sky_view_key_ignores_time_and_wind() {
        let sky = Sky::SCATTERED;
        let v0 = View::default();
        let v1 = View {
            time: 100.0,
            ..View::default()
        };
        let a = uniform(&sky, &v0, 8, 8);
        let b = uniform(&sky, &v1, 8, 8);
        assert_eq!(sky_view_key(&a), sky_view_key(&b));
        assert_eq!(atmosphere_key(&a), atmosphere_key(&b));
        assert_ne!(a.noise_phase, b.noise_phase);
    }
}
