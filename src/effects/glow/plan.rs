//! The glow plan, pure CPU: from the settings and the target (size, formats, what the host
//! declares) to the dispatches, their workgroup counts, the uniforms and one typed pipeline key
//! per dispatch. Nothing here touches the GPU; the node realises the plan.

use crate::fullscreen::workgroups_2d;
use crate::shader::{ShaderDef, ShaderDefs};

use super::gpu::{BloomParams, ClassicParams};
use super::settings::{first_mip_factor, Glow, MAX_TAPS};

/// `(path, source)` of a kernel file.
type Source = (&'static str, &'static str);

/// `down_first`.
const DOWN_FIRST: Source = (
    "wgsl/glow/down_first.wgsl",
    include_str!("../../../wgsl/glow/down_first.wgsl"),
);
/// `down`, `down_pair`, `tail`.
const DOWN: Source = (
    "wgsl/glow/down.wgsl",
    include_str!("../../../wgsl/glow/down.wgsl"),
);
/// `up`, `up_chain`.
const UP: Source = (
    "wgsl/glow/up.wgsl",
    include_str!("../../../wgsl/glow/up.wgsl"),
);
/// `composite`.
const COMPOSITE: Source = (
    "wgsl/glow/composite.wgsl",
    include_str!("../../../wgsl/glow/composite.wgsl"),
);
/// Classic's `main` (`PASS_COPY`, `PASS_BLUR`).
const CLASSIC: Source = (
    "wgsl/glow/classic.wgsl",
    include_str!("../../../wgsl/glow/classic.wgsl"),
);

/// Side of the output tile of the down pairs and the tail (texels of the coarser level).
const TILE: u32 = 8;

/// One dispatch of the bloom chain. Levels are 0-based (`k` is `levels[k]`, 1-based level
/// `k + 1`); `D_k` is the downsample, `U_k` the upsampled sum (`U` of the last level is its `D`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// `D_0` from the target (prefilter, Karis, the fused copy).
    Down1,
    /// `D_k` from `D_{k−1}`.
    Down(usize),
    /// `D_k` and `D_{k+1}` from `D_{k−1}`.
    DownPair(usize),
    /// `U_k` from `D_{k−1}`, with `D_k` and `D_{k+1}` (the last level) in shared memory.
    Tail(usize),
    /// `U_k` from `U_{k+1}` and `D_k`.
    Up(usize),
    /// `U_k` from `U_{k+m}` (`m` in 2..=3, `.1`) and `D_k..D_{k+m−1}`, with
    /// `U_{k+1}..U_{k+m−1}` in shared memory.
    UpChain(usize, usize),
    /// The color plus `tent(U_0)` (`D_0` with one level).
    Composite,
}

impl Step {
    /// Its name in dispatch timing and pass labels (1-based levels).
    pub(crate) fn label(self) -> String {
        match self {
            Step::Down1 => "down1".into(),
            Step::Down(k) => format!("down{}", k + 1),
            Step::DownPair(k) => format!("down{}-{}", k + 1, k + 2),
            Step::Tail(k) => format!("tail{}-{}", k + 1, k + 2),
            Step::Up(k) => format!("up{}", k + 1),
            Step::UpChain(k, m) => format!("up{}-{}", k + m, k + 1),
            Step::Composite => "composite".into(),
        }
    }

    /// Whether it writes `D` of level `k` to a texture.
    pub(crate) fn writes_down(self, k: usize) -> bool {
        match self {
            Step::Down1 => k == 0,
            Step::Down(j) => k == j,
            Step::DownPair(j) => k == j || k == j + 1,
            _ => false,
        }
    }

    /// The level whose `U` it writes.
    pub(crate) fn writes_up(self) -> Option<usize> {
        match self {
            Step::Tail(k) | Step::Up(k) | Step::UpChain(k, _) => Some(k),
            _ => None,
        }
    }

    /// The kernel it runs.
    pub(crate) fn kernel(self) -> Kernel {
        match self {
            Step::Down1 => Kernel::DownFirst,
            Step::Down(_) => Kernel::Down,
            Step::DownPair(_) => Kernel::DownPair,
            Step::Tail(_) => Kernel::Tail,
            Step::Up(_) => Kernel::Up,
            Step::UpChain(_, 2) => Kernel::UpChain2,
            Step::UpChain(..) => Kernel::UpChain3,
            Step::Composite => Kernel::Composite,
        }
    }

    /// Whether it stores `U_0`, which is Rgba16Float whatever the mip format.
    fn writes_u0(self) -> bool {
        self.writes_up() == Some(0)
    }
}

