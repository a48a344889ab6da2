//! Public parameters of the water effect: the per-view [`Water`] settings (tier, colours, the
//! seed's `b` and `f`, wind, spectrum, cascades, foam), the [`WaterPlane`] component, presets
//! and validation.

use bevy_ecs::component::Component;
use glam::{Vec2, Vec3};

use crate::error::{check_range, Error, Result};
use crate::noise::{NoiseFormat, NoiseSource, NoiseVolumeDesc};

/// Most water planes one node draws (they live in the parameter uniform).
pub const MAX_PLANES: usize = 16;
/// Largest accepted colour component (linear HDR).
pub const COLOR_MAX: f32 = 1e4;
/// Largest accepted |coordinate| of a plane centre and largest half extent (world units).
pub const POSITION_MAX: f32 = 1e9;
/// Most FFT cascades of the Ocean tier.
pub const MAX_CASCADES: usize = 3;
/// Smallest and largest FFT size (texels per side of a cascade; a power of two).
pub const FFT_SIZE_RANGE: (u32, u32) = (16, 512);
/// Largest accepted wind speed (m/s).
pub const WIND_MAX: f32 = 100.0;
/// Largest accepted march steps of the Ocean tier.
pub const MAX_STEPS: u32 = 256;

/// Which model the water node evaluates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum WaterTier {
    /// The seed, exactly: a flat plane whose normal comes from two noise lookups, the reflection
    /// of the environment mixed with the water colour by `saturate(b + (1 − V·N)^f)`.
    Classic,
    /// An FFT ocean (Tessendorf): a wind-driven spectrum, 1–3 cascades of GPU FFTs (height,
    /// choppy displacement, derivatives), Jacobian foam, Schlick Fresnel, sun glint,
    /// shallow-water colour from the host depth, crest subsurface tint. Default.
    #[default]
    Ocean,
}

impl WaterTier {
    /// Short lowercase name (`classic`, `ocean`), used in pass labels and reports.
    pub fn name(self) -> &'static str {
        match self {
            WaterTier::Classic => "classic",
            WaterTier::Ocean => "ocean",
        }
    }
}

/// The directional wave spectrum of the Ocean tier.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Spectrum {
    /// Phillips (Tessendorf 2001): `P(k) = A e^{−1/(k L_w)²} / k⁴ · cos²θ`, `L_w = U²/g`,
    /// with `A` = [`Water::amplitude`].
    Phillips,
    /// JONSWAP (Hasselmann et al. 1973) from wind speed `U` and fetch `F`:
    /// `S(ω) = α g²/ω⁵ · e^{−5/4 (ω_p/ω)⁴} · γ^r`, `α = 0.076 (U²/(F g))^0.22`,
    /// `ω_p = 22 (g²/(U F))^{1/3}`, `γ = 3.3`, `r = e^{−(ω−ω_p)²/(2σ²ω_p²)}`, `σ = 0.07 / 0.09`,
    /// spread by `(2/π) cos²θ` over the half plane downwind; [`Water::amplitude`] scales it.
    /// Default.
    #[default]
    Jonswap,
}

/// Foam from the Jacobian of the choppy displacement (Ocean tier): where the surface folds
/// (`J < threshold`), foam `saturate((threshold − J)·amount)` is added to the foam of the last
/// frame, which decays as `e^{−decay·Δt}`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Foam {
    /// Foam colour (linear HDR), each component in \[0, [`COLOR_MAX`]\]. Default (0.9, 0.92, 0.95).
    pub color: Vec3,
    /// Jacobian below which foam forms, in \[−10, 10\]. Default 0.6 (1 is an undeformed surface,
    /// 0 a fold).
    pub threshold: f32,
    /// Foam per unit of `threshold − J`, in \[0, 1e3\]. Default 2. 0 turns foam off.
    pub amount: f32,
    /// Decay rate per second, in \[0, 1e3\]. Default 0.8 (foam halves in 0.9 s).
    pub decay: f32,
}

impl Foam {
    /// The default foam.
    pub const DEFAULT: Self = Self {
        color: Vec3::new(0.9, 0.92, 0.95),
        threshold: 0.6,
        amount: 2.0,
        decay: 0.8,
    };
}

