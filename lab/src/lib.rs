//! # sfumato-lab
//!
//! Everything that measures or verifies sfumato, beside the product crate and never a
//! dependency of it: a headless context, readback, the independent f64 references, error
//! metrics and GPU timing (the harness), the bench and stability cases of each effect, and
//! [`render_once`], the one-frame headless render every test and tool uses.
//!
//! The examples (`lab/examples/`): `showcase` (the README's main job), `bench`, `stability`,
//! `overhead`, `replot`, `adapter`, `bevy_compare`, `bevy_showcase`.
#![warn(missing_docs)]

pub mod context;
pub mod effects;
pub mod error;
#[cfg(feature = "flash")]
pub mod flash;
#[cfg(feature = "fog")]
pub mod fog;
#[cfg(feature = "glow")]
pub mod glow;
pub mod harness;
pub mod noise;
pub mod readback;
pub mod render;
pub mod showcase;
#[cfg(feature = "sky")]
pub mod sky;
#[cfg(feature = "water")]
pub mod water;

pub use context::HeadlessContext;
pub use error::{Error, Result};
pub use render::{render_once, RenderOnce};
