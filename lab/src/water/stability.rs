//! The water's stiff and extreme cases: each renders a small synthetic frame (48×32,
//! [`super::frame::WaterFrame`]) on the GPU into `Rgba32Float` through both color paths (in
//! place and copy; the bits must agree) and judges NaN/Inf, the documented bound and — for
//! Classic, with ALU noise — the agreement with the f64 reference; or checks that invalid
//! parameters are rejected with a typed error before any GPU work.
//!
//! Bounds: Classic is a convex blend of the water colour and the environment (the constant sky
//! colour here), so it is bounded by the largest of those and the host colour (+0.1 %). Ocean
//! adds to a convex blend of host, deep, shallow and sky colours the crest tint and the glint
//! (≤ the sun colour), then blends with the foam colour: bounded by the sum of those maxima.
//!
//! Agreement (Classic): `|gpu − f64| ≤ 1e-3` (outputs are O(1); on lavapipe the sea frame
//! agrees to 4.6e-6 at every pixel: f32 rays and ALU noise against f64), except on at
//! most 2 % of the pixels: silhouettes (plane edges, the pillar, the horizon) where f32 and
//! f64 disagree on hit or miss, and the few pixels whose noise normal is steep enough to
//! amplify the rounding.

use glam::{DVec3, Vec2, Vec3};

use super::frame::{render, Scenery, WaterFrame, SKY};
use super::reference;
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::metrics::scan;
use crate::harness::stability::{CaseOutcome, StabilityCase};
use sfumato::effects::water::{Water, WaterNode, WaterPlane, WaterTier};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;
use sfumato::EffectNode;

/// Width of the case frames.
pub const CASE_WIDTH: u32 = 48;
/// Height of the case frames.
pub const CASE_HEIGHT: u32 = 32;
/// Largest fraction of pixels that may exceed the Classic agreement tolerance.
pub const SILHOUETTE_FRACTION: f64 = 0.02;
/// The Classic agreement tolerance (absolute).
pub const CLASSIC_TOLERANCE: f64 = 1e-3;

/// One case: settings, planes, frame.
#[derive(Clone, Debug)]
pub struct WaterCase {
    /// Settings.
    pub water: Water,
    /// Planes.
    pub planes: Vec<WaterPlane>,
    /// Host frame.
    pub frame: WaterFrame,
}

/// The case of most tests: the sea frame, one 200 × 200 plane at height 0.
pub fn sea_case(water: Water, w: u32, h: u32) -> WaterCase {
    WaterCase {
        water,
        planes: vec![WaterPlane::new(Vec3::ZERO, Vec2::splat(200.0))],
        frame: WaterFrame::sea(w, h),
    }
}

/// Classic with ALU noise (the exact noise the reference evaluates).
pub fn classic_alu() -> Water {
    Water {
        noise_source: NoiseSource::Alu,
        ..Water::CLASSIC
    }
}

/// Renders `case` into `Rgba32Float` (`in_place`: the color bound `read_write` where allowed).
///
/// # Errors
/// Parameter, node and device errors.
pub fn render_case(
    ctx: &HeadlessContext,
    case: &WaterCase,
    in_place: bool,
) -> Result<Vec<[f32; 4]>> {
    let mut composer = ShaderComposer::new()?;
    let vol = match case.water.volume_request() {
        Some(d) => Some(std::sync::Arc::new(sfumato::noise::NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            &mut composer,
            d,
        )?)),
        None => None,
    };
    let mut node = WaterNode::new(case.water, &case.planes, vol)?;
    render(
        ctx,
        &mut composer,
        &mut node,
        &case.frame,
        wgpu::TextureFormat::Rgba32Float,
        in_place,
        None,
    )
}

/// The f64 reference of a Classic case (constant sky environment).
pub fn classic_reference(case: &WaterCase) -> Vec<[f64; 4]> {
    let sky = case.water.sky_color.as_dvec3().to_array();
    reference::classic_image(&case.water, &case.planes, &case.frame, &|_| sky)
}

