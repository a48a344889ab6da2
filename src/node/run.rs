//! Running nodes without a render graph: [`check_inputs`], [`run_nodes`] (prepare all, then
//! encode all, handing produced resources to later nodes) and [`encode_scoped`].

use std::borrow::BorrowMut;
use std::marker::PhantomData;

use super::{EffectNode, FrameTargets, PrepareContext, Slot};
use crate::error::{Error, Result};

/// Checks that `targets` provide everything in `inputs` that lives in the frame.
///
/// # Errors
/// [`Error::MissingInput`] naming the first absent slot; [`Error::InvalidTarget`] for a depth
/// view that is not a sampled depth texture of the color's size.
pub fn check_inputs(node: &'static str, inputs: &[Slot], targets: &FrameTargets<'_>) -> Result<()> {
    for s in inputs {
        if *s != Slot::Depth {
            continue;
        }
        let Some(depth) = targets.depth() else {
            return Err(Error::MissingInput { node, slot: *s });
        };
        let t = depth.texture();
        if !t.format().is_depth_stencil_format()
            || !t.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING)
            || (t.width(), t.height()) != (targets.width(), targets.height())
        {
            return Err(Error::InvalidTarget {
                target: "depth",
                reason: "a depth texture with TEXTURE_BINDING, of the color's size",
                got: format!(
                    "{:?} {}x{} {:?}",
                    t.format(),
                    t.width(),
                    t.height(),
                    t.usage()
                ),
            });
        }
    }
    Ok(())
}

/// Runs `nodes` in order for hosts without a render graph: prepares all, then encodes all into
/// `encoder`, each inside a timing scope named by its label when the targets carry a profiler.
/// Boxed nodes (`Box<dyn EffectNode>`) and borrowed ones (`&mut dyn EffectNode`) both work. As
/// in [`crate::Scene::render`], a resource a node produces (the sky's environment cubemap) goes
/// to the later nodes that read it, and each node learns which slots the list reads
/// ([`EffectNode::set_consumed`]).
///
/// # Errors
/// The first error a node returns; nothing is encoded if any `prepare` fails.
pub fn run_nodes<'n, N: BorrowMut<dyn EffectNode + 'n>>(
    nodes: &mut [N],
    cx: &mut PrepareContext<'_>,
    encoder: &mut wgpu::CommandEncoder,
    targets: &FrameTargets<'_>,
) -> Result<()> {
    struct Slice<'s, 'n, N>(&'s mut [N], PhantomData<&'n ()>);
    impl<'n, N: BorrowMut<dyn EffectNode + 'n>> NodeList for Slice<'_, 'n, N> {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn get(&mut self, i: usize) -> &mut dyn EffectNode {
            self.0[i].borrow_mut()
        }
    }
    run_ordered(&mut Slice(nodes, PhantomData), cx, encoder, targets)
}

/// Nodes in run order, reached one at a time (a [`crate::Scene`] keeps them per effect).
pub(crate) trait NodeList {
    fn len(&self) -> usize;
    fn get(&mut self, i: usize) -> &mut dyn EffectNode;
}

/// The slots read by the nodes of `list`, each once (at most one of each [`Slot`]).
fn consumed(list: &mut dyn NodeList) -> ([Slot; 8], usize) {
    let mut out = [Slot::HdrColor; 8];
    let mut n = 0;
    for i in 0..list.len() {
        for s in list.get(i).inputs() {
            if !out[..n].contains(s) && n < out.len() {
                out[n] = *s;
                n += 1;
            }
        }
    }
    (out, n)
}

/// Prepares every node of `list` in order, then encodes them: tells each node which slots the
/// view's nodes read ([`EffectNode::set_consumed`]) and hands an environment cubemap a node
/// produced ([`EffectNode::output`]) to the nodes after it that read
/// [`Slot::EnvironmentCubemap`] (in place of the host's, if any).
pub(crate) fn run_ordered(
    list: &mut dyn NodeList,
    cx: &mut PrepareContext<'_>,
    encoder: &mut wgpu::CommandEncoder,
    targets: &FrameTargets<'_>,
) -> Result<()> {
    let (slots, n) = consumed(list);
    // the environment node `i` reads: the latest one produced before it, else the host's
    let handed = |node: &dyn EffectNode, produced: &Option<wgpu::TextureView>| {
        node.inputs()
            .contains(&Slot::EnvironmentCubemap)
            .then(|| produced.clone())
            .flatten()
    };
    let mut produced: Option<wgpu::TextureView> = None;
    for i in 0..list.len() {
        let node = list.get(i);
        node.set_consumed(&slots[..n]);
        let env = handed(node, &produced);
        let t = env
            .as_ref()
            .map_or(*targets, |v| targets.with_environment(v));
        check_inputs(node.label(), node.inputs(), &t)?;
        node.prepare(cx, &t)?;
        if let Some(v) = node.output(Slot::EnvironmentCubemap) {
            produced = Some(v);
        }
    }
    // encode sees the same targets as prepare: outputs are what each `prepare` left
    produced = None;
    for i in 0..list.len() {
        let node = list.get(i);
        let env = handed(node, &produced);
        let t = env
            .as_ref()
            .map_or(*targets, |v| targets.with_environment(v));
        encode_scoped(node, encoder, &t)?;
        if let Some(v) = node.output(Slot::EnvironmentCubemap) {
            produced = Some(v);
        }
    }
    Ok(())
}

/// Encodes `node` inside a timing scope named by its label when the targets carry a profiler
/// (its passes then appear as `label/pass`), directly otherwise.
///
/// # Errors
/// The node's `encode` error.
pub fn encode_scoped(
    node: &mut dyn EffectNode,
    encoder: &mut wgpu::CommandEncoder,
    targets: &FrameTargets<'_>,
) -> Result<()> {
    match targets.profiler() {
        Some(p) => {
            let q = p
                .begin_query(node.label(), encoder)
                .with_parent(targets.parent_scope());
            let r = node.encode(encoder, &targets.with_parent_scope(&q));
            p.end_query(encoder, q);
            r
        }
        None => node.encode(encoder, targets),
    }
}
