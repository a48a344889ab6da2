//! Public parameters of the sky effect: the per-view [`Sky`] settings and their parts (sun,
//! atmosphere, cloud layer, the seed's Classic clouds, LUT sizes, the environment cubemap),
//! with presets and validation.

use bevy_ecs::component::Component;
use glam::{Vec2, Vec3};

use crate::error::{check_range, Error, Result};
use crate::noise::{NoiseFormat, NoiseSource, NoiseVolumeDesc};

/// Largest accepted colour or illuminance component (linear HDR).
pub const COLOR_MAX: f32 = 1e4;
/// Largest accepted LUT side and cubemap face size.
pub const MAX_LUT_SIDE: u32 = 1024;
/// Largest accepted number of sun-ward cloud samples.
pub const MAX_LIGHT_SAMPLES: u32 = 64;
/// Largest accepted ray-march step count of the sky-view LUT.
pub const MAX_SKY_VIEW_STEPS: u32 = 512;

/// Which model draws the sky.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum SkyTier {
    /// The seed: tileable 3D turbulence mapped by the sky dome's horizontal position, panned by
    /// the wind and morphing along the third axis; `s = saturate(n·scale + bias)` weights the
    /// background: `out = s·background + (1 − s)·cloud_color`.
    Classic,
    /// Hillaire 2020: transmittance, multiple-scattering and sky-view LUTs (compute), Rayleigh +
    /// Mie + ozone, a limb-darkened sun disk, and a lit cloud layer at altitude. Default.
    #[default]
    Atmospheric,
}

impl SkyTier {
    /// Short lowercase name (`classic`, `atmospheric`), used in pass labels and reports.
    pub fn name(self) -> &'static str {
        match self {
            SkyTier::Classic => "classic",
            SkyTier::Atmospheric => "atmospheric",
        }
    }
}

/// The Classic tier's background sky (what the clouds are blended over).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Background {
    /// [`ClassicSky::zenith_color`] everywhere.
    Constant,
    /// `zenith_color` at the zenith to `horizon_color` at the horizon (linear in the view
    /// direction's `y`), `ground_color` below the horizon. Default.
    #[default]
    Gradient,
    /// The host's environment cubemap ([`crate::node::FrameTargets::environment`]), sampled in
    /// the view direction; a missing one is [`Error::MissingInput`] at `prepare`.
    HostCubemap,
}

/// The sun: a directional light and a limb-darkened disk.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Sun {
    /// Direction *toward* the sun in world space (+Y up), any finite non-zero vector
    /// (normalised). Default (0, 0.77, −0.64): about 50° above the horizon.
    pub direction: Vec3,
    /// Illuminance at the top of the atmosphere (linear RGB, relative units; the sky's radiance
    /// scales with it), each in \[0, [`COLOR_MAX`]\]. Default (10, 10, 10).
    pub illuminance: Vec3,
    /// Angular radius of the disk in radians, in \[1e-4, 0.2\]. Default 0.004675 (the real sun).
    /// The disk's radiance is `illuminance / (π r²)`, clamped with the output to 65504.
    pub angular_radius: f32,
    /// Linear limb-darkening coefficient `u` of `I(μ) = I₀(1 − u(1 − μ))` (μ the cosine at the
    /// sun's surface), in \[0, 1\]. Default 0.6 (the visible sun); the disk keeps its total
    /// illuminance for any `u`.
    pub limb_darkening: f32,
}

impl Sun {
    /// The default sun, 50° high.
    pub const NOON: Self = Self {
        direction: Vec3::new(0.0, 0.77, -0.64),
        illuminance: Vec3::new(10.0, 10.0, 10.0),
        angular_radius: 0.004675,
        limb_darkening: 0.6,
    };
}

impl Default for Sun {
    fn default() -> Self {
        Self::NOON
    }
}

