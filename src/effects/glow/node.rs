//! The glow node: GPU resources, pipelines, bind groups and the passes it records.

use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::node::{
    compute_pass, EffectNode, FrameTargets, NodeStats, PipelineCache, PipelineKey, PrepareContext,
    Slot,
};
use crate::shader::{ShaderDef, ShaderDefs};

use super::settings::{
    first_mip_factor, mip_sizes_into, mip_sizes_max, Glow, GlowTier, MipFormat, MAX_MIPS, MAX_TAPS,
};

const BLOOM_PATH: &str = "wgsl/glow/bloom.wgsl";
const BLOOM_SRC: &str = include_str!("../../../wgsl/glow/bloom.wgsl");
const CLASSIC_PATH: &str = "wgsl/glow/classic.wgsl";
const CLASSIC_SRC: &str = include_str!("../../../wgsl/glow/classic.wgsl");

/// Uniform of one bloom pass. Must be kept in sync with `Params` in `wgsl/glow/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Zeroable, bytemuck::Pod)]
pub struct BloomParams {
    /// Size of the level read (texels).
    pub src_size: [u32; 2],
    /// Size of the level written (texels).
    pub dst_size: [u32; 2],
    /// 1 / `src_size`.
    pub inv_src: [f32; 2],
    /// Composite: multiplier of the upsampled chain (intensity / levels).
    pub glow_scale: f32,
    /// Composite: multiplier of the color (1 or 1 − intensity).
    pub base_scale: f32,
    /// Prefilter threshold.
    pub threshold: f32,
    /// Prefilter knee (threshold · softness).
    pub knee: f32,
    /// Rg11b10 staging buffer row stride in u32 words.
    pub row_words: u32,
    /// Reduction factor `f` of the first level (a power of two ≥ 2, see
    /// [`crate::effects::glow::first_mip_factor`]); read by `down1` and the composite only when
    /// `f > 2` (def `FIRST_BOX`).
    pub first_factor: u32,
    /// The fused dispatches' second level (texels): the coarser level they compute in shared
    /// memory (`tail`, `up` chains) or write (`down` pairs); 0 elsewhere.
    pub aux_size: [u32; 2],
    /// The third and fourth levels of an `up` chain of 3 or 4 steps (texels); 0 elsewhere.
    pub aux2_size: [u32; 2],
    /// See `aux2_size` (the tail level `t` in the tail chain).
    pub aux3_size: [u32; 2],
    /// The last level in the tail chain (texels); 0 elsewhere.
    pub aux4_size: [u32; 2],
}

/// Uniform of the classic passes. Must be kept in sync with `Params` in
/// `wgsl/glow/classic.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Zeroable, bytemuck::Pod)]
pub struct ClassicParams {
    /// Target size.
    pub size: [u32; 2],
    /// 1 / size.
    pub inv_size: [f32; 2],
    /// Taps used.
    pub taps: u32,
    /// Multiplier of the blurred glow (intensity).
    pub glow_scale: f32,
    /// Multiplier of the color.
    pub base_scale: f32,
    /// Padding.
    pub _pad: u32,
    /// Tap offsets in pixels (xy) and weights (z).
    pub offsets: [[f32; 4]; MAX_TAPS as usize],
}

/// Uniform slot stride (≥ every adapter's `min_uniform_buffer_offset_alignment`).
const SLOT: u64 = 256;

/// The tap offsets of the classic blur: a Vogel (golden-angle) disk of `taps` points, radius
/// `radius · sqrt((i + 0.5) / taps)`, angle `i · 2.39996…`, equal weights `1 / taps`.
pub fn classic_offsets(taps: u32, radius: f64) -> Vec<[f64; 3]> {
    (0..taps.max(1))
        .map(|i| classic_tap(i, taps, radius))
        .collect()
}

/// Tap `i` of [`classic_offsets`] (offset x, y in pixels, weight).
fn classic_tap(i: u32, taps: u32, radius: f64) -> [f64; 3] {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let n = f64::from(taps.max(1));
    let i = f64::from(i);
    let r = radius * ((i + 0.5) / n).sqrt();
    let a = i * golden;
    [r * a.cos(), r * a.sin(), 1.0 / n]
}

/// The classic tap table as the uniform holds it, kept in the node and rebuilt only when `taps`
/// or `radius` change (no CPU allocation on warm frames).
struct ClassicTable {
    taps: u32,
    radius_bits: u32,
    offsets: [[f32; 4]; MAX_TAPS as usize],
}

impl ClassicTable {
    fn new(taps: u32, radius: f32) -> Self {
        let mut offsets = [[0.0f32; 4]; MAX_TAPS as usize];
        for (i, o) in offsets.iter_mut().enumerate().take(taps.max(1) as usize) {
            let t = classic_tap(i as u32, taps, f64::from(radius));
            *o = [t[0] as f32, t[1] as f32, t[2] as f32, 0.0];
        }
        Self {
            taps,
            radius_bits: radius.to_bits(),
            offsets,
        }
    }
}

/// A separate glow source (e.g. emissive only) set with [`GlowNode::set_glow_source`].
struct GlowSource {
    view: wgpu::TextureView,
    format: wgpu::TextureFormat,
    size: [u32; 2],
}

/// What the textures depend on.
#[derive(Clone, Debug, PartialEq)]
struct ResKey {
    size: [u32; 2],
    color_format: wgpu::TextureFormat,
    tier: GlowTier,
    levels: Vec<[u32; 2]>,
    mip_format: MipFormat,
    /// Whether the node keeps a full-resolution copy of the color: Classic always, Bloom only
    /// when the color cannot be bound `read_write` ([`FrameTargets::color_read_write`]).
    copy: bool,
    /// Whether an Rg11b10 chain packs its levels into the staging buffer (the device cannot
    /// storage-write the format: [`FrameTargets::rg11b10_storage`] false).
    rg_staging: bool,
    /// How the chain fuses levels ([`BloomFusion::NONE`] for staged Rg11b10 chains).
    fusion: BloomFusion,
}

/// Node-owned textures, (re)allocated only when [`ResKey`] changes.
struct Resources {
    key: ResKey,
    /// The chain's dispatches (Bloom; empty for Classic).
    steps: Vec<Step>,
    copy_view: Option<wgpu::TextureView>,
    /// `D_k` and `U_k` by 0-based level, where a step writes them.
    down_views: Vec<Option<wgpu::TextureView>>,
    up_views: Vec<Option<wgpu::TextureView>>,
    down: Vec<Option<wgpu::Texture>>,
    up: Vec<Option<wgpu::Texture>>,
    staging: Option<wgpu::Buffer>,
    uniform: wgpu::Buffer,
    bytes: u64,
}

/// Which chain texture a pass copies its packed staging buffer into (Rg11b10).
#[derive(Clone, Copy)]
enum Chain {
    Down,
    Up,
}

/// A staging copy after a pass (Rg11b10): into level `.1` of chain `.0`, of size `.2`.
type StagingCopy = (Chain, u32, [u32; 2]);

/// One dispatch of the bloom chain. Levels are 0-based (`k` is `levels[k]`, 1-based level
/// `k + 1`); `D_k` is the downsample, `U_k` the upsampled sum (`U` of the last level is its `D`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    /// `D_0` from the target (prefilter, Karis, the fused copy).
    Down1,
    /// `D_k` from `D_{k−1}`.
    Down(usize),
    /// `D_k` and `D_{k+1}` from `D_{k−1}`.
    DownPair(usize),
    /// `U_k` from `D_{k−1}`, with `D_k` and `D_{k+1}` (the last level) in shared memory.
    Tail(usize),
    /// `U_k` and `D_{k−1}` from `D_{k−2}`, with `D_{k−1}`, `D_k` and `D_{k+1}` (the last level)
    /// in shared memory (4×4 outputs per workgroup).
    DeepTail(usize),
    /// `U_k` from `D_{k+2}` and `D_k..D_{k+2}`: `Tail(k + 3)` and `UpChain(k, 3)` in one
    /// dispatch (`D_{k+3}`, `D_{k+4}`, `U_{k+3}..U_{k+1}` in shared memory; the last level is
    /// `k + 4`).
    TailChain(usize),
    /// `U_k` from `U_{k+1}` and `D_k`.
    Up(usize),
    /// `U_k` from `U_{k+m}` (`m` in 2..=4, `.1`) and `D_k..D_{k+m−1}`, with
    /// `U_{k+1}..U_{k+m−1}` in shared memory.
    UpChain(usize, usize),
    /// The color plus `tent(U_0)` (`D_0` with one level).
    Composite,
}

