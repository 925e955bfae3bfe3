//! Arrays beyond maxStorageBufferRange (128 MiB on lavapipe) work instead of failing: a fragment
//! list and octree node values larger than one descriptor can address build the exact octree,
//! because voxgi reaches them by buffer device address. A request beyond what one buffer can hold
//! is refused, naming the need and the limit, before anything is allocated.

mod common;

use std::collections::HashSet;

use common::*;
use glam::Vec3;
use voxgi::Error;
use voxgi::gi::VoxelBuilders;
use voxgi::passes::octree::Octree;
use voxgi::passes::voxelize::{Attributes, VoxelFragment, VoxelGrid, VoxelMode, VoxelOutput};
use voxgi::reference;
use voxgi::runner::{OctreeRun, run_octree};
use voxgi::scene::{GpuScene, Material, Primitive, Scene, Vertex};
use voxgi::vk::{Profiler, record_and_wait};

/// Cases that would need more than this many triangles to pass the device's range are skipped
/// (a device with a 4 GiB range needs gigabytes of fragments): lavapipe's 128 MiB needs far fewer.
const MAX_TEST_TRIANGLES: usize = 1_000_000;

const RED: [f32; 3] = [1.0, 0.0, 0.0];
const BLUE: [f32; 3] = [0.0, 0.0, 1.0];

/// One primitive per colour, each holding its triangles.
fn scene_of(name: &str, groups: &[([f32; 3], Vec<[Vec3; 3]>)]) -> Scene {
    let materials =
        groups.iter().map(|(c, _)| Material { base_color: Vec3::from(*c).extend(1.0), ..Default::default() }).collect();
    let primitives = groups
        .iter()
        .enumerate()
        .map(|(m, (_, triangles))| {
            let vertices: Vec<Vertex> = triangles
                .iter()
                .flatten()
                .map(|p| Vertex { position: p.to_array(), normal: [0.0, 0.0, 1.0], uv: [0.0; 2] })
                .collect();
            Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material: m }
        })
        .collect();
    Scene::from_primitives(name, primitives, materials)
}

fn storage_range(ctx: &voxgi::vk::Context) -> u64 {
    u64::from(ctx.gpu().properties.limits.max_storage_buffer_range)
}

#[test]
fn a_fragment_list_beyond_the_storage_range_builds_the_exact_octree() {
    let ctx = context();
    let n = 256;
    let grid = unit_grid(n);
    // A square through the middle of voxel layer z = 100, covering the whole cross-section; its
    // copies lie on top of each other, so the fragments multiply while the octree stays one layer.
    let z = 100.5;
    let (lo, hi) = (0.25, n as f32 - 0.25);
    let square = [
        [Vec3::new(lo, lo, z), Vec3::new(hi, lo, z), Vec3::new(hi, hi, z)],
        [Vec3::new(lo, lo, z), Vec3::new(hi, hi, z), Vec3::new(lo, hi, z)],
    ];
    let grid_square = grid.grid_triangles(&Scene::from_triangles("square", &square, Material::default()));
    let per_square: u64 = grid_square
        .iter()
        .map(|triangle| reference::voxelize(std::slice::from_ref(triangle), n, VoxelMode::Conservative).count())
        .sum();
    let fragment_bytes = size_of::<VoxelFragment>() as u64;
    let range = storage_range(&ctx);
    // Half red, then half blue: if the records past the first descriptor's reach were lost, the
    // leaves would come out red.
    let copies = (range / fragment_bytes / per_square + 8).next_multiple_of(2) as usize;
    if copies * 2 > MAX_TEST_TRIANGLES {
        println!("skipped: this device's {range}-byte storage range needs {copies} stacked squares");
        return;
    }
    let half = || square.iter().copied().cycle().take(copies).collect::<Vec<_>>();
    let scene = scene_of("stacked squares", &[(RED, half()), (BLUE, half())]);

    let report = run_octree(ctx.gpu(), &scene, &OctreeRun::new(grid)).expect("octree over a large fragment list");
    assert_no_validation_errors(&ctx);
    let expected_fragments = copies as u64 * per_square;
    assert_eq!(u64::from(report.fragment_count), expected_fragments, "every fragment written once");
    assert!(
        u64::from(report.fragment_capacity) * fragment_bytes > range,
        "the list ({} fragments) must exceed the {range}-byte range",
        report.fragment_capacity
    );

    let reference_voxels = reference::voxelize(&grid_square, n, VoxelMode::Conservative);
    let expected_levels = reference::octree_levels(&reference_voxels);
    let levels = report.octree.occupied_nodes();
    let leaf_level = report.octree.leaf_level as usize;
    for (level, expected) in expected_levels.iter().enumerate() {
        let cells: std::collections::BTreeSet<[u32; 3]> = levels[level].iter().map(|&(cell, _)| cell).collect();
        assert_eq!(&cells, expected, "occupied cells of level {level}");
    }
    // Each leaf holds as many red fragments as blue ones: its mean is exactly half of each.
    for &(cell, node) in &levels[leaf_level] {
        let albedo = report.octree.albedo(node);
        for (c, expected) in [0.5f32, 0.0, 0.5].into_iter().enumerate() {
            assert!((albedo[c] - expected).abs() <= 0.5 / 255.0 + 1e-6, "leaf {cell:?}: {albedo:?}");
        }
    }
    println!(
        "{} fragments ({:.1} MiB, the range is {:.0} MiB) from {copies} stacked squares: {} leaves, all exact",
        report.fragment_count,
        (u64::from(report.fragment_count) * fragment_bytes) as f64 / (1 << 20) as f64,
        range as f64 / (1 << 20) as f64,
        levels[leaf_level].len()
    );
}

