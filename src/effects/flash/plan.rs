//! The flash frame as pure CPU data: the typed pipeline key, the uniform, and the binning of
//! the beams into the screen tiles they touch (camera-relative geometry in f64, clipped
//! against the near plane). Computed without a GPU and unit-tested here; [`super::node`]
//! realises it.

use glam::{DMat4, DVec2, DVec3, DVec4};

use super::gpu::{BeamGpu, FlashUniform, TileGpu, FLAG_DEPTH_GROWS, TILE};
use super::settings::{Flash, FlashBeam, FlashTier, MAX_TILE_ENTRIES};
use crate::error::{Error, Result};
use crate::noise::NoiseSource;
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::View;

const LABEL: &str = "flash";

/// The WGSL file of both kernels.
pub(crate) const SHADER: (&str, &str) = (
    "wgsl/flash/flash.wgsl",
    include_str!("../../../wgsl/flash/flash.wgsl"),
);

/// Everything one flash pipeline is specialised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct FlashPipelineKey {
    pub tier: FlashTier,
    /// Rgba32Float color (else Rgba16Float).
    pub rgba32f: bool,
    /// The color is bound `read_write` (else the node's copy is read).
    pub in_place: bool,
    /// Multisampled depth (sample 0 is read).
    pub depth_ms: bool,
    /// The shared noise volume (else ALU noise).
    pub noise_volume: bool,
}

impl FlashPipelineKey {
    /// The entry point of the key's tier.
    pub(crate) fn entry_point(&self) -> &'static str {
        match self.tier {
            FlashTier::Classic => "classic",
            FlashTier::Bolt => "bolt",
        }
    }

    /// The shader defs of the key (each one `wgsl/flash/flash.wgsl` reads).
    pub(crate) fn defs(&self) -> ShaderDefs {
        let mut d = ShaderDefs::new();
        let on = ShaderDef::Bool(true);
        for (set, name) in [
            (self.rgba32f, "OUT_RGBA32F"),
            (self.in_place, "COLOR_RW"),
            (self.depth_ms, "DEPTH_MS"),
            (self.noise_volume, "NOISE_VOLUME"),
        ] {
            if set {
                d.insert(name, on);
            }
        }
        d
    }
}

/// The key for `params` on a target of `format` (typed error for a format the node cannot
/// write).
pub(crate) fn key(
    params: &Flash,
    format: wgpu::TextureFormat,
    in_place: bool,
    depth_ms: bool,
) -> Result<FlashPipelineKey> {
    let rgba32f = match format {
        wgpu::TextureFormat::Rgba16Float => false,
        wgpu::TextureFormat::Rgba32Float => true,
        _ => {
            return Err(Error::UnsupportedFormat {
                node: LABEL,
                format,
                reason: "flash writes from compute: Rgba16Float or Rgba32Float with \
                         STORAGE_BINDING (+ TEXTURE_BINDING without read_write)",
            })
        }
    };
    Ok(FlashPipelineKey {
        tier: params.tier,
        rgba32f,
        in_place,
        depth_ms,
        noise_volume: params.noise == NoiseSource::Volume,
    })
}

/// The camera-relative clip-from-world matrix of `view` (f64).
pub(crate) fn clip_from_rel(view: &View) -> DMat4 {
    view.clip_from_view.as_dmat4() * view.view_from_world_relative()
}

/// The strike index `floor(time·rate) mod 2³²` (0 for a rate of 0), in f64.
pub fn strike(time: f64, rate: f32) -> u32 {
    let s = (time * f64::from(rate)).floor();
    if s.is_finite() && s > 0.0 {
        s.rem_euclid(4294967296.0) as u32
    } else {
        0
    }
}

