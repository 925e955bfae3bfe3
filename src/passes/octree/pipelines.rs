//! The build's compute pipelines and layouts.

use std::sync::Arc;

use ash::vk;

use super::types::*;
use crate::error::Result;
use crate::shaders;
use crate::vk::Gpu;
use crate::vk::pipeline::{PassObjects, binding, compute_bindings};

/// The build's compute pipelines. Create once per device.
pub struct OctreeBuilder {
    pub(super) gpu: Arc<Gpu>,
    pub(super) _objects: PassObjects,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    /// The pushed set of the octree's texel buffers (see `Octree::texel_descriptors`).
    pub(crate) texel_set_layout: vk::DescriptorSetLayout,
    pub(super) layout: vk::PipelineLayout,
    pub(super) begin: vk::Pipeline,
    pub(super) occupancy: vk::Pipeline,
    pub(super) occupancy_reduce: vk::Pipeline,
    pub(super) flag: vk::Pipeline,
    pub(super) tile_offsets: vk::Pipeline,
    pub(super) allocate: vk::Pipeline,
    pub(super) level_args: vk::Pipeline,
    pub(super) init: vk::Pipeline,
    pub(super) leaf_write: vk::Pipeline,
    pub(super) leaf_write_crowded: vk::Pipeline,
    pub(super) leaf_resolve: vk::Pipeline,
    pub(super) mip: vk::Pipeline,
}

impl OctreeBuilder {
    /// Compiles the build's pipelines.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let mut objects = PassObjects::new(gpu);
        let set_layout =
            objects.set_layout(&(0..BINDINGS).map(|i| binding(i, storage, 1, compute)).collect::<Vec<_>>())?;
        let mut pushed = [vk::DescriptorType::STORAGE_TEXEL_BUFFER; TEXEL_BINDINGS + 1];
        pushed[TEXEL_BINDINGS] = storage;
        let texel_set_layout = objects.push_set_layout(&compute_bindings(&pushed))?;
        let layout = objects.compute_layout(&[set_layout, texel_set_layout], size_of::<OctreePush>() as u32)?;
        let mut pipeline = |spirv| objects.compute(layout, spirv);
        let (begin, flag, tile_offsets, allocate, level_args) = (
            pipeline(shaders::OCTREE_BEGIN_COMP)?,
            pipeline(shaders::OCTREE_FLAG_COMP)?,
            pipeline(shaders::OCTREE_TILE_OFFSETS_COMP)?,
            pipeline(shaders::OCTREE_ALLOCATE_COMP)?,
            pipeline(shaders::OCTREE_LEVEL_ARGS_COMP)?,
        );
        let (occupancy, occupancy_reduce) =
            (pipeline(shaders::OCTREE_OCCUPANCY_COMP)?, pipeline(shaders::OCTREE_OCCUPANCY_REDUCE_COMP)?);
        let (init, leaf_write, leaf_resolve, mip) = (
            pipeline(shaders::OCTREE_INIT_COMP)?,
            pipeline(shaders::OCTREE_LEAF_WRITE_COMP)?,
            pipeline(shaders::OCTREE_LEAF_RESOLVE_COMP)?,
            pipeline(shaders::OCTREE_MIP_COMP)?,
        );
        let leaf_write_crowded = pipeline(shaders::OCTREE_LEAF_WRITE_CROWDED_COMP)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            set_layout,
            texel_set_layout,
            layout,
            begin,
            occupancy,
            occupancy_reduce,
            flag,
            tile_offsets,
            allocate,
            level_args,
            init,
            leaf_write,
            leaf_write_crowded,
            leaf_resolve,
            mip,
        })
    }
}
