//! The demo's controls as plain state: a free-fly camera, the light being moved, the view shown
//! and the final image's terms and sky. Input events set held keys; `advance` applies them over a
//! frame's time.

use glam::{Quat, Vec3};
use voxgi::gi::{FinalTerms, Output};
use voxgi::scene::{Aabb, Camera, Light, LightKind};
use winit::keyboard::KeyCode;

/// Mouse look: radians per pixel of motion while the right button is held.
pub const LOOK_RADIANS_PER_PIXEL: f32 = 0.003;
/// At normal speed the camera crosses the scene's diagonal in this many seconds.
const SECONDS_TO_CROSS: f32 = 6.0;
/// Shift multiplies the camera's speed by this.
const FAST_FACTOR: f32 = 4.0;
/// A directional light turns this fast while an arrow key is held.
const LIGHT_RADIANS_PER_SECOND: f32 = 0.6;
/// The camera's pitch stays this far from straight up or down, where "up" would be undefined.
const PITCH_MARGIN: f32 = 0.02;
/// A directional light stays at least this high above the horizon (radians), so it lights
/// something.
const MIN_SUN_ELEVATION: f32 = 0.05;
/// The frame's longest step for the controls (seconds): a stall does not teleport the camera.
const MAX_STEP_SECONDS: f32 = 0.1;

/// The key map, printed at start (the README lists the same keys).
pub const KEY_MAP: &[(&str, &str)] = &[
    ("W A S D", "move forward / left / back / right"),
    ("Q E", "move down / up"),
    ("Shift", "move faster"),
    ("right mouse button + drag", "look around"),
    ("arrow keys", "move the light (turn a sun; slide a point or spot light)"),
    ("L", "next light to move"),
    ("V / Shift+V", "next / previous view"),
    ("[ ]", "voxel level of the voxel view: coarser / finer"),
    ("1 2 3", "final image: toggle AO, indirect diffuse, specular"),
    ("K", "toggle the sky"),
    ("B", "toggle the bounces (--bounces, default 4, one a frame) against one"),
    ("H", "toggle cone-traced soft shadows (lights given a size: --sun-angle, --light-radius)"),
    ("T", "toggle the temporal filter of AO and indirect light (--temporal BLEND)"),
    ("P", "print the per-pass table now"),
    ("Esc", "quit"),
];

/// What the window shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// One of the GI frame's outputs.
    Frame(Output),
    /// The voxel structure itself at a level.
    Voxels,
}

const VIEWS: [View; 8] = [
    View::Frame(Output::Final),
    View::Frame(Output::Ao),
    View::Frame(Output::Direct),
    View::Frame(Output::Indirect),
    View::Frame(Output::Specular),
    View::Frame(Output::Albedo),
    View::Frame(Output::Normal),
    View::Voxels,
];

/// Keys held down, as movement directions.
#[derive(Clone, Copy, Debug, Default)]
struct Held {
    forward: bool,
    back: bool,
    left: bool,
    right: bool,
    up: bool,
    down: bool,
    fast: bool,
    light_left: bool,
    light_right: bool,
    light_away: bool,
    light_near: bool,
}

/// What a key press asks of the demo beyond the controls' own state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Request {
    /// Nothing more.
    None,
    /// Print the per-pass table now.
    PrintTable,
    /// Print this line: why a key did nothing.
    Note(&'static str),
    /// Close the window.
    Quit,
}

/// The demo's interactive state.
pub struct Controls {
    /// The camera the next frame renders.
    pub camera: Camera,
    /// The lights the frame uses (the one at `moving` follows the arrow keys).
    pub lights: Vec<Light>,
    moving: usize,
    /// What is shown.
    pub view: View,
    /// Level of the voxel view.
    pub voxel_level: u32,
    /// The finest level the voxel view shows (cells of one leaf voxel).
    finest: u32,
    /// The final image's terms.
    pub terms: FinalTerms,
    /// The sky (where one is set) lights the frame.
    pub sky: bool,
    /// The light bounces as often as the settings say (else once).
    pub bounces: bool,
    /// Lights with a size are shadowed by cones (`RenderSettings::soft_shadows`).
    pub soft_shadows: bool,
    /// AO and indirect light are blended over frames (`RenderSettings::temporal_blend`).
    pub temporal: bool,
    held: Held,
    looking: bool,
    speed: f32,
    bounds: Aabb,
}

