//! Public parameters of the fog effect: the per-view [`Fog`] settings, the [`FogLight`]
//! component and its [`Attenuation`], with presets and validation.

use bevy_ecs::component::Component;
use glam::Vec3;

use crate::error::{check_range, Error, Result};
use crate::noise::{NoiseSource, NoiseVolumeDesc};

/// Most lights one fog node accepts (they live in a storage buffer, so this is a validation
/// limit, not a binding limit).
pub const MAX_LIGHTS: usize = 1024;
/// Smallest accepted constant attenuation `c` (the seed's `a = 1/(c + q·d²)` is then at most
/// 10⁶). `c = 0` would make `a` infinite at the light and is rejected.
pub const C_MIN: f32 = 1e-6;
/// Largest accepted `c` and `q`.
pub const ATTENUATION_MAX: f32 = 1e8;
/// Largest accepted light or mist color component (linear HDR).
pub const COLOR_MAX: f32 = 1e4;
/// Largest accepted |coordinate| of a light position (world units).
pub const POSITION_MAX: f32 = 1e9;
/// Largest accepted march step count.
pub const MAX_STEPS: u32 = 4096;

/// Which model the fog node evaluates. All three share the lights and the mist color.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FogTier {
    /// The seed, exactly: one closest point per light with `t` clamped to \[0, 1\],
    /// `a = 1/(c + q·d²)`; see the module docs for how several lights combine.
    Classic,
    /// The exact integral of `1/(c + q·r²)` along the camera → fragment segment (closed form,
    /// an arctangent), used as the optical depth of an emission–absorption mist. Default.
    #[default]
    Integrated,
    /// The same mist modulated by a heterogeneous noise density, ray-marched with `steps`
    /// steps; reads the shared noise volume (or ALU noise).
    Marched,
}

impl FogTier {
    /// Short lowercase name (`classic`, `integrated`, `marched`), used in pass labels and reports.
    pub fn name(self) -> &'static str {
        match self {
            FogTier::Classic => "classic",
            FogTier::Integrated => "integrated",
            FogTier::Marched => "marched",
        }
    }
}

/// At which resolution [`FogTier::Marched`] marches its rays (the other tiers ignore it: their
/// closed forms cost one evaluation per pixel either way).
///
/// Valid values: the two variants. Default [`MarchResolution::Half`]. Non-exhaustive: coarser
/// resolutions (e.g. quarter) may be added.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MarchResolution {
    /// One ray per pixel, composited in the same pass (the exact per-pixel march).
    Full,
    /// One ray per 2×2 pixel block (⌈w/2⌉ × ⌈h/2⌉ rays, a quarter of the cost of the march),
    /// then a full-resolution depth-aware (joint bilateral) upsample that composites
    /// `out = f·T + S`. Each block's ray runs through the block's centre (where the upsample's
    /// bilinear weights place the sample) to the depth of one of its pixels, picked by a
    /// checkerboard over the blocks: even blocks (`bx + by` even) take their farthest pixel,
    /// odd blocks their nearest, so on both sides of a depth edge every full-resolution pixel
    /// finds a sample of its own surface among its 4 nearest half-resolution samples (always
    /// the farthest would lose thin foreground objects; always the nearest, thin gaps). The
    /// upsample weighs those 4 samples bilinearly times `max(0, 1 − |L_i − L|/(tol·L))` (`L`
    /// the pixel's segment length, `L_i` the sample's, `tol` =
    /// [`UPSAMPLE_DEPTH_TOLERANCE`]); when every weight vanishes it takes the sample of the
    /// nearest length. Its error against the full-resolution march is in the bench rows
    /// `marched_resolution_l<n>`.
    #[default]
    Half,
}

impl MarchResolution {
    /// Pixels per march ray along each axis: 1 (Full) or 2 (Half).
    pub fn divisor(self) -> u32 {
        match self {
            MarchResolution::Full => 1,
            MarchResolution::Half => 2,
        }
    }

    /// Short lowercase name (`full`, `half`), used in bench rows and reports.
    pub fn name(self) -> &'static str {
        match self {
            MarchResolution::Full => "full",
            MarchResolution::Half => "half",
        }
    }
}

/// Relative segment-length tolerance of the [`MarchResolution::Half`] upsample: a
/// half-resolution sample whose segment length differs from the pixel's by `tol·L` or more gets
/// weight 0 (the weight falls linearly from 1 at equal lengths). 0.2 was chosen from 0.05 …
/// 0.5 on the synthetic street, a depth-edge scene and smooth ground (f64 models at 96×64 and
/// 384×256): the smallest error on the depth edges at 384×256 and within 25 % of the best
/// tolerance everywhere else; a plain bilinear upsample had 1.6× (96×64) to 4.6× (384×256)
/// its error on the street.
pub const UPSAMPLE_DEPTH_TOLERANCE: f32 = 0.2;