/// Pixels where `|gpu − ref| > tol` in any colour channel, and the worst such pixel.
pub fn exceeding(out: &[[f32; 4]], r: &[[f64; 4]], tol: f64) -> (usize, Option<String>) {
    let mut n = 0;
    let mut worst: Option<(f64, usize, usize)> = None;
    for (i, (o, r)) in out.iter().zip(r).enumerate() {
        let mut bad = false;
        for c in 0..3 {
            let e = (f64::from(o[c]) - r[c]).abs();
            if e.is_nan() || e > tol {
                bad = true;
                if worst.is_none_or(|w| e > w.0) {
                    worst = Some((e, i, c));
                }
            }
        }
        n += usize::from(bad);
    }
    (
        n,
        worst.map(|(e, i, c)| format!("pixel {i} channel {c}: |gpu - f64| = {e}")),
    )
}

/// The documented bound of `case`'s output (module docs).
pub fn bound(case: &WaterCase) -> f64 {
    let host = case
        .frame
        .color
        .iter()
        .flat_map(|p| p[..3].iter().map(|v| f64::from(*v)))
        .fold(0.0, f64::max);
    let m = |v: Vec3| f64::from(v.max_element());
    let w = &case.water;
    let convex = host.max(m(w.water_color)).max(m(w.sky_color));
    let b = match w.tier {
        WaterTier::Classic => convex,
        WaterTier::Ocean => {
            convex.max(m(w.shallow_color))
                + m(w.subsurface_color)
                + m(w.sun_color)
                + m(w.foam.color)
        }
    };
    b * 1.001 + 1e-6
}

/// Renders `case` through both paths and judges it (Classic also against the reference).
///
/// # Errors
/// Node and device errors.
pub fn judge(ctx: &HeadlessContext, case: &WaterCase) -> Result<CaseOutcome> {
    let out = render_case(ctx, case, true)?;
    let copy = render_case_path_bits(ctx, case, &out)?;
    let mut d = copy;
    if d.is_none() && case.water.tier == WaterTier::Classic {
        let r = classic_reference(case);
        let (n, worst) = exceeding(&out, &r, CLASSIC_TOLERANCE);
        if n as f64 > SILHOUETTE_FRACTION * out.len() as f64 {
            d = Some(format!(
                "{n} pixels disagree; worst {}",
                worst.unwrap_or_default()
            ));
        }
    }
    let all = scan(&out, 4);
    if d.is_none() && all.min_value < 0.0 {
        d = Some(format!("min {} below 0", all.min_value));
    }
    let s = scan(&out, 3);
    Ok(CaseOutcome::judge(
        all.nan_count,
        all.inf_count,
        s.max_value,
        bound(case),
        d,
    ))
}

/// Renders through the copy path and reports the first pixel differing from `out`.
fn render_case_path_bits(
    ctx: &HeadlessContext,
    case: &WaterCase,
    out: &[[f32; 4]],
) -> Result<Option<String>> {
    let copy = render_case(ctx, case, false)?;
    Ok(out
        .iter()
        .zip(&copy)
        .position(|(p, q)| (0..4).any(|c| p[c].to_bits() != q[c].to_bits()))
        .map(|i| format!("in-place and copy paths differ at pixel {i}")))
}

fn rejects(check: sfumato::Result<()>, what: &str) -> CaseOutcome {
    match check {
        Err(e) => CaseOutcome::rejected(e.kind(), 1.0),
        Ok(()) => CaseOutcome::judge(0, 0, 0.0, 1.0, Some(format!("{what} accepted"))),
    }
}

fn with(water: Water, f: impl FnOnce(&mut WaterCase)) -> WaterCase {
    let mut c = sea_case(water, CASE_WIDTH, CASE_HEIGHT);
    f(&mut c);
    c
}

fn camera(c: &mut WaterCase, eye: DVec3, target: DVec3, scenery: Scenery) {
    c.frame = WaterFrame::new(
        CASE_WIDTH,
        CASE_HEIGHT,
        eye,
        target,
        std::f32::consts::FRAC_PI_3,
        scenery,
    );
}

const OPEN: Scenery = Scenery {
    floor: None,
    pillar: None,
    reverse_z: true,
};

