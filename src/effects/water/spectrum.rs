//! The Ocean tier's wave spectrum on the CPU in f64: the initial amplitudes `h₀(k)` of every
//! cascade (uploaded once per settings change), the quantised dispersion and the slab bound.
//! Public so that the lab's f64 reference sums the same waves directly (a DFT).
//!
//! Grid: cascade `c` of size `n` and patch `L` has wave vectors
//! `k = 2π (m_x, m_z) / L` for array index `(u, v)`, `m = u` for `u < n/2`, else `u − n`
//! (FFT order), so the height field at grid point `(j_x, j_z)` (world `x = j L / n`) is
//! `h(x, t) = Σ_k h̃(k, t) e^{i k·x}` with
//! `h̃(k, t) = h₀(k) e^{iωt} + conj(h₀(−k)) e^{−iωt}` (real by construction). The Nyquist row
//! and column (`m = −n/2`) are 0 (their odd derivative terms have no Hermitian partner).
//!
//! Amplitudes: `h₀(k) = ½ (ξ_r + i ξ_i) √S(k) Δk`, `Δk = 2π/L`, `ξ` two standard Gaussians
//! (Box–Muller of a PCG hash of seed, cascade and the signed index `m`, so a wave keeps its
//! amplitude across FFT sizes), so the expected height variance is
//! `Σ S(k) Δk² ≈ ∫ S d²k` (the spectrum's `m₀`).
//!
//! Dispersion (deep water): `ω = √(g|k|)` rounded down to a multiple of `ω₀ = 2π/T` (`T` =
//! [`Water::loop_period`]): `ω = M ω₀` with integer `M`, so `ωt mod 2π = 2π (M τ mod 1)` with
//! `τ = (t mod T)/T` wrapped in f64 on the CPU. `M = 4096 M_hi + M_lo`; the GPU evaluates
//! `fract(M_hi τ₄₀₉₆ + M_lo τ)` with `τ₄₀₉₆ = (4096 τ) mod 1` (also f64 on the CPU), so the
//! phase keeps ≈ 2⁻¹² cycle even for `M` near 2²³.

use super::settings::{Spectrum, Water};

/// Gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

/// One cascade's waves.
#[derive(Clone, Debug, PartialEq)]
pub struct CascadeWaves {
    /// FFT size `n`.
    pub size: u32,
    /// Patch side `L` (m).
    pub patch: f64,
    /// `h₀(k)` per index `v·n + u` (re, im).
    pub h0: Vec<[f64; 2]>,
    /// The quantised dispersion `M` per index (`ω = 2π M / T`).
    pub omega_m: Vec<u32>,
    /// A strict bound on `|h|` of this cascade: `Σ_k |h₀(k)| + |h₀(−k)|`.
    pub height_bound: f64,
}

/// The signed frequency index of array index `u` of an `n`-point FFT.
pub fn signed_index(u: u32, n: u32) -> i64 {
    if u < n / 2 {
        i64::from(u)
    } else {
        i64::from(u) - i64::from(n)
    }
}

fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Two standard Gaussians for (seed, cascade, signed wave index) by Box–Muller: a wave keeps
/// its amplitude when the FFT size changes.
fn gaussians(seed: u32, cascade: u32, mx: i64, mz: i64) -> (f64, f64) {
    let h0 = pcg((mx as i32 as u32) ^ pcg((mz as i32 as u32) ^ pcg(cascade)));
    let h1 = pcg(h0 ^ pcg(seed));
    let h2 = pcg(h1 ^ 0x9e37_79b9);
    let u1 = (f64::from(h1) + 1.0) / 4_294_967_297.0; // (0, 1]
    let u2 = f64::from(h2) / 4_294_967_296.0;
    let r = (-2.0 * u1.ln()).sqrt();
    let a = std::f64::consts::TAU * u2;
    (r * a.cos(), r * a.sin())
}

/// The directional spectrum density `S(k)` (m⁴) at wave vector `(kx, kz)` for `water`.
pub fn density(water: &Water, kx: f64, kz: f64) -> f64 {
    let k = kx.hypot(kz);
    let u = f64::from(water.wind_speed);
    if k <= 0.0 || u < 1e-3 {
        return 0.0;
    }
    let w = water.wind_direction.as_dvec2().normalize_or_zero();
    let cos = (kx * w.x + kz * w.y) / k;
    let amp = f64::from(water.amplitude);
    match water.spectrum {
        Spectrum::Phillips => {
            let l = u * u / GRAVITY;
            let damp = (-(k * l * 1e-3).powi(2)).exp();
            2e-3 * amp * (-1.0 / (k * l).powi(2)).exp() / k.powi(4) * cos * cos * damp
        }
        Spectrum::Jonswap => {
            if cos <= 0.0 {
                return 0.0;
            }
            let f = f64::from(water.fetch);
            let g = GRAVITY;
            let omega = (g * k).sqrt();
            let alpha = 0.076 * (u * u / (f * g)).powf(0.22);
            let wp = 22.0 * (g * g / (u * f)).powf(1.0 / 3.0);
            let sigma = if omega <= wp { 0.07 } else { 0.09 };
            let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
            let s_omega = alpha * g * g / omega.powi(5)
                * (-1.25 * (wp / omega).powi(4)).exp()
                * 3.3f64.powf(r);
            let dw_dk = g / (2.0 * omega);
            let spread = 2.0 / std::f64::consts::PI * cos * cos;
            amp * s_omega * dw_dk / k * spread
        }
    }
}

