//! The sky's stiff and extreme cases (the list). Each renders a small frame on the GPU
//! and checks: no NaN/Inf, every value in \[0, 65504\] (the node's documented clamp), and
//! agreement with the f64 reference at a few pixels where it is cheap (Classic: every case;
//! Atmospheric: 3 pixels at [`STABILITY_QUALITY`], relative error of the pixel sum within
//! [`ATMOSPHERIC_TOLERANCE`] unless the absolute error is below 1e-3 of the sun's
//! illuminance: twilight). Invalid settings are typed errors before any GPU work.

use glam::{DVec3, Vec3};

use super::reference::{self, Quality};
use super::{camera, render, SkyFrame};
use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::metrics::scan;
use crate::harness::stability::{CaseOutcome, StabilityCase};
use sfumato::effects::sky::{Sky, SkyTier, Sun};
use sfumato::noise::NoiseSource;
use sfumato::shader::ShaderComposer;
use sfumato::View;

/// Reference quality of the atmospheric stability checks (cheap; its own error against the
/// test quality is far below [`ATMOSPHERIC_TOLERANCE`]).
pub const STABILITY_QUALITY: Quality = Quality {
    view_steps: 48,
    light_steps: 24,
    ms_dirs: 6,
    ms_steps: 12,
    ms_grid: 8,
};

/// Relative tolerance of the atmospheric agreement checks: the LUT tier's error on lavapipe
/// stays below 0.1 in the tests of `lab/tests/sky.rs`; stiff views (horizon, orbit, sun below)
/// are allowed 0.25.
pub const ATMOSPHERIC_TOLERANCE: f64 = 0.25;

/// The output bound: the node clamps every value to the f16 maximum.
pub const BOUND: f64 = 65504.0;

const W: u32 = 17;
const H: u32 = 17;

/// A case: settings and view; the reference is checked at 3 pixels.
struct Case {
    sky: Sky,
    view: View,
}

fn horizontal() -> View {
    // 17 rows: the middle row's centre is exactly at NDC y = 0, a horizontal ray
    camera(Vec3::new(0.0, 0.0, -1.0), 1.0, [W, H], false, 2.0)
}

fn looking(f: Vec3, height: f64) -> View {
    camera(f, 1.0, [W, H], true, height)
}

fn run(ctx: &HeadlessContext, case: Case) -> Result<CaseOutcome> {
    let mut c = ShaderComposer::new()?;
    let frame = SkyFrame::all_sky(case.view);
    let out = match render(ctx, &mut c, &case.sky, &frame, false) {
        Ok(r) => r.pixels,
        Err(crate::Error::Sfumato(e)) => return Ok(CaseOutcome::rejected(e.kind(), BOUND)),
        Err(e) => return Err(e),
    };
    let s = scan(&out, 3);
    let mut disagreement = (s.min_value < 0.0).then(|| format!("min {} < 0", s.min_value));
    let px = [(W / 2, H / 2), (1, 1), (W - 2, H - 2)];
    let r = reference::pixels(&case.sky, &case.view, &px, STABILITY_QUALITY);
    let (mut err, mut sum) = (0.0, 0.0);
    for (i, &(x, y)) in px.iter().enumerate() {
        let o = out[(y * W + x) as usize];
        for ch in 0..3 {
            err += (f64::from(o[ch]) - r[i][ch]).abs();
            sum += r[i][ch].abs();
        }
    }
    let tol = match case.sky.tier {
        // Classic: the same formula; 1e-3 of the value covers f32 noise evaluation
        SkyTier::Classic => 1e-3,
        SkyTier::Atmospheric => ATMOSPHERIC_TOLERANCE,
    };
    let rel = err / sum.max(1e-6);
    // below an absolute floor of 1e-3 of the sun's illuminance (twilight: the sun below the
    // horizon, where both the LUTs and the reference's Ψ_ms grid are coarse) only finiteness
    // and the bound are checked
    let floor = match case.sky.tier {
        SkyTier::Classic => 1e-4,
        SkyTier::Atmospheric => 1e-3 * f64::from(case.sky.sun.illuminance.max_element()),
    };
    if disagreement.is_none() && rel > tol && err > floor {
        disagreement = Some(format!(
            "relative error {rel:.4} > {tol} against the f64 sky"
        ));
    }
    Ok(CaseOutcome::judge(
        s.nan_count,
        s.inf_count,
        s.max_value,
        BOUND,
        disagreement,
    ))
}

fn rejected(sky: Sky) -> Result<CaseOutcome> {
    Ok(match sky.validate() {
        Err(e) => CaseOutcome::rejected(e.kind(), BOUND),
        Ok(()) => CaseOutcome::judge(0, 0, 0.0, BOUND, Some("accepted".into())),
    })
}

fn alu(sky: Sky) -> Sky {
    Sky {
        noise_source: NoiseSource::Alu,
        ..sky
    }
}

fn sun_at(elev_deg: f64) -> Sun {
    let e = elev_deg.to_radians();
    Sun {
        direction: DVec3::new(0.0, e.sin(), -e.cos()).as_vec3(),
        ..Sun::NOON
    }
}

macro_rules! case {
    ($name:expr, $body:expr) => {
        StabilityCase {
            effect: "sky",
            name: $name,
            run: $body,
        }
    };
}

