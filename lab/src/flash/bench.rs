//! The flash's error-against-time rows.

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};

/// Runs the sweep.
///
/// # Errors
/// Node, profiler and device errors.
pub fn run(
    _ctx: &HeadlessContext,
    _cfg: &BenchConfig,
    _emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    Ok(())
}