/// The planet and its atmosphere (Hillaire 2020, Earth values). Lengths in km, coefficients in
/// 1/km.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Atmosphere {
    /// Ground radius, in \[1, 1e5\] km. Default 6360.
    pub planet_radius: f32,
    /// Top of the atmosphere, in (planet_radius, planet_radius + 1000\] km. Default 6460.
    pub top_radius: f32,
    /// Rayleigh scattering at sea level, each in \[0, 10\] /km. Default (5.802, 13.558, 33.1)·1e-3.
    pub rayleigh_scattering: Vec3,
    /// Rayleigh density scale height, in \[0.01, 100\] km. Default 8.
    pub rayleigh_scale_height: f32,
    /// Mie scattering at sea level, each in \[0, 10\] /km. Default 3.996e-3.
    pub mie_scattering: Vec3,
    /// Mie absorption at sea level, each in \[0, 10\] /km. Default 4.4e-4.
    pub mie_absorption: Vec3,
    /// Mie density scale height, in \[0.01, 100\] km. Default 1.2.
    pub mie_scale_height: f32,
    /// Mie anisotropy `g` of the Cornette–Shanks phase, in \[0, 0.999\]. Default 0.8.
    pub mie_g: f32,
    /// Ozone absorption at the peak, each in \[0, 10\] /km. Default (0.65, 1.881, 0.085)·1e-3.
    pub ozone_absorption: Vec3,
    /// Altitude of the ozone peak (a tent profile), in \[0, 1000\] km. Default 25.
    pub ozone_center: f32,
    /// Half width of the ozone tent, in \[0.01, 1000\] km. Default 15.
    pub ozone_width: f32,
    /// Ground albedo (Lambertian, lit by the transmitted sun), each in \[0, 1\]. Default 0.3.
    pub ground_albedo: Vec3,
}

impl Atmosphere {
    /// Earth (Hillaire 2020, table 1; Bruneton's ozone).
    pub const EARTH: Self = Self {
        planet_radius: 6360.0,
        top_radius: 6460.0,
        rayleigh_scattering: Vec3::new(5.802e-3, 13.558e-3, 33.1e-3),
        rayleigh_scale_height: 8.0,
        mie_scattering: Vec3::new(3.996e-3, 3.996e-3, 3.996e-3),
        mie_absorption: Vec3::new(4.4e-4, 4.4e-4, 4.4e-4),
        mie_scale_height: 1.2,
        mie_g: 0.8,
        ozone_absorption: Vec3::new(0.65e-3, 1.881e-3, 0.085e-3),
        ozone_center: 25.0,
        ozone_width: 15.0,
        ground_albedo: Vec3::new(0.3, 0.3, 0.3),
    };
}

impl Default for Atmosphere {
    fn default() -> Self {
        Self::EARTH
    }
}

/// A cloud layer at altitude (Atmospheric tier): a shell between `bottom` and `top` whose
/// density is the seed's coverage function of the noise at the view ray's crossing of the
/// shell's middle, `D = 1 − saturate(n·scale + bias)` (n the turbulence, channel a).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct CloudLayer {
    /// Extinction of a fully covered point in 1/km, in \[0, 1e3\]; 0 turns the layer off (no
    /// noise volume, no cloud code). Default 4.
    pub density: f32,
    /// Altitude of the layer's base above the ground, in \[0, 100\] km. Default 2.
    pub bottom: f32,
    /// Thickness, in \[0.001, 20\] km. Default 0.6.
    pub thickness: f32,
    /// Gain on the noise (the seed's scale), in \[0, 1e3\]. Default 12.
    pub scale: f32,
    /// Bias on the noise, in \[−1e3, 1e3\]. Default −0.6.
    pub bias: f32,
    /// Noise tiles per km of horizontal distance, in \[1e-5, 100\]. Default 0.05.
    pub noise_scale: f32,
    /// Sun-ward optical-depth samples from the crossing through the half shell toward the sun
    /// (0: no self-shadowing), in \[0, [`MAX_LIGHT_SAMPLES`]\]. Default 4.
    pub light_samples: u32,
    /// Distance along the ray where the horizon fade starts, km, in \[0, 1e5\]. Default 30.
    pub fade_start: f32,
    /// Distance where the clouds have faded out, km, in (fade_start, 1e5\]. Default 120.
    pub fade_end: f32,
    /// Single-scattering albedo of the cloud, in \[0, 1\]. Default 0.9.
    pub albedo: f32,
    /// Ambient term added to the sun-lit phase term (sky and multiple scattering), in \[0, 10\].
    /// Default 0.9.
    pub ambient: f32,
    /// Henyey–Greenstein anisotropy of the cloud, in \[−0.9, 0.9\]. Default 0.4.
    pub g: f32,
}

