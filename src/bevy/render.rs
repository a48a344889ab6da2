//! Render-world state shared by every wired effect: the shader composer, the shared noise
//! volume, the clock, and the per-effect view states.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_diagnostic::FrameCount;
use bevy_ecs::entity::Entity;
use bevy_ecs::resource::Resource;
use bevy_ecs::system::{Res, ResMut};
use bevy_log::error;
use bevy_render::renderer::{RenderDevice, RenderQueue};
use bevy_render::Extract;
use bevy_time::Time;

use super::stats::SfumatoStats;
use crate::effects::Effect;
use crate::node::Slot;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};
use crate::shader::ShaderComposer;

/// Render-world state shared by all effects. Created empty in `RenderStartup` (so Bevy's
/// device-loss recovery drops the old device's objects and starts over); the composer, the noise
/// volume and the nodes are created lazily, only for what the cameras ask for.
#[derive(Resource, Default)]
pub(crate) struct SfumatoRenderContext {
    composer: Option<ShaderComposer>,
    composer_error: Option<String>,
    pub(crate) noise: Option<Arc<NoiseVolume>>,
    /// Bumped whenever `noise` is replaced or dropped; nodes built with another generation are
    /// rebuilt.
    pub(crate) noise_generation: u64,
    /// The merged request of this frame (filled by the effects' request systems).
    pub(crate) request: Option<NoiseVolumeDesc>,
    noise_failed: Option<NoiseVolumeDesc>,
    /// The slots each view's effects read this frame (filled by the request systems), for
    /// [`crate::node::EffectNode::set_consumed`].
    pub(crate) view_reads: HashMap<Entity, Vec<Slot>>,
    /// The environment cubemap a producer (the sky) made for each view this frame, handed to
    /// the effects after it that read [`Slot::EnvironmentCubemap`].
    pub(crate) view_environment: HashMap<Entity, wgpu::TextureView>,
}

impl SfumatoRenderContext {
    /// The composer, created on first use.
    ///
    /// # Errors
    /// The composer's error message (logged once).
    pub(crate) fn composer(&mut self) -> Result<&mut ShaderComposer, String> {
        if self.composer.is_none() && self.composer_error.is_none() {
            match ShaderComposer::new() {
                Ok(c) => self.composer = Some(c),
                Err(e) => {
                    let msg = format!("sfumato: the shader composer failed: {e}");
                    error!("{msg}");
                    self.composer_error = Some(msg);
                }
            }
        }
        match (&mut self.composer, &self.composer_error) {
            (Some(c), _) => Ok(c),
            (None, Some(e)) => Err(e.clone()),
            (None, None) => Err("sfumato: no shader composer".to_string()),
        }
    }

    /// Records that `view` has an effect reading `slots`.
    pub(crate) fn reads(&mut self, view: Entity, slots: &[Slot]) {
        let v = self.view_reads.entry(view).or_default();
        for s in slots {
            if !v.contains(s) {
                v.push(*s);
            }
        }
    }

    /// Merges one view's request into this frame's.
    pub(crate) fn request(&mut self, desc: NoiseVolumeDesc) {
        self.request = Some(self.request.map_or(desc, |r| r.merge(desc)));
    }
}

/// Creates, replaces or drops the shared noise volume so that it matches this frame's merged
/// request: it exists only while some camera's settings read it, at the largest size and best
/// format any of them asks for.
pub(crate) fn provide_noise(
    mut cx: ResMut<SfumatoRenderContext>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
) {
    let request = cx.request.take();
    let current = cx.noise.as_ref().map(|n| n.desc());
    if request == current {
        return;
    }
    let Some(desc) = request else {
        cx.noise = None;
        cx.noise_generation += 1;
        cx.noise_failed = None;
        return;
    };
    if cx.noise_failed == Some(desc) {
        return;
    }
    let cx = &mut *cx;
    let made = cx
        .composer()
        .and_then(|composer| {
            NoiseVolume::new(device.wgpu_device(), &queue, composer, desc)
                .map_err(|e| e.to_string())
        })
        .map(Arc::new);
    match made {
        Ok(volume) => {
            cx.noise = Some(volume);
            cx.noise_failed = None;
        }
        Err(e) => {
            error!("sfumato: the noise volume {desc:?} could not be created: {e}");
            cx.noise = None;
            cx.noise_failed = Some(desc);
        }
    }
    cx.noise_generation += 1;
}

