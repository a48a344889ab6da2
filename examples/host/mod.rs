//! What a minimal host brings of its own for the embedding examples: a device without a
//! window, an Rgba16Float frame it fills and reads back, a PNG writer. Nothing here is sfumato's:
//! a real engine has all of it already.

use std::path::Path;

use sfumato::wgpu::util::DeviceExt;
use sfumato::View;

/// The host's GPU: adapter, device and queue (Vulkan, Metal or DX12; `WGPU_BACKEND` honoured).
pub struct Host {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Host {
    /// Any adapter, with `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES` where it has it (lets the
    /// nodes bind the HDR frame `read_write` and work in place).
    pub fn new() -> Result<Self, Box<dyn std::error::Error>> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let adapter =
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
        let features =
            adapter.features() & wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                required_features: features,
                ..Default::default()
            }))?;
        Ok(Self {
            adapter,
            device,
            queue,
        })
    }

    /// An Rgba16Float frame of `width × height` filled with `pixels` (row-major linear RGBA),
    /// with the usages sfumato's compute nodes need (and the host's own render passes).
    pub fn hdr_frame(&self, width: u32, height: u32, pixels: &[[f32; 4]]) -> wgpu::Texture {
        let frame = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("host frame"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: sfumato::node::COLOR_USAGES | wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let bytes: Vec<u8> = pixels
            .iter()
            .flat_map(|p| p.iter().flat_map(|c| f16_bits(*c).to_le_bytes()))
            .collect();
        self.queue.write_texture(
            frame.as_image_copy(),
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(width * 8),
                rows_per_image: Some(height),
            },
            frame.size(),
        );
        frame
    }

    /// Reads an Rgba16Float frame back as linear RGBA f32.
    pub fn read_hdr(
        &self,
        frame: &wgpu::Texture,
    ) -> Result<Vec<[f32; 4]>, Box<dyn std::error::Error>> {
        let (w, h) = (frame.width(), frame.height());
        let row = (w * 8).div_ceil(256) * 256;
        let buf = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(row * h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            frame.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            frame.size(),
        );
        self.queue.submit([enc.finish()]);
        buf.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        self.device.poll(wgpu::PollType::wait_indefinitely())?;
        let data = buf.slice(..).get_mapped_range()?.to_vec();
        let mut out = Vec::with_capacity((w * h) as usize);
        for y in 0..h as usize {
            for x in 0..w as usize {
                let o = y * row as usize + x * 8;
                let c = |k: usize| {
                    f16_value(u16::from_le_bytes([data[o + 2 * k], data[o + 2 * k + 1]]))
                };
                out.push([c(0), c(1), c(2), c(3)]);
            }
        }
        Ok(out)
    }

    /// A `Depth32Float` depth buffer of `size` the nodes can sample (`TEXTURE_BINDING`) and the
    /// host's raster pass writes.
    #[allow(dead_code)] // the glow example draws no geometry
    pub fn depth_target(&self, size: wgpu::Extent3d) -> (wgpu::Texture, wgpu::TextureView) {
        let depth = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("host depth"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = depth.create_view(&Default::default());
        (depth, view)
    }

    /// The host's own raster pass: `tris` (position, colour per vertex; see [`quad`]) drawn
    /// with `view`'s camera into `color` (keeping what it holds) and `depth` (cleared to the
    /// far plane, standard depth), recorded into `encoder`.
    #[allow(dead_code)] // the glow example draws no geometry
    pub fn draw_scene(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        depth: &wgpu::TextureView,
        view: &View,
        tris: &[[f32; 6]],
    ) {
        let device = &self.device;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("host scene"),
            contents: bytemuck::cast_slice(tris),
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
                targets: &[Some(format.into())],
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
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("host scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: color,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth,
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
    }
}

/// Writes linear HDR pixels as an sRGB PNG after a Reinhard tonemap, creating the folder.
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    hdr: &[[f32; 4]],
) -> Result<(), Box<dyn std::error::Error>> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let srgb = |v: f32| {
        let t = (v.max(0.0) / (1.0 + v.max(0.0))).clamp(0.0, 1.0);
        let s = if t <= 0.003_130_8 {
            12.92 * t
        } else {
            1.055 * t.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    };
    let rgba: Vec<u8> = hdr
        .iter()
        .flat_map(|p| [srgb(p[0]), srgb(p[1]), srgb(p[2]), 255])
        .collect();
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(std::fs::File::create(path)?),
        width,
        height,
    );
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()?.write_image_data(&rgba)?;
    Ok(())
}

/// `--size WxH` and `--out DIR` from the command line.
pub fn args(default: (u32, u32)) -> ((u32, u32), std::path::PathBuf) {
    let (mut size, mut out) = (default, std::path::PathBuf::from("target/examples"));
    let a: Vec<String> = std::env::args().skip(1).collect();
    for w in a.windows(2) {
        match w[0].as_str() {
            "--size" => {
                if let Some((x, y)) = w[1].split_once('x') {
                    size = (x.parse().unwrap_or(size.0), y.parse().unwrap_or(size.1));
                }
            }
            "--out" => out = w[1].clone().into(),
            _ => {}
        }
    }
    (size, out)
}

/// f32 → IEEE half bits (round to nearest even; overflow to infinity, NaN kept).
fn f16_bits(f: f32) -> u16 {
    let x = f.to_bits();
    let sign = ((x >> 16) & 0x8000) as u16;
    let exp = ((x >> 23) & 0xff) as i32;
    let man = x & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if man != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        let m = (man | 0x80_0000) >> (1 - e);
        let round = (m >> 13)
            + u32::from((m & 0x1fff) > 0x1000 || ((m & 0x1fff) == 0x1000 && (m >> 13) & 1 == 1));
        return sign | round as u16;
    }
    let m = man >> 13;
    let rest = man & 0x1fff;
    let v = ((e as u32) << 10 | m) + u32::from(rest > 0x1000 || (rest == 0x1000 && m & 1 == 1));
    sign | v as u16
}

/// IEEE half bits → f32.
fn f16_value(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let e = i32::from((h >> 10) & 0x1f);
    let m = f32::from(h & 0x3ff);
    sign * match e {
        0 => m * 2f32.powi(-24),
        0x1f if m == 0.0 => f32::INFINITY,
        0x1f => f32::NAN,
        _ => (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

/// The host raster pass's shader: position and colour, one camera matrix.
#[allow(dead_code)]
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
#[allow(dead_code)]
pub fn quad(v: &mut Vec<[f32; 6]>, [a, b, c, d]: [[f32; 3]; 4], col: [f32; 3]) {
    for p in [a, b, c, a, c, d] {
        v.push([p[0], p[1], p[2], col[0], col[1], col[2]]);
    }
}
