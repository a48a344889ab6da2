//! The smallest host of the flash node: its own device, an Rgba16Float frame and a Depth32Float
//! depth buffer that its own raster pass fills (a floor and two posts), then two electric
//! beams between the posts' tops (the Bolt tier, ALU noise: no noise volume), and a PNG.
//!
//! `cargo run --example flash [-- --size 960x540 --out DIR]` → `DIR/flash.png`
//! (default `target/examples/flash.png`).

mod host;

use sfumato::effects::flash::{Flash, FlashBeam, FlashNode};
use sfumato::glam::Vec3;
use sfumato::node::{color_read_write_supported, run_nodes, EffectNode, PrepareContext};
use sfumato::noise::NoiseSource;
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
    let out = dir.join("flash.png");
    let host = host::Host::new()?;
    let device = &host.device;

    // The host's frame: a dark room, and a depth buffer the flash tests against (TEXTURE_BINDING).
    let sky = [0.004f32, 0.006, 0.012, 1.0];
    let frame = host.hdr_frame(width, height, &vec![sky; (width * height) as usize]);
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

    // The camera, once: the host's raster pass and the flash node read the same View.
    let view = View {
        time: 1.5,
        ..View::look_at(
            Vec3::new(0.0, 1.4, 5.0),
            Vec3::new(0.0, 1.0, 0.0),
            0.9,
            [width, height],
            0.1,
            100.0,
        )
    };

    // The host's own pass: a floor and two posts (the nodes the beams connect).
    let mut tris = Vec::new();
    let (floor, post) = ([0.03, 0.03, 0.035], [0.12, 0.12, 0.14]);
    quad(
        &mut tris,
        [
            [-6.0, 0.0, 4.0],
            [6.0, 0.0, 4.0],
            [6.0, 0.0, -6.0],
            [-6.0, 0.0, -6.0],
        ],
        floor,
    );
    for x in [-1.8f32, 1.8] {
        quad(
            &mut tris,
            [
                [x - 0.12, 0.0, 0.0],
                [x + 0.12, 0.0, 0.0],
                [x + 0.12, 1.6, 0.0],
                [x - 0.12, 1.6, 0.0],
            ],
            post,
        );
    }
    let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("host street"),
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

    // The flash node, used alone: two beams between the posts' tops, in the same encoder.
    let beams = [
        FlashBeam {
            width: 0.3,
            ..FlashBeam::new(Vec3::new(-1.75, 1.6, 0.0), Vec3::new(1.75, 1.6, 0.0))
        },
        FlashBeam {
            width: 0.2,
            seed: 1,
            ..FlashBeam::new(Vec3::new(-1.75, 1.2, 0.0), Vec3::new(1.75, 1.0, 0.0))
        },
    ];
    let params = Flash {
        noise: NoiseSource::Alu,
        ..Flash::TESLA_COIL
    };
    let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(FlashNode::new(params, &beams, None)?)];
    let mut composer = ShaderComposer::new()?;
    let read_write = color_read_write_supported(&host.adapter, device, frame.format());
    let targets = FrameTargets::new(&color, frame.format(), width, height)?
        .with_color_read_write(read_write)
        .with_depth(&depth_view);
    let mut cx = PrepareContext {
        device,
        queue: &host.queue,
        composer: &mut composer,
        view: &view,
    };
    run_nodes(&mut nodes, &mut cx, &mut encoder, &targets)?;
    host.queue.submit([encoder.finish()]);

    let hdr = host.read_hdr(&frame)?;
    host::write_png(&out, width, height, &hdr)?;
    println!(
        "flash: {width}x{height} on {}, {} beam(s), {} pass(es) -> {}",
        host.adapter.get_info().name,
        beams.len(),
        nodes[0].stats().passes_per_frame,
        out.display()
    );
    Ok(())
}
