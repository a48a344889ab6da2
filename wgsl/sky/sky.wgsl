// The sky kernels: one entry point per tier and target.
// - `classic_screen` / `atmospheric_screen`: over the host colour, writing only background
//   pixels (host depth at the far plane; reverse-Z aware through FLAG_DEPTH_GROWS). The host
//   colour is bound write-only: other pixels are never touched, and a frame without
//   background pixels costs one depth read per pixel.
// - `classic_cube` / `atmospheric_cube`: the same sky into the 6 faces of the environment
//   cubemap (gid.z = face, wgpu/Vulkan face order +X, -X, +Y, -Y, +Z, -Z).
// Defs: COLOR_F32 (Rgba32Float target), DEPTH_MS (multisampled depth), CLOUDS (Atmospheric
// cloud layer), NOISE_VOLUME (clouds sample the shared volume; else ALU noise), HOST_CUBEMAP
// (Classic background from the host's cubemap).
#import sfumato::sky_atmosphere::{SkyParams, hits_ground, sphere_near, transmittance_uv,
    sky_view_uv, henyey_greenstein, PI, FLAG_DEPTH_GROWS, FLAG_CONSTANT_BG}
#import sfumato::math::{F16_MAX, finite_or3}
#import sfumato::noise::{noise_alu, sample_noise_volume}

@group(0) @binding(0) var<uniform> sky: SkyParams;
#ifdef DEPTH_MS
@group(0) @binding(1) var depth_tex: texture_depth_multisampled_2d;
#else
@group(0) @binding(1) var depth_tex: texture_depth_2d;
#endif
#ifdef COLOR_F32
@group(0) @binding(2) var color_out: texture_storage_2d<rgba32float, write>;
#else
@group(0) @binding(2) var color_out: texture_storage_2d<rgba16float, write>;
#endif
@group(0) @binding(3) var cube_out: texture_storage_2d_array<rgba16float, write>;
#ifdef NOISE_VOLUME
@group(0) @binding(4) var noise_volume: texture_3d<f32>;
@group(0) @binding(5) var noise_sampler: sampler;
#endif
@group(0) @binding(6) var transmittance_tex: texture_2d<f32>;
@group(0) @binding(8) var sky_view_tex: texture_2d<f32>;
@group(0) @binding(9) var lut_sampler: sampler;
#ifdef HOST_CUBEMAP
@group(0) @binding(10) var host_cube: texture_cube<f32>;
#endif

/// The turbulence (channel a) at tile coordinates u.
fn turbulence(u: vec3<f32>) -> f32 {
#ifdef NOISE_VOLUME
    return sample_noise_volume(noise_volume, noise_sampler, u, 0.0).a;
#else
    return noise_alu(u).a;
#endif
}

// ---------------------------------------------------------------- Classic (the seed)

fn classic_background(d: vec3<f32>) -> vec3<f32> {
#ifdef HOST_CUBEMAP
    return textureSampleLevel(host_cube, lut_sampler, d, 0.0).rgb;
#else
    if (sky.flags & FLAG_CONSTANT_BG) != 0u {
        return sky.zenith_color;
    }
    if d.y < 0.0 {
        return sky.ground_color;
    }
    return mix(sky.horizon_color, sky.zenith_color, d.y);
#endif
}

fn classic_sky(d: vec3<f32>) -> vec3<f32> {
    // the seed's dome is the upper hemisphere: below the horizon the background alone
    if d.y < 0.0 {
        return classic_background(d);
    }
    // the dome's horizontal position, panned by the wind and along z (morphing)
    let u = vec3<f32>(d.x * sky.tiling, d.z * sky.tiling, 0.0) + sky.noise_phase;
    let n = turbulence(u);
    let s = clamp(n * sky.gain + sky.bias, 0.0, 1.0);
    return mix(sky.cloud_color, classic_background(d), s);
}

// ---------------------------------------------------------------- Atmospheric (Hillaire)

fn sample_transmittance(r: f32, mu: f32) -> vec3<f32> {
    return textureSampleLevel(transmittance_tex, lut_sampler, transmittance_uv(sky, r, mu), 0.0).rgb;
}

