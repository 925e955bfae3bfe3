//! Light bounced between the voxels (`glsl/bounce_octree.comp`), for
//! [`crate::gi::RenderSettings::bounces`] above 1: after the radiance update has injected the
//! lights and added the emission, the leaves' direct light is kept apart
//! ([`crate::passes::radiance::DirectLight`]), and each further bounce is one pass over the
//! octree's leaves followed by the radiance filter up the levels.
//!
//! **A bounce.** The occupied leaves gather the light of the bounce before with the frame's
//! diffuse cone layout (the same cones, step, offset and maximum distance as the G-buffer's
//! pixels) through the filtered radiance, kernels clipped above their plane as the diffuse pass
//! clips them (so a leaf never gathers its own light), the sky included where a cone leaves the
//! volume. A leaf's radiance becomes L = L_direct + ρ Σ_k w_k L_k: ρ/π · E of the gathered
//! light, the Lambertian reflection the G-buffer's pixels get, with ρ and the normal the leaf's
//! fragments' means (kept by the octree, [`crate::gi::VoxelSettings::leaf_surfaces`]). Its
//! lit-side lobe gains the normal weighted like that light, so the reflected light faces the
//! side it leaves from. A leaf whose fragments face opposite ways (mean normal shorter than
//! `BOUNCE_MIN_NORMAL_LENGTH`) keeps its direct light.
//!
//! **One gather per tile and facing.** Irradiance varies slowly along a surface, and the 8
//! leaves of a tile (siblings, 2 voxels wide) mostly lie on one: the pass runs one invocation
//! per node of the level above the leaves, groups its tile's leaves whose normals lie within
//! `BOUNCE_SHARED_NORMAL_COS` of each other, and traces once per group, from `cone_offset`
//! voxels above its frontmost leaf along its mean normal. A wall's tile traces once for its 4
//! (or, two voxels thick, 8) leaves; an edge's or a thin wall's two sides trace apart. With
//! interleaved cones neighbouring tiles take different copies of the layout (the tile's cell
//! picks one), so the filter up the levels averages 16 copies as the diffuse filter does for
//! pixels.
//!
//! **When it runs.** N bounces are N − 1 such passes, each with its filter, recorded with the
//! radiance update (after a light change) and again whenever the sky or the cone settings change
//! (from the kept direct light, without injecting again); a steady frame records none. The
//! series is bounded: the light after N bounces is at most N times the brightest direct light
//! where ρ = 1, and with ρ < 1 it converges (`tests/gi_bounces.rs`, a white furnace).
//! The dynamic objects' own voxels keep their direct light (they have no leaf surfaces): light
//! bounces off the static structure alone, and it sees the objects as occluders and sources.
//! The dense grid has no bounces.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result};
use crate::passes::cone_trace::{ConePush, StandIns, TracedStructure};
use crate::passes::octree::{Octree, OctreeState};
use crate::passes::radiance::OctreeRadiance;
use crate::passes::sky::SkyTexture;
use crate::shaders;
use crate::vk::pipeline::specialized_compute_pipeline;
use crate::vk::pipeline::{Bound, Groups, LazyPipelines, PassObjects, compute_bindings, dispatch};
use crate::vk::{Access, Buffer, Gpu, PassList, Use};

/// Push constants of the bounce pass: the cone passes' block, then the leaves' arrays by
/// address; twin of `ConePush` with `VOXGI_BOUNCE_PUSH` in glsl/cone_push.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BouncePush {
    /// What the cones trace (see [`ConePush::for_structure`]).
    pub cone: ConePush,
    /// Device address of the octree's tile cells.
    pub node_cells: u64,
    /// Device address of the leaves' surfaces ([`Octree::leaf_surface_address`]).
    pub leaf_surfaces: u64,
    /// Device address of the leaves' direct light.
    pub leaf_direct: u64,
    /// Device address of the leaves' direct lit-side lobes.
    pub lobe_direct: u64,
    /// Device address of the leaf radiance the pass writes.
    pub leaf_radiance: u64,
    /// Device address of the leaf lobes the pass writes.
    pub leaf_lobes: u64,
}

/// The bounce pipelines. Create once per device.
pub struct BouncePass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    /// One per traced layout ([`ConePush::specialization`]), compiled on first use.
    pipelines: LazyPipelines<[u32; 7]>,
    stand_ins: StandIns,
}

