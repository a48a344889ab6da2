//! The effects, one folder each, each behind its cargo feature.

#[cfg(feature = "fog")]
pub mod fog;
#[cfg(feature = "glow")]
pub mod glow;
