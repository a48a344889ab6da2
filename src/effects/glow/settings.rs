//! The public glow parameters: tier, composite mode, knobs, presets and validation.

use bevy_ecs::prelude::Resource;

use crate::error::{check_range, Error, Result};

/// Largest finite f16 value; every glow output is clamped to `[-F16_MAX, F16_MAX]`.
pub const F16_MAX: f32 = 65504.0;

/// Most taps of the [`GlowTier::Classic`] blur (size of the tap table in the uniform).
pub const MAX_TAPS: u32 = 64;

/// Most mip levels of the [`GlowTier::Bloom`] chain a [`Glow`] may ask for.
pub const MAX_MIPS: u32 = 16;

/// Which glow algorithm runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GlowTier {
    /// The seed's glow: the glow source blurred by `taps` bilinear samples spread over a disk of
    /// `radius` pixels (one pass, plus a sanitizing copy of the color), added onto the color.
    Classic,
    /// HDR bloom: soft-knee prefilter, 13-tap mip-chain downsample (Karis luma weighting on the
    /// first mip), tent upsample, composite. Default.
    #[default]
    Bloom,
}

/// How the glow is combined with the color.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GlowComposite {
    /// `out = color + intensity · glow`. `intensity` in `[0, 1e4]`.
    Additive,
    /// `out = (1 − intensity) · color + intensity · glow`: with a kernel of unit mass the total
    /// energy is kept (up to clamp-to-edge at the borders). `intensity` in `[0, 1]`. Default.
    #[default]
    EnergyConserving,
}

/// Storage format of the bloom mip chain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MipFormat {
    /// 8 bytes per texel, stored directly by the compute passes. Default.
    #[default]
    Rgba16Float,
    /// 4 bytes per texel (half the memory): 6/6/5-bit mantissas, so ≈ 1.6 % relative
    /// quantisation per level. Core wgpu has no storage writes for this format, so each pass
    /// packs texels into a staging buffer and a `copy_buffer_to_texture` fills the mip (one
    /// extra copy command per level).
    Rg11b10Ufloat,
}

impl MipFormat {
    /// The wgpu format.
    pub fn texture_format(self) -> wgpu::TextureFormat {
        match self {
            MipFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
            MipFormat::Rg11b10Ufloat => wgpu::TextureFormat::Rg11b10Ufloat,
        }
    }
    /// Bytes per texel.
    pub fn bytes_per_texel(self) -> u64 {
        match self {
            MipFormat::Rgba16Float => 8,
            MipFormat::Rg11b10Ufloat => 4,
        }
    }
    /// Short name used in bench knobs (`rgba16f`, `rg11b10`).
    pub fn name(self) -> &'static str {
        match self {
            MipFormat::Rgba16Float => "rgba16f",
            MipFormat::Rg11b10Ufloat => "rg11b10",
        }
    }
}

/// Glow parameters. A per-view effect: the scene reads it as a `Resource` of the world (one glow
/// node if present, none otherwise). In bevy_ecs 0.20 a `Resource` is also a `Component`, so
/// hosts may keep it per camera entity as well.
///
/// Fields that belong to the other tier are validated but ignored.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Glow {
    /// Algorithm. Default [`GlowTier::Bloom`].
    pub tier: GlowTier,
    /// Strength of the glow, finite: `[0, 1]` for [`GlowComposite::EnergyConserving`],
    /// `[0, 1e4]` for [`GlowComposite::Additive`]. `0` records no pass at all. Default 0.15.
    pub intensity: f32,
    /// Composite mode. Default [`GlowComposite::EnergyConserving`].
    pub composite: GlowComposite,
    /// Classic: number of blur taps, in `[1, 64]`. Default 13 (the seed's count).
    pub taps: u32,
    /// Classic: radius of the tap disk in pixels, finite, in `[0, 256]`. Default 8.
    pub radius: f32,
    /// Bloom: brightness (max of r, g, b) where the soft-knee prefilter starts to let light
    /// through, finite, in `[0, 65504]`; `0` disables the prefilter. Default 0.
    pub threshold: f32,
    /// Bloom: width of the soft knee as a fraction of `threshold`, in `[0, 1]` (0 = hard cut).
    /// Default 0.5.
    pub softness: f32,
    /// Bloom: mip levels of the chain, in `[1, 16]`; clamped at run time to the levels the target
    /// size allows (every level ≥ 1×1, see [`mip_sizes`]). Level `k` blurs with
    /// σ ≈ 2.12·2^(k−1) px (see [`crate::effects::glow::reference::bloom_sigmas`]). Default 6.
    pub mips: u32,
    /// Bloom: storage format of the chain. Default [`MipFormat::Rgba16Float`].
    pub mip_format: MipFormat,
    /// Bloom: Karis luma weighting on the first downsample (each of the five 2×2-tap groups
    /// weighted by 1 / (1 + luma)), so a single bright pixel cannot flicker or dominate the
    /// bloom. Default true.
    pub firefly_guard: bool,
}

