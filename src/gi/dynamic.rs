//! Dynamic objects: instances that move (named by the caller, or driven by a glTF node
//! animation), voxelized again after every move while the static structure is never rebuilt.
//!
//! ```ignore
//! let animation = &scene.animations[0];
//! let (fixed, moving) = scene.split_dynamic(&["door".into()], Some(animation))?;
//! let mut bounds = fixed.bounds();
//! bounds.include(&moving.swept_bounds(Some(animation), 64));
//! let width = moving.placed_width(Some(animation), 64);
//! let mut voxel_scene = VoxelScene::build_with_dynamic(&gpu, &builders, &fixed, &moving, &bounds, width, &settings)?;
//! // every frame the objects moved:
//! if let Some(dynamic) = voxel_scene.dynamic.as_mut() {
//!     dynamic.pose(Some(animation), time)?; // or place(&transforms) to move them rigidly
//! }
//! renderer.record_frame(&mut list, &voxel_scene, &mut lighting, &mut frame, &camera, &render_settings)?;
//! ```
//!
//! **Their grid is as wide as they are and follows them.** The objects' width
//! ([`crate::scene::Scene::placed_width`]: the diameter of the sphere around their bounds' centre
//! that holds them, the largest over their animation's sampled poses, so no rigid turn makes them
//! wider along an axis) gives the smallest power-of-two cube of their voxels that holds it with 2
//! voxels free each side and one for rounding ([`Grid::region_resolution`]). Every
//! [`DynamicVoxels::place`] centres the cube on the placed objects, on the static grid's lattice
//! and inside it ([`Grid::region_around`]); a placement that does not fit is refused, naming both
//! boxes. The objects may have coarser voxels of their own
//! ([`crate::gi::VoxelSettings::dynamic_resolution`]); the cones look them up at the same
//! physical level, clamped to the coarser grid's finest.
//!
//! **Objects that deform** (skinned meshes, and meshes whose morph weights the animation
//! drives: [`Scene::split_dynamic`] counts them in) are posed on the host by
//! [`DynamicVoxels::pose`], with the same skinning and blending as [`Scene::posed`]; the frame
//! that re-voxelizes them first copies the new vertices from a host-written buffer of its own
//! ([`crate::gi::FrameTargets`], so frames in flight never share it) into their vertex buffer,
//! which every pass that draws them declares as vertex input, so the copy is ordered before
//! them. Host skinning keeps one pose for the voxels, the G-buffer, the light views and the
//! region's bounds; it costs a copy of the objects' vertices per move (32 bytes each), sized
//! for characters and props, not crowds.
//!
//! The region keeps its own dense grid, opacity lattice and radiance. Every cone and voxel-view
//! lookup composites the two structures (`glsl/traced.glsl`: static in front,
//! c = c_s + (1 − a_s) c_d, a = 1 − (1 − a_s)(1 − a_d)); a cone wider than the whole region sees
//! its root spread over the wider cell (8^−k of it, k levels above the root).
//!
//! **A move renders again only the light views that see it**:
//! [`crate::gi::Lighting`] notes the region where the maps last saw the objects and where they
//! are now, and the light-view pass draws only those views, and of them only the texels that see
//! either region. **And injects again only what those views changed** (octree, sums kept per
//! view, see [`crate::passes::inject`]): before drawing, that part's old contributions are taken
//! out of the view's sums (the same texels injected negated, which cancels exactly), and after it
//! the new ones are added; a view whose part is half of what it injects or more is cleared and
//! injected whole instead. Both passes grow a box of the leaves they reached, and the filter
//! recomputes only the nodes that box reaches ([`crate::passes::radiance`]). Each view's maps
//! carry a revision, and each set the revision it was injected from, so a view drawn while no
//! radiance was needed is injected whole at the next update. The cost is memory: 32 bytes per
//! occupied-leaf slot and view instead of 16 per slot. The dense grid keeps one float set (its
//! sums are per voxel of the volume).

use std::sync::Arc;

use glam::Mat4;