/// The main world's clock, extracted every frame.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct SfumatoClock {
    pub(crate) time: f64,
    pub(crate) delta: f64,
    pub(crate) frame: u64,
}

pub(crate) fn extract_clock(
    mut clock: ResMut<SfumatoClock>,
    time: Extract<Option<Res<Time>>>,
    frames: Extract<Option<Res<FrameCount>>>,
) {
    if let Some(t) = time.as_deref() {
        clock.time = t.elapsed_secs_f64();
        clock.delta = t.delta_secs_f64();
    }
    clock.frame = frames
        .as_deref()
        .map_or(clock.frame + 1, |f| u64::from(f.0));
}

/// One view's node and what it was built from.
pub(crate) struct ViewState<E: Effect> {
    pub(crate) node: Option<E::Node>,
    /// The settings last handed to the node.
    pub(crate) settings: Option<E>,
    /// The noise generation the node was built with (`None`: it reads no volume).
    pub(crate) noise_generation: Option<u64>,
    /// A depth-only view of the view's depth texture, rebuilt only when the texture changes
    /// (Bevy creates new views of the same cached texture every frame).
    pub(crate) depth: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// Whether the main texture's format can be bound `read_write`, asked of the adapter once
    /// per format.
    pub(crate) read_write: Option<(wgpu::TextureFormat, bool)>,
    /// Whether the device can storage-write `Rg11b10Ufloat` (glow's Rg11b10 chains store their
    /// levels directly), asked of the adapter once.
    pub(crate) rg11b10_storage: Option<bool>,
    /// The standing error, logged once when it first appears.
    pub(crate) error: Option<String>,
}

impl<E: Effect> Default for ViewState<E> {
    fn default() -> Self {
        Self {
            node: None,
            settings: None,
            noise_generation: None,
            depth: None,
            read_write: None,
            rg11b10_storage: None,
            error: None,
        }
    }
}

impl<E: Effect> ViewState<E> {
    /// Records an error; logs it when it differs from the standing one.
    pub(crate) fn fail(&mut self, entity: Entity, message: String) {
        if self.error.as_deref() != Some(message.as_str()) {
            error!("sfumato {} (view {entity}): {message}", E::NAME);
            self.error = Some(message);
        }
    }
}

/// The views of one effect, by render-world view entity. Created empty in `RenderStartup`.
#[derive(Resource)]
pub(crate) struct EffectViews<E: Effect> {
    pub(crate) map: HashMap<Entity, ViewState<E>>,
}

impl<E: Effect> Default for EffectViews<E> {
    fn default() -> Self {
        Self {
            map: HashMap::new(),
        }
    }
}

/// Writes the noise volume's share of the stats.
/// Also forgets this frame's per-view slot reads and produced resources (the next frame's
/// request and pass systems fill them again).
pub(crate) fn record_noise_stats(mut cx: ResMut<SfumatoRenderContext>, stats: Res<SfumatoStats>) {
    // views read this frame keep their (emptied) lists; those not read are dropped
    cx.view_reads.retain(|_, v| {
        let read = !v.is_empty();
        v.clear();
        read
    });
    cx.view_environment.clear();
    let mut s = stats.lock();
    s.noise_volume = cx.noise.is_some();
    s.noise_bytes = cx.noise.as_ref().map_or(0, |n| n.bytes());
    s.pipelines_compiled = cx.composer.as_ref().map_or(0, |c| c.pipelines_created());
    s.frames += 1;
}
