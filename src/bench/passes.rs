//! Per-pass timings of one setting: every pass of the static build (shown once, as "build") and
//! of a frame with the lights refreshed ("frame"), median, min and max over repeated runs, by GPU
//! timestamps and by host wall clock with each pass submitted alone.

use std::sync::Arc;

use serde_json::{Value, json};

use crate::error::Result;
use crate::gi::{RenderSettings, VoxelSettings};
use crate::runner::{RenderReport, run_render};
use crate::scene::{Camera, Scene};
use crate::vk::{Gpu, PassTiming};

/// Whether a pass runs once per scene or every frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Once per scene: voxelization and the structure.
    Build,
    /// Every frame whose lights changed.
    Frame,
}

impl Phase {
    /// "build" or "frame".
    pub fn name(self) -> &'static str {
        match self {
            Phase::Build => "build",
            Phase::Frame => "frame",
        }
    }
}

/// Median, least and greatest of a set of milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    /// The median.
    pub median: f64,
    /// The least.
    pub min: f64,
    /// The greatest.
    pub max: f64,
}

impl Spread {
    /// The spread of the finite values (all zero when there are none).
    pub fn of(values: &[f64]) -> Self {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let Some((&min, &max)) = sorted.first().zip(sorted.last()) else { return Self::default() };
        let mid = sorted.len() / 2;
        let median = if sorted.len() % 2 == 0 { 0.5 * (sorted[mid - 1] + sorted[mid]) } else { sorted[mid] };
        Self { median, min, max }
    }

    pub(crate) fn json(&self) -> Value {
        json!({ "median_ms": self.median, "min_ms": self.min, "max_ms": self.max })
    }
}

/// One pass's times.
#[derive(Clone, Debug)]
pub struct PassRow {
    /// The pass's name as the pass list records it.
    pub name: String,
    /// Build or frame.
    pub phase: Phase,
    /// By timestamps; on a software device these miss most compute work.
    pub gpu: Spread,
    /// Host wall clock, the pass submitted alone (its submission and wait included).
    pub host: Spread,
}

/// Every pass of one setting, timed.
#[derive(Clone, Debug)]
pub struct PassTable {
    /// The device, as its driver names it.
    pub device: String,
    /// Whether the host column is the measure (a software device).
    pub host_is_the_measure: bool,
    /// Frames timed.
    pub frames: u32,
    /// Rebuilds timed (host column).
    pub builds: u32,
    /// Build passes first, then frame passes, in recording order.
    pub rows: Vec<PassRow>,
}

/// Spreads of each pass over runs that recorded the same passes in the same order.
fn spreads(samples: &[Vec<PassTiming>]) -> Vec<(String, Spread)> {
    let Some(first) = samples.first() else { return Vec::new() };
    first
        .iter()
        .enumerate()
        .map(|(i, pass)| {
            let values: Vec<f64> = samples.iter().filter_map(|s| s.get(i)).map(|t| t.milliseconds).collect();
            (pass.name.clone(), Spread::of(&values))
        })
        .collect()
}

/// Times `frames` frames (and as many host-timed rebuilds) of one setting after a warm-up.
pub fn pass_table(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    voxels: &VoxelSettings,
    camera: &Camera,
    settings: &RenderSettings,
    frames: u32,
) -> Result<(PassTable, RenderReport)> {
    let frames = frames.max(1);
    let mut report = run_render(gpu, scene, voxels, camera, settings, frames)?;
    let build_host = report.time_build_passes(gpu, frames)?;
    let build_gpu = spreads(std::slice::from_ref(&report.build_timings));
    let mut rows: Vec<PassRow> = spreads(&build_host)
        .into_iter()
        .zip(build_gpu)
        .map(|((name, host), (_, gpu))| PassRow { name, phase: Phase::Build, gpu, host })
        .collect();
    let frame_host = spreads(&report.host_timing_samples);
    let frame_gpu = spreads(&report.timing_samples);
    rows.extend(frame_host.into_iter().zip(frame_gpu).map(|((name, host), (_, gpu))| PassRow {
        name,
        phase: Phase::Frame,
        gpu,
        host,
    }));
    let table =
        PassTable { device: gpu.device_name(), host_is_the_measure: gpu.is_software(), frames, builds: frames, rows };
    Ok((table, report))
}

impl PassRow {
    /// GPU median, min and max, then host median, min and max, ms.
    fn times(&self) -> [f64; 6] {
        let (gpu, host) = (&self.gpu, &self.host);
        [gpu.median, gpu.min, gpu.max, host.median, host.min, host.max]
    }
}

impl PassTable {
    /// The summed median of a phase, in the column that measures on this device.
    pub fn total(&self, phase: Phase) -> f64 {
        self.rows.iter().filter(|r| r.phase == phase).map(|r| self.measure(r).median).sum()
    }

    /// The column that measures on this device: host on software devices, GPU otherwise.
    pub fn measure<'a>(&self, row: &'a PassRow) -> &'a Spread {
        if self.host_is_the_measure { &row.host } else { &row.gpu }
    }

    /// Prints it as a table on stdout.
    pub fn print(&self) {
        println!("device: {}", self.device);
        if self.host_is_the_measure {
            println!(
                "(a software device: its timestamps miss compute work, so the host column, each pass submitted alone, is the measure)"
            );
        }
        println!(
            "{:<6} {:<44} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "phase", "pass", "GPU med", "GPU min", "GPU max", "host med", "host min", "host max"
        );
        for row in &self.rows {
            let times: Vec<String> = row.times().iter().map(|ms| format!("{ms:>10.3}")).collect();
            println!("{:<6} {:<44} {}", row.phase.name(), row.name, times.join(" "));
        }
        println!(
            "total: build {:.1} ms, frame {:.1} ms (medians summed; {} frames, {} builds)",
            self.total(Phase::Build),
            self.total(Phase::Frame),
            self.frames,
            self.builds
        );
    }

    /// As CSV, the device in every row.
    pub fn csv(&self) -> String {
        let mut text = String::from(
            "device,phase,pass,gpu_median_ms,gpu_min_ms,gpu_max_ms,host_median_ms,host_min_ms,host_max_ms\n",
        );
        for row in &self.rows {
            let times: Vec<String> = row.times().iter().map(f64::to_string).collect();
            text += &format!("\"{}\",{},\"{}\",{}\n", self.device, row.phase.name(), row.name, times.join(","));
        }
        text
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        json!({
            "device": self.device,
            "measure": if self.host_is_the_measure { "host" } else { "gpu" },
            "frames": self.frames,
            "builds": self.builds,
            "passes": self.rows.iter().map(|row| json!({
                "phase": row.phase.name(), "name": row.name, "gpu": row.gpu.json(), "host": row.host.json(),
            })).collect::<Vec<_>>(),
            "build_ms": self.total(Phase::Build),
            "frame_ms": self.total(Phase::Frame),
        })
    }
}
