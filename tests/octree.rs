//! The GPU-built sparse voxel octree against a CPU octree from the exact reference voxelization:
//! the same occupied cells at every level, leaf values equal to the fragments' means, interior
//! levels equal to the box filter of the leaves; every node where Morton order puts it, so that
//! builds repeat exactly; and the edge cases of an empty scene, a single
//! triangle, solid subtrees, capacity overflow and the deepest level.

mod common;

use std::collections::BTreeSet;

use common::*;
use glam::{DVec3, Vec3};
use voxgi::gpu_constants::{LEAF_COUNT_LIMIT, LEAF_OCCUPIED};
use voxgi::grid::Grid;
use voxgi::passes::octree::OctreeData;
use voxgi::passes::voxelize::VoxelMode;
use voxgi::passes::voxelize::VoxelPath;
use voxgi::reference;
use voxgi::runner::{OctreeCapacities, OctreeReport, OctreeRun, run_octree};
use voxgi::scene::{Material, Primitive, Scene, Vertex};

const COLOURS: [[f32; 3]; 3] = [[0.9, 0.2, 0.1], [0.1, 0.8, 0.3], [0.2, 0.3, 1.0]];

/// Random triangles, split over three materials of known colours.
fn coloured_scene(triangles: &[[Vec3; 3]]) -> Scene {
    let materials =
        COLOURS.iter().map(|c| Material { base_color: Vec3::from(*c).extend(1.0), ..Default::default() }).collect();
    let primitives = (0..3)
        .map(|m| {
            let vertices: Vec<Vertex> = triangles
                .iter()
                .skip(m)
                .step_by(3)
                .flatten()
                .map(|p| Vertex { position: p.to_array(), normal: [0.0, 0.0, 1.0], uv: [0.0; 2] })
                .collect();
            Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material: m }
        })
        .collect();
    Scene::from_primitives("coloured", primitives, materials)
}

/// Grid-space triangles with their material colour, in the order the GPU draws them.
fn coloured_triangles(scene: &Scene, grid: &Grid) -> Vec<([DVec3; 3], [f32; 3])> {
    let triangles = grid.grid_triangles(scene);
    let colours = scene.meshes[0].primitives.iter().flat_map(|p| {
        let c = scene.materials[p.material].base_color.truncate().to_array();
        std::iter::repeat_n(c, p.indices.len() / 3)
    });
    triangles.into_iter().zip(colours).collect()
}

fn build(ctx: &voxgi::vk::Context, scene: &Scene, grid: Grid, capacities: OctreeCapacities) -> OctreeReport {
    let report = run_octree(ctx.gpu(), scene, &OctreeRun { capacities, ..OctreeRun::new(grid) }).expect("octree build");
    assert_no_validation_errors(ctx);
    report
}

fn occupied_sets(octree: &OctreeData) -> Vec<BTreeSet<[u32; 3]>> {
    octree.occupied_nodes().into_iter().map(|level| level.into_iter().map(|(cell, _)| cell).collect()).collect()
}

/// Checks every level's occupied cells against the CPU octree of the reference voxelization.
fn assert_same_cells(octree: &OctreeData, scene: &Scene, grid: &Grid) {
    let reference = reference::voxelize(&grid.grid_triangles(scene), grid.resolution, VoxelMode::Conservative);
    let expected = reference::octree_levels(&reference);
    let actual = occupied_sets(octree);
    assert_eq!(actual.len(), expected.len());
    for (level, (a, e)) in actual.iter().zip(&expected).enumerate() {
        assert_eq!(a, e, "occupied cells of level {level}");
    }
}