impl Step {
    /// Its name in dispatch timing and pass labels (1-based levels).
    fn label(self) -> String {
        match self {
            Step::Down1 => "down1".into(),
            Step::Down(k) => format!("down{}", k + 1),
            Step::DownPair(k) => format!("down{}-{}", k + 1, k + 2),
            Step::Tail(k) => format!("tail{}-{}", k + 1, k + 2),
            Step::DeepTail(k) => format!("tail{}-{}", k, k + 2),
            Step::TailChain(k) => format!("tail{}-{}-up{}", k + 4, k + 5, k + 1),
            Step::Up(k) => format!("up{}", k + 1),
            Step::UpChain(k, m) => format!("up{}-{}", k + m, k + 1),
            Step::Composite => "composite".into(),
        }
    }

    /// Whether it writes `D` of level `k` to a texture.
    fn writes_down(self, k: usize) -> bool {
        match self {
            Step::Down1 => k == 0,
            Step::Down(j) => k == j,
            Step::DownPair(j) => k == j || k == j + 1,
            Step::DeepTail(j) => k + 1 == j,
            _ => false,
        }
    }

    /// The level whose `U` it writes.
    fn writes_up(self) -> Option<usize> {
        match self {
            Step::Tail(k)
            | Step::DeepTail(k)
            | Step::TailChain(k)
            | Step::Up(k)
            | Step::UpChain(k, _) => Some(k),
            _ => None,
        }
    }
}

/// Which levels of an Rgba16Float bloom chain share a dispatch (measurement knob,
/// [`GlowNode::set_fusion`]; staged Rg11b10 chains never fuse). Each workgroup of a fused dispatch
/// computes the halo it needs of the intermediate levels itself, so fusing trades a dependent
/// dispatch (≈ 2.7 µs on an H100) for redundant work and serial phases inside a workgroup.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BloomFusion {
    /// Levels 2..n−2 two per dispatch (`down2-3`, ...).
    pub down_pairs: bool,
    /// The last two levels and the first up step in one dispatch (`tail(n−1)-n`).
    pub tail: bool,
    /// 8×8 outputs per workgroup for the down pairs and the tail (else 16×16).
    pub small_tiles: bool,
    /// Up to this many up steps per dispatch (1: none fused; at most 4).
    pub max_up_chain: usize,
    /// Whether an up chain may end at `U_1` (else `up1` runs alone).
    pub chain_u1: bool,
    /// `down1` gathers each target texel once into shared memory and takes its 2×2 means
    /// from there (else each mean gathers its own 4 texels: every texel twice). Gather
    /// sources only (not `Rgba32Float`, not with `max_mip_dimension` reducing level 1 further).
    pub gather_once: bool,
    /// With `small_tiles`: the down pairs build their first level from a grid of 2×2 means of
    /// the level below (one bilinear sample each) instead of 13 samples a texel.
    pub means_grid: bool,
    /// With `small_tiles`: the tail does as `means_grid` (the tail chain always does).
    pub tail_grid: bool,
    /// The composite and the single up steps write 2×2 outputs per invocation (else one).
    pub px2: bool,
    /// With `tail` and `small_tiles`: the tail and an up chain of 3 after it in one dispatch
    /// (`tail5-6-up2` for 6 levels).
    pub tail_chain: bool,
    /// `down1`'s means and the means grid issue all their samples before storing any (else a
    /// loop of sample-then-store).
    pub unroll: bool,
    /// As `unroll` for the 8×8 tail's first level (its two texels' 26 samples) and the deep
    /// tail's (two texels at a time).
    pub tail_unroll: bool,
    /// `down1` takes 32×16 outputs per workgroup, two per invocation (8 rows apart), from
    /// 1173 means (4.6 per invocation) where 32×8 take 637 (2.5): less halo, half the
    /// workgroups. Not with `gather_once` (its tile would not fit 16 KiB).
    pub first_tall: bool,
    /// With `small_tiles`, not `tail_grid`: the tail takes 4×4 outputs per workgroup (its
    /// 16×16 texels of the first level one per invocation, no `tail_unroll`): four times the
    /// workgroups, one round of samples each.
    pub tail_tile4: bool,
    /// With `tail` and `small_tiles`: where the tail's level has at most
    /// [`DEEP_TAIL_MAX_TEXELS`], the tail starts one level earlier (`tail4-6` for 6 levels at
    /// 1920×1080: `D_4` from `D_3` in its workgroups, its own texels written), one dispatch
    /// fewer.
    pub deep_tail: bool,
    /// The up steps' and the composite's tents of bilinear samples from the two phases'
    /// constant pair positions and weights (`tent_pairs_2x`) instead of computing them per
    /// texel (4 divisions each). Not with `max_mip_dimension` reducing level 1 further.
    pub tent_2x: bool,
    /// `down1`'s gathered texels (an Rgba16Float source, whose finite values lie within
    /// ±F16_MAX) sanitized by one bit test a value (non-negative and finite ⇔ its bits ≤
    /// F16_MAX's) instead of a finiteness test and a clamp, and the in-place composite's
    /// Rgba16Float color by its finiteness test alone: the same values, fewer instructions.
    pub sanitize_bits: bool,
    /// `down1`'s 2×2 means as one bilinear sample at each block's shared corner (one texture
    /// instruction where the gathers take three), kept where every channel lies in
    /// `[0, F16_MAX]` and otherwise recomputed from the gathers: a NaN, infinite or negative
    /// texel that spoils its mean still counts as 0. A finite negative texel under a mean that
    /// stays non-negative lowers that mean (the gathers would count it as 0). Gather sources
    /// without a threshold only (the soft knee acts per texel), not with `gather_once`.
    /// With `max_mip_dimension` reducing level 1 by `f > 2` (a filterable source, no
    /// threshold), the same for the target's 2×2 blocks of each tile texel: `(f/4)²` checked
    /// samples where the loads take `(f/2)²` (at `f = 4` one, all issued before any check).
    pub bilinear_means: bool,
    /// The composite takes 4×4 pixels per invocation from the texels of `U_1` under them as
    /// point loads (36 at `f = 2`, 25 at `f = 4`: each pixel's tent as its separable 4×4
    /// texel weights) where the per-pixel composite takes 4 bilinear samples a pixel. Level 1
    /// at `f = 2` or `f = 4` only (else the per-pixel composite).
    pub composite_block: bool,
    /// With `max_mip_dimension` reducing level 1 by `f > 2`: `down1` takes 8×8 outputs per
    /// workgroup of 256 invocations (a 20×20 tile of block means, 1.6 an invocation) where
    /// 16×16 outputs take a 36×36 tile (5.1 an invocation): four times the workgroups, more
    /// halo. The same arithmetic.
    pub first_box_small: bool,
}

/// The largest tail level (texels) [`BloomFusion::deep_tail`] takes: its 4×4 tiles, each
/// computing 36×36 texels of the level before, stay within ~256 workgroups.
#[doc(hidden)]
pub const DEEP_TAIL_MAX_TEXELS: u32 = 64 * 64;

impl BloomFusion {
    /// The fusion with these fields, in their order, and the per-pass variants
    /// (`gather_once`, `means_grid`, `tail_grid`, `px2`, `tail_chain`, `unroll`,
    /// `tail_unroll`, `first_tall`, `tail_tile4`, `deep_tail`, `tent_2x`, `sanitize_bits`,
    /// `bilinear_means`, `composite_block`, `first_box_small`) off.
    pub const fn new(
        down_pairs: bool,
        tail: bool,
        small_tiles: bool,
        max_up_chain: usize,
        chain_u1: bool,
    ) -> Self {
        Self {
            down_pairs,
            tail,
            small_tiles,
            max_up_chain,
            chain_u1,
            gather_once: false,
            means_grid: false,
            tail_grid: false,
            px2: false,
            tail_chain: false,
            unroll: false,
            tail_unroll: false,
            first_tall: false,
            tail_tile4: false,
            deep_tail: false,
            tent_2x: false,
            sanitize_bits: false,
            bilinear_means: false,
            composite_block: false,
            first_box_small: false,
        }
    }

    /// `self` with the per-pass variants `gather_once`, `means_grid` (and `tail_grid`), `px2`
    /// set.
    pub const fn with_passes(self, gather_once: bool, means_grid: bool, px2: bool) -> Self {
        Self {
            gather_once,
            means_grid,
            tail_grid: means_grid,
            px2,
            ..self
        }
    }

