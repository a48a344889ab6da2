//! CPU f64 references of the glow tiers: the intended kernels, applied by brute force.
//!
//! - **Classic**: `glow(p) = Σ_i w_i · max(bilinear(S, p + o_i), 0)` with the tap table of
//!   [`classic_offsets`] (evaluated in f64), `S` the sanitized source, bilinear interpolation with
//!   clamp-to-edge, exactly the taps the GPU takes.
//! - **Bloom**: the mip chain approximates a sum of Gaussians. Level `k` of the chain is
//!   `k` 13-tap downsamples and `k` tent upsamples; their variances add up (in full-resolution
//!   pixels²) to `σ_k² = Σ_{j=1..k} 4^{j−1} · (1.75 + 4 · 0.6875) = 4.5 · (4^k − 1) / 3`
//!   (13-tap filter: 1.5 from the tap spread + 0.25 from each 2×2 bilinear tap = 1.75 source
//!   texels²; tent: 0.5 + 3/16 for the bilinear interpolation at the ¼/¾ phases = 0.6875
//!   coarse texels²; an impulse through the GPU chain measures 4.50, 22.51, 94.5, 382.5, 1531.5
//!   px² for k = 1..5 on lavapipe, against 4.5, 22.5, 94.5, 382.5, 1534.5). The chain adds
//!   the levels with equal weight, so the intended kernel is
//!   `bloom = (1/n) Σ_{k=1..n} G_{σ_k} ∗ P`, `P` the sanitized, prefiltered source. Gaussians
//!   are separable, so the brute-force evaluation is two exact 1D convolutions per level
//!   (truncated at 4σ and renormalised: the tail beyond is < 7e-5 of the mass), with
//!   clamp-to-edge. This is the reference of the linear chain (`firefly_guard: false`).
//! - **Bloom with the firefly guard** (the default): the Karis weighting is a nonlinear
//!   operator of the first downsample, so it is part of the intended result, not an error: the
//!   reference evaluates that first level `D_1` exactly in f64 (the same 13 taps, 5 groups and
//!   `1 / (1 + luma)` weights, at half resolution with clamp-to-edge), and the rest of the chain
//!   as its explicit kernel: `bloom = (1/n) Σ_k G_{σ'_k} ∗ D_1`, with `D_1` taken as point masses
//!   (weight 4) at the half-resolution texel centers and `σ'_k² = σ_k² − 1.75` (the 13-tap part
//!   of σ_k is inside `D_1`). The lattice ripple of a Gaussian with σ' ≥ 1.66 px on a 2 px
//!   lattice is < 1e-5 of the signal.
//! - **Bloom with [`Glow::max_mip_dimension`]** (first-level factor `f > 2`, see
//!   [`first_mip_factor`]): `down1` is the f = 2 filter with every step scaled by `h = f/2`:
//!   the 13 taps read a grid `B` of `h×h` box means of `P` (clamp-to-edge at the target), so
//!   level 1 has spacing `f` and level `k` spacing `f·2^{k−1}`. The variances, per axis:
//!   box `(h² − 1)/12` + 13 taps `1.75 h²` (the first-level kernel, [`first_level_variance`]),
//!   the composite tent `0.5 f²` + the bilinear phases `(2f² + 1)/12` px² (the mean of
//!   `φ(1 − φ)` over the `f` phases `(2i + 1)/(2f)`: 3/16 texels² for f = 2), and every later
//!   2× step as before (`4.5 · 4^{j−1}` in units of level-1 texels²):
//!   `σ_k² = (h² − 1)/12 + 1.75 h² + (2f² + 1)/12 + 0.5 f² + 1.5 f² (4^{k−1} − 1)
//!   = (f/2)² · 4.5 (4^k − 1)/3` — the −1/12 of the box and the +1/12 of the phases cancel,
//!   so every σ_k is the f = 2 one scaled by `f/2` ([`bloom_sigmas_for`]). With the firefly
//!   guard, `D_1` is evaluated exactly (the same `B`, taps and weights, [`first_level`]) and
//!   taken as point masses on the `f`-px lattice of level-1 texel centres, with
//!   `σ'_k² = σ_k² − first_level_variance(f)`; `σ'_1 ≈ 0.82 f`, so the lattice ripple stays
//!   < 1e-5 at every `f`. The per-pixel phase of the composite's bilinear interpolation is not
//!   shift-invariant for f > 2 (its variance varies by ±f²/16 px² around the mean used above),
//!   a ripple of period `f` that the measured bounds include.

