//! An offscreen color (and optional depth) target for tests, benches and the showcase.

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::node::FrameTargets;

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
                sample_count: 1,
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
        Self {
            color,
            color_view,
            depth,
            width,
            height,
        }
    }

    /// Frame targets over this offscreen target.
    ///
    /// # Errors
    /// [`crate::Error::InvalidTargetSize`] for a 0 width or height.
    pub fn targets(&self) -> Result<FrameTargets<'_>> {
        let t = FrameTargets::new(
            &self.color_view,
            self.color.format(),
            self.width,
            self.height,
        )?;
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

    /// Uploads depth values (row-major) into the depth texture, if there is one.
    pub fn upload_depth(&self, queue: &wgpu::Queue, depth: &[f32]) {
        if let Some((t, _)) = &self.depth {
            queue.write_texture(
                t.as_image_copy(),
                bytemuck::cast_slice(depth),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.width * 4),
                    rows_per_image: Some(self.height),
                },
                t.size(),
            );
        }
    }

    /// Reads the color texture back as RGBA f32.
    ///
    /// # Errors
    /// [`crate::Error::Readback`] if mapping fails.
    pub fn read(&self, ctx: &HeadlessContext) -> Result<Vec<[f32; 4]>> {
        crate::readback::read_rgba(&ctx.device, &ctx.queue, &self.color, 0)
    }
}
