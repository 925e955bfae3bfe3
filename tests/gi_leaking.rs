//! Light leaking through a thin wall, the most reported defect of voxel cone tracing: two sealed
//! rooms share a wall one triangle thin; a point light burns in the left room. The ray-traced
//! reference has exactly no light in the right room. The cone tracer leaks some, because the
//! wall's voxels hold the lit side's radiance: anisotropic filtering, which keeps the wall opaque
//! along its normal at coarse levels, must leak less than plain averages, and lit-side lobes,
//! which show a voxel's radiance only to the cones in front of the surface it was lit on, less
//! than 5 % in either structure, the lit room no more than 6 % of the reference darker for it.

mod common;

use common::gi::render;
use common::*;
use glam::Vec3;
use voxgi::gi::{LightSource, Output, RenderSettings, StructureKind, VoxelSettings};
use voxgi::reference::{RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, render as reference_render};
use voxgi::scene::shapes::quad;
use voxgi::scene::{Camera, Light, Material, Scene};

const SIZE: u32 = 48;

/// Rooms [-1, 0] and [0, 1] along x, [0, 1] in y and z, every wall white, the shared wall at x = 0.
fn two_rooms() -> Scene {
    let v = Vec3::new;
    let walls = vec![
        quad([v(-1., 0., 1.), v(1., 0., 1.), v(1., 0., 0.), v(-1., 0., 0.)], 0), // floor
        quad([v(-1., 1., 0.), v(1., 1., 0.), v(1., 1., 1.), v(-1., 1., 1.)], 0), // ceiling
        quad([v(-1., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(-1., 1., 0.)], 0), // back
        quad([v(1., 0., 1.), v(-1., 0., 1.), v(-1., 1., 1.), v(1., 1., 1.)], 0), // front
        quad([v(-1., 0., 1.), v(-1., 0., 0.), v(-1., 1., 0.), v(-1., 1., 1.)], 0), // left
        quad([v(1., 0., 0.), v(1., 0., 1.), v(1., 1., 1.), v(1., 1., 0.)], 0),   // right
        quad([v(0., 0., 0.), v(0., 0., 1.), v(0., 1., 1.), v(0., 1., 0.)], 0),   // shared
    ];
    let white = Material { base_color: Vec3::splat(0.75).extend(1.0), ..Default::default() };
    let mut scene = Scene::from_primitives("two rooms", walls, vec![white]);
    scene.lights = vec![Light::point("lamp", Vec3::new(-0.5, 0.7, 0.5), Vec3::ONE, 1.0)];
    scene
}

/// A camera in a room's far half looking at the shared wall from 0.85 units.
fn camera_in(room_sign: f32) -> Camera {
    let eye = Vec3::new(0.9 * room_sign, 0.5, 0.5);
    Camera::look_at(eye, Vec3::new(0.0, 0.4, 0.5), Vec3::Y, 80f32.to_radians())
}

fn mean_indirect(values: impl Iterator<Item = f32>) -> f32 {
    let seen: Vec<f32> = values.filter(|v| v.is_finite()).collect();
    assert!(!seen.is_empty(), "the camera sees the room");
    seen.iter().sum::<f32>() / seen.len() as f32
}

#[test]
fn anisotropic_filtering_and_lit_side_lobes_leak_less_light_through_a_thin_wall() {
    let scene = two_rooms();
    let lights = LightSource::Scene.lights(&scene.lights);
    // The reference: the right room is sealed, so its indirect light is 0 but for rays that
    // slip through the cracks where two quads meet (the intersection test is not watertight).
    let rays = RayScene::new(&scene);
    let settings = ReferenceSettings {
        width: SIZE,
        height: SIZE,
        output: ReferenceOutput::Indirect,
        samples: 64,
        seed: 5,
        ao_radius: 0.2,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
    let dark = reference_render(&rays, &camera_in(1.0), &lights, &settings, &|_| {});
    let dark_reference = mean_indirect(dark.values.iter().copied());
    let lit = reference_render(&rays, &camera_in(-1.0), &lights, &settings, &|_| {});
    let lit_reference = mean_indirect(lit.values.iter().copied());
    // A crack lets through less than this fraction of the lit room's light.
    const CRACK_LEAK: f32 = 1e-3;
    assert!(dark_reference < CRACK_LEAK * lit_reference, "the reference leaks {dark_reference} of {lit_reference}");

    let ctx = context();
    let octree = VoxelSettings { resolution: 64, ..Default::default() };
    let dense = VoxelSettings { structure: StructureKind::Dense, ..octree };
    let variants = [
        ("isotropic", false, false, octree),
        ("anisotropic", true, false, octree),
        ("lit-side lobes", true, true, octree),
        ("dense, lit-side lobes", true, true, dense),
    ];
    let mut leaks = Vec::new();
    let mut lit_errors = Vec::new();
    for (name, anisotropic, lit_side_lobes, voxels) in variants {
        let frame = |sign: f32| {
            let settings = RenderSettings {
                width: SIZE,
                height: SIZE,
                output: Output::Indirect,
                shadow_map_size: 256,
                anisotropic,
                lit_side_lobes,
                ..Default::default()
            };
            let frame = render(&ctx, &scene, &voxels, &camera_in(sign), &settings);
            mean_indirect(frame.report.linear.iter().flat_map(|p| p[..3].to_vec()))
        };
        let (lit_room, dark_room) = (frame(-1.0), frame(1.0));
        let leak = dark_room / lit_room;
        println!(
            "{name}: lit room {lit_room:.4} (reference {lit_reference:.4}), dark room {dark_room:.5}: {:.1} % leaks",
            100.0 * leak
        );
        leaks.push(leak);
        lit_errors.push((lit_room - lit_reference).abs() / lit_reference);
    }
    assert!(leaks[1] < leaks[0], "anisotropic {:.4} vs isotropic {:.4}", leaks[1], leaks[0]);
    // The lobes let no cone see the wall's lit side from behind or along it; what still leaks
    // comes through the coarser levels, whose cells hold both rooms' walls.
    const LOBE_LEAK_LIMIT: f32 = 0.05;
    for (leak, structure) in [(leaks[2], "octree"), (leaks[3], "dense grid")] {
        assert!(leak < LOBE_LEAK_LIMIT, "lit-side lobes leak {leak:.4} in the {structure}");
    }
    // The lobes also darken the lit room, by 4 % of the reference: a cone no longer gathers the
    // radiance of voxels it sees from behind, those of the surface it starts from among them.
    const LIT_ROOM_TOLERANCE: f32 = 0.06;
    assert!(
        lit_errors[2] <= lit_errors[1] + LIT_ROOM_TOLERANCE,
        "lit room against the reference: {:.3} with lobes, {:.3} without",
        lit_errors[2],
        lit_errors[1]
    );
}
