//! Stiff and extreme cases. Each case runs on the GPU (or validates parameters before GPU work)
//! and reports NaN/Inf counts, the largest value against its documented bound, and a status:
//! `ok`, `error:<kind>` (an invalid input rejected by validation, as documented) or `FAIL`.
//! The `stability` example prints them; `tests/stability.rs` runs the same list.

use glam::DVec3;

use crate::context::HeadlessContext;
use crate::error::{Error, Result};
use crate::harness::metrics::{compare, scan};
use crate::harness::offscreen::Offscreen;
use crate::noise::reference;
use sfumato::node::EffectNode;
use sfumato::noise::{NoiseProbe, NoiseProbeNode, NoiseSource, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

/// The status of one case.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseStatus {
    /// Rendered: finite, within bound, agreeing with the reference where it is finite.
    Ok,
    /// Rejected by validation with this error kind, as documented for that input.
    Rejected(&'static str),
    /// A NaN/Inf, an out-of-bound value, a disagreement, or an unexpected error.
    Fail(String),
}

impl CaseStatus {
    /// The CSV form: `ok`, `error:<kind>` or `FAIL`.
    pub fn csv(&self) -> String {
        match self {
            CaseStatus::Ok => "ok".into(),
            CaseStatus::Rejected(k) => format!("error:{k}"),
            CaseStatus::Fail(_) => "FAIL".into(),
        }
    }
}

/// What a case measured.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseOutcome {
    /// NaN values written.
    pub nan_count: u64,
    /// Inf values written.
    pub inf_count: u64,
    /// Largest value written.
    pub max_value: f64,
    /// Documented bound on the output.
    pub bound: f64,
    /// Verdict.
    pub status: CaseStatus,
}

impl CaseOutcome {
    /// An outcome for an input rejected by validation.
    pub fn rejected(kind: &'static str, bound: f64) -> Self {
        Self {
            nan_count: 0,
            inf_count: 0,
            max_value: 0.0,
            bound,
            status: CaseStatus::Rejected(kind),
        }
    }

    /// Judges measured values: FAIL on any NaN/Inf, a value above `bound`, or `disagreement`.
    pub fn judge(
        nan: u64,
        inf: u64,
        max_value: f64,
        bound: f64,
        disagreement: Option<String>,
    ) -> Self {
        let status = if nan > 0 || inf > 0 {
            CaseStatus::Fail(format!("{nan} NaN, {inf} Inf written"))
        } else if max_value > bound {
            CaseStatus::Fail(format!("max {max_value} above bound {bound}"))
        } else if let Some(d) = disagreement {
            CaseStatus::Fail(d)
        } else {
            CaseStatus::Ok
        };
        Self {
            nan_count: nan,
            inf_count: inf,
            max_value,
            bound,
            status,
        }
    }
}

/// One registered case.
pub struct StabilityCase {
    /// Effect (or shared module) name.
    pub effect: &'static str,
    /// Case name.
    pub name: &'static str,
    /// Runs the case. An `Err` is reported as `FAIL` (cases return typed rejections themselves).
    pub run: fn(&HeadlessContext) -> Result<CaseOutcome>,
}

/// Every case, shared modules first, then each compiled-in effect.
pub fn cases() -> Vec<StabilityCase> {
    let mut v = shared_cases();
    for e in crate::effects::entries() {
        v.extend((e.stability)());
    }
    v
}

