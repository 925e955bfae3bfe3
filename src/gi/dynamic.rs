//! Dynamic objects: instances that move (named by the caller, or driven by a glTF animation).
//! They are voxelized again after every move into a dense grid of their own, over the same grid
//! as the static structure, with their own opacity lattice and radiance; the cones sample both
//! structures and composite them, and the static structure is never rebuilt.

use std::sync::Arc;

use glam::Mat4;

use crate::error::Result;
use crate::gpu_constants::OPACITY_AXES;
use crate::grid::Grid;
use crate::passes::cone_trace::DynamicTraced;
use crate::passes::dense_mips::{DenseMipBuilder, DenseMips};
use crate::passes::radiance::{DenseRadiance, RadianceTarget};
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelOutput, Voxelizer};
use crate::scene::{GpuScene, Scene};
use crate::vk::{Gpu, PassList};

/// The dynamic objects of a [`crate::gi::VoxelScene`] on the GPU, with the pipelines that
/// rebuild their voxels (so a frame can, wherever it is recorded).
pub struct DynamicVoxels {
    voxelizer: Voxelizer,
    pyramid: DenseMipBuilder,
    /// Their geometry and materials, placed where they were last moved to.
    pub scene: GpuScene,
    /// Their dense voxels, over the static structure's grid.
    pub voxels: VoxelGrid,
    /// The opacity lattice (and attribute pyramid) of those voxels.
    pub mips: DenseMips,
    /// Their radiance, once a frame needs it.
    pub(crate) radiance: Option<DenseRadiance>,
    /// Moved since their voxels were last rebuilt.
    pub(crate) moved: bool,
    /// Their grid is 2^shift times coarser than the static one, over the same volume.
    pub(crate) shift: u32,
}

impl DynamicVoxels {
    /// Uploads `scene` and allocates its voxels over `grid`, 2^`shift` times coarser than the
    /// static grid over the same volume.
    pub(crate) fn new(gpu: &Arc<Gpu>, scene: &Scene, grid: Grid, shift: u32, mode: VoxelMode) -> Result<Self> {
        let gpu_scene = GpuScene::upload(gpu, scene)?;
        let voxelizer = Voxelizer::new(gpu)?;
        let pyramid = DenseMipBuilder::new(gpu)?;
        let attributes = Attributes { albedo: true, normal: false, emission: gpu_scene.max_emission > 0.0 };
        let voxels = VoxelGrid::with_output(gpu, &voxelizer, &gpu_scene, grid, mode, attributes, VoxelOutput::Dense)?;
        let mips = DenseMips::new(gpu, &pyramid, &voxels)?;
        Ok(Self { voxelizer, pyramid, scene: gpu_scene, voxels, mips, radiance: None, moved: true, shift })
    }

    /// Places the objects' instances at `transforms` (one per instance of the dynamic scene);
    /// the next frame re-voxelizes them and re-injects light.
    pub fn place(&mut self, transforms: &[Mat4]) -> Result<()> {
        self.scene.place_instances(transforms)?;
        self.moved = true;
        Ok(())
    }

    /// Records their voxelization and opacity lattice, named "dynamic: …".
    pub(crate) fn record_voxels(&self, list: &mut PassList<'_>) -> Result<()> {
        list.set_prefix(Some("dynamic"));
        let recorded = self
            .voxelizer
            .record(list, &self.scene, &self.voxels)
            .and_then(|()| self.pyramid.record(list, &self.mips, &self.voxels));
        list.set_prefix(None);
        recorded
    }

    /// Their radiance storage as a target of injection and filtering.
    pub(crate) fn radiance_target(&self) -> Option<RadianceTarget<'_>> {
        self.radiance.as_ref().map(|radiance| RadianceTarget::Dense { voxels: &self.voxels, radiance })
    }

    /// What the cones sample of them: radiance when `gather` and injected, else opacity.
    pub(crate) fn traced(&self, gather: bool) -> DynamicTraced<'_> {
        match (&self.radiance, gather) {
            (Some(radiance), true) => DynamicTraced {
                image: &radiance.lattice.image,
                sampler: radiance.sampler(),
                faces: radiance.faces,
                opacity_only: false,
                shift: self.shift,
            },
            _ => DynamicTraced {
                image: &self.mips.opacity_lattice.image,
                sampler: self.mips.lattice_sampler(),
                faces: OPACITY_AXES,
                opacity_only: true,
                shift: self.shift,
            },
        }
    }

    /// GPU memory they hold.
    pub fn bytes(&self) -> u64 {
        self.voxels.bytes() + self.mips.bytes() + self.radiance.as_ref().map_or(0, DenseRadiance::bytes)
    }
}
