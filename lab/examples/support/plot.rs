//! Error-vs-GPU-time scatter plots (plotters, bitmap backend, `ab_glyph` text).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// Plot size in pixels.
pub const PLOT_SIZE: (u32, u32) = (900, 600);
/// Errors below this are drawn at this value on the log axis.
pub const MIN_PLOT_ERROR: f64 = 1e-7;

/// One measured configuration in [`plot_error_vs_time`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlotPoint {
    /// Text drawn next to the marker (e.g. the knob value).
    pub label: String,
    /// GPU time in milliseconds (x axis).
    pub ms: f64,
    /// Error against the reference (y axis, log scale).
    pub error: f64,
    /// Whether this is the default configuration (drawn as a large red marker).
    pub is_default: bool,
    /// The scene the error was measured on (e.g. `4 lights`): each scene gets its own Pareto
    /// front (times and errors of different scenes do not compete). Empty: one scene.
    pub scene: String,
}

/// Indices of the points not dominated in `(ms, error)` (both lower is
/// better), sorted by ms, then error, then index. A point is dominated when
/// another is `<=` in both coordinates and `<` in at least one, so exact
/// duplicates are all kept. Points with a non-finite coordinate are ignored.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| finite(&points[i]))
        .filter(|&i| {
            let p = points[i];
            !points
                .iter()
                .any(|q| finite(q) && q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1))
        })
        .collect();
    front.sort_by(|&a, &b| {
        let (pa, pb) = (points[a], points[b]);
        pa.0.total_cmp(&pb.0)
            .then(pa.1.total_cmp(&pb.1))
            .then(a.cmp(&b))
    });
    front
}

/// Registers a system TrueType font as plotters' "sans-serif" once; returns
/// whether one is available. Tries DejaVuSans.ttf, then every `*.ttf` under
/// /usr/share/fonts in sorted path order until one parses.
pub fn font_available() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let mut candidates = vec![PathBuf::from(
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        )];
        let mut found = Vec::new();
        find_ttf(Path::new("/usr/share/fonts"), &mut found, 0);
        found.sort();
        candidates.extend(found);
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

fn find_ttf(dir: &Path, out: &mut Vec<PathBuf>, depth: u32) {
    if depth > 8 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            find_ttf(&path, out, depth + 1);
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ttf"))
        {
            out.push(path);
        }
    }
}

/// Writes a 900x600 PNG scatter plot of error (log y) against GPU ms (linear
/// x from 0 to max ms + 10%). Each point gets a marker and its label; the
/// Pareto front ([`pareto_front`]) is joined by a green line; default points
/// are larger red markers; a legend lists "Pareto front" and "default".
/// Errors are clamped to >= [`MIN_PLOT_ERROR`] for drawing; points with a
/// non-finite ms or error are left out. If no font can be loaded (or text
/// drawing fails), the plot is written without any text instead of failing.
pub fn plot_error_vs_time(
    path: &Path,
    title: &str,
    error_name: &str,
    points: &[PlotPoint],
) -> Result<(), String> {
    if font_available() {
        if let Ok(()) = render_plot(path, title, error_name, points, true) {
            return Ok(());
        }
    }
    render_plot(path, title, error_name, points, false)
}

/// Renders the plot and writes it as PNG; text only if `with_text` and a font
/// is available ([`font_available`]).
pub(crate) fn render_plot(
    path: &Path,
    title: &str,
    error_name: &str,
    points: &[PlotPoint],
    with_text: bool,
) -> Result<(), String> {
    let with_text = with_text && font_available();
    let (w, h) = PLOT_SIZE;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    draw_plot(&mut rgb, title, error_name, points, with_text)?;
    let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
    for px in rgb.chunks_exact(3) {
        rgba.extend_from_slice(&[px[0], px[1], px[2], 255]);
    }
    super::image::write_png(path, w, h, &rgba).map_err(|e| e.to_string())
}

