//! The fog's stiff and extreme cases: each renders a small synthetic frame (≤ 64×48) on the GPU
//! into `Rgba32Float` and judges NaN/Inf, the documented bound and the agreement with the f64
//! reference of the same tier, or checks that invalid parameters are rejected with a typed error
//! before any GPU work.
//!
//! Bounds: Classic is bounded by the output clamp 65504; Integrated and Marched are a convex
//! blend of the scene and the lights' mist colors, so they are bounded by
//! `max(max f, max m·l_i)` (+0.1 % for f32). The half-resolution upsample is a convex
//! combination of such samples, so the same bound holds for [`MarchResolution::Half`].
//!
//! Every GPU case renders twice, through the in-place path (the color bound `read_write`, where
//! the device allows it) and through the copy path, and fails unless both give the same bits.
//! The `marched_half_*` cases run [`MarchResolution::Half`] and are judged against the f64
//! model of the same algorithm ([`reference::image_half`]); `marched_half_size_*` cover odd and
//! degenerate target sizes (1×1, 1×N, N×1, 1919×1079); `classic_size_*` and `integrated_size_*`
//! the same for Classic and Integrated (with 4 lights from the uniform's slots and 9 from the
//! storage buffer).

use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::reference::{self, F16_MAX};
use super::synthetic::{render_path, street_lights, Projection, SyntheticFrame};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::metrics::scan;
use crate::harness::stability::{CaseOutcome, StabilityCase};
use sfumato::effects::fog::FogNode;
use sfumato::effects::fog::{Attenuation, Fog, FogLight, FogTier, MarchResolution};
use sfumato::noise::{NoiseSource, NoiseVolume};
use sfumato::shader::ShaderComposer;

/// Width of the case frames.
pub const CASE_WIDTH: u32 = 48;
/// Height of the case frames.
pub const CASE_HEIGHT: u32 = 32;
/// Steps of the Marched cases (the f64 reference marches with the same steps and ξ, so the
/// comparison isolates f32 and noise-volume error from the discretization).
pub const CASE_STEPS: u32 = 16;

/// One case: settings, lights, frame.
#[derive(Clone, Debug)]
pub struct FogCase {
    /// Settings.
    pub fog: Fog,
    /// Lights.
    pub lights: Vec<FogLight>,
    /// Host frame.
    pub frame: SyntheticFrame,
}

/// Per-value agreement: `|gpu − ref| ≤ abs + rel·|ref|`. Returns the worst excess as a message.
pub fn disagreement(out: &[[f32; 4]], r: &[[f64; 4]], abs: f64, rel: f64) -> Option<String> {
    let mut worst: Option<(f64, usize, usize, f64, f64)> = None;
    for (i, (o, r)) in out.iter().zip(r).enumerate() {
        for c in 0..4 {
            let g = f64::from(o[c]);
            if !g.is_finite() || !r[c].is_finite() {
                continue;
            }
            let excess = (g - r[c]).abs() / (abs + rel * r[c].abs());
            if excess > 1.0 && worst.is_none_or(|w| excess > w.0) {
                worst = Some((excess, i, c, g, r[c]));
            }
        }
    }
    worst.map(|(e, i, c, g, r)| {
        format!("pixel {i} channel {c}: gpu {g} vs f64 {r} ({e:.1}x the tolerance)")
    })
}

/// The documented output bound of `case` (see the module docs).
pub fn bound(case: &FogCase) -> f64 {
    if case.fog.tier == FogTier::Classic {
        return F16_MAX;
    }
    let fmax = case
        .frame
        .color
        .iter()
        .flat_map(|p| reference::sanitize(*p))
        .fold(0.0f64, f64::max);
    let m = case.fog.mist_color.as_dvec3();
    let lmax = case
        .lights
        .iter()
        .map(|l| (m * l.color.as_dvec3()).max_element())
        .fold(0.0f64, f64::max);
    fmax.max(lmax) * 1.001 + 1e-6
}

