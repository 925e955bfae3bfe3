//! What a GI frame renders and how: the output, the cone settings and the lights.

use crate::error::{Error, Result};
use crate::gpu_constants::{
    FRAME_OUTPUT_ALBEDO, FRAME_OUTPUT_AO, FRAME_OUTPUT_DEPTH, FRAME_OUTPUT_DIRECT, FRAME_OUTPUT_FINAL,
    FRAME_OUTPUT_INDIRECT, FRAME_OUTPUT_NORMAL, FRAME_OUTPUT_SPECULAR, FRAME_OUTPUT_VOXELS, FRAME_TERM_AO,
    FRAME_TERM_INDIRECT, FRAME_TERM_SPECULAR, MAX_CONES, MAX_LIGHTS, MIN_CONE_STEP_VOXELS,
};
use crate::scene::{Aabb, Light, Scene, Sky};

/// The default AO radius, as a fraction of the scene's largest extent.
pub const DEFAULT_AO_RADIUS_FRACTION: f32 = 0.1;

/// A scene whose every surface is at least this rough skips the specular cone in the final
/// image: the half-angle is then at least 0.81 * 90 = 73 degrees, a lobe as wide as the diffuse
/// gather whose Fresnel weight is 4 % for dielectrics.
pub const SPECULAR_ROUGHNESS_CUTOFF: f32 = 0.9;

/// Shadow and light-view maps are at least this large (and at most the device's 2D limit): the
/// views leave two texels at each edge for filtering.
pub const MIN_SHADOW_MAP_SIZE: u32 = 16;

/// Injection maps are at most this many times smaller along each side than the shadow maps:
/// past it a 1024² view of a room-sized scene leaves fewer than one texel per voxel face of a
/// 128³ grid, and the voxels' radiance rests on single texels.
pub const MAX_INJECTION_STRIDE: u32 = 8;

/// The most bounces [`RenderSettings::bounces`] takes: each is one more pass of cones from
/// the occupied leaves and one more filter up the levels, run whenever the light changes, and
/// past 8 what a bounce adds is ρ^8 of the light, under 2 % for albedos up to 0.6.
pub const MAX_BOUNCES: u32 = 8;

/// The bounces voxgi's tools use without `--bounces` (`render`, `reference`, `view`, the
/// bench's default row), chosen by measurement: the fewest whose indirect light lies within
/// 10 % of 8 bounces' error against the reference that follows every bounce, on both bench
/// scenes (lavapipe, 128³, the bench's views). The built-in Cornell box, whose walls reflect
/// most of their light, needs four (relative MAE 0.59, 0.39, 0.31, 0.28 after 1 to 4 bounces,
/// 0.26 after 8); Sponza two (0.56, 0.50, then 0.49 from 3 to 8). Each bounce is one cone
/// gather per tile of leaves and facing ([`crate::passes::bounce`]), paid when the light
/// changes and not at all in a steady frame.
/// [`RenderSettings::default`] keeps 1: bounces need the leaves' surfaces
/// ([`crate::gi::VoxelSettings::leaf_surfaces`], the octree alone), which an embedding
/// engine asks for.
pub const RECOMMENDED_BOUNCES: u32 = 4;

/// What the frame writes (its linear values and its display image).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "tools", derive(clap::ValueEnum))]
pub enum Output {
    /// direct + AO x indirect + specular + emission, tone-mapped.
    #[default]
    Final,
    /// AO(p) = (1/pi) integral of V_r(p, w)(n.w) over the hemisphere: 1 fully open.
    Ao,
    /// The direct diffuse radiance, shadowed.
    Direct,
    /// The outgoing radiance of one bounce of diffuse light: rho/pi x the cone-gathered
    /// irradiance of directly lit and emissive surfaces.
    Indirect,
    /// The specular term alone.
    Specular,
    /// The G-buffer's base colour.
    Albedo,
    /// The G-buffer's world-space normal, turned to the camera.
    Normal,
    /// Distance from the camera, world units.
    Depth,
    /// The traced structure itself at `RenderSettings::voxel_level` (`--voxel-level`): each
    /// pixel shows the first opaque cell along its ray, with the radiance the cones would gather from it (its
    /// opacity when the frame has no light to inject).
    Voxels,
}

