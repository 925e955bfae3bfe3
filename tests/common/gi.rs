//! Rendering GI frames in tests, and the pinhole camera's conventions computed independently of
//! the renderer: which pixel sees a world point, and the ray through a pixel's centre.

use glam::{Vec3, Vec4Swizzles};
use voxgi::gi::{RenderSettings, VoxelSettings};
use voxgi::runner::{RenderReport, run_render};
use voxgi::scene::{Camera, Scene};
use voxgi::vk::Context;

pub struct Frame {
    pub report: RenderReport,
    pub camera: Camera,
    pub settings: RenderSettings,
}

/// Builds `scene`, renders one frame (and a steady one) and reads it back; asserts that the
/// validation layer stayed quiet.
pub fn render(
    ctx: &Context,
    scene: &Scene,
    voxels: &VoxelSettings,
    camera: &Camera,
    settings: &RenderSettings,
) -> Frame {
    let report = run_render(ctx.gpu(), scene, voxels, camera, settings, 0).expect("GI frame");
    super::assert_no_validation_errors(ctx);
    Frame { report, camera: camera.clone(), settings: settings.clone() }
}

impl Frame {
    pub fn width(&self) -> usize {
        self.settings.width as usize
    }

    pub fn height(&self) -> usize {
        self.settings.height as usize
    }

    /// The linear output at pixel (column x, row y), row 0 at the top.
    pub fn at(&self, x: usize, y: usize) -> [f32; 4] {
        self.report.linear[y * self.width() + x]
    }

    /// The pixel whose area contains the projection of `world`.
    pub fn pixel_of(&self, world: Vec3) -> (usize, usize) {
        let c = &self.camera;
        let right = c.forward.cross(c.up).normalize();
        let d = world - c.position;
        let depth = d.dot(c.forward);
        assert!(depth > 0.0, "{world} is behind the camera");
        let tan = (0.5 * c.fov_y).tan();
        let aspect = self.width() as f32 / self.height() as f32;
        let u = d.dot(right) / (depth * tan * aspect); // -1 left .. 1 right
        let v = d.dot(c.up) / (depth * tan); // -1 bottom .. 1 top
        let x = ((u + 1.0) * 0.5 * self.width() as f32).floor();
        let y = ((1.0 - v) * 0.5 * self.height() as f32).floor();
        assert!(
            x >= 0.0 && y >= 0.0 && (x as usize) < self.width() && (y as usize) < self.height(),
            "{world} is off screen"
        );
        (x as usize, y as usize)
    }

    pub fn value_at(&self, world: Vec3) -> [f32; 4] {
        let (x, y) = self.pixel_of(world);
        self.at(x, y)
    }

    /// The unit ray through the centre of pixel (x, y): column x + 0.5, row y + 0.5.
    pub fn ray(&self, x: usize, y: usize) -> Vec3 {
        let c = &self.camera;
        let right = c.forward.cross(c.up).normalize();
        let tan = (0.5 * c.fov_y).tan();
        let aspect = self.width() as f32 / self.height() as f32;
        let u = ((x as f32 + 0.5) / self.width() as f32 * 2.0 - 1.0) * tan * aspect;
        let v = (1.0 - (y as f32 + 0.5) / self.height() as f32 * 2.0) * tan;
        (c.forward + right * u + c.up * v).normalize()
    }

    /// The names of the passes the frame recorded.
    pub fn recorded(&self) -> Vec<String> {
        self.report.passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.clone()).collect()
    }

    /// The reason the frame gives for skipping the pass named `name`.
    pub fn skip_reason(&self, name: &str) -> Option<String> {
        self.report.passes.iter().find(|p| p.name == name).and_then(|p| p.skipped.clone())
    }
}

/// The mean of the rgb of `values`.
pub fn mean_rgb(values: &[[f32; 4]]) -> Vec3 {
    values.iter().map(|v| glam::Vec4::from(*v).xyz()).sum::<Vec3>() / values.len().max(1) as f32
}
