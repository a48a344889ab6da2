//! Redraws the bench plots from a `bench.csv` (e.g. one measured on a machine without fonts):
//! `cargo run --example replot -- --out DIR` reads `DIR/bench.csv` and writes `DIR/<effect>.png`.
//! The default setting of each effect is the row whose knob/value `bench` marks default
//! (noise: `volume_rgba8 128`, glow: `bloom_mips_rgba16f 5` (`Glow::NATURAL`), fog:
//! `integrated_lights 4`; a new effect adds its row to `DEFAULT_ROWS`).

mod support;

use std::collections::BTreeMap;
use std::path::PathBuf;

use support::plot::{plot_error_vs_time, PlotPoint};

/// (effect, knob, value) of each effect's default row.
const DEFAULT_ROWS: &[(&str, &str, &str)] = &[
    ("noise", "volume_rgba8", "128"),
    ("glow", "bloom_mips_rgba16f", "5"),
    ("fog", "integrated_lights", "4"),
];

fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

fn main() {
    let args = support::args::parse("usage: replot --out DIR   (reads DIR/bench.csv)");
    let dir = args.out.unwrap_or_else(|| PathBuf::from("target/bench"));
    let text = std::fs::read_to_string(dir.join("bench.csv")).expect("bench.csv");
    let mut lines = text.lines();
    let header = split_csv(lines.next().expect("header"));
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (e, k, v, ms, err, w, h, ad) = (
        col("effect"),
        col("knob"),
        col("value"),
        col("gpu_ms_median"),
        col("rel_rmse"),
        col("width"),
        col("height"),
        col("adapter"),
    );
    let mut plots: BTreeMap<String, (String, Vec<PlotPoint>)> = BTreeMap::new();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f = split_csv(line);
        let title = format!("{}: error vs GPU time, {}x{}, {}", f[e], f[w], f[h], f[ad]);
        let is_default = DEFAULT_ROWS
            .iter()
            .any(|(de, dk, dv)| *de == f[e] && *dk == f[k] && *dv == f[v]);
        plots
            .entry(f[e].clone())
            .or_insert_with(|| (title, Vec::new()))
            .1
            .push(PlotPoint {
                label: format!("{} {}", f[k], f[v]),
                ms: f[ms].parse().unwrap_or(f64::NAN),
                error: f[err].parse().unwrap_or(f64::NAN),
                is_default,
                // bench.csv has no scene column: one front per effect
                scene: String::new(),
            });
    }
    for (effect, (title, points)) in plots {
        let path = dir.join(format!("{effect}.png"));
        plot_error_vs_time(&path, &title, "relative RMSE", &points).expect("plot");
        println!("replot: {}", path.display());
    }
}