    /// `self` with `unroll` and `tail_unroll` set.
    pub const fn with_unroll(self, unroll: bool) -> Self {
        Self {
            unroll,
            tail_unroll: unroll,
            ..self
        }
    }

    /// `self` with `tail_unroll` set.
    pub const fn with_tail_unroll(self, tail_unroll: bool) -> Self {
        Self {
            tail_unroll,
            ..self
        }
    }

    /// `self` with `sanitize_bits` set.
    pub const fn with_sanitize_bits(self, sanitize_bits: bool) -> Self {
        Self {
            sanitize_bits,
            ..self
        }
    }

    /// `self` with `bilinear_means` set.
    pub const fn with_bilinear_means(self, bilinear_means: bool) -> Self {
        Self {
            bilinear_means,
            ..self
        }
    }

    /// `self` with `composite_block` set.
    pub const fn with_composite_block(self, composite_block: bool) -> Self {
        Self {
            composite_block,
            ..self
        }
    }

    /// `self` with `first_box_small` set.
    pub const fn with_first_box_small(self, first_box_small: bool) -> Self {
        Self {
            first_box_small,
            ..self
        }
    }

    /// `self` with `tent_2x` set.
    pub const fn with_tent_2x(self, tent_2x: bool) -> Self {
        Self { tent_2x, ..self }
    }

    /// `self` with `deep_tail` set.
    pub const fn with_deep_tail(self, deep_tail: bool) -> Self {
        Self { deep_tail, ..self }
    }

    /// `self` with `tail_tile4` set.
    pub const fn with_tail_tile4(self, tail_tile4: bool) -> Self {
        Self { tail_tile4, ..self }
    }

    /// `self` with `first_tall` set.
    pub const fn with_first_tall(self, first_tall: bool) -> Self {
        Self { first_tall, ..self }
    }

    /// `self` with `tail_grid` set.
    pub const fn with_tail_grid(self, tail_grid: bool) -> Self {
        Self { tail_grid, ..self }
    }

    /// `self` with `tail_chain` set.
    pub const fn with_tail_chain(self, tail_chain: bool) -> Self {
        Self { tail_chain, ..self }
    }

    /// Only the variants that do not fuse levels (`gather_once`, `px2`, `unroll`,
    /// `first_tall`, `tent_2x`, `sanitize_bits`, `bilinear_means`, `composite_block`,
    /// `first_box_small`) of `self`: what staged Rg11b10 chains use.
    const fn unfused(self) -> Self {
        Self::NONE
            .with_passes(self.gather_once, false, self.px2)
            .with_unroll(self.unroll)
            .with_first_tall(self.first_tall)
            .with_tent_2x(self.tent_2x)
            .with_sanitize_bits(self.sanitize_bits)
            .with_bilinear_means(self.bilinear_means)
            .with_composite_block(self.composite_block)
            .with_first_box_small(self.first_box_small)
    }

    /// One dispatch per level and direction, no per-pass variant.
    pub const NONE: Self = Self::new(false, false, false, 1, false);
    /// Everything fused that can be (16×16 tiles, no per-pass variant).
    pub const ALL: Self = Self::new(true, true, false, 4, true);
}

/// The fusion Rgba16Float chains use: down pairs (from the means grid) and the tail on 8×8
/// tiles, up chains of up to 3 steps (`chain_u1`: the last may end at `U_1`), samples issued
/// before the stores (`unroll`), `down1`'s 2×2 means as bilinear samples (`bilinear_means`) and,
/// where level 1 is reduced by f > 2, on 8×8 outputs a workgroup (`first_box_small`). Measured on
/// an H100 at 1920×1080 (BENCHMARKS.md, `bloom_max_mip_dim` and `bloom_fusion` rows): the
/// default 5 levels under a 512 px first level in 0.0532 ms (0.0606 with 16×16 `down1` tiles,
/// 0.0548 with `up1` alone); 6 levels from a halved target 0.0665 (0.0709 without
/// `bilinear_means`) against 0.0862 unfused. 16×16 tiles leave the small levels too few
/// workgroups, and the other per-pass variants (`gather_once`, `px2`, `tail_grid`,
/// `tail_chain`, `deep_tail`, `first_tall`) measured slower, `composite_block` 2× slower (its
/// 16 pixels an invocation); `tail_tile4`, `tent_2x`, `sanitize_bits` and the tail without
/// `tail_unroll` within the run-to-run spread (~1.5 µs). (A cascade of `down1` through the
/// tail in one dispatch, tiles handed on by atomic counters, measured 2.7× to 3.2× slower on
/// an H200 and was removed.)
#[doc(hidden)]
pub const DEFAULT_FUSION: BloomFusion = BloomFusion::new(true, true, true, 3, true)
    .with_passes(false, true, false)
    .with_tail_grid(false)
    .with_unroll(true)
    .with_bilinear_means(true)
    .with_first_box_small(true);

/// The fusion the measurement sweeps vary from (bench `bloom_fusion` `base…` rows, the 6-level
/// `bloom_max_mip_dim` rows, the `overhead` example): [`DEFAULT_FUSION`] without `chain_u1`,
/// `bilinear_means` and `first_box_small`, the default until those were measured faster.
#[doc(hidden)]
pub const BASE_FUSION: BloomFusion = BloomFusion::new(true, true, true, 3, false)
    .with_passes(false, true, false)
    .with_tail_grid(false)
    .with_unroll(true);

/// The dispatches of an `n`-level bloom, in order. [`BloomFusion::NONE`] (and every Rg11b10
/// chain): `down1..n`, `up(n−1)..1`, `composite` (`2n`). Fused: `down1`, the levels up to
/// n−2 (the tail's) or n two per dispatch with `down_pairs` (`down2-3`, ...; one alone where
/// one is left), `tail(n−1)-n` (writes `U_{n−1}`), then the up steps up to
/// `max_up_chain` per dispatch (`up4-1` writes `U_1` from `U_5`; with `chain_u1 == false` the
/// chains stop at `U_2` and `up1` runs alone), `composite`. Chains of 3 levels or fewer never
/// fuse.
fn bloom_steps(levels: &[[u32; 2]], f: BloomFusion) -> Vec<Step> {
    let n = levels.len();
    let mut v = vec![Step::Down1];
    // Three levels or fewer run unfused: their fused levels would be 2 and 3, large enough that
    // the redundant halos cost more than the dependencies saved (on an H100, 3 levels with a
    // 16×16 tail: 0.0670 against 0.0644 ms).
    let f = if n >= 4 { f } else { BloomFusion::NONE };
    // the tail takes the last two levels (it reads D of level n−3, 0-based)
    let tail = f.tail;
    // the deep tail also takes the level before (it reads D of level n−4, 0-based)
    let deep = tail
        && f.small_tiles
        && f.deep_tail
        && n >= 4
        && u64::from(levels[n - 2][0]) * u64::from(levels[n - 2][1])
            <= u64::from(DEEP_TAIL_MAX_TEXELS);
    let downs_end = if deep {
        n - 3
    } else if tail {
        n - 2
    } else {
        n
    };
    let mut k = 1;
    while k < downs_end {
        if f.down_pairs && k + 1 < downs_end {
            v.push(Step::DownPair(k));
            k += 2;
        } else {
            v.push(Step::Down(k));
            k += 1;
        }
    }
    // the level whose U is ready (the last level's U is its D)
    let mut k = if tail {
        v.push(if deep {
            Step::DeepTail(n - 2)
        } else {
            Step::Tail(n - 2)
        });
        n - 2
    } else {
        n.saturating_sub(1)
    };
    let last = usize::from(!f.chain_u1);
    while k > 0 {
        let m = f.max_up_chain.clamp(1, 4).min(k.saturating_sub(last));
        if m >= 2 {
            v.push(Step::UpChain(k - m, m));
            k -= m;
        } else {
            v.push(Step::Up(k - 1));
            k -= 1;
        }
    }
    v.push(Step::Composite);
    if f.tail_chain && f.small_tiles {
        // the tail and an up chain of 3 right after it share a dispatch
        if let Some(i) = v
            .windows(2)
            .position(|w| matches!(w, [Step::Tail(t), Step::UpChain(k, 3)] if *k + 3 == *t))
        {
            if let Step::UpChain(k, _) = v[i + 1] {
                v.splice(i..i + 2, [Step::TailChain(k)]);
            }
        }
    }
    v
}

/// One dispatch of a planned pass.
struct PlannedDispatch {
    /// Its name in dispatch timing (`down1`, `down2`.., `up2`.., `composite`, `copy`, `blur`).
    label: String,
    pipeline: wgpu::ComputePipeline,
    bind: wgpu::BindGroup,
    groups: [u32; 3],
}

