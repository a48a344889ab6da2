//! Reading textures back to the CPU (tests, harness, showcase). Not used on any frame path.

use crate::error::{Error, Result};

/// Bytes per texel of the formats sfumato reads back; `None` for others.
pub fn texel_bytes(format: wgpu::TextureFormat) -> Option<u32> {
    use wgpu::TextureFormat as F;
    Some(match format {
        F::R8Unorm => 1,
        F::Rgba8Unorm | F::Rgba8UnormSrgb | F::Bgra8Unorm | F::Rg11b10Ufloat | F::R32Float => 4,
        F::Rgba16Float => 8,
        F::Rgba32Float => 16,
        _ => return None,
    })
}

/// Reads one mip level of a 2D or 3D texture (all depth slices) as tightly packed bytes.
///
/// # Errors
/// [`Error::UnsupportedFormat`] for formats without a known texel size, [`Error::Readback`]
/// when mapping fails.
pub fn read_texture_bytes(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    mip: u32,
) -> Result<Vec<u8>> {
    let format = texture.format();
    let bpp = texel_bytes(format).ok_or(Error::UnsupportedFormat(format))?;
    let size = texture.size().mip_level_size(mip, texture.dimension());
    let depth = if texture.dimension() == wgpu::TextureDimension::D3 {
        size.depth_or_array_layers
    } else {
        1
    };
    let row = size.width * bpp;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sfumato readback"),
        size: u64::from(padded) * u64::from(size.height) * u64::from(depth),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("sfumato readback"),
    });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: mip,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(size.height),
            },
        },
        wgpu::Extent3d {
            width: size.width,
            height: size.height,
            depth_or_array_layers: depth,
        },
    );
    queue.submit([enc.finish()]);
    let data = map_buffer(device, &buf)?;
    let mut out = Vec::with_capacity((row * size.height * depth) as usize);
    for r in 0..(size.height * depth) as usize {
        let start = r * padded as usize;
        out.extend_from_slice(&data[start..start + row as usize]);
    }
    Ok(out)
}

/// Maps a `MAP_READ` buffer and copies its contents out.
///
/// # Errors
/// [`Error::Readback`] when mapping or polling fails.
pub fn map_buffer(device: &wgpu::Device, buf: &wgpu::Buffer) -> Result<Vec<u8>> {
    let slice = buf.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    crate::context::wait_idle(device)?;
    rx.recv()
        .map_err(|e| Error::Readback(e.to_string()))?
        .map_err(|e| Error::Readback(e.to_string()))?;
    let v = slice
        .get_mapped_range()
        .map_err(|e| Error::Readback(e.to_string()))?
        .to_vec();
    buf.unmap();
    Ok(v)
}

/// Converts an IEEE half-float bit pattern to f32 (exact).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = u32::from(h >> 15) << 31;
    let exp = u32::from((h >> 10) & 0x1f);
    let man = u32::from(h & 0x3ff);
    let bits = if exp == 0 {
        if man == 0 {
            sign
        } else {
            // subnormal: normalise
            let mut e = 127 - 15 + 1;
            let mut m = man;
            while m & 0x400 == 0 {
                m <<= 1;
                e -= 1;
            }
            sign | ((e as u32) << 23) | ((m & 0x3ff) << 13)
        }
    } else if exp == 0x1f {
        sign | 0x7f80_0000 | (man << 13)
    } else {
        sign | ((exp + 127 - 15) << 23) | (man << 13)
    };
    f32::from_bits(bits)
}

/// Converts f32 to the nearest IEEE half-float bit pattern (round to nearest even; overflow to
/// infinity, NaN stays NaN).
pub fn f32_to_f16(f: f32) -> u16 {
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
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let rem = m & ((1 << shift) - 1);
        let mut r = m >> shift;
        if rem > half || (rem == half && (r & 1) == 1) {
            r += 1;
        }
        return sign | r as u16;
    }
    let rem = man & 0x1fff;
    let mut r = ((e as u32) << 10) | (man >> 13);
    if rem > 0x1000 || (rem == 0x1000 && (r & 1) == 1) {
        r += 1;
    }
    sign | r as u16
}

/// Decodes read-back bytes of `format` into RGBA f32 texels (missing channels: 0, alpha 1).
///
/// # Errors
/// [`Error::UnsupportedFormat`] for formats other than R8Unorm, Rgba8Unorm, Rgba16Float,
/// Rgba32Float.
pub fn decode_rgba(format: wgpu::TextureFormat, bytes: &[u8]) -> Result<Vec<[f32; 4]>> {
    use wgpu::TextureFormat as F;
    Ok(match format {
        F::R8Unorm => bytes
            .iter()
            .map(|&b| [f32::from(b) / 255.0, 0.0, 0.0, 1.0])
            .collect(),
        F::Rgba8Unorm => bytes
            .chunks_exact(4)
            .map(|c| std::array::from_fn(|i| f32::from(c[i]) / 255.0))
            .collect(),
        F::Rgba16Float => bytes
            .chunks_exact(8)
            .map(|c| {
                std::array::from_fn(|i| f16_to_f32(u16::from_le_bytes([c[2 * i], c[2 * i + 1]])))
            })
            .collect(),
        F::Rgba32Float => bytes
            .chunks_exact(16)
            .map(|c| {
                std::array::from_fn(|i| {
                    f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]])
                })
            })
            .collect(),
        format => return Err(Error::UnsupportedFormat(format)),
    })
}

/// Reads mip `mip` of `texture` and decodes it to RGBA f32 texels.
///
/// # Errors
/// As [`read_texture_bytes`] and [`decode_rgba`].
pub fn read_rgba(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    mip: u32,
) -> Result<Vec<[f32; 4]>> {
    let bytes = read_texture_bytes(device, queue, texture, mip)?;
    decode_rgba(texture.format(), &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_round_trip() {
        for v in [
            0.0f32,
            1.0,
            -2.5,
            65504.0,
            6.1035156e-5,
            5.9604645e-8,
            0.333,
        ] {
            let h = f32_to_f16(v);
            let back = f16_to_f32(h);
            assert!((back - v).abs() <= v.abs() * 1e-3 + 6e-8, "{v} -> {back}");
        }
        assert_eq!(f16_to_f32(f32_to_f16(1e6)), f32::INFINITY);
        assert!(f16_to_f32(f32_to_f16(f32::NAN)).is_nan());
        assert_eq!(f32_to_f16(65504.0), 0x7bff);
    }
}