#[test]
fn node_values_beyond_the_storage_range_build_the_exact_octree() {
    let ctx = context();
    let gpu = ctx.gpu();
    let n: u32 = 1024;
    let leaf_level = n.trailing_zeros() as usize;
    let range = storage_range(&ctx);
    // Specks in distinct random voxels of a 1024^3 grid: each owns its path of tiles down the
    // lower levels, so the nodes far outnumber the fragments. Add specks until the node values
    // (16 bytes a node) exceed the range.
    let node_value_bytes = 16;
    let needed_nodes = range / node_value_bytes + range / node_value_bytes / 16;
    let mut rng = Rng::new(0x5eed);
    let mut occupied: Vec<HashSet<[u32; 3]>> = vec![HashSet::new(); leaf_level + 1];
    let mut specks: Vec<[u32; 3]> = Vec::new();
    let tiles = |occupied: &[HashSet<[u32; 3]>]| occupied[..leaf_level].iter().map(|s| s.len() as u64).sum::<u64>();
    let nodes = |occupied: &[HashSet<[u32; 3]>]| 1 + 8 * tiles(occupied);
    while nodes(&occupied) <= needed_nodes {
        if specks.len() > MAX_TEST_TRIANGLES {
            println!("skipped: this device's {range}-byte storage range needs more than {MAX_TEST_TRIANGLES} specks");
            return;
        }
        let voxel = [0; 3].map(|_| (rng.next_u64() % u64::from(n)) as u32);
        if !occupied[leaf_level].insert(voxel) {
            continue;
        }
        for (level, cells) in occupied.iter_mut().enumerate().take(leaf_level) {
            cells.insert(voxel.map(|c| c >> (leaf_level - level)));
        }
        specks.push(voxel);
    }
    // A small triangle strictly inside its voxel's middle plane: conservative voxelization
    // covers that voxel alone. Three colours, by speck index.
    let colours = [RED, [0.0, 1.0, 0.0], BLUE];
    let groups: Vec<([f32; 3], Vec<[Vec3; 3]>)> = colours
        .iter()
        .enumerate()
        .map(|(m, &colour)| {
            let triangles = specks
                .iter()
                .skip(m)
                .step_by(3)
                .map(|v| {
                    let o = Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
                    [o + Vec3::new(0.3, 0.3, 0.5), o + Vec3::new(0.7, 0.3, 0.5), o + Vec3::new(0.3, 0.7, 0.5)]
                })
                .collect();
            (colour, triangles)
        })
        .collect();
    let scene = scene_of("specks", &groups);
    let grid = unit_grid(n);

    // The octree alone (its brick pool, one brick per interior node, is not what this checks).
    let gpu_scene = GpuScene::upload(gpu, &scene).expect("upload");
    let builders = VoxelBuilders::new(gpu).expect("pipelines");
    let capacity = specks.len() as u32;
    let voxels = VoxelGrid::with_output(
        gpu,
        &builders.voxelizer,
        &gpu_scene,
        grid,
        VoxelMode::Conservative,
        Attributes::ALL,
        VoxelOutput::FragmentList { capacity },
    )
    .expect("fragment list");
    let tile_capacity = tiles(&occupied) as u32;
    let octree = Octree::new(gpu, &builders.octree, &voxels, (tile_capacity, 8 * capacity), false).expect("octree");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    record_and_wait(gpu, &mut profiler, |list| {
        builders.voxelizer.record(list, &gpu_scene, &voxels)?;
        builders.octree.record(list, &octree, &voxels)
    })
    .expect("build");
    assert_no_validation_errors(&ctx);

    let data = octree.download().expect("download");
    assert_eq!(voxels.read_stats().expect("stats").fragment_count, capacity, "one fragment per speck");
    assert_eq!(data.state.tile_count, tile_capacity, "tiles the CPU counted");
    assert!(data.values.len() as u64 * node_value_bytes > range, "{} nodes must exceed the range", data.values.len());
    let levels = data.occupied_nodes();
    for (level, expected) in occupied.iter().enumerate() {
        let cells: HashSet<[u32; 3]> = levels[level].iter().map(|&(cell, _)| cell).collect();
        assert_eq!(cells.len(), expected.len(), "occupied cells of level {level}");
        assert!(cells == *expected, "occupied cells of level {level}");
    }
    let colour_of: std::collections::HashMap<[u32; 3], [f32; 3]> =
        specks.iter().enumerate().map(|(i, &v)| (v, colours[i % 3])).collect();
    for &(cell, node) in &levels[leaf_level] {
        let albedo = data.albedo(node);
        let expected = colour_of[&cell];
        assert!((0..3).all(|c| (albedo[c] - expected[c]).abs() <= 1e-6), "leaf {cell:?}: {albedo:?} vs {expected:?}");
    }
    // The last nodes, beyond the first descriptor's reach, hold leaves too.
    let beyond = levels[leaf_level].iter().filter(|&&(_, node)| node as u64 * node_value_bytes >= range).count();
    assert!(beyond > 0, "some leaves lie beyond the first {range} bytes of node values");
    println!(
        "{} specks: {} nodes ({:.1} MiB of node values, the range is {:.0} MiB), {beyond} leaves past the range, all exact",
        specks.len(),
        data.values.len(),
        (data.values.len() as u64 * node_value_bytes) as f64 / (1 << 20) as f64,
        range as f64 / (1 << 20) as f64
    );
}

