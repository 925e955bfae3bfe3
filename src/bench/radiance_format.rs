//! Which format voxel radiance should be stored in, measured: the radiance a GI frame traces is
//! read back from its RGBA16F image, rounded as each candidate format would store it, written
//! back, and the frame rendered again with the lights unchanged (so nothing re-injects), then
//! compared with the frame from the unrounded storage. Every candidate's values are exactly
//! representable in RGBA16F (R11G11B10's 6- and 5-bit mantissas fit in half's 10) or within
//! 2^-12 of a step of it (RGBA8's k/255), so the comparison isolates the candidate's rounding.

use std::sync::Arc;

use half::f16;
use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings,
};
use crate::scene::{Camera, Scene};
use crate::vk::{Gpu, Image, Profiler, record_and_wait};

/// A way to store radiance (premultiplied RGB and opacity) per texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StorageFormat {
    /// What voxgi stores: half floats, 8 bytes.
    Rgba16Float,
    /// 8-bit unsigned normalised channels, 4 bytes: radiance relative to the brightest light is
    /// at most about 1, but dark regions get few steps.
    Rgba8Unorm,
    /// Unsigned 11/11/10-bit floats for RGB (6, 6 and 5 mantissa bits) and, since the format has
    /// no alpha, the opacity in a separate 8-bit image: 5 bytes.
    R11G11B10FloatWithR8Opacity,
}

impl StorageFormat {
    /// Every candidate, the stored one first.
    pub const ALL: [StorageFormat; 3] =
        [StorageFormat::Rgba16Float, StorageFormat::Rgba8Unorm, StorageFormat::R11G11B10FloatWithR8Opacity];

    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            StorageFormat::Rgba16Float => "RGBA16F",
            StorageFormat::Rgba8Unorm => "RGBA8",
            StorageFormat::R11G11B10FloatWithR8Opacity => "R11G11B10F + R8",
        }
    }

    /// Bytes per texel.
    pub fn bytes(self) -> u32 {
        match self {
            StorageFormat::Rgba16Float => 8,
            StorageFormat::Rgba8Unorm => 4,
            StorageFormat::R11G11B10FloatWithR8Opacity => 5,
        }
    }

    /// `texel` as this format would store it (round to nearest).
    pub fn round(self, texel: [f32; 4]) -> [f32; 4] {
        let unorm8 = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() / 255.0;
        match self {
            StorageFormat::Rgba16Float => texel,
            StorageFormat::Rgba8Unorm => texel.map(unorm8),
            StorageFormat::R11G11B10FloatWithR8Opacity => {
                let [r, g, b, a] = texel;
                [small_float(r, 6), small_float(g, 6), small_float(b, 5), unorm8(a)]
            }
        }
    }
}

/// `value` rounded to an unsigned float with a 5-bit exponent (bias 15, with denormals) and
/// `mantissa_bits` mantissa bits, as the 11- and 10-bit channels of B10G11R11_UFLOAT store it:
/// negative values become 0 and values past the largest finite one saturate to it.
pub fn small_float(value: f32, mantissa_bits: u32) -> f32 {
    const MIN_NORMAL_EXPONENT: i32 = -14;
    const MAX_EXPONENT: i32 = 15;
    // NaN, zero and negative values store as 0.
    if value.is_nan() || value <= 0.0 {
        return 0.0;
    }
    let largest = (2.0 - (-(mantissa_bits as f32)).exp2()) * (MAX_EXPONENT as f32).exp2();
    if value >= largest {
        return largest;
    }
    let exponent = (value.log2().floor() as i32).max(MIN_NORMAL_EXPONENT);
    let step = ((exponent - mantissa_bits as i32) as f32).exp2();
    // Dividing by a power of two is exact; ties round to even, as format conversion does.
    ((value / step).round_ties_even() * step).min(largest)
}

/// One frame output's difference from the frame traced through the unrounded storage, in the
/// 8-bit display image (exposed, tone-mapped, sRGB-encoded): what a viewer sees.
#[derive(Clone, Copy, Debug, Default)]
pub struct OutputError {
    /// Mean |Δ| over every RGB channel of every pixel, in 8-bit codes.
    pub mean_codes: f64,
    /// The largest |Δ| of any channel, in codes.
    pub max_codes: u8,
    /// Pixels that moved by more than one code in some channel: visible steps (banding) where
    /// the storage has too few levels.
    pub pixels_beyond_one_code: f64,
}

