//! The octree's brick pool: a 3³ brick per node above the leaves in 3D images that share one
//! layout (`BRICK_POOL_WIDTH`² bricks per layer), so sampling inside a node is one hardware
//! trilinear fetch (`glsl/octree_bricks.comp` fills them, `glsl/octree_sample.glsl` reads them).
//! Every octree has the directional opacity bricks (RGBA8: what a ray along x, y and z sees, the
//! same along +a and −a), which AO cones read; the radiance bricks ([`crate::passes::radiance`])
//! are laid out alike. Albedo, emission (for scenes that emit) and normal bricks exist only on
//! request ([`crate::gi::VoxelSettings::attribute_bricks`], `normals`), for callers that sample
//! them; the GI frame reads none of them.
//!
//! Samples sit at a node's corners, edge and face midpoints and centre (Crassin et al. 2011).
//! Each is the mean of the 8 cells of the level below that meet at that point (premultiplied
//! albedo and emission; the opacity-weighted mean direction for normals), so two nodes sharing a
//! face hold the same values on it and trilinear filtering is continuous across nodes; regions
//! the octree never subdivided read as empty, and so do cells outside the grid, except to the
//! directional opacity, which takes the nearest cell inside the grid along every axis but the
//! one it composites along (the grid's edge in [`crate::passes::radiance`]). The finest bricks
//! (level leaf − 1) interpolate between voxel corners. Corner samples instead of 2³ + borders keep a brick at 27 texels with
//! no neighbour copy pass: shared samples are computed, not copied.
//!
//! One invocation fills one brick: it finds the node's 26 same-level neighbours, each walked from
//! the ancestor it shares with the node (`glsl/octree_neighbours.glsl`: one or two steps for
//! most), reads the 4³ cells of the level below as their children and computes the 27 samples.
//! Its loops are unrolled so every index into the 4³ block is a constant and the block stays in
//! registers. A workgroup per brick sharing the block in shared memory was 2× slower on
//! lavapipe, whose barriers are expensive.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu_constants::{BRICK_ALBEDO, BRICK_EMISSION, BRICK_NORMAL, BRICK_POOL_WIDTH, BRICK_SIZE};
use crate::passes::octree::{Octree, OctreeBuilder, OctreePush, OctreeState};
use crate::passes::sampling::{ProbePipeline, VoxelSampler, run_probes};
use crate::shaders;
use crate::vk::pipeline::{
    PassObjects, allocate_sets, binding, compute_bindings, descriptor_pool, push_descriptors, sampler,
};
use crate::vk::{Access, Gpu, Image, PassList, Use};

/// Pipelines that fill and probe brick pools.
pub struct BrickBuilder {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    pool_set_layout: vk::DescriptorSetLayout,
    probe_set_layout: vk::DescriptorSetLayout,
    fill_layout: vk::PipelineLayout,
    probe_layout: vk::PipelineLayout,
    fill: vk::Pipeline,
    probe: vk::Pipeline,
}

/// Which of a pool's brick images.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BrickAttribute {
    /// Premultiplied albedo and opacity.
    Albedo,
    /// Opacity-weighted mean normal (n * 0.5 + 0.5) and opacity.
    Normal,
    /// Premultiplied emission and opacity (relative to the scene's emission scale).
    Emission,
}

/// Which brick images a pool holds besides the directional opacity (which cone tracing reads).
/// The GI frame reads none of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BrickImages {
    /// Premultiplied albedo and opacity ([`BrickBuilder::sampler`] samples them).
    pub albedo: bool,
    /// Mean normals.
    pub normal: bool,
    /// Only useful for scenes with emitters.
    pub emission: bool,
}

/// The brick images of one octree, one texel layout for all.
pub struct BrickPool {
    gpu: Arc<Gpu>,
    /// Bricks the pool holds: one per node above the leaf level.
    pub bricks: u32,
    /// Texels of one single-face brick image (the layout every image shares; images with
    /// several faces lay them side by side along x).
    pub extent: vk::Extent3D,
    /// Premultiplied albedo and opacity (RGBA8), when asked for.
    pub albedo: Option<Image>,
    /// Mean normals, when asked for.
    pub normal: Option<Image>,
    /// Emission, when asked for (scenes with emitters).
    pub emission: Option<Image>,
    /// Directional opacity (RGBA8): what a ray along x, y and z sees, in red, green and blue
    /// (the same along +a and -a; see glsl/opacity.glsl).
    pub opacity: Image,
    /// A one-texel RGBA8 image bound in place of the RGBA8 images the pool lacks (the fill
    /// writes none of them).
    placeholder: Image,
    sampler: vk::Sampler,
    descriptor_pool: vk::DescriptorPool,
    fill_set: vk::DescriptorSet,
}

