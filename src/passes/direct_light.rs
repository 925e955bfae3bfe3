//! Direct light (`glsl/direct_light_body.glsl`): at every G-buffer pixel, Lambertian ρ/π · E
//! from every light, shadowed by 2×2 hardware PCF on the light-view depth maps. The bias is a
//! normal offset alone: the receiver moves `SHADOW_NORMAL_OFFSET_TEXELS` = 1.5 shadow texels (the
//! texel's world size at the receiver's depth) along its normal before the lookup; no depth bias.
//!
//! # Soft shadows
//!
//! With [`crate::gi::RenderSettings::soft_shadows`] the pass shadows a light with a size
//! ([`crate::scene::Light::size`]) by a cone instead, towards the light's centre with the half-angle the light subtends (half a
//! sun's angular diameter; asin(r / d) for a sphere of radius r at distance d), through the
//! voxels' directional opacity and the dynamic objects' (the structure AO traces), to the
//! sphere's near side or out of the volume:
//!
//! - It starts `cone_offset` voxels along the normal and `SHADOW_CONE_LIGHT_OFFSET` = 2 more
//!   towards the light, its kernels clipped to stay above the surface as the diffuse cones'
//!   are ([`crate::passes::cone_trace`]); where even the finest would reach below it, it
//!   probes the leaves instead. Without the offset towards the light, a point beside a crease
//!   took the other wall into its first kernels.
//! - It samples the mip of a cone `SHADOW_CONE_WIDENING` = π/2 wider than the light's: across
//!   an edge a trilinear kernel's tent is that much steeper than a disk's covered fraction.
//! - Its opacity is coverage, not density: each occluder (a run of samples above
//!   `SHADOW_CONE_GAP_OPACITY`) passes one minus its largest sample, and separate occluders
//!   multiply; compositing every sample would count a thick occluder once per voxel of depth.
//!   Steps are `SHADOW_CONE_STEP` = 0.25 of the cone's width.
//!
//! The visibility is that transmittance (rescaled so that the march's stop opacity is none)
//! times the share of the light's cone above the surface's plane (two spherical caps' overlap;
//! the surface hides the rest, as in the reference). The light's shape shades nothing else: a
//! surface that sees it all gets the punctual light's irradiance. Lights of no size keep their
//! shadow maps. A penumbra is at least a voxel wide, the conservative voxels make occluders a
//! voxel larger, and occluders nearer the receiver than the start offset go unseen.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::cone_trace::{ConePush, StandIns, TracedStructure};
use crate::passes::gbuffer::GBuffer;
use crate::passes::light_view::LightBuffers;
use crate::shaders;
use crate::vk::pipeline::{
    Bound, Groups, LazyPipelines, PassObjects, bind, compute_bindings, dispatch, specialized_compute_pipeline,
};
use crate::vk::{Buffer, Gpu, Image, PassList};

/// Shades every G-buffer pixel with every light, shadowed by the shadow maps (2×2 PCF) or, for
/// lights with a size, by cones.
pub struct DirectLightPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    soft_layout: vk::PipelineLayout,
    /// Compiled the first time a structure variant and traced layout meet, then kept.
    soft_pipelines: LazyPipelines<(bool, [u32; 7])>,
}

impl DirectLightPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let mut objects = PassObjects::new(gpu);
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let (uniform, image) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::STORAGE_IMAGE);
        let head = [uniform, uniform, uniform, sampled, sampled, sampled, sampled];
        let set_layout = objects.push_set_layout(&compute_bindings(&[&head[..], &[image]].concat()))?;
        let layout = objects.compute_layout(&[set_layout], 0)?;
        let pipeline = objects.compute(layout, shaders::DIRECT_LIGHT_COMP)?;
        // The head, then the traced structure in the cone passes' order (TracedStructure::bind).
        let traced = [sampled, image, sampled, sampled, image, sampled];
        let soft_set = objects.push_set_layout(&compute_bindings(&[&head[..], &traced].concat()))?;
        let soft_layout = objects.compute_layout(&[soft_set], size_of::<ConePush>() as u32)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            layout,
            pipeline,
            soft_layout,
            soft_pipelines: LazyPipelines::new(gpu),
        })
    }

    /// Records the direct light of `gbuffer` into `output` (RGBA32F).
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        lights: LightBuffers<'_>,
        gbuffer: &GBuffer,
        output: &Image,
    ) -> Result<()> {
        let (uses, descriptors) =
            bind(&[&head(frame, &lights, gbuffer)[..], &[Bound::storage_overwritten(output)]].concat());
        let uses = [uses, gbuffer.hand_back_uses()].concat();
        list.pass("direct light", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (self.pipeline, self.layout), &descriptors, &[], groups);
            Ok(())
        })
    }

    /// Records the direct light of `gbuffer` into `output` (RGBA32F), the lights with a size
    /// shadowed by cones through `structure`'s opacity (see the module documentation), with the
    /// cone passes' `stand_ins` bound where an input is absent.
    pub(crate) fn record_soft(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        lights: LightBuffers<'_>,
        gbuffer: &GBuffer,
        (structure, stand_ins): (TracedStructure<'_>, &StandIns),
        output: &Image,
    ) -> Result<()> {
        let head = head(frame, &lights, gbuffer);
        let (mut uses, descriptors) = structure.bind(&head, &[output], stand_ins, None);
        uses.extend(gbuffer.hand_back_uses());
        list.pass("direct light: cone-traced soft shadows", &uses, |cmd| {
            let push = ConePush::for_structure(&structure, false, false);
            let constants = push.specialization();
            let octree = structure.octree.is_some();
            let pipeline = self.soft_pipelines.get((octree, constants), || {
                let spirv =
                    if octree { shaders::DIRECT_LIGHT_SOFT_OCTREE_COMP } else { shaders::DIRECT_LIGHT_SOFT_DENSE_COMP };
                specialized_compute_pipeline(&self.gpu, self.soft_layout, spirv, &constants)
            })?;
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (pipeline, self.soft_layout), &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }
}

/// The bindings both variants start with: the frame, the light tables, the G-buffer's depth,
/// normal and base colour, the shadow maps.
fn head<'a>(frame: &'a Buffer, lights: &LightBuffers<'a>, gbuffer: &'a GBuffer) -> [Bound<'a>; 7] {
    let nearest = gbuffer.sampler();
    [
        Bound::host_uniform(frame),
        Bound::host_uniform(lights.lights),
        Bound::host_uniform(lights.views),
        Bound::sampled(&gbuffer.depth, nearest),
        Bound::sampled(&gbuffer.normal, nearest),
        Bound::sampled(&gbuffer.base, nearest),
        Bound::sampled(&lights.maps.depth, lights.maps.shadow_sampler()),
    ]
}
