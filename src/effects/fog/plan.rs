//! The fog frame as pure CPU data: from the settings, the light count and the target, which
//! kernels run (a typed [`FogPipelineKey`] each), their dispatch sizes, the node-owned textures
//! and the uniform. Computed without a GPU and unit-tested here; [`super::node`] realises it.

use glam::{DVec3, DVec4};

use super::gpu::{FogUniform, LightGpu, FLAG_DEPTH_GROWS, FLAG_WRAP_NOISE, MAX_LIGHT_SLOTS};
use super::settings::{Fog, FogLight, FogTier, MarchResolution};
use super::UPSAMPLE_DEPTH_TOLERANCE;
use crate::error::{Error, Result};
use crate::fullscreen::workgroups_2d;
use crate::noise::NoiseSource;
use crate::shader::{ShaderDef, ShaderDefs};
use crate::view::{wrap_time, View};

const LABEL: &str = "fog";

/// Largest noise coordinate (tiles) the sampler's repeat addressing is trusted with unwrapped:
/// f32 then keeps 2⁻¹⁵ tile, under 1/128 texel of a 256³ volume.
const NOISE_UNWRAPPED_MAX: f32 = 256.0;

/// One fog kernel: a WGSL file and one of its entry points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kernel {
    /// `wgsl/fog/analytic.wgsl`, `classic`: the seed at full resolution, writes the color.
    Classic,
    /// `wgsl/fog/analytic.wgsl`, `integrated`: the closed form, writes the color.
    Integrated,
    /// `wgsl/fog/march.wgsl`, `march`: one ray per pixel, writes the color.
    March,
    /// `wgsl/fog/march.wgsl`, `march_half`: one ray per 2×2 block into the half textures.
    MarchHalf,
    /// `wgsl/fog/upsample.wgsl`, `upsample`: upsample + composite, writes the color.
    Upsample,
}

const ANALYTIC: (&str, &str) = (
    "wgsl/fog/analytic.wgsl",
    include_str!("../../../wgsl/fog/analytic.wgsl"),
);
const MARCH: (&str, &str) = (
    "wgsl/fog/march.wgsl",
    include_str!("../../../wgsl/fog/march.wgsl"),
);
const UPSAMPLE: (&str, &str) = (
    "wgsl/fog/upsample.wgsl",
    include_str!("../../../wgsl/fog/upsample.wgsl"),
);

impl Kernel {
    /// The WGSL file (path, source) holding the entry point.
    pub(crate) fn shader(self) -> (&'static str, &'static str) {
        match self {
            Kernel::Classic | Kernel::Integrated => ANALYTIC,
            Kernel::March | Kernel::MarchHalf => MARCH,
            Kernel::Upsample => UPSAMPLE,
        }
    }

    /// The entry point's name.
    pub(crate) fn entry_point(self) -> &'static str {
        match self {
            Kernel::Classic => "classic",
            Kernel::Integrated => "integrated",
            Kernel::March => "march",
            Kernel::MarchHalf => "march_half",
            Kernel::Upsample => "upsample",
        }
    }

    /// Whether the kernel marches (reads the noise, and the lights' march defs apply).
    fn marches(self) -> bool {
        matches!(self, Kernel::March | Kernel::MarchHalf)
    }
}

/// Color format of the host target (the two a compute pass can storage-write here).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) enum ColorFormat {
    #[default]
    Rgba16Float,
    Rgba32Float,
}

impl ColorFormat {
    /// The format, or the typed error for any other.
    pub(crate) fn of(format: wgpu::TextureFormat) -> Result<Self> {
        match format {
            wgpu::TextureFormat::Rgba16Float => Ok(Self::Rgba16Float),
            wgpu::TextureFormat::Rgba32Float => Ok(Self::Rgba32Float),
            _ => Err(Error::UnsupportedFormat {
                node: LABEL,
                format,
                reason: "fog writes from compute: Rgba16Float or Rgba32Float with \
                         STORAGE_BINDING (+ TEXTURE_BINDING without read_write)",
            }),
        }
    }

    /// The wgpu format.
    pub(crate) fn format(self) -> wgpu::TextureFormat {
        match self {
            Self::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
            Self::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
        }
    }
}

/// How a kernel that writes the host color binds it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct ColorIo {
    pub format: ColorFormat,
    /// `read_write` storage (else the node's copy is read, the target written).
    pub in_place: bool,
}

