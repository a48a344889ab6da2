//! The water frame as pure CPU data: from the settings, the planes and the target, which
//! kernels run (a typed [`WaterPipelineKey`] each), the screen rectangle the water can cover
//! (nothing is recorded when it is empty), the FFT stages and the uniforms. Computed without
//! a GPU and unit-tested here; [`super::node`] realises it.

use glam::{DVec3, DVec4};

use super::gpu::{FftStage, OceanUniform, PlaneGpu, WaterUniform, FLAG_DEPTH_GROWS};
use super::settings::{Water, WaterPlane, WaterTier, MAX_PLANES};
use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::noise::NoiseSource;
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::{wrap_time, View};

const LABEL: &str = "water";

pub(crate) const SURFACE: (&str, &str) = (
    "wgsl/water/surface.wgsl",
    include_str!("../../../wgsl/water/surface.wgsl"),
);
pub(crate) const FFT: (&str, &str) = (
    "wgsl/water/fft.wgsl",
    include_str!("../../../wgsl/water/fft.wgsl"),
);

/// One water kernel: a WGSL file and one of its entry points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kernel {
    /// `surface.wgsl` `classic`.
    Classic,
    /// `surface.wgsl` `ocean`.
    Ocean,
    /// `fft.wgsl` `spectrum`.
    Spectrum,
    /// `fft.wgsl` `fft_stage`.
    FftStage,
    /// `fft.wgsl` `assemble`.
    Assemble,
}

impl Kernel {
    pub(crate) fn shader(self) -> (&'static str, &'static str) {
        match self {
            Kernel::Classic | Kernel::Ocean => SURFACE,
            _ => FFT,
        }
    }

    pub(crate) fn entry_point(self) -> &'static str {
        match self {
            Kernel::Classic => "classic",
            Kernel::Ocean => "ocean",
            Kernel::Spectrum => "spectrum",
            Kernel::FftStage => "fft_stage",
            Kernel::Assemble => "assemble",
        }
    }
}

/// Everything one water pipeline is specialised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct WaterPipelineKey {
    pub kernel: Kernel,
    /// The color format is Rgba32Float (else Rgba16Float). Surface kernels only.
    pub rgba32f: bool,
    /// The color is bound read_write (Ocean only; Classic writes only).
    pub in_place: bool,
    /// Multisampled depth. Surface kernels only.
    pub depth_ms: bool,
    /// Classic reads the shared noise volume (else ALU noise).
    pub noise_volume: bool,
}

impl WaterPipelineKey {
    /// An FFT-chain kernel (no target-dependent defs).
    pub(crate) fn fft(kernel: Kernel) -> Self {
        Self {
            kernel,
            rgba32f: false,
            in_place: false,
            depth_ms: false,
            noise_volume: false,
        }
    }

    /// The shader defs of the key (each one the WGSL of [`Kernel::shader`] reads).
    pub(crate) fn defs(&self) -> ShaderDefs {
        let mut d = ShaderDefs::new();
        let on = ShaderDef::Bool(true);
        if self.depth_ms {
            d.insert("DEPTH_MS", on);
        }
        if self.in_place {
            d.insert("COLOR_RW", on);
        }
        if self.rgba32f {
            d.insert("OUT_RGBA32F", on);
        }
        if self.noise_volume {
            d.insert("NOISE_VOLUME", on);
        }
        d
    }
}

/// What the plan depends on from the frame's targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TargetInfo {
    pub format: wgpu::TextureFormat,
    pub depth_samples: u32,
    pub in_place: bool,
    pub width: u32,
    pub height: u32,
}

/// The Ocean tier's FFT chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct OceanPlan {
    pub n: u32,
    pub cascades: u32,
    /// `2 log2 n` stages (rows then columns); even, so the result lands in the first buffers.
    pub stages: u32,
    /// Workgroups of `spectrum` / `assemble` (8×8 per cascade layer).
    pub field_dispatch: [u32; 3],
    /// Workgroups of one stage (64 threads per row, n rows, all cascades).
    pub stage_dispatch: [u32; 3],
}

/// One frame's work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct WaterPlan {
    pub target: TargetInfo,
    pub surface: WaterPipelineKey,
    /// The pixel rectangle the surface kernel covers, `[x0, y0, x1, y1)`; `None`: no water
    /// in view, nothing is recorded.
    pub rect: Option<[u32; 4]>,
    pub surface_dispatch: [u32; 3],
    pub ocean: Option<OceanPlan>,
    /// A node-owned copy of the color is needed (Ocean without `read_write`).
    pub scratch: bool,
}

