//! Recording a voxelization through each of the three paths (the parent module describes them).

use ash::vk;

use super::pipelines::{Shader, Specialization, Voxelizer};
use super::storage::VoxelGrid;
use super::types::*;
use crate::error::{Error, Result};
use crate::gpu_constants::{
    MODE_CONSERVATIVE, MODE_THIN, OUTPUT_DENSE, OUTPUT_DENSE_RUNNING_MEAN, OUTPUT_FRAGMENTS, VOXELIZE_GROUP_SIZE,
    VOXELIZE_TILE,
};
use crate::passes::triangle_split::{SplitUnit, TriangleSplit, dispatch_units};
use crate::scene::{DrawCommand, GpuScene, VertexInput};
use crate::shaders;
use crate::vk::pipeline::{RasterTargets, raster_pipeline, specialized_compute_pipeline};
use crate::vk::{Access, PassList, Use};
use crate::voxels::VoxelMode;

impl Specialization {
    pub(super) fn of(grid: &VoxelGrid) -> Self {
        Self {
            mode: match grid.mode {
                VoxelMode::Conservative => MODE_CONSERVATIVE,
                VoxelMode::Thin => MODE_THIN,
            },
            attribute_flags: grid.attributes.flags(),
            output_kind: match grid.output {
                VoxelOutput::Dense => OUTPUT_DENSE,
                VoxelOutput::DenseRunningMean => OUTPUT_DENSE_RUNNING_MEAN,
                VoxelOutput::FragmentList { .. } => OUTPUT_FRAGMENTS,
            },
        }
    }
}

impl Voxelizer {
    /// `shader`'s pipeline specialized for `target`, compiled on first use.
    fn pipeline(&self, shader: Shader, target: &VoxelGrid) -> Result<vk::Pipeline> {
        let specialization = Specialization::of(target);
        self.pipelines.get((shader, specialization), || {
            let gpu = &self.gpu;
            let constants = specialization.constants();
            let compute = |spirv| specialized_compute_pipeline(gpu, self.compute_layout, spirv, &constants);
            let pipeline = match shader {
                Shader::Raster => {
                    let vertex_input = VertexInput::new();
                    let targets = RasterTargets {
                        vertex: shaders::VOXELIZE_VERT,
                        geometry: Some(shaders::VOXELIZE_GEOM),
                        fragment: shaders::VOXELIZE_FRAG,
                        vertex_input: vertex_input.state(),
                        // No attachments: the fragment shader's only outputs are image stores.
                        color_formats: &[],
                        depth: None,
                        constants: &constants,
                    };
                    raster_pipeline(gpu, self.layout, &targets)?
                }
                Shader::Compute => compute(shaders::VOXELIZE_COMP)?,
                Shader::Shared => compute(shaders::VOXELIZE_SHARED_COMP)?,
                Shader::Split => compute(shaders::TRIANGLE_SPLIT_COMP)?,
            };
            Ok(pipeline)
        })
    }

    /// Records the voxelization of `scene` into `target` as two passes of `list`: clear the
    /// target, then rasterise every draw (the geometry-shader path).
    pub fn record(&self, list: &mut PassList<'_>, scene: &GpuScene, target: &VoxelGrid) -> Result<()> {
        self.record_path(list, scene, target, VoxelPath::GeometryShader)
    }

