//! The GI frame in two steps: [`GiRenderer::record_frame`] first *prepares* (decides from the
//! output, the scene and the lights which passes run, with the reason for each one skipped, and
//! (re)allocates the light maps, radiance storage and frame targets that needs), then *records*
//! the frame as its list of passes: dynamic voxels → G-buffer → light views → direct light
//! (shadow maps, or cones for lights with a size) →
//! injection and radiance filter → bounces → cones (AO + indirect diffuse, specular) →
//! composite (→ exposure and display, with auto exposure). The passes that depend only on the
//! lights (light views, injection, filter) run only when the lights changed, the bounces when
//! those or the sky or the cones did; the pass list notes every skipped pass with its reason.

use std::sync::Arc;

use ash::vk;
use glam::{DMat4, DVec3};

use crate::error::{Error, Result};
use crate::gi::frame::{FrameConstants, FrameTargets, HistoryKey, Retired, TargetNeeds};
use crate::gi::lighting::Lighting;
use crate::gi::radiance_update::{Injection, RadianceUpdate, keeps_view_sums, radiance_target, radiance_target_of};
use crate::gi::scene_lighting::{BounceKey, Bounced, SceneLighting};
use crate::gi::settings::{Output, RenderSettings, SPECULAR_ROUGHNESS_CUTOFF};
use crate::gi::voxel_scene::{VoxelScene, VoxelStructure};
use crate::gpu_constants::{FRAME_CONE_AO_FALLOFF, FRAME_CONE_CLIP_KERNELS, FRAME_CONE_INTERLEAVED};
use crate::passes::composite::{CompositeInputs, CompositePass, Shown};
use crate::passes::cone_trace::{ConeTracePass, TracedStructure};
use crate::passes::dense_mips::GridEdge;
use crate::passes::diffuse_filter::DiffuseFilterPass;
use crate::passes::direct_light::DirectLightPass;
use crate::passes::display::DisplayPass;
use crate::passes::exposure::{ExposurePass, ExposurePush};
use crate::passes::gbuffer::{EMISSION_FORMAT, GBufferPass};
use crate::passes::inject::InjectPass;
use crate::passes::light_view::LayerArea;
use crate::passes::light_view::LightViewPass;
use crate::passes::radiance::{ANISOTROPIC_FACES, DenseRadiance, LOBED_FACES, OctreeRadiance, RadianceStorage};
use crate::passes::sky::SkyTexture;
use crate::passes::temporal::{TemporalPass, TemporalPush};
use crate::passes::voxel_view::VoxelViewPass;
use crate::scene::{Camera, GpuScene, Light, LightKind, Sky};
use crate::vk::{Gpu, Image, ImageDesc, PassList};

/// A point or spot light sets the scale of stored radiance by the irradiance it gives at this
/// fraction of the scene's diagonal (see [`radiance_scale`]).
pub const RADIANCE_REFERENCE_FRACTION: f64 = 0.1;

/// The factor voxgi stores voxel radiance and G-buffer emission with: 1 / the brightest of the
/// frame's lights and emitters, so that whatever their units the brightest lands near 1 in the
/// half floats (RGBA16F) that hold them, far from both their overflow (65504) and their
/// subnormals (below 6e-5). A point or spot light counts as the irradiance it gives at
/// [`RADIANCE_REFERENCE_FRACTION`] of the scene's diagonal, a sun as its irradiance, an emitter
/// as its radiance. Outputs are in physical units again. An engine that renders its own
/// G-buffer writes its emission multiplied by this.
pub fn radiance_scale(scene: &VoxelScene, settings: &RenderSettings) -> f32 {
    radiance_scale_for(scene, &lights_of(scene, settings).1)
}

/// The lights a frame of `scene` uses: (those that are off, those that are on).
fn lights_of(scene: &VoxelScene, settings: &RenderSettings) -> (Vec<Light>, Vec<Light>) {
    settings.lights.lights(&scene.lights).into_iter().partition(Light::is_off)
}

fn radiance_scale_for(scene: &VoxelScene, lights: &[Light]) -> f32 {
    let distance = f64::from(scene.bounds.size().length()) * RADIANCE_REFERENCE_FRACTION;
    let lit = lights.iter().map(|light| {
        let power = f64::from(light.color.max_element()) * f64::from(light.intensity);
        match light.kind {
            LightKind::Directional => power,
            LightKind::Point | LightKind::Spot { .. } => power / (distance * distance).max(f64::MIN_POSITIVE),
        }
    });
    let emitted = [scene.scene.max_emission, scene.dynamic.as_ref().map_or(0.0, |d| d.scene.max_emission)];
    let brightest = lit.chain(emitted.map(f64::from)).filter(|v| v.is_finite()).fold(0.0, f64::max);
    if brightest > 0.0 {
        (1.0 / brightest).clamp(f64::from(f32::MIN_POSITIVE), f64::from(f32::MAX)) as f32
    } else {
        1.0
    }
}

/// The camera's near plane, as a fraction of the scene's diagonal: reverse depth keeps the
/// precision of farther surfaces whatever it is.
pub const CAMERA_NEAR_FRACTION: f64 = 1e-5;

/// The pipelines of the GI frame. Create once per device.
pub struct GiRenderer {
    gpu: Arc<Gpu>,
    gbuffer: GBufferPass,
    light_views: LightViewPass,
    direct: DirectLightPass,
    radiance: RadianceUpdate,
    cones: ConeTracePass,
    diffuse_filter: DiffuseFilterPass,
    temporal: TemporalPass,
    composite: CompositePass,
    exposure: ExposurePass,
    display: DisplayPass,
    voxel_view: VoxelViewPass,
    /// Zero-filled stand-ins for the composite's inputs a frame does not compute.
    no_light: Image,
    no_emission: Image,
}

