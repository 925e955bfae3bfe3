//! voxgi's own default scene: a Cornell box built in code, so the quick start needs no data.

use glam::{Mat4, Vec3, Vec4};

use super::shapes::{closed_box, quad};
use super::{Instance, Light, Material, Mesh, Scene};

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
/// original photograph.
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
            Instance { mesh: 0, transform: Mat4::IDENTITY },
            Instance { mesh: 1, transform: tall },
            Instance { mesh: 1, transform: short },
        ],
        materials,
        lights: vec![Light::point("lamp", LIGHT_POSITION, LIGHT_COLOR, LIGHT_INTENSITY)],
        ..Default::default()
    }
}
