//! How far an image is from a reference, over the pixels where both see geometry (pixels seen by
//! only one are counted): MAE and RMSE over every channel value, the relative error of the mean
//! (mean(test) − mean(ref)) / mean(ref), Pearson's correlation of the values (does the test put
//! light and shadow where the reference does, whatever its bias), and the mean of NVIDIA's FLIP
//! (`nv-flip`, 67 pixels per degree) between the display images: light tone-mapped as the GPU
//! frame does (× 2^exposure, ACES, sRGB), AO shown as its value, sRGB-encoded; with error maps to
//! look at.

use nv_flip::{DEFAULT_PIXELS_PER_DEGREE, FlipImageRgb8, magma_lut};

/// How linear values become the 8-bit picture FLIP compares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Display {
    /// × 2^exposure, the ACES fit of Narkowicz (2015), sRGB: the GPU frame's tone mapping.
    Tonemapped {
        /// In stops.
        exposure: f32,
    },
    /// Values in [0, 1] (AO) shown as they are, sRGB-encoded.
    Unit,
}

impl Display {
    /// The 8-bit sRGB value FLIP sees for a linear value.
    pub fn encode(self, value: f32) -> u8 {
        let linear = match self {
            Display::Tonemapped { exposure } => {
                let x = value * exposure.exp2();
                (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
            }
            Display::Unit => value,
        };
        let linear = linear.clamp(0.0, 1.0);
        let srgb = if linear <= 0.003_130_8 { 12.92 * linear } else { 1.055 * linear.powf(1.0 / 2.4) - 0.055 };
        (srgb * 255.0).round() as u8
    }
}

/// The error of a test image against a reference.
#[derive(Clone, Debug)]
pub struct ImageError {
    /// Pixels where both images see geometry: every statistic is over these.
    pub pixels: usize,
    /// Pixels where exactly one of the two sees geometry.
    pub coverage_mismatch: usize,
    /// Mean absolute error over every channel value.
    pub mae: f64,
    /// Root mean square error over every channel value.
    pub rmse: f64,
    /// (mean(test) − mean(reference)) / mean(reference); `None` when the reference's mean is 0.
    pub relative_mean_error: Option<f64>,
    /// MAE / mean(|reference|): the error of light whatever its units; `None` when the
    /// reference is 0 everywhere.
    pub relative_mae: Option<f64>,
    /// Pearson correlation of the two images' values: whether the test image puts light and
    /// shadow where the reference does, whatever its overall bias; `None` when either image is
    /// constant.
    pub correlation: Option<f64>,
    /// Mean FLIP error (0 identical, 1 most different) of the display images.
    pub flip: f64,
    /// FLIP's per-pixel error, 0 where either image has no geometry.
    pub flip_map: Vec<f32>,
    /// Mean absolute error over the channels, per pixel, 0 where either image has no geometry.
    pub error_map: Vec<f32>,
}

/// Compares two images of `channels` values per pixel (NaN where no geometry is seen).
///
/// # Panics
/// If either slice does not hold width × height × channels values: callers check the sizes of
/// what they read (the CLI and the sweep refuse mismatched frames with an error first).
pub fn compare(
    test: &[f32],
    reference: &[f32],
    channels: usize,
    (width, height): (u32, u32),
    display: Display,
) -> ImageError {
    let pixel_count = width as usize * height as usize;
    assert_eq!(test.len(), pixel_count * channels, "test image size");
    assert_eq!(reference.len(), pixel_count * channels, "reference image size");
    let seen = |image: &[f32], i: usize| image[i * channels..(i + 1) * channels].iter().all(|v| v.is_finite());
    let mut error_map = vec![0.0f32; pixel_count];
    let (mut pixels, mut mismatch) = (0usize, 0usize);
    let (mut absolute, mut squared, mut test_sum, mut reference_sum) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut reference_magnitude = 0.0f64;
    let (mut test_squares, mut reference_squares, mut products) = (0.0f64, 0.0f64, 0.0f64);
    let (mut test_rgb, mut reference_rgb) = (vec![0u8; pixel_count * 3], vec![0u8; pixel_count * 3]);
    for i in 0..pixel_count {
        match (seen(test, i), seen(reference, i)) {
            (true, true) => {}
            (false, false) => continue,
            _ => {
                mismatch += 1;
                continue;
            }
        }
        pixels += 1;
        let (t, r) = (&test[i * channels..(i + 1) * channels], &reference[i * channels..(i + 1) * channels]);
        let mut pixel_error = 0.0;
        for (a, b) in t.iter().zip(r) {
            let difference = f64::from(*a - *b);
            absolute += difference.abs();
            squared += difference * difference;
            test_sum += f64::from(*a);
            reference_sum += f64::from(*b);
            reference_magnitude += f64::from(*b).abs();
            test_squares += f64::from(*a) * f64::from(*a);
            reference_squares += f64::from(*b) * f64::from(*b);
            products += f64::from(*a) * f64::from(*b);
            pixel_error += difference.abs();
        }
        error_map[i] = (pixel_error / channels as f64) as f32;
        for c in 0..3 {
            let source = c.min(channels - 1);
            test_rgb[3 * i + c] = display.encode(t[source]);
            reference_rgb[3 * i + c] = display.encode(r[source]);
        }
    }
    let values = (pixels * channels).max(1) as f64;
    let flip_map = nv_flip::flip(
        FlipImageRgb8::with_data(width, height, &reference_rgb),
        FlipImageRgb8::with_data(width, height, &test_rgb),
        DEFAULT_PIXELS_PER_DEGREE,
    )
    .to_vec();
    let mut flip_sum = 0.0f64;
    let flip_map: Vec<f32> = flip_map
        .iter()
        .enumerate()
        .map(|(i, &value)| {
            let counted = seen(test, i) && seen(reference, i);
            if counted {
                flip_sum += f64::from(value);
            }
            if counted { value } else { 0.0 }
        })
        .collect();
    let (test_mean, reference_mean) = (test_sum / values, reference_sum / values);
    let covariance = products / values - test_mean * reference_mean;
    let test_variance = test_squares / values - test_mean * test_mean;
    let reference_variance = reference_squares / values - reference_mean * reference_mean;
    // Below this relative spread an image is constant up to rounding.
    const CONSTANT_VARIANCE: f64 = 1e-12;
    let varies = |variance: f64, mean: f64| variance > CONSTANT_VARIANCE * mean.abs().max(1.0).powi(2);
    let correlation = (varies(test_variance, test_mean) && varies(reference_variance, reference_mean))
        .then(|| covariance / (test_variance * reference_variance).sqrt());
    ImageError {
        pixels,
        correlation,
        coverage_mismatch: mismatch,
        mae: absolute / values,
        rmse: (squared / values).sqrt(),
        relative_mean_error: (reference_sum != 0.0).then(|| (test_sum - reference_sum) / reference_sum),
        relative_mae: (reference_magnitude > 0.0).then(|| absolute / reference_magnitude),
        flip: flip_sum / pixels.max(1) as f64,
        flip_map,
        error_map,
    }
}

/// A per-pixel map in [0, `scale`] as RGB8 through FLIP's magma colour map.
pub fn magma_picture(map: &[f32], scale: f32) -> Vec<u8> {
    let lut = magma_lut().to_vec();
    let entries = lut.len() / 3;
    map.iter()
        .flat_map(|&value| {
            let t = if scale > 0.0 { (value / scale).clamp(0.0, 1.0) } else { 0.0 };
            let entry = ((t * (entries - 1) as f32).round() as usize).min(entries - 1);
            [lut[3 * entry], lut[3 * entry + 1], lut[3 * entry + 2]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_known_difference() {
        // Two grey pixels and one background pixel; the test image is 0.1 brighter on one.
        let reference = [0.5, 0.25, f32::NAN];
        let test = [0.6, 0.25, f32::NAN];
        let error = compare(&test, &reference, 1, (3, 1), Display::Unit);
        assert_eq!((error.pixels, error.coverage_mismatch), (2, 0));
        assert!((error.mae - 0.05).abs() < 1e-6);
        assert!((error.rmse - (0.01f64 / 2.0).sqrt()).abs() < 1e-6);
        assert!((error.relative_mean_error.unwrap() - 0.1 / 0.75).abs() < 1e-6);
        let same = compare(&reference, &reference, 1, (3, 1), Display::Unit);
        assert_eq!((same.mae, same.flip), (0.0, 0.0));
    }
}