/// Transmittance along the view ray from the camera to space (0 when it meets the ground);
/// from orbit, from the atmosphere's entry point.
fn view_transmittance(r: f32, mu: f32) -> vec3<f32> {
    if hits_ground(sky, r, mu) {
        return vec3<f32>(0.0);
    }
    if r <= sky.top_r {
        return sample_transmittance(r, mu);
    }
    let te = sphere_near(r, mu, sky.top_r);
    if te < 0.0 {
        return vec3<f32>(1.0);
    }
    let p = vec3<f32>(0.0, r, 0.0) + vec3<f32>(sqrt(max(1.0 - mu * mu, 0.0)), mu, 0.0) * te;
    let re = length(p);
    return sample_transmittance(re, (r * mu + te) / re);
}

/// In-scattered radiance of direction d (unit, world, +Y up) per unit sun illuminance.
fn sky_view_radiance(d: vec3<f32>) -> vec3<f32> {
    let r = sky.camera_r;
    let theta = acos(clamp(d.y, -1.0, 1.0));
    let sh = sky.sun_dir.xz;
    let dh = d.xz;
    var azimuth = 0.0;
    let ls = length(sh) * length(dh);
    if ls > 1e-12 {
        azimuth = acos(clamp(dot(sh, dh) / ls, -1.0, 1.0));
    }
    return textureSampleLevel(sky_view_tex, lut_sampler, sky_view_uv(sky, r, theta, azimuth), 0.0).rgb;
}

/// The limb-darkened sun disk's radiance per unit illuminance, 0 outside the disk.
fn sun_disk(d: vec3<f32>) -> f32 {
    let c = dot(d, sky.sun_dir);
    if c < sky.sun_cos_radius {
        return 0.0;
    }
    let a = sky.sun_radius;
    let rho = acos(clamp(c, -1.0, 1.0)) / a;
    let mu = sqrt(max(1.0 - rho * rho, 0.0));
    let u = sky.limb_darkening;
    return (1.0 - u * (1.0 - mu)) / ((1.0 - u / 3.0) * PI * a * a);
}

#ifdef CLOUDS
/// Cloud density (0..1) at a planet-centred point, from the noise at its horizontal position.
fn cloud_coverage(p: vec3<f32>) -> f32 {
    let u = vec3<f32>(p.x, p.z, 0.0) * sky.cloud_noise_scale + sky.noise_phase;
    let n = turbulence(u);
    return 1.0 - clamp(n * sky.cloud_gain + sky.cloud_bias, 0.0, 1.0);
}
#endif

/// The sky in direction d: the sky-view LUT, the sun disk, and the cloud layer in front.
fn atmospheric_sky(d: vec3<f32>) -> vec3<f32> {
    let e = sky.sun_illuminance;
    let r = sky.camera_r;
    let mu = d.y;
    var l = sky_view_radiance(d) * e;
    l += view_transmittance(r, mu) * e * sun_disk(d);
#ifdef CLOUDS
    let rm = 0.5 * (sky.cloud_bottom_r + sky.cloud_top_r);
    let half = 0.5 * (sky.cloud_top_r - sky.cloud_bottom_r);
    let tc = sphere_near(r, mu, rm);
    let tg = select(-1.0, sphere_near(r, mu, sky.planet_r), hits_ground(sky, r, mu));
    if tc >= 0.0 && (tg < 0.0 || tc < tg) {
        let cam = vec3<f32>(0.0, r, 0.0);
        let p = cam + d * tc;
        let up = p / rm;
        let fade = 1.0 - smoothstep(sky.cloud_fade_start, sky.cloud_fade_end, tc);
        let dens = cloud_coverage(p) * fade;
        if dens > 0.0 {
            // the slant path through the shell, capped at 20 thicknesses (grazing rays)
            let mu_v = abs(dot(d, up));
            let path = min(2.0 * half / max(mu_v, 1e-4), 40.0 * half);
            let tau_v = sky.cloud_density * dens * path;
            // sun-ward optical depth through the half shell toward the sun
            let mu_l = dot(sky.sun_dir, up);
            let len = min(half / max(abs(mu_l), 1e-4), 20.0 * half);
            var tau_s = 0.0;
            let ns = sky.light_samples;
            for (var i = 0u; i < ns; i++) {
                let q = p + sky.sun_dir * ((f32(i) + 0.5) / f32(ns) * len);
                tau_s += cloud_coverage(q) * fade;
            }
            tau_s *= sky.cloud_density * len / f32(max(ns, 1u));
            var ts = vec3<f32>(0.0);
            if !hits_ground(sky, rm, mu_l) {
                ts = sample_transmittance(rm, mu_l);
            }
            let phase = 4.0 * PI * henyey_greenstein(dot(d, sky.sun_dir), sky.cloud_g);
            let lc = sky.cloud_albedo / PI * e * ts * (exp(-tau_s) * phase + sky.cloud_ambient);
            let tv = exp(-tau_v);
            l = l * tv + lc * (1.0 - tv);
        }
    }
#endif
    return l;
}

