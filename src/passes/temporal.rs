//! The temporal filter (`glsl/temporal.comp`, [`crate::gi::RenderSettings::temporal_blend`]):
//! AO and indirect light blended over frames, so that what changes from one frame to the next
//! without the scene changing (a pixel's cones meeting other voxels as the camera creeps, the
//! interleaved cone copies landing on other surface points) averages out.
//!
//! Each pixel's surface point is projected into the history's view, and the four history
//! pixels around it count bilinearly where the surface they stored lies within
//! `TEMPORAL_PLANE_TOLERANCE` voxels of the point's tangent plane; where less than
//! `TEMPORAL_MIN_WEIGHT` of the bilinear weight is found (an uncovered surface, a silhouette, a
//! dynamic object that moved), the pixel starts anew from this frame's value. The history is
//! then clamped, channel by channel, into the range of this frame's values over the pixel's
//! 3×3 neighbours that see a surface (the neighbourhood clamp of temporal antialiasing): a
//! change larger than the frame's local variation (a lamp switched or moved far, an object's
//! shadow leaving a wall) is taken within a frame instead of fading in, while the
//! frame-to-frame jitter of a creeping view, which stays inside that range, is still averaged.
//! The filtered value is clamped history + blend · (new − clamped history); the temporal study
//! (`voxgi bench --what flicker`) measures both the change left and the error against the
//! reference. A still camera takes each pixel's own history unresampled, so a still frame stays
//! the same to the bit. The pass writes the next history and copies it over the frame's
//! diffuse image (it reads that image's neighbours, so it does not write it in place).
//!
//! The history is the targets' own ([`crate::gi::FrameTargets`]): with N frames in flight each
//! set of targets blends with the frame it drew N frames before, reprojected from that frame's
//! camera.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::gbuffer::GBuffer;
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Access, Buffer, Gpu, Image, PassList, Use};

/// The temporal filter's push constants; twin of `TemporalPush` in glsl/temporal.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TemporalPush {
    /// World to clip of the frame the history holds.
    pub history_view_proj: [[f32; 4]; 4],
    /// The new frame's weight, in (0, 1].
    pub blend: f32,
    /// `TEMPORAL_*` bits.
    pub flags: u32,
    /// Padding to the GLSL block's size.
    pub pad0: u32,
    /// Padding to the GLSL block's size.
    pub pad1: u32,
}

/// One frame's history: the filtered AO and indirect light (RGBA32F, as the frame's diffuse
/// image) and the surface each pixel saw (xyz world position, w 1 where it saw one).
pub struct HistoryImages {
    /// rgb indirect light, a AO.
    pub diffuse: Image,
    /// xyz world position, w 1 where the pixel saw a surface.
    pub surface: Image,
}

/// Blends the frame's AO and indirect light with its history. Create once per device.
pub struct TemporalPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl TemporalPass {
    /// Compiles the pass's pipeline from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let storage = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let set_layout = objects.push_set_layout(&compute_bindings(&[
            vk::DescriptorType::UNIFORM_BUFFER,
            sampled,
            sampled,
            storage,
            storage,
            storage,
            storage,
            storage,
        ]))?;
        let layout = objects.compute_layout(&[set_layout], size_of::<TemporalPush>() as u32)?;
        let pipeline = objects.compute(layout, shaders::TEMPORAL_COMP)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipeline })
    }

    /// Records the filter of `diffuse` (the frame's RGBA32F AO and indirect light) with
    /// `history` (read only where `push.flags` says it holds a frame), writing the filtered
    /// frame and its surfaces into `next`, then copies the filtered frame over `diffuse`.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        gbuffer: &GBuffer,
        diffuse: &Image,
        (history, next): (&HistoryImages, &HistoryImages),
        push: TemporalPush,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::storage_read(diffuse),
            Bound::storage_read(&history.diffuse),
            Bound::storage_read(&history.surface),
            Bound::storage_overwritten(&next.diffuse),
            Bound::storage_overwritten(&next.surface),
        ]);
        list.pass("temporal filter", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (self.pipeline, self.layout), &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })?;
        let copied = [Use::image(&next.diffuse, Access::TransferRead), Use::image(diffuse, Access::TransferWrite)];
        list.pass("temporal filter: copy", &copied, |cmd| {
            let layers = vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1);
            let region = vk::ImageCopy::default()
                .src_subresource(layers)
                .dst_subresource(layers)
                .extent(vk::Extent3D { width: gbuffer.width, height: gbuffer.height, depth: 1 });
            let (from, to) = (next.diffuse.layout(), diffuse.layout());
            // SAFETY: both images are the G-buffer's size, in the layouts the list put them in.
            unsafe { self.gpu.device.cmd_copy_image(cmd, next.diffuse.raw, from, diffuse.raw, to, &[region]) };
            Ok(())
        })
    }
}
