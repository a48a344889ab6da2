#![allow(dead_code)]
//! Shared helpers for the example binaries (bench, stability, showcase).
//!
//! Include with `mod support;` from an example. Everything here works on plain
//! slices (`[[f32; 4]]` linear HDR pixels, RGBA8 bytes) and does not depend on
//! the library crate.

/// Command-line parsing shared by the examples.
pub mod args;
/// NVIDIA FLIP image difference on tonemapped images.
pub mod flip;
/// Tonemapping, sRGB conversion, PNG output and panel grids with labels.
pub mod image;
/// Error-vs-time scatter plots with a Pareto front.
pub mod plot;
/// Benchmark result rows: CSV, Markdown and progress bars.
pub mod table;
