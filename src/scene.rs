//! The scene: a `bevy_ecs::World` whose components and resources are effect parameters. The
//! builder reads the world and creates only the nodes of the effects present and the resources
//! they need: an empty world creates nothing, and the noise volume exists only if a present
//! effect reads it (at the largest size and best format any of them asks for).

use std::sync::Arc;

use bevy_ecs::world::World;

use crate::error::Result;
use crate::node::{run_nodes, EffectNode, FrameTargets, NodeStats, PrepareContext};
use crate::noise::{NoiseProbe, NoiseProbeNode, NoiseVolume, NoiseVolumeDesc};
use crate::shader::ShaderComposer;
use crate::view::View;

/// One kind of effect as the scene builder sees it. Each effect module implements it and is
/// listed in [`registry`] behind its cargo feature.
pub trait SceneEffect: Sync {
    /// Effect name.
    fn name(&self) -> &'static str;
    /// Validates the effect's parameters in `world` and returns the noise volume it needs, if
    /// any. Called for every effect before any GPU work.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] for invalid parameters.
    fn noise_request(&self, world: &mut World) -> Result<Option<NoiseVolumeDesc>>;
    /// Creates the nodes for what `world` contains (none if the effect is absent).
    ///
    /// # Errors
    /// Shader or parameter errors.
    fn build(
        &self,
        world: &mut World,
        device: &wgpu::Device,
        noise: Option<&Arc<NoiseVolume>>,
    ) -> Result<Vec<Box<dyn EffectNode>>>;
}

/// The noise probe as a scene effect: one node per [`NoiseProbe`] entity.
struct ProbeEffect;

impl SceneEffect for ProbeEffect {
    fn name(&self) -> &'static str {
        "noise_probe"
    }

    fn noise_request(&self, world: &mut World) -> Result<Option<NoiseVolumeDesc>> {
        let mut q = world.query::<&NoiseProbe>();
        let mut req: Option<NoiseVolumeDesc> = None;
        for p in q.iter(world) {
            p.validate()?;
            if let Some(r) = p.volume_request() {
                req = Some(req.map_or(r, |a| a.merge(r)));
            }
        }
        Ok(req)
    }

    fn build(
        &self,
        world: &mut World,
        _device: &wgpu::Device,
        noise: Option<&Arc<NoiseVolume>>,
    ) -> Result<Vec<Box<dyn EffectNode>>> {
        let mut q = world.query::<&NoiseProbe>();
        q.iter(world)
            .map(|p| {
                let vol = p.volume_request().and(noise.cloned());
                Ok(Box::new(NoiseProbeNode::new(*p, vol)?) as Box<dyn EffectNode>)
            })
            .collect()
    }
}

/// Every effect compiled in, in render order.
pub fn registry() -> Vec<&'static dyn SceneEffect> {
    #[allow(unused_mut)]
    let mut v: Vec<&'static dyn SceneEffect> = vec![&ProbeEffect];
    #[cfg(feature = "fog")]
    v.push(&crate::effects::fog::FogSceneEffect);
    #[cfg(feature = "glow")]
    v.push(&crate::effects::glow::GlowSceneEffect);
    v
}

/// The nodes and shared resources built from a world.
pub struct Scene {
    composer: ShaderComposer,
    nodes: Vec<Box<dyn EffectNode>>,
    noise: Option<Arc<NoiseVolume>>,
}

impl Scene {
    /// Reads `world` and creates the nodes of the effects present plus the resources they need.
    /// All parameters are validated before any GPU object is created.
    ///
    /// # Errors
    /// The first parameter, shader or resource error.
    pub fn build(world: &mut World, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        let effects = registry();
        let mut request: Option<NoiseVolumeDesc> = None;
        for e in &effects {
            if let Some(r) = e.noise_request(world)? {
                r.validate()?;
                request = Some(request.map_or(r, |a| a.merge(r)));
            }
        }
        let mut composer = ShaderComposer::new()?;
        let noise = match request {
            Some(desc) => Some(Arc::new(NoiseVolume::new(
                device,
                queue,
                &mut composer,
                desc,
            )?)),
            None => None,
        };
        let mut nodes = Vec::new();
        for e in &effects {
            nodes.extend(e.build(world, device, noise.as_ref())?);
        }
        Ok(Self {
            composer,
            nodes,
            noise,
        })
    }

    /// The shared noise volume, if a present effect reads it.
    pub fn noise_volume(&self) -> Option<&NoiseVolume> {
        self.noise.as_deref()
    }

    /// The nodes, in render order.
    pub fn nodes(&self) -> &[Box<dyn EffectNode>] {
        &self.nodes
    }

    /// The nodes, mutable (to change parameters between frames).
    pub fn nodes_mut(&mut self) -> &mut [Box<dyn EffectNode>] {
        &mut self.nodes
    }

    /// Totals over all nodes plus the noise volume's bytes; `noise_volume` says whether it exists.
    pub fn stats(&self) -> NodeStats {
        let mut s = self
            .nodes
            .iter()
            .fold(NodeStats::default(), |a, n| a + n.stats());
        s.noise_volume = self.noise.is_some();
        s.gpu_bytes += self.noise.as_ref().map_or(0, |n| n.bytes());
        s
    }

    /// Prepares and encodes every node in order into `encoder`.
    ///
    /// # Errors
    /// The first node error.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &View,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        let mut cx = PrepareContext {
            device,
            queue,
            composer: &mut self.composer,
            view,
        };
        run_nodes(&mut self.nodes, &mut cx, encoder, targets)
    }
}
