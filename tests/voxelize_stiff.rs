//! Stiff and extreme inputs: degenerate triangles, specks, grid-spanning triangles, extreme
//! scene scales and non-finite positions. Results stay finite and equal the reference.

mod common;

use common::*;
use glam::{Mat4, Vec3};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelMode};
use voxgi::scene::{Material, Scene, shapes};

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let ctx = context();
    let a = Vec3::new(3.3, 4.1, 5.7);
    let triangles = [
        [a, a, a],                                                                      // one point
        [a, a, a + Vec3::new(2.0, 1.0, 0.5)],                                           // repeated vertex
        [Vec3::new(1.0, 1.0, 1.0), Vec3::new(2.0, 2.0, 2.0), Vec3::new(4.0, 4.0, 4.0)], // collinear
        [Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 2.0, 3.0)],
    ];
    let scene = Scene::from_triangles("degenerate", &triangles, Material::default());
    let (data, _) = voxelize(&ctx, &scene, unit_grid(16), VoxelMode::Conservative, Attributes::ALL);
    assert_eq!(data.stats.zero_area_triangles, 4);
    assert_eq!(data.occupied_count(), 0);
    let reference = voxgi::reference::voxelize(&unit_grid(16).grid_triangles(&scene), 16, VoxelMode::Conservative);
    assert_eq!(reference.zero_area_triangles, 4);
    assert_no_validation_errors(&ctx);
}

#[test]
fn triangle_far_smaller_than_a_voxel_occupies_its_voxel() {
    let ctx = context();
    let a = Vec3::new(7.31, 2.77, 9.52);
    let tiny = [a, a + Vec3::new(1e-4, 0.0, 0.0), a + Vec3::new(0.0, 1e-4, 1e-5)];
    let scene = Scene::from_triangles("speck", &[tiny], Material::default());
    let (data, _) = voxelize(&ctx, &scene, unit_grid(16), VoxelMode::Conservative, Attributes::ALL);
    assert_eq!(data.occupied_count(), 1);
    assert!(data.is_occupied(7, 2, 9));
    assert!(data.albedo(7, 2, 9).is_some_and(|c| c.iter().all(|v| v.is_finite())));
    // Thin mode may keep or drop a speck depending on where it sits; it must agree with its
    // own exact criterion either way.
    assert_matches_reference(&ctx, &scene, unit_grid(16), VoxelMode::Thin);
    assert_matches_reference(&ctx, &scene, unit_grid(16), VoxelMode::Conservative);
}

#[test]
fn triangle_spanning_the_whole_grid_matches_reference() {
    let ctx = context();
    // At 256^3 one triangle covers tens of thousands of columns: the compute path splits them
    // into tiles (one invocation covering them all stops early on lavapipe, whose loop limiter
    // ends a shader's loops after 65,535 iterations, and missed most of such a triangle).
    for resolution in [32, 256] {
        let n = resolution as f32;
        let triangles = [
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(n, 0.3, n), Vec3::new(0.2, n, n * 0.6)],
            [
                Vec3::new(-5.0, -5.0, n / 2.0 + 0.3),
                Vec3::new(n + 5.0, -5.0, n / 2.0 + 0.3),
                Vec3::new(-5.0, n + 5.0, n / 2.0 - 0.1),
            ],
        ];
        let scene = Scene::from_triangles("huge", &triangles, Material::default());
        assert_matches_reference(&ctx, &scene, unit_grid(resolution), VoxelMode::Conservative);
        assert_matches_reference(&ctx, &scene, unit_grid(resolution), VoxelMode::Thin);
    }
}

fn scaled_sphere_scene(scale: f32) -> Scene {
    let mut scene = Scene::from_primitives("scaled sphere", vec![shapes::icosphere(4, 0)], vec![Material::default()]);
    scene.instances[0].transform =
        Mat4::from_translation(Vec3::splat(3.0 * scale)) * Mat4::from_scale(Vec3::new(scale, 0.7 * scale, 0.4 * scale));
    scene
}

