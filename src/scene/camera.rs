//! A pinhole camera (vertical field of view) or an orthographic one (half the view's height):
//! +Y up by default, image row 0 at the top, pixel (r, c) looking through the pixel centre
//! (c + 0.5, r + 0.5). An orthographic camera's rays are parallel to its view direction, each
//! starting on the near plane at its pixel; the view's width is its height × the image's
//! aspect, as a perspective camera's field of view is.

use glam::camera::rh::{proj::vulkan, view};
use glam::{Mat4, Vec3};

use super::Aabb;

/// Extra room around a scene framed by [`Camera::framing`] or [`Camera::overview`], as a
/// fraction of its size.
const FRAMING_MARGIN: f32 = 0.05;

/// The vertical field of view of a camera voxgi places itself ([`Camera::overview`], a look-at
/// from the command line): a normal lens's.
pub const DEFAULT_FOV_Y_DEGREES: f32 = 45.0;

/// [`Camera::overview`]'s angle round +Y from +Z toward +X, near the default sun's (29°), so
/// that the sun lights the faces the view sees.
const OVERVIEW_AZIMUTH_DEGREES: f32 = 30.0;
/// [`Camera::overview`]'s height above the horizontal: a model lying flat is seen from above,
/// one standing up from the front and side.
const OVERVIEW_ELEVATION_DEGREES: f32 = 30.0;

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
    /// Vertical field of view, radians (a perspective camera's).
    pub fov_y: f32,
    /// An orthographic camera: half the view's height, world units (glTF `ymag`); `fov_y` is
    /// then not used. `None`: perspective.
    pub orthographic: Option<f32>,
}

impl Camera {
    /// A camera at `position` looking at `target`; `up` need not be orthogonal to the view.
    pub fn look_at(position: Vec3, target: Vec3, up: Vec3, fov_y: f32) -> Self {
        let forward = (target - position).normalize_or_zero();
        let up = (up - forward * up.dot(forward)).normalize_or_zero();
        Self { name: "look-at".into(), position, forward, up, fov_y, orthographic: None }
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

    /// A raised three-quarter view of `bounds` (from +Z turned toward +X by
    /// `OVERVIEW_AZIMUTH_DEGREES`, raised by `OVERVIEW_ELEVATION_DEGREES`), at the least distance
    /// at which every corner of the box, grown by the framing margin, lies inside the image at
    /// `aspect` = width / height. A model lying flat or facing any axis is seen.
    pub fn overview(bounds: &Aabb, fov_y: f32, aspect: f32) -> Self {
        let (azimuth, elevation) = (OVERVIEW_AZIMUTH_DEGREES.to_radians(), OVERVIEW_ELEVATION_DEGREES.to_radians());
        let back = Vec3::new(azimuth.sin() * elevation.cos(), elevation.sin(), azimuth.cos() * elevation.cos());
        let right = Vec3::Y.cross(back).normalize();
        let up = back.cross(right);
        let tan_y = (fov_y * 0.5).tan();
        let tan_x = tan_y * aspect.max(1e-6);
        let centre = bounds.center();
        let grown = (1.0 + FRAMING_MARGIN) * 0.5 * bounds.size();
        let grown = Aabb { min: -grown, max: grown };
        // A corner at p from the centre lies at depth d − p·back from an eye d along `back`,
        // inside the image where |p·right| ≤ depth·tan_x and |p·up| ≤ depth·tan_y.
        let distance = grown
            .corners()
            .into_iter()
            .map(|p| p.dot(back) + (p.dot(right).abs() / tan_x).max(p.dot(up).abs() / tan_y))
            .fold(0.0, f32::max);
        let mut camera = Self::look_at(centre + back * distance, centre, Vec3::Y, fov_y);
        camera.name = "overview".into();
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
        if let Some(half_height) = self.orthographic {
            if !(half_height > 0.0 && half_height.is_finite()) {
                return Err(format!("orthographic half height {half_height} must be positive and finite"));
            }
            return Ok(());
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

    /// View to clip for a `width` / `height` image: reverse depth (1 at `near`; 0 at infinity
    /// in perspective, at `far` for an orthographic camera) and Vulkan's downward y, so
    /// framebuffer row 0 is the top of the image.
    pub fn projection(&self, aspect: f32, near: f32, far: f32) -> Mat4 {
        match self.orthographic {
            Some(half_height) => {
                let half_width = half_height * aspect;
                let far = far.max(near * 2.0).max(near + f32::EPSILON);
                // Near and far swapped: the near plane lands at depth 1, the far one at 0.
                vulkan::orthographic(-half_width, half_width, -half_height, half_height, far, near)
            }
            None => vulkan::perspective_infinite_reverse(self.fov_y, aspect, near),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every corner of the box projects into the image, and the tightest one reaches its edge
    /// (to the margin): the closed form's distance, not a guess.
    #[test]
    fn the_overview_fits_the_box_to_the_image() {
        for (min, max, aspect) in [
            (Vec3::new(-1.0, -1.0, -1.0), Vec3::ONE, 4.0 / 3.0),
            (Vec3::new(-3.0, 0.0, -2.0), Vec3::new(3.0, 0.01, 2.0), 1.0),
            (Vec3::new(10.0, 5.0, 0.0), Vec3::new(10.5, 9.0, 0.2), 0.5),
        ] {
            let bounds = Aabb { min, max };
            let camera = Camera::overview(&bounds, 45f32.to_radians(), aspect);
            assert!(camera.validate().is_ok());
            let clip = camera.projection(aspect, 1e-3, 1e3) * camera.view();
            let grown = 0.5 * bounds.size() * (1.0 + FRAMING_MARGIN);
            let grown = Aabb { min: bounds.center() - grown, max: bounds.center() + grown };
            let mut widest = 0.0f32;
            for corner in grown.corners() {
                let p = clip * corner.extend(1.0);
                let (x, y) = (p.x / p.w, p.y / p.w);
                assert!(p.w > 0.0 && x.abs() <= 1.0 + 1e-4 && y.abs() <= 1.0 + 1e-4, "{corner} at ({x}, {y})");
                widest = widest.max(x.abs()).max(y.abs());
            }
            assert!(widest > 1.0 - 1e-4, "the tightest corner reaches the edge: {widest}");
            assert!(camera.forward.y < 0.0, "looks down");
        }
    }

    /// An orthographic view maps its rectangle to the image and its near and far planes to
    /// reverse depths 1 and 0, y down.
    #[test]
    fn an_orthographic_projection_is_the_view_rectangle_in_reverse_depth() {
        let camera = Camera { orthographic: Some(2.0), ..Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y, 1.0) };
        assert!(camera.validate().is_ok());
        let clip = camera.projection(1.5, 0.5, 10.0) * camera.view();
        let ndc = |p: Vec3| {
            let c = clip * p.extend(1.0);
            c.truncate() / c.w
        };
        let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-5;
        assert!(close(ndc(Vec3::new(3.0, 2.0, -0.5)), Vec3::new(1.0, -1.0, 1.0)), "{}", ndc(Vec3::new(3.0, 2.0, -0.5)));
        assert!(close(ndc(Vec3::new(-3.0, -2.0, -10.0)), Vec3::new(-1.0, 1.0, 0.0)));
        assert!(Camera { orthographic: Some(0.0), ..camera.clone() }.validate().is_err());
        assert!(Camera { orthographic: Some(f32::INFINITY), ..camera }.validate().is_err());
    }
}