#[test]
fn a_list_no_buffer_can_hold_is_refused_before_anything_is_allocated() {
    let ctx = context();
    let gpu = ctx.gpu();
    let scene = Scene::from_triangles(
        "triangle",
        &[[Vec3::new(1.2, 1.3, 2.5), Vec3::new(6.0, 1.5, 2.5), Vec3::new(2.0, 7.0, 2.5)]],
        Material::default(),
    );
    let gpu_scene = GpuScene::upload(gpu, &scene).expect("upload");
    let builders = VoxelBuilders::new(gpu).expect("pipelines");
    let before = gpu.memory_in_use();
    let refused = VoxelGrid::with_output(
        gpu,
        &builders.voxelizer,
        &gpu_scene,
        unit_grid(16),
        VoxelMode::Conservative,
        Attributes::ALL,
        VoxelOutput::FragmentList { capacity: u32::MAX },
    );
    let Err(Error::Limit { what, requested, limit, .. }) = refused else {
        panic!("a {}-byte fragment list must be refused", u64::from(u32::MAX) * 16);
    };
    assert_eq!(what, "voxel fragment list in bytes");
    assert_eq!(requested, u64::from(u32::MAX) * size_of::<VoxelFragment>() as u64);
    assert_eq!(limit, gpu.max_buffer_bytes);
    assert_eq!(gpu.memory_in_use(), before, "nothing was allocated for the refused list");
    assert_no_validation_errors(&ctx);
}
