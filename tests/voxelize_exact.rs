//! The conservative GPU voxelization equals the exact CPU triangle/box reference; any
//! disagreement must be a tie (a voxel within TIE_EPSILON of the separating boundary).

mod common;

use common::*;
use glam::{Mat4, Vec3};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::VoxelMode;
use voxgi::scene::{Instance, Material, Mesh, Scene, shapes};

#[test]
fn random_triangles_match_reference() {
    let ctx = context();
    let mut rng = Rng::new(0x5eed);
    let n = 32;
    let triangles: Vec<[Vec3; 3]> = (0..400)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-6.0, 6.0), a + rng.point(-6.0, 6.0)]
        })
        .collect();
    let scene = Scene::from_triangles("random", &triangles, Material::default());
    assert_matches_reference(&ctx, &scene, unit_grid(n), VoxelMode::Conservative);
}

#[test]
fn slivers_and_near_axis_parallel_triangles_match_reference() {
    let ctx = context();
    let mut rng = Rng::new(77);
    let n = 32;
    let mut triangles = Vec::new();
    for _ in 0..200 {
        // Slivers: the third vertex a hair off the long edge (aspect ratios up to ~1000).
        let a = rng.point(2.0, n as f32 - 2.0);
        let b = a + rng.point(-10.0, 10.0);
        let off = rng.point(-1.0, 1.0) * 10f32.powf(rng.in_range(-2.0, 0.0));
        triangles.push([a, b, a.lerp(b, rng.unit()) + off]);
        // Nearly parallel to a coordinate plane: one coordinate varies by a tiny tilt.
        let c = rng.point(2.0, n as f32 - 2.0);
        let tilt = 10f32.powf(rng.in_range(-5.0, -2.0));
        let (u, v) = (rng.point(-5.0, 5.0), rng.point(-5.0, 5.0));
        triangles.push([c, c + Vec3::new(u.x, u.y, tilt), c + Vec3::new(v.x, v.y, -tilt)]);
        // Nearly parallel to an axis (long thin along x).
        triangles.push([c, c + Vec3::new(8.0, tilt, 0.0), c + Vec3::new(8.0, 0.0, tilt * 10.0)]);
    }
    let scene = Scene::from_triangles("slivers", &triangles, Material::default());
    assert_matches_reference(&ctx, &scene, unit_grid(n), VoxelMode::Conservative);
}

#[test]
fn axis_aligned_triangles_on_voxel_planes_match_reference() {
    let ctx = context();
    let n = 16;
    let mut triangles = Vec::new();
    // Triangles exactly on the planes x = 4, y = 7, z = 10, and along voxel edges and corners.
    for (axis, plane) in [(0usize, 4.0f32), (1, 7.0), (2, 10.0)] {
        let lift = |u: f32, v: f32| {
            let mut p = [u, v, u];
            p[axis] = plane;
            p[(axis + 1) % 3] = u;
            p[(axis + 2) % 3] = v;
            Vec3::from(p)
        };
        triangles.push([lift(2.0, 2.0), lift(9.0, 2.0), lift(2.0, 9.0)]);
        triangles.push([lift(3.5, 3.0), lift(11.0, 12.0), lift(3.0, 12.5)]);
    }
    // A triangle whose edge runs exactly along a voxel edge line.
    triangles.push([Vec3::new(2.0, 3.0, 5.0), Vec3::new(12.0, 3.0, 5.0), Vec3::new(6.0, 9.0, 8.0)]);
    let scene = Scene::from_triangles("on planes", &triangles, Material::default());
    let comparison = assert_matches_reference(&ctx, &scene, unit_grid(n), VoxelMode::Conservative);
    // A triangle on a plane touches the voxel layers on both sides of it.
    assert!(comparison.gpu >= 2 * 6, "both layers of each plane are occupied");
}

#[test]
fn closed_sphere_matches_reference() {
    let ctx = context();
    let sphere = shapes::icosphere(6, 0); // 81,920 triangles
    assert!(sphere.indices.len() / 3 >= 50_000);
    let scene = Scene::from_primitives("sphere", vec![sphere], vec![Material::default()]);
    let grid = Grid::fit(&scene.bounds(), 64).expect("grid");
    assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
}

#[test]
fn own_cornell_box_matches_reference() {
    let ctx = context();
    let scene = voxgi::scene::cornell::cornell_box();
    let grid = Grid::fit(&scene.bounds(), 64).expect("grid");
    assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
}

#[test]
fn shared_cornell_boxes_match_reference() {
    let Some(dir) = shared_assets("cornell_box") else { return };
    let ctx = context();
    for file in ["CornellBox-Original.gltf", "CornellBox-Sphere.gltf"] {
        let scene = voxgi::scene::load_gltf(&dir.join(file)).expect("shared Cornell box loads");
        let grid = Grid::fit(&scene.bounds(), 48).expect("grid");
        assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
    }
}

