// The Atmospheric tier's LUTs (Hillaire 2020), one entry point each, recomputed only when the
// sun, the atmosphere or the camera's altitude (sky-view) change:
// - `transmittance`: T(r, mu) to the top of the atmosphere, 40 midpoint steps;
// - `multiscattering`: Psi_ms(r, mu_s) = L_2nd / (1 - f_ms) over 64 directions, 20 steps each;
// - `sky_view`: in-scattered radiance per unit sun illuminance around the camera (single
//   scattering with the planet's shadow + the isotropic multiple-scattering term + the lit
//   ground), `sky_view_steps` steps with the energy-conserving step integral.
#import sfumato::sky_atmosphere::{SkyParams, medium, distance_to_top, sphere_near, hits_ground,
    transmittance_uv, transmittance_r_mu, ms_uv, sky_view_angles, rayleigh_phase,
    cornette_shanks, PI}

@group(0) @binding(0) var<uniform> sky: SkyParams;
@group(0) @binding(6) var transmittance_tex: texture_2d<f32>;
@group(0) @binding(7) var ms_tex: texture_2d<f32>;
@group(0) @binding(9) var lut_sampler: sampler;
@group(0) @binding(11) var transmittance_out: texture_storage_2d<rgba16float, write>;
@group(0) @binding(12) var ms_out: texture_storage_2d<rgba16float, write>;
@group(0) @binding(13) var sky_view_out: texture_storage_2d<rgba16float, write>;

const TRANSMITTANCE_STEPS: u32 = 40u;
const MS_STEPS: u32 = 20u;
const MS_DIRS: u32 = 8u;

fn optical_depth_to_top(r: f32, mu: f32) -> vec3<f32> {
    let len = distance_to_top(sky, r, mu);
    let dt = len / f32(TRANSMITTANCE_STEPS);
    var tau = vec3<f32>(0.0);
    for (var i = 0u; i < TRANSMITTANCE_STEPS; i++) {
        let t = (f32(i) + 0.5) * dt;
        let ri = sqrt(max(r * r + t * t + 2.0 * r * mu * t, 0.0));
        tau += medium(sky, ri).extinction * dt;
    }
    return tau;
}

@compute @workgroup_size(8, 8, 1)
fn transmittance(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= sky.transmittance_size) {
        return;
    }
    let rm = transmittance_r_mu(sky, gid.xy);
    let t = exp(-optical_depth_to_top(rm.x, rm.y));
    textureStore(transmittance_out, gid.xy, vec4<f32>(t, 1.0));
}

/// Transmittance from radius r toward mu to the top, 0 where the planet blocks it.
fn sun_transmittance(r: f32, mu: f32) -> vec3<f32> {
    if hits_ground(sky, r, mu) {
        return vec3<f32>(0.0);
    }
    return textureSampleLevel(transmittance_tex, lut_sampler, transmittance_uv(sky, r, mu), 0.0).rgb;
}

