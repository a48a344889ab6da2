//! Error against run time: every effect's quality knobs, GPU time (median, p90) against error
//! relative to a brute-force reference.
//!
//! `cargo run --release --example bench -- [--quick] [--size WxH] [--effects a,b] [--out DIR]`
//! writes `bench.csv`, `bench.md`, `passes.csv` (per-pass times with bandwidth-floor
//! multiples) and one `<effect>.png` plot per effect into DIR (default `target/bench/`).

mod support;

use std::collections::BTreeMap;
use std::path::PathBuf;

use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::bench::{sweeps, time_copy_floor, BenchCase, BenchConfig};
use sfumato_lab::harness::compare;
use support::plot::{plot_error_vs_time, PlotPoint};
use support::table::{fmt_num, progress, write_csv, write_markdown, BenchRow};

const USAGE: &str = "usage: bench [--quick] [--size WxH] [--effects a,b] [--out DIR]
  --quick        small size (160x90 unless --size), few knob values and frames (CI smoke run)
  --size WxH     target size (default 1920x1080)
  --effects a,b  only these sweeps (noise, glow, fog, ...)
  --out DIR      output directory (default target/bench/)";

fn main() {
    let args = support::args::parse(USAGE);
    if let Err(e) = run(args) {
        eprintln!("bench: {e}");
        std::process::exit(1);
    }
}

struct PassRow {
    effect: String,
    knob: String,
    value: String,
    scope: String,
    median: f64,
    p90: f64,
    floor_ms: f64,
}

