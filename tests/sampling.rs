//! One sampling interface over both structures: the dense grid's pyramid and the octree's brick
//! pool answer the same lookups with the same values wherever the octree has the node.

mod common;

use common::*;
use glam::Vec3;
use voxgi::passes::dense_mips::{DenseMipBuilder, DenseMips, GridEdge};
use voxgi::passes::sampling::VoxelSampler;
use voxgi::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, Voxelizer};
use voxgi::runner::{OctreeRun, run_octree};
use voxgi::scene::{GpuScene, Material, Primitive, Scene, Vertex};
use voxgi::vk::{Profiler, record_and_wait};

/// Both sides filter in 8-bit textures with the sampler's fixed-point weights; the octree also
/// rounds its brick samples once more.
const TOLERANCE: f32 = 3.0 / 255.0;

fn scene() -> Scene {
    let mut rng = Rng::new(77);
    let colours = [[0.8, 0.2, 0.3], [0.1, 0.6, 0.9], [0.9, 0.9, 0.2]];
    let materials =
        colours.iter().map(|c| Material { base_color: Vec3::from(*c).extend(1.0), ..Default::default() }).collect();
    let primitives = (0..3)
        .map(|m| {
            let vertices: Vec<Vertex> = (0..60)
                .flat_map(|_| {
                    let a = rng.point(1.0, 31.0);
                    [a, a + rng.point(-7.0, 7.0), a + rng.point(-7.0, 7.0)]
                })
                .map(|p| Vertex { position: p.to_array(), normal: [0.0, 0.0, 1.0], uv: [0.0; 2] })
                .collect();
            Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material: m }
        })
        .collect();
    Scene::from_primitives("sampling", primitives, materials)
}

#[test]
fn dense_and_octree_answer_the_same_lookups() {
    let ctx = context();
    let gpu = ctx.gpu();
    let scene = scene();
    let grid = unit_grid(32);
    let octree = run_octree(gpu, &scene, &OctreeRun::new(grid)).expect("octree");

    let gpu_scene = GpuScene::upload(gpu, &scene).expect("upload");
    let voxelizer = Voxelizer::new(gpu).expect("voxelizer");
    let dense =
        VoxelGrid::new(gpu, &voxelizer, &gpu_scene, grid, VoxelMode::Conservative, Attributes::ALL).expect("grid");
    let mip_builder = DenseMipBuilder::new(gpu).expect("mip builder");
    let mips = DenseMips::new(gpu, &mip_builder, &dense, GridEdge::SceneBounds).expect("mips");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    record_and_wait(gpu, &mut profiler, |list| {
        voxelizer.record(list, &gpu_scene, &dense)?;
        mip_builder.record(list, &mips, &dense)
    })
    .expect("dense pyramid");

    let occupied = octree.octree.occupied_nodes();
    let mut rng = Rng::new(3);
    let mut probes = Vec::new();
    for level in 0..octree.octree.leaf_level {
        let cell_size = 32.0 / (1u32 << level) as f32;
        let cells: std::collections::HashSet<[u32; 3]> = occupied[level as usize].iter().map(|&(c, _)| c).collect();
        let mut taken = 0;
        while taken < 250 {
            let p = rng.point(0.0, 32.0);
            if cells.contains(&[p.x, p.y, p.z].map(|c| (c / cell_size) as u32)) {
                probes.push([p.x, p.y, p.z, level as f32]);
                taken += 1;
            }
        }
    }
    let samplers: [(&str, Box<dyn VoxelSampler + '_>); 2] = [
        ("dense", Box::new(mip_builder.sampler(&mips))),
        ("octree", Box::new(octree.brick_builder().sampler(octree.gpu_octree(), octree.bricks()))),
    ];
    let answers: Vec<Vec<[f32; 4]>> = samplers.iter().map(|(_, s)| s.sample(&probes).expect("sample")).collect();
    let mut worst = 0.0f32;
    for (probe, (d, o)) in probes.iter().zip(answers[0].iter().zip(&answers[1])) {
        for c in 0..4 {
            worst = worst.max((d[c] - o[c]).abs());
            assert!((d[c] - o[c]).abs() <= TOLERANCE, "probe {probe:?}: dense {d:?} vs octree {o:?}");
        }
    }
    assert!(answers[1].iter().any(|v| v[3] > 0.1), "the probes see geometry");
    println!("{} lookups, largest difference {:.4} ({:.2}/255)", probes.len(), worst, worst * 255.0);
    assert_no_validation_errors(&ctx);
}