#[test]
fn random_triangles_build_the_reference_octree() {
    let ctx = context();
    let mut rng = Rng::new(31337);
    let n = 32;
    let triangles: Vec<[Vec3; 3]> = (0..240)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-5.0, 5.0), a + rng.point(-5.0, 5.0)]
        })
        .collect();
    let scene = coloured_scene(&triangles);
    let grid = unit_grid(n);
    let report = build(&ctx, &scene, grid, OctreeCapacities::default());
    let octree = &report.octree;
    assert_same_cells(octree, &scene, &grid);

    // Tracing sees occupancy in the child words alone: a node's word is nonzero exactly where
    // its values count leaves below, and an occupied leaf's word is LEAF_OCCUPIED.
    let leaf_range = octree.state.levels[octree.leaf_level as usize];
    let first_leaf = leaf_range.first_node as usize;
    for node in 0..first_leaf + leaf_range.node_count as usize {
        let (word, leaves_below) = (octree.nodes[node], octree.values[node][3]);
        assert_eq!(word != 0, leaves_below != 0, "node {node}: child word {word}, {leaves_below} leaves below");
        if node >= first_leaf {
            assert!(word == 0 || word == LEAF_OCCUPIED, "leaf {node}: word {word}");
            assert_eq!(leaves_below, u32::from(word != 0), "leaf {node} counts itself");
        }
    }

    // Leaves: the mean of their fragments' quantized colours, rounded to 8 bits.
    let means = reference::colour_means(&coloured_triangles(&scene, &grid), n, VoxelMode::Conservative);
    let levels = octree.occupied_nodes();
    let leaf_level = octree.leaf_level as usize;
    assert_eq!(levels[leaf_level].len(), means.len());
    for &(cell, node) in &levels[leaf_level] {
        let (mean, _) = means[&cell];
        let value = octree.albedo(node);
        for c in 0..3 {
            assert!(
                (f64::from(value[c]) - mean[c]).abs() <= 0.5 / 255.0 + 1e-6,
                "leaf {cell:?}: {value:?} vs {mean:?}"
            );
        }
        assert_eq!(value[3], 1.0, "leaves are opaque");
    }

    // Interior levels: the box filter of the GPU's leaves, within one rounding step per level.
    let leaves: std::collections::HashMap<[u32; 3], [f32; 4]> =
        levels[leaf_level].iter().map(|&(cell, node)| (cell, octree.albedo(node))).collect();
    for (level, nodes) in levels.iter().enumerate().take(leaf_level) {
        let shift = (leaf_level - level) as u32;
        let volume = f64::from(8u32.pow(shift));
        let tolerance = (leaf_level - level) as f64 * 0.5 / 255.0 + 1e-6;
        for &(cell, node) in nodes {
            let mut expected = [0.0f64; 4];
            for (leaf, value) in &leaves {
                if leaf.map(|c| c >> shift) == cell {
                    for c in 0..4 {
                        expected[c] += f64::from(value[c]) / volume;
                    }
                }
            }
            let value = octree.albedo(node);
            for c in 0..4 {
                assert!(
                    (f64::from(value[c]) - expected[c]).abs() <= tolerance,
                    "level {level} cell {cell:?} channel {c}: {} vs {}",
                    value[c],
                    expected[c]
                );
            }
        }
    }
    println!(
        "fragments {}, tiles {}, nodes per level {:?}",
        report.fragment_count,
        report.tile_capacity,
        octree.level_sizes()
    );
}

/// Bit i of each coordinate at bits 3i, 3i + 1, 3i + 2: x, y, z.
fn morton(cell: [u32; 3]) -> u64 {
    (0..10).map(|bit| (0..3).map(|axis| u64::from(cell[axis] >> bit & 1) << (3 * bit + axis)).sum::<u64>()).sum()
}

#[test]
fn nodes_lie_in_morton_order_so_every_build_is_the_same() {
    // Enough nodes a level for many workgroups of the flag and allocate passes, which run in
    // any order: the tiles must still follow the nodes' order.
    let ctx = context();
    let mut rng = Rng::new(808);
    let n = 64;
    let triangles: Vec<[Vec3; 3]> = (0..400)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-6.0, 6.0), a + rng.point(-6.0, 6.0)]
        })
        .collect();
    let scene = coloured_scene(&triangles);
    let grid = unit_grid(n);
    let first = build(&ctx, &scene, grid, OctreeCapacities::default());
    let octree = &first.octree;

    // Where each occupied cell's node must be if the root's tile is in octant order and every
    // level's flagged nodes take their tiles in Morton order of their cells.
    let reference = reference::voxelize(&grid.grid_triangles(&scene), n, VoxelMode::Conservative);
    let occupied = reference::octree_levels(&reference);
    let mut expected = vec![([0u32; 3], 0usize)];
    let (mut level_first, mut level_count) = (0usize, 1usize);
    let mut expected_levels = vec![expected.clone()];
    for parents in occupied.iter().take(octree.leaf_level as usize) {
        let mut ordered: Vec<[u32; 3]> = parents.iter().copied().collect();
        ordered.sort_by_key(|&cell| morton(cell));
        let next_first = level_first + level_count;
        expected = occupied[expected_levels.len()]
            .iter()
            .map(|&cell| {
                let parent = cell.map(|c| c / 2);
                let rank = ordered.binary_search_by_key(&morton(parent), |&p| morton(p)).expect("parent occupied");
                let octant = (cell[0] & 1) | (cell[1] & 1) << 1 | (cell[2] & 1) << 2;
                (cell, next_first + 8 * rank + octant as usize)
            })
            .collect();
        expected.sort();
        expected_levels.push(expected.clone());
        (level_first, level_count) = (next_first, 8 * ordered.len());
    }
    let mut workgroups = 0;
    for (level, (mut actual, expected)) in octree.occupied_nodes().into_iter().zip(&expected_levels).enumerate() {
        actual.sort();
        assert_eq!(&actual, expected, "level {level}: (cell, node) of every occupied cell");
        let nodes = octree.state.levels[level].node_count;
        assert_eq!(nodes as usize, if level == 0 { 1 } else { 8 * occupied[level - 1].len() }, "level {level}");
        workgroups = workgroups.max(nodes.div_ceil(voxgi::gpu_constants::OCTREE_WORKGROUP_SIZE));
    }
    assert!(workgroups >= 16, "a level spans {workgroups} workgroups");

    let second = build(&ctx, &scene, grid, OctreeCapacities::default());
    assert_eq!(second.octree.nodes, octree.nodes, "child words of a second build");
    assert_eq!(second.octree.values, octree.values, "node values of a second build");
}