fn run(args: support::args::Args) -> Result<(), Box<dyn std::error::Error>> {
    let ctx = HeadlessContext::new()?;
    let (width, height) = args
        .size
        .unwrap_or(if args.quick { (160, 90) } else { (1920, 1080) });
    let cfg = BenchConfig {
        width,
        height,
        quick: args.quick,
        warmup: if args.quick { 2 } else { 10 },
        frames: if args.quick { 5 } else { 60 },
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/bench"));
    std::fs::create_dir_all(&out)?;
    let adapter = ctx.info.name.clone();
    let backend = format!("{:?}", ctx.info.backend);
    eprintln!(
        "bench: {} at {width}x{height}, {} warm-up + {} timed frames{}",
        ctx.adapter_line(),
        cfg.warmup,
        cfg.frames,
        if ctx.has_timestamps() {
            ""
        } else {
            " (NO timestamp queries: times are NaN)"
        }
    );

    // The bandwidth floor as this adapter measures it: one read + one write of an Rgba16Float image.
    let (copy, copy_bytes) = time_copy_floor(&ctx, &cfg)?;
    let gbps = copy_bytes as f64 / (copy.median_ms * 1e-3) / 1e9;
    eprintln!(
        "bench: copy {width}x{height} rgba16f: {} ms median ({} GB/s read+write)",
        fmt_num(copy.median_ms),
        fmt_num(gbps)
    );

    let mut rows: Vec<BenchRow> = Vec::new();
    let mut passes: Vec<PassRow> = Vec::new();
    let mut plots: BTreeMap<&'static str, Vec<PlotPoint>> = BTreeMap::new();
    for (effect, sweep) in sweeps() {
        if let Some(list) = &args.effects {
            if !list.iter().any(|e| e == effect) {
                continue;
            }
        }
        let bar = progress(0, effect);
        let mut emit = |case: BenchCase| {
            bar.inc_length(1);
            let m = compare(&case.output, &case.reference, width, case.channels);
            // FLIP sees RGB: single-channel outputs are compared as gray images.
            let gray = |p: [f32; 4]| {
                if case.channels == 1 {
                    [p[0], p[0], p[0], 1.0]
                } else {
                    p
                }
            };
            let reference32: Vec<[f32; 4]> = case
                .reference
                .iter()
                .map(|p| gray([p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32]))
                .collect();
            let output: Vec<[f32; 4]> = case.output.iter().map(|&p| gray(p)).collect();
            let flip = support::flip::flip_mean(&output, &reference32, width, height);
            let t = case.timing.get(&case.scope).copied();
            let (median, p90) = t.map_or((f64::NAN, f64::NAN), |t| (t.median_ms, t.p90_ms));
            let floor_ms = case.floor_bytes as f64 / (gbps * 1e9) * 1e3;
            for (scope, s) in &case.timing {
                let pass_floor = if *scope == case.scope {
                    floor_ms
                } else {
                    f64::NAN
                };
                passes.push(PassRow {
                    effect: case.effect.to_string(),
                    knob: case.knob.clone(),
                    value: case.value.clone(),
                    scope: scope.clone(),
                    median: s.median_ms,
                    p90: s.p90_ms,
                    floor_ms: pass_floor,
                });
            }
            plots.entry(case.effect).or_default().push(PlotPoint {
                label: format!("{} {}", case.knob, case.value),
                ms: median,
                error: m.rel_rmse,
                is_default: case.is_default,
                scene: case.scene.clone(),
            });
            rows.push(BenchRow {
                effect: case.effect.to_string(),
                knob: case.knob,
                value: case.value,
                width,
                height,
                gpu_ms_median: median,
                gpu_ms_p90: p90,
                rel_rmse: m.rel_rmse,
                max_abs: m.max_abs,
                flip_mean: f64::from(flip),
                nan_count: m.nan_count,
                inf_count: m.inf_count,
                adapter: adapter.clone(),
                backend: backend.clone(),
            });
            bar.inc(1);
        };
        sweep(&ctx, &cfg, &mut emit)?;
        bar.finish_and_clear();
    }

    write_csv(&out.join("bench.csv"), &rows)?;
    let notes = format!(
        "Bandwidth floor measured in the same run: copy of a {width}x{height} Rgba16Float image \
         (read + write) {} ms median = {} GB/s. Times are GPU timestamps (wgpu-profiler), \
         median and p90 over {} frames after {} warm-up frames. Errors against each effect's \
         reference: relative RMSE in linear space, max abs, FLIP mean after the fixed tonemap \
         (Reinhard x/(1+x), sRGB).{}",
        fmt_num(copy.median_ms),
        fmt_num(gbps),
        cfg.frames,
        cfg.warmup,
        if ctx.info.device_type == wgpu::DeviceType::Cpu {
            " CPU adapter: times are smoke checks, not performance figures."
        } else {
            ""
        }
    );
    write_markdown(&out.join("bench.md"), "sfumato bench", &rows, &notes)?;
    let mut pcsv =
        String::from("effect,knob,value,scope,gpu_ms_median,gpu_ms_p90,floor_ms,floor_multiple\n");
    for p in &passes {
        pcsv.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            p.effect,
            p.knob,
            p.value,
            p.scope,
            fmt_num(p.median),
            fmt_num(p.p90),
            fmt_num(p.floor_ms),
            fmt_num(p.median / p.floor_ms)
        ));
    }
    std::fs::write(out.join("passes.csv"), pcsv)?;
    for (effect, points) in &plots {
        let title = format!("{effect}: error vs GPU time, {width}x{height}, {adapter}");
        plot_error_vs_time(
            &out.join(format!("{effect}.png")),
            &title,
            "relative RMSE",
            points,
        )?;
    }
    let bad: Vec<&BenchRow> = rows
        .iter()
        .filter(|r| r.nan_count + r.inf_count > 0)
        .collect();
    eprintln!("bench: {} rows written to {}", rows.len(), out.display());
    if !bad.is_empty() {
        for r in &bad {
            eprintln!(
                "bench: {} {} {}: {} NaN, {} Inf",
                r.effect, r.knob, r.value, r.nan_count, r.inf_count
            );
        }
        return Err("NaN/Inf in bench outputs".into());
    }
    Ok(())
}