/// Plans a frame of `water` over `target`; `rect` from [`screen_rect`].
///
/// # Errors
/// [`Error::UnsupportedFormat`] for a color format other than Rgba16Float / Rgba32Float.
pub(crate) fn plan(water: &Water, target: TargetInfo, rect: Option<[u32; 4]>) -> Result<WaterPlan> {
    let rgba32f = match target.format {
        wgpu::TextureFormat::Rgba16Float => false,
        wgpu::TextureFormat::Rgba32Float => true,
        format => {
            return Err(Error::UnsupportedFormat {
                node: LABEL,
                format,
                reason: "water writes from compute: Rgba16Float or Rgba32Float with \
                         STORAGE_BINDING (+ TEXTURE_BINDING without read_write)",
            })
        }
    };
    let ocean = water.tier == WaterTier::Ocean;
    let surface = WaterPipelineKey {
        kernel: if ocean {
            Kernel::Ocean
        } else {
            Kernel::Classic
        },
        rgba32f,
        in_place: ocean && target.in_place,
        depth_ms: target.depth_samples > 1,
        noise_volume: !ocean && water.noise_source == NoiseSource::Volume,
    };
    let surface_dispatch = rect.map_or([0, 0, 1], |[x0, y0, x1, y1]| {
        workgroups_2d(x1 - x0, y1 - y0)
    });
    let ocean = (ocean && rect.is_some()).then(|| {
        let n = water.fft_size;
        OceanPlan {
            n,
            cascades: water.cascades,
            stages: 2 * n.ilog2(),
            field_dispatch: [n.div_ceil(8), n.div_ceil(8), water.cascades],
            stage_dispatch: [(n / 2).div_ceil(64), n, water.cascades],
        }
    });
    Ok(WaterPlan {
        target,
        surface,
        rect,
        surface_dispatch,
        ocean,
        scratch: surface.kernel == Kernel::Ocean && !target.in_place && rect.is_some(),
    })
}

/// The FFT stages of an `n`-point 2D inverse FFT: rows, then columns.
pub(crate) fn fft_stages(n: u32) -> impl Iterator<Item = FftStage> {
    let log = n.ilog2();
    (0..2).flat_map(move |axis| {
        (0..log).map(move |s| FftStage {
            n,
            span: 1 << s,
            axis,
            pad: 0,
        })
    })
}

/// The pixel rectangle `[x0, y0, x1, y1)` of a `w × h` target that the planes' boxes (each
/// plane's rectangle ± `slab` in height) can cover seen from `view`, or `None` when every box
/// lies outside the view frustum or behind the camera (or there are no planes). Conservative:
/// a box with some corners at or behind the camera plane covers the whole target.
pub(crate) fn screen_rect(
    view: &View,
    planes: &[WaterPlane],
    slab: f64,
    w: u32,
    h: u32,
) -> Option<[u32; 4]> {
    let m = view.clip_from_view.as_dmat4() * view.view_from_world_relative();
    let cam = view.camera_position;
    let (mut lo, mut hi) = (
        glam::DVec2::splat(f64::INFINITY),
        glam::DVec2::splat(-f64::INFINITY),
    );
    let mut any = false;
    for p in planes {
        let c = p.center.as_dvec3() - cam;
        let half = p.size.as_dvec2() * 0.5;
        let mut clips = [DVec4::ZERO; 8];
        for (i, clip) in clips.iter_mut().enumerate() {
            let s = |b: usize| if i & b != 0 { 1.0 } else { -1.0 };
            let corner = c + DVec3::new(s(1) * half.x, s(2) * slab.max(1e-3), s(4) * half.y);
            *clip = m * corner.extend(1.0);
        }
        let behind = |c: &DVec4| !c.is_finite() || c.w <= 1e-9;
        if clips.iter().all(behind) {
            // entirely behind the camera
            continue;
        }
        if clips.iter().any(behind) {
            return Some([0, 0, w, h]);
        }
        let out = |f: &dyn Fn(&DVec4) -> bool| clips.iter().all(f);
        if out(&|c| c.x > c.w)
            || out(&|c| c.x < -c.w)
            || out(&|c| c.y > c.w)
            || out(&|c| c.y < -c.w)
        {
            continue;
        }
        any = true;
        for c in clips {
            let ndc =
                glam::DVec2::new(c.x / c.w, c.y / c.w).clamp(-glam::DVec2::ONE, glam::DVec2::ONE);
            lo = lo.min(ndc);
            hi = hi.max(ndc);
        }
    }
    if !any {
        return None;
    }
    let (wf, hf) = (f64::from(w), f64::from(h));
    let x0 = (((lo.x + 1.0) * 0.5 * wf).floor() - 1.0).clamp(0.0, wf) as u32;
    let x1 = (((hi.x + 1.0) * 0.5 * wf).ceil() + 1.0).clamp(0.0, wf) as u32;
    let y0 = (((1.0 - hi.y) * 0.5 * hf).floor() - 1.0).clamp(0.0, hf) as u32;
    let y1 = (((1.0 - lo.y) * 0.5 * hf).ceil() + 1.0).clamp(0.0, hf) as u32;
    (x1 > x0 && y1 > y0).then_some([x0, y0, x1, y1])
}