impl Default for Foam {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A horizontal water plane: a rectangle at height `center.y`, `size` wide along x and z. Planes
/// are entities with this component; the scene gathers them (at most [`MAX_PLANES`]). With
/// feature `bevy` an entity's `GlobalTransform` moves the centre and scales the size (x, z);
/// rotation is ignored (water planes stay horizontal).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct WaterPlane {
    /// Centre in world space; y is the water height. Each |coordinate| ≤ [`POSITION_MAX`].
    /// Default origin.
    pub center: Vec3,
    /// Full extent along x and z (world units), each in \[0, 2·[`POSITION_MAX`]\]. Default
    /// (1000, 1000).
    pub size: Vec2,
}

impl WaterPlane {
    /// A `1000 × 1000` plane at the origin.
    pub const DEFAULT: Self = Self {
        center: Vec3::ZERO,
        size: Vec2::new(1000.0, 1000.0),
    };

    /// A plane of `size` centred at `center`.
    pub const fn new(center: Vec3, size: Vec2) -> Self {
        Self { center, size }
    }

    /// Checks centre and size.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for (n, v) in [
            ("plane.center.x", self.center.x),
            ("plane.center.y", self.center.y),
            ("plane.center.z", self.center.z),
        ] {
            check_range(
                "water",
                n,
                v,
                -POSITION_MAX,
                POSITION_MAX,
                "finite, |x| <= 1e9",
            )?;
        }
        for (n, v) in [("plane.size.x", self.size.x), ("plane.size.y", self.size.y)] {
            check_range(
                "water",
                n,
                v,
                0.0,
                2.0 * POSITION_MAX,
                "finite, in [0, 2e9]",
            )?;
        }
        Ok(())
    }
}

