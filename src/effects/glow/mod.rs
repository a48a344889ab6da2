//! Glow (seed: "Glow") and firefly-safe HDR bloom, every full-screen pass in compute.
//!
//! The node reads the host's HDR color (or a separate glow source set with
//! [`GlowNode::set_glow_source`], e.g. emissive only) and writes the color with glow added.
//! Parameters: [`Glow`] (a `Resource` for the scene, a `Component` for hosts that keep it per
//! camera), presets [`Glow::NATURAL`] (the default), [`Glow::CLASSIC`], [`Glow::THRESHOLDED`],
//! [`Glow::NATURAL_RG11B10`]. `intensity == 0` records no pass.
//!
//! # Why a copy of the color
//! A compute pass cannot sample and storage-write the same texture, so the composite reads the
//! original color from a node-owned copy (the host's format, sanitized: non-finite → 0, clamped
//! to ±65504). Bloom fuses the copy into its first downsample (each workgroup writes the texels
//! it owns while it loads them into shared memory: one extra full-resolution write); Classic
//! has no earlier pass, so it runs a copy pass first (one read + one write).
//!
//! # Classic (the seed's glow): 2 passes
//! `copy` (read + write, the floor), then `blur`: `out = base · copy + intensity · Σ_i w_i ·
//! max(bilinear(src, p + o_i), 0)` with `taps` bilinear taps on a Vogel (golden-angle) disk of
//! `radius` px, equal weights, clamp-to-edge. Cost: 1 full-res read + `taps` bilinear fetches
//! (cached) + 1 write per pixel; it is fetch-bound for large `taps`.
//!
//! # Bloom: `2·n` passes for `n` levels
//! An exact 2× pyramid with clamp-to-edge (texel `X` of level `k` covers texels `2X`, `2X+1` of
//! level `k−1`), so every level of every size is ≥ 1×1 and odd sizes need no special case.
//! - `down1`: 8×8 workgroups load a 20×20 tile of the target into shared memory (each texel read
//!   once, sanitized and soft-knee prefiltered per texel), write the interior texels to the
//!   copy, and apply the 13-tap filter (Jimenez 2014: 5 groups of four 2×2 means, weights 0.5
//!   and 4 × 0.125); with `firefly_guard` each group is weighted by `1 / (1 + luma)` (Karis).
//!   Cost ≈ 1 full-res read + 1 full-res write + ¼ (level-1) write.
//! - `down2..n`: the same 13 taps as bilinear samples at texel corners (exact 2×2 means).
//! - `up{n−1}..1`: `U_k = D_k + tent3×3(U_{k+1})` (9 bilinear samples of the coarser level).
//! - `composite`: 16×16 workgroups load a 12×12 tile of level 1 into shared memory, evaluate the
//!   tent at full resolution from it (no texture fetches beyond the tile), and write
//!   `base_scale · copy + (intensity / n) · tent(U_1)`. Cost ≈ 1 full-res read + 1 write.
//!
//! Full-resolution traffic is therefore ≈ 2 reads + 2 writes (the floor is 1 + 1); the levels add
//! ⅓ of a full-res image at the mip format. `Rg11b10Ufloat` chains halve the chain memory; core
//! wgpu cannot storage-write that format, so each level is packed into a staging buffer and
//! copied into the mip (one extra copy per level).
//!
//! # Kernels and bounds
//! See [`reference`]: Classic is measured against the same taps in f64; Bloom against
//! `(1/n) Σ_k G_{σ_k} ∗ P` with `σ_k² = 4.5 (4^k − 1)/3` px². NaN/±Inf source texels count
//! as 0 (they do not spread), the color passes through sanitized (a NaN color pixel becomes the
//! glow alone), and every output value lies in `[-65504, 65504]`.

mod bench;
mod node;
pub mod reference;
mod settings;
mod stability;

use std::sync::Arc;

use bevy_ecs::world::World;

pub use bench::{bench_glow, bench_scene};
pub use node::{classic_offsets, BloomParams, ClassicParams, GlowNode};
pub use settings::{
    mip_sizes, Glow, GlowComposite, GlowTier, MipFormat, F16_MAX, MAX_MIPS, MAX_TAPS,
};
pub use stability::{render_glow, stability_cases};

use crate::error::Result;
use crate::node::EffectNode;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};
use crate::scene::SceneEffect;

/// The glow effect as the scene builder sees it: one [`GlowNode`] when the world holds a
/// [`Glow`] resource, nothing otherwise. Glow reads no noise volume.
pub struct GlowSceneEffect;

impl SceneEffect for GlowSceneEffect {
    fn name(&self) -> &'static str {
        "glow"
    }

    fn noise_request(&self, world: &mut World) -> Result<Option<NoiseVolumeDesc>> {
        if let Some(g) = world.get_resource::<Glow>() {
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
        match world.get_resource::<Glow>() {
            Some(g) => Ok(vec![Box::new(GlowNode::new(*g)?)]),
            None => Ok(Vec::new()),
        }
    }
}
