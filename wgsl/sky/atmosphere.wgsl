// The sky's parameter uniform and the atmosphere model shared by the LUT kernels (lut.wgsl)
// and the sky kernels (sky.wgsl): densities, ray-sphere distances, the LUT parameterisations
// and the phase functions. Lengths in km, planet-centred, +Y up. `SkyParams` must be kept in
// sync with `SkyUniform` in src/effects/sky/gpu.rs (a test compares the sizes naga reports).
#define_import_path sfumato::sky_atmosphere

const PI: f32 = 3.14159265358979;

/// SkyParams.flags: depth-buffer values grow with distance (standard Z).
const FLAG_DEPTH_GROWS: u32 = 1u;
/// SkyParams.flags: the Classic background is the constant zenith colour.
const FLAG_CONSTANT_BG: u32 = 2u;

struct SkyParams {
    /// Camera-relative world_from_clip with the pixel -> NDC map folded in: the homogeneous
    /// point of pixel position `pos` at depth d is ray_x pos.x + ray_y pos.y + ray_mid +
    /// ray_depth (d - 0.5).
    ray_x: vec4<f32>,
    ray_y: vec4<f32>,
    ray_mid: vec4<f32>,
    ray_depth: vec4<f32>,
    size: vec2<u32>,
    flags: u32,
    cube_size: u32,
    sun_dir: vec3<f32>,
    sun_cos_radius: f32,
    sun_illuminance: vec3<f32>,
    sun_radius: f32,
    zenith_color: vec3<f32>,
    limb_darkening: f32,
    horizon_color: vec3<f32>,
    tiling: f32,
    ground_color: vec3<f32>,
    gain: f32,
    cloud_color: vec3<f32>,
    bias: f32,
    /// Classic: the wind phases (x, z pan, morph) in tiles. Atmospheric: the noise tile of the
    /// camera's horizontal position plus the wind phases, wrapped on the CPU in f64.
    noise_phase: vec3<f32>,
    cloud_noise_scale: f32,
    rayleigh: vec3<f32>,
    rayleigh_h: f32,
    mie_scat: vec3<f32>,
    mie_h: f32,
    mie_abs: vec3<f32>,
    mie_g: f32,
    ozone: vec3<f32>,
    ozone_center: f32,
    albedo: vec3<f32>,
    ozone_width: f32,
    planet_r: f32,
    top_r: f32,
    camera_r: f32,
    cloud_bottom_r: f32,
    cloud_top_r: f32,
    cloud_density: f32,
    cloud_fade_start: f32,
    cloud_fade_end: f32,
    cloud_ambient: f32,
    cloud_g: f32,
    cloud_albedo: f32,
    light_samples: u32,
    transmittance_size: vec2<u32>,
    sky_view_size: vec2<u32>,
    ms_size: u32,
    sky_view_steps: u32,
    cloud_gain: f32,
    cloud_bias: f32,
}

/// Extinction (rgb) and the Rayleigh and Mie scattering coefficients at radius `r`.
struct Medium {
    extinction: vec3<f32>,
    rayleigh: vec3<f32>,
    mie: vec3<f32>,
}

fn medium(p: SkyParams, r: f32) -> Medium {
    let h = max(r - p.planet_r, 0.0);
    let dr = exp(-h / p.rayleigh_h);
    let dm = exp(-h / p.mie_h);
    let dozone = max(0.0, 1.0 - abs(h - p.ozone_center) / p.ozone_width);
    var m: Medium;
    m.rayleigh = p.rayleigh * dr;
    m.mie = p.mie_scat * dm;
    m.extinction = m.rayleigh + (p.mie_scat + p.mie_abs) * dm + p.ozone * dozone;
    return m;
}

/// Distance along (r, mu) to the sphere of radius `rs` (the far crossing when outside
/// looking in is not wanted: the nearest crossing ahead), or -1 when none.
fn sphere_near(r: f32, mu: f32, rs: f32) -> f32 {
    let disc = r * r * (mu * mu - 1.0) + rs * rs;
    if disc < 0.0 {
        return -1.0;
    }
    let s = sqrt(disc);
    let t0 = -r * mu - s;
    let t1 = -r * mu + s;
    if t0 >= 0.0 {
        return t0;
    }
    if t1 >= 0.0 {
        return t1;
    }
    return -1.0;
}

/// Distance to the top boundary from inside (r <= top) along mu.
fn distance_to_top(p: SkyParams, r: f32, mu: f32) -> f32 {
    let disc = r * r * (mu * mu - 1.0) + p.top_r * p.top_r;
    return max(0.0, -r * mu + sqrt(max(disc, 0.0)));
}

/// Whether the ray (r, mu) hits the ground ahead.
fn hits_ground(p: SkyParams, r: f32, mu: f32) -> bool {
    return mu < 0.0 && r * r * (mu * mu - 1.0) + p.planet_r * p.planet_r >= 0.0;
}

