//! Stiff and extreme cases of the glow effect, and the one-frame render helper they share with
//! the tests.

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::metrics::compare;
use crate::harness::offscreen::Offscreen;
use crate::harness::stability::{CaseOutcome, CaseStatus, StabilityCase};
use sfumato::node::{EffectNode, NodeStats};
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

use super::bench::bench_scene;
use super::reference::glow_reference;
use sfumato::effects::glow::GlowNode;
use sfumato::effects::glow::{Glow, GlowComposite, MipFormat, F16_MAX};

/// Runs one glow frame over `color` (uploaded into a `format` target; Rgba16Float rounds it)
/// with an optional separate glow source (uploaded as `format` too) and reads the result back.
/// Returns the output and the node's stats after the frame. The color is declared `read_write`
/// as [`Offscreen::targets`] does by default (in place on lavapipe and most Vulkan devices);
/// [`render_glow_in_place`] chooses.
///
/// # Errors
/// Parameter, node, readback and device validation errors.
pub fn render_glow(
    ctx: &HeadlessContext,
    glow: Glow,
    color: &[[f32; 4]],
    source: Option<&[[f32; 4]]>,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
) -> Result<(Vec<[f32; 4]>, NodeStats)> {
    let opts = RenderOptions::default();
    render_glow_with(ctx, glow, color, source, [width, height], format, opts)
}

/// How [`render_glow_with`] declares the frame's targets; `None` takes the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// [`sfumato::node::FrameTargets::with_color_read_write`]. Default (`None`): as
    /// [`Offscreen::targets`] does (true on lavapipe and most Vulkan devices).
    pub in_place: Option<bool>,
    /// [`sfumato::node::FrameTargets::with_rg11b10_storage`]. Default (`None`):
    /// [`HeadlessContext::rg11b10_storage`]. `Some(false)` forces the staged Rg11b10 chain.
    pub rg11b10_storage: Option<bool>,
}

/// [`render_glow`] with the color's `read_write` flag
/// ([`sfumato::node::FrameTargets::with_color_read_write`]) set to `in_place`: `true` composites
/// in place (a device validation error where the format cannot be bound `read_write`, see
/// [`HeadlessContext::color_read_write`]), `false` takes the fallback through the node's copy
/// of the color.
///
/// # Errors
/// As [`render_glow`].
#[allow(clippy::too_many_arguments)]
pub fn render_glow_in_place(
    ctx: &HeadlessContext,
    glow: Glow,
    color: &[[f32; 4]],
    source: Option<&[[f32; 4]]>,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    in_place: bool,
) -> Result<(Vec<[f32; 4]>, NodeStats)> {
    let opts = RenderOptions {
        in_place: Some(in_place),
        ..RenderOptions::default()
    };
    render_glow_with(ctx, glow, color, source, [width, height], format, opts)
}

/// [`render_glow`] with the targets declared as `opts` says.
///
/// # Errors
/// As [`render_glow`].
pub fn render_glow_with(
    ctx: &HeadlessContext,
    glow: Glow,
    color: &[[f32; 4]],
    source: Option<&[[f32; 4]]>,
    [width, height]: [u32; 2],
    format: wgpu::TextureFormat,
    opts: RenderOptions,
) -> Result<(Vec<[f32; 4]>, NodeStats)> {
    let mut node = GlowNode::new(glow)?;
    let mut target = Offscreen::new(&ctx.device, width, height, format, false);
    if let Some(on) = opts.in_place {
        target.read_write = on;
    }
    target.rg11b10_storage = opts
        .rg11b10_storage
        .unwrap_or_else(|| ctx.rg11b10_storage());
    target.upload(&ctx.queue, color);
    let src = source.map(|s| {
        let t = Offscreen::new(&ctx.device, width, height, format, false);
        t.upload(&ctx.queue, s);
        t
    });
    node.set_glow_source(src.as_ref().map(|t| &t.color))?;
    let mut composer = ShaderComposer::new()?;
    let out = crate::render::render_once(
        ctx,
        &mut [&mut node],
        crate::render::RenderOnce {
            target: &target,
            view: &View::default(),
            composer: &mut composer,
            in_place: None,
        },
    )?;
    Ok((out, node.stats()))
}

/// What the input holds, as a function of (x, y, width, height).
type Pattern = fn(u32, u32, u32, u32) -> [f32; 4];

