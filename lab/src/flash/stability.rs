//! Stiff and extreme cases of the electric flash (issue list): each renders on the GPU with ALU
//! noise at 32×24 and must be finite, within the documented bound (module docs of
//! `sfumato::effects::flash`: Classic `rgb·(1 + ambient)` per beam, Bolt
//! `rgb·(bolts·(5 + 2·branches) + ambient)`) and agree with the f64 reference
//! ([`super::reference`]) to a relative RMSE of [`AGREE_REL_RMSE`]; or be a typed error.

use glam::Vec3;
use sfumato::effects::flash::{Flash, FlashBeam, FlashTier, MAX_BEAMS};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;

use super::reference::{self, Frame};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::metrics::compare;
use crate::harness::stability::{CaseOutcome, StabilityCase};

/// Agreement bound (relative RMSE against the f64 reference): 10× the tier tests' 1e-4, for
/// cases whose geometry is ill-conditioned (grazing rays, far beams). Where the reference is
/// black, the absolute RMSE must stay under it instead.
pub const AGREE_REL_RMSE: f64 = 1e-3;

const W: u32 = 32;
const H: u32 = 24;

/// The output bound of `p` over `beams`.
pub fn bound(p: &Flash, beams: &[FlashBeam]) -> f64 {
    let per = match p.tier {
        FlashTier::Classic => 1.0 + f64::from(p.ambient),
        FlashTier::Bolt => {
            f64::from(p.bolts) * (5.0 + 2.0 * f64::from(p.branches)) + f64::from(p.ambient)
        }
    };
    let sum: f64 = beams
        .iter()
        .map(|b| f64::from((b.tint * p.color * p.intensity).max_element()) * per)
        .sum();
    sum.min(65504.0)
}

/// Renders `beams` with `p` (ALU noise) over `frame` and judges it against the reference.
///
/// # Errors
/// Node, device and readback errors (typed validation errors come back as rejections).
pub fn run_case(
    ctx: &HeadlessContext,
    p: Flash,
    beams: &[FlashBeam],
    frame: &Frame,
) -> Result<CaseOutcome> {
    run_case_cut(ctx, p, beams, frame, 0.0, AGREE_REL_RMSE)
}

/// [`run_case`], where a pixel within `cut` of a ribbon end (|x| = 1 ± cut) may fall on either
/// side of it: its error is the smaller against the references with ends at 1 − cut and 1 + cut;
/// `agree` is the relative RMSE bound.
///
/// # Errors
/// As [`run_case`].
pub fn run_case_cut(
    ctx: &HeadlessContext,
    p: Flash,
    beams: &[FlashBeam],
    frame: &Frame,
    cut: f64,
    agree: f64,
) -> Result<CaseOutcome> {
    let p = Flash {
        noise: NoiseSource::Alu,
        ..p
    };
    let bound = bound(&p, beams);
    let mut c = ShaderComposer::new()?;
    let out = match super::render(ctx, &mut c, p, beams, frame, None) {
        Ok(o) => o,
        Err(crate::Error::Sfumato(e)) => return Ok(CaseOutcome::rejected(e.kind(), bound)),
        Err(e) => return Err(e),
    };
    let inner = reference::image_within(&p, beams, frame, 1.0 - cut);
    let outer = reference::image_within(&p, beams, frame, 1.0 + cut);
    let r: Vec<[f64; 4]> = out
        .iter()
        .zip(inner.iter().zip(&outer))
        .map(|(o, (a, b))| {
            let e = |r: &[f64; 4]| (0..3).map(|k| (f64::from(o[k]) - r[k]).abs()).sum::<f64>();
            if e(a) <= e(b) {
                *a
            } else {
                *b
            }
        })
        .collect();
    let m = compare(&out, &r, frame.width, 3);
    let off =
        (m.rel_rmse > agree).then(|| format!("rel RMSE {} against the f64 reference", m.rel_rmse));
    Ok(CaseOutcome::judge(
        m.nan_count,
        m.inf_count,
        m.max_value,
        bound,
        off,
    ))
}

fn frame() -> Frame {
    Frame::new(W, H, false, false)
}

fn beam(a: Vec3, b: Vec3) -> FlashBeam {
    FlashBeam::new(a, b)
}

fn case(name: &'static str, run: fn(&HeadlessContext) -> Result<CaseOutcome>) -> StabilityCase {
    StabilityCase {
        effect: "flash",
        name,
        run,
    }
}

/// A beam from the camera's own position (0, 0.3, 4) to `far`.
fn from_camera(far: Vec3) -> FlashBeam {
    beam(Vec3::new(0.0, 0.3, 4.0), far)
}

