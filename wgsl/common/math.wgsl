// Shared numeric helpers. Must stay in sync with nothing on the Rust side (pure functions).
#define_import_path sfumato::math

/// True when x is neither NaN nor +-Inf (bit test: immune to fast-math folding).
fn is_finite_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

/// True when x is NaN (bit test).
fn is_nan_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

/// x, or 0 when x is NaN (infinities pass through).
fn nan_to_zero(x: f32) -> f32 {
    return select(x, 0.0, is_nan_f32(x));
}

/// x if finite, otherwise `fallback`.
fn finite_or(x: f32, fallback: f32) -> f32 {
    return select(fallback, x, is_finite_f32(x));
}

/// Component-wise `finite_or` for vec3.
fn finite_or3(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(finite_or(v.x, fallback.x), finite_or(v.y, fallback.y), finite_or(v.z, fallback.z));
}

/// Component-wise `finite_or` for vec4.
fn finite_or4(v: vec4<f32>, fallback: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(finite_or(v.x, fallback.x), finite_or(v.y, fallback.y),
                     finite_or(v.z, fallback.z), finite_or(v.w, fallback.w));
}

/// Largest finite f16 value: HDR outputs are clamped below it so Rgba16Float never stores Inf.
const F16_MAX: f32 = 65504.0;
