// Volumetric fog over the host's HDR color and depth, writing the host color. One module, three
// kinds of pass (exactly one of the pass defs, or none):
//   (none)          the tier's full-resolution pass: out = fog_color(f, segment); tier defs
//                   TIER_CLASSIC, TIER_INTEGRATED, TIER_MARCHED (exactly one);
//   PASS_MARCH_HALF Marched at half resolution, pass A: one ray per 2x2 block (through its
//                   centre, to the depth of its farthest / nearest pixel in a checkerboard
//                   over the blocks), in-scattering rgb + transmittance to
//                   `half_out` (rgba16float) and the ray's segment length to `half_len_out`;
//   PASS_COMPOSITE  pass B: depth-aware (joint bilateral) upsample of pass A's samples and the
//                   composite out = f T + S at full resolution.
// Color defs: COLOR_RW (the host color is bound read_write: the pass loads its own pixel and
// stores the result in place; else it reads a node-owned copy), OUT_RGBA32F (default
// rgba16float). DEPTH_MS: multisampled depth (sample 0). Marched: NOISE_VOLUME (the shared
// volume, else ALU noise), SINGLE_LIGHT (with LIGHT_SLOTS = 1), LIGHT_LANES_8 (LIGHT_SLOTS > 4).
// Any tier: LIGHT_SLOTS = n (1..8 lights, read from the uniform's slots with a constant loop
// bound; Marched keeps their per-ray terms in the lanes of plain vec4 registers, no arrays;
// absent: the lights are read from the storage buffer).
// Formulas: src/effects/fog/mod.rs; the f64 reference is src/effects/fog/reference.rs.
#import sfumato::math::{is_nan_f32, F16_MAX}
#ifdef TIER_MARCHED
#import sfumato::noise::pcg_hash
#ifndef NOISE_VOLUME
#import sfumato::noise::noise_fbm
#endif
#endif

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
    /// sqrt(q), computed on the CPU.
    sqrt_q: f32,
}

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
    /// Size of the half-resolution march (ceil(size / 2); Half only).
    half_size: vec2<u32>,
    /// Relative segment-length tolerance of the upsample (UPSAMPLE_DEPTH_TOLERANCE).
    depth_tolerance: f32,
    /// FLAG_* bits.
    flags: u32,
    /// The camera-relative world_from_clip with the pixel-to-NDC map folded in (computed in f64
    /// on the CPU): the homogeneous point of target position pos (pixels) at depth-buffer value
    /// d is ray_x pos.x + ray_y pos.y + ray_mid + ray_depth (d - 0.5).
    ray_x: vec4<f32>,
    ray_y: vec4<f32>,
    ray_mid: vec4<f32>,
    ray_depth: vec4<f32>,
    /// The first min(light_count, 8) lights (the LIGHT_SLOTS variants read them from here:
    /// with a constant loop bound they become uniform operands, no per-pixel loads).
    slots: array<FogLight, 8>,
}

/// Depth-buffer values grow with distance (standard depth; reverse-Z: clear).
const FLAG_DEPTH_GROWS: u32 = 1u;
/// Noise coordinates may exceed the range the sampler's repeat addressing keeps exact: wrap them
/// to [0, 1) every step.
const FLAG_WRAP_NOISE: u32 = 2u;

@group(0) @binding(1) var<uniform> fog: FogParams;
#ifndef PASS_COMPOSITE
@group(0) @binding(2) var<storage, read> lights: array<FogLight>;
#endif
#ifdef DEPTH_MS
// multisampled depth (a host rendering with MSAA): sample 0 of each pixel is read
@group(0) @binding(4) var scene_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(4) var scene_depth: texture_depth_2d;
#endif
#ifndef PASS_MARCH_HALF
#ifdef COLOR_RW
#ifdef OUT_RGBA32F
@group(0) @binding(5) var out_color: texture_storage_2d<rgba32float, read_write>;
#else
@group(0) @binding(5) var out_color: texture_storage_2d<rgba16float, read_write>;
#endif
#else
@group(0) @binding(3) var scene_color: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(5) var out_color: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(5) var out_color: texture_storage_2d<rgba16float, write>;
#endif
#endif
#endif
#ifdef NOISE_VOLUME
@group(0) @binding(6) var noise_volume: texture_3d<f32>;
@group(0) @binding(7) var noise_sampler: sampler;
#endif
#ifdef PASS_MARCH_HALF
@group(0) @binding(8) var half_out: texture_storage_2d<rgba16float, write>;
@group(0) @binding(9) var half_len_out: texture_storage_2d<r32float, write>;
#endif
#ifdef PASS_COMPOSITE
@group(0) @binding(8) var half_in: texture_2d<f32>;
@group(0) @binding(9) var half_len_in: texture_2d<f32>;
#endif

