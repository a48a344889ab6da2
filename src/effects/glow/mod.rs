//! Glow (seed: "Glow") and firefly-safe HDR bloom, every full-screen pass in compute.
//!
//! The node reads the host's HDR color (or a separate glow source set with
//! [`GlowNode::set_glow_source`], e.g. emissive only) and writes the color with glow added.
//! Parameters: [`Glow`] (a component on the view entity), presets [`Glow::NATURAL`] (the default), [`Glow::CLASSIC`], [`Glow::THRESHOLDED`],
//! [`Glow::NATURAL_RG11B10`]. `intensity == 0` records no pass.
//!
//! # In place, or through a copy of the color
//! The composite reads and writes the color. Where the host declares that the color may be
//! bound `read_write` ([`FrameTargets::with_color_read_write`]; the Bevy plugin and
//! [`Offscreen`](crate::harness::Offscreen) set it where the device can),
//! Bloom composites in place: each invocation loads its own pixel from the `read_write` storage
//! binding and stores the result, and the node owns no full-resolution texture. Otherwise a
//! compute pass cannot sample and storage-write the same texture, so the composite reads the
//! original color from a node-owned copy (the host's format, sanitized: non-finite → 0,
//! clamped to ±65504): Bloom fuses the copy into its first downsample (each workgroup writes
//! the texels it owns while it loads them into shared memory: one extra full-resolution
//! write). Both paths give the same pixels. Classic's blur reads the neighbours of the pixel it
//! writes, so it always runs a copy pass first (one read + one write).
//!
//! [`FrameTargets::with_color_read_write`]: crate::node::FrameTargets::with_color_read_write
//! [`FrameTargets::with_rg11b10_storage`]: crate::node::FrameTargets::with_rg11b10_storage
//!
//! # Classic (the seed's glow): 2 passes
//! `copy` (read + write, the floor), then `blur`: `out = base · copy + intensity · Σ_i w_i ·
//! max(bilinear(src, p + o_i), 0)` with `taps` bilinear taps on a Vogel (golden-angle) disk of
//! `radius` px, equal weights, clamp-to-edge. Cost: 1 full-res read + `taps` bilinear fetches
//! (cached) + 1 write per pixel; it is fetch-bound for large `taps`.
//!
//! # Bloom: one compute pass of dispatches (Rgba16Float mips: 5 for the default 5 levels)
//! An exact 2× pyramid with clamp-to-edge (texel `X` of level `k` covers texels `2X`, `2X+1` of
//! level `k−1`), so every level of every size is ≥ 1×1 and odd sizes need no special case.
//! All dispatches sit in one compute pass `bloom` (wgpu orders each dispatch's storage writes
//! before the next one's reads; on an H100 a dependent dispatch costs ≈ 2.7 µs, a pass
//! boundary ≈ 7.5 µs):
//! - `down1`: 32×8 workgroups (a warp reads one row of shared memory: no bank conflicts)
//!   compute the 2×2 means the 13 taps read straight from the target over a 68×20-texel tile
//!   (`textureGather` of the 2×2 texels per mean; `textureLoad` for `Rgba32Float` sources;
//!   each texel sanitized and soft-knee prefiltered before the mean), store each mean once in
//!   shared memory (7.5 KiB) and apply the 13-tap filter (Jimenez 2014: 5 groups of four 2×2
//!   means, weights 0.5 and 4 × 0.125); with `firefly_guard` each group is weighted by
//!   `1 / (1 + luma)` (Karis). Without a threshold (the default) each mean is first taken as
//!   one bilinear sample at the block's shared corner, kept where every channel lies in
//!   `[0, F16_MAX]` and otherwise recomputed from the gathers (so a NaN, infinite or negative
//!   texel still counts as 0). Without `read_write` the workgroup also writes its 64×16 target
//!   texels to the copy. Cost ≈ 1 full-res read (+ 1 full-res write through a copy) + ¼
//!   (level-1) write.
//! - the levels 2..n: `D_k` is the same 13 taps over `D_{k−1}` as bilinear samples at texel
//!   corners (exact 2×2 means), and `U_k = D_k + tent3×3(U_{k+1})`, `U_n = D_n`, sums the
//!   levels back up to `U_1`. One dispatch per level and direction would be `2n − 2` small
//!   dependent dispatches, and on an H100 each dependency costs ≈ 2.7–4 µs, more than most of
//!   these levels' work. With Rgba16Float mips and n ≥ 4 the chain fuses some of them (each
//!   workgroup computes the halo it needs of the intermediate level itself, every level's
//!   coordinates clamped to its extent as clamp-to-edge does, and keeps that level in shared
//!   memory as f32; 8×8 outputs per workgroup for the down steps, 16×16 for the up steps):
//!   `down2-3`, `down4-5`, … write two levels each (the 20×20 finer texels under the 8×8
//!   coarser ones, from a grid of 22×22 + 21×21 2×2 means of the level below in shared
//!   memory: one bilinear sample per mean, 925 where 13 taps a texel take 5200), one `down`
//!   alone where one is left before the tail; `tail(n−1)-n`
//!   computes `D_{n−1}` (20×20) and `D_n` (8×8) in shared memory and writes `U_{n−1}`;
//!   `up(k+m)-(k+1)` writes `U_k` from `U_{k+m}` for up to m = 3 steps, with the texels of
//!   `U_{k+m−1}..U_{k+1}` under its 16×16 outputs in shared memory (12×12, 10×10: a coarser
//!   level's region is about half the finer one's plus the tent's reach; the tent's 4×4 texel
//!   weights read from there); the last chain may end at `U_1`. Default 5 levels: `down1`,
//!   `down2-3`, `tail4-5`, `up3-1`, `composite` (5 dispatches instead of 10; on an H100 at
//!   1920×1080, level 1 at 480×270, 0.0532 ms); `D_4`, `D_5`, `U_2`, `U_3` get no texture.
//!   6 levels: `down1`, `down2-3`, `down4`, `tail5-6`, `up4-2`, `up1`, `composite` (7
//!   instead of 12; on an H100 at 1920×1080 0.0665 against 0.0862 ms from a halved
//!   target). Chains of 3 levels or fewer are not fused (their fused levels would be large
//!   enough that the redundant halos cost more than the dependencies saved).
//!   The fused chain gives the unfused one's pixels up to the f16 rounding of its levels (a
//!   test pins ≤ 4e-3 of the peak on odd and thin sizes).
//!   The tent of 9 bilinear samples of the coarser level is evaluated as 4: its 1D texel
//!   weights are the outer product of two 4-tap kernels, and each pair of taps is one linear
//!   sample at the pair's weighted position (hardware sample positions carry 8 fractional bits
//!   on most GPUs, so the split is exact to ~2⁻⁹; the H100 bench row moved from 0.40 % to
//!   0.45 % rel RMSE). `U_1` is Rgba16Float in every chain.
//! - `composite`: one invocation per pixel, `base_scale · color + (intensity / n) ·
//!   tent(U_1)` with the tent as the same 4 bilinear samples of `U_1` (of `D_1` with one
//!   level), no workgroup memory. Cost ≈ 1 full-res read + 1 write + 4 cached samples. (On an
//!   H100 at 1920×1080 it takes ≈ 0.012 ms; 4×4 pixels an invocation from point loads of
//!   `U_1`, fewer texture instructions, took 0.080; an earlier composite, 32×32-pixel workgroups
//!   building a tile of `U_1` from `D_1` and `U_2` in shared memory, took ≈ 0.050.)
//!
//! Full-resolution traffic is therefore ≈ 2 reads + 1 write in place (2 + 2 through the copy;
//! the floor is 1 + 1); the levels add writes of ≈ 0.58 of a full-res image at the mip format
//! (`D_1..D_n` ≈ ⅓, `U_1..U_{n−1}` ≈ ¼) and about as much in reads. `Rg11b10Ufloat` chains
//! halve the memory and traffic of `D_1..D_n` and `U_2..U_{n−1}`. Where the host declares
//! that the device can storage-write the format ([`FrameTargets::with_rg11b10_storage`];
//! [`crate::node::storage_write_supported`] asks the adapter; the Bevy plugin sets it by
//! itself) they store their levels directly and run the same fused single pass as
//! Rgba16Float chains (each stored texel clamped to the format's largest finite value and
//! rounded to its 6/6/5 mantissa bits in the shader, so the store's own rounding mode does not
//! matter). Otherwise (core wgpu has no storage writes for the format) each level is packed
//! into a staging buffer and copied into the mip (one extra copy per level), so every dispatch
//! runs as its own pass (`down1..n`, `up(n−1)..up1`, `composite`: `2n` passes in all, 2 for
//! one level). Both give the same pixels up to the fused chain's f32 intermediates (a test
//! pins ≤ 0.5 % rel RMSE between them).
//!
//! ## `max_mip_dimension`
//! [`Glow::max_mip_dimension`] (default `Some(512)` in every preset; `Some` in `[1, 16384]`, else
//! `InvalidParameter`) caps the larger side of level 1, like Bevy's
//! `Bloom::max_mip_dimension`. When the target is larger than `2m` on a side, level 1 is the
//! target reduced by `f` = [`first_mip_factor`], the smallest power of two ≥ 2 with
//! `ceil(size / f) ≤ m` on both axes (e.g. 1920×1080, m = 512 → f = 4, 480×270); later levels
//! halve as before ([`mip_sizes_max`]), still ≥ 1×1 at any size. `down1` (def `FIRST_BOX`,
//! 8×8 outputs per workgroup of 256 invocations) fills a 20×20 shared-memory tile with the means of
//! `(f/2)×(f/2)` target blocks (each texel read once, sanitized and prefiltered first; the
//! fused copy is written while loading), replaces it by its 2×2 means and applies the same 13 taps
//! and Karis weights (one per group of four taps) to that tile: the f = 2 filter with every step
//! scaled by `f/2`, so level-1 texel `X` covers target texels `f·X .. f·X + f − 1` and f = 2 is
//! exactly the default path. The composite maps pixel `x` to level-1 coordinate `(x + 0.5) / f`
//! (exact, `ldexp`). The bloom keeps its shape with every width
//! scaled by `f/2` (`σ_k² = (f/2)² · 4.5 (4^k − 1)/3`, see [`reference`](mod@reference)); the
//! passes stay the same, the chain memory and level traffic drop by ≈ `4/f²`; full-resolution
//! traffic is unchanged (down1 still reads every texel, and copies it without `read_write`;
//! the composite writes every pixel). Each of down1's invocations loads ≈ `f²/4 · 400/256`
//! texels (four per level-1 texel of its workgroup's 8×8 and the halo); 16×16 outputs a
//! workgroup (a 36×36 tile, 5.1 tile texels an invocation, a quarter of the workgroups) took
//! 0.0231 ms at 1920×1080 on an H100 where 8×8 take 0.0167 (dispatch scopes). Very small
//! maxima (f ≥ 16 at the target size) leave it few workgroups to spread that read over.
//!
//! ## CPU
//! Warm frames allocate nothing in the node: the resource and plan keys are compared in place
//! (levels in a reused `Vec`, shader defs as bits), the uniform bytes go through a reused
//! buffer, and Classic's tap table is rebuilt only when `taps` or `radius` change. The node
//! keeps the plans (bind groups) of the last two color views, so hosts that alternate two
//! main textures (Bevy) rebuild nothing on warm frames.
//!
//! # Kernels and bounds
//! See [`reference`](mod@reference): Classic is measured against the same taps in f64; Bloom
//! against `(1/n) Σ_k G_{σ_k} ∗ P` with `σ_k² = 4.5 (4^k − 1)/3` px² (times `(f/2)²` with a
//! `max_mip_dimension` that reduces level 1 by `f`). NaN/±Inf source texels count
//! as 0 (they do not spread), the color passes through sanitized (a NaN color pixel becomes the
//! glow alone), and every output value lies in `[-65504, 65504]`.

