//! Per-scene GPU state: the uploaded scene and its voxel structure (a dense grid with its
//! pyramid, or the sparse octree with its bricks), built once and read by every frame.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::gi::dynamic::DynamicVoxels;
use crate::gpu_constants::{OPACITY_AXES, OPACITY_FACES};
use crate::grid::Grid;
use crate::passes::bricks::{BrickBuilder, BrickImages, BrickPool};
use crate::passes::cone_trace::TracedStructure;
use crate::passes::dense_mips::{DenseMipBuilder, DenseMips, GridEdge};
use crate::passes::octree::{Octree, OctreeBuilder};
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelOutput, VoxelPath, VoxelizeStats, Voxelizer};
use crate::scene::{Aabb, GpuScene, Light, Scene};
use crate::vk::{Gpu, PassList, PassTiming, Profiler, record_and_wait};

/// Which voxel structure the frame traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "tools", derive(clap::ValueEnum))]
pub enum StructureKind {
    /// Images over the whole grid and their mip pyramid.
    Dense,
    /// The sparse voxel octree with its brick pool, built on the GPU from a voxel-fragment list
    /// (power-of-two resolutions).
    #[default]
    Octree,
}

/// Starting capacities of the octree build; `None` picks an estimate from the grid or the
/// fragment count. Whatever is too small is detected on the GPU and grown to the exact need.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OctreeCapacities {
    /// Voxel fragments the voxelizer may write.
    pub fragments: Option<u32>,
    /// Node tiles (8 children each) the octree may allocate.
    pub tiles: Option<u32>,
    /// Leaves whose values the build accumulates.
    pub leaves: Option<u32>,
}

/// How the dense grid averages each voxel's attributes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Averaging {
    /// Exact sums of the quantized values and a count (40 bytes per voxel with all attributes).
    #[default]
    ExactSums,
    /// A packed RGBA8 compare-and-swap running mean per attribute, count in alpha (4 bytes per
    /// attribute); see `VoxelOutput::DenseRunningMean`. The octree ignores it.
    RunningMean,
}

/// How a scene is voxelized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelSettings {
    /// Voxels along each axis of the cubic grid fitted around the scene (a power of two).
    pub resolution: u32,
    /// Dense images with a pyramid, or the sparse octree with bricks.
    pub structure: StructureKind,
    /// Conservative (26-separating) or thin (6-separating) coverage.
    pub mode: VoxelMode,
    /// Keep averaged normals (octree normal bricks, dense normal sums): the GI frame does not
    /// read them.
    pub normals: bool,
    /// How a dense grid averages attributes (the octree always sums exactly).
    pub averaging: Averaging,
    /// Starting capacities of the octree build (grown on the GPU's count when too small).
    pub capacities: OctreeCapacities,
    /// Voxels per axis of a dynamic objects' grid over the whole volume (a power of two no finer
    /// than `resolution`), of which their own grid covers the region around them; `None`:
    /// `resolution`. Each halving takes an eighth of the memory and of the per-move cost, and
    /// the cones see the objects that much coarser.
    pub dynamic_resolution: Option<u32>,
    /// How triangles reach the voxels: the geometry-shader path or the triangle-parallel
    /// compute path (the same voxels either way).
    pub voxelizer: VoxelPath,
    /// Fill the octree's albedo (and, for scenes that emit, emission) bricks, for a caller
    /// that samples them (the octree's [`crate::passes::sampling::VoxelSampler`]); the GI frame
    /// reads only the directional opacity and radiance bricks.
    pub attribute_bricks: bool,
    /// Keep the octree's build scratch (the fragment list, node values and opacity, leaf
    /// accumulators, occupancy bitmaps; see [`Octree::release_scratch`]) after the build, for a caller that records
    /// [`VoxelScene::record_build`] again. Without it the scratch is given back once the bricks
    /// are filled: frames never read it. [`VoxelScene::rebuild`] works either way.
    pub keep_build_scratch: bool,
    /// Keep each octree leaf's mean albedo and normal after the build (8 bytes a leaf; the
    /// leaves then accumulate both), which light bounced between the voxels needs
    /// ([`crate::gi::RenderSettings::bounces`] above 1). The dense grid has no bounces.
    pub leaf_surfaces: bool,
}

impl Default for VoxelSettings {
    fn default() -> Self {
        Self {
            resolution: 128,
            structure: StructureKind::Octree,
            mode: VoxelMode::Conservative,
            normals: false,
            averaging: Averaging::ExactSums,
            capacities: OctreeCapacities::default(),
            dynamic_resolution: None,
            voxelizer: VoxelPath::default(),
            attribute_bricks: false,
            keep_build_scratch: false,
            leaf_surfaces: false,
        }
    }
}

