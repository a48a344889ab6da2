//! The effects wired into Bevy: one [`SfumatoEffect`] impl each.

use std::sync::Arc;

use super::effect::{EffectStage, NoScene, SfumatoEffect};
use crate::error::Result;
use crate::noise::{NoiseProbe, NoiseProbeNode, NoiseVolume, NoiseVolumeDesc};

/// The noise probe (a debug view: it overwrites the camera's color with the noise function).
impl SfumatoEffect for NoiseProbe {
    type Node = NoiseProbeNode;
    type Scene = NoScene;
    const LABEL: &'static str = "noise_probe";
    const SPAN: &'static str = "sfumato_noise_probe";
    const STAGE: EffectStage = EffectStage::AfterMainPass;
    const READS_DEPTH: bool = false;

    fn noise_request(&self) -> Option<NoiseVolumeDesc> {
        self.volume_request()
    }

    fn create_node(&self, _: &NoScene, noise: Option<Arc<NoiseVolume>>) -> Result<NoiseProbeNode> {
        NoiseProbeNode::new(*self, noise)
    }

    fn update_node(&self, _: &NoScene, node: &mut NoiseProbeNode) -> Result<()> {
        node.set_params(*self)
    }
}

#[cfg(feature = "glow")]
mod glow {
    use std::sync::Arc;

    use super::{EffectStage, NoScene, Result, SfumatoEffect};
    use crate::effects::glow::{Glow, GlowNode};
    use crate::noise::NoiseVolume;

    /// Glow: HDR, before tonemapping; reads no depth and no noise.
    impl SfumatoEffect for Glow {
        type Node = GlowNode;
        type Scene = NoScene;
        const LABEL: &'static str = "glow";
        const SPAN: &'static str = "sfumato_glow";
        const STAGE: EffectStage = EffectStage::BeforeTonemapping;
        const READS_DEPTH: bool = false;

        fn create_node(&self, _: &NoScene, _: Option<Arc<NoiseVolume>>) -> Result<GlowNode> {
            GlowNode::new(*self)
        }

        fn update_node(&self, _: &NoScene, node: &mut GlowNode) -> Result<()> {
            node.set_params(*self)
        }
    }
}

#[cfg(feature = "fog")]
pub use fog::FogLights;

#[cfg(feature = "fog")]
mod fog {
    use std::sync::Arc;

    use bevy_app::SubApp;
    use bevy_ecs::change_detection::DetectChangesMut;
    use bevy_ecs::resource::Resource;
    use bevy_ecs::system::{Local, Query, ResMut};
    use bevy_render::{Extract, ExtractSchedule};
    use bevy_transform::components::GlobalTransform;

    use super::{EffectStage, Result, SfumatoEffect};
    use crate::effects::fog::{Fog, FogLight, FogNode};
    use crate::noise::{NoiseVolume, NoiseVolumeDesc};

    /// The fog lights of the frame, in world space, as the render world holds them: every
    /// entity of the main world with a [`FogLight`] component. When the entity also has a
    /// `GlobalTransform`, [`FogLight::position`] is read in the entity's local space (so the
    /// default `Vec3::ZERO` puts the light at the entity's origin, e.g. on the same entity as a
    /// Bevy `PointLight`); without one it is a world position. Bevy's own `PointLight`s are not
    /// read: their photometric intensity has no meaning in the fog's `1/(c + q·d²)` model.
    #[derive(Resource, Clone, Debug, Default, PartialEq)]
    pub struct FogLights(pub Vec<FogLight>);

    fn extract_fog_lights(
        mut lights: ResMut<FogLights>,
        query: Extract<Query<(&FogLight, Option<&GlobalTransform>)>>,
        mut scratch: Local<Vec<FogLight>>,
    ) {
        scratch.clear();
        for (light, transform) in &query {
            let mut l = *light;
            if let Some(t) = transform {
                l.position = t.transform_point(l.position);
            }
            scratch.push(l);
        }
        if lights.0 != *scratch {
            lights.bypass_change_detection().0.clone_from(&scratch);
            lights.set_changed();
        }
    }

    /// Fog: after the main pass, reads the view's depth; Marched fog with
    /// [`crate::noise::NoiseSource::Volume`] reads the shared noise volume.
    impl SfumatoEffect for Fog {
        type Node = FogNode;
        type Scene = FogLights;
        const LABEL: &'static str = "fog";
        const SPAN: &'static str = "sfumato_fog";
        const STAGE: EffectStage = EffectStage::AfterMainPass;
        const READS_DEPTH: bool = true;

        fn noise_request(&self) -> Option<NoiseVolumeDesc> {
            self.volume_request()
        }

        fn create_node(
            &self,
            lights: &FogLights,
            noise: Option<Arc<NoiseVolume>>,
        ) -> Result<FogNode> {
            FogNode::new(*self, &lights.0, noise)
        }

        fn update_node(&self, lights: &FogLights, node: &mut FogNode) -> Result<()> {
            if node.params() != self {
                node.set_params(*self)?;
            }
            if node.lights() != lights.0.as_slice() {
                node.set_lights(&lights.0)?;
            }
            Ok(())
        }

        fn add_scene_systems(render_app: &mut SubApp) {
            render_app.add_systems(ExtractSchedule, extract_fog_lights);
        }
    }
}
