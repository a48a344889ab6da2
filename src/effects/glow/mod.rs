//! Glow (work in progress).

use std::sync::Arc;

use bevy_ecs::world::World;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::stability::StabilityCase;
use crate::node::EffectNode;
use crate::noise::{NoiseVolume, NoiseVolumeDesc};
use crate::scene::SceneEffect;

/// The glow effect as the scene builder sees it.
pub struct GlowSceneEffect;

impl SceneEffect for GlowSceneEffect {
    fn name(&self) -> &'static str {
        "glow"
    }
    fn noise_request(&self, _world: &mut World) -> Result<Option<NoiseVolumeDesc>> {
        Ok(None)
    }
    fn build(
        &self,
        _world: &mut World,
        _device: &wgpu::Device,
        _noise: Option<&Arc<NoiseVolume>>,
    ) -> Result<Vec<Box<dyn EffectNode>>> {
        Ok(Vec::new())
    }
}

/// Stiff and extreme cases of the glow effect.
pub fn stability_cases() -> Vec<StabilityCase> {
    Vec::new()
}

/// Error-against-time sweep of the glow effect.
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_glow(
    _ctx: &HeadlessContext,
    _cfg: &BenchConfig,
    _emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    Ok(())
}
