//! Orthographic cameras (glTF `orthographic`): the GPU frame sees what parallel rays from the
//! camera's plane see. On a floor with a block, looked at straight down, every pixel's depth
//! and coverage equal the closed form (a pixel sees the block's top, the floor or nothing, by
//! where its centre lies in the view's rectangle); from a raised diagonal, its AO follows the
//! CPU reference's orthographic rays (pixels seen by only one of them are few, the correlation
//! high, and the error under that of an AO of 1 everywhere). The sample file's orthographic camera renders.

mod common;

use common::gi::render;
use common::*;
use glam::Vec3;
use voxgi::gi::{Output, RenderSettings, VoxelSettings};
use voxgi::reference::{
    Display, RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, compare, render_with_noise,
};
use voxgi::scene::shapes::{closed_box, quad};
use voxgi::scene::{Camera, Material, Scene};

const WIDTH: u32 = 96;
const HEIGHT: u32 = 72;
/// The floor spans [-FLOOR, FLOOR]² at y = 0; the block [-BLOCK, BLOCK]² from y = 0 to BLOCK_TOP.
const FLOOR: f32 = 1.0;
const BLOCK: f32 = 0.3;
const BLOCK_TOP: f32 = 0.5;
/// The view's half height: the floor's width fills 1 / 1.2 of the image's height.
const HALF_HEIGHT: f32 = 1.2;

fn scene() -> Scene {
    let v = Vec3::new;
    let floor = quad([v(-FLOOR, 0.0, FLOOR), v(FLOOR, 0.0, FLOOR), v(FLOOR, 0.0, -FLOOR), v(-FLOOR, 0.0, -FLOOR)], 0);
    let block = closed_box(v(0.0, 0.5 * BLOCK_TOP, 0.0), v(2.0 * BLOCK, BLOCK_TOP, 2.0 * BLOCK), 0);
    Scene::from_primitives("floor and block", vec![floor, block], vec![Material::default()])
}

fn orthographic(position: Vec3, target: Vec3, up: Vec3) -> Camera {
    Camera { orthographic: Some(HALF_HEIGHT), ..Camera::look_at(position, target, up, 1.0) }
}

fn frame(scene: &Scene, camera: &Camera, output: Output) -> Vec<[f32; 4]> {
    let ctx = context();
    let settings = RenderSettings { width: WIDTH, height: HEIGHT, output, shadow_map_size: 256, ..Default::default() };
    render(&ctx, scene, &VoxelSettings { resolution: 64, ..Default::default() }, camera, &settings).report.linear
}

#[test]
fn looking_straight_down_every_pixel_sees_what_its_parallel_ray_meets() {
    let scene = scene();
    let height = 3.0;
    // Up is −z: image column c runs along +x, row r along +z.
    let camera = orthographic(Vec3::new(0.0, height, 0.0), Vec3::ZERO, Vec3::NEG_Z);
    let depth = frame(&scene, &camera, Output::Depth);
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let (mut floor, mut block, mut empty) = (0, 0, 0);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let u = ((x as f32 + 0.5) / WIDTH as f32 * 2.0 - 1.0) * aspect * HALF_HEIGHT;
            let w = -(1.0 - (y as f32 + 0.5) / HEIGHT as f32 * 2.0) * HALF_HEIGHT;
            let seen = depth[(y * WIDTH + x) as usize][0];
            // Pixel centres on an edge (within rounding) are left out.
            let near_edge = |a: f32, edge: f32| (a.abs() - edge).abs() < 1e-3;
            if near_edge(u, FLOOR) || near_edge(w, FLOOR) || near_edge(u, BLOCK) || near_edge(w, BLOCK) {
                continue;
            }
            let expected = if u.abs() < BLOCK && w.abs() < BLOCK {
                block += 1;
                Some(height - BLOCK_TOP)
            } else if u.abs() < FLOOR && w.abs() < FLOOR {
                floor += 1;
                Some(height)
            } else {
                empty += 1;
                None
            };
            match expected {
                // The depth output is the distance from the pixel's point on the near plane,
                // 1e-5 of the scene's diagonal in front of the camera.
                Some(d) => {
                    assert!((seen - d).abs() < 1e-3, "pixel ({x}, {y}) at ({u}, {w}): depth {seen}, expected {d}")
                }
                None => assert!(seen.is_nan(), "pixel ({x}, {y}) at ({u}, {w}) sees {seen}, expected nothing"),
            }
        }
    }
    println!(
        "straight down: {block} block pixels, {floor} floor pixels, {empty} empty ones, each as the closed form says"
    );
    assert!(block > 100 && floor > 1000 && empty > 500);
}

#[test]
fn from_a_raised_diagonal_the_ao_follows_the_references_orthographic_rays() {
    let scene = scene();
    let camera = orthographic(Vec3::new(2.0, 2.0, 2.0), Vec3::ZERO, Vec3::Y);
    let gpu: Vec<f32> = frame(&scene, &camera, Output::Ao).iter().map(|p| p[0]).collect();
    let settings = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output: ReferenceOutput::Ao,
        samples: 128,
        seed: 5,
        ao_radius: RenderSettings::default().ao_radius_within(&scene.bounds()) as f32,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
    let (truth, noise) = render_with_noise(&RayScene::new(&scene), &camera, &[], &settings, &|_| {});
    let error = compare(&gpu, &truth.values, 1, (WIDTH, HEIGHT), Display::Unit);
    let open: Vec<f32> = gpu.iter().map(|v| if v.is_nan() { f32::NAN } else { 1.0 }).collect();
    let open_error = compare(&open, &truth.values, 1, (WIDTH, HEIGHT), Display::Unit);
    println!(
        "AO against the reference: MAE {:.4} (AO = 1: {:.4}), correlation {:?}, {} pixels seen by one only of {}; reference noise MAE {:.4}",
        error.mae, open_error.mae, error.correlation, error.coverage_mismatch, error.pixels, noise.mae
    );
    // The silhouettes may differ by the odd pixel; a projection that disagreed would not.
    assert!(error.coverage_mismatch * 100 <= error.pixels, "{} pixels seen by only one", error.coverage_mismatch);
    assert!(error.pixels > (WIDTH * HEIGHT / 4) as usize);
    // Measured (lavapipe, 64³): MAE 0.014 against AO = 1's 0.027, correlation 0.97; the view is
    // mostly open floor, so the correlation is the sharper test: a view whose AO lies elsewhere
    // than the reference's scores far lower.
    assert!(error.mae < open_error.mae, "MAE {} against AO = 1's {}", error.mae, open_error.mae);
    assert!(error.correlation.is_some_and(|c| c > 0.9), "correlation {:?}", error.correlation);
}

#[test]
fn the_sample_files_orthographic_camera_renders() {
    let Some(dir) = shared_assets("gltf-samples") else { return };
    let scene = voxgi::scene::load_gltf(&dir.join("Cameras/glTF/Cameras.gltf")).expect("loads");
    assert_eq!(scene.cameras.len(), 2, "a perspective and an orthographic camera");
    let camera = scene.cameras.iter().find(|c| c.orthographic.is_some()).expect("the orthographic camera");
    let seen = frame(&scene, camera, Output::Albedo).iter().filter(|p| !p[0].is_nan()).count();
    println!(
        "Cameras.gltf, camera '{}' (half height {:?}): {seen} pixels see the model",
        camera.name, camera.orthographic
    );
    assert!(seen * 20 > (WIDTH * HEIGHT) as usize, "the model covers at least 5 % of the view");
}