impl Output {
    pub(crate) fn gpu_code(self) -> u32 {
        match self {
            Output::Final => FRAME_OUTPUT_FINAL,
            Output::Ao => FRAME_OUTPUT_AO,
            Output::Direct => FRAME_OUTPUT_DIRECT,
            Output::Indirect => FRAME_OUTPUT_INDIRECT,
            Output::Specular => FRAME_OUTPUT_SPECULAR,
            Output::Albedo => FRAME_OUTPUT_ALBEDO,
            Output::Normal => FRAME_OUTPUT_NORMAL,
            Output::Depth => FRAME_OUTPUT_DEPTH,
            Output::Voxels => FRAME_OUTPUT_VOXELS,
        }
    }

    /// Values per pixel in the linear output: 1 for AO and depth, else 3.
    pub fn channels(self) -> usize {
        match self {
            Output::Ao | Output::Depth => 1,
            _ => 3,
        }
    }

    pub(crate) fn needs_direct(self) -> bool {
        matches!(self, Output::Final | Output::Direct)
    }

    pub(crate) fn needs_diffuse_cones(self) -> bool {
        matches!(self, Output::Final | Output::Ao | Output::Indirect)
    }

    pub(crate) fn gathers_indirect(self) -> bool {
        matches!(self, Output::Final | Output::Indirect)
    }

    pub(crate) fn needs_specular(self) -> bool {
        matches!(self, Output::Final | Output::Specular)
    }

    /// Whether the output is light (final, direct, indirect, specular): exposed and tone-mapped
    /// for display, where the others are shown as their values.
    pub fn is_light(self) -> bool {
        matches!(self, Output::Final | Output::Direct | Output::Indirect | Output::Specular)
    }
}

/// Where the frame's lights come from.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum LightSource {
    /// The scene's lights; a scene without punctual lights (glTF has no core sun or sky) gets
    /// [`crate::gi::default_sun`], whether or not it has emissive materials, and with
    /// [`SkySource::Scene`] the [`crate::gi::default_sky`].
    #[default]
    Scene,
    /// Exactly these lights (none at all when empty).
    Custom(Vec<Light>),
}

impl LightSource {
    /// The lights a frame of a scene with `scene_lights` uses, those that are off included.
    pub fn lights(&self, scene_lights: &[Light]) -> Vec<Light> {
        match self {
            LightSource::Custom(lights) => lights.clone(),
            _ if self.is_default_sun(scene_lights) => vec![crate::gi::default_sun()],
            LightSource::Scene => scene_lights.to_vec(),
        }
    }

    /// The lights a frame of `scene` uses that are on: what an independent renderer of the
    /// same frame must light it with.
    pub fn lights_on(&self, scene: &Scene) -> Vec<Light> {
        self.lights(&scene.lights).into_iter().filter(|light| !light.is_off()).collect()
    }

    /// Whether a scene with `scene_lights` is lit by the default sun.
    fn is_default_sun(&self, scene_lights: &[Light]) -> bool {
        matches!(self, LightSource::Scene) && scene_lights.is_empty()
    }
}

/// Where the frame's sky comes from.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum SkySource {
    /// The sky that comes with the default sun: [`crate::gi::default_sky`] where the frame's
    /// lights are the default sun ([`LightSource::Scene`] of a scene without punctual lights),
    /// none otherwise.
    #[default]
    Scene,
    /// No sky: nothing comes from outside the scene.
    None,
    /// This sky.
    Custom(Sky),
}

impl SkySource {
    /// The sky of a frame lit by `lights` of a scene with `scene_lights`.
    pub fn sky(&self, lights: &LightSource, scene_lights: &[Light]) -> Option<Sky> {
        match self {
            SkySource::Scene => lights.is_default_sun(scene_lights).then(crate::gi::default_sky),
            SkySource::None => None,
            SkySource::Custom(sky) => Some(sky.clone()),
        }
    }
}