fn shared_cases() -> Vec<StabilityCase> {
    vec![
        StabilityCase {
            effect: "noise",
            name: "alu_huge_coordinates_1e7",
            run: |ctx| noise_huge(ctx, NoiseSource::Alu, 1e7),
        },
        StabilityCase {
            effect: "noise",
            name: "volume_huge_coordinates_1e7",
            run: |ctx| noise_huge(ctx, NoiseSource::Volume, 1e7),
        },
        StabilityCase {
            effect: "noise",
            name: "alu_huge_time_1e12s",
            run: |ctx| noise_huge_time(ctx, 1e12),
        },
        StabilityCase {
            effect: "noise",
            name: "nan_offset_rejected",
            run: |_| {
                let p = NoiseProbe {
                    offset: [f32::NAN, 0.0],
                    ..NoiseProbe::ALU
                };
                Ok(match p.validate() {
                    Err(e) => CaseOutcome::rejected(e.kind(), 1.0),
                    Ok(()) => {
                        CaseOutcome::judge(0, 0, 0.0, 1.0, Some("NaN offset accepted".into()))
                    }
                })
            },
        },
        StabilityCase {
            effect: "noise",
            name: "size_300_rejected",
            run: |_| {
                let d = NoiseVolumeDesc {
                    size: 300,
                    ..Default::default()
                };
                Ok(match d.validate() {
                    Err(e) => CaseOutcome::rejected(e.kind(), 1.0),
                    Ok(()) => CaseOutcome::judge(0, 0, 0.0, 1.0, Some("size 300 accepted".into())),
                })
            },
        },
        StabilityCase {
            effect: "remap",
            name: "edges_gpu_vs_f64",
            run: |ctx| remap_edges(ctx, 0.25, 0.75, 3.0),
        },
        StabilityCase {
            effect: "remap",
            name: "smoothstep_x0_eq_x1",
            run: |ctx| remap_edges(ctx, 0.5, 0.5, 2.0),
        },
        StabilityCase {
            effect: "remap",
            name: "plywood_a_near_1",
            run: |ctx| remap_edges(ctx, 0.0, 1.0, 1.0 + 1e-6),
        },
        StabilityCase {
            effect: "remap",
            name: "plywood_a_eq_1_rejected",
            run: |_| {
                Ok(match sfumato::remap::plywood_inv_max(1.0) {
                    Err(e) => CaseOutcome::rejected(e.kind(), 1.0),
                    Ok(v) => CaseOutcome::judge(0, 0, v, 1.0, Some("a = 1 accepted".into())),
                })
            },
        },
    ]
}

/// Runs `node` once into a fresh `Rgba32Float` offscreen target ([`crate::render_once`]) and
/// reads it back.
///
/// # Errors
/// Node, readback and device validation errors.
pub fn render_node(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    mut node: Box<dyn EffectNode>,
    width: u32,
    height: u32,
    view: &View,
) -> Result<Vec<[f32; 4]>> {
    let target = Offscreen::new(
        &ctx.device,
        width,
        height,
        wgpu::TextureFormat::Rgba32Float,
        false,
    );
    crate::render::render_once(
        ctx,
        &mut [&mut *node],
        crate::render::RenderOnce {
            target: &target,
            view,
            composer,
            in_place: None,
        },
    )
}

/// The f64 reference image of a [`NoiseProbe`] in `Channels` layout at slice `z`.
pub fn probe_reference(p: &NoiseProbe, width: u32, height: u32, z: f64) -> Vec<[f64; 4]> {
    let mut v = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let uv = [
                (f64::from(x) + 0.5) / f64::from(width),
                (f64::from(y) + 0.5) / f64::from(height),
            ];
            // The shader computes the coordinate in f32: mirror that rounding, then evaluate in f64.
            let ux = (uv[0] as f32 * p.scale[0] + p.offset[0]) as f64;
            let uy = (uv[1] as f32 * p.scale[1] + p.offset[1]) as f64;
            v.push(reference::noise4(DVec3::new(ux, uy, z)));
        }
    }
    v
}

fn noise_huge(ctx: &HeadlessContext, source: NoiseSource, at: f32) -> Result<CaseOutcome> {
    let mut composer = ShaderComposer::new()?;
    let p = NoiseProbe {
        source,
        volume: NoiseVolumeDesc {
            size: 16,
            ..Default::default()
        },
        offset: [at, -at],
        slice: at,
        ..NoiseProbe::DEFAULT
    };
    let vol = match source {
        NoiseSource::Volume => Some(std::sync::Arc::new(NoiseVolume::new(
            &ctx.device,
            &ctx.queue,
            &mut composer,
            p.volume,
        )?)),
        NoiseSource::Alu => None,
    };
    let node = NoiseProbeNode::new(p, vol)?;
    let out = render_node(ctx, &mut composer, Box::new(node), 32, 32, &View::default())?;
    let s = scan(&out, 4);
    let below = (s.min_value < 0.0).then(|| format!("min {} below 0", s.min_value));
    Ok(CaseOutcome::judge(
        s.nan_count,
        s.inf_count,
        s.max_value,
        1.0,
        below,
    ))
}

fn noise_huge_time(ctx: &HeadlessContext, time: f64) -> Result<CaseOutcome> {
    let mut composer = ShaderComposer::new()?;
    let speed = 0.37f32;
    let p = NoiseProbe {
        slice_speed: speed,
        ..NoiseProbe::ALU
    };
    let view = View {
        time,
        ..View::default()
    };
    let node = NoiseProbeNode::new(p, None)?;
    let (w, h) = (32, 32);
    let out = render_node(ctx, &mut composer, Box::new(node), w, h, &view)?;
    // Reference: the slice phase taken exactly in f64 (what View::phase does).
    let z = sfumato::view::wrap_time(time * f64::from(speed), 1.0);
    let r = probe_reference(&p, w, h, z);
    let m = compare(&out, &r, w, 4);
    let bad = (m.max_abs > 1e-4).then(|| format!("max |gpu - f64| = {} > 1e-4", m.max_abs));
    Ok(CaseOutcome::judge(
        m.nan_count,
        m.inf_count,
        m.max_value,
        1.0,
        bad,
    ))
}

