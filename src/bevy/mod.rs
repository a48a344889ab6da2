//! Bevy 0.20.1 plugin (feature `bevy`): sfumato's effects in a Bevy app, a thin adapter.
//!
//! ```ignore
//! use sfumato::bevy::SfumatoPlugin;
//! use sfumato::effects::{fog::{Fog, FogLight}, glow::Glow};
//!
//! app.add_plugins(SfumatoPlugin); // after Bevy's render plugins (DefaultPlugins)
//! commands.spawn((Camera3d::default(), Glow::NATURAL, Fog::INTEGRATED));
//! commands.spawn((FogLight::STREET_LIGHT, Transform::from_xyz(0.0, 2.0, -5.0)));
//! ```
//!
//! # What it does
//! - The settings are sfumato's own parameter types, as components on the camera entity:
//!   [`crate::effects::glow::Glow`], [`crate::effects::fog::Fog`] (and the debug
//!   [`crate::noise::NoiseProbe`]). Fog lights are entities with sfumato's
//!   [`crate::effects::fog::FogLight`] component (its `GlobalTransform` places it, see
//!   [`crate::effects::fog::Fog`]'s `Effect` impl); Bevy's `PointLight` is not read.
//! - Each frame the settings of every active camera are extracted to the render world; in
//!   `RenderSystems::Prepare` one core node per camera and effect is created (or updated when
//!   the settings change), and the shared noise volume is created only while some camera's
//!   settings read it. In `Core3d` the node is prepared against the view's current main
//!   texture and encoded with Bevy's own `wgpu::Device` (`RenderDevice::wgpu_device()`),
//!   `RenderQueue` and the `RenderContext` command encoder. All rendering is the core nodes'.
//! - Fog runs after the main pass ([`EffectStage::AfterMainPass`], where Bevy's volumetric fog
//!   runs) and samples the view's depth; glow runs in HDR before tonemapping
//!   ([`EffectStage::BeforeTonemapping`], where Bevy's bloom runs).
//! - A camera with an effect gets `Hdr` (a required component) and, in the render world,
//!   [`MAIN_TEXTURE_USAGES`] on its main texture (the nodes write it from compute) and
//!   `TEXTURE_BINDING` on its depth texture when the effect reads depth.
//! - Every node's passes sit in a Bevy diagnostics time span ([`crate::effects::Effect::SPAN`]): with
//!   `RenderDiagnosticsPlugin` their GPU time is `render/sfumato_glow/elapsed_gpu`,
//!   `render/sfumato_fog/elapsed_gpu`, measured by the same timer as Bevy's
//!   `render/bloom/elapsed_gpu`.
//! - The render-world state is created empty in `RenderStartup`, so Bevy's device-loss recovery
//!   rebuilds it; nothing is allocated for effects no camera carries ([`SfumatoStats`]).
//!
//! # Limits
//! - With MSAA, fog reads sample 0 of the multisampled depth (edges use one sample).
//! - The node covers the camera's whole main texture (camera sub-viewports are not clipped).
//! - Errors never panic: each is logged once with `bevy_log::error!`, the view's effect is
//!   skipped, and the error stands in [`SfumatoStats`] until it clears.
//!
//! # Adding an effect
//! Nothing here: implement [`crate::effects::Effect`] and add its line to
//! [`crate::effects::registry`]; the generic [`SfumatoEffectPlugin`] does the rest.

mod effect;
mod plugin;
mod render;
mod stats;

pub use effect::{EffectInputs, EffectStage};
pub use plugin::{
    SfumatoCorePlugin, SfumatoEffectPlugin, SfumatoPlugin, SfumatoSystems, MAIN_TEXTURE_USAGES,
};
pub use stats::{EffectStats, SfumatoStats, SfumatoStatsSnapshot};
