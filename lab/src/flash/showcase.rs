//! Showcase panel `flash.png`.

use crate::context::HeadlessContext;
use crate::showcase::ShowcaseImage;

/// Renders the panel.
///
/// # Errors
/// Node, device and readback errors.
pub fn render(
    _ctx: &HeadlessContext,
    width: u32,
    height: u32,
    _time: f64,
) -> crate::Result<ShowcaseImage> {
    Ok(ShowcaseImage {
        name: "flash",
        width,
        height,
        hdr: vec![[0.0; 4]; (width * height) as usize],
        timings: Default::default(),
    })
}