/// The dispatches of an `n`-level bloom, in order.
///
/// Fused (`fused`, n ≥ 4): `down1`, the levels up to n−2 two per dispatch (`down2-3`, ...;
/// one alone where one is left), `tail(n−1)-n` (writes `U_{n−1}`), then up chains of up to 3
/// steps (the last may end at `U_1`), `composite`. Unfused (staged Rg11b10 chains, and every
/// chain of 3 levels or fewer, whose fused levels would be large enough that the redundant halos
/// cost more than the dependencies saved): `down1..n`, `up(n−1)..1`, `composite` (`2n`).
pub(crate) fn bloom_steps(n: usize, fused: bool) -> Vec<Step> {
    let mut v = vec![Step::Down1];
    let fused = fused && n >= 4;
    let downs_end = if fused { n - 2 } else { n };
    let mut k = 1;
    while k < downs_end {
        if fused && k + 1 < downs_end {
            v.push(Step::DownPair(k));
            k += 2;
        } else {
            v.push(Step::Down(k));
            k += 1;
        }
    }
    // the level whose U is ready (the last level's U is its D)
    let mut k = if fused {
        v.push(Step::Tail(n - 2));
        n - 2
    } else {
        n.saturating_sub(1)
    };
    let max_chain = if fused { 3 } else { 1 };
    while k > 0 {
        let m = k.min(max_chain);
        if m >= 2 {
            v.push(Step::UpChain(k - m, m));
        } else {
            v.push(Step::Up(k - 1));
        }
        k -= m;
    }
    v.push(Step::Composite);
    v
}

/// The workgroup counts of `step` for `levels` on a `size` target.
pub(crate) fn bloom_groups(step: Step, levels: &[[u32; 2]], size: [u32; 2], f: u32) -> [u32; 3] {
    let tiles = |[w, h]: [u32; 2]| [w.div_ceil(TILE), h.div_ceil(TILE), 1];
    match step {
        // f > 2: 8×8 outputs a workgroup; f = 2: 32×8
        Step::Down1 if f > 2 => tiles(levels[0]),
        Step::Down1 => [levels[0][0].div_ceil(32), levels[0][1].div_ceil(8), 1],
        Step::DownPair(k) => tiles(levels[k + 1]),
        Step::Tail(k) => tiles(levels[k]),
        Step::Down(k) | Step::Up(k) | Step::UpChain(k, _) => {
            workgroups_2d(levels[k][0], levels[k][1])
        }
        Step::Composite => workgroups_2d(size[0], size[1]),
    }
}