/// One compute pass: its dispatches in order (wgpu orders the storage writes of one dispatch
/// before the reads of the next), then an optional staging copy (Rg11b10, single-dispatch
/// passes only).
struct PlannedPass {
    label: String,
    dispatches: Vec<PlannedDispatch>,
    copy_to: Option<StagingCopy>,
}

/// What the passes and bind groups depend on besides the textures (a change of [`ResKey`]
/// drops the plan). Compared every frame, field by field, without allocating.
struct PlanKey {
    color: wgpu::TextureView,
    source: Option<wgpu::TextureView>,
    /// Bit `i` set: def [`DEF_NAMES`]`[i]`.
    defs: u16,
}

/// The node-wide shader defs, by bit of [`PlanKey::defs`].
const DEF_NAMES: [&str; 9] = [
    "OUT_RGBA32F",
    "SEPARATE_SOURCE",
    "MANUAL_BILINEAR",
    "THRESHOLD",
    "KARIS",
    "MIP_RG11B10",
    "FIRST_BOX",
    "IN_PLACE",
    "MIP_STORE_RG11B10",
];

/// Bit of `IN_PLACE` in [`PlanKey::defs`].
const IN_PLACE_BIT: u32 = 7;

fn defs_of(bits: u16) -> ShaderDefs {
    DEF_NAMES
        .iter()
        .enumerate()
        .filter(|(i, _)| bits & (1 << i) != 0)
        .map(|(_, n)| (*n, ShaderDef::Bool(true)))
        .collect()
}

struct Plan {
    key: PlanKey,
    passes: Vec<PlannedPass>,
}

/// Plans kept for the last this many color views (hosts such as Bevy alternate two main
/// textures).
const PLANS_KEPT: usize = 2;

/// The glow node. Reads the host's HDR color (and optionally a separate glow source) and writes
/// the color with glow added, from compute passes: the color target must be `Rgba16Float` or
/// `Rgba32Float` with `STORAGE_BINDING | TEXTURE_BINDING`.
///
/// With [`FrameTargets::color_read_write`] (default false) Bloom composites in place and owns
/// no full-resolution texture; without it, it keeps a copy of the color (see the
/// [module docs](super)). Both give the same pixels. The plans (bind groups) of the last two
/// color views are kept, so a host alternating two textures rebuilds nothing when warm.
///
/// Nothing is allocated on the GPU until the first `prepare` with `intensity > 0`.
pub struct GlowNode {
    params: Glow,
    source: Option<GlowSource>,
    pipelines: PipelineCache<wgpu::ComputePipeline>,
    sampler: Option<wgpu::Sampler>,
    res: Option<Resources>,
    /// Plans of the last [`PLANS_KEPT`] color views (same resources), most recent last.
    plans: Vec<Plan>,
    plan_builds: u64,
    uniform_bytes: Vec<u8>,
    classic_table: Option<Box<ClassicTable>>,
    /// This frame's [`ResKey`], rebuilt in place (its `levels` keep their capacity).
    res_scratch: ResKey,
    /// How Rgba16Float chains fuse levels ([`GlowNode::set_fusion`]).
    fusion: BloomFusion,
    /// Measurement only: `down1` reads Rgba16Float sources with `textureLoad` too.
    probe_manual: bool,
}

