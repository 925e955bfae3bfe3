//! Exact CPU voxelization of triangles given in grid units, on every core.

use glam::DVec3;

use super::tri_box::triangle_voxel_margin;
use crate::passes::voxelize::VoxelMode;

/// One bit per voxel, x fastest: bit i of word i / 64 for i = x + n (y + n z).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReferenceVoxels {
    /// Voxels per axis.
    pub resolution: u32,
    /// One bit per voxel, x fastest.
    pub bits: Vec<u64>,
    /// Triangles skipped because their area is exactly zero (the GPU drops those too).
    pub zero_area_triangles: usize,
}

impl ReferenceVoxels {
    fn empty(resolution: u32) -> Self {
        let voxels = (resolution as usize).pow(3);
        Self { resolution, bits: vec![0; voxels.div_ceil(64)], zero_area_triangles: 0 }
    }

    /// The bit index of voxel (x, y, z).
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        let n = self.resolution as usize;
        x as usize + n * (y as usize + n * z as usize)
    }

    /// Whether voxel (x, y, z) is in the set.
    pub fn contains(&self, x: u32, y: u32, z: u32) -> bool {
        let i = self.index(x, y, z);
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }

    /// Voxels in the set.
    pub fn count(&self) -> u64 {
        self.bits.iter().map(|w| u64::from(w.count_ones())).sum()
    }
}

/// Every voxel of the `resolution`^3 grid that some triangle overlaps under `mode`.
pub fn voxelize(triangles: &[[DVec3; 3]], resolution: u32, mode: VoxelMode) -> ReferenceVoxels {
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).max(1);
    let chunk = triangles.len().div_ceil(workers).max(1);
    let partials: Vec<ReferenceVoxels> = std::thread::scope(|scope| {
        let handles: Vec<_> =
            triangles.chunks(chunk).map(|part| scope.spawn(move || voxelize_serial(part, resolution, mode))).collect();
        handles.into_iter().map(|h| h.join().expect("reference worker panicked")).collect()
    });
    let mut result = ReferenceVoxels::empty(resolution);
    for partial in partials {
        result.zero_area_triangles += partial.zero_area_triangles;
        for (word, bits) in result.bits.iter_mut().zip(partial.bits) {
            *word |= bits;
        }
    }
    result
}

/// Voxels whose closed cube a closed interval [lo, hi] touches, clipped to the grid.
fn voxel_range(lo: f64, hi: f64, resolution: u32) -> std::ops::RangeInclusive<i64> {
    let first = (lo.ceil() as i64 - 1).max(0);
    let last = (hi.floor() as i64).min(i64::from(resolution) - 1);
    first..=last
}

fn is_degenerate(t: &[DVec3; 3]) -> bool {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    !t.iter().all(|p| p.is_finite()) || n.length_squared() == 0.0
}

fn voxelize_serial(triangles: &[[DVec3; 3]], resolution: u32, mode: VoxelMode) -> ReferenceVoxels {
    let mut result = ReferenceVoxels::empty(resolution);
    for triangle in triangles {
        if is_degenerate(triangle) {
            result.zero_area_triangles += 1;
            continue;
        }
        let lo = triangle[0].min(triangle[1]).min(triangle[2]);
        let hi = triangle[0].max(triangle[1]).max(triangle[2]);
        for z in voxel_range(lo.z, hi.z, resolution) {
            for y in voxel_range(lo.y, hi.y, resolution) {
                for x in voxel_range(lo.x, hi.x, resolution) {
                    if triangle_voxel_margin(triangle, [x, y, z], mode) <= 0.0 {
                        let i = result.index(x as u32, y as u32, z as u32);
                        result.bits[i / 64] |= 1 << (i % 64);
                    }
                }
            }
        }
    }
    result
}

/// The voxel's margin against the whole triangle set: the smallest triangle margin (`<= 0`
/// means some triangle overlaps it). Used to tell ties from real disagreements.
pub fn voxel_margin(triangles: &[[DVec3; 3]], voxel: [u32; 3], mode: VoxelMode) -> f64 {
    let v = voxel.map(i64::from);
    let reach = |t: &[DVec3; 3], axis: usize| {
        let lo = t[0][axis].min(t[1][axis]).min(t[2][axis]);
        let hi = t[0][axis].max(t[1][axis]).max(t[2][axis]);
        lo <= (v[axis] + 2) as f64 && hi >= (v[axis] - 1) as f64
    };
    triangles
        .iter()
        .filter(|t| !is_degenerate(t) && (0..3).all(|axis| reach(t, axis)))
        .map(|t| triangle_voxel_margin(t, v, mode))
        .fold(f64::INFINITY, f64::min)
}
