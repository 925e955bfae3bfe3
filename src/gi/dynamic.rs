//! Dynamic objects: instances that move (named by the caller, or driven by a glTF animation).
//! They are voxelized again after every move into a dense grid of their own, a region of the
//! static structure's grid that follows them (centred on them at every move, see
//! [`Grid::region_around`]), with their own opacity lattice and radiance; the cones sample both
//! structures and composite them, and the static structure is never rebuilt.

use std::sync::Arc;

use glam::Mat4;

use crate::error::Result;
use crate::gpu_constants::OPACITY_AXES;
use crate::grid::{Grid, Region};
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
    /// Their dense voxels, over a region of the static structure's grid (placed where they
    /// were last moved to).
    pub voxels: VoxelGrid,
    /// The opacity lattice (and attribute pyramid) of those voxels.
    pub mips: DenseMips,
    /// Their radiance, once a frame needs it.
    pub(crate) radiance: Option<DenseRadiance>,
    /// Moved since their voxels were last rebuilt.
    pub(crate) moved: bool,
    /// Where their grid lies in the static one.
    pub(crate) region: Region,
    /// The static structure's grid, in which their region moves.
    parent: Grid,
    /// Their meshes and instances alone (no materials or textures), for the bounds of a
    /// placement ([`Scene::bounds_placed`]).
    geometry: Scene,
}

impl DynamicVoxels {
    /// Uploads `scene` and allocates its voxels over `grid`, which lies at `region` of `parent`
    /// (the static grid; see [`Grid::region_around`]).
    pub(crate) fn new(
        gpu: &Arc<Gpu>,
        scene: &Scene,
        parent: Grid,
        (grid, region): (Grid, Region),
        mode: VoxelMode,
    ) -> Result<Self> {
        let gpu_scene = GpuScene::upload(gpu, scene)?;
        let voxelizer = Voxelizer::new(gpu)?;
        let pyramid = DenseMipBuilder::new(gpu)?;
        let attributes = Attributes { albedo: true, normal: false, emission: gpu_scene.max_emission > 0.0 };
        let voxels = VoxelGrid::with_output(gpu, &voxelizer, &gpu_scene, grid, mode, attributes, VoxelOutput::Dense)?;
        let mips = DenseMips::new(gpu, &pyramid, &voxels)?;
        let geometry = Scene { meshes: scene.meshes.clone(), instances: scene.instances.clone(), ..Default::default() };
        Ok(Self {
            voxelizer,
            pyramid,
            scene: gpu_scene,
            voxels,
            mips,
            radiance: None,
            moved: true,
            region,
            parent,
            geometry,
        })
    }

    /// Places the objects' instances at `transforms` (one per instance of the dynamic scene)
    /// and centres their grid on them; the next frame re-voxelizes them and re-injects light. A
    /// placement wider than the grid they were built for (or outside the static grid) is
    /// refused, naming both boxes.
    pub fn place(&mut self, transforms: &[Mat4]) -> Result<()> {
        let placed = self.geometry.bounds_placed(transforms.iter().copied());
        // A transform that is not finite is named by place_instances instead; a scene without
        // vertices stays where its grid is.
        let region = if transforms.iter().all(Mat4::is_finite) && !placed.is_empty() {
            Some(self.parent.region_around(&placed, self.voxels.grid.resolution, self.region.shift)?)
        } else {
            None
        };
        self.scene.place_instances(transforms)?;
        if let Some((grid, region)) = region {
            self.voxels.grid = grid;
            self.region = region;
        }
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
                region: self.region,
            },
            _ => DynamicTraced {
                image: &self.mips.opacity_lattice.image,
                sampler: self.mips.lattice_sampler(),
                faces: OPACITY_AXES,
                opacity_only: true,
                region: self.region,
            },
        }
    }

    /// Voxels per axis of their grid's voxel size over the static structure's whole volume, of
    /// which their grid covers a region.
    pub fn volume_resolution(&self) -> u32 {
        self.voxels.grid.resolution << self.region.levels_above
    }

    /// GPU memory they hold.
    pub fn bytes(&self) -> u64 {
        self.voxels.bytes() + self.mips.bytes() + self.radiance.as_ref().map_or(0, DenseRadiance::bytes)
    }
}
