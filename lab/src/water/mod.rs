//! Water in the lab: the synthetic sea frame, the f64 references, the error-against-time sweep,
//! the stiff cases and the showcase frame.

pub mod bench;
pub mod frame;
pub mod reference;
pub mod showcase;
pub mod stability;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::stability::StabilityCase;

/// Water's entry in the lab's list ([`crate::effects::entries`]).
pub const LAB: crate::effects::LabEffect = crate::effects::LabEffect {
    name: "water",
    bench: bench_water,
    stability: stability_cases,
    showcase: showcase::render_frame,
};

/// Stiff and extreme cases of the water effect (see [`stability`]).
pub fn stability_cases() -> Vec<StabilityCase> {
    stability::cases()
}

/// Error-against-time sweep of the water effect (see [`bench`](mod@bench)).
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_water(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    bench::run(ctx, cfg, emit)
}
