// Volumetric fog: one compute pass over the host's HDR color (read from a node-owned copy) and
// depth, writing the host color. Tier defs: TIER_CLASSIC, TIER_INTEGRATED, TIER_MARCHED (exactly
// one). Marched noise: NOISE_VOLUME (the shared volume) or ALU noise. Output format def:
// OUT_RGBA32F (default rgba16float). Formulas: src/effects/fog/mod.rs; the f64 reference is
// src/effects/fog/reference.rs.
#import sfumato::view::{View, world_from_uv_depth}
#import sfumato::math::{is_finite_f32, is_nan_f32, F16_MAX}
#ifdef TIER_MARCHED
#import sfumato::noise::pcg_hash
#ifdef NOISE_VOLUME
#import sfumato::noise::sample_noise_volume
#else
#import sfumato::noise::noise_fbm
#endif
#endif

/// Must be kept in sync with `FogUniform` in src/effects/fog/node.rs (a test compares sizes).
struct FogParams {
    /// Mist color m_col.
    mist_color: vec3<f32>,
    /// Optical density sigma per world unit.
    density: f32,
    /// Noise tile coordinates of the camera (wrapped to [0,1) in f64 on the CPU).
    noise_origin: vec3<f32>,
    /// Noise tiles per world unit.
    noise_scale: f32,
    /// Target size in pixels.
    size: vec2<u32>,
    /// Number of lights in `lights`.
    light_count: u32,
    /// March steps.
    steps: u32,
    /// Ray length for sky pixels and the largest segment length.
    max_distance: f32,
    /// Density contrast.
    contrast: f32,
    /// 1: jittered march start, 0: midpoint rule.
    jitter: u32,
    /// Frame index modulo 2^24 (jitter seed).
    frame: u32,
}

/// Must be kept in sync with `LightGpu` in src/effects/fog/node.rs.
struct FogLight {
    /// Position relative to the camera (subtracted in f64 on the CPU).
    position: vec3<f32>,
    /// Constant attenuation c.
    c: f32,
    /// Color l_col.
    color: vec3<f32>,
    /// Quadratic attenuation q.
    q: f32,
}

/// A camera-relative view: world_from_clip maps clip space to positions relative to the camera.
@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<uniform> fog: FogParams;
@group(0) @binding(2) var<storage, read> lights: array<FogLight>;
@group(0) @binding(3) var scene_color: texture_2d<f32>;
#ifdef DEPTH_MS
// multisampled depth (a host rendering with MSAA): sample 0 of each pixel is read
@group(0) @binding(4) var scene_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(4) var scene_depth: texture_depth_2d;
#endif
#ifdef OUT_RGBA32F
@group(0) @binding(5) var out_color: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(5) var out_color: texture_storage_2d<rgba16float, write>;
#endif
#ifdef NOISE_VOLUME
@group(0) @binding(6) var noise_volume: texture_3d<f32>;
@group(0) @binding(7) var noise_sampler: sampler;
#endif

/// NaN -> 0, then clamp to [0, F16_MAX] (+Inf -> F16_MAX, -Inf -> 0).
fn sanitize(x: f32) -> f32 {
    return clamp(select(x, 0.0, is_nan_f32(x)), 0.0, F16_MAX);
}

/// (1 - exp(-t)) / t, 1 at t = 0; t >= 0.
fn phi(t: f32) -> f32 {
    if (t < 1e-3) {
        return 1.0 - t * (0.5 - t * (1.0 / 6.0));
    }
    return (1.0 - exp(-t)) / t;
}

/// atan(z) / z, 1 at z = 0.
fn atanc(z: f32) -> f32 {
    if (abs(z) < 1e-3) {
        return 1.0 - z * z * (1.0 / 3.0);
    }
    return atan(z) / z;
}

/// End point of the pixel's segment, relative to the camera. Non-finite reconstructions
/// (reverse-Z infinite sky), points behind the camera and points beyond max_distance become the
/// point at max_distance along the view direction through depth 0.5.
fn segment_end(uv: vec2<f32>, depth: f32) -> vec3<f32> {
    let p = world_from_uv_depth(view, uv, depth);
    let q = world_from_uv_depth(view, uv, 0.5);
    let dir = q * inverseSqrt(dot(q, q));
    let len = length(p);
    let sky = !is_finite_f32(len) || !(len <= fog.max_distance) || dot(p, dir) < 0.0;
    return select(p, dir * fog.max_distance, sky);
}

#ifdef TIER_CLASSIC
/// The seed: a_i = 1 / (c + q d^2), d from the light to the closest point of the segment
/// (t clamped to [0, 1]); out = f max(0, 1 - sum a) + m sum l a.
fn fog_color(f: vec3<f32>, end: vec3<f32>, id: vec2<u32>) -> vec3<f32> {
    let len2 = dot(end, end);
    var sum_a = 0.0;
    var sum_la = vec3<f32>(0.0);
    for (var i = 0u; i < fog.light_count; i++) {
        let l = lights[i];
        var t = 0.0;
        if (len2 > 0.0) {
            t = clamp(dot(l.position, end) / len2, 0.0, 1.0);
        }
        let r = l.position - end * t;
        let a = 1.0 / (l.c + l.q * dot(r, r));
        sum_a += a;
        sum_la += l.color * a;
    }
    return f * max(1.0 - sum_a, 0.0) + fog.mist_color * sum_la;
}
#endif

