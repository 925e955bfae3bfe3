//! The voxel view shows the cells the structure holds: each pixel's ray meets a cell exactly
//! where a CPU walk through the reference voxelization (downsampled to the view's level) meets
//! an occupied one, up to the silhouettes' edges; both structures agree.

mod common;

use common::gi::render;
use common::*;
use glam::{DVec3, Vec3, Vec4};
use voxgi::gi::{Output, RenderSettings, StructureKind, VoxelSettings};
use voxgi::passes::voxelize::VoxelMode;
use voxgi::reference::{dda_first_hit, downsample};
use voxgi::scene::{Camera, Material, Scene, shapes};

/// Two boxes at opposite corners of the scene: the view has background between them.
fn two_boxes() -> Scene {
    let material = Material { base_color: Vec4::new(0.8, 0.6, 0.4, 1.0), ..Default::default() };
    let primitives = vec![
        shapes::closed_box(Vec3::new(-0.6, -0.6, -0.6), Vec3::splat(0.7), 0),
        shapes::closed_box(Vec3::new(0.6, 0.6, 0.6), Vec3::splat(0.7), 0),
    ];
    Scene::from_primitives("two boxes", primitives, vec![material])
}

/// Fraction of pixels on which the GPU view and the CPU walk agree (hit or miss), and the
/// fraction the CPU walk hits.
fn agreement(structure: StructureKind, level: u32) -> (f64, f64) {
    let ctx = context();
    let scene = two_boxes();
    let resolution = 32;
    let voxels = VoxelSettings { resolution, structure, ..Default::default() };
    let settings = RenderSettings {
        width: 64,
        height: 48,
        output: Output::Voxels,
        voxel_level: Some(level),
        shadow_map_size: 64,
        ..Default::default()
    };
    let camera = Camera::look_at(Vec3::new(1.2, 0.4, 4.0), Vec3::ZERO, Vec3::Y, 40f32.to_radians());
    let frame = render(&ctx, &scene, &voxels, &camera, &settings);
    assert!(frame.recorded().contains(&"voxel view") && !frame.recorded().contains(&"g-buffer"));

    let grid = frame.report.voxel_scene.grid;
    let reference = voxgi::reference::voxelize(&grid.grid_triangles(&scene), resolution, VoxelMode::Conservative);
    // The view's level l has cells of 2^(leaf - l - 1) voxels: octree level l + 1.
    let (cells, occupied) = downsample(&reference, level + 1);
    let cell = f64::from(resolution / cells);
    let origin = (camera.position.as_dvec3() - grid.origin) / grid.voxel_size / cell;
    let (mut agree, mut cpu_hits) = (0, 0);
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            let direction: DVec3 = frame.ray(x, y).as_dvec3();
            let cpu = dda_first_hit(|c| occupied.contains(&c), cells, origin, direction, f64::INFINITY).is_some();
            let gpu = frame.at(x, y)[0].is_finite();
            agree += usize::from(cpu == gpu);
            cpu_hits += usize::from(cpu);
        }
    }
    let pixels = (frame.width() * frame.height()) as f64;
    (agree as f64 / pixels, cpu_hits as f64 / pixels)
}

#[test]
fn the_finest_level_shows_the_voxelized_cells_in_both_structures() {
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        let (agree, hits) = agreement(structure, 4);
        println!("{structure:?}: {:.1} % of pixels agree; the boxes cover {:.1} %", agree * 100.0, hits * 100.0);
        assert!((0.1..0.7).contains(&hits), "the view shows boxes and background: {hits}");
        assert!(agree >= 0.97, "{structure:?}: only {:.1} % agree", agree * 100.0);
    }
}

#[test]
fn a_coarser_level_shows_larger_cells() {
    let (agree, hits) = agreement(StructureKind::Octree, 2);
    println!("level 2: {:.1} % agree, {:.1} % covered", agree * 100.0, hits * 100.0);
    assert!(agree >= 0.9, "only {:.1} % agree", agree * 100.0);
}

#[test]
fn a_level_beyond_the_structure_is_refused() {
    let ctx = context();
    let scene = two_boxes();
    let voxels = VoxelSettings { resolution: 32, ..Default::default() };
    let settings = RenderSettings {
        width: 16,
        height: 16,
        output: Output::Voxels,
        voxel_level: Some(5),
        shadow_map_size: 64,
        ..Default::default()
    };
    let camera = Camera::framing(&scene.bounds(), 0.8, 1.0);
    let error = match voxgi::runner::run_render(ctx.gpu(), &scene, &voxels, &camera, &settings, 0) {
        Ok(_) => panic!("level 5 of a 32^3 grid (levels 0..=4) was accepted"),
        Err(error) => error.to_string(),
    };
    assert!(error.contains("voxel view level") && error.contains('5') && error.contains('4'), "{error}");
    assert_no_validation_errors(&ctx);
}