impl Controls {
    /// Controls starting at `camera` with `lights`, showing `view` (the voxels at
    /// `voxel_level`, default the finest), for a scene within `bounds` voxelized with
    /// `leaf_level` levels.
    pub fn new(
        camera: Camera,
        lights: Vec<Light>,
        view: View,
        bounds: Aabb,
        leaf_level: u32,
        voxel_level: Option<u32>,
    ) -> Self {
        let finest = leaf_level.saturating_sub(1);
        let speed = bounds.size().length().max(f32::MIN_POSITIVE) / SECONDS_TO_CROSS;
        Self {
            camera,
            lights,
            moving: 0,
            view,
            voxel_level: voxel_level.unwrap_or(finest).min(finest),
            finest,
            terms: FinalTerms::default(),
            sky: true,
            bounces: true,
            soft_shadows: false,
            temporal: true,
            held: Held::default(),
            looking: false,
            speed,
            bounds,
        }
    }

    /// The name of the light the arrows move.
    pub fn moving_light(&self) -> Option<&str> {
        self.lights.get(self.moving).map(|light| light.name.as_str())
    }

    /// A key went down (`pressed`) or up; returns what the demo must do beyond the controls.
    pub fn key(&mut self, key: KeyCode, pressed: bool, shift: bool) -> Request {
        let held = &mut self.held;
        match key {
            KeyCode::KeyW => held.forward = pressed,
            KeyCode::KeyS => held.back = pressed,
            KeyCode::KeyA => held.left = pressed,
            KeyCode::KeyD => held.right = pressed,
            KeyCode::KeyQ => held.down = pressed,
            KeyCode::KeyE => held.up = pressed,
            KeyCode::ShiftLeft | KeyCode::ShiftRight => held.fast = pressed,
            KeyCode::ArrowLeft => held.light_left = pressed,
            KeyCode::ArrowRight => held.light_right = pressed,
            KeyCode::ArrowUp => held.light_away = pressed,
            KeyCode::ArrowDown => held.light_near = pressed,
            _ if !pressed => {}
            KeyCode::KeyL if !self.lights.is_empty() => self.moving = (self.moving + 1) % self.lights.len(),
            KeyCode::KeyV => self.cycle_view(if shift { -1 } else { 1 }),
            KeyCode::BracketLeft => self.voxel_level = self.voxel_level.saturating_sub(1),
            KeyCode::BracketRight => self.voxel_level = (self.voxel_level + 1).min(self.finest),
            KeyCode::Digit1 => self.terms.ao = !self.terms.ao,
            KeyCode::Digit2 => self.terms.indirect = !self.terms.indirect,
            KeyCode::Digit3 => self.terms.specular = !self.terms.specular,
            KeyCode::KeyK => self.sky = !self.sky,
            KeyCode::KeyB => self.bounces = !self.bounces,
            KeyCode::KeyH if self.lights.iter().all(|light| light.size <= 0.0) => {
                return Request::Note(
                    "soft shadows need a light with a size: start with --sun-angle or --light-radius",
                );
            }
            KeyCode::KeyH => self.soft_shadows = !self.soft_shadows,
            KeyCode::KeyT => self.temporal = !self.temporal,
            KeyCode::KeyP => return Request::PrintTable,
            KeyCode::Escape => return Request::Quit,
            _ => {}
        }
        Request::None
    }

    /// The right mouse button went down or up.
    pub fn look_button(&mut self, pressed: bool) {
        self.looking = pressed;
    }

    /// Mouse motion in pixels; turns the camera while the right button is held.
    pub fn mouse_motion(&mut self, dx: f64, dy: f64) {
        if !self.looking {
            return;
        }
        let yaw = -(dx as f32) * LOOK_RADIANS_PER_PIXEL;
        let pitch = -(dy as f32) * LOOK_RADIANS_PER_PIXEL;
        let camera = &mut self.camera;
        let right = camera.forward.cross(Vec3::Y).normalize_or_zero();
        let mut forward = Quat::from_axis_angle(Vec3::Y, yaw) * camera.forward;
        let elevation = forward.y.clamp(-1.0, 1.0).asin();
        let limit = std::f32::consts::FRAC_PI_2 - PITCH_MARGIN;
        let pitch = (elevation + pitch).clamp(-limit, limit) - elevation;
        if right != Vec3::ZERO {
            forward = Quat::from_axis_angle(Quat::from_axis_angle(Vec3::Y, yaw) * right, pitch) * forward;
        }
        *camera = Camera::look_at(camera.position, camera.position + forward, Vec3::Y, camera.fov_y);
        camera.name = "free-fly".into();
    }

