//! CPU ground truth for the GPU passes: the exact voxelizer and octree, and a ray-traced
//! reference renderer with the image metrics that compare a GPU frame against it.

mod dda;
mod metrics;
mod octree;
mod ray_scene;
mod render;
mod tri_box;
mod voxelizer;

pub use dda::{dda_first_hit, downsample};
pub use metrics::{Display, ImageError, compare, magma_picture};
pub use octree::{colour_means, octree_levels};
pub use ray_scene::{RAY_OFFSET_FRACTION, RayScene, Surface};
pub use render::{
    MAX_PATH_REFLECTIONS, ROULETTE_START, ReferenceBounces, ReferenceImage, ReferenceNoise, ReferenceOutput,
    ReferenceSettings, primary_ray, render, render_with_noise,
};
pub use tri_box::{TIE_EPSILON, triangle_voxel_margin};
pub use voxelizer::{ReferenceVoxels, voxel_margin, voxelize};
