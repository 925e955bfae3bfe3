//! Recording the build: begin, occupancy, flag, tile offsets, allocate, args and init per level,
//! leaf write, crowded leaves, resolve and mips, every dispatch sized on the GPU.

use ash::vk;

use super::pipelines::OctreeBuilder;
use super::storage::Octree;
use super::types::*;
use crate::error::{Error, Result};
use crate::gpu_constants::OCTREE_WORKGROUP_SIZE;
use crate::passes::voxelize::VoxelGrid;
use crate::vk::pipeline::push_descriptors;
use crate::vk::{Access, PassList, Use};

impl OctreeBuilder {
    /// Records the whole build of `octree` from the fragment list of `voxels` (the grid it was
    /// created over), which an earlier pass filled: one pass of `list` per step and level.
    pub fn record(&self, list: &mut PassList<'_>, octree: &Octree, voxels: &VoxelGrid) -> Result<()> {
        if voxels.stats_buffer().raw != octree.grid_stats {
            return Err(Error::InvalidArgument("the octree was created over a different voxel grid".into()));
        }
        let (Some(fragments), Some(fragment_list)) = (voxels.fragment_texels(), voxels.fragment_buffer()) else {
            return Err(Error::InvalidArgument(
                "the octree is built from the grid's fragment list, which was given back (VoxelGrid::restore_fragments)"
                    .into(),
            ));
        };
        let scratch = octree.scratch()?;
        let texels = octree.build_descriptors(fragments)?;
        let device = &self.gpu.device;
        let leaf_level = octree.leaf_level;
        let dispatch_offset = OctreeState::level_dispatch_offset;
        let fragment_offset = std::mem::offset_of!(OctreeState, fragment_dispatch) as u64;
        let crowded_offset = std::mem::offset_of!(OctreeState, crowded_dispatch) as u64;
        // The accumulators are cleared here rather than by the leaf level's init: a fill runs at
        // memory speed, and no leaf's child word is read before the leaf resolve writes it.
        let fills = [
            (&scratch.occupancy, 0),
            (&scratch.leaf_count_albedo, 0),
            (&scratch.leaf_normal, 0),
            (&scratch.leaf_emission, 0),
            (&scratch.leaf_crowded, 0),
            (&scratch.crowded_fragments, 0),
            (&scratch.node_index, INVALID_NODE),
        ];
        let cleared: Vec<Use> = fills.iter().map(|(buffer, _)| Use::buffer(buffer, Access::TransferWrite)).collect();
        list.pass("octree: clear scratch", &cleared, |cmd| {
            for (buffer, value) in fills {
                // SAFETY: every scratch array was created with TRANSFER_DST usage.
                unsafe { device.cmd_fill_buffer(cmd, buffer.raw, 0, vk::WHOLE_SIZE, value) };
            }
            Ok(())
        })?;
        let mut run = |name: &str, pipeline: vk::Pipeline, level: u32, dispatch: Dispatch, uses: &[Use]| {
            list.pass(name, uses, |cmd| {
                let push = octree.push(level, 0);
                // SAFETY: the pipeline and the set share the layout; the indirect offset lies
                // inside the state buffer, which was created with INDIRECT_BUFFER usage.
                unsafe {
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.layout,
                        0,
                        &[octree.set],
                        &[],
                    );
                }
                push_descriptors(&self.gpu, cmd, vk::PipelineBindPoint::COMPUTE, (self.layout, 1), &texels);
                // SAFETY: as above.
                unsafe {
                    device.cmd_push_constants(
                        cmd,
                        self.layout,
                        vk::ShaderStageFlags::COMPUTE,
                        0,
                        bytemuck::bytes_of(&push),
                    );
                    match dispatch {
                        Dispatch::Indirect(offset) => device.cmd_dispatch_indirect(cmd, octree.state.raw, offset),
                        Dispatch::Groups(groups) => device.cmd_dispatch(cmd, groups, 1, 1),
                    }
                }
                Ok(())
            })
        };
        // What each step's shader reads and writes (glsl/octree_*.comp), so the barriers between
        // steps are the real dependencies. Indirect steps also read their arguments from the state.
        let read = |buffer| Use::buffer(buffer, Access::ComputeRead);
        let write = |buffer| Use::buffer(buffer, Access::ComputeWrite);
        let args = Use::buffer(&octree.state, Access::IndirectArgs);
        let (stats, state, nodes, cells) = (voxels.stats_buffer(), &octree.state, &octree.nodes, &octree.cells);
        let (values, opacity, node_index, occupancy) =
            (&scratch.values, &scratch.opacity, &scratch.node_index, &scratch.occupancy);
        let begin = [read(stats), write(state), write(nodes), write(values), write(opacity), write(node_index)];
        let mark_occupancy = [args, read(state), read(fragment_list), write(occupancy)];
        let reduce_occupancy = [write(occupancy)];
        let group_tiles = &scratch.group_tiles;
        let flag = [args, read(state), read(cells), read(occupancy), write(nodes), write(group_tiles)];
        let tile_offsets = [write(state), write(group_tiles)];
        let allocate = [args, read(state), read(group_tiles), write(nodes), write(cells)];
        let level_args = [write(state)];
        let init = [args, read(state), read(cells), write(nodes), write(node_index), write(values), write(opacity)];
        // Both leaf writes find each fragment's leaf through the node index and count into the
        // state and the voxelizer's statistics.
        let find_leaves = [args, write(state), write(stats), read(fragment_list), read(nodes), read(node_index)];
        let leaf_write = [
            &find_leaves[..],
            &[
                write(&scratch.leaf_count_albedo),
                write(&scratch.leaf_normal),
                write(&scratch.leaf_emission),
                write(&scratch.crowded_fragments),
            ],
        ]
        .concat();
        let crowded = [
            &find_leaves[..],
            &[read(&scratch.crowded_fragments), write(&scratch.leaf_count_albedo), write(&scratch.leaf_crowded)],
        ]
        .concat();
        let resolve = [
            args,
            read(state),
            read(&scratch.leaf_count_albedo),
            read(&scratch.leaf_normal),
            read(&scratch.leaf_emission),
            read(&scratch.leaf_crowded),
            write(nodes),
            write(&octree.leaf_emitted),
            write(values),
        ];
        let mip = [args, read(state), read(nodes), write(values), write(opacity)];
        let one = Dispatch::Groups(1);
        let levels = Dispatch::Indirect;
        run("octree: begin", self.begin, 0, one, &begin)?;
        if leaf_level > 0 {
            let fragments = Dispatch::Indirect(fragment_offset);
            run("octree: occupancy", self.occupancy, leaf_level, fragments, &mark_occupancy)?;
            for level in (0..leaf_level - 1).rev() {
                let groups = Dispatch::Groups(occupancy_words(level).div_ceil(OCTREE_WORKGROUP_SIZE));
                run(&format!("octree L{level}: occupancy"), self.occupancy_reduce, level, groups, &reduce_occupancy)?;
            }
        }
        for level in 0..leaf_level {
            let nodes = levels(dispatch_offset(level));
            run(&format!("octree L{level}: flag"), self.flag, level, nodes, &flag)?;
            run(&format!("octree L{level}: tile offsets"), self.tile_offsets, level, one, &tile_offsets)?;
            run(&format!("octree L{level}: allocate"), self.allocate, level, nodes, &allocate)?;
            run(&format!("octree L{level}: args"), self.level_args, level, one, &level_args)?;
            if level + 1 < leaf_level {
                let children = levels(dispatch_offset(level + 1));
                run(&format!("octree L{}: init", level + 1), self.init, level + 1, children, &init)?;
            }
        }
        let fragments = Dispatch::Indirect(fragment_offset);
        run("octree: leaf write", self.leaf_write, leaf_level, fragments, &leaf_write)?;
        let crowded_leaves = Dispatch::Indirect(crowded_offset);
        run("octree: crowded leaves", self.leaf_write_crowded, leaf_level, crowded_leaves, &crowded)?;
        run("octree: leaf resolve", self.leaf_resolve, leaf_level, levels(dispatch_offset(leaf_level)), &resolve)?;
        for level in (0..leaf_level).rev() {
            run(&format!("octree L{level}: mip"), self.mip, level, levels(dispatch_offset(level)), &mip)?;
        }
        Ok(())
    }
}

/// How a build step is dispatched.
#[derive(Clone, Copy)]
enum Dispatch {
    /// From the arguments at this offset of the state buffer, written on the GPU.
    Indirect(u64),
    /// This many workgroups.
    Groups(u32),
}