/// A candidate format's error.
#[derive(Clone, Debug)]
pub struct FormatRow {
    /// The format.
    pub format: StorageFormat,
    /// MiB the traced radiance image would take.
    pub mib: f64,
    /// Over the stored channels that are not zero: the mean of |rounded − stored| / stored.
    pub texel_relative_error: f64,
    /// The same, over stored values below 1 % of the largest one (the dark regions).
    pub dark_texel_relative_error: f64,
    /// The final image.
    pub final_image: OutputError,
    /// The indirect light alone.
    pub indirect: OutputError,
}

/// What [`compare_radiance_formats`] measured.
#[derive(Clone, Debug)]
pub struct RadianceFormatStudy {
    /// Texels of the traced radiance image.
    pub texels: u64,
    /// One row per [`StorageFormat::ALL`].
    pub rows: Vec<FormatRow>,
}

fn output_error(reference: &[[u8; 4]], other: &[[u8; 4]]) -> OutputError {
    let differences = || reference.iter().zip(other).map(|(a, b)| [0, 1, 2].map(|c| a[c].abs_diff(b[c])));
    let sum: u64 = differences().flatten().map(u64::from).sum();
    OutputError {
        mean_codes: sum as f64 / (3 * reference.len().max(1)) as f64,
        max_codes: differences().flatten().max().unwrap_or(0),
        pixels_beyond_one_code: differences().filter(|d| d.iter().any(|&d| d > 1)).count() as f64
            / reference.len().max(1) as f64,
    }
}

fn traced_image<'a>(lighting: &'a SceneLighting, scene: &Scene) -> Result<&'a Image> {
    lighting
        .radiance()
        .map(|radiance| radiance.traced_image())
        .ok_or_else(|| Error::InvalidArgument(format!("{}: the frame stored no radiance to study", scene.name)))
}

/// Renders `scene` from `camera` (octree at the default settings) once per candidate storage
/// format, as described at the top of this module.
pub fn compare_radiance_formats(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    camera: &Camera,
    base: &RenderSettings,
) -> Result<RadianceFormatStudy> {
    let renderer = GiRenderer::new(gpu)?;
    let builders = VoxelBuilders::new(gpu)?;
    let voxels = VoxelSettings { leaf_surfaces: base.needs_leaf_surfaces(), ..Default::default() };
    let voxel_scene = VoxelScene::build(gpu, &builders, scene, &voxels)?;
    let mut lighting = SceneLighting::default();
    let mut frame = FrameTargets::new(gpu)?;
    let mut profiler = Profiler::new(gpu)?;
    let mut render = |lighting: &mut SceneLighting, output: Output, first: bool| {
        let settings = RenderSettings { output, ..base.clone() };
        let ((), passes) = record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, lighting, &mut frame, camera, &settings)
        })?;
        let injected = passes.iter().any(|p| p.name.starts_with("inject light") && p.skipped.is_none());
        if injected && !first {
            return Err(Error::InvalidArgument(
                "the frame re-injected light; the study needs the radiance kept".into(),
            ));
        }
        frame.read_display()
    };
    let reference = [render(&mut lighting, Output::Final, true)?, render(&mut lighting, Output::Indirect, true)?];
    let stored: Vec<[u16; 4]> = traced_image(&lighting, scene)?.download()?;
    let values: Vec<[f32; 4]> = stored.iter().map(|t| t.map(|h| f16::from_bits(h).to_f32())).collect();
    let largest = values.iter().flat_map(|t| t.iter().take(3)).fold(0.0f32, |m, &v| m.max(v));
    let mut rows = Vec::new();
    for format in StorageFormat::ALL {
        let rounded: Vec<[f32; 4]> = values.iter().map(|&t| format.round(t)).collect();
        let (mut all, mut dark) = ((0.0f64, 0u64), (0.0f64, 0u64));
        for (v, r) in values.iter().zip(&rounded) {
            for c in 0..4 {
                if v[c] > 0.0 {
                    let error = f64::from((r[c] - v[c]).abs() / v[c]);
                    all = (all.0 + error, all.1 + 1);
                    if c < 3 && v[c] < 0.01 * largest {
                        dark = (dark.0 + error, dark.1 + 1);
                    }
                }
            }
        }
        let halves: Vec<[u16; 4]> = rounded.iter().map(|t| t.map(|v| f16::from_f32(v).to_bits())).collect();
        traced_image(&lighting, scene)?.upload(&halves)?;
        let outputs = [render(&mut lighting, Output::Final, false)?, render(&mut lighting, Output::Indirect, false)?];
        rows.push(FormatRow {
            format,
            mib: values.len() as f64 * f64::from(format.bytes()) / (1 << 20) as f64,
            texel_relative_error: all.0 / all.1.max(1) as f64,
            dark_texel_relative_error: dark.0 / dark.1.max(1) as f64,
            final_image: output_error(&reference[0], &outputs[0]),
            indirect: output_error(&reference[1], &outputs[1]),
        });
    }
    traced_image(&lighting, scene)?.upload(&stored)?;
    Ok(RadianceFormatStudy { texels: values.len() as u64, rows })
}

