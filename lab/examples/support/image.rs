//! Tonemapping, sRGB encoding, PNG output and labelled panel grids.
//!
//! Pixels are linear HDR `[r, g, b, a]` in `f32`; 8-bit output is RGBA8 with
//! rows top to bottom, tightly packed.

use std::io::BufWriter;
use std::path::Path;

/// Colour written for pixels containing a NaN in [`to_srgb8`] / [`to_srgb8_direct`].
pub const NAN_COLOR: [u8; 3] = [255, 0, 255];
/// Background colour of [`compose_grid`].
pub const GRID_BACKGROUND: [u8; 3] = [24, 24, 24];
/// Scale factor of the 5x7 label font in [`compose_grid`].
pub const LABEL_SCALE: u32 = 2;
/// Height in pixels of the black label strip drawn by [`compose_grid`].
pub const LABEL_STRIP_HEIGHT: u32 = 7 * LABEL_SCALE + 2 * LABEL_SCALE;

/// The one fixed tonemap used for all PNG output and for FLIP.
///
/// Per colour channel (alpha is ignored): NaN -> 0, negative (incl. -Inf) -> 0,
/// +Inf -> 1, otherwise Reinhard `x / (1 + x)` of `x * exposure` with exposure
/// 1.0. The result is linear in [0, 1) (exactly 1 only for +Inf or huge values).
/// NaNs are mapped silently here; count them with [`count_nonfinite`].
pub fn tonemap(c: [f32; 4]) -> [f32; 3] {
    const EXPOSURE: f32 = 1.0;
    let ch = |x: f32| -> f32 {
        if x.is_nan() || x <= 0.0 {
            0.0
        } else if x == f32::INFINITY {
            1.0
        } else {
            let x = x * EXPOSURE;
            if x.is_finite() {
                (x / (1.0 + x)).min(1.0)
            } else {
                1.0
            }
        }
    };
    [ch(c[0]), ch(c[1]), ch(c[2])]
}

/// Counts pixels with at least one NaN component and pixels with at least one
/// infinite component (all four channels checked); returns `(nan, inf)`.
pub fn count_nonfinite(pixels: &[[f32; 4]]) -> (u64, u64) {
    let mut nan = 0u64;
    let mut inf = 0u64;
    for p in pixels {
        if p.iter().any(|x| x.is_nan()) {
            nan += 1;
        }
        if p.iter().any(|x| x.is_infinite()) {
            inf += 1;
        }
    }
    (nan, inf)
}

/// Exact piecewise sRGB OETF of a linear value, clamped to [0, 1] (NaN -> 0).
pub fn srgb_oetf(l: f32) -> f32 {
    let l = if l.is_nan() { 0.0 } else { l.clamp(0.0, 1.0) };
    if l <= 0.003_130_8 {
        12.92 * l
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear [0, 1] value to an sRGB-encoded byte (OETF, then `round(v * 255)`).
pub fn linear_to_srgb8(l: f32) -> u8 {
    (srgb_oetf(l) * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Tonemaps ([`tonemap`]) and sRGB-encodes pixels to RGBA8 with alpha 255.
/// Pixels with a NaN in any channel are written as magenta ([`NAN_COLOR`]).
pub fn to_srgb8(pixels: &[[f32; 4]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(pixels.len() * 4);
    for p in pixels {
        if p.iter().any(|x| x.is_nan()) {
            out.extend_from_slice(&[NAN_COLOR[0], NAN_COLOR[1], NAN_COLOR[2], 255]);
        } else {
            let t = tonemap(*p);
            out.extend_from_slice(&[
                linear_to_srgb8(t[0]),
                linear_to_srgb8(t[1]),
                linear_to_srgb8(t[2]),
                255,
            ]);
        }
    }
    out
}

/// Like [`to_srgb8`] but without Reinhard: each channel is clamped to [0, 1]
/// and sRGB-encoded (for data such as noise values in [0, 1]). NaN pixels are
/// magenta, alpha is 255.
pub fn to_srgb8_direct(pixels: &[[f32; 4]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(pixels.len() * 4);
    for p in pixels {
        if p.iter().any(|x| x.is_nan()) {
            out.extend_from_slice(&[NAN_COLOR[0], NAN_COLOR[1], NAN_COLOR[2], 255]);
        } else {
            out.extend_from_slice(&[
                linear_to_srgb8(p[0]),
                linear_to_srgb8(p[1]),
                linear_to_srgb8(p[2]),
                255,
            ]);
        }
    }
    out
}

/// Writes an RGBA8 image as PNG, creating parent directories. Fails with
/// `InvalidInput` if `rgba8.len() != width * height * 4` or a size is 0.
pub fn write_png(path: &Path, width: u32, height: u32, rgba8: &[u8]) -> std::io::Result<()> {
    let expected = width as usize * height as usize * 4;
    if width == 0 || height == 0 || rgba8.len() != expected {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "write_png {}: {}x{} needs {} bytes of RGBA8, got {}",
                path.display(),
                width,
                height,
                expected,
                rgba8.len()
            ),
        ));
    }
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)?;
        }
    }
    let file = std::fs::File::create(path)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let to_io = |e: png::EncodingError| std::io::Error::other(format!("{}: {e}", path.display()));
    let mut writer = encoder.write_header().map_err(to_io)?;
    writer.write_image_data(rgba8).map_err(to_io)?;
    writer.finish().map_err(to_io)?;
    Ok(())
}

