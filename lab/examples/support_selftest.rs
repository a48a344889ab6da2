//! Self-test of the shared example helpers in `examples/support/`.
//!
//! Run with `cargo run --example support_selftest`.

mod support;

use std::path::PathBuf;

use support::args::{parse_from, Args, HELP_REQUESTED};
use support::flip::flip_mean;
use support::image::{
    compose_grid, count_nonfinite, draw_text, linear_to_srgb8, text_width, to_srgb8,
    to_srgb8_direct, tonemap, write_png, Panel, GRID_BACKGROUND, LABEL_STRIP_HEIGHT,
};
use support::plot::{pareto_front, plot_error_vs_time, PlotPoint};
use support::table::{fmt_num, progress, write_csv, write_markdown, BenchRow, BENCH_HEADER};

fn args(list: &[&str]) -> Result<Args, String> {
    parse_from(list.iter().map(|s| s.to_string()))
}

fn test_args() {
    assert_eq!(args(&[]).unwrap(), Args::default());
    let a = args(&[
        "--quick",
        "--size",
        "1920x1080",
        "--effects",
        "fog, fire,sky",
        "--out",
        "target/out",
        "--time",
        "-1.5",
        "--frames",
        "10",
        "--screenshot",
        "shot.png",
        "--timed-frames=7",
    ])
    .unwrap();
    assert!(a.quick);
    assert_eq!(a.size, Some((1920, 1080)));
    assert_eq!(
        a.effects,
        Some(vec!["fog".into(), "fire".into(), "sky".into()])
    );
    assert_eq!(a.out, Some(PathBuf::from("target/out")));
    assert_eq!(a.time, Some(-1.5));
    assert_eq!(a.frames, Some(10));
    assert_eq!(a.screenshot, Some(PathBuf::from("shot.png")));
    assert_eq!(a.frames_timed, Some(7));
    assert_eq!(args(&["--size=1x1"]).unwrap().size, Some((1, 1)));

    assert_eq!(args(&["--help"]).unwrap_err(), HELP_REQUESTED);
    assert_eq!(args(&["--quick", "-h"]).unwrap_err(), HELP_REQUESTED);
    for bad in [
        &["--bogus"][..],
        &["positional"],
        &["--size"],
        &["--size", "0x10"],
        &["--size", "10x0"],
        &["--size", "10"],
        &["--size", "axb"],
        &["--size", "-5x5"],
        &["--effects", "a,,b"],
        &["--effects", ""],
        &["--effects", "--quick"],
        &["--time", "nan"],
        &["--time", "inf"],
        &["--time", "abc"],
        &["--frames", "0"],
        &["--frames", "-3"],
        &["--frames", "1.5"],
        &["--timed-frames", "x"],
        &["--quick=yes"],
        &["--quick", "--quick"],
        &["--out"],
    ] {
        let r = args(bad);
        assert!(r.is_err(), "{bad:?} should fail, got {r:?}");
        assert_ne!(r.unwrap_err(), HELP_REQUESTED);
    }
}