// ---------------------------------------------------------------- entry points

/// Whether the host depth at `pixel` is the far plane.
fn is_background(pixel: vec2<u32>) -> bool {
#ifdef DEPTH_MS
    let z = textureLoad(depth_tex, pixel, 0);
#else
    let z = textureLoad(depth_tex, pixel, 0);
#endif
    if (sky.flags & FLAG_DEPTH_GROWS) != 0u {
        return z >= 1.0;
    }
    return z <= 0.0;
}

/// The world direction (camera-relative, normalised) of pixel `pixel`'s centre.
fn pixel_direction(pixel: vec2<u32>) -> vec3<f32> {
    let pos = vec2<f32>(pixel) + 0.5;
    let base = sky.ray_x * pos.x + sky.ray_y * pos.y + sky.ray_mid;
    // two depths that are finite for standard, reverse and infinite reverse projections
    let g = (sky.flags & FLAG_DEPTH_GROWS) != 0u;
    let near = base + sky.ray_depth * select(0.25, -0.25, g);
    let far = base + sky.ray_depth * select(-0.25, 0.25, g);
    let dir = far.xyz / far.w - near.xyz / near.w;
    let l = length(dir);
    if !(l > 0.0) || l > 3.0e38 {
        return vec3<f32>(0.0, 1.0, 0.0);
    }
    return dir / l;
}

/// The direction of cube texel `texel` of face `face` (wgpu / Vulkan cube conventions).
fn cube_direction(texel: vec2<u32>, face: u32) -> vec3<f32> {
    let uv = (vec2<f32>(texel) + 0.5) / f32(sky.cube_size) * 2.0 - 1.0;
    let s = uv.x;
    let t = uv.y;
    var d: vec3<f32>;
    switch face {
        case 0u: { d = vec3<f32>(1.0, -t, -s); }
        case 1u: { d = vec3<f32>(-1.0, -t, s); }
        case 2u: { d = vec3<f32>(s, 1.0, t); }
        case 3u: { d = vec3<f32>(s, -1.0, -t); }
        case 4u: { d = vec3<f32>(s, -t, 1.0); }
        default: { d = vec3<f32>(-s, -t, -1.0); }
    }
    return normalize(d);
}

fn finish(c: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(clamp(finite_or3(c, vec3<f32>(0.0)), vec3<f32>(0.0), vec3<f32>(F16_MAX)), 1.0);
}

@compute @workgroup_size(8, 8, 1)
fn classic_screen(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= sky.size) || !is_background(gid.xy) {
        return;
    }
    textureStore(color_out, gid.xy, finish(classic_sky(pixel_direction(gid.xy))));
}

@compute @workgroup_size(8, 8, 1)
fn atmospheric_screen(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= sky.size) || !is_background(gid.xy) {
        return;
    }
    textureStore(color_out, gid.xy, finish(atmospheric_sky(pixel_direction(gid.xy))));
}

@compute @workgroup_size(8, 8, 1)
fn classic_cube(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= vec2<u32>(sky.cube_size)) {
        return;
    }
    textureStore(cube_out, gid.xy, gid.z, finish(classic_sky(cube_direction(gid.xy, gid.z))));
}

@compute @workgroup_size(8, 8, 1)
fn atmospheric_cube(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= vec2<u32>(sky.cube_size)) {
        return;
    }
    textureStore(cube_out, gid.xy, gid.z, finish(atmospheric_sky(cube_direction(gid.xy, gid.z))));
}
