//! NumPy `.npy` export of a voxel grid's occupancy (uint8, shape `(N, N, N)`, indexed
//! `[x][y][z]`), with a `.json` beside it holding the grid's origin and voxel size: voxel
//! `(i, j, k)` spans `origin + [i, i+1] × [j, j+1] × [k, k+1] · voxel_size`.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::voxels::VoxelData;

/// Writes a C-ordered uint8 array in NumPy's `.npy` format (version 1.0).
pub fn write_npy_u8(path: &Path, shape: &[usize], data: &[u8]) -> Result<()> {
    debug_assert_eq!(shape.iter().product::<usize>(), data.len());
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape_text = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '|u1', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Magic (6) + version (2) + header length (2) + header + '\n' is a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let io = |source| Error::Io { file: path.to_owned(), source };
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    file.write_all(b"\x93NUMPY\x01\x00").map_err(io)?;
    file.write_all(&(header.len() as u16).to_le_bytes()).map_err(io)?;
    file.write_all(header.as_bytes()).map_err(io)?;
    file.write_all(data).map_err(io)?;
    file.flush().map_err(io)
}

/// Writes the occupancy grid as `path` (uint8, shape (n, n, n), indexed `[x][y][z]`) and its
/// placement as `path` with the extension `.json`.
pub fn write_grid_export(path: &Path, voxels: &VoxelData) -> Result<()> {
    let n = voxels.resolution() as usize;
    write_npy_u8(path, &[n, n, n], &voxels.occupancy_xyz())?;
    let grid = &voxels.grid;
    let meta = serde_json::json!({
        "resolution": grid.resolution,
        "origin": grid.origin.to_array(),
        "voxel_size": grid.voxel_size,
        "mode": format!("{:?}", voxels.mode).to_lowercase(),
        "indexing": "[x][y][z]; voxel (i, j, k) spans origin + [i, i+1] x [j, j+1] x [k, k+1] * voxel_size",
        "occupied": voxels.occupied_count(),
    });
    let json_path = path.with_extension("json");
    let text = serde_json::to_string_pretty(&meta).map_err(|e| Error::InvalidArgument(e.to_string()))?;
    std::fs::write(&json_path, text).map_err(|source| Error::Io { file: json_path, source })
}
