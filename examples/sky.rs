//! The smallest host of the sky node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a field and a wall), then the procedural sky
//! (scattered clouds over a Hillaire atmosphere) on every background pixel, and a PNG.
//!
//! `cargo run --example sky [-- --size 960x540 --out DIR]` → `DIR/sky.png`
//! (default `target/examples/sky.png`).

mod host;

use std::sync::Arc;

use sfumato::effects::sky::{Sky, SkyNode};
use sfumato::glam::Vec3;
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::noise::NoiseVolume;
use sfumato::shader::ShaderComposer;
use sfumato::wgpu::util::DeviceExt;
use sfumato::{wgpu, FrameTargets, View};

/// The host's own scene shader: world-space triangles with a colour, depth-tested.
const SCENE: &str = "
struct U { clip_from_world: mat4x4<f32> }
@group(0) @binding(0) var<uniform> u: U;
struct V { @builtin(position) pos: vec4<f32>, @location(0) color: vec3<f32> }
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) c: vec3<f32>) -> V {
    return V(u.clip_from_world * vec4<f32>(p, 1.0), c);
}
@fragment fn fs(v: V) -> @location(0) vec4<f32> { return vec4<f32>(v.color, 1.0); }
";

/// A quad as two triangles: corners `a, b, c, d` in order, one colour.
fn quad(v: &mut Vec<[f32; 6]>, [a, b, c, d]: [[f32; 3]; 4], col: [f32; 3]) {
    for p in [a, b, c, a, c, d] {
        v.push([p[0], p[1], p[2], col[0], col[1], col[2]]);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ((width, height), dir) = host::args((960, 540));
    let out = dir.join("sky.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame (cleared to magenta: every pixel left is geometry or sky) and a depth
    // buffer the sky samples (TEXTURE_BINDING) to find the background pixels.
    let clear = [1.0f32, 0.0, 1.0, 1.0];
    let frame = host.hdr_frame(width, height, &vec![clear; (width * height) as usize]);
    let color = frame.create_view(&Default::default());
    let depth = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("host depth"),
        size: frame.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let depth_view = depth.create_view(&Default::default());

    // The camera, once: the host's raster pass and the sky node read the same View.
    let view = View {
        time: 30.0,
        ..View::look_at(
            Vec3::new(0.0, 1.7, 6.0),
            Vec3::new(0.0, 4.0, -20.0),
            1.2,
            [width, height],
            0.1,
            500.0,
        )
    };

    // The host's own pass: a field and a low wall; the rest of the frame is background.
    let mut tris = Vec::new();
    quad(
        &mut tris,
        [
            [-400.0, 0.0, 20.0],
            [400.0, 0.0, 20.0],
            [400.0, 0.0, -400.0],
            [-400.0, 0.0, -400.0],
        ],
        [0.05, 0.08, 0.03],
    );
    quad(
        &mut tris,
        [
            [-12.0, 0.0, -30.0],
            [4.0, 0.0, -30.0],
            [4.0, 3.0, -30.0],
            [-12.0, 3.0, -30.0],
        ],
        [0.12, 0.1, 0.09],
    );
    let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host field"),
        contents: bytemuck::cast_slice(&tris),
        usage: wgpu::BufferUsages::VERTEX,
    });
    let clip_from_world = (view.clip_from_view.as_dmat4() * view.view_from_world()).as_mat4();
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host camera"),
        contents: bytemuck::bytes_of(&clip_from_world.to_cols_array()),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host scene"),
        source: wgpu::ShaderSource::Wgsl(SCENE.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host scene"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            })],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(frame.format().into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("host camera"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }],
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.draw(0..tris.len() as u32, 0..1);
    }

    // The sky node, used alone, with the shared noise volume its clouds read.
    let settings = Sky::SCATTERED;
    let mut composer = ShaderComposer::new()?;
    let volume = match settings.volume_request() {
        Some(desc) => Some(Arc::new(NoiseVolume::new(
            device,
            &host.queue,
            &mut composer,
            desc,
        )?)),
        None => None,
    };
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(SkyNode::new(settings, volume)?)];
    let targets = FrameTargets::new(&color, frame.format(), width, height)?.with_depth(&depth_view);
    let mut cx = PrepareContext {
        device,
        queue: &host.queue,
        composer: &mut composer,
        view: &view,
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    host.queue.submit([encoder.finish()]);

    // the atmosphere is in units of the sun's illuminance (10): expose for the PNG
    let hdr: Vec<[f32; 4]> = host
        .read_hdr(&frame)?
        .into_iter()
        .map(|p| [p[0] * 0.35, p[1] * 0.35, p[2] * 0.35, 1.0])
        .collect();
    host::write_png(&out, width, height, &hdr)?;
    println!(
        "sky: {width}x{height} on {}, {} pass(es) -> {}",
        host.adapter.get_info().name,
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