/// The columns `(ray_x, ray_y, ray_mid, ray_depth)` of the camera-relative `world_from_clip`
/// with the pixel → NDC map folded in, in f64 (fog's construction).
fn ray_columns(view: &View, w: u32, h: u32) -> [[f32; 4]; 4] {
    let m = (view.clip_from_view.as_dmat4() * view.view_from_world_relative()).inverse();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let f = |v: DVec4| v.as_vec4().to_array();
    [
        f(m.x_axis * (2.0 / w)),
        f(m.y_axis * (-2.0 / h)),
        f(m.w_axis - m.x_axis + m.y_axis + m.z_axis * 0.5),
        f(m.z_axis),
    ]
}

/// Classic's noise tile coordinates of the camera: `(cam.x s − dir.x v t, cam.z s − dir.z v t,
/// morph t)`, each wrapped to \[0, 1) in f64.
pub(crate) fn noise_origin(view: &View, water: &Water) -> [f32; 3] {
    let s = f64::from(water.noise_scale);
    let dir = water.wind_direction.as_dvec2().normalize_or_zero();
    let v = f64::from(water.wave_speed);
    let c = view.camera_position;
    let slide = |d: f64| f64::from(view.phase(d * v));
    let x = wrap_time(c.x * s, 1.0) - slide(dir.x);
    let z = wrap_time(c.z * s, 1.0) - slide(dir.y);
    let m = f64::from(view.phase(f64::from(water.morph_speed)));
    [wrap_time(x, 1.0) as f32, wrap_time(z, 1.0) as f32, m as f32]
}

/// The surface uniform of a `width × height` frame.
#[allow(clippy::too_many_arguments)]
pub(crate) fn uniform(
    water: &Water,
    view: &View,
    width: u32,
    height: u32,
    planes: &[WaterPlane],
    slab: f64,
    has_env: bool,
    rect: [u32; 4],
) -> WaterUniform {
    let rays = ray_columns(view, width, height);
    let cam = view.camera_position;
    let mut gpu_planes = [PlaneGpu::default(); MAX_PLANES];
    for (g, p) in gpu_planes.iter_mut().zip(planes) {
        g.center = (p.center.as_dvec3() - cam).as_vec3().to_array();
        g.half = (p.size * 0.5).to_array();
    }
    let n = water.fft_size.max(1);
    let uv = |c: usize| {
        let l = f64::from(water.patch_sizes[c]);
        [
            wrap_time(cam.x / l, 1.0) as f32,
            wrap_time(cam.z / l, 1.0) as f32,
        ]
    };
    let [u0, u1, u2] = [uv(0), uv(1), uv(2)];
    let mut flags = 0;
    if view.depth_grows_with_distance() {
        flags |= FLAG_DEPTH_GROWS;
    }
    let sun = water.sun_direction.normalize_or_zero();
    WaterUniform {
        ray_x: rays[0],
        ray_y: rays[1],
        ray_mid: rays[2],
        ray_depth: rays[3],
        water_color: water.water_color.to_array(),
        b: water.b,
        sky_color: water.sky_color.to_array(),
        f: water.f,
        sun_dir: sun.to_array(),
        normal_scale: water.normal_scale,
        sun_color: water.sun_color.to_array(),
        glint_power: water.glint_power,
        shallow_color: water.shallow_color.to_array(),
        max_distance: water.max_distance,
        absorption: water.absorption.to_array(),
        slab: slab as f32,
        sss_color: water.subsurface_color.to_array(),
        has_env: u32::from(has_env),
        foam_color: water.foam.color.to_array(),
        noise_scale: water.noise_scale,
        noise_origin: noise_origin(view, water),
        plane_count: planes.len().min(MAX_PLANES) as u32,
        cam_uv01: [u0[0], u0[1], u1[0], u1[1]],
        cam_uv2: [u2[0], u2[1], 0.5 / n as f32, 0.0],
        inv_patch: [
            1.0 / water.patch_sizes[0],
            1.0 / water.patch_sizes[1],
            1.0 / water.patch_sizes[2],
            0.0,
        ],
        size: [width, height],
        origin: [rect[0], rect[1]],
        cascades: water.cascades,
        steps: water.steps,
        flags,
        pad: 0,
        planes: gpu_planes,
    }
}