impl BouncePass {
    /// Compiles the pass's layout; its pipelines are compiled the first time they trace.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let mut objects = PassObjects::new(gpu);
        // The frame, the cone layouts and the octree's state, then what the cones trace
        // (TracedStructure::bind without outputs): the structure, the dynamic lattice, the
        // opacity bricks of packed radiance, the dense occupancy (unread) and the sky.
        let traced = [sampled, sampled, sampled, vk::DescriptorType::STORAGE_IMAGE, sampled];
        let set = objects.push_set_layout(&compute_bindings(&[&[uniform, storage, uniform][..], &traced].concat()))?;
        let layout = objects.compute_layout(&[set], size_of::<BouncePush>() as u32)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            layout,
            pipelines: LazyPipelines::new(gpu),
            stand_ins: StandIns::new(gpu)?,
        })
    }

    /// Copies the leaves' radiance and lobes, which the update has just injected and emitted,
    /// into `radiance`'s direct light, which every bounce starts from.
    pub fn record_keep_direct(&self, list: &mut PassList<'_>, radiance: &OctreeRadiance) -> Result<()> {
        let direct = kept_direct(radiance)?;
        let copies = [(&radiance.leaf_radiance, &direct.radiance), (&radiance.leaf_lobes, &direct.lobes)];
        self.record_copies(list, "bounces: keep the direct light", copies)
    }

    /// Copies `radiance`'s kept direct light back into its leaves (bounce 1), for bounces
    /// gathered anew when the sky or the cones changed but the lights did not.
    pub fn record_restore_direct(&self, list: &mut PassList<'_>, radiance: &OctreeRadiance) -> Result<()> {
        let direct = kept_direct(radiance)?;
        let copies = [(&direct.radiance, &radiance.leaf_radiance), (&direct.lobes, &radiance.leaf_lobes)];
        self.record_copies(list, "bounces: restore the direct light", copies)
    }

    fn record_copies(&self, list: &mut PassList<'_>, name: &str, copies: [(&Buffer, &Buffer); 2]) -> Result<()> {
        let mut uses = Vec::new();
        for (from, to) in copies {
            uses.extend([Use::buffer(from, Access::TransferRead), Use::buffer(to, Access::TransferWrite)]);
        }
        let device = &self.gpu.device;
        list.pass(name, &uses, |cmd| {
            for (from, to) in copies {
                let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size: from.size.min(to.size) };
                // SAFETY: both are device arrays (TRANSFER_SRC and TRANSFER_DST usage) at least
                // `size` long, distinct buffers.
                unsafe { device.cmd_copy_buffer(cmd, from.raw, to.raw, &[region]) };
            }
            Ok(())
        })
    }

    /// Records bounce `bounce` (2 for the first that this pass adds): every leaf of `octree`
    /// gathers the filtered radiance `structure` holds with the cones of `frame` and `cones`
    /// and writes its direct light plus what it reflects of it into `radiance`'s leaves. The
    /// caller filters them up the levels before the next bounce or the frame's cones.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        bounce: u32,
        (frame, cones): (&Buffer, &Buffer),
        octree: &Octree,
        radiance: &OctreeRadiance,
        structure: TracedStructure<'_>,
        sky: Option<&SkyTexture>,
    ) -> Result<()> {
        let direct = kept_direct(radiance)?;
        if !octree.keeps_surfaces() {
            return Err(Error::InvalidArgument(
                "light bounced between the voxels needs the leaves' surfaces: build the scene with \
                 VoxelSettings::leaf_surfaces"
                    .into(),
            ));
        }
        let head = [Bound::host_uniform(frame), Bound::host_storage(cones), Bound::uniform(octree.state_buffer())];
        let (mut uses, descriptors) = structure.bind(&head, &[], &self.stand_ins, sky);
        // The tree's reads include the leaves' words, which hold their surfaces.
        uses.extend(octree.read_uses());
        uses.extend([
            Use::buffer(&direct.radiance, Access::ComputeRead),
            Use::buffer(&direct.lobes, Access::ComputeRead),
            Use::buffer(&radiance.leaf_radiance, Access::ComputeWrite),
            Use::buffer(&radiance.leaf_lobes, Access::ComputeWrite),
        ]);
        let push = BouncePush {
            cone: ConePush::for_structure(&structure, true, sky.is_some()),
            node_cells: octree.node_cell_address(),
            leaf_surfaces: octree.leaf_surface_address(),
            leaf_direct: direct.radiance.device_address()?,
            lobe_direct: direct.lobes.device_address()?,
            leaf_radiance: radiance.leaf_radiance.device_address()?,
            leaf_lobes: radiance.leaf_lobes.device_address()?,
        };
        let constants = push.cone.specialization();
        let pipeline = self.pipelines.get(constants, || {
            specialized_compute_pipeline(&self.gpu, self.layout, shaders::BOUNCE_OCTREE_COMP, &constants)
        })?;
        // One invocation per node of the level above the leaves: each gathers for its tile.
        let parents = octree.leaf_level.checked_sub(1).ok_or_else(|| {
            Error::InvalidArgument("light bounced between the voxels needs an octree of two levels or more".into())
        })?;
        let groups = Groups::Indirect(octree.state_buffer(), OctreeState::level_dispatch_offset(parents));
        list.pass(&format!("bounces: bounce {bounce}"), &uses, |cmd| {
            dispatch(&self.gpu, cmd, (pipeline, self.layout), &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }
}

/// `radiance`'s kept direct light, or why it has none.
fn kept_direct(radiance: &OctreeRadiance) -> Result<&crate::passes::radiance::DirectLight> {
    radiance.direct.as_deref().ok_or_else(|| {
        Error::InvalidArgument("bounces need radiance storage that keeps the direct light (made for bounces)".into())
    })
}