fn test_image(dir: &std::path::Path) {
    assert_eq!(tonemap([1.0, 0.0, 3.0, 0.5]), [0.5, 0.0, 0.75]);
    assert_eq!(
        tonemap([f32::NAN, -2.0, f32::INFINITY, f32::NAN]),
        [0.0, 0.0, 1.0]
    );
    assert_eq!(
        tonemap([f32::NEG_INFINITY, f32::MAX, 1e30, 0.0]),
        [0.0, 1.0, 1.0]
    );
    assert_eq!(
        count_nonfinite(&[
            [0.0; 4],
            [f32::NAN, 0.0, 0.0, 0.0],
            [0.0, f32::INFINITY, f32::NAN, 1.0]
        ]),
        (2, 1)
    );
    assert_eq!(linear_to_srgb8(0.5), 188);
    assert_eq!(linear_to_srgb8(0.0), 0);
    assert_eq!(linear_to_srgb8(1.0), 255);
    assert_eq!(linear_to_srgb8(0.002), 7); // linear segment: 0.002 * 12.92 * 255 = 6.6
    let px = [
        [1.0, 0.0, f32::INFINITY, 1.0],
        [f32::NAN, 0.0, 0.0, 1.0],
        [0.5, 2.0, -1.0, 0.0],
    ];
    assert_eq!(
        to_srgb8(&px),
        vec![188, 0, 255, 255, 255, 0, 255, 255, 156, 213, 0, 255]
    );
    assert_eq!(
        to_srgb8_direct(&px),
        vec![255, 0, 255, 255, 255, 0, 255, 255, 188, 255, 0, 255]
    );

    // Grid: 3 panels (4x3, 2x5, 1x1), 2 columns, gap 2 -> cells 4x5.
    let solid = |w: u32, h: u32, c: u8| Panel {
        label: String::new(),
        width: w,
        height: h,
        rgba8: [c, c, c, 255].repeat((w * h) as usize),
    };
    let panels = vec![solid(4, 3, 200), solid(2, 5, 100), solid(1, 1, 50)];
    let (w, h, rgba) = compose_grid(&panels, 2, 2);
    assert_eq!((w, h), (2 * 4 + 3 * 2, 2 * 5 + 3 * 2));
    assert_eq!(rgba.len(), (w * h * 4) as usize);
    let at = |x: u32, y: u32| &rgba[((y * w + x) * 4) as usize..((y * w + x) * 4 + 4) as usize];
    assert_eq!(
        at(0, 0),
        &[
            GRID_BACKGROUND[0],
            GRID_BACKGROUND[1],
            GRID_BACKGROUND[2],
            255
        ]
    );
    assert_eq!(at(2, 2), &[200, 200, 200, 255]);
    assert_eq!(at(5, 4), &[200, 200, 200, 255]);
    assert_eq!(at(5, 5), &[24, 24, 24, 255]); // below the 4x3 panel, inside its cell
    assert_eq!(at(8, 2), &[100, 100, 100, 255]);
    assert_eq!(at(9, 6), &[100, 100, 100, 255]);
    assert_eq!(at(2, 9), &[50, 50, 50, 255]);
    assert_eq!(compose_grid(&panels, 10, 0).0, 4 * 3); // columns clamped to panel count
    assert_eq!(compose_grid(&[], 3, 4), (0, 0, Vec::new()));

    // Labels: white 2x font on a black strip at the panel's top-left.
    let labelled = vec![
        Panel {
            label: "fog q=1.5x".into(),
            ..solid(200, 40, 128)
        },
        Panel {
            label: "A~".into(),
            ..solid(200, 40, 128)
        },
    ];
    let (w, h, rgba) = compose_grid(&labelled, 1, 4);
    assert_eq!((w, h), (208, 92));
    let at = |x: u32, y: u32| &rgba[((y * w + x) * 4) as usize..((y * w + x) * 4 + 4) as usize];
    assert_eq!(at(4, 4), &[0, 0, 0, 255]); // strip padding
    assert_eq!(at(4 + 2 + 2, 4 + 2), &[255, 255, 255, 255]); // top bar of 'F'
    let strip_w = text_width("fog q=1.5x", 2) + 4;
    assert_eq!(
        at(4 + strip_w - 1, 4 + LABEL_STRIP_HEIGHT - 1),
        &[0, 0, 0, 255]
    );
    assert_eq!(at(4 + strip_w, 4), &[128, 128, 128, 255]);
    assert_eq!(at(4, 4 + LABEL_STRIP_HEIGHT), &[128, 128, 128, 255]);
    // 'A' then an unknown char drawn as a box: box top-left pixel is white.
    assert_eq!(at(4 + 2 + 12, 48 + 2), &[255, 255, 255, 255]);
    assert_eq!(at(4 + 2 + 12 + 2, 48 + 2 + 2), &[0, 0, 0, 255]); // inside the box
                                                                 // draw_text clips at the image border without panicking.
    let mut small = vec![0u8; 3 * 3 * 4];
    draw_text(&mut small, 3, 3, 1, 1, "W", 2, [255, 0, 0]);
    assert_eq!(&small[(4 + 1) * 4..(4 + 1) * 4 + 4], &[255, 0, 0, 255]);

    let png_path = dir.join("nested/grid.png");
    write_png(&png_path, w, h, &rgba).unwrap();
    let decoder = png::Decoder::new(std::fs::File::open(&png_path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w, h));
    assert_eq!(&buf[..info.buffer_size()], &rgba[..]);
    assert!(write_png(&dir.join("bad.png"), 2, 2, &[0; 15]).is_err());
}