/// Bytes per row of an Rg11b10 staging image of `width` texels (aligned for copies).
pub(crate) fn padded_row(width: u32) -> u32 {
    (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

/// The uniform of `step` for `levels` on a `size` target (`staged`: an Rg11b10 chain packed into
/// the staging buffer).
pub(crate) fn bloom_params(
    step: Step,
    levels: &[[u32; 2]],
    size: [u32; 2],
    g: &Glow,
    staged: bool,
) -> BloomParams {
    let n = levels.len();
    let at = |k: usize, limit: usize| if k < limit { levels[k] } else { [0; 2] };
    let (src, dst, aux, aux2) = match step {
        Step::Down1 => (size, levels[0], [0; 2], [0; 2]),
        Step::Down(k) => (levels[k - 1], levels[k], [0; 2], [0; 2]),
        Step::DownPair(k) | Step::Tail(k) => (levels[k - 1], levels[k], levels[k + 1], [0; 2]),
        Step::Up(k) => (levels[k + 1], levels[k], [0; 2], [0; 2]),
        Step::UpChain(k, m) => (levels[k + m], levels[k], at(k + 1, k + m), at(k + 2, k + m)),
        Step::Composite => (levels[0], size, [0; 2], [0; 2]),
    };
    let (glow_scale, base_scale) = if step == Step::Composite {
        (g.intensity / n as f32, g.base_scale())
    } else {
        (0.0, 1.0)
    };
    BloomParams {
        src_size: src,
        dst_size: dst,
        inv_src: [1.0 / src[0] as f32, 1.0 / src[1] as f32],
        glow_scale,
        base_scale,
        threshold: g.threshold,
        knee: g.threshold * g.softness,
        row_words: if staged { padded_row(dst[0]) / 4 } else { 0 },
        first_factor: first_mip_factor(size[0], size[1], g.max_mip_dimension),
        aux_size: aux,
        aux2_size: aux2,
    }
}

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

/// The classic tap table as the uniform holds it (rebuilt only when `taps` or `radius` change).
pub(crate) fn classic_table(taps: u32, radius: f32) -> [[f32; 4]; MAX_TAPS as usize] {
    let mut offsets = [[0.0f32; 4]; MAX_TAPS as usize];
    for (i, o) in offsets.iter_mut().enumerate().take(taps.max(1) as usize) {
        let t = classic_tap(i as u32, taps, f64::from(radius));
        *o = [t[0] as f32, t[1] as f32, t[2] as f32, 0.0];
    }
    offsets
}

/// The classic uniform for a `size` target with the tap table `offsets`.
pub(crate) fn classic_params(
    g: &Glow,
    size: [u32; 2],
    offsets: &[[f32; 4]; MAX_TAPS as usize],
) -> ClassicParams {
    ClassicParams {
        size,
        inv_size: [1.0 / size[0] as f32, 1.0 / size[1] as f32],
        taps: g.taps,
        glow_scale: g.intensity,
        base_scale: g.base_scale(),
        _pad: 0,
        offsets: *offsets,
    }
}

/// A glow kernel: one pipeline family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kernel {
    /// Classic: the sanitized copy of the color.
    ClassicCopy,
    /// Classic: the Vogel-disk blur plus the color.
    ClassicBlur,
    /// Bloom `down1`.
    DownFirst,
    /// Bloom `down(k)`.
    Down,
    /// Bloom `down(k)-(k+1)`.
    DownPair,
    /// Bloom `tail(n−1)-n`.
    Tail,
    /// Bloom `up(k)`.
    Up,
    /// Bloom up chain of 2 steps.
    UpChain2,
    /// Bloom up chain of 3 steps.
    UpChain3,
    /// Bloom composite.
    Composite,
}

impl Kernel {
    /// (path, source) of its shader file.
    pub(crate) fn source(self) -> Source {
        match self {
            Kernel::ClassicCopy | Kernel::ClassicBlur => CLASSIC,
            Kernel::DownFirst => DOWN_FIRST,
            Kernel::Down | Kernel::DownPair | Kernel::Tail => DOWN,
            Kernel::Up | Kernel::UpChain2 | Kernel::UpChain3 => UP,
            Kernel::Composite => COMPOSITE,
        }
    }

    /// Its entry point in that file.
    pub(crate) fn entry_point(self) -> &'static str {
        match self {
            Kernel::ClassicCopy | Kernel::ClassicBlur => "main",
            Kernel::DownFirst => "down_first",
            Kernel::Down => "down",
            Kernel::DownPair => "down_pair",
            Kernel::Tail => "tail",
            Kernel::Up => "up",
            Kernel::UpChain2 | Kernel::UpChain3 => "up_chain",
            Kernel::Composite => "composite",
        }
    }

    /// The def that selects its entry point in a file of several kernels.
    fn pass_def(self) -> Option<&'static str> {
        match self {
            Kernel::ClassicCopy => Some("PASS_COPY"),
            Kernel::ClassicBlur => Some("PASS_BLUR"),
            Kernel::Down => Some("PASS_DOWN"),
            Kernel::DownPair => Some("PASS_DOWN_PAIR"),
            Kernel::Tail => Some("PASS_TAIL"),
            Kernel::Up => Some("PASS_UP"),
            Kernel::UpChain2 | Kernel::UpChain3 => Some("PASS_UP_CHAIN"),
            Kernel::DownFirst | Kernel::Composite => None,
        }
    }
}

/// How the bloom stores the levels between `D_1` and `U_2` (`U_1` is always Rgba16Float).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum MipStore {
    /// Rgba16Float (or Rg11b10Ufloat stored by the texture unit as it is).
    Direct,
    /// Rg11b10Ufloat storage writes, rounded in the shader (def `MIP_STORE_RG11B10`).
    Rg11b10,
    /// Rg11b10Ufloat packed into the staging buffer (def `MIP_RG11B10`).
    Rg11b10Staged,
}

/// What the node's pipelines depend on besides the kernel: the settings and the target as the
/// plan sees them, before each kernel drops what it does not read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Features {
    /// The color (and its copy) is Rgba32Float.
    pub out_f32: bool,
    /// The glow source is a separate texture.
    pub separate_source: bool,
    /// The glow source is Rgba32Float (point loads, no filtering).
    pub manual_bilinear: bool,
    /// `threshold > 0`.
    pub threshold: bool,
    /// `firefly_guard`.
    pub karis: bool,
    /// Level 1 is the target reduced by `f > 2`.
    pub first_box: bool,
    /// The composite reads and writes the color in place (no copy).
    pub in_place: bool,
    /// How the chain stores its levels.
    pub mip: MipStore,
}

