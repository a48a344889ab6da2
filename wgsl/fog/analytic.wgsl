// The closed-form tiers at full resolution, one entry point each: `classic` (the seed) and
// `integrated` (the exact in-scattering integral). Each reads its pixel's color and depth and
// writes out = fog_color(f, segment). Defs: those of sfumato::fog_common (DEPTH_MS, COLOR_RW,
// OUT_RGBA32F, LIGHT_SLOTS). Formulas: src/effects/fog/mod.rs.
#import sfumato::fog_common::{FogLight, Segment, fog, light, light_count, load_color, load_depth, store_color, finish, segment, outside, HALF_PI, PI, LOG2E}

/// The seed: a_i = 1 / (c + q d^2), d from the light to the closest point of the segment
/// (t clamped to [0, 1]); out = f max(0, 1 - sum a) + m sum l a.
fn classic_color(f: vec3<f32>, seg: Segment) -> vec3<f32> {
    let end = seg.end;
    let len2 = seg.len * seg.len;
    let inv_len2 = select(0.0, 1.0 / len2, len2 > 0.0);
    let acc = sum_classic(vec4<f32>(end, inv_len2));
    return f * max(1.0 - acc.w, 0.0) + fog.mist_color * acc.xyz;
}

/// One light's (l a, a) for the segment to ray.xyz = end (ray.w = 1 / |end|^2, 0 at the
/// camera).
fn classic_light(l: FogLight, ray: vec4<f32>) -> vec4<f32> {
    let end = ray.xyz;
    let inv_len2 = ray.w;
    let t = clamp(dot(l.position, end) * inv_len2, 0.0, 1.0);
    let r = l.position - end * t;
    let a = 1.0 / (l.c + l.q * dot(r, r));
    return vec4<f32>(l.color * a, a);
}

/// atan(r) / r on [0, 1] as a polynomial of degree 5 in r^2 (relative-error least squares,
/// max relative error 5.0e-6; the degree-7 fit has 1.2e-7 for two more multiply-adds per
/// light, invisible at f16 output whose step is 4.9e-4; timings in BENCHMARKS.md).
fn atanc_poly(r2: f32) -> f32 {
    var q = -0.013187235221266747;
    q = q * r2 + 0.05673525109887123;
    q = q * r2 - 0.12057935446500778;
    q = q * r2 + 0.19539514183998108;
    q = q * r2 - 0.3329635262489319;
    return q * r2 + 0.9999949932098389;
}

/// atan2(y, x) / y for y >= 0 and (x, y) != (0, 0); 1/x as y -> 0 with x > 0. One reciprocal;
/// a second one only where x < 0 and y <= |x| (there y >= 2, see integrated_color).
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
fn integrated_color(f: vec3<f32>, seg: Segment) -> vec3<f32> {
    let len = seg.len;
    var acc = vec4<f32>(0.0);
    // sigma L multiplies every light's term: once, after the sum
    let sl = fog.density * len;
    if (len > 0.0) {
        acc = sum_integrated(vec4<f32>(seg.dir, len));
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
fn integrated_light(l: FogLight, ray: vec4<f32>) -> vec4<f32> {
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

// The sums of classic_light / integrated_light over the lights. With 1..8 lights
// (LIGHT_SLOTS) the loop is written out: constant slot indices make the lights uniform
// operands (a loop with a constant bound was slower; BENCHMARKS.md, "Fog probes").

fn sum_classic(ray: vec4<f32>) -> vec4<f32> {
    var acc = vec4<f32>(0.0);
#ifdef LIGHT_SLOTS
    let n = light_count();
    acc += classic_light(light(0u), ray);
    if (n > 1u) { acc += classic_light(light(1u), ray); }
    if (n > 2u) { acc += classic_light(light(2u), ray); }
    if (n > 3u) { acc += classic_light(light(3u), ray); }
    if (n > 4u) { acc += classic_light(light(4u), ray); }
    if (n > 5u) { acc += classic_light(light(5u), ray); }
    if (n > 6u) { acc += classic_light(light(6u), ray); }
    if (n > 7u) { acc += classic_light(light(7u), ray); }
#else
    for (var i = 0u; i < light_count(); i++) {
        acc += classic_light(light(i), ray);
    }
#endif
    return acc;
}

fn sum_integrated(ray: vec4<f32>) -> vec4<f32> {
    var acc = vec4<f32>(0.0);
#ifdef LIGHT_SLOTS
    let n = light_count();
    acc += integrated_light(light(0u), ray);
    if (n > 1u) { acc += integrated_light(light(1u), ray); }
    if (n > 2u) { acc += integrated_light(light(2u), ray); }
    if (n > 3u) { acc += integrated_light(light(3u), ray); }
    if (n > 4u) { acc += integrated_light(light(4u), ray); }
    if (n > 5u) { acc += integrated_light(light(5u), ray); }
    if (n > 6u) { acc += integrated_light(light(6u), ray); }
    if (n > 7u) { acc += integrated_light(light(7u), ray); }
#else
    for (var i = 0u; i < light_count(); i++) {
        acc += integrated_light(light(i), ray);
    }
#endif
    return acc;
}

@compute @workgroup_size(16, 16, 1)
fn classic(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (outside(gid)) {
        return;
    }
    let id = gid.xy;
    let f = load_color(id);
    let c = classic_color(f.xyz, segment(id, load_depth(id)));
    store_color(id, finish(c, f.w));
}

@compute @workgroup_size(16, 16, 1)
fn integrated(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (outside(gid)) {
        return;
    }
    let id = gid.xy;
    let f = load_color(id);
    let c = integrated_color(f.xyz, segment(id, load_depth(id)));
    store_color(id, finish(c, f.w));
}
