// The water surfaces, one entry point per tier: `classic` (the seed: a flat plane with noise
// normals) and `ocean` (the FFT height field, intersected per pixel). Both intersect each
// pixel's ray with the water planes (nearest hit), depth-test it against the host depth and
// shade. Formulas: src/effects/water/mod.rs; the f64 reference is lab/src/water/reference.rs.
// Must be kept in sync with src/effects/water/gpu.rs.
// Defs (each emitted by the node from its typed pipeline key, src/effects/water/plan.rs):
//   DEPTH_MS      multisampled depth (sample 0 is read);
//   COLOR_RW      (ocean) the host color is bound read_write, else a node-owned copy is read;
//   OUT_RGBA32F   the color is rgba32float (default rgba16float);
//   NOISE_VOLUME  (classic) the noise comes from the shared volume, else ALU noise.
#import sfumato::math::{is_nan_f32, F16_MAX}
#import sfumato::noise::{noise_alu, sample_noise_volume}

/// Must be kept in sync with `PlaneGpu` in src/effects/water/gpu.rs.
struct Plane {
    /// Centre relative to the camera.
    center: vec3<f32>,
    /// Half extents along x and z.
    half: vec2<f32>,
}

/// Must be kept in sync with `WaterUniform` in src/effects/water/gpu.rs.
struct WaterParams {
    /// The camera-relative world_from_clip with the pixel-to-NDC map folded in (as fog's).
    ray_x: vec4<f32>,
    ray_y: vec4<f32>,
    ray_mid: vec4<f32>,
    ray_depth: vec4<f32>,
    water_color: vec3<f32>,
    b: f32,
    sky_color: vec3<f32>,
    f: f32,
    sun_dir: vec3<f32>,
    normal_scale: f32,
    sun_color: vec3<f32>,
    glint_power: f32,
    shallow_color: vec3<f32>,
    max_distance: f32,
    absorption: vec3<f32>,
    /// Half height of the wave slab around each plane (Ocean; a strict bound on |h|).
    slab: f32,
    sss_color: vec3<f32>,
    /// 1: sample the environment cubemap, 0: the constant sky_color.
    has_env: u32,
    foam_color: vec3<f32>,
    noise_scale: f32,
    /// Noise tile coordinates of the camera with the slide and morph (wrapped in f64).
    noise_origin: vec3<f32>,
    plane_count: u32,
    cam_uv01: vec4<f32>,
    cam_uv2: vec4<f32>,
    inv_patch: vec4<f32>,
    size: vec2<u32>,
    /// Top-left pixel of the dispatched rectangle.
    origin: vec2<u32>,
    cascades: u32,
    steps: u32,
    flags: u32,
    planes: array<Plane, 16>,
}

const FLAG_DEPTH_GROWS: u32 = 1u;

@group(0) @binding(0) var<uniform> water: WaterParams;
#ifdef DEPTH_MS
@group(0) @binding(1) var scene_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(1) var scene_depth: texture_depth_2d;
#endif
#ifdef COLOR_RW
#ifdef OUT_RGBA32F
@group(0) @binding(2) var out_color: texture_storage_2d<rgba32float, read_write>;
#else
@group(0) @binding(2) var out_color: texture_storage_2d<rgba16float, read_write>;
#endif
#else
#ifdef OUT_RGBA32F
@group(0) @binding(2) var out_color: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(2) var out_color: texture_storage_2d<rgba16float, write>;
#endif
@group(0) @binding(3) var scene_color: texture_2d<f32>;
#endif
@group(0) @binding(4) var env: texture_cube<f32>;
@group(0) @binding(5) var env_sampler: sampler;
#ifdef NOISE_VOLUME
@group(0) @binding(6) var noise_volume: texture_3d<f32>;
@group(0) @binding(7) var noise_sampler: sampler;
#endif
@group(0) @binding(8) var disp_tex: texture_2d_array<f32>;
@group(0) @binding(9) var deriv_tex: texture_2d_array<f32>;
@group(0) @binding(10) var cascade_sampler: sampler;

/// NaN -> 0, then clamp to [0, F16_MAX].
fn sanitize(x: f32) -> f32 {
    return clamp(select(x, 0.0, is_nan_f32(x)), 0.0, F16_MAX);
}