/// One labelled RGBA8 image for [`compose_grid`].
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Text drawn at the top-left corner (5x7 font, see [`draw_text`]).
    pub label: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8 pixels, `width * height * 4` bytes.
    pub rgba8: Vec<u8>,
}

/// Lays panels out left-to-right, top-to-bottom and returns `(width, height, rgba8)`.
///
/// Every cell has the size of the largest panel (max width x max height);
/// panels sit at the top-left of their cell. `gap` pixels separate cells and
/// also surround the grid, so with `c = min(columns, n)` (at least 1) and
/// `r = ceil(n / c)` the result is `c * cell_w + (c + 1) * gap` by
/// `r * cell_h + (r + 1) * gap`. The background is dark gray
/// ([`GRID_BACKGROUND`]); each label is drawn in white on a black strip
/// ([`LABEL_STRIP_HEIGHT`] high, as wide as the text) over the panel's
/// top-left corner, clipped to the cell. No panels gives `(0, 0, [])`.
///
/// Panics if a panel's `rgba8` length is not `width * height * 4`.
pub fn compose_grid(panels: &[Panel], columns: u32, gap: u32) -> (u32, u32, Vec<u8>) {
    if panels.is_empty() {
        return (0, 0, Vec::new());
    }
    for p in panels {
        assert_eq!(
            p.rgba8.len(),
            p.width as usize * p.height as usize * 4,
            "panel `{}`: rgba8 length does not match {}x{}",
            p.label,
            p.width,
            p.height
        );
    }
    let n = panels.len() as u32;
    let cols = columns.clamp(1, n);
    let rows = n.div_ceil(cols);
    let cell_w = panels.iter().map(|p| p.width).max().unwrap_or(0);
    let cell_h = panels.iter().map(|p| p.height).max().unwrap_or(0);
    let width = cols * cell_w + (cols + 1) * gap;
    let height = rows * cell_h + (rows + 1) * gap;
    let mut out = Vec::with_capacity(width as usize * height as usize * 4);
    for _ in 0..(width as usize * height as usize) {
        out.extend_from_slice(&[
            GRID_BACKGROUND[0],
            GRID_BACKGROUND[1],
            GRID_BACKGROUND[2],
            255,
        ]);
    }
    for (i, p) in panels.iter().enumerate() {
        let i = i as u32;
        let x0 = gap + (i % cols) * (cell_w + gap);
        let y0 = gap + (i / cols) * (cell_h + gap);
        let row_bytes = p.width as usize * 4;
        for y in 0..p.height {
            let src = y as usize * row_bytes;
            let dst = ((y0 + y) as usize * width as usize + x0 as usize) * 4;
            out[dst..dst + row_bytes].copy_from_slice(&p.rgba8[src..src + row_bytes]);
        }
        if !p.label.is_empty() {
            let clip = (x0, y0, x0 + cell_w, y0 + cell_h);
            let strip_w = text_width(&p.label, LABEL_SCALE) + 2 * LABEL_SCALE;
            fill_rect(
                &mut out,
                width,
                (x0, y0, x0 + strip_w, y0 + LABEL_STRIP_HEIGHT),
                clip,
                [0, 0, 0],
            );
            draw_text_clipped(
                &mut out,
                width,
                x0 + LABEL_SCALE,
                y0 + LABEL_SCALE,
                &p.label,
                LABEL_SCALE,
                [255, 255, 255],
                clip,
            );
        }
    }
    (width, height, out)
}