use super::plan::classic_offsets;
use super::settings::{first_mip_factor, mip_sizes_max, Glow, GlowTier, F16_MAX};

const F16: f64 = F16_MAX as f64;

/// A source value as the bloom reads it: non-finite → 0, clamped to `[0, F16_MAX]`.
pub fn sanitize_glow(v: f64) -> f64 {
    if v.is_finite() {
        v.clamp(0.0, F16)
    } else {
        0.0
    }
}

/// A color value as the composite passes it through: non-finite → 0, clamped to ±`F16_MAX`.
pub fn sanitize_base(v: f64) -> f64 {
    if v.is_finite() {
        v.clamp(-F16, F16)
    } else {
        0.0
    }
}

/// The soft-knee prefilter on brightness `max(r, g, b)` (the same constants as the shader).
pub fn prefilter(c: [f64; 3], threshold: f64, knee: f64) -> [f64; 3] {
    let b = c[0].max(c[1]).max(c[2]);
    let mut soft = (b - threshold + knee).clamp(0.0, 2.0 * knee);
    soft = soft * soft / (4.0 * knee + 1e-4);
    let contribution = soft.max(b - threshold) / b.max(1e-5);
    [
        c[0] * contribution,
        c[1] * contribution,
        c[2] * contribution,
    ]
}

/// σ (full-resolution pixels) of each of `levels` bloom levels (the default chain, f = 2).
pub fn bloom_sigmas(levels: usize) -> Vec<f64> {
    bloom_sigmas_for(levels, 2)
}

/// σ (full-resolution pixels) of each of `levels` bloom levels when the first level is the
/// target reduced by `factor` (a power of two ≥ 2): `σ_k = (f/2) · sqrt(4.5 (4^k − 1) / 3)`
/// (see the module docs).
pub fn bloom_sigmas_for(levels: usize, factor: u32) -> Vec<f64> {
    let half = f64::from(factor.max(2)) / 2.0;
    (1..=levels)
        .map(|k| half * (4.5 * (4f64.powi(k as i32) - 1.0) / 3.0).sqrt())
        .collect()
}

/// Variance (px², per axis) of the first downsample's kernel at factor `f`: the `f/2` box plus
/// the 13 taps in units of `f/2`, `((f/2)² − 1)/12 + 1.75 (f/2)²` (1.75 for f = 2).
pub fn first_level_variance(factor: u32) -> f64 {
    let h = f64::from(factor.max(2)) / 2.0;
    (h * h - 1.0) / 12.0 + 1.75 * h * h
}

fn rgb(p: &[f32; 4]) -> [f64; 3] {
    [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]
}

/// Runs `f(row_index, row)` over the rows of `out` (`width` values each) on all cores.
fn par_rows<T: Send>(out: &mut [T], width: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows = out.len() / width.max(1);
    let per = rows.div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        for (ci, chunk) in out.chunks_mut(per * width).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (r, row) in chunk.chunks_mut(width).enumerate() {
                    f(ci * per + r, row);
                }
            });
        }
    });
}

