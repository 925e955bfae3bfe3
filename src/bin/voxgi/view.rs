//! The arguments `render`, `view`, `reference` and `bench` share: the scene, the camera, the
//! image size and the output conventions (AO radius, exposure, sky), and the GI frame's settings.

use std::path::PathBuf;

use anyhow::{Context as _, bail};

use glam::Vec3;
use voxgi::gi::{
    Averaging, LightSource, MAX_BOUNCES, Output, RECOMMENDED_BOUNCES, RenderSettings, SkySource, StructureKind,
    VoxelSettings, default_sky, default_sun,
};
use voxgi::output::read_sky;
use voxgi::passes::voxelize::VoxelMode;
use voxgi::reference::ReferenceBounces;
use voxgi::scene::{Camera, DEFAULT_FOV_Y_DEGREES, Light, LightKind, Scene, Sky};

use crate::Voxelizer;

#[derive(clap::Args)]
pub struct ViewArgs {
    /// glTF 2.0 scene (.gltf or .glb); without it, the built-in Cornell box.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Refuse a scene the loader warned about (a texture it could not read, points or lines it
    /// skipped) instead of going on without what it left out.
    #[arg(long)]
    pub strict: bool,
    /// Camera position (world units), with --camera-target.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "camera_target")]
    camera_pos: Option<Vec3>,
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "camera_pos")]
    camera_target: Option<Vec3>,
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,1,0")]
    camera_up: Vec3,
    /// The scene's N-th glTF camera (in the order of the glTF cameras). Default: the first, if
    /// the scene has one, else a raised three-quarter view of the scene's bounds.
    #[arg(long, conflicts_with = "camera_pos")]
    camera: Option<usize>,
    /// Vertical field of view in degrees (default: the glTF camera's, else 45).
    #[arg(long)]
    fov_y: Option<f32>,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, value_parser = parse_size, default_value = "640x480")]
    pub size: (u32, u32),
    /// AO distance in world units (default: 10 % of the scene's largest extent).
    #[arg(long)]
    pub ao_radius: Option<f32>,
    /// Exposure before tone mapping: `auto` (measured from the frame's light: the brighter half
    /// of what it sees, less its highlights, shown at about 0.7), `auto+EV` / `auto-EV` (with
    /// compensation), or a fixed number of stops.
    #[arg(long, value_parser = parse_exposure, default_value = "auto", allow_hyphen_values = true)]
    pub exposure: Exposure,
    /// Light from outside the scene, gathered by the cones that leave it: R,G,B (one radiance
    /// everywhere), `daylight` (a clear sky whose glow follows the scene's first sun, else the
    /// default sun), or an equirectangular .hdr or .exr image (row 0 at the zenith). Default: a
    /// scene without punctual lights gets the default sun and its daylight sky, others no sky.
    #[arg(long)]
    sky: Option<String>,
    /// Multiplies the sky's radiance.
    #[arg(long, default_value_t = 1.0, requires = "sky", allow_hyphen_values = true)]
    sky_intensity: f32,
    /// A scene without punctual lights gets no default sun and no default sky (emitters, and
    /// --sky if given, are its only light).
    #[arg(long)]
    no_default_light: bool,
    /// The direction X,Y,Z the default sun's light travels in, instead of the default (from
    /// above, behind a camera on +Z); its daylight sky follows it. For scenes without
    /// punctual lights.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, conflicts_with = "no_default_light")]
    sun: Option<Vec3>,
    /// Diffuse reflections between a light and the surfaces the cones light: 1 (the light a
    /// surface reflects directly) up to 8 on the GPU, each one more pass of cones from every
    /// voxel, run when the light changes; `all` for the reference alone. Default 4, the fewest
    /// within 10 % of 8 bounces' error on the bench scenes (`view`: one a frame; the dense grid,
    /// which has no bounces: 1).
    #[arg(long)]
    bounces: Option<ReferenceBounces>,
    /// The angular diameter in degrees of the directional lights (the scene's, or the default
    /// sun; the sun's is 0.53), up to 90: the reference renders them as disks, and
    /// --soft-shadows traces their shadows by cones. Default 0: parallel light, hard shadows.
    #[arg(long, allow_hyphen_values = true)]
    sun_angle: Option<f32>,
    /// The radius in world units of the point and spot lights, which become spheres: the
    /// reference renders them as such, and --soft-shadows traces their shadows by cones.
    /// Default 0: points, hard shadows.
    #[arg(long, allow_hyphen_values = true)]
    light_radius: Option<f32>,
}

