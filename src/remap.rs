//! The remapping functions of the thesis (Appendix B), on the CPU in f64.
//!
//! The WGSL twins live in `wgsl/common/remap.wgsl` (`#import sfumato::remap::{...}`).
//! All functions return a finite value for every input: NaN in gives 0 out (documented per
//! function), so they are safe to call on untrusted parameters.

use crate::error::{Error, Result};

fn nan_to_zero(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x
    }
}

/// |x| limit of [`bounce`] (the WGSL twin uses the same, so 4x(1−x) stays finite in f32).
pub const BOUNCE_LIMIT: f64 = 1e18;

/// Bounce `4x(1−x)`: 0 at 0 and 1, peak 1 at ½, negative outside [0, 1]. NaN → 0; x is
/// clamped to [−1e18, 1e18] so the result is always finite (also in f32).
pub fn bounce(x: f64) -> f64 {
    let x = nan_to_zero(x).clamp(-BOUNCE_LIMIT, BOUNCE_LIMIT);
    4.0 * x * (1.0 - x)
}

/// S-curve `x²(3−2x)` on x clamped to [0, 1] (NaN → 0): 0 → 0, 1 → 1, zero slope at both ends.
pub fn s_curve(x: f64) -> f64 {
    let x = nan_to_zero(x).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Smoothbump `(4x(1−x))²` on x clamped to [0, 1] (NaN → 0): 0 at both ends with zero slope,
/// peak 1 at ½.
pub fn smoothbump(x: f64) -> f64 {
    let x = nan_to_zero(x).clamp(0.0, 1.0);
    let b = 4.0 * x * (1.0 - x);
    b * b
}

/// Smoothstep from `x0` to `x1`: the s-curve of `(x − x0)/(x1 − x0)` clamped to [0, 1].
/// `x0 == x1` is a step at `x0` (0 below, 1 at and above), never a division by zero;
/// `x1 < x0` gives the mirrored curve; NaN x → 0.
pub fn smoothstep(x0: f64, x1: f64, x: f64) -> f64 {
    if x.is_nan() {
        return 0.0;
    }
    let w = x1 - x0;
    if w == 0.0 || !w.is_finite() {
        return if x >= x0 { 1.0 } else { 0.0 };
    }
    s_curve((x - x0) / w)
}

/// Smallest exponent accepted by [`plywood_inv_max`]: `a` must exceed 1 for `x − x^a` to have
/// an interior maximum on (0, 1).
pub const PLYWOOD_MIN_A: f64 = 1.0;

/// `1/f_max` of the plywood remap `f(x) = x − x^a`: `a^(a/(a−1)) / (a−1)` (thesis, "Wood").
///
/// Valid range: `a > 1`, finite. As `a → 1` the formula is 0·∞; this function takes the limit
/// analytically: with `ε = a − 1`, `f_max = ε·a^(−a/ε)/a` and `a^(a/ε) → e·(1 + ε/2 + …)`, so
/// `1/f_max ≈ e/ε` near 1 and is evaluated in a form that stays finite for every `a > 1`
/// (`exp((a/ε)·ln a)` computed as `exp(a·ln_1p(ε)/ε)`).
///
/// # Errors
/// [`Error::InvalidParameter`] for `a ≤ 1`, NaN or infinite `a` (there is no maximum to
/// normalise by: `x − x^a ≤ 0` on [0, 1]).
pub fn plywood_inv_max(a: f64) -> Result<f64> {
    if !a.is_finite() || a <= PLYWOOD_MIN_A {
        return Err(Error::invalid(
            "remap",
            "plywood.a",
            a,
            "must be finite and > 1 (x - x^a has no maximum on (0,1) for a <= 1)",
        ));
    }
    let eps = a - 1.0;
    // a^(a/(a-1)) = exp(a * ln(a) / eps) with ln(a) = ln_1p(eps): exact near a = 1.
    let log_pow = a * eps.ln_1p() / eps;
    let inv = (log_pow - eps.ln()).exp();
    Ok(inv)
}

/// Plywood remap `(x − x^a)·(1/f_max)` on x clamped to [0, 1] (NaN → 0), peak exactly 1 at
/// `x* = a^(−1/(a−1))`. Evaluated as `−x·expm1((a−1)·ln x)/f_max`, which does not cancel as
/// `a → 1` (the WGSL twin takes `a − 1` from the CPU for the same reason).
///
/// # Errors
/// As [`plywood_inv_max`].
pub fn plywood(x: f64, a: f64) -> Result<f64> {
    let inv = plywood_inv_max(a)?;
    let x = nan_to_zero(x).clamp(0.0, 1.0);
    Ok((-x * ((a - 1.0) * x.ln()).exp_m1() * inv).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes() {
        assert_eq!(bounce(0.0), 0.0);
        assert_eq!(bounce(1.0), 0.0);
        assert_eq!(bounce(0.5), 1.0);
        assert_eq!(s_curve(0.5), 0.5);
        assert_eq!(s_curve(1.0), 1.0);
        assert_eq!(smoothbump(0.5), 1.0);
        assert!((smoothbump(0.25) - 0.5625).abs() < 1e-15);
        assert!((smoothstep(0.2, 0.4, 0.3) - 0.5).abs() < 1e-12);
        assert!((smoothstep(0.0, 2.0, 0.5) - 0.15625).abs() < 1e-15);
    }

    #[test]
    fn smoothstep_degenerate_is_step() {
        assert_eq!(smoothstep(0.5, 0.5, 0.49), 0.0);
        assert_eq!(smoothstep(0.5, 0.5, 0.5), 1.0);
        assert_eq!(smoothstep(0.5, 0.5, 7.0), 1.0);
        assert_eq!(smoothstep(0.0, 1.0, f64::NAN), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, -5.0), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, 5.0), 1.0);
    }

    #[test]
    fn plywood_peak_is_one() {
        for a in [1.000_000_1, 1.001, 1.5, 2.0, 3.0, 10.0, 100.0] {
            let inv = plywood_inv_max(a).unwrap();
            // independent check: f_max at x* = a^(-1/(a-1)), computed directly
            let xs = a.powf(-1.0 / (a - 1.0));
            let fmax = xs - xs.powf(a);
            assert!(
                ((1.0 / fmax) / inv - 1.0).abs() < 1e-6,
                "a={a}: {inv} vs {}",
                1.0 / fmax
            );
            assert!((plywood(xs, a).unwrap() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn plywood_limit_near_one() {
        // 1/f_max ~ e/eps as a -> 1.
        for eps in [1e-6, 1e-9, 1e-12] {
            let inv = plywood_inv_max(1.0 + eps).unwrap();
            assert!(inv.is_finite());
            assert!(
                (inv * eps / std::f64::consts::E - 1.0).abs() < 1e-3,
                "eps={eps}: {inv}"
            );
        }
        assert!(plywood_inv_max(1.0).is_err());
        assert!(plywood_inv_max(0.5).is_err());
        assert!(plywood_inv_max(f64::NAN).is_err());
        assert!(plywood_inv_max(f64::INFINITY).is_err());
    }
}