#[test]
fn all_voxelizer_paths_build_the_same_octree() {
    let ctx = context();
    let mut rng = Rng::new(4242);
    let n = 64;
    let triangles: Vec<[Vec3; 3]> = (0..300)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-20.0, 20.0), a + rng.point(-20.0, 20.0)]
        })
        .collect();
    let scene = coloured_scene(&triangles);
    let grid = unit_grid(n);
    let build_on = |path| {
        let report = run_octree(ctx.gpu(), &scene, &OctreeRun { path, ..OctreeRun::new(grid) }).expect("octree build");
        assert_no_validation_errors(&ctx);
        report
    };
    // The voxelizers list their fragments in other orders; the nodes lie in Morton order
    // whatever that order, so cells, values and the child words themselves must agree.
    let cells = |octree: &OctreeData| -> Vec<std::collections::BTreeMap<[u32; 3], [u32; 4]>> {
        octree
            .occupied_nodes()
            .iter()
            .map(|level| level.iter().map(|&(cell, node)| (cell, octree.values[node])).collect())
            .collect()
    };
    let rasterised = build_on(VoxelPath::GeometryShader);
    for path in [VoxelPath::Compute, VoxelPath::Hybrid { split_side: 4, shared_side: 1 }] {
        let other = build_on(path);
        assert_eq!(rasterised.fragment_count, other.fragment_count, "{path:?}: one fragment per voxel and triangle");
        assert_eq!(cells(&rasterised.octree), cells(&other.octree), "{path:?}: every level's cells and values");
        assert_eq!(rasterised.octree.nodes, other.octree.nodes, "{path:?}: the child words");
        assert_same_cells(&other.octree, &scene, &grid);
    }
}

#[test]
fn empty_scene_gives_an_empty_valid_octree() {
    let ctx = context();
    let a = Vec3::new(3.0, 3.0, 3.0);
    // Only degenerate triangles: no fragments at all.
    let scene = Scene::from_triangles("empty", &[[a, a, a], [a, a + Vec3::X, a + 2.0 * Vec3::X]], Material::default());
    let report = build(&ctx, &scene, unit_grid(16), OctreeCapacities::default());
    assert_eq!(report.fragment_count, 0);
    assert_eq!(report.octree.state.levels[0].node_count, 1, "the root exists");
    assert_eq!(report.octree.nodes[0], 0, "the root has no children");
    assert!(report.octree.level_sizes()[1..].iter().all(|&count| count == 0));
    assert_eq!(report.octree.state.fragment_dispatch.x, 0, "no workgroup is dispatched for no fragments");
    assert!(report.octree.occupied_nodes().iter().all(Vec::is_empty));
}

#[test]
fn single_triangle_builds_the_reference_octree() {
    let ctx = context();
    let scene = coloured_scene(&[[Vec3::new(2.2, 3.1, 4.7), Vec3::new(13.5, 5.2, 9.9), Vec3::new(6.1, 14.3, 2.8)]]);
    let grid = unit_grid(16);
    let report = build(&ctx, &scene, grid, OctreeCapacities::default());
    assert_same_cells(&report.octree, &scene, &grid);
}

