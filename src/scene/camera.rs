//! A pinhole camera: vertical field of view, +Y up by default, image row 0 at the top, pixel
//! (r, c) looking through the pixel centre (c + 0.5, r + 0.5).

use glam::camera::rh::{proj::vulkan, view};
use glam::{Mat4, Vec3};

use super::Aabb;

/// Extra room around a scene framed by [`Camera::framing`], as a fraction of its size.
const FRAMING_MARGIN: f32 = 0.05;

/// A pinhole camera: position, view direction, up and vertical field of view.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// A name for messages (the glTF camera's, or how it was made).
    pub name: String,
    /// The eye, world units.
    pub position: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Unit up direction, orthogonal to `forward`.
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

impl Camera {
    /// A camera at `position` looking at `target`; `up` need not be orthogonal to the view.
    pub fn look_at(position: Vec3, target: Vec3, up: Vec3, fov_y: f32) -> Self {
        let forward = (target - position).normalize_or_zero();
        let up = (up - forward * up.dot(forward)).normalize_or_zero();
        Self { name: "look-at".into(), position, forward, up, fov_y }
    }

    /// Looks along −Z at the centre of `bounds` from where the box's +Z face fills the image
    /// (width or height, whichever is tighter at `aspect` = width / height).
    pub fn framing(bounds: &Aabb, fov_y: f32, aspect: f32) -> Self {
        let size = bounds.size() * (1.0 + FRAMING_MARGIN);
        let tan_y = (fov_y * 0.5).tan();
        let distance_for_height = 0.5 * size.y / tan_y;
        let distance_for_width = 0.5 * size.x / (tan_y * aspect.max(1e-6));
        let distance = distance_for_height.max(distance_for_width) + 0.5 * bounds.size().z;
        let target = bounds.center();
        let mut camera = Self::look_at(target + Vec3::Z * distance, target, Vec3::Y, fov_y);
        camera.name = "framing".into();
        camera
    }

    /// Why the camera cannot be used (non-finite values, a view direction or up vector that is not
    /// unit length, a vertical field of view outside (0, π)), if it cannot.
    pub fn validate(&self) -> Result<(), String> {
        let finite = self.position.is_finite() && self.forward.is_finite() && self.up.is_finite();
        if !finite {
            return Err("has a non-finite position or orientation".into());
        }
        if (self.forward.length() - 1.0).abs() > 1e-3 || (self.up.length() - 1.0).abs() > 1e-3 {
            return Err("needs a unit view direction and an up vector not parallel to it".into());
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f32::consts::PI) {
            return Err(format!(
                "vertical field of view {}° ({} rad) must lie strictly between 0° and 180°",
                self.fov_y.to_degrees(),
                self.fov_y
            ));
        }
        Ok(())
    }

    /// World to view: right-handed, looking down −Z.
    pub fn view(&self) -> Mat4 {
        view::look_to_mat4(self.position, self.forward, self.up)
    }

    /// View to clip for a `width` / `height` image: reverse depth (1 at `near`, 0 at infinity)
    /// and Vulkan's downward y, so framebuffer row 0 is the top of the image.
    pub fn projection(&self, aspect: f32, near: f32) -> Mat4 {
        vulkan::perspective_infinite_reverse(self.fov_y, aspect, near)
    }
}