/// How a GI frame is rendered: its size, what it outputs, the cone settings and the lights.
/// [`RenderSettings::validate`] says why settings cannot be rendered; [`RenderSettings::clamped`]
/// moves requests that have a nearest meaningful value there first.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// What the frame writes.
    pub output: Output,
    /// AO counts occluders within this distance, world units; `None`:
    /// [`DEFAULT_AO_RADIUS_FRACTION`] of the scene's largest extent.
    pub ao_radius: Option<f32>,
    /// Diffuse cones per pixel, 1 to [`MAX_CONES`].
    pub cones: u32,
    /// Diffuse cones start this far along the normal, in leaf voxels. With clipped kernels the
    /// first samples of a cone that rises slowly are skipped until even the finest kernel
    /// clears the start surface's voxels; over those steps the cone probes the leaves it
    /// passes, so an occluder beside the surface (a crease's other wall) still stops it.
    pub cone_offset: f32,
    /// The specular cone starts this far along the normal, in leaf voxels. Its kernels are not
    /// clipped, so nearer starts let its first samples see the surface's own voxels.
    pub specular_offset: f32,
    /// A cone step, as a fraction of the cone's diameter.
    pub step: f32,
    /// Clip each diffuse cone sample's filter kernel: no wider than keeps it above the surface
    /// the cone starts from (so a flat surface does not occlude itself) and, for AO, short of
    /// the AO radius (so occluders beyond it do not count); the clipped samples are finer and
    /// their steps shorter. Marches that gather radiance clip only with `interleaved_cones`
    /// (see [`crate::passes::cone_trace`]). Off: every sample takes the cone's diameter.
    pub clip_kernels: bool,
    /// Each pixel of a 4 x 4 tile traces its own stratified copy of the diffuse cone layout,
    /// and a depth- and normal-aware filter averages the copies back together
    /// ([`crate::passes::diffuse_filter`]): 6 cones act like 96 directions, without the
    /// fixed layout's images of bright surfaces. Off: every pixel traces the same layout and
    /// nothing is filtered.
    pub interleaved_cones: bool,
    /// AO weights each occluder by its distance, f(r) = 1 − r / R (R the AO radius), as seen
    /// through what lies in front of it: AO = 1 − (1/π)∫ f(r(ω)) (n·ω) dω with r(ω) the first
    /// hit, so occluders fade in as they come within the radius instead of appearing at it
    /// (`voxgi reference --output ao-falloff` renders the same). Off: every occluder within R
    /// counts whole.
    pub ao_falloff: bool,
    /// How far cones travel, world units; `None`: the voxel volume's diagonal.
    pub max_distance: Option<f32>,
    /// Exposure in stops: the linear image is multiplied by 2^exposure before tone mapping;
    /// with `auto_exposure`, the compensation added to the measured exposure.
    pub exposure: f32,
    /// The frame measures its exposure from its own light (outputs that are light: final,
    /// direct, indirect, specular; not the voxel view): the geometric mean luminance of the
    /// brighter half of the pixels that see geometry, less their brightest 5 %, is brought to
    /// 0.3 (shown at about 0.7), `exposure` stops on top; see [`crate::passes::exposure`]. It costs
    /// two small passes and a display pass after the composite; the reading is in
    /// [`crate::gi::FrameTargets::exposure_reading`]. Off: `exposure` alone.
    pub auto_exposure: bool,
    /// With auto exposure and `Some(rate)` (in (0, 1]), each frame moves its exposure `rate` of
    /// the way, in stops, from the last one the same [`crate::gi::FrameTargets`] applied toward
    /// what it measures, as eyes adapt: a camera turning from a sunlit wall to a shaded arcade
    /// brightens over frames instead of at once (after k frames, (1 − rate)^k of the step is
    /// left). The first frame after an allocation, a resize or
    /// [`crate::gi::FrameTargets::reset_history`] takes its own measure. `None`: every frame its
    /// own measure.
    pub exposure_adaptation: Option<f32>,
    /// Texels along each side of a shadow and light-view map.
    pub shadow_map_size: u32,
    /// Light injection reads light-view maps `injection_stride` times smaller along each side
    /// than the shadow maps (1: the same render serves both). Above 1 the shadow maps are
    /// rendered depth only and the injection maps apart: injection and those maps cost about
    /// 1 / stride² as much, the shadows keep their resolution, and each voxel's radiance is a
    /// mean over fewer points of its surface ([`crate::passes::light_view`]). 1 to
    /// [`MAX_INJECTION_STRIDE`], dividing `shadow_map_size`.
    pub injection_stride: u32,
    /// Filter radiance anisotropically (six directions per value, composited front to back
    /// along each axis) rather than by plain averages: thin walls stay opaque at coarse levels.
    pub anisotropic: bool,
    /// Keep lit-side lobes: per voxel the mean normal of the surface light was injected from,
    /// weighted like its radiance and filtered up the levels with it, and a cone sample sees
    /// the radiance only from in front of that surface (`lobe_share` in glsl/opacity.glsl;
    /// see [`crate::passes::radiance`]), so a wall one voxel thin does not shine its lit side
    /// into the room behind it. With `anisotropic`, unpacked radiance; packed and isotropic
    /// radiance and dynamic objects' grid keep none. A seventh value per cell of every level
    /// (bricks, dense lattice), the leaves' lobes (16 bytes per octree leaf, 8 per dense voxel)
    /// and their sums (12 bytes per voxel and sum set, 24 in fixed point), and one more fetch
    /// per radiance sample.
    pub lit_side_lobes: bool,
    /// Keep the octree's radiance bricks packed: premultiplied colour alone in 32 bits
    /// (R11G11B10F) instead of colour and opacity in 64 (RGBA16F), the opacity read from the
    /// directional opacity bricks in one more fetch per sample; the bricks take half the memory.
    /// Needs `anisotropic` and the octree (the dense lattice stays RGBA16F); see
    /// [`crate::passes::radiance`].
    pub packed_radiance: bool,
    /// For a scene with dynamic objects and an octree: keep the static structure's injection
    /// sums per light view (32 bytes per occupied leaf and view rather than 32 per leaf), so
    /// that a move draws, injects and filters again only the parts of the views and of the
    /// structure it changed. Off: one set of sums, every view injected again whole and the
    /// structure filtered whole after every move. Both are 64-bit fixed point in each light's
    /// units, so the static structure's light is the same to the bit either way.
    pub view_sums: bool,
    /// The lights the frame uses.
    pub lights: LightSource,
    /// The radiance from outside the scene: cones that leave the volume, or reach the end of
    /// their march, with transmittance left gather it along their direction, filtered to their
    /// aperture (indirect diffuse and specular; AO stays the occlusion within its radius).
    /// Without one ([`SkySource::None`], or the default of a scene with lights) nothing comes
    /// from outside, and no sky map is uploaded or sampled.
    pub sky: SkySource,
    /// Which terms the final image adds; a term that is off is not computed.
    pub terms: FinalTerms,
    /// The level [`Output::Voxels`] shows (0: the root's 2^3 cells; the finest is the leaf
    /// level - 1, whose cells are leaf voxels); `None`: the finest.
    pub voxel_level: Option<u32>,
    /// Diffuse reflections between a light (or the sky) and the surfaces the cones light, 1 to
    /// [`MAX_BOUNCES`]: 1 gathers the light the voxels reflect directly; each more is one pass
    /// of the diffuse cones from the occupied leaves of the octree along their mean normals (one
    /// gather per tile of siblings facing one way), each leaf's radiance becoming its direct
    /// light plus ρ × what it gathered ([`crate::passes::bounce`]),
    /// recorded with the radiance update when the light, the sky or the cone settings change
    /// (steady frames pay nothing). Needs the octree built with
    /// [`crate::gi::VoxelSettings::leaf_surfaces`]. Default 1; [`RECOMMENDED_BOUNCES`] is
    /// what the measurements ask for.
    pub bounces: u32,
    /// With `Some(k)`, the bounces after a change of the light are spread over frames, k per
    /// frame, each frame's cones seeing those done so far (the light converges in
    /// ⌈(bounces − 1) / k⌉ frames, each paying k bounces); `None`: all of them in the frame of
    /// the change.
    pub bounces_per_frame: Option<u32>,
    /// Shadow the direct light of each light with a size ([`Light::size`]: a sphere's radius,
    /// a sun's angular diameter) by a cone through the voxels' opacity towards it, whose
    /// transmittance is the fraction of the light a surface sees: penumbrae that widen with the
    /// distance to the occluder ([`crate::passes::direct_light`]). Lights of no size, and the
    /// light injected into the voxels, keep the shadow maps. Off: every light's shadow maps.
    pub soft_shadows: bool,
    /// With `Some(blend)`, AO and indirect light are blended over frames: each frame's value
    /// weighs `blend` (in (0, 1]) against the history the same [`crate::gi::FrameTargets`] drew,
    /// reprojected to the new camera and dropped where it saw another surface
    /// ([`crate::passes::temporal`]). Light that changes reaches its new value by
    /// (1 − blend)^frames. `None`: every frame stands alone.
    pub temporal_blend: Option<f32>,
}

