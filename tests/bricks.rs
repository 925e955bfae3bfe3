//! The brick pool against a CPU filter of the GPU octree's node values: every sample of every
//! brick, hardware-trilinear lookups inside bricks, and continuity across shared brick faces;
//! and the radiance bricks against a CPU filter of the GPU's filtered radiance, and the level
//! above the leaves against a CPU filter of the leaves shaped by their lit-side lobes. The CPU
//! filters of what cones trace (directional opacity, radiance) take a cell outside the grid as
//! the nearest inside it, across every axis but the one a directional value composites along;
//! the averaged attributes take it as empty. Both scenes touch the grid's boundary.

mod common;

use std::collections::HashMap;

use common::*;
use glam::Vec3;
use voxgi::gpu_constants::LOBE_FACE;
use voxgi::passes::bricks::BrickAttribute;
use voxgi::passes::octree::OctreeData;
use voxgi::passes::sampling::VoxelSampler;
use voxgi::runner::{OctreeReport, OctreeRun, run_octree};
use voxgi::scene::{Material, Primitive, Scene, Vertex};

/// Sample tolerance: one 8-bit rounding of the stored sample.
const SAMPLE_TOLERANCE: f32 = 0.5 / 255.0 + 1e-6;
/// Filtered lookups add the sampler's own fixed-point weights (8 fractional bits on lavapipe).
const FILTER_TOLERANCE: f32 = 2.0 / 255.0;

fn scene() -> Scene {
    let mut rng = Rng::new(4711);
    let colours = [[0.9, 0.3, 0.1], [0.2, 0.7, 0.9]];
    // The second material also glows, so the pool gets emission bricks.
    let materials = colours
        .iter()
        .enumerate()
        .map(|(i, c)| Material {
            base_color: Vec3::from(*c).extend(1.0),
            emissive: Vec3::new(0.0, 2.0, 4.0) * i as f32,
            ..Default::default()
        })
        .collect();
    let primitives = (0..2)
        .map(|m| {
            let vertices: Vec<Vertex> = (0..80)
                .flat_map(|_| {
                    let a = rng.point(1.0, 31.0);
                    [a, a + rng.point(-6.0, 6.0), a + rng.point(-6.0, 6.0)]
                })
                .map(|p| Vertex { position: p.to_array(), normal: [0.0, 0.0, 1.0], uv: [0.0; 2] })
                .collect();
            Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material: m }
        })
        .collect();
    Scene::from_primitives("bricks", primitives, materials)
}

/// One attribute of every occupied cell, per level.
fn cell_values(octree: &OctreeData, attribute: BrickAttribute) -> Vec<HashMap<[u32; 3], [f32; 4]>> {
    let value = |node: usize| match attribute {
        BrickAttribute::Albedo => octree.albedo(node),
        BrickAttribute::Normal => octree.normal(node),
        BrickAttribute::Emission => octree.emission(node),
    };
    octree
        .occupied_nodes()
        .into_iter()
        .map(|level| level.into_iter().map(|(cell, node)| (cell, value(node))).collect())
        .collect()
}

/// The cell of a level `cells` wide that a brick's filter reads for `cell`: outside the grid,
/// the nearest cell inside it across every axis but `keep` (the axis a directional value
/// composites along; `None` where values are averaged), along which the outside stays empty.
fn filtered_cell(cell: [i64; 3], cells: i64, keep: Option<usize>) -> Option<[u32; 3]> {
    let mut inside = cell;
    for axis in (0..3).filter(|&a| Some(a) != keep) {
        inside[axis] = inside[axis].clamp(0, cells - 1);
    }
    inside.iter().all(|c| (0..cells).contains(c)).then(|| inside.map(|c| c as u32))
}

/// The axis face `face` of `faces` composites its children along, `None` where it averages them.
fn filtered_axis(face: usize, faces: usize) -> Option<usize> {
    (faces != 1 && face != LOBE_FACE as usize).then_some(face / 2)
}