/// The GPU frame's bounces without `--bounces`: the measured count where the structure bounces
/// the light.
fn default_gpu_bounces(structure: StructureKind) -> u32 {
    match structure {
        StructureKind::Octree => RECOMMENDED_BOUNCES,
        StructureKind::Dense => 1,
    }
}

fn parse_vec3(text: &str) -> Result<Vec3, String> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>().map_err(|e| format!("'{v}': {e}")))
        .collect::<Result<_, _>>()?;
    match values[..] {
        [x, y, z] if values.iter().all(|v| v.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("'{text}' is not three finite numbers X,Y,Z")),
    }
}

/// `--exposure`: measured with a compensation, or fixed, in stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    Auto(f32),
    Fixed(f32),
}

impl Exposure {
    /// The stops `RenderSettings::exposure` takes (the compensation for auto).
    pub fn stops(self) -> f32 {
        match self {
            Exposure::Auto(stops) | Exposure::Fixed(stops) => stops,
        }
    }

    pub fn is_auto(self) -> bool {
        matches!(self, Exposure::Auto(_))
    }
}

fn parse_exposure(text: &str) -> Result<Exposure, String> {
    let number = |v: &str| match v.trim().parse::<f32>() {
        Ok(stops) if stops.is_finite() => Ok(stops),
        _ => Err(format!("'{text}' is not `auto`, `auto+EV`, `auto-EV` or a finite number of stops")),
    };
    match text.strip_prefix("auto") {
        Some("") => Ok(Exposure::Auto(0.0)),
        Some(compensation) if compensation.starts_with(['+', '-']) => Ok(Exposure::Auto(number(compensation)?)),
        Some(_) => Err(format!("'{text}' is not `auto`, `auto+EV`, `auto-EV` or a finite number of stops")),
        None => Ok(Exposure::Fixed(number(text)?)),
    }
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(|| format!("'{text}' is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|e| format!("'{v}': {e}"));
    Ok((parse(w)?, parse(h)?))
}

impl ViewArgs {
    /// `--bounces` for the GPU frame on `structure`, which takes a count
    /// ([`RECOMMENDED_BOUNCES`] without the option, 1 on the dense grid).
    pub fn gpu_bounces(&self, structure: StructureKind) -> anyhow::Result<u32> {
        match self.bounces {
            None => Ok(default_gpu_bounces(structure)),
            Some(ReferenceBounces::Count(count)) => Ok(count),
            Some(ReferenceBounces::All) => {
                bail!("--bounces all: the GPU frame takes a count, 1 to {MAX_BOUNCES}; `all` is the reference's")
            }
        }
    }

    /// `--bounces` for the reference ([`RECOMMENDED_BOUNCES`] without the option).
    pub fn reference_bounces(&self) -> ReferenceBounces {
        self.bounces.unwrap_or(ReferenceBounces::Count(RECOMMENDED_BOUNCES))
    }

    /// Whether `--sun-angle` or `--light-radius` gives lights a size.
    pub fn sizes_lights(&self) -> bool {
        self.sun_angle.is_some() || self.light_radius.is_some()
    }

    /// The lights: the scene's, with the default sun (along `--sun` if given) unless
    /// `--no-default-light`; the sizes `--sun-angle` and `--light-radius` give them.
    pub fn lights(&self, scene: &Scene) -> anyhow::Result<LightSource> {
        let source = self.light_source(scene)?;
        if !self.sizes_lights() {
            return Ok(source);
        }
        let mut lights = source.lights(&scene.lights);
        let is_sun = |light: &Light| light.kind == LightKind::Directional;
        let count = lights.len();
        if self.sun_angle.is_some() && !lights.iter().any(is_sun) {
            bail!("--sun-angle: none of the frame's {count} lights is a directional light");
        }
        if self.light_radius.is_some() && lights.iter().all(is_sun) {
            bail!("--light-radius: none of the frame's {count} lights is a point or spot light");
        }
        for light in &mut lights {
            let (option, size) = if is_sun(light) {
                ("--sun-angle", self.sun_angle.map(f32::to_radians))
            } else {
                ("--light-radius", self.light_radius)
            };
            if let Some(size) = size {
                light.size = size;
                light.validate().map_err(|message| anyhow::anyhow!("{option}: light '{}' {message}", light.name))?;
            }
        }
        Ok(LightSource::Custom(lights))
    }

    fn light_source(&self, scene: &Scene) -> anyhow::Result<LightSource> {
        Ok(match self.sun {
            Some(_) if !scene.lights.is_empty() => bail!(
                "--sun replaces the default sun, and {} has {} punctual lights of its own",
                scene.name,
                scene.lights.len()
            ),
            Some(direction) if direction.length() < 1e-6 => bail!("--sun {direction} has no direction"),
            Some(direction) => LightSource::Custom(vec![Light { direction: direction.normalize(), ..default_sun() }]),
            None if self.no_default_light => LightSource::Custom(scene.lights.clone()),
            None => LightSource::Scene,
        })
    }

    /// The sky `--sky` names, at `--sky-intensity`; without it the default sun's sky (for
    /// `--sun`, if given) where the scene gets the default sun, unless `--no-default-light`.
    pub fn sky(&self, scene: &Scene) -> anyhow::Result<SkySource> {
        let Some(text) = self.sky.as_deref() else {
            return Ok(match self.sun {
                Some(direction) => SkySource::Custom(Sky::daylight(direction)?),
                None if self.no_default_light => SkySource::None,
                // Sized lights are a custom list (see `lights`), which the default sky does not
                // follow by itself.
                None if self.sizes_lights() && scene.lights.is_empty() => SkySource::Custom(default_sky()),
                None => SkySource::Scene,
            });
        };
        let sky = if text == "daylight" {
            let lights = self.lights(scene)?.lights_on(scene);
            let sun = lights.iter().find(|light| light.kind == LightKind::Directional);
            Sky::daylight(sun.map_or(default_sun().direction, |sun| sun.direction))?
        } else if let Ok(radiance) = parse_vec3(text) {
            Sky::uniform(radiance)?
        } else {
            read_sky(std::path::Path::new(text)).with_context(|| format!("--sky {text}"))?
        };
        let sky = sky.with_intensity(self.sky_intensity);
        sky.validate().with_context(|| format!("--sky-intensity {}", self.sky_intensity))?;
        Ok(SkySource::Custom(sky))
    }

    pub fn camera(&self, scene: &Scene) -> anyhow::Result<Camera> {
        self.camera_framing(scene, &scene.bounds())
    }

    /// [`ViewArgs::camera`], the default view framing `bounds` instead of the scene's.
    pub fn camera_framing(&self, scene: &Scene, bounds: &voxgi::scene::Aabb) -> anyhow::Result<Camera> {
        let aspect = self.size.0 as f32 / self.size.1.max(1) as f32;
        let fov = |default: f32| self.fov_y.map_or(default, f32::to_radians);
        let camera = match (self.camera, self.camera_pos, self.camera_target) {
            (Some(index), _, _) => {
                let Some(camera) = scene.cameras.get(index) else {
                    match scene.cameras.len() {
                        0 => bail!("--camera {index}: {} has no cameras", scene.name),
                        1 => bail!("--camera {index}: {} has one camera, --camera 0", scene.name),
                        count => bail!("--camera {index}: {} has {count} cameras, 0 to {}", scene.name, count - 1),
                    }
                };
                Camera { fov_y: fov(camera.fov_y), ..camera.clone() }
            }
            (None, Some(position), Some(target)) => {
                Camera::look_at(position, target, self.camera_up, fov(DEFAULT_FOV_Y_DEGREES.to_radians()))
            }
            _ => scene.default_camera_over(bounds, aspect, self.fov_y.map(f32::to_radians)),
        };
        if let (Some(degrees), Some(_)) = (self.fov_y, camera.orthographic) {
            bail!("--fov-y {degrees}: camera '{}' is orthographic, it has no field of view", camera.name);
        }
        camera.validate().map_err(|message| anyhow::anyhow!("camera: {message}"))?;
        Ok(camera)
    }
}

/// A scene standing still at a time of one of its animations, for `render`, `reference` and
/// `bench` (`view` plays its animation instead).
#[derive(clap::Args)]
pub struct PoseArgs {
    /// Pose the scene standing still at --time seconds into its N-th glTF animation: the nodes
    /// it moves, the morph weights it drives and the skinned meshes their joints move.
    #[arg(long, requires = "time")]
    animation: Option<usize>,
    /// Seconds into --animation (looped over its duration).
    #[arg(long, requires = "animation", allow_hyphen_values = true)]
    time: Option<f32>,
}

impl PoseArgs {
    /// `scene` posed at `--time` into `--animation`, or as it is without them.
    pub fn posed(&self, scene: Scene) -> anyhow::Result<Scene> {
        let (Some(index), Some(time)) = (self.animation, self.time) else { return Ok(scene) };
        let Some(animation) = scene.animations.get(index) else {
            bail!("--animation {index}: {} has {} animations", scene.name, scene.animations.len());
        };
        if !time.is_finite() {
            bail!("--time {time}: not a finite number of seconds");
        }
        Ok(scene.posed(Some(animation), time))
    }
}

/// The voxel and cone settings of a GI frame, shared by `render` and `view`.
#[derive(clap::Args)]
pub struct GiArgs {
    /// Voxels along each axis of the grid (a power of two).
    #[arg(long, default_value_t = 128)]
    pub res: u32,
    #[arg(long, value_enum, default_value_t = StructureKind::Octree)]
    structure: StructureKind,
    #[arg(long, value_enum, default_value_t = VoxelMode::Conservative)]
    mode: VoxelMode,
    #[arg(long, value_enum, default_value_t = Voxelizer::Hybrid)]
    voxelizer: Voxelizer,
    #[command(flatten)]
    split: crate::SplitArgs,
    #[arg(long, value_enum, default_value_t = Output::Final)]
    pub output: Output,
    /// Diffuse cones per pixel, 1 to 64.
    #[arg(long, default_value_t = 6)]
    cones: u32,
    /// Diffuse cones' start offset along the normal, in voxels.
    #[arg(long, default_value_t = RenderSettings::default().cone_offset)]
    cone_offset: f32,
    /// The specular cone's start offset along the normal, in voxels.
    #[arg(long, default_value_t = RenderSettings::default().specular_offset)]
    specular_offset: f32,
    /// Cone step as a fraction of the cone's diameter (below 0: clamped to 0, with a warning).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    step: f32,
    /// How far cones travel, world units (default: the voxel volume's diagonal).
    #[arg(long)]
    max_distance: Option<f32>,
    /// Texels along each side of a shadow / light-view map.
    #[arg(long, default_value_t = 1024)]
    shadow_size: u32,
    /// Light injection reads light-view maps N times smaller along each side than the shadow
    /// maps (N divides --shadow-size, at most 8; 1: one render serves both): injection and its
    /// maps cost about 1/N^2, shadows keep their resolution.
    #[arg(long, default_value_t = 1)]
    injection_stride: u32,
    /// With --structure dense: average each voxel's attributes by a packed RGBA8
    /// compare-and-swap running mean (4 bytes per attribute) instead of exact sums.
    #[arg(long)]
    running_mean: bool,
    /// Filter radiance and opacity by plain 8-child averages instead of the six directional
    /// values per voxel.
    #[arg(long)]
    isotropic: bool,
    /// Octree leaves radiate isotropically instead of toward the side they were lit from (see
    /// `RenderSettings::lit_side_lobes`).
    #[arg(long)]
    no_lit_side_lobes: bool,
    /// Diffuse cone samples take the cone's diameter, even where their filter reaches below the
    /// surface the cone starts from or past the AO radius (see `RenderSettings::clip_kernels`).
    #[arg(long)]
    unclipped_kernels: bool,
    /// Every pixel traces the same diffuse cone layout, unfiltered, instead of its own copy of
    /// it in a 4x4 tile averaged by the diffuse filter (see `RenderSettings::interleaved_cones`).
    #[arg(long)]
    fixed_cones: bool,
    /// AO weights each occluder by 1 - distance / AO radius (see `RenderSettings::ao_falloff`).
    #[arg(long)]
    ao_falloff: bool,
    /// Octree only: keep the radiance bricks packed (colour alone, R11G11B10F, half their memory),
    /// the opacity read from the directional opacity bricks.
    #[arg(long)]
    packed_radiance: bool,
    /// With dynamic objects (octree): one set of light-injection sums, every light view injected
    /// again after a move, instead of sums kept per view.
    #[arg(long)]
    no_view_sums: bool,
    /// With --output voxels: the level shown, 0 (the root's cells) to the leaf level - 1
    /// (default: the finest).
    #[arg(long)]
    voxel_level: Option<u32>,
    /// Shadow the lights given a size (--sun-angle, --light-radius) by cones through the
    /// voxels' opacity: penumbrae that widen with the distance to the occluder.
    #[arg(long)]
    pub soft_shadows: bool,
    /// Blend AO and indirect light over frames: each frame weighs BLEND (0 < BLEND <= 1)
    /// against the last one's, reprojected to the new camera and dropped where it saw another
    /// surface (`view`; `render`'s timed frames repeat one view, which the filter leaves as it
    /// is, so there it is only timed).
    #[arg(long, value_name = "BLEND")]
    pub temporal: Option<f32>,
}

impl GiArgs {
    pub fn settings(&self, view: &ViewArgs) -> anyhow::Result<RenderSettings> {
        if self.soft_shadows && !view.sizes_lights() {
            bail!("--soft-shadows shades the lights that have a size: give --sun-angle DEG or --light-radius M");
        }
        Ok(RenderSettings {
            width: view.size.0,
            height: view.size.1,
            output: self.output,
            ao_radius: view.ao_radius,
            cones: self.cones,
            cone_offset: self.cone_offset,
            specular_offset: self.specular_offset,
            step: self.step,
            max_distance: self.max_distance,
            exposure: view.exposure.stops(),
            auto_exposure: view.exposure.is_auto(),
            shadow_map_size: self.shadow_size,
            injection_stride: self.injection_stride,
            anisotropic: !self.isotropic,
            lit_side_lobes: !self.no_lit_side_lobes,
            clip_kernels: !self.unclipped_kernels,
            interleaved_cones: !self.fixed_cones,
            ao_falloff: self.ao_falloff,
            packed_radiance: self.packed_radiance,
            view_sums: !self.no_view_sums,
            voxel_level: self.voxel_level,
            bounces: view.gpu_bounces(self.structure)?,
            soft_shadows: self.soft_shadows,
            temporal_blend: self.temporal,
            ..Default::default()
        })
    }

    /// The voxel settings; the leaves keep their surfaces where the frame bounces the light.
    pub fn voxel_settings(&self, view: &ViewArgs) -> VoxelSettings {
        VoxelSettings {
            leaf_surfaces: view.gpu_bounces(self.structure).is_ok_and(|bounces| bounces > 1),
            resolution: self.res,
            structure: self.structure,
            mode: self.mode,
            averaging: if self.running_mean { Averaging::RunningMean } else { Averaging::ExactSums },
            voxelizer: self.voxelizer.path(self.split),
            ..Default::default()
        }
    }
}