/// The terms of [`Output::Final`] beyond direct light and emission, each of which can be left
/// out to see what it contributes (the other outputs show one term and ignore this).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FinalTerms {
    /// AO darkens the indirect light.
    pub ao: bool,
    /// Cone-gathered indirect diffuse light.
    pub indirect: bool,
    /// The specular cone.
    pub specular: bool,
}

impl Default for FinalTerms {
    fn default() -> Self {
        Self { ao: true, indirect: true, specular: true }
    }
}

impl FinalTerms {
    /// Each term with whether it is on, its name and its `FRAME_TERM_*` bit.
    fn each(self) -> [(bool, &'static str, u32); 3] {
        [
            (self.ao, "AO", FRAME_TERM_AO),
            (self.indirect, "indirect", FRAME_TERM_INDIRECT),
            (self.specular, "specular", FRAME_TERM_SPECULAR),
        ]
    }

    /// The `FRAME_TERM_*` bits of the terms that are on.
    pub(crate) fn gpu_bits(self) -> u32 {
        self.each().into_iter().filter(|(on, ..)| *on).fold(0, |bits, (.., bit)| bits | bit)
    }

    /// The names of the terms that are off ("AO", "indirect", "specular"), for messages.
    pub fn left_out(self) -> Vec<&'static str> {
        self.each().into_iter().filter(|(on, ..)| !on).map(|(_, name, _)| name).collect()
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            output: Output::Final,
            ao_radius: None,
            cones: 6,
            cone_offset: 1.0,
            specular_offset: 2.0,
            step: 0.5,
            clip_kernels: true,
            interleaved_cones: true,
            ao_falloff: false,
            max_distance: None,
            exposure: 0.0,
            auto_exposure: false,
            exposure_adaptation: None,
            shadow_map_size: 1024,
            injection_stride: 1,
            anisotropic: true,
            lit_side_lobes: true,
            packed_radiance: false,
            view_sums: true,
            lights: LightSource::Scene,
            sky: SkySource::Scene,
            terms: FinalTerms::default(),
            voxel_level: None,
            bounces: 1,
            bounces_per_frame: None,
            soft_shadows: false,
            temporal_blend: None,
        }
    }
}