mod bench;
mod gpu;
mod node;
mod plan;
pub mod reference;
mod settings;
mod stability;

use std::sync::Arc;

use bevy_ecs::world::World;

pub use bench::{bench_glow, bench_scene};
pub use gpu::{BloomParams, ClassicParams};
pub use node::GlowNode;
pub use plan::classic_offsets;
pub use settings::{
    first_mip_factor, mip_sizes, mip_sizes_max, Glow, GlowComposite, GlowTier, MipFormat, F16_MAX,
    MAX_MIPS, MAX_MIP_DIMENSION, MAX_TAPS,
};
pub use stability::{
    render_glow, render_glow_in_place, render_glow_with, stability_cases, RenderOptions,
};

use crate::error::Result;
use crate::node::EffectNode;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};
use crate::scene::SceneEffect;

/// The glow effect as the scene builder sees it: one [`GlowNode`] per [`Glow`] component (one
/// per view entity), nothing without. Glow reads no noise volume.
pub struct GlowSceneEffect;

impl SceneEffect for GlowSceneEffect {
    fn name(&self) -> &'static str {
        "glow"
    }

    fn noise_request(&self, world: &mut World) -> Result<Option<NoiseVolumeDesc>> {
        for g in world.query::<&Glow>().iter(world) {
            g.validate()?;
        }
        Ok(None)
    }

    fn build(
        &self,
        world: &mut World,
        _device: &wgpu::Device,
        _noise: Option<&Arc<NoiseVolume>>,
    ) -> Result<Vec<Box<dyn EffectNode>>> {
        let glows: Vec<Glow> = world.query::<&Glow>().iter(world).copied().collect();
        glows
            .into_iter()
            .map(|g| Ok(Box::new(GlowNode::new(g)?) as Box<dyn EffectNode>))
            .collect()
    }
}
