//! Sparse voxel octree benchmark: fragment-list voxelization, the GPU build (flag ... mips) and
//! the brick pool fill (median of timed rebuilds after the capacity-finding builds), node counts
//! and memory against the dense grid, and nodes and bricks against a dense 8-byte-per-voxel
//! grid (used node bytes; the bricks cone tracing reads, i.e. the directional opacity, and with
//! them the albedo and normal bricks this bench also fills; and everything allocated including
//! the fragment list and build scratch), for the Cornell box, an 82k-triangle sphere and, when present, Crytek Sponza. Writes
//! target/voxgi-bench/octree.json.
//!
//! With `--compare`, every resolution whose dense grid fits also builds the dense pyramid and
//! samples both structures at the same random points through the one sampling interface, so
//! the octree's error against the dense grid stands next to both structures' time and memory.
//!
//! Voxelization uses the default (hybrid) path, or each of `--voxelizers gs,compute,hybrid,hybrid:N`
//! in turn. Times are GPU timestamps, or on a software device host wall clock with each pass
//! submitted alone. Per scene and path, the fitted exponent k of (voxelization + octree build +
//! bricks) ∝ res^k over the resolutions run is printed.
//!
//!   cargo bench --bench octree [-- --res 128,256,512 --runs 3 --scenes cornell,sphere,sponza --compare
//!                                  --voxelizers gs,compute,hybrid]

mod common;

use common::{argument, flag, load_scene, prepare_environment, voxel_paths, write_report};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelMode, grid_bytes};
use voxgi::runner::{OctreeCapacities, OctreeRun, run_octree};
use voxgi::vk::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    prepare_environment();
    let resolutions: Vec<u32> =
        argument("--res", "128,256,512").split(',').map(str::parse).collect::<Result<_, _>>()?;
    let runs: u32 = argument("--runs", "3").parse()?;
    let context = Context::new(&ContextOptions { validation: false, ..Default::default() })?;
    let gpu = context.gpu();
    let device = gpu.device_name();
    println!("device: {device}");
    println!(
        "{:<8} {:<9} {:>4} {:>10} {:>9} {:>10} {:>11} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "scene",
        "voxelizer",
        "res",
        "fragments",
        "nodes",
        "used MiB",
        "alloc MiB",
        "brick MiB",
        "dense MiB",
        "voxel ms",
        "build ms",
        "bricks ms"
    );
    let paths = voxel_paths("hybrid")?;
    let mut rows = Vec::new();
    for (name, (path_name, path)) in argument("--scenes", "cornell,sphere,sponza")
        .split(',')
        .flat_map(|name| paths.iter().map(move |path| (name, path)))
    {
        let Some(scene) = load_scene(name) else { continue };
        let path = *path;
        let mut totals: Vec<(f64, f64)> = Vec::new();
        for &resolution in &resolutions {
            let grid = Grid::fit(&scene.bounds(), resolution)?;
            let capacities = OctreeCapacities::default();
            let run = OctreeRun { capacities, path, runs, ..OctreeRun::new(grid) };
            let report = match run_octree(gpu, &scene, &run) {
                Ok(report) => report,
                Err(e) => {
                    println!("{name} {resolution}: {e}");
                    continue;
                }
            };
            let voxelize: f64 =
                report.timings.iter().filter(|t| t.name.starts_with("voxelize")).map(|t| t.milliseconds).sum();
            // The build (flag ... mips) apart from the brick passes, which the bricks column
            // times as one fill.
            let build: f64 = report
                .timings
                .iter()
                .filter(|t| t.name.starts_with("octree") && !t.name.ends_with(": bricks"))
                .map(|t| t.milliseconds)
                .sum();
            totals.push((f64::from(resolution), voxelize + build + report.brick_fill_wall_ms));
            let attributes = Attributes { emission: scene.max_emission() > 0.0, ..Attributes::ALL };
            let dense = grid_bytes(resolution, attributes);
            let mib = |b: u64| b as f64 / (1 << 20) as f64;
            println!(
                "{:<8} {:<9} {:>4} {:>10} {:>9} {:>10.1} {:>11.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1} {:>10.1}",
                name,
                path_name,
                resolution,
                report.fragment_count,
                report.octree.nodes.len(),
                mib(voxgi::passes::octree::node_bytes(report.octree.nodes.len() as u64)),
                mib(report.octree_bytes + report.scratch_bytes),
                mib(report.bricks().bytes()),
                mib(dense),
                voxelize,
                build,
                report.brick_fill_wall_ms
            );
            // The yardstick: a dense grid of 8 bytes per voxel.
            let dense_8 = 8.0 * f64::from(resolution).powi(3);
            let node_bytes = voxgi::passes::octree::node_bytes(report.octree.nodes.len() as u64) as f64;
            let traced_brick_bytes = report.bricks().opacity.bytes() as f64;
            println!(
                "         against a dense 8 B/voxel grid ({:.0} MiB): nodes {:.1} %, nodes + traced (opacity) bricks {:.1} %, with albedo and normal bricks {:.1} %",
                dense_8 / f64::from(1 << 20),
                100.0 * node_bytes / dense_8,
                100.0 * (node_bytes + traced_brick_bytes) / dense_8,
                100.0 * (node_bytes + report.bricks().bytes() as f64) / dense_8
            );
            let comparison = if flag("--compare") { compare_with_dense(gpu, &scene, grid, &report)? } else { None };
            if let Some(c) = &comparison {
                println!(
                    "         dense: voxelize {:.1} ms + mips {:.1} ms, {:.1} MiB; {} lookups differ by at most {:.2}/255 (mean {:.3}/255)",
                    c.voxelize_ms,
                    c.mips_ms,
                    mib(c.bytes),
                    c.lookups,
                    c.max_difference * 255.0,
                    c.mean_difference * 255.0
                );
            }
            rows.push(serde_json::json!({
                "dense_comparison": comparison.as_ref().map(|c| serde_json::json!({
                    "voxelize_ms": c.voxelize_ms, "mips_ms": c.mips_ms, "bytes": c.bytes, "lookups": c.lookups,
                    "max_difference": c.max_difference, "mean_difference": c.mean_difference,
                })),
                "scene": name, "voxelizer": path_name, "resolution": resolution, "runs": report.runs,
                "fragments": report.fragment_count, "nodes": report.octree.nodes.len(),
                "nodes_per_level": report.octree.level_sizes(),
                "used_node_bytes": voxgi::passes::octree::node_bytes(report.octree.nodes.len() as u64),
                "octree_bytes": report.octree_bytes, "scratch_bytes": report.scratch_bytes, "dense_bytes": dense,
                "brick_bytes": report.bricks().bytes(), "traced_brick_bytes": report.bricks().opacity.bytes(),
                "bricks": report.bricks().bricks,
                "voxelize_ms": voxelize, "build_ms": build, "brick_fill_wall_ms": report.brick_fill_wall_ms,
                "timings_ms": report.timings.iter().map(|t| (t.name.clone(), t.milliseconds)).collect::<Vec<_>>(),
            }));
        }
        let (xs, ys): (Vec<f64>, Vec<f64>) = totals.into_iter().unzip();
        if let Some(k) = voxgi::bench::power_law_exponent(&xs, &ys) {
            println!("{name} ({path_name}): voxelization + octree build + bricks ∝ res^{k:.2} over {xs:?}");
        }
    }
    write_report("octree", &serde_json::json!({ "device": device, "results": rows }))?;
    Ok(())
}