impl CloudLayer {
    /// No clouds.
    pub const NONE: Self = Self {
        density: 0.0,
        ..Self::SCATTERED
    };
    /// Scattered cumulus.
    pub const SCATTERED: Self = Self {
        density: 4.0,
        bottom: 2.0,
        thickness: 0.6,
        scale: 12.0,
        bias: -0.6,
        noise_scale: 0.05,
        light_samples: 4,
        fade_start: 30.0,
        fade_end: 120.0,
        albedo: 0.9,
        ambient: 0.9,
        g: 0.4,
    };
    /// A closed grey deck.
    pub const OVERCAST: Self = Self {
        density: 12.0,
        bottom: 1.2,
        thickness: 1.5,
        scale: 2.0,
        bias: -1.2,
        ..Self::SCATTERED
    };

    /// Whether the layer draws anything.
    pub fn enabled(&self) -> bool {
        self.density > 0.0
    }
}

/// The seed's sky (Classic tier).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct ClassicSky {
    /// Noise tiles per unit of the sky dome's horizontal position `(d.x, d.z)` (d the unit view
    /// direction), in \[0, 1e3\]. Default 1.5.
    pub tiling: f32,
    /// Gain `scale` on the sampled turbulence, in \[0, 1e4\]. Default 5.
    pub scale: f32,
    /// `bias` added after the gain, in \[−1e4, 1e4\]. Default −0.3.
    pub bias: f32,
    /// Cloud colour, each in \[0, [`COLOR_MAX`]\]. Default (1, 1, 1).
    pub cloud_color: Vec3,
    /// The background the clouds are blended over. Default [`Background::Gradient`].
    pub background: Background,
    /// Zenith colour (and the constant background), each in \[0, [`COLOR_MAX`]\]. Default
    /// (0.18, 0.35, 0.8).
    pub zenith_color: Vec3,
    /// Horizon colour, each in \[0, [`COLOR_MAX`]\]. Default (0.65, 0.78, 0.95).
    pub horizon_color: Vec3,
    /// Colour below the horizon, each in \[0, [`COLOR_MAX`]\]. Default (0.3, 0.3, 0.32).
    pub ground_color: Vec3,
}

impl ClassicSky {
    /// A blue gradient with white clouds.
    pub const DEFAULT: Self = Self {
        tiling: 1.5,
        scale: 5.0,
        bias: -0.3,
        cloud_color: Vec3::new(1.0, 1.0, 1.0),
        background: Background::Gradient,
        zenith_color: Vec3::new(0.18, 0.35, 0.8),
        horizon_color: Vec3::new(0.65, 0.78, 0.95),
        ground_color: Vec3::new(0.3, 0.3, 0.32),
    };
}

/// Wind: how the cloud noise moves (both tiers), in noise tiles per second (wrapped to the
/// tile period on the CPU in f64 with `View::phase`, so any run time keeps full precision).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Wind {
    /// Horizontal pan (x, z), each |·| ≤ 1e3 tiles/s. Default (0.004, 0.0015).
    pub velocity: Vec2,
    /// Pan along the noise's third axis (the clouds morph), |·| ≤ 1e3 tiles/s. Default 0.002.
    pub morph: f32,
}

impl Wind {
    /// A light breeze.
    pub const BREEZE: Self = Self {
        velocity: Vec2::new(0.004, 0.0015),
        morph: 0.002,
    };
}

/// Sizes of the Atmospheric tier's LUTs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct LutSizes {
    /// Transmittance LUT (μ × r), each in \[4, [`MAX_LUT_SIDE`]\]. Default 256×64.
    pub transmittance: [u32; 2],
    /// Multiple-scattering LUT side (μ_s × r), in \[4, [`MAX_LUT_SIDE`]\]. Default 32.
    pub multiscattering: u32,
    /// Sky-view LUT (azimuth × elevation), each in \[4, [`MAX_LUT_SIDE`]\]. Default 192×108.
    pub sky_view: [u32; 2],
    /// Ray-march steps per sky-view texel, in \[1, [`MAX_SKY_VIEW_STEPS`]\]. Default 32.
    pub sky_view_steps: u32,
}

impl LutSizes {
    /// Hillaire's sizes.
    pub const DEFAULT: Self = Self {
        transmittance: [256, 64],
        multiscattering: 32,
        sky_view: [192, 108],
        sky_view_steps: 32,
    };
}

