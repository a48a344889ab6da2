//! What the plugin has created, readable from the main world and the render world.

use std::sync::{Arc, Mutex, MutexGuard};

use bevy_ecs::resource::Resource;

use crate::node::NodeStats;

/// One wired effect's share of [`SfumatoStatsSnapshot`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EffectStats {
    /// The effect's [`crate::effects::Effect::NAME`].
    pub label: &'static str,
    /// Views (cameras) that carry the effect's settings this frame.
    pub views: usize,
    /// Nodes alive (≤ `views`; a view whose node failed to build has none).
    pub nodes: usize,
    /// Sum of the nodes' [`NodeStats`] (pipelines, GPU bytes, passes per frame).
    pub node: NodeStats,
    /// The last error of any of its views (also logged once through `bevy_log::error!`), if
    /// one is still standing.
    pub error: Option<String>,
}

/// A copy of the plugin's render-world state after the last rendered frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SfumatoStatsSnapshot {
    /// One entry per wired effect, in the order the effect plugins were added (entries appear
    /// after the first rendered frame).
    pub effects: Vec<EffectStats>,
    /// Whether the shared noise volume exists.
    pub noise_volume: bool,
    /// Bytes of the shared noise volume (0 when absent).
    pub noise_bytes: u64,
    /// Frames rendered since the plugin started.
    pub frames: u64,
    /// Pipelines compiled by the plugin's shared composer (one per device): every view of an
    /// effect uses the same pipelines, so a second camera with the same settings adds none.
    pub pipelines_compiled: u64,
}

impl SfumatoStatsSnapshot {
    /// The entry of the effect labelled `label`, if the plugin has rendered it.
    pub fn effect(&self, label: &str) -> Option<&EffectStats> {
        self.effects.iter().find(|e| e.label == label)
    }

    /// Pipelines the nodes hold over all effects (a pipeline shared by two views counts twice;
    /// [`SfumatoStatsSnapshot::pipelines_compiled`] counts it once).
    pub fn pipelines(&self) -> usize {
        self.effects.iter().map(|e| e.node.pipelines).sum()
    }

    /// GPU bytes over all effects plus the noise volume.
    pub fn gpu_bytes(&self) -> u64 {
        self.effects.iter().map(|e| e.node.gpu_bytes).sum::<u64>() + self.noise_bytes
    }

    /// Nodes over all effects.
    pub fn nodes(&self) -> usize {
        self.effects.iter().map(|e| e.nodes).sum()
    }
}

/// The plugin's stats, the same handle in the main world and in the render world (the render
/// world writes it in `RenderSystems::Cleanup` of every frame).
#[derive(Resource, Clone, Debug, Default)]
pub struct SfumatoStats(Arc<Mutex<SfumatoStatsSnapshot>>);

impl SfumatoStats {
    /// A copy of the stats after the last rendered frame.
    pub fn snapshot(&self) -> SfumatoStatsSnapshot {
        self.lock().clone()
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, SfumatoStatsSnapshot> {
        // A panic elsewhere while holding the lock leaves plain data behind: keep using it.
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}
