//! The scene: a `bevy_ecs::World` whose components are effect settings (on view entities) and
//! effect inputs (fog lights on their own entities). [`Scene::build`] reads the world and
//! creates only the nodes of the effects present and the resources they need: an empty world
//! creates nothing, and the noise volume exists only if a present effect reads it (at the
//! largest size and best format any of them asks for). [`Scene::update`] re-reads a changed
//! world each frame: changed settings and inputs go to the existing nodes (no pipeline is
//! rebuilt); nodes are created or dropped only when entities gain or lose an effect, and the
//! noise volume is replaced only when the request changes.
//!
//! Nodes run in the order of their slots (a node writing a slot runs before the nodes reading
//! it) and otherwise in [`Stage`] order (DESIGN "The frame"), then registry and entity order.

use std::any::Any;
use std::sync::Arc;

use bevy_ecs::entity::Entity;
use bevy_ecs::world::World;

use crate::effects::registry::{self, Visitor};
use crate::effects::{Effect, Stage};
use crate::error::Result;
use crate::node::{
    run_ordered, EffectNode, FrameTargets, NodeList, NodeStats, PrepareContext, Slot,
};
use crate::noise::{NoiseVolume, NoiseVolumeDesc};
use crate::shader::ShaderComposer;
use crate::view::View;

/// One registered effect's part of the scene (type-erased over [`Effect`]).
trait Entry: Send + Sync {
    /// Reads settings and inputs from `world` and validates them; returns the noise request.
    fn read(&mut self, world: &mut World) -> Result<Option<NoiseVolumeDesc>>;
    /// Creates or updates the nodes for what [`Entry::read`] saw. `rebuild_noise`: the noise
    /// volume changed, so nodes that read it are created anew.
    fn apply(&mut self, noise: Option<&Arc<NoiseVolume>>, rebuild_noise: bool) -> Result<()>;
    fn len(&self) -> usize;
    fn stage(&self) -> Stage;
    fn slots(&self, i: usize) -> (&'static [Slot], &'static [Slot]);
    fn node(&self, i: usize) -> &dyn EffectNode;
    fn node_mut(&mut self, i: usize) -> &mut dyn EffectNode;
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

struct ViewNode<E: Effect> {
    entity: Entity,
    settings: E,
    node: E::Node,
}

struct TypedEntry<E: Effect> {
    /// What the world holds now (read by [`Entry::read`]).
    seen: Vec<(Entity, E)>,
    inputs: E::Inputs,
    /// The nodes, built from `seen` and `applied_inputs`.
    views: Vec<ViewNode<E>>,
    applied_inputs: E::Inputs,
}

impl<E: Effect> Default for TypedEntry<E> {
    fn default() -> Self {
        Self {
            seen: Vec::new(),
            inputs: E::Inputs::default(),
            views: Vec::new(),
            applied_inputs: E::Inputs::default(),
        }
    }
}

impl<E: Effect> Entry for TypedEntry<E> {
    fn read(&mut self, world: &mut World) -> Result<Option<NoiseVolumeDesc>> {
        self.seen.clear();
        let mut q = world.query::<(Entity, &E)>();
        self.seen.extend(q.iter(world).map(|(e, s)| (e, s.clone())));
        if self.seen.is_empty() {
            self.inputs = E::Inputs::default();
            return Ok(None);
        }
        E::gather(world, &mut self.inputs);
        let mut req: Option<NoiseVolumeDesc> = None;
        for (_, s) in &self.seen {
            s.validate(&self.inputs)?;
            if let Some(r) = s.noise_request() {
                r.validate()?;
                req = Some(req.map_or(r, |a| a.merge(r)));
            }
        }
        Ok(req)
    }

    fn apply(&mut self, noise: Option<&Arc<NoiseVolume>>, rebuild_noise: bool) -> Result<()> {
        let same_entities = self.views.len() == self.seen.len()
            && self.views.iter().zip(&self.seen).all(|(v, (e, s))| {
                v.entity == *e && v.settings.noise_request() == s.noise_request()
            });
        let noise_readers = self.seen.iter().any(|(_, s)| s.noise_request().is_some());
        if !same_entities || (rebuild_noise && noise_readers) {
            let mut views = Vec::with_capacity(self.seen.len());
            for (entity, s) in &self.seen {
                let vol = s.noise_request().and(noise.cloned());
                views.push(ViewNode {
                    entity: *entity,
                    settings: s.clone(),
                    node: s.create(&self.inputs, vol)?,
                });
            }
            self.views = views;
        } else {
            let inputs_changed = self.applied_inputs != self.inputs;
            for (v, (_, s)) in self.views.iter_mut().zip(&self.seen) {
                if inputs_changed || v.settings != *s {
                    s.update(&self.inputs, &mut v.node)?;
                    v.settings = s.clone();
                }
            }
        }
        self.applied_inputs.clone_from(&self.inputs);
        Ok(())
    }

