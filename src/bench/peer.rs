//! Side by side with a peer: the same triangles on the same grid voxelized by the GPU path, by
//! the project's exact CPU reference voxelizer and, when `python3 -c "import open3d"` works, by
//! Open3D's `VoxelGrid.create_from_triangle_mesh_within_bounds`, in one run: times as ratios and
//! the voxel sets' agreement.

use std::collections::HashSet;
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::passes::voxelize::{Attributes, VoxelMode, VoxelPath};
use crate::runner::{VoxelizationRun, run_voxelization};
use crate::scene::{AlphaMode, Scene};
use crate::vk::Gpu;

/// Reads grid-space triangles (f64, 9 per triangle, little endian), voxelizes them with unit
/// voxels over [0, n]³ and writes the voxel indices (i32 triples) and the seconds it took.
const OPEN3D_SCRIPT: &str = r#"
import sys, time, numpy as np, open3d as o3d
source, target, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
triangles = np.fromfile(source, dtype='<f8').reshape(-1, 3, 3)
mesh = o3d.geometry.TriangleMesh()
mesh.vertices = o3d.utility.Vector3dVector(triangles.reshape(-1, 3))
mesh.triangles = o3d.utility.Vector3iVector(np.arange(len(triangles) * 3, dtype=np.int32).reshape(-1, 3))
started = time.perf_counter()
grid = o3d.geometry.VoxelGrid.create_from_triangle_mesh_within_bounds(mesh, 1.0, [0.0, 0.0, 0.0], [float(n)] * 3)
seconds = time.perf_counter() - started
indices = np.array([v.grid_index for v in grid.get_voxels()], dtype='<i4').reshape(-1, 3)
indices.tofile(target)
print(seconds, o3d.__version__)
"#;

/// Voxel × triangle margin tests allowed for classifying disagreements (about a second).
const MAX_TIE_TESTS: usize = 200_000_000;

/// How two voxel sets agree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Agreement {
    /// Voxels in both sets.
    pub both: usize,
    /// Voxels in the first set only.
    pub only_first: usize,
    /// Voxels in the second set only.
    pub only_second: usize,
}

impl Agreement {
    fn of(first: &HashSet<[u32; 3]>, second: &HashSet<[u32; 3]>) -> Self {
        let both = first.intersection(second).count();
        Self { both, only_first: first.len() - both, only_second: second.len() - both }
    }

    /// |A ∩ B| / |A ∪ B|.
    pub fn jaccard(&self) -> f64 {
        let union = self.both + self.only_first + self.only_second;
        if union == 0 { 1.0 } else { self.both as f64 / union as f64 }
    }

    fn json(&self) -> Value {
        json!({ "both": self.both, "only_first": self.only_first, "only_second": self.only_second, "jaccard": self.jaccard() })
    }
}

/// Open3D's run, or why there was none.
#[derive(Clone, Debug)]
pub enum PeerRun {
    /// `agreement`: the GPU's set first, Open3D's second; `ties`: how many of the voxels in one
    /// set only lie within `TIE_EPSILON` of the exact overlap boundary (touched, not crossed),
    /// when there were few enough to test (`None` otherwise).
    Ran {
        /// Open3D's voxelization time (its Python call alone).
        milliseconds: f64,
        /// Open3D's version.
        version: String,
        /// Voxels in Open3D's set.
        voxels: usize,
        /// The GPU's set against Open3D's.
        agreement: Agreement,
        /// See the variant's documentation.
        ties: Option<usize>,
    },
    /// Why Open3D did not run.
    Unavailable(String),
}

/// Open3D's time, version and voxel set.
type Open3dResult = std::result::Result<(f64, String, HashSet<[u32; 3]>), String>;

/// The three voxelizers on the same triangles and grid.
#[derive(Clone, Debug)]
pub struct PeerComparison {
    /// Voxels per axis.
    pub resolution: u32,
    /// Triangles voxelized.
    pub triangles: usize,
    /// The GPU voxelization's passes on the default (hybrid) path, median of the runs: GPU
    /// timestamps, or on a software device host wall clock with each pass submitted alone.
    pub gpu_ms: f64,
    /// The same through the geometry-shader path alone (the same voxels).
    pub gpu_rasterised_ms: f64,
    /// The exact CPU reference, multi-threaded, wall clock.
    pub reference_ms: f64,
    /// Voxels in the GPU's set.
    pub gpu_voxels: usize,
    /// Voxels in the CPU reference's set.
    pub reference_voxels: usize,
    /// The GPU's set against the reference's.
    pub gpu_vs_reference: Agreement,
    /// Open3D's run, or why there was none.
    pub open3d: PeerRun,
}