/// The pipelines that build voxel structures. Create once per device.
pub struct VoxelBuilders {
    /// The rasterizer voxelization pipeline.
    pub voxelizer: Voxelizer,
    /// The octree's indirect-dispatch build passes.
    pub octree: OctreeBuilder,
    /// The brick pool fill.
    pub bricks: BrickBuilder,
    /// The dense grid's mip pyramid and directional opacity.
    pub dense_mips: DenseMipBuilder,
}

impl VoxelBuilders {
    /// Compiles every build pipeline from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let octree = OctreeBuilder::new(gpu)?;
        Ok(Self {
            voxelizer: Voxelizer::new(gpu)?,
            bricks: BrickBuilder::new(gpu, &octree)?,
            octree,
            dense_mips: DenseMipBuilder::new(gpu)?,
        })
    }
}

/// A built voxel structure.
// One per scene, moved rarely: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum VoxelStructure {
    /// Dense occupancy and attribute images with their pyramid.
    Dense {
        /// The voxelized grid.
        voxels: VoxelGrid,
        /// Its mip pyramid and directional opacity.
        mips: DenseMips,
    },
    /// The sparse voxel octree with its brick pool.
    Octree {
        /// The voxel-fragment list the octree was built from.
        voxels: VoxelGrid,
        /// The node pool.
        octree: Octree,
        /// Filtered values in 3³ bricks for hardware trilinear lookups.
        bricks: BrickPool,
    },
}

/// What building the structure took.
#[derive(Clone, Debug, Default)]
pub struct BuildStats {
    /// Voxel fragments produced (octree); 0 for the dense grid.
    pub fragment_count: u32,
    /// The capacities the final build ran with (what fitted).
    pub fragment_capacity: u32,
    /// See `fragment_capacity`.
    pub tile_capacity: u32,
    /// See `fragment_capacity`.
    pub leaf_capacity: u32,
    /// Builds repeated because a capacity was too small.
    pub regrowths: u32,
    /// The voxelizer's counters of rare events (dropped triangles, saturated counts, …).
    pub voxelize: VoxelizeStats,
    /// Per-pass GPU times of the final build.
    pub timings: Vec<PassTiming>,
}

/// The static structure of one scene: the uploaded scene, its voxel structure and its dynamic
/// objects' voxels, built once. A frame only reads it; what the lights make of it (maps,
/// radiance) is a [`crate::gi::SceneLighting`].
pub struct VoxelScene {
    /// The scene's geometry, materials and textures on the GPU.
    pub scene: GpuScene,
    /// The cubic voxel grid fitted around the scene.
    pub grid: Grid,
    /// The built structure the cones trace.
    pub structure: VoxelStructure,
    /// What the build took.
    pub stats: BuildStats,
    /// The scene's own lights.
    pub lights: Vec<Light>,
    /// The scene's bounds, and with dynamic objects those given for where they go: what the
    /// camera's depth range and the light views hold.
    pub bounds: Aabb,
    /// The objects that move, voxelized apart after every move (see [`VoxelScene::build_with_dynamic`]).
    pub dynamic: Option<DynamicVoxels>,
    /// The path [`VoxelScene::record_build`] voxelizes through.
    pub voxelizer: VoxelPath,
    /// See [`VoxelSettings::keep_build_scratch`].
    keep_build_scratch: bool,
}

impl VoxelScene {
    /// Uploads `scene`, fits the grid around it and builds the structure, growing the fragment
    /// list (to the exact count the GPU reports) and the node pool (at least doubling) until the
    /// build fits. Blocks until the GPU is done: a load-time step, like a texture upload.
    pub fn build(gpu: &Arc<Gpu>, builders: &VoxelBuilders, scene: &Scene, settings: &VoxelSettings) -> Result<Self> {
        let grid = Grid::fit(&scene.bounds(), settings.resolution)?;
        Self::build_in(gpu, builders, scene, grid, settings)
    }