fn image(w: u32, h: u32, f: Pattern) -> Vec<[f32; 4]> {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| f(x, y, w, h)))
        .collect()
}

/// The bench scene with NaN, +Inf and −Inf pixels punched into it.
fn nan_inf(x: u32, y: u32, w: u32, h: u32) -> [f32; 4] {
    match (x * 7 + y * 13) % 97 {
        0 => [f32::NAN, 1.0, f32::NAN, 1.0],
        1 => [f32::INFINITY, f32::INFINITY, f32::INFINITY, 1.0],
        2 => [f32::NEG_INFINITY, 0.5, 2.0, f32::NAN],
        _ => {
            let s = bench_scene_pixel(x, y, w, h);
            [s[0], s[1], s[2], 1.0]
        }
    }
}

fn bench_scene_pixel(x: u32, y: u32, w: u32, h: u32) -> [f32; 4] {
    // A smooth bright blob, cheap per pixel (bench_scene builds whole images).
    let (u, v) = (
        (f64::from(x) + 0.5) / f64::from(w) - 0.4,
        (f64::from(y) + 0.5) / f64::from(h) - 0.5,
    );
    let b = (40.0 * (-(u * u + v * v) * 40.0).exp()) as f32;
    [b, 0.7 * b, 0.3 * b + 0.01, 1.0]
}

fn f16_max(x: u32, y: u32, w: u32, _h: u32) -> [f32; 4] {
    if x < w / 2 || y.is_multiple_of(3) {
        [F16_MAX, F16_MAX, F16_MAX, 1.0]
    } else {
        [1.0, 0.0, 0.0, 1.0]
    }
}

fn black(_: u32, _: u32, _: u32, _: u32) -> [f32; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

fn blob(x: u32, y: u32, w: u32, h: u32) -> [f32; 4] {
    bench_scene_pixel(x, y, w, h)
}

/// The `read_write` flags a case runs with: the fallback (copy) always, in place where the
/// device can bind `format` `read_write`.
fn paths(ctx: &HeadlessContext, format: wgpu::TextureFormat) -> &'static [bool] {
    if ctx.color_read_write(format) {
        &[true, false]
    } else {
        &[false]
    }
}

/// Runs `glow` on `pattern` at `w × h` through every path of [`paths`] and judges each: no
/// NaN/Inf, |out| ≤ 65504, the f64 reference (where finite) within `rel` relative RMSE
/// (`None`: values only), and the paths within 1e-6 (relative) of each other. Returns the
/// first failing path's outcome, else the in-place one's.
fn judged(
    ctx: &HeadlessContext,
    glow: Glow,
    w: u32,
    h: u32,
    pattern: Pattern,
    format: wgpu::TextureFormat,
    rel: Option<f64>,
) -> Result<CaseOutcome> {
    let mut first: Option<(CaseOutcome, Vec<[f32; 4]>)> = None;
    for &in_place in paths(ctx, format) {
        let (o, out) = judged_path(ctx, glow, w, h, pattern, format, rel, in_place)?;
        let name = if in_place { "in place" } else { "fallback" };
        if let CaseStatus::Fail(m) = &o.status {
            return Ok(CaseOutcome {
                status: CaseStatus::Fail(format!("{name}: {m}")),
                ..o
            });
        }
        match &first {
            None => first = Some((o, out)),
            Some((_, a)) => {
                let d = max_rel_diff(a, &out);
                if d > 1e-6 {
                    return Ok(CaseOutcome {
                        status: CaseStatus::Fail(format!(
                            "in place and fallback differ by {d:.3e} (relative)"
                        )),
                        ..o
                    });
                }
            }
        }
    }
    first.map(|f| f.0).ok_or_else(|| {
        sfumato::Error::invalid("glow", "stability paths", "none", "at least one path").into()
    })
}

/// Largest |a − b| / max(1, |b|) over finite values (non-finite values must match in class).
fn max_rel_diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(&x, &y)| {
            if x.is_finite() && y.is_finite() {
                f64::from((x - y).abs()) / f64::from(y.abs()).max(1.0)
            } else if x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()) {
                0.0
            } else {
                f64::INFINITY
            }
        })
        .fold(0.0, f64::max)
}

