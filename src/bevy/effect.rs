//! Where in Bevy's `Core3d` schedule an effect's passes are recorded, and the render-world
//! copy of each effect's scene-wide inputs.

use bevy_ecs::change_detection::DetectChangesMut;
use bevy_ecs::resource::Resource;
use bevy_ecs::system::{Local, ResMut};
use bevy_render::MainWorld;

use crate::effects::{Effect, Stage};

/// Where in Bevy's `Core3d` schedule an effect's passes are recorded (from its [`Stage`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EffectStage {
    /// After `Core3dSystems::MainPass` (opaque and transparent), before
    /// `Core3dSystems::EarlyPostProcess`: the view's depth is complete and the color is linear HDR
    /// that no post-process has touched yet. Bevy's `VolumetricFog` runs here too. Stages up to
    /// [`Stage::Fog`].
    AfterMainPass,
    /// In `Core3dSystems::PostProcess`, before tonemapping: HDR color, where Bevy's `Bloom` runs.
    /// [`Stage::Additive`] and [`Stage::Glow`].
    BeforeTonemapping,
}

impl From<Stage> for EffectStage {
    fn from(s: Stage) -> Self {
        if s.after_main_pass() {
            EffectStage::AfterMainPass
        } else {
            EffectStage::BeforeTonemapping
        }
    }
}

/// The scene-wide inputs of effect `E` (fog: its lights) as the render world holds them,
/// gathered from the main world each frame by [`Effect::gather`] (the same code
/// [`crate::Scene`] runs). Marked changed only when the value changes.
#[derive(Resource)]
pub struct EffectInputs<E: Effect>(pub E::Inputs);

impl<E: Effect> Default for EffectInputs<E> {
    fn default() -> Self {
        Self(E::Inputs::default())
    }
}

/// `ExtractSchedule`: runs [`Effect::gather`] on the main world.
pub(crate) fn extract_inputs<E: Effect>(
    mut main: ResMut<MainWorld>,
    mut inputs: ResMut<EffectInputs<E>>,
    mut scratch: Local<Option<E::Inputs>>,
) {
    let scratch = scratch.get_or_insert_with(E::Inputs::default);
    E::gather(&mut main, scratch);
    if inputs.0 != *scratch {
        inputs.bypass_change_detection().0.clone_from(scratch);
        inputs.set_changed();
    }
}