/// Transmittance LUT uv of (r, mu) (Bruneton 2017): x_mu over the distance to the top, x_r
/// over the horizon distance.
fn transmittance_uv(p: SkyParams, r_in: f32, mu: f32) -> vec2<f32> {
    let r = clamp(r_in, p.planet_r, p.top_r);
    let hh = sqrt(max(p.top_r * p.top_r - p.planet_r * p.planet_r, 0.0));
    let rho = sqrt(max(r * r - p.planet_r * p.planet_r, 0.0));
    let d = distance_to_top(p, r, mu);
    let d_min = p.top_r - r;
    let d_max = rho + hh;
    let x_mu = (d - d_min) / max(d_max - d_min, 1e-6);
    let x_r = rho / max(hh, 1e-6);
    let n = vec2<f32>(p.transmittance_size);
    // texel centres at the ends: the LUT stores exact values at u = 0 and 1
    return (vec2<f32>(x_mu, x_r) * (n - 1.0) + 0.5) / n;
}

/// The inverse of `transmittance_uv` for texel `texel`: (r, mu).
fn transmittance_r_mu(p: SkyParams, texel: vec2<u32>) -> vec2<f32> {
    let n = vec2<f32>(p.transmittance_size);
    let x = vec2<f32>(texel) / max(n - 1.0, vec2<f32>(1.0));
    let hh = sqrt(max(p.top_r * p.top_r - p.planet_r * p.planet_r, 0.0));
    let rho = hh * x.y;
    let r = sqrt(rho * rho + p.planet_r * p.planet_r);
    let d_min = p.top_r - r;
    let d_max = rho + hh;
    let d = d_min + x.x * (d_max - d_min);
    var mu = 1.0;
    if d > 0.0 {
        mu = clamp((hh * hh - rho * rho - d * d) / (2.0 * r * d), -1.0, 1.0);
    }
    return vec2<f32>(r, mu);
}

/// Multiple-scattering LUT uv of (r, mu_s).
fn ms_uv(p: SkyParams, r: f32, mu_s: f32) -> vec2<f32> {
    let x = vec2<f32>(
        clamp(mu_s * 0.5 + 0.5, 0.0, 1.0),
        clamp((r - p.planet_r) / (p.top_r - p.planet_r), 0.0, 1.0),
    );
    let n = f32(p.ms_size);
    return (x * (n - 1.0) + 0.5) / n;
}

/// Zenith angle of the horizon seen from radius r (pi/2 at the ground, > pi/2 above it).
fn horizon_zenith(p: SkyParams, r: f32) -> f32 {
    let rho = sqrt(max(r * r - p.planet_r * p.planet_r, 0.0));
    let beta = acos(clamp(rho / r, 0.0, 1.0));
    return PI - beta;
}

/// Sky-view LUT uv of a direction given by its zenith angle and its azimuth from the sun
/// (in [0, pi]). v: above the horizon (1 - sqrt(1 - theta/theta_h))/2 (texels crowd toward
/// the horizon), below 1/2 + sqrt((theta - theta_h)/(pi - theta_h))/2; u: azimuth / pi.
fn sky_view_uv(p: SkyParams, r: f32, theta: f32, azimuth: f32) -> vec2<f32> {
    let th = horizon_zenith(p, r);
    var v: f32;
    if theta < th {
        v = 0.5 * (1.0 - sqrt(max(1.0 - theta / th, 0.0)));
    } else {
        v = 0.5 + 0.5 * sqrt(clamp((theta - th) / max(PI - th, 1e-6), 0.0, 1.0));
    }
    let x = vec2<f32>(clamp(azimuth / PI, 0.0, 1.0), v);
    let n = vec2<f32>(p.sky_view_size);
    return (x * (n - 1.0) + 0.5) / n;
}

/// The inverse of `sky_view_uv` for texel `texel`: (zenith angle, azimuth).
fn sky_view_angles(p: SkyParams, r: f32, texel: vec2<u32>) -> vec2<f32> {
    let n = vec2<f32>(p.sky_view_size);
    let x = vec2<f32>(texel) / max(n - 1.0, vec2<f32>(1.0));
    let th = horizon_zenith(p, r);
    var theta: f32;
    if x.y < 0.5 {
        let c = 1.0 - 2.0 * x.y;
        theta = th * (1.0 - c * c);
    } else {
        let c = 2.0 * x.y - 1.0;
        theta = th + (PI - th) * c * c;
    }
    // the texel row on either side of the horizon stays strictly on its side
    return vec2<f32>(theta, x.x * PI);
}

fn rayleigh_phase(c: f32) -> f32 {
    return 3.0 / (16.0 * PI) * (1.0 + c * c);
}

/// Cornette-Shanks phase function.
fn cornette_shanks(c: f32, g: f32) -> f32 {
    let g2 = g * g;
    let den = (2.0 + g2) * pow(max(1.0 + g2 - 2.0 * g * c, 1e-6), 1.5);
    return 3.0 / (8.0 * PI) * (1.0 - g2) * (1.0 + c * c) / den;
}

/// Henyey-Greenstein phase function.
fn henyey_greenstein(c: f32, g: f32) -> f32 {
    let g2 = g * g;
    return (1.0 - g2) / (4.0 * PI * pow(max(1.0 + g2 - 2.0 * g * c, 1e-6), 1.5));
}