/// The uniform of one frame with `tile_count` touched tiles.
pub(crate) fn uniform(
    params: &Flash,
    view: &View,
    width: u32,
    height: u32,
    tile_count: u32,
) -> FlashUniform {
    let m = clip_from_rel(view);
    let grows = view.depth_grows_with_distance();
    let p11 = f64::from(view.clip_from_view.y_axis.y);
    let pix_scale = if p11.abs() > 0.0 {
        2.0 / (p11.abs() * f64::from(height.max(1)))
    } else {
        0.0
    };
    FlashUniform {
        clip_from_rel: m.as_mat4().to_cols_array_2d(),
        rel_from_clip: m.inverse().as_mat4().to_cols_array_2d(),
        size: [width, height],
        tile_count,
        flags: if grows { FLAG_DEPTH_GROWS } else { 0 },
        falloff: params.falloff,
        ambient: params.ambient,
        noise_scale: params.noise_scale,
        flow: params.flow,
        flow_phase: view.phase(f64::from(params.noise_speed)),
        morph_phase: view.phase(f64::from(params.noise_speed)),
        core_width: params.core_width,
        flicker: params.flicker,
        bolts: params.bolts,
        branches: params.branches,
        strike: strike(view.time, params.strike_rate),
        pix_scale: pix_scale as f32,
        near_ndc: if grows { 0.0 } else { 1.0 },
        pad: [0.0; 3],
    }
}

/// The binning of one frame: the beams on screen (GPU layout), the touched tiles and the
/// per-tile beam index lists. Reused frame to frame (cleared, never shrunk).
#[derive(Debug, Default)]
pub(crate) struct Binning {
    pub beams: Vec<BeamGpu>,
    pub tiles: Vec<TileGpu>,
    pub indices: Vec<u32>,
    pairs: Vec<u64>,
}

/// Corners of the box around the cylinder of radius `w` about segment `a → b`, clipped
/// against the near plane, projected to pixels: their convex hull (counter-clockwise in the
/// pixel frame, at most 20 points).
struct Footprint {
    pts: [DVec2; 20],
    n: usize,
}

