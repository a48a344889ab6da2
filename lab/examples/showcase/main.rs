//! The showcase: renders every compiled-in effect headlessly and writes one PNG per effect plus
//! `all.png` and `report.csv` (`node,gpu_ms,nan_count,inf_count,max_value`, from the HDR
//! output). With `--frames N` each effect writes a numbered sequence (the effects move).
//!
//! `cargo run --release --example showcase -- [--size WxH] [--time T] [--frames N] [--out DIR]`
//! (defaults 1280×720, time 0, 1 frame, `target/showcase/`).

#[path = "../support/mod.rs"]
mod support;

use std::path::PathBuf;

use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::scan;
use sfumato_lab::showcase::ShowcaseFn;
use support::image::{compose_grid, to_srgb8, write_png, Panel};
use support::table::fmt_num;

const USAGE: &str = "usage: showcase [--size WxH] [--time T] [--frames N] [--out DIR]
  --size WxH   image size (default 1280x720)
  --time T     scene time in seconds of the first frame (default 0)
  --frames N   render N frames at 30 fps as numbered PNGs (default 1)
  --out DIR    output directory (default target/showcase/)";

fn main() {
    let args = support::args::parse(USAGE);
    if let Err(e) = run(args) {
        eprintln!("showcase: {e}");
        std::process::exit(1);
    }
}

fn run(args: support::args::Args) -> Result<(), Box<dyn std::error::Error>> {
    let ctx = HeadlessContext::new()?;
    let (w, h) = args.size.unwrap_or((1280, 720));
    let t0 = args.time.unwrap_or(0.0);
    let frames = args.frames.unwrap_or(1);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/showcase"));
    std::fs::create_dir_all(&out)?;
    println!(
        "showcase: {} at {w}x{h}, {frames} frame(s) from t = {t0}",
        ctx.adapter_line()
    );
    // the shared noise volume first, then every effect of the registry (its lab entry)
    let mut effects: Vec<ShowcaseFn> = vec![sfumato_lab::noise::showcase::render];
    effects.extend(sfumato_lab::effects::entries().iter().map(|e| e.showcase));

    let mut report = String::from("node,gpu_ms,nan_count,inf_count,max_value\n");
    let mut panels = Vec::new();
    let mut failures = 0;
    for render in effects {
        for f in 0..frames {
            let img = render(&ctx, w, h, t0 + f64::from(f) / 30.0)?;
            let s = scan(&img.hdr, 4);
            // node time: the sum of the top-level scopes (one per node)
            let gpu_ms: f64 = img
                .timings
                .iter()
                .filter(|(k, _)| !k.contains('/'))
                .map(|(_, t)| t.median_ms)
                .sum();
            report.push_str(&format!(
                "{},{},{},{},{}\n",
                img.name,
                fmt_num(gpu_ms),
                s.nan_count,
                s.inf_count,
                fmt_num(s.max_value)
            ));
            if s.nan_count + s.inf_count > 0 {
                failures += 1;
                eprintln!(
                    "showcase: {} frame {f}: {} NaN, {} Inf",
                    img.name, s.nan_count, s.inf_count
                );
            }
            // the noise slices are data in [0,1]: shown as display values (byte = 255 v), the
            // effects tonemapped
            let rgba8 = if img.name == "noise" {
                img.hdr
                    .iter()
                    .flat_map(|p| {
                        let b = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                        [b(p[0]), b(p[1]), b(p[2]), 255]
                    })
                    .collect()
            } else {
                to_srgb8(&img.hdr)
            };
            let file = if frames > 1 {
                format!("{}_{:04}.png", img.name, f)
            } else {
                format!("{}.png", img.name)
            };
            write_png(&out.join(&file), img.width, img.height, &rgba8)?;
            println!(
                "showcase: {file} ({} ms GPU, max {})",
                fmt_num(gpu_ms),
                fmt_num(s.max_value)
            );
            if f == 0 {
                panels.push(Panel {
                    label: img.name.to_string(),
                    width: img.width,
                    height: img.height,
                    rgba8,
                });
            }
        }
    }
    let cols = (panels.len() as f64).sqrt().ceil() as u32;
    let (gw, gh, grid) = compose_grid(&panels, cols.max(1), 8);
    write_png(&out.join("all.png"), gw, gh, &grid)?;
    std::fs::write(out.join("report.csv"), report)?;
    println!("showcase: wrote {}", out.display());
    if failures > 0 {
        return Err(format!("{failures} image(s) with NaN/Inf").into());
    }
    Ok(())
}
