//! The sky in the lab: the f64 reference, a small frame helper (a camera looking somewhere,
//! a depth buffer of background and foreground pixels), the error-against-time sweep, the
//! stiff cases and the showcase frame.

pub mod bench;
pub mod reference;
pub mod showcase;
pub mod stability;

use std::sync::Arc;

use glam::{Mat3, Vec3};
use sfumato::effects::sky::{Sky, SkyNode};
use sfumato::node::{EffectNode, Slot};
use sfumato::noise::NoiseVolume;
use sfumato::shader::ShaderComposer;
use sfumato::View;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::bench::{BenchCase, BenchConfig};
use crate::harness::stability::StabilityCase;
use crate::harness::Offscreen;

/// The sky's entry in the lab's list ([`crate::effects::entries`]).
pub const LAB: crate::effects::LabEffect = crate::effects::LabEffect {
    name: "sky",
    bench: bench_sky,
    stability: stability_cases,
    showcase: showcase::render,
};

/// Stiff and extreme cases of the sky (see [`stability`]).
pub fn stability_cases() -> Vec<StabilityCase> {
    stability::cases()
}

/// Error-against-time sweep of the sky (see [`bench`](mod@bench)).
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_sky(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    bench::run(ctx, cfg, emit)
}

/// A camera at the world origin (+ `height` world units up) looking along `forward` with a
/// vertical field of view `fov_y`, standard or reverse-infinite Z.
pub fn camera(forward: Vec3, fov_y: f32, size: [u32; 2], reverse: bool, height: f64) -> View {
    let f = forward.normalize();
    let up = if f.y.abs() > 0.999 { Vec3::Z } else { Vec3::Y };
    let mut v = View::look_at(Vec3::ZERO, f, fov_y, size, 0.1, 1000.0);
    v.view_rotation = Mat3::from_mat4(glam::camera::rh::view::look_at_mat4(Vec3::ZERO, f, up));
    if reverse {
        let aspect = size[0] as f32 / size[1] as f32;
        v.clip_from_view =
            glam::camera::rh::proj::directx::perspective_infinite_reverse(fov_y, aspect, 0.1);
    }
    v.camera_position.y = height;
    v
}

/// The far-plane depth of `view` (1 with standard Z, 0 with reverse Z).
pub fn far_depth(view: &View) -> f32 {
    if view.depth_grows_with_distance() {
        1.0
    } else {
        0.0
    }
}

/// A frame to draw the sky into: the view, the depth buffer and the colour uploaded first.
pub struct SkyFrame {
    /// Camera and clock.
    pub view: View,
    /// Depth per pixel (row-major).
    pub depth: Vec<f32>,
    /// The host colour before the sky (row-major).
    pub color: Vec<[f32; 4]>,
}

impl SkyFrame {
    /// Every pixel background, the colour a marker (−1 alpha-free grey) the sky replaces.
    pub fn all_sky(view: View) -> Self {
        let n = (view.viewport[0] * view.viewport[1]) as usize;
        Self {
            depth: vec![far_depth(&view); n],
            color: vec![[0.25, 0.5, 0.75, 1.0]; n],
            view,
        }
    }
}

/// A rendered frame: the pixels and the node (for its counters and cubemap).
pub struct Rendered {
    /// Linear HDR pixels, row-major.
    pub pixels: Vec<[f32; 4]>,
    /// The node after the frame.
    pub node: SkyNode,
}

/// The noise volume `sky` asks for, if any.
///
/// # Errors
/// Shader and device errors.
pub fn volume_for(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    sky: &Sky,
) -> Result<Option<Arc<NoiseVolume>>> {
    Ok(match sky.volume_request() {
        Some(d) => Some(Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            composer,
            d,
        )?)),
        None => None,
    })
}

/// Renders `frame` with a fresh node of `sky` into an Rgba32Float target; with `consumed` a
/// [`CubeConsumer`] runs after it (so the sky makes its cubemap).
///
/// # Errors
/// Node, readback and device errors.
pub fn render(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    sky: &Sky,
    frame: &SkyFrame,
    consumed: bool,
) -> Result<Rendered> {
    let volume = volume_for(ctx, composer, sky)?;
    let mut node = SkyNode::new(*sky, volume)?;
    let pixels = render_with(ctx, composer, &mut node, frame, consumed)?;
    Ok(Rendered { pixels, node })
}