/// An orthonormal pair perpendicular to the unit vector `d`.
fn perpendiculars(d: DVec3) -> (DVec3, DVec3) {
    let pick = if d.x.abs() < 0.57 {
        DVec3::X
    } else if d.y.abs() < 0.57 {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let u = d.cross(pick).normalize();
    (u, d.cross(u))
}

impl Footprint {
    /// The hull of the clipped, projected box; `None` when nothing is in front of the near
    /// plane.
    fn of(a: DVec3, b: DVec3, w: f64, m: &DMat4, grows: bool, size: DVec2) -> Option<Self> {
        let d = b - a;
        let (u, v) = perpendiculars(d.normalize());
        let mut corners = [DVec4::ZERO; 8];
        for (i, c) in corners.iter_mut().enumerate() {
            let p = if i & 1 == 0 { a } else { b };
            let su = if i & 2 == 0 { -w } else { w };
            let sv = if i & 4 == 0 { -w } else { w };
            *c = *m * (p + su * u + sv * v).extend(1.0);
        }
        // signed distance to the near plane in clip space: z ≥ 0 (standard), z ≤ w (reverse)
        let dist = |c: DVec4| if grows { c.z } else { c.w - c.z };
        let mut pts = [DVec2::ZERO; 20];
        let mut n = 0;
        let mut push = |c: DVec4, n: &mut usize| {
            if c.w > 0.0 && *n < 20 {
                let ndc = c.truncate().truncate() / c.w;
                pts[*n] = DVec2::new((ndc.x + 1.0) * 0.5 * size.x, (1.0 - ndc.y) * 0.5 * size.y);
                *n += 1;
            }
        };
        for c in corners {
            if dist(c) >= 0.0 {
                push(c, &mut n);
            }
        }
        for i in 0..8usize {
            for bit in [1usize, 2, 4] {
                let j = i | bit;
                if j == i {
                    continue;
                }
                let (ci, cj) = (corners[i], corners[j]);
                let (di, dj) = (dist(ci), dist(cj));
                if (di >= 0.0) != (dj >= 0.0) {
                    let t = di / (di - dj);
                    push(ci + (cj - ci) * t, &mut n);
                }
            }
        }
        if n == 0 || pts[..n].iter().any(|p| !p.is_finite()) {
            return None;
        }
        let mut f = Footprint { pts, n };
        f.hull();
        Some(f)
    }

    /// Andrew's monotone chain in place (no allocation).
    fn hull(&mut self) {
        let n = self.n;
        let p = &mut self.pts[..n];
        p.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
        if n < 3 {
            return;
        }
        let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
        let mut src = [DVec2::ZERO; 20];
        src[..n].copy_from_slice(p);
        let src = &src[..n];
        let mut h = [DVec2::ZERO; 41];
        let mut k = 0;
        for &q in src.iter() {
            while k >= 2 && cross(h[k - 2], h[k - 1], q) <= 0.0 {
                k -= 1;
            }
            h[k] = q;
            k += 1;
        }
        let lower = k + 1;
        for &q in src.iter().rev().skip(1) {
            while k >= lower && cross(h[k - 2], h[k - 1], q) <= 0.0 {
                k -= 1;
            }
            h[k] = q;
            k += 1;
        }
        let k = (k - 1).clamp(1, 20);
        self.pts[..k].copy_from_slice(&h[..k]);
        self.n = k;
    }

    /// Pixel bounds `[x0, y0, x1, y1]` (inclusive min, exclusive max), unclamped.
    fn bounds(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &self.pts[..self.n] {
            b = [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)];
        }
        b
    }

    /// Whether the hull may overlap the rectangle `[x0, x1] × [y0, y1]` (separating axes of
    /// the hull's edges; the caller has tested the bounds' axes). Conservative by `margin` px.
    fn may_touch(&self, x0: f64, y0: f64, x1: f64, y1: f64, margin: f64) -> bool {
        if self.n < 3 {
            return true;
        }
        let corners = [
            DVec2::new(x0, y0),
            DVec2::new(x1, y0),
            DVec2::new(x0, y1),
            DVec2::new(x1, y1),
        ];
        for i in 0..self.n {
            let p = self.pts[i];
            let q = self.pts[(i + 1) % self.n];
            let e = q - p;
            let len = e.length();
            if len <= 0.0 {
                continue;
            }
            // counter-clockwise in a y-up frame: the outside is to the right of p → q
            if corners.iter().all(|c| e.perp_dot(*c - p) / len < -margin) {
                return false;
            }
        }
        true
    }
}

/// One beam in GPU form (camera-relative in f64, then rounded), or `None` for a beam that
/// draws nothing (coincident endpoints).
pub(crate) fn beam_gpu(beam: &FlashBeam, params: &Flash, camera: DVec3) -> Option<BeamGpu> {
    let a = beam.a.as_dvec3() - camera;
    let d = beam.b.as_dvec3() - beam.a.as_dvec3();
    let len = d.length();
    if len.is_nan() || len <= 0.0 || !len.is_finite() {
        return None;
    }
    let rgb = beam.tint * params.color * params.intensity;
    Some(BeamGpu {
        a: a.as_vec3().to_array(),
        inv_width: 1.0 / beam.width,
        dir: (d / len).as_vec3().to_array(),
        inv_length: (1.0 / len) as f32,
        rgb: rgb.to_array(),
        seed: params.seed.wrapping_add(beam.seed),
    })
}