fn sanitize3(v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(sanitize(v.x), sanitize(v.y), sanitize(v.z));
}

/// The pixel's ray: unit direction and the distance to the host's surface (max_distance for
/// the sky, non-finite reconstructions and points behind the camera).
struct Ray {
    dir: vec3<f32>,
    scene: f32,
}

fn pixel_ray(id: vec2<u32>) -> Ray {
    let pos = vec2<f32>(id) + vec2<f32>(0.5);
    let hd = water.ray_x * pos.x + water.ray_y * pos.y + water.ray_mid;
    let depth = textureLoad(scene_depth, vec2<i32>(id), 0);
    let h = hd + water.ray_depth * (depth - 0.5);
    let p = h.xyz / h.w;
    let dir = hd.xyz * (inverseSqrt(dot(hd.xyz, hd.xyz)) * sign(hd.w));
    let d = dot(p, dir);
    // the far plane of a standard projection is the sky too
    let far = select(depth <= 0.0, depth >= 1.0, (water.flags & FLAG_DEPTH_GROWS) != 0u);
    let ok = d >= 0.0 && d <= water.max_distance && !far;
    return Ray(dir, select(water.max_distance, d, ok));
}

/// Ray (from the camera at the origin) against the box lo..hi: (t_enter, t_exit), empty when
/// t_enter > t_exit. Zero direction components are handled without 0 * inf.
fn ray_box(dir: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> vec2<f32> {
    var t0 = 0.0;
    var t1 = 3.0e38;
    for (var a = 0u; a < 3u; a++) {
        let d = dir[a];
        if (abs(d) < 1e-30) {
            if (lo[a] > 0.0 || hi[a] < 0.0) {
                return vec2<f32>(1.0, 0.0);
            }
            continue;
        }
        let inv = 1.0 / d;
        let n = lo[a] * inv;
        let f = hi[a] * inv;
        t0 = max(t0, min(n, f));
        t1 = min(t1, max(n, f));
    }
    return vec2<f32>(t0, t1);
}

/// The nearest hit of the flat planes along `dir` before `tmax`: (t, plane index), t < 0: none.
fn flat_hit(dir: vec3<f32>, tmax: f32) -> vec2<f32> {
    var best = vec2<f32>(-1.0, 0.0);
    for (var i = 0u; i < water.plane_count; i++) {
        let pl = water.planes[i];
        if (abs(dir.y) < 1e-30) {
            continue;
        }
        let t = pl.center.y / dir.y;
        let p = dir * t;
        let inside = abs(p.x - pl.center.x) <= pl.half.x && abs(p.z - pl.center.z) <= pl.half.y;
        if (t > 0.0 && t < tmax && inside && (best.x < 0.0 || t < best.x)) {
            best = vec2<f32>(t, f32(i));
        }
    }
    return best;
}

/// The environment in direction `r` (the cubemap, or the constant sky colour).
fn environment(r: vec3<f32>) -> vec3<f32> {
    let c = textureSampleLevel(env, env_sampler, r, 0.0).xyz;
    return select(water.sky_color, c, water.has_env != 0u);
}

/// x^f for x >= 0, 1 for f = 0 (0^0 included), 0 for x = 0 < f, never NaN.
fn pow_safe(x: f32, f: f32) -> f32 {
    if (f == 0.0) {
        return 1.0;
    }
    if (x <= 0.0) {
        return 0.0;
    }
    return exp2(f * log2(x));
}

fn store(id: vec2<u32>, c: vec3<f32>, a: f32) {
    textureStore(out_color, vec2<i32>(id), vec4<f32>(sanitize3(c), a));
}

// ---- Classic -------------------------------------------------------------------------------

fn classic_noise(u: vec3<f32>) -> f32 {
#ifdef NOISE_VOLUME
    return sample_noise_volume(noise_volume, noise_sampler, u, 0.0).x;
#else
    return noise_alu(u).x;
#endif
}

/// The seed's normal at camera-relative plane point p: x = s (n(u) - 0.5), z = s (n(u + 0.5)
/// - 0.5), y = sqrt(max(0, 1 - x^2 - z^2)), renormalised.
fn classic_normal(p: vec3<f32>) -> vec3<f32> {
    let u = water.noise_origin + vec3<f32>(p.x, p.z, 0.0) * water.noise_scale;
    let nx = (classic_noise(u) - 0.5) * water.normal_scale;
    let nz = (classic_noise(u + vec3<f32>(0.5)) - 0.5) * water.normal_scale;
    let ny = sqrt(max(0.0, 1.0 - nx * nx - nz * nz));
    let n = vec3<f32>(nx, ny, nz);
    // |n| >= 1/sqrt(2) * ... never 0: x^2 + z^2 > 1 when ny = 0
    return n * inverseSqrt(max(dot(n, n), 1e-30));
}

@compute @workgroup_size(16, 16, 1)
fn classic(@builtin(global_invocation_id) gid: vec3<u32>) {
    let id = gid.xy + water.origin;
    if (id.x >= water.size.x || id.y >= water.size.y) {
        return;
    }
    let ray = pixel_ray(id);
    let hit = flat_hit(ray.dir, ray.scene);
    if (hit.x < 0.0) {
        return;
    }
    let p = ray.dir * hit.x;
    let n = classic_normal(p);
    let v = -ray.dir;
    let r = reflect(ray.dir, n);
    let vn = dot(v, n);
    let s = clamp(water.b + pow_safe(clamp(1.0 - vn, 0.0, 2.0), water.f), 0.0, 1.0);
    let c = mix(water.water_color, environment(r), s);
    store(id, c, 1.0);
}

// ---- Ocean ---------------------------------------------------------------------------------

fn cam_uv(c: u32) -> vec2<f32> {
    switch c {
        case 0u: { return water.cam_uv01.xy; }
        case 1u: { return water.cam_uv01.zw; }
        default: { return water.cam_uv2.xy; }
    }
}

/// Texture coordinates of camera-relative horizontal point xz in cascade c (the camera's
/// wrapped patch position added, and the half-texel offset that puts grid point j at x = jL/n).
fn cascade_uv(xz: vec2<f32>, c: u32) -> vec2<f32> {
    return fract(cam_uv(c) + xz * water.inv_patch[c]) + vec2<f32>(water.cam_uv2.z);
}

fn displacement(xz: vec2<f32>) -> vec4<f32> {
    var d = vec4<f32>(0.0);
    for (var c = 0u; c < water.cascades; c++) {
        d += textureSampleLevel(disp_tex, cascade_sampler, cascade_uv(xz, c), c, 0.0);
    }
    return d;
}

/// Height of the displaced surface above the point xz (one fixed-point step inverts the
/// horizontal displacement: the surface point over xz comes from about xz - D(xz)).
fn surface_height(xz: vec2<f32>) -> f32 {
    let d0 = displacement(xz);
    return displacement(xz - d0.xz).y;
}

/// The ray's height above the surface of plane pl at t.
fn above(dir: vec3<f32>, pl: Plane, t: f32) -> f32 {
    let p = dir * t;
    return p.y - (pl.center.y + surface_height(p.xz));
}

/// The nearest crossing of the displaced surfaces before tmax: (t, plane), t < 0 none. Each
/// plane's slab box (level +- slab over its rectangle) is marched in `steps` uniform steps from
/// where the ray enters it, the first sign change refined by 4 secant steps.
fn ocean_hit(dir: vec3<f32>, tmax: f32) -> vec2<f32> {
    var best = vec2<f32>(-1.0, 0.0);
    let a = max(water.slab, 1e-3);
    for (var i = 0u; i < water.plane_count; i++) {
        let pl = water.planes[i];
        let lo = vec3<f32>(pl.center.x - pl.half.x, pl.center.y - a, pl.center.z - pl.half.y);
        let hi = vec3<f32>(pl.center.x + pl.half.x, pl.center.y + a, pl.center.z + pl.half.y);
        let tb = ray_box(dir, lo, hi);
        let t0 = tb.x;
        let t1 = min(tb.y, tmax);
        if (t0 > t1) {
            continue;
        }
        var ta = t0;
        var ga = above(dir, pl, ta);
        let side = ga >= 0.0;
        let dt = (t1 - t0) / f32(water.steps);
        var found = false;
        var tb2 = t1;
        var gb = 0.0;
        for (var s = 1u; s <= water.steps; s++) {
            let t = t0 + dt * f32(s);
            let g = above(dir, pl, t);
            if ((g >= 0.0) != side) {
                tb2 = t;
                gb = g;
                found = true;
                break;
            }
            ta = t;
            ga = g;
        }
        if (!found) {
            continue;
        }
        var t = tb2;
        for (var k = 0u; k < 4u; k++) {
            let den = ga - gb;
            t = select(0.5 * (ta + tb2), ta + (tb2 - ta) * ga / den, abs(den) > 1e-30);
            t = clamp(t, min(ta, tb2), max(ta, tb2));
            let g = above(dir, pl, t);
            if ((g >= 0.0) == side) {
                ta = t;
                ga = g;
            } else {
                tb2 = t;
                gb = g;
            }
        }
        if (best.x < 0.0 || t < best.x) {
            best = vec2<f32>(t, f32(i));
        }
    }
    return best;
}

fn load_color(id: vec2<u32>) -> vec4<f32> {
#ifdef COLOR_RW
    let c = textureLoad(out_color, vec2<i32>(id));
#else
    let c = textureLoad(scene_color, vec2<i32>(id), 0);
#endif
    return vec4<f32>(sanitize3(c.xyz), sanitize(c.w));
}

@compute @workgroup_size(16, 16, 1)
fn ocean(@builtin(global_invocation_id) gid: vec3<u32>) {
    let id = gid.xy + water.origin;
    if (id.x >= water.size.x || id.y >= water.size.y) {
        return;
    }
    let ray = pixel_ray(id);
    let host = load_color(id);
    let hit = ocean_hit(ray.dir, ray.scene);
    if (hit.x < 0.0) {
        return;
    }
    let p = ray.dir * hit.x;
    let d0 = displacement(p.xz);
    let x0 = p.xz - d0.xz;
    var slope = vec2<f32>(0.0);
    var foam = 0.0;
    var crest = 0.0;
    for (var c = 0u; c < water.cascades; c++) {
        let uv = cascade_uv(x0, c);
        let dv = textureSampleLevel(disp_tex, cascade_sampler, uv, c, 0.0);
        let dr = textureSampleLevel(deriv_tex, cascade_sampler, uv, c, 0.0);
        // slope w.r.t. the displaced coordinates
        slope += dr.xy / max(vec2<f32>(1.0) + dr.zw, vec2<f32>(0.05));
        foam += dv.w;
        crest += dv.y;
    }
    let s = slope * water.normal_scale;
    let n = normalize(vec3<f32>(-s.x, 1.0, -s.y));
    let v = -ray.dir;
    let vn = dot(v, n);
    let fresnel = 0.02 + 0.98 * pow_safe(1.0 - clamp(vn, 0.0, 1.0), 5.0);
    var r = reflect(ray.dir, n);
    // reflections below the horizon are mirrored up (the sea does not reflect itself)
    r.y = abs(r.y);
    let refl = environment(r);
    let l = normalize(water.sun_dir);
    let hv = normalize(v + l);
    let glint = water.sun_color * pow_safe(clamp(dot(n, hv), 0.0, 1.0), water.glint_power)
        * fresnel;
    // shallow water: the host colour behind the surface through e^{-absorption d}
    let behind = max(ray.scene - hit.x, 0.0);
    let tr = exp(-water.absorption * behind);
    let sky_behind = ray.scene >= water.max_distance;
    let t = select(tr, vec3<f32>(0.0), sky_behind);
    let body = mix(water.water_color, water.shallow_color, t);
    let sss = water.sss_color * clamp(crest / max(0.5 * water.slab, 1e-3), 0.0, 1.0);
    let refr = host.xyz * t + body * (vec3<f32>(1.0) - t) + sss;
    var col = mix(refr, refl, fresnel) + glint;
    col = mix(col, water.foam_color, clamp(foam, 0.0, 1.0));
    store(id, col, host.w);
}