/// The environment cubemap ([`crate::node::Slot::EnvironmentCubemap`]): created only when a
/// later node of the view consumes it or [`CubemapSettings::always`] asks for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct CubemapSettings {
    /// Face size in texels, in \[4, [`MAX_LUT_SIDE`]\]. Default 128.
    pub face_size: u32,
    /// Re-render every N frames (1: every frame); 0: only when the sky's settings change.
    /// Any settings change re-renders at once. In \[0, 1e6\]. Default 1.
    pub update_interval: u32,
    /// Create and update it even without a consumer (a host that samples it itself). Default
    /// false.
    pub always: bool,
}

impl CubemapSettings {
    /// 128² faces, every frame, on demand.
    pub const DEFAULT: Self = Self {
        face_size: 128,
        update_interval: 1,
        always: false,
    };
}

/// Procedural sky settings for one view (a camera component in Bevy, a view entry in
/// [`crate::Scene`]). Presets: [`Sky::CLEAR_NOON`], [`Sky::SCATTERED`] (the default),
/// [`Sky::OVERCAST`], [`Sky::SUNSET`], [`Sky::FROM_ORBIT`], [`Sky::CLASSIC`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Sky {
    /// Model. Default [`SkyTier::Atmospheric`].
    pub tier: SkyTier,
    /// The sun (both tiers read its direction; Classic draws no disk). Default [`Sun::NOON`].
    pub sun: Sun,
    /// Planet and atmosphere (Atmospheric). Default [`Atmosphere::EARTH`].
    pub atmosphere: Atmosphere,
    /// Cloud layer (Atmospheric). Default [`CloudLayer::SCATTERED`].
    pub clouds: CloudLayer,
    /// The seed's clouds and background (Classic). Default [`ClassicSky::DEFAULT`].
    pub classic: ClassicSky,
    /// Wind (both tiers). Default [`Wind::BREEZE`].
    pub wind: Wind,
    /// LUT sizes (Atmospheric). Default [`LutSizes::DEFAULT`].
    pub luts: LutSizes,
    /// The environment cubemap. Default [`CubemapSettings::DEFAULT`].
    pub cubemap: CubemapSettings,
    /// Where the clouds read noise: the shared volume (trilinear, mip 0, channel a) or ALU noise
    /// (exact; the tests). Default [`NoiseSource::Volume`].
    pub noise_source: NoiseSource,
    /// The volume asked of the scene when clouds read it. Format R8 is rejected (the clouds
    /// read the turbulence channel a). Default 128³ RGBA8.
    pub volume: NoiseVolumeDesc,
    /// Metres per world unit (the camera's altitude is `camera.y · meters_per_unit / 1000 +
    /// origin_altitude` km), in \[1e-6, 1e6\]. Default 1.
    pub meters_per_unit: f32,
    /// Altitude of the world origin above the ground in km, in \[−1e3, 1e5\]. Default 0.2.
    /// A camera below the ground is clamped to the ground (documented, not an error: the
    /// camera moves every frame and is no setting).
    pub origin_altitude: f32,
}

impl Sky {
    /// Clear sky, sun 50° high, no clouds (no noise volume).
    pub const CLEAR_NOON: Self = Self {
        tier: SkyTier::Atmospheric,
        sun: Sun::NOON,
        atmosphere: Atmosphere::EARTH,
        clouds: CloudLayer::NONE,
        classic: ClassicSky::DEFAULT,
        wind: Wind::BREEZE,
        luts: LutSizes::DEFAULT,
        cubemap: CubemapSettings::DEFAULT,
        noise_source: NoiseSource::Volume,
        volume: NoiseVolumeDesc {
            size: 128,
            format: NoiseFormat::Rgba8Unorm,
        },
        meters_per_unit: 1.0,
        origin_altitude: 0.2,
    };
    /// Scattered cumulus at 2 km. The default.
    pub const SCATTERED: Self = Self {
        clouds: CloudLayer::SCATTERED,
        ..Self::CLEAR_NOON
    };
    /// A closed deck.
    pub const OVERCAST: Self = Self {
        clouds: CloudLayer::OVERCAST,
        ..Self::CLEAR_NOON
    };
    /// The sun 2° above the horizon, clouds at 3 km lit from below in orange.
    pub const SUNSET: Self = Self {
        sun: Sun {
            direction: Vec3::new(0.0, 0.035, -1.0),
            ..Sun::NOON
        },
        clouds: CloudLayer {
            bottom: 3.0,
            bias: -0.8,
            ..CloudLayer::SCATTERED
        },
        ..Self::CLEAR_NOON
    };
    /// The camera 100 km up (above the atmosphere's top): the limb and the lit ground.
    pub const FROM_ORBIT: Self = Self {
        sun: Sun {
            direction: Vec3::new(0.0, 0.5, -0.87),
            ..Sun::NOON
        },
        origin_altitude: 100.0,
        ..Self::SCATTERED
    };
    /// The seed's sky: turbulence clouds over a gradient.
    pub const CLASSIC: Self = Self {
        tier: SkyTier::Classic,
        ..Self::CLEAR_NOON
    };

