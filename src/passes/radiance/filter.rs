//! The passes that resolve the injection sums, add emission and filter radiance up the levels
//! (mips, the octree's bricks, the dense lattice).

use std::ops::Range;
use std::sync::Arc;

use ash::vk;

use super::storage::*;
use crate::error::{Error, Result};
use crate::gpu_constants::OCTREE_MAX_LEVELS;
use crate::gpu_constants::{CHANGED_LEVEL_ARGS_WORD, RADIANCE_CHANGED_ONLY, RADIANCE_LIT_SIDE_LOBES};
#[cfg(doc)]
use crate::gpu_constants::{INJECT_MARK_CHANGED, INJECT_TAKE_BACK};
use crate::passes::dense_mips::{LatticeFill, LatticeSource};
use crate::passes::octree::OctreeState;
use crate::passes::radiance_push::RadiancePush;
use crate::shaders;
use crate::vk::pipeline::{
    Bound, Groups, LazyPipelines, PassObjects, bind, binding, compute_bindings, dispatch, specialized_compute_pipeline,
};
use crate::vk::{Access, Buffer, Gpu, PassList, Use};

/// The radiance filter's pipelines. Create once per device.
pub struct RadianceFilter {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    octree_layout: vk::PipelineLayout,
    dense_layout: vk::PipelineLayout,
    /// The octree's leaves, resolve and emission passes.
    octree: [vk::Pipeline; 3],
    /// The octree's mip, one pipeline per face count (a specialization constant, so that its
    /// loop over the faces unrolls) and per kind of children (leaves or not), compiled the first
    /// time it is needed.
    octree_mips: LazyPipelines<(u32, bool)>,
    /// The octree's listing of the nodes an update over the changed leaves recomputes.
    octree_changed_nodes: vk::Pipeline,
    /// The brick fill's pipelines, one per face and face count (see [`BrickFace`]), compiled the
    /// first time a storage with that many faces is filtered.
    bricks: LazyPipelines<BrickFace>,
    /// The dense grid's leaves, resolve and emission passes.
    dense: [vk::Pipeline; 3],
    /// The dense grid's mip, one pipeline per face count, face and kind of level below
    /// (specialization constants).
    dense_mips: LazyPipelines<(u32, u32, bool)>,
    lattice: LatticeFill,
}

/// One face of the radiance bricks of a storage with `faces` directions: the specialization
/// constants of glsl/radiance_bricks_octree.comp, whose unrolled loops need both known, and
/// whether the level below is the leaves; and whether the bricks are packed
/// (glsl/radiance_bricks_octree_packed.comp).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct BrickFace {
    faces: u32,
    face: u32,
    from_leaves: bool,
    packed: bool,
}

/// The steps of the filter; the first three index the pipeline arrays.
#[derive(Clone, Copy)]
enum Step {
    Leaves = 0,
    Resolve = 1,
    Emission = 2,
    Mip = 3,
    Bricks = 4,
    /// The octree's list of nodes to update (radiance_changed_octree.comp).
    ChangedNodes = 5,
}

/// Edge of the dense passes' 3D workgroups (local_size in radiance_dense.glsl).
const DENSE_GROUP_EDGE: u32 = 4;