#[test]
fn solid_subtrees_are_fully_opaque() {
    let ctx = context();
    // Planes through the middle of every voxel layer z = 8..16 over x, y in [8, 16]: an 8^3
    // block of occupied voxels, i.e. one complete level-1 subtree of a 16^3 grid.
    let mut triangles = Vec::new();
    for z in 8..16 {
        let z = z as f32 + 0.5;
        let (a, b, c, d) =
            (Vec3::new(8.2, 8.2, z), Vec3::new(15.8, 8.2, z), Vec3::new(15.8, 15.8, z), Vec3::new(8.2, 15.8, z));
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    }
    let scene = coloured_scene(&triangles);
    let grid = unit_grid(16);
    let report = build(&ctx, &scene, grid, OctreeCapacities::default());
    assert_same_cells(&report.octree, &scene, &grid);
    let levels = report.octree.occupied_nodes();
    let (cell, node) = levels[1][0];
    assert_eq!((levels[1].len(), cell), (1, [1, 1, 1]));
    assert_eq!(report.octree.albedo(node)[3], 1.0, "a solid subtree is opaque");
    assert_eq!(report.octree.values[node][3], 512, "all 8^3 leaves below are occupied");
}

/// `count` small triangles inside voxel `cell` of a unit grid, none within 0.2 of its faces,
/// so that each gives that voxel alone one fragment.
fn triangles_in_voxel(cell: Vec3, count: usize, rng: &mut Rng) -> Vec<[Vec3; 3]> {
    (0..count).map(|_| std::array::from_fn(|_| cell + rng.point(0.2, 0.8))).collect()
}

#[test]
fn crowded_leaves_keep_exact_means() {
    let ctx = context();
    let mut rng = Rng::new(4242);
    // Leaves at and around the packed count's limit, one far beyond it: one white leaf that
    // stops one short (every sum near the top of its field), and leaves in the three colours
    // (albedo and emission alike) that fill it exactly and by more than twice over.
    let limit = LEAF_COUNT_LIMIT as usize;
    let coloured_leaves = [(Vec3::splat(5.0), limit), (Vec3::new(1.0, 6.0, 3.0), 2 * limit + 77)];
    let coloured: Vec<[Vec3; 3]> =
        coloured_leaves.iter().flat_map(|&(cell, count)| triangles_in_voxel(cell, count, &mut rng)).collect();
    let material = |c: Vec3| Material { base_color: c.extend(1.0), emissive: c, ..Default::default() };
    let mut materials: Vec<Material> = COLOURS.iter().map(|c| material(Vec3::from(*c))).collect();
    materials.push(material(Vec3::ONE));
    // A normal per material too: +x, +y, +z, and -z for white.
    let normals = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::NEG_Z];
    let primitive = |triangles: Vec<[Vec3; 3]>, material: usize| {
        let normal = normals[material].to_array();
        let vertices: Vec<Vertex> =
            triangles.iter().flatten().map(|p| Vertex { position: p.to_array(), normal, uv: [0.0; 2] }).collect();
        Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material }
    };
    let mut primitives: Vec<Primitive> =
        (0..3).map(|m| primitive(coloured.iter().skip(m).step_by(3).copied().collect(), m)).collect();
    primitives.push(primitive(triangles_in_voxel(Vec3::splat(2.0), limit - 1, &mut rng), 3));
    let scene = Scene::from_primitives("crowded", primitives, materials);
    let grid = unit_grid(8);
    let report = build(&ctx, &scene, grid, OctreeCapacities::default());
    assert_eq!(report.fragment_count as usize, coloured.len() + limit - 1);
    assert_eq!((report.stats.count_saturated, report.stats.cas_exhausted), (0, 0), "no contribution dropped");
    assert_eq!(report.octree.state.crowded_leaves, 1, "the one leaf beyond its packed count");
    assert_same_cells(&report.octree, &scene, &grid);
    let triangles = coloured_triangles(&scene, &grid);
    let means = reference::colour_means(&triangles, 8, VoxelMode::Conservative);
    // Normals are stored as n * 0.5 + 0.5: their means are those of that "colour".
    let encoded_normals = scene.meshes[0]
        .primitives
        .iter()
        .flat_map(|p| std::iter::repeat_n((normals[p.material] * 0.5 + 0.5).to_array(), p.indices.len() / 3));
    let normal_triangles: Vec<_> = triangles.iter().map(|(t, _)| *t).zip(encoded_normals).collect();
    let normal_means = reference::colour_means(&normal_triangles, 8, VoxelMode::Conservative);
    let octree = &report.octree;
    let leaves = &octree.occupied_nodes()[octree.leaf_level as usize];
    for cell in [[2, 2, 2], [5, 5, 5], [1, 6, 3]] {
        let &(_, node) = leaves.iter().find(|(c, _)| *c == cell).expect("occupied leaf");
        let (colour, normal) = (means[&cell].0, normal_means[&cell].0);
        let values = [("albedo", octree.albedo(node), colour), ("emission", octree.emission(node), colour)];
        for (what, value, mean) in values.into_iter().chain([("normal", octree.normal(node), normal)]) {
            for c in 0..3 {
                let error = (f64::from(value[c]) - mean[c]).abs();
                assert!(error <= 0.5 / 255.0 + 1e-6, "{what} of leaf {cell:?}: {value:?} vs {mean:?}");
            }
        }
    }
    assert_eq!(means[&[1, 6, 3]].1 as usize, 2 * limit + 77);
}