    /// Applies the held keys over `seconds`; returns whether the lights moved.
    pub fn advance(&mut self, seconds: f32) -> bool {
        let dt = seconds.clamp(0.0, MAX_STEP_SECONDS);
        let held = self.held;
        let axis = |plus: bool, minus: bool| f32::from(u8::from(plus)) - f32::from(u8::from(minus));
        let camera = &mut self.camera;
        let right = camera.forward.cross(camera.up).normalize_or_zero();
        let motion = camera.forward * axis(held.forward, held.back)
            + right * axis(held.right, held.left)
            + Vec3::Y * axis(held.up, held.down);
        if motion != Vec3::ZERO {
            let speed = self.speed * if held.fast { FAST_FACTOR } else { 1.0 };
            camera.position += motion.normalize() * speed * dt;
            camera.name = "free-fly".into();
        }
        let turn = axis(held.light_right, held.light_left);
        let tilt = axis(held.light_away, held.light_near);
        if turn == 0.0 && tilt == 0.0 {
            return false;
        }
        let Some(light) = self.lights.get_mut(self.moving) else { return false };
        match light.kind {
            LightKind::Directional => {
                let direction = Quat::from_axis_angle(Vec3::Y, -turn * LIGHT_RADIANS_PER_SECOND * dt) * light.direction;
                // Up-arrow raises the sun: the light points further down.
                let elevation = (-direction.y).clamp(-1.0, 1.0).asin();
                let target = (elevation + tilt * LIGHT_RADIANS_PER_SECOND * dt)
                    .clamp(MIN_SUN_ELEVATION, std::f32::consts::FRAC_PI_2 - PITCH_MARGIN);
                let horizontal = Vec3::new(direction.x, 0.0, direction.z).normalize_or(Vec3::X);
                light.direction = (horizontal * target.cos() - Vec3::Y * target.sin()).normalize();
            }
            LightKind::Point | LightKind::Spot { .. } => {
                let ground_forward = Vec3::new(camera.forward.x, 0.0, camera.forward.z).normalize_or(Vec3::NEG_Z);
                let ground_right = ground_forward.cross(Vec3::Y);
                let step = (ground_right * turn + ground_forward * tilt) * self.speed * dt;
                // Keep the light within the scene's bounds, so it keeps lighting it.
                light.position = (light.position + step).clamp(self.bounds.min, self.bounds.max);
            }
        }
        true
    }

    fn cycle_view(&mut self, by: isize) {
        let at = VIEWS.iter().position(|v| *v == self.view).unwrap_or(0) as isize;
        self.view = VIEWS[(at + by).rem_euclid(VIEWS.len() as isize) as usize];
    }