/// Bins `beams` into the 16×16 tiles of a `width × height` target under `view`: every tile the
/// beam's near-clipped footprint may touch gets the beam's index (in beam order). Beams that
/// draw nothing or lie off screen are left out.
///
/// # Errors
/// [`Error::InvalidParameter`] (`beam tiles`) when more than [`MAX_TILE_ENTRIES`] pairs are
/// binned.
pub(crate) fn bin(
    beams: &[FlashBeam],
    params: &Flash,
    view: &View,
    width: u32,
    height: u32,
    out: &mut Binning,
) -> Result<()> {
    out.beams.clear();
    out.tiles.clear();
    out.indices.clear();
    out.pairs.clear();
    let m = clip_from_rel(view);
    let grows = view.depth_grows_with_distance();
    let size = DVec2::new(f64::from(width), f64::from(height));
    let tiles_x = width.div_ceil(TILE);
    let tiles_y = height.div_ceil(TILE);
    let cam = view.camera_position;
    let t = f64::from(TILE);
    for beam in beams {
        let Some(g) = beam_gpu(beam, params, cam) else {
            continue;
        };
        let a = beam.a.as_dvec3() - cam;
        let b = beam.b.as_dvec3() - cam;
        let Some(f) = Footprint::of(a, b, f64::from(beam.width), &m, grows, size) else {
            continue;
        };
        let [bx0, by0, bx1, by1] = f.bounds();
        // tiles whose pixel centres the bounds may reach (one pixel of margin)
        let tx0 = ((bx0 - 1.0) / t).floor().max(0.0);
        let ty0 = ((by0 - 1.0) / t).floor().max(0.0);
        let tx1 = ((bx1 + 1.0) / t).floor().min(f64::from(tiles_x) - 1.0);
        let ty1 = ((by1 + 1.0) / t).floor().min(f64::from(tiles_y) - 1.0);
        if !(tx0 <= tx1 && ty0 <= ty1) {
            continue;
        }
        let index = out.beams.len() as u64;
        let mut any = false;
        for ty in ty0 as u32..=ty1 as u32 {
            for tx in tx0 as u32..=tx1 as u32 {
                let (x0, y0) = (f64::from(tx) * t, f64::from(ty) * t);
                if !f.may_touch(x0, y0, x0 + t, y0 + t, 1.0) {
                    continue;
                }
                if out.pairs.len() >= MAX_TILE_ENTRIES {
                    return Err(Error::invalid(
                        LABEL,
                        "beam tiles",
                        format!("> {MAX_TILE_ENTRIES}"),
                        "at most 2^21 (tile, beam) pairs per frame: fewer or smaller beams",
                    ));
                }
                let id = u64::from(ty * tiles_x + tx);
                out.pairs.push(id << 32 | index);
                any = true;
            }
        }
        if any {
            out.beams.push(g);
        }
    }
    out.pairs.sort_unstable();
    let mut i = 0;
    while i < out.pairs.len() {
        let id = (out.pairs[i] >> 32) as u32;
        let first = out.indices.len() as u32;
        while i < out.pairs.len() && (out.pairs[i] >> 32) as u32 == id {
            out.indices.push(out.pairs[i] as u32);
            i += 1;
        }
        let (tx, ty) = (id % tiles_x, id / tiles_x);
        let count = out.indices.len() as u32 - first;
        out.tiles.push([tx | ty << 16, first, count, 0]);
    }
    Ok(())
}

/// How many 16×16 tiles of a `width × height` target `beams` touch under `view` (what the
/// node dispatches: one workgroup each; 0 records nothing). Allocates; for estimates and
/// tools, not for the frame.
///
/// # Errors
/// As the node's `prepare` ([`Error::InvalidParameter`] past [`MAX_TILE_ENTRIES`]).
pub fn touched_tiles(
    beams: &[FlashBeam],
    params: &Flash,
    view: &View,
    width: u32,
    height: u32,
) -> Result<usize> {
    let mut b = Binning::default();
    bin(beams, params, view, width, height, &mut b)?;
    Ok(b.tiles.len())
}

