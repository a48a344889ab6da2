//! The public glow parameters: tier, composite mode, knobs, presets and validation.

use bevy_ecs::prelude::Component;

use crate::error::{check_range, Error, Result};

/// Largest finite f16 value; every glow output is clamped to `[-F16_MAX, F16_MAX]`.
pub const F16_MAX: f32 = 65504.0;

/// Most taps of the [`GlowTier::Classic`] blur (size of the tap table in the uniform).
pub const MAX_TAPS: u32 = 64;

/// Most mip levels of the [`GlowTier::Bloom`] chain a [`Glow`] may ask for.
pub const MAX_MIPS: u32 = 16;

/// Largest [`Glow::max_mip_dimension`] (the valid range is `[1, 16384]`).
pub const MAX_MIP_DIMENSION: u32 = 16384;

/// Which glow algorithm runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

/// Glow parameters. A per-view effect: a `bevy_ecs` component on the view (camera) entity; the
/// scene builds one glow node per `Glow` in the world and none without. (Not a resource: in
/// bevy_ecs 0.20 a resource is a component that only one entity may hold, which would silently
/// drop the glow of a second camera.)
///
/// Fields that belong to the other tier are validated but ignored.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default)
)]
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
    /// σ ≈ 2.12·2^(k−1) px (see `sfumato_lab::glow::reference::bloom_sigmas`; × f/2 with
    /// [`Glow::max_mip_dimension`]). Default 5 (with the default `max_mip_dimension` of 512 at
    /// 1920×1080 the widest level is the same σ ≈ 78 px as 6 levels from a halved target).
    pub mips: u32,
    /// Bloom: storage format of the chain. Default [`MipFormat::Rgba16Float`].
    pub mip_format: MipFormat,
    /// Bloom: Karis luma weighting on the first downsample (each of the five 2×2-tap groups
    /// weighted by 1 / (1 + luma)), so a single bright pixel cannot flicker or dominate the
    /// bloom. Default true.
    pub firefly_guard: bool,
    /// Bloom: the most texels the chain's first level may have on its larger side, `None` or
    /// `Some` in `[1, 16384]`. Default `Some(512)` (every preset); `None`: level 1 is always
    /// the target halved.
    /// With `Some(m)` and a target larger than `2m` on a side, level 1 is the target reduced by
    /// the smallest power of two `f ≥ 2` with `ceil(width / f) ≤ m` and `ceil(height / f) ≤ m`
    /// (see [`first_mip_factor`]); the chain continues 2× from there. Every level widens by
    /// `f / 2` in pixels (σ_k ≈ 2.12·2^(k−1)·f/2 px, the same kernel shape), and the chain's
    /// memory and level passes cost about `4 / f²` of a halved first level's (the full-resolution
    /// read, copy and composite stay). Like Bevy's `Bloom::max_mip_dimension`: the chain cost
    /// and the glow's width relative to the frame stop growing with the resolution.
    pub max_mip_dimension: Option<u32>,
}

