//! The measurement harness: error metrics against a reference, GPU timing with
//! wgpu-profiler, an offscreen target, and the registry of stiff/extreme (stability) cases.
//!
//! The `bench`, `stability` and `showcase` examples and the test suite share this code, so the
//! cases `cargo test` runs are exactly the ones `stability` reports.

pub mod bench;
pub mod metrics;
pub mod offscreen;
pub mod stability;
pub mod timing;
pub mod warm;

pub use metrics::{compare, scan, ErrorMetrics, Scan};
pub use offscreen::Offscreen;
pub use timing::{FrameTimer, GpuTimer, TimingStats};
pub use warm::ClockWarmer;
