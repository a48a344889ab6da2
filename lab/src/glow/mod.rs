//! Glow in the lab: the f64 reference, the error-against-time sweep and the stiff cases.

pub mod bench;
pub mod reference;
pub mod showcase;
pub mod stability;

pub use bench::{bench_glow, bench_scene};
pub use stability::{
    render_glow, render_glow_in_place, render_glow_with, stability_cases, RenderOptions,
};

/// Glow's entry in the lab's list ([`crate::effects::entries`]).
pub const LAB: crate::effects::LabEffect = crate::effects::LabEffect {
    name: "glow",
    bench: bench_glow,
    stability: stability_cases,
    showcase: showcase::render,
};