#ifndef PASS_COMPOSITE
/// Number of lights the loops run over: the constant LIGHT_SLOTS, else fog.light_count.
fn light_count() -> u32 {
#ifdef LIGHT_SLOTS
    return #{LIGHT_SLOTS}u;
#else
    return fog.light_count;
#endif
}

/// Light i (i < light_count()): from the uniform's slots with LIGHT_SLOTS, else the buffer.
fn light(i: u32) -> FogLight {
#ifdef LIGHT_SLOTS
    return fog.slots[i];
#else
    return lights[i];
#endif
}
#endif

const HALF_PI: f32 = 1.5707963267948966;
const PI: f32 = 3.141592653589793;
const LOG2E: f32 = 1.4426950408889634;
const LN2: f32 = 0.6931471805599453;
/// ln(2)^2 / 2, ln(2)^3 / 6, ln(2)^4 / 24.
const LN2_2: f32 = 0.2402265069591007;
const LN2_3: f32 = 0.05550410866482158;
const LN2_4: f32 = 0.009618129107628477;

/// NaN -> 0, then clamp to [0, F16_MAX] (+Inf -> F16_MAX, -Inf -> 0).
fn sanitize(x: f32) -> f32 {
    return clamp(select(x, 0.0, is_nan_f32(x)), 0.0, F16_MAX);
}

fn sanitize4(v: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(sanitize(v.x), sanitize(v.y), sanitize(v.z), sanitize(v.w));
}

/// 1 - 2^-t2 given e = 2^-t2, t2 >= 0 (t2 = t log2(e): 1 - e^-t): the 4-term series of
/// 1 - e^-t (coefficients scaled by powers of ln 2) below t = 0.05, where 1 - e would cancel
/// (relative error < 1e-7 there), 1 - e above.
fn one_minus_exp2(t2: f32, e: f32) -> f32 {
    let series = t2 * (LN2 - t2 * (LN2_2 - t2 * (LN2_3 - t2 * LN2_4)));
    return select(1.0 - e, series, t2 < 0.05 * LOG2E);
}

#ifndef PASS_MARCH_HALF
/// The host color at `id`, sanitized.
fn load_color(id: vec2<u32>) -> vec4<f32> {
#ifdef COLOR_RW
    return sanitize4(textureLoad(out_color, vec2<i32>(id)));
#else
    return sanitize4(textureLoad(scene_color, vec2<i32>(id), 0));
#endif
}
#endif

fn load_depth(id: vec2<u32>) -> f32 {
    return textureLoad(scene_depth, vec2<i32>(id), 0);
}

/// A segment camera -> end (camera-relative): its end, length and unit direction.
struct Segment {
    end: vec3<f32>,
    len: f32,
    dir: vec3<f32>,
}

/// The segment through the target point `pos` (pixel units: a pixel's centre is id + 0.5) with
/// depth-buffer value `depth`. Every point of a pixel's ray lies on one line through the
/// camera, so the direction comes from the point at depth 0.5 (finite for every projection,
/// reverse-Z infinite far included; sign(w) orients it forward) and the length is the
/// reconstruction's distance along it, p . dir. Non-finite reconstructions (the reverse-Z
/// infinite sky), points behind the camera and points beyond max_distance become the point at
/// max_distance along the ray.
fn segment_at(pos: vec2<f32>, depth: f32) -> Segment {
    let hd = fog.ray_x * pos.x + fog.ray_y * pos.y + fog.ray_mid;
    let h = hd + fog.ray_depth * (depth - 0.5);
    let p = h.xyz / h.w;
    let dir = hd.xyz * (inverseSqrt(dot(hd.xyz, hd.xyz)) * sign(hd.w));
    let d = dot(p, dir);
    // NaN and +-Inf fail the test
    let len = select(fog.max_distance, d, d >= 0.0 && d <= fog.max_distance);
    return Segment(dir * len, len, dir);
}

