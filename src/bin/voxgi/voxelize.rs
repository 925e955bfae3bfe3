//! `voxgi voxelize`: voxel counts, memory, per-pass timings, exports and pictures.

use anyhow::Context as _;
use voxgi::gi::StructureKind;
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelMode};
use voxgi::runner::{OctreeRun, VoxelizationRun};
use voxgi::scene::Scene;
use voxgi::vk::{Context, ContextOptions};

use crate::{VoxelizeArgs, load_scene};

pub fn run(args: VoxelizeArgs) -> anyhow::Result<()> {
    let (mut scene, load_seconds) = load_scene(args.scene.as_deref(), args.strict)?;
    if let Some(counts) = &args.repeat {
        let counts: [u32; 3] = counts.as_slice().try_into().context("--repeat takes three counts: NX,NY,NZ")?;
        scene = scene.repeated(counts)?;
    }
    let context = Context::new(&ContextOptions { validation: args.validate, ..Default::default() })
        .context("setting up Vulkan")?;
    let gpu = context.gpu();
    let grid = Grid::fit(&scene.bounds(), args.res)?;
    let mode = args.mode;
    println!("device      {}", gpu.device_name());
    println!(
        "scene       {} — {} triangles, {} materials, {} textures (loaded in {:.2} s)",
        scene.name,
        scene.triangle_count(),
        scene.materials.len(),
        scene.textures.len(),
        load_seconds,
    );
    if args.structure == StructureKind::Octree {
        anyhow::ensure!(args.export.is_none(), "--export writes the dense grid; use --structure dense");
        return octree(&args, &scene, grid, mode, gpu, &context);
    }
    let attributes = if args.occupancy_only { Attributes::NONE } else { Attributes::ALL };
    let path = args.voxelizer.path(args.split);
    let run = voxgi::runner::VoxelizationRun { mode, attributes, path, runs: args.runs, ..VoxelizationRun::new(grid) };
    let report = voxgi::runner::run_voxelization(gpu, &scene, &run)?;
    let voxels = &report.voxels;
    println!("upload      {:.2} s", report.upload_seconds);
    println!(
        "grid        {n}^3 {mode:?}, voxel {:.6} units, origin ({:.4}, {:.4}, {:.4})",
        grid.voxel_size,
        grid.origin.x,
        grid.origin.y,
        grid.origin.z,
        n = grid.resolution
    );
    let occupied = voxels.occupied_count();
    println!(
        "voxels      {occupied} occupied of {} ({:.3} %)",
        grid.voxel_count(),
        100.0 * occupied as f64 / grid.voxel_count() as f64
    );
    let stats = voxels.stats;
    println!(
        "dropped     {} zero-area triangles; {} bounding-box fallbacks, {} clipped columns, {} saturated and {} contended contributions",
        stats.zero_area_triangles,
        stats.enlargement_fallbacks,
        stats.column_overflows,
        stats.count_saturated,
        stats.cas_exhausted
    );
    println!(
        "memory      voxel grid {:.1} MiB, scene textures {:.1} MiB",
        report.grid_bytes as f64 / (1 << 20) as f64,
        report.scene_texture_bytes as f64 / (1 << 20) as f64
    );
    if let Some((counts, bytes)) = report.split {
        println!(
            "split       {} large triangles rasterised, {} shared and {} small computed ({:.1} MiB of lists)",
            counts.large,
            counts.shared,
            counts.small,
            bytes as f64 / (1 << 20) as f64
        );
    }
    print_timings(&report.timings, report.runs);

    if let Some(path) = &args.export {
        voxgi::output::write_grid_export(path, voxels)?;
        println!("wrote       {} and {}", path.display(), path.with_extension("json").display());
    }
    if let Some(path) = &args.picture {
        voxgi::output::axis_views(voxels).save(path).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote       {}", path.display());
    }
    if args.validate {
        anyhow::ensure!(context.validation().errors() == 0, "the validation layer reported errors");
    }
    Ok(())
}