/// The seed's attenuation `a = 1/(c + q·d²)` of one light volume.
///
/// "A `c` of 1 would result in a lighting that completely takes over the scene for the line
/// passing through the light and would result in a thick fog. A `c` of maybe 2 or so would
/// result in a gentle mist. ... A low `q` results in a larger light volume and a high `q` in
/// just a small corona close to the light." `q` is in 1/world-unit².
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Attenuation {
    /// Constant term, in \[[`C_MIN`], [`ATTENUATION_MAX`]\]. Default 2 (gentle mist).
    pub c: f32,
    /// Quadratic term (1/world-unit²), in \[0, [`ATTENUATION_MAX`]\]. `q = 0` is a light volume
    /// filling all space with `a = 1/c`. Default 2.
    pub q: f32,
}

impl Attenuation {
    /// `c = 2`, `q = 2`: a gentle mist, `a` halves one world unit from the light. The default.
    pub const MIST: Self = Self { c: 2.0, q: 2.0 };
    /// `c = 1`, `q = 2`: thick fog: the light takes over the line through it (`a = 1`).
    pub const THICK: Self = Self { c: 1.0, q: 2.0 };
    /// `c = 2`, `q = 16`: a small corona close to the light.
    pub const CORONA: Self = Self { c: 2.0, q: 16.0 };
    /// `c = 2`, `q = 0.2`: a wide glow (lava, fires), `a` halves 3 units away.
    pub const WIDE: Self = Self { c: 2.0, q: 0.2 };

    /// Checks both terms.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `c` or `q`.
    pub fn validate(&self) -> Result<()> {
        check_range(
            "fog",
            "attenuation.c",
            self.c,
            C_MIN,
            ATTENUATION_MAX,
            "finite, in [1e-6, 1e8] (c = 0 makes a = 1/(c + q d^2) infinite at the light)",
        )?;
        check_range(
            "fog",
            "attenuation.q",
            self.q,
            0.0,
            ATTENUATION_MAX,
            "finite, in [0, 1e8]",
        )
    }
}

impl Default for Attenuation {
    fn default() -> Self {
        Self::MIST
    }
}

/// A point light lighting the mist. Lights are entities with this component; the scene builder
/// collects them (at most [`MAX_LIGHTS`]) into the node's storage buffer.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct FogLight {
    /// World position; finite, each |coordinate| ≤ [`POSITION_MAX`]. Default origin.
    ///
    /// Precision: the position is f32, so the light sits where the f32 value puts it: within
    /// 2⁻²⁴·|x| of the intended coordinate x (half an ulp), i.e. ≤ 0.004 units at 1e5 and
    /// ≤ 0.031 at 1e6 (≤ 32 at [`POSITION_MAX`]). Nothing is lost after that: the node
    /// subtracts the f64 camera position ([`crate::View::camera_position`]) in f64 and uploads
    /// the camera-relative position, so a light does not jitter as the camera moves and a
    /// scene at 1e6 renders as the same scene at the origin up to that placement (tested:
    /// `huge_world_matches_the_same_scene_at_the_origin`). Against a light volume of radius
    /// `1/√q` (0.7 units for [`Attenuation::MIST`]) that is ≤ 4.4 % per coordinate at 1e6;
    /// farther out, keep lights in a floating origin near the camera.
    pub position: Vec3,
    /// Linear HDR color `l_col`, each component in \[0, [`COLOR_MAX`]\]. Default (1, 1, 1).
    pub color: Vec3,
    /// The light's own attenuation. Default [`Attenuation::MIST`].
    pub attenuation: Attenuation,
}

impl FogLight {
    /// A gray-white street light in mist (the seed's "chilly night"), at the origin.
    pub const STREET_LIGHT: Self = Self {
        position: Vec3::ZERO,
        color: Vec3::new(0.9, 0.95, 1.0),
        attenuation: Attenuation::MIST,
    };
    /// A red-orange wide glow (the seed's "hot burning lava"), at the origin.
    pub const LAVA: Self = Self {
        position: Vec3::ZERO,
        color: Vec3::new(2.0, 0.55, 0.1),
        attenuation: Attenuation::WIDE,
    };

    /// The same light at `position`.
    pub const fn at(self, position: Vec3) -> Self {
        Self { position, ..self }
    }

    /// Checks position, color and attenuation.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("light.position.x", self.position.x),
            ("light.position.y", self.position.y),
            ("light.position.z", self.position.z),
        ] {
            check_range(
                "fog",
                name,
                v,
                -POSITION_MAX,
                POSITION_MAX,
                "finite, |x| <= 1e9",
            )?;
        }
        for (name, v) in [
            ("light.color.r", self.color.x),
            ("light.color.g", self.color.y),
            ("light.color.b", self.color.z),
        ] {
            check_range("fog", name, v, 0.0, COLOR_MAX, "finite, in [0, 1e4]")?;
        }
        self.attenuation.validate()
    }
}

