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

use super::node::classic_offsets;
use super::settings::{mip_sizes, Glow, GlowTier, F16_MAX};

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

/// σ (full-resolution pixels) of each of `levels` bloom levels.
pub fn bloom_sigmas(levels: usize) -> Vec<f64> {
    (1..=levels)
        .map(|k| (4.5 * (4f64.powi(k as i32) - 1.0) / 3.0).sqrt())
        .collect()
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
            let levels = mip_sizes(width, height, glow.mips).len();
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

/// The first bloom level `D_1` in f64: the 13-tap downsample of `p` (`width × height`) at
/// `ceil(width/2) × ceil(height/2)` with clamp-to-edge, Karis-weighted groups when `karis`.
pub fn first_level(p: &[[f64; 3]], width: u32, height: u32, karis: bool) -> Vec<[f64; 3]> {
    let (w, h) = (i64::from(width), i64::from(height));
    let (w1, h1) = (width.div_ceil(2), height.div_ceil(2));
    let texel = |x: i64, y: i64| p[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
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

/// Weights from a lattice of `n_in` point masses at `2q + 1` (clamped beyond the ends) to
/// `n_out` pixel centers `x + 0.5`, Gaussian of `sigma`, normalised.
fn folded_lattice(sigma: f64, n_out: usize, n_in: usize) -> Vec<(usize, Vec<f64>)> {
    let r = 4.0 * sigma;
    (0..n_out)
        .map(|x| {
            let t = x as f64 + 0.5;
            let q0 = ((t - 1.0 - r) / 2.0).ceil() as i64;
            let q1 = ((t - 1.0 + r) / 2.0).floor() as i64;
            let lo = q0.clamp(0, n_in as i64 - 1);
            let hi = q1.clamp(0, n_in as i64 - 1);
            let mut w = vec![0.0; (hi - lo + 1) as usize];
            let mut total = 0.0;
            for q in q0..=q1 {
                let d = (2 * q + 1) as f64 - t;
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
/// half-resolution texel centers; separable, clamp-to-edge.
pub fn lattice_blur(
    d: &[[f64; 3]],
    w1: u32,
    h1: u32,
    width: u32,
    height: u32,
    sigma: f64,
) -> Vec<[f64; 3]> {
    let (w1, h1, w) = (w1 as usize, h1 as usize, width as usize);
    let wx = folded_lattice(sigma, w, w1);
    let wy = folded_lattice(sigma, height as usize, h1);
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
/// guard `G_{σ'_k} ∗ D_1` (see the module docs). Sweeps share them across mip counts.
pub fn bloom_levels(
    source: &[[f32; 4]],
    width: u32,
    height: u32,
    glow: &Glow,
    levels: usize,
) -> Vec<Vec<[f64; 3]>> {
    let p = bloom_source(source, glow);
    if glow.firefly_guard {
        let d1 = first_level(&p, width, height, true);
        let (w1, h1) = (width.div_ceil(2), height.div_ceil(2));
        bloom_sigmas(levels)
            .into_iter()
            .map(|s| lattice_blur(&d1, w1, h1, width, height, (s * s - 1.75).sqrt()))
            .collect()
    } else {
        bloom_sigmas(levels)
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
}
