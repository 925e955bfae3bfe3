//! The hybrid voxelizer's split (glsl/triangle_split.comp): for every draw, a GPU pass sorts the
//! triangles by their projected size, voxelizes the small ones itself and compacts the others
//! into lists: the large ones' indices for an indirect draw through the geometry-shader path,
//! the mid-sized (shared) ones' positions for an indirect dispatch of [`SHARED_LANES`] compute
//! invocations each. No path then touches another's triangle, and the counts never return to
//! the host.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{Error, Result};
use crate::gpu_constants::{SHARED_LANES, VOXELIZE_GROUP_SIZE};
use crate::scene::{DrawCommand, GpuScene};
use crate::vk::{Buffer, Gpu};

/// One unit of the split: the indirect draw of its large triangles, the indirect dispatch of
/// its shared ones, and the lists they read. Twin of `SplitUnit` in glsl/voxelize_common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SplitUnit {
    /// `VkDrawIndexedIndirectCommand::indexCount`: three per large triangle (grown on the GPU).
    pub large_index_count: u32,
    /// Always 1.
    pub instance_count: u32,
    /// Where the unit's slice of the large list starts, in indices.
    pub large_first_index: u32,
    /// The draw's vertex offset.
    pub vertex_offset: i32,
    /// Always 0.
    pub first_instance: u32,
    /// `VkDispatchIndirectCommand::x`: workgroups of shared triangles, [`SHARED_LANES`]
    /// invocations each (grown on the GPU).
    pub shared_groups: u32,
    /// Always 1.
    pub shared_groups_y: u32,
    /// Always 1.
    pub shared_groups_z: u32,
    /// Small triangles, voxelized by the split itself (grown on the GPU).
    pub small_count: u32,
    /// Shared triangles listed (grown on the GPU).
    pub shared_count: u32,
    /// Device address of the unit's slice of the shared list: each triangle's first index.
    pub shared_triangles: u64,
    /// Device address of the whole large list.
    pub large_indices: u64,
}

/// How the last voxelization split the scene's triangles (degenerate ones go no way).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SplitCounts {
    /// Triangles wider than the split, rasterised.
    pub large: u64,
    /// Triangles wider than the shared side but not the split, computed by [`SHARED_LANES`]
    /// invocations each.
    pub shared: u64,
    /// The others, computed by one invocation each in the split pass.
    pub small: u64,
}

/// Byte offset of a unit's dispatch command within its [`SplitUnit`].
const DISPATCH_OFFSET: u64 = std::mem::offset_of!(SplitUnit, shared_groups) as u64;

/// `vkCmdUpdateBuffer` copies at most this many bytes per call.
const MAX_UPDATE_BYTES: usize = 65_536;

/// A draw, or a slice of one: the triangles one split dispatch and one shared-triangle dispatch
/// can cover, since a dispatch has at most `maxComputeWorkGroupCount` workgroups per axis.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unit {
    /// Index into the scene's draws.
    pub draw: usize,
    /// The unit's first index in the scene's index buffer.
    pub first_index: u32,
    /// Its triangles.
    pub triangles: u32,
    /// Where its slices of the lists start, in triangles.
    first_triangle: u32,
}

/// The units of `draws`: each draw's triangles in slices of as many as one dispatch covers,
/// numbered consecutively over the scene (draws without triangles have none).
pub(crate) fn dispatch_units(gpu: &Gpu, draws: &[DrawCommand]) -> Result<Vec<Unit>> {
    // Every triangle of a unit may be shared, taking SHARED_LANES invocations.
    let per_unit =
        gpu.properties.limits.max_compute_work_group_count[0].saturating_mul(VOXELIZE_GROUP_SIZE / SHARED_LANES);
    let mut units = Vec::new();
    let mut first_triangle = 0u32;
    for (draw_index, draw) in draws.iter().enumerate() {
        let triangles = draw.index_count / 3;
        for first in (0..triangles).step_by(per_unit as usize) {
            let count = (triangles - first).min(per_unit);
            units.push(Unit {
                draw: draw_index,
                first_index: draw.first_index + 3 * first,
                triangles: count,
                first_triangle,
            });
            first_triangle = first_triangle
                .checked_add(count)
                .ok_or_else(|| Error::InvalidArgument("the scene draws more than 2^32 triangles".into()))?;
        }
    }
    Ok(units)
}

/// The lists and indirect commands of the hybrid split for one scene, reused by every
/// voxelization through that path: 16 bytes per triangle and 56 per unit.
pub struct TriangleSplit {
    units: Vec<Unit>,
    unit_buffer: Buffer,
    shared_triangles: Buffer,
    large_indices: Buffer,
}