/// Renders `case` on the GPU into `Rgba32Float` (creating the noise volume it asks for), in
/// place where the device can bind the color `read_write`.
///
/// # Errors
/// Parameter, node and device errors.
pub fn render_case(ctx: &HeadlessContext, case: &FogCase) -> Result<Vec<[f32; 4]>> {
    render_case_path(ctx, case, true)
}

/// As [`render_case`], choosing the color path (`in_place` false: the copy path).
///
/// # Errors
/// Parameter, node and device errors.
pub fn render_case_path(
    ctx: &HeadlessContext,
    case: &FogCase,
    in_place: bool,
) -> Result<Vec<[f32; 4]>> {
    let mut composer = ShaderComposer::new()?;
    let vol = match case.fog.volume_request() {
        Some(d) => Some(Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            &mut composer,
            d,
        )?)),
        None => None,
    };
    let mut node = FogNode::new(case.fog, &case.lights, vol)?;
    render_path(
        ctx,
        &mut composer,
        &mut node,
        &case.frame,
        wgpu::TextureFormat::Rgba32Float,
        in_place,
    )
}

/// The first pixel where two renders differ in any bit, as a message.
pub fn paths_differ(a: &[[f32; 4]], b: &[[f32; 4]]) -> Option<String> {
    if a.len() != b.len() {
        return Some(format!("{} vs {} pixels", a.len(), b.len()));
    }
    a.iter()
        .zip(b)
        .position(|(p, q)| (0..4).any(|c| p[c].to_bits() != q[c].to_bits()))
        .map(|i| {
            format!(
                "in-place and copy paths differ at pixel {i}: {:?} vs {:?}",
                a[i], b[i]
            )
        })
}

/// A GPU output and its f64 reference.
pub type GpuAndReference = (Vec<[f32; 4]>, Vec<[f64; 4]>);

/// Renders `case` on the GPU (`Rgba32Float`) and returns the output and the f64 reference of
/// the same tier (Marched: the same steps and ξ).
///
/// # Errors
/// Parameter, node and device errors.
pub fn run_case(ctx: &HeadlessContext, case: &FogCase) -> Result<GpuAndReference> {
    let out = render_case(ctx, case)?;
    let r = reference::image(&case.frame.input(), &case.fog, &case.lights, case.fog.steps);
    Ok((out, r))
}

/// Runs `case` (both color paths) and judges it with tolerance `abs + rel·|ref|`.
///
/// # Errors
/// Node and device errors (a validation error is returned, not judged: see [`rejects`]).
pub fn judge_case(
    ctx: &HeadlessContext,
    case: &FogCase,
    abs: f64,
    rel: f64,
) -> Result<CaseOutcome> {
    let (out, r) = run_case(ctx, case)?;
    let copy = render_case_path(ctx, case, false)?;
    let d = paths_differ(&out, &copy).or_else(|| disagreement(&out, &r, abs, rel));
    Ok(outcome(case, &out, d))
}

/// The outcome of `out`: NaN/Inf, the color's bound (alpha passes through, sanitized), no value
/// below 0, and the disagreement `d` found by the caller.
fn outcome(case: &FogCase, out: &[[f32; 4]], mut d: Option<String>) -> CaseOutcome {
    let all = scan(out, 4);
    let s = scan(out, 3);
    if d.is_none() && all.min_value < 0.0 {
        d = Some(format!("min {} below 0", all.min_value));
    }
    CaseOutcome::judge(all.nan_count, all.inf_count, s.max_value, bound(case), d)
}

/// Runs `case` (both color paths) and judges NaN/Inf, the bound and the agreement of the paths
/// only (for frames too large for the f64 reference).
///
/// # Errors
/// Node and device errors.
pub fn judge_finite(ctx: &HeadlessContext, case: &FogCase) -> Result<CaseOutcome> {
    let out = render_case(ctx, case)?;
    let copy = render_case_path(ctx, case, false)?;
    Ok(outcome(case, &out, paths_differ(&out, &copy)))
}