    /// Whether these settings draw clouds that read noise.
    pub fn reads_noise(&self) -> bool {
        match self.tier {
            SkyTier::Classic => true,
            SkyTier::Atmospheric => self.clouds.enabled(),
        }
    }

    /// The noise volume these settings ask of the scene (clouds with [`NoiseSource::Volume`]).
    pub fn volume_request(&self) -> Option<NoiseVolumeDesc> {
        (self.reads_noise() && self.noise_source == NoiseSource::Volume).then_some(self.volume)
    }

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        let e = "sky";
        let color = |name, v: Vec3| {
            for c in v.to_array() {
                check_range(e, name, c, 0.0, COLOR_MAX, "each component in [0, 1e4]")?;
            }
            Ok::<(), Error>(())
        };
        let s = &self.sun;
        let d = s.direction;
        if !d.is_finite() || d.length_squared() < 1e-12 {
            return Err(Error::invalid(
                e,
                "sun.direction",
                format!("{d:?}"),
                "finite, non-zero",
            ));
        }
        color("sun.illuminance", s.illuminance)?;
        check_range(
            e,
            "sun.angular_radius",
            s.angular_radius,
            1e-4,
            0.2,
            "[1e-4, 0.2] rad",
        )?;
        check_range(
            e,
            "sun.limb_darkening",
            s.limb_darkening,
            0.0,
            1.0,
            "[0, 1]",
        )?;
        let a = &self.atmosphere;
        check_range(
            e,
            "atmosphere.planet_radius",
            a.planet_radius,
            1.0,
            1e5,
            "[1, 1e5] km",
        )?;
        let top_ok = a.top_radius.is_finite()
            && a.top_radius > a.planet_radius
            && a.top_radius <= a.planet_radius + 1000.0;
        if !top_ok {
            return Err(Error::invalid(
                e,
                "atmosphere.top_radius",
                a.top_radius,
                "in (planet_radius, planet_radius + 1000] km",
            ));
        }
        for (name, v) in [
            ("atmosphere.rayleigh_scattering", a.rayleigh_scattering),
            ("atmosphere.mie_scattering", a.mie_scattering),
            ("atmosphere.mie_absorption", a.mie_absorption),
            ("atmosphere.ozone_absorption", a.ozone_absorption),
        ] {
            for c in v.to_array() {
                check_range(e, name, c, 0.0, 10.0, "each in [0, 10] /km")?;
            }
        }
        for c in a.ground_albedo.to_array() {
            check_range(e, "atmosphere.ground_albedo", c, 0.0, 1.0, "each in [0, 1]")?;
        }
        let h = "[0.01, 100] km";
        check_range(
            e,
            "atmosphere.rayleigh_scale_height",
            a.rayleigh_scale_height,
            0.01,
            100.0,
            h,
        )?;
        check_range(
            e,
            "atmosphere.mie_scale_height",
            a.mie_scale_height,
            0.01,
            100.0,
            h,
        )?;
        check_range(e, "atmosphere.mie_g", a.mie_g, 0.0, 0.999, "[0, 0.999]")?;
        check_range(
            e,
            "atmosphere.ozone_center",
            a.ozone_center,
            0.0,
            1000.0,
            "[0, 1000] km",
        )?;
        check_range(
            e,
            "atmosphere.ozone_width",
            a.ozone_width,
            0.01,
            1000.0,
            "[0.01, 1000] km",
        )?;
        let c = &self.clouds;
        check_range(e, "clouds.density", c.density, 0.0, 1e3, "[0, 1e3] /km")?;
        check_range(e, "clouds.bottom", c.bottom, 0.0, 100.0, "[0, 100] km")?;
        check_range(
            e,
            "clouds.thickness",
            c.thickness,
            1e-3,
            20.0,
            "[0.001, 20] km",
        )?;
        check_range(e, "clouds.scale", c.scale, 0.0, 1e3, "[0, 1e3]")?;
        check_range(e, "clouds.bias", c.bias, -1e3, 1e3, "[-1e3, 1e3]")?;
        check_range(
            e,
            "clouds.noise_scale",
            c.noise_scale,
            1e-5,
            100.0,
            "[1e-5, 100] /km",
        )?;
        if c.light_samples > MAX_LIGHT_SAMPLES {
            return Err(Error::invalid(
                e,
                "clouds.light_samples",
                c.light_samples,
                "[0, 64]",
            ));
        }
        check_range(
            e,
            "clouds.fade_start",
            c.fade_start,
            0.0,
            1e5,
            "[0, 1e5] km",
        )?;
        if !(c.fade_end.is_finite() && c.fade_end > c.fade_start && c.fade_end <= 1e5) {
            return Err(Error::invalid(
                e,
                "clouds.fade_end",
                c.fade_end,
                "in (fade_start, 1e5]",
            ));
        }
        check_range(e, "clouds.albedo", c.albedo, 0.0, 1.0, "[0, 1]")?;
        check_range(e, "clouds.ambient", c.ambient, 0.0, 10.0, "[0, 10]")?;
        check_range(e, "clouds.g", c.g, -0.9, 0.9, "[-0.9, 0.9]")?;
        let k = &self.classic;
        check_range(e, "classic.tiling", k.tiling, 0.0, 1e3, "[0, 1e3]")?;
        check_range(e, "classic.scale", k.scale, 0.0, 1e4, "[0, 1e4]")?;
        check_range(e, "classic.bias", k.bias, -1e4, 1e4, "[-1e4, 1e4]")?;
        color("classic.cloud_color", k.cloud_color)?;
        color("classic.zenith_color", k.zenith_color)?;
        color("classic.horizon_color", k.horizon_color)?;
        color("classic.ground_color", k.ground_color)?;
        let w = &self.wind;
        for v in [w.velocity.x, w.velocity.y, w.morph] {
            check_range(e, "wind", v, -1e3, 1e3, "each |·| <= 1e3 tiles/s")?;
        }
        let side = |name, v: u32| {
            if (4..=MAX_LUT_SIDE).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(e, name, v, "in [4, 1024]"))
            }
        };
        let l = &self.luts;
        side("luts.transmittance", l.transmittance[0])?;
        side("luts.transmittance", l.transmittance[1])?;
        side("luts.multiscattering", l.multiscattering)?;
        side("luts.sky_view", l.sky_view[0])?;
        side("luts.sky_view", l.sky_view[1])?;
        if !(1..=MAX_SKY_VIEW_STEPS).contains(&l.sky_view_steps) {
            return Err(Error::invalid(
                e,
                "luts.sky_view_steps",
                l.sky_view_steps,
                "[1, 512]",
            ));
        }
        side("cubemap.face_size", self.cubemap.face_size)?;
        if self.cubemap.update_interval > 1_000_000 {
            let v = self.cubemap.update_interval;
            return Err(Error::invalid(e, "cubemap.update_interval", v, "[0, 1e6]"));
        }
        if self.volume_request().is_some() {
            self.volume.validate()?;
            if self.volume.format == NoiseFormat::R8Unorm {
                return Err(Error::invalid(
                    e,
                    "volume.format",
                    "R8Unorm",
                    "the clouds read the turbulence channel a: Rgba8Unorm or Rgba16Float",
                ));
            }
        }
        check_range(
            e,
            "meters_per_unit",
            self.meters_per_unit,
            1e-6,
            1e6,
            "[1e-6, 1e6]",
        )?;
        check_range(
            e,
            "origin_altitude",
            self.origin_altitude,
            -1e3,
            1e5,
            "[-1e3, 1e5] km",
        )?;
        Ok(())
    }
}

impl Default for Sky {
    fn default() -> Self {
        Self::SCATTERED
    }
}

/// [`CloudLayer::SCATTERED`], the layer of the default sky.
impl Default for CloudLayer {
    fn default() -> Self {
        Self::SCATTERED
    }
}

/// [`ClassicSky::DEFAULT`].
impl Default for ClassicSky {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// [`Wind::BREEZE`], the wind of the default sky.
impl Default for Wind {
    fn default() -> Self {
        Self::BREEZE
    }
}

/// [`LutSizes::DEFAULT`].
impl Default for LutSizes {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// [`CubemapSettings::DEFAULT`].
impl Default for CubemapSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}