#[allow(clippy::too_many_arguments)]
fn judged_path(
    ctx: &HeadlessContext,
    glow: Glow,
    w: u32,
    h: u32,
    pattern: Pattern,
    format: wgpu::TextureFormat,
    rel: Option<f64>,
    in_place: bool,
) -> Result<(CaseOutcome, Vec<[f32; 4]>)> {
    let color = image(w, h, pattern);
    let color: Vec<[f32; 4]> = if format == wgpu::TextureFormat::Rgba16Float {
        color
            .iter()
            .map(|p| p.map(super::bench::quantize_f16))
            .collect()
    } else {
        color
    };
    let (out, _) = render_glow_in_place(ctx, glow, &color, None, w, h, format, in_place)?;
    let r = glow_reference(&color, None, w, h, &glow);
    let m = compare(&out, &r, w, 4);
    let min = out
        .iter()
        .flat_map(|p| p.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f32, |a, &v| a.min(v));
    let max_abs = m.max_value.max(-f64::from(min));
    let bad = rel.and_then(|b| {
        (m.rel_rmse > b).then(|| format!("rel RMSE {:.3e} > {b:.1e} vs f64 kernel", m.rel_rmse))
    });
    let o = CaseOutcome::judge(m.nan_count, m.inf_count, max_abs, f64::from(F16_MAX), bad);
    Ok((o, out))
}

fn rejected(glow: Glow, what: &str) -> Result<CaseOutcome> {
    Ok(match GlowNode::new(glow) {
        Err(e) => CaseOutcome::rejected(e.kind(), f64::from(F16_MAX)),
        Ok(_) => CaseOutcome::judge(0, 0, 0.0, 1.0, Some(format!("{what} accepted"))),
    })
}

const F16: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
const F32: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// Bloom against its f64 kernel on smooth content (measured on lavapipe: ≤ 1.5e-2; bound 4e-2).
const BLOOM_REL: f64 = 4e-2;
/// Classic against the same taps in f64 (f16 rounding of the output dominates: ≤ 5e-4).
const CLASSIC_REL: f64 = 2e-3;