    /// Like [`Voxelizer::record`], through `path`.
    pub fn record_path(
        &self,
        list: &mut PassList<'_>,
        scene: &GpuScene,
        target: &VoxelGrid,
        path: VoxelPath,
    ) -> Result<()> {
        if target.material_sets.len() != scene.material_textures.len()
            || target.scene_geometry != [scene.vertex_buffer.raw, scene.index_buffer.raw]
        {
            return Err(Error::InvalidArgument("the voxel grid was bound to a different scene".into()));
        }
        if matches!(target.output, VoxelOutput::FragmentList { .. }) && target.fragments.is_none() {
            return Err(Error::InvalidArgument(
                "the grid's fragment list was given back (VoxelGrid::release_fragments): restore it before voxelizing"
                    .into(),
            ));
        }
        let split = match path {
            VoxelPath::Hybrid { split_side, shared_side } => {
                Some((target.triangle_split(scene)?, SplitSides::new(split_side, shared_side)?))
            }
            VoxelPath::GeometryShader | VoxelPath::Compute => None,
        };
        let cleared: Vec<Use> = target
            .images()
            .map(|image| Use::image(image, Access::TransferWrite).discard())
            .chain(target.sum_buffers().map(|buffer| Use::buffer(buffer, Access::TransferWrite)))
            .chain([Use::buffer(&target.stats, Access::TransferWrite)])
            .chain(split.iter().map(|(split, _)| Use::buffer(split.unit_buffer(), Access::TransferWrite)))
            .collect();
        list.pass("voxelize: clear", &cleared, |cmd| {
            target.record_clear(cmd);
            split.map_or(Ok(()), |(split, _)| split.record_reset(&self.gpu, cmd, scene))
        })?;
        // The vertices are read as vertex input by the raster passes and as texels by the
        // compute ones.
        let written = |access: Access| -> Vec<Use> {
            let vertices = if access == Access::ComputeWrite { Access::ComputeRead } else { Access::VertexRead };
            target
                .dense_uses(access)
                .chain([Use::buffer(&target.stats, access), Use::buffer(&scene.vertex_buffer, vertices)])
                .chain(target.fragments.iter().map(|fragments| Use::buffer(&fragments.buffer, access)))
                .collect()
        };
        let Some((split, sides)) = split else {
            if path == VoxelPath::GeometryShader {
                list.pass("voxelize: rasterize", &written(Access::GraphicsWrite), |cmd| {
                    self.record_draws(cmd, scene, target, None)
                })?;
            } else {
                list.pass("voxelize: compute", &written(Access::ComputeWrite), |cmd| {
                    self.record_dispatches(cmd, scene, target)
                })?;
            }
            return Ok(());
        };
        let units = split.unit_buffer();
        let mut split_uses = written(Access::ComputeWrite);
        split_uses.extend([
            Use::buffer(units, Access::ComputeWrite),
            Use::buffer(split.shared_triangles(), Access::ComputeWrite),
            Use::buffer(split.large_indices(), Access::ComputeWrite),
        ]);
        list.pass("voxelize: split, compute small", &split_uses, |cmd| {
            self.record_split(cmd, scene, target, split, sides)
        })?;
        let mut large_uses = written(Access::GraphicsWrite);
        large_uses
            .extend([Use::buffer(units, Access::IndirectArgs), Use::buffer(split.large_indices(), Access::IndexRead)]);
        list.pass("voxelize: rasterize large", &large_uses, |cmd| self.record_draws(cmd, scene, target, Some(split)))?;
        if sides.shares() {
            let mut shared_uses = written(Access::ComputeWrite);
            shared_uses.extend([
                Use::buffer(units, Access::IndirectArgs),
                Use::buffer(units, Access::ComputeRead),
                Use::buffer(split.shared_triangles(), Access::ComputeRead),
            ]);
            list.pass("voxelize: compute shared", &shared_uses, |cmd| self.record_shared(cmd, scene, target, split))?;
        }
        Ok(())
    }

    /// Binds one of the compute pipelines and the grid's set.
    fn bind_compute(&self, cmd: vk::CommandBuffer, shader: Shader, target: &VoxelGrid) -> Result<()> {
        let pipeline = self.pipeline(shader, target)?;
        let device = &self.gpu.device;
        let bind_point = vk::PipelineBindPoint::COMPUTE;
        // SAFETY: cmd is recording outside a render pass; the grid set matches the layout.
        unsafe {
            device.cmd_bind_pipeline(cmd, bind_point, pipeline);
            device.cmd_bind_descriptor_sets(cmd, bind_point, self.compute_layout, 0, &[target.grid_set], &[]);
        }
        Ok(())
    }

