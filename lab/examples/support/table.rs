//! Benchmark result rows: CSV and Markdown output, progress bars.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// Header line of the benchmark CSV (column order of [`BenchRow::csv_line`]).
pub const BENCH_HEADER: &str = "effect,knob,value,width,height,gpu_ms_median,gpu_ms_p90,rel_rmse,max_abs,flip_mean,nan_count,inf_count,adapter,backend";

/// One benchmark measurement: an effect with one knob set to one value.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Effect name.
    pub effect: String,
    /// Name of the knob being swept (e.g. "steps").
    pub knob: String,
    /// Knob value, as text.
    pub value: String,
    /// Render width in pixels.
    pub width: u32,
    /// Render height in pixels.
    pub height: u32,
    /// Median GPU time in milliseconds.
    pub gpu_ms_median: f64,
    /// 90th percentile GPU time in milliseconds.
    pub gpu_ms_p90: f64,
    /// Relative RMSE against the reference.
    pub rel_rmse: f64,
    /// Maximum absolute difference against the reference.
    pub max_abs: f64,
    /// Mean FLIP error against the reference.
    pub flip_mean: f64,
    /// Number of NaN pixels in the output.
    pub nan_count: u64,
    /// Number of infinite pixels in the output.
    pub inf_count: u64,
    /// GPU adapter name.
    pub adapter: String,
    /// Graphics backend (e.g. "Vulkan").
    pub backend: String,
}

/// Formats a number with up to 6 significant digits as a plain decimal
/// (`0.0133`, `12.3457`, `250`); magnitudes below 1e-4 use short scientific
/// notation (`1.2e-5`). Zero is `0`; non-finite values are `NaN`, `inf`, `-inf`.
pub fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        return "NaN".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    if x == 0.0 {
        return "0".to_string();
    }
    if x.abs() < 1e-4 {
        let s = format!("{x:.5e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = trim_zeros(mantissa);
        return format!("{mantissa}e{exp}");
    }
    let int_digits = x.abs().log10().floor() as i32 + 1;
    let decimals = (6 - int_digits).max(0) as usize;
    let s = format!("{x:.decimals$}");
    let s = trim_zeros(&s);
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// Quotes a CSV field if it contains a comma, quote, CR or LF (quotes doubled).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl BenchRow {
    /// The row as one CSV line (no newline), columns as in [`BENCH_HEADER`].
    pub fn csv_line(&self) -> String {
        [
            csv_field(&self.effect),
            csv_field(&self.knob),
            csv_field(&self.value),
            self.width.to_string(),
            self.height.to_string(),
            fmt_num(self.gpu_ms_median),
            fmt_num(self.gpu_ms_p90),
            fmt_num(self.rel_rmse),
            fmt_num(self.max_abs),
            fmt_num(self.flip_mean),
            self.nan_count.to_string(),
            self.inf_count.to_string(),
            csv_field(&self.adapter),
            csv_field(&self.backend),
        ]
        .join(",")
    }
}

fn create_file(path: &Path) -> std::io::Result<std::io::BufWriter<std::fs::File>> {
    if let Some(parent) = path.parent() {
        if !parent.as_os_str().is_empty() {
            std::fs::create_dir_all(parent)?;
        }
    }
    Ok(std::io::BufWriter::new(std::fs::File::create(path)?))
}

/// Writes `rows` as CSV with [`BENCH_HEADER`] as the first line (creates parent dirs).
pub fn write_csv(path: &Path, rows: &[BenchRow]) -> std::io::Result<()> {
    let mut f = create_file(path)?;
    writeln!(f, "{BENCH_HEADER}")?;
    for row in rows {
        writeln!(f, "{}", row.csv_line())?;
    }
    f.flush()
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

/// Writes a Markdown report: `# title`, the adapter/backend line(s), `notes`
/// (if non-empty), then one `## effect` section per effect (first-appearance
/// order) with a table of knob, value, size, median ms, p90 ms, rel RMSE,
/// max abs, FLIP, NaN, Inf. Creates parent dirs.
pub fn write_markdown(
    path: &Path,
    title: &str,
    rows: &[BenchRow],
    notes: &str,
) -> std::io::Result<()> {
    let mut s = String::new();
    let _ = writeln!(s, "# {title}\n");
    let mut adapters: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !adapters.contains(&(r.adapter.as_str(), r.backend.as_str())) {
            adapters.push((r.adapter.as_str(), r.backend.as_str()));
        }
    }
    if adapters.is_empty() {
        let _ = writeln!(s, "Adapter: n/a\n");
    }
    for (adapter, backend) in &adapters {
        let _ = writeln!(
            s,
            "Adapter: {}, backend: {}\n",
            md_cell(adapter),
            md_cell(backend)
        );
    }
    if !notes.trim().is_empty() {
        let _ = writeln!(s, "{}\n", notes.trim_end());
    }
    let mut effects: Vec<&str> = Vec::new();
    for r in rows {
        if !effects.contains(&r.effect.as_str()) {
            effects.push(r.effect.as_str());
        }
    }
    for effect in effects {
        let _ = writeln!(s, "## {}\n", md_cell(effect));
        let _ = writeln!(
            s,
            "| knob | value | size | median ms | p90 ms | rel RMSE | max abs | FLIP | NaN | Inf |"
        );
        let _ = writeln!(s, "|---|---|---|--:|--:|--:|--:|--:|--:|--:|");
        for r in rows.iter().filter(|r| r.effect == effect) {
            let _ = writeln!(
                s,
                "| {} | {} | {}x{} | {} | {} | {} | {} | {} | {} | {} |",
                md_cell(&r.knob),
                md_cell(&r.value),
                r.width,
                r.height,
                fmt_num(r.gpu_ms_median),
                fmt_num(r.gpu_ms_p90),
                fmt_num(r.rel_rmse),
                fmt_num(r.max_abs),
                fmt_num(r.flip_mean),
                r.nan_count,
                r.inf_count
            );
        }
        s.push('\n');
    }
    let mut f = create_file(path)?;
    f.write_all(s.as_bytes())?;
    f.flush()
}

/// A styled progress bar of `len` steps with message `msg`, drawn to stderr
/// (indicatif hides it when stderr is not a terminal).
pub fn progress(len: u64, msg: &str) -> indicatif::ProgressBar {
    let style = indicatif::ProgressStyle::with_template(
        "{msg:>20} [{elapsed_precise}] {wide_bar:.cyan/blue} {pos}/{len} (eta {eta})",
    )
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
    .progress_chars("=> ");
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_style(style);
    bar.set_message(msg.to_string());
    bar
}
