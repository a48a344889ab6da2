// Marched: the heterogeneous mist ray-marched through the noise, two entry points:
//   march       one ray per pixel, out = f T + S written to the color;
//   march_half  one ray per 2x2 block (through its centre, to the depth of its farthest /
//               nearest pixel in a checkerboard over the blocks), in-scattering rgb +
//               transmittance to `half_out` (rgba16float) and the ray's segment length to
//               `half_len_out` (r32float), read by upsample.wgsl.
// Defs: those of sfumato::fog_common, and NOISE_VOLUME (the shared volume, else ALU noise),
// SINGLE_LIGHT (with LIGHT_SLOTS = 1), LIGHT_LANES_8 (LIGHT_SLOTS > 4). With LIGHT_SLOTS the
// per-ray terms of the lights sit in the lanes of plain vec4 registers, no arrays.
// Formulas: src/effects/fog/mod.rs; the f64 reference is src/effects/fog/reference.rs.
#import sfumato::math::is_nan_f32
#import sfumato::noise::pcg_hash
#ifndef NOISE_VOLUME
#import sfumato::noise::noise_fbm
#endif
#import sfumato::fog_common::{Segment, fog, lights, light, load_color, load_depth, store_color, finish, sanitize, segment, segment_at, outside, FLAG_DEPTH_GROWS, FLAG_WRAP_NOISE, LOG2E}

#ifdef NOISE_VOLUME
@group(0) @binding(6) var noise_volume: texture_3d<f32>;
@group(0) @binding(7) var noise_sampler: sampler;
#endif
@group(0) @binding(8) var half_out: texture_storage_2d<rgba16float, write>;
@group(0) @binding(9) var half_len_out: texture_storage_2d<r32float, write>;

const LN2: f32 = 0.6931471805599453;
/// ln(2)^2 / 2, ln(2)^3 / 6, ln(2)^4 / 24.
const LN2_2: f32 = 0.2402265069591007;
const LN2_3: f32 = 0.05550410866482158;
const LN2_4: f32 = 0.009618129107628477;

/// 1 - 2^-t2 given e = 2^-t2, t2 >= 0 (t2 = t log2(e): 1 - e^-t): the 4-term series of
/// 1 - e^-t (coefficients scaled by powers of ln 2) below t = 0.05, where 1 - e would cancel
/// (relative error < 1e-7 there), 1 - e above.
fn one_minus_exp2(t2: f32, e: f32) -> f32 {
    let series = t2 * (LN2 - t2 * (LN2_2 - t2 * (LN2_3 - t2 * LN2_4)));
    return select(1.0 - e, series, t2 < 0.05 * LOG2E);
}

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
fn march_ray(seg: Segment, id: vec2<u32>) -> March {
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

/// Marched at full resolution: one ray per pixel, out = f T + S.
@compute @workgroup_size(16, 16, 1)
fn march(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (outside(gid)) {
        return;
    }
    let id = gid.xy;
    let f = load_color(id);
    let m = march_ray(segment(id, load_depth(id)), id);
    store_color(id, finish(f.xyz * m.tr + m.s, f.w));
}

/// Pass A: one ray per 2x2 block of the target, through the block's centre (full-resolution
/// coordinates 2b + 1, where the upsample's bilinear weights place it) to the depth of one of
/// its pixels: even blocks ((bx + by) even) take their farthest pixel's depth, odd blocks their
/// nearest (by the depth-buffer value: exact and the same in the f64 reference; ties keep the
/// first in the order (0,0), (1,0), (0,1), (1,1)). The jitter is that pixel's.
@compute @workgroup_size(16, 16, 1)
fn march_half(@builtin(global_invocation_id) gid: vec3<u32>) {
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
    let m = march_ray(seg, best);
    let v = vec4<f32>(sanitize(m.s.x), sanitize(m.s.y), sanitize(m.s.z), clamp(select(m.tr, 0.0, is_nan_f32(m.tr)), 0.0, 1.0));
    textureStore(half_out, vec2<i32>(gid.xy), v);
    textureStore(half_len_out, vec2<i32>(gid.xy), vec4<f32>(seg.len, 0.0, 0.0, 0.0));
}
