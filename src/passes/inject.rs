//! Light injection (`glsl/inject_light_*.comp`, the body in `glsl/inject_light_body.glsl`):
//! every texel of a light's light-view maps that sees a surface adds the radiance that surface
//! reflects, ρ/π · E, to the finest voxel holding its world position, with 64-bit fixed-point
//! atomics; a resolve pass divides
//! ([`crate::passes::radiance`]).
//!
//! **Averaged by area**: each texel is weighted by the surface area it stands for
//! (d² cos³(off-axis) / cos(incidence) for perspective views, 1 / cos(incidence) for orthographic
//! ones, the cosine floored at `INJECTION_MIN_COSINE` = 0.05), so a voxel holds the
//! area-weighted mean radiance of its lit surface whatever the map resolution, and a voxel lit by
//! several views is not counted twice.
//!
//! **Lit-side lobes** (octree, [`crate::gi::RenderSettings::lit_side_lobes`]): each texel also
//! adds its surface normal, weighted like its radiance (by the mean of its channels), to three
//! lobe sums of its voxel, which the resolve turns into the leaf's lit-side lobe
//! ([`crate::passes::radiance`]); in fixed point these are signed, in two's complement.
//!
//! **Only the texels that can see the grid**: each view's pass covers the rectangle the target
//! grid's eight corners project to, a texel wider each side
//! ([`crate::gi::GpuLightView::texels_seeing`]); the whole map where the grid reaches behind a
//! perspective view's eye, and no pass where it lies wholly behind or beside the view. Texels in
//! the rectangle whose surface lies outside the volume, or whose voxel the structure does not
//! hold, are skipped and counted. Each texel finds its leaf by walking the octree from the root
//! through a texel buffer of child words; the count of lit texels is added once per subgroup.
//!
//! What every invocation of a pass reads at one index (the light and light-view tables, the
//! octree's level ranges) comes from uniform blocks, not storage buffers: llvmpipe loads a
//! storage buffer at a push-constant index once per invocation and a uniform block once per
//! vector. The view table is a block of `MAX_LIGHT_VIEWS` = 96 views (16,896 bytes, a device
//! requirement above Vulkan's guaranteed 16 KiB).
//!
//! **Fixed-point sums** (both structures): 64-bit integers, whose totals do not depend on the
//! order the atomics add in, so the same frame is the same to the bit on every run and device
//! scheduling. Each light's scales put one texel's largest possible contribution at
//! `FIXED_SUM_TEXEL_LIMIT` = 2³² units (radiance × weight is at most ρ/π · I, since a point
//! light's 1/d² falls against the weight's d² and the incidence cosine against its inverse), so
//! every map's sums stay below 2⁶². One set is injected and resolved light by light, each in its
//! own units; an octree with dynamic objects keeps one set per light view
//! ([`crate::gi::RenderSettings::view_sums`]), so a move can take a view's old contribution out
//! exactly and add the new one ([`crate::gi`]'s dynamic objects). The dense grid's sums are per
//! voxel of the whole grid: 32 bytes a voxel (56 with lit-side lobes), twice what float sums
//! took, whose totals followed the atomics' order.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::Result;
use crate::gpu_constants::{INJECT_MARK_CHANGED, INJECT_TAKE_BACK, PIXEL_GROUP_EDGE, RADIANCE_LIT_SIDE_LOBES};
use crate::passes::light_view::LightBuffers;
use crate::passes::radiance::{RadiancePush, RadianceTarget};
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Access, Buffer, Gpu, PassList, Use};

/// Counters of one radiance update; twin of `InjectStats` in glsl/radiance_types.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InjectStats {
    /// Injection-map texels that saw a surface (of the rectangles the passes covered).
    pub texels: u32,
    /// ... whose surface lies outside the voxel grid.
    pub outside_volume: u32,
    /// ... whose voxel (and its neighbours along the normal) is empty.
    pub missed_voxel: u32,
    /// ... whose fixed-point contribution reached `FIXED_SUM_TEXEL_LIMIT` and was clamped
    /// (none while the light's bounds hold; see `fixed_sum_scales` in the renderer).
    pub sums_clamped: u32,
}

/// Adds the radiance every texel of the light-view injection maps sees to the voxel holding it
/// (atomics, area-weighted).
pub struct InjectPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    /// Into the octree's fixed-point sums.
    octree: (vk::Pipeline, vk::PipelineLayout),
    dense: (vk::Pipeline, vk::PipelineLayout),
}

