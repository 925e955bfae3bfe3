//! How the static build's time and memory grow: against voxel resolution (32³ up to the largest
//! that fits) and against triangle count (one sphere, subdivided), with power laws fitted on
//! log-log axes. Voxelization and the octree should follow the surface (≈ n²), not the volume.

use std::sync::Arc;

use serde_json::{Value, json};

use super::passes::Spread;
use crate::error::Result;
use crate::gi::{StructureKind, VoxelBuilders, VoxelScene, VoxelSettings};
use crate::passes::voxelize::{Attributes, grid_bytes};
use crate::runner::time_build_on_host;
use crate::scene::{Material, Scene, shapes};
use crate::vk::{Gpu, PassTiming, Profiler};

/// One curve of a series: a value per x, and the exponent k of the fitted y ∝ x^k.
#[derive(Clone, Debug)]
pub struct Curve {
    /// What the curve measures.
    pub name: String,
    /// One value per x of the series.
    pub values: Vec<f64>,
    /// k of the least-squares fit y ∝ x^k on log-log axes.
    pub exponent: Option<f64>,
}

impl Curve {
    fn fitted(name: &str, xs: &[f64], values: Vec<f64>) -> Self {
        Self { name: name.into(), exponent: power_law_exponent(xs, &values), values }
    }
}

/// Curves against one size (resolution or triangle count).
#[derive(Clone, Debug)]
pub struct ScalingSeries {
    /// What the series shows.
    pub title: String,
    /// The x axis.
    pub x_label: String,
    /// The y axis.
    pub y_label: String,
    /// The sizes measured.
    pub xs: Vec<f64>,
    /// One curve per quantity.
    pub curves: Vec<Curve>,
}

impl ScalingSeries {
    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        json!({
            "title": self.title, "x_label": self.x_label, "y_label": self.y_label, "x": self.xs,
            "curves": self.curves.iter().map(|c| json!({ "name": c.name, "values": c.values, "exponent": c.exponent }))
                .collect::<Vec<_>>(),
        })
    }

    /// Prints it as a table on stdout.
    pub fn print(&self) {
        println!("{} ({} against {}):", self.title, self.y_label, self.x_label);
        print!("  {:>10}", "x");
        for curve in &self.curves {
            print!(" {:>22}", curve.name);
        }
        println!();
        for (i, x) in self.xs.iter().enumerate() {
            print!("  {x:>10}");
            for curve in &self.curves {
                print!(" {:>22.3}", curve.values[i]);
            }
            println!();
        }
        for curve in &self.curves {
            match curve.exponent {
                Some(k) => println!("  {}: fitted exponent {k:.2}", curve.name),
                None => println!("  {}: too few positive points to fit", curve.name),
            }
        }
    }
}

