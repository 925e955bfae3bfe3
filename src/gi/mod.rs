//! The global-illumination frame: per-scene state ([`VoxelScene`]) built once, per-frame state
//! ([`FrameTargets`]), and the [`GiRenderer`] that records a deferred frame with cone-traced AO,
//! indirect diffuse and specular light into a pass list.

mod dynamic;
mod frame;
mod lighting;
mod radiance_update;
mod renderer;
mod settings;
mod voxel_scene;

pub use dynamic::DynamicVoxels;
pub use frame::{DISPLAY_FORMAT, FrameConstants, FrameTargets, LINEAR_FORMAT};
pub use lighting::{GpuLight, GpuLightView, Lighting, default_sun, light_table};
pub use renderer::{CAMERA_NEAR_FRACTION, GiRenderer, RADIANCE_REFERENCE_FRACTION, radiance_scale, view_projection};
pub use settings::{
    DEFAULT_AO_RADIUS_FRACTION, FinalTerms, LightSource, MAX_INJECTION_STRIDE, MIN_SHADOW_MAP_SIZE, Output,
    RenderSettings, SPECULAR_ROUGHNESS_CUTOFF,
};
pub use voxel_scene::{
    Averaging, BuildStats, OctreeCapacities, StructureKind, VoxelBuilders, VoxelScene, VoxelSettings, VoxelStructure,
};