/// The typed key of one pipeline: a kernel and the features it reads. Equal keys share one
/// pipeline; [`PipelineSpec::defs`] maps it to the shader defs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct PipelineSpec {
    /// The kernel.
    pub kernel: Kernel,
    /// The features it reads (the others cleared).
    pub features: Features,
}

impl PipelineSpec {
    /// The spec of `kernel` under `f`, keeping only what the kernel reads. `u0`: the dispatch
    /// stores `U_0` (Rgba16Float whatever the mip format).
    pub(crate) fn new(kernel: Kernel, f: Features, u0: bool) -> Self {
        let reads_color = matches!(
            kernel,
            Kernel::ClassicCopy | Kernel::ClassicBlur | Kernel::DownFirst | Kernel::Composite
        );
        let mut s = Features {
            out_f32: f.out_f32 && reads_color,
            separate_source: false,
            manual_bilinear: false,
            threshold: false,
            karis: false,
            first_box: false,
            in_place: false,
            mip: MipStore::Direct,
        };
        match kernel {
            Kernel::ClassicCopy => {}
            Kernel::ClassicBlur => s.manual_bilinear = f.manual_bilinear,
            Kernel::DownFirst => {
                s = f;
                // no fused copy in place, so down1 reads only the glow source
                s.separate_source = f.separate_source && !f.in_place;
            }
            Kernel::Composite => {
                s.first_box = f.first_box;
                s.in_place = f.in_place;
            }
            _ => s.mip = if u0 { MipStore::Direct } else { f.mip },
        }
        Self {
            kernel,
            features: s,
        }
    }

    /// The default Bloom's spec of `kernel` on an Rgba16Float target (tests).
    #[cfg(test)]
    pub(crate) fn bloom_default(kernel: Kernel) -> Self {
        let f = Features {
            out_f32: false,
            separate_source: false,
            manual_bilinear: false,
            threshold: false,
            karis: true,
            first_box: true,
            in_place: true,
            mip: MipStore::Direct,
        };
        Self::new(kernel, f, false)
    }

    /// The shader defs of this pipeline: the def of its entry point where its file holds
    /// several, and the features it reads (the others are cleared by [`PipelineSpec::new`]).
    pub(crate) fn defs(&self) -> ShaderDefs {
        let f = self.features;
        let k = self.kernel;
        let on = [
            (k.pass_def().unwrap_or(""), k.pass_def().is_some()),
            ("UP_CHAIN3", k == Kernel::UpChain3),
            ("OUT_RGBA32F", f.out_f32),
            ("SEPARATE_SOURCE", f.separate_source),
            ("MANUAL_BILINEAR", f.manual_bilinear),
            ("THRESHOLD", f.threshold),
            ("KARIS", f.karis),
            ("FIRST_BOX", f.first_box),
            ("IN_PLACE", f.in_place),
            // down_first's 2×2 means as checked bilinear samples: a filterable source and no
            // soft knee (it acts per texel)
            (
                "BILINEAR_MEANS",
                k == Kernel::DownFirst && !f.manual_bilinear && !f.threshold,
            ),
            ("MIP_RG11B10", f.mip == MipStore::Rg11b10Staged),
            ("MIP_STORE_RG11B10", f.mip == MipStore::Rg11b10),
        ];
        on.iter()
            .filter(|(_, b)| *b)
            .map(|(n, _)| (*n, ShaderDef::Bool(true)))
            .collect()
    }
}

/// The features of `g`'s pipelines on a target of `size` and `color` format, with the glow
/// source's format (`None`: the color is its own source).
pub(crate) fn features(
    g: &Glow,
    size: [u32; 2],
    color: wgpu::TextureFormat,
    source: Option<wgpu::TextureFormat>,
    in_place: bool,
    rg11b10_storage: bool,
) -> Features {
    use super::settings::{GlowTier, MipFormat};
    let f32_tex = |f| f == wgpu::TextureFormat::Rgba32Float;
    let bloom = g.tier == GlowTier::Bloom;
    let rg = bloom && g.mip_format == MipFormat::Rg11b10Ufloat;
    Features {
        out_f32: f32_tex(color),
        separate_source: bloom && source.is_some(),
        manual_bilinear: f32_tex(source.unwrap_or(color)),
        threshold: bloom && g.threshold > 0.0,
        karis: bloom && g.firefly_guard,
        first_box: bloom && first_mip_factor(size[0], size[1], g.max_mip_dimension) > 2,
        in_place: bloom && in_place,
        mip: match (rg, rg11b10_storage) {
            (false, _) => MipStore::Direct,
            (true, true) => MipStore::Rg11b10,
            (true, false) => MipStore::Rg11b10Staged,
        },
    }
}

