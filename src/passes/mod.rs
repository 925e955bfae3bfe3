//! One module per GPU pass; the larger ones (voxelize, octree, radiance) are folders of a few
//! files by concern: their types, storage, recording and readback.

pub mod bounce;
pub mod bricks;
pub mod composite;
pub mod cone_trace;
pub mod dense_mips;
pub mod diffuse_filter;
pub mod direct_light;
pub mod display;
pub mod exposure;
pub mod gbuffer;
pub mod inject;
pub mod light_view;
pub mod octree;
pub mod radiance;
pub mod radiance_push;
pub mod raycast;
pub mod sampling;
pub mod sky;
pub mod temporal;
pub mod triangle_split;
pub mod voxel_view;
pub mod voxelize;