    fn len(&self) -> usize {
        self.views.len()
    }

    fn stage(&self) -> Stage {
        E::STAGE
    }

    fn slots(&self, i: usize) -> (&'static [Slot], &'static [Slot]) {
        let s = &self.views[i].settings;
        (s.reads(), s.writes())
    }

    fn node(&self, i: usize) -> &dyn EffectNode {
        &self.views[i].node
    }

    fn node_mut(&mut self, i: usize) -> &mut dyn EffectNode {
        &mut self.views[i].node
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

/// The nodes and shared resources built from a world.
pub struct Scene {
    composer: ShaderComposer,
    entries: Vec<Box<dyn Entry>>,
    noise: Option<Arc<NoiseVolume>>,
    noise_request: Option<NoiseVolumeDesc>,
    /// (entry, view) of every node, in run order.
    order: Vec<(usize, usize)>,
}

impl Scene {
    /// Reads `world` and creates the nodes of the effects present plus the resources they need.
    /// All parameters are validated before any GPU object is created.
    ///
    /// # Errors
    /// The first parameter, shader or resource error.
    pub fn build(world: &mut World, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self> {
        struct Collect(Vec<Box<dyn Entry>>);
        impl Visitor for Collect {
            fn visit<E: Effect>(&mut self) {
                self.0.push(Box::new(TypedEntry::<E>::default()));
            }
        }
        let mut c = Collect(Vec::new());
        registry::for_each(&mut c);
        let mut scene = Self {
            composer: ShaderComposer::new()?,
            entries: c.0,
            noise: None,
            noise_request: None,
            order: Vec::new(),
        };
        scene.update(world, device, queue)?;
        Ok(scene)
    }

    /// Re-reads `world`: hands changed settings and inputs to the existing nodes, creates nodes
    /// for entities that gained an effect and drops those of entities that lost it, and
    /// replaces the noise volume only when the request changed. Call it each frame the world
    /// may have changed (it allocates nothing on the GPU when only values changed).
    ///
    /// # Errors
    /// The first parameter, shader or resource error; on an error the scene keeps its nodes
    /// but those of the effect that failed may hold the previous parameters.
    pub fn update(
        &mut self,
        world: &mut World,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<()> {
        let mut request: Option<NoiseVolumeDesc> = None;
        for e in &mut self.entries {
            if let Some(r) = e.read(world)? {
                request = Some(request.map_or(r, |a| a.merge(r)));
            }
        }
        let rebuild_noise = request != self.noise_request;
        if rebuild_noise {
            self.noise = match request {
                Some(desc) => Some(Arc::new(NoiseVolume::new(
                    device,
                    queue,
                    &mut self.composer,
                    desc,
                )?)),
                None => None,
            };
            self.noise_request = request;
        }
        for e in &mut self.entries {
            e.apply(self.noise.as_ref(), rebuild_noise)?;
        }
        self.order = self.run_order();
        Ok(())
    }

    fn run_order(&self) -> Vec<(usize, usize)> {
        let mut all: Vec<(Stage, usize, usize)> = Vec::new();
        for (ei, e) in self.entries.iter().enumerate() {
            for vi in 0..e.len() {
                all.push((e.stage(), ei, vi));
            }
        }
        all.sort();
        let nodes: Vec<_> = all
            .iter()
            .map(|&(st, e, v)| {
                let (r, w) = self.entries[e].slots(v);
                (st, r, w)
            })
            .collect();
        run_order(&nodes)
            .into_iter()
            .map(|i| (all[i].1, all[i].2))
            .collect()
    }

    /// The shared noise volume, if a present effect reads it.
    pub fn noise_volume(&self) -> Option<&NoiseVolume> {
        self.noise.as_deref()
    }

    /// The nodes, in run order.
    pub fn nodes(&self) -> Vec<&dyn EffectNode> {
        self.order
            .iter()
            .map(|&(e, v)| self.entries[e].node(v))
            .collect()
    }

    /// The node of effect `E` on `entity`, to call its own methods between frames. Changing
    /// the world and calling [`Scene::update`] is the usual way; a node changed here keeps its
    /// state until the world's settings for it change.
    pub fn node_mut<E: Effect>(&mut self, entity: Entity) -> Option<&mut E::Node> {
        self.entries.iter_mut().find_map(|e| {
            let t = e.as_any_mut().downcast_mut::<TypedEntry<E>>()?;
            t.views
                .iter_mut()
                .find(|v| v.entity == entity)
                .map(|v| &mut v.node)
        })
    }

    /// Totals over all nodes plus the noise volume's bytes; `noise_volume` says whether it exists.
    pub fn stats(&self) -> NodeStats {
        let mut s = self
            .nodes()
            .iter()
            .fold(NodeStats::default(), |a, n| a + n.stats());
        s.noise_volume = self.noise.is_some();
        s.gpu_bytes += self.noise.as_ref().map_or(0, |n| n.bytes());
        s
    }

    /// Prepares every node in run order, then encodes them into `encoder`, each inside a
    /// timing scope named by its label when the targets carry a profiler. A resource a node
    /// produces (the sky's environment cubemap) goes to the nodes after it that read it, in
    /// place of one the host put in `targets`; each node learns which slots the scene's nodes
    /// read ([`EffectNode::set_consumed`]), so a producer makes only what is consumed.
    ///
    /// # Errors
    /// The first node error; nothing is encoded if any `prepare` fails.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &View,
        encoder: &mut wgpu::CommandEncoder,
        targets: &FrameTargets<'_>,
    ) -> Result<()> {
        struct Ordered<'s> {
            entries: &'s mut [Box<dyn Entry>],
            order: &'s [(usize, usize)],
        }
        impl NodeList for Ordered<'_> {
            fn len(&self) -> usize {
                self.order.len()
            }
            fn get(&mut self, i: usize) -> &mut dyn EffectNode {
                let (e, v) = self.order[i];
                self.entries[e].node_mut(v)
            }
        }
        let mut cx = PrepareContext {
            device,
            queue,
            composer: &mut self.composer,
            view,
        };
        let mut list = Ordered {
            entries: &mut self.entries,
            order: &self.order,
        };
        run_ordered(&mut list, &mut cx, encoder, targets)
    }
}

/// The run order of `nodes` (stage, reads, writes), given in priority order: a node that
/// writes a slot other than the shared [`Slot::HdrColor`] runs before every node reading it;
/// otherwise priority order. Each node in priority order is placed after its producers (placed
/// first, recursively, in priority order), so a consumer pulls its producer forward rather than
/// letting later stages overtake it; a cycle is broken at the node that closes it.
fn run_order(nodes: &[(Stage, &[Slot], &[Slot])]) -> Vec<usize> {
    fn place(
        i: usize,
        nodes: &[(Stage, &[Slot], &[Slot])],
        state: &mut [u8],
        out: &mut Vec<usize>,
    ) {
        if state[i] != 0 {
            return; // placed (2) or on the current path (1: a cycle)
        }
        state[i] = 1;
        for j in 0..nodes.len() {
            let feeds = nodes[j]
                .2
                .iter()
                .any(|s| *s != Slot::HdrColor && nodes[i].1.contains(s));
            if j != i && feeds {
                place(j, nodes, state, out);
            }
        }
        state[i] = 2;
        out.push(i);
    }
    let mut state = vec![0u8; nodes.len()];
    let mut out = Vec::with_capacity(nodes.len());
    for i in 0..nodes.len() {
        place(i, nodes, &mut state, &mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn producers_run_before_consumers_then_stage_order() {
        use Slot::*;
        // water (reads the cubemap) listed before sky (writes it): the sky runs first
        let water: (Stage, &[Slot], &[Slot]) = (
            Stage::Water,
            &[HdrColor, EnvironmentCubemap, Depth],
            &[HdrColor],
        );
        let sky: (Stage, &[Slot], &[Slot]) = (
            Stage::Sky,
            &[HdrColor, Depth],
            &[HdrColor, EnvironmentCubemap],
        );
        let glow: (Stage, &[Slot], &[Slot]) = (Stage::Glow, &[HdrColor], &[HdrColor]);
        let fog: (Stage, &[Slot], &[Slot]) = (Stage::Fog, &[HdrColor, ShadowMap], &[HdrColor]);
        let shadows: (Stage, &[Slot], &[Slot]) = (Stage::Shadows, &[Depth], &[ShadowMap]);
        assert_eq!(run_order(&[water, sky, glow]), vec![1, 0, 2]);
        // only the HDR color shared: priority order kept
        assert_eq!(run_order(&[glow, fog]), vec![0, 1]);
        // fog reads the shadow map: shadows first wherever they are listed
        assert_eq!(run_order(&[fog, glow, shadows]), vec![2, 0, 1]);
        // a cycle is broken where it closes, every node still runs once
        let a: (Stage, &[Slot], &[Slot]) = (Stage::Fog, &[ShadowMap], &[Visibility]);
        let b: (Stage, &[Slot], &[Slot]) = (Stage::Fog, &[Visibility], &[ShadowMap]);
        assert_eq!(run_order(&[a, b]), vec![1, 0]);
        assert!(run_order(&[]).is_empty());
    }
}