impl Glow {
    /// Physically-leaning HDR bloom: no threshold, energy-conserving, 6 mips, firefly guard.
    /// The default.
    pub const NATURAL: Self = Self {
        tier: GlowTier::Bloom,
        intensity: 0.15,
        composite: GlowComposite::EnergyConserving,
        taps: 13,
        radius: 8.0,
        threshold: 0.0,
        softness: 0.5,
        mips: 6,
        mip_format: MipFormat::Rgba16Float,
        firefly_guard: true,
    };
    /// The seed's glow: 13 taps on an 8 px disk, added at full strength.
    pub const CLASSIC: Self = Self {
        tier: GlowTier::Classic,
        intensity: 1.0,
        composite: GlowComposite::Additive,
        ..Self::NATURAL
    };
    /// Stylised bloom: only light above 1.0 (soft knee 0.5) glows, added on top.
    pub const THRESHOLDED: Self = Self {
        intensity: 0.3,
        composite: GlowComposite::Additive,
        threshold: 1.0,
        softness: 0.5,
        ..Self::NATURAL
    };
    /// [`Glow::NATURAL`] with an Rg11b10Ufloat chain (half the chain memory).
    pub const NATURAL_RG11B10: Self = Self {
        mip_format: MipFormat::Rg11b10Ufloat,
        ..Self::NATURAL
    };

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first invalid field.
    pub fn validate(&self) -> Result<()> {
        match self.composite {
            GlowComposite::Additive => check_range(
                "glow",
                "intensity",
                self.intensity,
                0.0,
                1e4,
                "finite, in [0, 1e4] (additive)",
            )?,
            GlowComposite::EnergyConserving => check_range(
                "glow",
                "intensity",
                self.intensity,
                0.0,
                1.0,
                "finite, in [0, 1] (energy-conserving)",
            )?,
        }
        if self.taps == 0 || self.taps > MAX_TAPS {
            return Err(Error::invalid("glow", "taps", self.taps, "in [1, 64]"));
        }
        check_range(
            "glow",
            "radius",
            self.radius,
            0.0,
            256.0,
            "finite, in [0, 256] px",
        )?;
        check_range(
            "glow",
            "threshold",
            self.threshold,
            0.0,
            F16_MAX,
            "finite, in [0, 65504]",
        )?;
        check_range("glow", "softness", self.softness, 0.0, 1.0, "in [0, 1]")?;
        if self.mips == 0 || self.mips > MAX_MIPS {
            return Err(Error::invalid("glow", "mips", self.mips, "in [1, 16]"));
        }
        Ok(())
    }

    /// Whether the node records any pass (`intensity > 0`).
    pub fn is_active(&self) -> bool {
        self.intensity > 0.0
    }

    /// Multiplier of the color in the composite: 1 (additive) or `1 − intensity`.
    pub fn base_scale(&self) -> f32 {
        match self.composite {
            GlowComposite::Additive => 1.0,
            GlowComposite::EnergyConserving => 1.0 - self.intensity,
        }
    }
}

impl Default for Glow {
    fn default() -> Self {
        Self::NATURAL
    }
}

/// Sizes of the bloom chain for a `width × height` target: level `k` (1-based) is
/// `ceil(size_{k−1} / 2)` with level 0 the target, so every level is ≥ 1×1 at any size (odd
/// sizes included: level `k` covers `2·size_k` texels of level `k−1`, the extra row/column being
/// the clamped edge). At most `requested` levels and no level after the first 1×1 one; at
/// least one level.
pub fn mip_sizes(width: u32, height: u32, requested: u32) -> Vec<[u32; 2]> {
    let (mut w, mut h) = (width.max(1), height.max(1));
    let mut v = Vec::new();
    while (v.len() as u32) < requested.max(1) {
        if !v.is_empty() && w == 1 && h == 1 {
            break;
        }
        w = w.div_ceil(2);
        h = h.div_ceil(2);
        v.push([w, h]);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        for g in [
            Glow::NATURAL,
            Glow::CLASSIC,
            Glow::THRESHOLDED,
            Glow::NATURAL_RG11B10,
        ] {
            g.validate().unwrap();
        }
        assert_eq!(Glow::default(), Glow::NATURAL);
    }

    #[test]
    fn mip_sizes_at_odd_and_tiny_sizes() {
        assert_eq!(mip_sizes(1, 1, 6), vec![[1, 1]]);
        assert_eq!(mip_sizes(1, 7, 16), vec![[1, 4], [1, 2], [1, 1]]);
        let s = mip_sizes(1919, 1079, 16);
        assert_eq!(s.len(), 11);
        assert_eq!(s[0], [960, 540]);
        assert_eq!(*s.last().unwrap(), [1, 1]);
        assert!(s.iter().all(|l| l[0] >= 1 && l[1] >= 1));
        assert_eq!(mip_sizes(1920, 1080, 6).len(), 6);
    }
}