/// The 8 cells of level `level + 1` that meet at lattice corner `q` (cells outside the grid are
/// empty to the averaged attributes).
fn corner_cells(values: &[HashMap<[u32; 3], [f32; 4]>], level: usize, q: [i64; 3]) -> Vec<[f32; 4]> {
    (0..8)
        .filter_map(|j| {
            let cell = [q[0] - 1 + (j & 1), q[1] - 1 + (j >> 1 & 1), q[2] - 1 + (j >> 2 & 1)];
            if cell.iter().any(|&c| c < 0) {
                return None;
            }
            values[level + 1].get(&cell.map(|c| c as u32)).copied()
        })
        .collect()
}

/// The lattice value at corner `q` of level `level + 1`'s cells: the mean of the 8 cells there.
fn corner_value(values: &[HashMap<[u32; 3], [f32; 4]>], level: usize, q: [i64; 3]) -> [f32; 4] {
    let mut sum = [0.0f32; 4];
    for v in corner_cells(values, level, q) {
        for c in 0..4 {
            sum[c] += v[c] / 8.0;
        }
    }
    sum
}

fn build(ctx: &voxgi::vk::Context) -> OctreeReport {
    run_octree(ctx.gpu(), &scene(), &OctreeRun::new(unit_grid(32))).expect("octree")
}