#[test]
fn instanced_transformed_mesh_matches_reference() {
    let ctx = context();
    let sphere = shapes::icosphere(3, 0);
    let mut scene = Scene::from_primitives("instances", vec![sphere], vec![Material::default()]);
    scene.meshes.push(Mesh { name: "copy".into(), primitives: scene.meshes[0].primitives.clone() });
    scene.instances = vec![
        Instance { mesh: 0, transform: Mat4::from_translation(Vec3::new(-1.5, 0.0, 0.0)), node: None },
        Instance {
            mesh: 1,
            transform: Mat4::from_scale_rotation_translation(
                Vec3::new(0.5, 1.5, 0.8),
                glam::Quat::from_rotation_z(0.7),
                Vec3::new(1.5, 0.3, 0.0),
            ),
            node: None,
        },
    ];
    let grid = Grid::fit(&scene.bounds(), 40).expect("grid");
    assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
}

#[test]
fn blended_surfaces_count_where_they_are_more_opaque_than_not() {
    use voxgi::scene::{AlphaMode, BLEND_COVERAGE_CUTOFF};
    let ctx = context();
    let n = 16;
    let v = Vec3::new;
    let wall = |x: f32| {
        [[v(x, 2.0, 2.0), v(x, 14.0, 2.0), v(x, 2.0, 14.0)], [v(x, 14.0, 14.0), v(x, 2.0, 14.0), v(x, 14.0, 2.0)]]
    };
    let blended = |alpha: f32| Material {
        base_color: Vec3::ONE.extend(alpha),
        alpha_mode: AlphaMode::Blend,
        ..Default::default()
    };
    let faint = Scene::from_triangles("faint", &wall(4.5), blended(BLEND_COVERAGE_CUTOFF - 0.1));
    let (data, _) =
        voxelize(&ctx, &faint, unit_grid(n), VoxelMode::Conservative, voxgi::passes::voxelize::Attributes::NONE);
    assert_eq!(data.occupied_count(), 0, "a wall of alpha 0.4 leaves no voxel");
    // At the cutoff the wall is there, voxel for voxel as the exact reference says.
    let solid = Scene::from_triangles("solid", &wall(4.5), blended(BLEND_COVERAGE_CUTOFF));
    assert_matches_reference(&ctx, &solid, unit_grid(n), VoxelMode::Conservative);
    assert_no_validation_errors(&ctx);
}

#[test]
fn sponza_without_alpha_masks_matches_reference() {
    let Some(dir) = shared_assets("sponza") else { return };
    let ctx = context();
    let mut scene = voxgi::scene::load_gltf(&dir.join("Sponza.gltf")).expect("Sponza loads");
    // Alpha masks cut holes that the texture-blind reference cannot know about.
    scene.materials.iter_mut().for_each(|m| m.alpha_mode = voxgi::scene::AlphaMode::Opaque);
    let grid = Grid::fit(&scene.bounds(), 64).expect("grid");
    assert_matches_reference(&ctx, &scene, grid, VoxelMode::Conservative);
}

#[test]
fn sponza_alpha_masks_only_remove_voxels() {
    let Some(dir) = shared_assets("sponza") else { return };
    let ctx = context();
    let masked = voxgi::scene::load_gltf(&dir.join("Sponza.gltf")).expect("Sponza loads");
    let mut opaque = masked.clone();
    opaque.materials.iter_mut().for_each(|m| m.alpha_mode = voxgi::scene::AlphaMode::Opaque);
    let grid = Grid::fit(&masked.bounds(), 64).expect("grid");
    let attributes = voxgi::passes::voxelize::Attributes::NONE;
    let (with_masks, _) = voxelize(&ctx, &masked, grid, VoxelMode::Conservative, attributes);
    let (without, _) = voxelize(&ctx, &opaque, grid, VoxelMode::Conservative, attributes);
    let extra = with_masks.occupancy.iter().zip(&without.occupancy).map(|(m, o)| (m & !o).count_ones()).sum::<u32>();
    assert_eq!(extra, 0, "alpha masking added voxels");
    assert!(with_masks.occupied_count() < without.occupied_count(), "masked texels produce no voxels");
    assert_no_validation_errors(&ctx);
}

#[test]
fn sponza_voxel_sets_agree_on_every_path() {
    let Some(dir) = shared_assets("sponza") else { return };
    let ctx = context();
    let scene = voxgi::scene::load_gltf(&dir.join("Sponza.gltf")).expect("Sponza loads");
    // 64^3 runs in the tests above; here the finer grids, with alpha masks, attributes at
    // 128^3 and occupancy at 256^3. `voxelize` asserts the compute and hybrid paths' words equal
    // the geometry shader's.
    for (resolution, attributes) in
        [(128, voxgi::passes::voxelize::Attributes::ALL), (256, voxgi::passes::voxelize::Attributes::NONE)]
    {
        let grid = Grid::fit(&scene.bounds(), resolution).expect("grid");
        let (data, _) = voxelize(&ctx, &scene, grid, VoxelMode::Conservative, attributes);
        println!("Sponza {resolution}^3: {} voxels on every path", data.occupied_count());
    }
    assert_no_validation_errors(&ctx);
}