/// Everything one fog pipeline is specialised on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct FogPipelineKey {
    pub kernel: Kernel,
    /// The color binding, for every kernel but [`Kernel::MarchHalf`] (`None`).
    pub color: Option<ColorIo>,
    /// Multisampled depth (sample 0 is read).
    pub depth_ms: bool,
    /// The march reads the shared noise volume (else ALU noise). March kernels only.
    pub noise_volume: bool,
    /// `1..=MAX_LIGHT_SLOTS`: that many lights from the uniform; 0: the storage buffer.
    /// Not for [`Kernel::Upsample`] (0).
    pub light_slots: u32,
}

impl FogPipelineKey {
    /// The shader defs of the key (each one the WGSL of [`Kernel::shader`] reads).
    pub(crate) fn defs(&self) -> ShaderDefs {
        let mut d = ShaderDefs::new();
        let on = ShaderDef::Bool(true);
        if self.depth_ms {
            d.insert("DEPTH_MS", on);
        }
        if let Some(c) = self.color {
            if c.in_place {
                d.insert("COLOR_RW", on);
            }
            if c.format == ColorFormat::Rgba32Float {
                d.insert("OUT_RGBA32F", on);
            }
        }
        if self.noise_volume {
            d.insert("NOISE_VOLUME", on);
        }
        let n = self.light_slots;
        if n > 0 {
            d.insert("LIGHT_SLOTS", ShaderDef::UInt(n));
            if self.kernel.marches() && n == 1 {
                d.insert("SINGLE_LIGHT", on);
            }
            if self.kernel.marches() && n > 4 {
                d.insert("LIGHT_LANES_8", on);
            }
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

/// One frame's work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct FogPlan {
    pub target: TargetInfo,
    /// The kernel writing the color, and its workgroup counts.
    pub main: FogPipelineKey,
    pub main_dispatch: [u32; 3],
    /// Half resolution: the march kernel (recorded first in the same pass), its workgroup
    /// counts and the size of its two textures.
    pub march: Option<(FogPipelineKey, [u32; 3], [u32; 2])>,
    /// A node-owned copy of the color is needed (the color is not `read_write`).
    pub scratch: bool,
}

/// Plans a frame of `fog` with `light_count` lights over `target`.
///
/// # Errors
/// [`Error::UnsupportedFormat`] for a color format other than Rgba16Float / Rgba32Float.
pub(crate) fn plan(fog: &Fog, light_count: usize, target: TargetInfo) -> Result<FogPlan> {
    let color = ColorIo {
        format: ColorFormat::of(target.format)?,
        in_place: target.in_place,
    };
    let depth_ms = target.depth_samples > 1;
    let light_slots = if (1..=MAX_LIGHT_SLOTS).contains(&light_count) {
        light_count as u32
    } else {
        0
    };
    let noise_volume = fog.noise_source == NoiseSource::Volume;
    let key = |kernel, color| FogPipelineKey {
        kernel,
        color,
        depth_ms,
        noise_volume: noise_volume && Kernel::marches(kernel),
        light_slots: if kernel == Kernel::Upsample {
            0
        } else {
            light_slots
        },
    };
    let half = fog.tier == FogTier::Marched && fog.march_resolution == MarchResolution::Half;
    let (w, h) = (target.width, target.height);
    let (main, march) = if half {
        let hs = half_size(w, h);
        let m = key(Kernel::MarchHalf, None);
        (
            key(Kernel::Upsample, Some(color)),
            Some((m, workgroups_2d(hs[0], hs[1]), hs)),
        )
    } else {
        let k = match fog.tier {
            FogTier::Classic => Kernel::Classic,
            FogTier::Integrated => Kernel::Integrated,
            FogTier::Marched => Kernel::March,
        };
        (key(k, Some(color)), None)
    };
    Ok(FogPlan {
        target,
        main,
        main_dispatch: workgroups_2d(w, h),
        march,
        scratch: !target.in_place,
    })
}

/// Size of the half-resolution march textures: ⌈w/2⌉ × ⌈h/2⌉.
pub(crate) fn half_size(w: u32, h: u32) -> [u32; 2] {
    [w.div_ceil(2), h.div_ceil(2)]
}

/// The GPU light: position relative to `camera`, subtracted in f64 (the f32 input position
/// keeps its own rounding, ≤ 2⁻²⁴·|coordinate|; nothing is lost after it).
pub(crate) fn light_gpu(l: &FogLight, camera: DVec3) -> LightGpu {
    let rel = l.position.as_dvec3() - camera;
    LightGpu {
        position: rel.as_vec3().to_array(),
        c: l.attenuation.c,
        color: l.color.to_array(),
        q: l.attenuation.q,
        sqrt_q: l.attenuation.q.sqrt(),
        pad: [0.0; 3],
    }
}

/// The parameter uniform of a `width × height` frame of `fog` seen from `view`, with `lights`
/// (camera-relative, [`light_gpu`]) of which the first [`MAX_LIGHT_SLOTS`] go in its slots.
pub(crate) fn uniform(
    fog: &Fog,
    view: &View,
    width: u32,
    height: u32,
    lights: &[LightGpu],
) -> FogUniform {
    let mut flags = 0;
    if view.depth_grows_with_distance() {
        flags |= FLAG_DEPTH_GROWS;
    }
    // validated finite, so a plain comparison
    if 1.0 + fog.max_distance * fog.noise_scale > NOISE_UNWRAPPED_MAX {
        flags |= FLAG_WRAP_NOISE;
    }
    let rays = ray_columns(view, width, height);
    let mut u = FogUniform {
        mist_color: fog.mist_color.to_array(),
        density: fog.density,
        noise_origin: noise_origin(view, fog),
        noise_scale: fog.noise_scale,
        size: [width, height],
        light_count: lights.len() as u32,
        steps: fog.steps,
        max_distance: fog.max_distance,
        contrast: fog.contrast,
        jitter: u32::from(fog.jitter),
        frame: (view.frame % (1 << 24)) as u32,
        half_size: half_size(width, height),
        depth_tolerance: UPSAMPLE_DEPTH_TOLERANCE,
        flags,
        ray_x: rays[0],
        ray_y: rays[1],
        ray_mid: rays[2],
        ray_depth: rays[3],
        slots: [LightGpu::default(); MAX_LIGHT_SLOTS],
    };
    for (slot, l) in u.slots.iter_mut().zip(lights) {
        *slot = *l;
    }
    u
}

/// The columns `(ray_x, ray_y, ray_mid, ray_depth)` of the camera-relative `world_from_clip`
/// M with the map from target position `(x, y)` (pixels, `w × h`) to NDC
/// `(2x/w − 1, 1 − 2y/h)` folded in, in f64:
/// `M·(ndc, d, 1) = ray_x·x + ray_y·y + ray_mid + ray_depth·(d − 0.5)` (`ray_mid`: the point at
/// depth 0.5, which gives the ray's direction).
fn ray_columns(view: &View, w: u32, h: u32) -> [[f32; 4]; 4] {
    // camera-relative: the view matrix without its translation
    let m = (view.clip_from_view.as_dmat4() * view.view_from_world_relative()).inverse();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let f = |v: DVec4| v.as_vec4().to_array();
    [
        f(m.x_axis * (2.0 / w)),
        f(m.y_axis * (-2.0 / h)),
        // the point at depth 0.5 (the shader adds ray_depth (d − 0.5))
        f(m.w_axis - m.x_axis + m.y_axis + m.z_axis * 0.5),
        f(m.z_axis),
    ]
}

/// Noise tile coordinates of the camera, `camera·scale + offset + phase(scroll)`, wrapped to
/// \[0, 1) in f64.
fn noise_origin(view: &View, fog: &Fog) -> [f32; 3] {
    let s = f64::from(fog.noise_scale);
    let c = view.camera_position.to_array();
    let o = fog.noise_offset.to_array();
    let v = fog.noise_scroll.to_array();
    std::array::from_fn(|i| {
        let t = wrap_time(c[i] * s, 1.0)
            + wrap_time(f64::from(o[i]), 1.0)
            + f64::from(view.phase(f64::from(v[i])));
        wrap_time(t, 1.0) as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const F16: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

    fn target(w: u32, h: u32, in_place: bool, samples: u32) -> TargetInfo {
        TargetInfo {
            format: F16,
            depth_samples: samples,
            in_place,
            width: w,
            height: h,
        }
    }

    #[test]
    fn closed_forms_are_one_full_resolution_kernel() {
        for (fog, kernel) in [
            (Fog::CLASSIC, Kernel::Classic),
            (Fog::INTEGRATED, Kernel::Integrated),
        ] {
            let p = plan(&fog, 4, target(1920, 1080, true, 1)).unwrap();
            assert_eq!(p.main.kernel, kernel);
            assert_eq!(p.main.kernel.entry_point(), kernel.entry_point());
            assert_eq!(p.main_dispatch, [120, 68, 1]);
            assert!(p.march.is_none() && !p.scratch);
            assert!(!p.main.noise_volume, "only a march reads the volume");
            assert_eq!(p.main.light_slots, 4);
            let d = p.main.defs();
            assert_eq!(d.get("LIGHT_SLOTS"), Some(&ShaderDef::UInt(4)));
            assert!(d.contains_key("COLOR_RW") && d.len() == 2, "{d:?}");
        }
    }

    #[test]
    fn half_resolution_march_plans_two_kernels_and_its_textures() {
        let p = plan(&Fog::MARCHED, 1, target(97, 61, false, 4)).unwrap();
        assert_eq!(p.main.kernel, Kernel::Upsample);
        assert_eq!(p.main.light_slots, 0);
        assert!(!p.main.noise_volume && p.main.depth_ms && p.scratch);
        let (m, dispatch, size) = p.march.unwrap();
        assert_eq!(m.kernel, Kernel::MarchHalf);
        assert_eq!(m.color, None);
        assert_eq!(size, [49, 31]);
        assert_eq!(dispatch, [4, 2, 1]);
        assert_eq!(p.main_dispatch, [7, 4, 1]);
        let d = m.defs();
        for def in ["NOISE_VOLUME", "DEPTH_MS", "SINGLE_LIGHT", "LIGHT_SLOTS"] {
            assert!(d.contains_key(def), "{def}: {d:?}");
        }
    }

    #[test]
    fn full_resolution_march_and_light_counts() {
        let fog = Fog {
            march_resolution: MarchResolution::Full,
            noise_source: NoiseSource::Alu,
            ..Fog::MARCHED
        };
        for (n, slots, lanes8) in [(0, 0, false), (5, 5, true), (8, 8, true), (9, 0, false)] {
            let p = plan(&fog, n, target(16, 16, true, 1)).unwrap();
            assert_eq!(p.main.kernel, Kernel::March);
            assert!(p.march.is_none());
            assert_eq!(p.main.light_slots, slots);
            let d = p.main.defs();
            assert_eq!(d.contains_key("LIGHT_LANES_8"), lanes8);
            assert!(!d.contains_key("NOISE_VOLUME") && !d.contains_key("SINGLE_LIGHT"));
        }
    }

    #[test]
    fn other_formats_are_typed_errors() {
        let t = TargetInfo {
            format: wgpu::TextureFormat::Rgba8Unorm,
            ..target(8, 8, true, 1)
        };
        assert!(matches!(
            plan(&Fog::INTEGRATED, 1, t),
            Err(Error::UnsupportedFormat { .. })
        ));
        let t32 = TargetInfo {
            format: wgpu::TextureFormat::Rgba32Float,
            ..t
        };
        let p = plan(&Fog::INTEGRATED, 1, t32).unwrap();
        assert!(p.main.defs().contains_key("OUT_RGBA32F"));
        assert_eq!(p.main.color.unwrap().format.format(), t32.format);
    }

    #[test]
    fn uniform_carries_camera_relative_lights_and_flags() {
        let mut v = View::look_at(
            glam::Vec3::ZERO,
            glam::Vec3::NEG_Z,
            1.0,
            [16, 16],
            0.1,
            100.0,
        );
        v.camera_position = DVec3::new(1e6, 0.0, -1e6);
        let l = FogLight::STREET_LIGHT.at(glam::Vec3::new(1e6 + 4.0, 2.0, -1e6 - 8.0));
        let g = light_gpu(&l, v.camera_position);
        assert_eq!(g.position, [4.0, 2.0, -8.0]);
        assert_eq!(g.sqrt_q, 2f32.sqrt());
        let u = uniform(&Fog::INTEGRATED, &v, 15, 9, &[g; 9]);
        assert_eq!(u.light_count, 9);
        assert_eq!(u.half_size, [8, 5]);
        assert_eq!(u.slots, [g; MAX_LIGHT_SLOTS]);
        assert_eq!(u.flags & FLAG_DEPTH_GROWS, FLAG_DEPTH_GROWS);
        // 1 + 500 * 0.05 = 26 tiles: no wrapping
        assert_eq!(u.flags & FLAG_WRAP_NOISE, 0);
        assert!(u.noise_origin.iter().all(|c| (0.0..1.0).contains(c)));
    }

    #[test]
    fn depth_direction_of_the_projections() {
        let mut v = View::look_at(
            glam::Vec3::ZERO,
            glam::Vec3::NEG_Z,
            1.0,
            [16, 16],
            0.1,
            100.0,
        );
        assert!(v.depth_grows_with_distance());
        v.clip_from_view =
            glam::camera::rh::proj::directx::perspective_infinite_reverse(1.0, 1.0, 0.1);
        assert!(!v.depth_grows_with_distance());
    }

    /// Every key the planner can produce, over all settings, light counts and targets.
    fn every_plan_key() -> Vec<FogPipelineKey> {
        let mut keys = Vec::new();
        for tier in [FogTier::Classic, FogTier::Integrated, FogTier::Marched] {
            for res in [MarchResolution::Full, MarchResolution::Half] {
                for noise_source in [NoiseSource::Volume, NoiseSource::Alu] {
                    let fog = Fog {
                        tier,
                        march_resolution: res,
                        noise_source,
                        ..Fog::INTEGRATED
                    };
                    for n in 0..=MAX_LIGHT_SLOTS + 1 {
                        for (in_place, samples) in [(false, 1), (true, 4)] {
                            for format in [F16, wgpu::TextureFormat::Rgba32Float] {
                                let t = TargetInfo {
                                    format,
                                    ..target(9, 7, in_place, samples)
                                };
                                let p = plan(&fog, n, t).unwrap();
                                keys.push(p.main);
                                keys.extend(p.march.map(|m| m.0));
                            }
                        }
                    }
                }
            }
        }
        keys
    }

    #[test]
    fn every_def_in_the_shaders_is_one_the_planner_emits() {
        let emitted: std::collections::BTreeSet<&str> = every_plan_key()
            .iter()
            .flat_map(|k| k.defs().into_keys())
            .collect();
        let common = include_str!("../../../wgsl/fog/common.wgsl");
        for (path, source) in [ANALYTIC, MARCH, UPSAMPLE, ("wgsl/fog/common.wgsl", common)] {
            for line in source.lines().map(str::trim) {
                let used = line
                    .strip_prefix("#ifdef ")
                    .or_else(|| line.strip_prefix("#ifndef "))
                    .map(str::trim)
                    .into_iter()
                    .chain(line.split("#{").skip(1).filter_map(|r| r.split('}').next()));
                for def in used {
                    assert!(emitted.contains(def), "{path}: {def} is never emitted");
                }
            }
        }
        // and each emitted def is read somewhere
        let all = [ANALYTIC.1, MARCH.1, UPSAMPLE.1, common].concat();
        for def in emitted {
            assert!(all.contains(def), "{def} is emitted but read by no shader");
        }
    }

    #[test]
    fn every_kernel_composes() {
        let mut c = crate::shader::ShaderComposer::new().unwrap();
        for kernel in [
            Kernel::Classic,
            Kernel::Integrated,
            Kernel::March,
            Kernel::MarchHalf,
            Kernel::Upsample,
        ] {
            for light_slots in [0, 1, 3, 8] {
                for (depth_ms, in_place, f32_out) in [
                    (false, false, false),
                    (true, true, true),
                    (false, true, false),
                ] {
                    let color = (kernel != Kernel::MarchHalf).then_some(ColorIo {
                        format: if f32_out {
                            ColorFormat::Rgba32Float
                        } else {
                            ColorFormat::Rgba16Float
                        },
                        in_place,
                    });
                    let key = FogPipelineKey {
                        kernel,
                        color,
                        depth_ms,
                        noise_volume: kernel.marches() && depth_ms,
                        light_slots: if kernel == Kernel::Upsample {
                            0
                        } else {
                            light_slots
                        },
                    };
                    let (path, source) = kernel.shader();
                    let m = c.compose(path, source, &key.defs()).unwrap();
                    assert!(
                        m.entry_points
                            .iter()
                            .any(|e| e.name == kernel.entry_point()),
                        "{key:?}"
                    );
                }
            }
        }
    }
}