/// An outcome for parameters that must be rejected: `rejected` when `check` fails with a typed
/// error, `FAIL` when it accepts them.
pub fn rejects(check: sfumato::Result<()>, what: &str) -> CaseOutcome {
    match check {
        Err(e) => CaseOutcome::rejected(e.kind(), 1.0),
        Ok(()) => CaseOutcome::judge(0, 0, 0.0, 1.0, Some(format!("{what} accepted"))),
    }
}

fn street(n: usize) -> FogCase {
    FogCase {
        fog: Fog::INTEGRATED,
        lights: street_lights(n, DVec3::ZERO),
        frame: SyntheticFrame::street(CASE_WIDTH, CASE_HEIGHT, DVec3::ZERO, Projection::Standard),
    }
}

/// `case` with tier `tier` (Marched: ALU noise, no jitter, [`CASE_STEPS`] steps, full
/// resolution).
pub fn with_tier(mut case: FogCase, tier: FogTier) -> FogCase {
    case.fog.tier = tier;
    if tier == FogTier::Marched {
        case.fog.noise_source = NoiseSource::Alu;
        case.fog.jitter = false;
        case.fog.steps = CASE_STEPS;
        case.fog.march_resolution = MarchResolution::Full;
    }
    case
}

/// `case` as Marched ([`with_tier`]) at [`MarchResolution::Half`].
pub fn with_half(case: FogCase) -> FogCase {
    let mut c = with_tier(case, FogTier::Marched);
    c.fog.march_resolution = MarchResolution::Half;
    c
}

/// The street at `width × height` with 4 lights, Marched at half resolution.
fn half_sized(width: u32, height: u32) -> FogCase {
    let mut c = street(4);
    c.frame = SyntheticFrame::street(width, height, DVec3::ZERO, Projection::Standard);
    with_half(c)
}

/// `tier` over a `width`×`height` street frame with `lights` lights.
fn sized(tier: FogTier, width: u32, height: u32, lights: usize) -> FogCase {
    let mut c = with_tier(street(lights), tier);
    c.frame = SyntheticFrame::street(width, height, DVec3::ZERO, Projection::Standard);
    c
}

/// The light at the camera position.
fn camera_at_light(tier: FogTier) -> FogCase {
    let mut c = street(4);
    let cam = c.frame.view.camera_position.as_vec3();
    c.lights[0] = FogLight::STREET_LIGHT.at(cam);
    with_tier(c, tier)
}

/// Every pixel's fragment at the camera: near plane 1e-30 and depth 0, so (p1 − p0)² underflows
/// to 0 in f32.
fn fragment_at_camera(tier: FogTier) -> FogCase {
    let mut c = street(4);
    let v = &mut c.frame.view;
    let aspect = CASE_WIDTH as f32 / CASE_HEIGHT as f32;
    v.clip_from_view = glam::camera::rh::proj::directx::perspective(
        std::f32::consts::FRAC_PI_3,
        aspect,
        1e-30,
        300.0,
    );
    c.frame.depth.iter_mut().for_each(|d| *d = 0.0);
    with_tier(c, tier)
}

fn light_behind_camera(tier: FogTier) -> FogCase {
    let mut c = street(1);
    // the camera looks towards -z; a strong light 3 units behind it
    c.lights = vec![FogLight {
        position: Vec3::new(0.0, 2.0, 13.0),
        color: Vec3::splat(4.0),
        attenuation: Attenuation::THICK,
    }];
    with_tier(c, tier)
}

fn light_behind_occluder(tier: FogTier) -> FogCase {
    let mut c = street(1);
    // behind the small box at x 0.5..1.5, z -7..-6
    c.lights = vec![FogLight {
        position: Vec3::new(1.0, 0.6, -8.5),
        color: Vec3::splat(4.0),
        attenuation: Attenuation::CORONA,
    }];
    with_tier(c, tier)
}