    /// Binds draw `draw`'s material set and pushes `push`, for the compute pipeline bound.
    fn bind_draw(
        &self,
        cmd: vk::CommandBuffer,
        target: &VoxelGrid,
        draw: &DrawCommand,
        push: &VoxelizePush,
    ) -> Result<()> {
        let device = &self.gpu.device;
        let material_set = target.material_set(draw.material)?;
        // SAFETY: a compute pipeline of this layout is bound; the material set matches set 1 and
        // the push constants fit the layout's range.
        unsafe {
            let bind_point = vk::PipelineBindPoint::COMPUTE;
            device.cmd_bind_descriptor_sets(cmd, bind_point, self.compute_layout, 1, &[material_set], &[]);
            let stages = vk::ShaderStageFlags::COMPUTE;
            device.cmd_push_constants(cmd, self.compute_layout, stages, 0, bytemuck::bytes_of(push));
        }
        Ok(())
    }

    /// The split pass (glsl/triangle_split.comp): one dispatch per unit, one invocation per
    /// triangle, which lists the large and shared triangles and voxelizes the small ones.
    fn record_split(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: &TriangleSplit,
        sides: SplitSides,
    ) -> Result<()> {
        self.bind_compute(cmd, Shader::Split, target)?;
        for (index, unit) in split.units().iter().enumerate() {
            let draw = &scene.draws[unit.draw];
            let push = VoxelizePush {
                first_index: unit.first_index,
                triangle_count: unit.triangles,
                split_side: sides.split,
                shared_side: sides.shared,
                split_unit: split.unit_address(index)?,
                ..VoxelizePush::for_draw(&target.grid, draw)?
            };
            self.bind_draw(cmd, target, draw, &push)?;
            // SAFETY: the pipeline and sets are bound.
            unsafe { self.gpu.device.cmd_dispatch(cmd, unit.triangles.div_ceil(VOXELIZE_GROUP_SIZE), 1, 1) };
        }
        Ok(())
    }

    /// The split's shared triangles (glsl/voxelize_shared.comp): one indirect dispatch per
    /// unit.
    fn record_shared(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: &TriangleSplit,
    ) -> Result<()> {
        self.bind_compute(cmd, Shader::Shared, target)?;
        for (index, unit) in split.units().iter().enumerate() {
            let draw = &scene.draws[unit.draw];
            let push =
                VoxelizePush { split_unit: split.unit_address(index)?, ..VoxelizePush::for_draw(&target.grid, draw)? };
            self.bind_draw(cmd, target, draw, &push)?;
            let offset = TriangleSplit::dispatch_offset(index);
            // SAFETY: the unit buffer has INDIRECT_BUFFER usage and holds the command.
            unsafe { self.gpu.device.cmd_dispatch_indirect(cmd, split.unit_buffer().raw, offset) };
        }
        Ok(())
    }

    /// The compute path alone (glsl/voxelize.comp): one dispatch per draw, one invocation per
    /// triangle and column tile.
    fn record_dispatches(&self, cmd: vk::CommandBuffer, scene: &GpuScene, target: &VoxelGrid) -> Result<()> {
        let device = &self.gpu.device;
        self.bind_compute(cmd, Shader::Compute, target)?;
        // Draws beyond one dispatch's workgroup limit go in several, as the split's units do.
        for unit in dispatch_units(&self.gpu, &scene.draws)? {
            let draw = &scene.draws[unit.draw];
            let model_to_grid = target.grid.model_to_grid(draw.transform);
            let tiles = column_tiles(model_to_grid, draw.max_triangle_extent, target.grid.resolution);
            let push = VoxelizePush {
                first_index: unit.first_index,
                triangle_count: unit.triangles,
                ..VoxelizePush::for_draw(&target.grid, draw)?
            };
            self.bind_draw(cmd, target, draw, &push)?;
            // SAFETY: the pipeline and sets are bound.
            unsafe { device.cmd_dispatch(cmd, unit.triangles.div_ceil(VOXELIZE_GROUP_SIZE), tiles, tiles) };
        }
        Ok(())
    }

