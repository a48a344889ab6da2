//! Error-against-run-time sweeps. Each effect contributes [`BenchCase`]s (a knob setting, its
//! timed output and the reference it is judged against); the `bench` example turns them into
//! `bench.csv`, `bench.md` and plots.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::DVec3;

use crate::context::HeadlessContext;
use crate::error::Result;
use crate::harness::offscreen::Offscreen;
use crate::harness::timing::{FrameTimer, GpuTimer, TimingStats};
use crate::noise::reference;
use sfumato::node::{run_nodes, EffectNode, PrepareContext};
use sfumato::noise::{NoiseFormat, NoiseProbe, NoiseProbeNode, NoiseVolume, NoiseVolumeDesc};
use sfumato::shader::ShaderComposer;
use sfumato::view::View;

/// How a sweep runs.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Target width in pixels. Default 1920.
    pub width: u32,
    /// Target height in pixels. Default 1080.
    pub height: u32,
    /// Small sweep for CI smoke runs (fewer knob values). Default false.
    pub quick: bool,
    /// Untimed frames before timing (≥ 10 for published figures). Default 10.
    pub warmup: u32,
    /// Timed frames (≥ 50 for published figures). Default 60.
    pub frames: u32,
}

impl Default for BenchConfig {
    fn default() -> Self {
        Self {
            width: 1920,
            height: 1080,
            quick: false,
            warmup: 10,
            frames: 60,
        }
    }
}

/// One measured knob setting.
#[derive(Clone, Debug)]
pub struct BenchCase {
    /// Effect (`noise`, `glow`, ...).
    pub effect: &'static str,
    /// Knob name (e.g. `volume_rgba8`).
    pub knob: String,
    /// Knob value (e.g. `128`).
    pub value: String,
    /// Whether this is the effect's default setting (marked in plots).
    pub is_default: bool,
    /// The scene the row is measured on (e.g. `4 lights`): plots draw one Pareto front per
    /// effect and scene. Not a CSV column (the CSV contract is unchanged).
    pub scene: String,
    /// Output read back after the timed frames.
    pub output: Vec<[f32; 4]>,
    /// The reference image (shared between the cases of one sweep).
    pub reference: Arc<Vec<[f64; 4]>>,
    /// Channels compared (1..=4).
    pub channels: usize,
    /// GPU time per scope path (`node`, `node/pass`).
    pub timing: BTreeMap<String, TimingStats>,
    /// The scope whose time is the row's time.
    pub scope: String,
    /// Bytes the node must at least read + write once (for its bandwidth-floor multiple).
    pub floor_bytes: u64,
}

/// Runs `nodes` for `cfg.warmup` untimed and `cfg.frames` timed frames into `target` (node-level
/// scopes), then a short detail run with per-pass scopes ([`FrameTimer`]).
///
/// # Errors
/// Node, profiler and device errors.
pub fn time_nodes(
    ctx: &HeadlessContext,
    composer: &mut ShaderComposer,
    nodes: &mut [Box<dyn EffectNode>],
    target: &Offscreen,
    view: &View,
    cfg: &BenchConfig,
) -> Result<BTreeMap<String, TimingStats>> {
    let mut timer = FrameTimer::new(&ctx.device, cfg.warmup, cfg.frames)?;
    for i in 0..timer.total() {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        timer.keep_warm(ctx, &mut enc, target)?;
        {
            let targets = timer.attach(i, target.targets()?);
            let mut cx = PrepareContext {
                device: &ctx.device,
                queue: &ctx.queue,
                composer,
                view,
            };
            run_nodes(nodes, &mut cx, &mut enc, &targets)?;
        }
        timer.submit(i, &ctx.device, &ctx.queue, enc)?;
    }
    let stats = timer.finish(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    Ok(stats)
}

/// Times a compute copy of a `width × height` Rgba16Float image (one read + one write per
/// pixel, [`sfumato::fullscreen::CopyPass`]): the measured bandwidth floor of a full-screen pass
/// on this adapter. Returns the copy's median/p90 and the bytes it moves.
///
/// # Errors
/// Profiler, shader and device errors.
pub fn time_copy_floor(ctx: &HeadlessContext, cfg: &BenchConfig) -> Result<(TimingStats, u64)> {
    let a = Offscreen::new(
        &ctx.device,
        cfg.width,
        cfg.height,
        wgpu::TextureFormat::Rgba16Float,
        false,
    );
    let b = Offscreen::new(
        &ctx.device,
        cfg.width,
        cfg.height,
        wgpu::TextureFormat::Rgba16Float,
        false,
    );
    let mut composer = ShaderComposer::new()?;
    let mut copy = sfumato::fullscreen::CopyPass::new();
    copy.prepare(
        &ctx.device,
        &mut composer,
        &a.color_view,
        &b.color_view,
        wgpu::TextureFormat::Rgba16Float,
    )?;
    let mut timer = GpuTimer::new(&ctx.device)?;
    let mut warmer = crate::harness::ClockWarmer::new(ctx)?;
    for i in 0..cfg.warmup + cfg.frames {
        timer.set_recording(i >= cfg.warmup);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        if let Some(w) = &mut warmer {
            // `a` is read by the copy: the load is ordered before it through `a`
            if i == 0 {
                w.encode_preroll(&ctx.device, &mut enc, &a)?;
            }
            w.encode(&ctx.device, &mut enc, &a)?;
        }
        {
            let targets = b.targets()?.with_profiler(timer.profiler());
            copy.encode(&mut enc, &targets, "copy", cfg.width, cfg.height);
        }
        timer.resolve(&mut enc);
        let index = ctx.queue.submit([enc.finish()]);
        timer.end_frame_pipelined(&ctx.device, &ctx.queue, Some(index))?;
    }
    timer.flush(&ctx.device, &ctx.queue)?;
    ctx.check_errors()?;
    let stats = timer.stats().get("copy").copied().unwrap_or(TimingStats {
        median_ms: f64::NAN,
        p90_ms: f64::NAN,
        frames: 0,
    });
    Ok((stats, 2 * u64::from(cfg.width) * u64::from(cfg.height) * 8))
}

/// Evaluates `f(x, y)` for every pixel on all cores (the f64 references at 1920×1080).
pub fn par_image(
    width: u32,
    height: u32,
    f: impl Fn(u32, u32) -> [f64; 4] + Sync,
) -> Vec<[f64; 4]> {
    let mut out = vec![[0.0; 4]; (width * height) as usize];
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .max(1);
    let rows_per = (height as usize).div_ceil(threads).max(1);
    std::thread::scope(|s| {
        for (ci, chunk) in out.chunks_mut(rows_per * width as usize).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (i, px) in chunk.iter_mut().enumerate() {
                    let idx = ci * rows_per * width as usize + i;
                    *px = f((idx % width as usize) as u32, (idx / width as usize) as u32);
                }
            });
        }
    });
    out
}