/// Weights of a 1D Gaussian of `sigma` over `n` samples with clamp-to-edge folded in:
/// `weights(x)[i]` for output `x`, as (first index, weights).
fn folded_gaussian(sigma: f64, n: usize) -> Vec<(usize, Vec<f64>)> {
    let r = (4.0 * sigma).ceil().max(1.0) as i64;
    let g: Vec<f64> = (-r..=r)
        .map(|d| (-(d as f64).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = g.iter().sum();
    (0..n as i64)
        .map(|x| {
            let lo = (x - r).max(0);
            let hi = (x + r).min(n as i64 - 1);
            let mut w = vec![0.0; (hi - lo + 1) as usize];
            for (k, gk) in g.iter().enumerate() {
                let j = (x - r + k as i64).clamp(0, n as i64 - 1);
                w[(j - lo) as usize] += gk / total;
            }
            (lo as usize, w)
        })
        .collect()
}

/// `G_σ ∗ img` (3 channels, clamp-to-edge), separable.
pub fn gaussian_blur(img: &[[f64; 3]], width: u32, height: u32, sigma: f64) -> Vec<[f64; 3]> {
    let (w, h) = (width as usize, height as usize);
    let wx = folded_gaussian(sigma, w);
    let wy = folded_gaussian(sigma, h);
    let mut tmp = vec![[0.0; 3]; w * h];
    par_rows(&mut tmp, w, |y, row| {
        let src = &img[y * w..(y + 1) * w];
        for (x, o) in row.iter_mut().enumerate() {
            let (lo, ws) = &wx[x];
            let mut a = [0.0; 3];
            for (k, wk) in ws.iter().enumerate() {
                let s = src[lo + k];
                a[0] += wk * s[0];
                a[1] += wk * s[1];
                a[2] += wk * s[2];
            }
            *o = a;
        }
    });
    let mut out = vec![[0.0; 3]; w * h];
    par_rows(&mut out, w, |y, row| {
        let (lo, ws) = &wy[y];
        for (k, wk) in ws.iter().enumerate() {
            let src = &tmp[(lo + k) * w..(lo + k + 1) * w];
            for (o, s) in row.iter_mut().zip(src) {
                o[0] += wk * s[0];
                o[1] += wk * s[1];
                o[2] += wk * s[2];
            }
        }
    });
    out
}

/// The glow term alone (before intensity and composite): Classic's tap average or Bloom's
/// `(1/n) Σ G_{σ_k} ∗ P`. `source` is the glow source (the color when the node has none).
pub fn glow_term(source: &[[f32; 4]], width: u32, height: u32, glow: &Glow) -> Vec<[f64; 3]> {
    match glow.tier {
        GlowTier::Classic => classic_term(source, width, height, glow),
        GlowTier::Bloom => {
            let levels = mip_sizes_max(width, height, glow.mips, glow.max_mip_dimension).len();
            bloom_levels(source, width, height, glow, levels)
                .into_iter()
                .fold(vec![[0.0; 3]; source.len()], |mut acc, l| {
                    for (a, v) in acc.iter_mut().zip(&l) {
                        for c in 0..3 {
                            a[c] += v[c] / levels as f64;
                        }
                    }
                    acc
                })
        }
    }
}

/// The first bloom level `D_1` in f64 at first-level factor `factor` (2 without
/// [`Glow::max_mip_dimension`]): the 13-tap downsample, at `ceil(width/f) × ceil(height/f)`,
/// of the grid `B` of `(f/2)×(f/2)` box means of `p` (`B = p` for f = 2), clamp-to-edge at the
/// target, Karis-weighted groups when `karis`.
pub fn first_level(
    p: &[[f64; 3]],
    width: u32,
    height: u32,
    karis: bool,
    factor: u32,
) -> Vec<[f64; 3]> {
    let (w, h) = (i64::from(width), i64::from(height));
    let hb = i64::from(factor.max(2) / 2);
    let (w1, h1) = (
        width.div_ceil(factor.max(2)),
        height.div_ceil(factor.max(2)),
    );
    // B on [−2, 2·w1 + 2) × [−2, 2·h1 + 2): every texel the 13 taps read.
    let (bw, bh) = (2 * i64::from(w1) + 4, 2 * i64::from(h1) + 4);
    let inv = 1.0 / (hb * hb) as f64;
    let mut rows = vec![[0.0; 3]; (bw * h) as usize];
    par_rows(&mut rows, bw as usize, |y, row| {
        for (i, o) in row.iter_mut().enumerate() {
            let x0 = (i as i64 - 2) * hb;
            for x in x0..x0 + hb {
                let s = p[y * w as usize + x.clamp(0, w - 1) as usize];
                for k in 0..3 {
                    o[k] += s[k];
                }
            }
        }
    });
    let mut b = vec![[0.0; 3]; (bw * bh) as usize];
    par_rows(&mut b, bw as usize, |j, row| {
        let y0 = (j as i64 - 2) * hb;
        for y in y0..y0 + hb {
            let src = &rows[(y.clamp(0, h - 1) * bw) as usize..][..bw as usize];
            for (o, s) in row.iter_mut().zip(src) {
                for k in 0..3 {
                    o[k] += s[k];
                }
            }
        }
        row.iter_mut().for_each(|o| *o = o.map(|v| v * inv));
    });
    let texel = |x: i64, y: i64| b[((y + 2) * bw + x + 2) as usize];
    let corner = |cx: i64, cy: i64| {
        let (a, b) = (texel(cx - 1, cy - 1), texel(cx, cy - 1));
        let (c, d) = (texel(cx - 1, cy), texel(cx, cy));
        [0, 1, 2].map(|k| 0.25 * (a[k] + b[k] + c[k] + d[k]))
    };
    let luma = |c: [f64; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mut out = vec![[0.0; 3]; (w1 * h1) as usize];
    par_rows(&mut out, w1 as usize, |y, row| {
        for (x, o) in row.iter_mut().enumerate() {
            let (cx, cy) = (2 * x as i64 + 1, 2 * y as i64 + 1);
            let t = |dx: i64, dy: i64| corner(cx + dx, cy + dy);
            let avg = |q: [[f64; 3]; 4]| {
                [0, 1, 2].map(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]))
            };
            let groups = [
                (0.5, avg([t(-1, -1), t(1, -1), t(-1, 1), t(1, 1)])),
                (0.125, avg([t(-2, -2), t(0, -2), t(-2, 0), t(0, 0)])),
                (0.125, avg([t(0, -2), t(2, -2), t(0, 0), t(2, 0)])),
                (0.125, avg([t(-2, 0), t(0, 0), t(-2, 2), t(0, 2)])),
                (0.125, avg([t(0, 0), t(2, 0), t(0, 2), t(2, 2)])),
            ];
            let (mut sum, mut wsum) = ([0.0; 3], 0.0);
            for (f, g) in groups {
                let wg = if karis { f / (1.0 + luma(g)) } else { f };
                for k in 0..3 {
                    sum[k] += wg * g[k];
                }
                wsum += wg;
            }
            *o = sum.map(|v| v / wsum);
        }
    });
    out
}

/// Weights from a lattice of `n_in` point masses at `f·q + f/2` (`f` = `spacing`; clamped
/// beyond the ends) to `n_out` pixel centers `x + 0.5`, Gaussian of `sigma`, normalised.
fn folded_lattice(sigma: f64, n_out: usize, n_in: usize, spacing: u32) -> Vec<(usize, Vec<f64>)> {
    let r = 4.0 * sigma;
    let f = f64::from(spacing);
    (0..n_out)
        .map(|x| {
            let t = x as f64 + 0.5;
            let q0 = ((t - 0.5 * f - r) / f).ceil() as i64;
            let q1 = ((t - 0.5 * f + r) / f).floor() as i64;
            let lo = q0.clamp(0, n_in as i64 - 1);
            let hi = q1.clamp(0, n_in as i64 - 1);
            let mut w = vec![0.0; (hi - lo + 1) as usize];
            let mut total = 0.0;
            for q in q0..=q1 {
                let d = f * q as f64 + 0.5 * f - t;
                let g = (-d * d / (2.0 * sigma * sigma)).exp();
                total += g;
                w[(q.clamp(0, n_in as i64 - 1) - lo) as usize] += g;
            }
            w.iter_mut().for_each(|v| *v /= total);
            (lo as usize, w)
        })
        .collect()
}

/// `G_σ ∗ d` evaluated at full resolution, `d` (`w1 × h1`) taken as point masses at the
/// texel centers of a level of spacing `spacing` px (2: half resolution); separable,
/// clamp-to-edge.
pub fn lattice_blur(
    d: &[[f64; 3]],
    [w1, h1]: [u32; 2],
    width: u32,
    height: u32,
    sigma: f64,
    spacing: u32,
) -> Vec<[f64; 3]> {
    let (w1, h1, w) = (w1 as usize, h1 as usize, width as usize);
    let wx = folded_lattice(sigma, w, w1, spacing);
    let wy = folded_lattice(sigma, height as usize, h1, spacing);
    let mut tmp = vec![[0.0; 3]; w * h1];
    par_rows(&mut tmp, w, |y, row| {
        let src = &d[y * w1..(y + 1) * w1];
        for (x, o) in row.iter_mut().enumerate() {
            let (lo, ws) = &wx[x];
            for (k, wk) in ws.iter().enumerate() {
                for c in 0..3 {
                    o[c] += wk * src[lo + k][c];
                }
            }
        }
    });
    let mut out = vec![[0.0; 3]; w * height as usize];
    par_rows(&mut out, w, |y, row| {
        let (lo, ws) = &wy[y];
        for (k, wk) in ws.iter().enumerate() {
            let src = &tmp[(lo + k) * w..(lo + k + 1) * w];
            for (o, s) in row.iter_mut().zip(src) {
                for c in 0..3 {
                    o[c] += wk * s[c];
                }
            }
        }
    });
    out
}

/// The bloom source `P`: sanitized and (threshold > 0) prefiltered, per texel.
pub fn bloom_source(source: &[[f32; 4]], glow: &Glow) -> Vec<[f64; 3]> {
    let t = f64::from(glow.threshold);
    let knee = t * f64::from(glow.softness);
    source
        .iter()
        .map(|p| {
            let c = rgb(p).map(sanitize_glow);
            if glow.threshold > 0.0 {
                prefilter(c, t, knee)
            } else {
                c
            }
        })
        .collect()
}

/// Level `k = 1..=levels` of the bloom kernel (unweighted): `G_{σ_k} ∗ P`, or with the firefly
/// guard `G_{σ'_k} ∗ D_1` (see the module docs), at the first-level factor that
/// `glow.max_mip_dimension` gives at `width × height`. Sweeps share them across mip counts.
pub fn bloom_levels(
    source: &[[f32; 4]],
    width: u32,
    height: u32,
    glow: &Glow,
    levels: usize,
) -> Vec<Vec<[f64; 3]>> {
    let p = bloom_source(source, glow);
    let f = first_mip_factor(width, height, glow.max_mip_dimension);
    if glow.firefly_guard {
        let d1 = first_level(&p, width, height, true, f);
        let l1 = [width.div_ceil(f), height.div_ceil(f)];
        let v1 = first_level_variance(f);
        bloom_sigmas_for(levels, f)
            .into_iter()
            .map(|s| lattice_blur(&d1, l1, width, height, (s * s - v1).sqrt(), f))
            .collect()
    } else {
        bloom_sigmas_for(levels, f)
            .into_iter()
            .map(|s| gaussian_blur(&p, width, height, s))
            .collect()
    }
}

fn classic_term(source: &[[f32; 4]], width: u32, height: u32, glow: &Glow) -> Vec<[f64; 3]> {
    let (w, h) = (width as i64, height as i64);
    let s: Vec<[f64; 3]> = source.iter().map(|p| rgb(p).map(sanitize_base)).collect();
    let taps = classic_offsets(glow.taps, f64::from(glow.radius));
    let texel = |x: i64, y: i64| s[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let mut out = vec![[0.0; 3]; source.len()];
    par_rows(&mut out, width as usize, |y, row| {
        for (x, o) in row.iter_mut().enumerate() {
            let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
            let mut a = [0.0; 3];
            for t in &taps {
                let (qx, qy) = (cx + t[0] - 0.5, cy + t[1] - 0.5);
                let (x0, y0) = (qx.floor(), qy.floor());
                let (fx, fy) = (qx - x0, qy - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let (t00, t10) = (texel(x0, y0), texel(x0 + 1, y0));
                let (t01, t11) = (texel(x0, y0 + 1), texel(x0 + 1, y0 + 1));
                for c in 0..3 {
                    let top = t00[c] + (t10[c] - t00[c]) * fx;
                    let bot = t01[c] + (t11[c] - t01[c]) * fx;
                    a[c] += t[2] * (top + (bot - top) * fy).max(0.0);
                }
            }
            *o = a;
        }
    });
    out
}

/// The composite: `base_scale · sanitize(color) + intensity · glow`, clamped to ±`F16_MAX`;
/// alpha is the color's.
pub fn composite(color: &[[f32; 4]], glow_term: &[[f64; 3]], glow: &Glow) -> Vec<[f64; 4]> {
    let bs = f64::from(glow.base_scale());
    let i = f64::from(glow.intensity);
    color
        .iter()
        .zip(glow_term)
        .map(|(c, g)| {
            let b = c.map(|v| sanitize_base(f64::from(v)));
            [
                (b[0] * bs + i * g[0]).clamp(-F16, F16),
                (b[1] * bs + i * g[1]).clamp(-F16, F16),
                (b[2] * bs + i * g[2]).clamp(-F16, F16),
                b[3],
            ]
        })
        .collect()
}

/// The whole node in f64: `composite(color, glow_term(source or color))`.
pub fn glow_reference(
    color: &[[f32; 4]],
    source: Option<&[[f32; 4]]>,
    width: u32,
    height: u32,
    glow: &Glow,
) -> Vec<[f64; 4]> {
    let g = glow_term(source.unwrap_or(color), width, height, glow);
    composite(color, &g, glow)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_keeps_mass_and_variance() {
        let (w, h) = (129u32, 1u32);
        let mut img = vec![[0.0; 3]; 129];
        img[64] = [1.0, 2.0, 0.0];
        let s = 5.0;
        let out = gaussian_blur(&img, w, h, s);
        let mass: f64 = out.iter().map(|p| p[0]).sum();
        assert!((mass - 1.0).abs() < 1e-12);
        let var: f64 = out
            .iter()
            .enumerate()
            .map(|(x, p)| p[0] * (x as f64 - 64.0).powi(2))
            .sum();
        assert!((var - s * s).abs() < 1e-3 * s * s, "{var}");
    }

    #[test]
    fn sigmas_grow_by_two() {
        let s = bloom_sigmas(6);
        assert!((s[0] - 4.5f64.sqrt()).abs() < 1e-12);
        for (k, sk) in s.iter().enumerate() {
            let k = k as i32 + 1;
            assert!((sk * sk - 1.5 * (4f64.powi(k) - 1.0)).abs() < 1e-9);
        }
        assert!((s[5] / s[4] - 2.0).abs() < 1e-3);
    }

    /// The closed form `σ_k² = (f/2)² · 4.5 (4^k − 1)/3` against the sum of the per-step
    /// variances it comes from (module docs), and the f = 2 constants.
    #[test]
    fn sigmas_with_a_first_factor() {
        assert!((first_level_variance(2) - 1.75).abs() < 1e-12);
        for f in [2u32, 4, 8, 64] {
            let (ff, h) = (f64::from(f), f64::from(f) / 2.0);
            for (k, s) in bloom_sigmas_for(7, f).iter().enumerate() {
                let k = k as i32 + 1;
                let steps = (h * h - 1.0) / 12.0
                    + 1.75 * h * h
                    + (2.0 * ff * ff + 1.0) / 12.0
                    + 0.5 * ff * ff
                    + 1.5 * ff * ff * (4f64.powi(k - 1) - 1.0);
                assert!((s * s - steps).abs() < 1e-9 * steps, "f {f} k {k}");
            }
        }
        assert_eq!(bloom_sigmas_for(6, 2), bloom_sigmas(6));
    }

    /// `first_level` at f = 4 is the f = 2 filter on the 2×2 box means: a constant stays
    /// constant, and an impulse keeps its mass (away from the borders, linear).
    #[test]
    fn first_level_with_a_box() {
        let (w, h) = (64u32, 40u32);
        let c = vec![[3.0, 1.0, 0.5]; (w * h) as usize];
        for karis in [false, true] {
            let d = first_level(&c, w, h, karis, 4);
            assert_eq!(d.len(), 16 * 10);
            assert!(d
                .iter()
                .all(|v| (v[0] - 3.0).abs() < 1e-12 && (v[2] - 0.5).abs() < 1e-12));
        }
        let mut p = vec![[0.0; 3]; (w * h) as usize];
        p[(20 * w + 30) as usize] = [16.0, 0.0, 0.0];
        let d = first_level(&p, w, h, false, 4);
        let mass: f64 = d.iter().map(|v| v[0]).sum::<f64>() * 16.0;
        assert!((mass - 16.0).abs() < 1e-9, "{mass}");
    }
}