    /// The geometry-shader path: every draw, or in the split one indirect draw of each unit's
    /// large triangles.
    fn record_draws(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: Option<&TriangleSplit>,
    ) -> Result<()> {
        let device = &self.gpu.device;
        let n = target.grid.resolution;
        let extent = vk::Extent2D { width: n, height: n };
        let rendering = vk::RenderingInfo::default()
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
            .layer_count(1);
        let viewport =
            [vk::Viewport { x: 0.0, y: 0.0, width: n as f32, height: n as f32, min_depth: 0.0, max_depth: 1.0 }];
        let scissor = [vk::Rect2D { offset: vk::Offset2D::default(), extent }];
        let index_buffer = split.map_or(scene.index_buffer.raw, |split| split.large_indices().raw);
        let pipeline = self.pipeline(Shader::Raster, target)?;
        // SAFETY: cmd is recording outside a render pass; every bound object outlives the
        // submission (the caller keeps scene and target alive until it completes).
        unsafe {
            device.cmd_begin_rendering(cmd, &rendering);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            device.cmd_set_viewport(cmd, 0, &viewport);
            device.cmd_set_scissor(cmd, 0, &scissor);
            device.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertex_buffer.raw], &[0]);
            device.cmd_bind_index_buffer(cmd, index_buffer, 0, vk::IndexType::UINT32);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[target.grid_set],
                &[],
            );
        }
        let begin_draw = |draw: &DrawCommand| -> Result<()> {
            let material_set = target.material_set(draw.material)?;
            let push = VoxelizePush::for_draw(&target.grid, draw)?;
            // SAFETY: inside the render pass begun above, with the pipeline bound.
            unsafe {
                device.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.layout,
                    1,
                    &[material_set],
                    &[],
                );
                device.cmd_push_constants(cmd, self.layout, STAGES, 0, bytemuck::bytes_of(&push));
            }
            Ok(())
        };
        let drawn = match split {
            Some(split) => split.units().iter().enumerate().try_for_each(|(index, unit)| {
                begin_draw(&scene.draws[unit.draw])?;
                let (buffer, offset) = (split.unit_buffer().raw, TriangleSplit::draw_offset(index));
                let stride = size_of::<SplitUnit>() as u32;
                // SAFETY: the unit buffer has INDIRECT_BUFFER usage and holds the command; the
                // large list bound as the index buffer holds every index it names.
                unsafe { device.cmd_draw_indexed_indirect(cmd, buffer, offset, 1, stride) };
                Ok(())
            }),
            None => scene.draws.iter().try_for_each(|draw| {
                begin_draw(draw)?;
                // SAFETY: inside the render pass, with the pipeline, buffers and sets bound.
                unsafe { device.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.vertex_offset, 0) };
                Ok(())
            }),
        };
        // SAFETY: closes the render pass begun above, also when a draw failed.
        unsafe { device.cmd_end_rendering(cmd) };
        drawn
    }
}

/// Column tiles per axis the compute path needs for the draw's largest triangle: a model-space
/// box side `extent` spans at most `extent` times the largest row sum of |model_to_grid| voxels
/// along any grid axis, and a box of s voxels touches at most s + 2 columns; never more than the
/// grid's.
fn column_tiles(model_to_grid: glam::Mat4, extent: f32, resolution: u32) -> u32 {
    // Rounding in the bound's own arithmetic, far above f32's epsilon.
    const SAFETY: f32 = 1.001;
    let m = model_to_grid.transpose();
    let stretch =
        [m.x_axis, m.y_axis, m.z_axis].map(|row| row.truncate().abs().element_sum()).into_iter().fold(0.0, f32::max);
    let grid_tiles = resolution.div_ceil(VOXELIZE_TILE);
    let columns = extent * stretch * SAFETY + 2.0;
    if columns.is_finite() { ((columns / VOXELIZE_TILE as f32).ceil() as u32).clamp(1, grid_tiles) } else { grid_tiles }
}
