//! Placeholder until the glow effect lands (owned by the glow effect's author).

use sfumato::context::HeadlessContext;

use super::ShowcaseImage;

/// Placeholder: an empty image.
pub fn render(
    _ctx: &HeadlessContext,
    width: u32,
    height: u32,
    _time: f64,
) -> sfumato::Result<ShowcaseImage> {
    Ok(ShowcaseImage {
        name: "glow",
        width,
        height,
        hdr: vec![[0.0; 4]; (width * height) as usize],
        timings: Default::default(),
    })
}