impl GiRenderer {
    /// Compiles the frame's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let storage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST;
        let no_light =
            Image::with_desc(gpu, "no light", &ImageDesc::image_2d(1, 1, crate::gi::frame::LINEAR_FORMAT, storage))?;
        let no_emission = Image::with_desc(
            gpu,
            "no emission",
            &ImageDesc::image_2d(
                1,
                1,
                EMISSION_FORMAT,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            ),
        )?;
        no_light.clear_to_zero()?;
        no_emission.clear_to_zero()?;
        Ok(Self {
            gpu: gpu.clone(),
            gbuffer: GBufferPass::new(gpu)?,
            light_views: LightViewPass::new(gpu)?,
            direct: DirectLightPass::new(gpu)?,
            radiance: RadianceUpdate::new(gpu)?,
            cones: ConeTracePass::new(gpu)?,
            diffuse_filter: DiffuseFilterPass::new(gpu)?,
            temporal: TemporalPass::new(gpu)?,
            composite: CompositePass::new(gpu)?,
            exposure: ExposurePass::new(gpu)?,
            display: DisplayPass::new(gpu)?,
            voxel_view: VoxelViewPass::new(gpu)?,
            no_light,
            no_emission,
        })
    }

    /// Refuses settings or a camera this device cannot render, naming the value and the limit;
    /// `record_frame` checks the same, so calling this first only saves building a scene for a
    /// frame that would be refused.
    pub fn check(&self, camera: &Camera, settings: &RenderSettings) -> Result<()> {
        let limits = &self.gpu.properties.limits;
        settings.validate(
            limits.max_image_dimension2_d.min(limits.max_framebuffer_width).min(limits.max_framebuffer_height),
        )?;
        camera.validate().map_err(|message| crate::Error::InvalidArgument(format!("camera: {message}")))
    }

    /// Records one GI frame of `scene` seen by `camera` into `list`, using and updating the
    /// scene's `lighting` (light maps and radiance) and the frame's own targets (allocated here
    /// as the settings need); `scene` itself is only read. Writes the frame's constants and
    /// light tables on the host, so the GPU must be done with the last submission that used
    /// `frame` (keep one `FrameTargets` per frame in flight), and nothing more: earlier frames
    /// still in flight are never waited for. Frames must be submitted in the order they were
    /// recorded, to one queue (or the caller orders them likewise); the first use of each shared
    /// resource in a frame waits for the earlier frames' work, and storage a frame replaces is
    /// dropped only when `frame` is next prepared (see [`crate::gi::FrameTargets`]).
    ///
    /// The contract with the command buffer the list records into:
    /// - **Queue**: one that supports graphics and compute (the G-buffer and light views are
    ///   raster passes, everything else compute).
    /// - **Before**: nothing. The first use of each resource waits on all earlier commands in the
    ///   buffer (memory and execution), so whatever the caller recorded before is ordered.
    /// - **Out**: `frame.linear` ([`crate::gi::LINEAR_FORMAT`], the requested output, NaN where
    ///   no geometry is seen) and `frame.display` ([`crate::gi::DISPLAY_FORMAT`], tone-mapped,
    ///   sRGB-encoded values in a UNORM image) are left in `GENERAL` layout, written by compute
    ///   shaders; a caller that reads them (a blit to its swapchain, a sampled read) must first
    ///   barrier from `COMPUTE_SHADER` / `SHADER_STORAGE_WRITE`. voxgi's other images stay in
    ///   `GENERAL` too and are voxgi's alone.
    /// - **An engine's G-buffer** ([`FrameTargets::use_engine_gbuffer`]): the G-buffer pass is
    ///   skipped and the engine's images are sampled. Record the engine's raster pass into the
    ///   buffer before this call (or submit it earlier), with depth rendered by
    ///   [`view_projection`], and tell voxgi the layouts it left with
    ///   [`crate::vk::Image::assume_layout`]; voxgi transitions from there and leaves them in
    ///   `SHADER_READ_ONLY_OPTIMAL`. Which passes run still follows the scene's materials (an
    ///   all-rough scene skips the specular cone whatever roughness the G-buffer holds). An
    ///   engine display image ([`FrameTargets::use_engine_display`]) is written like voxgi's own.
    /// - **Rebuilding in the same buffer**: [`VoxelScene::record_build`] recorded before this
    ///   call re-voxelizes (for an octree built with [`crate::gi::VoxelSettings::keep_build_scratch`]);
    ///   call [`SceneLighting::invalidate`] with it so the frame re-injects light into the new
    ///   structure.
    /// - **Lifetime**: `self`, `scene`, `lighting` and `frame` must outlive the submission of the buffer
    ///   (dropping them destroys their Vulkan objects at once); the list's profiler queries are
    ///   read after that submission completes.
    pub fn record_frame(
        &self,
        list: &mut PassList<'_>,
        scene: &VoxelScene,
        lighting: &mut SceneLighting,
        frame: &mut FrameTargets,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<()> {
        let plan = self.prepare(list, scene, lighting, frame, camera, settings)?;
        let frame = &*frame;
        let gbuffer = frame.gbuffer.as_ref().expect("prepared");
        if let (Some(step), Some(dynamic)) = (&plan.dynamic_voxels, &scene.dynamic) {
            let deformed = frame.deformed_vertices.as_ref().filter(|_| dynamic.scene.deformed_vertices().is_some());
            step.run(list, "dynamic: voxelize", |list| dynamic.record_voxels(list, deformed))?;
            lighting.voxelized_placement = Some(dynamic.placement());
        }
        let scenes: Vec<&GpuScene> =
            std::iter::once(&scene.scene).chain(scene.dynamic.as_ref().map(|d| &d.scene)).collect();
        plan.gbuffer.run(list, "g-buffer", |list| self.gbuffer.record(list, &scenes, gbuffer, &frame.constants))?;
        let redrawn_in_place = plan
            .light_views
            .run(list, "light views", |list| self.record_light_views(list, scene, lighting, frame, &plan))?;
        if let (Some(maps), Some(areas)) = (lighting.maps.as_mut(), &plan.light_view_areas) {
            maps.mark_rendered(scene.dynamic.as_ref().map(|d| d.voxels.grid), areas);
        }
        plan.direct.run(list, "direct light", |list| {
            let maps = lighting.maps.as_ref().expect("direct light needs the light maps");
            let (lights, target) = (frame.light_buffers(&maps.maps), frame.direct.as_ref().expect("prepared"));
            match &plan.soft_shadows {
                Some(Step::Record) => {
                    let opacity = (traced(scene, lighting, false), self.cones.stand_ins());
                    self.direct.record_soft(list, &frame.constants, lights, gbuffer, opacity, target)
                }
                skipped => {
                    if let Some(Step::Skip(why)) = skipped {
                        list.skip("direct light: cone-traced soft shadows", why.clone());
                    }
                    self.direct.record(list, &frame.constants, lights, gbuffer, target)
                }
            }
        })?;
        let name = "light injection and radiance filter";
        let radiance_inputs = (scene, frame, &redrawn_in_place[..]);
        plan.radiance.run(list, name, |list| self.record_radiance(list, lighting, radiance_inputs, &plan))?;
        lighting.bounced = plan.bounce_work.as_ref().map(|work| Bounced { key: work.key.clone(), done: work.last });
        let lighting = &*lighting;
        plan.bounces.run(list, "bounces", |list| {
            let work = plan.bounce_work.as_ref().expect("recorded only with bounces");
            let (traced, sky) = (traced(scene, lighting, true), lighting.sky.as_ref().filter(|_| plan.sky));
            let frame_inputs = (&frame.constants, &frame.cones);
            let bounces = (work.restore, work.first..=work.last);
            self.radiance.record_bounces(list, (scene, lighting), bounces, frame_inputs, traced, sky)
        })?;
        plan.diffuse.run(list, "cones: AO + indirect diffuse", |list| {
            let traced = traced(scene, lighting, plan.gather);
            let target = frame.interleaved.as_ref().or(frame.diffuse.as_ref()).expect("prepared");
            let sky = lighting.sky.as_ref().filter(|_| plan.sky);
            self.cones.record_diffuse(list, &frame.constants, &frame.cones, gbuffer, traced, plan.gather, sky, target)
        })?;
        plan.diffuse_filter.run(list, "diffuse filter", |list| {
            let (interleaved, target) = (frame.interleaved.as_ref(), frame.diffuse.as_ref());
            let (interleaved, target) = (interleaved.expect("prepared"), target.expect("prepared"));
            self.diffuse_filter.record(list, &frame.constants, gbuffer, interleaved, target)
        })?;
        if let Some(step) = &plan.temporal {
            step.run(list, "temporal filter", |list| {
                let (diffuse, sets) = (frame.diffuse.as_ref().expect("prepared"), frame.history_sets());
                let push = plan.temporal_push.expect("advanced with the history");
                let sets = sets.expect("prepared with the filter");
                self.temporal.record(list, &frame.constants, gbuffer, diffuse, sets, push)
            })?;
        }
        plan.specular.run(list, "cones: specular", |list| {
            let target = frame.specular.as_ref().expect("prepared");
            let sky = lighting.sky.as_ref().filter(|_| plan.sky);
            let incoming = frame.diffuse.as_ref().expect("the specular cone needs the diffuse cones");
            let traced = traced(scene, lighting, true);
            self.cones.record_specular(list, &frame.constants, gbuffer, traced, sky, incoming, target)
        })?;
        let targets = (frame.linear.as_ref().expect("prepared"), frame.display.as_ref().expect("prepared"));
        if let Some(radiance) = plan.voxel_view {
            list.skip("composite", "the voxel view writes the outputs");
            let (size, traced) = ((settings.width, settings.height), traced(scene, lighting, radiance));
            return self.voxel_view.record(list, &frame.constants, traced, targets, size);
        }
        let inputs = CompositeInputs {
            direct: frame.direct.as_ref().unwrap_or(&self.no_light),
            diffuse: frame.diffuse.as_ref().unwrap_or(&self.no_light),
            specular: frame.specular.as_ref().unwrap_or(&self.no_light),
            emission: gbuffer.emission.as_ref().unwrap_or(&self.no_emission),
        };
        let shown = Shown { display: targets.1, sky: lighting.sky.as_ref().filter(|_| plan.sky) };
        let Some(exposure) = &frame.exposure else {
            return self.composite.record(list, &frame.constants, gbuffer, inputs, targets.0, Some(shown));
        };
        self.composite.record(list, &frame.constants, gbuffer, inputs, targets.0, None)?;
        let push = plan.exposure_push.expect("advanced with the exposure targets");
        self.exposure.record(list, &frame.constants, targets.0, exposure, push)?;
        let no_sky = self.composite.no_sky();
        self.display.record(list, &frame.constants, (targets.0, &exposure.reading), shown, no_sky)
    }

    /// Decides what the frame records (each pass's step, with the reason for a skip) and
    /// (re)allocates what it needs: the light maps, the radiance storage and its accumulators,
    /// the injection statistics and the frame's targets; writes the frame's constants.
    fn prepare(
        &self,
        list: &mut PassList<'_>,
        scene: &VoxelScene,
        lighting: &mut SceneLighting,
        frame: &mut FrameTargets,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<FramePlan> {
        self.check(camera, settings)?;
        frame.release_retired();
        let output = settings.output;
        let lights = self.frame_lights(list, scene, settings);
        let all_rough = output == Output::Final && scene.scene.min_roughness >= SPECULAR_ROUGHNESS_CUTOFF;
        let specular = settings.needs_specular() && !all_rough;
        // The specular cone's wide lobes take the diffuse cones' light (see passes::cone_trace).
        let diffuse = settings.needs_diffuse_cones() || specular;
        let gather = settings.gathers_indirect() || specular;
        let needs = TargetNeeds {
            direct: settings.needs_direct() && !lights.is_empty(),
            diffuse,
            interleaved: diffuse && settings.interleaved_cones,
            specular,
            temporal: diffuse && settings.temporal_blend.is_some(),
            exposure: settings.auto_exposure && output.is_light(),
        };
        let voxel_view = output == Output::Voxels;
        if let Some(level) = settings.voxel_level.filter(|&level| level >= scene.leaf_level()) {
            return Err(crate::Error::Limit {
                what: "voxel view level",
                requested: u64::from(level),
                limit: u64::from(scene.leaf_level().saturating_sub(1)),
                why: "levels run from 0 (the root's cells) to the leaf level - 1 (cells of one leaf voxel)",
            });
        }
        let radiance = settings.gathers_indirect() || specular || (voxel_view && (!lights.is_empty() || scene.emits()));
        let moved = scene.dynamic.as_ref().filter(|d| lighting.voxelized_placement != Some(d.placement()));
        if let Some(dynamic) = moved {
            // Objects that moved change the light every voxel receives and the shadows of the
            // views that see where they were or are: those views are rendered again and the
            // injection redone (never the static structure).
            lighting.radiance_lights = None;
            if let Some(maps) = lighting.maps.as_mut() {
                maps.mark_moved(dynamic.voxels.grid);
            }
            if let Some(vertices) = dynamic.scene.deformed_vertices() {
                frame.stage_deformed_vertices(vertices)?;
            }
        }
        let light_maps = !lights.is_empty() && (needs.direct || radiance);
        if light_maps {
            self.prepare_light_maps(scene, lighting, frame, settings, &lights, radiance)?;
        }
        let directions = if settings.anisotropic { ANISOTROPIC_FACES } else { 1 };
        let packed = settings.packed_radiance;
        // Lobes with anisotropic, unpacked radiance (see RenderSettings::lit_side_lobes).
        let lobed = settings.lit_side_lobes && settings.anisotropic && !packed;
        // Bounces change only frames that read the voxels' radiance.
        let bounces = if radiance { settings.bounces } else { 1 };
        if bounces > 1 {
            match &scene.structure {
                VoxelStructure::Dense { .. } => {
                    return Err(Error::InvalidArgument(format!(
                        "{bounces} bounces: bounces above 1 are an octree option (the dense grid keeps no leaf surfaces)"
                    )));
                }
                VoxelStructure::Octree { octree, .. } if !octree.keeps_surfaces() => {
                    return Err(Error::InvalidArgument(format!(
                        "{bounces} bounces need the leaves' surfaces: build the scene with VoxelSettings::leaf_surfaces"
                    )));
                }
                VoxelStructure::Octree { .. } => {}
            }
        }
        let layout = RadianceLayout {
            faces: if lobed { LOBED_FACES } else { directions },
            directions,
            packed,
            bounces: bounces > 1,
        };
        if packed && matches!(scene.structure, VoxelStructure::Dense { .. }) {
            return Err(Error::InvalidArgument(
                "packed radiance is an octree option: the dense grid's radiance lattice stays RGBA16F".into(),
            ));
        }
        let kept_view_sums = settings.view_sums && keeps_view_sums(scene) && light_maps;
        if radiance {
            self.prepare_radiance(scene, lighting, frame, layout, kept_view_sums)?;
        }
        frame.prepare(settings.width, settings.height, scene.emits(), needs)?;
        let set_sky = settings.sky.sky(&settings.lights, &scene.lights);
        let sky = set_sky.as_ref().filter(|_| gather);
        prepare_sky(&self.gpu, lighting, frame, set_sky.as_ref(), sky)?;
        let sky_scale = sky.zip(lighting.sky.as_ref()).map_or(0.0, |(sky, texture)| texture.radiance_scale(sky));
        let constants = frame_constants(scene, camera, settings, &lights, sky_scale);
        frame.write_constants(&constants)?;
        let key =
            HistoryKey { view_proj: constants.view_proj, output_kind: constants.output_kind, terms: constants.terms };
        let temporal_push = settings.temporal_blend.and_then(|blend| frame.advance_history(key, blend));
        let exposure_push = frame.advance_exposure(settings.exposure_adaptation);

        let light_view_areas =
            lighting.maps.as_ref().filter(|l| light_maps && l.needs_render()).map(Lighting::areas_to_render);
        let light_views = match &light_view_areas {
            Some(areas) if areas.is_empty() => Step::Skip("no view sees where the dynamic objects were or are".into()),
            Some(_) => Step::Record,
            None if light_maps => Step::Skip("the lights did not change: their maps are reused".into()),
            None if lights.is_empty() => Step::Skip("no lights".into()),
            None => Step::Skip(format!("{output:?} needs neither shadows nor injected light")),
        };
        // New maps make what was injected from the old ones stale.
        let up_to_date = lighting.radiance_lights.as_deref() == Some(lights.as_slice()) && light_views != Step::Record;
        let what = describe(settings);
        let radiance_step = match () {
            _ if !radiance => Step::Skip(format!("{what} needs no radiance")),
            _ if up_to_date => Step::Skip("the lights did not change: radiance is reused".into()),
            _ => Step::Record,
        };
        let bounce_work = (bounces > 1).then(|| {
            let key = BounceKey::new(bounces, &constants, sky);
            // The leaves hold the direct light after an injection, the bounces done for the
            // same key otherwise; for another key (the sky or the cones changed) the direct
            // light is restored first.
            let done = match &lighting.bounced {
                _ if radiance_step == Step::Record => 1,
                Some(held) if held.key == key => held.done,
                _ => 0,
            };
            let last = settings.bounces_per_frame.map_or(bounces, |k| (done.max(1) + k).min(bounces));
            BounceWork { key, restore: done == 0, first: done.max(1) + 1, last }
        });
        let bounce_step = match &bounce_work {
            _ if !radiance => Step::Skip(format!("{what} needs no radiance")),
            None => Step::Skip("one bounce: the cones gather the light the voxels reflect directly".into()),
            Some(work) if work.first <= work.last => Step::Record,
            Some(_) => {
                Step::Skip(format!("the light, the sky and the cones did not change: the {bounces} bounces are reused"))
            }
        };
        Ok(FramePlan {
            radiance_scale: constants.radiance_scale,
            light_maps,
            needs_radiance: radiance,
            kept_view_sums,
            gather,
            sky: sky.is_some(),
            voxel_view: voxel_view.then_some(lighting.radiance.is_some() && radiance),
            dynamic_voxels: scene
                .dynamic
                .as_ref()
                .map(|_| Step::unless(moved.is_some(), || "the dynamic objects did not move".into())),
            gbuffer: match () {
                _ if voxel_view => Step::Skip("the voxel view reads no surfaces".into()),
                _ if frame.has_engine_gbuffer() => Step::Skip("the engine rendered it".into()),
                _ => Step::Record,
            },
            light_views,
            light_view_areas,
            direct: match () {
                _ if needs.direct => Step::Record,
                _ if !settings.needs_direct() => Step::Skip(format!("{output:?} needs no direct light")),
                _ => Step::Skip("no lights".into()),
            },
            soft_shadows: settings.soft_shadows.then(|| {
                let sized = lights.iter().any(|light| light.size > 0.0);
                Step::unless(sized, || "no light has a size: the shadow maps shade every one".into())
            }),
            radiance: radiance_step,
            bounces: bounce_step,
            bounce_work,
            diffuse: Step::unless(needs.diffuse, || format!("{what} needs neither AO nor indirect light")),
            diffuse_filter: match () {
                _ if needs.interleaved => Step::Record,
                _ if needs.diffuse => Step::Skip("the cones are not interleaved".into()),
                _ => Step::Skip(format!("{what} needs neither AO nor indirect light")),
            },
            temporal: settings
                .temporal_blend
                .map(|_| Step::unless(needs.temporal, || format!("{what} needs neither AO nor indirect light"))),
            temporal_push,
            exposure_push,
            specular: match () {
                _ if needs.specular => Step::Record,
                _ if settings.needs_specular() => Step::Skip(format!(
                    "every material is rough (roughness >= {SPECULAR_ROUGHNESS_CUTOFF}; the smoothest is {:.3})",
                    scene.scene.min_roughness
                )),
                _ => Step::Skip(format!("{what} needs no specular light")),
            },
            lights,
        })
    }

    /// Keeps the scene's light maps when they match the frame's lights and sizes, rewrites them
    /// in place where they can be, and otherwise makes new ones.
    fn prepare_light_maps(
        &self,
        scene: &VoxelScene,
        lighting: &mut SceneLighting,
        frame: &mut FrameTargets,
        settings: &RenderSettings,
        lights: &[Light],
        radiance: bool,
    ) -> Result<()> {
        let map_size = settings.shadow_map_size;
        let injection = radiance.then(|| map_size / settings.injection_stride);
        let kept = match lighting.maps.as_mut() {
            Some(maps) if maps.matches(lights, map_size, injection) => true,
            Some(maps) => maps.update(lights, &scene.bounds, map_size, injection)?,
            None => false,
        };
        if !kept {
            if let Some(old) = lighting.maps.take() {
                frame.retire(Retired::LightMaps(old));
            }
            lighting.maps = Some(Lighting::new(&self.gpu, lights, &scene.bounds, map_size, injection)?);
        }
        let maps = lighting.maps.as_ref().expect("made above");
        frame.write_light_tables(&maps.table, &maps.views)
    }

    /// Allocates the radiance storage of the structure (and of the dynamic objects) for `faces`
    /// directions where it has another layout, its accumulator sets, and the injection
    /// statistics; radiance in new storage is stale.
    fn prepare_radiance(
        &self,
        scene: &VoxelScene,
        lighting: &mut SceneLighting,
        frame: &mut FrameTargets,
        layout: RadianceLayout,
        kept_view_sums: bool,
    ) -> Result<()> {
        let (faces, directions) = (layout.faces, layout.directions);
        let stale = |r: &RadianceStorage| {
            r.faces() != faces || r.packed() != layout.packed || r.keeps_direct() != layout.bounces
        };
        if lighting.radiance.as_ref().is_none_or(stale) {
            if let Some(old) = lighting.radiance.take() {
                frame.retire(Retired::Radiance(old));
            }
            lighting.radiance = Some(self.radiance_storage(scene, layout)?);
            lighting.radiance_lights = None;
        }
        if let Some(storage) = lighting.radiance.as_mut() {
            let views = lighting.maps.as_ref().map_or(1, |l| l.views.len() as u32);
            if let Some(old) = storage.set_accumulator_sets(kept_view_sums, views)? {
                frame.retire(Retired::Accumulators(old));
            }
        }
        if let Some(dynamic) = scene.dynamic.as_ref() {
            if lighting.dynamic_radiance.as_ref().is_none_or(|r| r.faces != directions) {
                if let Some(old) = lighting.dynamic_radiance.take() {
                    frame.retire(Retired::DynamicRadiance(old));
                }
                lighting.dynamic_radiance =
                    Some(DenseRadiance::new(&self.gpu, &dynamic.voxels, directions, GridEdge::Open)?);
                lighting.radiance_lights = None;
            }
        }
        if lighting.inject_stats.is_none() {
            lighting.inject_stats = Some(InjectPass::stats_buffer(&self.gpu)?);
        }
        Ok(())
    }

    /// Renders the light views the lights' change needs, first taking the old part of each view
    /// drawn again in part out of the static sums kept per view; returns those views with their
    /// parts, whose new contributions the injection adds.
    fn record_light_views(
        &self,
        list: &mut PassList<'_>,
        scene: &VoxelScene,
        lighting: &mut SceneLighting,
        frame: &FrameTargets,
        plan: &FramePlan,
    ) -> Result<Vec<(u32, [u32; 4])>> {
        let (Some(maps), Some(areas)) = (lighting.maps.as_ref(), plan.light_view_areas.as_ref()) else {
            return Ok(Vec::new());
        };
        let mut redrawn_in_place = Vec::new();
        if let (Some(storage), Some(stats), true) =
            (&lighting.radiance, &lighting.inject_stats, plan.needs_radiance && plan.kept_view_sums)
        {
            let target = radiance_target_of(&scene.structure, storage);
            let buffers = frame.light_buffers(&maps.maps);
            let into = Injection { stats, grid: scene.grid, target, lighting: maps, buffers };
            redrawn_in_place = self.radiance.record_take_back(list, into, areas)?;
        }
        let scenes: Vec<&GpuScene> =
            std::iter::once(&scene.scene).chain(scene.dynamic.as_ref().map(|d| &d.scene)).collect();
        self.light_views.record(list, &scenes, frame.light_buffers(&maps.maps), areas)?;
        lighting.radiance_lights = None;
        Ok(redrawn_in_place)
    }

    /// Injects the frame's lights into the structures' radiance and filters it, and notes which
    /// lights (and, with sums kept per view, which views' maps) it holds.
    fn record_radiance(
        &self,
        list: &mut PassList<'_>,
        lighting: &mut SceneLighting,
        (scene, frame, redrawn_in_place): (&VoxelScene, &FrameTargets, &[(u32, [u32; 4])]),
        plan: &FramePlan,
    ) -> Result<()> {
        let maps = lighting.maps.as_ref().filter(|_| plan.light_maps).map(|l| (l, frame.light_buffers(&l.maps)));
        let kept = plan.kept_view_sums.then_some(redrawn_in_place);
        self.radiance.record(list, (scene, lighting), maps, &plan.lights, plan.radiance_scale, kept)?;
        lighting.radiance_lights = Some(plan.lights.clone());
        let revisions = lighting.maps.as_ref().filter(|_| plan.kept_view_sums).map(|l| l.revisions().to_vec());
        if let Some(storage) = lighting.radiance.as_mut() {
            let injected = &mut storage.accumulators_mut().injected;
            match revisions {
                // Every view whose maps changed was injected again above.
                Some(revisions) => *injected = revisions,
                // One set, taken by each light in turn: it holds no view's sums alone.
                None => injected.fill(0),
            }
        }
        Ok(())
    }

    /// The lights the frame uses: the settings' or the scene's (or the default sun), without
    /// those that are off, which the list notes as skipped.
    fn frame_lights(&self, list: &mut PassList<'_>, scene: &VoxelScene, settings: &RenderSettings) -> Vec<Light> {
        let (off, on) = lights_of(scene, settings);
        for light in off {
            list.skip(&format!("light '{}'", light.name), "off (zero intensity or colour)");
        }
        on
    }

    fn radiance_storage(&self, scene: &VoxelScene, layout: RadianceLayout) -> Result<RadianceStorage> {
        // The dense grid has no bounces: `prepare` refused them before.
        let RadianceLayout { faces, packed, .. } = layout;
        Ok(match &scene.structure {
            VoxelStructure::Octree { octree, bricks, .. } => {
                let options = (packed, layout.bounces);
                RadianceStorage::Octree(OctreeRadiance::new(&self.gpu, octree, bricks, faces, options)?)
            }
            VoxelStructure::Dense { voxels, .. } => {
                RadianceStorage::Dense(DenseRadiance::new(&self.gpu, voxels, faces, GridEdge::SceneBounds)?)
            }
        })
    }
}

/// What the radiance storage holds: values per node (the directions, and the lobe where the
/// octree keeps lit-side lobes), directions (the dynamic objects' grid keeps no lobes), packed
/// bricks, the direct light kept apart for bounces.
#[derive(Clone, Copy)]
struct RadianceLayout {
    faces: u32,
    directions: u32,
    packed: bool,
    bounces: bool,
}

/// The bounces a frame records: `first..=last` (none where `first > last`), gathered with
/// `key`, after restoring the leaves' direct light where they hold bounces made with another.
struct BounceWork {
    key: BounceKey,
    restore: bool,
    first: u32,
    last: u32,
}

/// Whether a pass of the frame is recorded, and if not, why: the frame's skips as data.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Step {
    Record,
    Skip(String),
}

