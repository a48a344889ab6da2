//! The sky's showcase frame: tiers and presets side by side in a 3×2 grid. Top: the seed's
//! Classic clouds, clear noon, scattered cumulus; bottom: overcast, a sunset with clouds lit
//! from below, and the planet from 100 km. The wind is a time-lapse (25× the presets' breeze)
//! so a `--frames` sequence at 30 fps shows the clouds drift and morph.

use glam::Vec3;

use super::{camera, render as render_sky, SkyFrame};
use crate::context::HeadlessContext;
use crate::showcase::ShowcaseImage;
use sfumato::effects::sky::Sky;
use sfumato::shader::ShaderComposer;

/// The panels: settings, view direction, fov (radians).
fn panels() -> [(Sky, Vec3, f32); 6] {
    let lapse = |mut s: Sky| {
        s.wind.velocity *= 25.0;
        s.wind.morph *= 25.0;
        s
    };
    let toward_sun = Vec3::new(0.0, 0.25, -1.0);
    [
        (lapse(Sky::CLASSIC), Vec3::new(0.0, 0.6, -1.0), 1.4),
        (lapse(Sky::CLEAR_NOON), toward_sun, 1.3),
        (lapse(Sky::SCATTERED), toward_sun, 1.3),
        (lapse(Sky::OVERCAST), toward_sun, 1.3),
        (lapse(Sky::SUNSET), Vec3::new(0.0, 0.12, -1.0), 1.1),
        (lapse(Sky::FROM_ORBIT), Vec3::new(0.0, -0.18, -1.0), 1.3),
    ]
}

/// Renders the six panels into `width × height` at scene time `time`.
///
/// # Errors
/// Node, readback and device errors.
pub fn render_grid(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    let pw = (width / 3).max(1);
    let ph = (height / 2).max(1);
    let mut hdr = vec![[0.0f32, 0.0, 0.0, 1.0]; (width * height) as usize];
    let mut composer = ShaderComposer::new()?;
    for (i, (sky, dir, fov)) in panels().into_iter().enumerate() {
        let mut view = camera(dir, fov, [pw, ph], true, 30.0);
        view.time = time;
        let out = render_sky(ctx, &mut composer, &sky, &SkyFrame::all_sky(view), false)?.pixels;
        let (x0, y0) = ((i as u32 % 3) * pw, (i as u32 / 3) * ph);
        for y in 0..ph {
            for x in 0..pw {
                let (gx, gy) = (x0 + x, y0 + y);
                if gx < width && gy < height {
                    // a fixed exposure per panel kind: the atmosphere is in sun-illuminance units
                    let k = if i == 0 { 1.0 } else { 0.35 };
                    let p = out[(y * pw + x) as usize];
                    hdr[(gy * width + gx) as usize] = [p[0] * k, p[1] * k, p[2] * k, 1.0];
                }
            }
        }
    }
    ctx.check_errors()?;
    Ok(ShowcaseImage {
        name: "sky",
        width,
        height,
        hdr,
        timings: Default::default(),
    })
}

/// The showcase entry ([`crate::showcase::ShowcaseFn`]).
///
/// # Errors
/// As [`render_grid`].
pub fn render(
    ctx: &HeadlessContext,
    width: u32,
    height: u32,
    time: f64,
) -> crate::Result<ShowcaseImage> {
    render_grid(ctx, width, height, time)
}
