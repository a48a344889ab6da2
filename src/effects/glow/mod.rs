//! Glow (seed: "Glow") and firefly-safe HDR bloom, every full-screen pass in compute.
//!
//! The node reads the host's HDR color (or a separate glow source, e.g. emissive only, given
//! with [`GlowNode::with_glow_source`]) and writes the color with glow added. Parameters:
//! [`Glow`] (a component on the view entity), presets [`Glow::NATURAL`] (the default),
//! [`Glow::CLASSIC`], [`Glow::THRESHOLDED`], [`Glow::NATURAL_RG11B10`]. `intensity == 0`
//! records no pass.
//!
//! Files: `settings.rs` (the public [`Glow`], presets, `validate`), `plan.rs` (pure CPU: the
//! dispatches, workgroup counts, uniforms and one typed pipeline key per dispatch, mapped to a
//! few shader defs and one entry point), `node.rs` (realises the plan; `passes.rs` holds its
//! textures and bind groups), `gpu.rs` (the uniform structs, checked against the WGSL layout).
//! Shaders: `wgsl/glow/down_first.wgsl` (`down_first`), `down.wgsl` (`down`, `down_pair`,
//! `tail`), `up.wgsl` (`up`, `up_chain`), `composite.wgsl` (`composite`), `classic.wgsl`; shared:
//! `wgsl/glow/chain.wgsl` (the uniform binding, the tent, the level stores), `wgsl/glow/common.wgsl`
//! (sanitizing, luma, tent weights) and `wgsl/common/tile.wgsl` (tile and region coordinates).
//!
//! # The glow source, and the order of the calls
//! The source is part of the node: build it with `GlowNode::new(glow)?.with_glow_source(Some(&t))?`
//! before the node is boxed as a `dyn EffectNode` (the trait has no way to reach it
//! afterwards), or keep the concrete [`GlowNode`] and call [`GlowNode::set_glow_source`] at any
//! time; the change takes effect at the next `prepare` (which checks that the source has the
//! color's size). `None` (the default): the color is its own glow source.
//!
//! # NaN rule
//! What a glow-source texel contributes, per channel (`F16_MAX` = 65504):
//! - **Bloom**: a NaN or ±Inf channel contributes 0; a finite value is clamped to
//!   `[0, F16_MAX]` before the prefilter and the means, so it does not spread. One exception,
//!   Rgba16Float source without a threshold: `down1` takes each 2×2 mean as one bilinear sample
//!   and keeps it where every channel of the sample lies in `[0, F16_MAX]`, otherwise it
//!   recomputes it from the 4 clamped texels. A NaN or ±Inf texel therefore always counts as
//!   0, while a finite negative texel lowers the mean of its 2×2 block by its value when that
//!   mean stays non-negative (and counts as 0 otherwise). With a threshold or an Rgba32Float
//!   source, every texel is clamped on its own.
//! - **Classic**: each tap is `max(bilinear(src, p + o_i), 0)` per channel, then NaN/±Inf → 0.
//!   With an Rgba16Float source the texture unit filters first, so a NaN or ±Inf channel turns
//!   that channel of every tap whose 2×2 footprint touches it into 0 (a hole the size of the
//!   footprint, not a spread); with an Rgba32Float source each texel is sanitized first
//!   (non-finite → 0, clamped to ±`F16_MAX`) and then interpolated. A finite negative texel is
//!   interpolated as it is and only the tap is clamped to ≥ 0.
//!
//! # The color and its alpha
//! The color passes through sanitized (non-finite → 0, clamped to ±`F16_MAX`, every channel
//! including alpha): `out.rgb = base_scale · color.rgb + glow`, clamped to ±`F16_MAX`;
//! `out.a = color.a` (sanitized). The glow never reads or writes the alpha channel, and the glow
//! source's alpha is ignored. Every output value lies in `[-65504, 65504]`.
//!
//! # In place, or through a copy of the color
//! The composite reads and writes the color. Where the host declares that the color may be
//! bound `read_write` ([`FrameTargets::with_color_read_write`]; the Bevy plugin and
//! `sfumato_lab::harness::Offscreen` set it where the device can), Bloom composites in
//! place: each invocation loads its own pixel and stores the result, and the node owns no
//! full-resolution texture. Otherwise the composite reads the original color from a node-owned
//! copy (the host's format, sanitized) that `down1` writes while it loads the target (one extra
//! full-resolution write). Both paths give the same pixels. Classic's blur reads the neighbours
//! of the pixel it writes, so it always runs a copy pass first (one read + one write).
//!
//! [`FrameTargets::with_color_read_write`]: crate::node::FrameTargets::with_color_read_write
//! [`FrameTargets::with_rg11b10_storage`]: crate::node::FrameTargets::with_rg11b10_storage
//!
//! # Classic (the seed's glow): 2 passes
//! `copy` (read + write), then `blur`: `out = base · copy + intensity · Σ_i w_i ·
//! max(bilinear(src, p + o_i), 0)` with `taps` bilinear taps on a Vogel (golden-angle) disk of
//! `radius` px ([`classic_offsets`]), equal weights, clamp-to-edge. Cost: 1 full-res read +
//! `taps` bilinear fetches (cached) + 1 write per pixel. Precision: with an Rgba16Float source
//! the taps are the texture unit's bilinear samples, whose 1D weights some GPUs quantise to 8
//! fractional bits (≤ 2⁻⁹ per axis; NVIDIA does, lavapipe does not); each tap may then move by
//! `2⁻⁹ · (Δx + Δy)` of its footprint's texel differences (the tests derive their bound from
//! this). An Rgba32Float source interpolates in f32 in the shader.
//!
//! # Bloom: one compute pass of dispatches (Rgba16Float mips: 5 for the default 5 levels)
//! An exact 2× pyramid with clamp-to-edge (texel `X` of level `k` covers texels `2X`, `2X+1` of
//! level `k−1`), so every level of every size is ≥ 1×1 and odd sizes need no special case.
//! `D_k` is level `k`'s downsample, `U_k = D_k + tent3×3(U_{k+1})` (`U_n = D_n`) sums the
//! levels back up, and the composite adds `(intensity / n) · tent(U_1)`. All dispatches sit in
//! one compute pass `bloom` (wgpu orders each dispatch's storage writes before the next one's
//! reads):
//! - `down1`: 32×8 outputs a workgroup: the 2×2 means the 13 taps read, computed straight from
//!   the target over a 68×20-texel tile (`textureGather`; `textureLoad` for Rgba32Float
//!   sources; each texel sanitized and prefiltered before the mean; without a threshold one
//!   checked bilinear sample a mean, see the NaN rule), stored once in shared memory, then the
//!   13-tap filter (Jimenez 2014: 5 groups of four 2×2 means, weights 0.5 and 4 × 0.125); with
//!   `firefly_guard` each group is weighted by `1 / (1 + luma)` (Karis). Without `read_write`
//!   the workgroup also writes its target texels to the copy. Cost: 1 full-res read (+ 1
//!   full-res write through the copy) + ¼ full-res write of level 1.
//! - `n ≥ 4` levels, Rgba16Float or directly stored Rg11b10 mips (each workgroup computes the
//!   halo it needs of the intermediate levels itself, every level's coordinates clamped to its
//!   extent as clamp-to-edge does, and keeps them in shared memory as f32):
//!   `down2-3`, `down4-5`, … write two levels each (the 20×20 finer texels under 8×8 coarser
//!   ones, from a grid of 22×22 + 21×21 2×2 means of the level below: 925 bilinear samples
//!   where 13 taps a texel take 5200), one `down` alone where one is left before the tail;
//!   `tail(n−1)-n` computes `D_{n−1}` (20×20) and `D_n` (8×8) in shared memory and writes
//!   `U_{n−1}`; `up(k+m)-(k+1)` writes `U_k` from `U_{k+m}` for up to m = 3 steps, with the
//!   texels of `U_{k+m−1}..U_{k+1}` under its 16×16 outputs in shared memory (12×12, 10×10),
//!   the last chain ending at `U_1`. Default 5 levels: `down1`, `down2-3`, `tail4-5`, `up3-1`,
//!   `composite` (5 dispatches instead of 10); `D_4`, `D_5`, `U_2`, `U_3` get no texture.
//!   6 levels: `down1`, `down2-3`, `down4`, `tail5-6`, `up4-2`, `up1`, `composite`.
//! - 3 levels or fewer (and staged Rg11b10 chains, below): one dispatch per level and
//!   direction, `down1..n`, `up(n−1)..up1`, `composite` (`2n`).
//! - The tent of 9 bilinear samples of the coarser level is evaluated as 4: its 1D texel
//!   weights are the outer product of two 4-tap kernels, and each pair of taps is one linear
//!   sample at the pair's weighted position (exact to the sampler's fraction precision, ~2⁻⁹
//!   where it keeps 8 bits). `U_1` is Rgba16Float in every chain.
//! - `composite`: one invocation per pixel, `base_scale · color + (intensity / n) · tent(U_1)`
//!   with the tent as 4 bilinear samples of `U_1` (of `D_1` with one level). Cost: 1 full-res
//!   read + 1 write + 4 cached samples.
//!
//! Full-resolution traffic is therefore ≈ 2 reads + 1 write in place (2 + 2 through the copy;
//! the floor is 1 + 1); the levels add writes of ≈ 0.58 of a full-res image at the mip format
//! (`D_1..D_n` ≈ ⅓, `U_1..U_{n−1}` ≈ ¼) and about as much in reads. `Rg11b10Ufloat` chains
//! halve the memory and traffic of `D_1..D_n` and `U_2..U_{n−1}`. Where the host declares that
//! the device can storage-write the format ([`FrameTargets::with_rg11b10_storage`];
//! [`crate::node::storage_write_supported`] asks the adapter; the Bevy plugin sets it by
//! itself) they store their levels directly and run the same fused single pass as Rgba16Float
//! chains (each stored texel clamped to the format's largest finite value and rounded to its
//! 6/6/5 mantissa bits in the shader). Otherwise each level is packed into a staging buffer and
//! copied into the mip (one extra copy per level), so every dispatch runs as its own pass
//! (`2n` passes, 2 for one level). Both give the same pixels up to the fused chain's f32
//! intermediates (a test pins ≤ 0.5 % rel RMSE between them).
//!
//! ## `max_mip_dimension`
//! [`Glow::max_mip_dimension`] (default `Some(512)` in every preset; `Some` in `[1, 16384]`,
//! else `InvalidParameter`) caps the larger side of level 1, like Bevy's
//! `Bloom::max_mip_dimension`. When the target is larger than `2m` on a side, level 1 is the
//! target reduced by `f` = [`first_mip_factor`], the smallest power of two ≥ 2 with
//! `ceil(size / f) ≤ m` on both axes (e.g. 1920×1080, m = 512 → f = 4, 480×270); later levels
//! halve as before ([`mip_sizes_max`]), still ≥ 1×1 at any size. `down1` then takes 8×8
//! outputs a workgroup of 256 invocations: it fills a 20×20 shared-memory tile with the means
//! of `(f/2)×(f/2)` target blocks (each texel read once, sanitized and prefiltered first, or
//! without a threshold `(f/4)²` checked bilinear samples; the copy is written while loading),
//! replaces it by its 2×2 means and applies the same 13 taps and Karis weights: the f = 2
//! filter with every step scaled by `f/2`, so level-1 texel `X` covers target texels
//! `f·X .. f·X + f − 1`. The composite maps pixel `x` to level-1 coordinate `(x + 0.5) / f`
//! (exact, `ldexp`). The bloom keeps its shape with every width scaled by `f/2`
//! (`σ_k² = (f/2)² · 4.5 (4^k − 1)/3`, see `sfumato_lab::glow::reference`); the chain memory
//! and level traffic drop by ≈ `4/f²`; full-resolution traffic is unchanged. Each of down1's
//! invocations loads ≈ `f²/4 · 400/256` texels.
//!
//! ## CPU
//! Warm frames allocate nothing in the node: the resource and plan keys are compared in place
//! (levels in a reused `Vec`, the pipeline features as a `Copy` struct), the uniform bytes go
//! through a reused buffer, and Classic's tap table is rebuilt only when `taps` or `radius`
//! change. The node keeps the plans (bind groups) of the last two color views, so hosts that
//! alternate two main textures (Bevy) rebuild nothing on warm frames.
//!
//! # Kernels and bounds
//! See `sfumato_lab::glow::reference`: Classic is measured against the same taps in f64; Bloom
//! against `(1/n) Σ_k G_{σ_k} ∗ P` with `σ_k² = 4.5 (4^k − 1)/3` px² (times `(f/2)²` with a
//! `max_mip_dimension` that reduces level 1 by `f`). Measured times: BENCHMARKS.md.