impl Default for WaterPlane {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Water settings of one view (a component on the camera entity, like [`crate::effects::fog::Fog`]).
///
/// The seed's names: `w_color` = [`Water::water_color`], `r_color` = the environment in the
/// reflected direction (the [`crate::node::Slot::EnvironmentCubemap`] when the frame has one,
/// else [`Water::sky_color`]), `b` = [`Water::b`], `f` = [`Water::f`]. Formulas in the module
/// docs of [`crate::effects::water`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Water {
    /// Model. Default [`WaterTier::Ocean`].
    pub tier: WaterTier,
    /// Water colour `w_color` (Classic) / deep-water colour (Ocean), linear, each component in
    /// \[0, [`COLOR_MAX`]\]. Default (0.01, 0.05, 0.08).
    pub water_color: Vec3,
    /// The environment when the frame has no cubemap
    /// ([`crate::node::FrameTargets::environment`] is `None`): a constant sky colour, each
    /// component in \[0, [`COLOR_MAX`]\]. Default (0.45, 0.6, 0.8).
    pub sky_color: Vec3,
    /// The seed's bias `b` of the reflection factor, in \[−1e3, 1e3\]. Default 0.05.
    pub b: f32,
    /// The seed's exponent `f` of `(1 − V·N)`, in \[0, 1e6\] (`f = 0` gives factor
    /// `saturate(b + 1)`). Default 4.
    pub f: f32,
    /// Scale of the normal's horizontal components, in \[0, 1e4\]. Classic: the noise minus 0.5
    /// (in \[−0.5, 0.5\]) times this; when they exceed a unit vector (`x² + z² > 1`) the vertical
    /// component is 0 (`√max(0, 1 − x² − z²)`) and the normal is renormalised. Ocean: the
    /// slopes are multiplied by it (1 = the physical slope). Default 1 ([`Water::CLASSIC`]: 0.5,
    /// [`Water::POOL`]: 0.25).
    pub normal_scale: f32,
    /// Wind (and Classic wave) direction in the xz plane, normalised on use; not both 0.
    /// Each |component| ≤ 1e3. Default (1, 0) (+x, the seed's direction).
    pub wind_direction: Vec2,
    /// Classic: noise tiles per world unit, in \[1e-6, 1e3\]. Default 0.05.
    pub noise_scale: f32,
    /// Classic: how fast the noise slides along [`Water::wind_direction`], in tiles per second,
    /// |x| ≤ 1e3. Default 0.02.
    pub wave_speed: f32,
    /// Classic: how fast the noise slides along its third axis (the waves morph), tiles per
    /// second, |x| ≤ 1e3. Default 0.01.
    pub morph_speed: f32,
    /// Classic: where the noise comes from. Default [`NoiseSource::Volume`].
    pub noise_source: NoiseSource,
    /// Classic: the noise volume it asks of the scene (channel r is read). Default 128³ R8.
    pub volume: NoiseVolumeDesc,
    /// Ocean: the spectrum. Default [`Spectrum::Jonswap`].
    pub spectrum: Spectrum,
    /// Ocean: wind speed `U` at 10 m (m/s), in \[0, [`WIND_MAX`]\]. 0 is a flat sea (an empty
    /// spectrum). Default 8.
    pub wind_speed: f32,
    /// Ocean: fetch `F` (m, JONSWAP), in \[1, 1e7\]. Default 1e5 (100 km).
    pub fetch: f32,
    /// Ocean: spectrum amplitude factor, in \[0, 1e3\] (Phillips: `A`; JONSWAP: a multiplier
    /// of `S`). Default 1.
    pub amplitude: f32,
    /// Ocean: number of FFT cascades, in \[1, [`MAX_CASCADES`]\]. Default 3.
    pub cascades: u32,
    /// Ocean: FFT size of every cascade (a power of two in [`FFT_SIZE_RANGE`]). Default 128.
    pub fft_size: u32,
    /// Ocean: side of each cascade's periodic patch (m), each in \[0.1, 1e5\]; only the first
    /// [`Water::cascades`] are used. Each cascade keeps the wave numbers its patch resolves
    /// below the previous cascade's Nyquist band (`k > π n / L_prev` are left to the finer one)
    /// so waves are not counted twice. Default (250, 37, 5.3).
    pub patch_sizes: [f32; 3],
    /// Ocean: choppiness λ of the horizontal displacement, in \[0, 10\]. Default 1.
    pub choppiness: f32,
    /// Ocean: period (s) that the dispersion is quantised to (`ω` rounded down to a multiple
    /// of `2π/T`), so the sea repeats after `T` and the phases are wrapped in f64 on the CPU;
    /// in \[1, 1e5\]. Default 600.
    pub loop_period: f32,
    /// Ocean: seed of the spectrum's Gaussian amplitudes. Default 1.
    pub seed: u32,
    /// Ocean: foam. Default [`Foam::DEFAULT`].
    pub foam: Foam,
    /// Ocean: direction towards the sun (normalised on use; not 0), each |component| ≤ 1e3.
    /// Default (0.3, 0.35, −1).
    pub sun_direction: Vec3,
    /// Ocean: sun colour × intensity of the glint, each component in \[0, [`COLOR_MAX`]\].
    /// Default (8, 7, 6).
    pub sun_color: Vec3,
    /// Ocean: glint exponent (Blinn–Phong), in \[1, 1e5\]. Default 400.
    pub glint_power: f32,
    /// Ocean: shallow-water colour seen through a thin layer, each in \[0, [`COLOR_MAX`]\].
    /// Default (0.05, 0.25, 0.25).
    pub shallow_color: Vec3,
    /// Ocean: absorption per metre of water behind the surface (rgb), each in \[0, 1e3\];
    /// the host colour behind is seen with transmittance `e^{−absorption·d}`. Default
    /// (0.45, 0.09, 0.06).
    pub absorption: Vec3,
    /// Ocean: subsurface tint added on wave crests, each in \[0, [`COLOR_MAX`]\]. Default
    /// (0.02, 0.09, 0.07).
    pub subsurface_color: Vec3,
    /// Ocean: height-field march steps through the wave slab, in \[1, [`MAX_STEPS`]\]. Default 16.
    pub steps: u32,
    /// Longest ray (world units) for sky pixels and the farthest water drawn, in \[1e-3, 1e8\].
    /// Default 1e4.
    pub max_distance: f32,
}

