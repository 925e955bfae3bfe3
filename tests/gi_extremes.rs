//! Extreme settings stay finite and terminate: 1 and 64 cones, cone apertures near 0° and near
//! 180°, cone offsets of 0 and beyond the volume, a camera inside geometry and one far outside
//! the volume, grazing views, 1x1 and 4096x16 images, grids of 16^3 and the largest that fits,
//! skies of intensity 0 and 1e6 and a daylight sky with its sun at the horizon.
//! Every buffer is read back and checked for NaN and Inf, on both structures.

mod common;

use common::gi::{assert_finite_buffers, render};
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{LightSource, Output, RenderSettings, SkySource, StructureKind, VoxelSettings};
use voxgi::scene::{Camera, Light, Material, Scene, Sky, cornell};

const STRUCTURES: [StructureKind; 2] = [StructureKind::Octree, StructureKind::Dense];

fn voxels(structure: StructureKind) -> VoxelSettings {
    VoxelSettings { resolution: 32, structure, ..Default::default() }
}

fn settings() -> RenderSettings {
    RenderSettings { width: 24, height: 24, shadow_map_size: 64, ..Default::default() }
}

fn framing(scene: &Scene) -> Camera {
    Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0)
}

/// The Cornell box with a smooth floor, so the specular cone runs in the final image too.
fn cornell_with_mirror(roughness: f32) -> Scene {
    let mut scene = cornell::cornell_box();
    scene.materials.push(Material { base_color: Vec4::splat(0.9), metallic: 1.0, roughness, ..Default::default() });
    scene.meshes[0].primitives[0].material = scene.materials.len() - 1;
    scene
}

/// Renders every output kind that runs cones with `settings` and checks every buffer.
fn check(ctx: &voxgi::vk::Context, scene: &Scene, camera: &Camera, settings: &RenderSettings, what: &str) {
    for structure in STRUCTURES {
        for output in [Output::Final, Output::Ao] {
            let settings = RenderSettings { output, ..settings.clone() };
            let frame = render(ctx, scene, &voxels(structure), camera, &settings);
            assert_finite_buffers(&frame);
            if output == Output::Ao {
                let ao = frame.report.linear.iter().map(|v| v[0]).filter(|v| !v.is_nan());
                assert!(ao.into_iter().all(|a| (0.0..=1.0 + 1e-6).contains(&a)), "{what}: AO outside [0, 1]");
            }
            println!("{what}, {structure:?}, {output:?}: finite");
        }
    }
}

#[test]
fn one_and_sixty_four_cones() {
    let ctx = context();
    let scene = cornell::cornell_box();
    for cones in [1, 64] {
        check(&ctx, &scene, &framing(&scene), &RenderSettings { cones, ..settings() }, &format!("{cones} cones"));
    }
}

#[test]
fn apertures_near_zero_and_near_a_hemisphere() {
    let ctx = context();
    // Roughness 0: the narrowest specular cone (0.5°); roughness 1 and a single diffuse cone:
    // the widest (clamped to 85°, a 170° apex).
    for roughness in [0.0, 1.0] {
        let scene = cornell_with_mirror(roughness);
        let settings = RenderSettings { cones: 1, ..settings() };
        check(&ctx, &scene, &framing(&scene), &settings, &format!("roughness {roughness}"));
        let specular = RenderSettings { output: Output::Specular, ..settings };
        let frame = render(&ctx, &scene, &voxels(StructureKind::Octree), &framing(&scene), &specular);
        assert_finite_buffers(&frame);
    }
}

#[test]
fn cone_offsets_of_zero_and_beyond_the_volume() {
    let ctx = context();
    let scene = cornell::cornell_box();
    check(&ctx, &scene, &framing(&scene), &RenderSettings { cone_offset: 0.0, ..settings() }, "offset 0");
    let beyond = RenderSettings { cone_offset: 1000.0, ..settings() };
    check(&ctx, &scene, &framing(&scene), &beyond, "offset 1000 voxels");
    // Cones that start outside the volume see nothing: no occlusion, no indirect light.
    for (output, expected) in [(Output::Ao, 1.0), (Output::Indirect, 0.0)] {
        let frame = render(
            &ctx,
            &scene,
            &voxels(StructureKind::Octree),
            &framing(&scene),
            &RenderSettings { output, ..beyond.clone() },
        );
        assert!(frame.report.linear.iter().filter(|v| !v[0].is_nan()).all(|v| v[0] == expected), "{output:?}");
    }
}

