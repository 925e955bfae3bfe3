//! The global-illumination frame: per-scene state ([`VoxelScene`]) built once, and the passes
//! that turn it into a deferred frame with cone-traced AO, indirect diffuse and specular light.

mod voxel_scene;

pub use voxel_scene::{
    BuildStats, OctreeCapacities, StructureKind, VoxelBuilders, VoxelScene, VoxelSettings, VoxelStructure,
};