impl BrickBuilder {
    /// Compiles the brick fill, sharing the octree build's descriptor layout.
    pub fn new(gpu: &Arc<Gpu>, octree_builder: &OctreeBuilder) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let mut objects = PassObjects::new(gpu);
        let pool_set_layout = objects.set_layout(
            &(0..4).map(|i| binding(i, vk::DescriptorType::STORAGE_IMAGE, 1, compute)).collect::<Vec<_>>(),
        )?;
        let probe_set_layout = objects.set_layout(&compute_bindings(&[
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        ]))?;
        let push = size_of::<OctreePush>() as u32;
        let fill_layout = objects
            .compute_layout(&[octree_builder.set_layout, pool_set_layout, octree_builder.texel_set_layout], push)?;
        let probe_layout = objects.compute_layout(&[octree_builder.set_layout, probe_set_layout], push)?;
        let fill = objects.compute(fill_layout, shaders::OCTREE_BRICKS_COMP)?;
        let probe = objects.compute(probe_layout, shaders::OCTREE_PROBE_COMP)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            pool_set_layout,
            probe_set_layout,
            fill_layout,
            probe_layout,
            fill,
            probe,
        })
    }

    /// Records the filling of `pool` from `octree`, whose build was recorded before: one pass
    /// of `list` per level.
    pub fn record(&self, list: &mut PassList<'_>, octree: &Octree, pool: &BrickPool) -> Result<()> {
        let device = &self.gpu.device;
        let brick_flags = if pool.albedo.is_some() { BRICK_ALBEDO } else { 0 }
            | if pool.emission.is_some() { BRICK_EMISSION } else { 0 }
            | if pool.normal.is_some() { BRICK_NORMAL } else { 0 };
        let texels = octree.texel_descriptors(None)?;
        for level in 0..octree.leaf_level {
            // Every used brick is rewritten (the rest stay zero); each level's bricks are its own,
            // but the list keeps levels apart so that each level's time is its own.
            let mut uses = octree.brick_fill_uses()?;
            uses.extend(pool.images().map(|image| Use::image(image, Access::ComputeWrite)));
            list.pass(&format!("octree L{level}: bricks"), &uses, |cmd| {
                let push = octree.push(level, brick_flags);
                let offset = OctreeState::level_dispatch_offset(level);
                // SAFETY: cmd is recording outside a render pass; the sets match the layout and
                // the indirect arguments lie inside the state buffer.
                unsafe {
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.fill);
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.fill_layout,
                        0,
                        &[octree.descriptor_set(), pool.fill_set],
                        &[],
                    );
                }
                push_descriptors(&self.gpu, cmd, vk::PipelineBindPoint::COMPUTE, (self.fill_layout, 2), &texels);
                // SAFETY: as above.
                unsafe {
                    device.cmd_push_constants(
                        cmd,
                        self.fill_layout,
                        vk::ShaderStageFlags::COMPUTE,
                        0,
                        bytemuck::bytes_of(&push),
                    );
                    device.cmd_dispatch_indirect(cmd, octree.state_buffer().raw, offset);
                }
                Ok(())
            })?;
        }
        Ok(())
    }

    /// The octree and its bricks behind the common [`VoxelSampler`] interface.
    pub fn sampler<'a>(&'a self, octree: &'a Octree, pool: &'a BrickPool) -> OctreeSampler<'a> {
        OctreeSampler { builder: self, octree, pool }
    }
}

/// [`VoxelSampler`] over an octree's brick pool.
pub struct OctreeSampler<'a> {
    builder: &'a BrickBuilder,
    octree: &'a Octree,
    pool: &'a BrickPool,
}

impl VoxelSampler for OctreeSampler<'_> {
    fn sample(&self, probes: &[[f32; 4]]) -> Result<Vec<[f32; 4]>> {
        let albedo = self.pool.albedo.as_ref().ok_or_else(|| {
            Error::InvalidArgument("sampling the octree's albedo needs a brick pool with albedo bricks".into())
        })?;
        let push = self.octree.push(0, 0);
        let sets = [self.octree.descriptor_set()];
        let probe = ProbePipeline {
            pipeline: self.builder.probe,
            layout: self.builder.probe_layout,
            leading_sets: &sets,
            probe_set_layout: self.builder.probe_set_layout,
            push: bytemuck::bytes_of(&push),
        };
        run_probes(&self.builder.gpu, probe, (albedo.view, self.pool.sampler), probes)
    }
}