impl Glow {
    /// Physically-leaning HDR bloom: no threshold, energy-conserving, 5 mips from a first level
    /// of at most 512 texels a side (a quarter of 1920×1080), firefly guard. The default.
    /// Targets up to 1024 px a side keep the halved first level (5 levels reach σ ≈ 39 px).
    pub const NATURAL: Self = Self {
        tier: GlowTier::Bloom,
        intensity: 0.15,
        composite: GlowComposite::EnergyConserving,
        taps: 13,
        radius: 8.0,
        threshold: 0.0,
        softness: 0.5,
        mips: 5,
        mip_format: MipFormat::Rgba16Float,
        firefly_guard: true,
        max_mip_dimension: Some(512),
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
        if let Some(m) = self.max_mip_dimension {
            if m == 0 || m > MAX_MIP_DIMENSION {
                return Err(Error::invalid(
                    "glow",
                    "max_mip_dimension",
                    m,
                    "None or Some in [1, 16384]",
                ));
            }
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
/// least one level. The chain without [`Glow::max_mip_dimension`]; see [`mip_sizes_max`].
pub fn mip_sizes(width: u32, height: u32, requested: u32) -> Vec<[u32; 2]> {
    mip_sizes_max(width, height, requested, None)
}

/// The reduction factor `f` of the bloom chain's first level: 2 for `None` (or a target that
/// fits `2m` on both sides), otherwise the smallest power of two `f ≥ 2` with
/// `ceil(width / f) ≤ m` and `ceil(height / f) ≤ m` — the largest first level that fits `m`.
/// (`f` stops at 2^31, which only a side above 2^31 texels could reach.)
pub fn first_mip_factor(width: u32, height: u32, max_mip_dimension: Option<u32>) -> u32 {
    let Some(m) = max_mip_dimension else {
        return 2;
    };
    let (w, h, m) = (width.max(1), height.max(1), m.max(1));
    let mut f = 2u32;
    while f < 1 << 31 && (w.div_ceil(f) > m || h.div_ceil(f) > m) {
        f *= 2;
    }
    f
}

/// [`mip_sizes`] with an optional [`Glow::max_mip_dimension`]: level 1 is
/// `ceil(size / f)` with `f` = [`first_mip_factor`] (texel `X` covers target texels
/// `f·X .. f·X + f − 1`, clamped at the edge), every later level `ceil(size_{k−1} / 2)`. Every
/// level is ≥ 1×1; at most `requested` levels and none after the first 1×1 one; at least one.
pub fn mip_sizes_max(
    width: u32,
    height: u32,
    requested: u32,
    max_mip_dimension: Option<u32>,
) -> Vec<[u32; 2]> {
    let mut v = Vec::with_capacity(requested.clamp(1, 33) as usize);
    mip_sizes_into(&mut v, width, height, requested, max_mip_dimension);
    v
}

/// [`mip_sizes_max`] into `out` (cleared first; no allocation once `out` holds the capacity).
pub(crate) fn mip_sizes_into(
    out: &mut Vec<[u32; 2]>,
    width: u32,
    height: u32,
    requested: u32,
    max_mip_dimension: Option<u32>,
) {
    let f = first_mip_factor(width, height, max_mip_dimension);
    let (mut w, mut h) = (width.max(1).div_ceil(f), height.max(1).div_ceil(f));
    out.clear();
    out.push([w, h]);
    while (out.len() as u32) < requested.max(1) && (w, h) != (1, 1) {
        w = w.div_ceil(2);
        h = h.div_ceil(2);
        out.push([w, h]);
    }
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

    #[test]
    fn max_mip_dimension_factor_and_sizes() {
        // None and a target within 2m: the default chain.
        assert_eq!(first_mip_factor(1920, 1080, None), 2);
        assert_eq!(first_mip_factor(1024, 600, Some(512)), 2);
        assert_eq!(
            mip_sizes_max(1024, 600, 6, Some(512)),
            mip_sizes(1024, 600, 6)
        );
        // 1919×1079, max 512: f = 4 (960 > 512 ≥ 480).
        assert_eq!(first_mip_factor(1919, 1079, Some(512)), 4);
        let s = mip_sizes_max(1919, 1079, 16, Some(512));
        assert_eq!(s[0], [480, 270]);
        assert_eq!(s.len(), 10);
        assert_eq!(*s.last().unwrap(), [1, 1]);
        assert!(s
            .iter()
            .all(|l| l[0] >= 1 && l[1] >= 1 && l[0].max(l[1]) <= 512));
        // 256×144, max 64: f = 4.
        assert_eq!(mip_sizes_max(256, 144, 6, Some(64))[0], [64, 36]);
        // thin and tiny targets, every max: level 1 fits, every level ≥ 1×1.
        for (w, h) in [(1, 1), (1, 4097), (4097, 1), (1, 77), (77, 1), (1919, 1079)] {
            for m in [1, 2, 3, 64, 512, 16384] {
                let f = first_mip_factor(w, h, Some(m));
                assert!(f >= 2 && f.is_power_of_two());
                let s = mip_sizes_max(w, h, 16, Some(m));
                assert!(s.iter().all(|l| l[0] >= 1 && l[1] >= 1), "{w}x{h} {m}");
                assert!(s[0][0].max(s[0][1]) <= m.max(1), "{w}x{h} {m}: {s:?}");
                // the smallest such factor: half of it would not fit (unless it is 2)
                assert!(f == 2 || w.div_ceil(f / 2).max(h.div_ceil(f / 2)) > m);
                assert_eq!(*s.last().unwrap(), [1, 1], "{w}x{h} {m}");
            }
        }
        // 4097 / 8 → 513 > 512, so f = 16.
        assert_eq!(mip_sizes_max(1, 4097, 16, Some(512))[0], [1, 257]);
        assert_eq!(mip_sizes_max(4097, 1, 16, Some(512))[0], [257, 1]);
        assert_eq!(mip_sizes_max(1919, 1079, 6, Some(1)), vec![[1, 1]]);
    }

    #[test]
    fn max_mip_dimension_is_validated() {
        for m in [0, MAX_MIP_DIMENSION + 1, u32::MAX] {
            let g = Glow {
                max_mip_dimension: Some(m),
                ..Glow::NATURAL
            };
            match g.validate() {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "max_mip_dimension"),
                other => panic!("{m}: {other:?}"),
            }
        }
        for m in [1, 512, MAX_MIP_DIMENSION] {
            Glow {
                max_mip_dimension: Some(m),
                ..Glow::NATURAL
            }
            .validate()
            .unwrap();
        }
    }
}