/// The segment of pixel `id`.
fn segment(id: vec2<u32>, depth: f32) -> Segment {
    return segment_at(vec2<f32>(id) + vec2<f32>(0.5), depth);
}

#ifdef TIER_CLASSIC
/// The seed: a_i = 1 / (c + q d^2), d from the light to the closest point of the segment
/// (t clamped to [0, 1]); out = f max(0, 1 - sum a) + m sum l a.
fn fog_color(f: vec3<f32>, seg: Segment, id: vec2<u32>) -> vec3<f32> {
    let end = seg.end;
    let len2 = seg.len * seg.len;
    let inv_len2 = select(0.0, 1.0 / len2, len2 > 0.0);
    let acc = sum_lights(vec4<f32>(end, inv_len2));
    return f * max(1.0 - acc.w, 0.0) + fog.mist_color * acc.xyz;
}

/// One light's (l a, a) for the segment to ray.xyz = end (ray.w = 1 / |end|^2, 0 at the
/// camera).
fn tier_light(l: FogLight, ray: vec4<f32>) -> vec4<f32> {
    let end = ray.xyz;
    let inv_len2 = ray.w;
    let t = clamp(dot(l.position, end) * inv_len2, 0.0, 1.0);
    let r = l.position - end * t;
    let a = 1.0 / (l.c + l.q * dot(r, r));
    return vec4<f32>(l.color * a, a);
}
#endif

#ifdef TIER_INTEGRATED
/// atan(r) / r on [0, 1] as a polynomial of degree 5 in r^2 (relative-error least squares,
/// max relative error 5.0e-6; the degree-7 fit, 1.2e-7, cost 0.7 us more at 4 lights and
/// 1920x1080 on an H100, invisible at f16 output whose step is 4.9e-4).
fn atanc_poly(r2: f32) -> f32 {
    var q = -0.013187235221266747;
    q = q * r2 + 0.05673525109887123;
    q = q * r2 - 0.12057935446500778;
    q = q * r2 + 0.19539514183998108;
    q = q * r2 - 0.3329635262489319;
    return q * r2 + 0.9999949932098389;
}

/// atan2(y, x) / y for y >= 0 and (x, y) != (0, 0); 1/x as y -> 0 with x > 0. One reciprocal;
/// a second one only where x < 0 and y <= |x| (there y >= 2, see fog_color).
fn atan2_over_y(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let big = max(ax, y);
    let inv = 1.0 / big;
    let r = min(ax, y) * inv;
    let p = atanc_poly(r * r);
    if (y <= ax) {
        if (x > 0.0) {
            // atan(y/x) / y = p / x
            return p * inv;
        }
        return (PI - r * p) / y;
    }
    // y > |x|: atan2 = pi/2 -+ atan(|x|/y)
    return (HALF_PI + select(-r * p, r * p, (x < 0.0))) * inv;
}

/// tau_i = sigma * W_i / A_i, tau = sum tau_i, E = sum l_i tau_i;
/// out = f exp(-tau) + m E (1 - exp(-tau)) / tau. W = A * integral_0^L dx / (A + q (x - x0)^2)
/// = (atan(k(L - x0)) - atan(-k x0)) / k with k = sqrt(q / A). The atan difference of a >= b is
/// atan2(a - b, 1 + ab) = atan2(kL, 1 + ab) exactly (one atan, a - b = kL without
/// cancellation, whatever the signs of a and b), so
/// W = L atan2(y, x) / y with y = kL, x = 1 - (k x0)(k (L - x0)); never divides by k. (x <= 0
/// needs ab <= -1 with a >= 0 >= b, hence y = a - b >= 2.)
fn fog_color(f: vec3<f32>, seg: Segment, id: vec2<u32>) -> vec3<f32> {
    let len = seg.len;
    var acc = vec4<f32>(0.0);
    // sigma L multiplies every light's term: once, after the sum
    let sl = fog.density * len;
    if (len > 0.0) {
        acc = sum_lights(vec4<f32>(seg.dir, len));
    }
    let tau = acc.w * sl;
    let e = acc.xyz * sl;
    let ex = exp2(-LOG2E * tau);
    // (1 - e^-tau) / tau, 1 at tau = 0 (the series below 0.05)
    let phi_series = 1.0 - tau * (0.5 - tau * (1.0 / 6.0 - tau * (1.0 / 24.0)));
    let phi = select((1.0 - ex) / tau, phi_series, tau < 0.05);
    return f * ex + fog.mist_color * e * phi;
}