fn test_flip() {
    let img = |w: u32, h: u32, f: &dyn Fn(u32, u32) -> [f32; 4]| -> Vec<[f32; 4]> {
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect()
    };
    let a = img(32, 24, &|x, y| [x as f32 / 32.0, y as f32 / 24.0, 0.3, 1.0]);
    let b = img(32, 24, &|x, y| {
        [x as f32 / 32.0, 1.0 - y as f32 / 24.0, 0.3, 1.0]
    });
    assert_eq!(flip_mean(&a, &a, 32, 24), 0.0);
    let d = flip_mean(&b, &a, 32, 24);
    assert!(d > 0.0 && d <= 1.0, "flip of different images: {d}");
    // Tiny images, including 1x1, and non-finite values.
    let one = [[0.2, 0.4, 0.6, 1.0]];
    assert_eq!(flip_mean(&one, &one, 1, 1), 0.0);
    let d1 = flip_mean(&[[5.0, 0.0, 0.0, 1.0]], &one, 1, 1);
    assert!(d1 > 0.0 && d1 <= 1.0, "flip 1x1: {d1}");
    let d2 = flip_mean(
        &[[f32::NAN, f32::INFINITY, -1.0, 1.0]; 3],
        &[[0.0; 4]; 3],
        3,
        1,
    );
    assert!(d2 > 0.0 && d2.is_finite(), "flip 3x1: {d2}");
}

fn test_plot(dir: &std::path::Path) {
    let pts = [
        (1.0, 0.5),
        (2.0, 0.1),
        (3.0, 0.2),
        (0.5, 0.9),
        (2.0, 0.1),
        (4.0, 0.01),
        (f64::NAN, 0.0),
    ];
    assert_eq!(pareto_front(&pts), vec![3, 0, 1, 4, 5]);
    assert_eq!(pareto_front(&[]), Vec::<usize>::new());
    assert_eq!(pareto_front(&[(1.0, 1.0), (1.0, 2.0), (2.0, 1.0)]), vec![0]);
    assert_eq!(pareto_front(&[(3.0, 1.0), (1.0, 3.0)]), vec![1, 0]);

    let points: Vec<PlotPoint> = [
        ("steps=8", 0.4, 0.05, false),
        ("steps=16", 0.7, 0.012, false),
        ("steps=32", 1.3, 0.004, true),
        ("steps=64", 2.5, 0.0041, false),
        ("steps=128", 5.0, 0.0, false),
        ("broken", f64::NAN, 1.0, false),
    ]
    .iter()
    .map(|&(label, ms, error, is_default)| PlotPoint {
        label: label.into(),
        ms,
        error,
        is_default,
        scene: String::new(),
    })
    .collect();
    // Without text first: no font has been registered yet at this point.
    for (name, with_text) in [("plot_notext.png", false), ("plot.png", true)] {
        let path = dir.join(name);
        support::plot::render_plot(&path, "fog: steps sweep", "rel RMSE", &points, with_text)
            .unwrap();
        assert!(
            std::fs::metadata(&path).unwrap().len() > 1000,
            "{name} too small"
        );
    }
    let path = dir.join("sub/plot_public.png");
    plot_error_vs_time(&path, "fog: steps sweep", "rel RMSE", &points).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    plot_error_vs_time(&dir.join("empty.png"), "empty", "FLIP", &[]).unwrap();
    assert!(
        support::plot::font_available(),
        "no font found (plots will lack text)"
    );
}