/// Inputs of the remap edge cases.
pub const REMAP_INPUTS: [f32; 14] = [
    0.0,
    1.0,
    0.5,
    0.25,
    0.75,
    -0.5,
    1.5,
    -1e30,
    1e30,
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1e-30,
    0.999_999,
];

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Zeroable, bytemuck::Pod)]
struct RemapParams {
    count: u32,
    x0: f32,
    x1: f32,
    a_minus_1: f32,
    inv_fmax: f32,
    _pad: [u32; 3],
}

/// Evaluates the WGSL remap functions on [`REMAP_INPUTS`] (5 outputs per input: bounce,
/// s-curve, smoothbump, smoothstep(x0, x1), plywood(a)).
///
/// # Errors
/// Parameter (plywood `a`), shader and readback errors.
pub fn remap_gpu(ctx: &HeadlessContext, x0: f32, x1: f32, a: f64) -> Result<Vec<f32>> {
    use wgpu::util::DeviceExt;
    let inv = sfumato::remap::plywood_inv_max(a)?;
    let mut composer = ShaderComposer::new()?;
    let pipe = composer.compute_pipeline(
        &ctx.device,
        "wgsl/harness/remap_eval.wgsl",
        include_str!("../../wgsl/harness/remap_eval.wgsl"),
        &Default::default(),
        "remap eval",
    )?;
    let n = REMAP_INPUTS.len() as u32;
    let params = RemapParams {
        count: n,
        x0,
        x1,
        a_minus_1: (a - 1.0) as f32,
        inv_fmax: inv as f32,
        _pad: [0; 3],
    };
    let ub = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let xb = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&REMAP_INPUTS),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let size = u64::from(n) * 5 * 4;
    let yb = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let rb = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipe.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: ub.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: xb.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: yb.as_entire_binding(),
            },
        ],
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipe);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups(n.div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&yb, 0, &rb, 0, size);
    ctx.queue.submit([enc.finish()]);
    let bytes = crate::readback::map_buffer(&ctx.device, &rb)?;
    ctx.check_errors()?;
    Ok(bytemuck::cast_slice(&bytes).to_vec())
}

/// The f64 reference of [`remap_gpu`] for one input.
///
/// # Errors
/// As [`sfumato::remap::plywood`].
pub fn remap_reference(x: f32, x0: f32, x1: f32, a: f64) -> Result<[f64; 5]> {
    use sfumato::remap::*;
    let x = f64::from(x);
    Ok([
        bounce(x),
        s_curve(x),
        smoothbump(x),
        smoothstep(f64::from(x0), f64::from(x1), x),
        plywood(x, a)?,
    ])
}

fn remap_edges(ctx: &HeadlessContext, x0: f32, x1: f32, a: f64) -> Result<CaseOutcome> {
    let gpu = match remap_gpu(ctx, x0, x1, a) {
        Err(e @ Error::Sfumato(sfumato::Error::InvalidParameter { .. })) => {
            return Ok(CaseOutcome::rejected(e.kind(), 1.0))
        }
        r => r?,
    };
    let (mut nan, mut inf, mut max_bounded, mut worst) = (0u64, 0u64, 0.0f64, None);
    for (i, &x) in REMAP_INPUTS.iter().enumerate() {
        let r = remap_reference(x, x0, x1, a)?;
        for k in 0..5 {
            let g = f64::from(gpu[i * 5 + k]);
            if g.is_nan() {
                nan += 1;
                continue;
            }
            if g.is_infinite() {
                inf += 1;
                continue;
            }
            // bounce is unbounded below by design; the others live in [0, 1].
            if k > 0 {
                max_bounded = max_bounded.max(g);
                if g < 0.0 {
                    worst = Some(format!("f{k}({x}) = {g} below 0"));
                }
            }
            // f32 evaluation: absolute 1e-6 plus relative 1e-5 (plywood: 1e-5 absolute,
            // transcendental functions in f32).
            let tol = if k == 4 {
                1e-5
            } else {
                1e-6 + 1e-5 * r[k].abs()
            };
            if (g - r[k]).abs() > tol {
                worst = Some(format!("f{k}({x}): gpu {g} vs f64 {}", r[k]));
            }
        }
    }
    Ok(CaseOutcome::judge(nan, inf, max_bounded, 1.0, worst))
}