use crate::error::Result;
use crate::gpu_constants::OPACITY_AXES;
use crate::grid::{Grid, Region};
use crate::passes::cone_trace::DynamicTraced;
use crate::passes::dense_mips::{DenseMipBuilder, DenseMips, GridEdge};
use crate::passes::radiance::{DenseRadiance, RadianceTarget};
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelOutput, Voxelizer};
use crate::scene::{Animation, GpuScene, Scene};
use crate::vk::{Buffer, Gpu, PassList};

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
    /// Counts their placements: a frame rebuilds their voxels when it differs from the one
    /// the voxels were last rebuilt for.
    placement: u64,
    /// Where their grid lies in the static one.
    pub(crate) region: Region,
    /// The static structure's grid, in which their region moves.
    parent: Grid,
    /// Their meshes, instances, nodes, skins and morphs (no materials or textures), for the
    /// bounds of a placement ([`Scene::bounds_placed`]) and the poses of
    /// [`DynamicVoxels::pose`]; the meshes as last deformed.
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
        let mips = DenseMips::new(gpu, &pyramid, &voxels, GridEdge::Open)?;
        let geometry = Scene {
            meshes: scene.meshes.clone(),
            instances: scene.instances.clone(),
            nodes: scene.nodes.clone(),
            skins: scene.skins.clone(),
            morphs: scene.morphs.clone(),
            ..Default::default()
        };
        Ok(Self { voxelizer, pyramid, scene: gpu_scene, voxels, mips, placement: 1, region, parent, geometry })
    }

    /// Places the objects' instances at `transforms` (one per instance of the dynamic scene)
    /// and centres their grid on them; the next frame re-voxelizes them and re-injects light. A
    /// placement wider than the grid they were built for (or outside the static grid) is
    /// refused, naming both boxes.
    pub fn place(&mut self, transforms: &[Mat4]) -> Result<()> {
        let region = self.placed_region(&self.geometry, transforms)?;
        self.scene.place_instances(transforms)?;
        self.moved_to(region);
        Ok(())
    }

    /// Poses the objects at `time` seconds into `animation` (looped; at rest without one): their
    /// instances where it puts their nodes, as [`DynamicVoxels::place`] does, and, for objects
    /// that deform (skinned meshes, morph weights it drives), their vertices where
    /// [`Scene::posed`] puts them, which the next frame copies to the GPU before it
    /// re-voxelizes them. A pose refused (one that does not fit their grid, as `place` refuses
    /// it, or whose positions are not finite) leaves the objects as they were.
    pub fn pose(&mut self, animation: Option<&Animation>, time: f32) -> Result<()> {
        if !self.geometry.deforms() {
            return self.place(&self.geometry.pose(animation, time));
        }
        let posed = self.geometry.posed(animation, time);
        let transforms: Vec<Mat4> = posed.instances.iter().map(|instance| instance.transform).collect();
        if let Some(bad) = transforms.iter().position(|t| !t.is_finite()) {
            return Err(crate::Error::InvalidArgument(format!("instance {bad}'s posed transform is not finite")));
        }
        let region = self.placed_region(&posed, &transforms)?;
        self.scene.deform(&posed.meshes)?;
        self.scene.place_instances(&transforms)?;
        self.geometry.meshes = posed.meshes;
        self.moved_to(region);
        Ok(())
    }

    /// Where their grid goes with `geometry`'s instances at `transforms` (`None`: it stays,
    /// for a scene without vertices, or transforms that are not finite, which
    /// `GpuScene::place_instances` then names); refused where it does not fit.
    fn placed_region(&self, geometry: &Scene, transforms: &[Mat4]) -> Result<Option<(Grid, Region)>> {
        let placed = geometry.bounds_placed(transforms.iter().copied());
        if !transforms.iter().all(Mat4::is_finite) || placed.is_empty() {
            return Ok(None);
        }
        self.parent.region_around(&placed, self.voxels.grid.resolution, self.region.shift).map(Some)
    }

    /// Takes the placement that `region` (from `placed_region`) came from: the next frame
    /// re-voxelizes them there.
    fn moved_to(&mut self, region: Option<(Grid, Region)>) {
        if let Some((grid, region)) = region {
            self.voxels.grid = grid;
            self.region = region;
        }
        self.placement += 1;
    }

    /// Records their voxelization and opacity lattice, named "dynamic: …", after copying
    /// `deformed` (the frame's copy of [`GpuScene::deformed_vertices`], where they deform) into
    /// their vertex buffer.
    pub(crate) fn record_voxels(&self, list: &mut PassList<'_>, deformed: Option<&Buffer>) -> Result<()> {
        list.set_prefix(Some("dynamic"));
        let recorded = deformed
            .map_or(Ok(()), |staging| self.scene.record_vertex_upload(list, staging))
            .and_then(|()| self.voxelizer.record(list, &self.scene, &self.voxels))
            .and_then(|()| self.pyramid.record(list, &self.mips, &self.voxels));
        list.set_prefix(None);
        recorded
    }

    /// Which placement they are at: a new number after every [`DynamicVoxels::place`].
    pub fn placement(&self) -> u64 {
        self.placement
    }

    /// `radiance` (theirs, of a [`crate::gi::SceneLighting`]) as a target of injection and
    /// filtering.
    pub(crate) fn radiance_target<'a>(&'a self, radiance: &'a DenseRadiance) -> RadianceTarget<'a> {
        RadianceTarget::Dense { voxels: &self.voxels, radiance }
    }

    /// What the cones sample of them: `radiance` when `gather`, else opacity.
    pub(crate) fn traced<'a>(&'a self, radiance: Option<&'a DenseRadiance>, gather: bool) -> DynamicTraced<'a> {
        match (radiance, gather) {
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

    /// GPU memory their voxels hold (their radiance is the scene lighting's).
    pub fn bytes(&self) -> u64 {
        self.voxels.bytes() + self.mips.bytes()
    }
}