fn run_open3d(triangles: &[[glam::DVec3; 3]], resolution: u32, dir: &Path) -> Open3dResult {
    let probe = Command::new("python3").args(["-c", "import open3d"]).output();
    match probe {
        Err(e) => return Err(format!("python3 could not be run: {e}")),
        Ok(out) if !out.status.success() => {
            let reason = String::from_utf8_lossy(&out.stderr);
            let last = reason.lines().last().unwrap_or("import failed").to_owned();
            return Err(format!("python3 -c \"import open3d\" failed: {last}"));
        }
        Ok(_) => {}
    }
    let (script, source, target) = (dir.join("open3d_voxelize.py"), dir.join("triangles.f64"), dir.join("voxels.i32"));
    let bytes: Vec<u8> =
        triangles.iter().flat_map(|t| t.iter().flat_map(|v| v.to_array())).flat_map(f64::to_le_bytes).collect();
    if let Err(e) = std::fs::write(&script, OPEN3D_SCRIPT).and_then(|()| std::fs::write(&source, bytes)) {
        return Err(format!("writing the Open3D input in {}: {e}", dir.display()));
    }
    let output = Command::new("python3").arg(&script).arg(&source).arg(&target).arg(resolution.to_string()).output();
    let output = match output {
        Ok(out) if out.status.success() => out,
        Ok(out) => return Err(format!("Open3D failed: {}", String::from_utf8_lossy(&out.stderr))),
        Err(e) => return Err(format!("python3 could not be run: {e}")),
    };
    let stdout = String::from_utf8_lossy(&output.stdout);
    let mut words = stdout.split_whitespace();
    let seconds: f64 = words.next().and_then(|w| w.parse().ok()).unwrap_or(f64::NAN);
    let version = words.next().unwrap_or("unknown").to_owned();
    let voxels = match std::fs::read(&target) {
        Ok(bytes) => bytes
            .chunks_exact(12)
            .map(|c| {
                let i = |k: usize| i32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]).max(0) as u32;
                [i(0), i(4), i(8)]
            })
            .filter(|v| v.iter().all(|&c| c < resolution))
            .collect(),
        Err(e) => return Err(format!("reading {}: {e}", target.display())),
    };
    Ok((1000.0 * seconds, version, voxels))
}

/// Voxelizes `scene` (alpha masks off, since neither peer reads textures) conservatively at
/// `resolution` by all three.
pub fn compare_with_peers(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    resolution: u32,
    runs: u32,
    scratch: &Path,
) -> Result<PeerComparison> {
    let mut scene = scene.clone();
    scene.materials.iter_mut().for_each(|m| m.alpha_mode = AlphaMode::Opaque);
    let grid = Grid::fit(&scene.bounds(), resolution)?;
    let voxelize = |path| {
        let run = VoxelizationRun { attributes: Attributes::NONE, path, runs, ..VoxelizationRun::new(grid) };
        run_voxelization(gpu, &scene, &run)
    };
    let rasterised = voxelize(VoxelPath::GeometryShader)?;
    let report = voxelize(VoxelPath::default())?;
    let gpu_ms: f64 = report.timings.iter().map(|t| t.milliseconds).sum();
    let gpu_rasterised_ms: f64 = rasterised.timings.iter().map(|t| t.milliseconds).sum();
    let n = grid.resolution;
    let mut gpu_set = HashSet::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                if report.voxels.is_occupied(x, y, z) {
                    gpu_set.insert([x, y, z]);
                }
            }
        }
    }
    let triangles = grid.grid_triangles(&scene);
    let started = Instant::now();
    let reference = crate::reference::voxelize(&triangles, n, VoxelMode::Conservative);
    let reference_ms = started.elapsed().as_secs_f64() * 1000.0;
    let mut reference_set = HashSet::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                if reference.contains(x, y, z) {
                    reference_set.insert([x, y, z]);
                }
            }
        }
    }
    std::fs::create_dir_all(scratch).map_err(|source| Error::Io { file: scratch.to_owned(), source })?;
    let open3d = match run_open3d(&triangles, n, scratch) {
        Ok((milliseconds, version, voxels)) => {
            let differing: Vec<[u32; 3]> = gpu_set.symmetric_difference(&voxels).copied().collect();
            let ties = (differing.len().saturating_mul(triangles.len()) <= MAX_TIE_TESTS).then(|| {
                differing
                    .iter()
                    .filter(|&&v| {
                        crate::reference::voxel_margin(&triangles, v, VoxelMode::Conservative).abs()
                            <= crate::reference::TIE_EPSILON
                    })
                    .count()
            });
            PeerRun::Ran {
                milliseconds,
                version,
                voxels: voxels.len(),
                agreement: Agreement::of(&gpu_set, &voxels),
                ties,
            }
        }
        Err(reason) => PeerRun::Unavailable(reason),
    };
    Ok(PeerComparison {
        resolution: n,
        triangles: triangles.len(),
        gpu_ms,
        gpu_rasterised_ms,
        reference_ms,
        gpu_voxels: gpu_set.len(),
        reference_voxels: reference_set.len(),
        gpu_vs_reference: Agreement::of(&gpu_set, &reference_set),
        open3d,
    })
}