/// Workgroups of the dispatch over `tiles` touched tiles (rows of
/// [`super::gpu::DISPATCH_ROW`]).
pub(crate) fn dispatch(tiles: u32) -> [u32; 3] {
    let row = super::gpu::DISPATCH_ROW;
    [tiles.min(row), tiles.div_ceil(row), 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn view(w: u32, h: u32) -> View {
        View::look_at(
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::ZERO,
            1.0,
            [w, h],
            0.1,
            100.0,
        )
    }

    #[test]
    fn a_small_beam_touches_only_nearby_tiles() {
        let mut b = Binning::default();
        let beam = FlashBeam::new(Vec3::new(-0.2, 0.0, 0.0), Vec3::new(0.2, 0.0, 0.0));
        bin(&[beam], &Flash::ARC, &view(256, 256), 256, 256, &mut b).unwrap();
        assert_eq!(b.beams.len(), 1);
        // the beam spans about ±0.2/(5·tan 0.5)·128 = ±9.4 px around the centre
        assert!(b.tiles.len() <= 9, "{} tiles", b.tiles.len());
        assert!(!b.tiles.is_empty());
    }

    #[test]
    fn a_diagonal_beam_touches_a_strip_not_its_box() {
        let mut b = Binning::default();
        let beam = FlashBeam {
            width: 0.02,
            ..FlashBeam::new(Vec3::new(-2.0, -2.0, 0.0), Vec3::new(2.0, 2.0, 0.0))
        };
        bin(&[beam], &Flash::ARC, &view(512, 512), 512, 512, &mut b).unwrap();
        // the bounding box covers about 27² tiles; a strip about 27·3
        assert!(b.tiles.len() < 120, "{} tiles", b.tiles.len());
    }

    #[test]
    fn off_screen_behind_and_degenerate_beams_bin_nothing() {
        let mut b = Binning::default();
        let beams = [
            FlashBeam::new(Vec3::new(0.0, 0.0, 10.0), Vec3::new(1.0, 0.0, 10.0)),
            FlashBeam::new(Vec3::new(50.0, 0.0, 0.0), Vec3::new(51.0, 0.0, 0.0)),
            FlashBeam::new(Vec3::ONE, Vec3::ONE),
        ];
        bin(&beams, &Flash::ARC, &view(64, 64), 64, 64, &mut b).unwrap();
        assert!(b.beams.is_empty() && b.tiles.is_empty());
    }

    #[test]
    fn one_endpoint_behind_the_camera_is_clipped_and_bounded() {
        let mut b = Binning::default();
        let beam = FlashBeam::new(Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 1e5));
        bin(&[beam], &Flash::ARC, &view(64, 64), 64, 64, &mut b).unwrap();
        assert_eq!(b.beams.len(), 1);
        assert!(b.tiles.len() <= 16);
        assert!(b.indices.iter().all(|&i| i == 0));
    }

    #[test]
    fn strike_wraps_in_f64() {
        assert_eq!(strike(0.0, 8.0), 0);
        assert_eq!(strike(1.26, 8.0), 10);
        assert_eq!(strike(1e7, 8.0), 80_000_000);
        assert_eq!(strike(1e7, 0.0), 0);
        assert_eq!(strike(1e9, 1e3), (1e12f64.rem_euclid(4294967296.0)) as u32);
    }

    #[test]
    fn dispatch_wraps_long_tile_lists() {
        assert_eq!(dispatch(10), [10, 1, 1]);
        assert_eq!(dispatch(70000), [65535, 2, 1]);
    }

    #[test]
    fn every_key_composes_and_every_def_is_emitted() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        let mut emitted = std::collections::BTreeSet::new();
        for bits in 0..32u32 {
            let key = FlashPipelineKey {
                tier: if bits & 1 == 0 {
                    FlashTier::Classic
                } else {
                    FlashTier::Bolt
                },
                rgba32f: bits & 2 != 0,
                in_place: bits & 4 != 0,
                depth_ms: bits & 8 != 0,
                noise_volume: bits & 16 != 0,
            };
            let defs = key.defs();
            emitted.extend(defs.keys().copied());
            let m = c.compose(SHADER.0, SHADER.1, &defs).unwrap();
            assert!(m.entry_points.iter().any(|e| e.name == key.entry_point()));
        }
        for line in SHADER.1.lines().map(str::trim) {
            if let Some(d) = line
                .strip_prefix("#ifdef ")
                .or(line.strip_prefix("#ifndef "))
            {
                assert!(emitted.contains(d.trim()), "{d} is never emitted");
            }
        }
    }
}