/// The hybrid split sends every triangle one way: rasterised are exactly those whose box,
/// projected along the dominant axis of the normal, is wider than the split side; shared among
/// lanes those wider than the shared side but not the split; the others computed one per
/// invocation; degenerate ones go no way. Triangles close to any decision are left out of the
/// scene, so the f64 expectation is unambiguous. One grid is voxelized at several splits in
/// turn, so the lists must also start afresh each time.
#[test]
fn hybrid_split_sends_each_triangle_one_way() {
    use voxgi::passes::triangle_split::SplitCounts;
    use voxgi::passes::voxelize::{Attributes, VoxelGrid, VoxelPath, Voxelizer};
    use voxgi::scene::GpuScene;
    use voxgi::vk::Profiler;

    // (split side, shared side, which of large, shared and small occur).
    let splits = [(1u32, 0u32, [true, true, false]), (9, 4, [true; 3]), (4, 4, [true, false, true])];
    let ctx = context();
    let mut rng = Rng::new(0x5b17);
    let n = 64;
    let projected_width = |t: &[Vec3; 3]| -> Option<f64> {
        let [a, b, c] = t.map(|p| p.as_dvec3());
        let normal = (b - a).cross(c - a).abs();
        let mut axes = [0, 1, 2];
        axes.sort_by(|&i, &j| normal[j].total_cmp(&normal[i]));
        // A near tie of the two largest components could pick either axis.
        if normal[axes[0]] < 1.01 * normal[axes[1]] {
            return None;
        }
        let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
        let side = hi - lo;
        let plane: Vec<f64> = (0..3).filter(|&i| i != axes[0]).map(|i| side[i]).collect();
        let width = plane[0].max(plane[1]);
        splits.iter().flat_map(|&(a, b, _)| [a, b]).all(|s| (width - f64::from(s)).abs() > 1e-3).then_some(width)
    };
    let mut triangles = Vec::new();
    let mut widths = Vec::new();
    while triangles.len() < 600 {
        let a = rng.point(8.0, n as f32 - 8.0);
        let size = 10f32.powf(rng.in_range(-1.0, 1.3));
        let t = [a, a + rng.point(-size, size), a + rng.point(-size, size)];
        if let Some(width) = projected_width(&t) {
            triangles.push(t);
            widths.push(width);
        }
    }
    let point = Vec3::new(20.5, 20.5, 20.5);
    triangles.push([point, point, point]);

    let scene = Scene::from_triangles("split", &triangles, Material::default());
    let gpu = ctx.gpu();
    let gpu_scene = GpuScene::upload(gpu, &scene).expect("scene upload");
    let voxelizer = Voxelizer::new(gpu).expect("voxelizer");
    let target = VoxelGrid::new(gpu, &voxelizer, &gpu_scene, unit_grid(n), VoxelMode::Conservative, Attributes::NONE)
        .expect("voxel grid");
    assert_eq!(target.read_split_counts().expect("no split yet"), None);
    let mut profiler = Profiler::new(gpu).expect("profiler");
    for (split_side, shared_side, kinds) in splits {
        let path = VoxelPath::Hybrid { split_side, shared_side };
        voxgi::vk::record_and_wait(gpu, &mut profiler, |list| voxelizer.record_path(list, &gpu_scene, &target, path))
            .expect("voxelization");
        let count = |keep: &dyn Fn(f64) -> bool| widths.iter().filter(|&&w| keep(w)).count() as u64;
        let (split, shared) = (f64::from(split_side), f64::from(shared_side));
        let expected = SplitCounts {
            large: count(&|w| w > split),
            shared: count(&|w| w > shared && w <= split),
            small: count(&|w| w <= shared && w <= split),
        };
        assert_eq!([expected.large, expected.shared, expected.small].map(|k| k > 0), kinds, "{path:?}: {expected:?}");
        assert_eq!(target.read_split_counts().expect("counts"), Some(expected), "{path:?}");
        assert_eq!(target.read_stats().expect("stats").zero_area_triangles, 1);
    }
    assert!(target.split_bytes() >= 16 * triangles.len() as u64);
    // Sides the split cannot take are refused with the limits named, before anything runs.
    let max = voxgi::gpu_constants::MAX_COMPUTED_SIDE;
    let limits = format!("at least 1 and at most {max}");
    for path in [
        VoxelPath::Hybrid { split_side: 0, shared_side: 0 },
        VoxelPath::Hybrid { split_side: max + 1, shared_side: 4 },
        VoxelPath::Hybrid { split_side: max + 1, shared_side: max + 1 },
    ] {
        let error = voxgi::vk::record_and_wait(gpu, &mut profiler, |list| {
            voxelizer.record_path(list, &gpu_scene, &target, path)
        })
        .expect_err("refused");
        assert!(error.to_string().contains(&limits), "{path:?}: {error}");
    }
    assert_no_validation_errors(&ctx);
}