#[test]
fn too_small_capacities_are_detected_and_grown() {
    let ctx = context();
    let mut rng = Rng::new(5);
    let triangles: Vec<[Vec3; 3]> = (0..60)
        .map(|_| {
            let a = rng.point(2.0, 30.0);
            [a, a + rng.point(-3.0, 3.0), a + rng.point(-3.0, 3.0)]
        })
        .collect();
    let scene = coloured_scene(&triangles);
    let grid = unit_grid(32);
    let roomy = build(
        &ctx,
        &scene,
        grid,
        OctreeCapacities { fragments: Some(1 << 16), tiles: Some(1 << 14), leaves: Some(1 << 17) },
    );
    let tight = build(&ctx, &scene, grid, OctreeCapacities { fragments: Some(7), tiles: Some(3), leaves: Some(5) });
    assert_eq!(roomy.regrowths, 0);
    assert!(tight.regrowths >= 2, "the fragment list and the node pool both had to grow");
    assert_eq!(tight.fragment_capacity, roomy.fragment_count, "grown to exactly what the GPU counted");
    assert_eq!(occupied_sets(&tight.octree), occupied_sets(&roomy.octree));
    assert_eq!(tight.octree.values.len(), roomy.octree.values.len());
}

#[test]
fn deepest_level_the_fragment_positions_allow() {
    let ctx = context();
    // 1024^3: ten levels below the root, the most that 10-bit fragment positions address.
    let scene = coloured_scene(&[[
        Vec3::new(900.3, 800.7, 700.1),
        Vec3::new(1010.2, 850.4, 710.9),
        Vec3::new(950.5, 1000.6, 760.2),
    ]]);
    let grid = unit_grid(1024);
    let report = build(&ctx, &scene, grid, OctreeCapacities::default());
    let octree = &report.octree;
    assert_eq!(octree.leaf_level, 10);
    // At coordinates near 1000, one f32 step is 6e-5 voxel, so ties widen accordingly.
    let f32_tie = 1024.0 * f64::from(f32::EPSILON) * 16.0;
    let triangles = grid.grid_triangles(&scene);
    let reference = reference::voxelize(&triangles, 1024, VoxelMode::Conservative);
    let expected = reference::octree_levels(&reference);
    let levels = occupied_sets(octree);
    for voxel in levels[10].symmetric_difference(&expected[10]) {
        let margin = reference::voxel_margin(&triangles, *voxel, VoxelMode::Conservative);
        assert!(margin.abs() <= f32_tie, "leaf {voxel:?} differs with margin {margin}");
    }
    assert!(levels[10].len() > 1000);
    // Every interior level holds exactly the ancestors of the leaves.
    for level in 0..10 {
        let parents: BTreeSet<[u32; 3]> = levels[10].iter().map(|v| v.map(|c| c >> (10 - level))).collect();
        assert_eq!(levels[level], parents, "level {level}");
    }
    let too_deep = run_octree(ctx.gpu(), &scene, &OctreeRun::new(unit_grid(2048)));
    let message = too_deep.err().expect("2048 needs 11-bit positions").to_string();
    assert!(message.contains("2048") && message.contains("limit"), "{message}");
}