/// One light's (l u_i, u_i), u_i = tau_i / (sigma len), along the unit direction ray.xyz over
/// length ray.w.
fn tier_light(l: FogLight, ray: vec4<f32>) -> vec4<f32> {
    let dir = ray.xyz;
    let len = ray.w;
    let x0 = dot(l.position, dir);
    let r = l.position - dir * x0;
    let area = l.c + l.q * dot(r, r);
    let ra = inverseSqrt(area);
    let k = l.sqrt_q * ra;
    let kx = k * x0;
    let y = k * len;
    let x = 1.0 - kx * (y - kx);
    let u = (ra * ra) * atan2_over_y(y, x);
    return vec4<f32>(l.color * u, u);
}
#endif

#ifndef TIER_MARCHED
#ifndef PASS_COMPOSITE
/// Classic and Integrated: the sum of the tier's tier_light(l, ray) over the lights. With 1..8
/// lights (LIGHT_SLOTS) the loop is written out: constant slot indices make the lights uniform
/// operands (as a loop with a constant bound, Classic 4 lights took 0.0250 against 0.0215 ms
/// and Integrated 0.0348 against 0.0293 ms at 1920x1080 on an H100).
fn sum_lights(ray: vec4<f32>) -> vec4<f32> {
    var acc = vec4<f32>(0.0);
#ifdef LIGHT_SLOTS
    let n = light_count();
    acc += tier_light(light(0u), ray);
    if (n > 1u) { acc += tier_light(light(1u), ray); }
    if (n > 2u) { acc += tier_light(light(2u), ray); }
    if (n > 3u) { acc += tier_light(light(3u), ray); }
    if (n > 4u) { acc += tier_light(light(4u), ray); }
    if (n > 5u) { acc += tier_light(light(5u), ray); }
    if (n > 6u) { acc += tier_light(light(6u), ray); }
    if (n > 7u) { acc += tier_light(light(7u), ray); }
#else
    for (var i = 0u; i < light_count(); i++) {
        acc += tier_light(light(i), ray);
    }
#endif
    return acc;
}
#endif
#endif

#ifdef TIER_MARCHED
/// In-scattering (mist color included) and transmittance of one ray.
struct March {
    s: vec3<f32>,
    tr: f32,
}

/// Noise value n in [0, 1] at tile coordinates u (channel r).
fn noise_at(u: vec3<f32>) -> f32 {
#ifdef NOISE_VOLUME
    var v = u;
    if ((fog.flags & FLAG_WRAP_NOISE) != 0u) {
        v = v - floor(v);
    }
    return textureSampleLevel(noise_volume, noise_sampler, v, 0.0).r;
#else
    return clamp(0.5 + 0.5 * noise_fbm(u, 0u), 0.0, 1.0);
#endif
}

#ifdef LIGHT_SLOTS
/// Per-ray terms of light slot `i` (a constant after inlining): (A_i, t_i(0), sqrt(q_i) delta,
/// mask) with mask 1 for i < LIGHT_SLOTS; slots beyond the lights give (1, 0, 0, 0), w = 0.
fn light_terms(i: u32, dir: vec3<f32>, s0: f32, delta: f32) -> vec4<f32> {
    if (i >= #{LIGHT_SLOTS}u) {
        return vec4<f32>(1.0, 0.0, 0.0, 0.0);
    }
    let l = fog.slots[i];
    let x0 = dot(l.position, dir);
    let r = l.position - dir * x0;
    return vec4<f32>(l.c + l.q * dot(r, r), l.sqrt_q * (s0 - x0), l.sqrt_q * delta, 1.0);
}
#endif