/// A case by name (the list of [`cases`]).
pub fn case(name: &str) -> Option<WaterCase> {
    let ocean = Water {
        cascades: 2,
        fft_size: 32,
        ..Water::CALM_SEA
    };
    let classic = classic_alu();
    Some(match name {
        "classic_sea" => with(classic, |_| {}),
        "classic_grazing_view" => with(classic, |c| {
            camera(
                c,
                DVec3::new(0.0, 0.02, 0.0),
                DVec3::new(0.0, 0.02, -100.0),
                OPEN,
            )
        }),
        "classic_camera_under_surface" => with(classic, |c| {
            camera(
                c,
                DVec3::new(0.0, -2.0, 0.0),
                DVec3::new(0.0, 1.0, -20.0),
                OPEN,
            )
        }),
        "classic_normal_scale_1e3" => with(
            Water {
                normal_scale: 1e3,
                ..classic
            },
            |_| {},
        ),
        "classic_f_0" => with(Water { f: 0.0, ..classic }, |_| {}),
        "classic_f_1e6" => with(Water { f: 1e6, ..classic }, |_| {}),
        "classic_b_minus_1e3" => with(Water { b: -1e3, ..classic }, |_| {}),
        "classic_b_plus_1e3" => with(Water { b: 1e3, ..classic }, |_| {}),
        "classic_plane_1e5_wide_close_by" => with(classic, |c| {
            let eye = DVec3::new(3.0e4, 1.0, 2.0e4);
            camera(c, eye, eye + DVec3::new(0.0, -0.5, -10.0), OPEN);
            c.planes = vec![WaterPlane::new(Vec3::ZERO, Vec2::splat(1e5))];
        }),
        "classic_time_1e7" => with(classic, |c| c.frame.view.time = 1e7),
        "classic_water_at_camera_height" => with(classic, |c| {
            c.planes = vec![WaterPlane::new(
                Vec3::new(0.0, 3.0, 0.0),
                Vec2::splat(200.0),
            )];
        }),
        "ocean_sea" => with(ocean, |_| {}),
        "ocean_wind_0" => with(
            Water {
                wind_speed: 0.0,
                ..ocean
            },
            |_| {},
        ),
        "ocean_wind_60" => with(
            Water {
                wind_speed: 60.0,
                ..ocean
            },
            |_| {},
        ),
        "ocean_time_1e7" => with(ocean, |c| c.frame.view.time = 1e7),
        "ocean_camera_under_surface" => with(ocean, |c| {
            camera(
                c,
                DVec3::new(0.0, -2.0, 0.0),
                DVec3::new(0.0, 1.0, -20.0),
                OPEN,
            )
        }),
        "ocean_grazing_view" => with(ocean, |c| {
            camera(
                c,
                DVec3::new(0.0, 0.02, 0.0),
                DVec3::new(0.0, 0.02, -100.0),
                OPEN,
            )
        }),
        "ocean_foam_jacobian_far_below_zero" => with(
            Water {
                wind_speed: 40.0,
                choppiness: 10.0,
                foam: sfumato::effects::water::Foam {
                    amount: 1e3,
                    threshold: 10.0,
                    ..Default::default()
                },
                ..ocean
            },
            |_| {},
        ),
        "ocean_normal_scale_1e4" => with(
            Water {
                normal_scale: 1e4,
                ..ocean
            },
            |_| {},
        ),
        "ocean_plane_1e5_wide_close_by" => with(ocean, |c| {
            let eye = DVec3::new(3.0e4, 1.0, 2.0e4);
            camera(c, eye, eye + DVec3::new(0.0, -0.5, -10.0), OPEN);
            c.planes = vec![WaterPlane::new(Vec3::ZERO, Vec2::splat(1e5))];
        }),
        _ => return None,
    })
}

/// Names of the rendered cases.
pub const CASES: &[&str] = &[
    "classic_sea",
    "classic_grazing_view",
    "classic_camera_under_surface",
    "classic_normal_scale_1e3",
    "classic_f_0",
    "classic_f_1e6",
    "classic_b_minus_1e3",
    "classic_b_plus_1e3",
    "classic_plane_1e5_wide_close_by",
    "classic_time_1e7",
    "classic_water_at_camera_height",
    "ocean_sea",
    "ocean_wind_0",
    "ocean_wind_60",
    "ocean_time_1e7",
    "ocean_camera_under_surface",
    "ocean_grazing_view",
    "ocean_foam_jacobian_far_below_zero",
    "ocean_normal_scale_1e4",
    "ocean_plane_1e5_wide_close_by",
];

