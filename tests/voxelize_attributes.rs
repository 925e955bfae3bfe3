//! Attribute averages: many fragments in one voxel give the exact mean of their quantized
//! values, far past the 255 and 65,535 counts where narrow counters wrap, whichever attributes
//! share the voxel's sum record and whichever of its words pair up in 64-bit adds.

mod common;

use common::*;
use glam::{Vec3, Vec4};
use voxgi::gpu_constants::ATTRIBUTE_QUANTIZATION;
use voxgi::passes::voxelize::{Attributes, VoxelMode};
use voxgi::scene::{Material, Primitive, Scene, Vertex};

/// The voxel the specks of most tests lie in (its index in the grid, 5 + 16 (5 + 16 5), is odd).
const SPECK_VOXEL: [u32; 3] = [5, 5, 5];

/// `count` tiny triangles strictly inside voxel `voxel` of a unit grid, facing +z.
fn specks_in(voxel: [u32; 3], count: usize, material: usize, rng: &mut Rng) -> Primitive {
    let mut vertices = Vec::with_capacity(3 * count);
    for _ in 0..count {
        let a = Vec3::from_array(voxel.map(|c| c as f32 + 0.2)) + rng.point(0.0, 0.5);
        for corner in [a, a + Vec3::new(0.05, 0.0, 0.0), a + Vec3::new(0.0, 0.05, 0.0)] {
            vertices.push(Vertex { position: corner.to_array(), normal: [0.0, 0.0, 1.0], uv: [0.0; 2] });
        }
    }
    Primitive { indices: (0..vertices.len() as u32).collect(), vertices, material }
}

fn quantized(c: f32) -> u64 {
    (c.clamp(0.0, 1.0) * ATTRIBUTE_QUANTIZATION as f32).round() as u64
}

fn speck_triangles(count: usize, material: usize, rng: &mut Rng) -> Primitive {
    specks_in(SPECK_VOXEL, count, material, rng)
}

/// Voxelizes `counts` specks of two materials in `voxel` of a 16³ grid, accumulating
/// `attributes`, and checks every accumulated mean against the exact mean of the quantized
/// contributions.
fn check_mean_in(voxel: [u32; 3], counts: [usize; 2], attributes: Attributes) {
    let ctx = context();
    let [x, y, z] = voxel;
    let colours = [Vec3::new(0.2, 0.4, 0.6), Vec3::new(1.0, 0.0, 0.5)];
    let emissions = [Vec3::new(2.0, 0.0, 1.0), Vec3::new(0.0, 4.0, 0.5)];
    let materials = (0..2)
        .map(|i| Material { base_color: colours[i].extend(1.0), emissive: emissions[i], ..Default::default() })
        .collect();
    let mut rng = Rng::new(99);
    let primitives = (0..2).map(|i| specks_in(voxel, counts[i], i, &mut rng)).collect();
    let scene = Scene::from_primitives("specks", primitives, materials);
    let (data, _) = voxelize(&ctx, &scene, unit_grid(16), VoxelMode::Conservative, attributes);

    let total = (counts[0] + counts[1]) as u64;
    assert_eq!(data.occupied_count(), 1, "every speck lies inside one voxel");
    assert_eq!(u64::from(data.fragment_count(x, y, z)), total, "no contribution lost or double counted");
    assert_eq!(data.stats.count_saturated + data.stats.cas_exhausted, 0);
    let accumulated = [data.albedo(x, y, z), data.normal(x, y, z), data.emission(x, y, z)].map(|m| m.is_some());
    assert_eq!(accumulated, [attributes.albedo, attributes.normal, attributes.emission], "what is averaged");
    let unit = [0.0f32; 3];
    let albedo = data.albedo(x, y, z).unwrap_or(unit);
    let emission = data.emission(x, y, z).unwrap_or(unit);
    let normal = data.normal(x, y, z);
    let scale = scene.max_emission();
    for c in (0..3).filter(|_| attributes.albedo) {
        // Exact expectation: the mean of the quantized contributions.
        let sum = counts[0] as u64 * quantized(colours[0][c]) + counts[1] as u64 * quantized(colours[1][c]);
        let expected = sum as f64 / total as f64 / f64::from(ATTRIBUTE_QUANTIZATION);
        assert!((f64::from(albedo[c]) - expected).abs() < 1e-6, "albedo[{c}] {} vs {expected}", albedo[c]);
        // And the true mean of the unquantized colours, within half a quantization step.
        let true_mean =
            (counts[0] as f64 * f64::from(colours[0][c]) + counts[1] as f64 * f64::from(colours[1][c])) / total as f64;
        assert!((f64::from(albedo[c]) - true_mean).abs() <= 0.5 / 255.0 + 1e-6);
        assert!(albedo[c].is_finite());
    }
    for c in (0..3).filter(|_| attributes.emission) {
        let true_emission = (counts[0] as f64 * f64::from(emissions[0][c])
            + counts[1] as f64 * f64::from(emissions[1][c]))
            / total as f64;
        assert!((f64::from(emission[c]) - true_emission).abs() <= 0.5 / 255.0 * f64::from(scale) + 1e-5);
        assert!(emission[c].is_finite());
    }
    // Normals (0, 0, 1) in offset binary: quantized (0.5, 0.5, 1.0) and back.
    let q = |v: f32| f64::from(quantized(v * 0.5 + 0.5) as u32) / 255.0 * 2.0 - 1.0;
    if let Some(normal) = normal {
        for (c, expected) in [q(0.0), q(0.0), q(1.0)].into_iter().enumerate() {
            assert!((f64::from(normal[c]) - expected).abs() < 1e-6, "normal {normal:?}");
        }
    }
    assert_no_validation_errors(&ctx);
}