/// The least-squares slope of log y against log x over the positive points.
pub fn power_law_exponent(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let points: Vec<(f64, f64)> =
        xs.iter().zip(ys).filter(|(x, y)| **x > 0.0 && **y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p.0).sum::<f64>() / n, points.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The static build's cost at one size.
#[derive(Clone, Copy, Debug)]
pub struct BuildCost {
    /// Voxelization, median ms.
    pub voxelize_ms: f64,
    /// Octree levels, leaf write, mips and bricks (or the dense pyramid).
    pub structure_ms: f64,
    /// GPU memory of the structure.
    pub structure_bytes: u64,
}

/// Builds `scene` at `settings` and times `runs` rebuilds: host wall clock per pass on software
/// devices, timestamps otherwise.
pub fn build_cost(
    gpu: &Arc<Gpu>,
    builders: &VoxelBuilders,
    scene: &Scene,
    settings: &VoxelSettings,
    runs: u32,
) -> Result<BuildCost> {
    let mut voxel_scene = VoxelScene::build(gpu, builders, scene, settings)?;
    let samples: Vec<Vec<PassTiming>> = if gpu.is_software() {
        time_build_on_host(gpu, builders, &mut voxel_scene, runs.max(1))?
    } else {
        let mut profiler = Profiler::new(gpu)?;
        let mut samples = Vec::new();
        for _ in 0..runs.max(1) {
            voxel_scene.rebuild(gpu, builders, &mut profiler)?;
            samples.push(voxel_scene.stats.timings.clone());
        }
        samples
    };
    let median = |voxelize: bool| {
        let totals: Vec<f64> = samples
            .iter()
            .map(|s| s.iter().filter(|t| t.name.starts_with("voxelize") == voxelize).map(|t| t.milliseconds).sum())
            .collect();
        Spread::of(&totals).median
    };
    Ok(BuildCost { voxelize_ms: median(true), structure_ms: median(false), structure_bytes: voxel_scene.bytes() })
}

const MIB: f64 = (1 << 20) as f64;

/// Time and memory against resolution (32³ doubling up to `max_resolution`, stopping at the
/// first that does not fit, whose error is returned beside the series).
pub fn against_resolution(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    max_resolution: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> Result<(ScalingSeries, ScalingSeries, Option<String>)> {
    let builders = VoxelBuilders::new(gpu)?;
    let (mut xs, mut voxelize, mut structure, mut octree_mib, mut dense_mib) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut stopped = None;
    let mut resolution = 32;
    while resolution <= max_resolution {
        progress(&format!("{} at {resolution}^3", scene.name));
        let settings = VoxelSettings { resolution, structure: StructureKind::Octree, ..Default::default() };
        match build_cost(gpu, &builders, scene, &settings, runs) {
            Ok(cost) => {
                xs.push(f64::from(resolution));
                voxelize.push(cost.voxelize_ms);
                structure.push(cost.structure_ms);
                octree_mib.push(cost.structure_bytes as f64 / MIB);
                dense_mib.push(grid_bytes(resolution, Attributes::ALL) as f64 / MIB);
            }
            Err(e) => {
                stopped = Some(format!("{resolution}^3: {e}"));
                break;
            }
        }
        resolution *= 2;
    }
    let time = ScalingSeries {
        title: format!("{}: build time against resolution", scene.name),
        x_label: "voxels per axis n".into(),
        y_label: "ms".into(),
        curves: vec![Curve::fitted("voxelize", &xs, voxelize), Curve::fitted("octree + bricks", &xs, structure)],
        xs: xs.clone(),
    };
    let memory = ScalingSeries {
        title: format!("{}: memory against resolution", scene.name),
        x_label: "voxels per axis n".into(),
        y_label: "MiB".into(),
        curves: vec![
            Curve::fitted("octree structure", &xs, octree_mib),
            Curve::fitted("dense grid (same attributes)", &xs, dense_mib),
        ],
        xs,
    };
    Ok((time, memory, stopped))
}

/// Build time against triangle count at `resolution`: a unit sphere subdivided 2 to 7 times
/// (320 to 327,680 triangles), the same surface each time.
pub fn against_triangles(
    gpu: &Arc<Gpu>,
    resolution: u32,
    runs: u32,
    mut progress: impl FnMut(&str),
) -> Result<ScalingSeries> {
    let builders = VoxelBuilders::new(gpu)?;
    let (mut xs, mut voxelize, mut structure) = (Vec::new(), Vec::new(), Vec::new());
    for subdivisions in 2..=7 {
        let scene =
            Scene::from_primitives("sphere", vec![shapes::icosphere(subdivisions, 0)], vec![Material::default()]);
        progress(&format!("sphere of {} triangles", scene.triangle_count()));
        let settings = VoxelSettings { resolution, structure: StructureKind::Octree, ..Default::default() };
        let cost = build_cost(gpu, &builders, &scene, &settings, runs)?;
        xs.push(scene.triangle_count() as f64);
        voxelize.push(cost.voxelize_ms);
        structure.push(cost.structure_ms);
    }
    Ok(ScalingSeries {
        title: format!("sphere at {resolution}^3: build time against triangles"),
        x_label: "triangles".into(),
        y_label: "ms".into(),
        curves: vec![Curve::fitted("voxelize", &xs, voxelize), Curve::fitted("octree + bricks", &xs, structure)],
        xs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_power_law_fits_its_own_exponent() {
        let xs = [32.0, 64.0, 128.0, 256.0];
        let ys: Vec<f64> = xs.iter().map(|x: &f64| 3.0 * x.powf(2.1)).collect();
        assert!((power_law_exponent(&xs, &ys).unwrap() - 2.1).abs() < 1e-9);
        assert_eq!(power_law_exponent(&[1.0], &[1.0]), None);
    }
}