#[test]
fn scenes_at_extreme_scales_match_reference_and_each_other() {
    let ctx = context();
    let mut counts = Vec::new();
    for scale in [1e-3f32, 1.0, 1e4] {
        let scene = scaled_sphere_scene(scale);
        let grid = Grid::fit(&scene.bounds(), 40).expect("grid");
        let comparison = assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
        counts.push(comparison.gpu as i64);
        let (data, _) = voxelize(&ctx, &scene, grid, VoxelMode::Conservative, Attributes::ALL);
        let mut finite = true;
        for z in 0..40 {
            for y in 0..40 {
                for x in 0..40 {
                    if let Some(n) = data.normal(x, y, z) {
                        finite &= n.iter().all(|c| c.is_finite());
                    }
                }
            }
        }
        assert!(finite, "non-finite attribute at scale {scale}");
    }
    // Scale-invariant up to rounding ties on a few voxels.
    let spread = counts.iter().max().unwrap() - counts.iter().min().unwrap();
    assert!(spread <= counts[1] / 500, "voxel counts across scales {counts:?}");
}

#[test]
fn non_finite_positions_are_rejected_and_overflow_on_the_gpu_is_dropped() {
    let ctx = context();
    let good = [Vec3::new(2.0, 2.0, 2.0), Vec3::new(6.0, 2.5, 2.0), Vec3::new(2.0, 6.0, 3.0)];
    let bad = [Vec3::new(f32::NAN, 2.0, 2.0), Vec3::new(6.0, 2.5, 2.0), Vec3::new(2.0, 6.0, 3.0)];
    let infinite = [Vec3::new(f32::INFINITY, 2.0, 2.0), Vec3::new(6.0, 2.5, 2.0), Vec3::new(2.0, 6.0, 3.0)];
    for triangle in [bad, infinite] {
        let scene = Scene::from_triangles("non-finite", &[good, triangle], Material::default());
        let error = voxgi::scene::GpuScene::upload(ctx.gpu(), &scene).err().expect("rejected before upload");
        assert!(error.to_string().contains("vertex 3 has a non-finite position"), "{error}");
    }
    // Finite input that the vertex transform overflows to infinity: the geometry shader drops
    // those triangles and counts them, and the rest voxelizes as if they were not there.
    let huge = [Vec3::new(3e38, 2.0, 2.0), Vec3::new(6.0, 2.5, 2.0), Vec3::new(2.0, 6.0, 3.0)];
    let mut scene = Scene::from_triangles("overflow", &[good, huge], Material::default());
    let mut overflowing = scene.meshes[0].clone();
    overflowing.primitives[0].indices = vec![3, 4, 5];
    scene.meshes[0].primitives[0].indices = vec![0, 1, 2];
    scene.meshes.push(overflowing);
    scene.instances.push(voxgi::scene::Instance {
        mesh: 1,
        transform: glam::Mat4::from_scale(Vec3::splat(10.0)),
        node: None,
    });
    let (data, _) = voxelize(&ctx, &scene, unit_grid(16), VoxelMode::Conservative, Attributes::ALL);
    assert_eq!(data.stats.zero_area_triangles, 1, "the overflowing triangle is dropped");
    let only_good = Scene::from_triangles("good", &[good], Material::default());
    let (expected, _) = voxelize(&ctx, &only_good, unit_grid(16), VoxelMode::Conservative, Attributes::NONE);
    assert_eq!(data.occupancy, expected.occupancy);
    let nan_bounds = voxgi::scene::Aabb { min: Vec3::new(f32::NAN, 0.0, 0.0), max: Vec3::ONE };
    let message = Grid::fit(&nan_bounds, 16).expect_err("NaN bounds are rejected").to_string();
    assert!(message.contains("bounds"), "{message}");
    assert_no_validation_errors(&ctx);
}

#[test]
fn resolution_beyond_the_device_is_a_clear_error() {
    let ctx = context();
    let scene = voxgi::scene::cornell::cornell_box();
    let gpu = ctx.gpu();
    let gpu_scene = voxgi::scene::GpuScene::upload(gpu, &scene).expect("upload");
    let voxelizer = voxgi::passes::voxelize::Voxelizer::new(gpu).expect("voxelizer");
    let huge = Grid::fit(&scene.bounds(), 8192).expect("grid");
    let err = voxgi::passes::voxelize::VoxelGrid::new(
        gpu,
        &voxelizer,
        &gpu_scene,
        huge,
        VoxelMode::Conservative,
        Attributes::ALL,
    )
    .err()
    .expect("8192^3 does not fit");
    let message = err.to_string();
    assert!(message.contains("8192") && message.contains("limit"), "{message}");
    let too_small = Grid::fit(&scene.bounds(), 2).expect_err("2^3 is too coarse").to_string();
    assert!(too_small.contains("grid resolution"), "{too_small}");
    assert_no_validation_errors(&ctx);
}
