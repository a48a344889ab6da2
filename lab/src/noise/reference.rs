//! The CPU f64 reference of the noise function: identical in structure to
//! `wgsl/common/noise.wgsl` (same hash, gradients, fade, octave seeds and normalisation), so it
//! is both the test oracle for the generated volume and for the in-shader ALU path.

use glam::DVec3;

/// Lattice cells per tile of the lowest octave (`NOISE_BASE_PERIOD` in WGSL).
pub const BASE_PERIOD: u32 = 4;
/// Octaves per channel (`NOISE_OCTAVES`): periods 4, 8, 16, 32 cells per tile.
pub const OCTAVES: u32 = 4;
/// Sum of the octave amplitudes, 1 + ½ + ¼ + ⅛.
pub const AMP_SUM: f64 = 1.875;

/// PCG hash (PCG-RXS-M-XS round) with u32 wrapping arithmetic.
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Hash of a lattice point (already wrapped to the period) and seed.
pub fn lattice_hash(i: [u32; 3], seed: u32) -> u32 {
    pcg_hash(i[0].wrapping_add(pcg_hash(
        i[1].wrapping_add(pcg_hash(i[2].wrapping_add(seed))),
    )))
}

fn grad_dot(h: u32, f: DVec3) -> f64 {
    let g = h & 15;
    let u = if g < 8 { f.x } else { f.y };
    let v = if g < 4 {
        f.y
    } else if g == 12 || g == 14 {
        f.x
    } else {
        f.z
    };
    (if g & 1 == 0 { u } else { -u }) + (if g & 2 == 0 { v } else { -v })
}

fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

fn lerp(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

/// Wraps one tile coordinate into [0, 1); non-finite input becomes 0.
pub fn wrap_unit(x: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    let w = x - x.floor();
    if w >= 1.0 {
        0.0
    } else {
        w
    }
}

/// Tileable gradient noise in about [−1, 1]: period 1 in `u`, `period` lattice cells per tile.
pub fn tile_gradient_noise(u: DVec3, period: u32, seed: u32) -> f64 {
    let p = DVec3::new(wrap_unit(u.x), wrap_unit(u.y), wrap_unit(u.z)) * f64::from(period);
    let pf = p.floor();
    let f = p - pf;
    let i0 = [
        (pf.x as u32) % period,
        (pf.y as u32) % period,
        (pf.z as u32) % period,
    ];
    let i1 = [
        (i0[0] + 1) % period,
        (i0[1] + 1) % period,
        (i0[2] + 1) % period,
    ];
    let corner = |cx: bool, cy: bool, cz: bool| {
        let idx = [
            if cx { i1[0] } else { i0[0] },
            if cy { i1[1] } else { i0[1] },
            if cz { i1[2] } else { i0[2] },
        ];
        let off = DVec3::new(
            f64::from(u8::from(cx)),
            f64::from(u8::from(cy)),
            f64::from(u8::from(cz)),
        );
        grad_dot(lattice_hash(idx, seed), f - off)
    };
    let w = DVec3::new(fade(f.x), fade(f.y), fade(f.z));
    let x00 = lerp(corner(false, false, false), corner(true, false, false), w.x);
    let x10 = lerp(corner(false, true, false), corner(true, true, false), w.x);
    let x01 = lerp(corner(false, false, true), corner(true, false, true), w.x);
    let x11 = lerp(corner(false, true, true), corner(true, true, true), w.x);
    lerp(lerp(x00, x10, w.y), lerp(x01, x11, w.y), w.z)
}

/// Seed of octave `octave` of channel `channel`.
pub fn octave_seed(channel: u32, octave: u32) -> u32 {
    pcg_hash(channel * 16 + octave)
}

/// Fractal sum of [`OCTAVES`] octaves divided by [`AMP_SUM`]: about [−1, 1].
pub fn fbm(u: DVec3, channel: u32) -> f64 {
    let mut sum = 0.0;
    let mut amp = 1.0;
    let mut period = BASE_PERIOD;
    for o in 0..OCTAVES {
        sum += amp * tile_gradient_noise(u, period, octave_seed(channel, o));
        amp *= 0.5;
        period *= 2;
    }
    sum / AMP_SUM
}

/// Turbulence Σ |noise|·amp / [`AMP_SUM`]: [0, 1].
pub fn turbulence(u: DVec3, channel: u32) -> f64 {
    let mut sum = 0.0;
    let mut amp = 1.0;
    let mut period = BASE_PERIOD;
    for o in 0..OCTAVES {
        sum += amp * tile_gradient_noise(u, period, octave_seed(channel, o)).abs();
        amp *= 0.5;
        period *= 2;
    }
    sum / AMP_SUM
}

/// The four channels as the volume stores them, each clamped to [0, 1]:
/// r, g, b = ½ + ½·fbm (channels 0, 1, 2), a = turbulence (channel 3).
pub fn noise4(u: DVec3) -> [f64; 4] {
    [
        (0.5 + 0.5 * fbm(u, 0)).clamp(0.0, 1.0),
        (0.5 + 0.5 * fbm(u, 1)).clamp(0.0, 1.0),
        (0.5 + 0.5 * fbm(u, 2)).clamp(0.0, 1.0),
        turbulence(u, 3).clamp(0.0, 1.0),
    ]
}

/// Tile coordinate of the centre of texel `i` of a volume with `size` texels per side.
pub fn texel_center(i: u32, size: u32) -> f64 {
    (f64::from(i) + 0.5) / f64::from(size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_matches_known_values() {
        // Independent check of the PCG constants: pcg_hash(0) computed by hand.
        let state: u32 = 2_891_336_453;
        let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
        assert_eq!(pcg_hash(0), (word >> 22) ^ word);
        assert_ne!(pcg_hash(1), pcg_hash(2));
    }

    #[test]
    fn noise_is_zero_on_lattice_and_periodic() {
        for seed in [0, 7, 1234] {
            // gradient noise vanishes at lattice points
            let v = tile_gradient_noise(DVec3::new(0.25, 0.5, 0.75), 4, seed);
            assert!(v.abs() < 1e-12, "{v}");
            // period 1 in every axis
            let p = DVec3::new(0.123, 0.456, 0.789);
            let a = tile_gradient_noise(p, 8, seed);
            for d in [DVec3::X, DVec3::Y, DVec3::Z, DVec3::splat(-3.0)] {
                let b = tile_gradient_noise(p + d, 8, seed);
                assert!((a - b).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn value_ranges() {
        let mut lo = [f64::MAX; 4];
        let mut hi = [f64::MIN; 4];
        let n = 24;
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let u = DVec3::new(texel_center(x, n), texel_center(y, n), texel_center(z, n));
                    let v = noise4(u);
                    for c in 0..4 {
                        lo[c] = lo[c].min(v[c]);
                        hi[c] = hi[c].max(v[c]);
                    }
                }
            }
        }
        for c in 0..3 {
            assert!(lo[c] >= 0.0 && hi[c] <= 1.0);
            assert!(
                hi[c] - lo[c] > 0.3,
                "channel {c} has little contrast: {} {}",
                lo[c],
                hi[c]
            );
        }
        assert!(lo[3] >= 0.0 && hi[3] <= 1.0 && hi[3] > 0.2);
    }

    #[test]
    fn huge_and_non_finite_coordinates_are_bounded() {
        for x in [1e7, -1e7, 1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let v = noise4(DVec3::new(x, 0.3, x));
            assert!(v.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)));
        }
    }
}