#[test]
fn a_camera_inside_geometry_and_one_outside_the_volume() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let inside_block =
        Camera::look_at(Vec3::new(-0.33, -0.4, -0.3), Vec3::new(0.5, -0.4, 0.5), Vec3::Y, 60f32.to_radians());
    check(&ctx, &scene, &inside_block, &settings(), "camera inside the tall block");
    let far = Camera::look_at(Vec3::new(3.0, 2.0, 60.0), Vec3::ZERO, Vec3::Y, 10f32.to_radians());
    check(&ctx, &scene, &far, &settings(), "camera far outside the volume");
}

#[test]
fn grazing_views() {
    let ctx = context();
    let scene = cornell::cornell_box();
    // Along the floor, a hair above it, and along the left wall.
    let floor =
        Camera::look_at(Vec3::new(0.0, -0.999, 0.99), Vec3::new(0.0, -0.999, -1.0), Vec3::Y, 40f32.to_radians());
    check(&ctx, &scene, &floor, &settings(), "grazing the floor");
    let wall = Camera::look_at(Vec3::new(-0.995, 0.0, 0.99), Vec3::new(-0.995, 0.0, -1.0), Vec3::Y, 40f32.to_radians());
    check(&ctx, &scene, &wall, &settings(), "grazing the left wall");
}

#[test]
fn one_pixel_and_a_4096_by_16_strip() {
    let ctx = context();
    let scene = cornell::cornell_box();
    for (width, height) in [(1, 1), (4096, 16)] {
        let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), width as f32 / height as f32);
        let settings = RenderSettings { width, height, cones: 1, ..settings() };
        check(&ctx, &scene, &camera, &settings, &format!("{width}x{height}"));
    }
}

#[test]
fn a_16_cubed_grid_and_the_largest_that_fits() {
    let ctx = context();
    let scene = cornell::cornell_box();
    for structure in STRUCTURES {
        let settings = RenderSettings { output: Output::Final, ..settings() };
        let frame =
            render(&ctx, &scene, &VoxelSettings { resolution: 16, ..voxels(structure) }, &framing(&scene), &settings);
        assert_finite_buffers(&frame);
    }
    // From the finest grid the octree can address down: every grid that does not fit is a
    // clear error (a limit or an allocation, before anything runs), the first that fits renders.
    let candidates = [(StructureKind::Octree, [1024, 512, 256]), (StructureKind::Dense, [512, 256, 128])];
    for (structure, resolutions) in candidates {
        let mut largest = None;
        for resolution in resolutions {
            let voxels = VoxelSettings { resolution, ..voxels(structure) };
            let settings = RenderSettings { output: Output::Final, cones: 1, ..settings() };
            match voxgi::runner::run_render(ctx.gpu(), &scene, &voxels, &framing(&scene), &settings, 0) {
                Ok(report) => {
                    let frame = common::gi::Frame { report, camera: framing(&scene), settings };
                    assert_finite_buffers(&frame);
                    largest = Some(resolution);
                    break;
                }
                Err(error) => {
                    let message = error.to_string();
                    println!("{structure:?} {resolution}^3: {message}");
                    assert!(
                        matches!(error, voxgi::Error::Limit { .. } | voxgi::Error::Allocation { .. }),
                        "{structure:?} {resolution}^3 fails with an unclear error: {message}"
                    );
                }
            }
        }
        println!("{structure:?}: the largest grid that fits a GI frame here is {largest:?}");
        assert!(largest.is_some(), "{structure:?}: no grid fits");
        assert_no_validation_errors(&ctx);
    }
}

#[test]
fn skies_of_intensity_zero_and_a_million_and_a_sun_at_the_horizon() {
    let ctx = context();
    let scene = cornell_with_mirror(0.3);
    let uniform = Sky::uniform(Vec3::new(0.3, 0.5, 1.0)).expect("sky");
    for intensity in [0.0, 1e6] {
        let sky = SkySource::Custom(uniform.clone().with_intensity(intensity));
        check(&ctx, &scene, &framing(&scene), &RenderSettings { sky, ..settings() }, &format!("sky x {intensity}"));
    }
    let horizon = Vec3::new(1.0, 0.0, 0.0);
    let sun = Light::directional("sun at the horizon", horizon, Vec3::ONE, 3.0);
    let sky = SkySource::Custom(Sky::daylight(horizon).expect("sky"));
    let at_the_horizon = RenderSettings { lights: LightSource::Custom(vec![sun]), sky, ..settings() };
    check(&ctx, &scene, &framing(&scene), &at_the_horizon, "a sun at the horizon with its daylight sky");
}