impl Water {
    /// A calm ocean: JONSWAP, 8 m/s, 100 km fetch, 3 cascades of 128². The default.
    pub const CALM_SEA: Self = Self {
        tier: WaterTier::Ocean,
        water_color: Vec3::new(0.01, 0.05, 0.08),
        sky_color: Vec3::new(0.45, 0.6, 0.8),
        b: 0.05,
        f: 4.0,
        normal_scale: 1.0,
        wind_direction: Vec2::new(1.0, 0.0),
        noise_scale: 0.05,
        wave_speed: 0.02,
        morph_speed: 0.01,
        noise_source: NoiseSource::Volume,
        volume: NoiseVolumeDesc {
            size: 128,
            format: NoiseFormat::R8Unorm,
        },
        spectrum: Spectrum::Jonswap,
        wind_speed: 8.0,
        fetch: 1e5,
        amplitude: 1.0,
        cascades: 3,
        fft_size: 128,
        patch_sizes: [250.0, 37.0, 5.3],
        choppiness: 1.0,
        loop_period: 600.0,
        seed: 1,
        foam: Foam::DEFAULT,
        sun_direction: Vec3::new(0.3, 0.35, -1.0),
        sun_color: Vec3::new(8.0, 7.0, 6.0),
        glint_power: 400.0,
        shallow_color: Vec3::new(0.05, 0.25, 0.25),
        absorption: Vec3::new(0.45, 0.09, 0.06),
        subsurface_color: Vec3::new(0.02, 0.09, 0.07),
        steps: 16,
        max_distance: 1e4,
    };
    /// The seed's technique, exactly (a silent ocean of noise normals).
    pub const CLASSIC: Self = Self {
        tier: WaterTier::Classic,
        normal_scale: 0.5,
        ..Self::CALM_SEA
    };
    /// An indoor pool: Classic, small fast ripples, a light blue-green.
    pub const POOL: Self = Self {
        tier: WaterTier::Classic,
        water_color: Vec3::new(0.05, 0.25, 0.3),
        normal_scale: 0.25,
        noise_scale: 0.4,
        wave_speed: 0.05,
        morph_speed: 0.05,
        b: 0.02,
        f: 5.0,
        ..Self::CALM_SEA
    };
    /// A choppy sea: 15 m/s, strong choppiness, more foam.
    pub const CHOPPY: Self = Self {
        wind_speed: 15.0,
        fetch: 3e5,
        choppiness: 1.6,
        foam: Foam {
            amount: 3.0,
            ..Foam::DEFAULT
        },
        ..Self::CALM_SEA
    };
    /// A storm: 28 m/s, large patches, heavy foam.
    pub const STORM: Self = Self {
        wind_speed: 28.0,
        fetch: 1e6,
        patch_sizes: [900.0, 120.0, 16.0],
        choppiness: 1.8,
        foam: Foam {
            threshold: 0.8,
            amount: 4.0,
            decay: 0.4,
            ..Foam::DEFAULT
        },
        water_color: Vec3::new(0.01, 0.03, 0.04),
        ..Self::CALM_SEA
    };

    /// The noise volume this water reads: `Some` only for [`WaterTier::Classic`] with
    /// [`NoiseSource::Volume`].
    pub fn volume_request(&self) -> Option<NoiseVolumeDesc> {
        (self.tier == WaterTier::Classic && self.noise_source == NoiseSource::Volume)
            .then_some(self.volume)
    }