/// The cases.
pub fn cases() -> Vec<StabilityCase> {
    vec![
        case!("horizontal_ray_classic", |ctx| {
            run(
                ctx,
                Case {
                    sky: alu(Sky::CLASSIC),
                    view: horizontal(),
                },
            )
        }),
        case!("horizontal_ray_clouds", |ctx| {
            run(
                ctx,
                Case {
                    sky: alu(Sky::SCATTERED),
                    view: horizontal(),
                },
            )
        }),
        case!("below_horizon", |ctx| {
            let view = looking(Vec3::new(0.0, -1.0, -0.6), 2.0);
            run(
                ctx,
                Case {
                    sky: alu(Sky::SCATTERED),
                    view,
                },
            )
        }),
        case!("camera_above_cloud_layer", |ctx| {
            let sky = Sky {
                origin_altitude: 5.0,
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: horizontal(),
                },
            )
        }),
        case!("camera_inside_cloud_layer", |ctx| {
            let sky = Sky {
                origin_altitude: 2.45, // inside, off the layer's middle sphere (see the report on r = r_mid)
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: looking(Vec3::new(0.0, 0.3, -1.0), 0.0),
                },
            )
        }),
        case!("camera_at_altitude_0", |ctx| {
            let sky = Sky {
                origin_altitude: 0.0,
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: looking(Vec3::new(0.0, -0.1, -1.0), 0.0),
                },
            )
        }),
        case!("camera_at_100km", |ctx| {
            run(
                ctx,
                Case {
                    sky: alu(Sky::FROM_ORBIT),
                    view: looking(Vec3::new(0.0, -0.3, -1.0), 0.0),
                },
            )
        }),
        case!("camera_1m_below_surface_clamped", |ctx| {
            let sky = Sky {
                origin_altitude: 0.0,
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: looking(Vec3::new(0.0, 0.1, -1.0), -1.0),
                },
            )
        }),
        case!("sun_at_zenith", |ctx| {
            let sky = Sky {
                sun: sun_at(90.0),
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: looking(Vec3::new(0.0, 1.0, -0.2), 2.0),
                },
            )
        }),
        case!("sun_on_horizon", |ctx| {
            let sky = Sky {
                sun: sun_at(0.0),
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: horizontal(),
                },
            )
        }),
        case!("sun_below_horizon", |ctx| {
            let sky = Sky {
                sun: sun_at(-8.0),
                ..alu(Sky::SCATTERED)
            };
            run(
                ctx,
                Case {
                    sky,
                    view: horizontal(),
                },
            )
        }),
        case!("time_1e7s", |ctx| {
            let mut view = horizontal();
            view.time = 1e7;
            run(
                ctx,
                Case {
                    sky: alu(Sky::CLASSIC),
                    view,
                },
            )
        }),
        case!("time_1e12s", |ctx| {
            let mut view = looking(Vec3::new(0.0, 0.4, -1.0), 2.0);
            view.time = 1e12;
            run(
                ctx,
                Case {
                    sky: alu(Sky::SCATTERED),
                    view,
                },
            )
        }),
        case!("scale_0", |ctx| {
            let mut sky = alu(Sky::CLASSIC);
            sky.classic.scale = 0.0;
            run(
                ctx,
                Case {
                    sky,
                    view: horizontal(),
                },
            )
        }),
        case!("bias_plus_1e3", |ctx| {
            let mut sky = alu(Sky::CLASSIC);
            sky.classic.bias = 1e3;
            run(
                ctx,
                Case {
                    sky,
                    view: horizontal(),
                },
            )
        }),
        case!("bias_minus_1e3_clouds", |ctx| {
            let mut sky = alu(Sky::SCATTERED);
            sky.clouds.bias = -1e3;
            run(
                ctx,
                Case {
                    sky,
                    view: looking(Vec3::new(0.0, 0.5, -1.0), 2.0),
                },
            )
        }),
        case!("no_background_pixels", no_background),
        case!("nan_sun_rejected", |_| {
            let mut sky = Sky::SCATTERED;
            sky.sun.direction = Vec3::new(f32::NAN, 1.0, 0.0);
            rejected(sky)
        }),
        case!("zero_sun_rejected", |_| {
            let mut sky = Sky::SCATTERED;
            sky.sun.direction = Vec3::ZERO;
            rejected(sky)
        }),
        case!("top_below_ground_rejected", |_| {
            let mut sky = Sky::SCATTERED;
            sky.atmosphere.top_radius = sky.atmosphere.planet_radius;
            rejected(sky)
        }),
    ]
}

/// Every pixel is geometry: the frame must come back exactly as uploaded.
fn no_background(ctx: &HeadlessContext) -> Result<CaseOutcome> {
    let mut c = ShaderComposer::new()?;
    let view = horizontal();
    let mut frame = SkyFrame::all_sky(view);
    frame.depth.iter_mut().for_each(|d| *d = 0.5);
    let out = render(ctx, &mut c, &Sky::SCATTERED, &frame, false)?.pixels;
    let s = scan(&out, 4);
    let changed = out.iter().zip(&frame.color).filter(|(a, b)| a != b).count();
    let d = (changed > 0).then(|| format!("{changed} geometry pixels written"));
    Ok(CaseOutcome::judge(
        s.nan_count,
        s.inf_count,
        s.max_value,
        BOUND,
        d,
    ))
}