impl GlowNode {
    /// Creates the node.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid parameters (before any GPU work).
    pub fn new(params: Glow) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            source: None,
            pipelines: PipelineCache::default(),
            sampler: None,
            res: None,
            plans: Vec::with_capacity(PLANS_KEPT),
            plan_builds: 0,
            uniform_bytes: Vec::new(),
            classic_table: None,
            res_scratch: ResKey {
                size: [0, 0],
                color_format: wgpu::TextureFormat::Rgba16Float,
                tier: GlowTier::Bloom,
                levels: Vec::with_capacity(MAX_MIPS as usize),
                mip_format: MipFormat::Rgba16Float,
                copy: true,
                rg_staging: false,
                fusion: BloomFusion::NONE,
            },
            fusion: DEFAULT_FUSION,
            probe_manual: false,
        })
    }

    /// Current parameters.
    pub fn params(&self) -> &Glow {
        &self.params
    }

    /// Replaces the parameters (any change is allowed; textures follow at the next `prepare`).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for invalid values; the old parameters stay.
    pub fn set_params(&mut self, params: Glow) -> Result<()> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// Uses `texture` (same size as the color target, `Rgba16Float` or `Rgba32Float`, with
    /// `TEXTURE_BINDING`) as the glow source instead of the color itself — the seed's "glow
    /// render" of only the glowing parts. `None` (default): the color is its own glow source.
    ///
    /// Non-finite texels of a separate source count as 0; with the classic tier and a filterable
    /// source they zero every bilinear tap that touches them.
    ///
    /// # Errors
    /// [`Error::UnsupportedFormat`] for other formats.
    pub fn set_glow_source(&mut self, texture: Option<&wgpu::Texture>) -> Result<()> {
        self.source = match texture {
            None => None,
            Some(t) => {
                let format = t.format();
                if !matches!(
                    format,
                    wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
                ) {
                    return Err(Error::UnsupportedFormat {
                        node: "glow",
                        format,
                        reason: "the glow source must be Rgba16Float or Rgba32Float",
                    });
                }
                Some(GlowSource {
                    view: t.create_view(&Default::default()),
                    format,
                    size: [t.width(), t.height()],
                })
            }
        };
        Ok(())
    }

    /// The bloom levels this node uses at `width × height` (after clamping `mips`, with
    /// [`Glow::max_mip_dimension`]).
    pub fn levels(&self, width: u32, height: u32) -> Vec<[u32; 2]> {
        mip_sizes_max(
            width,
            height,
            self.params.mips,
            self.params.max_mip_dimension,
        )
    }

    /// How many times the node built a plan (bind groups for one color view): for tests that
    /// check warm frames rebuild nothing. Starts at 0.
    #[doc(hidden)]
    pub fn plan_builds(&self) -> u64 {
        self.plan_builds
    }

    /// Measurement only: `true` makes `down1` read every source with `textureLoad` (the
    /// `Rgba32Float` path) instead of `textureGather`. Default false.
    #[doc(hidden)]
    pub fn set_probe_manual_loads(&mut self, manual: bool) {
        self.probe_manual = manual;
    }

    /// Measurement only: which levels of an Rgba16Float chain share a dispatch (default
    /// [`DEFAULT_FUSION`]; [`BloomFusion::NONE`]: one dispatch per level and direction, as
    /// staged Rg11b10 chains do).
    #[doc(hidden)]
    pub fn set_fusion(&mut self, fusion: BloomFusion) {
        self.fusion = fusion;
    }

    /// The dispatches of the current plan by label, in order (see [`GlowNode::planned_passes`]).
    #[doc(hidden)]
    pub fn planned_dispatches(&self) -> Vec<String> {
        if !self.params.is_active() {
            return Vec::new();
        }
        self.plans.last().map_or_else(Vec::new, |p| {
            p.passes
                .iter()
                .flat_map(|q| q.dispatches.iter().map(|d| d.label.clone()))
                .collect()
        })
    }

    /// The passes the node records with its current plan: (label, dispatches) in order; empty
    /// before the first `prepare` or while `intensity == 0`.
    #[doc(hidden)]
    pub fn planned_passes(&self) -> Vec<(String, usize)> {
        if !self.params.is_active() {
            return Vec::new();
        }
        self.plans.last().map_or_else(Vec::new, |p| {
            p.passes
                .iter()
                .map(|q| (q.label.clone(), q.dispatches.len()))
                .collect()
        })
    }

    /// The node-wide shader defs as [`PlanKey::defs`] bits (see [`DEF_NAMES`]).
    fn plan_defs(
        &self,
        color_format: wgpu::TextureFormat,
        size: [u32; 2],
        rw: bool,
        rg_staging: bool,
    ) -> u16 {
        let p = &self.params;
        let f32_color = color_format == wgpu::TextureFormat::Rgba32Float;
        let bloom = p.tier == GlowTier::Bloom;
        let rg = bloom && p.mip_format == MipFormat::Rg11b10Ufloat;
        let manual = self.probe_manual
            || match &self.source {
                Some(s) => s.format == wgpu::TextureFormat::Rgba32Float,
                None => f32_color,
            };
        [
            f32_color,
            bloom && self.source.is_some(),
            manual,
            bloom && p.threshold > 0.0,
            bloom && p.firefly_guard,
            rg_staging,
            bloom && first_mip_factor(size[0], size[1], p.max_mip_dimension) > 2,
            bloom && rw,
            rg && !rg_staging,
        ]
        .iter()
        .enumerate()
        .fold(0, |bits, (i, &on)| bits | (u16::from(on) << i))
    }

    fn ensure_resources(&mut self, device: &wgpu::Device, key: ResKey) {
        if matches!(&self.res, Some(r) if r.key == key) {
            return;
        }
        self.plans.clear();
        let [w, h] = key.size;
        let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
        let mut bytes = 0;
        let copy_view = key.copy.then(|| {
            let (_, view) = crate::node::texture_2d(
                device,
                "sfumato glow color copy",
                [w, h],
                key.color_format,
                usage,
            );
            let texel = key.color_format.block_copy_size(None).map_or(16, u64::from);
            bytes += u64::from(w) * u64::from(h) * texel;
            view
        });
        let (mut down, mut up, mut staging) = (Vec::new(), Vec::new(), None);
        let (mut down_views, mut up_views) = (Vec::new(), Vec::new());
        let mut steps = Vec::new();
        let slots;
        if key.tier == GlowTier::Bloom {
            steps = bloom_steps(&key.levels, key.fusion);
            let mip_usage = if key.rg_staging {
                wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::TEXTURE_BINDING
            } else {
                usage
            };
            // One texture per level a step writes: the levels halve with ceil (every level
            // ≥ 1×1), which a mip chain (floor) cannot hold.
            let mut make = |label: &'static str, [lw, lh]: [u32; 2], f16: bool| {
                let (format, usage, texel) = if f16 {
                    (wgpu::TextureFormat::Rgba16Float, usage, 8)
                } else {
                    (
                        key.mip_format.texture_format(),
                        mip_usage,
                        key.mip_format.bytes_per_texel(),
                    )
                };
                let (t, v) = crate::node::texture_2d(device, label, [lw, lh], format, usage);
                bytes += u64::from(lw) * u64::from(lh) * texel;
                (Some(t), Some(v))
            };
            for (k, &size) in key.levels.iter().enumerate() {
                let d = steps.iter().any(|s| s.writes_down(k));
                let (t, v) = if d {
                    make("sfumato glow down level", size, false)
                } else {
                    (None, None)
                };
                down.push(t);
                down_views.push(v);
                // U_0 is Rgba16Float whatever the mip format (the composite's only input)
                let (t, v) = if steps.iter().any(|s| s.writes_up() == Some(k)) {
                    make("sfumato glow up level", size, k == 0)
                } else {
                    (None, None)
                };
                up.push(t);
                up_views.push(v);
            }
            if key.rg_staging {
                let [lw, lh] = key.levels[0];
                let size = u64::from(padded_row(lw)) * u64::from(lh);
                staging = Some(device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("sfumato glow rg11b10 staging"),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                }));
                bytes += size;
            }
            slots = steps.len() as u64;
        } else {
            slots = (std::mem::size_of::<ClassicParams>() as u64).div_ceil(SLOT);
        }
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sfumato glow params"),
            size: slots * SLOT,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        bytes += uniform.size();
        self.res = Some(Resources {
            key,
            steps,
            copy_view,
            down_views,
            up_views,
            down,
            up,
            staging,
            uniform,
            bytes,
        });
    }

    fn pipeline(
        &mut self,
        cx: &mut PrepareContext<'_>,
        format: wgpu::TextureFormat,
        base: &ShaderDefs,
        pass: &'static str,
    ) -> Result<wgpu::ComputePipeline> {
        let mut defs = base.clone();
        defs.insert(pass, ShaderDef::Bool(true));
        let (path, src) = if pass.starts_with("PASS_CLASSIC") {
            defs.remove(pass);
            defs.insert(
                if pass == "PASS_CLASSIC_COPY" {
                    "PASS_COPY"
                } else {
                    "PASS_BLUR"
                },
                ShaderDef::Bool(true),
            );
            (CLASSIC_PATH, CLASSIC_SRC)
        } else {
            if pass != "PASS_COMPOSITE" {
                defs.insert("MIP_OUT", ShaderDef::Bool(true));
            }
            (BLOOM_PATH, BLOOM_SRC)
        };
        let first = pass == "PASS_DOWN_FIRST";
        // Keep only the defs a pass reads, so equal passes share one pipeline.
        if !first {
            defs.remove("KARIS");
            defs.remove("THRESHOLD");
            defs.remove("SEPARATE_SOURCE");
        }
        if pass == "PASS_COMPOSITE" {
            defs.remove("MIP_RG11B10");
            defs.remove("MIP_STORE_RG11B10");
        }
        if !first && pass != "PASS_COMPOSITE" {
            defs.remove("FIRST_BOX");
            defs.remove("IN_PLACE");
        }
        if defs.contains_key("IN_PLACE") {
            // no fused copy, so down1 reads only the glow source
            defs.remove("SEPARATE_SOURCE");
        }
        if pass == "PASS_DOWN_FIRST" || defs.contains_key("MEANS_GRID") {
            // the 13 taps from shared-memory means
            defs.insert("MEANS_13", ShaderDef::Bool(true));
        }
        if pass != "PASS_CLASSIC_BLUR" && !first {
            defs.remove("MANUAL_BILINEAR");
        }
        let key = PipelineKey {
            format,
            samples: 1,
            defs,
        };
        let device = cx.device;
        let composer = &mut *cx.composer;
        let p = self.pipelines.get_or_try_insert(key, |k| {
            let mut defs = k.defs.clone();
            // The copy and color formats are the same (the copy is in the host's format).
            if defs.contains_key("OUT_RGBA32F") {
                defs.insert("COPY_RGBA32F", ShaderDef::Bool(true));
            }
            let module = composer.create_module(device, path, src, &defs)?;
            Ok(
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("sfumato glow"),
                    layout: None,
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                }),
            )
        })?;
        Ok(p.clone())
    }

    /// Builds the passes and bind groups for `key` (this frame's color view) and keeps them as
    /// the most recent plan, dropping the oldest beyond [`PLANS_KEPT`].
    #[allow(clippy::needless_range_loop)] // `k` indexes levels, views and uniform slots together
    fn build_plan(
        &mut self,
        cx: &mut PrepareContext<'_>,
        targets: &FrameTargets<'_>,
        key: PlanKey,
    ) -> Result<()> {
        let format = targets.color_format();
        let base = defs_of(key.defs);
        let in_place = key.defs & (1 << IN_PLACE_BIT) != 0;
        let mut passes = Vec::new();
        let sampler = self
            .sampler
            .get_or_insert_with(|| {
                cx.device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("sfumato glow linear clamp"),
                    address_mode_u: wgpu::AddressMode::ClampToEdge,
                    address_mode_v: wgpu::AddressMode::ClampToEdge,
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    ..Default::default()
                })
            })
            .clone();
        let (tier, levels, steps, fusion) = match &self.res {
            Some(r) => (
                r.key.tier,
                r.key.levels.clone(),
                r.steps.clone(),
                r.key.fusion,
            ),
            None => return Err(not_prepared()),
        };
        let small_tiles = fusion.small_tiles;
        // whether down1 gathers an Rgba16Float source (not the Rgba32Float source's loads, not
        // FIRST_BOX's block means)
        let gathers = !base.contains_key("MANUAL_BILINEAR") && !base.contains_key("FIRST_BOX");
        let gather_once = fusion.gather_once && gathers;
        // down1's 2×2 means as bilinear samples: a filterable source (the gathers' or
        // FIRST_BOX's), not gather_once; the soft knee acts per texel, so no threshold
        let filterable = !base.contains_key("MANUAL_BILINEAR");
        let bilinear_means = fusion.bilinear_means
            && (gathers || filterable && base.contains_key("FIRST_BOX"))
            && !gather_once
            && !base.contains_key("THRESHOLD");
        let first_tall = fusion.first_tall && !gather_once && !base.contains_key("FIRST_BOX");
        let first_box_small = fusion.first_box_small && base.contains_key("FIRST_BOX");
        let tail4 = fusion.tail_tile4 && small_tiles && !fusion.tail_grid;
        let tile = if small_tiles { 8 } else { 16 };
        // outputs per invocation a side of the composite and the single up steps
        let px = if fusion.px2 { 2 } else { 1 };
        let px_groups = |[lw, lh]: [u32; 2]| [lw.div_ceil(16 * px), lh.div_ceil(16 * px), 1];
        let tiles = |[lw, lh]: [u32; 2]| [lw.div_ceil(tile), lh.div_ceil(tile), 1];
        let n = levels.len();
        let (w, h) = (targets.width(), targets.height());
        // the composite's 4×4-pixel blocks (8×8 invocations a workgroup): level 1 at f = 2 or 4
        let composite_block = fusion.composite_block
            && matches!(first_mip_factor(w, h, self.params.max_mip_dimension), 2 | 4);
        // Pipelines first (they borrow self mutably); only those the plan records.
        let pipes: Vec<wgpu::ComputePipeline> = if tier == GlowTier::Classic {
            vec![
                self.pipeline(cx, format, &base, "PASS_CLASSIC_COPY")?,
                self.pipeline(cx, format, &base, "PASS_CLASSIC_BLUR")?,
            ]
        } else {
            // U_0 is Rgba16Float in every chain: the steps writing it store it directly
            let mut direct = base.clone();
            direct.remove("MIP_RG11B10");
            direct.remove("MIP_STORE_RG11B10");
            // the down pairs and the tail (never level 0, never a staged Rg11b10 chain)
            let mut tiled = base.clone();
            if small_tiles {
                tiled.insert("SMALL_TILE", ShaderDef::Bool(true));
            }
            // the means grid: the pairs', the tail's, the tail chain's (always)
            let mut grid = tiled.clone();
            grid.insert("MEANS_GRID", ShaderDef::Bool(true));
            let mut tail_tex = tiled.clone();
            if fusion.unroll {
                grid.insert("UNROLL", ShaderDef::Bool(true));
            }
            if tail4 {
                tail_tex.insert("TAIL_TILE4", ShaderDef::Bool(true));
            } else if fusion.tail_unroll && small_tiles {
                // (the unrolled tail holds an 8×8 tile's 400 texels)
                tail_tex.insert("UNROLL", ShaderDef::Bool(true));
            }
            let mut deep = base.clone();
            if fusion.tail_unroll {
                deep.insert("UNROLL", ShaderDef::Bool(true));
            }
            let pair = if fusion.means_grid && small_tiles {
                &grid
            } else {
                &tiled
            };
            let tail = if fusion.tail_grid && small_tiles {
                &grid
            } else {
                &tail_tex
            };
            let mut first = base.clone();
            if gather_once {
                first.insert("GATHER_ONCE", ShaderDef::Bool(true));
            }
            if first_tall {
                first.insert("FIRST_TALL", ShaderDef::Bool(true));
            }
            if fusion.sanitize_bits && gathers {
                first.insert("SANITIZE_BITS", ShaderDef::Bool(true));
            }
            if fusion.unroll {
                first.insert("UNROLL", ShaderDef::Bool(true));
            }
            if bilinear_means {
                first.insert("BILINEAR_MEANS", ShaderDef::Bool(true));
            }
            if first_box_small {
                first.insert("FIRST_BOX_SMALL", ShaderDef::Bool(true));
            }
            let mut composite = base.clone();
            // the single up steps (U_0 stored directly)
            let (mut up0, mut up) = (direct.clone(), base.clone());
            if fusion.px2 {
                for d in [&mut composite, &mut up0, &mut up] {
                    d.insert("PX2", ShaderDef::Bool(true));
                }
            }
            if composite_block {
                composite.insert("COMPOSITE_BLOCK", ShaderDef::Bool(true));
            }
            // (the in-place composite's color load: an Rgba16Float color)
            if fusion.sanitize_bits && !base.contains_key("OUT_RGBA32F") {
                composite.insert("SANITIZE_BITS", ShaderDef::Bool(true));
            }
            // (the composite's level-1 coordinate is x / 2 only without FIRST_BOX)
            if fusion.tent_2x {
                for d in [&mut up0, &mut up] {
                    d.insert("TENT_2X", ShaderDef::Bool(true));
                }
                if !base.contains_key("FIRST_BOX") {
                    composite.insert("TENT_2X", ShaderDef::Bool(true));
                }
            }
            steps
                .iter()
                .map(|&s| match s {
                    Step::Down1 => self.pipeline(cx, format, &first, "PASS_DOWN_FIRST"),
                    Step::Down(_) => self.pipeline(cx, format, &base, "PASS_DOWN"),
                    Step::DownPair(_) => self.pipeline(cx, format, pair, "PASS_DOWN_PAIR"),
                    Step::Tail(_) => self.pipeline(cx, format, tail, "PASS_TAIL"),
                    Step::DeepTail(_) => self.pipeline(cx, format, &deep, "PASS_TAIL_DEEP"),
                    Step::TailChain(_) => self.pipeline(cx, format, &grid, "PASS_TAIL_CHAIN"),
                    Step::Up(k) => {
                        let defs = if k == 0 { &up0 } else { &up };
                        self.pipeline(cx, format, defs, "PASS_UP")
                    }
                    Step::UpChain(k, m) => {
                        let mut defs = if k == 0 { direct.clone() } else { base.clone() };
                        if fusion.tent_2x {
                            defs.insert("TENT_2X", ShaderDef::Bool(true));
                        }
                        match m {
                            3 => defs.insert("UP_CHAIN3", ShaderDef::Bool(true)),
                            4 => defs.insert("UP_CHAIN4", ShaderDef::Bool(true)),
                            _ => None,
                        };
                        self.pipeline(cx, format, &defs, "PASS_UP_CHAIN")
                    }
                    Step::Composite => self.pipeline(cx, format, &composite, "PASS_COMPOSITE"),
                })
                .collect::<Result<_>>()?
        };
        let res = self.res.as_ref().ok_or_else(not_prepared)?;
        let slot = |i: u64, size: u64| {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &res.uniform,
                offset: i * SLOT,
                size: wgpu::BufferSize::new(size),
            })
        };
        let tv = wgpu::BindingResource::TextureView;
        let entry = |binding: u32, resource| wgpu::BindGroupEntry { binding, resource };
        let source_view = key.source.as_ref().unwrap_or(&key.color);
        let dispatch = |label: String,
                        p: &wgpu::ComputePipeline,
                        entries: &[wgpu::BindGroupEntry<'_>],
                        groups: [u32; 3]| PlannedDispatch {
            label,
            pipeline: p.clone(),
            bind: cx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("sfumato glow"),
                layout: &p.get_bind_group_layout(0),
                entries,
            }),
            groups,
        };
        // a pass of one dispatch, named as the dispatch
        let single = |d: PlannedDispatch, copy_to| PlannedPass {
            label: d.label.clone(),
            dispatches: vec![d],
            copy_to,
        };
        if tier == GlowTier::Classic {
            let copy_view = res.copy_view.as_ref().ok_or_else(not_prepared)?;
            let size = std::mem::size_of::<ClassicParams>() as u64;
            let copy = dispatch(
                "copy".into(),
                &pipes[0],
                &[
                    entry(0, slot(0, size)),
                    entry(1, tv(&key.color)),
                    entry(2, tv(copy_view)),
                ],
                workgroups_2d(w, h),
            );
            passes.push(single(copy, None));
            let src = key.source.as_ref().unwrap_or(copy_view);
            let manual = base.contains_key("MANUAL_BILINEAR");
            let mut e = vec![
                entry(0, slot(0, size)),
                entry(1, tv(copy_view)),
                entry(2, tv(src)),
                entry(4, tv(&key.color)),
            ];
            if !manual {
                e.push(entry(3, wgpu::BindingResource::Sampler(&sampler)));
            }
            passes.push(single(
                dispatch("blur".into(), &pipes[1], &e, workgroups_2d(w, h)),
                None,
            ));
        } else {
            let psize = std::mem::size_of::<BloomParams>() as u64;
            let rg = res.key.rg_staging;
            let staging = res.staging.as_ref();
            let out_entry = |view| out_binding(rg, staging, view);
            let copy_view = if in_place {
                None
            } else {
                Some(res.copy_view.as_ref().ok_or_else(not_prepared)?)
            };
            let d_view = |k: usize| -> Result<&wgpu::TextureView> {
                res.down_views
                    .get(k)
                    .and_then(Option::as_ref)
                    .ok_or_else(not_prepared)
            };
            // U_k (the last level's is its D)
            let u_view = |k: usize| -> Result<&wgpu::TextureView> {
                match res.up_views.get(k).and_then(Option::as_ref) {
                    Some(v) => Ok(v),
                    None if k + 1 == n => d_view(k),
                    None => Err(not_prepared()),
                }
            };
            let sampler_entry = || entry(5, wgpu::BindingResource::Sampler(&sampler));
            for (i, (&step, pipe)) in steps.iter().zip(&pipes).enumerate() {
                let u = entry(0, slot(i as u64, psize));
                let (e, groups, copy_to) = match step {
                    Step::Down1 => {
                        let mut e = vec![
                            u,
                            entry(1, out_entry(d_view(0)?)?),
                            entry(2, tv(source_view)),
                        ];
                        if let Some(c) = copy_view {
                            e.push(entry(4, tv(c)));
                            if key.source.is_some() {
                                e.push(entry(3, tv(&key.color)));
                            }
                        }
                        if gathers || bilinear_means {
                            // textureGather (or FIRST_BOX's bilinear samples) of the source
                            e.push(sampler_entry());
                        }
                        // 32x8 outputs per workgroup (FIRST_TALL: 32x16; FIRST_BOX: 16x16,
                        // FIRST_BOX_SMALL: 8x8)
                        let groups = if base.contains_key("FIRST_BOX") {
                            let side = if first_box_small { 8 } else { 16 };
                            [levels[0][0].div_ceil(side), levels[0][1].div_ceil(side), 1]
                        } else {
                            let rows = if first_tall { 16 } else { 8 };
                            [levels[0][0].div_ceil(32), levels[0][1].div_ceil(rows), 1]
                        };
                        (e, groups, rg.then_some((Chain::Down, 0, levels[0])))
                    }
                    Step::Down(k) => (
                        vec![
                            u,
                            entry(1, out_entry(d_view(k)?)?),
                            entry(2, tv(d_view(k - 1)?)),
                            sampler_entry(),
                        ],
                        workgroups_2d(levels[k][0], levels[k][1]),
                        rg.then_some((Chain::Down, k as u32, levels[k])),
                    ),
                    Step::DownPair(k) => (
                        vec![
                            u,
                            entry(1, tv(d_view(k)?)),
                            entry(7, tv(d_view(k + 1)?)),
                            entry(2, tv(d_view(k - 1)?)),
                            sampler_entry(),
                        ],
                        tiles(levels[k + 1]),
                        None,
                    ),
                    Step::TailChain(k) => (
                        vec![
                            u,
                            entry(1, tv(u_view(k)?)),
                            entry(2, tv(d_view(k + 2)?)),
                            sampler_entry(),
                            entry(6, tv(d_view(k)?)),
                            entry(8, tv(d_view(k + 1)?)),
                            entry(9, tv(d_view(k + 2)?)),
                        ],
                        workgroups_2d(levels[k][0], levels[k][1]),
                        None,
                    ),
                    Step::DeepTail(k) => (
                        vec![
                            u,
                            entry(1, tv(u_view(k)?)),
                            entry(7, tv(d_view(k - 1)?)),
                            entry(2, tv(d_view(k - 2)?)),
                            sampler_entry(),
                        ],
                        [levels[k][0].div_ceil(4), levels[k][1].div_ceil(4), 1],
                        None,
                    ),
                    Step::Tail(k) => (
                        vec![
                            u,
                            entry(1, tv(u_view(k)?)),
                            entry(2, tv(d_view(k - 1)?)),
                            sampler_entry(),
                        ],
                        if tail4 {
                            [levels[k][0].div_ceil(4), levels[k][1].div_ceil(4), 1]
                        } else {
                            tiles(levels[k])
                        },
                        None,
                    ),
                    Step::Up(k) => {
                        // U_0 is stored directly (Rgba16Float), the others in the mip format
                        let out = if k == 0 {
                            tv(u_view(0)?)
                        } else {
                            out_entry(u_view(k)?)?
                        };
                        (
                            vec![
                                u,
                                entry(1, out),
                                entry(2, tv(u_view(k + 1)?)),
                                sampler_entry(),
                                entry(6, tv(d_view(k)?)),
                            ],
                            px_groups(levels[k]),
                            (rg && k > 0).then_some((Chain::Up, k as u32, levels[k])),
                        )
                    }
                    Step::UpChain(k, m) => {
                        let mut e = vec![
                            u,
                            entry(1, tv(u_view(k)?)),
                            entry(2, tv(u_view(k + m)?)),
                            sampler_entry(),
                            entry(6, tv(d_view(k)?)),
                        ];
                        // D_{k+1}..D_{k+m−1} at bindings 8, 9, 10
                        for j in 1..m {
                            e.push(entry(7 + j as u32, tv(d_view(k + j)?)));
                        }
                        (e, workgroups_2d(levels[k][0], levels[k][1]), None)
                    }
                    Step::Composite => {
                        // tent(U_0) (D_0 with one level) onto the color
                        let src = if n > 1 { u_view(0)? } else { d_view(0)? };
                        let mut e = vec![u, entry(2, tv(src)), entry(4, tv(&key.color))];
                        if let Some(c) = copy_view {
                            e.push(entry(3, tv(c)));
                        }
                        if composite_block {
                            (e, [w.div_ceil(32), h.div_ceil(32), 1], None)
                        } else {
                            e.push(sampler_entry());
                            (e, px_groups([w, h]), None)
                        }
                    }
                };
                passes.push(single(dispatch(step.label(), pipe, &e, groups), copy_to));
            }
            if !rg {
                // Rgba16Float mips: every dispatch in one compute pass (a dependent dispatch
                // costs ~2.7 µs on an H100, a pass boundary ~7.5 µs; see BENCHMARKS.md).
                // Staged Rg11b10: one pass per dispatch (a staging copy follows each level).
                let dispatches = passes.drain(..).flat_map(|p| p.dispatches).collect();
                passes.push(PlannedPass {
                    label: "bloom".into(),
                    dispatches,
                    copy_to: None,
                });
            }
        }
        if self.plans.len() >= PLANS_KEPT {
            self.plans.remove(0);
        }
        self.plans.push(Plan { key, passes });
        self.plan_builds += 1;
        Ok(())
    }

    /// Fills the per-pass uniforms (no allocation once warm): one slot per [`Step`], in order.
    fn write_uniforms(&mut self, queue: &wgpu::Queue, size: [u32; 2]) {
        let Some(res) = &self.res else { return };
        let p = &self.params;
        let buf = &mut self.uniform_bytes;
        buf.clear();
        if res.key.tier == GlowTier::Classic {
            let table = match &mut self.classic_table {
                Some(t) if t.taps == p.taps && t.radius_bits == p.radius.to_bits() => t,
                slot => slot.insert(Box::new(ClassicTable::new(p.taps, p.radius))),
            };
            let u = ClassicParams {
                size,
                inv_size: [1.0 / size[0] as f32, 1.0 / size[1] as f32],
                taps: p.taps,
                glow_scale: p.intensity,
                base_scale: p.base_scale(),
                _pad: 0,
                offsets: table.offsets,
            };
            buf.extend_from_slice(bytemuck::bytes_of(&u));
        } else {
            let levels = &res.key.levels;
            let n = levels.len();
            let first_factor = first_mip_factor(size[0], size[1], p.max_mip_dimension);
            let mut push =
                |src: [u32; 2], dst: [u32; 2], aux: [[u32; 2]; 4], glow: f32, base: f32| {
                    let row = if res.key.rg_staging {
                        padded_row(dst[0]) / 4
                    } else {
                        0
                    };
                    let u = BloomParams {
                        src_size: src,
                        dst_size: dst,
                        inv_src: [1.0 / src[0] as f32, 1.0 / src[1] as f32],
                        glow_scale: glow,
                        base_scale: base,
                        threshold: p.threshold,
                        knee: p.threshold * p.softness,
                        row_words: row,
                        first_factor,
                        aux_size: aux[0],
                        aux2_size: aux[1],
                        aux3_size: aux[2],
                        aux4_size: aux[3],
                    };
                    let start = buf.len();
                    buf.extend_from_slice(bytemuck::bytes_of(&u));
                    buf.resize(start + SLOT as usize, 0);
                };
            // the level after k for the fused steps' aux sizes, [0, 0] past `limit`
            let aux = |k: usize, limit: usize| -> [[u32; 2]; 4] {
                std::array::from_fn(|j| {
                    if k + 1 + j < limit {
                        levels[k + 1 + j]
                    } else {
                        [0; 2]
                    }
                })
            };
            for &step in &res.steps {
                let none = [[0; 2]; 4];
                match step {
                    Step::Down1 => push(size, levels[0], none, 0.0, 1.0),
                    Step::Down(k) => push(levels[k - 1], levels[k], none, 0.0, 1.0),
                    Step::TailChain(k) => push(levels[k + 2], levels[k], aux(k, k + 5), 0.0, 1.0),
                    Step::DeepTail(k) => push(
                        levels[k - 2],
                        levels[k],
                        [levels[k + 1], levels[k - 1], [0; 2], [0; 2]],
                        0.0,
                        1.0,
                    ),
                    Step::DownPair(k) | Step::Tail(k) => {
                        push(levels[k - 1], levels[k], aux(k, k + 2), 0.0, 1.0);
                    }
                    Step::Up(k) => push(levels[k + 1], levels[k], none, 0.0, 1.0),
                    Step::UpChain(k, m) => {
                        push(levels[k + m], levels[k], aux(k, k + m), 0.0, 1.0);
                    }
                    Step::Composite => {
                        push(
                            levels[0],
                            size,
                            none,
                            p.intensity / n as f32,
                            p.base_scale(),
                        );
                    }
                }
            }
        }
        queue.write_buffer(&res.uniform, 0, buf);
    }
}