    /// Checks every field (those of the other tier too, so switching tiers cannot fail later).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        let color = |name, v: Vec3| {
            for c in v.to_array() {
                check_range("water", name, c, 0.0, COLOR_MAX, "finite, in [0, 1e4]")?;
            }
            Ok::<(), Error>(())
        };
        color("water_color", self.water_color)?;
        color("sky_color", self.sky_color)?;
        color("sun_color", self.sun_color)?;
        color("shallow_color", self.shallow_color)?;
        color("subsurface_color", self.subsurface_color)?;
        color("foam.color", self.foam.color)?;
        check_range("water", "b", self.b, -1e3, 1e3, "finite, in [-1e3, 1e3]")?;
        check_range("water", "f", self.f, 0.0, 1e6, "finite, in [0, 1e6]")?;
        let r = "finite, in [0, 1e4]";
        check_range("water", "normal_scale", self.normal_scale, 0.0, 1e4, r)?;
        let w = self.wind_direction;
        for c in w.to_array() {
            check_range(
                "water",
                "wind_direction",
                c,
                -1e3,
                1e3,
                "finite, |x| <= 1e3",
            )?;
        }
        if w.length_squared() < 1e-12 {
            return Err(Error::invalid(
                "water",
                "wind_direction",
                format!("{w:?}"),
                "must not be zero",
            ));
        }
        let r = "finite, in [1e-6, 1e3]";
        check_range("water", "noise_scale", self.noise_scale, 1e-6, 1e3, r)?;
        let r = "finite, |x| <= 1e3";
        check_range("water", "wave_speed", self.wave_speed, -1e3, 1e3, r)?;
        check_range("water", "morph_speed", self.morph_speed, -1e3, 1e3, r)?;
        if let Some(v) = self.volume_request() {
            v.validate()?;
        }
        let r = "finite, in [0, 100] m/s";
        check_range("water", "wind_speed", self.wind_speed, 0.0, WIND_MAX, r)?;
        check_range(
            "water",
            "fetch",
            self.fetch,
            1.0,
            1e7,
            "finite, in [1, 1e7] m",
        )?;
        let r = "finite, in [0, 1e3]";
        check_range("water", "amplitude", self.amplitude, 0.0, 1e3, r)?;
        if !(1..=MAX_CASCADES as u32).contains(&self.cascades) {
            return Err(Error::invalid(
                "water",
                "cascades",
                self.cascades,
                "in [1, 3]",
            ));
        }
        let (lo, hi) = FFT_SIZE_RANGE;
        if !(lo..=hi).contains(&self.fft_size) || !self.fft_size.is_power_of_two() {
            return Err(Error::invalid(
                "water",
                "fft_size",
                self.fft_size,
                "a power of two in [16, 512]",
            ));
        }
        for l in self.patch_sizes {
            check_range(
                "water",
                "patch_sizes",
                l,
                0.1,
                1e5,
                "finite, in [0.1, 1e5] m",
            )?;
        }
        let r = "finite, in [0, 10]";
        check_range("water", "choppiness", self.choppiness, 0.0, 10.0, r)?;
        let r = "finite, in [1, 1e5] s";
        check_range("water", "loop_period", self.loop_period, 1.0, 1e5, r)?;
        let r = "finite, in [-10, 10]";
        check_range(
            "water",
            "foam.threshold",
            self.foam.threshold,
            -10.0,
            10.0,
            r,
        )?;
        let r = "finite, in [0, 1e3]";
        check_range("water", "foam.amount", self.foam.amount, 0.0, 1e3, r)?;
        check_range("water", "foam.decay", self.foam.decay, 0.0, 1e3, r)?;
        let s = self.sun_direction;
        for c in s.to_array() {
            check_range("water", "sun_direction", c, -1e3, 1e3, "finite, |x| <= 1e3")?;
        }
        if s.length_squared() < 1e-12 {
            return Err(Error::invalid(
                "water",
                "sun_direction",
                format!("{s:?}"),
                "must not be zero",
            ));
        }
        let r = "finite, in [1, 1e5]";
        check_range("water", "glint_power", self.glint_power, 1.0, 1e5, r)?;
        for c in self.absorption.to_array() {
            check_range("water", "absorption", c, 0.0, 1e3, "finite, in [0, 1e3]")?;
        }
        if !(1..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::invalid("water", "steps", self.steps, "in [1, 256]"));
        }
        let r = "finite, in [1e-3, 1e8]";
        check_range("water", "max_distance", self.max_distance, 1e-3, 1e8, r)
    }
}

impl Default for Water {
    fn default() -> Self {
        Self::CALM_SEA
    }
}

/// Checks a plane list: at most [`MAX_PLANES`] planes, each valid.
///
/// # Errors
/// [`Error::InvalidParameter`] for too many planes or the first invalid plane.
pub fn validate_planes(planes: &[WaterPlane]) -> Result<()> {
    if planes.len() > MAX_PLANES {
        return Err(Error::invalid(
            "water",
            "planes",
            planes.len(),
            "at most 16 planes",
        ));
    }
    planes.iter().try_for_each(WaterPlane::validate)
}
