// What every fog kernel shares: the parameter uniform and the lights (must be kept in sync with
// src/effects/fog/gpu.rs), the depth and color bindings, sanitizing, and the per-pixel segment.
// Defs (each emitted by the node from its typed pipeline key, src/effects/fog/plan.rs):
//   DEPTH_MS     multisampled depth (sample 0 is read);
//   COLOR_RW     the host color is bound read_write (load own pixel, store in place), else a
//                node-owned copy is read;
//   OUT_RGBA32F  the color is rgba32float (default rgba16float);
//   LIGHT_SLOTS  = n: 1..8 lights, read from the uniform's slots with a constant loop bound
//                (absent: the lights are read from the storage buffer).
// Formulas: src/effects/fog/mod.rs; the f64 reference is src/effects/fog/reference.rs.
#define_import_path sfumato::fog_common
#import sfumato::math::{is_nan_f32, F16_MAX}

/// Must be kept in sync with `LightGpu` in src/effects/fog/gpu.rs (a test compares sizes).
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

/// Must be kept in sync with `FogUniform` in src/effects/fog/gpu.rs (a test compares sizes).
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
// (not read by the upsample, nor by the LIGHT_SLOTS variants; bound for one layout per kernel)
@group(0) @binding(2) var<storage, read> lights: array<FogLight>;
#ifdef DEPTH_MS
// multisampled depth (a host rendering with MSAA): sample 0 of each pixel is read
@group(0) @binding(4) var scene_depth: texture_depth_multisampled_2d;
#else
@group(0) @binding(4) var scene_depth: texture_depth_2d;
#endif
// the color (not used by the half-resolution march)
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

const HALF_PI: f32 = 1.5707963267948966;
const PI: f32 = 3.141592653589793;
const LOG2E: f32 = 1.4426950408889634;

/// NaN -> 0, then clamp to [0, F16_MAX] (+Inf -> F16_MAX, -Inf -> 0).
fn sanitize(x: f32) -> f32 {
    return clamp(select(x, 0.0, is_nan_f32(x)), 0.0, F16_MAX);
}

fn sanitize4(v: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(sanitize(v.x), sanitize(v.y), sanitize(v.z), sanitize(v.w));
}

/// The host color at `id`, sanitized.
fn load_color(id: vec2<u32>) -> vec4<f32> {
#ifdef COLOR_RW
    return sanitize4(textureLoad(out_color, vec2<i32>(id)));
#else
    return sanitize4(textureLoad(scene_color, vec2<i32>(id), 0));
#endif
}

/// Stores the output color of pixel `id`.
fn store_color(id: vec2<u32>, v: vec4<f32>) {
    textureStore(out_color, vec2<i32>(id), v);
}

/// rgb sanitized, alpha `a` (the host's alpha, already sanitized by load_color).
fn finish(c: vec3<f32>, a: f32) -> vec4<f32> {
    return vec4<f32>(sanitize(c.x), sanitize(c.y), sanitize(c.z), a);
}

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

/// Whether `gid` lies outside the target.
fn outside(gid: vec3<u32>) -> bool {
    return gid.x >= fog.size.x || gid.y >= fog.size.y;
}
