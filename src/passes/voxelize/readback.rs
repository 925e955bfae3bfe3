//! Reading a voxel grid back to the host.

use super::storage::VoxelGrid;
use super::types::*;
use crate::error::{Error, Result};
use crate::vk::Image;
use crate::voxels::{VoxelData, VoxelizeStats};

impl VoxelGrid {
    /// Copies every voxel image, the sums and the statistics back to the host. Call after
    /// the recording that voxelized into this grid completed.
    pub fn read_back(&self) -> Result<VoxelData> {
        let Some(occupancy) = &self.occupancy else {
            return Err(Error::InvalidArgument(
                "read_back needs dense output; this grid writes a fragment list".into(),
            ));
        };
        let occupancy = occupancy.download::<u32>()?;
        let count = self.count.as_ref().map(Image::download::<u32>).transpose()?;
        let mut sums: [Option<Vec<u32>>; 3 * ATTRIBUTES] = Default::default();
        for a in 0..ATTRIBUTES {
            if let Some(packed) = &self.running_means[a] {
                sums[3 * a] = Some(packed.download::<u32>()?);
            }
        }
        let voxels = (self.grid.resolution as usize).pow(3);
        for words in self.sums.iter().flatten() {
            let records = words.buffer.download::<u32>()?;
            let fields = words.fields() as usize;
            for (position, &a) in words.attributes.iter().enumerate() {
                for c in 0..3 {
                    let of_voxel = |record: &[u32]| record[3 * position + c];
                    sums[3 * a + c] = Some(records.chunks_exact(fields).take(voxels).map(of_voxel).collect());
                }
            }
        }
        let stats = self.stats.read::<VoxelizeStats>()?.first().copied().unwrap_or_default();
        Ok(VoxelData {
            grid: self.grid,
            mode: self.mode,
            running_mean: self.running_mean(),
            emission_scale: self.emission_scale,
            occupancy,
            count,
            sums,
            stats,
        })
    }
}