/// Every stiff case of the flash.
pub fn cases() -> Vec<StabilityCase> {
    vec![
        case("coincident_endpoints", |ctx| {
            run_case(
                ctx,
                Flash::ARC,
                &[beam(Vec3::ONE * 0.2, Vec3::ONE * 0.2)],
                &frame(),
            )
        }),
        case("view_parallel_to_segment", |ctx| {
            // the beam lies on the camera's line of sight through the origin: seen end-on
            let d = Vec3::new(0.0, -0.3, -4.0).normalize();
            let b = beam(
                Vec3::new(0.0, 0.3, 4.0) + d,
                Vec3::new(0.0, 0.3, 4.0) + 6.0 * d,
            );
            run_case(ctx, Flash::ARC, &[b, reference::beams()[0]], &frame())
        }),
        case("camera_on_the_beam", |ctx| {
            let b = beam(Vec3::new(0.0, 0.3, 6.0), Vec3::new(0.0, 0.3, -3.0));
            let c = from_camera(Vec3::new(1.0, -0.5, 0.0));
            run_case(ctx, Flash::ARC, &[b, c], &frame())
        }),
        case("one_endpoint_behind_the_camera", |ctx| {
            let b = beam(Vec3::new(0.3, -0.2, 0.0), Vec3::new(0.3, 0.1, 12.0));
            run_case(ctx, Flash::TESLA_COIL, &[b], &frame())
        }),
        case("both_endpoints_behind_the_camera", |ctx| {
            let b = beam(Vec3::new(-1.0, 0.0, 5.0), Vec3::new(1.0, 0.0, 7.0));
            run_case(ctx, Flash::ARC, &[b, reference::beams()[1]], &frame())
        }),
        case("falloff_zero", |ctx| {
            let p = Flash {
                falloff: 0.0,
                ..Flash::CLASSIC
            };
            run_case(ctx, p, &reference::beams(), &frame())
        }),
        case("falloff_huge_1e4", |ctx| {
            let p = Flash {
                falloff: 1e4,
                ..Flash::CLASSIC
            };
            run_case(ctx, p, &reference::beams(), &frame())
        }),
        case("negative_glow_base_y_minus_b_over_1", |ctx| {
            // falloff 3: 1 − |y − b|³ < 0 wherever |y − b| > 1 (the ribbon's far side from a
            // beam pushed to one edge by a noise scale of 40); clamped, never NaN
            let p = Flash {
                falloff: 3.0,
                noise_scale: 40.0,
                ..Flash::CLASSIC
            };
            run_case(ctx, p, &reference::beams(), &frame())
        }),
        case("x_exactly_plus_minus_1", |ctx| {
            // endpoints on the rays of pixel centres, so pixels sample x = ±1 up to rounding
            let f = frame();
            let (o, r) = reference::ray(&f.view, 8, 12);
            let (o2, r2) = reference::ray(&f.view, 24, 12);
            let cam = f.view.camera_position;
            let a = (cam + o + r * 4.0).as_vec3();
            let b = (cam + o2 + r2 * 4.0).as_vec3();
            // f32 endpoints and rays land within 1e-5 of the cut: either side is accepted. At the
            // ends the bow pins b = 0, so the pixels on the axis see d = |y| ≈ 0 where the
            // seed's d^g (g = 0.25) has an infinite slope: since |a^g − b^g| ≤ |a − b|^g, a y
            // error δ ≈ 1e-6 (f32 rounding of 4-unit distances over a 0.25 width) moves the
            // glow by ≤ 2δ^g ≈ 0.063 of its peak there. lavapipe: rel RMSE 0.0098; bound 0.05.
            run_case_cut(ctx, Flash::CLASSIC, &[beam(a, b)], &f, 1e-5, 0.05)
        }),
        case("time_1e7_s", |ctx| {
            let mut f = frame();
            f.view.time = 1e7 + 0.123;
            run_case(ctx, Flash::TESLA_COIL, &reference::beams(), &f)
        }),
        case("beams_10000_rejected", |ctx| {
            let beams = vec![reference::beams()[0]; 10_000];
            debug_assert!(beams.len() > MAX_BEAMS);
            run_case(ctx, Flash::ARC, &beams, &frame())
        }),
        case("beam_1e5_units_long", |ctx| {
            let b = FlashBeam {
                width: 0.3,
                ..beam(Vec3::new(-5e4, -0.2, 0.0), Vec3::new(5e4, 0.2, 0.0))
            };
            run_case(ctx, Flash::STORM_BOLT, &[b], &frame())
        }),
        case("far_beam_1e6_from_origin", |ctx| {
            let mut f = frame();
            let shift = glam::DVec3::new(1e6, 0.0, -1e6);
            f.view.camera_position += shift;
            let s = shift.as_vec3();
            let b = beam(Vec3::new(-1.0, 0.0, 0.0) + s, Vec3::new(1.0, 0.0, 0.0) + s);
            run_case(ctx, Flash::ARC, &[b], &f)
        }),
    ]
}
