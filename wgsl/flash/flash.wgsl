// Electric flash: beams on camera-facing ribbons, shaded over the screen tiles they touch.
// Entry points (one workgroup of 16x16 invocations per touched tile, each looping over its
// tile's beams and adding their light to its pixel once):
//   classic  the seed: one noise beam, glow (1 - |y - b|^g)^2 and the ambient bow;
//   bolt     several jagged bolts regenerated per strike, side branches, flicker, HDR core.
// Defs:
//   DEPTH_MS      multisampled host depth (sample 0 is read);
//   COLOR_RW      the host color is bound read_write (else a node-owned copy is read);
//   OUT_RGBA32F   the color is rgba32float (default rgba16float);
//   NOISE_VOLUME  the shared noise volume (channel r), else ALU noise.
// Formulas: src/effects/flash/mod.rs; the f64 reference is lab/src/flash/reference.rs.
#import sfumato::math::{finite_or, finite_or4}
#import sfumato::noise::{pcg_hash, wrap_unit}
#ifndef NOISE_VOLUME
#import sfumato::noise::noise_fbm
#endif

/// Must be kept in sync with `FlashUniform` in src/effects/flash/gpu.rs.
struct FlashParams {
    /// Clip from camera-relative world space.
    clip_from_rel: mat4x4<f32>,
    /// Its inverse.
    rel_from_clip: mat4x4<f32>,
    size: vec2<u32>,
    tile_count: u32,
    /// bit 0: depth grows with distance.
    flags: u32,
    falloff: f32,
    ambient: f32,
    noise_scale: f32,
    flow: f32,
    flow_phase: f32,
    morph_phase: f32,
    core_width: f32,
    flicker: f32,
    bolts: u32,
    branches: u32,
    strike: u32,
    /// World size of one pixel per unit of clip w: 2 / (P11 * height).
    pix_scale: f32,
    /// NDC depth of the near plane (0 standard, 1 reverse-Z).
    near_ndc: f32,
    pad0: f32,
    pad1: f32,
    pad2: f32,
}

/// Must be kept in sync with `BeamGpu` in src/effects/flash/gpu.rs.
struct Beam {
    /// First node relative to the camera.
    a: vec3<f32>,
    inv_width: f32,
    /// Unit direction from a to b.
    dir: vec3<f32>,
    /// 1 / |b - a|.
    inv_length: f32,
    /// tint * color * intensity.
    rgb: vec3<f32>,
    seed: u32,
}

const TILE: u32 = 16u;
const DISPATCH_ROW: u32 = 65535u;
const FLAG_DEPTH_GROWS: u32 = 1u;
/// Bolt core gain (HDR) and branch core gain, in units of the bolt's intensity.
const CORE_GAIN: f32 = 4.0;
const BRANCH_GAIN: f32 = 2.0;
/// A bolt core is never thinner than this many pixels (half-width).
const CORE_MIN_PIXELS: f32 = 0.75;
const COLOR_MAX: f32 = 65504.0;

@group(0) @binding(0) var<uniform> params: FlashParams;
@group(0) @binding(1) var<storage, read> beams: array<Beam>;
// per touched tile: (x | y << 16, first index, count, 0)
@group(0) @binding(2) var<storage, read> tiles: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> indices: array<u32>;
#ifdef DEPTH_MS
@group(0) @binding(4) var scene_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(4) var scene_depth: texture_depth_2d;
#endif
#ifdef COLOR_RW
#ifdef OUT_RGBA32F
@group(0) @binding(5) var out_color: texture_storage_2d<rgba32float, read_write>;
#else
@group(0) @binding(5) var out_color: texture_storage_2d<rgba16float, read_write>;
#endif
#else
@group(0) @binding(6) var scene_color: texture_2d<f32>;
#ifdef OUT_RGBA32F
@group(0) @binding(5) var out_color: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(5) var out_color: texture_storage_2d<rgba16float, write>;
#endif
#endif
#ifdef NOISE_VOLUME
@group(0) @binding(7) var noise_volume: texture_3d<f32>;
@group(0) @binding(8) var noise_sampler: sampler;
#endif

/// Noise channel r in [0, 1] at tile coordinates u.
fn noise_r(u: vec3<f32>) -> f32 {
#ifdef NOISE_VOLUME
    return textureSampleLevel(noise_volume, noise_sampler, wrap_unit(u), 0.0).r;
#else
    return clamp(0.5 + 0.5 * noise_fbm(u, 0u), 0.0, 1.0);
#endif
}

