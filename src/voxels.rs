//! A voxelization's plain data: the coverage mode, the voxelizer's event counters, and a grid
//! read back to the host (occupancy bits and averaged attributes).

use crate::gpu_constants::{ATTRIBUTE_QUANTIZATION, OCCUPANCY_BITS_PER_WORD};
use crate::grid::Grid;

/// Which voxels a triangle claims.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "tools", derive(clap::ValueEnum))]
pub enum VoxelMode {
    /// Every voxel whose closed cube the triangle touches: 26-separating, equal to the exact
    /// triangle/box test.
    #[default]
    Conservative,
    /// Voxels whose inscribed octahedron the triangle touches: 6-separating and thinner, about
    /// one voxel per covered pixel of the dominant projection.
    Thin,
}

/// Counters of rare events; twin of `VoxelizeStats` in voxelize_common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VoxelizeStats {
    /// Degenerate or non-finite triangles dropped.
    pub zero_area_triangles: u32,
    /// Triangles rasterised by their bounding box because the enlarged edges met ill-conditioned.
    pub enlargement_fallbacks: u32,
    /// Pixel columns that spanned more than `MAX_COLUMN_VOXELS` voxels (truncated).
    pub column_overflows: u32,
    /// Contributions dropped after `MAX_CAS_ATTEMPTS` failed compare-and-swaps.
    pub cas_exhausted: u32,
    /// Contributions dropped because a count had reached its limit.
    pub count_saturated: u32,
    /// Fragments produced (written up to the list's capacity).
    pub fragment_count: u32,
    /// Padding to the GLSL twin's size.
    pub pad1: u32,
    /// Padding to the GLSL twin's size.
    pub pad2: u32,
}

/// Host copy of a voxel grid. Voxel (x, y, z) of the sum images sits at x + n (y + n z).
#[derive(Clone, Debug)]
pub struct VoxelData {
    /// The grid's placement.
    pub grid: Grid,
    /// The coverage it was voxelized with.
    pub mode: VoxelMode,
    /// The attributes are packed running means (`VoxelOutput::DenseRunningMean`): `sums[3a]`
    /// holds attribute a as RGBA8 with the count in alpha, and there is no `count`.
    pub running_mean: bool,
    /// Stored emission is relative to this.
    pub emission_scale: f32,
    /// Bit x % 32 of word (x / 32) + w (y + n z), with w = ceil(n / 32) words per row.
    pub occupancy: Vec<u32>,
    /// Contributions summed per voxel (absent when no attribute was accumulated).
    pub count: Option<Vec<u32>>,
    /// Quantized sums: albedo rgb, normal xyz (offset binary), emission rgb.
    pub sums: [Option<Vec<u32>>; 9],
    /// The voxelizer's counters of rare events.
    pub stats: VoxelizeStats,
}

impl VoxelData {
    /// Voxels per axis.
    pub fn resolution(&self) -> u32 {
        self.grid.resolution
    }

    fn words_per_row(&self) -> usize {
        self.grid.resolution.div_ceil(OCCUPANCY_BITS_PER_WORD) as usize
    }

    fn index(&self, x: u32, y: u32, z: u32) -> usize {
        let n = self.grid.resolution as usize;
        x as usize + n * (y as usize + n * z as usize)
    }

    /// Whether any triangle covers voxel (x, y, z).
    pub fn is_occupied(&self, x: u32, y: u32, z: u32) -> bool {
        let n = self.grid.resolution as usize;
        let word = (x / OCCUPANCY_BITS_PER_WORD) as usize + self.words_per_row() * (y as usize + n * z as usize);
        self.occupancy[word] >> (x % OCCUPANCY_BITS_PER_WORD) & 1 == 1
    }

    /// Occupied voxels in the grid.
    pub fn occupied_count(&self) -> u64 {
        self.occupancy.iter().map(|w| u64::from(w.count_ones())).sum()
    }

    /// One byte per voxel (1 = occupied), indexed `[x][y][z]` with z fastest.
    pub fn occupancy_xyz(&self) -> Vec<u8> {
        let n = self.grid.resolution;
        let mut dense = vec![0u8; (n as usize).pow(3)];
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    if self.is_occupied(x, y, z) {
                        dense[(x as usize * n as usize + y as usize) * n as usize + z as usize] = 1;
                    }
                }
            }
        }
        dense
    }

    /// Contributions averaged into the voxel (for a running mean: into its first attribute).
    pub fn fragment_count(&self, x: u32, y: u32, z: u32) -> u32 {
        let i = self.index(x, y, z);
        if self.running_mean {
            return [0, 3, 6].iter().find_map(|&a| self.sums[a].as_ref()).map_or(0, |packed| packed[i] >> 24);
        }
        self.count.as_ref().map_or(0, |c| c[i])
    }

    fn mean(&self, first: usize, x: u32, y: u32, z: u32) -> Option<[f32; 3]> {
        let i = self.index(x, y, z);
        if self.running_mean {
            let packed = self.sums[first].as_ref()?[i];
            if packed >> 24 == 0 {
                return None;
            }
            let channel = |c: u32| ((packed >> (8 * c)) & 0xff) as f32 / ATTRIBUTE_QUANTIZATION as f32;
            return Some([channel(0), channel(1), channel(2)]);
        }
        let count = self.fragment_count(x, y, z);
        if count == 0 {
            return None;
        }
        let mut mean = [0.0; 3];
        for (c, value) in mean.iter_mut().enumerate() {
            let sum = self.sums[first + c].as_ref()?[i];
            *value = (f64::from(sum) / f64::from(count) / f64::from(ATTRIBUTE_QUANTIZATION)) as f32;
        }
        Some(mean)
    }

    /// Mean linear albedo of the voxel's contributions.
    pub fn albedo(&self, x: u32, y: u32, z: u32) -> Option<[f32; 3]> {
        self.mean(0, x, y, z)
    }

    /// Mean of the contributions' unit normals (not renormalised: its length tells agreement).
    pub fn normal(&self, x: u32, y: u32, z: u32) -> Option<[f32; 3]> {
        self.mean(3, x, y, z).map(|m| m.map(|c| c * 2.0 - 1.0))
    }

    /// Mean emitted radiance, in the scene's units.
    pub fn emission(&self, x: u32, y: u32, z: u32) -> Option<[f32; 3]> {
        self.mean(6, x, y, z).map(|m| m.map(|c| c * self.emission_scale))
    }
}
