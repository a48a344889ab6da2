//! The one trait an effect implements to run in Bevy, and where in `Core3d` it runs.

use std::sync::Arc;

use bevy_app::SubApp;
use bevy_ecs::component::Component;
use bevy_ecs::resource::Resource;

use crate::error::Result;
use crate::node::EffectNode;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

/// Where in Bevy's `Core3d` schedule an effect's passes are recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EffectStage {
    /// After `Core3dSystems::MainPass` (opaque and transparent), before
    /// `Core3dSystems::EarlyPostProcess`: the view's depth is complete and the color is linear HDR
    /// that no post-process has touched yet. Bevy's `VolumetricFog` runs here too. Fog.
    AfterMainPass,
    /// In `Core3dSystems::PostProcess`, before tonemapping: HDR color, where Bevy's `Bloom` runs.
    /// Glow.
    BeforeTonemapping,
}

/// An effect as the Bevy adapter sees it: its settings type (a component on the camera entity,
/// the same type the core uses), the node that renders it and the few facts the plugin needs to
/// give that node its inputs.
///
/// Wiring one more effect is this `impl` plus one line in [`super::SfumatoPlugin`]
/// (`app.add_plugins(SfumatoEffectPlugin::<MyEffect>::default())`); the generic
/// [`super::SfumatoEffectPlugin`] does the rest: extraction, texture usages, the shared noise
/// volume, node creation and updates, the `Core3d` system, a diagnostics time span and stats.
///
/// Requirements on the settings type: `Clone + PartialEq` (extracted by value every frame; the
/// node is updated only when the value changes).
pub trait SfumatoEffect: Component + Clone + PartialEq {
    /// The core node that renders the effect (created and owned per view in the render world).
    type Node: EffectNode + Send + Sync + 'static;
    /// Scene-wide inputs shared by every view of this effect, kept in the render world and
    /// filled by the extraction systems that [`SfumatoEffect::add_scene_systems`] adds (fog: its
    /// lights). [`NoScene`] for effects that read only their settings.
    type Scene: Resource + Default;
    /// Short name: the node label, the `SfumatoSystems::Effect` set and the stats entry.
    const LABEL: &'static str;
    /// Name of the Bevy diagnostics time span wrapped around the node's passes: with
    /// `RenderDiagnosticsPlugin` its GPU time is the diagnostic `render/<SPAN>/elapsed_gpu`.
    const SPAN: &'static str;
    /// Where in `Core3d` the node's passes are recorded.
    const STAGE: EffectStage;
    /// Whether the node samples the view's depth (the plugin then adds `TEXTURE_BINDING` to the
    /// camera's depth usages and hands the node a depth-only view).
    const READS_DEPTH: bool;

    /// The shared noise volume these settings read, if any. Default: none.
    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        None
    }

    /// Creates the node for these settings. Called when a camera first carries the settings, and
    /// again when the noise volume they read changes. Must not touch the GPU (nodes allocate on
    /// their first `prepare`).
    ///
    /// # Errors
    /// The node's validation errors.
    fn create_node(
        &self,
        scene: &Self::Scene,
        noise: Option<Arc<NoiseVolume>>,
    ) -> Result<Self::Node>;

    /// Hands changed settings or scene inputs to an existing node.
    ///
    /// # Errors
    /// The node's validation errors (the node keeps its previous parameters).
    fn update_node(&self, scene: &Self::Scene, node: &mut Self::Node) -> Result<()>;

    /// Adds the render-world systems that fill [`SfumatoEffect::Scene`] (usually one system in
    /// `ExtractSchedule`). Default: none.
    fn add_scene_systems(_render_app: &mut SubApp) {}
}

/// The [`SfumatoEffect::Scene`] of effects without scene-wide inputs.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoScene;
