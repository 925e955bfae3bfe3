//! The arguments `render`, `reference` and `bench` share: the scene, the camera, the image size
//! and the output conventions (AO radius, exposure).

use std::path::PathBuf;

use anyhow::bail;
use glam::Vec3;
use voxgi::scene::{Camera, Scene};

#[derive(clap::Args)]
pub struct ViewArgs {
    /// glTF 2.0 scene (.gltf or .glb); without it, the built-in Cornell box.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Camera position (world units), with --camera-target.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "camera_target")]
    camera_pos: Option<Vec3>,
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, requires = "camera_pos")]
    camera_target: Option<Vec3>,
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,1,0")]
    camera_up: Vec3,
    /// The scene's N-th glTF camera (in the order of the glTF cameras).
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
    /// Exposure in stops before tone mapping.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub exposure: f32,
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

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(|| format!("'{text}' is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|e| format!("'{v}': {e}"));
    Ok((parse(w)?, parse(h)?))
}

impl ViewArgs {
    pub fn camera(&self, scene: &Scene) -> anyhow::Result<Camera> {
        let aspect = self.size.0 as f32 / self.size.1.max(1) as f32;
        let fov = |default: f32| self.fov_y.map_or(default, f32::to_radians);
        let camera = match (self.camera, self.camera_pos, self.camera_target) {
            (Some(index), _, _) => {
                let Some(camera) = scene.cameras.get(index) else {
                    bail!("--camera {index}: the scene has {} cameras", scene.cameras.len());
                };
                Camera { fov_y: fov(camera.fov_y), ..camera.clone() }
            }
            (None, Some(position), Some(target)) => {
                Camera::look_at(position, target, self.camera_up, fov(45f32.to_radians()))
            }
            _ => Camera::framing(&scene.bounds(), fov(45f32.to_radians()), aspect),
        };
        camera.validate().map_err(|message| anyhow::anyhow!("camera: {message}"))?;
        Ok(camera)
    }
}