@compute @workgroup_size(8, 8, 1)
fn multiscattering(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = sky.ms_size;
    if any(gid.xy >= vec2<u32>(n)) {
        return;
    }
    let x = vec2<f32>(gid.xy) / f32(max(n - 1u, 1u));
    let mu_s = 2.0 * x.x - 1.0;
    let r = sky.planet_r + max(x.y * (sky.top_r - sky.planet_r), 1e-3);
    let sun = vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), mu_s, 0.0);
    let pos = vec3<f32>(0.0, r, 0.0);
    var l2 = vec3<f32>(0.0);
    var fms = vec3<f32>(0.0);
    let iso = 1.0 / (4.0 * PI);
    for (var a = 0u; a < MS_DIRS; a++) {
        for (var b = 0u; b < MS_DIRS; b++) {
            // uniform-area directions: cos(theta) stratified, phi stratified
            let ct = 1.0 - 2.0 * (f32(a) + 0.5) / f32(MS_DIRS);
            let st = sqrt(max(1.0 - ct * ct, 0.0));
            let phi = 2.0 * PI * (f32(b) + 0.5) / f32(MS_DIRS);
            let d = vec3<f32>(st * cos(phi), ct, st * sin(phi));
            let mu = ct;
            let tg = sphere_near(r, mu, sky.planet_r);
            let ground = hits_ground(sky, r, mu) && tg >= 0.0;
            var len = distance_to_top(sky, r, mu);
            if ground {
                len = tg;
            }
            let dt = len / f32(MS_STEPS);
            var tr = vec3<f32>(1.0);
            var lum = vec3<f32>(0.0);
            var f = vec3<f32>(0.0);
            for (var i = 0u; i < MS_STEPS; i++) {
                let t = (f32(i) + 0.5) * dt;
                let pi = pos + d * t;
                let ri = length(pi);
                let m = medium(sky, ri);
                let scat = m.rayleigh + m.mie;
                let step_t = exp(-m.extinction * dt);
                let ext = max(m.extinction, vec3<f32>(1e-9));
                let w = (vec3<f32>(1.0) - step_t) / ext;
                let ts = sun_transmittance(ri, dot(pi, sun) / ri);
                lum += tr * scat * ts * iso * w;
                f += tr * scat * w;
                tr *= step_t;
            }
            if ground {
                let pg = pos + d * tg;
                let mg = dot(normalize(pg), sun);
                let ts = sun_transmittance(sky.planet_r, mg);
                lum += tr * ts * max(mg, 0.0) * sky.albedo / PI;
            }
            l2 += lum;
            fms += f;
        }
    }
    let nd = f32(MS_DIRS * MS_DIRS);
    // integrals over the sphere against the isotropic phase 1/(4 pi): sum / N
    l2 /= nd;
    fms /= nd;
    let psi = l2 / max(vec3<f32>(1.0) - fms, vec3<f32>(1e-3));
    textureStore(ms_out, gid.xy, vec4<f32>(psi, 1.0));
}

@compute @workgroup_size(8, 8, 1)
fn sky_view(@builtin(global_invocation_id) gid: vec3<u32>) {
    if any(gid.xy >= sky.sky_view_size) {
        return;
    }
    let rc = sky.camera_r;
    let ang = sky_view_angles(sky, rc, gid.xy);
    let ct = cos(ang.x);
    let st = sin(ang.x);
    let d = vec3<f32>(st * cos(ang.y), ct, st * sin(ang.y));
    // the sun in the LUT's frame: azimuth 0
    let mu_s = clamp(sky.sun_dir.y, -1.0, 1.0);
    let sun = vec3<f32>(sqrt(max(1.0 - mu_s * mu_s, 0.0)), mu_s, 0.0);
    var lum = vec3<f32>(0.0);
    var start = 0.0;
    var inside = true;
    if rc > sky.top_r {
        // from orbit: jump to the atmosphere's entry (none: nothing in this direction)
        let te = sphere_near(rc, ct, sky.top_r);
        if te < 0.0 {
            inside = false;
        }
        start = te;
    }
    if inside {
        let pos = vec3<f32>(0.0, rc, 0.0) + d * start;
        let r0 = length(pos);
        let mu0 = dot(pos, d) / r0;
        let tg = sphere_near(r0, mu0, sky.planet_r);
        let ground = hits_ground(sky, r0, mu0) && tg >= 0.0;
        var len = distance_to_top(sky, min(r0, sky.top_r), mu0);
        if ground {
            len = tg;
        }
        let c = dot(d, sun);
        let pr = rayleigh_phase(c);
        let pm = cornette_shanks(c, sky.mie_g);
        let steps = sky.sky_view_steps;
        let dt = len / f32(steps);
        var tr = vec3<f32>(1.0);
        for (var i = 0u; i < steps; i++) {
            let t = (f32(i) + 0.5) * dt;
            let pi = pos + d * t;
            let ri = length(pi);
            let musi = dot(pi, sun) / ri;
            let m = medium(sky, ri);
            let ts = sun_transmittance(ri, musi);
            let psi = textureSampleLevel(ms_tex, lut_sampler, ms_uv(sky, ri, musi), 0.0).rgb;
            let s = ts * (m.rayleigh * pr + m.mie * pm) + psi * (m.rayleigh + m.mie);
            let step_t = exp(-m.extinction * dt);
            let ext = max(m.extinction, vec3<f32>(1e-9));
            lum += tr * s * (vec3<f32>(1.0) - step_t) / ext;
            tr *= step_t;
        }
        if ground {
            let pg = pos + d * tg;
            let mg = dot(normalize(pg), sun);
            let ts = sun_transmittance(sky.planet_r, mg);
            lum += tr * ts * max(mg, 0.0) * sky.albedo / PI;
        }
    }
    textureStore(sky_view_out, gid.xy, vec4<f32>(lum, 1.0));
}
