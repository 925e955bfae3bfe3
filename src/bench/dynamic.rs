//! The dynamic objects' grid over the whole volume against a region as wide as they are that
//! follows them ([`crate::grid::Grid::region_around`]), and in that region the static
//! structure's injection sums kept per light view against one set
//! ([`RenderSettings::view_sums`]): the host time of a frame in which they moved (so the light
//! views that see them and the injection re-run), the memory of their voxels and of the static
//! sums, and how far the frames differ.

use std::sync::Arc;
use std::time::Instant;

use serde_json::{Value, json};

use super::passes::Spread;
use crate::error::Result;
use crate::gi::{FrameTargets, GiRenderer, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings};
use crate::scene::{Camera, Scene};
use crate::vk::{Gpu, Profiler, record_and_wait};

/// The static grid's resolution the study runs at by default (at most the bench's largest):
/// the dynamic objects' memory and time it reports are comparable across runs there.
pub const DYNAMIC_STUDY_RESOLUTION: u32 = 128;

/// Animation time between two timed frames, seconds: far enough for the objects to move.
const SECONDS_PER_FRAME: f32 = 0.25;
/// Poses sampled for the swept bounds and the objects' width.
const SWEEP_SAMPLES: u32 = 64;

/// One grid's figures.
#[derive(Clone, Debug)]
pub struct DynamicGridRow {
    /// "whole volume", "own region" or "own region, one sum set".
    pub grid: &'static str,
    /// Voxels per axis of the objects' grid.
    pub resolution: u32,
    /// Voxels per axis of their voxel size over the static grid's volume.
    pub volume_resolution: u32,
    /// GPU memory of their voxels, pyramid and radiance.
    pub bytes: u64,
    /// GPU memory of the static structure's injection sums.
    pub sum_bytes: u64,
    /// Host time of each frame they moved in.
    pub frame: Spread,
}

/// What [`compare_dynamic_grids`] measured.
#[derive(Clone, Debug)]
pub struct DynamicGridStudy {
    /// The static grid's resolution.
    pub resolution: u32,
    /// The whole volume's grid, the region's, and the region's with one set of static sums.
    pub rows: [DynamicGridRow; 3],
    /// Mean |region − whole| of the last frame's linear colour, over the whole volume's mean.
    pub relative_difference: f64,
    /// Mean |sums per view − one set| of the last frame's linear colour, over the latter's mean.
    pub view_sums_difference: f64,
}

/// Renders the nodes `scene`'s first animation drives as dynamic objects at `resolution`, with
/// their grid over the whole volume, over their own region, and over it with one set of static
/// injection sums, `frames` moved frames each after a warm-up frame. `None` where the scene
/// has no animation.
pub fn compare_dynamic_grids(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    camera: &Camera,
    base: &RenderSettings,
    resolution: u32,
    frames: u32,
) -> Result<Option<DynamicGridStudy>> {
    let Some(animation) = scene.animations.first() else { return Ok(None) };
    let (fixed, moving) = scene.split_dynamic(&[], Some(animation))?;
    let mut bounds = fixed.bounds();
    bounds.include(&moving.swept_bounds(Some(animation), SWEEP_SAMPLES));
    let builders = VoxelBuilders::new(gpu)?;
    let renderer = GiRenderer::new(gpu)?;
    let mut profiler = Profiler::new(gpu)?;
    let mut measure = |grid: &'static str, width: f32, view_sums: bool| -> Result<(DynamicGridRow, Vec<[f32; 4]>)> {
        let settings = VoxelSettings { resolution, leaf_surfaces: base.needs_leaf_surfaces(), ..Default::default() };
        let render = RenderSettings { view_sums, ..base.clone() };
        let mut voxel_scene =
            VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &moving, &bounds, width, &settings)?;
        let mut lighting = SceneLighting::default();
        let mut frame = FrameTargets::new(gpu)?;
        let mut times = Vec::new();
        for index in 0..=frames {
            if let Some(dynamic) = voxel_scene.dynamic.as_mut() {
                dynamic.place(&moving.pose(Some(animation), index as f32 * SECONDS_PER_FRAME))?;
            }
            let started = Instant::now();
            record_and_wait(gpu, &mut profiler, |list| {
                renderer.record_frame(list, &voxel_scene, &mut lighting, &mut frame, camera, &render)
            })?;
            if index > 0 {
                times.push(started.elapsed().as_secs_f64() * 1e3);
            }
        }
        let dynamic = voxel_scene.dynamic.as_ref();
        let row = DynamicGridRow {
            grid,
            resolution: dynamic.map_or(0, |d| d.voxels.grid.resolution),
            volume_resolution: dynamic.map_or(0, |d| d.volume_resolution()),
            bytes: dynamic.map_or(0, |d| d.bytes()) + lighting.dynamic_radiance.as_ref().map_or(0, |r| r.bytes()),
            sum_bytes: lighting.radiance().map_or(0, |r| r.accumulators().bytes()),
            frame: Spread::of(&times),
        };
        Ok((row, frame.read_linear()?))
    };
    let (whole, whole_image) = measure("whole volume", bounds.size().length(), true)?;
    let width = moving.placed_width(Some(animation), SWEEP_SAMPLES);
    let (own, own_image) = measure("own region", width, true)?;
    let (one_set, one_set_image) = measure("own region, one sum set", width, false)?;
    Ok(Some(DynamicGridStudy {
        resolution,
        rows: [whole, own, one_set],
        relative_difference: relative_difference(&own_image, &whole_image),
        view_sums_difference: relative_difference(&own_image, &one_set_image),
    }))
}