fn check_mean(counts: [usize; 2]) {
    check_mean_in(SPECK_VOXEL, counts, Attributes::ALL);
}

#[test]
fn mean_of_300_fragments_is_exact() {
    check_mean([180, 120]);
}

/// A voxel's sums of one attribute are three words from 3 × its index: an even voxel pairs red
/// with green in one 64-bit add, an odd one green with blue; albedo with normal fill six words
/// and pair up alike in every voxel. Each layout, at an even and an odd voxel.
#[test]
fn means_are_exact_in_every_record_layout_and_either_parity() {
    let albedo_only = Attributes { albedo: true, normal: false, emission: false };
    let normal_and_emission = Attributes { albedo: false, normal: true, emission: true };
    for attributes in [Attributes::ALL, albedo_only, normal_and_emission] {
        for voxel in [[4, 5, 5], [5, 5, 5], [0, 0, 0], [15, 15, 15]] {
            check_mean_in(voxel, [30, 21], attributes);
        }
    }
}

#[test]
fn mean_of_70000_fragments_is_exact() {
    check_mean([40_000, 30_123]);
}

#[test]
fn attributes_are_left_out_when_not_requested() {
    let ctx = context();
    let scene = voxgi::scene::cornell::cornell_box();
    let grid = voxgi::grid::Grid::fit(&scene.bounds(), 16).expect("grid");
    let (data, _) = voxelize(&ctx, &scene, grid, VoxelMode::Conservative, Attributes::NONE);
    assert!(data.count.is_none() && data.sums.iter().all(Option::is_none));
    assert!(data.occupied_count() > 0);
    // A scene without emitters gets no emission images even when asked for.
    let plain = Scene::from_triangles(
        "plain",
        &[[Vec3::ONE, Vec3::new(5.0, 1.0, 1.0), Vec3::new(1.0, 5.0, 2.0)]],
        Material { base_color: Vec4::ONE, ..Default::default() },
    );
    let (data, _) = voxelize(&ctx, &plain, unit_grid(8), VoxelMode::Conservative, Attributes::ALL);
    assert!(data.sums[0].is_some() && data.sums[3].is_some() && data.sums[6].is_none());
    assert_no_validation_errors(&ctx);
}

