//! Command-line parsing shared by the examples.
//!
//! Accepted flags (each at most once; values may follow as the next argument
//! or be attached with `=`, e.g. `--size=640x360`):
//!
//! * `--quick`                 fewer iterations / smaller sweep
//! * `--size WxH`              render size, e.g. `1920x1080`, both >= 1
//! * `--effects a,b,c`         comma-separated list of effect names
//! * `--out DIR`               output directory
//! * `--time T`                animation time in seconds (finite)
//! * `--frames N`              number of frames (>= 1)
//! * `--screenshot FILE`       write a screenshot to FILE
//! * `--timed-frames N`        number of timed frames (>= 1)
//! * `--help` / `-h`           print usage and exit 0

use std::path::PathBuf;

/// Parsed command-line arguments; `None` means "not given, use the default".
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Args {
    /// `--quick`: run a reduced, faster variant.
    pub quick: bool,
    /// `--size WxH`: output size in pixels (both >= 1).
    pub size: Option<(u32, u32)>,
    /// `--effects a,b,c`: effect names to run (non-empty, no empty entries).
    pub effects: Option<Vec<String>>,
    /// `--out DIR`: output directory.
    pub out: Option<PathBuf>,
    /// `--time T`: animation time in seconds (finite).
    pub time: Option<f64>,
    /// `--frames N`: number of frames to run (>= 1).
    pub frames: Option<u32>,
    /// `--screenshot FILE`: path of a screenshot to write.
    pub screenshot: Option<PathBuf>,
    /// `--timed-frames N`: number of frames to time (>= 1).
    pub frames_timed: Option<u32>,
}

/// Error string returned by [`parse_from`] when `--help` or `-h` was given.
pub const HELP_REQUESTED: &str = "help requested";

/// Parses `std::env::args().skip(1)`; on `--help` prints `usage` to stdout and
/// exits 0, on any error prints the message and `usage` to stderr and exits 2.
pub fn parse(usage: &str) -> Args {
    match parse_from(std::env::args().skip(1)) {
        Ok(args) => args,
        Err(e) if e == HELP_REQUESTED => {
            println!("{usage}");
            std::process::exit(0);
        }
        Err(e) => {
            eprintln!("error: {e}\n\n{usage}");
            std::process::exit(2);
        }
    }
}

/// Parses the given arguments (without the program name); returns a
/// human-readable error, or [`HELP_REQUESTED`] if `--help`/`-h` was given.
pub fn parse_from(args: impl IntoIterator<Item = String>) -> Result<Args, String> {
    let mut out = Args::default();
    let mut seen: Vec<&'static str> = Vec::new();
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        if arg == "--help" || arg == "-h" {
            return Err(HELP_REQUESTED.to_string());
        }
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f.to_string(), Some(v.to_string())),
            _ => (arg.clone(), None),
        };
        let name: &'static str = match flag.as_str() {
            "--quick" => "--quick",
            "--size" => "--size",
            "--effects" => "--effects",
            "--out" => "--out",
            "--time" => "--time",
            "--frames" => "--frames",
            "--screenshot" => "--screenshot",
            "--timed-frames" => "--timed-frames",
            _ if arg.starts_with('-') => return Err(format!("unknown flag `{arg}`")),
            _ => return Err(format!("unexpected argument `{arg}`")),
        };
        if seen.contains(&name) {
            return Err(format!("{name} given more than once"));
        }
        seen.push(name);
        if name == "--quick" {
            if inline.is_some() {
                return Err("--quick takes no value".to_string());
            }
            out.quick = true;
            continue;
        }
        let value = match inline {
            Some(v) => v,
            None => match it.next() {
                Some(v) if !v.starts_with("--") => v,
                _ => return Err(format!("{name} needs a value")),
            },
        };
        if value.is_empty() {
            return Err(format!("{name} needs a non-empty value"));
        }
        match name {
            "--size" => out.size = Some(parse_size(&value)?),
            "--effects" => out.effects = Some(parse_list(&value)?),
            "--out" => out.out = Some(PathBuf::from(value)),
            "--time" => out.time = Some(parse_time(&value)?),
            "--frames" => out.frames = Some(parse_count(name, &value)?),
            "--screenshot" => out.screenshot = Some(PathBuf::from(value)),
            "--timed-frames" => out.frames_timed = Some(parse_count(name, &value)?),
            _ => unreachable!(),
        }
    }
    Ok(out)
}

fn parse_size(v: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--size expects WxH with both >= 1 (e.g. 1920x1080), got `{v}`");
    let (w, h) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_list(v: &str) -> Result<Vec<String>, String> {
    let items: Vec<String> = v.split(',').map(|s| s.trim().to_string()).collect();
    if items.iter().any(|s| s.is_empty()) {
        return Err(format!(
            "--effects expects a comma-separated list of names, got `{v}`"
        ));
    }
    Ok(items)
}

fn parse_time(v: &str) -> Result<f64, String> {
    match v.trim().parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!(
            "--time expects a finite number of seconds, got `{v}`"
        )),
    }
}

fn parse_count(name: &str, v: &str) -> Result<u32, String> {
    match v.trim().parse::<u32>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("{name} expects an integer >= 1, got `{v}`")),
    }
}
