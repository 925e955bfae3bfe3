//! Octree ray casting on the GPU against a CPU DDA through the reference grid: thousands of
//! random rays, exactly axis-parallel ones (with -0.0 components), rays through voxel corners and
//! along voxel edges, from outside and inside the volume, at the leaf level and coarser levels:
//! the same first hit, cell and distance, for every one.

mod common;

use common::*;
use glam::{DVec3, Vec3};
use voxgi::passes::raycast::{OctreeRaycaster, RaycastRay};
use voxgi::passes::voxelize::VoxelMode;
use voxgi::reference;
use voxgi::runner::{OctreeRun, run_octree};
use voxgi::scene::{Material, Scene};

/// Distances agree within this, in voxels (f32 on the GPU against f64).
const T_TOLERANCE: f64 = 1e-3;

/// Rays in general position, exactly axis-parallel ones, and ones running along voxel edges.
fn rays(n: f32, rng: &mut Rng) -> Vec<([f32; 3], [f32; 3])> {
    let mut rays = Vec::new();
    let random_direction = |rng: &mut Rng| {
        let d = rng.point(-1.0, 1.0);
        if d.length() < 1e-3 { Vec3::X } else { d.normalize() }
    };
    for _ in 0..2000 {
        // From outside the volume, aimed at a point inside.
        let target = rng.point(0.0, n);
        let origin = target + random_direction(rng) * n * 1.5;
        rays.push((origin.to_array(), (target - origin).normalize().to_array()));
        // From inside, anywhere.
        rays.push((rng.point(0.0, n).to_array(), random_direction(rng).to_array()));
    }
    for _ in 0..400 {
        // Exactly axis-parallel, both signs, with -0.0 in the other components.
        let axis = (rng.next_u64() % 3) as usize;
        let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let mut d = [-0.0f32; 3];
        d[axis] = sign;
        rays.push((rng.point(-2.0, n + 2.0).to_array(), d));
        // Along voxel edges: two coordinates on integers.
        let mut o = rng.point(0.0, n).to_array();
        o[(axis + 1) % 3] = o[(axis + 1) % 3].floor();
        o[(axis + 2) % 3] = o[(axis + 2) % 3].floor();
        rays.push((o, d));
    }
    rays
}

/// Rays from lattice points along integer directions (not normalised, so that every crossing
/// distance is an exactly rounded ratio of integers): they cross voxel edges and corners exactly,
/// and equal distances compare equal in f32 and f64 alike.
fn corner_rays(n: f32, rng: &mut Rng) -> Vec<([f32; 3], [f32; 3])> {
    (0..1200)
        .map(|_| {
            let corner = [rng.in_range(0.0, n).floor(), rng.in_range(0.0, n).floor(), rng.in_range(0.0, n).floor()];
            let mut step = [0.0f32; 3];
            for c in &mut step {
                *c = (rng.next_u64() % 5) as f32 - 2.0;
            }
            if step == [0.0; 3] {
                step = [1.0, 1.0, 1.0];
            }
            (corner, step)
        })
        .collect()
}