/// The binding a mip-writing pass stores into: the mip's view, or the Rg11b10 staging buffer.
fn out_binding<'a>(
    rg: bool,
    staging: Option<&'a wgpu::Buffer>,
    view: &'a wgpu::TextureView,
) -> Result<wgpu::BindingResource<'a>> {
    if rg {
        Ok(staging.ok_or_else(not_prepared)?.as_entire_binding())
    } else {
        Ok(wgpu::BindingResource::TextureView(view))
    }
}

/// Bytes per row of an Rg11b10 staging image of `width` texels (aligned for copies).
fn padded_row(width: u32) -> u32 {
    (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

const INPUTS: &[Slot] = &[Slot::HdrColor];
const OUTPUTS: &[Slot] = &[Slot::HdrColor];

fn not_prepared() -> Error {
    Error::NotPrepared { node: "glow" }
}

impl EffectNode for GlowNode {
    fn label(&self) -> &'static str {
        "glow"
    }

    fn inputs(&self) -> &'static [Slot] {
        INPUTS
    }

    fn outputs(&self) -> &'static [Slot] {
        OUTPUTS
    }

    fn prepare(&mut self, cx: &mut PrepareContext<'_>, targets: &FrameTargets<'_>) -> Result<()> {
        self.params.validate()?;
        if !self.params.is_active() {
            return Ok(());
        }
        let format = targets.color_format();
        if !matches!(
            format,
            wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
        ) {
            return Err(Error::UnsupportedFormat {
                node: "glow",
                format,
                reason: "glow writes from compute: Rgba16Float or Rgba32Float with \
                         STORAGE_BINDING | TEXTURE_BINDING",
            });
        }
        let size = [targets.width(), targets.height()];
        if let Some(s) = &self.source {
            if s.size != size {
                return Err(Error::invalid(
                    "glow",
                    "glow_source",
                    format!("{}x{}", s.size[0], s.size[1]),
                    "must have the size of the color target",
                ));
            }
        }
        // Warm frames compare the keys in place and allocate nothing on the CPU.
        let p = self.params;
        let k = &mut self.res_scratch;
        k.size = size;
        k.color_format = format;
        k.tier = p.tier;
        k.mip_format = p.mip_format;
        k.copy = p.tier == GlowTier::Classic || !targets.color_read_write();
        k.levels.clear();
        if p.tier == GlowTier::Bloom {
            mip_sizes_into(&mut k.levels, size[0], size[1], p.mips, p.max_mip_dimension);
        }
        k.rg_staging = p.tier == GlowTier::Bloom
            && p.mip_format == MipFormat::Rg11b10Ufloat
            && !targets.rg11b10_storage();
        k.fusion = if k.rg_staging {
            self.fusion.unfused()
        } else {
            self.fusion
        };
        if !matches!(&self.res, Some(r) if r.key == self.res_scratch) {
            self.ensure_resources(cx.device, self.res_scratch.clone());
        }
        let rg_staging = self.res_scratch.rg_staging;
        let defs = self.plan_defs(format, size, targets.color_read_write(), rg_staging);
        let source = self.source.as_ref().map(|s| &s.view);
        let hit = self.plans.iter().position(|plan| {
            plan.key.color == *targets.color()
                && plan.key.source.as_ref() == source
                && plan.key.defs == defs
        });
        if let Some(i) = hit {
            // most recent last, so the other entry is the one evicted next
            if i + 1 != self.plans.len() {
                let plan = self.plans.remove(i);
                self.plans.push(plan);
            }
        } else {
            let key = PlanKey {
                color: targets.color().clone(),
                source: source.cloned(),
                defs,
            };
            self.build_plan(cx, targets, key)?;
        }
        self.write_uniforms(cx.queue, size);
        Ok(())
    }

    fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        if !self.params.is_active() {
            return Ok(());
        }
        let plan = self.plans.last().ok_or_else(not_prepared)?;
        if plan.key.color != *targets.color() {
            return Err(not_prepared());
        }
        let res = self.res.as_ref().ok_or_else(not_prepared)?;
        for pass in &plan.passes {
            compute_pass(encoder, targets, &pass.label, |cp| {
                for d in &pass.dispatches {
                    // measurement only: a timestamp pair around each dispatch
                    let q = targets.dispatch_profiler().map(|p| {
                        (
                            p,
                            p.begin_query(&d.label, cp)
                                .with_parent(targets.parent_scope()),
                        )
                    });
                    cp.set_pipeline(&d.pipeline);
                    cp.set_bind_group(0, &d.bind, &[]);
                    cp.dispatch_workgroups(d.groups[0], d.groups[1], d.groups[2]);
                    if let Some((p, q)) = q {
                        p.end_query(cp, q);
                    }
                }
            });
            if let (Some((chain, level, [lw, lh])), Some(staging)) = (pass.copy_to, &res.staging) {
                let texture = match chain {
                    Chain::Down => res.down.get(level as usize),
                    Chain::Up => res.up.get(level as usize),
                }
                .and_then(Option::as_ref)
                .ok_or_else(not_prepared)?;
                encoder.copy_buffer_to_texture(
                    wgpu::TexelCopyBufferInfo {
                        buffer: staging,
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(padded_row(lw)),
                            rows_per_image: Some(lh),
                        },
                    },
                    wgpu::TexelCopyTextureInfo {
                        texture,
                        mip_level: 0,
                        origin: wgpu::Origin3d::ZERO,
                        aspect: wgpu::TextureAspect::All,
                    },
                    wgpu::Extent3d {
                        width: lw,
                        height: lh,
                        depth_or_array_layers: 1,
                    },
                );
            }
        }
        Ok(())
    }

    fn stats(&self) -> NodeStats {
        let passes = if self.params.is_active() {
            self.plans.last().map_or(0, |p| p.passes.len() as u32)
        } else {
            0
        };
        NodeStats {
            pipelines: self.pipelines.len(),
            gpu_bytes: self.res.as_ref().map_or(0, |r| r.bytes),
            passes_per_frame: passes,
            noise_volume: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(levels: &[[u32; 2]], f: BloomFusion) -> Vec<String> {
        bloom_steps(levels, f)
            .into_iter()
            .map(Step::label)
            .collect()
    }

    /// The deep tail takes the level before the tail only where the tail's level has at most
    /// `DEEP_TAIL_MAX_TEXELS` (6 levels at 1920×1080: 60×34; 5 levels: 120×68, too large).
    #[test]
    fn deep_tail_depends_on_the_tail_level_size() {
        let deep = DEFAULT_FUSION.with_deep_tail(true);
        let mut l = Vec::new();
        mip_sizes_into(&mut l, 1920, 1080, 6, None);
        assert_eq!(l[4], [60, 34]);
        assert_eq!(
            labels(&l, deep),
            ["down1", "down2-3", "tail4-6", "up4-2", "up1", "composite"]
        );
        assert_eq!(
            labels(&l, DEFAULT_FUSION),
            [
                "down1",
                "down2-3",
                "down4",
                "tail5-6",
                "up4-2",
                "up1",
                "composite"
            ]
        );
        mip_sizes_into(&mut l, 1920, 1080, 5, None);
        assert_eq!(l[3], [120, 68]);
        assert_eq!(labels(&l, deep), labels(&l, DEFAULT_FUSION));
        // 4 levels of a small target: the deep tail reads level 1 (the up chain ends at U_1;
        // without chain_u1, up2 and up1 alone)
        mip_sizes_into(&mut l, 64, 40, 4, None);
        assert_eq!(labels(&l, deep), ["down1", "tail2-4", "up2-1", "composite"]);
        assert_eq!(
            labels(&l, BASE_FUSION.with_deep_tail(true)),
            ["down1", "tail2-4", "up2", "up1", "composite"]
        );
    }
}