impl Default for FogLight {
    fn default() -> Self {
        Self {
            position: Vec3::ZERO,
            color: Vec3::ONE,
            attenuation: Attenuation::MIST,
        }
    }
}

/// Fog settings of one view.
///
/// A `bevy_ecs` component on the view (camera) entity: every `Fog` in the world builds one
/// [`super::FogNode`]. (Not a resource: in bevy_ecs 0.20 a resource is a component that only
/// one entity may hold, which would silently drop the fog of a second camera.)
///
/// # Zero lights, alpha
/// The mist only exists around lights: with no [`FogLight`] every tier draws the input image
/// unchanged except for sanitizing (each channel NaN → 0, clamped to `[0, 65504]`). Alpha is
/// never fogged: the host's alpha passes through, sanitized the same way.
///
/// The seed's names: `f_col` is the fragment color (the host's HDR color at the pixel), `m_col`
/// is [`Fog::mist_color`], `l_col` is [`FogLight::color`]. How the tiers use them is in the
/// module docs of [`crate::effects::fog`].
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
pub struct Fog {
    /// Model. Default [`FogTier::Integrated`].
    pub tier: FogTier,
    /// Mist color `m_col` (linear), each component in \[0, [`COLOR_MAX`]\]. Default
    /// (0.85, 0.88, 0.92), a gray-white mist.
    pub mist_color: Vec3,
    /// Optical density σ of the mist per world unit (Integrated, Marched): the optical depth of
    /// light `i` is `σ·∫ 1/(c + q·r²) dx` along the segment. In \[0, 1000\]. Default 0.3 (a long
    /// ray through an [`Attenuation::MIST`] light then gets optical depth σπ/√(qc) ≈ 0.47).
    /// Classic ignores it (the seed's `a` is dimensionless).
    pub density: f32,
    /// Length of rays for sky pixels (depth at infinity, non-finite reconstruction) and the
    /// largest segment length for any pixel (world units), in \[1e-3, 1e7\]. Default 500.
    pub max_distance: f32,
    /// March steps (Marched), in \[1, [`MAX_STEPS`]\]. Default 32.
    pub steps: u32,
    /// Jittered march start (Marched): sample `j` sits at `(j + ξ)/steps` of the segment with
    /// `ξ` a per-pixel PCG hash of (x, y, frame); off: `ξ = 0.5` (midpoint rule). Default true.
    pub jitter: bool,
    /// Where Marched reads noise: the shared volume (trilinear, mip 0) or the analytic ALU
    /// noise (exact, slower; used by the tests). Default [`NoiseSource::Volume`].
    pub noise_source: NoiseSource,
    /// The noise volume Marched asks of the scene (ignored by the other tiers and by
    /// [`NoiseSource::Alu`]). Default 64³ R8 (256 KiB + mips): the fog reads channel r only,
    /// which is the same 8-bit value in an RGBA8 volume, so R8 gives the same pixels in a
    /// quarter of the memory; a scene whose other effects ask for more shares that volume
    /// instead (the scene merges requests to the larger size and the more precise format).
    /// 64³ rather than 128³: at the default 32 steps the step error dominates (on the bench
    /// street at 1920×1080: rel RMSE 0.034 for 32³ to 256³ alike) while the march is bound by
    /// its noise fetches (one trilinear fetch per step and ray), which a small volume (256 KiB
    /// at mip 0) keeps in cache; the timings are in BENCHMARKS.md (`marched_volume_size`).
    /// Ask for 128³ when marching with many more steps.
    pub volume: NoiseVolumeDesc,
    /// Noise tiles per world unit, in \[1e-6, 1e3\]. Default 0.05 (one tile per 20 units).
    pub noise_scale: f32,
    /// Noise offset in tiles, finite. Default 0.
    pub noise_offset: Vec3,
    /// Noise scroll in tiles per second (wrapped with `View::phase` in f64, so days of run time
    /// keep full precision), each |component| ≤ 1e3. Default (0.01, 0.002, 0.005).
    pub noise_scroll: Vec3,
    /// Contrast of the density: `D = 2·saturate(0.5 + contrast·(n − 0.5))` with `n` the noise
    /// (channel r, fBm in \[0, 1\]); `0` gives a homogeneous medium `D = 1`, identical to
    /// Integrated for one light. In \[0, 1000\]. Default 1.5.
    pub contrast: f32,
    /// Resolution of the Marched tier's rays (ignored by Classic and Integrated): every variant
    /// is valid. Default [`MarchResolution::Half`] (one ray per 2×2 block, depth-aware
    /// upsample): a quarter of the rays, and on the synthetic street (480×270, 32 steps, jitter
    /// on, against the full-resolution brute force) rel RMSE 0.042 / 0.036 against 0.066 /
    /// 0.055 at full resolution for 1 / 4 lights (the upsample also averages the jitter noise),
    /// FLIP 0.017 against 0.013 (softer detail at light coronas and depth edges). Use
    /// [`MarchResolution::Full`] for the exact per-pixel march.
    pub march_resolution: MarchResolution,
}