    /// Builds the static structure of `fixed` and readies `moving` (the dynamic objects, see
    /// [`Scene::split_dynamic`]) to be voxelized apart every time they move
    /// ([`DynamicVoxels::place`]), over a grid fitted around `bounds` (which should hold
    /// everywhere they go). Their own grid is a region of it that follows them, wide enough for
    /// objects `moving_width` wide along any axis ([`Scene::placed_width`] of their animation, or
    /// at rest where they are moved rigidly; a placement wider is refused). Frames then trace
    /// both; the static structure is never rebuilt.
    pub fn build_with_dynamic(
        gpu: &Arc<Gpu>,
        builders: &VoxelBuilders,
        fixed: &Scene,
        moving: &Scene,
        bounds: &Aabb,
        moving_width: f32,
        settings: &VoxelSettings,
    ) -> Result<Self> {
        let grid = Grid::fit(bounds, settings.resolution)?;
        let dynamic_resolution = settings.dynamic_resolution.unwrap_or(grid.resolution);
        if !dynamic_resolution.is_power_of_two() || dynamic_resolution > grid.resolution {
            return Err(Error::InvalidArgument(format!(
                "the dynamic objects' resolution {dynamic_resolution} must be a power of two no finer than the grid's {}",
                grid.resolution
            )));
        }
        let shift = (grid.resolution / dynamic_resolution).trailing_zeros();
        let region_resolution = grid.region_resolution(f64::from(moving_width), shift)?;
        // Centred on them where they rest, and refused before the static build where they do
        // not fit there.
        let region = if moving.instances.is_empty() {
            None
        } else {
            Some(grid.region_around(&moving.bounds(), region_resolution, shift)?)
        };
        let mut voxel_scene = Self::build_in(gpu, builders, fixed, grid, settings)?;
        voxel_scene.bounds.include(bounds);
        if let Some(region) = region {
            voxel_scene.dynamic = Some(DynamicVoxels::new(gpu, moving, grid, region, settings.mode)?);
        }
        Ok(voxel_scene)
    }

    /// Like [`VoxelScene::build`], into a given grid.
    pub fn build_in(
        gpu: &Arc<Gpu>,
        builders: &VoxelBuilders,
        scene: &Scene,
        grid: Grid,
        settings: &VoxelSettings,
    ) -> Result<Self> {
        if !grid.resolution.is_power_of_two() {
            return Err(Error::InvalidArgument(format!(
                "the voxel structures need a power-of-two grid resolution, not {}",
                grid.resolution
            )));
        }
        let gpu_scene = GpuScene::upload(gpu, scene)?;
        let emission = gpu_scene.max_emission > 0.0;
        let mut profiler = Profiler::new(gpu)?;
        match settings.structure {
            StructureKind::Dense => {
                let attributes = Attributes { albedo: true, normal: settings.normals, emission };
                let output = match settings.averaging {
                    Averaging::ExactSums => VoxelOutput::Dense,
                    Averaging::RunningMean => VoxelOutput::DenseRunningMean,
                };
                let voxels = VoxelGrid::with_output(
                    gpu,
                    &builders.voxelizer,
                    &gpu_scene,
                    grid,
                    settings.mode,
                    attributes,
                    output,
                )?;
                let mips = DenseMips::new(gpu, &builders.dense_mips, &voxels, GridEdge::SceneBounds)?;
                let mut voxel_scene =
                    Self::new(gpu_scene, scene, grid, VoxelStructure::Dense { voxels, mips }, BuildStats::default());
                voxel_scene.voxelizer = settings.voxelizer;
                voxel_scene.rebuild(gpu, builders, &mut profiler)?;
                Ok(voxel_scene)
            }
            StructureKind::Octree => Self::build_octree(gpu, builders, gpu_scene, scene, grid, settings, &mut profiler),
        }
    }

    fn new(gpu_scene: GpuScene, scene: &Scene, grid: Grid, structure: VoxelStructure, stats: BuildStats) -> Self {
        Self {
            scene: gpu_scene,
            grid,
            structure,
            stats,
            lights: scene.lights.clone(),
            bounds: scene.bounds(),
            dynamic: None,
            voxelizer: VoxelPath::default(),
            keep_build_scratch: true,
        }
    }