fn sky(tier: FogTier, projection: Projection) -> FogCase {
    let mut c = street(4);
    c.frame = SyntheticFrame::street(CASE_WIDTH, CASE_HEIGHT, DVec3::ZERO, projection);
    with_tier(c, tier)
}

fn attenuation(tier: FogTier, a: Attenuation, at_camera: bool) -> FogCase {
    let mut c = street(4);
    for l in &mut c.lights {
        l.attenuation = a;
    }
    if at_camera {
        c.lights[0].position = c.frame.view.camera_position.as_vec3();
    }
    with_tier(c, tier)
}

fn huge_world(tier: FogTier) -> FogCase {
    let origin = DVec3::new(1e6, 0.0, -1e6);
    let mut c = street(4);
    c.lights = street_lights(4, origin);
    c.frame = SyntheticFrame::street(CASE_WIDTH, CASE_HEIGHT, origin, Projection::Standard);
    with_tier(c, tier)
}

fn nan_color(tier: FogTier) -> FogCase {
    let mut c = street(4);
    for (i, p) in c.frame.color.iter_mut().enumerate() {
        match i % 5 {
            0 => *p = [f32::NAN; 4],
            1 => p[0] = f32::INFINITY,
            2 => p[1] = f32::NEG_INFINITY,
            3 => p[2] = 1e30,
            _ => {}
        }
    }
    with_tier(c, tier)
}

fn stiff_extinction() -> FogCase {
    let mut c = with_tier(
        attenuation(FogTier::Marched, Attenuation { c: 1e-6, q: 1e-3 }, true),
        FogTier::Marched,
    );
    c.fog.density = 1000.0;
    c.fog.contrast = 1000.0;
    c
}

/// `build` at [`MarchResolution::Half`].
fn half(mut c: FogCase) -> FogCase {
    c.fog.march_resolution = MarchResolution::Half;
    c
}

/// Agreement tolerance of the GPU (f32) against f64: relative 1e-3 plus 1e-5 absolute.
const ABS: f64 = 1e-5;
const REL: f64 = 1e-3;

/// Agreement tolerance of the half-resolution cases against the f64 model of the same
/// algorithm: relative 2e-3 plus 1e-5 absolute. The half-resolution samples are stored as f16
/// (S and T each rounded by up to half an f16 ulp, 4.9e-4 relative) on top of the f32 march
/// (measured up to 2.5e-4 relative on the street).
const REL_HALF: f64 = 2e-3;

macro_rules! gpu_case_half {
    ($name:expr, $build:expr) => {
        StabilityCase {
            effect: "fog",
            name: $name,
            run: |ctx| judge_case(ctx, &$build, ABS, REL_HALF),
        }
    };
}

macro_rules! gpu_case {
    ($name:expr, $build:expr) => {
        StabilityCase {
            effect: "fog",
            name: $name,
            run: |ctx| judge_case(ctx, &$build, ABS, REL),
        }
    };
}