#ifdef TIER_INTEGRATED
/// W = A * integral_0^L dx / (A + q (x - x0)^2) = (atan(k(L - x0)) - atan(-k x0)) / k with
/// k = sqrt(q / A): the atan difference taken as atan((a - b)/(1 + ab)) when a, b share a sign
/// (no cancellation; a - b = kL exactly), as a sum otherwise; never divides by k.
fn effective_length(len: f32, x0: f32, k: f32) -> f32 {
    let a = k * (len - x0);
    let b = -k * x0;
    if (a * b >= 0.0) {
        let den = 1.0 + a * b;
        return (len / den) * atanc(k * len / den);
    }
    return (len - x0) * atanc(a) + x0 * atanc(b);
}

/// tau_i = sigma * W_i / A_i, tau = sum tau_i, E = sum l_i tau_i;
/// out = f exp(-tau) + m E (1 - exp(-tau)) / tau.
fn fog_color(f: vec3<f32>, end: vec3<f32>, id: vec2<u32>) -> vec3<f32> {
    let len = length(end);
    var tau = 0.0;
    var e = vec3<f32>(0.0);
    if (len > 0.0) {
        let dir = end / len;
        for (var i = 0u; i < fog.light_count; i++) {
            let l = lights[i];
            let x0 = dot(l.position, dir);
            let r = l.position - dir * x0;
            let area = l.c + l.q * dot(r, r);
            let k = sqrt(l.q / area);
            let t = fog.density * effective_length(len, x0, k) / area;
            tau += t;
            e += l.color * t;
        }
    }
    return f * exp(-tau) + fog.mist_color * e * phi(tau);
}
#endif

#ifdef TIER_MARCHED
/// D = 2 saturate(0.5 + contrast (n - 0.5)), n = noise channel r at camera-relative p.
fn density_at(p: vec3<f32>) -> f32 {
    let u = fog.noise_origin + p * fog.noise_scale;
#ifdef NOISE_VOLUME
    let n = sample_noise_volume(noise_volume, noise_sampler, u, 0.0).r;
#else
    let n = clamp(0.5 + 0.5 * noise_fbm(u, 0u), 0.0, 1.0);
#endif
    return 2.0 * clamp(0.5 + fog.contrast * (n - 0.5), 0.0, 1.0);
}

/// Per step of length delta: k = sigma D sum rho_i, in-scattering T sigma D delta phi(k delta)
/// m sum l_i rho_i, T *= exp(-k delta); out = f T + in-scattering.
fn fog_color(f: vec3<f32>, end: vec3<f32>, id: vec2<u32>) -> vec3<f32> {
    let n = max(fog.steps, 1u);
    let inv_n = 1.0 / f32(n);
    let delta = length(end) * inv_n;
    var xi = 0.5;
    if (fog.jitter != 0u) {
        let h = pcg_hash(id.x + pcg_hash(id.y + pcg_hash(fog.frame)));
        xi = f32(h >> 8u) * (1.0 / 16777216.0);
    }
    var tr = 1.0;
    var s = vec3<f32>(0.0);
    if (delta > 0.0) {
        for (var j = 0u; j < n; j++) {
            let p = end * ((f32(j) + xi) * inv_n);
            let d = density_at(p);
            var rho = 0.0;
            var lrho = vec3<f32>(0.0);
            for (var i = 0u; i < fog.light_count; i++) {
                let l = lights[i];
                let r = l.position - p;
                let w = 1.0 / (l.c + l.q * dot(r, r));
                rho += w;
                lrho += l.color * w;
            }
            let sd = fog.density * d * delta;
            let opt = sd * rho;
            s += lrho * (tr * sd * phi(opt));
            tr *= exp(-opt);
        }
    }
    return f * tr + fog.mist_color * s;
}
#endif

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= fog.size.x || gid.y >= fog.size.y) {
        return;
    }
    let id = gid.xy;
    let raw = textureLoad(scene_color, vec2<i32>(id), 0);
    let f = vec4<f32>(sanitize(raw.x), sanitize(raw.y), sanitize(raw.z), sanitize(raw.w));
    let depth = textureLoad(scene_depth, vec2<i32>(id), 0);
    let uv = (vec2<f32>(id) + vec2<f32>(0.5)) / vec2<f32>(fog.size);
    let end = segment_end(uv, depth);
    let c = fog_color(f.xyz, end, id);
    let out = vec4<f32>(sanitize(c.x), sanitize(c.y), sanitize(c.z), f.w);
    textureStore(out_color, vec2<i32>(id), out);
}
