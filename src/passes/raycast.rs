//! Casts batches of rays through a sparse voxel octree on the GPU (`glsl/octree_raycast.comp`
//! with the shared traversal in `glsl/octree_trace.glsl`): primary rays for pictures, and the
//! rays the tests compare with the CPU reference DDA.
//!
//! The traversal keeps integer cell coordinates and a fixed node stack: it descends into the
//! child the ray is in, steps to a sibling by flipping the exit axis's index bit, and pops when
//! the bit shows the step leaves the parent. Direction components below `TRACE_MIN_DIRECTION` do
//! not move (no inf, no 0·inf), −0.0 counts as negative, and `TRACE_STEP_LIMIT` bounds every
//! trace. At an edge or corner (exit distances tied) it steps the axis whose crossed plane is the
//! coarsest octree boundary first, then the lowest axis; the reference DDA does the same, which is
//! what makes a hierarchical walk and a flat one visit the same cells.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::Result;
use crate::passes::octree::Octree;
use crate::shaders;
use crate::vk::pipeline::{
    PassObjects, allocate_sets, binding, descriptor_pool, dispatch_and_wait, write_storage_buffers,
};
use crate::vk::{Buffer, Gpu};

/// Twin of `RaycastRay` in octree_raycast.comp. Grid units: the octree spans [0, resolution]^3.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RaycastRay {
    /// Start, grid units.
    pub origin: [f32; 3],
    /// Cells of this level count as the surface (the leaf level for full detail).
    pub level: u32,
    /// Direction of travel.
    pub direction: [f32; 3],
    /// Farthest `t` that counts.
    pub max_t: f32,
}

/// Twin of `RaycastHit`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RaycastHit {
    /// Distance along the ray at which the hit cell is entered.
    pub t: f32,
    /// [`RaycastHit::MISS`] when nothing was hit.
    pub node: u32,
    /// The level of the hit cell.
    pub level: u32,
    /// Cells the trace stepped through.
    pub steps: u32,
    /// The hit cell's x at its level.
    pub cell_x: u32,
    /// The hit cell's y at its level.
    pub cell_y: u32,
    /// The hit cell's z at its level.
    pub cell_z: u32,
    /// 1 if the trace stopped at TRACE_STEP_LIMIT.
    pub exhausted: u32,
}

impl RaycastHit {
    /// `node` of a ray that hit nothing.
    pub const MISS: u32 = u32::MAX;

    /// Whether the ray hit a cell.
    pub fn is_hit(&self) -> bool {
        self.node != Self::MISS
    }

    /// The hit cell's coordinates at its level.
    pub fn cell(&self) -> [u32; 3] {
        [self.cell_x, self.cell_y, self.cell_z]
    }
}

/// Twin of `RaycastPush`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RaycastPush {
    /// Rays in the buffer.
    pub ray_count: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// Device address of the octree's child words.
    pub nodes: u64,
}

/// Casts rays through a built octree on the GPU (tests and pictures).
pub struct OctreeRaycaster {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl OctreeRaycaster {
    /// Compiles the ray-casting pipeline.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let mut objects = PassObjects::new(gpu);
        let bindings: Vec<_> = (0..2).map(|i| binding(i, vk::DescriptorType::STORAGE_BUFFER, 1, compute)).collect();
        let set_layout = objects.set_layout(&bindings)?;
        let layout = objects.compute_layout(&[set_layout], size_of::<RaycastPush>() as u32)?;
        let pipeline = objects.compute(layout, shaders::OCTREE_RAYCAST_COMP)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, set_layout, layout, pipeline })
    }

    /// Casts `rays` through `octree` (whose build has completed) and waits for the hits.
    pub fn cast(&self, octree: &Octree, rays: &[RaycastRay]) -> Result<Vec<RaycastHit>> {
        let gpu = &self.gpu;
        let device = &gpu.device;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let ray_buffer = Buffer::with_data(gpu, "raycast rays", rays, storage)?;
        let hit_bytes = (rays.len().max(1) * size_of::<RaycastHit>()) as u64;
        let hit_buffer = Buffer::new(gpu, "raycast hits", hit_bytes, storage, MemoryLocation::GpuToCpu)?;
        let pool = descriptor_pool(
            device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 }],
        )?;
        let result = (|| {
            let set = allocate_sets(device, pool, &[self.set_layout])?[0];
            let buffers = [&ray_buffer, &hit_buffer];
            write_storage_buffers(device, set, &buffers);
            let push = RaycastPush {
                ray_count: rays.len() as u32,
                leaf_level: octree.leaf_level,
                nodes: octree.node_address(),
            };
            let groups = (rays.len() as u32).div_ceil(crate::gpu_constants::OCTREE_WORKGROUP_SIZE);
            dispatch_and_wait(gpu, (self.pipeline, self.layout), &[set], bytemuck::bytes_of(&push), groups)?;
            let mut hits: Vec<RaycastHit> = hit_buffer.read()?;
            hits.truncate(rays.len());
            Ok(hits)
        })();
        // SAFETY: the submission has completed (or never started).
        unsafe { device.destroy_descriptor_pool(pool, None) };
        result
    }
}
