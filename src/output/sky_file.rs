//! Sky images from files: equirectangular `.hdr` (Radiance RGBE, by `image`) or `.exr` (RGB or Y
//! float, by `exr`), row 0 at the zenith, mapped as [`crate::scene::Sky`] says.

use std::path::Path;

use crate::error::{Error, Result};
use crate::output::read_linear_exr;
use crate::scene::Sky;

/// Reads `path` as a sky image (its extension picks the format).
pub fn read_sky(path: &Path) -> Result<Sky> {
    let io = |message: String| Error::Io { file: path.to_owned(), source: std::io::Error::other(message) };
    let name = path.display().to_string();
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (width, height, texels) = match extension.as_deref() {
        Some("hdr") => {
            let image = image::open(path).map_err(|e| io(e.to_string()))?.into_rgb32f();
            let texels = image.pixels().map(|p| p.0).collect::<Vec<[f32; 3]>>();
            (image.width(), image.height(), texels)
        }
        Some("exr") => {
            let frame = read_linear_exr(path)?;
            let texels = frame
                .values
                .chunks_exact(frame.channels)
                .map(|p| if frame.channels == 1 { [p[0]; 3] } else { [p[0], p[1], p[2]] })
                .collect();
            (frame.width, frame.height, texels)
        }
        _ => return Err(io("a sky image must end in .hdr or .exr".into())),
    };
    Sky::from_equirect(&name, width, height, &texels)
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    #[test]
    fn hdr_and_exr_skies_read_back_as_written_with_the_zenith_on_row_0() {
        let (width, height) = (8u32, 4u32);
        let (upper, lower) = ([0.5f32, 1.0, 2.0], [0.125f32, 0.25, 0.0625]);
        let texel = |i: u32| if i / width < height / 2 { upper } else { lower };
        let dir = std::env::temp_dir();
        let hdr = dir.join(format!("voxgi-sky-{}.hdr", std::process::id()));
        let pixels: Vec<f32> = (0..width * height).flat_map(texel).collect();
        image::Rgb32FImage::from_raw(width, height, pixels).expect("pixels").save(&hdr).expect("write .hdr");
        let exr = dir.join(format!("voxgi-sky-{}.exr", std::process::id()));
        let linear: Vec<[f32; 4]> = (0..width * height).map(texel).map(|[r, g, b]| [r, g, b, 1.0]).collect();
        let display = vec![[0u8; 4]; linear.len()];
        crate::output::write_frame(&exr, (width, height), 3, &linear, &display).expect("write .exr");
        for path in [&hdr, &exr] {
            let sky = read_sky(path).expect("a sky");
            // RGBE keeps 8 bits of mantissa for the largest channel.
            let close = |got: Vec3, want: [f32; 3]| (got - Vec3::from(want)).abs().max_element() <= 0.01 * 2.0;
            assert!(close(sky.radiance(Vec3::Y), upper), "{}: zenith {}", path.display(), sky.radiance(Vec3::Y));
            assert!(close(sky.radiance(Vec3::NEG_Y), lower), "{}: nadir {}", path.display(), sky.radiance(Vec3::NEG_Y));
            let _ = std::fs::remove_file(path);
        }
        let error = read_sky(&dir.join("sky.png")).expect_err("not a sky format").to_string();
        assert!(error.contains("sky.png") && error.contains(".hdr or .exr"), "{error}");
    }
}