impl TriangleSplit {
    /// Allocates the lists for every triangle of `scene`.
    pub fn new(gpu: &Arc<Gpu>, scene: &GpuScene) -> Result<Self> {
        let units = dispatch_units(gpu, &scene.draws)?;
        let triangles =
            units.last().map_or(0, |unit| u64::from(unit.first_triangle) + u64::from(unit.triangles)).max(1);
        let unit_bytes = (units.len().max(1) * size_of::<SplitUnit>()) as u64;
        let unit_buffer = Buffer::new(
            gpu,
            "voxelize split units",
            unit_bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let shared_triangles = Buffer::device_array(gpu, "voxelize shared triangles", 4 * triangles)?;
        let large_bytes = 12 * triangles;
        gpu.check_buffer_size("voxelize large triangle indices in bytes", large_bytes)?;
        let large_indices = Buffer::new(
            gpu,
            "voxelize large triangle indices",
            large_bytes,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
                | vk::BufferUsageFlags::INDEX_BUFFER,
            MemoryLocation::GpuOnly,
        )?;
        Ok(Self { units, unit_buffer, shared_triangles, large_indices })
    }

    /// The units, in the order of the scene's draws.
    pub(crate) fn units(&self) -> &[Unit] {
        &self.units
    }

    /// The buffer of [`SplitUnit`]s (indirect commands).
    pub fn unit_buffer(&self) -> &Buffer {
        &self.unit_buffer
    }

    /// The shared triangles' list.
    pub fn shared_triangles(&self) -> &Buffer {
        &self.shared_triangles
    }

    /// The large triangles' indices (the index buffer of the indirect draws).
    pub fn large_indices(&self) -> &Buffer {
        &self.large_indices
    }

    /// The counts of the last completed split, summed over the units.
    pub fn read_counts(&self) -> Result<SplitCounts> {
        let units = self.unit_buffer.download::<SplitUnit>()?;
        Ok(units.iter().take(self.units.len()).fold(SplitCounts::default(), |counts, unit| SplitCounts {
            large: counts.large + u64::from(unit.large_index_count / 3),
            shared: counts.shared + u64::from(unit.shared_count),
            small: counts.small + u64::from(unit.small_count),
        }))
    }

    /// GPU memory the split holds.
    pub fn bytes(&self) -> u64 {
        self.unit_buffer.size + self.shared_triangles.size + self.large_indices.size
    }

    /// Byte offset of unit `unit`'s indirect draw command.
    pub(crate) fn draw_offset(unit: usize) -> u64 {
        (unit * size_of::<SplitUnit>()) as u64
    }

    /// Byte offset of unit `unit`'s indirect dispatch command (of its shared triangles).
    pub(crate) fn dispatch_offset(unit: usize) -> u64 {
        Self::draw_offset(unit) + DISPATCH_OFFSET
    }

    /// Device address of unit `unit`.
    pub(crate) fn unit_address(&self, unit: usize) -> Result<u64> {
        Ok(self.unit_buffer.device_address()? + Self::draw_offset(unit))
    }

    /// The units as the split pass starts from: empty lists, and the fixed fields of the
    /// commands.
    fn reset_units(&self, scene: &GpuScene) -> Result<Vec<SplitUnit>> {
        let shared = self.shared_triangles.device_address()?;
        let large = self.large_indices.device_address()?;
        self.units
            .iter()
            .map(|unit| {
                let draw = scene.draws.get(unit.draw).ok_or_else(|| {
                    Error::InvalidArgument("the triangle split was made for a different scene".into())
                })?;
                Ok(SplitUnit {
                    instance_count: 1,
                    large_first_index: 3 * unit.first_triangle,
                    vertex_offset: draw.vertex_offset,
                    shared_groups_y: 1,
                    shared_groups_z: 1,
                    shared_triangles: shared + 4 * u64::from(unit.first_triangle),
                    large_indices: large,
                    ..Default::default()
                })
            })
            .collect()
    }

    /// Records the reset of every unit (a transfer write of the unit buffer).
    pub(crate) fn record_reset(&self, gpu: &Gpu, cmd: vk::CommandBuffer, scene: &GpuScene) -> Result<()> {
        let units = self.reset_units(scene)?;
        let bytes: &[u8] = bytemuck::cast_slice(&units);
        let chunk = MAX_UPDATE_BYTES / size_of::<SplitUnit>() * size_of::<SplitUnit>();
        for (i, part) in bytes.chunks(chunk).enumerate() {
            // SAFETY: the buffer has TRANSFER_DST usage and holds every unit; the offset and
            // size are multiples of 4 and the size at most 65,536 bytes.
            unsafe { gpu.device.cmd_update_buffer(cmd, self.unit_buffer.raw, (i * chunk) as u64, part) };
        }
        Ok(())
    }
}