impl RenderSettings {
    /// Whether frames with these settings need the octree's leaf surfaces
    /// ([`crate::gi::VoxelSettings::leaf_surfaces`]): they bounce the light.
    pub fn needs_leaf_surfaces(&self) -> bool {
        self.bounces > 1
    }

    pub(crate) fn needs_direct(&self) -> bool {
        self.output.needs_direct()
    }

    /// Indirect light in the image: the indirect output, or the final image with that term on.
    pub(crate) fn gathers_indirect(&self) -> bool {
        match self.output {
            Output::Final => self.terms.indirect,
            output => output.gathers_indirect(),
        }
    }

    pub(crate) fn needs_diffuse_cones(&self) -> bool {
        match self.output {
            // AO only darkens the indirect term.
            Output::Final => self.terms.indirect,
            output => output.needs_diffuse_cones(),
        }
    }

    pub(crate) fn needs_specular(&self) -> bool {
        match self.output {
            Output::Final => self.terms.specular,
            output => output.needs_specular(),
        }
    }

    /// The AO radius in world units for a scene within `bounds`.
    pub fn ao_radius_within(&self, bounds: &Aabb) -> f64 {
        let extent = f64::from(bounds.size().max_element());
        self.ao_radius.map_or(extent * f64::from(DEFAULT_AO_RADIUS_FRACTION), f64::from)
    }