/// No water in view (the plane behind the camera): nothing is recorded, the frame is
/// untouched.
fn no_water(ctx: &HeadlessContext) -> Result<CaseOutcome> {
    let mut c = sea_case(Water::CALM_SEA, CASE_WIDTH, CASE_HEIGHT);
    c.planes = vec![WaterPlane::new(
        Vec3::new(0.0, 0.0, 500.0),
        Vec2::splat(10.0),
    )];
    let mut composer = ShaderComposer::new()?;
    let mut node = WaterNode::new(c.water, &c.planes, None)?;
    let out = render(
        ctx,
        &mut composer,
        &mut node,
        &c.frame,
        wgpu::TextureFormat::Rgba32Float,
        true,
        None,
    )?;
    let st = node.stats();
    let d = if st.passes_per_frame != 0 || st.pipelines != 0 || st.gpu_bytes != 0 {
        Some(format!("recorded or created something: {st:?}"))
    } else {
        out.iter()
            .zip(&c.frame.color)
            .position(|(a, b)| a != b)
            .map(|i| format!("pixel {i} changed"))
    };
    let s = scan(&out, 3);
    Ok(CaseOutcome::judge(
        s.nan_count,
        s.inf_count,
        s.max_value,
        f64::from(SKY[2]) + 1.0,
        d,
    ))
}

/// Every stiff case of the water effect.
pub fn cases() -> Vec<StabilityCase> {
    macro_rules! rendered {
        ($($name:literal),*) => {
            vec![$(StabilityCase {
                effect: "water",
                name: $name,
                run: |ctx| match case($name) {
                    Some(c) => judge(ctx, &c),
                    None => Ok(CaseOutcome::judge(0, 0, 0.0, 1.0, Some("no such case".into()))),
                },
            }),*]
        };
    }
    let mut v = rendered!(
        "classic_sea",
        "classic_grazing_view",
        "classic_camera_under_surface",
        "classic_normal_scale_1e3",
        "classic_f_0",
        "classic_f_1e6",
        "classic_b_minus_1e3",
        "classic_b_plus_1e3",
        "classic_plane_1e5_wide_close_by",
        "classic_time_1e7",
        "classic_water_at_camera_height",
        "ocean_sea",
        "ocean_wind_0",
        "ocean_wind_60",
        "ocean_time_1e7",
        "ocean_camera_under_surface",
        "ocean_grazing_view",
        "ocean_foam_jacobian_far_below_zero",
        "ocean_normal_scale_1e4",
        "ocean_plane_1e5_wide_close_by"
    );
    v.push(StabilityCase {
        effect: "water",
        name: "no_water_pixels_records_nothing",
        run: no_water,
    });
    type Run = fn(&HeadlessContext) -> Result<CaseOutcome>;
    let invalid: [(&'static str, Run); 6] = [
        ("invalid_fft_size_100", |_| {
            let w = Water {
                fft_size: 100,
                ..Water::CALM_SEA
            };
            Ok(rejects(w.validate(), "fft_size 100"))
        }),
        ("invalid_cascades_4", |_| {
            let w = Water {
                cascades: 4,
                ..Water::CALM_SEA
            };
            Ok(rejects(w.validate(), "4 cascades"))
        }),
        ("invalid_b_nan", |_| {
            let w = Water {
                b: f32::NAN,
                ..Water::CLASSIC
            };
            Ok(rejects(w.validate(), "b = NaN"))
        }),
        ("invalid_wind_101", |_| {
            let w = Water {
                wind_speed: 101.0,
                ..Water::CALM_SEA
            };
            Ok(rejects(w.validate(), "wind 101 m/s"))
        }),
        ("invalid_wind_direction_zero", |_| {
            let w = Water {
                wind_direction: Vec2::ZERO,
                ..Water::CALM_SEA
            };
            Ok(rejects(w.validate(), "a zero wind direction"))
        }),
        ("invalid_17_planes", |_| {
            let planes = [WaterPlane::DEFAULT; 17];
            Ok(rejects(
                sfumato::effects::water::validate_planes(&planes),
                "17 planes",
            ))
        }),
    ];
    for (name, run) in invalid {
        v.push(StabilityCase {
            effect: "water",
            name,
            run,
        });
    }
    v
}
