//! Public parameters of the sky effect: the per-view [`Sky`] settings, its presets and
//! validation. Its parts (sun, atmosphere, cloud layer, the seed's Classic clouds, wind, LUT
//! sizes, the environment cubemap) are in `params.rs`, re-exported here.

use bevy_ecs::component::Component;
use glam::Vec3;

use crate::error::{check_range, Error, Result};
use crate::noise::{NoiseFormat, NoiseSource, NoiseVolumeDesc};

pub use super::params::{Atmosphere, ClassicSky, CloudLayer, CubemapSettings, LutSizes, Sun, Wind};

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