/// Every fog case, one per item of the list (per tier where the tiers differ).
pub fn cases() -> Vec<StabilityCase> {
    use FogTier::{Classic as C, Integrated as I, Marched as M};
    vec![
        gpu_case!("classic_camera_at_light", camera_at_light(C)),
        gpu_case!("integrated_camera_at_light", camera_at_light(I)),
        gpu_case!("marched_camera_at_light", camera_at_light(M)),
        gpu_case!("classic_fragment_at_camera", fragment_at_camera(C)),
        gpu_case!("integrated_fragment_at_camera", fragment_at_camera(I)),
        gpu_case!("marched_fragment_at_camera", fragment_at_camera(M)),
        gpu_case!("classic_light_behind_camera", light_behind_camera(C)),
        gpu_case!("integrated_light_behind_camera", light_behind_camera(I)),
        gpu_case!("classic_light_behind_occluder", light_behind_occluder(C)),
        gpu_case!("integrated_light_behind_occluder", light_behind_occluder(I)),
        gpu_case!("classic_sky_far_plane", sky(C, Projection::Standard)),
        gpu_case!("integrated_sky_far_plane", sky(I, Projection::Standard)),
        gpu_case!(
            "classic_sky_reverse_infinite",
            sky(C, Projection::ReverseInfinite)
        ),
        gpu_case!(
            "integrated_sky_reverse_infinite",
            sky(I, Projection::ReverseInfinite)
        ),
        gpu_case!(
            "marched_sky_reverse_infinite",
            sky(M, Projection::ReverseInfinite)
        ),
        gpu_case!(
            "classic_c_min_at_light",
            attenuation(C, Attenuation { c: 1e-6, q: 1.0 }, true)
        ),
        gpu_case!(
            "integrated_c_min_at_light",
            attenuation(I, Attenuation { c: 1e-6, q: 1.0 }, true)
        ),
        gpu_case!(
            "marched_c_min_at_light",
            attenuation(M, Attenuation { c: 1e-6, q: 1.0 }, true)
        ),
        StabilityCase {
            effect: "fog",
            name: "c_zero_rejected",
            run: |_| Ok(rejects(Attenuation { c: 0.0, q: 1.0 }.validate(), "c = 0")),
        },
        gpu_case!(
            "classic_q_zero",
            attenuation(C, Attenuation { c: 2.0, q: 0.0 }, false)
        ),
        gpu_case!(
            "integrated_q_zero",
            attenuation(I, Attenuation { c: 2.0, q: 0.0 }, false)
        ),
        gpu_case!(
            "classic_q_1e8",
            attenuation(C, Attenuation { c: 2.0, q: 1e8 }, false)
        ),
        gpu_case!(
            "integrated_q_1e8",
            attenuation(I, Attenuation { c: 2.0, q: 1e8 }, false)
        ),
        gpu_case!(
            "marched_q_1e8",
            attenuation(M, Attenuation { c: 2.0, q: 1e8 }, false)
        ),
        gpu_case!(
            "classic_c_1e8",
            attenuation(C, Attenuation { c: 1e8, q: 0.5 }, true)
        ),
        gpu_case!(
            "integrated_c_1e8",
            attenuation(I, Attenuation { c: 1e8, q: 0.5 }, true)
        ),
        gpu_case!("classic_zero_lights", with_tier(street(0), C)),
        gpu_case!("integrated_zero_lights", with_tier(street(0), I)),
        gpu_case!("marched_zero_lights", with_tier(street(0), M)),
        gpu_case!("classic_256_lights", with_tier(street(256), C)),
        gpu_case!("integrated_256_lights", with_tier(street(256), I)),
        StabilityCase {
            effect: "fog",
            name: "lights_1025_rejected",
            run: |_| {
                let lights = vec![FogLight::default(); sfumato::effects::fog::MAX_LIGHTS + 1];
                Ok(rejects(
                    FogNode::new(Fog::INTEGRATED, &lights, None).map(|_| ()),
                    "1025 lights",
                ))
            },
        },
        gpu_case!("classic_huge_world_1e6", huge_world(C)),
        gpu_case!("integrated_huge_world_1e6", huge_world(I)),
        gpu_case!("marched_huge_world_1e6", huge_world(M)),
        gpu_case!("classic_nan_inf_input", nan_color(C)),
        gpu_case!("integrated_nan_inf_input", nan_color(I)),
        gpu_case!("marched_nan_inf_input", nan_color(M)),
        gpu_case!("marched_stiff_extinction", stiff_extinction()),
        gpu_case!("marched_huge_time_1e12s", {
            let mut c = with_tier(street(4), M);
            c.frame.view.time = 1e12;
            c.fog.noise_scroll = Vec3::new(0.37, -0.11, 0.05);
            c
        }),
        gpu_case_half!("marched_half_camera_at_light", half(camera_at_light(M))),
        gpu_case_half!(
            "marched_half_fragment_at_camera",
            half(fragment_at_camera(M))
        ),
        gpu_case_half!(
            "marched_half_light_behind_occluder",
            half(light_behind_occluder(M))
        ),
        gpu_case_half!(
            "marched_half_sky_far_plane",
            half(sky(M, Projection::Standard))
        ),
        gpu_case_half!(
            "marched_half_sky_reverse_infinite",
            half(sky(M, Projection::ReverseInfinite))
        ),
        gpu_case_half!(
            "marched_half_c_min_at_light",
            half(attenuation(M, Attenuation { c: 1e-6, q: 1.0 }, true))
        ),
        gpu_case_half!(
            "marched_half_q_zero",
            half(attenuation(M, Attenuation { c: 2.0, q: 0.0 }, false))
        ),
        gpu_case_half!(
            "marched_half_q_1e8",
            half(attenuation(M, Attenuation { c: 2.0, q: 1e8 }, false))
        ),
        gpu_case_half!("marched_half_zero_lights", with_half(street(0))),
        gpu_case_half!("marched_half_one_light", with_half(street(1))),
        gpu_case_half!("marched_half_256_lights", with_half(street(256))),
        gpu_case_half!("marched_half_huge_world_1e6", half(huge_world(M))),
        gpu_case_half!("marched_half_nan_inf_input", half(nan_color(M))),
        gpu_case_half!("marched_half_stiff_extinction", half(stiff_extinction())),
        gpu_case!("marched_3_lights", with_tier(street(3), M)),
        gpu_case!("marched_6_lights", with_tier(street(6), M)),
        gpu_case!("marched_8_lights", with_tier(street(8), M)),
        gpu_case!("marched_9_lights", with_tier(street(9), M)),
        gpu_case_half!("marched_half_6_lights", with_half(street(6))),
        gpu_case!("classic_size_1x1", sized(C, 1, 1, 4)),
        gpu_case!("classic_size_1x37", sized(C, 1, 37, 4)),
        gpu_case!("classic_size_37x1", sized(C, 37, 1, 4)),
        gpu_case!("classic_size_63x47", sized(C, 63, 47, 4)),
        gpu_case!("integrated_size_1x1", sized(I, 1, 1, 4)),
        gpu_case!("integrated_size_1x37", sized(I, 1, 37, 4)),
        gpu_case!("integrated_size_37x1", sized(I, 37, 1, 4)),
        gpu_case!("integrated_size_63x47", sized(I, 63, 47, 4)),
        gpu_case!("classic_size_63x47_9_lights", sized(C, 63, 47, 9)),
        gpu_case!("integrated_size_63x47_9_lights", sized(I, 63, 47, 9)),
        gpu_case_half!("marched_half_size_1x1", half_sized(1, 1)),
        gpu_case_half!("marched_half_size_1x37", half_sized(1, 37)),
        gpu_case_half!("marched_half_size_37x1", half_sized(37, 1)),
        gpu_case_half!("marched_half_size_63x47", half_sized(63, 47)),
        StabilityCase {
            effect: "fog",
            name: "marched_half_size_1919x1079",
            run: |ctx| {
                let mut c = half_sized(1919, 1079);
                c.fog.steps = 4;
                judge_finite(ctx, &c)
            },
        },
        StabilityCase {
            effect: "fog",
            name: "nan_density_rejected",
            run: |_| {
                let f = Fog {
                    density: f32::NAN,
                    ..Fog::INTEGRATED
                };
                Ok(rejects(f.validate(), "NaN density"))
            },
        },
        StabilityCase {
            effect: "fog",
            name: "steps_0_rejected",
            run: |_| {
                let f = Fog {
                    steps: 0,
                    ..Fog::MARCHED
                };
                Ok(rejects(f.validate(), "0 steps"))
            },
        },
        StabilityCase {
            effect: "fog",
            name: "nan_light_position_rejected",
            run: |_| {
                let l = FogLight::STREET_LIGHT.at(Vec3::new(f32::NAN, 0.0, 0.0));
                Ok(rejects(l.validate(), "NaN light position"))
            },
        },
    ]
}
