//! voxgi's own default scene: a Cornell box built in code, so the quick start needs no data.

use glam::{Mat4, Vec3, Vec4};

use super::shapes::{closed_box, quad};
use super::{Camera, Instance, Light, Material, Mesh, Scene};

/// Where the point light hangs: just under the ceiling lamp (y = 0.98), inside the box.
pub const LIGHT_POSITION: Vec3 = Vec3::new(0.0, 0.9, 0.0);
/// The lamp's radiance (17, 12, 4) over its 0.5 x 0.5 area gives it an intensity of
/// L * A = (4.25, 3, 1) straight down; the point light matches that.
pub const LIGHT_INTENSITY: f32 = 4.25;
/// The point light's colour: the lamp's radiance (17, 12, 4) normalised to red.
pub const LIGHT_COLOR: Vec3 = Vec3::new(1.0, 12.0 / 17.0, 4.0 / 17.0);

fn diffuse(name: &str, rgb: Vec3) -> Material {
    Material { name: name.into(), base_color: rgb.extend(1.0), ..Default::default() }
}

/// The box spans [-1, 1]^3 with the open side facing +z; the lamp is an emissive quad just under
/// the ceiling with a point light below it. Two blocks stand on the floor, turned as in the
/// original photograph. Its one camera looks in through the open side.
pub fn cornell_box() -> Scene {
    let materials = vec![
        diffuse("white", Vec3::splat(0.73)),
        diffuse("red", Vec3::new(0.63, 0.065, 0.05)),
        diffuse("green", Vec3::new(0.14, 0.45, 0.091)),
        Material {
            name: "light".into(),
            base_color: Vec4::new(0.78, 0.78, 0.78, 1.0),
            emissive: Vec3::new(17.0, 12.0, 4.0),
            ..Default::default()
        },
    ];
    let (white, red, green, light) = (0, 1, 2, 3);
    let v = Vec3::new;
    let room = vec![
        quad([v(-1., -1., 1.), v(1., -1., 1.), v(1., -1., -1.), v(-1., -1., -1.)], white), // floor
        quad([v(-1., 1., -1.), v(1., 1., -1.), v(1., 1., 1.), v(-1., 1., 1.)], white),     // ceiling
        quad([v(-1., -1., -1.), v(1., -1., -1.), v(1., 1., -1.), v(-1., 1., -1.)], white), // back
        quad([v(-1., -1., 1.), v(-1., -1., -1.), v(-1., 1., -1.), v(-1., 1., 1.)], red),   // left
        quad([v(1., -1., -1.), v(1., -1., 1.), v(1., 1., 1.), v(1., 1., -1.)], green),     // right
        quad([v(-0.25, 0.98, 0.25), v(0.25, 0.98, 0.25), v(0.25, 0.98, -0.25), v(-0.25, 0.98, -0.25)], light),
    ];
    let tall =
        Mat4::from_translation(v(-0.33, -0.4, -0.3)) * Mat4::from_rotation_y(0.29) * Mat4::from_scale(v(0.6, 1.2, 0.6));
    let short =
        Mat4::from_translation(v(0.33, -0.7, 0.3)) * Mat4::from_rotation_y(-0.29) * Mat4::from_scale(v(0.6, 0.6, 0.6));
    Scene {
        name: "cornell_box".into(),
        meshes: vec![
            Mesh { name: "room".into(), primitives: room },
            Mesh { name: "block".into(), primitives: vec![closed_box(Vec3::ZERO, Vec3::ONE, white)] },
        ],
        instances: vec![
            Instance { mesh: 0, transform: Mat4::IDENTITY, node: None },
            Instance { mesh: 1, transform: tall, node: None },
            Instance { mesh: 1, transform: short, node: None },
        ],
        materials,
        lights: vec![Light::point("lamp", LIGHT_POSITION, LIGHT_COLOR, LIGHT_INTENSITY)],
        cameras: vec![front_camera()],
        ..Default::default()
    }
}

/// The classic view through the open side: the box's front face fills the height of a
/// landscape image (45° vertical field of view).
fn front_camera() -> Camera {
    let bounds = super::Aabb { min: Vec3::splat(-1.0), max: Vec3::ONE };
    Camera { name: "front".into(), ..Camera::framing(&bounds, 45f32.to_radians(), 1.0) }
}

/// The radius of the glowing ball of [`cornell_box_with_ball`].
pub const BALL_RADIUS: f32 = 0.12;
/// The seconds the ball takes to go round.
pub const BALL_PERIOD_SECONDS: f32 = 8.0;

/// The Cornell box with a glowing green ball (glTF node "ball") that circles the floor between
/// the blocks and the walls: a dynamic object for the demo (`voxgi view --ball`), animated by a
/// linear translation channel in the scene's one animation, "orbit".
pub fn cornell_box_with_ball() -> Scene {
    let mut scene = cornell_box();
    scene.materials.push(Material {
        name: "glowing green".into(),
        base_color: Vec4::new(0.05, 0.95, 0.05, 1.0),
        emissive: Vec3::new(0.1, 2.0, 0.1),
        ..Default::default()
    });
    let material = scene.materials.len() - 1;
    scene.meshes.push(Mesh { name: "ball".into(), primitives: vec![super::shapes::icosphere(3, material)] });
    // Round the room between the blocks and the walls (at least 0.14 from either at the
    // ball's centre), a little above the floor.
    let height = -1.0 + BALL_RADIUS + 0.05;
    let path = [
        (-0.55, 0.6),
        (-0.86, 0.2),
        (-0.86, -0.86),
        (0.3, -0.86),
        (0.86, -0.5),
        (0.86, 0.2),
        (0.7, 0.86),
        (-0.2, 0.86),
    ]
    .map(|(x, z)| Vec3::new(x, height, z));
    let keys = path.len() + 1;
    let times = (0..keys).map(|k| BALL_PERIOD_SECONDS * k as f32 / path.len() as f32).collect();
    let values = (0..keys).map(|k| path[k % path.len()].extend(0.0)).collect();
    scene.nodes.push(super::SceneNode {
        name: "ball".into(),
        parent: None,
        translation: path[0],
        rotation: glam::Quat::IDENTITY,
        scale: Vec3::splat(BALL_RADIUS),
    });
    let node = scene.nodes.len() - 1;
    let transform = Mat4::from_scale_rotation_translation(Vec3::splat(BALL_RADIUS), glam::Quat::IDENTITY, path[0]);
    scene.instances.push(Instance { mesh: scene.meshes.len() - 1, transform, node: Some(node) });
    scene.animations.push(super::Animation {
        name: "orbit".into(),
        channels: vec![super::Channel {
            node,
            property: super::AnimatedProperty::Translation,
            interpolation: super::Interpolation::Linear,
            times,
            values,
        }],
        weights: Vec::new(),
    });
    scene.name = "cornell_box_with_ball".into();
    scene
}