impl InjectPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let (uniform, storage) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::STORAGE_BUFFER);
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let mut objects = PassObjects::new(gpu);
        let common = [uniform, uniform, sampled, sampled, sampled, storage, storage, storage, storage, storage];
        // Last: the lit-side lobe sums.
        let octree_bindings =
            compute_bindings(&[&common[..], &[uniform, vk::DescriptorType::STORAGE_TEXEL_BUFFER, storage]].concat());
        let dense_bindings = compute_bindings(&[&common[..], &[vk::DescriptorType::STORAGE_IMAGE, storage]].concat());
        let push = size_of::<RadiancePush>() as u32;
        let octree_set = objects.push_set_layout(&octree_bindings)?;
        let octree_layout = objects.compute_layout(&[octree_set], push)?;
        let dense_set = objects.push_set_layout(&dense_bindings)?;
        let dense_layout = objects.compute_layout(&[dense_set], push)?;
        let octree = (objects.compute(octree_layout, shaders::INJECT_LIGHT_OCTREE_COMP)?, octree_layout);
        let dense = (objects.compute(dense_layout, shaders::INJECT_LIGHT_DENSE_COMP)?, dense_layout);
        Ok(Self { gpu: gpu.clone(), _objects: objects, octree, dense })
    }

    /// A counter buffer for [`InjectPass::record`], readable by the host.
    pub fn stats_buffer(gpu: &Arc<Gpu>) -> Result<Buffer> {
        Buffer::new(
            gpu,
            "inject stats",
            size_of::<InjectStats>() as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )
    }

    /// Zeroes `stats` before a radiance update's first injection.
    pub fn record_reset(&self, list: &mut PassList<'_>, stats: &Buffer) -> Result<()> {
        let device = &self.gpu.device;
        list.pass("inject: reset counters", &[Use::buffer(stats, Access::TransferWrite)], |cmd| {
            // SAFETY: the buffer was created with TRANSFER_DST.
            unsafe { device.cmd_fill_buffer(cmd, stats.raw, 0, vk::WHOLE_SIZE, 0) };
            Ok(())
        })
    }

    /// Injects the texels `[first x, first y, end x, end y]` of the light view `push.view` of
    /// light `push.light` into the accumulators of `target` (set `push.sum_set`), counting into
    /// `stats`; with the flag `INJECT_TAKE_BACK` (fixed-point sums) takes their contributions
    /// back out, with `INJECT_MARK_CHANGED` grows the box of changed leaves.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        target: RadianceTarget<'_>,
        lights: LightBuffers<'_>,
        stats: &Buffer,
        push: RadiancePush,
        texels: [u32; 4],
    ) -> Result<()> {
        let maps = lights.maps;
        let (Some(normal), Some(base)) = (&maps.normal, &maps.base) else {
            return Err(crate::Error::InvalidArgument(
                "light injection needs the light-view normal and colour maps".into(),
            ));
        };
        let accumulators = target.accumulators().buffers();
        let nearest = maps.nearest_sampler();
        let mut bound = vec![
            Bound::host_uniform(lights.lights),
            Bound::host_uniform(lights.views),
            Bound::sampled(maps.injection_depth_image(), nearest),
            Bound::sampled(normal, nearest),
            Bound::sampled(base, nearest),
            Bound::storage_buffer(stats, Access::ComputeWrite),
        ];
        bound.extend(accumulators.map(|sums| Bound::storage_buffer(sums, Access::ComputeWrite)));
        // Reached by address: the box of changed leaves.
        let changed = target.accumulators().changed.as_ref();
        let by_address = changed.map(|box_| Use::buffer(box_, Access::ComputeWrite));
        let pipeline = match target {
            RadianceTarget::Octree { octree, .. } => {
                bound.push(Bound::uniform(octree.state_buffer()));
                bound.push(Bound::texels(octree.child_word_texels(), octree.node_buffer(), Access::ComputeRead));
                self.octree
            }
            RadianceTarget::Dense { voxels, .. } => {
                let occupancy = voxels.occupancy_image().ok_or_else(|| {
                    crate::Error::InvalidArgument("dense light injection needs a dense voxel grid".into())
                })?;
                bound.push(Bound::storage_image(occupancy, Access::ComputeRead));
                self.dense
            }
        };
        bound.push(Bound::storage_buffer(&target.accumulators().lobe, Access::ComputeWrite));
        let lobe_flag = if target.lit_side_lobes() { RADIANCE_LIT_SIDE_LOBES } else { 0 };
        let push = RadiancePush { flags: push.flags | lobe_flag, ..push };
        let (mut uses, descriptors) = bind(&bound);
        uses.extend(by_address);
        let take_back = push.flags & INJECT_TAKE_BACK != 0;
        if push.flags & (INJECT_TAKE_BACK | INJECT_MARK_CHANGED) != 0 && target.accumulators().changed.is_none() {
            return Err(crate::Error::InvalidArgument(
                "only injection sums kept per light view can take contributions back out or mark what changed".into(),
            ));
        }
        let verb = if take_back { "take back" } else { "inject" };
        let name = format!("{verb} light {} view {}", push.light, push.view);
        list.pass(&name, &uses, |cmd| {
            let [first_x, first_y, end_x, end_y] = texels.map(|t| t.min(push.map_size));
            let changed_box = target.accumulators().changed_box_address()?;
            let push = RadiancePush { first_texel: [first_x, first_y], changed_box, ..push };
            let groups =
                Groups::covering(end_x.saturating_sub(first_x), end_y.saturating_sub(first_y), PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, pipeline, &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }
}