/// The spectrum / assemble uniform at the view's time (phases wrapped in f64).
pub(crate) fn ocean_uniform(water: &Water, view: &View) -> OceanUniform {
    let (tau, tau4096) = super::spectrum::phases(view.time, f64::from(water.loop_period));
    let dt = if view.delta_time.is_finite() {
        view.delta_time.max(0.0)
    } else {
        0.0
    };
    OceanUniform {
        n: water.fft_size,
        cascades: water.cascades,
        tau: tau as f32,
        tau4096: tau4096 as f32,
        choppiness: water.choppiness,
        foam_threshold: water.foam.threshold,
        foam_amount: water.foam.amount,
        foam_keep: (-f64::from(water.foam.decay) * dt).exp() as f32,
    }
}

/// The init buffer of the Ocean tier: per element of every cascade two vec4,
/// `(h₀(k), conj(h₀(−k)))` and `(kx, kz, M_hi, M_lo)`; and the slab half height (the sum of
/// the cascades' strict height bounds).
pub(crate) fn ocean_init(water: &Water) -> (Vec<[f32; 4]>, f64) {
    let n = water.fft_size;
    let mut out = Vec::with_capacity((2 * n * n * water.cascades) as usize);
    let mut slab = 0.0;
    for c in 0..water.cascades as usize {
        let w = super::spectrum::cascade_waves(water, c);
        slab += w.height_bound;
        let dk = std::f64::consts::TAU / w.patch;
        for v in 0..n {
            for u in 0..n {
                let i = (v * n + u) as usize;
                let j = (((n - v) % n) * n + (n - u) % n) as usize;
                let a = w.h0[i];
                let b = w.h0[j];
                out.push([a[0] as f32, a[1] as f32, b[0] as f32, -b[1] as f32]);
                let mx = super::spectrum::signed_index(u, n) as f64 * dk;
                let mz = super::spectrum::signed_index(v, n) as f64 * dk;
                let m = w.omega_m[i];
                out.push([mx as f32, mz as f32, (m >> 12) as f32, (m & 4095) as f32]);
            }
        }
    }
    (out, slab)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(w: u32, h: u32, in_place: bool) -> TargetInfo {
        TargetInfo {
            format: wgpu::TextureFormat::Rgba16Float,
            depth_samples: 1,
            in_place,
            width: w,
            height: h,
        }
    }

    #[test]
    fn tiers_plan_their_kernels() {
        let p = plan(&Water::CLASSIC, target(64, 32, false), Some([0, 0, 64, 32])).unwrap();
        assert_eq!(p.surface.kernel, Kernel::Classic);
        assert!(p.ocean.is_none() && !p.scratch && p.surface.noise_volume);
        assert!(!p.surface.defs().contains_key("COLOR_RW"));
        let p = plan(
            &Water::CALM_SEA,
            target(64, 32, false),
            Some([0, 16, 64, 32]),
        )
        .unwrap();
        assert_eq!(p.surface.kernel, Kernel::Ocean);
        assert!(p.scratch);
        assert_eq!(p.surface_dispatch, [4, 1, 1]);
        let o = p.ocean.unwrap();
        assert_eq!((o.n, o.stages, o.stage_dispatch), (128, 14, [1, 128, 3]));
        let p = plan(&Water::CALM_SEA, target(64, 32, true), None).unwrap();
        assert!(p.ocean.is_none() && !p.scratch && p.rect.is_none());
    }

    #[test]
    fn other_formats_are_typed_errors() {
        let t = TargetInfo {
            format: wgpu::TextureFormat::Rgba8Unorm,
            ..target(8, 8, true)
        };
        assert!(matches!(
            plan(&Water::CLASSIC, t, None),
            Err(Error::UnsupportedFormat { .. })
        ));
    }

    #[test]
    fn fft_stages_are_rows_then_columns() {
        let s: Vec<_> = fft_stages(8).map(|s| (s.span, s.axis)).collect();
        assert_eq!(s, [(1, 0), (2, 0), (4, 0), (1, 1), (2, 1), (4, 1)]);
    }

    #[test]
    fn screen_rect_culls_water_out_of_view() {
        let v = View::look_at(
            glam::Vec3::new(0.0, 2.0, 0.0),
            glam::Vec3::new(0.0, 2.0, -10.0),
            1.0,
            [64, 32],
            0.1,
            1000.0,
        );
        let near = WaterPlane::new(glam::Vec3::new(0.0, 0.0, -50.0), glam::Vec2::splat(20.0));
        let r = screen_rect(&v, &[near], 0.0, 64, 32).unwrap();
        // below the horizon only
        assert!(r[1] >= 15 && r[3] <= 32, "{r:?}");
        // a plane 100 units to the right of a narrow view is not seen
        let side = WaterPlane::new(glam::Vec3::new(500.0, 0.0, -50.0), glam::Vec2::splat(20.0));
        assert_eq!(screen_rect(&v, &[side], 0.0, 64, 32), None);
        assert_eq!(screen_rect(&v, &[], 0.0, 64, 32), None);
        let behind = WaterPlane::new(glam::Vec3::new(0.0, 0.0, 500.0), glam::Vec2::splat(10.0));
        assert_eq!(screen_rect(&v, &[behind], 0.0, 64, 32), None);
        // a plane under the camera covers everything (corners behind the camera)
        let big = WaterPlane::new(glam::Vec3::ZERO, glam::Vec2::splat(1e5));
        assert_eq!(screen_rect(&v, &[big], 0.0, 64, 32), Some([0, 0, 64, 32]));
    }

    #[test]
    fn every_def_in_the_shaders_is_one_the_planner_emits() {
        let mut emitted = std::collections::BTreeSet::new();
        for water in [
            Water::CLASSIC,
            Water::CALM_SEA,
            Water {
                noise_source: NoiseSource::Alu,
                ..Water::CLASSIC
            },
        ] {
            for (fmt, ip, samples) in [
                (wgpu::TextureFormat::Rgba16Float, true, 1),
                (wgpu::TextureFormat::Rgba32Float, false, 4),
            ] {
                let t = TargetInfo {
                    format: fmt,
                    depth_samples: samples,
                    ..target(8, 8, ip)
                };
                let p = plan(&water, t, Some([0, 0, 8, 8])).unwrap();
                emitted.extend(p.surface.defs().into_keys());
            }
        }
        for (path, source) in [SURFACE, FFT] {
            for line in source.lines().map(str::trim) {
                if let Some(def) = line
                    .strip_prefix("#ifdef ")
                    .or_else(|| line.strip_prefix("#ifndef "))
                {
                    assert!(
                        emitted.contains(def.trim()),
                        "{path}: {def} is never emitted"
                    );
                }
            }
        }
    }

    #[test]
    fn every_kernel_composes() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        for kernel in [Kernel::Classic, Kernel::Ocean] {
            for (ms, ip, f32_out, vol) in [(false, false, false, false), (true, true, true, true)] {
                let key = WaterPipelineKey {
                    kernel,
                    rgba32f: f32_out,
                    in_place: ip && kernel == Kernel::Ocean,
                    depth_ms: ms,
                    noise_volume: vol && kernel == Kernel::Classic,
                };
                let (path, source) = kernel.shader();
                let m = c.compose(path, source, &key.defs()).unwrap();
                assert!(m
                    .entry_points
                    .iter()
                    .any(|e| e.name == kernel.entry_point()));
            }
        }
        let (path, source) = FFT;
        let m = c.compose(path, source, &ShaderDefs::new()).unwrap();
        for k in [Kernel::Spectrum, Kernel::FftStage, Kernel::Assemble] {
            assert!(m.entry_points.iter().any(|e| e.name == k.entry_point()));
        }
    }
}