impl RadianceFilter {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let image = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        // Bindings 6-8: the child words and the leaf and interior radiance as texel buffers; 9:
        // the opacity bricks, which only the packed brick fill reads; 10, 11: the lobe sums and
        // the leaves' lobes.
        let texels = vk::DescriptorType::STORAGE_TEXEL_BUFFER;
        // Binding 0: the octree's state, a uniform block.
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let octree_set = objects.push_set_layout(&compute_bindings(
            &[&[uniform][..], &[storage; 4], &[image], &[texels; 3], &[image], &[storage; 2]].concat(),
        ))?;
        let dense_set = objects.push_set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 1, compute),
            binding(3, storage, 1, compute),
            binding(4, storage, 1, compute),
            binding(5, storage, 1, compute),
            binding(6, storage, 1, compute),
            binding(7, image, 1, compute),
            binding(8, image, 1, compute),
            binding(9, image, 1, compute),
            binding(10, vk::DescriptorType::STORAGE_TEXEL_BUFFER, 1, compute),
            // The lobe sums and the voxels' lobes.
            binding(11, storage, 1, compute),
            binding(12, image, 1, compute),
        ])?;
        let push = size_of::<RadiancePush>() as u32;
        let octree_layout = objects.compute_layout(&[octree_set], push)?;
        let dense_layout = objects.compute_layout(&[dense_set], push)?;
        let octree = [
            objects.compute(octree_layout, shaders::RADIANCE_LEAVES_OCTREE_COMP)?,
            objects.compute(octree_layout, shaders::RADIANCE_RESOLVE_OCTREE_COMP)?,
            objects.compute(octree_layout, shaders::RADIANCE_EMISSION_OCTREE_COMP)?,
        ];
        let octree_changed_nodes = objects.compute(octree_layout, shaders::RADIANCE_CHANGED_OCTREE_COMP)?;
        let dense = [
            objects.compute(dense_layout, shaders::RADIANCE_LEAVES_DENSE_COMP)?,
            objects.compute(dense_layout, shaders::RADIANCE_RESOLVE_DENSE_COMP)?,
            objects.compute(dense_layout, shaders::RADIANCE_EMISSION_DENSE_COMP)?,
        ];
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            octree_layout,
            dense_layout,
            octree,
            octree_mips: LazyPipelines::new(gpu),
            octree_changed_nodes,
            bricks: LazyPipelines::new(gpu),
            dense,
            dense_mips: LazyPipelines::new(gpu),
            lattice: LatticeFill::new(gpu)?,
        })
    }

    /// The octree mip for a storage of `faces` faces, of the level above the leaves or of one
    /// above that, compiled on first use.
    fn octree_mip(&self, faces: u32, from_leaves: bool) -> Result<vk::Pipeline> {
        self.octree_mips.get((faces, from_leaves), || {
            specialized_compute_pipeline(
                &self.gpu,
                self.octree_layout,
                shaders::RADIANCE_MIP_OCTREE_COMP,
                &[faces, u32::from(from_leaves)],
            )
        })
    }

    /// The dense mip of face `face` of `faces`, of the level above the leaves or of one above
    /// that, compiled on first use.
    fn dense_mip(&self, faces: u32, face: u32, from_leaves: bool) -> Result<vk::Pipeline> {
        self.dense_mips.get((faces, face, from_leaves), || {
            let spirv = shaders::RADIANCE_MIP_DENSE_COMP;
            specialized_compute_pipeline(&self.gpu, self.dense_layout, spirv, &[faces, face, u32::from(from_leaves)])
        })
    }

    /// The pipeline filling `brick_face`, compiled on first use.
    fn brick_pipeline(&self, brick_face: BrickFace) -> Result<vk::Pipeline> {
        self.bricks.get(brick_face, || {
            let constants = [brick_face.faces, brick_face.face, u32::from(brick_face.from_leaves)];
            let spirv = if brick_face.packed {
                shaders::RADIANCE_BRICKS_OCTREE_PACKED_COMP
            } else {
                shaders::RADIANCE_BRICKS_OCTREE_COMP
            };
            specialized_compute_pipeline(&self.gpu, self.octree_layout, spirv, &constants)
        })
    }

    /// Starts the leaves over: no radiance, the leaf's opacity.
    pub fn record_leaves(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, push: RadiancePush) -> Result<()> {
        self.run(list, "radiance: leaves", target, Step::Leaves, push)
    }

    /// Clears the accumulator sets `sets` before views are injected into them.
    pub fn record_clear(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, sets: Range<u32>) -> Result<()> {
        let accumulators = target.accumulators();
        let device = &self.gpu.device;
        if sets.is_empty() || sets.end > accumulators.sets {
            return Err(Error::InvalidArgument(format!(
                "accumulator sets {sets:?} to clear, of {} (an empty range or past the last)",
                accumulators.sets
            )));
        }
        let set_bytes = accumulators.slots * SUM_BYTES;
        // The lobe sums hold three values per slot.
        let mut cleared: Vec<(&Buffer, u64)> = accumulators.buffers().map(|b| (b, set_bytes)).to_vec();
        if accumulators.lobes {
            cleared.push((&accumulators.lobe, 3 * set_bytes));
        }
        let uses: Vec<Use> = cleared.iter().map(|(b, _)| Use::buffer(b, Access::TransferWrite)).collect();
        list.pass("radiance: clear accumulators", &uses, |cmd| {
            for &(buffer, set_bytes) in &cleared {
                let (offset, size) = (u64::from(sets.start) * set_bytes, u64::from(sets.end - sets.start) * set_bytes);
                // SAFETY: the buffer was created with TRANSFER_DST, and holds `accumulators.sets`
                // sets of `set_bytes` (a multiple of 4); 0 is +0.0 or integer 0 in every slot.
                unsafe { device.cmd_fill_buffer(cmd, buffer.raw, offset, size, 0) };
            }
            Ok(())
        })
    }

    /// Empties the box of changed leaves (fixed-point sums) once an update has used it.
    pub fn record_forget_changes(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>) -> Result<()> {
        let Some(changed) = &target.accumulators().changed else { return Ok(()) };
        let device = &self.gpu.device;
        list.pass("radiance: forget the changed leaves", &[Use::buffer(changed, Access::TransferWrite)], |cmd| {
            // SAFETY: the buffer was created with TRANSFER_DST and holds the box.
            unsafe { forget_changes(device, cmd, changed) };
            Ok(())
        })
    }

    /// Lists, level by level, the nodes an update over the changed leaves recomputes (those
    /// whose cell, widened by one cell of their level, meets the box of changed leaves), for
    /// the passes recorded with [`RADIANCE_CHANGED_ONLY`] to dispatch over. The octree's
    /// fixed-point sums only.
    pub fn record_changed_nodes(
        &self,
        list: &mut PassList<'_>,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        let Some(changed) = &target.accumulators().changed else {
            return Err(Error::InvalidArgument("only the octree's fixed-point sums list changed nodes".into()));
        };
        let device = &self.gpu.device;
        // Per level: no workgroups along x yet (the listing raises it), one along y and z, none listed.
        let cleared: Vec<u32> = (0..OCTREE_MAX_LEVELS).flat_map(|_| [0, 1, 1, 0]).collect();
        list.pass("radiance: changed nodes: reset", &[Use::buffer(changed, Access::TransferWrite)], |cmd| {
            // SAFETY: the buffer was created with TRANSFER_DST and holds the per-level words
            // from CHANGED_LEVEL_ARGS_WORD; the data is under 65536 bytes and a multiple of 4.
            unsafe {
                device.cmd_update_buffer(
                    cmd,
                    changed.raw,
                    u64::from(CHANGED_LEVEL_ARGS_WORD) * 4,
                    bytemuck::cast_slice(&cleared),
                )
            };
            Ok(())
        })?;
        let push = RadiancePush { flags: 0, ..push };
        for level in 0..=push.leaf_level {
            let push = RadiancePush { level, ..push };
            self.run(list, &format!("radiance L{level}: changed nodes"), target, Step::ChangedNodes, push)?;
        }
        Ok(())
    }

    /// Adds a light's area-weighted mean to every leaf: its sums in the `push.sum_sets`
    /// accumulator sets from `push.sum_set` (one per view of the light where they are kept per
    /// view) added up.
    pub fn record_resolve(
        &self,
        list: &mut PassList<'_>,
        name: &str,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        self.run(list, name, target, Step::Resolve, push)
    }

    /// Adds every occupied leaf's emission.
    pub fn record_emission(
        &self,
        list: &mut PassList<'_>,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        self.run(list, "radiance: emission", target, Step::Emission, push)
    }

    /// Filters the leaves up every level (every face), and fills the octree's radiance bricks.
    pub fn record_filter(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, push: RadiancePush) -> Result<()> {
        let push = RadiancePush { faces: target.faces(), ..push };
        for level in (0..push.leaf_level).rev() {
            let push = RadiancePush { level, ..push };
            match target {
                RadianceTarget::Octree { .. } => {
                    self.run(list, &format!("radiance L{level}: mip"), target, Step::Mip, push)?
                }
                // One dispatch per face: each face's pyramid has its own storage views.
                RadianceTarget::Dense { .. } => {
                    for face in 0..push.faces {
                        let push = RadiancePush { face, ..push };
                        self.run(list, &format!("radiance L{level}: mip face {face}"), target, Step::Mip, push)?;
                    }
                }
            }
        }
        match target {
            RadianceTarget::Octree { .. } => {
                for level in 0..push.leaf_level {
                    let push = RadiancePush { level, ..push };
                    self.run(list, &format!("radiance L{level}: bricks"), target, Step::Bricks, push)?;
                }
                Ok(())
            }
            RadianceTarget::Dense { radiance, .. } => self.lattice.record(
                list,
                LatticeSource::Radiance(&radiance.leaves, radiance.lobes.as_ref()),
                &radiance.face_pyramids,
                &radiance.lattice,
            ),
        }
    }

    fn run(
        &self,
        list: &mut PassList<'_>,
        name: &str,
        target: RadianceTarget<'_>,
        step: Step,
        push: RadiancePush,
    ) -> Result<()> {
        let accumulators = target.accumulators().buffers();
        let sums = accumulators.map(|b| Bound::storage_buffer(b, Access::ComputeRead));
        let lobe_flag = if target.lit_side_lobes() { RADIANCE_LIT_SIDE_LOBES } else { 0 };
        let push = RadiancePush { faces: target.faces(), flags: push.flags | lobe_flag, ..push };
        let name =
            if push.flags & RADIANCE_CHANGED_ONLY != 0 { format!("{name} (changed leaves)") } else { name.into() };
        let name = name.as_str();
        match target {
            RadianceTarget::Octree { octree, radiance, opacity_bricks } => {
                let changed = target.accumulators().changed.as_ref();
                let push = RadiancePush {
                    changed_box: target.accumulators().changed_box_address()?,
                    leaf_emitted: octree.leaf_emitted_address(),
                    node_cells: octree.node_cell_address(),
                    leaf_radiance: radiance.leaf_radiance.device_address()?,
                    interior_radiance: radiance.interior_radiance.device_address()?,
                    ..push
                };
                let packed_fill = matches!(step, Step::Bricks) && radiance.packed;
                // Every binding of the set is pushed, the opacity bricks too where only the packed
                // fill reads them: a binding left unwritten leaves the driver's copy of the set
                // partly uninitialized.
                let mut bound = vec![Bound::uniform(octree.state_buffer())];
                bound.extend(sums);
                bound.extend([
                    match step {
                        Step::Bricks => Bound::storage_image(&radiance.bricks, Access::ComputeWrite),
                        _ => Bound::unread_image(&radiance.bricks),
                    },
                    Bound::texels(octree.child_word_texels(), octree.node_buffer(), Access::ComputeRead),
                    // Read through the views, written by address.
                    Bound::texels(&radiance.texels[0], &radiance.leaf_radiance, Access::ComputeWrite),
                    Bound::texels(&radiance.texels[1], &radiance.interior_radiance, Access::ComputeWrite),
                    if packed_fill {
                        Bound::storage_image(opacity_bricks, Access::ComputeRead)
                    } else {
                        Bound::unread_image(opacity_bricks)
                    },
                    Bound::storage_buffer(&target.accumulators().lobe, Access::ComputeRead),
                    match step {
                        Step::Leaves | Step::Resolve => {
                            Bound::storage_buffer(&radiance.leaf_lobes, Access::ComputeWrite)
                        }
                        _ => Bound::storage_buffer(&radiance.leaf_lobes, Access::ComputeRead),
                    },
                ]);
                let (mut uses, descriptors) = bind(&bound);
                // Not bound: the tree's cells and leaf emission (by address), its dispatch
                // arguments, and the box and lists of changed leaves.
                uses.extend(octree.read_uses());
                let listing = matches!(step, Step::ChangedNodes);
                let changed_access = if listing { Access::ComputeWrite } else { Access::ComputeRead };
                uses.extend(changed.map(|box_| Use::buffer(box_, changed_access)));
                if let Some(changed) = changed.filter(|_| push.flags & RADIANCE_CHANGED_ONLY != 0) {
                    uses.push(Use::buffer(changed, Access::IndirectArgs));
                }
                let level = if matches!(step, Step::Mip | Step::Bricks | Step::ChangedNodes) {
                    push.level
                } else {
                    push.leaf_level
                };
                // Over the level's list of nodes to update, or over all its nodes.
                let groups = match changed {
                    Some(changed) if push.flags & RADIANCE_CHANGED_ONLY != 0 => {
                        Groups::Indirect(changed, u64::from(CHANGED_LEVEL_ARGS_WORD + 4 * level) * 4)
                    }
                    _ => Groups::Indirect(octree.state_buffer(), OctreeState::level_dispatch_offset(level)),
                };
                // The brick fill runs once per face, each face's pipeline specialized for it; it
                // and the mip also for whether the level below is the leaves.
                let from_leaves = push.level + 1 == push.leaf_level;
                let pipelines = match step {
                    Step::Bricks => (0..push.faces)
                        .map(|face| {
                            let packed = radiance.packed;
                            self.brick_pipeline(BrickFace { faces: push.faces, face, from_leaves, packed })
                        })
                        .collect::<Result<Vec<_>>>()?,
                    Step::ChangedNodes => vec![self.octree_changed_nodes],
                    Step::Mip => vec![self.octree_mip(push.faces, from_leaves)?],
                    _ => vec![self.octree[step as usize]],
                };
                list.pass(name, &uses, |cmd| {
                    for &pipeline in &pipelines {
                        let pipeline = (pipeline, self.octree_layout);
                        dispatch(&self.gpu, cmd, pipeline, &descriptors, bytemuck::bytes_of(&push), groups);
                    }
                    Ok(())
                })
            }
            RadianceTarget::Dense { voxels, radiance } => {
                let push = RadiancePush { running_mean: u32::from(voxels.running_mean()), ..push };
                let leaves = &radiance.leaves;
                let leaf_view = [leaves.view];
                let from_leaves = push.level + 1 == push.leaf_level;
                let pyramid = &radiance.face_pyramids.images[push.face as usize];
                let (finer_view, coarser_view) = match step {
                    Step::Mip => {
                        let pyramids = &radiance.face_pyramids;
                        let finer =
                            if from_leaves { leaves.view } else { pyramids.level_view(push.face, push.level + 1) };
                        ([finer], [pyramids.level_view(push.face, push.level)])
                    }
                    _ => ([leaves.view], [leaves.view]),
                };
                // The leaves, the finer and the coarser level: a mip reads the level below (the
                // leaves, or the pyramid it writes) and writes its own; the other steps write
                // the leaves, bound in all three places.
                let [leaf_binding, finer, coarser] = match step {
                    Step::Mip if from_leaves => [
                        Bound::storage_views(leaves, &leaf_view, Access::ComputeRead),
                        Bound::storage_views(leaves, &finer_view, Access::ComputeRead),
                        Bound::storage_views(pyramid, &coarser_view, Access::ComputeWrite).discard(),
                    ],
                    Step::Mip => [
                        Bound::unread_views(&leaf_view),
                        Bound::storage_views(pyramid, &finer_view, Access::ComputeWrite),
                        Bound::storage_views(pyramid, &coarser_view, Access::ComputeWrite),
                    ],
                    _ => {
                        let written = |views| {
                            let bound = Bound::storage_views(leaves, views, Access::ComputeWrite);
                            if let Step::Leaves = step { bound.discard() } else { bound }
                        };
                        [written(&leaf_view), written(&finer_view), written(&coarser_view)]
                    }
                };
                let emission = voxels.emission_views();
                let (emission_images, emission_sums) = emission.bound();
                // The voxels' lobes: written by the leaves and resolve passes, read by the lobe
                // face's mip above the leaves, and declared read by every mip, whose shader
                // names them whatever its face (the binding holds the leaves' view where there
                // are none).
                let lobe_view = [radiance.lobes.as_ref().map_or(leaves.view, |l| l.view)];
                let lobes = match (&radiance.lobes, step) {
                    (Some(lobes), Step::Leaves | Step::Resolve) => {
                        Bound::storage_views(lobes, &lobe_view, Access::ComputeWrite)
                    }
                    (Some(lobes), Step::Mip) => Bound::storage_views(lobes, &lobe_view, Access::ComputeRead),
                    _ => Bound::unread_views(&lobe_view),
                };
                let mut bound = emission_images.to_vec();
                bound.extend(sums);
                bound.extend([leaf_binding, finer, coarser, emission_sums]);
                bound.push(Bound::storage_buffer(&target.accumulators().lobe, Access::ComputeRead));
                bound.push(lobes);
                let (uses, descriptors) = bind(&bound);
                list.pass(name, &uses, |cmd| {
                    let level = if let Step::Mip = step { push.level } else { push.leaf_level };
                    let edge = (1u32 << level).div_ceil(DENSE_GROUP_EDGE);
                    let pipeline = match step {
                        Step::Mip => self.dense_mip(push.faces, push.face, from_leaves)?,
                        _ => self.dense[step as usize],
                    };
                    let pipeline = (pipeline, self.dense_layout);
                    dispatch(
                        &self.gpu,
                        cmd,
                        pipeline,
                        &descriptors,
                        bytemuck::bytes_of(&push),
                        Groups::Direct([edge; 3]),
                    );
                    Ok(())
                })
            }
        }
    }
}
