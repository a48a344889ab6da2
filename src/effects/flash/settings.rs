//! Public parameters of the electric flash: the per-view [`Flash`] settings and the
//! [`FlashBeam`] component (one beam between two endpoints), with presets and validation.

use bevy_ecs::component::Component;
use glam::Vec3;

use crate::error::{check_range, Error, Result};
use crate::noise::{NoiseFormat, NoiseSource, NoiseVolumeDesc};

/// Most beams one flash node accepts (a typed limit: more is [`Error::InvalidParameter`]).
pub const MAX_BEAMS: usize = 4096;
/// Most (screen tile, beam) pairs one frame may bin (16×16-pixel tiles; 2²¹ pairs = 8 MiB of
/// indices). A frame that bins more fails its `prepare` with [`Error::InvalidParameter`]
/// (`beam tiles`): the cost of the node is bounded by it.
pub const MAX_TILE_ENTRIES: usize = 1 << 21;
/// Most bolts per beam ([`Flash::bolts`]).
pub const MAX_BOLTS: u32 = 8;
/// Most side branches per bolt ([`Flash::branches`]).
pub const MAX_BRANCHES: u32 = 4;
/// Largest accepted colour or tint component, and largest intensity and ambient weight.
pub const COLOR_MAX: f32 = 1e4;
/// Largest accepted |coordinate| of an endpoint (world units).
pub const POSITION_MAX: f32 = 1e9;
/// Smallest and largest accepted beam half-width (world units).
pub const WIDTH_RANGE: (f32, f32) = (1e-6, 1e6);
/// Largest accepted glow falloff exponent.
pub const FALLOFF_MAX: f32 = 1e4;

const EFFECT: &str = "flash";

/// Which model the flash node shades. Both draw each beam on a camera-facing ribbon around
/// its 3D segment (see the module docs of [`crate::effects::flash`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FlashTier {
    /// The seed, exactly: one noise beam pinned at both nodes, glow `(1 − |y − b|^falloff)²`
    /// (negative bases clamped to 0) plus the ambient bow `(1 − x²)(1 − |y|)`.
    Classic,
    /// Several jagged bolts per beam regenerated at [`Flash::strike_rate`], side branches that
    /// fork and fade, per-strike flicker and an HDR core. Default.
    #[default]
    Bolt,
}

impl FlashTier {
    /// Short lowercase name (`classic`, `bolt`), used in pass labels and reports.
    pub fn name(self) -> &'static str {
        match self {
            FlashTier::Classic => "classic",
            FlashTier::Bolt => "bolt",
        }
    }
}

/// The electric flash settings of one view (a camera component in Bevy, a view entry in
/// [`crate::Scene`]). Beams come from the world's [`FlashBeam`] entities.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Flash {
    /// Model. Default [`FlashTier::Bolt`].
    pub tier: FlashTier,
    /// Linear colour, each component in \[0, [`COLOR_MAX`]\]. Default blue-violet
    /// (0.45, 0.35, 1.0), the seed's "blue-violet or so".
    pub color: Vec3,
    /// Overall intensity (HDR scale), in \[0, [`COLOR_MAX`]\]. Default 4 (Bolt presets drive
    /// the glow node), 1 for [`Flash::CLASSIC`].
    pub intensity: f32,
    /// The seed's glow falloff exponent `g` in `(1 − d^g)²`, in \[0, [`FALLOFF_MAX`]\]: small
    /// is a thin beam, large a wide one (0 draws no glow: `d⁰ = 1`). Default 0.25.
    pub falloff: f32,
    /// Weight of the ambient bow (Classic: the seed's `(1 − x²)(1 − |y|)`; Bolt:
    /// `(1 − x²)(1 − |y|)²`), in \[0, [`COLOR_MAX`]\]. Default 0.3 (1 in [`Flash::CLASSIC`], as
    /// the seed).
    pub ambient: f32,
    /// Noise tiles along the beam (x from −1 to 1 covers this many tiles), in \[1e-4, 1e4\].
    /// Default 1.
    pub noise_scale: f32,
    /// Noise tiles per unit of |y| (the seed's mirrored y mapping), in \[0, 1e4\]. Default 0.5.
    pub flow: f32,
    /// Noise slide in tiles per second: the mirrored y mapping slides outwards (the power field
    /// flows away from the beam) and the third axis slides so the noise morphs. In \[0, 1e3\].
    /// Default 0.4.
    pub noise_speed: f32,
    /// Bolts per beam ([`FlashTier::Bolt`]), in \[1, [`MAX_BOLTS`]\]. Default 3.
    pub bolts: u32,
    /// Side branches per bolt ([`FlashTier::Bolt`]), in \[0, [`MAX_BRANCHES`]\]. Default 2.
    pub branches: u32,
    /// New bolt shapes per second ([`FlashTier::Bolt`]), in \[0, 1e3\] (0: one shape forever).
    /// Default 8.
    pub strike_rate: f32,
    /// Per-strike flicker of each bolt's intensity ([`FlashTier::Bolt`]): a bolt shines at
    /// `1 − flicker·r` with `r` uniform in \[0, 1) per strike. In \[0, 1\]. Default 0.5.
    pub flicker: f32,
    /// Half-width of a bolt's core in beam-space y units ([`FlashTier::Bolt`]; the ribbon is
    /// −1..1), in \[1e-4, 1\]; never under 0.75 pixel (see the module docs). Default 0.03.
    pub core_width: f32,
    /// Seed added to each beam's [`FlashBeam::seed`]. Any value. Default 0.
    pub seed: u32,
    /// Noise source. Default [`NoiseSource::Volume`].
    pub noise: NoiseSource,
    /// Noise volume asked for with [`NoiseSource::Volume`] (only channel r is read). Default
    /// 64³ [`NoiseFormat::R8Unorm`].
    pub volume: NoiseVolumeDesc,
}

