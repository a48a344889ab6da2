//! Placeholder until the fog effect lands (owned by the fog effect's author).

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
        name: "fog",
        width,
        height,
        hdr: vec![[0.0; 4]; (width * height) as usize],
        timings: Default::default(),
    })
}
