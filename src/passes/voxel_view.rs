//! The voxel view (glsl/voxel_view_*.comp): primary rays walk the cells of one level of the
//! traced structure and show the first opaque cell's radiance, so the voxels the cones see can
//! be inspected level by level. Writes the frame's output images in place of the composite.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::cone_trace::{ConePush, StandIns, TracedStructure};
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, compute_bindings, dispatch};
use crate::vk::{Buffer, Gpu, Image, PassList};

/// The voxel view's pipelines (octree, dense). Create once per device.
pub struct VoxelViewPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipelines: [vk::Pipeline; 2],
    stand_ins: StandIns,
}

impl VoxelViewPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        use vk::DescriptorType as D;
        let mut objects = PassObjects::new(gpu);
        // Binding 4 is the dynamic objects' lattice, 5 the opacity bricks of packed radiance, 6
        // the dense grid's occupancy and 7 the sky, which only the cone marches read.
        let set = objects.push_set_layout(&compute_bindings(&[
            D::UNIFORM_BUFFER,
            D::COMBINED_IMAGE_SAMPLER,
            D::STORAGE_IMAGE,
            D::STORAGE_IMAGE,
            D::COMBINED_IMAGE_SAMPLER,
            D::COMBINED_IMAGE_SAMPLER,
            D::STORAGE_IMAGE,
            D::COMBINED_IMAGE_SAMPLER,
        ]))?;
        let layout = objects.compute_layout(&[set], size_of::<ConePush>() as u32)?;
        let pipelines = [
            objects.compute(layout, shaders::VOXEL_VIEW_OCTREE_COMP)?,
            objects.compute(layout, shaders::VOXEL_VIEW_DENSE_COMP)?,
        ];
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipelines, stand_ins: StandIns::new(gpu)? })
    }

    /// Records the view of `structure` at the level and camera of `frame` (the frame constants)
    /// into the `width` x `height` output images.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        structure: TracedStructure<'_>,
        (linear, display): (&Image, &Image),
        (width, height): (u32, u32),
    ) -> Result<()> {
        let (uses, descriptors) =
            structure.bind(&[Bound::host_uniform(frame)], &[linear, display], &self.stand_ins, None);
        list.pass("voxel view", &uses, |cmd| {
            let push = ConePush::for_structure(&structure, !structure.opacity_only, false);
            let pipeline = self.pipelines[usize::from(structure.octree.is_none())];
            let groups = Groups::covering(width, height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (pipeline, self.layout), &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }
}
