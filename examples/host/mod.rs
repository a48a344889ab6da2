//! What a minimal host brings of its own for the embedding examples: a device without a
//! window, an Rgba16Float frame it fills and reads back, a PNG writer. Nothing here is sfumato's:
//! a real engine has all of it already.

use std::path::Path;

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