/// Mean |a − b| over the colour of the pixels both saw, relative to b's mean.
fn relative_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let seen = || a.iter().zip(b).filter(|(a, b)| a[0].is_finite() && b[0].is_finite());
    let error: f64 = seen().flat_map(|(a, b)| (0..3).map(move |c| f64::from((a[c] - b[c]).abs()))).sum();
    let level: f64 = seen().flat_map(|(_, b)| (0..3).map(move |c| f64::from(b[c].abs()))).sum();
    error / level.max(1e-30)
}

impl DynamicGridStudy {
    /// Prints it as a table on stdout.
    pub fn print(&self) {
        println!("dynamic objects at {}^3, frames in which they moved (host clock):", self.resolution);
        println!(
            "  {:<24} {:>10} {:>12} {:>16} {:>28}",
            "their grid", "voxels", "memory MiB", "static sums MiB", "frame ms (median, min..max)"
        );
        let mib = |bytes: u64| bytes as f64 / f64::from(1 << 20);
        for row in &self.rows {
            println!(
                "  {:<24} {:>4}^3/{:<4} {:>12.2} {:>15.2} {:>10.1} ({:.1}..{:.1})",
                row.grid,
                row.resolution,
                row.volume_resolution,
                mib(row.bytes),
                mib(row.sum_bytes),
                row.frame.median,
                row.frame.min,
                row.frame.max
            );
        }
        let [whole, own, one_set] = &self.rows;
        println!(
            "  own region / whole volume: memory {:.3}, frame {:.2}; last frames differ by {:.3} % of the mean",
            own.bytes as f64 / whole.bytes.max(1) as f64,
            own.frame.median / whole.frame.median.max(1e-9),
            self.relative_difference * 100.0
        );
        println!(
            "  sums per view / one sum set: static sums {:.2}, frame {:.2}; last frames differ by {:.5} % of the mean",
            own.sum_bytes as f64 / one_set.sum_bytes.max(1) as f64,
            own.frame.median / one_set.frame.median.max(1e-9),
            self.view_sums_difference * 100.0
        );
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        let rows: Vec<Value> = self
            .rows
            .iter()
            .map(|row| {
                json!({
                    "grid": row.grid, "resolution": row.resolution, "volume_resolution": row.volume_resolution,
                    "bytes": row.bytes, "sum_bytes": row.sum_bytes, "frame": row.frame.json(),
                })
            })
            .collect();
        json!({
            "resolution": self.resolution, "rows": rows, "relative_difference": self.relative_difference,
            "view_sums_difference": self.view_sums_difference,
        })
    }
}