#[test]
fn every_brick_sample_is_the_mean_of_the_cells_meeting_there() {
    let ctx = context();
    let report = build(&ctx);
    let octree = &report.octree;
    for attribute in [BrickAttribute::Albedo, BrickAttribute::Emission] {
        check_mean_bricks(&report, attribute);
    }
    // Normals: the opacity-weighted mean direction of the 8 cells, with the albedo's opacity.
    let normals = cell_values(octree, BrickAttribute::Normal);
    let albedo = cell_values(octree, BrickAttribute::Albedo);
    let bricks = report.bricks().download(BrickAttribute::Normal).expect("brick readback");
    let mut checked = 0;
    for (level, cells) in albedo.iter().enumerate().take(octree.leaf_level as usize) {
        for (&cell, _) in cells.iter() {
            let node = octree.occupied_nodes()[level].iter().find(|(c, _)| *c == cell).expect("node").1;
            for s in 0..27u32 {
                let offset = [s % 3, s / 3 % 3, s / 9];
                let q = [0, 1, 2].map(|a| i64::from(cell[a] * 2 + offset[a]));
                let weights: Vec<f32> = corner_cells(&albedo, level, q).iter().map(|v| v[3]).collect();
                let directions = corner_cells(&normals, level, q);
                let mut sum = Vec3::ZERO;
                for (d, w) in directions.iter().zip(&weights) {
                    sum += (Vec3::new(d[0], d[1], d[2]) * 2.0 - 1.0) * *w;
                }
                let actual = bricks.sample(node as u32, offset);
                let opacity: f32 = weights.iter().sum::<f32>() / 8.0;
                assert!((actual[3] - opacity).abs() <= SAMPLE_TOLERANCE, "normal brick opacity");
                if sum.length() > 0.1 {
                    let expected = sum.normalize() * 0.5 + 0.5;
                    let got = Vec3::new(actual[0], actual[1], actual[2]);
                    assert!(
                        (got - expected).abs().max_element() <= 2.0 / 255.0,
                        "normal at {cell:?} {offset:?}: {got} vs {expected}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 1000, "normal samples checked: {checked}");
    assert_no_validation_errors(&ctx);
}

/// Every node that has a brick (each allocated node above the leaf level, occupied or not):
/// (node, cell, level).
fn brick_nodes(octree: &OctreeData) -> Vec<(usize, [u32; 3], usize)> {
    let mut nodes = Vec::new();
    let mut stack = vec![(0usize, [0u32; 3], 0usize)];
    while let Some((node, cell, level)) = stack.pop() {
        if level == octree.leaf_level as usize {
            continue;
        }
        nodes.push((node, cell, level));
        let child = octree.nodes[node] as usize;
        if child != 0 {
            for octant in 0..8u32 {
                let sub =
                    [cell[0] * 2 + (octant & 1), cell[1] * 2 + (octant >> 1 & 1), cell[2] * 2 + (octant >> 2 & 1)];
                stack.push((child + octant as usize, sub, level + 1));
            }
        }
    }
    nodes
}

fn check_mean_bricks(report: &OctreeReport, attribute: BrickAttribute) {
    let octree = &report.octree;
    let values = cell_values(octree, attribute);
    let bricks = report.bricks().download(attribute).expect("brick readback");
    let mut checked = 0;
    for (node, cell, level) in brick_nodes(octree) {
        for s in 0..27u32 {
            let offset = [s % 3, s / 3 % 3, s / 9];
            let q = [0, 1, 2].map(|a| i64::from(cell[a] * 2 + offset[a]));
            let expected = corner_value(&values, level, q);
            let actual = bricks.sample(node as u32, offset);
            for c in 0..4 {
                assert!(
                    (actual[c] - expected[c]).abs() <= SAMPLE_TOLERANCE,
                    "level {level} cell {cell:?} sample {offset:?}: {actual:?} vs {expected:?}"
                );
            }
            checked += 1;
        }
    }
    println!("{attribute:?}: {checked} brick samples checked over {} bricks", report.bricks().bricks);
    assert_eq!(checked, 27 * report.bricks().bricks as usize, "every brick was checked");
}

/// Opacity along `axis` of two children composited front to back (either order: a + (1 - a) b
/// is symmetric) and averaged over the four pairs, octant order x | y << 1 | z << 2.
fn composite_along(children: [f32; 8], axis: usize) -> f32 {
    let bit = 1 << axis;
    (0..8).filter(|c| c & bit == 0).map(|c| children[c] + (1.0 - children[c]) * children[c | bit]).sum::<f32>() / 4.0
}

/// Directional opacity along x, y, z of every cell of each level, from the occupied leaves
/// alone: a leaf is opaque along every axis, a parent composites its children, and each level
/// is kept in 8 bits as the build keeps it.
fn axis_opacity(octree: &OctreeData) -> Vec<HashMap<[u32; 3], [f32; 3]>> {
    let leaf_level = octree.leaf_level as usize;
    let mut levels = vec![HashMap::new(); leaf_level + 1];
    levels[leaf_level] = octree.occupied_nodes()[leaf_level].iter().map(|&(cell, _)| (cell, [1.0; 3])).collect();
    for level in (0..leaf_level).rev() {
        let parents: std::collections::HashSet<[u32; 3]> =
            levels[level + 1].keys().map(|cell: &[u32; 3]| cell.map(|c| c / 2)).collect();
        for parent in parents {
            let children: [[f32; 3]; 8] = std::array::from_fn(|j| {
                let j = j as u32;
                let cell = [parent[0] * 2 + (j & 1), parent[1] * 2 + (j >> 1 & 1), parent[2] * 2 + (j >> 2)];
                levels[level + 1].get(&cell).copied().unwrap_or([0.0; 3])
            });
            let opacity =
                std::array::from_fn(|axis| (composite_along(children.map(|c| c[axis]), axis) * 255.0).round() / 255.0);
            levels[level].insert(parent, opacity);
        }
    }
    levels
}

#[test]
fn opacity_bricks_composite_the_cells_meeting_at_each_sample_along_each_axis() {
    // Upstream levels' 8-bit roundings may break ties the other way than the CPU's; each child's
    // difference reaches its parent at most a quarter as large, so they stay below 1/255.
    const OPACITY_TOLERANCE: f32 = SAMPLE_TOLERANCE + 1.0 / 255.0;
    let ctx = context();
    let report = build(&ctx);
    let octree = &report.octree;
    let opacity = axis_opacity(octree);
    let bricks = report.bricks().download_opacity().expect("opacity brick readback");
    let (mut checked, mut anisotropic) = (0usize, 0usize);
    for (node, cell, level) in brick_nodes(octree) {
        for s in 0..27u32 {
            let offset = [s % 3, s / 3 % 3, s / 9];
            let expected: [f32; 3] = std::array::from_fn(|axis| {
                let children: [f32; 8] = std::array::from_fn(|j| {
                    let j = j as u32;
                    let corner = [j & 1, j >> 1 & 1, j >> 2];
                    let at = [0, 1, 2].map(|a| i64::from(cell[a] * 2 + offset[a] + corner[a]) - 1);
                    filtered_cell(at, 1 << (level + 1), Some(axis))
                        .and_then(|inside| opacity[level + 1].get(&inside))
                        .map_or(0.0, |o| o[axis])
                });
                composite_along(children, axis)
            });
            let actual = bricks.sample(node as u32, offset);
            for axis in 0..3 {
                assert!(
                    (actual[axis] - expected[axis]).abs() <= OPACITY_TOLERANCE,
                    "level {level} cell {cell:?} sample {offset:?} axis {axis}: {actual:?} vs {expected:?}"
                );
            }
            checked += 1;
            let spread = expected.iter().fold(0f32, |m, &v| m.max(v)) - expected.iter().fold(1f32, |m, &v| m.min(v));
            anisotropic += usize::from(spread > 0.1);
        }
    }
    assert_eq!(checked, 27 * report.bricks().bricks as usize, "every brick was checked");
    // The axes must differ somewhere, or swapping them would pass.
    assert!(anisotropic > 100, "samples whose axes differ by over 0.1: {anisotropic} of {checked}");
    println!("{checked} opacity samples checked, {anisotropic} anisotropic");
    assert_no_validation_errors(&ctx);
}

#[test]
fn filtered_lookups_are_trilinear_and_continuous_across_brick_faces() {
    let ctx = context();
    let report = build(&ctx);
    let values = cell_values(&report.octree, BrickAttribute::Albedo);
    let mut rng = Rng::new(12);
    let mut probes = Vec::new();
    let mut expected = Vec::new();
    for level in [1u32, 2, 3, 4] {
        let cell_size = 32.0 / (1 << level) as f32;
        for _ in 0..300 {
            let p = rng.point(0.0, 32.0);
            // CPU trilinear over the level's corner lattice (spacing half a cell).
            let h = cell_size / 2.0;
            let g = p / h;
            let base = g.floor();
            let f = g - base;
            let mut value = [0.0f32; 4];
            for j in 0..8 {
                let corner = [base.x as i64 + (j & 1), base.y as i64 + (j >> 1 & 1), base.z as i64 + (j >> 2 & 1)];
                let w = (if j & 1 == 1 { f.x } else { 1.0 - f.x })
                    * (if j >> 1 & 1 == 1 { f.y } else { 1.0 - f.y })
                    * (if j >> 2 & 1 == 1 { f.z } else { 1.0 - f.z });
                let v = corner_value(&values, level as usize, corner);
                for c in 0..4 {
                    value[c] += w * v[c];
                }
            }
            // Only where the level's node exists: elsewhere the octree is empty by definition.
            let cell = [p.x, p.y, p.z].map(|c| (c / cell_size) as u32);
            if values[level as usize].contains_key(&cell) || value[3] == 0.0 {
                probes.push([p.x, p.y, p.z, level as f32]);
                expected.push(value);
            }
        }
    }
    let results = report.brick_builder().sampler(report.gpu_octree(), report.bricks()).sample(&probes).expect("probe");
    for ((probe, got), want) in probes.iter().zip(&results).zip(&expected) {
        for c in 0..4 {
            assert!((got[c] - want[c]).abs() <= FILTER_TOLERANCE, "probe {probe:?}: {got:?} vs {want:?}");
        }
    }

    // Across every face between two occupied cells: the two bricks meet with the same values.
    let mut pairs = Vec::new();
    for level in [2u32, 3, 4] {
        let cell_size = 32.0 / (1 << level) as f32;
        for (&cell, _) in values[level as usize].iter().take(200) {
            for axis in 0..3 {
                let mut neighbour = cell;
                neighbour[axis] += 1;
                if !values[level as usize].contains_key(&neighbour) {
                    continue;
                }
                let mut p = Vec3::new(rng.unit(), rng.unit(), rng.unit())
                    + Vec3::new(cell[0] as f32, cell[1] as f32, cell[2] as f32);
                p[axis] = (cell[axis] + 1) as f32;
                let p = p * cell_size;
                let epsilon = 1e-3;
                let mut below = p;
                below[axis] -= epsilon;
                let mut above = p;
                above[axis] += epsilon;
                pairs.push([below.x, below.y, below.z, level as f32]);
                pairs.push([above.x, above.y, above.z, level as f32]);
            }
        }
    }
    assert!(pairs.len() > 100, "the scene must have shared faces");
    let sides = report.brick_builder().sampler(report.gpu_octree(), report.bricks()).sample(&pairs).expect("probe");
    for (pair, values) in pairs.chunks(2).zip(sides.chunks(2)) {
        for c in 0..4 {
            assert!((values[0][c] - values[1][c]).abs() <= FILTER_TOLERANCE, "seam at {pair:?}: {values:?}");
        }
    }
    println!("{} filtered lookups and {} face crossings checked", probes.len(), pairs.len() / 2);
    assert_no_validation_errors(&ctx);
}

/// Every node the octree allocated, per level: cell -> node (leaf words mark occupancy, not
/// children, so the walk stops at the leaves).
fn allocated_nodes(octree: &OctreeData) -> Vec<HashMap<[u32; 3], usize>> {
    let mut levels = vec![HashMap::new(); octree.leaf_level as usize + 1];
    let mut stack = vec![(0usize, [0u32; 3], 0usize)];
    while let Some((node, cell, level)) = stack.pop() {
        levels[level].insert(cell, node);
        let child = octree.nodes[node] as usize;
        if level < octree.leaf_level as usize && child != 0 {
            for octant in 0..8u32 {
                let sub =
                    [cell[0] * 2 + (octant & 1), cell[1] * 2 + (octant >> 1 & 1), cell[2] * 2 + (octant >> 2 & 1)];
                stack.push((child + octant as usize, sub, level + 1));
            }
        }
    }
    levels
}

/// The radiance filter's rule (radiance_types.glsl `filter_children`), in f32: the mean of the
/// 8 children (isotropic values and the lobe face), or per face the mean of the 4 child pairs
/// along the face's axis composited front to back.
fn filter_children(children: &[[f32; 4]; 8], face: usize, faces: usize) -> [f32; 4] {
    let mut sum = [0f32; 4];
    if faces == 1 || face == LOBE_FACE as usize {
        for child in children {
            (0..4).for_each(|c| sum[c] += child[c]);
        }
        return sum.map(|v| v / 8.0);
    }
    let bit = 1 << (face / 2);
    for low in (0..8).filter(|c| c & bit == 0) {
        let (a, b) = (children[low], children[low | bit]);
        let (front, back) = if face % 2 == 0 { (a, b) } else { (b, a) };
        (0..4).for_each(|c| sum[c] += front[c] + (1.0 - front[3]) * back[c]);
    }
    sum.map(|v| v / 4.0)
}

/// The spacing of R11G11B10F's blue channel below its least normal value 2^-14 (5 mantissa
/// bits), which bounds the absolute error of every channel there.
const DENORMAL_STEP: f32 = 1.0 / (1 << 19) as f32;

/// A channel of R11G11B10F: an unsigned float with 5 exponent bits (bias 15) and
/// `mantissa_bits` (6 for red and green, 5 for blue).
fn small_float(bits: u32, mantissa_bits: u32) -> f32 {
    let mantissa = (bits & ((1 << mantissa_bits) - 1)) as f32 / (1u32 << mantissa_bits) as f32;
    match bits >> mantissa_bits {
        0 => mantissa * 2f32.powi(-14),
        31 => f32::NAN,
        exponent => (1.0 + mantissa) * 2f32.powi(exponent as i32 - 15),
    }
}

/// The premultiplied colour of a B10G11R11_UFLOAT_PACK32 texel, and 1 for its opacity (the
/// format holds none).
fn packed_colour(texel: u32) -> [f32; 4] {
    [small_float(texel & 0x7ff, 6), small_float(texel >> 11 & 0x7ff, 6), small_float(texel >> 22, 5), 1.0]
}

fn check_radiance_bricks(anisotropic: bool, packed_radiance: bool) {
    use common::gi::render;
    use voxgi::gi::{RenderSettings, VoxelSettings, VoxelStructure};
    use voxgi::gpu_constants::{BRICK_POOL_WIDTH, BRICK_SIZE, LOBED_FACES};
    use voxgi::passes::bricks::brick_origin;
    use voxgi::passes::radiance::RadianceStorage;
    use voxgi::scene::{Camera, cornell};

    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let voxels = VoxelSettings { resolution: 32, keep_build_scratch: true, ..Default::default() };
    let settings = RenderSettings {
        width: 32,
        height: 32,
        shadow_map_size: 64,
        anisotropic,
        packed_radiance,
        ..Default::default()
    };
    let frame = render(&ctx, &scene, &voxels, &camera, &settings);
    let voxel_scene = &frame.report.voxel_scene;
    let VoxelStructure::Octree { octree, bricks, .. } = &voxel_scene.structure else { panic!("an octree scene") };
    let Some(RadianceStorage::Octree(radiance)) = frame.report.lighting.radiance() else { panic!("octree radiance") };
    let octree = octree.download().expect("octree readback");
    let faces = radiance.faces as usize;
    // The default keeps lit-side lobes with anisotropic radiance, as a seventh face, where the
    // bricks are not packed.
    let lobed = anisotropic && !packed_radiance;
    assert_eq!(
        faces,
        if lobed {
            LOBED_FACES as usize
        } else if anisotropic {
            6
        } else {
            1
        }
    );
    let leaf_radiance: Vec<[f32; 4]> = radiance.leaf_radiance.download().expect("leaf radiance");
    let interior_radiance: Vec<[f32; 4]> = radiance.interior_radiance.download().expect("interior radiance");
    assert_eq!(radiance.packed, packed_radiance);
    assert_eq!(radiance.lit_side_lobes(), lobed);
    let leaf_lobes: Vec<[f32; 4]> = radiance.leaf_lobes.download().expect("leaf lobes");
    // Each texel as (premultiplied colour, opacity): RGBA16F, or the packed colour.
    let texels: Vec<[f32; 4]> = if packed_radiance {
        let words: Vec<u32> = radiance.bricks.download().expect("radiance bricks");
        words.into_iter().map(packed_colour).collect()
    } else {
        let halves: Vec<[u16; 4]> = radiance.bricks.download().expect("radiance bricks");
        halves.into_iter().map(|texel| texel.map(|h| half::f16::from_bits(h).to_f32())).collect()
    };
    // Packed colour is premultiplied by the opacity bricks' 8-bit value along the face's axis.
    let opacity_bricks: Vec<[u8; 4]> = bricks.opacity.download().expect("opacity bricks");
    let opacity_extent = bricks.opacity.extent;
    let extent = radiance.bricks.extent;
    let leaf_level = octree.leaf_level as usize;
    let first_leaf = octree.state.levels[leaf_level].first_node as usize;
    let levels = allocated_nodes(&octree);
    // A leaf as the lobe face holds it: its lobe, and the mean of its radiance's channels.
    let leaf_value = |node: usize, face: usize| -> [f32; 4] {
        let value = leaf_radiance[node - first_leaf];
        if face == LOBE_FACE as usize {
            let lobe = leaf_lobes[node - first_leaf];
            return [lobe[0], lobe[1], lobe[2], (value[0] + value[1] + value[2]) / 3.0];
        }
        value
    };
    // What the brick pass reads for a cell: the stored radiance of its node, 0 where none.
    let value = |level: usize, cell: [i64; 3], face: usize| -> [f32; 4] {
        let Some(inside) = filtered_cell(cell, 1 << level, filtered_axis(face, faces)) else {
            return [0.0; 4];
        };
        match levels[level].get(&inside) {
            None => [0.0; 4],
            Some(&node) if level == leaf_level => leaf_value(node, face),
            Some(&node) => interior_radiance[node * faces + face.min(faces - 1)],
        }
    };
    if radiance.lit_side_lobes() {
        // The walls are flat and axis-aligned: most lit leaves hold one lit side, their lobe
        // along an axis at nearly the radiance's own size.
        let lit: Vec<usize> =
            (0..leaf_radiance.len()).filter(|&i| leaf_radiance[i][..3].iter().any(|&v| v > 0.0)).collect();
        let one_sided = lit
            .iter()
            .filter(|&&i| {
                let mean = leaf_radiance[i][..3].iter().sum::<f32>() / 3.0;
                leaf_lobes[i][..3].iter().any(|&v| v.abs() > 0.9 * mean)
            })
            .count();
        assert!(2 * one_sided > lit.len(), "{one_sided} of {} lit leaves hold a one-sided lobe", lit.len());
        // The mip of the level above the leaves: the six faces filter the leaves' radiance, the
        // lobe face their lobes.
        let above = leaf_level - 1;
        for (&cell, &node) in &levels[above] {
            for face in 0..faces {
                let children: [[f32; 4]; 8] = std::array::from_fn(|j| {
                    let j = j as u32;
                    let corner = [j & 1, j >> 1 & 1, j >> 2];
                    value(leaf_level, [0, 1, 2].map(|a| i64::from(cell[a] * 2 + corner[a])), face)
                });
                let expected = filter_children(&children, face, faces);
                let actual = interior_radiance[node * faces + face];
                for c in 0..4 {
                    assert!(
                        (actual[c] - expected[c]).abs() <= expected[c].abs() * 1e-5 + 1e-7,
                        "mip above the leaves, cell {cell:?} face {face}: {actual:?} vs {expected:?}"
                    );
                }
            }
        }
    }
    let (mut checked, mut lit) = (0usize, 0usize);
    for (level, nodes) in levels.iter().enumerate().take(leaf_level) {
        for (&cell, &node) in nodes {
            let origin = brick_origin(node as u32);
            for face in 0..faces {
                for s in 0..27u32 {
                    let offset = [s % 3, s / 3 % 3, s / 9];
                    let children: [[f32; 4]; 8] = std::array::from_fn(|j| {
                        let j = j as u32;
                        let corner = [j & 1, j >> 1 & 1, j >> 2];
                        value(level + 1, [0, 1, 2].map(|a| i64::from(cell[a] * 2 + offset[a] + corner[a]) - 1), face)
                    });
                    let mut expected = filter_children(&children, face, faces);
                    let [x, y, z] = [0, 1, 2].map(|a| origin[a] + offset[a]);
                    // Half floats round to 2^-11 of the value; R11G11B10F's blue to within one
                    // step of its 5-bit mantissa (2^-5), and below 2^-14 in steps of 2^-19.
                    let (tolerance, floor) = if packed_radiance {
                        let opacity =
                            opacity_bricks[(x + opacity_extent.width * (y + opacity_extent.height * z)) as usize];
                        let stored = f32::from(opacity[face / 2]) / 255.0;
                        let scale = if expected[3] > 0.0 { stored / expected[3] } else { 0.0 };
                        expected = [expected[0] * scale, expected[1] * scale, expected[2] * scale, 1.0];
                        (1.0 / 32.0, DENORMAL_STEP)
                    } else {
                        (1e-3, 1e-6)
                    };
                    let x = x + face as u32 * BRICK_POOL_WIDTH * BRICK_SIZE;
                    let actual = texels[(x + extent.width * (y + extent.height * z)) as usize];
                    for c in 0..4 {
                        assert!(
                            (actual[c] - expected[c]).abs() <= expected[c].abs() * tolerance + floor,
                            "level {level} cell {cell:?} face {face} sample {offset:?}: {actual:?} vs {expected:?}"
                        );
                    }
                    checked += 1;
                    lit += usize::from(expected[..3].iter().any(|&v| v > 0.0));
                }
            }
        }
    }
    let interior_nodes = octree.state.levels[leaf_level].first_node as usize;
    assert_eq!(checked, 27 * faces * interior_nodes, "every sample of every brick was checked");
    assert!(lit > checked / 10, "the check saw light: {lit} of {checked} samples lit");
    println!("{checked} radiance brick samples checked ({lit} lit), {faces} face(s), packed: {packed_radiance}");
}

#[test]
fn radiance_bricks_filter_the_cells_meeting_at_each_sample() {
    check_radiance_bricks(true, false);
    check_radiance_bricks(false, false);
    check_radiance_bricks(true, true);
}