fn test_table(dir: &std::path::Path) {
    assert_eq!(fmt_num(0.0133), "0.0133");
    assert_eq!(fmt_num(1.2e-5), "1.2e-5");
    assert_eq!(fmt_num(0.0001), "0.0001");
    assert_eq!(fmt_num(12.3456789), "12.3457");
    assert_eq!(fmt_num(250.0), "250");
    assert_eq!(fmt_num(1234567.8), "1234568");
    assert_eq!(fmt_num(-0.5), "-0.5");
    assert_eq!(fmt_num(0.0), "0");
    assert_eq!(fmt_num(-1e-9), "-1e-9");
    assert_eq!(fmt_num(9.9999999), "10");
    assert_eq!(fmt_num(f64::NAN), "NaN");
    assert_eq!(fmt_num(f64::INFINITY), "inf");

    let row = BenchRow {
        effect: "fog".into(),
        knob: "steps, max".into(),
        value: "say \"hi\"".into(),
        width: 1920,
        height: 1080,
        gpu_ms_median: 0.0133,
        gpu_ms_p90: 0.02,
        rel_rmse: 1.2e-5,
        max_abs: 0.5,
        flip_mean: 0.0,
        nan_count: 3,
        inf_count: 0,
        adapter: "NVIDIA H100 | PCIe".into(),
        backend: "Vulkan".into(),
    };
    assert_eq!(
        row.csv_line(),
        "fog,\"steps, max\",\"say \"\"hi\"\"\",1920,1080,0.0133,0.02,1.2e-5,0.5,0,3,0,NVIDIA H100 | PCIe,Vulkan"
    );
    assert_eq!(
        row.csv_line().split(',').count(),
        BENCH_HEADER.split(',').count() + 1
    ); // one quoted comma
    let rows = vec![
        row.clone(),
        BenchRow {
            effect: "fire".into(),
            knob: "octaves".into(),
            value: "4".into(),
            ..row.clone()
        },
        BenchRow {
            value: "8".into(),
            ..row.clone()
        },
    ];
    let csv = dir.join("out/bench.csv");
    write_csv(&csv, &rows).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4);
    assert_eq!(lines[0], BENCH_HEADER);
    assert_eq!(lines[1], row.csv_line());

    let md = dir.join("out/bench.md");
    write_markdown(&md, "Bench", &rows, "Some notes.").unwrap();
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.starts_with("# Bench\n"));
    assert!(text.contains("Adapter: NVIDIA H100 \\| PCIe, backend: Vulkan"));
    assert!(text.contains("Some notes."));
    assert_eq!(text.matches("## ").count(), 2);
    assert!(text.find("## fog").unwrap() < text.find("## fire").unwrap());
    assert!(text.contains(
        "| knob | value | size | median ms | p90 ms | rel RMSE | max abs | FLIP | NaN | Inf |"
    ));
    assert!(text.contains(
        "| steps, max | say \"hi\" | 1920x1080 | 0.0133 | 0.02 | 1.2e-5 | 0.5 | 0 | 3 | 0 |"
    ));
    assert_eq!(text.matches("| 1920x1080 |").count(), 3);

    let bar = progress(3, "selftest");
    for _ in 0..3 {
        bar.inc(1);
    }
    assert_eq!(bar.position(), 3);
    bar.finish_and_clear();
}

const USAGE: &str = "usage: support_selftest [--quick] [--size WxH] [--effects a,b] [--out DIR]
                        [--time T] [--frames N] [--screenshot FILE] [--timed-frames N]

Runs asserts over the example support helpers; flags are parsed and ignored.";

fn main() {
    // Exercises `parse` itself: `-- --help` exits 0, `-- --bogus` exits 2.
    let _cli = support::args::parse(USAGE);
    let dir = std::env::temp_dir().join(format!("sfumato_support_selftest_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    test_args();
    test_image(&dir);
    test_flip();
    test_plot(&dir);
    test_table(&dir);
    if std::env::var_os("SUPPORT_SELFTEST_KEEP").is_some() {
        println!("outputs kept in {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
    println!("support selftest ok");
}