impl RadianceFormatStudy {
    /// The table `voxgi bench --what radiance` prints.
    pub fn print(&self) {
        println!("radiance storage formats ({} texels traced; errors against the RGBA16F frame):", self.texels);
        println!(
            "  {:<16} {:>7} | {:>8} {:>8} | {:>10} {:>4} {:>8} | {:>10} {:>4} {:>8}",
            "format", "MiB", "texel", "dark", "final mean", "max", ">1 code", "ind. mean", "max", ">1 code"
        );
        let percent = |v: f64| format!("{:.3}%", 100.0 * v);
        for r in &self.rows {
            println!(
                "  {:<16} {:>7.1} | {:>8} {:>8} | {:>10.4} {:>4} {:>8} | {:>10.4} {:>4} {:>8}",
                r.format.name(),
                r.mib,
                percent(r.texel_relative_error),
                percent(r.dark_texel_relative_error),
                r.final_image.mean_codes,
                r.final_image.max_codes,
                percent(r.final_image.pixels_beyond_one_code),
                r.indirect.mean_codes,
                r.indirect.max_codes,
                percent(r.indirect.pixels_beyond_one_code),
            );
        }
        println!("  texel / dark: mean relative error of the stored channels (dark: below 1 % of the largest);");
        println!("  final / ind.: the display image's mean and largest change in 8-bit codes, and the pixels");
        println!("  changed by more than one code (banding), for the final image and the indirect light alone");
    }

    /// The study as JSON.
    pub fn json(&self) -> Value {
        let output = |e: &OutputError| json!({ "mean_codes": e.mean_codes, "max_codes": e.max_codes, "pixels_beyond_one_code": e.pixels_beyond_one_code });
        json!({
            "texels": self.texels,
            "formats": self.rows.iter().map(|r| json!({
                "format": r.format.name(), "bytes_per_texel": r.format.bytes(), "mib": r.mib,
                "texel_relative_error": r.texel_relative_error, "dark_texel_relative_error": r.dark_texel_relative_error,
                "final": output(&r.final_image), "indirect": output(&r.indirect),
            })).collect::<Vec<_>>(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_floats_round_to_their_mantissa() {
        // 1 + 2^-6 is exact with 6 mantissa bits; 1 + 2^-7 lies halfway and rounds to even (1).
        assert_eq!(small_float(1.0 + 1.0 / 64.0, 6), 1.0 + 1.0 / 64.0);
        assert_eq!(small_float(1.0 + 1.0 / 128.0, 6), 1.0);
        assert_eq!(small_float(1.0 + 3.0 / 128.0, 6), 1.0 + 2.0 / 64.0);
        // With 5 bits the step at 1 is 2^-5.
        assert_eq!(small_float(1.0 + 1.0 / 40.0, 5), 1.0 + 1.0 / 32.0);
        // Denormals: below 2^-14 the step stays 2^-14-m.
        assert_eq!(small_float(3.0 * (-20.0f32).exp2(), 6), 3.0 * (-20.0f32).exp2());
        assert_eq!(small_float(-1.0, 6), 0.0);
        assert_eq!(small_float(1e9, 6), (2.0 - 1.0 / 64.0) * 32768.0);
    }

    #[test]
    fn unorm8_rounds_to_the_nearest_255th() {
        let [r, g, b, a] = StorageFormat::Rgba8Unorm.round([0.5, 1.5, -0.2, 0.002]);
        assert_eq!([r, g, b], [128.0 / 255.0, 1.0, 0.0]);
        assert_eq!(a, 1.0 / 255.0);
    }
}