/// The probe used for the noise rows: one tile across the width (aspect kept), slice z = 0.37.
pub fn noise_bench_probe(cfg: &BenchConfig) -> NoiseProbe {
    NoiseProbe {
        scale: [1.0, cfg.height as f32 / cfg.width as f32],
        slice: 0.37,
        ..NoiseProbe::DEFAULT
    }
}

/// The noise rows: the probe sampling the volume at each size and format, and computing ALU
/// noise, each against the f64 reference. `emit` receives each case as it completes.
///
/// # Errors
/// Node, profiler and device errors.
pub fn bench_noise(
    ctx: &HeadlessContext,
    cfg: &BenchConfig,
    emit: &mut dyn FnMut(BenchCase),
) -> Result<()> {
    let base = noise_bench_probe(cfg);
    let (w, h) = (cfg.width, cfg.height);
    let reference = Arc::new(par_image(w, h, |x, y| {
        let ux = ((f64::from(x) + 0.5) / f64::from(w)) as f32 * base.scale[0] + base.offset[0];
        let uy = ((f64::from(y) + 0.5) / f64::from(h)) as f32 * base.scale[1] + base.offset[1];
        reference::noise4(DVec3::new(
            f64::from(ux),
            f64::from(uy),
            f64::from(base.slice),
        ))
    }));
    let sizes: &[u32] = if cfg.quick {
        &[16, 32]
    } else {
        &[16, 32, 64, 128, 256]
    };
    let mut settings: Vec<(Option<NoiseVolumeDesc>, String, String)> =
        vec![(None, "alu".into(), "4_octaves".into())];
    for format in NoiseFormat::ALL {
        for &size in sizes {
            settings.push((
                Some(NoiseVolumeDesc { size, format }),
                format!("volume_{}", format.name()),
                size.to_string(),
            ));
        }
    }
    let target = Offscreen::new(&ctx.device, w, h, wgpu::TextureFormat::Rgba32Float, false);
    for (desc, knob, value) in settings {
        let mut composer = ShaderComposer::new()?;
        let (probe, vol) = match desc {
            Some(d) => {
                let v = Arc::new(NoiseVolume::new(&ctx.device, &ctx.queue, &mut composer, d)?);
                (NoiseProbe { volume: d, ..base }, Some(v))
            }
            None => (
                NoiseProbe {
                    source: sfumato::noise::NoiseSource::Alu,
                    ..base
                },
                None,
            ),
        };
        let channels = desc.map_or(4, |d| d.format.channels());
        let mut nodes: Vec<Box<dyn EffectNode>> = vec![Box::new(NoiseProbeNode::new(probe, vol)?)];
        let timing = time_nodes(
            ctx,
            &mut composer,
            &mut nodes,
            &target,
            &View::default(),
            cfg,
        )?;
        let output = target.read(&ctx.device, &ctx.queue)?;
        emit(BenchCase {
            effect: "noise",
            scene: "noise field".into(),
            knob,
            value,
            is_default: desc == Some(NoiseVolumeDesc::default()),
            output,
            reference: reference.clone(),
            channels,
            timing,
            scope: "noise_probe".into(),
            floor_bytes: u64::from(w) * u64::from(h) * 16,
        });
    }
    Ok(())
}

/// A named sweep.
pub type BenchFn = fn(&HeadlessContext, &BenchConfig, &mut dyn FnMut(BenchCase)) -> Result<()>;

/// Every sweep compiled in: `(effect, sweep)`.
pub fn sweeps() -> Vec<(&'static str, BenchFn)> {
    let mut v: Vec<(&'static str, BenchFn)> = vec![("noise", bench_noise)];
    v.extend(crate::effects::entries().iter().map(|e| (e.name, e.bench)));
    v
}
