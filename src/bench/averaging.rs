//! The dense grid's two ways of averaging attributes side by side on one scene: exact sums with a
//! count against the packed RGBA8 compare-and-swap running mean, as memory, voxelization time (on
//! the default voxelizer path) and the running mean's per-voxel error against the exact mean.

use std::sync::Arc;

use serde_json::{Value, json};

use super::passes::Spread;
use crate::error::Result;
use crate::grid::Grid;
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelOutput, VoxelPath, Voxelizer};
use crate::scene::{GpuScene, Scene};
use crate::vk::{Gpu, PassList, Profiler, record_and_time, record_and_wait};
use crate::voxels::VoxelData;

/// One mode's cost.
#[derive(Clone, Copy, Debug)]
pub struct AveragingRun {
    /// GPU memory of the voxel grid (images and sums).
    pub bytes: u64,
    /// Median voxelization time.
    pub milliseconds: f64,
    /// Contributions dropped by exhausted CAS loops.
    pub cas_exhausted: u32,
    /// Contributions dropped at a count limit.
    pub count_saturated: u32,
}

/// Exact sums against the running mean on one grid.
#[derive(Clone, Debug)]
pub struct AveragingComparison {
    /// Voxels per axis.
    pub resolution: u32,
    /// Exact sums and a count.
    pub exact: AveragingRun,
    /// The packed CAS running mean.
    pub running_mean: AveragingRun,
    /// Occupied voxels compared (both modes agree on occupancy).
    pub voxels: u64,
    /// |running − exact| of the albedo, over every channel of every voxel.
    pub albedo_mae: f64,
    /// The largest |running − exact| of any channel.
    pub albedo_max: f64,
    /// Voxels whose running mean is more than one 8-bit step off in some channel.
    pub beyond_one_step: u64,
}

fn voxelize(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    grid: Grid,
    output: VoxelOutput,
    runs: u32,
) -> Result<(AveragingRun, VoxelData)> {
    let gpu_scene = GpuScene::upload(gpu, scene)?;
    let voxelizer = Voxelizer::new(gpu)?;
    let target =
        VoxelGrid::with_output(gpu, &voxelizer, &gpu_scene, grid, VoxelMode::Conservative, Attributes::ALL, output)?;
    let record = |list: &mut PassList<'_>| voxelizer.record_path(list, &gpu_scene, &target, VoxelPath::default());
    let mut profiler = Profiler::new(gpu)?;
    record_and_wait(gpu, &mut profiler, record)?;
    let mut totals = Vec::new();
    for _ in 0..runs.max(1) {
        let timings = record_and_time(gpu, &mut profiler, record)?;
        totals.push(timings.iter().map(|t| t.milliseconds).sum());
    }
    let data = target.read_back()?;
    let run = AveragingRun {
        bytes: target.bytes(),
        milliseconds: Spread::of(&totals).median,
        cas_exhausted: data.stats.cas_exhausted,
        count_saturated: data.stats.count_saturated,
    };
    Ok((run, data))
}

/// Voxelizes `scene` at `resolution` both ways and compares the albedo voxel by voxel.
pub fn compare_averaging(gpu: &Arc<Gpu>, scene: &Scene, resolution: u32, runs: u32) -> Result<AveragingComparison> {
    let grid = Grid::fit(&scene.bounds(), resolution)?;
    let (exact, exact_data) = voxelize(gpu, scene, grid, VoxelOutput::Dense, runs)?;
    let (running_mean, running_data) = voxelize(gpu, scene, grid, VoxelOutput::DenseRunningMean, runs)?;
    let n = grid.resolution;
    let (mut voxels, mut sum, mut max, mut beyond) = (0u64, 0.0f64, 0.0f64, 0u64);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let (Some(a), Some(b)) = (exact_data.albedo(x, y, z), running_data.albedo(x, y, z)) else { continue };
                voxels += 1;
                let mut worst = 0.0f64;
                for c in 0..3 {
                    let difference = f64::from((a[c] - b[c]).abs());
                    sum += difference;
                    worst = worst.max(difference);
                }
                max = max.max(worst);
                beyond += u64::from(worst > 1.5 / 255.0);
            }
        }
    }
    Ok(AveragingComparison {
        resolution: n,
        exact,
        running_mean,
        voxels,
        albedo_mae: sum / (3 * voxels.max(1)) as f64,
        albedo_max: max,
        beyond_one_step: beyond,
    })
}

impl AveragingComparison {
    /// Prints it as a table on stdout.
    pub fn print(&self) {
        let mib = |b: u64| b as f64 / (1 << 20) as f64;
        println!(
            "dense {}^3 attribute averaging (albedo, normal and, with emitters, emission; the default voxelizer path):",
            self.resolution
        );
        for (name, run) in [("exact sums + count", &self.exact), ("CAS running mean", &self.running_mean)] {
            println!(
                "  {name:<20} {:>8.1} MiB {:>9.1} ms  ({} CAS loops exhausted, {} contributions over the count limit)",
                mib(run.bytes),
                run.milliseconds,
                run.cas_exhausted,
                run.count_saturated
            );
        }
        println!(
            "  running mean against exact over {} voxels: albedo MAE {:.4}, max {:.4}; {} voxels more than one 8-bit step off",
            self.voxels, self.albedo_mae, self.albedo_max, self.beyond_one_step
        );
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        let run = |r: &AveragingRun| json!({ "bytes": r.bytes, "ms": r.milliseconds, "cas_exhausted": r.cas_exhausted, "count_saturated": r.count_saturated });
        json!({
            "resolution": self.resolution, "exact": run(&self.exact), "running_mean": run(&self.running_mean),
            "voxels": self.voxels, "albedo_mae": self.albedo_mae, "albedo_max": self.albedo_max,
            "beyond_one_step": self.beyond_one_step,
        })
    }
}