    /// These settings with requests that have a nearest meaningful value moved there, and a
    /// warning for each: a cone step below 0 becomes 0. A step of 0 marches every cone in
    /// steps of `MIN_CONE_STEP_VOXELS` leaf voxels, the floor the GPU applies to every step.
    pub fn clamped(mut self) -> (Self, Vec<String>) {
        let mut warnings = Vec::new();
        if self.step < 0.0 {
            warnings.push(format!("cone step {} is negative: clamped to 0", self.step));
            self.step = 0.0;
        }
        if self.step == 0.0 {
            warnings.push(format!(
                "cone step 0: every cone advances {MIN_CONE_STEP_VOXELS} leaf voxels per step, the slowest march"
            ));
        }
        (self, warnings)
    }

    /// Why these settings cannot be rendered, if they cannot.
    pub fn validate(&self, max_image_size: u32) -> Result<()> {
        let limit = |what: &'static str, requested: u64, limit: u64, why: &'static str| {
            Err(Error::Limit { what, requested, limit, why })
        };
        // A count that must lie in 1..=limit: below it is a minimum's error, above a limit's.
        let count = |what: &'static str, requested: u32, limit: u32, why: &'static str| match requested {
            0 => Err(Error::Minimum { what, requested: 0, minimum: 1, why }),
            _ => Err(Error::Limit { what, requested: u64::from(requested), limit: u64::from(limit), why }),
        };
        if self.width == 0 || self.height == 0 {
            return Err(Error::InvalidArgument(format!("image size {}x{} has no pixels", self.width, self.height)));
        }
        if self.width.max(self.height) > max_image_size {
            return limit(
                "image side",
                u64::from(self.width.max(self.height)),
                u64::from(max_image_size),
                "maxImageDimension2D and maxFramebufferWidth/Height of the device",
            );
        }
        if !(1..=MAX_BOUNCES).contains(&self.bounces) {
            return count(
                "bounces",
                self.bounces,
                MAX_BOUNCES,
                "1 (the light the voxels reflect directly; for none, leave the indirect term out) to MAX_BOUNCES",
            );
        }
        if let Some(rate) = self.exposure_adaptation.filter(|rate| !(*rate > 0.0 && *rate <= 1.0)) {
            return Err(Error::InvalidArgument(format!(
                "exposure adaptation {rate} must lie in (0, 1]: the share of the step a frame takes (1: at once)"
            )));
        }
        if let Some(blend) = self.temporal_blend.filter(|blend| !(*blend > 0.0 && *blend <= 1.0)) {
            return Err(Error::InvalidArgument(format!(
                "temporal blend {blend} must lie in (0, 1]: the new frame's weight against the history (1: no history)"
            )));
        }
        if self.bounces_per_frame == Some(0) {
            return Err(Error::InvalidArgument(
                "bounces per frame must be at least 1 (None: every bounce in the frame of a light change)".into(),
            ));
        }
        if !(1..=MAX_CONES).contains(&self.cones) {
            return count("diffuse cones", self.cones, MAX_CONES, "1 to MAX_CONES cones");
        }
        if !(MIN_SHADOW_MAP_SIZE..=max_image_size).contains(&self.shadow_map_size) {
            return Err(Error::InvalidArgument(format!(
                "shadow map size {} must lie in {MIN_SHADOW_MAP_SIZE}..={max_image_size}",
                self.shadow_map_size
            )));
        }
        if !(1..=MAX_INJECTION_STRIDE).contains(&self.injection_stride) {
            return count(
                "injection stride",
                self.injection_stride,
                MAX_INJECTION_STRIDE,
                "injection maps 1 to MAX_INJECTION_STRIDE times smaller than the shadow maps",
            );
        }
        if self.shadow_map_size % self.injection_stride != 0 {
            return Err(Error::InvalidArgument(format!(
                "injection stride {} must divide the shadow map size {}: the injection maps are that many times smaller",
                self.injection_stride, self.shadow_map_size
            )));
        }
        if self.packed_radiance && !self.anisotropic {
            return Err(Error::InvalidArgument(
                "packed radiance needs anisotropic radiance: the opacity it leaves out is read from the directional \
                 opacity bricks, which isotropic radiance does not match"
                    .into(),
            ));
        }
        let positive = |name: &str, value: Option<f32>| match value {
            Some(v) if !(v.is_finite() && v > 0.0) => {
                Err(Error::InvalidArgument(format!("{name} {v} must be finite and positive")))
            }
            _ => Ok(()),
        };
        positive("AO radius", self.ao_radius)?;
        positive("maximum cone distance", self.max_distance)?;
        if !(self.step.is_finite() && self.step >= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "cone step {} must be finite and >= 0 (see RenderSettings::clamped)",
                self.step
            )));
        }
        if !(self.cone_offset.is_finite() && self.cone_offset >= 0.0) {
            return Err(Error::InvalidArgument(format!("cone offset {} must be finite and >= 0", self.cone_offset)));
        }
        if !(self.specular_offset.is_finite() && self.specular_offset >= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "specular offset {} must be finite and >= 0",
                self.specular_offset
            )));
        }
        if !self.exposure.is_finite() {
            return Err(Error::InvalidArgument(format!("exposure {} must be finite", self.exposure)));
        }
        if let SkySource::Custom(sky) = &self.sky {
            sky.validate()?;
        }
        if let LightSource::Custom(lights) = &self.lights {
            if lights.len() > MAX_LIGHTS as usize {
                return limit("lights", lights.len() as u64, u64::from(MAX_LIGHTS), "MAX_LIGHTS lights per frame");
            }
            for (i, light) in lights.iter().enumerate() {
                light
                    .validate()
                    .map_err(|message| Error::InvalidArgument(format!("light {i} '{}' {message}", light.name)))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_injection_stride_out_of_range_or_not_dividing_the_map_is_refused() {
        let with = |injection_stride: u32, shadow_map_size: u32| {
            RenderSettings { injection_stride, shadow_map_size, ..Default::default() }.validate(4096)
        };
        assert!(with(1, 1024).is_ok() && with(MAX_INJECTION_STRIDE, 1024).is_ok() && with(2, 1000).is_ok());
        let Err(Error::Minimum { what, requested, minimum, .. }) = with(0, 1024) else {
            panic!("stride 0 was accepted or refused as beyond a limit");
        };
        assert_eq!((what, requested, minimum), ("injection stride", 0, 1));
        let Err(Error::Limit { what, requested, limit, .. }) = with(MAX_INJECTION_STRIDE * 2, 1024) else {
            panic!("stride {} was accepted", MAX_INJECTION_STRIDE * 2);
        };
        assert_eq!(
            (what, requested, limit),
            ("injection stride", u64::from(MAX_INJECTION_STRIDE * 2), u64::from(MAX_INJECTION_STRIDE))
        );
        let message = with(3, 1024).expect_err("3 does not divide 1024").to_string();
        assert!(message.contains("injection stride 3") && message.contains("1024"), "{message}");
    }

    #[test]
    fn a_scene_without_punctual_lights_gets_the_default_sun_and_its_sky_whatever_it_emits() {
        let lamp = Light::point("lamp", glam::Vec3::Y, glam::Vec3::ONE, 1.0);
        assert_eq!(LightSource::Scene.lights(&[]), vec![crate::gi::default_sun()]);
        assert_eq!(LightSource::Scene.lights(std::slice::from_ref(&lamp)), vec![lamp.clone()]);
        assert_eq!(SkySource::Scene.sky(&LightSource::Scene, &[]), Some(crate::gi::default_sky()));
        // The default sky comes only with the default sun.
        assert_eq!(SkySource::Scene.sky(&LightSource::Scene, std::slice::from_ref(&lamp)), None);
        assert_eq!(SkySource::Scene.sky(&LightSource::Custom(Vec::new()), &[]), None);
        assert_eq!(SkySource::None.sky(&LightSource::Scene, &[]), None);
        let sky = Sky::uniform(glam::Vec3::ONE).expect("sky");
        assert_eq!(SkySource::Custom(sky.clone()).sky(&LightSource::Custom(vec![lamp]), &[]), Some(sky));
    }

    #[test]
    fn packed_radiance_needs_anisotropic_radiance() {
        let with = |packed_radiance: bool, anisotropic: bool| {
            RenderSettings { packed_radiance, anisotropic, ..Default::default() }.validate(4096)
        };
        assert!(with(true, true).is_ok() && with(false, false).is_ok());
        let message = with(true, false).expect_err("packed isotropic radiance").to_string();
        assert!(message.contains("packed radiance") && message.contains("anisotropic"), "{message}");
    }
}