fn draw_plot(
    rgb: &mut [u8],
    title: &str,
    error_name: &str,
    points: &[PlotPoint],
    with_text: bool,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("plot: {e}");
    let pts: Vec<&PlotPoint> = points
        .iter()
        .filter(|p| p.ms.is_finite() && p.error.is_finite())
        .collect();
    let y_of = |e: f64| e.max(MIN_PLOT_ERROR);

    // GPU time on a log axis too: the rows span 0.01 ms to the brute-force references' 100+ ms
    let x_of = |ms: f64| ms.max(1e-6);
    let max_ms = pts.iter().map(|p| x_of(p.ms)).fold(0.0f64, f64::max);
    let min_ms = pts.iter().map(|p| x_of(p.ms)).fold(f64::INFINITY, f64::min);
    let (x_min, x_max) = if max_ms > 0.0 {
        (min_ms / 1.25, max_ms * 1.25)
    } else {
        (1e-3, 1.0)
    };
    let (lo, hi) = if pts.is_empty() {
        (1e-4f64.log10(), 1.0f64.log10())
    } else {
        let lo = pts
            .iter()
            .map(|p| y_of(p.error).log10())
            .fold(f64::INFINITY, f64::min);
        let hi = pts
            .iter()
            .map(|p| y_of(p.error).log10())
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let pad = ((hi - lo) * 0.1).max(0.15);
    let y_range = (10f64.powf(lo - pad)..10f64.powf(hi + pad)).log_scale();

    let root = BitMapBackend::with_buffer(rgb, PLOT_SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;

    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if with_text {
        builder
            .caption(title, ("sans-serif", 24))
            .x_label_area_size(50)
            .y_label_area_size(80);
    } else {
        builder.x_label_area_size(0).y_label_area_size(0);
    }
    let mut chart = builder
        .build_cartesian_2d((x_min..x_max).log_scale(), y_range)
        .map_err(|e| err(&e))?;

    {
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235));
        if with_text {
            mesh.x_desc("GPU ms")
                .y_desc(error_name)
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .x_label_formatter(&|v| format_tick(*v))
                .y_label_formatter(&|v| format_tick(*v));
        } else {
            // Axis tick labels would need a font: draw no axes (and so no
            // labels) and frame the plotting area with a rectangle instead.
            mesh.disable_axes();
        }
        mesh.draw().map_err(|e| err(&e))?;
    }
    if !with_text {
        let (x0, y0) = (x_min, 10f64.powf(lo - pad));
        let (x1, y1) = (x_max, 10f64.powf(hi + pad));
        chart
            .draw_series(std::iter::once(Rectangle::new([(x0, y0), (x1, y1)], BLACK)))
            .map_err(|e| err(&e))?;
    }

    let marker = RGBColor(40, 90, 200);
    let front_color = RGBColor(0, 150, 70);
    chart
        .draw_series(
            pts.iter()
                .map(|p| Circle::new((x_of(p.ms), y_of(p.error)), 4, marker.filled())),
        )
        .map_err(|e| err(&e))?;

    // one front per scene: a point only competes with the points of its own scene
    let mut scenes: Vec<&str> = Vec::new();
    for p in &pts {
        if !scenes.contains(&p.scene.as_str()) {
            scenes.push(p.scene.as_str());
        }
    }
    for (si, scene) in scenes.iter().enumerate() {
        let members: Vec<&&PlotPoint> = pts.iter().filter(|p| p.scene == *scene).collect();
        let coords: Vec<(f64, f64)> = members.iter().map(|p| (p.ms, p.error)).collect();
        let front = pareto_front(&coords);
        let front_series = chart
            .draw_series(LineSeries::new(
                front
                    .iter()
                    .map(|&i| (x_of(members[i].ms), y_of(members[i].error))),
                front_color.stroke_width(2),
            ))
            .map_err(|e| err(&e))?;
        if with_text && si == 0 {
            front_series
                .label("Pareto front (one per scene)")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], front_color.stroke_width(2))
                });
        }
    }

    let defaults: Vec<&&PlotPoint> = pts.iter().filter(|p| p.is_default).collect();
    let default_series = chart
        .draw_series(
            defaults
                .iter()
                .map(|p| Circle::new((x_of(p.ms), y_of(p.error)), 8, RED.filled())),
        )
        .map_err(|e| err(&e))?;
    if with_text && !defaults.is_empty() {
        default_series
            .label("default")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, RED.filled()));
    }

    if with_text {
        chart
            .draw_series(pts.iter().map(|p| {
                EmptyElement::at((x_of(p.ms), y_of(p.error)))
                    + Text::new(p.label.clone(), (8, -14), ("sans-serif", 13).into_font())
            }))
            .map_err(|e| err(&e))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Tick label for the log axis: `1e-3`, `0.01`, `0.1`, `1`, `10` ...
fn format_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10();
    if (-2.0..=4.0).contains(&e) {
        super::table::fmt_num(v)
    } else {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    }
}
