//! Runs every registered stiff/extreme case, writes `stability.csv`
//! (`effect,case,nan_count,inf_count,max_value,bound,status`), prints a table and exits
//! non-zero on any FAIL. The same cases run in `cargo test` (tests/stability.rs).
//!
//! `cargo run --release --example stability -- [--quick] [--out DIR]` (default `target/stability/`).

mod support;

use std::path::PathBuf;

use sfumato_lab::context::HeadlessContext;
use sfumato_lab::harness::stability::{cases, CaseOutcome, CaseStatus};
use support::table::{csv_field, fmt_num};

const USAGE: &str = "usage: stability [--quick] [--out DIR]
  --quick    accepted for symmetry with bench (every case is already small)
  --out DIR  output directory (default target/stability/)";

fn main() {
    let args = support::args::parse(USAGE);
    let ctx = match HeadlessContext::new() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("stability: {e}");
            std::process::exit(1);
        }
    };
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("target/stability"));
    println!("stability: {}", ctx.adapter_line());
    let mut csv = String::from("effect,case,nan_count,inf_count,max_value,bound,status\n");
    let mut fails = 0;
    println!(
        "{:<10} {:<34} {:>5} {:>5} {:>12} {:>10}  status",
        "effect", "case", "NaN", "Inf", "max", "bound"
    );
    for c in cases() {
        let o = (c.run)(&ctx).unwrap_or_else(|e| CaseOutcome {
            nan_count: 0,
            inf_count: 0,
            max_value: 0.0,
            bound: 0.0,
            status: CaseStatus::Fail(format!("unexpected error: {e}")),
        });
        let status = o.status.csv();
        if let CaseStatus::Fail(why) = &o.status {
            fails += 1;
            eprintln!("FAIL {}/{}: {why}", c.effect, c.name);
        }
        println!(
            "{:<10} {:<34} {:>5} {:>5} {:>12} {:>10}  {status}",
            c.effect,
            c.name,
            o.nan_count,
            o.inf_count,
            fmt_num(o.max_value),
            fmt_num(o.bound)
        );
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            csv_field(c.effect),
            csv_field(c.name),
            o.nan_count,
            o.inf_count,
            fmt_num(o.max_value),
            fmt_num(o.bound),
            status
        ));
    }
    if let Err(e) =
        std::fs::create_dir_all(&out).and_then(|_| std::fs::write(out.join("stability.csv"), csv))
    {
        eprintln!("stability: writing {}: {e}", out.display());
        std::process::exit(1);
    }
    println!("stability: wrote {}", out.join("stability.csv").display());
    if fails > 0 {
        eprintln!("stability: {fails} case(s) FAILED");
        std::process::exit(1);
    }
}
