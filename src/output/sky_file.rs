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
