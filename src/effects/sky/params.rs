//! The parameter groups of [`super::Sky`]: the sun, the atmosphere, the cloud layer, the seed's
//! Classic clouds, the wind, the LUT sizes and the environment cubemap, each with its presets
//! and validation.

use glam::{Vec2, Vec3};

use super::settings::Background;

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
    /// scales with it), each in \[0, [`COLOR_MAX`](super::settings::COLOR_MAX)\]. Default (10, 10, 10).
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
    /// (0: no self-shadowing), in \[0, [`MAX_LIGHT_SAMPLES`](super::settings::MAX_LIGHT_SAMPLES)\]. Default 4.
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
    /// Cloud colour, each in \[0, [`COLOR_MAX`](super::settings::COLOR_MAX)\]. Default (1, 1, 1).
    pub cloud_color: Vec3,
    /// The background the clouds are blended over. Default [`Background::Gradient`].
    pub background: Background,
    /// Zenith colour (and the constant background), each in \[0, [`COLOR_MAX`](super::settings::COLOR_MAX)\]. Default
    /// (0.18, 0.35, 0.8).
    pub zenith_color: Vec3,
    /// Horizon colour, each in \[0, [`COLOR_MAX`](super::settings::COLOR_MAX)\]. Default (0.65, 0.78, 0.95).
    pub horizon_color: Vec3,
    /// Colour below the horizon, each in \[0, [`COLOR_MAX`](super::settings::COLOR_MAX)\]. Default (0.3, 0.3, 0.32).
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
    /// Transmittance LUT (μ × r), each in \[4, [`MAX_LUT_SIDE`](super::settings::MAX_LUT_SIDE)\]. Default 256×64.
    pub transmittance: [u32; 2],
    /// Multiple-scattering LUT side (μ_s × r), in \[4, [`MAX_LUT_SIDE`](super::settings::MAX_LUT_SIDE)\]. Default 32.
    pub multiscattering: u32,
    /// Sky-view LUT (azimuth × elevation), each in \[4, [`MAX_LUT_SIDE`](super::settings::MAX_LUT_SIDE)\]. Default 192×108.
    pub sky_view: [u32; 2],
    /// Ray-march steps per sky-view texel, in \[1, [`MAX_SKY_VIEW_STEPS`](super::settings::MAX_SKY_VIEW_STEPS)\]. Default 32.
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
    /// Face size in texels, in \[4, [`MAX_LUT_SIDE`](super::settings::MAX_LUT_SIDE)\]. Default 128.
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
