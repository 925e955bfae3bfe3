//! A rendered frame as a file: linear float32 OpenEXR (one channel for AO and depth, RGB
//! otherwise; NaN where no geometry), or the 8-bit display image as PNG.

use std::path::Path;

use crate::error::{Error, Result};

/// What a frame file holds, chosen by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFormat {
    /// Linear float32 OpenEXR.
    Exr,
    /// The tone-mapped 8-bit sRGB image.
    Png,
}

impl FrameFormat {
    /// The format `path` names, so a caller can refuse a bad name before rendering anything.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Ok(Self::Exr),
            Some("png") => Ok(Self::Png),
            _ => Err(Error::InvalidArgument(format!("{}: the output must end in .png or .exr", path.display()))),
        }
    }
}

/// Writes `path` by its extension: `.exr` from `linear` (RGBA, rows top to bottom) with
/// `channels` (1 or 3) channels, `.png` from `display` (RGBA8).
pub fn write_frame(
    path: &Path,
    (width, height): (u32, u32),
    channels: usize,
    linear: &[[f32; 4]],
    display: &[[u8; 4]],
) -> Result<()> {
    let io = |message: String| Error::Io { file: path.to_owned(), source: std::io::Error::other(message) };
    let (w, h) = (width as usize, height as usize);
    match FrameFormat::of(path)? {
        FrameFormat::Exr => {
            if linear.len() < w * h {
                return Err(io(format!("{} linear pixels for a {width}x{height} image", linear.len())));
            }
            use exr::prelude::{Image, SpecificChannels, WritableImage};
            let written = if channels == 1 {
                let pixels = SpecificChannels::build()
                    .with_channel("Y")
                    .with_pixel_fn(|position| (linear[position.1 * w + position.0][0],));
                Image::from_channels((w, h), pixels).write().to_file(path)
            } else {
                exr::prelude::write_rgb_file(path, w, h, |x, y| {
                    let p = linear[y * w + x];
                    (p[0], p[1], p[2])
                })
            };
            written.map_err(|e| io(e.to_string()))
        }
        FrameFormat::Png => {
            let rgb: Vec<u8> = display.iter().take(w * h).flat_map(|p| [p[0], p[1], p[2]]).collect();
            let picture = image::RgbImage::from_raw(width, height, rgb)
                .ok_or_else(|| io(format!("{} display pixels for a {width}x{height} image", display.len())))?;
            picture.save(path).map_err(|e| io(e.to_string()))
        }
    }
}

/// A linear frame read back from an OpenEXR file written by [`write_frame`].
#[derive(Clone, Debug)]
pub struct LinearFrame {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// 1 (Y) or 3 (R, G, B).
    pub channels: usize,
    /// `channels` values per pixel, rows top to bottom.
    pub values: Vec<f32>,
}

/// Reads a one-channel (Y) or RGB float OpenEXR file.
pub fn read_linear_exr(path: &Path) -> Result<LinearFrame> {
    use exr::prelude::{FlatSamples, ReadChannels, ReadLayers, read};
    let io = |message: String| Error::Io { file: path.to_owned(), source: std::io::Error::other(message) };
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| io(e.to_string()))?;
    let layer = image.layer_data;
    let size = layer.size;
    let channel = |name: &str| {
        layer.channel_data.list.iter().find(|c| c.name.to_string() == name).map(|c| match &c.sample_data {
            FlatSamples::F32(values) => values.clone(),
            FlatSamples::F16(values) => values.iter().map(|v| v.to_f32()).collect(),
            FlatSamples::U32(values) => values.iter().map(|&v| v as f32).collect(),
        })
    };
    let planes: Vec<Vec<f32>> = match (channel("R"), channel("G"), channel("B"), channel("Y")) {
        (Some(r), Some(g), Some(b), _) => vec![r, g, b],
        (_, _, _, Some(y)) => vec![y],
        _ => return Err(io("the file has neither R, G and B nor Y channels".into())),
    };
    let pixels = size.0 * size.1;
    let values = (0..pixels).flat_map(|i| planes.iter().map(move |plane| plane[i])).collect();
    Ok(LinearFrame { width: size.0 as u32, height: size.1 as u32, channels: planes.len(), values })
}