#[test]
fn octree_raycast_matches_the_reference_dda() {
    let ctx = context();
    let n = 32u32;
    let mut rng = Rng::new(2024);
    let triangles: Vec<[Vec3; 3]> = (0..150)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-6.0, 6.0), a + rng.point(-6.0, 6.0)]
        })
        .collect();
    let scene = Scene::from_triangles("raycast", &triangles, Material::default());
    let grid = unit_grid(n);
    let report = run_octree(ctx.gpu(), &scene, &OctreeRun::new(grid)).expect("octree");
    let reference = reference::voxelize(&grid.grid_triangles(&scene), n, VoxelMode::Conservative);
    let raycaster = OctreeRaycaster::new(ctx.gpu()).expect("raycaster");
    let mut ray_list = rays(n as f32, &mut rng);
    ray_list.extend(corner_rays(n as f32, &mut rng));

    for level in [report.octree.leaf_level, 3, 1] {
        let (cells_n, cells) = reference::downsample(&reference, level);
        let scale = (n / cells_n) as f64;
        // The GPU traces in leaf-grid units; the DDA walks the level's grid, so scale rays.
        let batch: Vec<RaycastRay> =
            ray_list.iter().map(|&(origin, direction)| RaycastRay { origin, direction, level, max_t: 1e9 }).collect();
        let hits = raycaster.cast(report.gpu_octree(), &batch).expect("cast");
        let (mut agree, mut ties, mut hits_seen) = (0, 0, 0);
        for (ray, hit) in ray_list.iter().zip(&hits) {
            assert_eq!(hit.exhausted, 0, "trace hit the step limit");
            let origin = DVec3::from(ray.0.map(f64::from)) / scale;
            let direction = DVec3::from(ray.1.map(f64::from));
            let expected = reference::dda_first_hit(|c| cells.contains(&c), cells_n, origin, direction, 1e9);
            match (expected, hit.is_hit()) {
                (None, false) => agree += 1,
                (Some((t, cell)), true) => {
                    let t = t * scale;
                    assert!(
                        (f64::from(hit.t) - t).abs() <= T_TOLERANCE * scale,
                        "ray {ray:?} level {level}: t {} vs {t}",
                        hit.t
                    );
                    if hit.cell() == cell {
                        agree += 1;
                    } else {
                        // A ray through an edge or corner enters several cells at once.
                        assert!(cells.contains(&hit.cell()), "ray {ray:?}: GPU cell {:?} is empty", hit.cell());
                        ties += 1;
                    }
                    hits_seen += 1;
                }
                (expected, _) => {
                    // Only a ray that grazes a cell within rounding may disagree on hit or miss.
                    let grazing = expected.is_none_or(|(t, _)| t.is_finite());
                    panic!("ray {ray:?} level {level}: reference {expected:?}, GPU {hit:?} (grazing? {grazing})");
                }
            }
        }
        println!(
            "level {level}: {} rays, {agree} agree exactly, {ties} edge/corner ties, {hits_seen} hits",
            ray_list.len()
        );
        assert!(hits_seen > ray_list.len() / 10, "the test needs hits");
        assert_eq!(ties, 0, "edge and corner crossings visit the same cells in both walks");
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn empty_octree_returns_misses_for_every_ray() {
    let ctx = context();
    let a = Vec3::splat(3.0);
    let scene = Scene::from_triangles("empty", &[[a, a, a]], Material::default());
    let report = run_octree(ctx.gpu(), &scene, &OctreeRun::new(unit_grid(16))).expect("octree");
    let raycaster = OctreeRaycaster::new(ctx.gpu()).expect("raycaster");
    let mut rng = Rng::new(8);
    let batch: Vec<RaycastRay> = rays(16.0, &mut rng)
        .into_iter()
        .map(|(origin, direction)| RaycastRay { origin, direction, level: 4, max_t: 1e9 })
        .collect();
    let hits = raycaster.cast(report.gpu_octree(), &batch).expect("cast");
    assert!(hits.iter().all(|h| !h.is_hit() && h.exhausted == 0));
    assert_no_validation_errors(&ctx);
}

/// Entry distance of the ray into the closed cell, if it touches it.
fn touch(origin: DVec3, direction: DVec3, cell: [u32; 3], size: f64) -> Option<f64> {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        let (min, max) = (f64::from(cell[a]) * size, f64::from(cell[a] + 1) * size);
        if direction[a] == 0.0 {
            if origin[a] < min || origin[a] > max {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((min - origin[a]) / direction[a], (max - origin[a]) / direction[a]);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    // f32 directions make exact corner touches inexact by ~1e-7 relative.
    (lo <= hi + 1e-5 * hi.abs().max(1.0)).then_some(lo)
}

#[test]
fn rays_through_lattice_corners_hit_cells_they_touch() {
    // At an exact edge or corner crossing the ray touches several cells at one distance. Both
    // walks step the coarsest crossed plane first, so they agree; beyond that, the octree's hit
    // must be occupied, touched at the reported distance, and no earlier than the first touched
    // occupied cell.
    let ctx = context();
    let n = 32u32;
    let mut rng = Rng::new(99);
    let triangles: Vec<[Vec3; 3]> = (0..150)
        .map(|_| {
            let a = rng.point(1.0, n as f32 - 1.0);
            [a, a + rng.point(-6.0, 6.0), a + rng.point(-6.0, 6.0)]
        })
        .collect();
    let scene = Scene::from_triangles("corners", &triangles, Material::default());
    let grid = unit_grid(n);
    let report = run_octree(ctx.gpu(), &scene, &OctreeRun::new(grid)).expect("octree");
    let reference = reference::voxelize(&grid.grid_triangles(&scene), n, VoxelMode::Conservative);
    let (_, cells) = reference::downsample(&reference, report.octree.leaf_level);
    let raycaster = OctreeRaycaster::new(ctx.gpu()).expect("raycaster");
    let ray_list = corner_rays(n as f32, &mut rng);
    let batch: Vec<RaycastRay> = ray_list
        .iter()
        .map(|&(origin, direction)| RaycastRay { origin, direction, level: report.octree.leaf_level, max_t: 1e9 })
        .collect();
    let hits = raycaster.cast(report.gpu_octree(), &batch).expect("cast");
    let (mut same_as_dda, mut first_touch) = (0, 0);
    for (ray, hit) in ray_list.iter().zip(&hits) {
        assert_eq!(hit.exhausted, 0);
        let origin = DVec3::from(ray.0.map(f64::from));
        let direction = DVec3::from(ray.1.map(f64::from));
        let earliest = cells.iter().filter_map(|&c| touch(origin, direction, c, 1.0)).fold(f64::INFINITY, f64::min);
        let dda = reference::dda_first_hit(|c| cells.contains(&c), n, origin, direction, 1e9);
        if hit.is_hit() {
            let t = f64::from(hit.t);
            assert!(t.is_finite() && cells.contains(&hit.cell()), "{ray:?}: {hit:?}");
            let entry =
                touch(origin, direction, hit.cell(), 1.0).unwrap_or_else(|| panic!("{ray:?} does not touch {hit:?}"));
            assert!((entry - t).abs() <= T_TOLERANCE, "{ray:?}: entered at {entry}, reported {t}");
            assert!(t >= earliest - T_TOLERANCE, "{ray:?}: hit before the first touched cell");
            first_touch += u32::from((t - earliest).abs() <= T_TOLERANCE);
        }
        let agree = match dda {
            Some((t, _)) => hit.is_hit() && (f64::from(hit.t) - t).abs() <= T_TOLERANCE,
            None => !hit.is_hit(),
        };
        assert!(agree, "{ray:?}: GPU {hit:?}, reference {dda:?}");
        same_as_dda += u32::from(agree);
    }
    println!(
        "{} lattice rays: {same_as_dda} agree with the DDA, {first_touch} hit the first cell they touch",
        ray_list.len()
    );
    assert_eq!(same_as_dda as usize, ray_list.len());
    assert_no_validation_errors(&ctx);
}
