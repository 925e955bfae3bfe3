//! Voxelization benchmark: GPU time per pass (median of timed runs after a warm-up) and memory,
//! for the built-in Cornell box, an 82k-triangle sphere and, when the shared assets are present,
//! Crytek Sponza. With `--reference` it also times the exact CPU voxelizer on the same grid and
//! reports the GPU's disagreements with it (ties within TIE_EPSILON, and real ones), so each
//! setting's error stands next to its cost. Writes target/voxgi-bench/voxelize.json.
//!
//! Every voxelizer path (`--voxelizers gs,compute,hybrid`; `hybrid` at its default split,
//! `hybrid:N` split at N columns and `hybrid:N:M` also shared above M, to find the crossovers)
//! runs on each setting; "voxelize ms" is
//! the sum of its voxelization passes without the clear (GPU timestamps, or host wall clock with
//! each pass alone on a software device), and "vs gs" the geometry-shader path's time over it.
//!
//!   cargo bench --bench voxelize [-- --res 128,256 --runs 3 --scenes cornell,sphere,sponza
//!                                    --modes conservative,thin --attributes all|none --reference --opaque
//!                                    --voxelizers gs,compute,hybrid,hybrid:8]

mod common;

use common::{argument, flag, load_scene, prepare_environment, voxel_paths, write_report};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelMode, VoxelPath};
use voxgi::scene::Scene;
use voxgi::vk::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    prepare_environment();
    let resolutions: Vec<u32> = argument("--res", "128,256").split(',').map(str::parse).collect::<Result<_, _>>()?;
    let runs: u32 = argument("--runs", "3").parse()?;
    let modes = argument("--modes", "conservative");
    let with_reference = flag("--reference");
    let attributes = if argument("--attributes", "all") == "none" { Attributes::NONE } else { Attributes::ALL };
    let paths = voxel_paths("gs,compute,hybrid")?;
    let context = Context::new(&ContextOptions { validation: false, ..Default::default() })?;
    let gpu = context.gpu();
    let device = gpu.device_name();
    println!("device: {device}");
    println!(
        "{:<10} {:>5} {:<12} {:<10} {:>9} {:>11} {:>12} {:>7} {:>11} {:>10} {:>11} {:>13}",
        "scene",
        "res",
        "mode",
        "path",
        "triangles",
        "clear ms",
        "voxelize ms",
        "vs gs",
        "voxels",
        "MiB",
        "CPU ms",
        "ties/real"
    );
    let mut rows = Vec::new();
    for name in argument("--scenes", "cornell,sphere,sponza").split(',') {
        let Some(mut scene) = load_scene(name) else { continue };
        if flag("--opaque") {
            // Alpha masks remove voxels the texture-blind reference keeps; without them the two
            // must agree up to ties.
            scene.materials.iter_mut().for_each(|m| m.alpha_mode = voxgi::scene::AlphaMode::Opaque);
        }
        for &resolution in &resolutions {
            let mut gs_ms = std::collections::HashMap::new();
            for (mode_name, (path_name, path)) in
                modes.split(',').flat_map(|mode| paths.iter().map(move |path| (mode, path)))
            {
                let path = *path;
                let mode = if mode_name == "thin" { VoxelMode::Thin } else { VoxelMode::Conservative };
                let grid = Grid::fit(&scene.bounds(), resolution)?;
                let run = voxgi::runner::VoxelizationRun {
                    mode,
                    attributes,
                    path,
                    runs,
                    ..voxgi::runner::VoxelizationRun::new(grid)
                };
                let report = match voxgi::runner::run_voxelization(gpu, &scene, &run) {
                    Ok(report) => report,
                    Err(e) => {
                        println!("{name} {resolution}: {e}");
                        continue;
                    }
                };
                let (reference_ms, mismatches) = if with_reference {
                    compare_with_reference(&scene, &grid, mode, &report.voxels)
                } else {
                    (f64::NAN, (0, 0))
                };
                let clear: f64 =
                    report.timings.iter().filter(|t| t.name.ends_with("clear")).map(|t| t.milliseconds).sum();
                let voxelize: f64 =
                    report.timings.iter().filter(|t| !t.name.ends_with("clear")).map(|t| t.milliseconds).sum();
                if path == VoxelPath::GeometryShader {
                    gs_ms.insert(mode_name, voxelize);
                }
                let vs_gs = gs_ms.get(mode_name).map_or(f64::NAN, |gs| gs / voxelize);
                println!(
                    "{:<10} {:>5} {:<12} {:<10} {:>9} {:>11.2} {:>12.2} {:>7.2} {:>11} {:>10.1} {:>11.1} {:>13}",
                    name,
                    resolution,
                    mode_name,
                    path_name,
                    scene.triangle_count(),
                    clear,
                    voxelize,
                    vs_gs,
                    report.voxels.occupied_count(),
                    report.grid_bytes as f64 / (1 << 20) as f64,
                    reference_ms,
                    if with_reference { format!("{}/{}", mismatches.0, mismatches.1) } else { "-".into() }
                );
                rows.push(serde_json::json!({
                    "scene": name, "resolution": resolution, "mode": mode_name, "path": path_name, "triangles": scene.triangle_count(),
                    "runs": report.runs, "timings_ms": report.timings.iter().map(|t| (t.name.clone(), t.milliseconds)).collect::<Vec<_>>(),
                    "occupied": report.voxels.occupied_count(), "grid_bytes": report.grid_bytes,
                    "reference_ms": with_reference.then_some(reference_ms),
                    "tie_mismatches": with_reference.then_some(mismatches.0),
                    "real_mismatches": with_reference.then_some(mismatches.1),
                }));
            }
        }
    }
    write_report("voxelize", &serde_json::json!({ "device": device, "results": rows }))?;
    Ok(())
}

/// Times the exact CPU voxelizer on the same grid and counts the GPU's disagreements with it:
/// (ties within TIE_EPSILON of the separating boundary, real mismatches). Real mismatches are
/// printed by direction: voxels only the GPU has would be a bug; voxels only the reference has
/// are expected where alpha masks cut holes.
fn compare_with_reference(
    scene: &Scene,
    grid: &Grid,
    mode: VoxelMode,
    voxels: &voxgi::voxels::VoxelData,
) -> (f64, (u64, u64)) {
    let triangles: Vec<[glam::DVec3; 3]> = grid.grid_triangles(scene);
    let started = std::time::Instant::now();
    let reference = voxgi::reference::voxelize(&triangles, grid.resolution, mode);
    let reference_ms = started.elapsed().as_secs_f64() * 1e3;
    let n = grid.resolution;
    let (mut ties, mut real, mut gpu_only) = (0, 0, 0);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                if voxels.is_occupied(x, y, z) != reference.contains(x, y, z) {
                    let margin = voxgi::reference::voxel_margin(&triangles, [x, y, z], mode);
                    if margin.abs() <= voxgi::reference::TIE_EPSILON {
                        ties += 1
                    } else {
                        real += 1;
                        gpu_only += u64::from(voxels.is_occupied(x, y, z));
                    }
                }
            }
        }
    }
    if gpu_only > 0 {
        println!("  {gpu_only} voxels only the GPU has, beyond ties");
    }
    (reference_ms, (ties, real))
}