impl BrickPool {
    /// A pool for `bricks` bricks (the octree's nodes above the leaf level) with the
    /// directional opacity and the `optional` images.
    pub fn new(gpu: &Arc<Gpu>, builder: &BrickBuilder, bricks: u32, optional: BrickImages) -> Result<Self> {
        let per_layer = BRICK_POOL_WIDTH * BRICK_POOL_WIDTH;
        let layers = bricks.max(1).div_ceil(per_layer);
        let depth = layers * BRICK_SIZE;
        let width = BRICK_POOL_WIDTH * BRICK_SIZE;
        let extent = vk::Extent3D { width, height: width, depth };
        // Bricks past the last node are never filled, but filtered fetches at the last brick's
        // edge reach into them.
        let image = |name: &str, faces: u32, format| {
            Image::zeroed_volume(
                gpu,
                name,
                vk::Extent3D { width: width * faces, ..extent },
                format,
                "brick pool side in texels",
                "maxImageDimension3D of the device (bricks stacked in layers, directional faces side by side)",
            )
        };
        let rgba8 = |wanted: bool, name: &str| -> Result<Option<Image>> {
            if wanted { image(name, 1, vk::Format::R8G8B8A8_UNORM).map(Some) } else { Ok(None) }
        };
        let albedo = rgba8(optional.albedo, "albedo bricks")?;
        let normal = rgba8(optional.normal, "normal bricks")?;
        let emission = rgba8(optional.emission, "emission bricks")?;
        let opacity = image("opacity bricks", 1, vk::Format::R8G8B8A8_UNORM)?;
        let placeholder = Image::zeroed_volume(
            gpu,
            "brick placeholder",
            vk::Extent3D { width: 1, height: 1, depth: 1 },
            vk::Format::R8G8B8A8_UNORM,
            "brick placeholder side in texels",
            "maxImageDimension3D of the device",
        )?;
        let sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        let descriptor_pool = match descriptor_pool(
            &gpu.device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 4 }],
        ) {
            Ok(pool) => pool,
            Err(e) => {
                // SAFETY: the sampler is unused.
                unsafe { gpu.device.destroy_sampler(sampler, None) };
                return Err(e);
            }
        };
        let mut pool = Self {
            gpu: gpu.clone(),
            bricks,
            extent,
            albedo,
            normal,
            emission,
            opacity,
            placeholder,
            sampler,
            descriptor_pool,
            fill_set: vk::DescriptorSet::null(),
        };
        pool.fill_set = allocate_sets(&gpu.device, descriptor_pool, &[builder.pool_set_layout])?[0];
        let storage = |image: &Image| {
            [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: image.view,
                image_layout: vk::ImageLayout::GENERAL,
            }]
        };
        // The fill pass writes no image the pool lacks; the placeholder fills those bindings.
        let or_placeholder = |image: &Option<Image>| storage(image.as_ref().unwrap_or(&pool.placeholder));
        let infos = [
            or_placeholder(&pool.albedo),
            or_placeholder(&pool.normal),
            or_placeholder(&pool.emission),
            storage(&pool.opacity),
        ];
        let writes: Vec<_> = infos
            .iter()
            .enumerate()
            .map(|(i, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(pool.fill_set)
                    .dst_binding(i as u32)
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the set and the views are alive and match the layout.
        unsafe { gpu.device.update_descriptor_sets(&writes, &[]) };
        Ok(pool)
    }

    /// Every image it holds.
    pub fn images(&self) -> impl Iterator<Item = &Image> {
        [
            Some(&self.opacity),
            self.albedo.as_ref(),
            self.normal.as_ref(),
            self.emission.as_ref(),
            Some(&self.placeholder),
        ]
        .into_iter()
        .flatten()
    }

    /// The pool's sampler: trilinear, clamped.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.images().map(Image::bytes).sum()
    }

    fn image(&self, attribute: BrickAttribute) -> Option<&Image> {
        match attribute {
            BrickAttribute::Albedo => self.albedo.as_ref(),
            BrickAttribute::Normal => self.normal.as_ref(),
            BrickAttribute::Emission => self.emission.as_ref(),
        }
    }

    /// One of the pool's images read back to the host: for tests.
    pub fn download(&self, attribute: BrickAttribute) -> Result<BrickData> {
        let image = self
            .image(attribute)
            .ok_or_else(|| Error::InvalidArgument(format!("this pool has no {attribute:?} bricks")))?;
        BrickData::read(image)
    }

    /// The directional opacity bricks read back to the host (x, y, z in the first three
    /// channels): for tests.
    pub fn download_opacity(&self) -> Result<BrickData> {
        BrickData::read(&self.opacity)
    }
}

impl Drop for BrickPool {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the pool is pending.
        unsafe {
            self.gpu.device.destroy_descriptor_pool(self.descriptor_pool, None);
            self.gpu.device.destroy_sampler(self.sampler, None);
        }
    }
}

/// The first texel of node `node`'s brick in a single-face brick image; twin of `brick_origin`
/// in glsl/octree_nodes.glsl.
pub fn brick_origin(node: u32) -> [u32; 3] {
    let w = BRICK_POOL_WIDTH;
    [node % w, (node / w) % w, node / (w * w)].map(|c| c * BRICK_SIZE)
}

/// A brick pool read back to the host.
pub struct BrickData {
    /// Texels of the pool image.
    pub extent: [u32; 3],
    /// Every texel, x fastest.
    pub texels: Vec<[u8; 4]>,
}

impl BrickData {
    fn read(image: &Image) -> Result<Self> {
        let e = image.extent;
        Ok(Self { extent: [e.width, e.height, e.depth], texels: image.download()? })
    }

    /// Sample (i, j, k) in 0..3 of the brick of `node`.
    pub fn sample(&self, node: u32, [i, j, k]: [u32; 3]) -> [f32; 4] {
        let origin = brick_origin(node);
        let [x, y, z] = [origin[0] + i, origin[1] + j, origin[2] + k];
        let texel = self.texels[(x + self.extent[0] * (y + self.extent[1] * z)) as usize];
        texel.map(|c| f32::from(c) / 255.0)
    }
}
