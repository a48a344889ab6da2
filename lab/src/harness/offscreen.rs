//! An offscreen color (and optional depth) target for tests, benches and the showcase.

use crate::error::Result;
use sfumato::node::FrameTargets;
use sfumato::shader::ShaderComposer;

/// A color texture usable as render attachment, storage image, sampled texture and copy
/// source/destination, plus an optional `Depth32Float` texture.
pub struct Offscreen {
    /// The color texture.
    pub color: wgpu::Texture,
    /// A view of it.
    pub color_view: wgpu::TextureView,
    /// The depth texture, if created with depth.
    pub depth: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Whether [`Offscreen::targets`] declares the color `read_write`
    /// ([`FrameTargets::with_color_read_write`]). Default: the device has
    /// `TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES` and the format is `Rgba16Float` or
    /// `Rgba32Float` (storage images Vulkan requires; check other backends with
    /// [`sfumato::node::color_read_write_supported`] and set this field).
    pub read_write: bool,
    /// Whether [`Offscreen::targets`] declares `Rg11b10Ufloat` storage writes
    /// ([`FrameTargets::with_rg11b10_storage`]). Default false (the device alone cannot tell;
    /// set it from [`crate::HeadlessContext::rg11b10_storage`]).
    pub rg11b10_storage: bool,
}

impl Offscreen {
    /// Creates a `width × height` color target of `format` (e.g. `Rgba16Float`).
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        with_depth: bool,
    ) -> Self {
        Self::with_depth_samples(device, width, height, format, with_depth.then_some(1))
    }

    /// As [`Offscreen::new`], with a depth texture of `depth_samples` samples (e.g. 4, as a host
    /// rendering with MSAA has) when `Some`.
    pub fn with_depth_samples(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        depth_samples: Option<u32>,
    ) -> Self {
        let with_depth = depth_samples.is_some();
        let size = wgpu::Extent3d {
            width: width.max(1),
            height: height.max(1),
            depth_or_array_layers: 1,
        };
        let color = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("sfumato offscreen color"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let color_view = color.create_view(&Default::default());
        let depth = with_depth.then(|| {
            let t = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("sfumato offscreen depth"),
                size,
                mip_level_count: 1,
                sample_count: depth_samples.unwrap_or(1),
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Depth32Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let v = t.create_view(&Default::default());
            (t, v)
        });
        let read_write = device
            .features()
            .contains(wgpu::Features::TEXTURE_ADAPTER_SPECIFIC_FORMAT_FEATURES)
            && matches!(
                format,
                wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
            );
        Self {
            color,
            color_view,
            depth,
            width,
            height,
            read_write,
            rg11b10_storage: false,
        }
    }

    /// Frame targets over this offscreen target.
    ///
    /// # Errors
    /// [`sfumato::Error::InvalidTargetSize`] for a 0 width or height.
    pub fn targets(&self) -> Result<FrameTargets<'_>> {
        let t = FrameTargets::new(
            &self.color_view,
            self.color.format(),
            self.width,
            self.height,
        )?
        .with_color_read_write(self.read_write)
        .with_rg11b10_storage(self.rg11b10_storage);
        Ok(match &self.depth {
            Some((_, v)) => t.with_depth(v),
            None => t,
        })
    }

    /// Uploads RGBA f32 pixels into the color texture (converted to its format: Rgba32Float or
    /// Rgba16Float).
    pub fn upload(&self, queue: &wgpu::Queue, pixels: &[[f32; 4]]) {
        let bytes: Vec<u8> = match self.color.format() {
            wgpu::TextureFormat::Rgba16Float => pixels
                .iter()
                .flat_map(|p| {
                    p.iter()
                        .flat_map(|&c| crate::readback::f32_to_f16(c).to_le_bytes())
                })
                .collect(),
            _ => bytemuck::cast_slice(pixels).to_vec(),
        };
        let bpp = crate::readback::texel_bytes(self.color.format()).unwrap_or(16);
        queue.write_texture(
            self.color.as_image_copy(),
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(self.width * bpp),
                rows_per_image: Some(self.height),
            },
            self.color.size(),
        );
    }

    /// Writes `depth` (row-major, one value per pixel, in \[0, 1\]; missing values are 1) into
    /// the depth texture. WebGPU forbids copies into `Depth32Float`, so this draws a full-screen
    /// triangle whose fragment shader outputs `frag_depth` from a storage buffer. Does nothing
    /// without a depth texture.
    ///
    /// # Errors
    /// [`sfumato::Error::Shader`] if the writer fails to compose.
    pub fn write_depth(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        composer: &mut ShaderComposer,
        depth: &[f32],
    ) -> Result<()> {
        let target = self;
        use wgpu::util::DeviceExt;
        let Some((depth_texture, depth_view)) = &target.depth else {
            return Ok(());
        };
        let depth_view_samples = depth_texture.sample_count();
        let module = composer.create_module(
            device,
            "wgsl/harness/depth_write.wgsl",
            include_str!("../../wgsl/harness/depth_write.wgsl"),
            &Default::default(),
        )?;
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("sfumato depth write"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: depth_view_samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[],
            }),
            multiview_mask: None,
            cache: None,
        });
        let width = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sfumato depth write width"),
            contents: bytemuck::cast_slice(&[target.width, 0, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let mut values: Vec<f32> = depth.to_vec();
        values.resize((target.width * target.height).max(1) as usize, 1.0);
        let values = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("sfumato depth write values"),
            contents: bytemuck::cast_slice(&values),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sfumato depth write"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: width.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: values.as_entire_binding(),
                },
            ],
        });
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("sfumato depth write"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: depth_view,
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
            sfumato::fullscreen::draw_fullscreen(&mut pass);
        }
        queue.submit([enc.finish()]);
        Ok(())
    }

    /// Reads the color texture back as RGBA f32.
    ///
    /// # Errors
    /// [`crate::Error::Readback`] if mapping fails.
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<[f32; 4]>> {
        crate::readback::read_rgba(device, queue, &self.color, 0)
    }
}