    fn build_octree(
        gpu: &Arc<Gpu>,
        builders: &VoxelBuilders,
        gpu_scene: GpuScene,
        scene: &Scene,
        grid: Grid,
        settings: &VoxelSettings,
        profiler: &mut Profiler,
    ) -> Result<Self> {
        let n = grid.resolution;
        let mut stats = BuildStats::default();
        // Albedo and normals are averaged only for the bricks that hold them; emission always
        // (where the scene emits), since every radiance update adds it.
        let octree_attributes = Attributes {
            albedo: settings.attribute_bricks || settings.leaf_surfaces,
            normal: settings.normals || settings.leaf_surfaces,
            emission: true,
        };
        // A surface covers on the order of a few n^2 voxels; the GPU count corrects the guess.
        let mut capacity =
            settings.capacities.fragments.unwrap_or_else(|| 4u32.saturating_mul(n).saturating_mul(n)).max(1);
        let (voxels, produced) = loop {
            let voxels = VoxelGrid::with_output(
                gpu,
                &builders.voxelizer,
                &gpu_scene,
                grid,
                settings.mode,
                octree_attributes,
                VoxelOutput::FragmentList { capacity },
            )?;
            record_and_wait(gpu, profiler, |list| {
                builders.voxelizer.record_path(list, &gpu_scene, &voxels, settings.voxelizer)
            })?;
            let produced = voxels.read_stats()?.fragment_count;
            if produced <= capacity {
                break (voxels, produced);
            }
            capacity = produced;
            stats.regrowths += 1;
        };
        stats.fragment_count = produced;
        stats.fragment_capacity = capacity;

        let fragments = stats.fragment_count;
        // Guesses and geometric growth stay within the nodes one buffer holds, so only a real
        // need beyond it is refused (naming the limit).
        let max_tiles = u32::try_from(Octree::max_nodes(gpu).saturating_sub(1) / 8).unwrap_or(u32::MAX);
        let mut tiles = settings.capacities.tiles.unwrap_or((fragments / 4 + 64).min(max_tiles)).max(1);
        // Leaves are the 8 children of each subdivided node one level up: about 2-3 per
        // fragment's voxel on a surface; the GPU's leaf count corrects the guess.
        let mut leaves = settings.capacities.leaves.unwrap_or(fragments.saturating_mul(2).max(8));
        let (octree, state) = loop {
            let octree = Octree::new(gpu, &builders.octree, &voxels, (tiles, leaves), settings.leaf_surfaces)?;
            record_and_wait(gpu, profiler, |list| builders.octree.record(list, &octree, &voxels))?;
            let state = octree.read_state()?;
            let needed_leaves = state.levels[octree.leaf_level as usize].node_count;
            if state.tile_count <= tiles && needed_leaves <= leaves {
                break (octree, state);
            }
            // The GPU counts only the requests of nodes it could create, so levels below the
            // first refusal are still unknown: grow at least geometrically to bound the retries.
            if state.tile_count > tiles {
                tiles = state.tile_count.max(tiles.saturating_mul(2).min(max_tiles));
            }
            leaves = leaves.max(needed_leaves);
            stats.regrowths += 1;
        };
        stats.tile_capacity = tiles;
        stats.leaf_capacity = leaves;
        // Every node above the leaf level owns a brick, and those nodes are numbered first.
        let interior_nodes = state.levels[octree.leaf_level as usize].first_node;
        let images = BrickImages {
            albedo: settings.attribute_bricks,
            normal: settings.normals,
            emission: settings.attribute_bricks && gpu_scene.max_emission > 0.0,
        };
        let bricks = BrickPool::new(gpu, &builders.bricks, interior_nodes, images)?;
        let mut voxel_scene =
            Self::new(gpu_scene, scene, grid, VoxelStructure::Octree { voxels, octree, bricks }, stats);
        voxel_scene.voxelizer = settings.voxelizer;
        voxel_scene.keep_build_scratch = settings.keep_build_scratch;
        voxel_scene.rebuild(gpu, builders, profiler)?;
        Ok(voxel_scene)
    }

    /// Runs the whole build once more (it fits now) and keeps its statistics and timings. The
    /// octree's build scratch is allocated for it and given back after it unless the settings
    /// keep it.
    pub fn rebuild(&mut self, gpu: &Gpu, builders: &VoxelBuilders, profiler: &mut Profiler) -> Result<()> {
        self.restore_build_scratch()?;
        record_and_wait(gpu, profiler, |list| self.record_build(list, builders))?;
        self.stats.timings = profiler.read()?;
        self.stats.voxelize = self.voxels().read_stats()?;
        if !self.keep_build_scratch {
            self.release_build_scratch()?;
        }
        Ok(())
    }

    /// Records the static build into `list`: voxelization, then the octree and its bricks or the
    /// dense pyramid. The capacities must already fit (see [`VoxelScene::build`]), and an
    /// octree's build scratch must be held ([`VoxelSettings::keep_build_scratch`],
    /// [`VoxelScene::restore_build_scratch`]).
    pub fn record_build(&self, list: &mut PassList<'_>, builders: &VoxelBuilders) -> Result<()> {
        if let VoxelStructure::Octree { octree, voxels, .. } = &self.structure
            && !(octree.has_scratch() && voxels.fragment_buffer().is_some())
        {
            return Err(Error::InvalidArgument(
                "recording the octree build needs its build scratch, which was given back after the build: \
                 set VoxelSettings::keep_build_scratch or call VoxelScene::restore_build_scratch first"
                    .into(),
            ));
        }
        builders.voxelizer.record_path(list, &self.scene, self.voxels(), self.voxelizer)?;
        match &self.structure {
            VoxelStructure::Dense { voxels, mips } => builders.dense_mips.record(list, mips, voxels),
            VoxelStructure::Octree { voxels, octree, bricks } => {
                builders.octree.record(list, octree, voxels)?;
                builders.bricks.record(list, octree, bricks)
            }
        }
    }

