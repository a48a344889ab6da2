//! Error metrics in linear HDR space (FLIP, which needs a tonemap, lives in the examples).

/// Errors of an output image against its reference, over the channels compared.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorMetrics {
    /// ‖out − ref‖₂ / ‖ref‖₂ over finite output values (absolute RMSE if ‖ref‖₂ = 0).
    pub rel_rmse: f64,
    /// Largest |out − ref| over finite output values.
    pub max_abs: f64,
    /// Pixel (x, y) of `max_abs`.
    pub max_abs_pixel: (u32, u32),
    /// NaN values in the output (counted per channel).
    pub nan_count: u64,
    /// ±Inf values in the output (counted per channel).
    pub inf_count: u64,
    /// Largest finite output value.
    pub max_value: f64,
}

/// Compares the first `channels` channels (1..=4) of `out` against `reference`, row-major
/// `width` pixels wide. Both slices must have the same length.
pub fn compare(
    out: &[[f32; 4]],
    reference: &[[f64; 4]],
    width: u32,
    channels: usize,
) -> ErrorMetrics {
    assert_eq!(out.len(), reference.len(), "image sizes differ");
    let channels = channels.clamp(1, 4);
    let mut m = ErrorMetrics {
        max_value: f64::MIN,
        ..Default::default()
    };
    let (mut err2, mut ref2, mut n) = (0.0f64, 0.0f64, 0u64);
    for (i, (o, r)) in out.iter().zip(reference).enumerate() {
        for c in 0..channels {
            let v = f64::from(o[c]);
            if v.is_nan() {
                m.nan_count += 1;
                continue;
            }
            if v.is_infinite() {
                m.inf_count += 1;
                continue;
            }
            m.max_value = m.max_value.max(v);
            let d = v - r[c];
            err2 += d * d;
            ref2 += r[c] * r[c];
            n += 1;
            if d.abs() > m.max_abs {
                m.max_abs = d.abs();
                let w = width.max(1) as usize;
                m.max_abs_pixel = ((i % w) as u32, (i / w) as u32);
            }
        }
    }
    if m.max_value == f64::MIN {
        m.max_value = 0.0;
    }
    m.rel_rmse = if ref2 > 0.0 {
        (err2 / ref2).sqrt()
    } else if n > 0 {
        (err2 / n as f64).sqrt()
    } else {
        0.0
    };
    m
}

/// NaN/Inf counts and extremes of an image (no reference).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Scan {
    /// NaN values (per channel).
    pub nan_count: u64,
    /// ±Inf values (per channel).
    pub inf_count: u64,
    /// Largest finite value (0 for an image without finite values).
    pub max_value: f64,
    /// Smallest finite value.
    pub min_value: f64,
}

/// Scans the first `channels` channels of `pixels`.
pub fn scan(pixels: &[[f32; 4]], channels: usize) -> Scan {
    let mut s = Scan {
        max_value: f64::MIN,
        min_value: f64::MAX,
        ..Default::default()
    };
    for p in pixels {
        for &v in &p[..channels.clamp(1, 4)] {
            if v.is_nan() {
                s.nan_count += 1;
            } else if v.is_infinite() {
                s.inf_count += 1;
            } else {
                s.max_value = s.max_value.max(f64::from(v));
                s.min_value = s.min_value.min(f64::from(v));
            }
        }
    }
    if s.max_value == f64::MIN {
        s.max_value = 0.0;
        s.min_value = 0.0;
    }
    s
}

/// Median and 90th percentile of `samples` (nearest-rank); `(NaN, NaN)` when empty.
pub fn median_p90(samples: &[f64]) -> (f64, f64) {
    if samples.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut v = samples.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = |q: f64| {
        let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
        v[i]
    };
    let median = if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    };
    (median, rank(0.9))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_on_known_images() {
        let out = [
            [1.0, 0.0, 0.0, 0.0],
            [f32::NAN, 2.0, 0.0, 0.0],
            [f32::INFINITY, 0.0, 0.0, 0.0],
        ];
        let r = [
            [1.0, 0.0, 0.0, 0.0],
            [3.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0],
        ];
        let m = compare(&out, &r, 3, 2);
        assert_eq!(m.nan_count, 1);
        assert_eq!(m.inf_count, 1);
        assert_eq!(m.max_abs, 1.0);
        assert_eq!(m.max_abs_pixel, (1, 0));
        // finite pairs: (1,1), (0,0), (2,1), (0,0), (0,0): err2 = 1, ref2 = 2
        assert!((m.rel_rmse - (0.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(m.max_value, 2.0);
    }

    #[test]
    fn percentiles() {
        let s: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(median_p90(&s), (50.5, 90.0));
        assert_eq!(median_p90(&[3.0]), (3.0, 3.0));
        assert!(median_p90(&[]).0.is_nan());
    }
}
