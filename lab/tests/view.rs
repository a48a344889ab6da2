//! The pixel-centre convention: the GPU's `pixel_uv` + `world_from_uv_depth` reconstruct the
//! same world points as the f64 `View::world_point`.

use glam::Vec3;
use sfumato::shader::ShaderComposer;
use sfumato::View;
use sfumato_lab::context::HeadlessContext;
use wgpu::util::DeviceExt;

const SRC: &str = "#import sfumato::view::{View, pixel_uv, world_from_uv_depth}
@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(view.viewport.xy);
    if (any(id.xy >= size)) { return; }
    let depth = f32(id.x + id.y * size.x) / f32(size.x * size.y);
    out[id.x + id.y * size.x] = vec4<f32>(world_from_uv_depth(view, pixel_uv(view, id.xy), depth), 1.0);
}";

#[test]
fn gpu_rays_go_through_pixel_centres_as_in_f64() {
    let ctx = HeadlessContext::new().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (7u32, 5u32);
    let view = View::look_at(
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(-2.0, 0.5, -4.0),
        1.0,
        [w, h],
        0.5,
        50.0,
    );
    let mut composer = ShaderComposer::new().unwrap();
    let pipeline = composer
        .pipeline(
            &ctx.device,
            "view_test.wgsl",
            SRC,
            &Default::default(),
            "main",
        )
        .unwrap();
    let uniform = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::bytes_of(&view.uniform()),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let size = u64::from(w * h) * 16;
    let out = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: out.as_entire_binding(),
            },
        ],
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    enc.copy_buffer_to_buffer(&out, 0, &staging, 0, size);
    ctx.queue.submit([enc.finish()]);
    ctx.check_errors().unwrap();
    let bytes = sfumato_lab::readback::map_buffer(&ctx.device, &staging).unwrap();
    let got: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let i = (x + y * w) as usize;
            let depth = i as f64 / f64::from(w * h);
            let want = view.world_point(x, y, depth);
            let g = got[i];
            let d = (0..3)
                .map(|k| (f64::from(g[k]) - want[k]).abs())
                .fold(0.0, f64::max);
            // f32 matrix inverse and product: a few ulps of the largest coordinate, amplified
            // by the projection's depth conditioning (far/near = 100 here): ≤ 1e-4 relative.
            worst = worst.max(d / want.length().max(1.0));
        }
    }
    assert!(worst < 1e-4, "worst relative error {worst:e}");
    // half a pixel off would move points by ≥ 1e-2 relative at this size: the bound tells
    // pixel centres from pixel corners
    let corner = view.world_point(0, 0, 0.5) - {
        let mut v = view;
        v.viewport = [w * 2, h * 2];
        v.world_point(0, 0, 0.5)
    };
    assert!(corner.length() / view.world_point(0, 0, 0.5).length() > 1e-2);
}
