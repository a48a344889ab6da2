//! [`render_once`]: the one-frame headless render (prepare, encode, submit, read back) that
//! the lab's tests and tools use instead of writing it by hand.

use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::shader::ShaderComposer;
use sfumato::View;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::Offscreen;

/// One frame to render: the target (its color uploaded and its depth written beforehand), the
/// view and the composer. Build it, then call [`render_once`].
pub struct RenderOnce<'a> {
    /// The offscreen target the nodes draw into.
    pub target: &'a Offscreen,
    /// The frame's camera and clock.
    pub view: &'a View,
    /// The shader composer the nodes compile with.
    pub composer: &'a mut ShaderComposer,
    /// Overrides the target's `read_write` declaration (`Some(false)`: the copy path). Default
    /// `None`: as [`Offscreen::targets`] declares it.
    pub in_place: Option<bool>,
}

/// Checks, prepares and encodes `nodes` in order into one encoder against `frame.target`
/// ([`sfumato::node::run_nodes`]: a produced environment cubemap reaches the later nodes),
/// submits, reads the color back (linear, row-major) and checks the device's error log.
///
/// # Errors
/// Node errors, device validation errors raised during the frame, readback errors.
pub fn render_once(
    ctx: &HeadlessContext,
    nodes: &mut [&mut dyn EffectNode],
    frame: RenderOnce<'_>,
) -> Result<Vec<[f32; 4]>> {
    let mut targets = frame.target.targets()?;
    if let Some(on) = frame.in_place {
        targets = targets.with_color_read_write(on && frame.target.read_write);
    }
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
    let out = frame.target.read(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(out)
}