impl Flash {
    /// A short bright arc between two electrodes: two bolts, one branch each, fast strikes.
    /// The default.
    pub const ARC: Self = Self {
        tier: FlashTier::Bolt,
        color: Vec3::new(0.45, 0.35, 1.0),
        intensity: 4.0,
        falloff: 0.25,
        ambient: 0.3,
        noise_scale: 1.0,
        flow: 0.5,
        noise_speed: 0.4,
        bolts: 2,
        branches: 1,
        strike_rate: 12.0,
        flicker: 0.5,
        core_width: 0.03,
        seed: 0,
        noise: NoiseSource::Volume,
        volume: NoiseVolumeDesc {
            size: 64,
            format: NoiseFormat::R8Unorm,
        },
    };
    /// A tesla coil's violet discharge: four bolts, three branches each, rapid strikes.
    pub const TESLA_COIL: Self = Self {
        color: Vec3::new(0.6, 0.35, 1.0),
        intensity: 3.0,
        bolts: 4,
        branches: 3,
        strike_rate: 20.0,
        flicker: 0.7,
        noise_scale: 1.5,
        ambient: 0.2,
        ..Self::ARC
    };
    /// A storm bolt: one bright white-blue bolt with four branches, slow strikes, strong
    /// flicker.
    pub const STORM_BOLT: Self = Self {
        color: Vec3::new(0.75, 0.85, 1.0),
        intensity: 8.0,
        bolts: 1,
        branches: 4,
        strike_rate: 3.0,
        flicker: 0.8,
        ambient: 0.15,
        noise_scale: 2.0,
        ..Self::ARC
    };
    /// The seed's effect: one noise beam, glow and ambient bow, no HDR boost.
    pub const CLASSIC: Self = Self {
        tier: FlashTier::Classic,
        intensity: 1.0,
        ambient: 1.0,
        ..Self::ARC
    };

    /// The noise volume these settings read, if any.
    pub fn volume_request(&self) -> Option<NoiseVolumeDesc> {
        (self.noise == NoiseSource::Volume).then_some(self.volume)
    }

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for c in self.color.to_array() {
            check_range(EFFECT, "color", c, 0.0, COLOR_MAX, "each in [0, 1e4]")?;
        }
        check_range(
            EFFECT,
            "intensity",
            self.intensity,
            0.0,
            COLOR_MAX,
            "in [0, 1e4]",
        )?;
        check_range(
            EFFECT,
            "falloff",
            self.falloff,
            0.0,
            FALLOFF_MAX,
            "in [0, 1e4]",
        )?;
        check_range(
            EFFECT,
            "ambient",
            self.ambient,
            0.0,
            COLOR_MAX,
            "in [0, 1e4]",
        )?;
        check_range(
            EFFECT,
            "noise_scale",
            self.noise_scale,
            1e-4,
            1e4,
            "in [1e-4, 1e4]",
        )?;
        check_range(EFFECT, "flow", self.flow, 0.0, 1e4, "in [0, 1e4]")?;
        check_range(
            EFFECT,
            "noise_speed",
            self.noise_speed,
            0.0,
            1e3,
            "in [0, 1e3]",
        )?;
        check_range(
            EFFECT,
            "strike_rate",
            self.strike_rate,
            0.0,
            1e3,
            "in [0, 1e3]",
        )?;
        check_range(EFFECT, "flicker", self.flicker, 0.0, 1.0, "in [0, 1]")?;
        check_range(
            EFFECT,
            "core_width",
            self.core_width,
            1e-4,
            1.0,
            "in [1e-4, 1]",
        )?;
        if !(1..=MAX_BOLTS).contains(&self.bolts) {
            return Err(Error::invalid(EFFECT, "bolts", self.bolts, "in [1, 8]"));
        }
        if self.branches > MAX_BRANCHES {
            return Err(Error::invalid(
                EFFECT,
                "branches",
                self.branches,
                "in [0, 4]",
            ));
        }
        if let Some(v) = self.volume_request() {
            v.validate()?;
        }
        Ok(())
    }
}

