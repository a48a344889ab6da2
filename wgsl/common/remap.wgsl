// The remapping functions of the thesis, Appendix B. CPU twins: src/remap.rs.
#define_import_path sfumato::remap
#import sfumato::math::{nan_to_zero, is_nan_f32, is_finite_f32}

/// |x| limit of `bounce`, so 4x(1-x) stays finite in f32.
const BOUNCE_LIMIT: f32 = 1e18;

/// Bounce 4x(1-x): 0 at 0 and 1, 1 at 1/2.
/// NaN -> 0; x is clamped to [-1e18, 1e18] so the result is always finite.
fn bounce(x: f32) -> f32 {
    let t = clamp(nan_to_zero(x), -BOUNCE_LIMIT, BOUNCE_LIMIT);
    return 4.0 * t * (1.0 - t);
}

/// S-curve x^2(3-2x): 0 -> 0, 1 -> 1, zero slope at both ends.
/// x is clamped to [0, 1]; NaN -> 0.
fn s_curve(x: f32) -> f32 {
    let t = clamp(nan_to_zero(x), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

/// Smoothbump (4x(1-x))^2: a bounce with zero slope at 0 and 1.
/// x is clamped to [0, 1]; NaN -> 0.
fn smoothbump(x: f32) -> f32 {
    let t = clamp(nan_to_zero(x), 0.0, 1.0);
    let b = 4.0 * t * (1.0 - t);
    return b * b;
}

/// Smoothstep from x0 to x1 (clamped s-curve). x0 == x1 is a step at x0 (1 for x >= x0),
/// never a division by zero. NaN x gives 0.
fn smoothstep_safe(x0: f32, x1: f32, x: f32) -> f32 {
    if (is_nan_f32(x)) {
        return 0.0;
    }
    let w = x1 - x0;
    if (w == 0.0 || !is_finite_f32(w)) {
        return select(0.0, 1.0, x >= x0);
    }
    return s_curve((x - x0) / w);
}

/// Plywood remap (x - x^a) * inv_fmax with a = 1 + a_minus_1, evaluated as
/// -x * expm1(a_minus_1 * ln x) * inv_fmax so it stays accurate as a -> 1 (where x - x^a
/// cancels). Pass `a_minus_1` and `inv_fmax = plywood_inv_max(a)` from the CPU in f64
/// (src/remap.rs). x is clamped to [0, 1] (NaN -> 0); the result is clamped to [0, 1].
fn plywood(x: f32, a_minus_1: f32, inv_fmax: f32) -> f32 {
    let t = clamp(nan_to_zero(x), 1e-30, 1.0);
    let y = a_minus_1 * log(t);
    // expm1(y): series for small |y|, exp(y) - 1 otherwise.
    let em1 = select(exp(y) - 1.0, y * (1.0 + y * (0.5 + y * (1.0 / 6.0))), abs(y) < 1e-3);
    return clamp(-t * em1 * inv_fmax, 0.0, 1.0);
}