impl Fog {
    /// The integrated tier with a gentle gray-white mist. The default.
    pub const INTEGRATED: Self = Self {
        tier: FogTier::Integrated,
        mist_color: Vec3::new(0.85, 0.88, 0.92),
        density: 0.3,
        max_distance: 500.0,
        steps: 32,
        jitter: true,
        noise_source: NoiseSource::Volume,
        volume: NoiseVolumeDesc {
            size: 64,
            format: crate::noise::NoiseFormat::R8Unorm,
        },
        noise_scale: 0.05,
        noise_offset: Vec3::ZERO,
        noise_scroll: Vec3::new(0.01, 0.002, 0.005),
        contrast: 1.5,
        march_resolution: MarchResolution::Half,
    };
    /// The seed's technique, exactly.
    pub const CLASSIC: Self = Self {
        tier: FogTier::Classic,
        ..Self::INTEGRATED
    };
    /// The ray-marched heterogeneous mist, 32 steps, 64³ R8 volume, marched at half
    /// resolution ([`MarchResolution::Half`]).
    pub const MARCHED: Self = Self {
        tier: FogTier::Marched,
        ..Self::INTEGRATED
    };
    /// A gentle mist: a third of the default density.
    pub const MIST: Self = Self {
        density: 0.1,
        ..Self::INTEGRATED
    };
    /// A thick fog: three times the default density.
    pub const THICK: Self = Self {
        density: 0.9,
        ..Self::INTEGRATED
    };

    /// The noise volume this fog reads: `Some` only for [`FogTier::Marched`] with
    /// [`NoiseSource::Volume`].
    pub fn volume_request(&self) -> Option<NoiseVolumeDesc> {
        (self.tier == FogTier::Marched && self.noise_source == NoiseSource::Volume)
            .then_some(self.volume)
    }

    /// Checks every field (those of the other tiers too, so switching tiers cannot fail later).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("mist_color.r", self.mist_color.x),
            ("mist_color.g", self.mist_color.y),
            ("mist_color.b", self.mist_color.z),
        ] {
            check_range("fog", name, v, 0.0, COLOR_MAX, "finite, in [0, 1e4]")?;
        }
        check_range(
            "fog",
            "density",
            self.density,
            0.0,
            1000.0,
            "finite, in [0, 1000]",
        )?;
        check_range(
            "fog",
            "max_distance",
            self.max_distance,
            1e-3,
            1e7,
            "finite, in [1e-3, 1e7]",
        )?;
        if !(1..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::invalid("fog", "steps", self.steps, "in [1, 4096]"));
        }
        check_range(
            "fog",
            "noise_scale",
            self.noise_scale,
            1e-6,
            1e3,
            "finite, in [1e-6, 1e3]",
        )?;
        for (name, v) in [
            ("noise_offset.x", self.noise_offset.x),
            ("noise_offset.y", self.noise_offset.y),
            ("noise_offset.z", self.noise_offset.z),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid("fog", name, v, "must be finite"));
            }
        }
        for (name, v) in [
            ("noise_scroll.x", self.noise_scroll.x),
            ("noise_scroll.y", self.noise_scroll.y),
            ("noise_scroll.z", self.noise_scroll.z),
        ] {
            check_range("fog", name, v, -1e3, 1e3, "finite, |x| <= 1e3")?;
        }
        check_range(
            "fog",
            "contrast",
            self.contrast,
            0.0,
            1000.0,
            "finite, in [0, 1000]",
        )?;
        if let Some(v) = self.volume_request() {
            v.validate()?;
        }
        // march_resolution: every variant is valid
        Ok(())
    }
}

impl Default for Fog {
    fn default() -> Self {
        Self::INTEGRATED
    }
}

/// Checks a light list: at most [`MAX_LIGHTS`] lights, each valid.
///
/// # Errors
/// [`Error::InvalidParameter`] for too many lights or the first invalid light.
pub fn validate_lights(lights: &[FogLight]) -> Result<()> {
    if lights.len() > MAX_LIGHTS {
        return Err(Error::invalid(
            "fog",
            "lights",
            lights.len(),
            "at most 1024 lights",
        ));
    }
    lights.iter().try_for_each(FogLight::validate)
}