mod gpu;
mod node;
mod passes;
mod plan;
mod settings;

use std::sync::Arc;

pub use node::GlowNode;
pub use plan::classic_offsets;
pub use settings::{
    first_mip_factor, mip_sizes, mip_sizes_max, Glow, GlowComposite, GlowTier, MipFormat, F16_MAX,
    MAX_MIPS, MAX_MIP_DIMENSION, MAX_TAPS,
};

use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::NoiseVolume;

const GLOW_SLOTS: &[Slot] = &[Slot::HdrColor];

/// Glow: one [`GlowNode`] per view entity with [`Glow`]; reads and writes the HDR color, last
/// before tonemapping; no depth, no noise.
impl Effect for Glow {
    const NAME: &'static str = "glow";
    const SPAN: &'static str = "sfumato_glow";
    const STAGE: Stage = Stage::Glow;
    type Inputs = ();
    type Node = GlowNode;

    fn reads(&self) -> &'static [Slot] {
        GLOW_SLOTS
    }

    fn writes(&self) -> &'static [Slot] {
        GLOW_SLOTS
    }

    fn validate(&self, _: &()) -> Result<()> {
        Glow::validate(self)
    }

    fn create(&self, _: &(), _: Option<Arc<NoiseVolume>>) -> Result<GlowNode> {
        GlowNode::new(*self)
    }

    fn update(&self, _: &(), node: &mut GlowNode) -> Result<()> {
        if node.params() != self {
            node.set_params(*self)?;
        }
        Ok(())
    }
}
