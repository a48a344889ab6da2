//! Procedural sky: the seed's morphing noise clouds ("Sky rendering"), a Hillaire 2020
//! atmosphere with a lit cloud layer, and the environment cubemap that water reflects.
//!
//! A compute node ([`SkyNode`]) over the host's HDR colour and depth that writes only
//! *background* pixels (host depth at the far plane: 1 with standard Z, 0 with reverse Z,
//! told apart by [`crate::View::depth_grows_with_distance`]), configured per view by [`Sky`].
//! Each pixel's direction comes from the camera-relative inverse view-projection (f64 on the
//! CPU), the world is +Y up.
//!
//! # Classic (the seed)
//! `u = (d.x·tiling + φx, d.z·tiling + φz, φm)` with `d` the unit view direction (the sky
//! dome's horizontal position; the dome is the upper hemisphere: below the horizon the
//! background alone) and `φ = wrap(t·wind)` the wind and morph phases wrapped to one tile on the CPU in
//! f64 (so clouds move smoothly at any run time); `n` = the turbulence (channel a of the shared
//! noise volume, or ALU noise), `s = saturate(n·scale + bias)`,
//! `out = s·background + (1 − s)·cloud_color`. The saturated value weights the *sky*: cloud
//! amount `1 − s`. So a low scale with a small bias gives an almost even thin layer, a high
//! scale thick clouds, with bias ≈ 0 few clouds and a larger negative bias clouds nearly
//! everywhere (the seed's parameter meanings; the lab's tests show each). Background:
//! constant, a zenith–horizon gradient with a ground colour below, or the host's cubemap.
//!
//! # Atmospheric (Hillaire 2020)
//! Rayleigh (`σ_R e^{−h/H_R}`), Mie (`σ_M e^{−h/H_M}`, absorption, Cornette–Shanks phase) and
//! ozone (a tent of absorption) over a spherical planet, in km. Three LUTs in compute:
//! transmittance (Bruneton's (μ, r) mapping, 40 steps), multiple scattering
//! `Ψ_ms = L₂/(1 − f_ms)` (64 directions × 20 steps, lit ground included) and the sky-view
//! LUT around the camera (azimuth from the sun × a horizon-crowded elevation mapping,
//! `sky_view_steps` steps of single scattering with the planet's shadow plus `σ_s·Ψ_ms`, lit
//! ground below the horizon). Transmittance and multiple scattering are recomputed only when
//! the atmosphere or LUT sizes change; the sky-view LUT when those, the sun's elevation or the
//! camera's altitude change ([`SkyNode::counters`]). A camera above the top of the atmosphere
//! (from orbit) starts its rays at the atmosphere's entry point. The sun disk:
//! `E·T_view·(1 − u(1 − μ))/((1 − u/3)·π r²)` (linear limb darkening, the disk's illuminance is
//! `E` for any `u`). Aerial perspective on scene pixels is left out: scene pixels are the host's.
//!
//! ## Cloud layer
//! A shell from `bottom` to `bottom + thickness` km above the ground. The view ray's crossing
//! of its middle sphere (if not behind the ground) gives the density
//! `D = (1 − saturate(n·scale + bias))·(1 − smoothstep(fade_start, fade_end, t))` (n at the
//! crossing's horizontal position × noise_scale + the camera's tile + the wind phases; the
//! horizon fade by the distance `t`), the view optical depth `τ_v = σ·D·min(2h/|μ_v|, 40h)`
//! (h the half thickness, μ_v the cosine to the local up) and `light_samples` sun-ward samples
//! through the half shell toward the sun, `τ_s = σ·Σ D_i·Δ` (`Δ = min(h/|μ_s|, 20h)/N`).
//! Lit as `L_c = (albedo/π)·E·T_sun·(e^{−τ_s}·4π·p_HG(cos θ, g) + ambient)` (T_sun the
//! transmittance from the crossing to the sun: red at sunset, zero in the planet's shadow), and
//! composited over the sky behind: `L = L_sky·e^{−τ_v} + L_c·(1 − e^{−τ_v})`.
//!
//! # Environment cubemap
//! Created only when another node of the view reads [`crate::node::Slot::EnvironmentCubemap`]
//! ([`crate::EffectNode::set_consumed`]) or [`CubemapSettings::always`] is set: the same sky in
//! the 6 faces (wgpu's face order and orientation), handed on by [`crate::EffectNode::output`].
//! Re-rendered when the settings or the sky-view LUT change and every
//! [`CubemapSettings::update_interval`] frames.
//!
//! # Output
//! Every written value is finite and clamped to `[0, 65504]`; alpha is 1. Non-background
//! pixels are never written.

mod bindings;
mod gpu;
pub mod node;
mod params;
pub(crate) mod plan;
pub mod settings;

pub use gpu::LUT_FORMAT;
pub use node::{SkyCounters, SkyNode};
pub use plan::{camera_radius, noise_phase, sun_direction};
pub use settings::{
    Atmosphere, Background, ClassicSky, CloudLayer, CubemapSettings, LutSizes, Sky, SkyTier, Sun,
    Wind, COLOR_MAX, MAX_LIGHT_SAMPLES, MAX_LUT_SIDE, MAX_SKY_VIEW_STEPS,
};

use std::sync::Arc;

use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::Slot;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

const INPUTS: &[Slot] = &[Slot::HdrColor, Slot::Depth];
const INPUTS_VOLUME: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::NoiseVolume];
const INPUTS_CUBE: &[Slot] = &[Slot::HdrColor, Slot::Depth, Slot::EnvironmentCubemap];
const INPUTS_CUBE_VOLUME: &[Slot] = &[
    Slot::HdrColor,
    Slot::Depth,
    Slot::NoiseVolume,
    Slot::EnvironmentCubemap,
];
const OUTPUTS: &[Slot] = &[Slot::HdrColor, Slot::EnvironmentCubemap];

/// The slots `sky` reads (shared with [`crate::Effect::reads`]).
pub(crate) fn reads(sky: &Sky) -> &'static [Slot] {
    let host_cube =
        sky.tier == SkyTier::Classic && sky.classic.background == Background::HostCubemap;
    match (sky.volume_request().is_some(), host_cube) {
        (false, false) => INPUTS,
        (true, false) => INPUTS_VOLUME,
        (false, true) => INPUTS_CUBE,
        (true, true) => INPUTS_CUBE_VOLUME,
    }
}

/// The slots the sky writes.
pub(crate) fn writes() -> &'static [Slot] {
    OUTPUTS
}

/// Sky: one [`SkyNode`] per view entity with [`Sky`].
impl Effect for Sky {
    const NAME: &'static str = "sky";
    const SPAN: &'static str = "sfumato_sky";
    const STAGE: Stage = Stage::Sky;
    type Inputs = ();
    type Node = SkyNode;

    fn reads(&self) -> &'static [Slot] {
        reads(self)
    }

    fn writes(&self) -> &'static [Slot] {
        writes()
    }

    fn validate(&self, _: &()) -> Result<()> {
        Sky::validate(self)
    }

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn create(&self, _: &(), noise: Option<Arc<NoiseVolume>>) -> Result<SkyNode> {
        SkyNode::new(*self, noise)
    }

    fn update(&self, _: &(), node: &mut SkyNode) -> Result<()> {
        if node.params() != self {
            node.set_params(*self)?;
        }
        Ok(())
    }
}