/// The wave-number band cascade `c` keeps: `(lo, hi]` with `hi = π n / L_c` and
/// `lo = π n / L_{c−1}` (0 for the first cascade).
pub fn band(water: &Water, c: usize) -> (f64, f64) {
    let n = f64::from(water.fft_size);
    let nyq = |i: usize| std::f64::consts::PI * n / f64::from(water.patch_sizes[i]);
    let lo = if c == 0 { 0.0 } else { nyq(c - 1) };
    (lo, nyq(c))
}

/// The waves of cascade `c` (< [`Water::cascades`]) of `water`.
pub fn cascade_waves(water: &Water, c: usize) -> CascadeWaves {
    let n = water.fft_size;
    let l = f64::from(water.patch_sizes[c]);
    let dk = std::f64::consts::TAU / l;
    let omega0 = std::f64::consts::TAU / f64::from(water.loop_period);
    let (lo, hi) = band(water, c);
    let len = (n * n) as usize;
    let mut h0 = vec![[0.0; 2]; len];
    let mut omega_m = vec![0u32; len];
    for v in 0..n {
        for u in 0..n {
            let (mx, mz) = (signed_index(u, n), signed_index(v, n));
            let i = (v * n + u) as usize;
            let (kx, kz) = (mx as f64 * dk, mz as f64 * dk);
            let k = kx.hypot(kz);
            omega_m[i] = ((GRAVITY * k).sqrt() / omega0).floor().min(16_777_215.0) as u32;
            let nyquist = mx == -i64::from(n / 2) || mz == -i64::from(n / 2);
            if nyquist || k <= lo || k > hi {
                continue;
            }
            let s = density(water, kx, kz);
            if s <= 0.0 || !s.is_finite() {
                continue;
            }
            let (xr, xi) = gaussians(water.seed, c as u32, mx, mz);
            let a = 0.5 * s.sqrt() * dk;
            h0[i] = [xr * a, xi * a];
        }
    }
    let minus = |u: u32| (n - u) % n;
    let mut bound = 0.0;
    for v in 0..n {
        for u in 0..n {
            let a = h0[(v * n + u) as usize];
            let b = h0[(minus(v) * n + minus(u)) as usize];
            bound += a[0].hypot(a[1]) + b[0].hypot(b[1]);
        }
    }
    CascadeWaves {
        size: n,
        patch: l,
        h0,
        omega_m,
        height_bound: bound,
    }
}

/// `τ = (t mod T)/T` and `τ₄₀₉₆ = (4096 τ) mod 1`, both in f64.
pub fn phases(time: f64, loop_period: f64) -> (f64, f64) {
    let tau = crate::view::wrap_time(time, loop_period) / loop_period;
    (tau, crate::view::wrap_time(4096.0 * tau, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jonswap_integrates_to_its_variance_over_directions() {
        // ∫∫ S(k) d²k over a fine polar grid equals ∫ S(ω) dω (the spreading integrates to 1)
        let w = Water::CALM_SEA;
        let (mut sum2d, mut sum1d) = (0.0, 0.0);
        let nk = 4000;
        for i in 1..nk {
            let k = i as f64 * 2e-3;
            let dk = 2e-3;
            let nt = 256;
            for j in 0..nt {
                let th = (j as f64 + 0.5) / nt as f64 * std::f64::consts::TAU;
                sum2d += density(&w, k * th.cos(), k * th.sin())
                    * k
                    * dk
                    * (std::f64::consts::TAU / nt as f64);
            }
            // along the wind: S(k, 0) k / (2/π) = S(ω) dω/dk
            let s_dir = density(&w, k, 0.0) * k / (2.0 / std::f64::consts::PI);
            sum1d += s_dir * dk;
        }
        assert!((sum2d / sum1d - 1.0).abs() < 1e-3, "{sum2d} vs {sum1d}");
    }

    #[test]
    fn zero_wind_is_an_empty_spectrum() {
        let w = Water {
            wind_speed: 0.0,
            fft_size: 16,
            ..Water::CALM_SEA
        };
        let c = cascade_waves(&w, 0);
        assert!(c.h0.iter().all(|h| *h == [0.0, 0.0]));
        assert_eq!(c.height_bound, 0.0);
    }

    #[test]
    fn phases_wrap_in_f64() {
        let (t, t4) = phases(1e7 + 0.25, 600.0);
        let want = (1e7f64 + 0.25).rem_euclid(600.0) / 600.0;
        assert!((t - want).abs() < 1e-12);
        assert!((0.0..1.0).contains(&t4));
    }
}