    /// Gives back the octree's build scratch, the fragment list it was built from and the hybrid
    /// voxelizer's triangle lists (see [`Octree::release_scratch`],
    /// [`VoxelGrid::release_fragments`], [`VoxelGrid::release_split`]); the dense grid has none.
    /// The caller must not have a build that uses them in flight.
    pub fn release_build_scratch(&mut self) -> Result<()> {
        if let VoxelStructure::Octree { voxels, octree, .. } = &mut self.structure {
            octree.release_scratch();
            voxels.release_fragments()?;
            voxels.release_split();
        }
        Ok(())
    }

    /// Allocates the octree's build scratch and fragment list again, so that
    /// [`VoxelScene::record_build`] can be recorded (a no-op while they are held, and for the
    /// dense grid).
    pub fn restore_build_scratch(&mut self) -> Result<()> {
        match &mut self.structure {
            VoxelStructure::Octree { voxels, octree, .. } => {
                voxels.restore_fragments()?;
                octree.restore_scratch()
            }
            VoxelStructure::Dense { .. } => Ok(()),
        }
    }

    /// GPU memory that only builds use: the octree's scratch, fragment list and the hybrid
    /// voxelizer's triangle lists while held (0 for the dense grid, and once given back).
    pub fn build_scratch_bytes(&self) -> u64 {
        match &self.structure {
            VoxelStructure::Octree { voxels, octree, .. } => {
                octree.scratch_bytes()
                    + voxels.fragment_buffer().map_or(0, |fragments| fragments.size)
                    + voxels.split_bytes()
            }
            VoxelStructure::Dense { .. } => 0,
        }
    }

    /// The voxelization the structure was built from.
    pub fn voxels(&self) -> &VoxelGrid {
        match &self.structure {
            VoxelStructure::Dense { voxels, .. } | VoxelStructure::Octree { voxels, .. } => voxels,
        }
    }

    /// Which kind of structure this is.
    pub fn kind(&self) -> StructureKind {
        match self.structure {
            VoxelStructure::Dense { .. } => StructureKind::Dense,
            VoxelStructure::Octree { .. } => StructureKind::Octree,
        }
    }

    /// log2 of the grid resolution: the finest level (the root is level 0).
    pub fn leaf_level(&self) -> u32 {
        self.grid.resolution.trailing_zeros()
    }

    /// Whether any material emits light.
    pub fn emits(&self) -> bool {
        self.scene.max_emission > 0.0
    }

    /// GPU memory of the structure: voxel images or fragment list, the hybrid voxelizer's
    /// triangle lists, nodes, bricks, pyramid, build scratch while held, and the dynamic
    /// objects' voxels.
    pub fn bytes(&self) -> u64 {
        self.dynamic.as_ref().map_or(0, DynamicVoxels::bytes)
            + match &self.structure {
                VoxelStructure::Dense { voxels, mips } => voxels.bytes() + voxels.split_bytes() + mips.bytes(),
                VoxelStructure::Octree { voxels, octree, bricks } => {
                    voxels.bytes() + octree.bytes() + bricks.bytes() + self.build_scratch_bytes()
                }
            }
    }

    /// The static structure's directional opacity, for AO without radiance: the octree's
    /// opacity bricks, or the dense opacity lattice.
    pub fn opacity(&self) -> TracedStructure<'_> {
        match &self.structure {
            VoxelStructure::Dense { voxels, mips } => TracedStructure {
                image: &mips.opacity_lattice.image,
                sampler: mips.lattice_sampler(),
                faces: OPACITY_AXES,
                opacity_only: true,
                octree: None,
                dynamic: None,
                packed_opacity: None,
                occupancy: voxels.occupancy_image(),
            },
            VoxelStructure::Octree { octree, bricks, .. } => TracedStructure {
                image: &bricks.opacity,
                sampler: bricks.sampler(),
                faces: OPACITY_FACES,
                opacity_only: true,
                octree: Some(octree),
                dynamic: None,
                packed_opacity: None,
                occupancy: None,
            },
        }
    }
}