/// Width in pixels of `text` in the 5x7 font at `scale` (6 columns per char,
/// no trailing space column).
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = text.chars().count() as u32;
    if n == 0 {
        0
    } else {
        (n * 6 - 1) * scale
    }
}

/// Draws `text` with the built-in 5x7 font onto an RGBA8 image of the given
/// size, top-left of the first glyph at `(x, y)`, each font pixel a
/// `scale x scale` block, clipped to the image. Lowercase is drawn as
/// uppercase (except `x`, which has its own glyph); unknown chars as a box.
#[allow(clippy::too_many_arguments)]
pub fn draw_text(
    rgba8: &mut [u8],
    width: u32,
    height: u32,
    x: u32,
    y: u32,
    text: &str,
    scale: u32,
    color: [u8; 3],
) {
    draw_text_clipped(
        rgba8,
        width,
        x,
        y,
        text,
        scale,
        color,
        (0, 0, width, height),
    );
}

/// Fills `rect` (x0, y0, x1, y1; exclusive end) intersected with `clip` and
/// the image bounds.
fn fill_rect(
    rgba8: &mut [u8],
    width: u32,
    rect: (u32, u32, u32, u32),
    clip: (u32, u32, u32, u32),
    color: [u8; 3],
) {
    let height = (rgba8.len() / 4) as u32 / width.max(1);
    let x0 = rect.0.max(clip.0);
    let y0 = rect.1.max(clip.1);
    let x1 = rect.2.min(clip.2).min(width);
    let y1 = rect.3.min(clip.3).min(height);
    for y in y0..y1 {
        for x in x0..x1 {
            let o = (y as usize * width as usize + x as usize) * 4;
            rgba8[o..o + 4].copy_from_slice(&[color[0], color[1], color[2], 255]);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn draw_text_clipped(
    rgba8: &mut [u8],
    width: u32,
    x: u32,
    y: u32,
    text: &str,
    scale: u32,
    color: [u8; 3],
    clip: (u32, u32, u32, u32),
) {
    let scale = scale.max(1);
    for (i, c) in text.chars().enumerate() {
        let gx = x + i as u32 * 6 * scale;
        if gx >= clip.2 {
            break;
        }
        let rows = glyph(c);
        for (ry, bits) in rows.iter().enumerate() {
            for rx in 0..5u32 {
                if bits & (0x10 >> rx) != 0 {
                    let px = gx + rx * scale;
                    let py = y + ry as u32 * scale;
                    fill_rect(rgba8, width, (px, py, px + scale, py + scale), clip, color);
                }
            }
        }
    }
}

/// 5x7 glyph rows (bit 4 = leftmost column) for `c`.
fn glyph(c: char) -> [u8; 7] {
    let c = if c == 'x' { c } else { c.to_ascii_uppercase() };
    match c {
        ' ' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        'x' => [0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '[' => [0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E],
        ']' => [0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E],
        '<' => [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02],
        '>' => [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '*' => [0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00],
        '#' => [0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A],
        '!' => [0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04],
        '?' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04],
        _ => [0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F],
    }
}
