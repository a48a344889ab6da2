//! NVIDIA FLIP (LDR) mean error between two linear HDR images.

use super::image::{linear_to_srgb8, tonemap};

/// Mean LDR FLIP error of `test` against `reference` (both `width * height`
/// linear RGBA pixels, rows top to bottom), in [0, 1]; 0 for identical input.
///
/// Both images go through [`tonemap`] (NaN -> 0, Reinhard) and the sRGB OETF to
/// 8-bit RGB, then `nv_flip::flip(reference, test, DEFAULT_PIXELS_PER_DEGREE)`
/// and `FlipPool::mean` of the error map (the plain mean over all pixels).
/// nv-flip clamps its filters at the borders, so tiny images (even 1x1) work
/// without padding. Panics if a slice length differs from `width * height` or
/// a size is 0.
pub fn flip_mean(test: &[[f32; 4]], reference: &[[f32; 4]], width: u32, height: u32) -> f32 {
    let n = width as usize * height as usize;
    assert!(
        width > 0 && height > 0,
        "flip_mean: empty image {width}x{height}"
    );
    assert_eq!(
        test.len(),
        n,
        "flip_mean: test has {} pixels, expected {width}x{height}",
        test.len()
    );
    assert_eq!(
        reference.len(),
        n,
        "flip_mean: reference has {} pixels, expected {width}x{height}",
        reference.len()
    );
    let to_rgb8 = |px: &[[f32; 4]]| -> Vec<u8> {
        let mut out = Vec::with_capacity(n * 3);
        for p in px {
            let t = tonemap(*p);
            out.extend_from_slice(&[
                linear_to_srgb8(t[0]),
                linear_to_srgb8(t[1]),
                linear_to_srgb8(t[2]),
            ]);
        }
        out
    };
    let reference = nv_flip::FlipImageRgb8::with_data(width, height, &to_rgb8(reference));
    let test = nv_flip::FlipImageRgb8::with_data(width, height, &to_rgb8(test));
    let error_map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let pool = nv_flip::FlipPool::from_image(&error_map);
    pool.mean()
}