/// The march of the segment camera -> `end` with the jitter of pixel `id`. Sample j sits at
/// s_j = (j + xi) delta along the ray; per step with D = 2 saturate(0.5 + contrast (n - 0.5))
/// = clamp(2 contrast n + 1 - contrast, 0, 2), rho = sum rho_i, rho_i = 1 / (c_i + q_i r_i^2),
/// optical depth o = sigma D delta rho: in-scattering += T (1 - e^-o) / rho * m sum l_i rho_i
/// (= T sigma D delta phi(o) m sum l_i rho_i), T *= e^-o, with e^-o = exp2(-o log2 e) and
/// sigma delta log2(e) folded into the density constants (one exp2 per step, no division
/// by o). With LIGHT_SLOTS the per-light terms
/// are precomputed per ray: r_i^2 = (s - x0_i)^2 + h_i^2, so c + q r^2 = A_i + t_i(j)^2 with
/// A_i = c + q h_i^2 and t_i(j) = sqrt(q) (s_j - x0_i) linear in j (one FMA), and each light
/// accumulates its own scalar sum of T (1 - e^-o) rho_i / rho (colors applied once per ray).
fn march(seg: Segment, id: vec2<u32>) -> March {
    let end = seg.end;
    var out = March(vec3<f32>(0.0), 1.0);
    let n = max(fog.steps, 1u);
    let nf = f32(n);
    let inv_n = 1.0 / nf;
    let len = seg.len;
    let delta = len * inv_n;
    if (!(delta > 0.0) || fog.light_count == 0u) {
        return out;
    }
    var xi = 0.5;
    if (fog.jitter != 0u) {
        let h = pcg_hash(id.x + pcg_hash(id.y + pcg_hash(fog.frame)));
        xi = f32(h >> 8u) * (1.0 / 16777216.0);
    }
    // noise tile coordinates of sample j: u0 + j du
    let du = end * (fog.noise_scale * inv_n);
    let u0 = fog.noise_origin + du * xi;
    // optical depth of a step in log2 units, o2 = o log2(e) = D2 rho, with
    // D2 = clamp(n (2 contrast k) + (1 - contrast) k, 0, 2k), k = sigma delta log2(e)
    let k2 = fog.density * delta * LOG2E;
    let da = 2.0 * fog.contrast * k2;
    let db = (1.0 - fog.contrast) * k2;
    let dmax = 2.0 * k2;
    var tr = 1.0;
#ifdef LIGHT_SLOTS
    let dir = seg.dir;
    let s0 = xi * delta;
#ifdef SINGLE_LIGHT
    let t0 = light_terms(0u, dir, s0, delta);
    let la = t0.x;
    let lt = t0.y;
    let lk = t0.z;
    var acc = 0.0;
#else
    // lights 0..3 in the lanes of the *_a vectors, 4..7 in *_b (LIGHT_LANES_8); lanes without
    // a light have mask 0 (w = 0). Plain vectors with constant lanes stay in registers.
    let t0 = light_terms(0u, dir, s0, delta);
    let t1 = light_terms(1u, dir, s0, delta);
    let t2 = light_terms(2u, dir, s0, delta);
    let t3 = light_terms(3u, dir, s0, delta);
    let la_a = vec4<f32>(t0.x, t1.x, t2.x, t3.x);
    let lt_a = vec4<f32>(t0.y, t1.y, t2.y, t3.y);
    let lk_a = vec4<f32>(t0.z, t1.z, t2.z, t3.z);
    let m_a = vec4<f32>(t0.w, t1.w, t2.w, t3.w);
    var acc_a = vec4<f32>(0.0);
#ifdef LIGHT_LANES_8
    let t4 = light_terms(4u, dir, s0, delta);
    let t5 = light_terms(5u, dir, s0, delta);
    let t6 = light_terms(6u, dir, s0, delta);
    let t7 = light_terms(7u, dir, s0, delta);
    let la_b = vec4<f32>(t4.x, t5.x, t6.x, t7.x);
    let lt_b = vec4<f32>(t4.y, t5.y, t6.y, t7.y);
    let lk_b = vec4<f32>(t4.z, t5.z, t6.z, t7.z);
    let m_b = vec4<f32>(t4.w, t5.w, t6.w, t7.w);
    var acc_b = vec4<f32>(0.0);
#endif
#endif
#else
    var s = vec3<f32>(0.0);
#endif
    var jf = 0.0;
    var nz = noise_at(u0);
    for (var j = 0u; j < n; j++) {
        // the next step's noise is fetched before this step's arithmetic (latency hiding)
        var nz_next = 0.0;
        if (j + 1u < n) {
            nz_next = noise_at(u0 + du * (jf + 1.0));
        }
        let d2 = clamp(nz * da + db, 0.0, dmax);
#ifdef LIGHT_SLOTS
#ifdef SINGLE_LIGHT
        let t = lt + lk * jf;
        let o2 = d2 / (t * t + la);
        let e = exp2(-o2);
        acc += tr * one_minus_exp2(o2, e);
#else
        let ta = lt_a + lk_a * jf;
        let wa = m_a / (ta * ta + la_a);
        var rho = dot(wa, vec4<f32>(1.0));
#ifdef LIGHT_LANES_8
        let tb = lt_b + lk_b * jf;
        let wb = m_b / (tb * tb + la_b);
        rho += dot(wb, vec4<f32>(1.0));
#endif
        let o2 = d2 * rho;
        let e = exp2(-o2);
        let g = tr * one_minus_exp2(o2, e) / rho;
        acc_a += g * wa;
#ifdef LIGHT_LANES_8
        acc_b += g * wb;
#endif
#endif
#else
        let p = end * ((jf + xi) * inv_n);
        var rho = 0.0;
        var lrho = vec3<f32>(0.0);
        for (var i = 0u; i < fog.light_count; i++) {
            let l = lights[i];
            let r = l.position - p;
            let w = 1.0 / (l.c + l.q * dot(r, r));
            rho += w;
            lrho += l.color * w;
        }
        let o2 = d2 * rho;
        let e = exp2(-o2);
        s += lrho * (tr * one_minus_exp2(o2, e) / max(rho, 1e-30));
#endif
        tr *= e;
        nz = nz_next;
        jf += 1.0;
    }
#ifdef LIGHT_SLOTS
#ifdef SINGLE_LIGHT
    let s = light(0u).color * acc;
#else
    // slots without a light are zero (and their acc is 0)
    var s = light(0u).color * acc_a.x + light(1u).color * acc_a.y + light(2u).color * acc_a.z
        + light(3u).color * acc_a.w;
#ifdef LIGHT_LANES_8
    s += light(4u).color * acc_b.x + light(5u).color * acc_b.y + light(6u).color * acc_b.z
        + light(7u).color * acc_b.w;
#endif
#endif
#endif
    out.s = fog.mist_color * s;
    out.tr = tr;
    return out;
}

