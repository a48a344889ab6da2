// Tileable 3D gradient (Perlin) noise and turbulence: the function the shared noise volume stores,
// evaluated in the shader ("ALU noise"). The CPU f64 twin is src/noise/reference.rs; both must
// stay identical (same hash, gradients, fade, octave seeds and normalisation).
#define_import_path sfumato::noise
#import sfumato::math::{finite_or3}

/// Lattice cells per tile of the lowest octave.
const NOISE_BASE_PERIOD: u32 = 4u;
/// Octaves summed per channel (each doubles the frequency, halves the amplitude).
const NOISE_OCTAVES: u32 = 4u;
/// Sum of octave amplitudes 1 + 1/2 + 1/4 + 1/8.
const NOISE_AMP_SUM: f32 = 1.875;

/// PCG hash (one round of PCG-RXS-M-XS), u32 wrapping arithmetic.
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

/// Hash of an integer lattice point (already wrapped to the period) and a seed.
fn lattice_hash(i: vec3<u32>, seed: u32) -> u32 {
    return pcg_hash(i.x + pcg_hash(i.y + pcg_hash(i.z + seed)));
}

/// Dot product with one of Perlin's 12 edge gradients (16 entries, 4 repeated).
fn grad_dot(h: u32, f: vec3<f32>) -> f32 {
    let g = h & 15u;
    let u = select(f.y, f.x, g < 8u);
    let v = select(select(f.z, f.x, g == 12u || g == 14u), f.y, g < 4u);
    return select(-u, u, (g & 1u) == 0u) + select(-v, v, (g & 2u) == 0u);
}

/// Quintic fade 6t^5 - 15t^4 + 10t^3.
fn fade3(t: vec3<f32>) -> vec3<f32> {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

/// Wraps tile coordinates into [0, 1]; non-finite input becomes 0 (never NaN out).
fn wrap_unit(u: vec3<f32>) -> vec3<f32> {
    let s = finite_or3(u, vec3<f32>(0.0));
    return s - floor(s);
}

/// Gradient noise in about [-1, 1], tileable with period 1 in `u` (`period` lattice cells per tile).
fn tile_gradient_noise(u: vec3<f32>, period: u32, seed: u32) -> f32 {
    let p = wrap_unit(u) * f32(period);
    let pf = floor(p);
    let f = p - pf;
    let i0 = vec3<u32>(pf) % vec3<u32>(period);
    let i1 = (i0 + vec3<u32>(1u)) % vec3<u32>(period);
    let n000 = grad_dot(lattice_hash(vec3<u32>(i0.x, i0.y, i0.z), seed), f);
    let n100 = grad_dot(lattice_hash(vec3<u32>(i1.x, i0.y, i0.z), seed), f - vec3<f32>(1.0, 0.0, 0.0));
    let n010 = grad_dot(lattice_hash(vec3<u32>(i0.x, i1.y, i0.z), seed), f - vec3<f32>(0.0, 1.0, 0.0));
    let n110 = grad_dot(lattice_hash(vec3<u32>(i1.x, i1.y, i0.z), seed), f - vec3<f32>(1.0, 1.0, 0.0));
    let n001 = grad_dot(lattice_hash(vec3<u32>(i0.x, i0.y, i1.z), seed), f - vec3<f32>(0.0, 0.0, 1.0));
    let n101 = grad_dot(lattice_hash(vec3<u32>(i1.x, i0.y, i1.z), seed), f - vec3<f32>(1.0, 0.0, 1.0));
    let n011 = grad_dot(lattice_hash(vec3<u32>(i0.x, i1.y, i1.z), seed), f - vec3<f32>(0.0, 1.0, 1.0));
    let n111 = grad_dot(lattice_hash(vec3<u32>(i1.x, i1.y, i1.z), seed), f - vec3<f32>(1.0, 1.0, 1.0));
    let w = fade3(f);
    let x00 = mix(n000, n100, w.x);
    let x10 = mix(n010, n110, w.x);
    let x01 = mix(n001, n101, w.x);
    let x11 = mix(n011, n111, w.x);
    return mix(mix(x00, x10, w.y), mix(x01, x11, w.y), w.z);
}

/// Seed of one octave of one channel (channels and octaves are independent functions).
fn octave_seed(channel: u32, octave: u32) -> u32 {
    return pcg_hash(channel * 16u + octave);
}

/// Fractal sum of NOISE_OCTAVES octaves, normalised by the amplitude sum: about [-1, 1].
fn noise_fbm(u: vec3<f32>, channel: u32) -> f32 {
    var sum = 0.0;
    var amp = 1.0;
    var period = NOISE_BASE_PERIOD;
    for (var o = 0u; o < NOISE_OCTAVES; o++) {
        sum += amp * tile_gradient_noise(u, period, octave_seed(channel, o));
        amp *= 0.5;
        period *= 2u;
    }
    return sum / NOISE_AMP_SUM;
}

/// Turbulence: sum of |noise| over the octaves, normalised by the amplitude sum: [0, 1].
fn noise_turbulence(u: vec3<f32>, channel: u32) -> f32 {
    var sum = 0.0;
    var amp = 1.0;
    var period = NOISE_BASE_PERIOD;
    for (var o = 0u; o < NOISE_OCTAVES; o++) {
        sum += amp * abs(tile_gradient_noise(u, period, octave_seed(channel, o)));
        amp *= 0.5;
        period *= 2u;
    }
    return sum / NOISE_AMP_SUM;
}

/// The four channels exactly as the noise volume stores them, each in [0, 1]:
/// r, g, b = 0.5 + 0.5 * fbm (independent seeds), a = turbulence.
fn noise_alu(u: vec3<f32>) -> vec4<f32> {
    let v = vec4<f32>(
        0.5 + 0.5 * noise_fbm(u, 0u),
        0.5 + 0.5 * noise_fbm(u, 1u),
        0.5 + 0.5 * noise_fbm(u, 2u),
        noise_turbulence(u, 3u),
    );
    return clamp(v, vec4<f32>(0.0), vec4<f32>(1.0));
}

/// Samples the shared noise volume (repeat-addressed trilinear sampler) at tile coordinates `u`
/// and explicit mip `lod`. Coordinates are wrapped first, so huge `u` cannot lose the sampler's
/// sub-texel precision beyond what f32 `u` itself carries.
fn sample_noise_volume(volume: texture_3d<f32>, samp: sampler, u: vec3<f32>, lod: f32) -> vec4<f32> {
    return textureSampleLevel(volume, samp, wrap_unit(u), lod);
}

/// Mip level at which a footprint of `footprint` tiles (per pixel) covers one texel of a volume
/// of `size` texels: log2(footprint * size), clamped at 0.
fn noise_lod(footprint: f32, size: f32) -> f32 {
    return max(log2(max(footprint * size, 1.0)), 0.0);
}