impl PeerComparison {
    /// Prints it as a table on stdout.
    pub fn print(&self) {
        println!(
            "peer voxelization at {}^3 ({} triangles, conservative, alpha masks off):",
            self.resolution, self.triangles
        );
        println!("  GPU (hybrid)   {:>10.1} ms  {:>9} voxels", self.gpu_ms, self.gpu_voxels);
        println!("  GPU (GS only)  {:>10.1} ms  (the same voxels)", self.gpu_rasterised_ms);
        println!(
            "  CPU reference  {:>10.1} ms  {:>9} voxels  (GPU agrees on {}, {} only GPU, {} only reference)",
            self.reference_ms,
            self.reference_voxels,
            self.gpu_vs_reference.both,
            self.gpu_vs_reference.only_first,
            self.gpu_vs_reference.only_second
        );
        match &self.open3d {
            PeerRun::Ran { milliseconds, version, voxels, agreement, ties } => {
                println!(
                    "  Open3D {version:<7} {milliseconds:>10.1} ms  {voxels:>9} voxels  (GPU agrees on {}, {} only GPU, {} only Open3D; Jaccard {:.5})",
                    agreement.both,
                    agreement.only_first,
                    agreement.only_second,
                    agreement.jaccard()
                );
                if let Some(ties) = ties {
                    println!(
                        "  of the {} voxels in one set only, {ties} are ties (touched by a triangle, not crossed)",
                        agreement.only_first + agreement.only_second
                    );
                }
                println!(
                    "  time ratios: Open3D / GPU {:.2}, CPU reference / GPU {:.2}",
                    milliseconds / self.gpu_ms,
                    self.reference_ms / self.gpu_ms
                );
            }
            PeerRun::Unavailable(reason) => {
                println!("  Open3D: not run ({reason})");
                println!("  time ratio: CPU reference / GPU {:.2}", self.reference_ms / self.gpu_ms);
            }
        }
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        let open3d = match &self.open3d {
            PeerRun::Ran { milliseconds, version, voxels, agreement, ties } => json!({
                "ran": true, "milliseconds": milliseconds, "version": version, "voxels": voxels,
                "gpu_vs_open3d": agreement.json(), "ties": ties,
            }),
            PeerRun::Unavailable(reason) => json!({ "ran": false, "reason": reason }),
        };
        json!({
            "resolution": self.resolution, "triangles": self.triangles, "gpu_ms": self.gpu_ms, "gpu_rasterised_ms": self.gpu_rasterised_ms,
            "reference_ms": self.reference_ms, "gpu_voxels": self.gpu_voxels, "reference_voxels": self.reference_voxels,
            "gpu_vs_reference": self.gpu_vs_reference.json(), "open3d": open3d,
        })
    }
}