struct DenseComparison {
    voxelize_ms: f64,
    mips_ms: f64,
    bytes: u64,
    lookups: usize,
    max_difference: f32,
    mean_difference: f32,
}

/// Builds the dense grid and its pyramid for the same scene and grid (when it fits), then samples
/// both structures at random points on every level where the octree has the node.
fn compare_with_dense(
    gpu: &std::sync::Arc<voxgi::vk::Gpu>,
    scene: &voxgi::scene::Scene,
    grid: Grid,
    octree: &voxgi::runner::OctreeReport,
) -> anyhow::Result<Option<DenseComparison>> {
    use voxgi::passes::dense_mips::{DenseMipBuilder, DenseMips, GridEdge};
    use voxgi::passes::sampling::VoxelSampler;
    use voxgi::passes::voxelize::{VoxelGrid, Voxelizer};
    let gpu_scene = voxgi::scene::GpuScene::upload(gpu, scene)?;
    let voxelizer = Voxelizer::new(gpu)?;
    let dense = match VoxelGrid::new(gpu, &voxelizer, &gpu_scene, grid, VoxelMode::Conservative, Attributes::ALL) {
        Ok(dense) => dense,
        Err(e) => {
            println!("         dense: {e}");
            return Ok(None);
        }
    };
    let builder = DenseMipBuilder::new(gpu)?;
    let mips = DenseMips::new(gpu, &builder, &dense, GridEdge::SceneBounds)?;
    let mut profiler = voxgi::vk::Profiler::new(gpu)?;
    let mut timings = Vec::new();
    for _ in 0..2 {
        voxgi::vk::record_and_wait(gpu, &mut profiler, |list| {
            voxelizer.record(list, &gpu_scene, &dense)?;
            builder.record(list, &mips, &dense)
        })?;
        timings = profiler.read()?;
    }
    let sum = |prefix: &str| timings.iter().filter(|t| t.name.starts_with(prefix)).map(|t| t.milliseconds).sum::<f64>();
    // Deterministic points: a fixed xorshift sequence.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let n = grid.resolution as f32;
    let occupied = octree.octree.occupied_nodes();
    let mut probes = Vec::new();
    for level in 0..octree.octree.leaf_level {
        let cells: std::collections::HashSet<[u32; 3]> = occupied[level as usize].iter().map(|&(c, _)| c).collect();
        let cell_size = n / (1u32 << level) as f32;
        let mut tries = 0;
        while probes.len() < 2000 * (level as usize + 1) && tries < 200_000 {
            tries += 1;
            let p = [unit() * n, unit() * n, unit() * n];
            if cells.contains(&p.map(|c| (c / cell_size) as u32)) {
                probes.push([p[0], p[1], p[2], level as f32]);
            }
        }
    }
    let dense_values = builder.sampler(&mips).sample(&probes)?;
    let octree_values = octree.brick_builder().sampler(octree.gpu_octree(), octree.bricks()).sample(&probes)?;
    let differences: Vec<f32> =
        dense_values.iter().zip(&octree_values).flat_map(|(d, o)| (0..4).map(move |c| (d[c] - o[c]).abs())).collect();
    Ok(Some(DenseComparison {
        voxelize_ms: sum("voxelize"),
        mips_ms: sum("dense"),
        bytes: dense.bytes() + mips.bytes(),
        lookups: probes.len(),
        max_difference: differences.iter().copied().fold(0.0, f32::max),
        mean_difference: differences.iter().sum::<f32>() / differences.len().max(1) as f32,
    }))
}