/// Stiff and extreme cases of the glow effect (one per item of the list).
pub fn stability_cases() -> Vec<StabilityCase> {
    vec![
        StabilityCase {
            effect: "glow",
            name: "bloom_nan_inf_pixels_do_not_spread",
            run: |ctx| {
                let g = Glow {
                    firefly_guard: false,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 96, 64, nan_inf, F32, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "classic_nan_inf_pixels_do_not_spread",
            run: |ctx| judged(ctx, Glow::CLASSIC, 96, 64, nan_inf, F16, Some(CLASSIC_REL)),
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_f16_max_values",
            run: |ctx| {
                let g = Glow {
                    intensity: 1.0,
                    composite: GlowComposite::Additive,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 64, 48, f16_max, F16, None)
            },
        },
        StabilityCase {
            effect: "glow",
            name: "classic_f16_max_values",
            run: |ctx| judged(ctx, Glow::CLASSIC, 64, 48, f16_max, F16, None),
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_rg11b10_f16_max_values",
            run: |ctx| judged(ctx, Glow::NATURAL_RG11B10, 64, 48, f16_max, F16, None),
        },
        StabilityCase {
            effect: "glow",
            name: "all_black_stays_black",
            run: |ctx| {
                let mut nonzero = 0;
                for &rw in paths(ctx, F16) {
                    let img = image(40, 30, black);
                    let (out, _) =
                        render_glow_in_place(ctx, Glow::NATURAL, &img, None, 40, 30, F16, rw)?;
                    nonzero += out.iter().filter(|p| p[..3] != [0.0; 3]).count();
                }
                Ok(CaseOutcome::judge(
                    0,
                    0,
                    0.0,
                    0.0,
                    (nonzero > 0).then(|| format!("{nonzero} pixels not black")),
                ))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "threshold_zero_soft_knee",
            run: |ctx| {
                let g = Glow {
                    threshold: 0.0,
                    ..Glow::THRESHOLDED
                };
                judged(ctx, g, 64, 48, blob, F32, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "huge_intensity_1e4_clamps",
            run: |ctx| {
                let g = Glow {
                    intensity: 1e4,
                    composite: GlowComposite::Additive,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 64, 48, blob, F16, None)
            },
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_1x1_16_mips",
            run: |ctx| {
                let g = Glow {
                    mips: 16,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 1, 1, blob, F32, Some(1e-4))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_1xN_and_Nx1",
            run: |ctx| {
                let g = Glow {
                    mips: 16,
                    firefly_guard: false,
                    ..Glow::NATURAL
                };
                let a = judged(ctx, g, 1, 77, blob, F32, Some(BLOOM_REL))?;
                if a.status != crate::harness::stability::CaseStatus::Ok {
                    return Ok(a);
                }
                judged(ctx, g, 77, 1, blob, F32, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "classic_1x1_1xN_Nx1",
            run: |ctx| {
                for (w, h) in [(1, 1), (1, 33), (33, 1)] {
                    let o = judged(ctx, Glow::CLASSIC, w, h, blob, F32, Some(1e-4))?;
                    if o.status != crate::harness::stability::CaseStatus::Ok {
                        return Ok(o);
                    }
                }
                judged(ctx, Glow::CLASSIC, 1, 1, blob, F16, Some(CLASSIC_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_odd_size_383x215",
            run: |ctx| {
                let g = Glow {
                    firefly_guard: false,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 383, 215, blob, F16, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_rg11b10_odd_size_255x143",
            run: |ctx| {
                let g = Glow {
                    firefly_guard: false,
                    mip_format: MipFormat::Rg11b10Ufloat,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 255, 143, blob, F16, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "bloom_max_mip_dimension_1xN_Nx1_odd",
            run: |ctx| {
                // f = 32 at 1×77 / 77×1 (level 1 is 1×3 / 3×1); f = 4 at 383×215 (96×54).
                let g = Glow {
                    mips: 16,
                    firefly_guard: false,
                    max_mip_dimension: Some(4),
                    ..Glow::NATURAL
                };
                for (w, h) in [(1, 77), (77, 1)] {
                    let o = judged(ctx, g, w, h, blob, F32, Some(BLOOM_REL))?;
                    if o.status != crate::harness::stability::CaseStatus::Ok {
                        return Ok(o);
                    }
                }
                let g = Glow {
                    max_mip_dimension: Some(96),
                    ..Glow::NATURAL
                };
                judged(ctx, g, 383, 215, blob, F16, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "max_mip_dimension_zero_rejected",
            run: |_| {
                rejected(
                    Glow {
                        max_mip_dimension: Some(0),
                        ..Glow::NATURAL
                    },
                    "max_mip_dimension Some(0)",
                )
            },
        },
        StabilityCase {
            effect: "glow",
            name: "more_mips_than_size_allows",
            run: |ctx| {
                let g = Glow {
                    mips: 16,
                    firefly_guard: false,
                    ..Glow::NATURAL
                };
                judged(ctx, g, 48, 20, blob, F32, Some(BLOOM_REL))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "firefly_guard_on_bench_scene",
            run: |ctx| {
                let (w, h) = (128, 72);
                let scene = bench_scene(w, h);
                let r = glow_reference(&scene, None, w, h, &Glow::NATURAL);
                let (mut nan, mut inf, mut max) = (0, 0, 0.0f64);
                for &rw in paths(ctx, F16) {
                    let (out, _) =
                        render_glow_in_place(ctx, Glow::NATURAL, &scene, None, w, h, F16, rw)?;
                    let m = compare(&out, &r, w, 3);
                    (nan, inf, max) = (nan + m.nan_count, inf + m.inf_count, max.max(m.max_value));
                }
                Ok(CaseOutcome::judge(nan, inf, max, f64::from(F16_MAX), None))
            },
        },
        StabilityCase {
            effect: "glow",
            name: "negative_intensity_rejected",
            run: |_| {
                rejected(
                    Glow {
                        intensity: -0.1,
                        ..Glow::NATURAL
                    },
                    "intensity -0.1",
                )
            },
        },
        StabilityCase {
            effect: "glow",
            name: "nan_radius_rejected",
            run: |_| {
                rejected(
                    Glow {
                        radius: f32::NAN,
                        ..Glow::CLASSIC
                    },
                    "radius NaN",
                )
            },
        },
        StabilityCase {
            effect: "glow",
            name: "zero_taps_rejected",
            run: |_| {
                rejected(
                    Glow {
                        taps: 0,
                        ..Glow::CLASSIC
                    },
                    "taps 0",
                )
            },
        },
        StabilityCase {
            effect: "glow",
            name: "energy_conserving_intensity_above_1_rejected",
            run: |_| {
                rejected(
                    Glow {
                        intensity: 1.5,
                        ..Glow::NATURAL
                    },
                    "EC intensity 1.5",
                )
            },
        },
    ]
}