    /// A short name of the view, for the title.
    pub fn view_name(&self) -> String {
        match self.view {
            View::Frame(Output::Final) => {
                let mut off = self.terms.left_out();
                if !self.sky {
                    off.push("sky");
                }
                if !self.bounces {
                    off.push("bounces");
                }
                if !self.temporal {
                    off.push("temporal filter");
                }
                let name = if off.is_empty() { "final".into() } else { format!("final without {}", off.join(", ")) };
                if self.soft_shadows { format!("{name}, soft shadows") } else { name }
            }
            View::Frame(output) => format!("{output:?}").to_lowercase(),
            View::Voxels => format!("voxels at level {} (finest {})", self.voxel_level, self.finest),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controls() -> Controls {
        let bounds = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let camera = Camera::look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 1.0);
        let lights = vec![
            Light::point("lamp", Vec3::new(0.0, 0.5, 0.0), Vec3::ONE, 1.0),
            Light {
                kind: LightKind::Directional,
                direction: Vec3::new(0.0, -1.0, -1.0).normalize(),
                ..Light::point("sun", Vec3::ZERO, Vec3::ONE, 1.0)
            },
        ];
        Controls::new(camera, lights, View::Frame(Output::Final), bounds, 7, None)
    }

    #[test]
    fn w_moves_along_the_view_at_the_scene_scaled_speed() {
        let mut c = controls();
        c.key(KeyCode::KeyW, true, false);
        c.advance(0.05);
        let expected = 3.0 - 0.05 * (2.0 * 3f32.sqrt()) / SECONDS_TO_CROSS;
        assert!((c.camera.position.z - expected).abs() < 1e-5, "{}", c.camera.position);
        c.key(KeyCode::KeyW, false, false);
        let before = c.camera.position;
        c.advance(0.05);
        assert_eq!(c.camera.position, before, "released keys stop the camera");
    }

    #[test]
    fn looking_needs_the_right_button_and_never_flips_over_the_pole() {
        let mut c = controls();
        c.mouse_motion(100.0, 0.0);
        assert_eq!(c.camera.forward, Vec3::NEG_Z, "no button, no look");
        c.look_button(true);
        c.mouse_motion(0.0, -1e6);
        assert!(c.camera.forward.y < 1.0 && c.camera.forward.y > 0.99, "{}", c.camera.forward);
        assert!(c.camera.validate().is_ok());
    }

    #[test]
    fn arrows_slide_a_point_light_within_the_bounds_and_turn_a_sun_above_the_horizon() {
        let mut c = controls();
        c.key(KeyCode::ArrowRight, true, false);
        assert!(c.advance(0.1));
        assert!(c.lights[0].position.x > 0.0, "slides right of the camera");
        for _ in 0..100 {
            c.advance(0.1);
        }
        assert_eq!(c.lights[0].position.x, 1.0, "stops at the bounds");
        c.key(KeyCode::ArrowRight, false, false);
        c.key(KeyCode::KeyL, true, false);
        assert_eq!(c.moving_light(), Some("sun"));
        c.key(KeyCode::ArrowDown, true, false);
        for _ in 0..100 {
            c.advance(0.1);
        }
        let sun = c.lights[1].direction;
        assert!((-sun.y - MIN_SUN_ELEVATION.sin()).abs() < 1e-4, "{sun}");
        assert!((sun.length() - 1.0).abs() < 1e-5);
        assert!(!controls().advance(0.1), "no arrow held: the lights did not move");
    }

    #[test]
    fn k_toggles_the_sky_and_the_title_says_so() {
        let mut c = controls();
        assert!(c.sky && c.view_name() == "final");
        c.key(KeyCode::KeyK, true, false);
        assert!(!c.sky && c.view_name() == "final without sky", "{}", c.view_name());
        c.key(KeyCode::KeyK, false, false);
        c.key(KeyCode::KeyK, true, false);
        assert!(c.sky);
    }

    #[test]
    fn h_toggles_soft_shadows_only_where_a_light_has_a_size() {
        let mut c = controls();
        assert!(matches!(c.key(KeyCode::KeyH, true, false), Request::Note(_)) && !c.soft_shadows);
        c.lights[1].size = 0.1;
        c.key(KeyCode::KeyH, true, false);
        assert!(c.soft_shadows && c.view_name() == "final, soft shadows", "{}", c.view_name());
        c.key(KeyCode::KeyH, true, false);
        assert!(!c.soft_shadows && c.view_name() == "final");
    }

    #[test]
    fn b_toggles_the_bounces_and_the_title_says_so() {
        let mut c = controls();
        assert!(c.bounces);
        c.key(KeyCode::KeyB, true, false);
        assert!(!c.bounces && c.view_name() == "final without bounces", "{}", c.view_name());
        c.key(KeyCode::KeyB, true, false);
        assert!(c.bounces && c.view_name() == "final");
    }

    #[test]
    fn t_toggles_the_temporal_filter_and_the_title_says_so() {
        let mut c = controls();
        assert!(c.temporal);
        c.key(KeyCode::KeyT, true, false);
        assert!(!c.temporal && c.view_name() == "final without temporal filter", "{}", c.view_name());
        c.key(KeyCode::KeyT, true, false);
        assert!(c.temporal && c.view_name() == "final");
    }

    #[test]
    fn views_cycle_both_ways_and_levels_stay_in_range() {
        let mut c = controls();
        c.key(KeyCode::KeyV, true, true);
        assert_eq!(c.view, View::Voxels);
        c.key(KeyCode::KeyV, true, false);
        assert_eq!(c.view, View::Frame(Output::Final));
        c.key(KeyCode::BracketRight, true, false);
        assert_eq!(c.voxel_level, 6, "the finest level has cells of one leaf voxel");
        for _ in 0..10 {
            c.key(KeyCode::BracketLeft, true, false);
        }
        assert_eq!(c.voxel_level, 0);
        c.key(KeyCode::Digit2, true, false);
        assert_eq!(c.view_name(), "final without indirect");
    }
}