/// Uniform in [0, 1) from a hash (its top 24 bits).
fn unit(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

/// d^g for d >= 0 without NaN: 1 for g = 0 (0^0 included), 0 for d = 0 < g.
fn safe_pow(d: f32, g: f32) -> f32 {
    if (g == 0.0) {
        return 1.0;
    }
    if (d <= 0.0) {
        return 0.0;
    }
    return exp2(g * log2(d));
}

/// The seed's glow (1 - d^g)^2, with the negative base of d > 1 clamped to 0.
fn glow(d: f32) -> f32 {
    let s = max(1.0 - safe_pow(d, params.falloff), 0.0);
    return s * s;
}

/// A pixel's view of one beam.
struct Hit {
    /// x along the beam (-1..1), y across it (-1..1 on the ribbon), pixel size in y units.
    x: f32,
    y: f32,
    pix: f32,
    visible: bool,
}

/// The closest approach of the pixel's ray (origin `o`, unit direction `r`) to the beam's
/// line: x from the beam parameter, y the signed distance along normalize(dir x r) over the
/// half-width, depth-tested at the ray's point of closest approach.
fn hit(beam: Beam, o: vec3<f32>, r: vec3<f32>, host_depth: f32) -> Hit {
    var h = Hit(0.0, 0.0, 0.0, false);
    let w = beam.a - o;
    let b = dot(beam.dir, r);
    let m = cross(beam.dir, r);
    let den = dot(m, m);
    if (!(den > 1e-12)) {
        return h; // ray parallel to the beam: it is seen end-on
    }
    let dd = dot(w, beam.dir);
    let e = dot(w, r);
    let s = (b * e - dd) / den;
    let t = e + s * b;
    h.x = 2.0 * s * beam.inv_length - 1.0;
    h.y = -dot(w, m) * inverseSqrt(den) * beam.inv_width;
    if (t < 0.0 || abs(h.x) > 1.0 || abs(h.y) > 1.0) {
        return h;
    }
    let clip = params.clip_from_rel * vec4<f32>(o + t * r, 1.0);
    if (!(clip.w > 0.0)) {
        return h;
    }
    let depth = clip.z / clip.w;
    let grows = (params.flags & FLAG_DEPTH_GROWS) != 0u;
    h.visible = select(depth >= host_depth, depth <= host_depth, grows);
    h.pix = clip.w * params.pix_scale * beam.inv_width;
    return h;
}

/// The seed's beam in the beam space of one pixel.
fn shade_classic(beam: Beam, x: f32, y: f32) -> f32 {
    let hs = pcg_hash(beam.seed);
    let o = vec3<f32>(unit(hs), unit(pcg_hash(hs + 1u)), unit(pcg_hash(hs + 2u)));
    let bow = 1.0 - x * x;
    let u = vec3<f32>(
        o.x + 0.5 * params.noise_scale * (x + 1.0),
        o.y + params.flow * abs(y) - params.flow_phase,
        o.z + params.morph_phase,
    );
    let b = (2.0 * noise_r(u) - 1.0) * bow;
    return glow(abs(y - b)) + params.ambient * bow * (1.0 - abs(y));
}

/// Bolts, branches and the ambient bow in the beam space of one pixel.
fn shade_bolt(beam: Beam, x: f32, y: f32, pix: f32) -> f32 {
    let r = max(params.core_width, CORE_MIN_PIXELS * pix);
    let bow = 1.0 - x * x;
    // a softer bow than the seed's: (1 - |y|)^2, so the haze fades into the ribbon's edge
    let edge = 1.0 - abs(y);
    var acc = params.ambient * bow * edge * edge;
    let hs = pcg_hash(params.strike + pcg_hash(beam.seed));
    for (var j = 0u; j < params.bolts; j++) {
        let hj = pcg_hash(j + hs);
        let o = vec3<f32>(unit(hj), unit(pcg_hash(hj + 1u)), unit(pcg_hash(hj + 2u)) + params.morph_phase);
        let f = 1.0 - params.flicker * unit(pcg_hash(hj + 3u));
        let bj = (2.0 * noise_r(vec3<f32>(o.x + params.noise_scale * (x + 1.0), o.y, o.z)) - 1.0) * bow;
        let d = abs(y - bj);
        let c = max(1.0 - d / r, 0.0);
        var v = CORE_GAIN * c * c + glow(d);
        for (var m = 0u; m < params.branches; m++) {
            let hm = pcg_hash(hj + 16u + m);
            let x0 = -0.7 + 1.4 * unit(hm);
            let dir = select(1.0, -1.0, unit(pcg_hash(hm + 1u)) < 0.5);
            let len = 0.15 + 0.35 * unit(pcg_hash(hm + 2u));
            let slope = 1.5 * (2.0 * unit(pcg_hash(hm + 3u)) - 1.0);
            let t = (x - x0) * dir;
            if (t >= 0.0 && t <= len) {
                let y0 = (2.0 * noise_r(vec3<f32>(o.x + params.noise_scale * (x0 + 1.0), o.y, o.z)) - 1.0) * (1.0 - x0 * x0);
                let uj = vec3<f32>(o.x + 0.5 + 2.0 * params.noise_scale * t, o.y + unit(pcg_hash(hm + 4u)), o.z);
                let yb = y0 + slope * t + 0.5 * t * (2.0 * noise_r(uj) - 1.0);
                let cb = max(1.0 - abs(y - yb) / r, 0.0);
                v += BRANCH_GAIN * (1.0 - t / len) * cb * cb;
            }
        }
        acc += f * v;
    }
    return acc;
}

/// The pixel and its ray (camera-relative origin on the near plane, unit direction), or
/// `ok = false` for an invocation outside the target or past the tile list.
struct Pixel {
    id: vec2<u32>,
    tile: u32,
    ok: bool,
}

fn pixel_of(wg: vec3<u32>, lid: vec3<u32>) -> Pixel {
    let tile = wg.x + wg.y * DISPATCH_ROW;
    if (tile >= params.tile_count) {
        return Pixel(vec2<u32>(0u), 0u, false);
    }
    let t = tiles[tile];
    let id = vec2<u32>(t.x & 0xffffu, t.x >> 16u) * TILE + lid.xy;
    return Pixel(id, tile, all(id < params.size));
}

fn unproject(ndc: vec2<f32>, z: f32) -> vec3<f32> {
    let p = params.rel_from_clip * vec4<f32>(ndc, z, 1.0);
    return p.xyz / p.w;
}

fn load_color(id: vec2<u32>) -> vec4<f32> {
#ifdef COLOR_RW
    let c = textureLoad(out_color, vec2<i32>(id));
#else
    let c = textureLoad(scene_color, vec2<i32>(id), 0);
#endif
    return clamp(finite_or4(c, vec4<f32>(0.0)), vec4<f32>(0.0), vec4<f32>(COLOR_MAX));
}

/// Shades one pixel with every beam of its tile (`bolt` selects the tier) and adds the light.
fn run(wg: vec3<u32>, lid: vec3<u32>, bolt: bool) {
    let px = pixel_of(wg, lid);
    if (!px.ok) {
        return;
    }
    let size = vec2<f32>(params.size);
    let uv = (vec2<f32>(px.id) + 0.5) / size;
    let ndc = vec2<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0);
    let o = unproject(ndc, params.near_ndc);
    let r = normalize(unproject(ndc, 0.5) - o);
    let host_depth = textureLoad(scene_depth, vec2<i32>(px.id), 0);
    let t = tiles[px.tile];
    var light = vec3<f32>(0.0);
    for (var k = 0u; k < t.z; k++) {
        let beam = beams[indices[t.y + k]];
        let h = hit(beam, o, r, host_depth);
        if (h.visible) {
            var v: f32;
            if (bolt) {
                v = shade_bolt(beam, h.x, h.y, h.pix);
            } else {
                v = shade_classic(beam, h.x, h.y);
            }
            light += beam.rgb * finite_or(v, 0.0);
        }
    }
    let c = load_color(px.id);
    let out = clamp(c.rgb + light, vec3<f32>(0.0), vec3<f32>(COLOR_MAX));
    textureStore(out_color, vec2<i32>(px.id), vec4<f32>(out, c.a));
}

@compute @workgroup_size(16, 16, 1)
fn classic(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    run(wg, lid, false);
}

@compute @workgroup_size(16, 16, 1)
fn bolt(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    run(wg, lid, true);
}