/// Voxelizes `scene` into packed running means and reads them back.
fn voxelize_running_mean(ctx: &voxgi::vk::Context, scene: &Scene) -> voxgi::voxels::VoxelData {
    use voxgi::passes::voxelize::{VoxelGrid, VoxelOutput, Voxelizer};
    let gpu = ctx.gpu();
    let gpu_scene = voxgi::scene::GpuScene::upload(gpu, scene).expect("upload");
    let voxelizer = Voxelizer::new(gpu).expect("voxelizer");
    let output = VoxelOutput::DenseRunningMean;
    let grid = VoxelGrid::with_output(
        gpu,
        &voxelizer,
        &gpu_scene,
        unit_grid(16),
        VoxelMode::Conservative,
        Attributes::ALL,
        output,
    )
    .expect("running-mean grid");
    let mut profiler = voxgi::vk::Profiler::new(gpu).expect("profiler");
    voxgi::vk::record_and_wait(gpu, &mut profiler, |list| voxelizer.record(list, &gpu_scene, &grid)).expect("voxelize");
    grid.read_back().expect("read back")
}

#[test]
fn running_mean_saturates_its_count_instead_of_wrapping() {
    // 300 contributions to one voxel: the 8-bit count stops at 255 (a wrapping one would read
    // 300 mod 256 = 44 and corrupt the colour), and every dropped contribution is counted, once
    // per attribute.
    let ctx = context();
    let colour = Vec3::new(0.2, 0.4, 0.6);
    let material =
        Material { base_color: colour.extend(1.0), emissive: Vec3::new(1.0, 0.5, 0.25), ..Default::default() };
    let mut rng = Rng::new(5);
    let scene = Scene::from_primitives("specks", vec![speck_triangles(300, 0, &mut rng)], vec![material]);
    let data = voxelize_running_mean(&ctx, &scene);
    assert_eq!(data.occupied_count(), 1);
    assert_eq!(data.fragment_count(5, 5, 5), 255);
    assert_eq!(data.stats.count_saturated, 3 * 45);
    assert_eq!(data.stats.cas_exhausted, 0);
    // One colour: every update reproduces the quantized colour exactly.
    let albedo = data.albedo(5, 5, 5).expect("albedo");
    for c in 0..3 {
        assert_eq!(albedo[c], quantized(colour[c]) as f32 / 255.0, "albedo {albedo:?}");
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn running_mean_of_two_colours_stays_between_them() {
    // 180 + 120 contributions of two colours in an order the GPU picks: the running mean keeps
    // the first 255 and rounds at every update, so it is not the exact mean; it must lie within
    // the colours' range (and the exact sums' mean is printed beside it).
    let ctx = context();
    let colours = [Vec3::new(0.2, 0.4, 0.6), Vec3::new(1.0, 0.0, 0.5)];
    let materials = (0..2).map(|i| Material { base_color: colours[i].extend(1.0), ..Default::default() }).collect();
    let mut rng = Rng::new(99);
    let primitives = vec![speck_triangles(180, 0, &mut rng), speck_triangles(120, 1, &mut rng)];
    let scene = Scene::from_primitives("specks", primitives, materials);
    let packed = voxelize_running_mean(&ctx, &scene);
    let (exact, _) = voxelize(&ctx, &scene, unit_grid(16), VoxelMode::Conservative, Attributes::ALL);
    let (running, mean) = (packed.albedo(5, 5, 5).expect("albedo"), exact.albedo(5, 5, 5).expect("albedo"));
    println!("running mean {running:?}, exact mean {mean:?}");
    for c in 0..3 {
        let (lo, hi) = (colours[0][c].min(colours[1][c]), colours[0][c].max(colours[1][c]));
        assert!(running[c] >= lo - 0.5 / 255.0 && running[c] <= hi + 0.5 / 255.0, "{running:?}");
    }
    assert_eq!(packed.fragment_count(5, 5, 5), 255);
    assert_eq!(packed.stats.cas_exhausted, 0);
    assert_no_validation_errors(&ctx);
}