/// Renders `frame` with an existing node.
///
/// # Errors
/// Node, readback and device errors.
pub fn render_with(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    node: &mut SkyNode,
    frame: &SkyFrame,
    consumed: bool,
) -> Result<Vec<[f32; 4]>> {
    let [w, h] = frame.view.viewport;
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba32Float, true);
    target.upload(&ctx.queue, &frame.color);
    target.write_depth(&ctx.device, &ctx.queue, composer, &frame.depth)?;
    // a consumer after the sky makes the node produce its cubemap (run_nodes tells it which
    // slots the list reads, as the Scene and the Bevy plugin do)
    let mut consumer = CubeConsumer::default();
    let mut list: Vec<&mut dyn EffectNode> = vec![node];
    if consumed {
        list.push(&mut consumer);
    }
    crate::render::render_once(
        ctx,
        &mut list,
        crate::render::RenderOnce {
            target: &target,
            view: &frame.view,
            composer,
            in_place: None,
        },
    )
}

/// A node that only reads [`Slot::EnvironmentCubemap`] (a stand-in for water): records whether
/// it was handed one.
#[derive(Default)]
pub struct CubeConsumer {
    /// Whether its last `prepare` got an environment cubemap.
    pub got_environment: bool,
}

impl EffectNode for CubeConsumer {
    fn label(&self) -> &'static str {
        "cube_consumer"
    }
    fn inputs(&self) -> &'static [Slot] {
        &[Slot::EnvironmentCubemap]
    }
    fn outputs(&self) -> &'static [Slot] {
        &[]
    }
    fn prepare(
        &mut self,
        _: &mut sfumato::node::PrepareContext<'_>,
        t: &sfumato::FrameTargets<'_>,
    ) -> sfumato::Result<()> {
        self.got_environment = t.environment().is_some();
        Ok(())
    }
    fn encode(
        &mut self,
        _: &mut wgpu::CommandEncoder,
        _: &sfumato::FrameTargets<'_>,
    ) -> sfumato::Result<()> {
        Ok(())
    }
    fn stats(&self) -> sfumato::NodeStats {
        sfumato::NodeStats::default()
    }
}

/// Reads the 6 faces of the node's cubemap (Rgba16Float), face-major then row-major.
///
/// # Errors
/// [`crate::Error::Readback`] when the node has no cubemap or mapping fails.
pub fn read_cubemap(ctx: &HeadlessContext, node: &SkyNode) -> Result<Vec<Vec<[f32; 4]>>> {
    let t = node
        .cubemap_texture()
        .ok_or_else(|| crate::Error::Readback("the sky node has no cubemap".into()))?;
    let n = t.width();
    let row = n * 8;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sky cubemap readback"),
        size: u64::from(padded) * u64::from(n) * 6,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(n),
            },
        },
        wgpu::Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: 6,
        },
    );
    ctx.queue.submit([enc.finish()]);
    let data = crate::readback::map_buffer(&ctx.device, &buf)?;
    let mut faces = Vec::new();
    for f in 0..6usize {
        let mut bytes = Vec::with_capacity((row * n) as usize);
        for r in 0..n as usize {
            let start = (f * n as usize + r) * padded as usize;
            bytes.extend_from_slice(&data[start..start + row as usize]);
        }
        faces.push(crate::readback::decode_rgba(t.format(), &bytes)?);
    }
    Ok(faces)
}

/// The direction of texel `(x, y)` of cube face `face` (wgpu / Vulkan conventions: faces
/// +X, −X, +Y, −Y, +Z, −Z; `s, t` in \[−1, 1\] from the texel centre).
pub fn cube_direction(face: usize, x: u32, y: u32, n: u32) -> glam::DVec3 {
    let s = (f64::from(x) + 0.5) / f64::from(n) * 2.0 - 1.0;
    let t = (f64::from(y) + 0.5) / f64::from(n) * 2.0 - 1.0;
    let d = match face {
        0 => glam::DVec3::new(1.0, -t, -s),
        1 => glam::DVec3::new(-1.0, -t, s),
        2 => glam::DVec3::new(s, 1.0, t),
        3 => glam::DVec3::new(s, -1.0, -t),
        4 => glam::DVec3::new(s, -t, 1.0),
        _ => glam::DVec3::new(-s, -t, -1.0),
    };
    d.normalize()
}