fn fog_color(f: vec3<f32>, seg: Segment, id: vec2<u32>) -> vec3<f32> {
    let m = march(seg, id);
    return f * m.tr + m.s;
}
#endif

#ifdef PASS_MARCH_HALF
/// Pass A: one ray per 2x2 block of the target, through the block's centre (full-resolution
/// coordinates 2b + 1, where the upsample's bilinear weights place it) to the depth of one of
/// its pixels: even blocks ((bx + by) even) take their farthest pixel's depth, odd blocks their
/// nearest (by the depth-buffer value: exact and the same in the f64 reference; ties keep the
/// first in the order (0,0), (1,0), (0,1), (1,1)). The jitter is that pixel's.
@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= fog.half_size.x || gid.y >= fog.half_size.y) {
        return;
    }
    let base = gid.xy * 2u;
    let far = ((gid.x + gid.y) & 1u) == 0u;
    let grows = (fog.flags & FLAG_DEPTH_GROWS) != 0u;
    var best = base;
    var best_depth = load_depth(base);
    for (var k = 1u; k < 4u; k++) {
        let c = base + vec2<u32>(k & 1u, k >> 1u);
        if (c.x < fog.size.x && c.y < fog.size.y) {
            let d = load_depth(c);
            // farther: larger depth with standard depth, smaller with reverse-Z
            let farther = select((d < best_depth), (d > best_depth), grows);
            let nearer = select((d > best_depth), (d < best_depth), grows);
            if (select(nearer, farther, far)) {
                best = c;
                best_depth = d;
            }
        }
    }
    let seg = segment_at(vec2<f32>(base) + vec2<f32>(1.0), best_depth);
    let m = march(seg, best);
    let v = vec4<f32>(sanitize(m.s.x), sanitize(m.s.y), sanitize(m.s.z), clamp(select(m.tr, 0.0, is_nan_f32(m.tr)), 0.0, 1.0));
    textureStore(half_out, vec2<i32>(gid.xy), v);
    textureStore(half_len_out, vec2<i32>(gid.xy), vec4<f32>(seg.len, 0.0, 0.0, 0.0));
}
#else
#ifdef PASS_COMPOSITE
/// Pass B: the 4 half-resolution samples nearest to the pixel (block centres at full-resolution
/// coordinates 2b + 1), each weighted bilinearly times max(0, 1 - |L_i - L| / (tol L)); the
/// nearest-length sample when every weight vanishes. out = f T + S.
fn shade(id: vec2<u32>, f: vec4<f32>, depth: f32) -> vec4<f32> {
    let lp = segment(id, depth).len;
    // half-resolution coordinates of the pixel centre: (x + 0.5) / 2 - 0.5
    let hc = vec2<f32>(id) * 0.5 - vec2<f32>(0.25);
    let fl = floor(hc);
    let fr = hc - fl;
    let i0 = vec2<i32>(fl);
    let hmax = vec2<i32>(fog.half_size) - vec2<i32>(1);
    let x0 = clamp(i0.x, 0, hmax.x);
    let x1 = clamp(i0.x + 1, 0, hmax.x);
    let y0 = clamp(i0.y, 0, hmax.y);
    let y1 = clamp(i0.y + 1, 0, hmax.y);
    var coords = array<vec2<i32>, 4>(vec2<i32>(x0, y0), vec2<i32>(x1, y0), vec2<i32>(x0, y1), vec2<i32>(x1, y1));
    var bil = array<f32, 4>((1.0 - fr.x) * (1.0 - fr.y), fr.x * (1.0 - fr.y), (1.0 - fr.x) * fr.y, fr.x * fr.y);
    let inv_tol = 1.0 / (fog.depth_tolerance * lp + 1e-30);
    var acc = vec4<f32>(0.0);
    var wsum = 0.0;
    var nearest = vec4<f32>(0.0);
    var nearest_dl = 3.4e38;
    for (var k = 0u; k < 4u; k++) {
        let v = textureLoad(half_in, coords[k], 0);
        let dl = abs(textureLoad(half_len_in, coords[k], 0).r - lp);
        let w = bil[k] * max(1.0 - dl * inv_tol, 0.0);
        acc += v * w;
        wsum += w;
        if (dl < nearest_dl) {
            nearest = v;
            nearest_dl = dl;
        }
    }
    let st = select(nearest, acc / wsum, wsum > 0.0);
    let c = f.xyz * st.w + st.xyz;
    return vec4<f32>(sanitize(c.x), sanitize(c.y), sanitize(c.z), f.w);
}
#else
/// The fogged, sanitized color of pixel `id` with color `f` and depth-buffer value `depth`.
fn shade(id: vec2<u32>, f: vec4<f32>, depth: f32) -> vec4<f32> {
    let c = fog_color(f.xyz, segment(id, depth), id);
    return vec4<f32>(sanitize(c.x), sanitize(c.y), sanitize(c.z), f.w);
}
#endif

@compute @workgroup_size(16, 16, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= fog.size.x || gid.y >= fog.size.y) {
        return;
    }
    let id = gid.xy;
    textureStore(out_color, vec2<i32>(id), shade(id, load_color(id), load_depth(id)));
}
#endif
