//! [`render_once`]: the one-frame headless render (upload, prepare, encode, submit, read back)
//! that every test and tool uses instead of writing it by hand.

use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::View;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::Offscreen;

/// One frame to render: the target (with its uploaded color and depth), the view and the
/// composer. Build it, then call [`render_once`].
pub struct RenderOnce<'a> {
    /// The offscreen target the nodes draw into (color uploaded, depth written beforehand).
    pub target: &'a Offscreen,
    /// The frame's camera and clock.
    pub view: &'a View,
    /// The shader composer the nodes compile with.
    pub composer: &'a mut ShaderComposer,
}

/// Prepares and encodes `nodes` in order into one encoder against `frame.target`, submits,
/// waits, checks the device's error log and reads the color back (linear, row-major).
///
/// # Errors
/// Node errors, device validation errors raised during the frame, readback errors.
pub fn render_once(
    ctx: &HeadlessContext,
    nodes: &mut [Box<dyn EffectNode>],
    frame: RenderOnce<'_>,
) -> Result<Vec<[f32; 4]>> {
    let targets = frame.target.targets()?;
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("render_once"),
        });
    let mut cx = PrepareContext {
        device: &ctx.device,
        queue: &ctx.queue,
        composer: frame.composer,
        view: frame.view,
    };
    run_nodes(nodes, &mut cx, &mut encoder, &targets)?;
    ctx.queue.submit([encoder.finish()]);
    ctx.check_errors()?;
    frame.target.read(&ctx.device, &ctx.queue)
}