/// The pipeline spec of a bloom `step` under `f`.
pub(crate) fn bloom_spec(step: Step, f: Features) -> PipelineSpec {
    PipelineSpec::new(step.kernel(), f, step.writes_u0())
}

#[cfg(test)]
mod tests {
    use super::super::settings::mip_sizes_into;
    use super::*;

    fn labels(n: usize, fused: bool) -> Vec<String> {
        bloom_steps(n, fused).into_iter().map(Step::label).collect()
    }

    #[test]
    fn default_chain_is_five_dispatches() {
        assert_eq!(
            labels(5, true),
            ["down1", "down2-3", "tail4-5", "up3-1", "composite"]
        );
        assert_eq!(
            labels(6, true),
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
        assert_eq!(
            labels(4, true),
            ["down1", "down2", "tail3-4", "up2-1", "composite"]
        );
    }

    #[test]
    fn short_and_staged_chains_do_not_fuse() {
        assert_eq!(labels(1, true), ["down1", "composite"]);
        assert_eq!(labels(3, true), labels(3, false));
        assert_eq!(
            labels(4, false),
            [
                "down1",
                "down2",
                "down3",
                "down4",
                "up3",
                "up2",
                "up1",
                "composite"
            ]
        );
    }

    /// Every level a step reads was written before it.
    #[test]
    fn steps_read_only_what_was_written() {
        for n in 1..=16 {
            for fused in [false, true] {
                let steps = bloom_steps(n, fused);
                let mut d = vec![false; n];
                let mut u = vec![false; n];
                for s in &steps {
                    match *s {
                        Step::Down(k) | Step::DownPair(k) | Step::Tail(k) => assert!(d[k - 1]),
                        Step::Up(k) => assert!(d[k] && (u[k + 1] || k + 2 == n)),
                        Step::UpChain(k, m) => {
                            assert!((2..=3).contains(&m));
                            assert!(u[k + m] || k + m + 1 == n);
                        }
                        Step::Composite => assert!(n == 1 || u[0]),
                        Step::Down1 => {}
                    }
                    for (k, dk) in d.iter_mut().enumerate() {
                        *dk |= s.writes_down(k);
                    }
                    if let Some(k) = s.writes_up() {
                        u[k] = true;
                    }
                    if let Step::Tail(k) = *s {
                        // D_k and D_{k+1} live in shared memory only
                        d[k] = true;
                        d[k + 1] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn groups_cover_the_levels() {
        let mut l = Vec::new();
        mip_sizes_into(&mut l, 1920, 1080, 5, Some(512));
        assert_eq!(l[0], [480, 270]);
        let f = first_mip_factor(1920, 1080, Some(512));
        assert_eq!(bloom_groups(Step::Down1, &l, [1920, 1080], f), [60, 34, 1]);
        assert_eq!(
            bloom_groups(Step::DownPair(1), &l, [1920, 1080], f),
            [15, 9, 1]
        );
        assert_eq!(
            bloom_groups(Step::Composite, &l, [1920, 1080], f),
            [120, 68, 1]
        );
        let p = bloom_params(Step::UpChain(0, 3), &l, [1920, 1080], &Glow::NATURAL, false);
        assert_eq!(
            (p.src_size, p.dst_size, p.aux_size, p.aux2_size),
            (l[3], l[0], l[1], l[2])
        );
        assert_eq!(p.first_factor, 4);
    }

    #[test]
    fn specs_keep_only_what_their_kernel_reads() {
        let a = PipelineSpec::bloom_default(Kernel::Down);
        let mut f = a.features;
        f.karis = false;
        assert_eq!(PipelineSpec::new(Kernel::Down, f, false), a);
        let d = PipelineSpec::bloom_default(Kernel::DownFirst).defs();
        assert!(!d.keys().any(|k| k.starts_with("PASS_")));
        assert!(d.contains_key("KARIS") && d.contains_key("BILINEAR_MEANS"));
        assert!(!PipelineSpec::bloom_default(Kernel::Composite)
            .defs()
            .contains_key("KARIS"));
    }
}
