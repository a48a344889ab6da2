//! Fog in the lab: the f64 reference, synthetic host frames, the error-against-time sweep and
//! the stiff cases.

pub mod bench;
pub mod reference;
pub mod showcase;
pub mod stability;
pub mod synthetic;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::stability::StabilityCase;

/// Fog's entry in the lab's list ([`crate::effects::entries`]).
pub const LAB: crate::effects::LabEffect = crate::effects::LabEffect {
    name: "fog",
    bench: bench_fog,
    stability: stability_cases,
    showcase: showcase::render,
};

/// Stiff and extreme cases of the fog effect (see [`stability`]).
pub fn stability_cases() -> Vec<StabilityCase> {
    stability::cases()
}

/// Error-against-time sweep of the fog effect (see [`bench`](mod@bench)).
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_fog(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    bench::run(ctx, cfg, emit)
}