impl Step {
    /// Recorded where `record` holds, else skipped for `why`.
    fn unless(record: bool, why: impl FnOnce() -> String) -> Self {
        if record { Step::Record } else { Step::Skip(why()) }
    }

    /// Records the pass `name` by `record`, or notes it in the list as skipped (giving `T`'s
    /// default).
    fn run<T: Default>(
        &self,
        list: &mut PassList<'_>,
        name: &str,
        record: impl FnOnce(&mut PassList<'_>) -> Result<T>,
    ) -> Result<T> {
        match self {
            Step::Record => record(list),
            Step::Skip(why) => {
                list.skip(name, why.clone());
                Ok(T::default())
            }
        }
    }
}

/// What one frame records, decided by [`GiRenderer::prepare`] before anything is.
struct FramePlan {
    /// The lights that are on.
    lights: Vec<Light>,
    /// See [`radiance_scale`].
    radiance_scale: f32,
    /// The frame reads shadow or light-view maps.
    light_maps: bool,
    /// The frame reads radiance (indirect or specular light, or the lit voxel view).
    needs_radiance: bool,
    /// The static structure's injection sums are kept per light view.
    kept_view_sums: bool,
    /// The diffuse cones gather radiance, not opacity alone.
    gather: bool,
    /// The cones that gather radiance gather the sky too (its texture is in the lighting).
    sky: bool,
    /// For the voxel view, whether it shows radiance; `None` for every other output.
    voxel_view: Option<bool>,
    /// The light views to draw (whole or in part) where the maps need it.
    light_view_areas: Option<Vec<LayerArea>>,
    /// `None` without dynamic objects.
    dynamic_voxels: Option<Step>,
    gbuffer: Step,
    light_views: Step,
    direct: Step,
    /// Within the direct light, with soft shadows asked for: whether the lights with a size are
    /// shadowed by cones. `None`: they are not asked for.
    soft_shadows: Option<Step>,
    radiance: Step,
    /// The bounces this frame adds (of 2 to [`RenderSettings::bounces`]).
    bounces: Step,
    /// `None` with one bounce.
    bounce_work: Option<BounceWork>,
    diffuse: Step,
    diffuse_filter: Step,
    /// With a temporal blend asked for: whether the frame has AO or indirect light to blend.
    temporal: Option<Step>,
    /// The temporal filter's push constants, where it runs.
    temporal_push: Option<TemporalPush>,
    /// The exposure key pass's push constants, with auto exposure.
    exposure_push: Option<ExposurePush>,
    specular: Step,
}

/// Uploads the sky the frame's cones gather (`needed`) unless the lighting holds its map already;
/// drops the lighting's sky texture once the settings name no sky (`set`), keeping it while a
/// frame that gathers no light (AO alone) leaves it unused. The texture replaced is retired, as
/// earlier frames in flight may still sample it.
fn prepare_sky(
    gpu: &Arc<Gpu>,
    lighting: &mut SceneLighting,
    frame: &mut FrameTargets,
    set: Option<&Sky>,
    needed: Option<&Sky>,
) -> Result<()> {
    let stale = match (needed, set, &lighting.sky) {
        (Some(sky), _, Some(texture)) => !texture.holds(sky),
        (None, None, Some(_)) => true,
        _ => false,
    };
    if stale {
        frame.retire(Retired::Sky(lighting.sky.take().expect("stale")));
    }
    if let (Some(sky), None) = (needed, &lighting.sky) {
        lighting.sky = Some(SkyTexture::new(gpu, sky)?);
    }
    Ok(())
}

/// What the cones trace in `scene`: its radiance (in `lighting`) where `gather` and the frame
/// keeps it, else its directional opacity; with the dynamic objects' voxels.
fn traced<'a>(scene: &'a VoxelScene, lighting: &'a SceneLighting, gather: bool) -> TracedStructure<'a> {
    let octree = match &scene.structure {
        VoxelStructure::Octree { octree, .. } => Some(octree),
        VoxelStructure::Dense { .. } => None,
    };
    let dynamic = scene.dynamic.as_ref().map(|d| d.traced(lighting.dynamic_radiance.as_ref(), gather));
    match (&lighting.radiance, gather) {
        (Some(storage), true) => {
            let target = radiance_target(scene, storage);
            let (image, sampler) = target.sampled();
            let packed_opacity = match (&scene.structure, storage.packed()) {
                (VoxelStructure::Octree { bricks, .. }, true) => Some((&bricks.opacity, bricks.sampler())),
                _ => None,
            };
            let faces = target.faces();
            let occupancy = scene.opacity().occupancy;
            TracedStructure { image, sampler, faces, opacity_only: false, octree, dynamic, packed_opacity, occupancy }
        }
        _ => TracedStructure { dynamic, ..scene.opacity() },
    }
}

/// The output and, for the final image, the terms left out: what a skipped pass was not needed for.
fn describe(settings: &RenderSettings) -> String {
    let off = settings.terms.left_out();
    match settings.output {
        Output::Final if !off.is_empty() => format!("Final without {}", off.join(", ")),
        output => format!("{output:?}"),
    }
}

/// The frame's `FRAME_CONE_*` bits. A march that gathers radiance clips its kernels only when
/// the cones are interleaved: with one layout for every pixel the finer samples beside the
/// start surface resolve the walls' per-voxel radiance into blotches that nothing smooths (see
/// [`crate::passes::cone_trace`]).
fn cone_flags(settings: &RenderSettings) -> u32 {
    let clip = settings.clip_kernels && (settings.interleaved_cones || !settings.gathers_indirect());
    let clip_bit = if clip { FRAME_CONE_CLIP_KERNELS } else { 0 };
    let falloff_bit = if settings.ao_falloff { FRAME_CONE_AO_FALLOFF } else { 0 };
    clip_bit | falloff_bit | if settings.interleaved_cones { FRAME_CONE_INTERLEAVED } else { 0 }
}

/// World to clip space as voxgi renders a `width` x `height` frame of `scene` seen by `camera`:
/// reverse-Z (1 at the near plane, [`CAMERA_NEAR_FRACTION`] of the scene's diagonal away, 0 at
/// infinity, or for an orthographic camera just past the scene's farthest corner), y down. An
/// engine that renders its own G-buffer ([`crate::passes::gbuffer::GBuffer::from_images`])
/// renders its depth with this matrix, since voxgi reconstructs positions from depth with its
/// inverse.
pub fn view_projection(scene: &VoxelScene, camera: &Camera, width: u32, height: u32) -> glam::Mat4 {
    view_projection_f64(scene, camera, width, height).as_mat4()
}

fn view_projection_f64(scene: &VoxelScene, camera: &Camera, width: u32, height: u32) -> DMat4 {
    let diagonal = f64::from(scene.bounds.size().length()).max(1e-30);
    let aspect = width as f32 / height.max(1) as f32;
    let near = ((diagonal * CAMERA_NEAR_FRACTION) as f32).max(f32::MIN_POSITIVE);
    // An orthographic view's far plane lies past the scene's farthest corner, so that no surface
    // lands on depth 0 (no geometry).
    let deepest =
        scene.bounds.corners().into_iter().map(|c| (c - camera.position).dot(camera.forward)).fold(0.0, f32::max);
    let far = deepest + (diagonal * ORTHOGRAPHIC_FAR_MARGIN_FRACTION) as f32;
    camera.projection(aspect, near, far).as_dmat4() * camera.view().as_dmat4()
}

/// An orthographic view's far plane lies this fraction of the scene's diagonal past its
/// farthest corner.
const ORTHOGRAPHIC_FAR_MARGIN_FRACTION: f64 = 1e-3;

/// The constants of a frame of `scene` seen by `camera`.
fn frame_constants(
    scene: &VoxelScene,
    camera: &Camera,
    settings: &RenderSettings,
    lights: &[Light],
    sky_scale: f32,
) -> FrameConstants {
    let bounds = scene.bounds;
    let view_proj = view_projection_f64(scene, camera, settings.width, settings.height);
    let matrix = |m: DMat4| m.as_mat4().to_cols_array_2d();
    let far = bounds.corners().into_iter().map(|c| c.distance(camera.position)).fold(0.0, f32::max);
    let grid = scene.grid;
    let voxel = grid.voxel_size;
    let to_voxels = |world: f64| (world / voxel) as f32;
    let ao_radius = settings.ao_radius_within(&bounds);
    let volume_diagonal = f64::from(grid.resolution) * 3f64.sqrt();
    let max_distance = settings.max_distance.map_or(volume_diagonal, |d| f64::from(d) / voxel);
    let origin: DVec3 = grid.origin;
    FrameConstants {
        view_proj: matrix(view_proj),
        inverse_view_proj: matrix(view_proj.inverse()),
        camera_position: camera.position.extend(far).to_array(),
        grid_origin: [origin.x as f32, origin.y as f32, origin.z as f32, voxel as f32],
        width: settings.width,
        height: settings.height,
        leaf_level: scene.leaf_level(),
        light_count: lights.len() as u32,
        cone_offset: settings.cone_offset,
        step_fraction: settings.step,
        max_distance: max_distance.min(volume_diagonal) as f32,
        ao_radius: to_voxels(ao_radius),
        cone_count: settings.cones,
        output_kind: settings.output.gpu_code(),
        exposure: settings.exposure.exp2(),
        emission_scale: scene.scene.max_emission,
        terms: settings.terms.gpu_bits(),
        voxel_level: settings.voxel_level.unwrap_or(u32::MAX).min(scene.leaf_level().saturating_sub(1)),
        radiance_scale: radiance_scale_for(scene, lights),
        cone_flags: cone_flags(settings),
        specular_offset: settings.specular_offset,
        sky_scale,
        orthographic: u32::from(camera.orthographic.is_some()),
        pad2: 0,
    }
}
