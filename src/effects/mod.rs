//! The effects, one folder each, each behind its cargo feature, and [`Effect`]: the one adapter
//! every effect implements so that [`crate::Scene`], the Bevy plugin and the lab run it the same
//! way. [`registry`] is the only place that lists them.

use std::sync::Arc;

use bevy_ecs::component::Component;
use bevy_ecs::world::World;

use crate::error::Result;
use crate::node::{EffectNode, Slot};
use crate::noise::{NoiseVolume, NoiseVolumeDesc};

#[cfg(feature = "flash")]
pub mod flash;
#[cfg(feature = "fog")]
pub mod fog;
#[cfg(feature = "glow")]
pub mod glow;
pub mod registry;
#[cfg(feature = "sky")]
pub mod sky;
#[cfg(feature = "water")]
pub mod water;

/// Where an effect runs in the frame when slots do not order it (DESIGN "The frame"): nodes
/// are ordered producer before consumer by their [`Slot`]s, and by this stage otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum Stage {
    /// Debug views that replace the color (the noise probe): first, so effects draw on top.
    Debug,
    /// Shadow maps (writes [`Slot::ShadowMap`], [`Slot::Visibility`]).
    Shadows,
    /// Background pixels (writes [`Slot::EnvironmentCubemap`]).
    Sky,
    /// Surfaces that reflect the environment.
    Water,
    /// Participating media over the host's depth.
    Fog,
    /// Additive HDR light depth-tested against the host's depth (fire, flash).
    Additive,
    /// Last before tonemapping: whatever is bright blooms.
    Glow,
}

impl Stage {
    /// Whether Bevy records this stage's passes after its main pass (`AfterMainPass`, with the
    /// view's depth complete) rather than in its post-process set before tonemapping.
    pub fn after_main_pass(self) -> bool {
        self < Stage::Additive
    }
}

/// One kind of effect: its settings (this type: a component on a view entity for
/// [`crate::Scene`] and Bevy cameras alike), the scene-wide inputs it gathers from the world,
/// the node that renders it and the slots that node reads and writes.
///
/// Adding an effect: a folder in `src/effects/`, this `impl` on its settings type, and one line
/// in [`registry::for_each`].
pub trait Effect: Component + Clone + PartialEq + Send + Sync + 'static {
    /// Short name: the node label, the cargo feature, the stats entry and the bench `effect=`.
    const NAME: &'static str;
    /// Name of the Bevy diagnostics time span around the node's passes (`sfumato_<name>`).
    const SPAN: &'static str;
    /// Where the node runs when slots leave the order open.
    const STAGE: Stage;
    /// Scene-wide inputs shared by every view of this effect, gathered from the world each
    /// frame (fog: its lights). `()` for effects that read only their settings.
    type Inputs: Default + Clone + PartialEq + Send + Sync + 'static;
    /// The node that renders one view.
    type Node: EffectNode + Send + Sync + 'static;

    /// Slots the node reads with these settings (e.g. [`Slot::Depth`], [`Slot::NoiseVolume`]).
    fn reads(&self) -> &'static [Slot];
    /// Slots the node writes with these settings.
    fn writes(&self) -> &'static [Slot];
    /// Checks the settings and inputs before any GPU work.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming the first invalid value.
    fn validate(&self, inputs: &Self::Inputs) -> Result<()>;
    /// The shared noise volume these settings read, if any. Default: none.
    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        None
    }
    /// Fills `inputs` from `world` (the same code feeds [`crate::Scene`] and the Bevy extract,
    /// which runs it on the main world). Default: nothing to gather.
    fn gather(_world: &mut World, _inputs: &mut Self::Inputs) {}
    /// Creates the node. Must not touch the GPU (nodes allocate on their first `prepare`).
    ///
    /// # Errors
    /// The node's validation errors.
    fn create(&self, inputs: &Self::Inputs, noise: Option<Arc<NoiseVolume>>) -> Result<Self::Node>;
    /// Hands changed settings or inputs to an existing node.
    ///
    /// # Errors
    /// The node's validation errors (the node keeps its previous parameters).
    fn update(&self, inputs: &Self::Inputs, node: &mut Self::Node) -> Result<()>;
}