impl Default for Flash {
    fn default() -> Self {
        Self::ARC
    }
}

/// One electric beam between two endpoints (a component: one per beam entity). With feature
/// `bevy` an entity's `GlobalTransform` places it: [`FlashBeam::a`] and [`FlashBeam::b`] are
/// then read in the entity's local space; without one they are world positions.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct FlashBeam {
    /// First node, each |coordinate| ≤ [`POSITION_MAX`]. Default (−1, 0, 0).
    pub a: Vec3,
    /// Second node, each |coordinate| ≤ [`POSITION_MAX`]. Default (1, 0, 0). A beam whose
    /// nodes coincide draws nothing.
    pub b: Vec3,
    /// Half-width of the ribbon (beam-space |y| = 1) in world units, in [`WIDTH_RANGE`].
    /// Default 0.25.
    pub width: f32,
    /// Per-beam colour multiplier, each component in \[0, [`COLOR_MAX`]\]. Default (1, 1, 1).
    pub tint: Vec3,
    /// Per-beam seed (added to [`Flash::seed`]): beams with different seeds differ. Default 0.
    pub seed: u32,
}

impl Default for FlashBeam {
    fn default() -> Self {
        Self {
            a: Vec3::new(-1.0, 0.0, 0.0),
            b: Vec3::new(1.0, 0.0, 0.0),
            width: 0.25,
            tint: Vec3::ONE,
            seed: 0,
        }
    }
}

impl FlashBeam {
    /// A beam from `a` to `b` with the default width, tint and seed.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Self {
            a,
            b,
            ..Self::default()
        }
    }

    /// Checks the beam's fields.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        for c in self.a.to_array().into_iter().chain(self.b.to_array()) {
            let m = POSITION_MAX;
            check_range(EFFECT, "beam endpoint", c, -m, m, "each |coordinate| ≤ 1e9")?;
        }
        let (lo, hi) = WIDTH_RANGE;
        check_range(EFFECT, "beam width", self.width, lo, hi, "in [1e-6, 1e6]")?;
        for c in self.tint.to_array() {
            check_range(EFFECT, "beam tint", c, 0.0, COLOR_MAX, "each in [0, 1e4]")?;
        }
        Ok(())
    }
}

/// Checks the beam count (at most [`MAX_BEAMS`]) and every beam.
///
/// # Errors
/// [`Error::InvalidParameter`] for too many beams or the first invalid one.
pub fn validate_beams(beams: &[FlashBeam]) -> Result<()> {
    if beams.len() > MAX_BEAMS {
        return Err(Error::invalid(
            EFFECT,
            "beams",
            beams.len(),
            "at most 4096 beams",
        ));
    }
    beams.iter().try_for_each(FlashBeam::validate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_default_is_arc() {
        for p in [
            Flash::ARC,
            Flash::TESLA_COIL,
            Flash::STORM_BOLT,
            Flash::CLASSIC,
        ] {
            p.validate().unwrap();
        }
        assert_eq!(Flash::default(), Flash::ARC);
        FlashBeam::default().validate().unwrap();
    }

    #[test]
    fn invalid_values_are_typed_errors() {
        let bad = [
            Flash {
                falloff: f32::NAN,
                ..Flash::ARC
            },
            Flash {
                falloff: -1.0,
                ..Flash::ARC
            },
            Flash {
                bolts: 0,
                ..Flash::ARC
            },
            Flash {
                branches: 5,
                ..Flash::ARC
            },
            Flash {
                flicker: 1.5,
                ..Flash::ARC
            },
            Flash {
                color: Vec3::new(0.0, f32::INFINITY, 0.0),
                ..Flash::ARC
            },
        ];
        for f in bad {
            assert!(
                matches!(f.validate(), Err(Error::InvalidParameter { .. })),
                "{f:?}"
            );
        }
        let beams = vec![FlashBeam::default(); MAX_BEAMS + 1];
        assert!(matches!(
            validate_beams(&beams),
            Err(Error::InvalidParameter { .. })
        ));
        let b = FlashBeam {
            width: 0.0,
            ..FlashBeam::default()
        };
        assert!(b.validate().is_err());
        let b = FlashBeam {
            a: Vec3::splat(f32::NAN),
            ..FlashBeam::default()
        };
        assert!(b.validate().is_err());
    }
}
