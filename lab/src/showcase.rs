//! What the showcase renders per effect: one frame of its scene, tiers side by side
//! (`lab/src/<effect>/showcase.rs`), reached through [`crate::effects::entries`].

use std::collections::BTreeMap;

use crate::context::HeadlessContext;
use crate::harness::TimingStats;

/// One effect's rendered frame.
pub struct ShowcaseImage {
    /// Effect name, also the PNG name.
    pub name: &'static str,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear HDR pixels, row-major.
    pub hdr: Vec<[f32; 4]>,
    /// GPU time per scope path.
    pub timings: BTreeMap<String, TimingStats>,
}

/// Renders an effect's showcase frame at `width × height` and scene time `t` (seconds).
pub type ShowcaseFn = fn(&HeadlessContext, u32, u32, f64) -> crate::Result<ShowcaseImage>;
