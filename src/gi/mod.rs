//! The global-illumination frame: per-scene state ([`VoxelScene`]) built once, per-frame state
//! ([`FrameTargets`]), and the [`GiRenderer`] that records a deferred frame with cone-traced AO,
//! indirect diffuse and specular light into a pass list.
//!
//! # The frame
//!
//! [`GiRenderer::record_frame`] first decides what the frame needs and allocates it, then
//! records the passes, one module each in [`crate::passes`] with its shaders in `glsl/`:
//!
//! | pass | module | runs |
//! |---|---|---|
//! | dynamic: voxelize | [`crate::passes::voxelize`] | after the dynamic objects moved |
//! | g-buffer | [`crate::passes::gbuffer`] | every frame, unless the engine renders its own |
//! | light views | [`crate::passes::light_view`] | when the lights (or what they see) changed |
//! | direct light (or direct light: cone-traced soft shadows) | [`crate::passes::direct_light`] | when the output shows direct light; the cones with [`RenderSettings::soft_shadows`] and a light with a size |
//! | inject, radiance: resolve, emission, mip, bricks | [`crate::passes::inject`], [`crate::passes::radiance`] | when the lights changed and the output needs radiance |
//! | bounces: bounce N, mip, bricks | [`crate::passes::bounce`] | with [`RenderSettings::bounces`] above 1, after the radiance or when the sky or the cones changed |
//! | cones: AO + indirect diffuse, specular | [`crate::passes::cone_trace`] | as the output needs |
//! | diffuse filter | [`crate::passes::diffuse_filter`] | after the diffuse cones, when they are interleaved |
//! | temporal filter | [`crate::passes::temporal`] | after them, with [`RenderSettings::temporal_blend`] |
//! | composite (or the voxel view) | [`crate::passes::composite`], [`crate::passes::voxel_view`] | every frame |
//!
//! The static structure (voxelization, octree and bricks or dense pyramid, with directional
//! opacity, and the dynamic objects' voxels) is a [`VoxelScene`], built once and only read by a
//! frame. What the lights make of it (light maps and tables, radiance storage, injection sums
//! and statistics) is a [`SceneLighting`], refreshed only when the lights, the settings or the
//! dynamic objects differ from those it was made with; the G-buffer and the lit images are per
//! frame ([`FrameTargets`]). Each pass declares what it reads and writes, and the pass list
//! ([`crate::vk::PassList`]) derives the barriers, the debug label and the timestamp pair.
//!
//! **Left out when not needed**, each skipped pass listed with its reason: `Output::Ao` records
//! no light views, injection or radiance filter and allocates no light maps or radiance (AO
//! traces the static directional opacity); direct, albedo, normal and depth outputs record no
//! cones (the specular output records the diffuse cones too: its wide lobes take their light),
//! and one layout for every pixel (`RenderSettings::interleaved_cones` off) no diffuse
//! filter and no image for it; no temporal blend, no temporal filter and no history; one bounce records no bounce pass and keeps no copy of the direct
//! light; a scene without emissive materials records no emission pass and gets no emission
//! target or bricks; when every material's roughness is at least [`SPECULAR_ROUGHNESS_CUTOFF`]
//! the specular cone is skipped (its lobe would be as wide as the diffuse cones'); a sky map is
//! uploaded only for frames that gather light and dropped once the settings name no sky, and
//! changing it or its intensity redoes no light pass; a frame whose
//! lights are unchanged skips the light views, injection and filter (`tests/gi_leave_out.rs`).
//!
//! # Conventions
//!
//! So that results can be checked against an independent renderer (the tests do): pinhole
//! camera, vertical field of view, up +Y by default, image row 0 at the top, pixel (r, c) the ray
//! through (c + 0.5, r + 0.5). AO(p) = (1/π) ∫ V_r(p, ω)(n·ω) dω over n's hemisphere, binary
//! visibility within the AO radius r, 1 = open; n is the interpolated normal turned to the
//! camera's side (surfaces are two-sided and back faces occlude). `KHR_lights_punctual`
//! intensity is used numerically: a point or spot light of colour C and intensity I gives
//! irradiance C·I·max(0, n·l)/d² (`range` cuts off only where given, spot cones as the extension
//! specifies), a directional light C·I·max(0, n·l). A light's size ([`crate::scene::Light::size`]:
//! a sphere's radius, a sun's angular diameter) only shadows: a surface that sees it all gets
//! that irradiance, one that sees a fraction of the solid angle it subtends that fraction.
//! Diffuse is Lambertian, ρ/π · E. `direct` is the shadowed direct diffuse radiance, `indirect`
//! everything the diffuse cones gather: the directly lit and emissive surfaces they see, the sky
//! where they leave the volume, and with [`RenderSettings::bounces`] B > 1 what those surfaces
//! reflect of the light they gather themselves, B − 1 times over (B counts the diffuse
//! reflections between a source and the pixel's surface, as the reference's `--bounces` does);
//! `specular` the specular cone alone. The sky ([`RenderSettings::sky`], [`crate::scene::Sky`]) is
//! radiance by direction, gathered only by cones that leave the voxel
//! volume or reach their maximum distance, through the transmittance they have left; AO stays the
//! occlusion within its radius.
//! A scene without punctual lights (glTF has no core sun or sky) gets [`default_sun`] and
//! [`default_sky`], whether or not it has emissive materials; the built-in Cornell box has a
//! point light just under its ceiling lamp, and no sky.
//!
//! Voxel radiance and G-buffer emission are RGBA16F stored relative to the brightest light or
//! emitter ([`radiance_scale`]), so lights from 1e−6 to 1e6 stay within half floats
//! (`tests/gi_range.rs`). RGBA16F was chosen by measurement (`voxgi bench --what radiance`):
//! RGBA8 bands visibly, and R11G11B10F needs the opacity elsewhere (which
//! [`RenderSettings::packed_radiance`] takes from the directional opacity bricks).

mod dynamic;
mod frame;
mod lighting;
mod radiance_update;
mod renderer;
mod scene_lighting;
mod settings;
mod voxel_scene;

pub use dynamic::DynamicVoxels;
pub use frame::{DISPLAY_FORMAT, FrameConstants, FrameTargets, LINEAR_FORMAT};
pub use lighting::{GpuLight, GpuLightView, Lighting, default_sky, default_sun, light_table};
pub use renderer::{CAMERA_NEAR_FRACTION, GiRenderer, RADIANCE_REFERENCE_FRACTION, radiance_scale, view_projection};
pub use scene_lighting::SceneLighting;
pub use settings::{
    DEFAULT_AO_RADIUS_FRACTION, FinalTerms, LightSource, MAX_BOUNCES, MAX_INJECTION_STRIDE, MIN_SHADOW_MAP_SIZE,
    Output, RECOMMENDED_BOUNCES, RenderSettings, SPECULAR_ROUGHNESS_CUTOFF, SkySource,
};
pub use voxel_scene::{
    Averaging, BuildStats, OctreeCapacities, StructureKind, VoxelBuilders, VoxelScene, VoxelSettings, VoxelStructure,
};