/// Prints the passes in order; per-level octree passes ("octree L3: flag") go into one table row
/// per level instead.
fn print_timings(timings: &[voxgi::vk::PassTiming], runs: u32) {
    const LEVEL_PASSES: [&str; 7] = ["flag", "tile offsets", "allocate", "args", "init", "mip", "bricks"];
    println!("GPU time (median of {runs} runs after a warm-up), ms:");
    let mut levels: std::collections::BTreeMap<u32, [f64; LEVEL_PASSES.len()]> = Default::default();
    for pass in timings {
        let per_level =
            pass.name.strip_prefix("octree L").and_then(|rest| rest.split_once(": ")).and_then(|(level, name)| {
                Some((level.parse::<u32>().ok()?, LEVEL_PASSES.iter().position(|p| *p == name)?))
            });
        match per_level {
            Some((level, column)) => levels.entry(level).or_default()[column] += pass.milliseconds,
            None => println!("  {:<24} {:>10.3}", pass.name, pass.milliseconds),
        }
    }
    if !levels.is_empty() {
        let header: Vec<String> = LEVEL_PASSES.iter().map(|name| format!("{:>9}", name.replace("tile ", ""))).collect();
        println!("  octree level {}", header.join(" "));
        for (level, row) in &levels {
            let cells: Vec<String> = row.iter().map(|ms| format!("{ms:>9.3}")).collect();
            println!("  {level:>12} {}", cells.join(" "));
        }
    }
    let total: f64 = timings.iter().map(|t| t.milliseconds).sum();
    println!("  {:<24} {:>10.3}", "total", total);
}

fn octree(
    args: &VoxelizeArgs,
    scene: &Scene,
    grid: Grid,
    mode: VoxelMode,
    gpu: &std::sync::Arc<voxgi::vk::Gpu>,
    context: &Context,
) -> anyhow::Result<()> {
    let path = args.voxelizer.path(args.split);
    let run = OctreeRun { mode, path, runs: args.runs, ..OctreeRun::new(grid) };
    let report = voxgi::runner::run_octree(gpu, scene, &run)?;
    let octree = &report.octree;
    println!(
        "fragments   {} voxel fragments (list capacity {}, {} regrowths of the list or the node pool)",
        report.fragment_count, report.fragment_capacity, report.regrowths
    );
    let occupied = octree.occupied_nodes();
    println!(
        "leaves      {} crowded (more fragments than a packed count holds, see LEAF_COUNT_LIMIT)",
        octree.state.crowded_leaves
    );
    println!("level        nodes  occupied");
    for (level, (allocated, used)) in octree.level_sizes().iter().zip(&occupied).enumerate() {
        println!("  {level:>3} {allocated:>12} {:>9}", used.len());
    }
    let attributes = Attributes { emission: scene.max_emission() > 0.0, ..Attributes::ALL };
    let dense = voxgi::passes::voxelize::grid_bytes(grid.resolution, attributes);
    let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
    let (node_bytes, tile_bytes) = (voxgi::passes::octree::NODE_BYTES, voxgi::passes::octree::TILE_BYTES);
    println!(
        "memory      octree {:.1} MiB used ({} nodes x {node_bytes} B + {tile_bytes} B a tile), {:.1} MiB allocated, brick pool {:.1} MiB ({} bricks), build scratch {:.1} MiB; dense grid {:.1} MiB",
        mib(voxgi::passes::octree::node_bytes(octree.nodes.len() as u64)),
        octree.nodes.len(),
        mib(report.octree_bytes),
        mib(report.bricks().bytes()),
        report.bricks().bricks,
        mib(report.scratch_bytes),
        mib(dense)
    );
    let stats = report.stats;
    println!(
        "dropped     {} zero-area triangles; {} saturated and {} contended contributions",
        stats.zero_area_triangles, stats.count_saturated, stats.cas_exhausted
    );
    print_timings(&report.timings, report.runs);
    println!(
        "brick fill  {:.1} ms host wall clock (one submission; some drivers, lavapipe among them, do not time it with GPU timestamps)",
        report.brick_fill_wall_ms
    );
    if let Some(path) = &args.picture {
        let level = args.level.unwrap_or(octree.leaf_level);
        let raycaster = voxgi::passes::raycast::OctreeRaycaster::new(gpu)?;
        voxgi::output::octree_axis_views(&raycaster, report.gpu_octree(), octree, level)?
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote       {} (level {})", path.display(), level.min(octree.leaf_level));
    }
    if args.validate {
        anyhow::ensure!(context.validation().errors() == 0, "the validation layer reported errors");
    }
    Ok(())
}
